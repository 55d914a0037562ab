//! One droplet's field on its co-moving square subdomain, with ghost layers, boundary
//! conditions, the recentring shift and the per-droplet moments.
//!
//! Lattice convention: box site (r, c) holds the value at global position
//! (ox + c + 1/2, oy + r + 1/2); x wraps with period Lx, walls sit at y = 0 and y = L.

use crate::params::{SubdomainBc, PHI0};

/// Ghost width on every side (central4 advection and the 9-point Laplacian need it).
pub const PAD: usize = 2;

/// Threshold below which phi counts as vapour, not body, in the body-weighted moments.
pub const PHI_BODY: f64 = 0.1 * PHI0;

/// How a ghost layer is filled from the interior.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Edge {
    /// Wrap to the opposite side of the box (in-box periodicity, or the true periodic seam).
    Wrap,
    /// Mirror about the edge face (zero normal gradient: walls and closed box edges).
    Mirror,
    /// Zero outside (Dirichlet phi = 0).
    Zero,
}

/// Geometry shared by all boxes of a simulation.
#[derive(Debug, Clone, Copy)]
pub struct Geom {
    pub l: usize,
    pub lx: usize,
    pub w: usize,
    pub h: usize,
    pub bc: SubdomainBc,
}

impl Geom {
    pub fn stride(&self) -> usize {
        self.w + 2 * PAD
    }
    pub fn padded_len(&self) -> usize {
        self.stride() * (self.h + 2 * PAD)
    }
    /// Box spans the whole periodic length: its x edges are the true periodic seam.
    pub fn x_global(&self) -> bool {
        self.w == self.lx
    }
    pub fn x_edge(&self) -> Edge {
        if self.x_global() {
            return Edge::Wrap;
        }
        match self.bc {
            SubdomainBc::Periodic => Edge::Wrap,
            SubdomainBc::NoFlux => Edge::Mirror,
            SubdomainBc::Dirichlet => Edge::Zero,
        }
    }
    /// (bottom, top) y edges for a box at row offset oy.
    pub fn y_edges(&self, oy: i64) -> (Edge, Edge) {
        let open = match self.bc {
            SubdomainBc::Dirichlet => Edge::Zero,
            _ => Edge::Mirror,
        };
        let bottom = if oy == 0 { Edge::Mirror } else { open };
        let top = if oy as usize + self.h == self.l {
            Edge::Mirror
        } else {
            open
        };
        (bottom, top)
    }
    /// Advective flux through the x edges must be zeroed (closed box that is not global).
    pub fn x_closed(&self) -> bool {
        !self.x_global() && self.bc == SubdomainBc::NoFlux
    }
}

/// Fill the ghost layers of a padded array `a` (interior w x h) for the given edges.
pub fn fill_ghosts(a: &mut [f64], g: &Geom, xe: Edge, ye: (Edge, Edge)) {
    let s = g.stride();
    let (w, h) = (g.w, g.h);
    // x ghosts on interior rows
    for r in 0..h {
        let row = &mut a[(r + PAD) * s..(r + PAD + 1) * s];
        for k in 1..=PAD {
            let (lft, rgt) = match xe {
                Edge::Wrap => (row[PAD + w - k], row[PAD + k - 1]),
                Edge::Mirror => (row[PAD + k - 1], row[PAD + w - k]),
                Edge::Zero => (0.0, 0.0),
            };
            row[PAD - k] = lft;
            row[PAD + w - 1 + k] = rgt;
        }
    }
    // y ghosts over the full padded width (fills corners consistently)
    for k in 1..=PAD {
        let dst = PAD - k;
        match ye.0 {
            Edge::Mirror => copy_row(a, s, PAD + k - 1, dst),
            Edge::Zero => a[dst * s..(dst + 1) * s].fill(0.0),
            Edge::Wrap => copy_row(a, s, PAD + h - k, dst),
        }
        let dst = PAD + h - 1 + k;
        match ye.1 {
            Edge::Mirror => copy_row(a, s, PAD + h - k, dst),
            Edge::Zero => a[dst * s..(dst + 1) * s].fill(0.0),
            Edge::Wrap => copy_row(a, s, PAD + k - 1, dst),
        }
    }
}

fn copy_row(a: &mut [f64], s: usize, src: usize, dst: usize) {
    a.copy_within(src * s..(src + 1) * s, dst * s);
}

/// Moments of one droplet in its box's local frame.
#[derive(Debug, Clone, Copy, Default)]
pub struct Moments {
    /// sum phi (all sites, vapour included)
    pub m0: f64,
    /// body weight sum of w = max(phi - PHI_BODY, 0)
    pub wsum: f64,
    pub wx: f64,
    pub wy: f64,
    pub wxx: f64,
    pub wxy: f64,
    pub wyy: f64,
    /// sites with phi > phi0 / 2
    pub area: u64,
    /// first non-finite or runaway value found (value, r, c)
    pub bad: Option<(f64, usize, usize)>,
    /// largest phi on a box edge that is neither a wall nor the true periodic seam
    pub edge_max: f64,
}

/// The first non-finite or runaway value of a row, as (value, r, c).
#[allow(clippy::neg_cmp_op_on_partial_ord)] // NaN must count as bad
fn first_bad(row: &[f64], r: usize) -> (f64, usize, usize) {
    let (c, &p) = row
        .iter()
        .enumerate()
        .find(|(_, p)| !(p.abs() < 25.0 * PHI0))
        .unwrap_or((0, &f64::NAN));
    (p, r, c)
}

/// Whether the x ranges [a, a + w) and [b, b + w) of two boxes meet on a circle of length lx.
fn x_meet(a: usize, b: usize, w: usize, lx: usize) -> bool {
    let d = (b + lx - a) % lx; // offset of b after a, in [0, lx)
    d < w || lx - d < w
}

/// Mark every box that no other box intersects (`alone`): sweep over boxes sorted by row
/// offset, so the cost is N log N plus the pairs that share rows.
pub(crate) fn mark_alone(boxes: &mut [Subdomain], g: &Geom) {
    let origins: Vec<(i64, i64)> = boxes.iter().map(|b| (b.ox, b.oy)).collect();
    for (b, a) in boxes.iter_mut().zip(alone_flags(&origins, g)) {
        b.alone = a;
    }
}

/// For boxes at origins (ox, oy): whether no other box intersects each one.
pub(crate) fn alone_flags(origins: &[(i64, i64)], g: &Geom) -> Vec<bool> {
    let n = origins.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&i| (origins[i].1, i));
    let mut alone = vec![true; n];
    let x0: Vec<usize> = origins
        .iter()
        .map(|o| o.0.rem_euclid(g.lx as i64) as usize)
        .collect();
    for (k, &i) in order.iter().enumerate() {
        for &j in &order[k + 1..] {
            if origins[j].1 >= origins[i].1 + g.h as i64 {
                break;
            }
            if x_meet(x0[i], x0[j], g.w, g.lx) {
                alone[i] = false;
                alone[j] = false;
            }
        }
    }
    alone
}

/// One droplet: field, position of its box, scratch buffers.
#[derive(Debug, Clone)]
pub struct Subdomain {
    /// Box origin: global column (unwrapped, continuous across the periodic seam) and row.
    pub ox: i64,
    pub oy: i64,
    pub frozen: bool,
    /// Padded field.
    pub phi: Vec<f64>,
    pub(crate) mu: Vec<f64>,
    pub(crate) next: Vec<f64>,
    /// No other box intersects this one (so h = phi^2 on it and the overlap term vanishes);
    /// refreshed by the simulation before every step.
    pub(crate) alone: bool,
    /// Dense scratch of the semi-implicit step (empty until first used).
    pub(crate) scratch: Vec<f64>,
    /// The box's face velocities under a general flow (`flow::face_window`; empty until used).
    pub(crate) faces: Vec<f64>,
    /// What `faces` was cut for: (ox, oy, flow version); the window is a function of these
    /// alone, so a box that did not move under a flow that was not re-solved keeps it.
    pub(crate) faces_key: Option<(i64, i64, u64)>,
    /// `mu` (ghosts filled) is the chemical potential of the field now, with the h of this
    /// step: computed by a flow solve that needed it for the force, so the step reuses it.
    pub(crate) mu_fresh: bool,
    /// The site forces of this box's droplet (flow solve scratch: w x h of f_x, then of f_y).
    pub(crate) force: Vec<f64>,
    /// `force` is that of the state now, computed by this step's `FlowBoxes` phase.
    pub(crate) force_fresh: bool,
}

impl Subdomain {
    pub fn new(g: &Geom, ox: i64, oy: i64) -> Self {
        let n = g.padded_len();
        Subdomain {
            ox,
            oy,
            frozen: false,
            phi: vec![0.0; n],
            mu: vec![0.0; n],
            next: vec![0.0; n],
            alone: false,
            scratch: Vec::new(),
            faces: Vec::new(),
            faces_key: None,
            mu_fresh: false,
            force: Vec::new(),
            force_fresh: false,
        }
    }

    #[inline]
    pub fn idx(g: &Geom, r: usize, c: usize) -> usize {
        (r + PAD) * g.stride() + c + PAD
    }

    /// Interior value at (r, c).
    pub fn get(&self, g: &Geom, r: usize, c: usize) -> f64 {
        self.phi[Self::idx(g, r, c)]
    }

    /// Start column of this box in the global periodic grid.
    pub fn gx0(&self, g: &Geom) -> usize {
        self.ox.rem_euclid(g.lx as i64) as usize
    }

    /// The interior as a dense row-major w x h array (rows = y).
    pub fn interior(&self, g: &Geom) -> Vec<f64> {
        let mut out = Vec::with_capacity(g.w * g.h);
        for r in 0..g.h {
            let i = Self::idx(g, r, 0);
            out.extend_from_slice(&self.phi[i..i + g.w]);
        }
        out
    }

    pub fn set_interior(&mut self, g: &Geom, data: &[f64]) {
        for r in 0..g.h {
            let i = Self::idx(g, r, 0);
            self.phi[i..i + g.w].copy_from_slice(&data[r * g.w..(r + 1) * g.w]);
        }
    }

    /// The part of [`Subdomain::moments`] the per-time-unit recentring needs (`wsum`, `wx`,
    /// `wy`, `bad`, `edge_max`; the other fields are left at zero).
    ///
    /// Sums run down the columns first (plain element-wise loops over a row, which vectorise;
    /// the serial row sums of `moments` were latency-bound and cost about as much as a step),
    /// so `wx / wsum` can differ from `moments`' in the last bits. It only decides whole-site
    /// shifts (|c| > 2, rounded), so a different decision needs a centroid within round-off of
    /// such a threshold.
    pub fn recentre_moments(&self, g: &Geom) -> Moments {
        self.recentre_moments_impl(g)
    }

    #[inline(always)]
    pub(crate) fn recentre_moments_impl(&self, g: &Geom) -> Moments {
        let s = g.stride();
        let w = g.w;
        // per column: a poisoned sum of phi (a runaway site |phi| >= 25 phi0 adds infinity, a
        // NaN propagates: the total is finite iff the box is healthy), sum w, sum w y. Each
        // column array costs about 130 ns per 32 x 32 box (loads and stores), so the health
        // check shares one
        let mut acc = vec![0.0f64; 3 * w];
        let (cm0, rest) = acc.split_at_mut(w);
        let (cws, cwy) = rest.split_at_mut(w);
        for r in 0..g.h {
            let yc = r as f64 + 0.5;
            let row = &self.phi[(r + PAD) * s + PAD..][..w];
            let (cm0, cws, cwy) = (&mut cm0[..w], &mut cws[..w], &mut cwy[..w]);
            for c in 0..w {
                let p = row[c];
                // compare-and-select forms (not f64::max, whose NaN rules cost a blend); a NaN
                // is caught through the sum of phi below
                let d = p - PHI_BODY;
                let wt = if d > 0.0 { d } else { 0.0 };
                cm0[c] += if p.abs() >= 25.0 * PHI0 {
                    f64::INFINITY
                } else {
                    p
                };
                cws[c] += wt;
                cwy[c] += wt * yc;
            }
        }
        let mut m = Moments::default();
        let mut m0 = 0.0;
        let mut xc = 0.5;
        for c in 0..w {
            m0 += cm0[c];
            m.wsum += cws[c];
            m.wx += cws[c] * xc;
            m.wy += cwy[c];
            xc += 1.0;
        }
        // a NaN makes m0 NaN, an infinity or a runaway site makes it non-finite
        if !m0.is_finite() {
            let bad = (0..g.h)
                .map(|r| (r, &self.phi[(r + PAD) * s + PAD..][..w]))
                .find(|(_, row)| row.iter().any(|p| p.is_nan() || p.abs() >= 25.0 * PHI0))
                .map(|(r, row)| first_bad(row, r))
                .unwrap_or((f64::NAN, 0, 0));
            m.bad = Some(bad);
        }
        m.edge_max = self.edge_max(g);
        m
    }

    /// Largest phi on the box edges that are neither walls nor the true periodic seam.
    #[inline(always)]
    fn edge_max(&self, g: &Geom) -> f64 {
        let s = g.stride();
        let w = g.w;
        let row = |r: usize| &self.phi[(r + PAD) * s + PAD..][..w];
        // compare-and-select (NaN ignored, as f64::max does) in independent chains: f64::max
        // folds were one serial, blend-laden chain and cost ~4% of a step
        let sel = |a: f64, b: f64| if b > a { b } else { a };
        let mut e = [0.0f64; 4];
        if !g.x_global() {
            for r in (0..g.h).step_by(2) {
                let x = row(r);
                e[0] = sel(e[0], x[0]);
                e[1] = sel(e[1], x[w - 1]);
                if r + 1 < g.h {
                    let y = row(r + 1);
                    e[2] = sel(e[2], y[0]);
                    e[3] = sel(e[3], y[w - 1]);
                }
            }
        }
        let (top, bottom) = (self.oy != 0, self.oy as usize + g.h != g.l);
        for (flag, r) in [(top, 0), (bottom, g.h - 1)] {
            if flag {
                for (k, &v) in row(r).iter().enumerate() {
                    e[k % 4] = sel(e[k % 4], v);
                }
            }
        }
        sel(sel(e[0], e[1]), sel(e[2], e[3]))
    }

    /// Moments and health checks of the interior.
    pub fn moments(&self, g: &Geom) -> Moments {
        let mut m = Moments::default();
        let s = g.stride();
        for r in 0..g.h {
            let yc = r as f64 + 0.5;
            let row = &self.phi[(r + PAD) * s + PAD..(r + PAD) * s + PAD + g.w];
            let (mut m0, mut ws, mut wx, mut wxx, mut area) = (0.0, 0.0, 0.0, 0.0, 0u64);
            for (c, &p) in row.iter().enumerate() {
                let xc = c as f64 + 0.5;
                m0 += p;
                let w = (p - PHI_BODY).max(0.0);
                ws += w;
                wx += w * xc;
                wxx += w * xc * xc;
                area += (p > 0.5 * PHI0) as u64;
            }
            if !(m0.is_finite() && row.iter().all(|p| p.abs() < 25.0 * PHI0)) && m.bad.is_none() {
                m.bad = Some(first_bad(row, r));
            }
            m.m0 += m0;
            m.wsum += ws;
            m.wx += wx;
            m.wxx += wxx;
            m.wy += ws * yc;
            m.wyy += ws * yc * yc;
            m.wxy += wx * yc;
            m.area += area;
        }
        m.edge_max = self.edge_max(g);
        m
    }

    /// Shift the box by (sx, sy) sites: new(r, c) = old(r + sy, c + sx). Cyclic for periodic and
    /// closed boxes (no vapour is dropped: mass is exact), zero fill for Dirichlet boxes.
    pub fn shift(&mut self, g: &Geom, sx: i64, sy: i64) {
        if sx == 0 && sy == 0 {
            return;
        }
        let cyclic = g.bc != SubdomainBc::Dirichlet || g.x_global();
        let cyclic_y = g.bc != SubdomainBc::Dirichlet;
        let (w, h) = (g.w as i64, g.h as i64);
        let old = self.interior(g);
        let mut new = vec![0.0; old.len()];
        for r in 0..h {
            let mut rr = r + sy;
            if cyclic_y {
                rr = rr.rem_euclid(h);
            } else if !(0..h).contains(&rr) {
                continue;
            }
            for c in 0..w {
                let mut cc = c + sx;
                if cyclic {
                    cc = cc.rem_euclid(w);
                } else if !(0..w).contains(&cc) {
                    continue;
                }
                new[(r * w + c) as usize] = old[(rr * w + cc) as usize];
            }
        }
        self.set_interior(g, &new);
        self.ox += sx;
        self.oy += sy;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geom(l: usize, lx: usize, w: usize) -> Geom {
        Geom {
            l,
            lx,
            w,
            h: w,
            bc: SubdomainBc::Periodic,
        }
    }

    #[test]
    fn x_meet_wraps_the_seam() {
        assert!(x_meet(0, 31, 32, 128));
        assert!(!x_meet(0, 32, 32, 128));
        assert!(x_meet(120, 10, 32, 128)); // across the seam
        assert!(!x_meet(100, 4, 32, 128));
        assert!(x_meet(0, 64, 32, 64)); // w == lx: always
    }

    #[test]
    fn mark_alone_finds_isolated_boxes() {
        let g = geom(128, 128, 32);
        let mut boxes = vec![
            Subdomain::new(&g, 0, 0),
            Subdomain::new(&g, 20, 10),  // meets box 0
            Subdomain::new(&g, 60, 90),  // alone
            Subdomain::new(&g, 110, 40), // alone (x 110..142 wraps to 14, but rows 40..72)
        ];
        mark_alone(&mut boxes, &g);
        let a: Vec<bool> = boxes.iter().map(|b| b.alone).collect();
        assert_eq!(a, [false, false, true, true]);
    }

    #[test]
    fn recentre_moments_match_moments() {
        let g = geom(64, 64, 30);
        let mut b = Subdomain::new(&g, 3, 5);
        for r in 0..g.h {
            for c in 0..g.w {
                let (x, y) = (c as f64 - 11.3, r as f64 - 17.8);
                let k = Subdomain::idx(&g, r, c);
                b.phi[k] = PHI0 * (-(x * x + y * y) / 40.0).exp();
            }
        }
        let (m, q) = (b.moments(&g), b.recentre_moments(&g));
        assert!((m.wsum - q.wsum).abs() <= 1e-12 * m.wsum);
        assert!((m.wx - q.wx).abs() <= 1e-12 * m.wx);
        assert!((m.wy - q.wy).abs() <= 1e-12 * m.wy);
        assert_eq!(m.edge_max, q.edge_max);
        assert!(q.bad.is_none());
        b.phi[Subdomain::idx(&g, 4, 7)] = f64::NAN;
        assert_eq!(b.recentre_moments(&g).bad.map(|t| (t.1, t.2)), Some((4, 7)));
    }
}

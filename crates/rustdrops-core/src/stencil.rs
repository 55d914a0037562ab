//! Stencils on one padded box: the Laplacians, the x derivatives, and advection in flux form.
//! The bottom layer: it knows the padded storage (`subdomain::PAD`) and nothing of the physics.
//!
//! Advection is the divergence of face fluxes, div(u phi) at site i = (F_{i+1/2} - F_{i-1/2}) +
//! (G_{j+1/2} - G_{j-1/2}), each face flux computed once from the same operands by both sites
//! that share the face, so the sum over a box telescopes and every droplet's mass is kept to
//! round-off for any face velocity (not only for u = (v(y), 0)). Two forms:
//! - [`Uniform`]: u = (v, 0) on a whole row. Then F_{i+1/2} - F_{i-1/2} = v (phi_{i+1} -
//!   phi_{i-1}) / 2 exactly (and the fourth-order flux gives the fourth-order central
//!   difference), which is what it computes: the same value in fewer operations.
//! - [`Faces`]: u_x on the vertical faces, u_y on the horizontal faces of the row (second order).

use crate::subdomain::PAD;

/// Shifted views of one padded row neighbourhood, each exactly `w` long, so that the inner loops
/// index them with `i < w` and the compiler drops every bounds check and vectorises.
/// `u` is the row below (r - 1, smaller y), `d` the row above (r + 1).
pub struct Rows<'a> {
    pub c: &'a [f64],
    pub l: &'a [f64],
    pub r: &'a [f64],
    pub l2: &'a [f64],
    pub r2: &'a [f64],
    pub u: &'a [f64],
    pub d: &'a [f64],
    pub ul: &'a [f64],
    pub ur: &'a [f64],
    pub dl: &'a [f64],
    pub dr: &'a [f64],
}

impl<'a> Rows<'a> {
    /// Views around interior row `row` (0-based) of a padded array `a` with stride `s`.
    #[inline(always)]
    pub fn new(a: &'a [f64], s: usize, w: usize, row: usize) -> Self {
        Self::seg(a, s, row, 0, w)
    }

    /// As `new`, for the `w` interior columns starting at column `c0`.
    #[inline(always)]
    pub fn seg(a: &'a [f64], s: usize, row: usize, c0: usize, w: usize) -> Self {
        let i = (row + PAD) * s + PAD + c0;
        Rows {
            c: &a[i..][..w],
            l: &a[i - 1..][..w],
            r: &a[i + 1..][..w],
            l2: &a[i - 2..][..w],
            r2: &a[i + 2..][..w],
            u: &a[i - s..][..w],
            d: &a[i + s..][..w],
            ul: &a[i - s - 1..][..w],
            ur: &a[i - s + 1..][..w],
            dl: &a[i + s - 1..][..w],
            dr: &a[i + s + 1..][..w],
        }
    }

    /// The first `n` columns of every view (so a loop to `n` needs no bounds checks).
    #[inline(always)]
    pub fn trunc(&self, n: usize) -> Self {
        Rows {
            c: &self.c[..n],
            l: &self.l[..n],
            r: &self.r[..n],
            l2: &self.l2[..n],
            r2: &self.r2[..n],
            u: &self.u[..n],
            d: &self.d[..n],
            ul: &self.ul[..n],
            ur: &self.ur[..n],
            dl: &self.dl[..n],
            dr: &self.dr[..n],
        }
    }

    /// Laplacian at column i, 5-point or (NINE) isotropic 9-point. Pairs are grouped so that a
    /// mirror in y gives the same bits.
    #[inline(always)]
    pub fn lap<const NINE: bool>(&self, i: usize) -> f64 {
        if NINE {
            let nn = (self.u[i] + self.d[i]) + (self.l[i] + self.r[i]);
            let dd = (self.ul[i] + self.ur[i]) + (self.dl[i] + self.dr[i]);
            (2.0 / 3.0) * nn + (1.0 / 6.0) * dd - (10.0 / 3.0) * self.c[i]
        } else {
            (self.u[i] + self.d[i]) + (self.l[i] + self.r[i]) - 4.0 * self.c[i]
        }
    }

    /// d_x at column i (central, 2nd or, with C4, 4th order).
    #[inline(always)]
    pub fn ddx<const C4: bool>(&self, i: usize) -> f64 {
        if C4 {
            (8.0 * (self.r[i] - self.l[i]) - (self.r2[i] - self.l2[i])) * (1.0 / 12.0)
        } else {
            0.5 * (self.r[i] - self.l[i])
        }
    }
}

/// Advection on one box row: `at(p, i)` is `scale` times div(u phi) at column i, `p` the views
/// of phi around the row.
pub trait RowAdv {
    fn at(&self, p: &Rows, i: usize) -> f64;
    /// Correction of an update `out += -dt div(u phi)` on the edge columns (`c` the row of phi),
    /// where the operator's edge faces do not carry the box's boundary condition themselves.
    #[inline(always)]
    fn close_edges(&self, _out: &mut [f64], _c: &[f64], _dt: f64) {}
    /// The same correction for a sum of -div(u phi) over the row.
    #[inline(always)]
    fn closed_sum(&self, _c: &[f64]) -> f64 {
        0.0
    }
}

/// Advection of a whole box: the per-row operator, and what a closed box needs at its x edges.
pub trait BoxAdv: Copy {
    type Row: RowAdv;
    /// Row `r` of the box, every flux scaled by `scale` (1, or the stage length of an integrator).
    fn row(self, r: usize, scale: f64) -> Self::Row;
}

/// u = (v, 0) on a row (times the scale); `closed`: the box's x edges are closed (no flux).
#[derive(Clone, Copy)]
pub struct Uniform<const C4: bool> {
    pub v: f64,
    pub closed: bool,
}

impl<const C4: bool> RowAdv for Uniform<C4> {
    #[inline(always)]
    fn at(&self, p: &Rows, i: usize) -> f64 {
        self.v * p.ddx::<C4>(i)
    }

    /// The closed box: the central difference at an edge column assumes that the (mirrored)
    /// ghost carries flux; with zero flux through the edge faces F_{-1/2} = F_{w-1/2} = 0. Only
    /// for C4 = false (validated).
    #[inline(always)]
    fn close_edges(&self, out: &mut [f64], c: &[f64], dt: f64) {
        if self.closed {
            let w = out.len();
            out[0] -= dt * self.v * c[0];
            out[w - 1] += dt * self.v * c[w - 1];
        }
    }

    #[inline(always)]
    fn closed_sum(&self, c: &[f64]) -> f64 {
        if self.closed {
            self.v * (c[c.len() - 1] - c[0])
        } else {
            0.0
        }
    }
}

/// A box under a row-uniform flow: `v[r]` the velocity of box row r.
#[derive(Clone, Copy)]
pub struct UniformBox<'a, const C4: bool> {
    pub v: &'a [f64],
    pub closed: bool,
}

impl<const C4: bool> BoxAdv for UniformBox<'_, C4> {
    type Row = Uniform<C4>;
    #[inline(always)]
    fn row(self, r: usize, scale: f64) -> Uniform<C4> {
        Uniform {
            v: scale * self.v[r],
            closed: self.closed,
        }
    }
}

/// Face velocities of one box row: `ux` on the w + 1 vertical faces (face i is the left face of
/// column i), `bot` / `top` the u_y on the row's lower / upper faces (w each). Edge faces carry
/// the box's boundary condition already (zero for a closed edge, one shared value for a
/// wrapped one: see `flow::FaceWindow`).
#[derive(Clone, Copy)]
pub struct Faces<'a> {
    pub ux: &'a [f64],
    pub bot: &'a [f64],
    pub top: &'a [f64],
    pub scale: f64,
}

impl RowAdv for Faces<'_> {
    #[inline(always)]
    fn at(&self, p: &Rows, i: usize) -> f64 {
        let fx = self.ux[i + 1] * (p.c[i] + p.r[i]) - self.ux[i] * (p.l[i] + p.c[i]);
        let fy = self.top[i] * (p.c[i] + p.d[i]) - self.bot[i] * (p.u[i] + p.c[i]);
        self.scale * (0.5 * (fx + fy))
    }
}

/// A box under a general face velocity field: `ux` is h x (w + 1), `uy` is (h + 1) x w (row k
/// of `uy` is the face below box row k).
#[derive(Clone, Copy)]
pub struct FacesBox<'a> {
    pub ux: &'a [f64],
    pub uy: &'a [f64],
    pub w: usize,
}

impl<'a> BoxAdv for FacesBox<'a> {
    type Row = Faces<'a>;
    #[inline(always)]
    fn row(self, r: usize, scale: f64) -> Faces<'a> {
        let w = self.w;
        Faces {
            ux: &self.ux[r * (w + 1)..][..w + 1],
            bot: &self.uy[r * w..][..w],
            top: &self.uy[(r + 1) * w..][..w],
            scale,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A padded 6 x 5 box of arbitrary values (ghosts included).
    fn field(w: usize, h: usize) -> Vec<f64> {
        let s = w + 2 * PAD;
        (0..s * (h + 2 * PAD))
            .map(|k| ((k * 7919) % 101) as f64 / 37.0 - 1.0)
            .collect()
    }

    #[test]
    fn laplacians_are_exact_on_quadratics_and_nine_point_is_isotropic() {
        let (w, h) = (6, 5);
        let s = w + 2 * PAD;
        // phi = x^2 + 3 y^2 + x y: lap = 8 on both stencils
        let f: Vec<f64> = (0..s * (h + 2 * PAD))
            .map(|k| {
                let (x, y) = ((k % s) as f64, (k / s) as f64);
                x * x + 3.0 * y * y + x * y
            })
            .collect();
        for r in 0..h {
            let v = Rows::new(&f, s, w, r);
            for i in 0..w {
                assert!((v.lap::<false>(i) - 8.0).abs() < 1e-12);
                assert!((v.lap::<true>(i) - 8.0).abs() < 1e-12);
                // d_x (x^2 + x y) = 2 x + y, exact for both orders
                let (x, y) = ((i + PAD) as f64, (r + PAD) as f64);
                assert!((v.ddx::<false>(i) - (2.0 * x + y)).abs() < 1e-12);
                assert!((v.ddx::<true>(i) - (2.0 * x + y)).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn uniform_faces_equal_the_central_difference_and_face_fluxes_telescope() {
        let (w, h) = (6, 5);
        let s = w + 2 * PAD;
        let f = field(w, h);
        // the same row-uniform flow as faces: equal to round-off
        let v: Vec<f64> = (0..h).map(|r| 0.3 + 0.1 * r as f64).collect();
        let ux: Vec<f64> = (0..h).flat_map(|r| vec![v[r]; w + 1]).collect();
        let uy = vec![0.0; (h + 1) * w];
        let fb = FacesBox {
            ux: &ux,
            uy: &uy,
            w,
        };
        let ub = UniformBox::<false> {
            v: &v,
            closed: false,
        };
        for r in 0..h {
            let p = Rows::new(&f, s, w, r);
            let (a, b) = (fb.row(r, 1.0), ub.row(r, 1.0));
            for i in 0..w {
                assert!((a.at(&p, i) - b.at(&p, i)).abs() < 1e-15);
            }
        }
        // arbitrary faces with zero flux through every box edge: the box sum of div(u phi)
        // vanishes to round-off although the flow is not divergence-free
        let mut ux: Vec<f64> = (0..h * (w + 1)).map(|k| (k as f64 * 0.37).sin()).collect();
        let mut uy: Vec<f64> = (0..(h + 1) * w).map(|k| (k as f64 * 0.91).cos()).collect();
        for r in 0..h {
            ux[r * (w + 1)] = 0.0;
            ux[r * (w + 1) + w] = 0.0;
        }
        uy[..w].fill(0.0);
        uy[h * w..].fill(0.0);
        let fb = FacesBox {
            ux: &ux,
            uy: &uy,
            w,
        };
        let mut sum = 0.0;
        let mut scale = 0.0;
        for r in 0..h {
            let p = Rows::new(&f, s, w, r);
            let a = fb.row(r, 1.0);
            for i in 0..w {
                sum += a.at(&p, i);
                scale += a.at(&p, i).abs();
            }
        }
        assert!(scale > 1.0 && sum.abs() < 1e-14 * scale, "{sum} of {scale}");
    }
}

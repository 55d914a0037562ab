//! Flow-field providers: the fluid velocity that advects every droplet, as the kernels read it.
//!
//! Grid positions (global lattice; site (r, c) sits at (x, y) = (c + 1/2, r + 1/2), walls at
//! y = 0 and y = L, x periodic with period Lx):
//!
//! | array | size | entry `[j * Lx + i]` lives at |
//! |---|---|---|
//! | `ux` | L x Lx | vertical face (x = i, y = j + 1/2): between sites i - 1 and i of row j |
//! | `uy` | (L + 1) x Lx | horizontal face (x = i + 1/2, y = j): between rows j - 1 and j |
//!
//! A provider hands the kernels a [`FlowView`]: either one velocity per row (u = (v(y), 0), the
//! paper's imposed Poiseuille flow; the kernels then use the cheap exact form of the flux
//! difference) or the face arrays above. [`face_window`] cuts a box's faces out of the global
//! arrays with the box's edge conditions applied to the edge faces, so that the flux-form
//! advection keeps each droplet's mass to round-off. A provider that solves its flow from the
//! droplets (the next coupling) asks for a global phase of the step ([`FlowProvider::needs_solve`]).

use crate::error::{Error, Result};
use crate::fields::HRows;
use crate::params::Params;
use crate::subdomain::{Edge, Geom, Subdomain};

/// The velocity field as the kernels read it.
#[derive(Clone, Copy)]
pub enum FlowView<'a> {
    /// u = (v[y], 0) on global row y (the site rows y + 1/2), v of length L.
    Rows(&'a [f64]),
    /// Face velocities on the global grid (positions in the module docs).
    Faces { ux: &'a [f64], uy: &'a [f64] },
}

/// A source of the fluid velocity.
pub trait FlowProvider: Send + Sync {
    /// Name as in the config key `flow`.
    fn name(&self) -> &'static str;
    /// The velocity now; `on` is false during relaxation (Pe = 0).
    fn view(&self, on: bool) -> FlowView<'_>;
    /// Largest |u| component now (for the Courant check).
    fn max_speed(&self, on: bool) -> f64;
    /// The parameters changed (e.g. Pe); rebuild what depends on them.
    fn set_params(&mut self, p: &Params) -> Result<()>;
    /// Whether each step needs a global solve from the droplets' state before the boxes move.
    fn needs_solve(&self) -> bool {
        false
    }
    /// The global solve (a serial phase of the step, after h is gathered).
    fn solve(&mut self, _boxes: &[&Subdomain], _geo: &Geom, _h: &HRows, _on: bool) -> Result<()> {
        Ok(())
    }
}

/// The paper's imposed Poiseuille flow v(y) = 4 Pe V y (L - y) / L^2 at the site rows.
#[derive(Debug, Clone)]
pub struct Imposed {
    rows: Vec<f64>,
    zero: Vec<f64>,
}

impl Imposed {
    pub fn new(p: &Params) -> Self {
        Imposed {
            rows: (0..p.l).map(|r| p.vx(r as f64 + 0.5)).collect(),
            zero: vec![0.0; p.l],
        }
    }
}

impl FlowProvider for Imposed {
    fn name(&self) -> &'static str {
        "imposed"
    }
    fn view(&self, on: bool) -> FlowView<'_> {
        FlowView::Rows(if on { &self.rows } else { &self.zero })
    }
    fn max_speed(&self, on: bool) -> f64 {
        if on {
            self.rows.iter().fold(0.0, |m, v| m.max(v.abs()))
        } else {
            0.0
        }
    }
    fn set_params(&mut self, p: &Params) -> Result<()> {
        *self = Imposed::new(p);
        Ok(())
    }
}

/// A given, steady face velocity field (positions in the module docs), on during the drive
/// and off during relaxation: for tests of the advection and for users with a flow of their own.
#[derive(Debug, Clone)]
pub struct Prescribed {
    ux: Vec<f64>,
    uy: Vec<f64>,
    zx: Vec<f64>,
    zy: Vec<f64>,
}

impl Prescribed {
    /// `ux`: L x Lx, `uy`: (L + 1) x Lx, row-major; u_y must vanish on the walls (rows 0 and L).
    pub fn new(l: usize, lx: usize, ux: Vec<f64>, uy: Vec<f64>) -> Result<Self> {
        if ux.len() != l * lx || uy.len() != (l + 1) * lx {
            return Err(Error::config(
                "flow",
                format!(
                    "face arrays must be L x Lx = {l} x {lx} (u_x) and (L + 1) x Lx (u_y), got {} and {} values",
                    ux.len(),
                    uy.len()
                ),
            ));
        }
        if ux.iter().chain(&uy).any(|v| !v.is_finite()) {
            return Err(Error::config("flow", "face velocities must be finite"));
        }
        if uy[..lx].iter().chain(&uy[l * lx..]).any(|&v| v != 0.0) {
            return Err(Error::config(
                "flow",
                "u_y must be zero on the walls (rows 0 and L of uy)",
            ));
        }
        Ok(Prescribed {
            zx: vec![0.0; ux.len()],
            zy: vec![0.0; uy.len()],
            ux,
            uy,
        })
    }
}

impl FlowProvider for Prescribed {
    fn name(&self) -> &'static str {
        "prescribed"
    }
    fn view(&self, on: bool) -> FlowView<'_> {
        if on {
            FlowView::Faces {
                ux: &self.ux,
                uy: &self.uy,
            }
        } else {
            FlowView::Faces {
                ux: &self.zx,
                uy: &self.zy,
            }
        }
    }
    fn max_speed(&self, on: bool) -> f64 {
        if on {
            self.ux
                .iter()
                .chain(&self.uy)
                .fold(0.0, |m, v| m.max(v.abs()))
        } else {
            0.0
        }
    }
    fn set_params(&mut self, _p: &Params) -> Result<()> {
        Ok(())
    }
}

/// Cut the faces of box `b` out of the global face arrays into `win` (h x (w + 1) values of u_x,
/// then (h + 1) x w of u_y), applying the box's edge conditions to its edge faces: zero through
/// a closed (mirrored) edge, one shared value (the mean of the two faces) through a wrapped x
/// edge, so that what leaves on one side enters on the other; a Dirichlet edge keeps the face
/// velocity (the flux leaves with the vapour, as the diffusion does).
pub fn face_window(win: &mut Vec<f64>, b: &Subdomain, geo: &Geom, ux: &[f64], uy: &[f64]) {
    let (w, h, lx) = (geo.w, geo.h, geo.lx);
    let nx = h * (w + 1);
    win.resize(nx + (h + 1) * w, 0.0);
    let (wx, wy) = win.split_at_mut(nx);
    let x0 = b.gx0(geo);
    let oy = b.oy as usize;
    let xe = geo.x_edge();
    for r in 0..h {
        let src = &ux[(oy + r) * lx..][..lx];
        let dst = &mut wx[r * (w + 1)..][..w + 1];
        for (c, d) in dst.iter_mut().enumerate() {
            *d = src[(x0 + c) % lx];
        }
        match xe {
            Edge::Wrap => {
                let m = 0.5 * (dst[0] + dst[w]);
                dst[0] = m;
                dst[w] = m;
            }
            Edge::Mirror => {
                dst[0] = 0.0;
                dst[w] = 0.0;
            }
            Edge::Zero => {}
        }
    }
    for k in 0..=h {
        let src = &uy[(oy + k) * lx..][..lx];
        let dst = &mut wy[k * w..][..w];
        for (c, d) in dst.iter_mut().enumerate() {
            *d = src[(x0 + c) % lx];
        }
    }
    let (bottom, top) = geo.y_edges(b.oy);
    if bottom == Edge::Mirror {
        wy[..w].fill(0.0);
    }
    if top == Edge::Mirror {
        wy[h * w..].fill(0.0);
    }
}

/// Face velocities of a streamfunction psi given at the cell corners ((L + 1) x Lx, entry
/// `[j * Lx + i]` at (x = i, y = j)): u_x = d_y psi, u_y = -d_x psi. Divergence-free to
/// round-off on every cell by construction; u_y vanishes on the walls if psi is constant there.
pub fn faces_from_stream(psi: &[f64], l: usize, lx: usize) -> (Vec<f64>, Vec<f64>) {
    let mut ux = vec![0.0; l * lx];
    let mut uy = vec![0.0; (l + 1) * lx];
    for j in 0..l {
        for i in 0..lx {
            ux[j * lx + i] = psi[(j + 1) * lx + i] - psi[j * lx + i];
        }
    }
    for j in 0..=l {
        for i in 0..lx {
            uy[j * lx + i] = -(psi[j * lx + (i + 1) % lx] - psi[j * lx + i]);
        }
    }
    (ux, uy)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streamfunction_faces_are_divergence_free() {
        let (l, lx) = (12, 10);
        let psi: Vec<f64> = (0..(l + 1) * lx)
            .map(|k| {
                let (i, j) = ((k % lx) as f64, (k / lx) as f64);
                if k / lx == 0 || k / lx == l {
                    0.0
                } else {
                    (0.7 * i).sin() * (0.3 * j).cos() + 0.01 * j * j
                }
            })
            .collect();
        let (ux, uy) = faces_from_stream(&psi, l, lx);
        let mut worst: f64 = 0.0;
        for j in 0..l {
            for i in 0..lx {
                let div = ux[j * lx + (i + 1) % lx] - ux[j * lx + i] + uy[(j + 1) * lx + i]
                    - uy[j * lx + i];
                worst = worst.max(div.abs());
            }
        }
        assert!(worst < 1e-14, "{worst}");
        assert!(uy[..lx].iter().chain(&uy[l * lx..]).all(|&v| v == 0.0));
        assert!(Prescribed::new(l, lx, ux, uy).is_ok());
        assert!(Prescribed::new(l, lx, vec![0.0; 3], vec![0.0; 3]).is_err());
    }
}

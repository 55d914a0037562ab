//! Time integrators of one box: each composes the right-hand side
//!
//!   F(phi) = M lap mu(phi) - div(u phi)        (Cahn–Hilliard)
//!   F(phi) = -M (mu(phi) + a(phi)) - div(u phi) (Allen–Cahn, area term a)
//!
//! from the stencils ([`crate::stencil`]), the terms ([`crate::terms`]) and the flow's
//! advection operator ([`crate::stencil::BoxAdv`]), with h and the other droplets frozen at the
//! step start:
//! - [`euler`]: explicit Euler, phi' = phi + dt F(phi);
//! - [`imex`]: stabilised semi-implicit Euler and its second-order variant (implicit kappa
//!   lap^2 + S lap, solved by the box transforms of [`crate::spectral`]);
//! - [`etd`]: exponential time differencing (etd1, etdrk2) on the same transforms.
//!
//! [`advance`] picks the integrator, the stencil and the advection form once per box and runs
//! the monomorphised loop (on the AVX2 build of the same code where the CPU has it).

pub mod etd;
pub mod euler;
pub mod imex;

use std::sync::Arc;

use crate::fields::HRows;
pub(crate) use crate::fields::Window;
use crate::flow::{face_window, FlowView};
use crate::params::{Advection, Dynamics, Integrator, Params, Stencil};
use crate::spectral::Spectral;
use crate::stencil::{BoxAdv, FacesBox, UniformBox};
use crate::subdomain::{Geom, Moments, Subdomain};
use crate::terms::Terms;

/// Constants of one step, shared by all droplets: the terms and the numerics.
#[derive(Debug, Clone)]
pub struct Coeffs {
    pub terms: Terms,
    pub dt: f64,
    pub dynamics: Dynamics,
    pub stencil: Stencil,
    pub advection: Advection,
    pub integrator: Integrator,
    /// Transform tables of the semi-implicit and exponential steps (`None`: explicit Euler).
    pub spectral: Option<Arc<Spectral>>,
}

impl Coeffs {
    pub fn new(p: &Params) -> Self {
        let (w, h) = p.box_dims();
        let spectral = match p.integrator {
            Integrator::Euler => None,
            Integrator::Etd1 | Integrator::Etdrk2 => Some(Arc::new(Spectral::etd(
                w,
                h,
                p.dt,
                p.m,
                p.etd_s(),
                p.kappa(),
            ))),
            // imex2 solves with (1 - dt/2 L) in both stages
            Integrator::Imex | Integrator::Imex2 => {
                let tau = if p.integrator == Integrator::Imex2 {
                    0.5 * p.dt
                } else {
                    p.dt
                };
                Some(Arc::new(Spectral::new(
                    w,
                    h,
                    tau,
                    p.m,
                    p.imex_s(),
                    p.kappa(),
                )))
            }
        };
        Coeffs {
            terms: Terms::new(p),
            dt: p.dt,
            dynamics: p.dynamics,
            stencil: p.laplacian,
            advection: p.advection,
            integrator: p.integrator,
            spectral,
        }
    }
}

/// One step of one droplet (frozen boxes are skipped), given the global h (not read when
/// `b.alone`) and the flow.
pub fn advance(b: &mut Subdomain, geo: &Geom, k: &Coeffs, flow: &FlowView, h: &HRows) {
    if b.frozen {
        return;
    }
    #[cfg(target_arch = "x86_64")]
    if use_avx2() {
        // SAFETY: AVX2 is present (`use_avx2` checks the CPU). `advance_avx2` is the same safe
        // code compiled with AVX2 enabled: 4-wide instead of SSE2's 2-wide f64 vectors, no FMA,
        // so every result is bit-identical to the baseline build (tested below). Measured in
        // docs/performance.md (the step is compute-bound on 32 x 32 boxes that sit in L1).
        unsafe { advance_avx2(b, geo, k, flow, h) };
        return;
    }
    advance_any(b, geo, k, flow, h);
}

pub use crate::cpu::use_avx2;

/// `advance` (skipped for frozen boxes), then the recentring moments of the new field
/// ([`Subdomain::recentre_moments`]), computed while the box is still in cache.
pub fn advance_with_moments(
    b: &mut Subdomain,
    geo: &Geom,
    k: &Coeffs,
    flow: &FlowView,
    h: &HRows,
) -> Moments {
    #[cfg(target_arch = "x86_64")]
    if use_avx2() {
        // SAFETY: `use_avx2` checked that the CPU has AVX2; same safe code compiled for AVX2.
        return unsafe { advance_with_moments_avx2(b, geo, k, flow, h) };
    }
    if !b.frozen {
        advance_any(b, geo, k, flow, h);
    }
    b.recentre_moments_impl(geo)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn advance_with_moments_avx2(
    b: &mut Subdomain,
    geo: &Geom,
    k: &Coeffs,
    flow: &FlowView,
    h: &HRows,
) -> Moments {
    if !b.frozen {
        advance_any(b, geo, k, flow, h);
    }
    b.recentre_moments_impl(geo)
}

/// `advance_any` compiled for AVX2 (call only where the CPU has it).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn advance_avx2(b: &mut Subdomain, geo: &Geom, k: &Coeffs, flow: &FlowView, h: &HRows) {
    advance_any(b, geo, k, flow, h);
}

/// The portable build of one step (what `advance` runs without AVX2).
#[inline(always)]
pub(crate) fn advance_any(b: &mut Subdomain, geo: &Geom, k: &Coeffs, flow: &FlowView, h: &HRows) {
    match *flow {
        FlowView::Rows(v) => {
            let v = &v[b.oy as usize..][..geo.h];
            let closed = geo.x_closed();
            match k.advection {
                Advection::Central2 => with_adv(b, geo, k, UniformBox::<false> { v, closed }, h),
                Advection::Central4 => with_adv(b, geo, k, UniformBox::<true> { v, closed }, h),
            }
        }
        FlowView::Faces { ux, uy, version } => {
            // the window lives in the box between steps (no allocation); taken out so that the
            // kernels can borrow the box mutably beside it; cut again only when the box moved
            // or the flow changed
            let mut win = std::mem::take(&mut b.faces);
            let key = Some((b.ox, b.oy, version));
            if b.faces_key != key {
                face_window(&mut win, b, geo, ux, uy);
                b.faces_key = key;
            }
            let (wx, wy) = win.split_at(geo.h * (geo.w + 1));
            let fb = FacesBox {
                ux: wx,
                uy: wy,
                w: geo.w,
            };
            with_adv(b, geo, k, fb, h);
            b.faces = win;
        }
    }
    b.mu_fresh = false;
}

#[inline(always)]
fn with_adv<A: BoxAdv>(b: &mut Subdomain, geo: &Geom, k: &Coeffs, adv: A, h: &HRows) {
    let sp = k.spectral.as_deref();
    match (k.integrator, sp) {
        (Integrator::Euler, _) | (_, None) => match k.stencil {
            Stencil::Five => euler::step::<false, A>(b, geo, k, adv, h),
            Stencil::Nine => euler::step::<true, A>(b, geo, k, adv, h),
        },
        (Integrator::Imex, Some(sp)) => imex::step::<A, false>(b, geo, k, sp, adv, h),
        (Integrator::Imex2, Some(sp)) => imex::step::<A, true>(b, geo, k, sp, adv, h),
        (Integrator::Etd1, Some(sp)) => etd::step::<A, false>(b, geo, k, sp, adv, h),
        (Integrator::Etdrk2, Some(sp)) => etd::step::<A, true>(b, geo, k, sp, adv, h),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fields::h_band;
    use crate::params::{AreaConstraint, SubdomainBc};

    /// A box with a smooth blob, and h from it and one overlapping neighbour.
    fn scene(p: &Params) -> (Geom, Vec<Subdomain>) {
        let (w, hh) = p.box_dims();
        let geo = Geom {
            l: p.l,
            lx: p.lx,
            w,
            h: hh,
            bc: p.subdomain_bc,
        };
        let mut boxes = vec![Subdomain::new(&geo, 3, 5), Subdomain::new(&geo, 20, 9)];
        for (n, b) in boxes.iter_mut().enumerate() {
            for r in 0..hh {
                for c in 0..w {
                    let (x, y) = (c as f64 - w as f64 / 2.0, r as f64 - hh as f64 / 2.0);
                    let d = (x * x + y * y).sqrt() - 8.0 - n as f64;
                    b.phi[Subdomain::idx(&geo, r, c)] = 1.0 - (d / 2.0).tanh();
                }
            }
        }
        (geo, boxes)
    }

    /// The AVX2 build and the portable build give the same bits (no FMA contraction), for
    /// every integrator, both stencils and both dynamics.
    #[test]
    fn avx2_and_portable_builds_agree_bit_for_bit() {
        if !use_avx2() {
            return;
        }
        let mut cases = Vec::new();
        for it in [
            Integrator::Euler,
            Integrator::Imex,
            Integrator::Imex2,
            Integrator::Etd1,
            Integrator::Etdrk2,
        ] {
            let mut p = Params::table_s1(64);
            p.integrator = it;
            cases.push(p);
        }
        let mut p = Params::table_s1(64);
        p.laplacian = Stencil::Nine;
        p.advection = Advection::Central4;
        cases.push(p.clone());
        p.dynamics = Dynamics::AllenCahn;
        p.area_constraint = AreaConstraint::Lagrange;
        p.advection = Advection::Central2;
        p.subdomain_bc = SubdomainBc::NoFlux;
        cases.push(p);
        for p in cases {
            let k = Coeffs::new(&p);
            let (geo, boxes) = scene(&p);
            let mut hbuf = vec![0.0; geo.l * geo.lx];
            let refs: Vec<&Subdomain> = boxes.iter().collect();
            h_band(&mut hbuf, 0, &refs, &geo);
            let bands = [hbuf.as_slice()];
            let h = HRows::new(&bands, geo.l, geo.lx);
            let v: Vec<f64> = (0..geo.l).map(|r| p.vx(r as f64 + 0.5) * 40.0).collect();
            let flow = FlowView::Rows(&v);
            let (mut a, mut b) = (boxes[0].clone(), boxes[0].clone());
            for _ in 0..3 {
                advance(&mut a, &geo, &k, &flow, &h);
                advance_any(&mut b, &geo, &k, &flow, &h);
            }
            assert!(
                a.interior(&geo) == b.interior(&geo),
                "{:?} {:?}",
                p.integrator,
                p.laplacian
            );
            assert!(a.interior(&geo) != boxes[0].interior(&geo));
        }
    }
}

//! Exponential time differencing (`integrator = "etd1"`, `"etdrk2"`) for Cahn–Hilliard on one
//! box, on the transforms of [`crate::spectral`].
//!
//! Split the semi-discrete right-hand side F(phi) = M lap mu(phi) - div(u phi) (h frozen at the
//! step start, as in every integrator here) as F = L phi + N(phi), L = -M (kappa A^2 + S A),
//! A = -lap (5-point, x wrapped, y mirrored; diagonal in the box's DFT x DCT-II basis with
//! eigenvalues lam), N(phi) = M lap (mu_nl(phi) - S phi) - div(u phi). With z = dt L per mode:
//!
//!   etd1:   a    = e^z phi + dt phi1(z) N(phi)            = phi + dt phi1(z) F(phi)
//!   etdrk2: phi' = a + dt phi2(z) (N(a) - N(phi))         = a + dt phi2(z) (F(a) - e^z F(phi))
//!
//! (Cox & Matthews 2002), phi1(z) = (e^z - 1) / z, phi2(z) = (e^z - 1 - z) / z^2. The right-hand
//! forms follow from e^z = 1 + z phi1(z) and N(a) - N(phi) = F(a) - F(phi) - L (a - phi) with
//! a - phi = dt phi1 F(phi): they need only F, the explicit right-hand side (no L phi in real
//! space), and one forward and one inverse transform per stage, so etd1 costs the four matrix
//! products of imex and etdrk2 the eight of imex2. The (0, 0) mode has z = 0 (factors 1, dt,
//! dt / 2) and F sums to zero over the box, so mass is conserved to round-off. S = 0
//! (`Params::etd_s`): the whole nonlinear part is explicit, which is what sets the step bound
//! `Params::etd_bound` (measured choice: docs/performance.md section 6).

// dense row-major kernels index equal-length slices by one counter on purpose (vectorised form)
#![allow(clippy::needless_range_loop)]

use super::imex::stage_rhs;
use super::{Coeffs, Window};
use crate::fields::HRows;
use crate::spectral::Spectral;
use crate::stencil::{BoxAdv, Rows};
use crate::subdomain::{fill_ghosts, Geom, Subdomain, PAD};
use crate::terms::{mu_row, mu_row_stage};

/// The full mu (5-point Laplacian) of a stage value `src` (ghosts filled) into `mu`'s interior.
/// `FIRST`: src is the field at the step start, h read as it is; later stages keep the other
/// droplets frozen at the step start: their sum is h - p0^2.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn stage_mu<const FIRST: bool>(
    mu: &mut [f64],
    src: &[f64],
    p0: &[f64],
    b_oy: i64,
    win: Window,
    alone: bool,
    geo: &Geom,
    k: &Coeffs,
    hg: &HRows,
) {
    let s = geo.stride();
    let w = geo.w;
    let t = &k.terms;
    for r in 0..geo.h {
        let o = (r + PAD) * s + PAD;
        let out = &mut mu[o..][..w];
        if alone {
            mu_row::<false, false>(out, &Rows::new(src, s, w, r), &[], t);
            continue;
        }
        for (c0, c1, hs) in win.segments(hg.row(b_oy as usize + r), w) {
            let v = Rows::seg(src, s, r, c0, c1 - c0);
            if FIRST {
                mu_row::<false, true>(&mut out[c0..c1], &v, hs, t);
            } else {
                mu_row_stage(&mut out[c0..c1], &v, &p0[o + c0..o + c1], hs, t);
            }
        }
    }
}

/// F(src) (dense h x w in `out`): the explicit right-hand side M lap mu(src) - div(u src), with
/// the other droplets frozen at the step start (`p0`: own field at the step start; `FIRST`:
/// src is p0). Fills the ghosts of `src` and overwrites `mu`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn rhs<A: BoxAdv, const FIRST: bool>(
    out: &mut [f64],
    src: &mut [f64],
    p0: &[f64],
    mu: &mut [f64],
    b_oy: i64,
    win: Window,
    alone: bool,
    geo: &Geom,
    k: &Coeffs,
    adv: A,
    hg: &HRows,
) {
    let xe = geo.x_edge();
    let ye = geo.y_edges(b_oy);
    fill_ghosts(src, geo, xe, ye);
    stage_mu::<FIRST>(mu, src, p0, b_oy, win, alone, geo, k, hg);
    fill_ghosts(mu, geo, xe, ye);
    stage_rhs(out, src, src, mu, 0.0, 1.0, geo, k, adv);
}

/// One etd1 (`SECOND = false`) or etdrk2 (`SECOND = true`) step of one box; `sp` built by
/// [`Spectral::etd`] for this dt. Needs wrapped x edges and mirrored y edges (checked by
/// `Params::validate`).
#[inline(always)]
pub(crate) fn step<A: BoxAdv, const SECOND: bool>(
    b: &mut Subdomain,
    geo: &Geom,
    k: &Coeffs,
    sp: &Spectral,
    adv: A,
    hg: &HRows,
) {
    let s = geo.stride();
    let (w, h) = (geo.w, geo.h);
    let n = w * h;
    let win = Window::of(b, geo);
    let (oy, alone) = (b.oy, b.alone);
    if b.scratch.len() != 3 * n {
        b.scratch = vec![0.0; 3 * n];
    }
    let (ra, rest) = b.scratch.split_at_mut(n);
    let (rb, f0) = rest.split_at_mut(n);
    // stage 1: a = phi + dt phi1 F(phi)
    rhs::<A, true>(
        ra,
        &mut b.phi,
        &[],
        &mut b.mu,
        oy,
        win,
        alone,
        geo,
        k,
        adv,
        hg,
    );
    sp.forward(ra, rb);
    if SECOND {
        f0.copy_from_slice(ra);
    }
    for (x, &q) in ra.iter_mut().zip(&sp.q1) {
        *x *= q;
    }
    sp.backward(ra, rb);
    for r in 0..h {
        let o = (r + PAD) * s + PAD;
        let (out, p0, d) = (&mut b.next[o..][..w], &b.phi[o..][..w], &ra[r * w..][..w]);
        for i in 0..w {
            out[i] = p0[i] + d[i];
        }
    }
    if SECOND {
        // stage 2: phi' = a + dt phi2 (F(a) - e^z F(phi))
        rhs::<A, false>(
            ra,
            &mut b.next,
            &b.phi,
            &mut b.mu,
            oy,
            win,
            alone,
            geo,
            k,
            adv,
            hg,
        );
        sp.forward(ra, rb);
        for i in 0..n {
            ra[i] = sp.q2[i] * (ra[i] - sp.ez[i] * f0[i]);
        }
        sp.backward(ra, rb);
        for r in 0..h {
            let o = (r + PAD) * s + PAD;
            let (out, d) = (&mut b.next[o..][..w], &ra[r * w..][..w]);
            for i in 0..w {
                out[i] += d[i];
            }
        }
    }
    std::mem::swap(&mut b.phi, &mut b.next);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectral::{phi1, phi2};

    /// The constants D* of `Params::etd_bound`: with z = -D / r^2 and w = r z (one mode of
    /// u' = L u + c u, see there), the etd1 / etdrk2 amplification factors stay in [-1, 1] for
    /// every r at 0.999 D* and leave it for some r at 1.001 D*.
    #[test]
    fn step_bound_constants() {
        use crate::params::{ETD1_DSTAR, ETDRK2_DSTAR};
        let amp = |d: f64| {
            let (mut m1, mut m2) = (0.0f64, 0.0f64);
            for i in 0..=60_000 {
                let r = 10f64.powf(-3.0 + 6.0 * i as f64 / 60_000.0);
                let z = -d / (r * r);
                let w = r * z;
                let a1 = z.exp() + phi1(z) * w;
                let a2 = a1 + phi2(z) * w * (a1 - 1.0);
                m1 = m1.max(a1.abs());
                m2 = m2.max(a2.abs());
            }
            (m1, m2)
        };
        assert!(amp(0.999 * ETD1_DSTAR).0 <= 1.0 + 1e-12);
        assert!(amp(1.001 * ETD1_DSTAR).0 > 1.0 + 1e-5);
        assert!(amp(0.999 * ETDRK2_DSTAR).1 <= 1.0 + 1e-12);
        assert!(amp(1.001 * ETDRK2_DSTAR).1 > 1.0 + 1e-5);
        // and the stable sets are intervals: stable on a grid of D below D*
        for k in 1..100 {
            let f = k as f64 / 100.0;
            assert!(amp(f * ETD1_DSTAR).0 <= 1.0 + 1e-12);
            assert!(amp(f * ETDRK2_DSTAR).1 <= 1.0 + 1e-12);
        }
    }

    #[test]
    fn tables_have_the_exact_mean_mode_and_decay() {
        let (dt, m, kap) = (2.0, 0.1, 0.2);
        let sp = Spectral::etd(12, 7, dt, m, 0.0, kap);
        assert_eq!((sp.ez[0], sp.q1[0], sp.q2[0]), (1.0, dt, dt / 2.0));
        for i in 1..sp.ez.len() {
            assert!(sp.ez[i] < 1.0 && sp.q1[i] < dt && sp.q2[i] < dt / 2.0);
            assert!(sp.q1[i] > 0.0 && sp.q2[i] > 0.0);
        }
    }
}

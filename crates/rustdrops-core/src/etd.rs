//! Exponential time differencing (`integrator = "etd1"`, `"etdrk2"`) for Cahn–Hilliard on one
//! box, on the transforms of [`crate::imex`].
//!
//! Split the semi-discrete right-hand side F(phi) = M lap mu(phi) - v_x d_x phi (h frozen at the
//! step start, as in every integrator here) as F = L phi + N(phi), L = -M (kappa A^2 + S A),
//! A = -lap (5-point, x wrapped, y mirrored; diagonal in the box's DFT x DCT-II basis with
//! eigenvalues lam), N(phi) = M lap (mu_nl(phi) - S phi) - v_x d_x phi. With z = dt L per mode:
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

use crate::imex::Spectral;
use crate::kernel::{stage_g, stage_rhs, Coeffs, HRows};
use crate::subdomain::{fill_ghosts, Geom, Subdomain, PAD};

/// |z| below which phi2 is summed from its Taylor series (the closed form cancels there).
const SERIES_BELOW: f64 = 1.0;

/// phi1(z) = (e^z - 1) / z, phi1(0) = 1; `exp_m1` keeps full relative accuracy down to z -> 0.
pub fn phi1(z: f64) -> f64 {
    if z == 0.0 {
        1.0
    } else {
        z.exp_m1() / z
    }
}

/// phi2(z) = (e^z - 1 - z) / z^2, phi2(0) = 1/2: Taylor series sum_k z^k / (k + 2)! (Horner,
/// 20 terms: the first neglected one is below 1e-21 relative) for |z| < 1, the closed form with
/// `exp_m1` above (it loses at most ~2 bits at |z| = 1).
pub fn phi2(z: f64) -> f64 {
    if z.abs() < SERIES_BELOW {
        // coefficients 1/(k+2)!, k = 0..19, summed from the highest
        let mut c = [0.0f64; 20];
        let mut f = 2.0; // 2!
        for (k, ck) in c.iter_mut().enumerate() {
            *ck = 1.0 / f;
            f *= (k + 3) as f64;
        }
        c.iter().rev().fold(0.0, |acc, &ck| acc * z + ck)
    } else {
        (z.exp_m1() - z) / (z * z)
    }
}

/// mu = G + S u - kappa lap u on the interior, G = mu_nl(u) - S u already in `mu` (from
/// `stage_g`), `u` with ghosts filled: the full chemical potential of the explicit scheme.
#[inline(always)]
fn add_linear(mu: &mut [f64], u: &[f64], geo: &Geom, k: &Coeffs) {
    let s = geo.stride();
    let w = geo.w;
    let (st, kap) = (k.s_stab, k.kappa);
    for r in 0..geo.h {
        let o = (r + PAD) * s + PAD;
        let c = &u[o..][..w];
        let (l, rr) = (&u[o - 1..][..w], &u[o + 1..][..w]);
        let (up, dn) = (&u[o - s..][..w], &u[o + s..][..w]);
        let out = &mut mu[o..][..w];
        for i in 0..w {
            let lap = (up[i] + dn[i]) + (l[i] + rr[i]) - 4.0 * c[i];
            out[i] += st * c[i] - kap * lap;
        }
    }
}

/// F(src) (dense h x w in `out`): the explicit right-hand side M lap mu(src) - v_x d_x src, with
/// the other droplets frozen at the step start (`p0`: own field at the step start; `FIRST`:
/// src is p0). Fills the ghosts of `src` and overwrites `mu`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn rhs<const C4: bool, const FIRST: bool>(
    out: &mut [f64],
    src: &mut [f64],
    p0: &[f64],
    mu: &mut [f64],
    b_oy: i64,
    x0: usize,
    alone: bool,
    geo: &Geom,
    k: &Coeffs,
    vrow: &[f64],
    hglob: &HRows,
) {
    let xe = geo.x_edge();
    let ye = geo.y_edges(b_oy);
    fill_ghosts(src, geo, xe, ye);
    stage_g::<FIRST>(mu, src, p0, b_oy, x0, alone, geo, k, hglob);
    add_linear(mu, src, geo, k);
    fill_ghosts(mu, geo, xe, ye);
    stage_rhs::<C4>(out, src, src, mu, 0.0, 1.0, b_oy, geo, k, vrow);
}

/// One etd1 (`SECOND = false`) or etdrk2 (`SECOND = true`) step of one box; `sp` built by
/// [`Spectral::etd`] for this dt. Needs wrapped x edges and mirrored y edges (checked by
/// `Params::validate`).
#[inline(always)]
pub(crate) fn advance_etd<const C4: bool, const SECOND: bool>(
    b: &mut Subdomain,
    geo: &Geom,
    k: &Coeffs,
    sp: &Spectral,
    vrow: &[f64],
    hglob: &HRows,
) {
    let s = geo.stride();
    let (w, h) = (geo.w, geo.h);
    let n = w * h;
    let x0 = b.gx0(geo);
    let (oy, alone) = (b.oy, b.alone);
    if b.scratch.len() != 3 * n {
        b.scratch = vec![0.0; 3 * n];
    }
    let (ra, rest) = b.scratch.split_at_mut(n);
    let (rb, f0) = rest.split_at_mut(n);
    // stage 1: a = phi + dt phi1 F(phi)
    rhs::<C4, true>(
        ra,
        &mut b.phi,
        &[],
        &mut b.mu,
        oy,
        x0,
        alone,
        geo,
        k,
        vrow,
        hglob,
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
        rhs::<C4, false>(
            ra,
            &mut b.next,
            &b.phi,
            &mut b.mu,
            oy,
            x0,
            alone,
            geo,
            k,
            vrow,
            hglob,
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

    /// Complex numbers, just enough for the contour integral below.
    #[derive(Clone, Copy)]
    struct C(f64, f64);
    impl C {
        fn sub(self, o: C) -> C {
            C(self.0 - o.0, self.1 - o.1)
        }
        fn mul(self, o: C) -> C {
            C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
        }
        fn div(self, o: C) -> C {
            let d = o.0 * o.0 + o.1 * o.1;
            C(
                (self.0 * o.0 + self.1 * o.1) / d,
                (self.1 * o.0 - self.0 * o.1) / d,
            )
        }
        fn exp(self) -> C {
            let e = self.0.exp();
            C(e * self.1.cos(), e * self.1.sin())
        }
    }

    /// phi1, phi2 by the Kassam–Trefethen contour mean over a circle of radius 1 around z (the
    /// closed forms evaluated only at |w| >= 1, so without cancellation): an independent
    /// reference, accurate to ~1e-15 for z in [-2000, 0].
    fn phi_contour(z: f64) -> (f64, f64) {
        let m = 128;
        let (mut s1, mut s2) = (0.0, 0.0);
        for j in 0..m {
            let th = std::f64::consts::PI * (j as f64 + 0.5) / m as f64 * 2.0;
            let wz = C(z + th.cos(), th.sin());
            let e = wz.exp();
            let one = C(1.0, 0.0);
            let p1 = e.sub(one).div(wz);
            let p2 = e.sub(one).sub(wz).div(wz.mul(wz));
            s1 += p1.0;
            s2 += p2.0;
        }
        (s1 / m as f64, s2 / m as f64)
    }

    /// Naive closed forms (what the series and exp_m1 guard against).
    fn naive(z: f64) -> (f64, f64) {
        ((z.exp() - 1.0) / z, (z.exp() - 1.0 - z) / (z * z))
    }

    #[test]
    fn phi_functions_are_accurate_for_small_and_large_z() {
        assert_eq!(phi1(0.0), 1.0);
        assert_eq!(phi2(0.0), 0.5);
        let mut zs: Vec<f64> = vec![-1e-300, -1e-12, -1e-8, -1e-5, -1e-3, -0.1, -0.5];
        zs.extend([
            -0.999, -1.0, -1.001, -1.5, -3.0, -10.0, -40.0, -300.0, -2000.0,
        ]);
        zs.extend([1e-10, 1e-4, 0.3, 0.999, 1.0, 2.0]); // not used by the step, still right
        for &z in &zs {
            let (c1, c2) = phi_contour(z);
            let (e1, e2) = ((phi1(z) - c1) / c1, (phi2(z) - c2) / c2);
            assert!(
                e1.abs() < 1e-14 && e2.abs() < 1e-14,
                "z = {z}: {e1:e} {e2:e}"
            );
            // the series against a 3-term Taylor expansion where that is exact to 1e-16
            if z.abs() < 1e-5 {
                assert!((phi1(z) - (1.0 + z / 2.0 + z * z / 6.0)).abs() < 1e-16);
                assert!((phi2(z) - (0.5 + z / 6.0 + z * z / 24.0)).abs() < 1e-16);
            }
            // the recurrence phi1 = 1 + z phi2
            assert!((phi1(z) - (1.0 + z * phi2(z))).abs() < 4e-16 * (1.0 + z.abs() * phi2(z)));
        }
        // the test would catch the naive formulas: they are off by far more near 0
        let z = -1e-7;
        let (c1, c2) = phi_contour(z);
        let (n1, n2) = naive(z);
        assert!(((n2 - c2) / c2).abs() > 1e-4 && ((n1 - c1) / c1).abs() > 1e-10);
    }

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

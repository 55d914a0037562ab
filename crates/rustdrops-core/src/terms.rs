//! The physics terms of the free energy (paper Eq. 1, SI Eq. S1–S2), each written once:
//!
//!   mu_i = f'(phi_i) - kappa lap phi_i + 2 eps phi_i sum_{j != i} phi_j^2 (+ area terms),
//!   f'(phi) = alpha phi (phi^2 - 1.5 phi0 phi + 0.5 phi0^2)  (double well with minima 0, phi0),
//!
//! with sum_{j != i} phi_j^2 = h - phi_i^2, h the shared field sum_j phi_j^2. The integrators
//! combine these scalar terms in their row loops; the row functions below are the three forms
//! they need (full mu, and the stabilised nonlinear part of the semi-implicit schemes).

// equal-length slices indexed by one counter: the form LLVM vectorises without bounds checks
#![allow(clippy::needless_range_loop)]

use crate::params::{AreaConstraint, Params, PHI0};
use crate::stencil::Rows;

/// Constants of the terms, shared by all droplets.
#[derive(Debug, Clone, Copy)]
pub struct Terms {
    pub alpha: f64,
    pub kappa: f64,
    /// 2 eps (the overlap coefficient as it appears in mu)
    pub eps2: f64,
    pub m: f64,
    /// stabilisation S of the semi-implicit schemes (0 where unused)
    pub s_stab: f64,
    pub area: AreaConstraint,
    pub mu_area: f64,
    /// target area pi R^2
    pub a0: f64,
}

impl Terms {
    pub fn new(p: &Params) -> Self {
        Terms {
            alpha: p.alpha(),
            kappa: p.kappa(),
            eps2: 2.0 * p.eps,
            m: p.m,
            s_stab: p.imex_s(),
            area: p.area_constraint,
            mu_area: p.mu_area,
            a0: std::f64::consts::PI * p.r * p.r,
        }
    }

    /// f'(phi): the double-well force.
    #[inline(always)]
    pub fn bulk(&self, p: f64) -> f64 {
        self.alpha * p * (p * p - (1.5 * PHI0) * p + 0.5 * PHI0 * PHI0)
    }

    /// The overlap repulsion 2 eps phi sum_{j != i} phi_j^2, given that sum (`others`).
    #[inline(always)]
    pub fn overlap(&self, p: f64, others: f64) -> f64 {
        self.eps2 * p * others
    }

    /// Full mu at one site: phi, its Laplacian, h there.
    #[inline(always)]
    pub fn mu(&self, p: f64, lap: f64, h: f64) -> f64 {
        self.bulk(p) - self.kappa * lap + self.overlap(p, h - p * p)
    }

    /// mu where no other droplet reaches (h = phi^2: the overlap term is zero).
    #[inline(always)]
    pub fn mu_alone(&self, p: f64, lap: f64) -> f64 {
        self.bulk(p) - self.kappa * lap
    }

    /// Stabilised nonlinear part G = f'(phi) + overlap - S phi (the kappa and S Laplacians are
    /// implicit); `others` = sum_{j != i} phi_j^2.
    #[inline(always)]
    pub fn g_stab(&self, p: f64, others: f64) -> f64 {
        self.bulk(p) + self.overlap(p, others) - self.s_stab * p
    }

    /// G where no other droplet reaches.
    #[inline(always)]
    pub fn g_stab_alone(&self, p: f64) -> f64 {
        self.bulk(p) - self.s_stab * p
    }

    /// The Allen–Cahn area term a_i = cp phi + lam g(phi), g = phi^2 (phi0 - phi)^2, from the
    /// box sums: (cp, lam, flat). `flat`: g vanishes on the whole box (a sharp initial disc), so
    /// the Lagrange multiplier is spread uniformly (g := 1) for that step, which keeps the mass
    /// exact from the first step on. `sites` = w h.
    pub fn area_coeffs(&self, s: &AreaSums, sites: usize) -> (f64, f64, bool) {
        match self.area {
            AreaConstraint::Penalty => {
                let area = s.p2 / (PHI0 * PHI0);
                let delta = 1.0 - area / self.a0;
                (
                    -4.0 * self.mu_area * delta / (self.a0 * PHI0 * PHI0),
                    0.0,
                    false,
                )
            }
            AreaConstraint::Lagrange if s.g <= 1e-300 => {
                (0.0, (s.adv / self.m - s.mu) / sites as f64, true)
            }
            AreaConstraint::Lagrange => (0.0, (s.adv / self.m - s.mu) / s.g, false),
            AreaConstraint::None => (0.0, 0.0, false),
        }
    }
}

/// g(phi) = phi^2 (phi0 - phi)^2, the weight of the Lagrange multiplier (zero in the bulk).
#[inline(always)]
pub fn g_area(p: f64) -> f64 {
    let q = p * (PHI0 - p);
    q * q
}

/// Box sums the Allen–Cahn area terms need.
#[derive(Default, Clone, Copy, Debug)]
pub struct AreaSums {
    pub mu: f64,
    pub g: f64,
    /// sum of -div(u phi)
    pub adv: f64,
    pub p2: f64,
}

/// mu on one row segment: `out[i]` from the views `v` and h on the same sites `hl`. `OVL = false`
/// drops the overlap term and does not read h (valid only where no other box reaches).
#[inline(always)]
pub fn mu_row<const NINE: bool, const OVL: bool>(out: &mut [f64], v: &Rows, hl: &[f64], t: &Terms) {
    // a local copy keeps the constants in registers through the loop
    let t = *t;
    let n = out.len();
    let v = v.trunc(n);
    let c = v.c;
    if OVL {
        let hl = &hl[..n];
        for i in 0..n {
            out[i] = t.mu(c[i], v.lap::<NINE>(i), hl[i]);
        }
    } else {
        for i in 0..n {
            out[i] = t.mu_alone(c[i], v.lap::<NINE>(i));
        }
    }
}

/// Full mu (5-point) on one row segment at a stage value, the other droplets frozen at the step
/// start: their sum is h - c0^2, `c0` the own field at the step start.
#[inline(always)]
pub fn mu_row_stage(out: &mut [f64], v: &Rows, c0: &[f64], hl: &[f64], t: &Terms) {
    // a local copy keeps the constants in registers through the loop
    let t = *t;
    let n = out.len();
    let v = v.trunc(n);
    let (c0, hl) = (&c0[..n], &hl[..n]);
    for i in 0..n {
        let q = c0[i];
        out[i] = t.bulk(v.c[i]) - t.kappa * v.lap::<false>(i) + t.overlap(v.c[i], hl[i] - q * q);
    }
}

/// G on one row segment with the overlap from h (`OVL`) or without.
#[inline(always)]
pub fn g_row<const OVL: bool>(out: &mut [f64], c: &[f64], hl: &[f64], t: &Terms) {
    // a local copy keeps the constants in registers through the loop
    let t = *t;
    let n = out.len();
    let c = &c[..n];
    if OVL {
        let hl = &hl[..n];
        for i in 0..n {
            let p = c[i];
            out[i] = t.g_stab(p, hl[i] - p * p);
        }
    } else {
        for i in 0..n {
            out[i] = t.g_stab_alone(c[i]);
        }
    }
}

/// G at a stage value `c` with the other droplets frozen at the step start: their sum is
/// h - c0^2, `c0` the own field at the step start.
#[inline(always)]
pub fn g_row_stage(out: &mut [f64], c: &[f64], c0: &[f64], hl: &[f64], t: &Terms) {
    // a local copy keeps the constants in registers through the loop
    let t = *t;
    let n = out.len();
    let (c, c0, hl) = (&c[..n], &c0[..n], &hl[..n]);
    for i in 0..n {
        let q = c0[i];
        out[i] = t.g_stab(c[i], hl[i] - q * q);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bulk_vanishes_at_both_minima_and_mu_is_the_derivative_of_the_free_energy() {
        let t = Terms::new(&Params::table_s1(64));
        assert_eq!(t.bulk(0.0), 0.0);
        assert!(t.bulk(PHI0).abs() < 1e-15 && t.bulk(PHI0 / 2.0).abs() < 1e-15);
        // f(phi) = alpha/4 phi^2 (phi - phi0)^2 and the overlap energy eps phi^2 H: mu of a
        // homogeneous site is their derivative (finite differences)
        let f = |p: f64, hh: f64| {
            t.alpha / 4.0 * p * p * (p - PHI0).powi(2) + t.eps2 / 2.0 * p * p * hh
        };
        for &(p, hh) in &[(0.3, 0.0), (1.1, 0.7), (1.9, 2.5)] {
            let e = 1e-6;
            let fd = (f(p + e, hh) - f(p - e, hh)) / (2.0 * e);
            let mu = t.mu(p, 0.0, hh + p * p);
            assert!((mu - fd).abs() < 1e-8, "{p} {hh}: {mu} vs {fd}");
        }
    }
}

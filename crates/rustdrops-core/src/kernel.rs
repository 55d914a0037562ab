//! The right-hand side of the phase-field equations on one subdomain, and the explicit-Euler
//! update. The dynamics (Cahn–Hilliard or Allen–Cahn with an area term) is one term of the
//! update; the chemical potential, the stencils and the advection are shared.
//!
//!   mu_i = alpha phi (phi - phi0/2 ... ) = alpha (phi^3 - 1.5 phi0 phi^2 + 0.5 phi0^2 phi)
//!          - kappa lap phi + 2 eps phi (h - phi^2)

use crate::params::{Advection, AreaConstraint, Dynamics, Params, Stencil, PHI0};
use crate::subdomain::{fill_ghosts, Geom, Subdomain, PAD};

/// Constants of one step, shared by all droplets.
#[derive(Debug, Clone, Copy)]
pub struct Coeffs {
    pub alpha: f64,
    pub kappa: f64,
    pub eps: f64,
    pub m: f64,
    pub dt: f64,
    pub dynamics: Dynamics,
    pub area: AreaConstraint,
    pub mu_area: f64,
    /// target area pi R^2
    pub a0: f64,
    pub stencil: Stencil,
    pub advection: Advection,
}

impl Coeffs {
    pub fn new(p: &Params) -> Self {
        Coeffs {
            alpha: p.alpha(),
            kappa: p.kappa(),
            eps: p.eps,
            m: p.m,
            dt: p.dt,
            dynamics: p.dynamics,
            area: p.area_constraint,
            mu_area: p.mu_area,
            a0: std::f64::consts::PI * p.r * p.r,
            stencil: p.laplacian,
            advection: p.advection,
        }
    }
}

#[inline(always)]
fn lap<const NINE: bool>(up: &[f64], mid: &[f64], dn: &[f64], j: usize) -> f64 {
    if NINE {
        // pairs are grouped so that a mirror in y gives the same bits
        let nn = (up[j] + dn[j]) + (mid[j - 1] + mid[j + 1]);
        let dd = (up[j - 1] + up[j + 1]) + (dn[j - 1] + dn[j + 1]);
        (2.0 / 3.0) * nn + (1.0 / 6.0) * dd - (10.0 / 3.0) * mid[j]
    } else {
        (up[j] + dn[j]) + (mid[j - 1] + mid[j + 1]) - 4.0 * mid[j]
    }
}

#[inline(always)]
fn ddx<const C4: bool>(mid: &[f64], j: usize) -> f64 {
    if C4 {
        (8.0 * (mid[j + 1] - mid[j - 1]) - (mid[j + 2] - mid[j - 2])) * (1.0 / 12.0)
    } else {
        0.5 * (mid[j + 1] - mid[j - 1])
    }
}

/// Sums needed by the Allen–Cahn area terms.
#[derive(Default, Clone, Copy)]
struct Sums {
    mu: f64,
    g: f64,
    adv: f64,
    p2: f64,
}

/// mu on the interior of `b` (phi ghosts must be filled); returns the Allen–Cahn sums.
fn chem_pot<const NINE: bool, const C4: bool>(
    b: &mut Subdomain,
    geo: &Geom,
    k: &Coeffs,
    vrow: &[f64],
    want_sums: bool,
) -> Sums {
    let s = geo.stride();
    let w = geo.w;
    let mut sums = Sums::default();
    let (a, kap, e2) = (k.alpha, k.kappa, 2.0 * k.eps);
    let (h1, h2) = (1.5 * PHI0, 0.5 * PHI0 * PHI0);
    for r in 0..geo.h {
        let base = (r + PAD) * s;
        let up = &b.phi[base - s..base];
        let mid = &b.phi[base..base + s];
        let dn = &b.phi[base + s..base + 2 * s];
        let hl = &b.hloc[r * w..(r + 1) * w];
        let out = &mut b.mu[base + PAD..base + PAD + w];
        let mut smu = 0.0;
        for c in 0..w {
            let j = c + PAD;
            let p = mid[j];
            let l = lap::<NINE>(up, mid, dn, j);
            let v = a * p * (p * p - h1 * p + h2) - kap * l + e2 * p * (hl[c] - p * p);
            out[c] = v;
            smu += v;
        }
        if want_sums {
            let vy = vrow[b.oy as usize + r];
            let mut sg = 0.0;
            let mut sadv = 0.0;
            let mut sp2 = 0.0;
            for c in 0..w {
                let j = c + PAD;
                let p = mid[j];
                let q = p * (PHI0 - p);
                sg += q * q;
                sadv -= vy * ddx::<C4>(mid, j);
                sp2 += p * p;
            }
            if geo.x_closed() {
                sadv += vy * (mid[PAD + w - 1] - mid[PAD]);
            }
            sums.mu += smu;
            sums.g += sg;
            sums.adv += sadv;
            sums.p2 += sp2;
        }
    }
    sums
}

fn update_ch<const NINE: bool, const C4: bool>(
    b: &mut Subdomain,
    geo: &Geom,
    k: &Coeffs,
    vrow: &[f64],
) {
    let s = geo.stride();
    let w = geo.w;
    let (dt, m) = (k.dt, k.m);
    for r in 0..geo.h {
        let base = (r + PAD) * s;
        let vy = vrow[b.oy as usize + r];
        let mid = &b.phi[base..base + s];
        let mu_up = &b.mu[base - s..base];
        let mu_mid = &b.mu[base..base + s];
        let mu_dn = &b.mu[base + s..base + 2 * s];
        let out = &mut b.next[base + PAD..base + PAD + w];
        for c in 0..w {
            let j = c + PAD;
            let rhs = -vy * ddx::<C4>(mid, j) + m * lap::<NINE>(mu_up, mu_mid, mu_dn, j);
            out[c] = mid[j] + dt * rhs;
        }
        if geo.x_closed() {
            out[0] -= dt * vy * mid[PAD];
            out[w - 1] += dt * vy * mid[PAD + w - 1];
        }
    }
}

fn update_ac<const C4: bool>(b: &mut Subdomain, geo: &Geom, k: &Coeffs, vrow: &[f64], sums: Sums) {
    let s = geo.stride();
    let w = geo.w;
    let (dt, m) = (k.dt, k.m);
    // area term a_i = cp * phi + lam * g(phi)
    let (cp, lam) = match k.area {
        AreaConstraint::Penalty => {
            let area = sums.p2 / (PHI0 * PHI0);
            let delta = 1.0 - area / k.a0;
            (-4.0 * k.mu_area * delta / (k.a0 * PHI0 * PHI0), 0.0)
        }
        AreaConstraint::Lagrange => (0.0, (sums.adv / m - sums.mu) / sums.g),
        AreaConstraint::None => (0.0, 0.0),
    };
    // g = phi^2 (phi0 - phi)^2 vanishes on a sharp initial disc: spread the multiplier
    // uniformly for that step instead (keeps the mass exact from the first step on)
    let flat = k.area == AreaConstraint::Lagrange && sums.g <= 1e-300;
    let (lam, gflat) = if flat {
        ((sums.adv / m - sums.mu) / (geo.w * geo.h) as f64, 1.0)
    } else {
        (lam, 0.0)
    };
    for r in 0..geo.h {
        let base = (r + PAD) * s;
        let vy = vrow[b.oy as usize + r];
        let mid = &b.phi[base..base + s];
        let mu = &b.mu[base + PAD..base + PAD + w];
        let out = &mut b.next[base + PAD..base + PAD + w];
        for c in 0..w {
            let j = c + PAD;
            let p = mid[j];
            let q = p * (PHI0 - p);
            let g = if flat { gflat } else { q * q };
            let rhs = -vy * ddx::<C4>(mid, j) - m * (mu[c] + cp * p + lam * g);
            out[c] = p + dt * rhs;
        }
        if geo.x_closed() {
            out[0] -= dt * vy * mid[PAD];
            out[w - 1] += dt * vy * mid[PAD + w - 1];
        }
    }
}

fn advance_generic<const NINE: bool, const C4: bool>(
    b: &mut Subdomain,
    geo: &Geom,
    k: &Coeffs,
    vrow: &[f64],
) {
    let xe = geo.x_edge();
    let ye = geo.y_edges(b.oy);
    fill_ghosts(&mut b.phi, geo, xe, ye);
    match k.dynamics {
        Dynamics::CahnHilliard => {
            chem_pot::<NINE, C4>(b, geo, k, vrow, false);
            fill_ghosts(&mut b.mu, geo, xe, ye);
            update_ch::<NINE, C4>(b, geo, k, vrow);
        }
        Dynamics::AllenCahn => {
            let sums = chem_pot::<NINE, C4>(b, geo, k, vrow, true);
            update_ac::<C4>(b, geo, k, vrow, sums);
        }
    }
    std::mem::swap(&mut b.phi, &mut b.next);
}

/// One explicit-Euler step of one droplet, given `hloc` (gathered h) and the row velocities.
pub fn advance(b: &mut Subdomain, geo: &Geom, k: &Coeffs, vrow: &[f64]) {
    if b.frozen {
        return;
    }
    match (k.stencil, k.advection) {
        (Stencil::Five, Advection::Central2) => advance_generic::<false, false>(b, geo, k, vrow),
        (Stencil::Five, Advection::Central4) => advance_generic::<false, true>(b, geo, k, vrow),
        (Stencil::Nine, Advection::Central2) => advance_generic::<true, false>(b, geo, k, vrow),
        (Stencil::Nine, Advection::Central4) => advance_generic::<true, true>(b, geo, k, vrow),
    }
}

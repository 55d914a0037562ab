//! The right-hand side of the phase-field equations on one subdomain, and the explicit-Euler
//! update. The dynamics (Cahn–Hilliard or Allen–Cahn with an area term) is one term of the
//! update; the chemical potential, the stencils and the advection are shared.
//!
//!   mu_i = alpha phi (phi - phi0/2 ... ) = alpha (phi^3 - 1.5 phi0 phi^2 + 0.5 phi0^2 phi)
//!          - kappa lap phi + 2 eps phi (h - phi^2)

// The inner loops index several equal-length slices by one counter on purpose: that is the form
// LLVM vectorises without bounds checks.
#![allow(clippy::needless_range_loop)]

use std::sync::Arc;

use crate::etd::advance_etd as etd;
use crate::imex::Spectral;
use crate::params::{Advection, AreaConstraint, Dynamics, Integrator, Params, Stencil, PHI0};
use crate::subdomain::{fill_ghosts, Geom, Moments, Subdomain, PAD};

/// Constants of one step, shared by all droplets.
#[derive(Debug, Clone)]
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
    /// Stabilisation constant S of the semi-implicit step.
    pub s_stab: f64,
    pub integrator: Integrator,
    /// Transform tables of the semi-implicit step (`None`: explicit Euler).
    pub spectral: Option<Arc<Spectral>>,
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
            s_stab: p.imex_s(),
            integrator: p.integrator,
            spectral: match p.integrator {
                Integrator::Euler => None,
                Integrator::Etd1 | Integrator::Etdrk2 => {
                    let (w, h) = p.box_dims();
                    Some(Arc::new(Spectral::etd(
                        w,
                        h,
                        p.dt,
                        p.m,
                        p.etd_s(),
                        p.kappa(),
                    )))
                }
                Integrator::Imex | Integrator::Imex2 => {
                    let (w, h) = p.box_dims();
                    // imex2 solves with (1 - dt/2 L) in both stages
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
            },
        }
    }
}

/// Shifted views of one padded row neighbourhood, each exactly `w` long, so that the inner loops
/// index them with `i < w` and the compiler drops every bounds check and vectorises.
struct Rows<'a> {
    c: &'a [f64],
    l: &'a [f64],
    r: &'a [f64],
    l2: &'a [f64],
    r2: &'a [f64],
    u: &'a [f64],
    d: &'a [f64],
    ul: &'a [f64],
    ur: &'a [f64],
    dl: &'a [f64],
    dr: &'a [f64],
}

impl<'a> Rows<'a> {
    /// Views around interior row `row` (0-based) of a padded array `a` with stride `s`.
    #[inline(always)]
    fn new(a: &'a [f64], s: usize, w: usize, row: usize) -> Self {
        Self::seg(a, s, row, 0, w)
    }

    /// As `new`, for the `w` interior columns starting at column `c0`.
    #[inline(always)]
    fn seg(a: &'a [f64], s: usize, row: usize, c0: usize, w: usize) -> Self {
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
    fn trunc(&self, n: usize) -> Self {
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

    /// Laplacian at column i (same association order as the reference formula: pairs are
    /// grouped so that a mirror in y gives the same bits).
    #[inline(always)]
    fn lap<const NINE: bool>(&self, i: usize) -> f64 {
        if NINE {
            let nn = (self.u[i] + self.d[i]) + (self.l[i] + self.r[i]);
            let dd = (self.ul[i] + self.ur[i]) + (self.dl[i] + self.dr[i]);
            (2.0 / 3.0) * nn + (1.0 / 6.0) * dd - (10.0 / 3.0) * self.c[i]
        } else {
            (self.u[i] + self.d[i]) + (self.l[i] + self.r[i]) - 4.0 * self.c[i]
        }
    }

    /// d_x at column i (central, 2nd or 4th order).
    #[inline(always)]
    fn ddx<const C4: bool>(&self, i: usize) -> f64 {
        if C4 {
            (8.0 * (self.r[i] - self.l[i]) - (self.r2[i] - self.l2[i])) * (1.0 / 12.0)
        } else {
            0.5 * (self.r[i] - self.l[i])
        }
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

/// mu on one row segment: `out[i]` from the views `v` and h on the same sites `hl`.
#[inline(always)]
fn mu_seg<const NINE: bool, const OVL: bool>(out: &mut [f64], v: &Rows, hl: &[f64], k: &Coeffs) {
    let (a, kap, e2) = (k.alpha, k.kappa, 2.0 * k.eps);
    let (h1, h2) = (1.5 * PHI0, 0.5 * PHI0 * PHI0);
    let n = out.len();
    let v = v.trunc(n);
    let c = v.c;
    if OVL {
        let hl = &hl[..n];
        for i in 0..n {
            let p = c[i];
            let l = v.lap::<NINE>(i);
            out[i] = a * p * (p * p - h1 * p + h2) - kap * l + e2 * p * (hl[i] - p * p);
        }
    } else {
        for i in 0..n {
            let p = c[i];
            let l = v.lap::<NINE>(i);
            out[i] = a * p * (p * p - h1 * p + h2) - kap * l;
        }
    }
}

/// mu on the interior of `b` (phi ghosts must be filled), reading h from the global field
/// `hglob` (L x Lx) on the box's window; returns the Allen–Cahn sums.
///
/// `OVL = false` drops the overlap term 2 eps phi (h - phi^2) and does not read h: valid (and
/// equal in value) only when no other box covers any site of this one, so that h = 0 + phi^2
/// exactly.
#[inline(always)]
fn chem_pot<const NINE: bool, const C4: bool, const OVL: bool>(
    b: &mut Subdomain,
    geo: &Geom,
    k: &Coeffs,
    vrow: &[f64],
    hglob: &HRows,
    want_sums: bool,
) -> Sums {
    let s = geo.stride();
    let w = geo.w;
    let mut sums = Sums::default();
    let lx = geo.lx;
    let x0 = b.gx0(geo);
    // the box window may wrap across the periodic seam: columns [0, n1) and [n1, w)
    let n1 = w.min(lx - x0);
    let (phi, mu) = (&b.phi, &mut b.mu);
    for r in 0..geo.h {
        let v = Rows::new(phi, s, w, r);
        let o = (r + PAD) * s + PAD;
        let out = &mut mu[o..][..w];
        if OVL {
            let hrow = hglob.row(b.oy as usize + r);
            mu_seg::<NINE, true>(&mut out[..n1], &v, &hrow[x0..], k);
            if n1 < w {
                let v2 = Rows::seg(phi, s, r, n1, w - n1);
                mu_seg::<NINE, true>(&mut out[n1..], &v2, hrow, k);
            }
        } else {
            mu_seg::<NINE, false>(out, &v, &[], k);
        }
        if want_sums {
            let mut smu = 0.0;
            for &x in out.iter() {
                smu += x;
            }
            let vy = vrow[b.oy as usize + r];
            let mut sg = 0.0;
            let mut sadv = 0.0;
            let mut sp2 = 0.0;
            for i in 0..w {
                let p = v.c[i];
                let q = p * (PHI0 - p);
                sg += q * q;
                sadv -= vy * v.ddx::<C4>(i);
                sp2 += p * p;
            }
            if geo.x_closed() {
                sadv += vy * (v.c[w - 1] - v.c[0]);
            }
            sums.mu += smu;
            sums.g += sg;
            sums.adv += sadv;
            sums.p2 += sp2;
        }
    }
    sums
}

#[inline(always)]
fn update_ch<const NINE: bool, const C4: bool>(
    b: &mut Subdomain,
    geo: &Geom,
    k: &Coeffs,
    vrow: &[f64],
) {
    let s = geo.stride();
    let w = geo.w;
    let (dt, m) = (k.dt, k.m);
    let (phi, mu, next) = (&b.phi, &b.mu, &mut b.next);
    for r in 0..geo.h {
        let vy = vrow[b.oy as usize + r];
        let p = Rows::new(phi, s, w, r);
        let q = Rows::new(mu, s, w, r);
        let o = (r + PAD) * s + PAD;
        let out = &mut next[o..][..w];
        for i in 0..w {
            let rhs = -vy * p.ddx::<C4>(i) + m * q.lap::<NINE>(i);
            out[i] = p.c[i] + dt * rhs;
        }
        if geo.x_closed() {
            out[0] -= dt * vy * p.c[0];
            out[w - 1] += dt * vy * p.c[w - 1];
        }
    }
}

#[inline(always)]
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
    let (phi, mu, next) = (&b.phi, &b.mu, &mut b.next);
    for r in 0..geo.h {
        let vy = vrow[b.oy as usize + r];
        let v = Rows::new(phi, s, w, r);
        let o = (r + PAD) * s + PAD;
        let mu = &mu[o..][..w];
        let out = &mut next[o..][..w];
        for i in 0..w {
            let p = v.c[i];
            let q = p * (PHI0 - p);
            let g = if flat { gflat } else { q * q };
            let rhs = -vy * v.ddx::<C4>(i) - m * (mu[i] + cp * p + lam * g);
            out[i] = p + dt * rhs;
        }
        if geo.x_closed() {
            out[0] -= dt * vy * v.c[0];
            out[w - 1] += dt * vy * v.c[w - 1];
        }
    }
}

#[inline(always)]
fn advance_generic<const NINE: bool, const C4: bool>(
    b: &mut Subdomain,
    geo: &Geom,
    k: &Coeffs,
    vrow: &[f64],
    hglob: &HRows,
) {
    let xe = geo.x_edge();
    let ye = geo.y_edges(b.oy);
    fill_ghosts(&mut b.phi, geo, xe, ye);
    let want_sums = k.dynamics == Dynamics::AllenCahn;
    let sums = if b.alone {
        chem_pot::<NINE, C4, false>(b, geo, k, vrow, hglob, want_sums)
    } else {
        chem_pot::<NINE, C4, true>(b, geo, k, vrow, hglob, want_sums)
    };
    match k.dynamics {
        Dynamics::CahnHilliard => {
            fill_ghosts(&mut b.mu, geo, xe, ye);
            update_ch::<NINE, C4>(b, geo, k, vrow);
        }
        Dynamics::AllenCahn => update_ac::<C4>(b, geo, k, vrow, sums),
    }
    std::mem::swap(&mut b.phi, &mut b.next);
}

/// One explicit-Euler step of one droplet, given the global h = sum phi^2 (L x Lx; not read
/// when `b.alone`) and the row velocities.
pub fn advance(b: &mut Subdomain, geo: &Geom, k: &Coeffs, vrow: &[f64], hglob: &HRows) {
    if b.frozen {
        return;
    }
    #[cfg(target_arch = "x86_64")]
    if use_avx2() {
        // SAFETY: AVX2 is present (`use_avx2` checks the CPU). `advance_avx2` is the same safe
        // code compiled with AVX2 enabled: 4-wide instead of SSE2's 2-wide f64 vectors, no FMA,
        // so every result is bit-identical to the baseline build. Measured in
        // docs/performance.md (the step is compute-bound on 32 x 32 boxes that sit in L1).
        unsafe { advance_avx2(b, geo, k, vrow, hglob) };
        return;
    }
    advance_any(b, geo, k, vrow, hglob);
}

/// Whether the kernels take their AVX2 path: the CPU has AVX2 and the environment variable
/// `RUSTDROPS_NO_AVX2` is unset (set it to measure the baseline build). Read once.
pub fn use_avx2() -> bool {
    static USE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *USE.get_or_init(|| {
        #[cfg(target_arch = "x86_64")]
        {
            std::is_x86_feature_detected!("avx2") && std::env::var_os("RUSTDROPS_NO_AVX2").is_none()
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            false
        }
    })
}

/// `advance` (skipped for frozen boxes), then the recentring moments of the new field
/// ([`Subdomain::recentre_moments`]), both on the AVX2 path where available.
pub fn advance_with_moments(
    b: &mut Subdomain,
    geo: &Geom,
    k: &Coeffs,
    vrow: &[f64],
    hglob: &HRows,
) -> Moments {
    #[cfg(target_arch = "x86_64")]
    if use_avx2() {
        // SAFETY: `use_avx2` checked that the CPU has AVX2; same safe code compiled for AVX2.
        return unsafe { advance_with_moments_avx2(b, geo, k, vrow, hglob) };
    }
    if !b.frozen {
        advance_any(b, geo, k, vrow, hglob);
    }
    b.recentre_moments_impl(geo)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn advance_with_moments_avx2(
    b: &mut Subdomain,
    geo: &Geom,
    k: &Coeffs,
    vrow: &[f64],
    hglob: &HRows,
) -> Moments {
    if !b.frozen {
        advance_any(b, geo, k, vrow, hglob);
    }
    b.recentre_moments_impl(geo)
}

/// The global h = sum_i phi_i^2 (L x Lx), stored as consecutive bands of `band_rows` rows
/// (separate arrays, so that the workers of a multi-threaded step can each write some; one band
/// of all rows on one thread).
#[derive(Clone, Copy)]
pub struct HRows<'a> {
    bands: &'a [&'a [f64]],
    band_rows: usize,
    lx: usize,
}

impl<'a> HRows<'a> {
    pub fn new(bands: &'a [&'a [f64]], band_rows: usize, lx: usize) -> Self {
        HRows {
            bands,
            band_rows,
            lx,
        }
    }

    /// Row y of h.
    #[inline(always)]
    pub fn row(&self, y: usize) -> &'a [f64] {
        let (b, r) = (y / self.band_rows, y % self.band_rows);
        &self.bands[b][r * self.lx..][..self.lx]
    }
}

/// Accumulate h = sum_i phi_i^2 over the rows [y0, y0 + chunk.len() / Lx) of the global grid
/// into `chunk` (zeroed first), boxes in index order (so every site's sum has a fixed order).
pub fn h_band(chunk: &mut [f64], y0: usize, boxes: &[&Subdomain], geo: &Geom) {
    #[cfg(target_arch = "x86_64")]
    if use_avx2() {
        // SAFETY: `use_avx2` checked that the CPU has AVX2; same safe code compiled for AVX2.
        unsafe { h_band_avx2(chunk, y0, boxes, geo) };
        return;
    }
    h_band_any(chunk, y0, boxes, geo);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn h_band_avx2(chunk: &mut [f64], y0: usize, boxes: &[&Subdomain], geo: &Geom) {
    h_band_any(chunk, y0, boxes, geo);
}

#[inline(always)]
fn h_band_any(chunk: &mut [f64], y0: usize, boxes: &[&Subdomain], geo: &Geom) {
    let lx = geo.lx;
    chunk.fill(0.0);
    let y1 = y0 + chunk.len() / lx;
    for b in boxes {
        let by0 = b.oy as usize;
        let (lo, hi) = (by0.max(y0), (by0 + geo.h).min(y1));
        if lo >= hi {
            continue;
        }
        let x0 = b.gx0(geo);
        let n1 = geo.w.min(lx - x0);
        for gy in lo..hi {
            let r = gy - by0;
            let i = Subdomain::idx(geo, r, 0);
            let src = &b.phi[i..i + geo.w];
            let dst = &mut chunk[(gy - y0) * lx..(gy - y0 + 1) * lx];
            for (d, &p) in dst[x0..x0 + n1].iter_mut().zip(&src[..n1]) {
                *d += p * p;
            }
            for (d, &p) in dst[..geo.w - n1].iter_mut().zip(&src[n1..]) {
                *d += p * p;
            }
        }
    }
}

/// `advance_any` compiled for AVX2 (call only where the CPU has it).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn advance_avx2(b: &mut Subdomain, geo: &Geom, k: &Coeffs, vrow: &[f64], hglob: &HRows) {
    advance_any(b, geo, k, vrow, hglob);
}

#[inline(always)]
fn advance_any(b: &mut Subdomain, geo: &Geom, k: &Coeffs, vrow: &[f64], hglob: &HRows) {
    if let Some(sp) = &k.spectral {
        match (k.advection, k.integrator) {
            (Advection::Central2, Integrator::Etd1) => {
                etd::<false, false>(b, geo, k, sp, vrow, hglob)
            }
            (Advection::Central4, Integrator::Etd1) => {
                etd::<true, false>(b, geo, k, sp, vrow, hglob)
            }
            (Advection::Central2, Integrator::Etdrk2) => {
                etd::<false, true>(b, geo, k, sp, vrow, hglob)
            }
            (Advection::Central4, Integrator::Etdrk2) => {
                etd::<true, true>(b, geo, k, sp, vrow, hglob)
            }
            (Advection::Central2, Integrator::Imex2) => {
                advance_imex::<false, true>(b, geo, k, sp, vrow, hglob)
            }
            (Advection::Central4, Integrator::Imex2) => {
                advance_imex::<true, true>(b, geo, k, sp, vrow, hglob)
            }
            (Advection::Central2, _) => advance_imex::<false, false>(b, geo, k, sp, vrow, hglob),
            (Advection::Central4, _) => advance_imex::<true, false>(b, geo, k, sp, vrow, hglob),
        }
        return;
    }
    match (k.stencil, k.advection) {
        (Stencil::Five, Advection::Central2) => {
            advance_generic::<false, false>(b, geo, k, vrow, hglob)
        }
        (Stencil::Five, Advection::Central4) => {
            advance_generic::<false, true>(b, geo, k, vrow, hglob)
        }
        (Stencil::Nine, Advection::Central2) => {
            advance_generic::<true, false>(b, geo, k, vrow, hglob)
        }
        (Stencil::Nine, Advection::Central4) => {
            advance_generic::<true, true>(b, geo, k, vrow, hglob)
        }
    }
}

/// G = mu_nl(phi) - S phi on one row segment (no Laplacian: the kappa term is implicit).
#[inline(always)]
fn g_seg<const OVL: bool>(out: &mut [f64], c: &[f64], hl: &[f64], k: &Coeffs) {
    let (a, e2, st) = (k.alpha, 2.0 * k.eps, k.s_stab);
    let (h1, h2) = (1.5 * PHI0, 0.5 * PHI0 * PHI0);
    let n = out.len();
    let c = &c[..n];
    if OVL {
        let hl = &hl[..n];
        for i in 0..n {
            let p = c[i];
            out[i] = a * p * (p * p - h1 * p + h2) + e2 * p * (hl[i] - p * p) - st * p;
        }
    } else {
        for i in 0..n {
            let p = c[i];
            out[i] = a * p * (p * p - h1 * p + h2) - st * p;
        }
    }
}

/// G = mu_nl(p) - S p at a stage value p with the other droplets' sum_j phi_j^2 frozen at the
/// step start: h - p0^2, p0 the own field at the step start (p = p0 in the first stage).
#[inline(always)]
fn g_seg_stage(out: &mut [f64], c: &[f64], c0: &[f64], hl: &[f64], k: &Coeffs) {
    let (a, e2, st) = (k.alpha, 2.0 * k.eps, k.s_stab);
    let (h1, h2) = (1.5 * PHI0, 0.5 * PHI0 * PHI0);
    let n = out.len();
    let (c, c0, hl) = (&c[..n], &c0[..n], &hl[..n]);
    for i in 0..n {
        let (p, q) = (c[i], c0[i]);
        out[i] = a * p * (p * p - h1 * p + h2) + e2 * p * (hl[i] - q * q) - st * p;
    }
}

/// G of a stage value `src` (padded, ghosts not needed) into `g`'s interior; `p0` is the field
/// at the step start (read only for overlapping boxes in the second stage).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn stage_g<const FIRST: bool>(
    g: &mut [f64],
    src: &[f64],
    p0: &[f64],
    b_oy: i64,
    x0: usize,
    alone: bool,
    geo: &Geom,
    k: &Coeffs,
    hglob: &HRows,
) {
    let s = geo.stride();
    let (w, h, lx) = (geo.w, geo.h, geo.lx);
    let n1 = w.min(lx - x0);
    for r in 0..h {
        let o = (r + PAD) * s + PAD;
        let c = &src[o..][..w];
        let out = &mut g[o..][..w];
        if alone {
            g_seg::<false>(out, c, &[], k);
        } else {
            let hrow = hglob.row(b_oy as usize + r);
            if FIRST {
                g_seg::<true>(&mut out[..n1], c, &hrow[x0..], k);
                if n1 < w {
                    g_seg::<true>(&mut out[n1..], &c[n1..], hrow, k);
                }
            } else {
                let c0 = &p0[o..][..w];
                g_seg_stage(&mut out[..n1], c, c0, &hrow[x0..], k);
                if n1 < w {
                    g_seg_stage(&mut out[n1..], &c[n1..], &c0[n1..], hrow, k);
                }
            }
        }
    }
}

/// out = base_scale * p0 + tau (M lap g - v_x d_x src) on the interior (dense h x w rows);
/// `src`, `g` with ghosts filled.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn stage_rhs<const C4: bool>(
    out: &mut [f64],
    p0: &[f64],
    src: &[f64],
    g: &[f64],
    base_scale: f64,
    tau: f64,
    b_oy: i64,
    geo: &Geom,
    k: &Coeffs,
    vrow: &[f64],
) {
    let s = geo.stride();
    let (w, h) = (geo.w, geo.h);
    let tm = tau * k.m;
    for r in 0..h {
        let vy = vrow[b_oy as usize + r];
        let o = (r + PAD) * s + PAD;
        let c0 = &p0[o..][..w];
        let p = Rows::new(src, s, w, r);
        let q = Rows::new(g, s, w, r);
        let out = &mut out[r * w..][..w];
        for i in 0..w {
            out[i] = base_scale * c0[i] - tau * vy * p.ddx::<C4>(i) + tm * q.lap::<false>(i);
        }
    }
}

/// One stabilised semi-implicit Cahn–Hilliard step of one box (see [`crate::imex`]): explicit
/// nonlinear part and advection, implicit kappa lap^2 + S lap, solved exactly by the box's
/// transforms. Needs wrapped x edges and mirrored y edges (checked by `Params::validate`).
///
/// `SECOND = false`: first-order IMEX Euler, (1 - dt L) phi' = phi + dt N(phi).
/// `SECOND = true` ("imex2"): midpoint predictor phi* = (1 - dt/2 L)^-1 (phi + dt/2 N(phi)),
/// Crank–Nicolson corrector (1 - dt/2 L) phi' = phi + dt N(phi*) + dt/2 L phi, computed as
/// phi' = (1 - dt/2 L)^-1 (2 phi + dt N(phi*)) - phi (one table, `sp` built for dt/2). The other
/// droplets' fields stay frozen at the step start (second order for lone droplets only).
#[inline(always)]
fn advance_imex<const C4: bool, const SECOND: bool>(
    b: &mut Subdomain,
    geo: &Geom,
    k: &Coeffs,
    sp: &Spectral,
    vrow: &[f64],
    hglob: &HRows,
) {
    let xe = geo.x_edge();
    let ye = geo.y_edges(b.oy);
    let s = geo.stride();
    let (w, h) = (geo.w, geo.h);
    let x0 = b.gx0(geo);
    let (oy, alone) = (b.oy, b.alone);
    fill_ghosts(&mut b.phi, geo, xe, ye);
    stage_g::<true>(&mut b.mu, &b.phi, &[], oy, x0, alone, geo, k, hglob);
    fill_ghosts(&mut b.mu, geo, xe, ye);
    if b.scratch.len() != 2 * w * h {
        b.scratch = vec![0.0; 2 * w * h];
    }
    let (ra, rb) = b.scratch.split_at_mut(w * h);
    let tau1 = if SECOND { 0.5 * k.dt } else { k.dt };
    stage_rhs::<C4>(ra, &b.phi, &b.phi, &b.mu, 1.0, tau1, oy, geo, k, vrow);
    sp.solve(ra, rb, &mut b.next, PAD * s + PAD, s);
    if SECOND {
        fill_ghosts(&mut b.next, geo, xe, ye);
        stage_g::<false>(&mut b.mu, &b.next, &b.phi, oy, x0, alone, geo, k, hglob);
        fill_ghosts(&mut b.mu, geo, xe, ye);
        stage_rhs::<C4>(ra, &b.phi, &b.next, &b.mu, 2.0, k.dt, oy, geo, k, vrow);
        sp.solve(ra, rb, &mut b.next, PAD * s + PAD, s);
        for r in 0..h {
            let o = (r + PAD) * s + PAD;
            let (out, p0) = (&mut b.next[o..][..w], &b.phi[o..][..w]);
            for i in 0..w {
                out[i] -= p0[i];
            }
        }
    }
    std::mem::swap(&mut b.phi, &mut b.next);
}

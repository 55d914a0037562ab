//! Stabilised semi-implicit Cahn–Hilliard steps (`integrator = "imex"`, `"imex2"`): explicit
//! nonlinear part and advection, implicit kappa lap^2 + S lap, solved exactly by the box's
//! transforms ([`crate::spectral`]). Needs wrapped x edges and mirrored y edges (checked by
//! `Params::validate`).
//!
//! imex:  (1 - dt L) phi' = phi + dt N(phi), N(phi) = M lap (mu_nl(phi) - S phi) - div(u phi).
//! imex2: midpoint predictor phi* = (1 - dt/2 L)^-1 (phi + dt/2 N(phi)), Crank–Nicolson
//! corrector (1 - dt/2 L) phi' = phi + dt N(phi*) + dt/2 L phi, computed as
//! phi' = (1 - dt/2 L)^-1 (2 phi + dt N(phi*)) - phi (one table, built for dt/2). The other
//! droplets' fields stay frozen at the step start (second order for lone droplets only).

// equal-length slices indexed by one counter: the form LLVM vectorises without bounds checks
#![allow(clippy::needless_range_loop)]

use super::{Coeffs, Window};
use crate::fields::HRows;
use crate::spectral::Spectral;
use crate::stencil::{BoxAdv, RowAdv, Rows};
use crate::subdomain::{fill_ghosts, Geom, Subdomain, PAD};
use crate::terms::{g_row, g_row_stage};

/// G = mu_nl - S phi of a stage value `src` (padded, ghosts not needed) into `g`'s interior;
/// `p0` is the field at the step start (read only for overlapping boxes in a later stage).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn stage_g<const FIRST: bool>(
    g: &mut [f64],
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
        let c = &src[o..][..w];
        let out = &mut g[o..][..w];
        if alone {
            g_row::<false>(out, c, &[], t);
            continue;
        }
        for (c0, c1, hs) in win.segments(hg.row(b_oy as usize + r), w) {
            if FIRST {
                g_row::<true>(&mut out[c0..c1], &c[c0..c1], hs, t);
            } else {
                g_row_stage(&mut out[c0..c1], &c[c0..c1], &p0[o + c0..o + c1], hs, t);
            }
        }
    }
}

/// out = base_scale * p0 + tau (M lap g - div(u src)) on the interior (dense h x w rows);
/// `src`, `g` with ghosts filled.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn stage_rhs<A: BoxAdv>(
    out: &mut [f64],
    p0: &[f64],
    src: &[f64],
    g: &[f64],
    base_scale: f64,
    tau: f64,
    geo: &Geom,
    k: &Coeffs,
    adv: A,
) {
    let s = geo.stride();
    let (w, h) = (geo.w, geo.h);
    let tm = tau * k.terms.m;
    for r in 0..h {
        let a = adv.row(r, tau);
        let o = (r + PAD) * s + PAD;
        let c0 = &p0[o..][..w];
        let p = Rows::new(src, s, w, r);
        let q = Rows::new(g, s, w, r);
        let out = &mut out[r * w..][..w];
        for i in 0..w {
            out[i] = base_scale * c0[i] - a.at(&p, i) + tm * q.lap::<false>(i);
        }
    }
}

/// One imex (`SECOND = false`) or imex2 (`SECOND = true`) step of one box; `sp` built for dt
/// (imex) or dt/2 (imex2).
#[inline(always)]
pub(crate) fn step<A: BoxAdv, const SECOND: bool>(
    b: &mut Subdomain,
    geo: &Geom,
    k: &Coeffs,
    sp: &Spectral,
    adv: A,
    hg: &HRows,
) {
    let xe = geo.x_edge();
    let ye = geo.y_edges(b.oy);
    let s = geo.stride();
    let (w, h) = (geo.w, geo.h);
    let win = Window::of(b, geo);
    let (oy, alone) = (b.oy, b.alone);
    fill_ghosts(&mut b.phi, geo, xe, ye);
    stage_g::<true>(&mut b.mu, &b.phi, &[], oy, win, alone, geo, k, hg);
    fill_ghosts(&mut b.mu, geo, xe, ye);
    if b.scratch.len() != 2 * w * h {
        b.scratch = vec![0.0; 2 * w * h];
    }
    let (ra, rb) = b.scratch.split_at_mut(w * h);
    let tau1 = if SECOND { 0.5 * k.dt } else { k.dt };
    stage_rhs(ra, &b.phi, &b.phi, &b.mu, 1.0, tau1, geo, k, adv);
    sp.solve(ra, rb, &mut b.next, PAD * s + PAD, s);
    if SECOND {
        fill_ghosts(&mut b.next, geo, xe, ye);
        stage_g::<false>(&mut b.mu, &b.next, &b.phi, oy, win, alone, geo, k, hg);
        fill_ghosts(&mut b.mu, geo, xe, ye);
        stage_rhs(ra, &b.phi, &b.next, &b.mu, 2.0, k.dt, geo, k, adv);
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

//! Explicit Euler, phi' = phi + dt F(phi), for both dynamics.

// equal-length slices indexed by one counter: the form LLVM vectorises without bounds checks
#![allow(clippy::needless_range_loop)]

use super::{Coeffs, Window};
use crate::fields::HRows;
use crate::params::Dynamics;
use crate::stencil::UniformBox;
use crate::stencil::{BoxAdv, RowAdv, Rows};
use crate::subdomain::{fill_ghosts, Geom, Subdomain, PAD};
use crate::terms::{g_area, mu_row, AreaSums, Terms};

/// The Cahn–Hilliard mu of box `b` (phi ghosts filled) into `b.mu`, ghosts filled: the one
/// computation of the Euler step, also run by a flow solve that needs mu for its force (the step
/// then reuses it, `mu_fresh`).
#[inline(always)]
pub(crate) fn ch_mu<const NINE: bool>(b: &mut Subdomain, geo: &Geom, t: &Terms, hg: &HRows) {
    // without SUMS the advection operator is not read
    let unused = UniformBox::<false> {
        v: &[],
        closed: false,
    };
    if b.alone {
        chem_pot::<NINE, false, false, _>(b, geo, t, unused, hg);
    } else {
        chem_pot::<NINE, true, false, _>(b, geo, t, unused, hg);
    }
    fill_ghosts(&mut b.mu, geo, geo.x_edge(), geo.y_edges(b.oy));
}

/// mu on the interior of `b` (phi ghosts filled) into `b.mu`; with `SUMS`, also the box sums
/// of the Allen–Cahn area terms. `OVL = false` drops the overlap term and does not read h:
/// valid (and equal in value) only when no other box covers any site of this one.
#[inline(always)]
fn chem_pot<const NINE: bool, const OVL: bool, const SUMS: bool, A: BoxAdv>(
    b: &mut Subdomain,
    geo: &Geom,
    t: &Terms,
    adv: A,
    hg: &HRows,
) -> AreaSums {
    let s = geo.stride();
    let w = geo.w;
    let mut sums = AreaSums::default();
    let win = Window::of(b, geo);
    let (phi, mu) = (&b.phi, &mut b.mu);
    for r in 0..geo.h {
        let v = Rows::new(phi, s, w, r);
        let o = (r + PAD) * s + PAD;
        let out = &mut mu[o..][..w];
        if OVL {
            // the row's views serve the first segment; only a box across the periodic seam
            // builds a second set (slicing costs per row what a few sites of stencil cost)
            let hrow = hg.row(b.oy as usize + r);
            mu_row::<NINE, true>(&mut out[..win.n1], &v, &hrow[win.x0..], t);
            if win.n1 < w {
                let v2 = Rows::seg(phi, s, r, win.n1, w - win.n1);
                mu_row::<NINE, true>(&mut out[win.n1..], &v2, hrow, t);
            }
        } else {
            mu_row::<NINE, false>(out, &v, &[], t);
        }
        if SUMS {
            let mut smu = 0.0;
            for &x in out.iter() {
                smu += x;
            }
            let a = adv.row(r, 1.0);
            let (mut sg, mut sadv, mut sp2) = (0.0, 0.0, 0.0);
            for i in 0..w {
                let p = v.c[i];
                sg += g_area(p);
                sadv -= a.at(&v, i);
                sp2 += p * p;
            }
            sadv += a.closed_sum(v.c);
            sums.mu += smu;
            sums.g += sg;
            sums.adv += sadv;
            sums.p2 += sp2;
        }
    }
    sums
}

/// phi' = phi + dt (M lap mu - div(u phi)).
#[inline(always)]
fn update_ch<const NINE: bool, A: BoxAdv>(b: &mut Subdomain, geo: &Geom, k: &Coeffs, adv: A) {
    let s = geo.stride();
    let w = geo.w;
    let (dt, m) = (k.dt, k.terms.m);
    let (phi, mu, next) = (&b.phi, &b.mu, &mut b.next);
    for r in 0..geo.h {
        let a = adv.row(r, 1.0);
        let p = Rows::new(phi, s, w, r);
        let q = Rows::new(mu, s, w, r);
        let o = (r + PAD) * s + PAD;
        let out = &mut next[o..][..w];
        for i in 0..w {
            let rhs = -a.at(&p, i) + m * q.lap::<NINE>(i);
            out[i] = p.c[i] + dt * rhs;
        }
        a.close_edges(out, p.c, dt);
    }
}

/// phi' = phi + dt (-M (mu + cp phi + lam g(phi)) - div(u phi)).
#[inline(always)]
fn update_ac<A: BoxAdv>(b: &mut Subdomain, geo: &Geom, k: &Coeffs, adv: A, sums: AreaSums) {
    let s = geo.stride();
    let w = geo.w;
    let (dt, m) = (k.dt, k.terms.m);
    let (cp, lam, flat) = k.terms.area_coeffs(&sums, geo.w * geo.h);
    let (phi, mu, next) = (&b.phi, &b.mu, &mut b.next);
    for r in 0..geo.h {
        let a = adv.row(r, 1.0);
        let v = Rows::new(phi, s, w, r);
        let o = (r + PAD) * s + PAD;
        let mu = &mu[o..][..w];
        let out = &mut next[o..][..w];
        for i in 0..w {
            let p = v.c[i];
            let g = if flat { 1.0 } else { g_area(p) };
            let rhs = -a.at(&v, i) - m * (mu[i] + cp * p + lam * g);
            out[i] = p + dt * rhs;
        }
        a.close_edges(out, v.c, dt);
    }
}

/// One explicit-Euler step of one box.
#[inline(always)]
pub(crate) fn step<const NINE: bool, A: BoxAdv>(
    b: &mut Subdomain,
    geo: &Geom,
    k: &Coeffs,
    adv: A,
    hg: &HRows,
) {
    let xe = geo.x_edge();
    let ye = geo.y_edges(b.oy);
    fill_ghosts(&mut b.phi, geo, xe, ye);
    match k.dynamics {
        Dynamics::CahnHilliard => {
            // unless a flow solve's force gather left mu of this state and this h
            if !b.mu_fresh {
                ch_mu::<NINE>(b, geo, &k.terms, hg);
            }
            update_ch::<NINE, A>(b, geo, k, adv);
        }
        Dynamics::AllenCahn => {
            let sums = if b.alone {
                chem_pot::<NINE, false, true, A>(b, geo, &k.terms, adv, hg)
            } else {
                chem_pot::<NINE, true, true, A>(b, geo, &k.terms, adv, hg)
            };
            update_ac::<A>(b, geo, k, adv, sums);
        }
    }
    std::mem::swap(&mut b.phi, &mut b.next);
}

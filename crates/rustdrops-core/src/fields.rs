//! Shared global fields gathered from all boxes before the boxes move: h = sum_i phi_i^2, stored
//! in row bands so that the workers of a multi-threaded step can each build some, and read by
//! the kernels through a window ([`HRows::row`]).

use crate::subdomain::{Geom, Subdomain};

/// The global h (L x Lx), as consecutive bands of `band_rows` rows (separate arrays; one band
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
    if crate::integrate::use_avx2() {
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

/// Where a box's window starts in the global x, and how many of its columns come before the
/// periodic seam ([0, n1) then [n1, w)).
#[derive(Clone, Copy)]
pub(crate) struct Window {
    pub x0: usize,
    pub n1: usize,
}

impl Window {
    #[inline(always)]
    pub fn of(b: &Subdomain, geo: &Geom) -> Self {
        let x0 = b.gx0(geo);
        Window {
            x0,
            n1: geo.w.min(geo.lx - x0),
        }
    }

    /// The one or two column ranges [c0, c1) of a box row of width `w` and the global row
    /// `grow` (of h) read from its column c0 on.
    #[inline(always)]
    pub fn segments(self, grow: &[f64], w: usize) -> impl Iterator<Item = (usize, usize, &[f64])> {
        std::iter::once((0, self.n1, &grow[self.x0..]))
            .chain((self.n1 < w).then_some((self.n1, w, grow)))
    }
}

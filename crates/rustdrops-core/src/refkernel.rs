//! A tight reference kernel to measure the engine step against: one explicit Cahn–Hilliard
//! update of N independent padded boxes, written as a C programmer would (one loop for mu over
//! the interior plus a one-site ring, one loop for the update), given a fixed h, with no ghost
//! filling, no recentring, no health checks and no sampling. Same equations, 5-point Laplacian,
//! central-2 advection, f64. Only for benchmarks: it is not part of the simulation.

use rayon::prelude::*;
use std::time::Instant;

/// Constants as in the default scene (d = 0.5).
const ALPHA: f64 = 0.1;
const KAPPA: f64 = 0.2;
const EPS: f64 = 0.05;
const M: f64 = 0.1;
const DT: f64 = 0.5;
const PHI0: f64 = 2.0;

struct RefBox {
    phi: Vec<f64>,
    next: Vec<f64>,
    mu: Vec<f64>,
    /// h on the padded box (fixed)
    h: Vec<f64>,
}

/// One step of one box, with the same AVX2 dispatch as the engine's kernel (fair comparison).
fn ref_step(b: &mut RefBox, w: usize, hh: usize, vy: &[f64]) {
    #[cfg(target_arch = "x86_64")]
    if crate::integrate::use_avx2() {
        // SAFETY: `use_avx2` checked that the CPU has AVX2; same safe code compiled for AVX2.
        unsafe { ref_step_avx2(b, w, hh, vy) };
        return;
    }
    ref_step_any(b, w, hh, vy);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn ref_step_avx2(b: &mut RefBox, w: usize, hh: usize, vy: &[f64]) {
    ref_step_any(b, w, hh, vy);
}

/// One step of one box; `s` = w + 4 is the stride, ghosts are two sites wide.
#[inline(always)]
fn ref_step_any(b: &mut RefBox, w: usize, hh: usize, vy: &[f64]) {
    let s = w + 4;
    let (h1, h2, e2) = (1.5 * PHI0, 0.5 * PHI0 * PHI0, 2.0 * EPS);
    // mu on rows/cols -1..=w (ring of one), from phi with two ghost layers
    for r in 1..hh + 3 {
        let i = r * s + 1;
        let n = w + 2;
        let c = &b.phi[i..][..n];
        let l = &b.phi[i - 1..][..n];
        let rr = &b.phi[i + 1..][..n];
        let u = &b.phi[i - s..][..n];
        let d = &b.phi[i + s..][..n];
        let hl = &b.h[i..][..n];
        let out = &mut b.mu[i..][..n];
        for k in 0..n {
            let p = c[k];
            let lap = (u[k] + d[k]) + (l[k] + rr[k]) - 4.0 * p;
            out[k] = ALPHA * p * (p * p - h1 * p + h2) - KAPPA * lap + e2 * p * (hl[k] - p * p);
        }
    }
    for r in 2..hh + 2 {
        let i = r * s + 2;
        let v = vy[r - 2];
        let c = &b.phi[i..][..w];
        let l = &b.phi[i - 1..][..w];
        let rr = &b.phi[i + 1..][..w];
        let mc = &b.mu[i..][..w];
        let ml = &b.mu[i - 1..][..w];
        let mr = &b.mu[i + 1..][..w];
        let mu_ = &b.mu[i - s..][..w];
        let md = &b.mu[i + s..][..w];
        let out = &mut b.next[i..][..w];
        for k in 0..w {
            let lap = (mu_[k] + md[k]) + (ml[k] + mr[k]) - 4.0 * mc[k];
            out[k] = c[k] + DT * (-v * 0.5 * (rr[k] - l[k]) + M * lap);
        }
    }
    std::mem::swap(&mut b.phi, &mut b.next);
}

/// Steps between restarts from the initial state (untimed): with h fixed, the overlap term
/// 2 eps p (h - p^2) turns anti-diffusive wherever p grows above its initial value, and the
/// scene overflows to inf after 50-100 steps; restarting keeps every timed step on finite,
/// physical values (the speed of the arithmetic does not depend on them, but a benchmark of
/// garbage is not a benchmark).
const RESTART_EVERY: usize = 40;

/// Run `steps` reference steps on `n` boxes of `w` x `h` interior sites on a pool of `threads`
/// threads (0 = rayon's default); returns the wall time in seconds of the stepping alone.
/// Site-updates per second = n w h steps / seconds.
pub fn reference_seconds(n: usize, w: usize, h: usize, steps: usize, threads: usize) -> f64 {
    run_reference(n, w, h, steps, threads).0
}

/// [`reference_seconds`] and the boxes' largest |phi| at the end (a check that the timed
/// steps stayed finite).
fn run_reference(n: usize, w: usize, h: usize, steps: usize, threads: usize) -> (f64, f64) {
    let s = w + 4;
    let len = s * (h + 4);
    let rad = (w.min(h) as f64) / 4.0;
    let mut boxes: Vec<RefBox> = (0..n)
        .map(|i| {
            let mut phi = vec![0.0; len];
            for r in 0..h + 4 {
                for c in 0..s {
                    let (x, y) = (c as f64 - s as f64 / 2.0, r as f64 - (h + 4) as f64 / 2.0);
                    let inside = (x * x + y * y).sqrt() < rad + (i % 3) as f64;
                    phi[r * s + c] = if inside { PHI0 } else { 0.04 };
                }
            }
            let hfield = phi.iter().map(|p| p * p + 0.01).collect();
            RefBox {
                next: phi.clone(),
                mu: vec![0.0; len],
                phi,
                h: hfield,
            }
        })
        .collect();
    let start: Vec<Vec<f64>> = boxes.iter().map(|b| b.phi.clone()).collect();
    let vy: Vec<f64> = (0..h).map(|r| 1e-4 * r as f64).collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    pool.install(|| {
        // warm-up
        boxes.par_iter_mut().for_each(|b| ref_step(b, w, h, &vy));
        let mut elapsed = 0.0;
        let mut left = steps;
        while left > 0 {
            for (b, p) in boxes.iter_mut().zip(&start) {
                b.phi.copy_from_slice(p);
            }
            let chunk = left.min(RESTART_EVERY);
            let t0 = Instant::now();
            for _ in 0..chunk {
                boxes.par_iter_mut().for_each(|b| ref_step(b, w, h, &vy));
            }
            elapsed += t0.elapsed().as_secs_f64();
            left -= chunk;
        }
        std::hint::black_box(&boxes);
        // (NaN counts as infinite: f64::max alone would skip it)
        let big = boxes
            .iter()
            .flat_map(|b| b.phi.iter())
            .map(|p| {
                if p.is_finite() {
                    p.abs()
                } else {
                    f64::INFINITY
                }
            })
            .fold(0.0, f64::max);
        (elapsed, big)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn uniform_box(w: usize, h: usize, p: f64) -> RefBox {
        let len = (w + 4) * (h + 4);
        RefBox {
            phi: vec![p; len],
            next: vec![p; len],
            mu: vec![0.0; len],
            h: vec![p * p; len],
        }
    }

    #[test]
    fn reference_kernel_keeps_a_uniform_state_and_moves_a_disc() {
        let (w, h) = (16, 12);
        let still = vec![0.0; h];
        // uniform phi, no flow: lap phi = 0 and mu is uniform, so lap mu = 0 exactly
        let mut b = uniform_box(w, h, 0.7);
        for _ in 0..5 {
            ref_step(&mut b, w, h, &still);
        }
        assert!(b.phi.iter().all(|&p| p == 0.7));
        // a disc relaxes: the interior changes and stays finite and bounded
        let mut b = uniform_box(w, h, 0.0);
        let s = w + 4;
        for r in 0..h + 4 {
            for c in 0..s {
                let (x, y) = (c as f64 - s as f64 / 2.0, r as f64 - (h + 4) as f64 / 2.0);
                if x * x + y * y < 16.0 {
                    b.phi[r * s + c] = PHI0;
                }
            }
        }
        let start = b.phi.clone();
        let flow: Vec<f64> = (0..h).map(|r| 1e-3 * r as f64).collect();
        for _ in 0..5 {
            ref_step(&mut b, w, h, &flow);
        }
        assert!(b.phi != start);
        assert!(b.phi.iter().all(|p| p.is_finite() && p.abs() < 2.0 * PHI0));
        assert!(reference_seconds(3, 16, 16, 5, 1) > 0.0);
        // a long timed run stays finite and physical (it restarts every RESTART_EVERY steps)
        let (t, big) = run_reference(3, 32, 32, 500, 1);
        assert!(t > 0.0 && big < 2.0 * PHI0, "max |phi| {big}");
    }
}

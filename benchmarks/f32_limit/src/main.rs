//! Upper limit of lever 2 of issue 12 (f32 fields instead of f64), measured on a standalone copy
//! of the project's tight reference kernel (crates/rustdrops-core/src/refkernel.rs), written once
//! generic over the storage float `S` (phi, mu, h) and the arithmetic float `T`:
//!   f64 = <f64, f64>  (the same computation as refkernel.rs, same operation order)
//!   f32 = <f32, f32>
//!   mix = <f32, f64>  (f32 storage, converted to f64 on load, f64 arithmetic, rounded on store)
//! Not part of the engine; std only.
//!
//! Usage: f32_limit speed [rounds] [seconds_per_measurement]
//!        f32_limit error [t_end]
//!        f32_limit all

use std::ops::{Add, Mul, Neg, Sub};
use std::time::Instant;

/// Constants as in the default scene (d = 0.5), as refkernel.rs.
const ALPHA: f64 = 0.1;
const KAPPA: f64 = 0.2;
const EPS: f64 = 0.05;
const M: f64 = 0.1;
const DT: f64 = 0.5;
const PHI0: f64 = 2.0;

// ---------------------------------------------------------------------------------------------
// float abstraction

pub trait Real:
    Copy + Default + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self>
{
    fn c(x: f64) -> Self;
    fn f64(self) -> f64;
}
impl Real for f64 {
    #[inline(always)]
    fn c(x: f64) -> f64 {
        x
    }
    #[inline(always)]
    fn f64(self) -> f64 {
        self
    }
}
impl Real for f32 {
    #[inline(always)]
    fn c(x: f64) -> f32 {
        x as f32
    }
    #[inline(always)]
    fn f64(self) -> f64 {
        self as f64
    }
}

/// Conversion between storage and arithmetic types (identity when they are equal).
pub trait Cv<T> {
    fn cv(self) -> T;
}
impl Cv<f64> for f64 {
    #[inline(always)]
    fn cv(self) -> f64 {
        self
    }
}
impl Cv<f32> for f32 {
    #[inline(always)]
    fn cv(self) -> f32 {
        self
    }
}
impl Cv<f64> for f32 {
    #[inline(always)]
    fn cv(self) -> f64 {
        self as f64
    }
}
impl Cv<f32> for f64 {
    #[inline(always)]
    fn cv(self) -> f32 {
        self as f32
    }
}

// ---------------------------------------------------------------------------------------------
// box and kernel

pub struct RefBox<S> {
    phi: Vec<S>,
    next: Vec<S>,
    mu: Vec<S>,
    /// h on the padded box (fixed)
    h: Vec<S>,
}

#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Isa {
    /// baseline x86-64 (SSE2), no target feature
    Base,
    Avx2,
    Avx512,
}

impl Isa {
    fn name(self) -> &'static str {
        match self {
            Isa::Base => "sse2",
            Isa::Avx2 => "avx2",
            Isa::Avx512 => "avx512f",
        }
    }
    fn available(self) -> bool {
        match self {
            Isa::Base => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }
}

/// Which update: the refkernel form, or the flux form (fluxes per face computed once and applied
/// with opposite signs to the two neighbours).
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Form {
    Ref,
    Flux,
}

/// One step of one box, dispatched as refkernel.rs does (AVX2 when the CPU has it, if asked).
/// `OVL` = include the overlap term 2 eps p (h - p^2) (fixed h field).
#[inline(never)]
fn step<S, T, const OVL: bool>(b: &mut RefBox<S>, w: usize, hh: usize, vy: &[T], isa: Isa, form: Form)
where
    S: Real + Cv<T>,
    T: Real + Cv<S>,
{
    #[cfg(target_arch = "x86_64")]
    match isa {
        Isa::Avx2 if is_x86_feature_detected!("avx2") => {
            // SAFETY: the CPU has AVX2 (checked just above); the callee is the same safe code
            // compiled with AVX2 enabled.
            unsafe { step_avx2::<S, T, OVL>(b, w, hh, vy, form) };
            return;
        }
        Isa::Avx512 if is_x86_feature_detected!("avx512f") => {
            // SAFETY: the CPU has AVX-512F (checked just above); same safe code, AVX-512F enabled.
            unsafe { step_avx512::<S, T, OVL>(b, w, hh, vy, form) };
            return;
        }
        Isa::Base => {}
        _ => panic!("{isa:?} not available on this CPU"),
    }
    step_any::<S, T, OVL>(b, w, hh, vy, form);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn step_avx2<S, T, const OVL: bool>(b: &mut RefBox<S>, w: usize, hh: usize, vy: &[T], form: Form)
where
    S: Real + Cv<T>,
    T: Real + Cv<S>,
{
    step_any::<S, T, OVL>(b, w, hh, vy, form);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn step_avx512<S, T, const OVL: bool>(b: &mut RefBox<S>, w: usize, hh: usize, vy: &[T], form: Form)
where
    S: Real + Cv<T>,
    T: Real + Cv<S>,
{
    step_any::<S, T, OVL>(b, w, hh, vy, form);
}

#[inline(always)]
fn step_any<S, T, const OVL: bool>(b: &mut RefBox<S>, w: usize, hh: usize, vy: &[T], form: Form)
where
    S: Real + Cv<T>,
    T: Real + Cv<S>,
{
    mu_pass::<S, T, OVL>(b, w, hh);
    match form {
        Form::Ref => update_ref::<S, T>(b, w, hh, vy),
        Form::Flux => update_flux::<S, T>(b, w, hh, vy),
    }
    std::mem::swap(&mut b.phi, &mut b.next);
}

/// mu on rows/cols -1..=w (ring of one), from phi with two ghost layers; `s` = w + 4.
#[inline(always)]
fn mu_pass<S, T, const OVL: bool>(b: &mut RefBox<S>, w: usize, hh: usize)
where
    S: Real + Cv<T>,
    T: Real + Cv<S>,
{
    let s = w + 4;
    let (alpha, kappa, four) = (T::c(ALPHA), T::c(KAPPA), T::c(4.0));
    let (h1, h2, e2) = (T::c(1.5 * PHI0), T::c(0.5 * PHI0 * PHI0), T::c(2.0 * EPS));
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
            let p: T = c[k].cv();
            let lap = (u[k].cv() + d[k].cv()) + (l[k].cv() + rr[k].cv()) - four * p;
            let m = alpha * p * (p * p - h1 * p + h2) - kappa * lap;
            out[k] = if OVL {
                let hk: T = hl[k].cv();
                (m + e2 * p * (hk - p * p)).cv()
            } else {
                m.cv()
            };
        }
    }
}

/// phi_new = phi + dt (-v 0.5 (phi_r - phi_l) + M lap mu), as refkernel.rs.
#[inline(always)]
fn update_ref<S, T>(b: &mut RefBox<S>, w: usize, hh: usize, vy: &[T])
where
    S: Real + Cv<T>,
    T: Real + Cv<S>,
{
    let s = w + 4;
    let (dt, mm, four, half) = (T::c(DT), T::c(M), T::c(4.0), T::c(0.5));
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
            let lap = (mu_[k].cv() + md[k].cv()) + (ml[k].cv() + mr[k].cv()) - four * mc[k].cv();
            let pc: T = c[k].cv();
            let dphi: T = rr[k].cv() - l[k].cv();
            out[k] = (pc + dt * (-v * half * dphi + mm * lap)).cv();
        }
    }
}

/// Same update in flux form: F_{i+1/2} = dt (M (mu_{i+1} - mu_i) - v 0.5 (phi_i + phi_{i+1}))
/// per x face and dt M (mu_{j+1} - mu_j) per y face, each computed once;
/// phi_new = phi + ((Fx_{i+1/2} - Fx_{i-1/2}) + (Fy_{j+1/2} - Fy_{j-1/2})).
/// With periodic ghosts the two boundary faces get bitwise equal fluxes, so the increments sum
/// to zero up to the rounding of the two differences and of the final sum.
fn update_flux<S, T>(b: &mut RefBox<S>, w: usize, hh: usize, vy: &[T])
where
    S: Real + Cv<T>,
    T: Real + Cv<S>,
{
    let s = w + 4;
    let (dtm, dt, half) = (T::c(DT * M), T::c(DT), T::c(0.5));
    let mut fx = vec![T::default(); w + 1];
    let mut fy_lo = vec![T::default(); w];
    let mut fy_hi = vec![T::default(); w];
    // faces between row 1 (ring) and row 2 (first interior row)
    for k in 0..w {
        let i = 2 * s + 2 + k;
        fy_lo[k] = dtm * (b.mu[i].cv() - b.mu[i - s].cv());
    }
    for r in 2..hh + 2 {
        let i = r * s + 2;
        let v = vy[r - 2];
        // x faces between columns k-1 and k, k = 0..=w (interior columns 0..w-1)
        for k in 0..=w {
            let a = i + k - 1;
            let pa: T = b.phi[a].cv();
            let pb: T = b.phi[a + 1].cv();
            let ma: T = b.mu[a].cv();
            let mb: T = b.mu[a + 1].cv();
            fx[k] = dtm * (mb - ma) - dt * v * half * (pa + pb);
        }
        for k in 0..w {
            fy_hi[k] = dtm * (b.mu[i + s + k].cv() - b.mu[i + k].cv());
        }
        for k in 0..w {
            let pc: T = b.phi[i + k].cv();
            b.next[i + k] = (pc + ((fx[k + 1] - fx[k]) + (fy_hi[k] - fy_lo[k]))).cv();
        }
        std::mem::swap(&mut fy_lo, &mut fy_hi);
    }
}

/// Periodic fill of the two ghost layers of phi (interior w x hh).
fn fill_periodic<S: Copy>(phi: &mut [S], w: usize, hh: usize) {
    let s = w + 4;
    for r in 2..hh + 2 {
        let row = r * s;
        for g in 0..2 {
            phi[row + g] = phi[row + g + w]; // cols 0,1 <- w, w+1
            phi[row + w + 2 + g] = phi[row + 2 + g]; // cols w+2, w+3 <- 2, 3
        }
    }
    for g in 0..2 {
        phi.copy_within((g + hh) * s..(g + hh + 1) * s, g * s); // rows 0,1 <- hh, hh+1
        phi.copy_within((2 + g) * s..(3 + g) * s, (hh + 2 + g) * s); // rows hh+2.. <- 2, 3
    }
}

// ---------------------------------------------------------------------------------------------
// speed

/// The boxes of refkernel.rs::reference_seconds, in storage type S.
fn make_boxes<S: Real>(n: usize, w: usize, h: usize) -> Vec<RefBox<S>> {
    let s = w + 4;
    let len = s * (h + 4);
    let rad = (w.min(h) as f64) / 4.0;
    (0..n)
        .map(|i| {
            let mut phi = vec![0.0f64; len];
            for r in 0..h + 4 {
                for c in 0..s {
                    let (x, y) = (c as f64 - s as f64 / 2.0, r as f64 - (h + 4) as f64 / 2.0);
                    let inside = (x * x + y * y).sqrt() < rad + (i % 3) as f64;
                    phi[r * s + c] = if inside { PHI0 } else { 0.04 };
                }
            }
            let hfield: Vec<S> = phi.iter().map(|p| S::c(p * p + 0.01)).collect();
            let phi: Vec<S> = phi.iter().map(|&p| S::c(p)).collect();
            RefBox { next: phi.clone(), mu: vec![S::default(); len], phi, h: hfield }
        })
        .collect()
}

/// Steps between re-initialisations in the speed runs: with a fixed h the overlap term is
/// anti-diffusive inside the discs (d/dp of 2 eps p (h - p^2) = 2 eps (h - 3 p^2) < 0), and the
/// refkernel scene grows to inf/NaN between steps 50 and 100 (see `blowup`); restarting every 40
/// steps (outside the timed region) keeps every timed operation on finite, normal values.
const CHUNK: usize = 40;

/// Seconds for `steps` steps of `n` boxes of w x h, single thread (one warm-up step first), and
/// the shortest seconds per step of any 40-step chunk (the least disturbed by other jobs).
fn time_run<S, T>(n: usize, w: usize, h: usize, steps: usize, isa: Isa) -> (f64, f64)
where
    S: Real + Cv<T>,
    T: Real + Cv<S>,
{
    let mut boxes = make_boxes::<S>(n, w, h);
    let pristine: Vec<Vec<S>> = boxes.iter().map(|b| b.phi.clone()).collect();
    let vy: Vec<T> = (0..h).map(|r| T::c(1e-4 * r as f64)).collect();
    for b in boxes.iter_mut() {
        step::<S, T, true>(b, w, h, &vy, isa, Form::Ref);
    }
    let mut total = 0.0;
    let mut best = f64::INFINITY;
    let mut done = 0;
    while done < steps {
        for (b, p) in boxes.iter_mut().zip(&pristine) {
            b.phi.copy_from_slice(p);
            b.next.copy_from_slice(p);
        }
        let k = CHUNK.min(steps - done);
        let t0 = Instant::now();
        for _ in 0..k {
            for b in boxes.iter_mut() {
                step::<S, T, true>(b, w, h, &vy, isa, Form::Ref);
            }
        }
        let e = t0.elapsed().as_secs_f64();
        total += e;
        if k == CHUNK {
            best = best.min(e / k as f64);
        }
        std::hint::black_box(&boxes);
        assert!(boxes.iter().all(|b| b.phi.iter().all(|p| p.f64().is_finite())));
        done += k;
    }
    (total, best)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn speed(rounds: usize, secs: f64) {
    let n = 55;
    let isas: Vec<Isa> = [Isa::Base, Isa::Avx2, Isa::Avx512].into_iter().filter(|i| i.available()).collect();
    println!("ISAs available: {:?} (avx512f {})", isas, if Isa::Avx512.available() { "present" } else { "absent" });
    let precs = ["f64", "f32", "mix"];
    let sizes = [32usize, 48];
    // calibrate steps per measurement from one f64 run
    let mut steps = std::collections::HashMap::new();
    for &w in &sizes {
        let t = time_run::<f64, f64>(n, w, w, 80, Isa::Base).0;
        let st = ((secs / (t / 80.0) / CHUNK as f64).ceil() as usize).max(1) * CHUNK;
        steps.insert(w, st);
    }
    // rate[w][isa][prec] = list of site-updates/s
    let mut rates: Vec<Vec<Vec<Vec<f64>>>> = vec![vec![vec![vec![]; precs.len()]; isas.len()]; sizes.len()];
    let mut bestc = rates.clone();
    for round in 0..rounds {
        for (si, &w) in sizes.iter().enumerate() {
            let st = steps[&w];
            for (ii, &isa) in isas.iter().enumerate() {
                // rotate the precision order per round so none always runs first
                for j in 0..precs.len() {
                    let pi = (j + round) % precs.len();
                    let (t, tb) = match pi {
                        0 => time_run::<f64, f64>(n, w, w, st, isa),
                        1 => time_run::<f32, f32>(n, w, w, st, isa),
                        _ => time_run::<f32, f64>(n, w, w, st, isa),
                    };
                    rates[si][ii][pi].push((n * w * w * st) as f64 / t);
                    bestc[si][ii][pi].push((n * w * w) as f64 / tb);
                }
            }
        }
        eprintln!("round {}/{} done", round + 1, rounds);
    }
    println!("\n{n} boxes, single thread, median of {rounds} interleaved rounds (min..max in brackets), site-updates/s:\n");
    println!("ratios: median of the per-round paired ratios (ratio of the best rates in brackets)\n");
    println!("| box | ISA | f64 | f32 | f32 store / f64 math | f32/f64 | mix/f64 |");
    println!("|---|---|---|---|---|---|---|");
    for (si, &w) in sizes.iter().enumerate() {
        for (ii, &isa) in isas.iter().enumerate() {
            let mut med = [0.0; 3];
            let mut cells = vec![];
            for pi in 0..3 {
                let mut v = rates[si][ii][pi].clone();
                med[pi] = median(&mut v);
                let (lo, hi) = (v[0], v[v.len() - 1]);
                cells.push(format!("{:.3e} [{:.2e}..{:.2e}]", med[pi], lo, hi));
            }
            // ratios paired within a round (same machine load), then the median over rounds
            let pair = |a: usize| -> f64 {
                let mut r: Vec<f64> = rates[si][ii][a].iter().zip(&rates[si][ii][0]).map(|(x, y)| x / y).collect();
                median(&mut r)
            };
            let best = |a: usize| -> f64 {
                let mx = |v: &Vec<f64>| v.iter().cloned().fold(0.0, f64::max);
                mx(&rates[si][ii][a]) / mx(&rates[si][ii][0])
            };
            let r32 = [pair(1), best(1)];
            let rmx = [pair(2), best(2)];
            println!(
                "| {w}x{w} | {} | {} | {} | {} | {:.2} ({:.2}) | {:.2} ({:.2}) |",
                isa.name(),
                cells[0],
                cells[1],
                cells[2],
                r32[0],
                r32[1],
                rmx[0],
                rmx[1]
            );
        }
    }
    println!("\nbest 40-step chunk over all rounds (least disturbed), site-updates/s:\n");
    println!("| box | ISA | f64 | f32 | f32 store / f64 math | f32/f64 | mix/f64 |");
    println!("|---|---|---|---|---|---|---|");
    for (si, &w) in sizes.iter().enumerate() {
        for (ii, &isa) in isas.iter().enumerate() {
            let b: Vec<f64> = (0..3).map(|pi| bestc[si][ii][pi].iter().cloned().fold(0.0, f64::max)).collect();
            println!("| {w}x{w} | {} | {:.3e} | {:.3e} | {:.3e} | {:.2} | {:.2} |", isa.name(), b[0], b[1], b[2], b[1] / b[0], b[2] / b[0]);
        }
    }
    println!("\nsteps per measurement: 32x32 {}, 48x48 {}", steps[&32], steps[&48]);
}

// ---------------------------------------------------------------------------------------------
// error of one isolated periodic droplet

const L: usize = 32;

struct Diag {
    mass: f64,
    area: f64,
    /// unwrapped centroid x (interior coordinates)
    x: f64,
}

fn diag<S: Real>(phi: &[S], x_prev: Option<f64>) -> Diag {
    let s = L + 4;
    let (mut mass, mut area, mut re, mut im) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for r in 0..L {
        for c in 0..L {
            let p = phi[(r + 2) * s + c + 2].f64();
            mass += p;
            area += p * p;
            let th = 2.0 * std::f64::consts::PI * c as f64 / L as f64;
            re += p * th.cos();
            im += p * th.sin();
        }
    }
    let xw = im.atan2(re) * L as f64 / (2.0 * std::f64::consts::PI); // in (-L/2, L/2]
    let x = match x_prev {
        None => xw.rem_euclid(L as f64),
        Some(xp) => {
            let mut d = xw - xp.rem_euclid(L as f64);
            d -= (d / L as f64).round() * L as f64;
            xp + d
        }
    };
    Diag { mass, area: area / (PHI0 * PHI0), x }
}

fn initial_state() -> Vec<f64> {
    // phi = phi0/2 (1 - tanh((r - R)/xi)), xi = sqrt(2 kappa / alpha) = 2 (params.rs convention,
    // the exact 1d equilibrium of this free energy), R = 8, centre (16, 16) of the 32x32 interior.
    let xi = (2.0 * KAPPA / ALPHA).sqrt();
    assert!((xi - 2.0).abs() < 1e-12 && (ALPHA * xi * xi / 2.0 - KAPPA).abs() < 1e-15);
    let s = L + 4;
    let mut phi = vec![0.0; s * s];
    for r in 0..L {
        for c in 0..L {
            let (x, y) = (c as f64 - 16.0, r as f64 - 16.0);
            let rad = (x * x + y * y).sqrt();
            phi[(r + 2) * s + c + 2] = 0.5 * PHI0 * (1.0 - ((rad - 8.0) / xi).tanh());
        }
    }
    phi
}

struct RunOut {
    name: String,
    /// (t, mass drift, area, x)
    at: Vec<(f64, f64, f64, f64)>,
    /// phi (interior, f64) at each checkpoint
    snaps: Vec<Vec<f64>>,
    v_last_half: f64,
    secs: f64,
}

fn run_droplet<S, T>(name: &str, t_end: f64, form: Form, isa: Isa) -> RunOut
where
    S: Real + Cv<T>,
    T: Real + Cv<S>,
{
    let s = L + 4;
    let init = initial_state();
    let phi: Vec<S> = init.iter().map(|&p| S::c(p)).collect();
    let mut b = RefBox { next: phi.clone(), mu: vec![S::default(); s * s], h: vec![S::default(); s * s], phi };
    let vy: Vec<T> = vec![T::c(1e-3); L];
    let steps_total = (t_end / DT).round() as u64;
    let sample_every = 200u64; // 100 time units: the drop drifts 0.1 site between samples
    let mut checkpoints: Vec<u64> = vec![];
    let mut t = 1e3;
    while t <= t_end * 1.0000001 {
        checkpoints.push((t / DT).round() as u64);
        t *= 10.0;
    }
    if checkpoints.last() != Some(&steps_total) {
        checkpoints.push(steps_total);
    }
    let half_step = steps_total / 2;
    let d0 = diag(&b.phi, None);
    let (m0, mut x) = (d0.mass, d0.x);
    let mut x_half = f64::NAN;
    let mut at = vec![(0.0, 0.0, d0.area, d0.x)];
    let mut snaps = vec![];
    let t0 = Instant::now();
    let mut done = 0u64;
    let mut ci = 0;
    while done < steps_total {
        let next_cp = checkpoints[ci];
        let chunk = sample_every.min(next_cp - done).min(if done < half_step { half_step - done } else { u64::MAX });
        for _ in 0..chunk {
            fill_periodic(&mut b.phi, L, L);
            step::<S, T, false>(&mut b, L, L, &vy, isa, form);
        }
        done += chunk;
        let d = diag(&b.phi, Some(x));
        x = d.x;
        if done == half_step {
            x_half = x;
        }
        if done == next_cp {
            at.push((done as f64 * DT, d.mass / m0 - 1.0, d.area, d.x));
            let mut sn = Vec::with_capacity(L * L);
            for r in 0..L {
                for c in 0..L {
                    sn.push(b.phi[(r + 2) * s + c + 2].f64());
                }
            }
            snaps.push(sn);
            ci += 1;
        }
    }
    let secs = t0.elapsed().as_secs_f64();
    let v_last_half = (x - x_half) / ((steps_total - half_step) as f64 * DT);
    RunOut { name: name.to_string(), at, snaps, v_last_half, secs }
}

fn error(t_end: f64) {
    let isa = if Isa::Avx2.available() { Isa::Avx2 } else { Isa::Base };
    println!("isolated droplet, periodic 32x32, R = 8, xi = 2, v = 1e-3 in x, dt = 0.5, no overlap term, t_end = {t_end:e}, ISA {}", isa.name());
    let runs = vec![
        run_droplet::<f64, f64>("f64", t_end, Form::Ref, isa),
        run_droplet::<f32, f32>("f32", t_end, Form::Ref, isa),
        run_droplet::<f32, f64>("f32 store/f64 math", t_end, Form::Ref, isa),
        run_droplet::<f64, f64>("f64 flux", t_end, Form::Flux, isa),
        run_droplet::<f32, f32>("f32 flux", t_end, Form::Flux, isa),
    ];
    for r in &runs {
        eprintln!("{}: {:.1} s", r.name, r.secs);
    }
    let base = &runs[0];
    let times: Vec<f64> = base.at.iter().skip(1).map(|a| a.0).collect();
    println!("\nmass drift sum(phi)(t)/sum(phi)(0) - 1:\n");
    print!("| variant |");
    for t in &times {
        print!(" t = {t:.0e} |");
    }
    println!("\n|---|{}", "---|".repeat(times.len()));
    for r in &runs {
        print!("| {} |", r.name);
        for a in r.at.iter().skip(1) {
            print!(" {:+.2e} |", a.1);
        }
        println!();
    }
    println!("\nversus f64 (refkernel form), at each time: rel. diff of body area sum(phi^2)/phi0^2 | centroid x diff (sites) | max |phi - phi_f64|:\n");
    print!("| variant |");
    for t in &times {
        print!(" t = {t:.0e} |");
    }
    println!("\n|---|{}", "---|".repeat(times.len()));
    for r in runs.iter().skip(1) {
        print!("| {} |", r.name);
        for (k, a) in r.at.iter().skip(1).enumerate() {
            let b = &base.at[k + 1];
            let maxd = r.snaps[k].iter().zip(&base.snaps[k]).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
            print!(" {:+.1e} / {:+.1e} / {:.1e} |", a.2 / b.2 - 1.0, a.3 - b.3, maxd);
        }
        println!();
    }
    println!("\nbody area and mean velocity over the last half:\n");
    println!("| variant | area(0) | area(end) | v_last_half | v rel. diff vs f64 | run time s |");
    println!("|---|---|---|---|---|---|");
    for r in &runs {
        println!(
            "| {} | {:.6} | {:.9} | {:.10e} | {:+.2e} | {:.1} |",
            r.name,
            r.at[0].2,
            r.at.last().unwrap().2,
            r.v_last_half,
            r.v_last_half / base.v_last_half - 1.0,
            r.secs
        );
    }
    let mn = |r: &RunOut| r.snaps.last().unwrap().iter().cloned().fold(f64::INFINITY, f64::min);
    let mx = |r: &RunOut| r.snaps.last().unwrap().iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    println!("\nf64 end state: phi in [{:.6}, {:.6}], centroid x moved {:.4} sites", mn(base), mx(base), base.at.last().unwrap().3 - base.at[0].3);
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let cmd = args.get(1).map(|s| s.as_str()).unwrap_or("all");
    match cmd {
        "speed" => {
            let rounds = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(9);
            let secs = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(0.3);
            speed(rounds, secs);
        }
        "error" => {
            let t_end = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1e6);
            error(t_end);
        }
        "check" => check(),
        "bias" => bias(),
        "blowup" => {
            for w in [32usize, 48] {
                let mut b64 = make_boxes::<f64>(55, w, w);
                let mut b32 = make_boxes::<f32>(55, w, w);
                let vy64: Vec<f64> = (0..w).map(|r| 1e-4 * r as f64).collect();
                let vy32: Vec<f32> = (0..w).map(|r| (1e-4 * r as f64) as f32).collect();
                for st in 1..=2000 {
                    for b in b64.iter_mut() { step::<f64, f64, true>(b, w, w, &vy64, Isa::Avx2, Form::Ref); }
                    for b in b32.iter_mut() { step::<f32, f32, true>(b, w, w, &vy32, Isa::Avx2, Form::Ref); }
                    if st % 50 == 0 || st < 10 {
                        let m64 = b64.iter().flat_map(|b| b.phi.iter()).map(|p| p.abs()).fold(0.0f64, |a, p| if p.is_nan() || a.is_nan() { f64::NAN } else { a.max(p) });
                        let m32 = b32.iter().flat_map(|b| b.phi.iter()).map(|p| p.abs() as f64).fold(0.0f64, |a, p| if p.is_nan() || a.is_nan() { f64::NAN } else { a.max(p) });
                        let min64 = b64.iter().flat_map(|b| b.phi.iter()).map(|p| p.abs()).filter(|p| *p > 0.0).fold(f64::INFINITY, f64::min);
                        println!("w {w} step {st}: max|phi| f64 {m64:.3e} f32 {m32:.3e} min nonzero |phi| f64 {min64:.2e}");
                    }
                }
            }
        }
        _ => {
            check();
            speed(9, 0.3);
            error(1e6);
        }
    }
}

/// Sanity: f64 generic kernel on a uniform box keeps it; periodic flux/ref forms agree closely.
fn check() {
    let (w, h) = (16, 12);
    let len = (w + 4) * (h + 4);
    let mut b = RefBox { phi: vec![0.7f64; len], next: vec![0.7; len], mu: vec![0.0; len], h: vec![0.49; len] };
    let still = vec![0.0f64; h];
    for _ in 0..5 {
        step::<f64, f64, true>(&mut b, w, h, &still, Isa::Base, Form::Ref);
    }
    assert!(b.phi.iter().all(|&p| p == 0.7));
    // ref and flux forms, f64, 1000 steps of the droplet: same up to rounding
    let a = run_droplet::<f64, f64>("a", 500.0, Form::Ref, Isa::Base);
    let c = run_droplet::<f64, f64>("c", 500.0, Form::Flux, Isa::Base);
    let d = run_droplet::<f64, f64>("d", 500.0, Form::Ref, if Isa::Avx2.available() { Isa::Avx2 } else { Isa::Base });
    let diff = a.snaps[0].iter().zip(&c.snaps[0]).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
    let diff_isa = a.snaps[0].iter().zip(&d.snaps[0]).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
    println!("check: uniform box kept; ref vs flux form after 1000 steps max diff {diff:.2e}; sse2 vs avx2 {diff_isa:.1e}");
    assert!(diff < 1e-12);
}

/// Where does f32 lose mass? Run the f32-storage/f64-math droplet to t = 1e5, then for 2000
/// further steps split the store rounding sum(round_f32(y) - y), y = phi + delta in f64, into
/// sites whose update is lost entirely (round(y) == phi, delta != 0) and the rest, and by phase.
fn bias() {
    let s = L + 4;
    let init = initial_state();
    let phi: Vec<f32> = init.iter().map(|&p| p as f32).collect();
    let mut b = RefBox { next: phi.clone(), mu: vec![0.0f32; s * s], h: vec![0.0f32; s * s], phi };
    let vy = vec![1e-3f64; L];
    for _ in 0..200_000 {
        fill_periodic(&mut b.phi, L, L);
        step::<f32, f64, false>(&mut b, L, L, &vy, Isa::Avx2, Form::Ref);
    }
    let (mut lost, mut rest, mut lost_in, mut lost_out, mut n_lost, mut n_upd) = (0.0f64, 0.0f64, 0.0, 0.0, 0u64, 0u64);
    let (mut rest_in, mut rest_out) = (0.0, 0.0);
    let nsteps = 2000;
    for _ in 0..nsteps {
        fill_periodic(&mut b.phi, L, L);
        let before = b.phi.clone();
        step::<f32, f64, false>(&mut b, L, L, &vy, Isa::Avx2, Form::Ref);
        // recompute y exactly as update_ref does, in f64, from the stored f32 phi and mu
        for r in 2..L + 2 {
            for c in 2..L + 2 {
                let i = r * s + c;
                let m = |j: usize| b.mu[j] as f64;
                let lap = (m(i - s) + m(i + s)) + (m(i - 1) + m(i + 1)) - 4.0 * m(i);
                let pc = before[i] as f64;
                let y = pc + DT * (-1e-3 * 0.5 * (before[i + 1] as f64 - before[i - 1] as f64) + M * lap);
                let got = b.phi[i] as f64;
                let e = got - y;
                let inside = pc > 1.0;
                n_upd += 1;
                if got == pc && y != pc {
                    lost += e;
                    n_lost += 1;
                    if inside { lost_in += e } else { lost_out += e }
                } else {
                    rest += e;
                    if inside { rest_in += e } else { rest_out += e }
                }
            }
        }
    }
    let k = nsteps as f64;
    println!("f32 store / f64 math, t = 1e5..1e5+1e3: per step sum of store rounding errors:");
    println!("  updates lost entirely ({:.1}% of sites): {:+.3e} (inside phi>1: {:+.3e}, outside: {:+.3e})", 100.0 * n_lost as f64 / n_upd as f64, lost / k, lost_in / k, lost_out / k);
    println!("  other sites: {:+.3e} (inside {:+.3e}, outside {:+.3e})", rest / k, rest_in / k, rest_out / k);
    let m: f64 = (0..L).flat_map(|r| (0..L).map(move |c| (r, c))).map(|(r, c)| b.phi[(r + 2) * s + c + 2] as f64).sum();
    println!("  total mass {m:.4}; relative drift per time unit from the sum: {:+.3e}", (lost + rest) / k / DT / m);
}

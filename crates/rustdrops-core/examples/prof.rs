//! Profiling harness: the default dense scene (packing 0.67, d = 0.5) stepped a fixed number
//! of steps, for `perf record`.
//!
//!     cargo run --release -p rustdrops-core --example prof -- L THREADS STEPS [CHECK_EVERY]

use std::time::Instant;

use rustdrops_core::params::Params;
use rustdrops_core::{InitSpec, Simulation};

fn main() {
    let a: Vec<usize> = std::env::args()
        .skip(1)
        .map(|s| s.parse().expect("usage: prof L THREADS STEPS"))
        .collect();
    let (l, threads, steps) = (a[0], a[1], a[2] as u64);
    let init = InitSpec {
        centers: vec![],
        packing_fraction: 0.67,
        seed: 0,
        frozen: vec![],
    };
    let mut sim = Simulation::new(Params::table_s1(l), &init, threads).unwrap();
    sim.relax(50.0).unwrap();
    if let Some(&c) = a.get(3) {
        sim.set_check_every(c as u64).unwrap();
    }
    let t0 = Instant::now();
    sim.advance_n(steps).unwrap();
    let t = t0.elapsed().as_secs_f64();
    let sites = (sim.n() * sim.geom.w * sim.geom.h) as f64 * steps as f64;
    println!(
        "L={l} threads={threads} N={}: {:.3e} site-updates/s, {:.1} us/step",
        sim.n(),
        sites / t,
        1e6 * t / steps as f64
    );
}

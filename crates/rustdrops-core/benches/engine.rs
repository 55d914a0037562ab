//! Engine step rate through the public API only (so the same file also builds against older
//! revisions of the crate, to measure what a change bought): scenes at packing 0.67 (dense) and
//! 0.1 (dilute), d = 0.5, 32 x 32 boxes (or only L = $BENCH_L at 0.67); medians of 7 repeats
//! of 100 steps; threads from $BENCH_THREADS (default 1).
//!
//!     cargo bench -p rustdrops-core --bench engine

use std::time::Instant;

use rustdrops_core::params::Params;
use rustdrops_core::{InitSpec, Simulation};

fn params(l: usize) -> Params {
    // Table S1 at d = 0.5: dt = 0.5, 32-site boxes, imposed flow, explicit Euler
    Params::table_s1(l)
}

fn main() {
    let threads: usize = std::env::var("BENCH_THREADS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let scenes: Vec<(usize, f64)> = match std::env::var("BENCH_L").ok().and_then(|s| s.parse().ok())
    {
        Some(l) => vec![(l, 0.67)],
        None => vec![(128, 0.67), (128, 0.1)],
    };
    for (l, pf) in scenes {
        let init = InitSpec {
            centers: vec![],
            packing_fraction: pf,
            seed: 0,
            frozen: vec![],
        };
        let mut sim = Simulation::new(params(l), &init, threads).unwrap();
        sim.relax(5.0).unwrap();
        let sites = (sim.n() * sim.geom.w * sim.geom.h) as f64 * 100.0;
        let mut t: Vec<f64> = (0..7)
            .map(|_| {
                let t0 = Instant::now();
                sim.advance_n(100).unwrap();
                t0.elapsed().as_secs_f64()
            })
            .collect();
        t.sort_by(|a, b| a.partial_cmp(b).unwrap());
        println!(
            "L={l} packing={pf} N={} threads={threads}: {:.3e} site-updates/s (median)",
            sim.n(),
            sites / t[3]
        );
    }
}

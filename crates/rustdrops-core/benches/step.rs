//! Kernel benchmark without extra dependencies (criterion is not vendored here; this is a plain
//! `harness = false` bench): the engine step of the default scene (L = 128, packing 0.67,
//! d = 0.5, 32 x 32 boxes) against the tight reference kernel on the same boxes, on 1 and 2
//! threads, medians of interleaved repeats.
//!
//!     cargo bench -p rustdrops-core --bench step

use std::time::Instant;

use rustdrops_core::params::Params;
use rustdrops_core::refkernel::reference_seconds;
use rustdrops_core::{InitSpec, Simulation};

fn params(l: usize) -> Params {
    Params::table_s1(l)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

fn main() {
    let steps = 200u64;
    for l in [128usize, 512] {
        for threads in [1usize, 2] {
            let init = InitSpec {
                centers: vec![],
                packing_fraction: 0.67,
                seed: 0,
                frozen: vec![],
            };
            let mut sim = Simulation::new(params(l), &init, threads).unwrap();
            sim.relax(5.0).unwrap();
            let n = sim.n();
            let (w, h) = (sim.geom.w, sim.geom.h);
            let (mut te, mut tr) = (vec![], vec![]);
            for _ in 0..5 {
                let t0 = Instant::now();
                sim.advance_n(steps).unwrap();
                te.push(t0.elapsed().as_secs_f64());
                tr.push(reference_seconds(n, w, h, steps as usize, threads));
            }
            let sites = (n * w * h) as f64 * steps as f64;
            let (e, r) = (sites / median(te), sites / median(tr));
            println!(
                "L={l} threads={threads} N={n}: engine {e:.3e} site-updates/s, reference {r:.3e}, fraction {:.2}",
                e / r
            );
        }
    }
}

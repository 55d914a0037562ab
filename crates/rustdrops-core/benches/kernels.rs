//! Criterion benchmarks of the kernels, with throughput in site-updates (criterion prints
//! "elem/s" = site-updates per second):
//!
//! * `box/*`: one 32 x 32 box of the relaxed default scene (d = 0.5): one explicit step under
//!   each dynamics and stencil, and the recentring moments;
//! * `h/L128`: building h = sum_i phi_i^2 from all 55 boxes of the default scene;
//! * `scene/*`: the whole engine step of the default scene (L = 128, packing 0.67) on 1 and 2
//!   threads, beside the tight reference kernel (`refkernel.rs`) on the same boxes.
//!
//! Run with:
//!
//!     cargo bench -p rustdrops-core --bench kernels            # all
//!     cargo bench -p rustdrops-core --bench kernels -- scene   # one group

use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use rustdrops_core::fields::{h_band, HRows};
use rustdrops_core::flow::FlowView;
use rustdrops_core::integrate::{self, Coeffs};
use rustdrops_core::params::{AreaConstraint, Dynamics, Params, Stencil};
use rustdrops_core::refkernel::reference_seconds;
use rustdrops_core::{InitSpec, Simulation};

fn dense() -> InitSpec {
    InitSpec {
        centers: vec![],
        packing_fraction: 0.67,
        seed: 0,
        frozen: vec![],
    }
}

fn relaxed(p: &Params, threads: usize) -> Simulation {
    let mut sim = Simulation::new(p.clone(), &dense(), threads).unwrap();
    sim.relax(20.0).unwrap();
    sim
}

fn boxes(c: &mut Criterion) {
    let mut g = c.benchmark_group("box");
    let base = Params::table_s1(128);
    let mut ac = base.clone();
    ac.dynamics = Dynamics::AllenCahn;
    ac.area_constraint = AreaConstraint::Penalty;
    let mut nine = base.clone();
    nine.laplacian = Stencil::Nine;
    for (name, p) in [
        ("ch_5pt", &base),
        ("ch_9pt", &nine),
        ("ac_penalty_5pt", &ac),
    ] {
        let sim = relaxed(p, 1);
        let geo = sim.geom;
        let k = Coeffs::new(p);
        let vrow: Vec<f64> = (0..p.l).map(|r| p.vx(r as f64 + 0.5)).collect();
        let hv = vec![0.1; p.l * p.lx];
        let bands = [hv.as_slice()];
        let h = HRows::new(&bands, p.l, p.lx);
        g.throughput(Throughput::Elements((geo.w * geo.h) as u64));
        g.bench_function(format!("advance_{name}"), |b| {
            b.iter_batched_ref(
                || sim.boxes[0].clone(),
                |bx| integrate::advance(bx, &geo, &k, &FlowView::Rows(&vrow), &h),
                BatchSize::SmallInput,
            )
        });
    }
    let sim = relaxed(&base, 1);
    let geo = sim.geom;
    g.throughput(Throughput::Elements((geo.w * geo.h) as u64));
    g.bench_function("recentre_moments", |b| {
        b.iter(|| std::hint::black_box(sim.boxes[0].recentre_moments(&geo)))
    });
    g.finish();
}

fn h_field(c: &mut Criterion) {
    let mut g = c.benchmark_group("h");
    let p = Params::table_s1(128);
    let sim = relaxed(&p, 1);
    let geo = sim.geom;
    let refs: Vec<_> = sim.boxes.iter().collect();
    let mut h = vec![0.0; p.l * p.lx];
    g.throughput(Throughput::Elements((sim.n() * geo.w * geo.h) as u64));
    g.bench_function("L128", |b| {
        b.iter(|| {
            for (bi, chunk) in h.chunks_mut(16 * p.lx).enumerate() {
                h_band(chunk, 16 * bi, &refs, &geo);
            }
            std::hint::black_box(&h);
        })
    });
    g.finish();
}

fn scene(c: &mut Criterion) {
    let mut g = c.benchmark_group("scene");
    g.sample_size(20).measurement_time(Duration::from_secs(4));
    let p = Params::table_s1(128);
    for threads in [1usize, 2] {
        let mut sim = relaxed(&p, threads);
        let (n, w, hh) = (sim.n(), sim.geom.w, sim.geom.h);
        g.throughput(Throughput::Elements((n * w * hh) as u64));
        g.bench_function(format!("engine_L128_t{threads}"), |b| {
            b.iter_custom(|iters| {
                let t0 = Instant::now();
                sim.advance_n(iters).unwrap();
                t0.elapsed()
            })
        });
        g.bench_function(format!("reference_L128_t{threads}"), |b| {
            b.iter_custom(|iters| {
                Duration::from_secs_f64(reference_seconds(n, w, hh, iters as usize, threads))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, boxes, h_field, scene);
criterion_main!(benches);

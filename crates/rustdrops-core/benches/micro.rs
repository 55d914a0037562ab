//! Per-box costs of the step's pieces on one relaxed 32 x 32 box of the default scene:
//! `advance` (one explicit step), `recentre_moments`, `moments`. Nanoseconds per call, median
//! of 9 batches.
//!
//!     cargo bench -p rustdrops-core --bench micro

use std::time::Instant;

use rustdrops_core::fields::HRows;
use rustdrops_core::flow::FlowView;
use rustdrops_core::integrate::{self, Coeffs};
use rustdrops_core::params::Params;
use rustdrops_core::{InitSpec, Simulation};

fn main() {
    let p = Params::table_s1(128);
    let init = InitSpec {
        centers: vec![],
        packing_fraction: 0.67,
        seed: 0,
        frozen: vec![],
    };
    let mut sim = Simulation::new(p.clone(), &init, 1).unwrap();
    sim.relax(5.0).unwrap();
    let geo = sim.geom;
    let k = Coeffs::new(&p);
    let vrow: Vec<f64> = (0..p.l).map(|r| p.vx(r as f64 + 0.5)).collect();
    let hv = vec![0.1; p.l * p.lx];
    let bands = [hv.as_slice()];
    let h = HRows::new(&bands, p.l, p.lx);
    let mut b = sim.boxes[0].clone();
    let reps = 2000;
    let time = |f: &mut dyn FnMut()| {
        let mut v: Vec<f64> = (0..9)
            .map(|_| {
                let t0 = Instant::now();
                for _ in 0..reps {
                    f();
                }
                t0.elapsed().as_secs_f64() * 1e9 / reps as f64
            })
            .collect();
        v.sort_by(|a, b| a.partial_cmp(b).unwrap());
        v[4]
    };
    let adv = time(&mut || integrate::advance(&mut b, &geo, &k, &FlowView::Rows(&vrow), &h));
    let b2 = sim.boxes[0].clone();
    let rm = time(&mut || {
        std::hint::black_box(b2.recentre_moments(&geo));
    });
    let mm = time(&mut || {
        std::hint::black_box(b2.moments(&geo));
    });
    println!("ns per 32x32 box: advance {adv:.0}, recentre_moments {rm:.0}, moments {mm:.0}");
}

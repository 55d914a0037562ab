//! Engine invariants through the public Rust API (the physics tests proper are in tests/*.py).

use rustdrops_core::params::{AreaConstraint, Dynamics, Params, SubdomainBc};
use rustdrops_core::{Error, InitSpec, Simulation};

fn dense(seed: u64) -> InitSpec {
    InitSpec {
        centers: vec![],
        packing_fraction: 0.67,
        seed,
        frozen: vec![],
    }
}

fn masses(sim: &Simulation) -> Vec<f64> {
    sim.observe().iter().map(|o| o.mass).collect()
}

#[test]
fn validation_names_the_key() {
    let mut p = Params::table_s1(64);
    p.d = -1.0;
    match p.validate() {
        Err(Error::Config { key, .. }) => assert_eq!(key, "d"),
        other => panic!("expected a config error, got {other:?}"),
    }
    let mut p = Params::table_s1(64);
    p.dt = 2.0;
    let e = p.validate().unwrap_err().to_string();
    assert!(
        e.starts_with("dt: 2 exceeds the explicit stability bound"),
        "{e}"
    );
    let mut p = Params::table_s1(64);
    p.l_sub = 10;
    assert!(matches!(p.validate(), Err(Error::Config { key, .. }) if key == "L_sub"));
}

#[test]
fn mass_is_conserved_per_droplet_under_both_exact_dynamics() {
    for (dy, area) in [
        (Dynamics::CahnHilliard, AreaConstraint::None),
        (Dynamics::AllenCahn, AreaConstraint::Lagrange),
    ] {
        let mut p = Params::table_s1(64);
        p.pe = 20.0;
        p.dynamics = dy;
        p.area_constraint = area;
        let mut sim = Simulation::new(p, &dense(1), 1).unwrap();
        let m0 = masses(&sim);
        sim.advance(1000.0).unwrap();
        for (a, b) in m0.iter().zip(masses(&sim)) {
            assert!(((b - a) / a).abs() < 1e-12, "{dy:?}: {a} -> {b}");
        }
    }
}

#[test]
fn same_state_for_one_and_two_threads_and_after_restore() {
    let p = Params::table_s1(64);
    let mut a = Simulation::new(p.clone(), &dense(3), 1).unwrap();
    let mut b = Simulation::new(p.clone(), &dense(3), 2).unwrap();
    a.relax(50.0).unwrap();
    b.relax(50.0).unwrap();
    let snap = a.to_bytes();
    a.advance(200.0).unwrap();
    b.advance(200.0).unwrap();
    assert_eq!(a.to_bytes(), b.to_bytes());
    let mut c = Simulation::new(p, &dense(3), 2).unwrap();
    c.load_bytes(&snap).unwrap();
    c.advance(200.0).unwrap();
    assert_eq!(a.to_bytes(), c.to_bytes());
}

#[test]
fn restore_refuses_foreign_or_broken_checkpoints() {
    let p = Params::table_s1(64);
    let a = Simulation::new(p.clone(), &dense(0), 1).unwrap();
    let mut q = p.clone();
    q.pe = 3.0;
    let mut b = Simulation::new(q, &dense(0), 1).unwrap();
    assert!(matches!(
        b.load_bytes(&a.to_bytes()),
        Err(Error::Checkpoint(_))
    ));
    let bytes = a.to_bytes();
    let mut c = Simulation::new(p, &dense(0), 1).unwrap();
    assert!(matches!(
        c.load_bytes(&bytes[..bytes.len() / 2]),
        Err(Error::Checkpoint(_))
    ));
    assert!(matches!(
        c.load_bytes(b"nonsense"),
        Err(Error::Checkpoint(_))
    ));
}

/// The droplets' overlap forces cancel pair by pair: a dense packing with every droplet mobile
/// pushes the fluid with no net x-force, at every time and under both Laplacians (the walls
/// are flat in x; the engine's site force alone left 1e-3 of the pair forces' sum).
#[test]
fn a_mobile_packing_exerts_no_net_x_force_on_the_fluid() {
    for nine in [false, true] {
        let mut p = stokes(Params::table_s1(64), 50.0);
        p.mean_force = rustdrops_core::params::MeanForce::Keep;
        if nine {
            p.laplacian = rustdrops_core::params::Stencil::Nine;
        }
        let init = InitSpec {
            centers: vec![],
            packing_fraction: 0.85,
            seed: 3,
            frozen: vec![],
        };
        let mut s = Simulation::new(p, &init, 1).unwrap();
        for _ in 0..3 {
            s.relax(40.0).unwrap();
            let (fx, fy) = s.net_force_now().unwrap().unwrap();
            assert!(fx.abs() < 1e-12, "net F_x = {fx} (F_y = {fy})");
        }
    }
}

/// `load_fields` takes a state made under other numerics or another drive, but not one of another
/// channel or with other droplets frozen: those would be silently wrong positions and walls.
#[test]
fn load_fields_refuses_another_channel_or_frozen_set() {
    let init = |frozen: Vec<usize>| InitSpec {
        centers: vec![(16.0, 12.0), (40.0, 30.0), (20.0, 36.0)],
        packing_fraction: 0.0,
        seed: 0,
        frozen,
    };
    let p = Params::table_s1(48);
    let mut a = Simulation::new(p.clone(), &init(vec![0]), 1).unwrap();
    a.relax(20.0).unwrap();
    let state = a.to_bytes();
    let mut q = p.clone();
    q.pe = 7.0;
    q.dt = 0.5 * p.dt;
    let mut ok = Simulation::new(q, &init(vec![0]), 1).unwrap();
    ok.load_fields(&state).unwrap();
    assert_eq!(masses(&ok), masses(&a));
    let mut wider = p.clone();
    wider.lx = 64;
    let mut b = Simulation::new(wider, &init(vec![0]), 1).unwrap();
    match b.load_fields(&state) {
        Err(Error::Checkpoint(m)) => assert!(m.contains("channel differs"), "{m}"),
        other => panic!("another channel loaded: {other:?}"),
    }
    let mut c = Simulation::new(p, &init(vec![]), 1).unwrap();
    match c.load_fields(&state) {
        Err(Error::Checkpoint(m)) => assert!(m.contains("droplet 0 is frozen"), "{m}"),
        other => panic!("another frozen set loaded: {other:?}"),
    }
}

/// `load_fields` re-embeds a state into larger boxes (room for a stronger drive): every site
/// keeps its value at its own global position, the sites added hold the vapour of the old box's
/// edge, so a droplet's mass changes by that vapour only and its centre not at all; the state's
/// dynamics go on as in its own boxes (the box edges sit in the vapour). Smaller boxes are
/// refused by name.
#[test]
fn load_fields_re_embeds_a_state_into_larger_boxes() {
    let init = InitSpec {
        // one droplet at the wall (its box clamped there) and one frozen, in a 48 x 48 channel
        centers: vec![(16.0, 9.0), (40.0, 30.0), (20.0, 36.0)],
        packing_fraction: 0.0,
        seed: 0,
        frozen: vec![1],
    };
    let mut p = Params::table_s1(48);
    p.pe = 5.0;
    let mut a = Simulation::new(p.clone(), &init, 1).unwrap();
    a.relax(200.0).unwrap();
    let state = a.to_bytes();
    let mut q = p.clone();
    q.l_sub = p.l_sub + 9; // an odd difference: the new box cannot be centred exactly
    let mut b = Simulation::new(q.clone(), &init, 1).unwrap();
    b.load_fields(&state).unwrap();
    let (oa, ob) = (a.observe(), b.observe());
    let cells = (q.l_sub * q.l_sub - p.l_sub * p.l_sub) as f64;
    for i in 0..3 {
        let (fa, fb) = (a.global_field(i), b.global_field(i));
        let mut added = Vec::new();
        for (x, y) in fa.iter().zip(&fb) {
            if *x != 0.0 {
                assert_eq!(x, y, "droplet {i}: a site of the old box moved or changed");
            } else if y != x {
                added.push(*y);
            }
        }
        let vapour = added.first().copied().unwrap_or(0.0);
        assert!(
            added.iter().all(|v| *v == vapour),
            "droplet {i}: the added sites differ"
        );
        // the relaxed vapour is not zero (-0.005: every added site differs from the state's
        // zero outside its box); the frozen droplet's initial profile is exactly zero at its
        // box edge, so nothing is added to it
        assert!(vapour.abs() < 0.01, "droplet {i}: vapour {vapour}");
        let expect = if i == 1 { 0.0 } else { cells };
        assert_eq!(added.len() as f64, expect, "droplet {i}");
        let dm = (ob[i].mass - oa[i].mass) * 2.0; // mass is in units of phi0 = 2
        assert!((dm - vapour * cells).abs() < 1e-9, "droplet {i}: {dm}");
        assert!((ob[i].x - oa[i].x).abs() < 1e-9 && (ob[i].y - oa[i].y).abs() < 1e-9);
    }
    // driven on, the larger boxes follow the same droplets: 200 time units at Pe = 5 move the
    // centres by 5e-5 or less against the old boxes (what differs is the box edge, in vapour)
    let mut a2 = Simulation::new(p.clone(), &init, 1).unwrap();
    a2.load_fields(&state).unwrap();
    a2.advance(200.0).unwrap();
    b.advance(200.0).unwrap();
    for (x, y) in a2.observe().iter().zip(b.observe()) {
        let d = ((x.x - y.x).powi(2) + (x.y - y.y).powi(2)).sqrt();
        assert!(d < 2e-4, "centres {d} apart");
    }
    let mut small = p.clone();
    small.l_sub = p.l_sub - 4;
    let mut c = Simulation::new(small, &init, 1).unwrap();
    match c.load_fields(&state) {
        Err(Error::Checkpoint(m)) => assert!(m.contains("larger than these"), "{m}"),
        other => panic!("a state loaded into smaller boxes: {other:?}"),
    }
    // a checkpoint (load_bytes: the same run, resumed) still wants its own boxes
    let mut d = Simulation::new(q, &init, 1).unwrap();
    assert!(d.load_bytes(&state).is_err());
}

/// The multi-threaded step (worker team, `team.rs`) stops at the same step with the same error
/// as one thread, and gives the same bytes with more threads than droplets.
#[test]
fn team_errors_and_thread_counts_match_one_thread() {
    let mut p = Params::table_s1(64);
    p.l_sub = 24;
    p.pe = 2500.0;
    let run = |th: usize| {
        let mut s = Simulation::new(p.clone(), &dense(5), th).unwrap();
        s.relax(20.0).unwrap();
        let e = s.advance(400.0).unwrap_err();
        assert!(matches!(e, Error::Escape { .. }), "{e}");
        (e.to_string(), s.step, s.to_bytes())
    };
    let one = run(1);
    for th in [2, 3] {
        assert_eq!(run(th), one, "threads = {th}");
    }
    let two = InitSpec {
        centers: vec![(16.0, 16.0), (40.0, 44.0)],
        packing_fraction: 0.0,
        seed: 0,
        frozen: vec![],
    };
    let p = Params::table_s1(64);
    let mut a = Simulation::new(p.clone(), &two, 1).unwrap();
    let mut b = Simulation::new(p, &two, 4).unwrap();
    for s in [&mut a, &mut b] {
        s.relax(30.0).unwrap();
        s.advance(30.0).unwrap();
    }
    assert_eq!(a.to_bytes(), b.to_bytes());
}

/// psi on the cell corners ((L + 1) x Lx): a Poiseuille part plus a cellular part that vanishes
/// on both walls (so u_y = 0 there), amplitude `a` for the cells.
fn stream(l: usize, lx: usize, q: f64, a: f64) -> Vec<f64> {
    let (lf, lxf) = (l as f64, lx as f64);
    let mut psi = vec![0.0; (l + 1) * lx];
    for j in 0..=l {
        let y = j as f64;
        // int_0^y 4 q s (L - s) / L^2 ds
        let pois = 4.0 * q * (lf * y * y / 2.0 - y * y * y / 3.0) / (lf * lf);
        for i in 0..lx {
            let x = i as f64;
            let cell = (std::f64::consts::PI * y / lf).sin().powi(2)
                * (2.0 * std::f64::consts::PI * x / lxf).sin();
            psi[j * lx + i] = pois + a * cell;
        }
    }
    psi
}

#[test]
fn flux_form_advection_keeps_every_mass_under_a_general_divergence_free_flow() {
    use rustdrops_core::flow::{faces_from_stream, Prescribed};
    for bc in [SubdomainBc::Periodic, SubdomainBc::NoFlux] {
        let mut p = Params::table_s1(64);
        p.subdomain_bc = bc;
        let (l, lx) = (p.l, p.lx);
        let mut sim = Simulation::new(p, &dense(3), 1).unwrap();
        sim.relax(200.0).unwrap();
        let (ux, uy) = faces_from_stream(&stream(l, lx, 0.01, 0.05), l, lx);
        let umax = ux.iter().chain(&uy).fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(
            uy.iter().any(|v| v.abs() > 0.1 * umax),
            "the flow must have a y part"
        );
        sim.set_flow(Box::new(Prescribed::new(l, lx, ux, uy).unwrap()))
            .unwrap();
        let (m0, x0) = (masses(&sim), sim.observe());
        sim.advance(1000.0).unwrap();
        let x1 = sim.observe();
        for (a, b) in m0.iter().zip(masses(&sim)) {
            assert!(((b - a) / a).abs() < 1e-12, "{bc:?}: {a} -> {b}");
        }
        // and the droplets did move with it
        let moved = x0
            .iter()
            .zip(&x1)
            .map(|(a, b)| (b.x - a.x).hypot(b.y - a.y))
            .fold(0.0, f64::max);
        assert!(moved > 3.0, "{bc:?}: largest displacement {moved}");
    }
}

#[test]
fn face_form_of_the_imposed_flow_gives_the_imposed_trajectory() {
    use rustdrops_core::flow::Prescribed;
    let mut p = Params::table_s1(64);
    p.pe = 30.0;
    let (l, lx) = (p.l, p.lx);
    let mut a = Simulation::new(p.clone(), &dense(4), 1).unwrap();
    a.relax(100.0).unwrap();
    let mut b = Simulation::new(p.clone(), &dense(4), 1).unwrap();
    b.load_bytes(&a.to_bytes()).unwrap();
    let ux: Vec<f64> = (0..l * lx).map(|k| p.vx((k / lx) as f64 + 0.5)).collect();
    b.set_flow(Box::new(
        Prescribed::new(l, lx, ux, vec![0.0; (l + 1) * lx]).unwrap(),
    ))
    .unwrap();
    a.advance(500.0).unwrap();
    b.advance(500.0).unwrap();
    let worst = a
        .observe()
        .iter()
        .zip(b.observe())
        .map(|(p, q)| (p.x - q.x).abs().max((p.y - q.y).abs()))
        .fold(0.0, f64::max);
    // the same fluxes in another operation order: equal to round-off, not bit for bit
    assert!(worst < 1e-9, "{worst}");
}

fn stokes(mut p: Params, eta: f64) -> Params {
    p.flow = rustdrops_core::FlowModel::Stokes;
    p.eta = eta;
    p
}

#[test]
fn stokes_flow_keeps_every_mass_and_the_same_bytes_on_two_threads() {
    let mut p = Params::table_s1(64);
    p.pe = 20.0;
    let p = stokes(p, 50.0);
    let mut a = Simulation::new(p.clone(), &dense(5), 1).unwrap();
    let mut b = Simulation::new(p, &dense(5), 2).unwrap();
    a.relax(50.0).unwrap();
    let m0 = masses(&a);
    a.advance(500.0).unwrap();
    b.relax(50.0).unwrap();
    b.advance(500.0).unwrap();
    for (x, y) in m0.iter().zip(masses(&a)) {
        assert!(((y - x) / x).abs() < 1e-12, "{x} -> {y}");
    }
    assert!(a.to_bytes() == b.to_bytes(), "1 and 2 threads differ");
    // the droplets' forces do stir the fluid: u_y is not zero
    let v = a.flow().max_speed(true);
    assert!(v > 0.0);
}

/// eta -> infinity at fixed Pe: the Stokes engine's trajectories converge to the imposed-flow
/// engine's (the paper's model is the limit), the difference falling like 1/eta.
#[test]
fn stokes_converges_to_the_imposed_flow_as_eta_grows() {
    let mut p = Params::table_s1(64);
    p.pe = 20.0;
    let mut base = Simulation::new(p.clone(), &dense(6), 1).unwrap();
    base.relax(200.0).unwrap();
    let state = base.to_bytes();
    base.advance(300.0).unwrap();
    let xs = base.observe();
    let mut errs = Vec::new();
    for eta in [1e2, 1e3, 1e4] {
        let mut s = Simulation::new(stokes(p.clone(), eta), &dense(6), 1).unwrap();
        s.load_fields(&state).unwrap();
        s.advance(300.0).unwrap();
        let e = s
            .observe()
            .iter()
            .zip(&xs)
            .map(|(a, b)| (a.x - b.x).abs().max((a.y - b.y).abs()))
            .fold(0.0, f64::max);
        errs.push(e);
    }
    eprintln!("max |dx| against imposed at eta = 1e2, 1e3, 1e4: {errs:?}");
    for k in 0..2 {
        let ratio = errs[k] / errs[k + 1];
        assert!((6.0..16.0).contains(&ratio), "{errs:?}");
    }
}

/// Frozen droplets are obstacles under the Stokes flow: the fluid inside their bodies is at
/// rest (<= 1e-3 of the centreline speed), the flow goes around them, and the mobile droplets'
/// masses stay exact.
#[test]
fn frozen_droplets_are_obstacles_of_the_stokes_flow() {
    let mut p = Params::table_s1(48);
    p.lx = 96;
    p.pe = 20.0;
    let p = stokes(p, 50.0);
    let init = InitSpec {
        centers: vec![(48.0, 24.0), (12.0, 12.0), (20.0, 36.0), (80.0, 30.0)],
        packing_fraction: 0.0,
        seed: 0,
        frozen: vec![0],
    };
    let mut sim = Simulation::new(p.clone(), &init, 1).unwrap();
    sim.relax(20.0).unwrap();
    let m0 = masses(&sim);
    sim.advance(200.0).unwrap();
    for (i, (a, b)) in m0.iter().zip(masses(&sim)).enumerate() {
        assert!(((b - a) / a).abs() < 1e-12, "droplet {i}: {a} -> {b}");
    }
    let uc = p.vmax();
    let (ux, uy) = match sim.flow().view(true) {
        rustdrops_core::flow::FlowView::Faces { ux, uy, .. } => (ux.to_vec(), uy.to_vec()),
        _ => panic!("stokes gives faces"),
    };
    let lx = p.lx;
    // faces well inside the frozen disc (radius 8 about (48, 24)): within radius 5
    let mut inside: f64 = 0.0;
    for j in 0..p.l {
        for i in 0..lx {
            let (x, y) = (i as f64, j as f64 + 0.5);
            if (x - 48.0).hypot(y - 24.0) < 5.0 {
                inside = inside.max(ux[j * lx + i].abs());
            }
            let (x, y) = (i as f64 + 0.5, j as f64);
            if (x - 48.0).hypot(y - 24.0) < 5.0 {
                inside = inside.max(uy[j * lx + i].abs());
            }
        }
    }
    assert!(
        inside <= 1e-3 * uc,
        "speed inside {inside} vs centreline {uc}"
    );
    // the flux through the column of the obstacle passes beside it
    let col: Vec<f64> = (0..p.l).map(|j| ux[j * lx + 48]).collect();
    let q: f64 = col.iter().sum();
    assert!(q > 0.2 * (2.0 / 3.0) * uc * p.l as f64, "flux {q}");
    let through: f64 = (0..p.l)
        .filter(|&j| (j as f64 + 0.5 - 24.0).abs() < 5.0)
        .map(|j| col[j])
        .sum();
    assert!(
        through.abs() < 1e-3 * q,
        "{through} of {q} through the obstacle"
    );
}

/// flow_every > 1: a checkpoint between two solves resumes bit for bit (the flow between
/// solves is in the checkpoint), on 1 and 2 threads; the schedule is not a no-op.
#[test]
fn stokes_flow_every_resumes_between_solves() {
    let mut p = Params::table_s1(64);
    p.pe = 20.0;
    let mut p = stokes(p, 50.0);
    p.flow_every = 3;
    let mut a = Simulation::new(p.clone(), &dense(7), 1).unwrap();
    a.relax(20.0).unwrap();
    a.advance_n(7).unwrap();
    let mid = a.to_bytes();
    a.advance_n(20).unwrap();
    for threads in [1, 2] {
        let mut b = Simulation::new(p.clone(), &dense(7), threads).unwrap();
        b.load_bytes(&mid).unwrap();
        b.advance_n(20).unwrap();
        assert!(
            a.to_bytes() == b.to_bytes(),
            "resume on {threads} threads differs"
        );
    }
    let mut q = p.clone();
    q.flow_every = 1;
    let mut c = Simulation::new(q, &dense(7), 1).unwrap();
    c.relax(20.0).unwrap();
    c.advance_n(27).unwrap();
    assert!(
        c.observe()[0].x != a.observe()[0].x,
        "flow_every changed nothing"
    );
}

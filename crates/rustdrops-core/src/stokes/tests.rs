//! Unit tests of the Stokes solver (`cargo test -p rustdrops-core --release stokes -- --nocapture`
//! prints the measured numbers quoted in docs/hydrodynamics.md).

use super::*;
use crate::rng::Rng;

fn random_forces(l: usize, lx: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut r = Rng::new(seed);
    let fx: Vec<f64> = (0..l * lx).map(|_| r.uniform() - 0.5).collect();
    let mut fy: Vec<f64> = (0..(l + 1) * lx).map(|_| r.uniform() - 0.5).collect();
    // wall rows are ignored by the solver; leave garbage there on purpose in one half
    fy[..lx].fill(0.0);
    (fx, fy)
}

fn disc(l: usize, lx: usize, xc: f64, yc: f64, rad: f64, chi: f64) -> Vec<f64> {
    let mut o = vec![0.0; l * lx];
    for r in 0..l {
        for c in 0..lx {
            let (x, y) = (c as f64 + 0.5, r as f64 + 0.5);
            if (x - xc).powi(2) + (y - yc).powi(2) <= rad * rad {
                o[r * lx + c] = chi;
            }
        }
    }
    o
}

fn solve(s: &mut StokesSolver, fx: &[f64], fy: &[f64], g: f64) -> Flow {
    let mut f = s.new_flow();
    s.solve(fx, fy, g, &mut f).unwrap();
    f
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

#[test]
fn stokes_empty_channel_is_the_engine_parabola_to_roundoff() {
    // the engine's imposed flow vx(y) = 4 Pe V y (L − y) / L² at the site rows
    let (pe_v, eta) = (0.37, 2.5);
    for &(l, lx) in &[(8usize, 6usize), (33, 10), (128, 16)] {
        for method in [Method::Auto, Method::Sparse] {
            let mut s = StokesSolver::with_method(l, lx, eta, 0.0, None, method).unwrap();
            let g = 8.0 * eta * pe_v / (l * l) as f64;
            assert_eq!(g, g_for_centreline(l, eta, 0.0, pe_v));
            let zero_x = vec![0.0; l * lx];
            let zero_y = vec![0.0; (l + 1) * lx];
            let f = solve(&mut s, &zero_x, &zero_y, g);
            let lf = l as f64;
            let mut err: f64 = 0.0;
            for j in 0..l {
                let y = j as f64 + 0.5;
                let v = 4.0 * pe_v * y * (lf - y) / (lf * lf);
                for i in 0..lx {
                    err = err.max((f.ux[j * lx + i] - v).abs() / pe_v);
                }
            }
            let q_exact = (0..l)
                .map(|j| {
                    let y = j as f64 + 0.5;
                    4.0 * pe_v * y * (lf - y) / (lf * lf)
                })
                .sum::<f64>();
            println!(
                "empty channel L={l} Lx={lx} {method:?}: max|u_x - vx|/(Pe V) = {err:.2e}, \
                 max|u_y| = {:.1e}, Q rel err = {:.1e}",
                max_abs(&f.uy),
                (f.flux() - q_exact).abs() / q_exact
            );
            assert!(err < 1e-12, "L={l}: {err}");
            assert!(max_abs(&f.uy) < 1e-12);
        }
    }
}

#[test]
fn stokes_symmetric_ghost_would_leave_an_offset() {
    // the failure mode the quadratic ghost removes: the linear ghost u_g = −u_0 gives an
    // O(1/L²) offset. Solve that 1-D problem directly (tridiagonal) and check it is visibly off,
    // so the round-off test above is a real discrimination.
    let l = 32;
    let lf = l as f64;
    let g = 8.0 / (lf * lf);
    // −u'' = g with rows [3, −1], [−1, 2, −1], ..., [−1, 3]
    let mut a = vec![2.0; l];
    a[0] = 3.0;
    a[l - 1] = 3.0;
    let mut b = vec![g; l];
    let mut c = vec![-1.0; l];
    for n in 1..l {
        let m = c[n - 1] / a[n - 1];
        a[n] -= m * c[n - 1];
        b[n] -= m * b[n - 1];
    }
    let mut u = vec![0.0; l];
    u[l - 1] = b[l - 1] / a[l - 1];
    for n in (0..l - 1).rev() {
        u[n] = (b[n] - c[n] * u[n + 1]) / a[n];
    }
    c.clear();
    let err = (0..l)
        .map(|j| {
            let y = j as f64 + 0.5;
            (u[j] - 4.0 * y * (lf - y) / (lf * lf)).abs()
        })
        .fold(0.0, f64::max);
    println!("linear ghost L={l}: max offset {err:.2e} of the centreline speed");
    assert!(err > 1e-4);
}

#[test]
fn stokes_brinkman_profile_second_order() {
    // fixed κL = 6 (κ = √(γ/η)), L = 16, 32, 64: error against the continuum Brinkman profile
    let eta = 1.3;
    let mut errs = vec![];
    for &l in &[64usize, 128, 256] {
        let lf = l as f64;
        let gamma = eta * (6.0 / lf).powi(2);
        let lx = 4;
        let mut s = StokesSolver::new(l, lx, eta, gamma, None).unwrap();
        let g = g_for_centreline(l, eta, gamma, 1.0);
        let f = solve(&mut s, &vec![0.0; l * lx], &vec![0.0; (l + 1) * lx], g);
        let mut e: f64 = 0.0;
        for j in 0..l {
            let y = j as f64 + 0.5;
            e = e.max((f.ux[j * lx] - channel_profile(l, eta, gamma, g, y)).abs());
        }
        errs.push(e);
    }
    let r1 = errs[0] / errs[1];
    let r2 = errs[1] / errs[2];
    println!(
        "Brinkman κL=6: max err (centreline 1) {:.3e} {:.3e} {:.3e}, ratios {r1:.3} {r2:.3}",
        errs[0], errs[1], errs[2]
    );
    assert!(
        (3.7..4.3).contains(&r1) && (3.7..4.3).contains(&r2),
        "{r1} {r2}"
    );
}

/// ψ = cos(qx) Y(y), Y = (1 − cos(2πy/L))² (ψ = ψ' = 0 at both walls); f = −η∇²u + γu + ∇p with
/// p = P sin(qx)(1 + cos(2πy/L)) (nonzero along the walls, where the W weight acts) or p = 0.
fn mode_case(
    l: usize,
    lx: usize,
    eta: f64,
    gamma: f64,
    pressure: f64,
) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let a = 2.0 * std::f64::consts::PI / l as f64;
    let q = 2.0 * std::f64::consts::PI / lx as f64;
    let y0 = |y: f64| 1.5 - 2.0 * (a * y).cos() + 0.5 * (2.0 * a * y).cos();
    let y1 = |y: f64| 2.0 * a * (a * y).sin() - a * (2.0 * a * y).sin();
    let y2 = |y: f64| 2.0 * a * a * (a * y).cos() - 2.0 * a * a * (2.0 * a * y).cos();
    let y3 = |y: f64| -2.0 * a.powi(3) * (a * y).sin() + 4.0 * a.powi(3) * (2.0 * a * y).sin();
    let (mut fx, mut fy) = (vec![0.0; l * lx], vec![0.0; (l + 1) * lx]);
    let (mut ux, mut uy) = (vec![0.0; l * lx], vec![0.0; (l + 1) * lx]);
    for j in 0..l {
        let y = j as f64 + 0.5;
        for i in 0..lx {
            let c = (q * i as f64).cos();
            ux[j * lx + i] = c * y1(y);
            fx[j * lx + i] = -eta * c * (y3(y) - q * q * y1(y))
                + gamma * c * y1(y)
                + pressure * q * c * (1.0 + (a * y).cos());
        }
    }
    for j in 1..l {
        let y = j as f64;
        for i in 0..lx {
            let sn = q * (q * (i as f64 + 0.5)).sin();
            uy[j * lx + i] = sn * y0(y);
            fy[j * lx + i] = -eta * sn * (y2(y) - q * q * y0(y)) + gamma * sn * y0(y)
                - pressure * a * (a * y).sin() * (q * (i as f64 + 0.5)).sin();
        }
    }
    (fx, fy, ux, uy)
}

#[test]
fn stokes_fourier_mode_second_order() {
    // (η, γL²/η, P·L²/η): ∂p/∂x = Pq ≈ 2× the viscous force density (~ 6η a³) for PL²/η = 1000
    for &(eta, gl2, pl3) in &[(1.0, 0.0, 0.0), (0.7, 20.0, 0.0), (1.0, 0.0, 1000.0)] {
        let mut errs = vec![];
        for &l in &[16usize, 32, 64] {
            let lx = 2 * l;
            let gamma = eta * gl2 / (l * l) as f64;
            let pressure = eta * pl3 / (l * l) as f64;
            let (fx, fy, ux, uy) = mode_case(l, lx, eta, gamma, pressure);
            let mut s = StokesSolver::new(l, lx, eta, gamma, None).unwrap();
            let f = solve(&mut s, &fx, &fy, 0.0);
            let scale = max_abs(&ux).max(max_abs(&uy));
            let e =
                f.ux.iter()
                    .zip(&ux)
                    .chain(f.uy.iter().zip(&uy))
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
                    / scale;
            errs.push(e);
        }
        let r1 = errs[0] / errs[1];
        let r2 = errs[1] / errs[2];
        println!(
            "Fourier mode (γL²/η = {gl2}, PL²/η = {pl3}): rel max err {:.3e} {:.3e} {:.3e}, ratios {r1:.3} {r2:.3}",
            errs[0],
            errs[1],
            errs[2]
        );
        assert!(
            (3.5..4.5).contains(&r1) && (3.5..4.5).contains(&r2),
            "{r1} {r2}"
        );
    }
}

fn configs(l: usize, lx: usize) -> Vec<(&'static str, f64, Option<Vec<f64>>)> {
    let obst = disc(l, lx, lx as f64 * 0.4, l as f64 * 0.45, 4.5, 50.0);
    vec![
        ("plain", 0.0, None),
        ("friction", 0.03, None),
        ("obstacle", 0.0, Some(obst.clone())),
        ("friction+obstacle", 0.03, Some(obst)),
    ]
}

#[test]
fn stokes_divergence_and_energy_identity_roundoff() {
    let (l, lx, eta) = (24usize, 40usize, 0.8);
    for (name, gamma, obst) in configs(l, lx) {
        let mut s = StokesSolver::new(l, lx, eta, gamma, obst.as_deref()).unwrap();
        let want = if obst.is_some() {
            "capacitance"
        } else {
            "fourier"
        };
        assert_eq!(s.backend(), want);
        let (fx, fy) = random_forces(l, lx, 7);
        let g = 0.05;
        let f = solve(&mut s, &fx, &fy, g);
        let div = f.max_divergence();
        let e = s.energy(&fx, &fy, g, &f);
        let diss = e.viscous + e.friction + e.obstacle;
        let rel = (e.power - diss).abs() / e.power.abs();
        println!(
            "{name}: max|div u| = {div:.1e} (max|u| {:.2e}), energy rel mismatch {rel:.1e} \
             (power {:.4e}, viscous {:.3e}, friction {:.3e}, obstacle {:.3e})",
            max_abs(&f.ux).max(max_abs(&f.uy)),
            e.power,
            e.viscous,
            e.friction,
            e.obstacle
        );
        assert!(div <= 1e-12, "{name}: {div}");
        assert!(rel <= 1e-12, "{name}: {rel}");
        if gamma > 0.0 {
            assert!(e.friction > 1e-3 * e.power);
        }
        if obst.is_some() {
            assert!(e.obstacle > 1e-3 * e.power);
        }
        // a perturbed velocity breaks the identity (the check can fail)
        let mut p = f.clone();
        p.ux[5] *= 1.01;
        let ep = s.energy(&fx, &fy, g, &p);
        let relp = (ep.power - ep.viscous - ep.friction - ep.obstacle).abs() / ep.power.abs();
        assert!(relp > 1e-8, "{name}: perturbed {relp}");
    }
}

#[test]
fn stokes_fourier_and_sparse_agree() {
    let (l, lx, eta) = (48usize, 30usize, 1.1);
    for gamma in [0.0, 0.2] {
        let (fx, fy) = random_forces(l, lx, 3);
        let mut a = StokesSolver::new(l, lx, eta, gamma, None).unwrap();
        let mut b = StokesSolver::with_method(l, lx, eta, gamma, None, Method::Sparse).unwrap();
        assert!(!a.is_sparse() && b.is_sparse());
        let fa = solve(&mut a, &fx, &fy, 0.3);
        let fb = solve(&mut b, &fx, &fy, 0.3);
        let scale = max_abs(&fa.psi);
        let d = fa
            .psi
            .iter()
            .zip(&fb.psi)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        // the same without the refinement step (for the docs)
        b.set_refinement(0);
        let fc = solve(&mut b, &fx, &fy, 0.3);
        let d0 = fa
            .psi
            .iter()
            .zip(&fc.psi)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        println!(
            "γ={gamma}: Fourier vs sparse max|Δψ|/max|ψ| = {:.1e} (sparse unrefined {:.1e})",
            d / scale,
            d0 / scale
        );
        assert!(d <= 1e-13 * scale);
    }
}

fn max_rel_diff(a: &Flow, b: &Flow) -> f64 {
    let scale = max_abs(&a.ux).max(max_abs(&a.uy));
    let d = |x: &[f64], y: &[f64]| {
        x.iter()
            .zip(y)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max)
    };
    d(&a.ux, &b.ux).max(d(&a.uy, &b.uy)) / scale
}

#[test]
fn stokes_capacitance_and_sparse_agree() {
    // the two obstacle backends are independent solves of the same system (Woodbury on the
    // Fourier solve; sparse Cholesky of the assembled 2-D operator with refinement)
    let study_wall = |l: usize, lx: usize, eta: f64| {
        // two half-disc asperities sunk into the walls (the yielding study's rough walls), chi
        // graded like the engine's penalty at the body edge
        let mut o = vec![0.0; l * lx];
        for (xc, yc) in [(lx as f64 * 0.5, 0.0), (0.0, l as f64)] {
            for r in 0..l {
                for c in 0..lx {
                    let dx = (c as f64 + 0.5 - xc)
                        .abs()
                        .min(lx as f64 - (c as f64 + 0.5 - xc).abs());
                    let rr = (dx * dx + (r as f64 + 0.5 - yc).powi(2)).sqrt();
                    o[r * lx + c] += 100.0 * eta * (8.0 - rr).clamp(0.0, 1.0);
                }
            }
        }
        o
    };
    type Case = (&'static str, usize, usize, f64, f64, Vec<f64>);
    let cases: Vec<Case> = vec![
        (
            "disc chi=50",
            24,
            40,
            0.8,
            0.0,
            disc(24, 40, 16.0, 10.8, 4.5, 50.0),
        ),
        (
            "disc chi=50 + friction",
            24,
            40,
            0.8,
            0.03,
            disc(24, 40, 16.0, 10.8, 4.5, 50.0),
        ),
        (
            "disc chi=1e4",
            64,
            128,
            1.0,
            0.0,
            disc(64, 128, 64.0, 32.0, 8.0, 1e4),
        ),
        (
            "study's walls",
            64,
            96,
            680.0,
            0.0,
            study_wall(64, 96, 680.0),
        ),
        (
            "odd grid",
            17,
            23,
            1.3,
            0.0,
            disc(17, 23, 11.0, 3.0, 3.5, 20.0),
        ),
    ];
    for (name, l, lx, eta, gamma, chi) in cases {
        let mut a = StokesSolver::new(l, lx, eta, gamma, Some(&chi)).unwrap();
        let mut b =
            StokesSolver::with_method(l, lx, eta, gamma, Some(&chi), Method::Sparse).unwrap();
        assert_eq!(
            (a.backend(), b.backend()),
            ("capacitance", "sparse"),
            "{name}"
        );
        let (fx, fy) = random_forces(l, lx, 11);
        let g = 0.2 * eta / (l * l) as f64;
        let (fa, fb) = (solve(&mut a, &fx, &fy, g), solve(&mut b, &fx, &fy, g));
        let d = max_rel_diff(&fa, &fb);
        let e = a.energy(&fx, &fy, g, &fa);
        let rel = (e.power - e.viscous - e.friction - e.obstacle).abs() / e.power.abs();
        let k = a.cap.as_ref().map_or(0, |c| c.faces.len());
        println!(
            "{name}: {k} obstacle faces, capacitance vs sparse max|Δu|/max|u| = {d:.1e}, \
             energy identity {rel:.1e}, max|div u| {:.1e}",
            fa.max_divergence()
        );
        assert!(d <= 1e-11, "{name}: {d}");
        assert!(rel <= 1e-11, "{name}: {rel}");
        assert!(fa.max_divergence() <= 1e-12, "{name}");
        // a second solve with other forces reuses the factor (nothing left over from the first)
        let (fx2, fy2) = random_forces(l, lx, 12);
        let (fa2, fb2) = (
            solve(&mut a, &fx2, &fy2, 0.0),
            solve(&mut b, &fx2, &fy2, 0.0),
        );
        assert!(max_rel_diff(&fa2, &fb2) <= 1e-11, "{name}: second solve");
        // and the correction matters: the obstacle-free solve differs
        let mut c = StokesSolver::new(l, lx, eta, gamma, None).unwrap();
        assert!(
            max_rel_diff(&solve(&mut c, &fx, &fy, g), &fa) > 1e-3,
            "{name}"
        );
    }
}

#[test]
fn stokes_many_obstacle_faces_take_the_sparse_backend() {
    // half the channel an obstacle: ~2 L Lx / 2 faces, beyond the capacitance limit
    let (l, lx) = (48usize, 64usize);
    let mut chi = vec![0.0; l * lx];
    chi[..l * lx / 2].fill(10.0);
    let s = StokesSolver::new(l, lx, 1.0, 0.0, Some(&chi)).unwrap();
    assert_eq!(s.backend(), "sparse");
    let small = disc(l, lx, 20.0, 20.0, 5.0, 10.0);
    let s = StokesSolver::new(l, lx, 1.0, 0.0, Some(&small)).unwrap();
    assert_eq!(s.backend(), "capacitance");
    assert_eq!(
        StokesSolver::new(l, lx, 1.0, 0.0, None).unwrap().backend(),
        "fourier"
    );
}

#[test]
fn stokes_obstacle_disc_holds_the_fluid_and_the_flow_goes_around() {
    let (l, lx, eta) = (64usize, 128usize, 1.0);
    let (xc, yc, rad) = (64.0, 32.0, 8.0);
    let uc = 1.0;
    let g = g_for_centreline(l, eta, 0.0, uc);
    let chi = disc(l, lx, xc, yc, rad, 1e4);
    let mut s = StokesSolver::new(l, lx, eta, 0.0, Some(&chi)).unwrap();
    let f = solve(&mut s, &vec![0.0; l * lx], &vec![0.0; (l + 1) * lx], g);
    let mut us = vec![0.0; l * lx];
    let mut vs = vec![0.0; l * lx];
    faces_to_sites(&f, &mut us, &mut vs).unwrap();
    let mut inside: f64 = 0.0;
    for k in 0..l * lx {
        if chi[k] > 0.0 {
            inside = inside.max(us[k].hypot(vs[k]));
        }
    }
    // through the column at the disc centre, the flux passes outside the disc
    let col = xc as usize;
    let q = f.flux();
    let q_out: f64 = (0..l)
        .filter(|&j| ((j as f64 + 0.5) - yc).abs() > rad)
        .map(|j| f.ux[j * lx + col])
        .sum();
    // deflection: upstream above the centre the fluid rises, downstream it falls
    let up = f.uy[(yc as usize + 4) * lx + (xc - rad - 3.0) as usize];
    let down = f.uy[(yc as usize + 4) * lx + (xc + rad + 2.0) as usize];
    let q0 = 2.0 / 3.0 * uc * l as f64;
    println!(
        "obstacle disc R=8, χ=1e4: max speed inside {:.2e} of centreline; Q/Q0 = {:.3}, \
         flux outside the disc at its centre column {:.5} of Q; u_y upstream {up:.3e}, downstream {down:.3e}",
        inside / uc,
        q / q0,
        q_out / q
    );
    assert!(inside <= 1e-3 * uc);
    assert!(q > 0.0 && q < q0);
    assert!((q_out / q - 1.0).abs() < 1e-3);
    assert!(up > 1e-3 * uc && down < -1e-3 * uc);
}

#[test]
fn stokes_bad_input_is_a_config_error() {
    let key = |r: Result<StokesSolver>| match r {
        Err(Error::Config { key, .. }) => key,
        other => panic!("expected a config error, got {other:?}"),
    };
    assert_eq!(key(StokesSolver::new(1, 8, 1.0, 0.0, None)), "L");
    assert_eq!(key(StokesSolver::new(8, 1, 1.0, 0.0, None)), "Lx");
    assert_eq!(key(StokesSolver::new(8, 8, 0.0, 0.0, None)), "eta");
    assert_eq!(key(StokesSolver::new(8, 8, f64::NAN, 0.0, None)), "eta");
    assert_eq!(key(StokesSolver::new(8, 8, 1.0, -0.1, None)), "friction");
    assert_eq!(
        key(StokesSolver::new(8, 8, 1.0, 0.0, Some(&[0.0; 63]))),
        "obstacle"
    );
    let mut neg = vec![0.0; 64];
    neg[3] = -1.0;
    assert_eq!(
        key(StokesSolver::new(8, 8, 1.0, 0.0, Some(&neg))),
        "obstacle"
    );
    let mut s = StokesSolver::new(8, 8, 1.0, 0.0, None).unwrap();
    let mut f = s.new_flow();
    let e = s.solve(&[0.0; 63], &[0.0; 72], 0.0, &mut f).unwrap_err();
    assert!(matches!(e, Error::Config { ref key, .. } if key == "fx"));
    let e = s.solve(&[0.0; 64], &[0.0; 64], 0.0, &mut f).unwrap_err();
    assert!(matches!(e, Error::Config { ref key, .. } if key == "fy"));
    let e = s
        .solve(&[0.0; 64], &[0.0; 72], f64::INFINITY, &mut f)
        .unwrap_err();
    assert!(matches!(e, Error::Config { ref key, .. } if key == "G"));
}

#[test]
fn stokes_site_face_averages() {
    let (l, lx) = (3usize, 4usize);
    let fx: Vec<f64> = (0..l * lx).map(|k| k as f64).collect();
    let fy: Vec<f64> = (0..l * lx).map(|k| (k * k) as f64).collect();
    let (mut ax, mut ay) = (vec![9.0; l * lx], vec![9.0; (l + 1) * lx]);
    sites_to_faces(l, lx, &fx, &fy, &mut ax, &mut ay).unwrap();
    // face x = 0 of row 1 lies between sites c = 3 (periodic image) and c = 0
    assert_eq!(ax[lx], 0.5 * (fx[lx + 3] + fx[lx]));
    assert_eq!(ax[lx + 2], 0.5 * (fx[lx + 1] + fx[lx + 2]));
    assert_eq!(ay[2 * lx + 1], 0.5 * (fy[lx + 1] + fy[2 * lx + 1]));
    assert!(ay[..lx].iter().chain(&ay[l * lx..]).all(|v| *v == 0.0));
}

#[test]
fn stokes_gradient_force_leaks_only_through_the_wall_weight() {
    // A discrete gradient force f = ∇_h φ (φ at the sites) is absorbed by the pressure except in
    // the two wall rows of u_x, where the W weight (3/4) breaks Cᵀ∇_h = 0: with those rows of f
    // divided by 3/4 (so that W f is the discrete gradient) the flow vanishes to round-off;
    // as it is, it drives a small flow, falling like O(h²) (measured).
    let eta = 1.0;
    let mut leaks = vec![];
    for &l in &[16usize, 32, 64] {
        let lx = 2 * l;
        let a = 2.0 * std::f64::consts::PI / l as f64;
        let q = 2.0 * std::f64::consts::PI / lx as f64;
        // amplitude so that max|∇φ| ~ 1/L² (the scale of the forces behind O(1) flows)
        let amp = 1.0 / (q * (l * l) as f64);
        let phi = |c: usize, r: usize| {
            amp * (q * (c as f64 + 0.5)).sin() * (1.0 + (a * (r as f64 + 0.5)).cos())
        };
        let mut fx = vec![0.0; l * lx];
        let mut fy = vec![0.0; (l + 1) * lx];
        for j in 0..l {
            for i in 0..lx {
                fx[j * lx + i] = phi(i, j) - phi((i + lx - 1) % lx, j);
            }
        }
        for j in 1..l {
            for i in 0..lx {
                fy[j * lx + i] = phi(i, j) - phi(i, j - 1);
            }
        }
        let fmax = max_abs(&fx).max(max_abs(&fy));
        let mut s = StokesSolver::new(l, lx, eta, 0.0, None).unwrap();
        let f = solve(&mut s, &fx, &fy, 0.0);
        let leak = max_abs(&f.ux).max(max_abs(&f.uy)) * eta / (fmax * (l * l) as f64);
        let mut fx0 = fx.clone();
        for k in (0..lx).chain((l - 1) * lx..l * lx) {
            fx0[k] /= WALL_WEIGHT;
        }
        let f0 = solve(&mut s, &fx0, &fy, 0.0);
        let rest = max_abs(&f0.ux).max(max_abs(&f0.uy)) * eta / (fmax * (l * l) as f64);
        println!("gradient force L={l}: max|u| η/(max|f| L²) = {leak:.3e}; wall rows of f divided by W: {rest:.1e}");
        assert!(rest < 1e-13, "{rest}");
        assert!(leak > 1e-6);
        leaks.push(leak);
    }
    let (r1, r2) = (leaks[0] / leaks[1], leaks[1] / leaks[2]);
    println!("gradient-force leak ratios {r1:.3} {r2:.3}");
    assert!(r1 > 3.0 && r2 > 3.0, "{r1} {r2}");
}

/// PCG on the obstacle system Cᵀ M C ψ = b preconditioned by the obstacle-free FFT solve (the
/// alternative to the sparse Cholesky): iterations to a relative residual `tol`.
fn pcg_iterations(s: &mut StokesSolver, b: &[f64], tol: f64, max_it: usize) -> usize {
    let (l, lx) = (s.l, s.lx);
    let n = b.len();
    let mut pre = Fourier::new(l, lx, s.eta, s.friction).unwrap();
    let apply = |s: &StokesSolver, x: &[f64], out: &mut [f64]| {
        let mut vel = vec![0.0; (2 * l - 1) * lx];
        let mut mv = vel.clone();
        let (vx, vy) = vel.split_at_mut(l * lx);
        StokesSolver::curl_apply(l, lx, x, vx, vy);
        s.m_apply(&vel, &mut mv);
        StokesSolver::curl_t_apply(l, lx, &mv, out);
    };
    let dot = |a: &[f64], c: &[f64]| a.iter().zip(c).map(|(x, y)| x * y).sum::<f64>();
    let mut x = vec![0.0; n];
    let mut r = b.to_vec();
    let mut z = r.clone();
    pre.solve(l, lx, &mut z, true, None);
    let mut p = z.clone();
    let mut rz = dot(&r, &z);
    let bn = dot(b, b).sqrt();
    let mut ap = vec![0.0; n];
    for it in 1..=max_it {
        apply(s, &p, &mut ap);
        let alpha = rz / dot(&p, &ap);
        for k in 0..n {
            x[k] += alpha * p[k];
            r[k] -= alpha * ap[k];
        }
        if dot(&r, &r).sqrt() <= tol * bn {
            return it;
        }
        z.copy_from_slice(&r);
        pre.solve(l, lx, &mut z, true, None);
        let rz2 = dot(&r, &z);
        for k in 0..n {
            p[k] = z[k] + rz2 / rz * p[k];
        }
        rz = rz2;
    }
    max_it
}

#[test]
fn stokes_pcg_alternative_needs_many_iterations() {
    // measured to choose the obstacle solver: with a disc of χ = 1e4 η the FFT-preconditioned CG
    // needs far more iterations than the cost of the sparse solve in FFT solves (docs).
    let eta = 1.0;
    for &(l, rad, chi) in &[(64usize, 4.0, 1e2), (64, 4.0, 1e4), (128, 8.0, 1e4)] {
        let lx = l;
        let c = l as f64 / 2.0;
        let obst = disc(l, lx, c, c, rad, chi);
        let mut s = StokesSolver::new(l, lx, eta, 0.0, Some(&obst)).unwrap();
        // the full ψ-space preconditioner is exact without an obstacle (1 iteration)
        let (fx, fy) = random_forces(l, lx, 9);
        let mut vel = vec![0.0; (2 * l - 1) * lx];
        for j in 0..l {
            for i in 0..lx {
                vel[j * lx + i] = wall_w(j, l) * fx[j * lx + i];
            }
        }
        vel[l * lx..].copy_from_slice(&fy[lx..l * lx]);
        let mut b = vec![0.0; (l - 1) * lx + 1];
        StokesSolver::curl_t_apply(l, lx, &vel, &mut b);
        let mut s0 = StokesSolver::new(l, lx, eta, 0.0, None).unwrap();
        let it0 = pcg_iterations(&mut s0, &b, 1e-10, 50);
        let it = pcg_iterations(&mut s, &b, 1e-10, 2000);
        println!("PCG (FFT preconditioner) L={l}, disc R={rad} χ={chi:.0e}: {it} iterations to 1e-10 (no obstacle: {it0})");
        assert!(it0 <= 2, "{it0}");
        assert!(it > 10);
    }
}

#[test]
fn stokes_small_and_odd_grids() {
    // odd Lx (no Nyquist bin), Lx = 2 (x-neighbours coincide), L = 2 (both u_x rows are wall
    // rows): the FFT and sparse paths agree, the divergence and energy identity hold, and the
    // empty channel is the parabola.
    for &(l, lx) in &[(2usize, 2usize), (2, 5), (3, 3), (5, 7), (9, 2), (12, 15)] {
        let (fx, fy) = random_forces(l, lx, (l * 100 + lx) as u64);
        let mut a = StokesSolver::new(l, lx, 0.9, 0.1, None).unwrap();
        let mut b = StokesSolver::with_method(l, lx, 0.9, 0.1, None, Method::Sparse).unwrap();
        let fa = solve(&mut a, &fx, &fy, 0.2);
        let fb = solve(&mut b, &fx, &fy, 0.2);
        let scale = max_abs(&fa.ux).max(max_abs(&fa.uy));
        let d = fa
            .ux
            .iter()
            .zip(&fb.ux)
            .chain(fa.uy.iter().zip(&fb.uy))
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(d <= 1e-13 * scale, "L={l} Lx={lx}: {d}");
        assert!(fa.max_divergence() <= 1e-14 * scale.max(1.0));
        let e = a.energy(&fx, &fy, 0.2, &fa);
        let rel = (e.power - e.viscous - e.friction - e.obstacle).abs() / e.power.abs();
        assert!(rel < 1e-13, "L={l} Lx={lx}: {rel}");
        let mut c = StokesSolver::new(l, lx, 2.0, 0.0, None).unwrap();
        let g = g_for_centreline(l, 2.0, 0.0, 1.0);
        let f = solve(&mut c, &vec![0.0; l * lx], &vec![0.0; (l + 1) * lx], g);
        for j in 0..l {
            let y = j as f64 + 0.5;
            let v = 4.0 * y * (l as f64 - y) / (l * l) as f64;
            assert!(
                (f.ux[j * lx] - v).abs() < 1e-14,
                "L={l}: {} vs {v}",
                f.ux[j * lx]
            );
        }
    }
}

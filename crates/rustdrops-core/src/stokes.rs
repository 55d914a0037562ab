//! Quasi-static Stokes (optionally Brinkman) flow in the periodic channel, solved for a
//! streamfunction on the staggered (MAC) grid of the engine's lattice.
//!
//! Model: `0 = η∇²u − γu − χu − ∇p + f + G x̂`, `∇·u = 0`, periodic in x (period `Lx`), no slip
//! `u = 0` at the walls `y = 0` and `y = L` (lattice units, h = 1). `χ ≥ 0` is an optional
//! Brinkman penalty (obstacles, e.g. frozen droplets), constant in time.
//!
//! # Grid (positions in the engine's frame: site (r, c) sits at (c + ½, r + ½))
//!
//! | array | shape (rows × cols) | entry `[j][i]` sits at | notes |
//! |-------|---------------------|------------------------|-------|
//! | `psi` | (L+1) × Lx | corner (x = i, y = j) | `psi[0][·] = 0` (gauge), `psi[L][·] = Q` (flux) |
//! | `ux`, `fx` | L × Lx | vertical face (x = i, y = j + ½) | on the site rows, between sites c = i−1 and c = i |
//! | `uy`, `fy` | (L+1) × Lx | horizontal face (x = i + ½, y = j) | rows 0 and L are the walls: `uy` is 0 there, `fy` there is ignored |
//! | obstacle `chi` | L × Lx | site (x = c + ½, y = r + ½) | averaged to the faces (mean of the two sites beside each face) |
//!
//! `u_x = ∂ψ/∂y`, `u_y = −∂ψ/∂x` as differences of corner values, so the discrete divergence at
//! each site (cell centre) vanishes identically (round-off).
//!
//! # Discretisation (variational)
//! `u = Cψ` (C the discrete curl above). ψ minimises
//! `½η a(u,u) + ½γ‖u‖²_W + ½⟨χu,u⟩_W − ⟨f + G x̂, u⟩_W`, i.e. solves the symmetric positive
//! definite system `Cᵀ M C ψ = Cᵀ W (f + G x̂)` with `M = W(−ηΔ_h + γ + χ)`.
//!
//! Wall treatment: the first and last `u_x` rows (y = ½ and y = L − ½) use the *quadratic* ghost
//! `u_ghost = −2u_0 + u_1/3` (the parabola through the wall value 0, u_0 and u_1), so the
//! y-Laplacian there is `(4/3)u_1 − 4u_0`, exact for parabolas: the empty channel with γ = 0 is
//! the continuum parabola `u_x = G y(L − y)/(2η)` to round-off. That row is not symmetric with the
//! interior ones; the diagonal weight `W` (3/4 on the two wall rows of `u_x`, 1 on every other
//! `u_x` row and on every `u_y` row) makes `W Δ_h` symmetric. `W` defines the inner product in
//! which the discrete energy identity holds:
//! `⟨f + G x̂, u⟩_W = η a(u,u) + γ‖u‖²_W + ⟨χu,u⟩_W` with
//! `⟨a,b⟩_W = Σ_faces w a b` and
//! `a(u,u) = Σ w_j (δ_x u_x)² + Σ (δ_y u_x)² + 2Σ(u_x,0² + u_x,L−1²) + Σ (δ_x u_y)² + Σ (δ_y u_y)²`
//! (the wall term is the half-cell gradient `u_0/(½)` over half a cell; see [`Energy`]).
//!
//! Solvers: without an obstacle, a real FFT in x (`realfft`) and per Fourier mode a constant SPD
//! pentadiagonal system in y (LDLᵀ factored once per mode, solved for all modes at once). The
//! k = 0 mode carries the mean flow and G; its top-wall corner value (the flux Q per unit length:
//! `Q = Σ_j u_x`) is a free unknown. Because u_y = 0 for k = 0, that mode is solved in velocity
//! space instead (a tridiagonal system for the u_x profile, conditioned ∝ L² instead of the ψ
//! biharmonic's ∝ L⁴; ψ is its running sum): this is what makes the empty channel exact to
//! 1e-14 at L = 128 (it was 3e-12 already at L = 33 through the ψ system). With an obstacle the operator is not diagonal in Fourier space.
//! It differs from the obstacle-free one only on the k faces where χ > 0, a rank-k correction,
//! so by default (k ≤ [`CAPACITANCE_MAX_FACES`]) it is solved by capacitance (Woodbury): with S the
//! obstacle-free solve (face force → face velocity), the obstacle's force g = −χ u on those faces
//! solves the k × k SPD system `(W_K χ_K⁻¹ + (W S)_KK) g = −W_K (S f)_K` (W S is symmetric: the
//! energy inner product), factored once (dense Cholesky), and u = S(f + g): two Fourier solves
//! and a k × k triangular pair per solve. Otherwise (many obstacle faces, or [`Method::Sparse`]),
//! the full 2-D system is factored once by faer's sparse Cholesky (AMD ordering, supernodal), and
//! each solve is two triangular solves plus one step of iterative refinement whose residual is
//! evaluated through the velocity, `Cᵀ(W(f + G x̂) − M Cψ)` (without it the ψ error is ~1e-10 of
//! max|ψ| at L = 48; with it 1e-15, measured in `stokes_fourier_and_sparse_agree`). The two
//! obstacle backends agree to ~1e-12 of the flow (`stokes_capacitance_and_sparse_agree`); the
//! capacitance one is 17x faster per solve on the study's rough walls
//! (benchmarks/obstacle_solver.py).

use std::sync::Arc;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::{factor::cholesky_in_place, solve::solve_in_place_with_conj};
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, LltRef, SymbolicCholesky};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, Mat, MatMut, Par, Side};
use realfft::num_complex::Complex;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};

use crate::error::{Error, Result};

/// Weight of the two wall rows of `u_x` (symmetrises the quadratic-ghost Laplacian).
pub const WALL_WEIGHT: f64 = 0.75;

/// Which linear solver [`StokesSolver`] uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Fourier/banded without an obstacle; with one, capacitance on top of it up to
    /// [`CAPACITANCE_MAX_FACES`] obstacle faces, sparse Cholesky beyond.
    Auto,
    /// Sparse Cholesky of the full 2-D system even without an obstacle (cross-checks).
    Sparse,
}

/// Most obstacle faces (χ > 0) the capacitance backend takes: its dense factor holds 8 k² bytes
/// (33 MB at 2048) and costs 2 k² flops per solve, the sparse solve's cost at about that k on
/// L = 128; beyond it [`Method::Auto`] takes the sparse Cholesky.
pub const CAPACITANCE_MAX_FACES: usize = 2048;

/// A velocity field with its streamfunction (layouts in the module docs, row-major).
#[derive(Debug, Clone, PartialEq)]
pub struct Flow {
    pub l: usize,
    pub lx: usize,
    /// L × Lx, at (x = i, y = j + ½).
    pub ux: Vec<f64>,
    /// (L+1) × Lx, at (x = i + ½, y = j); rows 0 and L (walls) are zero.
    pub uy: Vec<f64>,
    /// (L+1) × Lx, at (x = i, y = j); row 0 is 0, row L is the flux Q.
    pub psi: Vec<f64>,
}

impl Flow {
    pub fn new(l: usize, lx: usize) -> Self {
        Flow {
            l,
            lx,
            ux: vec![0.0; l * lx],
            uy: vec![0.0; (l + 1) * lx],
            psi: vec![0.0; (l + 1) * lx],
        }
    }

    /// Flux per unit length through a vertical line, `Q = Σ_j u_x` (= ψ at the top wall).
    pub fn flux(&self) -> f64 {
        self.psi[self.l * self.lx]
    }

    /// Largest |∇·u| over the sites (cell centres).
    pub fn max_divergence(&self) -> f64 {
        let (l, lx) = (self.l, self.lx);
        let mut m: f64 = 0.0;
        for j in 0..l {
            for i in 0..lx {
                let ip = (i + 1) % lx;
                let d = self.ux[j * lx + ip] - self.ux[j * lx + i] + self.uy[(j + 1) * lx + i]
                    - self.uy[j * lx + i];
                m = m.max(d.abs());
            }
        }
        m
    }
}

/// The terms of the discrete energy identity (see the module docs), each in the W inner
/// product: `power = viscous + friction + obstacle` holds to round-off at a solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Energy {
    /// ⟨f + G x̂, u⟩_W
    pub power: f64,
    /// η a(u, u)
    pub viscous: f64,
    /// γ ‖u‖²_W
    pub friction: f64,
    /// ⟨χu, u⟩_W
    pub obstacle: f64,
}

fn wall_w(j: usize, l: usize) -> f64 {
    if j == 0 || j + 1 == l {
        WALL_WEIGHT
    } else {
        1.0
    }
}

/// Symmetric y-operator of u_x row a (−W Δ_y, quadratic ghost): diagonal entry.
fn sx_diag(a: usize, l: usize) -> f64 {
    let mut d = 2.0;
    if a == 0 {
        d += 1.0;
    }
    if a + 1 == l {
        d += 1.0;
    }
    d
}

/// Averages a force given at the sites (x = c + ½, y = r + ½; L × Lx each) to the faces where
/// the velocity components live: `fx_face[j][i] = ½(f_x[j][i−1] + f_x[j][i])` (periodic) on
/// L × Lx, `fy_face[j][i] = ½(f_y[j−1][i] + f_y[j][i])` on (L+1) × Lx with the wall rows 0.
pub fn sites_to_faces(
    l: usize,
    lx: usize,
    fx_sites: &[f64],
    fy_sites: &[f64],
    fx_face: &mut [f64],
    fy_face: &mut [f64],
) -> Result<()> {
    check_len("fx", fx_sites.len(), l * lx)?;
    check_len("fy", fy_sites.len(), l * lx)?;
    check_len("fx", fx_face.len(), l * lx)?;
    check_len("fy", fy_face.len(), (l + 1) * lx)?;
    for j in 0..l {
        let (src, dst) = (&fx_sites[j * lx..][..lx], &mut fx_face[j * lx..][..lx]);
        // face i lies between sites i - 1 and i (periodic): no division per element
        dst[0] = 0.5 * (src[lx - 1] + src[0]);
        for i in 1..lx {
            dst[i] = 0.5 * (src[i - 1] + src[i]);
        }
    }
    fy_face[..lx].fill(0.0);
    fy_face[l * lx..].fill(0.0);
    for j in 1..l {
        for i in 0..lx {
            fy_face[j * lx + i] = 0.5 * (fy_sites[(j - 1) * lx + i] + fy_sites[j * lx + i]);
        }
    }
    Ok(())
}

/// Averages the face velocities of `flow` to the sites (L × Lx each):
/// `u_x(c+½) = ½(u_x[i=c] + u_x[i=c+1])`, `u_y(r+½) = ½(u_y[j=r] + u_y[j=r+1])`.
pub fn faces_to_sites(flow: &Flow, ux_sites: &mut [f64], uy_sites: &mut [f64]) -> Result<()> {
    let (l, lx) = (flow.l, flow.lx);
    check_len("ux", ux_sites.len(), l * lx)?;
    check_len("uy", uy_sites.len(), l * lx)?;
    for j in 0..l {
        for i in 0..lx {
            let ip = (i + 1) % lx;
            ux_sites[j * lx + i] = 0.5 * (flow.ux[j * lx + i] + flow.ux[j * lx + ip]);
            uy_sites[j * lx + i] = 0.5 * (flow.uy[j * lx + i] + flow.uy[(j + 1) * lx + i]);
        }
    }
    Ok(())
}

/// Pressure gradient G giving the empty channel (no force, no obstacle) the centreline speed
/// `u_c`, from the continuum profile: γ = 0: `G = 8ηu_c/L²` (exact for the discrete solution too,
/// which is the parabola); γ > 0: `G = γu_c / (1 − 1/cosh(κL/2))`, κ = √(γ/η) (the continuum
/// Brinkman profile; the discrete solution's centreline is within O(1/L²) of `u_c`).
pub fn g_for_centreline(l: usize, eta: f64, friction: f64, u_c: f64) -> f64 {
    let lf = l as f64;
    if friction == 0.0 {
        return 8.0 * eta * u_c / (lf * lf);
    }
    let half = (friction / eta).sqrt() * lf / 2.0;
    // 1 − 1/cosh(x), written to keep accuracy at small x
    let c = half.cosh();
    friction * u_c / ((c - 1.0) / c)
}

/// The continuum empty-channel profile u_x(y) for pressure gradient G (parabola or Brinkman).
pub fn channel_profile(l: usize, eta: f64, friction: f64, g: f64, y: f64) -> f64 {
    let lf = l as f64;
    if friction == 0.0 {
        return g * y * (lf - y) / (2.0 * eta);
    }
    let k = (friction / eta).sqrt();
    g / friction * (1.0 - (k * (y - lf / 2.0)).cosh() / (k * lf / 2.0).cosh())
}

fn check_len(key: &str, got: usize, want: usize) -> Result<()> {
    if got != want {
        return Err(Error::config(
            key,
            format!("has {got} entries, expected {want}"),
        ));
    }
    Ok(())
}

/// Per-mode banded LDLᵀ solver (no obstacle).
struct Fourier {
    nk: usize,
    r2c: Arc<dyn RealToComplex<f64>>,
    c2r: Arc<dyn ComplexToReal<f64>>,
    /// L[n][n−1], L[n][n−2] and 1/D[n], layout [n * nk + k], n = 0..L−1 ↔ ψ row j = n + 1.
    l1: Vec<f64>,
    l2: Vec<f64>,
    dinv: Vec<f64>,
    spec: Vec<Complex<f64>>,
    row: Vec<f64>,
    scratch: Vec<Complex<f64>>,
    /// k = 0: LDLᵀ of the tridiagonal u_x-profile operator P = ηS + γW (multipliers, 1/D).
    tl: Vec<f64>,
    tdinv: Vec<f64>,
}

impl Fourier {
    fn new(l: usize, lx: usize, eta: f64, gamma: f64) -> Result<Self> {
        let nk = lx / 2 + 1;
        let mut planner = RealFftPlanner::<f64>::new();
        let r2c = planner.plan_fft_forward(lx);
        let c2r = planner.plan_fft_inverse(lx);
        let nscr = r2c.get_scratch_len().max(c2r.get_scratch_len());
        let mut l1 = vec![0.0; l * nk];
        let mut l2 = vec![0.0; l * nk];
        let mut dinv = vec![0.0; l * nk];
        let mut d = vec![0.0; l];
        let mut b1 = vec![0.0; l];
        let mut b2 = vec![0.0; l];
        let mut a0 = vec![0.0; l];
        for k in 0..nk {
            let th = std::f64::consts::PI * k as f64 / lx as f64;
            let s2 = if k == 0 {
                0.0
            } else {
                (2.0 * th.sin()).powi(2)
            };
            mode_bands(l, eta, gamma, s2, k == 0, &mut a0, &mut b1, &mut b2);
            for n in 0..l {
                let l2n = if n >= 2 { b2[n] / d[n - 2] } else { 0.0 };
                let mut l1n = if n >= 1 { b1[n] } else { 0.0 };
                if n >= 2 {
                    l1n -= l2n * d[n - 2] * l1[(n - 1) * nk + k];
                }
                if n >= 1 {
                    l1n /= d[n - 1];
                }
                let mut dn = a0[n];
                if n >= 1 {
                    dn -= l1n * l1n * d[n - 1];
                }
                if n >= 2 {
                    dn -= l2n * l2n * d[n - 2];
                }
                if !(dn > 0.0 && dn.is_finite()) {
                    return Err(Error::config(
                        "eta",
                        format!("flow operator not positive definite (mode {k}, row {n})"),
                    ));
                }
                d[n] = dn;
                l1[n * nk + k] = l1n;
                l2[n * nk + k] = l2n;
                dinv[n * nk + k] = 1.0 / dn;
            }
        }
        let (mut tl, mut tdinv) = (vec![0.0; l], vec![0.0; l]);
        let mut dprev = 0.0;
        for a in 0..l {
            let p = eta * sx_diag(a, l) + gamma * wall_w(a, l);
            let la = if a == 0 { 0.0 } else { -eta / dprev };
            let da = p - la * la * dprev;
            tl[a] = la;
            tdinv[a] = 1.0 / da;
            dprev = da;
        }
        Ok(Fourier {
            tl,
            tdinv,
            nk,
            r2c,
            c2r,
            l1,
            l2,
            dinv,
            spec: vec![Complex::new(0.0, 0.0); l * nk],
            row: vec![0.0; lx],
            scratch: vec![Complex::new(0.0, 0.0); nscr],
        })
    }

    /// The k = 0 mode in velocity space: the x-uniform u_x profile `ubar` solves the tridiagonal
    /// `P ū = W(⟨f_x⟩_x + G)` (its ψ is the running sum; u_y = 0). Conditioned like a Laplacian
    /// (∝ L²), not like the ψ biharmonic (∝ L⁴): the empty channel comes out to round-off.
    fn solve_mean(&self, l: usize, lx: usize, fx: &[f64], g: f64, ubar: &mut [f64]) {
        let inv = 1.0 / lx as f64;
        for a in 0..l {
            let m = fx[a * lx..(a + 1) * lx].iter().sum::<f64>() * inv;
            let r = wall_w(a, l) * (m + g);
            ubar[a] = if a == 0 {
                r
            } else {
                r - self.tl[a] * ubar[a - 1]
            };
        }
        for (u, d) in ubar.iter_mut().zip(&self.tdinv) {
            *u *= d;
        }
        for a in (0..l - 1).rev() {
            ubar[a] -= self.tl[a + 1] * ubar[a + 1];
        }
    }

    /// Solves in place on the dof vector (rows j = 1..L−1 of ψ, then Q) for the k ≠ 0 part
    /// (ψ with zero x-mean; Q = 0).
    /// `full`: solve the k = 0 mode too, in ψ space (the whole ψ system; used as the
    /// preconditioner in the PCG measurement of the tests).
    ///
    /// `forces`: build the right-hand side rows Cᵀ W f directly from (fx, fy) instead of reading
    /// them from `x` (one pass instead of four; G is uniform, i.e. k = 0 only, and not needed).
    fn solve(
        &mut self,
        l: usize,
        lx: usize,
        x: &mut [f64],
        full: bool,
        forces: Option<(&[f64], &[f64])>,
    ) {
        let nk = self.nk;
        let bq = x[(l - 1) * lx];
        for j in 1..l {
            if let Some((fx, fy)) = forces {
                let (wb, wa) = (wall_w(j - 1, l), wall_w(j, l));
                let (below, above) = (&fx[(j - 1) * lx..j * lx], &fx[j * lx..(j + 1) * lx]);
                let uy = &fy[j * lx..(j + 1) * lx];
                self.row[0] = wb * below[0] - wa * above[0] + uy[0] - uy[lx - 1];
                for i in 1..lx {
                    self.row[i] = wb * below[i] - wa * above[i] + uy[i] - uy[i - 1];
                }
            } else {
                self.row.copy_from_slice(&x[(j - 1) * lx..j * lx]);
            }
            self.r2c
                .process_with_scratch(
                    &mut self.row,
                    &mut self.spec[(j - 1) * nk..j * nk],
                    &mut self.scratch,
                )
                .expect("realfft forward: sizes fixed at construction");
        }
        // the k = 0 mode (mean flow, flux) is solved separately in velocity space
        // (`solve_mean`): zero it here, and the top-wall row (only k = 0 lives there).
        self.spec[(l - 1) * nk..l * nk].fill(Complex::new(0.0, 0.0));
        if full {
            // ψ(·, L) = Q for all i: its k = 0 bin is Σ_i b = b_Q
            self.spec[(l - 1) * nk] = Complex::new(bq, 0.0);
        } else {
            for n in 0..l - 1 {
                self.spec[n * nk] = Complex::new(0.0, 0.0);
            }
        }
        // forward substitution, unit lower triangular, all modes at once
        for n in 0..l {
            let (done, rest) = self.spec.split_at_mut(n * nk);
            let cur = &mut rest[..nk];
            if n >= 1 {
                let prev = &done[(n - 1) * nk..n * nk];
                let l1 = &self.l1[n * nk..(n + 1) * nk];
                for k in 0..nk {
                    cur[k] -= prev[k] * l1[k];
                }
            }
            if n >= 2 {
                let prev2 = &done[(n - 2) * nk..(n - 1) * nk];
                let l2 = &self.l2[n * nk..(n + 1) * nk];
                for k in 0..nk {
                    cur[k] -= prev2[k] * l2[k];
                }
            }
        }
        for (s, d) in self.spec.iter_mut().zip(&self.dinv) {
            *s *= *d;
        }
        for n in (0..l).rev() {
            let (cur_part, after) = self.spec.split_at_mut((n + 1) * nk);
            let cur = &mut cur_part[n * nk..];
            if n + 1 < l {
                let next = &after[..nk];
                let l1 = &self.l1[(n + 1) * nk..(n + 2) * nk];
                for k in 0..nk {
                    cur[k] -= next[k] * l1[k];
                }
            }
            if n + 2 < l {
                let next2 = &after[nk..2 * nk];
                let l2 = &self.l2[(n + 2) * nk..(n + 3) * nk];
                for k in 0..nk {
                    cur[k] -= next2[k] * l2[k];
                }
            }
        }
        let inv = 1.0 / lx as f64;
        x[(l - 1) * lx] = if full {
            self.spec[(l - 1) * nk].re * inv
        } else {
            0.0
        };
        for j in 1..l {
            let s = &mut self.spec[(j - 1) * nk..j * nk];
            s[0].im = 0.0;
            if lx % 2 == 0 {
                s[nk - 1].im = 0.0;
            }
            self.c2r
                .process_with_scratch(s, &mut self.row, &mut self.scratch)
                .expect("realfft inverse: sizes fixed, edge bins real");
            for (o, r) in x[(j - 1) * lx..j * lx].iter_mut().zip(&self.row) {
                *o = r * inv;
            }
        }
    }
}

/// Bands of the mode-k matrix over the unknowns n = 0..L−1 (ψ row j = n + 1): diagonal `a0`,
/// `a1[n] = A(n, n−1)`, `a2[n] = A(n, n−2)`. `A = DᵀPD + s²Q` (u_x part and u_y part); for
/// k ≠ 0 the top-wall row (n = L−1) is decoupled (identity), ψ there being 0. (The k = 0 factor
/// is computed too but unused: that mode's right-hand side is zeroed and `solve_mean` solves it.)
#[allow(clippy::too_many_arguments)]
fn mode_bands(
    l: usize,
    eta: f64,
    gamma: f64,
    s2: f64,
    zero_mode: bool,
    a0: &mut [f64],
    a1: &mut [f64],
    a2: &mut [f64],
) {
    let li = l as isize;
    // P: tridiagonal u_x-row operator for this mode (indices 0..L−1)
    let p = |a: isize, b: isize| -> f64 {
        if a < 0 || b < 0 || a >= li || b >= li {
            return 0.0;
        }
        if a == b {
            let au = a as usize;
            eta * sx_diag(au, l) + (eta * s2 + gamma) * wall_w(au, l)
        } else if (a - b).abs() == 1 {
            -eta
        } else {
            0.0
        }
    };
    // (DᵀPD)(m, n) over ψ rows m, n = 0..L, u_x row a = ψ(a+1) − ψ(a)
    let dpd = |m: isize, n: isize| p(m - 1, n - 1) - p(m - 1, n) - p(m, n - 1) + p(m, n);
    // Q: u_y rows 1..L−1, Dirichlet at the walls
    let q = |m: isize, n: isize| -> f64 {
        if m < 1 || n < 1 || m > li - 1 || n > li - 1 {
            return 0.0;
        }
        if m == n {
            2.0 * eta + eta * s2 + gamma
        } else if (m - n).abs() == 1 {
            -eta
        } else {
            0.0
        }
    };
    for nn in 0..l {
        let j = nn as isize + 1;
        a0[nn] = dpd(j, j) + s2 * q(j, j);
        a1[nn] = if nn >= 1 {
            dpd(j, j - 1) + s2 * q(j, j - 1)
        } else {
            0.0
        };
        a2[nn] = if nn >= 2 {
            dpd(j, j - 2) + s2 * q(j, j - 2)
        } else {
            0.0
        };
    }
    if !zero_mode {
        a0[l - 1] = 1.0;
        a1[l - 1] = 0.0;
        a2[l - 1] = 0.0;
    }
}

/// The obstacle as a rank-k correction of the Fourier solve (module docs).
struct Capacitance {
    /// Velocity index (the `vel` layout) of each obstacle face.
    faces: Vec<usize>,
    /// Per face: its ψ dofs with the curl coefficients, and its ū row (u_x faces).
    curl: Vec<[(Option<usize>, f64); 2]>,
    row: Vec<Option<usize>>,
    /// W at each face.
    w: Vec<f64>,
    /// Lower Cholesky factor of `W_K χ_K⁻¹ + (W S)_KK`.
    factor: Mat<f64>,
    g: Vec<f64>,
    /// The correction's face forces (zero off the obstacle faces) and its solution.
    fx: Vec<f64>,
    fy: Vec<f64>,
    dof: Vec<f64>,
    ubar: Vec<f64>,
}

impl Capacitance {
    /// Velocity of face `a` from a Fourier-path solution (ψ′ dofs with Q′ = 0, and ū).
    fn face_velocity(&self, a: usize, dof: &[f64], ubar: &[f64]) -> f64 {
        let mut u = self.row[a].map_or(0.0, |j| ubar[j]);
        for (p, c) in self.curl[a] {
            if let Some(p) = p {
                u += c * dof[p];
            }
        }
        u
    }

    /// Index into `fx` ((L × Lx)) or `fy` ((L+1) × Lx) of face v, and which.
    fn force_slot(v: usize, l: usize, lx: usize) -> (bool, usize) {
        if v < l * lx {
            (true, v)
        } else {
            (false, lx + (v - l * lx))
        }
    }

    fn set_forces(&mut self, l: usize, lx: usize, vals: Option<&[f64]>) {
        for (a, &v) in self.faces.iter().enumerate() {
            let val = vals.map_or(0.0, |g| g[a]);
            match Self::force_slot(v, l, lx) {
                (true, i) => self.fx[i] = val,
                (false, i) => self.fy[i] = val,
            }
        }
    }

    /// The obstacle-free solution (into `self.dof`, `self.ubar`) of `values` as forces on the
    /// obstacle faces (zero elsewhere, G = 0); the force buffers are left zero.
    fn respond(&mut self, f: &mut Fourier, l: usize, lx: usize, values: &[f64]) {
        self.set_forces(l, lx, Some(values));
        f.solve(l, lx, &mut self.dof, false, Some((&self.fx, &self.fy)));
        f.solve_mean(l, lx, &self.fx, 0.0, &mut self.ubar);
        self.set_forces(l, lx, None);
    }

    /// Adds the obstacle's correction to the obstacle-free solution (dof, ubar) in place.
    fn correct(&mut self, f: &mut Fourier, l: usize, lx: usize, dof: &mut [f64], ubar: &mut [f64]) {
        let mut g = std::mem::take(&mut self.g);
        for (a, ga) in g.iter_mut().enumerate() {
            *ga = -self.w[a] * self.face_velocity(a, dof, ubar);
        }
        let k = g.len();
        solve_in_place_with_conj(
            self.factor.as_ref(),
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut g, k, 1),
            Par::Seq,
            MemStack::new(&mut []),
        );
        self.respond(f, l, lx, &g);
        self.g = g;
        for (d, c) in dof.iter_mut().zip(&self.dof) {
            *d += c;
        }
        for (u, c) in ubar.iter_mut().zip(&self.ubar) {
            *u += c;
        }
    }
}

/// Sparse Cholesky of the full 2-D system (obstacles).
struct Sparse {
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
    mem: MemBuffer,
}

/// Stokes solver for one channel geometry, built (and factored) once; `solve` allocates nothing.
pub struct StokesSolver {
    l: usize,
    lx: usize,
    eta: f64,
    friction: f64,
    /// Obstacle penalty on the u_x faces (L × Lx) and u_y faces ((L+1) × Lx, wall rows 0).
    chi_x: Vec<f64>,
    chi_y: Vec<f64>,
    has_obstacle: bool,
    fourier: Option<Fourier>,
    /// With `fourier`: the obstacle's capacitance correction.
    cap: Option<Capacitance>,
    sparse: Option<Sparse>,
    /// ψ dofs: rows j = 1..L−1 (each Lx, row-major), then Q.
    dof: Vec<f64>,
    /// k = 0 u_x profile (Fourier path; zero on the sparse path).
    ubar: Vec<f64>,
    /// sparse path, iterative refinement: right-hand side, velocity and M·velocity buffers.
    rhs: Vec<f64>,
    res: Vec<f64>,
    vel: Vec<f64>,
    mvel: Vec<f64>,
    /// Refinement steps after the sparse solve (residual evaluated in velocity space).
    refine: usize,
}

impl std::fmt::Debug for StokesSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StokesSolver")
            .field("L", &self.l)
            .field("Lx", &self.lx)
            .field("eta", &self.eta)
            .field("friction", &self.friction)
            .field("obstacle", &self.has_obstacle)
            .field("backend", &self.backend())
            .finish()
    }
}

impl StokesSolver {
    /// `obstacle`: the penalty χ ≥ 0 at the sites (L × Lx, row-major, entry [r][c] at
    /// (c + ½, r + ½)), or None. An all-zero obstacle counts as none.
    pub fn new(
        l: usize,
        lx: usize,
        eta: f64,
        friction: f64,
        obstacle: Option<&[f64]>,
    ) -> Result<Self> {
        Self::with_method(l, lx, eta, friction, obstacle, Method::Auto)
    }

    pub fn with_method(
        l: usize,
        lx: usize,
        eta: f64,
        friction: f64,
        obstacle: Option<&[f64]>,
        method: Method,
    ) -> Result<Self> {
        if l < 2 {
            return Err(Error::config(
                "L",
                format!("must be >= 2 for the flow, got {l}"),
            ));
        }
        if lx < 2 {
            return Err(Error::config(
                "Lx",
                format!("must be >= 2 for the flow, got {lx}"),
            ));
        }
        if !(eta > 0.0 && eta.is_finite()) {
            return Err(Error::config(
                "eta",
                format!("must be finite and > 0, got {eta}"),
            ));
        }
        if !(friction >= 0.0 && friction.is_finite()) {
            return Err(Error::config(
                "friction",
                format!("must be finite and >= 0, got {friction}"),
            ));
        }
        let mut chi_x = vec![0.0; l * lx];
        let mut chi_y = vec![0.0; (l + 1) * lx];
        let mut has_obstacle = false;
        if let Some(chi) = obstacle {
            check_len("obstacle", chi.len(), l * lx)?;
            if let Some(bad) = chi.iter().find(|v| !(**v >= 0.0 && v.is_finite())) {
                return Err(Error::config(
                    "obstacle",
                    format!("must be finite and >= 0 everywhere, found {bad}"),
                ));
            }
            has_obstacle = chi.iter().any(|v| *v > 0.0);
            for j in 0..l {
                for i in 0..lx {
                    let im = (i + lx - 1) % lx;
                    chi_x[j * lx + i] = 0.5 * (chi[j * lx + im] + chi[j * lx + i]);
                }
            }
            for j in 1..l {
                for i in 0..lx {
                    chi_y[j * lx + i] = 0.5 * (chi[(j - 1) * lx + i] + chi[j * lx + i]);
                }
            }
        }
        let ndof = (l - 1) * lx + 1;
        let mut s = StokesSolver {
            l,
            lx,
            eta,
            friction,
            chi_x,
            chi_y,
            has_obstacle,
            fourier: None,
            cap: None,
            sparse: None,
            dof: vec![0.0; ndof],
            ubar: vec![0.0; l],
            rhs: vec![0.0; ndof],
            res: vec![0.0; ndof],
            vel: vec![0.0; (2 * l - 1) * lx],
            mvel: vec![0.0; (2 * l - 1) * lx],
            refine: 1,
        };
        let n_faces = s.obstacle_faces().len();
        if method == Method::Sparse || n_faces > CAPACITANCE_MAX_FACES {
            s.sparse = Some(s.factor_sparse()?);
        } else {
            s.fourier = Some(Fourier::new(l, lx, eta, friction)?);
            if has_obstacle {
                s.cap = Some(s.factor_capacitance()?);
            }
        }
        Ok(s)
    }

    /// Velocity indices (the `vel` layout) of the faces where χ > 0.
    fn obstacle_faces(&self) -> Vec<usize> {
        let (l, lx) = (self.l, self.lx);
        let ux = (0..l * lx).filter(|&v| self.chi_x[v] > 0.0);
        let uy = (lx..l * lx)
            .filter(|&i| self.chi_y[i] > 0.0)
            .map(|i| l * lx + i - lx);
        ux.chain(uy).collect()
    }

    /// The capacitance matrix `W_K χ_K⁻¹ + (W S)_KK`, one obstacle-free solve per obstacle face,
    /// and its Cholesky factor.
    fn factor_capacitance(&mut self) -> Result<Capacitance> {
        let (l, lx) = (self.l, self.lx);
        let faces = self.obstacle_faces();
        let k = faces.len();
        let curl: Vec<_> = faces.iter().map(|&v| self.curl_row(v)).collect();
        let row: Vec<_> = faces
            .iter()
            .map(|&v| (v < l * lx).then_some(v / lx))
            .collect();
        let w: Vec<_> = faces
            .iter()
            .map(|&v| if v < l * lx { wall_w(v / lx, l) } else { 1.0 })
            .collect();
        let chi: Vec<_> = faces
            .iter()
            .map(|&v| match Capacitance::force_slot(v, l, lx) {
                (true, i) => self.chi_x[i],
                (false, i) => self.chi_y[i],
            })
            .collect();
        let mut c = Capacitance {
            faces,
            curl,
            row,
            w,
            factor: Mat::zeros(k, k),
            g: vec![0.0; k],
            fx: vec![0.0; l * lx],
            fy: vec![0.0; (l + 1) * lx],
            dof: vec![0.0; self.dof.len()],
            ubar: vec![0.0; l],
        };
        let f = self
            .fourier
            .as_mut()
            .expect("capacitance sits on the Fourier solve");
        let mut unit = vec![0.0; k];
        for b in 0..k {
            unit[b] = 1.0;
            c.respond(f, l, lx, &unit);
            unit[b] = 0.0;
            for a in 0..k {
                c.factor[(a, b)] = c.w[a] * c.face_velocity(a, &c.dof, &c.ubar);
            }
        }
        for (a, chi_a) in chi.iter().enumerate() {
            for b in 0..a {
                let m = 0.5 * (c.factor[(a, b)] + c.factor[(b, a)]);
                c.factor[(a, b)] = m;
                c.factor[(b, a)] = m;
            }
            c.factor[(a, a)] += c.w[a] / chi_a;
        }
        let fail =
            |what: String| Error::config("obstacle", format!("capacitance Cholesky: {what}"));
        let mut mem = MemBuffer::try_new(
            faer::linalg::cholesky::llt::factor::cholesky_in_place_scratch::<f64>(
                k,
                Par::Seq,
                Default::default(),
            ),
        )
        .map_err(|e| fail(format!("{e:?}")))?;
        cholesky_in_place(
            c.factor.as_mut(),
            Default::default(),
            Par::Seq,
            MemStack::new(&mut mem),
            Default::default(),
        )
        .map_err(|e| fail(format!("{e:?}")))?;
        Ok(c)
    }

    pub fn l(&self) -> usize {
        self.l
    }
    pub fn lx(&self) -> usize {
        self.lx
    }
    /// True when the sparse Cholesky backend is in use.
    pub fn is_sparse(&self) -> bool {
        self.sparse.is_some()
    }

    /// The backend in use: "fourier" (no obstacle), "capacitance" (obstacle on top of the
    /// Fourier solve) or "sparse".
    pub fn backend(&self) -> &'static str {
        match (&self.sparse, &self.cap) {
            (Some(_), _) => "sparse",
            (None, Some(_)) => "capacitance",
            (None, None) => "fourier",
        }
    }

    /// An output buffer of the right shape.
    pub fn new_flow(&self) -> Flow {
        Flow::new(self.l, self.lx)
    }

    /// ψ-dof index of corner (i, j), j = 0..L: None at the bottom wall (ψ = 0).
    fn dof_of(&self, i: usize, j: usize) -> Option<usize> {
        if j == 0 {
            None
        } else if j == self.l {
            Some((self.l - 1) * self.lx)
        } else {
            Some((j - 1) * self.lx + i)
        }
    }

    /// Velocity dof v (u_x: j·Lx + i, j < L; u_y: L·Lx + (j−1)·Lx + i, 1 ≤ j ≤ L−1) as ±ψ dofs.
    fn curl_row(&self, v: usize) -> [(Option<usize>, f64); 2] {
        let (l, lx) = (self.l, self.lx);
        if v < l * lx {
            let (j, i) = (v / lx, v % lx);
            [(self.dof_of(i, j + 1), 1.0), (self.dof_of(i, j), -1.0)]
        } else {
            let w = v - l * lx;
            let (j, i) = (w / lx + 1, w % lx);
            [
                (self.dof_of(i, j), 1.0),
                (self.dof_of((i + 1) % lx, j), -1.0),
            ]
        }
    }

    /// Row v of M = W(−ηΔ_h + γ + χ) (≤ 5 entries; x-neighbours coincide when Lx = 2).
    fn m_row(&self, v: usize, out: &mut Vec<(usize, f64)>) {
        let (l, lx, eta, g) = (self.l, self.lx, self.eta, self.friction);
        out.clear();
        let ip = |i: usize| (i + 1) % lx;
        let im = |i: usize| (i + lx - 1) % lx;
        if v < l * lx {
            let (j, i) = (v / lx, v % lx);
            let w = wall_w(j, l);
            out.push((v, eta * (2.0 * w + sx_diag(j, l)) + (g + self.chi_x[v]) * w));
            out.push((j * lx + ip(i), -eta * w));
            out.push((j * lx + im(i), -eta * w));
            if j >= 1 {
                out.push((v - lx, -eta));
            }
            if j + 1 < l {
                out.push((v + lx, -eta));
            }
        } else {
            let w0 = v - l * lx;
            let (j, i) = (w0 / lx + 1, w0 % lx);
            let base = l * lx;
            out.push((v, 4.0 * eta + g + self.chi_y[j * lx + i]));
            out.push((base + (j - 1) * lx + ip(i), -eta));
            out.push((base + (j - 1) * lx + im(i), -eta));
            if j >= 2 {
                out.push((v - lx, -eta));
            }
            if j + 1 < l {
                out.push((v + lx, -eta));
            }
        }
    }

    /// Velocity dofs touching ψ-dof q, with the curl coefficient.
    fn curl_col(&self, q: usize, out: &mut Vec<(usize, f64)>) {
        let (l, lx) = (self.l, self.lx);
        out.clear();
        if q == (l - 1) * lx {
            for i in 0..lx {
                out.push(((l - 1) * lx + i, 1.0));
            }
            return;
        }
        let (j, i) = (q / lx + 1, q % lx);
        out.push(((j - 1) * lx + i, 1.0)); // u_x(i, j−1) = ψ(i,j) − ψ(i,j−1)
        out.push((j * lx + i, -1.0)); // u_x(i, j) = ψ(i,j+1) − ψ(i,j)
        let base = l * lx + (j - 1) * lx;
        out.push((base + i, 1.0)); // u_y(i, j) = ψ(i,j) − ψ(i+1,j)
        out.push((base + (i + lx - 1) % lx, -1.0)); // u_y(i−1, j)
    }

    fn factor_sparse(&self) -> Result<Sparse> {
        let n = self.dof.len();
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::new();
        let mut vals = Vec::new();
        col_ptr.push(0usize);
        let (mut cc, mut mr, mut acc) = (Vec::new(), Vec::new(), Vec::<(usize, f64)>::new());
        for q in 0..n {
            acc.clear();
            self.curl_col(q, &mut cc);
            for &(b, cb) in &cc {
                self.m_row(b, &mut mr);
                for &(a, m) in &mr {
                    for (p, ca) in self.curl_row(a) {
                        if let Some(p) = p {
                            if p >= q {
                                acc.push((p, ca * m * cb));
                            }
                        }
                    }
                }
            }
            acc.sort_unstable_by_key(|e| e.0);
            let mut last = usize::MAX;
            for &(p, v) in &acc {
                if p == last {
                    *vals.last_mut().unwrap() += v;
                } else {
                    row_idx.push(p);
                    vals.push(v);
                    last = p;
                }
            }
            col_ptr.push(row_idx.len());
        }
        let symb = SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &row_idx);
        let mat = SparseColMatRef::new(symb, &vals);
        let fail = |what: String| Error::config("obstacle", format!("sparse Cholesky: {what}"));
        let symbolic = factorize_symbolic_cholesky(
            mat.symbolic(),
            Side::Lower,
            Default::default(),
            Default::default(),
        )
        .map_err(|e| fail(format!("{e:?}")))?;
        let mut values = vec![0.0; symbolic.len_val()];
        {
            let mut fmem = MemBuffer::try_new(
                symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()),
            )
            .map_err(|e| fail(format!("{e:?}")))?;
            symbolic
                .factorize_numeric_llt::<f64>(
                    &mut values,
                    mat,
                    Side::Lower,
                    Default::default(),
                    Par::Seq,
                    MemStack::new(&mut fmem),
                    Default::default(),
                )
                .map_err(|e| fail(format!("{e:?}")))?;
        }
        let mem = MemBuffer::try_new(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq))
            .map_err(|e| fail(format!("{e:?}")))?;
        Ok(Sparse {
            symbolic,
            values,
            mem,
        })
    }

    /// Number of iterative-refinement steps after a sparse solve (default 1; each costs one more
    /// pair of triangular solves). No effect on the Fourier path.
    pub fn set_refinement(&mut self, steps: usize) {
        self.refine = steps;
    }

    /// (vx, vy) = C ψ (u_x rows 0..L−1; u_y rows 1..L−1). Written without
    /// per-entry branches or modulo (the hot loop of every solve).
    fn curl_apply(l: usize, lx: usize, x: &[f64], vx: &mut [f64], vy: &mut [f64]) {
        let q = x[(l - 1) * lx];
        for j in 0..l {
            let out = &mut vx[j * lx..(j + 1) * lx];
            match (j, j + 1 == l) {
                (0, true) => out.fill(q),
                (0, false) => out.copy_from_slice(&x[..lx]),
                (_, true) => {
                    for (o, b) in out.iter_mut().zip(&x[(j - 1) * lx..j * lx]) {
                        *o = q - b;
                    }
                }
                _ => {
                    let (lo, up) = (&x[(j - 1) * lx..j * lx], &x[j * lx..(j + 1) * lx]);
                    for ((o, a), b) in out.iter_mut().zip(up).zip(lo) {
                        *o = a - b;
                    }
                }
            }
        }
        for j in 1..l {
            let row = &x[(j - 1) * lx..j * lx];
            let out = &mut vy[(j - 1) * lx..j * lx];
            for ((o, a), b) in out.iter_mut().zip(row).zip(&row[1..]) {
                *o = a - b;
            }
            out[lx - 1] = row[lx - 1] - row[0];
        }
    }

    /// x = Cᵀ vel.
    fn curl_t_apply(l: usize, lx: usize, vel: &[f64], x: &mut [f64]) {
        let (vx, vy) = vel.split_at(l * lx);
        // ψ row j (1..L−1) gets u_x row j−1 minus u_x row j, plus u_y(i) − u_y(i−1) of row j
        for j in 1..l {
            let out = &mut x[(j - 1) * lx..j * lx];
            let (below, above) = (&vx[(j - 1) * lx..j * lx], &vx[j * lx..(j + 1) * lx]);
            let uy = &vy[(j - 1) * lx..j * lx];
            out[0] = below[0] - above[0] + uy[0] - uy[lx - 1];
            for i in 1..lx {
                out[i] = below[i] - above[i] + uy[i] - uy[i - 1];
            }
        }
        x[(l - 1) * lx] = vx[(l - 1) * lx..].iter().sum();
    }

    /// out = M vel, M = W(−ηΔ_h + γ + χ) (same stencil as `m_row`).
    fn m_apply(&self, vel: &[f64], out: &mut [f64]) {
        let (l, lx, eta, g) = (self.l, self.lx, self.eta, self.friction);
        for j in 0..l {
            let w = wall_w(j, l);
            for i in 0..lx {
                let v = j * lx + i;
                let (ip, im) = (j * lx + (i + 1) % lx, j * lx + (i + lx - 1) % lx);
                let mut r = (eta * (2.0 * w + sx_diag(j, l)) + (g + self.chi_x[v]) * w) * vel[v]
                    - eta * w * (vel[ip] + vel[im]);
                if j >= 1 {
                    r -= eta * vel[v - lx];
                }
                if j + 1 < l {
                    r -= eta * vel[v + lx];
                }
                out[v] = r;
            }
        }
        let base = l * lx;
        for j in 1..l {
            for i in 0..lx {
                let v = base + (j - 1) * lx + i;
                let (ip, im) = (
                    base + (j - 1) * lx + (i + 1) % lx,
                    base + (j - 1) * lx + (i + lx - 1) % lx,
                );
                let mut r =
                    (4.0 * eta + g + self.chi_y[j * lx + i]) * vel[v] - eta * (vel[ip] + vel[im]);
                if j >= 2 {
                    r -= eta * vel[v - lx];
                }
                if j + 1 < l {
                    r -= eta * vel[v + lx];
                }
                out[v] = r;
            }
        }
    }

    /// Solves for the flow driven by the face forces `fx` (L × Lx, at (i, j + ½)) and `fy`
    /// ((L+1) × Lx, at (i + ½, j); wall rows ignored) and the pressure gradient `g` (a uniform
    /// force density G x̂), writing `out`. No allocation.
    pub fn solve(&mut self, fx: &[f64], fy: &[f64], g: f64, out: &mut Flow) -> Result<()> {
        let (l, lx) = (self.l, self.lx);
        check_len("fx", fx.len(), l * lx)?;
        check_len("fy", fy.len(), (l + 1) * lx)?;
        if !g.is_finite() {
            return Err(Error::config("G", format!("must be finite, got {g}")));
        }
        if out.l != l || out.lx != lx {
            return Err(Error::config(
                "flow",
                format!("output is {}x{}, expected {l}x{lx}", out.l, out.lx),
            ));
        }
        if let Some(f) = self.fourier.as_mut() {
            f.solve(l, lx, &mut self.dof, false, Some((fx, fy)));
            f.solve_mean(l, lx, fx, g, &mut self.ubar);
            if let Some(c) = self.cap.as_mut() {
                c.correct(f, l, lx, &mut self.dof, &mut self.ubar);
            }
        } else {
            // right-hand side Cᵀ W (f + G x̂) on the ψ dofs
            for j in 0..l {
                let w = wall_w(j, l);
                for i in 0..lx {
                    self.vel[j * lx + i] = w * (fx[j * lx + i] + g);
                }
            }
            self.vel[l * lx..].copy_from_slice(&fy[lx..l * lx]);
            Self::curl_t_apply(l, lx, &self.vel, &mut self.rhs);
            self.ubar.fill(0.0);
            self.sparse_solve_res(false);
            for _ in 0..self.refine {
                // residual r = b − Cᵀ M C ψ, evaluated through the velocity (better conditioned
                // than the assembled 13-point matrix), solved for the correction
                let (vx, vy) = self.vel.split_at_mut(l * lx);
                Self::curl_apply(l, lx, &self.dof, vx, vy);
                let (vel, mut mvel) = (
                    std::mem::take(&mut self.vel),
                    std::mem::take(&mut self.mvel),
                );
                self.m_apply(&vel, &mut mvel);
                self.vel = vel;
                Self::curl_t_apply(l, lx, &mvel, &mut self.res);
                self.mvel = mvel;
                for (r, b) in self.res.iter_mut().zip(&self.rhs) {
                    *r = b - *r;
                }
                self.sparse_solve_res(true);
            }
        }
        // ψ = ψ' + ψ̄ (ψ̄ the running sum of the k = 0 profile); u = ū + Cψ'
        let x = &self.dof;
        let mut run = 0.0;
        for j in 0..=l {
            let row = &mut out.psi[j * lx..(j + 1) * lx];
            if j == 0 {
                row.fill(0.0);
            } else if j == l {
                row.fill(x[(l - 1) * lx] + run);
            } else {
                for (o, v) in row.iter_mut().zip(&x[(j - 1) * lx..j * lx]) {
                    *o = v + run;
                }
            }
            if j < l {
                run += self.ubar[j];
            }
        }
        out.uy[..lx].fill(0.0);
        out.uy[l * lx..].fill(0.0);
        Self::curl_apply(l, lx, x, &mut out.ux, &mut out.uy[lx..l * lx]);
        if self.fourier.is_some() {
            for (row, ub) in out.ux.chunks_exact_mut(lx).zip(&self.ubar) {
                for v in row {
                    *v += ub;
                }
            }
        }
        Ok(())
    }

    /// Sparse solve of `res` in place; `add`: ψ += solution, else ψ = solution (ψ in `dof`).
    fn sparse_solve_res(&mut self, add: bool) {
        let s = self.sparse.as_mut().expect("sparse backend");
        let src = if add { &mut self.res } else { &mut self.dof };
        if !add {
            src.copy_from_slice(&self.rhs);
        }
        let n = src.len();
        let m = MatMut::from_column_major_slice_mut(src.as_mut_slice(), n, 1);
        LltRef::<usize, f64>::new(&s.symbolic, &s.values).solve_in_place_with_conj(
            Conj::No,
            m,
            Par::Seq,
            MemStack::new(&mut s.mem),
        );
        if add {
            for (d, r) in self.dof.iter_mut().zip(&self.res) {
                *d += r;
            }
        }
    }

    /// The terms of the discrete energy identity for `flow` under the forces (fx, fy, g),
    /// evaluated directly from the velocity (independently of the solve).
    pub fn energy(&self, fx: &[f64], fy: &[f64], g: f64, flow: &Flow) -> Energy {
        let (l, lx) = (self.l, self.lx);
        let (ux, uy) = (&flow.ux, &flow.uy);
        let (mut power, mut visc, mut fric, mut obst) = (0.0, 0.0, 0.0, 0.0);
        for j in 0..l {
            let w = wall_w(j, l);
            for i in 0..lx {
                let u = ux[j * lx + i];
                let ip = (i + 1) % lx;
                power += w * (fx[j * lx + i] + g) * u;
                fric += w * u * u;
                obst += w * self.chi_x[j * lx + i] * u * u;
                visc += w * (ux[j * lx + ip] - u).powi(2);
                if j + 1 < l {
                    visc += (ux[(j + 1) * lx + i] - u).powi(2);
                }
                if j == 0 || j + 1 == l {
                    visc += 2.0 * u * u;
                }
            }
        }
        for j in 0..=l {
            for i in 0..lx {
                let u = uy[j * lx + i];
                if j >= 1 && j < l {
                    let ip = (i + 1) % lx;
                    power += fy[j * lx + i] * u;
                    fric += u * u;
                    obst += self.chi_y[j * lx + i] * u * u;
                    visc += (uy[j * lx + ip] - u).powi(2);
                }
                if j < l {
                    visc += (uy[(j + 1) * lx + i] - u).powi(2);
                }
            }
        }
        Energy {
            power,
            viscous: self.eta * visc,
            friction: self.friction * fric,
            obstacle: obst,
        }
    }
}

#[cfg(test)]
mod tests;

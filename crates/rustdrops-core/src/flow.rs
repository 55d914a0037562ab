//! Flow-field providers: the fluid velocity that advects every droplet, as the kernels read it.
//!
//! Grid positions (global lattice; site (r, c) sits at (x, y) = (c + 1/2, r + 1/2), walls at
//! y = 0 and y = L, x periodic with period Lx):
//!
//! | array | size | entry `[j * Lx + i]` lives at |
//! |---|---|---|
//! | `ux` | L x Lx | vertical face (x = i, y = j + 1/2): between sites i - 1 and i of row j |
//! | `uy` | (L + 1) x Lx | horizontal face (x = i + 1/2, y = j): between rows j - 1 and j |
//!
//! A provider hands the kernels a [`FlowView`]: either one velocity per row (u = (v(y), 0), the
//! paper's imposed Poiseuille flow; the kernels then use the cheap exact form of the flux
//! difference) or the face arrays above. [`face_window`] cuts a box's faces out of the global
//! arrays with the box's edge conditions applied to the edge faces, so that the flux-form
//! advection keeps each droplet's mass to round-off. A provider that solves its flow from the
//! droplets (the next coupling) asks for a global phase of the step ([`FlowProvider::needs_solve`]).

// equal-length slices indexed by one counter: the form LLVM vectorises without bounds checks
#![allow(clippy::needless_range_loop)]

use crate::error::{Error, Result};
use crate::fields::HRows;
use crate::params::Params;
use crate::subdomain::{Edge, Geom, Subdomain};

/// The velocity field as the kernels read it.
#[derive(Clone, Copy)]
pub enum FlowView<'a> {
    /// u = (v[y], 0) on global row y (the site rows y + 1/2), v of length L.
    Rows(&'a [f64]),
    /// Face velocities on the global grid (positions in the module docs); `version` names
    /// this velocity field (a fresh number, [`new_version`], whenever its values change), so
    /// that a box's cut window can be kept between steps.
    Faces {
        ux: &'a [f64],
        uy: &'a [f64],
        version: u64,
    },
}

/// A process-wide fresh name for a velocity field's values.
pub fn new_version() -> u64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    static NEXT: AtomicU64 = AtomicU64::new(1);
    NEXT.fetch_add(1, Ordering::Relaxed)
}

/// A velocity field on the grid of this module, with its streamfunction where there is one.
#[derive(Debug, Clone)]
pub struct FaceFlow {
    pub ux: Vec<f64>,
    pub uy: Vec<f64>,
    pub psi: Option<Vec<f64>>,
}

/// A source of the fluid velocity.
pub trait FlowProvider: Send + Sync {
    /// Name as in the config key `flow`.
    fn name(&self) -> &'static str;
    /// The velocity now; `on` is false during relaxation (Pe = 0).
    fn view(&self, on: bool) -> FlowView<'_>;
    /// Largest |u| component now (for the Courant check).
    fn max_speed(&self, on: bool) -> f64;
    /// The parameters changed (e.g. Pe); rebuild what depends on them.
    fn set_params(&mut self, p: &Params) -> Result<()>;
    /// The streamfunction at the cell corners ((L + 1) x Lx), where the provider has one.
    fn stream_function(&self) -> Option<&[f64]> {
        None
    }
    /// For a flow solved from the droplets: the flow of the state as it is now, (u_x, u_y, psi),
    /// without touching what the stepping uses (so a diagnostic never changes a trajectory, and
    /// a resumed run samples the same flow). None for flows that do not depend on the state.
    fn solve_now(
        &mut self,
        _boxes: &mut [&mut Subdomain],
        _geo: &Geom,
        _h: &HRows,
        _on: bool,
    ) -> Result<Option<FaceFlow>> {
        Ok(None)
    }
    /// For a flow solved from the droplets: their net force on the fluid (the sum of the force
    /// density over the channel, before any removal of its mean) at the last gather.
    fn net_force(&self) -> Option<(f64, f64)> {
        None
    }
    /// Whether each step needs a global solve from the droplets' state before the boxes move.
    fn needs_solve(&self) -> bool {
        false
    }
    /// Whether this step's solve wants the per-box part first (the parallel `FlowBoxes` phase,
    /// after h): the same answer for every worker of one step, since the provider changes only
    /// in its serial solve.
    fn wants_box_phase(&self, _on: bool) -> bool {
        false
    }
    /// The per-box part of the solve for one mobile box (boxes run in parallel: `&self`); its
    /// results live in the box (`mu`, ghosts, scratch), read by the serial `solve`.
    fn box_phase(&self, _b: &mut Subdomain, _geo: &Geom, _h: &HRows) {}
    /// What a checkpoint must keep of the provider for a resumed run to continue bit for bit
    /// (e.g. a flow solved every few steps, between solves); empty for a stateless flow.
    fn state_bytes(&self) -> Vec<u8> {
        Vec::new()
    }
    /// Restore what [`FlowProvider::state_bytes`] wrote.
    fn load_state(&mut self, data: &[u8]) -> Result<()> {
        if data.is_empty() {
            Ok(())
        } else {
            Err(Error::Checkpoint(format!(
                "the checkpoint has a flow state ({} bytes) that flow = \"{}\" does not take",
                data.len(),
                self.name()
            )))
        }
    }
    /// The global solve (a serial phase of the step, after h is gathered). The boxes are
    /// writable for scratch use only: a box's ghosts and `mu` may be overwritten (the step
    /// refills both), its field and position must not change.
    fn solve(
        &mut self,
        _boxes: &mut [&mut Subdomain],
        _geo: &Geom,
        _h: &HRows,
        _on: bool,
    ) -> Result<()> {
        Ok(())
    }
}

/// The paper's imposed Poiseuille flow v(y) = 4 Pe V y (L - y) / L^2 at the site rows.
#[derive(Debug, Clone)]
pub struct Imposed {
    rows: Vec<f64>,
    zero: Vec<f64>,
}

impl Imposed {
    pub fn new(p: &Params) -> Self {
        Imposed {
            rows: (0..p.l).map(|r| p.vx(r as f64 + 0.5)).collect(),
            zero: vec![0.0; p.l],
        }
    }
}

impl FlowProvider for Imposed {
    fn name(&self) -> &'static str {
        "imposed"
    }
    fn view(&self, on: bool) -> FlowView<'_> {
        FlowView::Rows(if on { &self.rows } else { &self.zero })
    }
    fn max_speed(&self, on: bool) -> f64 {
        if on {
            self.rows.iter().fold(0.0, |m, v| m.max(v.abs()))
        } else {
            0.0
        }
    }
    fn set_params(&mut self, p: &Params) -> Result<()> {
        *self = Imposed::new(p);
        Ok(())
    }
}

/// A given, steady face velocity field (positions in the module docs), on during the drive
/// and off during relaxation: for tests of the advection and for users with a flow of their own.
#[derive(Debug, Clone)]
pub struct Prescribed {
    ux: Vec<f64>,
    uy: Vec<f64>,
    zx: Vec<f64>,
    zy: Vec<f64>,
    versions: (u64, u64),
}

impl Prescribed {
    /// `ux`: L x Lx, `uy`: (L + 1) x Lx, row-major; u_y must vanish on the walls (rows 0 and L).
    pub fn new(l: usize, lx: usize, ux: Vec<f64>, uy: Vec<f64>) -> Result<Self> {
        if ux.len() != l * lx || uy.len() != (l + 1) * lx {
            return Err(Error::config(
                "flow",
                format!(
                    "face arrays must be L x Lx = {l} x {lx} (u_x) and (L + 1) x Lx (u_y), got {} and {} values",
                    ux.len(),
                    uy.len()
                ),
            ));
        }
        if ux.iter().chain(&uy).any(|v| !v.is_finite()) {
            return Err(Error::config("flow", "face velocities must be finite"));
        }
        if uy[..lx].iter().chain(&uy[l * lx..]).any(|&v| v != 0.0) {
            return Err(Error::config(
                "flow",
                "u_y must be zero on the walls (rows 0 and L of uy)",
            ));
        }
        Ok(Prescribed {
            zx: vec![0.0; ux.len()],
            zy: vec![0.0; uy.len()],
            ux,
            uy,
            versions: (new_version(), new_version()),
        })
    }
}

impl FlowProvider for Prescribed {
    fn name(&self) -> &'static str {
        "prescribed"
    }
    fn view(&self, on: bool) -> FlowView<'_> {
        if on {
            FlowView::Faces {
                ux: &self.ux,
                uy: &self.uy,
                version: self.versions.0,
            }
        } else {
            FlowView::Faces {
                ux: &self.zx,
                uy: &self.zy,
                version: self.versions.1,
            }
        }
    }
    fn max_speed(&self, on: bool) -> f64 {
        if on {
            self.ux
                .iter()
                .chain(&self.uy)
                .fold(0.0, |m, v| m.max(v.abs()))
        } else {
            0.0
        }
    }
    fn set_params(&mut self, _p: &Params) -> Result<()> {
        Ok(())
    }
}

/// Cut the faces of box `b` out of the global face arrays into `win` (h x (w + 1) values of u_x,
/// then (h + 1) x w of u_y), applying the box's edge conditions to its edge faces: zero through
/// a closed (mirrored) edge, one shared value (the mean of the two faces) through a wrapped x
/// edge, so that what leaves on one side enters on the other; a Dirichlet edge keeps the face
/// velocity (the flux leaves with the vapour, as the diffusion does).
pub fn face_window(win: &mut Vec<f64>, b: &Subdomain, geo: &Geom, ux: &[f64], uy: &[f64]) {
    let (w, h, lx) = (geo.w, geo.h, geo.lx);
    let nx = h * (w + 1);
    win.resize(nx + (h + 1) * w, 0.0);
    let (wx, wy) = win.split_at_mut(nx);
    let x0 = b.gx0(geo);
    let oy = b.oy as usize;
    let xe = geo.x_edge();
    for r in 0..h {
        let src = &ux[(oy + r) * lx..][..lx];
        let dst = &mut wx[r * (w + 1)..][..w + 1];
        copy_wrapped(dst, src, x0);
        match xe {
            Edge::Wrap => {
                let m = 0.5 * (dst[0] + dst[w]);
                dst[0] = m;
                dst[w] = m;
            }
            Edge::Mirror => {
                dst[0] = 0.0;
                dst[w] = 0.0;
            }
            Edge::Zero => {}
        }
    }
    for k in 0..=h {
        let src = &uy[(oy + k) * lx..][..lx];
        let dst = &mut wy[k * w..][..w];
        copy_wrapped(dst, src, x0);
    }
    let (bottom, top) = geo.y_edges(b.oy);
    if bottom == Edge::Mirror {
        wy[..w].fill(0.0);
    }
    if top == Edge::Mirror {
        wy[h * w..].fill(0.0);
    }
}

/// dst[c] = src[(x0 + c) mod src.len()] (no division per element: two contiguous copies, more
/// if dst is longer than src).
fn copy_wrapped(dst: &mut [f64], src: &[f64], x0: usize) {
    let mut done = 0;
    let mut from = x0;
    while done < dst.len() {
        let n = (dst.len() - done).min(src.len() - from);
        dst[done..done + n].copy_from_slice(&src[from..from + n]);
        done += n;
        from = 0;
    }
}

/// Face velocities of a streamfunction psi given at the cell corners ((L + 1) x Lx, entry
/// `[j * Lx + i]` at (x = i, y = j)): u_x = d_y psi, u_y = -d_x psi. Divergence-free to
/// round-off on every cell by construction; u_y vanishes on the walls if psi is constant there.
pub fn faces_from_stream(psi: &[f64], l: usize, lx: usize) -> (Vec<f64>, Vec<f64>) {
    let mut ux = vec![0.0; l * lx];
    let mut uy = vec![0.0; (l + 1) * lx];
    for j in 0..l {
        for i in 0..lx {
            ux[j * lx + i] = psi[(j + 1) * lx + i] - psi[j * lx + i];
        }
    }
    for j in 0..=l {
        for i in 0..lx {
            uy[j * lx + i] = -(psi[j * lx + (i + 1) % lx] - psi[j * lx + i]);
        }
    }
    (ux, uy)
}

/// Quasi-static Stokes flow solved from the droplets (`flow = "stokes"`):
/// 0 = eta lap u - gamma u - grad p + f + G x, div u = 0, no slip on the walls, with the force
/// density f = -sum_i phi_i grad mu_i at the sites (central differences of each droplet's mu,
/// which this provider computes from the state at the solve; its domain mean removed under
/// `mean_force = "remove"`, since on the lattice it does not sum to zero exactly as in the
/// continuum, and kept under "keep"; "auto" keeps it with frozen droplets, whose reaction is
/// the mobile droplets' net force in the continuum too), averaged to the faces and
/// solved by [`crate::stokes::StokesSolver`]. G gives the empty channel the centreline speed
/// Pe V while the drive is on, and is zero during relaxation (the droplets' own forces still
/// drive flow then). Solved every `flow_every` steps.
///
/// Frozen droplets are obstacles: a Brinkman penalty chi = `OBSTACLE_PENALTY` eta
/// max(phi - 0.1 phi0, 0) / phi0 on their bodies (weighted by the body, not by phi, which is
/// 0.01-0.04 in the vapour everywhere), so that rough walls of frozen droplets hold the fluid;
/// their own -phi grad mu is left out (their fields are held, the obstacle takes the force).
pub struct Stokes {
    solver: crate::stokes::StokesSolver,
    out: crate::stokes::Flow,
    terms: crate::terms::Terms,
    nine: bool,
    g_on: f64,
    every: usize,
    /// Steps since the last solve (0: solve at the next step).
    age: u64,
    /// The drive (`on`) of the last solve: a change of drive re-solves at once.
    solved_on: Option<bool>,
    version: u64,
    umax: f64,
    fx: Vec<f64>,
    fy: Vec<f64>,
    /// The domain mean of the summed site force (before its removal), at the last gather.
    mean: (f64, f64),
    /// Whether the gather removes that mean ([`crate::params::MeanForce`]).
    remove_mean: bool,
    has_obstacle: bool,
    fxf: Vec<f64>,
    fyf: Vec<f64>,
}

/// chi / eta inside a frozen droplet's body (per unit of (phi - 0.1 phi0) / phi0): the Brinkman
/// length sqrt(eta / chi) is then about 0.1 site.
pub const OBSTACLE_PENALTY: f64 = 100.0;

impl Stokes {
    /// The obstacle field chi at the sites (L x Lx) of the frozen boxes, or None without any.
    pub fn obstacle_of(frozen: &[&Subdomain], geo: &Geom, p: &Params) -> Option<Vec<f64>> {
        if frozen.is_empty() {
            return None;
        }
        let (lx, body) = (geo.lx, crate::subdomain::PHI_BODY);
        let mut chi = vec![0.0; geo.l * lx];
        for b in frozen {
            let x0 = b.gx0(geo);
            for r in 0..geo.h {
                for c in 0..geo.w {
                    let w = (b.get(geo, r, c) - body).max(0.0) / crate::params::PHI0;
                    chi[(b.oy as usize + r) * lx + (x0 + c) % lx] += OBSTACLE_PENALTY * p.eta * w;
                }
            }
        }
        Some(chi)
    }

    fn removes_mean(p: &Params, has_obstacle: bool) -> bool {
        use crate::params::MeanForce;
        match p.mean_force {
            MeanForce::Remove => true,
            MeanForce::Keep => false,
            MeanForce::Auto => !has_obstacle,
        }
    }

    /// `obstacle`: chi at the sites (L x Lx), e.g. from [`Stokes::obstacle_of`].
    pub fn new(p: &Params, obstacle: Option<&[f64]>) -> Result<Self> {
        Self::with_method(p, obstacle, crate::stokes::Method::Auto)
    }

    /// [`Stokes::new`] on a chosen linear solver (the sparse Cholesky as a cross-check).
    pub fn with_method(
        p: &Params,
        obstacle: Option<&[f64]>,
        method: crate::stokes::Method,
    ) -> Result<Self> {
        let solver = crate::stokes::StokesSolver::with_method(
            p.l, p.lx, p.eta, p.friction, obstacle, method,
        )?;
        let out = solver.new_flow();
        let n = p.l * p.lx;
        Ok(Stokes {
            solver,
            out,
            terms: crate::terms::Terms::new(p),
            nine: p.laplacian == crate::params::Stencil::Nine,
            g_on: crate::stokes::g_for_centreline(p.l, p.eta, p.friction, p.vmax()),
            every: p.flow_every.max(1),
            age: 0,
            solved_on: None,
            version: new_version(),
            umax: 0.0,
            fx: vec![0.0; n],
            fy: vec![0.0; n],
            mean: (0.0, 0.0),
            remove_mean: Self::removes_mean(p, obstacle.is_some()),
            has_obstacle: obstacle.is_some(),
            fxf: vec![0.0; n],
            fyf: vec![0.0; n + p.lx],
        })
    }

    /// Whether this step solves: the first step, every `flow_every` steps, and a change of drive.
    fn due(&self, on: bool) -> bool {
        !(self.solved_on == Some(on) && self.age < self.every as u64)
    }

    fn speed_of_out(&self) -> f64 {
        self.out
            .ux
            .iter()
            .chain(&self.out.uy)
            .fold(0.0, |m, v| m.max(v.abs()))
    }

    /// The linear solver in use ([`crate::stokes::StokesSolver::backend`]).
    pub fn backend(&self) -> &'static str {
        self.solver.backend()
    }

    /// The body force G of the drive (zero while relaxing).
    pub fn drive(&self) -> f64 {
        self.g_on
    }

    /// The last solved flow (face velocities and streamfunction).
    pub fn solution(&self) -> &crate::stokes::Flow {
        &self.out
    }

    /// The domain mean of the site force density at the last gather (before its removal, where
    /// it is removed): the droplets' net force over the channel's area.
    pub fn removed_mean(&self) -> (f64, f64) {
        self.mean
    }

    /// Whether the solve removes the force's domain mean (`mean_force`).
    pub fn removes_mean_force(&self) -> bool {
        self.remove_mean
    }

    /// The force density at the sites (L x Lx each, mean removed where it is) of the last
    /// solve.
    pub fn forces(&self) -> (&[f64], &[f64]) {
        (&self.fx, &self.fy)
    }

    /// The site forces -phi grad mu of box `b` into its own buffer `b.force` (w x h of f_x,
    /// then w x h of f_y, box-interior order), its net x-force set to its overlap's pairwise form
    /// ([`Stokes::set_net_force_x`]); its mu stays in `b.mu` (ghosts filled), marked as the
    /// step's own with `keep_mu`. Reads only `self`'s constants: the boxes of one step run in
    /// parallel (the `FlowBoxes` phase), and the serial solve adds their buffers in droplet
    /// order, so the sum does not depend on the thread count.
    #[inline(always)]
    fn box_forces_any(&self, b: &mut Subdomain, geo: &Geom, h: &HRows, keep_mu: bool) {
        use crate::stencil::Rows;
        use crate::subdomain::{fill_ghosts, PAD};
        let (w, hh, s) = (geo.w, geo.h, geo.stride());
        // in the box's own buffers: the step refills the ghosts of phi; mu exactly as the
        // Euler step computes it, so that the step can reuse it bit for bit
        fill_ghosts(&mut b.phi, geo, geo.x_edge(), geo.y_edges(b.oy));
        if self.nine {
            crate::integrate::euler::ch_mu::<true>(b, geo, &self.terms, h);
        } else {
            crate::integrate::euler::ch_mu::<false>(b, geo, &self.terms, h);
        }
        // the Euler step of this same state reuses this mu instead of computing it again
        b.mu_fresh = keep_mu;
        let n = w * hh;
        b.force.resize(2 * n, 0.0);
        let (bfx, bfy) = b.force.split_at_mut(n);
        for r in 0..hh {
            let o = (r + PAD) * s + PAD;
            let q = Rows::new(&b.mu, s, w, r);
            let pc = &b.phi[o..][..w];
            let fx = &mut bfx[r * w..][..w];
            let fy = &mut bfy[r * w..][..w];
            for k in 0..w {
                fx[k] = -pc[k] * 0.5 * (q.r[k] - q.l[k]);
                fy[k] = -pc[k] * 0.5 * (q.d[k] - q.u[k]);
            }
        }
        self.set_net_force_x(b, geo, h);
        b.force_fresh = keep_mu;
    }

    /// Set the droplet's net x-force in `b.force` to that of its overlap with the others in
    /// the form that cancels pair by pair, F_i = -eps sum phi_i^2 d_x (h - phi_i^2) (central
    /// differences on the channel, phi_i = 0 outside its box), the difference spread in
    /// proportion to its field. Both parts of the site force -phi d_x mu miss it on the lattice:
    /// * its own terms, -phi d_x (f'(phi) - kappa lap phi), integrate to zero in the continuum (x
    ///   is a symmetry of a droplet's own free energy; not y, where the walls are); on the
    ///   lattice a droplet carried by the flow keeps a net F_x of about -0.044 U/M (the
    ///   advection's truncation error, balanced by diffusion), which would pull it back and push
    ///   the fluid forward (docs/hydrodynamics.md, "Known limits");
    /// * the overlap's, -phi_i d_x (2 eps phi_i (h - phi_i^2)), equals F_i in the continuum, and
    ///   the F_i of a pair are opposite (sum_sites a D b = -sum_sites b D a for central D on a
    ///   periodic row), but -phi D(phi g) is not phi^2 D g on the lattice: a dense packing's
    ///   droplets summed to a net F_x of 1-1.4x the drive at Pe d = 0.2 with every droplet
    ///   mobile, where it must be zero (docs/yielding.md, section 8.3), which a channel
    ///   with frozen droplets (mean kept) took for the push of the obstacles.
    ///
    /// Alone (no other box covers it), F_i = 0: its own net x-force is removed.
    fn set_net_force_x(&self, b: &mut Subdomain, geo: &Geom, h: &HRows) {
        use crate::subdomain::PAD;
        let (w, hh, s, lx) = (geo.w, geo.h, geo.stride(), geo.lx);
        let x0 = b.gx0(geo);
        let (mut cur, mut m, mut pair) = (0.0, 0.0, 0.0);
        // h - phi_i^2 on the box's columns -1..=w of a row (the columns beside the box, or the
        // box's own where it wraps the whole channel), filled once per row by stepping the
        // global and box columns: no integer division per site on this every-solve path
        let mut others = if b.alone {
            Vec::new()
        } else {
            vec![0.0; w + 2]
        };
        for r in 0..hh {
            let pc = &b.phi[(r + PAD) * s + PAD..][..w];
            let fx = &b.force[r * w..][..w];
            for k in 0..w {
                cur += fx[k];
                m += pc[k];
            }
            if b.alone {
                continue;
            }
            let hrow = h.row(b.oy as usize + r);
            // column k - 1 of the box: global column g, box column kb (mod lx)
            let (mut g, mut kb) = ((x0 + lx - 1) % lx, lx - 1);
            for o in others.iter_mut() {
                *o = if kb < w {
                    hrow[g] - pc[kb] * pc[kb]
                } else {
                    hrow[g]
                };
                g = if g + 1 == lx { 0 } else { g + 1 };
                kb = if kb + 1 == lx { 0 } else { kb + 1 };
            }
            for k in 0..w {
                pair += pc[k] * pc[k] * 0.5 * (others[k + 2] - others[k]);
            }
        }
        if m <= 0.0 {
            return;
        }
        let target = -0.5 * self.terms.eps2 * pair; // eps2 = 2 eps
        let c = (cur - target) / m;
        for r in 0..hh {
            let pc = &b.phi[(r + PAD) * s + PAD..][..w];
            let fx = &mut b.force[r * w..][..w];
            for k in 0..w {
                fx[k] -= c * pc[k];
            }
        }
    }

    /// The per-box part of the gather (on the AVX2 build of the same code where the CPU has
    /// it: no FMA, the same bits).
    fn box_forces(&self, b: &mut Subdomain, geo: &Geom, h: &HRows, keep_mu: bool) {
        #[cfg(target_arch = "x86_64")]
        if crate::cpu::use_avx2() {
            // SAFETY: `use_avx2` checked that the CPU has AVX2; same safe code compiled for AVX2.
            unsafe { self.box_forces_avx2(b, geo, h, keep_mu) };
            return;
        }
        self.box_forces_any(b, geo, h, keep_mu);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn box_forces_avx2(&self, b: &mut Subdomain, geo: &Geom, h: &HRows, keep_mu: bool) {
        self.box_forces_any(b, geo, h, keep_mu);
    }

    /// The site forces of every mobile box, added from their buffers in droplet order.
    fn accumulate(&mut self, boxes: &[&mut Subdomain], geo: &Geom) {
        let (w, hh, lx) = (geo.w, geo.h, geo.lx);
        self.fx.fill(0.0);
        self.fy.fill(0.0);
        for b in boxes.iter().filter(|b| !b.frozen) {
            let win = crate::fields::Window::of(b, geo);
            let (bfx, bfy) = b.force.split_at(w * hh);
            for r in 0..hh {
                let gy = b.oy as usize + r;
                // the box row's columns [c0, c1) land on global columns from x
                for (c0, c1, x) in [(0, win.n1, win.x0), (win.n1, w, 0)] {
                    let n = c1 - c0;
                    let (sx, sy) = (&bfx[r * w + c0..][..n], &bfy[r * w + c0..][..n]);
                    let fx = &mut self.fx[gy * lx + x..][..n];
                    let fy = &mut self.fy[gy * lx + x..][..n];
                    for k in 0..n {
                        fx[k] += sx[k];
                        fy[k] += sy[k];
                    }
                }
            }
        }
    }

    /// The force density of the state now, mean removed where it is, on the faces (`fxf`, `fyf`);
    /// `keep_mu`: the boxes' `mu` stays marked as the step's own (a solve of the stepping, not
    /// a diagnostic).
    fn forces_to_faces(
        &mut self,
        boxes: &mut [&mut Subdomain],
        geo: &Geom,
        h: &HRows,
        keep_mu: bool,
    ) -> Result<()> {
        // the boxes' own parts were computed by the parallel `FlowBoxes` phase of this step
        // where every mobile box says so; otherwise here
        if keep_mu && boxes.iter().all(|b| b.frozen || b.force_fresh) {
            self.accumulate(boxes, geo);
        } else {
            self.gather_forces(boxes, geo, h, keep_mu);
        }
        boxes.iter_mut().for_each(|b| b.force_fresh = false);
        let n = self.fx.len() as f64;
        let (mx, my) = (
            self.fx.iter().sum::<f64>() / n,
            self.fy.iter().sum::<f64>() / n,
        );
        self.mean = (mx, my);
        if self.remove_mean {
            self.fx.iter_mut().for_each(|v| *v -= mx);
            self.fy.iter_mut().for_each(|v| *v -= my);
        }
        crate::stokes::sites_to_faces(
            geo.l,
            geo.lx,
            &self.fx,
            &self.fy,
            &mut self.fxf,
            &mut self.fyf,
        )?;
        Ok(())
    }

    /// The whole gather on the calling thread (the diagnostic solve, and a solve whose boxes
    /// did not run the `FlowBoxes` phase).
    fn gather_forces(
        &mut self,
        boxes: &mut [&mut Subdomain],
        geo: &Geom,
        h: &HRows,
        keep_mu: bool,
    ) {
        for b in boxes.iter_mut().filter(|b| !b.frozen) {
            self.box_forces(b, geo, h, keep_mu);
        }
        self.accumulate(boxes, geo);
    }
}

impl FlowProvider for Stokes {
    fn name(&self) -> &'static str {
        "stokes"
    }
    fn view(&self, _on: bool) -> FlowView<'_> {
        FlowView::Faces {
            ux: &self.out.ux,
            uy: &self.out.uy,
            version: self.version,
        }
    }
    fn max_speed(&self, _on: bool) -> f64 {
        self.umax
    }
    fn set_params(&mut self, p: &Params) -> Result<()> {
        let remove = Self::removes_mean(p, self.has_obstacle);
        if remove != self.remove_mean {
            self.remove_mean = remove;
            self.solved_on = None;
        }
        let g = crate::stokes::g_for_centreline(p.l, p.eta, p.friction, p.vmax());
        if g != self.g_on {
            // a new drive is solved at the next step, whatever flow_every says
            self.g_on = g;
            self.solved_on = None;
        }
        Ok(())
    }
    fn state_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(16 + 8 * (self.out.ux.len() + 2 * self.out.uy.len()));
        out.extend_from_slice(&self.age.to_le_bytes());
        out.push(match self.solved_on {
            None => 0,
            Some(false) => 1,
            Some(true) => 2,
        });
        for v in self.out.ux.iter().chain(&self.out.uy).chain(&self.out.psi) {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out
    }
    fn load_state(&mut self, data: &[u8]) -> Result<()> {
        let (nx, ny, np) = (self.out.ux.len(), self.out.uy.len(), self.out.psi.len());
        if data.len() != 9 + 8 * (nx + ny + np) {
            return Err(Error::Checkpoint(format!(
                "the stokes flow state has {} bytes, this channel needs {}",
                data.len(),
                9 + 8 * (nx + ny + np)
            )));
        }
        self.age = u64::from_le_bytes(data[..8].try_into().unwrap());
        self.solved_on = match data[8] {
            0 => None,
            1 => Some(false),
            2 => Some(true),
            t => return Err(Error::Checkpoint(format!("bad stokes drive tag {t}"))),
        };
        let vals = data[9..]
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()));
        let (ux, rest) = (&mut self.out.ux, &mut self.out.uy);
        for (d, v) in ux
            .iter_mut()
            .chain(rest.iter_mut())
            .chain(self.out.psi.iter_mut())
            .zip(vals)
        {
            *d = v;
        }
        self.version = new_version();
        self.umax = self.speed_of_out();
        Ok(())
    }
    fn needs_solve(&self) -> bool {
        true
    }
    fn wants_box_phase(&self, on: bool) -> bool {
        self.due(on)
    }
    fn box_phase(&self, b: &mut Subdomain, geo: &Geom, h: &HRows) {
        if !b.frozen {
            self.box_forces(b, geo, h, true);
        }
    }
    fn stream_function(&self) -> Option<&[f64]> {
        Some(&self.out.psi)
    }
    fn net_force(&self) -> Option<(f64, f64)> {
        let n = self.fx.len() as f64;
        Some((self.mean.0 * n, self.mean.1 * n))
    }
    fn solve_now(
        &mut self,
        boxes: &mut [&mut Subdomain],
        geo: &Geom,
        h: &HRows,
        on: bool,
    ) -> Result<Option<FaceFlow>> {
        let mut out = self.solver.new_flow();
        self.forces_to_faces(boxes, geo, h, false)?;
        let g = if on { self.g_on } else { 0.0 };
        self.solver.solve(&self.fxf, &self.fyf, g, &mut out)?;
        Ok(Some(FaceFlow {
            ux: out.ux,
            uy: out.uy,
            psi: Some(out.psi),
        }))
    }
    fn solve(
        &mut self,
        boxes: &mut [&mut Subdomain],
        geo: &Geom,
        h: &HRows,
        on: bool,
    ) -> Result<()> {
        // solved at the first step, every `flow_every` steps, and at once when the drive
        // changes (relaxation to drive, a new Pe); the schedule is part of the checkpoint
        if !self.due(on) {
            self.age += 1;
            return Ok(());
        }
        self.forces_to_faces(boxes, geo, h, true)?;
        let g = if on { self.g_on } else { 0.0 };
        self.solver.solve(&self.fxf, &self.fyf, g, &mut self.out)?;
        self.solved_on = Some(on);
        self.age = 1;
        self.version = new_version();
        self.umax = self.speed_of_out();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapped_copy_matches_the_modulo() {
        let src: Vec<f64> = (0..7).map(f64::from).collect();
        for x0 in 0..7 {
            for n in [1, 3, 7, 8, 15] {
                let mut dst = vec![0.0; n];
                copy_wrapped(&mut dst, &src, x0);
                let want: Vec<f64> = (0..n).map(|c| src[(x0 + c) % 7]).collect();
                assert_eq!(dst, want, "x0 = {x0}, n = {n}");
            }
        }
    }

    #[test]
    fn streamfunction_faces_are_divergence_free() {
        let (l, lx) = (12, 10);
        let psi: Vec<f64> = (0..(l + 1) * lx)
            .map(|k| {
                let (i, j) = ((k % lx) as f64, (k / lx) as f64);
                if k / lx == 0 || k / lx == l {
                    0.0
                } else {
                    (0.7 * i).sin() * (0.3 * j).cos() + 0.01 * j * j
                }
            })
            .collect();
        let (ux, uy) = faces_from_stream(&psi, l, lx);
        let mut worst: f64 = 0.0;
        for j in 0..l {
            for i in 0..lx {
                let div = ux[j * lx + (i + 1) % lx] - ux[j * lx + i] + uy[(j + 1) * lx + i]
                    - uy[j * lx + i];
                worst = worst.max(div.abs());
            }
        }
        assert!(worst < 1e-14, "{worst}");
        assert!(uy[..lx].iter().chain(&uy[l * lx..]).all(|&v| v == 0.0));
        assert!(Prescribed::new(l, lx, ux, uy).is_ok());
        assert!(Prescribed::new(l, lx, vec![0.0; 3], vec![0.0; 3]).is_err());
    }
}

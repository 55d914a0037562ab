//! The simulation: droplets on co-moving subdomains, the shared h field, the time loop with its
//! health checks and recentring, and sampling of the trajectory.

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::fields::{self, HRows};
use crate::flow::{FlowProvider, FlowView, Imposed};
use crate::integrate::{self, Coeffs};
use crate::params::{Params, Value, PHI0};
use crate::rng::Rng;
use crate::subdomain::{Geom, Moments, Subdomain};
use crate::team::{wait_for, Layout, Queue, Slot};

/// Rows of h built per pass over the boxes (16 rows of a 128-wide channel are 16 KB, within
/// L1 with the box rows streaming through); does not change any sum's order.
const H_BAND_ROWS: usize = 16;

/// One phase of a time step. Parallel phases are split into items that the workers claim;
/// serial phases run on the worker that completes the phase before them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Gather the shared field h = sum phi^2 (parallel over row bands).
    GatherH,
    /// The per-box part of the flow provider's solve (parallel over boxes; only on the steps
    /// where it solves: e.g. each droplet's force from its mu).
    FlowBoxes,
    /// The flow provider's global solve from the droplets' state (serial; only for providers
    /// that need one).
    FlowSolve,
    /// Advance every box by one step (parallel over boxes); on check steps also the
    /// recentring moments.
    Boxes,
    /// Health checks and recentring (serial; on check steps only).
    Check,
}

impl Phase {
    pub fn is_serial(self) -> bool {
        matches!(self, Phase::FlowSolve | Phase::Check)
    }
}

/// How droplets are placed before relaxation.
#[derive(Debug, Clone)]
pub struct InitSpec {
    /// Explicit centres (x, y); if empty, random placement for `packing_fraction`.
    pub centers: Vec<(f64, f64)>,
    pub packing_fraction: f64,
    pub seed: u64,
    /// Indices of droplets whose field is held fixed.
    pub frozen: Vec<usize>,
}

/// Observation of one droplet at one instant (global, unwrapped coordinates).
#[derive(Debug, Clone, Copy, Default)]
pub struct Obs {
    pub x: f64,
    pub y: f64,
    /// sum phi / phi0 over the subdomain
    pub mass: f64,
    /// sites with phi > phi0 / 2
    pub area: f64,
    /// central second moments of the body weight
    pub ixx: f64,
    pub ixy: f64,
    pub iyy: f64,
}

/// What `run_samples` records besides the trajectory rows.
#[derive(Debug, Clone, Copy)]
pub struct SampleSpec {
    /// Samples to take; the state is advanced to the next sample time after the last one.
    pub count: usize,
    /// Time units between samples.
    pub every: u64,
    /// Overlap profile every this many samples (0: never).
    pub overlap_stride: usize,
    /// Rows per overlap bin.
    pub overlap_dy: usize,
    /// Step the rest of the interval after the last sample too (false: stop after its velocity
    /// window, so that a run ending at t_sim does not step a whole interval past it).
    pub tail: bool,
}

/// Columns produced by `run_samples` (one entry per droplet per sample for trajectory columns).
#[derive(Debug, Clone, Default)]
pub struct SampleBlock {
    pub t: Vec<f64>,
    pub droplet: Vec<i32>,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub vx: Vec<f64>,
    pub vy: Vec<f64>,
    pub mass: Vec<f64>,
    pub area: Vec<f64>,
    pub ixx: Vec<f64>,
    pub ixy: Vec<f64>,
    pub iyy: Vec<f64>,
    /// Momentum profile sum_i vx_i sum_x phi_i(x, y): one row of L values per sample.
    pub momentum: Vec<f64>,
    /// Density profile sum_i sum_x phi_i(x, y) / phi0 per sample (L values).
    pub density: Vec<f64>,
    /// Times of the overlap profiles.
    pub overlap_t: Vec<f64>,
    /// Overlap profiles: per recorded sample, nbins x Lx values of
    /// eps * sum_{rows in bin} sum_{i<j} phi_i^2 phi_j^2.
    pub overlap: Vec<f64>,
}

pub struct Simulation {
    pub params: Params,
    pub geom: Geom,
    pub boxes: Vec<Subdomain>,
    flow: Box<dyn FlowProvider>,
    /// h (L x Lx) of the one-worker executor (the team keeps its own bands)
    h: Vec<f64>,
    coeffs: Coeffs,
    /// steps since the flow was switched on
    pub step: u64,
    /// relaxation steps done at Pe = 0
    pub relax_steps: u64,
    /// health checks (and recentring) every this many time units
    check_every: u64,
    pool: std::sync::Arc<rayon::ThreadPool>,
    threads: usize,
    /// box origins for which the `alone` flags were last computed (they change only when a box
    /// moves; comparing N pairs is much cheaper than the sorted sweep)
    alone_at: Vec<(i64, i64)>,
    /// Wall seconds spent in the FlowSolve phase since construction (not in checkpoints): what
    /// `rustdrops bench` reports as the flow part of a step.
    flow_seconds: f64,
}

/// Periodic distance in x, plain in y.
fn pdist2(a: (f64, f64), b: (f64, f64), lx: f64) -> f64 {
    let mut dx = (a.0 - b.0).rem_euclid(lx);
    if dx > lx / 2.0 {
        dx -= lx;
    }
    let dy = a.1 - b.1;
    dx * dx + dy * dy
}

/// Number of droplets for a packing fraction.
pub fn n_for_packing(p: &Params, pf: f64) -> usize {
    (pf * (p.lx * p.l) as f64 / (std::f64::consts::PI * p.r * p.r)).round() as usize
}

/// Random centres for `n` droplets: uniform, with a minimum distance that starts at 2R and
/// shrinks by 2% whenever 2000 tries in a row fail (dense packings need overlaps; the
/// relaxation at Pe = 0 removes them).
pub fn random_centers(p: &Params, n: usize, seed: u64) -> Result<Vec<(f64, f64)>> {
    let mut rng = Rng::new(seed);
    let (lx, l, r) = (p.lx as f64, p.l as f64, p.r);
    let mut dmin = 2.0 * r;
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(n);
    while out.len() < n {
        let mut placed = false;
        for _ in 0..2000 {
            let c = (rng.uniform() * lx, r + rng.uniform() * (l - 2.0 * r));
            if out.iter().all(|&o| pdist2(o, c, lx) >= dmin * dmin) {
                out.push(c);
                placed = true;
                break;
            }
        }
        if !placed {
            dmin *= 0.98;
            if dmin < r {
                return Err(Error::config(
                    "packing_fraction",
                    format!(
                        "random placement failed: {} of {n} droplets placed with centre distance >= R; \
                         lower packing_fraction or give centers",
                        out.len()
                    ),
                ));
            }
        }
    }
    Ok(out)
}

/// Health checks on fresh moments `ms` (one per box), then recentre every box whose body
/// centroid is more than 2 sites off its box centre. `relax`, `t`, `step` only label an error
/// (the relaxation's clock during the relaxation). Returns whether any box moved.
fn recentre<B: std::ops::DerefMut<Target = Subdomain>>(
    boxes: &mut [B],
    ms: &[Moments],
    geo: &Geom,
    params: &Params,
    (relax, t, step): (bool, f64, u64),
) -> Result<bool> {
    for (i, m) in ms.iter().enumerate() {
        if let Some((v, r, c)) = m.bad {
            let b = &boxes[i];
            return Err(Error::Blowup {
                relax,
                t,
                step,
                droplet: i,
                what: format!(
                    "phi = {v} at site (x = {}, y = {})",
                    (b.ox + c as i64).rem_euclid(geo.lx as i64),
                    b.oy + r as i64
                ),
                hint: if relax {
                    format!(
                        "dt = {} against the explicit bound {:.4}",
                        params.dt,
                        params.dt_bound()
                    )
                } else {
                    format!(
                        "dt = {} against the explicit bound {:.4}, or Pe = {} too high",
                        params.dt,
                        params.dt_bound(),
                        params.pe
                    )
                },
            });
        }
        if m.edge_max > 0.25 * PHI0 && !boxes[i].frozen {
            return Err(Error::Escape {
                relax,
                t,
                step,
                droplet: i,
                l_sub: params.l_sub,
            });
        }
    }
    let mut moved = false;
    for (b, m) in boxes.iter_mut().zip(ms) {
        if b.frozen || m.wsum <= 0.0 {
            continue;
        }
        let cx = m.wx / m.wsum - geo.w as f64 / 2.0;
        let cy = m.wy / m.wsum - geo.h as f64 / 2.0;
        let sx = if cx.abs() > 2.0 { cx.round() as i64 } else { 0 };
        let mut sy = 0;
        if cy.abs() > 2.0 && geo.h < geo.l {
            let target = (b.oy + cy.round() as i64).clamp(0, (geo.l - geo.h) as i64);
            sy = target - b.oy;
        }
        if sx != 0 || sy != 0 {
            moved = true;
        }
        b.shift(geo, sx, sy);
    }
    Ok(moved)
}

/// The GatherH item: band `bi` of h from the boxes (those that do not meet it are skipped).
#[inline]
fn gather_band(chunk: &mut [f64], bi: usize, boxes: &[&Subdomain], geo: &Geom) {
    fields::h_band(chunk, bi * H_BAND_ROWS, boxes, geo);
}

/// The Boxes item: one step of one box; on check steps also its recentring moments.
#[inline]
fn box_step(
    b: &mut Subdomain,
    check: bool,
    geo: &Geom,
    k: &Coeffs,
    flow: &FlowView,
    h: &HRows,
) -> Option<Moments> {
    if check {
        Some(integrate::advance_with_moments(b, geo, k, flow, h))
    } else {
        if !b.frozen {
            integrate::advance(b, geo, k, flow, h);
        }
        None
    }
}

/// After a flow solve: the advective Courant number of the solved flow.
fn courant_check(
    flow: &dyn FlowProvider,
    params: &Params,
    on: bool,
    t: f64,
    step: u64,
) -> Result<()> {
    let umax = flow.max_speed(on);
    let limit = crate::params::COURANT_MAX;
    if umax.is_nan() || umax * params.dt > limit {
        return Err(Error::Courant {
            t,
            step,
            umax,
            dt: params.dt,
            limit,
        });
    }
    Ok(())
}

/// The Check phase: health checks and recentring from the boxes' fresh moments, and the lone-box
/// flags when a box moved. Returns whether any box moved.
fn check_phase<B: std::ops::DerefMut<Target = Subdomain>>(
    boxes: &mut [B],
    ms: &[Moments],
    geo: &Geom,
    params: &Params,
    clock: (bool, f64, u64),
) -> Result<bool> {
    let moved = recentre(boxes, ms, geo, params, clock)?;
    if moved {
        let origins: Vec<(i64, i64)> = boxes.iter().map(|b| (b.ox, b.oy)).collect();
        for (b, a) in boxes
            .iter_mut()
            .zip(crate::subdomain::alone_flags(&origins, geo))
        {
            b.alone = a;
        }
    }
    Ok(moved)
}

impl Simulation {
    pub fn new(params: Params, init: &InitSpec, threads: usize) -> Result<Self> {
        params.validate()?;
        let (w, h) = params.box_dims();
        let geom = Geom {
            l: params.l,
            lx: params.lx,
            w,
            h,
            bc: params.subdomain_bc,
        };
        if params.advection == crate::params::Advection::Central4
            && geom.x_edge() != crate::subdomain::Edge::Wrap
        {
            return Err(Error::config(
                "advection",
                "\"central4\" needs subdomain_bc = \"periodic\" (or L_sub >= Lx)",
            ));
        }
        let centers = if init.centers.is_empty() {
            if !(init.packing_fraction.is_finite()
                && init.packing_fraction > 0.0
                && init.packing_fraction < 1.0)
            {
                return Err(Error::config(
                    "packing_fraction",
                    format!("must be in (0, 1), got {}", init.packing_fraction),
                ));
            }
            let n = n_for_packing(&params, init.packing_fraction);
            if n == 0 {
                return Err(Error::config(
                    "packing_fraction",
                    "gives zero droplets for this box; raise it or give centers",
                ));
            }
            random_centers(&params, n, init.seed)?
        } else {
            for (i, &(x, y)) in init.centers.iter().enumerate() {
                if !x.is_finite() || !(0.0..=params.l as f64).contains(&y) {
                    return Err(Error::config(
                        "centers",
                        format!(
                            "centre {i} = ({x}, {y}) must have finite x and 0 <= y <= L = {}",
                            params.l
                        ),
                    ));
                }
            }
            init.centers.clone()
        };
        for &f in &init.frozen {
            if f >= centers.len() {
                return Err(Error::config(
                    "frozen",
                    format!("index {f} out of range 0..{}", centers.len()),
                ));
            }
        }
        let threads = if threads == 0 {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        } else {
            threads
        };
        let pool = std::sync::Arc::new(
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .map_err(|e| Error::config("threads", e.to_string()))?,
        );
        let mut boxes = Vec::with_capacity(centers.len());
        for (i, &(cx, cy)) in centers.iter().enumerate() {
            let ox = (cx - w as f64 / 2.0).round() as i64;
            let oy = ((cy - h as f64 / 2.0).round() as i64).clamp(0, (params.l - h) as i64);
            let mut b = Subdomain::new(&geom, ox, oy);
            for r in 0..h {
                for c in 0..w {
                    let x = (ox + c as i64) as f64 + 0.5;
                    let y = (oy + r as i64) as f64 + 0.5;
                    let (dx, dy) = (x - cx, y - cy);
                    if dx * dx + dy * dy < params.r * params.r {
                        let k = Subdomain::idx(&geom, r, c);
                        b.phi[k] = PHI0;
                    }
                }
            }
            b.frozen = init.frozen.contains(&i);
            boxes.push(b);
        }
        let flow: Box<dyn FlowProvider> = match params.flow {
            crate::params::FlowModel::Imposed => Box::new(Imposed::new(&params)),
            crate::params::FlowModel::Stokes => {
                if params.advection == crate::params::Advection::Central4 {
                    return Err(Error::config(
                        "advection",
                        "\"central4\" needs flow = \"imposed\" (the Stokes flow gives face velocities; use \"central2\")",
                    ));
                }
                let geo = Geom {
                    l: params.l,
                    lx: params.lx,
                    w,
                    h,
                    bc: params.subdomain_bc,
                };
                let frozen: Vec<&Subdomain> = boxes.iter().filter(|b| b.frozen).collect();
                let chi = crate::flow::Stokes::obstacle_of(&frozen, &geo, &params);
                Box::new(crate::flow::Stokes::new(&params, chi.as_deref())?)
            }
        };
        let coeffs = Coeffs::new(&params);
        Ok(Simulation {
            flow,
            h: vec![0.0; params.l * params.lx],
            coeffs,
            geom,
            boxes,
            params,
            step: 0,
            relax_steps: 0,
            check_every: 1,
            pool,
            threads,
            alone_at: Vec::new(),
            flow_seconds: 0.0,
        })
    }

    /// Wall seconds spent in the FlowSolve phase (force gather, transforms, solves) since
    /// construction; zero for a flow that needs no solve.
    pub fn flow_seconds(&self) -> f64 {
        self.flow_seconds
    }

    pub fn n(&self) -> usize {
        self.boxes.len()
    }
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Run the health checks (non-finite or runaway fields, droplets at their box edge) and the
    /// recentring every `n` time units (default 1).
    pub fn set_check_every(&mut self, n: u64) -> Result<()> {
        if !(1..=1_000_000).contains(&n) {
            return Err(Error::config(
                "check_every",
                format!("must be in [1, 1000000] time units, got {n}"),
            ));
        }
        self.check_every = n;
        Ok(())
    }
    /// Time since the flow was switched on.
    pub fn time(&self) -> f64 {
        self.step as f64 * self.params.dt
    }

    /// Change Pe (e.g. for interactive use); the new value is validated.
    pub fn set_pe(&mut self, pe: f64) -> Result<()> {
        let mut p = self.params.clone();
        p.pe = pe;
        p.validate()?;
        self.flow.set_params(&p)?;
        self.params = p;
        Ok(())
    }

    /// Replace the flow-field provider (default: the imposed Poiseuille flow of the paper).
    pub fn set_flow(&mut self, flow: Box<dyn FlowProvider>) -> Result<()> {
        if matches!(flow.view(true), FlowView::Faces { .. })
            && self.params.advection == crate::params::Advection::Central4
        {
            return Err(Error::config(
                "advection",
                format!(
                    "\"central4\" needs a row-uniform flow; flow {:?} gives face velocities (use \"central2\")",
                    flow.name()
                ),
            ));
        }
        self.flow = flow;
        Ok(())
    }

    /// The flow-field provider.
    pub fn flow(&self) -> &dyn FlowProvider {
        self.flow.as_ref()
    }

    /// The fluid velocity of the state now, with the drive on: (u_x, u_y, psi) on the grid of
    /// `flow.rs` (L x Lx, (L + 1) x Lx, (L + 1) x Lx). A flow solved from the droplets is solved
    /// afresh from the current fields (the stepping's own flow is not touched); for a provider
    /// without a streamfunction, psi is the running sum of u_x from the lower wall.
    pub fn velocity_now(&mut self) -> Result<crate::flow::FaceFlow> {
        let geo = self.geom;
        if self.flow.needs_solve() {
            self.gather_h_alone();
            let bands = [self.h.as_slice()];
            let h = HRows::new(&bands, geo.l, geo.lx);
            let mut refs: Vec<&mut Subdomain> = self.boxes.iter_mut().collect();
            if let Some(f) = self.flow.solve_now(&mut refs, &geo, &h, true)? {
                return Ok(f);
            }
        }
        let (l, lx) = (geo.l, geo.lx);
        let (ux, uy) = match self.flow.view(true) {
            FlowView::Rows(v) => (
                (0..l * lx).map(|k| v[k / lx]).collect(),
                vec![0.0; (l + 1) * lx],
            ),
            FlowView::Faces { ux, uy, .. } => (ux.to_vec(), uy.to_vec()),
        };
        let mut psi = vec![0.0; (l + 1) * lx];
        for j in 0..l {
            for i in 0..lx {
                psi[(j + 1) * lx + i] = psi[j * lx + i] + ux[j * lx + i];
            }
        }
        Ok(crate::flow::FaceFlow {
            ux,
            uy,
            psi: Some(psi),
        })
    }

    /// The mobile droplets' net force on the fluid in the state now, (F_x, F_y) summed over
    /// the channel before any removal of its mean (`mean_force`), for a flow solved from the
    /// droplets (a fresh diagnostic solve, as [`Simulation::velocity_now`]); None otherwise.
    pub fn net_force_now(&mut self) -> Result<Option<(f64, f64)>> {
        if !self.flow.needs_solve() {
            return Ok(None);
        }
        self.velocity_now()?;
        Ok(self.flow.net_force())
    }

    /// Refresh the `alone` flags if any box moved since they were computed.
    fn refresh_alone(&mut self) {
        if self.alone_at.len() != self.boxes.len()
            || self
                .boxes
                .iter()
                .zip(&self.alone_at)
                .any(|(b, &(x, y))| b.ox != x || b.oy != y)
        {
            crate::subdomain::mark_alone(&mut self.boxes, &self.geom);
            self.alone_at = self.boxes.iter().map(|b| (b.ox, b.oy)).collect();
        }
    }

    /// Moments of all droplets (parallel).
    pub fn moments(&self) -> Vec<Moments> {
        let geo = self.geom;
        self.pool
            .install(|| self.boxes.par_iter().map(|b| b.moments(&geo)).collect())
    }

    /// The phases of one step, in order (see [`Phase`]).
    pub fn phases(&self) -> Vec<Phase> {
        let mut ph = vec![Phase::GatherH];
        if self.flow.needs_solve() {
            ph.push(Phase::FlowBoxes);
            ph.push(Phase::FlowSolve);
        }
        ph.push(Phase::Boxes);
        ph.push(Phase::Check);
        ph
    }

    /// `n` steps, with the flow on or off: the list of [`Simulation::phases`], run by one of two
    /// executors that differ only in who runs which item. Every item's work is one of the phase
    /// functions below (`gather_band`, `box_step`, `check_phase`, the flow's `solve`), shared by
    /// both: the team (several workers, `advance_team`) and the calling thread alone
    /// (`advance_alone`: the same items in order, without the team's locks and queues, which cost
    /// about 5 % of a step at L = 128 on one thread).
    fn advance_steps(&mut self, n: u64, on: bool) -> Result<()> {
        if n == 0 {
            return Ok(());
        }
        self.refresh_alone();
        let phases = self.phases();
        if self.threads.min(self.boxes.len()) <= 1 {
            self.advance_alone(n, on, &phases)
        } else {
            self.advance_team(n, on, &phases)
        }
    }

    /// The GatherH phase on the calling thread: every band of h into `self.h`.
    fn gather_h_alone(&mut self) {
        let lx = self.geom.lx;
        let refs: Vec<&Subdomain> = self.boxes.iter().collect();
        for (bi, chunk) in self.h.chunks_mut(H_BAND_ROWS * lx).enumerate() {
            gather_band(chunk, bi, &refs, &self.geom);
        }
    }

    /// The executor of one worker: each phase's items in order on the calling thread.
    fn advance_alone(&mut self, n: u64, on: bool, phases: &[Phase]) -> Result<()> {
        let geo = self.geom;
        let per = self.params.steps_per_unit() * self.check_every;
        let mut ms: Vec<Moments> = Vec::new();
        for _ in 0..n {
            let counter = 1 + if on { self.step } else { self.relax_steps };
            let check = counter % per == 0;
            for &ph in phases {
                match ph {
                    Phase::GatherH => self.gather_h_alone(),
                    Phase::FlowBoxes => {
                        let t0 = std::time::Instant::now();
                        if self.flow.wants_box_phase(on) {
                            let bands = [self.h.as_slice()];
                            let h = HRows::new(&bands, geo.l, geo.lx);
                            for b in self.boxes.iter_mut() {
                                self.flow.box_phase(b, &geo, &h);
                            }
                        }
                        self.flow_seconds += t0.elapsed().as_secs_f64();
                    }
                    Phase::FlowSolve => {
                        let t0 = std::time::Instant::now();
                        let bands = [self.h.as_slice()];
                        let h = HRows::new(&bands, geo.l, geo.lx);
                        let mut refs: Vec<&mut Subdomain> = self.boxes.iter_mut().collect();
                        let solved = self.flow.solve(&mut refs, &geo, &h, on);
                        self.flow_seconds += t0.elapsed().as_secs_f64();
                        solved?;
                        let step = self.step;
                        courant_check(self.flow.as_ref(), &self.params, on, self.time(), step)?;
                    }
                    Phase::Boxes => {
                        let bands = [self.h.as_slice()];
                        let h = HRows::new(&bands, geo.l, geo.lx);
                        let view = self.flow.view(on);
                        let k = &self.coeffs;
                        ms.clear();
                        for b in self.boxes.iter_mut() {
                            if let Some(m) = box_step(b, check, &geo, k, &view, &h) {
                                ms.push(m);
                            }
                        }
                    }
                    Phase::Check => {}
                }
            }
            if on {
                self.step = counter;
            } else {
                self.relax_steps = counter;
            }
            if check && phases.contains(&Phase::Check) {
                let clock = if on {
                    (false, self.time(), self.step)
                } else {
                    let n = self.relax_steps;
                    (true, n as f64 * self.params.dt, n)
                };
                let mut refs: Vec<&mut Subdomain> = self.boxes.iter_mut().collect();
                check_phase(&mut refs, &ms, &geo, &self.params, clock)?;
                self.alone_at = self.boxes.iter().map(|b| (b.ox, b.oy)).collect();
            }
        }
        Ok(())
    }

    /// The team executor (see `team.rs`): the parallel phases are claimable items (bands of h,
    /// boxes) with preferred owners; a serial phase runs on the worker that completes the phase
    /// before it, then the next parallel phase opens.
    fn advance_team(&mut self, n: u64, on: bool, phases: &[Phase]) -> Result<()> {
        use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, AtomicUsize, Ordering};
        use std::sync::{Mutex, RwLock};
        let geo = self.geom;
        let lx = geo.lx;
        let nb = self.boxes.len();
        let per = self.params.steps_per_unit() * self.check_every;
        let base = if on { self.step } else { self.relax_steps };
        let flow_step = self.step;
        let plan = |oy: &[i64]| Layout::new(oy, self.threads, &geo, H_BAND_ROWS);
        let lay0 = plan(&self.boxes.iter().map(|b| b.oy).collect::<Vec<_>>());
        let t = lay0.workers();
        let nbands = geo.l.div_ceil(H_BAND_ROWS);
        let hbands: Vec<Slot<RwLock<Vec<f64>>>> = (0..nbands)
            .map(|b| {
                let rows = H_BAND_ROWS.min(geo.l - b * H_BAND_ROWS);
                Slot(RwLock::new(vec![0.0; rows * lx]))
            })
            .collect();
        let cells: Vec<Slot<RwLock<Subdomain>>> = std::mem::take(&mut self.boxes)
            .into_iter()
            .map(|b| Slot(RwLock::new(b)))
            .collect();
        let moms: Vec<Slot<Mutex<Moments>>> = (0..nb)
            .map(|_| Slot(Mutex::new(Moments::default())))
            .collect();
        let layout = RwLock::new(lay0);
        let queues: Vec<Slot<Queue>> = (0..t).map(|_| Slot(Queue::new())).collect();
        queues.iter().for_each(|q| q.0.open(0));
        let epoch = AtomicU32::new(0);
        let finished = AtomicUsize::new(0);
        let stop = AtomicBool::new(false);
        let done = AtomicU64::new(n);
        let failed: Mutex<Option<Error>> = Mutex::new(None);
        // `steps`: how many steps of the batch were completed
        let fail = |steps: u64, e: Error| {
            *failed.lock().unwrap() = Some(e);
            done.store(steps, Ordering::Relaxed);
            stop.store(true, Ordering::Release);
        };
        let (k, params) = (&self.coeffs, &self.params);
        let flow = RwLock::new(&mut self.flow);
        let phases = phases.to_vec();
        let read_h = || -> Vec<_> { hbands.iter().map(|b| b.0.read().unwrap()).collect() };
        // a serial phase, on the worker that completed the phase before it
        let flow_nanos = AtomicU64::new(0);
        let serial = |ph: Phase, s: u64, counter: u64| match ph {
            Phase::FlowSolve => {
                let t0 = std::time::Instant::now();
                let hg = read_h();
                let hs: Vec<&[f64]> = hg.iter().map(|g| g.as_slice()).collect();
                let h = HRows::new(&hs, H_BAND_ROWS, lx);
                let mut guards: Vec<_> = cells.iter().map(|c| c.0.write().unwrap()).collect();
                let mut refs: Vec<&mut Subdomain> = guards.iter_mut().map(|g| &mut **g).collect();
                let mut fl = flow.write().unwrap();
                let step = if on { counter - 1 } else { flow_step };
                let checked = fl.solve(&mut refs, &geo, &h, on).and_then(|_| {
                    courant_check(fl.as_ref(), params, on, step as f64 * params.dt, step)
                });
                flow_nanos.fetch_add(t0.elapsed().as_nanos() as u64, Ordering::Relaxed);
                if let Err(e) = checked {
                    fail(s, e);
                }
            }
            Phase::Check => {
                let ms: Vec<Moments> = moms.iter().map(|m| *m.0.lock().unwrap()).collect();
                let mut guards: Vec<_> = cells.iter().map(|c| c.0.write().unwrap()).collect();
                let clock = (!on, counter as f64 * params.dt, counter);
                match check_phase(&mut guards, &ms, &geo, params, clock) {
                    Err(e) => fail(s + 1, e),
                    Ok(true) => {
                        let oy: Vec<i64> = guards.iter().map(|b| b.oy).collect();
                        *layout.write().unwrap() = plan(&oy);
                    }
                    Ok(false) => {}
                }
            }
            Phase::GatherH | Phase::FlowBoxes | Phase::Boxes => unreachable!("parallel phase"),
        };
        // one parallel phase's items, claimed from the worker's own queue first
        let parallel = |ph: Phase, w: usize, e: u32, check: bool| -> bool {
            let lay = layout.read().unwrap();
            let (lists, total) = match ph {
                Phase::GatherH => (&lay.bands, nbands),
                _ => (&lay.owned, nb),
            };
            // h is read-only in the box phases: read every band once
            let boxes = matches!(ph, Phase::Boxes | Phase::FlowBoxes);
            let hg = if boxes { read_h() } else { Vec::new() };
            let hs: Vec<&[f64]> = hg.iter().map(|g| g.as_slice()).collect();
            let h = HRows::new(&hs, H_BAND_ROWS, lx);
            let fl = if boxes {
                Some(flow.read().unwrap())
            } else {
                None
            };
            let view = fl.as_ref().map(|f| f.view(on));
            // the same answer on every worker: the provider changes only in its serial solve
            let prep = ph == Phase::FlowBoxes && fl.as_ref().is_some_and(|f| f.wants_box_phase(on));
            let t0 = std::time::Instant::now();
            let mut last = false;
            for qi in (0..t).map(|j| (w + j) % t) {
                while let Some(item) = queues[qi].0.claim(e, lists[qi].len()) {
                    let i = lists[qi][item];
                    match (ph, &view) {
                        (Phase::GatherH, _) => {
                            let mut band = hbands[i].0.write().unwrap();
                            let guards: Vec<_> = lay.touching[i]
                                .iter()
                                .map(|&j| cells[j].0.read().unwrap())
                                .collect();
                            let refs: Vec<&Subdomain> = guards.iter().map(|g| &**g).collect();
                            gather_band(&mut band, i, &refs, &geo);
                        }
                        (Phase::FlowBoxes, _) => {
                            if prep {
                                let mut b = cells[i].0.write().unwrap();
                                if let Some(f) = fl.as_ref() {
                                    f.box_phase(&mut b, &geo, &h);
                                }
                            }
                        }
                        (_, Some(v)) => {
                            let mut b = cells[i].0.write().unwrap();
                            if let Some(m) = box_step(&mut b, check, &geo, k, v, &h) {
                                *moms[i].0.lock().unwrap() = m;
                            }
                        }
                        _ => unreachable!("box phase without a flow view"),
                    }
                    if finished.fetch_add(1, Ordering::AcqRel) + 1 == total {
                        last = true;
                    }
                }
            }
            // the per-box part of the flow, as one worker spends it (the others in parallel)
            if prep && w == 0 {
                flow_nanos.fetch_add(t0.elapsed().as_nanos() as u64, Ordering::Relaxed);
            }
            last
        };
        // a worker that panics sets `abort`, so that the others stop waiting for a phase it
        // would never complete; the panic then reaches the caller (rayon re-raises it)
        let abort = AtomicBool::new(false);
        let worker = |w: usize| {
            let mut e = 0u32;
            for s in 0..n {
                let counter = base + s + 1;
                let check = counter % per == 0;
                let mut pi = 0;
                while pi < phases.len() {
                    let ph = phases[pi];
                    if parallel(ph, w, e, check) {
                        // this worker completed the phase: the serial phases after it, then
                        // open the next parallel one
                        while let Some(&sp) = phases.get(pi + 1).filter(|p| p.is_serial()) {
                            if sp != Phase::Check || check {
                                serial(sp, s, counter);
                            }
                            pi += 1;
                        }
                        finished.store(0, Ordering::Relaxed);
                        queues.iter().for_each(|q| q.0.open(e + 1));
                        epoch.store(e + 1, Ordering::Release);
                    } else {
                        while phases.get(pi + 1).is_some_and(|p| p.is_serial()) {
                            pi += 1;
                        }
                    }
                    if !wait_for(&epoch, e + 1, &abort) {
                        return;
                    }
                    e += 1;
                    pi += 1;
                    // a failed serial phase ends the batch at this step
                    if stop.load(Ordering::Acquire) {
                        return;
                    }
                }
            }
        };
        let run = |w: usize| {
            if let Err(p) = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| worker(w))) {
                abort.store(true, Ordering::Release);
                std::panic::resume_unwind(p);
            }
        };
        if t == 1 {
            worker(0);
        } else {
            self.pool.broadcast(|ctx| {
                if ctx.index() < t {
                    run(ctx.index());
                }
            });
        }
        self.boxes = cells
            .into_iter()
            .map(|c| c.0.into_inner().unwrap())
            .collect();
        self.alone_at = self.boxes.iter().map(|b| (b.ox, b.oy)).collect();
        self.flow_seconds += flow_nanos.load(Ordering::Relaxed) as f64 * 1e-9;
        let done = done.load(Ordering::Relaxed);
        if on {
            self.step = base + done;
        } else {
            self.relax_steps = base + done;
        }
        match failed.into_inner().unwrap() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// Relax for `t` time units at Pe = 0 (does not advance the flow clock).
    pub fn relax(&mut self, t: f64) -> Result<()> {
        let n = self.whole_steps("t", t)?;
        self.advance_steps(n, false)
    }

    /// Advance `t` time units with the flow on.
    pub fn advance(&mut self, t: f64) -> Result<()> {
        let n = self.whole_steps("t", t)?;
        self.advance_steps(n, true)
    }

    /// The number of steps in `t` time units; an error naming `key` when `t` is not a whole
    /// number of steps (possible only when dt > 1: silently rounding would change the time).
    fn whole_steps(&self, key: &str, t: f64) -> Result<u64> {
        let dt = self.params.dt;
        let n = (t / dt).round();
        if !t.is_finite() || t < 0.0 {
            return Err(Error::config(
                key,
                format!("must be finite and >= 0, got {t}"),
            ));
        }
        if (n * dt - t).abs() > 1e-9 * t.max(1.0) {
            return Err(Error::config(
                key,
                format!("must be a whole number of steps of dt = {dt}, got {t}"),
            ));
        }
        Ok(n as u64)
    }

    /// Advance a whole number of steps with the flow on.
    pub fn advance_n(&mut self, n: u64) -> Result<()> {
        self.advance_steps(n, true)
    }

    /// Observations of every droplet now.
    pub fn observe(&self) -> Vec<Obs> {
        self.moments()
            .iter()
            .zip(&self.boxes)
            .map(|(m, b)| {
                let ws = m.wsum.max(f64::MIN_POSITIVE);
                let (cx, cy) = (m.wx / ws, m.wy / ws);
                Obs {
                    x: b.ox as f64 + cx,
                    y: b.oy as f64 + cy,
                    mass: m.m0 / PHI0,
                    area: m.area as f64,
                    ixx: m.wxx / ws - cx * cx,
                    ixy: m.wxy / ws - cx * cy,
                    iyy: m.wyy / ws - cy * cy,
                }
            })
            .collect()
    }

    /// Per-droplet sum over x of phi_i / phi0 for every global row (N x L, row-major).
    pub fn row_mass(&self) -> Vec<f64> {
        let geo = self.geom;
        let l = geo.l;
        let mut out = vec![0.0; self.n() * l];
        for (i, b) in self.boxes.iter().enumerate() {
            for r in 0..geo.h {
                let k = Subdomain::idx(&geo, r, 0);
                let s: f64 = b.phi[k..k + geo.w].iter().sum();
                out[i * l + b.oy as usize + r] = s / PHI0;
            }
        }
        out
    }

    /// Global fields: h = sum phi^2 and q = sum phi^4 (L x Lx, row-major).
    pub fn h_q(&self) -> (Vec<f64>, Vec<f64>) {
        let geo = self.geom;
        let mut h = vec![0.0; geo.l * geo.lx];
        let mut q = vec![0.0; geo.l * geo.lx];
        for b in &self.boxes {
            let x0 = b.gx0(&geo);
            for r in 0..geo.h {
                let gy = b.oy as usize + r;
                for c in 0..geo.w {
                    let p = b.get(&geo, r, c);
                    let gx = (x0 + c) % geo.lx;
                    let p2 = p * p;
                    h[gy * geo.lx + gx] += p2;
                    q[gy * geo.lx + gx] += p2 * p2;
                }
            }
        }
        (h, q)
    }

    /// Overlap density eps * sum_{i<j} phi_i^2 phi_j^2 = eps (h^2 - q) / 2, summed over rows in
    /// bins of `dy` rows: (ceil(L/dy) x Lx, row-major).
    pub fn overlap_profile(&self, dy: usize) -> Vec<f64> {
        let geo = self.geom;
        let dy = dy.max(1);
        let nb = geo.l.div_ceil(dy);
        let (h, q) = self.h_q();
        let mut out = vec![0.0; nb * geo.lx];
        let e = self.params.eps;
        for y in 0..geo.l {
            let b = y / dy;
            for x in 0..geo.lx {
                let k = y * geo.lx + x;
                out[b * geo.lx + x] += 0.5 * e * (h[k] * h[k] - q[k]);
            }
        }
        out
    }

    /// For pictures: the index of the droplet with the largest phi at each site (-1 where all
    /// are below 0.1 phi0) and that phi (both L x Lx, row-major).
    pub fn composite(&self) -> (Vec<i32>, Vec<f64>) {
        let geo = self.geom;
        let mut label = vec![-1i32; geo.l * geo.lx];
        let mut best = vec![0.0f64; geo.l * geo.lx];
        for (i, b) in self.boxes.iter().enumerate() {
            let x0 = b.gx0(&geo);
            for r in 0..geo.h {
                let gy = b.oy as usize + r;
                for c in 0..geo.w {
                    let p = b.get(&geo, r, c);
                    let k = gy * geo.lx + (x0 + c) % geo.lx;
                    if p > best[k] {
                        best[k] = p;
                        if p > 0.1 * PHI0 {
                            label[k] = i as i32;
                        }
                    }
                }
            }
        }
        (label, best)
    }

    /// Droplet i's field embedded in the global grid (L x Lx, zero outside its box).
    pub fn global_field(&self, i: usize) -> Vec<f64> {
        let geo = self.geom;
        let mut out = vec![0.0; geo.l * geo.lx];
        let b = &self.boxes[i];
        let x0 = b.gx0(&geo);
        for r in 0..geo.h {
            let gy = b.oy as usize + r;
            for c in 0..geo.w {
                out[gy * geo.lx + (x0 + c) % geo.lx] = b.get(&geo, r, c);
            }
        }
        out
    }

    /// Take `spec.count` samples, `spec.every` time units apart, starting now. Each sample
    /// records positions and shape now and the centre-of-mass velocity over the next time unit
    /// (SI definition); the state ends at the sample time after the last one (`spec.tail`) or
    /// one velocity window after the last one.
    pub fn run_samples(&mut self, spec: SampleSpec) -> Result<SampleBlock> {
        let n = self.n();
        let l = self.geom.l;
        let mut blk = SampleBlock::default();
        let per = self.params.steps_per_unit();
        // velocity window: one time unit, or one step when dt > 1
        let win_steps = per.max(1);
        let win_t = win_steps as f64 * self.params.dt;
        let every_steps = self.whole_steps("sample_every", spec.every as f64)?;
        if every_steps < win_steps {
            return Err(Error::config(
                "sample_every",
                format!("must be >= the velocity window {win_t}, got {}", spec.every),
            ));
        }
        for s in 0..spec.count {
            let t = self.time();
            let o0 = self.observe();
            let rm = self.row_mass();
            if spec.overlap_stride > 0 && s % spec.overlap_stride == 0 {
                blk.overlap_t.push(t);
                blk.overlap.extend(self.overlap_profile(spec.overlap_dy));
            }
            self.advance_n(win_steps)?;
            let o1 = self.observe();
            let mut mom = vec![0.0; l];
            let mut den = vec![0.0; l];
            for i in 0..n {
                let (a, b) = (&o0[i], &o1[i]);
                let vx = (b.x - a.x) / win_t;
                let vy = (b.y - a.y) / win_t;
                blk.t.push(t);
                blk.droplet.push(i as i32);
                blk.x.push(a.x);
                blk.y.push(a.y);
                blk.vx.push(vx);
                blk.vy.push(vy);
                blk.mass.push(a.mass);
                blk.area.push(a.area);
                blk.ixx.push(a.ixx);
                blk.ixy.push(a.ixy);
                blk.iyy.push(a.iyy);
                for y in 0..l {
                    let m = rm[i * l + y];
                    mom[y] += vx * m * PHI0;
                    den[y] += m;
                }
            }
            blk.momentum.extend(mom);
            blk.density.extend(den);
            if spec.tail || s + 1 < spec.count {
                self.advance_n(every_steps - win_steps)?;
            }
        }
        Ok(blk)
    }

    /// Full state as bytes (fields, box positions, clocks) for checkpoints.
    pub fn to_bytes(&self) -> Vec<u8> {
        let geo = self.geom;
        // the flow provider's own state (a flow solved every few steps, between its solves)
        // follows the boxes; its length is a run field, absent in older files
        let flow_state = self.flow.state_bytes();
        let mut run = vec![
            ("n", self.n() as u64),
            ("box_w", geo.w as u64),
            ("box_h", geo.h as u64),
            ("step", self.step),
            ("relax_steps", self.relax_steps),
        ];
        if !flow_state.is_empty() {
            run.push(("flow_state", flow_state.len() as u64));
        }
        let mut out = crate::checkpoint::encode_header(&self.params, &run);
        out.reserve(self.n() * (17 + 8 * geo.w * geo.h));
        for b in &self.boxes {
            out.extend_from_slice(&b.ox.to_le_bytes());
            out.extend_from_slice(&b.oy.to_le_bytes());
            out.push(b.frozen as u8);
            for v in b.interior(&geo) {
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
        out.extend_from_slice(&flow_state);
        out
    }

    /// Restore a state written by `to_bytes` into a simulation built from the same parameters.
    pub fn load_bytes(&mut self, data: &[u8]) -> Result<()> {
        self.load_bytes_impl(data, true, true)
    }

    /// Load the fields and box positions of a state written by `to_bytes` under other numerics
    /// (dt, stencil, advection, ...; the droplet count must match, the boxes may be larger
    /// than the state's: each field is re-embedded, see `embed`) and reset both clocks to
    /// zero: for studies that restart one relaxed state with several integrators, or go on
    /// from a state with room for a stronger drive.
    pub fn load_fields(&mut self, data: &[u8]) -> Result<()> {
        self.load_fields_relaxed(data, 0)
    }

    /// [`Sim::load_fields`], the fields then counting as `relax_steps` steps of this
    /// simulation's relaxation (no flow time): a warm-up made under a smaller dt stands for
    /// that many of this dt's steps, so the relaxation, its checkpoints and `load_relaxed`
    /// go on counting from there.
    pub fn load_fields_relaxed(&mut self, data: &[u8], relax_steps: u64) -> Result<()> {
        self.load_bytes_impl(data, false, false)?;
        self.step = 0;
        self.relax_steps = relax_steps;
        Ok(())
    }

    /// Start from a state written by `to_bytes` after a relaxation of a simulation whose
    /// parameters differ from these at most in Pe (the relaxation does not read it: no drive
    /// until the flow is on): the fields, boxes, clocks and flow state, as if this simulation
    /// had relaxed itself. Refused if the state has flow time (`step > 0`).
    pub fn load_relaxed(&mut self, data: &[u8]) -> Result<()> {
        let (hdr, _) = crate::checkpoint::decode_header(data)?;
        let mut same = self.params.clone();
        same.pe = hdr.to_params()?.pe;
        hdr.check_params(&same)?;
        if hdr.run_field("step")? != 0 {
            return Err(Error::Checkpoint(
                "a relaxed state must not have flow time (step > 0)".to_string(),
            ));
        }
        self.load_bytes_impl(data, false, true)
    }

    /// `check`: the parameters must be these, bit for bit; `flow`: the flow provider's state
    /// is restored too (same flow model and channel).
    fn load_bytes_impl(&mut self, data: &[u8], check: bool, flow: bool) -> Result<()> {
        let bad = |m: &str| Error::Checkpoint(m.to_string());
        let (hdr, used) = crate::checkpoint::decode_header(data)?;
        if check {
            hdr.check_params(&self.params)?;
        }
        let mut pos = used;
        let mut take = |n: usize| -> Result<&[u8]> {
            let s = data.get(pos..pos + n).ok_or_else(|| bad("truncated"))?;
            pos += n;
            Ok(s)
        };
        let u64_of = |s: &[u8]| u64::from_le_bytes(s.try_into().unwrap());
        let n = hdr.run_field("n")? as usize;
        let w = hdr.run_field("box_w")? as usize;
        let h = hdr.run_field("box_h")? as usize;
        let geo = self.geom;
        if n != self.n() || (check && (w != geo.w || h != geo.h)) {
            return Err(bad("droplet count or subdomain size differs"));
        }
        if w > geo.w || h > geo.h {
            return Err(bad(&format!(
                "subdomain size differs: the state's boxes are {w} x {h}, larger than these \
                 ({} x {}); a state loads into boxes of its own size or larger",
                geo.w, geo.h
            )));
        }
        if !check {
            // other numerics are welcome, another channel is not: the boxes' origins and the
            // fields' periodic images are positions in this one
            let theirs = hdr.param("L").zip(hdr.param("Lx"));
            let ours = (self.params.l, self.params.lx);
            if let Some((Value::Int(l), Value::Int(lx))) = theirs {
                if (*l, *lx) != (ours.0 as i64, ours.1 as i64) {
                    return Err(bad(&format!(
                        "channel differs: L = {l}, Lx = {lx} in the state, L = {}, Lx = {} here",
                        ours.0, ours.1
                    )));
                }
            }
        }
        let step = hdr.run_field("step")?;
        let relax = hdr.run_field("relax_steps")?;
        let mut boxes = self.boxes.clone();
        for (i, b) in boxes.iter_mut().enumerate() {
            b.ox = u64_of(take(8)?) as i64;
            b.oy = u64_of(take(8)?) as i64;
            let frozen = take(1)?[0] != 0;
            if !check && frozen != b.frozen {
                return Err(bad(&format!(
                    "droplet {i} is {} in the state and {} here (frozen)",
                    if frozen { "frozen" } else { "mobile" },
                    if b.frozen { "frozen" } else { "mobile" }
                )));
            }
            b.frozen = frozen;
            let raw = take(8 * w * h)?;
            let vals: Vec<f64> = raw
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
                .collect();
            if (w, h) == (geo.w, geo.h) {
                b.set_interior(&geo, &vals);
            } else {
                embed(b, &geo, &vals, (w, h));
            }
        }
        let flow_len = hdr.run_field("flow_state").unwrap_or(0) as usize;
        let flow_state = take(flow_len)?;
        if flow {
            self.flow.load_state(flow_state)?;
        }
        self.boxes = boxes;
        self.step = step;
        self.relax_steps = relax;
        Ok(())
    }
}

/// Put a state's w x h box field (origin `b.ox`, `b.oy`, as read) into `b`'s larger box, each
/// site at its own global position: the new box is centred on the old one (in y kept inside
/// the channel), and the sites it adds hold the mean of the old box's open edges (not those on
/// a wall, where a droplet may touch them, nor the periodic seam of a box as wide as the
/// channel), the vapour there: the field is continuous and each droplet's mass changes only by
/// that vapour.
fn embed(b: &mut Subdomain, geo: &Geom, vals: &[f64], (w, h): (usize, usize)) {
    let (bottom, top) = (b.oy > 0, (b.oy as usize) + h < geo.l);
    let sides = w < geo.lx;
    let ring: Vec<f64> = (0..h)
        .flat_map(|r| (0..w).map(move |c| (r, c)))
        .filter(|&(r, c)| {
            (r == 0 && bottom) || (r + 1 == h && top) || (sides && (c == 0 || c + 1 == w))
        })
        .map(|(r, c)| vals[r * w + c])
        .collect();
    let vapour = if ring.is_empty() {
        0.0
    } else {
        ring.iter().sum::<f64>() / ring.len() as f64
    };
    let ox = b.ox - ((geo.w - w) / 2) as i64;
    let oy = (b.oy - ((geo.h - h) / 2) as i64).clamp(0, (geo.l - geo.h) as i64);
    let (dc, dr) = (b.ox - ox, b.oy - oy);
    let mut out = vec![vapour; geo.w * geo.h];
    for r in 0..h {
        let rr = (r as i64 + dr) as usize;
        for c in 0..w {
            // a box as wide as the channel wraps (its x edges are the periodic seam)
            let cc = (c as i64 + dc).rem_euclid(geo.w as i64) as usize;
            out[rr * geo.w + cc] = vals[r * w + c];
        }
    }
    b.ox = ox;
    b.oy = oy;
    b.set_interior(geo, &out);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dense_stokes(flow_every: usize) -> Simulation {
        let mut p = Params::table_s1(64);
        p.pe = 20.0;
        p.flow = crate::params::FlowModel::Stokes;
        p.eta = 50.0;
        p.flow_every = flow_every;
        let init = InitSpec {
            centers: vec![],
            packing_fraction: 0.67,
            seed: 3,
            frozen: vec![],
        };
        let mut s = Simulation::new(p, &init, 1).unwrap();
        s.relax(20.0).unwrap();
        s.advance_n(30).unwrap();
        s
    }

    /// The mu a flow solve leaves in a box for the step to reuse is exactly the mu the step
    /// would compute itself: one step with the reuse equals, bit for bit, one step without.
    #[test]
    fn the_solves_mu_is_the_steps_own() {
        let mut s = dense_stokes(1);
        let geo = s.geom;
        s.refresh_alone();
        s.gather_h_alone();
        let bands = [s.h.as_slice()];
        let h = HRows::new(&bands, geo.l, geo.lx);
        let mut refs: Vec<&mut Subdomain> = s.boxes.iter_mut().collect();
        s.flow.solve(&mut refs, &geo, &h, true).unwrap();
        let view = s.flow.view(true);
        let (mut fresh, mut alone) = (0, 0);
        for b in s.boxes.iter_mut() {
            let mut c = b.clone();
            c.mu_fresh = false;
            fresh += b.mu_fresh as usize;
            alone += b.alone as usize;
            integrate::advance(b, &geo, &s.coeffs, &view, &h);
            integrate::advance(&mut c, &geo, &s.coeffs, &view, &h);
            assert!(b.interior(&geo) == c.interior(&geo), "reused mu differs");
            assert!(!b.mu_fresh);
        }
        assert_eq!(fresh, s.boxes.len());
        assert!(
            alone < s.boxes.len(),
            "the scene must have overlapping boxes"
        );
    }

    /// A lone droplet carried by the flow exerts no net x-force on the fluid (its own terms'
    /// net x-force is projected out; before, it was about -0.044 U/M, 1.5 % of its sum |f_x|),
    /// while its y-force is left alone.
    #[test]
    fn a_moving_droplet_has_no_net_x_force() {
        let mut p = Params::table_s1(64);
        p.lx = 128;
        p.pe = 100.0;
        p.flow = crate::params::FlowModel::Stokes;
        p.eta = 3.41;
        p.flow_every = 1;
        let init = InitSpec {
            centers: vec![(64.0, 20.0)],
            packing_fraction: 0.0,
            seed: 0,
            frozen: vec![],
        };
        let mut s = Simulation::new(p.clone(), &init, 1).unwrap();
        s.relax(200.0).unwrap();
        s.advance(300.0).unwrap();
        let geo = s.geom;
        s.refresh_alone();
        s.gather_h_alone();
        let bands = [s.h.as_slice()];
        let h = HRows::new(&bands, geo.l, geo.lx);
        let mut st = crate::flow::Stokes::new(&p, None).unwrap();
        let mut refs: Vec<&mut Subdomain> = s.boxes.iter_mut().collect();
        st.solve(&mut refs, &geo, &h, true).unwrap();
        let n = (geo.l * geo.lx) as f64;
        let (fx, fy) = st.forces();
        let scale = fx.iter().map(|v| v.abs()).sum::<f64>();
        let (mx, my) = st.removed_mean();
        assert!(
            (mx * n).abs() < 1e-12 * scale,
            "net F_x {} of sum |f_x| {scale}",
            mx * n
        );
        // 20 sites from a wall the droplet's own y-force is not zero (and not touched)
        assert!((my * n).abs() > 1e-9 * fy.iter().map(|v| v.abs()).sum::<f64>());
    }

    /// A box's kept face window is the window of its key (its position and the flow now).
    /// `mean_force`: a droplet pressed on a frozen one pushes the fluid with a net x-force
    /// (the obstacle's reaction); "auto" keeps it with frozen droplets and removes it without,
    /// "remove" always removes it.
    #[test]
    fn mean_force_is_kept_with_frozen_droplets_under_auto() {
        use crate::params::MeanForce;
        let run = |mean_force: MeanForce, frozen: Vec<usize>| {
            let mut p = Params::table_s1(64);
            p.flow = crate::params::FlowModel::Stokes;
            p.eta = 50.0;
            p.flow_every = 1;
            p.mean_force = mean_force;
            let init = InitSpec {
                centers: vec![(30.0, 32.0), (43.0, 30.0)],
                packing_fraction: 0.0,
                seed: 0,
                frozen,
            };
            let mut s = Simulation::new(p, &init, 1).unwrap();
            s.relax(20.0).unwrap();
            let (fx, _) = s.net_force_now().unwrap().unwrap();
            (fx, s)
        };
        let sum_fx = |s: &mut Simulation| {
            // the force the solve used: solve once more and sum the site forces it kept
            let geo = s.geom;
            s.gather_h_alone();
            let bands = [s.h.as_slice()];
            let h = HRows::new(&bands, geo.l, geo.lx);
            let frozen: Vec<&Subdomain> = s.boxes.iter().filter(|b| b.frozen).collect();
            let chi = crate::flow::Stokes::obstacle_of(&frozen, &geo, &s.params);
            let mut st = crate::flow::Stokes::new(&s.params, chi.as_deref()).unwrap();
            let mut refs: Vec<&mut Subdomain> = s.boxes.iter_mut().collect();
            st.solve(&mut refs, &geo, &h, false).unwrap();
            let (fx, _) = st.forces();
            (
                fx.iter().sum::<f64>(),
                fx.iter().map(|v| v.abs()).sum::<f64>(),
            )
        };
        let (net_auto, mut auto) = run(MeanForce::Auto, vec![1]);
        let (net_remove, mut remove) = run(MeanForce::Remove, vec![1]);
        // the two relaxations differ by the flow each drove, not by much
        assert!((net_auto - net_remove).abs() < 0.01 * net_auto.abs());
        let (kept, scale) = sum_fx(&mut auto);
        assert!(
            net_auto.abs() > 1e-3 * scale,
            "a pressed droplet pushes: {net_auto} of {scale}"
        );
        assert!(
            (kept - net_auto).abs() < 1e-9 * scale,
            "auto keeps it: {kept} vs {net_auto}"
        );
        let (removed, _) = sum_fx(&mut remove);
        assert!(removed.abs() < 1e-9 * scale, "remove removes it: {removed}");
        let (_, mut free) = run(MeanForce::Auto, vec![]);
        let (free_sum, free_scale) = sum_fx(&mut free);
        assert!(
            free_sum.abs() < 1e-9 * free_scale,
            "auto removes it without frozen droplets"
        );
    }

    /// Frozen droplets under the default obstacle solve (capacitance on the Fourier solve) and
    /// under the sparse Cholesky of the whole system: the same trajectory to round-off, with a
    /// droplet pressed on the frozen one and the drive on.
    #[test]
    fn the_obstacle_solvers_step_alike() {
        let start = || {
            let mut p = Params::table_s1(64);
            p.pe = 20.0;
            p.flow = crate::params::FlowModel::Stokes;
            p.eta = 50.0;
            p.flow_every = 1;
            let init = InitSpec {
                centers: vec![(30.0, 32.0), (43.0, 30.0), (16.0, 12.0), (50.0, 52.0)],
                packing_fraction: 0.0,
                seed: 0,
                frozen: vec![1],
            };
            Simulation::new(p, &init, 1).unwrap()
        };
        let run = |method: crate::stokes::Method, want: &str| {
            let mut s = start();
            let frozen: Vec<&Subdomain> = s.boxes.iter().filter(|b| b.frozen).collect();
            let chi = crate::flow::Stokes::obstacle_of(&frozen, &s.geom, &s.params);
            let st = crate::flow::Stokes::with_method(&s.params, chi.as_deref(), method).unwrap();
            assert_eq!(st.backend(), want);
            s.set_flow(Box::new(st)).unwrap();
            s.relax(10.0).unwrap();
            s.advance_n(40).unwrap();
            s
        };
        let a = run(crate::stokes::Method::Auto, "capacitance");
        let b = run(crate::stokes::Method::Sparse, "sparse");
        let max_diff = |x: &Simulation, y: &Simulation| {
            let mut d: f64 = 0.0;
            for (bx, by) in x.boxes.iter().zip(&y.boxes) {
                assert_eq!((bx.ox, bx.oy), (by.ox, by.oy));
                for (p, q) in bx.phi.iter().zip(&by.phi) {
                    d = d.max((p - q).abs());
                }
            }
            d
        };
        let (d, moved) = (max_diff(&a, &b), max_diff(&a, &start()));
        println!(
            "capacitance vs sparse after relax 10 + 40 steps: max|dphi| = {d:.1e} (moved {moved:.1e})"
        );
        assert!(d < 1e-11, "{d}");
        // the fields moved, so the comparison could fail
        assert!(moved > 1e-4, "{moved}");
    }

    #[test]
    fn kept_face_windows_are_those_of_the_flow_now() {
        let mut s = dense_stokes(4);
        s.advance_n(3).unwrap();
        let geo = s.geom;
        let FlowView::Faces { ux, uy, version } = s.flow.view(true) else {
            panic!("stokes has face velocities")
        };
        let mut kept = 0;
        for b in &s.boxes {
            if b.faces_key == Some((b.ox, b.oy, version)) {
                let mut w = Vec::new();
                crate::flow::face_window(&mut w, b, &geo, ux, uy);
                assert!(w == b.faces);
                kept += 1;
            }
        }
        assert!(kept > 0);
    }
}

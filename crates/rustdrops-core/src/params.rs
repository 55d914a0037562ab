//! Model and run parameters, with the paper's symbols, their derived quantities and validation.

use crate::error::{Error, Result};

/// phi inside a droplet (paper: phi0 = 2).
pub const PHI0: f64 = 2.0;

/// Defines a config enum once: its variants, their config names (`NAMES`, what the schema
/// lists as the allowed values), `parse` (the error names `KEY` and the allowed values) and
/// `name`.
macro_rules! choice_enum {
    (
        $(#[$m:meta])*
        $name:ident, key = $key:literal {
            $( $(#[$vm:meta])* $var:ident = $s:literal ),+ $(,)?
        }
    ) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum $name {
            $( $(#[$vm])* $var ),+
        }

        impl $name {
            /// The config key this enum is the value of.
            pub const KEY: &'static str = $key;
            /// Every variant, in the order of [`Self::NAMES`].
            pub const ALL: &'static [Self] = &[$(Self::$var),+];
            /// The config names of the variants (the allowed values of `KEY`).
            pub const NAMES: &'static [&'static str] = &[$($s),+];

            pub fn parse(s: &str) -> Result<Self> {
                Self::NAMES
                    .iter()
                    .position(|n| *n == s)
                    .map(|i| Self::ALL[i])
                    .ok_or_else(|| choice_error(Self::KEY, s, Self::NAMES))
            }
            pub fn name(self) -> &'static str {
                match self {
                    $( Self::$var => $s ),+
                }
            }
        }
    };
}

/// `key: got 'value', allowed: "a", "b"` (the value quoted as Python would print it).
pub fn choice_error(key: &str, got: &str, allowed: &[&str]) -> Error {
    let alts: Vec<String> = allowed.iter().map(|a| format!("\"{a}\"")).collect();
    Error::config(
        key,
        format!("got {}, allowed: {}", py_str(got), alts.join(", ")),
    )
}

choice_enum! {
    /// The two readings of the paper's dynamics (main-text Eq. 2 versus SI Eq. S3).
    Dynamics, key = "dynamics" {
        /// dphi/dt + v_x d_x phi = M lap mu   (conserved, Eq. 2 / S1)
        CahnHilliard = "cahn-hilliard",
        /// dphi/dt + v_x d_x phi = -M (mu + a_i)   (non-conserved, Eq. S3 without the outer
        /// Laplacian)
        AllenCahn = "allen-cahn",
    }
}

choice_enum! {
    /// Area control under Allen–Cahn (ignored under Cahn–Hilliard, which conserves mass by
    /// itself).
    AreaConstraint, key = "area_constraint" {
        /// Soft penalty mu_area (1 - A_i / (pi R^2))^2, A_i = sum phi_i^2 / phi0^2 (Loewe et al.
        /// 2020).
        Penalty = "penalty",
        /// Exact Lagrange multiplier keeping sum phi_i fixed, acting through g = phi^2 (phi0 -
        /// phi)^2.
        Lagrange = "lagrange",
        /// No area control (droplets shrink by curvature flow).
        None = "none",
    }
}

choice_enum! {
    /// What happens at a subdomain edge that is neither a wall nor the true periodic seam.
    SubdomainBc, key = "subdomain_bc" {
        /// x edges wrap inside the box (advected vapour leaves downstream and re-enters
        /// upstream); y edges are closed. Conserves mass exactly without a pile-up in front of
        /// the droplet.
        Periodic = "periodic",
        /// All edges closed (zero diffusive and advective flux).
        NoFlux = "noflux",
        /// phi = 0 (and mu = 0) outside the box, as in the paper's SI. Mass leaks through the
        /// edge.
        Dirichlet = "dirichlet",
    }
}

choice_enum! {
    /// A named set of numerics defaults (issue 12): every key it sets can still be given.
    Numerics, key = "numerics" {
        /// The numerics of the paper and of every study run before issue 12: Table S1's dt,
        /// the 5-point Laplacian, f64, the automatic boxes.
        Paper = "paper",
        /// The measured-best combination (docs/performance.md, "numerics = fast"): the
        /// 9-point Laplacian at [`fast_dt`], 0.9 of its explicit bound (explicit Euler only;
        /// other integrators keep the paper's defaults).
        Fast = "fast",
    }
}

choice_enum! {
    /// Spatial stencil of the Laplacian.
    Stencil, key = "laplacian" {
        /// The reference 5-point Laplacian.
        Five = "5pt",
        /// The isotropic 9-point Laplacian (Oono–Puri weights 2/3, 1/6, -10/3).
        Nine = "9pt",
    }
}

impl Stencil {
    /// Largest eigenvalue of -lap on the lattice (worst-case checkerboard mode).
    pub fn lam_max(self) -> f64 {
        match self {
            Self::Five => 8.0,
            Self::Nine => 16.0 / 3.0,
        }
    }
}

choice_enum! {
    /// Spatial discretisation of the advection term v_x d_x phi.
    Advection, key = "advection" {
        /// Second-order central difference (the reference scheme).
        Central2 = "central2",
        /// Fourth-order central difference.
        Central4 = "central4",
    }
}

choice_enum! {
    /// Time integrator.
    Integrator, key = "integrator" {
        /// Explicit (forward) Euler, the reference scheme.
        Euler = "euler",
        /// First-order stabilised semi-implicit Euler (Cahn–Hilliard): the linear biharmonic
        /// and a stabilisation S lap (phi^{n+1} - phi^n), S = 2 alpha + 8 eps, implicit; the
        /// nonlinear part and the advection explicit. Solved exactly per box by a real DFT in x
        /// and a DCT-II in y.
        Imex = "imex",
        /// Second-order variant of `Imex` for lone droplets: midpoint predictor, Crank–Nicolson
        /// corrector on the implicit part; other droplets frozen at the step start.
        Imex2 = "imex2",
        /// Exponential Euler (ETD1) for Cahn–Hilliard: the linear part L = -M kappa A^2
        /// (A = -lap) integrated exactly per mode, phi' = e^{dt L} phi + dt phi1(dt L) N(phi);
        /// same transforms as `Imex` (see `crate::etd`).
        Etd1 = "etd1",
        /// Cox–Matthews ETDRK2: an `Etd1` predictor a, then phi' = a + dt phi2(dt L) (N(a) -
        /// N(phi)); other droplets frozen at the step start (second order for lone droplets
        /// only).
        Etdrk2 = "etdrk2",
    }
}

choice_enum! {
    /// Where the fluid velocity comes from.
    FlowModel, key = "flow" {
        /// The paper's imposed steady Poiseuille flow (no hydrodynamics).
        Imposed = "imposed",
        /// Quasi-static Stokes flow solved from the droplets' forces, with no-slip walls and the
        /// drive G set from Pe (`crate::flow::Stokes`).
        Stokes = "stokes",
    }
}

choice_enum! {
    /// The domain mean of the droplets' force density under `flow = "stokes"`.
    MeanForce, key = "mean_force" {
        /// Removed without frozen droplets, kept with them: the mobile droplets' net force
        /// is zero in the continuum (a lattice error, removed), unless obstacles push back.
        Auto = "auto",
        /// Always removed (a uniform counter-force; the only choice before issue 13).
        Remove = "remove",
        /// Always kept (the walls and the obstacles take it).
        Keep = "keep",
    }
}

/// Everything the engine needs, already resolved (no optional values). Each field is one entry
/// of [`SCHEMA`] (`engine: true`); [`Params::fields`] and [`Params::from_values`] map between
/// the two by the config key.
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    /// Channel width (rows, y), walls at y = 0 and y = L.
    pub l: usize,
    /// Channel length (columns, x, periodic).
    pub lx: usize,
    pub r: f64,
    pub xi: f64,
    pub eps: f64,
    pub m: f64,
    pub d: f64,
    pub pe: f64,
    pub dt: f64,
    pub l_sub: usize,
    pub dynamics: Dynamics,
    pub area_constraint: AreaConstraint,
    pub mu_area: f64,
    pub subdomain_bc: SubdomainBc,
    pub laplacian: Stencil,
    pub advection: Advection,
    pub integrator: Integrator,
    /// Flow model (imposed, or Stokes solved from the droplets).
    pub flow: FlowModel,
    /// Fluid viscosity eta of the Stokes flow (lattice units).
    pub eta: f64,
    /// Brinkman (Hele-Shaw) friction gamma of the Stokes flow.
    pub friction: f64,
    /// Solve the Stokes flow every this many steps.
    pub flow_every: usize,
    /// Whether the Stokes solve removes the force's domain mean.
    pub mean_force: MeanForce,
}

/// Largest advective Courant number max|u| dt: checked on vmax by `validate` and, for a flow
/// solved from the droplets, on the solved flow at run time.
pub const COURANT_MAX: f64 = 0.1;

/// D* of [`Params::etd_bound`] (rounded down).
pub const ETD1_DSTAR: f64 = 3.4329;
/// D* of [`Params::etd_bound`] (rounded down).
pub const ETDRK2_DSTAR: f64 = 6.1960;

/// dt of the paper's Table S1, where d is tabulated.
pub fn table_dt(d: f64) -> Option<f64> {
    const TABLE: [(f64, f64); 6] = [
        (0.05, 0.125),
        (0.1, 0.25),
        (0.5, 0.5),
        (1.0, 1.0),
        (2.0, 1.0),
        (3.0, 1.0),
    ];
    TABLE
        .iter()
        .find(|(dd, _)| (dd - d).abs() <= 1e-12 * dd.max(1.0))
        .map(|&(_, dt)| dt)
}

/// Explicit-Euler stability bound (forward Euler, worst-case lattice mode, linearised about the
/// worst local state: phi in {0, phi0}, one overlapping neighbour at phi0).
///
/// Cahn–Hilliard: dt <= 2 / (M lam (2 alpha + 8 eps + kappa lam));
/// Allen–Cahn:    dt <= 2 / (M (2 alpha + 8 eps + kappa lam)).
pub fn stability_bound(
    dynamics: Dynamics,
    alpha: f64,
    kappa: f64,
    eps: f64,
    m: f64,
    lam: f64,
) -> f64 {
    let stiff = 2.0 * alpha + 8.0 * eps + kappa * lam;
    match dynamics {
        Dynamics::CahnHilliard => 2.0 / (m * lam * stiff),
        Dynamics::AllenCahn => 2.0 / (m * stiff),
    }
}

/// Default dt: the paper's table where d is tabulated and that dt is stable for the other
/// parameters; otherwise the largest of {1, 1/2, 1/4, ...} below the explicit stability bound
/// of the chosen dynamics.
pub fn default_dt(d: f64, dynamics: Dynamics, eps: f64, xi: f64, m: f64, lam: f64) -> f64 {
    let bound = scene_bound(d, dynamics, eps, xi, m, lam);
    if let Some(dt) = table_dt(d) {
        if dt <= bound {
            return dt;
        }
    }
    let mut dt = 1.0;
    while dt > bound && dt > 1e-6 {
        dt *= 0.5;
    }
    dt
}

/// [`stability_bound`] from the paper's parameters (alpha = eps / d, kappa = alpha xi^2 / 2).
fn scene_bound(d: f64, dynamics: Dynamics, eps: f64, xi: f64, m: f64, lam: f64) -> f64 {
    let alpha = eps / d;
    stability_bound(dynamics, alpha, alpha * xi * xi / 2.0, eps, m, lam)
}

/// Fraction of the explicit bound that `numerics = "fast"` steps at. The bound linearises the
/// overlap about one neighbour at phi0 (h = 4); the dense scene compresses droplets to
/// h = 4.2-4.8, so 0.9 of this bound is 0.89-0.92 of the bound with the measured h, where
/// every measured setting was stable over 1e5 units, and 1.07 of it was not
/// (benchmarks/results/lever3_9pt.txt).
pub const FAST_DT_FRACTION: f64 = 0.9;

/// The largest legal step (1/n, or a whole number of time units) at most
/// [`FAST_DT_FRACTION`] of `bound`, and above 1 also a divisor of every time in `times` (the
/// sample interval and the relaxation: a step of 3 cannot land on a sample every 100 units).
pub fn fast_dt(bound: f64, times: &[f64]) -> f64 {
    let cap = FAST_DT_FRACTION * bound;
    if cap >= 1.0 {
        let divides = |k: f64| times.iter().all(|t| (t / k).fract() == 0.0);
        let mut k = cap.floor();
        while k > 1.0 && !divides(k) {
            k -= 1.0;
        }
        k
    } else {
        // smallest n with 1/n <= cap (the epsilon keeps 1/n itself when cap is 1/n to roundoff)
        1.0 / (1.0 / cap - 1e-9).ceil().max(1.0)
    }
}

impl Params {
    /// The paper's Table S1 scene on an L x L channel: every constant default of the schema
    /// (R = 8, xi = 2, eps = 0.05, M = 0.1, d = 0.5, Pe = 2, Cahn–Hilliard, periodic boxes,
    /// explicit Euler) with dt = 0.5 and 32-site subdomains (the derived defaults of that
    /// scene) and mu_area = 1 (unused under Cahn–Hilliard). A fixture for tests and benches;
    /// [`resolve`] gives the full default configuration.
    pub fn table_s1(l: usize) -> Self {
        let get = |k: &str| match k {
            "L" | "Lx" => Some(Value::Int(l as i64)),
            "dt" => Some(Value::Float(0.5)),
            "L_sub" => Some(Value::Int(32)),
            "laplacian" => Some(Value::Str("5pt".into())),
            "mu_area" => Some(Value::Float(1.0)),
            "flow_every" => Some(Value::Int(auto_flow_every(680.0) as i64)),
            _ => None,
        };
        Params::from_values(&get).expect("the schema's defaults are of the right kinds")
    }

    pub fn alpha(&self) -> f64 {
        self.eps / self.d
    }
    pub fn kappa(&self) -> f64 {
        self.alpha() * self.xi * self.xi / 2.0
    }
    /// Interfacial tension sigma = sqrt(8 kappa alpha / 9).
    pub fn sigma(&self) -> f64 {
        (8.0 * self.kappa() * self.alpha() / 9.0).sqrt()
    }
    /// Velocity unit V = M eps / L.
    pub fn v_unit(&self) -> f64 {
        self.m * self.eps / self.l as f64
    }
    pub fn vmax(&self) -> f64 {
        self.pe * self.v_unit()
    }
    /// Capillary number of the Stokes flow, Ca = eta gamma_w R / sigma with the empty channel's
    /// wall shear rate gamma_w = 4 Pe V / L (reported for any flow model).
    pub fn capillary(&self) -> f64 {
        let gw = 4.0 * self.vmax() / self.l as f64;
        self.eta * gw * self.r / self.sigma()
    }
    /// Poiseuille profile at height y (continuous coordinate).
    pub fn vx(&self, y: f64) -> f64 {
        let l = self.l as f64;
        4.0 * self.vmax() * y * (l - y) / (l * l)
    }
    pub fn dt_bound(&self) -> f64 {
        stability_bound(
            self.dynamics,
            self.alpha(),
            self.kappa(),
            self.eps,
            self.m,
            self.laplacian.lam_max(),
        )
    }
    /// Box width (x) and height (y) of every droplet's subdomain.
    pub fn box_dims(&self) -> (usize, usize) {
        (self.l_sub.min(self.lx), self.l_sub.min(self.l))
    }
    /// Steps per time unit (dt must divide 1, or be a whole number of time units).
    pub fn steps_per_unit(&self) -> u64 {
        if self.dt <= 1.0 {
            (1.0 / self.dt).round() as u64
        } else {
            1
        }
    }

    /// Range checks; the message names the key and the allowed range.
    pub fn validate(&self) -> Result<()> {
        // every field's own range, from the schema (one definition of each range)
        for (name, v) in self.fields() {
            spec(name).check(&v)?;
        }
        let min_box = (2.0 * self.r + 4.0 * self.xi).ceil() as usize;
        if self.l < min_box || self.l > 1 << 16 {
            return Err(Error::config(
                "L",
                format!(
                    "must be in [{min_box}, 65536] (2R + 4xi and up), got {}",
                    self.l
                ),
            ));
        }
        if self.lx < min_box || self.lx > 1 << 16 {
            return Err(Error::config(
                "Lx",
                format!(
                    "must be in [{min_box}, 65536] (2R + 4xi and up), got {}",
                    self.lx
                ),
            ));
        }
        if self.l_sub < min_box {
            return Err(Error::config(
                "L_sub",
                format!(
                    "must be >= 2R + 4xi = {min_box} to hold a droplet and its interface, got {}",
                    self.l_sub
                ),
            ));
        }
        if self.dt > 1.0 {
            if (self.dt - self.dt.round()).abs() > 1e-12 {
                return Err(Error::config(
                    "dt",
                    format!("above 1 it must be a whole number, got {}", self.dt),
                ));
            }
        } else {
            let n = 1.0 / self.dt;
            if (n - n.round()).abs() > 1e-9 * n {
                return Err(Error::config(
                    "dt",
                    format!(
                        "must be 1/n for an integer n (so time units are whole steps), got {}",
                        self.dt
                    ),
                ));
            }
        }
        if self.integrator != Integrator::Euler {
            self.validate_imex()?;
        }
        let bound = self.dt_bound();
        if self.integrator == Integrator::Euler && self.dt > bound {
            return Err(Error::config(
                "dt",
                format!(
                    "{} exceeds the explicit stability bound {:.4} for {} with d = {}, {} Laplacian; use dt <= {:.4}",
                    self.dt,
                    bound,
                    self.dynamics.name(),
                    self.d,
                    self.laplacian.name(),
                    bound
                ),
            ));
        }
        let etd = self.etd_bound();
        if self.dt > etd {
            return Err(Error::config(
                "dt",
                format!(
                    "{} exceeds the stability bound {:.4} of integrator = {:?} (its nonlinear part \
                     is explicit; {:.1}x the explicit bound) with d = {}; use dt <= {:.4}, or \
                     integrator = \"imex2\" for larger steps",
                    self.dt,
                    etd,
                    self.integrator.name(),
                    etd / bound,
                    self.d,
                    etd
                ),
            ));
        }
        // Advective CFL of forward Euler with central differences (damped by diffusion; keep
        // the Courant number small so advection never sets the stability).
        let courant = self.vmax() * self.dt;
        if courant > COURANT_MAX {
            return Err(Error::config(
                "Pe",
                format!(
                    "vmax dt = {courant:.3} exceeds the advective limit 0.1; Pe must be <= {:.4e} at dt = {}",
                    0.1 / (self.v_unit() * self.dt),
                    self.dt
                ),
            ));
        }
        Ok(())
    }

    /// Stabilisation constant of the semi-implicit scheme: S = 2 alpha + 8 eps, a bound of the
    /// derivative of the explicit (nonlinear) part of mu over phi in [0, phi0], h <= 2 phi0^2.
    pub fn imex_s(&self) -> f64 {
        2.0 * self.alpha() + 8.0 * self.eps
    }

    /// Stabilisation S kept in the linear part L = -M (kappa A^2 + S A) of the exponential
    /// integrators: 0, so the whole nonlinear part is explicit and integrated by the phi
    /// functions. Measured on the dense scene (docs/performance.md section 6): S = 2 alpha +
    /// 8 eps (as imex) makes the <V_par> error of etd1 12x and of etdrk2 1.3x (dt = 1/2) to 7x
    /// (dt = 32) larger, S / 2 (the least S without a step bound) 7x and 1.1x to 3x; the price
    /// of S = 0 is the bound [`Params::etd_bound`], 17x (etd1) and 30x (etdrk2) the explicit
    /// one at d = 0.5.
    pub fn etd_s(&self) -> f64 {
        0.0
    }

    /// Step bound of the exponential integrators (with S = 0; infinite for the others), from
    /// the frozen-coefficient analysis of one mode, u' = -M kappa lam^2 u - M f lam u with
    /// f in [0, fmax], fmax = 2 alpha + 8 eps (as in the explicit bound: phi in {0, phi0}, one
    /// overlapping neighbour at phi0). With z = -dt M kappa lam^2 and r = f / (kappa lam) the
    /// amplification factor depends on (z, r) only, and z r^2 = -dt M f^2 / kappa =: -D on every
    /// mode, so the step is stable for all lam iff D <= D*: D* = 3.4329 (etd1; critical mode at
    /// kappa lam = 0.80 fmax) and 6.1960 (etdrk2; kappa lam = 0.59 fmax), found by bisection and
    /// checked in the unit tests. dt <= D* kappa / (M fmax^2); conservative where the critical
    /// lam exceeds the lattice's largest eigenvalue, and for lone droplets (fmax = 2 alpha).
    pub fn etd_bound(&self) -> f64 {
        let dstar = match self.integrator {
            Integrator::Etd1 => ETD1_DSTAR,
            Integrator::Etdrk2 => ETDRK2_DSTAR,
            _ => return f64::INFINITY,
        };
        let f = 2.0 * self.alpha() + 8.0 * self.eps;
        dstar * self.kappa() / (self.m * f * f)
    }

    /// Step bound of the chosen integrator: the explicit one for euler, [`Params::etd_bound`]
    /// for etd1 / etdrk2, infinite for imex / imex2 (the advective limit is separate).
    pub fn integrator_bound(&self) -> f64 {
        match self.integrator {
            Integrator::Euler => self.dt_bound(),
            _ => self.etd_bound(),
        }
    }

    /// What `integrator = "imex"` needs: the box operator must be diagonalised by a real DFT in
    /// x and a DCT-II in y (x edges wrapped, y edges mirrored) with the 5-point stencil.
    fn validate_imex(&self) -> Result<()> {
        let it = self.integrator.name();
        if self.dynamics != Dynamics::CahnHilliard {
            return Err(Error::config(
                "integrator",
                format!(
                    "{it:?} is implemented for dynamics = \"cahn-hilliard\" only, got dynamics = {:?}; \
                     use integrator = \"euler\"",
                    self.dynamics.name()
                ),
            ));
        }
        if self.laplacian != Stencil::Five {
            return Err(Error::config(
                "laplacian",
                format!(
                    "integrator = {it:?} needs laplacian = \"5pt\" (its transforms diagonalise the \
                     5-point stencil), got {:?}",
                    self.laplacian.name()
                ),
            ));
        }
        let (w, h) = self.box_dims();
        let x_wrap = self.subdomain_bc == SubdomainBc::Periodic || w == self.lx;
        let y_mirror = self.subdomain_bc != SubdomainBc::Dirichlet || h == self.l;
        if !(x_wrap && y_mirror) {
            return Err(Error::config(
                "subdomain_bc",
                format!(
                    "integrator = {it:?} needs subdomain_bc = \"periodic\" (or boxes spanning Lx, \
                     and L for \"dirichlet\"), got {:?} with boxes {w} x {h} in {} x {}",
                    self.subdomain_bc.name(),
                    self.lx,
                    self.l
                ),
            ));
        }
        Ok(())
    }
}

// ============================================================================ the schema
//
// One definition of every config key: its name, group, kind, default, range and one-line doc.
// The engine's [`Params`] fields are the entries with `engine: true`; the others (run control,
// outputs, initial placement) are used by the Python package only but are defined, checked and
// resolved here as well. The binding exports the table (`param_schema()`) and Python's `Config`
// is generated from it.

/// Where a key belongs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Group {
    /// The paper's model: channel, droplets, free energy, flow, dynamics.
    Physics,
    /// How the model is discretised and integrated.
    Numerics,
    /// Durations, sampling, initial placement, threads.
    RunControl,
    /// What is written and how often.
    Outputs,
}

impl Group {
    pub const ALL: &'static [Group] = &[
        Group::Physics,
        Group::Numerics,
        Group::RunControl,
        Group::Outputs,
    ];
    pub fn name(self) -> &'static str {
        match self {
            Group::Physics => "physics",
            Group::Numerics => "numerics",
            Group::RunControl => "run_control",
            Group::Outputs => "outputs",
        }
    }
}

/// The type of a key's value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    Int,
    Float,
    /// A string, one of the listed names.
    Choice(&'static [&'static str]),
    /// A list of (x, y) pairs of finite numbers.
    Pairs,
    /// A list of integers (each within the key's range).
    Ints,
}

impl Kind {
    pub fn name(self) -> &'static str {
        match self {
            Kind::Int => "int",
            Kind::Float => "float",
            Kind::Choice(_) => "str",
            Kind::Pairs => "pairs",
            Kind::Ints => "ints",
        }
    }
    /// What a value of this kind is, for "must be given (...)" messages.
    pub fn describe(self) -> &'static str {
        match self {
            Kind::Int => "an integer",
            Kind::Float => "a number",
            Kind::Choice(_) => "a string",
            Kind::Pairs => "a list of [x, y] pairs",
            Kind::Ints => "a list of integers",
        }
    }
}

/// A key's default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Default {
    Int(i64),
    Float(f64),
    Str(&'static str),
    /// An empty list.
    Empty,
    /// Optional; when not given, derived from the other keys by the rule described (see
    /// [`resolve`]).
    Derived(&'static str),
    /// Optional; when not given, the feature is off (described).
    Unset(&'static str),
}

impl Default {
    /// The value a missing key takes (`Value::None` for optional keys).
    pub fn value(self) -> Value {
        match self {
            Default::Int(v) => Value::Int(v),
            Default::Float(v) => Value::Float(v),
            Default::Str(s) => Value::Str(s.to_string()),
            Default::Empty => Value::Ints(Vec::new()),
            Default::Derived(_) | Default::Unset(_) => Value::None,
        }
    }
    pub fn optional(self) -> bool {
        matches!(self, Default::Derived(_) | Default::Unset(_))
    }
}

/// One end of a range: the bound and whether it is included.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bound {
    pub value: f64,
    pub inclusive: bool,
}

/// The allowed values of a number (or of every element of a list of integers).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    pub lo: Option<Bound>,
    pub hi: Option<Bound>,
    /// Said after the range in the error message, e.g. "(0 = all cores)"; may be empty.
    pub note: &'static str,
}

const fn incl(value: f64) -> Option<Bound> {
    Some(Bound {
        value,
        inclusive: true,
    })
}
const fn excl(value: f64) -> Option<Bound> {
    Some(Bound {
        value,
        inclusive: false,
    })
}
const ANY: Range = Range {
    lo: None,
    hi: None,
    note: "",
};
const POSITIVE: Range = Range {
    lo: excl(0.0),
    hi: None,
    note: "",
};
const NON_NEGATIVE: Range = Range {
    lo: incl(0.0),
    hi: None,
    note: "",
};
const SITES: Range = Range {
    lo: incl(1.0),
    hi: incl(65536.0),
    note: "",
};

/// A number as Python's `repr` writes it (`-2.0`, `1e-05`, `1e+20`, `nan`), so that messages
/// read the same whether they come from here or from Python.
pub fn py_float(v: f64) -> String {
    if v.is_nan() {
        return "nan".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf" } else { "-inf" }.into();
    }
    // Rust's Debug picks the shortest round-trip digits and switches to an exponent exactly
    // where Python does (below 1e-4 and from 1e16); only the exponent is written differently.
    let s = format!("{v:?}");
    match s.split_once('e') {
        Some((m, e)) => {
            let e: i32 = e.parse().unwrap_or(0);
            format!("{m}e{}{:02}", if e < 0 { '-' } else { '+' }, e.abs())
        }
        None => s,
    }
}

/// A string as Python's `repr` writes it (single quotes unless it holds one).
pub fn py_str(s: &str) -> String {
    if s.contains('\'') && !s.contains('"') {
        format!("\"{s}\"")
    } else {
        format!("'{}'", s.replace('\\', "\\\\").replace('\'', "\\'"))
    }
}

/// A range bound as written in messages: integers as integers, large powers of two as `2**k`.
fn bound_text(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e20 {
        let i = v as i128;
        if i >= 1 << 32 && (i as u128).is_power_of_two() {
            return format!("2**{}", i.trailing_zeros());
        }
        return format!("{i}");
    }
    format!("{v}")
}

impl Range {
    /// "in [1, 65536]", "finite and > 0", ">= 1": what the error message says is allowed.
    pub fn text(&self, kind: Kind) -> String {
        let finite = if kind == Kind::Float {
            "finite and "
        } else {
            ""
        };
        let mut s = match (self.lo, self.hi) {
            (Some(lo), Some(hi)) => format!(
                "in {}{}, {}{}",
                if lo.inclusive { '[' } else { '(' },
                bound_text(lo.value),
                bound_text(hi.value),
                if hi.inclusive { ']' } else { ')' }
            ),
            (Some(lo), None) => format!(
                "{finite}{} {}",
                if lo.inclusive { ">=" } else { ">" },
                bound_text(lo.value)
            ),
            (None, Some(hi)) => format!(
                "{finite}{} {}",
                if hi.inclusive { "<=" } else { "<" },
                bound_text(hi.value)
            ),
            (None, None) => "finite".to_string(),
        };
        if !self.note.is_empty() {
            s.push(' ');
            s.push_str(self.note);
        }
        s
    }

    pub fn contains(&self, v: f64) -> bool {
        if !v.is_finite() {
            return false;
        }
        let lo_ok = self.lo.is_none_or(|b| {
            if b.inclusive {
                v >= b.value
            } else {
                v > b.value
            }
        });
        let hi_ok = self.hi.is_none_or(|b| {
            if b.inclusive {
                v <= b.value
            } else {
                v < b.value
            }
        });
        lo_ok && hi_ok
    }

    /// The same test for an integer, exact for every i64 (the bounds of integer keys are
    /// whole numbers).
    pub fn contains_int(&self, v: i64) -> bool {
        let v = v as i128;
        let lo_ok = self.lo.is_none_or(|b| {
            let x = b.value as i128;
            if b.inclusive {
                v >= x
            } else {
                v > x
            }
        });
        let hi_ok = self.hi.is_none_or(|b| {
            let x = b.value as i128;
            if b.inclusive {
                v <= x
            } else {
                v < x
            }
        });
        lo_ok && hi_ok
    }
}

/// A config value.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// Not given (optional keys only).
    None,
    Int(i64),
    Float(f64),
    Str(String),
    Pairs(Vec<(f64, f64)>),
    Ints(Vec<i64>),
}

impl Value {
    /// The value as Python's `repr` would print it (for messages).
    pub fn py(&self) -> String {
        match self {
            Value::None => "None".into(),
            Value::Int(v) => v.to_string(),
            Value::Float(v) => py_float(*v),
            Value::Str(s) => py_str(s),
            Value::Pairs(p) => {
                let items: Vec<String> = p
                    .iter()
                    .map(|(x, y)| format!("({}, {})", py_float(*x), py_float(*y)))
                    .collect();
                format!("[{}]", items.join(", "))
            }
            Value::Ints(v) => {
                let items: Vec<String> = v.iter().map(|i| i.to_string()).collect();
                format!("[{}]", items.join(", "))
            }
        }
    }
    pub fn as_f64(&self) -> Option<f64> {
        match *self {
            Value::Float(v) => Some(v),
            Value::Int(v) => Some(v as f64),
            _ => None,
        }
    }
    pub fn as_i64(&self) -> Option<i64> {
        match *self {
            Value::Int(v) => Some(v),
            _ => None,
        }
    }
    pub fn as_str(&self) -> Option<&str> {
        match self {
            Value::Str(s) => Some(s),
            _ => None,
        }
    }
    pub fn is_none(&self) -> bool {
        matches!(self, Value::None)
    }
    /// Bitwise equality (0.0 and -0.0 differ, NaN equals itself): "the same run".
    pub fn same(&self, other: &Value) -> bool {
        match (self, other) {
            (Value::Float(a), Value::Float(b)) => a.to_bits() == b.to_bits(),
            (a, b) => a == b,
        }
    }
}

/// One config key.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamSpec {
    /// The config key (the paper's symbol where it has one).
    pub name: &'static str,
    pub group: Group,
    pub kind: Kind,
    pub default: Default,
    pub range: Range,
    /// One line: what the key is, with its unit.
    pub doc: &'static str,
    /// A field of [`Params`] (used by the engine); otherwise used by the Python package only.
    pub engine: bool,
}

impl ParamSpec {
    /// Check a value's kind and range; the message names the key and the allowed range, in
    /// one line. `Value::None` is allowed for optional keys only.
    pub fn check(&self, v: &Value) -> Result<()> {
        let err = |msg: String| Err(Error::config(self.name, msg));
        let range_err =
            |got: String| err(format!("must be {}, got {got}", self.range.text(self.kind)));
        match (self.kind, v) {
            (_, Value::None) if self.default.optional() => Ok(()),
            (_, Value::None) => err(format!("must be given ({})", self.kind.describe())),
            (Kind::Int, Value::Int(i)) => {
                if self.range.contains_int(*i) {
                    Ok(())
                } else {
                    range_err(i.to_string())
                }
            }
            (Kind::Float, Value::Float(x)) => {
                if self.range.contains(*x) {
                    Ok(())
                } else {
                    range_err(py_float(*x))
                }
            }
            (Kind::Float, Value::Int(i)) => self.check(&Value::Float(*i as f64)),
            (Kind::Choice(names), Value::Str(s)) => {
                if names.contains(&s.as_str()) {
                    Ok(())
                } else {
                    Err(choice_error(self.name, s, names))
                }
            }
            (Kind::Pairs, Value::Pairs(p)) => {
                if p.iter().all(|(x, y)| x.is_finite() && y.is_finite()) {
                    Ok(())
                } else {
                    err("coordinates must be finite".into())
                }
            }
            (Kind::Ints, Value::Ints(v)) => {
                match v.iter().find(|&&i| !self.range.contains_int(i)) {
                    None => Ok(()),
                    Some(i) => err(format!(
                        "each entry must be {}, got {i}",
                        self.range.text(Kind::Int)
                    )),
                }
            }
            (k, v) => err(format!("must be {}, got {}", k.describe(), v.py())),
        }
    }
}

/// Every config key, grouped (physics, numerics, run control, outputs). The order is the
/// order of Python's `Config` fields and of a written config file.
pub const SCHEMA: &[ParamSpec] = &[
    // ------------------------------------------------------------------ physics
    ParamSpec {
        name: "L",
        group: Group::Physics,
        kind: Kind::Int,
        default: Default::Int(128),
        range: SITES,
        doc: "channel width in lattice sites (rows, y); walls at y = 0 and y = L",
        engine: true,
    },
    ParamSpec {
        name: "Lx",
        group: Group::Physics,
        kind: Kind::Int,
        default: Default::Derived("L"),
        range: SITES,
        doc: "channel length in lattice sites (columns, x, periodic)",
        engine: true,
    },
    ParamSpec {
        name: "R",
        group: Group::Physics,
        kind: Kind::Float,
        default: Default::Float(8.0),
        range: Range {
            lo: excl(0.0),
            hi: incl(1e4),
            note: "",
        },
        doc: "droplet radius (lattice units)",
        engine: true,
    },
    ParamSpec {
        name: "xi",
        group: Group::Physics,
        kind: Kind::Float,
        default: Default::Float(2.0),
        range: Range {
            lo: excl(0.0),
            hi: incl(1e4),
            note: "",
        },
        doc: "interface width xi = sqrt(2 kappa / alpha) (lattice units)",
        engine: true,
    },
    ParamSpec {
        name: "eps",
        group: Group::Physics,
        kind: Kind::Float,
        default: Default::Float(0.05),
        range: POSITIVE,
        doc: "overlap repulsion strength epsilon",
        engine: true,
    },
    ParamSpec {
        name: "M",
        group: Group::Physics,
        kind: Kind::Float,
        default: Default::Float(0.1),
        range: POSITIVE,
        doc: "mobility",
        engine: true,
    },
    ParamSpec {
        name: "d",
        group: Group::Physics,
        kind: Kind::Float,
        default: Default::Float(0.5),
        range: POSITIVE,
        doc: "deformability d = eps / alpha",
        engine: true,
    },
    ParamSpec {
        name: "Pe",
        group: Group::Physics,
        kind: Kind::Float,
        default: Default::Float(2.0),
        range: NON_NEGATIVE,
        doc: "Peclet number: vmax = Pe M eps / L",
        engine: true,
    },
    ParamSpec {
        name: "packing_fraction",
        group: Group::Physics,
        kind: Kind::Float,
        default: Default::Float(0.67),
        range: Range {
            lo: excl(0.0),
            hi: excl(0.91),
            note: "(hexagonal close packing of discs)",
        },
        doc: "area fraction of the droplets (sets their number unless centers are given)",
        engine: false,
    },
    ParamSpec {
        name: "dynamics",
        group: Group::Physics,
        kind: Kind::Choice(Dynamics::NAMES),
        default: Default::Str("cahn-hilliard"),
        range: ANY,
        doc: "reading of the paper's dynamics (docs/model.md)",
        engine: true,
    },
    ParamSpec {
        name: "area_constraint",
        group: Group::Physics,
        kind: Kind::Choice(AreaConstraint::NAMES),
        default: Default::Str("penalty"),
        range: ANY,
        doc: "area control under Allen-Cahn (ignored under Cahn-Hilliard)",
        engine: true,
    },
    ParamSpec {
        name: "mu_area",
        group: Group::Physics,
        kind: Kind::Float,
        default: Default::Derived("2000 alpha (holds an isolated droplet's area within ~1%)"),
        range: NON_NEGATIVE,
        doc: "strength of the Allen-Cahn area penalty",
        engine: true,
    },
    // ------------------------------------------------------------------ numerics
    ParamSpec {
        name: "numerics",
        group: Group::Numerics,
        kind: Kind::Choice(Numerics::NAMES),
        default: Default::Str("paper"),
        range: ANY,
        doc: "defaults of dt and laplacian: the paper's, or the measured-fast set (docs/performance.md)",
        engine: false,
    },
    ParamSpec {
        name: "dt",
        group: Group::Numerics,
        kind: Kind::Float,
        default: Default::Derived(
            "Table S1 where d is tabulated and stable, else the largest stable power of two; \
             numerics = fast: the largest 1/n or whole number <= 0.9 of the explicit bound",
        ),
        range: POSITIVE,
        doc: "time step (1/n or a whole number of time units)",
        engine: true,
    },
    ParamSpec {
        name: "L_sub",
        group: Group::Numerics,
        kind: Kind::Int,
        default: Default::Derived("auto_l_sub(R, xi, Pe d): 32 for the default scene"),
        range: SITES,
        doc: "side of every droplet's co-moving subdomain (sites)",
        engine: true,
    },
    ParamSpec {
        name: "subdomain_bc",
        group: Group::Numerics,
        kind: Kind::Choice(SubdomainBc::NAMES),
        default: Default::Str("periodic"),
        range: ANY,
        doc: "boundary condition at subdomain edges that are not walls",
        engine: true,
    },
    ParamSpec {
        name: "laplacian",
        group: Group::Numerics,
        kind: Kind::Choice(Stencil::NAMES),
        default: Default::Derived("5pt; 9pt under numerics = fast with integrator = euler"),
        range: ANY,
        doc: "Laplacian stencil",
        engine: true,
    },
    ParamSpec {
        name: "advection",
        group: Group::Numerics,
        kind: Kind::Choice(Advection::NAMES),
        default: Default::Str("central2"),
        range: ANY,
        doc: "discretisation of the advection term",
        engine: true,
    },
    ParamSpec {
        name: "integrator",
        group: Group::Numerics,
        kind: Kind::Choice(Integrator::NAMES),
        default: Default::Str("euler"),
        range: ANY,
        doc: "time integrator",
        engine: true,
    },
    ParamSpec {
        name: "flow",
        group: Group::Physics,
        kind: Kind::Choice(FlowModel::NAMES),
        default: Default::Str("imposed"),
        range: ANY,
        doc: "fluid velocity: the paper's imposed Poiseuille flow, or Stokes flow solved from the droplets' forces",
        engine: true,
    },
    ParamSpec {
        name: "eta",
        group: Group::Physics,
        kind: Kind::Float,
        default: Default::Float(680.0),
        range: Range {
            lo: excl(0.0),
            hi: incl(1e12),
            note: "",
        },
        doc: "fluid viscosity of flow = \"stokes\" (default: Ca = 0.1 Pe d at L = 128, docs/model.md)",
        engine: true,
    },
    ParamSpec {
        name: "friction",
        group: Group::Physics,
        kind: Kind::Float,
        default: Default::Float(0.0),
        range: Range {
            lo: incl(0.0),
            hi: incl(1e12),
            note: "",
        },
        doc: "Brinkman (Hele-Shaw) friction of flow = \"stokes\"",
        engine: true,
    },
    ParamSpec {
        name: "flow_every",
        group: Group::Numerics,
        kind: Kind::Int,
        default: Default::Derived("auto_flow_every(eta) = clamp(floor(eta / 50), 1, 16): 13 at the default eta"),
        range: Range {
            lo: incl(1.0),
            hi: incl(1e6),
            note: "(steps)",
        },
        doc: "solve the Stokes flow every this many steps (1: every step, the exact coupling)",
        engine: true,
    },
    ParamSpec {
        name: "mean_force",
        group: Group::Physics,
        kind: Kind::Choice(MeanForce::NAMES),
        default: Default::Str("auto"),
        range: ANY,
        doc: "the droplets' net force under flow = \"stokes\": removed as a lattice error (remove), kept for the walls and obstacles to take (keep), or auto: kept with frozen droplets, removed without",
        engine: true,
    },
    ParamSpec {
        name: "target_error",
        group: Group::Numerics,
        kind: Kind::Float,
        default: Default::Unset("dt is given or defaulted"),
        range: Range {
            lo: excl(0.0),
            hi: incl(0.5),
            note: "(relative error of <V_par>)",
        },
        doc: "instead of dt: choose dt on the relaxed scene to meet this error of <V_par>",
        engine: false,
    },
    // ------------------------------------------------------------------ run control
    ParamSpec {
        name: "t_relax",
        group: Group::RunControl,
        kind: Kind::Float,
        default: Default::Float(1e4),
        range: NON_NEGATIVE,
        doc: "relaxation at Pe = 0 before the flow starts (time units)",
        engine: false,
    },
    ParamSpec {
        name: "t_sim",
        group: Group::RunControl,
        kind: Kind::Float,
        default: Default::Float(1e5),
        range: NON_NEGATIVE,
        doc: "duration with the flow on (time units, a multiple of sample_every)",
        engine: false,
    },
    ParamSpec {
        name: "sample_every",
        group: Group::RunControl,
        kind: Kind::Int,
        default: Default::Int(100),
        range: Range {
            lo: incl(1.0),
            hi: None,
            note: "(time units)",
        },
        doc: "trajectory sample interval (time units)",
        engine: false,
    },
    ParamSpec {
        name: "seed",
        group: Group::RunControl,
        kind: Kind::Int,
        default: Default::Int(0),
        range: Range {
            lo: incl(0.0),
            hi: excl(9223372036854775808.0),
            note: "",
        },
        doc: "seed of the random placement",
        engine: false,
    },
    ParamSpec {
        name: "centers",
        group: Group::RunControl,
        kind: Kind::Pairs,
        default: Default::Unset("random placement from seed and packing_fraction"),
        range: ANY,
        doc: "initial droplet centres [[x, y], ...] (sites)",
        engine: false,
    },
    ParamSpec {
        name: "frozen",
        group: Group::RunControl,
        kind: Kind::Ints,
        default: Default::Empty,
        range: NON_NEGATIVE,
        doc: "indices of droplets whose fields are held fixed",
        engine: false,
    },
    ParamSpec {
        name: "threads",
        group: Group::RunControl,
        kind: Kind::Int,
        default: Default::Int(0),
        range: Range {
            lo: incl(0.0),
            hi: incl(1024.0),
            note: "(0 = all cores)",
        },
        doc: "worker threads (results do not depend on it)",
        engine: false,
    },
    ParamSpec {
        name: "check_every",
        group: Group::RunControl,
        kind: Kind::Int,
        default: Default::Int(1),
        range: Range {
            lo: incl(1.0),
            hi: incl(1e6),
            note: "(time units)",
        },
        doc: "interval of the health checks and the recentring (time units)",
        engine: false,
    },
    // ------------------------------------------------------------------ outputs
    ParamSpec {
        name: "overlap_every",
        group: Group::Outputs,
        kind: Kind::Int,
        default: Default::Derived("10 sample_every"),
        range: NON_NEGATIVE,
        doc: "overlap profiles every this many time units (0 = off)",
        engine: false,
    },
    ParamSpec {
        name: "overlap_dy",
        group: Group::Outputs,
        kind: Kind::Int,
        default: Default::Int(2),
        range: SITES,
        doc: "row band of the overlap profiles (sites, at most L)",
        engine: false,
    },
    ParamSpec {
        name: "snapshot_every",
        group: Group::Outputs,
        kind: Kind::Int,
        default: Default::Derived("10 sample_every"),
        range: NON_NEGATIVE,
        doc: "field snapshots every this many time units (0 = off)",
        engine: false,
    },
    ParamSpec {
        name: "flush_every",
        group: Group::Outputs,
        kind: Kind::Int,
        default: Default::Int(100),
        range: Range {
            lo: incl(1.0),
            hi: None,
            note: "(samples)",
        },
        doc: "samples per written Parquet part",
        engine: false,
    },
    ParamSpec {
        name: "checkpoint_every",
        group: Group::Outputs,
        kind: Kind::Int,
        default: Default::Int(0),
        range: NON_NEGATIVE,
        doc: "checkpoint interval (time units, 0 = off)",
        engine: false,
    },
];

/// The schema entry of a key. Panics on an unknown key: only for names known at compile time
/// (use [`find_spec`] for user input).
pub fn spec(name: &str) -> &'static ParamSpec {
    find_spec(name).unwrap_or_else(|| panic!("no schema entry for {name:?}"))
}

/// The schema entry of a key, if there is one.
pub fn find_spec(name: &str) -> Option<&'static ParamSpec> {
    SCHEMA.iter().find(|s| s.name == name)
}

/// Number of [`Params`] fields.
pub const N_ENGINE_FIELDS: usize = 22;

impl Params {
    /// Every field by its config key, in schema order. Destructures `self` without `..`, so a
    /// new field does not compile until it is listed here (and then in the schema, which the
    /// tests check).
    pub fn fields(&self) -> [(&'static str, Value); N_ENGINE_FIELDS] {
        let Params {
            l,
            lx,
            r,
            xi,
            eps,
            m,
            d,
            pe,
            dt,
            l_sub,
            dynamics,
            area_constraint,
            mu_area,
            subdomain_bc,
            laplacian,
            advection,
            integrator,
            flow,
            eta,
            friction,
            flow_every,
            mean_force,
        } = self;
        let int = |v: usize| Value::Int(v as i64);
        let s = |v: &str| Value::Str(v.to_string());
        [
            ("L", int(*l)),
            ("Lx", int(*lx)),
            ("R", Value::Float(*r)),
            ("xi", Value::Float(*xi)),
            ("eps", Value::Float(*eps)),
            ("M", Value::Float(*m)),
            ("d", Value::Float(*d)),
            ("Pe", Value::Float(*pe)),
            ("dynamics", s(dynamics.name())),
            ("area_constraint", s(area_constraint.name())),
            ("mu_area", Value::Float(*mu_area)),
            ("dt", Value::Float(*dt)),
            ("L_sub", int(*l_sub)),
            ("subdomain_bc", s(subdomain_bc.name())),
            ("laplacian", s(laplacian.name())),
            ("advection", s(advection.name())),
            ("integrator", s(integrator.name())),
            ("flow", s(flow.name())),
            ("eta", Value::Float(*eta)),
            ("friction", Value::Float(*friction)),
            ("flow_every", int(*flow_every)),
            ("mean_force", s(mean_force.name())),
        ]
    }

    /// Build from values looked up by config key; a missing key takes its schema default
    /// (keys with a derived default must be given). Kinds are checked, ranges are not (that is
    /// [`Params::validate`]).
    pub fn from_values(get: &dyn Fn(&str) -> Option<Value>) -> Result<Params> {
        let val = |name: &str| -> Result<Value> {
            let sp = spec(name);
            let v = get(name).unwrap_or_else(|| sp.default.value());
            if v.is_none() {
                return Err(Error::config(
                    name,
                    format!("must be given ({})", sp.kind.describe()),
                ));
            }
            Ok(v)
        };
        let kind_err = |name: &str, v: &Value| {
            Error::config(
                name,
                format!("must be {}, got {}", spec(name).kind.describe(), v.py()),
            )
        };
        let uint = |name: &str| -> Result<usize> {
            let v = val(name)?;
            match v.as_i64() {
                Some(i) if i >= 0 => Ok(i as usize),
                Some(i) => Err(Error::config(
                    name,
                    format!("must be {}, got {i}", spec(name).range.text(Kind::Int)),
                )),
                None => Err(kind_err(name, &v)),
            }
        };
        let float = |name: &str| -> Result<f64> {
            let v = val(name)?;
            v.as_f64().ok_or_else(|| kind_err(name, &v))
        };
        let text = |name: &str| -> Result<String> {
            let v = val(name)?;
            v.as_str()
                .map(str::to_string)
                .ok_or_else(|| kind_err(name, &v))
        };
        Ok(Params {
            l: uint("L")?,
            lx: uint("Lx")?,
            r: float("R")?,
            xi: float("xi")?,
            eps: float("eps")?,
            m: float("M")?,
            d: float("d")?,
            pe: float("Pe")?,
            dt: float("dt")?,
            l_sub: uint("L_sub")?,
            dynamics: Dynamics::parse(&text("dynamics")?)?,
            area_constraint: AreaConstraint::parse(&text("area_constraint")?)?,
            mu_area: float("mu_area")?,
            subdomain_bc: SubdomainBc::parse(&text("subdomain_bc")?)?,
            laplacian: Stencil::parse(&text("laplacian")?)?,
            advection: Advection::parse(&text("advection")?)?,
            integrator: Integrator::parse(&text("integrator")?)?,
            flow: FlowModel::parse(&text("flow")?)?,
            eta: float("eta")?,
            friction: float("friction")?,
            flow_every: uint("flow_every")?,
            mean_force: MeanForce::parse(&text("mean_force")?)?,
        })
    }
}

// Measured deformation of droplets in the dense scene (benchmarks/deformation.py; L = 128,
// packing 0.67, R = 8, xi = 2, boxes of 48, one seed; results/deformation*.csv): the largest
// half-width of the phi >= phi0/4 region about a droplet's centroid, minus its relaxed value,
// divided by R, at Pe*d = 0.4, 1.6 (2000 time units of flow), 6.4, 12.8 (25000 units), the
// maximum over d = 0.1, 0.5, 1.0.
const PED: [f64; 4] = [0.4, 1.6, 6.4, 12.8];
const GROWTH: [f64; 4] = [0.09, 0.09, 0.38, 0.42];

/// Relative growth of a droplet's half-width in shear at Pe*d (measured table, linear in
/// log2(Pe*d) between its points, extended beyond 12.8 with the slope of the last doubling).
pub fn deformation_growth(ped: f64) -> f64 {
    if ped <= PED[0] {
        return GROWTH[0];
    }
    let lx = PED.map(f64::log2);
    let x = ped.log2();
    for k in 0..PED.len() - 1 {
        if x <= lx[k + 1] {
            let f = (x - lx[k]) / (lx[k + 1] - lx[k]);
            return GROWTH[k] + f * (GROWTH[k + 1] - GROWTH[k]);
        }
    }
    let slope = (GROWTH[3] - GROWTH[2]) / (lx[3] - lx[2]);
    GROWTH[3] + slope * (x - lx[3])
}

/// The default `flow_every`: the flow between solves lags the droplets by up to
/// (flow_every - 1) steps, an error that scales like (flow_every - 1) / eta (the droplets' own
/// flow is sigma / eta), so the rule keeps that ratio near 1/50. Measured
/// (benchmarks/flow_every_error.py, docs/hydrodynamics.md): at eta = 680 on the dense default
/// scene the error in <V_par> grows linearly, 1.3e-5 of itself at flow_every = 8 and 5e-5 at
/// 32 (13, the default there: about 2e-5); at eta = 3.4-6.8 near a wall 8 would move a capillary
/// drift by 1-2 %, hence 1 below eta = 100. The cap 16 keeps the flow part <= 0.5 of the phase
/// field at L = 512 on 2 threads (its solve is serial).
pub fn auto_flow_every(eta: f64) -> usize {
    ((eta / 50.0).floor() as usize).clamp(1, 16)
}

/// Default subdomain side: the larger of (a) the droplet diameter plus a margin of 4 xi on
/// each side for the interface tail (2R + 8 xi: 32 for R = 8, xi = 2), and (b) twice the
/// sheared half-width R + xi + R g(Pe*d) (g = [`deformation_growth`]) plus 4 sites on each
/// side for the recentring offset (up to 2 sites) and excursions beyond the measured maximum;
/// rounded up to an even number. For R = 8, xi = 2: 32 up to Pe*d of about 4, 34-36 above
/// (a 32-site box let a droplet escape at Pe*d = 12.8, d = 0.1).
/// g(Pe*d) was measured at L = 128; the wall shear rate is 4 Pe V / L, so at another L the
/// same Pe*d shears harder or softer (not read here: docs/performance.md, issue 12 "Open").
pub fn auto_l_sub(r: f64, xi: f64, ped: f64) -> usize {
    let tail = 2.0 * r + 8.0 * xi;
    let sheared = 2.0 * (r + xi + r * deformation_growth(ped)) + 8.0;
    let n = (tail.max(sheared) - 1e-9).ceil().clamp(0.0, 1e15) as usize;
    n + n % 2
}

/// A checked configuration: every key's value as given (normalised: lists of frozen indices
/// sorted and deduplicated), the same with the derived defaults filled in, the engine's
/// parameters and the droplet count.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    /// Every schema key, in schema order, as given (`Value::None` where not given).
    pub values: Vec<(&'static str, Value)>,
    /// The same with `Default::Derived` keys resolved (`Value::None` only for unset ones).
    pub resolved: Vec<(&'static str, Value)>,
    pub params: Params,
    pub n_droplets: usize,
}

impl Resolved {
    pub fn get(&self, name: &str) -> &Value {
        &self.resolved[SCHEMA
            .iter()
            .position(|s| s.name == name)
            .expect("schema key")]
        .1
    }
}

/// Check a whole configuration and resolve its derived defaults: each key's kind and range
/// (from the schema), then the checks between keys, then the engine's own ([`Params::validate`]).
/// `items` may omit keys (they take their defaults); an unknown key is an error.
pub fn resolve(items: &[(String, Value)]) -> Result<Resolved> {
    for (k, _) in items {
        if find_spec(k).is_none() {
            return Err(Error::config(k, "unknown config key"));
        }
    }
    let mut values: Vec<(&'static str, Value)> = Vec::with_capacity(SCHEMA.len());
    for sp in SCHEMA {
        let v = items
            .iter()
            .rev()
            .find(|(k, _)| k == sp.name)
            .map(|(_, v)| v.clone())
            .unwrap_or_else(|| sp.default.value());
        let v = match (sp.kind, v) {
            (Kind::Float, Value::Int(i)) => Value::Float(i as f64),
            (Kind::Ints, Value::Ints(mut v)) => {
                v.sort_unstable();
                v.dedup();
                Value::Ints(v)
            }
            (_, v) => v,
        };
        sp.check(&v)?;
        values.push((sp.name, v));
    }
    let at =
        |name: &str| -> &Value { &values[SCHEMA.iter().position(|s| s.name == name).unwrap()].1 };
    let int = |name: &str| at(name).as_i64().unwrap_or(0);
    let float = |name: &str| at(name).as_f64().unwrap_or(0.0);

    // ---- between keys
    let l = int("L");
    let sample_every = int("sample_every");
    let t_sim = float("t_sim");
    if (t_sim / sample_every as f64).fract() != 0.0 {
        return Err(Error::config(
            "t_sim",
            format!(
                "must be >= 0 and a multiple of sample_every = {sample_every}, got {}",
                py_float(t_sim)
            ),
        ));
    }
    let every_default = 10 * sample_every;
    for key in ["overlap_every", "snapshot_every", "checkpoint_every"] {
        let v = at(key).as_i64().unwrap_or(every_default);
        if v > 0 && v % sample_every != 0 {
            return Err(Error::config(
                key,
                format!(
                    "must be 0 (off) or a positive multiple of sample_every = {sample_every}, got {v}"
                ),
            ));
        }
    }
    let overlap_dy = int("overlap_dy");
    if overlap_dy > l {
        return Err(Error::config(
            "overlap_dy",
            format!("must be in [1, L = {l}], got {overlap_dy}"),
        ));
    }
    if let Some(te) = at("target_error").as_f64() {
        if let Some(dt) = at("dt").as_f64() {
            return Err(Error::config(
                "target_error",
                format!(
                    "give dt or target_error, not both (dt = {}, target_error = {})",
                    py_float(dt),
                    py_float(te)
                ),
            ));
        }
        if float("Pe") <= 0.0 {
            return Err(Error::config(
                "target_error",
                "bounds the relative error of <V_par> and needs Pe > 0; give dt instead",
            ));
        }
    }
    let centers = match at("centers") {
        Value::Pairs(p) => Some(p.clone()),
        _ => None,
    };
    if let Some(c) = &centers {
        if c.is_empty() {
            return Err(Error::config(
                "centers",
                "must not be empty (omit it for random placement)",
            ));
        }
        if let Some((i, (_, y))) = c
            .iter()
            .enumerate()
            .find(|(_, (_, y))| !(0.0..=l as f64).contains(y))
        {
            return Err(Error::config(
                "centers",
                format!(
                    "centre {i} has y = {}, must be in [0, L = {l}]",
                    py_float(*y)
                ),
            ));
        }
    }

    // ---- derived defaults
    let (r, xi, eps, m, d, pe) = (
        float("R"),
        float("xi"),
        float("eps"),
        float("M"),
        float("d"),
        float("Pe"),
    );
    let dynamics = Dynamics::parse(at("dynamics").as_str().unwrap_or(""))?;
    let numerics = Numerics::parse(at("numerics").as_str().unwrap_or(""))?;
    let euler = Integrator::parse(at("integrator").as_str().unwrap_or(""))? == Integrator::Euler;
    let fast = numerics == Numerics::Fast && euler;
    let laplacian = match at("laplacian").as_str() {
        Some(s) => Stencil::parse(s)?,
        None if fast => Stencil::Nine,
        None => Stencil::Five,
    };
    let mut resolved = values.clone();
    for (name, v) in resolved.iter_mut() {
        if !v.is_none() {
            continue;
        }
        *v = match *name {
            "Lx" => Value::Int(l),
            "dt" if fast => Value::Float(fast_dt(
                scene_bound(d, dynamics, eps, xi, m, laplacian.lam_max()),
                &[sample_every as f64, float("t_relax")],
            )),
            "dt" => Value::Float(default_dt(d, dynamics, eps, xi, m, laplacian.lam_max())),
            "laplacian" => Value::Str(laplacian.name().into()),
            "L_sub" => Value::Int(auto_l_sub(r, xi, pe * d) as i64),
            "flow_every" => Value::Int(auto_flow_every(float("eta")) as i64),
            "mu_area" => Value::Float(2000.0 * (eps / d)),
            "overlap_every" | "snapshot_every" => Value::Int(every_default),
            _ => Value::None,
        };
    }
    let lookup = |name: &str| {
        resolved
            .iter()
            .find(|(k, _)| *k == name)
            .map(|(_, v)| v.clone())
    };
    let params = Params::from_values(&lookup)?;
    if params.dt > 1.0 {
        // whole steps only: above 1 a step that does not divide them would move the samples
        // (or shorten the relaxation) without saying so
        let t_relax = float("t_relax");
        for (key, t, shown) in [
            (
                "sample_every",
                sample_every as f64,
                sample_every.to_string(),
            ),
            ("t_relax", t_relax, py_float(t_relax)),
        ] {
            // (only what the run does: no samples when t_sim = 0)
            if (t / params.dt).fract() != 0.0 && (key == "t_relax" || t_sim > 0.0) {
                return Err(Error::config(
                    "dt",
                    format!(
                        "above 1 it must divide {key} = {shown} (whole steps between samples and \
                         in the relaxation), got {}",
                        py_float(params.dt)
                    ),
                ));
            }
        }
    }
    let n_droplets = match &centers {
        Some(c) => c.len(),
        None => crate::sim::n_for_packing(&params, float("packing_fraction")),
    };
    if let Value::Ints(fr) = at("frozen") {
        if let Some(&last) = fr.last() {
            if last as u64 >= n_droplets as u64 {
                return Err(Error::config(
                    "frozen",
                    format!("index {last} out of range 0..{}", n_droplets as i64 - 1),
                ));
            }
        }
    }
    params.validate()?;
    Ok(Resolved {
        values,
        resolved,
        params,
        n_droplets,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn items(kv: &[(&str, Value)]) -> Vec<(String, Value)> {
        kv.iter().map(|(k, v)| (k.to_string(), v.clone())).collect()
    }

    #[test]
    fn every_params_field_is_in_the_schema_exactly_once() {
        let p = Params::table_s1(128);
        let names: Vec<&str> = p.fields().iter().map(|(k, _)| *k).collect();
        let engine: Vec<&str> = SCHEMA.iter().filter(|s| s.engine).map(|s| s.name).collect();
        assert_eq!(
            names, engine,
            "Params::fields and the schema's engine keys, in order"
        );
        for s in SCHEMA {
            assert_eq!(
                SCHEMA.iter().filter(|t| t.name == s.name).count(),
                1,
                "{}",
                s.name
            );
            assert!(!s.doc.is_empty() && !s.doc.contains('\n'), "{}", s.name);
        }
        // and back: from_values(fields) is the identity
        let f = p.fields();
        let q = Params::from_values(&|k| f.iter().find(|(n, _)| *n == k).map(|(_, v)| v.clone()))
            .unwrap();
        assert_eq!(p, q);
    }

    #[test]
    fn defaults_are_valid_and_the_default_scene_is_table_s1() {
        for s in SCHEMA {
            s.check(&s.default.value()).unwrap();
        }
        let r = resolve(&[]).unwrap();
        assert_eq!(r.params, Params::table_s1(128).with_mu_area(2000.0 * 0.1));
        assert_eq!(r.get("Lx"), &Value::Int(128));
        assert_eq!(r.get("dt"), &Value::Float(0.5));
        assert_eq!(r.get("L_sub"), &Value::Int(32));
        assert_eq!(r.get("flow_every"), &Value::Int(13));
        assert_eq!(r.get("overlap_every"), &Value::Int(1000));
        assert_eq!(r.get("target_error"), &Value::None);
        assert_eq!(r.n_droplets, 55);
        // the choices are the enums' names
        assert_eq!(spec("integrator").kind, Kind::Choice(Integrator::NAMES));
        for (i, n) in Integrator::NAMES.iter().enumerate() {
            assert_eq!(Integrator::parse(n).unwrap(), Integrator::ALL[i]);
            assert_eq!(Integrator::ALL[i].name(), *n);
        }
    }

    #[test]
    fn numerics_fast_sets_the_9pt_stencil_at_0p9_of_its_bound_and_keys_override_it() {
        let get = |kv: &[(&str, Value)]| resolve(&items(kv)).unwrap();
        let s = |t: &str| Value::Str(t.into());
        // the paper's numerics: unchanged (Table S1's dt, 5pt)
        for (d, dt) in [
            (0.05, 0.125),
            (0.1, 0.25),
            (0.5, 0.5),
            (1.0, 1.0),
            (3.0, 1.0),
        ] {
            let r = get(&[("d", Value::Float(d))]);
            assert_eq!(r.get("laplacian"), &s("5pt"), "d = {d}");
            assert_eq!(r.params.dt, dt, "d = {d}");
        }
        // fast: the bounds 2 / (M lam (2 alpha + 8 eps + kappa lam)) with lam = 16/3 are 0.287,
        // 0.557, 2.25, 3.63, 5.23, 6.14 at these d; 0.9 of them rounded down to 1/n or whole
        // (at d = 1, 3 fits but does not divide the default sample_every = 100: 2)
        for (d, dt) in [
            (0.05, 0.25),
            (0.1, 0.5),
            (0.5, 2.0),
            (1.0, 2.0),
            (2.0, 4.0),
            (3.0, 5.0),
        ] {
            let r = get(&[("d", Value::Float(d)), ("numerics", s("fast"))]);
            assert_eq!(r.params.laplacian, Stencil::Nine, "d = {d}");
            assert_eq!(r.params.dt, dt, "d = {d}");
            let b = r.params.dt_bound();
            assert!(dt <= 0.9 * b, "d = {d}: {dt} vs bound {b}");
            // the next legal step is above 0.9 of the bound
            let next = if dt >= 1.0 {
                dt + 1.0
            } else {
                1.0 / (1.0 / dt - 1.0)
            };
            assert!(
                d == 1.0 || next > 0.9 * b,
                "d = {d}: {next} would also fit under {b}"
            );
        }
        // an explicit key overrides the set: the stencil (dt follows its bound), or dt itself
        let r = get(&[("numerics", s("fast")), ("laplacian", s("5pt"))]);
        assert_eq!((r.params.laplacian, r.params.dt), (Stencil::Five, 1.0));
        let r = get(&[("numerics", s("fast")), ("dt", Value::Float(0.25))]);
        assert_eq!((r.params.laplacian, r.params.dt), (Stencil::Nine, 0.25));
        // other integrators keep the paper's defaults (imex needs 5pt)
        let r = get(&[("numerics", s("fast")), ("integrator", s("imex"))]);
        assert_eq!((r.params.laplacian, r.params.dt), (Stencil::Five, 0.5));
        // not an engine key: the same Params as giving both keys by hand
        let a = get(&[("numerics", s("fast"))]).params;
        let b = get(&[("laplacian", s("9pt")), ("dt", Value::Float(2.0))]).params;
        assert_eq!(a, b);
        let e = resolve(&items(&[("numerics", s("quick"))])).unwrap_err();
        assert_eq!(
            e.to_string(),
            "numerics: got 'quick', allowed: \"paper\", \"fast\""
        );
    }

    #[test]
    fn fast_dt_is_the_largest_legal_step_under_0p9_of_the_bound() {
        assert_eq!(fast_dt(6.14, &[]), 5.0);
        assert_eq!(fast_dt(1.2, &[]), 1.0);
        assert_eq!(fast_dt(1.0, &[]), 0.5);
        assert_eq!(fast_dt(0.5 / 0.9, &[]), 0.5);
        assert_eq!(fast_dt(0.287, &[]), 0.25);
        assert_eq!(fast_dt(0.136, &[]), 1.0 / 9.0);
        assert_eq!(fast_dt(1e-3, &[]), 1.0 / 1112.0);
        // above 1, a divisor of the sample interval and the relaxation
        assert_eq!(fast_dt(3.63, &[100.0, 10000.0]), 2.0);
        assert_eq!(fast_dt(3.63, &[30.0, 0.0]), 3.0);
        assert_eq!(fast_dt(6.14, &[100.0, 10000.0]), 5.0);
        assert_eq!(fast_dt(6.14, &[7.0]), 1.0);
        assert_eq!(fast_dt(0.287, &[7.0]), 0.25);
    }

    #[test]
    fn a_step_above_1_must_divide_the_sample_interval_and_the_relaxation() {
        let s = |t: &str| Value::Str(t.into());
        let r = resolve(&items(&[
            ("d", Value::Float(1.0)),
            ("numerics", s("fast")),
            ("sample_every", Value::Int(100)),
        ]))
        .unwrap();
        assert_eq!(r.params.dt, 2.0, "3 does not divide 100");
        let r = resolve(&items(&[
            ("d", Value::Float(1.0)),
            ("numerics", s("fast")),
            ("sample_every", Value::Int(30)),
            ("t_relax", Value::Float(300.0)),
            ("t_sim", Value::Float(300.0)),
        ]))
        .unwrap();
        assert_eq!(r.params.dt, 3.0);
        let e = resolve(&items(&[
            ("d", Value::Float(3.0)),
            ("dt", Value::Float(3.0)),
            ("sample_every", Value::Int(100)),
        ]))
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "dt: above 1 it must divide sample_every = 100 (whole steps between samples and \
             in the relaxation), got 3.0"
        );
        let e = resolve(&items(&[
            ("d", Value::Float(3.0)),
            ("dt", Value::Float(2.0)),
            ("t_relax", Value::Float(5.0)),
        ]))
        .unwrap_err();
        assert!(e.to_string().contains("divide t_relax = 5.0"), "{e}");
        // a config that never samples (t_sim = 0: the tests' own stepping) is not held to it
        let r = resolve(&items(&[
            ("d", Value::Float(3.0)),
            ("dt", Value::Float(2.0)),
            ("sample_every", Value::Int(1)),
            ("t_sim", Value::Float(0.0)),
            ("t_relax", Value::Float(0.0)),
        ]));
        assert!(r.is_ok(), "{r:?}");
    }

    #[test]
    fn range_errors_name_the_key_and_the_range() {
        let cases: &[(&str, Value, &str)] = &[
            (
                "xi",
                Value::Float(-2.0),
                "xi: must be in (0, 10000], got -2.0",
            ),
            (
                "d",
                Value::Float(f64::NAN),
                "d: must be finite and > 0, got nan",
            ),
            (
                "Pe",
                Value::Float(-1.0),
                "Pe: must be finite and >= 0, got -1.0",
            ),
            ("L", Value::Int(0), "L: must be in [1, 65536], got 0"),
            (
                "packing_fraction",
                Value::Float(0.95),
                "packing_fraction: must be in (0, 0.91) (hexagonal close packing of discs)",
            ),
            (
                "seed",
                Value::Int(-1),
                "seed: must be in [0, 2**63), got -1",
            ),
            (
                "threads",
                Value::Int(2000),
                "threads: must be in [0, 1024] (0 = all cores)",
            ),
            (
                "dynamics",
                Value::Str("ch".into()),
                "dynamics: got 'ch', allowed: \"cahn-hilliard\"",
            ),
            (
                "L",
                Value::Str("128".into()),
                "L: must be an integer, got '128'",
            ),
            (
                "frozen",
                Value::Ints(vec![-1]),
                "frozen: each entry must be >= 0, got -1",
            ),
            (
                "t_sim",
                Value::Float(105.0),
                "t_sim: must be >= 0 and a multiple of sample_every",
            ),
            (
                "frozen",
                Value::Ints(vec![400]),
                "frozen: index 400 out of range 0..54",
            ),
            ("L_sub", Value::Int(12), "L_sub: must be >= 2R + 4xi = 24"),
            (
                "dt",
                Value::Float(2.0),
                "dt: 2 exceeds the explicit stability bound",
            ),
            ("bogus", Value::Int(1), "bogus: unknown config key"),
        ];
        for (k, v, needle) in cases {
            let e = resolve(&items(&[(k, v.clone())])).unwrap_err();
            let msg = e.to_string();
            assert!(msg.contains(needle), "{k}: {msg}");
            assert!(!msg.contains('\n'));
            assert_eq!(e, Error::config(k, msg.split_once(": ").unwrap().1), "{k}");
        }
        let e = resolve(&items(&[
            ("target_error", Value::Float(1e-3)),
            ("dt", Value::Float(0.5)),
        ]))
        .unwrap_err();
        assert!(
            e.to_string()
                .starts_with("target_error: give dt or target_error"),
            "{e}"
        );
        // the engine's own check uses the same table
        let mut p = Params::table_s1(128);
        p.r = -1.0;
        assert!(p
            .validate()
            .unwrap_err()
            .to_string()
            .starts_with("R: must be in (0, 10000]"));
    }

    #[test]
    fn python_style_numbers() {
        assert_eq!(py_float(-2.0), "-2.0");
        assert_eq!(py_float(1e-5), "1e-05");
        assert_eq!(py_float(1e20), "1e+20");
        assert_eq!(py_float(1.5e16), "1.5e+16");
        assert_eq!(py_float(1e15), "1000000000000000.0");
        assert_eq!(py_float(0.0001), "0.0001");
        assert_eq!(py_float(f64::INFINITY), "inf");
        assert_eq!(bound_text(9223372036854775808.0), "2**63");
        assert_eq!(bound_text(65536.0), "65536");
        assert_eq!(bound_text(0.91), "0.91");
    }

    #[test]
    fn auto_flow_every_follows_eta() {
        assert_eq!(auto_flow_every(680.0), 13);
        assert_eq!(auto_flow_every(200.0), 4);
        assert_eq!(auto_flow_every(99.0), 1);
        assert_eq!(auto_flow_every(3.4), 1);
        assert_eq!(auto_flow_every(1e9), 16);
    }

    #[test]
    fn auto_l_sub_matches_the_measured_table() {
        assert_eq!(auto_l_sub(8.0, 2.0, 1.0), 32);
        assert_eq!(auto_l_sub(8.0, 2.0, 12.8), 36);
        assert_eq!(deformation_growth(0.1), 0.09);
    }

    impl Params {
        fn with_mu_area(mut self, v: f64) -> Self {
            self.mu_area = v;
            self
        }
    }
}

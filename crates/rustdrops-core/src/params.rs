//! Model and run parameters, with the paper's symbols, their derived quantities and validation.

use crate::error::{Error, Result};

/// phi inside a droplet (paper: phi0 = 2).
pub const PHI0: f64 = 2.0;

/// The two readings of the paper's dynamics (main-text Eq. 2 versus SI Eq. S3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dynamics {
    /// dphi/dt + v_x d_x phi = M lap mu   (conserved, Eq. 2 / S1)
    CahnHilliard,
    /// dphi/dt + v_x d_x phi = -M (mu + a_i)   (non-conserved, Eq. S3 without the outer Laplacian)
    AllenCahn,
}

impl Dynamics {
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "cahn-hilliard" => Ok(Self::CahnHilliard),
            "allen-cahn" => Ok(Self::AllenCahn),
            _ => Err(Error::config(
                "dynamics",
                format!("got {s:?}, allowed: \"cahn-hilliard\", \"allen-cahn\""),
            )),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Self::CahnHilliard => "cahn-hilliard",
            Self::AllenCahn => "allen-cahn",
        }
    }
}

/// Area control under Allen–Cahn (ignored under Cahn–Hilliard, which conserves mass by itself).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AreaConstraint {
    /// Soft penalty mu_area (1 - A_i / (pi R^2))^2, A_i = sum phi_i^2 / phi0^2 (Loewe et al. 2020).
    Penalty,
    /// Exact Lagrange multiplier keeping sum phi_i fixed, acting through g = phi^2 (phi0 - phi)^2.
    Lagrange,
    /// No area control (droplets shrink by curvature flow).
    None,
}

impl AreaConstraint {
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "penalty" => Ok(Self::Penalty),
            "lagrange" => Ok(Self::Lagrange),
            "none" => Ok(Self::None),
            _ => Err(Error::config(
                "area_constraint",
                format!("got {s:?}, allowed: \"penalty\", \"lagrange\", \"none\""),
            )),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Self::Penalty => "penalty",
            Self::Lagrange => "lagrange",
            Self::None => "none",
        }
    }
}

/// What happens at a subdomain edge that is neither a wall nor the true periodic seam.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SubdomainBc {
    /// x edges wrap inside the box (advected vapour leaves downstream and re-enters upstream);
    /// y edges are closed. Conserves mass exactly without a pile-up in front of the droplet.
    Periodic,
    /// All edges closed (zero diffusive and advective flux).
    NoFlux,
    /// phi = 0 (and mu = 0) outside the box, as in the paper's SI. Mass leaks through the edge.
    Dirichlet,
}

impl SubdomainBc {
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "periodic" => Ok(Self::Periodic),
            "noflux" => Ok(Self::NoFlux),
            "dirichlet" => Ok(Self::Dirichlet),
            _ => Err(Error::config(
                "subdomain_bc",
                format!("got {s:?}, allowed: \"periodic\", \"noflux\", \"dirichlet\""),
            )),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Self::Periodic => "periodic",
            Self::NoFlux => "noflux",
            Self::Dirichlet => "dirichlet",
        }
    }
}

/// Spatial stencil of the Laplacian.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stencil {
    /// The reference 5-point Laplacian.
    Five,
    /// The isotropic 9-point Laplacian (Oono–Puri weights 2/3, 1/6, -10/3).
    Nine,
}

impl Stencil {
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "5pt" => Ok(Self::Five),
            "9pt" => Ok(Self::Nine),
            _ => Err(Error::config(
                "laplacian",
                format!("got {s:?}, allowed: \"5pt\", \"9pt\""),
            )),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Self::Five => "5pt",
            Self::Nine => "9pt",
        }
    }
    /// Largest eigenvalue of -lap on the lattice (worst-case checkerboard mode).
    pub fn lam_max(self) -> f64 {
        match self {
            Self::Five => 8.0,
            Self::Nine => 16.0 / 3.0,
        }
    }
}

/// Spatial discretisation of the advection term v_x d_x phi.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Advection {
    /// Second-order central difference (the reference scheme).
    Central2,
    /// Fourth-order central difference.
    Central4,
}

impl Advection {
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "central2" => Ok(Self::Central2),
            "central4" => Ok(Self::Central4),
            _ => Err(Error::config(
                "advection",
                format!("got {s:?}, allowed: \"central2\", \"central4\""),
            )),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Self::Central2 => "central2",
            Self::Central4 => "central4",
        }
    }
}

/// Time integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integrator {
    /// Explicit (forward) Euler, the reference scheme.
    Euler,
    /// First-order stabilised semi-implicit Euler (Cahn–Hilliard): the linear biharmonic and a
    /// stabilisation S lap (phi^{n+1} - phi^n), S = 2 alpha + 8 eps, implicit; the nonlinear part
    /// and the advection explicit. Solved exactly per box by a real DFT in x and a DCT-II in y.
    Imex,
    /// Second-order variant of `Imex` for lone droplets: midpoint predictor, Crank–Nicolson
    /// corrector on the implicit part; other droplets frozen at the step start.
    Imex2,
    /// Exponential Euler (ETD1) for Cahn–Hilliard: the linear part L = -M kappa A^2 (A = -lap)
    /// integrated exactly per mode, phi' = e^{dt L} phi + dt phi1(dt L) N(phi); same transforms
    /// as `Imex` (see `crate::etd`).
    Etd1,
    /// Cox–Matthews ETDRK2: an `Etd1` predictor a, then phi' = a + dt phi2(dt L) (N(a) - N(phi));
    /// other droplets frozen at the step start (second order for lone droplets only).
    Etdrk2,
}

impl Integrator {
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "euler" => Ok(Self::Euler),
            "imex" => Ok(Self::Imex),
            "imex2" => Ok(Self::Imex2),
            "etd1" => Ok(Self::Etd1),
            "etdrk2" => Ok(Self::Etdrk2),
            _ => Err(Error::config(
                "integrator",
                format!("got {s:?}, allowed: \"euler\", \"imex\", \"imex2\", \"etd1\", \"etdrk2\""),
            )),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Self::Euler => "euler",
            Self::Imex => "imex",
            Self::Imex2 => "imex2",
            Self::Etd1 => "etd1",
            Self::Etdrk2 => "etdrk2",
        }
    }
}

/// Everything the engine needs, already resolved (no optional values).
#[derive(Clone, PartialEq)]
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
}

/// Same text as `#[derive(Debug)]`, except that the integrator is listed only when it is not
/// the default: the checkpoint fingerprint (`format!("{:?}", params)`) of an explicit-Euler run
/// stays what it was before the integrator existed, so its state bytes are unchanged.
impl std::fmt::Debug for Params {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut d = f.debug_struct("Params");
        d.field("l", &self.l)
            .field("lx", &self.lx)
            .field("r", &self.r)
            .field("xi", &self.xi)
            .field("eps", &self.eps)
            .field("m", &self.m)
            .field("d", &self.d)
            .field("pe", &self.pe)
            .field("dt", &self.dt)
            .field("l_sub", &self.l_sub)
            .field("dynamics", &self.dynamics)
            .field("area_constraint", &self.area_constraint)
            .field("mu_area", &self.mu_area)
            .field("subdomain_bc", &self.subdomain_bc)
            .field("laplacian", &self.laplacian)
            .field("advection", &self.advection);
        if self.integrator != Integrator::Euler {
            d.field("integrator", &self.integrator);
        }
        d.finish()
    }
}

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
    let alpha = eps / d;
    let kappa = alpha * xi * xi / 2.0;
    let bound = stability_bound(dynamics, alpha, kappa, eps, m, lam);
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

fn positive(key: &str, v: f64) -> Result<()> {
    if !v.is_finite() || v <= 0.0 {
        return Err(Error::config(
            key,
            format!("must be finite and > 0, got {v}"),
        ));
    }
    Ok(())
}

impl Params {
    /// The paper's Table S1 scene on an L x L channel: R = 8, xi = 2, eps = 0.05, M = 0.1,
    /// d = 0.5, Pe = 2, dt = 0.5, 32-site periodic subdomains, Cahn–Hilliard, explicit Euler.
    pub fn table_s1(l: usize) -> Self {
        Params {
            l,
            lx: l,
            r: 8.0,
            xi: 2.0,
            eps: 0.05,
            m: 0.1,
            d: 0.5,
            pe: 2.0,
            dt: 0.5,
            l_sub: 32,
            dynamics: Dynamics::CahnHilliard,
            area_constraint: AreaConstraint::Penalty,
            mu_area: 1.0,
            subdomain_bc: SubdomainBc::Periodic,
            laplacian: Stencil::Five,
            advection: Advection::Central2,
            integrator: Integrator::Euler,
        }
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
        for (k, v) in [
            ("R", self.r),
            ("xi", self.xi),
            ("eps", self.eps),
            ("M", self.m),
            ("d", self.d),
            ("dt", self.dt),
        ] {
            positive(k, v)?;
        }
        if !self.pe.is_finite() || self.pe < 0.0 {
            return Err(Error::config(
                "Pe",
                format!("must be finite and >= 0, got {}", self.pe),
            ));
        }
        if !self.mu_area.is_finite() || self.mu_area < 0.0 {
            return Err(Error::config(
                "mu_area",
                format!("must be finite and >= 0, got {}", self.mu_area),
            ));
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
        if courant > 0.1 {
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

//! rustdrops-core: a multiphase-field engine for dense suspensions of deformable droplets in a
//! channel (Cahn–Hilliard or Allen–Cahn dynamics of one phase field per droplet, each on its own
//! co-moving subdomain, advected by a Poiseuille flow, repelling by overlap).
//!
//! Modules: `params` (the paper's parameters and their checks), `subdomain` (one droplet's box,
//! boundary conditions, recentring, moments), `kernel` (chemical potential, dynamics, explicit
//! update), `sim` (the time loop, the shared h field, sampling, checkpoints).

pub mod error;
pub mod etd;
pub mod imex;
pub mod kernel;
pub mod params;
pub mod refkernel;
pub mod rng;
pub mod sim;
pub mod stokes;
pub mod subdomain;
mod team;

pub use error::{Error, Result};
pub use params::{
    Advection, AreaConstraint, Dynamics, Integrator, Params, Stencil, SubdomainBc, PHI0,
};
pub use sim::{InitSpec, Obs, SampleBlock, SampleSpec, Simulation};

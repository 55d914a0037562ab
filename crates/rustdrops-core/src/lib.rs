//! rustdrops-core: a multiphase-field engine for dense suspensions of deformable droplets in a
//! channel (Cahn–Hilliard or Allen–Cahn dynamics of one phase field per droplet, each on its own
//! co-moving subdomain, advected by a Poiseuille flow, repelling by overlap).
//!
//! Layers, bottom up (docs/architecture.md): `params` (the parameter schema: every config key's
//! kind, range, default and doc; the engine's parameters, derived values and checks),
//! `checkpoint` (the versioned checkpoint header), `subdomain` (one droplet's box: storage, edge
//! conditions, recentring, moments), `stencil` (Laplacians, flux-form advection), `terms` (the
//! free-energy terms), `spectral` (box transforms), `fields` (shared fields gathered from all
//! boxes: h), `flow` (flow-field providers), `stokes` (the Stokes/Brinkman solver on the channel
//! grid, standalone so far), `integrate` (the integrators of one box), `sim` (the
//! simulation: the step as phases on a team of workers, sampling, checkpoints).

pub mod checkpoint;
pub mod cpu;
pub mod error;
pub mod fields;
pub mod flow;
pub mod integrate;
pub mod params;
/// The tight reference kernel that benchmarks measure the engine against (not part of the
/// simulation; feature `reference-kernel`, which the Python binding enables for `rustdrops bench`).
#[cfg(feature = "reference-kernel")]
pub mod refkernel;
pub mod rng;
pub mod sim;
pub mod spectral;
pub mod stencil;
pub mod stokes;
pub mod subdomain;
mod team;
pub mod terms;

pub use error::{Error, Result};
pub use params::{
    Advection, AreaConstraint, Dynamics, FlowModel, Integrator, Params, Stencil, SubdomainBc, PHI0,
};
pub use sim::{InitSpec, Obs, SampleBlock, SampleSpec, Simulation};

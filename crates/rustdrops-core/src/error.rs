//! Errors of the engine. Every user-facing failure is one of these; the engine never panics on
//! bad input.

use thiserror::Error;

#[derive(Debug, Clone, Error, PartialEq)]
pub enum Error {
    /// A configuration value is outside its allowed range; `key` is the config key.
    #[error("{key}: {msg}")]
    Config { key: String, msg: String },
    /// A field went non-finite or ran away during integration.
    #[error(
        "numerical blow-up {} in droplet {droplet}: {what}; likely cause: {hint}",
        when(*relax, *t, *step)
    )]
    Blowup {
        /// During the Pe = 0 relaxation: `t` and `step` are then the relaxation's own.
        relax: bool,
        t: f64,
        step: u64,
        droplet: usize,
        what: String,
        hint: String,
    },
    /// A droplet's body reached the edge of its co-moving subdomain.
    #[error(
        "droplet {droplet} reached the edge of its {l_sub}-site subdomain {}; increase L_sub or \
         lower Pe/d",
        when(*relax, *t, *step)
    )]
    Escape {
        relax: bool,
        t: f64,
        step: u64,
        droplet: usize,
        l_sub: usize,
    },
    /// The solved fluid flow became too fast for the explicit advection.
    #[error(
        "fluid speed max|u| = {umax:.3e} at t = {t} (step {step}) exceeds the advective limit \
         max|u| dt <= {limit} (max|u| <= {:.3e}); lower Pe or dt, or raise eta",
        limit / dt
    )]
    Courant {
        t: f64,
        step: u64,
        umax: f64,
        dt: f64,
        limit: f64,
    },
    /// A checkpoint could not be decoded.
    #[error("checkpoint: {0}")]
    Checkpoint(String),
}

/// When a failure happened: flow time and step, or the relaxation's (the flow clock is still 0
/// there, which would read as the first step of the flow).
fn when(relax: bool, t: f64, step: u64) -> String {
    if relax {
        format!("in the relaxation at t_relax = {t} (relaxation step {step})")
    } else {
        format!("at t = {t} (step {step})")
    }
}

impl Error {
    pub fn config(key: &str, msg: impl Into<String>) -> Self {
        Error::Config {
            key: key.to_string(),
            msg: msg.into(),
        }
    }
}

pub type Result<T> = std::result::Result<T, Error>;

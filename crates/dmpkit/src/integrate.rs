//! Numerical integration schemes for [`crate::Dmp::step`].
// No indexing that could panic on user data (unit tests may index).
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

use serde::{Deserialize, Serialize};

/// How one step of length `dt` is taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    /// Explicit Euler, as used throughout the paper (`dt = 0.001 s`).
    #[default]
    Euler,
    /// Classical fourth-order Runge–Kutta on the whole system (canonical + transformation),
    /// coupling inputs held constant over the step.
    Rk4,
}

impl Integrator {
    /// Parses `euler` or `rk4`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "euler" => Some(Integrator::Euler),
            "rk4" => Some(Integrator::Rk4),
            _ => None,
        }
    }
}

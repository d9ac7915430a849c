//! The transformation system: a critically damped spring-damper driven by the forcing
//! term (eq. 2.1), and its inverse used for learning (eq. 2.12).
// No indexing that could panic on user data (unit tests may index).
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

use serde::{Deserialize, Serialize};

/// Gains of `τ ż = α_z (β_z (g − y) − z) + f + C_t`, `τ ẏ = z` (eq. 2.1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Transformation {
    /// `α_z` (paper: 25).
    pub alpha_z: f64,
    /// `β_z` (paper: `α_z / 4`, critical damping).
    pub beta_z: f64,
}

impl Default for Transformation {
    fn default() -> Self {
        Transformation {
            alpha_z: 25.0,
            beta_z: 25.0 / 4.0,
        }
    }
}

impl Transformation {
    /// `τ ż` of eq. 2.1.
    #[inline]
    pub fn rate(&self, y: f64, z: f64, g: f64, f: f64, ct: f64) -> f64 {
        self.alpha_z * (self.beta_z * (g - y) - z) + f + ct
    }

    /// `f_target = τ² ÿ − α_z (β_z (g − y) − τ ẏ)` (eq. 2.12).
    #[inline]
    pub fn forcing_target(&self, y: f64, yd: f64, ydd: f64, g: f64, tau: f64) -> f64 {
        tau * tau * ydd - self.alpha_z * (self.beta_z * (g - y) - tau * yd)
    }
}

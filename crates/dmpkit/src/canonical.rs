//! Canonical systems: the phase generators that replace time (SPEC §1, eqs. 2.2 and 2.5).
//!
//! The paper allows any canonical system with the right attractor (point attractive for
//! discrete, periodic for rhythmic movements); [`CanonicalSystem`] is that choice point.
//! States are two numbers so that second-order systems fit the same integrator.

use core::f64::consts::TAU as TWO_PI;
use serde::{Deserialize, Serialize};

/// A phase generator. All rates are returned multiplied by τ (the paper's `τ ẋ = …`
/// form); the integrator divides by τ.
pub trait CanonicalSystem {
    /// State at the start of a movement (`x = 1` for eq. 2.2, `φ = 0` for eq. 2.5).
    fn initial_state(&self) -> [f64; 2];
    /// `τ ṡ` at state `s` with the temporal coupling term `C_c` (eqs. 3.5, 3.6).
    fn rate(&self, s: [f64; 2], cc: f64) -> [f64; 2];
    /// Input of the kernels: `x` (discrete) or `φ` (rhythmic).
    fn phase(&self, s: [f64; 2]) -> f64;
    /// Multiplier of the forcing term: `x` in eq. 2.3, `1` in eq. 2.6.
    fn gate(&self, s: [f64; 2]) -> f64;
    /// Duration of a rollout when none is asked for: τ (discrete), two periods (rhythmic).
    fn default_duration(&self, tau: f64) -> f64;
    /// Maps the state back to its canonical range after a step (phase wrapping).
    fn wrap(&self, s: &mut [f64; 2]) {
        let _ = s;
    }
}

/// Eq. 2.2: `τ ẋ = −α_x x + C_c`, `x(0) = 1`; point attractive at `x = 0`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ExponentialDecay {
    /// Decay rate `α_x` (paper default `α_z / 3`).
    pub alpha_x: f64,
}

impl CanonicalSystem for ExponentialDecay {
    fn initial_state(&self) -> [f64; 2] {
        [1.0, 0.0]
    }
    #[inline]
    fn rate(&self, s: [f64; 2], cc: f64) -> [f64; 2] {
        [-self.alpha_x * s[0] + cc, 0.0]
    }
    #[inline]
    fn phase(&self, s: [f64; 2]) -> f64 {
        s[0]
    }
    #[inline]
    fn gate(&self, s: [f64; 2]) -> f64 {
        s[0]
    }
    fn default_duration(&self, tau: f64) -> f64 {
        tau
    }
}

/// Eq. 2.5: `τ φ̇ = 1 + C_c`, φ wrapped to `[0, 2π)`; a limit cycle of period `2πτ`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PhaseOscillator;

impl CanonicalSystem for PhaseOscillator {
    fn initial_state(&self) -> [f64; 2] {
        [0.0, 0.0]
    }
    #[inline]
    fn rate(&self, _s: [f64; 2], cc: f64) -> [f64; 2] {
        [1.0 + cc, 0.0]
    }
    #[inline]
    fn phase(&self, s: [f64; 2]) -> f64 {
        s[0]
    }
    #[inline]
    fn gate(&self, _s: [f64; 2]) -> f64 {
        1.0
    }
    fn default_duration(&self, tau: f64) -> f64 {
        2.0 * TWO_PI * tau
    }
    #[inline]
    fn wrap(&self, s: &mut [f64; 2]) {
        s[0] = wrap_angle(s[0]);
    }
}

/// Wraps an angle to `[0, 2π)`; non-finite input gives 0.
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    if !a.is_finite() {
        return 0.0;
    }
    if (0.0..TWO_PI).contains(&a) {
        return a;
    }
    let r = a - TWO_PI * libm::floor(a / TWO_PI);
    if !(0.0..TWO_PI).contains(&r) {
        0.0
    } else {
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn wrap_angle_range() {
        for a in [-7.0, -TWO_PI, -1e-18, 0.0, 3.0, TWO_PI, 13.0, 1e9] {
            let w = wrap_angle(a);
            assert!((0.0..TWO_PI).contains(&w), "{a} -> {w}");
            assert!(libm::fabs(libm::sin(w) - libm::sin(a)) < 1e-6);
        }
        assert_eq!(wrap_angle(f64::NAN), 0.0);
    }
}

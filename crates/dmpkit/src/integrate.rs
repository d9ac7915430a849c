//! Numerical integration schemes for [`crate::Dmp::step`], and the exact step of the
//! transformation system used by [`Integrator::Exponential`].
// No indexing that could panic on user data (unit tests may index).
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

use serde::{Deserialize, Serialize};

/// How one step of length `dt` is taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    /// The spring-damper of eq. 2.1 solved exactly over each step, with the forcing term,
    /// the goal and the coupling inputs taken linear between the two ends of the step
    /// ([`ExactStep`]); the canonical system by its exact flow where it has a closed form
    /// (eqs. 2.2, 2.5), else by RK4. One forcing-term evaluation per step, like Euler; the
    /// error of a reproduction is that of the forcing term's linear interpolation,
    /// `O(dt²)`, and the step is stable for every `dt`. The default.
    #[default]
    Exponential,
    /// Explicit Euler, as used throughout the paper (`dt = 0.001 s`).
    Euler,
    /// Classical fourth-order Runge–Kutta on the whole system (canonical + transformation),
    /// coupling inputs held constant over the step.
    Rk4,
}

impl Integrator {
    /// Parses `exponential`, `euler` or `rk4`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "exponential" => Some(Integrator::Exponential),
            "euler" => Some(Integrator::Euler),
            "rk4" => Some(Integrator::Rk4),
            _ => None,
        }
    }

    /// The name [`Integrator::parse`] reads.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Exponential => "exponential",
            Integrator::Euler => "euler",
            Integrator::Rk4 => "rk4",
        }
    }
}

/// The classical fourth-order Runge–Kutta combination of one coordinate: the increment
/// `h/6 (k₁ + 2k₂ + 2k₃ + k₄)` from the rates at the four stages. Every RK4 step of the
/// library (canonical systems, [`crate::Dmp::step`]) adds this; the stages sit at
/// `0, h/2, h/2, h` along `k₁, k₂, k₃` ([`RK4_STAGES`]).
#[inline(always)]
pub(crate) fn rk4_increment(h: f64, k1: f64, k2: f64, k3: f64, k4: f64) -> f64 {
    h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
}

/// Where RK4's stages 2–4 sit, as fractions of the step, each along the previous stage's
/// rate.
pub(crate) const RK4_STAGES: [f64; 3] = [0.5, 0.5, 1.0];

/// One classical RK4 step of `h` of the two-state system `ṡ = rate(s)` (a canonical
/// system), calling `stage(q, s_q)` with the state at each stage `q = 0..4` first.
#[inline]
pub(crate) fn rk4_2(
    s: [f64; 2],
    h: f64,
    rate: impl Fn([f64; 2]) -> [f64; 2],
    mut stage: impl FnMut(usize, [f64; 2]),
) -> [f64; 2] {
    let along = |k: [f64; 2], f: f64| [s[0] + f * h * k[0], s[1] + f * h * k[1]];
    stage(0, s);
    let k1 = rate(s);
    let sa = along(k1, RK4_STAGES[0]);
    stage(1, sa);
    let k2 = rate(sa);
    let sb = along(k2, RK4_STAGES[1]);
    stage(2, sb);
    let k3 = rate(sb);
    let sc = along(k3, RK4_STAGES[2]);
    stage(3, sc);
    let k4 = rate(sc);
    [
        s[0] + rk4_increment(h, k1[0], k2[0], k3[0], k4[0]),
        s[1] + rk4_increment(h, k1[1], k2[1], k3[1], k4[1]),
    ]
}

/// One explicit Euler step of `h` along the rate `r`.
#[inline(always)]
pub(crate) fn euler_2(s: [f64; 2], h: f64, r: [f64; 2]) -> [f64; 2] {
    [s[0] + h * r[0], s[1] + h * r[1]]
}

/// One step of `θ = dt/τ` of the transformation system (eq. 2.1) in normalized time
/// `σ = t/τ`, solved exactly:
///
/// `dy/dσ = z`, `dz/dσ = −α_z β_z y − α_z z + u(σ)`, `u = α_z β_z g + f + C_t`,
///
/// with the input `u` linear over the step from `u0` to `u1`:
/// `(y, z)(θ) = Φ (y, z)(0) + h u0 + r (u1 − u0)`, where `Φ = e^{Aθ}`,
/// `h = ∫₀^θ e^{A(θ−v)} b dv` (a constant unit input) and `r = ∫₀^θ e^{A(θ−v)} b v/θ dv`
/// (a ramp from 0 to 1), `b = (0, 1)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExactStep {
    /// The `θ = dt/τ` it was built for (the default is the step of `θ = 0`, the identity).
    pub theta: f64,
    /// `Φ`, row-major.
    pub phi: [[f64; 2]; 2],
    /// Response to a constant unit input, `(y, z)`.
    pub hold: [f64; 2],
    /// Response to an input rising linearly from 0 to 1 over the step, `(y, z)`.
    pub ramp: [f64; 2],
}

impl Default for ExactStep {
    fn default() -> Self {
        ExactStep {
            theta: 0.0,
            phi: [[1.0, 0.0], [0.0, 1.0]],
            hold: [0.0; 2],
            ramp: [0.0; 2],
        }
    }
}

/// `A v` for the 2 × 2 matrix `a`.
#[inline]
fn mat_vec(a: &[[f64; 2]; 2], v: [f64; 2]) -> [f64; 2] {
    [
        a[0][0] * v[0] + a[0][1] * v[1],
        a[1][0] * v[0] + a[1][1] * v[1],
    ]
}

/// `A B` for 2 × 2 matrices.
#[inline]
fn mat_mul(a: &[[f64; 2]; 2], b: &[[f64; 2]; 2]) -> [[f64; 2]; 2] {
    [
        [
            a[0][0] * b[0][0] + a[0][1] * b[1][0],
            a[0][0] * b[0][1] + a[0][1] * b[1][1],
        ],
        [
            a[1][0] * b[0][0] + a[1][1] * b[1][0],
            a[1][0] * b[0][1] + a[1][1] * b[1][1],
        ],
    ]
}

impl ExactStep {
    /// The step of `θ = dt/τ` for gains `α_z`, `β_z` (finite, `θ ≥ 0`): the power series
    /// of `Φ`, `h` and `r` on `θ / 2^s` small enough that 24 terms reach rounding, then
    /// `s` doublings (`Φ(2θ) = Φ²`, `h(2θ) = Φh + h`, `r(2θ) = (Φr + h + r)/2`).
    pub fn new(alpha_z: f64, beta_z: f64, theta: f64) -> Self {
        let a = [[0.0, 1.0], [-alpha_z * beta_z, -alpha_z]];
        let norm = (1.0f64).max(alpha_z * beta_z + alpha_z);
        let mut s = 0u32;
        let mut t = theta;
        while t * norm > 0.5 && s < 1100 {
            t *= 0.5;
            s += 1;
        }
        // T_n = (A t)^n / n!; Φ = Σ T_n, h = t Σ T_n b/(n + 1), r = t Σ T_n b/((n+1)(n+2))
        let at = [[0.0, t], [a[1][0] * t, a[1][1] * t]];
        let mut term = [[1.0, 0.0], [0.0, 1.0]];
        let mut phi = term;
        let (mut hold, mut ramp) = ([0.0; 2], [0.0; 2]);
        for n in 0..24u32 {
            let nf = f64::from(n);
            // T_n b is T_n's second column
            let (ch, cr) = (t / (nf + 1.0), t / ((nf + 1.0) * (nf + 2.0)));
            for ((h, r), row) in hold.iter_mut().zip(ramp.iter_mut()).zip(&term) {
                *h += ch * row[1];
                *r += cr * row[1];
            }
            term = mat_mul(&term, &at);
            let inv = 1.0 / (nf + 1.0);
            for row in term.iter_mut() {
                for v in row.iter_mut() {
                    *v *= inv;
                }
            }
            for (p, q) in phi.iter_mut().zip(&term) {
                p[0] += q[0];
                p[1] += q[1];
            }
        }
        for _ in 0..s {
            let ph = mat_vec(&phi, hold);
            let pr = mat_vec(&phi, ramp);
            ramp = [
                0.5 * (pr[0] + hold[0] + ramp[0]),
                0.5 * (pr[1] + hold[1] + ramp[1]),
            ];
            hold = [hold[0] + ph[0], hold[1] + ph[1]];
            phi = mat_mul(&phi, &phi);
        }
        ExactStep {
            theta,
            phi,
            hold,
            ramp,
        }
    }

    /// `(y, z)` after the step from `(y, z)` with the input going from `u0` to `u1`.
    #[inline(always)]
    pub fn apply(&self, y: f64, z: f64, u0: f64, u1: f64) -> (f64, f64) {
        let du = u1 - u0;
        let [[a, b], [c, d]] = self.phi;
        (
            a * y + b * z + self.hold[0] * u0 + self.ramp[0] * du,
            c * y + d * z + self.hold[1] * u0 + self.ramp[1] * du,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The same step by RK4 with 20 000 sub-steps (the input linear in σ).
    fn reference(az: f64, bz: f64, theta: f64, s0: [f64; 2], u0: f64, u1: f64) -> [f64; 2] {
        let n = 20_000;
        let h = theta / n as f64;
        let rate = |s: [f64; 2], v: f64| {
            let u = u0 + (u1 - u0) * v / theta;
            [s[1], -az * bz * s[0] - az * s[1] + u]
        };
        let mut s = s0;
        for k in 0..n {
            let v = k as f64 * h;
            let k1 = rate(s, v);
            let k2 = rate(
                [s[0] + 0.5 * h * k1[0], s[1] + 0.5 * h * k1[1]],
                v + 0.5 * h,
            );
            let k3 = rate(
                [s[0] + 0.5 * h * k2[0], s[1] + 0.5 * h * k2[1]],
                v + 0.5 * h,
            );
            let k4 = rate([s[0] + h * k3[0], s[1] + h * k3[1]], v + h);
            for j in 0..2 {
                s[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
        }
        s
    }

    #[test]
    fn exact_step_equals_a_fine_reference_integration() {
        // critically damped (the default), underdamped, overdamped; small and large steps
        for &(az, bz) in &[(25.0, 6.25), (25.0, 20.0), (25.0, 1.0), (4.0, 1.0)] {
            for &theta in &[1e-6, 1e-3, 0.02, 0.3, 2.0] {
                let st = ExactStep::new(az, bz, theta);
                let (y, z) = st.apply(0.3, -1.7, 40.0, 95.0);
                let r = reference(az, bz, theta, [0.3, -1.7], 40.0, 95.0);
                let scale = 1.0 + r[0].abs().max(r[1].abs());
                assert!(
                    (y - r[0]).abs() < 1e-9 * scale && (z - r[1]).abs() < 1e-9 * scale,
                    "az {az} bz {bz} θ {theta}: ({y}, {z}) vs {r:?}"
                );
            }
        }
    }

    #[test]
    fn zero_step_is_the_identity() {
        let st = ExactStep::new(25.0, 6.25, 0.0);
        assert_eq!(st.apply(0.3, -1.7, 40.0, 95.0), (0.3, -1.7));
    }

    #[test]
    fn rest_at_the_goal_stays_there() {
        // u = α_z β_z g holds y = g, z = 0 exactly (to rounding) for any step
        let (az, bz, g) = (25.0, 6.25, 0.7);
        for &theta in &[1e-3, 0.1, 5.0] {
            let st = ExactStep::new(az, bz, theta);
            let (y, z) = st.apply(g, 0.0, az * bz * g, az * bz * g);
            assert!(
                (y - g).abs() < 1e-12 && z.abs() < 1e-11,
                "θ {theta}: {y} {z}"
            );
        }
    }
}

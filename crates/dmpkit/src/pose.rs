//! Cartesian pose DMPs: a position and an orientation (unit quaternion) on one phase,
//! discrete and rhythmic (docs/MODEL.md §14).
//!
//! The orientation follows Koutras & Doulgeri (CoRL 2019): the DMP's state is the
//! logarithmic error of the orientation relative to the goal, here in the goal's frame,
//! `ε = 2 log(ḡ ∗ q)` (a rotation vector, `q = g ∗ exp(ε/2)`), and `ε` obeys the linear
//! transformation system of eq. 2.1 with goal 0. The angular velocity and acceleration
//! follow from `ε̇`, `ε̈` through the exact Jacobian of the exponential map
//! (`ω = R(g) J_l(ε) ε̇`), so learning and replay are consistent, the quaternion is unit by
//! construction (no integration on the sphere can drift off it), and the system has the
//! position DMP's global convergence to `ε = 0`, that is `q = g`.
//!
//! A pose DMP is one 6-DOF [`Dmp`]: DOFs 0–2 are the position (eqs. 2.1–2.4 or 2.1,
//! 2.5–2.7 as they are), DOFs 3–5 the orientation's coordinates `u` with `ε = P u`. All
//! six share the canonical system — one phase, one `τ` — so coupling terms that act on the
//! phase or `τ` (holding, phase coupling) act on both; spatial coupling terms (obstacle
//! avoidance) act on the position.
//!
//! **Scaling.** With the goal-offset scaling (eq. 2.3, the default) the orientation
//! coordinates of a learned movement run from `u0 = (1, 1, 1)` to 0, and
//! `P = (|ε0'|/√3) S Bᵀ`: `B` the smallest rotation taking the learned start error's
//! direction `ε̂0` onto `(1, 1, 1)/√3`, `S` the smallest rotation taking `ε̂0` onto the new
//! one. A new start and goal thus rotate the learned error path onto the new start error
//! and scale it by the ratio of the rotation angles — a frame attached to the start→goal
//! rotation, the orientation analogue of [`crate::frame::LocalFrameDmp`]. A goal near the
//! start shrinks the movement instead of magnifying it (the Figure 14 problem of the
//! per-axis `diag(g − y0)`), and because everything lives in the goal's frame, rotating
//! start and goal together by `R` rotates the whole orientation path by `R`. With the
//! amplitude scaling (eq. 2.19, for movements that end where they start) and for rhythmic
//! DMPs, `P = I`: the forcing term is replayed as learned, in the goal's (anchor's) frame.
// No indexing that could panic on user data (unit tests may index).
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

use alloc::string::{String, ToString};
use alloc::vec;
use alloc::vec::Vec;
use core::f64::consts::PI;

use crate::canonical::{CanonicalSystem, ExponentialDecay, PhaseOscillator};
use crate::coupling::{Context, CouplingTerm};
use crate::dmp::{Coupling, Dmp, ForcingScale, RolloutOptions, State};
use crate::error::{positive, Error, Result};
use crate::integrate::Integrator;
use crate::kernels::{Basis, GaussianBasis, VonMisesBasis};
use crate::learn::LearnOptions;
use crate::quaternion::{cross, dot, norm3, Quaternion};
use crate::trajectory::Trajectory;

/// Names of the orientation coordinates (DOFs 3–5 of the underlying [`Dmp`]).
pub const ORIENTATION_DOFS: [&str; 3] = ["rot_x", "rot_y", "rot_z"];
/// Column names of the quaternion in pose CSV files (scalar first).
pub const QUATERNION_COLUMNS: [&str; 4] = ["qw", "qx", "qy", "qz"];
/// Column names of the angular velocity in pose rollouts (the acceleration adds `_d`).
pub const ANGULAR_COLUMNS: [&str; 3] = ["wx", "wy", "wz"];

/// `(1, 1, 1)/√3`, the direction the learned start error is rotated onto.
const DIAGONAL: [f64; 3] = [
    0.577_350_269_189_625_8,
    0.577_350_269_189_625_8,
    0.577_350_269_189_625_8,
];
/// Smallest scale `|ε0'|/√3` of the orientation frame: a start equal to the goal gives
/// a movement that stays at the goal (to 10⁻¹² rad).
const MIN_SCALE: f64 = 1e-12;
/// Relative size under which a start error counts as zero (as `g − y0` for eq. 2.3).
const ZERO_ERROR: f64 = 1e-9;

/// A position and an orientation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Position.
    pub position: [f64; 3],
    /// Orientation, a unit quaternion.
    pub orientation: Quaternion,
}

impl Pose {
    /// From `[x, y, z, qw, qx, qy, qz]`; the quaternion is normalised, a zero or
    /// non-finite one (or a non-finite position) is an error naming `what`.
    pub fn from_slice(v: &[f64], what: &'static str) -> Result<Self> {
        let [x, y, z, w, qx, qy, qz] =
            <[f64; 7]>::try_from(v).map_err(|_| Error::dim(what_dims(what), 7, v.len()))?;
        crate::error::finite_all(what, &[x, y, z])?;
        Ok(Pose {
            position: [x, y, z],
            orientation: Quaternion::new(w, qx, qy, qz).unit(what)?,
        })
    }

    /// `[x, y, z, qw, qx, qy, qz]`.
    pub fn to_array(&self) -> [f64; 7] {
        let [x, y, z] = self.position;
        let [w, qx, qy, qz] = self.orientation.to_array();
        [x, y, z, w, qx, qy, qz]
    }
}

fn what_dims(what: &'static str) -> &'static str {
    match what {
        "goal" => "goal (x, y, z, qw, qx, qy, qz)",
        "start" => "start (x, y, z, qw, qx, qy, qz)",
        _ => "pose (x, y, z, qw, qx, qy, qz)",
    }
}

// ---------------------------------------------------------------------------------------
// the exponential map's Jacobian

/// Terms of the series of [`jacobian_coeffs`] (10 of each; the 10th is below 10⁻¹⁸ at
/// θ = 1): `a = Σ A_k θ^{2k}`, `b = Σ B_k θ^{2k}`, `a'/θ = Σ DA_k θ^{2k}`, `b'/θ = Σ DB_k θ^{2k}`,
/// from `a = Σ_{k≥1} (−1)^{k+1} θ^{2k−2}/(2k)!`, `b = Σ_{k≥1} (−1)^{k+1} θ^{2k−2}/(2k+1)!`.
#[allow(clippy::indexing_slicing)] // constant evaluation: an index out of range does not compile
const SERIES: [[f64; 10]; 4] = {
    let mut out = [[0.0; 10]; 4];
    let (mut f2, mut f3) = (2.0, 6.0); // (2k)!, (2k+1)!
    let mut k = 1;
    while k <= 11 {
        let s = if k % 2 == 1 { 1.0 } else { -1.0 };
        if k <= 10 {
            out[0][k - 1] = s / f2;
            out[1][k - 1] = s / f3;
        }
        if k >= 2 {
            let m = (2 * k - 2) as f64;
            out[2][k - 2] = s * m / f2;
            out[3][k - 2] = s * m / f3;
        }
        let kf = k as f64;
        f2 *= (2.0 * kf + 1.0) * (2.0 * kf + 2.0);
        f3 *= (2.0 * kf + 2.0) * (2.0 * kf + 3.0);
        k += 1;
    }
    out
};

/// `a = (1 − cos θ)/θ²`, `b = (θ − sin θ)/θ³` and their derivatives over θ,
/// `a'(θ)/θ`, `b'(θ)/θ`; by their series (Horner in θ², no division) below θ = 1, where
/// the closed forms cancel.
fn jacobian_coeffs(t: f64) -> (f64, f64, f64, f64) {
    if t < 1.0 {
        series_coeffs(t * t)
    } else {
        let c = libm::cos(t);
        closed_coeffs(t, libm::sin(t), c, 1.0 - c)
    }
}

/// Terms of the series of `cos(θ/2)` and `sin(θ/2)/θ` in `x = θ²` (10 of each; the 11th
/// is below 10⁻²⁴ at θ = 1): `cos(θ/2) = Σ (−1)^k x^k / (4^k (2k)!)`,
/// `sin(θ/2)/θ = ½ Σ (−1)^k x^k / (4^k (2k+1)!)`.
#[allow(clippy::indexing_slicing)] // constant evaluation: an index out of range does not compile
const HALF_ANGLE: [[f64; 10]; 2] = {
    let mut out = [[0.0; 10]; 2];
    let (mut f2, mut f3, mut p4) = (1.0, 1.0, 1.0); // (2k)!, (2k+1)!, 4^k
    let mut k = 0;
    while k < 10 {
        let s = if k % 2 == 0 { 1.0 } else { -1.0 };
        out[0][k] = s / (p4 * f2);
        out[1][k] = 0.5 * s / (p4 * f3);
        let kf = k as f64;
        f2 *= (2.0 * kf + 1.0) * (2.0 * kf + 2.0);
        f3 *= (2.0 * kf + 2.0) * (2.0 * kf + 3.0);
        p4 *= 4.0;
        k += 1;
    }
    out
};

/// Powers of `x` for Estrin's scheme (short dependency chains: the step's latency).
#[derive(Clone, Copy)]
struct Powers {
    x: f64,
    x2: f64,
    x4: f64,
    x8: f64,
}

impl Powers {
    #[inline]
    fn new(x: f64) -> Self {
        let x2 = x * x;
        let x4 = x2 * x2;
        Powers {
            x,
            x2,
            x4,
            x8: x4 * x4,
        }
    }
    /// `Σ_k c_k x^k`.
    #[inline]
    fn estrin(self, c: &[f64; 10]) -> f64 {
        let Powers { x, x2, x4, x8 } = self;
        let [c0, c1, c2, c3, c4, c5, c6, c7, c8, c9] = *c;
        let low = (c0 + c1 * x) + x2 * (c2 + c3 * x);
        let mid = (c4 + c5 * x) + x2 * (c6 + c7 * x);
        low + x4 * mid + x8 * (c8 + c9 * x)
    }
}

/// The series of [`jacobian_coeffs`] (θ < 1) at `x = θ²`.
#[inline]
fn series_coeffs(x: f64) -> (f64, f64, f64, f64) {
    let p = Powers::new(x);
    let [a, b, da, db] = &SERIES;
    (p.estrin(a), p.estrin(b), p.estrin(da), p.estrin(db))
}

/// The closed forms of [`jacobian_coeffs`] (θ ≥ 1) from `sin θ`, `cos θ` and `1 − cos θ`.
#[inline]
fn closed_coeffs(t: f64, s: f64, c: f64, omc: f64) -> (f64, f64, f64, f64) {
    let t2 = t * t;
    let t3 = t2 * t;
    (
        omc / t2,
        (t - s) / t3,
        (t * s - 2.0 * omc) / (t2 * t2),
        (3.0 * s - t * c - 2.0 * t) / (t3 * t2),
    )
}

/// `J_l(v) w`: the angular velocity (in the fixed frame) of `exp(v/2)` when its rotation
/// vector moves at `w`: `w + a (v × w) + b (v × (v × w))`.
pub fn left_jacobian(v: [f64; 3], w: [f64; 3]) -> [f64; 3] {
    let (a, b, _, _) = jacobian_coeffs(norm3(v));
    let c1 = cross(v, w);
    let c2 = cross(v, c1);
    [
        w[0] + a * c1[0] + b * c2[0],
        w[1] + a * c1[1] + b * c2[1],
        w[2] + a * c1[2] + b * c2[2],
    ]
}

/// `d/dt (J_l(v) v̇) = J_l(v) v̈ + ȧ (v × v̇) + ḃ (v × (v × v̇)) + b (v̇ × (v × v̇))`, with
/// `ȧ = (a'/θ)(v · v̇)`, `ḃ = (b'/θ)(v · v̇)`: the angular acceleration.
pub fn left_jacobian_rate(v: [f64; 3], vd: [f64; 3], vdd: [f64; 3]) -> [f64; 3] {
    jacobian_with(jacobian_coeffs(norm3(v)), v, vd, vdd).1
}

/// `J_l(v) v̇` and [`left_jacobian_rate`] with the coefficients of [`jacobian_coeffs`]
/// given, sharing `v × v̇` and `v × (v × v̇)`.
#[inline]
fn jacobian_with(
    (a, b, da, db): (f64, f64, f64, f64),
    v: [f64; 3],
    vd: [f64; 3],
    vdd: [f64; 3],
) -> ([f64; 3], [f64; 3]) {
    let j = {
        let c1 = cross(v, vdd);
        let c2 = cross(v, c1);
        [
            vdd[0] + a * c1[0] + b * c2[0],
            vdd[1] + a * c1[1] + b * c2[1],
            vdd[2] + a * c1[2] + b * c2[2],
        ]
    };
    let vv = dot(v, vd);
    let c1 = cross(v, vd);
    let c2 = cross(v, c1);
    let c3 = cross(vd, c1);
    let (ad, bd) = (da * vv, db * vv);
    let jw = [
        vd[0] + a * c1[0] + b * c2[0],
        vd[1] + a * c1[1] + b * c2[1],
        vd[2] + a * c1[2] + b * c2[2],
    ];
    let rate = [
        j[0] + ad * c1[0] + bd * c2[0] + b * c3[0],
        j[1] + ad * c1[1] + bd * c2[1] + b * c3[1],
        j[2] + ad * c1[2] + bd * c2[2] + b * c3[2],
    ];
    (jw, rate)
}

/// `J_l(v)⁻¹ w = w − ½ v × w + c (v × (v × w))`, `c = (1 − (θ/2) cot(θ/2))/θ²` (its
/// series below θ = 0.1, where the next term is 10⁻¹⁶ of `c`); singular
/// at `θ = 2π` (the caller keeps `θ` below it).
pub fn left_jacobian_inverse(v: [f64; 3], w: [f64; 3]) -> [f64; 3] {
    let t = norm3(v);
    let c = if t < 0.1 {
        let t2 = t * t;
        1.0 / 12.0 + t2 * (1.0 / 720.0 + t2 * (1.0 / 30240.0 + t2 * (1.0 / 1_209_600.0)))
    } else {
        let h = 0.5 * t;
        (1.0 - h * libm::cos(h) / libm::sin(h)) / (t * t)
    };
    let c1 = cross(v, w);
    let c2 = cross(v, c1);
    [
        w[0] - 0.5 * c1[0] + c * c2[0],
        w[1] - 0.5 * c1[1] + c * c2[1],
        w[2] - 0.5 * c1[2] + c * c2[2],
    ]
}

// ---------------------------------------------------------------------------------------
// small 3-vector functions

fn scale3(k: f64, v: [f64; 3]) -> [f64; 3] {
    [k * v[0], k * v[1], k * v[2]]
}

/// The smallest rotation taking unit vector `a` onto unit vector `b` (opposite vectors:
/// the half turn about an axis perpendicular to `a`).
fn rotation_between(a: [f64; 3], b: [f64; 3]) -> Quaternion {
    let c = dot(a, b);
    if c < -1.0 + 1e-12 {
        let p = if libm::fabs(a[0]) < 0.9 {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        let u = cross(a, p);
        let n = norm3(u);
        return Quaternion::new(0.0, u[0] / n, u[1] / n, u[2] / n);
    }
    let v = cross(a, b);
    Quaternion::new(1.0 + c, v[0], v[1], v[2]).normalized()
}

fn unit3(v: [f64; 3]) -> Option<[f64; 3]> {
    let n = norm3(v);
    (n > 0.0 && n.is_finite()).then(|| scale3(1.0 / n, v))
}

// ---------------------------------------------------------------------------------------
// the orientation part of a model

/// What a pose model keeps of the learned orientation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orientation {
    /// Start orientation of the learned movement (its first sample).
    pub start: Quaternion,
    /// Goal (discrete: the last sample) or anchor (rhythmic: the demonstration's mean
    /// orientation), the frame the orientation error `ε` is measured in.
    pub goal: Quaternion,
    /// `ε0 = 2 log(ḡ ∗ q0)` of the learned movement (the continuous demonstration's, so
    /// it may exceed π when the demonstration turned more than half a turn).
    pub start_error: [f64; 3],
    /// `B` of the goal-offset scaling (`None`: `P = I`).
    rotation: Option<Quaternion>,
}

impl Orientation {
    /// Builds the orientation part (checks and normalises the quaternions).
    pub fn new(
        start: Quaternion,
        goal: Quaternion,
        start_error: [f64; 3],
        rotation_scaled: bool,
    ) -> Result<Self> {
        crate::error::finite_all("orientation start_error", &start_error)?;
        let start = start.unit("orientation start")?;
        let goal = goal.unit("orientation goal")?;
        let rotation = if rotation_scaled {
            // (a learned movement that does not turn: no direction, B = I; its orientation
            // weights are zero)
            let dir = unit3(start_error).unwrap_or(DIAGONAL);
            Some(rotation_between(dir, DIAGONAL))
        } else {
            None
        };
        Ok(Orientation {
            start,
            goal,
            start_error,
            rotation,
        })
    }

    /// Whether the forcing term follows the start→goal rotation (goal-offset scaling).
    pub fn rotation_scaled(&self) -> bool {
        self.rotation.is_some()
    }

    /// The start error `ε0'` of a movement from `q0` to `g`: of the two rotation vectors
    /// of `ḡ ∗ q0` (`θ n` and `−(2π − θ) n`) the shorter one, a tie (exactly half a turn)
    /// going to the one on the side of the learned `ε0`; a learned movement that turned
    /// more than half a turn keeps turning its way (the one on the side of `ε0`).
    fn start_error_for(&self, q0: Quaternion, g: Quaternion) -> [f64; 3] {
        let r = g.conj() * q0;
        let e1 = r.to_rotation_vector();
        let e2 = (-r).to_rotation_vector();
        let (n1, n2) = (norm3(e1), norm3(e2));
        let learned = self.start_error;
        let side = |a: [f64; 3], b: [f64; 3]| {
            if dot(a, learned) >= dot(b, learned) {
                a
            } else {
                b
            }
        };
        if norm3(learned) > PI + 1e-9 || libm::fabs(n1 - n2) < 1e-12 {
            side(e1, e2)
        } else if n1 <= n2 {
            e1
        } else {
            e2
        }
    }

    /// The frame of a movement from `q0` to `g`.
    fn frame(&self, q0: Quaternion, g: Quaternion) -> Frame {
        let e0 = self.start_error_for(q0, g);
        self.frame_with(q0, g, e0)
    }

    fn frame_with(&self, q0: Quaternion, g: Quaternion, e0: [f64; 3]) -> Frame {
        let (s, m) = match self.rotation {
            None => (1.0, Quaternion::IDENTITY),
            Some(b) => {
                let n = norm3(e0);
                let learned = unit3(self.start_error).unwrap_or(DIAGONAL);
                let sm = match unit3(e0) {
                    Some(dir) => rotation_between(learned, dir),
                    None => Quaternion::IDENTITY,
                };
                // P = (|ε0'|/√3) S Bᵀ as a scale and one rotation S ∗ B̄
                (
                    (n / libm::sqrt(3.0)).max(MIN_SCALE),
                    (sm * b.conj()).normalized(),
                )
            }
        };
        let pm = Columns::of(m.to_matrix().map(|row| scale3(s, row)));
        Frame {
            goal: g,
            start: q0,
            s,
            m,
            e0,
            pm,
            gm: Columns::of(g.to_matrix()),
        }
    }
}

/// A 3 × 3 matrix by its columns, each padded to four lanes (so that `m v` is three
/// vector products and sums).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Columns([[f64; 4]; 3]);

impl Columns {
    /// From a row-major matrix.
    fn of(rows: [[f64; 3]; 3]) -> Self {
        let [[a, b, c], [d, e, f], [g, h, i]] = rows;
        Columns([[a, d, g, 0.0], [b, e, h, 0.0], [c, f, i, 0.0]])
    }
    /// `m v`: per row `m_0 v_0 + m_1 v_1 + m_2 v_2`, the sum of a row-by-vector dot product.
    #[inline]
    fn apply(&self, v: [f64; 3]) -> [f64; 3] {
        let [c0, c1, c2] = &self.0;
        let mut out = [0.0; 4];
        for (o, ((a, b), c)) in out.iter_mut().zip(c0.iter().zip(c1).zip(c2)) {
            *o = a * v[0] + b * v[1] + c * v[2];
        }
        [out[0], out[1], out[2]]
    }
}

/// The map from the orientation coordinates `u` to the error `ε = s M u` and the frame it
/// is measured in, for one start and goal.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Frame {
    goal: Quaternion,
    start: Quaternion,
    s: f64,
    m: Quaternion,
    e0: [f64; 3],
    /// `P = s M` as a matrix: `ε = P u`.
    pm: Columns,
    /// `R(g)`, the goal's rotation matrix.
    gm: Columns,
}

impl Frame {
    fn error_of(&self, u: [f64; 3]) -> [f64; 3] {
        self.pm.apply(u)
    }
    fn coords_of(&self, e: [f64; 3]) -> [f64; 3] {
        scale3(1.0 / self.s, self.m.conj().rotate(e))
    }
    #[inline]
    fn same(&self, goal: Quaternion, start: Quaternion) -> bool {
        let bits = |q: Quaternion| q.to_array().map(f64::to_bits);
        bits(self.goal) == bits(goal) && bits(self.start) == bits(start)
    }
    /// Orientation, angular velocity and acceleration from `u`, `u̇`, `ü`: `ε = P u`,
    /// `q = g ∗ exp(ε/2)`, `ω = R(g) J_l(ε) ε̇`, `ω̇ = R(g) d/dt (J_l(ε) ε̇)`. Below θ = 1
    /// every coefficient (`cos(θ/2)`, `sin(θ/2)/θ`, the Jacobian's) is a series in
    /// `θ² = ε·ε`: no square root, sine or division. Above, one `sincos` of θ/2 gives the
    /// exponential and the Jacobian's coefficients, by `sin θ = 2 sin(θ/2) cos(θ/2)`,
    /// `1 − cos θ = 2 sin²(θ/2)`. `P` and `R(g)` are matrices of the frame. The product of
    /// the two unit quaternions is unit to rounding and is not renormalised.
    fn outputs(&self, u: [f64; 3], ud: [f64; 3], udd: [f64; 3]) -> ([f64; 4], [f64; 3], [f64; 3]) {
        let e = self.error_of(u);
        let ed = self.error_of(ud);
        let edd = self.error_of(udd);
        let x = dot(e, e);
        let (ch, k, kc) = if x < 1.0 {
            let p = Powers::new(x);
            let [c, s] = &HALF_ANGLE;
            (p.estrin(c), p.estrin(s), series_coeffs(x))
        } else {
            let t = libm::sqrt(x);
            let (sh, ch) = libm::sincos(0.5 * t);
            let omc = 2.0 * sh * sh;
            (ch, sh / t, closed_coeffs(t, 2.0 * sh * ch, 1.0 - omc, omc))
        };
        // exp(ε/2) = (cos(θ/2), (sin(θ/2)/θ) ε)
        let q = self.goal * Quaternion::new(ch, k * e[0], k * e[1], k * e[2]);
        let (jw, jr) = jacobian_with(kc, e, ed, edd);
        let w = self.gm.apply(jw);
        let wd = self.gm.apply(jr);
        (q.to_array(), w, wd)
    }
}

// ---------------------------------------------------------------------------------------
// the model

/// A pose DMP: position and orientation on one canonical system (docs/MODEL.md §14).
#[derive(Debug, Clone, PartialEq)]
pub struct PoseDmp<C, B> {
    dmp: Dmp<C, B>,
    orientation: Orientation,
    periodic: bool,
}

/// Discrete (point-to-point) pose DMP: eqs. 2.1–2.4 for the position, the logarithmic
/// error system for the orientation.
pub type CartesianDmp = PoseDmp<ExponentialDecay, GaussianBasis>;
/// Rhythmic (periodic) pose DMP: eqs. 2.1, 2.5–2.7, the same phase oscillator for the
/// position and the orientation.
pub type RhythmicCartesianDmp = PoseDmp<PhaseOscillator, VonMisesBasis>;

/// The running state of a pose DMP: the underlying 6-DOF [`State`] and the orientation.
///
/// `state`'s DOFs 0–2 are the position: its `y`, `yd`, `ydd`, `goal`, `start`,
/// `goal_target`, `tau`, `t`, `phase`, `alpha_g` may be read and written as for any DMP.
/// DOFs 3–5 are the orientation's internal coordinates: do not write them; set
/// `goal_orientation` (a jump) or `goal_orientation_target` with `state.alpha_g` (the
/// goal filter on the sphere) instead. After [`PoseDmp::step`] the outputs
/// `orientation`, `angular_velocity` and `angular_acceleration` belong to `t + dt`.
#[derive(Debug, Clone)]
pub struct PoseState {
    /// The 6-DOF state (position DOFs 0–2, orientation coordinates 3–5).
    pub state: State,
    /// Orientation `q` (output).
    pub orientation: Quaternion,
    /// Angular velocity `ω` in the fixed frame, rad/s (output).
    pub angular_velocity: [f64; 3],
    /// Angular acceleration `ω̇`, rad/s² (output).
    pub angular_acceleration: [f64; 3],
    /// Goal orientation (discrete) or anchor (rhythmic).
    pub goal_orientation: Quaternion,
    /// Target of the orientation goal filter (used when `state.alpha_g` is set): each step
    /// moves the goal along the great circle, `g ← slerp(g, g0, 1 − e^{−α_g dt/τ})`
    /// (eq. 2.15 on the sphere).
    pub goal_orientation_target: Quaternion,
    /// Start orientation (discrete: the goal-offset scaling of the forcing term).
    pub start_orientation: Quaternion,
    frame: Frame,
    ct: Vec<f64>,
}

impl PoseState {
    /// Position.
    pub fn position(&self) -> &[f64] {
        self.state.y.get(..3).unwrap_or(&[])
    }
    /// Linear velocity.
    pub fn velocity(&self) -> &[f64] {
        self.state.yd.get(..3).unwrap_or(&[])
    }
    /// Linear acceleration.
    pub fn acceleration(&self) -> &[f64] {
        self.state.ydd.get(..3).unwrap_or(&[])
    }
    /// The pose `[x, y, z, qw, qx, qy, qz]`.
    pub fn pose(&self) -> [f64; 7] {
        let mut out = [0.0; 7];
        for (o, v) in out.iter_mut().zip(self.position()) {
            *o = *v;
        }
        for (o, v) in out.iter_mut().skip(3).zip(self.orientation.to_array()) {
            *o = v;
        }
        out
    }
}

/// Options of [`PoseDmp::rollout`]; `None` means the model's value.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PoseRolloutOptions {
    /// Step, s (default: the model's learning step).
    pub dt: Option<f64>,
    /// Duration, s (default: τ for discrete, two periods for rhythmic).
    pub duration: Option<f64>,
    /// Start pose (default: the learned one).
    pub start: Option<Pose>,
    /// Goal (discrete) or anchor (rhythmic) pose (default: the learned one).
    pub goal: Option<Pose>,
    /// Temporal scaling τ, s.
    pub tau: Option<f64>,
    /// Rhythmic amplitude `r` of position and orientation (default 1).
    pub amplitude: Option<f64>,
    /// Integrator (default: the model's).
    pub integrator: Option<Integrator>,
}

/// A pose rollout: `P` samples of position, orientation and their derivatives.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PoseTrajectory {
    /// Names of the three position columns.
    pub names: Vec<String>,
    /// Times, s.
    pub t: Vec<f64>,
    /// Positions, `P × 3`.
    pub position: Vec<f64>,
    /// Linear velocities, `P × 3`.
    pub velocity: Vec<f64>,
    /// Linear accelerations, `P × 3`.
    pub acceleration: Vec<f64>,
    /// Orientations `(w, x, y, z)`, `P × 4`, unit.
    pub orientation: Vec<f64>,
    /// Angular velocities, `P × 3`, rad/s.
    pub angular_velocity: Vec<f64>,
    /// Angular accelerations, `P × 3`, rad/s².
    pub angular_acceleration: Vec<f64>,
}

impl crate::trajectory::Recording for PoseTrajectory {
    fn values_per_sample(&self) -> usize {
        20
    }
    fn first_non_finite(&self) -> Option<f64> {
        use crate::trajectory::first_bad_row;
        self.parts()
            .into_iter()
            .filter_map(|(v, w)| first_bad_row(&self.t, v, w))
            .reduce(f64::min)
    }
}

impl PoseTrajectory {
    /// An empty trajectory with the position names `names` and room for `rows` samples.
    pub fn with_capacity(names: &[String], rows: usize) -> Self {
        PoseTrajectory {
            names: names.to_vec(),
            t: Vec::with_capacity(rows),
            position: Vec::with_capacity(3 * rows),
            velocity: Vec::with_capacity(3 * rows),
            acceleration: Vec::with_capacity(3 * rows),
            orientation: Vec::with_capacity(4 * rows),
            angular_velocity: Vec::with_capacity(3 * rows),
            angular_acceleration: Vec::with_capacity(3 * rows),
        }
    }
    /// Appends the sample of `st` at time `t`.
    pub fn push(&mut self, t: f64, st: &PoseState) {
        self.t.push(t);
        self.position.extend_from_slice(st.position());
        self.velocity.extend_from_slice(st.velocity());
        self.acceleration.extend_from_slice(st.acceleration());
        self.orientation
            .extend_from_slice(&st.orientation.to_array());
        self.angular_velocity
            .extend_from_slice(&st.angular_velocity);
        self.angular_acceleration
            .extend_from_slice(&st.angular_acceleration);
    }
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// Whether there is no sample.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
    /// Orientation of sample `k` (identity past the end).
    pub fn quaternion(&self, k: usize) -> Quaternion {
        match self.orientation.get(4 * k..4 * k + 4) {
            Some(&[w, x, y, z]) => Quaternion::new(w, x, y, z),
            _ => Quaternion::IDENTITY,
        }
    }
    /// The column names of [`PoseTrajectory::to_trajectory`]: position, `qw … qz`,
    /// position `_d`, `_dd`, `wx … wz`, `wx_d … wz_d`.
    pub fn columns(&self) -> Vec<String> {
        let mut c: Vec<String> = self.names.clone();
        c.extend(QUATERNION_COLUMNS.iter().map(|s| s.to_string()));
        c.extend(self.names.iter().map(|n| alloc::format!("{n}_d")));
        c.extend(self.names.iter().map(|n| alloc::format!("{n}_dd")));
        c.extend(ANGULAR_COLUMNS.iter().map(|s| s.to_string()));
        c.extend(ANGULAR_COLUMNS.iter().map(|n| alloc::format!("{n}_d")));
        c
    }
    /// The sample-major arrays in the order of [`PoseTrajectory::columns`], with their widths.
    fn parts(&self) -> [(&[f64], usize); 6] {
        [
            (&self.position, 3),
            (&self.orientation, 4),
            (&self.velocity, 3),
            (&self.acceleration, 3),
            (&self.angular_velocity, 3),
            (&self.angular_acceleration, 3),
        ]
    }
    /// All columns of [`PoseTrajectory::columns`] (19 besides `t`) as a [`Trajectory`] of
    /// positions only (for writing CSV).
    pub fn to_trajectory(&self) -> Trajectory {
        let p = self.len();
        let mut y = Vec::with_capacity(20 * p);
        let parts = self.parts();
        for k in 0..p {
            for (v, w) in parts {
                match v.get(w * k..w * k + w) {
                    Some(row) => y.extend_from_slice(row),
                    None => y.extend(core::iter::repeat_n(0.0, w)),
                }
            }
        }
        Trajectory {
            names: self.columns(),
            t: self.t.clone(),
            y,
            yd: None,
            ydd: None,
        }
    }
}

/// Errors of a reproduction against a demonstration ([`PoseDmp::reproduction_error`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseError {
    /// RMSE of the position (Euclidean distance), in the position's unit.
    pub position: f64,
    /// RMSE of the orientation: the angle between demonstrated and reproduced orientation,
    /// rad.
    pub orientation: f64,
    /// Largest orientation angle error, rad.
    pub orientation_max: f64,
}

/// A demonstration's orientations made unit and continuous (`q_k · q_{k−1} ≥ 0`, docs/MODEL.md
/// §14), from columns 3–6 of a 7-DOF trajectory. Errors name the demonstration and sample.
pub fn continuous_quaternions(demo: &Trajectory, index: usize) -> Result<Vec<Quaternion>> {
    if demo.dims() != 7 {
        return Err(Error::demo(
            index,
            alloc::format!(
                "a pose demonstration has 7 columns (x, y, z, qw, qx, qy, qz), not {}",
                demo.dims()
            ),
        ));
    }
    let mut out: Vec<Quaternion> = Vec::with_capacity(demo.len());
    for (k, row) in demo.y.chunks_exact(7).enumerate() {
        let q = match row.get(3..7) {
            Some(&[w, x, y, z]) => Quaternion::new(w, x, y, z),
            _ => Quaternion::IDENTITY,
        };
        let q = q.unit("orientation").map_err(|e| {
            let msg = match e {
                Error::Data(m) => m,
                other => other.to_string(),
            };
            let cols: Vec<&str> = demo.names.iter().skip(3).map(String::as_str).collect();
            let cols = if cols.len() == 4 {
                cols.join(", ")
            } else {
                QUATERNION_COLUMNS.join(", ")
            };
            // samples counted from 1, as Trajectory::validate does
            Error::demo(
                index,
                alloc::format!(
                    "sample {} (t = {}), columns {cols}: {msg}",
                    k + 1,
                    t_of(demo, k)
                ),
            )
        })?;
        let q = match out.last() {
            Some(prev) if prev.dot(q) < 0.0 => -q,
            _ => q,
        };
        out.push(q);
    }
    Ok(out)
}

fn t_of(demo: &Trajectory, k: usize) -> String {
    crate::error::short(demo.t.get(k).copied().unwrap_or(f64::NAN))
}

/// The mean orientation of unit quaternions (the Karcher mean on the sphere, by a few
/// fixed-point iterations from the first; each sample taken in the mean's hemisphere).
fn mean_orientation(qs: &[Quaternion]) -> Quaternion {
    let Some(&first) = qs.first() else {
        return Quaternion::IDENTITY;
    };
    let mut m = first;
    let n = qs.len() as f64;
    for _ in 0..20 {
        let mut acc = [0.0; 3];
        for &q in qs {
            let r = m.conj() * q;
            let r = if r.w < 0.0 { -r } else { r };
            let l = r.log();
            for (a, v) in acc.iter_mut().zip(l) {
                *a += v / n;
            }
        }
        m = (m * Quaternion::exp(acc)).normalized();
        if norm3(acc) < 1e-15 {
            break;
        }
    }
    m
}

/// The 6-DOF learning demonstration (position, orientation coordinates) of one pose
/// demonstration, and its orientation part.
fn coordinates(
    demo: &Trajectory,
    index: usize,
    periodic: bool,
    rotation_scaled: bool,
) -> Result<(Trajectory, Orientation)> {
    let qs = continuous_quaternions(demo, index)?;
    let (Some(&q0), Some(&qn)) = (qs.first(), qs.last()) else {
        return Err(Error::demo(index, "no samples"));
    };
    let goal = if periodic { mean_orientation(&qs) } else { qn };
    // the chain in the goal's hemisphere (a global sign change keeps it continuous)
    let flip = if goal.dot(q0) < 0.0 && periodic {
        -1.0
    } else {
        1.0
    };
    let mut errors: Vec<[f64; 3]> = qs
        .iter()
        .map(|&q| {
            let q = if flip < 0.0 { -q } else { q };
            (goal.conj() * q).to_rotation_vector()
        })
        .collect();
    let range = errors.iter().map(|e| norm3(*e)).fold(0.0, f64::max);
    if range <= ZERO_ERROR {
        // an orientation that does not turn (to rounding): a constant DOF, zero weights
        errors.iter_mut().for_each(|e| *e = [0.0; 3]);
    }
    let e0 = errors.first().copied().unwrap_or([0.0; 3]);
    if rotation_scaled && range > ZERO_ERROR && norm3(e0) <= ZERO_ERROR * (1.0 + range) {
        return Err(Error::demo(
            index,
            alloc::format!(
                "the orientation ends where it starts (start→goal rotation {} rad) but turns \
                 up to {} rad in between: the goal-offset scaling (eq. 2.3) cannot scale it; \
                 learn with the amplitude scaling (eq. 2.19; CLI --scaling amplitude)",
                crate::error::short(norm3(e0)),
                crate::error::short(range)
            ),
        ));
    }
    let o = Orientation::new(q0, goal, e0, rotation_scaled)?;
    let frame = o.frame_with(q0, goal, e0);
    let mut y = Vec::with_capacity(6 * demo.len());
    for (row, e) in demo.y.chunks_exact(7).zip(&errors) {
        y.extend_from_slice(row.get(..3).unwrap_or(&[0.0; 3]));
        let u = frame.coords_of(*e);
        y.extend_from_slice(&u);
    }
    let mut names: Vec<String> = demo.names.iter().take(3).cloned().collect();
    while names.len() < 3 {
        names.push(
            ["x", "y", "z"]
                .get(names.len())
                .copied()
                .unwrap_or("x")
                .into(),
        );
    }
    names.extend(ORIENTATION_DOFS.iter().map(|s| s.to_string()));
    Ok((
        Trajectory {
            names,
            t: demo.t.clone(),
            y,
            yd: None,
            ydd: None,
        },
        o,
    ))
}

/// Learning of the 6-DOF system for one canonical system.
fn learn_pose<C: CanonicalSystem, B: Basis>(
    demos: &[Trajectory],
    o: &LearnOptions,
    periodic: bool,
    learn: impl Fn(&[Trajectory], &LearnOptions) -> Result<Dmp<C, B>>,
) -> Result<PoseDmp<C, B>> {
    if o.trim {
        return Err(Error::NotApplicable {
            option: "trim",
            reason: "a pose DMP learns the whole demonstration (trim it before learning)",
        });
    }
    let scale = if periodic {
        ForcingScale::Amplitude
    } else {
        o.scaling.unwrap_or(ForcingScale::GoalOffset)
    };
    if scale == ForcingScale::NormalizedGoalOffset {
        return Err(Error::NotApplicable {
            option: "scaling",
            reason: "a pose DMP scales by the goal offset (eq. 2.3, the start→goal rotation) \
                     or the amplitude (eq. 2.19), not eq. 2.18",
        });
    }
    if demos.is_empty() {
        return Err(Error::Data("no demonstration given".into()));
    }
    let rotation_scaled = scale == ForcingScale::GoalOffset;
    let mut six = Vec::with_capacity(demos.len());
    let mut first = None;
    for (i, d) in demos.iter().enumerate() {
        d.validate().map_err(|e| e.for_demo(i))?;
        let (tr, or) = coordinates(d, i, periodic, rotation_scaled)?;
        six.push(tr);
        first.get_or_insert(or);
    }
    let orientation = first.ok_or_else(|| Error::Data("no demonstration given".into()))?;
    let dmp = learn(&six, o)?;
    Ok(PoseDmp {
        dmp,
        orientation,
        periodic,
    })
}

impl CartesianDmp {
    /// Learns a discrete pose DMP from demonstrations with 7 columns
    /// `x, y, z, qw, qx, qy, qz` (any position names; the quaternion scalar first, made
    /// unit and sign-continuous here). Options as for [`crate::DiscreteDmp::learn`]; the
    /// scaling may be the goal offset (default) or the amplitude; `trim` does not apply.
    pub fn learn(demos: &[Trajectory], o: &LearnOptions) -> Result<Self> {
        learn_pose(demos, o, false, crate::DiscreteDmp::learn)
    }
}

impl RhythmicCartesianDmp {
    /// Learns a rhythmic pose DMP (wiping, stirring) from 7-column demonstrations; the
    /// anchor orientation is the demonstration's mean orientation, the period as for
    /// [`crate::RhythmicDmp::learn`].
    pub fn learn(demos: &[Trajectory], o: &LearnOptions) -> Result<Self> {
        learn_pose(demos, o, true, crate::RhythmicDmp::learn)
    }
}

impl<C: CanonicalSystem, B: Basis> PoseDmp<C, B> {
    /// A pose DMP from its 6-DOF system and orientation part (model files); `periodic`
    /// for a rhythmic canonical system.
    pub fn from_parts(dmp: Dmp<C, B>, orientation: Orientation, periodic: bool) -> Result<Self> {
        if dmp.dims() != 6 {
            return Err(Error::dim(
                "pose DMP DOFs (3 position + 3 orientation)",
                6,
                dmp.dims(),
            ));
        }
        if orientation.rotation_scaled() != (dmp.scale() == ForcingScale::GoalOffset) {
            return Err(Error::Model(
                "orientation: the start→goal rotation frame belongs to goal-offset scaling".into(),
            ));
        }
        // a zero start error is a movement that does not turn: its orientation coordinates
        // start at 0 (learned so, docs/MODEL.md §14); any other start contradicts it
        let turns = dmp
            .y0()
            .get(3..)
            .unwrap_or(&[])
            .iter()
            .any(|v| v.abs() > ZERO_ERROR);
        if orientation.rotation_scaled() && norm3(orientation.start_error) == 0.0 && turns {
            return Err(Error::Model(
                "orientation: a goal-offset-scaled pose model needs a non-zero start_error \
                 (its orientation coordinates do not start at 0: the movement turns)"
                    .into(),
            ));
        }
        if dmp.scale() == ForcingScale::NormalizedGoalOffset {
            return Err(Error::Model(
                "a pose model scales by the goal offset or the amplitude".into(),
            ));
        }
        Ok(PoseDmp {
            dmp,
            orientation,
            periodic,
        })
    }

    /// The underlying 6-DOF DMP (position DOFs 0–2, orientation coordinates 3–5).
    pub fn dmp(&self) -> &Dmp<C, B> {
        &self.dmp
    }
    /// The orientation part.
    pub fn orientation(&self) -> &Orientation {
        &self.orientation
    }
    /// Names of the three position DOFs.
    pub fn position_names(&self) -> &[String] {
        self.dmp.names().get(..3).unwrap_or(&[])
    }
    /// Learned τ, s.
    pub fn tau(&self) -> f64 {
        self.dmp.tau()
    }
    /// Learning (default rollout) step, s.
    pub fn dt(&self) -> f64 {
        self.dmp.dt()
    }
    /// Kernels per DOF.
    pub fn n_basis(&self) -> usize {
        self.dmp.n_basis()
    }
    /// Whether the canonical system is periodic.
    pub fn is_rhythmic(&self) -> bool {
        self.periodic
    }
    /// The learned start pose.
    pub fn start_pose(&self) -> Pose {
        Pose {
            position: first3(self.dmp.y0()),
            orientation: self.orientation.start,
        }
    }
    /// The learned goal (discrete) or anchor (rhythmic) pose.
    pub fn goal_pose(&self) -> Pose {
        Pose {
            position: first3(self.dmp.goal()),
            orientation: self.orientation.goal,
        }
    }

    /// The state at the start of the learned movement; the only allocation of a run.
    pub fn start(&self) -> PoseState {
        let frame = self.orientation.frame_with(
            self.orientation.start,
            self.orientation.goal,
            self.orientation.start_error,
        );
        let mut st = PoseState {
            state: self.dmp.start(),
            orientation: self.orientation.start,
            angular_velocity: [0.0; 3],
            angular_acceleration: [0.0; 3],
            goal_orientation: self.orientation.goal,
            goal_orientation_target: self.orientation.goal,
            start_orientation: self.orientation.start,
            frame,
            ct: vec![0.0; 6],
        };
        self.refresh_outputs(&mut st);
        st
    }

    /// Puts `st` at the start of a movement with the start, goal, τ and amplitude of `o`
    /// (each `None`: the model's), filters off. On error `st` is unchanged.
    pub fn start_at(&self, st: &mut PoseState, o: &PoseRolloutOptions) -> Result<()> {
        let start = match &o.start {
            Some(p) => check_pose(p, "start")?,
            None => self.start_pose(),
        };
        let goal = match &o.goal {
            Some(p) => check_pose(p, "goal")?,
            None => self.goal_pose(),
        };
        if let Some(a) = o.amplitude {
            crate::error::finite_all("amplitude", &[a])?;
            if !self.is_rhythmic() && self.dmp.scale() != ForcingScale::Amplitude {
                return Err(Error::NotApplicable {
                    option: "amplitude",
                    reason: "applies to rhythmic pose DMPs and to discrete ones learned with \
                             the amplitude scaling",
                });
            }
        }
        let frame = self.orientation.frame(start.orientation, goal.orientation);
        let u0 = frame.coords_of(frame.e0);
        let y0 = self.dmp.y0();
        let learned_goal = self.dmp.goal();
        let mut s = Vec::with_capacity(6);
        s.extend_from_slice(&start.position);
        s.extend_from_slice(&u0);
        let mut g = Vec::with_capacity(6);
        g.extend_from_slice(&goal.position);
        // the orientation coordinates' goal (anchor) stays the learned one (0 for discrete)
        g.extend_from_slice(learned_goal.get(3..6).unwrap_or(&[0.0; 3]));
        let amplitude = o.amplitude.map(|a| {
            let mut v = self.dmp.amplitude().to_vec();
            v.iter_mut().for_each(|x| *x *= a);
            v
        });
        let ro = RolloutOptions {
            start: Some(s),
            goal: Some(g),
            tau: o.tau,
            amplitude,
            ..Default::default()
        };
        let mut inner = st.state.clone();
        self.dmp.start_at(&mut inner, &ro)?;
        // the orientation coordinates' forcing scale stays the learned one, and so does
        // their scaled velocity z = τ u̇ (the start velocity rotates and scales with P)
        let yd0 = self.dmp.start_velocity();
        let tau_l = self.dmp.tau();
        for j in 3..6 {
            if let (Some(sv), Some(&v)) = (inner.start.get_mut(j), y0.get(j)) {
                *sv = v;
            }
            if let (Some(z), Some(&v)) = (inner.z.get_mut(j), yd0.get(j)) {
                *z = v * tau_l;
            }
        }
        self.dmp.evaluate(&mut inner, &Coupling::default())?;
        if st.ct.len() != 6 {
            st.ct = vec![0.0; 6];
        }
        st.state = inner;
        st.frame = frame;
        st.goal_orientation = goal.orientation;
        st.goal_orientation_target = goal.orientation;
        st.start_orientation = start.orientation;
        self.refresh_outputs(st);
        Ok(())
    }

    /// The orientation outputs of `st` from its coordinates.
    pub(crate) fn refresh_outputs(&self, st: &mut PoseState) {
        let get = |v: &[f64]| first3(v.get(3..6).unwrap_or(&[0.0; 3]));
        let (q, w, wd) = st
            .frame
            .outputs(get(&st.state.y), get(&st.state.yd), get(&st.state.ydd));
        st.orientation = Quaternion::from_array(q);
        st.angular_velocity = w;
        st.angular_acceleration = wd;
    }

    /// Re-expresses the orientation of `st` in the frame of its current goal and start
    /// orientation (after either changed): the orientation and angular velocity stay, the
    /// error and its rate are measured from the new goal (Koutras & Doulgeri's state).
    /// `tau` is the τ the step used (a coupling term's factor included), so that `u̇ = z/τ`
    /// and `ü` match the step's.
    fn reframe(&self, st: &mut PoseState, tau: f64) -> Result<()> {
        let goal = st.goal_orientation.unit_rt("goal orientation")?;
        let start = st.start_orientation.unit_rt("start orientation")?;
        let old = st.frame;
        let u = first3(st.state.y.get(3..6).unwrap_or(&[0.0; 3]));
        let e_old = old.error_of(u);
        let q = old.goal * Quaternion::exp(scale3(0.5, e_old));
        // τ ω of the current state, from z = τ u̇ (not the last output, a step old, nor
        // u̇, which a τ factor of the step scaled)
        let z_old = first3(st.state.z.get(3..6).unwrap_or(&[0.0; 3]));
        let w = old.goal.rotate(left_jacobian(e_old, old.error_of(z_old)));
        self.place_orientation(st, (goal, start), q, w, e_old, tau)
    }

    /// Puts orientation `q` and `τ ω` (`w`, fixed frame) into `st` as coordinates of the
    /// frame of `goal` and `start`: the error `2 log(ḡ ∗ q)` on the branch nearest `e_old`,
    /// its rate by the inverse left Jacobian; then evaluates `ÿ` at the step's `tau`. On an
    /// error the state is unchanged.
    fn place_orientation(
        &self,
        st: &mut PoseState,
        (goal, start): (Quaternion, Quaternion),
        q: Quaternion,
        w: [f64; 3],
        e_old: [f64; 3],
        tau: f64,
    ) -> Result<()> {
        let r = goal.conj() * q;
        let (e1, e2) = (r.to_rotation_vector(), (-r).to_rotation_vector());
        let dist = |e: [f64; 3]| norm3([e[0] - e_old[0], e[1] - e_old[1], e[2] - e_old[2]]);
        let mut e = if dist(e1) <= dist(e2) { e1 } else { e2 };
        if norm3(e) > 2.0 * PI - 0.5 {
            e = if norm3(e1) <= norm3(e2) { e1 } else { e2 };
        }
        let ed = left_jacobian_inverse(e, goal.conj().rotate(w));
        let frame = self.orientation.frame(start, goal);
        let (u, zu) = (frame.coords_of(e), frame.coords_of(ed));
        // what this changes, kept in arrays (no allocation) to restore it on an error
        let six = |v: &[f64]| -> [f64; 6] {
            let mut a = [0.0; 6];
            a.iter_mut().zip(v).for_each(|(o, x)| *o = *x);
            a
        };
        let saved = (
            six(&st.state.y),
            six(&st.state.z),
            six(&st.state.yd),
            six(&st.state.ydd),
            st.frame,
        );
        for (j, (uj, zj)) in (3..6).zip(u.iter().zip(zu)) {
            if let (Some(y), Some(z)) = (st.state.y.get_mut(j), st.state.z.get_mut(j)) {
                *y = *uj;
                *z = zj;
            }
        }
        st.frame = frame;
        let tau0 = core::mem::replace(&mut st.state.tau, tau);
        let r = self.dmp.evaluate(&mut st.state, &Coupling::default());
        st.state.tau = tau0;
        let put = |v: &mut [f64], a: &[f64; 6], n: usize| {
            v.iter_mut().zip(a).take(n).for_each(|(o, x)| *o = *x);
        };
        if r.is_err() {
            put(&mut st.state.y, &saved.0, 6);
            put(&mut st.state.z, &saved.1, 6);
            st.frame = saved.4;
        }
        // the position's velocity and acceleration keep their step's τ and coupling (all
        // six after an error)
        let n = if r.is_err() { 6 } else { 3 };
        put(&mut st.state.yd, &saved.2, n);
        put(&mut st.state.ydd, &saved.3, n);
        r
    }

    /// Closed loop: puts a measured position and velocity (3 values each), orientation
    /// (unit quaternion `[w, x, y, z]`, either sign) and angular velocity (rad/s, fixed
    /// frame) into `st`; the phase, time and goal stay and the next step integrates from
    /// them. Handing back the state's own outputs changes it by rounding only
    /// (`tests/pose.rs`). Allocation-free; on an error (a length, a value that is not
    /// finite, a zero quaternion) the state is unchanged.
    pub fn set_measured(
        &self,
        st: &mut PoseState,
        (position, velocity): (&[f64], &[f64]),
        orientation: [f64; 4],
        angular_velocity: [f64; 3],
    ) -> Result<()> {
        if st.state.dims() != 6 {
            return Err(Error::ForeignState);
        }
        for (what, v) in [
            ("measured position", position),
            ("measured velocity", velocity),
        ] {
            if v.len() != 3 {
                return Err(Error::dim(what, 3, v.len()));
            }
            crate::error::finite_all(what, v)?;
        }
        crate::error::finite_all("measured angular velocity", &angular_velocity)?;
        let q = Quaternion::from_array(orientation).unit_rt("measured orientation")?;
        let goal = st.goal_orientation.unit_rt("goal orientation")?;
        let start = st.start_orientation.unit_rt("start orientation")?;
        let u = first3(st.state.y.get(3..6).unwrap_or(&[0.0; 3]));
        let e_old = st.frame.error_of(u);
        let tau = st.state.tau;
        let saved_y = first3(&st.state.y);
        let saved_z = first3(&st.state.z);
        let saved_yd = first3(&st.state.yd);
        for j in 0..3 {
            if let (Some(y), Some(z), Some(yd), Some(&p), Some(&v)) = (
                st.state.y.get_mut(j),
                st.state.z.get_mut(j),
                st.state.yd.get_mut(j),
                position.get(j),
                velocity.get(j),
            ) {
                (*y, *yd, *z) = (p, v, tau * v);
            }
        }
        let w = scale3(tau, angular_velocity);
        let r = self.place_orientation(st, (goal, start), q, w, e_old, tau);
        if r.is_err() {
            for (v, saved) in [
                (&mut st.state.y, saved_y),
                (&mut st.state.z, saved_z),
                (&mut st.state.yd, saved_yd),
            ] {
                v.iter_mut().zip(saved).for_each(|(o, x)| *o = x);
            }
            return r;
        }
        self.refresh_outputs(st);
        Ok(())
    }

    /// One step of `dt` seconds without coupling (see [`PoseDmp::step_coupled`]).
    pub fn step(&self, st: &mut PoseState, dt: f64) -> Result<()> {
        self.step_coupled(st, dt, &mut [])
    }

    /// One step of `dt` seconds with coupling terms that see the position (3 DOFs): their
    /// `C_t` drives the position, their `C_c` and `τ` factor the shared phase and both
    /// transformation systems. Allocation-free; an error leaves the state unchanged
    /// (except a coupling term's own state, which has advanced).
    pub fn step_coupled(
        &self,
        st: &mut PoseState,
        dt: f64,
        terms: &mut [&mut dyn CouplingTerm],
    ) -> Result<()> {
        self.step_coupled_with(st, dt, terms, self.dmp.integrator())
    }

    /// [`PoseDmp::step_coupled`] with an explicit integrator.
    pub fn step_coupled_with(
        &self,
        st: &mut PoseState,
        dt: f64,
        terms: &mut [&mut dyn CouplingTerm],
        integrator: Integrator,
    ) -> Result<()> {
        if st.ct.len() != 6 || st.state.dims() != 6 {
            return Err(Error::ForeignState);
        }
        // (the 6-DOF step checks dt and τ too; here first where a reframe or a coupling
        // term would use them)
        let same = st.frame.same(st.goal_orientation, st.start_orientation);
        if !same || !terms.is_empty() {
            positive("dt", dt)?;
            positive("tau", st.state.tau)?;
        }
        if !same {
            self.reframe(st, st.state.tau)?;
        }
        if let Some(alpha) = st.state.alpha_g {
            st.goal_orientation_target
                .unit_rt("goal orientation target")?;
            crate::error::finite_all("alpha_g", &[alpha])?;
        }
        let mut ct = core::mem::take(&mut st.ct);
        let (mut cc, mut factor) = (0.0, 1.0);
        // without terms the coupling is zero: the 6-DOF step runs uncoupled
        let coupled = !terms.is_empty();
        if coupled {
            ct.iter_mut().for_each(|v| *v = 0.0);
            let s = &st.state;
            let (Some(y), Some(yd), Some(ydd), Some(goal)) =
                (s.y.get(..3), s.yd.get(..3), s.ydd.get(..3), s.goal.get(..3))
            else {
                st.ct = ct;
                return Err(Error::ForeignState);
            };
            let cx = Context {
                t: s.t,
                tau: s.tau,
                phase: s.phase,
                y,
                yd,
                ydd,
                goal,
            };
            if let Some(c3) = ct.get_mut(..3) {
                for term in terms.iter_mut() {
                    cc += term.coupling(&cx, c3);
                    factor *= term.tau_factor(&cx);
                }
            }
            for term in terms.iter_mut() {
                term.advance(&cx, dt);
            }
        }
        let tau0 = st.state.tau;
        st.state.tau = tau0 * factor;
        let c = Coupling {
            ct: if coupled { &ct } else { &[] },
            cc,
        };
        let r = self.dmp.step_with(&mut st.state, dt, &c, integrator);
        let tau_step = st.state.tau;
        st.state.tau = tau0;
        st.ct = ct;
        r?;
        // only the goal filter moves the goal orientation within the step
        if let Some(alpha) = st.state.alpha_g {
            let k = 1.0 - crate::kernels::exp_nonpositive(-(alpha * dt / tau_step).abs());
            let target = st.goal_orientation_target.normalized();
            if st.goal_orientation.angle_to(target) > 0.0 {
                st.goal_orientation = st.goal_orientation.slerp(target, k);
            }
            if !st.frame.same(st.goal_orientation, st.start_orientation) {
                self.reframe(st, tau_step)?;
            }
        }
        self.refresh_outputs(st);
        Ok(())
    }

    /// The whole movement with options `o` (the batched rollout of the 6-DOF system, then
    /// the orientation outputs of every sample).
    pub fn rollout(&self, o: &PoseRolloutOptions) -> Result<PoseTrajectory> {
        let mut st = self.start();
        self.start_at(&mut st, o)?;
        let ro = RolloutOptions {
            dt: o.dt,
            duration: o.duration,
            integrator: o.integrator,
            ..Default::default()
        };
        let mut six = Trajectory {
            names: Vec::new(),
            t: Vec::new(),
            y: Vec::new(),
            yd: None,
            ydd: None,
        };
        self.dmp
            .rollout_batched_from(&mut st.state, &ro, &mut six)?;
        let frame = st.frame;
        let p = six.t.len();
        let mut out = PoseTrajectory {
            names: self.position_names().to_vec(),
            t: six.t,
            position: Vec::with_capacity(3 * p),
            velocity: Vec::with_capacity(3 * p),
            acceleration: Vec::with_capacity(3 * p),
            orientation: Vec::with_capacity(4 * p),
            angular_velocity: Vec::with_capacity(3 * p),
            angular_acceleration: Vec::with_capacity(3 * p),
        };
        let empty: Vec<f64> = Vec::new();
        let yd = six.yd.as_ref().unwrap_or(&empty);
        let ydd = six.ydd.as_ref().unwrap_or(&empty);
        for k in 0..p {
            let row = |v: &[f64], a: usize| first3(v.get(6 * k + a..6 * k + a + 3).unwrap_or(&[]));
            out.position.extend_from_slice(&row(&six.y, 0));
            out.velocity.extend_from_slice(&row(yd, 0));
            out.acceleration.extend_from_slice(&row(ydd, 0));
            let (q, w, wd) = frame.outputs(row(&six.y, 3), row(yd, 3), row(ydd, 3));
            out.orientation.extend_from_slice(&q);
            out.angular_velocity.extend_from_slice(&w);
            out.angular_acceleration.extend_from_slice(&wd);
        }
        crate::trajectory::finite(out, "pose rollout")
    }

    /// A rollout by [`PoseDmp::step_coupled`], with `before_step(k, state)` before step `k`
    /// (to move the goal, feed a coupling term, …).
    pub fn rollout_with(
        &self,
        o: &PoseRolloutOptions,
        terms: &mut [&mut dyn CouplingTerm],
        before_step: impl FnMut(usize, &mut PoseState),
    ) -> Result<PoseTrajectory> {
        let mut st = self.start();
        self.start_at(&mut st, o)?;
        let ro = RolloutOptions {
            dt: o.dt,
            duration: o.duration,
            integrator: o.integrator,
            ..Default::default()
        };
        let (dt, steps, integrator) = self.dmp.rollout_plan(&st.state, &ro, 20)?;
        crate::Motion::rollout_from(
            self,
            &mut st,
            dt,
            steps,
            Some(integrator),
            terms,
            before_step,
        )
    }

    /// Position RMSE and orientation angle errors of the default rollout against a
    /// 7-column demonstration, on the demonstration's samples within the rollout (the
    /// rollout linearly interpolated in position, by slerp in orientation).
    pub fn reproduction_error(&self, demo: &Trajectory) -> Result<PoseError> {
        let qs = continuous_quaternions(demo, 0)?;
        let roll = self.rollout(&PoseRolloutOptions::default())?;
        pose_error(demo, &qs, &roll)
    }
}

/// Errors of `roll` against a demonstration (`qs` its unit quaternions).
fn pose_error(demo: &Trajectory, qs: &[Quaternion], roll: &PoseTrajectory) -> Result<PoseError> {
    let t0 = demo.t.first().copied().unwrap_or(0.0);
    let (mut sp, mut so, mut worst, mut n) = (0.0, 0.0, 0.0f64, 0usize);
    let dt = match (roll.t.first(), roll.t.get(1)) {
        (Some(a), Some(b)) => b - a,
        _ => return Err(Error::Data("the rollout has fewer than 2 samples".into())),
    };
    let last = roll.len().saturating_sub(1);
    for (k, (&t, q)) in demo.t.iter().zip(qs).enumerate() {
        let s = (t - t0) / dt;
        if s > last as f64 + 1e-9 {
            break;
        }
        let i = (libm::floor(s) as usize).min(last.saturating_sub(1));
        let w = (s - i as f64).clamp(0.0, 1.0);
        let pa = roll.position.get(3 * i..3 * i + 3).unwrap_or(&[]);
        let pb = roll.position.get(3 * i + 3..3 * i + 6).unwrap_or(pa);
        let py = demo.y.get(7 * k..7 * k + 3).unwrap_or(&[]);
        for ((a, b), y) in pa.iter().zip(pb).zip(py) {
            let e = a + w * (b - a) - y;
            sp += e * e;
        }
        let qr = roll.quaternion(i).slerp(roll.quaternion(i + 1), w);
        let ang = qr.angle_to(*q);
        so += ang * ang;
        worst = worst.max(ang);
        n += 1;
    }
    if n == 0 {
        return Err(Error::Data("no common samples".into()));
    }
    Ok(PoseError {
        position: libm::sqrt(sp / n as f64),
        orientation: libm::sqrt(so / n as f64),
        orientation_max: worst,
    })
}

fn check_pose(p: &Pose, what: &'static str) -> Result<Pose> {
    crate::error::finite_all(what, &p.position)?;
    Ok(Pose {
        position: p.position,
        orientation: p.orientation.unit(what)?,
    })
}

fn first3(v: &[f64]) -> [f64; 3] {
    match v {
        [a, b, c, ..] => [*a, *b, *c],
        _ => [0.0; 3],
    }
}

impl<C: CanonicalSystem, B: Basis> crate::Motion for PoseDmp<C, B> {
    type State = PoseState;
    type Trajectory = PoseTrajectory;
    fn start(&self) -> crate::error::Result<PoseState> {
        Ok(PoseDmp::start(self))
    }
    fn step_with(
        &self,
        st: &mut PoseState,
        dt: f64,
        terms: &mut [&mut dyn crate::coupling::CouplingTerm],
        integrator: Option<crate::integrate::Integrator>,
    ) -> crate::error::Result<()> {
        let integrator = integrator.unwrap_or(self.dmp().integrator());
        self.step_coupled_with(st, dt, terms, integrator)
    }
    fn time(st: &PoseState) -> f64 {
        st.state.t
    }
    fn position(st: &PoseState) -> &[f64] {
        st.position()
    }
    fn velocity(st: &PoseState) -> &[f64] {
        st.velocity()
    }
    fn acceleration(st: &PoseState) -> &[f64] {
        st.acceleration()
    }
    fn recording(&self, rows: usize) -> PoseTrajectory {
        PoseTrajectory::with_capacity(self.position_names(), rows)
    }
    fn record(st: &PoseState, t: f64, out: &mut PoseTrajectory) {
        out.push(t, st);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fd<F: Fn(f64) -> [f64; 3]>(f: F, t: f64, h: f64) -> [f64; 3] {
        let (a, b) = (f(t + h), f(t - h));
        [
            (a[0] - b[0]) / (2.0 * h),
            (a[1] - b[1]) / (2.0 * h),
            (a[2] - b[2]) / (2.0 * h),
        ]
    }

    /// A smooth rotation-vector path and its derivatives.
    fn path(t: f64) -> [f64; 3] {
        [
            0.3 + 1.2 * t * t,
            -0.5 * t + 0.2 * libm::sin(3.0 * t),
            0.8 * t,
        ]
    }

    #[test]
    fn jacobian_gives_the_angular_velocity_and_acceleration() {
        for &t in &[0.0, 0.3, 0.9, 1.6] {
            let h = 1e-5;
            let v = path(t);
            let vd = fd(path, t, h);
            let vdd = fd(|s| fd(path, s, 1e-4), t, 1e-4);
            // ω from the quaternion: 2 q̇ q̄
            let q = |s: f64| Quaternion::from_rotation_vector(path(s));
            let dq = {
                let (a, b) = (q(t + h), q(t - h));
                Quaternion::new(
                    (a.w - b.w) / (2.0 * h),
                    (a.x - b.x) / (2.0 * h),
                    (a.y - b.y) / (2.0 * h),
                    (a.z - b.z) / (2.0 * h),
                )
            };
            let w_fd = (dq * q(t).conj()).vector().map(|x| 2.0 * x);
            let w = left_jacobian(v, vd);
            for (a, b) in w.iter().zip(&w_fd) {
                assert!((a - b).abs() < 1e-8, "ω {w:?} vs {w_fd:?} at {t}");
            }
            let omega = |s: f64| left_jacobian(path(s), fd(path, s, 1e-5));
            let wd_fd = fd(omega, t, 1e-4);
            let wd = left_jacobian_rate(v, vd, vdd);
            for (a, b) in wd.iter().zip(&wd_fd) {
                assert!((a - b).abs() < 1e-5, "ω̇ {wd:?} vs {wd_fd:?} at {t}");
            }
            let back = left_jacobian_inverse(v, w);
            for (a, b) in back.iter().zip(&vd) {
                assert!((a - b).abs() < 1e-12, "{back:?} {vd:?} at {t}");
            }
        }
    }

    #[test]
    fn series_and_closed_forms_agree() {
        // the closed forms, evaluated here below the switch (at 0.9 their cancellation costs
        // about 10⁻¹⁴, hence the tolerances)
        for t in [0.7f64, 0.9, 0.999_999] {
            let (s, c) = (t.sin(), t.cos());
            let want = [
                (1.0 - c) / (t * t),
                (t - s) / t.powi(3),
                (t * s - 2.0 * (1.0 - c)) / t.powi(4),
                (3.0 * s - t * c - 2.0 * t) / t.powi(5),
            ];
            let (a, b, da, db) = jacobian_coeffs(t);
            for (got, (w, tol)) in [a, b, da, db]
                .iter()
                .zip(want.iter().zip([1e-15, 1e-15, 1e-14, 1e-12]))
            {
                assert!((got - w).abs() < tol, "θ = {t}: {got} vs {w}");
            }
        }
        let (a, b, da, db) = jacobian_coeffs(0.0);
        assert!((a - 0.5).abs() < 1e-16 && (b - 1.0 / 6.0).abs() < 1e-16);
        assert!((da + 1.0 / 12.0).abs() < 1e-16 && (db + 1.0 / 60.0).abs() < 1e-16);
    }

    #[test]
    fn half_angle_series_match_sin_and_cos() {
        // both series converge to rounding below θ = 1 (the 11th term is < 10⁻²⁴)
        let [c, s] = &HALF_ANGLE;
        for i in 0..=1000 {
            let t = f64::from(i) / 1000.0 * 0.999_999_9;
            let p = Powers::new(t * t);
            let (cos_h, sinc_h) = (
                libm::cos(0.5 * t),
                if t == 0.0 {
                    0.5
                } else {
                    libm::sin(0.5 * t) / t
                },
            );
            assert!((p.estrin(c) - cos_h).abs() < 3e-16, "θ = {t}");
            assert!((p.estrin(s) - sinc_h).abs() < 3e-16, "θ = {t}");
        }
    }

    /// The readable form of [`Frame::outputs`]: quaternion rotations, the exponential and
    /// `jacobian_coeffs` each on their own, the product renormalised.
    fn outputs_reference(
        f: &Frame,
        u: [f64; 3],
        ud: [f64; 3],
        udd: [f64; 3],
    ) -> ([f64; 4], [f64; 3], [f64; 3]) {
        let err = |v: [f64; 3]| scale3(f.s, f.m.rotate(v));
        let (e, ed, edd) = (err(u), err(ud), err(udd));
        let q = (f.goal * Quaternion::exp(scale3(0.5, e))).normalized();
        let w = f.goal.rotate(left_jacobian(e, ed));
        let wd = f.goal.rotate(left_jacobian_rate(e, ed, edd));
        (q.to_array(), w, wd)
    }

    /// The fused outputs agree with the readable form to 4·10⁻¹⁵ (quaternion components)
    /// and 10⁻¹³ relative (ω, ω̇), at angles on both sides of the series' switch (θ = 1),
    /// the `sinc` switch (2·10⁻⁴), 0 and near 2π, for scaled and unscaled frames.
    #[test]
    fn fused_outputs_match_the_readable_form() {
        let g = Quaternion::from_axis_angle([0.3, -1.0, 0.4], 1.1).unwrap();
        let q0 = Quaternion::from_axis_angle([1.0, 0.2, 0.0], -0.6).unwrap() * g;
        let mut frames = Vec::new();
        for scaled in [false, true] {
            let o = Orientation::new(q0, g, (g.conj() * q0).to_rotation_vector(), scaled).unwrap();
            frames.push(o.frame(q0, g));
            let g2 = Quaternion::from_axis_angle([0.0, 0.0, 1.0], 2.5).unwrap();
            frames.push(o.frame(q0, g2));
        }
        let dir = unit3([0.4, -0.7, 0.55]).unwrap();
        let (ud, udd) = ([0.8, -1.3, 0.2], [-4.0, 2.5, 7.0]);
        let mut checked = 0;
        for f in &frames {
            for theta in [
                0.0, 1e-9, 1e-4, 1.999e-4, 2.001e-4, 0.3, 0.999_999, 1.0, 1.000_001, 2.0, 3.1, 5.0,
                6.2,
            ] {
                // u with |P u| = θ
                let u = scale3(theta / f.s, f.m.conj().rotate(dir));
                let (q, w, wd) = f.outputs(u, ud, udd);
                let (qr, wr, wdr) = outputs_reference(f, u, ud, udd);
                for (a, b) in q.iter().zip(&qr) {
                    assert!((a - b).abs() < 4e-15, "θ = {theta}: q {q:?} vs {qr:?}");
                }
                for (v, r) in [(w, wr), (wd, wdr)] {
                    let scale = 1.0 + norm3(r);
                    for (a, b) in v.iter().zip(&r) {
                        assert!((a - b).abs() < 1e-13 * scale, "θ = {theta}: {v:?} vs {r:?}");
                    }
                }
                assert!((Quaternion::from_array(q).norm() - 1.0).abs() < 1e-15);
                checked += 1;
            }
        }
        assert_eq!(checked, 4 * 13);
    }

    #[test]
    fn rotation_between_maps_a_onto_b() {
        let a = unit3([1.0, 2.0, 3.0]).unwrap();
        for b in [[0.0, 0.0, 1.0], [-1.0, -2.0, -3.0], [1.0, 2.0, 3.0]] {
            let b = unit3(b).unwrap();
            let r = rotation_between(a, b).rotate(a);
            for (x, y) in r.iter().zip(&b) {
                assert!((x - y).abs() < 1e-14);
            }
        }
    }
}

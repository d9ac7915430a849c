//! Unit quaternions for orientations (docs/MODEL.md §14, "Quaternions"): the library's own
//! small type, because the pose DMP's error lives on the unit sphere S³, where `q` and
//! `−q` have different logarithms, while nalgebra's `UnitQuaternion::ln` works on the
//! rotation group (it folds `−q` onto `q`) and `Quaternion::ln` loses small angles to its
//! `acos` (`tests/quaternion_nalgebra.rs` measures both). `From` converts to and from
//! nalgebra's `Quaternion` and `UnitQuaternion` without rounding.
//!
//! Conventions: scalar first, `q = (w, x, y, z)`; the Hamilton product; a unit quaternion
//! `q` rotates a vector `v` by `q v q̄`. The quaternion exponential of a pure quaternion
//! `(0, v)` is `exp(v) = (cos |v|, sin |v| v/|v|)`, and [`Quaternion::log`] is its inverse
//! on unit quaternions (`|log q| ∈ [0, π]`). The rotation vector (axis × angle) of `q` is
//! `2 log q`: [`Quaternion::from_rotation_vector`], [`Quaternion::to_rotation_vector`].
// No indexing that could panic on user data (unit tests may index).
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

use core::ops::{Mul, Neg};

use crate::error::{Error, Result};

/// A quaternion `w + x i + y j + z k` (scalar first).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quaternion {
    /// Scalar part.
    pub w: f64,
    /// `i` component.
    pub x: f64,
    /// `j` component.
    pub y: f64,
    /// `k` component.
    pub z: f64,
}

/// Norms under which a quaternion counts as zero (no orientation): [`Quaternion::unit`]
/// refuses it.
pub const MIN_NORM: f64 = 1e-6;

/// `sin θ / θ`, accurate near 0.
fn sinc(t: f64) -> f64 {
    if libm::fabs(t) < 1e-4 {
        1.0 - t * t / 6.0
    } else {
        libm::sin(t) / t
    }
}

/// Cross product.
pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Dot product.
pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Euclidean norm.
pub(crate) fn norm3(a: [f64; 3]) -> f64 {
    libm::sqrt(dot(a, a))
}

impl Quaternion {
    /// The identity rotation `(1, 0, 0, 0)`.
    pub const IDENTITY: Quaternion = Quaternion {
        w: 1.0,
        x: 0.0,
        y: 0.0,
        z: 0.0,
    };

    /// `(w, x, y, z)`.
    pub const fn new(w: f64, x: f64, y: f64, z: f64) -> Self {
        Quaternion { w, x, y, z }
    }

    /// From `[w, x, y, z]`.
    pub const fn from_array(a: [f64; 4]) -> Self {
        Quaternion::new(a[0], a[1], a[2], a[3])
    }

    /// `[w, x, y, z]`.
    pub const fn to_array(self) -> [f64; 4] {
        [self.w, self.x, self.y, self.z]
    }

    /// The vector part `[x, y, z]`.
    pub const fn vector(self) -> [f64; 3] {
        [self.x, self.y, self.z]
    }

    /// The norm `√(w² + x² + y² + z²)`.
    pub fn norm(self) -> f64 {
        libm::sqrt(self.dot(self))
    }

    /// The 4-D dot product (`cos` of half the angle between two unit quaternions, up to sign).
    pub fn dot(self, o: Quaternion) -> f64 {
        self.w * o.w + self.x * o.x + self.y * o.y + self.z * o.z
    }

    /// The conjugate `(w, −x, −y, −z)` (the inverse of a unit quaternion).
    pub fn conj(self) -> Self {
        Quaternion::new(self.w, -self.x, -self.y, -self.z)
    }

    /// `self / |self|`; a zero, non-finite or tiny (norm < [`MIN_NORM`]) quaternion is
    /// an error naming `what`. Unit quaternions are returned as they are, others
    /// normalised (docs/MODEL.md §14: non-unit input is normalised, not refused).
    pub fn unit(self, what: &'static str) -> Result<Self> {
        let a = self.to_array();
        if !a.iter().all(|v| v.is_finite()) {
            return Err(Error::Data(alloc::format!(
                "{what}: the quaternion ({}, {}, {}, {}) is not finite",
                a[0],
                a[1],
                a[2],
                a[3]
            )));
        }
        let n = self.norm();
        if n.is_nan() || n < MIN_NORM || !n.is_finite() {
            return Err(Error::Data(alloc::format!(
                "{what}: the quaternion ({}, {}, {}, {}) has norm {} (under {MIN_NORM}): no \
                 orientation",
                a[0],
                a[1],
                a[2],
                a[3],
                crate::error::short(n)
            )));
        }
        Ok(self.scaled(1.0 / n))
    }

    /// [`Quaternion::unit`] for the real-time step: the error is a
    /// [`Error::Parameter`] with the norm as its value, and nothing is allocated.
    pub(crate) fn unit_rt(self, what: &'static str) -> Result<Self> {
        let n = self.norm();
        if n.is_nan() || n < MIN_NORM || !n.is_finite() {
            return Err(Error::param(
                what,
                n,
                "is the norm of a zero or non-finite quaternion: no orientation",
            ));
        }
        Ok(self.scaled(1.0 / n))
    }

    /// `self / |self|` without checks (the caller knows it is not zero).
    pub(crate) fn normalized(self) -> Self {
        let n = self.norm();
        if n > 0.0 && n.is_finite() {
            self.scaled(1.0 / n)
        } else {
            Quaternion::IDENTITY
        }
    }

    fn scaled(self, k: f64) -> Self {
        Quaternion::new(self.w * k, self.x * k, self.y * k, self.z * k)
    }

    /// The quaternion exponential of the pure quaternion `(0, v)`:
    /// `(cos |v|, sin |v| · v/|v|)`, a unit quaternion.
    pub fn exp(v: [f64; 3]) -> Self {
        let t = norm3(v);
        let s = sinc(t);
        Quaternion::new(libm::cos(t), s * v[0], s * v[1], s * v[2])
    }

    /// The logarithm of a unit quaternion: the vector `v` with `exp(v) = self`,
    /// `|v| = atan2(|vec|, w) ∈ [0, π]` (so `−q` has another logarithm than `q`: `|log|`
    /// beyond `π/2` means the rotation angle `2|v|` exceeds `π`). At `q = −1` exactly the
    /// axis is undefined and `(π, 0, 0)` is returned.
    pub fn log(self) -> [f64; 3] {
        let v = self.vector();
        let s = norm3(v);
        if s > 0.0 {
            let k = libm::atan2(s, self.w) / s;
            [k * v[0], k * v[1], k * v[2]]
        } else if self.w < 0.0 {
            [core::f64::consts::PI, 0.0, 0.0]
        } else {
            [0.0; 3]
        }
    }

    /// The rotation by angle `|r|` about `r/|r|`: `exp(r/2)`.
    pub fn from_rotation_vector(r: [f64; 3]) -> Self {
        Quaternion::exp([0.5 * r[0], 0.5 * r[1], 0.5 * r[2]])
    }

    /// `2 log q`, the rotation vector (axis × angle, angle ∈ [0, 2π]; `q` and `−q` give
    /// `θ n` and `−(2π − θ) n`, the same rotation turned the other way).
    pub fn to_rotation_vector(self) -> [f64; 3] {
        let l = self.log();
        [2.0 * l[0], 2.0 * l[1], 2.0 * l[2]]
    }

    /// The rotation by `angle` (radians) about `axis` (normalised; a zero axis is an error).
    pub fn from_axis_angle(axis: [f64; 3], angle: f64) -> Result<Self> {
        let n = norm3(axis);
        if !(n > 0.0 && n.is_finite() && angle.is_finite()) {
            return Err(Error::Data(alloc::format!(
                "axis-angle: axis ({}, {}, {}) and angle {angle} do not make a rotation (the \
                 axis must be finite and non-zero, the angle finite)",
                axis[0],
                axis[1],
                axis[2]
            )));
        }
        let k = angle / n;
        Ok(Quaternion::from_rotation_vector([
            axis[0] * k,
            axis[1] * k,
            axis[2] * k,
        ]))
    }

    /// `v` rotated by this unit quaternion (`q v q̄`).
    pub fn rotate(self, v: [f64; 3]) -> [f64; 3] {
        // v + 2 w (u × v) + 2 u × (u × v), u the vector part
        let u = self.vector();
        let t = cross(u, v);
        let t = [2.0 * t[0], 2.0 * t[1], 2.0 * t[2]];
        let c = cross(u, t);
        [
            v[0] + self.w * t[0] + c[0],
            v[1] + self.w * t[1] + c[1],
            v[2] + self.w * t[2] + c[2],
        ]
    }

    /// The rotation matrix (row-major) of this unit quaternion.
    pub fn to_matrix(self) -> [[f64; 3]; 3] {
        let Quaternion { w, x, y, z } = self;
        [
            [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y - w * z),
                2.0 * (x * z + w * y),
            ],
            [
                2.0 * (x * y + w * z),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z - w * x),
            ],
            [
                2.0 * (x * z - w * y),
                2.0 * (y * z + w * x),
                1.0 - 2.0 * (x * x + y * y),
            ],
        ]
    }

    /// The unit quaternion (`w ≥ 0`) of a rotation matrix (row-major), by Shepperd's
    /// method. The matrix must be a rotation to 10⁻⁶ (`RᵀR = I`, `det R = 1`); otherwise
    /// an error.
    pub fn from_matrix(m: [[f64; 3]; 3]) -> Result<Self> {
        if !m.iter().flatten().all(|v| v.is_finite()) {
            return Err(Error::Data("rotation matrix: not finite".into()));
        }
        // RᵀR = I and det R = 1
        let mut worst: f64 = 0.0;
        for i in 0..3 {
            for j in 0..3 {
                let mut s = 0.0;
                for r in &m {
                    s += r.get(i).copied().unwrap_or(0.0) * r.get(j).copied().unwrap_or(0.0);
                }
                let id = if i == j { 1.0 } else { 0.0 };
                worst = worst.max(libm::fabs(s - id));
            }
        }
        let [r0, r1, r2] = m;
        let det = dot(r0, cross(r1, r2));
        if worst > 1e-6 || libm::fabs(det - 1.0) > 1e-6 {
            return Err(Error::Data(alloc::format!(
                "rotation matrix: not a rotation (|RᵀR − I| = {}, det = {})",
                crate::error::short(worst),
                crate::error::short(det)
            )));
        }
        let [[m00, m01, m02], [m10, m11, m12], [m20, m21, m22]] = m;
        let tr = m00 + m11 + m22;
        let q = if tr > 0.0 {
            let s = 2.0 * libm::sqrt(1.0 + tr);
            Quaternion::new(0.25 * s, (m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s)
        } else if m00 > m11 && m00 > m22 {
            let s = 2.0 * libm::sqrt(1.0 + m00 - m11 - m22);
            Quaternion::new((m21 - m12) / s, 0.25 * s, (m01 + m10) / s, (m02 + m20) / s)
        } else if m11 > m22 {
            let s = 2.0 * libm::sqrt(1.0 + m11 - m00 - m22);
            Quaternion::new((m02 - m20) / s, (m01 + m10) / s, 0.25 * s, (m12 + m21) / s)
        } else {
            let s = 2.0 * libm::sqrt(1.0 + m22 - m00 - m11);
            Quaternion::new((m10 - m01) / s, (m02 + m20) / s, (m12 + m21) / s, 0.25 * s)
        };
        let q = q.normalized();
        Ok(if q.w < 0.0 { -q } else { q })
    }

    /// The angle (radians, in `[0, π]`) of the rotation from `self` to `o` — the geodesic
    /// distance of the two orientations; `q` and `−q` are the same orientation.
    ///
    /// `4 atan2(|a − b|, |a + b|)` with `b` in `a`'s hemisphere: exactly 0 for equal
    /// quaternions and accurate at small angles (`|a ± b|` are `2 sin`, `2 cos` of a
    /// quarter of the angle).
    pub fn angle_to(self, o: Quaternion) -> f64 {
        let o = if self.dot(o) < 0.0 { -o } else { o };
        let d = Quaternion::new(self.w - o.w, self.x - o.x, self.y - o.y, self.z - o.z);
        let s = Quaternion::new(self.w + o.w, self.x + o.x, self.y + o.y, self.z + o.z);
        4.0 * libm::atan2(d.norm(), s.norm())
    }

    /// Spherical linear interpolation from `self` (`t = 0`) to `o` (`t = 1`) along the
    /// shorter arc (`o` or `−o`, whichever is nearer): `exp(t log(ō' self)…)`, written as
    /// `self ∗ exp(t · log(self̄ ∗ o'))`.
    pub fn slerp(self, o: Quaternion, t: f64) -> Self {
        let o = if self.dot(o) < 0.0 { -o } else { o };
        let l = (self.conj() * o).log();
        (self * Quaternion::exp([t * l[0], t * l[1], t * l[2]])).normalized()
    }
}

impl Mul for Quaternion {
    type Output = Quaternion;
    /// The Hamilton product.
    fn mul(self, o: Quaternion) -> Quaternion {
        Quaternion::new(
            self.w * o.w - self.x * o.x - self.y * o.y - self.z * o.z,
            self.w * o.x + self.x * o.w + self.y * o.z - self.z * o.y,
            self.w * o.y - self.x * o.z + self.y * o.w + self.z * o.x,
            self.w * o.z + self.x * o.y - self.y * o.x + self.z * o.w,
        )
    }
}

impl Neg for Quaternion {
    type Output = Quaternion;
    fn neg(self) -> Quaternion {
        Quaternion::new(-self.w, -self.x, -self.y, -self.z)
    }
}

impl From<Quaternion> for nalgebra::Quaternion<f64> {
    fn from(q: Quaternion) -> Self {
        nalgebra::Quaternion::new(q.w, q.x, q.y, q.z)
    }
}

impl From<nalgebra::Quaternion<f64>> for Quaternion {
    fn from(q: nalgebra::Quaternion<f64>) -> Self {
        Quaternion::new(q.w, q.i, q.j, q.k)
    }
}

/// As it is: the caller's quaternion is taken to be unit (nalgebra's
/// `UnitQuaternion::new_unchecked`); [`Quaternion::unit`] first checks and normalises.
impl From<Quaternion> for nalgebra::UnitQuaternion<f64> {
    fn from(q: Quaternion) -> Self {
        nalgebra::UnitQuaternion::new_unchecked(q.into())
    }
}

impl From<nalgebra::UnitQuaternion<f64>> for Quaternion {
    fn from(q: nalgebra::UnitQuaternion<f64>) -> Self {
        q.into_inner().into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
        a.iter().zip(&b).all(|(x, y)| (x - y).abs() <= tol)
    }

    fn q_close(a: Quaternion, b: Quaternion, tol: f64) -> bool {
        a.to_array()
            .iter()
            .zip(&b.to_array())
            .all(|(x, y)| (x - y).abs() <= tol)
    }

    #[test]
    fn product_matches_rotation_composition() {
        let a = Quaternion::from_axis_angle([0.0, 0.0, 1.0], 0.7).unwrap();
        let b = Quaternion::from_axis_angle([1.0, 2.0, -0.5], -1.3).unwrap();
        let v = [0.3, -1.2, 2.0];
        let ab = (a * b).rotate(v);
        let seq = a.rotate(b.rotate(v));
        assert!(close(ab, seq, 1e-14));
        // matrix agrees with rotate
        let m = (a * b).to_matrix();
        let mv = [dot(m[0], v), dot(m[1], v), dot(m[2], v)];
        assert!(close(mv, ab, 1e-14));
        // i j = k
        let i = Quaternion::new(0.0, 1.0, 0.0, 0.0);
        let j = Quaternion::new(0.0, 0.0, 1.0, 0.0);
        assert_eq!(i * j, Quaternion::new(0.0, 0.0, 0.0, 1.0));
    }

    #[test]
    fn exp_and_log_are_inverse() {
        for v in [
            [0.0, 0.0, 0.0],
            [1e-9, -2e-9, 0.0],
            [0.3, 0.2, -0.1],
            [1.0, 1.0, 1.0],
            [0.0, 3.0, 0.0],
        ] {
            let q = Quaternion::exp(v);
            assert!((q.norm() - 1.0).abs() < 1e-15);
            let l = q.log();
            assert!(close(l, v, 1e-14), "{v:?} -> {l:?}");
        }
        // rotation vectors of angles beyond π come back through −q the other way
        let r = [0.0, 0.0, 4.0];
        let q = Quaternion::from_rotation_vector(r);
        assert!(close(q.to_rotation_vector(), r, 1e-14));
        let other = (-q).to_rotation_vector();
        assert!(close(
            other,
            [0.0, 0.0, 4.0 - 2.0 * core::f64::consts::PI],
            1e-14
        ));
    }

    #[test]
    fn matrix_round_trip_in_every_branch() {
        for (axis, angle) in [
            ([0.0, 0.0, 1.0], 0.4),
            ([1.0, 0.0, 0.0], 3.0),
            ([0.0, 1.0, 0.0], 3.1),
            ([0.0, 0.0, 1.0], core::f64::consts::PI - 1e-3),
            ([1.0, -1.0, 0.5], 2.0),
        ] {
            let q = Quaternion::from_axis_angle(axis, angle).unwrap();
            let back = Quaternion::from_matrix(q.to_matrix()).unwrap();
            let q = if q.w < 0.0 { -q } else { q };
            assert!(q_close(q, back, 1e-14), "{q:?} {back:?}");
        }
        let mut bad = Quaternion::IDENTITY.to_matrix();
        bad[0][0] = 2.0;
        assert!(Quaternion::from_matrix(bad).is_err());
        bad[0][0] = f64::NAN;
        assert!(Quaternion::from_matrix(bad).is_err());
        let mirror = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert!(Quaternion::from_matrix(mirror).is_err());
    }

    #[test]
    fn unit_normalises_and_refuses_zero() {
        let q = Quaternion::new(2.0, 0.0, 0.0, 0.0).unit("q").unwrap();
        assert_eq!(q, Quaternion::IDENTITY);
        assert!(Quaternion::new(0.0, 0.0, 0.0, 0.0).unit("q").is_err());
        assert!(Quaternion::new(f64::NAN, 0.0, 0.0, 0.0).unit("q").is_err());
        assert!(Quaternion::new(f64::INFINITY, 0.0, 0.0, 0.0)
            .unit("q")
            .is_err());
        let e = Quaternion::new(0.0, 0.0, 0.0, 0.0)
            .unit("goal")
            .unwrap_err();
        assert!(e.to_string().contains("goal"), "{e}");
    }

    #[test]
    fn slerp_and_angle() {
        let a = Quaternion::from_axis_angle([0.0, 0.0, 1.0], 0.2).unwrap();
        let b = Quaternion::from_axis_angle([0.0, 0.0, 1.0], 1.0).unwrap();
        let m = a.slerp(b, 0.5);
        let want = Quaternion::from_axis_angle([0.0, 0.0, 1.0], 0.6).unwrap();
        assert!(q_close(m, want, 1e-15));
        // the shorter arc, whichever sign b has
        assert!(q_close(a.slerp(-b, 0.5), want, 1e-15));
        assert!((a.angle_to(b) - 0.8).abs() < 1e-15);
        assert!((a.angle_to(-b) - 0.8).abs() < 1e-15);
        assert!(a.angle_to(a) == 0.0);
    }
}

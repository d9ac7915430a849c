//! Demonstrations for examples, tests, benchmarks and figures: the minimum-jerk profile and
//! the signals of the paper's Figures 1 and 3 (docs/MODEL.md §10), each with its exact
//! first and second time derivatives. Plain arithmetic and `libm`, so the same numbers
//! with and without `std`.

use core::f64::consts::PI;

use crate::error::Result;
use crate::quaternion::Quaternion;
use crate::trajectory::Trajectory;

/// The minimum-jerk profile `p(s) = s³ (10 − 15 s + 6 s²)`: 0 at `s = 0`, 1 at `s = 1`,
/// with zero velocity and acceleration at both ends. Held at 0 before and at 1 after.
pub fn min_jerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

/// [`min_jerk`] and its first two derivatives in `s`: `(p, 30 s² (1 − s)², 60 s (1 − 3 s + 2 s²))`
/// (zero derivatives outside `[0, 1]`).
pub fn min_jerk_derivatives(s: f64) -> (f64, f64, f64) {
    if !(0.0..=1.0).contains(&s) {
        return (min_jerk(s), 0.0, 0.0);
    }
    let pd = 30.0 * s * s * (1.0 - s) * (1.0 - s);
    let pdd = 60.0 * s * (1.0 - 3.0 * s + 2.0 * s * s);
    (min_jerk(s), pd, pdd)
}

/// Figure 1: minimum jerk 0 → 1 in 1 s plus a negative Gaussian bump
/// `−0.3 exp(−(t − 0.5)² / (2 · 0.08²))`; `(y, ẏ, ÿ)` at time `t`.
pub fn figure1(t: f64) -> (f64, f64, f64) {
    let (p, pd, pdd) = min_jerk_derivatives(t);
    let (c, w) = (0.5, 0.08);
    let b = -0.3 * libm::exp(-(t - c) * (t - c) / (2.0 * w * w));
    let bd = b * (-(t - c) / (w * w));
    let r = (t - c) / (w * w);
    let bdd = b * (r * r - 1.0 / (w * w));
    (p + b, pd + bd, pdd + bdd)
}

/// Figure 3: the period-1 s signal `sin 2πt + 0.25 cos(4πt + 0.77) + 0.1 sin(6πt + 3)`;
/// `(y, ẏ, ÿ)` at time `t`.
pub fn figure3(t: f64) -> (f64, f64, f64) {
    let w = 2.0 * PI;
    let (a, b, c) = (w * t, 2.0 * w * t + 0.77, 3.0 * w * t + 3.0);
    let y = libm::sin(a) + 0.25 * libm::cos(b) + 0.1 * libm::sin(c);
    let yd = w * libm::cos(a) - 0.5 * w * libm::sin(b) + 0.3 * w * libm::cos(c);
    let ydd = -w * w * libm::sin(a) - w * w * libm::cos(b) - 0.9 * w * w * libm::sin(c);
    (y, yd, ydd)
}

/// The one-DOF [`figure1`] demonstration, 1 s at step `dt`.
pub fn figure1_demo(dt: f64) -> Result<Trajectory> {
    Trajectory::from_fn(1, dt, 1.0, |t, y| y.fill(figure1(t).0))
}

/// The one-DOF [`figure3`] demonstration over `periods` seconds at step `dt`.
pub fn figure3_demo(dt: f64, periods: f64) -> Result<Trajectory> {
    Trajectory::from_fn(1, dt, periods, |t, y| y.fill(figure3(t).0))
}

/// A straight minimum-jerk reach from `start` to `goal` (one value a DOF, equal lengths)
/// over `duration` seconds at step `dt`: `y(t) = start + p(t / duration) (goal − start)`.
pub fn reach(start: &[f64], goal: &[f64], dt: f64, duration: f64) -> Result<Trajectory> {
    if start.len() != goal.len() {
        return Err(crate::Error::Data(alloc::format!(
            "reach: {} start values but {} goal values",
            start.len(),
            goal.len()
        )));
    }
    Trajectory::from_fn(start.len(), dt, duration, |t, y| {
        let s = min_jerk(t / duration);
        for ((v, &a), &b) in y.iter_mut().zip(start).zip(goal) {
            *v = a + s * (b - a);
        }
    })
}

/// A planar 1 s minimum-jerk reach from `a` to `b` with a sideways bump at step `dt`:
/// `y = a + p(t) (b − a) + bump sin²(πt) n`, `n = (−(b − a)₂, (b − a)₁)` (the primitives of the
/// sequence tests and figure, docs/MODEL.md §13).
pub fn sideways_reach(a: [f64; 2], b: [f64; 2], bump: f64, dt: f64) -> Result<Trajectory> {
    Trajectory::from_fn(2, dt, 1.0, |t, y| {
        let s = min_jerk(t);
        let sin = libm::sin(PI * t);
        let e = bump * (sin * sin);
        if let [y0, y1] = y {
            *y0 = a[0] + s * (b[0] - a[0]) - e * (b[1] - a[1]);
            *y1 = a[1] + s * (b[1] - a[1]) + e * (b[0] - a[0]);
        }
    })
}

/// Two DOFs, 1 s at step `dt`: minimum jerk scaled by `amp` plus a Gaussian bump of width
/// 0.1 s at `c`, scaled by `bump`, in the second DOF times `10 (t − c)` (the demonstration of
/// the limits tests and figure, docs/MODEL.md §11).
pub fn bumped_reach(amp: [f64; 2], bump: [f64; 2], c: f64, dt: f64) -> Result<Trajectory> {
    Trajectory::from_fn(2, dt, 1.0, |t, y| {
        let mj = min_jerk(t);
        let e = libm::exp(-(t - c) * (t - c) / (2.0 * 0.1 * 0.1));
        if let [y0, y1] = y {
            *y0 = amp[0] * mj + bump[0] * e;
            *y1 = amp[1] * mj + bump[1] * e * (t - c) * 10.0;
        }
    })
}

/// Names the seven columns of a pose demonstration `x, y, z, qw, qx, qy, qz`.
fn pose_names(mut tr: Trajectory) -> Trajectory {
    tr.names = ["x", "y", "z", "qw", "qx", "qy", "qz"]
        .map(alloc::string::String::from)
        .to_vec();
    tr
}

/// The turn by `angle` (rad) about the non-zero `axis` ([`Quaternion::from_axis_angle`]).
fn turn(axis: [f64; 3], angle: f64) -> Quaternion {
    let n = crate::quaternion::norm3(axis);
    let k = angle / n;
    Quaternion::from_rotation_vector([axis[0] * k, axis[1] * k, axis[2] * k])
}

/// The orientation of [`pose_reach`] at time `t` of a movement of `duration` s:
/// `R0 ∗ exp(r/2)`, `R0` 0.7 rad about `(0.2, 1, −0.3)`, with the non-planar rotation vector
/// `r = (0.9 m + 0.25 b, −0.5 m + 0.3 b, 1.3 m − 0.1 b)`, `m` minimum jerk, `b = sin(π t/duration)`.
pub fn pose_reach_orientation(t: f64, duration: f64) -> Quaternion {
    let m = min_jerk(t / duration);
    let b = libm::sin(PI * t / duration);
    let r = [0.9 * m + 0.25 * b, -0.5 * m + 0.3 * b, 1.3 * m - 0.1 * b];
    turn([0.2, 1.0, -0.3], 0.7) * Quaternion::from_rotation_vector(r)
}

/// A pose reach with a turn (columns `x, y, z, qw, qx, qy, qz`) of `duration` s at step `dt`:
/// the position `(0.3 + 0.4 m, −0.2 + 0.1 m + 0.15 b, 0.5 − 0.3 m)` and the orientation
/// [`pose_reach_orientation`] (`m`, `b` as there).
pub fn pose_reach(dt: f64, duration: f64) -> Result<Trajectory> {
    let tr = Trajectory::from_fn(7, dt, duration, |t, y| {
        let m = min_jerk(t / duration);
        let b = libm::sin(PI * t / duration);
        let q = pose_reach_orientation(t, duration).to_array();
        if let [x, yy, z, rest @ ..] = y {
            (*x, *yy, *z) = (0.3 + 0.4 * m, -0.2 + 0.1 * m + 0.15 * b, 0.5 - 0.3 * m);
            rest.copy_from_slice(&q);
        }
    })?;
    Ok(pose_names(tr))
}

/// A rhythmic wiping pose (columns `x, y, z, qw, qx, qy, qz`), one period a second, over
/// `periods` s at step `dt`: the position `(0.5 + 0.1 cos ωt, 0.1 sin ωt + 0.02 sin 2ωt, 0.2)`,
/// `ω = 2π`, and the orientation `R0 ∗ exp(r/2)`, `R0` 0.4 rad about y, with
/// `r = (0.3 sin ωt, 0.2 cos(ωt + 0.5), 0.1 sin 2ωt)`.
pub fn wipe(dt: f64, periods: f64) -> Result<Trajectory> {
    let w = 2.0 * PI;
    let r0 = turn([0.0, 1.0, 0.0], 0.4);
    let tr = Trajectory::from_fn(7, dt, periods, |t, y| {
        let (a, b) = (w * t, 2.0 * w * t);
        let r = [
            0.3 * libm::sin(a),
            0.2 * libm::cos(a + 0.5),
            0.1 * libm::sin(b),
        ];
        let q = (r0 * Quaternion::from_rotation_vector(r)).to_array();
        if let [x, yy, z, rest @ ..] = y {
            (*x, *yy, *z) = (
                0.5 + 0.1 * libm::cos(a),
                0.1 * libm::sin(a) + 0.02 * libm::sin(b),
                0.2,
            );
            rest.copy_from_slice(&q);
        }
    })?;
    Ok(pose_names(tr))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central differences of `f` at `t` against its claimed derivatives.
    fn check(f: fn(f64) -> (f64, f64, f64), t: f64) {
        let h = 1e-5;
        let (_, d, dd) = f(t);
        let (yp, dp, _) = f(t + h);
        let (ym, dm, _) = f(t - h);
        assert!(
            ((yp - ym) / (2.0 * h) - d).abs() < 1e-6 * (1.0 + d.abs()),
            "{t}"
        );
        assert!(
            ((dp - dm) / (2.0 * h) - dd).abs() < 1e-5 * (1.0 + dd.abs()),
            "{t}"
        );
    }

    #[test]
    fn derivatives_match_differences() {
        for k in 1..100 {
            let t = k as f64 / 100.0;
            check(min_jerk_derivatives, t);
            check(figure1, t);
            check(figure3, t);
        }
    }

    #[test]
    fn min_jerk_ends_and_holds() {
        assert_eq!(min_jerk(0.0), 0.0);
        assert_eq!(min_jerk(1.0), 1.0);
        assert_eq!(min_jerk(0.5), 0.5);
        assert_eq!(min_jerk(-1.0), 0.0);
        assert_eq!(min_jerk(2.0), 1.0);
        assert_eq!(min_jerk_derivatives(1.5), (1.0, 0.0, 0.0));
    }

    #[test]
    fn pose_demos_are_unit_and_end_where_they_say() {
        let r = pose_reach(0.01, 2.0).unwrap();
        assert_eq!(r.names, ["x", "y", "z", "qw", "qx", "qy", "qz"]);
        let last = r.len() - 1;
        let end = r.position(last);
        for (v, e) in end.iter().zip([0.7, -0.1, 0.2]) {
            assert!((v - e).abs() < 1e-12, "{v} {e}");
        }
        assert_eq!(&r.position(0)[..3], &[0.3, -0.2, 0.5]);
        let w = wipe(0.01, 2.0).unwrap();
        for k in 0..w.len() {
            for tr in [&r, &w] {
                if let Some(q) = tr.y.get(k * 7 + 3..k * 7 + 7) {
                    let n: f64 = q.iter().map(|v| v * v).sum();
                    assert!((n - 1.0).abs() < 1e-14, "{n}");
                }
            }
        }
        // one period a second
        for j in 0..7 {
            assert!((w.position(0)[j] - w.position(100)[j]).abs() < 1e-12);
        }
    }

    #[test]
    fn reach_goes_from_start_to_goal() {
        let tr = reach(&[1.0, -2.0], &[3.0, 0.0], 0.01, 2.0).unwrap();
        assert_eq!(tr.position(0), &[1.0, -2.0]);
        assert_eq!(tr.position(tr.len() - 1), &[3.0, 0.0]);
        assert_eq!(tr.position(100), &[2.0, -1.0]);
        assert!(reach(&[0.0], &[1.0, 2.0], 0.01, 1.0).is_err());
    }
}

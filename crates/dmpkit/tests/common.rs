#![allow(dead_code)]
//! Demonstrations shared by the tests: the paper's Figure 1 and Figure 3 signals.
use dmpkit::{Quaternion, Trajectory};
use std::f64::consts::PI;

/// The minimum-jerk profile `s³ (10 − 15 s + 6 s²)` from 0 (s = 0) to 1 (s = 1).
pub fn min_jerk(s: f64) -> f64 {
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

/// Figure 1: fifth-order (minimum-jerk) polynomial 0 → 1 in 1 s plus a negative bump.
pub fn fig1(t: f64) -> (f64, f64, f64) {
    let s = t;
    let p = min_jerk(s);
    let pd = 30.0 * s * s * (1.0 - s) * (1.0 - s);
    let pdd = 60.0 * s * (1.0 - 3.0 * s + 2.0 * s * s);
    let (c, w) = (0.5, 0.08);
    let e = (-(t - c) * (t - c) / (2.0 * w * w)).exp();
    let b = -0.3 * e;
    let bd = b * (-(t - c) / (w * w));
    let bdd = b * (((t - c) / (w * w)).powi(2) - 1.0 / (w * w));
    (p + b, pd + bd, pdd + bdd)
}

pub fn fig1_demo(dt: f64) -> Trajectory {
    Trajectory::from_fn(1, dt, 1.0, |t, y| y[0] = fig1(t).0).unwrap()
}

/// Figure 3: `sin(2πt) + 0.25 cos(4πt + 0.77) + 0.1 sin(6πt + 3)`.
pub fn fig3(t: f64) -> (f64, f64, f64) {
    let w = 2.0 * PI;
    let y = (w * t).sin() + 0.25 * (2.0 * w * t + 0.77).cos() + 0.1 * (3.0 * w * t + 3.0).sin();
    let yd = w * (w * t).cos() - 0.5 * w * (2.0 * w * t + 0.77).sin()
        + 0.3 * w * (3.0 * w * t + 3.0).cos();
    let ydd = -w * w * (w * t).sin()
        - w * w * (2.0 * w * t + 0.77).cos()
        - 0.9 * w * w * (3.0 * w * t + 3.0).sin();
    (y, yd, ydd)
}

pub fn fig3_demo(dt: f64, periods: f64) -> Trajectory {
    Trajectory::from_fn(1, dt, periods, |t, y| y[0] = fig3(t).0).unwrap()
}

pub fn rmse(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    (a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>() / n as f64).sqrt()
}

/// Minimum jerk 0 → 1 over [0, 1].
pub fn mj(s: f64) -> f64 {
    min_jerk(s.clamp(0.0, 1.0))
}

pub fn q(axis: [f64; 3], angle: f64) -> Quaternion {
    Quaternion::from_axis_angle(axis, angle).unwrap()
}

/// The demonstration's orientation at time `t` of a movement of duration `d`.
pub fn demo_orientation(t: f64, d: f64) -> Quaternion {
    let s = mj(t / d);
    let b = (PI * t / d).sin();
    let r = [0.9 * s + 0.25 * b, -0.5 * s + 0.3 * b, 1.3 * s - 0.1 * b];
    q([0.2, 1.0, -0.3], 0.7) * Quaternion::from_rotation_vector(r)
}

/// A smooth pose movement of `d` seconds: a reach with a bump and a turn about a moving axis.
pub fn pose_demo(dt: f64, d: f64) -> Trajectory {
    let mut tr = Trajectory::from_fn(7, dt, d, |t, y| {
        let s = mj(t / d);
        let b = (PI * t / d).sin();
        y[0] = 0.3 + 0.4 * s;
        y[1] = -0.2 + 0.1 * s + 0.15 * b;
        y[2] = 0.5 - 0.3 * s;
        let qq = demo_orientation(t, d).to_array();
        y[3..7].copy_from_slice(&qq);
    })
    .unwrap();
    tr.names = ["x", "y", "z", "qw", "qx", "qy", "qz"]
        .map(String::from)
        .to_vec();
    tr
}

/// A wiping pose: a circle with a turning wrist, one period per second.
pub fn wipe(dt: f64, periods: f64) -> Trajectory {
    let w = 2.0 * PI;
    let mut tr = Trajectory::from_fn(7, dt, periods, |t, y| {
        y[0] = 0.5 + 0.1 * (w * t).cos();
        y[1] = 0.1 * (w * t).sin() + 0.02 * (2.0 * w * t).sin();
        y[2] = 0.2;
        let r = [
            0.3 * (w * t).sin(),
            0.2 * (w * t + 0.5).cos(),
            0.1 * (2.0 * w * t).sin(),
        ];
        let qq = (q([0.0, 1.0, 0.0], 0.4) * Quaternion::from_rotation_vector(r)).to_array();
        y[3..7].copy_from_slice(&qq);
    })
    .unwrap();
    tr.names = ["x", "y", "z", "qw", "qx", "qy", "qz"]
        .map(String::from)
        .to_vec();
    tr
}

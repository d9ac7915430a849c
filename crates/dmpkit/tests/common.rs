#![allow(dead_code)]
//! Demonstrations shared by the tests: `dmpkit::demos` and the pose demonstrations.
use dmpkit::{Quaternion, Trajectory};
use std::f64::consts::PI;

#[allow(unused_imports)]
pub use dmpkit::demos::{figure1 as fig1, figure3 as fig3, min_jerk};

pub fn fig1_demo(dt: f64) -> Trajectory {
    dmpkit::demos::figure1_demo(dt).unwrap()
}

pub fn fig3_demo(dt: f64, periods: f64) -> Trajectory {
    dmpkit::demos::figure3_demo(dt, periods).unwrap()
}

/// Largest absolute difference of two equally long arrays.
pub fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

pub fn rmse(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    (a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>() / n as f64).sqrt()
}

pub fn q(axis: [f64; 3], angle: f64) -> Quaternion {
    Quaternion::from_axis_angle(axis, angle).unwrap()
}

/// The demonstration's orientation at time `t` of a movement of duration `d`.
pub fn demo_orientation(t: f64, d: f64) -> Quaternion {
    let s = min_jerk(t / d);
    let b = (PI * t / d).sin();
    let r = [0.9 * s + 0.25 * b, -0.5 * s + 0.3 * b, 1.3 * s - 0.1 * b];
    q([0.2, 1.0, -0.3], 0.7) * Quaternion::from_rotation_vector(r)
}

/// A smooth pose movement of `d` seconds: a reach with a bump and a turn about a moving axis.
pub fn pose_demo(dt: f64, d: f64) -> Trajectory {
    let mut tr = Trajectory::from_fn(7, dt, d, |t, y| {
        let s = min_jerk(t / d);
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

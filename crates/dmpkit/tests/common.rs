#![allow(dead_code)]
//! Demonstrations shared by the tests: `dmpkit::demos` and the pose demonstrations.
use dmpkit::{Quaternion, Trajectory};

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

/// The orientation of [`pose_demo`] at time `t` of a movement of duration `d`.
pub fn demo_orientation(t: f64, d: f64) -> Quaternion {
    dmpkit::demos::pose_reach_orientation(t, d)
}

/// A smooth pose movement of `d` seconds: a reach with a bump and a turn about a moving axis.
pub fn pose_demo(dt: f64, d: f64) -> Trajectory {
    dmpkit::demos::pose_reach(dt, d).unwrap()
}

/// A wiping pose: a circle with a turning wrist, one period per second.
pub fn wipe(dt: f64, periods: f64) -> Trajectory {
    dmpkit::demos::wipe(dt, periods).unwrap()
}

/// `demo` with every value times `1 + δ u`, `u` uniform in [−1, 1] from `seed` (splitmix64).
pub fn perturbed(demo: &Trajectory, delta: f64, seed: u64) -> Trajectory {
    let mut s = seed;
    let mut next = || {
        s = s.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        (z ^ (z >> 31)) as f64 / u64::MAX as f64 * 2.0 - 1.0
    };
    let mut out = demo.clone();
    out.y.iter_mut().for_each(|v| *v *= 1.0 + delta * next());
    out
}

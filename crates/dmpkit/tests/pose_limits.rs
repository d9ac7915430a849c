//! Velocity and acceleration limits of Cartesian pose DMPs (docs/MODEL.md §11, §14): the
//! linear and angular limits hold, position and orientation keep their unlimited paths on
//! one clock, the goal pose is reached; bad limits are errors.
use dmpkit::coupling::{Obstacle, ObstacleAvoidance};
use dmpkit::model::PoseModel;
use dmpkit::pose::{PoseRolloutOptions, PoseTrajectory};
use dmpkit::*;

mod common;
use common::{perturbed, pose_demo, wipe};

const DT: f64 = 0.002;

/// Overshoot tolerances, as for the joint-space limits (tests/limits.rs): 1 % on the
/// velocities, 5 % on the one-step accelerations.
const VEL_TOL: f64 = 0.01;
const ACC_TOL: f64 = 0.05;

fn opts() -> PoseRolloutOptions {
    PoseRolloutOptions {
        dt: Some(DT),
        ..Default::default()
    }
}

/// [`opts`] for `duration` s (nominal time).
fn opts_for(duration: f64) -> PoseRolloutOptions {
    PoseRolloutOptions {
        duration: Some(duration),
        ..opts()
    }
}

/// Peak |value| per axis of `P × 3` rows.
fn peaks(v: &[f64]) -> [f64; 3] {
    let mut p = [0.0_f64; 3];
    for row in v.chunks_exact(3) {
        for (p, x) in p.iter_mut().zip(row) {
            *p = p.max(x.abs());
        }
    }
    p
}

/// Largest |velocity| and one-step |acceleration| (from the velocities) relative to the
/// limits, over `P × 3` rows.
fn worst(v: &[f64], vmax: &[f64], amax: &[f64]) -> (f64, f64) {
    let (mut wv, mut wa) = (0.0_f64, 0.0_f64);
    for (k, row) in v.chunks_exact(3).enumerate() {
        for j in 0..3 {
            wv = wv.max(row[j].abs() / vmax[j]);
            if k > 0 {
                wa = wa.max((row[j] - v[(k - 1) * 3 + j]).abs() / DT / amax[j]);
            }
        }
    }
    (wv, wa)
}

/// Largest position distance (m) and orientation angle (rad) between each limited sample
/// and the unlimited rollout at the sample's nominal time (linear interpolation / slerp).
fn same_points(free: &PoseTrajectory, lim: &dmpkit::limits::LimitedPoseRollout) -> (f64, f64) {
    let (mut dp, mut dq) = (0.0_f64, 0.0_f64);
    let tr = &lim.trajectory;
    for (k, &p) in lim.nominal_time.iter().enumerate() {
        let i = ((p / DT).floor() as usize).min(free.len() - 2);
        let w = p / DT - i as f64;
        let mut d2 = 0.0;
        for j in 0..3 {
            let q = (1.0 - w) * free.position[i * 3 + j] + w * free.position[(i + 1) * 3 + j];
            d2 += (tr.position[k * 3 + j] - q).powi(2);
        }
        dp = dp.max(d2.sqrt());
        let q = free.quaternion(i).slerp(free.quaternion(i + 1), w);
        dq = dq.max(tr.quaternion(k).angle_to(q));
    }
    (dp, dq)
}

/// The limits the rollout applies (docs/MODEL.md eq. 11.4): `given` raised to
/// `RESOLUTION · Y / per`, `Y` the largest |position| per axis of `free` and π for the
/// orientation.
fn applied(free: &PoseTrajectory, given: &[f64], per: f64) -> Vec<f64> {
    let mut scale = peaks(&free.position).to_vec();
    scale.extend([std::f64::consts::PI; 3]);
    given
        .iter()
        .zip(&scale)
        .map(|(&m, &y)| m.max(dmpkit::limits::RESOLUTION * y / per))
        .collect()
}

/// The rollout under limits at `fv`, `fa` of the unlimited peaks per axis holds the applied
/// limits to [`VEL_TOL`], [`ACC_TOL`], keeps the path and reaches the goal; returns the
/// worst ratios `(|v|, |a|)` over the six axes.
fn check(model: &PoseModel, fv: f64, fa: f64, duration: f64) -> (f64, f64) {
    let o = opts_for(duration);
    let free = model.rollout(&o).unwrap();
    let (pv, pa) = (peaks(&free.velocity), peaks(&free.acceleration));
    let (pw, pwd) = (
        peaks(&free.angular_velocity),
        peaks(&free.angular_acceleration),
    );
    let vmax: Vec<f64> = pv.iter().chain(&pw).map(|v| fv * v).collect();
    let amax: Vec<f64> = pa.iter().chain(&pwd).map(|v| fa * v).collect();
    let mut limits = Limits::new(6, vmax.clone(), amax.clone(), DT).unwrap();
    let lim = model.rollout_limited(&o, &mut limits, &mut []).unwrap();
    // limits below the rate resolution are raised to it (the wipe's z stands still: its
    // peaks are rounding, ~3e-14 m/s), the others are the given ones
    let (vmax, amax) = (applied(&free, &vmax, DT), applied(&free, &amax, DT * DT));
    assert_eq!(limits.applied_velocity(), vmax);
    assert_eq!(limits.applied_acceleration(), amax);
    let tr = &lim.trajectory;
    let (lv, la) = worst(&tr.velocity, &vmax[..3], &amax[..3]);
    let (wv, wa) = worst(&tr.angular_velocity, &vmax[3..], &amax[3..]);
    assert!(
        lv <= 1.0 + VEL_TOL && wv <= 1.0 + VEL_TOL,
        "velocity {lv} {wv}"
    );
    assert!(
        la <= 1.0 + ACC_TOL && wa <= 1.0 + ACC_TOL,
        "acceleration {la} {wa}"
    );
    // the limits bind: the movement takes longer, with the same points in nominal time
    let t_end = *tr.t.last().unwrap();
    let free_end = *free.t.last().unwrap();
    assert!(t_end > 1.1 * free_end, "{t_end} vs {free_end}");
    let (dp, dq) = same_points(&free, &lim);
    eprintln!(
        "limits {fv}/{fa} of the peaks: |v| {lv:.4}, |ω| {wv:.4}, |a| {la:.4}, |ω̇| {wa:.4} of \
         the limits; {t_end:.3} s vs {free_end:.3} s; off the path {dp:.1e} m, {dq:.1e} rad"
    );
    // the limited run steps the phase by r·dt: the points agree to the integration error
    // of the changed step (measured 5e-6 m, 1.5e-5 rad), far below the path size (0.5 m, 1.6 rad)
    assert!(
        dp < 1e-4 && dq < 1e-4,
        "off the unlimited path: {dp} m, {dq} rad"
    );
    // (each sample's position and orientation are those of one nominal time: one clock)
    // a discrete movement ends at its goal pose (after 2τ the unlimited one is ~1e-5 from it)
    if let PoseModel::Discrete(_) = model {
        let (_, goal) = model.poses();
        let last = tr.len() - 1;
        let e_pos: f64 = (0..3)
            .map(|j| (tr.position[last * 3 + j] - goal.position[j]).powi(2))
            .sum::<f64>()
            .sqrt();
        let e_rot = tr.quaternion(last).angle_to(goal.orientation);
        assert!(e_pos < 1e-4 && e_rot < 1e-4, "end {e_pos} m, {e_rot} rad");
    }
    for k in 0..tr.len() {
        assert!((tr.quaternion(k).norm() - 1.0).abs() < 1e-12);
    }
    (lv.max(wv), la.max(wa))
}

#[test]
fn rhythmic_pose_limits_hold_under_rounding() {
    // the limiter does not hang on the last bits of its input: demonstrations that differ
    // by rounding (16 draws at 1 ulp, 4 at 1e-14 and 4 at 1e-12 relative) keep the limits
    // (without the resolution floor of eq. 11.4, 2 of the 16 at 1 ulp broke the limits, as
    // did the wipe of std's sin and cos against libm's: 2.3× the angular acceleration limit)
    let demo = wipe(DT, 2.0);
    let (mut wv, mut wa) = (0.0_f64, 0.0_f64);
    for (delta, draws) in [(f64::EPSILON, 16), (1e-14, 4), (1e-12, 4)] {
        for seed in 0..draws {
            let tr = perturbed(&demo, delta, seed);
            let m = PoseModel::Rhythmic(
                RhythmicCartesianDmp::learn(&[tr], &LearnOptions::with_basis(30)).unwrap(),
            );
            let (v, a) = check(&m, 0.6, 0.5, 2.0);
            (wv, wa) = (wv.max(v), wa.max(a));
        }
    }
    eprintln!("24 perturbed wipes: worst |v| {wv:.4}, |a| {wa:.4} of the limits");
}

#[test]
fn discrete_pose_limits_hold_on_the_same_path() {
    let m = PoseModel::Discrete(
        CartesianDmp::learn(&[pose_demo(DT, 1.0)], &LearnOptions::with_basis(30)).unwrap(),
    );
    check(&m, 0.5, 0.4, 2.0);
    check(&m, 0.8, 0.25, 2.0);
}

#[test]
fn rhythmic_pose_limits_hold_on_the_same_path() {
    let m = PoseModel::Rhythmic(
        RhythmicCartesianDmp::learn(&[wipe(DT, 2.0)], &LearnOptions::with_basis(30)).unwrap(),
    );
    check(&m, 0.6, 0.5, 2.0);
}

#[test]
fn pose_limits_with_an_obstacle() {
    let dmp = CartesianDmp::learn(&[pose_demo(DT, 1.0)], &LearnOptions::with_basis(30)).unwrap();
    let m = PoseModel::Discrete(dmp);
    let o = opts();
    let free = m.rollout(&o).unwrap();
    let vmax: Vec<f64> = peaks(&free.velocity)
        .iter()
        .chain(&peaks(&free.angular_velocity))
        .map(|v| 0.5 * v)
        .collect();
    let mut limits = Limits::new(6, vmax.clone(), Vec::new(), DT).unwrap();
    let mut avoid = ObstacleAvoidance::new(
        3,
        vec![Obstacle {
            center: [0.5, -0.1, 0.35],
            radius: 0.0,
        }],
    )
    .unwrap();
    let lim = m
        .rollout_limited(&o, &mut limits, &mut [&mut avoid])
        .unwrap();
    let tr = &lim.trajectory;
    let (lv, _) = worst(&tr.velocity, &vmax[..3], &[1.0; 3]);
    let (wv, _) = worst(&tr.angular_velocity, &vmax[3..], &[1.0; 3]);
    assert!(
        lv <= 1.0 + VEL_TOL && wv <= 1.0 + VEL_TOL,
        "velocity {lv} {wv}"
    );
    let last = tr.len() - 1;
    let end = free.len() - 1;
    let e_rot = tr.quaternion(last).angle_to(free.quaternion(end));
    assert!(e_rot < 1e-3, "end orientation {e_rot} rad");
}

#[test]
fn bad_pose_limits_are_errors() {
    let m = PoseModel::Discrete(
        CartesianDmp::learn(&[pose_demo(DT, 1.0)], &LearnOptions::with_basis(20)).unwrap(),
    );
    // three values (the position only) for a pose: the count is named
    let mut l = Limits::new(3, vec![1.0; 3], Vec::new(), DT).unwrap();
    let e = m.rollout_limited(&opts(), &mut l, &mut []).unwrap_err();
    assert!(e.to_string().contains("vx, vy, vz, wx, wy, wz"), "{e}");
    // limits so low that the movement cannot finish
    let mut l = Limits::new(6, vec![1e-9; 6], Vec::new(), DT).unwrap();
    let e = m.rollout_limited(&opts(), &mut l, &mut []).unwrap_err();
    assert!(e.to_string().contains("too low"), "{e}");
}

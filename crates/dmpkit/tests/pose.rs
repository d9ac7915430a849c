//! Cartesian pose DMPs (docs/MODEL.md §14): unit quaternions at every step, convergence,
//! temporal and rotational invariance, sign-flipped demonstrations, one clock for position
//! and orientation, the goal filter on the sphere, rhythmic orientation, hostile inputs.
use dmpkit::coupling::{CouplingTerm, Holding, PointMass};
use dmpkit::model::PoseModel;
use dmpkit::pose::{Pose, PoseRolloutOptions};
use dmpkit::*;
use proptest::prelude::*;
use std::f64::consts::PI;

mod common;
use common::{demo_orientation, pose_demo, q, wipe};

fn learned(n: usize) -> CartesianDmp {
    CartesianDmp::learn(&[pose_demo(0.001, 1.0)], &LearnOptions::with_basis(n)).unwrap()
}

/// Rollout options with start and goal orientations rotated by `rot` (positions kept).
fn rotated(s: Pose, g: Pose, rot: Quaternion) -> PoseRolloutOptions {
    let turn = |p: Pose| Pose {
        orientation: rot * p.orientation,
        ..p
    };
    PoseRolloutOptions {
        start: Some(turn(s)),
        goal: Some(turn(g)),
        ..Default::default()
    }
}

fn max_angle(a: &pose::PoseTrajectory, b: &pose::PoseTrajectory) -> f64 {
    assert_eq!(a.len(), b.len());
    (0..a.len())
        .map(|k| a.quaternion(k).angle_to(b.quaternion(k)))
        .fold(0.0, f64::max)
}

#[test]
fn reproduces_the_demonstration() {
    let demo = pose_demo(0.001, 1.0);
    let dmp = learned(50);
    let e = dmp.reproduction_error(&demo).unwrap();
    // the linear DMP of eq. 2.1 on ε reproduces like the position DMP: measured at 50
    // kernels 1.7·10⁻⁶ (position, range 0.4) and 4.4·10⁻⁶ rad (orientation, a 1.7 rad
    // turn; worst sample 2.3·10⁻⁵ rad); the bounds leave a factor ≈ 5 for other platforms'
    // libm and summation order
    assert!(e.position < 1e-5, "{e:?}");
    assert!(e.orientation < 2e-5 && e.orientation_max < 1e-4, "{e:?}");
    let r = dmp.rollout(&PoseRolloutOptions::default()).unwrap();
    let last = r.quaternion(r.len() - 1);
    assert!(last.angle_to(demo_orientation(1.0, 1.0)) < 1e-4);
}

#[test]
fn unit_norm_at_every_step_of_long_runs() {
    let dmp = learned(20);
    let mut st = dmp.start();
    let mut worst: f64 = 0.0;
    for _ in 0..200_000 {
        dmp.step(&mut st, 0.001).unwrap();
        worst = worst.max((st.orientation.norm() - 1.0).abs());
    }
    assert!(worst < 1e-12, "norm error {worst}");
    // and it stays at the goal (200 τ later)
    assert!(st.orientation.angle_to(dmp.goal_pose().orientation) < 1e-12);
    let r = RhythmicCartesianDmp::learn(&[wipe(0.002, 3.0)], &LearnOptions::default()).unwrap();
    let mut st = r.start();
    let mut worst: f64 = 0.0;
    for _ in 0..200_000 {
        r.step(&mut st, 0.002).unwrap();
        worst = worst.max((st.orientation.norm() - 1.0).abs());
        assert!(st.angular_velocity.iter().all(|v| v.is_finite()));
    }
    assert!(worst < 1e-12, "rhythmic norm error {worst}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn converges_to_the_goal_from_random_starts(
        a in prop::array::uniform3(-1.0f64..1.0),
        angle in 0.0f64..3.1,
        b in prop::array::uniform3(-1.0f64..1.0),
        gangle in 0.0f64..3.1,
        flip in any::<bool>(),
        tau in 0.5f64..2.0,
    ) {
        prop_assume!(a.iter().map(|v| v * v).sum::<f64>() > 1e-3);
        prop_assume!(b.iter().map(|v| v * v).sum::<f64>() > 1e-3);
        let dmp = learned(20);
        let start = q(a, angle);
        let goal = if flip { -q(b, gangle) } else { q(b, gangle) };
        let o = PoseRolloutOptions {
            start: Some(Pose { position: [0.0; 3], orientation: start }),
            goal: Some(Pose { position: [1.0, 0.0, 0.0], orientation: goal }),
            tau: Some(tau),
            duration: Some(5.0 * tau),
            ..Default::default()
        };
        let r = dmp.rollout(&o).unwrap();
        prop_assert!(r.quaternion(0).angle_to(start) < 1e-12);
        let end = r.quaternion(r.len() - 1);
        // 4τ after the forcing term has faded, the critically damped error is e^{-50}-small
        prop_assert!(end.angle_to(goal) < 1e-6, "{}", end.angle_to(goal));
        for k in 0..r.len() {
            prop_assert!((r.quaternion(k).norm() - 1.0).abs() < 1e-12);
        }
    }
}

#[test]
fn the_same_path_at_tau_1_2_4() {
    let dmp = learned(20);
    let base = dmp.rollout(&PoseRolloutOptions::default()).unwrap();
    for k in [1.0, 2.0, 4.0] {
        // dt scaled with τ: the very same steps
        let o = PoseRolloutOptions {
            tau: Some(k),
            dt: Some(0.001 * k),
            ..Default::default()
        };
        let r = dmp.rollout(&o).unwrap();
        assert!(
            max_angle(&base, &r) < 1e-12,
            "τ = {k}: {}",
            max_angle(&base, &r)
        );
        for (j, (a, b)) in base
            .angular_velocity
            .iter()
            .zip(&r.angular_velocity)
            .enumerate()
        {
            assert!((a / k - b).abs() < 1e-9 * (1.0 + a.abs()), "ω at {j}");
        }
        // at the model's own dt: the same path within the step's interpolation error
        let o = PoseRolloutOptions {
            tau: Some(k),
            ..Default::default()
        };
        let r = dmp.rollout(&o).unwrap();
        let worst = (0..base.len())
            .map(|i| {
                let t = i as f64 * 0.001 * k;
                let j = (t / 0.001).round() as usize;
                base.quaternion(i).angle_to(r.quaternion(j))
            })
            .fold(0.0, f64::max);
        assert!(worst < 1e-6, "τ = {k}: {worst}");
    }
}

#[test]
fn rotating_start_and_goal_rotates_the_orientation_path() {
    let dmp = learned(20);
    let base = dmp.rollout(&PoseRolloutOptions::default()).unwrap();
    let (s, g) = (dmp.start_pose(), dmp.goal_pose());
    for rot in [
        q([0.0, 0.0, 1.0], 0.9),
        q([1.0, -2.0, 0.5], 2.5),
        q([0.3, 0.3, 1.0], -3.0),
    ] {
        let r = dmp.rollout(&rotated(s, g, rot)).unwrap();
        let mut worst: f64 = 0.0;
        for k in 0..r.len() {
            worst = worst.max((rot * base.quaternion(k)).angle_to(r.quaternion(k)));
            let w0 = &base.angular_velocity[3 * k..3 * k + 3];
            let w = rot.rotate([w0[0], w0[1], w0[2]]);
            for (a, b) in w.iter().zip(&r.angular_velocity[3 * k..3 * k + 3]) {
                assert!((a - b).abs() < 1e-10, "ω rotates with R");
            }
        }
        assert!(worst < 1e-12, "{worst}");
    }
}

#[test]
fn sign_flipped_demonstrations_give_the_same_model() {
    let demo = pose_demo(0.001, 1.0);
    let o = LearnOptions::with_basis(20);
    let a = CartesianDmp::learn(std::slice::from_ref(&demo), &o).unwrap();
    // every quaternion negated, and sporadic flips
    let mut neg = demo.clone();
    let mut sporadic = demo.clone();
    for (k, row) in neg.y.chunks_exact_mut(7).enumerate() {
        row[3..7].iter_mut().for_each(|v| *v = -*v);
        if k % 7 == 3 || (300..420).contains(&k) {
            let r = &mut sporadic.y[7 * k + 3..7 * k + 7];
            r.iter_mut().for_each(|v| *v = -*v);
        }
    }
    let b = CartesianDmp::learn(&[neg], &o).unwrap();
    let c = CartesianDmp::learn(&[sporadic], &o).unwrap();
    assert_eq!(a.dmp().weights_flat(), b.dmp().weights_flat());
    assert_eq!(a.dmp().weights_flat(), c.dmp().weights_flat());
    let (ra, rc) = (
        a.rollout(&Default::default()).unwrap(),
        c.rollout(&Default::default()).unwrap(),
    );
    assert_eq!(max_angle(&ra, &rc), 0.0);
    // a non-unit demonstration is normalised: the same model
    let mut scaled = demo.clone();
    for row in scaled.y.chunks_exact_mut(7) {
        row[3..7].iter_mut().for_each(|v| *v *= 3.0);
    }
    let s = CartesianDmp::learn(&[scaled], &o).unwrap();
    let w = s.dmp().weights_flat();
    for (x, y) in w.iter().zip(a.dmp().weights_flat()) {
        assert!((x - y).abs() <= 1e-9 * (1.0 + y.abs()));
    }
    // start and goal in either hemisphere: the same orientations
    let (st, g) = (a.start_pose(), a.goal_pose());
    let flipped = PoseRolloutOptions {
        start: Some(Pose {
            orientation: -st.orientation,
            ..st
        }),
        goal: Some(Pose {
            orientation: -g.orientation,
            ..g
        }),
        ..Default::default()
    };
    let rf = a.rollout(&flipped).unwrap();
    assert!(max_angle(&ra, &rf) < 1e-12);
}

/// A coupling term that records nothing and blocks the position: the holding of eqs.
/// 3.8–3.11 with a PD point mass held for t ∈ [0.3, 0.8) s.
struct Held {
    hold: Holding,
    mass: PointMass,
}

impl CouplingTerm for Held {
    fn coupling(&mut self, cx: &dmpkit::coupling::Context<'_>, ct: &mut [f64]) -> f64 {
        self.hold.coupling(cx, ct)
    }
    fn tau_factor(&self, cx: &dmpkit::coupling::Context<'_>) -> f64 {
        self.hold.tau_factor(cx)
    }
    fn advance(&mut self, cx: &dmpkit::coupling::Context<'_>, dt: f64) {
        let blocked = cx.t >= 0.3 && cx.t < 0.8;
        self.mass.step(dt, cx.y, cx.yd, blocked).unwrap();
        self.hold.actual.copy_from_slice(&self.mass.y);
        self.hold.advance(cx, dt);
    }
}

/// The first time at which both the position and the orientation have covered 99 % of
/// their way to the goal: `(t_position, t_orientation)`.
fn finish_times(dmp: &CartesianDmp, r: &pose::PoseTrajectory) -> (f64, f64) {
    let (s, g) = (dmp.start_pose(), dmp.goal_pose());
    let dist = |p: &[f64]| {
        (0..3)
            .map(|j| (p[j] - g.position[j]).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let (d0, a0) = (dist(&s.position), s.orientation.angle_to(g.orientation));
    // the last sample still farther than 1 % of the way, plus one step
    let last_far = |far: &dyn Fn(usize) -> bool| {
        let k = (0..r.len()).rev().find(|&k| far(k)).unwrap();
        r.t[k + 1]
    };
    (
        last_far(&|k| dist(&r.position[3 * k..3 * k + 3]) > 0.01 * d0),
        last_far(&|k| r.quaternion(k).angle_to(g.orientation) > 0.01 * a0),
    )
}

#[test]
fn one_clock_for_position_and_orientation() {
    let dmp = learned(20);
    let o = PoseRolloutOptions {
        duration: Some(4.0),
        ..Default::default()
    };
    let free = dmp.rollout(&o).unwrap();
    let start = dmp.start();
    let mut held = Held {
        hold: Holding::new(start.position()),
        mass: PointMass::new(start.position()),
    };
    let mut phases = Vec::new();
    let r = dmp
        .rollout_with(&o, &mut [&mut held], |_, st| phases.push(st.state.phase[0]))
        .unwrap();
    // while the position is held the phase nearly stops, and the orientation waits with it
    let turned =
        |tr: &pose::PoseTrajectory, a: usize, b: usize| tr.quaternion(a).angle_to(tr.quaternion(b));
    let (a, b) = (400, 750);
    assert!(
        turned(&r, a, b) < 0.25 * turned(&free, a, b),
        "held {} free {}",
        turned(&r, a, b),
        turned(&free, a, b)
    );
    assert!(
        phases[b] > 0.5 * phases[a],
        "the phase barely moved while held"
    );
    // position and orientation finish together: holding delays both by the same time
    let (fp, fo) = finish_times(&dmp, &free);
    let (hp, ho) = finish_times(&dmp, &r);
    let (dp, d_o) = (hp - fp, ho - fo);
    assert!(dp > 0.3, "the hold delays the position by {dp} s");
    // the orientation, not held itself, waits for most of it (measured: 1.16 s and
    // 0.97 s; on separate clocks it would not wait at all). The position's extra delay is
    // the hold's own push C_t = k_t e, which acts on the position only.
    assert!(
        d_o > 0.75 * dp && d_o <= dp,
        "delays: position {dp} s, orientation {d_o} s"
    );
    let left = r
        .quaternion(r.len() - 1)
        .angle_to(dmp.goal_pose().orientation);
    assert!(left < 1e-4, "{left}");
    // a slower τ stretches both alike
    let slow = dmp
        .rollout(&PoseRolloutOptions {
            tau: Some(2.0),
            duration: Some(8.0),
            ..Default::default()
        })
        .unwrap();
    let (sp, so) = finish_times(&dmp, &slow);
    assert!(
        (sp - 2.0 * fp).abs() < 0.003 && (so - 2.0 * fo).abs() < 0.003,
        "{sp} {so}"
    );
}

#[test]
fn a_goal_near_the_start_does_not_blow_up() {
    let dmp = learned(20);
    let o = PoseRolloutOptions {
        duration: Some(3.0),
        ..Default::default()
    };
    let base = dmp.rollout(&o).unwrap();
    let (s, g) = (dmp.start_pose(), dmp.goal_pose());
    let learned_turn = s.orientation.angle_to(g.orientation);
    // the largest angle from the goal along the path (|ε| at its peak)
    let peak = |r: &pose::PoseTrajectory, goal: Quaternion| {
        (0..r.len())
            .map(|k| r.quaternion(k).angle_to(goal))
            .fold(0.0, f64::max)
    };
    let base_peak = peak(&base, g.orientation);
    let base_end = base.quaternion(base.len() - 1).angle_to(g.orientation);
    for small in [1e-3, 1e-6, 0.0] {
        let goal = s.orientation * q([0.0, 1.0, 0.0], small);
        let o = PoseRolloutOptions {
            goal: Some(Pose {
                orientation: goal,
                ..g
            }),
            ..o.clone()
        };
        let r = dmp.rollout(&o).unwrap();
        // |ε(t)| is the learned one times the ratio of the turns (ε = s M u, M a rotation):
        // no magnification; 10⁻⁹ relative for rounding
        let ratio = small / learned_turn;
        let p = peak(&r, goal);
        assert!(
            p <= base_peak * ratio * (1.0 + 1e-9) + 1e-11,
            "goal {small} rad from the start: peak {p}, learned {base_peak}"
        );
        // and so is the remaining error at the end
        let end = r.quaternion(r.len() - 1).angle_to(goal);
        // (10⁻¹¹: the frame's scale has a floor of 10⁻¹² for a goal equal to the start)
        assert!(
            end <= base_end * ratio * (1.0 + 1e-9) + 1e-11,
            "{small}: end {end}"
        );
    }
}

#[test]
fn goal_opposite_the_start_is_a_half_turn_on_the_learned_side() {
    let dmp = learned(20);
    let s = dmp.start_pose().orientation;
    let axis = dmp.orientation().start_error;
    // exactly half a turn away, about an axis perpendicular to the learned one, and about
    // the learned one
    for ax in [[axis[1], -axis[0], 0.0], axis] {
        let goal = s * q(ax, PI);
        let o = PoseRolloutOptions {
            goal: Some(Pose {
                orientation: goal,
                ..dmp.goal_pose()
            }),
            duration: Some(5.0),
            ..Default::default()
        };
        let r = dmp.rollout(&o).unwrap();
        assert!(r.orientation.iter().all(|v| v.is_finite()));
        let end = r.quaternion(r.len() - 1);
        assert!(end.angle_to(goal) < 1e-6, "{}", end.angle_to(goal));
        // deterministic: the same call gives the same path
        assert_eq!(r, dmp.rollout(&o).unwrap());
    }
}

#[test]
fn goal_filter_on_the_sphere_moves_smoothly() {
    let dmp = learned(20);
    let new_goal = dmp.goal_pose().orientation * q([1.0, 0.0, 0.0], 1.0);
    let o = PoseRolloutOptions {
        duration: Some(3.0),
        ..Default::default()
    };
    let mk = |alpha: Option<f64>| {
        dmp.rollout_with(&o, &mut [], |k, st| {
            if k == 0 {
                st.state.alpha_g = alpha;
            }
            if k == 500 {
                st.goal_orientation_target = new_goal;
                if alpha.is_none() {
                    st.goal_orientation = new_goal;
                }
            }
        })
        .unwrap()
    };
    for alpha in [Some(12.5), None] {
        let r = mk(alpha);
        // orientation and angular velocity continuous: no step jumps beyond the speed
        let mut worst_dq: f64 = 0.0;
        let mut worst_dw: f64 = 0.0;
        for k in 1..r.len() {
            worst_dq = worst_dq.max(r.quaternion(k).angle_to(r.quaternion(k - 1)));
            for j in 0..3 {
                worst_dw = worst_dw
                    .max((r.angular_velocity[3 * k + j] - r.angular_velocity[3 * k - 3 + j]).abs());
            }
        }
        assert!(worst_dq < 0.01, "{alpha:?}: orientation jumps {worst_dq}");
        let end = r.quaternion(r.len() - 1);
        assert!(
            end.angle_to(new_goal) < 1e-5,
            "{alpha:?}: {}",
            end.angle_to(new_goal)
        );
        if alpha.is_some() {
            // with the filter the angular velocity changes by small steps
            assert!(worst_dw < 0.05, "ω jumps {worst_dw}");
        }
    }
}

/// A wiping motion: the tool oscillates about a mean orientation while the hand circles.
#[test]
fn rhythmic_orientation_reproduces_and_rotates_with_the_anchor() {
    let demo = wipe(0.001, 3.0);
    let dmp =
        RhythmicCartesianDmp::learn(std::slice::from_ref(&demo), &LearnOptions::with_basis(30))
            .unwrap();
    assert!(
        (2.0 * PI * dmp.tau() - 1.0).abs() < 1e-4,
        "period {}",
        2.0 * PI * dmp.tau()
    );
    let e = dmp.reproduction_error(&demo).unwrap();
    // measured: 4.6·10⁻⁶ rad and 1.6·10⁻⁶ over the 3 periods (the period is found to
    // 4·10⁻⁶ s); a factor ≈ 5 of margin
    assert!(e.orientation < 2e-5 && e.position < 1e-5, "{e:?}");
    // the same phase oscillator drives both: one phase in the state
    let st = dmp.start();
    assert_eq!(st.state.phase, [0.0, 0.0]);
    // a rotated anchor rotates the whole periodic motion
    let rot = q([1.0, 1.0, 0.0], 0.8);
    let (s, g) = (dmp.start_pose(), dmp.goal_pose());
    let base = dmp.rollout(&Default::default()).unwrap();
    let r = dmp.rollout(&rotated(s, g, rot)).unwrap();
    let worst = (0..r.len())
        .map(|k| (rot * base.quaternion(k)).angle_to(r.quaternion(k)))
        .fold(0.0, f64::max);
    assert!(worst < 1e-12, "{worst}");
    // amplitude 0 collapses the motion onto the anchor once the start has decayed
    let flat = dmp
        .rollout(&PoseRolloutOptions {
            amplitude: Some(0.0),
            duration: Some(4.0),
            ..Default::default()
        })
        .unwrap();
    let end = flat.quaternion(flat.len() - 1);
    let c = dmp.dmp().goal();
    let anchor = g.orientation * Quaternion::from_rotation_vector([c[3], c[4], c[5]]);
    assert!(end.angle_to(anchor) < 1e-6, "{}", end.angle_to(anchor));
}

#[test]
fn model_files_round_trip() {
    let dmp = learned(15);
    let m = PoseModel::Discrete(dmp.clone());
    let back = PoseModel::from_json(&m.to_json()).unwrap();
    assert_eq!(back, m);
    let r = RhythmicCartesianDmp::learn(&[wipe(0.002, 2.0)], &LearnOptions::default()).unwrap();
    let m = PoseModel::Rhythmic(r);
    assert_eq!(PoseModel::from_json(&m.to_json()).unwrap(), m);
    // the other loader names the right one
    let e = Model::from_json(&m.to_json()).unwrap_err().to_string();
    assert!(e.contains("PoseModel"), "{e}");
    assert!(dmpkit::model::is_pose_file(&m.to_json()));
    let plain = Model::Discrete(dmp.dmp().clone()).to_json();
    assert!(!dmpkit::model::is_pose_file(&plain));
    let e = PoseModel::from_json(&plain).unwrap_err().to_string();
    assert!(e.contains("Model::from_json"), "{e}");
    // a broken orientation is refused with its field
    let json = PoseModel::Discrete(dmp).to_json();
    let zero = json.replacen("\"start\": [", "\"start\": [0.0, 0.0, 0.0, 0.0, 9,", 1);
    assert!(PoseModel::from_json(&zero).is_err());
    let v2 = json.replace("\"version\": 3", "\"version\": 2");
    assert!(PoseModel::from_json(&v2)
        .unwrap_err()
        .to_string()
        .contains("version 2"));
}

#[test]
fn hostile_inputs_give_errors_not_panics() {
    let good = pose_demo(0.001, 1.0);
    let o = LearnOptions::with_basis(10);
    // a zero quaternion, a NaN: the sample is named
    for bad in [0.0, f64::NAN] {
        let mut d = good.clone();
        d.y[7 * 100 + 3..7 * 100 + 7].fill(bad);
        let e = CartesianDmp::learn(&[d], &o).unwrap_err().to_string();
        // samples count from 1: row index 100 is sample 101, the column qw is named
        assert!(e.contains("sample 101") && e.contains("qw"), "{e}");
    }
    // six columns
    let six = Trajectory::from_fn(6, 0.001, 1.0, |t, y| y.fill(t)).unwrap();
    let e = CartesianDmp::learn(&[six], &o).unwrap_err().to_string();
    assert!(e.contains("7 columns"), "{e}");
    // an orientation that returns to its start under the goal-offset scaling
    let closed = Trajectory::from_fn(7, 0.001, 1.0, |t, y| {
        y[0] = t;
        let qq = Quaternion::from_rotation_vector([0.0, 0.0, (PI * t).sin()]).to_array();
        y[3..7].copy_from_slice(&qq);
    })
    .unwrap();
    let e = CartesianDmp::learn(std::slice::from_ref(&closed), &o)
        .unwrap_err()
        .to_string();
    assert!(e.contains("amplitude"), "{e}");
    // … which the amplitude scaling learns
    let amp = LearnOptions {
        scaling: Some(ForcingScale::Amplitude),
        ..o.clone()
    };
    let m = CartesianDmp::learn(
        std::slice::from_ref(&closed),
        &LearnOptions { n_basis: 30, ..amp },
    )
    .unwrap();
    let err = m.reproduction_error(&closed).unwrap();
    assert!(err.orientation < 1e-3, "{err:?}");
    assert!(CartesianDmp::learn(
        std::slice::from_ref(&good),
        &LearnOptions {
            trim: true,
            ..o.clone()
        }
    )
    .is_err());
    // bad rollout options
    let dmp = CartesianDmp::learn(&[good], &o).unwrap();
    let zero_goal = Pose {
        position: [0.0; 3],
        orientation: Quaternion::new(0.0, 0.0, 0.0, 0.0),
    };
    for opts in [
        PoseRolloutOptions {
            goal: Some(zero_goal),
            ..Default::default()
        },
        PoseRolloutOptions {
            start: Some(Pose {
                position: [f64::NAN, 0.0, 0.0],
                orientation: Quaternion::IDENTITY,
            }),
            ..Default::default()
        },
        PoseRolloutOptions {
            tau: Some(-1.0),
            ..Default::default()
        },
        PoseRolloutOptions {
            dt: Some(0.0),
            ..Default::default()
        },
        PoseRolloutOptions {
            amplitude: Some(2.0),
            ..Default::default()
        },
    ] {
        let e = dmp.rollout(&opts).unwrap_err().to_string();
        assert!(!e.is_empty() && !e.contains('\n'), "{e}");
    }
    assert!(Pose::from_slice(&[0.0; 6], "goal").is_err());
    assert!(Pose::from_slice(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], "goal").is_err());
    let p = Pose::from_slice(&[1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 2.0], "goal").unwrap();
    assert_eq!(p.orientation, Quaternion::new(0.0, 0.0, 0.0, 1.0));
    // a state written with a zero goal orientation is refused, the state unchanged
    let mut st = dmp.start();
    dmp.step(&mut st, 0.001).unwrap();
    st.goal_orientation = Quaternion::new(0.0, 0.0, 0.0, 0.0);
    let before = st.state.clone();
    assert!(dmp.step(&mut st, 0.001).is_err());
    assert_eq!(st.state, before);
    st.goal_orientation = Quaternion::new(f64::NAN, 0.0, 0.0, 0.0);
    assert!(dmp.step(&mut st, 0.001).is_err());
    st.goal_orientation = dmp.goal_pose().orientation;
    assert!(dmp.step(&mut st, -1.0).is_err());
    assert!(dmp.step(&mut st, 0.001).is_ok());
    assert!(st.orientation.to_array().iter().all(|v| v.is_finite()));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]
    /// Start and goal rotated together by any `R`: the whole orientation path is rotated by
    /// `R` (ε is measured in the goal's frame, so it does not change at all; measured
    /// residual ≈ 10⁻¹⁵ rad).
    #[test]
    fn any_rotation_of_start_and_goal_rotates_the_path(
        axis in prop::array::uniform3(-1.0f64..1.0),
        angle in -PI..PI,
        shift in prop::array::uniform3(-1.0f64..1.0),
    ) {
        prop_assume!(axis.iter().map(|v| v * v).sum::<f64>() > 1e-3);
        let dmp = learned(20);
        let rot = q(axis, angle);
        let (s, g) = (dmp.start_pose(), dmp.goal_pose());
        let moved = |p: Pose| Pose {
            position: [0, 1, 2].map(|j| p.position[j] + shift[j]),
            orientation: rot * p.orientation,
        };
        let base = dmp.rollout(&PoseRolloutOptions::default()).unwrap();
        let r = dmp
            .rollout(&PoseRolloutOptions {
                start: Some(moved(s)),
                goal: Some(moved(g)),
                ..Default::default()
            })
            .unwrap();
        let worst = (0..r.len())
            .map(|k| (rot * base.quaternion(k)).angle_to(r.quaternion(k)))
            .fold(0.0, f64::max);
        prop_assert!(worst < 1e-12, "{}", worst);
        // the position is translated (eq. 2.1 is linear in y and g)
        let last = r.len() - 1;
        for (j, sh) in shift.iter().enumerate() {
            let d = r.position[3 * last + j] - base.position[3 * last + j] - sh;
            prop_assert!(d.abs() < 1e-9);
        }
    }
}

#[test]
fn rhythmic_orientation_is_periodic() {
    let dmp =
        RhythmicCartesianDmp::learn(&[wipe(0.001, 3.0)], &LearnOptions::with_basis(30)).unwrap();
    let period = 2.0 * PI * dmp.tau();
    // a step of period/1000: sample k + 1000 is one period after sample k
    let r = dmp
        .rollout(&PoseRolloutOptions {
            dt: Some(period / 1000.0),
            duration: Some(5.0 * period),
            ..Default::default()
        })
        .unwrap();
    for cycle in 1..4 {
        let worst = (0..1000)
            .map(|k| {
                let a = cycle * 1000 + k;
                r.quaternion(a).angle_to(r.quaternion(a + 1000))
            })
            .fold(0.0, f64::max);
        // the limit cycle repeats to rounding once the start's transient (none here: the
        // start is on the cycle) has gone; 10⁻⁹ rad
        assert!(worst < 1e-9, "cycle {cycle}: {worst}");
    }
    // and it is the demonstrated one: the orientation turns by what the wipe turns
    let span = (0..1000)
        .map(|k| r.quaternion(1000 + k).angle_to(r.quaternion(1000)))
        .fold(0.0, f64::max);
    let demo = wipe(0.001, 1.0);
    let qs = dmpkit::pose::continuous_quaternions(&demo, 0).unwrap();
    let demo_span = qs.iter().map(|x| x.angle_to(qs[0])).fold(0.0, f64::max);
    assert!((span - demo_span).abs() < 1e-3, "{span} vs {demo_span}");
}

#[test]
fn a_position_that_returns_is_scaled_by_its_amplitude() {
    // z goes out and comes back: the automatic scaling gives it eq. 2.19, the other
    // position DOFs and the orientation keep the start→goal scaling
    let mut demo = pose_demo(0.001, 1.0);
    for (k, row) in demo.y.chunks_exact_mut(7).enumerate() {
        row[2] = 0.5 + 0.2 * (PI * k as f64 / 1000.0).sin();
    }
    let dmp =
        CartesianDmp::learn(std::slice::from_ref(&demo), &LearnOptions::with_basis(30)).unwrap();
    assert!(dmp.dmp().amplitude_scaled(2) && !dmp.dmp().amplitude_scaled(0));
    assert!((3..6).all(|j| !dmp.dmp().amplitude_scaled(j)));
    assert!(dmp.orientation().rotation_scaled());
    let e = dmp.reproduction_error(&demo).unwrap();
    // 30 kernels: as accurate as the 20-kernel fit of the plain demonstration (10⁻⁴)
    assert!(e.position < 1e-4 && e.orientation < 1e-4, "{e:?}");
    let m = PoseModel::Discrete(dmp);
    assert_eq!(PoseModel::from_json(&m.to_json()).unwrap(), m);
}

/// A coupling term that only slows the movement: `τ → 1.7 τ`.
struct Slow;

impl CouplingTerm for Slow {
    fn coupling(&mut self, _cx: &dmpkit::coupling::Context<'_>, _ct: &mut [f64]) -> f64 {
        0.0
    }
    fn tau_factor(&self, _cx: &dmpkit::coupling::Context<'_>) -> f64 {
        1.7
    }
    fn advance(&mut self, _cx: &dmpkit::coupling::Context<'_>, _dt: f64) {}
}

#[test]
fn goal_filter_keeps_omega_continuous_under_a_tau_factor() {
    let dmp = learned(20);
    let new_goal = dmp.goal_pose().orientation * q([0.0, 1.0, 1.0], 0.8);
    let o = PoseRolloutOptions {
        duration: Some(3.0),
        ..Default::default()
    };
    let r = dmp
        .rollout_with(&o, &mut [&mut Slow], |k, st| {
            if k == 0 {
                st.state.alpha_g = Some(12.5);
            }
            if k == 500 {
                st.goal_orientation_target = new_goal;
            }
        })
        .unwrap();
    let dw: Vec<f64> = (1..r.len())
        .map(|k| {
            (0..3)
                .map(|j| (r.angular_velocity[3 * k + j] - r.angular_velocity[3 * k - 3 + j]).abs())
                .fold(0.0, f64::max)
        })
        .collect();
    // no isolated jump: each step's change of ω is within twice its neighbours' (ω̇ is
    // continuous but for the goal's own start, which changes ω̇, not ω; a jump from a
    // τ mismatch in the reframe was 200× the neighbours')
    for k in 1..dw.len() - 1 {
        let near = dw[k - 1].max(dw[k + 1]);
        assert!(
            dw[k] <= 2.0 * near + 1e-9,
            "step {k}: Δω {} vs {near}",
            dw[k]
        );
    }
    let end = r.quaternion(r.len() - 1);
    assert!(end.angle_to(new_goal) < 1e-3, "{}", end.angle_to(new_goal));
}

/// Closed loop (`PoseDmp::set_measured`): the state's own outputs handed back change it by
/// rounding only; from a pushed pose (position and orientation thrown off, spinning) the
/// attractor reaches the goal pose; bad measurements leave the state as it was.
#[test]
fn measured_pose_state() {
    let dmp = learned(30);
    let (mut a, mut b) = (dmp.start(), dmp.start());
    for _ in 0..1200 {
        dmp.step(&mut a, 0.001).unwrap();
        let (p, v) = (b.position().to_vec(), b.velocity().to_vec());
        let (o, w) = (b.orientation.to_array(), b.angular_velocity);
        dmp.set_measured(&mut b, (&p, &v), o, w).unwrap();
        dmp.step(&mut b, 0.001).unwrap();
    }
    let angle = a.orientation.angle_to(b.orientation);
    let dp = (0..3)
        .map(|j| (a.position()[j] - b.position()[j]).abs())
        .fold(0.0, f64::max);
    println!("measured own state vs internal step after 1.2 s: {angle:.1e} rad, {dp:.1e} m");
    assert!(angle < 1e-9 && dp < 1e-9, "{angle} rad, {dp} m");
    // a push at 0.4 s: 0.3 rad about x, 2 rad/s, 5 cm, 0.5 m/s
    let mut st = dmp.start();
    for k in 0..3000 {
        if k == 400 {
            let turn = q([1.0, 0.0, 0.0], 0.3) * st.orientation;
            let mut p = st.position().to_vec();
            p[0] += 0.05;
            let mut v = st.velocity().to_vec();
            v[1] += 0.5;
            let w = [
                st.angular_velocity[0] + 2.0,
                st.angular_velocity[1],
                st.angular_velocity[2],
            ];
            // the other hemisphere's sign of the same orientation
            let o = turn.to_array().map(|x| -x);
            dmp.set_measured(&mut st, (&p, &v), o, w).unwrap();
        }
        dmp.step(&mut st, 0.001).unwrap();
    }
    let goal = dmp.goal_pose();
    let err = st.orientation.angle_to(goal.orientation);
    assert!(err < 1e-4, "orientation error after the push: {err} rad");
    for j in 0..3 {
        assert!((st.position()[j] - goal.position[j]).abs() < 1e-4);
    }
    assert!((st.orientation.norm() - 1.0).abs() < 1e-12);
    // bad measurements
    let before = (
        st.position().to_vec(),
        st.orientation.to_array(),
        st.angular_velocity,
    );
    let zero = [0.0; 3];
    for (p, o, w) in [
        (&[0.0, 0.0][..], [1.0, 0.0, 0.0, 0.0], zero),
        (&[0.0, f64::NAN, 0.0][..], [1.0, 0.0, 0.0, 0.0], zero),
        (&[0.0; 3][..], [0.0; 4], zero),
        (
            &[0.0; 3][..],
            [1.0, 0.0, 0.0, 0.0],
            [f64::INFINITY, 0.0, 0.0],
        ),
    ] {
        assert!(dmp.set_measured(&mut st, (p, &[0.0; 3]), o, w).is_err());
        let now = (
            st.position().to_vec(),
            st.orientation.to_array(),
            st.angular_velocity,
        );
        assert_eq!(now, before);
    }
}

/// A reach that does not turn (a translation with a fixed tool orientation, the common
/// case) is learned: the orientation DOFs get zero weights and hold the orientation to
/// rounding, the position reproduces, and a new goal orientation is reached.
#[test]
fn a_reach_without_a_turn_is_learned() {
    let q = Quaternion::new(0.9, 0.1, -0.3, 0.2).unit("q").unwrap();
    let mut demo = dmpkit::demos::pose_reach(0.002, 1.0).unwrap();
    for row in demo.y.chunks_exact_mut(7) {
        row[3..].copy_from_slice(&q.to_array());
    }
    let dmp = CartesianDmp::learn(&[demo.clone()], &LearnOptions::with_basis(30)).unwrap();
    let roll = dmp.rollout(&PoseRolloutOptions::default()).unwrap();
    let worst = (0..roll.len())
        .map(|k| roll.quaternion(k).angle_to(q))
        .fold(0.0, f64::max);
    assert!(worst < 1e-12, "the orientation drifts by {worst:e} rad");
    let e = dmp.reproduction_error(&demo).unwrap();
    assert!(e.position < 1e-3 && e.orientation < 1e-12, "{e:?}");
    // a goal orientation a quarter turn away is reached
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let g = Quaternion::new(h, 0.0, 0.0, h) * q;
    let learned_goal = demo.position(demo.len() - 1).to_vec();
    let goal = Pose {
        position: [learned_goal[0], learned_goal[1], learned_goal[2]],
        orientation: g,
    };
    let o = PoseRolloutOptions {
        goal: Some(goal),
        duration: Some(1.5),
        ..Default::default()
    };
    let r = dmp.rollout(&o).unwrap();
    let end = r.quaternion(r.len() - 1).angle_to(g);
    assert!(end < 1e-3, "ends {end:e} rad from the new goal orientation");
    // its model file loads and replays the same
    let model = PoseModel::Discrete(dmp);
    let back = PoseModel::from_json(&model.to_json()).unwrap();
    assert_eq!(back.rollout(&o).unwrap(), r);
}

//! A pose DMP's `step` allocates nothing (docs/MODEL.md §14): a counting global allocator
//! over 10⁴ steps of a discrete and a rhythmic pose DMP with 50 kernels, with coupling
//! terms, a goal orientation that moves under the goal filter, a jump of the goal, and
//! refused steps.
use dmpkit::coupling::{Holding, Obstacle, ObstacleAvoidance};
use dmpkit::*;
mod counting;
use counting::allocs;

fn demo(periodic: bool) -> Trajectory {
    let w = std::f64::consts::TAU;
    Trajectory::from_fn(7, 0.001, if periodic { 3.0 } else { 1.0 }, |t, y| {
        let s = if periodic {
            (w * t).sin()
        } else {
            t * t * (3.0 - 2.0 * t)
        };
        y[0] = 0.3 + 0.4 * s;
        y[1] = -0.2 + 0.1 * s;
        y[2] = 0.5 - 0.3 * s;
        let c = if periodic {
            0.2 * (w * t).cos()
        } else {
            0.3 * s
        };
        let q = Quaternion::from_rotation_vector([0.9 * s, -0.5 * s + c, 1.3 * s]);
        y[3..7].copy_from_slice(&q.to_array());
    })
    .unwrap()
}

#[test]
fn pose_step_allocates_nothing() {
    let o = LearnOptions::with_basis(50);
    let d = CartesianDmp::learn(&[demo(false)], &o).unwrap();
    let r = RhythmicCartesianDmp::learn(&[demo(true)], &o).unwrap();
    let (mut sd, mut sr) = (d.start(), r.start());
    let mut avoid = ObstacleAvoidance::new(
        3,
        vec![Obstacle {
            center: [0.5, -0.15, 0.35],
            radius: 0.05,
        }],
    )
    .unwrap();
    let mut hold = Holding::new(sd.position());
    sd.state.alpha_g = Some(12.5);
    let other = Quaternion::from_axis_angle([1.0, 0.0, 0.0], 0.5).unwrap();
    let before = allocs();
    for k in 0..10_000 {
        if k == 300 {
            sd.goal_orientation_target = other; // filtered: a new frame every step
        }
        if k == 5000 {
            sr.goal_orientation = other; // a jump of the anchor
        }
        d.step_coupled(&mut sd, 0.001, &mut [&mut avoid, &mut hold])
            .unwrap();
        r.step(&mut sr, 0.001).unwrap();
        // refused steps allocate nothing either
        assert!(d.step(&mut sd, -1.0).is_err());
        let good = sr.goal_orientation;
        sr.goal_orientation = Quaternion::new(0.0, 0.0, 0.0, 0.0);
        assert!(r.step(&mut sr, 0.001).is_err());
        sr.goal_orientation = good;
    }
    let after = allocs();
    assert_eq!(
        after - before,
        0,
        "{} allocations in 10⁴ steps",
        after - before
    );
    // (the holding term, never told a measured position, keeps the phase nearly still)
    for st in [&sd, &sr] {
        assert!((st.orientation.norm() - 1.0).abs() < 1e-12);
        assert!(st.angular_velocity.iter().all(|v| v.is_finite()));
    }
    // and the check can fail: a rollout allocates
    let _ = d.rollout(&Default::default()).unwrap();
    assert!(allocs() > after);
}

//! `Motion`: one control loop, written once against the trait, runs every kind of
//! primitive and reproduces each kind's own rollout (docs/MODEL.md §1, "One way to step").

mod common;
use common::{max_diff, pose_demo};

use dmpkit::coupling::{CouplingTerm, Obstacle, ObstacleAvoidance};
use dmpkit::pose::PoseRolloutOptions;
use dmpkit::*;

const DT: f64 = 0.002;

/// The positions of `n` steps of `dt` from [`Motion::start`], the start included, and the
/// times — the control loop a robot would run, for any kind.
fn run<M: Motion>(m: &M, dt: f64, n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut st = m.start().expect("start");
    let (mut t, mut y) = (vec![M::time(&st)], M::position(&st).to_vec());
    for _ in 0..n {
        m.step(&mut st, dt, &mut []).expect("step");
        t.push(M::time(&st));
        y.extend_from_slice(M::position(&st));
        assert_eq!(M::velocity(&st).len(), M::position(&st).len());
        assert_eq!(M::acceleration(&st).len(), M::position(&st).len());
    }
    (t, y)
}

fn reach() -> Trajectory {
    demos::reach(&[0.0, 1.0], &[1.0, -0.5], DT, 1.0).unwrap()
}

/// Stepping through the trait equals each kind's rollout: to 10⁻¹² (the batched rollouts
/// of `Dmp` and `PoseDmp` are equal to stepping to rounding, tests/batched.rs), and the
/// clock advances by `dt` per step.
#[test]
fn one_loop_runs_every_kind() {
    let o = LearnOptions::with_basis(30);
    let n = 600;
    let ro = RolloutOptions {
        dt: Some(DT),
        duration: Some(n as f64 * DT),
        ..Default::default()
    };

    let dmp = DiscreteDmp::learn(&[reach()], &o).unwrap();
    let (t, y) = run(&dmp, DT, n);
    let want = dmp.rollout(&ro).unwrap();
    assert!(max_diff(&y, &want.y) < 1e-12, "{}", max_diff(&y, &want.y));
    assert!(max_diff(&t, &want.t) < 1e-12);

    let rhythmic = RhythmicDmp::learn(&[demos::figure3_demo(DT, 3.0).unwrap()], &o).unwrap();
    let (_, y) = run(&rhythmic, DT, n);
    let want = rhythmic.rollout(&ro).unwrap();
    assert!(max_diff(&y, &want.y) < 1e-12, "{}", max_diff(&y, &want.y));

    let pose = CartesianDmp::learn(&[pose_demo(DT, 1.0)], &o).unwrap();
    let (_, y) = run(&pose, DT, n);
    let want = pose
        .rollout(&PoseRolloutOptions {
            dt: Some(DT),
            duration: Some(n as f64 * DT),
            ..Default::default()
        })
        .unwrap();
    assert!(
        max_diff(&y, &want.position) < 1e-12,
        "{}",
        max_diff(&y, &want.position)
    );

    let fv = FinalVelocityDmp::learn(&[reach()], &o).unwrap();
    let (_, y) = run(&fv, DT, n);
    let want = fv.rollout(&ro, None).unwrap();
    assert!(max_diff(&y, &want.y) < 1e-12, "{}", max_diff(&y, &want.y));

    let a = DiscreteDmp::learn(&[reach()], &o).unwrap();
    let b = DiscreteDmp::learn(
        &[demos::reach(&[1.0, -0.5], &[1.5, 0.5], DT, 1.0).unwrap()],
        &o,
    )
    .unwrap();
    let seq = Sequence::new(vec![a, b]).unwrap();
    // (a sequence steps at the dt its state was started with: the first model's)
    let sdt = Motion::start(&seq).unwrap().dt();
    let want = seq.rollout(None, None).unwrap();
    let (t, y) = run(&seq, sdt, want.t.len() - 1);
    assert!(max_diff(&y, &want.y) < 1e-12, "{}", max_diff(&y, &want.y));
    assert!(max_diff(&t, &want.t) < 1e-12);
}

/// Coupling terms pass through the trait: an obstacle term steers the discrete DMP exactly
/// as `step_coupled` does; kinds that take none, and a sequence given another `dt`, refuse
/// by name and leave the state unchanged.
#[test]
fn terms_and_refusals() {
    let o = LearnOptions::with_basis(30);
    let dmp = DiscreteDmp::learn(&[reach()], &o).unwrap();
    let mut via_trait = Motion::start(&dmp).unwrap();
    let mut direct = dmp.start();
    let ob = Obstacle {
        center: [0.5, 0.3, 0.0],
        radius: 0.0,
    };
    let mut ob1 = ObstacleAvoidance::new(2, vec![ob]).unwrap();
    let mut ob2 = ob1.clone();
    for _ in 0..300 {
        Motion::step(
            &dmp,
            &mut via_trait,
            DT,
            &mut [&mut ob1 as &mut dyn CouplingTerm],
        )
        .unwrap();
        dmp.step_coupled(&mut direct, DT, &mut [&mut ob2]).unwrap();
    }
    assert_eq!(via_trait.y, direct.y);
    let free = dmp
        .rollout(&RolloutOptions {
            dt: Some(DT),
            duration: Some(300.0 * DT),
            ..Default::default()
        })
        .unwrap();
    assert!(
        max_diff(&direct.y, &free.y[free.y.len() - 2..]) > 1e-3,
        "the term acts"
    );

    let fv = FinalVelocityDmp::learn(&[reach()], &o).unwrap();
    let mut st = Motion::start(&fv).unwrap();
    let before = st.y.clone();
    let e = Motion::step(&fv, &mut st, DT, &mut [&mut ob1]).unwrap_err();
    assert!(e.to_string().contains("coupling terms"), "{e}");
    assert_eq!(st.y, before);

    let seq = Sequence::new(vec![dmp.clone(), dmp]).unwrap();
    let mut ss = Motion::start(&seq).unwrap();
    let e = Motion::step(&seq, &mut ss, 2.0 * DT, &mut []).unwrap_err();
    assert!(e.to_string().contains("dt"), "{e}");
    assert_eq!(Sequence::time(&ss), 0.0);
}

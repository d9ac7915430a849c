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

/// A sequence of [`reach`] and a second reach from its goal.
fn two_reaches(o: &LearnOptions) -> Sequence {
    let a = DiscreteDmp::learn(&[reach()], o).unwrap();
    let second = demos::reach(&[1.0, -0.5], &[1.5, 0.5], DT, 1.0).unwrap();
    let b = DiscreteDmp::learn(&[second], o).unwrap();
    Sequence::new(vec![a, b]).unwrap()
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

    let seq = two_reaches(&o);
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

/// `y`, `ẏ` and `ÿ` of two joint-space rollouts agree to `tol`, on the same times.
fn same_rollout(a: &Trajectory, b: &Trajectory, tol: f64, what: &str) {
    assert!(max_diff(&a.t, &b.t) < 1e-12, "{what}: times");
    for (x, y) in [
        (&a.y, &b.y),
        (a.yd.as_ref().unwrap(), b.yd.as_ref().unwrap()),
        (a.ydd.as_ref().unwrap(), b.ydd.as_ref().unwrap()),
    ] {
        let e = max_diff(x, y);
        assert!(e < tol, "{what}: {e:e}");
    }
}

/// The stepped rollout of `m` from `st`, `n` steps of [`DT`], with `integrator`.
fn stepped<M: Motion>(m: &M, st: M::State, n: usize, i: Option<Integrator>) -> M::Trajectory {
    stepped_at(m, st, DT, n, i)
}

/// [`stepped`] at step `dt`.
fn stepped_at<M: Motion>(
    m: &M,
    mut st: M::State,
    dt: f64,
    n: usize,
    i: Option<Integrator>,
) -> M::Trajectory {
    m.rollout_from(&mut st, dt, n, i, &mut [], |_, _| {})
        .unwrap()
}

/// `Motion::rollout_from` is the reference every fast rollout is held to: each kind's
/// batched rollout equals it under each integrator, in position, velocity and acceleration,
/// to 10⁻¹¹ (the batched paths reorder sums; tests/batched.rs bounds them at this level
/// too), on the same time grid.
#[test]
fn fast_rollouts_equal_the_stepped_rollout() {
    let o = LearnOptions::with_basis(30);
    let n = 600;
    for integ in [Integrator::Euler, Integrator::Exponential, Integrator::Rk4] {
        let ro = RolloutOptions {
            dt: Some(DT),
            duration: Some(n as f64 * DT),
            integrator: Some(integ),
            ..Default::default()
        };
        let what = |k: &str| format!("{k}, {integ:?}");

        let dmp = DiscreteDmp::learn(&[reach()], &o).unwrap();
        let want = dmp.rollout(&ro).unwrap();
        same_rollout(
            &stepped(&dmp, dmp.start(), n, Some(integ)),
            &want,
            1e-11,
            &what("discrete"),
        );

        let rhythmic = RhythmicDmp::learn(&[demos::figure3_demo(DT, 3.0).unwrap()], &o).unwrap();
        let want = rhythmic.rollout(&ro).unwrap();
        let got = stepped(&rhythmic, rhythmic.start(), n, Some(integ));
        same_rollout(&got, &want, 1e-11, &what("rhythmic"));

        let fv = FinalVelocityDmp::learn(&[reach()], &o).unwrap();
        let want = fv.rollout(&ro, None).unwrap();
        let got = stepped(&fv, Motion::start(&fv).unwrap(), n, Some(integ));
        same_rollout(&got, &want, 1e-11, &what("final velocity"));

        let plane = demos::reach(&[0.0, 0.0], &[1.0, 0.5], DT, 1.0).unwrap();
        let lf = LocalFrameDmp::learn(&[plane], &o).unwrap();
        let (s, g) = ([0.2, -0.1], [-0.5, 1.2]);
        let want = lf.rollout(Some(&s), Some(&g), &ro).unwrap();
        let st = lf.start_at(Some(&s), Some(&g), &ro).unwrap();
        same_rollout(
            &stepped(&lf, st, n, Some(integ)),
            &want,
            1e-11,
            &what("local frame"),
        );

        let pose = CartesianDmp::learn(&[pose_demo(DT, 1.0)], &o).unwrap();
        let want = pose
            .rollout(&PoseRolloutOptions {
                dt: Some(DT),
                duration: Some(n as f64 * DT),
                integrator: Some(integ),
                ..Default::default()
            })
            .unwrap();
        let got = stepped(&pose, pose.start(), n, Some(integ));
        assert_eq!(got.t, want.t);
        for (a, b, w) in [
            (&got.position, &want.position, "position"),
            (&got.velocity, &want.velocity, "velocity"),
            (&got.acceleration, &want.acceleration, "acceleration"),
            (&got.orientation, &want.orientation, "orientation"),
            (
                &got.angular_velocity,
                &want.angular_velocity,
                "angular velocity",
            ),
            (
                &got.angular_acceleration,
                &want.angular_acceleration,
                "angular acceleration",
            ),
        ] {
            let e = max_diff(a, b);
            assert!(e < 1e-11, "{}: {w} {e:e}", what("pose"));
        }
    }

    // a sequence: its batched rollout runs each primitive's own integrator
    let seq = two_reaches(&o);
    let want = seq.rollout(None, None).unwrap();
    let st = Motion::start(&seq).unwrap();
    let got = stepped_at(&seq, st.clone(), st.dt(), want.len() - 1, None);
    same_rollout(&got, &want, 1e-11, "sequence");
}

/// The integrator asked for is the one that runs, for every kind: RK4 and Euler rollouts
/// through the trait differ (by more than 10⁻⁶ at dt = 2 ms), and `None` runs the model's.
#[test]
fn the_requested_integrator_runs_for_every_kind() {
    fn differs<M: Motion<Trajectory = Trajectory>>(m: &M, dt: f64, what: &str) {
        let n = 400;
        let start = || m.start().unwrap();
        let euler = stepped_at(m, start(), dt, n, Some(Integrator::Euler));
        let rk4 = stepped_at(m, start(), dt, n, Some(Integrator::Rk4));
        let d = max_diff(&euler.y, &rk4.y);
        assert!(d > 1e-6, "{what}: Euler and RK4 differ by {d:e}");
    }
    let o = LearnOptions::with_basis(30);
    let dmp = DiscreteDmp::learn(&[reach()], &o).unwrap();
    differs(&dmp, DT, "discrete");
    let fv = FinalVelocityDmp::learn(&[reach()], &o).unwrap();
    differs(&fv, DT, "final velocity");
    let plane = demos::reach(&[0.0, 0.0], &[1.0, 0.5], DT, 1.0).unwrap();
    differs(
        &LocalFrameDmp::learn(&[plane], &o).unwrap(),
        DT,
        "local frame",
    );
    let seq = Sequence::new(vec![dmp.clone(), dmp.clone()]).unwrap();
    differs(&seq, Motion::start(&seq).unwrap().dt(), "sequence");
    // `None` is the model's own integrator
    let own = stepped(&dmp, dmp.start(), 400, None);
    let explicit = stepped(&dmp, dmp.start(), 400, Some(dmp.integrator()));
    assert_eq!(own.y, explicit.y);
}

/// Every rollout ends with the same finiteness check: a goal of 10³⁰⁷ overflows, and each
/// kind's batched rollout and the stepped rollout report `Error::Overflow`, never an
/// infinite or NaN sample.
#[test]
fn every_rollout_reports_an_overflow_the_same_way() {
    let o = LearnOptions::with_basis(30);
    let huge = 1e307;
    let overflow = |r: Result<(), Error>, what: &str| match r {
        Err(Error::Overflow { t, .. }) => assert!(t.is_finite() && t >= 0.0, "{what}: t = {t}"),
        other => panic!("{what}: {other:?}"),
    };
    let ro = RolloutOptions {
        goal: Some(vec![huge, huge]),
        ..Default::default()
    };
    let dmp = DiscreteDmp::learn(&[reach()], &o).unwrap();
    overflow(dmp.rollout(&ro).map(drop), "discrete batched");
    overflow(
        dmp.rollout_with(&ro, &mut [], |_, _| {}).map(drop),
        "discrete stepped",
    );
    let mut out = dmp.rollout(&RolloutOptions::default()).unwrap();
    overflow(dmp.rollout_into(&ro, &mut out), "rollout_into");
    assert!(
        out.is_empty(),
        "an overflowed rollout_into leaves no samples"
    );
    let model = Model::Discrete(dmp.clone());
    overflow(model.rollout(&ro).map(drop), "model");

    let fv = FinalVelocityDmp::learn(&[reach()], &o).unwrap();
    overflow(fv.rollout(&ro, None).map(drop), "final velocity");

    let mut seq = Sequence::new(vec![dmp.clone(), dmp.clone()]).unwrap();
    seq.set_goal(1, &[huge, huge]).unwrap();
    overflow(seq.rollout(None, None).map(drop), "sequence batched");
    let mut st = Motion::start(&seq).unwrap();
    let sdt = st.dt();
    let n = seq.rollout_with_stops(None, None).map_or(2000, |t| t.len());
    overflow(
        seq.rollout_from(&mut st, sdt, n, None, &mut [], |_, _| {})
            .map(drop),
        "sequence stepped",
    );

    let plane = demos::reach(&[0.0, 0.0], &[1.0, 0.5], DT, 1.0).unwrap();
    let lf = LocalFrameDmp::learn(&[plane], &o).unwrap();
    // (a goal of 10³⁰⁷ is no direction: |g − y0| overflows; weights of 1.7·10³⁰⁸ do)
    let mut local = lf.local().clone();
    local
        .set_weights(&vec![1.7e308; 2 * local.n_basis()])
        .unwrap();
    let lf = LocalFrameDmp::from_parts(local, lf.length()).unwrap();
    let lo = RolloutOptions::default();
    overflow(lf.rollout(None, None, &lo).map(drop), "local frame batched");
    let mut st = lf.start_at(None, None, &lo).unwrap();
    let r = lf.rollout_from(&mut st, DT, 1000, None, &mut [], |_, _| {});
    overflow(r.map(drop), "local frame stepped");

    let pose = CartesianDmp::learn(&[pose_demo(DT, 1.0)], &o).unwrap();
    let goal = Pose {
        position: [huge, 0.0, 0.0],
        orientation: Quaternion::IDENTITY,
    };
    let po = PoseRolloutOptions {
        goal: Some(goal),
        ..Default::default()
    };
    overflow(pose.rollout(&po).map(drop), "pose batched");
    overflow(
        pose.rollout_with(&po, &mut [], |_, _| {}).map(drop),
        "pose stepped",
    );
}

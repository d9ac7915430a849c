//! `step` allocates nothing: a counting global allocator over 10⁴ steps.
use dmpkit::*;
mod counting;
use counting::allocs;

#[test]
fn step_allocates_nothing() {
    let demo = Trajectory::from_fn(7, 0.001, 1.0, |t, y| {
        for (i, v) in y.iter_mut().enumerate() {
            *v = (0.5 + 0.25 * i as f64) * t * t * (3.0 - 2.0 * t);
        }
    })
    .unwrap();
    let d = DiscreteDmp::learn(&[demo], &LearnOptions::with_basis(50)).unwrap();
    let r = RhythmicDmp::learn(
        &[Trajectory::from_fn(2, 0.001, 2.0, |t, y| {
            y[0] = (std::f64::consts::TAU * t).sin();
            y[1] = (std::f64::consts::TAU * t).cos();
        })
        .unwrap()],
        &LearnOptions::default(),
    )
    .unwrap();
    let ct = [0.1; 7];
    let demo3 = Trajectory::from_fn(3, 0.001, 1.0, |t, y| y.fill(t * t * (3.0 - 2.0 * t))).unwrap();
    let d3 = DiscreteDmp::learn(&[demo3], &LearnOptions::default()).unwrap();
    let mut s3 = d3.start();
    let mut avoid = dmpkit::coupling::ObstacleAvoidance::new(
        3,
        vec![dmpkit::coupling::Obstacle {
            center: [0.5, 0.45, 0.5],
            radius: 0.1,
        }],
    )
    .unwrap();
    let mut hold = dmpkit::coupling::Holding::new(&s3.y);
    let mut limits = Limits::new(3, vec![0.5; 3], vec![5.0; 3], 0.001).unwrap();
    let mut sd = d.start();
    let mut sr = r.start();
    let before = allocs();
    for k in 0..10_000 {
        let c = Coupling { ct: &ct, cc: 0.0 };
        let integrator = match k % 3 {
            0 => Integrator::Euler,
            1 => Integrator::Rk4,
            _ => Integrator::Exponential,
        };
        d.step_with(&mut sd, 0.001, &c, integrator).unwrap();
        r.step(&mut sr, 0.001, &Coupling::default()).unwrap();
        sd.goal[0] += 1e-5; // changing g between steps is allowed
        sd.tau = 1.0 + 1e-4 * (k % 7) as f64; // and τ: the exact step is rebuilt
        d3.step_coupled(&mut s3, 0.001, &mut [&mut avoid, &mut hold, &mut limits])
            .unwrap();
        // errors allocate nothing either
        assert!(d.step(&mut sd, -1.0, &c).is_err());
    }
    let after = allocs();
    assert_eq!(
        after - before,
        0,
        "{} allocations in 10⁴ steps",
        after - before
    );
    // and the check can fail: a rollout allocates
    let _ = d.rollout(&RolloutOptions::default()).unwrap();
    assert!(allocs() > after);
}

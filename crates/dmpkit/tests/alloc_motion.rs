//! Stepping a moving goal (docs/MODEL.md §12), a sequence (§13) and a limited movement
//! (§11) allocates nothing, called directly and through `Motion`: a counting global
//! allocator over every step of each.
use dmpkit::*;
mod counting;
use counting::allocs;

fn reach(a: f64, b: f64) -> DiscreteDmp {
    let demo = Trajectory::from_fn(2, 0.002, 1.0, |t, y| {
        let s = demos::min_jerk(t);
        y[0] = a + s * (b - a);
        y[1] = a - s * (b - a) + 0.1 * (std::f64::consts::PI * t).sin();
    })
    .unwrap();
    DiscreteDmp::learn(&[demo], &LearnOptions::with_basis(20)).unwrap()
}

#[test]
fn motion_steps_allocate_nothing() {
    let p = reach(0.0, 1.0);
    let seq = Sequence::new(vec![reach(0.0, 1.0), reach(1.0, 2.0), reach(2.0, 2.5)]).unwrap();
    let o = RolloutOptions {
        dt: Some(0.002),
        duration: Some(1.5),
        ..Default::default()
    };
    let mut moving = p.start_moving_goal(&o, &[0.5, -0.5]).unwrap();
    let mut ss = seq.start(None, Some(0.002)).unwrap();
    let mut limits = Limits::new(2, vec![0.8, 0.8], vec![6.0, 6.0], 0.002).unwrap();
    let mut sl = p.start_limited(&o, &mut limits).unwrap();
    let gd = [[0.5, -0.5], [0.2, 0.0]];
    let before = allocs();
    let mut steps = 0;
    for k in 0..2000 {
        // a goal velocity changed mid-run re-anchors in place
        p.step_moving_goal(&mut moving, 0.002, &gd[usize::from(k >= 300)])
            .unwrap();
        seq.step(&mut ss).unwrap();
        if !limits.finished() {
            p.step_coupled(&mut sl, 0.002, &mut [&mut limits]).unwrap();
            steps += 1;
        }
        // errors allocate nothing either
        assert!(p.step_moving_goal(&mut moving, -1.0, &gd[0]).is_err());
    }
    let after = allocs();
    assert!(ss.finished() && limits.finished() && steps > 750, "{steps}");
    assert_eq!(after - before, 0, "{} allocations", after - before);
    // and the check can fail: a rollout allocates
    let _ = seq.rollout(None, Some(0.002)).unwrap();
    assert!(allocs() > after);
}

/// Steps `n` times through [`Motion`] and returns the allocations of the loop.
fn trait_loop_allocs<M: Motion>(m: &M, st: &mut M::State, dt: f64, n: usize) -> usize {
    let before = allocs();
    for _ in 0..n {
        if m.step(st, dt, &mut []).is_err() {
            break;
        }
    }
    allocs() - before
}

#[test]
fn motion_trait_steps_allocate_nothing() {
    let p = reach(0.0, 1.0);
    let fv = FinalVelocityDmp::from_dmp(p.clone(), vec![0.3, -0.2]).unwrap();
    let seq = Sequence::new(vec![reach(0.0, 1.0), reach(1.0, 2.0)]).unwrap();
    let mut a = Motion::start(&p).unwrap();
    let mut b = Motion::start(&fv).unwrap();
    let mut c = Motion::start(&seq).unwrap();
    let dt = c.dt();
    assert_eq!(trait_loop_allocs(&p, &mut a, dt, 1500), 0);
    assert_eq!(trait_loop_allocs(&fv, &mut b, dt, 1500), 0);
    assert_eq!(trait_loop_allocs(&seq, &mut c, dt, 1500), 0);
    assert!(
        a.t > 1.4 && b.inner.t > 1.4 && c.t() > 1.4,
        "{} {} {} {dt}",
        a.t,
        b.inner.t,
        c.t()
    );
    // a local frame, placed on a new start and goal, under RK4 too
    let plane = demos::reach(&[0.0, 0.0], &[1.0, 0.5], 0.002, 1.0).unwrap();
    let lf = LocalFrameDmp::learn(&[plane], &LearnOptions::with_basis(20)).unwrap();
    let mut d = lf
        .start_at(
            Some(&[0.5, 0.5]),
            Some(&[-1.0, 2.0]),
            &RolloutOptions::default(),
        )
        .unwrap();
    assert_eq!(trait_loop_allocs(&lf, &mut d, 0.002, 1500), 0);
    let before = allocs();
    for _ in 0..100 {
        lf.step_with(&mut d, 0.002, &mut [], Some(Integrator::Rk4))
            .unwrap();
    }
    assert_eq!(allocs() - before, 0);
    assert!(
        d.local.t > 3.0 && (d.position()[1] - 2.0).abs() < 0.01,
        "{:?}",
        d.position()
    );
}

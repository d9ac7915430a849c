//! Sequences of primitives without stops (docs/MODEL.md §13): continuous junctions, one
//! clock per segment for all DOFs, the last segment ends at rest at its goal.
use dmpkit::{DiscreteDmp, LearnOptions, Sequence, Trajectory};

const DT: f64 = 0.002;

/// A 2-D minimum-jerk reach from `a` to `b` with a sideways bump, 1 s.
fn primitive(a: [f64; 2], b: [f64; 2], bump: f64) -> DiscreteDmp {
    let demo = dmpkit::demos::sideways_reach(a, b, bump, DT).unwrap();
    DiscreteDmp::learn(&[demo], &LearnOptions::with_basis(20)).unwrap()
}

/// Reach, pass, place.
fn reach_pass_place() -> Sequence {
    Sequence::new(vec![
        primitive([0.0, 0.0], [0.5, 0.4], 0.1),
        primitive([0.5, 0.4], [0.9, 0.5], 0.0),
        primitive([0.9, 0.5], [1.2, 0.1], -0.1),
    ])
    .unwrap()
}

fn speed(tr: &Trajectory, k: usize) -> f64 {
    let v = &tr.yd.as_ref().unwrap()[k * 2..k * 2 + 2];
    v[0].hypot(v[1])
}

#[test]
fn junctions_are_continuous_and_the_end_is_at_rest() {
    let seq = reach_pass_place();
    let tr = seq.rollout(Some(&[0.0, 0.0]), Some(DT)).unwrap();
    let stops = seq.rollout_with_stops(Some(&[0.0, 0.0]), Some(DT)).unwrap();
    let (yd, ydd) = (tr.yd.as_ref().unwrap(), tr.ydd.as_ref().unwrap());
    let n = tr.len();
    // positions: no sample moves further than the peak speed allows in one step (1 %)
    let peak_v = (0..n).map(|k| speed(&tr, k)).fold(0.0, f64::max);
    let peak_a = ydd.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let mut worst_dy = 0.0_f64;
    let mut worst_dv = 0.0_f64;
    for k in 1..n {
        for j in 0..2 {
            worst_dy = worst_dy.max((tr.y[k * 2 + j] - tr.y[(k - 1) * 2 + j]).abs());
            worst_dv = worst_dv.max((yd[k * 2 + j] - yd[(k - 1) * 2 + j]).abs());
        }
    }
    // the junctions at t = 1 s and 2 s (τ = 1 s each)
    let at = |t: f64| (t / DT).round() as usize;
    let mut junction_dv = 0.0_f64;
    for k in [at(1.0), at(2.0)] {
        for j in 0..2 {
            junction_dv = junction_dv.max((yd[(k + 1) * 2 + j] - yd[k * 2 + j]).abs() / DT);
        }
        // passing, not stopping: at least a fifth of the peak speed
        assert!(
            speed(&tr, k) > 0.2 * peak_v,
            "junction speed {}",
            speed(&tr, k)
        );
    }
    eprintln!(
        "peak speed {peak_v:.3}, largest step {worst_dy:.2e} (bound {:.2e}), largest velocity \
         step/dt {:.3} ≤ peak |ÿ| {peak_a:.3}; junction |Δẏ|/dt {junction_dv:.3}; {:.2} s \
         instead of {:.2} s with stops",
        peak_v * DT,
        worst_dv / DT,
        tr.duration(),
        stops.duration()
    );
    assert!(worst_dy <= 1.01 * peak_v * DT);
    // velocity continuous: no step changes ẏ by more than the peak acceleration allows
    assert!(worst_dv / DT <= 1.01 * peak_a);
    // bounded acceleration: the junctions' as the segments' own
    assert!(junction_dv <= 1.01 * peak_a && peak_a.is_finite());
    // the last segment ends at rest at its goal
    let g = seq.goal(2).unwrap();
    let end = tr.position(n - 1);
    assert!(
        (end[0] - g[0]).abs() < 5e-3 && (end[1] - g[1]).abs() < 5e-3,
        "{end:?}"
    );
    assert!(speed(&tr, n - 1) < 0.01 * peak_v);
    // with stops, the speed at the junctions falls to (nearly) 0
    let ks = at(1.5);
    assert!(
        speed(&stops, ks) < 0.02 * peak_v,
        "stop speed {}",
        speed(&stops, ks)
    );
    assert!(tr.duration() < stops.duration());
}

#[test]
fn goals_per_segment_are_overridable() {
    let mut seq = reach_pass_place();
    seq.set_goal(1, &[1.0, 0.8]).unwrap();
    seq.set_goal(2, &[1.5, 0.0]).unwrap();
    let tr = seq.rollout(Some(&[0.1, -0.1]), Some(0.001)).unwrap();
    assert_eq!(tr.position(0), &[0.1, -0.1]);
    let end = tr.position(tr.len() - 1);
    assert!(
        (end[0] - 1.5).abs() < 5e-3 && end[1].abs() < 5e-3,
        "{end:?}"
    );
    // the second junction passes near the second goal
    let k = (2.0 / 0.001_f64).round() as usize;
    let p = tr.position(k);
    assert!(
        (p[0] - 1.0).abs() < 0.02 && (p[1] - 0.8).abs() < 0.02,
        "{p:?}"
    );
}

#[test]
fn one_primitive_is_the_ordinary_rollout_to_rest() {
    let p = primitive([0.0, 0.0], [1.0, 1.0], 0.2);
    let seq = Sequence::new(vec![p.clone()]).unwrap();
    let tr = seq.rollout(None, None).unwrap();
    let o = dmpkit::RolloutOptions {
        duration: Some(1.5),
        start_velocity: Some(vec![0.0, 0.0]),
        ..Default::default()
    };
    let plain = p.rollout(&o).unwrap();
    assert_eq!(tr.y, plain.y);
}

#[test]
fn hostile_sequences_are_errors() {
    let e = Sequence::new(vec![]).unwrap_err();
    assert!(e.to_string().contains("at least one primitive"), "{e}");
    let one = Trajectory::from_fn(1, DT, 1.0, |t, y| y[0] = t * t).unwrap();
    let p1 = DiscreteDmp::learn(&[one], &LearnOptions::with_basis(10)).unwrap();
    let p2 = primitive([0.0, 0.0], [1.0, 1.0], 0.0);
    let e = Sequence::new(vec![p2.clone(), p1]).unwrap_err();
    assert!(e.to_string().ends_with("expected 2, got 1"), "{e}");
    let mut seq = Sequence::new(vec![p2]).unwrap();
    assert!(seq.set_goal(0, &[1.0]).is_err());
    assert!(seq.set_goal(0, &[1.0, f64::NAN]).is_err());
    assert!(seq.set_goal(3, &[1.0, 1.0]).is_err());
    assert!(seq.rollout(Some(&[0.0]), None).is_err());
    assert!(seq.rollout(None, Some(-1.0)).is_err());
}

#[test]
fn a_segment_runs_for_the_tau_set_on_its_primitive() {
    let mut p = primitive([0.0, 0.0], [0.5, 0.4], 0.1);
    assert!(p.set_tau(0.0).is_err() && p.set_tau(f64::NAN).is_err());
    assert_eq!(p.tau(), 1.0);
    p.set_tau(2.0).unwrap();
    assert_eq!(p.tau(), 2.0);
    let seq = Sequence::new(vec![p, primitive([0.5, 0.4], [0.9, 0.5], 0.0)]).unwrap();
    let tr = seq.rollout(None, Some(DT)).unwrap();
    // 2 s for the first segment, 1.5 × 1 s for the last
    assert!((tr.duration() - 3.5).abs() < 1e-9, "{}", tr.duration());
}

/// Largest |a − b| over two equally long lists.
fn worst_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// `Sequence::step` from `Sequence::start` reproduces `Sequence::rollout` (and the one with
/// stops): the same samples, the same handover at each junction, to 1e-12 (`rollout` is
/// batched, `step` one sample at a time: equal to rounding).
#[test]
fn stepping_is_the_rollout() {
    let mut seq = reach_pass_place();
    seq.set_goal(1, &[1.0, 0.7]).unwrap();
    for stops in [false, true] {
        let tr = if stops {
            seq.rollout_with_stops(Some(&[0.0, 0.0]), Some(DT))
        } else {
            seq.rollout(Some(&[0.0, 0.0]), Some(DT))
        }
        .unwrap();
        let mut st = if stops {
            seq.start_with_stops(Some(&[0.0, 0.0]), Some(DT))
        } else {
            seq.start(Some(&[0.0, 0.0]), Some(DT))
        }
        .unwrap();
        let (mut t, mut y, mut yd, mut ydd) = (
            vec![st.t()],
            st.y().to_vec(),
            st.yd().to_vec(),
            st.ydd().to_vec(),
        );
        let mut segments = vec![st.index()];
        while !st.finished() {
            seq.step(&mut st).unwrap();
            t.push(st.t());
            y.extend_from_slice(st.y());
            yd.extend_from_slice(st.yd());
            ydd.extend_from_slice(st.ydd());
            segments.push(st.index());
        }
        assert_eq!(t.len(), tr.len(), "stops {stops}: as many samples");
        let dy = worst_diff(&y, &tr.y);
        let dv = worst_diff(&yd, tr.yd.as_ref().unwrap());
        let da = worst_diff(&ydd, tr.ydd.as_ref().unwrap());
        let dt = worst_diff(&t, &tr.t);
        eprintln!("stops {stops}: |Δy| {dy:.1e} |Δẏ| {dv:.1e} |Δÿ| {da:.1e} |Δt| {dt:.1e}");
        assert!(dy < 1e-12 && dv < 1e-12 && da < 1e-10 && dt < 1e-12);
        assert_eq!(*segments.last().unwrap(), 2);
        // stepping past the end keeps the last primitive at its goal
        for _ in 0..100 {
            seq.step(&mut st).unwrap();
        }
        assert!(worst_diff(st.y(), seq.goal(2).unwrap()) < 1e-3);
    }
    // a state of a sequence with other DOFs is an error, not a panic
    let demo = Trajectory::from_fn(1, DT, 1.0, |t, y| y[0] = t * t).unwrap();
    let one = DiscreteDmp::learn(&[demo], &LearnOptions::with_basis(20)).unwrap();
    let other = Sequence::new(vec![one]).unwrap();
    let mut st = other.start(None, Some(DT)).unwrap();
    assert!(seq.step(&mut st).is_err());
}

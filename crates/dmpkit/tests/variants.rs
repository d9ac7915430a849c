//! Variations of section 2.1.8 (SPEC §6).
mod common;
use common::*;
use dmpkit::*;

fn range(v: &[f64]) -> f64 {
    v.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b))
        - v.iter().fold(f64::INFINITY, |a, &b| a.min(b))
}

/// Start equals goal (eq. 2.19): a closed loop is learned with amplitude scaling and
/// replayed; eq. 2.3 refuses it; a small goal offset does not magnify the movement.
#[test]
fn closed_loop_with_amplitude_scaling() {
    let pi = std::f64::consts::PI;
    let lp = |t: f64, off: f64| {
        (pi * t).sin().powi(2) * (2.0 * pi * t).sin()
            + off * t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)
    };
    let demo = Trajectory::from_fn(1, 0.001, 1.0, |t, y| y[0] = lp(t, 0.0)).unwrap();
    assert!(DiscreteDmp::learn(std::slice::from_ref(&demo), &LearnOptions::default()).is_err());
    let o = LearnOptions {
        n_basis: 30,
        scaling: Some(ForcingScale::Amplitude),
        ..Default::default()
    };
    let dmp = DiscreteDmp::learn(std::slice::from_ref(&demo), &o).unwrap();
    let r = dmp.rollout(&RolloutOptions::default()).unwrap();
    let e = rmse(&demo.y, &r.y);
    println!(
        "closed loop, eq. 2.19: replay RMSE {e:.2e} (range {:.3})",
        range(&demo.y)
    );
    assert!(e < 0.01 * range(&demo.y));
    // goal moved by 0.01: the loop keeps its size
    let moved = dmp
        .rollout(&RolloutOptions {
            goal: Some(vec![0.01]),
            ..Default::default()
        })
        .unwrap();
    assert!((range(&moved.y) - range(&r.y)).abs() < 0.02 * range(&r.y));
    // doubling the amplitude doubles the loop
    let big = dmp
        .rollout(&RolloutOptions {
            amplitude: Some(vec![2.0 * dmp.amplitude()[0]]),
            ..Default::default()
        })
        .unwrap();
    assert!((range(&big.y) / range(&r.y) - 2.0).abs() < 0.05);

    // eq. 2.18 learns a nearly closed loop (g − y0 = 10⁻³) but magnifies it under a new
    // goal offset of 0.01 — the paper's warning
    let near = Trajectory::from_fn(1, 0.001, 1.0, |t, y| y[0] = lp(t, 1e-3)).unwrap();
    let o18 = LearnOptions {
        n_basis: 30,
        scaling: Some(ForcingScale::NormalizedGoalOffset),
        ..Default::default()
    };
    let d18 = DiscreteDmp::learn(std::slice::from_ref(&near), &o18).unwrap();
    let same = d18.rollout(&RolloutOptions::default()).unwrap();
    assert!(rmse(&near.y, &same.y) < 0.01 * range(&near.y));
    let shifted = d18
        .rollout(&RolloutOptions {
            goal: Some(vec![0.01]),
            ..Default::default()
        })
        .unwrap();
    let magnification = range(&shifted.y) / range(&same.y);
    println!("eq. 2.18 with g − y0 from 1e-3 to 1e-2: loop magnified {magnification:.1}×");
    assert!(magnification > 5.0);
    // and the model file keeps the scaling
    let back = Model::from_json(&Model::Discrete(d18.clone()).to_json()).unwrap();
    assert_eq!(back.rollout(&RolloutOptions::default()).unwrap(), same);
}

/// Rhythmic models reject other scalings.
#[test]
fn rhythmic_scaling_is_amplitude() {
    let o = LearnOptions {
        scaling: Some(ForcingScale::GoalOffset),
        ..Default::default()
    };
    assert!(RhythmicDmp::learn(&[fig3_demo(0.001, 2.0)], &o).is_err());
}

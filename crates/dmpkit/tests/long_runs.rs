//! Long runs of `step`, as a motor controller makes them: 10⁷ steps (2.8 h at 1 kHz).
//!
//! * a rhythmic DMP: the phase stays in `[0, 2π)` at every step, the amplitude stays
//!   bounded, and the last period equals an early one (no drift, no growth);
//! * a discrete DMP held at its goal: it stays there, finite, at every step — also once
//!   the phase `x` has decayed through the subnormal range to 0;
//! * a discrete DMP started away from its goal, and one whose goal keeps switching: it
//!   converges and stays bounded.
//!
//! Each run takes a few seconds in release (they are not `#[ignore]`d).

mod common;
use common::min_jerk;

use dmpkit::*;
use std::f64::consts::TAU;
use std::time::Instant;

const STEPS: usize = 10_000_000;
const DT: f64 = 0.001;

fn fig3(t: f64) -> f64 {
    dmpkit::demos::figure3(t).0
}

/// Largest difference between `late` samples `(φ, y)` and the early orbit at the same
/// phase (linear interpolation in φ between the early samples, sorted by phase).
fn orbit_difference(early: &mut [(f64, Vec<f64>)], late: &[(f64, Vec<f64>)]) -> f64 {
    early.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut worst: f64 = 0.0;
    for (phi, y) in late {
        let i = early.partition_point(|e| e.0 <= *phi);
        if i == 0 || i == early.len() {
            continue; // outside the early samples' phase range (at the wrap)
        }
        let (a, b) = (&early[i - 1], &early[i]);
        let w = (phi - a.0) / (b.0 - a.0);
        for (j, v) in y.iter().enumerate() {
            let e = a.1[j] + w * (b.1[j] - a.1[j]);
            worst = worst.max((v - e).abs());
        }
    }
    worst
}

struct Run {
    /// max |y − anchor| over all steps
    peak: f64,
    /// last period − period 10, sample by sample (meaningful when the period is exactly
    /// 1000 steps, as for the phase oscillator)
    by_step: f64,
    /// last period − period 10 at equal phase
    by_phase: f64,
}

/// Runs a rhythmic model for [`STEPS`] steps with τ set for a period of 1000 steps.
fn rhythmic_run<C: CanonicalSystem, B: Basis>(dmp: &Dmp<C, B>, name: &str) -> Run {
    let period_steps = 1000;
    let mut st = dmp.start();
    st.tau = period_steps as f64 * DT / TAU;
    let c = Coupling::default();
    let d = dmp.dims();
    let mut early = vec![0.0; period_steps * d];
    let mut late = vec![0.0; period_steps * d];
    let (mut early_phase, mut late_phase) = (Vec::new(), Vec::new());
    let mut peak: f64 = 0.0;
    let start = Instant::now();
    for k in 0..STEPS {
        dmp.step(&mut st, DT, &c).unwrap();
        let phi = dmp.canonical().phase(st.phase);
        assert!(
            (0.0..TAU).contains(&phi),
            "step {k}: phase {phi} outside [0, 2π)"
        );
        for (j, y) in st.y.iter().enumerate() {
            let a = (y - st.goal[j]).abs();
            assert!(a.is_finite(), "step {k}: y = {y}");
            peak = peak.max(a);
        }
        let slot = k % period_steps;
        if k / period_steps == 10 {
            early[slot * d..(slot + 1) * d].copy_from_slice(&st.y);
        }
        if (10 * period_steps..12 * period_steps).contains(&k) {
            early_phase.push((phi, st.y.clone()));
        }
        if k >= STEPS - period_steps {
            late[slot * d..(slot + 1) * d].copy_from_slice(&st.y);
            late_phase.push((phi, st.y.clone()));
        }
    }
    let by_step = early
        .iter()
        .zip(&late)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let by_phase = orbit_difference(&mut early_phase, &late_phase);
    println!(
        "{name}: {STEPS} steps in {:.2} s (t = {:.0} s), max |y − anchor| {peak:.4}, \
         last period − period 10: {by_step:.2e} by step, {by_phase:.2e} at equal phase",
        start.elapsed().as_secs_f64(),
        st.t
    );
    Run {
        peak,
        by_step,
        by_phase,
    }
}

#[test]
fn rhythmic_ten_million_steps() {
    let demo = Trajectory::from_fn(2, DT, 3.0, |t, y| {
        y[0] = fig3(t);
        y[1] = 0.5 * (TAU * t).cos();
    })
    .unwrap();
    let dmp = RhythmicDmp::learn(&[demo], &LearnOptions::default()).unwrap();
    // the demo spans about ±1.2 around its anchor: the limit cycle must stay near that
    let r = rhythmic_run(&dmp, "rhythmic");
    assert!(r.peak < 1.5, "amplitude grew to {}", r.peak);
    assert!(
        r.by_step < 1e-6,
        "the last period differs from period 10 by {}",
        r.by_step
    );
    // linear interpolation in φ (steps of 2π/1000) is good to ~10⁻⁵
    assert!(r.by_phase < 1e-4, "orbit moved by {}", r.by_phase);
}

#[test]
fn hopf_ten_million_steps() {
    let demo = Trajectory::from_fn(1, DT, 3.0, |t, y| y[0] = fig3(t)).unwrap();
    let dmp = HopfDmp::learn(&[demo], &LearnOptions::default()).unwrap();
    // Euler's rotation per step is not exactly dt/τ, so the period is not exactly 1000
    // steps: compare at equal phase
    let r = rhythmic_run(&dmp, "Hopf");
    assert!(r.peak < 1.5, "amplitude grew to {}", r.peak);
    assert!(r.by_phase < 1e-4, "orbit moved by {}", r.by_phase);
    // the oscillator stays on its limit cycle ρ = 1
    let mut st = dmp.start();
    for _ in 0..100_000 {
        dmp.step(&mut st, DT, &Coupling::default()).unwrap();
    }
    let rho = dmp.canonical().gate(st.phase);
    assert!((rho - 1.0).abs() < 1e-3, "ρ = {rho}");
}

/// A discrete model held at its goal for 10⁷ steps, with Euler and RK4.
#[test]
fn discrete_held_at_goal_ten_million_steps() {
    let demo = Trajectory::from_fn(3, DT, 1.0, |t, y| {
        let s = min_jerk(t);
        y[0] = s;
        y[1] = -2.0 * s + 0.3 * (TAU * t).sin();
        y[2] = 5.0 + 1e-3 * s;
    })
    .unwrap();
    let dmp = DiscreteDmp::learn(&[demo], &LearnOptions::with_basis(30)).unwrap();
    let c = Coupling::default();
    for integrator in [Integrator::Exponential, Integrator::Euler, Integrator::Rk4] {
        let steps = if integrator == Integrator::Rk4 {
            STEPS / 4
        } else {
            STEPS
        };
        // start at rest at the goal: the forcing term is 0 only once x ≈ 0, so first
        // let the movement play out (it returns to the goal), then hold
        let mut st = dmp.start();
        let start = Instant::now();
        let mut worst: f64 = 0.0;
        for k in 0..steps {
            dmp.step_with(&mut st, DT, &c, integrator).unwrap();
            // x = e^{−α_x t/τ} is below 10⁻¹⁰ after 10 s (α_x = 3, τ = 1 s)
            if k >= 10_000 {
                for (y, g) in st.y.iter().zip(&st.goal) {
                    worst = worst.max((y - g).abs());
                }
                let x = st.phase[0];
                assert!((0.0..1e-10).contains(&x), "step {k}: x = {x}");
            }
        }
        assert!(
            worst < 1e-9,
            "{integrator:?}: drifted {worst} from the goal"
        );
        assert!(st
            .y
            .iter()
            .chain(&st.yd)
            .chain(&st.ydd)
            .all(|v| v.is_finite()));
        assert_eq!(st.phase[0], 0.0, "x should reach exactly 0");
        println!(
            "discrete {integrator:?}: {steps} steps in {:.2} s, max |y − g| after 10 s {worst:.2e}",
            start.elapsed().as_secs_f64()
        );
    }
}

/// Started far away and at speed, with the goal switching every 10 s (through the goal
/// filter of eq. 2.15), for 10⁶ steps: converges each time, never overshoots wildly.
#[test]
fn discrete_goal_switching_stays_bounded() {
    let demo = Trajectory::from_fn(2, DT, 1.0, |t, y| {
        let s = t * t * (3.0 - 2.0 * t);
        y[0] = s;
        y[1] = 1.0 - s;
    })
    .unwrap();
    let dmp = DiscreteDmp::learn(&[demo], &LearnOptions::default()).unwrap();
    let c = Coupling::default();
    let mut st = dmp.start();
    st.y = vec![100.0, -100.0];
    st.z = vec![-50.0, 50.0];
    st.alpha_g = Some(12.5);
    let goals = [[1.0, 0.0], [-3.0, 2.0], [0.5, 0.5]];
    for k in 0..1_000_000 {
        if k % 10_000 == 0 {
            st.goal_target
                .copy_from_slice(&goals[(k / 10_000) % goals.len()]);
        }
        dmp.step(&mut st, DT, &c).unwrap();
        assert!(
            st.y.iter().all(|v| v.abs() <= 160.0),
            "step {k}: {:?}",
            st.y
        );
        if k % 10_000 == 9_999 {
            let g = goals[(k / 10_000) % goals.len()];
            for (y, g) in st.y.iter().zip(g) {
                assert!((y - g).abs() < 1e-6, "step {k}: y {y} vs goal {g}");
            }
        }
    }
}

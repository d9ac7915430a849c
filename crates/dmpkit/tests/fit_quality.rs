//! Fit quality of the defaults: the exponential integrator's accuracy, movements that begin
//! in motion, the settling after the movement (rest kernel), and the fit report.
mod common;
use common::*;
use dmpkit::report::{FitContext, FitReport};
use dmpkit::*;
use proptest::prelude::*;

/// The exponential step reproduces the model's continuous solution: against RK4 at a
/// tenth of the step (a reference accurate to ~10⁻¹²) it is within 10⁻⁵ of the range at
/// dt = 1 ms, where Euler is off by more than 10⁻³ (its O(dt) error).
#[test]
fn exponential_integrator_is_accurate() {
    let demo = fig1_demo(0.001);
    let dmp = DiscreteDmp::learn(&[demo], &LearnOptions::default()).unwrap();
    let fine = dmp
        .rollout(&RolloutOptions {
            dt: Some(1e-4),
            integrator: Some(Integrator::Rk4),
            ..Default::default()
        })
        .unwrap();
    let at_ms: Vec<f64> = fine.y.iter().step_by(10).copied().collect();
    let run = |i: Integrator| {
        let r = dmp
            .rollout(&RolloutOptions {
                integrator: Some(i),
                ..Default::default()
            })
            .unwrap();
        max_diff(&r.y, &at_ms)
    };
    let (exp, euler, rk4) = (
        run(Integrator::Exponential),
        run(Integrator::Euler),
        run(Integrator::Rk4),
    );
    println!(
        "max |y − reference| at 1 ms: exponential {exp:.2e}, Euler {euler:.2e}, RK4 {rk4:.2e}"
    );
    assert!(exp < 1e-5, "exponential {exp}");
    assert!(euler > 1e-3 && euler > 100.0 * exp, "Euler {euler}");
    // at a 10 ms step the exponential step stays close (Euler's error grows tenfold)
    let coarse = dmp
        .rollout(&RolloutOptions {
            dt: Some(0.01),
            ..Default::default()
        })
        .unwrap();
    let at_10ms: Vec<f64> = fine.y.iter().step_by(100).copied().collect();
    let e10 = max_diff(&coarse.y, &at_10ms);
    println!("exponential at 10 ms: {e10:.2e}");
    assert!(e10 < 1e-3, "{e10}");
}

/// A recording that begins in motion — the second part of a reach, 1.1 /s at its first
/// sample — is reproduced from its own start velocity (position error below 10⁻⁴ of the
/// range); started from rest instead, the same model lags by percents.
#[test]
fn a_movement_that_begins_in_motion_is_reproduced() {
    let demo = Trajectory::from_fn(2, 0.001, 1.0, |t, y| {
        let s = (t + 0.4) / 1.4;
        y[0] = 2.0 * min_jerk(s);
        y[1] = -0.5 * min_jerk(s) + 0.2 * (3.0 * s).sin();
    })
    .unwrap();
    let dmp = DiscreteDmp::learn(std::slice::from_ref(&demo), &LearnOptions::default()).unwrap();
    let v0 = dmp.start_velocity().to_vec();
    let want = |s: f64| 2.0 * dmpkit::demos::min_jerk_derivatives(s).1 / 1.4;
    assert!((v0[0] - want(0.4 / 1.4)).abs() < 1e-4, "{v0:?}");
    let r = dmp.rollout(&RolloutOptions::default()).unwrap();
    assert_eq!(&r.yd.as_ref().unwrap()[..2], &v0[..]);
    let range = |j: usize| {
        let c = Trajectory::column(&demo.y, 2, j);
        c.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v))
            - c.iter().fold(f64::INFINITY, |m, &v| m.min(v))
    };
    let err = |tr: &Trajectory, j: usize| {
        let (a, b) = (
            Trajectory::column(&demo.y, 2, j),
            Trajectory::column(&tr.y, 2, j),
        );
        rmse(&a, &b) / range(j)
    };
    let moving = err(&r, 0).max(err(&r, 1));
    let rest = dmp
        .rollout(&RolloutOptions {
            start_velocity: Some(vec![0.0, 0.0]),
            ..Default::default()
        })
        .unwrap();
    let from_rest = err(&rest, 0).max(err(&rest, 1));
    println!("begins in motion: error {moving:.2e} of the range; from rest {from_rest:.2e}");
    assert!(moving < 1e-4, "{moving}");
    assert!(from_rest > 100.0 * moving, "{from_rest}");
    // the start velocity survives the model file
    let back = Model::from_json(&Model::Discrete(dmp.clone()).to_json()).unwrap();
    assert_eq!(back, Model::Discrete(dmp));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// The learned start velocity scales with the movement, so the invariance laws hold
    /// for a movement that begins in motion: a goal at `k (g − y0)` gives
    /// `y0 + k (y − y0)` exactly, and `τ → c τ` the same path `c` times slower.
    #[test]
    fn start_velocity_keeps_the_invariance_laws(k in -3.0f64..3.0, c in 0.3f64..3.0) {
        let demo = Trajectory::from_fn(1, 0.001, 1.0, |t, y| y[0] = min_jerk((t + 0.3) / 1.3))
            .unwrap();
        let dmp = DiscreteDmp::learn(&[demo], &LearnOptions::default()).unwrap();
        let (y0, g) = (dmp.y0()[0], dmp.goal()[0]);
        let base = dmp.rollout(&RolloutOptions::default()).unwrap();
        let scaled = dmp
            .rollout(&RolloutOptions { goal: Some(vec![y0 + k * (g - y0)]), ..Default::default() })
            .unwrap();
        for (a, b) in base.y.iter().zip(&scaled.y) {
            prop_assert!((y0 + k * (a - y0) - b).abs() < 1e-9 * (1.0 + k.abs()));
        }
        // temporal: compare at the samples both grids share (every sample for c = 1 …)
        let slow = dmp
            .rollout(&RolloutOptions {
                tau: Some(c * dmp.tau()),
                dt: Some(0.001 * c),
                ..Default::default()
            })
            .unwrap();
        prop_assert_eq!(slow.len(), base.len());
        let dy = max_diff(&slow.y, &base.y);
        prop_assert!(dy < 1e-9, "same path at τ × {}: {}", c, dy);
        let v: Vec<f64> = slow.yd.as_ref().unwrap().iter().map(|v| v * c).collect();
        prop_assert!(max_diff(&v, base.yd.as_ref().unwrap()) < 1e-7);
    }
}

/// An explicit start velocity is the rollout's first velocity and shapes its start; a
/// wrong size or a NaN is an error.
#[test]
fn an_explicit_start_velocity_is_used() {
    let dmp = DiscreteDmp::learn(&[fig1_demo(0.001)], &LearnOptions::default()).unwrap();
    let r = dmp
        .rollout(&RolloutOptions {
            start_velocity: Some(vec![3.0]),
            ..Default::default()
        })
        .unwrap();
    assert_eq!(r.yd.as_ref().unwrap()[0], 3.0);
    assert!((r.y[10] - r.y[0] - 0.03).abs() < 0.005, "{}", r.y[10]);
    for bad in [vec![1.0, 2.0], vec![f64::NAN]] {
        let e = dmp
            .rollout(&RolloutOptions {
                start_velocity: Some(bad),
                ..Default::default()
            })
            .unwrap_err();
        assert!(e.to_string().contains("start velocity"), "{e}");
    }
}

/// After a movement that ends at rest the DMP stays at its goal: with the rest kernel the
/// forcing term fades within about one kernel spacing after τ, and over [τ, 3τ] the
/// position stays within 10⁻³ of the range of g. Without it, the last kernels'
/// extrapolation moves the DMP away.
#[test]
fn the_rest_kernel_settles_the_movement() {
    let demo = fig1_demo(0.001);
    let settle = |o: &LearnOptions| {
        let dmp = DiscreteDmp::learn(std::slice::from_ref(&demo), o).unwrap();
        let r = dmp
            .rollout(&RolloutOptions {
                duration: Some(3.0),
                ..Default::default()
            })
            .unwrap();
        let g = dmp.goal()[0];
        r.y[1000..]
            .iter()
            .map(|y| (y - g).abs())
            .fold(0.0, f64::max)
    };
    let with = settle(&LearnOptions::default());
    let without = settle(&LearnOptions {
        rest_kernel: false,
        ..Default::default()
    });
    println!("max |y − g| over [τ, 3τ]: rest kernel {with:.2e}, none {without:.2e}");
    assert!(with < 1e-3, "{with}");
    assert!(without > 2.0 * with, "{without} vs {with}");
}

/// The fit report measures position, velocity and acceleration; it warns on a fit that
/// reproduces badly (Figure 1 with 3 kernels) with what to try, and not on a good one.
#[test]
fn the_fit_report_warns_on_a_bad_fit_only() {
    let demo = fig1_demo(0.001);
    let report = |n: usize| {
        let o = LearnOptions::with_basis(n);
        let dmp = DiscreteDmp::learn(std::slice::from_ref(&demo), &o).unwrap();
        let r = dmp.rollout(&RolloutOptions::default()).unwrap();
        let ctx = FitContext {
            n_basis: n,
            trimmed: false,
            lwr: false,
        };
        FitReport::new(&demo, &r, ctx).unwrap()
    };
    let good = report(20);
    println!(
        "N = 20: position {:.2e}, velocity {:.2e}, acceleration {:.2e}",
        good.position[0], good.velocity[0], good.acceleration[0]
    );
    assert!(good.position[0] < 1e-4 && good.acceleration[0] < 5e-3);
    assert!(good.warning().is_none());
    let bad = report(3);
    let w = bad.warning().expect("a warning for 3 kernels");
    println!("N = 3: {w}");
    assert!(w.contains("y1") && w.contains("--basis 6"), "{w}");
}

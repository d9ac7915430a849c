//! Variations of section 2.1.8 (docs/MODEL.md §6).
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
    let lp = |t: f64, off: f64| (pi * t).sin().powi(2) * (2.0 * pi * t).sin() + off * min_jerk(t);
    let demo = Trajectory::from_fn(1, 0.001, 1.0, |t, y| y[0] = lp(t, 0.0)).unwrap();
    let goal_offset = LearnOptions {
        scaling: Some(ForcingScale::GoalOffset),
        ..Default::default()
    };
    assert!(DiscreteDmp::learn(std::slice::from_ref(&demo), &goal_offset).is_err());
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

/// Second-order canonical system (eqs. 2.16–2.17): the forcing term is gated by v, so it
/// is 0 at the start (the initial acceleration is the spring's alone) and vanishes at
/// the end; the movement is still learned.
#[test]
fn second_order_canonical_system() {
    let demo = fig1_demo(0.001);
    let dmp =
        SecondOrderDmp::learn(std::slice::from_ref(&demo), &LearnOptions::with_basis(30)).unwrap();
    let r = dmp.rollout(&RolloutOptions::default()).unwrap();
    let (g, y0, tau) = (dmp.goal()[0], dmp.y0()[0], dmp.tau());
    let tr = dmp.transformation();
    let spring = tr.alpha_z * tr.beta_z * (g - y0) / (tau * tau);
    let a0 = r.ydd.as_ref().unwrap()[0];
    println!(
        "2nd-order: ÿ(0) = {a0:.6} (spring alone {spring:.6}); reproduction RMSE {:.3e}",
        rmse(&demo.y, &r.y)
    );
    assert!((a0 - spring).abs() < 1e-9 * spring.abs());
    let st = dmp.start();
    let mut psi = vec![0.0; dmp.n_basis()];
    let mut f = [1.0];
    dmp.forcing(st.phase, &st, &mut psi, &mut f);
    assert_eq!(f[0], 0.0);
    assert!(rmse(&demo.y, &r.y) < 0.05);
    let long = dmp
        .rollout(&RolloutOptions {
            duration: Some(3.0),
            ..Default::default()
        })
        .unwrap();
    assert!((long.y.last().unwrap() - g).abs() < 1e-4);
    let m = Model::SecondOrder(dmp.clone());
    assert_eq!(
        Model::from_json(&m.to_json()).unwrap().to_json(),
        m.to_json()
    );
}

/// Hopf canonical system: started near rest the rhythm grows smoothly (no initial
/// acceleration burst) and settles on the same limit cycle as the phase oscillator.
#[test]
fn hopf_oscillator_grows_from_rest() {
    let demo = fig3_demo(0.001, 3.0);
    let hopf = HopfDmp::learn(std::slice::from_ref(&demo), &LearnOptions::default()).unwrap();
    let plain = RhythmicDmp::learn(std::slice::from_ref(&demo), &LearnOptions::default()).unwrap();
    // learned on the limit cycle: the same weights up to the Euler phase of the oscillator
    let wmax = plain
        .weights_flat()
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let dw = hopf
        .weights_flat()
        .iter()
        .zip(plain.weights_flat())
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(dw < 1e-2 * wmax, "{dw}");
    let g = hopf.goal()[0];
    let o = RolloutOptions {
        start: Some(vec![g]),
        duration: Some(8.0),
        ..Default::default()
    };
    let (h, p) = (hopf.rollout(&o).unwrap(), plain.rollout(&o).unwrap());
    let peak = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let (ah, ap) = (
        peak(&h.ydd.as_ref().unwrap()[..200]),
        peak(&p.ydd.as_ref().unwrap()[..200]),
    );
    // Euler slows the Hopf phase slightly while the amplitude grows (by γ·dt/τ), so compare
    // the settled cycle by its extent rather than sample by sample
    let (rh, rp) = (range(&h.y[7000..]), range(&p.y[7000..]));
    println!("Hopf: peak |ÿ| in the first 0.2 s {ah:.2} vs phase oscillator {ap:.2}; last-second range {rh:.4} vs {rp:.4}");
    assert!(ah < 0.2 * ap);
    assert!((rh - rp).abs() < 0.01 * rp);
    // amplitude grows monotonically over the first period
    let env: Vec<f64> = (0..5)
        .map(|k| range(&h.y[k * 200..(k + 1) * 200 + 800]))
        .collect();
    assert!(env.windows(2).all(|w| w[1] >= w[0] - 1e-9), "{env:?}");
    let m = Model::Hopf(hopf);
    assert_eq!(
        Model::from_json(&m.to_json()).unwrap().to_json(),
        m.to_json()
    );
}

/// Amplitude filter (eq. 2.20) and anchor filter (2.15) of a rhythmic DMP: a jump of r0
/// or of the anchor becomes a smooth change, without an acceleration jump.
#[test]
fn rhythmic_amplitude_and_anchor_filters() {
    let dmp = RhythmicDmp::learn(&[fig3_demo(0.001, 2.0)], &LearnOptions::default()).unwrap();
    let mut jumps = Vec::new();
    for filtered in [false, true] {
        let r = dmp
            .rollout_with(
                &RolloutOptions {
                    duration: Some(4.0),
                    ..Default::default()
                },
                &mut [],
                |k, st| {
                    if k == 0 && filtered {
                        st.alpha_r = Some(12.5);
                        st.alpha_g = Some(12.5);
                    }
                    if k == 2000 {
                        st.amplitude_target[0] = 2.0;
                        st.goal_target[0] += 0.5;
                        if !filtered {
                            st.amplitude[0] = 2.0;
                            st.goal[0] += 0.5;
                        }
                    }
                },
            )
            .unwrap();
        let ydd = r.ydd.as_ref().unwrap();
        let normal = ydd
            .windows(2)
            .take(1990)
            .skip(1000)
            .map(|w| (w[1] - w[0]).abs())
            .fold(0.0, f64::max);
        let jump = ydd
            .windows(2)
            .skip(1995)
            .take(10)
            .map(|w| (w[1] - w[0]).abs())
            .fold(0.0, f64::max);
        // the last period oscillates about the new anchor with twice the amplitude
        let last = &r.y[3000..];
        let (lo, hi) = last
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let base = &r.y[1000..2000];
        let (blo, bhi) = base
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        println!("filtered {filtered}: step change of ÿ at the switch {jump:.1} (normal {normal:.1}); range {:.3} → {:.3}", bhi - blo, hi - lo);
        assert!(((hi - lo) / (bhi - blo) - 2.0).abs() < 0.02);
        assert!((0.5 * (hi + lo) - 0.5 * (bhi + blo) - 0.5).abs() < 0.02);
        jumps.push((jump, normal));
    }
    assert!(
        jumps[0].0 > 5.0 * jumps[0].1,
        "unfiltered switch should jump: {jumps:?}"
    );
    // the filter (time constant τ/α_r ≈ 13 ms here) spreads the change over ~13 steps
    assert!(
        jumps[1].0 < 0.1 * jumps[0].0,
        "filtered switch should not: {jumps:?}"
    );
}

/// Two-dimensional Fourier input (eqs. 2.21–2.22): a simple oscillation is fitted with
/// very few kernels ("simple oscillations are easier to fit with this variant"), and the
/// Figure 3 signal as well as with the scalar input; LWR and least squares both work.
#[test]
fn fourier_input() {
    let sine = Trajectory::from_fn(1, 0.001, 3.0, |t, y| {
        y[0] = (2.0 * std::f64::consts::PI * t).sin()
    })
    .unwrap();
    let o = LearnOptions {
        n_basis: 2,
        ..Default::default()
    };
    let four = FourierDmp::learn(std::slice::from_ref(&sine), &o).unwrap();
    let plain = RhythmicDmp::learn(std::slice::from_ref(&sine), &o).unwrap();
    let run = |r: Trajectory| rmse(&sine.y[1000..3000], &r.y[1000..3000]);
    let ro = RolloutOptions {
        duration: Some(3.0),
        ..Default::default()
    };
    let (ef, ep) = (
        run(four.rollout(&ro).unwrap()),
        run(plain.rollout(&ro).unwrap()),
    );
    println!("sine with 2 kernels: Fourier input RMSE {ef:.2e}, scalar input {ep:.2e}");
    assert!(ef < 0.01 && ep > 5.0 * ef);
    let demo = fig3_demo(0.001, 3.0);
    for regression in [Regression::Lwr, Regression::LeastSquares { ridge: 1e-9 }] {
        let o = LearnOptions {
            regression,
            ..Default::default()
        };
        let f = FourierDmp::learn(std::slice::from_ref(&demo), &o).unwrap();
        let r = f.rollout(&ro).unwrap();
        let e = rmse(&demo.y[1000..3000], &r.y[1000..3000]);
        println!("Fig. 3 with the Fourier input ({regression:?}): RMSE {e:.2e}");
        assert!(e < 0.03 * 2.6);
        let m = Model::Fourier(f);
        assert_eq!(
            Model::from_json(&m.to_json()).unwrap().to_json(),
            m.to_json()
        );
    }
}

/// The step's forcing term (eight DOFs at a time from kernel-major weight rows) equals
/// `Dmp::forcing` (one DOF at a time) for every DOF count, i.e. every lane layout: 2, 4,
/// 8, 16 and 24 lanes, goal-offset and amplitude scaling, also after `set_weights`.
#[test]
fn step_forcing_equals_forcing_for_any_dof_count() {
    let n = 30;
    let basis =
        GaussianBasis::equally_spaced_in_time(n, 25.0 / 3.0, dmpkit::kernels::DCP_OVERLAP).unwrap();
    for d in [1, 2, 3, 4, 5, 7, 8, 9, 15, 16, 17, 23] {
        for scale in [ForcingScale::GoalOffset, ForcingScale::Amplitude] {
            let w: Vec<Vec<f64>> = (0..d)
                .map(|j| {
                    (0..n)
                        .map(|i| 100.0 * ((i * 7 + j * 3) as f64).sin())
                        .collect()
                })
                .collect();
            let y0: Vec<f64> = (0..d).map(|j| 0.1 * j as f64).collect();
            let goal: Vec<f64> = (0..d).map(|j| 1.0 + 0.3 * (j as f64).cos()).collect();
            let tr = Transformation {
                alpha_z: 25.0,
                beta_z: 6.25,
            };
            let canonical = ExponentialDecay {
                alpha_x: 25.0 / 3.0,
            };
            let mut dmp =
                Dmp::from_parts(canonical, basis.clone(), tr, scale, w, y0, goal, 1.0).unwrap();
            for round in 0..2 {
                if round == 1 {
                    let w2: Vec<f64> = dmp.weights_flat().iter().map(|v| 0.5 * v - 3.0).collect();
                    dmp.set_weights(&w2).unwrap();
                }
                for x in [1.0, 0.7, 0.31, 0.05, 1e-3, 1e-6] {
                    let mut st = dmp.start();
                    st.phase = [x, 0.0];
                    let mut psi = vec![0.0; n];
                    let mut f = vec![0.0; d];
                    // ÿ of the state at phase x (τ = 1): through the step's kernel sums
                    // (`evaluate`), then again after a step, at the new phase
                    dmp.evaluate(&mut st, &Coupling::default()).unwrap();
                    for when in ["before", "after"] {
                        if when == "after" {
                            dmp.step(&mut st, 1e-3, &Coupling::default()).unwrap();
                        }
                        dmp.forcing(st.phase, &st, &mut psi, &mut f);
                        for (j, &fj) in f.iter().enumerate() {
                            let want = tr.rate(st.y[j], st.z[j], st.goal[j], fj, 0.0);
                            let tol = 1e-12 * (want.abs() + fj.abs() + 1.0);
                            assert!(
                                (st.ydd[j] - want).abs() <= tol,
                                "D={d} {scale:?} round {round} x={x} {when} dof {j}: {} vs {want}",
                                st.ydd[j]
                            );
                        }
                    }
                }
            }
        }
    }
}

/// An option that does not apply to the kind being learned is an error naming it, and
/// the causes a program may handle are their own error variants.
#[test]
fn options_that_do_not_apply_are_errors() {
    let demo = fig1_demo(0.001);
    let rhythm = fig3_demo(0.001, 2.0);
    let one = std::slice::from_ref(&demo);
    let na = |r: Result<()>, option: &str| match r {
        Err(Error::NotApplicable { option: o, .. }) => assert_eq!(o, option),
        other => panic!("{option}: {other:?}"),
    };
    let trim = LearnOptions {
        trim: true,
        ..LearnOptions::default()
    };
    na(
        RhythmicDmp::learn(std::slice::from_ref(&rhythm), &trim).map(|_| ()),
        "trim",
    );
    let ax = LearnOptions {
        alpha_x: Some(4.0),
        ..LearnOptions::default()
    };
    na(
        RhythmicDmp::learn(std::slice::from_ref(&rhythm), &ax).map(|_| ()),
        "alpha_x",
    );
    na(SecondOrderDmp::learn(one, &ax).map(|_| ()), "alpha_x");
    let av = LearnOptions {
        alpha_v: Some(20.0),
        ..LearnOptions::default()
    };
    na(DiscreteDmp::learn(one, &av).map(|_| ()), "alpha_v");
    assert!(SecondOrderDmp::learn(one, &av).is_ok());
    let period = LearnOptions {
        period: Some(1.0),
        ..LearnOptions::default()
    };
    na(DiscreteDmp::learn(one, &period).map(|_| ()), "period");
    // the paper's settings of each kind are accepted by that kind
    assert!(DiscreteDmp::learn(one, &LearnOptions::paper()).is_ok());
    assert!(RhythmicDmp::learn(&[rhythm], &LearnOptions::paper_rhythmic()).is_ok());
    // start = goal under the goal-offset scaling: its own variant, naming the DOF
    let lp = Trajectory::from_fn(2, 0.001, 1.0, |t, y| {
        let p = 2.0 * std::f64::consts::PI * t * t * (3.0 - 2.0 * t);
        y[0] = 1.0 - p.cos();
        y[1] = t;
    })
    .unwrap();
    let reach = Trajectory::from_fn(2, 0.001, 1.0, |t, y| y.fill(fig1(t).0)).unwrap();
    let goal_offset = LearnOptions {
        scaling: Some(ForcingScale::GoalOffset),
        ..Default::default()
    };
    match DiscreteDmp::learn(&[reach, lp], &goal_offset) {
        Err(
            e @ Error::StartEqualsGoal {
                demo: 1, dof: 0, ..
            },
        ) => {
            assert!(e.to_string().starts_with("demonstration 2: DOF"), "{e}");
            assert!(e.demo_reason().unwrap().contains("eq. 2.19"), "{e}");
        }
        other => panic!("{other:?}"),
    }
    // a state of another model is refused, not stepped
    let dmp = DiscreteDmp::learn(one, &LearnOptions::default()).unwrap();
    let other = DiscreteDmp::learn(
        &[Trajectory::from_fn(2, 0.001, 1.0, |t, y| y.fill(t * t)).unwrap()],
        &LearnOptions::default(),
    )
    .unwrap();
    let mut st = other.start();
    assert_eq!(
        dmp.step(&mut st, 0.001, &Coupling::default()),
        Err(Error::ForeignState)
    );
}

/// A state of the same sizes that first stepped with another model (other α_z, α_x) steps
/// with this one exactly as a fresh state: the exact step's cached constants belong to the
/// model that computed them.
#[test]
fn reused_state_takes_the_stepping_models_constants() {
    let demo = [fig1_demo(0.001)];
    let a = DiscreteDmp::learn(&demo, &LearnOptions::default()).unwrap();
    let b = DiscreteDmp::learn(
        &demo,
        &LearnOptions {
            alpha_z: 20.0,
            alpha_x: Some(3.0),
            ..LearnOptions::default()
        },
    )
    .unwrap();
    let c = Coupling::default();
    let mut reused = a.start();
    a.step(&mut reused, 0.001, &c).unwrap();
    b.start_at(&mut reused, &RolloutOptions::default()).unwrap();
    let mut fresh = b.start();
    for _ in 0..500 {
        b.step(&mut reused, 0.001, &c).unwrap();
        b.step(&mut fresh, 0.001, &c).unwrap();
    }
    assert_eq!(reused.y, fresh.y);
    assert_eq!(reused.yd, fresh.yd);
    assert_eq!(reused.phase, fresh.phase);
}

/// A model file whose normalized-offset `offset_norm` is below the scaling's ε: the step,
/// the batched rollout and `Dmp::forcing` use the same factor.
#[test]
fn tiny_offset_norm_is_the_same_on_every_path() {
    let demo = fig1_demo(0.001);
    let o = LearnOptions {
        scaling: Some(ForcingScale::NormalizedGoalOffset),
        ..LearnOptions::default()
    };
    let dmp = DiscreteDmp::learn(std::slice::from_ref(&demo), &o).unwrap();
    let mut json: serde_json::Value =
        serde_json::from_str(&Model::Discrete(dmp).to_json()).unwrap();
    json["offset_norm"] = serde_json::json!([1e-7]);
    let Model::Discrete(m) = Model::from_json(&json.to_string()).unwrap() else {
        panic!("kind")
    };
    let fast = m.rollout(&RolloutOptions::default()).unwrap();
    let slow = m
        .rollout_with(&RolloutOptions::default(), &mut [], |_, _| {})
        .unwrap();
    let worst = fast
        .y
        .iter()
        .zip(&slow.y)
        .fold(0.0f64, |w, (a, b)| w.max((a - b).abs()));
    assert!(worst < 1e-9, "batched and stepped differ by {worst}");
    let mut st = m.start();
    let mut psi = vec![0.0; m.basis().len()];
    let mut f = [0.0];
    m.forcing(st.phase, &st, &mut psi, &mut f);
    m.evaluate(&mut st, &Coupling::default()).unwrap();
    let tr = m.transformation();
    let want = tr.rate(st.y[0], st.z[0], st.goal[0], f[0], 0.0) / (st.tau * st.tau);
    assert!(
        (st.ydd[0] - want).abs() <= 1e-9 * want.abs().max(1.0),
        "{} vs {want}",
        st.ydd[0]
    );
}

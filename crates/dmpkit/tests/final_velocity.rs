//! Discrete DMPs that end in motion (moving goal, docs/MODEL.md §12): `ġ = 0` is the
//! ordinary DMP, the final velocity is reached, the invariance laws hold.
use dmpkit::demos::{min_jerk, min_jerk_derivatives};
use dmpkit::{DiscreteDmp, Error, FinalVelocityDmp, LearnOptions, RolloutOptions, Trajectory};

const DT: f64 = 0.001;

/// Minimum-jerk 0 → 1 plus `v t³/3` (final velocity `v`), with exact velocities and
/// accelerations, 1 s.
fn demo(v: f64) -> Trajectory {
    let mut tr = Trajectory::from_fn(1, DT, 1.0, |t, y| {
        y[0] = min_jerk(t) + v * t * t * t / 3.0;
    })
    .unwrap();
    let yd =
        tr.t.iter()
            .map(|&t| min_jerk_derivatives(t).1 + v * t * t)
            .collect();
    let ydd =
        tr.t.iter()
            .map(|&t| min_jerk_derivatives(t).2 + 2.0 * v * t)
            .collect();
    tr.yd = Some(yd);
    tr.ydd = Some(ydd);
    tr
}

fn last(tr: &Trajectory) -> (f64, f64) {
    (
        *tr.y.last().unwrap(),
        *tr.yd.as_ref().unwrap().last().unwrap(),
    )
}

#[test]
fn zero_final_velocity_is_the_ordinary_dmp() {
    let o = LearnOptions::with_basis(30);
    let fv = FinalVelocityDmp::learn(&[demo(0.0)], &o).unwrap();
    let plain = DiscreteDmp::learn(&[demo(0.0)], &o).unwrap();
    assert_eq!(fv.goal_velocity(), &[0.0]);
    assert_eq!(fv.dmp(), &plain);
    for ro in [
        RolloutOptions::default(),
        RolloutOptions {
            goal: Some(vec![2.0]),
            tau: Some(0.7),
            ..Default::default()
        },
    ] {
        let a = fv.rollout(&ro, None).unwrap();
        let b = plain.rollout(&ro).unwrap();
        assert_eq!(a, b, "bit for bit");
        assert_eq!(plain.rollout_moving_goal(&ro, &[0.0]).unwrap(), b);
    }
}

#[test]
fn final_velocity_is_reached() {
    let v = 0.8;
    let fv = FinalVelocityDmp::learn(&[demo(v)], &LearnOptions::with_basis(30)).unwrap();
    assert!((fv.goal_velocity()[0] - v).abs() < 1e-12);
    let goal = 1.0 + v / 3.0;
    assert!((fv.goal()[0] - goal).abs() < 1e-9);
    let o = RolloutOptions::default();
    let (y, yd) = last(&fv.rollout(&o, None).unwrap());
    // the fit's error at the end of the movement: ≤ 0.5 % of the extent, 1 % of ġ
    eprintln!("learned ġ: end y {y:.5} (goal {goal:.5}), ẏ {yd:.5} (ġ {v})");
    assert!((y - goal).abs() < 5e-3 && (yd - v).abs() < 1e-2 * v);
    // another goal and final velocity, including one against the movement
    for (g, gv) in [(1.5, -0.5), (0.6, 2.0), (1.2, 0.0)] {
        let o = RolloutOptions {
            goal: Some(vec![g]),
            ..Default::default()
        };
        let (y, yd) = last(&fv.rollout(&o, Some(&[gv])).unwrap());
        eprintln!("g {g} ġ {gv}: end y {y:.5}, ẏ {yd:.5}");
        assert!((y - g).abs() < 1e-2 && (yd - gv).abs() < 2e-2, "{y} {yd}");
    }
    // an ordinary model learned from rest, asked to end in motion
    let plain = DiscreteDmp::learn(&[demo(0.0)], &LearnOptions::with_basis(30)).unwrap();
    let (y, yd) = last(&plain.rollout_moving_goal(&o, &[1.0]).unwrap());
    assert!(
        (y - 1.0).abs() < 1e-2 && (yd - 1.0).abs() < 2e-2,
        "{y} {yd}"
    );
}

#[test]
fn invariance_laws_hold() {
    let v = 0.8;
    let fv = FinalVelocityDmp::learn(&[demo(v)], &LearnOptions::with_basis(30)).unwrap();
    let base = fv.rollout(&RolloutOptions::default(), None).unwrap();
    let (y0, g) = (fv.dmp().y0()[0], fv.goal()[0]);
    // spatial: (g − y0, ġ) scaled by k scales y − y0 by k (eq. 2.3 through g − ġτ − y0)
    for k in [0.5, 3.0, -1.0] {
        let o = RolloutOptions {
            goal: Some(vec![y0 + k * (g - y0)]),
            ..Default::default()
        };
        let tr = fv.rollout(&o, Some(&[k * v])).unwrap();
        let worst =
            tr.y.iter()
                .zip(&base.y)
                .map(|(a, b)| (a - y0 - k * (b - y0)).abs())
                .fold(0.0, f64::max);
        assert!(worst < 1e-9, "spatial k = {k}: {worst}");
    }
    // temporal: τ → cτ with ġ → ġ/c and dt → c dt replays the same samples
    for c in [0.5, 2.0] {
        let o = RolloutOptions {
            tau: Some(c * fv.dmp().tau()),
            dt: Some(c * DT),
            ..Default::default()
        };
        let tr = fv.rollout(&o, Some(&[v / c])).unwrap();
        assert_eq!(tr.len(), base.len());
        let worst =
            tr.y.iter()
                .zip(&base.y)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
        assert!(worst < 1e-9, "temporal c = {c}: {worst}");
    }
}

#[test]
fn hostile_inputs_are_errors() {
    let fv = FinalVelocityDmp::learn(&[demo(0.5)], &LearnOptions::with_basis(10)).unwrap();
    let o = RolloutOptions::default();
    let e = fv.rollout(&o, Some(&[0.1, 0.2])).unwrap_err();
    assert!(
        matches!(
            e,
            Error::Dimension {
                expected: 1,
                got: 2,
                ..
            }
        ),
        "{e}"
    );
    let e = fv.rollout(&o, Some(&[f64::NAN])).unwrap_err();
    assert!(e.to_string().contains("goal velocity"), "{e}");
    let o = LearnOptions {
        trim: true,
        ..LearnOptions::with_basis(10)
    };
    assert!(matches!(
        FinalVelocityDmp::learn(&[demo(0.5)], &o),
        Err(Error::NotApplicable { option: "trim", .. })
    ));
    assert!(FinalVelocityDmp::from_dmp(fv.dmp().clone(), vec![]).is_err());
}

/// The final velocity kept in the model file (`goal_velocity`, docs/MODEL.md §12): the file
/// round trip keeps the model, an ordinary file loads unchanged (ġ = 0), and the loaded
/// model ends at the stored velocity and keeps the scaling laws.
#[test]
fn model_file_keeps_the_final_velocity() {
    let v = 0.8;
    let fv = FinalVelocityDmp::learn(&[demo(v)], &LearnOptions::with_basis(30)).unwrap();
    let text = fv.to_json();
    assert!(text.contains("\"goal_velocity\""));
    let back = FinalVelocityDmp::from_json(&text).unwrap();
    assert_eq!(back.to_json(), text, "round trip");
    assert_eq!(back.goal_velocity(), fv.goal_velocity());
    let o = RolloutOptions::default();
    let base = fv.rollout(&o, None).unwrap();
    assert_eq!(back.rollout(&o, None).unwrap(), base, "bit for bit");
    // the loaded model ends at the stored velocity: within 1 % of ġ (the fit's error)
    let (y, yd) = last(&base);
    assert!(
        (yd - v).abs() < 1e-2 * v && (y - back.goal()[0]).abs() < 5e-3,
        "{y} {yd}"
    );
    // the stored velocity overridden: at rest
    let (_, yd) = last(&back.rollout(&o, Some(&[0.0])).unwrap());
    assert!(yd.abs() < 1e-2, "{yd}");
    // spatial (k) and temporal (c) scaling of the loaded model with its stored ġ scaled
    let (y0, g) = (back.dmp().y0()[0], back.goal()[0]);
    let gd = back.goal_velocity()[0];
    for (k, c) in [(2.0, 1.0), (-0.5, 1.0), (1.0, 2.0), (1.0, 0.5)] {
        let o = RolloutOptions {
            goal: Some(vec![y0 + k * (g - y0)]),
            tau: Some(c * back.dmp().tau()),
            dt: Some(c * DT),
            ..Default::default()
        };
        let tr = back.rollout(&o, Some(&[k * gd / c])).unwrap();
        assert_eq!(tr.len(), base.len());
        let worst =
            tr.y.iter()
                .zip(&base.y)
                .map(|(a, b)| (a - y0 - k * (b - y0)).abs())
                .fold(0.0, f64::max);
        assert!(worst < 1e-9, "k = {k}, c = {c}: {worst}");
    }
    // a file without the field: Model::from_json as ever, FinalVelocityDmp with ġ = 0
    let plain = DiscreteDmp::learn(&[demo(0.0)], &LearnOptions::with_basis(30)).unwrap();
    let old = dmpkit::Model::Discrete(plain.clone()).to_json();
    assert!(!old.contains("goal_velocity"));
    let m = FinalVelocityDmp::from_json(&old).unwrap();
    assert_eq!(m.goal_velocity(), &[0.0]);
    assert_eq!(m.rollout(&o, None).unwrap(), plain.rollout(&o).unwrap());
    // Model::from_json refuses the field with the loader to use; other kinds refuse it
    let e = dmpkit::Model::from_json(&text).unwrap_err().to_string();
    assert!(e.contains("FinalVelocityDmp::from_json"), "{e}");
    let rhythmic = text.replace("\"kind\": \"discrete\"", "\"kind\": \"rhythmic\"");
    assert!(FinalVelocityDmp::from_json(&rhythmic).is_err());
    let bad = text.replace("\"goal_velocity\": [", "\"goal_velocity\": [1.0, ");
    assert!(FinalVelocityDmp::from_json(&bad).is_err());
    assert!(dmpkit::model::is_final_velocity_file(&text));
    assert!(!dmpkit::model::is_final_velocity_file(&old));
}

/// Stepping a moving-goal state reproduces the rollout to 1e-12; a goal velocity changed
/// mid-run keeps the position and velocity continuous and is reached at τ.
#[test]
fn stepping_is_the_rollout_and_takes_a_new_goal_velocity() {
    let fv = FinalVelocityDmp::learn(&[demo(0.8)], &LearnOptions::with_basis(30)).unwrap();
    let o = RolloutOptions {
        goal: Some(vec![1.4]),
        ..Default::default()
    };
    for gd in [None, Some(&[-0.3][..]), Some(&[0.0][..])] {
        let tr = fv.rollout(&o, gd).unwrap();
        let mut st = fv.start(&o, gd).unwrap();
        let g = gd.unwrap_or(fv.goal_velocity()).to_vec();
        let (mut y, mut yd) = (st.y.clone(), st.yd.clone());
        for _ in 1..tr.len() {
            fv.step(&mut st, DT, &g).unwrap();
            y.extend_from_slice(&st.y);
            yd.extend_from_slice(&st.yd);
        }
        let dy = y
            .iter()
            .zip(&tr.y)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let dv = (yd.iter().zip(tr.yd.as_ref().unwrap()))
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(dy < 1e-12 && dv < 1e-12, "{gd:?}: {dy:e} {dv:e}");
    }
    // ġ switched from 0.8 to 0.2 at t = 0.5 s: no jump, ends at 1.4 with 0.2
    let mut st = fv.start(&o, None).unwrap();
    let steps = (fv.dmp().tau() / DT).round() as usize;
    let mut prev = (st.y[0], st.yd[0]);
    let mut worst = (0.0_f64, 0.0_f64);
    for k in 0..steps {
        let g = if k < steps / 2 { 0.8 } else { 0.2 };
        fv.step(&mut st, DT, &[g]).unwrap();
        worst = (
            worst.0.max((st.y[0] - prev.0).abs()),
            worst.1.max((st.yd[0] - prev.1).abs() / DT),
        );
        prev = (st.y[0], st.yd[0]);
    }
    eprintln!(
        "switch: end y {:.4} ẏ {:.4}; largest step {:.2e}, |ÿ| {:.2}",
        st.y[0], st.yd[0], worst.0, worst.1
    );
    assert_eq!(st.goal_velocity(), &[0.2]);
    assert!(
        (st.y[0] - 1.4).abs() < 2e-2 && (st.yd[0] - 0.2).abs() < 5e-2,
        "{:?} {:?}",
        st.y,
        st.yd
    );
    assert!(worst.0 < 5.0 * DT, "a jump in position: {}", worst.0);
    // bad input: errors, the state unchanged
    let before = st.clone();
    assert!(fv.step(&mut st, DT, &[f64::NAN]).is_err());
    assert!(fv.step(&mut st, -1.0, &[0.1]).is_err());
    assert!(fv.step(&mut st, DT, &[0.1, 0.2]).is_err());
    assert_eq!(st, before);
}

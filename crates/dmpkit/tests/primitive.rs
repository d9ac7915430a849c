//! `Primitive`: every kind of model file (six joint-space, two pose) learns through
//! `Primitive::learn`, saves and loads to the same text, and names its kind; broken files
//! are errors.
use dmpkit::model::{Kind, Model, PoseModel};
use dmpkit::pose::PoseRolloutOptions;
use dmpkit::{LearnOptions, Primitive, RolloutOptions, Trajectory};
use std::f64::consts::{PI, TAU};

mod common;
use common::{pose_demo, wipe};

/// A 2-D reach with a bump, 1 s at 1 kHz.
fn reach() -> Trajectory {
    let mut tr = Trajectory::from_fn(2, 0.001, 1.0, |t, y| {
        let s = common::min_jerk(t);
        y[0] = 0.2 + 0.6 * s;
        y[1] = 0.3 + 0.3 * s + 0.15 * (PI * s).sin();
    })
    .unwrap();
    tr.names = vec!["x".into(), "y".into()];
    tr
}

/// A 2-D periodic movement of period 1 s, three periods.
fn cycle() -> Trajectory {
    let mut tr = Trajectory::from_fn(2, 0.001, 3.0, |t, y| {
        y[0] = (TAU * t).sin() + 0.25 * (2.0 * TAU * t + 0.77).cos();
        y[1] = 0.5 * (TAU * t).cos();
    })
    .unwrap();
    tr.names = vec!["a".into(), "b".into()];
    tr
}

/// Every kind with its demonstration and the name it reports.
fn cases() -> Vec<(Kind, Trajectory, &'static str)> {
    vec![
        (Kind::Discrete, reach(), "discrete"),
        (Kind::Rhythmic, cycle(), "rhythmic"),
        (
            Kind::DiscreteSecondOrder,
            reach(),
            "discrete (second-order canonical system)",
        ),
        (Kind::RhythmicHopf, cycle(), "rhythmic (Hopf oscillator)"),
        (Kind::DiscreteLocalFrame, reach(), "discrete (local frame)"),
        (
            Kind::RhythmicFourier,
            cycle(),
            "rhythmic (2-D Fourier input)",
        ),
        (Kind::Cartesian, pose_demo(0.001, 1.0), "cartesian pose"),
        (
            Kind::CartesianRhythmic,
            wipe(0.002, 2.0),
            "cartesian pose (rhythmic)",
        ),
    ]
}

#[test]
fn every_kind_learns_round_trips_and_names_itself() {
    let opts = LearnOptions::with_basis(15);
    for (kind, demo, name) in cases() {
        let p = Primitive::learn(kind, std::slice::from_ref(&demo), &opts)
            .unwrap_or_else(|e| panic!("{kind:?}: {e}"));
        assert_eq!(p.kind(), kind);
        assert_eq!(p.kind_name(), name);
        assert_eq!(p.is_pose(), kind.is_pose(), "{kind:?}");
        assert_eq!(p.as_pose().is_some(), kind.is_pose());
        assert_eq!(p.as_joint().is_some(), !kind.is_pose());
        // the Fourier input has a sine and a cosine weight per harmonic (eq. 2.22)
        let n = if kind == Kind::RhythmicFourier {
            30
        } else {
            15
        };
        assert_eq!(p.n_basis(), n, "{kind:?}");
        // bit for bit: the loaded model saves to the same text and equals the learned one
        let text = p.to_json();
        let back = Primitive::from_json(&text).unwrap_or_else(|e| panic!("{kind:?}: {e}"));
        assert_eq!(back.to_json(), text, "{kind:?}");
        assert_eq!(back, p, "{kind:?}");
        assert_eq!(p.to_file().kind, kind);
        // the arms' own loaders agree and refuse the other arm's files
        match &p {
            Primitive::Joint(m) => {
                assert_eq!(&Model::from_json(&text).unwrap(), m);
                assert!(PoseModel::from_json(&text).is_err());
            }
            Primitive::Pose(m) => {
                assert_eq!(&PoseModel::from_json(&text).unwrap(), m);
                assert!(Model::from_json(&text).is_err());
            }
            _ => unreachable!(),
        }
        // rhythmic kinds have a period 2πτ and roll out two of them by default
        let rhythmic = matches!(
            kind,
            Kind::Rhythmic | Kind::RhythmicHopf | Kind::RhythmicFourier | Kind::CartesianRhythmic
        );
        assert_eq!(p.period().is_some(), rhythmic, "{kind:?}");
        let want = if rhythmic { 2.0 * TAU * 0.7 } else { 0.7 };
        assert!(
            (p.default_duration(Some(0.7)) - want).abs() < 1e-12,
            "{kind:?}"
        );
        assert!(p.tau() > 0.0 && p.dt() > 0.0);
    }
}

#[test]
fn names_are_the_rollout_columns() {
    let opts = LearnOptions::with_basis(10);
    let p = Primitive::learn(Kind::Discrete, &[reach()], &opts).unwrap();
    assert_eq!(p.names(), ["x", "y"]);
    let j = p
        .as_joint()
        .unwrap()
        .rollout(&RolloutOptions::default())
        .unwrap();
    assert_eq!(j.names, p.names());
    for (kind, demo) in [
        (Kind::Cartesian, pose_demo(0.001, 1.0)),
        (Kind::CartesianRhythmic, wipe(0.002, 2.0)),
    ] {
        let p = Primitive::learn(kind, &[demo], &opts).unwrap();
        let tr = p
            .as_pose()
            .unwrap()
            .rollout(&PoseRolloutOptions::default())
            .unwrap()
            .to_trajectory();
        assert_eq!(tr.names, p.names());
        assert_eq!(p.names().len(), 19);
        assert_eq!(&p.names()[..7], ["x", "y", "z", "qw", "qx", "qy", "qz"]);
        assert_eq!(p.names()[18], "wz_d");
    }
}

#[test]
fn pose_kinds_need_pose_demonstrations() {
    let opts = LearnOptions::with_basis(10);
    // a 2-D demonstration is not a pose: an error, as is a pose kind given to Model::learn
    assert!(Primitive::learn(Kind::Cartesian, &[reach()], &opts).is_err());
    assert!(Model::learn(Kind::Cartesian, &[pose_demo(0.001, 1.0)], &opts).is_err());
}

#[test]
fn malformed_files_are_errors() {
    let opts = LearnOptions::with_basis(10);
    let joint = Primitive::learn(Kind::Discrete, &[reach()], &opts)
        .unwrap()
        .to_json();
    let pose = Primitive::learn(Kind::Cartesian, &[pose_demo(0.001, 1.0)], &opts)
        .unwrap()
        .to_json();
    let half = |s: &str| s[..s.len() / 2].to_string();
    let bad = [
        String::new(),
        "{".into(),
        "[1, 2, 3]".into(),
        "null".into(),
        "{\"kind\": \"discrete\"}".into(),
        "{\"format\": \"dmpkit-model\", \"version\": 2, \"kind\": \"spline\"}".into(),
        "{\"format\": \"dmpkit-model\", \"version\": 3, \"kind\": \"cartesian\"}".into(),
        half(&joint),
        half(&pose),
        joint.replacen("\"tau\":", "\"tau\": -1.0, \"x\":", 1),
        joint.replacen("\"version\": 2", "\"version\": 3", 1),
        pose.replacen("\"version\": 3", "\"version\": 2", 1),
        pose.replacen("\"orientation\"", "\"orientation_\"", 1),
        pose.replacen("\"kind\": \"cartesian\"", "\"kind\": \"discrete\"", 1),
        joint.replacen("\"kind\": \"discrete\"", "\"kind\": \"cartesian\"", 1),
        joint.replacen("\"dt\": ", "\"dt\": 1e400, \"y\": ", 1),
    ];
    for text in &bad {
        let e = Primitive::from_json(text).expect_err(text);
        let msg = e.to_string();
        assert!(!msg.is_empty() && !msg.contains('\n'), "{msg:?}");
    }
    // the one error path for text that is not a model file
    let e = Primitive::from_json("{\"a\": 1}").unwrap_err().to_string();
    assert!(e.contains("not a dmpkit model file"), "{e}");
}

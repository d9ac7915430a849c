//! Checks shared by the targets: an `Ok` holds only finite numbers and is valid.
#![allow(dead_code)]
use dmpkit::{DiscreteDmp, LearnOptions, Model, RhythmicDmp, RolloutOptions, Trajectory};

pub fn finite(tr: &Trajectory) {
    tr.validate().expect("an Ok trajectory must be valid");
    for v in [Some(&tr.y), tr.yd.as_ref(), tr.ydd.as_ref()]
        .into_iter()
        .flatten()
    {
        assert!(
            v.iter().all(|x| x.is_finite()),
            "non-finite value in an Ok output"
        );
    }
}

/// A short rollout (at most 0.3 s, at ≥ 0.1 ms steps) is finite or a one-line error.
pub fn run(m: &Model) {
    let dt = m.to_file().dt;
    let o = RolloutOptions {
        duration: Some(0.3),
        dt: (dt < 1e-4).then_some(1e-3),
        ..Default::default()
    };
    match m.rollout(&o) {
        Ok(tr) => finite(&tr),
        Err(e) => assert!(!e.to_string().contains('\n')),
    }
}

/// A model the library learned must load back from its own file.
pub fn round_trip(m: &Model) {
    let back = Model::from_json(&m.to_json()).expect("a learned model must load");
    assert_eq!(back.to_file(), m.to_file());
    run(&back);
}

pub fn learn_both(tr: &Trajectory, o: &LearnOptions) {
    if let Ok(d) = DiscreteDmp::learn(std::slice::from_ref(tr), o) {
        round_trip(&Model::Discrete(d));
    }
    if let Ok(r) = RhythmicDmp::learn(std::slice::from_ref(tr), o) {
        round_trip(&Model::Rhythmic(r));
    }
}

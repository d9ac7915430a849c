//! Hostile input to the library: every case must give an error or a finite, valid
//! result, and nothing may panic (each call runs under `catch_unwind`).
//!
//! * the corpus in `tests/hostile/` (files, with the expected outcome of each in
//!   `tests/hostile/expected.tsv`), through `io::read_csv`, `DiscreteDmp::learn` + rollout,
//!   `io::read_csv_cleaned`, `Model::from_json` and `Model::rollout`;
//! * generated files too large to commit (a 10 MB line, 2000 and 10⁶ columns, a model
//!   with 2·10⁵ kernels), every prefix of a model file, and single-byte corruptions;
//! * hostile parameters: kernel counts up to 10¹², non-positive, tiny and huge τ and dt,
//!   dt too large for stable Euler, and the sizes of states handed to `step`.

mod common;
use common::min_jerk;

use dmpkit::coupling::CouplingTerm;
use dmpkit::frame::LocalFrameDmp;
use dmpkit::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Runs `f`, failing the test (with `what`) if it panics.
fn no_panic<T>(what: &str, f: impl FnOnce() -> T) -> T {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(v) => v,
        Err(e) => {
            let msg = e
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            panic!("{what}: panicked: {msg}")
        }
    }
}

/// An error message a user can read: one line, not empty, not a whole file.
fn readable(what: &str, e: &Error) -> String {
    let m = e.to_string();
    assert!(!m.is_empty(), "{what}: empty message");
    assert!(!m.contains('\n'), "{what}: multi-line message {m:?}");
    assert!(m.len() < 600, "{what}: message of {} bytes", m.len());
    m
}

fn expect_err<T>(what: &str, r: Result<T>, want: &str) -> String {
    match r {
        Ok(_) => panic!("{what}: expected an error containing {want:?}, got Ok"),
        Err(e) => {
            let m = readable(what, &e);
            assert!(m.contains(want), "{what}: {m:?} should contain {want:?}");
            m
        }
    }
}

fn finite_traj(what: &str, tr: &Trajectory) {
    tr.validate()
        .unwrap_or_else(|e| panic!("{what}: invalid output: {e}"));
    for v in [Some(&tr.y), tr.yd.as_ref(), tr.ydd.as_ref()]
        .into_iter()
        .flatten()
    {
        assert!(v.iter().all(|x| x.is_finite()), "{what}: non-finite output");
    }
}

fn reach(dims: usize) -> Trajectory {
    Trajectory::from_fn(dims, 0.001, 1.0, |t, y| {
        for (j, v) in y.iter_mut().enumerate() {
            *v = (1.0 + j as f64) * min_jerk(t);
        }
    })
    .unwrap()
}

fn beat(dims: usize) -> Trajectory {
    Trajectory::from_fn(dims, 0.001, 2.0, |t, y| {
        for (j, v) in y.iter_mut().enumerate() {
            *v = (std::f64::consts::TAU * t + j as f64).sin();
        }
    })
    .unwrap()
}

// ---------------------------------------------------------------------------------------
// the corpus

fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/hostile")
}

/// `(kind, file, outcomes)` rows of `expected.tsv`.
fn expectations() -> Vec<(String, String, Vec<String>)> {
    let text = std::fs::read_to_string(corpus_dir().join("expected.tsv")).unwrap();
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            assert!(f.len() >= 4, "bad expected.tsv line {l:?}");
            (
                f[0].to_string(),
                f[1].to_string(),
                f[2..].iter().map(|s| s.to_string()).collect(),
            )
        })
        .collect()
}

/// Checks `r` against an `expected.tsv` cell; returns whether it succeeded.
fn check<T>(what: &str, r: &Result<T>, want: &str) -> bool {
    match (want, r) {
        ("-", _) => panic!("{what}: reached, but expected.tsv says '-'"),
        ("ok", Ok(_)) => true,
        ("ok", Err(e)) => panic!("{what}: expected success, got {e}"),
        (w, Ok(_)) => panic!("{what}: expected {w:?}, got Ok"),
        (w, Err(e)) => {
            let m = readable(what, e);
            let w = w
                .strip_prefix("err:")
                .expect("expected.tsv: ok, - or err:TEXT");
            assert!(m.contains(w), "{what}: {m:?} should contain {w:?}");
            false
        }
    }
}

#[test]
fn every_corpus_file_has_an_expectation() {
    let exp = expectations();
    for (kind, dir) in [
        ("csv", "csv"),
        ("model", "models"),
        ("pose", "pose"),
        ("pose_model", "pose_models"),
    ] {
        let mut files: Vec<String> = std::fs::read_dir(corpus_dir().join(dir))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        files.sort();
        let mut listed: Vec<String> = exp
            .iter()
            .filter(|e| e.0 == kind)
            .map(|e| e.1.clone())
            .collect();
        listed.sort();
        assert_eq!(files, listed, "tests/hostile/{dir} and expected.tsv differ");
    }
}

#[test]
fn csv_corpus() {
    let o = LearnOptions::default();
    for (kind, file, want) in expectations() {
        if kind != "csv" {
            continue;
        }
        let path = corpus_dir().join("csv").join(&file);
        let what = format!("csv/{file}");
        let parsed = no_panic(&what, || io::read_csv(&path));
        if check(&format!("{what}: read_csv"), &parsed, &want[0]) {
            let demo = parsed.unwrap();
            let learned = no_panic(&what, || {
                DiscreteDmp::learn(std::slice::from_ref(&demo), &o)
                    .and_then(|d| d.rollout(&RolloutOptions::default()))
            });
            if check(&format!("{what}: learn"), &learned, &want[1]) {
                finite_traj(&what, &learned.unwrap());
            }
            // the rhythmic learner must not panic either (most of these are not periodic)
            let r = no_panic(&what, || {
                RhythmicDmp::learn(std::slice::from_ref(&demo), &o)
                    .and_then(|d| d.rollout(&RolloutOptions::default()))
            });
            match r {
                Ok(tr) => finite_traj(&what, &tr),
                Err(e) => drop(readable(&what, &e)),
            }
        } else {
            assert_eq!(want[1], "-", "{what}: expected.tsv");
        }
        let cleaned = no_panic(&what, || io::read_csv_cleaned(&path));
        if check(&format!("{what}: read_csv_cleaned"), &cleaned, &want[2]) {
            let (tr, report) = cleaned.unwrap();
            tr.validate().unwrap();
            assert!(report.min_dt > 0.0 && report.min_dt <= report.median_dt);
            assert!(report.median_dt <= report.max_dt);
        }
    }
}

#[test]
fn model_corpus() {
    for (kind, file, want) in expectations() {
        if kind != "model" {
            continue;
        }
        let path = corpus_dir().join("models").join(&file);
        let what = format!("models/{file}");
        let text = String::from_utf8_lossy(&std::fs::read(&path).unwrap()).into_owned();
        let model = no_panic(&what, || Model::from_json(&text));
        if check(&format!("{what}: from_json"), &model, &want[0]) {
            let m = model.unwrap();
            let r = no_panic(&what, || m.rollout(&RolloutOptions::default()));
            if check(&format!("{what}: rollout"), &r, &want[1]) {
                finite_traj(&what, &r.unwrap());
            }
            // a valid model survives its own round trip
            let back = Model::from_json(&m.to_json()).unwrap();
            assert_eq!(back, m, "{what}: round trip");
        } else {
            assert_eq!(want[1], "-", "{what}: expected.tsv");
        }
    }
}

/// A pose rollout that succeeded: finite, unit quaternions, and (discrete) at the goal
/// orientation at its end within the reproduction's error (10⁻³ rad at 20 kernels).
fn valid_pose_rollout(what: &str, r: &pose::PoseTrajectory, goal: Option<Quaternion>) {
    assert!(r.len() > 2, "{what}: {} samples", r.len());
    let all = [
        &r.position,
        &r.velocity,
        &r.acceleration,
        &r.orientation,
        &r.angular_velocity,
        &r.angular_acceleration,
    ];
    assert!(
        all.iter().all(|v| v.iter().all(|x| x.is_finite())),
        "{what}: non-finite output"
    );
    for k in 0..r.len() {
        let n = r.quaternion(k).norm();
        assert!((n - 1.0).abs() < 1e-12, "{what}: |q| = {n} at sample {k}");
    }
    if let Some(g) = goal {
        let end = r.quaternion(r.len() - 1).angle_to(g);
        assert!(
            end < 1e-3,
            "{what}: ends {end} rad from the goal orientation"
        );
    }
}

/// The Cartesian pose corpus (docs/MODEL.md §14): demonstrations through `io::read_csv`
/// and `CartesianDmp::learn` + rollout, models through `PoseModel::from_json` and its
/// rollout (the rhythmic learner too, which must not panic).
#[test]
fn pose_corpus() {
    let o = LearnOptions::default();
    for (kind, file, want) in expectations() {
        let what = format!("{kind}/{file}");
        if kind == "pose" {
            let path = corpus_dir().join("pose").join(&file);
            let parsed = no_panic(&what, || io::read_csv(&path));
            if !check(&format!("{what}: read_csv"), &parsed, &want[0]) {
                assert_eq!(want[1], "-", "{what}: expected.tsv");
                continue;
            }
            let demo = parsed.unwrap();
            let learned = no_panic(&what, || {
                CartesianDmp::learn(std::slice::from_ref(&demo), &o).and_then(|d| {
                    let goal = d.goal_pose().orientation;
                    d.rollout(&pose::PoseRolloutOptions::default())
                        .map(|r| (r, goal))
                })
            });
            if check(&format!("{what}: learn"), &learned, &want[1]) {
                let (r, goal) = learned.unwrap();
                valid_pose_rollout(&what, &r, Some(goal));
            }
            let r = no_panic(&what, || {
                RhythmicCartesianDmp::learn(std::slice::from_ref(&demo), &o)
                    .and_then(|d| d.rollout(&pose::PoseRolloutOptions::default()))
            });
            match r {
                Ok(tr) => valid_pose_rollout(&what, &tr, None),
                Err(e) => drop(readable(&what, &e)),
            }
        } else if kind == "pose_model" {
            let path = corpus_dir().join("pose_models").join(&file);
            let text = String::from_utf8_lossy(&std::fs::read(&path).unwrap()).into_owned();
            let model = no_panic(&what, || model::PoseModel::from_json(&text));
            if !check(&format!("{what}: from_json"), &model, &want[0]) {
                assert_eq!(want[1], "-", "{what}: expected.tsv");
                continue;
            }
            let m = model.unwrap();
            let r = no_panic(&what, || m.rollout(&pose::PoseRolloutOptions::default()));
            if check(&format!("{what}: rollout"), &r, &want[1]) {
                let goal = m.poses().1.orientation;
                let discrete = matches!(m, model::PoseModel::Discrete(_));
                valid_pose_rollout(&what, &r.unwrap(), discrete.then_some(goal));
            }
            let back = model::PoseModel::from_json(&m.to_json()).unwrap();
            assert_eq!(back, m, "{what}: round trip");
        }
    }
}

// ---------------------------------------------------------------------------------------
// generated CSV files

/// Seconds `f` takes, the fastest of three runs (less sensitive to a busy machine).
fn fastest(mut f: impl FnMut()) -> f64 {
    (0..3)
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

/// Huge lines are rejected with the right message, in time linear in their size: each
/// case at 1 MB and at 10 MB, the larger one at most 30× slower (a quadratic scan is 100×)
/// or under 5 s (caches make small inputs disproportionately fast; a loaded 2-core machine
/// has taken 1.3 s; a quadratic scan of 10 MB takes hours), a bound that a shared machine
/// does not move the way it moves absolute times.
#[test]
fn ten_megabyte_lines() {
    let cases = |mb: usize| {
        let big = "9".repeat(mb << 20);
        [
            // one header cell
            (format!("{big}\n0\n"), "no column named 't'"),
            // a data cell: not a number, and the message quotes only 40 characters
            (format!("t,x\n0,{big}x\n1,1\n2,2\n"), "is not a number"),
            // a number of that many digits overflows to infinity
            (
                format!("t,x\n0,{big}\n1,1\n2,2\n"),
                "is not a finite number",
            ),
            // a row of half a million fields per MB
            (
                format!("t,x\n{}\n", "0,".repeat(mb << 19)),
                "fields, but the header has 2 columns",
            ),
            // a header of commas
            (
                format!("t,x{}\n", ",".repeat(mb << 20)),
                "empty column name",
            ),
        ]
    };
    for (small, large) in cases(1).into_iter().zip(cases(10)) {
        let want = small.1;
        let time = |text: &str| {
            fastest(|| {
                let r = no_panic("big line", || io::parse_csv("big.csv", text));
                expect_err("big line", r, want);
            })
        };
        let (t1, t10) = (time(&small.0), time(&large.0));
        assert!(
            t10 < (30.0 * t1).max(5.0),
            "{want}: 10 MB took {t10} s, 1 MB {t1} s (not linear)"
        );
    }
}

#[test]
fn messages_stay_one_line() {
    // a file name with a newline, a cell with a terminal escape sequence
    let r = io::parse_csv("bad\nname.csv", "");
    expect_err("file name", r, "bad\\nname.csv: empty file");
    let r = io::parse_csv("x.csv", "t,x\n0,\u{1b}[2J\n1,1\n2,2\n");
    expect_err("escape", r, "'\\u{1b}[2J' is not a number");
}

#[test]
fn a_million_columns_are_parsed_in_linear_time() {
    // 10⁶ distinct names (≈ 7 MB): a quadratic duplicate check would take hours
    let n = 1_000_000;
    let mut text = String::from("t");
    for j in 0..n {
        text.push_str(&format!(",c{j}"));
    }
    text.push('\n');
    for k in 0..3 {
        text.push_str(&k.to_string());
        for j in 0..n {
            text.push_str(if (j + k) % 2 == 0 { ",0" } else { ",1" });
        }
        text.push('\n');
    }
    let tr = no_panic("10⁶ columns", || io::parse_csv("wide.csv", &text)).unwrap();
    assert_eq!(tr.dims(), n);
    // linear: 10⁶ columns at most 30× the time of 10⁵ (a quadratic check is 100×), or
    // under two seconds
    let wide = |n: usize| {
        let mut t = String::from("t");
        for j in 0..n {
            t.push_str(&format!(",c{j}"));
        }
        t.push('\n');
        for k in 0..3 {
            t.push_str(&k.to_string());
            t.push_str(&",1".repeat(n));
            t.push('\n');
        }
        t
    };
    let (small, large) = (wide(100_000), wide(1_000_000));
    let t5 = fastest(|| assert!(io::parse_csv("wide.csv", &small).is_ok()));
    let t6 = fastest(|| assert!(io::parse_csv("wide.csv", &large).is_ok()));
    assert!(
        t6 < (30.0 * t5).max(2.0),
        "10⁶ columns took {t6} s, 10⁵ {t5} s (not linear)"
    );
    // learning it would need 2·10⁷ weights: refused before anything is allocated
    let o = LearnOptions::with_basis(20);
    let r = no_panic("10⁶ DOFs", || DiscreteDmp::learn(&[tr], &o));
    expect_err("10⁶ DOFs", r, "at most 10000000 can be learned");
    // and a duplicate among them is still found, with both columns
    let dup = text.replacen(",c999999", ",c5", 1);
    let r = no_panic("duplicate", || io::parse_csv("wide.csv", &dup));
    expect_err(
        "duplicate",
        r,
        "column 1000001: duplicate column name 'c5' (also column 7)",
    );
}

#[test]
fn two_thousand_dofs() {
    let d = 2000;
    let mut text = String::from("t");
    for j in 0..d {
        text.push_str(&format!(",q{j}"));
    }
    text.push('\n');
    for k in 0..=500 {
        let t = k as f64 * 0.002;
        text.push_str(&t.to_string());
        for j in 0..d {
            text.push_str(&format!(",{}", (j % 7) as f64 * 0.1 + min_jerk(t)));
        }
        text.push('\n');
    }
    let start = Instant::now();
    let tr = io::parse_csv("dofs.csv", &text).unwrap();
    assert_eq!(tr.dims(), d);
    let dmp = no_panic("2000 DOFs", || {
        DiscreteDmp::learn(&[tr], &LearnOptions::with_basis(20))
    })
    .unwrap();
    let out = dmp.rollout(&RolloutOptions::default()).unwrap();
    finite_traj("2000 DOFs", &out);
    let last = out.position(out.len() - 1);
    for (j, v) in last.iter().enumerate() {
        let g = (j % 7) as f64 * 0.1 + 1.0;
        assert!((v - g).abs() < 0.05, "DOF {j}: ends at {v}, goal {g}");
    }
    // the model file round trip keeps all of them
    let m = Model::from_json(&Model::Discrete(dmp).to_json()).unwrap();
    assert_eq!(m.names().len(), d);
    println!(
        "2000 DOFs: parse + learn + rollout + JSON round trip {:.2} s",
        start.elapsed().as_secs_f64()
    );
}

#[test]
fn models_with_huge_arrays() {
    let o = LearnOptions {
        rest_kernel: false,
        ..LearnOptions::with_basis(3)
    };
    let base = Model::Discrete(DiscreteDmp::learn(&[reach(1)], &o).unwrap());
    let mut v: serde_json::Value = serde_json::from_str(&base.to_json()).unwrap();
    // 2·10⁵ kernels (more than learning allows): rejected with the count
    let n = 200_001;
    v["kernels"]["centers"] = (0..n).map(|i| 1.0 - i as f64 / n as f64).collect();
    v["kernels"]["widths"] = vec![1.0; n].into();
    v["weights"] = vec![vec![0.0; n]].into();
    let text = v.to_string();
    let r = no_panic("2e5 kernels", || Model::from_json(&text));
    expect_err("2e5 kernels", r, "200001 kernels; at most 100000");
    // an unknown field whose name is a megabyte of newlines: one short line
    let mut v: serde_json::Value = serde_json::from_str(&base.to_json()).unwrap();
    v["constants"]["x\n".repeat(500_000)] = 1.0.into();
    let r = no_panic("1 MB field name", || Model::from_json(&v.to_string()));
    expect_err("1 MB field name", r, "unknown field `x\\nx\\n");
    // 10⁵ DOFs of one kernel each: a valid (if silly) model that runs, bounded by the
    // rollout size limit
    let mut v: serde_json::Value = serde_json::from_str(&base.to_json()).unwrap();
    let d = 100_000;
    v["kernels"]["centers"] = vec![0.5].into();
    v["kernels"]["widths"] = vec![10.0].into();
    v["weights"] = vec![vec![1.0]; d].into();
    v["y0"] = vec![0.0; d].into();
    v["goal"] = vec![1.0; d].into();
    v["dofs"] = (0..d).map(|j| format!("q{j}")).collect();
    // the default rollout (τ = 3 s at 1 ms) would be 3·10⁸ values
    v["tau"] = 3.0.into();
    let m = no_panic("1e5 DOFs", || Model::from_json(&v.to_string())).unwrap();
    let r = m.rollout(&RolloutOptions::default());
    expect_err(
        "1e5 DOFs rollout",
        r,
        "more samples than a rollout may hold",
    );
    let short = RolloutOptions {
        duration: Some(0.01),
        ..Default::default()
    };
    finite_traj("1e5 DOFs", &m.rollout(&short).unwrap());
}

#[test]
fn every_prefix_and_byte_flip_of_a_model_file() {
    let demo = reach(2);
    let models = [
        Model::Discrete(
            DiscreteDmp::learn(std::slice::from_ref(&demo), &LearnOptions::with_basis(4)).unwrap(),
        ),
        Model::Rhythmic(RhythmicDmp::learn(&[beat(1)], &LearnOptions::with_basis(4)).unwrap()),
    ];
    for m in models {
        let json = m.to_json();
        let bytes = json.as_bytes();
        for cut in 0..bytes.len() {
            let Ok(prefix) = std::str::from_utf8(&bytes[..cut]) else {
                continue;
            };
            let r = no_panic("prefix", || Model::from_json(prefix));
            // no prefix is a model, except the whole text minus trailing whitespace
            if prefix.trim_end() != json.trim_end() {
                assert!(r.is_err(), "prefix of {cut} bytes loaded");
            }
        }
        let short = RolloutOptions {
            duration: Some(0.05),
            ..Default::default()
        };
        for i in 0..bytes.len() {
            for b in [b'0', b'9', b'-', b'e', b'"', b',', b']', b'}', b' '] {
                let mut v = bytes.to_vec();
                v[i] = b;
                let Ok(text) = String::from_utf8(v) else {
                    continue;
                };
                if let Ok(m2) = no_panic("flip", || Model::from_json(&text)) {
                    match no_panic("flip rollout", || m2.rollout(&short)) {
                        Ok(tr) => finite_traj("flip", &tr),
                        Err(e) => drop(readable("flip rollout", &e)),
                    }
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// trajectories

#[test]
fn trajectory_constructors_and_preprocessing() {
    // absurd sizes are refused before allocating
    let r = no_panic("from_fn", || Trajectory::from_fn(1, 1e-300, 1.0, |_, _| {}));
    expect_err("from_fn 1e300 samples", r, "at most 200000000");
    let r = no_panic("from_fn", || {
        Trajectory::from_fn(usize::MAX / 2, 0.5, 1.0, |_, _| {})
    });
    expect_err("from_fn usize::MAX/2 DOFs", r, "values");
    let r = no_panic("from_fn", || Trajectory::from_fn(0, 0.1, 1.0, |_, _| {}));
    expect_err("from_fn 0 DOFs", r, "no DOF columns");
    for (dt, dur) in [
        (0.0, 1.0),
        (-1.0, 1.0),
        (f64::NAN, 1.0),
        (0.1, f64::INFINITY),
    ] {
        let r = no_panic("from_fn", || Trajectory::from_fn(1, dt, dur, |_, _| {}));
        expect_err("from_fn bad step", r, "must be finite and > 0");
    }
    // inconsistent hand-built trajectories: every preprocessing step says so
    let no_dofs = Trajectory {
        t: vec![0.0, 1.0, 2.0],
        yd: Some(vec![1.0; 3]),
        ..Default::default()
    };
    let short_y = Trajectory {
        names: vec!["a".into()],
        t: vec![0.0, 1.0, 2.0],
        y: vec![0.0; 2],
        yd: Some(vec![1.0; 5]),
        ydd: None,
    };
    for (what, tr) in [("no DOFs", &no_dofs), ("short y", &short_y)] {
        assert!(no_panic(what, || tr.validate()).is_err());
        assert!(no_panic(what, || tr.trim(0.02)).is_err(), "{what}: trim");
        assert!(no_panic(what, || tr.dominant_period(0.001)).is_err());
        assert!(no_panic(what, || tr.resample(0.001)).is_err());
        assert!(no_panic(what, || tr.cleaned()).is_err());
        let o = LearnOptions::default();
        assert!(no_panic(what, || DiscreteDmp::learn(std::slice::from_ref(tr), &o)).is_err());
        assert!(no_panic(what, || RhythmicDmp::learn(std::slice::from_ref(tr), &o)).is_err());
    }
    // writing one: to_csv does not panic, write_csv refuses
    let text = no_panic("to_csv", || io::to_csv(&short_y));
    assert!(text.starts_with("t,a,a_d\n"), "{text:?}");
    let path = std::env::temp_dir().join(format!("dmp-hostile-{}.csv", std::process::id()));
    let r = no_panic("write_csv", || io::write_csv(&path, &short_y));
    expect_err("write_csv", r, "not written: position has 2 values");
    assert!(!path.exists());
    let r = no_panic("new", || {
        Trajectory::new(vec![0.0, 1.0, 2.0], vec![0.0; 5], 2)
    });
    expect_err(
        "new",
        r,
        "position has 5 values, expected 3 samples × 2 DOFs",
    );
    // resampling three rows whose last time stamp is 10⁶ s: 10⁹ samples are refused
    let far = Trajectory::new(vec![0.0, 1.0, 1e6], vec![0.0, 0.5, 1.0], 1).unwrap();
    expect_err("resample", far.resample(0.001), "steps (need 2");
    let far = Trajectory::new(vec![0.0, 1.0, 1e5], vec![0.0, 0.5, 1.0], 1).unwrap();
    let start = Instant::now();
    expect_err("resample", far.resample(0.001), "at most 20000000");
    let o = LearnOptions::default();
    expect_err(
        "learn far",
        DiscreteDmp::learn(&[far], &o),
        "at most 20000000",
    );
    // (a refusal, not an allocation of 10⁸ samples: generous for a busy machine)
    assert!(start.elapsed().as_secs_f64() < 10.0);
    // period of a constant, of a too-short and of a non-finite demonstration
    let flat = Trajectory::new(vec![0.0, 1.0, 2.0, 3.0], vec![1.0; 4], 1).unwrap();
    expect_err("flat period", flat.dominant_period(1.0), "constant");
    expect_err(
        "bad dt period",
        reach(1).dominant_period(0.0),
        "must be finite and > 0",
    );
}

#[test]
fn start_equals_goal_and_still_dofs() {
    // a loop: rejected with goal-offset scaling, learned with amplitude scaling (eq. 2.19),
    // and by default with that DOF alone scaled by its amplitude
    let demo = Trajectory::from_fn(2, 0.001, 1.0, |t, y| {
        y[0] = (std::f64::consts::PI * t).sin();
        y[1] = t;
    })
    .unwrap();
    let goal_offset = LearnOptions {
        scaling: Some(ForcingScale::GoalOffset),
        ..Default::default()
    };
    let r = DiscreteDmp::learn(std::slice::from_ref(&demo), &goal_offset);
    expect_err("loop", r, "DOF 'y1' ends where it starts");
    let auto = DiscreteDmp::learn(std::slice::from_ref(&demo), &LearnOptions::default()).unwrap();
    assert!(auto.amplitude_scaled(0) && !auto.amplitude_scaled(1));
    finite_traj("loop", &auto.rollout(&RolloutOptions::default()).unwrap());
    let o = LearnOptions {
        scaling: Some(ForcingScale::Amplitude),
        ..Default::default()
    };
    let dmp = DiscreteDmp::learn(std::slice::from_ref(&demo), &o).unwrap();
    finite_traj("loop", &dmp.rollout(&RolloutOptions::default()).unwrap());
    // a constant DOF sampled irregularly (so resampled by the spline, which leaves
    // rounding noise of 10⁻¹⁷) does not move: zero weights, as when sampled uniformly
    let t: Vec<f64> = (0..200).map(|k| k as f64 * 0.0071).collect();
    let y: Vec<f64> = t
        .iter()
        .flat_map(|&t| [0.25, min_jerk(t / 1.4129)])
        .collect();
    let still = Trajectory::new(t, y, 2).unwrap();
    assert!(!still.is_uniform(0.001));
    let dmp = DiscreteDmp::learn(&[still], &LearnOptions::default()).unwrap();
    assert!(dmp.weights(0).unwrap().iter().all(|w| *w == 0.0));
    // so moving its goal does not make it wiggle
    let out = dmp
        .rollout(&RolloutOptions {
            goal: Some(vec![1.25, 1.0]),
            ..Default::default()
        })
        .unwrap();
    let col = Trajectory::column(&out.y, 2, 0);
    assert!(
        col.windows(2).all(|w| w[1] >= w[0] - 1e-12),
        "DOF 0 overshoots back"
    );
    // every scaling accepts the still DOF
    for s in [ForcingScale::NormalizedGoalOffset, ForcingScale::Amplitude] {
        let o = LearnOptions {
            scaling: Some(s),
            ..Default::default()
        };
        let t: Vec<f64> = (0..200).map(|k| k as f64 * 0.0071).collect();
        let y: Vec<f64> = t
            .iter()
            .flat_map(|&t| [0.25, min_jerk(t / 1.4129)])
            .collect();
        let dmp = DiscreteDmp::learn(&[Trajectory::new(t, y, 2).unwrap()], &o).unwrap();
        assert!(dmp.weights(0).unwrap().iter().all(|w| *w == 0.0), "{s:?}");
    }
}

// ---------------------------------------------------------------------------------------
// learning parameters

#[test]
fn hostile_learning_options() {
    let demo = [reach(2)];
    let rdemo = [beat(2)];
    let opts = |f: &dyn Fn(&mut LearnOptions)| {
        let mut o = LearnOptions::default();
        f(&mut o);
        o
    };
    let cases: Vec<(LearnOptions, &str)> = vec![
        (opts(&|o| o.n_basis = 0), "number of kernels"),
        (
            opts(&|o| o.n_basis = 1_000_000_000_000),
            "number of kernels",
        ),
        (opts(&|o| o.n_basis = usize::MAX), "number of kernels"),
        (opts(&|o| o.n_basis = 100_001), "number of kernels"),
        (opts(&|o| o.dt = 0.0), "dt"),
        (opts(&|o| o.dt = -0.001), "dt"),
        (opts(&|o| o.dt = f64::NAN), "dt"),
        (opts(&|o| o.dt = f64::INFINITY), "dt"),
        (opts(&|o| o.dt = 1e-300), "steps"),
        (opts(&|o| o.dt = 1e300), "steps"),
        // Euler needs dt ≤ 2τ/α_z: with τ = 1 s and α_z = 25 that is 0.08 s
        (opts(&|o| o.dt = 0.1), "too large for"),
        // a spring too stiff for the step (α_x is not tied to α_z)
        (opts(&|o| o.alpha_z = 1e6), "too large for"),
        (
            opts(&|o| {
                o.alpha_z = 1e6;
                o.alpha_x = Some(1e6 / 3.0)
            }),
            "kernel width",
        ),
        (opts(&|o| o.overlap = Some(0.0)), "overlap"),
        (opts(&|o| o.overlap = Some(1.0)), "overlap"),
        (opts(&|o| o.overlap = Some(f64::NAN)), "overlap"),
        (opts(&|o| o.overlap = Some(-0.5)), "overlap"),
        (
            opts(&|o| {
                o.alpha_z = 3000.0;
                o.alpha_x = Some(8.0)
            }),
            "too large for",
        ),
        // an underdamped spring too stiff for the step, and a canonical system too fast
        (opts(&|o| o.beta_z = Some(2000.0)), "β_z = 2000"),
        (opts(&|o| o.alpha_z = f64::NAN), "alpha_z"),
        (opts(&|o| o.alpha_z = -25.0), "alpha_z"),
        (opts(&|o| o.alpha_z = 0.0), "alpha_z"),
        (opts(&|o| o.beta_z = Some(-1.0)), "beta_z"),
        (opts(&|o| o.beta_z = Some(f64::INFINITY)), "beta_z"),
        (opts(&|o| o.alpha_x = Some(0.0)), "alpha_x"),
        (opts(&|o| o.alpha_x = Some(1e300)), "kernel width"),
        (opts(&|o| o.alpha_x = Some(1e-300)), "kernel width"),
        (
            opts(&|o| o.regression = Regression::LeastSquares { ridge: f64::NAN }),
            "ridge",
        ),
        (
            opts(&|o| {
                o.n_basis = 2001;
                o.regression = Regression::LeastSquares { ridge: 1e-9 }
            }),
            "2000 kernels",
        ),
    ];
    for (o, want) in &cases {
        let what = format!("discrete {o:?}");
        let r = no_panic(&what, || DiscreteDmp::learn(&demo, o));
        expect_err(&what, r, want);
        let r = no_panic(&what, || SecondOrderDmp::learn(&demo, o));
        assert!(r.is_err(), "second order {o:?}");
    }
    // rhythmic learners: the same kernel counts, steps and gains
    for (o, _) in cases.iter().filter(|c| c.0.alpha_x.is_none()) {
        let what = format!("rhythmic {o:?}");
        match no_panic(&what, || RhythmicDmp::learn(&rdemo, o)) {
            // dt = 0.1 s is stable for the rhythmic τ = 1/(2π) s only if 25·0.1 ≤ 2τ: no
            Ok(d) => panic!("{what}: learned {:?}", d.tau()),
            Err(e) => drop(readable(&what, &e)),
        }
        assert!(no_panic(&what, || HopfDmp::learn(&rdemo, o)).is_err());
        assert!(no_panic(&what, || FourierDmp::learn(&rdemo, o)).is_err());
    }
    // a canonical system too fast for the step: a 0.1 s movement with α_x = 300 needs
    // dt ≤ 2τ/α_x = 0.67 ms
    let quick = Trajectory::from_fn(1, 0.001, 0.1, |t, y| y[0] = min_jerk(10.0 * t)).unwrap();
    let o = opts(&|o| o.alpha_x = Some(300.0));
    expect_err(
        "α_x",
        DiscreteDmp::learn(std::slice::from_ref(&quick), &o),
        "α_x = 300",
    );
    let o = opts(&|o| o.alpha_x = Some(150.0));
    let d = DiscreteDmp::learn(&[quick], &o).unwrap();
    finite_traj("α_x = 150", &d.rollout(&RolloutOptions::default()).unwrap());
    for p in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let o = opts(&|o| o.period = Some(p));
        expect_err("period", RhythmicDmp::learn(&rdemo, &o), "period");
    }
    // 2000 DOFs × 2000 kernels of least squares would need 8·10⁹ matrix entries (64 GB)
    let wide = Trajectory::from_fn(2000, 0.01, 1.0, |t, y| y.fill(min_jerk(t))).unwrap();
    let o = LearnOptions {
        n_basis: 2000,
        dt: 0.01,
        regression: Regression::LeastSquares { ridge: 1e-9 },
        ..Default::default()
    };
    let start = Instant::now();
    let r = no_panic("LS 2000×2000²", || {
        DiscreteDmp::learn(std::slice::from_ref(&wide), &o)
    });
    expect_err("LS 2000×2000²", r, "matrix entries");
    let o = LearnOptions {
        n_basis: 100_000,
        dt: 0.01,
        regression: Regression::Lwr,
        rest_kernel: false,
        ..Default::default()
    };
    let r = no_panic("LWR 2000×1e5", || DiscreteDmp::learn(&[wide], &o));
    expect_err("LWR 2000×1e5", r, "at most 10000000 can be learned");
    assert!(
        start.elapsed().as_secs_f64() < 10.0,
        "refusals must come before allocating"
    );
    // the most kernels allowed still learn, quickly enough, with finite weights
    let start = Instant::now();
    let most = LearnOptions {
        regression: Regression::Lwr,
        rest_kernel: false,
        ..LearnOptions::with_basis(100_000)
    };
    let d = DiscreteDmp::learn(&demo, &most).unwrap();
    for (o, want) in [
        (LearnOptions::with_basis(100_000), "exceeds 100000 kernels"),
        (
            LearnOptions {
                regression: Regression::Lwr,
                ..LearnOptions::with_basis(100_000)
            },
            "rest kernel",
        ),
    ] {
        expect_err("1e5 kernels", DiscreteDmp::learn(&demo, &o), want);
    }
    assert!(d.weights_flat().iter().all(|w| w.is_finite()));
    finite_traj(
        "1e5 kernels",
        &d.rollout(&RolloutOptions::default()).unwrap(),
    );
    println!(
        "100000 kernels: learn + rollout {:.2} s",
        start.elapsed().as_secs_f64()
    );
    // several demonstrations, one of them bad: the error names it
    let bad = Trajectory::new(vec![0.0, 0.5, 1.0], vec![0.0, 1.0, 0.0], 1).unwrap();
    let ok = Trajectory::new(vec![0.0, 0.5, 1.0], vec![0.0, 0.5, 1.0], 1).unwrap();
    let goal_offset = LearnOptions {
        scaling: Some(ForcingScale::GoalOffset),
        ..LearnOptions::default()
    };
    let r = DiscreteDmp::learn(&[ok.clone(), bad.clone()], &goal_offset);
    expect_err(
        "second demo",
        r,
        "demonstration 2: DOF 'y1' ends where it starts",
    );
    // the default scales that DOF by its amplitude in both demonstrations instead
    let m = DiscreteDmp::learn(&[ok.clone(), bad], &LearnOptions::default()).unwrap();
    assert!(m.amplitude_scaled(0));
    let r = DiscreteDmp::learn(&[ok, reach(2)], &LearnOptions::default());
    expect_err("dims", r, "demonstration 2: has 2 DOFs, the first has 1");
    expect_err(
        "none",
        DiscreteDmp::learn(&[], &LearnOptions::default()),
        "no demonstration",
    );
    // huge and tiny values
    let huge = Trajectory::from_fn(1, 0.001, 1.0, |t, y| y[0] = 1e300 * min_jerk(t)).unwrap();
    // least squares (no squares of f_target) learns it; the rollout stays finite
    let d = no_panic("1e300", || {
        DiscreteDmp::learn(std::slice::from_ref(&huge), &LearnOptions::default())
    })
    .unwrap();
    finite_traj("1e300", &d.rollout(&RolloutOptions::default()).unwrap());
    // LWR's statistics square f_target: refused
    let r = no_panic("1e300 LWR", || {
        DiscreteDmp::learn(&[huge], &LearnOptions::paper())
    });
    expect_err("1e300 LWR", r, "overflows double precision");
    let big = Trajectory::from_fn(1, 0.001, 1.0, |t, y| y[0] = 1e150 * min_jerk(t)).unwrap();
    let d = DiscreteDmp::learn(&[big], &LearnOptions::default()).unwrap();
    finite_traj("1e150", &d.rollout(&RolloutOptions::default()).unwrap());
    // local frames: 1-D and 4-D demonstrations are refused
    for dims in [1, 4] {
        let r = no_panic("frame", || {
            LocalFrameDmp::learn(&[reach(dims)], &LearnOptions::default())
        });
        assert!(r.is_err(), "local frame with {dims} DOFs");
    }
}

// ---------------------------------------------------------------------------------------
// rollouts and steps

#[test]
fn hostile_rollout_options() {
    let d = DiscreteDmp::learn(&[reach(2)], &LearnOptions::default()).unwrap();
    let r = RhythmicDmp::learn(&[beat(2)], &LearnOptions::default()).unwrap();
    let cases: Vec<(RolloutOptions, &str)> = vec![
        (
            RolloutOptions {
                tau: Some(0.0),
                ..Default::default()
            },
            "tau",
        ),
        (
            RolloutOptions {
                tau: Some(-1.0),
                ..Default::default()
            },
            "tau",
        ),
        (
            RolloutOptions {
                tau: Some(f64::NAN),
                ..Default::default()
            },
            "tau",
        ),
        (
            RolloutOptions {
                tau: Some(1e300),
                ..Default::default()
            },
            "duration",
        ),
        (
            RolloutOptions {
                tau: Some(1e-300),
                ..Default::default()
            },
            "duration",
        ),
        (
            RolloutOptions {
                tau: Some(1e-6),
                duration: Some(1.0),
                ..Default::default()
            },
            "too large",
        ),
        (
            RolloutOptions {
                dt: Some(0.0),
                ..Default::default()
            },
            "dt",
        ),
        (
            RolloutOptions {
                dt: Some(-0.001),
                ..Default::default()
            },
            "dt",
        ),
        (
            RolloutOptions {
                dt: Some(f64::INFINITY),
                ..Default::default()
            },
            "dt",
        ),
        (
            RolloutOptions {
                dt: Some(1e-300),
                ..Default::default()
            },
            "duration",
        ),
        (
            RolloutOptions {
                dt: Some(0.5),
                ..Default::default()
            },
            "too large",
        ),
        (
            RolloutOptions {
                duration: Some(1e300),
                ..Default::default()
            },
            "duration",
        ),
        (
            RolloutOptions {
                duration: Some(1e6),
                ..Default::default()
            },
            "duration",
        ),
        (
            RolloutOptions {
                duration: Some(-1.0),
                ..Default::default()
            },
            "duration",
        ),
        (
            RolloutOptions {
                goal: Some(vec![1.0]),
                ..Default::default()
            },
            "goal",
        ),
        (
            RolloutOptions {
                goal: Some(vec![1.0, f64::NAN]),
                ..Default::default()
            },
            "goal",
        ),
        (
            RolloutOptions {
                start: Some(vec![]),
                ..Default::default()
            },
            "start",
        ),
        (
            RolloutOptions {
                start: Some(vec![0.0, f64::INFINITY]),
                ..Default::default()
            },
            "start",
        ),
        (
            RolloutOptions {
                amplitude: Some(vec![1.0; 3]),
                ..Default::default()
            },
            "amplitude",
        ),
        (
            RolloutOptions {
                amplitude: Some(vec![f64::NAN; 2]),
                ..Default::default()
            },
            "amplitude",
        ),
    ];
    for (o, want) in &cases {
        let what = format!("{o:?}");
        let e = no_panic(&what, || d.rollout(o));
        expect_err(&format!("discrete {what}"), e, want);
        assert!(no_panic(&what, || r.rollout(o)).is_err(), "rhythmic {what}");
    }
    // far goals and large amplitudes are finite (the system is linear in them)
    let far = RolloutOptions {
        goal: Some(vec![1e200, -1e200]),
        start: Some(vec![-1e200, 1e200]),
        ..Default::default()
    };
    finite_traj("far goal", &d.rollout(&far).unwrap());
    let loud = RolloutOptions {
        amplitude: Some(vec![1e200, 1e-200]),
        ..Default::default()
    };
    finite_traj("loud", &r.rollout(&loud).unwrap());
    // the largest step that is stable for Euler (dt = 2τ/α_z) stays bounded
    let edge = RolloutOptions {
        dt: Some(2.0 * d.tau() / 25.0),
        duration: Some(20.0),
        ..Default::default()
    };
    let out = d.rollout(&edge).unwrap();
    finite_traj("edge dt", &out);
    assert!(
        out.y.iter().all(|v| v.abs() < 100.0),
        "Euler at its limit blew up"
    );
}

#[test]
fn hostile_steps() {
    let d = DiscreteDmp::learn(&[reach(3)], &LearnOptions::default()).unwrap();
    let other = DiscreteDmp::learn(&[reach(3)], &LearnOptions::with_basis(7)).unwrap();
    let c = Coupling::default();
    for dt in [0.0, -0.001, f64::NAN, f64::INFINITY, 1.0] {
        let mut st = d.start();
        let before = st.clone();
        assert!(
            no_panic("step", || d.step(&mut st, dt, &c)).is_err(),
            "dt {dt}"
        );
        assert_eq!(st, before, "a refused step changed the state");
    }
    let mut st = d.start();
    st.tau = f64::NAN;
    assert!(no_panic("tau NaN", || d.step(&mut st, 0.001, &c)).is_err());
    st.tau = 0.0;
    assert!(no_panic("tau 0", || d.step(&mut st, 0.001, &c)).is_err());
    // resized vectors, and a state from another model
    let mut st = d.start();
    st.y.push(0.0);
    assert!(no_panic("resized", || d.step(&mut st, 0.001, &c)).is_err());
    let mut st = d.start();
    st.goal.clear();
    assert!(no_panic("no goal", || d.step(&mut st, 0.001, &c)).is_err());
    let mut st = other.start();
    assert!(no_panic("foreign", || d.step(&mut st, 0.001, &c)).is_err());
    let ct = [1.0; 2];
    let mut st = d.start();
    let bad = Coupling { ct: &ct, cc: 0.0 };
    assert!(no_panic("ct", || d.step(&mut st, 0.001, &bad)).is_err());
    let mut st = d.start();
    let mut none: [&mut dyn CouplingTerm; 0] = [];
    st.ydd.pop();
    assert!(no_panic("coupled", || d.step_coupled(&mut st, 0.001, &mut none)).is_err());
    // a phase far outside every kernel (user-written, or driven by strong temporal
    // coupling): finite, the forcing term of the nearest kernel
    for x in [-1e160, 1e160, -1e300] {
        let mut st = d.start();
        st.phase[0] = x;
        no_panic("far phase", || d.step(&mut st, 0.001, &c)).unwrap();
        assert!(
            st.ydd.iter().all(|v| v.is_finite()),
            "phase {x}: {:?}",
            st.ydd
        );
    }
    // a model assembled by hand with an underdamped spring too stiff for the step, and one
    // whose canonical system is too fast: step refuses (Euler would diverge)
    let kernels = GaussianBasis::equally_spaced_in_time(3, 8.0, 0.5).unwrap();
    let stiff = Dmp::from_parts(
        ExponentialDecay { alpha_x: 8.0 },
        kernels.clone(),
        Transformation {
            alpha_z: 25.0,
            beta_z: 5000.0,
        },
        ForcingScale::GoalOffset,
        vec![vec![0.0; 3]],
        vec![0.0],
        vec![1.0],
        1.0,
    )
    .unwrap();
    let mut st = stiff.start();
    expect_err("stiff", stiff.step(&mut st, 0.001, &c), "τ/β_z");
    let fast = Dmp::from_parts(
        ExponentialDecay { alpha_x: 5000.0 },
        kernels,
        Transformation::default(),
        ForcingScale::GoalOffset,
        vec![vec![0.0; 3]],
        vec![0.0],
        vec![1.0],
        1.0,
    )
    .unwrap();
    let mut st = fast.start();
    expect_err("fast", fast.step(&mut st, 0.001, &c), "canonical system");
    // names a model file could not hold are refused where they are set
    let mut named = d.clone();
    for bad in [
        ["x", "x", "y"],
        ["t", "a", "b"],
        ["a,b", "c", "d"],
        ["a", "a_d", "b"],
        ["a\"b", "c", "d"],
    ] {
        let names = bad.iter().map(|s| s.to_string()).collect();
        assert!(named.set_names(names).is_err(), "{bad:?}");
    }
    // NaN inside the state is the caller's: it propagates, but nothing panics and the
    // next valid state recovers
    let mut st = d.start();
    st.y[0] = f64::NAN;
    st.goal[1] = f64::INFINITY;
    no_panic("NaN state", || d.step(&mut st, 0.001, &c)).unwrap();
    let mut st = d.start();
    for _ in 0..2000 {
        d.step(&mut st, 0.001, &c).unwrap();
    }
    assert!(st.y.iter().all(|v| v.is_finite()));
}

// ---------------------------------------------------------------------------------------
// recorded (messy) demonstrations: cleaned and learned, or rejected with the reason

/// A 2 s, 2-DOF reach "recorded" at 120 Hz with ±20 % timing jitter, sensor noise of
/// 10⁻⁴, `dups` frames re-sent by the logger (exact duplicate rows), and dropped
/// frames (`drop` consecutive frames missing after frame 100).
fn recording(dups: &[usize], drop: usize) -> String {
    let mut s = String::from("t,x,y\n");
    let mut rng = 12345u64;
    let mut rand = move || {
        rng = rng
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    for k in 0..=240 {
        if (101..101 + drop).contains(&k) {
            continue;
        }
        let t = if k == 0 || k == 240 {
            k as f64 / 120.0
        } else {
            (k as f64 + 0.4 * (rand() - 0.5)) / 120.0
        };
        let s_ = min_jerk(t / 2.0);
        let row = format!(
            "{t:.6},{:.6},{:.6}\n",
            s_ + 1e-4 * (rand() - 0.5),
            0.5 - 0.5 * s_ + 1e-4 * (rand() - 0.5)
        );
        s.push_str(&row);
        if dups.contains(&k) {
            s.push_str(&row);
        }
    }
    s
}

/// RMSE of a rollout of `d` against the noise-free reach.
fn reach_error(d: &DiscreteDmp) -> f64 {
    let out = d.rollout(&RolloutOptions::default()).unwrap();
    let mut sum = 0.0;
    for (k, &t) in out.t.iter().enumerate() {
        let s = min_jerk((t / 2.0).min(1.0));
        let e = [out.y[2 * k] - s, out.y[2 * k + 1] - (0.5 - 0.5 * s)];
        sum += e[0] * e[0] + e[1] * e[1];
    }
    (sum / (2 * out.len()) as f64).sqrt()
}

#[test]
fn recorded_demonstrations_cleaned_or_rejected() {
    let o = LearnOptions::with_basis(30);
    // 1. jitter only: learned as it is (resampled by the spline), and cleaning changes nothing
    let clean = recording(&[], 0);
    let tr = io::parse_csv("rec.csv", &clean).unwrap();
    let (c, report) = io::parse_csv_cleaned("rec.csv", &clean).unwrap();
    assert_eq!(c, tr);
    assert!(report.dropped.is_empty());
    assert!(report.max_dt / report.median_dt < 1.5, "{report:?}");
    let base = reach_error(&DiscreteDmp::learn(&[tr], &o).unwrap());
    assert!(base < 5e-3, "jittered recording: RMSE {base}");

    // 2. the logger re-sent frames 7, 50 and 199: the strict reader refuses, cleaning drops
    //    them (and says which input rows) and gives exactly the clean recording
    let dup = recording(&[7, 50, 199], 0);
    let e = io::parse_csv("rec.csv", &dup).unwrap_err().to_string();
    assert!(
        e.contains("row 10, column 1 ('t')") && e.contains("is not after"),
        "{e}"
    );
    let (c, report) = io::parse_csv_cleaned("rec.csv", &dup).unwrap();
    assert_eq!(
        report.dropped,
        vec![8, 52, 202],
        "samples after the re-sent ones"
    );
    let reference = io::parse_csv("rec.csv", &clean).unwrap();
    assert_eq!(c, reference);
    let err = reach_error(&DiscreteDmp::learn(&[c], &o).unwrap());
    assert!((err - base).abs() < 1e-12);

    // 3. three dropped frames (a gap of 4 frame times, under the 10× limit): learned, the
    //    spline bridges it with little error
    let gap3 = recording(&[], 3);
    let (c, report) = io::parse_csv_cleaned("rec.csv", &gap3).unwrap();
    assert!(report.max_dt / report.median_dt > 3.0);
    let err = reach_error(&DiscreteDmp::learn(&[c], &o).unwrap());
    assert!(
        err < 2.0 * base + 1e-3,
        "3 dropped frames: RMSE {err} (clean {base})"
    );

    // 4. 30 dropped frames (0.25 s): rejected by cleaning, naming the rows and the gap
    let gap30 = recording(&[], 30);
    let e = io::parse_csv_cleaned("rec.csv", &gap30)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("gap of 0.2") && e.contains("between row 102 and row 103"),
        "{e}"
    );
    assert!(e.contains("at most 10×"), "{e}");

    // 5. a re-sent frame whose values changed (two samples, one time stamp): rejected
    let mut conflict = recording(&[], 0);
    let line = conflict.lines().nth(60).unwrap().to_string();
    let changed = line.replacen(',', ",9", 1);
    conflict = conflict.replacen(&format!("{line}\n"), &format!("{line}\n{changed}\n"), 1);
    let e = io::parse_csv_cleaned("rec.csv", &conflict)
        .unwrap_err()
        .to_string();
    assert!(e.contains("row 61 and row 62 have the same time"), "{e}");

    // 6. time going back (two frames swapped): rejected, not sorted behind the user's back
    let lines: Vec<&str> = clean.lines().collect();
    let mut swapped = lines.clone();
    swapped.swap(120, 121);
    let e = io::parse_csv_cleaned("rec.csv", &(swapped.join("\n") + "\n"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("time goes back at row 122"), "{e}");

    // 7. a frame stamped 1 µs after the previous one (a timing glitch): cleaning rejects it;
    //    the strict path learns what the data says — a 2 mm jump in 1 µs — and is far off
    let mut glitch: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    let cells: Vec<f64> = glitch[100].split(',').map(|c| c.parse().unwrap()).collect();
    glitch.insert(
        101,
        format!(
            "{:.7},{:.6},{:.6}",
            cells[0] + 1e-6,
            cells[1] + 2e-3,
            cells[2]
        ),
    );
    let glitch = glitch.join("\n") + "\n";
    let e = io::parse_csv_cleaned("rec.csv", &glitch)
        .unwrap_err()
        .to_string();
    assert!(e.contains("row 101 and row 102 are only"), "{e}");
    let strict = io::parse_csv("rec.csv", &glitch).unwrap();
    let err = reach_error(&DiscreteDmp::learn(&[strict], &o).unwrap());
    assert!(
        err > 10.0 * base,
        "the glitch should show: RMSE {err} vs {base}"
    );
    println!(
        "recorded reach: RMSE {base:.2e} clean, {err:.2e} with a 1 µs time-stamp glitch learned as is"
    );
}

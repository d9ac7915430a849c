//! Hostile input to the `dmp` binary: every case exits non-zero with exactly one line
//! `error: …` on stderr (status 1, or 2 for command-line usage errors) and no panic, or
//! succeeds and writes finite, readable output.
//!
//! The corpus `tests/hostile/` (with `expected.tsv`) is run through `dmp learn` and
//! `dmp rollout`; absurd sizes (`--basis 1000000000000`, a 10 MB line, 10⁶ columns, a
//! three-row file spanning 10⁶ s) must be refused at once, without allocating.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Instant;

const BIN: &str = env!("CARGO_BIN_EXE_dmp");

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dmp-hostile-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).expect("create scratch dir");
    dir
}

fn run(dir: &Path, args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run dmp")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Asserts success, at most one `warning: …` line on stderr (a fit that reproduces its
/// demonstration badly), and one summary line on stdout.
fn ok(dir: &Path, args: &[&str]) -> String {
    let o = run(dir, args);
    assert!(
        o.status.success(),
        "dmp {args:?} failed ({:?}): {}",
        o.status.code(),
        stderr(&o)
    );
    let err = stderr(&o);
    assert!(
        err.is_empty() || (err.starts_with("warning: ") && err.trim_end().lines().count() == 1),
        "dmp {args:?}: stderr {err}"
    );
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(out.lines().count(), 1, "dmp {args:?}: stdout {out:?}");
    out
}

/// Asserts a clean failure with status `code`: one line `error: …` containing `want`.
fn fails_with(dir: &Path, code: i32, args: &[&str], want: &str) -> String {
    let o = run(dir, args);
    let err = stderr(&o);
    assert!(!err.contains("panicked"), "dmp {args:?} panicked: {err}");
    assert_eq!(
        o.status.code(),
        Some(code),
        "dmp {args:?}: exit status, stderr {err:?}"
    );
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "dmp {args:?}: stderr must be one line, got {err:?}"
    );
    assert!(err.starts_with("error: ") && err.ends_with('\n'), "{err:?}");
    assert!(
        err.len() < 1000,
        "dmp {args:?}: {} bytes of stderr",
        err.len()
    );
    assert!(
        err.contains(want),
        "dmp {args:?}: stderr {err:?} should contain {want:?}"
    );
    assert!(
        o.stdout.is_empty(),
        "dmp {args:?}: a failure printed to stdout"
    );
    err
}

fn fails(dir: &Path, args: &[&str], want: &str) -> String {
    fails_with(dir, 1, args, want)
}

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/hostile")
        .canonicalize()
        .unwrap()
}

fn expectations() -> Vec<(String, String, Vec<String>)> {
    let text = fs::read_to_string(corpus().join("expected.tsv")).unwrap();
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            (
                f[0].to_string(),
                f[1].to_string(),
                f[2..].iter().map(|s| s.to_string()).collect(),
            )
        })
        .collect()
}

/// Every value of every data row of a CSV file is a finite number.
fn finite_csv(path: &Path) -> usize {
    let text = fs::read_to_string(path).unwrap();
    let mut rows = 0;
    for line in text.lines().skip(1) {
        for cell in line.split(',') {
            let v: f64 = cell.parse().unwrap_or(f64::NAN);
            assert!(v.is_finite(), "{}: cell {cell:?}", path.display());
        }
        rows += 1;
    }
    rows
}

#[test]
fn csv_corpus_through_learn() {
    let dir = scratch("csv");
    for (kind, file, want) in expectations() {
        if kind != "csv" {
            continue;
        }
        let path = corpus().join("csv").join(&file);
        let p = path.to_str().unwrap();
        let _ = fs::remove_file(dir.join("m.json"));
        // the library's outcome decides the CLI's: parse error, learn error or a model
        let outcome = if want[0] != "ok" { &want[0] } else { &want[1] };
        match outcome.strip_prefix("err:") {
            Some(msg) => {
                let err = fails(&dir, &["learn", p, "-o", "m.json"], msg);
                // CSV and per-demonstration errors name the file
                if want[0] != "ok" || msg.contains("DOF") || msg.contains("steps") {
                    assert!(err.contains(&file), "{file}: {err}");
                }
                assert!(!dir.join("m.json").exists(), "{file}: a model was written");
            }
            None => {
                ok(&dir, &["learn", p, "-o", "m.json"]);
                ok(&dir, &["rollout", "m.json", "-o", "r.csv"]);
                assert!(finite_csv(&dir.join("r.csv")) > 2);
            }
        }
        // rhythmic learning: a model or one clean line, never a panic
        let o = run(&dir, &["learn", "--kind", "rhythmic", p, "-o", "r.json"]);
        if o.status.success() {
            ok(&dir, &["rollout", "r.json", "-o", "rr.csv"]);
            finite_csv(&dir.join("rr.csv"));
        } else {
            fails(
                &dir,
                &["learn", "--kind", "rhythmic", p, "-o", "r.json"],
                "",
            );
        }
    }
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn model_corpus_through_rollout() {
    let dir = scratch("models");
    for (kind, file, want) in expectations() {
        if kind != "model" {
            continue;
        }
        let path = corpus().join("models").join(&file);
        let p = path.to_str().unwrap();
        let _ = fs::remove_file(dir.join("r.csv"));
        let outcome = if want[0] != "ok" { &want[0] } else { &want[1] };
        match outcome.strip_prefix("err:") {
            Some(msg) => {
                // serde's messages are the library's; the CLI adds the file name
                let err = fails(&dir, &["rollout", p, "-o", "r.csv"], msg);
                // errors of loading name the file (those of running it name the option)
                if want[0] != "ok" {
                    assert!(err.contains(&file), "{file}: {err}");
                }
                assert!(!dir.join("r.csv").exists(), "{file}: a rollout was written");
            }
            None => {
                ok(&dir, &["rollout", p, "-o", "r.csv"]);
                assert!(finite_csv(&dir.join("r.csv")) > 2);
            }
        }
    }
    let _ = fs::remove_dir_all(&dir);
}

/// The Cartesian pose corpus (docs/MODEL.md §14, the third column of its rows):
/// demonstrations through `dmp learn --kind cartesian` and `dmp rollout`, models through
/// `dmp rollout`.
#[test]
fn pose_corpus_through_cli() {
    let dir = scratch("pose");
    for (kind, file, want) in expectations() {
        let sub = match kind.as_str() {
            "pose" => "pose",
            "pose_model" => "pose_models",
            _ => continue,
        };
        let path = corpus().join(sub).join(&file);
        let p = path.to_str().unwrap();
        let _ = fs::remove_file(dir.join("m.json"));
        let _ = fs::remove_file(dir.join("r.csv"));
        let args: Vec<&str> = if kind == "pose" {
            vec!["learn", "--kind", "cartesian", p, "-o", "m.json"]
        } else {
            vec!["rollout", p, "-o", "r.csv"]
        };
        match want[2].strip_prefix("err:") {
            Some(msg) => {
                let err = fails(&dir, &args, msg);
                assert!(err.contains(&file), "{file}: {err}");
                assert!(!dir.join("m.json").exists(), "{file}: a model was written");
                assert!(!dir.join("r.csv").exists(), "{file}: a rollout was written");
            }
            None => {
                assert_eq!(want[2], "ok", "{file}: expected.tsv");
                ok(&dir, &args);
                if kind == "pose" {
                    ok(&dir, &["rollout", "m.json", "-o", "r.csv"]);
                }
                assert!(finite_csv(&dir.join("r.csv")) > 2);
            }
        }
    }
    let _ = fs::remove_dir_all(&dir);
}

fn reach_csv(dir: &Path) -> String {
    let mut s = String::from("t,x,y\n");
    for k in 0..=1000 {
        let t = k as f64 * 0.001;
        let p = dmpkit::demos::min_jerk(t);
        s.push_str(&format!("{t},{p},{}\n", 1.0 - 0.5 * p));
    }
    fs::write(dir.join("reach.csv"), s).unwrap();
    "reach.csv".into()
}

#[test]
fn absurd_sizes_are_refused_at_once() {
    let dir = scratch("sizes");
    let demo = reach_csv(&dir);
    let d = demo.as_str();
    let quick = |args: &[&str], want: &str| {
        let start = Instant::now();
        fails(&dir, args, want);
        let secs = start.elapsed().as_secs_f64();
        // a refusal before allocating, generous for a busy machine
        assert!(secs < 20.0, "dmp {args:?} took {secs} s");
    };
    quick(
        &["learn", d, "-o", "m.json", "--basis", "1000000000000"],
        "number of kernels",
    );
    quick(
        &["learn", d, "-o", "m.json", "--basis", "100001"],
        "must be between 1 and 100000",
    );
    quick(
        &[
            "learn",
            d,
            "-o",
            "m.json",
            "--kind",
            "rhythmic",
            "--basis",
            "1000000000000",
        ],
        "number of kernels",
    );
    // a count that does not even fit in 64 bits is a usage error
    fails_with(
        &dir,
        2,
        &[
            "learn",
            d,
            "-o",
            "m.json",
            "--basis",
            "99999999999999999999999",
        ],
        "--basis",
    );
    // dt so small that resampling would create 10³⁰⁰ samples, or so large there are none
    quick(&["learn", d, "-o", "m.json", "--dt", "1e-300"], "steps");
    quick(&["learn", d, "-o", "m.json", "--dt", "1e300"], "steps");
    // dt too large for stable Euler integration of a 1 s movement (needs ≤ 0.08 s)
    quick(
        &["learn", d, "-o", "m.json", "--dt", "0.1"],
        "too large for τ = 1.0000 s",
    );
    // three rows, the last at t = 10⁵ s: 10⁸ samples at 1 ms are refused
    fs::write(dir.join("far.csv"), "t,x\n0,0\n1,0.5\n100000,1\n").unwrap();
    quick(&["learn", "far.csv", "-o", "m.json"], "at most 20000000");
    // 10⁶ columns: parsed in linear time, then refused (2·10⁷ weights)
    let mut wide = String::from("t");
    for j in 0..1_000_000 {
        wide.push_str(&format!(",c{j}"));
    }
    wide.push('\n');
    for k in 0..3 {
        wide.push_str(&format!("{k}{}\n", ",0.5".repeat(1_000_000)));
    }
    fs::write(dir.join("wide.csv"), wide).unwrap();
    quick(
        &["learn", "wide.csv", "-o", "m.json"],
        "at most 10000000 can be learned",
    );
    // a 10 MB line
    fs::write(
        dir.join("line.csv"),
        format!("t,x\n0,{}\n1,1\n2,2\n", "7".repeat(10 << 20) + "x"),
    )
    .unwrap();
    quick(
        &["learn", "line.csv", "-o", "m.json"],
        "line.csv: row 2, column 2 ('x'): '7777777777777777777777777777777777777777…' is not a number",
    );
    assert!(!dir.join("m.json").exists());
    // rollouts: τ, dt and duration at the extremes
    ok(&dir, &["learn", d, "-o", "m.json"]);
    for (args, want) in [
        (&["--tau", "1e300"][..], "duration"),
        (&["--tau", "1e-300"], "duration"),
        (&["--tau", "1e-6", "--duration", "1"], "too large"),
        (&["--dt", "1e-300"], "duration"),
        (&["--dt", "0.5"], "too large"),
        (&["--duration", "1e300"], "duration"),
        (&["--duration", "1e7"], "duration"),
    ] {
        let mut a = vec!["rollout", "m.json", "-o", "r.csv"];
        a.extend_from_slice(args);
        quick(&a, want);
    }
    for (flag, v) in [
        ("--tau", "nan"),
        ("--tau=-inf", ""),
        ("--dt", "0"),
        ("--goal", "nan,1"),
        ("--start", "1,inf"),
        ("--duration", "-1"),
    ] {
        let mut a = vec!["rollout", "m.json", "-o", "r.csv", flag];
        if !v.is_empty() {
            a.push(v);
        }
        fails_with(&dir, 2, &a, flag.split('=').next().unwrap_or(flag));
    }
    // `--tau -inf` reaches the value parser (allow_hyphen_values): a usage error naming the rule
    fails_with(
        &dir,
        2,
        &["rollout", "m.json", "-o", "r.csv", "--tau", "-inf"],
        "must be a finite number > 0",
    );
    assert!(!dir.join("r.csv").exists());
    // far goals are fine: the system is linear in them
    ok(
        &dir,
        &["rollout", "m.json", "-o", "r.csv", "--goal", "1e200,-1e200"],
    );
    finite_csv(&dir.join("r.csv"));
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn two_thousand_columns_round_trip() {
    let dir = scratch("dofs");
    let d = 2000;
    let mut s = String::from("t");
    for j in 0..d {
        s.push_str(&format!(",q{j}"));
    }
    s.push('\n');
    for k in 0..=250 {
        let t = k as f64 * 0.004;
        let p = dmpkit::demos::min_jerk(t);
        s.push_str(&t.to_string());
        for j in 0..d {
            s.push_str(&format!(",{}", p + (j % 5) as f64));
        }
        s.push('\n');
    }
    fs::write(dir.join("dofs.csv"), s).unwrap();
    let start = Instant::now();
    let out = ok(&dir, &["learn", "dofs.csv", "-o", "m.json"]);
    assert!(out.contains("2000 DOFs"), "{out}");
    ok(&dir, &["rollout", "m.json", "-o", "r.csv"]);
    assert_eq!(finite_csv(&dir.join("r.csv")), 1001);
    // the rollout file is a demonstration again (positions, _d and _dd columns)
    let out = ok(&dir, &["learn", "r.csv", "-o", "m2.json"]);
    assert!(out.contains("2000 DOFs"), "{out}");
    println!(
        "2000 DOFs through learn, rollout, learn: {:.2} s",
        start.elapsed().as_secs_f64()
    );
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn files_that_are_not_files() {
    let dir = scratch("paths");
    let demo = reach_csv(&dir);
    fs::create_dir_all(dir.join("folder.csv")).unwrap();
    fails(
        &dir,
        &["learn", "folder.csv", "-o", "m.json"],
        "folder.csv: cannot read",
    );
    fails(
        &dir,
        &["rollout", "folder.csv", "-o", "r.csv"],
        "folder.csv: cannot read",
    );
    ok(&dir, &["learn", &demo, "-o", "m.json"]);
    fails(
        &dir,
        &["rollout", "m.json", "-o", "folder.csv"],
        "folder.csv: cannot write",
    );
    fails(
        &dir,
        &["learn", &demo, "-o", "folder.csv"],
        "folder.csv: cannot write",
    );
    // a model given where a demonstration is expected, and the other way round
    fails(&dir, &["learn", "m.json", "-o", "x.json"], "m.json: row 1");
    fails(&dir, &["rollout", &demo, "-o", "r.csv"], "not a model file");
    // non-UTF-8 and odd names are shown, not choked on
    fs::write(
        dir.join("ünïcødé demo.csv"),
        fs::read(dir.join(&demo)).unwrap(),
    )
    .unwrap();
    ok(&dir, &["learn", "ünïcødé demo.csv", "-o", "ü.json"]);
    let _ = fs::remove_dir_all(&dir);
}

//! End-to-end tests of the `dmp` binary: learn/rollout round trips, `dmp demo`, and every
//! error path (exit status, exactly one line on stderr naming the problem, no panic).

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_dmp");

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dmp-cli-{}-{name}", std::process::id()));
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

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Asserts success and returns stdout.
fn ok(dir: &Path, args: &[&str]) -> String {
    let o = run(dir, args);
    assert!(
        o.status.success(),
        "dmp {args:?} failed ({:?}): {}",
        o.status.code(),
        stderr(&o)
    );
    stdout(&o)
}

/// Asserts a clean failure: non-zero status (1, or 2 for usage errors), exactly one line
/// `error: …` on stderr containing every `want`, and no panic.
fn fails(dir: &Path, args: &[&str], want: &[&str]) -> String {
    let o = run(dir, args);
    let err = stderr(&o);
    let code = o.status.code();
    assert!(
        matches!(code, Some(1) | Some(2)),
        "dmp {args:?}: exit status {code:?}, stderr {err:?}"
    );
    assert!(!err.contains("panicked"), "dmp {args:?} panicked: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "dmp {args:?}: stderr must be exactly one line, got {err:?}"
    );
    assert!(err.ends_with('\n'), "{err:?}");
    assert!(err.starts_with("error: "), "dmp {args:?}: {err:?}");
    for w in want {
        assert!(
            err.contains(w),
            "dmp {args:?}: stderr {err:?} should contain {w:?}"
        );
    }
    err
}

/// Fails with status 1 (an error of the command, not of the command line).
fn fails1(dir: &Path, args: &[&str], want: &[&str]) -> String {
    let o = run(dir, args);
    assert_eq!(o.status.code(), Some(1), "dmp {args:?}: {}", stderr(&o));
    fails(dir, args, want)
}

fn min_jerk_dip(t: f64) -> f64 {
    dmpkit::demos::figure1(t).0
}

/// A discrete 2-DOF demo (1 s at 1 kHz): x goes 0 → 1 with a dip, y goes 2 → 1.5.
fn write_discrete_demo(dir: &Path) -> PathBuf {
    let mut s = String::from("t,x,y\n");
    for k in 0..=1000 {
        let t = k as f64 * 0.001;
        let x = min_jerk_dip(t);
        let y = 2.0 - 0.5 * dmpkit::demos::min_jerk(t);
        s.push_str(&format!("{t},{x},{y}\n"));
    }
    let p = dir.join("reach.csv");
    fs::write(&p, s).unwrap();
    p
}

/// A rhythmic demo: 3 s of the Figure 3 signal (period 1 s) sampled at 1 kHz.
fn write_rhythmic_demo(dir: &Path) -> PathBuf {
    let mut s = String::from("t,q\n");
    for k in 0..=3000 {
        let t = k as f64 * 0.001;
        let q = dmpkit::demos::figure3(t).0;
        s.push_str(&format!("{t},{q}\n"));
    }
    let p = dir.join("beat.csv");
    fs::write(&p, s).unwrap();
    p
}

struct Csv {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Csv {
    fn read(p: &Path) -> Csv {
        let text = fs::read_to_string(p).unwrap();
        let mut lines = text.lines();
        let header = lines.next().unwrap().split(',').map(String::from).collect();
        let rows = lines
            .map(|l| l.split(',').map(|c| c.parse::<f64>().unwrap()).collect())
            .collect();
        Csv { header, rows }
    }
    fn col(&self, name: &str) -> Vec<f64> {
        let c = self.header.iter().position(|h| h == name).unwrap();
        self.rows.iter().map(|r| r[c]).collect()
    }
}

/// A learned discrete 2-DOF model in `dir`.
fn discrete_model(dir: &Path) -> PathBuf {
    let demo = write_discrete_demo(dir);
    let model = dir.join("reach.json");
    ok(
        dir,
        &[
            "learn",
            demo.to_str().unwrap(),
            "-o",
            model.to_str().unwrap(),
        ],
    );
    model
}

#[test]
fn discrete_round_trip() {
    let dir = scratch("discrete");
    let demo = write_discrete_demo(&dir);
    let out = ok(
        &dir,
        &[
            "learn",
            demo.to_str().unwrap(),
            "-o",
            "m.json",
            "--basis",
            "30",
        ],
    );
    // one summary line with kind, DOFs, kernels, tau and the reproduction RMSE
    assert_eq!(out.trim_end().lines().count(), 1, "{out}");
    for w in ["discrete", "2 DOFs", "30 kernels", "tau = 1.0", "RMSE"] {
        assert!(out.contains(w), "summary {out:?} should contain {w:?}");
    }
    let rmse: f64 = out
        .split("RMSE = ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.parse().ok())
        .expect("RMSE value in the summary");
    assert!(rmse < 0.01, "reproduction RMSE {rmse}");
    let json = fs::read_to_string(dir.join("m.json")).unwrap();
    assert!(json.contains("\"kind\": \"discrete\""), "{json}");

    // default rollout: duration τ = 1 s at dt 0.001 → 1001 rows, ends at the goal
    ok(&dir, &["rollout", "m.json", "-o", "r.csv"]);
    let r = Csv::read(&dir.join("r.csv"));
    assert_eq!(r.header, ["t", "x", "y", "x_d", "y_d", "x_dd", "y_dd"]);
    assert_eq!(r.rows.len(), 1001);
    let t = r.col("t");
    assert!((t[1000] - 1.0).abs() < 1e-9, "{}", t[1000]);
    let (x, y) = (r.col("x"), r.col("y"));
    assert!((x[1000] - 1.0).abs() < 0.01, "final x {}", x[1000]);
    assert!((y[1000] - 1.5).abs() < 0.01, "final y {}", y[1000]);
    assert!(x.iter().all(|v| v.is_finite()));
    // the rollout reproduces the demo (it is not just a straight reach)
    let dip = x[500];
    assert!((dip - min_jerk_dip(0.5)).abs() < 0.03, "x(0.5) = {dip}");

    // --goal moves the end point; --start the beginning
    ok(
        &dir,
        &[
            "rollout", "m.json", "-o", "g.csv", "--goal", "2,-1", "--start", "0.5,2",
        ],
    );
    let g = Csv::read(&dir.join("g.csv"));
    let (gx, gy) = (g.col("x"), g.col("y"));
    assert_eq!(g.rows.len(), 1001);
    assert!((gx[0] - 0.5).abs() < 1e-12 && (gy[0] - 2.0).abs() < 1e-12);
    assert!((gx[1000] - 2.0).abs() < 0.02, "final x {}", gx[1000]);
    assert!((gy[1000] + 1.0).abs() < 0.03, "final y {}", gy[1000]);

    // --tau 2 doubles the default duration, same path twice as slow
    ok(&dir, &["rollout", "m.json", "-o", "slow.csv", "--tau", "2"]);
    let s = Csv::read(&dir.join("slow.csv"));
    assert_eq!(s.rows.len(), 2001);
    assert!((s.col("t")[2000] - 2.0).abs() < 1e-9);
    let sx = s.col("x");
    assert!(
        (sx[1000] - x[500]).abs() < 0.01,
        "{} vs {}",
        sx[1000],
        x[500]
    );
    assert!((sx[2000] - 1.0).abs() < 0.01);

    // explicit --dt and --duration: rows = duration/dt + 1
    ok(
        &dir,
        &[
            "rollout",
            "m.json",
            "-o",
            "d.csv",
            "--dt",
            "0.002",
            "--duration",
            "1.5",
        ],
    );
    let d = Csv::read(&dir.join("d.csv"));
    assert_eq!(d.rows.len(), 751);
    assert!((d.col("t")[750] - 1.5).abs() < 1e-9);

    // rk4 gives the same movement
    ok(
        &dir,
        &["rollout", "m.json", "-o", "rk.csv", "--integrator", "rk4"],
    );
    let rk = Csv::read(&dir.join("rk.csv")).col("x");
    assert!((rk[1000] - x[1000]).abs() < 0.01);

    // a rollout file can be learned again (derivative columns are read)
    ok(
        &dir,
        &[
            "learn",
            "r.csv",
            "-o",
            "again.json",
            "--integrator",
            "rk4",
            "--trim",
        ],
    );
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn rhythmic_round_trip() {
    let dir = scratch("rhythmic");
    let demo = write_rhythmic_demo(&dir);
    let out = ok(
        &dir,
        &[
            "learn",
            "--kind",
            "rhythmic",
            demo.to_str().unwrap(),
            "-o",
            "m.json",
        ],
    );
    assert_eq!(out.trim_end().lines().count(), 1, "{out}");
    for w in ["rhythmic", "1 DOF", "20 kernels", "period = ", "RMSE"] {
        assert!(out.contains(w), "summary {out:?} should contain {w:?}");
    }
    let period: f64 = out
        .split("period = ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.parse().ok())
        .expect("period in the summary");
    assert!((period - 1.0).abs() < 0.01, "learned period {period}");
    let json = fs::read_to_string(dir.join("m.json")).unwrap();
    assert!(json.contains("\"kind\": \"rhythmic\""));

    // default rollout: two periods
    ok(&dir, &["rollout", "m.json", "-o", "r.csv"]);
    let r = Csv::read(&dir.join("r.csv"));
    assert_eq!(r.header, ["t", "q", "q_d", "q_dd"]);
    let n = r.rows.len();
    assert!(
        (n as f64 - (2.0 * period / 0.001 + 1.0)).abs() <= 1.0,
        "{n} rows"
    );
    let q = r.col("q");
    let p2p = |v: &[f64]| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        hi - lo
    };
    let last = &q[n - 1000..];
    let demo_p2p = 2.2743; // peak-to-peak of the Figure 3 signal
    assert!((p2p(last) - demo_p2p).abs() < 0.15, "p2p {}", p2p(last));

    // amplitude 2 doubles the oscillation; tau halved halves the period
    ok(
        &dir,
        &[
            "rollout",
            "m.json",
            "-o",
            "a.csv",
            "--amplitude",
            "2",
            "--duration",
            "3",
        ],
    );
    let a = Csv::read(&dir.join("a.csv")).col("q");
    assert_eq!(a.len(), 3001);
    let ratio = p2p(&a[2000..]) / p2p(last);
    assert!((ratio - 2.0).abs() < 0.05, "amplitude ratio {ratio}");

    let tau = period / std::f64::consts::TAU;
    let half = format!("{}", tau / 2.0);
    ok(&dir, &["rollout", "m.json", "-o", "h.csv", "--tau", &half]);
    let h = Csv::read(&dir.join("h.csv"));
    // default duration is two periods of the new τ: half as many rows
    assert!((h.rows.len() as f64 - (period / 0.001 + 1.0)).abs() <= 1.0);
    let hq = h.col("q");
    // twice as fast: the sample at t corresponds to the default rollout at 2t
    let m = hq.len();
    for k in [m - 400, m - 250, m - 100] {
        assert!(
            (hq[k] - q[2 * k]).abs() < 0.05,
            "k={k}: {} vs {}",
            hq[k],
            q[2 * k]
        );
    }
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn demo_writes_files_and_summary() {
    let dir = scratch("demo");
    let out = ok(&dir, &["demo", "--out", "figs"]);
    for f in [
        "fig1_demo.csv",
        "fig1_model.json",
        "fig1_rollout.csv",
        "fig1_goal_2.csv",
        "fig1_goal_-1.csv",
        "fig1_tau_0.5.csv",
        "fig1_tau_2.csv",
        "fig3_demo.csv",
        "fig3_model.json",
        "fig3_rollout.csv",
        "fig3_amplitude_2.csv",
        "fig3_tau_half.csv",
    ] {
        let p = dir.join("figs").join(f);
        assert!(p.is_file(), "{f} missing; stdout:\n{out}");
        assert!(fs::metadata(&p).unwrap().len() > 100, "{f} is empty");
        assert!(out.contains(f), "summary should list {f}:\n{out}");
    }
    assert!(out.contains("learned period"), "{out}");
    // the goal-2 rollout ends at 2, the mirrored one at -1, tau 2 lasts 2 s
    let g2 = Csv::read(&dir.join("figs/fig1_goal_2.csv")).col("y");
    assert!((g2.last().unwrap() - 2.0).abs() < 0.01);
    let gm = Csv::read(&dir.join("figs/fig1_goal_-1.csv")).col("y");
    assert!((gm.last().unwrap() + 1.0).abs() < 0.01);
    let slow = Csv::read(&dir.join("figs/fig1_tau_2.csv"));
    assert_eq!(slow.rows.len(), 2001);
    // the demo's model file can be replayed by `dmp rollout`
    ok(
        &dir,
        &[
            "rollout",
            "figs/fig3_model.json",
            "-o",
            "r.csv",
            "--amplitude",
            "2",
        ],
    );
    // default output directory is `out`
    ok(&dir, &["demo"]);
    assert!(dir.join("out/fig3_tau_half.csv").is_file());
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn csv_errors_name_file_row_and_column() {
    let dir = scratch("csv-errors");
    let cases: &[(&str, &str, &[&str])] = &[
        (
            "missing.csv",
            "t,x\n0,0\n0.5,\n1,1\n",
            &["missing.csv", "row 3", "column 2", "missing value"],
        ),
        (
            "word.csv",
            "t,x\n0,0\n0.5,abc\n1,1\n",
            &["word.csv", "row 3", "column 2", "'abc' is not a number"],
        ),
        (
            "nan.csv",
            "t,x\n0,0\n0.5,1\n1,NaN\n",
            &["nan.csv", "row 4", "column 2", "not a finite number"],
        ),
        (
            "inf.csv",
            "t,x\n0,0\n0.5,inf\n1,1\n",
            &["inf.csv", "row 3", "column 2", "not a finite number"],
        ),
        (
            "ninf.csv",
            "t,x\n0,0\n-inf,1\n1,1\n",
            &["ninf.csv", "row 3", "column 1", "not a finite number"],
        ),
        (
            "few.csv",
            "t,x\n0,0\n1,1\n",
            &["few.csv", "2 data rows", "at least 3"],
        ),
        (
            "time.csv",
            "t,x\n0,0\n0.5,1\n0.5,2\n1,3\n",
            &["time.csv", "row 4", "column 1", "not after"],
        ),
        (
            "back.csv",
            "t,x\n0,0\n0.5,1\n0.2,2\n1,3\n",
            &["back.csv", "row 4", "not after"],
        ),
        (
            "ragged.csv",
            "t,x\n0,0\n0.5,1,7\n1,3\n",
            &["ragged.csv", "row 3", "3 fields", "2 columns"],
        ),
        (
            "short.csv",
            "t,x\n0,0\n0.5\n1,3\n",
            &["short.csv", "row 3", "1 fields"],
        ),
        ("empty.csv", "", &["empty.csv", "empty file"]),
        ("blank.csv", "\n\n", &["blank.csv", "empty file"]),
        ("header.csv", "t,x\n", &["header.csv", "0 data rows"]),
        (
            "not_t.csv",
            "time,x\n0,0\n1,1\n2,2\n",
            &["not_t.csv", "no column named 't'"],
        ),
        ("semi.csv", "t;x\n0;0\n1;1\n2;2\n", &["semi.csv", "comma"]),
    ];
    for (name, text, want) in cases {
        fs::write(dir.join(name), text).unwrap();
        fails1(&dir, &["learn", name, "-o", "m.json"], want);
        fails1(
            &dir,
            &["learn", "--kind", "rhythmic", name, "-o", "m.json"],
            want,
        );
        assert!(!dir.join("m.json").exists(), "{name}: a model was written");
    }
    // the error names the offending file among several
    let good = write_discrete_demo(&dir);
    fails1(
        &dir,
        &["learn", good.to_str().unwrap(), "nan.csv", "-o", "m.json"],
        &["nan.csv", "row 4"],
    );
    // a learning error of the second demonstration names that file
    fs::write(dir.join("still.csv"), "t,x,y\n0,1,2\n0.5,1.5,2\n1,1,1\n").unwrap();
    fails1(
        &dir,
        &[
            "learn",
            good.to_str().unwrap(),
            "still.csv",
            "--scaling",
            "goal-offset",
            "-o",
            "m.json",
        ],
        &["still.csv", "'x'", "ends where it starts"],
    );
    // by default that DOF is scaled by its amplitude, and the summary says so
    let o = run(&dir, &["learn", "still.csv", "-o", "m.json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("amplitude scaling (eq. 2.19) for x (ends where it starts)"),
        "{out}"
    );
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn missing_and_unwritable_files() {
    let dir = scratch("files");
    fails1(
        &dir,
        &["learn", "nowhere.csv", "-o", "m.json"],
        &["nowhere.csv", "cannot read"],
    );
    fails1(
        &dir,
        &["rollout", "nowhere.json", "-o", "r.csv"],
        &["nowhere.json", "cannot read"],
    );
    let model = discrete_model(&dir);
    let m = model.to_str().unwrap();
    fails1(
        &dir,
        &["rollout", m, "-o", "no/such/dir/r.csv"],
        &["no/such/dir/r.csv", "cannot write"],
    );
    let demo = dir.join("reach.csv");
    fails1(
        &dir,
        &["learn", demo.to_str().unwrap(), "-o", "no/such/dir/m.json"],
        &["no/such/dir/m.json", "cannot write"],
    );
    // a file where the demo directory should be
    fs::write(dir.join("plain"), "x").unwrap();
    fails1(&dir, &["demo", "--out", "plain/sub"], &["plain/sub"]);
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn bad_flags() {
    let dir = scratch("flags");
    let model = discrete_model(&dir);
    let m = model.to_str().unwrap();
    let demo = dir.join("reach.csv");
    let d = demo.to_str().unwrap();
    fails(
        &dir,
        &["learn", d, "-o", "x.json", "--kind", "wobbly"],
        &["'wobbly'", "--kind", "discrete"],
    );
    fails(
        &dir,
        &["learn", d, "-o", "x.json", "--integrator", "rk5"],
        &["'rk5'", "--integrator"],
    );
    fails(
        &dir,
        &["rollout", m, "-o", "r.csv", "--integrator", "leapfrog"],
        &["'leapfrog'", "--integrator"],
    );
    fails(
        &dir,
        &["learn", d, "-o", "x.json", "--dt", "0"],
        &["--dt", "> 0"],
    );
    fails(
        &dir,
        &["learn", d, "-o", "x.json", "--dt", "-0.001"],
        &["--dt", "> 0"],
    );
    fails(
        &dir,
        &["learn", d, "-o", "x.json", "--dt", "fast"],
        &["--dt", "'fast'"],
    );
    fails(
        &dir,
        &["learn", d, "-o", "x.json", "--basis", "0"],
        &["--basis"],
    );
    fails(
        &dir,
        &["learn", d, "-o", "x.json", "--basis", "many"],
        &["--basis"],
    );
    fails(
        &dir,
        &["rollout", m, "-o", "r.csv", "--tau", "0"],
        &["--tau", "> 0"],
    );
    fails(
        &dir,
        &["rollout", m, "-o", "r.csv", "--tau", "-2"],
        &["--tau", "> 0"],
    );
    fails(
        &dir,
        &["rollout", m, "-o", "r.csv", "--tau=-2"],
        &["--tau", "> 0"],
    );
    fails(
        &dir,
        &["rollout", m, "-o", "r.csv", "--tau", "inf"],
        &["--tau", "> 0"],
    );
    fails(
        &dir,
        &["rollout", m, "-o", "r.csv", "--dt", "0"],
        &["--dt", "> 0"],
    );
    fails(
        &dir,
        &["rollout", m, "-o", "r.csv", "--dt", "-1"],
        &["--dt", "> 0"],
    );
    fails(
        &dir,
        &["rollout", m, "-o", "r.csv", "--duration", "0"],
        &["--duration", "> 0"],
    );
    // dt too large for the model's τ: the library says why
    fails1(
        &dir,
        &["rollout", m, "-o", "r.csv", "--dt", "0.5"],
        &["dt", "too large"],
    );
    // wrong-length vectors name the flag and the expected count
    fails1(
        &dir,
        &["rollout", m, "-o", "r.csv", "--goal", "1"],
        &["--goal", "expected 2 values", "got 1"],
    );
    fails1(
        &dir,
        &["rollout", m, "-o", "r.csv", "--goal", "1,2,3"],
        &["--goal", "expected 2", "got 3"],
    );
    fails1(
        &dir,
        &["rollout", m, "-o", "r.csv", "--start", "0"],
        &["--start", "expected 2", "got 1"],
    );
    fails(
        &dir,
        &["rollout", m, "-o", "r.csv", "--goal", "1,x"],
        &["--goal", "'x' is not a number"],
    );
    fails(
        &dir,
        &["rollout", m, "-o", "r.csv", "--goal", "1,NaN"],
        &["--goal", "not a finite number"],
    );
    fails1(
        &dir,
        &["rollout", m, "-o", "r.csv", "--amplitude", "2,2"],
        &["--amplitude", "rhythmic"],
    );
    // negative values are accepted as values, not taken for flags
    ok(&dir, &["rollout", m, "-o", "r.csv", "--goal", "-1,-2"]);
    // usage errors
    fails(&dir, &["learn", d], &["--out"]);
    fails(&dir, &["learn", "-o", "x.json"], &["DEMO.csv"]);
    fails(&dir, &["rollout", m], &["--out"]);
    fails(&dir, &["explode"], &["'explode'"]);
    fails(&dir, &[], &["no command"]);
    fails(
        &dir,
        &["rollout", m, "-o", "r.csv", "--gaol", "1,2"],
        &["--gaol"],
    );
    fails1(
        &dir,
        &["learn", "--kind", "rhythmic", "--trim", d, "-o", "x.json"],
        &["--trim"],
    );
    assert!(!dir.join("x.json").exists());
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn bad_model_files() {
    let dir = scratch("models");
    let model = discrete_model(&dir);
    let json = fs::read_to_string(&model).unwrap();
    let rollout = |name: &str, want: &[&str]| {
        fails1(&dir, &["rollout", name, "-o", "r.csv"], want);
        assert!(!dir.join("r.csv").exists(), "{name}: a rollout was written");
    };

    // truncated
    fs::write(dir.join("cut.json"), &json[..json.len() / 2]).unwrap();
    rollout("cut.json", &["cut.json", "not a model file", "EOF"]);
    fs::write(dir.join("zero.json"), "").unwrap();
    rollout("zero.json", &["zero.json", "not a model file"]);

    // another version
    assert!(json.contains("\"version\": 2"), "{json}");
    fs::write(
        dir.join("v3.json"),
        json.replacen("\"version\": 2", "\"version\": 3", 1),
    )
    .unwrap();
    rollout(
        "v3.json",
        &["v3.json: model file version 3 is not supported"],
    );

    // not JSON at all (a CSV file)
    let demo = dir.join("reach.csv");
    rollout(demo.to_str().unwrap(), &["reach.csv", "not a model file"]);
    fs::write(dir.join("bin.json"), [0xffu8, 0xfe, 0x00, 0x41]).unwrap();
    rollout("bin.json", &["bin.json", "not a model file"]);

    // JSON, but not a model
    fs::write(dir.join("other.json"), "{\"name\": \"x\"}").unwrap();
    rollout("other.json", &["other.json", "format"]);
    fs::write(dir.join("array.json"), "[1, 2, 3]").unwrap();
    rollout("array.json", &["array.json", "not a model file"]);

    // a model whose fields are inconsistent or invalid
    fs::write(
        dir.join("tau.json"),
        json.replacen("\"tau\": 1.0", "\"tau\": -1.0", 1),
    )
    .unwrap();
    rollout("tau.json", &["tau.json", "tau"]);
    let no_weights = json.replacen("\"weights\"", "\"weightz\"", 1);
    fs::write(dir.join("field.json"), no_weights).unwrap();
    rollout("field.json", &["field.json", "weight"]);

    // the untouched model still works
    ok(&dir, &["rollout", model.to_str().unwrap(), "-o", "r.csv"]);
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn help_lists_every_flag() {
    let dir = scratch("help");
    let learn = ok(&dir, &["learn", "--help"]);
    for f in [
        "--out",
        "--kind",
        "--basis",
        "--dt",
        "--trim",
        "--integrator",
        "--regression",
        "--ridge",
        "--overlap",
        "--alpha-x",
        "--paper",
        "--no-rest-kernel",
    ] {
        assert!(learn.contains(f), "learn --help lacks {f}");
    }
    let rollout = ok(&dir, &["rollout", "--help"]);
    for f in [
        "--out",
        "--start",
        "--goal",
        "--tau",
        "--dt",
        "--duration",
        "--amplitude",
        "--integrator",
        "--start-velocity",
    ] {
        assert!(rollout.contains(f), "rollout --help lacks {f}");
    }
    assert!(ok(&dir, &["demo", "--help"]).contains("--out"));
    let _ = fs::remove_dir_all(&dir);
}

/// Online modulation from the command line (issue: coupling terms, variants, frames).
#[test]
fn modulation_flags() {
    let dir = scratch("modulation");
    discrete_model(&dir);
    // 2-D obstacle at the middle of the path: the path keeps out of the disc and ends at g
    ok(&dir, &["rollout", "reach.json", "-o", "plain.csv"]);
    let plain = Csv::read(&dir.join("plain.csv"));
    let (px, py) = (plain.col("x"), plain.col("y"));
    let (cx, cy) = (px[500], py[500] + 0.02);
    let obstacle = format!("{cx},{cy},0.05");
    ok(
        &dir,
        &[
            "rollout",
            "reach.json",
            "-o",
            "avoid.csv",
            "--obstacle",
            &obstacle,
            "--duration",
            "2",
        ],
    );
    let av = Csv::read(&dir.join("avoid.csv"));
    let (ax, ay) = (av.col("x"), av.col("y"));
    let clearance = ax
        .iter()
        .zip(&ay)
        .map(|(x, y)| ((x - cx).powi(2) + (y - cy).powi(2)).sqrt() - 0.05)
        .fold(f64::INFINITY, f64::min);
    assert!(clearance > 0.0, "entered the obstacle: {clearance}");
    assert!((ax.last().unwrap() - px.last().unwrap()).abs() < 1e-3);
    // goal switch at 0.5 s, filtered: reaches the new goal, no position jump
    ok(
        &dir,
        &[
            "rollout",
            "reach.json",
            "-o",
            "switch.csv",
            "--goal-at",
            "0.5:2,1",
            "--duration",
            "2",
        ],
    );
    let sw = Csv::read(&dir.join("switch.csv"));
    let x = sw.col("x");
    assert!((x.last().unwrap() - 2.0).abs() < 1e-3);
    assert!(x.windows(2).all(|w| (w[1] - w[0]).abs() < 0.01));
    // holding: the output has the point-mass columns and the mass stays put while held
    ok(
        &dir,
        &[
            "rollout",
            "reach.json",
            "-o",
            "hold.csv",
            "--hold",
            "0.35:0.9",
            "--duration",
            "3",
        ],
    );
    let h = Csv::read(&dir.join("hold.csv"));
    assert!(h.header.contains(&"x_a".to_string()) && h.header.contains(&"y_cmd".to_string()));
    let xa = h.col("x_a");
    assert!(
        (xa[400] - xa[850]).abs() < 1e-12,
        "the mass moved while held"
    );
    assert!((xa.last().unwrap() - px.last().unwrap()).abs() < 5e-3);
    // variants: second-order canonical system, amplitude scaling, local frame, Hopf
    ok(
        &dir,
        &[
            "learn",
            "reach.csv",
            "-o",
            "so.json",
            "--canonical",
            "second-order",
        ],
    );
    ok(
        &dir,
        &[
            "learn",
            "reach.csv",
            "-o",
            "amp.json",
            "--scaling",
            "amplitude",
        ],
    );
    ok(
        &dir,
        &["rollout", "amp.json", "-o", "amp.csv", "--amplitude", "2,1"],
    );
    ok(
        &dir,
        &["learn", "reach.csv", "-o", "lf.json", "--local-frame"],
    );
    ok(
        &dir,
        &[
            "rollout", "lf.json", "-o", "lf.csv", "--start", "0,0", "--goal", "0,3",
        ],
    );
    let lf = Csv::read(&dir.join("lf.csv"));
    assert!((lf.col("y").last().unwrap() - 3.0).abs() < 1e-2);
    write_rhythmic_demo(&dir);
    ok(
        &dir,
        &[
            "learn",
            "beat.csv",
            "--kind",
            "rhythmic",
            "--canonical",
            "hopf",
            "-o",
            "hopf.json",
        ],
    );
    // errors
    fails(
        &dir,
        &["rollout", "reach.json", "-o", "x.csv", "--obstacle", "1"],
        &["--obstacle", "2 coordinates"],
    );
    fails(
        &dir,
        &[
            "rollout",
            "reach.json",
            "-o",
            "x.csv",
            "--obstacle",
            "1,1,-1",
        ],
        &["radius"],
    );
    fails(
        &dir,
        &["rollout", "reach.json", "-o", "x.csv", "--goal-at", "0.5"],
        &["T:v"],
    );
    fails(
        &dir,
        &["rollout", "reach.json", "-o", "x.csv", "--goal-at", "0.5:1"],
        &["--goal-at", "expected 2"],
    );
    fails(
        &dir,
        &["rollout", "reach.json", "-o", "x.csv", "--hold", "0.9:0.3"],
        &["end after it starts"],
    );
    fails(
        &dir,
        &["rollout", "reach.json", "-o", "x.csv", "--amplitude", "1,1"],
        &["--amplitude"],
    );
    fails(
        &dir,
        &["rollout", "lf.json", "-o", "x.csv", "--hold", "0.1:0.2"],
        &["local frame"],
    );
    fails(
        &dir,
        &[
            "learn",
            "beat.csv",
            "--kind",
            "rhythmic",
            "--canonical",
            "second-order",
            "-o",
            "x.json",
        ],
        &["not a rhythmic canonical system"],
    );
    fails(
        &dir,
        &[
            "learn",
            "reach.csv",
            "-o",
            "x.json",
            "--local-frame",
            "--scaling",
            "goal-offset",
        ],
        &["--local-frame"],
    );
}

/// `dmp recognize` on a small synthetic data set (three 2-D shapes × 4 instances at other
/// sizes and speeds), and its error paths.
#[test]
fn recognize_command() {
    use std::f64::consts::PI;
    let dir = scratch("recognize");
    type Shape = fn(f64) -> (f64, f64);
    let shapes: [(&str, Shape); 3] = [
        ("arc", |s| ((PI * s).sin(), s)),
        ("zigzag", |s| (s, (3.0 * PI * s).sin() * 0.4 + s)),
        ("loop", |s| {
            (
                s + 0.3 * (2.0 * PI * s).sin(),
                0.3 * (1.0 - (2.0 * PI * s).cos()) + 0.5 * s,
            )
        }),
    ];
    for (name, f) in shapes {
        let cls = dir.join("data").join(name);
        fs::create_dir_all(&cls).unwrap();
        for k in 0..4 {
            let (scale, dur) = (1.0 + 0.3 * k as f64, 1.0 + 0.25 * k as f64);
            let mut text = String::from("t,x,y\n");
            let n = (dur * 1000.0) as usize;
            for i in 0..=n {
                let t = i as f64 * 0.001;
                let u = t / dur;
                let s = dmpkit::demos::min_jerk(u);
                let (x, y) = f(s);
                text.push_str(&format!(
                    "{t},{},{}\n",
                    scale * x,
                    scale * y + 0.01 * (k as f64)
                ));
            }
            fs::write(cls.join(format!("{k}.csv")), text).unwrap();
        }
    }
    let out = ok(
        &dir,
        &[
            "recognize",
            "--data",
            "data",
            "--json",
            "r.json",
            "--baseline",
            "dtw",
        ],
    );
    assert!(out.contains("accuracy"), "{out}");
    let json = fs::read_to_string(dir.join("r.json")).unwrap();
    let v: Vec<&str> = json.split(['{', '}', ',', '\n']).map(str::trim).collect();
    assert!(v.iter().any(|l| l.starts_with("\"n\": 12")), "{json}");
    assert!(v.iter().any(|l| l.starts_with("\"accuracy\": 1")), "{json}");
    assert!(json.contains("\"feature\": \"forcing\""), "{json}");
    ok(&dir, &["recognize", "--data", "data", "--matrix", "m.png"]);
    assert!(fs::read(dir.join("m.png")).unwrap().starts_with(b"\x89PNG"));
    fails(
        &dir,
        &["recognize", "--data", "data", "--matrix", "m.bmp"],
        &["m.bmp"],
    );
    fails(&dir, &["recognize", "--data", "nowhere"], &["nowhere"]);
    fails(&dir, &["recognize", "--lasa"], &["fetch-lasa"]);
    fails(
        &dir,
        &["recognize", "--data", "data", "--feature", "colour"],
        &["colour"],
    );
}

/// `dmp plot`, `dmp figures` and `dmp recognize --matrix` write real pictures.
#[test]
fn pictures() {
    let dir = scratch("pictures");
    discrete_model(&dir);
    ok(&dir, &["rollout", "reach.json", "-o", "r.csv"]);
    ok(
        &dir,
        &["plot", "r.csv", "--demo", "reach.csv", "-o", "r.png"],
    );
    ok(&dir, &["plot", "r.csv", "-o", "r.svg"]);
    let png = fs::read(dir.join("r.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG") && png.len() > 5000);
    assert!(fs::read_to_string(dir.join("r.svg"))
        .unwrap()
        .contains("<svg"));
    fails(
        &dir,
        &["plot", "r.csv", "-o", "r.jpg"],
        &["r.jpg", ".png or .svg"],
    );
    fails(
        &dir,
        &["plot", "missing.csv", "-o", "r.png"],
        &["missing.csv"],
    );
    let out = ok(&dir, &["figures", "--out", "figs", "--only", "1,5"]);
    assert!(
        out.contains("Fig. 1") && out.contains("pass") && !out.contains("FAIL"),
        "{out}"
    );
    for f in [
        "fig01_discrete.png",
        "fig01_discrete.svg",
        "fig05_letter.png",
    ] {
        assert!(
            fs::metadata(dir.join("figs").join(f)).unwrap().len() > 5000,
            "{f}"
        );
    }
}

/// `dmp learn --clean` drops exact duplicate rows of recorded data and says which.
#[test]
fn learn_clean_drops_duplicates() {
    let dir = scratch("clean");
    let mut s = String::from("t,x\n");
    for k in 0..=1000 {
        let t = k as f64 * 0.001;
        let row = format!("{t},{}\n", min_jerk_dip(t));
        s.push_str(&row);
        if k == 300 {
            s.push_str(&row); // recorded twice
        }
    }
    fs::write(dir.join("rec.csv"), s).unwrap();
    fails(
        &dir,
        &["learn", "rec.csv", "-o", "m.json"],
        &["rec.csv", "row 303", "not after"],
    );
    let out = ok(&dir, &["learn", "rec.csv", "-o", "m.json", "--clean"]);
    assert!(out.contains("dropped row 303 (exact duplicates)"), "{out}");
    fails(
        &dir,
        &["rollout", "m.json", "-o", "x.csv", "--tau", "-inf"],
        &["--tau", "finite number > 0"],
    );
}

/// Fit quality from the command line: the regression, ridge, overlap, `--paper` and
/// `--no-rest-kernel` flags, the per-signal reproduction errors in the summary, the warning
/// on a bad fit (and none on a good one), and a rollout from a given start velocity.
#[test]
fn fit_quality_flags() {
    let dir = scratch("fit-quality");
    let demo = write_discrete_demo(&dir);
    let demo = demo.to_str().unwrap();
    let learn = |out: &str, extra: &[&str]| {
        let mut args = vec!["learn", demo, "-o", out];
        args.extend_from_slice(extra);
        run(&dir, &args)
    };
    // the defaults reproduce the demo closely: the three errors, no warning
    let good = learn("good.json", &[]);
    assert!(good.status.success(), "{}", stderr(&good));
    let summary = stdout(&good);
    for w in ["position", "velocity", "acceleration", "RMSE / range"] {
        assert!(summary.contains(w), "summary lacks {w:?}: {summary}");
    }
    assert!(
        stderr(&good).is_empty(),
        "unexpected stderr: {}",
        stderr(&good)
    );
    let model = fs::read_to_string(dir.join("good.json")).unwrap();
    assert!(model.contains("\"rest_kernel\": true"), "{model}");
    // five kernels fitted the paper's way cannot follow the dip: exit 0, one warning
    // naming the DOF and a concrete remedy
    let bad = learn("bad.json", &["--paper", "--basis", "5"]);
    assert_eq!(bad.status.code(), Some(0), "{}", stderr(&bad));
    let err = stderr(&bad);
    assert_eq!(err.trim_end().lines().count(), 1, "{err:?}");
    assert!(
        err.starts_with("warning: ") && err.contains("'x'"),
        "{err:?}"
    );
    assert!(
        err.contains("--regression least-squares") && err.contains("--basis"),
        "{err:?}"
    );
    // the explicit flags are honoured
    for extra in [
        &["--regression", "lwr", "--overlap", "0.3"][..],
        &["--regression", "least-squares", "--ridge", "1e-6"],
        &["--no-rest-kernel", "--alpha-x", "4", "--integrator", "rk4"],
    ] {
        let o = learn("flags.json", extra);
        assert!(o.status.success(), "{extra:?}: {}", stderr(&o));
        let m = fs::read_to_string(dir.join("flags.json")).unwrap();
        let rest = m.contains("\"rest_kernel\": true");
        assert_eq!(rest, !extra.contains(&"--no-rest-kernel"), "{extra:?}: {m}");
    }
    fails(
        &dir,
        &[
            "learn",
            demo,
            "-o",
            "x.json",
            "--regression",
            "lwr",
            "--ridge",
            "1e-3",
        ],
        &["--ridge"],
    );
    fails(
        &dir,
        &["learn", demo, "-o", "x.json", "--overlap", "1.5"],
        &["overlap"],
    );
    // a rollout from a given start velocity begins with it
    let out = dir.join("moving.csv");
    let o = run(
        &dir,
        &[
            "rollout",
            "good.json",
            "-o",
            out.to_str().unwrap(),
            "--start-velocity",
            "1.5,-2",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = Csv::read(&out);
    assert_eq!(csv.col("x_d")[0], 1.5);
    assert_eq!(csv.col("y_d")[0], -2.0);
    fails(
        &dir,
        &[
            "rollout",
            "good.json",
            "-o",
            "m.csv",
            "--start-velocity",
            "1",
        ],
        &["start"],
    );
    let _ = fs::remove_dir_all(&dir);
}

/// The rollout honours `--integrator` with coupling terms too, and `--goal-at` switches at
/// its time whatever the model's `dt`.
#[test]
fn coupled_rollouts_honour_integrator_and_dt() {
    let dir = scratch("coupled-flags");
    discrete_model(&dir);
    let obstacle = "0.4,1.5,0.05";
    for i in ["euler", "rk4"] {
        let out = format!("obst-{i}.csv");
        ok(
            &dir,
            &[
                "rollout",
                "reach.json",
                "-o",
                &out,
                "--obstacle",
                obstacle,
                "--integrator",
                i,
            ],
        );
    }
    let (e, r) = (
        Csv::read(&dir.join("obst-euler.csv")),
        Csv::read(&dir.join("obst-rk4.csv")),
    );
    let diff = e
        .col("x")
        .iter()
        .zip(r.col("x"))
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(
        diff > 1e-6,
        "Euler and RK4 rollouts with an obstacle are identical"
    );
    // a model learned at dt = 2 ms: the goal switch at 0.5 s still happens
    let demo = write_discrete_demo(&dir);
    ok(
        &dir,
        &[
            "learn",
            demo.to_str().unwrap(),
            "-o",
            "coarse.json",
            "--dt",
            "0.002",
        ],
    );
    ok(
        &dir,
        &[
            "rollout",
            "coarse.json",
            "-o",
            "coarse.csv",
            "--goal-at",
            "0.5:2,2",
            "--duration",
            "3",
        ],
    );
    let c = Csv::read(&dir.join("coarse.csv"));
    assert!(
        (c.col("x").last().unwrap() - 2.0).abs() < 1e-3,
        "{:?}",
        c.col("x").last()
    );
    let _ = fs::remove_dir_all(&dir);
}

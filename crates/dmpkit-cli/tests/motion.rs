//! `dmp rollout --max-velocity/--max-acceleration/--goal-velocity` and `dmp sequence`.
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_dmp");

/// A scratch folder of its own per test, where `dmp` runs.
struct Dir(PathBuf);

impl Dir {
    fn new(name: &str) -> Dir {
        let p = std::env::temp_dir().join(format!("dmp-motion-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&p);
        fs::create_dir_all(&p).unwrap();
        Dir(p)
    }
}

/// Runs `dmp` in `dir`.
fn run(dir: &Path, args: &[&str]) -> Output {
    let mut c = Command::new(BIN);
    c.current_dir(dir).args(args);
    c.output().unwrap()
}

fn ok(dir: &Path, args: &[&str]) {
    let o = run(dir, args);
    let why = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "dmp {args:?}: {why}");
}

/// One line on stderr containing `needle`, exit status 1 or 2, no panic.
fn fails(dir: &Path, args: &[&str], needle: &str) {
    let o = run(dir, args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        matches!(o.status.code(), Some(1 | 2)),
        "dmp {args:?}: {:?}",
        o.status
    );
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains(needle) && !err.contains("panicked"),
        "dmp {args:?}: {err}"
    );
}

/// A 2-D minimum-jerk reach demonstration from `a` to `b`, 1 s at 500 Hz.
fn write_demo(dir: &Path, name: &str, a: [f64; 2], b: [f64; 2]) {
    let mut s = String::from("t,x,y\n");
    for k in 0..=500 {
        let t = k as f64 / 500.0;
        let m = dmpkit::demos::min_jerk(t);
        s += &format!(
            "{t},{},{}\n",
            a[0] + m * (b[0] - a[0]),
            a[1] + m * (b[1] - a[1])
        );
    }
    fs::write(dir.join(name), s).unwrap();
}

/// Columns of a rollout CSV: (t, rows of values after t).
fn read(dir: &Path, name: &str) -> Vec<Vec<f64>> {
    let text = fs::read_to_string(dir.join(name)).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect()
}

fn learn(dir: &Path) {
    write_demo(dir, "a.csv", [0.0, 0.0], [0.5, 0.4]);
    write_demo(dir, "b.csv", [0.5, 0.4], [0.9, 0.5]);
    write_demo(dir, "c.csv", [0.9, 0.5], [1.2, 0.1]);
    for n in ["a", "b", "c"] {
        ok(
            dir,
            &["learn", &format!("{n}.csv"), "-o", &format!("{n}.json")],
        );
    }
}

#[test]
fn limits_goal_velocity_and_sequence() {
    let dir = Dir::new("ok").0;
    learn(&dir);
    ok(
        &dir,
        &[
            "rollout",
            "a.json",
            "-o",
            "lim.csv",
            "--max-velocity",
            "0.3,0.3",
            "--max-acceleration",
            "2,2",
        ],
    );
    let rows = read(&dir, "lim.csv");
    // columns: t, x, y, x_d, y_d, x_dd, y_dd
    let vmax = rows
        .iter()
        .flat_map(|r| [r[3].abs(), r[4].abs()])
        .fold(0.0, f64::max);
    assert!(vmax <= 0.3 * 1.01, "{vmax}");
    let last = rows.last().unwrap();
    assert!((last[1] - 0.5).abs() < 1e-2 && (last[2] - 0.4).abs() < 1e-2);
    assert!(last[0] > 1.5, "slower than the nominal 1 s: {}", last[0]);

    ok(
        &dir,
        &[
            "rollout",
            "a.json",
            "-o",
            "gv.csv",
            "--goal-velocity",
            "0.5,-0.2",
        ],
    );
    let last = read(&dir, "gv.csv").pop().unwrap();
    assert!(
        (last[3] - 0.5).abs() < 2e-2 && (last[4] + 0.2).abs() < 2e-2,
        "{last:?}"
    );

    ok(
        &dir,
        &[
            "sequence",
            "a.json",
            "b.json",
            "c.json",
            "-o",
            "seq.csv",
            "--goal",
            "2:1.3,0.0",
        ],
    );
    let rows = read(&dir, "seq.csv");
    let last = rows.last().unwrap();
    assert!(
        (last[1] - 1.3).abs() < 1e-2 && last[2].abs() < 1e-2,
        "{last:?}"
    );
    // passing the junction at t = 1 s in motion
    let j = rows.iter().find(|r| (r[0] - 1.0).abs() < 1e-9).unwrap();
    assert!(j[3].hypot(j[4]) > 0.1, "{j:?}");
    ok(
        &dir,
        &["sequence", "a.json", "b.json", "-o", "stops.csv", "--stops"],
    );
}

#[test]
fn hostile_motion_flags_are_one_line_errors() {
    let dir = Dir::new("bad").0;
    learn(&dir);
    let r = |extra: &[&str]| {
        let mut v = vec!["rollout", "a.json", "-o", "x.csv"];
        v.extend_from_slice(extra);
        v.into_iter().map(String::from).collect::<Vec<_>>()
    };
    for (args, needle) in [
        (r(&["--max-velocity", "-1,1"]), "max velocity"),
        (r(&["--max-velocity", "0,1"]), "max velocity"),
        (r(&["--max-acceleration", "nan,1"]), "not a finite number"),
        (
            r(&["--max-velocity", "1"]),
            "--max-velocity: expected 2 values",
        ),
        (r(&["--max-velocity", "1e-9,1"]), "too low"),
        (
            r(&["--goal-velocity", "1,2,3"]),
            "--goal-velocity: expected 2 values",
        ),
        (
            r(&["--goal-velocity", "1,2", "--max-velocity", "1,1"]),
            "does not combine",
        ),
        (
            r(&["--max-velocity", "1,1", "--hold", "0.1:0.2"]),
            "do not combine",
        ),
    ] {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        fails(&dir, &a, needle);
    }
    fails(&dir, &["sequence", "-o", "x.csv"], "MODEL.json");
    let mut s = String::from("t,x\n");
    for k in 0..=100 {
        s += &format!("{},{}\n", k as f64 / 100.0, (k as f64 / 100.0).powi(2));
    }
    fs::write(dir.join("one.csv"), s).unwrap();
    ok(&dir, &["learn", "one.csv", "-o", "one.json"]);
    fails(
        &dir,
        &["sequence", "a.json", "one.json", "-o", "x.csv"],
        "share their DOFs",
    );
    fails(
        &dir,
        &["sequence", "a.json", "-o", "x.csv", "--goal", "3:1,1"],
        "--goal 3",
    );
    fails(
        &dir,
        &["sequence", "a.json", "-o", "x.csv", "--goal", "0:1"],
        "--goal 0",
    );
    fails(
        &dir,
        &["sequence", "a.json", "-o", "x.csv", "--goal", "x:1"],
        "segment index",
    );
}

/// A 2-D reach that ends in motion: minimum jerk plus `v t³/3` (final velocity `v`).
fn write_moving_demo(dir: &Path, name: &str, v: [f64; 2]) {
    let mut s = String::from("t,x,y\n");
    for k in 0..=500 {
        let t = k as f64 / 500.0;
        let m = dmpkit::demos::min_jerk(t);
        let c = t * t * t / 3.0;
        s += &format!("{t},{},{}\n", 0.5 * m + v[0] * c, 0.4 * m + v[1] * c);
    }
    fs::write(dir.join(name), s).unwrap();
}

#[test]
fn learned_final_velocity_is_kept_and_overridden() {
    let d = Dir::new("final-velocity");
    let dir = d.0.as_path();
    write_moving_demo(dir, "m.csv", [0.6, -0.3]);
    // default learning is unchanged bit for bit: no goal_velocity field
    ok(dir, &["learn", "m.csv", "-o", "plain.json"]);
    let plain = fs::read_to_string(dir.join("plain.json")).unwrap();
    assert!(!plain.contains("goal_velocity"));
    let o = run(
        dir,
        &["learn", "m.csv", "-o", "fv.json", "--final-velocity"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("final velocity ġ = [0.5999"), "{out}");
    let text = fs::read_to_string(dir.join("fv.json")).unwrap();
    assert!(text.contains("\"goal_velocity\""));
    // the stored ġ by default: the last velocity within 2 % of it (the backward
    // difference of the demonstration and the fit's error)
    ok(dir, &["rollout", "fv.json", "-o", "r.csv"]);
    let rows = read(dir, "r.csv");
    let end = rows.last().unwrap();
    assert!(
        (end[3] - 0.6).abs() < 0.02 && (end[4] + 0.3).abs() < 0.02,
        "{end:?}"
    );
    assert!(
        (end[1] - 0.7).abs() < 0.01 && (end[2] - 0.3).abs() < 0.01,
        "{end:?}"
    );
    // --goal-velocity overrides it; zeros stop at rest, also under limits
    ok(
        dir,
        &[
            "rollout",
            "fv.json",
            "-o",
            "r0.csv",
            "--goal-velocity",
            "0,0",
            "--duration",
            "1.5",
        ],
    );
    let end = read(dir, "r0.csv").last().unwrap().clone();
    assert!(end[3].abs() < 0.01 && end[4].abs() < 0.01, "{end:?}");
    ok(
        dir,
        &[
            "rollout",
            "fv.json",
            "-o",
            "r1.csv",
            "--goal-velocity",
            "1,0",
        ],
    );
    let end = read(dir, "r1.csv").last().unwrap().clone();
    assert!(
        (end[3] - 1.0).abs() < 0.03 && end[4].abs() < 0.03,
        "{end:?}"
    );
    ok(
        dir,
        &[
            "rollout",
            "fv.json",
            "-o",
            "rl.csv",
            "--goal-velocity",
            "0,0",
            "--max-velocity",
            "0.5,0.5",
        ],
    );
    let peak = read(dir, "rl.csv")
        .iter()
        .map(|r| r[3].abs().max(r[4].abs()))
        .fold(0.0, f64::max);
    assert!(peak <= 0.5 * 1.01, "{peak}");
    fails(
        dir,
        &[
            "rollout",
            "fv.json",
            "-o",
            "x.csv",
            "--max-velocity",
            "0.5,0.5",
        ],
        "--goal-velocity 0",
    );
    fails(
        dir,
        &["rollout", "fv.json", "-o", "x.csv", "--obstacle", "0.3,0.2"],
        "final velocity",
    );
    fails(
        dir,
        &[
            "learn",
            "m.csv",
            "-o",
            "x.json",
            "--final-velocity",
            "--kind",
            "rhythmic",
        ],
        "--final-velocity",
    );
    fails(
        dir,
        &[
            "learn",
            "m.csv",
            "-o",
            "x.json",
            "--final-velocity",
            "--trim",
        ],
        "trim",
    );
}

/// `--max-velocity/--max-acceleration` with `--obstacle`: the limits hold on the avoiding
/// path (the Rust tests' tolerances: 1 % on velocity); the combinations that the plan or
/// the moving goal cannot take are errors naming why.
#[test]
fn limits_with_an_obstacle_and_refused_combinations() {
    let d = Dir::new("limits-obstacle");
    let dir = d.0.as_path();
    write_demo(dir, "a.csv", [0.0, 0.0], [1.0, 0.8]);
    ok(dir, &["learn", "a.csv", "-o", "a.json"]);
    ok(
        dir,
        &[
            "rollout",
            "a.json",
            "-o",
            "free.csv",
            "--obstacle",
            "0.5,0.45",
        ],
    );
    ok(
        dir,
        &[
            "rollout",
            "a.json",
            "-o",
            "lim.csv",
            "--obstacle",
            "0.5,0.45",
            "--max-velocity",
            "0.8,0.8",
            "--max-acceleration",
            "6,6",
        ],
    );
    let (free, lim) = (read(dir, "free.csv"), read(dir, "lim.csv"));
    let peak = |rows: &[Vec<f64>], c: usize| rows.iter().map(|r| r[c].abs()).fold(0.0, f64::max);
    for c in [3, 4] {
        assert!(peak(&lim, c) <= 0.8 * 1.01, "|ẏ| {}", peak(&lim, c));
        assert!(peak(&free, c) > 0.8, "the limit binds");
    }
    // later, and it avoids the obstacle as the unlimited rollout does: the same end
    assert!(lim.len() > free.len());
    let (a, b) = (lim.last().unwrap(), free.last().unwrap());
    assert!(
        (a[1] - b[1]).abs() < 0.01 && (a[2] - b[2]).abs() < 0.01,
        "{a:?} {b:?}"
    );
    let r = |extra: &[&str]| -> Vec<String> {
        ["rollout", "a.json", "-o", "x.csv"]
            .iter()
            .chain(extra)
            .map(|s| s.to_string())
            .collect()
    };
    for (args, needle) in [
        (
            r(&["--goal-velocity", "0.5,0", "--obstacle", "0.5,0.45"]),
            "drift-free",
        ),
        (
            r(&["--max-velocity", "1,1", "--goal-at", "0.5:1,1"]),
            "goal switch",
        ),
        (
            r(&["--max-velocity", "1,1", "--hold", "0.1:0.2"]),
            "held robot",
        ),
    ] {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        fails(dir, &a, needle);
    }
}

//! `dmp learn --kind cartesian|cartesian-rhythmic` and `dmp rollout` of pose models
//! (docs/MODEL.md §14): round trips, column order and sign flips in the CSV, new start and
//! goal poses in either hemisphere, and every bad input as one clean error line.

use std::f64::consts::PI;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use dmpkit::Quaternion;

const BIN: &str = env!("CARGO_BIN_EXE_dmp");

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dmp-pose-{}-{name}", std::process::id()));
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

fn ok(dir: &Path, args: &[&str]) -> String {
    let o = run(dir, args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "dmp {args:?} failed: {err}");
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Status 1 or 2, exactly one `error:` line containing every `want`, no panic.
fn fails(dir: &Path, args: &[&str], want: &[&str]) {
    let o = run(dir, args);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(
        matches!(o.status.code(), Some(1) | Some(2)),
        "dmp {args:?}: {:?} {err}",
        o.status.code()
    );
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err:?}");
    for w in want {
        assert!(err.contains(w), "dmp {args:?}: {err:?} lacks {w:?}");
    }
}

/// `dmp learn CSV --kind cartesian -o OUT`, which must succeed; its stdout.
fn learn(dir: &Path, csv: &str, out: &str) -> String {
    ok(dir, &["learn", csv, "--kind", "cartesian", "-o", out])
}

/// `dmp learn CSV --kind cartesian`, which must fail with every `want`.
fn learn_fails(dir: &Path, csv: &str, want: &[&str]) {
    fails(
        dir,
        &["learn", csv, "--kind", "cartesian", "-o", "m.json"],
        want,
    )
}

/// The demonstrated orientation at `t` of a 1 s movement.
fn orientation(t: f64) -> Quaternion {
    let s = dmpkit::demos::min_jerk(t);
    let b = (PI * t).sin();
    Quaternion::from_rotation_vector([0.9 * s + 0.25 * b, -0.5 * s + 0.3 * b, 1.3 * s - 0.1 * b])
}

/// A pose CSV: `header` names the columns of each row given by `row(t, flip)`.
fn write_demo(path: &Path, header: &str, row: impl Fn(f64, bool) -> Vec<f64>) {
    let mut s = String::from(header);
    s.push('\n');
    for k in 0..=1000 {
        let t = k as f64 / 1000.0;
        let v = row(t, k % 3 == 1 || (400..450).contains(&k));
        let cells: Vec<String> = std::iter::once(t)
            .chain(v)
            .map(|x| format!("{x:.12}"))
            .collect();
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    fs::write(path, s).unwrap();
}

fn position(t: f64) -> [f64; 3] {
    let s = dmpkit::demos::min_jerk(t);
    [0.3 + 0.4 * s, -0.2 + 0.15 * (PI * t).sin(), 0.5 - 0.3 * s]
}

/// The usual column order, no sign flips.
fn plain(t: f64, _flip: bool) -> Vec<f64> {
    let p = position(t);
    let q = orientation(t).to_array();
    vec![p[0], p[1], p[2], q[0], q[1], q[2], q[3]]
}

/// Rows of a rollout CSV (header dropped).
fn rows(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let data = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    (header, data)
}

fn quat(row: &[f64]) -> Quaternion {
    Quaternion::new(row[4], row[5], row[6], row[7])
}

#[test]
fn learn_and_rollout_round_trip() {
    let dir = scratch("round");
    write_demo(&dir.join("pose.csv"), "t,x,y,z,qw,qx,qy,qz", plain);
    let out = learn(&dir, "pose.csv", "m.json");
    assert!(
        out.contains("cartesian pose model") && out.contains("orientation RMSE"),
        "{out}"
    );
    ok(&dir, &["rollout", "m.json", "-o", "r.csv"]);
    let (header, data) = rows(&dir.join("r.csv"));
    let want = "t,x,y,z,qw,qx,qy,qz,x_d,y_d,z_d,x_dd,y_dd,z_dd,wx,wy,wz,wx_d,wy_d,wz_d";
    assert_eq!(header.join(","), want);
    assert_eq!(data.len(), 1001);
    let mut worst: f64 = 0.0;
    for (k, r) in data.iter().enumerate() {
        assert!(((quat(r).norm()) - 1.0).abs() < 1e-12, "row {k}");
        worst = worst.max(quat(r).angle_to(orientation(r[0])));
    }
    // 20 kernels reproduce this movement to ≈ 2·10⁻⁴ rad at worst; 10⁻³ leaves a margin
    assert!(worst < 1e-3, "orientation error {worst}");
}

#[test]
fn column_order_and_sign_flips_do_not_change_the_model() {
    let dir = scratch("order");
    write_demo(&dir.join("a.csv"), "t,x,y,z,qw,qx,qy,qz", plain);
    // quaternion first and permuted, sporadic sign flips
    write_demo(&dir.join("b.csv"), "t,qz,qw,x,qy,y,qx,z", |t, flip| {
        let p = position(t);
        let s = if flip { -1.0 } else { 1.0 };
        let q = orientation(t).to_array().map(|v| s * v);
        vec![q[3], q[0], p[0], q[2], p[1], q[1], p[2]]
    });
    learn(&dir, "a.csv", "a.json");
    learn(&dir, "b.csv", "b.json");
    let (a, b) = (
        fs::read_to_string(dir.join("a.json")).unwrap(),
        fs::read_to_string(dir.join("b.json")).unwrap(),
    );
    assert_eq!(a, b);
}

#[test]
fn new_start_and_goal_in_either_hemisphere() {
    let dir = scratch("goal");
    write_demo(&dir.join("pose.csv"), "t,x,y,z,qw,qx,qy,qz", plain);
    learn(&dir, "pose.csv", "m.json");
    let goal = Quaternion::from_axis_angle([0.0, 1.0, 1.0], 2.0).unwrap();
    let mut finals = Vec::new();
    for sign in [1.0, -1.0] {
        let g = goal.to_array().map(|v| sign * v);
        let arg = format!("--goal=1,0,0.5,{},{},{},{}", g[0], g[1], g[2], g[3]);
        ok(
            &dir,
            &[
                "rollout",
                "m.json",
                "-o",
                "r.csv",
                &arg,
                "--start=0,0,0,1,0,0,0",
                "--tau",
                "2",
                "--duration",
                "8",
            ],
        );
        let (_, data) = rows(&dir.join("r.csv"));
        let last = data.last().unwrap();
        assert!(quat(&data[0]).angle_to(Quaternion::IDENTITY) < 1e-12);
        // 4 τ after the forcing term is gone the critically damped error is e^{-50}-small
        assert!(
            quat(last).angle_to(goal) < 1e-6,
            "{}",
            quat(last).angle_to(goal)
        );
        assert!((last[1] - 1.0).abs() < 1e-6 && (last[3] - 0.5).abs() < 1e-6);
        finals.push(quat(last));
    }
    // the same orientations whichever sign the goal was given with
    assert!(finals[0].angle_to(finals[1]) < 1e-12);
}

#[test]
fn rhythmic_pose_learns_and_replays() {
    let dir = scratch("rhythmic");
    // three periods of 1/3 s in the 1 s file
    let w = 6.0 * PI;
    write_demo(&dir.join("wipe.csv"), "t,x,y,z,qw,qx,qy,qz", |t, flip| {
        let r = [
            0.3 * (w * t).sin(),
            0.2 * (w * t).cos(),
            0.1 * (2.0 * w * t).sin(),
        ];
        let s = if flip { -1.0 } else { 1.0 };
        let q = Quaternion::from_rotation_vector(r)
            .to_array()
            .map(|v| s * v);
        vec![
            0.5 + 0.1 * (w * t).cos(),
            0.1 * (w * t).sin(),
            0.2,
            q[0],
            q[1],
            q[2],
            q[3],
        ]
    });
    let out = ok(
        &dir,
        &[
            "learn",
            "wipe.csv",
            "--kind",
            "cartesian-rhythmic",
            "-o",
            "m.json",
        ],
    );
    assert!(out.contains("period = 0.333"), "{out}");
    ok(
        &dir,
        &["rollout", "m.json", "-o", "r.csv", "--duration", "3"],
    );
    let (_, data) = rows(&dir.join("r.csv"));
    // periodic: a period later the same orientation (interpolated by slerp between the
    // 1 ms samples; the printed period has 6 decimals, ≈ 10⁻⁵ rad at this speed)
    let period: f64 = out.split("period = ").nth(1).unwrap()[..8].parse().unwrap();
    let worst = (1000..2000)
        .map(|k| {
            let later = (data[k][0] + period) / 0.001;
            let j = later.floor() as usize;
            let q = quat(&data[j]).slerp(quat(&data[j + 1]), later - j as f64);
            quat(&data[k]).angle_to(q)
        })
        .fold(0.0, f64::max);
    assert!(worst < 1e-4, "{worst}");
}

#[test]
fn bad_pose_input_is_one_clean_error() {
    let dir = scratch("bad");
    write_demo(&dir.join("pose.csv"), "t,x,y,z,qw,qx,qy,qz", plain);
    write_demo(&dir.join("noqy.csv"), "t,x,y,z,qw,qx,q_y,qz", plain);
    write_demo(
        &dir.join("four.csv"),
        "t,x,y,z,qw,qx,qy,qz,extra",
        |t, f| {
            let mut v = plain(t, f);
            v.push(1.0);
            v
        },
    );
    let bad_row = |v: f64| {
        move |t: f64, f: bool| {
            let mut r = plain(t, f);
            if (t - 0.1).abs() < 1e-9 {
                r[3..7].iter_mut().for_each(|x| *x *= v);
            }
            r
        }
    };
    write_demo(&dir.join("zero.csv"), "t,x,y,z,qw,qx,qy,qz", bad_row(0.0));
    write_demo(&dir.join("half.csv"), "t,x,y,z,qw,qx,qy,qz", bad_row(0.5));
    // a rounding-level deviation is normalised
    write_demo(&dir.join("near.csv"), "t,x,y,z,qw,qx,qy,qz", bad_row(1.001));
    // velocity columns of every DOF (as the reader takes them) are not used for a pose
    let header = "t,x,y,z,qw,qx,qy,qz,x_d,y_d,z_d,qw_d,qx_d,qy_d,qz_d";
    write_demo(&dir.join("deriv.csv"), header, |t, f| {
        let mut v = plain(t, f);
        v.extend([0.0; 7]);
        v
    });
    learn_fails(&dir, "deriv.csv", &["derivative columns"]);
    learn_fails(&dir, "noqy.csv", &["noqy.csv", "no column 'qy'"]);
    learn_fails(&dir, "four.csv", &["three position columns", "extra"]);
    learn_fails(
        &dir,
        "zero.csv",
        &["zero.csv", "sample 101", "qw, qx, qy, qz", "norm 0"],
    );
    learn_fails(&dir, "half.csv", &["sample 101", "not a unit quaternion"]);
    learn(&dir, "near.csv", "m.json");
    learn(&dir, "pose.csv", "m.json");
    for (flag, want) in [
        ("--goal=1,2,3", "expected 7"),
        ("--goal=1,2,3,0,0,0,0", "norm 0"),
        ("--start=1,2,3,1,0,0,0,5", "expected 7"),
        ("--amplitude=2", "amplitude"),
        ("--start-velocity=1,2,3", "does not apply"),
        ("--max-velocity=1,1,1", "takes 6 values"),
        ("--max-acceleration=1,1,1,1,1,-1", "must be finite and > 0"),
        ("--goal-velocity=1,1,1", "not to Cartesian pose models"),
        ("--obstacle=1,2", "x,y,z"),
        ("--goal-at=0.5:1,2,3", "--goal-at 0.5"),
    ] {
        fails(&dir, &["rollout", "m.json", "-o", "r.csv", flag], &[want]);
    }
    fails(
        &dir,
        &[
            "learn",
            "pose.csv",
            "--kind",
            "cartesian",
            "--canonical",
            "hopf",
            "-o",
            "m.json",
        ],
        &["canonical"],
    );
    fails(
        &dir,
        &[
            "learn",
            "pose.csv",
            "--kind",
            "cartesian",
            "--trim",
            "-o",
            "m.json",
        ],
        &["--trim"],
    );
    // holding and an obstacle act on the position; the plant's columns are appended
    ok(
        &dir,
        &[
            "rollout",
            "m.json",
            "-o",
            "r.csv",
            "--hold",
            "0.2:0.4",
            "--obstacle=0.5,0,0.4,0.05",
        ],
    );
    let (header, _) = rows(&dir.join("r.csv"));
    assert!(header.iter().any(|h| h == "x_a") && header.iter().any(|h| h == "wz_d"));
}

#[test]
fn pose_rollout_under_linear_and_angular_limits() {
    let dir = scratch("limits");
    write_demo(&dir.join("pose.csv"), "t,x,y,z,qw,qx,qy,qz", plain);
    learn(&dir, "pose.csv", "m.json");
    ok(&dir, &["rollout", "m.json", "-o", "free.csv"]);
    let (header, free) = rows(&dir.join("free.csv"));
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let names = ["x_d", "y_d", "z_d", "wx", "wy", "wz"];
    let peak = |data: &[Vec<f64>], c: usize| data.iter().map(|r| r[c].abs()).fold(0.0, f64::max);
    let limit: Vec<f64> = names.iter().map(|n| 0.5 * peak(&free, col(n))).collect();
    let flag: Vec<String> = limit.iter().map(|v| format!("{v}")).collect();
    let arg = format!("--max-velocity={}", flag.join(","));
    ok(&dir, &["rollout", "m.json", "-o", "lim.csv", &arg]);
    let (h2, lim) = rows(&dir.join("lim.csv"));
    assert_eq!(h2, header);
    for (n, l) in names.iter().zip(&limit) {
        // 1 % overshoot tolerance, as for the library's limits (crates/dmpkit/tests/limits.rs)
        let p = peak(&lim, col(n));
        assert!(p <= 1.01 * l, "{n}: peak {p} above the limit {l}");
    }
    // slower, and it ends where the unlimited movement ends
    assert!(lim.len() as f64 > 1.2 * free.len() as f64);
    let (a, b) = (lim.last().unwrap(), free.last().unwrap());
    assert!(quat(a).angle_to(quat(b)) < 1e-3 && (a[1] - b[1]).abs() < 1e-3);
    fails(
        &dir,
        &["rollout", "m.json", "-o", "r.csv", &arg, "--hold=0.2:0.4"],
        &["do not combine with --goal-at or --hold"],
    );
}

//! The JSON API without a browser: every endpoint through the router in-process, bad and
//! oversized input, and concurrent clients of a real server on an ephemeral port.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};

use axum::body::Body;
use axum::http::Request;
use dmpkit::model::PoseModel;
use dmpkit::{
    CartesianDmp, DiscreteDmp, LearnOptions, Model, Quaternion, RhythmicCartesianDmp, Trajectory,
};
use dmpkit_serve::{router, Limits};
use serde_json::{json, Value};
use tower::ServiceExt;

async fn call(method: &str, path: &str, body: impl Into<Body>) -> (u16, String) {
    call_with(Limits::default(), method, path, body).await
}

async fn call_with(
    limits: Limits,
    method: &str,
    path: &str,
    body: impl Into<Body>,
) -> (u16, String) {
    let req = Request::builder()
        .method(method)
        .uri(path)
        .header("content-type", "application/json")
        .body(body.into())
        .unwrap();
    let res = router(limits).oneshot(req).await.unwrap();
    let status = res.status().as_u16();
    let bytes = axum::body::to_bytes(res.into_body(), usize::MAX)
        .await
        .unwrap();
    (status, String::from_utf8(bytes.to_vec()).unwrap())
}

async fn post(path: &str, body: &Value) -> (u16, Value) {
    let (s, text) = call("POST", path, body.to_string()).await;
    (
        s,
        serde_json::from_str(&text).unwrap_or(Value::String(text)),
    )
}

/// The message of an error answer, checking it is one line.
fn error_of(v: &Value) -> String {
    let m = v["error"]
        .as_str()
        .unwrap_or_else(|| panic!("no error in {v}"));
    assert!(!m.contains('\n'), "multi-line message {m:?}");
    m.to_string()
}

/// A drawn 2-D stroke: a curved reach from (0.2, 0.3) to (0.8, 0.6) in 0.8 s, sampled at
/// uneven times like pointer events.
fn stroke() -> Value {
    let mut t = Vec::new();
    let mut y = Vec::new();
    let mut tk = 0.0;
    let mut k = 0;
    while tk < 0.8 {
        let s: f64 = tk / 0.8;
        let m = dmpkit::demos::min_jerk(s);
        t.push(tk);
        y.push(vec![
            0.2 + 0.6 * m,
            0.3 + 0.3 * m + 0.15 * (std::f64::consts::PI * m).sin(),
        ]);
        tk += if k % 3 == 0 { 0.021 } else { 0.013 };
        k += 1;
    }
    t.push(0.8);
    y.push(vec![0.8, 0.6]);
    json!({ "t": t, "y": y, "names": ["x", "y"] })
}

async fn learned_model() -> String {
    let (s, v) = post(
        "/api/learn",
        &json!({ "demo": stroke(), "file": "stroke.csv" }),
    )
    .await;
    assert_eq!(s, 200, "{v}");
    v["model"].as_str().unwrap().to_string()
}

fn last(col: &Value) -> f64 {
    col.as_array().unwrap().last().unwrap().as_f64().unwrap()
}

#[tokio::test]
async fn page_assets_are_served_and_self_contained() {
    let (s, html) = call("GET", "/", Body::empty()).await;
    assert_eq!(s, 200);
    assert!(html.contains("<canvas id=\"path\"") && html.contains("/app.js"));
    for path in ["/app.js", "/style.css", "/index.html"] {
        let (s, text) = call("GET", path, Body::empty()).await;
        assert_eq!(s, 200, "{path}");
        assert!(text.len() > 100, "{path}");
        // nothing fetched from elsewhere at run time
        assert!(
            !text.contains("http://") && !text.contains("https://"),
            "{path} links outside the server"
        );
    }
    let (s, v) = call("GET", "/api/limits", Body::empty()).await;
    assert_eq!(s, 200);
    let v: Value = serde_json::from_str(&v).unwrap();
    assert_eq!(v["max_kernels"], 1000);
}

#[tokio::test]
async fn learn_answers_a_model_the_core_reads_and_its_rollout() {
    let (s, v) = post(
        "/api/learn",
        &json!({ "demo": stroke(), "file": "stroke.csv", "basis": 25, "overlap": 0.4,
                 "regression": "lwr", "rollout": { "goal": [0.9, 0.2] } }),
    )
    .await;
    assert_eq!(s, 200, "{v}");
    let model = Model::from_json(v["model"].as_str().unwrap()).unwrap();
    assert_eq!(model.n_basis(), 25);
    assert_eq!(model.names(), ["x", "y"]);
    assert_eq!(v["kind"], "discrete");
    assert!((v["tau"].as_f64().unwrap() - 0.8).abs() < 1e-9);
    assert!((v["start"][1].as_f64().unwrap() - 0.3).abs() < 1e-12);
    assert!((v["goal"][0].as_f64().unwrap() - 0.8).abs() < 1e-12);
    assert_eq!(
        v["command"],
        "dmp learn stroke.csv -o model.json --basis 25 --regression lwr --overlap 0.4"
    );
    assert!(v["demo_csv"]
        .as_str()
        .unwrap()
        .starts_with("t,x,y\n0,0.2,0.3\n"));
    assert!(v["fit"]["position"][0].as_f64().unwrap() < 0.02);
    // the rollout to the new goal ends there
    let r = &v["rollout"];
    assert!(
        (last(&r["y"][0]) - 0.9).abs() < 1e-3,
        "{}",
        last(&r["y"][0])
    );
    assert!((last(&r["y"][1]) - 0.2).abs() < 1e-3);
    assert_eq!(r["samples"], 801);
    assert_eq!(r["t"].as_array().unwrap().len(), 801);
    // kernels and the forcing term come along for the plots
    let f = &r["forcing"];
    assert_eq!(
        f["psi"].as_array().unwrap().len(),
        26,
        "25 kernels + the rest kernel"
    );
    assert_eq!(f["f"].as_array().unwrap().len(), 2);
    assert_eq!(
        f["t"].as_array().unwrap().len(),
        f["f"][0].as_array().unwrap().len()
    );
    // rhythmic from CSV text
    let mut csv = String::from("t,a,b\n");
    for k in 0..=3000 {
        let t = k as f64 * 0.001;
        let w = 2.0 * std::f64::consts::PI * t;
        csv += &format!("{t},{},{}\n", w.sin(), (w).cos() + 0.3 * (2.0 * w).sin());
    }
    let (s, v) = post(
        "/api/learn",
        &json!({ "csv": csv, "file": "loop.csv", "kind": "rhythmic", "rollout": {} }),
    )
    .await;
    assert_eq!(s, 200, "{v}");
    assert!((v["period"].as_f64().unwrap() - 1.0).abs() < 1e-4);
    assert_eq!(v["names"], json!(["a", "b"]));
    assert!(v["command"].as_str().unwrap().contains("--kind rhythmic"));
    assert!((v["rollout"]["duration"].as_f64().unwrap() - 2.0).abs() < 1e-3);
}

#[tokio::test]
async fn rollout_follows_start_goal_tau_and_obstacles() {
    let model = learned_model().await;
    let (s, plain) = post("/api/rollout", &json!({ "model": model })).await;
    assert_eq!(s, 200, "{plain}");
    assert_eq!(plain["command"], "dmp rollout model.json -o rollout.csv");
    let (s, v) = post(
        "/api/rollout",
        &json!({ "model": model, "start": [0.1, 0.1], "goal": [0.5, 0.9], "tau": 1.6 }),
    )
    .await;
    assert_eq!(s, 200, "{v}");
    assert_eq!(v["y"][0][0], 0.1);
    assert!((last(&v["y"][0]) - 0.5).abs() < 1e-3);
    assert!((last(&v["y"][1]) - 0.9).abs() < 1e-3);
    assert!((last(&v["t"]) - 1.6).abs() < 1e-9);
    assert_eq!(
        v["command"],
        "dmp rollout model.json -o rollout.csv --start 0.1,0.1 --goal 0.5,0.9 --tau 1.6"
    );
    // an obstacle on the path pushes it away and the goal is still reached
    let k = 400;
    let (ox, oy) = (
        plain["y"][0][k].as_f64().unwrap(),
        plain["y"][1][k].as_f64().unwrap(),
    );
    let (s, v) = post(
        "/api/rollout",
        &json!({ "model": model, "obstacle": [[ox + 0.01, oy - 0.01, 0.03]], "duration": 1.5 }),
    )
    .await;
    assert_eq!(s, 200, "{v}");
    let n = v["t"].as_array().unwrap().len();
    let dist = (0..n)
        .map(|k| {
            let x = v["y"][0][k].as_f64().unwrap();
            let y = v["y"][1][k].as_f64().unwrap();
            ((x - ox - 0.01).powi(2) + (y - oy + 0.01).powi(2)).sqrt()
        })
        .fold(f64::INFINITY, f64::min);
    assert!(dist > 0.02, "closest approach {dist}");
    assert!((last(&v["y"][0]) - 0.8).abs() < 2e-3);
    assert!(v["command"].as_str().unwrap().contains(&format!(
        "--obstacle {},{},0.03",
        ox + 0.01,
        oy - 0.01
    )));
    // a model object instead of its text
    let obj: Value = serde_json::from_str(&model).unwrap();
    let (s, v2) = post("/api/rollout", &json!({ "model": obj })).await;
    assert_eq!(s, 200);
    assert_eq!(v2["y"], plain["y"]);
}

#[tokio::test]
async fn rollout_csv_is_the_core_rollout_as_csv() {
    let model_text = learned_model().await;
    let (s, csv) = call(
        "POST",
        "/api/rollout/csv",
        json!({ "model": model_text, "goal": [0.7, 0.7] }).to_string(),
    )
    .await;
    assert_eq!(s, 200, "{csv}");
    let model = Model::from_json(&model_text).unwrap();
    let o = dmpkit::RolloutOptions {
        goal: Some(vec![0.7, 0.7]),
        ..Default::default()
    };
    let tr = model.rollout_with(&o, &mut [], |_, _| {}).unwrap();
    assert_eq!(csv, dmpkit::io::to_csv(&tr));
    assert!(csv.starts_with("t,x,y,x_d,y_d,x_dd,y_dd\n"));
}

/// A run played as the page plays it, put together from its frames.
struct Played {
    t: Vec<f64>,
    /// Per column of the answer's `y`.
    y: Vec<Vec<f64>>,
    /// The held point mass per DOF.
    actual: Vec<Vec<f64>>,
    goal_at: Vec<Value>,
    hold: Option<[f64; 2]>,
}

/// Plays `model` for `duration` s in frames `step` s apart: at frame `events[0]` the goal
/// switches to `goal`, from frame `events[1]` to `events[2]` the moving point is held, at
/// the time of the last sample received, as the page sets them.
async fn play(model: &str, duration: f64, step: f64, events: [usize; 3], goal: Value) -> Played {
    let mut p = Played {
        t: Vec::new(),
        y: Vec::new(),
        actual: Vec::new(),
        goal_at: Vec::new(),
        hold: None,
    };
    let mut until = 0.0;
    let mut frames = 0;
    loop {
        until += step;
        let last_t = p.t.last().copied().unwrap_or(0.0);
        let mut from = p.t.len();
        if frames == events[0] {
            p.goal_at.push(json!({ "t": last_t, "goal": goal }));
        }
        if frames == events[1] {
            p.hold = Some([last_t, 1e9]);
            from = 0;
        }
        if frames == events[2] {
            p.hold = p.hold.map(|[h0, _]| [h0, last_t]);
        }
        let mut req = json!({ "model": model, "duration": duration, "goal_at": p.goal_at,
                              "from": from, "until": until });
        if let Some(h) = p.hold {
            req["hold"] = json!(h);
        }
        let (s, v) = post("/api/animate", &req).await;
        assert_eq!(s, 200, "{v}");
        assert_eq!(v["from"], from);
        p.t.truncate(from);
        p.t.extend(nums(&v["t"]));
        let put = |cols: &mut Vec<Vec<f64>>, new: &Value| {
            let new = new.as_array().unwrap();
            cols.resize(new.len(), Vec::new());
            for (c, n) in cols.iter_mut().zip(new) {
                c.truncate(from);
                c.extend(nums(n));
            }
        };
        put(&mut p.y, &v["y"]);
        if p.hold.is_some() {
            put(&mut p.actual, &v["actual"]);
        }
        frames += 1;
        if v["done"] == true {
            break;
        }
        assert!(frames < 200);
    }
    p
}

/// The numbers of a JSON column.
fn nums(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Frames of a run with a goal switch and a hold, requested as the page does, put together
/// equal the rollout of the final request: playing is deterministic and reproducible. A
/// goal switch changes only what follows it; a hold brings in the held robot (a point mass
/// following the DMP from the start, eqs. 3.8–3.11), so the page asks for the run from
/// sample 0 again when one begins.
#[tokio::test]
async fn animation_frames_make_up_the_final_rollout() {
    let model = learned_model().await;
    let duration = 2.5;
    let Played {
        t,
        y,
        actual,
        goal_at,
        hold,
    } = play(&model, duration, 0.037, [5, 8, 14], json!([0.6, 0.8])).await;
    let (s, full) = post(
        "/api/rollout",
        &json!({ "model": model, "duration": duration, "goal_at": goal_at, "hold": hold.unwrap() }),
    )
    .await;
    assert_eq!(s, 200);
    assert_eq!(t, nums(&full["t"]));
    for j in 0..2 {
        let want = nums(&full["y"][j]);
        let first = y[j].iter().zip(&want).position(|(a, b)| a != b);
        assert_eq!(first, None, "DOF {j}: frames differ from sample {first:?}");
        assert_eq!(y[j].len(), want.len());
        assert_eq!(actual[j], nums(&full["actual"][j]));
    }
    // the switch took the movement to the new goal; the held robot lagged behind the DMP
    assert!(
        (y[0].last().unwrap() - 0.6).abs() < 5e-3,
        "{}",
        y[0].last().unwrap()
    );
    assert!(
        (y[1].last().unwrap() - 0.8).abs() < 5e-3,
        "{}",
        y[1].last().unwrap()
    );
    let (h0, h1) = (hold.unwrap()[0], hold.unwrap()[1]);
    let k0 = t.iter().position(|&x| x >= h0).unwrap();
    let k1 = t.iter().position(|&x| x >= h1).unwrap();
    assert_eq!(
        actual[0][k0 + 1],
        actual[0][k1 - 1],
        "the robot stays where it was held"
    );
    let cmd = full["command"].as_str().unwrap();
    assert!(
        cmd.contains("--goal-at ") && cmd.contains("--hold ") && cmd.contains("--duration 2.5")
    );
}

/// A pose demonstration: a reach with a bump and a turn, 1 s at 1 kHz (columns x, y, z,
/// qw, qx, qy, qz).
fn pose_demo() -> Trajectory {
    let mut tr = Trajectory::from_fn(7, 0.001, 1.0, |t, y| {
        let s = dmpkit::demos::min_jerk(t);
        let b = (std::f64::consts::PI * t).sin();
        y[0] = 0.3 + 0.4 * s;
        y[1] = -0.2 + 0.1 * s + 0.15 * b;
        y[2] = 0.5 - 0.3 * s;
        let q = Quaternion::from_rotation_vector([0.9 * s + 0.25 * b, -0.5 * s, 1.3 * s]);
        y[3..7].copy_from_slice(&q.to_array());
    })
    .unwrap();
    tr.names = ["x", "y", "z", "qw", "qx", "qy", "qz"]
        .map(String::from)
        .to_vec();
    tr
}

fn pose_model() -> String {
    let dmp = CartesianDmp::learn(&[pose_demo()], &LearnOptions::with_basis(30)).unwrap();
    PoseModel::Discrete(dmp).to_json()
}

/// Column `name` of a rollout answer.
fn column<'a>(v: &'a Value, name: &str) -> &'a Value {
    let names = v["names"].as_array().unwrap();
    let j = names.iter().position(|n| n == name).unwrap();
    &v["y"][j]
}

#[tokio::test]
async fn a_pose_model_rolls_out_to_its_new_goal_pose() {
    let model = pose_model();
    let turn = Quaternion::from_rotation_vector([0.3, -1.1, 0.4]);
    let goal = [0.5, 0.1, 0.2, turn.w, turn.x, turn.y, turn.z];
    let start = [0.2, -0.1, 0.4, 1.0, 0.0, 0.0, 0.0];
    let (s, v) = post(
        "/api/rollout",
        &json!({ "model": model, "model_file": "pose.json", "start": start, "goal": goal,
                 "tau": 1.5, "dt": 0.002 }),
    )
    .await;
    assert_eq!(s, 200, "{v}");
    assert_eq!(v["kind"], "cartesian pose");
    // the columns `dmp rollout` writes, by name
    let names: Vec<&str> = v["names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "x", "y", "z", "qw", "qx", "qy", "qz", "x_d", "y_d", "z_d", "x_dd", "y_dd", "z_dd",
            "wx", "wy", "wz", "wx_d", "wy_d", "wz_d"
        ]
    );
    assert_eq!(v["y"].as_array().unwrap().len(), names.len());
    assert_eq!(v["samples"], 751);
    assert!((last(&v["t"]) - 1.5).abs() < 1e-9);
    assert_eq!(v["start"], json!(start));
    assert_eq!(v["goal"], json!(goal));
    assert_eq!(v["tau"], 1.5);
    let c = v["command"].as_str().unwrap();
    assert!(
        c.starts_with("dmp rollout pose.json -o rollout.csv --start 0.2,-0.1,0.4,1,0,0,0 --goal"),
        "{c}"
    );
    // it starts at the start and ends at the goal pose
    for (j, n) in ["x", "y", "z"].iter().enumerate() {
        assert_eq!(column(&v, n)[0].as_f64().unwrap(), start[j], "{n}");
        let end = last(column(&v, n));
        assert!((end - goal[j]).abs() < 1e-3, "{n}: {end} vs {}", goal[j]);
    }
    let q = |k: usize| {
        let c = |n: &str| column(&v, n)[k].as_f64().unwrap();
        Quaternion::new(c("qw"), c("qx"), c("qy"), c("qz"))
    };
    let p = names.len();
    let samples = v["samples"].as_u64().unwrap() as usize;
    let end = q(samples - 1);
    assert!(end.angle_to(turn) < 1e-3, "{} rad", end.angle_to(turn));
    // unit quaternions at every sample
    let worst = (0..samples)
        .map(|k| (q(k).norm() - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "norm error {worst} ({p} columns)");
    // the CSV download has the same columns and numbers
    let (s, csv) = call(
        "POST",
        "/api/rollout/csv",
        json!({ "model": model, "goal": goal }).to_string(),
    )
    .await;
    assert_eq!(s, 200, "{csv}");
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap(), format!("t,{}", names.join(",")));
    assert_eq!(lines.count(), 1001);
    // a rhythmic pose model takes one amplitude and rolls out two periods by default
    let (s, v) = post(
        "/api/rollout",
        &json!({ "model": wipe_model(), "amplitude": [0.5] }),
    )
    .await;
    assert_eq!(s, 200, "{v}");
    assert_eq!(v["kind"], "cartesian pose (rhythmic)");
    assert!((last(&v["t"]) - 2.0).abs() < 1e-2, "{}", last(&v["t"]));
    // and animation frames of a pose model
    let (s, f) = post(
        "/api/animate",
        &json!({ "model": model, "from": 0, "until": 0.5 }),
    )
    .await;
    assert_eq!(s, 200, "{f}");
    assert_eq!(f["done"], false);
    assert_eq!(f["samples"], 501);
}

#[tokio::test]
async fn options_that_do_not_apply_to_a_pose_model_are_refused_by_name() {
    let model = pose_model();
    let cases = [
        (
            json!({ "obstacle": [[0.5, 0.0]] }),
            "--obstacle: expected x,y,z",
        ),
        (
            json!({ "obstacle": [[0.5, 0.0, 0.3, -0.1]] }),
            "--obstacle: radius -0.1",
        ),
        (
            json!({ "hold": [0.4, 0.2] }),
            "invalid value '0.4:0.2' for '--hold",
        ),
        (
            json!({ "goal_at": [{ "t": 0.3, "goal": [0.5, 0.1, 0.2] }] }),
            "--goal-at 0.3: ",
        ),
        (
            json!({ "goal_at": [{ "t": 0.3, "goal": [0.5, 0.1, 0.2, 0, 0, 0, 0] }] }),
            "--goal-at 0.3: ",
        ),
        (
            json!({ "goal_filter": -1 }),
            "invalid value '-1' for '--goal-filter",
        ),
        (json!({ "start_velocity": [0, 0, 0] }), "--start-velocity"),
        (json!({ "amplitude": [1, 2] }), "--amplitude"),
        (json!({ "goal": [0.5, 0.1, 0.2] }), "--goal"),
        (json!({ "start": [0.5, 0.1, 0.2, 0, 0, 0, 0] }), "--start"),
    ];
    for (opts, flag) in cases {
        let mut body = json!({ "model": model });
        for (k, v) in opts.as_object().unwrap() {
            body[k] = v.clone();
        }
        for path in ["/api/rollout", "/api/rollout/csv", "/api/animate"] {
            if path == "/api/animate" {
                body["until"] = json!(0.5);
            }
            let (s, v) = post(path, &body).await;
            assert_eq!(s, 400, "{path} {opts}: {v}");
            let m = error_of(&v);
            assert!(m.starts_with(flag), "{path} {opts}: {m}");
        }
    }
    // a pose kind learns from pose columns only
    let (s, v) = post(
        "/api/learn",
        &json!({ "demo": stroke(), "file": "stroke.csv", "kind": "cartesian" }),
    )
    .await;
    assert_eq!(s, 400, "{v}");
    assert!(
        error_of(&v).starts_with("stroke.csv: no column 'qw'"),
        "{v}"
    );
    let (s, v) = post(
        "/api/learn",
        &json!({ "demo": stroke(), "kind": "cartesian", "trim": true }),
    )
    .await;
    assert_eq!(s, 400, "{v}");
    assert_eq!(error_of(&v), "--trim applies only to --kind discrete");
    // a broken pose model file is a bad request naming the file
    let broken = model.replacen("\"orientation\"", "\"orientation_\"", 1);
    let (s, v) = post(
        "/api/rollout",
        &json!({ "model": broken, "model_file": "pose.json" }),
    )
    .await;
    assert_eq!(s, 400, "{v}");
    assert!(error_of(&v).starts_with("pose.json: "), "{v}");
}

/// Position and orientation of sample `k` of a pose rollout answer.
fn pose_at(v: &Value, k: usize) -> ([f64; 3], Quaternion) {
    let c = |n: &str| column(v, n)[k].as_f64().unwrap();
    (
        [c("x"), c("y"), c("z")],
        Quaternion::new(c("qw"), c("qx"), c("qy"), c("qz")),
    )
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    a.iter()
        .zip(&b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// A periodic wipe with a rocking orientation, 2 s sampled at 500 Hz (period 1 s).
fn wipe_model() -> String {
    let mut wipe = Trajectory::from_fn(7, 0.002, 2.0, |t, y| {
        let w = 2.0 * std::f64::consts::PI * t;
        y[0] = 0.5 + 0.1 * w.cos();
        y[1] = 0.1 * w.sin();
        y[2] = 0.2;
        let q = Quaternion::from_rotation_vector([0.3 * w.sin(), 0.2 * (w + 0.5).cos(), 0.1]);
        y[3..7].copy_from_slice(&q.to_array());
    })
    .unwrap();
    wipe.names = pose_demo().names;
    PoseModel::Rhythmic(RhythmicCartesianDmp::learn(&[wipe], &LearnOptions::default()).unwrap())
        .to_json()
}

#[tokio::test]
async fn an_obstacle_keeps_the_pose_path_away_and_leaves_the_orientation() {
    let model = pose_model();
    let (s, plain) = post("/api/rollout", &json!({ "model": model, "duration": 1.5 })).await;
    assert_eq!(s, 200, "{plain}");
    // an obstacle of radius 3 cm just off the path half way
    let (p, _) = pose_at(&plain, 500);
    let centre = [p[0] + 0.005, p[1] - 0.005, p[2]];
    let obstacle = [centre[0], centre[1], centre[2], 0.03];
    let (s, v) = post(
        "/api/rollout",
        &json!({ "model": model, "duration": 1.5, "obstacle": [obstacle] }),
    )
    .await;
    assert_eq!(s, 200, "{v}");
    let n = v["samples"].as_u64().unwrap() as usize;
    let closest = |r: &Value| {
        (0..n)
            .map(|k| dist(pose_at(r, k).0, centre))
            .fold(f64::INFINITY, f64::min)
    };
    assert!(closest(&plain) < 0.01, "{}", closest(&plain));
    assert!(closest(&v) > 0.02, "closest approach {}", closest(&v));
    // the goal pose is still reached; the orientation does not see the obstacle
    let (end, q_end) = pose_at(&v, n - 1);
    let (goal, q_goal) = pose_at(&plain, n - 1);
    assert!(dist(end, goal) < 2e-3, "{end:?} vs {goal:?}");
    assert!(q_end.angle_to(q_goal) < 1e-9);
    for name in ["qw", "qx", "qy", "qz"] {
        let (a, b) = (nums(column(&v, name)), nums(column(&plain, name)));
        let worst = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-12, "{name}: {worst}");
    }
    assert!(v["command"].as_str().unwrap().ends_with(&format!(
        "--obstacle {}",
        obstacle.map(|c| c.to_string()).join(",")
    )));
    // a rhythmic pose model takes obstacles too (on the position)
    let wipe = wipe_model();
    let (s, r) = post(
        "/api/rollout",
        &json!({ "model": wipe, "obstacle": [[0.505, 0.095, 0.2, 0.02]] }),
    )
    .await;
    assert_eq!(s, 200, "{r}");
    let n = r["samples"].as_u64().unwrap() as usize;
    let closest = (0..n)
        .map(|k| dist(pose_at(&r, k).0, [0.505, 0.095, 0.2]))
        .fold(f64::INFINITY, f64::min);
    assert!(closest > 0.01, "rhythmic: closest approach {closest}");
}

#[tokio::test]
async fn a_goal_switch_takes_the_pose_to_the_new_goal_pose() {
    let model = pose_model();
    let turn = Quaternion::from_rotation_vector([0.4, 0.9, -0.6]);
    let new_goal = [0.45, 0.15, 0.35, turn.w, turn.x, turn.y, turn.z];
    let base = json!({ "model": model, "duration": 2.0 });
    let (s, plain) = post("/api/rollout", &base).await;
    assert_eq!(s, 200, "{plain}");
    let mut filtered = None;
    for goal_filter in [None, Some(0.0)] {
        let mut req = base.clone();
        req["goal_at"] = json!([{ "t": 0.3, "goal": new_goal }]);
        if let Some(a) = goal_filter {
            req["goal_filter"] = json!(a);
        }
        let (s, v) = post("/api/rollout", &req).await;
        assert_eq!(s, 200, "{v}");
        let n = v["samples"].as_u64().unwrap() as usize;
        // the same movement up to the switch, then to the new goal pose
        for k in [0, 150, 300] {
            assert_eq!(pose_at(&v, k), pose_at(&plain, k), "sample {k}");
        }
        assert_ne!(pose_at(&v, 320), pose_at(&plain, 320));
        let (end, q) = pose_at(&v, n - 1);
        assert!(dist(end, [0.45, 0.15, 0.35]) < 2e-3, "{end:?}");
        assert!(q.angle_to(turn) < 2e-3, "{} rad", q.angle_to(turn));
        let worst = (0..n)
            .map(|k| (pose_at(&v, k).1.norm() - 1.0).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-9, "norm error {worst}");
        // the largest acceleration after the switch
        let peak = ["x_dd", "y_dd", "z_dd"]
            .iter()
            .flat_map(|c| nums(column(&v, c)).into_iter().skip(301))
            .fold(0.0, |m: f64, a| m.max(a.abs()));
        let peak_w = ["wx_d", "wy_d", "wz_d"]
            .iter()
            .flat_map(|c| nums(column(&v, c)).into_iter().skip(301))
            .fold(0.0, |m: f64, a| m.max(a.abs()));
        match filtered {
            None => filtered = Some((peak, peak_w)),
            Some((p, pw)) => {
                // without the filter (0 = off) the goal jumps: a harder pull
                assert!(peak > 2.0 * p, "unfiltered {peak} vs filtered {p}");
                assert!(peak_w > 2.0 * pw, "unfiltered {peak_w} vs filtered {pw}");
                assert!(v["command"].as_str().unwrap().ends_with("--goal-filter 0"));
            }
        }
    }
    // on a rhythmic pose model a switch moves the anchor: the last period is centred
    // on the new one
    let wipe = wipe_model();
    let anchor = [0.6, 0.05, 0.25, 1.0, 0.0, 0.0, 0.0];
    let (s, r) = post(
        "/api/rollout",
        &json!({ "model": wipe, "duration": 4.0, "goal_at": [{ "t": 0.5, "goal": anchor }] }),
    )
    .await;
    assert_eq!(s, 200, "{r}");
    let n = r["samples"].as_u64().unwrap() as usize;
    // samples of one period (1 s)
    let period = (1.0 / r["dt"].as_f64().unwrap()).round() as usize;
    for (j, c) in ["x", "y", "z"].iter().enumerate() {
        let col = nums(column(&r, c));
        let mean = col[n - 1 - period..n - 1].iter().sum::<f64>() / period as f64;
        let old = [0.5, 0.0, 0.2][j];
        let want = anchor[j];
        assert!(
            (mean - want).abs() < 0.2 * (want - old).abs().max(0.01),
            "{c}: mean {mean}, anchor {want} (was {old})"
        );
    }
}

#[tokio::test]
async fn a_hold_stops_the_pose_movement_while_it_lasts() {
    for (model, duration) in [(pose_model(), 2.0), (wipe_model(), 3.0)] {
        let base = json!({ "model": model, "duration": duration });
        let (s, plain) = post("/api/rollout", &base).await;
        assert_eq!(s, 200, "{plain}");
        let mut req = base.clone();
        req["hold"] = json!([0.3, 0.8]);
        let (s, v) = post("/api/rollout", &req).await;
        assert_eq!(s, 200, "{v}");
        let kind = v["kind"].as_str().unwrap().to_string();
        // the held point mass: three columns (the position), standing still while held
        let actual = v["actual"].as_array().unwrap();
        assert_eq!(actual.len(), 3, "{kind}");
        let t = nums(&v["t"]);
        let k0 = t.iter().position(|&x| x >= 0.3).unwrap() + 1;
        let k1 = t.iter().position(|&x| x >= 0.8).unwrap() - 1;
        for a in actual {
            let a = nums(a);
            assert_eq!(a.len(), t.len());
            assert_eq!(a[k0], a[k1], "{kind}: the held robot moved");
        }
        // the DMP waits for it: its position and orientation change much less over the
        // hold than over the same time unheld
        let moved = |r: &Value| {
            let (p0, q0) = pose_at(r, k0 + 100);
            let (p1, q1) = pose_at(r, k1);
            (dist(p0, p1), q0.angle_to(q1))
        };
        let (dp, dq) = moved(&v);
        let (free_p, free_q) = moved(&plain);
        assert!(dp < 0.1 * free_p, "{kind}: moved {dp} held vs {free_p}");
        // (the orientation is not held: it follows the slowed phase)
        assert!(
            dq < 0.5 * free_q,
            "{kind}: turned {dq} rad held vs {free_q}"
        );
        // the CSV has the point mass's columns for the position
        let (s, csv) = call("POST", "/api/rollout/csv", req.to_string()).await;
        assert_eq!(s, 200, "{csv}");
        let header = csv.lines().next().unwrap();
        assert!(
            header.ends_with(",wz_d,x_a,y_a,z_a,x_cmd,y_cmd,z_cmd"),
            "{kind}: {header}"
        );
        assert_eq!(csv.lines().count(), t.len() + 1);
    }
    // after the hold a discrete pose movement still ends at its goal
    let model = pose_model();
    let (_, plain) = post("/api/rollout", &json!({ "model": model, "duration": 3.5 })).await;
    let (_, v) = post(
        "/api/rollout",
        &json!({ "model": model, "duration": 3.5, "hold": [0.3, 0.8] }),
    )
    .await;
    let n = v["samples"].as_u64().unwrap() as usize;
    let ((end, q), (goal, qg)) = (pose_at(&v, n - 1), pose_at(&plain, n - 1));
    assert!(dist(end, goal) < 2e-3 && q.angle_to(qg) < 2e-3, "{end:?}");
}

/// A pose movement played with a goal switch and a hold, as the page asks for it: the
/// frames put together are the rollout of the final request.
#[tokio::test]
async fn pose_animation_frames_make_up_the_final_rollout() {
    let model = pose_model();
    let names = pose_rollout_names();
    let goal = json!([0.6, 0.0, 0.3, 0.8, 0.0, 0.6, 0.0]);
    let Played {
        t,
        y,
        actual,
        goal_at,
        hold,
    } = play(&model, 2.2, 0.041, [4, 9, 15], goal).await;
    assert_eq!(y.len(), names.len());
    assert_eq!(actual.len(), 3, "the held point mass: the position");
    let (s, full) = post(
        "/api/rollout",
        &json!({ "model": model, "duration": 2.2, "goal_at": goal_at, "hold": hold.unwrap() }),
    )
    .await;
    assert_eq!(s, 200, "{full}");
    assert_eq!(t, nums(&full["t"]));
    for (j, col) in y.iter().enumerate() {
        assert_eq!(col, &nums(&full["y"][j]), "column {}", names[j]);
    }
    for (j, col) in actual.iter().enumerate() {
        assert_eq!(col, &nums(&full["actual"][j]));
    }
    let cmd = full["command"].as_str().unwrap();
    assert!(
        cmd.contains("--goal-at ") && cmd.contains("--hold "),
        "{cmd}"
    );
}

fn pose_rollout_names() -> Vec<String> {
    PoseModel::from_json(&pose_model()).unwrap().columns()
}

#[tokio::test]
async fn bad_requests_get_one_line_messages() {
    let model = learned_model().await;
    let cases: Vec<(&str, String, u16, &str)> = vec![
        (
            "/api/learn",
            "{not json".into(),
            400,
            "request: not valid JSON: ",
        ),
        (
            "/api/learn",
            "[1, 2]".into(),
            400,
            "request: expected a JSON object",
        ),
        (
            "/api/learn",
            r#"{"demo": {"t": [0, NaN], "y": [[1], [2]]}}"#.into(),
            400,
            "request: not valid JSON",
        ),
        (
            "/api/learn",
            r#"{"demo": {"t": [0, 1e999], "y": [[1], [2]]}}"#.into(),
            400,
            "request: not valid JSON",
        ),
        (
            "/api/learn",
            r#"{"demo": {"t": [0, 0.1, 0.2], "y": [[1], [null], [2]]}}"#.into(),
            400,
            "request: \"demo\": invalid type: null, expected f64",
        ),
        ("/api/learn", "{}".into(), 400, "request: no demonstration"),
        (
            "/api/learn",
            json!({"csv": "t,x\n0,1\n0.1,nan\n0.2,3\n", "file": "d.csv"}).to_string(),
            400,
            "d.csv: ",
        ),
        (
            "/api/learn",
            json!({"demo": stroke(), "basis": 0}).to_string(),
            400,
            "invalid value '0' for '--basis <N>': must be a whole number ≥ 1",
        ),
        (
            "/api/learn",
            json!({"demo": stroke(), "overlap": 1.5}).to_string(),
            400,
            "invalid value '1.5' for '--overlap <O>': must be in (0, 1)",
        ),
        (
            "/api/learn",
            json!({"demo": stroke(), "kind": "jump"}).to_string(),
            400,
            "invalid value 'jump' for '--kind <KIND>' [possible values: discrete, rhythmic, cartesian, cartesian-rhythmic]",
        ),
        (
            "/api/learn",
            json!({"demo": stroke(), "gaol": 1}).to_string(),
            400,
            "request: unknown field `gaol`",
        ),
        (
            "/api/learn",
            json!({"demo": stroke(), "basis": 5000}).to_string(),
            413,
            "--basis 5000: more kernels than this server learns (at most 1000)",
        ),
        (
            "/api/learn",
            json!({"demo": stroke(), "kind": "rhythmic", "trim": true}).to_string(),
            400,
            "--trim applies only to --kind discrete",
        ),
        (
            "/api/learn",
            json!({"demo": {"t": [0, 1, 2], "y": [[0, 0], [1, 1], [2]]}}).to_string(),
            400,
            "demo.csv: row 3: 1 values, expected 2",
        ),
        (
            "/api/learn",
            json!({"demo": {"t": [0, 1e6, 2e6], "y": [[0], [1], [2]]}}).to_string(),
            413,
            "demo.csv: 2000000001 samples",
        ),
        (
            "/api/rollout",
            json!({"goal": [1, 2]}).to_string(),
            400,
            "request: no \"model\"",
        ),
        (
            "/api/rollout",
            json!({"model": "{}"}).to_string(),
            400,
            "model.json: no \"format\": \"dmpkit-model\" field: not a dmpkit model file",
        ),
        (
            "/api/rollout",
            json!({"model": "{", "model_file": "m.json"}).to_string(),
            400,
            "m.json: not a model file: EOF while parsing an object at line 1 column 1",
        ),
        (
            "/api/rollout",
            json!({"model": model, "goal": [1]}).to_string(),
            400,
            "--goal: expected 2 values (one per DOF: x, y), got 1",
        ),
        (
            "/api/rollout",
            json!({"model": model, "tau": -1}).to_string(),
            400,
            "invalid value '-1' for '--tau <S>': must be a finite number > 0",
        ),
        (
            "/api/rollout",
            json!({"model": model, "hold": [2, 1]}).to_string(),
            400,
            "invalid value '2:1' for '--hold <T0:T1>': the hold must end after it starts (2 … 1)",
        ),
        (
            "/api/rollout",
            json!({"model": model, "obstacle": [[0.5]]}).to_string(),
            400,
            "--obstacle: expected 2 coordinates and an optional radius, got 1 values",
        ),
        (
            "/api/rollout",
            json!({"model": model, "goal_at": [{"t": 0.2, "goal": [1, 2, 3]}]}).to_string(),
            400,
            "--goal-at 0.2: expected 2 goal values (one per DOF: x, y), got 3",
        ),
        (
            "/api/rollout",
            json!({"model": model, "integrator": "leapfrog"}).to_string(),
            400,
            "invalid value 'leapfrog' for '--integrator <INTEGRATOR>'",
        ),
        (
            "/api/rollout",
            json!({"model": model, "amplitude": [1, 1]}).to_string(),
            400,
            "--amplitude applies to rhythmic models",
        ),
        (
            "/api/rollout",
            json!({"model": model, "duration": 1000}).to_string(),
            413,
            "rollout: 1000001 samples × 2 DOFs, more than this server computes",
        ),
        (
            "/api/animate",
            json!({"model": model}).to_string(),
            400,
            "request: \"until\" (s) is missing",
        ),
        (
            "/api/animate",
            json!({"model": model, "until": 0.1, "from": -3}).to_string(),
            400,
            "request: \"from\" must be a sample index ≥ 0",
        ),
    ];
    for (path, body, status, start) in cases {
        let (s, text) = call("POST", path, body.clone()).await;
        let v: Value = serde_json::from_str(&text).unwrap_or_else(|_| panic!("{text}"));
        let m = error_of(&v);
        assert_eq!(s, status, "{path} {body:.80}: {m}");
        assert!(
            m.starts_with(start),
            "{path} {body:.80}:\n  got  {m}\n  want {start}…"
        );
    }
    let (s, v) = call("GET", "/nowhere", Body::empty()).await;
    assert_eq!(
        (s, v.contains("no such endpoint: GET /nowhere")),
        (404, true)
    );
    let (s, v) = call("GET", "/api/learn", Body::empty()).await;
    assert_eq!(
        (s, v.contains("GET is not allowed on /api/learn")),
        (405, true)
    );
}

#[tokio::test]
async fn oversized_bodies_and_models_are_refused() {
    let limits = Limits {
        max_body_bytes: 10_000,
        ..Limits::default()
    };
    let big = json!({ "csv": "t,x\n".to_string() + &"0,0\n".repeat(5000) }).to_string();
    let (s, v) = call_with(limits, "POST", "/api/learn", big).await;
    assert_eq!(s, 413, "{v}");
    let v: Value = serde_json::from_str(&v).unwrap();
    assert_eq!(
        error_of(&v),
        "request: body larger than this server takes (10000 bytes)"
    );
    // a valid model with more kernels than the server runs
    let demo = Trajectory::from_fn(1, 0.001, 3.0, |t, y| y[0] = t * t).unwrap();
    let dmp = DiscreteDmp::learn(&[demo], &LearnOptions::with_basis(1001)).unwrap();
    let text = Model::Discrete(dmp).to_json();
    let (s, v) = post("/api/rollout", &json!({ "model": text })).await;
    assert_eq!(s, 413, "{v}");
    assert_eq!(
        error_of(&v),
        "model.json: 1001 kernels × 1 DOFs, more than this server runs (at most 1000 kernels, 16 DOFs)"
    );
}

// ---- a real server, concurrent clients ------------------------------------------------

fn http_post(addr: SocketAddr, path: &str, body: &str) -> (u16, String) {
    let mut s = TcpStream::connect(addr).unwrap();
    write!(
        s,
        "POST {path} HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\n\
         Content-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    )
    .unwrap();
    let mut raw = Vec::new();
    s.read_to_end(&mut raw).unwrap();
    let text = String::from_utf8(raw).unwrap();
    let (head, rest) = text.split_once("\r\n\r\n").unwrap();
    let status = head.split(' ').nth(1).unwrap().parse().unwrap();
    // the server answers with a length or in chunks
    let body = if head
        .to_ascii_lowercase()
        .contains("transfer-encoding: chunked")
    {
        let mut out = String::new();
        let mut r = rest;
        loop {
            let (n, tail) = r.split_once("\r\n").unwrap();
            let n = usize::from_str_radix(n.trim(), 16).unwrap();
            if n == 0 {
                break;
            }
            out.push_str(&tail[..n]);
            r = &tail[n + 2..];
        }
        out
    } else {
        rest.to_string()
    };
    (status, body)
}

#[test]
fn concurrent_clients_get_their_own_answers() {
    let rt = tokio::runtime::Runtime::new().unwrap();
    let listener = rt
        .block_on(tokio::net::TcpListener::bind("127.0.0.1:0"))
        .unwrap();
    let addr = listener.local_addr().unwrap();
    rt.spawn(dmpkit_serve::serve_on(listener, Limits::default()));
    let started = std::time::Instant::now();
    let threads: Vec<_> = (0..12)
        .map(|i| {
            std::thread::spawn(move || {
                let goal = [0.5 + 0.02 * i as f64, 0.4];
                let body = json!({ "demo": stroke(), "rollout": { "goal": goal } }).to_string();
                let mut out = Vec::new();
                for _ in 0..4 {
                    let (s, text) = http_post(addr, "/api/learn", &body);
                    assert_eq!(s, 200, "{text}");
                    let v: Value = serde_json::from_str(&text).unwrap();
                    out.push((last(&v["rollout"]["y"][0]), v["model"].clone()));
                    // and a bad request in between
                    let (s, text) = http_post(addr, "/api/rollout", "{\"model\": 1}");
                    assert_eq!(s, 400, "{text}");
                }
                (goal, out)
            })
        })
        .collect();
    let mut models = Vec::new();
    for th in threads {
        let (goal, out) = th.join().unwrap();
        for (x_end, model) in out {
            assert!((x_end - goal[0]).abs() < 1e-3, "{x_end} for {goal:?}");
            models.push(model);
        }
    }
    // the same demonstration gives the same model to every client
    assert!(models.windows(2).all(|w| w[0] == w[1]));
    assert!(started.elapsed().as_secs() < 60);
}

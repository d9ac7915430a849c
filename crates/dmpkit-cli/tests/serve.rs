//! `dmp serve` end to end: the binary serves on an ephemeral port; what its API answers
//! is what `dmp learn` and `dmp rollout` write for the command lines it names (the same
//! bytes), and its error messages are the command line's.

use std::fs;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use serde_json::{json, Value};

const BIN: &str = env!("CARGO_BIN_EXE_dmp");

/// A `dmp serve --port 0` child, ended when dropped.
struct Server {
    child: Child,
    addr: SocketAddr,
}

impl Server {
    fn start(extra: &[&str]) -> Server {
        let mut child = Command::new(BIN)
            .args(["serve", "--port", "0"])
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        // "dmp serve: http://127.0.0.1:PORT/ (Ctrl-C stops it)"
        let url = line
            .split_whitespace()
            .find(|w| w.starts_with("http://"))
            .unwrap_or_else(|| panic!("no address in {line:?}"));
        let addr = url
            .trim_start_matches("http://")
            .trim_end_matches('/')
            .parse()
            .unwrap();
        Server { child, addr }
    }

    fn post(&self, path: &str, body: &Value) -> (u16, String) {
        let body = body.to_string();
        let mut s = TcpStream::connect(self.addr).unwrap();
        write!(
            s,
            "POST {path} HTTP/1.1\r\nHost: {}\r\nContent-Type: application/json\r\n\
             Content-Length: {}\r\nConnection: close\r\n\r\n{body}",
            self.addr,
            body.len()
        )
        .unwrap();
        let mut raw = Vec::new();
        s.read_to_end(&mut raw).unwrap();
        let text = String::from_utf8(raw).unwrap();
        let (head, rest) = text.split_once("\r\n\r\n").unwrap();
        let status = head.split(' ').nth(1).unwrap().parse().unwrap();
        assert!(
            !head.to_ascii_lowercase().contains("chunked"),
            "answers carry a length"
        );
        (status, rest.to_string())
    }

    fn json(&self, path: &str, body: &Value) -> Value {
        let (s, text) = self.post(path, body);
        assert_eq!(s, 200, "{path}: {text}");
        serde_json::from_str(&text).unwrap()
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dmp-serve-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs a `dmp ...` command line as the server names it (plain words, no quoting needed).
fn run_command(dir: &Path, command: &str) -> (bool, String) {
    let words: Vec<&str> = command.split_whitespace().collect();
    assert_eq!(words.first(), Some(&"dmp"), "{command}");
    let o = Command::new(BIN)
        .args(&words[1..])
        .current_dir(dir)
        .output()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stderr).trim_end().to_string(),
    )
}

/// The rollout of `model` with the options `opts` as the server shows it, and its CSV,
/// checked to be the file its `dmp rollout` command line writes in `dir`.
fn served_rollout(server: &Server, dir: &Path, model: &Value, opts: &Value) -> (String, Value) {
    let mut body = json!({ "model": model });
    for (k, v) in opts.as_object().unwrap() {
        body[k] = v.clone();
    }
    let shown = server.json("/api/rollout", &body);
    let (s, csv) = server.post("/api/rollout/csv", &body);
    assert_eq!(s, 200, "{csv}");
    let command = shown["command"].as_str().unwrap();
    let (ok, err) = run_command(dir, command);
    assert!(ok, "{command}: {err}");
    let written = fs::read_to_string(dir.join("rollout.csv")).unwrap();
    assert!(written == csv, "{command}: the CSVs differ");
    (written, shown)
}

/// A drawn stroke with uneven time stamps.
fn stroke() -> Value {
    let mut t = Vec::new();
    let mut y = Vec::new();
    let mut tk = 0.0;
    let mut k = 0;
    while tk < 0.9 {
        let s: f64 = tk / 0.9;
        let m = dmpkit::demos::min_jerk(s);
        t.push(tk);
        y.push(vec![
            0.15 + 0.7 * m,
            0.2 + 0.5 * m * m + 0.1 * (5.0 * m).sin(),
        ]);
        tk += if k % 4 == 0 { 0.024 } else { 0.0161 };
        k += 1;
    }
    json!({ "t": t, "y": y, "names": ["x", "y"] })
}

#[test]
fn the_served_model_and_rollout_csv_are_what_the_command_line_writes() {
    let server = Server::start(&[]);
    let dir = scratch("same-files");
    for (kind, extra) in [
        ("discrete", json!({ "basis": 30, "overlap": 0.35 })),
        ("discrete", json!({ "regression": "lwr", "basis": 15 })),
        ("rhythmic", json!({})),
    ] {
        let mut req = json!({ "file": "stroke.csv", "kind": kind, "rollout": {} });
        if kind == "rhythmic" {
            let mut csv = String::from("t,a,b\n");
            for k in 0..2500 {
                let t = k as f64 * 0.002;
                let w = 2.0 * std::f64::consts::PI * t / 1.25;
                csv += &format!("{t},{},{}\n", 0.3 * w.sin(), 0.2 * (2.0 * w).cos());
            }
            req["csv"] = json!(csv);
        } else {
            req["demo"] = stroke();
        }
        for (k, v) in extra.as_object().unwrap() {
            req[k] = v.clone();
        }
        let learned = server.json("/api/learn", &req);
        // the demonstration and `dmp learn` with the named flags give the same model file
        fs::write(
            dir.join("stroke.csv"),
            learned["demo_csv"].as_str().unwrap(),
        )
        .unwrap();
        let command = learned["command"].as_str().unwrap();
        let (ok, err) = run_command(&dir, command);
        assert!(ok, "{command}: {err}");
        let written = fs::read_to_string(dir.join("model.json")).unwrap();
        assert_eq!(written, learned["model"].as_str().unwrap(), "{command}");
        let model = learned["model"].as_str().unwrap();

        // rollouts with every kind of option: the CSV download is `dmp rollout`'s file
        let goal = learned["goal"].clone();
        let g = |i: usize, d: f64| goal[i].as_f64().unwrap() + d;
        let cases = if kind == "discrete" {
            vec![
                json!({}),
                json!({ "goal": [g(0, 0.1), g(1, -0.2)], "tau": 1.3, "start": [0.1, 0.15] }),
                json!({ "obstacle": [[0.5, 0.45, 0.04], [0.3, 0.25]], "duration": 1.4 }),
                json!({ "goal_at": [{ "t": 0.3, "goal": [0.2, 0.9] }], "hold": [0.4, 0.65],
                        "duration": 2.0 }),
                json!({ "goal_at": [{ "t": 0.25, "goal": [0.6, 0.1] }], "goal_filter": 0,
                        "integrator": "rk4", "dt": 0.002, "start_velocity": [0.5, -0.2] }),
            ]
        } else {
            vec![
                json!({}),
                json!({ "amplitude": [1.5, 0.5], "tau": 0.3, "duration": 3.1 }),
                json!({ "goal": [0.2, -0.1], "hold": [0.5, 0.9] }),
            ]
        };
        for opts in cases {
            let (written, shown) = served_rollout(&server, &dir, &json!(model), &opts);
            // and the JSON columns are the CSV's numbers
            let second_row: Vec<f64> = written
                .lines()
                .nth(2)
                .unwrap()
                .split(',')
                .map(|c| c.parse().unwrap())
                .collect();
            assert_eq!(second_row[0], shown["t"][1].as_f64().unwrap());
            assert_eq!(second_row[1], shown["y"][0][1].as_f64().unwrap());
            assert_eq!(second_row[2], shown["y"][1][1].as_f64().unwrap());
        }
    }
}

/// A pose demonstration as CSV: a reach with a turn about z (columns t, px, py, pz, qw,
/// qx, qy, qz), or a periodic wipe.
fn pose_csv(periodic: bool) -> String {
    let mut csv = String::from("t,px,py,pz,qw,qx,qy,qz\n");
    let (n, dt) = if periodic {
        (2000, 0.001)
    } else {
        (800, 0.001)
    };
    for k in 0..=n {
        let t = k as f64 * dt;
        let (p, angle) = if periodic {
            let w = 2.0 * std::f64::consts::PI * t;
            ([0.5 + 0.1 * w.cos(), 0.1 * w.sin(), 0.2], 0.3 * w.sin())
        } else {
            let s = t / 0.8;
            let m = dmpkit::demos::min_jerk(s);
            ([0.2 + 0.4 * m, 0.1 * m, 0.3 - 0.2 * m], 1.2 * m)
        };
        let (sn, c) = (0.5 * angle).sin_cos();
        csv += &format!("{t},{},{},{},{c},0,0,{sn}\n", p[0], p[1], p[2]);
    }
    csv
}

#[test]
fn a_served_pose_model_and_rollout_csv_are_what_the_command_line_writes() {
    let server = Server::start(&[]);
    let dir = scratch("same-pose-files");
    for kind in ["cartesian", "cartesian-rhythmic"] {
        let periodic = kind == "cartesian-rhythmic";
        let req = json!({ "csv": pose_csv(periodic), "file": "pose.csv", "kind": kind,
                          "basis": 25, "rollout": {} });
        let learned = server.json("/api/learn", &req);
        fs::write(dir.join("pose.csv"), learned["demo_csv"].as_str().unwrap()).unwrap();
        let command = learned["command"].as_str().unwrap();
        assert!(command.contains(&format!("--kind {kind}")), "{command}");
        let (ok, err) = run_command(&dir, command);
        assert!(ok, "{command}: {err}");
        let written = fs::read_to_string(dir.join("model.json")).unwrap();
        assert_eq!(written, learned["model"].as_str().unwrap(), "{command}");
        assert!(learned["fit"]["orientation"].as_f64().unwrap() < 1e-3);
        assert_eq!(learned["goal"].as_array().unwrap().len(), 7);
        assert_eq!(
            learned["rollout"]["names"][3], "qw",
            "{}",
            learned["rollout"]["names"]
        );
        // a turn of 0.8 rad about z
        let turn = [0.921_060_994_002_885, 0.0, 0.0, 0.389_418_342_308_650_5];
        let pose = |p: [f64; 3]| json!([p[0], p[1], p[2], turn[0], turn[1], turn[2], turn[3]]);
        let cases = if periodic {
            vec![
                json!({}),
                json!({ "amplitude": [0.5], "tau": 0.2, "integrator": "rk4" }),
                json!({ "obstacle": [[0.505, 0.095, 0.2, 0.02]], "hold": [0.3, 0.6] }),
                json!({ "goal_at": [{ "t": 0.5, "goal": pose([0.6, 0.05, 0.25]) }],
                        "goal_filter": 6, "duration": 2.5 }),
            ]
        } else {
            vec![
                json!({}),
                json!({ "goal": [0.7, 0.2, 0.1, 0.8, 0.6, 0, 0], "tau": 1.2, "dt": 0.002,
                        "start": [0.1, 0.1, 0.3, 1, 0, 0, 0] }),
                json!({ "obstacle": [[0.4, 0.05, 0.2, 0.03], [0.5, 0.08, 0.15]],
                        "duration": 1.2 }),
                json!({ "goal_at": [{ "t": 0.3, "goal": pose([0.5, -0.1, 0.2]) }],
                        "duration": 1.5 }),
                json!({ "goal_at": [{ "t": 0.6, "goal": pose([0.5, -0.1, 0.2]) },
                                    { "t": 0.2, "goal": pose([0.3, 0.2, 0.3]) }],
                        "goal_filter": 0, "hold": [0.25, 0.5], "duration": 1.6,
                        "integrator": "euler" }),
                json!({ "hold": [0.2, 0.45], "obstacle": [[0.4, 0.05, 0.2]], "goal_filter": 4,
                        "duration": 1.4 }),
            ]
        };
        for opts in cases {
            let (written, shown) = served_rollout(&server, &dir, &learned["model"], &opts);
            let header: Vec<&str> = written.lines().next().unwrap().split(',').collect();
            let held = opts.get("hold").is_some();
            // `--hold` appends the point mass's position and command for x, y, z
            assert_eq!(header.len(), if held { 26 } else { 20 }, "{opts}");
            assert_eq!(&header[1..20], shown["names"].as_array().unwrap());
            if held {
                assert_eq!(
                    &header[20..],
                    ["px_a", "py_a", "pz_a", "px_cmd", "py_cmd", "pz_cmd"]
                );
            }
        }
    }
}

#[test]
fn bad_requests_carry_the_command_lines_messages() {
    let server = Server::start(&[]);
    let dir = scratch("messages");
    let learned = server.json("/api/learn", &json!({ "demo": stroke() }));
    let model = learned["model"].as_str().unwrap();
    fs::write(dir.join("model.json"), model).unwrap();
    fs::write(dir.join("demo.csv"), learned["demo_csv"].as_str().unwrap()).unwrap();
    fs::write(
        dir.join("broken.json"),
        "{\"format\": \"dmpkit-model\", \"version\": 2,",
    )
    .unwrap();
    fs::write(
        dir.join("old.json"),
        model.replace("\"version\": 2", "\"version\": 7"),
    )
    .unwrap();
    let bad_csv = "t,x\n0,1\n0.1,nan\n0.2,3\n";
    fs::write(dir.join("bad.csv"), bad_csv).unwrap();
    let still = "t,x\n0,0\n0.5,0\n1,0\n";
    fs::write(dir.join("still.csv"), still).unwrap();
    let pose = server.json(
        "/api/learn",
        &json!({ "csv": pose_csv(false), "kind": "cartesian" }),
    );
    let pose = pose["model"].as_str().unwrap();
    fs::write(dir.join("pose.json"), pose).unwrap();
    // (API request, the equivalent command line)
    let cases: Vec<(&str, Value, &str)> = vec![
        (
            "/api/rollout",
            json!({ "model": model, "goal": [1.0] }),
            "dmp rollout model.json -o o.csv --goal 1",
        ),
        (
            "/api/rollout",
            json!({ "model": model, "start_velocity": [1.0, 2.0, 3.0] }),
            "dmp rollout model.json -o o.csv --start-velocity 1,2,3",
        ),
        (
            "/api/rollout",
            json!({ "model": model, "tau": -1.0 }),
            "dmp rollout model.json -o o.csv --tau -1",
        ),
        (
            "/api/rollout",
            json!({ "model": model, "dt": 0.0 }),
            "dmp rollout model.json -o o.csv --dt 0",
        ),
        (
            "/api/rollout",
            json!({ "model": model, "dt": 0.5 }),
            "dmp rollout model.json -o o.csv --dt 0.5",
        ),
        (
            "/api/rollout",
            json!({ "model": model, "hold": [2.0, 1.0] }),
            "dmp rollout model.json -o o.csv --hold 2:1",
        ),
        (
            "/api/rollout",
            json!({ "model": model, "obstacle": [[0.5]] }),
            "dmp rollout model.json -o o.csv --obstacle 0.5",
        ),
        (
            "/api/rollout",
            json!({ "model": model, "obstacle": [[0.5, 0.5, -0.1]] }),
            "dmp rollout model.json -o o.csv --obstacle 0.5,0.5,-0.1",
        ),
        (
            "/api/rollout",
            json!({ "model": model, "goal_at": [{ "t": 0.5, "goal": [1.0] }] }),
            "dmp rollout model.json -o o.csv --goal-at 0.5:1",
        ),
        (
            "/api/rollout",
            json!({ "model": model, "amplitude": [1.0, 1.0] }),
            "dmp rollout model.json -o o.csv --amplitude 1,1",
        ),
        (
            "/api/rollout",
            json!({ "model": model, "integrator": "midpoint" }),
            "dmp rollout model.json -o o.csv --integrator midpoint",
        ),
        (
            "/api/rollout",
            json!({ "model": "{\"format\": \"dmpkit-model\", \"version\": 2,", "model_file": "broken.json" }),
            "dmp rollout broken.json -o o.csv",
        ),
        (
            "/api/rollout",
            json!({ "model": model.replace("\"version\": 2", "\"version\": 7"), "model_file": "old.json" }),
            "dmp rollout old.json -o o.csv",
        ),
        (
            "/api/rollout",
            json!({ "model": pose, "model_file": "pose.json", "obstacle": [[0.5, 0.5]] }),
            "dmp rollout pose.json -o o.csv --obstacle 0.5,0.5",
        ),
        (
            "/api/rollout",
            json!({ "model": pose, "model_file": "pose.json", "obstacle": [[0.5, 0.5, 0.5, -1]] }),
            "dmp rollout pose.json -o o.csv --obstacle 0.5,0.5,0.5,-1",
        ),
        (
            "/api/rollout",
            json!({ "model": pose, "model_file": "pose.json",
                    "goal_at": [{ "t": 0.5, "goal": [1, 2, 3] }] }),
            "dmp rollout pose.json -o o.csv --goal-at 0.5:1,2,3",
        ),
        (
            "/api/rollout",
            json!({ "model": pose, "model_file": "pose.json",
                    "goal_at": [{ "t": 0.5, "goal": [1, 2, 3, 0, 0, 0, 0] }] }),
            "dmp rollout pose.json -o o.csv --goal-at 0.5:1,2,3,0,0,0,0",
        ),
        (
            "/api/rollout",
            json!({ "model": pose, "model_file": "pose.json", "start_velocity": [1, 2, 3] }),
            "dmp rollout pose.json -o o.csv --start-velocity 1,2,3",
        ),
        (
            "/api/rollout",
            json!({ "model": pose, "model_file": "pose.json", "hold": [0.5, 0.2] }),
            "dmp rollout pose.json -o o.csv --hold 0.5:0.2",
        ),
        (
            "/api/learn",
            json!({ "csv": bad_csv, "file": "bad.csv" }),
            "dmp learn bad.csv -o m.json",
        ),
        (
            "/api/learn",
            json!({ "csv": still, "file": "still.csv", "kind": "rhythmic" }),
            "dmp learn still.csv -o m.json --kind rhythmic",
        ),
        (
            "/api/learn",
            json!({ "demo": stroke(), "basis": 0 }),
            "dmp learn demo.csv -o m.json --basis 0",
        ),
        (
            "/api/learn",
            json!({ "demo": stroke(), "overlap": 1.0 }),
            "dmp learn demo.csv -o m.json --overlap 1",
        ),
        (
            "/api/learn",
            json!({ "demo": stroke(), "kind": "rhythmic", "trim": true }),
            "dmp learn demo.csv -o m.json --kind rhythmic --trim",
        ),
        (
            "/api/learn",
            json!({ "demo": stroke(), "regression": "lwr", "ridge": 0.1 }),
            "dmp learn demo.csv -o m.json --regression lwr --ridge 0.1",
        ),
        (
            "/api/learn",
            json!({ "demo": stroke(), "regression": "magic" }),
            "dmp learn demo.csv -o m.json --regression magic",
        ),
    ];
    for (path, body, command) in cases {
        let (status, text) = server.post(path, &body);
        assert!(
            (400..500).contains(&status),
            "{command}: the API answered {status}"
        );
        let v: Value = serde_json::from_str(&text).unwrap();
        let api = v["error"].as_str().unwrap().to_string();
        let (ok, err) = run_command(&dir, command);
        assert!(!ok, "{command} succeeded");
        assert_eq!(err.lines().count(), 1, "{command}: {err}");
        let cli = err.strip_prefix("error: ").unwrap_or(&err);
        assert_eq!(api, cli, "{command}");
    }
}

#[test]
fn serve_flags() {
    // --bind and the address printed
    let server = Server::start(&["--bind", "127.0.0.1"]);
    assert!(server.addr.ip().is_loopback() && server.addr.port() > 0);
    let (s, _) = server.post("/api/limits", &json!({}));
    assert_eq!(s, 405);
    // a port in use is one line and status 1
    let port = server.addr.port().to_string();
    let o = Command::new(BIN)
        .args(["serve", "--port", &port])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.starts_with(&format!("error: 127.0.0.1:{port}: cannot serve: "))
            && err.lines().count() == 1,
        "{err}"
    );
    // a bad address is a usage error
    let o = Command::new(BIN)
        .args(["serve", "--bind", "localhost:80"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}

//! The JSON API as plain functions from a request body to a response: `learn`, `rollout`
//! and `animate` (a rollout returned piece by piece while it is played). Every option
//! maps to the `dmp learn` / `dmp rollout` flag of the same name and is checked the way
//! the command line checks it, with the command line's one-line messages; the results
//! come from the same calls into `dmpkit` that the command line makes, so a model or a
//! rollout CSV produced here is the file `dmp` writes for the same flags.

use std::fmt::Write as _;

use dmpkit::coupling::{CouplingTerm, Holding, Obstacle, ObstacleAvoidance, PointMass};
use dmpkit::model::{Kind, PoseModel};
use dmpkit::pose::{Pose, PoseRolloutOptions, PoseState, PoseTrajectory};
use dmpkit::{
    Basis, CanonicalSystem, Dmp, Error, Integrator, LearnOptions, Model, Primitive, RolloutOptions,
    State, Trajectory,
};
use serde::Deserialize;
use serde_json::{json, Map, Value};

use crate::Limits;

/// A failed request: the HTTP status and the one-line message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ApiError {
    /// 400 (bad request) or 413 (too large).
    pub status: u16,
    /// One line, as the command line prints it after `error: `.
    pub message: String,
}

impl ApiError {
    /// A bad request (400).
    pub fn bad(message: impl Into<String>) -> Self {
        ApiError {
            status: 400,
            message: one_line(&message.into()),
        }
    }
    /// A request over one of the server's size limits (413).
    pub fn too_large(message: impl Into<String>) -> Self {
        ApiError {
            status: 413,
            message: one_line(&message.into()),
        }
    }
}

/// The result of an endpoint: a JSON value or CSV text.
#[derive(Debug, Clone, PartialEq)]
pub enum Reply {
    /// `application/json`.
    Json(Value),
    /// `text/csv`.
    Csv(String),
}

type ApiResult<T> = Result<T, ApiError>;

/// Collapses a (possibly multi-line) message to one line, as the command line does.
fn one_line(s: &str) -> String {
    s.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

/// The command line's message for a flag value its parser rejects.
fn invalid(flag: &str, value: impl std::fmt::Display, reason: &str) -> ApiError {
    ApiError::bad(format!("invalid value '{value}' for '{flag}': {reason}"))
}

/// Sets a field of an answer (a JSON object).
fn put(out: &mut Value, key: &str, v: Value) {
    if let Value::Object(m) = out {
        m.insert(key.to_string(), v);
    }
}

/// Parses the request body as one JSON object.
fn object(body: &[u8]) -> ApiResult<Map<String, Value>> {
    let v: Value = serde_json::from_slice(body)
        .map_err(|e| ApiError::bad(format!("request: not valid JSON: {e}")))?;
    match v {
        Value::Object(m) => Ok(m),
        _ => Err(ApiError::bad("request: expected a JSON object")),
    }
}

/// Deserializes the rest of a request object (unknown fields are errors).
fn fields<T: serde::de::DeserializeOwned>(m: Map<String, Value>) -> ApiResult<T> {
    serde_json::from_value(Value::Object(m)).map_err(|e| ApiError::bad(format!("request: {e}")))
}

/// Takes an optional string field out of a request object.
fn take_string(m: &mut Map<String, Value>, key: &str) -> ApiResult<Option<String>> {
    match m.remove(key) {
        None | Some(Value::Null) => Ok(None),
        Some(Value::String(s)) => Ok(Some(s)),
        Some(_) => Err(ApiError::bad(format!(
            "request: \"{key}\" must be a string"
        ))),
    }
}

/// A file name used in messages and in the equivalent command line: printable, short.
fn file_name(name: Option<String>, default: &str) -> String {
    match name {
        Some(n) if !n.is_empty() && n.len() <= 200 && !n.chars().any(char::is_control) => n,
        _ => default.to_string(),
    }
}

fn positive(flag: &str, v: f64) -> ApiResult<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(invalid(flag, v, "must be a finite number > 0"))
    }
}

fn nonnegative(flag: &str, v: f64) -> ApiResult<f64> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(invalid(
            flag,
            v,
            &format!("'{v}' must be a finite number ≥ 0"),
        ))
    }
}

fn integrator(v: &Option<String>) -> ApiResult<Option<Integrator>> {
    match v.as_deref() {
        None => Ok(None),
        Some("exponential") => Ok(Some(Integrator::Exponential)),
        Some("euler") => Ok(Some(Integrator::Euler)),
        Some("rk4") => Ok(Some(Integrator::Rk4)),
        Some(other) => Err(ApiError::bad(format!(
            "invalid value '{other}' for '--integrator <INTEGRATOR>' [possible values: exponential, euler, rk4]"
        ))),
    }
}

/// Comma-joined values the way the command line reads them back exactly (`{}` of an
/// `f64` is its shortest round-trip form).
fn csv_values(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// A command-line argument quoted for a POSIX shell when it needs it.
fn shell_word(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./,:=+@%".contains(c));
    if plain {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

// ---------------------------------------------------------------------------------------
// learn

/// A demonstration given as arrays: times and one row of positions per sample.
#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct DemoArrays {
    t: Vec<f64>,
    y: Vec<Vec<f64>>,
    #[serde(default)]
    names: Option<Vec<String>>,
}

/// The options of `POST /api/learn` (the demonstration and the rollout are taken out
/// before these are read).
#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct LearnFields {
    #[serde(default)]
    kind: Option<String>,
    #[serde(default)]
    basis: Option<f64>,
    #[serde(default)]
    dt: Option<f64>,
    #[serde(default)]
    trim: bool,
    #[serde(default)]
    regression: Option<String>,
    #[serde(default)]
    ridge: Option<f64>,
    #[serde(default)]
    overlap: Option<f64>,
}

/// `--kind` of `dmp learn`.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum LearnKind {
    Discrete,
    Rhythmic,
    Cartesian,
    CartesianRhythmic,
}

impl LearnKind {
    /// The model-file kind and the flag's value.
    fn parts(self) -> (Kind, &'static str) {
        match self {
            LearnKind::Discrete => (Kind::Discrete, "discrete"),
            LearnKind::Rhythmic => (Kind::Rhythmic, "rhythmic"),
            LearnKind::Cartesian => (Kind::Cartesian, "cartesian"),
            LearnKind::CartesianRhythmic => (Kind::CartesianRhythmic, "cartesian-rhythmic"),
        }
    }
}

/// `POST /api/learn`: learns a discrete, rhythmic or Cartesian pose model from one
/// demonstration (arrays `demo: {t, y, names}` or CSV text `csv`; a pose demonstration has
/// three position columns and `qw, qx, qy, qz`, as for `dmp learn --kind cartesian`) and
/// answers the model file's text, the fit report, the demonstration as CSV, the equivalent
/// `dmp learn` command and, when the request has a `rollout` object, that rollout of the
/// new model.
pub fn learn(body: &[u8], limits: &Limits) -> ApiResult<Value> {
    let started = std::time::Instant::now();
    let mut m = object(body)?;
    let demo_arrays = m.remove("demo");
    let csv = take_string(&mut m, "csv")?;
    let file = file_name(take_string(&mut m, "file")?, "demo.csv");
    let rollout_request = m.remove("rollout");
    let f: LearnFields = fields(m)?;

    // the command line's flag parsers first
    let kind = match f.kind.as_deref() {
        None | Some("discrete") => LearnKind::Discrete,
        Some("rhythmic") => LearnKind::Rhythmic,
        Some("cartesian") => LearnKind::Cartesian,
        Some("cartesian-rhythmic") => LearnKind::CartesianRhythmic,
        Some(other) => {
            return Err(ApiError::bad(format!(
                "invalid value '{other}' for '--kind <KIND>' [possible values: discrete, rhythmic, cartesian, cartesian-rhythmic]"
            )))
        }
    };
    let basis = match f.basis {
        None => 20,
        Some(n) if n.fract() == 0.0 && n >= 1.0 && n <= usize::MAX as f64 => n as usize,
        Some(n) => return Err(invalid("--basis <N>", n, "must be a whole number ≥ 1")),
    };
    if basis > limits.max_kernels {
        return Err(ApiError::too_large(format!(
            "--basis {basis}: more kernels than this server learns (at most {})",
            limits.max_kernels
        )));
    }
    let dt = match f.dt {
        None => 0.001,
        Some(v) => positive("--dt <S>", v)?,
    };
    let regression_arg = match f.regression.as_deref() {
        None => None,
        Some("least-squares") => Some(false),
        Some("lwr") => Some(true),
        Some(other) => {
            return Err(ApiError::bad(format!(
                "invalid value '{other}' for '--regression <REGRESSION>' [possible values: least-squares, lwr]"
            )))
        }
    };
    if let Some(r) = f.ridge {
        nonnegative("--ridge <R>", r)?;
    }
    if let Some(o) = f.overlap {
        if !(o > 0.0 && o < 1.0) {
            return Err(invalid(
                "--overlap <O>",
                o,
                "must be in (0, 1): a kernel's activation at its neighbour's centre",
            ));
        }
    }
    if f.trim && kind != LearnKind::Discrete {
        return Err(ApiError::bad("--trim applies only to --kind discrete"));
    }

    // the demonstration
    let demo = match (demo_arrays, csv) {
        (Some(_), Some(_)) => {
            return Err(ApiError::bad(
                "request: give the demonstration once: \"demo\" (arrays) or \"csv\" (text)",
            ))
        }
        (None, None) => {
            return Err(ApiError::bad(
                "request: no demonstration: give \"demo\": {\"t\": [...], \"y\": [[...], ...]} or \"csv\": \"t,x,...\"",
            ))
        }
        (None, Some(text)) => {
            dmpkit::io::parse_csv(&file, &text).map_err(|e| ApiError::bad(e.to_string()))?
        }
        (Some(v), None) => demo_from_arrays(v, &file)?,
    };
    if demo.dims() > limits.max_dofs {
        return Err(ApiError::too_large(format!(
            "{file}: {} DOFs, more than this server learns (at most {})",
            demo.dims(),
            limits.max_dofs
        )));
    }
    check_demo_size(&demo, dt, &file, limits)?;

    // the options exactly as `dmp learn` builds them
    let base = LearnOptions::default();
    if f.ridge.is_some() && regression_arg == Some(true) {
        return Err(ApiError::bad(
            "--ridge applies to --regression least-squares",
        ));
    }
    let regression = match (regression_arg, f.ridge) {
        (Some(true), _) => dmpkit::Regression::Lwr,
        (Some(false), r) => dmpkit::Regression::LeastSquares {
            ridge: r.unwrap_or(dmpkit::learn::DEFAULT_RIDGE),
        },
        (None, Some(r)) => dmpkit::Regression::LeastSquares { ridge: r },
        (None, None) => base.regression,
    };
    let opts = LearnOptions {
        n_basis: basis,
        dt,
        trim: f.trim,
        integrator: base.integrator,
        regression,
        overlap: f.overlap.or(base.overlap),
        alpha_x: base.alpha_x,
        rest_kernel: base.rest_kernel,
        ..base
    };
    let named = |e: Error| match e {
        Error::Demo { reason, .. } => ApiError::bad(format!("{file}: {reason}")),
        other => ApiError::bad(other.to_string()),
    };
    let (kind, kind_arg) = kind.parts();
    let learned_from = if kind.is_pose() {
        pose_demo(&file, &demo).map_err(ApiError::bad)?
    } else {
        demo.clone()
    };
    let model =
        Primitive::learn(kind, std::slice::from_ref(&learned_from), &opts).map_err(named)?;
    let not_written = |e: Error| {
        ApiError::bad(format!(
            "model.json: not written: the default rollout of the learned model fails: {e}"
        ))
    };
    // the fit report and the learned start and goal
    let (fit, start, goal) = match &model {
        Primitive::Joint(m) => {
            let replay = m.rollout(&RolloutOptions::default()).map_err(not_written)?;
            let report = dmpkit::report::FitReport::of_learning(&demo, &replay, &opts).ok();
            let fit = report.as_ref().map(|r| {
                json!({
                    "position": r.position,
                    "velocity": r.velocity,
                    "acceleration": r.acceleration,
                    "warning": r.warning(),
                })
            });
            (fit, m.y0().to_vec(), m.goal().to_vec())
        }
        Primitive::Pose(m) => {
            let e = m.reproduction_error(&learned_from).map_err(not_written)?;
            let fit = json!({
                "position": e.position,
                "orientation": e.orientation,
                "orientation_max": e.orientation_max,
            });
            let (s, g) = m.poses();
            (Some(fit), s.to_array().to_vec(), g.to_array().to_vec())
        }
        other => {
            return Err(ApiError::bad(format!(
                "--kind: this server does not learn a {} model",
                other.kind_name()
            )))
        }
    };
    let model_text = model.to_json() + "\n";

    let mut command = format!("dmp learn {} -o model.json", shell_word(&file));
    if kind != Kind::Discrete {
        let _ = write!(command, " --kind {kind_arg}");
    }
    let _ = write!(command, " --basis {basis}");
    if f.dt.is_some() {
        let _ = write!(command, " --dt {dt}");
    }
    if f.trim {
        command.push_str(" --trim");
    }
    match regression_arg {
        Some(true) => command.push_str(" --regression lwr"),
        Some(false) => command.push_str(" --regression least-squares"),
        None => {}
    }
    if let Some(r) = f.ridge {
        let _ = write!(command, " --ridge {r}");
    }
    if let Some(o) = f.overlap {
        let _ = write!(command, " --overlap {o}");
    }

    let mut out = json!({
        "model": model_text,
        "kind": model.kind_name(),
        "names": model.names(),
        "basis": model.n_basis(),
        "tau": model.tau(),
        "period": model.period(),
        "dt": model.dt(),
        "start": start,
        "goal": goal,
        "demo": columns_of(&demo),
        "demo_csv": dmpkit::io::to_csv(&demo),
        "command": command,
        "fit": fit,
    });
    if let Some(r) = rollout_request {
        let Value::Object(rm) = r else {
            return Err(ApiError::bad("request: \"rollout\" must be a JSON object"));
        };
        let rolled = run_primitive(&model, "model.json", rm, limits, Mode::Full)?;
        put(&mut out, "rollout", rolled);
    }
    put(
        &mut out,
        "compute_ms",
        json!(started.elapsed().as_secs_f64() * 1e3),
    );
    Ok(out)
}

/// Default DOF names of a drawn demonstration.
fn default_names(d: usize) -> Vec<String> {
    match d {
        1 => vec!["y".into()],
        2 => vec!["x".into(), "y".into()],
        3 => vec!["x".into(), "y".into(), "z".into()],
        _ => (1..=d).map(|i| format!("y{i}")).collect(),
    }
}

fn demo_from_arrays(v: Value, file: &str) -> ApiResult<Trajectory> {
    let a: DemoArrays =
        serde_json::from_value(v).map_err(|e| ApiError::bad(format!("request: \"demo\": {e}")))?;
    let d = a.y.first().map_or(0, Vec::len);
    if d == 0 {
        return Err(ApiError::bad(format!("{file}: no samples with positions")));
    }
    if a.t.len() != a.y.len() {
        return Err(ApiError::bad(format!(
            "{file}: {} time stamps but {} rows of positions",
            a.t.len(),
            a.y.len()
        )));
    }
    if let Some((k, row)) = a.y.iter().enumerate().find(|(_, r)| r.len() != d) {
        return Err(ApiError::bad(format!(
            "{file}: row {}: {} values, expected {d} (as in the first row)",
            k + 1,
            row.len()
        )));
    }
    let flat: Vec<f64> = a.y.into_iter().flatten().collect();
    let mut tr =
        Trajectory::new(a.t, flat, d).map_err(|e| ApiError::bad(format!("{file}: {e}")))?;
    tr.names = match a.names {
        Some(n) if n.len() == d => n,
        Some(n) => {
            return Err(ApiError::bad(format!(
                "{file}: {} names for {d} DOFs",
                n.len()
            )))
        }
        None => default_names(d),
    };
    // the names must survive a CSV round trip, as those of a file do
    let text = dmpkit::io::to_csv(&tr);
    dmpkit::io::parse_csv(file, &text).map_err(|e| ApiError::bad(e.to_string()))?;
    Ok(tr)
}

/// Largest `| |q| − 1 |` of a demonstration's quaternion row that is normalised rather
/// than refused: 10⁻² covers quaternions printed with three or more digits.
pub const NORM_TOLERANCE: f64 = 1e-2;

/// The 7 columns `p0, p1, p2, qw, qx, qy, qz` of a pose demonstration (the file `name`;
/// any column order, `dmp learn --kind cartesian`): three position columns and the unit
/// quaternion `qw, qx, qy, qz`, scalar first. Rows within [`NORM_TOLERANCE`] of unit norm
/// are normalised by the learner, others refused with their sample, time and columns.
pub fn pose_demo(name: &str, tr: &Trajectory) -> Result<Trajectory, String> {
    let find = |c: &str| tr.names.iter().position(|n| n == c);
    let mut quat = [0usize; 4];
    for (slot, c) in quat.iter_mut().zip(dmpkit::pose::QUATERNION_COLUMNS) {
        *slot = find(c).ok_or_else(|| {
            format!(
                "{name}: no column '{c}' (a Cartesian pose demonstration has t, three position \
                 columns and the unit quaternion qw, qx, qy, qz, scalar first)"
            )
        })?;
    }
    let position: Vec<usize> = (0..tr.dims()).filter(|j| !quat.contains(j)).collect();
    if position.len() != 3 {
        let names: Vec<&str> = position
            .iter()
            .filter_map(|&j| tr.names.get(j).map(String::as_str))
            .collect();
        return Err(format!(
            "{name}: a Cartesian pose demonstration has three position columns besides qw, qx, \
             qy, qz; found {} ({})",
            names.len(),
            names.join(", ")
        ));
    }
    if tr.yd.is_some() || tr.ydd.is_some() {
        return Err(format!(
            "{name}: derivative columns (<name>_d, <name>_dd) are not read for a Cartesian pose \
             demonstration; drop them"
        ));
    }
    let d = tr.dims();
    let order: Vec<usize> = position.iter().chain(&quat).copied().collect();
    let mut y = Vec::with_capacity(7 * tr.len());
    for (k, row) in tr.y.chunks_exact(d).enumerate() {
        let t = tr.t.get(k).copied().unwrap_or(f64::NAN);
        let get = |j: usize| row.get(j).copied().unwrap_or(f64::NAN);
        let q: Vec<f64> = quat.iter().map(|&j| get(j)).collect();
        let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
        if !(norm.is_finite() && (norm - 1.0).abs() <= NORM_TOLERANCE) {
            return Err(format!(
                "{name}: sample {} (t = {}), columns qw, qx, qy, qz: the quaternion ({}) has \
                 norm {} — not a unit quaternion (rows within {NORM_TOLERANCE} of unit norm \
                 are normalised, others refused)",
                k + 1,
                fmt_num(t),
                q.iter()
                    .map(|v| v.to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
                fmt_num(norm)
            ));
        }
        y.extend(order.iter().map(|&j| get(j)));
    }
    let mut names: Vec<String> = position
        .iter()
        .filter_map(|&j| tr.names.get(j).cloned())
        .collect();
    names.extend(
        dmpkit::pose::QUATERNION_COLUMNS
            .iter()
            .map(|s| s.to_string()),
    );
    Ok(Trajectory {
        names,
        t: tr.t.clone(),
        y,
        yd: None,
        ydd: None,
    })
}

/// A number as the command line prints it: six decimals, trailing zeros cut.
pub fn fmt_num(v: f64) -> String {
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

/// Bounds the work of learning: the samples on the learning grid times the DOFs.
fn check_demo_size(demo: &Trajectory, dt: f64, file: &str, limits: &Limits) -> ApiResult<()> {
    let grid = demo.duration() / dt + 1.0;
    let values = grid.max(demo.len() as f64) * demo.dims() as f64;
    if values.is_nan() || values > limits.max_demo_values as f64 {
        return Err(ApiError::too_large(format!(
            "{file}: {:.0} samples on the {dt} s grid × {} DOFs, more than this server learns \
             (at most {} values)",
            grid,
            demo.dims(),
            limits.max_demo_values
        )));
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// rollout

/// The rollout options of `POST /api/rollout`, `/api/rollout/csv`, `/api/animate` and a
/// learn request's `rollout`: the `dmp rollout` flags of the same names.
#[derive(Deserialize, Debug, Default)]
#[serde(deny_unknown_fields)]
struct RolloutFields {
    #[serde(default)]
    start: Option<Vec<f64>>,
    #[serde(default)]
    goal: Option<Vec<f64>>,
    #[serde(default)]
    tau: Option<f64>,
    #[serde(default)]
    dt: Option<f64>,
    #[serde(default)]
    duration: Option<f64>,
    #[serde(default)]
    amplitude: Option<Vec<f64>>,
    #[serde(default)]
    integrator: Option<String>,
    #[serde(default)]
    start_velocity: Option<Vec<f64>>,
    #[serde(default)]
    obstacle: Vec<Vec<f64>>,
    #[serde(default)]
    goal_at: Vec<GoalAtField>,
    #[serde(default)]
    goal_filter: Option<f64>,
    #[serde(default)]
    hold: Option<[f64; 2]>,
}

#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
struct GoalAtField {
    t: f64,
    goal: Vec<f64>,
}

/// What a rollout request answers.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Mode {
    /// The whole rollout as JSON with the forcing term and the kernels.
    Full,
    /// The rollout CSV exactly as `dmp rollout` writes it.
    Csv,
    /// The samples `from ..` up to time `until` (an animation frame).
    Frame { from: usize, until: f64 },
}

/// `POST /api/rollout`: the rollout of a model (its file text or object in `model`) with
/// the `dmp rollout` options, as JSON columns with the forcing term, the kernel
/// activations along the movement and the equivalent command line.
pub fn rollout(body: &[u8], limits: &Limits) -> ApiResult<Value> {
    let (model, name, m) = model_request(body, limits)?;
    run_primitive(&model, &name, m, limits, Mode::Full)
}

/// `POST /api/rollout/csv`: the rollout CSV, byte for byte what `dmp rollout` writes for
/// the same model file and options.
pub fn rollout_csv(body: &[u8], limits: &Limits) -> ApiResult<String> {
    let (model, name, m) = model_request(body, limits)?;
    match run_primitive(&model, &name, m, limits, Mode::Csv)? {
        Value::String(s) => Ok(s),
        _ => Err(ApiError::bad("rollout: no CSV produced")),
    }
}

/// `POST /api/animate`: one frame of a movement played in real time: the rollout with the
/// events so far (`goal_at`, `hold`), computed up to time `until` and answered from sample
/// `from` on. A movement is deterministic, so the frames of a run put together are the
/// rollout of its final request, which `dmp rollout` reproduces.
pub fn animate(body: &[u8], limits: &Limits) -> ApiResult<Value> {
    let (model, name, mut m) = model_request(body, limits)?;
    let from = match m.remove("from") {
        None | Some(Value::Null) => 0,
        Some(v) => v
            .as_u64()
            .and_then(|n| usize::try_from(n).ok())
            .ok_or_else(|| ApiError::bad("request: \"from\" must be a sample index ≥ 0"))?,
    };
    let until = match m.remove("until") {
        Some(v) => v
            .as_f64()
            .filter(|u| u.is_finite() && *u >= 0.0)
            .ok_or_else(|| ApiError::bad("request: \"until\" must be a time ≥ 0 in seconds"))?,
        None => return Err(ApiError::bad("request: \"until\" (s) is missing")),
    };
    run_primitive(&model, &name, m, limits, Mode::Frame { from, until })
}

/// Reads the model of a rollout request and returns it, its name for messages and the
/// remaining fields.
fn model_request(
    body: &[u8],
    limits: &Limits,
) -> ApiResult<(Primitive, String, Map<String, Value>)> {
    let mut m = object(body)?;
    let name = file_name(take_string(&mut m, "model_file")?, "model.json");
    let text = match m.remove("model") {
        Some(Value::String(s)) => s,
        Some(v @ Value::Object(_)) => v.to_string(),
        None | Some(Value::Null) => {
            return Err(ApiError::bad(
                "request: no \"model\" (the text of a model file, or its JSON object)",
            ))
        }
        Some(_) => {
            return Err(ApiError::bad(
                "request: \"model\" must be the text of a model file or its JSON object",
            ))
        }
    };
    let model = Primitive::from_json(&text).map_err(|e| match e {
        Error::Model(msg) => ApiError::bad(format!("{name}: {msg}")),
        other => ApiError::bad(format!("{name}: {other}")),
    })?;
    // a pose model integrates 6 DOFs: position and the orientation coordinates
    let dofs = model.as_joint().map_or(6, |m| m.names().len());
    if model.n_basis() > limits.max_kernels || dofs > limits.max_dofs {
        return Err(ApiError::too_large(format!(
            "{name}: {} kernels × {} DOFs, more than this server runs (at most {} kernels, {} DOFs)",
            model.n_basis(),
            dofs,
            limits.max_kernels,
            limits.max_dofs
        )));
    }
    Ok((model, name, m))
}

/// Checks a vector option against the model's DOFs (the command line's message).
/// `--amplitude` (and the API's `amplitude`) needs a DOF whose forcing term the amplitude
/// scales; the message is the command line's.
pub fn amplitude_applies(model: &Model) -> Result<(), &'static str> {
    if (0..model.names().len()).any(|j| model.amplitude_scaled(j)) {
        Ok(())
    } else {
        Err("--amplitude applies to rhythmic models and to discrete DOFs scaled by their amplitude (--scaling amplitude, or a DOF that ends where it starts)")
    }
}

/// The obstacle-avoidance term (eqs. 3.2–3.4) of `--obstacle` lists, each `d` coordinates
/// and an optional radius, for a model with `d` DOFs; `None` without obstacles. The
/// command line's and the API's checks and messages.
pub fn obstacle_term(
    model: &Model,
    d: usize,
    lists: &[&[f64]],
) -> Result<Option<ObstacleAvoidance>, String> {
    let mut obstacles = Vec::new();
    for v in lists {
        if !model.is_discrete() || !(d == 2 || d == 3) {
            return Err("--obstacle applies to discrete models with 2 or 3 DOFs".into());
        }
        if v.len() != d && v.len() != d + 1 {
            return Err(format!(
                "--obstacle: expected {d} coordinates and an optional radius, got {} values",
                v.len()
            ));
        }
        let mut center = [0.0; 3];
        for (c, &x) in center.iter_mut().zip(v.iter().take(d)) {
            *c = x;
        }
        // `v` has `d` or `d + 1` values
        let radius = v.get(d).copied().unwrap_or(0.0);
        if radius < 0.0 {
            return Err(format!("--obstacle: radius {radius} must be ≥ 0"));
        }
        obstacles.push(Obstacle { center, radius });
    }
    if obstacles.is_empty() {
        return Ok(None);
    }
    ObstacleAvoidance::new(d, obstacles)
        .map(Some)
        .map_err(|e| e.to_string())
}

/// Checks that each `--goal-at T:v,...` switch (`(T, goal)`) gives one value per DOF.
pub fn check_goal_at<'a>(
    switches: impl IntoIterator<Item = (f64, &'a [f64])>,
    names: &[String],
) -> Result<(), String> {
    let d = names.len();
    for (t, goal) in switches {
        if goal.len() != d {
            return Err(format!(
                "--goal-at {t}: expected {d} goal value{} (one per DOF: {}), got {}",
                if d == 1 { "" } else { "s" },
                names.join(", "),
                goal.len()
            ));
        }
    }
    Ok(())
}

/// The `--goal-at` switches of a rollout in time order, applied to the running state as
/// its time passes them: the goal filter's target moves (eq. 2.15), or the goal itself
/// when the filter is off. The command line's and the API's rollouts share it.
pub struct GoalSwitches {
    switches: Vec<(f64, Vec<f64>)>,
    next: usize,
    alpha_g: Option<f64>,
}

impl GoalSwitches {
    /// Switches `(T, goal)` in any order, with the goal filter gain `alpha_g`.
    pub fn new(switches: impl IntoIterator<Item = (f64, Vec<f64>)>, alpha_g: Option<f64>) -> Self {
        let mut switches: Vec<(f64, Vec<f64>)> = switches.into_iter().collect();
        switches.sort_by(|x, y| x.0.total_cmp(&y.0));
        GoalSwitches {
            switches,
            next: 0,
            alpha_g,
        }
    }
    /// Before step `k` at time `t`: sets the filter gain (step 0) and applies the
    /// switches due by `t`.
    pub fn apply(&mut self, k: usize, t: f64, st: &mut State) {
        if k == 0 {
            st.alpha_g = self.alpha_g;
        }
        while let Some((_, goal)) = self.switches.get(self.next).filter(|s| s.0 <= t + 1e-12) {
            st.goal_target.copy_from_slice(goal);
            if self.alpha_g.is_none() {
                st.goal.copy_from_slice(goal);
            }
            self.next += 1;
        }
    }
}

/// α_g of `--goal-filter` (eq. 2.15): the value given (0 = off), else α_z/2 = 12.5 when
/// the goal switches (`--goal-at`), else off.
pub fn goal_filter_gain(goal_filter: Option<f64>, switches: bool) -> Option<f64> {
    match goal_filter {
        Some(v) if v > 0.0 => Some(v),
        Some(_) => None,
        None if switches => Some(12.5),
        None => None,
    }
}

fn check_len(flag: &str, v: &Option<Vec<f64>>, names: &[String]) -> ApiResult<Option<Vec<f64>>> {
    match v {
        None => Ok(None),
        Some(v) if v.len() == names.len() => Ok(Some(v.clone())),
        Some(v) => {
            let n = names.len();
            Err(ApiError::bad(format!(
                "{flag}: expected {n} value{} (one per DOF: {}), got {}",
                if n == 1 { "" } else { "s" },
                names.join(", "),
                v.len()
            )))
        }
    }
}

/// The fields of a rollout request through the command line's flag parsers, and the
/// integrator they name.
fn rollout_fields(
    m: Map<String, Value>,
    limits: &Limits,
) -> ApiResult<(RolloutFields, Option<Integrator>)> {
    let a: RolloutFields = fields(m)?;
    if let Some(v) = a.tau {
        positive("--tau <S>", v)?;
    }
    if let Some(v) = a.dt {
        positive("--dt <S>", v)?;
    }
    if let Some(v) = a.duration {
        positive("--duration <S>", v)?;
    }
    if let Some(v) = a.goal_filter {
        nonnegative("--goal-filter <A>", v)?;
    }
    let integ = integrator(&a.integrator)?;
    if a.obstacle.len() > limits.max_events || a.goal_at.len() > limits.max_events {
        return Err(ApiError::too_large(format!(
            "request: {} obstacles and {} goal switches, more than this server takes (at most {} each)",
            a.obstacle.len(),
            a.goal_at.len(),
            limits.max_events
        )));
    }
    for g in &a.goal_at {
        if !(g.t.is_finite() && g.t >= 0.0) {
            return Err(invalid(
                "--goal-at <T:v,...>",
                format!("{}:{}", g.t, csv_values(&g.goal)),
                &format!("'{}' must be a finite number ≥ 0", g.t),
            ));
        }
        if g.goal.is_empty() {
            return Err(invalid(
                "--goal-at <T:v,...>",
                format!("{}:", g.t),
                "no goal values after ':'",
            ));
        }
    }
    if let Some([t0, t1]) = a.hold {
        let raw = format!("{t0}:{t1}");
        for v in [t0, t1] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invalid(
                    "--hold <T0:T1>",
                    &raw,
                    &format!("'{v}' must be a finite number ≥ 0"),
                ));
            }
        }
        if t1 <= t0 {
            return Err(invalid(
                "--hold <T0:T1>",
                &raw,
                &format!("the hold must end after it starts ({t0} … {t1})"),
            ));
        }
    }

    Ok((a, integ))
}

/// Checks the size of a rollout's answer before any work: `samples × d` values of the
/// `duration` (default `default_duration`) at step `dt_run`, up to the frame's end
/// (`Mode::Frame`), which the rollout's `duration` is cut to.
fn plan_rollout(
    mode: Mode,
    (dt_run, default_duration): (f64, f64),
    (d, per_sample): (usize, &str),
    duration: &mut Option<f64>,
    limits: &Limits,
) -> ApiResult<Plan> {
    let full_duration = duration.unwrap_or(default_duration);
    let computed = match mode {
        Mode::Frame { until, .. } => until.min(full_duration),
        Mode::Full | Mode::Csv => full_duration,
    };
    let samples = (computed / dt_run).round() + 1.0;
    if samples.is_nan() || samples * d as f64 > limits.max_rollout_values as f64 {
        return Err(ApiError::too_large(format!(
            "rollout: {samples:.0} samples × {d} {per_sample}, more than this server computes \
             (at most {} values; a longer --dt or a shorter --duration)",
            limits.max_rollout_values
        )));
    }
    let frame = match mode {
        Mode::Frame { from, until } => {
            let done = until >= full_duration;
            if !done {
                *duration = Some(until.max(dt_run));
            }
            Some((from, done))
        }
        Mode::Full | Mode::Csv => None,
    };
    Ok(Plan {
        full_duration,
        samples,
        frame,
    })
}

/// What [`plan_rollout`] found.
struct Plan {
    /// The whole movement's duration, s.
    full_duration: f64,
    /// Samples computed.
    samples: f64,
    /// For an animation frame: the first sample answered and whether the movement is done.
    frame: Option<(usize, bool)>,
}

/// The columns of a rollout answer, from sample `from` on (`names`: the position columns).
fn rollout_answer(
    names: &[String],
    kind: &str,
    dt_run: f64,
    full_duration: f64,
    tr: &Trajectory,
    from: usize,
) -> Value {
    let d = names.len();
    json!({
        "names": names,
        "kind": kind,
        "dt": dt_run,
        "duration": full_duration,
        "samples": tr.len(),
        "from": from,
        "t": tr.t.get(from..).unwrap_or(&[]),
        "y": columns(&tr.y, d, from),
        "yd": tr.yd.as_ref().map(|v| columns(v, d, from)),
        "ydd": tr.ydd.as_ref().map(|v| columns(v, d, from)),
    })
}

/// The rollout of either kind of primitive.
fn run_primitive(
    p: &Primitive,
    name: &str,
    m: Map<String, Value>,
    limits: &Limits,
    mode: Mode,
) -> ApiResult<Value> {
    let started = std::time::Instant::now();
    let (a, integ) = rollout_fields(m, limits)?;
    let mut out = match p {
        Primitive::Joint(model) => run_rollout(model, name, &a, integ, limits, mode),
        Primitive::Pose(model) => run_pose_rollout(model, name, &a, integ, limits, mode),
        other => Err(ApiError::bad(format!(
            "{name}: this server does not run a {} model",
            other.kind_name()
        ))),
    }?;
    put(
        &mut out,
        "compute_ms",
        json!(started.elapsed().as_secs_f64() * 1e3),
    );
    Ok(out)
}

/// A 7-value pose option `--{flag}` (`x,y,z,qw,qx,qy,qz`), with the command line's
/// message.
pub fn pose_option(flag: &'static str, v: Option<&[f64]>) -> Result<Option<Pose>, String> {
    v.map(|v| {
        Pose::from_slice(v, flag)
            .map_err(|e| format!("--{flag}: {e} (a pose is x,y,z,qw,qx,qy,qz)"))
    })
    .transpose()
}

/// `--amplitude` of a pose model: one value `r` for position and orientation alike.
pub fn pose_amplitude(v: Option<&[f64]>) -> Result<Option<f64>, String> {
    match v {
        None => Ok(None),
        Some([r]) => Ok(Some(*r)),
        Some(v) => Err(format!(
            "--amplitude: a pose model takes one amplitude r (position and orientation alike), \
             got {} values",
            v.len()
        )),
    }
}

/// The obstacle-avoidance term (eqs. 3.2–3.4) of a Cartesian pose model: `--obstacle`
/// lists of `x,y,z` and an optional radius, acting on the position; `None` without
/// obstacles. The command line's and the API's checks and messages.
pub fn pose_obstacle_term(lists: &[&[f64]]) -> Result<Option<ObstacleAvoidance>, String> {
    let mut obstacles = Vec::new();
    for v in lists {
        if !(v.len() == 3 || v.len() == 4) {
            return Err(format!(
                "--obstacle: expected x,y,z and an optional radius (it acts on the position), \
                 got {} values",
                v.len()
            ));
        }
        let center = [v.first(), v.get(1), v.get(2)].map(|c| c.copied().unwrap_or(0.0));
        let radius = v.get(3).copied().unwrap_or(0.0);
        if radius < 0.0 {
            return Err(format!("--obstacle: radius {radius} must be ≥ 0"));
        }
        obstacles.push(Obstacle { center, radius });
    }
    if obstacles.is_empty() {
        return Ok(None);
    }
    ObstacleAvoidance::new(3, obstacles)
        .map(Some)
        .map_err(|e| e.to_string())
}

/// The `--goal-at T:x,y,z,qw,qx,qy,qz` switches of a pose rollout in time order, applied
/// as its time passes them: the targets of the position goal filter (eq. 2.15) and of the
/// goal orientation's slerp move, or the goals themselves when the filter is off.
pub struct PoseGoalSwitches {
    switches: Vec<(f64, Pose)>,
    next: usize,
    alpha_g: Option<f64>,
}

impl PoseGoalSwitches {
    /// Switches `(T, pose)` in any order (7 values each), with the goal filter gain
    /// `alpha_g`; the command line's message for a bad pose.
    pub fn new<'a>(
        switches: impl IntoIterator<Item = (f64, &'a [f64])>,
        alpha_g: Option<f64>,
    ) -> Result<Self, String> {
        let mut parsed = Vec::new();
        for (t, goal) in switches {
            let p = Pose::from_slice(goal, "goal")
                .map_err(|e| format!("--goal-at {t}: {e} (a pose is x,y,z,qw,qx,qy,qz)"))?;
            parsed.push((t, p));
        }
        parsed.sort_by(|x, y| x.0.total_cmp(&y.0));
        Ok(PoseGoalSwitches {
            switches: parsed,
            next: 0,
            alpha_g,
        })
    }
    /// Before step `k` at time `t`: sets the filter gain (step 0) and applies the
    /// switches due by `t`.
    pub fn apply(&mut self, k: usize, t: f64, st: &mut PoseState) {
        if k == 0 {
            st.state.alpha_g = self.alpha_g;
        }
        while let Some((_, p)) = self.switches.get(self.next).filter(|s| s.0 <= t + 1e-12) {
            if let Some(g) = st.state.goal_target.get_mut(..3) {
                g.copy_from_slice(&p.position);
            }
            st.goal_orientation_target = p.orientation;
            if self.alpha_g.is_none() {
                if let Some(g) = st.state.goal.get_mut(..3) {
                    g.copy_from_slice(&p.position);
                }
                st.goal_orientation = p.orientation;
            }
            self.next += 1;
        }
    }
}

/// The events and coupling terms of `dmp rollout` on a Cartesian pose model
/// (docs/MODEL.md §14): obstacles and the held point mass act on the position (eqs.
/// 3.2–3.4, 3.8–3.11), goal switches move the goal pose through the goal filter (eq.
/// 2.15). The command line's and the API's pose rollouts are [`PoseEvents::rollout`].
pub struct PoseEvents {
    /// Obstacle avoidance on the position.
    pub avoid: Option<ObstacleAvoidance>,
    /// The held point mass (`--hold`), 3 DOFs.
    pub plant: Option<HeldPlant>,
    switches: PoseGoalSwitches,
}

impl PoseEvents {
    /// Checks and builds the events of a rollout with options `opts`: `goal_at` switches
    /// `(T, 7 values)`, `obstacles` (`x,y,z[,r]`), `goal_filter` (α_g of `--goal-filter`)
    /// and `hold` `(t0, t1)`; the command line's messages.
    pub fn new<'a>(
        model: &PoseModel,
        opts: &PoseRolloutOptions,
        goal_at: impl IntoIterator<Item = (f64, &'a [f64])>,
        obstacles: &[&[f64]],
        goal_filter: Option<f64>,
        hold: Option<(f64, f64)>,
    ) -> Result<Self, String> {
        let goal_at: Vec<(f64, &[f64])> = goal_at.into_iter().collect();
        let alpha_g = goal_filter_gain(goal_filter, !goal_at.is_empty());
        let switches = PoseGoalSwitches::new(goal_at, alpha_g)?;
        let avoid = pose_obstacle_term(obstacles)?;
        let start = opts.start.unwrap_or(model.poses().0);
        let plant = hold.map(|(t0, t1)| HeldPlant::new(&start.position, t0, t1));
        Ok(PoseEvents {
            avoid,
            plant,
            switches,
        })
    }

    /// The rollout with these events (stepped, [`PoseModel::rollout_with`]).
    pub fn rollout(
        &mut self,
        model: &PoseModel,
        opts: &PoseRolloutOptions,
    ) -> Result<PoseTrajectory, String> {
        let dt_run = opts.dt.unwrap_or(model.dt());
        let mut terms: Vec<&mut dyn CouplingTerm> = Vec::new();
        if let Some(o) = self.avoid.as_mut() {
            terms.push(o);
        }
        if let Some(p) = self.plant.as_mut() {
            terms.push(p);
        }
        let switches = &mut self.switches;
        model
            .rollout_with(opts, &mut terms, |k, st| {
                switches.apply(k, k as f64 * dt_run, st)
            })
            .map_err(|e| e.to_string())
    }
}

/// The rollout of a Cartesian pose model (docs/MODEL.md §14): start and goal are 7-vectors
/// `x,y,z,qw,qx,qy,qz`; the columns are those `dmp rollout` writes
/// ([`dmpkit::PoseTrajectory::columns`]) and the rollout is the command line's
/// ([`PoseEvents::rollout`]), with `--hold`'s columns `<name>_a`, `<name>_cmd` for the
/// position.
fn run_pose_rollout(
    model: &PoseModel,
    name: &str,
    a: &RolloutFields,
    integ: Option<Integrator>,
    limits: &Limits,
    mode: Mode,
) -> ApiResult<Value> {
    if a.start_velocity.is_some() {
        return Err(ApiError::bad(
            "--start-velocity does not apply to Cartesian pose models",
        ));
    }
    let mut opts = PoseRolloutOptions {
        dt: a.dt,
        duration: a.duration,
        start: pose_option("start", a.start.as_deref()).map_err(ApiError::bad)?,
        goal: pose_option("goal", a.goal.as_deref()).map_err(ApiError::bad)?,
        tau: a.tau,
        amplitude: pose_amplitude(a.amplitude.as_deref()).map_err(ApiError::bad)?,
        integrator: integ,
    };
    let lists: Vec<&[f64]> = a.obstacle.iter().map(Vec::as_slice).collect();
    let mut events = PoseEvents::new(
        model,
        &opts,
        a.goal_at.iter().map(|g| (g.t, g.goal.as_slice())),
        &lists,
        a.goal_filter,
        a.hold.map(|[t0, t1]| (t0, t1)),
    )
    .map_err(ApiError::bad)?;
    let names = model.columns();
    let position = model.position_names().to_vec();
    let dt_run = opts.dt.unwrap_or(model.dt());
    let Plan {
        full_duration,
        frame,
        ..
    } = plan_rollout(
        mode,
        (dt_run, model.default_duration(opts.tau)),
        (names.len(), "columns"),
        &mut opts.duration,
        limits,
    )?;
    let tr = events
        .rollout(model, &opts)
        .map_err(ApiError::bad)?
        .to_trajectory();
    if mode == Mode::Csv {
        return rollout_csv_text(&tr, events.plant.as_ref(), &position).map(Value::String);
    }
    let from = frame.map_or(0, |(f, _)| f.min(tr.len()));
    let mut out = rollout_answer(&names, model.kind_name(), dt_run, full_duration, &tr, from);
    if let Some(p) = &events.plant {
        put(
            &mut out,
            "actual",
            json!(held_columns(p, 3, from, tr.len())),
        );
    }
    match frame {
        Some((_, done)) => put(&mut out, "done", json!(done)),
        None => {
            let (start, goal) = model.poses();
            put(
                &mut out,
                "start",
                json!(opts.start.unwrap_or(start).to_array()),
            );
            put(
                &mut out,
                "goal",
                json!(opts.goal.unwrap_or(goal).to_array()),
            );
            put(&mut out, "tau", json!(opts.tau.unwrap_or(model.tau())));
            put(&mut out, "command", json!(rollout_command(name, a)));
        }
    }
    Ok(out)
}

/// The rollout CSV `dmp rollout` writes: with a held plant, its columns for the DOFs
/// `names` appended ([`held_csv`]).
fn rollout_csv_text(
    tr: &Trajectory,
    plant: Option<&HeldPlant>,
    names: &[String],
) -> ApiResult<String> {
    match plant {
        None => {
            tr.validate()
                .map_err(|e| ApiError::bad(format!("rollout.csv: not written: {e}")))?;
            Ok(dmpkit::io::to_csv(tr))
        }
        Some(p) => Ok(held_csv(tr, p, names)),
    }
}

/// The held point mass's position at samples `from .. samples` as `d` columns (the CSV's
/// `<name>_a` columns): sample `k` is the mass before step `k`, the last one after the
/// last step.
fn held_columns(p: &HeldPlant, d: usize, from: usize, samples: usize) -> Vec<Vec<f64>> {
    (0..d)
        .map(|j| {
            (from..samples)
                .map(|k| {
                    p.log
                        .get(k)
                        .and_then(|r| r.get(j))
                        .or(p.mass.y.get(j))
                        .copied()
                        .unwrap_or(f64::NAN)
                })
                .collect()
        })
        .collect()
}

/// The rollout of a joint-space model: `dmp rollout` with every option.
fn run_rollout(
    model: &Model,
    name: &str,
    a: &RolloutFields,
    integ: Option<Integrator>,
    limits: &Limits,
    mode: Mode,
) -> ApiResult<Value> {
    let names = model.names().to_vec();
    let start = check_len("--start", &a.start, &names)?;
    let goal = check_len("--goal", &a.goal, &names)?;
    let amplitude = check_len("--amplitude", &a.amplitude, &names)?;
    if amplitude.is_some() {
        amplitude_applies(model).map_err(ApiError::bad)?;
    }
    let start_velocity = check_len("--start-velocity", &a.start_velocity, &names)?;
    let d = names.len();
    let mut opts = RolloutOptions {
        dt: a.dt,
        duration: a.duration,
        start,
        goal,
        tau: a.tau,
        amplitude,
        integrator: integ,
        start_velocity,
    };
    let lists: Vec<&[f64]> = a.obstacle.iter().map(Vec::as_slice).collect();
    let mut avoid = obstacle_term(model, d, &lists).map_err(ApiError::bad)?;
    check_goal_at(a.goal_at.iter().map(|g| (g.t, g.goal.as_slice())), &names)
        .map_err(ApiError::bad)?;
    let start_y = opts.start.clone().unwrap_or_else(|| model.y0().to_vec());
    let mut plant = a.hold.map(|[t0, t1]| HeldPlant::new(&start_y, t0, t1));
    if plant.is_some() && matches!(model, Model::LocalFrame(_)) {
        return Err(ApiError::bad(
            "--hold needs a model in world coordinates, not a local frame",
        ));
    }
    let alpha_g = goal_filter_gain(a.goal_filter, !a.goal_at.is_empty());
    let dt_run = opts.dt.unwrap_or(model.dt());

    // the size of the answer, before any work
    let Plan {
        full_duration,
        samples,
        frame,
    } = plan_rollout(
        mode,
        (dt_run, model.default_duration(opts.tau)),
        (d, "DOFs"),
        &mut opts.duration,
        limits,
    )?;

    let mut switches = GoalSwitches::new(a.goal_at.iter().map(|g| (g.t, g.goal.clone())), alpha_g);
    let mut terms: Vec<&mut dyn CouplingTerm> = Vec::new();
    if let Some(o) = avoid.as_mut() {
        terms.push(o);
    }
    if let Some(p) = plant.as_mut() {
        terms.push(p);
    }
    let mut record = Record::default();
    let stride = match mode {
        Mode::Full => ((samples / DETAIL_POINTS as f64).ceil() as usize).max(1),
        Mode::Csv | Mode::Frame { .. } => 0,
    };
    let mut probe = if stride > 0 {
        probe_for(model, stride, &mut record)
    } else {
        None
    };
    let tr = model
        .rollout_with(&opts, &mut terms, |k, st| {
            if let Some(p) = probe.as_mut() {
                p(k, st);
            }
            switches.apply(k, k as f64 * dt_run, st);
        })
        .map_err(|e| ApiError::bad(e.to_string()))?;
    drop(terms);
    drop(probe);

    if mode == Mode::Csv {
        return rollout_csv_text(&tr, plant.as_ref(), &names).map(Value::String);
    }

    let from = frame.map_or(0, |(f, _)| f.min(tr.len()));
    let mut out = rollout_answer(&names, model.kind_name(), dt_run, full_duration, &tr, from);
    if let Some(p) = &plant {
        put(
            &mut out,
            "actual",
            json!(held_columns(p, d, from, tr.len())),
        );
    }
    match frame {
        Some((_, done)) => {
            put(&mut out, "done", json!(done));
        }
        None => {
            put(&mut out, "start", json!(start_y));
            put(
                &mut out,
                "goal",
                json!(opts.goal.clone().unwrap_or_else(|| model.goal().to_vec())),
            );
            put(&mut out, "tau", json!(opts.tau.unwrap_or(model.tau())));
            put(&mut out, "command", json!(rollout_command(name, a)));
            if !record.t.is_empty() {
                let f: Vec<Vec<f64>> = (0..d)
                    .map(|j| record.f.iter().skip(j).step_by(d).copied().collect())
                    .collect();
                put(
                    &mut out,
                    "forcing",
                    json!({ "t": record.t, "phase": record.phase, "f": f, "psi": record.psi }),
                );
            }
        }
    }
    Ok(out)
}

/// The `dmp rollout` command that writes the same CSV.
fn rollout_command(model_file: &str, a: &RolloutFields) -> String {
    let mut c = format!("dmp rollout {} -o rollout.csv", shell_word(model_file));
    let mut flag = |name: &str, value: String| {
        let _ = write!(c, " --{name} {}", shell_word(&value));
    };
    if let Some(v) = &a.start {
        flag("start", csv_values(v));
    }
    if let Some(v) = &a.goal {
        flag("goal", csv_values(v));
    }
    if let Some(v) = a.tau {
        flag("tau", format!("{v}"));
    }
    if let Some(v) = a.dt {
        flag("dt", format!("{v}"));
    }
    if let Some(v) = a.duration {
        flag("duration", format!("{v}"));
    }
    if let Some(v) = &a.amplitude {
        flag("amplitude", csv_values(v));
    }
    if let Some(v) = &a.integrator {
        flag("integrator", v.clone());
    }
    if let Some(v) = &a.start_velocity {
        flag("start-velocity", csv_values(v));
    }
    for o in &a.obstacle {
        flag("obstacle", csv_values(o));
    }
    for g in &a.goal_at {
        flag("goal-at", format!("{}:{}", g.t, csv_values(&g.goal)));
    }
    if let Some(v) = a.goal_filter {
        flag("goal-filter", format!("{v}"));
    }
    if let Some([t0, t1]) = a.hold {
        flag("hold", format!("{t0}:{t1}"));
    }
    c
}

/// Sample-major `P × D` values from sample `from` on as `D` columns.
fn columns(v: &[f64], d: usize, from: usize) -> Vec<Vec<f64>> {
    (0..d)
        .map(|j| {
            v.iter()
                .skip(from * d + j)
                .step_by(d.max(1))
                .copied()
                .collect()
        })
        .collect()
}

/// A demonstration as `{names, t, y: [column per DOF]}`.
fn columns_of(tr: &Trajectory) -> Value {
    json!({
        "names": tr.names,
        "t": tr.t,
        "y": columns(&tr.y, tr.dims(), 0),
    })
}

/// Points of the forcing term and kernel curves sent with a rollout (plots, not data).
const DETAIL_POINTS: usize = 200;

/// The forcing term and the kernel activations read from the running state every
/// `stride` samples (sample 0 included; the last sample has no step after it).
#[derive(Default)]
struct Record {
    t: Vec<f64>,
    phase: Vec<f64>,
    /// Sample-major forcing term per DOF (eq. 2.3 / 2.6, with the state's scale).
    f: Vec<f64>,
    /// Per kernel: its activation `Ψ_i` at each recorded sample, rounded to 10⁻⁴ (its
    /// peak is 1).
    psi: Vec<Vec<f64>>,
}

type Probe<'a> = Box<dyn FnMut(usize, &State) + 'a>;

fn probe_for<'a>(model: &'a Model, stride: usize, rec: &'a mut Record) -> Option<Probe<'a>> {
    fn make<'a, C: CanonicalSystem, B: Basis>(
        dmp: &'a Dmp<C, B>,
        stride: usize,
        rec: &'a mut Record,
    ) -> Probe<'a> {
        let n = dmp.basis().len();
        let d = dmp.dims();
        rec.psi = vec![Vec::new(); n];
        let mut psi = vec![0.0; n];
        let mut act = vec![0.0; n];
        let mut f = vec![0.0; d];
        Box::new(move |k, st| {
            if k % stride != 0 {
                return;
            }
            dmp.forcing(st.phase, st, &mut psi, &mut f);
            let phase = dmp.canonical().phase(st.phase);
            act.iter_mut().for_each(|v| *v = 0.0);
            dmp.basis().activations(phase, &mut act);
            rec.t.push(st.t);
            rec.phase.push(phase);
            rec.f.extend_from_slice(&f);
            // plot data: 10⁻⁴ of a kernel's peak is below a pixel
            for (col, &a) in rec.psi.iter_mut().zip(&act) {
                col.push((a * 1e4).round() / 1e4);
            }
        })
    }
    match model {
        Model::Discrete(d) => Some(make(d, stride, rec)),
        Model::Rhythmic(d) => Some(make(d, stride, rec)),
        Model::SecondOrder(d) => Some(make(d, stride, rec)),
        Model::Hopf(d) => Some(make(d, stride, rec)),
        Model::Fourier(d) => Some(make(d, stride, rec)),
        // rolled out in its own frame, without per-step hooks
        Model::LocalFrame(_) => None,
    }
}

/// The rollout CSV with the held point mass's columns `<name>_a` and `<name>_cmd`, as
/// `dmp rollout --hold` writes it (the command line writes it with this function).
pub fn held_csv(tr: &Trajectory, p: &HeldPlant, names: &[String]) -> String {
    let d = names.len();
    let mut text = String::new();
    for (i, line) in dmpkit::io::to_csv(tr).lines().enumerate() {
        text.push_str(line);
        if i == 0 {
            for n in names {
                let _ = write!(text, ",{n}_a");
            }
            for n in names {
                let _ = write!(text, ",{n}_cmd");
            }
        } else {
            let row = p.log.get(i - 1).or(p.log.last());
            let value = |k: usize| row.and_then(|r| r.get(k)).map_or(f64::NAN, |v| *v);
            for j in 0..d {
                let _ = write!(text, ",{}", value(j));
            }
            for j in 0..d {
                let _ = write!(text, ",{}", value(d + j));
            }
        }
        text.push('\n');
    }
    text
}

/// The holding experiment of `dmp rollout --hold` as one coupling term: a PD point mass
/// that follows the DMP and is blocked for `t0 ≤ t < t1`, fed back through [`Holding`]
/// (eqs. 3.8–3.11). Logs the mass position and PD command of every sample. The command
/// line's `--hold` uses it too.
pub struct HeldPlant {
    hold: Holding,
    mass: PointMass,
    t0: f64,
    t1: f64,
    log: Vec<Vec<f64>>,
}

impl HeldPlant {
    /// A point mass at `start`, blocked for `t0 ≤ t < t1`.
    pub fn new(start: &[f64], t0: f64, t1: f64) -> Self {
        let mut mass = PointMass::new(start);
        mass.command.iter_mut().for_each(|c| *c = 0.0);
        HeldPlant {
            hold: Holding::new(start),
            mass,
            t0,
            t1,
            log: Vec::new(),
        }
    }
}

impl CouplingTerm for HeldPlant {
    fn coupling(&mut self, cx: &dmpkit::coupling::Context<'_>, ct: &mut [f64]) -> f64 {
        self.hold.coupling(cx, ct)
    }
    fn tau_factor(&self, cx: &dmpkit::coupling::Context<'_>) -> f64 {
        self.hold.tau_factor(cx)
    }
    fn advance(&mut self, cx: &dmpkit::coupling::Context<'_>, dt: f64) {
        let mut row = self.mass.y.clone();
        row.extend_from_slice(&self.mass.command);
        self.log.push(row);
        let blocked = cx.t >= self.t0 && cx.t < self.t1;
        let _ = self.mass.step(dt, cx.y, cx.yd, blocked);
        self.hold.actual.copy_from_slice(&self.mass.y);
        self.hold.advance(cx, dt);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shell_words() {
        assert_eq!(shell_word("model.json"), "model.json");
        assert_eq!(shell_word("-0.5,1e-3"), "-0.5,1e-3");
        assert_eq!(shell_word("my model.json"), "'my model.json'");
        assert_eq!(shell_word("it's"), r"'it'\''s'");
    }

    #[test]
    fn columns_split_sample_major_values() {
        let v = [1.0, 10.0, 2.0, 20.0, 3.0, 30.0];
        assert_eq!(
            columns(&v, 2, 0),
            vec![vec![1.0, 2.0, 3.0], vec![10.0, 20.0, 30.0]]
        );
        assert_eq!(columns(&v, 2, 2), vec![vec![3.0], vec![30.0]]);
    }
}

//! Movements beyond one rollout at rest: `dmp rollout` under velocity and acceleration
//! limits (docs/MODEL.md §11) or ending in motion (§12), and `dmp sequence` (§13).

use std::io::Write as _;
use std::path::{Path, PathBuf};

use clap::Args;
use dmpkit::{FinalVelocityDmp, Limits, Model, RolloutOptions, Sequence, Trajectory};

use super::{check_len, fmt_num, load_model, parse_positive, parse_values, CliResult, Values};

/// The limit and final-velocity flags of `dmp rollout`.
#[derive(Args, Debug, Default)]
pub struct MotionFlags {
    /// Velocity limit per DOF, v,... (> 0): the phase slows so that no |ẏ| exceeds it and
    /// the path stays the unlimited one (temporal coupling, docs/MODEL.md §11). Cartesian
    /// pose models take six: x, y, z (m/s), then the angular wx, wy, wz (rad/s).
    #[arg(long, value_name = "v,...", value_parser = parse_values, allow_hyphen_values = true)]
    pub max_velocity: Option<Values>,
    /// Acceleration limit per DOF, a,... (> 0), as --max-velocity.
    #[arg(long, value_name = "a,...", value_parser = parse_values, allow_hyphen_values = true)]
    pub max_acceleration: Option<Values>,
    /// Discrete models: reach the goal at t = τ with this velocity per DOF (moving goal,
    /// docs/MODEL.md §12; 0 = the ordinary DMP).
    #[arg(long, value_name = "v,...", value_parser = parse_values, allow_hyphen_values = true)]
    pub goal_velocity: Option<Values>,
}

impl MotionFlags {
    /// Whether any flag is given.
    pub fn any(&self) -> bool {
        self.max_velocity.is_some()
            || self.max_acceleration.is_some()
            || self.goal_velocity.is_some()
    }
}

fn write_csv(out: &Path, tr: &Trajectory) -> CliResult<()> {
    dmpkit::io::write_csv(out, tr).map_err(|e| e.to_string())
}

/// The one-line summary of a written trajectory: what, DOFs, samples, duration, end.
pub fn summary(what: &str, tr: &Trajectory, out: &Path) -> String {
    let d = tr.dims();
    let end: Vec<String> = tr
        .position(tr.len().saturating_sub(1))
        .iter()
        .map(|v| format!("{v:.6}"))
        .collect();
    format!(
        "{what}: {d} DOF{}, {} samples, t = 0 … {} s, final y = [{}] -> {}",
        if d == 1 { "" } else { "s" },
        tr.len(),
        fmt_num(tr.duration()),
        end.join(", "),
        out.display()
    )
}

fn said(what: &str, tr: &Trajectory, out: &Path) {
    let _ = writeln!(std::io::stdout().lock(), "{}", summary(what, tr, out));
}

/// `dmp rollout` with limits or a goal velocity, the limits with an obstacle avoidance
/// term if given (the other coupling flags are refused by the caller).
pub fn rollout(
    model: &Model,
    opts: &RolloutOptions,
    f: &MotionFlags,
    out: &Path,
    avoid: Option<&mut dmpkit::coupling::ObstacleAvoidance>,
) -> CliResult<()> {
    let names = model.names().to_vec();
    let v = check_len("--max-velocity", &f.max_velocity, &names)?;
    let a = check_len("--max-acceleration", &f.max_acceleration, &names)?;
    let gd = check_len("--goal-velocity", &f.goal_velocity, &names)?;
    if let Some(gd) = gd {
        if v.is_some() || a.is_some() {
            return Err(
                "--goal-velocity does not combine with --max-velocity/--max-acceleration".into(),
            );
        }
        let tr = match model {
            Model::Discrete(d) => d.rollout_moving_goal(opts, &gd),
            Model::SecondOrder(d) => d.rollout_moving_goal(opts, &gd),
            _ => {
                return Err(
                    "--goal-velocity applies to discrete models in world coordinates".into(),
                )
            }
        }
        .map_err(|e| e.to_string())?;
        write_csv(out, &tr)?;
        said(
            &format!("{} rollout ending in motion", model.kind_name()),
            &tr,
            out,
        );
        return Ok(());
    }
    let dt = opts.dt.unwrap_or(model.dt());
    let mut limits = Limits::new(
        names.len(),
        v.unwrap_or_default(),
        a.unwrap_or_default(),
        dt,
    )
    .map_err(|e| format!("--max-velocity/--max-acceleration: {e}"))?;
    let run = match (avoid, model) {
        (None, _) => model.rollout_limited(opts, &mut limits),
        // the caller lets obstacles through for discrete models only
        (Some(a), Model::Discrete(d)) => d.rollout_limited(opts, &mut limits, &mut [a]),
        (Some(a), Model::SecondOrder(d)) => d.rollout_limited(opts, &mut limits, &mut [a]),
        (Some(_), _) => {
            return Err("--obstacle applies to discrete models in world coordinates".into())
        }
    }
    .map_err(|e| e.to_string())?;
    write_csv(out, &run.trajectory)?;
    let nominal = run.nominal_time.last().copied().unwrap_or(0.0);
    said(
        &format!(
            "{} rollout under limits (nominal {} s)",
            model.kind_name(),
            fmt_num(nominal)
        ),
        &run.trajectory,
        out,
    );
    Ok(())
}

/// `dmp learn --final-velocity`: a [`FinalVelocityDmp`] (docs/MODEL.md §12) and its summary
/// with the stored final velocity.
pub(crate) fn learn_final_velocity(
    a: &super::LearnArgs,
    demos: &[Trajectory],
    opts: &dmpkit::LearnOptions,
    cleaning: &[String],
) -> CliResult<()> {
    let fv = FinalVelocityDmp::learn(demos, opts).map_err(|e| e.to_string())?;
    let replay = fv.rollout(&RolloutOptions::default(), None).map_err(|e| {
        format!(
            "{}: not written: the default rollout of the learned model fails: {e}",
            a.out.display()
        )
    })?;
    let first = demos.first().ok_or("no demonstration given")?;
    let err = super::rmse_common(first, &replay);
    let report = dmpkit::report::FitReport::of_learning(first, &replay, opts).ok();
    std::fs::write(&a.out, fv.to_json() + "\n")
        .map_err(|e| format!("{}: cannot write: {e}", a.out.display()))?;
    for c in cleaning {
        let _ = writeln!(std::io::stdout().lock(), "{c}");
    }
    let line = super::summary(
        &Model::Discrete(fv.dmp().clone()),
        err,
        report.as_ref(),
        &a.out,
    );
    let gd: Vec<String> = fv.goal_velocity().iter().map(|v| fmt_num(*v)).collect();
    let line = line.replacen(
        " model:",
        &format!(" model, final velocity ġ = [{}] (eq. 12.1):", gd.join(", ")),
        1,
    );
    let _ = writeln!(std::io::stdout().lock(), "{line}");
    Ok(())
}

/// `dmp rollout` of a model with a final velocity: it passes its goal at `t = τ` with the
/// stored `ġ`, or with `--goal-velocity` (zeros: at rest, where the limits apply too).
pub(crate) fn rollout_final_velocity(a: &super::RolloutArgs, text: &str) -> CliResult<()> {
    let fv = FinalVelocityDmp::from_json(text).map_err(|e| super::model_error(&a.model, e))?;
    if !a.obstacle.is_empty() || !a.goal_at.is_empty() || a.hold.is_some() {
        return Err(
            "a model with a final velocity takes no --obstacle, --goal-at or --hold".into(),
        );
    }
    if a.amplitude.is_some() {
        return Err("--amplitude applies to amplitude-scaled models".into());
    }
    let names = fv.dmp().names().to_vec();
    let opts = RolloutOptions {
        dt: a.dt,
        duration: a.duration,
        start: check_len("--start", &a.start, &names)?,
        goal: check_len("--goal", &a.goal, &names)?,
        tau: a.tau,
        amplitude: None,
        integrator: a.integrator.map(Into::into),
        start_velocity: check_len("--start-velocity", &a.start_velocity, &names)?,
    };
    let f = &a.motion;
    let gd = check_len("--goal-velocity", &f.goal_velocity, &names)?
        .unwrap_or_else(|| fv.goal_velocity().to_vec());
    if f.max_velocity.is_some() || f.max_acceleration.is_some() {
        if gd.iter().any(|v| *v != 0.0) {
            return Err(
                "--max-velocity/--max-acceleration with a final velocity: the model \
                        keeps one, pass --goal-velocity 0,... to end at rest under the limits"
                    .into(),
            );
        }
        let model = Model::Discrete(fv.dmp().clone());
        return rollout(
            &model,
            &fv.options(&opts),
            &MotionFlags {
                goal_velocity: None,
                max_velocity: f.max_velocity.clone(),
                max_acceleration: f.max_acceleration.clone(),
            },
            &a.out,
            None,
        );
    }
    let tr = fv.rollout(&opts, Some(&gd)).map_err(|e| e.to_string())?;
    write_csv(&a.out, &tr)?;
    let shown: Vec<String> = gd.iter().map(|v| fmt_num(*v)).collect();
    said(
        &format!(
            "discrete rollout ending in motion (ġ = [{}])",
            shown.join(", ")
        ),
        &tr,
        &a.out,
    );
    Ok(())
}

/// `--goal I:v,...`
fn parse_segment_goal(s: &str) -> Result<(usize, Vec<f64>), String> {
    let (i, v) = s
        .split_once(':')
        .ok_or("expected I:v,... (segment index from 0, then its goal)")?;
    let i = i
        .trim()
        .parse::<usize>()
        .map_err(|_| format!("'{i}' is not a segment index (0, 1, …)"))?;
    Ok((i, parse_values(v)?.0))
}

/// Arguments of `dmp sequence`.
#[derive(Args, Debug)]
pub struct SequenceArgs {
    /// Model JSON files of discrete primitives, run in this order without stopping.
    #[arg(value_name = "MODEL.json", required = true)]
    pub models: Vec<PathBuf>,
    /// CSV file to write (columns t, names, names_d, names_dd).
    #[arg(short, long, value_name = "OUT.csv")]
    pub out: PathBuf,
    /// Goal of segment I (from 0): I:v,...; repeatable (default: each model's goal).
    #[arg(long, value_name = "I:v,...", value_parser = parse_segment_goal, allow_hyphen_values = true)]
    pub goal: Vec<(usize, Vec<f64>)>,
    /// Start position, one value per DOF (default: the first model's start).
    #[arg(long, value_name = "v,...", value_parser = parse_values, allow_hyphen_values = true)]
    pub start: Option<Values>,
    /// Integration step in seconds (default: the first model's).
    #[arg(long, value_name = "S", value_parser = parse_positive, allow_hyphen_values = true)]
    pub dt: Option<f64>,
    /// Stop between the primitives instead (each comes to rest), for comparison.
    #[arg(long)]
    pub stops: bool,
}

/// `dmp sequence`.
pub fn sequence(a: &SequenceArgs) -> CliResult<()> {
    let mut dmps = Vec::with_capacity(a.models.len());
    for path in &a.models {
        match load_model(path)? {
            Model::Discrete(d) => dmps.push(d),
            other => {
                return Err(format!(
                    "{}: a sequence takes discrete models, not {}",
                    path.display(),
                    other.kind_name()
                ))
            }
        }
    }
    let dims: Vec<usize> = dmps.iter().map(|d| d.dims()).collect();
    if let Some(i) = dims.iter().position(|&d| Some(&d) != dims.first()) {
        return Err(format!(
            "{}: {} DOF(s), but {} has {}: the primitives of a sequence share their DOFs",
            a.models
                .get(i)
                .map_or(String::new(), |p| p.display().to_string()),
            dims.get(i).copied().unwrap_or(0),
            a.models
                .first()
                .map_or(String::new(), |p| p.display().to_string()),
            dims.first().copied().unwrap_or(0),
        ));
    }
    let mut seq = Sequence::new(dmps).map_err(|e| e.to_string())?;
    let names = seq
        .goal(0)
        .map(|g| {
            (0..g.len())
                .map(|j| format!("y{}", j + 1))
                .collect::<Vec<_>>()
        })
        .unwrap_or_default();
    for (i, g) in &a.goal {
        if *i >= seq.len() {
            return Err(format!(
                "--goal {i}: the sequence has segments 0 … {}",
                seq.len() - 1
            ));
        }
        seq.set_goal(*i, g)
            .map_err(|e| format!("--goal {i}: {e}"))?;
    }
    let start = check_len("--start", &a.start, &names)?;
    let tr = if a.stops {
        seq.rollout_with_stops(start.as_deref(), a.dt)
    } else {
        seq.rollout(start.as_deref(), a.dt)
    }
    .map_err(|e| e.to_string())?;
    write_csv(&a.out, &tr)?;
    said(
        &format!(
            "sequence of {} primitives{}",
            seq.len(),
            if a.stops { " with stops" } else { "" }
        ),
        &tr,
        &a.out,
    );
    Ok(())
}

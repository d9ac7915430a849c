//! `dmp learn --kind cartesian|cartesian-rhythmic` and `dmp rollout` of a pose model
//! (docs/MODEL.md §14).
//!
//! A pose demonstration has a column `t`, three position columns (any names) and the unit
//! quaternion in columns named `qw`, `qx`, `qy`, `qz` (scalar first; any column order).
//! Quaternion rows are normalised when their norm is within
//! [`dmpkit_serve::api::NORM_TOLERANCE`] of 1 (the rounding of printed values); a row
//! farther from unit, zero or not finite is refused with its sample, time and columns
//! (`dmpkit_serve::api::pose_demo`, which `dmp serve` shares).

use std::fmt::Write as _;
use std::path::Path;

use dmpkit::coupling::CouplingTerm;
use dmpkit::model::{Kind, PoseModel};
use dmpkit::pose::{PoseRolloutOptions, PoseTrajectory, ANGULAR_COLUMNS};
use dmpkit::{Limits, Trajectory};

use dmpkit_serve::api::{pose_amplitude, pose_demo, pose_option, PoseEvents};

use crate::{
    fmt_num, write_rollout, CanonicalArg, CliResult, KindArg, LearnArgs, RolloutArgs, Values,
};

/// Prints a line on stdout; a closed stdout is not an error.
fn say(line: &str) {
    use std::io::Write as _;
    let _ = writeln!(std::io::stdout().lock(), "{line}");
}

/// The model kind of `dmp learn --kind cartesian|cartesian-rhythmic`, after the checks of
/// the flags that do not apply to poses.
pub fn kind(a: &LearnArgs, canonical: CanonicalArg) -> CliResult<Kind> {
    let rhythmic = a.kind == KindArg::CartesianRhythmic;
    let wanted = if rhythmic {
        CanonicalArg::Phase
    } else {
        CanonicalArg::Exponential
    };
    if canonical != wanted {
        return Err(format!(
            "--kind {}: the canonical system is {} (pose DMPs have no other)",
            if rhythmic {
                "cartesian-rhythmic"
            } else {
                "cartesian"
            },
            if rhythmic { "phase" } else { "exponential" }
        ));
    }
    if a.local_frame || a.fourier {
        return Err("--local-frame and --fourier do not apply to Cartesian pose models".into());
    }
    if a.final_velocity {
        return Err(
            "--final-velocity applies to discrete joint-space models, not to Cartesian pose models"
                .into(),
        );
    }
    Ok(if rhythmic {
        Kind::CartesianRhythmic
    } else {
        Kind::Cartesian
    })
}

/// The demonstrations as 7-column pose demonstrations `p0, p1, p2, qw, qx, qy, qz`.
pub fn demos(a: &LearnArgs, demos: &[Trajectory]) -> CliResult<Vec<Trajectory>> {
    a.demos
        .iter()
        .zip(demos)
        .map(|(p, d)| pose_demo(&p.display().to_string(), d))
        .collect()
}

/// Writes a learned pose model and prints its summary line (`pose_demos` as [`demos`]
/// returned them).
pub fn learned(
    a: &LearnArgs,
    model: &PoseModel,
    pose_demos: &[Trajectory],
    cleaning: &[String],
) -> CliResult<()> {
    let first = pose_demos.first().ok_or("no demonstration given")?;
    let err = model.reproduction_error(first).map_err(|e| {
        format!(
            "{}: not written: the default rollout of the learned model fails: {e}",
            a.out.display()
        )
    })?;
    std::fs::write(&a.out, model.to_json() + "\n")
        .map_err(|e| format!("{}: cannot write: {e}", a.out.display()))?;
    for c in cleaning {
        say(c);
    }
    let mut s = format!(
        "{} model: position ({}) + orientation (qw, qx, qy, qz), {} kernels, tau = {:.6} s",
        model.kind_name(),
        model.position_names().join(", "),
        model.n_basis(),
        model.tau()
    );
    if let Some(p) = model.period() {
        let _ = write!(s, ", period = {p:.6} s");
    }
    let _ = write!(
        s,
        ", reproduction vs demo 1: position RMSE = {:.3e}, orientation RMSE = {:.3e} rad (max \
         {:.3e} rad) -> {}",
        err.position,
        err.orientation,
        err.orientation_max,
        a.out.display()
    );
    say(&s);
    Ok(())
}

/// The values of a vector flag.
fn values(v: &Option<Values>) -> Option<&[f64]> {
    v.as_ref().map(|Values(v)| v.as_slice())
}

/// `dmp rollout` of a pose model.
pub fn rollout(a: &RolloutArgs, model: &PoseModel) -> CliResult<()> {
    if a.start_velocity.is_some() {
        return Err("--start-velocity does not apply to Cartesian pose models".into());
    }
    if a.motion.goal_velocity.is_some() {
        return Err(
            "--goal-velocity applies to discrete joint-space models, not to Cartesian pose models"
                .into(),
        );
    }
    let limited = a.motion.max_velocity.is_some() || a.motion.max_acceleration.is_some();
    if limited && (!a.goal_at.is_empty() || a.hold.is_some()) {
        return Err("--max-velocity and --max-acceleration do not combine with --goal-at or --hold: the limits plan the slowing-down along the movement as it would run without them (docs/MODEL.md §11)".into());
    }
    let amplitude = pose_amplitude(values(&a.amplitude))?;
    let opts = PoseRolloutOptions {
        dt: a.dt,
        duration: a.duration,
        start: pose_option("start", values(&a.start))?,
        goal: pose_option("goal", values(&a.goal))?,
        tau: a.tau,
        amplitude,
        integrator: a.integrator.map(Into::into),
    };
    let lists: Vec<&[f64]> = a.obstacle.iter().map(|Values(v)| v.as_slice()).collect();
    let mut events = PoseEvents::new(
        model,
        &opts,
        a.goal_at.iter().map(|g| (g.t, g.goal.as_slice())),
        &lists,
        a.goal_filter,
        a.hold,
    )?;
    let dt_run = opts.dt.unwrap_or(model.dt());
    if limited {
        let six =
            |flag: &str, v: &Option<Values>| -> CliResult<Vec<f64>> {
                match v {
                    None => Ok(Vec::new()),
                    Some(Values(v)) if v.len() == 6 => Ok(v.clone()),
                    Some(Values(v)) => Err(format!(
                    "--{flag}: a pose model takes 6 values (x, y, z per axis, then wx, wy, wz of \
                     the angular {}), got {}",
                    if flag == "max-velocity" { "velocity" } else { "acceleration" },
                    v.len()
                )),
                }
            };
        let mut limits = Limits::new(
            6,
            six("max-velocity", &a.motion.max_velocity)?,
            six("max-acceleration", &a.motion.max_acceleration)?,
            dt_run,
        )
        .map_err(|e| format!("--max-velocity/--max-acceleration: {e}"))?;
        let mut others: Vec<&mut dyn CouplingTerm> = Vec::new();
        if let Some(av) = events.avoid.as_mut() {
            others.push(av);
        }
        let run = model
            .rollout_limited(&opts, &mut limits, &mut others)
            .map_err(|e| e.to_string())?;
        let tr = run.trajectory;
        let names = model.position_names().to_vec();
        write_rollout(&a.out, &tr.to_trajectory(), None, &names)?;
        say(&rollout_summary(model, &tr, &a.out));
        return Ok(());
    }
    let tr = events.rollout(model, &opts)?;
    let names = model.position_names().to_vec();
    write_rollout(&a.out, &tr.to_trajectory(), events.plant.as_ref(), &names)?;
    say(&rollout_summary(model, &tr, &a.out));
    Ok(())
}

fn rollout_summary(model: &PoseModel, tr: &PoseTrajectory, out: &Path) -> String {
    let last = tr.len().saturating_sub(1);
    let p = tr.position.get(3 * last..3 * last + 3).unwrap_or(&[]);
    let q = tr.quaternion(last).to_array();
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:.6}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "{} rollout: {} samples, t = 0 … {} s, final position = [{}], final orientation \
         (qw, qx, qy, qz) = [{}]; columns t, {}, qw..qz, velocity, acceleration, {}, {}_d -> {}",
        model.kind_name(),
        tr.len(),
        fmt_num(tr.t.last().copied().unwrap_or(0.0)),
        list(p),
        list(&q),
        model.position_names().join(", "),
        ANGULAR_COLUMNS.join(", "),
        ANGULAR_COLUMNS.join("_d, "),
        out.display()
    )
}

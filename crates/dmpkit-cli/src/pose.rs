//! `dmp learn --kind cartesian|cartesian-rhythmic` and `dmp rollout` of a pose model
//! (docs/MODEL.md §14).
//!
//! A pose demonstration has a column `t`, three position columns (any names) and the unit
//! quaternion in columns named `qw`, `qx`, `qy`, `qz` (scalar first; any column order).
//! Quaternion rows are normalised when their norm is within [`NORM_TOLERANCE`] of 1 (the
//! rounding of printed values); a row farther from unit, zero or not finite is refused
//! with its sample, time and columns.

use std::fmt::Write as _;
use std::path::Path;

use dmpkit::coupling::{CouplingTerm, Obstacle, ObstacleAvoidance};
use dmpkit::model::{Kind, PoseModel};
use dmpkit::pose::{Pose, PoseRolloutOptions, PoseTrajectory, ANGULAR_COLUMNS, QUATERNION_COLUMNS};
use dmpkit::{Limits, Trajectory};

use crate::{
    coupling_terms, fmt_num, goal_filter_gain, write_rollout, CanonicalArg, CliResult, HeldPlant,
    KindArg, LearnArgs, RolloutArgs, Values,
};

/// Prints a line on stdout; a closed stdout is not an error.
fn say(line: &str) {
    use std::io::Write as _;
    let _ = writeln!(std::io::stdout().lock(), "{line}");
}

/// Largest `| |q| − 1 |` of a demonstration's quaternion row that is normalised rather
/// than refused: 10⁻² covers quaternions printed with three or more digits.
pub const NORM_TOLERANCE: f64 = 1e-2;

/// The 7 columns `p0, p1, p2, qw, qx, qy, qz` of a pose demonstration read from `path`.
fn pose_columns(path: &Path, tr: &Trajectory) -> CliResult<Trajectory> {
    let name = path.display();
    let find = |c: &str| tr.names.iter().position(|n| n == c);
    let mut quat = [0usize; 4];
    for (slot, c) in quat.iter_mut().zip(QUATERNION_COLUMNS) {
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
    names.extend(QUATERNION_COLUMNS.iter().map(|s| s.to_string()));
    Ok(Trajectory {
        names,
        t: tr.t.clone(),
        y,
        yd: None,
        ydd: None,
    })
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
        .map(|(p, d)| pose_columns(p, d))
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
    let err = match model {
        PoseModel::Discrete(m) => m.reproduction_error(first),
        PoseModel::Rhythmic(m) => m.reproduction_error(first),
    }
    .map_err(|e| {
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

/// A 7-value pose flag.
fn pose_flag(flag: &'static str, v: &Option<Values>) -> CliResult<Option<Pose>> {
    match v {
        None => Ok(None),
        Some(Values(v)) => Pose::from_slice(v, flag)
            .map(Some)
            .map_err(|e| format!("--{flag}: {e} (a pose is x,y,z,qw,qx,qy,qz)")),
    }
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
    let amplitude = match &a.amplitude {
        None => None,
        Some(Values(v)) => match v.as_slice() {
            [r] => Some(*r),
            _ => {
                return Err(format!(
                    "--amplitude: a pose model takes one amplitude r (position and orientation \
                     alike), got {} values",
                    v.len()
                ))
            }
        },
    };
    let opts = PoseRolloutOptions {
        dt: a.dt,
        duration: a.duration,
        start: pose_flag("start", &a.start)?,
        goal: pose_flag("goal", &a.goal)?,
        tau: a.tau,
        amplitude,
        integrator: a.integrator.map(Into::into),
    };
    let mut switches = Vec::new();
    for g in &a.goal_at {
        let p = Pose::from_slice(&g.goal, "goal")
            .map_err(|e| format!("--goal-at {}: {e} (a pose is x,y,z,qw,qx,qy,qz)", g.t))?;
        switches.push((g.t, p));
    }
    switches.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut obstacles = Vec::new();
    for Values(v) in &a.obstacle {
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
    let mut avoid = if obstacles.is_empty() {
        None
    } else {
        Some(ObstacleAvoidance::new(3, obstacles).map_err(|e| e.to_string())?)
    };
    let (start_pose, _) = model.poses();
    let start = opts.start.unwrap_or(start_pose);
    let mut plant = a
        .hold
        .map(|(t0, t1)| HeldPlant::new(&start.position, t0, t1));
    let alpha_g = goal_filter_gain(a);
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
        if let Some(av) = avoid.as_mut() {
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
    let mut terms = coupling_terms(&mut avoid, &mut plant);
    let mut next = 0;
    let tr = model
        .rollout_with(&opts, &mut terms, |k, st| {
            if k == 0 {
                st.state.alpha_g = alpha_g;
            }
            let t = k as f64 * dt_run;
            while let Some((_, p)) = switches.get(next).filter(|s| s.0 <= t + 1e-12) {
                if let Some(g) = st.state.goal_target.get_mut(..3) {
                    g.copy_from_slice(&p.position);
                }
                st.goal_orientation_target = p.orientation;
                if alpha_g.is_none() {
                    if let Some(g) = st.state.goal.get_mut(..3) {
                        g.copy_from_slice(&p.position);
                    }
                    st.goal_orientation = p.orientation;
                }
                next += 1;
            }
        })
        .map_err(|e| e.to_string())?;
    drop(terms);
    let names = model.position_names().to_vec();
    write_rollout(&a.out, &tr.to_trajectory(), plant.as_ref(), &names)?;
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

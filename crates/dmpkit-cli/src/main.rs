//! `dmp` — learn, replay and demonstrate Dynamical Movement Primitives from the command
//! line (Ijspeert et al. 2013, via the `dmpkit` library).
//!
//! ```text
//! dmp learn DEMO.csv... -o MODEL.json [--kind discrete|rhythmic|cartesian|cartesian-rhythmic]
//!           [--basis N] [--dt S]
//!           [--trim] [--regression least-squares|lwr] [--ridge R] [--overlap O]
//!           [--integrator exponential|euler|rk4] [--paper] [--no-rest-kernel] [--final-velocity]
//! dmp rollout MODEL.json -o OUT.csv [--start v,...] [--goal v,...] [--tau S] [--dt S]
//!           [--duration S] [--amplitude v,...] [--start-velocity v,...]
//!           [--integrator exponential|euler|rk4]
//!           [--max-velocity v,...] [--max-acceleration a,...] [--goal-velocity v,...]
//! dmp sequence A.json B.json ... -o OUT.csv [--goal I:v,...] [--start v,...] [--stops]
//! dmp demo [--out DIR]
//! dmp recognize (--data DIR | --lasa) [--feature weights|gated|forcing] [--baseline dtw] [--json OUT]
//! dmp plot ROLLOUT.csv [--demo DEMO.csv] -o FIG.png|FIG.svg
//! dmp figures --out DIR
//! dmp serve [--port N] [--bind ADDR] [--open]
//! ```
//!
//! * `learn` reads one or more demonstrations (CSV with a column `t` and one column per
//!   DOF, optional `<name>_d`/`<name>_dd` derivative columns), pools them into one model,
//!   writes the model JSON and prints one summary line (kind, DOFs, kernels, τ, period for
//!   rhythmic models, and the RMSE of a default rollout against the first demonstration)
//!   and the reproduction error of position, velocity and acceleration relative to each
//!   DOF's range; a fit whose position error exceeds 2 % of a range gets a warning on
//!   stderr with what to try (the exit status stays 0).
//! * `rollout` integrates a model file with optional new start, goal, τ, amplitude, step
//!   and duration and writes `t, names, names_d, names_dd` as CSV.
//! * Cartesian pose models (`--kind cartesian`, `cartesian-rhythmic`; `pose.rs`): the CSV
//!   has `t`, three position columns and `qw, qx, qy, qz`; a pose rollout takes 7-value
//!   `--start`/`--goal` and writes the orientation and angular velocity/acceleration too.
//! * `demo` regenerates the paper's Figure 1 (discrete) and Figure 3 (rhythmic) examples
//!   from bundled synthetic data, replays them with new goals, time scales and amplitude,
//!   writes every demo, model and rollout into a directory and prints a summary table.
//!
//! Every failure prints exactly one line `error: <message>` on stderr and exits with
//! status 1 (command-line usage errors detected by the parser exit with status 2).

// No unwrap/expect/panic on any path of the binary: every failure is a one-line error.
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
// No indexing that could panic, in every module of the binary (unit tests may index).
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

mod motion;
mod plot;
mod pose;
mod recognize;

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand, ValueEnum};
use dmpkit::coupling::{CouplingTerm, ObstacleAvoidance};
use dmpkit::model::Kind;
use dmpkit::{
    DiscreteDmp, Error, ForcingScale, Integrator, LearnOptions, Model, Primitive, RhythmicDmp,
    RolloutOptions, Trajectory,
};
use dmpkit_serve::api::{fmt_num, HeldPlant};

/// A spinner on stderr for long-running work; indicatif draws nothing when stderr is not
/// a terminal.
fn spinner(msg: String) -> indicatif::ProgressBar {
    let s = indicatif::ProgressBar::new_spinner();
    s.set_message(msg);
    s.enable_steady_tick(std::time::Duration::from_millis(120));
    s
}

/// Result of a command: the error is the one-line message printed after `error: `.
type CliResult<T> = Result<T, String>;

/// Prints a line on stdout; a closed stdout (e.g. `dmp demo | head -1`) is not an error.
macro_rules! say {
    ($($arg:tt)*) => {{
        let _ = writeln!(std::io::stdout().lock(), $($arg)*);
    }};
}

#[derive(Parser, Debug)]
#[command(
    name = "dmp",
    version,
    about = "Learn, replay and demonstrate Dynamical Movement Primitives (Ijspeert et al. 2013)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Learn a DMP from demonstration CSV files and write it as a model JSON file.
    Learn(LearnArgs),
    /// Integrate a model file and write the trajectory (t, y, y_d, y_dd) as CSV.
    Rollout(Box<RolloutArgs>),
    /// Reproduce the paper's Figure 1 and Figure 3 examples on bundled synthetic data.
    Demo(DemoArgs),
    /// Recognize movements: leave-one-out 1-NN on DMP features, optionally vs DTW (§3.3).
    Recognize(recognize::RecognizeArgs),
    /// Run discrete primitives one after another without stopping and write the CSV.
    Sequence(motion::SequenceArgs),
    /// Plot a rollout (and a demonstration) over time as PNG or SVG.
    Plot(plot::PlotArgs),
    /// Regenerate the paper's figures (PNG + SVG) and check their numbers.
    Figures(plot::FiguresArgs),
    /// Serve the interactive page: draw, learn, drag and play movements in a browser.
    Serve(ServeArgs),
}

#[derive(Args, Debug)]
struct ServeArgs {
    /// Port to listen on (0: any free port).
    #[arg(long, value_name = "N", default_value_t = 8000)]
    port: u16,
    /// Address to listen on (the default serves this machine only).
    #[arg(long, value_name = "ADDR", default_value = "127.0.0.1")]
    bind: std::net::IpAddr,
    /// Open the page in the default browser.
    #[arg(long)]
    open: bool,
}

fn serve(a: &ServeArgs) -> CliResult<()> {
    let addr = std::net::SocketAddr::new(a.bind, a.port);
    dmpkit_serve::serve(addr, dmpkit_serve::Limits::default(), |bound| {
        let url = format!("http://{bound}/");
        say!("dmp serve: {url} (Ctrl-C stops it)");
        if a.open {
            let opener = if cfg!(target_os = "macos") {
                "open"
            } else {
                "xdg-open"
            };
            if let Err(e) = std::process::Command::new(opener).arg(&url).spawn() {
                eprintln!("warning: cannot open a browser ({opener}: {e}); open {url}");
            }
        }
    })
    .map_err(|e| format!("{addr}: cannot serve: {e}"))
}

/// Which kind of DMP to learn.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum KindArg {
    /// Point attractor (eqs. 2.1–2.4): a movement from a start to a goal.
    Discrete,
    /// Limit cycle (eqs. 2.1, 2.5–2.7): a periodic movement.
    Rhythmic,
    /// Cartesian pose, point attractor: columns t, three position columns and qw, qx, qy,
    /// qz (unit quaternion, scalar first; docs/MODEL.md §14).
    Cartesian,
    /// Cartesian pose, periodic: the same columns, one phase oscillator for both parts.
    CartesianRhythmic,
}

impl KindArg {
    /// Whether the kind has a periodic canonical system.
    fn rhythmic(self) -> bool {
        matches!(self, KindArg::Rhythmic | KindArg::CartesianRhythmic)
    }
}

/// Canonical system (the phase generator, docs/MODEL.md §1, §6).
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum CanonicalArg {
    /// Discrete: τẋ = −α_x x (eq. 2.2).
    Exponential,
    /// Discrete: critically damped second-order system; forcing term 0 at start and end (2.16–2.17).
    SecondOrder,
    /// Rhythmic: τφ̇ = 1 (eq. 2.5).
    Phase,
    /// Rhythmic: Hopf oscillator; the rhythm grows smoothly from rest.
    Hopf,
}

/// Forcing-term scaling (docs/MODEL.md §2, §6).
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum ScalingArg {
    /// Discrete: f scaled by (g − y0) (eq. 2.3).
    GoalOffset,
    /// Discrete: (g − y0)/(|g_fit − y0_fit| + ε) (eq. 2.18).
    NormalizedOffset,
    /// Amplitude independent of the goal (eq. 2.19; rhythmic r of eq. 2.6).
    Amplitude,
}

/// Numerical integration scheme.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum IntegratorArg {
    /// The spring-damper solved exactly over each step, the forcing term linear within it
    /// (the default).
    Exponential,
    /// Explicit Euler (the paper's choice).
    Euler,
    /// Classical fourth-order Runge–Kutta.
    Rk4,
}

impl From<IntegratorArg> for Integrator {
    fn from(i: IntegratorArg) -> Self {
        match i {
            IntegratorArg::Exponential => Integrator::Exponential,
            IntegratorArg::Euler => Integrator::Euler,
            IntegratorArg::Rk4 => Integrator::Rk4,
        }
    }
}

/// How the weights are fitted.
#[derive(ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
enum RegressionArg {
    /// Global least squares on the normalized kernels with a small ridge (the default).
    LeastSquares,
    /// Locally weighted regression, one fit per kernel (eq. 2.14, the paper's method).
    Lwr,
}

#[derive(Args, Debug)]
struct LearnArgs {
    /// Demonstration CSV files (column `t` plus one column per DOF); all are pooled.
    #[arg(value_name = "DEMO.csv", required = true, num_args = 1..)]
    demos: Vec<PathBuf>,
    /// Model JSON file to write.
    #[arg(short, long, value_name = "MODEL.json")]
    out: PathBuf,
    /// Kind of movement primitive to learn.
    #[arg(long, value_enum, default_value_t = KindArg::Discrete)]
    kind: KindArg,
    /// Number of kernels per DOF.
    #[arg(long, value_name = "N", default_value_t = 20, value_parser = parse_count)]
    basis: usize,
    /// Integration step in seconds (demonstrations are resampled to it).
    #[arg(long, value_name = "S", default_value_t = 0.001, value_parser = parse_positive,
          allow_hyphen_values = true)]
    dt: f64,
    /// Discrete only: cut the demonstration at 2 % of peak speed and use τ = 1.05 × duration.
    #[arg(long)]
    trim: bool,
    /// Clean recorded data first: drop exact duplicate rows; reject conflicting duplicates,
    /// time going back and large gaps with the row and the reason.
    #[arg(long)]
    clean: bool,
    /// Integrator the model will run with (default exponential; --paper: euler).
    #[arg(long, value_enum)]
    integrator: Option<IntegratorArg>,
    /// How the weights are fitted (default least-squares; --paper: lwr).
    #[arg(long, value_enum)]
    regression: Option<RegressionArg>,
    /// Relative ridge of least squares (default 1e-9).
    #[arg(long, value_name = "R", value_parser = parse_nonnegative)]
    ridge: Option<f64>,
    /// Kernel width: each kernel's activation at its neighbour's centre, in (0, 1)
    /// (default 0.5 discrete, 0.7 rhythmic; --paper: Schaal's 0.19).
    #[arg(long, value_name = "O", value_parser = parse_overlap)]
    overlap: Option<f64>,
    /// Discrete: decay rate α_x of the phase (default 3; --paper: α_z/3).
    #[arg(long, value_name = "A", value_parser = parse_positive, allow_hyphen_values = true)]
    alpha_x: Option<f64>,
    /// Discrete with --canonical second-order: α_v of eqs. 2.16–2.17 (default α_z).
    #[arg(long, value_name = "A", value_parser = parse_positive, allow_hyphen_values = true)]
    alpha_v: Option<f64>,
    /// The paper's setting: LWR, Schaal's kernel widths, α_x = α_z/3, Euler, no rest kernel
    /// (the other flags still apply on top).
    #[arg(long)]
    paper: bool,
    /// Discrete: no zero-weight rest kernel past the end of the movement (the forcing term
    /// then holds its last kernel's value after τ).
    #[arg(long)]
    no_rest_kernel: bool,
    /// Canonical system (default: exponential for discrete, phase for rhythmic).
    #[arg(long, value_enum)]
    canonical: Option<CanonicalArg>,
    /// Forcing-term scaling for all DOFs (discrete; default: goal-offset, amplitude for a DOF that ends where it starts).
    #[arg(long, value_enum)]
    scaling: Option<ScalingArg>,
    /// Discrete 2-D/3-D: learn in a frame whose first axis points from start to goal (section 3.4).
    #[arg(long)]
    local_frame: bool,
    /// Rhythmic: two-dimensional Fourier input ξ = [sin φ, cos φ] with vector weights (2.21–2.22).
    #[arg(long)]
    fourier: bool,
    /// Discrete: keep the demonstrations' final velocity ġ (their mean) in the model; its
    /// rollout passes the goal at t = τ with ġ (moving goal, eq. 12.1, docs/MODEL.md §12).
    #[arg(long)]
    final_velocity: bool,
}

#[derive(Args, Debug)]
struct RolloutArgs {
    /// Model JSON file written by `dmp learn`.
    #[arg(value_name = "MODEL.json")]
    model: PathBuf,
    /// CSV file to write (columns t, names, names_d, names_dd).
    #[arg(short, long, value_name = "OUT.csv")]
    out: PathBuf,
    /// Start position, one comma-separated value per DOF (default: the learned start).
    #[arg(long, value_name = "v,...", value_parser = parse_values, allow_hyphen_values = true)]
    start: Option<Values>,
    /// Goal (discrete) or anchor (rhythmic), one value per DOF (default: the learned one).
    #[arg(long, value_name = "v,...", value_parser = parse_values, allow_hyphen_values = true)]
    goal: Option<Values>,
    /// Temporal scaling τ in seconds (discrete: duration; rhythmic: period / 2π).
    #[arg(long, value_name = "S", value_parser = parse_positive, allow_hyphen_values = true)]
    tau: Option<f64>,
    /// Integration step in seconds (default: the model's learning step).
    #[arg(long, value_name = "S", value_parser = parse_positive, allow_hyphen_values = true)]
    dt: Option<f64>,
    /// Duration in seconds (default: τ for discrete, two periods for rhythmic models).
    #[arg(long, value_name = "S", value_parser = parse_positive, allow_hyphen_values = true)]
    duration: Option<f64>,
    /// Rhythmic amplitude r, one value per DOF (default 1).
    #[arg(long, value_name = "v,...", value_parser = parse_values, allow_hyphen_values = true)]
    amplitude: Option<Values>,
    /// Integrator (default: the model's).
    #[arg(long, value_enum)]
    integrator: Option<IntegratorArg>,
    /// Start velocity, one value per DOF (default: the learned start velocity, scaled with
    /// the movement; zeros for a movement learned from rest).
    #[arg(long, value_name = "v,...", value_parser = parse_values, allow_hyphen_values = true)]
    start_velocity: Option<Values>,
    /// Obstacle to avoid (eqs. 3.2–3.4): x,y,z[,radius] (2-D models: x,y[,radius]); repeatable.
    #[arg(long, value_name = "x,y,z[,r]", value_parser = parse_values, allow_hyphen_values = true)]
    obstacle: Vec<Values>,
    /// Switch the goal at time T (s) to v,...; repeatable (filtered by --goal-filter).
    #[arg(long, value_name = "T:v,...", value_parser = parse_goal_at, allow_hyphen_values = true)]
    goal_at: Vec<GoalAt>,
    /// Goal filter gain α_g of eq. 2.15 (default α_z/2 = 12.5 when --goal-at is used; 0 = off).
    #[arg(long, value_name = "A", value_parser = parse_nonnegative)]
    goal_filter: Option<f64>,
    /// Holding perturbation (eqs. 3.8–3.11): a PD point mass follows the DMP and is blocked
    /// for T0 ≤ t < T1; output gains the columns <name>_a (mass) and <name>_cmd (PD command).
    #[arg(long, value_name = "T0:T1", value_parser = parse_hold)]
    hold: Option<(f64, f64)>,
    #[command(flatten)]
    motion: motion::MotionFlags,
}

/// `--goal-at T:v,...`
#[derive(Clone, Debug, PartialEq)]
struct GoalAt {
    t: f64,
    goal: Vec<f64>,
}

fn parse_goal_at(s: &str) -> Result<GoalAt, String> {
    let (t, v) = s
        .split_once(':')
        .ok_or("expected T:v,... (time, colon, goal values)")?;
    let t = parse_nonnegative(t)?;
    let Values(goal) = parse_values(v)?;
    if goal.is_empty() {
        return Err("no goal values after ':'".into());
    }
    Ok(GoalAt { t, goal })
}

fn parse_hold(s: &str) -> Result<(f64, f64), String> {
    let (a, b) = s
        .split_once(':')
        .ok_or("expected T0:T1 (start and end of the hold, s)")?;
    let (a, b) = (parse_nonnegative(a)?, parse_nonnegative(b)?);
    if b <= a {
        return Err(format!("the hold must end after it starts ({a} … {b})"));
    }
    Ok((a, b))
}

fn parse_nonnegative(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        Ok(_) => Err(format!("'{}' must be a finite number ≥ 0", s.trim())),
        Err(_) => Err(format!("'{}' is not a number", s.trim())),
    }
}

#[derive(Args, Debug)]
struct DemoArgs {
    /// Directory for the generated demos, models and rollouts (created if missing).
    #[arg(short, long, value_name = "DIR", default_value = "out")]
    out: PathBuf,
}

/// A comma-separated list of finite numbers given on the command line.
#[derive(Clone, Debug, PartialEq)]
struct Values(Vec<f64>);

fn parse_values(s: &str) -> Result<Values, String> {
    if s.trim().is_empty() {
        return Ok(Values(Vec::new()));
    }
    s.split(',')
        .map(|cell| {
            let cell = cell.trim();
            match cell.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(_) => Err(format!("'{cell}' is not a finite number")),
                Err(_) => Err(format!("'{cell}' is not a number")),
            }
        })
        .collect::<Result<Vec<_>, _>>()
        .map(Values)
}

fn parse_overlap(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v > 0.0 && v < 1.0 => Ok(v),
        Ok(_) => Err("must be in (0, 1): a kernel's activation at its neighbour's centre".into()),
        Err(_) => Err("not a number".into()),
    }
}

fn parse_positive(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        Ok(_) => Err("must be a finite number > 0".into()),
        Err(_) => Err("not a number".into()),
    }
}

fn parse_count(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err("must be a whole number ≥ 1".into()),
    }
}

/// Checks a vector flag against the model's DOFs.
fn check_len(flag: &str, v: &Option<Values>, names: &[String]) -> CliResult<Option<Vec<f64>>> {
    match v {
        None => Ok(None),
        Some(Values(v)) if v.len() == names.len() => Ok(Some(v.clone())),
        Some(Values(v)) => {
            let n = names.len();
            Err(format!(
                "{flag}: expected {n} value{} (one per DOF: {}), got {}",
                if n == 1 { "" } else { "s" },
                names.join(", "),
                v.len()
            ))
        }
    }
}

/// Collapses a (possibly multi-line) message to one line.
fn one_line(s: &str) -> String {
    s.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

/// A clap error as one line: drops the usage block and the `--help` hint.
fn clap_one_line(e: &clap::Error) -> String {
    let text = e.render().to_string();
    let mut msg = String::new();
    for line in text.lines() {
        let l = line.trim();
        if l.is_empty() || l.starts_with("For more information") {
            continue;
        }
        if l.starts_with("Usage:") {
            break;
        }
        if !msg.is_empty() {
            msg.push_str(if l.starts_with("tip:") { "; " } else { " " });
        }
        msg.push_str(l);
    }
    msg.strip_prefix("error: ").unwrap_or(&msg).to_string()
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                let _ = e.print();
                return ExitCode::SUCCESS;
            }
            let msg = if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                "no command given (expected learn, rollout, demo, recognize, plot, figures or serve); try 'dmp --help'"
                    .to_string()
            } else {
                clap_one_line(&e)
            };
            eprintln!("error: {}", one_line(&msg));
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Command::Learn(a) => learn(&a),
        Command::Rollout(a) => rollout(&a),
        Command::Demo(a) => demo(&a),
        Command::Sequence(a) => motion::sequence(&a),
        Command::Recognize(a) => recognize::run(&a),
        Command::Plot(a) => plot::run_plot(&a),
        Command::Figures(a) => plot::run_figures(&a),
        Command::Serve(a) => serve(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("error: {}", one_line(&msg));
            ExitCode::from(1)
        }
    }
}

// ---------------------------------------------------------------------------------------
// learn

fn learn(a: &LearnArgs) -> CliResult<()> {
    if a.trim && a.kind != KindArg::Discrete {
        return Err("--trim applies only to --kind discrete".into());
    }
    let mut cleaning = Vec::new();
    let bar = indicatif::ProgressBar::new(a.demos.len() as u64);
    if a.demos.len() < 5 {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let demos = a
        .demos
        .iter()
        .inspect(|_| bar.inc(1))
        .map(|p| {
            if a.clean {
                let (tr, c) = dmpkit::io::read_csv_cleaned(p).map_err(|e| e.to_string())?;
                if !c.dropped.is_empty() {
                    let rows: Vec<String> = c.dropped.iter().map(|k| (k + 2).to_string()).collect();
                    cleaning.push(format!(
                        "{}: dropped row{} {} (exact duplicates)",
                        p.display(),
                        if rows.len() == 1 { "" } else { "s" },
                        rows.join(", ")
                    ));
                }
                Ok(tr)
            } else {
                dmpkit::io::read_csv(p).map_err(|e| e.to_string())
            }
        })
        .collect::<CliResult<Vec<_>>>();
    bar.finish_and_clear();
    let demos = demos?;
    let base = match (a.paper, a.kind.rhythmic()) {
        (true, false) => LearnOptions::paper(),
        (true, true) => LearnOptions::paper_rhythmic(),
        (false, _) => LearnOptions::default(),
    };
    if a.ridge.is_some()
        && a.regression.or(a.paper.then_some(RegressionArg::Lwr)) == Some(RegressionArg::Lwr)
    {
        return Err("--ridge applies to --regression least-squares".into());
    }
    let regression = match (a.regression, a.ridge) {
        (Some(RegressionArg::Lwr), _) => dmpkit::Regression::Lwr,
        (Some(RegressionArg::LeastSquares), r) => dmpkit::Regression::LeastSquares {
            ridge: r.unwrap_or(dmpkit::learn::DEFAULT_RIDGE),
        },
        (None, Some(r)) => dmpkit::Regression::LeastSquares { ridge: r },
        (None, None) => base.regression,
    };
    if (a.alpha_x.is_some() || a.alpha_v.is_some()) && a.kind.rhythmic() {
        return Err("--alpha-x and --alpha-v apply to discrete models".into());
    }
    let second_order = a.canonical == Some(CanonicalArg::SecondOrder);
    if a.alpha_x.is_some() && second_order {
        return Err(
            "--canonical second-order takes --alpha-v (α_v of eqs. 2.16–2.17), not --alpha-x"
                .into(),
        );
    }
    if a.alpha_v.is_some() && !second_order {
        return Err("--alpha-v applies to --canonical second-order".into());
    }
    let opts = LearnOptions {
        n_basis: a.basis,
        dt: a.dt,
        trim: a.trim,
        integrator: a.integrator.map_or(base.integrator, Into::into),
        regression,
        overlap: a.overlap.or(base.overlap),
        alpha_x: if second_order {
            None
        } else {
            a.alpha_x.or(base.alpha_x)
        },
        alpha_v: a.alpha_v,
        rest_kernel: base.rest_kernel && !a.no_rest_kernel,
        ..base
    };
    let named = |e: Error| demo_error(&a.demos, e);
    let canonical = a.canonical.unwrap_or(if a.kind.rhythmic() {
        CanonicalArg::Phase
    } else {
        CanonicalArg::Exponential
    });
    let opts = LearnOptions {
        scaling: a.scaling.map(|s| match s {
            ScalingArg::GoalOffset => ForcingScale::GoalOffset,
            ScalingArg::NormalizedOffset => ForcingScale::NormalizedGoalOffset,
            ScalingArg::Amplitude => ForcingScale::Amplitude,
        }),
        ..opts
    };
    let kind = if matches!(a.kind, KindArg::Cartesian | KindArg::CartesianRhythmic) {
        pose::kind(a, canonical)?
    } else {
        if a.local_frame && (a.kind != KindArg::Discrete || canonical != CanonicalArg::Exponential)
        {
            return Err(
                "--local-frame applies to discrete models with the exponential canonical system"
                    .into(),
            );
        }
        if a.fourier && (a.kind != KindArg::Rhythmic || canonical != CanonicalArg::Phase) {
            return Err(
                "--fourier applies to rhythmic models with the phase canonical system".into(),
            );
        }
        if a.local_frame && a.scaling.is_some_and(|s| s != ScalingArg::Amplitude) {
            return Err("--local-frame uses amplitude scaling; drop --scaling".into());
        }
        if a.final_velocity {
            if a.kind != KindArg::Discrete
                || canonical != CanonicalArg::Exponential
                || a.local_frame
            {
                return Err("--final-velocity applies to discrete models with the exponential canonical system in world coordinates".into());
            }
            return motion::learn_final_velocity(a, &demos, &opts, &cleaning);
        }
        match (a.kind, canonical) {
            (KindArg::Discrete, CanonicalArg::Exponential) if a.local_frame => Kind::DiscreteLocalFrame,
            (KindArg::Discrete, CanonicalArg::Exponential) => Kind::Discrete,
            (KindArg::Discrete, CanonicalArg::SecondOrder) => Kind::DiscreteSecondOrder,
            (KindArg::Rhythmic, CanonicalArg::Phase) if a.fourier => Kind::RhythmicFourier,
            (KindArg::Rhythmic, CanonicalArg::Phase) => Kind::Rhythmic,
            (KindArg::Rhythmic, CanonicalArg::Hopf) => Kind::RhythmicHopf,
            (kind, c) => {
                return Err(format!(
                    "--canonical {}: not a {} canonical system (discrete: exponential, second-order; rhythmic: phase, hopf)",
                    c.to_possible_value().map(|v| v.get_name().to_string()).unwrap_or_default(),
                    if kind.rhythmic() { "rhythmic" } else { "discrete" }
                ))
            }
        }
    };
    let demos = if kind.is_pose() {
        pose::demos(a, &demos)?
    } else {
        demos
    };
    match Primitive::learn(kind, &demos, &opts).map_err(named)? {
        Primitive::Joint(model) => learned(a, &model, &demos, &opts, &cleaning),
        Primitive::Pose(model) => pose::learned(a, &model, &demos, &cleaning),
        other => Err(format!(
            "--kind: a {} model is not written by dmp learn",
            other.kind_name()
        )),
    }
}

/// A learning error; one that names a demonstration (by index) gets its file name.
fn demo_error(files: &[PathBuf], e: Error) -> String {
    match (e.demo_index().and_then(|i| files.get(i)), e.demo_reason()) {
        (Some(p), Some(reason)) => format!("{}: {reason}", p.display()),
        _ => e.to_string(),
    }
}

/// Writes a learned joint-space model and prints its summary line and fit warning.
fn learned(
    a: &LearnArgs,
    model: &Model,
    demos: &[Trajectory],
    opts: &LearnOptions,
    cleaning: &[String],
) -> CliResult<()> {
    let named = |e: Error| demo_error(&a.demos, e);
    let first = demos.first().ok_or("no demonstration given")?;
    let reference = reference_demo(first, opts).map_err(named)?;
    let replay = model.rollout(&RolloutOptions::default()).map_err(|e| {
        format!(
            "{}: not written: the default rollout of the learned model fails: {e}",
            a.out.display()
        )
    })?;
    let err = rmse_common(&reference, &replay);
    let report = dmpkit::report::FitReport::of_learning(first, &replay, opts).ok();
    write_model(&a.out, model)?;
    for c in cleaning {
        say!("{c}");
    }
    say!("{}", summary(model, err, report.as_ref(), &a.out));
    if let Some(r) = &report {
        if let Some(w) = r.warning() {
            eprintln!(
                "warning: {}: {w}",
                a.demos
                    .first()
                    .map_or(String::new(), |p| p.display().to_string())
            );
        }
    }
    Ok(())
}

/// The reproduction errors of a fit relative to each DOF's range, worst DOF.
fn report_part(r: &dmpkit::report::FitReport) -> String {
    let worst = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    format!(
        "RMSE / range, worst DOF: position {:.2e}, velocity {:.2e}, acceleration {:.2e}",
        worst(&r.position),
        worst(&r.velocity),
        worst(&r.acceleration)
    )
}

/// The first demonstration as the model saw it: trimmed like the learner trims it.
fn reference_demo(demo: &Trajectory, o: &LearnOptions) -> dmpkit::Result<Trajectory> {
    if !o.trim {
        return Ok(demo.clone());
    }
    let mut u = if demo.is_uniform(o.dt) {
        demo.clone()
    } else {
        demo.resample(o.dt)?
    };
    u.differentiate(o.dt);
    Ok(u.trim(0.02)?.0)
}

fn write_model(path: &Path, model: &Model) -> CliResult<()> {
    std::fs::write(path, model.to_json() + "\n")
        .map_err(|e| format!("{}: cannot write: {e}", path.display()))
}

fn summary(
    model: &Model,
    rmse: Option<(f64, usize)>,
    report: Option<&dmpkit::report::FitReport>,
    out: &Path,
) -> String {
    let names = model.names();
    let mut s = String::new();
    let (kind, kernels, tau, period) = (
        model.kind_name(),
        model.n_basis(),
        model.tau(),
        model.period(),
    );
    let _ = write!(
        s,
        "{kind} model: {} DOF{} ({}), {kernels} kernels, tau = {tau:.6} s",
        names.len(),
        if names.len() == 1 { "" } else { "s" },
        names.join(", ")
    );
    if let Some(p) = period {
        let _ = write!(s, ", period = {p:.6} s");
    }
    let by_amplitude: Vec<&str> = names
        .iter()
        .enumerate()
        .filter(|&(j, _)| model.amplitude_scaled(j))
        .map(|(_, n)| n.as_str())
        .collect();
    if matches!(model, Model::Discrete(_) | Model::SecondOrder(_)) && !by_amplitude.is_empty() {
        if by_amplitude.len() == names.len() {
            s.push_str(", amplitude scaling (eq. 2.19)");
        } else {
            let _ = write!(
                s,
                ", amplitude scaling (eq. 2.19) for {} (ends where it starts), g − y0 for the others",
                by_amplitude.join(", ")
            );
        }
    }
    match rmse {
        Some((e, n)) => {
            let _ = write!(
                s,
                ", reproduction RMSE = {e:.3e} (default rollout vs demo 1, {n} samples"
            );
            if let Some(r) = report {
                let _ = write!(s, "; {}", report_part(r));
            }
            s.push(')');
        }
        None => s.push_str(", reproduction RMSE = n/a (no common time samples)"),
    }
    let _ = write!(s, " -> {}", out.display());
    s
}

/// RMSE between `demo` (times shifted to start at 0) and `roll`, on the demo's samples that
/// lie inside the rollout's time span (rollout linearly interpolated). Returns the RMSE and
/// the number of samples compared.
fn rmse_common(demo: &Trajectory, roll: &Trajectory) -> Option<(f64, usize)> {
    let d = demo.dims();
    if d == 0 || roll.dims() != d || demo.is_empty() || roll.is_empty() {
        return None;
    }
    let t0 = *demo.t.first()?;
    let t_end = *roll.t.last()?;
    let mut sum = 0.0;
    let mut n = 0usize;
    let mut buf = vec![0.0; d];
    for (&tk, yk) in demo.t.iter().zip(demo.y.chunks_exact(d)) {
        let t = tk - t0;
        if t > t_end + 1e-9 {
            break;
        }
        interp(roll, t, &mut buf);
        for (y, b) in yk.iter().zip(&buf) {
            let e = y - b;
            sum += e * e;
        }
        n += 1;
    }
    (n > 0).then(|| ((sum / (n * d) as f64).sqrt(), n))
}

/// Positions of `tr` at time `t` by linear interpolation (clamped at the ends).
fn interp(tr: &Trajectory, t: f64, out: &mut [f64]) {
    let p = tr.len();
    let i = tr.t.partition_point(|&x| x <= t);
    let (a, b, w) = match (i.checked_sub(1).and_then(|k| tr.t.get(k)), tr.t.get(i)) {
        (Some(&ta), Some(&tb)) => (i - 1, i, (t - ta) / (tb - ta)),
        // before the first sample
        (None, _) => (0, 0, 0.0),
        // after the last one (`i = p ≥ 1`)
        (Some(_), None) => (p - 1, p - 1, 0.0),
    };
    let rows = out.iter_mut().zip(tr.position(a)).zip(tr.position(b));
    for ((o, &ya), &yb) in rows {
        *o = ya + w * (yb - ya);
    }
}

// ---------------------------------------------------------------------------------------
// rollout

/// The text of a model file.
fn read_model_text(path: &Path) -> CliResult<String> {
    let name = path.display();
    let bytes = std::fs::read(path).map_err(|e| format!("{name}: cannot read: {e}"))?;
    String::from_utf8(bytes).map_err(|e| {
        format!(
            "{name}: not a model file: not UTF-8 text (byte {})",
            e.utf8_error().valid_up_to()
        )
    })
}

/// A model-loading error prefixed with the file name.
fn model_error(path: &Path, e: Error) -> String {
    match e {
        Error::Model(m) => format!("{}: {m}", path.display()),
        other => format!("{}: {other}", path.display()),
    }
}

/// A (non-pose) model file, loaded and validated.
fn load_model(path: &Path) -> CliResult<Model> {
    Model::from_json(&read_model_text(path)?).map_err(|e| model_error(path, e))
}

fn rollout(a: &RolloutArgs) -> CliResult<()> {
    let text = read_model_text(&a.model)?;
    if dmpkit::model::is_final_velocity_file(&text) {
        return motion::rollout_final_velocity(a, &text);
    }
    match Primitive::from_json(&text).map_err(|e| model_error(&a.model, e))? {
        Primitive::Joint(model) => joint_rollout(a, &model),
        Primitive::Pose(model) => pose::rollout(a, &model),
        other => Err(format!(
            "{}: dmp rollout does not run a {} model",
            a.model.display(),
            other.kind_name()
        )),
    }
}

/// `dmp rollout` of a joint-space model.
fn joint_rollout(a: &RolloutArgs, model: &Model) -> CliResult<()> {
    let names = model.names().to_vec();
    let start = check_len("--start", &a.start, &names)?;
    let goal = check_len("--goal", &a.goal, &names)?;
    let amplitude = check_len("--amplitude", &a.amplitude, &names)?;
    if amplitude.is_some() {
        dmpkit_serve::api::amplitude_applies(model)?;
    }
    let start_velocity = check_len("--start-velocity", &a.start_velocity, &names)?;
    let d = names.len();
    let opts = RolloutOptions {
        dt: a.dt,
        duration: a.duration,
        start,
        goal,
        tau: a.tau,
        amplitude,
        integrator: a.integrator.map(Into::into),
        start_velocity,
    };
    // coupling terms
    let lists: Vec<&[f64]> = a.obstacle.iter().map(|Values(v)| v.as_slice()).collect();
    let mut avoid = dmpkit_serve::api::obstacle_term(model, d, &lists)?;
    dmpkit_serve::api::check_goal_at(a.goal_at.iter().map(|g| (g.t, g.goal.as_slice())), &names)?;
    if a.motion.any() {
        if !a.goal_at.is_empty() || a.hold.is_some() {
            return Err("--max-velocity, --max-acceleration and --goal-velocity do not combine with --goal-at or --hold: the limits plan the slowing-down along the movement as it would run without them (docs/MODEL.md §11), which a goal switch or a held robot changes".into());
        }
        if a.motion.goal_velocity.is_some() && avoid.is_some() {
            return Err("--goal-velocity does not combine with --obstacle: the moving goal runs a drift-free DMP (docs/MODEL.md §12), whose positions are not the robot's".into());
        }
        return motion::rollout(model, &opts, &a.motion, &a.out, avoid.as_mut());
    }
    let start_y = opts.start.clone().unwrap_or_else(|| model.y0().to_vec());
    let mut plant = a.hold.map(|(t0, t1)| HeldPlant::new(&start_y, t0, t1));
    if plant.is_some() && matches!(model, Model::LocalFrame(_)) {
        return Err("--hold needs a model in world coordinates, not a local frame".into());
    }
    let alpha_g = goal_filter_gain(a);
    let dt_run = opts.dt.unwrap_or(model.dt());
    let mut switches = dmpkit_serve::api::GoalSwitches::new(
        a.goal_at.iter().map(|g| (g.t, g.goal.clone())),
        alpha_g,
    );
    let mut terms = coupling_terms(&mut avoid, &mut plant);
    let tr = model
        .rollout_with(&opts, &mut terms, |k, st| {
            switches.apply(k, k as f64 * dt_run, st);
        })
        .map_err(|e| e.to_string())?;
    drop(terms);
    write_rollout(&a.out, &tr, plant.as_ref(), &names)?;
    say!(
        "{}",
        motion::summary(&format!("{} rollout", model.kind_name()), &tr, &a.out)
    );
    Ok(())
}

/// α_g of `--goal-filter` (default α_z/2 = 12.5 when `--goal-at` is used; 0 = off).
fn goal_filter_gain(a: &RolloutArgs) -> Option<f64> {
    dmpkit_serve::api::goal_filter_gain(a.goal_filter, !a.goal_at.is_empty())
}

/// The coupling terms of a rollout: obstacle avoidance, then the held plant.
fn coupling_terms<'a>(
    avoid: &'a mut Option<ObstacleAvoidance>,
    plant: &'a mut Option<HeldPlant>,
) -> Vec<&'a mut dyn CouplingTerm> {
    let mut terms: Vec<&mut dyn CouplingTerm> = Vec::new();
    if let Some(o) = avoid.as_mut() {
        terms.push(o);
    }
    if let Some(p) = plant.as_mut() {
        terms.push(p);
    }
    terms
}

/// Writes a rollout as CSV; with a held plant, its columns `<name>_a` and `<name>_cmd` for
/// the DOFs `names` are appended.
fn write_rollout(
    out: &Path,
    tr: &Trajectory,
    plant: Option<&HeldPlant>,
    names: &[String],
) -> CliResult<()> {
    let Some(p) = plant else {
        return dmpkit::io::write_csv(out, tr).map_err(|e| e.to_string());
    };
    let text = dmpkit_serve::api::held_csv(tr, p, names);
    std::fs::write(out, text).map_err(|e| format!("{}: cannot write: {e}", out.display()))
}

// ---------------------------------------------------------------------------------------
// demo

/// Figure 1: minimum jerk 0 → 1 in 1 s with a negative Gaussian bump at 0.5 s.
fn fig1(t: f64) -> f64 {
    dmpkit::demos::figure1(t).0
}

/// Figure 3: a periodic signal of period 1 s with three harmonics.
fn fig3(t: f64) -> f64 {
    dmpkit::demos::figure3(t).0
}

/// One line of the demo's summary table.
struct Row {
    file: String,
    what: String,
    tau: f64,
    duration: f64,
    samples: usize,
    /// RMSE against what the paper's invariance properties predict, and the span compared.
    rmse: Option<(f64, &'static str)>,
    /// Discrete: |y(T) − g|.
    goal_dist: Option<f64>,
    /// Rhythmic: peak-to-peak of the last period.
    p2p: Option<f64>,
}

fn demo(a: &DemoArgs) -> CliResult<()> {
    let dir = &a.out;
    std::fs::create_dir_all(dir)
        .map_err(|e| format!("{}: cannot create directory: {e}", dir.display()))?;
    let lib = |e: Error| e.to_string();
    let dt = 0.001;
    let mut rows: Vec<Row> = Vec::new();
    let mut files: Vec<PathBuf> = Vec::new();
    let save_csv = |name: &str, tr: &Trajectory, files: &mut Vec<PathBuf>| -> CliResult<()> {
        let p = dir.join(name);
        dmpkit::io::write_csv(&p, tr).map_err(lib)?;
        files.push(p);
        Ok(())
    };

    // ---- Figure 1: discrete ----------------------------------------------------------
    let mut demo1 = Trajectory::from_fn(1, dt, 1.0, |t, y| {
        if let [y] = y {
            *y = fig1(t);
        }
    })
    .map_err(lib)?;
    demo1.names = vec!["y".into()];
    demo1.differentiate(dt);
    save_csv("fig1_demo.csv", &demo1, &mut files)?;
    let opts = LearnOptions {
        n_basis: 20,
        dt,
        ..Default::default()
    };
    let dmp1 = DiscreteDmp::learn(std::slice::from_ref(&demo1), &opts).map_err(lib)?;
    let (Some(&y0), Some(&g0)) = (dmp1.y0().first(), dmp1.goal().first()) else {
        return Err("figure 1: the learned model has no DOF".into());
    };
    let tau0 = dmp1.tau();
    let model1 = Model::Discrete(dmp1);
    let p = dir.join("fig1_model.json");
    write_model(&p, &model1)?;
    files.push(p);
    let discrete_cases: [(&str, String, Option<f64>, Option<f64>); 5] = [
        ("fig1_rollout.csv", "Fig. 1 reproduction".into(), None, None),
        (
            "fig1_goal_2.csv",
            "Fig. 1, goal 2.0".into(),
            Some(2.0),
            None,
        ),
        (
            "fig1_goal_-1.csv",
            "Fig. 1, goal -1.0".into(),
            Some(-1.0),
            None,
        ),
        (
            "fig1_tau_0.5.csv",
            "Fig. 1, tau 0.5 s".into(),
            None,
            Some(0.5),
        ),
        (
            "fig1_tau_2.csv",
            "Fig. 1, tau 2.0 s".into(),
            None,
            Some(2.0),
        ),
    ];
    for (file, what, goal, tau) in discrete_cases {
        let o = RolloutOptions {
            goal: goal.map(|g| vec![g]),
            tau,
            ..Default::default()
        };
        let tr = model1.rollout(&o).map_err(lib)?;
        let g = goal.unwrap_or(g0);
        let tau = tau.unwrap_or(tau0);
        // Spatial and temporal invariance (docs/MODEL.md §5): y0 + k (y_demo(t τ0/τ) − y0).
        let k = (g - y0) / (g0 - y0);
        let expect = |t: f64| y0 + k * (fig1(t * tau0 / tau) - y0);
        let rmse = rmse_fn(&tr, 0.0, expect);
        let last = tr.y.last().copied().unwrap_or(f64::NAN);
        save_csv(file, &tr, &mut files)?;
        rows.push(Row {
            file: file.into(),
            what,
            tau,
            duration: tr.duration(),
            samples: tr.len(),
            rmse: Some((rmse, "all")),
            goal_dist: Some((last - g).abs()),
            p2p: None,
        });
    }

    // ---- Figure 3: rhythmic ----------------------------------------------------------
    let mut demo3 = Trajectory::from_fn(1, dt, 3.0, |t, y| {
        if let [y] = y {
            *y = fig3(t);
        }
    })
    .map_err(lib)?;
    demo3.names = vec!["y".into()];
    demo3.differentiate(dt);
    save_csv("fig3_demo.csv", &demo3, &mut files)?;
    let dmp3 = RhythmicDmp::learn(std::slice::from_ref(&demo3), &opts).map_err(lib)?;
    let Some(&anchor) = dmp3.goal().first() else {
        return Err("figure 3: the learned model has no DOF".into());
    };
    let (tau3, period) = (dmp3.tau(), dmp3.period());
    let model3 = Model::Rhythmic(dmp3);
    let p = dir.join("fig3_model.json");
    write_model(&p, &model3)?;
    files.push(p);
    let rhythmic_cases: [(&str, &str, f64, f64); 3] = [
        ("fig3_rollout.csv", "Fig. 3 reproduction", 1.0, tau3),
        ("fig3_amplitude_2.csv", "Fig. 3, amplitude 2", 2.0, tau3),
        ("fig3_tau_half.csv", "Fig. 3, tau halved", 1.0, 0.5 * tau3),
    ];
    for (file, what, r, tau) in rhythmic_cases {
        let this_period = std::f64::consts::TAU * tau;
        let duration = 3.0 * this_period;
        let o = RolloutOptions {
            amplitude: Some(vec![r]),
            tau: Some(tau),
            duration: Some(duration),
            ..Default::default()
        };
        let tr = model3.rollout(&o).map_err(lib)?;
        // After the transient: anchor + r (y_demo(t τ0/τ) − anchor), compared over the
        // last period.
        let expect = |t: f64| anchor + r * (fig3(t * tau3 / tau) - anchor);
        let from = tr.duration() - this_period;
        let rmse = rmse_fn(&tr, from, expect);
        let p2p =
            tr.t.iter()
                .zip(&tr.y)
                .filter(|(t, _)| **t >= from)
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (_, y)| {
                    (lo.min(*y), hi.max(*y))
                });
        save_csv(file, &tr, &mut files)?;
        rows.push(Row {
            file: file.into(),
            what: what.into(),
            tau,
            duration: tr.duration(),
            samples: tr.len(),
            rmse: Some((rmse, "last period")),
            goal_dist: None,
            p2p: Some(p2p.1 - p2p.0),
        });
    }

    // ---- summary ---------------------------------------------------------------------
    let demo_p2p = {
        let (lo, hi) = demo3
            .y
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), y| {
                (lo.min(*y), hi.max(*y))
            });
        hi - lo
    };
    say!(
        "Figure 1 (discrete): fig1_demo.csv -> fig1_model.json; 20 kernels, dt = {dt} s, \
         y0 = {y0:.4}, g = {g0:.4}, tau = {tau0:.4} s"
    );
    say!(
        "Figure 3 (rhythmic): fig3_demo.csv -> fig3_model.json; 20 kernels, dt = {dt} s, \
         learned period = {period:.6} s (true 1 s), tau = {tau3:.6} s, anchor = {anchor:.4}, \
         demo peak-to-peak = {demo_p2p:.4}"
    );
    say!("");
    say!(
        "{:<22} {:<20} {:>9} {:>9} {:>7} {:>22} {:>11} {:>9}",
        "file",
        "rollout",
        "tau [s]",
        "dur [s]",
        "samples",
        "RMSE vs expected",
        "|y(T) - g|",
        "p2p"
    );
    for r in &rows {
        let rmse = r
            .rmse
            .map_or("-".into(), |(e, span)| format!("{e:.2e} ({span})"));
        let gd = r.goal_dist.map_or("-".into(), |v| format!("{v:.2e}"));
        let p2p = r.p2p.map_or("-".into(), |v| format!("{v:.4}"));
        say!(
            "{:<22} {:<20} {:>9.4} {:>9.4} {:>7} {:>22} {:>11} {:>9}",
            r.file,
            r.what,
            r.tau,
            r.duration,
            r.samples,
            rmse,
            gd,
            p2p
        );
    }
    say!("");
    say!(
        "expected = the demo mapped by the invariance properties (y0 + k(y − y0), time × tau/tau0; \
         rhythmic: anchor + r(y − anchor)); wrote {} files to {}",
        files.len(),
        dir.display()
    );
    Ok(())
}

/// RMSE of the positions of a 1-DOF rollout against `expect(t)` for samples with `t ≥ from`.
fn rmse_fn(tr: &Trajectory, from: f64, expect: impl Fn(f64) -> f64) -> f64 {
    let (sum, n) =
        tr.t.iter()
            .zip(&tr.y)
            .filter(|(t, _)| **t >= from - 1e-12)
            .fold((0.0, 0usize), |(s, n), (t, y)| {
                (s + (y - expect(*t)).powi(2), n + 1)
            });
    if n == 0 {
        f64::NAN
    } else {
        (sum / n as f64).sqrt()
    }
}

//! The paper's figures (Ijspeert et al. 2013, docs/MODEL.md §10) re-run with dmpkit and drawn as
//! PNG and SVG, each with the numeric checks of the library's tests
//! (`crates/dmpkit/tests/{paper,coupling,frames,recognize}.rs`): the same setups, the
//! same measures, the same thresholds. Figure 2 has no test; its check is documented
//! where it is computed.

// The experiments index several arrays in lock-step, as the tests they mirror do.
#![allow(clippy::needless_range_loop)]

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use dmpkit::coupling::{
    wrap_pi, AdaptiveFrequency, BeatTracker, Holding, Obstacle, ObstacleAvoidance, PointMass,
};
use dmpkit::demos::{figure1, figure1_demo, figure3, figure3_demo, min_jerk};
use dmpkit::frame::LocalFrameDmp;
use dmpkit::pose::PoseRolloutOptions;
use dmpkit::recognize::{
    evaluate, is_multi_pattern, Dataset, DtwOptions, Evaluation, Feature, Method, Transform,
};
use dmpkit::{
    Basis, CartesianDmp, Coupling, DiscreteDmp, ForcingScale, Integrator, LearnOptions, Pose,
    Quaternion, RhythmicDmp, RolloutOptions, Trajectory,
};

use crate::chart::{self, color, Disc, Figure, Heatmap, Legend, Line, Panel, Row, GREY};

/// Figures 15 and 16 (sequences, limits: beyond the paper).
#[path = "motion.rs"]
mod motion;
use crate::Format;

/// The figures this module draws, in order.
pub const FIGURES: [&str; 13] = [
    "1", "2", "3", "4", "5", "8", "10", "11", "13", "14", "15", "16", "17",
];

/// One numeric check of a figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    /// What is measured.
    pub what: String,
    /// The measured value, formatted.
    pub value: String,
    /// The requirement (e.g. `< 1.25e-2`).
    pub limit: String,
    /// Whether the requirement holds.
    pub pass: bool,
}

/// What [`generate`] made for one figure.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureReport {
    /// Figure number in the paper (`"1"`, `"13"`, …).
    pub id: String,
    /// Caption line drawn on the figure.
    pub caption: String,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// Numeric checks.
    pub checks: Vec<Check>,
}

impl FigureReport {
    /// Whether every check passed.
    pub fn pass(&self) -> bool {
        self.checks.iter().all(|c| c.pass)
    }
}

/// Options of [`generate_all`].
#[derive(Debug, Clone, PartialEq)]
pub struct FiguresOptions {
    /// Output folder (created if missing).
    pub out_dir: PathBuf,
    /// Figure 13 on the LASA handwriting data exported to this folder (by
    /// `scripts/fetch-lasa`); `None`: on the synthetic strokes of the recognition tests.
    pub lasa: Option<PathBuf>,
    /// Only these figures (empty: all of [`FIGURES`]).
    pub only: Vec<String>,
    /// Formats to write (default PNG and SVG).
    pub formats: Vec<Format>,
}

impl FiguresOptions {
    /// All figures as PNG and SVG into `out_dir`, Figure 13 on synthetic data.
    pub fn new(out_dir: impl Into<PathBuf>) -> Self {
        FiguresOptions {
            out_dir: out_dir.into(),
            lasa: None,
            only: Vec::new(),
            formats: vec![Format::Png, Format::Svg],
        }
    }

    /// The figures selected, in order; an unknown name is an error.
    pub fn selected(&self) -> Result<Vec<&'static str>, String> {
        if self.only.is_empty() {
            return Ok(FIGURES.to_vec());
        }
        let mut out = Vec::new();
        for o in &self.only {
            let o = o.trim().trim_start_matches(['F', 'f', 'i', 'g', '.', ' ']);
            let id = FIGURES.iter().find(|f| **f == o).ok_or_else(|| {
                format!("no figure '{o}' (the figures are {})", FIGURES.join(", "))
            })?;
            if !out.contains(id) {
                out.push(*id);
            }
        }
        out.sort_by_key(|id| FIGURES.iter().position(|f| f == id));
        Ok(out)
    }
}

/// Draws every selected figure into `o.out_dir` and returns the reports; `progress(id)`
/// is called before each figure.
pub fn generate_all(
    o: &FiguresOptions,
    mut progress: impl FnMut(&str),
) -> Result<Vec<FigureReport>, String> {
    let ids = o.selected()?;
    std::fs::create_dir_all(&o.out_dir)
        .map_err(|e| format!("{}: cannot create the folder: {e}", o.out_dir.display()))?;
    let mut out = Vec::new();
    for id in ids {
        progress(id);
        out.push(generate(id, o)?);
    }
    Ok(out)
}

/// Draws one figure (`"1"`, `"2"`, …) into `o.out_dir`.
pub fn generate(id: &str, o: &FiguresOptions) -> Result<FigureReport, String> {
    let e = |e: dmpkit::Error| format!("Figure {id}: {e}");
    let (stem, fig, checks) = match id {
        "1" => fig1().map_err(e)?,
        "2" => fig2().map_err(e)?,
        "3" => fig3().map_err(e)?,
        "4" => fig4().map_err(e)?,
        "5" => fig5().map_err(e)?,
        "8" => fig8().map_err(e)?,
        "10" => fig10().map_err(e)?,
        "11" => fig11().map_err(e)?,
        "13" => fig13(o.lasa.as_deref()).map_err(e)?,
        "14" => fig14().map_err(e)?,
        "15" => motion::fig15().map_err(e)?,
        "16" => motion::fig16().map_err(e)?,
        "17" => fig17().map_err(e)?,
        _ => return Err(format!("no figure '{id}'")),
    };
    let mut files = Vec::new();
    for f in &o.formats {
        let path = o.out_dir.join(format!("{stem}.{}", f.extension()));
        chart::save(&fig, &path)?;
        files.push(path);
    }
    Ok(FigureReport {
        id: id.to_string(),
        caption: fig.caption.clone(),
        files,
        checks,
    })
}

/// The checks as an aligned Markdown table: figure, check, value, limit, pass/FAIL.
pub fn check_table(reports: &[FigureReport]) -> String {
    let mut rows: Vec<[String; 5]> = vec![[
        "figure".into(),
        "check".into(),
        "value".into(),
        "limit".into(),
        "result".into(),
    ]];
    for r in reports {
        for c in &r.checks {
            rows.push([
                format!("Fig. {}", r.id),
                c.what.clone(),
                c.value.clone(),
                c.limit.clone(),
                if c.pass { "pass" } else { "FAIL" }.into(),
            ]);
        }
    }
    let width = |k: usize| rows.iter().map(|r| r[k].chars().count()).max().unwrap_or(0);
    let w: Vec<usize> = (0..5).map(width).collect();
    let line = |r: &[String; 5]| {
        let cells: Vec<String> = r
            .iter()
            .zip(&w)
            .map(|(c, &w)| format!("{c}{}", " ".repeat(w - c.chars().count())))
            .collect();
        format!("| {} |\n", cells.join(" | "))
    };
    let mut s = line(&rows[0]);
    let dashes: Vec<String> = w.iter().map(|&w| "-".repeat(w)).collect();
    s.push_str(&format!("|-{}-|\n", dashes.join("-|-")));
    for r in &rows[1..] {
        s.push_str(&line(r));
    }
    s
}

/// Whether every check of every report passed.
pub fn all_pass(reports: &[FigureReport]) -> bool {
    reports.iter().all(FigureReport::pass)
}

// ---------------------------------------------------------------------------------------
// helpers

type Made = (&'static str, Figure, Vec<Check>);
type Res<T> = dmpkit::Result<T>;

/// A number with 3 significant digits (scientific outside 10⁻² … 10⁴).
fn num(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-2..1e4).contains(&a) {
        format!("{v:.2e}")
    } else if a >= 100.0 {
        format!("{v:.1}")
    } else if a >= 1.0 {
        format!("{v:.3}")
    } else {
        format!("{v:.4}")
    }
}

fn below(what: impl Into<String>, v: f64, limit: f64) -> Check {
    Check {
        what: what.into(),
        value: num(v),
        limit: format!("< {}", num(limit)),
        pass: v < limit,
    }
}

fn above(what: impl Into<String>, v: f64, limit: f64) -> Check {
    Check {
        what: what.into(),
        value: num(v),
        limit: format!("> {}", num(limit)),
        pass: v > limit,
    }
}

fn percent_at_least(what: impl Into<String>, e: &Evaluation, limit: f64) -> Check {
    Check {
        what: what.into(),
        value: format!("{:.1} % ({}/{})", 100.0 * e.accuracy, e.correct, e.n),
        limit: format!("≥ {:.0} %", 100.0 * limit),
        pass: e.accuracy >= limit,
    }
}

/// `max − min` of the values.
fn range_of(v: &[f64]) -> f64 {
    let (lo, hi) = v
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
            (l.min(x), h.max(x))
        });
    hi - lo
}

fn rmse(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    (a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>() / n as f64).sqrt()
}

/// The Figure 1 demonstration and its DMP with the default fit (20 kernels).
fn fig1_model() -> Res<(Trajectory, DiscreteDmp)> {
    let demo = figure1_demo(0.001)?;
    let dmp = DiscreteDmp::learn(std::slice::from_ref(&demo), &LearnOptions::with_basis(20))?;
    Ok((demo, dmp))
}

fn xy(t: &[f64], v: &[f64]) -> Vec<(f64, f64)> {
    t.iter().copied().zip(v.iter().copied()).collect()
}

fn col(tr: &Trajectory, v: &[f64], j: usize) -> Vec<(f64, f64)> {
    let d = tr.dims();
    tr.t.iter()
        .enumerate()
        .map(|(k, &t)| (t, v[k * d + j]))
        .collect()
}

fn plane(tr: &Trajectory, a: usize, b: usize) -> Vec<(f64, f64)> {
    let d = tr.dims();
    tr.y.chunks(d).map(|p| (p[a], p[b])).collect()
}

fn yd(tr: &Trajectory) -> &[f64] {
    tr.yd.as_deref().unwrap_or(&[])
}

fn ydd(tr: &Trajectory) -> &[f64] {
    tr.ydd.as_deref().unwrap_or(&[])
}

const DEMO: &str = "demonstration";
const DMP: &str = "DMP";

// ---------------------------------------------------------------------------------------
// Figure 1

fn fig1() -> Res<Made> {
    let (demo, dmp) = fig1_model()?;
    let r = dmp.rollout(&RolloutOptions::default())?;
    // the paper's fit for comparison: LWR (eq. 2.14) with Schaal's widths, α_x = α_z/3, Euler
    let paper = DiscreteDmp::learn(
        std::slice::from_ref(&demo),
        &LearnOptions {
            n_basis: 20,
            ..LearnOptions::paper()
        },
    )?;
    let rp = paper.rollout(&RolloutOptions::default())?;
    let t = &demo.t;
    let want: Vec<(f64, f64, f64)> = t.iter().map(|&t| figure1(t)).collect();
    let (wy, wv, wa): (Vec<f64>, Vec<f64>, Vec<f64>) = (
        want.iter().map(|w| w.0).collect(),
        want.iter().map(|w| w.1).collect(),
        want.iter().map(|w| w.2).collect(),
    );
    let (ey, ev, ea) = (rmse(&wy, &r.y), rmse(&wv, yd(&r)), rmse(&wa, ydd(&r)));
    let (py, pa) = (rmse(&wy, &rp.y), rmse(&wa, ydd(&rp)));
    let worst_a = wa
        .iter()
        .zip(ydd(&r))
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let peak_a = wa.iter().map(|a| a.abs()).fold(0.0, f64::max);
    let checks = vec![
        below(
            "position RMSE, 20 kernels, default fit (range 1.0)",
            ey,
            5e-5,
        ),
        below("velocity RMSE (1/s; peak speed 4.1)", ev, 3e-3),
        below("acceleration RMSE (1/s²; peak 47)", ea, 0.3),
        below(
            "largest acceleration error / peak acceleration",
            worst_a / peak_a,
            0.02,
        ),
        above("paper's LWR: position RMSE / default's", py / ey, 100.0),
    ];
    let (dc, rc, pc) = (color(1), color(0), color(3));
    let quantity = |title: &str, ylab: &str, want: &[f64], got: &[f64], lwr: &[f64]| {
        Panel::new(title, "t (s)", ylab)
            .line(Line::new(xy(t, lwr), pc).width(1).label("paper's LWR"))
            .line(Line::new(xy(t, got), rc).label(DMP))
            .line(Line::new(xy(t, want), dc).dashed().label(DEMO))
    };
    let mut kernels = Panel::new(
        "kernels Ψᵢ(x(t)), equally spaced in time (dashed: the rest kernel)",
        "t (s)",
        "activation Ψᵢ",
    );
    let alpha_x = dmp.canonical().alpha_x;
    let basis = dmp.basis();
    for i in 0..basis.len() {
        // to 1.1 s: the rest kernel is centred one spacing after τ
        let pts: Vec<(f64, f64)> = (0..=550)
            .map(|k| {
                let t = k as f64 * 0.002;
                let x = (-alpha_x * t / dmp.tau()).exp();
                (t, basis.log_activation(i, x).exp())
            })
            .collect();
        let mut line = Line::new(pts, color(i)).width(1);
        if dmp.rest_kernel() && i + 1 == basis.len() {
            line = line.dashed();
        }
        kernels = kernels.line(line);
    }
    kernels.y_range = Some((0.0, 1.08));
    let fig = Figure {
        caption: format!(
            "Fig. 1 — discrete DMP, 20 kernels, least squares: RMSE {} (ÿ {} /s²); \
             the paper's LWR: {} (ÿ {} /s²)",
            num(ey),
            num(ea),
            num(py),
            num(pa)
        ),
        width: 1000,
        height: 720,
        rows: vec![
            Row::new(vec![
                quantity("position y", "y", &wy, &r.y, &rp.y).legend(Legend::LowerRight),
                quantity("velocity ẏ", "ẏ (1/s)", &wv, yd(&r), yd(&rp)),
            ]),
            Row::new(vec![
                quantity("acceleration ÿ", "ÿ (1/s²)", &wa, ydd(&r), ydd(&rp)),
                kernels,
            ]),
        ],
    };
    Ok(("fig01_discrete", fig, checks))
}

// ---------------------------------------------------------------------------------------
// Figure 2

fn fig2() -> Res<Made> {
    let demo = Trajectory::from_fn(2, 0.001, 1.0, |t, y| {
        y[0] = figure1(t).0;
        y[1] = min_jerk(t);
    })?;
    let dmp = DiscreteDmp::learn(std::slice::from_ref(&demo), &LearnOptions::default())?;
    let dt = 0.001;
    let r = dmp.rollout(&RolloutOptions {
        duration: Some(1.3),
        ..Default::default()
    })?;
    let tau = dmp.tau();
    let tr = dmp.transformation();
    let g = dmp.goal().to_vec();
    let st = dmp.start();
    let mut psi = vec![0.0; dmp.n_basis()];
    let alpha_x = dmp.canonical().alpha_x;
    let slices: [f64; 6] = [1.0, 0.5, 0.2, 0.05, 0.01, 1e-4];
    let (lo, hi, n) = (-0.3, 1.5, 10usize);
    let h = (hi - lo) / (n - 1) as f64;
    let mut panels = Vec::new();
    let mut last_dist = f64::NAN;
    let mut first_dist = f64::NAN;
    let mut last_cos = f64::NAN;
    for (si, &x) in slices.iter().enumerate() {
        let t = -tau * x.ln() / alpha_x;
        let k = ((t / dt).round() as usize).min(r.len() - 1);
        let z: Vec<f64> = (0..2).map(|j| tau * yd(&r)[2 * k + j]).collect();
        let mut f = [0.0; 2];
        dmp.forcing([x, 0.0], &st, &mut psi, &mut f);
        // ż at (y1, y2) with x and z as on the unperturbed trajectory (eq. 2.1)
        let zdot = |y: [f64; 2]| -> [f64; 2] {
            let mut out = [0.0; 2];
            for j in 0..2 {
                out[j] = (tr.alpha_z * (tr.beta_z * (g[j] - y[j]) - z[j]) + f[j]) / tau;
            }
            out
        };
        // the point where ż = 0: the attractor of this slice
        let fixed: Vec<f64> = (0..2)
            .map(|j| g[j] - z[j] / tr.beta_z + f[j] / (tr.alpha_z * tr.beta_z))
            .collect();
        let dist = ((fixed[0] - g[0]).powi(2) + (fixed[1] - g[1]).powi(2)).sqrt();
        let mut vs = Vec::new();
        let mut worst_cos: f64 = 1.0;
        for a in 0..n {
            for b in 0..n {
                let y = [lo + a as f64 * h, lo + b as f64 * h];
                let v = zdot(y);
                let to = [g[0] - y[0], g[1] - y[1]];
                let (nv, nt) = (v[0].hypot(v[1]), to[0].hypot(to[1]));
                if nt > 0.2 {
                    worst_cos = worst_cos.min((v[0] * to[0] + v[1] * to[1]) / (nv * nt));
                }
                vs.push((y, v));
            }
        }
        if si == 0 {
            first_dist = dist;
        }
        if si == slices.len() - 1 {
            last_dist = dist;
            last_cos = worst_cos;
        }
        let vmax = vs
            .iter()
            .map(|(_, v)| v[0].hypot(v[1]))
            .fold(0.0f64, f64::max)
            .max(1e-300);
        let mut p = Panel::new(format!("x = {x} (t = {:.2} s)", t.max(0.0)), "y₁", "y₂")
            .equal()
            .legend(Legend::LowerRight);
        p.x_range = Some((lo - 0.6 * h, hi + 0.6 * h));
        p.y_range = Some((lo - 0.6 * h, hi + 0.6 * h));
        p.arrow_color = Color3::ARROW;
        for (y, v) in vs {
            let m = v[0].hypot(v[1]);
            let len = 0.9 * h * (m / vmax).sqrt();
            let s = len / m.max(1e-300);
            p.arrows
                .push(((y[0], y[1]), (y[0] + v[0] * s, y[1] + v[1] * s)));
        }
        p = p.line(Line::new(plane(&r, 0, 1), GREY).width(1));
        let yk = r.position(k);
        let first = si == 0;
        p = p
            .marker((yk[0], yk[1]), color(0), first.then_some("y(t)"), None)
            .marker(
                (fixed[0], fixed[1]),
                color(2),
                first.then_some("ż = 0"),
                None,
            )
            .marker((g[0], g[1]), color(3), first.then_some("goal"), None);
        panels.push(p);
    }
    let over_time = |j: usize, name: &str| {
        let mut p = Panel::new(
            format!(
                "{name}(t): {}",
                if j == 0 {
                    "Fig. 1 trajectory"
                } else {
                    "minimum jerk"
                }
            ),
            "t (s)",
            name,
        )
        .line(Line::new(col(&r, &r.y, j), color(0)).label(DMP))
        .line(
            Line::new(col(&demo, &demo.y, j), color(1))
                .dashed()
                .label(DEMO),
        )
        .legend(Legend::LowerRight);
        for &x in &slices {
            let t = -tau * f64::ln(x) / alpha_x;
            p.vlines.push(t);
        }
        p.vline_label = Some("slices".into());
        p
    };
    let mut it = panels.into_iter();
    let mut row1 = vec![over_time(0, "y₁")];
    row1.extend(it.by_ref().take(3));
    let mut row2 = vec![over_time(1, "y₂")];
    row2.extend(it);
    let weights = vec![1.25, 1.0, 1.0, 1.0];
    let checks = vec![
        // Our check (no test): the attractor of the slice (where ż = 0) moves onto the goal
        // and every arrow points at the goal once the forcing term and the velocity have
        // decayed (x → 0).
        above("distance ż = 0 point to g at x = 1", first_dist, 0.1),
        below("distance ż = 0 point to g at x = 10⁻⁴", last_dist, 0.01),
        above("min cos(ż, g − y) at x = 10⁻⁴, grid", last_cos, 0.99),
    ];
    let fig = Figure {
        caption: "Fig. 2 — vector field (ż₁, ż₂) of a 2-D DMP at several phases x: the \
                  arrows converge to the goal (1, 1) as x → 0"
            .into(),
        width: 1250,
        height: 680,
        rows: vec![
            Row {
                panels: row1,
                weights: weights.clone(),
                height: 1.0,
            },
            Row {
                panels: row2,
                weights,
                height: 1.0,
            },
        ],
    };
    Ok(("fig02_vector_field", fig, checks))
}

/// Colours not in the palette.
struct Color3;
impl Color3 {
    const ARROW: chart::Rgb = chart::Rgb(60, 60, 60);
}

// ---------------------------------------------------------------------------------------
// Figure 3

fn fig3() -> Res<Made> {
    let demo = figure3_demo(0.001, 3.0)?;
    let dmp = RhythmicDmp::learn(&[demo], &LearnOptions::default())?;
    let period = dmp.period();
    // the paper's experiment: started at rest (not from the learned start velocity)
    let r = dmp.rollout(&RolloutOptions {
        duration: Some(4.0),
        start_velocity: Some(vec![0.0]),
        ..Default::default()
    })?;
    // the default rollout: from the demonstration's first sample and velocity
    let on = dmp.rollout(&RolloutOptions {
        duration: Some(4.0),
        ..Default::default()
    })?;
    let t = &r.t;
    let want: Vec<(f64, f64, f64)> = t.iter().map(|&t| figure3(t)).collect();
    let wy: Vec<f64> = want.iter().map(|w| w.0).collect();
    let wv: Vec<f64> = want.iter().map(|w| w.1).collect();
    let wa: Vec<f64> = want.iter().map(|w| w.2).collect();
    let range = 2.6;
    let after = rmse(&wy[1000..], &r.y[1000..]);
    let drift = rmse(&r.y[1000..2000], &r.y[3000..4000]);
    let checks = vec![
        below(
            "learned period − 1 s, absolute (s)",
            (period - 1.0).abs(),
            0.005,
        ),
        below(
            "RMSE after the first period (3 % of the range 2.6)",
            after,
            0.03 * range,
        ),
        below("period-to-period difference (no drift)", drift, 1e-4),
        below(
            "acceleration RMSE after the first period / acceleration range",
            rmse(&wa[1000..], &ydd(&r)[1000..]) / range_of(&wa),
            1e-3,
        ),
        below(
            "default start (learned velocity): acceleration RMSE / range, first period",
            rmse(&wa[..1000], &ydd(&on)[..1000]) / range_of(&wa),
            1e-3,
        ),
    ];
    let (dc, rc, oc) = (color(1), color(0), color(2));
    let quantity = |title: &str, ylab: &str, want: &[f64], got: &[f64], onc: &[f64]| {
        Panel::new(title, "t (s)", ylab)
            .line(
                Line::new(xy(t, onc), oc)
                    .width(1)
                    .label("DMP, default start"),
            )
            .line(Line::new(xy(t, got), rc).label("DMP from rest"))
            .line(Line::new(xy(t, want), dc).dashed().label(DEMO))
            .legend(Legend::LowerRight)
    };
    let tau = dmp.tau();
    let phase: Vec<(f64, f64)> = t
        .iter()
        .map(|&t| (t, dmpkit::canonical::wrap_angle(t / tau)))
        .collect();
    let mut phase_panel = Panel::new("phase φ (τφ̇ = 1), wrapped to [0, 2π)", "t (s)", "φ (rad)");
    let mut seg: Vec<(f64, f64)> = Vec::new();
    for &(t, p) in &phase {
        if seg.last().is_some_and(|l| p < l.1) {
            let label = phase_panel.lines.is_empty();
            let mut l = Line::new(std::mem::take(&mut seg), color(2));
            if label {
                l = l.label("φ");
            }
            phase_panel = phase_panel.line(l);
        }
        seg.push((t, p));
    }
    phase_panel = phase_panel
        .line(Line::new(seg, color(2)))
        .legend(Legend::UpperLeft);
    phase_panel.y_range = Some((0.0, 2.0 * PI * 1.08));
    let mut kernels = Panel::new(
        "von Mises kernels Ψᵢ(φ(t)), 20 per period",
        "t (s)",
        "activation Ψᵢ",
    );
    let basis = dmp.basis();
    for i in 0..basis.len() {
        let pts: Vec<(f64, f64)> = phase
            .iter()
            .take(2001)
            .step_by(2)
            .map(|&(t, p)| (t, basis.log_activation(i, p).exp()))
            .collect();
        kernels = kernels.line(Line::new(pts, color(i)).width(1));
    }
    kernels.y_range = Some((0.0, 1.08));
    let portrait = Panel::new("phase portrait: limit cycle", "y", "ẏ (1/s)")
        .line(
            Line::new(
                r.y.iter().copied().zip(yd(&r).iter().copied()).collect(),
                rc,
            )
            .label("DMP from rest"),
        )
        .line(
            Line::new(wy.iter().copied().zip(wv.iter().copied()).collect(), dc)
                .dashed()
                .label(DEMO),
        )
        .legend(Legend::UpperLeft);
    let fig = Figure {
        caption: format!(
            "Fig. 3 — rhythmic DMP, 20 kernels, default fit (least squares), started at rest: \
             RMSE after one period {} (ÿ clipped: the start from rest leaves the panel)",
            num(after)
        ),
        width: 1250,
        height: 680,
        rows: vec![
            Row::new(vec![
                quantity("position y", "y", &wy, &r.y, &on.y),
                quantity("velocity ẏ", "ẏ (1/s)", &wv, yd(&r), yd(&on)),
                {
                    let mut p = quantity("acceleration ÿ", "ÿ (1/s²)", &wa, ydd(&r), ydd(&on));
                    let (lo, hi) = wa
                        .iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
                            (l.min(x), h.max(x))
                        });
                    p.y_range = Some((lo - 0.35 * (hi - lo), hi + 0.2 * (hi - lo)));
                    p
                },
            ]),
            Row::new(vec![phase_panel, kernels, portrait]),
        ],
    };
    Ok(("fig03_rhythmic", fig, checks))
}

// ---------------------------------------------------------------------------------------
// Figure 4

fn fig4() -> Res<Made> {
    let (_, dmp) = fig1_model()?;
    let (y0, gb) = (dmp.y0()[0], dmp.goal()[0]);
    let base = dmp.rollout(&RolloutOptions::default())?;
    let goals: Vec<f64> = (0..10).map(|k| -1.0 + 2.0 * k as f64 / 9.0).collect();
    let mut worst_space: f64 = 0.0;
    let (mut pos_a, mut vel_a) = (
        Panel::new("(a) goal g from −1 to 1 in 10 steps", "t (s)", "y"),
        Panel::new("(a) velocity, same goals", "t (s)", "ẏ (1/s)"),
    );
    for (i, &g) in goals.iter().enumerate() {
        let r = dmp.rollout(&RolloutOptions {
            goal: Some(vec![g]),
            ..Default::default()
        })?;
        let k = (g - y0) / (gb - y0);
        for (a, b) in r.y.iter().zip(&base.y) {
            let want = y0 + k * (b - y0);
            worst_space = worst_space.max((a - want).abs() / (k.abs() * (gb - y0).abs()));
        }
        let c = color(i);
        pos_a = pos_a.line(Line::new(xy(&r.t, &r.y), c).label(format!("g = {g:.2}")));
        vel_a = vel_a.line(Line::new(xy(&r.t, yd(&r)), c));
    }
    pos_a.legend = Legend::MiddleRight;
    pos_a.x_range = Some((0.0, 1.45));
    vel_a.x_range = pos_a.x_range;
    // (b): τ with RK4 and dt ∝ τ, as the temporal-invariance test does
    let demo = figure1_demo(0.001)?;
    let rk = DiscreteDmp::learn(
        &[demo],
        &LearnOptions {
            integrator: Integrator::Rk4,
            ..Default::default()
        },
    )?;
    let rk_base = rk.rollout(&RolloutOptions::default())?;
    let taus: Vec<f64> = (0..10)
        .map(|k| 0.15 + (1.7 - 0.15) * k as f64 / 9.0)
        .collect();
    let (mut worst_time, mut worst_vel): (f64, f64) = (0.0, 0.0);
    let (mut pos_b, mut vel_b) = (
        Panel::new("(b) τ from 0.15 s to 1.7 s", "t (s)", "y"),
        Panel::new("(b) velocity, same τ", "t (s)", "ẏ (1/s)"),
    );
    for (i, &k) in taus.iter().enumerate() {
        let r = rk.rollout(&RolloutOptions {
            tau: Some(k),
            dt: Some(0.001 * k),
            duration: Some(k),
            ..Default::default()
        })?;
        for j in 0..rk_base.len().min(r.len()) {
            worst_time = worst_time.max((r.y[j] - rk_base.y[j]).abs());
            worst_vel = worst_vel.max((yd(&r)[j] * k - yd(&rk_base)[j]).abs());
        }
        let c = color(i);
        pos_b = pos_b.line(Line::new(xy(&r.t, &r.y), c).label(format!("τ = {k:.2} s")));
        vel_b = vel_b.line(Line::new(xy(&r.t, yd(&r)), c));
    }
    pos_b.legend = Legend::MiddleRight;
    pos_b.x_range = Some((0.0, 2.4));
    vel_b.x_range = pos_b.x_range;
    let checks = vec![
        below(
            "spatial invariance: max deviation from y0 + k(y − y0), relative",
            worst_space,
            1e-9,
        ),
        below(
            "temporal invariance (RK4): max deviation of y",
            worst_time,
            1e-6,
        ),
        below(
            "temporal invariance: max deviation of kẏ (1/s)",
            worst_vel,
            1e-5,
        ),
    ];
    let fig = Figure {
        caption: "Fig. 4 — invariance of the Fig. 1 DMP: (a) new goals scale the movement in \
                  space (mirrored for g < y0), (b) new τ stretch it in time"
            .into(),
        width: 1100,
        height: 720,
        rows: vec![Row::new(vec![pos_a, pos_b]), Row::new(vec![vel_a, vel_b])],
    };
    Ok(("fig04_invariance", fig, checks))
}

// ---------------------------------------------------------------------------------------
// Figure 5

fn extent(y: &[f64], dims: usize, axis: usize) -> f64 {
    let v: Vec<f64> = y.iter().skip(axis).step_by(dims).copied().collect();
    v.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b))
        - v.iter().fold(f64::INFINITY, |a, &b| a.min(b))
}

fn fig5() -> Res<Made> {
    // a cursive "e"-like stroke from (0,0) to (1,0.2), as in tests/frames.rs
    let letter = Trajectory::from_fn(2, 0.001, 1.0, |t, y| {
        let s = min_jerk(t);
        y[0] = s + 0.3 * (2.0 * PI * s).sin() * (1.0 - s);
        y[1] = 0.2 * s + 0.35 * (PI * s).sin().powi(2) * (2.0 * PI * s).cos();
    })?;
    let with = DiscreteDmp::learn(std::slice::from_ref(&letter), &LearnOptions::with_basis(30))?;
    let without = DiscreteDmp::learn(
        std::slice::from_ref(&letter),
        &LearnOptions {
            n_basis: 30,
            scaling: Some(ForcingScale::Amplitude),
            ..Default::default()
        },
    )?;
    let g = with.goal().to_vec();
    let size = extent(&letter.y, 2, 0).max(extent(&letter.y, 2, 1));
    let replay = |dmp: &DiscreteDmp, goal: &[f64]| -> Res<(Trajectory, f64)> {
        let base = dmp.rollout(&RolloutOptions::default())?;
        let r = dmp.rollout(&RolloutOptions {
            goal: Some(goal.to_vec()),
            ..Default::default()
        })?;
        let k = [goal[0] / g[0], goal[1] / g[1]];
        let mut worst: f64 = 0.0;
        for i in 0..r.len() {
            for j in 0..2 {
                worst = worst.max((r.y[2 * i + j] - k[j] * base.y[2 * i + j]).abs() / k[j].abs());
            }
        }
        Ok((r, worst / size))
    };
    let slight = [g[0] * 1.1, g[1] * 1.1];
    let far = [g[0] * 3.0, g[1] * 3.0];
    let (ws_r, ws) = replay(&with, &slight)?;
    let (wf_r, wf) = replay(&with, &far)?;
    let (ns_r, ns) = replay(&without, &slight)?;
    let (nf_r, nf) = replay(&without, &far)?;
    let panel = |title: &str, r: &Trajectory, target: [f64; 2], err: f64| {
        Panel::new(format!("{title}: shape error {}", num(err)), "y₁", "y₂")
            .equal()
            .legend(Legend::UpperLeft)
            .line(
                Line::new(plane(&letter, 0, 1), color(0))
                    .width(1)
                    .label("demonstration (to Target₀)"),
            )
            .line(
                Line::new(plane(r, 0, 1), color(3))
                    .width(2)
                    .label("DMP to Target₁"),
            )
            .marker((0.0, 0.0), color(2), Some("start"), None)
            .marker((g[0], g[1]), color(0), None, Some("Target₀"))
            .marker((target[0], target[1]), color(3), None, Some("Target₁"))
    };
    let checks = vec![
        below("with (g − y0), goal ×1.1: shape error / size", ws, 1e-9),
        below("with (g − y0), goal ×3: shape error / size", wf, 1e-9),
        above("without (g − y0), goal ×3: shape error / size", nf, 0.3),
        above("without: far error / slight error", nf / ns, 3.0),
    ];
    let fig = Figure {
        caption: "Fig. 5 — a cursive letter with its goal moved: with the (g − y0) factor \
                  it is zoomed (a, c); without it a far goal distorts it (b, d)"
            .into(),
        width: 1000,
        height: 760,
        rows: vec![
            Row::new(vec![
                panel("(a) with (g − y0), small shift", &ws_r, slight, ws),
                panel("(b) without, small shift", &ns_r, slight, ns),
            ]),
            Row::new(vec![
                panel("(c) with (g − y0), large shift", &wf_r, far, wf),
                panel("(d) without, large shift", &nf_r, far, nf),
            ]),
        ],
    };
    Ok(("fig05_letter", fig, checks))
}

// ---------------------------------------------------------------------------------------
// Figure 8

fn fig8() -> Res<Made> {
    let demo = dmpkit::demos::reach(&[0.0; 3], &[1.0; 3], 0.001, 1.0)?;
    let dmp = DiscreteDmp::learn(&[demo], &LearnOptions::default())?;
    let (center, radius) = ([0.5, 0.5, 0.5], 0.1);
    let dist = |p: &[f64]| {
        ((p[0] - center[0]).powi(2) + (p[1] - center[1]).powi(2) + (p[2] - center[2]).powi(2))
            .sqrt()
    };
    // projections: top view (x, y), and distance along / from the line through the
    // origin and the goal (the sphere's centre is on it, so there the sphere is a disc
    // of its true radius and a path outside the disc is outside the sphere)
    let s3 = 3f64.sqrt();
    let along = |p: &[f64]| {
        let s = (p[0] + p[1] + p[2]) / s3;
        let q = [p[0] - s / s3, p[1] - s / s3, p[2] - s / s3];
        (s, (q[0] * q[0] + q[1] * q[1] + q[2] * q[2]).sqrt())
    };
    let mut top = Panel::new("(a) top view", "x", "y")
        .equal()
        .legend(Legend::UpperLeft);
    let mut diag = Panel::new(
        "(c) side view: distance from the start–goal line (1,1,1)/√3, true to scale",
        "distance along the line",
        "distance from the line",
    )
    .equal()
    .legend(Legend::UpperRight);
    diag.y_range = Some((-0.12, 0.3));
    let mut clear = Panel::new(
        "(b) clearance: distance to the sphere's surface",
        "t (s)",
        "clearance",
    )
    .legend(Legend::UpperRight);
    let (mut worst_clear, mut worst_goal) = (f64::INFINITY, 0.0f64);
    for k in 0..20 {
        let a = 2.0 * PI * k as f64 / 20.0;
        let start = vec![0.1 * a.cos(), 0.1 * a.sin(), 0.05 * (2.0 * a).sin()];
        let mut avoid = ObstacleAvoidance::new(3, vec![Obstacle { center, radius }])?;
        let r = dmp.rollout_with(
            &RolloutOptions {
                start: Some(start),
                duration: Some(2.0),
                ..Default::default()
            },
            &mut [&mut avoid],
            |_, _| {},
        )?;
        let mut c_t = Vec::with_capacity(r.len());
        for (i, p) in r.y.chunks(3).enumerate() {
            let c = dist(p) - radius;
            worst_clear = worst_clear.min(c);
            c_t.push((r.t[i], c));
        }
        let end = &r.y[r.y.len() - 3..];
        worst_goal = worst_goal.max(end.iter().map(|v| (v - 1.0).abs()).fold(0.0, f64::max));
        let c = color(k % 10);
        let first = k == 0;
        let mut l1 = Line::new(plane(&r, 0, 1), c).width(1);
        let mut l2 = Line::new(r.y.chunks(3).map(along).collect(), c).width(1);
        let mut l3 = Line::new(c_t, c).width(1);
        if first {
            l1 = l1.label("20 reaches with avoidance");
            l2 = l2.label("20 reaches with avoidance");
            l3 = l3.label("20 reaches");
        }
        top = top.line(l1);
        diag = diag.line(l2);
        clear = clear.line(l3);
    }
    // without avoidance the reach passes through the sphere
    let nominal = dmp.rollout(&RolloutOptions {
        start: Some(vec![0.1, 0.0, 0.0]),
        ..Default::default()
    })?;
    let closest = nominal.y.chunks(3).map(dist).fold(f64::INFINITY, f64::min);
    let green = chart::Rgb(0, 128, 0);
    top = top.line(
        Line::new(plane(&nominal, 0, 1), green)
            .dashed()
            .width(2)
            .label("no avoidance"),
    );
    diag = diag.line(
        Line::new(nominal.y.chunks(3).map(along).collect(), green)
            .dashed()
            .width(2)
            .label("no avoidance"),
    );
    clear = clear.line(
        Line::new(
            nominal
                .y
                .chunks(3)
                .enumerate()
                .map(|(i, p)| (nominal.t[i], dist(p) - radius))
                .collect(),
            green,
        )
        .dashed()
        .label("no avoidance"),
    );
    clear = clear.line(Line::new(vec![(0.0, 0.0), (2.0, 0.0)], chart::BLACK_).width(1));
    let sphere = |c: (f64, f64)| Disc {
        center: c,
        radius,
        color: color(3),
        label: Some("obstacle r = 0.1".into()),
    };
    top.discs.push(sphere((0.5, 0.5)));
    diag.discs.push(sphere(along(&center)));
    top = top.marker((1.0, 1.0), chart::BLACK_, Some("goal"), None);
    diag = diag.marker(along(&[1.0, 1.0, 1.0]), chart::BLACK_, Some("goal"), None);
    let checks = vec![
        above(
            "smallest clearance to the sphere (r = 0.1), 20 starts",
            worst_clear,
            0.0,
        ),
        below("worst final distance to g = (1,1,1)", worst_goal, 1e-3),
        below(
            "without avoidance: closest approach to the centre",
            closest,
            radius,
        ),
    ];
    let fig = Figure {
        caption: format!(
            "Fig. 8 — obstacle avoidance (eq. 3.2–3.4): 20 reaches to (1,1,1) around a sphere; \
             smallest clearance {}",
            num(worst_clear)
        ),
        width: 1100,
        height: 860,
        rows: vec![
            Row::new(vec![top, clear]),
            Row {
                panels: vec![diag],
                weights: Vec::new(),
                height: 0.62,
            },
        ],
    };
    Ok(("fig08_obstacle", fig, checks))
}

// ---------------------------------------------------------------------------------------
// Figure 10

fn fig10() -> Res<Made> {
    let bump = |p: f64, c: f64, w: f64| {
        let d = wrap_pi(2.0 * PI * p - 2.0 * PI * c);
        (-d * d / (2.0 * w * w)).exp()
    };
    let pattern =
        |p: f64| bump(p, 0.0, 0.6) - 0.5 * bump(p, 0.55, 0.25) - 0.5 * bump(p, 0.75, 0.25);
    let demo = Trajectory::from_fn(1, 0.001, 3.0, |t, y| y[0] = pattern(t))?;
    let dmp = RhythmicDmp::learn(&[demo], &LearnOptions::with_basis(30))?;
    let tau = dmp.tau();
    let dt = 0.001;
    let mut st = dmp.start();
    let mut af = AdaptiveFrequency::new(10.0);
    let mut beats = BeatTracker::default();
    let (mut theta, mut beat_no) = (0.0f64, 0usize);
    let mut errors = Vec::new();
    let mut beat_times = Vec::new();
    let mut acc = Vec::new();
    let mut freq_metro = Vec::new();
    let mut freq_dmp = Vec::new();
    let mut early = Vec::new();
    let mut late = Vec::new();
    let t_end = 160.0;
    let steps = (t_end / dt) as usize;
    let metronome = |t: f64| {
        let u = ((t - 20.0) / 120.0).clamp(0.0, 1.0);
        0.15 * (0.5f64 / 0.15).powf(u * u * (3.0 - 2.0 * u))
    };
    for k in 0..steps {
        let t = k as f64 * dt;
        let f = metronome(t);
        let before = theta;
        theta += 2.0 * PI * f * dt;
        if k == 0 || (theta / (2.0 * PI)).floor() > (before / (2.0 * PI)).floor() {
            beats.beat(t);
            beat_times.push(t);
            beat_no += 1;
            if beat_no >= 3 {
                errors.push((t, wrap_pi(st.phase[0]).abs()));
            }
        }
        if let Some((phase, w)) = beats.estimate(t) {
            af.phase_ext = phase;
            af.omega_ext = Some(w * tau);
        }
        dmp.step_coupled(&mut st, dt, &mut [&mut af])?;
        acc.push((t, st.ydd[0]));
        if k % 20 == 0 {
            freq_metro.push((t, f));
            freq_dmp.push((t, af.omega / tau / (2.0 * PI)));
        }
        if (14.0..14.0 + 1.0 / 0.15).contains(&t) {
            early.push((st.phase[0], st.y[0]));
        }
        if t > t_end - 2.0 {
            late.push((st.phase[0], st.y[0]));
        }
    }
    let final_f = af.omega / tau / (2.0 * PI);
    let learned = dmp.rollout(&RolloutOptions {
        duration: Some(3.0),
        ..Default::default()
    })?;
    let at_phase = |phi: f64| {
        let k = 2000 + ((phi / (2.0 * PI)) * 1000.0).round() as usize;
        learned.y[k.min(learned.y.len() - 1)]
    };
    let worst_shape = late
        .iter()
        .step_by(97)
        .map(|&(phi, y)| (y - at_phase(phi)).abs())
        .fold(0.0f64, f64::max);
    let worst = errors.iter().map(|e| e.1).fold(0.0f64, f64::max);
    let first = errors.first().map_or(f64::NAN, |e| e.1);
    let checks = vec![
        below("phase error at the 3rd beat (rad)", first, 0.01),
        below("worst phase error at beats 3… (rad)", worst, 0.15),
        below(
            "final frequency − 0.5 Hz, absolute (Hz)",
            (final_f - 0.5).abs(),
            1e-3,
        ),
        below(
            "waveform at 0.5 Hz vs learned, max deviation",
            worst_shape,
            0.02,
        ),
    ];
    let acc_panel = |title: &str, range: (f64, f64)| {
        let pts: Vec<(f64, f64)> = acc
            .iter()
            .filter(|p| p.0 >= range.0 && p.0 <= range.1)
            .copied()
            .collect();
        let mut p = Panel::new(title, "t (s)", "ÿ (1/s²)")
            .line(Line::new(pts, color(0)).width(1).label("DMP ÿ"))
            .legend(Legend::UpperLeft);
        p.vlines = beat_times
            .iter()
            .copied()
            .filter(|t| *t >= range.0 && *t <= range.1)
            .collect();
        p.vline_label = Some("metronome beats".into());
        p.x_range = Some(range);
        p
    };
    let freq = Panel::new("frequency", "t (s)", "f (Hz)")
        .line(Line::new(freq_dmp, color(0)).width(1).label("DMP ω/(2πτ)"))
        .line(Line::new(freq_metro, color(1)).dashed().label("metronome"))
        .legend(Legend::LowerRight);
    let mut err_panel = Panel::new("phase error at each beat", "t (s)", "|φ − 2πk| (rad)").line(
        Line::new(errors.clone(), color(3))
            .width(1)
            .label("beats 3…"),
    );
    for &(t, e) in &errors {
        err_panel.markers.push(chart::Marker {
            at: (t, e),
            color: color(3),
            size: 2,
            label: None,
            text: None,
        });
    }
    let wave_pts = |v: &[(f64, f64)]| {
        let mut s: Vec<(f64, f64)> = v.to_vec();
        s.sort_by(|a, b| a.0.total_cmp(&b.0));
        s
    };
    let learned_curve: Vec<(f64, f64)> = (0..=200)
        .map(|i| {
            let phi = 2.0 * PI * i as f64 / 200.0;
            (phi, at_phase(phi))
        })
        .collect();
    let wave = Panel::new("waveform over the phase", "φ (rad)", "y")
        .line(
            Line::new(wave_pts(&early), color(2))
                .width(3)
                .label("at 0.15 Hz"),
        )
        .line(Line::new(wave_pts(&late), color(0)).label("at 0.5 Hz"))
        .line(
            Line::new(learned_curve, color(1))
                .dashed()
                .label("learned (1 Hz)"),
        )
        .legend(Legend::UpperRight);
    let fig = Figure {
        caption: "Fig. 10 — adaptive frequency (eq. 3.7): a drumming pattern locks to a \
                  metronome from rest within two beats and follows it from 0.15 to 0.5 Hz"
            .into(),
        width: 1250,
        height: 860,
        rows: vec![
            Row::new(vec![acc_panel(
                "(a) desired acceleration, whole run",
                (0.0, t_end),
            )]),
            Row::new(vec![
                acc_panel("(b) zoom: start from rest, 0.15 Hz", (0.0, 24.0)),
                acc_panel("(c) zoom: end, 0.5 Hz", (t_end - 10.0, t_end)),
            ]),
            Row::new(vec![freq, err_panel, wave]),
        ],
    };
    Ok(("fig10_adaptive_frequency", fig, checks))
}

// ---------------------------------------------------------------------------------------
// Figure 11

struct HoldRun {
    t: Vec<f64>,
    y: Vec<f64>,
    ya: Vec<f64>,
    yd: Vec<f64>,
    x: Vec<f64>,
    cmd: Vec<f64>,
    ratio: f64,
    late: f64,
    max_err: f64,
    after: f64,
    ya_end: f64,
    y_end: f64,
}

fn hold_run(dmp: &DiscreteDmp, coupled: bool) -> Res<HoldRun> {
    let mut st = dmp.start();
    let mut mass = PointMass::new(&st.y);
    let mut hold = Holding::new(&st.y);
    let mut run = HoldRun {
        t: Vec::new(),
        y: Vec::new(),
        ya: Vec::new(),
        yd: Vec::new(),
        x: Vec::new(),
        cmd: Vec::new(),
        ratio: 0.0,
        late: 0.0,
        max_err: 0.0,
        after: 0.0,
        ya_end: 0.0,
        y_end: 0.0,
    };
    let (mut x_start, mut x_end, mut x_late) = (0.0, 0.0, 0.0);
    let dt = 0.001;
    for k in 0..4000 {
        let t = k as f64 * dt;
        let blocked = (0.35..0.9).contains(&t);
        mass.step(dt, &st.y, &st.yd, blocked)?;
        if coupled {
            hold.actual.copy_from_slice(&mass.y);
            dmp.step_coupled(&mut st, dt, &mut [&mut hold])?;
        } else {
            dmp.step(&mut st, dt, &Coupling::default())?;
        }
        if k == 350 {
            x_start = st.phase[0];
        }
        if k == 500 {
            x_late = st.phase[0];
        }
        if k == 900 {
            x_end = st.phase[0];
        }
        run.max_err = run.max_err.max((st.y[0] - mass.y[0]).abs());
        if t >= 0.9 {
            run.after = run.after.max(mass.command[0].abs());
        }
        if t <= 2.5 {
            run.t.push(t);
            run.y.push(st.y[0]);
            run.ya.push(mass.y[0]);
            run.yd.push(st.yd[0]);
            run.x.push(st.phase[0]);
            run.cmd.push(mass.command[0]);
        }
    }
    run.ratio = x_end / x_start;
    run.late = x_end / x_late;
    run.ya_end = mass.y[0];
    run.y_end = st.y[0];
    Ok(run)
}

fn ln(v: &[f64]) -> Vec<f64> {
    v.iter().map(|x| x.max(1e-300).ln()).collect()
}

fn fig11() -> Res<Made> {
    let (_, dmp) = fig1_model()?;
    let c = hold_run(&dmp, true)?;
    let u = hold_run(&dmp, false)?;
    let g = dmp.goal()[0];
    let checks = vec![
        above(
            "coupled: x(0.9 s)/x(0.5 s), phase nearly stopped",
            c.late,
            0.5,
        ),
        below(
            "phase advance over the hold, ln x(0.9)/x(0.35), coupled / uncoupled",
            c.ratio.ln() / u.ratio.ln(),
            0.5,
        ),
        below(
            "final distance of y and yₐ to g (coupled)",
            (c.ya_end - g).abs().max((c.y_end - g).abs()),
            1e-3,
        ),
        below(
            "max tracking error y − yₐ, coupled / uncoupled",
            c.max_err / u.max_err,
            0.25,
        ),
        below(
            "PD command after release, coupled / uncoupled",
            c.after / u.after,
            0.25,
        ),
    ];
    let held = |mut p: Panel| {
        p.spans.push((0.35, 0.9));
        p.span_label = Some("held".into());
        p
    };
    let (cc, uc, ac) = (color(0), GREY, color(1));
    let pos = held(
        Panel::new("(a) position", "t (s)", "y")
            .line(Line::new(xy(&c.t, &c.y), cc).label("DMP y, coupled"))
            .line(
                Line::new(xy(&c.t, &c.ya), ac)
                    .dotted()
                    .width(3)
                    .label("point mass yₐ"),
            )
            .line(
                Line::new(xy(&u.t, &u.y), uc)
                    .dashed()
                    .label("DMP y, uncoupled"),
            )
            .legend(Legend::LowerRight),
    );
    let vel = held(
        Panel::new("(b) velocity", "t (s)", "ẏ (1/s)")
            .line(Line::new(xy(&c.t, &c.yd), cc).label("coupled"))
            .line(Line::new(xy(&u.t, &u.yd), uc).dashed().label("uncoupled")),
    );
    let phase = held(
        Panel::new("(c) phase: ln x (slope −α_x/τ when free)", "t (s)", "ln x")
            .line(Line::new(xy(&c.t, &ln(&c.x)), cc).label("coupled"))
            .line(
                Line::new(xy(&u.t, &ln(&u.x)), uc)
                    .dashed()
                    .label("uncoupled"),
            )
            .legend(Legend::UpperRight),
    );
    let cmd = held(
        Panel::new(
            "(d) PD command of the point mass",
            "t (s)",
            "command ÿₐ (1/s²)",
        )
        .line(Line::new(xy(&c.t, &c.cmd), cc).label("coupled"))
        .line(Line::new(xy(&u.t, &u.cmd), uc).dashed().label("uncoupled")),
    );
    let fig = Figure {
        caption: "Fig. 11 — holding (eq. 3.8–3.11): the mass is blocked for 0.35–0.9 s; the \
                  coupled DMP waits and resumes without a large command"
            .into(),
        width: 1100,
        height: 720,
        rows: vec![Row::new(vec![pos, vel]), Row::new(vec![phase, cmd])],
    };
    Ok(("fig11_holding", fig, checks))
}

// ---------------------------------------------------------------------------------------
// Figure 13

fn groups(e: &Evaluation) -> Vec<usize> {
    let mut out = Vec::new();
    for i in 1..e.labels.len() {
        if e.labels[i] != e.labels[i - 1] {
            out.push(i);
        }
    }
    out
}

fn fig13(lasa: Option<&Path>) -> Res<Made> {
    let (set, name, dtw, lasa_used) = match lasa {
        Some(dir) => {
            let all = Dataset::load_dir(dir)?;
            let set = all
                .filter_classes(|c| !is_multi_pattern(c))
                .first_per_class(5);
            let n = format!("LASA handwriting, {} classes × 5", set.classes.len());
            (
                set,
                n,
                DtwOptions {
                    stride: 20,
                    band: None,
                },
                true,
            )
        }
        None => (
            dmpkit::recognize::synthetic::strokes(5, 7),
            format!(
                "synthetic strokes, {} classes × 5",
                dmpkit::recognize::synthetic::CLASSES
            ),
            DtwOptions::default(),
            false,
        ),
    };
    let forcing = evaluate(
        &set,
        &Method::dmp(20, Feature::Forcing),
        Transform::None,
        true,
    )?;
    let weights = evaluate(
        &set,
        &Method::dmp(20, Feature::Weights),
        Transform::None,
        true,
    )?;
    let forcing_rs = evaluate(
        &set,
        &Method::dmp(20, Feature::Forcing),
        Transform::Rescale,
        false,
    )?;
    let dtw_plain = evaluate(&set, &Method::Dtw(dtw), Transform::None, true)?;
    let dtw_rs = evaluate(&set, &Method::Dtw(dtw), Transform::Rescale, false)?;
    let changed = forcing
        .predicted
        .iter()
        .zip(&forcing_rs.predicted)
        .filter(|(a, b)| a != b)
        .count();
    let mut checks = Vec::new();
    if lasa_used {
        // tests/recognize.rs, lasa_if_present
        checks.push(percent_at_least(
            "DMP forcing profile, 1-NN",
            &forcing,
            0.97,
        ));
        checks.push(percent_at_least(
            "DMP forcing profile after rescaling 1.0…2.0",
            &forcing_rs,
            0.97,
        ));
        checks.push(Check {
            what: "paper's DMP weights, 1-NN (test: < 60 % on LASA)".into(),
            value: format!("{:.1} %", 100.0 * weights.accuracy),
            limit: "< 60 %".into(),
            pass: weights.accuracy < 0.6,
        });
        checks.push(Check {
            what: "DTW, 1-NN".into(),
            value: format!(
                "{:.1} % ({}/{})",
                100.0 * dtw_plain.accuracy,
                dtw_plain.correct,
                dtw_plain.n
            ),
            limit: "> 95 %".into(),
            pass: dtw_plain.accuracy > 0.95,
        });
        checks.push(Check {
            what: "DTW after rescaling 1.0…2.0 (falls by > 5 points)".into(),
            value: format!("{:.1} %", 100.0 * dtw_rs.accuracy),
            limit: format!("< {:.1} %", 100.0 * (dtw_plain.accuracy - 0.05)),
            pass: dtw_rs.accuracy < dtw_plain.accuracy - 0.05,
        });
    } else {
        // tests/recognize.rs, synthetic_pipeline_recognizes_shapes and the invariance test
        checks.push(percent_at_least(
            "DMP forcing profile, 1-NN",
            &forcing,
            0.95,
        ));
        checks.push(percent_at_least("DTW, 1-NN", &dtw_plain, 0.9));
        checks.push(Check {
            what: "predictions changed by rescaling 1.0…2.0 (DMP)".into(),
            value: format!("{changed}"),
            limit: "= 0".into(),
            pass: changed == 0,
        });
        checks.push(Check {
            what: "DTW after rescaling (information)".into(),
            value: format!("{:.1} %", 100.0 * dtw_rs.accuracy),
            limit: "–".into(),
            pass: true,
        });
    }
    let gs = groups(&forcing);
    let n = forcing.n;
    let matrix = |title: String, e: &Evaluation, black: f64, white: f64| {
        let mut p = Panel::new(title, "instance", "instance");
        let m = e.matrix.as_ref().expect("kept");
        p.heatmap = Some(Heatmap {
            n: m.n,
            values: m.values.clone(),
            black,
            white,
            groups: gs.clone(),
        });
        p
    };
    let dm = dtw_plain.matrix.as_ref().expect("kept");
    let mut off: Vec<f64> = (0..n)
        .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
        .map(|(i, j)| dm.get(i, j))
        .collect();
    off.sort_by(f64::total_cmp);
    let median = off.get(off.len() / 2).copied().unwrap_or(1.0).max(1e-300);
    let mut bar = Panel::new("correlation", "", "");
    bar.colorbar = Some((0.0, 1.0));
    let pct = |e: &Evaluation| format!("{:.0} %", 100.0 * e.accuracy);
    let fig = Figure {
        caption: format!(
            "Fig. 13 — recognition on {name}: similarity in grey levels (black = 1, white ≤ 0), \
             leave-one-out 1-NN"
        ),
        width: 1350,
        height: 520,
        rows: vec![Row {
            panels: vec![
                matrix(
                    format!("(a) DMP forcing profile: {}", pct(&forcing)),
                    &forcing,
                    1.0,
                    0.0,
                ),
                matrix(
                    format!("(b) paper's DMP weights: {}", pct(&weights)),
                    &weights,
                    1.0,
                    0.0,
                ),
                matrix(
                    format!(
                        "(c) DTW distance (black 0, white ≥ median): {}; rescaled {}",
                        pct(&dtw_plain),
                        pct(&dtw_rs)
                    ),
                    &dtw_plain,
                    0.0,
                    median,
                ),
                bar,
            ],
            weights: vec![1.0, 1.0, 1.0, 0.32],
            height: 1.0,
        }],
    };
    Ok(("fig13_recognition", fig, checks))
}

// ---------------------------------------------------------------------------------------
// Figure 14

/// The Figure 14 shape in local coordinates: from (0,0) to (1,0) with a loop in the middle.
fn looped(t: f64) -> [f64; 2] {
    let s = min_jerk(t);
    [
        s + 0.25 * (2.0 * PI * s).sin(),
        0.25 * (1.0 - (2.0 * PI * s).cos()),
    ]
}

fn demo_at(angle: f64, dims: usize) -> Res<Trajectory> {
    Trajectory::from_fn(dims, 0.001, 1.0, |t, y| {
        let [a, b] = looped(t);
        let (c, s) = (angle.cos(), angle.sin());
        y[0] = c * a - s * b;
        y[1] = s * a + c * b;
        if dims == 3 {
            y[2] = 0.0;
        }
    })
}

/// Replay colours of Figure 14 (no red: red is the learned movement).
const REPLAY: [chart::Rgb; 6] = [
    chart::PALETTE[0],
    chart::PALETTE[1],
    chart::PALETTE[2],
    chart::PALETTE[4],
    chart::PALETTE[5],
    chart::PALETTE[9],
];

fn fig14() -> Res<Made> {
    // the test: local frame learned at 45°, 10°, 0° (2-D and 3-D), replayed to six goals
    let mut worst_local: f64 = 0.0;
    let mut worst_repro: f64 = 0.0;
    for dims in [2, 3] {
        for deg in [45.0f64, 10.0, 0.0] {
            let demo = demo_at(deg.to_radians(), dims)?;
            let dmp =
                LocalFrameDmp::learn(std::slice::from_ref(&demo), &LearnOptions::with_basis(30))?;
            let base = dmp.rollout(None, None, &RolloutOptions::default())?;
            for k in 0..6 {
                let a = (k as f64 * 60.0).to_radians();
                for radius in [0.5 + 0.25 * k as f64, 1.0] {
                    let mut goal = vec![radius * a.cos(), radius * a.sin()];
                    if dims == 3 {
                        goal.push(0.0);
                    }
                    let start = vec![0.0; dims];
                    let r = dmp.rollout(Some(&start), Some(&goal), &RolloutOptions::default())?;
                    let (c, s) = ((a - deg.to_radians()).cos(), (a - deg.to_radians()).sin());
                    for i in 0..r.len() {
                        let p = &base.y[i * dims..i * dims + 2];
                        let want = [
                            radius * (c * p[0] - s * p[1]),
                            radius * (s * p[0] + c * p[1]),
                        ];
                        worst_local = worst_local
                            .max((r.y[i * dims] - want[0]).abs())
                            .max((r.y[i * dims + 1] - want[1]).abs());
                    }
                }
            }
            worst_repro = worst_repro.max(rmse(&demo.y, &base.y));
        }
    }
    // Figure 14b: Cartesian 10° → 90° magnifies
    let demo10 = demo_at(10f64.to_radians(), 2)?;
    let cart10 = DiscreteDmp::learn(std::slice::from_ref(&demo10), &LearnOptions::with_basis(30))?;
    let local10 =
        LocalFrameDmp::learn(std::slice::from_ref(&demo10), &LearnOptions::with_basis(30))?;
    let r90 = cart10.rollout(&RolloutOptions {
        goal: Some(vec![0.0, 1.0]),
        ..Default::default()
    })?;
    let l90 = local10.rollout(None, Some(&[0.0, 1.0]), &RolloutOptions::default())?;
    let size = |y: &[f64]| extent(y, 2, 0).max(extent(y, 2, 1));
    let (mag_c, mag_l) = (
        size(&r90.y) / size(&demo10.y),
        size(&l90.y) / size(&demo10.y),
    );
    let goal_offset = LearnOptions {
        scaling: Some(dmpkit::ForcingScale::GoalOffset),
        ..LearnOptions::default()
    };
    let refused = DiscreteDmp::learn(&[demo_at(0.0, 2)?], &goal_offset).is_err();
    let checks = vec![
        below(
            "local frame: replay vs original rotated and scaled, max error",
            worst_local,
            1e-6,
        ),
        below("local frame: reproduction RMSE", worst_repro, 0.02),
        above(
            "Cartesian, learned at 10°, goal at 90°: size / demo size",
            mag_c,
            3.0,
        ),
        below(
            "local frame, same goal: size / demo size − 1, absolute",
            (mag_l - 1.0).abs(),
            0.05,
        ),
        Check {
            what: "Cartesian learning at 0° with goal-offset scaling (g − y0 = 0 in y₂) is refused"
                .into(),
            value: if refused { "refused" } else { "learned" }.into(),
            limit: "refused".into(),
            pass: refused,
        },
    ];
    // the pictures: six goals 60° apart on the unit circle
    let goals: Vec<[f64; 2]> = (0..6)
        .map(|k| {
            let a = (k as f64 * 60.0).to_radians();
            [a.cos(), a.sin()]
        })
        .collect();
    let demo45 = demo_at(45f64.to_radians(), 2)?;
    let cart45 = DiscreteDmp::learn(std::slice::from_ref(&demo45), &LearnOptions::with_basis(30))?;
    let panel = |title: &str,
                 demo: &Trajectory,
                 replay: &dyn Fn(&[f64; 2]) -> Res<Trajectory>|
     -> Res<Panel> {
        let mut p = Panel::new(title, "y₁", "y₂")
            .equal()
            .legend(Legend::LowerLeft);
        for (k, g) in goals.iter().enumerate() {
            let r = replay(g)?;
            let c = REPLAY[k];
            let mut l = Line::new(plane(&r, 0, 1), c).width(2);
            l.stroke = [
                chart::Stroke::Solid,
                chart::Stroke::Dashed,
                chart::Stroke::Dotted,
            ][k % 3];
            if k == 0 {
                l = l.label("replays to 6 goals");
            }
            p = p.line(l);
            p = p.marker((g[0], g[1]), c, None, None);
        }
        p = p.line(
            Line::new(plane(demo, 0, 1), color(3))
                .width(3)
                .label("learned movement"),
        );
        Ok(p)
    };
    let cart = |dmp: &DiscreteDmp| {
        let dmp = dmp.clone();
        move |g: &[f64; 2]| {
            dmp.rollout(&RolloutOptions {
                goal: Some(g.to_vec()),
                ..Default::default()
            })
        }
    };
    let a = panel("(a) Cartesian, learned at 45°", &demo45, &cart(&cart45))?;
    let b = panel("(b) Cartesian, learned at 10°", &demo10, &cart(&cart10))?;
    let l10 = local10.clone();
    let c = panel(
        "(c) local frame, learned at 10°",
        &demo10,
        &move |g: &[f64; 2]| l10.rollout(None, Some(g), &RolloutOptions::default()),
    )?;
    let fig = Figure {
        caption: format!(
            "Fig. 14 — a looped reach replayed to six goals: Cartesian coordinates magnify a \
             small g − y0 ({mag_c:.2}× in b), a start-to-goal frame does not (c)"
        ),
        width: 1350,
        height: 520,
        rows: vec![Row::new(vec![a, b, c])],
    };
    Ok(("fig14_frames", fig, checks))
}

// ---------------------------------------------------------------------------------------
// Figure 17 (beyond the paper): a pose DMP replayed to new goal orientations

/// A pose demonstration: the 1 s reach of `crates/dmpkit/tests/pose.rs` with its bump
/// `b = sin²(π t)` (at rest at both ends) and a 1.7 rad turn about a moving axis, at 1 kHz.
fn pose_demo() -> Res<Trajectory> {
    let r0 = Quaternion::from_axis_angle([0.2, 1.0, -0.3], 0.7)?;
    let mut tr = Trajectory::from_fn(7, 0.001, 1.0, |t, y| {
        let s = min_jerk(t);
        let b = (PI * t).sin().powi(2);
        y[0] = 0.3 + 0.4 * s;
        y[1] = -0.2 + 0.1 * s + 0.15 * b;
        y[2] = 0.5 - 0.3 * s;
        let r = [0.9 * s + 0.25 * b, -0.5 * s + 0.3 * b, 1.3 * s - 0.1 * b];
        let q = (r0 * Quaternion::from_rotation_vector(r)).to_array();
        y[3..7].copy_from_slice(&q);
    })?;
    tr.names = ["x", "y", "z", "qw", "qx", "qy", "qz"]
        .map(String::from)
        .to_vec();
    Ok(tr)
}

/// Figure 17: one demonstrated pose movement (50 kernels) replayed to the learned goal and
/// three goal orientations turned by 80° about z, 70° about x and 120° about (1, 1, 0)
/// (the paths shifted apart, start and goal positions alike); the checks are the bounds of
/// `crates/dmpkit/tests/pose.rs` (its reproduction bounds hold this smoother demo too).
fn fig17() -> Res<Made> {
    let demo = pose_demo()?;
    let dmp = CartesianDmp::learn(std::slice::from_ref(&demo), &LearnOptions::with_basis(50))?;
    let err = dmp.reproduction_error(&demo)?;
    let (s, g) = (dmp.start_pose(), dmp.goal_pose());
    let turns: [(&str, [f64; 3], f64); 4] = [
        ("learned goal", [0.0, 0.0, 1.0], 0.0),
        ("goal turned 80° about z", [0.0, 0.0, 1.0], 80.0),
        ("goal turned 70° about x", [1.0, 0.0, 0.0], -70.0),
        ("goal turned 120° about (1, 1, 0)", [1.0, 1.0, 0.0], 120.0),
    ];
    let shifted = |p: Pose, (dx, dy): (f64, f64)| Pose {
        position: [p.position[0] + dx, p.position[1] + dy, p.position[2]],
        ..p
    };
    let mut runs = Vec::new();
    let mut worst_norm: f64 = 0.0;
    let mut checks = vec![
        below(
            "reproduction: position RMSE (m; range 0.4)",
            err.position,
            1e-5,
        ),
        below(
            "reproduction: orientation RMSE (rad; a 1.7 rad turn)",
            err.orientation,
            2e-5,
        ),
        below(
            "reproduction: largest orientation error (rad)",
            err.orientation_max,
            1e-4,
        ),
    ];
    for (i, (label, axis, deg)) in turns.iter().enumerate() {
        let goal_q = Quaternion::from_axis_angle(*axis, deg.to_radians())? * g.orientation;
        let dy = (0.6 * (i % 2) as f64, -0.45 * (i / 2) as f64);
        let o = PoseRolloutOptions {
            start: Some(shifted(s, dy)),
            goal: Some(Pose {
                orientation: goal_q,
                ..shifted(g, dy)
            }),
            dt: Some(0.002),
            duration: Some(1.5),
            ..Default::default()
        };
        let r = dmp.rollout(&o)?;
        // 4τ after the forcing term has faded: the proptest's bound
        let long = dmp.rollout(&PoseRolloutOptions {
            duration: Some(5.0),
            ..o.clone()
        })?;
        for tr in [&r, &long] {
            for k in 0..tr.len() {
                worst_norm = worst_norm.max((tr.quaternion(k).norm() - 1.0).abs());
            }
        }
        if i > 0 {
            let end = long.quaternion(long.len() - 1).angle_to(goal_q);
            checks.push(below(
                format!("{label}: angle to it at 5τ (rad)"),
                end,
                1e-6,
            ));
        }
        runs.push((*label, goal_q, r));
    }
    checks.push(below(
        "largest abs(norm(q) − 1) over all rollouts",
        worst_norm,
        1e-12,
    ));
    // rotation equivariance: start and goal turned together by R turn the path by R
    let rot = Quaternion::from_axis_angle([0.0, 0.0, 1.0], 80f64.to_radians())?;
    let base = dmp.rollout(&PoseRolloutOptions::default())?;
    let turned = dmp.rollout(&PoseRolloutOptions {
        start: Some(Pose {
            orientation: rot * s.orientation,
            ..s
        }),
        goal: Some(Pose {
            orientation: rot * g.orientation,
            ..g
        }),
        ..Default::default()
    })?;
    let equi = (0..base.len())
        .map(|k| (rot * base.quaternion(k)).angle_to(turned.quaternion(k)))
        .fold(0.0, f64::max);
    checks.push(below(
        "start and goal turned by R: largest angle to R ∗ path (rad)",
        equi,
        1e-12,
    ));

    let mut path = Panel::new(
        "(a) paths (shifted apart), tool frames x/y/z in red/green/blue",
        "x (m)",
        "y (m)",
    )
    .equal();
    let mut angle =
        Panel::new("(b) angle to the goal", "t (s)", "angle (rad)").legend(Legend::UpperRight);
    let mut speed = Panel::new("(c) angular speed", "t (s)", "|ω| (rad/s)");
    let demo_qs = dmpkit::pose::continuous_quaternions(&demo, 0)?;
    let demo_angle: Vec<(f64, f64)> = demo
        .t
        .iter()
        .zip(&demo_qs)
        .map(|(&t, q)| (t, q.angle_to(g.orientation)))
        .collect();
    angle = angle.line(Line::new(demo_angle, GREY).width(4).label("demonstration"));
    // path colours apart from the frames' red, green and blue
    let colors = [
        chart::PALETTE[4],
        chart::PALETTE[1],
        chart::PALETTE[5],
        chart::PALETTE[9],
    ];
    for ((label, goal_q, r), &c) in runs.iter().zip(&colors) {
        let xy: Vec<(f64, f64)> = r.position.chunks_exact(3).map(|p| (p[0], p[1])).collect();
        let n = r.len();
        let picks: Vec<usize> = (0..8).map(|k| k * (n - 1) / 7).collect();
        let at: Vec<(f64, f64)> = picks.iter().filter_map(|&k| xy.get(k).copied()).collect();
        let qs: Vec<Quaternion> = picks.iter().map(|&k| r.quaternion(k)).collect();
        path = path.line(Line::new(xy, c).width(3));
        for l in crate::pose_plot::frame_lines(&at, &qs, (0, 1), 0.06) {
            path = path.line(l);
        }
        let over = |f: &dyn Fn(usize) -> f64| -> Vec<(f64, f64)> {
            r.t.iter().enumerate().map(|(k, &t)| (t, f(k))).collect()
        };
        angle = angle.line(
            Line::new(over(&|k| r.quaternion(k).angle_to(*goal_q)), c)
                .width(2)
                .label(*label),
        );
        speed = speed.line(
            Line::new(
                over(&|k| {
                    let w = r
                        .angular_velocity
                        .get(3 * k..3 * k + 3)
                        .unwrap_or(&[0.0; 3]);
                    w.iter().map(|v| v * v).sum::<f64>().sqrt()
                }),
                c,
            )
            .width(2),
        );
    }
    let mut row = Row::new(vec![path, angle, speed]);
    row.weights = vec![1.3, 1.0, 1.0];
    let fig = Figure {
        caption: "Fig. 17 — one pose demonstration (50 kernels; docs/MODEL.md §14, beyond \
                  the paper) replayed to three new goal orientations: each is reached"
            .into(),
        width: 1400,
        height: 540,
        rows: vec![row],
    };
    Ok(("fig17_pose", fig, checks))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn selection_accepts_fig_prefixes_and_rejects_unknown() {
        let mut o = FiguresOptions::new("/tmp/x");
        o.only = vec!["Fig. 13".into(), "1".into(), "fig8".into(), "1".into()];
        assert_eq!(o.selected().unwrap(), vec!["1", "8", "13"]);
        o.only = vec!["7".into()];
        let e = o.selected().unwrap_err();
        assert!(e.contains("no figure '7'"), "{e}");
    }

    #[test]
    fn numbers_are_short() {
        assert_eq!(num(0.0112), "0.0112");
        assert_eq!(num(1.12e-3), "1.12e-3");
        assert_eq!(num(156.4), "156.4");
        assert_eq!(num(3.35), "3.350");
    }
}

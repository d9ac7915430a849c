//! Figures beyond the paper (docs/MODEL.md §11, §13): a reach–pass–place sequence against
//! the same primitives with stops, and velocity/acceleration limits against naive clipping.
//! The setups and thresholds are those of `crates/dmpkit/tests/{sequence,limits}.rs`.

use dmpkit::{DiscreteDmp, LearnOptions, Limits, RolloutOptions, Sequence, Trajectory};

use super::{above, below, Made, Res};
use crate::chart::{color, Figure, Legend, Line, Panel, Row, GREY};

/// A 2-D minimum-jerk reach from `a` to `b` with a sideways bump, 1 s at 500 Hz.
fn primitive(a: [f64; 2], b: [f64; 2], bump: f64) -> Res<DiscreteDmp> {
    let demo = dmpkit::demos::sideways_reach(a, b, bump, 0.002)?;
    DiscreteDmp::learn(&[demo], &LearnOptions::with_basis(20))
}

fn path(tr: &Trajectory) -> Vec<(f64, f64)> {
    tr.y.chunks_exact(2).map(|p| (p[0], p[1])).collect()
}

fn speeds(tr: &Trajectory) -> Vec<f64> {
    let yd = tr.yd.as_deref().unwrap_or_default();
    yd.chunks_exact(2).map(|v| v[0].hypot(v[1])).collect()
}

/// Figure 15: reach, pass, place without stops, against the same primitives with stops.
pub(super) fn fig15() -> Res<Made> {
    let dt = 0.002;
    let seq = Sequence::new(vec![
        primitive([0.0, 0.0], [0.5, 0.4], 0.1)?,
        primitive([0.5, 0.4], [0.9, 0.5], 0.0)?,
        primitive([0.9, 0.5], [1.2, 0.1], -0.1)?,
    ])?;
    let flow = seq.rollout(Some(&[0.0, 0.0]), Some(dt))?;
    let stops = seq.rollout_with_stops(Some(&[0.0, 0.0]), Some(dt))?;
    let (sf, ss) = (speeds(&flow), speeds(&stops));
    let peak = sf.iter().fold(0.0_f64, |m, v| m.max(*v));
    let at = |t: f64| (t / dt).round() as usize;
    let junction = [at(1.0), at(2.0)]
        .iter()
        .map(|&k| sf.get(k).copied().unwrap_or(0.0))
        .fold(f64::INFINITY, f64::min);
    let stop = [at(1.5), at(3.0)]
        .iter()
        .map(|&k| ss.get(k).copied().unwrap_or(f64::NAN))
        .fold(0.0_f64, f64::max);
    let g = seq.goal(2).unwrap_or(&[0.0, 0.0]).to_vec();
    let end = flow.position(flow.len() - 1);
    let checks = vec![
        above(
            "slowest junction speed / peak speed, no stops",
            junction / peak,
            0.2,
        ),
        below(
            "speed at the stops / peak speed, with stops",
            stop / peak,
            0.02,
        ),
        below(
            "end distance to the last goal (at rest)",
            (end[0] - g[0]).hypot(end[1] - g[1]),
            5e-3,
        ),
        above(
            "duration with stops − without, s",
            stops.duration() - flow.duration(),
            0.5,
        ),
    ];
    let (cf, cs) = (color(0), GREY);
    let mut top = Panel::new("(a) path: reach, pass, place", "x", "y")
        .line(Line::new(path(&flow), cf).label("sequence, no stops"))
        .line(
            Line::new(path(&stops), cs)
                .dashed()
                .label("same primitives with stops"),
        )
        .legend(Legend::LowerRight)
        .equal();
    for i in 0..seq.len() {
        if let Some(g) = seq.goal(i) {
            let name = ["reach", "pass", "place"].get(i).copied().unwrap_or("goal");
            top = top.marker((g[0], g[1]), color(1), None, Some(name));
        }
    }
    let speed = Panel::new("(b) speed |ẏ|", "t (s)", "|ẏ| (1/s)")
        .line(Line::new(super::xy(&flow.t, &sf), cf).label("no stops"))
        .line(
            Line::new(super::xy(&stops.t, &ss), cs)
                .dashed()
                .label("with stops"),
        )
        .legend(Legend::UpperRight);
    let fig = Figure {
        caption: "Fig. 15 — a sequence of three primitives (docs/MODEL.md §13): each starts \
                  from the state the previous reached and passes its goal moving"
            .into(),
        width: 1100,
        height: 480,
        rows: vec![Row::new(vec![top, speed])],
    };
    Ok(("fig15_sequence", fig, checks))
}

/// Figure 16: velocity and acceleration limits by temporal coupling against clipping.
pub(super) fn fig16() -> Res<Made> {
    let dt = 0.002;
    let demo = dmpkit::demos::bumped_reach([1.0, -1.0], [0.3, 0.3], 0.5, dt)?;
    let dmp = DiscreteDmp::learn(&[demo], &LearnOptions::with_basis(20))?;
    let o = RolloutOptions {
        dt: Some(dt),
        duration: Some(1.5),
        ..Default::default()
    };
    let free = dmp.rollout(&o)?;
    let (fyd, fydd) = (
        free.yd.as_deref().unwrap_or_default(),
        free.ydd.as_deref().unwrap_or_default(),
    );
    let peak = |v: &[f64], j: usize| {
        v.iter()
            .skip(j)
            .step_by(2)
            .fold(0.0_f64, |m, x| m.max(x.abs()))
    };
    let vmax = vec![0.5 * peak(fyd, 0), 0.5 * peak(fyd, 1)];
    let amax = vec![0.5 * peak(fydd, 0), 0.5 * peak(fydd, 1)];
    let mut lim = Limits::new(2, vmax.clone(), amax.clone(), dt)?;
    let run = dmp.rollout_limited(&o, &mut lim, &mut [])?;
    let tr = &run.trajectory;
    let yd = tr.yd.as_deref().unwrap_or_default();
    // naive clipping: each DOF's velocity clipped to its limit and integrated
    let mut y = free.y.get(..2).unwrap_or(&[0.0, 0.0]).to_vec();
    let mut clipped = vec![(y[0], y[1])];
    for v in fyd.chunks_exact(2) {
        for j in 0..2 {
            y[j] += dt * v[j].clamp(-vmax[j], vmax[j]);
        }
        clipped.push((y[0], y[1]));
    }
    let free_path = path(&free);
    let off = |p: (f64, f64)| {
        free_path
            .windows(2)
            .map(|s| {
                let (a, b) = (s[0], s[1]);
                let ab = (b.0 - a.0).powi(2) + (b.1 - a.1).powi(2);
                let t = if ab > 0.0 {
                    (((p.0 - a.0) * (b.0 - a.0) + (p.1 - a.1) * (b.1 - a.1)) / ab).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                (p.0 - a.0 - t * (b.0 - a.0)).hypot(p.1 - a.1 - t * (b.1 - a.1))
            })
            .fold(f64::INFINITY, f64::min)
    };
    let lim_off = path(tr).into_iter().map(off).fold(0.0_f64, f64::max);
    let clip_off = clipped.iter().copied().map(off).fold(0.0_f64, f64::max);
    let mut wv = 0.0_f64;
    let mut wa = 0.0_f64;
    for k in 1..tr.len() {
        for j in 0..2 {
            wv = wv.max(yd[k * 2 + j].abs() / vmax[j]);
            wa = wa.max((yd[k * 2 + j] - yd[(k - 1) * 2 + j]).abs() / dt / amax[j]);
        }
    }
    let checks = vec![
        below("largest abs(ẏ) / its limit", wv, 1.01),
        below("largest one-step abs(Δẏ)/dt / its limit", wa, 1.05),
        below("limited path's distance to the free path", lim_off, 1e-3),
        above("clipped path's distance to the free path", clip_off, 0.02),
    ];
    let (cf, cl, cc) = (GREY, color(0), color(1));
    let paths = Panel::new("(a) path", "y₁", "y₂")
        .line(Line::new(free_path.clone(), cf).width(4).label("unlimited"))
        .line(Line::new(path(tr), cl).label("limits by temporal coupling"))
        .line(
            Line::new(clipped, cc)
                .dashed()
                .label("velocity clipped per DOF"),
        )
        .legend(Legend::LowerLeft)
        .equal();
    let col = |t: &Trajectory, v: &[f64], j: usize| -> Vec<(f64, f64)> {
        t.t.iter()
            .enumerate()
            .map(|(k, &x)| (x, v.get(k * 2 + j).copied().unwrap_or(0.0)))
            .collect()
    };
    let flat = |t_end: f64, v: f64| vec![(0.0, v), (t_end, v)];
    let t_end = tr.duration();
    let ydd = tr.ydd.as_deref().unwrap_or_default();
    let mut vel = Panel::new("(b) velocity", "t (s)", "ẏ (1/s)");
    let mut acc = Panel::new("(c) acceleration", "t (s)", "ÿ (1/s²)");
    for j in 0..2 {
        let c = color(2 * j);
        vel = vel
            .line(Line::new(col(&free, fyd, j), GREY).dashed())
            .line(Line::new(col(tr, yd, j), c).label(if j == 0 {
                "y₁ limited"
            } else {
                "y₂ limited"
            }))
            .line(Line::new(flat(t_end, vmax[j]), c).dotted())
            .line(Line::new(flat(t_end, -vmax[j]), c).dotted());
        acc = acc
            .line(Line::new(col(&free, fydd, j), GREY).dashed())
            .line(Line::new(col(tr, ydd, j), c))
            .line(Line::new(flat(t_end, amax[j]), c).dotted())
            .line(Line::new(flat(t_end, -amax[j]), c).dotted());
    }
    let fig = Figure {
        caption: "Fig. 16 — limits at half the peaks by temporal coupling (docs/MODEL.md §11): \
                  the same path, later; clipping each DOF's velocity leaves the path (dashed \
                  grey: unlimited, dotted: limits)"
            .into(),
        width: 1400,
        height: 480,
        rows: vec![Row::new(vec![paths, vel.legend(Legend::UpperRight), acc])],
    };
    Ok(("fig16_limits", fig, checks))
}

//! `dmp plot` of a Cartesian pose rollout (docs/MODEL.md §14): position, orientation
//! (`qw … qz`) and angular velocity over time, and the path in two planes with the tool's
//! orientation frames drawn along it.

use dmpkit::{Quaternion, Trajectory};

use crate::chart::{color, Figure, Legend, Line, Panel, Rgb, Row};

/// Columns of a pose rollout that this plot needs (besides three position columns).
const POSE_COLUMNS: [&str; 7] = ["qw", "qx", "qy", "qz", "wx", "wy", "wz"];
/// Orientation frames drawn along the path.
const FRAMES: usize = 12;

/// Indices of the position columns and of [`POSE_COLUMNS`] when `tr` is a pose rollout
/// (`dmp rollout` of a `--kind cartesian` model), else `None`.
pub fn pose_columns(tr: &Trajectory) -> Option<([usize; 3], [usize; 7])> {
    let find = |n: &str| tr.names.iter().position(|c| c == n);
    let mut pose = [0; 7];
    for (slot, n) in pose.iter_mut().zip(POSE_COLUMNS) {
        *slot = find(n)?;
    }
    // derivative columns (`x_d`, `wx_d`, …) are not positions
    let derived = |n: &str| {
        let base = n.strip_suffix("_dd").or_else(|| n.strip_suffix("_d"));
        base.is_some_and(|b| find(b).is_some())
    };
    let pos: Vec<usize> = (0..tr.dims())
        .filter(|j| !pose.contains(j))
        .filter(|&j| tr.names.get(j).is_some_and(|n| !derived(n)))
        .collect();
    match pos.as_slice() {
        [a, b, c] => Some(([*a, *b, *c], pose)),
        _ => None,
    }
}

/// The pose figure of a rollout with the columns of [`pose_columns`].
pub fn plot_pose(tr: &Trajectory, caption: &str) -> Result<Figure, String> {
    let (pos, pose) = pose_columns(tr)
        .ok_or("not a pose rollout: needs three position columns and qw, qx, qy, qz, wx, wy, wz")?;
    let d = tr.dims();
    let col = |j: usize| -> Vec<(f64, f64)> {
        tr.t.iter()
            .zip(tr.y.chunks_exact(d))
            .filter_map(|(&t, row)| row.get(j).map(|&v| (t, v)))
            .collect()
    };
    let name = |j: usize| tr.names.get(j).cloned().unwrap_or_default();
    let over_time = |title: &str, y: &str, cols: &[usize]| {
        let mut p = Panel::new(title, "t (s)", y).legend(Legend::UpperRight);
        for (i, &j) in cols.iter().enumerate() {
            p = p.line(Line::new(col(j), color(i)).label(name(j)));
        }
        p
    };
    let top = Row::new(vec![
        over_time("position", "position", &pos),
        over_time(
            "orientation (unit quaternion)",
            "component",
            &[pose[0], pose[1], pose[2], pose[3]],
        ),
        over_time(
            "angular velocity",
            "ω (rad/s)",
            &[pose[4], pose[5], pose[6]],
        ),
    ]);
    // the path in two planes, with the rotated x (red), y (green), z (blue) axes
    let rows: Vec<&[f64]> = tr.y.chunks_exact(d).collect();
    let get = |row: &[f64], j: usize| row.get(j).copied().unwrap_or(0.0);
    let mut extent: f64 = 0.0;
    for j in pos {
        let (lo, hi) = rows
            .iter()
            .map(|r| get(r, j))
            .fold((f64::MAX, f64::MIN), |(l, h), x| (l.min(x), h.max(x)));
        extent = extent.max(hi - lo);
    }
    let len = 0.08 * extent.max(1e-9);
    let mut panels = Vec::new();
    // (column, component of a rotated axis) of the plane's two axes
    for ((ja, ca), (jb, cb)) in [((pos[0], 0), (pos[1], 1)), ((pos[0], 0), (pos[2], 2))] {
        let path: Vec<(f64, f64)> = rows.iter().map(|r| (get(r, ja), get(r, jb))).collect();
        let mut p = Panel::new(
            format!(
                "path in the ({}, {}) plane, frames x/y/z",
                name(ja),
                name(jb)
            ),
            name(ja),
            name(jb),
        )
        .equal()
        .legend(Legend::UpperLeft)
        .line(Line::new(path, color(0)).label("path"));
        let n = rows.len();
        let mut at = Vec::new();
        let mut qs = Vec::new();
        for k in 0..FRAMES {
            let Some(r) = rows.get(k * n.saturating_sub(1) / (FRAMES - 1)) else {
                continue;
            };
            let [w, x, y, z] = [pose[0], pose[1], pose[2], pose[3]].map(|j| get(r, j));
            let Ok(q) = Quaternion::new(w, x, y, z).unit("orientation") else {
                continue;
            };
            at.push((get(r, ja), get(r, jb)));
            qs.push(q);
        }
        for l in frame_lines(&at, &qs, (ca, cb), len) {
            p = p.line(l);
        }
        panels.push(p);
    }
    let mut bottom = Row::new(panels);
    bottom.height = 1.7;
    Ok(Figure {
        caption: caption.to_string(),
        width: 1200,
        height: (34.0 + 260.0 * 2.7f64).round() as u32,
        rows: vec![top, bottom],
    })
}

/// Colours of a frame's x, y, z axes.
pub(crate) const AXIS_COLORS: [Rgb; 3] = [Rgb(214, 39, 40), Rgb(44, 160, 44), Rgb(31, 119, 180)];

/// The x (red), y (green), z (blue) axes of orientation `qs[k]` drawn from point `at[k]`,
/// `len` long, projected on the components `(ca, cb)` of the plane.
pub(crate) fn frame_lines(
    at: &[(f64, f64)],
    qs: &[Quaternion],
    (ca, cb): (usize, usize),
    len: f64,
) -> Vec<Line> {
    let unit_axes = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut out = Vec::with_capacity(3 * at.len());
    for (&o, q) in at.iter().zip(qs) {
        for (e, c) in unit_axes.into_iter().zip(AXIS_COLORS) {
            let v = q.rotate(e);
            let comp = |i: usize| v.get(i).copied().unwrap_or(0.0);
            let tip = (o.0 + len * comp(ca), o.1 + len * comp(cb));
            out.push(Line::new(vec![o, tip], c).width(2));
        }
    }
    out
}

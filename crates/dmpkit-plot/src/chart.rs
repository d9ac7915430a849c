//! A small description of multi-panel figures (lines, arrows, discs, markers, shaded
//! spans, grey-level matrices) and its rendering with plotters to PNG or SVG.
//!
//! Everything is in data coordinates; a [`Figure`] is a caption line above rows of
//! [`Panel`]s. Long time series are thinned to a min/max envelope per pixel column before
//! drawing, so SVG files stay small without losing peaks.
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::indexing_slicing
    )
)]

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::{register_font, Format, FAMILY};

/// An RGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    fn rgb(self) -> RGBColor {
        RGBColor(self.0, self.1, self.2)
    }
}

/// Black.
pub const BLACK_: Rgb = Rgb(0, 0, 0);
/// Mid grey.
pub const GREY: Rgb = Rgb(120, 120, 120);
/// The ten colours of the usual categorical palette (blue, orange, green, red, …).
pub const PALETTE: [Rgb; 10] = [
    Rgb(31, 119, 180),
    Rgb(255, 127, 14),
    Rgb(44, 160, 44),
    Rgb(214, 39, 40),
    Rgb(148, 103, 189),
    Rgb(140, 86, 75),
    Rgb(227, 119, 194),
    Rgb(127, 127, 127),
    Rgb(188, 189, 34),
    Rgb(23, 190, 207),
];

/// Colour `i` of [`PALETTE`] (cycling).
pub fn color(i: usize) -> Rgb {
    // `i % len` is always in range; the fallback is never taken
    PALETTE
        .get(i % PALETTE.len())
        .copied()
        .unwrap_or(Rgb(0, 0, 0))
}

/// How a line is stroked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stroke {
    /// Continuous.
    Solid,
    /// Long dashes.
    Dashed,
    /// Short dashes.
    Dotted,
}

/// A polyline in data coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    /// Legend entry (none: not in the legend).
    pub label: Option<String>,
    /// Points `(x, y)`.
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub color: Rgb,
    /// Stroke pattern.
    pub stroke: Stroke,
    /// Width in pixels.
    pub width: u32,
}

impl Line {
    /// A solid 2-pixel line.
    pub fn new(points: Vec<(f64, f64)>, color: Rgb) -> Self {
        Line {
            label: None,
            points,
            color,
            stroke: Stroke::Solid,
            width: 2,
        }
    }
    /// With a legend entry.
    pub fn label(mut self, s: impl Into<String>) -> Self {
        self.label = Some(s.into());
        self
    }
    /// Dashed.
    pub fn dashed(mut self) -> Self {
        self.stroke = Stroke::Dashed;
        self
    }
    /// Dotted (short dashes).
    pub fn dotted(mut self) -> Self {
        self.stroke = Stroke::Dotted;
        self
    }
    /// Width in pixels.
    pub fn width(mut self, w: u32) -> Self {
        self.width = w;
        self
    }
}

/// A filled circle of radius `radius` in data units (drawn round on equal-aspect panels).
#[derive(Debug, Clone, PartialEq)]
pub struct Disc {
    /// Centre.
    pub center: (f64, f64),
    /// Radius, data units.
    pub radius: f64,
    /// Colour (filled translucent, solid border).
    pub color: Rgb,
    /// Legend entry.
    pub label: Option<String>,
}

/// A point marker with an optional legend entry and an optional text beside it.
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// Position.
    pub at: (f64, f64),
    /// Colour.
    pub color: Rgb,
    /// Radius in pixels.
    pub size: u32,
    /// Legend entry.
    pub label: Option<String>,
    /// Text drawn to the upper right of the marker.
    pub text: Option<String>,
}

/// A square matrix drawn in grey levels: `black` and above is black, `white` and below
/// is white, linear in between. Row 0 is at the top.
#[derive(Debug, Clone, PartialEq)]
pub struct Heatmap {
    /// Size `n` (the matrix is `n × n`, row-major in `values`).
    pub n: usize,
    /// Values.
    pub values: Vec<f64>,
    /// Value drawn black.
    pub black: f64,
    /// Value drawn white.
    pub white: f64,
    /// Indices where a new group (class) starts; thin lines are drawn there.
    pub groups: Vec<usize>,
}

impl Heatmap {
    fn grey(&self, v: f64) -> u8 {
        let u = ((v - self.white) / (self.black - self.white)).clamp(0.0, 1.0);
        (255.0 * (1.0 - u)).round() as u8
    }
}

/// Where the legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Legend {
    /// Upper left corner of the plotting area.
    UpperLeft,
    /// Upper right corner.
    UpperRight,
    /// Lower left corner.
    LowerLeft,
    /// Lower right corner.
    LowerRight,
    /// Middle of the right edge.
    MiddleRight,
}

/// One chart: axes, labels and what is drawn in it.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Title above the chart.
    pub title: String,
    /// X axis description (with unit).
    pub x_label: String,
    /// Y axis description (with unit).
    pub y_label: String,
    /// Lines.
    pub lines: Vec<Line>,
    /// Arrows `(from, to)`, drawn in `arrow_color`.
    pub arrows: Vec<((f64, f64), (f64, f64))>,
    /// Colour of the arrows.
    pub arrow_color: Rgb,
    /// Discs (obstacles).
    pub discs: Vec<Disc>,
    /// Markers.
    pub markers: Vec<Marker>,
    /// Vertical bars at these x (beats); full height, thin.
    pub vlines: Vec<f64>,
    /// Legend entry of the vertical bars.
    pub vline_label: Option<String>,
    /// Shaded x intervals.
    pub spans: Vec<(f64, f64)>,
    /// Legend entry of the shaded intervals.
    pub span_label: Option<String>,
    /// A grey-level matrix (then lines etc. are not used).
    pub heatmap: Option<Heatmap>,
    /// A vertical grey-level scale from `.0` (white) to `.1` (black): a colour bar (its
    /// title says what it measures; the axis labels are on its right).
    pub colorbar: Option<(f64, f64)>,
    /// Fixed x range (default: from the data, 4 % padding).
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range.
    pub y_range: Option<(f64, f64)>,
    /// One data unit is as long on both axes (the ranges are widened to fit).
    pub equal_aspect: bool,
    /// Legend position (only drawn if something has a label).
    pub legend: Legend,
}

impl Panel {
    /// An empty panel with a title and axis labels.
    pub fn new(title: impl Into<String>, x: impl Into<String>, y: impl Into<String>) -> Self {
        Panel {
            title: title.into(),
            x_label: x.into(),
            y_label: y.into(),
            lines: Vec::new(),
            arrows: Vec::new(),
            arrow_color: BLACK_,
            discs: Vec::new(),
            markers: Vec::new(),
            vlines: Vec::new(),
            vline_label: None,
            spans: Vec::new(),
            span_label: None,
            heatmap: None,
            colorbar: None,
            x_range: None,
            y_range: None,
            equal_aspect: false,
            legend: Legend::UpperRight,
        }
    }
    /// Adds a line.
    pub fn line(mut self, l: Line) -> Self {
        self.lines.push(l);
        self
    }
    /// Sets the legend position.
    pub fn legend(mut self, l: Legend) -> Self {
        self.legend = l;
        self
    }
    /// Equal aspect ratio.
    pub fn equal(mut self) -> Self {
        self.equal_aspect = true;
        self
    }
    /// Adds a marker.
    pub fn marker(
        mut self,
        at: (f64, f64),
        color: Rgb,
        label: Option<&str>,
        text: Option<&str>,
    ) -> Self {
        self.markers.push(Marker {
            at,
            color,
            size: 5,
            label: label.map(str::to_string),
            text: text.map(str::to_string),
        });
        self
    }
}

/// A row of panels; `weights` gives their relative widths (empty: equal).
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Panels, left to right.
    pub panels: Vec<Panel>,
    /// Relative widths.
    pub weights: Vec<f64>,
    /// Relative height of the row.
    pub height: f64,
}

impl Row {
    /// Panels of equal width, unit height.
    pub fn new(panels: Vec<Panel>) -> Self {
        Row {
            panels,
            weights: Vec::new(),
            height: 1.0,
        }
    }
}

/// A figure: a caption line above rows of panels.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Caption (one line at the top).
    pub caption: String,
    /// Size in pixels (PNG) / user units (SVG).
    pub width: u32,
    /// Height.
    pub height: u32,
    /// Rows, top to bottom.
    pub rows: Vec<Row>,
}

const CAPTION_H: u32 = 34;
const TITLE_H: u32 = 22;
const MARGIN: u32 = 6;
const X_LABEL_AREA: u32 = 40;
const Y_LABEL_AREA: u32 = 62;

/// Renders `fig` to `path` as PNG or SVG (by extension); errors are one line naming the file.
pub fn save(fig: &Figure, path: &Path) -> Result<(), String> {
    let bytes = match Format::from_path(path)? {
        Format::Png => render_png(fig)?,
        Format::Svg => render_svg(fig)?.into_bytes(),
    };
    std::fs::write(path, bytes).map_err(|e| format!("{}: cannot write: {e}", path.display()))
}

/// Renders `fig` as PNG bytes.
pub fn render_png(fig: &Figure) -> Result<Vec<u8>, String> {
    register_font()?;
    let (w, h) = (fig.width, fig.height);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        draw_figure(&root, fig)?;
        root.present().map_err(|e| e.to_string())?;
    }
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Best);
        let mut wr = enc
            .write_header()
            .map_err(|e| format!("PNG encoder: {e}"))?;
        wr.write_image_data(&buf)
            .map_err(|e| format!("PNG encoder: {e}"))?;
    }
    Ok(out)
}

/// Renders `fig` as SVG text.
pub fn render_svg(fig: &Figure) -> Result<String, String> {
    register_font()?;
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, (fig.width, fig.height)).into_drawing_area();
        draw_figure(&root, fig)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(compact_svg(&s))
}

/// Parses a line `<rect x=".." y=".." width=".." height=".." opacity="1" fill="#.."
/// stroke="none"/>` as plotters writes it: `(x, y, w, h, fill)`.
fn small_rect(line: &str) -> Option<(&str, &str, &str, &str, &str)> {
    let rest = line.strip_prefix("<rect x=\"")?;
    let (x, rest) = rest.split_once("\" y=\"")?;
    let (y, rest) = rest.split_once("\" width=\"")?;
    let (w, rest) = rest.split_once("\" height=\"")?;
    let (h, rest) = rest.split_once("\" opacity=\"1\" fill=\"")?;
    let (fill, rest) = rest.split_once('"')?;
    (rest == " stroke=\"none\"/>" && w.len() <= 3 && h.len() <= 3).then_some((x, y, w, h, fill))
}

/// Shrinks plotters' SVG: a run of 50 or more small filled rectangles (matrix cells,
/// drawn in one batch) becomes one `<path>` per fill colour, and `opacity="1"` (the
/// default) is dropped. Cells do not overlap, so the picture is unchanged.
fn compact_svg(svg: &str) -> String {
    let mut lines = svg.lines().peekable();
    let mut out = String::with_capacity(svg.len() / 2);
    let mut run = Vec::new();
    loop {
        // the run of small rectangles starting here (possibly empty)
        run.clear();
        while let Some((line, rect)) = lines
            .peek()
            .copied()
            .and_then(|l| small_rect(l).map(|r| (l, r)))
        {
            run.push((line, rect));
            lines.next();
        }
        if run.len() >= 50 {
            let mut by_fill: Vec<(&str, String)> = Vec::new();
            for &(_, (x, y, w, h, fill)) in &run {
                let d = format!("M{x} {y}h{w}v{h}h-{w}z");
                match by_fill.iter_mut().find(|(f, _)| *f == fill) {
                    Some((_, path)) => path.push_str(&d),
                    None => by_fill.push((fill, d)),
                }
            }
            for (fill, d) in by_fill {
                out.push_str(&format!("<path fill=\"{fill}\" d=\"{d}\"/>\n"));
            }
        } else if run.is_empty() {
            // one other line
            let Some(line) = lines.next() else {
                break;
            };
            out.push_str(&line.replace(" opacity=\"1\"", ""));
            out.push('\n');
        } else {
            for &(line, _) in &run {
                out.push_str(&line.replace(" opacity=\"1\"", ""));
                out.push('\n');
            }
        }
    }
    out
}

fn err<E: std::fmt::Display>(e: E) -> String {
    format!("drawing failed: {e}")
}

fn breakpoints(total: u32, weights: &[f64]) -> Vec<i32> {
    let sum: f64 = weights.iter().sum();
    let mut acc = 0.0;
    let mut out = Vec::new();
    for w in weights.iter().take(weights.len().saturating_sub(1)) {
        acc += w;
        out.push((total as f64 * acc / sum).round() as i32);
    }
    out
}

fn draw_figure<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let (cap, body) = root.split_vertically(CAPTION_H);
    let (cw, ch) = cap.dim_in_pixel();
    cap.draw(&Text::new(
        fig.caption.clone(),
        (cw as i32 / 2, ch as i32 / 2),
        TextStyle::from((FAMILY, 17).into_font())
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Center)),
    ))
    .map_err(err)?;
    let heights: Vec<f64> = fig.rows.iter().map(|r| r.height).collect();
    let (_, bh) = body.dim_in_pixel();
    let rows = body.split_by_breakpoints([] as [i32; 0], breakpoints(bh, &heights));
    for (row, area) in fig.rows.iter().zip(rows) {
        let weights = if row.weights.len() == row.panels.len() {
            row.weights.clone()
        } else {
            vec![1.0; row.panels.len()]
        };
        let (aw, _) = area.dim_in_pixel();
        let cells = area.split_by_breakpoints(breakpoints(aw, &weights), [] as [i32; 0]);
        for (p, cell) in row.panels.iter().zip(cells) {
            draw_panel(&cell, p)?;
        }
    }
    Ok(())
}

fn bounds(p: &Panel) -> ((f64, f64), (f64, f64)) {
    let mut xs = (f64::INFINITY, f64::NEG_INFINITY);
    let mut ys = (f64::INFINITY, f64::NEG_INFINITY);
    let mut add = |x: f64, y: f64| {
        if x.is_finite() && y.is_finite() {
            xs = (xs.0.min(x), xs.1.max(x));
            ys = (ys.0.min(y), ys.1.max(y));
        }
    };
    for l in &p.lines {
        for &(x, y) in &l.points {
            add(x, y);
        }
    }
    for &(a, b) in &p.arrows {
        add(a.0, a.1);
        add(b.0, b.1);
    }
    for d in &p.discs {
        add(d.center.0 - d.radius, d.center.1 - d.radius);
        add(d.center.0 + d.radius, d.center.1 + d.radius);
    }
    for m in &p.markers {
        add(m.at.0, m.at.1);
    }
    let fix = |r: (f64, f64)| -> (f64, f64) {
        if !r.0.is_finite() {
            return (0.0, 1.0);
        }
        let span = r.1 - r.0;
        if span <= 1e-12 * (r.0.abs() + r.1.abs()).max(1e-300) {
            let h = (0.5 * r.0.abs()).max(0.5);
            (r.0 - h, r.1 + h)
        } else {
            (r.0 - 0.04 * span, r.1 + 0.04 * span)
        }
    };
    let xr = p.x_range.unwrap_or_else(|| fix(xs));
    let yr = p.y_range.unwrap_or_else(|| fix(ys));
    (xr, yr)
}

/// A tick label with as many decimals as the axis span needs (about 6 ticks), no "-0".
fn tick(v: f64, span: f64) -> String {
    let step = (span / 6.0).abs().max(1e-300);
    let decimals = (-step.log10()).ceil().clamp(0.0, 8.0) as usize;
    if v.abs() < 1e-9 * span.abs() {
        return "0".into();
    }
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        "0".into()
    } else {
        s
    }
}

fn widen(r: (f64, f64), len: f64) -> (f64, f64) {
    let c = 0.5 * (r.0 + r.1);
    (c - 0.5 * len, c + 0.5 * len)
}

/// Thins a polyline for drawing. A long series with increasing x first keeps the first,
/// min, max and last point of each x bucket two pixels wide (so peaks survive); then any
/// line keeps a point once it is a pixel away from the last one kept (`sx`, `sy`: data
/// units per pixel), so the drawn line is within a pixel of the data.
fn thin(points: &[(f64, f64)], px: usize, sx: f64, sy: f64) -> Vec<(f64, f64)> {
    let monotone = points
        .iter()
        .zip(points.iter().skip(1))
        .all(|(a, b)| b.0 >= a.0);
    let bucketed;
    let points = if monotone && points.len() > 4 * px.max(50) {
        bucketed = buckets(points, (px / 2).max(50));
        &bucketed[..]
    } else {
        points
    };
    let Some(&first) = points.first() else {
        return Vec::new();
    };
    let mut out = vec![first];
    // the last point kept
    let mut l = first;
    for &p in points.iter().skip(1) {
        if ((p.0 - l.0) / sx).hypot((p.1 - l.1) / sy) >= 1.0 {
            out.push(p);
            l = p;
        }
    }
    if let Some(&last) = points.last() {
        if out.len() == 1 || l != last {
            out.push(last);
        }
    }
    out
}

/// First, min, max and last point of each of `n` equal x buckets (x increasing).
fn buckets(points: &[(f64, f64)], n: usize) -> Vec<(f64, f64)> {
    let (Some(&(x0, _)), Some(&(x1, _))) = (points.first(), points.last()) else {
        return Vec::new();
    };
    let width = (x1 - x0).max(1e-300);
    let bucket = |x: f64| (((x - x0) / width) * n as f64) as usize;
    let mut out = Vec::with_capacity(4 * n);
    // consecutive points in the same bucket
    for seg in points.chunk_by(|a, b| bucket(a.0) == bucket(b.0)) {
        let Some(&(_, y0)) = seg.first() else {
            continue;
        };
        let (mut lo, mut lo_y, mut hi, mut hi_y) = (0, y0, 0, y0);
        for (i, p) in seg.iter().enumerate() {
            if p.1 < lo_y {
                (lo, lo_y) = (i, p.1);
            }
            if p.1 > hi_y {
                (hi, hi_y) = (i, p.1);
            }
        }
        let mut idx = vec![0, lo, hi, seg.len() - 1];
        idx.sort_unstable();
        idx.dedup();
        out.extend(idx.into_iter().filter_map(|i| seg.get(i).copied()));
    }
    out
}

fn legend_segments(stroke: Stroke) -> [(i32, i32); 3] {
    match stroke {
        Stroke::Solid => [(0, 8), (8, 16), (16, 24)],
        Stroke::Dashed => [(0, 7), (10, 17), (20, 24)],
        Stroke::Dotted => [(0, 3), (8, 11), (16, 19)],
    }
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let (title, area) = area.split_vertically(TITLE_H);
    let (tw, th) = title.dim_in_pixel();
    title
        .draw(&Text::new(
            p.title.clone(),
            (tw as i32 / 2, th as i32 / 2 + 2),
            TextStyle::from((FAMILY, 14).into_font())
                .color(&BLACK)
                .pos(Pos::new(HPos::Center, VPos::Center)),
        ))
        .map_err(err)?;
    if let Some(h) = &p.heatmap {
        return draw_heatmap(&area, p, h);
    }
    if let Some(cb) = p.colorbar {
        return draw_colorbar(&area, p, cb);
    }
    let (w, h) = area.dim_in_pixel();
    let pw = w.saturating_sub(2 * MARGIN + Y_LABEL_AREA).max(10) as f64;
    let ph = h.saturating_sub(2 * MARGIN + X_LABEL_AREA).max(10) as f64;
    let (mut xr, mut yr) = bounds(p);
    if p.equal_aspect {
        let (sx, sy) = ((xr.1 - xr.0) / pw, (yr.1 - yr.0) / ph);
        if sx > sy {
            yr = widen(yr, sx * ph);
        } else {
            xr = widen(xr, sy * pw);
        }
    }
    let mut chart = ChartBuilder::on(&area)
        .margin(MARGIN)
        .margin_right(MARGIN + 8)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(err)?;
    let (xs, ys) = (xr.1 - xr.0, yr.1 - yr.0);
    let fx = move |v: &f64| tick(*v, xs);
    let fy = move |v: &f64| tick(*v, ys);
    chart
        .configure_mesh()
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .x_labels(6)
        .y_labels(6)
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .label_style((FAMILY, 12))
        .axis_desc_style((FAMILY, 13))
        .light_line_style(WHITE)
        .bold_line_style(BLACK.mix(0.08))
        .draw()
        .map_err(err)?;
    let px = pw as usize;
    let (sx, sy) = ((xr.1 - xr.0) / pw, (yr.1 - yr.0) / ph);
    let mut labelled = false;
    // shaded spans
    for (i, &(a, b)) in p.spans.iter().enumerate() {
        let anno = chart
            .draw_series(std::iter::once(Rectangle::new(
                [(a, yr.0), (b, yr.1)],
                GREY.rgb().mix(0.18).filled(),
            )))
            .map_err(err)?;
        if i == 0 {
            if let Some(l) = &p.span_label {
                labelled = true;
                anno.label(l.as_str()).legend(|(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 24, y + 5)], GREY.rgb().mix(0.3).filled())
                });
            }
        }
    }
    // vertical bars
    if !p.vlines.is_empty() {
        let anno = chart
            .draw_series(p.vlines.iter().map(|&x| {
                PathElement::new(
                    vec![(x, yr.0), (x, yr.1)],
                    GREY.rgb().mix(0.55).stroke_width(1),
                )
            }))
            .map_err(err)?;
        if let Some(l) = &p.vline_label {
            labelled = true;
            anno.label(l.as_str()).legend(|(x, y)| {
                PathElement::new(
                    vec![(x + 12, y - 6), (x + 12, y + 6)],
                    GREY.rgb().stroke_width(2),
                )
            });
        }
    }
    // discs
    for d in &p.discs {
        let ring: Vec<(f64, f64)> = (0..=72)
            .map(|k| {
                let a = 2.0 * std::f64::consts::PI * k as f64 / 72.0;
                (
                    d.center.0 + d.radius * a.cos(),
                    d.center.1 + d.radius * a.sin(),
                )
            })
            .collect();
        chart
            .draw_series(std::iter::once(Polygon::new(
                ring.clone(),
                d.color.rgb().mix(0.35).filled(),
            )))
            .map_err(err)?;
        let c = d.color.rgb();
        let anno = chart
            .draw_series(std::iter::once(PathElement::new(ring, c.stroke_width(2))))
            .map_err(err)?;
        if let Some(l) = &d.label {
            labelled = true;
            anno.label(l.as_str()).legend(move |(x, y)| {
                EmptyElement::at((x + 12, y)) + Circle::new((0, 0), 6, c.mix(0.5).filled())
            });
        }
    }
    // lines
    for l in &p.lines {
        let pts = thin(&l.points, px, sx, sy);
        let c = l.color.rgb();
        let style = c.stroke_width(l.width);
        let anno = match l.stroke {
            Stroke::Solid => chart.draw_series(LineSeries::new(pts, style)),
            Stroke::Dashed => chart.draw_series(DashedLineSeries::new(pts, 9, 5, style)),
            Stroke::Dotted => chart.draw_series(DashedLineSeries::new(pts, 3, 4, style)),
        }
        .map_err(err)?;
        if let Some(label) = &l.label {
            labelled = true;
            let segs = legend_segments(l.stroke);
            let width = l.width;
            anno.label(label.as_str()).legend(move |(x, y)| {
                let s = c.stroke_width(width);
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(segs[0].0, 0), (segs[0].1, 0)], s)
                    + PathElement::new(vec![(segs[1].0, 0), (segs[1].1, 0)], s)
                    + PathElement::new(vec![(segs[2].0, 0), (segs[2].1, 0)], s)
            });
        }
    }
    // arrows
    if !p.arrows.is_empty() {
        let c = p.arrow_color.rgb();
        for &(a, b) in &p.arrows {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![a, b],
                    c.stroke_width(1),
                )))
                .map_err(err)?;
            // head in pixel space
            let (dx, dy) = ((b.0 - a.0) / sx, (b.1 - a.1) / sy);
            let len = (dx * dx + dy * dy).sqrt();
            if len < 2.0 {
                continue;
            }
            let (ux, uy) = (dx / len, dy / len);
            let hl = (0.35 * len).clamp(2.5, 6.0);
            let hw = 0.45 * hl;
            let base = (-ux * hl, -uy * hl);
            let left = (base.0 - uy * hw, base.1 + ux * hw);
            let right = (base.0 + uy * hw, base.1 - ux * hw);
            let tri = vec![
                b,
                (b.0 + left.0 * sx, b.1 + left.1 * sy),
                (b.0 + right.0 * sx, b.1 + right.1 * sy),
            ];
            chart
                .draw_series(std::iter::once(Polygon::new(tri, c.filled())))
                .map_err(err)?;
        }
    }
    // markers
    for m in &p.markers {
        let c = m.color.rgb();
        let size = m.size;
        let anno = chart
            .draw_series(std::iter::once(
                EmptyElement::at(m.at)
                    + Circle::new((0, 0), size as i32, c.filled())
                    + Circle::new((0, 0), size as i32, BLACK.stroke_width(1)),
            ))
            .map_err(err)?;
        if let Some(l) = &m.label {
            labelled = true;
            anno.label(l.as_str()).legend(move |(x, y)| {
                EmptyElement::at((x + 12, y)) + Circle::new((0, 0), size as i32, c.filled())
            });
        }
        if let Some(t) = &m.text {
            // to the upper right, or to the upper left near the right edge
            let right = m.at.0 > xr.0 + 0.7 * (xr.1 - xr.0);
            let (dx, h) = if right {
                (-(size as i32) - 3, HPos::Right)
            } else {
                (size as i32 + 3, HPos::Left)
            };
            let style = TextStyle::from((FAMILY, 12).into_font())
                .color(&BLACK)
                .pos(Pos::new(h, VPos::Bottom));
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at(m.at) + Text::new(t.clone(), (dx, -(size as i32)), style),
                ))
                .map_err(err)?;
        }
    }
    if labelled {
        let pos = match p.legend {
            Legend::UpperLeft => SeriesLabelPosition::UpperLeft,
            Legend::UpperRight => SeriesLabelPosition::UpperRight,
            Legend::LowerLeft => SeriesLabelPosition::LowerLeft,
            Legend::LowerRight => SeriesLabelPosition::LowerRight,
            Legend::MiddleRight => SeriesLabelPosition::MiddleRight,
        };
        chart
            .configure_series_labels()
            .position(pos)
            .legend_area_size(30)
            .margin(6)
            .label_font((FAMILY, 12))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.35))
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

fn draw_heatmap<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
    h: &Heatmap,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let n = h.n as f64;
    let (w, hh) = area.dim_in_pixel();
    // square plotting area, centred
    let side = (w.saturating_sub(2 * MARGIN + Y_LABEL_AREA))
        .min(hh.saturating_sub(2 * MARGIN + X_LABEL_AREA))
        .max(10);
    let extra = w.saturating_sub(side + 2 * MARGIN + Y_LABEL_AREA) / 2;
    let mut chart = ChartBuilder::on(area);
    chart
        .margin(MARGIN)
        .margin_left(MARGIN + extra)
        .margin_right(MARGIN + extra)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA);
    // a reversed y axis: row 0 at the top
    let mut chart = chart.build_cartesian_2d(0.0..n, n..0.0).map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .x_label_formatter(&|v| format!("{}", v.round() as i64))
        .y_label_formatter(&|v| format!("{}", v.round() as i64))
        .label_style((FAMILY, 12))
        .axis_desc_style((FAMILY, 13))
        .draw()
        .map_err(err)?;
    // cells, merged along each row where the grey level repeats
    let mut rects = Vec::new();
    for (i, row) in h.values.chunks_exact(h.n.max(1)).take(h.n).enumerate() {
        let mut j = 0;
        for cells in row.chunk_by(|&a, &b| h.grey(a) == h.grey(b)) {
            let k = j + cells.len();
            if let Some(g) = cells.first().map(|&v| h.grey(v)) {
                if g < 255 {
                    let y = i as f64;
                    rects.push(Rectangle::new(
                        [(j as f64, y), (k as f64, y + 1.0)],
                        RGBColor(g, g, g).filled(),
                    ));
                }
            }
            j = k;
        }
    }
    chart.draw_series(rects).map_err(err)?;
    let sep = RGBColor(214, 39, 40).mix(0.5).stroke_width(1);
    chart
        .draw_series(
            h.groups
                .iter()
                .filter(|&&g| g > 0 && g < h.n)
                .flat_map(|&g| {
                    let v = g as f64;
                    [
                        PathElement::new(vec![(v, 0.0), (v, n)], sep),
                        PathElement::new(vec![(0.0, v), (n, v)], sep),
                    ]
                }),
        )
        .map_err(err)?;
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(0.0, 0.0), (n, 0.0), (n, n), (0.0, n), (0.0, 0.0)],
            BLACK.stroke_width(1),
        )))
        .map_err(err)?;
    Ok(())
}

fn draw_colorbar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
    (lo, hi): (f64, f64),
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let _ = p;
    let (w, _) = area.dim_in_pixel();
    let bar = 22u32;
    let labels = 40u32;
    let extra = w.saturating_sub(bar + 2 * MARGIN + labels) / 2;
    let mut chart = ChartBuilder::on(area)
        .margin(MARGIN)
        .margin_left(MARGIN + extra)
        .margin_right(MARGIN + extra)
        .x_label_area_size(X_LABEL_AREA)
        .right_y_label_area_size(labels)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(err)?;
    let span = hi - lo;
    let fy = move |v: &f64| tick(*v, span);
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(6)
        .y_label_formatter(&fy)
        .label_style((FAMILY, 12))
        .draw()
        .map_err(err)?;
    let steps = 64;
    chart
        .draw_series((0..steps).map(|k| {
            let a = lo + (hi - lo) * k as f64 / steps as f64;
            let b = lo + (hi - lo) * (k + 1) as f64 / steps as f64;
            let g = (255.0 * (1.0 - (k as f64 + 0.5) / steps as f64)).round() as u8;
            Rectangle::new([(0.0, a), (1.0, b)], RGBColor(g, g, g).filled())
        }))
        .map_err(err)?;
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(0.0, lo), (1.0, lo), (1.0, hi), (0.0, hi), (0.0, lo)],
            BLACK.stroke_width(1),
        )))
        .map_err(err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinning_keeps_extremes_and_ends() {
        let pts: Vec<(f64, f64)> = (0..100_000)
            .map(|k| {
                let t = k as f64 * 1e-3;
                (t, (50.0 * t).sin())
            })
            .collect();
        let th = thin(&pts, 500, 1e-3, 1e-3);
        assert!(th.len() <= 4 * 251, "{}", th.len());
        assert_eq!(th[0], pts[0]);
        assert_eq!(*th.last().unwrap(), *pts.last().unwrap());
        let max = th.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        assert!(max > 0.9999);
    }

    #[test]
    fn svg_cells_become_one_path_per_colour() {
        let mut svg = String::from("<svg>\n");
        for k in 0..60 {
            let fill = if k % 2 == 0 { "#000000" } else { "#7F7F7F" };
            svg.push_str(&format!(
                "<rect x=\"{k}\" y=\"5\" width=\"1\" height=\"2\" opacity=\"1\" fill=\"{fill}\" stroke=\"none\"/>\n"
            ));
        }
        svg.push_str("<rect x=\"0\" y=\"0\" width=\"1350\" height=\"520\" opacity=\"1\" fill=\"#FFFFFF\" stroke=\"none\"/>\n</svg>\n");
        let c = compact_svg(&svg);
        assert_eq!(c.matches("<path").count(), 2, "{c}");
        assert!(c.contains("<path fill=\"#000000\" d=\"M0 5h1v2h-1zM2 5h1v2h-1z"));
        assert!(c.contains("<rect x=\"0\" y=\"0\" width=\"1350\" height=\"520\" fill=\"#FFFFFF\""));
        assert!(!c.contains("opacity=\"1\""));
    }

    #[test]
    fn tick_labels() {
        assert_eq!(tick(-1e-17, 1.2), "0");
        assert_eq!(tick(0.2, 1.2), "0.2");
        assert_eq!(tick(-0.04, 0.05), "-0.040");
        assert_eq!(tick(150.0, 160.0), "150");
    }

    #[test]
    fn breakpoints_split_by_weight() {
        assert_eq!(breakpoints(300, &[1.0, 2.0]), vec![100]);
        assert_eq!(breakpoints(300, &[1.0, 1.0, 1.0]), vec![100, 200]);
        assert!(breakpoints(300, &[1.0]).is_empty());
    }
}

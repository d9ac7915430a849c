//! `dmp plot` and `dmp figures`: pictures, drawn by the `dmpkit-plot` crate.
//!
//! ```text
//! dmp plot ROLLOUT.csv [--demo DEMO.csv] -o FIG.png|FIG.svg
//! dmp figures --out DIR [--only 1,8,13] [--lasa DIR | --synthetic]
//! ```
//!
//! * `plot` draws position, velocity and acceleration over time for each DOF of a rollout
//!   (and of a demonstration, dashed), plus the path for 2-D and 3-D data. Missing
//!   derivative columns are estimated by finite differences. A Cartesian pose rollout
//!   (columns `qw … qz`, `wx … wz`, three positions) gets the pose figure instead:
//!   position, orientation and angular velocity over time, and the path in two planes
//!   with the orientation frames along it (`dmpkit_plot::pose_plot`).
//! * `figures` re-runs the paper's Figures 1, 2, 3, 4, 5, 8, 10, 11, 13 and 14 (and 15, 16, 17 beyond it), writes
//!   each as PNG and SVG, prints a table of their numeric checks (the thresholds of the
//!   library's tests) and fails when a check fails. Figure 13 uses the LASA data in
//!   `data/lasa` when it is there (`scripts/fetch-lasa`), the synthetic strokes otherwise.
//!   A progress bar is drawn on stderr when it is a terminal.
// No indexing that could panic (unit tests may index); also denied at the crate root.
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

use std::io::Write as _;
use std::path::PathBuf;

use dmpkit_plot::figures::{all_pass, check_table, generate_all, FiguresOptions};

/// Where `figures` looks for the LASA data by default (relative to the working directory).
pub const LASA_DIR: &str = "data/lasa";

/// Arguments of `dmp plot`.
#[derive(clap::Args, Debug, Clone)]
pub struct PlotArgs {
    /// Rollout CSV (t, one column per DOF, optional <name>_d and <name>_dd columns).
    #[arg(value_name = "ROLLOUT.csv")]
    pub rollout: PathBuf,
    /// Demonstration CSV, drawn dashed beside the rollout.
    #[arg(long, value_name = "DEMO.csv")]
    pub demo: Option<PathBuf>,
    /// Output image; the extension chooses the format (.png or .svg).
    #[arg(short = 'o', long = "out", value_name = "FIG.png|FIG.svg")]
    pub out: PathBuf,
}

/// Arguments of `dmp figures`.
#[derive(clap::Args, Debug, Clone)]
pub struct FiguresArgs {
    /// Output folder (created if missing); each figure is written as PNG and SVG.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Only these figures, comma-separated (1, 2, 3, 4, 5, 8, 10, 11, 13, 14).
    #[arg(long, value_name = "N,...", value_delimiter = ',')]
    pub only: Vec<String>,
    /// Figure 13 on the LASA data exported to DIR (default: data/lasa if it exists).
    #[arg(long, value_name = "DIR")]
    pub lasa: Option<PathBuf>,
    /// Figure 13 on the synthetic strokes of the tests, even if data/lasa exists.
    #[arg(long, conflicts_with = "lasa")]
    pub synthetic: bool,
}

/// Runs `dmp plot`; the error is one line.
pub fn run_plot(a: &PlotArgs) -> Result<(), String> {
    dmpkit_plot::plot::plot_files(&a.rollout, a.demo.as_deref(), &a.out)?;
    let _ = writeln!(std::io::stdout().lock(), "wrote {}", a.out.display());
    Ok(())
}

/// Runs `dmp figures`: writes the figures, prints the check table; an error (one line)
/// when a figure cannot be made or a check fails.
pub fn run_figures(a: &FiguresArgs) -> Result<(), String> {
    let mut o = FiguresOptions::new(&a.out);
    o.only = a.only.clone();
    o.lasa = if a.synthetic {
        None
    } else if let Some(dir) = &a.lasa {
        if !dir.is_dir() {
            return Err(format!(
                "{}: no such folder (export LASA with scripts/fetch-lasa)",
                dir.display()
            ));
        }
        Some(dir.clone())
    } else {
        let d = PathBuf::from(LASA_DIR);
        d.is_dir().then_some(d)
    };
    let ids = o.selected()?;
    // indicatif's stderr target draws nothing when stderr is not a terminal
    let bar = indicatif::ProgressBar::new(ids.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} Figure {msg} {elapsed}")
            .map_err(|e| e.to_string())?,
    );
    let mut done = 0;
    let reports = generate_all(&o, |id| {
        bar.set_position(done);
        bar.set_message(id.to_string());
        done += 1;
    });
    bar.finish_and_clear();
    let reports = reports?;
    let files: usize = reports.iter().map(|r| r.files.len()).sum();
    let failed: Vec<String> = reports
        .iter()
        .flat_map(|r| {
            r.checks
                .iter()
                .filter(|c| !c.pass)
                .map(move |c| format!("Fig. {} ({})", r.id, c.what))
        })
        .collect();
    let mut out = std::io::stdout().lock();
    let _ = write!(out, "{}", check_table(&reports));
    let _ = writeln!(
        out,
        "{} figures, {files} files in {}; Figure 13 on {}",
        reports.len(),
        a.out.display(),
        o.lasa
            .as_ref()
            .map_or("the synthetic strokes".to_string(), |d| format!(
                "LASA ({})",
                d.display()
            ))
    );
    if all_pass(&reports) {
        Ok(())
    } else {
        Err(format!(
            "{} figure check(s) failed: {}",
            failed.len(),
            failed.join("; ")
        ))
    }
}

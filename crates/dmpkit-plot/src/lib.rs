//! # dmpkit-plot — pictures of Dynamical Movement Primitives
//!
//! Two things, both written as PNG or SVG (chosen by the file extension):
//!
//! * [`plot::plot_files`] / [`plot::plot_trajectories`]: position, velocity and
//!   acceleration of a rollout over time for each DOF, a demonstration dashed beside it,
//!   and for 2-D / 3-D data the path in the plane / in two projections (`dmp plot`);
//! * [`pose_plot::plot_pose`]: a Cartesian pose rollout — position, orientation and
//!   angular velocity over time, the path with orientation frames along it;
//! * [`figures::generate_all`]: the paper's Figures 1, 2, 3, 4, 5, 8, 10, 11, 13 and 14 (and 15, 16, 17 beyond it)
//!   (Ijspeert et al. 2013) re-run with dmpkit, each with its numeric check against the
//!   threshold the library's tests use (`dmp figures`).
//!
//! Drawing uses [plotters](https://docs.rs/plotters) without its system-font feature: the
//! bundled DejaVu Sans (`assets/DejaVuSans.ttf`, Bitstream Vera / DejaVu licence beside
//! it) is registered as `sans-serif` on first use, so the output does not depend on the
//! fonts installed on the machine.
//!
//! ```no_run
//! let checks = dmpkit_plot::figures::generate_all(
//!     &dmpkit_plot::figures::FiguresOptions::new("docs/figures"),
//!     |_id| {},
//! )?;
//! print!("{}", dmpkit_plot::figures::check_table(&checks));
//! # Ok::<(), String>(())
//! ```

pub mod chart;
pub mod figures;
pub mod plot;
pub mod pose_plot;

use std::path::Path;
use std::sync::OnceLock;

/// The bundled font (DejaVu Sans 2.35, from matplotlib's `mpl-data/fonts/ttf`).
pub static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The font family name every text of this crate uses.
pub const FAMILY: &str = "sans-serif";

/// Registers the bundled font as [`FAMILY`] with plotters (once; later calls are free).
pub fn register_font() -> Result<(), String> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        plotters::style::register_font(FAMILY, plotters::style::FontStyle::Normal, FONT)
            .map_err(|_| "the bundled font DejaVuSans.ttf could not be parsed".to_string())
    })
    .clone()
}

/// An output image format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Raster image, RGB, 8 bits per channel.
    Png,
    /// Vector image (text as `<text>` elements in font family `sans-serif`).
    Svg,
}

impl Format {
    /// The format named by the extension of `path` (`.png` or `.svg`, any case), or a
    /// one-line error naming the file.
    pub fn from_path(path: &Path) -> Result<Self, String> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("png") => Ok(Format::Png),
            Some("svg") => Ok(Format::Svg),
            Some(other) => Err(format!(
                "{}: unsupported image format '.{other}' (use .png or .svg)",
                path.display()
            )),
            None => Err(format!(
                "{}: no file extension (use .png or .svg)",
                path.display()
            )),
        }
    }

    /// The file extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Png => "png",
            Format::Svg => "svg",
        }
    }
}

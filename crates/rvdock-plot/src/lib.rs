//! # rvdock-plot
//!
//! What people look at after a run or a campaign, drawn from its typed data
//! ([`rvdock::runfile`]). The core library ([`rvdock`]) stays free of every drawing dependency.
//!
//! - [`render_run`] reads a run directory's `trajectory.csv` and `target.csv` and draws the
//!   figure set and the animation, with a [`PlotContext`] ([`PlotContext::from_scenario`]).
//! - [`render_campaign`] draws a Monte Carlo campaign's figures from its `runs.csv` rows, with
//!   a [`CampaignContext`] ([`CampaignContext::from_scenario`]).
//!
//! A run's files:
//!
//! | file | content (paper figure) |
//! |---|---|
//! | `figures/tracking_s{id}.{png,svg}` | position, velocity, attitude (rotation vectors unwrapped to be continuous), angular velocity vs. desired, with ±v_max, ±ω_max (Fig. 4) |
//! | `figures/inputs_s{id}.{png,svg}` | ‖r‖ with the holding radius, body force with ±f_max, body torque with ±τ_max (Fig. 5) |
//! | `figures/errors.{png,svg}` | error norms of all servicers, log scale, with the success tolerances; values below the axis floor are drawn on it, and the figure says so (Fig. 6) |
//! | `figures/separations.{png,svg}` | servicer–servicer distances with r_CAS, servicer–obstacle distances with ρ_o (Fig. 7), and every keep-out's clearance (distance − radius, of the closest servicer) in mm on a log scale |
//! | `figures/view3d.{png,svg}` | the trajectories in LVLH: a 3D view in a cube with equal scale on the three axes, and the three orthographic projections |
//! | `figures/estimation_s{id}.{png,svg}` | only when the run recorded a Kalman filter's 1-σ (`sig_*` columns): the estimation errors (estimate − truth) per axis with the ±3σ envelope |
//! | `animation.gif` | the docking in LVLH, target and servicers with their attitudes |
//!
//! A campaign's files are listed in [`render_campaign`].
//!
//! Text is drawn with DejaVu Sans embedded in the library (plotters' `ab_glyph` path, the font
//! in `assets/fonts`), so no system font is needed. Every failure, including a panic inside the
//! drawing library, comes back as a [`PlotError`] naming the file.
//!
//! Attitudes in LVLH need `R_OI` (ECI→LVLH), read from `target.csv`.
#![warn(missing_docs)]

mod animation;
mod backend;
mod campaign;
mod data;
mod estimation;
mod raster;
mod scene;
pub(crate) mod style;
mod timeseries;
mod view3d;

mod page;
pub mod report;
pub mod rundir;
pub mod viewer;

pub use page::PageWriteError;
pub use report::{write_mc_report, write_run_report, ReportError};
pub use rundir::{read_run_dir, RunDirError, RunView};
pub use viewer::{write_viewer, ViewerData, ViewerError, ViewerOptions};

#[cfg(test)]
mod tests;

pub use campaign::{render_campaign, CampaignContext};

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::Instant;

use plotters::coord::Shift;
use plotters::prelude::*;
use rvdock::runfile::RunFileError;
use rvdock::scenario::Scenario;

/// What the figures need to know besides the CSV files.
#[derive(Clone, Debug)]
pub struct PlotContext {
    /// Scenario name, shown in the titles.
    pub scenario_name: String,
    /// Per-axis LVLH velocity limit v_max, m/s.
    pub max_velocity_mps: f64,
    /// Per-axis body-rate limit ω_max, rad/s.
    pub max_angular_velocity_radps: f64,
    /// Per-axis body force limit f_max, N.
    pub max_force_n: f64,
    /// Per-axis body torque limit τ_max, N·m.
    pub max_torque_nm: f64,
    /// Servicer keep-out radius r_CAS, m.
    pub servicer_safety_distance_m: f64,
    /// Obstacles: (centre in LVLH, m; radius, m).
    pub obstacles: Vec<([f64; 3], f64)>,
    /// Docking port of each servicer (index = id − 1), target body frame, m.
    pub docking_ports_m: Vec<[f64; 3]>,
    /// Success tolerances (`[success]`, docs/scenarios.md).
    pub position_tol_m: f64,
    /// m/s
    pub velocity_tol_mps: f64,
    /// rad
    pub attitude_tol_rad: f64,
    /// rad/s
    pub angular_velocity_tol_radps: f64,
    /// Half extents of the box drawn for the target, target body frame, m.
    pub target_half_extents_m: [f64; 3],
}

impl PlotContext {
    /// What the figures of a run of `sc` need from it. The target is drawn as a cube of half
    /// extent `r_hold,min / 2`: the paper gives no target dimensions, and that box stays inside
    /// the minimum holding radius.
    pub fn from_scenario(sc: &Scenario) -> Self {
        let c = &sc.controller;
        let limits = sc.servicers.first();
        Self {
            scenario_name: sc.name.clone(),
            max_velocity_mps: c.max_velocity_mps,
            max_angular_velocity_radps: c.max_angular_velocity_radps,
            max_force_n: limits.map_or(f64::NAN, |s| s.max_force_n),
            max_torque_nm: limits.map_or(f64::NAN, |s| s.max_torque_nm),
            servicer_safety_distance_m: c.servicer_safety_distance_m,
            obstacles: sc
                .obstacles
                .iter()
                .map(|o| (o.center_m.into(), o.radius_m))
                .collect(),
            docking_ports_m: sc
                .servicers
                .iter()
                .map(|s| s.docking_port_m.into())
                .collect(),
            position_tol_m: sc.success.position_tol_m,
            velocity_tol_mps: sc.success.velocity_tol_mps,
            attitude_tol_rad: sc.success.attitude_tol_rad,
            angular_velocity_tol_radps: sc.success.angular_velocity_tol_radps,
            target_half_extents_m: [0.5 * c.holding_radius_min_m; 3],
        }
    }
}

/// Rendering options.
#[derive(Clone, Debug)]
pub struct PlotOptions {
    /// Write `animation.gif`.
    pub animation: bool,
    /// Frames per second of the GIF (GIF delays are in 10 ms units, so 15 fps plays at
    /// 100/7 ≈ 14.3 fps). 0 is taken as 1.
    pub animation_fps: u32,
    /// At most this many frames: every k-th sample is drawn, k the smallest stride that fits.
    pub max_animation_frames: usize,
}

impl Default for PlotOptions {
    fn default() -> Self {
        Self {
            animation: true,
            animation_fps: 15,
            max_animation_frames: 600,
        }
    }
}

/// What [`render_run`] wrote and how long it took.
#[derive(Clone, Debug)]
pub struct PlotReport {
    /// Every file written, in order.
    pub files: Vec<PathBuf>,
    /// Wall time of the figures (PNG + SVG), s.
    pub figures_s: f64,
    /// Wall time of the animation, s (0 when disabled).
    pub animation_s: f64,
}

/// Why a figure or the animation could not be made. Each names the file concerned.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// A file could not be created or written.
    #[error("{}: {reason}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        reason: String,
    },
    /// A run file could not be read (missing, a missing column, a cell that does not parse).
    #[error(transparent)]
    Read(#[from] RunFileError),
    /// A run file reads but cannot be drawn (no rows, time going backwards, …).
    #[error("{}: {reason}", path.display())]
    Format {
        /// The CSV file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The embedded font could not be registered.
    #[error("embedded font: {0}")]
    Font(String),
    /// Drawing a figure failed (the drawing library returned an error or panicked).
    #[error("{}: drawing failed: {reason}", path.display())]
    Draw {
        /// The output file.
        path: PathBuf,
        /// The drawing library's message.
        reason: String,
    },
    /// Encoding a PNG or GIF failed.
    #[error("{}: encoding failed: {reason}", path.display())]
    Encode {
        /// The output file.
        path: PathBuf,
        /// The encoder's message.
        reason: String,
    },
}

/// Reads DIR/trajectory.csv and DIR/target.csv, writes DIR/figures/*.png + *.svg and (if
/// enabled) DIR/animation.gif.
pub fn render_run(
    dir: &Path,
    ctx: &PlotContext,
    opts: &PlotOptions,
) -> Result<PlotReport, PlotError> {
    register_fonts()?;
    let ctx = &sanitized(ctx);
    let run = data::read_run(dir)?;
    let fig_dir = dir.join("figures");
    std::fs::create_dir_all(&fig_dir).map_err(|e| PlotError::Io {
        path: fig_dir.clone(),
        reason: e.to_string(),
    })?;

    let t0 = Instant::now();
    let mut files = Vec::new();
    for s in &run.servicers {
        let fig = timeseries::Tracking::new(&run, s, ctx);
        files.extend(emit(&fig_dir, &format!("tracking_s{}", s.id), &fig)?);
        let fig = timeseries::Inputs::new(&run, s, ctx);
        files.extend(emit(&fig_dir, &format!("inputs_s{}", s.id), &fig)?);
        if s.has_filter() {
            let fig = estimation::Estimation::new(&run, s, ctx);
            files.extend(emit(&fig_dir, &format!("estimation_s{}", s.id), &fig)?);
        }
    }
    files.extend(emit(
        &fig_dir,
        "errors",
        &timeseries::Errors::new(&run, ctx),
    )?);
    files.extend(emit(
        &fig_dir,
        "separations",
        &timeseries::Separations::new(&run, ctx),
    )?);
    files.extend(emit(&fig_dir, "view3d", &view3d::View3d::new(&run, ctx))?);
    let figures_s = t0.elapsed().as_secs_f64();

    let t1 = Instant::now();
    if opts.animation {
        let path = dir.join("animation.gif");
        animation::render(&path, &run, ctx, opts)?;
        files.push(path);
    }
    let animation_s = if opts.animation {
        t1.elapsed().as_secs_f64()
    } else {
        0.0
    };
    Ok(PlotReport {
        files,
        figures_s,
        animation_s,
    })
}

/// The context with what cannot be drawn removed: obstacles with a non-finite centre or
/// radius are dropped, and a non-finite or negative target half extent becomes 0.5 m.
/// (Non-finite limits and tolerances are simply not drawn.)
fn sanitized(ctx: &PlotContext) -> PlotContext {
    let mut c = ctx.clone();
    c.obstacles
        .retain(|(p, r)| p.iter().all(|v| v.is_finite()) && r.is_finite() && *r >= 0.0);
    c.target_half_extents_m =
        c.target_half_extents_m
            .map(|h| if h.is_finite() && h >= 0.0 { h } else { 0.5 });
    c
}

static FONT_DEJAVU_SANS: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// Registers the embedded DejaVu Sans under the family names plotters and this module use.
pub(crate) fn register_fonts() -> Result<(), PlotError> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        for family in ["sans-serif", "serif", "monospace"] {
            for st in [
                FontStyle::Normal,
                FontStyle::Bold,
                FontStyle::Italic,
                FontStyle::Oblique,
            ] {
                plotters::style::register_font(family, st, FONT_DEJAVU_SANS)
                    .map_err(|_| "DejaVuSans.ttf is not a valid TrueType font".to_string())?;
            }
        }
        Ok(())
    })
    .clone()
    .map_err(PlotError::Font)
}

/// A drawing error with the library's message (its error type depends on the backend).
#[derive(Debug)]
pub(crate) struct DrawErr(pub String);

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for DrawErr {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        DrawErr(e.to_string())
    }
}

pub(crate) type DrawResult = Result<(), DrawErr>;

/// A figure drawable on any plotters backend, so that PNG and SVG come from the same code.
pub(crate) trait Figure {
    /// Size in pixels (SVG user units).
    fn size(&self) -> (u32, u32);
    /// Draws on a white `root` of [`Figure::size`].
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult;
}

/// Runs `f`, turning a panic of the drawing library into an error.
pub(crate) fn guarded<T>(f: impl FnOnce() -> Result<T, DrawErr>) -> Result<T, DrawErr> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(p) => {
            let msg = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(DrawErr(format!("panic in the drawing code: {msg}")))
        }
    }
}

/// Draws `fig` into an RGB buffer (white background).
pub(crate) fn rasterize<F: Figure>(fig: &F) -> Result<(Vec<u8>, u32, u32), DrawErr> {
    let (w, h) = fig.size();
    let mut buf = vec![255u8; w as usize * h as usize * 3];
    guarded(|| {
        let root = backend::Clean::new(BitMapBackend::with_buffer(&mut buf, (w, h)), true)
            .into_drawing_area();
        root.fill(&WHITE)?;
        fig.draw(&root)?;
        root.present()?;
        Ok(())
    })?;
    Ok((buf, w, h))
}

/// Writes `dir/name.png` and `dir/name.svg`.
fn emit<F: Figure>(dir: &Path, name: &str, fig: &F) -> Result<Vec<PathBuf>, PlotError> {
    let png_path = dir.join(format!("{name}.png"));
    let (buf, w, h) = rasterize(fig).map_err(|e| PlotError::Draw {
        path: png_path.clone(),
        reason: e.0,
    })?;
    raster::write_png(&png_path, &buf, w, h)?;

    let svg_path = dir.join(format!("{name}.svg"));
    let mut svg = String::new();
    guarded(|| {
        let root = backend::Clean::new(SVGBackend::with_string(&mut svg, fig.size()), false)
            .into_drawing_area();
        root.fill(&WHITE)?;
        fig.draw(&root)?;
        root.present()?;
        Ok(())
    })
    .map_err(|e| PlotError::Draw {
        path: svg_path.clone(),
        reason: e.0,
    })?;
    std::fs::write(&svg_path, svg).map_err(|e| PlotError::Io {
        path: svg_path.clone(),
        reason: e.to_string(),
    })?;
    Ok(vec![png_path, svg_path])
}

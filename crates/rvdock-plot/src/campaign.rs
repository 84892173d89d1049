//! Figures of a Monte Carlo campaign, drawn from its `runs.csv` rows.
//!
//! Text is drawn with the embedded DejaVu Sans, as in the run figures; the PNG is encoded with
//! the `png` crate. A panic inside the drawing library comes back as an error naming the file.

use std::path::{Path, PathBuf};

use plotters::prelude::*;
use rvdock::mc::{wilson_interval, RunRecord, RunStatus, Z95};
use rvdock::scenario::Scenario;

use crate::{guarded, raster, register_fonts, style, DrawResult, PlotError};

const W: u32 = 1200;
const H: u32 = 800;
const FONT: &str = "sans-serif";

/// What the campaign figures need besides the rows.
#[derive(Debug, Clone)]
pub struct CampaignContext {
    /// Scenario name, for the titles.
    pub scenario: String,
    /// Servicers.
    pub servicers: usize,
    /// `r_CAS` (m).
    pub servicer_safety_distance_m: f64,
}

impl CampaignContext {
    /// The context of a campaign over `sc`.
    pub fn from_scenario(sc: &Scenario) -> Self {
        Self {
            scenario: sc.name.clone(),
            servicers: sc.servicers.len(),
            servicer_safety_distance_m: sc.controller.servicer_safety_distance_m,
        }
    }
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// Draw one figure into the PNG `path` with `f`, turning library errors and panics into
/// errors naming the file.
fn figure(path: &Path, f: impl FnOnce(&Area) -> DrawResult) -> Result<(), PlotError> {
    let mut buf = vec![255u8; (W * H * 3) as usize];
    guarded(|| {
        let area = BitMapBackend::with_buffer(&mut buf, (W, H)).into_drawing_area();
        area.fill(&WHITE)?;
        f(&area)?;
        area.present()?;
        Ok(())
    })
    .map_err(|e| PlotError::Draw {
        path: path.to_path_buf(),
        reason: e.0,
    })?;
    raster::write_png(path, &buf, W, H)
}

/// `(lo, hi)` of finite values, widened when empty or degenerate.
fn span(v: &[f64]) -> (f64, f64) {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-3 * lo.abs().max(1.0));
    (lo - pad, hi + pad)
}

/// The message drawn instead of an empty histogram: a title and one centred line.
fn empty_figure(area: &Area, title: &str, message: &str) -> DrawResult {
    let centre = |y: i32| (W as i32 / 2, y);
    let anchor = plotters::style::text_anchor::Pos::new(
        plotters::style::text_anchor::HPos::Center,
        plotters::style::text_anchor::VPos::Center,
    );
    area.draw(&Text::new(
        title.to_string(),
        centre(40),
        style::text(30).pos(anchor),
    ))?;
    area.draw(&Text::new(
        message.to_string(),
        centre(H as i32 / 2),
        style::text(34).color(&style::KEEP_OUT).pos(anchor),
    ))?;
    Ok(())
}

/// A histogram of `values` with `marker` (a vertical line and its label) if given; `empty`
/// is what the figure says when there is no value.
fn histogram(
    area: &Area,
    title: &str,
    x_label: &str,
    values: &[f64],
    marker: Option<(f64, &str)>,
    empty: &str,
) -> DrawResult {
    if values.is_empty() {
        return empty_figure(area, title, empty);
    }
    let (mut lo, mut hi) = span(values);
    if let Some((m, _)) = marker {
        lo = lo.min(m - 0.02 * (hi - lo));
        hi = hi.max(m + 0.02 * (hi - lo));
    }
    let bins = ((values.len() as f64).sqrt().ceil() as usize).clamp(5, 60);
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0u32; bins];
    for &v in values {
        let b = (((v - lo) / width) as usize).min(bins - 1);
        counts[b] += 1;
    }
    // Counts on an integer axis; a quarter of headroom above the tallest bar holds the legend.
    let tallest = counts.iter().copied().max().unwrap_or(0).max(1);
    let top = (f64::from(tallest) * 1.25).ceil() as u32;
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 30))
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(80)
        .build_cartesian_2d(lo..hi, 0u32..top)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc("runs")
        .y_labels((top as usize + 1).min(11))
        .label_style((FONT, 20))
        .axis_desc_style((FONT, 22))
        .draw()?;
    chart.draw_series(counts.iter().enumerate().map(|(b, &c)| {
        let x0 = lo + b as f64 * width;
        Rectangle::new(
            [(x0, 0), (x0 + width, c)],
            style::servicer_color(1).filled(),
        )
    }))?;
    chart.draw_series(counts.iter().enumerate().map(|(b, &c)| {
        let x0 = lo + b as f64 * width;
        Rectangle::new([(x0, 0), (x0 + width, c)], WHITE.stroke_width(1))
    }))?;
    if let Some((m, label)) = marker {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(m, 0), (m, top)],
                RED.stroke_width(3),
            )))?
            .label(label)
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(3)));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .margin(12)
            .label_font((FONT, 20))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .draw()?;
    }
    Ok(())
}

/// Write the figures of a campaign's `records` into `dir/figures`; returns the files written:
///
/// | file | content |
/// |---|---|
/// | `figures/mc_docking_time.png` | histogram of the docking time of the runs where all docked |
/// | `figures/mc_min_separation.png` | histogram of the minimum servicer separation, with `r_CAS` |
/// | `figures/mc_distance_vs_time.png` | per servicer: initial distance to its port against its docking time |
/// | `figures/mc_servicer_success.png` | success rate per servicer and overall, with 95 % Wilson intervals |
pub fn render_campaign(
    dir: &Path,
    ctx: &CampaignContext,
    records: &[RunRecord],
) -> Result<Vec<PathBuf>, PlotError> {
    register_fonts()?;
    let fig = dir.join("figures");
    std::fs::create_dir_all(&fig).map_err(|e| PlotError::Io {
        path: fig.clone(),
        reason: e.to_string(),
    })?;
    let ok: Vec<&RunRecord> = records
        .iter()
        .filter(|r| r.status == RunStatus::Ok)
        .collect();
    let n = records.len();
    let mut written = Vec::new();

    // Docking time.
    let t: Vec<f64> = ok.iter().filter_map(|r| r.t_dock_s).collect();
    let p = fig.join("mc_docking_time.png");
    let title = format!(
        "{}: docking time of the {} of {n} runs where all docked",
        ctx.scenario,
        t.len()
    );
    let none = format!("no run docked: in none of the {n} runs did every servicer dock");
    figure(&p, |a| {
        histogram(a, &title, "docking time (s)", &t, None, &none)
    })?;
    written.push(p);

    // Minimum separation.
    let d: Vec<f64> = ok
        .iter()
        .filter_map(|r| r.min_servicer_separation_m)
        .collect();
    let p = fig.join("mc_min_separation.png");
    let title = format!("{}: minimum servicer separation, {n} runs", ctx.scenario);
    let label = format!("r_CAS = {} m", ctx.servicer_safety_distance_m);
    figure(&p, |a| {
        histogram(
            a,
            &title,
            "minimum separation (m)",
            &d,
            Some((ctx.servicer_safety_distance_m, &label)),
            "no run with two servicers or more",
        )
    })?;
    written.push(p);

    // Initial distance against docking time, per servicer.
    let p = fig.join("mc_distance_vs_time.png");
    figure(&p, |a| {
        let mut pts: Vec<Vec<(f64, f64)>> = vec![Vec::new(); ctx.servicers];
        let mut undocked = vec![0usize; ctx.servicers];
        for r in &ok {
            for (i, s) in r.servicers.iter().enumerate().take(ctx.servicers) {
                match s.t_dock_s {
                    Some(t) => pts[i].push((s.initial_distance_m, t)),
                    None => undocked[i] += 1,
                }
            }
        }
        let xs: Vec<f64> = pts.iter().flatten().map(|p| p.0).collect();
        let ys: Vec<f64> = pts.iter().flatten().map(|p| p.1).collect();
        let (x0, x1) = span(&xs);
        let (y0, y1) = span(&ys);
        let mut chart = ChartBuilder::on(a)
            .caption(
                format!(
                    "{}: initial distance to the port vs docking time, {n} runs",
                    ctx.scenario
                ),
                (FONT, 30),
            )
            .margin(20)
            .x_label_area_size(60)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc("initial distance ‖r(0) − r_d(0)‖ (m)")
            .y_desc("docking time (s)")
            .label_style((FONT, 20))
            .axis_desc_style((FONT, 22))
            .draw()?;
        for (i, series) in pts.iter().enumerate() {
            let c = style::servicer_color(i + 1);
            chart
                .draw_series(
                    series
                        .iter()
                        .map(|&(x, y)| Circle::new((x, y), 4, c.mix(0.6).filled())),
                )?
                .label(format!(
                    "servicer {} ({} docked, {} not)",
                    i + 1,
                    series.len(),
                    undocked[i]
                ))
                .legend(move |(x, y)| Circle::new((x + 10, y), 6, c.filled()));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font((FONT, 20))
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    })?;
    written.push(p);

    // Success rate per servicer and overall.
    let p = fig.join("mc_servicer_success.png");
    figure(&p, |a| {
        let mut bars: Vec<(String, u64)> = (0..ctx.servicers)
            .map(|i| {
                let k = records
                    .iter()
                    .filter(|r| r.servicers.get(i).is_some_and(|s| s.docked))
                    .count();
                (format!("servicer {}", i + 1), k as u64)
            })
            .collect();
        bars.push((
            "all".into(),
            records.iter().filter(|r| r.docked_all).count() as u64,
        ));
        let nb = bars.len();
        let lows: Vec<f64> = bars
            .iter()
            .map(|b| wilson_interval(b.1, n as u64, Z95).0)
            .collect();
        let y0 = (lows.iter().copied().fold(1.0, f64::min) - 0.05).clamp(0.0, 0.95);
        let y0 = (y0 * 20.0).floor() / 20.0;
        let mut chart = ChartBuilder::on(a)
            .caption(
                format!(
                    "{}: docking success rate with 95 % Wilson interval, {n} runs",
                    ctx.scenario
                ),
                (FONT, 30),
            )
            .margin(20)
            .x_label_area_size(60)
            .y_label_area_size(80)
            .build_cartesian_2d(0.0..nb as f64, y0..1.0)?;
        let names: Vec<String> = bars
            .iter()
            .map(|(name, k)| {
                let rate = if n == 0 { 0.0 } else { *k as f64 / n as f64 };
                format!("{name}: {:.1} %", 100.0 * rate)
            })
            .collect();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(nb * 2 + 1)
            .x_label_formatter(&|x| {
                let k = x.floor() as usize;
                if (x - k as f64 - 0.5).abs() < 0.26 && k < names.len() {
                    names[k].clone()
                } else {
                    String::new()
                }
            })
            .y_desc("success rate")
            .label_style((FONT, 20))
            .axis_desc_style((FONT, 22))
            .draw()?;
        for (k, (_, s)) in bars.iter().enumerate() {
            let rate = if n == 0 { 0.0 } else { *s as f64 / n as f64 };
            let (lo, hi) = wilson_interval(*s, n as u64, Z95);
            let x = k as f64;
            let c = if k + 1 == nb {
                RGBColor(90, 90, 90)
            } else {
                style::servicer_color(k + 1)
            };
            chart.draw_series(std::iter::once(Rectangle::new(
                [(x + 0.2, y0), (x + 0.8, rate)],
                c.mix(0.8).filled(),
            )))?;
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(x + 0.5, lo), (x + 0.5, hi)],
                BLACK.stroke_width(3),
            )))?;
            for yv in [lo, hi] {
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![(x + 0.4, yv), (x + 0.6, yv)],
                    BLACK.stroke_width(3),
                )))?;
            }
        }
        Ok(())
    })?;
    written.push(p);
    Ok(written)
}

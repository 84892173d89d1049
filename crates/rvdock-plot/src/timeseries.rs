//! The time-history figures: tracking (paper Fig. 4), distance and inputs (Fig. 5), error norms
//! (Fig. 6) and separations (Fig. 7).

use std::ops::Range;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::data::{unwrap_backward, unwrap_forward, RunData, ServicerSeries};
use super::style::{self, entry, LegendEntry, Mark};
use super::{DrawErr, DrawResult, Figure, PlotContext};

pub(crate) type Chart2d<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

pub(crate) const X_LABEL_AREA: u32 = 48;
pub(crate) const Y_LABEL_AREA: u32 = 88;

/// A linear chart with labelled, gridded axes.
pub(crate) fn linear_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    x: Range<f64>,
    y: Range<f64>,
    x_desc: &str,
    y_desc: &str,
) -> Result<Chart2d<'a, DB>, DrawErr> {
    let mut chart = ChartBuilder::on(area)
        .margin_left(6)
        .margin_right(22)
        .margin_top(6)
        .margin_bottom(4)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(x.clone(), y.clone())?;
    let fx = style::tick_fmt(&x, 9);
    let fy = style::tick_fmt(&y, 7);
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_labels(9)
        .y_labels(7)
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .label_style(style::text(style::TICK_PX))
        .axis_desc_style(style::text(style::AXIS_DESC_PX))
        .max_light_lines(4)
        .light_line_style(style::GRID_LIGHT)
        .bold_line_style(style::GRID_BOLD)
        .draw()?;
    Ok(chart)
}

/// A horizontal dashed limit line across the chart.
fn hline<DB: DrawingBackend>(
    chart: &mut Chart2d<'_, DB>,
    x: &Range<f64>,
    y: f64,
    color: RGBColor,
) -> DrawResult {
    if !y.is_finite() {
        return Ok(());
    }
    chart.draw_series(DashedLineSeries::new(
        vec![(x.start, y), (x.end, y)],
        style::LONG_DASH.0,
        style::LONG_DASH.1,
        color.stroke_width(2),
    ))?;
    Ok(())
}

fn line<DB: DrawingBackend>(
    chart: &mut Chart2d<'_, DB>,
    pts: Vec<(f64, f64)>,
    style: ShapeStyle,
) -> DrawResult {
    if pts.len() >= 2 {
        chart.draw_series(LineSeries::new(pts, style))?;
    } else if let Some(&p) = pts.first() {
        chart.draw_series(std::iter::once(Circle::new(p, 2, style.filled())))?;
    }
    Ok(())
}

fn dashed<DB: DrawingBackend>(
    chart: &mut Chart2d<'_, DB>,
    pts: Vec<(f64, f64)>,
    style: ShapeStyle,
) -> DrawResult {
    if pts.len() >= 2 {
        chart.draw_series(DashedLineSeries::new(
            pts,
            style::SHORT_DASH.0,
            style::SHORT_DASH.1,
            style,
        ))?;
    }
    Ok(())
}

fn comp(v: &[[f64; 3]], i: usize) -> Vec<f64> {
    v.iter().map(|x| x[i]).collect()
}

fn norm(v: &[f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

pub(crate) fn fmt_num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if (1e-3..1e4).contains(&a) {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        let s = format!("{v:.3e}");
        match s.split_once('e') {
            Some((m, e)) => format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.')),
            None => s,
        }
    }
}

pub(crate) fn run_title(ctx: &PlotContext, what: &str) -> String {
    if ctx.scenario_name.is_empty() {
        what.to_string()
    } else {
        format!("{what} — scenario “{}”", ctx.scenario_name)
    }
}

// ----------------------------------------------------------------------------------------------
// Fig. 4: tracking

/// Actual vs desired position, velocity, attitude and angular velocity of one servicer.
pub(crate) struct Tracking {
    title: String,
    subtitle: String,
    id: usize,
    t: Vec<f64>,
    /// [quantity][axis] series; quantity = position, velocity, attitude, angular velocity.
    actual: [[Vec<f64>; 3]; 4],
    desired: [Option<[Vec<f64>; 3]>; 4],
    limit: [Option<f64>; 4],
}

impl Tracking {
    pub(crate) fn new(run: &RunData, s: &ServicerSeries, ctx: &PlotContext) -> Self {
        let tg = &run.target;
        let idx: Vec<usize> = s.t.iter().map(|&t| tg.index_at(t)).collect();
        let split = |v: &[[f64; 3]]| [comp(v, 0), comp(v, 1), comp(v, 2)];
        // Rotation vectors wrap at |φ| = π. Drawn continuous instead: φ_d from its initial
        // value forwards, φ backwards from the branch of φ_d at the end, so that a converged
        // servicer lies on its reference (both still the same rotations).
        let phi_d = unwrap_forward(&idx.iter().map(|&k| tg.phi[k]).collect::<Vec<_>>());
        let phi = match phi_d.last() {
            Some(&end) => unwrap_backward(&s.phi, end),
            None => s.phi.clone(),
        };
        let w_d: Vec<[f64; 3]> = idx.iter().map(|&k| tg.w[k]).collect();
        let mut subtitle = format!(
            "solid: servicer {}; dashed: desired (docking reference r_d, ṙ_d; target attitude φ_d and rate ω_d); \
             φ, φ_d unwrapped to be continuous (φ̂ (|φ| + 2πk) is the same rotation)",
            s.id
        );
        if let (Some(a), Some(b)) = (phi.first(), s.phi.first()) {
            if (0..3).any(|i| (a[i] - b[i]).abs() > 1e-9) {
                subtitle.push_str(&format!(
                    "; φ(0) = ({}) drawn as ({})",
                    b.map(fmt_num).join(", "),
                    a.map(fmt_num).join(", ")
                ));
            }
        }
        Self {
            title: run_title(ctx, &format!("Servicer {} tracking", s.id)),
            subtitle,
            id: s.id,
            t: s.t.clone(),
            actual: [split(&s.r), split(&s.v), split(&phi), split(&s.w)],
            desired: [
                Some(split(&s.rd)),
                Some(split(&s.vd)),
                Some(split(&phi_d)),
                Some(split(&w_d)),
            ],
            limit: [
                None,
                Some(ctx.max_velocity_mps),
                None,
                Some(ctx.max_angular_velocity_radps),
            ],
        }
    }
}

const QUANTITY: [(&str, &str, &str); 4] = [
    ("Relative position (LVLH)", "", "m"),
    ("Relative velocity (LVLH)", "v_", "m/s"),
    ("Attitude φ (body→ECI), unwrapped", "φ_", "rad"),
    ("Angular velocity ω (body)", "ω_", "rad/s"),
];

impl Figure for Tracking {
    fn size(&self) -> (u32, u32) {
        (1900, 1150)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let body = style::figure_header(root, &self.title, "")?;
        let color = style::servicer_color(self.id);
        let mut legend = vec![
            entry(format!("servicer {} (actual)", self.id), color, Mark::Line),
            entry("desired", style::DESIRED, Mark::Dashed),
        ];
        if let Some(v) = self.limit[1] {
            legend.push(entry(
                format!("±v_max = {} m/s", fmt_num(v)),
                style::LIMIT,
                Mark::LongDash,
            ));
        }
        if let Some(w) = self.limit[3] {
            legend.push(entry(
                format!("±ω_max = {} rad/s", fmt_num(w)),
                style::LIMIT,
                Mark::LongDash,
            ));
        }
        let lh = style::legend_height(&body, &legend) as i32;
        let (leg, rest) = body.split_vertically(lh);
        style::draw_legend(&leg, &legend)?;
        let (rest, foot) = rest.split_vertically(rest.dim_in_pixel().1 as i32 - 26);
        foot.draw(&Text::new(
            self.subtitle.clone(),
            (foot.dim_in_pixel().0 as i32 / 2, 2),
            style::text(style::SUBTITLE_PX - 2)
                .color(&style::NOTE)
                .pos(Pos::new(HPos::Center, VPos::Top)),
        ))?;
        let panels = rest.split_evenly((3, 4));
        let x = style::padded_range(self.t.iter().copied(), &[]);
        let x = self.t.first().copied().unwrap_or(x.start)..self.t.last().copied().unwrap_or(x.end);
        let x = if x.end > x.start {
            x
        } else {
            x.start..x.start + 1.0
        };
        for (k, area) in panels.iter().enumerate() {
            let (row, q) = (k / 4, k % 4);
            let (qname, prefix, unit) = QUANTITY[q];
            let a = &self.actual[q][row];
            let d = self.desired[q].as_ref().map(|d| &d[row]);
            let lim = self.limit[q];
            let mut extra = Vec::new();
            if let Some(l) = lim {
                extra.extend([l, -l]);
            }
            let y = style::padded_range(a.iter().chain(d.into_iter().flatten()).copied(), &extra);
            let title = if row == 0 { qname } else { "" };
            let area = style::panel(area, title, &[])?;
            let axis = style::COMPONENT_NAME[row];
            let y_desc = if prefix.is_empty() {
                format!("{axis} ({unit})")
            } else {
                format!("{prefix}{axis} ({unit})")
            };
            let x_desc = if row == 2 { "time t (s)" } else { "" };
            let mut chart = linear_chart(&area, x.clone(), y, x_desc, &y_desc)?;
            if let Some(l) = lim {
                hline(&mut chart, &x, l, style::LIMIT)?;
                hline(&mut chart, &x, -l, style::LIMIT)?;
            }
            for seg in style::segments(&self.t, a) {
                line(&mut chart, seg, color.stroke_width(2))?;
            }
            if let Some(d) = d {
                for seg in style::segments(&self.t, d) {
                    dashed(&mut chart, seg, style::DESIRED.stroke_width(2))?;
                }
            }
        }
        Ok(())
    }
}

// ----------------------------------------------------------------------------------------------
// Fig. 5: distance and inputs

/// Distance to the target with the holding radius, and the body force and torque.
pub(crate) struct Inputs {
    title: String,
    id: usize,
    t: Vec<f64>,
    dist: Vec<f64>,
    hold: Vec<f64>,
    fallback_t: Vec<f64>,
    force: [Vec<f64>; 3],
    force_cmd: Option<[Vec<f64>; 3]>,
    torque: [Vec<f64>; 3],
    torque_cmd: Option<[Vec<f64>; 3]>,
    f_max: f64,
    tau_max: f64,
}

/// Commanded series, when it differs visibly from the applied one.
fn differs(applied: &[[f64; 3]], cmd: &[[f64; 3]], limit: f64) -> Option<[Vec<f64>; 3]> {
    let tol = 1e-6 * limit.abs().max(1.0);
    let d = applied
        .iter()
        .zip(cmd)
        .any(|(a, c)| (0..3).any(|i| (a[i] - c[i]).abs() > tol));
    d.then(|| [comp(cmd, 0), comp(cmd, 1), comp(cmd, 2)])
}

impl Inputs {
    pub(crate) fn new(_run: &RunData, s: &ServicerSeries, ctx: &PlotContext) -> Self {
        let fallback_t =
            s.t.iter()
                .zip(&s.status)
                .filter(|(_, st)| st.as_str() != "solved")
                .map(|(&t, _)| t)
                .collect();
        Self {
            title: run_title(ctx, &format!("Servicer {}: distance and inputs", s.id)),
            id: s.id,
            t: s.t.clone(),
            dist: s.r.iter().map(norm).collect(),
            hold: s.holding_radius.clone(),
            fallback_t,
            force: [comp(&s.f, 0), comp(&s.f, 1), comp(&s.f, 2)],
            force_cmd: differs(&s.f, &s.f_cmd, ctx.max_force_n),
            torque: [comp(&s.tau, 0), comp(&s.tau, 1), comp(&s.tau, 2)],
            torque_cmd: differs(&s.tau, &s.tau_cmd, ctx.max_torque_nm),
            f_max: ctx.max_force_n,
            tau_max: ctx.max_torque_nm,
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn input_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        x: &Range<f64>,
        title: &str,
        sym: &str,
        unit: &str,
        applied: &[Vec<f64>; 3],
        cmd: &Option<[Vec<f64>; 3]>,
        limit: f64,
    ) -> DrawResult {
        let mut legend: Vec<LegendEntry> = (0..3)
            .map(|i| {
                entry(
                    format!("{sym}_{}", style::COMPONENT_NAME[i]),
                    style::COMPONENT[i],
                    Mark::Line,
                )
            })
            .collect();
        if cmd.is_some() {
            legend.push(entry("commanded (thin)", style::LIMIT, Mark::Thin));
        }
        legend.push(entry(
            format!("±{sym}_max = {} {unit}", fmt_num(limit)),
            style::LIMIT,
            Mark::LongDash,
        ));
        let area = style::panel(area, title, &legend)?;
        let all = applied
            .iter()
            .chain(cmd.iter().flatten())
            .flat_map(|v| v.iter().copied());
        let y = style::padded_range(all, &[limit, -limit]);
        let mut chart = linear_chart(
            &area,
            x.clone(),
            y,
            "time t (s)",
            &format!("{sym} ({unit})"),
        )?;
        hline(&mut chart, x, limit, style::LIMIT)?;
        hline(&mut chart, x, -limit, style::LIMIT)?;
        if let Some(c) = cmd {
            for (i, v) in c.iter().enumerate() {
                for seg in style::segments(&self.t, v) {
                    line(
                        &mut chart,
                        seg,
                        style::COMPONENT[i].mix(0.9).stroke_width(1),
                    )?;
                }
            }
        }
        for (i, v) in applied.iter().enumerate() {
            for seg in style::segments(&self.t, v) {
                line(&mut chart, seg, style::COMPONENT[i].stroke_width(2))?;
            }
        }
        Ok(())
    }
}

impl Figure for Inputs {
    fn size(&self) -> (u32, u32) {
        (1900, 640)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let body = style::figure_header(
            root,
            &self.title,
            "force and torque in the servicer body frame; applied (solid), commanded before saturation (thin) where it differs",
        )?;
        let panels = body.split_evenly((1, 3));
        let x = match (self.t.first(), self.t.last()) {
            (Some(&a), Some(&b)) if b > a => a..b,
            (Some(&a), _) => a..a + 1.0,
            _ => 0.0..1.0,
        };

        // (a) distance and holding radius
        let color = style::servicer_color(self.id);
        let mut legend = vec![
            entry("‖r‖", color, Mark::Line),
            entry("holding radius r_hold", style::KEEP_OUT, Mark::Line),
        ];
        if !self.fallback_t.is_empty() {
            legend.push(entry(
                format!("MPC fallback ({} steps)", self.fallback_t.len()),
                style::KEEP_OUT,
                Mark::Cross,
            ));
        }
        let area = style::panel(&panels[0], "Distance to target centre", &legend)?;
        let y = style::padded_range(self.dist.iter().chain(&self.hold).copied(), &[0.0]);
        let y = 0.0f64.min(y.start)..y.end;
        let y0 = y.start + 0.03 * (y.end - y.start);
        let mut chart = linear_chart(&area, x.clone(), y, "time t (s)", "distance (m)")?;
        line(
            &mut chart,
            style::staircase(&self.t, &self.hold),
            style::KEEP_OUT.stroke_width(2),
        )?;
        for seg in style::segments(&self.t, &self.dist) {
            line(&mut chart, seg, color.stroke_width(2))?;
        }
        chart.draw_series(
            self.fallback_t
                .iter()
                .map(|&t| Cross::new((t, y0), 5, style::KEEP_OUT.stroke_width(2))),
        )?;

        self.input_panel(
            &panels[1],
            &x,
            "Body force",
            "f",
            "N",
            &self.force,
            &self.force_cmd,
            self.f_max,
        )?;
        self.input_panel(
            &panels[2],
            &x,
            "Body torque",
            "τ",
            "N·m",
            &self.torque,
            &self.torque_cmd,
            self.tau_max,
        )?;
        Ok(())
    }
}

// ----------------------------------------------------------------------------------------------
// Fig. 6: error norms

/// Norms of the four tracking errors of every servicer, on log axes.
pub(crate) struct Errors {
    title: String,
    series: Vec<(usize, Vec<f64>, [Vec<f64>; 4])>,
    tol: [f64; 4],
    t_range: Range<f64>,
}

impl Errors {
    pub(crate) fn new(run: &RunData, ctx: &PlotContext) -> Self {
        let (a, b) = run.t_range();
        Self {
            title: run_title(ctx, "Tracking error norms"),
            series: run
                .servicers
                .iter()
                .map(|s| {
                    (
                        s.id,
                        s.t.clone(),
                        [
                            s.pos_err.clone(),
                            s.vel_err.clone(),
                            s.att_err.clone(),
                            s.angvel_err.clone(),
                        ],
                    )
                })
                .collect(),
            tol: [
                ctx.position_tol_m,
                ctx.velocity_tol_mps,
                ctx.attitude_tol_rad,
                ctx.angular_velocity_tol_radps,
            ],
            t_range: a..b,
        }
    }
}

const ERRORS: [(&str, &str, &str); 4] = [
    ("Position error", "‖Δr‖ (m)", "m"),
    ("Velocity error", "‖Δṙ‖ (m/s)", "m/s"),
    ("Attitude error", "‖Δφ‖ (rad)", "rad"),
    ("Angular velocity error", "‖Δω‖ (rad/s)", "rad/s"),
];

impl Figure for Errors {
    fn size(&self) -> (u32, u32) {
        (1500, 1050)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let body = style::figure_header(root, &self.title, "")?;
        let mut legend: Vec<LegendEntry> = self
            .series
            .iter()
            .map(|(id, _, _)| {
                entry(
                    format!("servicer {id}"),
                    style::servicer_color(*id),
                    Mark::Line,
                )
            })
            .collect();
        legend.push(entry("success tolerance", style::LIMIT, Mark::LongDash));
        let lh = style::legend_height(&body, &legend) as i32;
        let (leg, rest) = body.split_vertically(lh);
        style::draw_legend(&leg, &legend)?;
        let x = self.t_range.clone();
        for (q, area) in rest.split_evenly((2, 2)).iter().enumerate() {
            let (title, y_desc, unit) = ERRORS[q];
            let tol = self.tol[q];
            let title = format!("{title} (tolerance {} {unit})", fmt_num(tol));
            let area = style::panel(area, &title, &[])?;
            let y = style::log_range(
                self.series
                    .iter()
                    .flat_map(|(_, _, e)| e[q].iter().copied()),
                &[tol],
                // Four decades below the tolerance is detail enough; smaller values sit on
                // the bottom of the axis.
                if tol > 0.0 && tol.is_finite() {
                    tol * 1e-4
                } else {
                    1e-9
                },
            );
            let (floor, top) = (y.start, y.end);
            let mut chart = ChartBuilder::on(&area)
                .margin_left(6)
                .margin_right(22)
                .margin_top(6)
                .margin_bottom(4)
                .x_label_area_size(X_LABEL_AREA)
                .y_label_area_size(Y_LABEL_AREA)
                .build_cartesian_2d(x.clone(), y.log_scale())?;
            let fx = style::tick_fmt(&x, 9);
            chart
                .configure_mesh()
                .x_desc("time t (s)")
                .y_desc(y_desc)
                .x_labels(9)
                .y_labels(12)
                .x_label_formatter(&fx)
                .y_label_formatter(&style::log_tick)
                .label_style(style::text(style::TICK_PX))
                .axis_desc_style(style::text(style::AXIS_DESC_PX))
                .max_light_lines(4)
                .light_line_style(style::GRID_LIGHT)
                .bold_line_style(style::GRID_BOLD)
                .draw()?;
            if tol.is_finite() && tol > 0.0 {
                chart.draw_series(DashedLineSeries::new(
                    vec![(x.start, tol), (x.end, tol)],
                    style::LONG_DASH.0,
                    style::LONG_DASH.1,
                    style::LIMIT.stroke_width(2),
                ))?;
            }
            for (id, t, e) in &self.series {
                let clamped: Vec<f64> = e[q]
                    .iter()
                    .map(|&v| if v.is_finite() { v.max(floor) } else { v })
                    .collect();
                for seg in style::segments(t, &clamped) {
                    if seg.len() >= 2 {
                        chart.draw_series(LineSeries::new(
                            seg,
                            style::servicer_color(*id).stroke_width(2),
                        ))?;
                    }
                }
            }
            let clipped = self
                .series
                .iter()
                .any(|(_, _, e)| e[q].iter().any(|&v| v.is_finite() && v < floor));
            if clipped {
                floor_note(
                    &mut chart,
                    (x.end, top),
                    &format!("{} {unit}", fmt_num(floor)),
                )?;
            }
        }
        Ok(())
    }
}

/// Says, in the top right corner of a log chart whose x axis ends at `x_end` and y axis at
/// `y_top`, that values below `floor_text` (the axis bottom) are drawn on the bottom.
fn floor_note<DB: DrawingBackend, X: Ranged<ValueType = f64>, Y: Ranged<ValueType = f64>>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    (x_end, y_top): (f64, f64),
    floor_text: &str,
) -> DrawResult {
    let note = format!("values below {floor_text} are drawn on the axis floor");
    chart.draw_series(std::iter::once(
        EmptyElement::at((x_end, y_top))
            + Text::new(
                note,
                (-8, 8),
                style::text(style::TICK_PX)
                    .color(&style::NOTE)
                    .pos(Pos::new(HPos::Right, VPos::Top)),
            ),
    ))?;
    Ok(())
}

// ----------------------------------------------------------------------------------------------
// Fig. 7: separations

/// (servicer id, t, value)
type IdSeries = (usize, Vec<f64>, Vec<f64>);

/// One keep-out's clearance over time: `distance − keep-out radius` (m), of the servicer (or
/// pair) closest to it at each sample.
pub(crate) struct Clearance {
    label: String,
    color: RGBColor,
    mark: Mark,
    t: Vec<f64>,
    clearance_m: Vec<f64>,
    /// Which servicer (or pair) the sample belongs to, for the minimum's label.
    who: Vec<String>,
}

impl Clearance {
    /// The smallest finite clearance: (value, t, who).
    pub(crate) fn min(&self) -> Option<(f64, f64, &str)> {
        (0..self.t.len())
            .filter(|&k| self.clearance_m[k].is_finite())
            .min_by(|&a, &b| self.clearance_m[a].total_cmp(&self.clearance_m[b]))
            .map(|k| (self.clearance_m[k], self.t[k], self.who[k].as_str()))
    }
}

/// The smallest of several servicers' values at each sample time: (t, value, id).
pub(crate) fn envelope(per: &[IdSeries]) -> (Vec<f64>, Vec<f64>, Vec<usize>) {
    // The servicers share the MPC grid; samples are matched on it to the microsecond.
    let mut at: std::collections::BTreeMap<i64, (f64, f64, usize)> = Default::default();
    for (id, t, v) in per {
        for (&tk, &vk) in t.iter().zip(v) {
            if !(tk.is_finite() && vk.is_finite()) {
                continue;
            }
            let e = at.entry((tk * 1e6).round() as i64).or_insert((tk, vk, *id));
            if vk < e.1 {
                *e = (tk, vk, *id);
            }
        }
    }
    let mut out = (Vec::new(), Vec::new(), Vec::new());
    for (t, v, id) in at.into_values() {
        out.0.push(t);
        out.1.push(v);
        out.2.push(id);
    }
    out
}

/// Servicer–servicer distances with r_CAS, servicer–obstacle-centre distances with ρ_o, and
/// every keep-out's clearance on a log scale in millimetres.
///
/// Up to [`MAX_PAIRS_DRAWN`] pairs, each pair has its line; with more servicers (twelve make 66
/// pairs) each servicer's distance to its closest neighbour is drawn instead, and the clearance
/// panel shows the closest pair at each sample, so that the figure stays readable and still
/// shows the minimum and who reached it.
pub(crate) struct Separations {
    title: String,
    t_range: Range<f64>,
    r_cas: f64,
    /// The lines of the distance panel: every pair, or every servicer's closest neighbour.
    distances: Vec<DistanceLine>,
    /// per obstacle: (radius, per servicer (id, t, distance to centre))
    obstacles: Vec<([f64; 3], f64, Vec<IdSeries>)>,
    clearances: Vec<Clearance>,
}

/// The most servicer pairs drawn one by one (four servicers).
const MAX_PAIRS_DRAWN: usize = 6;

/// One line of the servicer–servicer distance panel.
struct DistanceLine {
    label: String,
    color: RGBColor,
    t: Vec<f64>,
    d_m: Vec<f64>,
}

/// Colours of the obstacle clearances (the pairs keep theirs; the target is grey).
const OBSTACLE_CLEARANCE: [RGBColor; 5] = [
    RGBColor(214, 39, 40),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

impl Separations {
    pub(crate) fn new(run: &RunData, ctx: &PlotContext) -> Self {
        let (a, b) = run.t_range();
        let ss = &run.servicers;
        let mut pairs = Vec::new();
        for i in 0..ss.len() {
            for j in i + 1..ss.len() {
                // Match samples by time (both files are on the MPC grid).
                let (si, sj) = (&ss[i], &ss[j]);
                let mut t = Vec::new();
                let mut d = Vec::new();
                let mut kj = 0;
                for (ki, &ti) in si.t.iter().enumerate() {
                    while kj + 1 < sj.len() && (sj.t[kj + 1] - ti).abs() <= (sj.t[kj] - ti).abs() {
                        kj += 1;
                    }
                    if kj < sj.len() && (sj.t[kj] - ti).abs() < 1e-6 * (1.0 + ti.abs()) {
                        let (p, q) = (si.r[ki], sj.r[kj]);
                        t.push(ti);
                        d.push(norm(&[p[0] - q[0], p[1] - q[1], p[2] - q[2]]));
                    }
                }
                pairs.push((si.id, sj.id, t, d));
            }
        }
        let obstacles: Vec<([f64; 3], f64, Vec<IdSeries>)> = ctx
            .obstacles
            .iter()
            .map(|&(c, rho)| {
                let per = ss
                    .iter()
                    .map(|s| {
                        let d =
                            s.r.iter()
                                .map(|p| norm(&[p[0] - c[0], p[1] - c[1], p[2] - c[2]]))
                                .collect();
                        (s.id, s.t.clone(), d)
                    })
                    .collect();
                (c, rho, per)
            })
            .collect();
        let r_cas = ctx.servicer_safety_distance_m;
        let (distances, mut clearances): (Vec<DistanceLine>, Vec<Clearance>) =
            if pairs.len() <= MAX_PAIRS_DRAWN {
                let lines = pairs
                    .iter()
                    .enumerate()
                    .map(|(k, (i, j, t, d))| DistanceLine {
                        label: format!("‖r_{i} − r_{j}‖"),
                        color: style::pair_color(k),
                        t: t.clone(),
                        d_m: d.clone(),
                    });
                let clear = pairs.iter().enumerate().map(|(k, (i, j, t, d))| Clearance {
                    label: format!("‖r_{i} − r_{j}‖ − r_CAS"),
                    color: style::pair_color(k),
                    mark: Mark::Line,
                    t: t.clone(),
                    clearance_m: d.iter().map(|d| d - r_cas).collect(),
                    who: vec![format!("S{i}–S{j}"); t.len()],
                });
                (lines.collect(), clear.collect())
            } else {
                // Each servicer's distance to its closest neighbour.
                let lines = ss.iter().map(|s| {
                    let per: Vec<IdSeries> = pairs
                        .iter()
                        .filter(|(i, j, _, _)| *i == s.id || *j == s.id)
                        .map(|(i, j, t, d)| (i + j - s.id, t.clone(), d.clone()))
                        .collect();
                    let (t, d_m, _) = envelope(&per);
                    DistanceLine {
                        label: format!("servicer {} to its closest neighbour", s.id),
                        color: style::servicer_color(s.id),
                        t,
                        d_m,
                    }
                });
                // The closest pair at each sample (the envelope's id is the pair's index).
                let per_pair: Vec<IdSeries> = pairs
                    .iter()
                    .enumerate()
                    .map(|(k, (_, _, t, d))| (k, t.clone(), d.iter().map(|d| d - r_cas).collect()))
                    .collect();
                let (t, clearance_m, k) = envelope(&per_pair);
                let closest_pair = Clearance {
                    label: "closest pair: min ‖r_i − r_j‖ − r_CAS".into(),
                    color: style::pair_color(0),
                    mark: Mark::Line,
                    t,
                    clearance_m,
                    who: k
                        .iter()
                        .map(|&k| format!("S{}–S{}", pairs[k].0, pairs[k].1))
                        .collect(),
                };
                (lines.collect(), vec![closest_pair])
            };
        let closest = |label: String, color: RGBColor, mark: Mark, per: &[IdSeries]| {
            let (t, c, id) = envelope(per);
            Clearance {
                label,
                color,
                mark,
                t,
                clearance_m: c,
                who: id.iter().map(|i| format!("S{i}")).collect(),
            }
        };
        for (o, (_, rho, per)) in obstacles.iter().enumerate() {
            let per: Vec<IdSeries> = per
                .iter()
                .map(|(id, t, d)| (*id, t.clone(), d.iter().map(|d| d - rho).collect()))
                .collect();
            clearances.push(closest(
                format!("obstacle {}: ‖r − c‖ − ρ", o + 1),
                OBSTACLE_CLEARANCE[o % OBSTACLE_CLEARANCE.len()],
                Mark::Dashed,
                &per,
            ));
        }
        let target: Vec<IdSeries> = ss
            .iter()
            .map(|s| {
                let c = s.r.iter().zip(&s.holding_radius);
                (s.id, s.t.clone(), c.map(|(r, h)| norm(r) - h).collect())
            })
            .collect();
        clearances.push(closest(
            "target: ‖r‖ − r_hold".into(),
            style::NOTE,
            Mark::LongDash,
            &target,
        ));
        Self {
            title: run_title(ctx, "Separation distances and clearances"),
            t_range: a..b,
            r_cas,
            distances,
            obstacles,
            clearances,
        }
    }

    fn n_panels(&self) -> usize {
        1 + self.obstacles.len()
    }

    fn grid(&self) -> (usize, usize) {
        let n = self.n_panels();
        if n == 1 {
            (1, 1)
        } else {
            (n.div_ceil(2), 2)
        }
    }

    /// Every keep-out's clearance, in mm on a log axis so that millimetres show next to metres.
    fn draw_clearances<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let x = self.t_range.clone();
        let mut legend: Vec<LegendEntry> = self
            .clearances
            .iter()
            .map(|c| {
                let min = match c.min() {
                    Some((v, t, who)) => {
                        format!(": min {} mm ({who}, t = {} s)", fmt_mm(1e3 * v), fmt_num(t))
                    }
                    None => String::new(),
                };
                entry(format!("{}{min}", c.label), c.color, c.mark)
            })
            .collect();
        let violated = self
            .clearances
            .iter()
            .any(|c| c.clearance_m.iter().any(|&v| v <= 0.0));
        if violated {
            legend.push(entry(
                "clearance ≤ 0 (keep-out entered)",
                style::KEEP_OUT,
                Mark::Cross,
            ));
        }
        let area = style::panel(
            area,
            "Clearance to each keep-out, closest servicer (MPC samples; summary.json: integrator steps)",
            &legend,
        )?;
        let mm = |v: &f64| 1e3 * v;
        let y = style::log_range(
            self.clearances
                .iter()
                .flat_map(|c| c.clearance_m.iter().map(mm)),
            &[],
            0.1,
        );
        // Down to a whole decade, so that the millimetre ticks are labelled.
        let floor = 10f64.powf(y.start.log10().floor());
        let (y, top) = (floor..y.end, y.end);
        let mut chart = ChartBuilder::on(&area)
            .margin_left(6)
            .margin_right(22)
            .margin_top(6)
            .margin_bottom(4)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(x.clone(), y.log_scale())?;
        let fx = style::tick_fmt(&x, 9);
        chart
            .configure_mesh()
            .x_desc("time t (s)")
            .y_desc("clearance (mm)")
            .x_labels(9)
            .y_labels(12)
            .x_label_formatter(&fx)
            .y_label_formatter(&style::log_tick)
            .label_style(style::text(style::TICK_PX))
            .axis_desc_style(style::text(style::AXIS_DESC_PX))
            .max_light_lines(4)
            .light_line_style(style::GRID_LIGHT)
            .bold_line_style(style::GRID_BOLD)
            .draw()?;
        let mut clipped = false;
        for c in &self.clearances {
            let v: Vec<f64> = c.clearance_m.iter().map(mm).collect();
            clipped |= v.iter().any(|&v| v.is_finite() && v < floor);
            let shown: Vec<f64> = v
                .iter()
                .map(|&v| if v.is_finite() { v.max(floor) } else { v })
                .collect();
            let style = c.color.stroke_width(2);
            for seg in style::segments(&c.t, &shown) {
                if seg.len() < 2 {
                    chart
                        .draw_series(seg.into_iter().map(|p| Circle::new(p, 2, style.filled())))?;
                    continue;
                }
                let dash = match c.mark {
                    Mark::Line => {
                        chart.draw_series(LineSeries::new(seg, style))?;
                        continue;
                    }
                    Mark::LongDash => style::LONG_DASH,
                    _ => style::SHORT_DASH,
                };
                chart.draw_series(DashedLineSeries::new(seg, dash.0, dash.1, style))?;
            }
            chart.draw_series(
                c.t.iter()
                    .zip(&c.clearance_m)
                    .filter(|(_, &v)| v <= 0.0)
                    .map(|(&t, _)| Cross::new((t, floor), 5, style::KEEP_OUT.stroke_width(2))),
            )?;
        }
        if clipped {
            floor_note(&mut chart, (x.end, top), &format!("{} mm", fmt_num(floor)))?;
        }
        Ok(())
    }
}

/// A length in mm with the decimals that matter at its size.
pub(crate) fn fmt_mm(v: f64) -> String {
    let a = v.abs();
    if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 10.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

/// Height of the clearance panel (px).
const CLEARANCE_H: u32 = 560;

impl Figure for Separations {
    fn size(&self) -> (u32, u32) {
        let (rows, cols) = self.grid();
        (
            if cols == 1 { 1000 } else { 1500 },
            90 + 440 * rows as u32 + CLEARANCE_H,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let body = style::figure_header(root, &self.title, "")?;
        let (rows, cols) = self.grid();
        let h = body.dim_in_pixel().1 as i32;
        let (top, bottom) = body.split_vertically(h - CLEARANCE_H as i32);
        self.draw_clearances(&bottom)?;
        let panels = top.split_evenly((rows, cols));
        let x = self.t_range.clone();
        // (a) pairs, or each servicer's closest neighbour
        let mut legend: Vec<LegendEntry> = self
            .distances
            .iter()
            .map(|l| entry(l.label.clone(), l.color, Mark::Line))
            .collect();
        legend.push(entry(
            format!("r_CAS = {} m", fmt_num(self.r_cas)),
            style::KEEP_OUT,
            Mark::LongDash,
        ));
        let area = style::panel(&panels[0], "Servicer–servicer distance", &legend)?;
        let y = style::padded_range(
            self.distances.iter().flat_map(|l| l.d_m.iter().copied()),
            &[0.0, self.r_cas],
        );
        let y = 0.0f64.min(y.start)..y.end;
        let mut chart = linear_chart(&area, x.clone(), y, "time t (s)", "distance (m)")?;
        hline(&mut chart, &x, self.r_cas, style::KEEP_OUT)?;
        for l in &self.distances {
            for seg in style::segments(&l.t, &l.d_m) {
                line(&mut chart, seg, l.color.stroke_width(2))?;
            }
        }
        if self.distances.is_empty() {
            area.draw(&Text::new(
                "one servicer: no pairs",
                (
                    area.dim_in_pixel().0 as i32 / 2,
                    area.dim_in_pixel().1 as i32 / 2,
                ),
                style::text(style::PANEL_TITLE_PX)
                    .color(&style::NOTE)
                    .pos(Pos::new(HPos::Center, VPos::Center)),
            ))?;
        }

        // (b)… obstacles
        for (o, (c, rho, per)) in self.obstacles.iter().enumerate() {
            let mut legend: Vec<LegendEntry> = per
                .iter()
                .map(|(id, _, _)| {
                    entry(
                        format!("servicer {id}"),
                        style::servicer_color(*id),
                        Mark::Line,
                    )
                })
                .collect();
            legend.push(entry(
                format!("radius ρ = {} m", fmt_num(*rho)),
                style::KEEP_OUT,
                Mark::LongDash,
            ));
            let title = format!(
                "Distance to obstacle {} centre ({}, {}, {}) m",
                o + 1,
                fmt_num(c[0]),
                fmt_num(c[1]),
                fmt_num(c[2])
            );
            let area = style::panel(&panels[o + 1], &title, &legend)?;
            let y = style::padded_range(per.iter().flat_map(|p| p.2.iter().copied()), &[0.0, *rho]);
            let y = 0.0f64.min(y.start)..y.end;
            let mut chart = linear_chart(&area, x.clone(), y, "time t (s)", "distance (m)")?;
            hline(&mut chart, &x, *rho, style::KEEP_OUT)?;
            for (id, t, d) in per {
                for seg in style::segments(t, d) {
                    line(&mut chart, seg, style::servicer_color(*id).stroke_width(2))?;
                }
            }
        }
        Ok(())
    }
}

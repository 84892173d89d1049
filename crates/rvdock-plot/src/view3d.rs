//! The trajectories in LVLH: a 3D view and the three orthographic projections.

use std::ops::Range;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::data::{mat_to_rows, RunData};
use super::scene::{self, Bounds, BoxLook, Camera, Prim, Scene, V3};
use super::style::{self, entry, Mark};
use super::timeseries::{fmt_num, linear_chart, run_title, X_LABEL_AREA, Y_LABEL_AREA};
use super::{DrawResult, Figure, PlotContext};

/// Default camera of the 3D views: azimuth −60°, elevation 25° (+z up).
pub(crate) const AZIMUTH: f64 = -60.0 * std::f64::consts::PI / 180.0;
pub(crate) const ELEVATION: f64 = 25.0 * std::f64::consts::PI / 180.0;

pub(crate) const AXIS_TITLES: [&str; 3] =
    ["x radial (m)", "y along-track (m)", "z orbit normal (m)"];

pub(crate) const TARGET_COLOR: RGBColor = RGBColor(150, 150, 160);
pub(crate) const OBSTACLE_COLOR: RGBColor = RGBColor(200, 60, 60);

/// The parts of a run drawn in LVLH.
pub(crate) struct View3d {
    title: String,
    note: String,
    paths: Vec<(usize, Vec<V3>)>,
    ports: Vec<(usize, V3)>,
    obstacles: Vec<(V3, f64)>,
    /// Target body→LVLH at the last sample (rows of the matrix), half extents.
    target_rot: [[f64; 3]; 3],
    target_half: V3,
}

impl View3d {
    pub(crate) fn new(run: &RunData, ctx: &PlotContext) -> Self {
        let tg = &run.target;
        let k_end = tg.t.len().saturating_sub(1);
        let r_ot = tg.r_ot(k_end);
        // The final docking port in LVLH: the last r_d.
        let ports = run
            .servicers
            .iter()
            .filter_map(|s| Some((s.id, *s.rd.last()?)))
            .collect();
        let note = format!(
            "target box and ports at t = {} s; ○ start, ● end of each trajectory",
            fmt_num(tg.t.last().copied().unwrap_or(0.0))
        );
        Self {
            title: run_title(ctx, "Trajectories in LVLH (relative to the target centre)"),
            note,
            paths: run.servicers.iter().map(|s| (s.id, s.r.clone())).collect(),
            ports,
            obstacles: ctx.obstacles.clone(),
            target_rot: mat_to_rows(r_ot.matrix()),
            target_half: ctx.target_half_extents_m,
        }
    }

    fn target_corners(&self) -> Vec<V3> {
        let r = &self.target_rot;
        let h = self.target_half;
        let mut out = Vec::with_capacity(8);
        for k in 0..8 {
            let b = [
                if k & 1 != 0 { h[0] } else { -h[0] },
                if k & 2 != 0 { h[1] } else { -h[1] },
                if k & 4 != 0 { h[2] } else { -h[2] },
            ];
            out.push([0, 1, 2].map(|i| r[i][0] * b[0] + r[i][1] * b[1] + r[i][2] * b[2]));
        }
        out
    }

    fn all_points(&self) -> Vec<V3> {
        let mut pts: Vec<V3> = self
            .paths
            .iter()
            .flat_map(|(_, p)| p.iter().copied())
            .collect();
        pts.extend(self.ports.iter().map(|p| p.1));
        pts.extend(self.target_corners());
        for (c, r) in &self.obstacles {
            pts.push(scene::add(c, &[*r; 3]));
            pts.push(scene::add(c, &[-*r; 3]));
        }
        pts
    }

    fn draw_3d<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult {
        let area = &style::panel(
            area,
            "3D view (azimuth −60°, elevation 25°), equal scale on x, y, z",
            &[],
        )?;
        let (w, h) = area.dim_in_pixel();
        // A cube, so that a metre is as long along every axis and the grids match.
        let cube = Bounds::cube_around(self.all_points(), 0.04);
        let cam = Camera::fit(
            &cube,
            AZIMUTH,
            ELEVATION,
            (0.0, 0.0, w as f64, h as f64),
            62.0,
        );
        scene::draw_axes(area, &cam, &cube, AXIS_TITLES, style::TICK_PX, 6)?;
        let mut sc = Scene::default();
        for (c, r) in &self.obstacles {
            sc.wire_sphere(
                *c,
                *r,
                Some(OBSTACLE_COLOR.mix(0.10).filled()),
                OBSTACLE_COLOR.mix(0.55).stroke_width(1),
                5,
                6,
            );
        }
        sc.solid_box(
            [0.0; 3],
            &self.target_rot,
            self.target_half,
            BoxLook {
                base: TARGET_COLOR,
                alpha: 0.9,
                edge: Some(RGBColor(60, 60, 60).stroke_width(1)),
            },
            &cam,
        );
        for (id, p) in &self.paths {
            let col = style::servicer_color(*id);
            sc.polyline(p, col.stroke_width(2));
            if let Some(&s) = p.iter().find(|q| q.iter().all(|v| v.is_finite())) {
                sc.push(Prim::Dot(s, 6, col.stroke_width(2)));
                sc.push(Prim::Label(
                    s,
                    format!("S{id}"),
                    style::LEGEND_PX,
                    col,
                    (9, -9),
                ));
            }
            if let Some(&e) = p.iter().rev().find(|q| q.iter().all(|v| v.is_finite())) {
                sc.push(Prim::Dot(e, 5, col.filled()));
            }
        }
        for (_, p) in &self.ports {
            sc.push(Prim::Cross(*p, 7, BLACK.stroke_width(2)));
        }
        sc.draw(area, &cam)
    }

    /// One orthographic projection onto axes (a, b), equal scale on both axes.
    fn draw_projection<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        a: usize,
        b: usize,
    ) -> DrawResult {
        let names = ["x", "y", "z"];
        let title = format!("Projection on the {}–{} plane", names[a], names[b]);
        let area = style::panel(area, &title, &[])?;
        let pts = self.all_points();
        let ra = style::padded_range(pts.iter().map(|p| p[a]), &[]);
        let rb = style::padded_range(pts.iter().map(|p| p[b]), &[]);
        // Plotting-area pixels of `linear_chart` (its margins and label areas).
        let (w, h) = area.dim_in_pixel();
        let pw = (w as f64 - 28.0 - Y_LABEL_AREA as f64).max(10.0);
        let ph = (h as f64 - 10.0 - X_LABEL_AREA as f64).max(10.0);
        let (ra, rb) = equal_aspect(ra, rb, pw, ph);
        let mut chart = linear_chart(&area, ra, rb, AXIS_TITLES[a], AXIS_TITLES[b])?;
        for (c, r) in &self.obstacles {
            let circle: Vec<(f64, f64)> = (0..=48)
                .map(|k| {
                    let th = 2.0 * std::f64::consts::PI * k as f64 / 48.0;
                    (c[a] + r * th.cos(), c[b] + r * th.sin())
                })
                .collect();
            chart.draw_series(std::iter::once(Polygon::new(
                circle.clone(),
                OBSTACLE_COLOR.mix(0.15).filled(),
            )))?;
            chart.draw_series(std::iter::once(PathElement::new(
                circle,
                OBSTACLE_COLOR.mix(0.8).stroke_width(1),
            )))?;
        }
        // Target box: its 12 edges projected.
        let c = self.target_corners();
        let mut edges = Vec::new();
        for i in 0..8usize {
            for bit in [1usize, 2, 4] {
                let j = i | bit;
                if j != i {
                    edges.push(vec![(c[i][a], c[i][b]), (c[j][a], c[j][b])]);
                }
            }
        }
        chart.draw_series(
            edges
                .into_iter()
                .map(|e| PathElement::new(e, RGBColor(60, 60, 60).stroke_width(1))),
        )?;
        for (id, p) in &self.paths {
            let col = style::servicer_color(*id);
            let pts: Vec<(f64, f64)> = p
                .iter()
                .filter(|q| q.iter().all(|v| v.is_finite()))
                .map(|q| (q[a], q[b]))
                .collect();
            if pts.len() >= 2 {
                chart.draw_series(LineSeries::new(pts.clone(), col.stroke_width(2)))?;
            }
            if let Some(&s) = pts.first() {
                chart.draw_series(std::iter::once(Circle::new(s, 6, col.stroke_width(2))))?;
            }
            if let Some(&e) = pts.last() {
                chart.draw_series(std::iter::once(Circle::new(e, 5, col.filled())))?;
            }
        }
        chart.draw_series(
            self.ports
                .iter()
                .map(|(_, p)| Cross::new((p[a], p[b]), 7, BLACK.stroke_width(2))),
        )?;
        Ok(())
    }
}

/// Widens one of the ranges so that a metre is as long on both axes of a `pw × ph` plot.
pub(crate) fn equal_aspect(
    ra: Range<f64>,
    rb: Range<f64>,
    pw: f64,
    ph: f64,
) -> (Range<f64>, Range<f64>) {
    let (sa, sb) = (ra.end - ra.start, rb.end - rb.start);
    let m_per_px = (sa / pw).max(sb / ph);
    let (na, nb) = (m_per_px * pw, m_per_px * ph);
    let (ca, cb) = (0.5 * (ra.start + ra.end), 0.5 * (rb.start + rb.end));
    (
        (ca - 0.5 * na)..(ca + 0.5 * na),
        (cb - 0.5 * nb)..(cb + 0.5 * nb),
    )
}

impl Figure for View3d {
    fn size(&self) -> (u32, u32) {
        (1600, 1450)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let body = style::figure_header(root, &self.title, &self.note)?;
        let mut legend: Vec<_> = self
            .paths
            .iter()
            .map(|(id, _)| {
                entry(
                    format!("servicer {id}"),
                    style::servicer_color(*id),
                    Mark::Line,
                )
            })
            .collect();
        legend.push(entry("final docking port", BLACK, Mark::Cross));
        if !self.obstacles.is_empty() {
            legend.push(entry("obstacle", OBSTACLE_COLOR, Mark::Disc));
        }
        legend.push(entry("target (final attitude)", TARGET_COLOR, Mark::Square));
        let lh = style::legend_height(&body, &legend) as i32;
        let (leg, rest) = body.split_vertically(lh);
        style::draw_legend(&leg, &legend)?;
        let panels = rest.split_evenly((2, 2));
        self.draw_3d(&panels[0])?;
        self.draw_projection(&panels[1], 0, 1)?;
        self.draw_projection(&panels[2], 0, 2)?;
        self.draw_projection(&panels[3], 1, 2)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_aspect_makes_metres_equal() {
        let (a, b) = equal_aspect(0.0..10.0, 0.0..2.0, 500.0, 400.0);
        let ma = (a.end - a.start) / 500.0;
        let mb = (b.end - b.start) / 400.0;
        assert!((ma - mb).abs() < 1e-12);
        assert!(a.start <= 0.0 && a.end >= 10.0 && b.start <= 0.0 && b.end >= 2.0);
    }
}

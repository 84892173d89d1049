//! `animation.gif`: the docking in LVLH.
//!
//! Each frame shows, on the left, the whole scene (fixed camera, as in the 3D view): the target
//! as a box rotating with its true attitude `R_OT = R_OI R_d` and its body axes, each servicer
//! as a small box with its body axes (`R_OI R_i`; x, y, z in red, green, blue) and a trail that
//! fades over [`TRAIL_S`] seconds, the obstacles, and the holding-radius sphere. Each servicer
//! has its own holding radius; the sphere drawn is the smallest of them at that time, i.e. the
//! region that no servicer may enter. On the right: a close-up of the target (true scale, same
//! camera) and the clock, the distances and the MPC status.
//!
//! The servicer boxes are symbols (0.3 m half size, at least 4 px), not the servicers' shapes.
//! Frames are every k-th MPC sample, k the smallest stride giving at most
//! `max_animation_frames` frames; the last frame is held for 2 s.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::data::{mat_to_rows, rot_from_phi, RunData};
use super::raster::GifWriter;
use super::scene::{self, Bounds, BoxLook, Camera, Prim, Scene, V3};
use super::style;
use super::timeseries::fmt_num;
use super::view3d::{AZIMUTH, ELEVATION, OBSTACLE_COLOR, TARGET_COLOR};
use super::{rasterize, DrawResult, Figure, PlotContext, PlotError, PlotOptions};

/// Frame size in pixels.
pub(crate) const WIDTH: u32 = 640;
pub(crate) const HEIGHT: u32 = 480;
/// Seconds of trail behind each servicer.
pub(crate) const TRAIL_S: f64 = 12.0;
const SIDE_W: i32 = 214;
const HEADER_H: i32 = 26;
const SERVICER_HALF_M: f64 = 0.3;

struct Anim<'a> {
    run: &'a RunData,
    title: String,
    cube: Bounds,
    close: Bounds,
    obstacles: Vec<(V3, f64)>,
    target_half: V3,
    speedup: f64,
}

struct FrameFig<'a> {
    anim: &'a Anim<'a>,
    t: f64,
}

/// Index of the last sample at or before `t`.
fn sample_at(ts: &[f64], t: f64) -> Option<usize> {
    let k = ts.partition_point(|&s| s <= t + 1e-9);
    k.checked_sub(1)
}

impl Anim<'_> {
    /// The scene at time `t` for a camera; `detail` picks the close-up (true-scale symbols).
    fn scene(&self, t: f64, cam: &Camera, close: bool) -> Scene {
        let run = self.run;
        let tg = &run.target;
        let kt = tg.index_at(t);
        let mut sc = Scene::default();
        let bg = RGBColor(255, 255, 255);
        let px = cam.px_per_m;

        if !close {
            for (c, r) in &self.obstacles {
                sc.wire_sphere(
                    *c,
                    *r,
                    Some(OBSTACLE_COLOR.mix(0.10).filled()),
                    OBSTACLE_COLOR.mix(0.5).stroke_width(1),
                    3,
                    4,
                );
            }
        }

        // Holding radius: the smallest over the servicers at t.
        let hold = run
            .servicers
            .iter()
            .filter_map(|s| sample_at(&s.t, t).map(|k| s.holding_radius[k]))
            .filter(|h| h.is_finite() && *h > 0.0)
            .fold(f64::INFINITY, f64::min);
        if hold.is_finite() {
            sc.wire_sphere(
                [0.0; 3],
                hold,
                None,
                style::KEEP_OUT.mix(0.35).stroke_width(1),
                3,
                4,
            );
        }

        let r_ot = mat_to_rows(tg.r_ot(kt).matrix());
        sc.solid_box(
            [0.0; 3],
            &r_ot,
            self.target_half,
            BoxLook {
                base: TARGET_COLOR,
                alpha: 0.95,
                edge: Some(RGBColor(60, 60, 60).stroke_width(1)),
            },
            cam,
        );
        let tmax = self.target_half.iter().fold(0.0f64, |a, b| a.max(*b));
        sc.triad([0.0; 3], &r_ot, (1.6 * tmax).max(14.0 / px), 2);

        let r_oi = tg.r_oi(kt);
        for s in &run.servicers {
            let Some(k) = sample_at(&s.t, t) else {
                continue;
            };
            let col = style::servicer_color(s.id);
            // Fading trail: colour mixed towards the background with age.
            let k0 = s.t.partition_point(|&u| u < t - TRAIL_S);
            for j in k0..k {
                let age = (t - s.t[j + 1]).max(0.0) / TRAIL_S;
                let f = (1.0 - age).clamp(0.0, 1.0);
                let c = RGBColor(
                    (bg.0 as f64 + (col.0 as f64 - bg.0 as f64) * f) as u8,
                    (bg.1 as f64 + (col.1 as f64 - bg.1 as f64) * f) as u8,
                    (bg.2 as f64 + (col.2 as f64 - bg.2 as f64) * f) as u8,
                );
                sc.push(Prim::Seg(s.r[j], s.r[j + 1], c.stroke_width(2)));
            }
            let p = s.r[k];
            if !p.iter().all(|v| v.is_finite()) {
                continue;
            }
            let rot = mat_to_rows((r_oi * rot_from_phi(&s.phi[k])).matrix());
            let half = if close {
                SERVICER_HALF_M
            } else {
                SERVICER_HALF_M.max(4.0 / px)
            };
            let look = BoxLook {
                base: col,
                alpha: 1.0,
                edge: Some(col.stroke_width(1)),
            };
            sc.solid_box(p, &rot, [half; 3], look, cam);
            sc.triad(p, &rot, (3.0 * SERVICER_HALF_M).max(13.0 / px), 2);
            if !close {
                sc.push(Prim::Label(p, format!("S{}", s.id), 12, col, (8, -10)));
            }
        }
        if close {
            sc.clip_to(&self.close);
        }
        sc
    }
}

impl Figure for FrameFig<'_> {
    fn size(&self) -> (u32, u32) {
        (WIDTH, HEIGHT)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let a = self.anim;
        let (w, h) = (WIDTH as i32, HEIGHT as i32);
        let (head, body) = root.split_vertically(HEADER_H);
        head.draw(&Text::new(
            a.title.clone(),
            (8, HEADER_H / 2),
            style::text(15).pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
        head.draw(&Text::new(
            format!("t = {:6.1} s", self.t),
            (w - 10, HEADER_H / 2),
            style::text(17).pos(Pos::new(HPos::Right, VPos::Center)),
        ))?;
        let (main, side) = body.split_horizontally(w - SIDE_W);

        // Whole scene.
        let (mw, mh) = main.dim_in_pixel();
        let cam = Camera::fit(
            &a.cube,
            AZIMUTH,
            ELEVATION,
            (0.0, 0.0, mw as f64, mh as f64),
            42.0,
        );
        scene::draw_axes(&main, &cam, &a.cube, ["x (m)", "y (m)", "z (m)"], 11, 5)?;
        a.scene(self.t, &cam, false).draw(&main, &cam)?;

        // Close-up of the target.
        let (sw, _) = side.dim_in_pixel();
        let (cu, info) = side.split_vertically(sw as i32);
        cu.draw(&Text::new(
            format!("close-up ±{} m", fmt_num(a.close.half[0])),
            (sw as i32 / 2, 2),
            style::text(12).pos(Pos::new(HPos::Center, VPos::Top)),
        ))?;
        let ccam = Camera::fit(
            &a.close,
            AZIMUTH,
            ELEVATION,
            (0.0, 14.0, sw as f64, sw as f64 - 14.0),
            26.0,
        );
        scene::draw_axes(&cu, &ccam, &a.close, ["x", "y", "z"], 10, 3)?;
        a.scene(self.t, &ccam, true).draw(&cu, &ccam)?;

        // Status text.
        let mut y = 8;
        let line_h = 16;
        let font = style::text(12);
        for s in &a.run.servicers {
            let Some(k) = sample_at(&s.t, self.t) else {
                continue;
            };
            let col = style::servicer_color(s.id);
            let d = {
                let p = s.r[k];
                (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt()
            };
            info.draw(&Rectangle::new([(8, y + 2), (18, y + 12)], col.filled()))?;
            info.draw(&Text::new(
                format!("S{}  ‖r‖ {:5.2} m  Δr {:.3} m", s.id, d, s.pos_err[k]),
                (24, y + 7),
                font.pos(Pos::new(HPos::Left, VPos::Center)),
            ))?;
            y += line_h;
            if s.status[k] != "solved" {
                info.draw(&Text::new(
                    format!("     MPC: {}", s.status[k]),
                    (24, y + 7),
                    font.color(&style::KEEP_OUT)
                        .pos(Pos::new(HPos::Left, VPos::Center)),
                ))?;
                y += line_h;
            }
        }
        y += 4;
        let notes = [
            ("red sphere: smallest holding radius", style::KEEP_OUT),
            ("axes: body x, y, z = red, green, blue", style::NOTE),
            ("servicer boxes are symbols", style::NOTE),
        ];
        for (n, c) in notes {
            info.draw(&Text::new(
                n,
                (8, y + 7),
                font.color(&c).pos(Pos::new(HPos::Left, VPos::Center)),
            ))?;
            y += line_h;
        }
        info.draw(&Text::new(
            format!("playback ×{}", fmt_num((a.speedup * 100.0).round() / 100.0)),
            (8, h - HEADER_H - sw as i32 - 12),
            font.color(&style::NOTE)
                .pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
        Ok(())
    }
}

/// Renders the animation to `path`.
pub(crate) fn render(
    path: &Path,
    run: &RunData,
    ctx: &PlotContext,
    opts: &PlotOptions,
) -> Result<(), PlotError> {
    let times: Vec<f64> = {
        // The frame clock: the target's samples (one per MPC step).
        let mut t: Vec<f64> = run
            .target
            .t
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .collect();
        if t.is_empty() {
            t = run
                .servicers
                .first()
                .map(|s| s.t.clone())
                .unwrap_or_default();
        }
        t
    };
    if times.is_empty() {
        return Err(PlotError::Format {
            path: path.to_path_buf(),
            reason: "no samples to animate".into(),
        });
    }
    let max_frames = opts.max_animation_frames.max(2);
    let stride = times.len().div_ceil(max_frames).max(1);
    let mut frames: Vec<f64> = times.iter().copied().step_by(stride).collect();
    if let (Some(&last), Some(&f)) = (times.last(), frames.last()) {
        if last > f {
            frames.push(last);
        }
    }
    let fps = opts.animation_fps.max(1);
    let delay_cs = ((100.0 / fps as f64).round() as u16).max(2);
    let dt = if times.len() > 1 {
        (times[times.len() - 1] - times[0]) / (times.len() - 1) as f64
    } else {
        0.1
    };
    let speedup = stride as f64 * dt / (delay_cs as f64 / 100.0);

    let mut pts: Vec<V3> = run
        .servicers
        .iter()
        .flat_map(|s| s.r.iter().copied())
        .collect();
    for (c, r) in &ctx.obstacles {
        pts.push(scene::add(c, &[*r; 3]));
        pts.push(scene::add(c, &[-*r; 3]));
    }
    let hmax = ctx
        .target_half_extents_m
        .iter()
        .fold(0.0f64, |a, b| a.max(*b))
        * 3f64.sqrt();
    pts.push([hmax; 3]);
    pts.push([-hmax; 3]);
    let pmax = ctx
        .docking_ports_m
        .iter()
        .map(|p| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt())
        .fold(0.0f64, f64::max);
    let close_half = (1.5 * pmax + 0.5).max(2.0 * hmax).max(1.5);
    let anim = Anim {
        run,
        title: if ctx.scenario_name.is_empty() {
            "rvdock".into()
        } else {
            format!("rvdock — {}", ctx.scenario_name)
        },
        cube: Bounds::around(pts, 0.04),
        close: Bounds::cube([0.0; 3], (close_half * 2.0).round() / 2.0),
        obstacles: ctx.obstacles.clone(),
        target_half: ctx.target_half_extents_m,
        speedup,
    };

    let draw = |t: f64| -> Result<Vec<u8>, PlotError> {
        let fig = FrameFig { anim: &anim, t };
        rasterize(&fig)
            .map(|(buf, _, _)| buf)
            .map_err(|e| PlotError::Draw {
                path: path.to_path_buf(),
                reason: format!("frame at t = {t} s: {}", e.0),
            })
    };
    let n = frames.len();
    let samples = [0, n / 4, n / 2, 3 * n / 4, n - 1]
        .iter()
        .map(|&k| draw(frames[k]))
        .collect::<Result<Vec<_>, _>>()?;
    let refs: Vec<&[u8]> = samples.iter().map(|s| s.as_slice()).collect();
    let mut gif = GifWriter::new(path, WIDTH, HEIGHT, &refs)?;

    // Render in batches on the available cores, encode in order.
    let workers = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
        .clamp(1, 4);
    let batch = 4 * workers;
    let mut k = 0;
    while k < n {
        let end = (k + batch).min(n);
        let chunk = &frames[k..end];
        let per = chunk.len().div_ceil(workers);
        let rendered: Vec<Result<Vec<u8>, PlotError>> = std::thread::scope(|s| {
            let handles: Vec<_> = chunk
                .chunks(per.max(1))
                .map(|c| s.spawn(|| c.iter().map(|&t| draw(t)).collect::<Vec<_>>()))
                .collect();
            handles
                .into_iter()
                .flat_map(|h| {
                    h.join().unwrap_or_else(|_| {
                        vec![Err(PlotError::Draw {
                            path: path.to_path_buf(),
                            reason: "a frame-rendering thread panicked".into(),
                        })]
                    })
                })
                .collect()
        });
        for (j, f) in rendered.into_iter().enumerate() {
            let delay = if k + j + 1 == n { 200 } else { delay_cs };
            gif.push(&f?, delay)?;
        }
        k = end;
    }
    gif.finish()
}

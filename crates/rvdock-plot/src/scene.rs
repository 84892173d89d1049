//! A small orthographic 3D renderer on a plotters 2D drawing area, for the 3D view and the
//! animation.
//!
//! World coordinates are LVLH (x radial, y along-track, z orbit normal; m). The camera looks at
//! the centre of a cube from azimuth `az` (about +z, from +x) and elevation `el`, with +z up on
//! the screen; the projection is a proper rotation, so the drawn frame is right-handed. Scene
//! primitives are depth-sorted (painter's algorithm on segment midpoints and face centroids).
//! Axes are drawn matplotlib-style: the three back panels with grid lines, tick labels and axis
//! titles on the silhouette edges nearest to the viewer's bottom-left.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::style;
use super::DrawResult;

pub(crate) type V3 = [f64; 3];

fn dot(a: &V3, b: &V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn sub(a: &V3, b: &V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub(crate) fn add(a: &V3, b: &V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
pub(crate) fn scale(a: &V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// An axis-aligned box `centre ± half` holding the scene (drawn with one scale on all axes).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Bounds {
    pub centre: V3,
    pub half: V3,
}

impl Bounds {
    /// A cube `centre ± half`.
    pub(crate) fn cube(centre: V3, half: f64) -> Self {
        Self {
            centre,
            half: [half; 3],
        }
    }

    /// The smallest box around the finite points, enlarged by `pad` (relative); no side is
    /// shorter than a quarter of the longest one (nor than 1 m), so a flat scene keeps depth.
    pub(crate) fn around(points: impl IntoIterator<Item = V3>, pad: f64) -> Self {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in points {
            if p.iter().all(|v| v.is_finite()) {
                for i in 0..3 {
                    lo[i] = lo[i].min(p[i]);
                    hi[i] = hi[i].max(p[i]);
                }
            }
        }
        if !lo[0].is_finite() {
            return Self::cube([0.0; 3], 1.0);
        }
        let centre = [0, 1, 2].map(|i| 0.5 * (lo[i] + hi[i]));
        let half = [0, 1, 2].map(|i| 0.5 * (hi[i] - lo[i]) * (1.0 + pad));
        let longest = half.iter().fold(0.5f64, |a, b| a.max(*b));
        Self {
            centre,
            half: half.map(|h| h.max(0.25 * longest).max(0.5)),
        }
    }

    /// The smallest cube around the finite points, enlarged by `pad` (relative).
    pub(crate) fn cube_around(points: impl IntoIterator<Item = V3>, pad: f64) -> Self {
        let b = Self::around(points, pad);
        Self::cube(b.centre, b.half.iter().fold(0.0f64, |a, h| a.max(*h)))
    }

    /// All three sides equal.
    fn is_cube(&self) -> bool {
        self.half[0] == self.half[1] && self.half[1] == self.half[2]
    }

    fn lo(&self, i: usize) -> f64 {
        self.centre[i] - self.half[i]
    }
    fn hi(&self, i: usize) -> f64 {
        self.centre[i] + self.half[i]
    }
    fn corner(&self, s: [bool; 3]) -> V3 {
        [0, 1, 2].map(|i| if s[i] { self.hi(i) } else { self.lo(i) })
    }
}

/// Orthographic camera fitted to a pixel rectangle.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Camera {
    right: V3,
    up: V3,
    /// Unit vector from the scene towards the viewer.
    toward: V3,
    centre: V3,
    /// Pixels per metre.
    pub px_per_m: f64,
    cx: f64,
    cy: f64,
}

impl Camera {
    /// Looks at `cube` from azimuth `az` and elevation `el` (rad) and fits the cube's projection
    /// into `(x, y, w, h)` pixels less `margin` on every side.
    pub(crate) fn fit(
        cube: &Bounds,
        az: f64,
        el: f64,
        rect: (f64, f64, f64, f64),
        margin: f64,
    ) -> Self {
        let toward = [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()];
        // right = up_world × toward … normalised; up = toward × right.
        let right = {
            let r = [-toward[1], toward[0], 0.0];
            let n = dot(&r, &r).sqrt().max(1e-12);
            scale(&r, 1.0 / n)
        };
        let up = [
            toward[1] * right[2] - toward[2] * right[1],
            toward[2] * right[0] - toward[0] * right[2],
            toward[0] * right[1] - toward[1] * right[0],
        ];
        let mut cam = Self {
            right,
            up,
            toward,
            centre: cube.centre,
            px_per_m: 1.0,
            cx: 0.0,
            cy: 0.0,
        };
        let (mut umin, mut umax, mut vmin, mut vmax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for k in 0..8 {
            let c = cube.corner([k & 1 != 0, k & 2 != 0, k & 4 != 0]);
            let d = sub(&c, &cube.centre);
            let (u, v) = (dot(&d, &right), dot(&d, &up));
            umin = umin.min(u);
            umax = umax.max(u);
            vmin = vmin.min(v);
            vmax = vmax.max(v);
        }
        let (x, y, w, h) = rect;
        let (aw, ah) = ((w - 2.0 * margin).max(10.0), (h - 2.0 * margin).max(10.0));
        cam.px_per_m = (aw / (umax - umin).max(1e-9)).min(ah / (vmax - vmin).max(1e-9));
        cam.cx = x + w / 2.0 - cam.px_per_m * 0.5 * (umin + umax);
        cam.cy = y + h / 2.0 + cam.px_per_m * 0.5 * (vmin + vmax);
        cam
    }

    pub(crate) fn project_f(&self, p: &V3) -> (f64, f64) {
        let d = sub(p, &self.centre);
        (
            self.cx + self.px_per_m * dot(&d, &self.right),
            self.cy - self.px_per_m * dot(&d, &self.up),
        )
    }

    pub(crate) fn project(&self, p: &V3) -> (i32, i32) {
        let (x, y) = self.project_f(p);
        (clamp_px(x), clamp_px(y))
    }

    /// Distance behind the view plane through the centre (larger = farther).
    pub(crate) fn depth(&self, p: &V3) -> f64 {
        -dot(&sub(p, &self.centre), &self.toward)
    }

    pub(crate) fn toward(&self) -> V3 {
        self.toward
    }
}

fn clamp_px(v: f64) -> i32 {
    if v.is_finite() {
        v.clamp(-1e6, 1e6).round() as i32
    } else {
        -100_000
    }
}

/// "Nice" tick values inside `[lo, hi]`, about `n` of them.
pub(crate) fn nice_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return vec![];
    }
    let raw = span / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut v = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while v <= hi + 1e-9 * step && out.len() < 50 {
        out.push(if v.abs() < 1e-9 * step { 0.0 } else { v });
        v += step;
    }
    out
}

fn fmt_tick(v: f64, ticks: &[f64]) -> String {
    let step = if ticks.len() > 1 {
        (ticks[1] - ticks[0]).abs()
    } else {
        1.0
    };
    // As many decimals as the step needs (2.5 → 1, 0.25 → 2, 5 → 0).
    let dec = (0..7)
        .find(|&d| {
            let m = step * 10f64.powi(d);
            (m - m.round()).abs() < 1e-6 * m.max(1.0)
        })
        .unwrap_or(6) as usize;
    format!("{v:.dec$}")
}

/// Draws the back panels, grid, edges, ticks and axis titles of `cube`.
pub(crate) fn draw_axes<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    cam: &Camera,
    cube: &Bounds,
    titles: [&str; 3],
    label_px: u32,
    n_ticks: usize,
) -> DrawResult {
    let tw = cam.toward();
    let panel_fill = RGBColor(246, 246, 248);
    let grid = style::GRID_BOLD.stroke_width(1);
    // Fewer ticks on an axis that is short on the screen (about 4 label heights per tick);
    // on a cube, one tick step for all three (the median of their counts).
    let counts: [usize; 3] = [0, 1, 2].map(|i| {
        let (mut p0, mut p1) = (cube.centre, cube.centre);
        p0[i] = cube.lo(i);
        p1[i] = cube.hi(i);
        let (a, b) = (cam.project_f(&p0), cam.project_f(&p1));
        let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        ((len / (4.0 * label_px as f64)) as usize).clamp(2, n_ticks.max(2))
    });
    let mut sorted = counts;
    sorted.sort_unstable();
    let ticks: [Vec<f64>; 3] = [0, 1, 2].map(|i| {
        let n = if cube.is_cube() { sorted[1] } else { counts[i] };
        nice_ticks(cube.lo(i), cube.hi(i), n)
    });
    // Face (axis a, side s): outward normal ±e_a; a back face has normal·toward < 0.
    let is_back = |a: usize, s: bool| (if s { tw[a] } else { -tw[a] }) < 0.0;
    for a in 0..3 {
        for s in [false, true] {
            if !is_back(a, s) {
                continue;
            }
            let (b, c) = ((a + 1) % 3, (a + 2) % 3);
            let mk = |vb: bool, vc: bool| {
                let mut sel = [false; 3];
                sel[a] = s;
                sel[b] = vb;
                sel[c] = vc;
                cam.project(&cube.corner(sel))
            };
            let poly = vec![
                mk(false, false),
                mk(true, false),
                mk(true, true),
                mk(false, true),
            ];
            area.draw(&Polygon::new(poly.clone(), panel_fill.filled()))?;
            // Grid lines along b and c at the ticks of the other axis.
            for (along, across) in [(b, c), (c, b)] {
                for &t in &ticks[across] {
                    let mut p0 = cube.corner([false; 3]);
                    p0[a] = if s { cube.hi(a) } else { cube.lo(a) };
                    p0[across] = t;
                    let mut p1 = p0;
                    p0[along] = cube.lo(along);
                    p1[along] = cube.hi(along);
                    area.draw(&PathElement::new(
                        vec![cam.project(&p0), cam.project(&p1)],
                        grid,
                    ))?;
                }
            }
            let mut closed = poly;
            closed.push(closed[0]);
            area.draw(&PathElement::new(
                closed,
                RGBColor(150, 150, 150).stroke_width(1),
            ))?;
        }
    }

    // Tick labels on one silhouette edge per axis.
    let mut placed: Vec<(f64, f64, f64, f64)> = Vec::new();
    let (ccx, ccy) = cam.project_f(&cube.centre);
    let font = style::text(label_px);
    for a in 0..3 {
        let (b, c) = ((a + 1) % 3, (a + 2) % 3);
        let mut best: Option<(f64, V3, V3)> = None;
        for (sb, sc) in [(false, false), (true, false), (false, true), (true, true)] {
            // Silhouette edge: exactly one of its two faces is a back face.
            if is_back(b, sb) == is_back(c, sc) {
                continue;
            }
            let mut p0 = [0.0; 3];
            p0[b] = if sb { cube.hi(b) } else { cube.lo(b) };
            p0[c] = if sc { cube.hi(c) } else { cube.lo(c) };
            let mut p1 = p0;
            p0[a] = cube.lo(a);
            p1[a] = cube.hi(a);
            let (q0, q1) = (cam.project_f(&p0), cam.project_f(&p1));
            let (mx, my) = (0.5 * (q0.0 + q1.0), 0.5 * (q0.1 + q1.1));
            let vertical = (q1.0 - q0.0).abs() < (q1.1 - q0.1).abs();
            // Prefer the lowest edge on screen; for a near-vertical axis the leftmost.
            let score = if vertical { -mx } else { my };
            if best.as_ref().is_none_or(|(s, _, _)| score > *s) {
                best = Some((score, p0, p1));
            }
        }
        let Some((_, p0, p1)) = best else { continue };
        let (q0, q1) = (cam.project_f(&p0), cam.project_f(&p1));
        let (mx, my) = (0.5 * (q0.0 + q1.0), 0.5 * (q0.1 + q1.1));
        // Outward direction in the screen: from the cube's centre to the edge, normal to it.
        let (ex, ey) = (q1.0 - q0.0, q1.1 - q0.1);
        let el = (ex * ex + ey * ey).sqrt().max(1e-9);
        let (mut nx, mut ny) = (-ey / el, ex / el);
        if nx * (mx - ccx) + ny * (my - ccy) < 0.0 {
            nx = -nx;
            ny = -ny;
        }
        let tick_len = 0.45 * label_px as f64;
        let gap = 0.3 * label_px as f64;
        let size = |t: &str| {
            area.estimate_text_size(t, &font)
                .map(|(w, h)| (w as f64, h as f64))
                .unwrap_or((0.6 * label_px as f64 * t.len() as f64, label_px as f64))
        };
        // Half the extent of a w × h label along the outward normal.
        let along_n = |(w, h): (f64, f64)| 0.5 * (nx.abs() * w + ny.abs() * h);
        let mut reach: f64 = 0.0;
        for &t in &ticks[a] {
            let mut p = p0;
            p[a] = t;
            let (x, y) = cam.project_f(&p);
            area.draw(&PathElement::new(
                vec![
                    (clamp_px(x), clamp_px(y)),
                    (clamp_px(x + tick_len * nx), clamp_px(y + tick_len * ny)),
                ],
                RGBColor(110, 110, 110).stroke_width(1),
            ))?;
            let label = fmt_tick(t, &ticks[a]);
            let ext = size(&label);
            let d = tick_len + gap + along_n(ext);
            reach = reach.max(d + along_n(ext));
            let (lx, ly) = clamp_in(area, (x + d * nx, y + d * ny), ext);
            // Skip a label that would overlap one already drawn (e.g. at a shared corner).
            let rect = (
                lx as f64 - ext.0 / 2.0 - 2.0,
                ly as f64 - ext.1 / 2.0 - 1.0,
                lx as f64 + ext.0 / 2.0 + 2.0,
                ly as f64 + ext.1 / 2.0 + 1.0,
            );
            if placed.iter().any(|q: &(f64, f64, f64, f64)| {
                rect.0 < q.2 && q.0 < rect.2 && rect.1 < q.3 && q.1 < rect.3
            }) {
                continue;
            }
            placed.push(rect);
            area.draw(&Text::new(
                label,
                (lx, ly),
                font.pos(Pos::new(HPos::Center, VPos::Center)),
            ))?;
        }
        // The title beyond the tick labels; along a near-vertical edge it is turned upright.
        let vertical = ey.abs() > ex.abs();
        let (w, h) = size(titles[a]);
        let ext = if vertical { (h, w) } else { (w, h) };
        let d = reach.max(tick_len) + gap + along_n(ext);
        let (tx, ty) = clamp_in(area, (mx + d * nx, my + d * ny), ext);
        let tfont = if vertical {
            font.transform(FontTransform::Rotate270)
        } else {
            font.clone()
        };
        area.draw(&Text::new(
            titles[a].to_string(),
            (tx, ty),
            tfont.pos(Pos::new(HPos::Center, VPos::Center)),
        ))?;
    }
    Ok(())
}

/// `p` moved so that a centred label of size `ext` stays inside `area`.
fn clamp_in<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: (f64, f64),
    ext: (f64, f64),
) -> (i32, i32) {
    let (w, h) = area.dim_in_pixel();
    let fit = |v: f64, half: f64, lim: f64| {
        let (lo, hi) = (half + 2.0, lim - half - 2.0);
        if lo > hi {
            lim / 2.0
        } else {
            v.clamp(lo, hi)
        }
    };
    (
        clamp_px(fit(p.0, ext.0 / 2.0, w as f64)),
        clamp_px(fit(p.1, ext.1 / 2.0, h as f64)),
    )
}

/// Colour, opacity and edge line of a box.
#[derive(Clone, Copy)]
pub(crate) struct BoxLook {
    pub base: RGBColor,
    pub alpha: f64,
    pub edge: Option<ShapeStyle>,
}

/// A primitive of a scene, drawn in depth order.
#[derive(Clone)]
pub(crate) enum Prim {
    Seg(V3, V3, ShapeStyle),
    Face(Vec<V3>, ShapeStyle, Option<ShapeStyle>),
    Dot(V3, i32, ShapeStyle),
    Cross(V3, i32, ShapeStyle),
    Label(V3, String, u32, RGBColor, (i32, i32)),
    /// A sphere's silhouette disc (centre, radius in m).
    Disc(V3, f64, ShapeStyle),
}

#[derive(Default)]
pub(crate) struct Scene {
    prims: Vec<Prim>,
}

impl Scene {
    pub(crate) fn push(&mut self, p: Prim) {
        self.prims.push(p);
    }

    pub(crate) fn polyline(&mut self, pts: &[V3], style: ShapeStyle) {
        for w in pts.windows(2) {
            if w[0].iter().chain(&w[1]).all(|v| v.is_finite()) {
                self.prims.push(Prim::Seg(w[0], w[1], style));
            }
        }
    }

    /// A wireframe sphere: silhouette disc, `n_lat` latitude circles and `n_lon` meridians.
    pub(crate) fn wire_sphere(
        &mut self,
        c: V3,
        r: f64,
        fill: Option<ShapeStyle>,
        wire: ShapeStyle,
        n_lat: usize,
        n_lon: usize,
    ) {
        if let Some(f) = fill {
            self.prims.push(Prim::Disc(c, r, f));
        }
        let n = 40;
        for i in 1..=n_lat {
            let lat =
                -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * i as f64 / (n_lat + 1) as f64;
            let pts: Vec<V3> = (0..=n)
                .map(|k| {
                    let lon = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
                    add(
                        &c,
                        &scale(
                            &[lat.cos() * lon.cos(), lat.cos() * lon.sin(), lat.sin()],
                            r,
                        ),
                    )
                })
                .collect();
            self.polyline(&pts, wire);
        }
        for j in 0..n_lon {
            let lon = std::f64::consts::PI * j as f64 / n_lon as f64;
            let pts: Vec<V3> = (0..=n)
                .map(|k| {
                    let th = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
                    add(
                        &c,
                        &scale(&[th.cos() * lon.cos(), th.cos() * lon.sin(), th.sin()], r),
                    )
                })
                .collect();
            self.polyline(&pts, wire);
        }
    }

    /// A box `centre + R·(±h)` with shaded faces; `rot` columns are the body axes in LVLH.
    pub(crate) fn solid_box(
        &mut self,
        centre: V3,
        rot: &[[f64; 3]; 3],
        half: V3,
        look: BoxLook,
        cam: &Camera,
    ) {
        let BoxLook { base, alpha, edge } = look;
        let axis = |i: usize| [rot[0][i], rot[1][i], rot[2][i]];
        let light = {
            let l = add(&cam.toward(), &[0.3, 0.2, 0.6]);
            let n = dot(&l, &l).sqrt();
            scale(&l, 1.0 / n)
        };
        for a in 0..3 {
            for s in [-1.0, 1.0] {
                let n = scale(&axis(a), s);
                let (b, c) = ((a + 1) % 3, (a + 2) % 3);
                let fc = add(&centre, &scale(&n, half[a]));
                let eb = scale(&axis(b), half[b]);
                let ec = scale(&axis(c), half[c]);
                let pts = vec![
                    add(&fc, &add(&eb, &ec)),
                    add(&fc, &sub(&eb, &ec)),
                    sub(&fc, &add(&eb, &ec)),
                    add(&fc, &sub(&ec, &eb)),
                ];
                // Lambert shading, never darker than 45 %.
                let k = 0.45 + 0.55 * dot(&n, &light).max(0.0);
                let col = RGBColor(
                    (base.0 as f64 * k) as u8,
                    (base.1 as f64 * k) as u8,
                    (base.2 as f64 * k) as u8,
                );
                self.prims
                    .push(Prim::Face(pts, col.mix(alpha).filled(), edge));
            }
        }
    }

    /// Body axes x, y, z (red, green, blue) of length `len` from `origin`.
    pub(crate) fn triad(&mut self, origin: V3, rot: &[[f64; 3]; 3], len: f64, width: u32) {
        for (i, col) in style::COMPONENT.iter().enumerate() {
            let tip = add(&origin, &scale(&[rot[0][i], rot[1][i], rot[2][i]], len));
            self.prims
                .push(Prim::Seg(origin, tip, col.stroke_width(width)));
        }
    }

    /// Keeps only what lies inside `cube`: segments are clipped, other primitives are kept when
    /// all their points are inside.
    pub(crate) fn clip_to(&mut self, cube: &Bounds) {
        let inside =
            |p: &V3| (0..3).all(|i| (p[i] - cube.centre[i]).abs() <= cube.half[i] * (1.0 + 1e-9));
        let prims = std::mem::take(&mut self.prims);
        for p in prims {
            match p {
                Prim::Seg(a, b, st) => {
                    if let Some((a, b)) = clip_segment(&a, &b, cube) {
                        self.prims.push(Prim::Seg(a, b, st));
                    }
                }
                Prim::Face(ref pts, _, _) => {
                    if pts.iter().all(inside) {
                        self.prims.push(p);
                    }
                }
                Prim::Dot(q, ..) | Prim::Cross(q, ..) | Prim::Label(q, ..) => {
                    if inside(&q) {
                        self.prims.push(p);
                    }
                }
                Prim::Disc(c, r, _) => {
                    if inside(&c) && cube.half.iter().all(|h| r < *h) {
                        self.prims.push(p);
                    }
                }
            }
        }
    }

    fn depth(cam: &Camera, p: &Prim) -> f64 {
        match p {
            Prim::Seg(a, b, _) => cam.depth(&scale(&add(a, b), 0.5)),
            Prim::Face(pts, _, _) => {
                let c = pts.iter().fold([0.0; 3], |s, q| add(&s, q));
                cam.depth(&scale(&c, 1.0 / pts.len().max(1) as f64))
            }
            Prim::Dot(p, _, _) | Prim::Cross(p, _, _) => cam.depth(p) - 1e-3,
            // Labels on top of everything.
            Prim::Label(..) => f64::NEG_INFINITY,
            // The disc is drawn behind the sphere's wire (at its far side).
            Prim::Disc(c, r, _) => cam.depth(c) + r,
        }
    }

    /// Draws every primitive, farthest first.
    pub(crate) fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        cam: &Camera,
    ) -> DrawResult {
        let mut order: Vec<(f64, usize)> = self
            .prims
            .iter()
            .enumerate()
            .map(|(k, p)| (Self::depth(cam, p), k))
            .collect();
        order.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        for (_, k) in order {
            match &self.prims[k] {
                Prim::Seg(a, b, st) => {
                    area.draw(&PathElement::new(vec![cam.project(a), cam.project(b)], *st))?;
                }
                Prim::Face(pts, fill, edge) => {
                    let q: Vec<(i32, i32)> = pts.iter().map(|p| cam.project(p)).collect();
                    area.draw(&Polygon::new(q.clone(), *fill))?;
                    if let Some(e) = edge {
                        let mut closed = q;
                        closed.push(closed[0]);
                        area.draw(&PathElement::new(closed, *e))?;
                    }
                }
                Prim::Dot(p, r, st) => {
                    area.draw(&Circle::new(cam.project(p), *r, *st))?;
                }
                Prim::Cross(p, r, st) => {
                    area.draw(&Cross::new(cam.project(p), *r, *st))?;
                }
                Prim::Label(p, s, px, col, (dx, dy)) => {
                    let (x, y) = cam.project(p);
                    area.draw(&Text::new(
                        s.clone(),
                        (x + dx, y + dy),
                        style::text(*px)
                            .color(col)
                            .pos(Pos::new(HPos::Left, VPos::Center)),
                    ))?;
                }
                Prim::Disc(c, r, st) => {
                    if !(c.iter().all(|v| v.is_finite()) && r.is_finite()) {
                        continue;
                    }
                    let rp = (r * cam.px_per_m).round().clamp(0.0, 1e4) as i32;
                    area.draw(&Circle::new(cam.project(c), rp, *st))?;
                }
            }
        }
        Ok(())
    }
}

/// The part of segment `a b` inside `cube` (Liang–Barsky).
pub(crate) fn clip_segment(a: &V3, b: &V3, cube: &Bounds) -> Option<(V3, V3)> {
    let d = sub(b, a);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for i in 0..3 {
        let (lo, hi) = (cube.lo(i), cube.hi(i));
        if d[i].abs() < 1e-15 {
            if a[i] < lo || a[i] > hi {
                return None;
            }
            continue;
        }
        let (mut ta, mut tb) = ((lo - a[i]) / d[i], (hi - a[i]) / d[i]);
        if ta > tb {
            std::mem::swap(&mut ta, &mut tb);
        }
        t0 = t0.max(ta);
        t1 = t1.min(tb);
        if t0 > t1 {
            return None;
        }
    }
    Some((add(a, &scale(&d, t0)), add(a, &scale(&d, t1))))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_are_clipped_to_the_cube() {
        let cube = Bounds::cube([0.0; 3], 1.0);
        let (a, b) = clip_segment(&[-3.0, 0.0, 0.0], &[0.5, 0.0, 0.0], &cube).unwrap();
        assert!((a[0] + 1.0).abs() < 1e-12 && (b[0] - 0.5).abs() < 1e-12);
        assert!(clip_segment(&[2.0, 2.0, 0.0], &[3.0, 2.0, 0.0], &cube).is_none());
        assert!(clip_segment(&[-2.0, 1.5, 0.0], &[2.0, 1.5, 0.0], &cube).is_none());
    }

    #[test]
    fn tick_labels_show_the_step() {
        let t = nice_ticks(-10.5, 0.5, 5);
        assert_eq!(t, vec![-10.0, -7.5, -5.0, -2.5, 0.0]);
        assert_eq!(fmt_tick(-7.5, &t), "-7.5");
        assert_eq!(fmt_tick(-10.0, &t), "-10.0");
        let t = nice_ticks(0.0, 10.0, 5);
        assert_eq!(fmt_tick(4.0, &t), "4");
    }

    #[test]
    fn ticks_are_nice() {
        assert_eq!(
            nice_ticks(0.0, 10.0, 5),
            vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]
        );
        let t = nice_ticks(-3.3, 7.1, 5);
        assert_eq!(t.first(), Some(&-2.5));
        assert!(nice_ticks(1.0, 1.0, 5).is_empty());
    }

    #[test]
    fn camera_is_a_proper_rotation() {
        // Right-handed screen frame: right × up = toward.
        let cube = Bounds {
            centre: [1.0, 2.0, 3.0],
            half: [2.0, 1.0, 3.0],
        };
        let cam = Camera::fit(&cube, -1.0, 0.4, (0.0, 0.0, 400.0, 300.0), 10.0);
        let (r, u, t) = (cam.right, cam.up, cam.toward);
        let x = [
            r[1] * u[2] - r[2] * u[1],
            r[2] * u[0] - r[0] * u[2],
            r[0] * u[1] - r[1] * u[0],
        ];
        for i in 0..3 {
            assert!((x[i] - t[i]).abs() < 1e-12);
        }
        // +z is up on the screen (smaller pixel y).
        let (_, y0) = cam.project_f(&[1.0, 2.0, 3.0]);
        let (_, y1) = cam.project_f(&[1.0, 2.0, 4.0]);
        assert!(y1 < y0);
        // The cube fits in the rectangle.
        for k in 0..8 {
            let (x, y) = cam.project_f(&cube.corner([k & 1 != 0, k & 2 != 0, k & 4 != 0]));
            assert!(
                (9.0..=391.0).contains(&x) && (9.0..=291.0).contains(&y),
                "{x} {y}"
            );
        }
    }
}

//! A pass-through drawing backend that replaces plotters' line rasterizer.
//!
//! plotters 0.3 draws a path wider than 1 px as one polygon outlining the whole path: two
//! consecutive equal pixel coordinates (dense samples) give a zero-length direction and a NaN
//! vertex, drawn as a spike to the image corner, and a path that crosses itself leaves holes.
//! Its 1-px anti-aliased line drops pixels at the end of short segments, so a densely sampled
//! curve looks dotted. [`Clean`] drops repeated points from every path and, for raster output,
//! strokes lines and paths itself: each pixel's coverage is its distance to the nearest segment
//! of the path (round joins and caps, anti-aliased, each pixel painted once per path, so
//! translucent paths stay even). Everything else is forwarded unchanged.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
};

pub(crate) struct Clean<DB> {
    inner: DB,
    /// Stroke lines and paths here (raster backends) rather than in the backend (SVG).
    raster: bool,
}

impl<DB: DrawingBackend> Clean<DB> {
    pub(crate) fn new(inner: DB, raster: bool) -> Self {
        Self { inner, raster }
    }
}

fn dedup(path: impl IntoIterator<Item = BackendCoord>) -> Vec<BackendCoord> {
    let mut v: Vec<BackendCoord> = Vec::new();
    for p in path {
        if v.last() != Some(&p) {
            v.push(p);
        }
    }
    v
}

/// A fast hasher for pixel coordinates (FxHash's multiply-rotate); SipHash dominated stroking.
#[derive(Default)]
struct PixelHasher(u64);

impl Hasher for PixelHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }
    fn write_i32(&mut self, v: i32) {
        self.write_u64(v as u32 as u64);
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(5) ^ v).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}

type PixelMap = HashMap<(i32, i32), f64, BuildHasherDefault<PixelHasher>>;

/// Anti-aliased, round joins and caps.
/// The part of segment `a b` inside `[x0, x1] × [y0, y1]` (Liang–Barsky).
fn clip2(
    a: (f64, f64),
    b: (f64, f64),
    r: (f64, f64, f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - r.0),
        (dx, r.2 - a.0),
        (-dy, a.1 - r.1),
        (dy, r.3 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return None;
            }
        }
    }
    Some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}

/// Per-pixel coverage of a polyline of width `w`, within an image of `size` (segments are
/// clipped to the image first, so far-away coordinates cost nothing).
fn coverage(pts: &[BackendCoord], w: u32, size: (u32, u32)) -> PixelMap {
    let r = (w.max(1) as f64) / 2.0;
    let mut cov = PixelMap::default();
    let mut put = |x: i32, y: i32, c: f64| {
        if c > 0.0 {
            let e = cov.entry((x, y)).or_insert(0.0);
            if c > *e {
                *e = c;
            }
        }
    };
    let segs: Vec<(BackendCoord, BackendCoord)> = if pts.len() == 1 {
        vec![(pts[0], pts[0])]
    } else {
        pts.windows(2).map(|s| (s[0], s[1])).collect()
    };
    let m = r + 2.0;
    let rect = (-m, -m, size.0 as f64 + m, size.1 as f64 + m);
    for (a, b) in segs {
        let Some(((ax, ay), (bx, by))) =
            clip2((a.0 as f64, a.1 as f64), (b.0 as f64, b.1 as f64), rect)
        else {
            continue;
        };
        let (dx, dy) = (bx - ax, by - ay);
        let l2 = dx * dx + dy * dy;
        let dist = |px: f64, py: f64| {
            let t = if l2 > 0.0 {
                (((px - ax) * dx + (py - ay) * dy) / l2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (qx, qy) = (ax + t * dx - px, ay + t * dy - py);
            (qx * qx + qy * qy).sqrt()
        };
        let reach = r + 1.0;
        // March along the major axis; on each column (row) only the pixels near the line.
        let x_major = dx.abs() >= dy.abs();
        let (u0, u1, slope, base_u, base_v) = if x_major {
            (
                ax.min(bx),
                ax.max(bx),
                if dx != 0.0 { dy / dx } else { 0.0 },
                ax,
                ay,
            )
        } else {
            (
                ay.min(by),
                ay.max(by),
                if dy != 0.0 { dx / dy } else { 0.0 },
                ay,
                ax,
            )
        };
        let half = reach * (1.0 + slope * slope).sqrt();
        let (ua, ub) = ((u0 - reach).floor() as i32, (u1 + reach).ceil() as i32);
        for u in ua..=ub {
            let uc = (u as f64).clamp(u0, u1);
            let vc = base_v + (uc - base_u) * slope;
            for v in (vc - half).floor() as i32..=(vc + half).ceil() as i32 {
                let (x, y) = if x_major { (u, v) } else { (v, u) };
                let c = (r + 0.5 - dist(x as f64, y as f64)).clamp(0.0, 1.0);
                put(x, y, c);
            }
        }
    }
    cov
}

impl<DB: DrawingBackend> Clean<DB> {
    fn stroke(
        &mut self,
        pts: &[BackendCoord],
        color: BackendColor,
        w: u32,
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        if pts.is_empty() || color.alpha <= 0.0 {
            return Ok(());
        }
        let (iw, ih) = self.inner.get_size();
        for ((x, y), c) in coverage(pts, w, (iw, ih)) {
            if x >= 0 && y >= 0 && (x as u32) < iw && (y as u32) < ih {
                self.inner.draw_pixel(
                    (x, y),
                    BackendColor {
                        alpha: color.alpha * c,
                        rgb: color.rgb,
                    },
                )?;
            }
        }
        Ok(())
    }
}

impl<DB: DrawingBackend> DrawingBackend for Clean<DB> {
    type ErrorType = DB::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.present()
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        if self.raster {
            return self.stroke(&dedup([from, to]), style.color(), style.stroke_width());
        }
        self.inner.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let pts = dedup(path);
        if self.raster {
            return self.stroke(&pts, style.color(), style.stroke_width());
        }
        if pts.len() < 2 {
            return Ok(());
        }
        self.inner.draw_path(pts, style)
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let v = dedup(vert);
        if v.len() < 3 {
            return Ok(());
        }
        self.inner.fill_polygon(v, style)
    }

    fn draw_text<TStyle: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_text(text, style, pos)
    }

    fn estimate_text_size<TStyle: BackendTextStyle>(
        &self,
        text: &str,
        style: &TStyle,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        self.inner.estimate_text_size(text, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.blit_bitmap(pos, size, src)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repeated_points_are_dropped() {
        assert_eq!(
            dedup([(1, 1), (1, 1), (2, 3), (2, 3), (1, 1)]),
            vec![(1, 1), (2, 3), (1, 1)]
        );
    }

    #[test]
    fn far_away_segments_are_clipped() {
        let c = coverage(&[(10, 10), (10, i32::MAX)], 2, (50, 40));
        assert!(c
            .keys()
            .all(|&(x, y)| (6..=14).contains(&x) && (6..=44).contains(&y)));
        assert!(c.contains_key(&(10, 39)));
        assert!(coverage(&[(-500, -500), (-400, -900)], 3, (50, 40)).is_empty());
    }

    #[test]
    fn coverage_is_even_along_a_line() {
        // A 2-px horizontal line: rows 9..=11 around y = 10, full in the middle of the run.
        let c = coverage(&[(0, 10), (20, 10)], 2, (100, 100));
        for x in 2..18 {
            assert_eq!(c.get(&(x, 10)), Some(&1.0));
            let side =
                c.get(&(x, 11)).copied().unwrap_or(0.0) + c.get(&(x, 9)).copied().unwrap_or(0.0);
            assert!((side - 1.0).abs() < 1e-12, "{x}: {side}");
            assert!(!c.contains_key(&(x, 13)));
        }
        // Short segments of a dense curve leave no gaps: every column is covered.
        let pts: Vec<BackendCoord> = (0..40)
            .map(|k| (k, (k as f64 * 0.37).round() as i32))
            .collect();
        let c = coverage(&dedup(pts), 1, (100, 100));
        for x in 0..40 {
            let col: f64 = c
                .iter()
                .filter(|((px, _), _)| *px == x)
                .map(|(_, v)| v)
                .sum();
            assert!(col >= 0.99, "column {x}: {col}");
        }
    }
}

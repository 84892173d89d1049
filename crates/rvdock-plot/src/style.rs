//! Colours, font sizes and small drawing helpers shared by the figures.

use std::ops::Range;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::DrawResult;

pub(crate) const FONT: &str = "sans-serif";

/// Font sizes in pixels for the static figures (drawn at about 1.5× screen size, so that a
/// PNG scaled to a page stays readable).
pub(crate) const TITLE_PX: u32 = 30;
pub(crate) const SUBTITLE_PX: u32 = 18;
pub(crate) const PANEL_TITLE_PX: u32 = 22;
pub(crate) const AXIS_DESC_PX: u32 = 19;
pub(crate) const TICK_PX: u32 = 16;
pub(crate) const LEGEND_PX: u32 = 17;

/// One colour per servicer (tab10); servicer `id` uses `servicer_color(id)`.
const SERVICER: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

pub(crate) fn servicer_color(id: usize) -> RGBColor {
    SERVICER[(id.max(1) - 1) % SERVICER.len()]
}

/// Colours of pairs (i, j) in the separation figure: distinct from the servicer colours.
const PAIR: [RGBColor; 6] = [
    RGBColor(0, 0, 0),
    RGBColor(166, 86, 40),
    RGBColor(117, 112, 179),
    RGBColor(27, 158, 119),
    RGBColor(231, 41, 138),
    RGBColor(102, 166, 30),
];

pub(crate) fn pair_color(k: usize) -> RGBColor {
    PAIR[k % PAIR.len()]
}

/// x, y, z components.
pub(crate) const COMPONENT: [RGBColor; 3] = [
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(31, 119, 180),
];
pub(crate) const COMPONENT_NAME: [&str; 3] = ["x", "y", "z"];

/// Desired (reference) curves: black, short dashes ([`Mark::Dashed`]).
pub(crate) const DESIRED: RGBColor = RGBColor(0, 0, 0);
/// Limits and tolerances: grey, long dashes ([`Mark::LongDash`]).
pub(crate) const LIMIT: RGBColor = RGBColor(120, 120, 120);
/// Dash and gap of limit lines, px.
pub(crate) const LONG_DASH: (u32, u32) = (16, 7);
/// Dash and gap of desired curves, px.
pub(crate) const SHORT_DASH: (u32, u32) = (7, 5);
pub(crate) const KEEP_OUT: RGBColor = RGBColor(214, 39, 40);
pub(crate) const GRID_LIGHT: RGBColor = RGBColor(232, 232, 232);
pub(crate) const GRID_BOLD: RGBColor = RGBColor(200, 200, 200);
pub(crate) const NOTE: RGBColor = RGBColor(90, 90, 90);

pub(crate) fn text(px: u32) -> TextStyle<'static> {
    (FONT, px).into_font().color(&BLACK)
}

/// A range covering the finite values and the extra points, padded by 6 % (never empty).
pub(crate) fn padded_range(values: impl IntoIterator<Item = f64>, extra: &[f64]) -> Range<f64> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in values.into_iter().chain(extra.iter().copied()) {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        return -1.0..1.0;
    }
    let span = hi - lo;
    if span < 1e-12 * (1.0 + lo.abs().max(hi.abs())) {
        let d = if lo.abs() > 1e-9 { 0.1 * lo.abs() } else { 1.0 };
        return (lo - d)..(hi + d);
    }
    (lo - 0.06 * span)..(hi + 0.06 * span)
}

/// A log-axis range covering the positive finite values and the extra points (one decade of
/// room above, floored at `floor`).
pub(crate) fn log_range(
    values: impl IntoIterator<Item = f64>,
    extra: &[f64],
    floor: f64,
) -> Range<f64> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in values.into_iter().chain(extra.iter().copied()) {
        if v.is_finite() && v > 0.0 {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        return floor.max(1e-300)..1.0;
    }
    let lo = (lo.max(floor) / 2.0).max(1e-300);
    let hi = (hi * 3.0).max(lo * 10.0);
    lo..hi
}

/// `(t, y)` split into its runs of finite samples.
pub(crate) fn segments(t: &[f64], y: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for (&tk, &yk) in t.iter().zip(y) {
        if tk.is_finite() && yk.is_finite() {
            cur.push((tk, yk));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// A held value drawn as a staircase (`y_k` on `[t_k, t_{k+1})`).
pub(crate) fn staircase(t: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    let mut pts = Vec::with_capacity(2 * t.len());
    for k in 0..t.len() {
        if !(t[k].is_finite() && y[k].is_finite()) {
            continue;
        }
        if let Some(&(_, yp)) = pts.last() {
            if yp != y[k] {
                pts.push((t[k], yp));
            }
        }
        pts.push((t[k], y[k]));
    }
    pts
}

/// How an entry of a legend strip is drawn.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Mark {
    Line,
    Thin,
    Dashed,
    LongDash,
    Cross,
    /// A sphere as the figures draw it: a faint disc with its outline.
    Disc,
    /// A solid box: a filled square with a dark edge.
    Square,
}

pub(crate) struct LegendEntry {
    pub label: String,
    pub color: RGBColor,
    pub mark: Mark,
}

pub(crate) fn entry(label: impl Into<String>, color: RGBColor, mark: Mark) -> LegendEntry {
    LegendEntry {
        label: label.into(),
        color,
        mark,
    }
}

const SAMPLE_W: i32 = 40;
const GAP_W: i32 = 22;

/// Height a legend strip of `entries` needs in `width` pixels.
pub(crate) fn legend_height<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
) -> u32 {
    let rows = legend_rows(area, entries, area.dim_in_pixel().0 as i32).len() as u32;
    rows.max(1) * (LEGEND_PX + 10) + 6
}

fn legend_rows<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    width: i32,
) -> Vec<Vec<(usize, i32)>> {
    let style = text(LEGEND_PX);
    let mut rows: Vec<Vec<(usize, i32)>> = vec![Vec::new()];
    let mut used = 0;
    for (k, e) in entries.iter().enumerate() {
        let tw = area
            .estimate_text_size(&e.label, &style)
            .map(|(w, _)| w as i32)
            .unwrap_or(8 * e.label.len() as i32);
        let ew = SAMPLE_W + 6 + tw;
        let need = if used == 0 { ew } else { GAP_W + ew };
        if used > 0 && used + need > width - 10 {
            rows.push(Vec::new());
            used = 0;
        }
        used += if used == 0 { ew } else { GAP_W + ew };
        if let Some(r) = rows.last_mut() {
            r.push((k, ew));
        }
    }
    rows
}

/// Draws the entries centred in rows across `area`.
pub(crate) fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
) -> DrawResult {
    let (w, _) = area.dim_in_pixel();
    let style = text(LEGEND_PX);
    let row_h = (LEGEND_PX + 10) as i32;
    for (r, row) in legend_rows(area, entries, w as i32).iter().enumerate() {
        let total: i32 =
            row.iter().map(|(_, ew)| ew).sum::<i32>() + GAP_W * (row.len() as i32 - 1).max(0);
        let mut x = (w as i32 - total) / 2;
        let y = 3 + r as i32 * row_h + row_h / 2;
        for &(k, ew) in row {
            let e = &entries[k];
            let (x0, x1) = (x, x + SAMPLE_W);
            match e.mark {
                Mark::Line => {
                    area.draw(&PathElement::new(
                        vec![(x0, y), (x1, y)],
                        e.color.stroke_width(3),
                    ))?;
                }
                Mark::Thin => {
                    area.draw(&PathElement::new(
                        vec![(x0, y), (x1, y)],
                        e.color.stroke_width(1),
                    ))?;
                }
                Mark::Dashed | Mark::LongDash => {
                    let (d, g) = if e.mark == Mark::Dashed {
                        SHORT_DASH
                    } else {
                        LONG_DASH
                    };
                    area.draw(&plotters::element::DashedPathElement::new(
                        vec![(x0, y), (x1, y)],
                        d,
                        g,
                        e.color.stroke_width(2),
                    ))?;
                }
                Mark::Cross => {
                    area.draw(&Cross::new(
                        (x0 + SAMPLE_W / 2, y),
                        6,
                        e.color.stroke_width(2),
                    ))?;
                }
                Mark::Disc => {
                    let c = (x0 + SAMPLE_W / 2, y);
                    area.draw(&Circle::new(c, 9, e.color.mix(0.15).filled()))?;
                    area.draw(&Circle::new(c, 9, e.color.mix(0.8).stroke_width(1)))?;
                }
                Mark::Square => {
                    let (cx, r) = (x0 + SAMPLE_W / 2, 7);
                    let corners = [(cx - r, y - r), (cx + r, y + r)];
                    area.draw(&Rectangle::new(corners, e.color.filled()))?;
                    area.draw(&Rectangle::new(
                        corners,
                        RGBColor(60, 60, 60).stroke_width(1),
                    ))?;
                }
            }
            area.draw(&Text::new(
                e.label.clone(),
                (x1 + 6, y),
                style.pos(Pos::new(HPos::Left, VPos::Center)),
            ))?;
            x += ew + GAP_W;
        }
    }
    Ok(())
}

/// Draws the figure title (and a smaller subtitle line) and returns the area below them.
pub(crate) fn figure_header<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    subtitle: &str,
) -> Result<DrawingArea<DB, Shift>, super::DrawErr> {
    let (w, _) = root.dim_in_pixel();
    let h = TITLE_PX as i32
        + 16
        + if subtitle.is_empty() {
            0
        } else {
            SUBTITLE_PX as i32 + 6
        };
    let (head, rest) = root.split_vertically(h);
    head.draw(&Text::new(
        title.to_string(),
        (w as i32 / 2, 8),
        text(TITLE_PX).pos(Pos::new(HPos::Center, VPos::Top)),
    ))?;
    if !subtitle.is_empty() {
        head.draw(&Text::new(
            subtitle.to_string(),
            (w as i32 / 2, TITLE_PX as i32 + 14),
            text(SUBTITLE_PX)
                .color(&NOTE)
                .pos(Pos::new(HPos::Center, VPos::Top)),
        ))?;
    }
    Ok(rest)
}

/// A panel: title line, legend strip, and the remaining area for the chart.
pub(crate) fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    entries: &[LegendEntry],
) -> Result<DrawingArea<DB, Shift>, super::DrawErr> {
    let (w, _) = area.dim_in_pixel();
    // 12 px of air above the title separates the panel from the one above.
    let th = if title.is_empty() {
        6
    } else {
        PANEL_TITLE_PX as i32 + 20
    };
    let (head, rest) = area.split_vertically(th);
    if !title.is_empty() {
        head.draw(&Text::new(
            title.to_string(),
            (w as i32 / 2, 12),
            text(PANEL_TITLE_PX).pos(Pos::new(HPos::Center, VPos::Top)),
        ))?;
    }
    if entries.is_empty() {
        return Ok(rest);
    }
    let lh = legend_height(&rest, entries) as i32;
    let (leg, chart) = rest.split_vertically(lh);
    draw_legend(&leg, entries)?;
    Ok(chart)
}

/// Tick labels with as many decimals as the tick step needs. plotters puts at most `n` ticks
/// on a linear axis at the finest step of 1, 2 or 5 × 10^k that gives no more than `n`
/// multiples inside the range; the same step is found here.
pub(crate) fn tick_fmt(range: &Range<f64>, n: usize) -> impl Fn(&f64) -> String {
    let (lo, hi) = (range.start, range.end);
    let span = hi - lo;
    let decimals = if !span.is_finite() || span <= 0.0 {
        2
    } else {
        let mut mag = 10f64.powf(span.log10().floor() - 3.0);
        let mut step = span;
        'search: for _ in 0..8 {
            for m in [1.0, 2.0, 5.0] {
                let s = m * mag;
                let count = (hi / s).floor() - (lo / s).ceil() + 1.0;
                if count <= n as f64 {
                    step = s;
                    break 'search;
                }
            }
            mag *= 10.0;
        }
        (-(step.log10() + 1e-9).floor()).clamp(0.0, 9.0) as usize
    };
    move |v: &f64| {
        let s = format!("{:.*}", decimals, v);
        if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
            s[1..].to_string()
        } else {
            s
        }
    }
}

/// Log-axis tick labels: 1e-3, 0.01, 0.1, 1, 10, 100, 1e3.
pub(crate) fn log_tick(v: &f64) -> String {
    let e = v.log10();
    if (e - e.round()).abs() > 1e-6 {
        return String::new();
    }
    let e = e.round() as i32;
    if (-2..=2).contains(&e) {
        let s = format!("{:.*}", (-e).max(0) as usize, v);
        return s;
    }
    format!("1e{e}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_are_never_empty() {
        let r = padded_range([], &[]);
        assert!(r.end > r.start);
        let r = padded_range([2.0, 2.0], &[]);
        assert!(r.end > r.start && r.contains(&2.0));
        let r = padded_range([f64::NAN, 1.0, 3.0], &[-4.0]);
        assert!(r.start < -4.0 && r.end > 3.0);
        let r = log_range([0.0, -1.0], &[], 1e-6);
        assert!(r.end > r.start && r.start > 0.0);
        let r = log_range([1e-3, 2.0], &[0.05], 1e-9);
        assert!(r.start <= 1e-3 && r.end >= 2.0);
    }

    #[test]
    fn segments_break_at_nans() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let y = [3.0, 3.1, -3.1, -3.0, f64::NAN, 1.0, f64::INFINITY];
        let s = segments(&t, &y);
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].len(), 4);
        assert_eq!(s[1], vec![(5.0, 1.0)]);
    }

    #[test]
    fn staircase_holds_values() {
        let s = staircase(&[0.0, 1.0, 2.0], &[3.0, 3.0, 2.0]);
        assert_eq!(s, vec![(0.0, 3.0), (1.0, 3.0), (2.0, 3.0), (2.0, 2.0)]);
    }

    #[test]
    fn tick_labels() {
        let f = tick_fmt(&(0.0..40.0), 9);
        assert_eq!(f(&10.0), "10");
        let f = tick_fmt(&(-0.5..7.0), 7);
        assert_eq!(f(&6.0), "6");
        let f = tick_fmt(&(-0.1..0.1), 7);
        assert_eq!(f(&0.05), "0.05");
        assert_eq!(f(&-0.0001), "0.00");
        // 7 multiples of 0.5 fit in [-2.8, 0.85]: plotters labels every 0.5.
        let f = tick_fmt(&(-2.8..0.85), 7);
        assert_eq!(f(&-1.5), "-1.5");
        assert_eq!(log_tick(&0.01), "0.01");
        assert_eq!(log_tick(&1e-5), "1e-5");
        assert_eq!(log_tick(&100.0), "100");
        assert_eq!(log_tick(&0.03), "");
    }
}

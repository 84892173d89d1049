//! A histogram as inline SVG, for the campaign page.

use std::fmt::Write as _;

use crate::page::escape;

/// Bin counts of `values` (finite ones) over `bins` equal bins spanning `[lo, hi]`; the last bin
/// is closed.
pub(crate) fn bin_counts(values: &[f64], lo: f64, hi: f64, bins: usize) -> Vec<usize> {
    let mut c = vec![0; bins.max(1)];
    let w = (hi - lo) / c.len() as f64;
    for &v in values.iter().filter(|v| v.is_finite()) {
        let k = if w > 0.0 {
            (((v - lo) / w).floor().max(0.0) as usize).min(c.len() - 1)
        } else {
            0
        };
        c[k] += 1;
    }
    c
}

/// "Nice" tick values (1, 2, 5 × 10^k steps) covering `[lo, hi]` with about `n` ticks.
fn ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let span = (hi - lo).abs().max(1e-12);
    let raw = span / n.max(1) as f64;
    let p = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * p)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * p);
    let mut t = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while t <= hi + 1e-9 * span {
        out.push(if t.abs() < 1e-12 * span { 0.0 } else { t });
        t += step;
    }
    out
}

/// A histogram of `values` with a vertical marker line at `marker` (value, label), or a note
/// when there are no finite values.
pub(crate) fn histogram(
    title: &str,
    x_label: &str,
    values: &[f64],
    marker: Option<(f64, &str)>,
) -> String {
    const W: f64 = 560.0;
    const H: f64 = 260.0;
    const L: f64 = 48.0;
    const R: f64 = 14.0;
    const T: f64 = 26.0;
    const B: f64 = 42.0;
    let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    let mut s = String::new();
    let _ = write!(
        s,
        "<figure class=\"hist\"><svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {W} {H}\" width=\"{W}\" height=\"{H}\" role=\"img\" aria-label=\"{}\">",
        escape(title)
    );
    let _ = write!(
        s,
        "<text x=\"{}\" y=\"16\" class=\"title\" text-anchor=\"middle\">{}</text>",
        W / 2.0,
        escape(title)
    );
    if finite.is_empty() {
        let _ = write!(
            s,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">no run has a value</text></svg></figure>",
            W / 2.0,
            H / 2.0
        );
        return s;
    }
    let mut lo = finite.iter().copied().fold(f64::INFINITY, f64::min);
    let mut hi = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if let Some((m, _)) = marker {
        if m.is_finite() {
            lo = lo.min(m);
            hi = hi.max(m);
        }
    }
    if hi - lo < 1e-12 * lo.abs().max(1.0) {
        lo -= 0.5 * lo.abs().max(1.0) * 0.01;
        hi += 0.5 * hi.abs().max(1.0) * 0.01;
    }
    let bins = ((finite.len() as f64).sqrt().ceil() as usize).clamp(5, 40);
    let counts = bin_counts(&finite, lo, hi, bins);
    let c_max = counts.iter().copied().max().unwrap_or(1).max(1) as f64;
    let x = |v: f64| L + (v - lo) / (hi - lo) * (W - L - R);
    let y = |c: f64| H - B - c / c_max * (H - T - B);
    let bw = (W - L - R) / bins as f64;
    for (k, &c) in counts.iter().enumerate() {
        let x0 = L + k as f64 * bw;
        let b_lo = lo + k as f64 * (hi - lo) / bins as f64;
        let b_hi = b_lo + (hi - lo) / bins as f64;
        let _ = write!(
            s,
            "<rect x=\"{:.2}\" y=\"{:.2}\" width=\"{:.2}\" height=\"{:.2}\" class=\"bar\"><title>{} runs in [{:.4}, {:.4}]</title></rect>",
            x0 + 0.5,
            y(c as f64),
            (bw - 1.0).max(0.5),
            (H - B) - y(c as f64),
            c,
            b_lo,
            b_hi
        );
    }
    // Axes and ticks.
    let _ = write!(
        s,
        "<line x1=\"{L}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" class=\"axis\"/><line x1=\"{L}\" y1=\"{T}\" x2=\"{L}\" y2=\"{}\" class=\"axis\"/>",
        H - B,
        W - R,
        H - B,
        H - B
    );
    for t in ticks(lo, hi, 6) {
        let _ = write!(
            s,
            "<line x1=\"{0:.2}\" y1=\"{1}\" x2=\"{0:.2}\" y2=\"{2}\" class=\"axis\"/><text x=\"{0:.2}\" y=\"{3}\" text-anchor=\"middle\">{4}</text>",
            x(t),
            H - B,
            H - B + 4.0,
            H - B + 16.0,
            trim(t)
        );
    }
    for t in ticks(0.0, c_max, 4) {
        let _ = write!(
            s,
            "<text x=\"{}\" y=\"{:.2}\" text-anchor=\"end\" dominant-baseline=\"middle\">{}</text>",
            L - 6.0,
            y(t),
            trim(t)
        );
    }
    let _ = write!(
        s,
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text><text x=\"12\" y=\"{}\" transform=\"rotate(-90 12 {})\" text-anchor=\"middle\">runs</text>",
        L + (W - L - R) / 2.0,
        H - 8.0,
        escape(x_label),
        T + (H - T - B) / 2.0,
        T + (H - T - B) / 2.0
    );
    if let Some((m, label)) = marker {
        if m.is_finite() {
            let _ = write!(
                s,
                "<line x1=\"{0:.2}\" y1=\"{1}\" x2=\"{0:.2}\" y2=\"{2}\" class=\"marker\"/><text x=\"{3:.2}\" y=\"{4}\" class=\"marker-label\">{5}</text>",
                x(m),
                T,
                H - B,
                x(m) + 4.0,
                T + 10.0,
                escape(label)
            );
        }
    }
    let _ = write!(
        s,
        "</svg><figcaption>{} runs; {} bins of {}</figcaption></figure>",
        finite.len(),
        bins,
        trim((hi - lo) / bins as f64)
    );
    s
}

/// A tick label without float noise.
fn trim(v: f64) -> String {
    let s = format!("{:.6}", v);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_add_up_and_land_in_their_bins() {
        let v = [0.0, 0.1, 0.5, 0.99, 1.0, f64::NAN, 0.25];
        let c = bin_counts(&v, 0.0, 1.0, 4);
        assert_eq!(c.iter().sum::<usize>(), 6);
        // [0, .25) {0, .1}, [.25, .5) {.25}, [.5, .75) {.5}, [.75, 1] {.99, 1}
        assert_eq!(c, vec![2, 1, 1, 2]);
    }

    #[test]
    fn ticks_are_round_and_inside() {
        let t = ticks(0.013, 0.97, 5);
        assert!(t.iter().all(|v| *v >= 0.013 && *v <= 0.97));
        let labels: Vec<String> = t.iter().map(|v| trim(*v)).collect();
        assert_eq!(labels, ["0.2", "0.4", "0.6", "0.8"]);
    }

    #[test]
    fn histogram_has_one_bar_per_bin_and_a_marker() {
        let v: Vec<f64> = (0..100).map(|k| k as f64 / 10.0).collect();
        let s = histogram("t", "x (m)", &v, Some((1.0, "r_CAS")));
        assert_eq!(s.matches("<rect").count(), 10);
        assert!(s.contains("r_CAS"));
        let empty = histogram("t", "x", &[f64::NAN], None);
        assert!(empty.contains("no run has a value"));
    }
}

//! The estimation figure of one servicer (`estimation_s{id}`): the navigation filter's errors
//! against time with its ±3σ envelope, per axis.
//!
//! The error is estimate − truth, both from the same MPC sample (`trajectory.csv`'s `est_*`
//! and truth columns, the target's truth from `target.csv` at the same time), in the frame
//! the filter defines it in: `r̂ − r`, `ṙ̂ − ṙ` in LVLH; the own attitude `log(Rᵀ R̂)` in the
//! body frame (the opposite of the filter's `δθ`, `R = R̂ exp(δθ^×)`, whose σ it shares);
//! `ω̂ − ω` in the body frame; the target's `log(R_dᵀ R̂_d)` and `ω̂_d − ω_d` in the target
//! body frame. The envelope is `±3 sig_*`.
//!
//! The y axes are scaled to the errors and envelopes after the acquisition (the first
//! [`SETTLE_FRACTION`] of the samples with a σ, at least [`SETTLE_MIN_S`]), when the filter's
//! initial covariance is still broad; what lies beyond is drawn on the axis edge, and the
//! figure says so.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use rvdock::sim::NavAxes;

use super::data::{rot_from_phi, RunData, ServicerSeries};
use super::style::{self, entry, Mark};
use super::timeseries::{fmt_num, linear_chart, run_title};
use super::{DrawResult, Figure, PlotContext};

/// The share of the samples with a σ that counts as acquisition.
const SETTLE_FRACTION: f64 = 0.05;
/// The shortest acquisition (s).
const SETTLE_MIN_S: f64 = 1.0;

/// The six quantities: column title, symbol, unit, and the factor from SI to it.
const QUANTITY: [(&str, &str, &str, f64); 6] = [
    ("Relative position (LVLH)", "δr", "mm", 1e3),
    ("Relative velocity (LVLH)", "δṙ", "mm/s", 1e3),
    ("Own attitude (body)", "δθ", "mrad", 1e3),
    ("Own rate (body)", "δω", "mrad/s", 1e3),
    ("Target attitude (target body)", "δθ_d", "mrad", 1e3),
    ("Target rate (target body)", "δω_d", "mrad/s", 1e3),
];

/// Estimate − truth of servicer `s` per quantity and axis, in SI units (NaN where the
/// estimate is empty).
pub(crate) fn errors(run: &RunData, s: &ServicerSeries) -> [[Vec<f64>; 3]; 6] {
    let tg = &run.target;
    let mut out: [[Vec<f64>; 3]; 6] = Default::default();
    for k in 0..s.len() {
        let e = s.est.get(k).copied().flatten();
        let j = tg.index_at(s.t[k]);
        let d: [[f64; 3]; 6] = match e {
            Some(e) => {
                let sub =
                    |a: nalgebra::Vector3<f64>, b: [f64; 3]| [a.x - b[0], a.y - b[1], a.z - b[2]];
                let att = |truth: nalgebra::Rotation3<f64>, est: &nalgebra::Vector3<f64>| {
                    let v =
                        rvdock::math::so3::log(&(truth.inverse() * rvdock::math::so3::exp(est)));
                    [v.x, v.y, v.z]
                };
                [
                    sub(e.position_m, s.r[k]),
                    sub(e.velocity_mps, s.v[k]),
                    att(rot_from_phi(&s.phi[k]), &e.attitude_rad),
                    sub(e.angular_velocity_radps, s.w[k]),
                    att(tg.q[j].to_rotation_matrix(), &e.target_attitude_rad),
                    sub(e.target_angular_velocity_radps, tg.w[j]),
                ]
            }
            None => [[f64::NAN; 3]; 6],
        };
        for (q, dq) in d.iter().enumerate() {
            for (i, v) in dq.iter().enumerate() {
                out[q][i].push(*v);
            }
        }
    }
    out
}

/// The 3σ of servicer `s` per quantity and axis, in SI units (NaN where empty).
pub(crate) fn three_sigma(s: &ServicerSeries) -> [[Vec<f64>; 3]; 6] {
    let mut out: [[Vec<f64>; 3]; 6] = Default::default();
    for sig in &s.sig {
        let a = sig.as_ref().map(NavAxes::as_array);
        for (q, out_q) in out.iter_mut().enumerate() {
            for (i, v) in out_q.iter_mut().enumerate() {
                v.push(a.map_or(f64::NAN, |a| 3.0 * a[q][i]));
            }
        }
    }
    out
}

/// The estimation errors of one servicer with their ±3σ envelopes.
pub(crate) struct Estimation {
    title: String,
    id: usize,
    t: Vec<f64>,
    /// [quantity][axis], in the display unit.
    err: [[Vec<f64>; 3]; 6],
    sig3: [[Vec<f64>; 3]; 6],
    /// Samples before this time are the acquisition (s).
    settled_s: f64,
}

impl Estimation {
    pub(crate) fn new(run: &RunData, s: &ServicerSeries, ctx: &PlotContext) -> Self {
        let scale = |mut v: [[Vec<f64>; 3]; 6]| {
            for (q, vq) in v.iter_mut().enumerate() {
                for axis in vq.iter_mut() {
                    axis.iter_mut().for_each(|x| *x *= QUANTITY[q].3);
                }
            }
            v
        };
        let with_sigma: Vec<f64> =
            s.t.iter()
                .zip(&s.sig)
                .filter(|(_, g)| g.is_some())
                .map(|(&t, _)| t)
                .collect();
        let settled_s = match (with_sigma.first(), with_sigma.last()) {
            (Some(&a), Some(&b)) => a + (SETTLE_FRACTION * (b - a)).max(SETTLE_MIN_S),
            _ => f64::NEG_INFINITY,
        };
        Self {
            title: run_title(
                ctx,
                &format!(
                    "Servicer {}: navigation errors (estimate − truth) and ±3σ",
                    s.id
                ),
            ),
            id: s.id,
            t: s.t.clone(),
            err: scale(errors(run, s)),
            sig3: scale(three_sigma(s)),
            settled_s,
        }
    }

    /// The half height of panel `(q, axis)`: the largest |error| and 3σ after the
    /// acquisition (all samples if none is later), padded by 10 %.
    fn half_height(&self, q: usize, axis: usize) -> f64 {
        let late = |k: &usize| self.t[*k] >= self.settled_s;
        let m = |keep: &dyn Fn(&usize) -> bool| {
            (0..self.t.len())
                .filter(|k| keep(k))
                .flat_map(|k| [self.err[q][axis][k].abs(), self.sig3[q][axis][k]])
                .filter(|v| v.is_finite())
                .fold(0.0, f64::max)
        };
        let h = match m(&late) {
            h if h > 0.0 => h,
            _ => m(&|_| true),
        };
        if h > 0.0 {
            1.1 * h
        } else {
            1.0
        }
    }
}

/// The share of the samples whose error lies within ±3σ (both finite), and their count.
fn inside(err: &[f64], sig3: &[f64]) -> (f64, usize) {
    let both: Vec<(f64, f64)> = err
        .iter()
        .zip(sig3)
        .filter(|(e, s)| e.is_finite() && s.is_finite())
        .map(|(&e, &s)| (e, s))
        .collect();
    let n = both.iter().filter(|(e, s)| e.abs() <= *s).count();
    (n as f64 / both.len().max(1) as f64, both.len())
}

impl Figure for Estimation {
    fn size(&self) -> (u32, u32) {
        (2700, 1200)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let body = style::figure_header(root, &self.title, "")?;
        let color = style::servicer_color(self.id);
        let legend = vec![
            entry("estimate − truth", color, Mark::Line),
            entry(
                "±3σ of the filter's covariance",
                style::LIMIT,
                Mark::LongDash,
            ),
        ];
        let lh = style::legend_height(&body, &legend) as i32;
        let (leg, rest) = body.split_vertically(lh);
        style::draw_legend(&leg, &legend)?;
        let (rest, foot) = rest.split_vertically(rest.dim_in_pixel().1 as i32 - 26);
        let mut note = String::from(
            "attitude errors: log(Rᵀ R̂), in the body frame (the target's in its body frame); \
             the share of samples inside ±3σ in each panel's corner",
        );
        if self.settled_s.is_finite() {
            note.push_str(&format!(
                "; y axes fit the values after t = {} s (the acquisition), earlier ones beyond are drawn on the edge",
                fmt_num(self.settled_s)
            ));
        }
        foot.draw(&Text::new(
            note,
            (foot.dim_in_pixel().0 as i32 / 2, 2),
            style::text(style::SUBTITLE_PX - 2)
                .color(&style::NOTE)
                .pos(Pos::new(HPos::Center, VPos::Top)),
        ))?;
        let x = match (self.t.first(), self.t.last()) {
            (Some(&a), Some(&b)) if b > a => a..b,
            (Some(&a), _) => a..a + 1.0,
            _ => 0.0..1.0,
        };
        let panels = rest.split_evenly((3, 6));
        for (k, area) in panels.iter().enumerate() {
            let (axis, q) = (k / 6, k % 6);
            let (qname, sym, unit, _) = QUANTITY[q];
            let title = if axis == 0 { qname } else { "" };
            let area = style::panel(area, title, &[])?;
            let h = self.half_height(q, axis);
            let y_desc = format!("{sym}_{} ({unit})", style::COMPONENT_NAME[axis]);
            let x_desc = if axis == 2 { "time t (s)" } else { "" };
            let mut chart = linear_chart(&area, x.clone(), -h..h, x_desc, &y_desc)?;
            let clamp = |v: &Vec<f64>, sign: f64| -> Vec<f64> {
                v.iter().map(|&y| (sign * y).clamp(-h, h)).collect()
            };
            for sign in [1.0, -1.0] {
                for seg in style::segments(&self.t, &clamp(&self.sig3[q][axis], sign)) {
                    if seg.len() >= 2 {
                        chart.draw_series(DashedLineSeries::new(
                            seg,
                            style::LONG_DASH.0,
                            style::LONG_DASH.1,
                            style::LIMIT.stroke_width(2),
                        ))?;
                    }
                }
            }
            for seg in style::segments(&self.t, &clamp(&self.err[q][axis], 1.0)) {
                if seg.len() >= 2 {
                    chart.draw_series(LineSeries::new(seg, color.stroke_width(2)))?;
                }
            }
            let (share, n) = inside(&self.err[q][axis], &self.sig3[q][axis]);
            if n > 0 {
                let span = x.end - x.start;
                chart.draw_series(std::iter::once(Text::new(
                    format!("{:.1} % inside", 100.0 * share),
                    (x.start + 0.02 * span, 0.96 * h),
                    style::text(style::TICK_PX).color(&style::NOTE),
                )))?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{UnitQuaternion, Vector3};

    use super::*;
    use crate::data::TargetSeries;

    /// A servicer whose estimate is the truth moved by known errors: position and rate by
    /// vectors, the own attitude by a body-frame rotation `δ` (`R̂ = R exp(δ^×)`), the target's
    /// by `δ_d`. The figure's errors are those, and its envelope 3σ.
    #[test]
    fn the_errors_are_estimate_minus_truth_in_the_filter_frames() {
        let so3 = |v: Vector3<f64>| rvdock::math::so3::exp(&v);
        let log = |r: &nalgebra::Rotation3<f64>| rvdock::math::so3::log(r);
        let (dr, dw) = (
            Vector3::new(1e-3, -2e-3, 5e-4),
            Vector3::new(1e-5, 0.0, -3e-5),
        );
        let (d_att, d_tatt) = (
            Vector3::new(2e-4, -1e-4, 3e-4),
            Vector3::new(-5e-4, 1e-4, 0.0),
        );
        let n = 5;
        let mut s = ServicerSeries {
            id: 1,
            ..Default::default()
        };
        let mut tg = TargetSeries::default();
        for k in 0..n {
            let t = 0.1 * k as f64;
            let phi = Vector3::new(2.0 + t, -1.0, 0.5 * t);
            let r_d = so3(Vector3::new(0.3 * t, 2.9, -0.2));
            let (r, v, w, w_d) = (
                [1.0 + t, 2.0, 3.0],
                [0.1, -0.2, t],
                [0.01, 0.02 * t, 0.0],
                [0.4, 0.3, 0.2],
            );
            s.t.push(t);
            s.r.push(r);
            s.v.push(v);
            s.phi.push([phi.x, phi.y, phi.z]);
            s.w.push(w);
            s.est.push(Some(NavAxes {
                position_m: Vector3::from(r) + dr,
                velocity_mps: Vector3::from(v),
                attitude_rad: log(&(so3(phi) * so3(d_att))),
                angular_velocity_radps: Vector3::from(w) + dw,
                target_attitude_rad: log(&(r_d * so3(d_tatt))),
                target_angular_velocity_radps: Vector3::from(w_d),
                accel_bias_mps2: Vector3::zeros(),
                angular_accel_bias_radps2: Vector3::zeros(),
            }));
            let sig = Vector3::new(1.0, 2.0, 3.0) * (k + 1) as f64;
            s.sig.push(Some(NavAxes {
                position_m: sig,
                velocity_mps: sig,
                attitude_rad: sig,
                angular_velocity_radps: sig,
                target_attitude_rad: sig,
                target_angular_velocity_radps: sig,
                accel_bias_mps2: sig,
                angular_accel_bias_radps2: sig,
            }));
            tg.t.push(t);
            tg.q.push(UnitQuaternion::from_rotation_matrix(&r_d));
            tg.w.push(w_d);
        }
        let run = RunData {
            servicers: vec![s.clone()],
            target: tg,
        };
        let e = errors(&run, &s);
        let want = [dr, Vector3::zeros(), d_att, dw, d_tatt, Vector3::zeros()];
        for (q, wq) in want.iter().enumerate() {
            for i in 0..3 {
                for k in 0..n {
                    assert!(
                        (e[q][i][k] - wq[i]).abs() < 1e-9,
                        "q {q} axis {i}: {}",
                        e[q][i][k]
                    );
                }
            }
        }
        let s3 = three_sigma(&s);
        assert_eq!(s3[2][1][4], 3.0 * 2.0 * 5.0);
        assert_eq!(
            inside(&[0.5, -2.0, f64::NAN, 1.0], &[1.0, 1.0, 1.0, 1.0]),
            (2.0 / 3.0, 3)
        );
        assert!(s.has_filter());
        // The figure draws (PNG raster) without error.
        let fig = Estimation::new(&run, &s, &crate::tests::paper_context());
        crate::register_fonts().unwrap();
        crate::rasterize(&fig).unwrap();
    }
}

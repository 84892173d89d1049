//! Approach guidance: which point of the tumbling target the servicer tracks on its way in.
//!
//! The paper's servicer tracks its port (or, with an approach corridor, the corridor waypoint
//! above it) as it is *now*. A point of a tumbling target moves at `ω × p`; on a port near the
//! tumble's equator that is close to the velocity limit at the corridor's mouth and above it
//! farther out, so a servicer that chases the port arrives behind it, keeps falling behind
//! while it descends, and ends up beside its port, over its neighbours' ports, where it must
//! pass them to catch up.
//!
//! With `approach_aim = "intercept"` the servicer tracks instead the point of the target body
//! that is now where its aim point will be when the servicer can reach it: the earliest
//! `τ ≥ 0` with
//!
//! ```text
//!   ‖ exp([ω_r]ₓ τ) w − ρ ‖ = v_max τ,        ω_r = ω_d − R_OTᵀ ω_O,   ρ = R_OTᵀ r,
//! ```
//!
//! (target body frame: `w` the aim point, `ρ` the servicer, `ω_r` the tumble relative to LVLH,
//! held constant over `τ`), and the point tracked is `w' = exp([ω_r]ₓ τ) w`. The servicer flies
//! to where its port is going, arrives ahead of it or on it, and any shortfall in the velocity
//! it can hold lets the port come to it instead of run away. As the servicer closes, `τ → 0` and
//! `w' → w`: the docking point itself is unchanged. The lead point is what the servicer
//! broadcasts as its aim, so that its neighbours predict it toward where it is flying.
//!
//! With `f(τ) = ‖w'(τ) − ρ‖ − v τ` and `s = |ω_r| ‖w‖` the aim's speed, `f(0) ≥ 0` and
//! `f' ∈ [−s − v, s − v]`. When the servicer is faster than its aim (`v > s`, the case of
//! interest: the corridor's mouth moves slower than the velocity limit) `f` is strictly
//! decreasing, its one root lies in `[0, f(0)/(v − s)]` and regula falsi (Illinois) finds it.
//! Otherwise safe steps `τ_{k+1} = τ_k + f(τ_k)/(s + v)` approach the earliest root from below
//! (no root lies within `f/(s + v)` of a point where `f > 0`), and the last one is kept: a lower
//! bound on the earliest intercept.

use nalgebra::Vector3;

use crate::math::so3;

/// Which point the servicer tracks on its approach (`[controller] approach_aim`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ApproachAim {
    /// Its aim point as it is now (the paper's).
    #[default]
    Port,
    /// The point where its aim point will be when it can reach it at `v_max`.
    Intercept,
}

impl ApproachAim {
    /// The paper's aim.
    pub fn is_port(&self) -> bool {
        *self == Self::Port
    }
}

/// The earliest intercept of a point of a body tumbling at a constant rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intercept {
    /// `τ` (s): when the pursuer at `v` meets the point.
    pub time_s: f64,
    /// `w' = exp([ω_r]ₓ τ) w` (m, body frame): the body point that is now where the aim point
    /// will be at `τ`.
    pub lead_point_m: Vector3<f64>,
}

/// Iterations of either search.
const MAX_STEPS: usize = 64;
/// The residual `|f(τ)|` (m) at which `τ` is the intercept.
const TOL_M: f64 = 1e-9;

/// The earliest `τ ≥ 0` at which a pursuer at `rho_m` moving at `speed_mps` can meet the point
/// `aim_m` of a body turning at `rate_radps` (all in the body frame), and the body point
/// `exp([ω]ₓ τ) w` that is now where the aim will be then. With `speed_mps ≤ 0` or non-finite
/// inputs, the aim itself (`τ = 0`).
pub fn intercept(
    aim_m: &Vector3<f64>,
    rho_m: &Vector3<f64>,
    rate_radps: &Vector3<f64>,
    speed_mps: f64,
) -> Intercept {
    let v = speed_mps;
    let s = rate_radps.norm() * aim_m.norm();
    let finite = s.is_finite() && rho_m.iter().all(|x| x.is_finite());
    if !(v > 0.0 && v.is_finite() && finite) {
        return Intercept {
            time_s: 0.0,
            lead_point_m: *aim_m,
        };
    }
    let at = |t: f64| so3::exp(&(rate_radps * t)) * aim_m;
    let f = |t: f64| (at(t) - rho_m).norm() - v * t;
    let f0 = f(0.0);
    let time_s = if f0 <= TOL_M {
        0.0
    } else if v > s {
        // One root, bracketed by [0, f(0)/(v − s)]: regula falsi with the Illinois step.
        let (mut lo, mut f_lo) = (0.0, f0);
        let mut hi = f0 / (v - s);
        let mut f_hi = f(hi).min(0.0);
        let mut t = hi;
        let mut kept = 0i8;
        for _ in 0..MAX_STEPS {
            t = if f_lo > f_hi {
                (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
            } else {
                hi
            };
            let ft = f(t);
            if ft.abs() <= TOL_M || hi - lo <= f64::EPSILON * hi {
                break;
            }
            if ft > 0.0 {
                (lo, f_lo) = (t, ft);
                if kept == 1 {
                    f_hi *= 0.5;
                }
                kept = 1;
            } else {
                (hi, f_hi) = (t, ft);
                if kept == -1 {
                    f_lo *= 0.5;
                }
                kept = -1;
            }
        }
        t
    } else {
        // The aim outruns the pursuer: safe steps, a lower bound on the earliest root.
        let mut t = 0.0;
        let mut ft = f0;
        for _ in 0..MAX_STEPS {
            if ft <= TOL_M {
                break;
            }
            t += ft / (s + v);
            ft = f(t);
        }
        t
    };
    Intercept {
        time_s,
        lead_point_m: at(time_s),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn vec3() -> impl Strategy<Value = Vector3<f64>> {
        (-5.0..5.0f64, -5.0..5.0f64, -5.0..5.0f64).prop_map(|(x, y, z)| Vector3::new(x, y, z))
    }

    #[test]
    fn a_still_body_is_met_at_the_aim_after_the_straight_line_time() {
        let w = Vector3::new(0.0, 1.0, 0.0);
        let rho = Vector3::new(3.0, 5.0, 0.0);
        let i = intercept(&w, &rho, &Vector3::zeros(), 0.5);
        assert!(
            (i.time_s - (w - rho).norm() / 0.5).abs() < 1e-9,
            "{}",
            i.time_s
        );
        assert!((i.lead_point_m - w).norm() < 1e-15);
    }

    /// On the tumble axis every point of the aim's circle is at the same distance
    /// `√(h² + R²)`, so `τ = √(h² + R²)/v` and the lead point is the aim turned by `|ω| τ`.
    #[test]
    fn from_the_tumble_axis_the_time_is_the_slant_range_over_the_speed() {
        let omega = Vector3::new(0.0, 0.0, 0.6);
        let w = Vector3::new(1.6, 0.0, 0.0);
        let rho = Vector3::new(0.0, 0.0, 4.0);
        let v = 0.8;
        let i = intercept(&w, &rho, &omega, v);
        let tau = (4.0f64.powi(2) + 1.6f64.powi(2)).sqrt() / v;
        assert!((i.time_s - tau).abs() < 1e-9, "{} vs {tau}", i.time_s);
        let th = 0.6 * tau;
        let expect = Vector3::new(1.6 * th.cos(), 1.6 * th.sin(), 0.0);
        assert!((i.lead_point_m - expect).norm() < 1e-8);
    }

    /// `f(t) = ‖w'(t) − ρ‖ − v t`, and no `t` on a fine grid of `[0, τ)` where it is negative.
    fn reachable_before(
        w: &Vector3<f64>,
        rho: &Vector3<f64>,
        omega: &Vector3<f64>,
        v: f64,
        tau: f64,
    ) -> Option<f64> {
        let f = |t: f64| (so3::exp(&(omega * t)) * w - rho).norm() - v * t;
        (0..2000)
            .map(|k| tau * k as f64 / 2000.0)
            .find(|&t| f(t) < -1e-9)
    }

    proptest! {
        /// Faster than its aim, the time found is the intercept (`‖w'(τ) − ρ‖ = v τ`) and
        /// the earliest: the pursuer cannot reach the moving point at any earlier instant of a
        /// fine grid.
        #[test]
        fn faster_than_the_aim_the_time_is_the_earliest_intercept(
            w in vec3(), rho in vec3(), omega in vec3(), frac in 0.0..0.98f64,
        ) {
            let omega = omega * 0.2;
            let v = (omega.norm() * w.norm()).max(0.05) / frac.max(0.05);
            let i = intercept(&w, &rho, &omega, v);
            let f = |t: f64| (so3::exp(&(omega * t)) * w - rho).norm() - v * t;
            prop_assert!((i.lead_point_m - so3::exp(&(omega * i.time_s)) * w).norm() < 1e-9);
            prop_assert!(f(i.time_s).abs() < 1e-8, "residual {}", f(i.time_s));
            prop_assert_eq!(reachable_before(&w, &rho, &omega, v, i.time_s), None);
        }

        /// Slower than its aim, the time found is still no later than the earliest intercept.
        #[test]
        fn slower_than_the_aim_the_time_is_a_lower_bound(
            w in vec3(), rho in vec3(), omega in vec3(), frac in 0.1..1.0f64,
        ) {
            let omega = omega * 0.2;
            let v = omega.norm() * w.norm() * frac;
            prop_assume!(v > 1e-3);
            let i = intercept(&w, &rho, &omega, v);
            prop_assert_eq!(reachable_before(&w, &rho, &omega, v, i.time_s), None);
        }
    }
}

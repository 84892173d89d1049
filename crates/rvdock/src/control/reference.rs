//! The docking reference and its prediction along the horizon.
//!
//! For a port `p` fixed in the target body frame `T` (docs/design.md, § Docking reference):
//!
//! ```text
//!   r_d = R_OT p,                  R_OT = R_OI R_d
//!   w   = R_OT ω_d − ω_O           (target rate relative to LVLH, LVLH coordinates)
//!   ṙ_d = w × r_d
//!   ẇ   = R_OT ω̇_d − ω_O × (R_OT ω_d) − ω̇_O
//!   r̈_d = ẇ × r_d + w × ṙ_d
//! ```
//!
//! where `ω_O = θ̇ ẑ_O` (plus a small radial part under J2) is the LVLH frame's rate. Derivatives
//! are taken in the rotating LVLH frame, as `ṙ` in the CW equations.
//!
//! Along the horizon the controller predicts, from the current measurement only: the target
//! rate with `ω̇_d` held, `ω_d(t_k) = ω_d + ω̇_d t_k`, and the attitude by one midpoint exponential
//! step per sample (exact for a constant rate); the LVLH frame by `R_OI(t_k) = exp(−(ω_O t_k +
//! ½ ω̇_O t_k²)^×) R_OI`, which is exact for rotation about a fixed axis.

use nalgebra::{Rotation3, Vector3};

use crate::math::{so3, LvlhFrame};

/// The target and LVLH frame as a servicer sees them at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetView {
    /// `R_d`: target body → ECI.
    pub attitude: Rotation3<f64>,
    /// `ω_d` (rad/s, target body).
    pub angular_velocity_radps: Vector3<f64>,
    /// `ω̇_d` (rad/s², target body).
    pub angular_acceleration_radps2: Vector3<f64>,
    /// The LVLH frame: `R_OI`, `ω_O`, `ω̇_O`.
    pub lvlh: LvlhFrame,
}

/// The docking reference of one port at one instant, in LVLH.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DockingReference {
    /// `r_d` (m).
    pub position_m: Vector3<f64>,
    /// `ṙ_d` (m/s).
    pub velocity_mps: Vector3<f64>,
    /// `r̈_d` (m/s²).
    pub acceleration_mps2: Vector3<f64>,
}

impl TargetView {
    /// `R_OT = R_OI R_d`: target body → LVLH.
    pub fn r_ot(&self) -> Rotation3<f64> {
        self.lvlh.r_oi * self.attitude
    }

    /// The reference of port `p` (target body, m).
    pub fn docking_reference(&self, port_m: &Vector3<f64>) -> DockingReference {
        let r_ot = self.r_ot();
        let w_o = &self.lvlh.omega_radps;
        let wd_o = r_ot * self.angular_velocity_radps;
        let w = wd_o - w_o;
        let w_dot =
            r_ot * self.angular_acceleration_radps2 - w_o.cross(&wd_o) - self.lvlh.omega_dot_radps2;
        let r = r_ot * port_m;
        let v = w.cross(&r);
        let a = w_dot.cross(&r) + w.cross(&v);
        DockingReference {
            position_m: r,
            velocity_mps: v,
            acceleration_mps2: a,
        }
    }

    /// The view predicted `dt_s` later from this one, assuming `ω̇_d` and `ω̇_O` constant.
    pub fn predict(&self, dt_s: f64) -> TargetView {
        let w0 = self.angular_velocity_radps;
        let w1 = w0 + self.angular_acceleration_radps2 * dt_s;
        let attitude = self.attitude * so3::exp(&(0.5 * (w0 + w1) * dt_s));
        let th = self.lvlh.omega_radps * dt_s + 0.5 * self.lvlh.omega_dot_radps2 * dt_s * dt_s;
        let r_oi = so3::exp(&(-th)) * self.lvlh.r_oi;
        TargetView {
            attitude,
            angular_velocity_radps: w1,
            angular_acceleration_radps2: self.angular_acceleration_radps2,
            lvlh: LvlhFrame {
                r_oi,
                omega_radps: self.lvlh.omega_radps + self.lvlh.omega_dot_radps2 * dt_s,
                omega_dot_radps2: self.lvlh.omega_dot_radps2,
            },
        }
    }
}

//! `target.csv`: one row per MPC step.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::columns::{fixed12, fixed6, fixed6_opt, fixed9_opt, sci9};
use super::Row;
use crate::sim::TargetSample;

/// One row of `target.csv`: the target's attitude `R_d` (body → ECI) and rate at MPC step
/// `t_s`, `R_OI` (ECI → LVLH), and the target's ECI state `(r_T, v_T)` (the LVLH origin,
/// from which a servicer's ECI state is `r_T + R_OIᵀ r`). Quaternions are scalar first. The
/// field names are the columns.
///
/// The ECI columns are written by every run; a file from before they existed lacks them and
/// reads them as `None` ([`Row::OPTIONAL_COLUMNS`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TargetRow {
    /// Time (s).
    #[serde(serialize_with = "fixed6")]
    pub t_s: f64,
    /// Rotation vector of `R_d`, x (rad).
    #[serde(serialize_with = "sci9")]
    pub phi_x_rad: f64,
    /// Rotation vector of `R_d`, y (rad).
    #[serde(serialize_with = "sci9")]
    pub phi_y_rad: f64,
    /// Rotation vector of `R_d`, z (rad).
    #[serde(serialize_with = "sci9")]
    pub phi_z_rad: f64,
    /// `R_d` as a unit quaternion: scalar part.
    #[serde(serialize_with = "fixed12")]
    pub qw: f64,
    /// `R_d`: vector part, x.
    #[serde(serialize_with = "fixed12")]
    pub qx: f64,
    /// `R_d`: vector part, y.
    #[serde(serialize_with = "fixed12")]
    pub qy: f64,
    /// `R_d`: vector part, z.
    #[serde(serialize_with = "fixed12")]
    pub qz: f64,
    /// `ω_d`, body x (rad/s).
    #[serde(serialize_with = "sci9")]
    pub wx_radps: f64,
    /// `ω_d`, body y (rad/s).
    #[serde(serialize_with = "sci9")]
    pub wy_radps: f64,
    /// `ω_d`, body z (rad/s).
    #[serde(serialize_with = "sci9")]
    pub wz_radps: f64,
    /// `R_OI` as a unit quaternion: scalar part.
    #[serde(serialize_with = "fixed12")]
    pub r_oi_qw: f64,
    /// `R_OI`: vector part, x.
    #[serde(serialize_with = "fixed12")]
    pub r_oi_qx: f64,
    /// `R_OI`: vector part, y.
    #[serde(serialize_with = "fixed12")]
    pub r_oi_qy: f64,
    /// `R_OI`: vector part, z.
    #[serde(serialize_with = "fixed12")]
    pub r_oi_qz: f64,
    /// `r_T`, ECI x (m).
    #[serde(default, serialize_with = "fixed6_opt")]
    pub eci_x_m: Option<f64>,
    /// `r_T`, ECI y (m).
    #[serde(default, serialize_with = "fixed6_opt")]
    pub eci_y_m: Option<f64>,
    /// `r_T`, ECI z (m).
    #[serde(default, serialize_with = "fixed6_opt")]
    pub eci_z_m: Option<f64>,
    /// `v_T`, ECI x (m/s).
    #[serde(default, serialize_with = "fixed9_opt")]
    pub eci_vx_mps: Option<f64>,
    /// `v_T`, ECI y (m/s).
    #[serde(default, serialize_with = "fixed9_opt")]
    pub eci_vy_mps: Option<f64>,
    /// `v_T`, ECI z (m/s).
    #[serde(default, serialize_with = "fixed9_opt")]
    pub eci_vz_mps: Option<f64>,
}

impl Row for TargetRow {
    const OPTIONAL_COLUMNS: &'static [&'static str] = &[
        "eci_x_m",
        "eci_y_m",
        "eci_z_m",
        "eci_vx_mps",
        "eci_vy_mps",
        "eci_vz_mps",
    ];
}

impl From<&TargetSample> for TargetRow {
    fn from(s: &TargetSample) -> Self {
        let [phi_x_rad, phi_y_rad, phi_z_rad] = s.rotation_vector_rad.into();
        let [wx_radps, wy_radps, wz_radps] = s.angular_velocity_radps.into();
        let q = s.quaternion.quaternion();
        let o = s.r_oi.quaternion();
        let [eci_x_m, eci_y_m, eci_z_m] = s.position_eci_m.map(Some).into();
        let [eci_vx_mps, eci_vy_mps, eci_vz_mps] = s.velocity_eci_mps.map(Some).into();
        Self {
            t_s: s.t_s,
            phi_x_rad,
            phi_y_rad,
            phi_z_rad,
            qw: q.w,
            qx: q.i,
            qy: q.j,
            qz: q.k,
            wx_radps,
            wy_radps,
            wz_radps,
            r_oi_qw: o.w,
            r_oi_qx: o.i,
            r_oi_qy: o.j,
            r_oi_qz: o.k,
            eci_x_m,
            eci_y_m,
            eci_z_m,
            eci_vx_mps,
            eci_vy_mps,
            eci_vz_mps,
        }
    }
}

impl TargetRow {
    /// Rotation vector of `R_d` (rad).
    pub fn rotation_vector_rad(&self) -> Vector3<f64> {
        Vector3::new(self.phi_x_rad, self.phi_y_rad, self.phi_z_rad)
    }

    /// `R_d` (body → ECI), normalized; `None` when the four components are not a finite,
    /// non-zero quaternion.
    pub fn quaternion(&self) -> Option<UnitQuaternion<f64>> {
        unit(Quaternion::new(self.qw, self.qx, self.qy, self.qz))
    }

    /// `ω_d` (rad/s, body).
    pub fn angular_velocity_radps(&self) -> Vector3<f64> {
        Vector3::new(self.wx_radps, self.wy_radps, self.wz_radps)
    }

    /// `R_OI` (ECI → LVLH), normalized; `None` as for [`quaternion`](Self::quaternion).
    pub fn r_oi(&self) -> Option<UnitQuaternion<f64>> {
        unit(Quaternion::new(
            self.r_oi_qw,
            self.r_oi_qx,
            self.r_oi_qy,
            self.r_oi_qz,
        ))
    }

    /// `(r_T, v_T)`, ECI (m, m/s); `None` when a column is absent or a value is not finite.
    pub fn eci_state(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        let c = [
            self.eci_x_m?,
            self.eci_y_m?,
            self.eci_z_m?,
            self.eci_vx_mps?,
            self.eci_vy_mps?,
            self.eci_vz_mps?,
        ];
        c.iter().all(|x| x.is_finite()).then(|| {
            (
                Vector3::new(c[0], c[1], c[2]),
                Vector3::new(c[3], c[4], c[5]),
            )
        })
    }
}

fn unit(q: Quaternion<f64>) -> Option<UnitQuaternion<f64>> {
    let n = q.norm();
    (n.is_finite() && n > 1e-12).then(|| UnitQuaternion::from_quaternion(q))
}

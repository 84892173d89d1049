//! `trajectory.csv`: one row per servicer and MPC step.

use std::borrow::Cow;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::columns::{fixed2, fixed3, fixed6, sci3, sci9};
use super::Row;
use crate::sim::ServicerSample;

/// One row of `trajectory.csv`: servicer `id` at MPC step `t_s`. The field names are the
/// columns. Frames: LVLH for positions and velocities, the servicer body for rates, forces and
/// torques; the rotation vector is that of body → ECI.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryRow {
    /// Time (s).
    #[serde(serialize_with = "fixed6")]
    pub t_s: f64,
    /// 1-based servicer id.
    pub id: usize,
    /// `r`, LVLH x (m).
    #[serde(serialize_with = "sci9")]
    pub x_m: f64,
    /// `r`, LVLH y (m).
    #[serde(serialize_with = "sci9")]
    pub y_m: f64,
    /// `r`, LVLH z (m).
    #[serde(serialize_with = "sci9")]
    pub z_m: f64,
    /// `ṙ`, LVLH x (m/s).
    #[serde(serialize_with = "sci9")]
    pub vx_mps: f64,
    /// `ṙ`, LVLH y (m/s).
    #[serde(serialize_with = "sci9")]
    pub vy_mps: f64,
    /// `ṙ`, LVLH z (m/s).
    #[serde(serialize_with = "sci9")]
    pub vz_mps: f64,
    /// Rotation vector of body → ECI, x (rad).
    #[serde(serialize_with = "sci9")]
    pub phi_x_rad: f64,
    /// Rotation vector of body → ECI, y (rad).
    #[serde(serialize_with = "sci9")]
    pub phi_y_rad: f64,
    /// Rotation vector of body → ECI, z (rad).
    #[serde(serialize_with = "sci9")]
    pub phi_z_rad: f64,
    /// `ω`, body x (rad/s).
    #[serde(serialize_with = "sci9")]
    pub wx_radps: f64,
    /// `ω`, body y (rad/s).
    #[serde(serialize_with = "sci9")]
    pub wy_radps: f64,
    /// `ω`, body z (rad/s).
    #[serde(serialize_with = "sci9")]
    pub wz_radps: f64,
    /// Commanded body force, x (N).
    #[serde(serialize_with = "sci9")]
    pub fx_cmd_n: f64,
    /// Commanded body force, y (N).
    #[serde(serialize_with = "sci9")]
    pub fy_cmd_n: f64,
    /// Commanded body force, z (N).
    #[serde(serialize_with = "sci9")]
    pub fz_cmd_n: f64,
    /// Applied (saturated) body force, x (N).
    #[serde(serialize_with = "sci9")]
    pub fx_n: f64,
    /// Applied body force, y (N).
    #[serde(serialize_with = "sci9")]
    pub fy_n: f64,
    /// Applied body force, z (N).
    #[serde(serialize_with = "sci9")]
    pub fz_n: f64,
    /// Commanded body torque, x (N m).
    #[serde(serialize_with = "sci9")]
    pub tx_cmd_nm: f64,
    /// Commanded body torque, y (N m).
    #[serde(serialize_with = "sci9")]
    pub ty_cmd_nm: f64,
    /// Commanded body torque, z (N m).
    #[serde(serialize_with = "sci9")]
    pub tz_cmd_nm: f64,
    /// Applied (saturated) body torque, x (N m).
    #[serde(serialize_with = "sci9")]
    pub tx_nm: f64,
    /// Applied body torque, y (N m).
    #[serde(serialize_with = "sci9")]
    pub ty_nm: f64,
    /// Applied body torque, z (N m).
    #[serde(serialize_with = "sci9")]
    pub tz_nm: f64,
    /// True `‖Δr‖` (m).
    #[serde(serialize_with = "sci9")]
    pub pos_err_m: f64,
    /// True `‖Δṙ‖` (m/s).
    #[serde(serialize_with = "sci9")]
    pub vel_err_mps: f64,
    /// True `‖Δφ‖` (rad).
    #[serde(serialize_with = "sci9")]
    pub att_err_rad: f64,
    /// True `‖Δω‖` (rad/s).
    #[serde(serialize_with = "sci9")]
    pub angvel_err_radps: f64,
    /// `r_hold` used at this step (m).
    #[serde(serialize_with = "sci9")]
    pub holding_radius_m: f64,
    /// MPC outcome (`none` when control is off).
    pub mpc_status: Cow<'static, str>,
    /// True docking reference `r_d`, LVLH x (m).
    #[serde(serialize_with = "sci9")]
    pub xd_m: f64,
    /// `r_d`, LVLH y (m).
    #[serde(serialize_with = "sci9")]
    pub yd_m: f64,
    /// `r_d`, LVLH z (m).
    #[serde(serialize_with = "sci9")]
    pub zd_m: f64,
    /// True `ṙ_d`, LVLH x (m/s).
    #[serde(serialize_with = "sci9")]
    pub vxd_mps: f64,
    /// `ṙ_d`, LVLH y (m/s).
    #[serde(serialize_with = "sci9")]
    pub vyd_mps: f64,
    /// `ṙ_d`, LVLH z (m/s).
    #[serde(serialize_with = "sci9")]
    pub vzd_mps: f64,
    /// Largest soft-constraint slack of the solve, in its row's unit (N, N m, m/s, rad/s or m;
    /// NaN if none).
    #[serde(serialize_with = "sci3")]
    pub max_slack: f64,
    /// QP iterations.
    pub qp_iterations: u32,
    /// Backend wall time of the solve (µs).
    #[serde(serialize_with = "fixed2")]
    pub solve_us: f64,
    /// What the navigation guard made of this step's measurement.
    pub nav_status: Cow<'static, str>,
    /// The fault acting on this servicer (`none`, `stopped`, `nav_dropout`, `nav_nan`,
    /// `actuator`, `comms`).
    pub fault: Cow<'static, str>,
    /// How many neighbours this servicer predicts by free drift.
    pub drifting_neighbours: usize,
    /// The oldest neighbour state its MPC used (s).
    #[serde(serialize_with = "fixed3")]
    pub max_neighbour_age_s: f64,
}

impl Row for TrajectoryRow {}

impl From<&ServicerSample> for TrajectoryRow {
    fn from(s: &ServicerSample) -> Self {
        let [x_m, y_m, z_m] = s.position_m.into();
        let [vx_mps, vy_mps, vz_mps] = s.velocity_mps.into();
        let [phi_x_rad, phi_y_rad, phi_z_rad] = s.rotation_vector_rad.into();
        let [wx_radps, wy_radps, wz_radps] = s.angular_velocity_radps.into();
        let [fx_cmd_n, fy_cmd_n, fz_cmd_n] = s.force_cmd_n.into();
        let [fx_n, fy_n, fz_n] = s.force_n.into();
        let [tx_cmd_nm, ty_cmd_nm, tz_cmd_nm] = s.torque_cmd_nm.into();
        let [tx_nm, ty_nm, tz_nm] = s.torque_nm.into();
        let [xd_m, yd_m, zd_m] = s.ref_position_m.into();
        let [vxd_mps, vyd_mps, vzd_mps] = s.ref_velocity_mps.into();
        Self {
            t_s: s.t_s,
            id: s.id,
            x_m,
            y_m,
            z_m,
            vx_mps,
            vy_mps,
            vz_mps,
            phi_x_rad,
            phi_y_rad,
            phi_z_rad,
            wx_radps,
            wy_radps,
            wz_radps,
            fx_cmd_n,
            fy_cmd_n,
            fz_cmd_n,
            fx_n,
            fy_n,
            fz_n,
            tx_cmd_nm,
            ty_cmd_nm,
            tz_cmd_nm,
            tx_nm,
            ty_nm,
            tz_nm,
            pos_err_m: s.pos_err_m,
            vel_err_mps: s.vel_err_mps,
            att_err_rad: s.att_err_rad,
            angvel_err_radps: s.angvel_err_radps,
            holding_radius_m: s.holding_radius_m,
            mpc_status: Cow::Borrowed(s.mpc_status.as_str()),
            xd_m,
            yd_m,
            zd_m,
            vxd_mps,
            vyd_mps,
            vzd_mps,
            max_slack: s.max_slack,
            qp_iterations: s.qp_iterations,
            solve_us: s.solve_us,
            nav_status: Cow::Borrowed(s.nav_status.as_str()),
            fault: Cow::Borrowed(s.fault.as_str()),
            drifting_neighbours: s.drifting_neighbours,
            max_neighbour_age_s: s.max_neighbour_age_s,
        }
    }
}

impl TrajectoryRow {
    /// `r` in LVLH (m).
    pub fn position_m(&self) -> Vector3<f64> {
        Vector3::new(self.x_m, self.y_m, self.z_m)
    }

    /// `ṙ` in LVLH (m/s).
    pub fn velocity_mps(&self) -> Vector3<f64> {
        Vector3::new(self.vx_mps, self.vy_mps, self.vz_mps)
    }

    /// Rotation vector of body → ECI (rad).
    pub fn rotation_vector_rad(&self) -> Vector3<f64> {
        Vector3::new(self.phi_x_rad, self.phi_y_rad, self.phi_z_rad)
    }

    /// `ω` (rad/s, body).
    pub fn angular_velocity_radps(&self) -> Vector3<f64> {
        Vector3::new(self.wx_radps, self.wy_radps, self.wz_radps)
    }

    /// Commanded body force (N).
    pub fn force_cmd_n(&self) -> Vector3<f64> {
        Vector3::new(self.fx_cmd_n, self.fy_cmd_n, self.fz_cmd_n)
    }

    /// Applied body force (N).
    pub fn force_n(&self) -> Vector3<f64> {
        Vector3::new(self.fx_n, self.fy_n, self.fz_n)
    }

    /// Commanded body torque (N m).
    pub fn torque_cmd_nm(&self) -> Vector3<f64> {
        Vector3::new(self.tx_cmd_nm, self.ty_cmd_nm, self.tz_cmd_nm)
    }

    /// Applied body torque (N m).
    pub fn torque_nm(&self) -> Vector3<f64> {
        Vector3::new(self.tx_nm, self.ty_nm, self.tz_nm)
    }

    /// Docking reference `r_d` (m, LVLH).
    pub fn ref_position_m(&self) -> Vector3<f64> {
        Vector3::new(self.xd_m, self.yd_m, self.zd_m)
    }

    /// `ṙ_d` (m/s, LVLH).
    pub fn ref_velocity_mps(&self) -> Vector3<f64> {
        Vector3::new(self.vxd_mps, self.vyd_mps, self.vzd_mps)
    }
}

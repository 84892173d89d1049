//! `trajectory.csv`: one row per servicer and MPC step.

use std::borrow::Cow;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::columns::{fixed2, fixed3, fixed6, sci3, sci9, sci9_opt};
use super::Row;
use crate::sim::{NavAxes, ServicerSample};

/// One row of `trajectory.csv`: servicer `id` at MPC step `t_s`. The field names are the
/// columns. Frames: LVLH for positions and velocities, the servicer body for rates, forces and
/// torques; the rotation vector is that of body → ECI.
///
/// The `est_*` and `sig_*` columns are the navigation estimate the controller used and its
/// 1-σ ([`ServicerSample::estimate`], [`ServicerSample::sigma`], `docs/outputs.md`);
/// an empty cell is `None`, and a file written before they existed reads them as `None`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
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
    /// Estimated `r̂`, LVLH x (m).
    #[serde(default, serialize_with = "sci9_opt")]
    pub est_x_m: Option<f64>,
    /// Estimated `r̂`, LVLH y (m).
    #[serde(default, serialize_with = "sci9_opt")]
    pub est_y_m: Option<f64>,
    /// Estimated `r̂`, LVLH z (m).
    #[serde(default, serialize_with = "sci9_opt")]
    pub est_z_m: Option<f64>,
    /// Estimated `ṙ̂`, LVLH x (m/s).
    #[serde(default, serialize_with = "sci9_opt")]
    pub est_vx_mps: Option<f64>,
    /// Estimated `ṙ̂`, LVLH y (m/s).
    #[serde(default, serialize_with = "sci9_opt")]
    pub est_vy_mps: Option<f64>,
    /// Estimated `ṙ̂`, LVLH z (m/s).
    #[serde(default, serialize_with = "sci9_opt")]
    pub est_vz_mps: Option<f64>,
    /// Rotation vector of the estimated `R̂` (body → ECI), x (rad).
    #[serde(default, serialize_with = "sci9_opt")]
    pub est_phi_x_rad: Option<f64>,
    /// Rotation vector of the estimated `R̂` (body → ECI), y (rad).
    #[serde(default, serialize_with = "sci9_opt")]
    pub est_phi_y_rad: Option<f64>,
    /// Rotation vector of the estimated `R̂` (body → ECI), z (rad).
    #[serde(default, serialize_with = "sci9_opt")]
    pub est_phi_z_rad: Option<f64>,
    /// Estimated `ω̂`, body x (rad/s).
    #[serde(default, serialize_with = "sci9_opt")]
    pub est_wx_radps: Option<f64>,
    /// Estimated `ω̂`, body y (rad/s).
    #[serde(default, serialize_with = "sci9_opt")]
    pub est_wy_radps: Option<f64>,
    /// Estimated `ω̂`, body z (rad/s).
    #[serde(default, serialize_with = "sci9_opt")]
    pub est_wz_radps: Option<f64>,
    /// Rotation vector of the estimated target attitude `R̂_d` (target body → ECI), x (rad).
    #[serde(default, serialize_with = "sci9_opt")]
    pub est_target_phi_x_rad: Option<f64>,
    /// Rotation vector of the estimated target attitude `R̂_d` (target body → ECI), y (rad).
    #[serde(default, serialize_with = "sci9_opt")]
    pub est_target_phi_y_rad: Option<f64>,
    /// Rotation vector of the estimated target attitude `R̂_d` (target body → ECI), z (rad).
    #[serde(default, serialize_with = "sci9_opt")]
    pub est_target_phi_z_rad: Option<f64>,
    /// Estimated `ω̂_d`, target body x (rad/s).
    #[serde(default, serialize_with = "sci9_opt")]
    pub est_target_wx_radps: Option<f64>,
    /// Estimated `ω̂_d`, target body y (rad/s).
    #[serde(default, serialize_with = "sci9_opt")]
    pub est_target_wy_radps: Option<f64>,
    /// Estimated `ω̂_d`, target body z (rad/s).
    #[serde(default, serialize_with = "sci9_opt")]
    pub est_target_wz_radps: Option<f64>,
    /// Estimated acceleration bias (delivered − commanded `f/m`), body x (m/s²).
    #[serde(default, serialize_with = "sci9_opt")]
    pub est_accel_bias_x_mps2: Option<f64>,
    /// Estimated acceleration bias (delivered − commanded `f/m`), body y (m/s²).
    #[serde(default, serialize_with = "sci9_opt")]
    pub est_accel_bias_y_mps2: Option<f64>,
    /// Estimated acceleration bias (delivered − commanded `f/m`), body z (m/s²).
    #[serde(default, serialize_with = "sci9_opt")]
    pub est_accel_bias_z_mps2: Option<f64>,
    /// Estimated angular-acceleration bias, body x (rad/s²).
    #[serde(default, serialize_with = "sci9_opt")]
    pub est_ang_accel_bias_x_radps2: Option<f64>,
    /// Estimated angular-acceleration bias, body y (rad/s²).
    #[serde(default, serialize_with = "sci9_opt")]
    pub est_ang_accel_bias_y_radps2: Option<f64>,
    /// Estimated angular-acceleration bias, body z (rad/s²).
    #[serde(default, serialize_with = "sci9_opt")]
    pub est_ang_accel_bias_z_radps2: Option<f64>,
    /// 1-σ of `r̂`, LVLH x (m).
    #[serde(default, serialize_with = "sci9_opt")]
    pub sig_x_m: Option<f64>,
    /// 1-σ of `r̂`, LVLH y (m).
    #[serde(default, serialize_with = "sci9_opt")]
    pub sig_y_m: Option<f64>,
    /// 1-σ of `r̂`, LVLH z (m).
    #[serde(default, serialize_with = "sci9_opt")]
    pub sig_z_m: Option<f64>,
    /// 1-σ of `ṙ̂`, LVLH x (m/s).
    #[serde(default, serialize_with = "sci9_opt")]
    pub sig_vx_mps: Option<f64>,
    /// 1-σ of `ṙ̂`, LVLH y (m/s).
    #[serde(default, serialize_with = "sci9_opt")]
    pub sig_vy_mps: Option<f64>,
    /// 1-σ of `ṙ̂`, LVLH z (m/s).
    #[serde(default, serialize_with = "sci9_opt")]
    pub sig_vz_mps: Option<f64>,
    /// 1-σ of the own-attitude error angle `δθ` (`R = R̂ exp(δθ^×)`), body x (rad).
    #[serde(default, serialize_with = "sci9_opt")]
    pub sig_att_x_rad: Option<f64>,
    /// 1-σ of the own-attitude error angle `δθ` (`R = R̂ exp(δθ^×)`), body y (rad).
    #[serde(default, serialize_with = "sci9_opt")]
    pub sig_att_y_rad: Option<f64>,
    /// 1-σ of the own-attitude error angle `δθ` (`R = R̂ exp(δθ^×)`), body z (rad).
    #[serde(default, serialize_with = "sci9_opt")]
    pub sig_att_z_rad: Option<f64>,
    /// 1-σ of `ω̂`, body x (rad/s).
    #[serde(default, serialize_with = "sci9_opt")]
    pub sig_wx_radps: Option<f64>,
    /// 1-σ of `ω̂`, body y (rad/s).
    #[serde(default, serialize_with = "sci9_opt")]
    pub sig_wy_radps: Option<f64>,
    /// 1-σ of `ω̂`, body z (rad/s).
    #[serde(default, serialize_with = "sci9_opt")]
    pub sig_wz_radps: Option<f64>,
    /// 1-σ of the target-attitude error angle (`R_d = R̂_d exp(δθ^×)`), target body x (rad).
    #[serde(default, serialize_with = "sci9_opt")]
    pub sig_target_att_x_rad: Option<f64>,
    /// 1-σ of the target-attitude error angle (`R_d = R̂_d exp(δθ^×)`), target body y (rad).
    #[serde(default, serialize_with = "sci9_opt")]
    pub sig_target_att_y_rad: Option<f64>,
    /// 1-σ of the target-attitude error angle (`R_d = R̂_d exp(δθ^×)`), target body z (rad).
    #[serde(default, serialize_with = "sci9_opt")]
    pub sig_target_att_z_rad: Option<f64>,
    /// 1-σ of `ω̂_d`, target body x (rad/s).
    #[serde(default, serialize_with = "sci9_opt")]
    pub sig_target_wx_radps: Option<f64>,
    /// 1-σ of `ω̂_d`, target body y (rad/s).
    #[serde(default, serialize_with = "sci9_opt")]
    pub sig_target_wy_radps: Option<f64>,
    /// 1-σ of `ω̂_d`, target body z (rad/s).
    #[serde(default, serialize_with = "sci9_opt")]
    pub sig_target_wz_radps: Option<f64>,
    /// 1-σ of the acceleration bias, body x (m/s²).
    #[serde(default, serialize_with = "sci9_opt")]
    pub sig_accel_bias_x_mps2: Option<f64>,
    /// 1-σ of the acceleration bias, body y (m/s²).
    #[serde(default, serialize_with = "sci9_opt")]
    pub sig_accel_bias_y_mps2: Option<f64>,
    /// 1-σ of the acceleration bias, body z (m/s²).
    #[serde(default, serialize_with = "sci9_opt")]
    pub sig_accel_bias_z_mps2: Option<f64>,
    /// 1-σ of the angular-acceleration bias, body x (rad/s²).
    #[serde(default, serialize_with = "sci9_opt")]
    pub sig_ang_accel_bias_x_radps2: Option<f64>,
    /// 1-σ of the angular-acceleration bias, body y (rad/s²).
    #[serde(default, serialize_with = "sci9_opt")]
    pub sig_ang_accel_bias_y_radps2: Option<f64>,
    /// 1-σ of the angular-acceleration bias, body z (rad/s²).
    #[serde(default, serialize_with = "sci9_opt")]
    pub sig_ang_accel_bias_z_radps2: Option<f64>,
}

impl Row for TrajectoryRow {
    /// The navigation columns came after the format's first release.
    const OPTIONAL_PREFIXES: &'static [&'static str] = &["est_", "sig_"];
}

/// The 24 cells of `a` in column order (position, velocity, attitude, rate, target attitude,
/// target rate, acceleration bias, angular-acceleration bias; x, y, z each), empty for `None`.
fn axes_cells(a: Option<&NavAxes>) -> [Option<f64>; 24] {
    let mut out = [None; 24];
    if let Some(a) = a {
        for (k, v) in a.as_array().iter().enumerate() {
            for j in 0..3 {
                out[3 * k + j] = Some(v[j]);
            }
        }
    }
    out
}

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
        let est = axes_cells(s.estimate.as_ref());
        let sig = axes_cells(s.sigma.as_ref());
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
            est_x_m: est[0],
            est_y_m: est[1],
            est_z_m: est[2],
            est_vx_mps: est[3],
            est_vy_mps: est[4],
            est_vz_mps: est[5],
            est_phi_x_rad: est[6],
            est_phi_y_rad: est[7],
            est_phi_z_rad: est[8],
            est_wx_radps: est[9],
            est_wy_radps: est[10],
            est_wz_radps: est[11],
            est_target_phi_x_rad: est[12],
            est_target_phi_y_rad: est[13],
            est_target_phi_z_rad: est[14],
            est_target_wx_radps: est[15],
            est_target_wy_radps: est[16],
            est_target_wz_radps: est[17],
            est_accel_bias_x_mps2: est[18],
            est_accel_bias_y_mps2: est[19],
            est_accel_bias_z_mps2: est[20],
            est_ang_accel_bias_x_radps2: est[21],
            est_ang_accel_bias_y_radps2: est[22],
            est_ang_accel_bias_z_radps2: est[23],
            sig_x_m: sig[0],
            sig_y_m: sig[1],
            sig_z_m: sig[2],
            sig_vx_mps: sig[3],
            sig_vy_mps: sig[4],
            sig_vz_mps: sig[5],
            sig_att_x_rad: sig[6],
            sig_att_y_rad: sig[7],
            sig_att_z_rad: sig[8],
            sig_wx_radps: sig[9],
            sig_wy_radps: sig[10],
            sig_wz_radps: sig[11],
            sig_target_att_x_rad: sig[12],
            sig_target_att_y_rad: sig[13],
            sig_target_att_z_rad: sig[14],
            sig_target_wx_radps: sig[15],
            sig_target_wy_radps: sig[16],
            sig_target_wz_radps: sig[17],
            sig_accel_bias_x_mps2: sig[18],
            sig_accel_bias_y_mps2: sig[19],
            sig_accel_bias_z_mps2: sig[20],
            sig_ang_accel_bias_x_radps2: sig[21],
            sig_ang_accel_bias_y_radps2: sig[22],
            sig_ang_accel_bias_z_radps2: sig[23],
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
    /// The navigation estimate of this row ([`ServicerSample::estimate`]): `None` when a
    /// cell of it is empty (navigation lost, or a file written before these columns).
    pub fn estimate(&self) -> Option<NavAxes> {
        let v = |x: Option<f64>, y: Option<f64>, z: Option<f64>| Some(Vector3::new(x?, y?, z?));
        Some(NavAxes {
            position_m: v(self.est_x_m, self.est_y_m, self.est_z_m)?,
            velocity_mps: v(self.est_vx_mps, self.est_vy_mps, self.est_vz_mps)?,
            attitude_rad: v(self.est_phi_x_rad, self.est_phi_y_rad, self.est_phi_z_rad)?,
            angular_velocity_radps: v(self.est_wx_radps, self.est_wy_radps, self.est_wz_radps)?,
            target_attitude_rad: v(
                self.est_target_phi_x_rad,
                self.est_target_phi_y_rad,
                self.est_target_phi_z_rad,
            )?,
            target_angular_velocity_radps: v(
                self.est_target_wx_radps,
                self.est_target_wy_radps,
                self.est_target_wz_radps,
            )?,
            accel_bias_mps2: v(
                self.est_accel_bias_x_mps2,
                self.est_accel_bias_y_mps2,
                self.est_accel_bias_z_mps2,
            )?,
            angular_accel_bias_radps2: v(
                self.est_ang_accel_bias_x_radps2,
                self.est_ang_accel_bias_y_radps2,
                self.est_ang_accel_bias_z_radps2,
            )?,
        })
    }

    /// The 1-σ of this row's estimate ([`ServicerSample::sigma`]): `None` when a cell of it
    /// is empty (`filter = "none"`, no filter state yet, or an older file).
    pub fn sigma(&self) -> Option<NavAxes> {
        let v = |x: Option<f64>, y: Option<f64>, z: Option<f64>| Some(Vector3::new(x?, y?, z?));
        Some(NavAxes {
            position_m: v(self.sig_x_m, self.sig_y_m, self.sig_z_m)?,
            velocity_mps: v(self.sig_vx_mps, self.sig_vy_mps, self.sig_vz_mps)?,
            attitude_rad: v(self.sig_att_x_rad, self.sig_att_y_rad, self.sig_att_z_rad)?,
            angular_velocity_radps: v(self.sig_wx_radps, self.sig_wy_radps, self.sig_wz_radps)?,
            target_attitude_rad: v(
                self.sig_target_att_x_rad,
                self.sig_target_att_y_rad,
                self.sig_target_att_z_rad,
            )?,
            target_angular_velocity_radps: v(
                self.sig_target_wx_radps,
                self.sig_target_wy_radps,
                self.sig_target_wz_radps,
            )?,
            accel_bias_mps2: v(
                self.sig_accel_bias_x_mps2,
                self.sig_accel_bias_y_mps2,
                self.sig_accel_bias_z_mps2,
            )?,
            angular_accel_bias_radps2: v(
                self.sig_ang_accel_bias_x_radps2,
                self.sig_ang_accel_bias_y_radps2,
                self.sig_ang_accel_bias_z_radps2,
            )?,
        })
    }
}

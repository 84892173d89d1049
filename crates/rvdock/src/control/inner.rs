//! The inner loop: the stabilizing force (paper eq. (17)) and torque (eq. (21)) with the MPC
//! corrections added (docs/design.md, § Inner loop).
//!
//! ```text
//!   f = m R_CO [ r̈_d − A_r r_d − A_v ṙ_d − (A_r + K_p) Δr − (A_v + K_v) Δṙ + Δα ]
//!   τ = ω × L + J (ω̇_d − ω_d × ω) − J R_dᵀ (K_c Δφ + K_w Δω) + J R_dᵀ Δβ
//! ```
//!
//! On the CW plant (eq. (1)) these give exactly `Δr̈ = −K_p Δr − K_v Δṙ + Δα` and, on the
//! attitude plant (eq. (3)–(4)), `Δω̇ = −K_c Δφ − K_w Δω + Δβ`, with `Δφ̇ ≈ Δω` for small `Δφ`:
//! the LTI model of [`super::model`]. The errors are (docs/design.md, § Tracking errors)
//! `Δr = r − r_d`, `Δṙ = ṙ − ṙ_d`, `Δφ = log(R R_dᵀ)`, `Δω = R_d (ω − ω_d)`.

use nalgebra::{Matrix3, Rotation3, Vector3};

use super::model::State12;
use super::reference::{DockingReference, TargetView};
use crate::math::so3;

/// The CW matrices `A_v`, `A_r` of eq. (1) for mean motion `n`.
pub fn cw_matrices(n_radps: f64) -> (Matrix3<f64>, Matrix3<f64>) {
    let n = n_radps;
    let a_v = Matrix3::new(0.0, 2.0 * n, 0.0, -2.0 * n, 0.0, 0.0, 0.0, 0.0, 0.0);
    let a_r = Matrix3::from_diagonal(&Vector3::new(3.0 * n * n, 0.0, -n * n));
    (a_v, a_r)
}

/// What the inner loop knows of its own vehicle: nominal mass properties and gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InnerLoop {
    /// Nominal `m` (kg).
    pub mass_kg: f64,
    /// Nominal `J` (kg m²).
    pub inertia_kgm2: Matrix3<f64>,
    /// The paper's `L` (kg m²/s, body).
    pub angular_momentum: Vector3<f64>,
    /// `k_p`, `k_v`, `k_c`, `k_w`.
    pub gains: [f64; 4],
    /// `A_v` of the controller's CW model.
    pub a_v: Matrix3<f64>,
    /// `A_r` of the controller's CW model.
    pub a_r: Matrix3<f64>,
}

/// A servicer's own state as measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OwnState {
    /// `r` in LVLH (m).
    pub position_m: Vector3<f64>,
    /// `ṙ` in LVLH, rotating-frame derivative (m/s).
    pub velocity_mps: Vector3<f64>,
    /// `R`: body → ECI.
    pub attitude: Rotation3<f64>,
    /// `ω` (rad/s, body).
    pub angular_velocity_radps: Vector3<f64>,
}

/// The tracking error `X = [Δr, Δṙ, Δφ, Δω]` of `own` against the reference `rf` and target
/// attitude of `view`.
pub fn tracking_error(own: &OwnState, view: &TargetView, rf: &DockingReference) -> State12 {
    let dr = own.position_m - rf.position_m;
    let dv = own.velocity_mps - rf.velocity_mps;
    let dphi = so3::log(&(own.attitude * view.attitude.inverse()));
    let dw = view.attitude * (own.angular_velocity_radps - view.angular_velocity_radps);
    let mut x = State12::zeros();
    x.fixed_rows_mut::<3>(0).copy_from(&dr);
    x.fixed_rows_mut::<3>(3).copy_from(&dv);
    x.fixed_rows_mut::<3>(6).copy_from(&dphi);
    x.fixed_rows_mut::<3>(9).copy_from(&dw);
    x
}

impl InnerLoop {
    /// The LVLH acceleration the force law asks for, `f = m R_CO a` (eq. (17) plus `Δα`).
    pub fn commanded_acceleration_lvlh(
        &self,
        x: &State12,
        rf: &DockingReference,
        d_alpha: &Vector3<f64>,
    ) -> Vector3<f64> {
        let [kp, kv, _, _] = self.gains;
        let dr = x.fixed_rows::<3>(0);
        let dv = x.fixed_rows::<3>(3);
        rf.acceleration_mps2
            - self.a_r * rf.position_m
            - self.a_v * rf.velocity_mps
            - (self.a_r * dr + kp * dr)
            - (self.a_v * dv + kv * dv)
            + d_alpha
    }

    /// Body-frame force (N): `m R_CO a`.
    pub fn force_body(
        &self,
        own: &OwnState,
        view: &TargetView,
        x: &State12,
        rf: &DockingReference,
        d_alpha: &Vector3<f64>,
    ) -> Vector3<f64> {
        let r_co = (view.lvlh.r_oi * own.attitude).inverse();
        r_co * (self.mass_kg * self.commanded_acceleration_lvlh(x, rf, d_alpha))
    }

    /// Body-frame torque (N m), eq. (21) plus `J R_dᵀ Δβ`.
    pub fn torque_body(
        &self,
        own: &OwnState,
        view: &TargetView,
        x: &State12,
        d_beta: &Vector3<f64>,
    ) -> Vector3<f64> {
        let [_, _, kc, kw] = self.gains;
        let w = own.angular_velocity_radps;
        let wd = view.angular_velocity_radps;
        let j = &self.inertia_kgm2;
        let rd_t = view.attitude.inverse();
        let dphi = x.fixed_rows::<3>(6).into_owned();
        let dw = x.fixed_rows::<3>(9).into_owned();
        w.cross(&self.angular_momentum) + j * (view.angular_acceleration_radps2 - wd.cross(&w))
            - j * (rd_t * (kc * dphi + kw * dw))
            + j * (rd_t * d_beta)
    }
}

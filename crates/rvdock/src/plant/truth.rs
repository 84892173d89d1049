//! The plant: the truth state of the target and every servicer, and its integration.

use nalgebra::{Matrix3, Vector3};

use crate::dynamics::{
    step_servicer_attitude, step_translation, AttitudeState, RelativeState, TargetAttitude,
    TargetMotion, TargetOrbit, TranslationModel,
};
use crate::math::so3;
use crate::scenario::{MotionKind, Scenario, TruthKind};

/// A servicer's true mass properties and actuator limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServicerBody {
    /// True `m` (kg).
    pub mass_kg: f64,
    /// True `J` (kg m²).
    pub inertia_kgm2: Matrix3<f64>,
    /// `J⁻¹`.
    pub inertia_inv: Matrix3<f64>,
    /// The paper's `L` (kg m²/s, body).
    pub angular_momentum: Vector3<f64>,
    /// `f_max` per body axis (N).
    pub max_force_n: f64,
    /// `τ_max` per body axis (N m).
    pub max_torque_nm: f64,
}

/// The truth of one run.
#[derive(Debug, Clone)]
pub struct Truth {
    /// The target's orbit (LVLH origin).
    pub orbit: TargetOrbit,
    /// The target's attitude.
    pub target: TargetAttitude,
    /// Each servicer's translation relative to the target.
    pub translation: Vec<RelativeState>,
    /// Each servicer's attitude.
    pub attitude: Vec<AttitudeState>,
    /// Each servicer's body.
    pub bodies: Vec<ServicerBody>,
    accel_buf: Vec<Vector3<f64>>,
}

impl Truth {
    /// The initial truth of a scenario.
    pub fn new(sc: &Scenario) -> Self {
        let model = match sc.sim.truth {
            TruthKind::Nonlinear => TranslationModel::Nonlinear { j2: sc.j2 },
            TruthKind::Cw => TranslationModel::Cw,
        };
        let orbit = TargetOrbit::new(&sc.orbit, model);
        let motion = match sc.target.motion {
            MotionKind::Prescribed => TargetMotion::Prescribed {
                omega_dot_radps2: sc.target.angular_acceleration_radps2,
            },
            MotionKind::TorqueFree => TargetMotion::TorqueFree {
                inertia_kgm2: sc.target.inertia_kgm2.unwrap_or_else(Matrix3::identity),
            },
        };
        let target = TargetAttitude::new(
            so3::exp(&sc.target.initial_rotation_vector_rad),
            sc.target.angular_velocity_radps,
            motion,
        );
        let translation = sc
            .servicers
            .iter()
            .map(|s| {
                RelativeState::from_lvlh(&orbit, &s.initial_position_m, &s.initial_velocity_mps)
            })
            .collect();
        let attitude = sc
            .servicers
            .iter()
            .map(|s| AttitudeState {
                r: so3::exp(&s.initial_rotation_vector_rad),
                omega_radps: s.initial_angular_velocity_radps,
            })
            .collect();
        let bodies = sc
            .servicers
            .iter()
            .map(|s| ServicerBody {
                mass_kg: s.mass_kg,
                inertia_kgm2: s.inertia_kgm2,
                inertia_inv: s
                    .inertia_kgm2
                    .try_inverse()
                    .unwrap_or_else(Matrix3::identity),
                angular_momentum: s.angular_momentum,
                max_force_n: s.max_force_n,
                max_torque_nm: s.max_torque_nm,
            })
            .collect();
        Self {
            orbit,
            target,
            translation,
            attitude,
            bodies,
            accel_buf: vec![Vector3::zeros(); sc.servicers.len()],
        }
    }

    /// Advance everything by `dt_s` with the applied body forces and torques held.
    pub fn step(
        &mut self,
        force_body_n: &[Vector3<f64>],
        torque_body_nm: &[Vector3<f64>],
        dt_s: f64,
    ) {
        let r_oi = self.orbit.lvlh().r_oi;
        for i in 0..self.bodies.len() {
            let b = &self.bodies[i];
            self.accel_buf[i] = r_oi * (self.attitude[i].r * force_body_n[i]) / b.mass_kg;
            self.attitude[i] = step_servicer_attitude(
                &self.attitude[i],
                &b.inertia_kgm2,
                &b.inertia_inv,
                &b.angular_momentum,
                &torque_body_nm[i],
                dt_s,
            );
        }
        step_translation(
            &mut self.orbit,
            &mut self.translation,
            &self.accel_buf,
            dt_s,
        );
        self.target.step(dt_s);
    }
}

/// Clip each component of `v` to `±limit`; also report whether any was clipped.
pub fn saturate(v: &Vector3<f64>, limit: f64) -> (Vector3<f64>, bool) {
    let c = v.map(|x| x.clamp(-limit, limit));
    let clipped = c != *v;
    (c, clipped)
}

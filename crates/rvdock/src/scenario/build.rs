//! The settings of each part of a run, built from a validated scenario in one place.
//!
//! The controller, the agent and the plant own their settings types and know nothing of the
//! file schema; this module is where a [`Scenario`] turns into them.

use super::Scenario;
use crate::agent::{AgentConfig, FdirSettings, HoldingRadius};
use crate::control::inner::cw_matrices;
use crate::control::model::ModelError;
use crate::control::{
    Corridor, CostWeights, DriftDetection, ErrorModel, InnerLoop, MpcLayout, MpcSetup,
};
use crate::math::MU_EARTH_M3PS2;

impl Scenario {
    /// The mean motion `n` (rad/s) of the target orbit, the one of the controllers' CW model.
    pub fn mean_motion_radps(&self) -> f64 {
        self.orbit.mean_motion_radps(MU_EARTH_M3PS2)
    }

    /// The MPC's cost weights.
    pub fn cost_weights(&self) -> CostWeights {
        CostWeights {
            q: self.controller.q_weights,
            r: self.controller.r_weights,
        }
    }

    /// The prediction model of every servicer: the inner-loop gains' LTI error model at the
    /// MPC period, with its DARE terminal weight.
    pub fn error_model(&self) -> Result<ErrorModel, ModelError> {
        let c = &self.controller;
        ErrorModel::new(
            [c.kp, c.kv, c.kc, c.kw],
            &self.cost_weights(),
            self.sim.mpc_dt_s,
        )
    }

    /// The rows of each servicer's QP.
    pub fn mpc_layout(&self) -> MpcLayout {
        MpcLayout::new(
            self.controller.horizon,
            self.servicers.len().saturating_sub(1),
            self.obstacles.len(),
        )
        .with_corridor(self.corridor.map_or(0, |c| c.faces))
    }

    /// Servicer `index`'s (0-based) flight-software configuration: what it knows before the
    /// run (its nominal vehicle, never the truth's perturbed one).
    pub fn agent_config(&self, index: usize) -> Result<AgentConfig, ModelError> {
        let s = &self.servicers[index];
        let c = &self.controller;
        let (a_v, a_r) = cw_matrices(self.mean_motion_radps());
        let inner = InnerLoop {
            mass_kg: s.mass_kg,
            inertia_kgm2: s.inertia_kgm2,
            angular_momentum: s.angular_momentum,
            gains: [c.kp, c.kv, c.kc, c.kw],
            a_v,
            a_r,
        };
        let mpc = MpcSetup {
            horizon: c.horizon,
            model: self.error_model()?,
            inner,
            max_force_n: s.max_force_n,
            max_torque_nm: s.max_torque_nm,
            max_velocity_mps: c.max_velocity_mps,
            max_angular_velocity_radps: c.max_angular_velocity_radps,
            servicer_safety_distance_m: c.servicer_safety_distance_m,
            obstacles: self.obstacles.clone(),
            neighbours: self.servicers.len() - 1,
            constraint_margin: c.constraint_margin,
            keep_out_margin_m: c.keep_out_margin_m,
            soft_penalty_l1: c.soft_penalty_l1,
            soft_penalty_l2: c.soft_penalty_l2,
            solver: c.solver,
            active_set: c.active_set,
            reference_fallback: c.reference_fallback,
            braking_deceleration_mps2: c.braking_deceleration_mps2,
            nav_sigma_margin: c.nav_sigma_margin,
            soft_priority: c.soft_priority,
            neighbour_prediction: c.neighbour_prediction,
            corridor: self
                .corridor
                .map(|cs| Corridor::new(s.docking_port_m, None, cs)),
        };
        Ok(AgentConfig {
            id: s.id,
            docking_port_m: s.docking_port_m,
            mpc,
            holding: HoldingRadius {
                radius_m: c.holding_radius_initial_m,
                min_m: c.holding_radius_min_m,
                scale: c.holding_radius_scale,
                eval_distance_m: c.holding_radius_eval_distance_m,
                floor: c.holding_radius_floor,
                clearance_m: c.servicer_safety_distance_m,
            },
            approach: c.approach_aim,
            fdir: FdirSettings {
                max_dead_reckon_s: self.fdir.max_dead_reckon_s,
                drift: DriftDetection {
                    accel_tol_mps2: self.fdir.drift_accel_tol_mps2,
                    detect_s: self.fdir.drift_detect_s,
                    silence_s: self.fdir.neighbour_silence_s,
                },
            },
            navigation: self.navigation_settings(),
        })
    }
}

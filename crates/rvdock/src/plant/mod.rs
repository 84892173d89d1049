//! The plant: the truth, and the effects through which the servicers touch it.
//!
//! A [`Plant`] is the [`Truth`] (target orbit and attitude, every servicer's relative
//! translation and attitude, integrated at the integrator step) plus three chains of effects
//! that make what the servicers see and do depart from it:
//!
//! - the [sensor chain](sensor): exact → white noise → dropout / NaN windows (the complete
//!   navigation solution every step, or raw sensors at their rates and latencies);
//! - one [actuator chain](actuator) per servicer: non-finite guard → saturation → axis-limit
//!   faults → scale and misalignment errors;
//! - the [comms link](comms): the broadcast schedule, loss and delay of the servicers' state
//!   messages.
//!
//! The plant's departures from the nominal scenario ([`Perturbations`]: true mass properties,
//! actuator errors, navigation noise) are applied when it is built, once; nothing changes the
//! truth behind the servicers' backs during the run except what the scenario's fault schedules
//! say. What the effects do is written to the run's [`EventLog`].

pub mod actuator;
pub mod comms;
pub mod perturb;
pub mod sensor;
pub mod truth;

use nalgebra::{Matrix3, Vector3};
use rand_pcg::Pcg64;

pub use actuator::{saturate, Actuation, Actuator};
pub use comms::Comms;
pub use perturb::{Perturbations, ServicerPerturbation};
pub use sensor::{
    exact_own_state, exact_state_message, exact_target_view, NavigationNoise, SensorChain,
    SensorSchedule,
};
pub use truth::{ServicerBody, Truth};

use crate::agent::Measurements;
use crate::control::NeighbourState;
use crate::scenario::{FilterKind, Scenario};
use crate::sim::EventLog;

/// Why a plant could not be built.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PlantError {
    /// The perturbations do not match the scenario.
    #[error("perturbations for {got} servicers, the scenario has {expected}")]
    Perturbations {
        /// Servicers in the scenario.
        expected: usize,
        /// Servicers in the perturbations.
        got: usize,
    },
}

/// The truth and its sensor, actuator and comms effects.
#[derive(Debug, Clone)]
pub struct Plant {
    truth: Truth,
    actuators: Vec<Actuator>,
    sensors: SensorChain,
    comms: Comms,
}

impl Plant {
    /// The nominal plant of `sc`: the truth is the scenario, sensors and actuators are exact
    /// except for the scenario's fault schedules.
    pub fn new(sc: &Scenario) -> Result<Self, PlantError> {
        Self::perturbed(sc, &Perturbations::none(sc))
    }

    /// The plant of `sc` with `p` applied: true mass properties, actuator errors and
    /// navigation noise the servicers do not know about.
    pub fn perturbed(sc: &Scenario, p: &Perturbations) -> Result<Self, PlantError> {
        let ns = sc.servicers.len();
        if p.servicers.len() != ns {
            return Err(PlantError::Perturbations {
                expected: ns,
                got: p.servicers.len(),
            });
        }
        let mut truth = Truth::new(sc);
        let mut actuators = Vec::with_capacity(ns);
        for (i, (s, q)) in sc.servicers.iter().zip(&p.servicers).enumerate() {
            let b = &mut truth.bodies[i];
            b.mass_kg = q.mass_kg;
            b.inertia_kgm2 = q.inertia_kgm2;
            b.inertia_inv = q
                .inertia_kgm2
                .try_inverse()
                .unwrap_or_else(Matrix3::identity);
            actuators.push(
                Actuator::new(s.id, s.max_force_n, s.max_torque_nm, &sc.faults.actuator)
                    .with_errors(q.force_error, q.torque_error),
            );
        }
        let (state, stream) = p.navigation_seed;
        let mut sensors = SensorChain::exact(ns, sc.faults.navigation.clone());
        if sc.navigation.filter == FilterKind::Kalman {
            sensors = sensors.with_schedule(SensorSchedule {
                dt_s: sc.sim.integrator_dt_s,
                steps: sc.navigation.sensor_steps,
            });
        }
        let mut sensors = sensors.with_noise(p.navigation, Pcg64::new(state, stream));
        sensors.refresh(&truth);
        let end_s = sc.sim.mpc_steps as f64 * sc.sim.mpc_dt_s;
        let comms = Comms::new(ns, sc.sim.mpc_dt_s, end_s, sc.faults.comms.clone()).with_schedule(
            sc.navigation.broadcast_every_steps,
            sc.navigation.broadcast_delay_steps,
        );
        Ok(Self {
            truth,
            actuators,
            sensors,
            comms,
        })
    }

    /// The truth (for evaluation and recording; never for a servicer).
    pub fn truth(&self) -> &Truth {
        &self.truth
    }

    /// Number of servicers.
    pub fn servicers(&self) -> usize {
        self.actuators.len()
    }

    /// What servicer `i`'s (0-based) sensors deliver at `t_s`, through the whole chain.
    pub fn measure(&mut self, i: usize, t_s: f64, log: &mut EventLog) -> Measurements {
        self.sensors.measure(&self.truth, i, t_s, log)
    }

    /// Servicer `i`'s measurement with exact sensors and no faults.
    pub fn measure_exact(&self, i: usize) -> Measurements {
        Measurements::complete(
            &exact_own_state(&self.truth, i),
            &exact_target_view(&self.truth),
        )
    }

    /// Servicer `i`'s command through its actuator chain at `t_s`. With a `log` it is applied
    /// (fault onsets, clipped and blocked steps are recorded); without, only evaluated.
    pub fn actuate(
        &mut self,
        i: usize,
        t_s: f64,
        force_cmd_n: &Vector3<f64>,
        torque_cmd_nm: &Vector3<f64>,
        log: Option<&mut EventLog>,
    ) -> Actuation {
        self.actuators[i].actuate(t_s, force_cmd_n, torque_cmd_nm, log)
    }

    /// Deliver MPC tick `step`'s state messages over the comms link ([`Comms::exchange`]).
    pub fn exchange(
        &mut self,
        step: usize,
        t_s: f64,
        sent: &[Option<NeighbourState>],
        inbox: &mut [Vec<Option<NeighbourState>>],
        log: &mut EventLog,
    ) {
        self.comms.exchange(step, t_s, sent, inbox, log);
    }

    /// Advance the truth by `dt_s` with the delivered body forces and torques held, then take
    /// the sensors' next sample.
    pub fn step(
        &mut self,
        force_body_n: &[Vector3<f64>],
        torque_body_nm: &[Vector3<f64>],
        dt_s: f64,
    ) {
        self.truth.step(force_body_n, torque_body_nm, dt_s);
        self.sensors.refresh(&self.truth);
    }

    /// Servicer `i`'s actuator chain.
    pub fn actuator(&self, i: usize) -> &Actuator {
        &self.actuators[i]
    }

    /// The sensor chain.
    pub fn sensors(&self) -> &SensorChain {
        &self.sensors
    }

    /// The comms link.
    pub fn comms(&self) -> &Comms {
        &self.comms
    }
}

//! The plant's departures from the nominal scenario that the controller does not know about:
//! true mass properties, actuator errors, and navigation noise.
//!
//! A [`Scenario`] describes one vehicle per servicer, and by default the truth and the
//! controller share it. [`Perturbations`] separate them: [`crate::sim::run_perturbed`] builds
//! the agents from the scenario (the *nominal* model) and the [`Plant`](super::Plant) from the
//! scenario with these changes applied ([`super::Plant::perturbed`]): the true mass
//! properties, the actuator errors `E_f`, `E_τ` of the [actuator chain](super::actuator), and
//! the navigation noise of the [sensor chain](super::sensor). [`Perturbations::none`] changes
//! nothing, and a run with it is bitwise the run of [`crate::sim::run`].

use nalgebra::Matrix3;

use super::sensor::NavigationNoise;
use crate::scenario::Scenario;

/// One servicer's truth where it departs from the nominal configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServicerPerturbation {
    /// True mass (kg).
    pub mass_kg: f64,
    /// True inertia (kg m², body).
    pub inertia_kgm2: Matrix3<f64>,
    /// `E_f` (delivered body force = `E_f` · saturated command); `None`: exact (`I`).
    pub force_error: Option<Matrix3<f64>>,
    /// `E_τ` for the torque; `None`: exact.
    pub torque_error: Option<Matrix3<f64>>,
}

/// Everything about one run's plant and sensors that the controller does not know.
#[derive(Debug, Clone, PartialEq)]
pub struct Perturbations {
    /// Per servicer, in scenario order.
    pub servicers: Vec<ServicerPerturbation>,
    /// Navigation noise; all-zero switches the noise off.
    pub navigation: NavigationNoise,
    /// Seed of the navigation-noise stream (a PCG-64 state and stream).
    pub navigation_seed: (u128, u128),
}

impl Perturbations {
    /// No departure: the truth is the nominal scenario, sensors and actuators are exact.
    pub fn none(sc: &Scenario) -> Self {
        Self {
            servicers: sc
                .servicers
                .iter()
                .map(|s| ServicerPerturbation {
                    mass_kg: s.mass_kg,
                    inertia_kgm2: s.inertia_kgm2,
                    force_error: None,
                    torque_error: None,
                })
                .collect(),
            navigation: NavigationNoise::default(),
            navigation_seed: (0, 0),
        }
    }
}

//! The plant's departures from the nominal scenario that the controller does not know about:
//! true mass properties, actuator errors, and navigation noise.
//!
//! A [`Scenario`] describes one vehicle per servicer, and by default the truth and the
//! controller share it. [`Perturbations`] separate them: [`super::run_perturbed`] builds the
//! controllers from the scenario (the *nominal* model) and the truth from the scenario with
//! these changes applied. [`Perturbations::none`] changes nothing, and a run with it is
//! bitwise the run of [`super::run`].
//!
//! # Actuator model
//!
//! The controller's command is first saturated per body axis at `f_max`, `τ_max` (that is the
//! actuator's rated limit, SPEC §2, and what the violation counts judge), then the actuator
//! delivers `f = E_f sat(f_cmd)`, `τ = E_τ sat(τ_cmd)` with
//! `E = exp(θ^×) diag(1 + s₁, 1 + s₂, 1 + s₃)`: a per-axis scale-factor error `s` and a
//! misalignment rotation `θ`. The delivered force may therefore exceed `f_max` by the scale
//! error, as a real thruster stronger than its rating would. The recorded applied force and
//! torque, and `Δv`, are the delivered ones.

use nalgebra::Matrix3;
use rand_pcg::Pcg64;

use super::sensors::{NavigationNoise, Sensors};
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

    /// The sensors of a run: `None` when the noise is off (the exact measurements are used).
    pub fn sensors(&self) -> Option<Sensors> {
        (!self.navigation.is_zero()).then(|| {
            let (state, stream) = self.navigation_seed;
            Sensors::new(self.navigation, Pcg64::new(state, stream))
        })
    }
}

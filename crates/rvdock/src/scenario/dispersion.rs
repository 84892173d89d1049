//! `[dispersion]`: the uncertainties a Monte Carlo campaign draws from (docs/monte-carlo.md,
//! docs/scenarios.md).
//!
//! Every entry is optional with a default of 0 (no dispersion), and every entry is the 1-σ of
//! a normal distribution per axis, except [`DispersionSection::actuator_misalignment_rad`],
//! which is marked as a uniform bound. A file with no `[dispersion]` section (or with all
//! entries 0) describes exactly the nominal run: `rvdock mc` then reproduces it in every run.
//!
//! What each entry perturbs, and who sees the perturbation:
//!
//! | entry | unit | applied to | seen by the controller |
//! |---|---|---|---|
//! | `initial_position_m` | m | `r_i(0)` of every servicer, per LVLH axis | yes (it is the state) |
//! | `initial_velocity_mps` | m/s | `ṙ_i(0)`, per LVLH axis | yes |
//! | `initial_attitude_rad` | rad | `R_i(0) ← R_i(0) exp(δφ^×)`, `δφ` per body axis | yes |
//! | `initial_angular_velocity_radps` | rad/s | `ω_i(0)`, per body axis | yes |
//! | `target_angular_velocity_radps` | rad/s | `ω_d(0)`, per target-body axis | yes (measured) |
//! | `target_attitude_rad` | rad | `R_d(0) ← R_d(0) exp(δφ^×)` | yes (measured) |
//! | `mass_fraction` | 1 | true `m = m₀(1 + δ)` | **no**: the controller keeps `m₀` |
//! | `inertia_fraction` | 1 | true principal moments `J_k = J₀,k(1 + δ_k)` | **no**: keeps `J₀` |
//! | `nav_position_m` | m | white noise on every measured relative position | it is what it sees |
//! | `nav_velocity_mps` | m/s | … relative velocity | |
//! | `nav_attitude_rad` | rad | … attitude, `R̃ = R exp(n^×)` | |
//! | `nav_angular_velocity_radps` | rad/s | … body rate | |
//! | `actuator_force_scale` | 1 | per body axis, `f = (1 + s_k) f_cmd,k` | no |
//! | `actuator_torque_scale` | 1 | per body axis, `τ = (1 + s_k) τ_cmd,k` | no |
//! | `actuator_misalignment_rad` | rad | **uniform** bound: a rotation of random axis and angle uniform in `[0, a]`, one for the force and one for the torque of each servicer | no |
//! | `obstacle_center_m` | m | every obstacle centre, per LVLH axis | yes: the obstacle map is the dispersed geometry |
//!
//! The navigation noise applies to each servicer's own measurement, to its measurement of the
//! target (attitude and rate; the target is the LVLH origin, so its relative position is the
//! servicer's own) and, through the messages, to its neighbours: a message carries the sender's
//! own measured position and velocity. It is drawn afresh at every integrator step, the rate at
//! which the inner loop reads its sensors. The LVLH frame (orbit knowledge) is noise-free.
//!
//! The true mass and inertia stay physical: a draw with a mass factor ≤ 0, a non-positive
//! moment, or principal moments that break the triangle inequality `J₁ + J₂ ≥ J₃` is redrawn.
//! Initial conditions that the scenario validation rejects (a servicer drawn inside a keep-out
//! zone or within `r_CAS` of another one, a target rate above `ω_max`) are redrawn as well: the
//! campaign samples the distribution conditioned on a valid start, and each run records how
//! many redraws it took. How the draws are made is [`crate::mc`]'s business.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{Scenario, ScenarioError};

/// The largest fractional 1-σ accepted for the mass, inertia and scale-factor dispersions:
/// beyond it a normal draw is too often non-physical (a negative mass, a broken inertia) for
/// the redraw rule to describe a meaningful distribution.
pub const MAX_FRACTION_SIGMA: f64 = 0.3;

/// `[dispersion]`: every entry a 1-σ per axis (normal) unless marked; all default to 0.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DispersionSection {
    /// Servicer initial position, per LVLH axis (m). Default 0.
    pub initial_position_m: f64,
    /// Servicer initial velocity, per LVLH axis (m/s). Default 0.
    pub initial_velocity_mps: f64,
    /// Servicer initial attitude: a body-frame rotation vector, per axis (rad). Default 0.
    pub initial_attitude_rad: f64,
    /// Servicer initial body rate, per body axis (rad/s). Default 0.
    pub initial_angular_velocity_radps: f64,
    /// Target initial body rate `ω_d(0)`, per axis (rad/s). Default 0.
    pub target_angular_velocity_radps: f64,
    /// Target initial attitude: a body-frame rotation vector, per axis (rad). Default 0.
    pub target_attitude_rad: f64,
    /// True servicer mass, fraction of the nominal (1). Default 0.
    pub mass_fraction: f64,
    /// True servicer principal moments of inertia, fraction per axis (1). Default 0.
    pub inertia_fraction: f64,
    /// White noise on measured relative positions, per axis (m). Default 0.
    pub nav_position_m: f64,
    /// White noise on measured relative velocities, per axis (m/s). Default 0.
    pub nav_velocity_mps: f64,
    /// White noise on measured attitudes (own and target), per axis (rad). Default 0.
    pub nav_attitude_rad: f64,
    /// White noise on measured body rates (own and target), per axis (rad/s). Default 0.
    pub nav_angular_velocity_radps: f64,
    /// Force scale-factor error, per body axis (1). Default 0.
    pub actuator_force_scale: f64,
    /// Torque scale-factor error, per body axis (1). Default 0.
    pub actuator_torque_scale: f64,
    /// Actuator misalignment, **uniform** bound on the angle (rad). Default 0.
    pub actuator_misalignment_rad: f64,
    /// Obstacle centre jitter, per LVLH axis (m). Default 0.
    pub obstacle_center_m: f64,
}

impl DispersionSection {
    /// `(TOML field name, value)` of every entry, in file order.
    pub fn entries(&self) -> [(&'static str, f64); 16] {
        [
            ("initial_position_m", self.initial_position_m),
            ("initial_velocity_mps", self.initial_velocity_mps),
            ("initial_attitude_rad", self.initial_attitude_rad),
            (
                "initial_angular_velocity_radps",
                self.initial_angular_velocity_radps,
            ),
            (
                "target_angular_velocity_radps",
                self.target_angular_velocity_radps,
            ),
            ("target_attitude_rad", self.target_attitude_rad),
            ("mass_fraction", self.mass_fraction),
            ("inertia_fraction", self.inertia_fraction),
            ("nav_position_m", self.nav_position_m),
            ("nav_velocity_mps", self.nav_velocity_mps),
            ("nav_attitude_rad", self.nav_attitude_rad),
            (
                "nav_angular_velocity_radps",
                self.nav_angular_velocity_radps,
            ),
            ("actuator_force_scale", self.actuator_force_scale),
            ("actuator_torque_scale", self.actuator_torque_scale),
            ("actuator_misalignment_rad", self.actuator_misalignment_rad),
            ("obstacle_center_m", self.obstacle_center_m),
        ]
    }

    /// No entry is dispersed (the file describes exactly the nominal run).
    pub fn is_zero(&self) -> bool {
        self.entries().iter().all(|(_, v)| *v == 0.0)
    }

    /// Any navigation noise is on.
    pub fn has_navigation_noise(&self) -> bool {
        self.nav_position_m > 0.0
            || self.nav_velocity_mps > 0.0
            || self.nav_attitude_rad > 0.0
            || self.nav_angular_velocity_radps > 0.0
    }
}

/// Check every entry: finite and ≥ 0; fractions below [`MAX_FRACTION_SIGMA`]; the
/// misalignment bound at most π.
pub(super) fn check(d: &DispersionSection, file: &Path) -> Result<(), ScenarioError> {
    let err = |name: &str, v: f64, reason: String| ScenarioError::Invalid {
        file: file.to_path_buf(),
        field: format!("dispersion.{name}"),
        value: format!("{v:?}"),
        reason,
    };
    for (name, v) in d.entries() {
        if !(v.is_finite() && v >= 0.0) {
            return Err(err(
                name,
                v,
                "must be a finite number ≥ 0 (a 1-σ or a bound)".into(),
            ));
        }
    }
    for (name, v) in [
        ("mass_fraction", d.mass_fraction),
        ("inertia_fraction", d.inertia_fraction),
        ("actuator_force_scale", d.actuator_force_scale),
        ("actuator_torque_scale", d.actuator_torque_scale),
    ] {
        if v > MAX_FRACTION_SIGMA {
            return Err(err(
                name,
                v,
                format!(
                    "must be at most {MAX_FRACTION_SIGMA} (a fraction of the nominal value): wider normal draws are too often non-physical"
                ),
            ));
        }
    }
    if d.actuator_misalignment_rad > std::f64::consts::PI {
        return Err(err(
            "actuator_misalignment_rad",
            d.actuator_misalignment_rad,
            "must be at most π (it bounds a rotation angle)".into(),
        ));
    }
    Ok(())
}

impl Scenario {
    /// The validated `[dispersion]` section (all zero when the file has none).
    pub fn dispersion(&self) -> &DispersionSection {
        &self.file.dispersion
    }
}

//! `[corridor]`: approach corridors about the docking ports, and `[capture]`: the physical
//! envelope a docking mechanism needs to capture.
//!
//! ```toml
//! [corridor]                # off unless the section is present
//! half_angle_deg = 20.0     # cone half-angle about each port's axis
//! length_m = 0.5            # how far the corridor reaches beyond the port, along its axis
//! apex_offset_m = 0.1       # the apex lies this far behind the port
//! faces = 6                 # faces of the inscribed pyramid the MPC enforces
//!
//! [capture]                 # defaults: the tighter goal of the docking literature
//! lateral_m = 0.05          # position error across the port axis
//! axial_m = 0.05            # position error along it
//! closing_speed_mps = 0.02  # speed toward the target along the axis
//! attitude_deg = 1.0
//! rate_radps = 0.01
//! dwell_s = 1.0             # how long all of it must hold
//! ```
//!
//! With a corridor the target keep-out sphere (the holding radius) holds only outside it, so
//! a scenario may set `controller.holding_radius_min_m` above the ports' radius: the
//! servicers then stay clear of the target everywhere but in their own corridor, which must
//! reach out of that sphere. See `docs/design.md`, § Approach corridor and capture.

use serde::{Deserialize, Serialize};
use std::path::Path;

use super::ScenarioError;
use crate::control::CorridorSettings;

/// `[corridor]`: the approach corridor of every port.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CorridorSection {
    /// Cone half-angle `α` (deg). Default 20.
    pub half_angle_deg: f64,
    /// How far the corridor reaches beyond the port along its axis, `L` (m). Default 0.5.
    pub length_m: f64,
    /// How far behind the port the apex lies, `d_a` (m); the cone's radius at the port is
    /// `d_a tan α`. Default 0.1.
    pub apex_offset_m: f64,
    /// Faces of the pyramid inscribed in the cone that the MPC enforces (3 … 32). Default 6.
    pub faces: usize,
}

impl Default for CorridorSection {
    fn default() -> Self {
        Self {
            half_angle_deg: 20.0,
            length_m: 0.5,
            apex_offset_m: 0.1,
            faces: 6,
        }
    }
}

impl CorridorSection {
    /// The settings the controller uses.
    pub fn settings(&self) -> CorridorSettings {
        CorridorSettings {
            half_angle_rad: self.half_angle_deg.to_radians(),
            length_m: self.length_m,
            apex_offset_m: self.apex_offset_m,
            faces: self.faces,
        }
    }
}

/// `[capture]`: the envelope a servicer must hold, relative to its port, for `dwell_s`.
/// The ATV's contact figures (10 cm, 10 cm/s) are an outer bound; the defaults are tighter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CaptureSection {
    /// Position error across the port axis (m). Default 0.05.
    pub lateral_m: f64,
    /// Position error along the port axis (m). Default 0.05.
    pub axial_m: f64,
    /// Speed toward the target along the port axis (m/s). Default 0.02.
    pub closing_speed_mps: f64,
    /// Attitude error `‖Δφ‖` (deg). Default 1.
    pub attitude_deg: f64,
    /// Rate error `‖Δω‖` (rad/s). Default 0.01.
    pub rate_radps: f64,
    /// How long the whole envelope must hold (s). Default 1.
    pub dwell_s: f64,
}

impl Default for CaptureSection {
    fn default() -> Self {
        Self {
            lateral_m: 0.05,
            axial_m: 0.05,
            closing_speed_mps: 0.02,
            attitude_deg: 1.0,
            rate_radps: 0.01,
            dwell_s: 1.0,
        }
    }
}

impl CaptureSection {
    /// Whether every field is at its default (the section is then not written back).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }
}

fn invalid(file: &Path, field: &str, value: f64, reason: &str) -> ScenarioError {
    ScenarioError::Invalid {
        file: file.to_path_buf(),
        field: field.to_owned(),
        value: format!("{value:?}"),
        reason: reason.to_owned(),
    }
}

fn in_range(
    file: &Path,
    field: &str,
    v: f64,
    lo: f64,
    hi: f64,
    what: &str,
) -> Result<f64, ScenarioError> {
    if v.is_finite() && v > lo && v <= hi {
        Ok(v)
    } else {
        Err(invalid(
            file,
            field,
            v,
            &format!("must be a finite number in ({lo}, {hi}] {what}"),
        ))
    }
}

/// Check `[corridor]` (when present) and `[capture]`.
pub(super) fn check(
    corridor: Option<&CorridorSection>,
    capture: &CaptureSection,
    file: &Path,
) -> Result<(), ScenarioError> {
    if let Some(c) = corridor {
        in_range(
            file,
            "corridor.half_angle_deg",
            c.half_angle_deg,
            0.0,
            80.0,
            "deg",
        )?;
        in_range(file, "corridor.length_m", c.length_m, 0.0, 1.0e3, "m")?;
        if !(c.apex_offset_m.is_finite() && c.apex_offset_m >= 0.0 && c.apex_offset_m <= 1.0e3) {
            return Err(invalid(
                file,
                "corridor.apex_offset_m",
                c.apex_offset_m,
                "must be a finite number in [0, 1000] m",
            ));
        }
        if !(3..=32).contains(&c.faces) {
            return Err(ScenarioError::Invalid {
                file: file.to_path_buf(),
                field: "corridor.faces".to_owned(),
                value: c.faces.to_string(),
                reason: "must be in 3..=32".to_owned(),
            });
        }
    }
    in_range(
        file,
        "capture.lateral_m",
        capture.lateral_m,
        0.0,
        1.0e3,
        "m",
    )?;
    in_range(file, "capture.axial_m", capture.axial_m, 0.0, 1.0e3, "m")?;
    in_range(
        file,
        "capture.closing_speed_mps",
        capture.closing_speed_mps,
        0.0,
        1.0e3,
        "m/s",
    )?;
    in_range(
        file,
        "capture.attitude_deg",
        capture.attitude_deg,
        0.0,
        180.0,
        "deg",
    )?;
    in_range(
        file,
        "capture.rate_radps",
        capture.rate_radps,
        0.0,
        10.0,
        "rad/s",
    )?;
    if !(capture.dwell_s.is_finite() && capture.dwell_s >= 0.0 && capture.dwell_s <= 1.0e4) {
        return Err(invalid(
            file,
            "capture.dwell_s",
            capture.dwell_s,
            "must be a finite time in [0, 1e4] s",
        ));
    }
    Ok(())
}

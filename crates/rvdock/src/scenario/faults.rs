//! `[faults]`: flight faults injected into a run, and `[fdir]`: how the servicers detect and
//! ride through them (fault detection, isolation and recovery).
//!
//! ```toml
//! [[faults.actuator]]            # from start_s on, one body axis of one actuator is limited
//! servicer = 2                   # 1-based id
//! start_s = 10.0
//! actuator = "force"             # or "torque"
//! axis = "x"                     # body axis: "x", "y" or "z"
//! limit = 0.0                    # |u_axis| ≤ limit (N or N m); 0 = stuck at zero
//!
//! [faults.comms]                 # every neighbour message, on every link
//! loss_probability = 0.5         # each message is lost with this probability (seeded)
//! delay_steps = 5                # delivered this many MPC steps after it was sent
//! seed = 1
//! start_s = 0.0                  # active from start_s (default 0) …
//! end_s = 40.0                   # … until end_s (default: the end of the run)
//!
//! [[faults.stop_control]]        # the servicer's controller stops at start_s: no force, no
//! servicer = 3                   # torque, it drifts (its navigation and messages go on)
//! start_s = 10.0
//!
//! [[faults.navigation]]          # the servicer's own navigation (own state and target) fails
//! servicer = 1                   # during [start_s, end_s)
//! start_s = 5.0
//! end_s = 8.0
//! mode = "dropout"               # no measurement; or "nan": a measurement full of NaN
//!
//! [fdir]
//! max_dead_reckon_s = 10.0
//! drift_accel_tol_mps2 = 5e-4
//! drift_detect_s = 1.0
//! neighbour_silence_s = 2.0
//! ```
//!
//! The servicers are not told of any fault: they notice what they can from their own
//! measurements and messages, as [`FdirSection`] describes.

use serde::{Deserialize, Serialize};
use std::path::Path;

use super::ScenarioError;

/// Which actuator an [`ActuatorFault`] limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActuatorKind {
    /// The body force (N).
    Force,
    /// The body torque (N m).
    Torque,
}

/// A body axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    /// Body x.
    X,
    /// Body y.
    Y,
    /// Body z.
    Z,
}

impl Axis {
    /// 0, 1 or 2.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

/// `[[faults.actuator]]`: from `start_s` on, `|u_axis| ≤ limit` on the applied force or torque
/// of one servicer (after the nominal saturation). The controller is not told.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorFault {
    /// 1-based servicer id.
    pub servicer: usize,
    /// Onset (s).
    pub start_s: f64,
    /// Force or torque.
    pub actuator: ActuatorKind,
    /// Body axis.
    pub axis: Axis,
    /// The remaining authority on that axis (N or N m); 0: stuck at zero.
    pub limit: f64,
}

/// `[faults.comms]`: lost and delayed neighbour messages.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CommsFault {
    /// Probability that one message on one link is lost, drawn independently per message from
    /// a generator seeded with `seed`. Default 0.
    pub loss_probability: f64,
    /// Delivery delay in MPC steps. Default 0.
    pub delay_steps: usize,
    /// Seed of the loss draws. Default 0.
    pub seed: u64,
    /// Onset (s). Default 0.
    pub start_s: f64,
    /// End (s); `None`: the end of the run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub end_s: Option<f64>,
}

impl Default for CommsFault {
    fn default() -> Self {
        Self {
            loss_probability: 0.0,
            delay_steps: 0,
            seed: 0,
            start_s: 0.0,
            end_s: None,
        }
    }
}

/// `[[faults.stop_control]]`: the servicer's controller stops at `start_s` and it drifts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StopControlFault {
    /// 1-based servicer id.
    pub servicer: usize,
    /// Onset (s).
    pub start_s: f64,
}

/// What a navigation fault does to the measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NavFaultMode {
    /// No measurement at all.
    Dropout,
    /// A measurement whose every number is NaN (a corrupted navigation solution).
    Nan,
}

/// `[[faults.navigation]]`: the servicer's own navigation fails during `[start_s, end_s)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NavigationFault {
    /// 1-based servicer id.
    pub servicer: usize,
    /// Onset (s).
    pub start_s: f64,
    /// End (s), exclusive.
    pub end_s: f64,
    /// Dropout or NaN.
    pub mode: NavFaultMode,
}

/// `[faults]`. Empty by default.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FaultsSection {
    /// `[[faults.actuator]]`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub actuator: Vec<ActuatorFault>,
    /// `[faults.comms]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub comms: Option<CommsFault>,
    /// `[[faults.stop_control]]`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub stop_control: Vec<StopControlFault>,
    /// `[[faults.navigation]]`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub navigation: Vec<NavigationFault>,
}

impl FaultsSection {
    /// No fault at all.
    pub fn is_empty(&self) -> bool {
        self.actuator.is_empty()
            && self.comms.is_none()
            && self.stop_control.is_empty()
            && self.navigation.is_empty()
    }
}

/// `[fdir]`: the servicers' own fault handling. Every field has a default.
///
/// - **Navigation.** A measurement that is missing or not finite is never used: the servicer
///   dead-reckons its last valid one (its own translation by the CW model with the force it
///   commanded, its attitude by Euler's equations with the torque it commanded, the target by
///   its constant-rate prediction). After `max_dead_reckon_s` without a valid measurement it
///   stops commanding (zero force and torque, free drift, its MPC idle) until one returns.
/// - **Neighbours.** A message that is not finite is dropped. Without a new message the last
///   one is used, aged: the MPC propagates it forward by its age. A neighbour whose received
///   states are explained by free drift (a mean acceleration residual below
///   `drift_accel_tol_mps2` against the CW free motion) for `drift_detect_s` has stopped
///   converging to its port: it is then predicted by free drift from its last received state
///   instead of by its stabilized model, until its motion departs from free drift again. A
///   neighbour that sends nothing for `neighbour_silence_s` is predicted by free drift from
///   its last message until it is heard again.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FdirSection {
    /// Longest dead reckoning before the servicer stops commanding (s). Default 10.
    pub max_dead_reckon_s: f64,
    /// Free-drift residual threshold (m/s²). Default 5e-4.
    pub drift_accel_tol_mps2: f64,
    /// How long a neighbour must look like free drift to be predicted by it (s). Default 1.
    pub drift_detect_s: f64,
    /// How long a neighbour may send nothing before it is predicted by free drift from its
    /// last message (s). Default 2: twenty MPC periods, longer than the message ages that
    /// loss and delay alone produce in the fault scenarios.
    pub neighbour_silence_s: f64,
}

impl Default for FdirSection {
    fn default() -> Self {
        Self {
            max_dead_reckon_s: 10.0,
            drift_accel_tol_mps2: 5.0e-4,
            drift_detect_s: 1.0,
            neighbour_silence_s: 2.0,
        }
    }
}

/// The most MPC steps a message may be delayed (each link holds that many in flight).
pub const MAX_DELAY_STEPS: usize = 1000;
/// The most fault entries of each kind.
pub const MAX_FAULTS: usize = 256;

fn invalid(
    file: &Path,
    field: impl Into<String>,
    value: impl std::fmt::Debug,
    reason: impl Into<String>,
) -> ScenarioError {
    ScenarioError::Invalid {
        file: file.to_path_buf(),
        field: field.into(),
        value: format!("{value:?}"),
        reason: reason.into(),
    }
}

/// Check `[faults]` and `[fdir]` for a run of `servicers` servicers ending at `end_s`.
pub(super) fn validate(
    faults: &FaultsSection,
    fdir: &FdirSection,
    servicers: usize,
    end_s: f64,
    file: &Path,
) -> Result<(), ScenarioError> {
    let id = |field: String, v: usize| {
        if (1..=servicers).contains(&v) {
            Ok(())
        } else {
            Err(invalid(
                file,
                field,
                v,
                format!("must name a servicer by its 1-based id, 1..={servicers}"),
            ))
        }
    };
    let onset = |field: String, v: f64| {
        if !(v.is_finite() && v >= 0.0) {
            Err(invalid(file, field, v, "must be a finite time ≥ 0 (s)"))
        } else if v >= end_s {
            Err(invalid(
                file,
                field,
                v,
                format!(
                    "is not before the end of the run (t = {end_s} s): the fault would never act"
                ),
            ))
        } else {
            Ok(())
        }
    };
    for (name, n) in [
        ("faults.actuator", faults.actuator.len()),
        ("faults.stop_control", faults.stop_control.len()),
        ("faults.navigation", faults.navigation.len()),
    ] {
        if n > MAX_FAULTS {
            return Err(invalid(
                file,
                name,
                n,
                format!("at most {MAX_FAULTS} entries"),
            ));
        }
    }
    for (k, a) in faults.actuator.iter().enumerate() {
        let f = |n: &str| format!("faults.actuator[{k}].{n}");
        id(f("servicer"), a.servicer)?;
        onset(f("start_s"), a.start_s)?;
        if !(a.limit.is_finite() && a.limit >= 0.0) {
            return Err(invalid(
                file,
                f("limit"),
                a.limit,
                "must be a finite number ≥ 0 (N or N m; 0 = stuck at zero)",
            ));
        }
    }
    if let Some(c) = &faults.comms {
        let p = c.loss_probability;
        if !(p.is_finite() && (0.0..=1.0).contains(&p)) {
            return Err(invalid(
                file,
                "faults.comms.loss_probability",
                p,
                "must be a probability in [0, 1]",
            ));
        }
        if c.delay_steps > MAX_DELAY_STEPS {
            return Err(invalid(
                file,
                "faults.comms.delay_steps",
                c.delay_steps,
                format!("must be at most {MAX_DELAY_STEPS} MPC steps"),
            ));
        }
        if c.seed > i64::MAX as u64 {
            return Err(invalid(
                file,
                "faults.comms.seed",
                c.seed,
                "must be at most 2^63 − 1 (a TOML integer)",
            ));
        }
        onset("faults.comms.start_s".into(), c.start_s)?;
        if let Some(e) = c.end_s {
            if !(e.is_finite() && e > c.start_s) {
                return Err(invalid(
                    file,
                    "faults.comms.end_s",
                    e,
                    format!(
                        "must be a finite time after faults.comms.start_s = {}",
                        c.start_s
                    ),
                ));
            }
        }
    }
    for (k, s) in faults.stop_control.iter().enumerate() {
        id(format!("faults.stop_control[{k}].servicer"), s.servicer)?;
        onset(format!("faults.stop_control[{k}].start_s"), s.start_s)?;
    }
    for (k, n) in faults.navigation.iter().enumerate() {
        let f = |x: &str| format!("faults.navigation[{k}].{x}");
        id(f("servicer"), n.servicer)?;
        onset(f("start_s"), n.start_s)?;
        if !(n.end_s.is_finite() && n.end_s > n.start_s) {
            return Err(invalid(
                file,
                f("end_s"),
                n.end_s,
                format!("must be a finite time after start_s = {}", n.start_s),
            ));
        }
    }
    if !(fdir.max_dead_reckon_s.is_finite() && (0.0..=1.0e4).contains(&fdir.max_dead_reckon_s)) {
        return Err(invalid(
            file,
            "fdir.max_dead_reckon_s",
            fdir.max_dead_reckon_s,
            "must be a finite time in [0, 1e4] s",
        ));
    }
    if !(fdir.drift_accel_tol_mps2.is_finite()
        && fdir.drift_accel_tol_mps2 > 0.0
        && fdir.drift_accel_tol_mps2 <= 1.0e3)
    {
        return Err(invalid(
            file,
            "fdir.drift_accel_tol_mps2",
            fdir.drift_accel_tol_mps2,
            "must be a finite number in (0, 1e3] m/s²",
        ));
    }
    if !(fdir.drift_detect_s.is_finite()
        && fdir.drift_detect_s > 0.0
        && fdir.drift_detect_s <= 1.0e4)
    {
        return Err(invalid(
            file,
            "fdir.drift_detect_s",
            fdir.drift_detect_s,
            "must be a finite time in (0, 1e4] s",
        ));
    }
    if !(fdir.neighbour_silence_s.is_finite()
        && fdir.neighbour_silence_s > 0.0
        && fdir.neighbour_silence_s <= 1.0e4)
    {
        return Err(invalid(
            file,
            "fdir.neighbour_silence_s",
            fdir.neighbour_silence_s,
            "must be a finite time in (0, 1e4] s",
        ));
    }
    Ok(())
}

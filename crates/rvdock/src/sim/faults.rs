//! Flight faults in the loop (scenario `[faults]`, see [`crate::scenario::FaultsSection`]) and
//! their record in `summary.json`.
//!
//! The simulator injects each fault where it physically acts and tells no controller about
//! it: a limited actuator axis clips the applied force or torque after the nominal
//! saturation; a navigation fault replaces the measurement with nothing (dropout) or with NaN;
//! a lost or delayed message changes what arrives in a servicer's neighbour slots; a stopped
//! controller applies no force and no torque. What the servicers make of it is their own
//! affair ([`crate::control::nav`], [`crate::control::NeighbourTracker`]).
//!
//! Message loss draws come from one SplitMix64 generator seeded with `faults.comms.seed`, in a
//! fixed order (MPC step, then receiver, then sender), so a run is reproducible.

use nalgebra::{Rotation3, Vector3};
use serde::Serialize;
use std::collections::VecDeque;

use crate::control::nav::{Measurement, NavStatus};
use crate::control::{NeighbourState, TrackerEvent};
use crate::scenario::{ActuatorKind, FaultsSection, NavFaultMode, Scenario};

/// The most events kept in the summary; later ones are only counted.
pub const MAX_EVENTS: usize = 10_000;

/// One thing that happened.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaultEvent {
    /// Time (s).
    pub t_s: f64,
    /// The servicer it concerns (1-based; for a neighbour event, the observer; 0 for a
    /// comms fault, which concerns every link).
    pub servicer: usize,
    /// What: `actuator_fault`, `control_stopped`, `nav_fault_start`, `nav_fault_end`,
    /// `nav_dead_reckoning`, `nav_measurement_rejected`, `nav_lost`, `nav_recovered`,
    /// `comms_fault_start`, `comms_fault_end`, `neighbour_drift_detected`,
    /// `neighbour_drift_cleared`, `nonfinite_command_blocked`.
    pub kind: &'static str,
    /// A sentence for people.
    pub detail: String,
}

/// Neighbour-message figures over all links.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct MessageStats {
    /// Messages sent while a comms fault was active.
    pub sent: u64,
    /// Of those, lost.
    pub lost: u64,
    /// Of those, delivered (some may still be in flight at the end).
    pub delivered: u64,
    /// Messages the receivers dropped as non-finite.
    pub rejected_nonfinite: u64,
    /// The oldest neighbour state any MPC predicted from (s).
    pub max_age_used_s: f64,
}

/// Navigation-guard figures, in integrator steps over all servicers.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct NavStats {
    /// Steps whose measurement was missing and the estimate dead-reckoned.
    pub dead_reckoned_steps: u64,
    /// Steps whose measurement held a non-finite number and was discarded.
    pub rejected_steps: u64,
    /// Steps with no valid estimate (zero command).
    pub lost_steps: u64,
}

/// `summary.json` → `faults`.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct FaultReport {
    /// Whether the scenario injected any fault.
    pub injected: bool,
    /// What happened, in time order (at most [`MAX_EVENTS`]).
    pub events: Vec<FaultEvent>,
    /// Events beyond [`MAX_EVENTS`], counted only.
    pub events_dropped: u64,
    /// Neighbour messages.
    pub messages: MessageStats,
    /// Navigation guard.
    pub nav: NavStats,
    /// Integrator steps where an actuator fault clipped the applied input.
    pub actuator_clipped_steps: u64,
    /// Commands with a non-finite number, replaced by zero before the plant (integrator steps).
    pub nonfinite_commands_blocked: u64,
    /// Times some servicer started predicting a neighbour by free drift.
    pub drift_detections: u64,
    /// Per servicer (1-based id order): when its controller stopped, if it did (s).
    pub control_stopped_at_s: Vec<Option<f64>>,
}

/// SplitMix64 (Steele, Lea & Flood 2014): small, fast, and good enough for loss draws.
#[derive(Debug, Clone)]
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The run-time state of the faults of one run.
#[derive(Debug)]
pub(crate) struct Faults {
    plan: FaultsSection,
    ns: usize,
    mpc_dt_s: f64,
    end_s: f64,
    rng: SplitMix64,
    /// Per link `i * ns + j` (receiver i, sender j): (deliver step, send step, message).
    links: Vec<VecDeque<(usize, usize, NeighbourState)>>,
    comms_was_active: bool,
    nav_was: Vec<Option<NavFaultMode>>,
    nav_status_was: Vec<NavStatus>,
    actuator_logged: Vec<bool>,
    blocked_was: Vec<bool>,
    pub(crate) report: FaultReport,
}

fn nan_measurement(m: &Measurement) -> Measurement {
    let (mut own, mut view) = *m;
    let nan3 = Vector3::from_element(f64::NAN);
    let nan_r = Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_element(f64::NAN));
    own.position_m = nan3;
    own.velocity_mps = nan3;
    own.attitude = nan_r;
    own.angular_velocity_radps = nan3;
    view.attitude = nan_r;
    view.angular_velocity_radps = nan3;
    (own, view)
}

impl Faults {
    pub(crate) fn new(sc: &Scenario) -> Self {
        let ns = sc.servicers.len();
        let plan = sc.faults.clone();
        let seed = plan.comms.as_ref().map_or(0, |c| c.seed);
        Self {
            ns,
            mpc_dt_s: sc.sim.mpc_dt_s,
            end_s: sc.sim.mpc_steps as f64 * sc.sim.mpc_dt_s,
            rng: SplitMix64(seed),
            links: (0..ns * ns).map(|_| VecDeque::new()).collect(),
            comms_was_active: false,
            nav_was: vec![None; ns],
            nav_status_was: vec![NavStatus::Measured; ns],
            actuator_logged: vec![false; plan.actuator.len()],
            blocked_was: vec![false; ns],
            report: FaultReport {
                injected: !plan.is_empty(),
                control_stopped_at_s: vec![None; ns],
                ..Default::default()
            },
            plan,
        }
    }

    fn event(&mut self, t_s: f64, servicer: usize, kind: &'static str, detail: String) {
        if self.report.events.len() < MAX_EVENTS {
            self.report.events.push(FaultEvent {
                t_s,
                servicer,
                kind,
                detail,
            });
        } else {
            self.report.events_dropped += 1;
        }
    }

    /// Whether servicer `i` (0-based) still controls at `t`; logs the stop once.
    pub(crate) fn controlling(&mut self, i: usize, t: f64) -> bool {
        let stop = self
            .plan
            .stop_control
            .iter()
            .filter(|s| s.servicer == i + 1 && t >= s.start_s - 1e-9)
            .map(|s| s.start_s)
            .fold(None, |a: Option<f64>, b| Some(a.map_or(b, |a| a.min(b))));
        match stop {
            None => true,
            Some(t0) => {
                if self.report.control_stopped_at_s[i].is_none() {
                    self.report.control_stopped_at_s[i] = Some(t0);
                    self.event(
                        t,
                        i + 1,
                        "control_stopped",
                        format!(
                            "servicer {}'s controller stopped: no force, no torque, it drifts",
                            i + 1
                        ),
                    );
                }
                false
            }
        }
    }

    fn nav_mode(&self, i: usize, t: f64) -> Option<NavFaultMode> {
        self.plan
            .navigation
            .iter()
            .find(|n| n.servicer == i + 1 && t >= n.start_s - 1e-9 && t < n.end_s - 1e-9)
            .map(|n| n.mode)
    }

    /// What servicer `i`'s navigation delivers at `t` instead of the true `m`.
    pub(crate) fn measure(&mut self, i: usize, t: f64, m: Measurement) -> Option<Measurement> {
        let mode = self.nav_mode(i, t);
        if mode != self.nav_was[i] {
            let (kind, detail) = match mode {
                Some(NavFaultMode::Dropout) => ("nav_fault_start", "navigation dropout".to_owned()),
                Some(NavFaultMode::Nan) => (
                    "nav_fault_start",
                    "navigation delivers NaN measurements".to_owned(),
                ),
                None => ("nav_fault_end", "navigation back".to_owned()),
            };
            self.event(t, i + 1, kind, detail);
            self.nav_was[i] = mode;
        }
        match mode {
            None => Some(m),
            Some(NavFaultMode::Dropout) => None,
            Some(NavFaultMode::Nan) => Some(nan_measurement(&m)),
        }
    }

    /// Count one integrator step's navigation status of servicer `i`, logging changes.
    pub(crate) fn nav_status(&mut self, i: usize, t: f64, s: NavStatus) {
        match s {
            NavStatus::Measured => {}
            NavStatus::DeadReckoned => self.report.nav.dead_reckoned_steps += 1,
            NavStatus::Rejected => self.report.nav.rejected_steps += 1,
            NavStatus::Lost => self.report.nav.lost_steps += 1,
        }
        if s != self.nav_status_was[i] {
            let (kind, detail) = match s {
                NavStatus::Measured => ("nav_recovered", "valid measurements again"),
                NavStatus::DeadReckoned => (
                    "nav_dead_reckoning",
                    "no measurement: dead-reckoning the last valid one",
                ),
                NavStatus::Rejected => (
                    "nav_measurement_rejected",
                    "non-finite measurement discarded: dead-reckoning the last valid one",
                ),
                NavStatus::Lost => ("nav_lost", "no valid estimate: zero command, MPC idle"),
            };
            self.event(t, i + 1, kind, detail.to_owned());
            self.nav_status_was[i] = s;
        }
    }

    /// The applied input of servicer `i` at `t` under its active actuator faults; `true` if
    /// one clipped something. (No record: see [`Faults::actuate`].)
    pub(crate) fn clip(
        &self,
        i: usize,
        t: f64,
        force: &mut Vector3<f64>,
        torque: &mut Vector3<f64>,
    ) -> bool {
        let mut clipped = false;
        for a in &self.plan.actuator {
            if a.servicer != i + 1 || t < a.start_s - 1e-9 {
                continue;
            }
            let u = match a.actuator {
                ActuatorKind::Force => &mut *force,
                ActuatorKind::Torque => &mut *torque,
            };
            let ax = a.axis.index();
            let c = u[ax].clamp(-a.limit, a.limit);
            if c != u[ax] {
                clipped = true;
                u[ax] = c;
            }
        }
        clipped
    }

    /// Apply the active actuator faults of servicer `i` to the applied input, logging each
    /// onset and counting the clipped steps; `true` if one clipped something.
    pub(crate) fn actuate(
        &mut self,
        i: usize,
        t: f64,
        force: &mut Vector3<f64>,
        torque: &mut Vector3<f64>,
    ) -> bool {
        for k in 0..self.plan.actuator.len() {
            let a = self.plan.actuator[k].clone();
            if a.servicer != i + 1 || t < a.start_s - 1e-9 {
                continue;
            }
            if !self.actuator_logged[k] {
                self.actuator_logged[k] = true;
                let (what, unit) = match a.actuator {
                    ActuatorKind::Force => ("force", "N"),
                    ActuatorKind::Torque => ("torque", "N m"),
                };
                let detail = if a.limit == 0.0 {
                    format!(
                        "body {what} axis {} stuck at zero",
                        ["x", "y", "z"][a.axis.index()]
                    )
                } else {
                    format!(
                        "body {what} axis {} limited to {} {unit}",
                        ["x", "y", "z"][a.axis.index()],
                        a.limit
                    )
                };
                self.event(t, i + 1, "actuator_fault", detail);
            }
        }
        let clipped = self.clip(i, t, force, torque);
        if clipped {
            self.report.actuator_clipped_steps += 1;
        }
        clipped
    }

    /// Record that servicer `i`'s command at `t` was not finite (or was, after not being).
    pub(crate) fn command_blocked(&mut self, i: usize, t: f64, blocked: bool) {
        if blocked {
            self.report.nonfinite_commands_blocked += 1;
            if !self.blocked_was[i] {
                self.event(
                    t,
                    i + 1,
                    "nonfinite_command_blocked",
                    "a command with a non-finite number was replaced by zero before the plant"
                        .to_owned(),
                );
            }
        }
        self.blocked_was[i] = blocked;
    }

    /// A neighbour tracker of `observer` (0-based) changed its mind about `neighbour` (0-based).
    pub(crate) fn tracker_event(
        &mut self,
        t: f64,
        observer: usize,
        neighbour: usize,
        e: TrackerEvent,
    ) {
        let (kind, detail) = match e {
            TrackerEvent::DriftDetected => {
                self.report.drift_detections += 1;
                (
                    "neighbour_drift_detected",
                    format!(
                        "servicer {} sees servicer {} drifting: predicts it by free drift",
                        observer + 1,
                        neighbour + 1
                    ),
                )
            }
            TrackerEvent::DriftCleared => (
                "neighbour_drift_cleared",
                format!(
                    "servicer {} sees servicer {} thrusting again: back to its stabilized model",
                    observer + 1,
                    neighbour + 1
                ),
            ),
        };
        self.event(t, observer + 1, kind, detail);
    }

    /// Note the age of a neighbour state an MPC used.
    pub(crate) fn age_used(&mut self, age_s: f64) {
        if age_s > self.report.messages.max_age_used_s {
            self.report.messages.max_age_used_s = age_s;
        }
    }

    /// Deliver this MPC step's messages: `sent[j]` is servicer j's; `inbox[i]` receives, in
    /// slot order (other servicers by id), what arrived at `i` (`None`: nothing).
    pub(crate) fn exchange(
        &mut self,
        step: usize,
        t: f64,
        sent: &[NeighbourState],
        inbox: &mut [Vec<Option<NeighbourState>>],
    ) {
        let ns = self.ns;
        let active =
            self.plan.comms.as_ref().filter(|c| {
                t >= c.start_s - 1e-9 && t < c.end_s.unwrap_or(self.end_s + 1.0) - 1e-9
            });
        let (p, delay) = active.map_or((0.0, 0), |c| (c.loss_probability, c.delay_steps));
        let is_active = active.is_some();
        if is_active != self.comms_was_active {
            let detail = if is_active {
                format!(
                    "neighbour messages lost with probability {p}, delayed by {delay} MPC steps ({} s)",
                    delay as f64 * self.mpc_dt_s
                )
            } else {
                "neighbour messages nominal again".to_owned()
            };
            let kind = if is_active {
                "comms_fault_start"
            } else {
                "comms_fault_end"
            };
            self.event(t, 0, kind, detail);
            self.comms_was_active = is_active;
        }
        for i in 0..ns {
            let mut k = 0;
            for j in 0..ns {
                if j == i {
                    continue;
                }
                let link = &mut self.links[i * ns + j];
                if !is_active {
                    link.clear();
                    inbox[i][k] = Some(sent[j]);
                } else {
                    self.report.messages.sent += 1;
                    if self.rng.next_f64() < p {
                        self.report.messages.lost += 1;
                    } else {
                        self.report.messages.delivered += 1;
                        link.push_back((step + delay, step, sent[j]));
                    }
                    let mut newest = None;
                    while link.front().is_some_and(|(d, _, _)| *d <= step) {
                        newest = link.pop_front();
                    }
                    inbox[i][k] = newest.map(|(_, s, m)| NeighbourState {
                        age_s: (step - s) as f64 * self.mpc_dt_s,
                        ..m
                    });
                }
                k += 1;
            }
        }
    }

    /// The label of the fault acting on servicer `i` at `t` for `trajectory.csv`.
    pub(crate) fn label(&self, i: usize, t: f64) -> &'static str {
        if self.report.control_stopped_at_s[i].is_some_and(|t0| t >= t0 - 1e-9) {
            return "stopped";
        }
        match self.nav_mode(i, t) {
            Some(NavFaultMode::Dropout) => return "nav_dropout",
            Some(NavFaultMode::Nan) => return "nav_nan",
            None => {}
        }
        if self
            .plan
            .actuator
            .iter()
            .any(|a| a.servicer == i + 1 && t >= a.start_s - 1e-9)
        {
            return "actuator";
        }
        if self.comms_was_active {
            return "comms";
        }
        "none"
    }
}

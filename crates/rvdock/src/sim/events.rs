//! The event log of a run: what the injected faults did and what the servicers made of them,
//! for `summary.json` → `faults`.
//!
//! The plant's effects ([`crate::plant`]: actuator chain, sensor chain, comms link) and the
//! simulation's stages write into one [`EventLog`]: time-ordered events, and the counters of
//! [`FaultReport`]. No servicer reads it.

use serde::Serialize;

/// The most events kept in the summary; later ones are only counted.
pub const MAX_EVENTS: usize = 10_000;

/// What happened.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// An actuator fault began.
    ActuatorFault,
    /// A servicer's controller stopped.
    ControlStopped,
    /// A navigation fault began.
    NavFaultStart,
    /// A navigation fault ended.
    NavFaultEnd,
    /// A servicer dead-reckons (no measurement).
    NavDeadReckoning,
    /// A servicer discarded a non-finite measurement.
    NavMeasurementRejected,
    /// A servicer has no valid estimate.
    NavLost,
    /// A servicer has valid measurements again.
    NavRecovered,
    /// The comms fault window opened.
    CommsFaultStart,
    /// The comms fault window closed.
    CommsFaultEnd,
    /// A servicer judged a neighbour to be drifting.
    NeighbourDriftDetected,
    /// A servicer judged a drifting neighbour to thrust again.
    NeighbourDriftCleared,
    /// A servicer has heard nothing from a neighbour for too long.
    NeighbourSilent,
    /// A servicer hears a silent neighbour again.
    NeighbourHeard,
    /// A non-finite command was replaced by zero before the plant.
    NonfiniteCommandBlocked,
}

impl EventKind {
    /// The name written to `summary.json`.
    pub fn as_str(self) -> &'static str {
        match self {
            EventKind::ActuatorFault => "actuator_fault",
            EventKind::ControlStopped => "control_stopped",
            EventKind::NavFaultStart => "nav_fault_start",
            EventKind::NavFaultEnd => "nav_fault_end",
            EventKind::NavDeadReckoning => "nav_dead_reckoning",
            EventKind::NavMeasurementRejected => "nav_measurement_rejected",
            EventKind::NavLost => "nav_lost",
            EventKind::NavRecovered => "nav_recovered",
            EventKind::CommsFaultStart => "comms_fault_start",
            EventKind::CommsFaultEnd => "comms_fault_end",
            EventKind::NeighbourDriftDetected => "neighbour_drift_detected",
            EventKind::NeighbourDriftCleared => "neighbour_drift_cleared",
            EventKind::NeighbourSilent => "neighbour_silent",
            EventKind::NeighbourHeard => "neighbour_heard",
            EventKind::NonfiniteCommandBlocked => "nonfinite_command_blocked",
        }
    }
}

/// One thing that happened.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaultEvent {
    /// Time (s).
    pub t_s: f64,
    /// The servicer it concerns (1-based; for a neighbour event, the observer; 0 for a
    /// comms fault, which concerns every link).
    pub servicer: usize,
    /// What.
    pub kind: EventKind,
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

/// The event log of one run: a [`FaultReport`] being filled.
#[derive(Debug, Clone, Default)]
pub struct EventLog {
    /// The report so far; its counters are public to the plant's effects.
    pub counts: FaultReport,
}

impl EventLog {
    /// An empty log for `servicers` servicers; `injected`: the scenario injects faults.
    pub fn new(servicers: usize, injected: bool) -> Self {
        Self {
            counts: FaultReport {
                injected,
                control_stopped_at_s: vec![None; servicers],
                ..Default::default()
            },
        }
    }

    /// Record one event (only counted beyond [`MAX_EVENTS`]).
    pub fn push(&mut self, t_s: f64, servicer: usize, kind: EventKind, detail: String) {
        let r = &mut self.counts;
        if r.events.len() < MAX_EVENTS {
            r.events.push(FaultEvent {
                t_s,
                servicer,
                kind,
                detail,
            });
        } else {
            r.events_dropped += 1;
        }
    }

    /// The events so far.
    pub fn events(&self) -> &[FaultEvent] {
        &self.counts.events
    }

    /// The finished report.
    pub fn into_report(self) -> FaultReport {
        self.counts
    }
}

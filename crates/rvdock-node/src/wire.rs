//! The wire format: key expressions and the CBOR messages on them (`docs/nodes.md`).
//!
//! Every message is one CBOR map (RFC 8949) encoded with serde: field names as text keys,
//! numbers as CBOR integers or floats (a float is written in the shortest of half, single or
//! double precision that holds its value exactly, so every `f64` arrives bit for bit). Every
//! message carries the schema version `v` ([`SCHEMA_VERSION`]), the run id `run` and the
//! servicer id `id` (0 on the clock). A receiver ignores keys it does not know; a change that
//! an older receiver could not ignore raises `v`.
//!
//! [`decode`] is the only way in: it bounds the size, checks the version, the run and the id
//! the key expression names, and turns every failure into a [`Reject`], never a panic.

use nalgebra::Vector3;
use serde::{de::DeserializeOwned, Deserialize, Serialize};

use rvdock::agent::{Measurements, MpcReport, MpcState, NavStatus};
use rvdock::control::{MpcOutcome, MpcStatus, NeighbourState, TrackerEvent};
use rvdock::qp::{QpOutcome, QpStatus};
use rvdock::sim::ControlMode;

/// The schema version of every message.
pub const SCHEMA_VERSION: u16 = 2;

/// The largest payload accepted (bytes); a measurement is about 700.
pub const MAX_MESSAGE_BYTES: usize = 16 * 1024;

/// Whether `run` may name a run: 1 to 64 of `A–Z a–z 0–9 _ -` (one key-expression chunk with
/// no wildcard).
pub fn valid_run_id(run: &str) -> bool {
    !run.is_empty()
        && run.len() <= 64
        && run
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
}

/// The kinds of per-servicer messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Topic {
    /// Plant → servicer: the tick's measurements ([`MeasMsg`]).
    Meas,
    /// Servicer → plant: its command and MPC report ([`CmdMsg`]).
    Cmd,
    /// Servicer → neighbours (and the plant): its state message ([`StateMsg`]).
    State,
}

impl Topic {
    fn as_str(self) -> &'static str {
        match self {
            Topic::Meas => "meas",
            Topic::Cmd => "cmd",
            Topic::State => "state",
        }
    }
}

/// `rvdock/<run>/servicer/<id>/<topic>`.
pub fn key(run: &str, id: u32, topic: Topic) -> String {
    format!("rvdock/{run}/servicer/{id}/{}", topic.as_str())
}

/// `rvdock/<run>/servicer/*/<topic>`: that topic of every servicer.
pub fn key_all(run: &str, topic: Topic) -> String {
    format!("rvdock/{run}/servicer/*/{}", topic.as_str())
}

/// `rvdock/<run>/clock`.
pub fn clock_key(run: &str) -> String {
    format!("rvdock/{run}/clock")
}

/// `rvdock/<run>/servicer/<id>/alive`: the liveliness token of a servicer's process.
pub fn alive_key(run: &str, id: u32) -> String {
    format!("rvdock/{run}/servicer/{id}/alive")
}

/// `rvdock/<run>/servicer/*/alive`.
pub fn alive_key_all(run: &str) -> String {
    format!("rvdock/{run}/servicer/*/alive")
}

/// The servicer id a per-servicer key names (`None`: not a key of `run`).
pub fn id_of_key(run: &str, key: &str) -> Option<u32> {
    let rest = key.strip_prefix("rvdock/")?.strip_prefix(run)?;
    let rest = rest.strip_prefix("/servicer/")?;
    let (id, _topic) = rest.split_once('/')?;
    id.parse().ok()
}

/// A 3-vector on the wire.
pub type V3 = [f64; 3];

fn v3(v: &Vector3<f64>) -> V3 {
    [v.x, v.y, v.z]
}

fn vec3(v: &V3) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

/// What the actuators applied over the previous integrator step (after saturation), in the
/// body frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Applied {
    /// Body force (N).
    pub force_body_n: V3,
    /// Body torque (N m).
    pub torque_body_nm: V3,
}

/// Plant → servicer `id`, on `…/servicer/<id>/meas`, once per control tick.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeasMsg {
    /// Schema version.
    pub v: u16,
    /// Run id.
    pub run: String,
    /// The servicer it is for (1-based).
    pub id: u32,
    /// Integrator steps taken before this tick.
    pub tick: u64,
    /// Simulated time of the tick (s).
    pub t_s: f64,
    /// The integrator step (s).
    pub dt_s: f64,
    /// The MPC runs at this tick.
    pub mpc_tick: bool,
    /// The state messages are exchanged at this tick (an MPC tick with control on).
    pub exchange: bool,
    /// The last tick of the run.
    pub last: bool,
    /// What the simulation asks of the servicer.
    pub mode: ControlMode,
    /// Whether the servicer's sensors deliver at this tick (`measurements` is meaningful).
    pub listen: bool,
    /// What its sensors delivered (the core's `Measurements`, every field optional).
    pub measurements: Measurements,
    /// What its actuators applied over the previous step (`None` at the first tick).
    pub applied: Option<Applied>,
    /// The servicers the plant hears from (lockstep: whose state messages to wait for).
    pub peers: Vec<u32>,
}

/// A neighbour's relative state as broadcast.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StateBody {
    /// `r` in LVLH (m).
    pub position_m: V3,
    /// `ṙ` in LVLH (m/s).
    pub velocity_mps: V3,
    /// Its docking port `p` (m, target body).
    pub docking_port_m: V3,
    /// The point of the target body it tracks now (m): `p`, a corridor waypoint or an
    /// intercept point.
    pub aim_m: V3,
}

/// Servicer `id` → everyone, on `…/servicer/<id>/state`, at every MPC tick with control.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StateMsg {
    /// Schema version.
    pub v: u16,
    /// Run id.
    pub run: String,
    /// The sender (1-based).
    pub id: u32,
    /// The tick whose measurement it was estimated from.
    pub tick: u64,
    /// Its time (s): the receiver ages it from here.
    pub t_s: f64,
    /// The sender's navigation status.
    pub nav: WireNav,
    /// Its estimate (`None` while its navigation is lost).
    pub state: Option<StateBody>,
}

impl StateMsg {
    /// As the core's neighbour state, fresh (age 0).
    pub fn neighbour_state(&self) -> Option<NeighbourState> {
        self.state.map(|s| {
            NeighbourState::new(
                vec3(&s.position_m),
                vec3(&s.velocity_mps),
                vec3(&s.docking_port_m),
            )
            .aiming_at(vec3(&s.aim_m))
        })
    }

    /// The state body of a core neighbour state.
    pub fn body(m: &NeighbourState) -> StateBody {
        StateBody {
            position_m: v3(&m.position_m),
            velocity_mps: v3(&m.velocity_mps),
            docking_port_m: v3(&m.docking_port_m),
            aim_m: v3(&m.aim_m),
        }
    }
}

/// A navigation status on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WireNav {
    /// A valid measurement.
    Measured,
    /// Dead reckoning over a missing one.
    DeadReckoned,
    /// Dead reckoning over a non-finite one.
    Rejected,
    /// No estimate.
    Lost,
}

impl From<NavStatus> for WireNav {
    fn from(s: NavStatus) -> Self {
        match s {
            NavStatus::Measured => WireNav::Measured,
            NavStatus::DeadReckoned => WireNav::DeadReckoned,
            NavStatus::Rejected => WireNav::Rejected,
            NavStatus::Lost => WireNav::Lost,
        }
    }
}

impl From<WireNav> for NavStatus {
    fn from(s: WireNav) -> Self {
        match s {
            WireNav::Measured => NavStatus::Measured,
            WireNav::DeadReckoned => NavStatus::DeadReckoned,
            WireNav::Rejected => NavStatus::Rejected,
            WireNav::Lost => NavStatus::Lost,
        }
    }
}

/// What the MPC tick did, on the wire (the names of `trajectory.csv`'s `mpc_status`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WireMpcState {
    /// Planned: the QP was solved.
    Solved,
    /// Planned: the reference solver solved it.
    SolvedReference,
    /// Planned: the QP failed, the shifted plan is used.
    FallbackShifted,
    /// Planned: the QP failed, no plan was left.
    FallbackZero,
    /// Control is off.
    None,
    /// Its controller has stopped.
    Stopped,
    /// No navigation estimate.
    NavLost,
}

impl From<MpcState> for WireMpcState {
    fn from(s: MpcState) -> Self {
        match s {
            MpcState::Planned(MpcStatus::Solved) => Self::Solved,
            MpcState::Planned(MpcStatus::SolvedReference) => Self::SolvedReference,
            MpcState::Planned(MpcStatus::FallbackShifted) => Self::FallbackShifted,
            MpcState::Planned(MpcStatus::FallbackZero) => Self::FallbackZero,
            MpcState::Off => Self::None,
            MpcState::Stopped => Self::Stopped,
            MpcState::NavLost => Self::NavLost,
        }
    }
}

impl From<WireMpcState> for MpcState {
    fn from(s: WireMpcState) -> Self {
        match s {
            WireMpcState::Solved => MpcState::Planned(MpcStatus::Solved),
            WireMpcState::SolvedReference => MpcState::Planned(MpcStatus::SolvedReference),
            WireMpcState::FallbackShifted => MpcState::Planned(MpcStatus::FallbackShifted),
            WireMpcState::FallbackZero => MpcState::Planned(MpcStatus::FallbackZero),
            WireMpcState::None => MpcState::Off,
            WireMpcState::Stopped => MpcState::Stopped,
            WireMpcState::NavLost => MpcState::NavLost,
        }
    }
}

fn mpc_status(s: WireMpcState) -> Option<MpcStatus> {
    match MpcState::from(s) {
        MpcState::Planned(p) => Some(p),
        _ => None,
    }
}

/// How a QP solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WireQpStatus {
    /// Solved.
    Solved,
    /// Iteration cap reached.
    MaxIterations,
    /// Infeasible hard rows.
    Infeasible,
    /// Non-finite data or a broken factorization.
    NumericalError,
}

impl From<QpStatus> for WireQpStatus {
    fn from(s: QpStatus) -> Self {
        match s {
            QpStatus::Solved => Self::Solved,
            QpStatus::MaxIterations => Self::MaxIterations,
            QpStatus::Infeasible => Self::Infeasible,
            QpStatus::NumericalError => Self::NumericalError,
        }
    }
}

impl From<WireQpStatus> for QpStatus {
    fn from(s: WireQpStatus) -> Self {
        match s {
            WireQpStatus::Solved => Self::Solved,
            WireQpStatus::MaxIterations => Self::MaxIterations,
            WireQpStatus::Infeasible => Self::Infeasible,
            WireQpStatus::NumericalError => Self::NumericalError,
        }
    }
}

/// One MPC step's outcome.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OutcomeMsg {
    /// How the QP solve ended.
    pub qp_status: WireQpStatus,
    /// QP iterations.
    pub qp_iterations: u32,
    /// The correction `[Δα, Δβ]` held until the next step.
    pub correction: [f64; 6],
    /// Largest soft-row slack.
    pub max_slack: f64,
    /// Assembly time (µs).
    pub assembly_us: f64,
    /// Backend time (µs).
    pub solve_us: f64,
}

/// One MPC tick's report.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ReportMsg {
    /// What the agent did (for a plan, how the MPC step ended).
    pub state: WireMpcState,
    /// The step's outcome when it planned.
    pub outcome: Option<OutcomeMsg>,
    /// Wall time of the plan (µs).
    pub plan_us: f64,
    /// `r_hold` after the tick (m).
    pub holding_radius_m: f64,
    /// Neighbours predicted by free drift.
    pub drifting_neighbours: u32,
    /// The oldest neighbour state used (s).
    pub max_neighbour_age_s: f64,
}

impl From<&MpcReport> for ReportMsg {
    fn from(r: &MpcReport) -> Self {
        Self {
            state: r.state.into(),
            outcome: r.outcome.map(|o| OutcomeMsg {
                qp_status: o.qp.status.into(),
                qp_iterations: o.qp.iterations,
                correction: std::array::from_fn(|k| o.correction[k]),
                max_slack: o.max_slack,
                assembly_us: o.assembly_us,
                solve_us: o.solve_us,
            }),
            plan_us: r.plan_us,
            holding_radius_m: r.holding_radius_m,
            drifting_neighbours: r.drifting_neighbours as u32,
            max_neighbour_age_s: r.max_neighbour_age_s,
        }
    }
}

impl ReportMsg {
    /// The core's report (`None`: an outcome without a planned state, or the reverse).
    pub fn to_report(&self) -> Option<MpcReport> {
        let outcome = match (self.outcome, mpc_status(self.state)) {
            (Some(o), Some(status)) => Some(MpcOutcome {
                status,
                qp: QpOutcome {
                    status: o.qp_status.into(),
                    iterations: o.qp_iterations,
                },
                correction: rvdock::control::model::Input6::from_column_slice(&o.correction),
                max_slack: o.max_slack,
                assembly_us: o.assembly_us,
                solve_us: o.solve_us,
            }),
            (None, None) => None,
            _ => return None,
        };
        Some(MpcReport {
            state: self.state.into(),
            outcome,
            plan_us: self.plan_us,
            holding_radius_m: self.holding_radius_m,
            drifting_neighbours: self.drifting_neighbours as usize,
            max_neighbour_age_s: self.max_neighbour_age_s,
        })
    }
}

/// A neighbour tracker's event on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WireTrackerEvent {
    /// Now predicted by free drift.
    DriftDetected,
    /// Thrusting again.
    DriftCleared,
    /// Silent for too long.
    Silent,
    /// Heard again.
    Heard,
}

impl From<TrackerEvent> for WireTrackerEvent {
    fn from(e: TrackerEvent) -> Self {
        match e {
            TrackerEvent::DriftDetected => Self::DriftDetected,
            TrackerEvent::DriftCleared => Self::DriftCleared,
            TrackerEvent::Silent => Self::Silent,
            TrackerEvent::Heard => Self::Heard,
        }
    }
}

impl From<WireTrackerEvent> for TrackerEvent {
    fn from(e: WireTrackerEvent) -> Self {
        match e {
            WireTrackerEvent::DriftDetected => Self::DriftDetected,
            WireTrackerEvent::DriftCleared => Self::DriftCleared,
            WireTrackerEvent::Silent => Self::Silent,
            WireTrackerEvent::Heard => Self::Heard,
        }
    }
}

/// What a servicer's node counted of its own traffic.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct AgentStats {
    /// Measurement messages accepted.
    pub meas_received: u64,
    /// Ticks skipped in the measurement sequence (lost or overwritten in a full queue).
    pub meas_gaps: u64,
    /// Neighbour state messages accepted.
    pub state_received: u64,
    /// Of those, dropped by the scenario's comms-fault link model.
    pub state_lost_link: u64,
    /// Messages rejected at the decoder (every reason of [`Reject`]).
    pub rejected: RejectCounts,
    /// Inner-loop ticks that started later than one period after their deadline, or whose
    /// work took longer than one period (real time only).
    pub deadline_misses: u64,
    /// Inner-loop ticks run.
    pub ticks: u64,
    /// Inner-loop ticks run with no new measurement (dead reckoning on the agent's own clock).
    pub ticks_without_measurement: u64,
}

/// Servicer `id` → plant, on `…/servicer/<id>/cmd`, once per measurement it answers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CmdMsg {
    /// Schema version.
    pub v: u16,
    /// Run id.
    pub run: String,
    /// The sender (1-based).
    pub id: u32,
    /// The tick of the measurement this command was computed from.
    pub tick: u64,
    /// The sender's time when it computed it (s).
    pub t_s: f64,
    /// Its navigation status.
    pub nav: WireNav,
    /// Body force (N), before saturation.
    pub force_body_n: V3,
    /// Body torque (N m), before saturation.
    pub torque_body_nm: V3,
    /// The MPC tick's report, when this tick was one.
    pub report: Option<ReportMsg>,
    /// What its neighbour trackers noticed at that plan: (slot, event).
    pub events: Vec<(u32, WireTrackerEvent)>,
    /// Neighbour messages its trackers dropped as non-finite, in total.
    pub rejected_nonfinite: u64,
    /// Its traffic counts so far.
    pub stats: AgentStats,
}

/// The phase of the run on the clock.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// Waiting for the servicers to join.
    Waiting,
    /// Running.
    Running,
    /// The run is over: servicer processes exit.
    End,
}

/// How the plant paces the run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "net", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum Pacing {
    /// The plant waits for every servicer's command at every tick: bitwise `rvdock run`.
    Lockstep,
    /// The plant follows the wall clock; commands are used when they arrive.
    Realtime,
}

/// Plant → everyone, on `rvdock/<run>/clock`: the run's time and phase.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClockMsg {
    /// Schema version.
    pub v: u16,
    /// Run id.
    pub run: String,
    /// Always 0 (the plant).
    pub id: u32,
    /// The tick being handled.
    pub tick: u64,
    /// Its time (s).
    pub t_s: f64,
    /// Phase.
    pub phase: Phase,
    /// Pacing.
    pub pacing: Pacing,
}

/// Why a message was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum Reject {
    /// Larger than [`MAX_MESSAGE_BYTES`].
    #[error("payload larger than {MAX_MESSAGE_BYTES} bytes")]
    Oversize,
    /// Not a CBOR map of the expected shape (truncated, wrong types, missing fields).
    #[error("malformed message")]
    Malformed,
    /// Another schema version.
    #[error("schema version {0}, expected {SCHEMA_VERSION}")]
    Version(u16),
    /// Another run.
    #[error("message of another run")]
    WrongRun,
    /// The id in the message is not the one its key expression names.
    #[error("id {got} on the key of servicer {key}")]
    WrongId {
        /// The id of the key.
        key: u32,
        /// The id in the message.
        got: u32,
    },
}

/// Rejections by reason.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct RejectCounts {
    /// [`Reject::Oversize`].
    pub oversize: u64,
    /// [`Reject::Malformed`].
    pub malformed: u64,
    /// [`Reject::Version`].
    pub version: u64,
    /// [`Reject::WrongRun`].
    pub wrong_run: u64,
    /// [`Reject::WrongId`].
    pub wrong_id: u64,
}

impl RejectCounts {
    /// Count one rejection.
    pub fn count(&mut self, r: Reject) {
        match r {
            Reject::Oversize => self.oversize += 1,
            Reject::Malformed => self.malformed += 1,
            Reject::Version(_) => self.version += 1,
            Reject::WrongRun => self.wrong_run += 1,
            Reject::WrongId { .. } => self.wrong_id += 1,
        }
    }

    /// All rejections.
    pub fn total(&self) -> u64 {
        self.oversize + self.malformed + self.version + self.wrong_run + self.wrong_id
    }
}

/// The fields every message starts with, read before the rest.
#[derive(Debug, Deserialize)]
struct Header {
    v: u16,
    run: String,
    id: u32,
}

/// A message that can be checked against its key.
pub trait Message: Serialize + DeserializeOwned {}
impl Message for MeasMsg {}
impl Message for StateMsg {}
impl Message for CmdMsg {}
impl Message for ClockMsg {}

/// Encode a message.
pub fn encode<M: Message>(m: &M) -> Vec<u8> {
    let mut out = Vec::with_capacity(256);
    // Writing into a Vec cannot fail, and every message type serializes (no maps with
    // non-string keys, no unsupported types).
    ciborium::into_writer(m, &mut out).expect("CBOR encoding into memory");
    out
}

/// Decode a message of run `run` received on a key that names servicer `key_id` (`None`: the
/// clock, whose id must be 0).
pub fn decode<M: Message>(payload: &[u8], run: &str, key_id: Option<u32>) -> Result<M, Reject> {
    if payload.len() > MAX_MESSAGE_BYTES {
        return Err(Reject::Oversize);
    }
    let h: Header = ciborium::from_reader(payload).map_err(|_| Reject::Malformed)?;
    if h.v != SCHEMA_VERSION {
        return Err(Reject::Version(h.v));
    }
    if h.run != run {
        return Err(Reject::WrongRun);
    }
    let expected = key_id.unwrap_or(0);
    if h.id != expected {
        return Err(Reject::WrongId {
            key: expected,
            got: h.id,
        });
    }
    ciborium::from_reader(payload).map_err(|_| Reject::Malformed)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn meas() -> MeasMsg {
        let sc = rvdock::scenario::Scenario::paper();
        let plant = rvdock::plant::Plant::new(&sc).unwrap();
        MeasMsg {
            v: SCHEMA_VERSION,
            run: "r1".into(),
            id: 2,
            tick: 7,
            t_s: 0.07,
            dt_s: 0.01,
            mpc_tick: false,
            exchange: false,
            last: false,
            mode: ControlMode::Active,
            listen: true,
            measurements: plant.measure_exact(1),
            applied: Some(Applied {
                force_body_n: [1.0, -2.5, f64::MIN_POSITIVE],
                torque_body_nm: [0.1, 0.2, 0.3],
            }),
            peers: vec![1, 2, 3],
        }
    }

    #[test]
    fn a_measurement_round_trips_bit_for_bit() {
        let m = meas();
        let back: MeasMsg = decode(&encode(&m), "r1", Some(2)).unwrap();
        assert_eq!(back, m);
        let p = m.measurements.position_m.unwrap();
        let q = back.measurements.position_m.unwrap();
        for k in 0..3 {
            assert_eq!(p[k].to_bits(), q[k].to_bits());
        }
    }

    #[test]
    fn the_header_is_checked() {
        let m = meas();
        let b = encode(&m);
        assert_eq!(decode::<MeasMsg>(&b, "r2", Some(2)), Err(Reject::WrongRun));
        assert_eq!(
            decode::<MeasMsg>(&b, "r1", Some(3)),
            Err(Reject::WrongId { key: 3, got: 2 })
        );
        let old = MeasMsg { v: 0, ..m.clone() };
        assert_eq!(
            decode::<MeasMsg>(&encode(&old), "r1", Some(2)),
            Err(Reject::Version(0))
        );
        assert_eq!(
            decode::<MeasMsg>(&b[..b.len() - 1], "r1", Some(2)),
            Err(Reject::Malformed)
        );
        let big = vec![0u8; MAX_MESSAGE_BYTES + 1];
        assert_eq!(
            decode::<MeasMsg>(&big, "r1", Some(2)),
            Err(Reject::Oversize)
        );
        // Another message type on the key: its header fits, its body does not.
        let c = ClockMsg {
            v: SCHEMA_VERSION,
            run: "r1".into(),
            id: 2,
            tick: 0,
            t_s: 0.0,
            phase: Phase::Running,
            pacing: Pacing::Lockstep,
        };
        assert_eq!(
            decode::<MeasMsg>(&encode(&c), "r1", Some(2)),
            Err(Reject::Malformed)
        );
    }

    #[test]
    fn a_report_round_trips_through_the_core_type() {
        let sc = rvdock::scenario::Scenario::paper();
        let mut sim = rvdock::sim::Simulation::new(&sc).unwrap();
        for _ in 0..21 {
            sim.step(&mut ());
        }
        let r = *sim.report(0);
        assert!(r.state.planned());
        let w = ReportMsg::from(&r);
        let m = CmdMsg {
            v: SCHEMA_VERSION,
            run: "r".into(),
            id: 1,
            tick: 20,
            t_s: 0.2,
            nav: WireNav::Measured,
            force_body_n: [0.0; 3],
            torque_body_nm: [0.0; 3],
            report: Some(w),
            events: vec![(1, WireTrackerEvent::Silent)],
            rejected_nonfinite: 0,
            stats: AgentStats::default(),
        };
        let back: CmdMsg = decode(&encode(&m), "r", Some(1)).unwrap();
        assert_eq!(back.report.unwrap().to_report(), Some(r));
    }

    #[test]
    fn keys_name_their_servicer() {
        assert_eq!(key("ab-1", 3, Topic::Cmd), "rvdock/ab-1/servicer/3/cmd");
        assert_eq!(id_of_key("ab-1", "rvdock/ab-1/servicer/3/cmd"), Some(3));
        assert_eq!(id_of_key("ab", "rvdock/ab-1/servicer/3/cmd"), None);
        assert!(valid_run_id("run_01-x"));
        assert!(!valid_run_id("a/b"));
        assert!(!valid_run_id("*"));
        assert!(!valid_run_id(""));
    }
}

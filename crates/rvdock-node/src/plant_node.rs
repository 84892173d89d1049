//! `rvdock-node plant`: the truth, the sensors and the actuators as a process, driving the
//! servicers' agents over Zenoh.
//!
//! The plant runs rvdock's own [`Simulation`] with a [`RemoteFleet`]: the servicers' flight
//! software is whatever answers on `rvdock/<run>/servicer/<k>/{cmd,state}`. It publishes each
//! servicer's measurements on `…/meas`, applies the commands it receives through the actuator
//! chains, and records the run with the simulation's own monitors, so that its output
//! directory is that of `rvdock run`, with a `transport` section added to `summary.json`.
//!
//! - **Lockstep**: the plant hands over a tick's measurements and waits for every answer it
//!   needs (each servicer's state message at an MPC tick, its command) before it integrates.
//!   An answer that does not come within 0.25 s is asked for again (the measurement is sent
//!   once more); a servicer whose process has gone (its liveliness token is withdrawn) or that
//!   has answered nothing for `lost_after_s` is lost: it drifts with zero command for the rest
//!   of the run and nobody waits for it.
//! - **Real time**: tick `k` starts at wall time `k Δt` after the start. The plant publishes the
//!   measurements, applies the newest command of each servicer (a command older than
//!   `command_timeout_s` of wall time is not applied: zero command, the servicer drifts), and
//!   integrates. A command is used at the first tick after it arrives, however late.
//!
//! The latency of a command is the wall time from the publication of the measurement it
//! answers to the tick at which the plant first applies it, on the plant's clock.

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use nalgebra::Vector3;
use serde::Serialize;
use zenoh::handlers::{RingChannel, RingChannelHandler};
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;
use zenoh::sample::{Sample, SampleKind};
use zenoh::{Session, Wait};

use rvdock::agent::{Command, Measurements, MpcReport, MpcState, NavStatus};
use rvdock::control::{NeighbourState, TrackerEvent};
use rvdock::scenario::Scenario;
use rvdock::sim::{ControlMode, Fleet, FleetTick, RunResult, Simulation};

use crate::transport::{self, Endpoints};
use crate::wire::{
    self, AgentStats, Applied, ClockMsg, CmdMsg, MeasMsg, Pacing, Phase, RejectCounts, StateMsg,
    Topic, SCHEMA_VERSION,
};

/// Commands queued at the plant at most (all servicers; beyond, the oldest are dropped).
pub const CMD_QUEUE: usize = 256;
/// State messages queued at the plant at most.
pub const STATE_QUEUE: usize = 256;
/// Measurement publication times kept per servicer, for the latency.
const PUB_TIMES_KEPT: usize = 1024;
/// Latency samples kept per servicer at most.
const LATENCIES_KEPT: usize = 1 << 20;
/// Lockstep: ask again for an answer after this long.
const RESEND_AFTER: Duration = Duration::from_millis(250);

/// How the plant process runs.
#[derive(Debug, Clone)]
pub struct PlantOptions {
    /// The scenario.
    pub scenario: Scenario,
    /// The run id.
    pub run: String,
    /// Where to listen and connect.
    pub endpoints: Endpoints,
    /// Lockstep or real time.
    pub pacing: Pacing,
    /// Start once this many servicer processes are up (or at `join_timeout_s`).
    pub expect: usize,
    /// The longest wait for the servicers before starting anyway (s).
    pub join_timeout_s: f64,
    /// Lockstep: a servicer that answers nothing for this long is lost (s).
    pub lost_after_s: f64,
    /// Real time: a command older than this is not applied (s of wall time).
    pub command_timeout_s: f64,
    /// Real time: how long after a tick starts the plant applies the newest commands (s);
    /// a command that arrives later is used at the next tick.
    pub apply_after_s: f64,
}

/// Latency figures (ms).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Latency {
    /// Commands measured.
    pub samples: u64,
    /// Median.
    pub p50_ms: f64,
    /// 99th percentile.
    pub p99_ms: f64,
    /// Largest.
    pub max_ms: f64,
}

impl Latency {
    fn of(v: &mut [f64]) -> Self {
        if v.is_empty() {
            return Self::default();
        }
        v.sort_by(f64::total_cmp);
        let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
        Self {
            samples: v.len() as u64,
            p50_ms: q(0.5),
            p99_ms: q(0.99),
            max_ms: v[v.len() - 1],
        }
    }
}

/// One servicer's traffic, as the plant saw it and as its node reported it.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct ServicerTransport {
    /// 1-based id.
    pub id: usize,
    /// When its first command arrived (simulated s), `None`: never.
    pub first_command_s: Option<f64>,
    /// When the plant stopped hearing it, for good (simulated s).
    pub silent_from_s: Option<f64>,
    /// Commands received.
    pub commands_received: u64,
    /// Distinct commands applied.
    pub commands_applied: u64,
    /// Measurement published → command applied.
    pub latency: Latency,
    /// Real time: ticks at which the command applied did not answer that tick's measurement
    /// (it came too late, and the previous command was used), or at which none could be
    /// applied (the servicer silent).
    pub deadline_misses: u64,
    /// Ticks at which it was silent (zero command applied).
    pub silent_ticks: u64,
    /// Measurements published to it and not answered (lockstep: sent again; real time:
    /// superseded before any command answered them).
    pub unanswered: u64,
    /// Its node's own counts, from its newest command.
    pub node: AgentStats,
}

/// A transport event.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TransportEvent {
    /// Simulated time (s).
    pub t_s: f64,
    /// The servicer (1-based).
    pub servicer: usize,
    /// What: `joined`, `silent`, `heard`, `process_gone`, `lost`.
    pub kind: &'static str,
    /// A sentence for people.
    pub detail: String,
}

/// `summary.json` → `transport`.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct TransportReport {
    /// `lockstep` or `realtime`.
    pub pacing: String,
    /// The run id.
    pub run: String,
    /// Per servicer.
    pub servicers: Vec<ServicerTransport>,
    /// Messages the plant rejected at its decoder.
    pub rejected_at_plant: RejectCounts,
    /// Lockstep: measurements sent again because an answer was late.
    pub resent: u64,
    /// Real time: ticks the plant started more than one integrator step late.
    pub plant_overruns: u64,
    /// Neighbour state messages sent (at the plant: received from the servicers).
    pub state_messages_seen: u64,
    /// Joins, silences, departures.
    pub events: Vec<TransportEvent>,
}

#[derive(Debug, Default)]
struct Slot {
    applied: Option<Applied>,
    /// Lockstep: this tick's answers.
    cmd_now: Option<CmdMsg>,
    state_now: Option<StateMsg>,
    /// The newest command and when it arrived.
    latest: Option<(CmdMsg, Instant)>,
    /// Real time: the newest state message not yet handed to the comms log.
    state_new: Option<StateMsg>,
    /// Real time: reports and events arrived since the last plan.
    report_new: Option<MpcReport>,
    events_new: Vec<(usize, TrackerEvent)>,
    report: Option<MpcReport>,
    events: Vec<(usize, TrackerEvent)>,
    rejected_nonfinite: u64,
    pub_times: VecDeque<(u64, Instant)>,
    last_applied_tick: Option<u64>,
    latencies: Vec<f64>,
    alive: bool,
    lost: bool,
    silent: bool,
    t: ServicerTransport,
}

type Ring = Subscriber<RingChannelHandler<Sample>>;

/// The servicers' flight software as processes on Zenoh, seen from the plant.
pub struct RemoteFleet {
    run: String,
    pacing: Pacing,
    ns: usize,
    dt_s: f64,
    control: bool,
    lost_after: Duration,
    command_timeout: Duration,
    apply_after: Duration,
    meas_pub: Vec<Publisher<'static>>,
    clock_pub: Publisher<'static>,
    cmds: Ring,
    states: Ring,
    alive: Subscriber<RingChannelHandler<Sample>>,
    slots: Vec<Slot>,
    /// Lockstep: the encoded measurements of this tick, for a resend.
    sent: Vec<Vec<u8>>,
    tick: FleetTick,
    started: Option<Instant>,
    holding_initial_m: f64,
    report: Arc<Mutex<TransportReport>>,
    rejected: RejectCounts,
    resent: u64,
    overruns: u64,
    states_seen: u64,
    events: Vec<TransportEvent>,
}

impl std::fmt::Debug for RemoteFleet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RemoteFleet")
            .field("run", &self.run)
            .field("pacing", &self.pacing)
            .field("servicers", &self.ns)
            .finish_non_exhaustive()
    }
}

fn zerr(what: &'static str) -> impl Fn(zenoh::Error) -> String {
    move |e| format!("{what}: {e}")
}

impl RemoteFleet {
    /// The fleet of `o.scenario`'s servicers on `session`; `report` receives the transport
    /// figures as the run goes.
    pub fn new(
        o: &PlantOptions,
        session: &Session,
        report: Arc<Mutex<TransportReport>>,
    ) -> Result<Self, String> {
        let sc = &o.scenario;
        let ns = sc.servicers.len();
        let publisher = |k: String| -> Result<Publisher<'static>, String> {
            session
                .declare_publisher(k)
                .congestion_control(CongestionControl::Block)
                .express(true)
                .wait()
                .map_err(zerr("publisher"))
        };
        let ring = |k: String, n: usize| -> Result<Ring, String> {
            session
                .declare_subscriber(k)
                .with(RingChannel::new(n))
                .wait()
                .map_err(zerr("subscriber"))
        };
        let meas_pub = (1..=ns as u32)
            .map(|id| publisher(wire::key(&o.run, id, Topic::Meas)))
            .collect::<Result<Vec<_>, _>>()?;
        let clock_pub = publisher(wire::clock_key(&o.run))?;
        let cmds = ring(wire::key_all(&o.run, Topic::Cmd), CMD_QUEUE)?;
        let states = ring(wire::key_all(&o.run, Topic::State), STATE_QUEUE)?;
        let alive = session
            .liveliness()
            .declare_subscriber(wire::alive_key_all(&o.run))
            .history(true)
            .with(RingChannel::new(4 * ns + 16))
            .wait()
            .map_err(zerr("liveliness subscriber"))?;
        let slots = (0..ns)
            .map(|i| Slot {
                t: ServicerTransport {
                    id: i + 1,
                    ..Default::default()
                },
                ..Default::default()
            })
            .collect();
        Ok(Self {
            run: o.run.clone(),
            pacing: o.pacing,
            ns,
            dt_s: sc.sim.integrator_dt_s,
            control: sc.sim.control == rvdock::scenario::ControlKind::Mpc,
            lost_after: Duration::from_secs_f64(o.lost_after_s),
            command_timeout: Duration::from_secs_f64(o.command_timeout_s),
            apply_after: Duration::from_secs_f64(o.apply_after_s),
            meas_pub,
            clock_pub,
            cmds,
            states,
            alive,
            slots,
            sent: vec![Vec::new(); ns],
            tick: FleetTick {
                tick: 0,
                t_s: 0.0,
                mpc_tick: true,
                last: false,
            },
            started: None,
            holding_initial_m: sc.controller.holding_radius_initial_m,
            report,
            rejected: RejectCounts::default(),
            resent: 0,
            overruns: 0,
            states_seen: 0,
            events: Vec::new(),
        })
    }

    /// Servicer processes whose liveliness token is present.
    pub fn alive(&mut self) -> usize {
        self.pump();
        self.slots.iter().filter(|s| s.alive).count()
    }

    /// Publish the clock.
    pub fn clock(&self, phase: Phase) {
        let c = ClockMsg {
            v: SCHEMA_VERSION,
            run: self.run.clone(),
            id: 0,
            tick: self.tick.tick as u64,
            t_s: self.tick.t_s,
            phase,
            pacing: self.pacing,
        };
        let _ = self.clock_pub.put(wire::encode(&c)).wait();
    }

    fn event(&mut self, i: usize, kind: &'static str, detail: String) {
        if self.events.len() < rvdock::sim::MAX_EVENTS {
            self.events.push(TransportEvent {
                t_s: self.tick.t_s,
                servicer: i + 1,
                kind,
                detail,
            });
        }
    }

    /// Take everything queued: commands, state messages, liveliness changes.
    fn pump(&mut self) {
        while let Ok(Some(s)) = self.alive.try_recv() {
            let Some(id) = wire::id_of_key(&self.run, s.key_expr().as_str()) else {
                continue;
            };
            let Some(i) = (id as usize).checked_sub(1).filter(|&i| i < self.ns) else {
                continue;
            };
            match s.kind() {
                SampleKind::Put => self.slots[i].alive = true,
                SampleKind::Delete => {
                    if self.slots[i].alive && self.started.is_some() {
                        self.event(
                            i,
                            "process_gone",
                            format!("servicer {}'s process has gone", i + 1),
                        );
                    }
                    self.slots[i].alive = false;
                    if self.pacing == Pacing::Lockstep && self.started.is_some() {
                        self.lose(i);
                    }
                }
            }
        }
        while let Ok(Some(s)) = self.cmds.try_recv() {
            self.take_cmd(&s);
        }
        while let Ok(Some(s)) = self.states.try_recv() {
            self.take_state(&s);
        }
    }

    fn key_index(&mut self, s: &Sample) -> Option<(u32, usize)> {
        let id = wire::id_of_key(&self.run, s.key_expr().as_str())?;
        let i = (id as usize).checked_sub(1).filter(|&i| i < self.ns);
        if i.is_none() {
            self.rejected
                .count(wire::Reject::WrongId { key: id, got: id });
        }
        Some((id, i?))
    }

    fn take_cmd(&mut self, s: &Sample) {
        let Some((id, i)) = self.key_index(s) else {
            return;
        };
        let m = match wire::decode::<CmdMsg>(&s.payload().to_bytes(), &self.run, Some(id)) {
            Ok(m) => m,
            Err(r) => {
                self.rejected.count(r);
                return;
            }
        };
        let report = match m.report.map(|r| r.to_report()) {
            Some(Some(r)) => Some(r),
            Some(None) => {
                self.rejected.count(wire::Reject::Malformed);
                return;
            }
            None => None,
        };
        let now = Instant::now();
        let t_s = self.tick.t_s;
        let slot = &mut self.slots[i];
        slot.t.commands_received += 1;
        slot.t.node = m.stats;
        slot.rejected_nonfinite = slot.rejected_nonfinite.max(m.rejected_nonfinite);
        let first = slot.t.first_command_s.is_none();
        if first {
            slot.t.first_command_s = Some(t_s);
        }
        let heard_again = slot.silent;
        slot.silent = false;
        let events: Vec<(usize, TrackerEvent)> = m
            .events
            .iter()
            .filter(|(k, _)| (*k as usize) < self.ns.saturating_sub(1))
            .map(|&(k, e)| (k as usize, e.into()))
            .collect();
        if let Some(r) = report {
            slot.report_new = Some(r);
            slot.events_new.extend_from_slice(&events);
            let keep = 4 * self.ns;
            if slot.events_new.len() > keep {
                let extra = slot.events_new.len() - keep;
                slot.events_new.drain(..extra);
            }
        }
        let newer = slot.latest.as_ref().is_none_or(|(l, _)| m.tick >= l.tick);
        if self.pacing == Pacing::Lockstep && m.tick == self.tick.tick as u64 && !slot.lost {
            slot.events = events;
            slot.cmd_now = Some(m.clone());
        }
        if newer {
            slot.latest = Some((m, now));
        }
        if first {
            self.event(i, "joined", format!("servicer {} answers", i + 1));
        } else if heard_again && self.pacing == Pacing::Realtime {
            self.event(i, "heard", format!("servicer {} commands again", i + 1));
        }
    }

    fn take_state(&mut self, s: &Sample) {
        let Some((id, i)) = self.key_index(s) else {
            return;
        };
        match wire::decode::<StateMsg>(&s.payload().to_bytes(), &self.run, Some(id)) {
            Ok(m) => {
                self.states_seen += 1;
                let slot = &mut self.slots[i];
                if self.pacing == Pacing::Lockstep && m.tick == self.tick.tick as u64 {
                    slot.state_now = Some(m.clone());
                }
                if slot.state_new.as_ref().is_none_or(|o| m.tick > o.tick) {
                    slot.state_new = Some(m);
                }
            }
            Err(r) => self.rejected.count(r),
        }
    }

    fn lose(&mut self, i: usize) {
        if self.slots[i].lost {
            return;
        }
        self.slots[i].lost = true;
        self.slots[i].t.silent_from_s = Some(self.tick.t_s);
        self.event(
            i,
            "lost",
            format!(
                "servicer {} lost: zero command for the rest of the run, it drifts",
                i + 1
            ),
        );
    }

    /// Lockstep: wait until `ready(slot)`, asking again when late; `false` once the servicer
    /// is lost.
    fn wait(&mut self, i: usize, ready: impl Fn(&Slot) -> bool) -> bool {
        let t0 = Instant::now();
        let mut asked = Instant::now();
        loop {
            self.pump();
            if self.slots[i].lost {
                return false;
            }
            if ready(&self.slots[i]) {
                return true;
            }
            if t0.elapsed() > self.lost_after {
                self.lose(i);
                return false;
            }
            if asked.elapsed() > RESEND_AFTER {
                // Every servicer may be waiting for a lost message: ask all of them.
                for j in 0..self.ns {
                    if !self.slots[j].lost {
                        let _ = self.meas_pub[j].put(self.sent[j].clone()).wait();
                    }
                }
                self.resent += 1;
                self.slots[i].t.unanswered += 1;
                asked = Instant::now();
            }
            // Block briefly on the commands (the answer most waited for); states are taken
            // at the next pump.
            if let Ok(Some(s)) = self.cmds.recv_timeout(Duration::from_micros(500)) {
                self.take_cmd(&s);
            }
        }
    }

    fn peers(&self) -> Vec<u32> {
        (0..self.ns)
            .filter(|&j| !self.slots[j].lost)
            .map(|j| j as u32 + 1)
            .collect()
    }

    fn publish_meas(
        &mut self,
        tick: &FleetTick,
        modes: &[ControlMode],
        listening: &[bool],
        m: &[Measurements],
    ) {
        let peers = self.peers();
        let substeps_exchange = tick.mpc_tick && self.control;
        for i in 0..self.ns {
            let msg = MeasMsg {
                v: SCHEMA_VERSION,
                run: self.run.clone(),
                id: i as u32 + 1,
                tick: tick.tick as u64,
                t_s: tick.t_s,
                dt_s: self.dt_s,
                mpc_tick: tick.mpc_tick,
                exchange: substeps_exchange,
                last: tick.last,
                mode: modes[i],
                listen: listening[i],
                measurements: m[i],
                applied: self.slots[i].applied,
                peers: peers.clone(),
            };
            let b = wire::encode(&msg);
            let slot = &mut self.slots[i];
            if self.pacing == Pacing::Lockstep && slot.lost {
                continue;
            }
            if slot.pub_times.len() >= PUB_TIMES_KEPT {
                slot.pub_times.pop_front();
            }
            slot.pub_times.push_back((tick.tick as u64, Instant::now()));
            let _ = self.meas_pub[i].put(b.clone()).wait();
            self.sent[i] = b;
        }
    }

    fn publish_report(&self) {
        let mut r = match self.report.lock() {
            Ok(r) => r,
            Err(p) => p.into_inner(),
        };
        r.pacing = match self.pacing {
            Pacing::Lockstep => "lockstep".into(),
            Pacing::Realtime => "realtime".into(),
        };
        r.run = self.run.clone();
        r.servicers = self
            .slots
            .iter()
            .map(|s| {
                let mut t = s.t.clone();
                t.latency = Latency::of(&mut s.latencies.clone());
                t
            })
            .collect();
        r.rejected_at_plant = self.rejected;
        r.resent = self.resent;
        r.plant_overruns = self.overruns;
        r.state_messages_seen = self.states_seen;
        r.events = self.events.clone();
    }

    fn idle_report(&self, i: usize, state: MpcState) -> MpcReport {
        MpcReport {
            state,
            outcome: None,
            plan_us: 0.0,
            holding_radius_m: self.slots[i]
                .report
                .map_or(self.holding_initial_m, |r| r.holding_radius_m),
            drifting_neighbours: 0,
            max_neighbour_age_s: 0.0,
        }
    }

    /// Real time: take the commands that arrive until every servicer that is heard from has
    /// answered tick `k`, or until `until`.
    fn collect(&mut self, k: u64, until: Instant) {
        loop {
            // Waited for: a servicer heard from recently that has not answered tick k, or one
            // whose process is up and has not answered yet.
            let waiting = (0..self.ns).any(|i| match &self.slots[i].latest {
                Some((c, _)) => c.tick < k && !self.silent_now(i),
                None => self.slots[i].alive,
            });
            if !waiting {
                return;
            }
            match self.cmds.recv_deadline(until) {
                Ok(Some(s)) => self.take_cmd(&s),
                _ => return,
            }
        }
    }

    /// Real time: whether servicer `i`'s newest command is too old to apply.
    fn silent_now(&self, i: usize) -> bool {
        self.slots[i]
            .latest
            .as_ref()
            .is_none_or(|(_, at)| at.elapsed() > self.command_timeout)
    }
}

impl Fleet for RemoteFleet {
    fn servicers(&self) -> usize {
        self.ns
    }

    fn sense(
        &mut self,
        tick: &FleetTick,
        modes: &[ControlMode],
        listening: &[bool],
        measurements: &[Measurements],
    ) {
        self.tick = *tick;
        let t0 = *self.started.get_or_insert_with(Instant::now);
        let mut apply_at = None;
        if self.pacing == Pacing::Realtime {
            let due = t0 + Duration::from_secs_f64(tick.tick as f64 * self.dt_s);
            let now = Instant::now();
            if now < due {
                std::thread::sleep(due - now);
            } else if now - due > Duration::from_secs_f64(self.dt_s) {
                self.overruns += 1;
            }
            apply_at = Some(Instant::now().max(due) + self.apply_after);
        }
        for s in &mut self.slots {
            s.cmd_now = None;
            s.state_now = None;
        }
        self.publish_meas(tick, modes, listening, measurements);
        if tick.mpc_tick {
            self.clock(Phase::Running);
        }
        self.pump();
        if let Some(at) = apply_at {
            self.collect(tick.tick as u64, at);
        }
    }

    fn nav_status(&mut self, i: usize) -> NavStatus {
        match self.pacing {
            Pacing::Lockstep => {
                let exchange = self.tick.mpc_tick && self.control;
                if !self.wait(i, |s| {
                    s.cmd_now.is_some() || (exchange && s.state_now.is_some())
                }) {
                    return NavStatus::Lost;
                }
                let s = &self.slots[i];
                match (&s.state_now, &s.cmd_now) {
                    (Some(st), _) => st.nav.into(),
                    (None, Some(c)) => c.nav.into(),
                    (None, None) => NavStatus::Lost,
                }
            }
            Pacing::Realtime => match &self.slots[i].latest {
                Some((c, _)) if !self.silent_now(i) => c.nav.into(),
                _ => NavStatus::Lost,
            },
        }
    }

    fn state_message(&mut self, i: usize) -> Option<NeighbourState> {
        match self.pacing {
            Pacing::Lockstep => {
                if !self.wait(i, |s| s.state_now.is_some()) {
                    return None;
                }
                self.slots[i]
                    .state_now
                    .as_ref()
                    .and_then(StateMsg::neighbour_state)
            }
            Pacing::Realtime => {
                self.pump();
                self.slots[i]
                    .state_new
                    .take()
                    .and_then(|m| m.neighbour_state())
            }
        }
    }

    fn plan(
        &mut self,
        i: usize,
        _t_s: f64,
        mode: ControlMode,
        _inbox: &[Option<NeighbourState>],
    ) -> MpcReport {
        let idle = match mode {
            ControlMode::Active => MpcState::Stopped,
            ControlMode::Off => MpcState::Off,
            ControlMode::Stopped => MpcState::Stopped,
        };
        let r = match self.pacing {
            Pacing::Lockstep => {
                if self.wait(i, |s| s.cmd_now.is_some()) {
                    let s = &mut self.slots[i];
                    s.report_new = None;
                    s.events_new.clear();
                    match s.cmd_now.as_ref().and_then(|c| c.report) {
                        Some(r) => r.to_report(),
                        None => None,
                    }
                } else {
                    self.slots[i].events.clear();
                    None
                }
            }
            Pacing::Realtime => {
                self.pump();
                let silent = self.silent_now(i);
                let s = &mut self.slots[i];
                s.events = std::mem::take(&mut s.events_new);
                match s.report_new.take() {
                    Some(r) => Some(r),
                    None if silent => None,
                    None => s.report,
                }
            }
        };
        let r = r.unwrap_or_else(|| self.idle_report(i, idle));
        self.slots[i].report = Some(r);
        r
    }

    fn neighbour_events(&self, i: usize) -> &[(usize, TrackerEvent)] {
        &self.slots[i].events
    }

    fn command(&mut self, i: usize) -> Command {
        let now_tick = self.tick.tick as u64;
        let cmd = match self.pacing {
            Pacing::Lockstep => {
                if self.wait(i, |s| s.cmd_now.is_some()) {
                    self.slots[i].cmd_now.clone()
                } else {
                    None
                }
            }
            Pacing::Realtime => {
                self.pump();
                let silent = self.silent_now(i);
                let s = &mut self.slots[i];
                if silent {
                    if !s.silent && s.latest.is_some() {
                        s.silent = true;
                        let detail = format!(
                            "servicer {} silent: no command for {:.2} s, zero command, it drifts",
                            i + 1,
                            self.command_timeout.as_secs_f64()
                        );
                        self.event(i, "silent", detail);
                    }
                    let s = &mut self.slots[i];
                    s.t.silent_ticks += 1;
                    s.t.deadline_misses += 1;
                    if s.t.silent_from_s.is_none() && s.latest.is_some() {
                        s.t.silent_from_s = Some(self.tick.t_s);
                    }
                    None
                } else {
                    s.t.silent_from_s = None;
                    s.latest.as_ref().map(|(c, _)| c.clone())
                }
            }
        };
        let Some(c) = cmd else {
            return Command::zero();
        };
        let s = &mut self.slots[i];
        if s.last_applied_tick != Some(c.tick) {
            if let Some(prev) = s.last_applied_tick {
                if c.tick > prev + 1 {
                    s.t.unanswered += c.tick - prev - 1;
                }
            }
            s.last_applied_tick = Some(c.tick);
            s.t.commands_applied += 1;
            if let Some(&(_, at)) = s.pub_times.iter().rev().find(|(k, _)| *k == c.tick) {
                if s.latencies.len() < LATENCIES_KEPT {
                    s.latencies.push(at.elapsed().as_secs_f64() * 1e3);
                }
            }
        }
        if self.pacing == Pacing::Realtime && c.tick < now_tick {
            s.t.deadline_misses += 1;
        }
        Command {
            force_body_n: Vector3::from(c.force_body_n),
            torque_body_nm: Vector3::from(c.torque_body_nm),
            error: rvdock::control::model::State12::zeros(),
        }
    }

    fn applied(&mut self, i: usize, force_body_n: &Vector3<f64>, torque_body_nm: &Vector3<f64>) {
        self.slots[i].applied = Some(Applied {
            force_body_n: [force_body_n.x, force_body_n.y, force_body_n.z],
            torque_body_nm: [torque_body_nm.x, torque_body_nm.y, torque_body_nm.z],
        });
    }

    fn rejected_messages(&self) -> u64 {
        self.slots.iter().map(|s| s.rejected_nonfinite).sum()
    }
}

impl Drop for RemoteFleet {
    fn drop(&mut self) {
        self.publish_report();
    }
}

/// What a plant process produced.
#[derive(Debug, Clone)]
pub struct PlantRun {
    /// The run, as `rvdock run` would have it.
    pub run: RunResult,
    /// The transport figures.
    pub transport: TransportReport,
}

/// Run the plant of `o` on `session` until the run ends, then tell the servicers.
pub fn run_plant(o: &PlantOptions, session: &Session) -> Result<PlantRun, String> {
    let sc = &o.scenario;
    let report = Arc::new(Mutex::new(TransportReport::default()));
    let mut fleet = RemoteFleet::new(o, session, report.clone())?;
    // Wait for the servicers.
    let t0 = Instant::now();
    let expect = o.expect.min(sc.servicers.len());
    while fleet.alive() < expect && t0.elapsed().as_secs_f64() < o.join_timeout_s {
        fleet.clock(Phase::Waiting);
        std::thread::sleep(Duration::from_millis(50));
    }
    // Their first clock message tells them the pacing before the first measurement.
    for _ in 0..3 {
        fleet.clock(Phase::Waiting);
        std::thread::sleep(Duration::from_millis(20));
    }
    let sim = Simulation::builder(sc)
        .build_with_fleet(Box::new(fleet))
        .map_err(|e| e.to_string())?;
    let mut run = rvdock::sim::run_simulation(sc, sim);
    let transport = match report.lock() {
        Ok(r) => r.clone(),
        Err(p) => p.into_inner().clone(),
    };
    // Tell the servicers the run is over.
    let clock = session
        .declare_publisher(wire::clock_key(&o.run))
        .wait()
        .map_err(zerr("publisher"))?;
    let end = ClockMsg {
        v: SCHEMA_VERSION,
        run: o.run.clone(),
        id: 0,
        tick: sc.sim.mpc_steps as u64 * sc.sim.substeps as u64,
        t_s: sc.sim.duration_s,
        phase: Phase::End,
        pacing: o.pacing,
    };
    for _ in 0..3 {
        let _ = clock.put(wire::encode(&end)).wait();
        std::thread::sleep(Duration::from_millis(30));
    }
    if o.pacing == Pacing::Realtime && sc.faults.comms.is_some() {
        // The plant's copy of the comms model drew its own losses; the servicers' link
        // models are the ones that acted.
        let m = &mut run.summary.faults.messages;
        let received: u64 = transport
            .servicers
            .iter()
            .map(|s| s.node.state_received)
            .sum();
        let lost: u64 = transport
            .servicers
            .iter()
            .map(|s| s.node.state_lost_link)
            .sum();
        m.sent = received;
        m.lost = lost;
        m.delivered = received.saturating_sub(lost);
    }
    Ok(PlantRun { run, transport })
}

/// Write `summary.json` with the transport section added after the fields of `rvdock run`.
pub fn write_summary(dir: &std::path::Path, p: &PlantRun) -> Result<(), String> {
    #[derive(Serialize)]
    struct WithTransport<'a> {
        #[serde(flatten)]
        summary: &'a rvdock::sim::Summary,
        transport: &'a TransportReport,
    }
    let json = serde_json::to_string_pretty(&WithTransport {
        summary: &p.run.summary,
        transport: &p.transport,
    })
    .map_err(|e| format!("summary.json: {e}"))?;
    let path = dir.join("summary.json");
    let tmp = dir.join(format!(".summary.json.tmp-{}", std::process::id()));
    std::fs::write(&tmp, json.as_bytes())
        .and_then(|_| std::fs::rename(&tmp, &path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            format!("{}: {e}", path.display())
        })
}

/// The plant's output directory and whether to replace an earlier run in it.
#[derive(Debug, Clone)]
pub struct OutputOptions {
    /// The directory.
    pub dir: PathBuf,
    /// Replace an earlier run.
    pub force: bool,
}

/// Open the plant's session and run it: prints `listening <locator>` first (a launcher reads
/// it), then the summary, and writes the run.
pub fn plant_main(o: &PlantOptions, out: &OutputOptions) -> Result<PlantRun, String> {
    let kept = rvdock::sim::prepare_output_dir(&out.dir, out.force).map_err(|e| e.to_string())?;
    for p in &kept {
        eprintln!(
            "warning: {} is not an rvdock output and was left in the output directory",
            p.display()
        );
    }
    let listen = transport::resolved_listen(&o.endpoints)?;
    let ep = Endpoints {
        listen: listen.clone(),
        ..o.endpoints.clone()
    };
    let session = transport::open(&ep)?;
    for l in &listen {
        crate::say!("listening {l}");
    }
    let p = run_plant(o, &session);
    let _ = session.close().wait();
    let p = p?;
    rvdock::sim::write_run(&out.dir, &o.scenario, &p.run).map_err(|e| e.to_string())?;
    write_summary(&out.dir, &p)?;
    crate::print_summary(&p.run.summary, &p.transport);
    crate::say!("wrote {}", out.dir.display());
    Ok(p)
}

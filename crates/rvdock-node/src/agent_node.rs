//! `rvdock-node agent`: one servicer's [`Agent`] as a process.
//!
//! The process builds its agent from the scenario's configuration of servicer `id` (what the
//! servicer knows before the run) and from then on hears nothing but its own measurements
//! (`…/servicer/<id>/meas`), its neighbours' state messages (`…/servicer/*/state`) and the
//! clock. It publishes its commands with its MPC reports (`…/servicer/<id>/cmd`) and its own
//! state message (`…/servicer/<id>/state`). It never sees the truth.
//!
//! It learns the pacing from the plant's clock:
//!
//! - **lockstep**: each measurement message is one tick of the agent tick sequence
//!   ([`rvdock::agent`]); at an MPC tick it publishes its state message, waits for those of
//!   the servicers the plant still hears from, passes them through the
//!   [lockstep link model](crate::link::LockstepLink), plans, and answers with its command. A
//!   measurement it has already answered is answered again from a cache (the plant
//!   re-sends when an answer is late).
//! - **real time**: the inner loop runs at the integrator rate on the newest measurement as it
//!   arrives, with a watchdog: when no measurement has arrived [`WATCHDOG_PERIODS`] periods
//!   after the last tick, it runs the tick on its own clock without one (the navigation
//!   dead-reckons), and again every period after that. The MPC runs every `mpc_dt_s` of the agent's clock, with the neighbour
//!   messages the [real-time link model](crate::link::RealtimeLink) has delivered. A tick
//!   whose work takes longer than a period, or that the watchdog had to start, is a deadline
//!   miss.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use nalgebra::Vector3;
use zenoh::handlers::{RingChannel, RingChannelHandler};
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;
use zenoh::sample::Sample;
use zenoh::{Session, Wait};

use rvdock::agent::{Agent, Measurements, MpcState};
use rvdock::control::NeighbourState;
use rvdock::scenario::Scenario;
use rvdock::sim::ControlMode;

use crate::link::{LockstepLink, RealtimeLink};
use crate::transport::{self, Endpoints};
use crate::wire::{
    self, AgentStats, ClockMsg, CmdMsg, MeasMsg, Pacing, Phase, ReportMsg, StateMsg, Topic,
    WireNav, SCHEMA_VERSION,
};

/// Measurement messages queued for the agent at most (beyond, the oldest are dropped).
pub const MEAS_QUEUE: usize = 64;
/// Neighbour state messages queued at most.
pub const STATE_QUEUE: usize = 256;
/// Clock messages queued at most.
pub const CLOCK_QUEUE: usize = 16;
/// Real time: the inner loop runs on its own clock when no measurement has arrived for this
/// many integrator steps.
pub const WATCHDOG_PERIODS: f64 = 3.0;
/// Ticks of neighbour state messages a lockstep agent keeps at most.
const STATE_TICKS_KEPT: usize = 8;

/// How an agent process runs.
#[derive(Debug, Clone)]
pub struct AgentOptions {
    /// The scenario (only servicer `id`'s configuration and the run's timing are used).
    pub scenario: Scenario,
    /// The servicer (1-based).
    pub id: u32,
    /// The run id.
    pub run: String,
    /// Where to listen and connect.
    pub endpoints: Endpoints,
    /// Exit with an error when nothing has come from the plant for this long (s).
    pub idle_exit_s: f64,
    /// Lockstep: how long to wait for a neighbour's state message before planning without it
    /// (s).
    pub neighbour_wait_s: f64,
}

/// How an agent process ended.
#[derive(Debug, Clone)]
pub struct AgentExit {
    /// Its traffic counts.
    pub stats: AgentStats,
    /// The last tick it answered.
    pub last_tick: Option<u64>,
}

type Ring = Subscriber<RingChannelHandler<Sample>>;

struct Node {
    sc: Scenario,
    run: String,
    id: u32,
    me: usize,
    ns: usize,
    agent: Agent,
    meas: Ring,
    states: Ring,
    clock: Ring,
    cmd_pub: Publisher<'static>,
    state_pub: Publisher<'static>,
    stats: AgentStats,
    last_meas_tick: Option<u64>,
    /// Lockstep: per tick, the neighbours' state messages (by 0-based sender).
    pending: BTreeMap<u64, Vec<Option<StateMsg>>>,
    /// Lockstep: the last answered tick with its state and command messages.
    cache: Option<(u64, Option<Vec<u8>>, Vec<u8>)>,
    lockstep_link: LockstepLink,
    realtime_link: RealtimeLink,
    inbox: Vec<Option<NeighbourState>>,
    last_input: Instant,
    idle_exit_s: f64,
    neighbour_wait_s: f64,
}

fn zerr(what: &str) -> impl Fn(zenoh::Error) -> String + '_ {
    move |e| format!("{what}: {e}")
}

/// Run servicer `o.id`'s agent until the plant ends the run.
pub fn run_agent(o: &AgentOptions) -> Result<AgentExit, String> {
    let sc = &o.scenario;
    let ns = sc.servicers.len();
    if o.id == 0 || o.id as usize > ns {
        return Err(format!(
            "--id {}: the scenario has servicers 1 to {ns}",
            o.id
        ));
    }
    if !wire::valid_run_id(&o.run) {
        return Err(format!("--run {:?}: 1 to 64 of A-Z a-z 0-9 _ -", o.run));
    }
    let me = o.id as usize - 1;
    let cfg = sc
        .agent_config(me)
        .map_err(|e| format!("servicer {}: {e}", o.id))?;
    let agent = Agent::new(cfg).map_err(|e| e.to_string())?;
    let session = transport::open(&o.endpoints)?;
    let mut node = Node::new(o, agent, &session)?;
    // Declared last: once the plant sees the token, the subscriptions above are in place.
    let _token = session
        .liveliness()
        .declare_token(wire::alive_key(&o.run, o.id))
        .wait()
        .map_err(zerr("liveliness token"))?;
    let result = node.serve();
    drop(node);
    let _ = session.close().wait();
    result
}

impl Node {
    fn new(o: &AgentOptions, agent: Agent, session: &Session) -> Result<Self, String> {
        let sc = o.scenario.clone();
        let ns = sc.servicers.len();
        let me = o.id as usize - 1;
        let ring = |k: String, n: usize| -> Result<Ring, String> {
            session
                .declare_subscriber(k)
                .with(RingChannel::new(n))
                .wait()
                .map_err(zerr("subscriber"))
        };
        let meas = ring(wire::key(&o.run, o.id, Topic::Meas), MEAS_QUEUE)?;
        let states = ring(wire::key_all(&o.run, Topic::State), STATE_QUEUE)?;
        let clock = ring(wire::clock_key(&o.run), CLOCK_QUEUE)?;
        let publisher = |k: String| -> Result<Publisher<'static>, String> {
            session
                .declare_publisher(k)
                .congestion_control(CongestionControl::Block)
                .express(true)
                .wait()
                .map_err(zerr("publisher"))
        };
        let cmd_pub = publisher(wire::key(&o.run, o.id, Topic::Cmd))?;
        let state_pub = publisher(wire::key(&o.run, o.id, Topic::State))?;
        Ok(Self {
            lockstep_link: LockstepLink::new(&sc, me),
            realtime_link: RealtimeLink::new(&sc, o.id as usize),
            inbox: vec![None; ns.saturating_sub(1)],
            sc,
            run: o.run.clone(),
            id: o.id,
            me,
            ns,
            agent,
            meas,
            states,
            clock,
            cmd_pub,
            state_pub,
            stats: AgentStats::default(),
            last_meas_tick: None,
            pending: BTreeMap::new(),
            cache: None,
            last_input: Instant::now(),
            idle_exit_s: o.idle_exit_s,
            neighbour_wait_s: o.neighbour_wait_s,
        })
    }

    fn exit(&self) -> AgentExit {
        AgentExit {
            stats: self.stats,
            last_tick: self.cache.as_ref().map(|c| c.0).or(self.last_meas_tick),
        }
    }

    /// The clock's newest word: the pacing, and whether the run has ended.
    fn poll_clock(&mut self) -> (Option<Pacing>, bool) {
        let mut pacing = None;
        let mut ended = false;
        while let Ok(Some(s)) = self.clock.try_recv() {
            match wire::decode::<ClockMsg>(&s.payload().to_bytes(), &self.run, None) {
                Ok(c) => {
                    self.last_input = Instant::now();
                    pacing = Some(c.pacing);
                    ended |= c.phase == Phase::End;
                }
                Err(r) => self.stats.rejected.count(r),
            }
        }
        (pacing, ended)
    }

    fn idle_too_long(&self) -> Result<(), String> {
        let idle = self.last_input.elapsed().as_secs_f64();
        if idle > self.idle_exit_s {
            return Err(format!(
                "servicer {}: nothing from the plant for {idle:.1} s",
                self.id
            ));
        }
        Ok(())
    }

    fn serve(&mut self) -> Result<AgentExit, String> {
        // Wait for the clock to say how the run is paced.
        let pacing = loop {
            let (p, ended) = self.poll_clock();
            if ended {
                return Ok(self.exit());
            }
            if let Some(p) = p {
                break p;
            }
            self.idle_too_long()?;
            std::thread::sleep(Duration::from_millis(5));
        };
        match pacing {
            Pacing::Lockstep => self.serve_lockstep(),
            Pacing::Realtime => self.serve_realtime(),
        }
    }

    /// Decode one measurement sample, counting rejections and gaps.
    fn take_meas(&mut self, s: &Sample) -> Option<MeasMsg> {
        match wire::decode::<MeasMsg>(&s.payload().to_bytes(), &self.run, Some(self.id)) {
            Ok(m) => {
                self.last_input = Instant::now();
                Some(m)
            }
            Err(r) => {
                self.stats.rejected.count(r);
                None
            }
        }
    }

    fn count_meas(&mut self, m: &MeasMsg) {
        self.stats.meas_received += 1;
        if let Some(last) = self.last_meas_tick {
            if m.tick > last + 1 {
                self.stats.meas_gaps += m.tick - last - 1;
            }
        }
        self.last_meas_tick = Some(self.last_meas_tick.map_or(m.tick, |l| l.max(m.tick)));
    }

    /// Decode one neighbour state sample: `None` for our own (looped back) and for a
    /// rejected one (counted).
    fn decode_state(&mut self, s: &Sample) -> Option<StateMsg> {
        let Some(kid) = wire::id_of_key(&self.run, s.key_expr().as_str()) else {
            self.stats.rejected.count(wire::Reject::WrongRun);
            return None;
        };
        if kid == self.id {
            return None;
        }
        match wire::decode::<StateMsg>(&s.payload().to_bytes(), &self.run, Some(kid)) {
            Ok(m) if (1..=self.ns as u32).contains(&m.id) => {
                self.stats.state_received += 1;
                Some(m)
            }
            Ok(m) => {
                self.stats.rejected.count(wire::Reject::WrongId {
                    key: kid,
                    got: m.id,
                });
                None
            }
            Err(r) => {
                self.stats.rejected.count(r);
                None
            }
        }
    }

    /// Decode the queued neighbour state messages; `keep` receives each valid one.
    fn drain_states(&mut self, mut keep: impl FnMut(&mut Self, StateMsg)) {
        while let Ok(Some(s)) = self.states.try_recv() {
            if let Some(m) = self.decode_state(&s) {
                keep(self, m);
            }
        }
    }

    /// Lockstep: keep a neighbour's state message of tick `floor` or later.
    fn keep_pending(&mut self, m: StateMsg, floor: u64) {
        if m.tick < floor {
            return;
        }
        let ns = self.ns;
        let (j, tick) = (m.id as usize - 1, m.tick);
        self.pending.entry(tick).or_insert_with(|| vec![None; ns])[j] = Some(m);
        while self.pending.len() > STATE_TICKS_KEPT {
            self.pending.pop_last();
        }
    }

    fn slot(&self, j: usize) -> usize {
        if j < self.me {
            j
        } else {
            j - 1
        }
    }

    fn state_msg(&self, tick: u64, t_s: f64) -> StateMsg {
        StateMsg {
            v: SCHEMA_VERSION,
            run: self.run.clone(),
            id: self.id,
            tick,
            t_s,
            nav: self.agent.nav_status().into(),
            state: self.agent.state_message().as_ref().map(StateMsg::body),
        }
    }

    fn cmd_msg(
        &self,
        tick: u64,
        t_s: f64,
        mode: ControlMode,
        report: Option<&rvdock::agent::MpcReport>,
    ) -> CmdMsg {
        let c = if mode == ControlMode::Active {
            self.agent.command()
        } else {
            rvdock::agent::Command::zero()
        };
        let planned = report.is_some_and(|r| r.state.planned());
        CmdMsg {
            v: SCHEMA_VERSION,
            run: self.run.clone(),
            id: self.id,
            tick,
            t_s,
            nav: WireNav::from(self.agent.nav_status()),
            force_body_n: [c.force_body_n.x, c.force_body_n.y, c.force_body_n.z],
            torque_body_nm: [c.torque_body_nm.x, c.torque_body_nm.y, c.torque_body_nm.z],
            report: report.map(ReportMsg::from),
            events: if planned {
                self.agent
                    .neighbour_events()
                    .iter()
                    .map(|&(s, e)| (s as u32, e.into()))
                    .collect()
            } else {
                Vec::new()
            },
            rejected_nonfinite: self.agent.rejected_messages(),
            stats: self.stats,
        }
    }

    fn put(&self, p: &Publisher<'static>, bytes: &[u8]) {
        // A put fails only when the session is closing; the plant notices the silence.
        let _ = p.put(bytes.to_vec()).wait();
    }

    fn apply_and_sense(&mut self, m: &MeasMsg) {
        if let Some(a) = m.applied {
            let f = Vector3::from(a.force_body_n);
            let t = Vector3::from(a.torque_body_nm);
            self.agent.applied(&f, &t, m.dt_s);
        }
        if m.listen {
            self.agent.sense(m.t_s, &m.measurements);
        }
    }

    fn plan(&mut self, t_s: f64, mode: ControlMode) -> rvdock::agent::MpcReport {
        match mode {
            ControlMode::Off => self.agent.idle(MpcState::Off),
            ControlMode::Stopped => self.agent.idle(MpcState::Stopped),
            ControlMode::Active => {
                let inbox = std::mem::take(&mut self.inbox);
                let r = self.agent.plan(t_s, &inbox);
                self.inbox = inbox;
                r
            }
        }
    }

    // ---- lockstep ----

    fn serve_lockstep(&mut self) -> Result<AgentExit, String> {
        loop {
            if self.poll_clock().1 {
                return Ok(self.exit());
            }
            let s = match self.meas.recv_timeout(Duration::from_millis(50)) {
                Ok(Some(s)) => s,
                Ok(None) => {
                    self.idle_too_long()?;
                    continue;
                }
                Err(e) => return Err(format!("measurement subscriber: {e}")),
            };
            let Some(m) = self.take_meas(&s) else {
                continue;
            };
            if let Some((t, state, cmd)) = &self.cache {
                if m.tick == *t {
                    if let Some(st) = state {
                        self.put(&self.state_pub, st);
                    }
                    self.put(&self.cmd_pub, cmd);
                    continue;
                }
                if m.tick < *t {
                    continue;
                }
            }
            self.count_meas(&m);
            self.lockstep_tick(&m);
        }
    }

    fn lockstep_tick(&mut self, m: &MeasMsg) {
        self.stats.ticks += 1;
        self.apply_and_sense(m);
        let mut state_bytes = None;
        if m.exchange {
            let own = self.state_msg(m.tick, m.t_s);
            let b = wire::encode(&own);
            self.put(&self.state_pub, &b);
            let sent = self.gather_states(m, &own, &b);
            let substeps = self.sc.sim.substeps.max(1) as u64;
            let step = (m.tick / substeps) as usize;
            let row = self.lockstep_link.exchange(step, m.t_s, &sent);
            self.inbox.copy_from_slice(row);
            state_bytes = Some(b);
        } else if m.mpc_tick {
            self.inbox.iter_mut().for_each(|s| *s = None);
        }
        let report = m.mpc_tick.then(|| self.plan(m.t_s, m.mode));
        let cmd = self.cmd_msg(m.tick, m.t_s, m.mode, report.as_ref());
        let b = wire::encode(&cmd);
        self.put(&self.cmd_pub, &b);
        self.cache = Some((m.tick, state_bytes, b));
    }

    /// The tick's state messages of every servicer (own included), waiting for those of the
    /// peers the plant hears from; one missing after `neighbour_wait_s` counts as not sent.
    fn gather_states(
        &mut self,
        m: &MeasMsg,
        own: &StateMsg,
        own_bytes: &[u8],
    ) -> Vec<Option<NeighbourState>> {
        let tick = m.tick;
        let ns = self.ns;
        let waiting: Vec<usize> = m
            .peers
            .iter()
            .filter_map(|&p| (p >= 1 && p as usize <= ns).then_some(p as usize - 1))
            .filter(|&j| j != self.me)
            .collect();
        let t0 = Instant::now();
        let mut resent = Instant::now();
        loop {
            self.drain_states(|n, s| n.keep_pending(s, tick));
            let have = self.pending.get(&tick);
            let done = waiting
                .iter()
                .all(|&j| have.is_some_and(|v| v[j].is_some()));
            if done || t0.elapsed().as_secs_f64() > self.neighbour_wait_s {
                break;
            }
            if resent.elapsed() > Duration::from_millis(200) {
                self.put(&self.state_pub, own_bytes);
                resent = Instant::now();
            }
            if let Ok(Some(s)) = self.states.recv_timeout(Duration::from_millis(2)) {
                if let Some(m) = self.decode_state(&s) {
                    self.keep_pending(m, tick);
                }
            }
        }
        let got = self.pending.remove(&tick).unwrap_or_else(|| vec![None; ns]);
        self.pending.retain(|&t, _| t > tick);
        (0..ns)
            .map(|j| {
                if j == self.me {
                    own.neighbour_state()
                } else {
                    got[j].as_ref().and_then(StateMsg::neighbour_state)
                }
            })
            .collect()
    }

    // ---- real time ----

    fn serve_realtime(&mut self) -> Result<AgentExit, String> {
        let dt = self.sc.sim.integrator_dt_s;
        let period = Duration::from_secs_f64(dt);
        let watchdog = Duration::from_secs_f64(WATCHDOG_PERIODS * dt);
        let mpc_dt = self.sc.sim.mpc_dt_s;
        // The newest measurement used: (message, when it arrived).
        let mut last: Option<(MeasMsg, Instant)> = None;
        let mut deadline: Option<Instant> = None;
        let mut next_mpc_s: Option<f64> = None;
        loop {
            if self.poll_clock().1 {
                return Ok(self.exit());
            }
            let wait_until = deadline.unwrap_or_else(|| Instant::now() + Duration::from_millis(50));
            let first = match self.meas.recv_deadline(wait_until) {
                Ok(s) => s,
                Err(e) => return Err(format!("measurement subscriber: {e}")),
            };
            // The newest valid measurement queued.
            let mut newest: Option<MeasMsg> = None;
            let mut take = |n: &mut Self, s: Sample| {
                if let Some(m) = n.take_meas(&s) {
                    if newest.as_ref().is_none_or(|o| m.tick > o.tick)
                        && n.last_meas_tick.is_none_or(|t| m.tick > t)
                    {
                        newest = Some(m);
                    }
                }
            };
            if let Some(s) = first {
                take(self, s);
            }
            while let Ok(Some(s)) = self.meas.try_recv() {
                take(self, s);
            }
            let started = Instant::now();
            let fresh = newest.is_some();
            if let Some(m) = newest {
                self.count_meas(&m);
                last = Some((m, started));
            } else if deadline.is_none_or(|d| started < d) {
                // Nothing valid yet, or an early wake-up: no tick.
                if last.is_none() {
                    self.idle_too_long()?;
                }
                continue;
            }
            let Some((m, at)) = last.as_ref() else {
                continue;
            };
            // The agent's clock: the plant's time of the newest measurement, advanced by the
            // wall time since it arrived.
            let t_s = m.t_s + at.elapsed().as_secs_f64();
            let (tick, mode, stale) = (m.tick, m.mode, !fresh);
            self.stats.ticks += 1;
            if fresh {
                let m = m.clone();
                self.apply_and_sense(&m);
            } else {
                self.stats.ticks_without_measurement += 1;
                self.stats.deadline_misses += 1;
                if let Some(a) = m.applied {
                    let (f, t) = (
                        Vector3::from(a.force_body_n),
                        Vector3::from(a.torque_body_nm),
                    );
                    self.agent.applied(&f, &t, dt);
                }
                self.agent.sense(t_s, &Measurements::none());
            }
            if stale {
                self.idle_too_long()?;
            }
            // Neighbour messages through the link model.
            self.drain_states(|n, s| {
                let j = s.id as usize - 1;
                let slot = n.slot(j);
                if let Some(st) = s.neighbour_state() {
                    n.realtime_link.arrive(slot, s.t_s, st);
                }
            });
            // The MPC's own schedule: at the first tick, then every mpc_dt of the agent's clock
            // (a late tick plans at once, and the schedule keeps its grid).
            let report = if next_mpc_s.is_none_or(|n| t_s >= n - 0.5 * dt) {
                let mut k = next_mpc_s.unwrap_or(((t_s + 0.5 * dt) / mpc_dt).floor() * mpc_dt);
                while k <= t_s + 0.5 * dt {
                    k += mpc_dt;
                }
                next_mpc_s = Some(k);
                if self.sc.sim.control == rvdock::scenario::ControlKind::Mpc {
                    let own = self.state_msg(tick, t_s);
                    self.put(&self.state_pub, &wire::encode(&own));
                }
                let mut inbox = std::mem::take(&mut self.inbox);
                self.realtime_link.inbox(t_s, &mut inbox);
                self.inbox = inbox;
                Some(self.plan(t_s, mode))
            } else {
                None
            };
            self.stats.state_lost_link = self.realtime_link.lost + self.realtime_link.overflowed;
            let cmd = self.cmd_msg(tick, t_s, mode, report.as_ref());
            self.put(&self.cmd_pub, &wire::encode(&cmd));
            if started.elapsed() > period {
                self.stats.deadline_misses += 1;
            }
            deadline = Some(match deadline {
                Some(d) if !fresh => d + period,
                _ => started + watchdog,
            });
            if fresh && m_last(&last) {
                return Ok(self.exit());
            }
        }
    }
}

fn m_last(last: &Option<(MeasMsg, Instant)>) -> bool {
    last.as_ref().is_some_and(|(m, _)| m.last)
}

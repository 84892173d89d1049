//! The closed-loop simulation: a [`Plant`], the servicers' flight software (a [`Fleet`]: one
//! [`Agent`] per servicer, in this process or elsewhere), and the observers of the run.
//!
//! # Timing
//!
//! The plant and the servicers' inner loops run at `integrator_dt_s`; every `mpc_dt_s` each
//! agent also runs its MPC, and its correction is held in between (zero-order hold). One
//! sample is recorded per MPC tick, `t = 0, Δt, …, duration` (the last tick also plans, so that
//! its row has a command). Limits, clearances and `Δv` are evaluated at every integrator step
//! ([`Metrics`]). See `docs/design.md`, § Timing.
//!
//! # Stages
//!
//! [`Simulation::step`] advances one integrator step through named stages:
//!
//! 1. **sense**: the plant's sensor chain measures each listening servicer, and its agent
//!    updates its navigation;
//! 2. at an MPC tick, **exchange**: every servicer broadcasts its state message, and the
//!    plant's comms link delivers what arrives;
//! 3. at an MPC tick, **plan**: each agent runs its MPC (or reports why it is idle);
//! 4. **decide**: each agent's inner loop commands a force and a torque;
//! 5. **actuate**: each command passes its servicer's actuator chain, and the agent is told
//!    what was applied;
//! 6. **integrate**: the truth advances by one step;
//! 7. **evaluate**: the monitors see the new state.
//!
//! The last MPC tick runs stages 1–5 without applying anything, records its sample, and ends
//! the run. Faults are not stages: each acts inside the plant's effect where it physically
//! acts (a sensor, an actuator, the link), except a stopped controller, whose agent the
//! simulation no longer asks for commands.

mod events;
mod fleet;
pub mod monitor;
mod outdir;
mod output;
mod summary;

pub use events::{
    EventKind, EventLog, FaultEvent, FaultReport, MessageStats, NavStats, MAX_EVENTS,
};
pub use fleet::{Agents, ControlMode, Fleet, FleetTick};
pub use monitor::{Metrics, Monitor, NavAxes, Recorder, ServicerSample, TargetSample};
pub use outdir::{
    prepare_output_dir, prepare_output_dir_for, DirOp, OutputDirError, RUN_DIRS,
    RUN_DIR_EXTENSIONS, RUN_FILES,
};
pub(crate) use output::write_atomic;
pub use output::{write_run, OutputError, TARGET_CSV_HEADER, TRAJECTORY_CSV_HEADER};
pub use summary::{MpcStats, PairSummary, ServicerSummary, Summary, Violations};

use nalgebra::Vector3;
use std::time::Instant;

use crate::agent::{Agent, AgentError, Measurements, MpcReport, MpcState, NavStatus};
use crate::control::{NeighbourState, TrackerEvent};
use crate::plant::{Actuation, Plant, PlantError};
use crate::qp::QpSolver;
use crate::scenario::{ControlKind, NavFaultMode, Scenario};

pub use crate::plant::{Perturbations, ServicerPerturbation};

/// Everything a run produced.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// Samples, ordered by time then id.
    pub samples: Vec<ServicerSample>,
    /// Target samples, one per MPC step.
    pub target: Vec<TargetSample>,
    /// The summary written to `summary.json`.
    pub summary: Summary,
}

/// Why a run could not start. (Once started, a run always finishes.)
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A servicer's prediction model could not be built.
    #[error("servicer {id}: {source}")]
    Model {
        /// 1-based id.
        id: usize,
        /// The cause.
        source: crate::control::model::ModelError,
    },
    /// A servicer's flight software could not be built.
    #[error(transparent)]
    Agent(#[from] AgentError),
    /// The plant could not be built.
    #[error(transparent)]
    Plant(#[from] PlantError),
}

/// The fault acting on one servicer at an MPC tick, for `trajectory.csv`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultLabel {
    /// None.
    None,
    /// Its controller has stopped.
    Stopped,
    /// Its navigation delivers nothing.
    NavDropout,
    /// Its navigation delivers NaN.
    NavNan,
    /// An actuator fault has begun.
    Actuator,
    /// The comms link is faulty.
    Comms,
}

impl FaultLabel {
    /// The name written to `trajectory.csv`.
    pub fn as_str(self) -> &'static str {
        match self {
            FaultLabel::None => "none",
            FaultLabel::Stopped => "stopped",
            FaultLabel::NavDropout => "nav_dropout",
            FaultLabel::NavNan => "nav_nan",
            FaultLabel::Actuator => "actuator",
            FaultLabel::Comms => "comms",
        }
    }
}

/// A steppable closed-loop run of one scenario.
#[derive(Debug)]
pub struct Simulation {
    integrator_dt_s: f64,
    mpc_dt_s: f64,
    substeps: usize,
    mpc_steps: usize,
    control: bool,
    plant: Plant,
    fleet: Box<dyn Fleet>,
    ports_m: Vec<Vector3<f64>>,
    /// Per servicer, when its controller stops (the earliest `[[faults.stop_control]]`).
    stop_at_s: Vec<Option<f64>>,
    modes: Vec<ControlMode>,
    /// Per servicer, whether it listens at the tick being handled.
    listening: Vec<bool>,
    log: EventLog,
    /// Integrator steps taken.
    tick: usize,
    t_s: f64,
    started: bool,
    finished: bool,
    measurements: Vec<Measurements>,
    nav_was: Vec<NavStatus>,
    /// Per servicer, its navigation status at its last measurement.
    nav_now: Vec<NavStatus>,
    sent: Vec<Option<NeighbourState>>,
    inbox: Vec<Vec<Option<NeighbourState>>>,
    reports: Vec<MpcReport>,
    actuation: Vec<Actuation>,
    forces: Vec<Vector3<f64>>,
    torques: Vec<Vector3<f64>>,
    wall: Instant,
}

/// Supplies servicer `i`'s QP backend (0-based; `None`: the scenario's choice).
pub type SolverFactory<'a> = Box<dyn FnMut(usize) -> Option<Box<dyn QpSolver>> + 'a>;

/// Builds a [`Simulation`]: the scenario, and optionally the plant's perturbations and the
/// servicers' QP backends.
#[must_use]
pub struct SimulationBuilder<'a> {
    sc: &'a Scenario,
    perturbations: Option<&'a Perturbations>,
    solver_for: Option<SolverFactory<'a>>,
}

impl<'a> SimulationBuilder<'a> {
    /// The plant departs from the scenario by `p` ([`Plant::perturbed`]).
    pub fn with_perturbations(mut self, p: &'a Perturbations) -> Self {
        self.perturbations = Some(p);
        self
    }

    /// `solver_for(i)` may supply servicer `i`'s QP backend (0-based; `None`: the scenario's
    /// choice). Tests inject faulty backends, the bench a recording one.
    pub fn with_solvers(
        mut self,
        solver_for: impl FnMut(usize) -> Option<Box<dyn QpSolver>> + 'a,
    ) -> Self {
        self.solver_for = Some(Box::new(solver_for));
        self
    }

    /// Build the plant and every agent.
    pub fn build(self) -> Result<Simulation, SimError> {
        let sc = self.sc;
        let plant = match self.perturbations {
            Some(p) => Plant::perturbed(sc, p)?,
            None => Plant::new(sc)?,
        };
        let mut solver_for = self.solver_for;
        let mut agents = Vec::with_capacity(sc.servicers.len());
        for (i, s) in sc.servicers.iter().enumerate() {
            let cfg = sc
                .agent_config(i)
                .map_err(|source| SimError::Model { id: s.id, source })?;
            let solver = solver_for.as_mut().and_then(|f| f(i));
            agents.push(match solver {
                Some(solver) => Agent::with_solver(cfg, solver),
                None => Agent::new_among(cfg, &agents)?,
            });
        }
        let fleet = Agents::new(agents, sc.sim.integrator_dt_s);
        Ok(Simulation::from_parts(sc, plant, Box::new(fleet)))
    }

    /// Build the plant, and drive `fleet` as the servicers' flight software instead of agents
    /// in this process (it must have one servicer per scenario servicer, in id order).
    pub fn build_with_fleet(self, fleet: Box<dyn Fleet>) -> Result<Simulation, SimError> {
        let sc = self.sc;
        let plant = match self.perturbations {
            Some(p) => Plant::perturbed(sc, p)?,
            None => Plant::new(sc)?,
        };
        Ok(Simulation::from_parts(sc, plant, fleet))
    }
}

impl Simulation {
    /// The nominal simulation of `sc`.
    pub fn new(sc: &Scenario) -> Result<Self, SimError> {
        Self::builder(sc).build()
    }

    /// A builder for `sc` (perturbations, QP backends).
    pub fn builder(sc: &Scenario) -> SimulationBuilder<'_> {
        SimulationBuilder {
            sc,
            perturbations: None,
            solver_for: None,
        }
    }

    fn from_parts(sc: &Scenario, plant: Plant, fleet: Box<dyn Fleet>) -> Self {
        let ns = fleet.servicers();
        let control = sc.sim.control == ControlKind::Mpc;
        let stop_at_s = (0..ns)
            .map(|i| {
                sc.faults
                    .stop_control
                    .iter()
                    .filter(|s| s.servicer == i + 1)
                    .map(|s| s.start_s)
                    .fold(None, |a: Option<f64>, b| Some(a.map_or(b, |a| a.min(b))))
            })
            .collect();
        // What an agent reports before its first MPC tick: idle, at its initial r_hold.
        let initial = MpcReport {
            state: if control {
                MpcState::NavLost
            } else {
                MpcState::Off
            },
            outcome: None,
            plan_us: 0.0,
            holding_radius_m: sc.controller.holding_radius_initial_m,
            drifting_neighbours: 0,
            max_neighbour_age_s: 0.0,
        };
        let zero = Vector3::zeros();
        Self {
            integrator_dt_s: sc.sim.integrator_dt_s,
            mpc_dt_s: sc.sim.mpc_dt_s,
            substeps: sc.sim.substeps,
            mpc_steps: sc.sim.mpc_steps,
            control,
            plant,
            ports_m: sc.servicers.iter().map(|s| s.docking_port_m).collect(),
            fleet,
            stop_at_s,
            modes: vec![
                if control {
                    ControlMode::Active
                } else {
                    ControlMode::Off
                };
                ns
            ],
            listening: vec![false; ns],
            log: EventLog::new(ns, !sc.faults.is_empty()),
            tick: 0,
            t_s: 0.0,
            started: false,
            finished: false,
            measurements: vec![Measurements::none(); ns],
            nav_was: vec![NavStatus::Measured; ns],
            nav_now: vec![NavStatus::Lost; ns],
            sent: Vec::with_capacity(ns),
            inbox: vec![vec![None; ns.saturating_sub(1)]; ns],
            reports: vec![initial; ns],
            actuation: vec![
                Actuation {
                    force_cmd_n: zero,
                    torque_cmd_nm: zero,
                    blocked: false,
                    force_saturated_n: zero,
                    torque_saturated_nm: zero,
                    saturated: false,
                    fault_clipped: false,
                    force_n: zero,
                    torque_nm: zero,
                };
                ns
            ],
            forces: vec![zero; ns],
            torques: vec![zero; ns],
            wall: Instant::now(),
        }
    }

    /// Advance one integrator step through the stages of the [module docs](self), telling
    /// `monitor` what happened. Returns `false` once the run has ended: the call that handles
    /// the last MPC tick records its sample and integrates nothing.
    pub fn step(&mut self, monitor: &mut impl Monitor) -> bool {
        if self.finished {
            return false;
        }
        if !self.started {
            self.started = true;
            self.wall = Instant::now();
            monitor.on_start(self);
        }
        let step = self.tick / self.substeps;
        let sub = self.tick % self.substeps;
        // The same sum at every tick (not an accumulated time), so that the tick times carry
        // no drift.
        let t = step as f64 * self.mpc_dt_s + sub as f64 * self.integrator_dt_s;
        self.t_s = t;
        let mpc_tick = sub == 0;
        let last = mpc_tick && step == self.mpc_steps;
        if mpc_tick {
            self.update_modes(t);
        }
        self.sense(self.tick, t, mpc_tick, last);
        if mpc_tick {
            self.log_stops(t);
        }
        if !last {
            self.count_nav(t);
        }
        if mpc_tick {
            if self.control {
                self.exchange(step, t);
            }
            self.plan(t);
        }
        self.decide_and_actuate(t, !last);
        if mpc_tick {
            monitor.on_sample(self);
        }
        if last {
            self.finished = true;
            return false;
        }
        monitor.on_inputs(self);
        self.integrate();
        self.t_s = t + self.integrator_dt_s;
        self.tick += 1;
        monitor.on_state(self);
        true
    }

    /// Step until the run ends.
    pub fn run_to_end(&mut self, monitor: &mut impl Monitor) {
        while self.step(monitor) {}
    }

    /// Stage 1: the measurements of every servicer that listens at `t` (all at an MPC tick;
    /// between ticks, those that control), and their navigation updates.
    fn sense(&mut self, tick: usize, t: f64, mpc_tick: bool, last: bool) {
        for i in 0..self.modes.len() {
            self.listening[i] = mpc_tick || self.modes[i] == ControlMode::Active;
            if self.listening[i] {
                self.measurements[i] = self.plant.measure(i, t, &mut self.log);
            }
        }
        let tick = FleetTick {
            tick,
            t_s: t,
            mpc_tick,
            last,
        };
        self.fleet
            .sense(&tick, &self.modes, &self.listening, &self.measurements);
        for i in 0..self.modes.len() {
            if self.listening[i] {
                self.nav_now[i] = self.fleet.nav_status(i);
            }
        }
    }

    /// At an MPC tick: which controllers have stopped (the fleet is told at this tick's
    /// [`Fleet::sense`]; the events are logged after the tick's sensor events).
    fn update_modes(&mut self, t: f64) {
        if !self.control {
            return;
        }
        for i in 0..self.modes.len() {
            if self.stop_at_s[i].is_some_and(|t0| t >= t0 - 1e-9) {
                self.modes[i] = ControlMode::Stopped;
            }
        }
    }

    /// The events of the controllers that stopped at this MPC tick.
    fn log_stops(&mut self, t: f64) {
        for i in 0..self.modes.len() {
            let Some(t0) = self.stop_at_s[i] else {
                continue;
            };
            if self.modes[i] == ControlMode::Stopped
                && self.log.counts.control_stopped_at_s[i].is_none()
            {
                self.log.counts.control_stopped_at_s[i] = Some(t0);
                self.log.push(
                    t,
                    i + 1,
                    EventKind::ControlStopped,
                    format!(
                        "servicer {}'s controller stopped: no force, no torque, it drifts",
                        i + 1
                    ),
                );
            }
        }
    }

    /// The navigation statuses of the servicers that control, counted per integrator step,
    /// with an event at every change.
    fn count_nav(&mut self, t: f64) {
        for i in 0..self.modes.len() {
            if self.modes[i] != ControlMode::Active {
                continue;
            }
            let s = self.nav_now[i];
            let nav = &mut self.log.counts.nav;
            match s {
                NavStatus::Measured => {}
                NavStatus::DeadReckoned => nav.dead_reckoned_steps += 1,
                NavStatus::Rejected => nav.rejected_steps += 1,
                NavStatus::Lost => nav.lost_steps += 1,
            }
            if s != self.nav_was[i] {
                let (kind, detail) = match s {
                    NavStatus::Measured => (EventKind::NavRecovered, "valid measurements again"),
                    NavStatus::DeadReckoned => (
                        EventKind::NavDeadReckoning,
                        "no measurement: dead-reckoning the last valid one",
                    ),
                    NavStatus::Rejected => (
                        EventKind::NavMeasurementRejected,
                        "non-finite measurement discarded: dead-reckoning the last valid one",
                    ),
                    NavStatus::Lost => (
                        EventKind::NavLost,
                        "no valid estimate: zero command, MPC idle",
                    ),
                };
                self.log.push(t, i + 1, kind, detail.to_owned());
                self.nav_was[i] = s;
            }
        }
    }

    /// Stage 2: every servicer's state message over the comms link.
    fn exchange(&mut self, step: usize, t: f64) {
        self.sent.clear();
        for i in 0..self.modes.len() {
            let m = self.fleet.state_message(i);
            self.sent.push(m);
        }
        self.plant
            .exchange(step, t, &self.sent, &mut self.inbox, &mut self.log);
    }

    /// Stage 3: each agent's MPC tick.
    fn plan(&mut self, t: f64) {
        for i in 0..self.modes.len() {
            let mode = self.modes[i];
            let r = self.fleet.plan(i, t, mode, &self.inbox[i]);
            if mode == ControlMode::Active && r.state.planned() {
                for &(slot, e) in self.fleet.neighbour_events(i) {
                    let j = if slot < i { slot } else { slot + 1 };
                    tracker_event(&mut self.log, t, i, j, e);
                }
                let m = &mut self.log.counts.messages;
                m.max_age_used_s = m.max_age_used_s.max(r.max_neighbour_age_s);
            }
            self.reports[i] = r;
        }
    }

    /// Stages 4 and 5: commands through the actuator chains; when `apply`, the agents are
    /// told what was applied and the plant's effects record what they did.
    fn decide_and_actuate(&mut self, t: f64, apply: bool) {
        for i in 0..self.modes.len() {
            let c = match self.modes[i] {
                ControlMode::Active => self.fleet.command(i),
                ControlMode::Off | ControlMode::Stopped => crate::agent::Command::zero(),
            };
            let log = apply.then_some(&mut self.log);
            let a = self
                .plant
                .actuate(i, t, &c.force_body_n, &c.torque_body_nm, log);
            if apply {
                self.fleet
                    .applied(i, &a.force_saturated_n, &a.torque_saturated_nm);
                self.forces[i] = a.force_n;
                self.torques[i] = a.torque_nm;
            }
            self.actuation[i] = a;
        }
    }

    /// Stage 6.
    fn integrate(&mut self) {
        self.plant
            .step(&self.forces, &self.torques, self.integrator_dt_s);
    }

    /// The current time (s): of the tick being handled, or after an integrator step, of the
    /// state it reached.
    pub fn time_s(&self) -> f64 {
        self.t_s
    }

    /// The integrator step (s).
    pub fn integrator_dt_s(&self) -> f64 {
        self.integrator_dt_s
    }

    /// Whether the run has ended.
    pub fn finished(&self) -> bool {
        self.finished
    }

    /// Number of servicers.
    pub fn servicers(&self) -> usize {
        self.modes.len()
    }

    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// Servicer `i`'s flight software, when it runs in this process (`None` for a remote
    /// [`Fleet`]).
    pub fn agent(&self, i: usize) -> Option<&Agent> {
        self.fleet.agent(i)
    }

    /// Servicer `i`'s flight software, mutable, when it runs in this process (benchmarks and
    /// tools re-plan with it; the agent still sees only what its API hands it).
    pub fn agent_mut(&mut self, i: usize) -> Option<&mut Agent> {
        self.fleet.agent_mut(i)
    }

    /// The servicers' flight software.
    pub fn fleet(&self) -> &dyn Fleet {
        self.fleet.as_ref()
    }

    /// The servicers' flight software, mutable.
    pub fn fleet_mut(&mut self) -> &mut dyn Fleet {
        self.fleet.as_mut()
    }

    /// What servicer `i`'s sensors delivered at its last measurement.
    pub fn measurements(&self, i: usize) -> &Measurements {
        &self.measurements[i]
    }

    /// The neighbour messages servicer `i` received at the last MPC tick (slot order).
    pub fn inbox(&self, i: usize) -> &[Option<NeighbourState>] {
        &self.inbox[i]
    }

    /// Servicer `i`'s docking port (m, target body).
    pub fn docking_port_m(&self, i: usize) -> Vector3<f64> {
        self.ports_m[i]
    }

    /// Servicer `i`'s report of its last MPC tick.
    pub fn report(&self, i: usize) -> &MpcReport {
        &self.reports[i]
    }

    /// Servicer `i`'s current holding radius (m), as its last report gave it.
    pub fn holding_radius_m(&self, i: usize) -> f64 {
        self.reports[i].holding_radius_m
    }

    /// Servicer `i`'s navigation status at its last measurement.
    pub fn nav_status(&self, i: usize) -> NavStatus {
        self.nav_now[i]
    }

    /// Servicer `i`'s actuation at the current tick.
    pub fn actuation(&self, i: usize) -> &Actuation {
        &self.actuation[i]
    }

    /// The fault acting on servicer `i` now (the first of: stopped, a navigation fault, an
    /// actuator fault, a faulty comms link).
    pub fn fault_label(&self, i: usize) -> FaultLabel {
        let t = self.t_s;
        if self.modes[i] == ControlMode::Stopped {
            return FaultLabel::Stopped;
        }
        match self.plant.sensors().fault(i, t) {
            Some(NavFaultMode::Dropout) => return FaultLabel::NavDropout,
            Some(NavFaultMode::Nan) => return FaultLabel::NavNan,
            None => {}
        }
        if self.plant.actuator(i).faulty(t) {
            return FaultLabel::Actuator;
        }
        if self.control && self.plant.comms().faulty(t) {
            return FaultLabel::Comms;
        }
        FaultLabel::None
    }

    /// The event log so far.
    pub fn events(&self) -> &EventLog {
        &self.log
    }

    /// Wall time since the first step (s).
    pub fn wall_s(&self) -> f64 {
        self.wall.elapsed().as_secs_f64()
    }

    /// The event log, with the agents' counts of rejected messages added.
    pub fn into_fault_report(self) -> FaultReport {
        let mut r = self.log.into_report();
        r.messages.rejected_nonfinite += self.fleet.rejected_messages();
        r
    }
}

fn tracker_event(log: &mut EventLog, t: f64, observer: usize, neighbour: usize, e: TrackerEvent) {
    let (kind, detail) = match e {
        TrackerEvent::DriftDetected => {
            log.counts.drift_detections += 1;
            (
                EventKind::NeighbourDriftDetected,
                format!(
                    "servicer {} sees servicer {} drifting: predicts it by free drift",
                    observer + 1,
                    neighbour + 1
                ),
            )
        }
        TrackerEvent::DriftCleared => (
            EventKind::NeighbourDriftCleared,
            format!(
                "servicer {} sees servicer {} thrusting again: back to its stabilized model",
                observer + 1,
                neighbour + 1
            ),
        ),
        TrackerEvent::Silent => (
            EventKind::NeighbourSilent,
            format!(
                "servicer {} hears nothing from servicer {}: predicts it by free drift from its last message",
                observer + 1,
                neighbour + 1
            ),
        ),
        TrackerEvent::Heard => (
            EventKind::NeighbourHeard,
            format!(
                "servicer {} hears servicer {} again",
                observer + 1,
                neighbour + 1
            ),
        ),
    };
    log.push(t, observer + 1, kind, detail);
}

/// Run a scenario to the end with a recorder and the metrics, and summarize it.
pub fn run_simulation(sc: &Scenario, mut sim: Simulation) -> RunResult {
    let mut monitors = (Recorder::new(sc), Metrics::new(sc));
    sim.run_to_end(&mut monitors);
    let wall_s = sim.wall_s();
    let faults = sim.into_fault_report();
    let (rec, metrics) = monitors;
    let summary = summary::summarize(sc, &rec, &metrics, wall_s, faults);
    RunResult {
        samples: rec.samples,
        target: rec.target,
        summary,
    }
}

/// Run a scenario with the backend it names.
pub fn run(sc: &Scenario) -> Result<RunResult, SimError> {
    Ok(run_simulation(sc, Simulation::new(sc)?))
}

/// Run a scenario; `solver_for(i)` may supply servicer i's QP backend (0-based; `None`: the
/// scenario's choice). Tests use it to inject faults.
pub fn run_with(
    sc: &Scenario,
    solver_for: impl FnMut(usize) -> Option<Box<dyn QpSolver>>,
) -> Result<RunResult, SimError> {
    Ok(run_simulation(
        sc,
        Simulation::builder(sc).with_solvers(solver_for).build()?,
    ))
}

/// Run a scenario whose plant departs from it by `p` ([`Perturbations`]): the agents are
/// built from `sc` (the nominal model), the plant from `sc` with `p` applied. With
/// [`Perturbations::none`] this is bitwise [`run`].
pub fn run_perturbed(sc: &Scenario, p: &Perturbations) -> Result<RunResult, SimError> {
    Ok(run_simulation(
        sc,
        Simulation::builder(sc).with_perturbations(p).build()?,
    ))
}

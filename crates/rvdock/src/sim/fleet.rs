//! The servicers' flight software as the [`Simulation`](super::Simulation) drives it.
//!
//! A [`Fleet`] is the simulation's only path to the agents. It receives the calls of the
//! [agent tick](crate::agent) for every servicer, stage by stage, so that the simulation keeps
//! one order of effects and events whatever runs the agents:
//!
//! - [`Agents`], the agents in this process, each called directly (`rvdock run`);
//! - a remote fleet (the `rvdock-node` crate), whose agents are processes on a middleware. In
//!   lockstep it hands over the tick's measurements at [`Fleet::sense`] and blocks in the
//!   first call that needs an agent's answer until that answer arrives; in real time it
//!   returns the newest answer received, however old.
//!
//! A fleet never sees the truth: [`Fleet::sense`] hands it what the sensors delivered, and
//! [`Fleet::applied`] what the actuators applied.

use nalgebra::Vector3;

use crate::agent::{Agent, Command, Measurements, MpcReport, MpcState, NavStatus};
use crate::control::{NeighbourState, TrackerEvent};

/// What the simulation asks of one servicer's flight software.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControlMode {
    /// Controlling.
    Active,
    /// Control is off for the run.
    Off,
    /// Its controller stopped (a fault); navigation and messages go on.
    Stopped,
}

/// One control tick as the fleet is told of it at [`Fleet::sense`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FleetTick {
    /// Integrator steps taken before this tick.
    pub tick: usize,
    /// Its time (s).
    pub t_s: f64,
    /// Whether the MPC runs at this tick (and, with control, the state messages are exchanged).
    pub mpc_tick: bool,
    /// Whether this is the last tick of the run (it plans and commands, nothing is applied).
    pub last: bool,
}

/// The flight software of every servicer of a run, as the simulation drives it.
///
/// Per control tick the simulation calls, in this order: [`sense`](Fleet::sense) once;
/// [`nav_status`](Fleet::nav_status) for the servicers that control; at an MPC tick with
/// control, [`state_message`](Fleet::state_message) for every servicer; at an MPC tick,
/// [`plan`](Fleet::plan) (and [`neighbour_events`](Fleet::neighbour_events)) for every
/// servicer; [`command`](Fleet::command) for the servicers that control; and unless the tick
/// is the last, [`applied`](Fleet::applied) for every servicer. Servicer indices are 0-based.
pub trait Fleet: std::fmt::Debug + Send {
    /// Number of servicers.
    fn servicers(&self) -> usize;

    /// The tick's sensor outputs: `measurements[i]` reaches servicer `i` when `listening[i]`;
    /// `modes[i]` is what the simulation asks of it at this tick.
    fn sense(
        &mut self,
        tick: &FleetTick,
        modes: &[ControlMode],
        listening: &[bool],
        measurements: &[Measurements],
    );

    /// What servicer `i`'s navigation made of its last measurement.
    fn nav_status(&mut self, i: usize) -> NavStatus;

    /// The state message servicer `i` broadcasts at this MPC tick.
    fn state_message(&mut self, i: usize) -> Option<NeighbourState>;

    /// Servicer `i`'s MPC tick at `t_s` (s): it plans with `inbox` (one slot per neighbour, in
    /// id order) when `mode` is [`ControlMode::Active`], and idles otherwise.
    fn plan(
        &mut self,
        i: usize,
        t_s: f64,
        mode: ControlMode,
        inbox: &[Option<NeighbourState>],
    ) -> MpcReport;

    /// What servicer `i`'s neighbour trackers noticed at its last plan: (slot, event).
    fn neighbour_events(&self, i: usize) -> &[(usize, TrackerEvent)];

    /// Servicer `i`'s inner-loop command at this tick.
    fn command(&mut self, i: usize) -> Command;

    /// What servicer `i`'s actuators applied over the next `dt_s` (s), after saturation.
    fn applied(&mut self, i: usize, force_body_n: &Vector3<f64>, torque_body_nm: &Vector3<f64>);

    /// Neighbour messages the servicers dropped as non-finite, in total.
    fn rejected_messages(&self) -> u64;

    /// Servicer `i`'s agent, when it runs in this process.
    fn agent(&self, _i: usize) -> Option<&Agent> {
        None
    }

    /// Servicer `i`'s agent, mutable, when it runs in this process.
    fn agent_mut(&mut self, _i: usize) -> Option<&mut Agent> {
        None
    }
}

/// The agents in this process, called directly.
#[derive(Debug)]
pub struct Agents {
    agents: Vec<Agent>,
    dt_s: f64,
}

impl Agents {
    /// The fleet of `agents` (in id order), driven at the integrator step `dt_s` (s).
    pub fn new(agents: Vec<Agent>, dt_s: f64) -> Self {
        Self { agents, dt_s }
    }
}

impl Fleet for Agents {
    fn servicers(&self) -> usize {
        self.agents.len()
    }

    fn sense(
        &mut self,
        tick: &FleetTick,
        _modes: &[ControlMode],
        listening: &[bool],
        measurements: &[Measurements],
    ) {
        for (i, a) in self.agents.iter_mut().enumerate() {
            if listening[i] {
                a.sense(tick.t_s, &measurements[i]);
            }
        }
    }

    fn nav_status(&mut self, i: usize) -> NavStatus {
        self.agents[i].nav_status()
    }

    fn state_message(&mut self, i: usize) -> Option<NeighbourState> {
        self.agents[i].state_message()
    }

    fn plan(
        &mut self,
        i: usize,
        t_s: f64,
        mode: ControlMode,
        inbox: &[Option<NeighbourState>],
    ) -> MpcReport {
        let a = &mut self.agents[i];
        match mode {
            ControlMode::Off => a.idle(MpcState::Off),
            ControlMode::Stopped => a.idle(MpcState::Stopped),
            ControlMode::Active => a.plan(t_s, inbox),
        }
    }

    fn neighbour_events(&self, i: usize) -> &[(usize, TrackerEvent)] {
        self.agents[i].neighbour_events()
    }

    fn command(&mut self, i: usize) -> Command {
        self.agents[i].command()
    }

    fn applied(&mut self, i: usize, force_body_n: &Vector3<f64>, torque_body_nm: &Vector3<f64>) {
        self.agents[i].applied(force_body_n, torque_body_nm, self.dt_s);
    }

    fn rejected_messages(&self) -> u64 {
        self.agents.iter().map(Agent::rejected_messages).sum()
    }

    fn agent(&self, i: usize) -> Option<&Agent> {
        self.agents.get(i)
    }

    fn agent_mut(&mut self, i: usize) -> Option<&mut Agent> {
        self.agents.get_mut(i)
    }
}

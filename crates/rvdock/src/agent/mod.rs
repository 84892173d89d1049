//! One servicer's on-board guidance, navigation and control: the unit of flight software.
//!
//! An [`Agent`] is built from one [`AgentConfig`] (what the servicer knows before the run: its
//! nominal vehicle, its gains and limits, its docking port, the obstacle map, how many
//! neighbours it may hear from; [`crate::scenario::Scenario::agent_config`] builds it from a
//! scenario). It owns everything on board: its navigation ([`nav`]: the guard and the dead
//! reckoning), its MPC and inner loop, its holding-radius schedule, its neighbour trackers and
//! the decision to stay idle when it has no navigation.
//!
//! # The decentralization boundary
//!
//! The paper's decentralization is a property of this API, not a convention. At run time an
//! agent's only inputs are its own sensors' [`Measurements`], the [`NeighbourState`] messages
//! that reach it (each neighbour's *current* relative position and velocity and its docking
//! port, with the message's age), and what its actuators report they applied. There is no way
//! to hand it another servicer's plan, its inputs, or any truth state.
//!
//! # The embedding API
//!
//! A caller's loop (rvdock's own [`crate::sim::Simulation`], a process on a middleware, or a
//! Python simulator such as Basilisk) drives an agent at its control rate (the integrator
//! step, 100 Hz in the paper) and every `mpc_dt_s` (10 Hz) also runs its MPC:
//!
//! ```text
//! every control tick t:
//!     agent.sense(t, &measurements)                  // navigation update
//!     if t is an MPC tick:
//!         broadcast agent.state_message()            // to every neighbour
//!         agent.plan(t, &inbox)                      // inbox: one slot per neighbour
//!     command = agent.command()                      // inner loop, correction held
//!     (actuators saturate and apply it over the next step)
//!     agent.applied(force, torque, dt)               // what the actuators report
//! ```
//!
//! The messages of one MPC tick are exchanged after every servicer has sensed and before any
//! plans, so that each plans with its neighbours' states of the same instant (as the paper
//! assumes); a message that arrives late is simply older ([`NeighbourState::age_s`]).
//!
//! On rvdock's own [`Plant`](crate::plant::Plant), one servicer alone for 5 s:
//!
//! ```
//! use rvdock::agent::Agent;
//! use rvdock::plant::Plant;
//! use rvdock::scenario::Scenario;
//! use rvdock::sim::EventLog;
//!
//! let mut sc = Scenario::paper();
//! sc.servicers.truncate(1);
//! let mut plant = Plant::new(&sc)?;
//! let mut agent = Agent::new(sc.agent_config(0)?)?;
//! let mut log = EventLog::default();
//! let dt = sc.sim.integrator_dt_s;
//! for k in 0..500 {
//!     let t = k as f64 * dt;
//!     agent.sense(t, &plant.measure(0, t, &mut log));
//!     if k % sc.sim.substeps == 0 {
//!         agent.plan(t, &[]); // no neighbours to hear from
//!     }
//!     let c = agent.command();
//!     let a = plant.actuate(0, t, &c.force_body_n, &c.torque_body_nm, Some(&mut log));
//!     agent.applied(&a.force_saturated_n, &a.torque_saturated_nm, dt);
//!     plant.step(&[a.force_n], &[a.torque_nm], dt);
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! `examples/embed_agent.rs` flies an agent in a plant written by hand, with nothing of
//! rvdock's, as a Basilisk or testbed user would.

pub mod approach;
pub mod filter;
pub mod nav;

pub use approach::ApproachAim;

use nalgebra::Vector3;
use std::time::Instant;

pub use filter::{FilterSettings, NavFilter, NavSigmas, NavigationSettings};
pub use nav::{Measurement, Measurements, NavGuard, NavStatus};

use crate::control::inner::{tracking_error, InnerLoop, OwnState};
use crate::control::model::{Input6, State12};
use crate::control::mpc::{
    DriftDetection, Mpc, MpcInput, MpcOutcome, MpcSetup, MpcStatus, NavQuality, NeighbourState,
    NeighbourTracker, TrackerEvent,
};
use crate::control::reference::TargetView;
use crate::qp::{ActiveSetSettingsError, QpSolver};

/// The inner-loop command at one control tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// Body force (N), before saturation.
    pub force_body_n: Vector3<f64>,
    /// Body torque (N m), before saturation.
    pub torque_body_nm: Vector3<f64>,
    /// The tracking error the command was computed from (zero when the agent is idle).
    pub error: State12,
}

impl Command {
    /// No force, no torque.
    pub fn zero() -> Self {
        Self {
            force_body_n: Vector3::zeros(),
            torque_body_nm: Vector3::zeros(),
            error: State12::zeros(),
        }
    }
}

/// The holding-radius schedule (paper §II-D): when `‖r‖ − r_hold ≤ η`, `r_hold ←
/// max(γ r_hold, r_hold,min)`, checked once per MPC step before the solve, and never below
/// the floor `floor` sets at the servicer's direction ([`HoldingRadius::floor_m`]; a floor
/// above the current `r_hold` holds it where it is: the radius never grows).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoldingRadius {
    /// Current `r_hold` (m).
    pub radius_m: f64,
    /// `r_hold,min` (m).
    pub min_m: f64,
    /// `γ`.
    pub scale: f64,
    /// `η` (m).
    pub eval_distance_m: f64,
    /// Where the radius may come down to `r_hold,min`.
    pub floor: HoldingFloorKind,
    /// `d`, the clearance kept from a servicer docked at a neighbour's port (m): `r_CAS`.
    pub clearance_m: f64,
}

/// Where over the port sphere the holding radius may shrink to `r_hold,min` (`[controller]
/// holding_radius_floor`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HoldingFloorKind {
    /// Everywhere (the paper's schedule).
    #[default]
    None,
    /// Below `r_cell = r_hold,min + d` only while the servicer is over its own cell of the
    /// port sphere ([`in_own_cell`]): above `r_cell` it passes over any servicer docked at
    /// `r_hold,min`; below, it would slide along the sphere through them.
    OwnCell,
    /// Not below the radius at which the servicer's direction clears, by `d`, a servicer
    /// docked at every neighbour's port ([`port_clearance_radius`]): a funnel that is
    /// `‖p_j‖ + d` over a neighbour's port, lower between ports, and `r_hold,min` near the
    /// servicer's own port.
    PortClearance,
}

impl HoldingFloorKind {
    /// The paper's schedule.
    pub fn is_none(&self) -> bool {
        *self == Self::None
    }
}

impl HoldingRadius {
    /// Apply the schedule for a servicer at distance `distance_m` from the target centre,
    /// with `floor_m` the floor at its direction ([`HoldingRadius::floor_m`]).
    pub fn update(&mut self, distance_m: f64, floor_m: f64) {
        if distance_m - self.radius_m <= self.eval_distance_m {
            let r = (self.scale * self.radius_m).max(self.min_m);
            self.radius_m = r.max(self.radius_m.min(floor_m));
        }
    }

    /// The floor of the schedule for a servicer at `rho` (target body, m) docking at
    /// `port_m`, with its neighbours' ports.
    pub fn floor_m<'a>(
        &self,
        rho: &Vector3<f64>,
        port_m: &Vector3<f64>,
        neighbour_ports_m: impl IntoIterator<Item = &'a Vector3<f64>>,
    ) -> f64 {
        match self.floor {
            HoldingFloorKind::None => self.min_m,
            HoldingFloorKind::OwnCell => {
                if in_own_cell(rho, port_m, neighbour_ports_m) {
                    self.min_m
                } else {
                    self.min_m + self.clearance_m
                }
            }
            HoldingFloorKind::PortClearance => {
                port_clearance_radius(rho, neighbour_ports_m, self.clearance_m).max(self.min_m)
            }
        }
    }
}

/// The smallest radius along the direction `ρ̂` of `rho` (target body) above which every point
/// is at least `d` from each port `p_j`: with `b_j = ρ̂ · p_j`, the points `r ρ̂` closer than `d`
/// to `p_j` are the `r` between the roots of `r² − 2 b_j r + ‖p_j‖² − d² = 0`, so the radius
/// is
///
/// ```text
///   max_j  b_j + √(b_j² − ‖p_j‖² + d²)      over the j with b_j² − ‖p_j‖² + d² ≥ 0,
/// ```
///
/// and 0 if there is none (or the larger root is negative). Directly over `p_j` it is
/// `‖p_j‖ + d`.
pub fn port_clearance_radius<'a>(
    rho: &Vector3<f64>,
    ports_m: impl IntoIterator<Item = &'a Vector3<f64>>,
    d_m: f64,
) -> f64 {
    let r = rho.norm();
    if r == 0.0 {
        return 0.0;
    }
    let u = rho / r;
    ports_m.into_iter().fold(0.0, |acc: f64, p| {
        let b = u.dot(p);
        let disc = b * b - p.norm_squared() + d_m * d_m;
        if disc < 0.0 {
            acc
        } else {
            acc.max(b + disc.sqrt())
        }
    })
}

/// Whether the servicer at `rho` (target body, m) is over its own cell of the port sphere:
/// `ρ̂ · p̂_i ≥ ρ̂ · p̂_j` for its port `p_i` and every neighbour port `p_j` (the spherical
/// Voronoi cell of `p̂_i` among the ports' directions; the ports need not share a radius).
pub fn in_own_cell<'a>(
    rho: &Vector3<f64>,
    port_m: &Vector3<f64>,
    neighbour_ports_m: impl IntoIterator<Item = &'a Vector3<f64>>,
) -> bool {
    let r = rho.norm();
    if r == 0.0 {
        return true;
    }
    let own = rho.dot(port_m) / port_m.norm();
    neighbour_ports_m
        .into_iter()
        .all(|p| rho.dot(p) / p.norm() <= own)
}

/// The servicer's own fault handling (the scenario's `[fdir]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FdirSettings {
    /// Longest dead reckoning before the servicer stops commanding (s).
    pub max_dead_reckon_s: f64,
    /// When a neighbour counts as drifting.
    pub drift: DriftDetection,
}

/// Everything one servicer's flight software is configured with before the run.
#[derive(Debug, Clone)]
pub struct AgentConfig {
    /// 1-based id.
    pub id: usize,
    /// The docking port `p_i` (m, target body).
    pub docking_port_m: Vector3<f64>,
    /// The MPC: horizon, model, nominal vehicle and gains, limits, keep-outs, backend.
    pub mpc: MpcSetup,
    /// The holding-radius schedule, with its initial radius.
    pub holding: HoldingRadius,
    /// The point tracked on the approach.
    pub approach: ApproachAim,
    /// Fault handling.
    pub fdir: FdirSettings,
    /// The navigation: the guard, or the Kalman filter and its sensors.
    pub navigation: NavigationSettings,
}

/// Why an agent could not be built.
#[derive(Debug, thiserror::Error)]
pub enum AgentError {
    /// The active-set backend's settings are invalid.
    #[error("servicer {id}: {source}")]
    Solver {
        /// 1-based id.
        id: usize,
        /// The cause.
        source: ActiveSetSettingsError,
    },
}

/// What an agent is doing at an MPC tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MpcState {
    /// The MPC ran and ended as this.
    Planned(MpcStatus),
    /// Control is off for the run (free drift).
    Off,
    /// The servicer's controller has stopped (a fault): no force, no torque.
    Stopped,
    /// No valid navigation estimate: zero command, MPC idle.
    NavLost,
}

impl MpcState {
    /// Whether the MPC ran.
    pub fn planned(self) -> bool {
        matches!(self, MpcState::Planned(_))
    }

    /// The name written to `trajectory.csv`.
    pub fn as_str(self) -> &'static str {
        match self {
            MpcState::Planned(s) => s.as_str(),
            MpcState::Off => "none",
            MpcState::Stopped => "stopped",
            MpcState::NavLost => "nav_lost",
        }
    }
}

/// What one MPC tick of an agent reports (its telemetry).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MpcReport {
    /// What the agent did.
    pub state: MpcState,
    /// The MPC step's outcome, when it planned.
    pub outcome: Option<MpcOutcome>,
    /// Wall time of the whole plan (µs): the holding-radius update, the tracking error, the
    /// neighbour trackers, assembly, solve, and the prediction and slack check after it (0
    /// when idle).
    pub plan_us: f64,
    /// `r_hold` after this tick (m).
    pub holding_radius_m: f64,
    /// Neighbours predicted by free drift.
    pub drifting_neighbours: usize,
    /// The oldest neighbour state the MPC used (s).
    pub max_neighbour_age_s: f64,
}

/// The navigation an agent runs.
#[derive(Debug)]
enum Navigation {
    /// The complete solution through the guard (`filter = "none"`).
    Guard(Box<NavGuard>),
    /// The raw sensors through the Kalman filter (`filter = "kalman"`).
    Filter(Box<NavFilter>),
}

/// One servicer's flight software.
#[derive(Debug)]
pub struct Agent {
    id: usize,
    port_m: Vector3<f64>,
    /// The point of the target body the servicer tracks: its port, or with an approach
    /// corridor the corridor waypoint above it.
    aim_m: Vector3<f64>,
    inner: InnerLoop,
    pub(crate) mpc: Mpc,
    nav: Navigation,
    sensor_sigmas: NavSigmas,
    /// The estimate of the last [`Agent::sense`], `None` when navigation is lost.
    estimate: Option<Measurement>,
    nav_status: NavStatus,
    correction: Input6,
    holding: HoldingRadius,
    approach: ApproachAim,
    /// `Δφ` at the last MPC step, the branch the inner loop keeps until the next one.
    phi_at_plan: Vector3<f64>,
    /// One tracker per neighbour slot, and what it hands the MPC.
    trackers: Vec<NeighbourTracker>,
    known: Vec<Option<NeighbourState>>,
    /// The tracker events of the last plan: (slot, event).
    events: Vec<(usize, TrackerEvent)>,
    fdir: FdirSettings,
    /// An MPC tick has passed without a plan since the last one (controller stopped, or no
    /// navigation): the MPC's plan and linearization belong to a state the servicer has left.
    idle_since_plan: bool,
}

impl Agent {
    /// Build the flight software of `cfg.id` with the QP backend `cfg.mpc.solver` names.
    pub fn new(cfg: AgentConfig) -> Result<Self, AgentError> {
        let id = cfg.id;
        let mpc = Mpc::new(cfg.mpc.clone()).map_err(|source| AgentError::Solver { id, source })?;
        Ok(Self::from_parts(cfg, mpc))
    }

    /// As [`Agent::new`], with the MPC copied from the first of `built` whose MPC is as built
    /// for the same setup ([`Mpc::twin`]; the servicers of a scenario share their controller
    /// setup but for the port and its corridor), else built.
    pub fn new_among(cfg: AgentConfig, built: &[Agent]) -> Result<Self, AgentError> {
        let id = cfg.id;
        for other in built {
            let twin = other
                .mpc
                .twin(&cfg.mpc)
                .map_err(|source| AgentError::Solver { id, source })?;
            if let Some(mpc) = twin {
                return Ok(Self::from_parts(cfg, mpc));
            }
        }
        Self::new(cfg)
    }

    /// As [`Agent::new`] with a given QP backend (tests inject faulty ones, the bench a
    /// recording one).
    pub fn with_solver(cfg: AgentConfig, solver: Box<dyn QpSolver>) -> Self {
        let mpc = Mpc::with_solver(solver, cfg.mpc.clone());
        Self::from_parts(cfg, mpc)
    }

    fn from_parts(cfg: AgentConfig, mpc: Mpc) -> Self {
        let nb = cfg.mpc.neighbours;
        let inner = cfg.mpc.inner;
        Self {
            id: cfg.id,
            port_m: cfg.docking_port_m,
            aim_m: cfg.docking_port_m,
            inner,
            mpc,
            nav: match cfg.navigation.filter {
                None => {
                    Navigation::Guard(Box::new(NavGuard::new(inner, cfg.fdir.max_dead_reckon_s)))
                }
                Some(f) => Navigation::Filter(Box::new(NavFilter::new(
                    f,
                    &inner,
                    cfg.fdir.max_dead_reckon_s,
                ))),
            },
            sensor_sigmas: cfg.navigation.sensor_sigmas,
            estimate: None,
            nav_status: NavStatus::Lost,
            correction: Input6::zeros(),
            holding: cfg.holding,
            approach: cfg.approach,
            phi_at_plan: Vector3::zeros(),
            trackers: vec![NeighbourTracker::default(); nb],
            known: vec![None; nb],
            events: Vec::with_capacity(2 * nb),
            fdir: cfg.fdir,
            idle_since_plan: false,
        }
    }

    /// 1-based id.
    pub fn id(&self) -> usize {
        self.id
    }

    /// The docking port `p_i` (m, target body).
    pub fn docking_port_m(&self) -> Vector3<f64> {
        self.port_m
    }

    /// Take the measurements of control tick `t_s` (s): the navigation update. With the guard
    /// (`filter = "none"`) a complete, finite measurement becomes the estimate; a missing or
    /// non-finite one is replaced by the dead-reckoned estimate, until that is too old
    /// ([`nav`]). With the Kalman filter each raw measurement updates the filter at the time
    /// it was taken, and the estimate is the filter's ([`filter`]).
    pub fn sense(&mut self, _t_s: f64, measurements: &Measurements) -> NavStatus {
        let (status, estimate) = match &mut self.nav {
            Navigation::Guard(g) => g.update(measurements.solution()),
            Navigation::Filter(f) => f.update(measurements),
        };
        self.nav_status = status;
        self.estimate = estimate;
        status
    }

    /// The status of the last [`Agent::sense`].
    pub fn nav_status(&self) -> NavStatus {
        self.nav_status
    }

    /// The own state and target view the controller uses now (`None`: navigation lost).
    pub fn estimate(&self) -> Option<&Measurement> {
        self.estimate.as_ref()
    }

    /// The message this servicer broadcasts to its neighbours: its estimated relative position
    /// and velocity, its docking port and the point it tracks (`None` while its navigation is
    /// lost).
    pub fn state_message(&self) -> Option<NeighbourState> {
        self.estimate.map(|(own, _)| {
            NeighbourState::new(own.position_m, own.velocity_mps, self.port_m).aiming_at(self.aim_m)
        })
    }

    /// One MPC tick at `t_s` (s) with the neighbour messages that arrived (`inbox`, one slot
    /// per other servicer in id order, `None`: nothing arrived): update `r_hold`, the neighbour
    /// trackers, solve, and hold the new correction. Without a navigation estimate the MPC
    /// stays idle and holds no correction. The first plan after idle ticks (this one's, or
    /// [`Agent::idle`]'s) starts the MPC afresh ([`Mpc::reset`]): no plan from before the
    /// outage to fall back on, and the linearization about the free response of the current
    /// state, as on the first solve of a run.
    pub fn plan(&mut self, t_s: f64, inbox: &[Option<NeighbourState>]) -> MpcReport {
        let Some((own, target)) = self.estimate else {
            self.correction = Input6::zeros();
            self.idle_since_plan = true;
            return self.report(MpcState::NavLost, None, 0.0);
        };
        if self.idle_since_plan {
            self.mpc.reset();
            self.idle_since_plan = false;
        }
        let t0 = Instant::now();
        self.events.clear();
        for k in 0..self.trackers.len() {
            let msg = inbox.get(k).and_then(Option::as_ref);
            let (state, events) =
                self.trackers[k].update(t_s, msg, self.mpc.free_drift(), &self.fdir.drift);
            self.known[k] = state;
            for e in events.into_iter().flatten() {
                self.events.push((k, e));
            }
        }
        // The neighbours' ports, from the messages the trackers hold.
        let rho = target.r_ot().inverse() * own.position_m;
        let ports = self.known.iter().flatten().map(|m| &m.docking_port_m);
        let floor_m = self.holding.floor_m(&rho, &self.port_m, ports);
        self.holding.update(own.position_m.norm(), floor_m);
        self.aim_m = self.aim(&own, &target);
        let rf = target.docking_reference(&self.aim_m);
        let x0 = tracking_error(&own, &target, &rf);
        self.phi_at_plan = x0.fixed_rows::<3>(6).into_owned();
        let out = self.mpc.step(&MpcInput {
            x0: &x0,
            own: &own,
            view: &target,
            port_m: &self.aim_m,
            neighbours: &self.known,
            holding_radius_m: self.holding.radius_m,
            nav: self.nav_quality(),
        });
        self.correction = out.correction;
        let plan_us = t0.elapsed().as_secs_f64() * 1e6;
        self.report(MpcState::Planned(out.status), Some(out), plan_us)
    }

    /// The point to track: the port; with a corridor, the waypoint on the corridor's axis at
    /// the holding radius, `p + clamp(r_hold − ‖p‖, 0, L) n̂`, so that the servicer comes down
    /// its corridor as the holding radius shrinks (approach guidance). Beyond the corridor's
    /// mouth the waypoint stays there: further out, a point of the tumbling target moves faster
    /// than the velocity limit allows a servicer to follow. With `approach_aim = "intercept"`,
    /// the body point that is now where that waypoint will be when the servicer, at `v_max`,
    /// can reach it ([`approach::intercept`]).
    fn aim(&self, own: &OwnState, target: &TargetView) -> Vector3<f64> {
        let waypoint = match &self.mpc.setup().corridor {
            Some(c) => {
                let s =
                    (self.holding.radius_m - self.port_m.norm()).clamp(0.0, c.settings.length_m);
                self.port_m + s * c.axis
            }
            None => self.port_m,
        };
        match self.approach {
            ApproachAim::Port => waypoint,
            ApproachAim::Intercept => {
                let r_to = target.r_ot().inverse();
                // ω_r = ω_d − R_OTᵀ ω_O: the tumble relative to LVLH, in the body frame.
                let rate = target.angular_velocity_radps - r_to * target.lvlh.omega_radps;
                let rho = r_to * own.position_m;
                approach::intercept(&waypoint, &rho, &rate, self.mpc.setup().max_velocity_mps)
                    .lead_point_m
            }
        }
    }

    /// How well the servicer knows its state, and its disturbance estimates: the navigation's
    /// 1-σ ([`Agent::nav_sigmas`]) and the filter's bias estimates (zero with the guard, which
    /// estimates no bias).
    pub fn nav_quality(&self) -> NavQuality {
        let s = self.nav_sigmas();
        NavQuality {
            position_sigma_m: s.position_m,
            velocity_sigma_mps: s.velocity_mps,
            rate_sigma_radps: s.angular_velocity_radps,
            accel_bias_body_mps2: self.acceleration_bias_body_mps2(),
            angular_accel_bias_body_radps2: self.angular_acceleration_bias_radps2(),
        }
    }

    /// The point of the target body the servicer tracks now (its port, or a corridor
    /// waypoint above it).
    pub fn aim_m(&self) -> Vector3<f64> {
        self.aim_m
    }

    /// An MPC tick at which the agent does not plan (control off, or its controller
    /// stopped): it holds no correction, and reports `state`. The next [`Agent::plan`] starts
    /// the MPC afresh.
    pub fn idle(&mut self, state: MpcState) -> MpcReport {
        self.correction = Input6::zeros();
        self.idle_since_plan = true;
        self.report(state, None, 0.0)
    }

    fn report(&self, state: MpcState, outcome: Option<MpcOutcome>, plan_us: f64) -> MpcReport {
        let known = self.known.iter().flatten();
        MpcReport {
            state,
            outcome,
            plan_us,
            holding_radius_m: self.holding.radius_m,
            drifting_neighbours: known.clone().filter(|n| n.drifting).count(),
            max_neighbour_age_s: known.map(|n| n.age_s).fold(0.0, f64::max),
        }
    }

    /// The inner loop at this control tick: force and torque from the current estimate with
    /// the held correction (zero-order hold between MPC ticks); zero without an estimate.
    pub fn command(&self) -> Command {
        match &self.estimate {
            Some((own, target)) => self.command_for(own, target),
            None => Command::zero(),
        }
    }

    /// The inner-loop command for a given own state and target view (tests and tools).
    pub fn command_for(&self, own: &OwnState, target: &TargetView) -> Command {
        let rf = target.docking_reference(&self.aim_m);
        let mut x = tracking_error(own, target, &rf);
        keep_branch(&mut x, &self.phi_at_plan);
        let d_alpha = self.correction.fixed_rows::<3>(0).into_owned();
        let d_beta = self.correction.fixed_rows::<3>(3).into_owned();
        // The biases only: the 1-σ of [`Agent::nav_quality`] (eigenvalues) are the MPC's.
        Command {
            force_body_n: self.inner.force_body(own, target, &x, &rf, &d_alpha)
                - self.inner.mass_kg * self.acceleration_bias_body_mps2(),
            torque_body_nm: self.inner.torque_body(own, target, &x, &d_beta)
                - self.inner.inertia_kgm2 * self.angular_acceleration_bias_radps2(),
            error: x,
        }
    }

    /// What the actuators report they applied over the next `dt_s` (s): the body force and
    /// torque after saturation. The navigation dead-reckons (the guard) or propagates (the
    /// filter) with it.
    pub fn applied(
        &mut self,
        force_body_n: &Vector3<f64>,
        torque_body_nm: &Vector3<f64>,
        dt_s: f64,
    ) {
        match &mut self.nav {
            Navigation::Guard(g) => g.propagate(force_body_n, torque_body_nm, dt_s),
            Navigation::Filter(f) => f.propagate(force_body_n, torque_body_nm, dt_s),
        }
    }

    /// The navigation filter (`None` with `filter = "none"`): its states, covariances and
    /// innovations, for telemetry and consistency checks.
    pub fn nav_filter(&self) -> Option<&NavFilter> {
        match &self.nav {
            Navigation::Guard(_) => None,
            Navigation::Filter(f) => Some(f),
        }
    }

    /// The estimated body-frame acceleration bias (m/s²): what the delivered acceleration
    /// departs from the commanded `f/m` by, in the body frame (the filter's `b + diag(u) s`,
    /// [`filter::translation`]). Zero with `filter = "none"`.
    pub fn acceleration_bias_body_mps2(&self) -> Vector3<f64> {
        self.nav_filter()
            .map_or_else(Vector3::zeros, NavFilter::acceleration_bias_mps2)
    }

    /// The estimated angular-acceleration bias (rad/s², body): what `ω̇` departs from the
    /// nominal `J⁻¹(τ − ω × L)` by ([`filter::attitude`]). Zero with `filter = "none"`.
    pub fn angular_acceleration_bias_radps2(&self) -> Vector3<f64> {
        self.nav_filter()
            .map_or_else(Vector3::zeros, NavFilter::angular_acceleration_bias_radps2)
    }

    /// The 1-σ of the estimate the controller uses ([`NavSigmas`]: each along the worst
    /// direction of its covariance). With `filter = "none"`, the configured 1-σ of the raw
    /// sensors and zero for the biases.
    pub fn nav_sigmas(&self) -> NavSigmas {
        match &self.nav {
            Navigation::Guard(_) => self.sensor_sigmas,
            Navigation::Filter(f) => f.sigmas(),
        }
    }

    /// The neighbours as the last plan used them (slot order; aged, drift flags set).
    pub fn neighbours_known(&self) -> &[Option<NeighbourState>] {
        &self.known
    }

    /// What the neighbour trackers noticed at the last plan: (slot, event).
    pub fn neighbour_events(&self) -> &[(usize, TrackerEvent)] {
        &self.events
    }

    /// Neighbour messages dropped because they held a non-finite number.
    pub fn rejected_messages(&self) -> u64 {
        self.trackers.iter().map(|t| t.rejected).sum()
    }

    /// The current holding radius `r_hold` (m).
    pub fn holding_radius_m(&self) -> f64 {
        self.holding.radius_m
    }

    /// The correction `[Δα, Δβ]` now held.
    pub fn correction(&self) -> Input6 {
        self.correction
    }

    /// Hold `u` as the correction until the next [`plan`](Self::plan) (tests and tools).
    pub fn set_correction(&mut self, u: Input6) {
        self.correction = u;
    }

    /// The MPC (for inspection: its last QP, prediction, set-up).
    pub fn mpc(&self) -> &Mpc {
        &self.mpc
    }
}

/// Keep the attitude error on the branch the MPC planned with.
///
/// `Δφ = log(ΔR)` jumps from `+π â` to `−π â` when the error rotation passes through π. Within
/// one MPC period that jump would make the inner torque `−J R_dᵀ K_c Δφ` leap by `2π k_c J`
/// against a correction `Δβ` planned for the other side. Between two MPC steps the inner loop
/// therefore uses the representative `φ − 2π φ/|φ|` of the same rotation when it lies closer to
/// the planned `Δφ`; the next MPC step re-bases on the principal value.
pub fn keep_branch(x: &mut State12, phi_at_plan: &Vector3<f64>) {
    let phi = x.fixed_rows::<3>(6).into_owned();
    let th = phi.norm();
    if th < std::f64::consts::FRAC_PI_2 {
        return;
    }
    let other = phi - phi * (2.0 * std::f64::consts::PI / th);
    if (other - phi_at_plan).norm() < (phi - phi_at_plan).norm() {
        x.fixed_rows_mut::<3>(6).copy_from(&other);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The twelve vertices of an icosahedron of circumradius 1 (the ports of
    /// `scenarios/twelve.toml`, up to a rotation).
    fn icosahedron() -> Vec<Vector3<f64>> {
        let g = (1.0 + 5f64.sqrt()) / 2.0;
        let mut v = Vec::new();
        for &a in &[-1.0, 1.0] {
            for &b in &[-g, g] {
                v.push(Vector3::new(0.0, a, b));
                v.push(Vector3::new(a, b, 0.0));
                v.push(Vector3::new(b, 0.0, a));
            }
        }
        v.iter().map(|p| p.normalize()).collect()
    }

    /// The cell of a port is its spherical Voronoi cell: each port's own direction (at any
    /// distance) is in its cell and in no other; the midpoint of an edge is on the boundary of
    /// both cells it separates (ties count as inside); a point tilted past the midpoint toward
    /// the neighbour has left the cell.
    #[test]
    fn own_cell_is_the_spherical_voronoi_cell_of_the_port() {
        let ports = icosahedron();
        let others = |i: usize| {
            ports
                .iter()
                .enumerate()
                .filter(move |(j, _)| *j != i)
                .map(|(_, p)| p)
        };
        for (i, p) in ports.iter().enumerate() {
            for r in [0.5, 1.0, 2.5] {
                assert!(in_own_cell(&(p * r), p, others(i)));
                for (j, q) in ports.iter().enumerate().filter(|(j, _)| *j != i) {
                    let rest = ports
                        .iter()
                        .enumerate()
                        .filter(|(k, _)| *k != j)
                        .map(|(_, p)| p);
                    assert!(!in_own_cell(&(p * r), q, rest), "port {i} in cell {j}");
                }
            }
        }
        // Adjacent vertices are 63.4° apart: the nearest other vertex to ports[0].
        let p = ports[0];
        let (j, q) = ports
            .iter()
            .enumerate()
            .skip(1)
            .max_by(|a, b| p.dot(a.1).total_cmp(&p.dot(b.1)))
            .unwrap();
        assert!((p.dot(q).acos().to_degrees() - 63.435).abs() < 1e-2);
        let mid = (p + q) * 1.7;
        assert!(in_own_cell(&mid, &p, others(0)));
        assert!(in_own_cell(&mid, q, others(j)));
        let past = (0.49 * p + 0.51 * q) * 1.7;
        assert!(!in_own_cell(&past, &p, others(0)));
        assert!(in_own_cell(&past, q, others(j)));
    }

    /// With the own-cell floor, outside its cell the radius shrinks down to `r_cell` and no
    /// further, over its cell down to `r_hold,min`; without a floor, the paper's schedule
    /// regardless.
    #[test]
    fn the_radius_comes_below_the_cell_radius_only_over_the_own_cell() {
        let ports = icosahedron();
        let others = || ports.iter().skip(1);
        let over_own = ports[0] * 2.5;
        let over_other = ports[1] * 2.5;
        let h = HoldingRadius {
            radius_m: 3.0,
            min_m: 1.0,
            scale: 0.9,
            eval_distance_m: 0.7,
            floor: HoldingFloorKind::OwnCell,
            clearance_m: 1.0,
        };
        let settle = |mut h: HoldingRadius, rho: &Vector3<f64>| {
            for _ in 0..100 {
                let d = h.radius_m + 0.1;
                let floor = h.floor_m(rho, &ports[0], others());
                h.update(d, floor);
            }
            h.radius_m
        };
        assert_eq!(settle(h, &over_other), 2.0);
        assert_eq!(settle(h, &over_own), 1.0);
        let paper = HoldingRadius {
            floor: HoldingFloorKind::None,
            ..h
        };
        assert_eq!(settle(paper, &over_other), 1.0);
        // Already below r_cell (it came down over its cell, then was pushed off it): held.
        let low = HoldingRadius { radius_m: 1.5, ..h };
        assert_eq!(settle(low, &over_other), 1.5);
        // Far from the sphere (‖r‖ − r_hold > η) nothing shrinks.
        let mut far = h;
        far.update(4.0, 1.0);
        assert_eq!(far.radius_m, 3.0);
    }

    /// The port-clearance radius `r*` along any direction: every point of the ray beyond it is
    /// at least `d` from every port, and (where `r* > 0`) some port is exactly `d` from `r* ρ̂`
    /// (the boundary is touched, not passed). Directly over a port of radius 1 it is `1 + d`.
    #[test]
    fn the_port_clearance_radius_clears_every_port_and_touches_one() {
        let ports: Vec<Vector3<f64>> = icosahedron().iter().map(|p| p * 1.05).collect();
        let d = 1.0;
        let (a, b) = (0.3819660112501051, 0.6180339887498949);
        let mut dirs: Vec<Vector3<f64>> = icosahedron();
        // Edge midpoints, face centres and a spiral of directions in between.
        for k in 0..400 {
            let z = 1.0 - 2.0 * (k as f64 + 0.5) / 400.0;
            let phi = k as f64 * 2.399963229728653;
            let s = (1.0 - z * z).sqrt();
            dirs.push(Vector3::new(s * phi.cos(), s * phi.sin(), z));
        }
        dirs.push((ports[0] * a + ports[1] * b).normalize());
        for u in &dirs {
            let r = port_clearance_radius(u, &ports, d);
            for t in [0.0, 1e-9, 0.01, 0.5, 3.0] {
                let x = u * (r + t);
                for p in &ports {
                    assert!((x - p).norm() >= d - 1e-9, "{u:?} at {} m", r + t);
                }
            }
            if r > 0.0 {
                let closest = ports
                    .iter()
                    .map(|p| (u * r - p).norm())
                    .fold(f64::INFINITY, f64::min);
                assert!((closest - d).abs() < 1e-9, "{u:?}: {closest}");
            }
        }
        for p in &ports {
            let r = port_clearance_radius(p, &ports, d);
            assert!((r - (1.05 + d)).abs() < 1e-12, "{r}");
        }
        // A servicer near its own port is held by r_hold,min, not by its neighbours.
        let h = HoldingRadius {
            radius_m: 3.0,
            min_m: 1.05,
            scale: 0.95,
            eval_distance_m: 0.7,
            floor: HoldingFloorKind::PortClearance,
            clearance_m: d,
        };
        let own = ports[0];
        assert_eq!(h.floor_m(&(own * 1.5), &own, ports.iter().skip(1)), 1.05);
        let over_other = ports[1] * 2.0;
        let floor = h.floor_m(&over_other, &own, ports.iter().skip(1));
        assert!((floor - 2.05).abs() < 1e-12, "{floor}");
    }
}

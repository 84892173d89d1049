//! One servicer as an agent: what it may see, and what it decides.
//!
//! The decentralization of the paper is a property of this API, not a convention. An agent is
//! built from its own configuration and the shared a-priori data (the controller settings, the
//! obstacles, the other servicers' docking ports come with their messages). At run time its only
//! inputs are an [`Observation`]: its own measured state, the measured target, and one
//! [`NeighbourState`] slot per other servicer holding that servicer's *current* relative
//! position, velocity and docking port. There is no way to pass it another servicer's plan, its
//! inputs, or any truth state: the simulator's measurement interface builds the observation.

use nalgebra::Vector3;

use crate::control::inner::{cw_matrices, tracking_error, InnerLoop, OwnState};
use crate::control::model::{ErrorModel, Input6, ModelError, State12};
use crate::control::mpc::{
    Mpc, MpcOutcome, MpcSetup, NeighbourState, NeighbourTracker, TrackerEvent,
};
use crate::control::reference::TargetView;
use crate::qp::QpSolver;
use crate::scenario::{ControllerConfig, FdirSection, Obstacle, ServicerConfig};

/// Everything a servicer sees at one MPC step.
#[derive(Debug, Clone, Copy)]
pub struct Observation<'a> {
    /// Time since the start (s).
    pub time_s: f64,
    /// Own measured state.
    pub own: OwnState,
    /// The measured target and LVLH frame.
    pub target: TargetView,
    /// One slot per other servicer (in id order, skipping self): the message that arrived at
    /// this step, with its age (`None` when none arrived). The agent keeps the newest message of
    /// each neighbour and ages it when no new one comes ([`NeighbourTracker`]); a neighbour
    /// that never sent one has its rows switched off.
    pub neighbours: &'a [Option<NeighbourState>],
}

/// The inner-loop command at one integrator step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// Body force (N), before saturation.
    pub force_body_n: Vector3<f64>,
    /// Body torque (N m), before saturation.
    pub torque_body_nm: Vector3<f64>,
    /// The tracking error the command was computed from.
    pub error: State12,
}

/// The holding-radius schedule (paper §II-D): when `‖r‖ − r_hold ≤ η`, `r_hold ←
/// max(γ r_hold, r_hold,min)`, checked once per MPC step before the solve.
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
}

impl HoldingRadius {
    /// Apply the schedule for a servicer at distance `distance_m` from the target centre.
    pub fn update(&mut self, distance_m: f64) {
        if distance_m - self.radius_m <= self.eval_distance_m {
            self.radius_m = (self.scale * self.radius_m).max(self.min_m);
        }
    }
}

/// One servicer's guidance and control.
#[derive(Debug)]
pub struct ServicerAgent {
    id: usize,
    port_m: Vector3<f64>,
    inner: InnerLoop,
    pub(crate) mpc: Mpc,
    correction: Input6,
    holding: HoldingRadius,
    /// `Δφ` at the last MPC step, the branch the inner loop keeps until the next one.
    phi_at_plan: Vector3<f64>,
    /// One tracker per neighbour slot, and what it hands the MPC.
    trackers: Vec<NeighbourTracker>,
    known: Vec<Option<NeighbourState>>,
    /// The tracker events of the last plan: (slot, event).
    events: Vec<(usize, TrackerEvent)>,
    fdir: FdirSection,
}

impl ServicerAgent {
    /// Build servicer `cfg.id`'s controller. `neighbours` is the number of other servicers,
    /// `mean_motion_radps` the `n` of the controller's CW model, `mpc_dt_s` the MPC period.
    pub fn new(
        cfg: &ServicerConfig,
        controller: &ControllerConfig,
        obstacles: &[Obstacle],
        neighbours: usize,
        mean_motion_radps: f64,
        mpc_dt_s: f64,
    ) -> Result<Self, ModelError> {
        let setup = Self::setup(
            cfg,
            controller,
            obstacles,
            neighbours,
            mean_motion_radps,
            mpc_dt_s,
        )?;
        Ok(Self::from_mpc(cfg, controller, Mpc::new(setup)))
    }

    /// As [`ServicerAgent::new`] with a given QP backend.
    pub fn with_solver(
        cfg: &ServicerConfig,
        controller: &ControllerConfig,
        obstacles: &[Obstacle],
        neighbours: usize,
        mean_motion_radps: f64,
        mpc_dt_s: f64,
        solver: Box<dyn QpSolver>,
    ) -> Result<Self, ModelError> {
        let setup = Self::setup(
            cfg,
            controller,
            obstacles,
            neighbours,
            mean_motion_radps,
            mpc_dt_s,
        )?;
        Ok(Self::from_mpc(
            cfg,
            controller,
            Mpc::with_solver(solver, setup),
        ))
    }

    fn setup(
        cfg: &ServicerConfig,
        controller: &ControllerConfig,
        obstacles: &[Obstacle],
        neighbours: usize,
        mean_motion_radps: f64,
        mpc_dt_s: f64,
    ) -> Result<MpcSetup, ModelError> {
        let (a_v, a_r) = cw_matrices(mean_motion_radps);
        let inner = InnerLoop {
            mass_kg: cfg.mass_kg,
            inertia_kgm2: cfg.inertia_kgm2,
            angular_momentum: cfg.angular_momentum,
            gains: [controller.kp, controller.kv, controller.kc, controller.kw],
            a_v,
            a_r,
        };
        Ok(MpcSetup {
            horizon: controller.horizon,
            model: ErrorModel::new(controller, mpc_dt_s)?,
            inner,
            max_force_n: cfg.max_force_n,
            max_torque_nm: cfg.max_torque_nm,
            max_velocity_mps: controller.max_velocity_mps,
            max_angular_velocity_radps: controller.max_angular_velocity_radps,
            servicer_safety_distance_m: controller.servicer_safety_distance_m,
            obstacles: obstacles.to_vec(),
            neighbours,
            constraint_margin: controller.constraint_margin,
            keep_out_margin_m: controller.keep_out_margin_m,
            soft_penalty_l1: controller.soft_penalty_l1,
            soft_penalty_l2: controller.soft_penalty_l2,
            solver: controller.solver,
            reference_fallback: controller.reference_fallback,
        })
    }

    fn from_mpc(cfg: &ServicerConfig, controller: &ControllerConfig, mpc: Mpc) -> Self {
        let nb = mpc.setup().neighbours;
        Self {
            trackers: vec![NeighbourTracker::default(); nb],
            known: vec![None; nb],
            events: Vec::with_capacity(nb),
            fdir: FdirSection::default(),
            id: cfg.id,
            port_m: cfg.docking_port_m,
            inner: mpc.setup().inner,
            mpc,
            correction: Input6::zeros(),
            phi_at_plan: Vector3::zeros(),
            holding: HoldingRadius {
                radius_m: controller.holding_radius_initial_m,
                min_m: controller.holding_radius_min_m,
                scale: controller.holding_radius_scale,
                eval_distance_m: controller.holding_radius_eval_distance_m,
            },
        }
    }

    /// Use `fdir`'s settings for the neighbour trackers (default: [`FdirSection::default`]).
    pub fn set_fdir(&mut self, fdir: &FdirSection) {
        self.fdir = fdir.clone();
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

    /// 1-based id.
    pub fn id(&self) -> usize {
        self.id
    }

    /// The docking port `p_i` (m, target body).
    pub fn docking_port_m(&self) -> Vector3<f64> {
        self.port_m
    }

    /// The current holding radius `r_hold` (m).
    pub fn holding_radius_m(&self) -> f64 {
        self.holding.radius_m
    }

    /// The correction `[Δα, Δβ]` now held.
    pub fn correction(&self) -> Input6 {
        self.correction
    }

    /// The MPC (for inspection: its last QP, prediction, set-up).
    pub fn mpc(&self) -> &Mpc {
        &self.mpc
    }

    /// One MPC step: update `r_hold`, solve, and hold the new correction.
    pub fn plan(&mut self, obs: &Observation) -> MpcOutcome {
        self.holding.update(obs.own.position_m.norm());
        let rf = obs.target.docking_reference(&self.port_m);
        let x0 = tracking_error(&obs.own, &obs.target, &rf);
        self.phi_at_plan = x0.fixed_rows::<3>(6).into_owned();
        self.events.clear();
        for k in 0..self.trackers.len() {
            let msg = obs.neighbours.get(k).and_then(Option::as_ref);
            let (state, event) =
                self.trackers[k].update(obs.time_s, msg, self.mpc.free_drift(), &self.fdir);
            self.known[k] = state;
            if let Some(e) = event {
                self.events.push((k, e));
            }
        }
        let out = self.mpc.step(
            &x0,
            &obs.own,
            &obs.target,
            &self.port_m,
            &self.known,
            self.holding.radius_m,
        );
        self.correction = out.correction;
        out
    }

    /// Hold `u` as the correction until the next [`plan`](Self::plan) (tests and tools).
    pub fn set_correction(&mut self, u: Input6) {
        self.correction = u;
    }

    /// Drop the held correction (`U = 0`: the inner loop alone).
    pub fn clear_correction(&mut self) {
        self.correction = Input6::zeros();
    }

    /// The inner loop at one integrator step: force and torque from the current measurement
    /// with the held correction (zero-order hold between MPC steps).
    pub fn command(&self, own: &OwnState, target: &TargetView) -> Command {
        let rf = target.docking_reference(&self.port_m);
        let mut x = tracking_error(own, target, &rf);
        keep_branch(&mut x, &self.phi_at_plan);
        let d_alpha = self.correction.fixed_rows::<3>(0).into_owned();
        let d_beta = self.correction.fixed_rows::<3>(3).into_owned();
        Command {
            force_body_n: self.inner.force_body(own, target, &x, &rf, &d_alpha),
            torque_body_nm: self.inner.torque_body(own, target, &x, &d_beta),
            error: x,
        }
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

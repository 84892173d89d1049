//! Observers of a run: the [`Monitor`] trait, the [`Recorder`] of the samples written to
//! `trajectory.csv` and `target.csv`, and the [`Metrics`] behind `summary.json`.
//!
//! A monitor sees the [`Simulation`] at four moments and reads what it needs through its
//! accessors; it changes nothing. The simulation's loop knows nothing of files or figures.

use nalgebra::{UnitQuaternion, Vector3};

use super::{FaultLabel, Simulation, Violations};
use crate::agent::{Agent, MpcState, NavFilter, NavStatus};
use crate::control::inner::tracking_error;
use crate::control::{Corridor, MpcOutcome, MpcStatus};
use crate::math::so3;
use crate::plant::{exact_own_state, exact_target_view};
use crate::scenario::Scenario;

/// An observer of a [`Simulation`].
pub trait Monitor {
    /// The state at `t = 0`, before anything acted.
    fn on_start(&mut self, _sim: &Simulation) {}
    /// An MPC tick: the state at that instant, every agent's report, and the command of its
    /// first integrator step.
    fn on_sample(&mut self, _sim: &Simulation) {}
    /// The actuation of one integrator step, before the plant integrates it.
    fn on_inputs(&mut self, _sim: &Simulation) {}
    /// The state after one integrator step.
    fn on_state(&mut self, _sim: &Simulation) {}
}

impl<M: Monitor + ?Sized> Monitor for &mut M {
    fn on_start(&mut self, sim: &Simulation) {
        (**self).on_start(sim);
    }
    fn on_sample(&mut self, sim: &Simulation) {
        (**self).on_sample(sim);
    }
    fn on_inputs(&mut self, sim: &Simulation) {
        (**self).on_inputs(sim);
    }
    fn on_state(&mut self, sim: &Simulation) {
        (**self).on_state(sim);
    }
}

impl<A: Monitor, B: Monitor> Monitor for (A, B) {
    fn on_start(&mut self, sim: &Simulation) {
        self.0.on_start(sim);
        self.1.on_start(sim);
    }
    fn on_sample(&mut self, sim: &Simulation) {
        self.0.on_sample(sim);
        self.1.on_sample(sim);
    }
    fn on_inputs(&mut self, sim: &Simulation) {
        self.0.on_inputs(sim);
        self.1.on_inputs(sim);
    }
    fn on_state(&mut self, sim: &Simulation) {
        self.0.on_state(sim);
        self.1.on_state(sim);
    }
}

/// No observer.
impl Monitor for () {}

/// One servicer at one MPC step.
#[derive(Debug, Clone, PartialEq)]
pub struct ServicerSample {
    /// Time (s).
    pub t_s: f64,
    /// 1-based id.
    pub id: usize,
    /// `r` in LVLH (m).
    pub position_m: Vector3<f64>,
    /// `ṙ` in LVLH (m/s).
    pub velocity_mps: Vector3<f64>,
    /// Rotation vector of body → ECI (rad).
    pub rotation_vector_rad: Vector3<f64>,
    /// `ω` (rad/s, body).
    pub angular_velocity_radps: Vector3<f64>,
    /// Commanded body force (N).
    pub force_cmd_n: Vector3<f64>,
    /// Applied (delivered) body force (N).
    pub force_n: Vector3<f64>,
    /// Commanded body torque (N m).
    pub torque_cmd_nm: Vector3<f64>,
    /// Applied body torque (N m).
    pub torque_nm: Vector3<f64>,
    /// True ‖Δr‖ (m).
    pub pos_err_m: f64,
    /// True ‖Δṙ‖ (m/s).
    pub vel_err_mps: f64,
    /// True ‖Δφ‖ (rad).
    pub att_err_rad: f64,
    /// True ‖Δω‖ (rad/s).
    pub angvel_err_radps: f64,
    /// `r_hold` used at this step (m).
    pub holding_radius_m: f64,
    /// What the MPC did.
    pub mpc_status: MpcState,
    /// True docking reference `r_d` (m, LVLH).
    pub ref_position_m: Vector3<f64>,
    /// True `ṙ_d` (m/s, LVLH).
    pub ref_velocity_mps: Vector3<f64>,
    /// Largest soft-constraint slack of the solve (NaN if none).
    pub max_slack: f64,
    /// QP iterations.
    pub qp_iterations: u32,
    /// Backend time (µs).
    pub solve_us: f64,
    /// Assembly time (µs).
    pub assembly_us: f64,
    /// What the navigation guard made of this step's measurement.
    pub nav_status: NavStatus,
    /// The fault acting on this servicer.
    pub fault: FaultLabel,
    /// How many neighbours this servicer predicts by free drift.
    pub drifting_neighbours: usize,
    /// The oldest neighbour state its MPC used (s).
    pub max_neighbour_age_s: f64,
    /// Wall time of the whole plan (µs, 0 when idle; [`crate::agent::MpcReport::plan_us`]).
    pub plan_us: f64,
    /// The navigation estimate the controller used at this step ([`NavAxes::of_agent`];
    /// `None` while navigation is lost, or when the agent runs in another process).
    pub estimate: Option<NavAxes>,
    /// The 1-σ of that estimate per component, from the Kalman filter's covariance
    /// ([`NavAxes::sigma_of`]; `None` with `filter = "none"` and before every filter has a
    /// state).
    pub sigma: Option<NavAxes>,
}

/// A servicer's navigation quantities at one MPC step, each a 3-vector: either the estimate
/// the controller uses ([`NavAxes::of_agent`]) or the 1-σ of its errors ([`NavAxes::sigma_of`]).
///
/// The errors are those the filter is defined in (`docs/design.md`, § Navigation filter):
/// `r`, `ṙ` additive in LVLH; the own attitude `R = R̂ exp(δθ^×)`, `δθ` in the body frame;
/// `ω` and the biases additive in the body frame; the target `R_d = R̂_d exp(δθ_d^×)` and
/// `ω_d` in the target body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavAxes {
    /// `r̂` in LVLH (m).
    pub position_m: Vector3<f64>,
    /// `ṙ̂` in LVLH (m/s).
    pub velocity_mps: Vector3<f64>,
    /// The estimate: the rotation vector of `R̂` (body → ECI); the σ: of `δθ` (body) (rad).
    pub attitude_rad: Vector3<f64>,
    /// `ω̂` (rad/s, body).
    pub angular_velocity_radps: Vector3<f64>,
    /// The estimate: the rotation vector of `R̂_d` (target body → ECI); the σ: of `δθ_d`
    /// (target body) (rad).
    pub target_attitude_rad: Vector3<f64>,
    /// `ω̂_d` (rad/s, target body).
    pub target_angular_velocity_radps: Vector3<f64>,
    /// The acceleration bias, delivered minus commanded `f/m` (m/s², body; 0 with the guard).
    pub accel_bias_mps2: Vector3<f64>,
    /// The angular-acceleration bias (rad/s², body; 0 with the guard).
    pub angular_accel_bias_radps2: Vector3<f64>,
}

impl NavAxes {
    /// The eight vectors in column order.
    pub fn as_array(&self) -> [Vector3<f64>; 8] {
        [
            self.position_m,
            self.velocity_mps,
            self.attitude_rad,
            self.angular_velocity_radps,
            self.target_attitude_rad,
            self.target_angular_velocity_radps,
            self.accel_bias_mps2,
            self.angular_accel_bias_radps2,
        ]
    }

    /// The estimate `agent` controls with now ([`Agent::estimate`] and its bias estimates,
    /// [`Agent::acceleration_bias_body_mps2`], [`Agent::angular_acceleration_bias_radps2`]);
    /// `None` while its navigation is lost. (Not [`Agent::nav_quality`], whose 1-σ cost an
    /// eigenvalue decomposition each and are not recorded here.)
    pub fn of_agent(agent: &Agent) -> Option<Self> {
        let (own, target) = agent.estimate()?;
        Some(Self {
            position_m: own.position_m,
            velocity_mps: own.velocity_mps,
            attitude_rad: so3::log(&own.attitude),
            angular_velocity_radps: own.angular_velocity_radps,
            target_attitude_rad: so3::log(&target.attitude),
            target_angular_velocity_radps: target.angular_velocity_radps,
            accel_bias_mps2: agent.acceleration_bias_body_mps2(),
            angular_accel_bias_radps2: agent.angular_acceleration_bias_radps2(),
        })
    }

    /// The 1-σ of `f`'s estimate per component: the square roots of its covariance
    /// diagonals (`None` until each of its three filters has a state).
    pub fn sigma_of(f: &NavFilter) -> Option<Self> {
        let (tr, at, tg) = (
            f.translation_covariance()?,
            f.attitude_covariance()?,
            f.target_covariance()?,
        );
        let d = |p: &dyn Fn(usize) -> f64, off: usize| {
            Vector3::new(p(off).sqrt(), p(off + 1).sqrt(), p(off + 2).sqrt())
        };
        let ab = f.acceleration_bias_covariance()?;
        let wb = f.angular_acceleration_bias_covariance()?;
        Some(Self {
            position_m: d(&|k| tr[(k, k)], 0),
            velocity_mps: d(&|k| tr[(k, k)], 3),
            attitude_rad: d(&|k| at[(k, k)], 0),
            angular_velocity_radps: d(&|k| at[(k, k)], 3),
            target_attitude_rad: d(&|k| tg[(k, k)], 0),
            target_angular_velocity_radps: d(&|k| tg[(k, k)], 3),
            accel_bias_mps2: d(&|k| ab[(k, k)], 0),
            angular_accel_bias_radps2: d(&|k| wb[(k, k)], 0),
        })
    }
}

/// The target at one MPC step.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetSample {
    /// Time (s).
    pub t_s: f64,
    /// Rotation vector of `R_d` (rad).
    pub rotation_vector_rad: Vector3<f64>,
    /// `R_d` as a unit quaternion.
    pub quaternion: UnitQuaternion<f64>,
    /// `ω_d` (rad/s, body).
    pub angular_velocity_radps: Vector3<f64>,
    /// `R_OI` (ECI → LVLH) as a unit quaternion, for drawing.
    pub r_oi: UnitQuaternion<f64>,
    /// The target's centre of mass `r_T`, ECI (m): the origin of LVLH.
    pub position_eci_m: Vector3<f64>,
    /// `v_T`, ECI (m/s).
    pub velocity_eci_mps: Vector3<f64>,
}

/// Keeps one sample per servicer and one of the target at every MPC tick.
#[derive(Debug, Clone, Default)]
pub struct Recorder {
    /// Servicer samples, ordered by time then id.
    pub samples: Vec<ServicerSample>,
    /// Target samples, one per MPC tick.
    pub target: Vec<TargetSample>,
    /// Per MPC solve, its outcome (for the MPC statistics).
    pub outcomes: Vec<MpcOutcome>,
}

impl Recorder {
    /// A recorder sized for `sc`.
    pub fn new(sc: &Scenario) -> Self {
        let steps = sc.sim.mpc_steps + 1;
        Self {
            samples: Vec::with_capacity(steps * sc.servicers.len()),
            target: Vec::with_capacity(steps),
            outcomes: Vec::with_capacity(steps * sc.servicers.len()),
        }
    }
}

impl Monitor for Recorder {
    fn on_sample(&mut self, sim: &Simulation) {
        let t = sim.time_s();
        let truth = sim.plant().truth();
        let view = exact_target_view(truth);
        for i in 0..sim.servicers() {
            let own = exact_own_state(truth, i);
            let a = sim.actuation(i);
            let rep = sim.report(i);
            let agent = sim.agent(i);
            let rf = view.docking_reference(&sim.docking_port_m(i));
            let x = tracking_error(&own, &view, &rf);
            let out = rep.outcome;
            if let Some(o) = out {
                self.outcomes.push(o);
            }
            self.samples.push(ServicerSample {
                t_s: t,
                id: i + 1,
                position_m: own.position_m,
                velocity_mps: own.velocity_mps,
                rotation_vector_rad: so3::log(&own.attitude),
                angular_velocity_radps: own.angular_velocity_radps,
                force_cmd_n: a.force_cmd_n,
                force_n: a.force_n,
                torque_cmd_nm: a.torque_cmd_nm,
                torque_nm: a.torque_nm,
                pos_err_m: x.fixed_rows::<3>(0).norm(),
                vel_err_mps: x.fixed_rows::<3>(3).norm(),
                att_err_rad: x.fixed_rows::<3>(6).norm(),
                angvel_err_radps: x.fixed_rows::<3>(9).norm(),
                holding_radius_m: rep.holding_radius_m,
                mpc_status: rep.state,
                ref_position_m: rf.position_m,
                ref_velocity_mps: rf.velocity_mps,
                max_slack: out.map_or(f64::NAN, |o| o.max_slack),
                qp_iterations: out.map_or(0, |o| o.qp.iterations),
                solve_us: out.map_or(0.0, |o| o.solve_us),
                assembly_us: out.map_or(0.0, |o| o.assembly_us),
                nav_status: sim.nav_status(i),
                fault: sim.fault_label(i),
                drifting_neighbours: rep.drifting_neighbours,
                max_neighbour_age_s: rep.max_neighbour_age_s,
                plan_us: rep.plan_us,
                estimate: agent.and_then(NavAxes::of_agent),
                sigma: agent
                    .and_then(Agent::nav_filter)
                    .and_then(NavAxes::sigma_of),
            });
        }
        let rd = truth.target.state.r;
        let (position_eci_m, velocity_eci_mps) = truth.orbit.eci_state();
        self.target.push(TargetSample {
            t_s: t,
            rotation_vector_rad: so3::log(&rd),
            quaternion: UnitQuaternion::from_rotation_matrix(&rd),
            angular_velocity_radps: truth.target.state.omega_radps,
            r_oi: UnitQuaternion::from_rotation_matrix(&view.lvlh.r_oi),
            position_eci_m,
            velocity_eci_mps,
        });
    }
}

/// The limits and keep-outs a run is judged against (the true ones, not the MPC's tightened
/// copies).
#[derive(Debug, Clone)]
struct Limits {
    max_force_n: Vec<f64>,
    max_torque_nm: Vec<f64>,
    max_velocity_mps: f64,
    max_angular_velocity_radps: f64,
    servicer_safety_distance_m: f64,
    obstacles: Vec<crate::control::Obstacle>,
    /// Each servicer's approach corridor, where the target sphere gives way.
    corridors: Vec<Option<Corridor>>,
}

/// The closest approach of one pair: distance, when, and where each was.
pub type ClosestApproach = (f64, f64, Vector3<f64>, Vector3<f64>);

/// Figures kept at every integrator step, the finest resolution of the truth: a "sample" in
/// [`Violations`] is one integrator step (inputs, the commanded value before saturation) or
/// one state after an integrator step.
#[derive(Debug, Clone)]
pub struct Metrics {
    limits: Limits,
    /// Per servicer, the largest commanded body-force component (N).
    pub max_force: Vec<f64>,
    /// Per servicer, the largest commanded body-torque component (N m).
    pub max_torque: Vec<f64>,
    /// Per servicer, the largest LVLH velocity component (m/s).
    pub max_vel: Vec<f64>,
    /// Per servicer, the largest body-rate component (rad/s).
    pub max_angvel: Vec<f64>,
    /// Per servicer, `∫ ‖f‖/m dt` of the delivered force (m/s).
    pub delta_v: Vec<f64>,
    /// Smallest servicer separation (m).
    pub min_sep: f64,
    /// Per obstacle, smallest distance to the centre minus the radius (m).
    pub min_obstacle: Vec<f64>,
    /// Smallest `‖r‖ − r_hold` (m).
    pub min_target: f64,
    /// Violation counts.
    pub violations: Violations,
    /// Integrator steps where some command was clipped by saturation.
    pub saturated_steps: u64,
    /// Per servicer, the violations it took part in.
    pub per_servicer: Vec<Violations>,
    /// Per pair `(i, j)`, `i < j` in row order: the closest approach.
    pub pairs: Vec<ClosestApproach>,
    /// Per pair, integrator steps closer than `r_CAS`.
    pub pair_violations: Vec<u64>,
    positions: Vec<Vector3<f64>>,
}

impl Metrics {
    /// Empty metrics for `sc`.
    pub fn new(sc: &Scenario) -> Self {
        let ns = sc.servicers.len();
        let pairs = ns * ns.saturating_sub(1) / 2;
        Self {
            limits: Limits {
                max_force_n: sc.servicers.iter().map(|s| s.max_force_n).collect(),
                max_torque_nm: sc.servicers.iter().map(|s| s.max_torque_nm).collect(),
                max_velocity_mps: sc.controller.max_velocity_mps,
                max_angular_velocity_radps: sc.controller.max_angular_velocity_radps,
                servicer_safety_distance_m: sc.controller.servicer_safety_distance_m,
                obstacles: sc.obstacles.clone(),
                corridors: sc
                    .servicers
                    .iter()
                    .map(|s| {
                        sc.corridor
                            .map(|c| Corridor::new(s.docking_port_m, None, c))
                    })
                    .collect(),
            },
            max_force: vec![0.0; ns],
            max_torque: vec![0.0; ns],
            max_vel: vec![0.0; ns],
            max_angvel: vec![0.0; ns],
            delta_v: vec![0.0; ns],
            min_sep: f64::INFINITY,
            min_obstacle: vec![f64::INFINITY; sc.obstacles.len()],
            min_target: f64::INFINITY,
            violations: Violations::default(),
            saturated_steps: 0,
            per_servicer: vec![Violations::default(); ns],
            pairs: vec![(f64::INFINITY, 0.0, Vector3::zeros(), Vector3::zeros()); pairs],
            pair_violations: vec![0; pairs],
            positions: Vec::with_capacity(ns),
        }
    }

    fn evaluate_state(&mut self, sim: &Simulation) {
        let truth = sim.plant().truth();
        let t_s = sim.time_s();
        let ns = sim.servicers();
        let l = &self.limits;
        let r_ot = l
            .corridors
            .iter()
            .any(Option::is_some)
            .then(|| exact_target_view(truth).r_ot());
        self.positions.clear();
        for i in 0..ns {
            let own = exact_own_state(truth, i);
            let va = own.velocity_mps.amax();
            let wa = own.angular_velocity_radps.amax();
            self.max_vel[i] = self.max_vel[i].max(va);
            self.max_angvel[i] = self.max_angvel[i].max(wa);
            if beyond(va, l.max_velocity_mps) {
                self.violations.velocity += 1;
                self.per_servicer[i].velocity += 1;
            }
            if beyond(wa, l.max_angular_velocity_radps) {
                self.violations.angular_velocity += 1;
                self.per_servicer[i].angular_velocity += 1;
            }
            let r_hold = sim.holding_radius_m(i);
            // The target constraint in force: the sphere, except inside the corridor.
            let mut clearance = own.position_m.norm() - r_hold;
            if let (Some(c), Some(r_ot)) = (&l.corridors[i], r_ot) {
                let rho = r_ot.inverse() * own.position_m;
                if c.within_extent(&rho) {
                    clearance = clearance.max(c.lateral_margin_m(&rho));
                }
            }
            self.min_target = self.min_target.min(clearance);
            if clearance < -1e-6 * r_hold {
                self.violations.target += 1;
                self.per_servicer[i].target += 1;
            }
            for (o, ob) in l.obstacles.iter().enumerate() {
                let d = (own.position_m - ob.center_m).norm() - ob.radius_m;
                self.min_obstacle[o] = self.min_obstacle[o].min(d);
                if d < -1e-6 * ob.radius_m {
                    self.violations.obstacle += 1;
                    self.per_servicer[i].obstacle += 1;
                }
            }
            self.positions.push(own.position_m);
        }
        let pos = &self.positions;
        let mut pair = 0;
        for i in 0..ns {
            for j in i + 1..ns {
                let d = (pos[i] - pos[j]).norm();
                self.min_sep = self.min_sep.min(d);
                if d < l.servicer_safety_distance_m * (1.0 - 1e-6) {
                    self.violations.servicer += 1;
                    self.per_servicer[i].servicer += 1;
                    self.per_servicer[j].servicer += 1;
                    self.pair_violations[pair] += 1;
                }
                if d < self.pairs[pair].0 {
                    self.pairs[pair] = (d, t_s, pos[i], pos[j]);
                }
                pair += 1;
            }
        }
    }
}

fn beyond(value: f64, limit: f64) -> bool {
    value > limit * (1.0 + 1e-6)
}

impl Monitor for Metrics {
    fn on_start(&mut self, sim: &Simulation) {
        self.evaluate_state(sim);
    }

    fn on_inputs(&mut self, sim: &Simulation) {
        let dt = sim.integrator_dt_s();
        let truth = sim.plant().truth();
        for i in 0..sim.servicers() {
            let a = sim.actuation(i);
            let fa = a.force_cmd_n.amax();
            let ta = a.torque_cmd_nm.amax();
            self.max_force[i] = self.max_force[i].max(fa);
            self.max_torque[i] = self.max_torque[i].max(ta);
            if beyond(fa, self.limits.max_force_n[i]) {
                self.violations.force += 1;
                self.per_servicer[i].force += 1;
            }
            if beyond(ta, self.limits.max_torque_nm[i]) {
                self.violations.torque += 1;
                self.per_servicer[i].torque += 1;
            }
            if a.saturated {
                self.saturated_steps += 1;
            }
            self.delta_v[i] += a.force_n.norm() / truth.bodies[i].mass_kg * dt;
        }
    }

    fn on_state(&mut self, sim: &Simulation) {
        self.evaluate_state(sim);
    }
}

/// `true` when `s` is a failed solve (for counting).
pub(crate) fn is_failure(s: MpcStatus) -> bool {
    matches!(s, MpcStatus::FallbackShifted | MpcStatus::FallbackZero)
}

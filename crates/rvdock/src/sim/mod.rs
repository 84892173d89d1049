//! The closed-loop simulation: truth, measurement, the agents, and the record of a run.
//!
//! Timing (SPEC §2): the plant and the inner loops run at `integrator_dt_s`; every
//! `mpc_dt_s` each agent gets an [`Observation`] and re-plans; its correction is held in
//! between. One sample is recorded per MPC step, `t = 0, Δt, …, duration` (the last step also
//! solves, so that its row has a command). Limits, clearances and `Δv` are evaluated at every
//! integrator step, the finest resolution of the truth: a "sample" in
//! [`Violations`] is one integrator step (inputs, the commanded value before saturation) or
//! one state after an integrator step.

mod faults;
pub mod measure;
mod outdir;
mod output;
pub mod perturb;
pub mod sensors;
mod summary;
pub mod truth;

pub use faults::{FaultEvent, FaultReport, MessageStats, NavStats, MAX_EVENTS};
pub use outdir::{
    prepare_output_dir, prepare_output_dir_for, DirOp, OutputDirError, RUN_DIRS, RUN_FILES,
};
pub(crate) use output::write_atomic;
pub use output::{write_run, OutputError, TARGET_CSV_HEADER, TRAJECTORY_CSV_HEADER};
pub use perturb::{Perturbations, ServicerPerturbation};
pub use sensors::{NavigationNoise, Sensors};
pub use summary::{MpcStats, PairSummary, ServicerSummary, Summary, Violations};

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use std::time::Instant;

use crate::agent::{Observation, ServicerAgent};
use crate::control::inner::tracking_error;
use crate::control::model::ModelError;
use crate::control::nav::{NavGuard, NavStatus};
use crate::control::{MpcStatus, NeighbourState, OwnState, TargetView};
use crate::math::so3;
use crate::qp::QpSolver;
use crate::scenario::{ControlKind, Scenario};
use truth::{saturate, Truth};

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
    /// Applied (saturated) body force (N).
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
    /// MPC outcome (`none` when control is off).
    pub mpc_status: &'static str,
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
    /// What the navigation guard made of this step's measurement
    /// ([`NavStatus::as_str`]).
    pub nav_status: &'static str,
    /// The fault acting on this servicer (`none`, `stopped`, `nav_dropout`, `nav_nan`,
    /// `actuator`, `comms`).
    pub fault: &'static str,
    /// How many neighbours this servicer predicts by free drift.
    pub drifting_neighbours: usize,
    /// The oldest neighbour state its MPC used (s).
    pub max_neighbour_age_s: f64,
    /// Wall time of the whole `plan` call (µs): the holding-radius update and tracking error,
    /// assembly, solve, and the MPC's prediction and slack check after the solve (0 when
    /// control is off).
    pub plan_us: f64,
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
}

/// Everything a run produced.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// Samples, ordered by time then id.
    pub samples: Vec<ServicerSample>,
    /// Target samples, one per MPC step.
    pub target: Vec<TargetSample>,
    /// The summary of SPEC §5.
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
        source: ModelError,
    },
    /// The perturbations do not match the scenario.
    #[error("perturbations for {got} servicers, the scenario has {expected}")]
    Perturbations {
        /// Servicers in the scenario.
        expected: usize,
        /// Servicers in the perturbations.
        got: usize,
    },
}

/// Per-integrator-step accumulators for the summary.
#[derive(Debug, Clone, Default)]
struct Accum {
    max_force: Vec<f64>,
    max_torque: Vec<f64>,
    max_vel: Vec<f64>,
    max_angvel: Vec<f64>,
    delta_v: Vec<f64>,
    min_sep: f64,
    min_obstacle: Vec<f64>,
    min_target: f64,
    violations: Violations,
    saturated_steps: u64,
    positions: Vec<Vector3<f64>>,
    /// Per servicer, the violations it took part in.
    per_servicer: Vec<Violations>,
    /// Per pair `(i, j)`, `i < j` in row order: closest approach, when, and where.
    pairs: Vec<(f64, f64, Vector3<f64>, Vector3<f64>)>,
    /// Per pair, integrator steps closer than `r_CAS`.
    pair_violations: Vec<u64>,
}

/// Run a scenario with the backend it names.
pub fn run(sc: &Scenario) -> Result<RunResult, SimError> {
    run_with(sc, |_| None)
}

/// Run a scenario; `solver_for(i)` may supply servicer i's QP backend (0-based; `None`: the
/// scenario's choice). Tests use it to inject faults.
pub fn run_with(
    sc: &Scenario,
    solver_for: impl FnMut(usize) -> Option<Box<dyn QpSolver>>,
) -> Result<RunResult, SimError> {
    run_impl(sc, solver_for, None)
}

/// Run a scenario whose truth departs from it by `p` (see [`perturb`]): the controllers are
/// built from `sc` (the nominal model), the plant, the actuators and the sensors from `sc` with
/// `p` applied. With [`Perturbations::none`] this is bitwise [`run`].
pub fn run_perturbed(sc: &Scenario, p: &Perturbations) -> Result<RunResult, SimError> {
    run_impl(sc, |_| None, Some(p))
}

/// Servicer `i`'s measurement of itself and of the target: noisy when there are sensors,
/// otherwise exact (`view` is the exact target view).
fn measured(
    truth: &Truth,
    sensors: Option<&Sensors>,
    view: &TargetView,
    i: usize,
) -> (OwnState, TargetView) {
    match sensors {
        Some(s) => (s.own_state(i), s.target_view(i)),
        None => (measure::own_state(truth, i), *view),
    }
}

/// What the actuator delivers for a saturated command `u`: `E u`, or `u` when exact.
fn deliver(e: Option<&Matrix3<f64>>, u: Vector3<f64>) -> Vector3<f64> {
    e.map_or(u, |e| e * u)
}

fn run_impl(
    sc: &Scenario,
    mut solver_for: impl FnMut(usize) -> Option<Box<dyn QpSolver>>,
    perturb: Option<&Perturbations>,
) -> Result<RunResult, SimError> {
    let wall = Instant::now();
    let ns = sc.servicers.len();
    let mut truth = Truth::new(sc);
    let mut actuators = vec![(None, None); ns];
    let mut sensors = None;
    if let Some(p) = perturb {
        if p.servicers.len() != ns {
            return Err(SimError::Perturbations {
                expected: ns,
                got: p.servicers.len(),
            });
        }
        for (i, q) in p.servicers.iter().enumerate() {
            let b = &mut truth.bodies[i];
            b.mass_kg = q.mass_kg;
            b.inertia_kgm2 = q.inertia_kgm2;
            b.inertia_inv = q
                .inertia_kgm2
                .try_inverse()
                .unwrap_or_else(Matrix3::identity);
            actuators[i] = (q.force_error, q.torque_error);
        }
        sensors = p.sensors();
        if let Some(s) = sensors.as_mut() {
            s.refresh(&truth);
        }
    }
    let n = truth.orbit.mean_motion_radps();
    let mut agents = Vec::with_capacity(ns);
    for (i, s) in sc.servicers.iter().enumerate() {
        let a = match solver_for(i) {
            Some(solver) => ServicerAgent::with_solver(
                s,
                &sc.controller,
                &sc.obstacles,
                ns - 1,
                n,
                sc.sim.mpc_dt_s,
                solver,
            ),
            None => {
                ServicerAgent::new(s, &sc.controller, &sc.obstacles, ns - 1, n, sc.sim.mpc_dt_s)
            }
        }
        .map_err(|source| SimError::Model { id: s.id, source })?;
        agents.push(a);
    }
    let control = sc.sim.control == ControlKind::Mpc;
    let dt = sc.sim.integrator_dt_s;
    let steps = sc.sim.mpc_steps;
    let mut samples = Vec::with_capacity((steps + 1) * ns);
    let mut target_samples = Vec::with_capacity(steps + 1);
    let mut acc = Accum {
        max_force: vec![0.0; ns],
        max_torque: vec![0.0; ns],
        max_vel: vec![0.0; ns],
        max_angvel: vec![0.0; ns],
        delta_v: vec![0.0; ns],
        min_sep: f64::INFINITY,
        min_obstacle: vec![f64::INFINITY; sc.obstacles.len()],
        min_target: f64::INFINITY,
        per_servicer: vec![Violations::default(); ns],
        pairs: vec![
            (f64::INFINITY, 0.0, Vector3::zeros(), Vector3::zeros());
            ns * ns.saturating_sub(1) / 2
        ],
        pair_violations: vec![0; ns * ns.saturating_sub(1) / 2],
        ..Default::default()
    };
    let mut stats = summary::MpcAccum::default();
    let mut forces = vec![Vector3::zeros(); ns];
    let mut torques = vec![Vector3::zeros(); ns];
    // Faults, the navigation guards, and the message boxes (one slot per other servicer).
    let mut faults = faults::Faults::new(sc);
    let mut guards: Vec<NavGuard> = agents
        .iter()
        .map(|a| NavGuard::new(a.mpc().setup().inner, sc.fdir.max_dead_reckon_s))
        .collect();
    for a in &mut agents {
        a.set_fdir(&sc.fdir);
    }
    let mut sent: Vec<NeighbourState> = Vec::with_capacity(ns);
    let mut inbox: Vec<Vec<Option<NeighbourState>>> = vec![vec![None; ns.saturating_sub(1)]; ns];
    let mut estimates = vec![None; ns];
    let mut nav_now = vec![NavStatus::Measured; ns];
    // Per servicer at this MPC step: "" when it controls, else why not.
    let mut idle: Vec<&'static str> = vec![""; ns];
    let mut outcomes = Vec::with_capacity(ns);
    evaluate_state(sc, &truth, &agents, &mut acc, 0.0);

    for step in 0..=steps {
        let t = step as f64 * sc.sim.mpc_dt_s;
        let view = measure::target_view(&truth);
        if control {
            sent.clear();
            for (j, a) in agents.iter().enumerate() {
                let port = a.docking_port_m();
                sent.push(match &sensors {
                    Some(s) => s.neighbour_message(j, &port),
                    None => measure::neighbour_message(&truth, j, &port),
                });
            }
            faults.exchange(step, t, &sent, &mut inbox);
        }
        outcomes.clear();
        for i in 0..ns {
            let meas = faults.measure(i, t, measured(&truth, sensors.as_ref(), &view, i));
            let (nav, est) = guards[i].update(meas);
            nav_now[i] = nav;
            estimates[i] = est;
            idle[i] = if !control {
                "none"
            } else if !faults.controlling(i, t) {
                "stopped"
            } else if est.is_none() {
                "nav_lost"
            } else {
                ""
            };
            match est {
                Some((own, tv)) if idle[i].is_empty() => {
                    let obs = Observation {
                        time_s: t,
                        own,
                        target: tv,
                        neighbours: &inbox[i],
                    };
                    let t_plan = Instant::now();
                    let out = agents[i].plan(&obs);
                    let plan_us = t_plan.elapsed().as_secs_f64() * 1e6;
                    stats.add(&out);
                    for &(slot, e) in agents[i].neighbour_events() {
                        let j = if slot < i { slot } else { slot + 1 };
                        faults.tracker_event(t, i, j, e);
                    }
                    for nb in agents[i].neighbours_known().iter().flatten() {
                        faults.age_used(nb.age_s);
                    }
                    outcomes.push(Some((out, plan_us)));
                }
                _ => {
                    // Control off or stopped, or no valid estimate: the MPC stays idle and
                    // holds nothing.
                    agents[i].clear_correction();
                    outcomes.push(None);
                }
            }
        }
        // Record this step (with the command of its first integrator step).
        let true_view = measure::target_view(&truth);
        for i in 0..ns {
            let own = measure::own_state(&truth, i);
            let (f_cmd, t_cmd) = match estimates[i] {
                Some((o, tv)) if idle[i].is_empty() => {
                    let c = agents[i].command(&o, &tv);
                    (c.force_body_n, c.torque_body_nm)
                }
                _ => (Vector3::zeros(), Vector3::zeros()),
            };
            let (f_cmd, t_cmd, _) = finite_or_zero(f_cmd, t_cmd);
            let b = &truth.bodies[i];
            let (mut f, _) = saturate(&f_cmd, b.max_force_n);
            let (mut tq, _) = saturate(&t_cmd, b.max_torque_nm);
            faults.clip(i, t, &mut f, &mut tq);
            let f = deliver(actuators[i].0.as_ref(), f);
            let tq = deliver(actuators[i].1.as_ref(), tq);
            let port = agents[i].docking_port_m();
            let rf = true_view.docking_reference(&port);
            let x = tracking_error(&own, &true_view, &rf);
            let plan_us = outcomes[i].map_or(0.0, |o: (crate::control::MpcOutcome, f64)| o.1);
            let out = outcomes[i].map(|o| o.0);
            let known = agents[i].neighbours_known();
            samples.push(ServicerSample {
                t_s: t,
                id: i + 1,
                position_m: own.position_m,
                velocity_mps: own.velocity_mps,
                rotation_vector_rad: so3::log(&own.attitude),
                angular_velocity_radps: own.angular_velocity_radps,
                force_cmd_n: f_cmd,
                force_n: f,
                torque_cmd_nm: t_cmd,
                torque_nm: tq,
                pos_err_m: x.fixed_rows::<3>(0).norm(),
                vel_err_mps: x.fixed_rows::<3>(3).norm(),
                att_err_rad: x.fixed_rows::<3>(6).norm(),
                angvel_err_radps: x.fixed_rows::<3>(9).norm(),
                holding_radius_m: agents[i].holding_radius_m(),
                mpc_status: match out {
                    Some(o) => o.status.as_str(),
                    None if idle[i].is_empty() => "none",
                    None => idle[i],
                },
                ref_position_m: rf.position_m,
                ref_velocity_mps: rf.velocity_mps,
                max_slack: out.map_or(f64::NAN, |o| o.max_slack),
                qp_iterations: out.map_or(0, |o| o.qp.iterations),
                solve_us: out.map_or(0.0, |o| o.solve_us),
                assembly_us: out.map_or(0.0, |o| o.assembly_us),
                nav_status: nav_now[i].as_str(),
                fault: faults.label(i, t),
                drifting_neighbours: known.iter().flatten().filter(|n| n.drifting).count(),
                max_neighbour_age_s: known.iter().flatten().map(|n| n.age_s).fold(0.0, f64::max),
                plan_us,
            });
        }
        let rd = truth.target.state.r;
        target_samples.push(TargetSample {
            t_s: t,
            rotation_vector_rad: so3::log(&rd),
            quaternion: UnitQuaternion::from_rotation_matrix(&rd),
            angular_velocity_radps: truth.target.state.omega_radps,
            r_oi: UnitQuaternion::from_rotation_matrix(&true_view.lvlh.r_oi),
        });
        if step == steps {
            break;
        }
        // Integrate to the next MPC step with the inner loops at the integrator rate.
        for sub in 0..sc.sim.substeps {
            let ts = t + sub as f64 * dt;
            let view = measure::target_view(&truth);
            for i in 0..ns {
                let b = truth.bodies[i];
                // A servicer without a valid estimate keeps listening: once one returns, the
                // inner loop acts on it (with no correction until the next MPC step).
                let (f_cmd, t_cmd) = if idle[i].is_empty() || idle[i] == "nav_lost" {
                    let meas = faults.measure(i, ts, measured(&truth, sensors.as_ref(), &view, i));
                    let (nav, est) = guards[i].update(meas);
                    faults.nav_status(i, ts, nav);
                    match est {
                        Some((o, tv)) => {
                            let c = agents[i].command(&o, &tv);
                            (c.force_body_n, c.torque_body_nm)
                        }
                        None => (Vector3::zeros(), Vector3::zeros()),
                    }
                } else {
                    (Vector3::zeros(), Vector3::zeros())
                };
                // The last line: nothing non-finite reaches the plant.
                let (f_cmd, t_cmd, blocked) = finite_or_zero(f_cmd, t_cmd);
                faults.command_blocked(i, ts, blocked);
                evaluate_input(&mut acc, i, &f_cmd, &t_cmd, b.max_force_n, b.max_torque_nm);
                let (f, cf) = saturate(&f_cmd, b.max_force_n);
                let (tq, ct) = saturate(&t_cmd, b.max_torque_nm);
                if cf || ct {
                    acc.saturated_steps += 1;
                }
                // The servicer dead-reckons with what it believes it applied.
                guards[i].propagate(&f, &tq, dt);
                let (mut fa, mut ta) = (f, tq);
                faults.actuate(i, ts, &mut fa, &mut ta);
                let fa = deliver(actuators[i].0.as_ref(), fa);
                let ta = deliver(actuators[i].1.as_ref(), ta);
                acc.delta_v[i] += fa.norm() / b.mass_kg * dt;
                forces[i] = fa;
                torques[i] = ta;
            }
            truth.step(&forces, &torques, dt);
            if let Some(s) = sensors.as_mut() {
                s.refresh(&truth);
            }
            evaluate_state(sc, &truth, &agents, &mut acc, ts + dt);
        }
    }
    for a in &agents {
        faults.report.messages.rejected_nonfinite += a.rejected_messages();
    }
    let wall_s = wall.elapsed().as_secs_f64();
    let summary = summary::summarize(sc, &samples, &acc, stats, wall_s, faults.report);
    Ok(RunResult {
        samples,
        target: target_samples,
        summary,
    })
}

/// `(f, τ)` if both are finite, else zeros; and whether they were replaced.
fn finite_or_zero(f: Vector3<f64>, t: Vector3<f64>) -> (Vector3<f64>, Vector3<f64>, bool) {
    if f.iter().chain(t.iter()).all(|v| v.is_finite()) {
        (f, t, false)
    } else {
        (Vector3::zeros(), Vector3::zeros(), true)
    }
}

fn beyond(value: f64, limit: f64) -> bool {
    value > limit * (1.0 + 1e-6)
}

fn evaluate_input(
    acc: &mut Accum,
    i: usize,
    f: &Vector3<f64>,
    t: &Vector3<f64>,
    f_max: f64,
    t_max: f64,
) {
    let fa = f.amax();
    let ta = t.amax();
    acc.max_force[i] = acc.max_force[i].max(fa);
    acc.max_torque[i] = acc.max_torque[i].max(ta);
    if beyond(fa, f_max) {
        acc.violations.force += 1;
        acc.per_servicer[i].force += 1;
    }
    if beyond(ta, t_max) {
        acc.violations.torque += 1;
        acc.per_servicer[i].torque += 1;
    }
}

fn evaluate_state(
    sc: &Scenario,
    truth: &Truth,
    agents: &[ServicerAgent],
    acc: &mut Accum,
    t_s: f64,
) {
    let ns = agents.len();
    let c = &sc.controller;
    let pos = &mut acc.positions;
    pos.clear();
    for i in 0..ns {
        let own = measure::own_state(truth, i);
        let va = own.velocity_mps.amax();
        let wa = own.angular_velocity_radps.amax();
        acc.max_vel[i] = acc.max_vel[i].max(va);
        acc.max_angvel[i] = acc.max_angvel[i].max(wa);
        if beyond(va, c.max_velocity_mps) {
            acc.violations.velocity += 1;
            acc.per_servicer[i].velocity += 1;
        }
        if beyond(wa, c.max_angular_velocity_radps) {
            acc.violations.angular_velocity += 1;
            acc.per_servicer[i].angular_velocity += 1;
        }
        let r_hold = agents[i].holding_radius_m();
        let clearance = own.position_m.norm() - r_hold;
        acc.min_target = acc.min_target.min(clearance);
        if clearance < -1e-6 * r_hold {
            acc.violations.target += 1;
            acc.per_servicer[i].target += 1;
        }
        for (o, ob) in sc.obstacles.iter().enumerate() {
            let d = (own.position_m - ob.center_m).norm() - ob.radius_m;
            acc.min_obstacle[o] = acc.min_obstacle[o].min(d);
            if d < -1e-6 * ob.radius_m {
                acc.violations.obstacle += 1;
                acc.per_servicer[i].obstacle += 1;
            }
        }
        pos.push(own.position_m);
    }
    let mut pair = 0;
    for i in 0..ns {
        for j in i + 1..ns {
            let d = (pos[i] - pos[j]).norm();
            acc.min_sep = acc.min_sep.min(d);
            if d < c.servicer_safety_distance_m * (1.0 - 1e-6) {
                acc.violations.servicer += 1;
                acc.per_servicer[i].servicer += 1;
                acc.per_servicer[j].servicer += 1;
                acc.pair_violations[pair] += 1;
            }
            if d < acc.pairs[pair].0 {
                acc.pairs[pair] = (d, t_s, pos[i], pos[j]);
            }
            pair += 1;
        }
    }
}

/// `true` when `s` is a failed solve (for counting).
pub(crate) fn is_failure(s: MpcStatus) -> bool {
    matches!(s, MpcStatus::FallbackShifted | MpcStatus::FallbackZero)
}

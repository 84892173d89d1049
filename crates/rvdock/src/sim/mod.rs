//! The closed-loop simulation: truth, measurement, the agents, and the record of a run.
//!
//! Timing (SPEC §2): the plant and the inner loops run at `integrator_dt_s`; every
//! `mpc_dt_s` each agent gets an [`Observation`] and re-plans; its correction is held in
//! between. One sample is recorded per MPC step, `t = 0, Δt, …, duration` (the last step also
//! solves, so that its row has a command). Limits, clearances and `Δv` are evaluated at every
//! integrator step, the finest resolution of the truth: a "sample" in
//! [`Violations`] is one integrator step (inputs, the commanded value before saturation) or
//! one state after an integrator step.

pub mod measure;
mod output;
mod summary;
pub mod truth;

pub use output::{write_run, OutputError, TARGET_CSV_HEADER, TRAJECTORY_CSV_HEADER};
pub use summary::{MpcStats, ServicerSummary, Summary, Violations};

use nalgebra::{UnitQuaternion, Vector3};
use std::time::Instant;

use crate::agent::{Observation, ServicerAgent};
use crate::control::inner::tracking_error;
use crate::control::model::ModelError;
use crate::control::{MpcStatus, NeighbourState};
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
}

/// Run a scenario with the backend it names.
pub fn run(sc: &Scenario) -> Result<RunResult, SimError> {
    run_with(sc, |_| None)
}

/// Run a scenario; `solver_for(i)` may supply servicer i's QP backend (0-based; `None`: the
/// scenario's choice). Tests use it to inject faults.
pub fn run_with(
    sc: &Scenario,
    mut solver_for: impl FnMut(usize) -> Option<Box<dyn QpSolver>>,
) -> Result<RunResult, SimError> {
    let wall = Instant::now();
    let ns = sc.servicers.len();
    let mut truth = Truth::new(sc);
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
        ..Default::default()
    };
    let mut stats = summary::MpcAccum::default();
    let mut forces = vec![Vector3::zeros(); ns];
    let mut torques = vec![Vector3::zeros(); ns];
    let mut slots: Vec<Option<NeighbourState>> = vec![None; ns.saturating_sub(1)];
    evaluate_state(sc, &truth, &agents, &mut acc);

    for step in 0..=steps {
        let t = step as f64 * sc.sim.mpc_dt_s;
        let view = measure::target_view(&truth);
        let mut outcomes = Vec::with_capacity(ns);
        for i in 0..ns {
            let own = measure::own_state(&truth, i);
            if control {
                let mut k = 0;
                for (j, a) in agents.iter().enumerate() {
                    if j != i {
                        slots[k] = Some(measure::neighbour_message(&truth, j, &a.docking_port_m()));
                        k += 1;
                    }
                }
                let obs = Observation {
                    time_s: t,
                    own,
                    target: view,
                    neighbours: &slots,
                };
                let t_plan = Instant::now();
                let out = agents[i].plan(&obs);
                let plan_us = t_plan.elapsed().as_secs_f64() * 1e6;
                stats.add(&out);
                outcomes.push(Some((out, plan_us)));
            } else {
                outcomes.push(None);
            }
        }
        // Record this step (with the command of its first integrator step).
        let true_view = measure::target_view(&truth);
        for i in 0..ns {
            let own = measure::own_state(&truth, i);
            let (f_cmd, t_cmd) = if control {
                let c = agents[i].command(&own, &view);
                (c.force_body_n, c.torque_body_nm)
            } else {
                (Vector3::zeros(), Vector3::zeros())
            };
            let b = &truth.bodies[i];
            let (f, _) = saturate(&f_cmd, b.max_force_n);
            let (tq, _) = saturate(&t_cmd, b.max_torque_nm);
            let port = agents[i].docking_port_m();
            let rf = true_view.docking_reference(&port);
            let x = tracking_error(&own, &true_view, &rf);
            let plan_us = outcomes[i].map_or(0.0, |o| o.1);
            let out = outcomes[i].map(|o| o.0);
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
                mpc_status: out.map_or("none", |o| o.status.as_str()),
                ref_position_m: rf.position_m,
                ref_velocity_mps: rf.velocity_mps,
                max_slack: out.map_or(f64::NAN, |o| o.max_slack),
                qp_iterations: out.map_or(0, |o| o.qp.iterations),
                solve_us: out.map_or(0.0, |o| o.solve_us),
                assembly_us: out.map_or(0.0, |o| o.assembly_us),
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
        for _ in 0..sc.sim.substeps {
            let view = measure::target_view(&truth);
            for i in 0..ns {
                let b = truth.bodies[i];
                let (f_cmd, t_cmd) = if control {
                    let own = measure::own_state(&truth, i);
                    let c = agents[i].command(&own, &view);
                    (c.force_body_n, c.torque_body_nm)
                } else {
                    (Vector3::zeros(), Vector3::zeros())
                };
                evaluate_input(&mut acc, i, &f_cmd, &t_cmd, b.max_force_n, b.max_torque_nm);
                let (f, cf) = saturate(&f_cmd, b.max_force_n);
                let (tq, ct) = saturate(&t_cmd, b.max_torque_nm);
                if cf || ct {
                    acc.saturated_steps += 1;
                }
                acc.delta_v[i] += f.norm() / b.mass_kg * dt;
                forces[i] = f;
                torques[i] = tq;
            }
            truth.step(&forces, &torques, dt);
            evaluate_state(sc, &truth, &agents, &mut acc);
        }
    }
    let wall_s = wall.elapsed().as_secs_f64();
    let summary = summary::summarize(sc, &samples, &acc, stats, wall_s);
    Ok(RunResult {
        samples,
        target: target_samples,
        summary,
    })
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
    }
    if beyond(ta, t_max) {
        acc.violations.torque += 1;
    }
}

fn evaluate_state(sc: &Scenario, truth: &Truth, agents: &[ServicerAgent], acc: &mut Accum) {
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
        }
        if beyond(wa, c.max_angular_velocity_radps) {
            acc.violations.angular_velocity += 1;
        }
        let r_hold = agents[i].holding_radius_m();
        let clearance = own.position_m.norm() - r_hold;
        acc.min_target = acc.min_target.min(clearance);
        if clearance < -1e-6 * r_hold {
            acc.violations.target += 1;
        }
        for (o, ob) in sc.obstacles.iter().enumerate() {
            let d = (own.position_m - ob.center_m).norm() - ob.radius_m;
            acc.min_obstacle[o] = acc.min_obstacle[o].min(d);
            if d < -1e-6 * ob.radius_m {
                acc.violations.obstacle += 1;
            }
        }
        pos.push(own.position_m);
    }
    for i in 0..ns {
        for j in i + 1..ns {
            let d = (pos[i] - pos[j]).norm();
            acc.min_sep = acc.min_sep.min(d);
            if d < c.servicer_safety_distance_m * (1.0 - 1e-6) {
                acc.violations.servicer += 1;
            }
        }
    }
}

/// `true` when `s` is a failed solve (for counting).
pub(crate) fn is_failure(s: MpcStatus) -> bool {
    matches!(s, MpcStatus::FallbackShifted | MpcStatus::FallbackZero)
}

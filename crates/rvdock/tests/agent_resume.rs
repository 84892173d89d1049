//! An agent that plans again after it has been idle (its controller stopped, or its navigation
//! lost) plans from its current state alone: the MPC forgets the plan and the linearization
//! of before the outage (docs/design.md, § Linearization points). The oracle is a fresh agent
//! built from the same configuration and given the same measurement: the resumed agent's QP
//! must be the one the fresh agent builds, and a failed first solve has no plan to shift.

use nalgebra::{DMatrix, DVector};
use rvdock::agent::{Agent, Command, Measurements, MpcState};
use rvdock::control::mpc::MpcStatus;
use rvdock::plant::Plant;
use rvdock::qp::{ClarabelSolver, QpOutcome, QpProblem, QpSolver, QpStatus};
use rvdock::scenario::Scenario;
use rvdock::sim::EventLog;

/// What servicer 1 does at each control tick.
#[derive(Clone, Copy, PartialEq)]
enum Phase {
    /// Navigates, plans at the MPC ticks and commands.
    Active,
    /// Navigates, idles at the MPC ticks (controller stopped), commands nothing.
    Stopped,
    /// Gets no measurement; plans while it can dead-reckon.
    NoMeasurement,
}

/// Servicer 1 of the paper scenario, alone, in rvdock's plant.
struct Flight {
    sc: Scenario,
    plant: Plant,
    log: EventLog,
}

impl Flight {
    fn new() -> Self {
        let mut sc = Scenario::paper();
        sc.servicers.truncate(1);
        sc.obstacles.clear();
        let plant = Plant::new(&sc).unwrap();
        Self {
            sc,
            plant,
            log: EventLog::default(),
        }
    }

    fn agent(&self) -> Agent {
        Agent::new(self.sc.agent_config(0).unwrap()).unwrap()
    }

    fn dt(&self) -> f64 {
        self.sc.sim.integrator_dt_s
    }

    /// Fly control ticks `k0..k1` with `agent` in `phase(k)`.
    fn fly(&mut self, agent: &mut Agent, k0: usize, k1: usize, phase: impl Fn(usize) -> Phase) {
        let dt = self.dt();
        for k in k0..k1 {
            let t = k as f64 * dt;
            let p = phase(k);
            let m = if p == Phase::NoMeasurement {
                Measurements::none()
            } else {
                self.plant.measure(0, t, &mut self.log)
            };
            agent.sense(t, &m);
            if k % self.sc.sim.substeps == 0 {
                if p == Phase::Stopped {
                    agent.idle(MpcState::Stopped);
                } else {
                    agent.plan(t, &[]);
                }
            }
            let c = if p == Phase::Stopped {
                Command::zero()
            } else {
                agent.command()
            };
            let a = self.plant.actuate(
                0,
                t,
                &c.force_body_n,
                &c.torque_body_nm,
                Some(&mut self.log),
            );
            agent.applied(&a.force_saturated_n, &a.torque_saturated_nm, dt);
            self.plant.step(&[a.force_n], &[a.torque_nm], dt);
        }
    }

    /// Sense and plan at MPC tick `k` with `agent`, and with a fresh agent on the same
    /// measurement; return the fresh agent.
    fn resume(&mut self, agent: &mut Agent, k: usize) -> Agent {
        assert_eq!(k % self.sc.sim.substeps, 0);
        let t = k as f64 * self.dt();
        let m = self.plant.measure(0, t, &mut self.log);
        let mut fresh = self.agent();
        agent.sense(t, &m);
        fresh.sense(t, &m);
        agent.plan(t, &[]);
        fresh.plan(t, &[]);
        fresh
    }
}

fn max_abs_diff(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    assert_eq!(a.shape(), b.shape());
    a.iter()
        .zip(b.iter())
        .map(|(x, y)| {
            if x == y {
                0.0 // equal infinities included
            } else {
                (x - y).abs()
            }
        })
        .fold(0.0, f64::max)
}

fn col(v: &DVector<f64>) -> DMatrix<f64> {
    DMatrix::from_column_slice(v.len(), 1, v.as_slice())
}

/// The resumed agent's QP and plan are the fresh agent's.
fn assert_plans_like_a_fresh_agent(resumed: &Agent, fresh: &Agent) {
    assert_eq!(resumed.holding_radius_m(), fresh.holding_radius_m());
    assert_eq!(resumed.nav_status(), fresh.nav_status());
    let (q, p) = (resumed.mpc().last_qp(), fresh.mpc().last_qp());
    assert_eq!(max_abs_diff(&col(&q.f), &col(&p.f)), 0.0, "linear cost");
    assert_eq!(max_abs_diff(&col(&q.lb), &col(&p.lb)), 0.0, "lower bounds");
    assert_eq!(max_abs_diff(&col(&q.ub), &col(&p.ub)), 0.0, "upper bounds");
    let d = max_abs_diff(&q.a, &p.a);
    assert_eq!(
        d, 0.0,
        "constraint rows differ by up to {d:e}: a stale linearization"
    );
    // Same QP; the active-set backend may start from another working set, so the solutions
    // agree to its tolerance rather than bitwise.
    let (u, v) = (resumed.mpc().last_solution(), fresh.mpc().last_solution());
    let du = max_abs_diff(&col(u), &col(v));
    assert!(du <= 1e-6 * (1.0 + v.amax()), "plans differ by {du:e}");
}

#[test]
fn after_a_stopped_controller_the_mpc_plans_from_the_current_state_alone() {
    let mut f = Flight::new();
    let mut agent = f.agent();
    // 3 s of control, then 3 s with the controller stopped (free drift), then control again.
    f.fly(&mut agent, 0, 300, |_| Phase::Active);
    f.fly(&mut agent, 300, 600, |_| Phase::Stopped);
    let fresh = f.resume(&mut agent, 600);
    assert_plans_like_a_fresh_agent(&agent, &fresh);
}

#[test]
fn after_lost_navigation_the_mpc_plans_from_the_current_state_alone() {
    let mut f = Flight::new();
    let max_dr = f.sc.fdir.max_dead_reckon_s;
    let mut agent = f.agent();
    // 3 s of control, then no measurement for max_dead_reckon_s + 2 s: dead reckoning (the
    // agent still plans), then no estimate (idle), then a measurement again.
    let k_back = 300 + ((max_dr + 2.0) / f.dt()).round() as usize;
    let k_back = k_back.div_ceil(f.sc.sim.substeps) * f.sc.sim.substeps;
    f.fly(&mut agent, 0, 300, |_| Phase::Active);
    f.fly(&mut agent, 300, k_back, |_| Phase::NoMeasurement);
    let t_back = k_back as f64 * f.dt();
    assert!(
        agent.estimate().is_none(),
        "navigation must be lost by t = {t_back} s"
    );
    let fresh = f.resume(&mut agent, k_back);
    assert_plans_like_a_fresh_agent(&agent, &fresh);
}

/// Defers to Clarabel for the first `good` solves, then fails every one.
struct FailsAfter {
    inner: ClarabelSolver,
    k: usize,
    good: usize,
}

impl QpSolver for FailsAfter {
    fn name(&self) -> &'static str {
        "fails_after"
    }
    fn solve(&mut self, qp: &QpProblem, x: &mut DVector<f64>) -> QpOutcome {
        self.k += 1;
        if self.k > self.good {
            x.fill(f64::NAN);
            QpOutcome {
                status: QpStatus::NumericalError,
                iterations: 0,
            }
        } else {
            self.inner.solve(qp, x)
        }
    }
}

#[test]
fn a_failed_first_solve_after_an_outage_applies_no_plan_from_before_it() {
    let mut f = Flight::new();
    let mut cfg = f.sc.agent_config(0).unwrap();
    cfg.mpc.reference_fallback = false;
    // 1 s of control: solves at t = 0, 0.1, …, 0.9 succeed; every later one fails.
    let solver = FailsAfter {
        inner: ClarabelSolver::default(),
        k: 0,
        good: 10,
    };
    let mut agent = Agent::with_solver(cfg, Box::new(solver));
    f.fly(&mut agent, 0, 100, |_| Phase::Active);
    assert!(
        agent.correction().amax() > 0.0,
        "the last plan holds a correction"
    );
    f.fly(&mut agent, 100, 200, |_| Phase::Stopped);
    let t = 2.0;
    let m = f.plant.measure(0, t, &mut f.log);
    agent.sense(t, &m);
    let r = agent.plan(t, &[]);
    // The plan of t = 0.9 s was made for a state the drift has left; the inner loop alone
    // (U = 0) is what remains.
    assert_eq!(r.state, MpcState::Planned(MpcStatus::FallbackZero));
    assert_eq!(agent.correction().amax(), 0.0);
    // Without an outage the same failure shifts the plan of the step before.
    let mut f = Flight::new();
    let mut cfg = f.sc.agent_config(0).unwrap();
    cfg.mpc.reference_fallback = false;
    let solver = FailsAfter {
        inner: ClarabelSolver::default(),
        k: 0,
        good: 10,
    };
    let mut agent = Agent::with_solver(cfg, Box::new(solver));
    f.fly(&mut agent, 0, 100, |_| Phase::Active);
    let m = f.plant.measure(0, 1.0, &mut f.log);
    agent.sense(1.0, &m);
    let r = agent.plan(1.0, &[]);
    assert_eq!(r.state, MpcState::Planned(MpcStatus::FallbackShifted));
}

//! Criterion benches of the hot path (`cargo bench -p rvdock`).
//!
//! - `mpc_step/plan`: one `agent.plan(t, &inbox)` of servicer 1 at a representative
//!   mid-approach step of the paper scenario (the [`Simulation`] driven to t = 5 s, then the
//!   same inputs planned again and again: the warm start then finds the previous working set
//!   optimal, as it does at most steps of the run, median 1 iteration).
//! - `mpc_step/assembly_only`: the same `plan` with a backend whose `solve` returns at once
//!   (it reports `Solved` and leaves the warm guess): what remains is the QP assembly plus
//!   the plan bookkeeping (warm guess, prediction, slack check, a 264×66 product). There is
//!   no public assembly-only entry point in `control::mpc`.
//! - `qp/active_set_same_qp`: the backend alone on that step's QP, warm.
//! - `sim/paper_one_second`: `sim::run` of the paper scenario cut to 1 s (10 MPC steps of 3
//!   servicers, 100 integrator steps, set-up included).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::DVector;
use std::time::Duration;

use rvdock::agent::Agent;
use rvdock::qp::{ActiveSetSolver, QpOutcome, QpProblem, QpSolver, QpStatus};
use rvdock::scenario::Scenario;
use rvdock::sim::Simulation;

/// Mid-approach: servicers are ~10 m out, keep-outs and obstacles in play.
const MID_APPROACH_S: f64 = 5.0;

/// A backend that does nothing: `x` keeps the MPC's warm guess.
struct NoSolve;

impl QpSolver for NoSolve {
    fn name(&self) -> &'static str {
        "no_solve"
    }
    fn solve(&mut self, _qp: &QpProblem, _x: &mut DVector<f64>) -> QpOutcome {
        QpOutcome {
            status: QpStatus::Solved,
            iterations: 0,
        }
    }
}

/// The paper's closed loop run to the MPC tick at `MID_APPROACH_S` (planned there).
fn mid_approach(sc: &Scenario) -> Simulation {
    let mut sim = Simulation::new(sc).expect("paper scenario");
    let ticks = (MID_APPROACH_S / sc.sim.integrator_dt_s).round() as usize;
    for _ in 0..ticks {
        sim.step(&mut ());
    }
    // One more step handles the MPC tick itself.
    sim.step(&mut ());
    sim
}

fn mpc_step(c: &mut Criterion) {
    let sc = Scenario::paper();
    let mut sim = mid_approach(&sc);
    let t = MID_APPROACH_S;
    let inbox = sim.inbox(0).to_vec();
    let meas = *sim.measurements(0);
    let mut g = c.benchmark_group("mpc_step");
    {
        let agent = sim.agent_mut(0).expect("in-process agents");
        g.bench_function("plan", |b| b.iter(|| agent.plan(t, black_box(&inbox))));
    }
    let mut null = Agent::with_solver(sc.agent_config(0).expect("paper model"), Box::new(NoSolve));
    null.sense(t, &meas);
    g.bench_function("assembly_only", |b| {
        b.iter(|| null.plan(t, black_box(&inbox)))
    });
    g.finish();

    // The backend alone, on the QP of that step.
    let qp = sim
        .agent(0)
        .expect("in-process agents")
        .mpc()
        .last_qp()
        .clone();
    let mut solver = ActiveSetSolver::default();
    let mut x = DVector::zeros(qp.n());
    solver.solve(&qp, &mut x);
    c.bench_function("qp/active_set_same_qp", |b| {
        b.iter(|| solver.solve(black_box(&qp), &mut x))
    });
}

fn sim_second(c: &mut Criterion) {
    let mut sc = Scenario::paper();
    sc.sim.duration_s = 1.0;
    sc.sim.mpc_steps = (1.0 / sc.sim.mpc_dt_s).round() as usize;
    let mut g = c.benchmark_group("sim");
    g.sample_size(20);
    g.bench_function("paper_one_second", |b| {
        b.iter(|| rvdock::sim::run(black_box(&sc)).expect("runs"))
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = mpc_step, sim_second
}
criterion_main!(benches);

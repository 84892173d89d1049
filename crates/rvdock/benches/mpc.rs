//! Criterion benches of the hot path (`cargo bench -p rvdock`).
//!
//! - `mpc_step/plan`: one `agent.plan(&obs)` of servicer 1 at a representative mid-approach
//!   step of the paper scenario (the closed loop driven to t = 5 s with every agent, then
//!   the same observation planned again and again: the warm start then finds the previous
//!   working set optimal, as it does at most steps of the run, median 1 iteration).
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

use rvdock::agent::{Observation, ServicerAgent};
use rvdock::qp::{ActiveSetSolver, QpOutcome, QpProblem, QpSolver, QpStatus};
use rvdock::scenario::Scenario;

#[path = "../tests/common/mod.rs"]
mod common;
use common::ClosedLoop;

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

fn mid_approach() -> ClosedLoop {
    let mut lp = ClosedLoop::new(Scenario::paper());
    lp.run_to(MID_APPROACH_S);
    lp
}

fn mpc_step(c: &mut Criterion) {
    let mut lp = mid_approach();
    let (own, target, slots) = lp.observe(0);
    let obs = Observation {
        time_s: lp.time_s(),
        own,
        target,
        neighbours: &slots,
    };
    let mut g = c.benchmark_group("mpc_step");
    {
        let agent = &mut lp.agents[0];
        g.bench_function("plan", |b| b.iter(|| agent.plan(black_box(&obs))));
    }
    let sc = &lp.sc;
    let mut null = ServicerAgent::with_solver(
        &sc.servicers[0],
        &sc.controller,
        &sc.obstacles,
        sc.servicers.len() - 1,
        lp.truth.orbit.mean_motion_radps(),
        sc.sim.mpc_dt_s,
        Box::new(NoSolve),
    )
    .expect("paper model");
    g.bench_function("assembly_only", |b| b.iter(|| null.plan(black_box(&obs))));
    g.finish();

    // The backend alone, on the QP of that step.
    let qp = lp.agents[0].mpc().last_qp().clone();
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

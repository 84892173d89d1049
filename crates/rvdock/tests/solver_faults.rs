//! A failed solve never stops a run: it falls back (shifted plan, then `U = 0`), is counted in
//! the summary and marked in the samples, and the run goes on.

use nalgebra::DVector;
use rvdock::qp::{ClarabelSolver, QpOutcome, QpProblem, QpSolver, QpStatus};
use rvdock::scenario::Scenario;
use rvdock::sim::run_with;

/// Fails every solve whose index is in `fail(k)`, otherwise defers to Clarabel.
struct Flaky<F: Fn(u64) -> Option<QpStatus> + Send> {
    inner: ClarabelSolver,
    k: u64,
    fail: F,
}

impl<F: Fn(u64) -> Option<QpStatus> + Send> QpSolver for Flaky<F> {
    fn name(&self) -> &'static str {
        "flaky"
    }
    fn solve(&mut self, qp: &QpProblem, x: &mut DVector<f64>) -> QpOutcome {
        let k = self.k;
        self.k += 1;
        match (self.fail)(k) {
            Some(status) => {
                // Leave garbage behind, as a broken solver might.
                x.fill(f64::NAN);
                QpOutcome {
                    status,
                    iterations: 7,
                }
            }
            None => self.inner.solve(qp, x),
        }
    }
}

/// The paper scenario, shortened, with the reference-solver rescue off unless asked.
fn short_paper(duration_s: f64) -> Scenario {
    let mut sc = Scenario::paper();
    sc.controller.reference_fallback = false;
    sc.sim.duration_s = duration_s;
    sc.sim.mpc_steps = (duration_s / sc.sim.mpc_dt_s).round() as usize;
    sc
}

#[test]
fn failures_fall_back_and_are_counted() {
    let sc = short_paper(5.0);
    // Servicer 1: solves 2, 7, 12, … hit the iteration cap, and solves 20..=35 all fail (longer than
    // the 11-step plan, so the fallback runs out and drops to U = 0).
    let run = run_with(&sc, |i| {
        (i == 0).then(|| {
            Box::new(Flaky {
                inner: ClarabelSolver::default(),
                k: 0,
                fail: |k| {
                    if (20..=35).contains(&k) {
                        Some(QpStatus::NumericalError)
                    } else if k % 5 == 2 {
                        Some(QpStatus::MaxIterations)
                    } else {
                        None
                    }
                },
            }) as Box<dyn QpSolver>
        })
    })
    .unwrap();
    let s = &run.summary;
    let statuses: Vec<&str> = run
        .samples
        .iter()
        .filter(|r| r.id == 1)
        .map(|r| r.mpc_status)
        .collect();
    let failed = statuses.iter().filter(|s| **s != "solved").count() as u64;
    assert_eq!(s.mpc.failures, failed);
    assert_eq!(s.mpc.failures, s.mpc.fallback_shifted + s.mpc.fallback_zero);
    // k = 2, 7, 12, 17, 37, 42, 47 (7 failures) and 20..=35 (16): 23 among 51 solves.
    assert_eq!(s.mpc.solves, 3 * 51);
    assert_eq!(s.mpc.failures, 23);
    assert!(statuses.contains(&"fallback_shifted"));
    assert!(
        statuses.contains(&"fallback_zero"),
        "a 16-step outage must exhaust the 11-step plan"
    );
    // The 11-step plan covers 10 shifted fallbacks, then U = 0.
    let run_20: Vec<&str> = statuses[20..=35].to_vec();
    assert_eq!(
        run_20.iter().filter(|s| **s == "fallback_shifted").count(),
        10
    );
    assert_eq!(run_20.iter().filter(|s| **s == "fallback_zero").count(), 6);
    // The other servicers never failed, and the run reached its end with finite states.
    assert!(run
        .samples
        .iter()
        .filter(|r| r.id != 1)
        .all(|r| r.mpc_status == "solved"));
    assert_eq!(run.samples.last().unwrap().t_s, 5.0);
    assert!(run
        .samples
        .iter()
        .all(|r| r.position_m.iter().all(|v| v.is_finite())));
}

#[test]
fn a_solver_that_always_fails_leaves_the_inner_loop_alone() {
    let sc = short_paper(2.0);
    let run = run_with(&sc, |_| {
        Some(Box::new(Flaky {
            inner: ClarabelSolver::default(),
            k: 0,
            fail: |_| Some(QpStatus::Infeasible),
        }) as Box<dyn QpSolver>)
    })
    .unwrap();
    let s = &run.summary;
    assert_eq!(s.mpc.failures, s.mpc.solves);
    assert_eq!(s.mpc.fallback_shifted, 0, "there was never a plan to shift");
    // U = 0 is the stabilizing inner loop: the PD force saturates the thrusters, which the
    // summary reports.
    assert!(s.saturated_steps > 0);
    assert!(run.samples.iter().all(|r| r.mpc_status == "fallback_zero"));
}

#[test]
fn the_reference_solver_rescues_backend_failures() {
    let mut sc = short_paper(2.0);
    sc.controller.reference_fallback = true;
    let run = run_with(&sc, |i| {
        (i == 1).then(|| {
            Box::new(Flaky {
                inner: ClarabelSolver::default(),
                k: 0,
                fail: |k| (k % 3 == 0).then_some(QpStatus::MaxIterations),
            }) as Box<dyn QpSolver>
        })
    })
    .unwrap();
    let s = &run.summary;
    // Solves 0, 3, …, 18 of servicer 2 fail in the backend: 7 of 21.
    assert_eq!(s.mpc.backend_failures, 7);
    assert_eq!(s.mpc.reference_solves, 7);
    assert_eq!(s.mpc.failures, 0);
    let marked = run
        .samples
        .iter()
        .filter(|r| r.mpc_status == "solved_reference")
        .count();
    assert_eq!(marked, 7);
    assert!(run
        .samples
        .iter()
        .filter(|r| r.mpc_status == "solved_reference")
        .all(|r| r.id == 2));
}

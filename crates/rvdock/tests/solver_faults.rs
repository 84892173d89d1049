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
        .map(|r| r.mpc_status.as_str())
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
        .all(|r| r.mpc_status.as_str() == "solved"));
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
    assert!(run
        .samples
        .iter()
        .all(|r| r.mpc_status.as_str() == "fallback_zero"));
}

/// Hands the backend corrupted data: a NaN in the linear cost every `every`-th solve.
struct NanData {
    inner: ClarabelSolver,
    k: u64,
    every: u64,
}

impl QpSolver for NanData {
    fn name(&self) -> &'static str {
        "nan_data"
    }
    fn solve(&mut self, qp: &QpProblem, x: &mut DVector<f64>) -> QpOutcome {
        self.k += 1;
        if self.k % self.every == 0 {
            let mut bad = qp.clone();
            bad.f[0] = f64::NAN;
            let m = bad.m();
            bad.lb[m - 1] = f64::NAN;
            self.inner.solve(&bad, x)
        } else {
            self.inner.solve(qp, x)
        }
    }
}

/// Claims success but returns NaN.
struct LyingSolver;

impl QpSolver for LyingSolver {
    fn name(&self) -> &'static str {
        "lying"
    }
    fn solve(&mut self, _qp: &QpProblem, x: &mut DVector<f64>) -> QpOutcome {
        x.fill(f64::NAN);
        QpOutcome {
            status: QpStatus::Solved,
            iterations: 1,
        }
    }
}

fn all_finite(run: &rvdock::sim::RunResult) -> bool {
    run.samples.iter().all(|r| {
        [
            r.position_m,
            r.velocity_mps,
            r.force_cmd_n,
            r.force_n,
            r.torque_cmd_nm,
            r.torque_nm,
        ]
        .iter()
        .all(|v| v.iter().all(|x| x.is_finite()))
    })
}

#[test]
fn nan_qp_data_never_reaches_the_plant() {
    let sc = short_paper(3.0);
    let run = run_with(&sc, |i| {
        (i == 1).then(|| {
            Box::new(NanData {
                inner: ClarabelSolver::default(),
                k: 0,
                every: 4,
            }) as Box<dyn QpSolver>
        })
    })
    .unwrap();
    let s = &run.summary;
    let marked = run
        .samples
        .iter()
        .filter(|r| r.id == 2 && r.mpc_status.as_str() != "solved")
        .count() as u64;
    // Every 4th of servicer 2's 31 solves had NaN data: the backend or the MPC's own check
    // refused each one, and each fell back.
    assert_eq!(s.mpc.failures, 7, "{:?}", s.mpc);
    assert_eq!(marked, s.mpc.failures);
    assert_eq!(
        s.mpc.fallback_shifted, 7,
        "a plan was always there to shift"
    );
    assert!(all_finite(&run));
    assert_eq!(s.faults.nonfinite_commands_blocked, 0);
}

#[test]
fn a_solver_that_claims_success_with_nan_is_a_failure() {
    let sc = short_paper(1.0);
    let run = run_with(&sc, |i| {
        (i == 0).then(|| Box::new(LyingSolver) as Box<dyn QpSolver>)
    })
    .unwrap();
    let s = &run.summary;
    assert_eq!(s.mpc.failures, 11, "all of servicer 1's solves");
    assert!(run
        .samples
        .iter()
        .filter(|r| r.id == 1)
        .all(|r| r.mpc_status.as_str() == "fallback_zero"));
    assert!(all_finite(&run));
}

fn with_faults(duration_s: f64, extra: &str) -> Scenario {
    let text = rvdock::scenario::PAPER_TOML
        .replace("duration_s = 40.0", &format!("duration_s = {duration_s}"))
        + extra;
    Scenario::from_toml_str(&text, std::path::Path::new("test.toml")).unwrap()
}

#[test]
fn nan_measurements_are_rejected_counted_and_marked() {
    let sc = with_faults(
        2.0,
        "[[faults.navigation]]\nservicer = 1\nstart_s = 0.5\nend_s = 1.0\nmode = \"nan\"\n",
    );
    let run = rvdock::sim::run(&sc).unwrap();
    let s = &run.summary;
    assert!(all_finite(&run));
    // 0.5 s at 100 Hz, all dead-reckoned from the last valid measurement.
    assert_eq!(s.faults.nav.rejected_steps, 50);
    assert_eq!(s.faults.nav.lost_steps, 0);
    assert_eq!(s.mpc.failures, 0, "the MPC planned on the estimate");
    let marked: Vec<f64> = run
        .samples
        .iter()
        .filter(|r| r.id == 1 && r.nav_status.as_str() == "rejected")
        .map(|r| r.t_s)
        .collect();
    assert_eq!(marked.len(), 5, "{marked:?}");
    assert!(marked.iter().all(|t| (0.5 - 1e-9..1.0).contains(t)));
    let kinds: Vec<&str> = s.faults.events.iter().map(|e| e.kind.as_str()).collect();
    assert_eq!(
        kinds,
        [
            "nav_fault_start",
            "nav_measurement_rejected",
            "nav_fault_end",
            "nav_recovered"
        ]
    );
    // The CSV marks it too.
    let dir = std::env::temp_dir().join(format!("rvdock-nan-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    rvdock::sim::write_run(&dir, &sc, &run).unwrap();
    let csv = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let nav = header.iter().position(|h| *h == "nav_status").unwrap();
    let fault = header.iter().position(|h| *h == "fault").unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.iter().filter(|r| r[nav] == "rejected").count(), 5);
    assert_eq!(rows.iter().filter(|r| r[fault] == "nav_nan").count(), 5);
    assert!(
        !csv.contains("NaN"),
        "no NaN number anywhere in trajectory.csv"
    );
    let json = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    assert!(json.contains("\"rejected_steps\": 50"), "{json}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn without_dead_reckoning_a_nan_measurement_means_zero_command() {
    let sc = with_faults(
        1.5,
        "[[faults.navigation]]\nservicer = 2\nstart_s = 0.5\nend_s = 1.0\nmode = \"nan\"\n[fdir]\nmax_dead_reckon_s = 0.0\n",
    );
    let run = rvdock::sim::run(&sc).unwrap();
    let s = &run.summary;
    assert!(all_finite(&run));
    assert_eq!(s.faults.nav.lost_steps, 50);
    for r in run
        .samples
        .iter()
        .filter(|r| r.id == 2 && (0.5 - 1e-9..1.0).contains(&r.t_s))
    {
        assert_eq!(r.mpc_status.as_str(), "nav_lost", "t = {}", r.t_s);
        assert_eq!(r.nav_status.as_str(), "lost");
        assert_eq!(r.force_cmd_n.norm(), 0.0);
        assert_eq!(r.torque_cmd_nm.norm(), 0.0);
    }
    // Servicer 2's MPC was idle for 5 steps; nobody else's.
    assert_eq!(s.mpc.solves, 3 * 16 - 5);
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
        .filter(|r| r.mpc_status.as_str() == "solved_reference")
        .count();
    assert_eq!(marked, 7);
    assert!(run
        .samples
        .iter()
        .filter(|r| r.mpc_status.as_str() == "solved_reference")
        .all(|r| r.id == 2));
}

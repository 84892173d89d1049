//! `rvdock bench`: what one MPC step costs, per QP backend, and how it grows with neighbours.
//!
//! # The paper benchmark (`rvdock bench [SCENARIO]`)
//!
//! 1. **Closed loop, per backend** (`active_set`, `clarabel`): the scenario is run `repeats`
//!    times with `[controller] solver` set to the backend, nothing recorded, no figures. Each
//!    run gives the per-step figures of [`rvdock::control::MpcOutcome`] (`assembly_us`,
//!    `solve_us`, their sum the *step*, and the iterations) over every MPC step of every
//!    servicer, and the wall time of the whole `sim::run` (set-up, truth, controllers and
//!    summary). Each reported figure is the median over the repeats of that figure per run.
//! 2. **Recording**: one more run with the default backend, every QP captured by
//!    [`Recorder`]. The run is deterministic, so these are the QPs of the timed runs.
//! 3. **Re-solve**: every recorded QP is solved again, in order, one fresh solver per servicer
//!    (so the active set warm-starts exactly as in the loop), by each backend, timed per solve;
//!    then by Clarabel at tolerance [`REFERENCE_TOL`], the reference. `max_solution_diff` is
//!    the largest `‖x − x_ref‖∞` over the recorded QPs. Clarabel's iterate is only ~1e-5 from
//!    the minimizer on these (degenerate) QPs, so each reference is also polished to the
//!    exact minimizer ([`rvdock_oracle::polish`]); `max_solution_diff_exact` is the largest
//!    `‖x − x*‖∞` against that.
//!
//! `--export DIR` writes the recorded QPs (`qps.jsonl`, the format of
//! [`rvdock::qp::record`]), the figures with per-QP times aligned to `qps.jsonl`
//! (`rvdock.json`) and a format note (`README.md`), for `bench/compare_solvers.py`.
//!
//! # Scaling (`rvdock bench --scaling`)
//!
//! For `N = 1 … max_servicers` servicers, a scenario derived from the given one: no
//! obstacles, the ports on a Fibonacci sphere of radius [`SCALING_PORT_RADIUS_M`]-or-more
//! about the target centre, the starts on a Fibonacci sphere of radius
//! [`SCALING_START_RADIUS_M`], both checked to be at least `r_CAS` (plus the MPC's keep-out
//! margin, times 1.5) apart. The per-step figures are reported against the number of
//! neighbours `N − 1`, with least-squares fits of degree 1 and 2.

use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use nalgebra::{DVector, Vector3};
use rvdock::math::quantile;
use rvdock::qp::record::{write_jsonl, RecordedQp, Recorder};
use rvdock::qp::{ClarabelSolver, QpSolver, QpStatus, SolverKind};
use rvdock::scenario::schema::ServicerEntry;
use rvdock::scenario::Scenario;
use serde_json::{json, Value};

use crate::console::{count, fixed, num, sig, Align, Table};

/// Tolerance of the reference re-solve (Clarabel's gap and feasibility tolerances).
pub const REFERENCE_TOL: f64 = 1e-12;

/// The backends compared, in report order.
pub const BACKENDS: [SolverKind; 2] = [SolverKind::ActiveSet, SolverKind::Clarabel];

/// Smallest port radius of the scaling scenarios (m); raised when `r_CAS` needs it.
pub const SCALING_PORT_RADIUS_M: f64 = 2.0;

/// Radius of the start shell of the scaling scenarios (m).
pub const SCALING_START_RADIUS_M: f64 = 22.0;

/// Time windows (s) of the per-phase step medians: the approach with the constraints in
/// play, the final approach and docking, and station keeping at the ports (the paper run
/// docks at 21–25 s), whose cheap steps dominate the whole-run median.
pub const WINDOWS_S: [(f64, f64); 3] = [(0.0, 10.0), (10.0, 20.0), (20.0, f64::INFINITY)];

/// The `q`-quantile by nearest rank ([`rvdock::math::quantile`], as the run summary computes
/// it); 0 when empty.
fn q_or_0(v: &[f64], q: f64) -> f64 {
    quantile(v, q).unwrap_or(0.0)
}

fn median(v: &[f64]) -> f64 {
    q_or_0(v, 0.5)
}

/// The figures of one closed-loop run.
#[derive(Debug, Clone)]
struct LoopRun {
    step_us: Vec<f64>,
    assembly_us: Vec<f64>,
    solve_us: Vec<f64>,
    plan_us: Vec<f64>,
    iterations: Vec<f64>,
    /// Time of each step (s).
    t_s: Vec<f64>,
    wall_ms: f64,
    /// CPU time of the run's thread (ms; NaN where unknown): the wall time less what other
    /// processes took from it on a loaded machine.
    cpu_ms: f64,
    docked_all: bool,
    docked: usize,
    failures: u64,
}

/// CPU time this thread has run (ns), where Linux tells it (`/proc/thread-self/schedstat`).
fn thread_cpu_ns() -> Option<u64> {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

fn closed_loop(sc: &Scenario) -> Result<LoopRun, String> {
    let cpu0 = thread_cpu_ns();
    let t = Instant::now();
    let run = rvdock::sim::run(sc).map_err(|e| e.to_string())?;
    let wall_ms = t.elapsed().as_secs_f64() * 1e3;
    let cpu_ms = match (cpu0, thread_cpu_ns()) {
        (Some(a), Some(b)) => (b.saturating_sub(a)) as f64 * 1e-6,
        _ => f64::NAN,
    };
    let steps = run
        .samples
        .iter()
        .filter(|s| s.mpc_status != rvdock::agent::MpcState::Off);
    let mut r = LoopRun {
        step_us: Vec::with_capacity(run.samples.len()),
        assembly_us: Vec::with_capacity(run.samples.len()),
        solve_us: Vec::with_capacity(run.samples.len()),
        plan_us: Vec::with_capacity(run.samples.len()),
        iterations: Vec::with_capacity(run.samples.len()),
        t_s: Vec::with_capacity(run.samples.len()),
        wall_ms,
        cpu_ms,
        docked_all: run.summary.docked_all,
        docked: run.summary.servicers.iter().filter(|s| s.docked).count(),
        failures: run.summary.mpc.failures,
    };
    for s in steps {
        r.step_us.push(s.assembly_us + s.solve_us);
        r.assembly_us.push(s.assembly_us);
        r.solve_us.push(s.solve_us);
        r.plan_us.push(s.plan_us);
        r.iterations.push(f64::from(s.qp_iterations));
        r.t_s.push(s.t_s);
    }
    Ok(r)
}

/// Per-run figures, then their median over the repeats.
#[derive(Debug, Clone, Default)]
struct LoopFigures {
    step_us_median: f64,
    step_us_p99: f64,
    step_us_max: f64,
    step_ms_total: f64,
    /// Median step time in each window of [`WINDOWS_S`].
    step_us_median_by_window: Vec<f64>,
    assembly_us_median: f64,
    assembly_us_p99: f64,
    solve_us_median: f64,
    solve_us_p99: f64,
    plan_us_median: f64,
    plan_us_p99: f64,
    iterations_median: f64,
    run_wall_ms: f64,
    run_wall_ms_min: f64,
    run_cpu_ms: f64,
    steps: usize,
    docked_all: bool,
    docked: usize,
    failures: u64,
}

fn summarize_runs(runs: &[LoopRun]) -> LoopFigures {
    let per = |f: &dyn Fn(&LoopRun) -> f64| median(&runs.iter().map(f).collect::<Vec<_>>());
    LoopFigures {
        step_us_median: per(&|r| median(&r.step_us)),
        step_us_p99: per(&|r| q_or_0(&r.step_us, 0.99)),
        step_us_max: per(&|r| q_or_0(&r.step_us, 1.0)),
        step_ms_total: per(&|r| r.step_us.iter().sum::<f64>() * 1e-3),
        step_us_median_by_window: WINDOWS_S
            .iter()
            .map(|&(a, b)| {
                per(&|r| {
                    let v: Vec<f64> = r
                        .t_s
                        .iter()
                        .zip(&r.step_us)
                        .filter(|(t, _)| **t >= a && **t < b)
                        .map(|(_, s)| *s)
                        .collect();
                    median(&v)
                })
            })
            .collect(),
        assembly_us_median: per(&|r| median(&r.assembly_us)),
        assembly_us_p99: per(&|r| q_or_0(&r.assembly_us, 0.99)),
        solve_us_median: per(&|r| median(&r.solve_us)),
        solve_us_p99: per(&|r| q_or_0(&r.solve_us, 0.99)),
        plan_us_median: per(&|r| median(&r.plan_us)),
        plan_us_p99: per(&|r| q_or_0(&r.plan_us, 0.99)),
        iterations_median: per(&|r| median(&r.iterations)),
        run_wall_ms: per(&|r| r.wall_ms),
        run_wall_ms_min: runs.iter().map(|r| r.wall_ms).fold(f64::INFINITY, f64::min),
        run_cpu_ms: per(&|r| r.cpu_ms),
        steps: runs.first().map_or(0, |r| r.step_us.len()),
        docked_all: runs.iter().all(|r| r.docked_all),
        docked: runs.iter().map(|r| r.docked).min().unwrap_or(0),
        failures: runs.iter().map(|r| r.failures).max().unwrap_or(0),
    }
}

/// Run `sc` `repeats` times with backend `kind`.
fn timed_runs(sc: &Scenario, kind: SolverKind, repeats: usize) -> Result<Vec<LoopRun>, String> {
    let mut sc = sc.clone();
    sc.controller.solver = kind;
    (0..repeats.max(1)).map(|_| closed_loop(&sc)).collect()
}

/// Every QP of one run with the scenario's default backend `kind`, in call order.
fn record(sc: &Scenario, kind: SolverKind) -> Result<Vec<RecordedQp>, String> {
    let mut sc = sc.clone();
    sc.controller.solver = kind;
    let log = Arc::new(Mutex::new(Vec::new()));
    let ids: Vec<usize> = sc.servicers.iter().map(|s| s.id).collect();
    rvdock::sim::run_with(&sc, |i| {
        Some(Box::new(Recorder::new(
            kind.build_default(),
            ids[i],
            Arc::clone(&log),
        )) as Box<dyn QpSolver>)
    })
    .map_err(|e| e.to_string())?;
    let qps = std::mem::take(&mut *log.lock().map_err(|_| "recorder log poisoned")?);
    Ok(qps)
}

/// A re-solve of the recorded sequence by one backend.
#[derive(Debug, Clone)]
struct Resolve {
    x: Vec<Option<DVector<f64>>>,
    us: Vec<f64>,
    iterations: Vec<f64>,
}

/// Solve `qps` in order with one `make()` per servicer, the previous solution of the same
/// servicer shifted by one step as the guess (as the MPC passes it). With `warm_cache`, every
/// QP's data are read once before its timed solve, as in the closed loop, where the assembly
/// has just written them; otherwise a solve starts by fetching ~140 kB from memory.
fn resolve(qps: &[RecordedQp], make: &dyn Fn() -> Box<dyn QpSolver>, warm_cache: bool) -> Resolve {
    let ids = qps.iter().map(|r| r.servicer).max().unwrap_or(0) + 1;
    let mut solvers: Vec<Option<Box<dyn QpSolver>>> = (0..ids).map(|_| None).collect();
    let mut prev: Vec<Option<DVector<f64>>> = vec![None; ids];
    let mut out = Resolve {
        x: Vec::with_capacity(qps.len()),
        us: Vec::with_capacity(qps.len()),
        iterations: Vec::with_capacity(qps.len()),
    };
    for r in qps {
        let n = r.qp.n();
        let mut x = DVector::zeros(n);
        if let Some(p) = prev[r.servicer].as_ref().filter(|p| p.len() == n) {
            for i in 0..n.saturating_sub(6) {
                x[i] = p[i + 6];
            }
        }
        let solver = solvers[r.servicer].get_or_insert_with(make);
        if warm_cache {
            let touch =
                r.qp.a
                    .iter()
                    .chain(r.qp.h.iter())
                    .chain(r.qp.f.iter())
                    .sum::<f64>()
                    + r.qp
                        .lb
                        .iter()
                        .chain(r.qp.ub.iter())
                        .filter(|v| v.is_finite())
                        .sum::<f64>();
            std::hint::black_box(touch);
        }
        let t = Instant::now();
        let o = solver.solve(&r.qp, &mut x);
        out.us.push(t.elapsed().as_secs_f64() * 1e6);
        out.iterations.push(f64::from(o.iterations));
        let ok = o.status == QpStatus::Solved && x.iter().all(|v| v.is_finite());
        prev[r.servicer] = ok.then(|| x.clone());
        out.x.push(ok.then_some(x));
    }
    out
}

/// Largest `‖x − x_ref‖∞` over the QPs both solved, and the number where either failed.
fn max_diff(x: &[Option<DVector<f64>>], reference: &[Option<DVector<f64>>]) -> (f64, usize) {
    let mut worst: f64 = 0.0;
    let mut unsolved = 0;
    for (a, b) in x.iter().zip(reference) {
        match (a, b) {
            (Some(a), Some(b)) => worst = worst.max((a - b).amax()),
            _ => unsolved += 1,
        }
    }
    (worst, unsolved)
}

/// The machine the figures come from.
pub fn machine() -> Value {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_owned())
        })
        .unwrap_or_else(|| "unknown".to_owned());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    json!({ "cpu": cpu, "cores": cores, "os": std::env::consts::OS })
}

/// The 1-minute load average, if the system tells it.
pub fn load_average() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

fn round(v: f64, digits: i32) -> f64 {
    let s = 10f64.powi(digits);
    (v * s).round() / s
}

/// What `rvdock bench` prints and exports.
pub struct PaperBench {
    /// The JSON object of `--json`.
    pub json: Value,
    /// The human table.
    pub text: String,
}

/// The paper benchmark of the module docs on `sc`, `repeats` closed-loop runs per backend,
/// exporting to `export` when given.
pub fn paper_bench(
    sc: &Scenario,
    repeats: usize,
    export: Option<&Path>,
) -> Result<PaperBench, String> {
    let load_before = load_average();
    let mut loops = Vec::new();
    let mut last_runs = Vec::new();
    for kind in BACKENDS {
        note!(
            "bench: {} closed-loop {} with the {} backend",
            repeats.max(1),
            if repeats.max(1) == 1 { "run" } else { "runs" },
            kind.as_str()
        );
        let runs = timed_runs(sc, kind, repeats)?;
        loops.push(summarize_runs(&runs));
        last_runs.push(runs.last().cloned());
    }
    note!("bench: recording every QP of one run, then re-solving them with each backend");
    let qps = record(sc, SolverKind::default())?;
    let resolves: Vec<Resolve> = BACKENDS
        .iter()
        .map(|&kind| resolve(&qps, &|| kind.build_default(), true))
        .collect();
    let cold = resolve(&qps, &|| SolverKind::ActiveSet.build_default(), false);
    let reference = resolve(
        &qps,
        &|| Box::new(ClarabelSolver::with_tolerance(REFERENCE_TOL)),
        false,
    );
    let exact: Vec<Option<DVector<f64>>> = qps
        .iter()
        .zip(&reference.x)
        .map(|(r, x)| x.as_ref().and_then(|x| rvdock_oracle::polish(&r.qp, x)))
        .collect();
    let load_after = load_average();
    let ref_failures = reference.x.iter().filter(|x| x.is_none()).count();
    let exact_failures = exact.iter().filter(|x| x.is_none()).count();

    let (n, m) = qps.first().map_or((0, 0), |r| (r.qp.n(), r.qp.m()));
    let mut backends = serde_json::Map::new();
    let mut rows = Vec::new();
    for (k, kind) in BACKENDS.iter().enumerate() {
        let l = &loops[k];
        let r = &resolves[k];
        let (diff, unsolved) = max_diff(&r.x, &reference.x);
        let (diff_exact, _) = max_diff(&r.x, &exact);
        backends.insert(
            kind.as_str().to_owned(),
            json!({
                "step_us_median": round(l.step_us_median, 3),
                "step_us_p99": round(l.step_us_p99, 3),
                "step_us_max": round(l.step_us_max, 3),
                "step_ms_total": round(l.step_ms_total, 3),
                "step_us_median_by_window": WINDOWS_S
                    .iter()
                    .zip(&l.step_us_median_by_window)
                    .map(|(&(a, b), &v)| json!({"from_s": a, "to_s": if b.is_finite() { json!(b) } else { Value::Null }, "step_us_median": round(v, 3)}))
                    .collect::<Vec<_>>(),
                "assembly_us_median": round(l.assembly_us_median, 3),
                "assembly_us_p99": round(l.assembly_us_p99, 3),
                "solve_us_median": round(l.solve_us_median, 3),
                "solve_us_p99": round(l.solve_us_p99, 3),
                "plan_us_median": round(l.plan_us_median, 3),
                "plan_us_p99": round(l.plan_us_p99, 3),
                "iterations_median": l.iterations_median,
                "max_solution_diff": diff,
                "max_solution_diff_exact": diff_exact,
                "run_wall_ms": round(l.run_wall_ms, 3),
                "run_wall_ms_min": round(l.run_wall_ms_min, 3),
                "run_cpu_ms": round(l.run_cpu_ms, 3),
                "steps": l.steps,
                "docked_all": l.docked_all,
                "mpc_failures": l.failures,
                "resolve_us_median": round(median(&r.us), 3),
                "resolve_us_p99": round(q_or_0(&r.us, 0.99), 3),
                "resolve_us_max": round(q_or_0(&r.us, 1.0), 3),
                "resolve_iterations_median": median(&r.iterations),
                "resolve_unsolved": unsolved,
            }),
        );
        if *kind == SolverKind::ActiveSet {
            backends[kind.as_str()]["resolve_cold_cache_us_median"] =
                json!(round(median(&cold.us), 3));
            backends[kind.as_str()]["resolve_cold_cache_us_p99"] =
                json!(round(q_or_0(&cold.us, 0.99), 3));
        }
        rows.push(vec![
            kind.as_str().to_owned(),
            fixed(l.step_us_median, 1),
            fixed(l.step_us_p99, 1),
            fixed(l.step_us_max, 1),
            fixed(l.assembly_us_median, 1),
            fixed(l.solve_us_median, 1),
            num(l.iterations_median, 3),
            fixed(median(&r.us), 1),
            sig(diff, 2),
            sig(diff_exact, 2),
            fixed(l.run_wall_ms, 1),
            fixed(l.run_cpu_ms, 1),
        ]);
    }
    let mach = machine();
    let obj = json!({
        "scenario": sc.name,
        "servicers": sc.servicers.len(),
        "n": n,
        "m": m,
        "qps": qps.len(),
        "repeats": repeats.max(1),
        "reference": format!("clarabel, tolerance {REFERENCE_TOL:e}"),
        "reference_unsolved": ref_failures,
        "reference_exact_unsolved": exact_failures,
        "machine": {
            "cpu": mach["cpu"],
            "cores": mach["cores"],
            "os": mach["os"],
            "load_1min_before": load_before,
            "load_1min_after": load_after,
        },
        "backends": Value::Object(backends),
    });

    let mut text = String::new();
    text.push_str(&format!(
        "rvdock bench: {}, {} servicers, {} QPs (n = {n} variables, m = {m} rows); medians over {} per backend\n",
        sc.name,
        sc.servicers.len(),
        qps.len(),
        count(repeats.max(1) as u64, "closed-loop run", "closed-loop runs")
    ));
    text.push_str(&format!(
        "machine: {}, {} cores; load average {} before, {} after\n\n",
        mach["cpu"].as_str().unwrap_or("unknown"),
        mach["cores"],
        load_before.map_or("?".into(), |l| format!("{l:.2}")),
        load_after.map_or("?".into(), |l| format!("{l:.2}")),
    ));
    let mut t = Table::new().column("backend", "", Align::Left);
    for (name, unit) in [
        ("step p50", "µs"),
        ("step p99", "µs"),
        ("step max", "µs"),
        ("assembly p50", "µs"),
        ("solve p50", "µs"),
        ("iterations p50", ""),
        ("re-solve p50", "µs"),
        ("‖x − x_ref‖∞", "max"),
        ("‖x − x*‖∞", "max"),
        ("run wall", "ms"),
        ("run CPU", "ms"),
    ] {
        t = t.column(name, unit, Align::Right);
    }
    for r in rows {
        t.row(r);
    }
    text.push_str(&t.render(""));
    text.push_str(&format!(
        "\nstep = assembly + solve of one MPC step in the closed loop (wall time); run = the whole simulation.\n\
         x_ref: Clarabel at tolerance {REFERENCE_TOL:e} on the {} recorded QPs ({ref_failures} unsolved); \
         x*: x_ref polished to its KKT point ({exact_failures} not polished).\n\
         re-solve: the recorded QPs in order, warm-started, each QP's data in cache \
         (the active set from a cold cache: median {:.1} µs).\n\n",
        qps.len(),
        median(&cold.us)
    ));
    for (kind, l) in BACKENDS.iter().zip(&loops) {
        let share = if l.run_wall_ms > 0.0 {
            100.0 * l.step_ms_total / l.run_wall_ms
        } else {
            f64::NAN
        };
        text.push_str(&format!(
            "{}: {} MPC steps took {} ms in all, {} % of the run's {} ms wall time (the run's thread had {} ms of CPU); \
             plan() median {} µs, p99 {} µs; step median {}; {}, {}\n",
            kind.as_str(),
            l.steps,
            sig(l.step_ms_total, 3),
            fixed(share, 0),
            sig(l.run_wall_ms, 3),
            sig(l.run_cpu_ms, 3),
            fixed(l.plan_us_median, 1),
            fixed(l.plan_us_p99, 1),
            WINDOWS_S
                .iter()
                .zip(&l.step_us_median_by_window)
                .map(|(&(a, b), v)| if b.is_finite() {
                    format!("{v:.1} µs in {a}–{b} s")
                } else {
                    format!("{v:.1} µs after {a} s")
                })
                .collect::<Vec<_>>()
                .join(", "),
            if l.docked_all {
                "every servicer docked".to_owned()
            } else {
                format!("{} of {} servicers docked", l.docked, sc.servicers.len())
            },
            count(l.failures, "MPC failure", "MPC failures"),
        ));
    }

    if let Some(dir) = export {
        export_qps(dir, &qps, &obj, &resolves, &cold, &last_runs[0])?;
        text.push_str(&format!(
            "exported {} QPs to {}\n",
            qps.len(),
            dir.join("qps.jsonl").display()
        ));
    }
    Ok(PaperBench { json: obj, text })
}

const EXPORT_README: &str = "\
# Recorded QPs of one `rvdock bench` run

- `qps.jsonl`: one JSON object per MPC step of each servicer, in the order the closed loop
  solved them (time, then servicer). The format is that of `rvdock::qp::record`:
  `H` (n×n, row-major), `f`, `A` (m×n, row-major), `lb`, `ub` (`null` = unbounded), `soft`
  (per row), `soft_l1_weight` ρ₁, `soft_l2_weight` ρ₂, `x` (rvdock's active-set solution),
  `status`, `iterations`, `servicer` (1-based), `step` (0-based per servicer).
  The problem is
  `min ½xᵀHx + fᵀx + Σ_soft (ρ₁ sᵢ + ½ρ₂ sᵢ²)` s.t. `lb ≤ Ax ≤ ub` on hard rows and
  `lbᵢ − sᵢ ≤ aᵢᵀx ≤ ubᵢ + sᵢ, sᵢ ≥ 0` on soft rows.
- `rvdock.json`: the `rvdock bench --json` figures of the same invocation, and under `per_qp`
  arrays aligned with the lines of `qps.jsonl`: `active_set_resolve_us` and
  `clarabel_resolve_us` (re-solve of exactly these QPs in order, warm-started per servicer,
  each QP's data read once before its timed solve), `active_set_resolve_cold_cache_us` (the
  same without that read),
  `step_us`, `assembly_us`, `solve_us`, `plan_us` (the closed loop with the active set, last
  repeat; `plan_us` is the whole `agent.plan` call).

`bench/compare_solvers.py DIR` re-solves them with OSQP, DAQP and Clarabel.
";

fn export_qps(
    dir: &Path,
    qps: &[RecordedQp],
    figures: &Value,
    resolves: &[Resolve],
    cold: &Resolve,
    active_loop: &Option<LoopRun>,
) -> Result<(), String> {
    std::fs::create_dir_all(dir)
        .map_err(|e| format!("cannot create the export directory {}: {e}", dir.display()))?;
    let path = dir.join("qps.jsonl");
    let file = std::fs::File::create(&path)
        .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    let mut w = std::io::BufWriter::new(file);
    write_jsonl(&mut w, qps).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    std::io::Write::flush(&mut w).map_err(|e| format!("cannot write {}: {e}", path.display()))?;

    let mut per_qp = serde_json::Map::new();
    per_qp.insert(
        "servicer".into(),
        json!(qps.iter().map(|r| r.servicer).collect::<Vec<_>>()),
    );
    per_qp.insert(
        "step".into(),
        json!(qps.iter().map(|r| r.step).collect::<Vec<_>>()),
    );
    for (kind, r) in BACKENDS.iter().zip(resolves) {
        per_qp.insert(format!("{}_resolve_us", kind.as_str()), json!(r.us));
    }
    per_qp.insert("active_set_resolve_cold_cache_us".into(), json!(cold.us));
    // The closed loop's steps are ordered by time, then servicer: the order of the log.
    if let Some(l) = active_loop
        .as_ref()
        .filter(|l| l.step_us.len() == qps.len())
    {
        per_qp.insert("step_us".into(), json!(l.step_us));
        per_qp.insert("assembly_us".into(), json!(l.assembly_us));
        per_qp.insert("solve_us".into(), json!(l.solve_us));
        per_qp.insert("plan_us".into(), json!(l.plan_us));
    }
    let mut obj = figures.clone();
    obj["per_qp"] = Value::Object(per_qp);
    let path = dir.join("rvdock.json");
    std::fs::write(
        &path,
        serde_json::to_string(&obj).map_err(|e| e.to_string())?,
    )
    .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    let path = dir.join("README.md");
    std::fs::write(&path, EXPORT_README)
        .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    Ok(())
}

/// `count` points spread evenly over the unit sphere (the golden-angle spiral).
pub fn fibonacci_sphere(count: usize) -> Vec<Vector3<f64>> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..count)
        .map(|i| {
            if count == 1 {
                return Vector3::z();
            }
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / count as f64;
            let rho = (1.0 - z * z).sqrt();
            let a = golden * i as f64;
            Vector3::new(rho * a.cos(), rho * a.sin(), z)
        })
        .collect()
}

/// The smallest distance between two of `p` (infinite for fewer than two).
pub fn min_spacing(p: &[Vector3<f64>]) -> f64 {
    let mut d = f64::INFINITY;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            d = d.min((p[i] - p[j]).norm());
        }
    }
    d
}

/// The scaling scenario with `count` servicers derived from `base` (see the module docs);
/// `port_radius_m` and `start_radius_m` size the two spheres.
pub fn spread_scenario(
    base: &Scenario,
    count: usize,
    port_radius_m: f64,
    start_radius_m: f64,
) -> Result<Scenario, String> {
    let c = &base.controller;
    let spacing = 1.5 * (c.servicer_safety_distance_m + c.keep_out_margin_m);
    let ports: Vec<Vector3<f64>> = fibonacci_sphere(count)
        .into_iter()
        .map(|p| p * port_radius_m)
        .collect();
    // The starts: the same spiral turned by a fixed rotation, so that no servicer starts right
    // above its own port's initial direction by construction.
    let turn = nalgebra::Rotation3::from_euler_angles(0.3, -0.5, 0.7);
    let starts: Vec<Vector3<f64>> = fibonacci_sphere(count)
        .into_iter()
        .map(|p| turn * p * start_radius_m)
        .collect();
    for (what, pts) in [("ports", &ports), ("starts", &starts)] {
        let d = min_spacing(pts);
        if d < spacing {
            return Err(format!(
                "{count} {what} are only {d:.3} m apart, less than 1.5 (r_CAS + keep-out margin) = {spacing:.3} m"
            ));
        }
    }
    let mut file = base.file.clone();
    file.name = format!("{}-spread-{count}", base.name);
    file.obstacles.clear();
    file.servicers = ports
        .iter()
        .zip(&starts)
        .map(|(p, s)| ServicerEntry {
            initial_rotation_vector_rad: [0.0; 3],
            initial_angular_velocity_radps: [0.0; 3],
            initial_position_m: [s.x, s.y, s.z],
            initial_velocity_mps: [0.0; 3],
            docking_port_m: [p.x, p.y, p.z],
            mass_kg: None,
            inertia_kgm2: None,
            angular_momentum: None,
            max_force_n: None,
            max_torque_nm: None,
        })
        .collect();
    Scenario::from_parsed(file, Path::new("<rvdock bench --scaling>")).map_err(|e| e.to_string())
}

/// Least-squares polynomial fit of degree `deg` (1 or 2) of `y` on `x`: coefficients from the
/// constant up, and R².
pub fn poly_fit(x: &[f64], y: &[f64], deg: usize) -> (Vec<f64>, f64) {
    let k = deg + 1;
    let a = nalgebra::DMatrix::from_fn(x.len(), k, |i, j| x[i].powi(j as i32));
    let b = DVector::from_column_slice(y);
    let coef = a
        .clone()
        .svd(true, true)
        .solve(&b, 1e-12)
        .unwrap_or_else(|_| DVector::zeros(k));
    let fit = &a * &coef;
    let mean = y.iter().sum::<f64>() / y.len().max(1) as f64;
    let ss_res: f64 = y.iter().zip(fit.iter()).map(|(y, f)| (y - f).powi(2)).sum();
    let ss_tot: f64 = y.iter().map(|y| (y - mean).powi(2)).sum();
    let r2 = if ss_tot > 0.0 {
        1.0 - ss_res / ss_tot
    } else {
        1.0
    };
    (coef.iter().copied().collect(), r2)
}

/// The scaling study of the module docs: `1 … max_servicers` servicers, `repeats` runs each
/// (as `repeats` interleaved sweeps over the counts).
pub fn scaling_bench(
    base: &Scenario,
    max_servicers: usize,
    repeats: usize,
) -> Result<PaperBench, String> {
    let c = &base.controller;
    // One port radius for every N, large enough for the densest set.
    let dense = fibonacci_sphere(max_servicers.max(2));
    let spacing = 1.5 * (c.servicer_safety_distance_m + c.keep_out_margin_m);
    let port_radius = SCALING_PORT_RADIUS_M
        .max(c.holding_radius_min_m)
        .max(spacing / min_spacing(&dense) * 1.001);
    let load_before = load_average();
    let mut points = Vec::new();
    let mut text = String::new();
    text.push_str(&format!(
        "rvdock bench --scaling: {} derived, no obstacles, ports on a {port_radius:.2} m sphere, starts on a {SCALING_START_RADIUS_M:.0} m shell; medians over {}\n\n",
        base.name,
        count(repeats.max(1) as u64, "run", "runs")
    ));
    let mut table = Table::new()
        .column("servicers", "", Align::Right)
        .column("neighbours", "", Align::Right)
        .column("QP rows", "", Align::Right);
    for (name, unit) in [
        ("step p50", "µs"),
        ("step p99", "µs"),
        ("assembly p50", "µs"),
        ("solve p50", "µs"),
        ("iterations p50", ""),
        ("docked", ""),
        ("run wall", "ms"),
    ] {
        table = table.column(name, unit, Align::Right);
    }
    // Sweeps interleaved (1 … max, then again): a load spike on the shared machine then
    // spoils one run of several counts, not every run of one count.
    let counts: Vec<usize> = (1..=max_servicers.max(1)).collect();
    let scenarios = counts
        .iter()
        .map(|&c| spread_scenario(base, c, port_radius, SCALING_START_RADIUS_M))
        .collect::<Result<Vec<_>, _>>()?;
    let mut runs: Vec<Vec<LoopRun>> = vec![Vec::new(); counts.len()];
    for _ in 0..repeats.max(1) {
        for (k, sc) in scenarios.iter().enumerate() {
            runs[k].extend(timed_runs(sc, SolverKind::default(), 1)?);
        }
    }
    for ((&ns, sc), runs) in counts.iter().zip(&scenarios).zip(&runs) {
        let l = summarize_runs(runs);
        let rows = sc.mpc_layout().rows;
        table.row(vec![
            ns.to_string(),
            (ns - 1).to_string(),
            rows.to_string(),
            fixed(l.step_us_median, 2),
            fixed(l.step_us_p99, 2),
            fixed(l.assembly_us_median, 2),
            fixed(l.solve_us_median, 2),
            num(l.iterations_median, 3),
            format!("{}/{ns}", l.docked),
            fixed(l.run_wall_ms, 1),
        ]);
        points.push((ns, rows, l));
    }
    text.push_str(&table.render(""));
    let nb: Vec<f64> = points.iter().map(|(c, _, _)| (*c - 1) as f64).collect();
    let mut fits = serde_json::Map::new();
    text.push_str("\nleast-squares fits against the number of neighbours k (µs):\n");
    for (name, f) in [
        (
            "step_us_median",
            &(|l: &LoopFigures| l.step_us_median) as &dyn Fn(&LoopFigures) -> f64,
        ),
        ("assembly_us_median", &|l: &LoopFigures| {
            l.assembly_us_median
        }),
        ("solve_us_median", &|l: &LoopFigures| l.solve_us_median),
    ] {
        let y: Vec<f64> = points.iter().map(|(_, _, l)| f(l)).collect();
        let (lin, r2_lin) = poly_fit(&nb, &y, 1);
        let (quad, r2_quad) = poly_fit(&nb, &y, 2);
        let kmax = nb.last().copied().unwrap_or(0.0);
        // Share of the fitted cost at the largest k that the k² term carries.
        let fitted = quad[0] + quad[1] * kmax + quad[2] * kmax * kmax;
        let share = if fitted.abs() > 0.0 {
            quad[2] * kmax * kmax / fitted
        } else {
            0.0
        };
        text.push_str(&format!(
            "  {name:<19} linear {:.2} + {:.3} k (R² {r2_lin:.3});  quadratic {:.2} + {:.3} k + {:.4} k² (R² {r2_quad:.3}), k² share at k = {kmax}: {:.1} %\n",
            lin[0], lin[1], quad[0], quad[1], quad[2], 100.0 * share
        ));
        fits.insert(
            name.to_owned(),
            json!({
                "linear": {"intercept": lin[0], "slope": lin[1], "r2": r2_lin},
                "quadratic": {"c0": quad[0], "c1": quad[1], "c2": quad[2], "r2": r2_quad},
                "quadratic_share_at_max": share,
            }),
        );
    }
    let load_after = load_average();
    let mach = machine();
    let json = json!({
        "scaling": {
            "scenario": base.name,
            "port_radius_m": port_radius,
            "start_radius_m": SCALING_START_RADIUS_M,
            "repeats": repeats.max(1),
            "machine": {
                "cpu": mach["cpu"], "cores": mach["cores"], "os": mach["os"],
                "load_1min_before": load_before, "load_1min_after": load_after,
            },
            "points": points.iter().map(|(c, rows, l)| json!({
                "servicers": c,
                "neighbours": c - 1,
                "m": rows,
                "step_us_median": round(l.step_us_median, 3),
                "step_us_p99": round(l.step_us_p99, 3),
                "assembly_us_median": round(l.assembly_us_median, 3),
                "solve_us_median": round(l.solve_us_median, 3),
                "iterations_median": l.iterations_median,
                "docked": l.docked,
                "mpc_failures": l.failures,
                "run_wall_ms": round(l.run_wall_ms, 3),
            })).collect::<Vec<_>>(),
            "fits": Value::Object(fits),
        }
    });
    text.push_str(&format!(
        "machine: {}, {} cores, load {} -> {}\n",
        mach["cpu"].as_str().unwrap_or("unknown"),
        mach["cores"],
        load_before.map_or("?".into(), |l| format!("{l:.2}")),
        load_after.map_or("?".into(), |l| format!("{l:.2}")),
    ));
    Ok(PaperBench { json, text })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fibonacci_points_are_unit_and_spread() {
        for count in 1..=12 {
            let p = fibonacci_sphere(count);
            assert_eq!(p.len(), count);
            assert!(p.iter().all(|v| (v.norm() - 1.0).abs() < 1e-12));
        }
        // Twelve points: no two closer than 0.8 of the unit radius.
        assert!(min_spacing(&fibonacci_sphere(12)) > 0.8);
    }

    #[test]
    fn fits_recover_polynomials() {
        let x: Vec<f64> = (0..12).map(f64::from).collect();
        let y: Vec<f64> = x.iter().map(|k| 3.0 + 2.0 * k).collect();
        let (c, r2) = poly_fit(&x, &y, 1);
        assert!((c[0] - 3.0).abs() < 1e-9 && (c[1] - 2.0).abs() < 1e-9 && r2 > 0.999_999);
        let y: Vec<f64> = x.iter().map(|k| 1.0 - k + 0.5 * k * k).collect();
        let (c, _) = poly_fit(&x, &y, 2);
        assert!((c[2] - 0.5).abs() < 1e-9, "{c:?}");
    }

    #[test]
    fn spread_scenarios_validate_with_spacing() {
        let base = Scenario::paper();
        for count in [1, 2, 7, 12] {
            let sc = spread_scenario(&base, count, 2.0, 22.0).unwrap();
            assert_eq!(sc.servicers.len(), count);
            assert!(sc.obstacles.is_empty());
            let ports: Vec<_> = sc.servicers.iter().map(|s| s.docking_port_m).collect();
            assert!(min_spacing(&ports) >= 1.5 * 1.005);
        }
        // Too small a sphere for twelve ports is refused, not silently crowded.
        assert!(spread_scenario(&base, 12, 1.0, 22.0).is_err());
    }

    #[test]
    fn rows_match_the_mpc_layout() {
        let sc = Scenario::paper();
        let agent = rvdock::agent::Agent::new(sc.agent_config(0).unwrap()).unwrap();
        assert_eq!(agent.mpc().last_qp().m(), sc.mpc_layout().rows);
    }
}

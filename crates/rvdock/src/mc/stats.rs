//! Campaign statistics: the Wilson score interval, empirical quantiles, and `mc_summary.json`.

use serde::Serialize;

use super::record::{RunRecord, RunStatus};
use crate::math::quantile;

/// The standard normal quantile `z_{0.975}` of a two-sided 95 % interval.
pub const Z95: f64 = 1.959_963_984_540_054;

/// The Wilson score interval for `k` successes in `n` trials at normal quantile `z`
/// (Wilson 1927):
///
/// ```text
///   p̂ = k/n,   centre = (p̂ + z²/2n) / (1 + z²/n),
///   half-width = z / (1 + z²/n) · sqrt(p̂(1 − p̂)/n + z²/4n²)
/// ```
///
/// Unlike the normal ("Wald") interval it stays inside `[0, 1]` and keeps its coverage near
/// `p̂ = 0` or `1`, where a robust controller's success rate lives. `n = 0` gives `[0, 1]`.
pub fn wilson_interval(k: u64, n: u64, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let n = n as f64;
    let p = k as f64 / n;
    let z2 = z * z;
    let denom = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denom;
    let half = z / denom * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    // At the ends the closed forms are exact: k = 0 gives [0, z²/(n + z²)], k = n gives
    // [n/(n + z²), 1]; keep the 0 and 1 free of rounding.
    let lo = if k == 0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if k as f64 == n {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    (lo, hi)
}

/// Empirical distribution of one quantity over the runs that have it; quantiles by nearest
/// rank ([`quantile`]), so each is the value of one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Quantiles {
    /// Runs with a value.
    pub n: usize,
    /// Smallest.
    pub min: Option<f64>,
    /// 1st percentile.
    pub p01: Option<f64>,
    /// 5th percentile.
    pub p05: Option<f64>,
    /// Median.
    pub p50: Option<f64>,
    /// 95th percentile.
    pub p95: Option<f64>,
    /// 99th percentile.
    pub p99: Option<f64>,
    /// Largest.
    pub max: Option<f64>,
    /// Mean.
    pub mean: Option<f64>,
}

impl Quantiles {
    /// The quantiles of the finite values in `values`.
    pub fn of(values: impl IntoIterator<Item = f64>) -> Self {
        let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
        v.sort_by(f64::total_cmp);
        let q = |p: f64| quantile(&v, p);
        Self {
            n: v.len(),
            min: v.first().copied(),
            p01: q(0.01),
            p05: q(0.05),
            p50: q(0.5),
            p95: q(0.95),
            p99: q(0.99),
            max: v.last().copied(),
            mean: (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64),
        }
    }
}

/// A proportion with its 95 % Wilson interval.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rate {
    /// Successes.
    pub k: u64,
    /// Trials.
    pub n: u64,
    /// `k / n` (0 when `n = 0`).
    pub rate: f64,
    /// 95 % Wilson interval.
    pub wilson95: [f64; 2],
}

impl Rate {
    /// `k` of `n`.
    pub fn new(k: u64, n: u64) -> Self {
        let (lo, hi) = wilson_interval(k, n, Z95);
        Self {
            k,
            n,
            rate: if n == 0 { 0.0 } else { k as f64 / n as f64 },
            wilson95: [lo, hi],
        }
    }
}

/// Runs with at least one violation of each kind.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct ViolationRuns {
    /// Commanded force beyond `f_max`.
    pub force: usize,
    /// Commanded torque beyond `τ_max`.
    pub torque: usize,
    /// Velocity beyond `v_max`.
    pub velocity: usize,
    /// Body rate beyond `ω_max`.
    pub angular_velocity: usize,
    /// Inside the holding radius.
    pub target: usize,
    /// Two servicers closer than `r_CAS`.
    pub servicer: usize,
    /// Inside an obstacle.
    pub obstacle: usize,
}

/// A run singled out, with why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunRef {
    /// 0-based index.
    pub run: usize,
    /// Run seed.
    pub seed: u64,
    /// What went wrong (or "clean").
    pub reason: String,
    /// Its smallest safety margin (m).
    pub min_safety_margin_m: f64,
}

/// `mc_summary.json`: a pure function of the campaign identity and `runs.csv`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct McSummary {
    /// Scenario name.
    pub scenario: String,
    /// Campaign seed.
    pub seed: u64,
    /// Runs the campaign asked for.
    pub runs_requested: usize,
    /// Runs in this result.
    pub runs: usize,
    /// Runs that could not be drawn or simulated.
    pub runs_failed_to_run: usize,
    /// Every servicer captured and docked, over all runs in this result.
    pub success: Rate,
    /// Every servicer docked (the paper's convergence criterion alone).
    pub docked: Rate,
    /// Every servicer captured (the `[capture]` envelope alone).
    pub captured: Rate,
    /// Captured and docked with no violation of any kind and no MPC failure.
    pub clean_success: Rate,
    /// Per servicer (index = id − 1): captured and docked.
    pub servicer_success: Vec<Rate>,
    /// Runs with a keep-out violation (servicer–servicer, obstacle or target).
    pub runs_with_collision: usize,
    /// Runs with any violation.
    pub runs_with_violation: usize,
    /// Runs with a violation, per kind.
    pub runs_with_violation_by_kind: ViolationRuns,
    /// Runs with at least one failed QP solve.
    pub runs_with_mpc_failure: usize,
    /// Failed QP solves in all runs.
    pub mpc_failures: u64,
    /// Docking time of the runs where every servicer docked (s).
    pub docking_time_s: Quantiles,
    /// Minimum servicer separation per run (m).
    pub min_servicer_separation_m: Quantiles,
    /// Minimum obstacle clearance per run (m).
    pub min_obstacle_clearance_m: Quantiles,
    /// Minimum target clearance per run (m).
    pub min_target_clearance_m: Quantiles,
    /// Total `Δv` per run (m/s).
    pub delta_v_mps: Quantiles,
    /// Largest LVLH velocity component per run (m/s).
    pub max_abs_velocity_mps: Quantiles,
    /// Largest body-rate component per run (rad/s).
    pub max_abs_angular_velocity_radps: Quantiles,
    /// The worst run ([`RunRecord::severity`]).
    pub worst_run: Option<RunRef>,
    /// Every run that did not dock cleanly (at most [`MAX_LISTED`]), worst first.
    pub failed_runs: Vec<RunRef>,
}

/// The most failed runs listed by name in the summary.
pub const MAX_LISTED: usize = 200;

fn run_ref(r: &RunRecord) -> RunRef {
    RunRef {
        run: r.index,
        seed: r.seed,
        reason: r.failure_reasons().unwrap_or_else(|| "clean".into()),
        min_safety_margin_m: r.min_safety_margin_m,
    }
}

fn worse(a: &RunRecord, b: &RunRecord) -> std::cmp::Ordering {
    let (ca, ma, ta) = a.severity();
    let (cb, mb, tb) = b.severity();
    ca.cmp(&cb)
        .then(ma.total_cmp(&mb))
        .then(ta.total_cmp(&tb))
        .then(b.index.cmp(&a.index))
}

/// The summary of `records` (any order) of the campaign `(scenario, seed, runs_requested)`.
pub fn summarize(
    scenario: &str,
    seed: u64,
    runs_requested: usize,
    servicers: usize,
    records: &[RunRecord],
) -> McSummary {
    let n = records.len() as u64;
    let ok: Vec<&RunRecord> = records
        .iter()
        .filter(|r| r.status == RunStatus::Ok)
        .collect();
    let count = |f: &dyn Fn(&RunRecord) -> bool| records.iter().filter(|r| f(r)).count();
    let by_kind = ViolationRuns {
        force: count(&|r| r.violations.force > 0),
        torque: count(&|r| r.violations.torque > 0),
        velocity: count(&|r| r.violations.velocity > 0),
        angular_velocity: count(&|r| r.violations.angular_velocity > 0),
        target: count(&|r| r.violations.target > 0),
        servicer: count(&|r| r.violations.servicer > 0),
        obstacle: count(&|r| r.violations.obstacle > 0),
    };
    let mut sorted: Vec<&RunRecord> = records.iter().collect();
    sorted.sort_by(|a, b| worse(b, a));
    let failed_runs = sorted
        .iter()
        .filter(|r| r.failure_reasons().is_some())
        .take(MAX_LISTED)
        .map(|r| run_ref(r))
        .collect();
    McSummary {
        scenario: scenario.to_owned(),
        seed,
        runs_requested,
        runs: records.len(),
        runs_failed_to_run: records.len() - ok.len(),
        success: Rate::new(count(&|r| r.docked_all && r.captured_all) as u64, n),
        docked: Rate::new(count(&|r| r.docked_all) as u64, n),
        captured: Rate::new(count(&|r| r.captured_all) as u64, n),
        clean_success: Rate::new(
            count(&|r| r.docked_all && r.captured_all && r.failure_reasons().is_none()) as u64,
            n,
        ),
        servicer_success: (0..servicers)
            .map(|i| {
                Rate::new(
                    count(&|r| r.servicers.get(i).is_some_and(|s| s.docked && s.captured)) as u64,
                    n,
                )
            })
            .collect(),
        runs_with_collision: count(&|r| r.collided()),
        runs_with_violation: count(&|r| r.violated()),
        runs_with_violation_by_kind: by_kind,
        runs_with_mpc_failure: count(&|r| r.mpc_failures > 0),
        mpc_failures: records.iter().map(|r| r.mpc_failures).sum(),
        docking_time_s: Quantiles::of(ok.iter().filter_map(|r| r.t_dock_s)),
        min_servicer_separation_m: Quantiles::of(
            ok.iter().filter_map(|r| r.min_servicer_separation_m),
        ),
        min_obstacle_clearance_m: Quantiles::of(
            ok.iter().filter_map(|r| r.min_obstacle_clearance_m),
        ),
        min_target_clearance_m: Quantiles::of(ok.iter().map(|r| r.min_target_clearance_m)),
        delta_v_mps: Quantiles::of(ok.iter().map(|r| r.delta_v_mps)),
        max_abs_velocity_mps: Quantiles::of(ok.iter().map(|r| r.max_abs_velocity_mps)),
        max_abs_angular_velocity_radps: Quantiles::of(
            ok.iter().map(|r| r.max_abs_angular_velocity_radps),
        ),
        worst_run: sorted.first().map(|r| run_ref(r)),
        failed_runs,
    }
}

//! Running a campaign: seeded runs in parallel, and slices of a campaign for many machines.
//!
//! Run `k` of a campaign with seed `S` is [`draw`]`(base, run_seed(S, k))` simulated with
//! [`run_perturbed`]. Nothing else enters it, so a campaign's rows are the same for any
//! number of threads and any sharding; only their wall-clock time differs. The runs go to a
//! rayon pool of the requested size, each run on one thread (a run is sequential), and come
//! back in index order.

use std::ops::Range;
use std::str::FromStr;

use rayon::prelude::*;

use super::dispersion::{draw, DispersedRun, DrawError};
use super::record::{RunRecord, RunStatus};
use super::seed::run_seed;
use crate::scenario::Scenario;
use crate::sim::{run_perturbed, RunResult, SimError};

/// The `K`-th of `M` slices of a campaign (`1 ≤ K ≤ M`): runs `⌊(K−1)N/M⌋ .. ⌊KN/M⌋`.
///
/// Batch schedulers number their tasks from 0 (a Kubernetes indexed job's
/// `JOB_COMPLETION_INDEX`) or from any base (a Slurm job array); pass `K = index + 1` for a
/// 0-based index.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// `K`, 1-based.
    pub index: usize,
    /// `M`.
    pub count: usize,
}

/// A malformed `--shard`.
#[derive(Debug, thiserror::Error)]
#[error("shard {text:?}: {reason}")]
pub struct ShardError {
    /// As given.
    pub text: String,
    /// What is wrong.
    pub reason: String,
}

impl Shard {
    /// The whole campaign (`1/1`).
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Shard `index` of `count`.
    pub fn new(index: usize, count: usize) -> Result<Self, ShardError> {
        if count == 0 || index == 0 || index > count {
            return Err(ShardError {
                text: format!("{index}/{count}"),
                reason: "K/M needs 1 ≤ K ≤ M (K is 1-based)".into(),
            });
        }
        Ok(Self { index, count })
    }

    /// The run indices of this shard in a campaign of `runs` runs.
    pub fn range(&self, runs: usize) -> Range<usize> {
        let at = |k: usize| (k as u128 * runs as u128 / self.count as u128) as usize;
        at(self.index - 1)..at(self.index)
    }
}

impl FromStr for Shard {
    type Err = ShardError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = |reason: &str| ShardError {
            text: s.to_owned(),
            reason: reason.to_owned(),
        };
        let (k, m) = s
            .split_once('/')
            .ok_or_else(|| bad("expected K/M, e.g. 3/8"))?;
        let k: usize = k
            .trim()
            .parse()
            .map_err(|_| bad("K is not a whole number"))?;
        let m: usize = m
            .trim()
            .parse()
            .map_err(|_| bad("M is not a whole number"))?;
        Self::new(k, m).map_err(|e| bad(&e.reason))
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// Why one run could not be simulated.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// No valid initial condition.
    #[error(transparent)]
    Draw(#[from] DrawError),
    /// The simulation did not start.
    #[error(transparent)]
    Sim(#[from] SimError),
}

/// Draw and simulate the run with seed `seed` (what `rvdock run --seed S --dispersed` does).
pub fn simulate_seed(base: &Scenario, seed: u64) -> Result<(DispersedRun, RunResult), RunError> {
    let d = draw(base, seed)?;
    let run = run_perturbed(&d.scenario, &d.perturbations)?;
    Ok((d, run))
}

/// Run `index` of the campaign over `base` with seed `campaign_seed`, as a `runs.csv` row.
pub fn run_one(base: &Scenario, campaign_seed: u64, index: usize) -> RunRecord {
    let seed = run_seed(campaign_seed, index as u64);
    let (ns, no) = (base.servicers.len(), base.obstacles.len());
    match simulate_seed(base, seed) {
        Ok((d, run)) => RunRecord::from_run(
            index,
            seed,
            d.record.redraws,
            base.controller.servicer_safety_distance_m,
            &run,
        ),
        Err(RunError::Draw(e)) => {
            let mut r =
                RunRecord::failed(index, seed, RunStatus::DrawFailed, ns, no, e.to_string());
            r.redraws = e.attempts;
            r
        }
        Err(e @ RunError::Sim(_)) => {
            RunRecord::failed(index, seed, RunStatus::SimFailed, ns, no, e.to_string())
        }
    }
}

/// Runs `indices` of the campaign over `base` with seed `campaign_seed` on `jobs` threads
/// (0: one per core), calling `on_done` after each (from the worker threads). The rows come
/// back in index order.
pub fn run_campaign(
    base: &Scenario,
    campaign_seed: u64,
    indices: Range<usize>,
    jobs: usize,
    on_done: &(dyn Fn(&RunRecord) + Sync),
) -> Result<Vec<RunRecord>, rayon::ThreadPoolBuildError> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(jobs).build()?;
    Ok(pool.install(|| {
        indices
            .into_par_iter()
            .map(|k| {
                let r = run_one(base, campaign_seed, k);
                on_done(&r);
                r
            })
            .collect()
    }))
}

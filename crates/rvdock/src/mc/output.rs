//! A campaign on disk, and merging shards.
//!
//! A campaign directory holds
//!
//! | file | content |
//! |---|---|
//! | `runs.csv` | one row per run, ascending run index ([`super::record`]) |
//! | `mc_summary.json` | [`McSummary`], computed from `runs.csv` and the campaign identity only |
//! | `campaign.json` | [`CampaignMeta`]: identity (scenario, seed, runs, shard) and timing |
//! | `scenario.toml` | the base scenario, `[dispersion]` included |
//!
//! [`merge`] reads shard directories of one campaign (same scenario text, seed and run count),
//! refuses duplicates and, unless asked to accept a partial result, missing runs, and returns
//! the rows in index order: written back, they are byte-identical to an unsharded campaign's.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::record::RunRecord;
use super::stats::{summarize, McSummary};
use crate::scenario::Scenario;
use crate::sim::write_atomic;

/// Every file a campaign directory holds: what [`write_campaign`] writes, and the page of the
/// command-line tool (`mc_report.html`); its figures go to the `figures/` subdirectory.
pub const CAMPAIGN_FILES: &[&str] = &[
    "runs.csv",
    "mc_summary.json",
    "campaign.json",
    "scenario.toml",
    "mc_report.html",
];

/// Make `dir` ready for a campaign, as [`crate::sim::prepare_output_dir`] does for a run: a
/// non-empty directory is refused unless `force`, and then only the files of an earlier
/// campaign ([`CAMPAIGN_FILES`], `figures/`) are removed. Returns the entries left in place.
pub fn prepare_campaign_dir(
    dir: &Path,
    force: bool,
) -> Result<Vec<PathBuf>, crate::sim::OutputDirError> {
    crate::sim::prepare_output_dir_for(dir, force, CAMPAIGN_FILES, crate::sim::RUN_DIRS)
}

/// `campaign.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CampaignMeta {
    /// rvdock version that ran it.
    pub rvdock_version: String,
    /// Scenario name.
    pub scenario: String,
    /// Campaign seed `S`.
    pub seed: u64,
    /// Runs in the whole campaign `N`.
    pub runs_requested: usize,
    /// `[K, M]` of the shard, `None` for the whole campaign or a merge.
    pub shard: Option<[usize; 2]>,
    /// Run indices present (ascending, as ranges `[start, end)`).
    pub run_ranges: Vec<[usize; 2]>,
    /// Servicers in the scenario.
    pub servicers: usize,
    /// Obstacles in the scenario.
    pub obstacles: usize,
    /// Worker threads used (summed over merged shards).
    pub jobs: usize,
    /// Wall-clock time (s) (summed over merged shards).
    pub wall_s: f64,
}

/// Why a campaign directory could not be written, read or merged.
#[derive(Debug, thiserror::Error)]
pub enum CampaignIoError {
    /// A file could not be written.
    #[error(transparent)]
    Write(#[from] crate::sim::OutputError),
    /// A file could not be read.
    #[error("{path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A file's content is not what a campaign writes.
    #[error("{path}: {reason}")]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// `runs.csv` cannot be read.
    #[error(transparent)]
    Runs(#[from] crate::runfile::RunFileError),
    /// The directories do not form one campaign.
    #[error("cannot merge: {0}")]
    Merge(String),
}

/// Index ranges covering `indices` (ascending).
pub fn ranges(indices: impl IntoIterator<Item = usize>) -> Vec<[usize; 2]> {
    let mut out: Vec<[usize; 2]> = Vec::new();
    for k in indices {
        match out.last_mut() {
            Some(r) if r[1] == k => r[1] = k + 1,
            _ => out.push([k, k + 1]),
        }
    }
    out
}

/// `runs.csv` as text.
pub fn runs_csv(servicers: usize, obstacles: usize, records: &[RunRecord]) -> String {
    crate::runfile::runs_csv(servicers, obstacles, records)
}

/// Write a campaign (its rows in any order) to `dir`; returns its summary.
pub fn write_campaign(
    dir: &Path,
    scenario_toml: &str,
    meta: &CampaignMeta,
    records: &[RunRecord],
) -> Result<McSummary, CampaignIoError> {
    std::fs::create_dir_all(dir).map_err(|source| crate::sim::OutputError {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut sorted = records.to_vec();
    sorted.sort_by_key(|r| r.index);
    let summary = summarize(
        &meta.scenario,
        meta.seed,
        meta.runs_requested,
        meta.servicers,
        &sorted,
    );
    write_atomic(
        &dir.join("runs.csv"),
        runs_csv(meta.servicers, meta.obstacles, &sorted).as_bytes(),
    )?;
    let json = serde_json::to_string_pretty(&summary).expect("the summary serializes");
    write_atomic(&dir.join("mc_summary.json"), json.as_bytes())?;
    let json = serde_json::to_string_pretty(meta).expect("the metadata serializes");
    write_atomic(&dir.join("campaign.json"), json.as_bytes())?;
    write_atomic(&dir.join("scenario.toml"), scenario_toml.as_bytes())?;
    Ok(summary)
}

/// The identity and a base scenario of a campaign about to run.
pub fn campaign_meta(
    sc: &Scenario,
    seed: u64,
    runs_requested: usize,
    shard: Option<[usize; 2]>,
    indices: std::ops::Range<usize>,
) -> CampaignMeta {
    CampaignMeta {
        rvdock_version: env!("CARGO_PKG_VERSION").to_owned(),
        scenario: sc.name.clone(),
        seed,
        runs_requested,
        shard,
        run_ranges: ranges(indices),
        servicers: sc.servicers.len(),
        obstacles: sc.obstacles.len(),
        jobs: 0,
        wall_s: 0.0,
    }
}

fn read(path: &Path) -> Result<String, CampaignIoError> {
    std::fs::read_to_string(path).map_err(|source| CampaignIoError::Read {
        path: path.to_path_buf(),
        source,
    })
}

/// A campaign directory as read back.
#[derive(Debug, Clone)]
pub struct CampaignDir {
    /// `campaign.json`.
    pub meta: CampaignMeta,
    /// `scenario.toml`, verbatim.
    pub scenario_toml: String,
    /// `runs.csv`'s header.
    pub header: String,
    /// `runs.csv`'s rows.
    pub records: Vec<RunRecord>,
}

/// Read `dir`'s `campaign.json`, `scenario.toml` and `runs.csv`.
pub fn read_campaign(dir: &Path) -> Result<CampaignDir, CampaignIoError> {
    let mp = dir.join("campaign.json");
    let meta: CampaignMeta =
        serde_json::from_str(&read(&mp)?).map_err(|e| CampaignIoError::Format {
            path: mp.clone(),
            reason: e.to_string(),
        })?;
    let scenario_toml = read(&dir.join("scenario.toml"))?;
    let (header, records) = crate::runfile::read_runs_csv(&dir.join("runs.csv"))?;
    Ok(CampaignDir {
        meta,
        scenario_toml,
        header,
        records,
    })
}

/// Merge shard directories of one campaign. With `allow_partial` false, every run
/// `0..N` must be present.
pub fn merge(dirs: &[PathBuf], allow_partial: bool) -> Result<CampaignDir, CampaignIoError> {
    let Some(first) = dirs.first() else {
        return Err(CampaignIoError::Merge("no directory given".into()));
    };
    let base = read_campaign(first)?;
    let mut records = base.records.clone();
    let mut jobs = base.meta.jobs;
    let mut wall = base.meta.wall_s;
    for d in &dirs[1..] {
        let c = read_campaign(d)?;
        let m = &c.meta;
        let b = &base.meta;
        let differs = |what: &str| {
            CampaignIoError::Merge(format!(
                "{} and {} are not shards of one campaign: their {what} differ",
                first.display(),
                d.display()
            ))
        };
        if m.seed != b.seed {
            return Err(differs("seeds"));
        }
        if m.runs_requested != b.runs_requested {
            return Err(differs("run counts"));
        }
        if c.scenario_toml != base.scenario_toml {
            return Err(differs("scenario.toml files"));
        }
        if c.header != base.header {
            return Err(differs("runs.csv headers"));
        }
        jobs += m.jobs;
        wall += m.wall_s;
        records.extend(c.records);
    }
    records.sort_by_key(|r| r.index);
    for w in records.windows(2) {
        if w[0].index == w[1].index {
            return Err(CampaignIoError::Merge(format!(
                "run {} appears twice (overlapping shards?)",
                w[0].index
            )));
        }
    }
    let n = base.meta.runs_requested;
    if let Some(r) = records.iter().find(|r| r.index >= n) {
        return Err(CampaignIoError::Merge(format!(
            "run {} is beyond the campaign's {n} runs",
            r.index
        )));
    }
    if !allow_partial && records.len() != n {
        let have = ranges(records.iter().map(|r| r.index));
        return Err(CampaignIoError::Merge(format!(
            "{} of the campaign's {n} runs are missing (present: {have:?}); pass every shard, or accept a partial result",
            n - records.len()
        )));
    }
    let meta = CampaignMeta {
        shard: None,
        run_ranges: ranges(records.iter().map(|r| r.index)),
        jobs,
        wall_s: wall,
        ..base.meta
    };
    Ok(CampaignDir {
        meta,
        scenario_toml: base.scenario_toml,
        header: base.header,
        records,
    })
}

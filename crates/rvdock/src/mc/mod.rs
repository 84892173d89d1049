//! Monte Carlo robustness campaigns (docs/monte-carlo.md): dispersions, seeded parallel runs,
//! statistics.
//!
//! The paper closes by naming its missing validation: Monte Carlo simulations over initial
//! conditions and disturbances, and uncertainty in the servicers' inertia. A campaign is a base
//! [`Scenario`](crate::scenario::Scenario) with a `[dispersion]` section
//! ([`crate::scenario::dispersion`]), a campaign seed `S` and a run count `N`:
//!
//! 1. run `k` gets the seed `s_k = run_seed(S, k)` ([`seed`]), a function of `(S, k)` only;
//! 2. [`draw`]`(base, s_k)` gives its dispersed scenario and the plant perturbations the
//!    controller does not know (true mass and inertia, actuator errors, navigation noise);
//! 3. [`crate::sim::run_perturbed`] simulates it; [`RunRecord`] keeps one `runs.csv` row;
//! 4. [`run_campaign`] does this for a range of `k` on a rayon pool, [`Shard`] picks the
//!    range of one machine, [`merge`] joins shards;
//! 5. [`summarize`] gives `mc_summary.json`: success rate with its Wilson interval
//!    ([`wilson_interval`]), collision and violation counts, quantiles, the worst run.
//!
//! Everything a row holds is a function of `(base scenario, S, k)`: a campaign gives the same
//! `runs.csv`, byte for byte, for any number of threads and any sharding, on any machine that
//! runs the same build (the floating-point transcendental functions come from the platform's
//! math library, so different platforms may differ in the last bits).

pub mod dispersion;
pub mod output;
pub mod record;
pub mod runner;
pub mod seed;
pub mod stats;

pub use dispersion::{draw, DispersedRun, DrawError, DrawRecord, ServicerDraw};
pub use output::{
    campaign_meta, merge, prepare_campaign_dir, read_campaign, runs_csv, write_campaign,
    CampaignDir, CampaignIoError, CampaignMeta, CAMPAIGN_FILES,
};
pub use record::{RunRecord, RunStatus, ServicerRecord};
pub use runner::{run_campaign, run_one, simulate_seed, RunError, Shard, ShardError};
pub use seed::run_seed;
pub use stats::{summarize, wilson_interval, McSummary, Quantiles, Rate, Z95};

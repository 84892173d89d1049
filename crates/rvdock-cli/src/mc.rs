//! `rvdock mc`: Monte Carlo campaigns, their shards and merges, and re-running one run.
//!
//! ```text
//! rvdock mc [SCENARIO] --runs N --seed S [--jobs J] [--shard K/M] [--out DIR] [--no-figures]
//! rvdock mc merge DIR... --out DIR [--allow-partial] [--no-figures]
//! rvdock run --seed SEED --dispersed SCENARIO        (in main.rs: one run, full outputs)
//! ```
//!
//! The library ([`rvdock::mc`]) does the work; this module parses, shows progress (an
//! indicatif bar on stderr, hidden when stderr is not a terminal), has the figures drawn
//! ([`rvdock_plot::render_campaign`]) and prints the result.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rvdock::mc::{self, McSummary, RunRecord, Shard};
use rvdock::scenario::Scenario;
use rvdock::sim::RunResult;

/// `rvdock mc`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct McArgs {
    #[command(subcommand)]
    cmd: Option<McCmd>,
    /// Scenario file with a [dispersion] section; the embedded paper scenario (no dispersion:
    /// every run is the nominal one) if omitted.
    scenario: Option<PathBuf>,
    /// Runs in the campaign (all shards together).
    #[arg(long, default_value_t = 100)]
    runs: usize,
    /// Campaign seed; run k's seed is a hash of (seed, k) only.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Worker threads (0: one per core).
    #[arg(long, default_value_t = 0)]
    jobs: usize,
    /// Run only the K-th of M slices of the campaign (1 ≤ K ≤ M), e.g. from a job array.
    #[arg(long, value_name = "K/M")]
    shard: Option<Shard>,
    /// Output directory (default: out/<scenario name>-mc, with -shard-K-of-M for a shard).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Skip the figures.
    #[arg(long)]
    no_figures: bool,
}

#[derive(Debug, Subcommand)]
enum McCmd {
    /// Combine the shard directories of one campaign into one result.
    Merge {
        /// Shard directories (each written by `rvdock mc --shard K/M`).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// Accept a campaign with missing runs (otherwise an error).
        #[arg(long)]
        allow_partial: bool,
        /// Skip the figures.
        #[arg(long)]
        no_figures: bool,
    },
}

/// Run `rvdock mc`.
pub fn cmd_mc(args: McArgs) -> Result<(), String> {
    match args.cmd {
        Some(McCmd::Merge {
            dirs,
            out,
            allow_partial,
            no_figures,
        }) => cmd_merge(&dirs, &out, allow_partial, !no_figures),
        None => cmd_campaign(&args),
    }
}

fn cmd_campaign(a: &McArgs) -> Result<(), String> {
    let sc = match &a.scenario {
        Some(p) => Scenario::from_file(p).map_err(|e| e.to_string())?,
        None => Scenario::paper(),
    };
    if a.runs == 0 {
        return Err("--runs must be at least 1".into());
    }
    let shard = a.shard.unwrap_or(Shard::WHOLE);
    let range = shard.range(a.runs);
    let dir = a.out.clone().unwrap_or_else(|| {
        let mut name = format!("{}-mc", sc.name);
        if a.shard.is_some() {
            name.push_str(&format!("-shard-{}-of-{}", shard.index, shard.count));
        }
        PathBuf::from("out").join(name)
    });
    let jobs = if a.jobs == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        a.jobs
    };
    if sc.dispersion().is_zero() {
        eprintln!(
            "note: {} has no [dispersion]: every run is the nominal run",
            sc.source.display()
        );
    }
    eprintln!(
        "campaign {}: seed {}, runs {}..{} of {}{}, {jobs} threads -> {}",
        sc.name,
        a.seed,
        range.start,
        range.end,
        a.runs,
        a.shard.map_or(String::new(), |s| format!(" (shard {s})")),
        dir.display()
    );

    let bar = ProgressBar::with_draw_target(
        Some(range.len() as u64),
        ProgressDrawTarget::stderr_with_hz(4),
    );
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:40.cyan/blue} {pos}/{len} runs  {elapsed_precise} eta {eta}  {msg}",
        )
        .expect("a valid template")
        .progress_chars("=> "),
    );
    let docked = AtomicU64::new(0);
    let done = AtomicU64::new(0);
    let t0 = Instant::now();
    let on_done = |r: &RunRecord| {
        let d =
            docked.fetch_add(u64::from(r.docked_all), Ordering::Relaxed) + u64::from(r.docked_all);
        let n = done.fetch_add(1, Ordering::Relaxed) + 1;
        bar.set_message(format!("docked {d}/{n}"));
        bar.inc(1);
    };
    let records = mc::run_campaign(&sc, a.seed, range.clone(), jobs, &on_done)
        .map_err(|e| format!("cannot start {jobs} worker threads: {e}"))?;
    bar.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();

    let mut meta = mc::campaign_meta(
        &sc,
        a.seed,
        a.runs,
        a.shard.map(|s| [s.index, s.count]),
        range,
    );
    meta.jobs = jobs;
    meta.wall_s = wall;
    let summary =
        mc::write_campaign(&dir, &sc.to_toml(), &meta, &records).map_err(|e| e.to_string())?;
    if !a.no_figures {
        figures(&dir, &sc, &records)?;
    }
    report(&summary, &dir);
    println!(
        "  wall {wall:.1} s on {jobs} threads ({:.3} s per run)",
        wall / records.len().max(1) as f64
    );
    Ok(())
}

fn cmd_merge(dirs: &[PathBuf], out: &Path, allow_partial: bool, figs: bool) -> Result<(), String> {
    let c = mc::merge(dirs, allow_partial).map_err(|e| e.to_string())?;
    let summary = mc::write_campaign(out, &c.scenario_toml, &c.meta, &c.records)
        .map_err(|e| e.to_string())?;
    if figs {
        let sc = Scenario::from_toml_str(&c.scenario_toml, &out.join("scenario.toml"))
            .map_err(|e| e.to_string())?;
        figures(out, &sc, &c.records)?;
    }
    eprintln!("merged {} directories", dirs.len());
    report(&summary, out);
    Ok(())
}

fn figures(dir: &Path, sc: &Scenario, records: &[RunRecord]) -> Result<(), String> {
    let ctx = rvdock_plot::CampaignContext::from_scenario(sc);
    rvdock_plot::render_campaign(dir, &ctx, records)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

fn report(s: &McSummary, dir: &Path) {
    let pct = |x: f64| 100.0 * x;
    println!(
        "campaign {} (seed {}): {} runs, docked {} = {:.1} % (95 % Wilson {:.1}–{:.1} %), clean {:.1} %",
        s.scenario,
        s.seed,
        s.runs,
        s.success.k,
        pct(s.success.rate),
        pct(s.success.wilson95[0]),
        pct(s.success.wilson95[1]),
        pct(s.clean_success.rate)
    );
    let v = &s.runs_with_violation_by_kind;
    println!(
        "  runs with a collision {}, with any violation {} (force {}, torque {}, velocity {}, angular velocity {}, target {}, servicer {}, obstacle {}), with an MPC failure {}",
        s.runs_with_collision,
        s.runs_with_violation,
        v.force,
        v.torque,
        v.velocity,
        v.angular_velocity,
        v.target,
        v.servicer,
        v.obstacle,
        s.runs_with_mpc_failure
    );
    let q = |name: &str, x: &mc::Quantiles, unit: &str| {
        let f = |v: Option<f64>| v.map_or("-".into(), |v| format!("{v:.4}"));
        println!(
            "  {name}: min {} p50 {} p95 {} p99 {} max {} {unit} (n = {})",
            f(x.min),
            f(x.p50),
            f(x.p95),
            f(x.p99),
            f(x.max),
            x.n
        );
    };
    q("docking time", &s.docking_time_s, "s");
    q("min separation", &s.min_servicer_separation_m, "m");
    q("min obstacle clearance", &s.min_obstacle_clearance_m, "m");
    q("delta-v", &s.delta_v_mps, "m/s");
    if let Some(w) = &s.worst_run {
        println!(
            "  worst run {} (seed {}): {}; re-run: rvdock run --seed {} --dispersed SCENARIO",
            w.run, w.seed, w.reason, w.seed
        );
    }
    println!("wrote {}", dir.display());
}

/// The default output directory of `rvdock run` (`seed`: a dispersed run).
pub fn default_run_dir(sc: &Scenario, seed: Option<u64>) -> PathBuf {
    match seed {
        Some(s) => PathBuf::from("out").join(format!("{}-seed-{s}", sc.name)),
        None => PathBuf::from("out").join(&sc.name),
    }
}

/// `rvdock run --seed SEED --dispersed`: draw the run with seed `seed` from `sc`'s
/// `[dispersion]`, write `dir/dispersion.json` (every draw) and return the dispersed scenario
/// and the run.
pub fn run_dispersed(
    sc: &Scenario,
    seed: u64,
    dir: &Path,
) -> Result<(Scenario, RunResult), String> {
    let (d, run) = mc::simulate_seed(sc, seed).map_err(|e| e.to_string())?;
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let path = dir.join("dispersion.json");
    let json = serde_json::to_string_pretty(&d.record).expect("the draw record serializes");
    std::fs::write(&path, json).map_err(|e| format!("{}: {e}", path.display()))?;
    println!(
        "dispersed run, seed {seed}: {} initial redraws; draws in {}",
        d.record.redraws,
        path.display()
    );
    Ok((d.scenario, run))
}

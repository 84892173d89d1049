//! `rvdock mc`: Monte Carlo campaigns, their shards and merges, and re-running one run.
//!
//! ```text
//! rvdock mc [SCENARIO] --runs N --seed S [--jobs J] [--shard K/M] [--out DIR] [--force] [--json] [--no-figures]
//! rvdock mc merge DIR... --out DIR [--force] [--json] [--allow-partial] [--no-figures]
//! rvdock run --seed SEED --dispersed SCENARIO        (in main.rs: one run, full outputs)
//! ```
//!
//! The library ([`rvdock::mc`]) does the work; this module parses, shows progress (an
//! indicatif bar on a terminal; on a pipe or in a log, one line every
//! [`PROGRESS_EVERY_S`] s, or `RVDOCK_PROGRESS_S`), has the figures drawn
//! ([`rvdock_plot::render_campaign`]) and prints the result.

use std::io::IsTerminal as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rvdock::mc::{self, McSummary, RunRecord, Shard};
use rvdock::scenario::Scenario;
use rvdock::sim::RunResult;

use crate::console::{self, count, duration, fixed, mm, Align, Table};

/// Seconds between two progress lines when stderr is not a terminal; the environment
/// variable `RVDOCK_PROGRESS_S` overrides it (`0`: a line per finished run).
pub const PROGRESS_EVERY_S: f64 = 5.0;

/// The progress-line interval: `RVDOCK_PROGRESS_S` when it is a number ≥ 0, else
/// [`PROGRESS_EVERY_S`].
fn progress_every_s() -> f64 {
    std::env::var("RVDOCK_PROGRESS_S")
        .ok()
        .and_then(|v| v.trim().parse::<f64>().ok())
        .filter(|v| v.is_finite() && *v >= 0.0)
        .unwrap_or(PROGRESS_EVERY_S)
}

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
    /// Output directory (default: out/campaigns/<scenario name>, with -shard-K-of-M for a
    /// shard).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Replace an earlier campaign in a non-empty output directory (only rvdock's own files
    /// are removed; a directory that holds no rvdock output is still refused).
    #[arg(long)]
    force: bool,
    /// Print the summary (the content of mc_summary.json) as JSON instead of the table.
    #[arg(long)]
    json: bool,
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
        /// Replace an earlier result in a non-empty output directory.
        #[arg(long)]
        force: bool,
        /// Print the summary (the content of mc_summary.json) as JSON instead of the table.
        #[arg(long)]
        json: bool,
        /// Accept a campaign with missing runs (otherwise an error).
        #[arg(long)]
        allow_partial: bool,
        /// Skip the figures.
        #[arg(long)]
        no_figures: bool,
    },
}

impl McArgs {
    /// Whether `--json` was given (to the campaign or to `merge`).
    pub fn json(&self) -> bool {
        match &self.cmd {
            Some(McCmd::Merge { json, .. }) => *json,
            None => self.json,
        }
    }
}

/// Run `rvdock mc`.
pub fn cmd_mc(args: McArgs) -> Result<(), String> {
    match &args.cmd {
        Some(McCmd::Merge {
            dirs,
            out,
            force,
            json,
            allow_partial,
            no_figures,
        }) => cmd_merge(dirs, out, *force, *json, *allow_partial, !no_figures),
        None => cmd_campaign(&args),
    }
}

/// The default campaign directory: `out/campaigns/<name>`, `-shard-K-of-M` for a shard.
pub fn default_campaign_dir(sc: &Scenario, shard: Option<Shard>) -> PathBuf {
    let mut name = sc.name.clone();
    if let Some(s) = shard {
        name.push_str(&format!("-shard-{}-of-{}", s.index, s.count));
    }
    PathBuf::from("out").join("campaigns").join(name)
}

/// Prepare `dir` for a campaign, warning of files left in it.
fn prepare(dir: &Path, force: bool) -> Result<(), String> {
    let kept = mc::prepare_campaign_dir(dir, force).map_err(|e| e.to_string())?;
    for p in &kept {
        eprintln!(
            "warning: {} is not an rvdock output and was left in the output directory",
            p.display()
        );
    }
    Ok(())
}

/// Where progress goes: a bar on a terminal, a line every [`PROGRESS_EVERY_S`] s elsewhere,
/// nothing with `--quiet`.
struct Progress {
    bar: Option<ProgressBar>,
    lines: bool,
    every_s: f64,
    total: u64,
    t0: Instant,
    next_line_s: Mutex<f64>,
    docked: AtomicU64,
    done: AtomicU64,
}

impl Progress {
    fn new(total: u64) -> Self {
        let show = console::notes();
        let terminal = std::io::stderr().is_terminal();
        let bar = (show && terminal).then(|| {
            let bar =
                ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr_with_hz(4));
            bar.set_style(
                ProgressStyle::with_template(
                    "{bar:40.cyan/blue} {pos}/{len} runs  {elapsed_precise} eta {eta}  {msg}",
                )
                .expect("a valid template")
                .progress_chars("=> "),
            );
            bar
        });
        let every_s = progress_every_s();
        Self {
            bar,
            lines: show && !terminal,
            every_s,
            total,
            t0: Instant::now(),
            next_line_s: Mutex::new(every_s),
            docked: AtomicU64::new(0),
            done: AtomicU64::new(0),
        }
    }

    fn run_done(&self, r: &RunRecord) {
        let d = self
            .docked
            .fetch_add(u64::from(r.docked_all), Ordering::Relaxed)
            + u64::from(r.docked_all);
        let n = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        if let Some(bar) = &self.bar {
            bar.set_message(format!("docked {d}/{n}"));
            bar.inc(1);
        }
        if self.lines && n < self.total {
            let t = self.t0.elapsed().as_secs_f64();
            let Ok(mut next) = self.next_line_s.lock() else {
                return;
            };
            if t >= *next {
                *next = t + self.every_s;
                let left = t / n as f64 * (self.total - n) as f64;
                note!(
                    "  {n}/{} runs, {d} docked, {} elapsed, about {} left",
                    self.total,
                    duration(t),
                    duration(left)
                );
            }
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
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
    let dir = a
        .out
        .clone()
        .unwrap_or_else(|| default_campaign_dir(&sc, a.shard));
    let jobs = if a.jobs == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        a.jobs
    };
    // Checked before the campaign, so that its runs are not lost to a refused directory.
    prepare(&dir, a.force)?;
    if sc.dispersion().is_zero() {
        note!(
            "note: {} has no [dispersion]: every run is the nominal run",
            sc.source.display()
        );
    }
    note!(
        "campaign {}: seed {}, runs {}..{} of {}{}, {} -> {}",
        sc.name,
        a.seed,
        range.start,
        range.end,
        a.runs,
        a.shard.map_or(String::new(), |s| format!(" (shard {s})")),
        count(jobs as u64, "thread", "threads"),
        dir.display()
    );

    let progress = Progress::new(range.len() as u64);
    let on_done = |r: &RunRecord| progress.run_done(r);
    let records = mc::run_campaign(&sc, a.seed, range.clone(), jobs, &on_done)
        .map_err(|e| format!("cannot start {jobs} worker threads: {e}"))?;
    progress.finish();
    let wall = progress.t0.elapsed().as_secs_f64();

    let mut meta = mc::campaign_meta(
        &sc,
        a.seed,
        a.runs,
        a.shard.map(|s| [s.index, s.count]),
        range,
    );
    meta.jobs = jobs;
    meta.wall_s = wall;
    let summary = mc::write_campaign(&dir, &sc.to_toml(), &meta, &records)
        .map_err(|e| format!("cannot write the campaign: {e}"))?;
    if !a.no_figures {
        figures(&dir, &sc, &records)?;
    }
    if a.json {
        crate::pages::campaign_page(&dir);
        return console::print_json(&summary);
    }
    let rerun = a
        .scenario
        .as_ref()
        .map_or(String::new(), |p| format!(" {}", shell_word(p)));
    say!(
        "{}",
        report(&summary, &rerun, &dir, !a.no_figures).trim_end()
    );
    say!(
        "  wall {} on {} ({} per run)",
        duration(wall),
        count(jobs as u64, "thread", "threads"),
        duration(wall / records.len().max(1) as f64)
    );
    crate::pages::campaign_page(&dir);
    Ok(())
}

fn cmd_merge(
    dirs: &[PathBuf],
    out: &Path,
    force: bool,
    json: bool,
    allow_partial: bool,
    figs: bool,
) -> Result<(), String> {
    let c = mc::merge(dirs, allow_partial).map_err(|e| match e {
        mc::CampaignIoError::Read { .. } => format!("cannot read a shard: {e}"),
        _ => e.to_string(),
    })?;
    // After the shards are read: --out may be one of them.
    prepare(out, force)?;
    let summary = mc::write_campaign(out, &c.scenario_toml, &c.meta, &c.records)
        .map_err(|e| format!("cannot write the merged campaign: {e}"))?;
    if figs {
        let sc = Scenario::from_toml_str(&c.scenario_toml, &out.join("scenario.toml"))
            .map_err(|e| e.to_string())?;
        figures(out, &sc, &c.records)?;
    }
    note!(
        "merged {}",
        count(dirs.len() as u64, "directory", "directories")
    );
    if json {
        crate::pages::campaign_page(out);
        return console::print_json(&summary);
    }
    let scenario = format!(" {}", shell_word(&out.join("scenario.toml")));
    say!("{}", report(&summary, &scenario, out, figs).trim_end());
    crate::pages::campaign_page(out);
    Ok(())
}

fn figures(dir: &Path, sc: &Scenario, records: &[RunRecord]) -> Result<(), String> {
    let ctx = rvdock_plot::CampaignContext::from_scenario(sc);
    rvdock_plot::render_campaign(dir, &ctx, records)
        .map(|_| ())
        .map_err(|e| e.to_string())
}

/// `p` as one shell word (quoted when it holds anything but `A-Za-z0-9/._-+`).
fn shell_word(p: &Path) -> String {
    let s = p.display().to_string();
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-+".contains(c))
    {
        s
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// One row of the per-run table: name, unit, the quantiles and how a value prints.
type QuantileRow<'a> = (
    &'a str,
    &'a str,
    &'a mc::Quantiles,
    &'a dyn Fn(f64) -> String,
);

/// A rate as `k of n = x.x %`.
fn rate(r: &mc::Rate) -> String {
    format!("{} of {} = {:.1} %", r.k, r.n, 100.0 * r.rate)
}

/// The console report of a campaign written to `dir`; `scenario` is the re-run command's
/// scenario argument (with its leading space, or empty for the embedded paper scenario).
pub fn report(s: &McSummary, scenario: &str, dir: &Path, figures: bool) -> String {
    let mut out = format!(
        "{}, campaign seed {}: {}{}\n\n",
        s.scenario,
        s.seed,
        count(s.runs as u64, "run", "runs"),
        if s.runs < s.runs_requested {
            format!(" of {} requested", s.runs_requested)
        } else {
            String::new()
        }
    );
    let mut facts = Table::new()
        .column("", "", Align::Left)
        .column("", "", Align::Left)
        .headless();
    facts.row(vec![
        "captured and docked".into(),
        format!(
            "{} (every servicer; 95 % Wilson interval {:.2}–{:.2} %)",
            rate(&s.success),
            100.0 * s.success.wilson95[0],
            100.0 * s.success.wilson95[1]
        ),
    ]);
    facts.row(vec![
        "docked, captured".into(),
        format!(
            "{}, {} (each criterion alone: the paper's convergence, the capture envelope)",
            rate(&s.docked),
            rate(&s.captured)
        ),
    ]);
    facts.row(vec![
        "cleanly".into(),
        format!(
            "{} (captured and docked with no limit or keep-out violation and no MPC failure)",
            rate(&s.clean_success)
        ),
    ]);
    let per: Vec<String> = s
        .servicer_success
        .iter()
        .enumerate()
        .map(|(i, r)| format!("{}: {:.1} %", i + 1, 100.0 * r.rate))
        .collect();
    facts.row(vec!["per servicer".into(), per.join(", ")]);
    let v = &s.runs_with_violation_by_kind;
    let kinds = |list: &[(&str, usize)]| -> String {
        let parts: Vec<String> = list
            .iter()
            .filter(|(_, n)| *n > 0)
            .map(|(k, n)| format!("{k} {n}"))
            .collect();
        if parts.is_empty() {
            String::new()
        } else {
            format!(" ({})", parts.join(", "))
        }
    };
    facts.row(vec![
        "runs with a collision".into(),
        format!(
            "{}{}",
            s.runs_with_collision,
            kinds(&[
                ("servicer keep-out", v.servicer),
                ("obstacle", v.obstacle),
                ("target keep-out", v.target)
            ])
        ),
    ]);
    facts.row(vec![
        "runs with a violation".into(),
        format!(
            "{}{}",
            s.runs_with_violation,
            kinds(&[
                ("force", v.force),
                ("torque", v.torque),
                ("velocity", v.velocity),
                ("angular velocity", v.angular_velocity),
                ("target keep-out", v.target),
                ("servicer keep-out", v.servicer),
                ("obstacle", v.obstacle),
            ])
        ),
    ]);
    facts.row(vec![
        "runs with an MPC failure".into(),
        format!(
            "{} ({} in all)",
            s.runs_with_mpc_failure,
            count(s.mpc_failures, "failed solve", "failed solves")
        ),
    ]);
    if s.runs_failed_to_run > 0 {
        facts.row(vec![
            "runs that could not run".into(),
            s.runs_failed_to_run.to_string(),
        ]);
    }
    out.push_str(&facts.render("  "));
    out.push('\n');

    let mut t = Table::new()
        .column("per run", "", Align::Left)
        .column("unit", "", Align::Left)
        .column("n", "", Align::Right);
    for q in ["min", "p1", "p5", "p50", "p95", "p99", "max"] {
        t = t.column(q, "", Align::Right);
    }
    let mut empty = Vec::new();
    let rows: [QuantileRow; 5] = [
        ("docking time", "s", &s.docking_time_s, &|x| fixed(x, 1)),
        (
            "min servicer separation",
            "m",
            &s.min_servicer_separation_m,
            &|x| fixed(x, 3),
        ),
        (
            "min obstacle clearance",
            "mm",
            &s.min_obstacle_clearance_m,
            &mm,
        ),
        ("min target clearance", "mm", &s.min_target_clearance_m, &mm),
        ("Δv, all servicers", "m/s", &s.delta_v_mps, &|x| {
            fixed(x, 2)
        }),
    ];
    for (name, unit, q, f) in rows {
        if q.n == 0 {
            empty.push(name);
            continue;
        }
        let mut row = vec![name.to_owned(), unit.to_owned(), q.n.to_string()];
        for v in [q.min, q.p01, q.p05, q.p50, q.p95, q.p99, q.max] {
            row.push(v.map_or(console::NONE.to_owned(), f));
        }
        t.row(row);
    }
    out.push_str(&t.render("  "));
    for name in &empty {
        let why = if *name == "docking time" {
            "no run in which every servicer docked"
        } else {
            "no run has this figure"
        };
        out.push_str(&format!("  {name}: {why}\n"));
    }
    out.push_str(if empty.contains(&"docking time") {
        "  (clearances: negative = inside)\n"
    } else {
        "  (docking time: of the runs in which every servicer docked; clearances: negative = inside)\n"
    });
    if let Some(w) = &s.worst_run {
        out.push_str(&format!(
            "\n  worst run: {} (seed {}): {}\n  re-run it with every output: rvdock run --seed {} --dispersed{scenario}\n",
            w.run, w.seed, w.reason, w.seed
        ));
    }
    out.push_str(&format!(
        "\nwrote {}: runs.csv, mc_summary.json, campaign.json, scenario.toml{}\n",
        dir.display(),
        if figures { ", figures/" } else { "" }
    ));
    out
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
    std::fs::create_dir_all(dir)
        .map_err(|e| format!("cannot create the output directory {}: {e}", dir.display()))?;
    let path = dir.join("dispersion.json");
    let json = serde_json::to_string_pretty(&d.record).expect("the draw record serializes");
    std::fs::write(&path, json).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    say!(
        "dispersed run, seed {seed}: {} initial redraws; draws in {}",
        d.record.redraws,
        path.display()
    );
    Ok((d.scenario, run))
}

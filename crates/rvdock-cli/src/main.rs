//! The `rvdock` command.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[macro_use]
mod console;
mod bench;
mod mc;
mod model;
mod pages;
mod run_report;

use clap::{Parser, Subcommand};
use rvdock::scenario::{Scenario, PAPER_TOML};
use rvdock_plot::{PlotContext, PlotOptions, PlotReport};

#[derive(Parser)]
#[command(
    name = "rvdock",
    version = env!("RVDOCK_VERSION"),
    about = "Decentralized multi-servicer rendezvous and docking with a tumbling target (dual-loop MPC)"
)]
struct Cli {
    /// Print nothing but warnings and errors (a --json document is still printed).
    #[arg(short, long, global = true)]
    quiet: bool,
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Simulate a scenario; write summary.json, trajectory.csv, target.csv, scenario.toml, the
    /// figures, the animation, viewer.html and report.html.
    Run {
        /// Scenario file (TOML; `rvdock scenario` prints a complete example, docs/scenarios.md
        /// describes every field); the embedded paper scenario if omitted.
        scenario: Option<PathBuf>,
        /// Output directory (default: out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Skip the figures (and the animation); viewer.html and report.html are still written.
        #[arg(long)]
        no_figures: bool,
        /// Skip the animation.
        #[arg(long)]
        no_animation: bool,
        /// Also write the CCSDS orbit and attitude ephemerides (OEM, AEM) into OUT/ccsds, as
        /// `rvdock export ccsds OUT` does.
        #[arg(long)]
        ccsds: bool,
        /// With --dispersed: the run seed (a `seed` of runs.csv) to draw the dispersions with.
        #[arg(long, requires = "dispersed")]
        seed: Option<u64>,
        /// Re-run one Monte Carlo run: draw SCENARIO's [dispersion] with --seed.
        #[arg(long, requires = "seed")]
        dispersed: bool,
        /// Replace the earlier run in an existing, non-empty output directory (only rvdock's
        /// own files are removed; a directory that holds no rvdock output is still refused).
        #[arg(long)]
        force: bool,
        /// Print the run's summary (the content of summary.json) as JSON instead of the table.
        #[arg(long)]
        json: bool,
    },
    /// Print the prediction model (A_d, B_d, Q, R, P, n, initial references).
    Model {
        /// Scenario file; the embedded paper scenario if omitted.
        scenario: Option<PathBuf>,
        /// Print one JSON object (keys dt_s, n, Ad, Bd, Q, R, P, servicers) instead of the
        /// matrices.
        #[arg(long)]
        json: bool,
    },
    /// Print the default (paper) scenario as TOML.
    Scenario,
    /// Time the MPC step per QP backend (active set, Clarabel) on a scenario, re-solve every
    /// recorded QP against Clarabel at tight tolerance, and optionally export the QPs.
    Bench {
        /// Scenario file; the embedded paper scenario if omitted.
        scenario: Option<PathBuf>,
        /// Print one JSON object instead of the table.
        #[arg(long)]
        json: bool,
        /// Write the recorded QPs (qps.jsonl), the figures (rvdock.json) and a format note
        /// (README.md) to DIR, for bench/compare_solvers.py.
        #[arg(long, value_name = "DIR")]
        export: Option<PathBuf>,
        /// Closed-loop runs per backend; figures are medians over them.
        #[arg(long, default_value_t = 3)]
        repeats: usize,
        /// Instead: the cost per MPC step against the number of neighbours (1 … MAX servicers
        /// on ports spread over the target, no obstacles).
        #[arg(long)]
        scaling: bool,
        /// Largest number of servicers of --scaling.
        #[arg(long, default_value_t = 12, value_name = "MAX")]
        max_servicers: usize,
    },
    /// Redraw the figures and the animation of a finished run from its CSV files.
    Plot {
        /// The run's output directory (holding trajectory.csv, target.csv, scenario.toml).
        dir: PathBuf,
        /// Skip the animation.
        #[arg(long)]
        no_animation: bool,
    },
    /// Write (or rewrite) viewer.html and report.html of a finished run, and print their
    /// paths (open them in a browser: they are self-contained files).
    View {
        /// The run's output directory.
        dir: PathBuf,
    },
    /// Export a finished run to other tools' formats.
    Export {
        #[command(subcommand)]
        format: ExportFormat,
    },
    /// Monte Carlo campaign over a scenario's [dispersion]; `mc merge` combines shards; each
    /// writes mc_report.html.
    Mc(mc::McArgs),
}

#[derive(Subcommand)]
enum ExportFormat {
    /// CCSDS orbit and attitude ephemeris messages (OEM 3.0, AEM 2.0, KVN) of every body, in
    /// EME2000 and UTC from the scenario's orbit.epoch (docs/ccsds.md).
    Ccsds {
        /// The run's output directory (scenario.toml, target.csv, trajectory.csv).
        dir: PathBuf,
        /// Where to write the messages (default DIR/ccsds); an earlier export there is
        /// replaced.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also write each servicer relative to the target in its LVLH frame
        /// (servicer_<i>_lvlh.oem, REF_FRAME = RSW_ROTATING).
        #[arg(long)]
        relative: bool,
        /// CREATION_DATE of the headers, UTC (YYYY-MM-DDThh:mm:ss[.f]Z); default now. Fix it
        /// for reproducible files.
        #[arg(long, value_name = "UTC", value_parser = parse_utc)]
        creation_date: Option<rvdock::time::UtcEpoch>,
    },
}

fn parse_utc(s: &str) -> Result<rvdock::time::UtcEpoch, String> {
    rvdock::time::UtcEpoch::parse(s).map_err(|e| e.to_string())
}

fn load(path: Option<&Path>) -> Result<Scenario, String> {
    match path {
        Some(p) => Scenario::from_file(p).map_err(|e| e.to_string()),
        None => Ok(Scenario::paper()),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let json = match &cli.cmd {
        Cmd::Run { json, .. } | Cmd::Model { json, .. } | Cmd::Bench { json, .. } => *json,
        Cmd::Mc(args) => args.json(),
        Cmd::Scenario | Cmd::Plot { .. } | Cmd::View { .. } | Cmd::Export { .. } => false,
    };
    console::set_mode(cli.quiet, json);
    let result = match cli.cmd {
        Cmd::Run {
            scenario,
            out,
            no_figures,
            no_animation,
            ccsds,
            seed,
            dispersed: _,
            force,
            json,
        } => cmd_run(
            scenario.as_deref(),
            out,
            RunOutputs {
                force,
                json,
                figures: !no_figures,
                animation: !no_animation,
                ccsds,
            },
            seed,
        ),
        Cmd::Model { scenario, json } => {
            load(scenario.as_deref()).and_then(|sc| model::cmd_model(&sc, json))
        }
        Cmd::Plot { dir, no_animation } => cmd_plot(&dir, !no_animation),
        Cmd::View { dir } => pages::cmd_view(&dir),
        Cmd::Export {
            format:
                ExportFormat::Ccsds {
                    dir,
                    out,
                    relative,
                    creation_date,
                },
        } => pages::cmd_export_ccsds(&dir, out.as_deref(), relative, creation_date),
        Cmd::Bench {
            scenario,
            json,
            export,
            repeats,
            scaling,
            max_servicers,
        } => cmd_bench(
            scenario.as_deref(),
            json,
            export.as_deref(),
            repeats,
            scaling.then_some(max_servicers),
        ),
        Cmd::Scenario => {
            // The scenario is the command's output: printed whatever --quiet says.
            let _ = std::io::stdout().write_all(PAPER_TOML.as_bytes());
            Ok(())
        }
        Cmd::Mc(args) => mc::cmd_mc(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // A closed stderr leaves nothing to report to: exit with the code alone.
            let _ = writeln!(std::io::stderr(), "error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn report(r: &PlotReport) {
    let animated = r
        .files
        .iter()
        .any(|f| f.extension().is_some_and(|x| x == "gif"));
    if animated {
        say!(
            "figures: {} files in {:.2} s (figures {:.2} s, animation {:.2} s)",
            r.files.len(),
            r.figures_s + r.animation_s,
            r.figures_s,
            r.animation_s
        );
    } else {
        say!(
            "figures: {} files in {:.2} s (no animation)",
            r.files.len(),
            r.figures_s
        );
    }
}

/// Draw the figures of the run in `dir`. A failure to draw is reported, never fatal: the data
/// are already written.
fn draw(dir: &Path, sc: &Scenario, animation: bool) {
    let opts = PlotOptions {
        animation,
        ..Default::default()
    };
    match rvdock_plot::render_run(dir, &PlotContext::from_scenario(sc), &opts) {
        Ok(r) => report(&r),
        Err(e) => eprintln!("warning: figures not drawn ({e}); the run's data are written"),
    }
}

fn cmd_plot(dir: &Path, animation: bool) -> Result<(), String> {
    let sc = Scenario::from_file(&dir.join("scenario.toml")).map_err(|e| e.to_string())?;
    let opts = PlotOptions {
        animation,
        ..Default::default()
    };
    let r = rvdock_plot::render_run(dir, &PlotContext::from_scenario(&sc), &opts)
        .map_err(|e| e.to_string())?;
    report(&r);
    Ok(())
}

/// What `rvdock run` writes besides the data, and how.
struct RunOutputs {
    force: bool,
    json: bool,
    figures: bool,
    animation: bool,
    ccsds: bool,
}

fn cmd_run(
    scenario: Option<&Path>,
    out: Option<PathBuf>,
    o: RunOutputs,
    seed: Option<u64>,
) -> Result<(), String> {
    let sc = load(scenario)?;
    let dir = out.unwrap_or_else(|| mc::default_run_dir(&sc, seed));
    // Checked before the run, so that a long run is not lost to a refused directory.
    let kept = rvdock::sim::prepare_output_dir(&dir, o.force).map_err(|e| e.to_string())?;
    for p in &kept {
        eprintln!(
            "warning: {} is not an rvdock output and was left in the output directory",
            p.display()
        );
    }
    let (sc, run) = match seed {
        Some(s) => mc::run_dispersed(&sc, s, &dir)?,
        None => {
            let run = rvdock::sim::run(&sc).map_err(|e| e.to_string())?;
            (sc, run)
        }
    };
    rvdock::sim::write_run(&dir, &sc, &run)
        .map_err(|e| format!("cannot write the run's outputs: {e}"))?;
    if o.json {
        console::print_json(&run.summary)?;
    } else {
        say!(
            "{}",
            run_report::run_report(&sc, &run.summary, &dir).trim_end()
        );
    }
    if o.figures {
        draw(&dir, &sc, o.animation);
    }
    pages::run_pages(&dir, &sc, &run);
    if o.ccsds {
        let out = dir.join("ccsds");
        let exported = rvdock::time::UtcEpoch::now()
            .map_err(|e| format!("the system clock: {e}"))
            .and_then(|now| pages::export_ccsds(&dir, &out, false, now));
        match exported {
            Ok(e) => say!("{}", pages::exported_line(&e, &out)),
            Err(e) => {
                eprintln!("warning: CCSDS messages not written ({e}); the run's data are written")
            }
        }
    }
    Ok(())
}

fn cmd_bench(
    scenario: Option<&Path>,
    json: bool,
    export: Option<&Path>,
    repeats: usize,
    scaling: Option<usize>,
) -> Result<(), String> {
    let sc = load(scenario)?;
    let report = match scaling {
        Some(max) => bench::scaling_bench(&sc, max, repeats)?,
        None => bench::paper_bench(&sc, repeats, export)?,
    };
    if json {
        console::print_json(&report.json)?;
    } else {
        say!("{}", report.text.trim_end());
    }
    Ok(())
}

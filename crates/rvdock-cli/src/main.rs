//! The `rvdock` command.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

mod bench;
mod mc;

use clap::{Parser, Subcommand};
use rvdock::scenario::{Scenario, PAPER_TOML};
use rvdock_plot::{PlotContext, PlotOptions, PlotReport};

#[derive(Parser)]
#[command(
    name = "rvdock",
    version,
    about = "Decentralized multi-servicer rendezvous and docking with a tumbling target (dual-loop MPC)"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Simulate a scenario and write summary.json, trajectory.csv and target.csv.
    Run {
        /// Scenario file (TOML, SPEC §4); the embedded paper scenario if omitted.
        scenario: Option<PathBuf>,
        /// Output directory (default: out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Skip the figures (and the animation).
        #[arg(long)]
        no_figures: bool,
        /// Skip the animation.
        #[arg(long)]
        no_animation: bool,
        /// With --dispersed: the run seed (a `seed` of runs.csv) to draw the dispersions with.
        #[arg(long, requires = "dispersed")]
        seed: Option<u64>,
        /// Re-run one Monte Carlo run: draw SCENARIO's [dispersion] with --seed.
        #[arg(long, requires = "seed")]
        dispersed: bool,
        /// Replace the earlier run in an existing, non-empty output directory (only rvdock's
        /// own files are removed; a directory that holds no rvdock run is still refused).
        #[arg(long)]
        force: bool,
    },
    /// Print the prediction model (A_d, B_d, Q, R, P, n, initial references).
    Model {
        /// Scenario file; the embedded paper scenario if omitted.
        scenario: Option<PathBuf>,
        /// Print JSON (the only format).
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
    /// Monte Carlo campaign over a scenario's [dispersion]; `mc merge` combines shards.
    Mc(mc::McArgs),
}

fn load(path: Option<&Path>) -> Result<Scenario, String> {
    match path {
        Some(p) => Scenario::from_file(p).map_err(|e| e.to_string()),
        None => Ok(Scenario::paper()),
    }
}

/// `println!` that tolerates a closed stdout (`rvdock run | head`).
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.cmd {
        Cmd::Run {
            scenario,
            out,
            no_figures,
            no_animation,
            seed,
            dispersed: _,
            force,
        } => cmd_run(
            scenario.as_deref(),
            out,
            force,
            !no_figures,
            !no_animation,
            seed,
        ),
        Cmd::Model { scenario, json: _ } => cmd_model(scenario.as_deref()),
        Cmd::Plot { dir, no_animation } => cmd_plot(&dir, !no_animation),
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
            {
                use std::io::Write as _;
                let _ = std::io::stdout().write_all(PAPER_TOML.as_bytes());
            }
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
    say!(
        "figures: {} files in {:.2} s (figures {:.2} s, animation {:.2} s)",
        r.files.len(),
        r.figures_s + r.animation_s,
        r.figures_s,
        r.animation_s
    );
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

fn cmd_run(
    scenario: Option<&Path>,
    out: Option<PathBuf>,
    force: bool,
    figures: bool,
    animation: bool,
    seed: Option<u64>,
) -> Result<(), String> {
    let sc = load(scenario)?;
    let dir = out.unwrap_or_else(|| mc::default_run_dir(&sc, seed));
    // Checked before the run, so that a long run is not lost to a refused directory.
    let kept = rvdock::sim::prepare_output_dir(&dir, force).map_err(|e| e.to_string())?;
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
    rvdock::sim::write_run(&dir, &sc, &run).map_err(|e| e.to_string())?;
    let s = &run.summary;
    say!(
        "scenario {} ({} truth): docked_all = {}, wall {:.3} s",
        s.scenario,
        s.truth,
        s.docked_all,
        s.wall_s
    );
    for v in &s.servicers {
        let t = |x: Option<f64>| x.map_or("never".to_owned(), |t| format!("{t:.1} s"));
        say!(
            "  servicer {}: docked {}  pos {}  vel {}  att {}  rate {}  dv {:.3} m/s  |f|max {:.1} N  |v|max {:.3} m/s  |w|max {:.3} rad/s",
            v.id,
            v.docked,
            t(v.t_pos_conv_s),
            t(v.t_vel_conv_s),
            t(v.t_att_conv_s),
            t(v.t_angvel_conv_s),
            v.delta_v_mps,
            v.max_abs_force_n,
            v.max_abs_velocity_mps,
            v.max_abs_angular_velocity_radps
        );
    }
    say!(
        "  min separation {:?} m, obstacle clearance {:?} m, target clearance {:.4} m",
        s.min_servicer_separation_m,
        s.min_obstacle_clearance_m,
        s.min_target_clearance_m
    );
    say!("  violations {:?}", s.violations);
    say!(
        "  mpc: {} solves, {} failures, solve median {:.1} µs p99 {:.1} µs; max slack {:.2e}",
        s.mpc.solves,
        s.mpc.failures,
        s.mpc.solve_us_median,
        s.mpc.solve_us_p99,
        s.mpc.max_slack
    );
    say!("wrote {}", dir.display());
    if figures {
        draw(&dir, &sc, animation);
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
        say!("{}", report.json);
    } else {
        say!("{}", report.text.trim_end());
    }
    Ok(())
}

fn cmd_model(scenario: Option<&Path>) -> Result<(), String> {
    let sc = load(scenario)?;
    let model = rvdock::control::ErrorModel::new(&sc.controller, sc.sim.mpc_dt_s)
        .map_err(|e| e.to_string())?;
    let truth = rvdock::sim::truth::Truth::new(&sc);
    let view = rvdock::sim::measure::target_view(&truth);
    let rows = |m: &dyn Fn(usize, usize) -> f64, r: usize, c: usize| -> Vec<Vec<f64>> {
        (0..r).map(|i| (0..c).map(|j| m(i, j)).collect()).collect()
    };
    let refs: Vec<serde_json::Value> = sc
        .servicers
        .iter()
        .map(|s| {
            let rf = view.docking_reference(&s.docking_port_m);
            serde_json::json!({
                "id": s.id,
                "r_d_m": [rf.position_m.x, rf.position_m.y, rf.position_m.z],
                "rdot_d_mps": [rf.velocity_mps.x, rf.velocity_mps.y, rf.velocity_mps.z],
            })
        })
        .collect();
    let j = serde_json::json!({
        "dt_s": model.dt_s,
        "n": truth.orbit.mean_motion_radps(),
        "Ad": rows(&|i, j| model.ad[(i, j)], 12, 12),
        "Bd": rows(&|i, j| model.bd[(i, j)], 12, 6),
        "Q": rows(&|i, j| model.q[(i, j)], 12, 12),
        "R": rows(&|i, j| model.r[(i, j)], 6, 6),
        "P": rows(&|i, j| model.p[(i, j)], 12, 12),
        "servicers": refs,
    });
    let text = serde_json::to_string_pretty(&j).map_err(|e| e.to_string())?;
    say!("{text}");
    Ok(())
}

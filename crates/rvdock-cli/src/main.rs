//! The `rvdock` command.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use rvdock::scenario::{Scenario, PAPER_TOML};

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
}

fn load(path: Option<&Path>) -> Result<Scenario, String> {
    match path {
        Some(p) => Scenario::from_file(p).map_err(|e| e.to_string()),
        None => Ok(Scenario::paper()),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.cmd {
        Cmd::Run {
            scenario,
            out,
            no_figures,
            no_animation,
            force,
        } => cmd_run(scenario.as_deref(), out, force, !no_figures, !no_animation),
        Cmd::Model { scenario, json: _ } => cmd_model(scenario.as_deref()),
        Cmd::Scenario => emit(PAPER_TOML),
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

/// Write `text` to stdout. A closed pipe (`rvdock scenario | head`) ends the output quietly
/// instead of panicking as `print!` would.
fn emit(text: &str) -> Result<(), String> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(format!("cannot write to stdout: {e}")),
    }
}

fn cmd_run(
    scenario: Option<&Path>,
    out: Option<PathBuf>,
    force: bool,
    figures: bool,
    animation: bool,
) -> Result<(), String> {
    let _ = (figures, animation);
    let sc = load(scenario)?;
    // The name is validated to a plain file name, so the default stays inside `out/`.
    let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&sc.name));
    // Checked before the run, so that a long run is not lost to a refused directory.
    let kept = rvdock::sim::prepare_output_dir(&dir, force).map_err(|e| e.to_string())?;
    for p in &kept {
        let _ = writeln!(
            std::io::stderr(),
            "warning: {} is not an rvdock output and was left in the output directory",
            p.display()
        );
    }
    let run = rvdock::sim::run(&sc).map_err(|e| e.to_string())?;
    rvdock::sim::write_run(&dir, &sc, &run).map_err(|e| e.to_string())?;
    let s = &run.summary;
    let mut text = String::new();
    use std::fmt::Write as _;
    let _ = writeln!(
        text,
        "scenario {} ({} truth): docked_all = {}, wall {:.3} s",
        s.scenario, s.truth, s.docked_all, s.wall_s
    );
    for v in &s.servicers {
        let t = |x: Option<f64>| x.map_or("never".to_owned(), |t| format!("{t:.1} s"));
        let _ = writeln!(
            text,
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
    let _ = writeln!(
        text,
        "  min separation {:?} m, obstacle clearance {:?} m, target clearance {:.4} m",
        s.min_servicer_separation_m, s.min_obstacle_clearance_m, s.min_target_clearance_m
    );
    let _ = writeln!(text, "  violations {:?}", s.violations);
    let _ = writeln!(
        text,
        "  mpc: {} solves, {} failures, solve median {:.1} µs p99 {:.1} µs; max slack {:.2e}",
        s.mpc.solves, s.mpc.failures, s.mpc.solve_us_median, s.mpc.solve_us_p99, s.mpc.max_slack
    );
    let _ = writeln!(text, "wrote {}", dir.display());
    emit(&text)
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
    emit(&format!("{text}\n"))
}

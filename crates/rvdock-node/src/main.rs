//! The `rvdock-node` command: rvdock's plant and servicers as processes over Zenoh.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use rvdock::scenario::Scenario;
use rvdock_node::agent_node::{run_agent, AgentOptions};
use rvdock_node::launch::{launch, new_run_id, LaunchOptions, NodeSelection};
use rvdock_node::plant_node::{plant_main, OutputOptions, PlantOptions};
use rvdock_node::transport::Endpoints;
use rvdock_node::wire::Pacing;

#[derive(Parser)]
#[command(
    name = "rvdock-node",
    version,
    about = "rvdock's plant and servicers as separate processes over Zenoh (docs/nodes.md)"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(clap::Args, Clone)]
struct Net {
    /// Run id: the key expressions are rvdock/<RUN>/… (A-Z a-z 0-9 _ -).
    #[arg(long)]
    run: String,
    /// Zenoh endpoint to listen on (default tcp/127.0.0.1:0: loopback, any port). Repeatable.
    #[arg(long, value_name = "ENDPOINT")]
    listen: Vec<String>,
    /// Zenoh endpoint to connect to, e.g. tcp/127.0.0.1:7447. Repeatable.
    #[arg(long, value_name = "ENDPOINT")]
    connect: Vec<String>,
    /// Zenoh configuration file (JSON5) to start from: access control, TLS, authentication.
    #[arg(long, value_name = "FILE")]
    zenoh_config: Option<PathBuf>,
}

impl Net {
    fn endpoints(&self) -> Endpoints {
        Endpoints {
            listen: self.listen.clone(),
            connect: self.connect.clone(),
            config_file: self.zenoh_config.clone(),
        }
    }
}

#[derive(Subcommand)]
enum Cmd {
    /// Run servicer ID's flight software: its measurements in, its commands out.
    Agent {
        /// Scenario file (TOML).
        #[arg(long)]
        scenario: PathBuf,
        /// The servicer (1-based).
        #[arg(long)]
        id: u32,
        #[command(flatten)]
        net: Net,
        /// Exit with an error when nothing has come from the plant for this long (s).
        #[arg(long, default_value_t = 30.0)]
        idle_exit_s: f64,
        /// Lockstep: how long to wait for a neighbour's state message (s; shorter than the
        /// plant's --lost-after-s, so that a dead neighbour costs a wait, not this servicer).
        #[arg(long, default_value_t = 2.0)]
        neighbour_wait_s: f64,
    },
    /// Run the truth, the sensors and the actuators, and write the run as `rvdock run` does.
    Plant {
        /// Scenario file (TOML).
        #[arg(long)]
        scenario: PathBuf,
        /// Output directory (default: out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace an earlier run in the output directory.
        #[arg(long)]
        force: bool,
        /// Lockstep (bitwise `rvdock run`) or real time (the wall clock).
        #[arg(long, value_enum, default_value_t = Pacing::Lockstep)]
        mode: Pacing,
        #[command(flatten)]
        net: Net,
        /// Start once this many servicers are up (default: all).
        #[arg(long)]
        expect: Option<usize>,
        /// The longest wait for them before starting anyway (s).
        #[arg(long, default_value_t = 30.0)]
        join_timeout_s: f64,
        /// Lockstep: a servicer that answers nothing for this long is lost (s).
        #[arg(long, default_value_t = 5.0)]
        lost_after_s: f64,
        /// Real time: a command older than this is not applied (s).
        #[arg(long, default_value_t = 0.1)]
        command_timeout_s: f64,
        /// Real time: apply the newest commands this long after a tick starts (s; default
        /// half the integrator step). A command that comes later is used at the next tick.
        #[arg(long)]
        apply_after_s: Option<f64>,
    },
    /// Start one plant and one agent per servicer on this machine, wait, write the run.
    Launch {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Output directory (default: out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace an earlier run in the output directory.
        #[arg(long)]
        force: bool,
        /// Lockstep (bitwise `rvdock run`) or real time (the wall clock).
        #[arg(long, value_enum, default_value_t = Pacing::Lockstep)]
        mode: Pacing,
        /// Run id (default: a fresh one; give the same on every machine of a spread run).
        #[arg(long)]
        run: Option<String>,
        /// The plant's listen endpoint (default tcp/127.0.0.1:0). Repeatable.
        #[arg(long, value_name = "ENDPOINT")]
        listen: Vec<String>,
        /// An endpoint every process started here connects to. Repeatable.
        #[arg(long, value_name = "ENDPOINT")]
        connect: Vec<String>,
        /// Start only these processes here, e.g. `plant,1` (default: all).
        #[arg(long, value_name = "LIST")]
        nodes: Option<String>,
        /// Zenoh configuration file (JSON5) every process starts from.
        #[arg(long, value_name = "FILE")]
        zenoh_config: Option<PathBuf>,
    },
}

fn load(p: &std::path::Path) -> Result<Scenario, String> {
    Scenario::from_file(p).map_err(|e| e.to_string())
}

fn default_out(sc: &Scenario) -> PathBuf {
    PathBuf::from("out").join(&sc.name)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.cmd {
        Cmd::Agent {
            scenario,
            id,
            net,
            idle_exit_s,
            neighbour_wait_s,
        } => load(&scenario).and_then(|sc| {
            let o = AgentOptions {
                scenario: sc,
                id,
                run: net.run.clone(),
                endpoints: net.endpoints(),
                idle_exit_s,
                neighbour_wait_s,
            };
            run_agent(&o).map(|x| {
                let s = x.stats;
                eprintln!(
                    "servicer {id}: {} ticks, {} measurements ({} gaps), {} neighbour messages, {} rejected, {} deadline misses",
                    s.ticks,
                    s.meas_received,
                    s.meas_gaps,
                    s.state_received,
                    s.rejected.total(),
                    s.deadline_misses
                );
            })
        }),
        Cmd::Plant {
            scenario,
            out,
            force,
            mode,
            net,
            expect,
            join_timeout_s,
            lost_after_s,
            command_timeout_s,
            apply_after_s,
        } => load(&scenario).and_then(|sc| {
            if !rvdock_node::wire::valid_run_id(&net.run) {
                return Err(format!("--run {:?}: 1 to 64 of A-Z a-z 0-9 _ -", net.run));
            }
            let dir = out.unwrap_or_else(|| default_out(&sc));
            let o = PlantOptions {
                expect: expect.unwrap_or(sc.servicers.len()),
                apply_after_s: apply_after_s.unwrap_or(0.5 * sc.sim.integrator_dt_s),
                scenario: sc,
                run: net.run.clone(),
                endpoints: net.endpoints(),
                pacing: mode,
                join_timeout_s,
                lost_after_s,
                command_timeout_s,
            };
            plant_main(&o, &OutputOptions { dir, force }).map(|_| ())
        }),
        Cmd::Launch {
            scenario,
            out,
            force,
            mode,
            run,
            listen,
            connect,
            nodes,
            zenoh_config,
        } => load(&scenario).and_then(|sc| {
            let ns = sc.servicers.len();
            let nodes = match nodes {
                Some(s) => NodeSelection::parse(&s, ns)?,
                None => NodeSelection::all(ns),
            };
            let run = run.unwrap_or_else(new_run_id);
            if !rvdock_node::wire::valid_run_id(&run) {
                return Err(format!("--run {run:?}: 1 to 64 of A-Z a-z 0-9 _ -"));
            }
            let exe = std::env::current_exe().map_err(|e| format!("this executable: {e}"))?;
            let o = LaunchOptions {
                exe,
                scenario,
                servicers: ns,
                duration_s: sc.sim.duration_s,
                out: out.unwrap_or_else(|| default_out(&sc)),
                force,
                pacing: mode,
                run,
                listen,
                connect,
                nodes,
                zenoh_config,
            };
            launch(&o).and_then(|s| {
                if s.success() {
                    Ok(())
                } else {
                    Err(format!("the plant ended with {s}"))
                }
            })
        }),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

//! `rvdock-node launch`: one plant and one agent process per servicer, started, waited for,
//! and stopped.
//!
//! The launcher starts the plant first and reads the endpoint it listens on from its first
//! line of output (`listening tcp/127.0.0.1:PORT`), then starts each servicer's agent connected
//! to it. It forwards the plant's output, waits for the plant to finish the run, gives the
//! agents a few seconds to exit, and ends any that have not (by their process id: only the
//! processes it started). With `--nodes` it starts only some of the processes, so that one run
//! can be spread over several machines that share `--run` and reach each other through
//! `--listen` and `--connect`.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use crate::wire::Pacing;

/// A fresh run id: the launcher's process id and the time.
pub fn new_run_id() -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64);
    format!("r{:x}-{:x}", std::process::id(), nanos & 0xffff_ffff_ffff)
}

/// A started plant process and the endpoints it listens on.
#[derive(Debug)]
pub struct PlantProcess {
    /// The process.
    pub child: Child,
    /// Its listen endpoints.
    pub locators: Vec<String>,
    /// The thread forwarding the rest of its output (joined when the plant ends).
    pub output: Option<std::thread::JoinHandle<Vec<String>>>,
}

/// Start `exe plant` with `args` and wait (at most `timeout`) for its listen endpoint. The
/// rest of its standard output is echoed when `echo` and kept (its lines are returned by the
/// output thread).
pub fn spawn_plant(
    exe: &Path,
    args: &[String],
    echo: bool,
    timeout: Duration,
) -> Result<PlantProcess, String> {
    let mut child = Command::new(exe)
        .arg("plant")
        .args(args)
        .stdout(Stdio::piped())
        .stdin(Stdio::null())
        .spawn()
        .map_err(|e| format!("starting {} plant: {e}", exe.display()))?;
    let stdout = child.stdout.take().ok_or("the plant's output")?;
    let (tx, rx) = std::sync::mpsc::channel::<String>();
    let output = std::thread::spawn(move || {
        let mut kept = Vec::new();
        let mut announced = false;
        for line in BufReader::new(stdout).lines() {
            let Ok(line) = line else { break };
            if let Some(l) = line.strip_prefix("listening ") {
                let _ = tx.send(l.to_owned());
                announced = true;
                continue;
            }
            if announced {
                // The endpoint lines come first; anything after is the run's output.
                let _ = tx.send(String::new());
                announced = false;
            }
            if echo {
                crate::say!("{line}");
            }
            kept.push(line);
        }
        kept
    });
    let t0 = Instant::now();
    let mut locators = Vec::new();
    loop {
        let left = timeout.saturating_sub(t0.elapsed());
        match rx.recv_timeout(if locators.is_empty() {
            left
        } else {
            Duration::from_millis(200).min(left)
        }) {
            Ok(l) if !l.is_empty() => locators.push(l),
            Ok(_) => break,
            Err(_) if !locators.is_empty() => break,
            Err(_) => {
                let _ = child.kill();
                let _ = child.wait();
                return Err("the plant did not say where it listens".to_owned());
            }
        }
    }
    Ok(PlantProcess {
        child,
        locators,
        output: Some(output),
    })
}

/// Start `exe agent` for servicer `id` with `args`, its standard error to `stderr`.
pub fn spawn_agent(exe: &Path, id: u32, args: &[String], stderr: Stdio) -> Result<Child, String> {
    Command::new(exe)
        .arg("agent")
        .arg("--id")
        .arg(id.to_string())
        .args(args)
        .stdin(Stdio::null())
        .stderr(stderr)
        .spawn()
        .map_err(|e| format!("starting {} agent --id {id}: {e}", exe.display()))
}

/// Wait for `child` at most `timeout`; end it after that. Its exit status, if it exited by
/// itself.
pub fn wait_or_kill(child: &mut Child, timeout: Duration) -> Option<ExitStatus> {
    let t0 = Instant::now();
    loop {
        match child.try_wait() {
            Ok(Some(s)) => return Some(s),
            Ok(None) if t0.elapsed() < timeout => std::thread::sleep(Duration::from_millis(20)),
            _ => {
                let _ = child.kill();
                let _ = child.wait();
                return None;
            }
        }
    }
}

/// Which processes a launcher starts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NodeSelection {
    /// The plant.
    pub plant: bool,
    /// These servicers' agents (1-based).
    pub agents: Vec<u32>,
}

impl NodeSelection {
    /// Parse `plant,1,3` (empty: everything).
    pub fn parse(s: &str, servicers: usize) -> Result<Self, String> {
        let mut sel = Self {
            plant: false,
            agents: Vec::new(),
        };
        for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            if part == "plant" {
                sel.plant = true;
            } else {
                let id: u32 = part
                    .parse()
                    .map_err(|_| format!("--nodes: {part:?} is neither `plant` nor an id"))?;
                if id == 0 || id as usize > servicers {
                    return Err(format!(
                        "--nodes: servicer {id}: the scenario has servicers 1 to {servicers}"
                    ));
                }
                if !sel.agents.contains(&id) {
                    sel.agents.push(id);
                }
            }
        }
        Ok(sel)
    }

    /// The plant and every servicer.
    pub fn all(servicers: usize) -> Self {
        Self {
            plant: true,
            agents: (1..=servicers as u32).collect(),
        }
    }
}

/// What `launch` starts.
#[derive(Debug, Clone)]
pub struct LaunchOptions {
    /// The `rvdock-node` executable.
    pub exe: PathBuf,
    /// The scenario file (every process reads it).
    pub scenario: PathBuf,
    /// Its number of servicers and duration (s).
    pub servicers: usize,
    /// Its simulated duration (s).
    pub duration_s: f64,
    /// The plant's output directory.
    pub out: PathBuf,
    /// Replace an earlier run there.
    pub force: bool,
    /// Pacing.
    pub pacing: Pacing,
    /// Run id.
    pub run: String,
    /// The plant's listen endpoints (loopback, any port, when empty).
    pub listen: Vec<String>,
    /// Endpoints every process connects to (other machines' nodes).
    pub connect: Vec<String>,
    /// Which processes to start here.
    pub nodes: NodeSelection,
    /// A Zenoh configuration file every process starts from.
    pub zenoh_config: Option<PathBuf>,
}

/// Start the processes, wait for the plant, stop the agents. The plant's exit status (the
/// last agent's when no plant runs here).
pub fn launch(o: &LaunchOptions) -> Result<ExitStatus, String> {
    let mut common = vec![
        "--scenario".to_owned(),
        o.scenario.display().to_string(),
        "--run".to_owned(),
        o.run.clone(),
    ];
    for c in &o.connect {
        common.push("--connect".to_owned());
        common.push(c.clone());
    }
    if let Some(f) = &o.zenoh_config {
        common.push("--zenoh-config".to_owned());
        common.push(f.display().to_string());
    }
    crate::say!(
        "run {} ({}): {}{} agents",
        o.run,
        match o.pacing {
            crate::wire::Pacing::Lockstep => "lockstep",
            crate::wire::Pacing::Realtime => "real time",
        },
        if o.nodes.plant { "plant and " } else { "" },
        o.nodes.agents.len()
    );
    let mut plant = None;
    let mut connect_agents = Vec::new();
    if o.nodes.plant {
        let mut args = common.clone();
        args.extend([
            "--out".to_owned(),
            o.out.display().to_string(),
            "--mode".to_owned(),
            match o.pacing {
                Pacing::Lockstep => "lockstep".to_owned(),
                Pacing::Realtime => "realtime".to_owned(),
            },
        ]);
        if o.force {
            args.push("--force".to_owned());
        }
        for l in &o.listen {
            args.push("--listen".to_owned());
            args.push(l.clone());
        }
        let p = spawn_plant(&o.exe, &args, true, Duration::from_secs(30))?;
        connect_agents.extend(p.locators.iter().cloned());
        plant = Some(p);
    }
    let mut agents = Vec::new();
    for &id in &o.nodes.agents {
        let mut args = common.clone();
        for c in &connect_agents {
            args.push("--connect".to_owned());
            args.push(c.clone());
        }
        match spawn_agent(&o.exe, id, &args, Stdio::inherit()) {
            Ok(c) => agents.push(c),
            Err(e) => {
                for a in &mut agents {
                    wait_or_kill(a, Duration::ZERO);
                }
                if let Some(p) = &mut plant {
                    wait_or_kill(&mut p.child, Duration::ZERO);
                }
                return Err(e);
            }
        }
    }
    // The run takes its duration in real time, and no more than that plus margin in lockstep.
    let limit = Duration::from_secs_f64(3.0 * o.duration_s + 120.0);
    let status = match &mut plant {
        Some(p) => {
            let s = wait_or_kill(&mut p.child, limit);
            if let Some(h) = p.output.take() {
                let _ = h.join();
            }
            s
        }
        None => None,
    };
    let mut last = None;
    for a in &mut agents {
        let wait = if plant.is_some() {
            Duration::from_secs(5)
        } else {
            limit
        };
        last = wait_or_kill(a, wait).or(last);
    }
    status
        .or(last)
        .ok_or_else(|| "the processes did not finish in time and were stopped".to_owned())
}

//! The plant and the agents as processes on loopback: lockstep is bitwise `rvdock run`; in
//! real time a killed agent, a late agent and a flood of bad messages leave the run going.
//!
//! Every test starts the processes it needs (the `rvdock-node` binary of this build) on
//! 127.0.0.1 with a run id of its own, and ends them when it is done or fails.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use rvdock::scenario::{Scenario, PAPER_TOML};
use rvdock_node::launch::{spawn_agent, spawn_plant, wait_or_kill, PlantProcess};
use rvdock_node::wire::{self, Topic};
use serde_json::Value;

fn exe() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_rvdock-node"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rvdock-node-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The paper scenario over `duration_s`, with its text edited by `edit`.
fn scenario(dir: &Path, name: &str, duration_s: f64, edit: impl Fn(String) -> String) -> PathBuf {
    let text = edit(PAPER_TOML.replace(
        "duration_s = 40.0",
        &format!("duration_s = {duration_s:.1}"),
    ));
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    Scenario::from_file(&p).expect("the test scenario loads");
    p
}

/// The paper's servicers a few metres from the target, no obstacles: they dock in ~14 s.
fn near(s: String) -> String {
    let s = s
        .replace(
            "initial_position_m = [-8.0, 15.0, 16.0]",
            "initial_position_m = [-1.0, 3.0, 4.0]",
        )
        .replace(
            "initial_position_m = [-8.0, 17.0, 16.0]",
            "initial_position_m = [-1.0, 5.5, 3.5]",
        )
        .replace(
            "initial_position_m = [-10.0, 15.0, 16.0]",
            "initial_position_m = [-3.5, 3.0, 4.0]",
        );
    let a = s.find("[[obstacles]]").unwrap();
    let b = s.find("[success]").unwrap();
    format!("{}{}", &s[..a], &s[b..])
}

/// The processes of one run, ended when dropped.
struct Procs {
    plant: PlantProcess,
    agents: Vec<Option<Child>>,
    run: String,
}

impl Procs {
    fn start(sc: &Path, out: &Path, mode: &str, plant_args: &[&str], agents: &[u32]) -> Self {
        let run = format!(
            "t{}-{}",
            std::process::id(),
            out.file_name().unwrap().to_string_lossy()
        );
        let mut args: Vec<String> = vec![
            "--scenario".into(),
            sc.display().to_string(),
            "--run".into(),
            run.clone(),
            "--out".into(),
            out.display().to_string(),
            "--force".into(),
            "--mode".into(),
            mode.into(),
        ];
        args.extend(plant_args.iter().map(|s| s.to_string()));
        let plant = spawn_plant(&exe(), &args, false, Duration::from_secs(20)).unwrap();
        let mut p = Self {
            plant,
            agents: Vec::new(),
            run,
        };
        for &id in agents {
            p.add_agent(sc, id);
        }
        p
    }

    fn add_agent(&mut self, sc: &Path, id: u32) {
        let mut args: Vec<String> = vec![
            "--scenario".into(),
            sc.display().to_string(),
            "--run".into(),
            self.run.clone(),
        ];
        for l in &self.plant.locators {
            args.push("--connect".into());
            args.push(l.clone());
        }
        let c = spawn_agent(&exe(), id, &args, Stdio::null()).unwrap();
        let k = id as usize - 1;
        if self.agents.len() <= k {
            self.agents.resize_with(k + 1, || None);
        }
        self.agents[k] = Some(c);
    }

    fn pid(&self, id: u32) -> u32 {
        self.agents[id as usize - 1].as_ref().unwrap().id()
    }

    /// SIGKILL servicer `id`'s agent.
    fn kill(&mut self, id: u32) {
        let c = self.agents[id as usize - 1].as_mut().unwrap();
        c.kill().unwrap();
        c.wait().unwrap();
        self.agents[id as usize - 1] = None;
    }

    /// Wait for the plant and then the agents; the plant's output lines and each agent's
    /// exit success (`None`: killed earlier).
    fn finish(mut self, limit: Duration) -> (bool, Vec<String>, Vec<Option<bool>>) {
        let ok = wait_or_kill(&mut self.plant.child, limit).is_some_and(|s| s.success());
        let lines = self.plant.output.take().unwrap().join().unwrap();
        let agents = self
            .agents
            .iter_mut()
            .map(|a| {
                a.as_mut()
                    .map(|c| wait_or_kill(c, Duration::from_secs(10)).is_some_and(|s| s.success()))
            })
            .collect();
        self.agents.clear();
        (ok, lines, agents)
    }
}

impl Drop for Procs {
    fn drop(&mut self) {
        for c in self.agents.iter_mut().flatten() {
            let _ = c.kill();
            let _ = c.wait();
        }
        let _ = self.plant.child.kill();
        let _ = self.plant.child.wait();
    }
}

fn summary(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// `trajectory.csv` without its timing column and the navigation columns (`est_*`, `sig_*`:
/// the estimates stay on board the agents, the plant does not record them; docs/nodes.md), as
/// text.
fn trajectory(dir: &Path) -> String {
    let text = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let keep: Vec<usize> = (0..head.len())
        .filter(|&i| {
            head[i] != "solve_us" && !head[i].starts_with("est_") && !head[i].starts_with("sig_")
        })
        .collect();
    std::iter::once(head.join(","))
        .chain(lines.map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            keep.iter().map(|&i| f[i]).collect::<Vec<_>>().join(",")
        }))
        .collect::<Vec<_>>()
        .join("\n")
}

/// `summary.json` without its timing fields and the transport section.
fn untimed(mut s: Value) -> Value {
    let o = s.as_object_mut().unwrap();
    o.remove("wall_s");
    o.remove("transport");
    let mpc = o.get_mut("mpc").unwrap().as_object_mut().unwrap();
    for k in [
        "solve_us_median",
        "solve_us_p99",
        "solve_us_max",
        "assembly_us_median",
    ] {
        mpc.remove(k);
    }
    s
}

fn assert_same_as_rvdock_run(sc_path: &Path, dir: &Path, out: &Path) {
    let sc = Scenario::from_file(sc_path).unwrap();
    let reference = dir.join("in-process");
    let run = rvdock::sim::run(&sc).unwrap();
    rvdock::sim::write_run(&reference, &sc, &run).unwrap();
    assert_eq!(trajectory(out), trajectory(&reference), "trajectory.csv");
    assert_eq!(
        std::fs::read(out.join("target.csv")).unwrap(),
        std::fs::read(reference.join("target.csv")).unwrap(),
        "target.csv"
    );
    assert_eq!(
        untimed(summary(out)),
        untimed(summary(&reference)),
        "summary.json"
    );
}

/// `rvdock-node launch --mode lockstep` writes the files of `rvdock run`, bit for bit.
#[test]
fn lockstep_launch_is_bitwise_rvdock_run() {
    let dir = tmp("lockstep");
    let sc = scenario(&dir, "paper-3s", 3.0, |s| s);
    let out = dir.join("out");
    let st = Command::new(exe())
        .args(["launch", &sc.display().to_string(), "--out"])
        .arg(&out)
        .args(["--mode", "lockstep"])
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(st.success());
    assert_same_as_rvdock_run(&sc, &dir, &out);
    let s = summary(&out);
    let t = &s["transport"];
    assert_eq!(t["pacing"], "lockstep");
    for v in t["servicers"].as_array().unwrap() {
        // 301 ticks, each answered once.
        assert_eq!(v["commands_applied"], 301, "{v}");
        assert!(v["latency"]["p50_ms"].as_f64().unwrap() > 0.0);
    }
}

/// The scenario's comms loss and delay act on the messages the agents receive: in lockstep
/// the run is still bitwise `rvdock run`, and messages were lost.
#[test]
fn lockstep_comms_faults_through_the_transport_are_bitwise_rvdock_run() {
    let dir = tmp("comms");
    let sc = scenario(&dir, "comms", 4.0, |s| {
        format!(
            "{s}\n[faults.comms]\nloss_probability = 0.4\ndelay_steps = 3\nseed = 11\nstart_s = 0.5\nend_s = 3.5\n"
        )
    });
    let out = dir.join("out");
    let p = Procs::start(&sc, &out, "lockstep", &[], &[1, 2, 3]);
    let (ok, _, agents) = p.finish(Duration::from_secs(60));
    assert!(ok, "plant");
    assert!(agents.iter().all(|a| *a == Some(true)), "{agents:?}");
    assert_same_as_rvdock_run(&sc, &dir, &out);
    let m = &summary(&out)["faults"]["messages"];
    assert!(m["lost"].as_u64().unwrap() > 10, "{m}");
}

fn servicer(s: &Value, id: usize) -> &Value {
    &s["servicers"][id - 1]
}

/// SIGKILL one agent in real time: the plant lets it drift, the others hear it go silent and
/// dock, and no pair comes closer than r_CAS.
#[test]
fn a_killed_agent_drifts_and_the_others_dock() {
    let dir = tmp("kill");
    let sc = scenario(&dir, "near", 20.0, near);
    let out = dir.join("out");
    let mut p = Procs::start(&sc, &out, "realtime", &[], &[1, 2, 3]);
    std::thread::sleep(Duration::from_secs(4));
    p.kill(3);
    let (ok, lines, agents) = p.finish(Duration::from_secs(60));
    assert!(ok, "plant: {lines:?}");
    assert_eq!(agents[..2], [Some(true), Some(true)]);
    let s = summary(&out);
    let r_cas = Scenario::from_file(&sc)
        .unwrap()
        .controller
        .servicer_safety_distance_m;
    for id in [1, 2] {
        assert_eq!(servicer(&s, id)["docked"], true, "servicer {id}");
        assert_eq!(servicer(&s, id)["violations"]["servicer"], 0);
    }
    assert_eq!(servicer(&s, 3)["docked"], false);
    assert!(s["min_servicer_separation_m"].as_f64().unwrap() >= r_cas);
    assert_eq!(s["violations"]["servicer"], 0);
    // The plant saw it go; the others predicted it by free drift once it was silent.
    let events = s["transport"]["events"].as_array().unwrap();
    assert!(events
        .iter()
        .any(|e| e["servicer"] == 3 && (e["kind"] == "process_gone" || e["kind"] == "silent")));
    let silent: Vec<_> = s["faults"]["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["kind"] == "neighbour_silent")
        .map(|e| e["servicer"].as_u64().unwrap())
        .collect();
    assert!(silent.contains(&1) && silent.contains(&2), "{silent:?}");
    let t3 = &s["transport"]["servicers"][2];
    assert!(t3["silent_ticks"].as_u64().unwrap() > 1000, "{t3}");
}

/// An agent started 3 s after the others joins the running plant and docks.
#[test]
fn a_late_agent_joins_and_docks() {
    let dir = tmp("late");
    let sc = scenario(&dir, "near", 25.0, near);
    let out = dir.join("out");
    let mut p = Procs::start(&sc, &out, "realtime", &["--expect", "2"], &[1, 2]);
    std::thread::sleep(Duration::from_secs(3));
    p.add_agent(&sc, 3);
    let (ok, lines, agents) = p.finish(Duration::from_secs(60));
    assert!(ok, "plant: {lines:?}");
    assert!(agents.iter().all(|a| *a == Some(true)), "{agents:?}");
    let s = summary(&out);
    assert_eq!(s["docked_all"], true, "{}", s["servicers"]);
    assert_eq!(s["violations"]["servicer"], 0);
    let joined = s["transport"]["servicers"][2]["first_command_s"]
        .as_f64()
        .unwrap();
    assert!(joined > 1.5, "servicer 3 joined at {joined} s");
}

fn rss_kib(pid: u32) -> u64 {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    s.lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or(0)
}

/// 10⁵ bad messages on the servicers' keys (random bytes, truncated, oversize, wrong
/// version, wrong run, another servicer's id) leave every agent running to the end of the
/// run, are counted, and do not grow the agents' memory with the flood (4 KiB each: 400 MB
/// in all).
#[test]
fn a_flood_of_bad_messages_leaves_every_agent_running() {
    let dir = tmp("flood");
    let sc = scenario(&dir, "near", 8.0, near);
    let out = dir.join("out");
    let p = Procs::start(&sc, &out, "realtime", &[], &[1, 2, 3]);
    std::thread::sleep(Duration::from_millis(1500));
    let rss0: Vec<u64> = (1..=3).map(|id| rss_kib(p.pid(id))).collect();
    let session = rvdock_node::transport::open(&rvdock_node::transport::Endpoints {
        listen: vec!["tcp/127.0.0.1:0".into()],
        connect: p.plant.locators.clone(),
        config_file: None,
    })
    .unwrap();
    use zenoh::Wait as _;
    let good = {
        let m = rvdock_node::wire::StateMsg {
            v: wire::SCHEMA_VERSION,
            run: p.run.clone(),
            id: 2,
            tick: 0,
            t_s: 0.0,
            nav: wire::WireNav::Measured,
            state: None,
        };
        wire::encode(&m)
    };
    let wrong_version = {
        let mut m: rvdock_node::wire::StateMsg = wire::decode(&good, &p.run, Some(2)).unwrap();
        m.v = 99;
        wire::encode(&m)
    };
    let wrong_run = {
        let mut m: rvdock_node::wire::StateMsg = wire::decode(&good, &p.run, Some(2)).unwrap();
        m.run = "other".into();
        wire::encode(&m)
    };
    let mut seed = 0x1234_5678_9abc_def0_u64;
    let mut noise = |n: usize| -> Vec<u8> {
        (0..n)
            .map(|_| {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                seed as u8
            })
            .collect()
    };
    let n = 100_000;
    let t0 = Instant::now();
    let mut sent = 0;
    let mut peak = [0u64; 3];
    for k in 0..n {
        let id = (k % 3) as u32 + 1;
        let (topic, payload) = match (k / 3) % 6 {
            0 => (Topic::Meas, noise(4096)),
            1 => (Topic::Meas, {
                let mut b = good.clone();
                b.truncate(b.len() / 2);
                b.extend(noise(4000));
                b
            }),
            2 => (Topic::Meas, vec![0xA5; wire::MAX_MESSAGE_BYTES + 1]),
            3 => (Topic::State, wrong_version.clone()),
            4 => (Topic::State, wrong_run.clone()),
            // Another servicer's id (2) on servicer `id`'s key (1 or 3); on 2's own key a
            // measurement body that is not one.
            _ => (
                if id == 2 { Topic::Meas } else { Topic::State },
                good.clone(),
            ),
        };
        let key = wire::key(&p.run, id, topic);
        if session.put(key, payload).wait().is_ok() {
            sent += 1;
        }
        if k % 10_000 == 0 {
            for (j, pk) in peak.iter_mut().enumerate() {
                *pk = (*pk).max(rss_kib(p.pid(j as u32 + 1)));
            }
        }
    }
    let flood_s = t0.elapsed().as_secs_f64();
    for (j, pk) in peak.iter_mut().enumerate() {
        *pk = (*pk).max(rss_kib(p.pid(j as u32 + 1)));
    }
    let _ = session.close().wait();
    let (ok, lines, agents) = p.finish(Duration::from_secs(60));
    assert!(ok, "plant: {lines:?}");
    assert!(agents.iter().all(|a| *a == Some(true)), "{agents:?}");
    let s = summary(&out);
    let mut rejected = 0;
    for (j, v) in s["transport"]["servicers"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
    {
        let r = &v["node"]["rejected"];
        let total: u64 = ["oversize", "malformed", "version", "wrong_run", "wrong_id"]
            .iter()
            .map(|k| r[k].as_u64().unwrap())
            .sum();
        rejected += total;
        let growth_mib = peak[j].saturating_sub(rss0[j]) as f64 / 1024.0;
        eprintln!(
            "servicer {}: rejected {total} ({r}), meas gaps {}, RSS {} → peak {} KiB (+{growth_mib:.1} MiB)",
            j + 1,
            v["node"]["meas_gaps"],
            rss0[j],
            peak[j]
        );
        assert!(total > 0, "servicer {} rejected nothing", j + 1);
        assert!(growth_mib < 64.0, "servicer {}: +{growth_mib} MiB", j + 1);
    }
    // A state message reaches the two agents whose key it is not on; a measurement one.
    eprintln!("flood: {sent} of {n} messages put in {flood_s:.1} s; {rejected} rejections counted by the agents (a bad state message counts at both of its receivers; the rest were overwritten in the bounded queues)");
    assert_eq!(sent, n);
    // The run went on: no servicer fell silent for good, and each kept commanding. How many
    // of the 800 ticks got their command in time under the flood depends on the machine's
    // load (585 on a loaded 2-core machine, with 368 deadline misses), which is a figure
    // of the machine rather than of the agents' robustness, so this asks for half.
    for v in s["transport"]["servicers"].as_array().unwrap() {
        assert!(v["silent_from_s"].is_null(), "{v}");
        assert!(v["commands_applied"].as_u64().unwrap() > 400, "{v}");
    }
}

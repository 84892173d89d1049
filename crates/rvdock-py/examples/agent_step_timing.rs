//! The cost of one agent step in Rust, for comparison with the same step called from Python
//! (`python/bench/agent_step.py`).
//!
//! Servicer 1 of the paper scenario alone (no obstacles, circular orbit, CW truth: the
//! scenario of `python/examples/agent_in_cw_plant.py`), flown on rvdock's own plant for the
//! scenario's 40 s. Each agent call is timed on its own: `sense` (the plant's measurement is
//! taken outside the timer), `plan` at every MPC tick, `command` and `applied`. Prints the
//! median and the mean of each (µs).
//!
//! ```sh
//! cargo run --release -p rvdock-py --example agent_step_timing
//! ```

use std::time::Instant;

use rvdock::agent::Agent;
use rvdock::plant::Plant;
use rvdock::scenario::{Scenario, TruthKind};
use rvdock::sim::EventLog;

fn summary(name: &str, mut v: Vec<f64>) {
    v.sort_by(f64::total_cmp);
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    println!(
        "{name:>8}: median {:7.2} µs  mean {:7.2} µs  ({} calls)",
        v[v.len() / 2],
        mean,
        v.len()
    );
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut file = Scenario::paper().file;
    file.servicers.truncate(1);
    file.obstacles.clear();
    file.sim.truth = TruthKind::Cw;
    file.orbit.eccentricity = 0.0;
    let sc = Scenario::from_parsed(file, std::path::Path::new("<agent_step_timing>"))?;
    let mut plant = Plant::new(&sc)?;
    let mut agent = Agent::new(sc.agent_config(0)?)?;
    let mut log = EventLog::default();
    let dt = sc.sim.integrator_dt_s;
    let ticks = sc.sim.mpc_steps * sc.sim.substeps;
    let us = |t0: Instant| t0.elapsed().as_secs_f64() * 1e6;
    let (mut sense, mut plan, mut command, mut applied) = (vec![], vec![], vec![], vec![]);
    for k in 0..=ticks {
        let t = k as f64 * dt;
        let m = plant.measure(0, t, &mut log);
        let t0 = Instant::now();
        agent.sense(t, &m);
        sense.push(us(t0));
        if k % sc.sim.substeps == 0 {
            let t0 = Instant::now();
            agent.plan(t, &[]);
            plan.push(us(t0));
        }
        let t0 = Instant::now();
        let c = agent.command();
        command.push(us(t0));
        let a = plant.actuate(0, t, &c.force_body_n, &c.torque_body_nm, Some(&mut log));
        let t0 = Instant::now();
        agent.applied(&a.force_saturated_n, &a.torque_saturated_nm, dt);
        applied.push(us(t0));
        if k < ticks {
            plant.step(&[a.force_n], &[a.torque_nm], dt);
        }
    }
    println!("Rust agent calls, {} control ticks:", ticks + 1);
    summary("sense", sense);
    summary("plan", plan);
    summary("command", command);
    summary("applied", applied);
    Ok(())
}

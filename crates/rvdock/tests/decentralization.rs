//! The decentralization boundary (`docs/design.md`, § The decentralization boundary): a
//! servicer's decision is a function of its own configuration and the sequence of
//! measurements and neighbour messages it received — nothing else.
//!
//! One recording serves all tests: the full 3-servicer closed loop of the paper scenario
//! ([`Simulation`]) for 3 s (31 MPC steps), with what servicer 1 received at every MPC tick
//! (its measurements, its neighbours' messages) and what it decided (held correction and full
//! plan).
//!
//! * (a) Determinism: two agents built identically and fed the recorded observations (the
//!   first 1.5 s) decide bit for bit the same, at every step.
//! * (b) Isolation: a fresh agent for servicer 1, alone in the process (no other agent, no
//!   truth), replaying the recorded observations reproduces the closed-loop decisions bit for
//!   bit. In the closed loop the other agents and their plans existed; since the replay
//!   without them is identical, none of that reached servicer 1.
//! * (c) The boundary is live: moving servicer 2's message next to servicer 1 (1.2 r_CAS behind
//!   it on its line to the target) changes the decision by > 1e-2 m/s², while the untouched
//!   message reproduces the recording. (The same placement *in front* does not change it: a
//!   neighbour is predicted with U = 0, whose inner loop pulls it toward its port far harder
//!   than `f_max` allows, so it is predicted to pull away. The test prints both.)

use std::sync::OnceLock;

use nalgebra::DVector;
use rvdock::agent::{Agent, Measurements};
use rvdock::control::model::Input6;
use rvdock::control::{MpcStatus, NeighbourState, OwnState};
use rvdock::scenario::Scenario;
use rvdock::sim::{Monitor, Simulation};

/// Servicer 1's side of one MPC step.
#[derive(Debug, Clone)]
struct Recorded {
    time_s: f64,
    measurements: Measurements,
    neighbours: Vec<Option<NeighbourState>>,
    correction: Input6,
    plan: DVector<f64>,
    holding_radius_m: f64,
}

impl Recorded {
    fn own(&self) -> OwnState {
        self.measurements
            .solution()
            .expect("a complete measurement")
            .0
    }
}

struct Recording {
    sc: Scenario,
    steps: Vec<Recorded>,
}

const STEPS: usize = 30;

/// Records what servicer 1 received and decided at every MPC tick.
struct FlightRecorder(Vec<Recorded>);

impl Monitor for FlightRecorder {
    fn on_sample(&mut self, sim: &Simulation) {
        let a = sim.agent(0).expect("in-process agents");
        assert_eq!(
            sim.report(0).outcome.map(|o| o.status),
            Some(MpcStatus::Solved)
        );
        self.0.push(Recorded {
            time_s: sim.time_s(),
            measurements: *sim.measurements(0),
            neighbours: sim.inbox(0).to_vec(),
            correction: a.correction(),
            plan: a.mpc().last_solution().clone(),
            holding_radius_m: a.holding_radius_m(),
        });
    }
}

/// The full closed loop of the paper scenario for `STEPS` MPC steps, recording servicer 1.
fn record() -> Recording {
    let mut sc = Scenario::paper();
    sc.sim.mpc_steps = STEPS;
    let mut sim = Simulation::new(&sc).unwrap();
    let mut rec = FlightRecorder(Vec::new());
    sim.run_to_end(&mut rec);
    assert_eq!(rec.0.len(), STEPS + 1);
    Recording { sc, steps: rec.0 }
}

fn recording() -> &'static Recording {
    static R: OnceLock<Recording> = OnceLock::new();
    R.get_or_init(record)
}

/// A fresh agent for servicer 1, from the scenario's a-priori data only.
fn fresh_agent(rec: &Recording) -> Agent {
    Agent::new(rec.sc.agent_config(0).unwrap()).unwrap()
}

fn feed(agent: &mut Agent, r: &Recorded, neighbours: &[Option<NeighbourState>]) {
    agent.sense(r.time_s, &r.measurements);
    let out = agent.plan(r.time_s, neighbours);
    assert_eq!(
        out.outcome.map(|o| o.status),
        Some(MpcStatus::Solved),
        "t = {}",
        r.time_s
    );
}

fn bits(v: impl IntoIterator<Item = f64>) -> Vec<u64> {
    v.into_iter().map(f64::to_bits).collect()
}

#[test]
fn same_observations_give_bit_identical_decisions() {
    let rec = recording();
    let mut a = fresh_agent(rec);
    let mut b = fresh_agent(rec);
    for r in &rec.steps[..=15] {
        feed(&mut a, r, &r.neighbours);
        feed(&mut b, r, &r.neighbours);
        assert_eq!(
            bits(a.correction().iter().copied()),
            bits(b.correction().iter().copied()),
            "t = {}",
            r.time_s
        );
        assert_eq!(
            bits(a.mpc().last_solution().iter().copied()),
            bits(b.mpc().last_solution().iter().copied()),
            "t = {}",
            r.time_s
        );
        assert_eq!(
            a.holding_radius_m().to_bits(),
            b.holding_radius_m().to_bits()
        );
    }
}

#[test]
fn replay_alone_reproduces_the_closed_loop_decisions() {
    let rec = recording();
    // Servicer 1 alone: no other agent, no truth; only its configuration and its observations.
    let mut agent = fresh_agent(rec);
    let mut max_correction: f64 = 0.0;
    for r in &rec.steps {
        feed(&mut agent, r, &r.neighbours);
        assert_eq!(
            bits(agent.correction().iter().copied()),
            bits(r.correction.iter().copied()),
            "t = {}: correction differs from the closed loop",
            r.time_s
        );
        assert_eq!(
            bits(agent.mpc().last_solution().iter().copied()),
            bits(r.plan.iter().copied()),
            "t = {}: plan differs from the closed loop",
            r.time_s
        );
        assert_eq!(
            agent.holding_radius_m().to_bits(),
            r.holding_radius_m.to_bits()
        );
        max_correction = max_correction.max(r.correction.amax());
    }
    // The corrections compared were not trivially zero.
    assert!(max_correction > 0.1, "{max_correction}");
    // The comparison is sharp: servicer 3's message nudged by 1 nm at the first step already
    // changes bits of the plan.
    let r = &rec.steps[0];
    let mut nudged = r.neighbours.clone();
    if let Some(nb) = nudged[1].as_mut() {
        nb.position_m.x += 1e-9;
    }
    let mut probe = fresh_agent(rec);
    feed(&mut probe, r, &nudged);
    assert_ne!(
        bits(probe.mpc().last_solution().iter().copied()),
        bits(r.plan.iter().copied())
    );
    eprintln!(
        "{} steps replayed bit for bit; largest |U_0|∞ = {max_correction:.3}",
        rec.steps.len()
    );
}

/// Servicer 1's decision at step `at` of the recording after replaying the steps before it,
/// with neighbour slot 0 (servicer 2) replaced by `nb` (`None`: the recorded message).
fn decide_with(rec: &Recording, at: usize, nb: Option<NeighbourState>) -> Agent {
    let mut agent = fresh_agent(rec);
    for r in &rec.steps[..at] {
        feed(&mut agent, r, &r.neighbours);
    }
    let r = &rec.steps[at];
    let mut slots = r.neighbours.clone();
    if nb.is_some() {
        slots[0] = nb;
    }
    feed(&mut agent, r, &slots);
    agent
}

#[test]
fn a_neighbour_close_by_changes_the_decision() {
    let rec = recording();
    let at = 10; // t = 1.0 s
    let r = &rec.steps[at];
    let recorded = decide_with(rec, at, None);
    // The untouched message reproduces the recording.
    assert_eq!(
        bits(recorded.correction().iter().copied()),
        bits(r.correction.iter().copied())
    );
    // Servicer 2's message moved next to servicer 1 on its line to the target, at 1.2 r_CAS,
    // moving with it; its docking port is unchanged (a-priori data).
    let own = r.own();
    let toward_target = -own.position_m.normalize();
    let port = r.neighbours[0]
        .expect("servicer 2 sent a message")
        .docking_port_m;
    let r_cas = rec.sc.controller.servicer_safety_distance_m;
    let placed = |side: f64| {
        NeighbourState::new(
            own.position_m + side * 1.2 * r_cas * toward_target,
            own.velocity_mps,
            port,
        )
    };
    let mut du = [0.0; 2];
    for (slot, (name, side)) in [("in front", 1.0), ("behind", -1.0)]
        .into_iter()
        .enumerate()
    {
        let moved = decide_with(rec, at, Some(placed(side)));
        du[slot] = (recorded.correction() - moved.correction()).amax();
        eprintln!(
            "t = {:.1} s, neighbour {name} at {:.1} m: |ΔU_0|∞ = {:.3e}, |ΔU|∞ = {:.3e} \
             (|U_0|∞ = {:.3e})",
            r.time_s,
            1.2 * r_cas,
            du[slot],
            (recorded.mpc().last_solution() - moved.mpc().last_solution()).amax(),
            recorded.correction().amax()
        );
    }
    // A neighbour is predicted with U = 0, the inner loop alone, which pulls it toward its port
    // far harder than f_max allows: reported behind servicer 1, it is predicted to run into it,
    // and the decision must change materially. (Reported in front, it is predicted to pull away,
    // and the decision may stay as it was.)
    assert!(
        du[1] > 1e-2,
        "U_0 ignores a neighbour on a collision course: |ΔU_0|∞ = {:e}",
        du[1]
    );
}

//! A minimal closed loop, as `rvdock::sim::run_with` runs it (truth, measurement, agents), with
//! each MPC step and each integrator step under the caller's control. Shared by the
//! allocation test and the criterion benches (`#[path]`-included there).

#![allow(dead_code)]

use nalgebra::Vector3;
use rvdock::agent::{Observation, ServicerAgent};
use rvdock::control::{MpcOutcome, NeighbourState, OwnState, TargetView};
use rvdock::scenario::Scenario;
use rvdock::sim::measure;
use rvdock::sim::truth::{saturate, Truth};

/// Truth and agents of one scenario, and the buffers a step needs.
pub struct ClosedLoop {
    pub sc: Scenario,
    pub truth: Truth,
    pub agents: Vec<ServicerAgent>,
    /// The MPC steps taken so far.
    pub step: usize,
    slots: Vec<Option<NeighbourState>>,
    forces: Vec<Vector3<f64>>,
    torques: Vec<Vector3<f64>>,
}

impl ClosedLoop {
    /// The initial truth and agents of `sc`, each with the scenario's backend.
    pub fn new(sc: Scenario) -> Self {
        let truth = Truth::new(&sc);
        let n = truth.orbit.mean_motion_radps();
        let ns = sc.servicers.len();
        let agents = sc
            .servicers
            .iter()
            .map(|s| {
                ServicerAgent::new(s, &sc.controller, &sc.obstacles, ns - 1, n, sc.sim.mpc_dt_s)
                    .expect("the scenario's model builds")
            })
            .collect();
        Self {
            truth,
            agents,
            step: 0,
            slots: vec![None; ns.saturating_sub(1)],
            forces: vec![Vector3::zeros(); ns],
            torques: vec![Vector3::zeros(); ns],
            sc,
        }
    }

    /// Time of the current MPC step (s).
    pub fn time_s(&self) -> f64 {
        self.step as f64 * self.sc.sim.mpc_dt_s
    }

    /// What servicer `i` measures now: itself, the target, and one message per neighbour.
    pub fn observe(&self, i: usize) -> (OwnState, TargetView, Vec<Option<NeighbourState>>) {
        let mut slots = vec![None; self.agents.len().saturating_sub(1)];
        self.fill_slots(i, &mut slots);
        (
            measure::own_state(&self.truth, i),
            measure::target_view(&self.truth),
            slots,
        )
    }

    /// Servicer `i`'s neighbour messages, written into `slots` (no allocation).
    pub fn fill_slots(&self, i: usize, slots: &mut [Option<NeighbourState>]) {
        let mut k = 0;
        for (j, a) in self.agents.iter().enumerate() {
            if j != i {
                slots[k] = Some(measure::neighbour_message(
                    &self.truth,
                    j,
                    &a.docking_port_m(),
                ));
                k += 1;
            }
        }
    }

    /// One MPC step of every agent; `each(i, outcome)` sees each result.
    pub fn plan_all(&mut self, mut each: impl FnMut(usize, &MpcOutcome)) {
        let t = self.time_s();
        let view = measure::target_view(&self.truth);
        let mut slots = std::mem::take(&mut self.slots);
        for i in 0..self.agents.len() {
            self.fill_slots(i, &mut slots);
            let obs = Observation {
                time_s: t,
                own: measure::own_state(&self.truth, i),
                target: view,
                neighbours: &slots,
            };
            let out = self.agents[i].plan(&obs);
            each(i, &out);
        }
        self.slots = slots;
    }

    /// The integrator steps to the next MPC step: inner loops, saturation, truth.
    pub fn advance(&mut self) {
        let dt = self.sc.sim.integrator_dt_s;
        for _ in 0..self.sc.sim.substeps {
            let view = measure::target_view(&self.truth);
            for i in 0..self.agents.len() {
                let own = measure::own_state(&self.truth, i);
                let c = self.agents[i].command(&own, &view);
                let b = &self.truth.bodies[i];
                self.forces[i] = saturate(&c.force_body_n, b.max_force_n).0;
                self.torques[i] = saturate(&c.torque_body_nm, b.max_torque_nm).0;
            }
            self.truth.step(&self.forces, &self.torques, dt);
        }
        self.step += 1;
    }

    /// Plan and advance until the MPC step at `t_s` (s) is due.
    pub fn run_to(&mut self, t_s: f64) {
        let until = (t_s / self.sc.sim.mpc_dt_s).round() as usize;
        while self.step < until {
            self.plan_all(|_, _| {});
            self.advance();
        }
    }
}

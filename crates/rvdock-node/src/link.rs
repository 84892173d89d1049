//! The scenario's `[faults.comms]` loss and delay, acting on the state messages a servicer's
//! node receives.
//!
//! The messages cross the network whole; each receiver's node passes what arrives through
//! the link model before its agent sees it, as a network emulator at the receiver would.
//!
//! - In lockstep every receiver runs the core's [`Comms`] model on the full set of the tick's
//!   messages (it receives every neighbour's, and knows its own), with the scenario's seed:
//!   its draws are those of the in-process run, in the same order, and it keeps only its own
//!   row of the deliveries. The run is bitwise `rvdock run`.
//! - In real time the messages arrive one by one: each arriving message is lost with the
//!   scenario's probability (a SplitMix64 stream seeded with the scenario's seed and the
//!   receiver's id) and the others are held until `delay_steps` MPC periods after they were
//!   sent, in a bounded queue.

use std::collections::VecDeque;

use rvdock::control::NeighbourState;
use rvdock::plant::Comms;
use rvdock::scenario::{CommsFault, Scenario};
use rvdock::sim::EventLog;

/// The lockstep link model of one receiver: the core's [`Comms`], of which it keeps its row.
#[derive(Debug)]
pub struct LockstepLink {
    comms: Comms,
    me: usize,
    inbox: Vec<Vec<Option<NeighbourState>>>,
    /// A log nobody reads: the plant keeps the run's.
    scratch: EventLog,
}

impl LockstepLink {
    /// The link of receiver `me` (0-based) in `sc`.
    pub fn new(sc: &Scenario, me: usize) -> Self {
        let ns = sc.servicers.len();
        let end_s = sc.sim.mpc_steps as f64 * sc.sim.mpc_dt_s;
        Self {
            comms: Comms::new(ns, sc.sim.mpc_dt_s, end_s, sc.faults.comms.clone()),
            me,
            inbox: vec![vec![None; ns.saturating_sub(1)]; ns],
            scratch: EventLog::new(ns, false),
        }
    }

    /// Deliver MPC step `step`'s (time `t_s`) messages, `sent[j]` being servicer j's: what
    /// reaches this receiver, one slot per neighbour in id order.
    pub fn exchange(
        &mut self,
        step: usize,
        t_s: f64,
        sent: &[Option<NeighbourState>],
    ) -> &[Option<NeighbourState>] {
        self.comms
            .exchange(step, t_s, sent, &mut self.inbox, &mut self.scratch);
        self.scratch = EventLog::new(sent.len(), false);
        &self.inbox[self.me]
    }
}

/// SplitMix64 (Steele, Lea & Flood 2014).
#[derive(Debug, Clone)]
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The most messages a real-time link holds back at once (beyond, the oldest are dropped).
pub const MAX_HELD: usize = 1024;

/// The real-time link model of one receiver.
#[derive(Debug)]
pub struct RealtimeLink {
    fault: Option<CommsFault>,
    end_s: f64,
    mpc_dt_s: f64,
    rng: SplitMix64,
    /// (deliver at, slot, send time, message).
    held: VecDeque<(f64, usize, f64, NeighbourState)>,
    /// Per slot, the newest message delivered and not yet handed to the agent.
    ready: Vec<Option<(f64, NeighbourState)>>,
    /// Messages the model lost.
    pub lost: u64,
    /// Messages dropped because the hold queue was full.
    pub overflowed: u64,
}

impl RealtimeLink {
    /// The link of receiver `id` (1-based) in `sc`.
    pub fn new(sc: &Scenario, id: usize) -> Self {
        let fault = sc.faults.comms.clone();
        let seed = fault.as_ref().map_or(0, |c| c.seed);
        Self {
            end_s: sc.sim.mpc_steps as f64 * sc.sim.mpc_dt_s,
            mpc_dt_s: sc.sim.mpc_dt_s,
            rng: SplitMix64(seed ^ (id as u64).wrapping_mul(0xD1B5_4A32_D192_ED03)),
            fault,
            held: VecDeque::new(),
            ready: vec![None; sc.servicers.len().saturating_sub(1)],
            lost: 0,
            overflowed: 0,
        }
    }

    fn active(&self, t_s: f64) -> Option<&CommsFault> {
        self.fault
            .as_ref()
            .filter(|c| t_s >= c.start_s - 1e-9 && t_s < c.end_s.unwrap_or(self.end_s + 1.0) - 1e-9)
    }

    /// A message sent at `sent_s` (s) arrived for `slot`.
    pub fn arrive(&mut self, slot: usize, sent_s: f64, m: NeighbourState) {
        if slot >= self.ready.len() {
            return;
        }
        let (p, delay) = self
            .active(sent_s)
            .map_or((0.0, 0), |c| (c.loss_probability, c.delay_steps));
        if p > 0.0 && self.rng.next_f64() < p {
            self.lost += 1;
            return;
        }
        if delay == 0 {
            self.deliver(slot, sent_s, m);
            return;
        }
        if self.held.len() >= MAX_HELD {
            self.held.pop_front();
            self.overflowed += 1;
        }
        let at = sent_s + delay as f64 * self.mpc_dt_s;
        self.held.push_back((at, slot, sent_s, m));
    }

    fn deliver(&mut self, slot: usize, sent_s: f64, m: NeighbourState) {
        if self.ready[slot].is_none_or(|(t, _)| sent_s > t) {
            self.ready[slot] = Some((sent_s, m));
        }
    }

    /// The inbox at time `now_s` (s): per slot, the newest message delivered since the last
    /// call, aged to `now_s`.
    pub fn inbox(&mut self, now_s: f64, out: &mut [Option<NeighbourState>]) {
        let mut k = 0;
        while k < self.held.len() {
            if self.held[k].0 <= now_s + 1e-9 {
                if let Some((_, slot, sent_s, m)) = self.held.remove(k) {
                    self.deliver(slot, sent_s, m);
                }
            } else {
                k += 1;
            }
        }
        for (slot, o) in out.iter_mut().enumerate() {
            *o = self.ready[slot].take().map(|(sent_s, m)| NeighbourState {
                age_s: (now_s - sent_s).max(0.0),
                ..m
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn msg(x: f64) -> NeighbourState {
        NeighbourState::new(
            Vector3::new(x, 0.0, 0.0),
            Vector3::zeros(),
            Vector3::zeros(),
        )
    }

    #[test]
    fn the_lockstep_link_is_the_core_model_row_by_row() {
        let mut sc = rvdock::scenario::Scenario::paper();
        sc.faults.comms = Some(CommsFault {
            loss_probability: 0.4,
            delay_steps: 2,
            seed: 9,
            start_s: 0.0,
            end_s: None,
        });
        let ns = 3;
        let end_s = sc.sim.mpc_steps as f64 * sc.sim.mpc_dt_s;
        let mut core = Comms::new(ns, sc.sim.mpc_dt_s, end_s, sc.faults.comms.clone());
        let mut inbox = vec![vec![None; 2]; 3];
        let mut log = EventLog::new(3, true);
        let mut links: Vec<_> = (0..ns).map(|i| LockstepLink::new(&sc, i)).collect();
        for step in 0..50 {
            let t = step as f64 * sc.sim.mpc_dt_s;
            let sent: Vec<_> = (0..ns)
                .map(|j| (step % 7 != j).then(|| msg((10 * step + j) as f64)))
                .collect();
            core.exchange(step, t, &sent, &mut inbox, &mut log);
            for (i, l) in links.iter_mut().enumerate() {
                assert_eq!(l.exchange(step, t, &sent), &inbox[i][..]);
            }
        }
        assert!(log.counts.messages.lost > 0);
    }

    #[test]
    fn the_realtime_link_delays_and_loses_at_the_rates_asked() {
        let mut sc = rvdock::scenario::Scenario::paper();
        sc.faults.comms = Some(CommsFault {
            loss_probability: 0.25,
            delay_steps: 3,
            seed: 1,
            start_s: 0.0,
            end_s: None,
        });
        let mut l = RealtimeLink::new(&sc, 1);
        let mut out = vec![None; 2];
        let n = 4000;
        let mut got = 0;
        // Over the run's 40 s (the fault window), a message every 10 ms.
        for k in 0..n {
            let t = k as f64 * 0.01;
            l.arrive(0, t, msg(t));
            l.inbox(t, &mut out);
            if let Some(m) = out[0] {
                got += 1;
                // Delivered exactly 3 MPC periods after it was sent.
                assert!((m.age_s - 0.3).abs() < 1e-9, "{}", m.age_s);
            }
        }
        let rate = l.lost as f64 / n as f64;
        // Binomial: σ = sqrt(0.25·0.75/4000) ≈ 0.0068; 5σ.
        assert!((rate - 0.25).abs() < 0.035, "{rate}");
        // All delivered but the last 0.3 s still held.
        assert!(got as u64 + l.lost >= n as u64 - 31);
    }
}

//! The inter-servicer link: every MPC tick each servicer broadcasts its state message, and
//! every other servicer receives it, perhaps late, perhaps never.
//!
//! The nominal link ([`Comms::with_schedule`], the scenario's `[navigation] broadcast_*`)
//! carries a message every `k`-th MPC tick and delivers it `d` ticks after it was sent (the
//! latency rounded up to MPC ticks: a receiver reads at its MPC ticks). By default (`k = 1`,
//! `d = 0`) each message arrives at once (age 0). During the scenario's
//! `[faults.comms]` window each message on each link is lost with probability `p`, drawn
//! independently from one SplitMix64 generator seeded with `faults.comms.seed` in a fixed order
//! (MPC tick, then receiver, then sender), and the others are delivered `delay_steps` MPC ticks
//! after they were sent (on top of the nominal `d`); a receiver gets the newest message that
//! has arrived on each link, with its age. A run is therefore reproducible.

use std::collections::VecDeque;

use crate::control::NeighbourState;
use crate::scenario::CommsFault;
use crate::sim::{EventKind, EventLog};

/// SplitMix64 (Steele, Lea & Flood 2014): small, fast, and good enough for loss draws.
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

/// The link between every pair of servicers.
#[derive(Debug, Clone)]
pub struct Comms {
    servicers: usize,
    mpc_dt_s: f64,
    end_s: f64,
    fault: Option<CommsFault>,
    rng: SplitMix64,
    /// Per link `i * n + j` (receiver i, sender j): (deliver tick, send tick, message).
    links: Vec<VecDeque<(usize, usize, NeighbourState)>>,
    active_was: bool,
    /// A message goes out every this many MPC ticks.
    every: usize,
    /// Nominal delivery delay (MPC ticks).
    delay: usize,
}

impl Comms {
    /// The link of `servicers` servicers with MPC period `mpc_dt_s` over a run ending at
    /// `end_s`, with an optional loss and delay model.
    pub fn new(servicers: usize, mpc_dt_s: f64, end_s: f64, fault: Option<CommsFault>) -> Self {
        Self {
            servicers,
            mpc_dt_s,
            end_s,
            rng: SplitMix64(fault.as_ref().map_or(0, |c| c.seed)),
            fault,
            links: (0..servicers * servicers)
                .map(|_| VecDeque::new())
                .collect(),
            active_was: false,
            every: 1,
            delay: 0,
        }
    }

    /// Send every `every ≥ 1` MPC ticks and deliver `delay` ticks later (the nominal link).
    pub fn with_schedule(mut self, every: usize, delay: usize) -> Self {
        self.every = every.max(1);
        self.delay = delay;
        for link in &mut self.links {
            link.reserve(delay + 1);
        }
        self
    }

    /// Whether the loss and delay model acts at `t_s`.
    pub fn faulty(&self, t_s: f64) -> bool {
        self.active(t_s).is_some()
    }

    fn active(&self, t_s: f64) -> Option<&CommsFault> {
        self.fault
            .as_ref()
            .filter(|c| t_s >= c.start_s - 1e-9 && t_s < c.end_s.unwrap_or(self.end_s + 1.0) - 1e-9)
    }

    /// Deliver MPC tick `step`'s (time `t_s`) messages: `sent[j]` is servicer j's (`None`: it
    /// sent nothing); `inbox[i]` receives, in slot order (the other servicers by id), what
    /// arrived at `i` (`None`: nothing).
    pub fn exchange(
        &mut self,
        step: usize,
        t_s: f64,
        sent: &[Option<NeighbourState>],
        inbox: &mut [Vec<Option<NeighbourState>>],
        log: &mut EventLog,
    ) {
        let ns = self.servicers;
        let active = self.active(t_s).cloned();
        let (p, delay) = active
            .as_ref()
            .map_or((0.0, 0), |c| (c.loss_probability, c.delay_steps));
        let is_active = active.is_some();
        let sends = step % self.every == 0;
        // Messages still in flight when the fault ends are dropped (as they are without a
        // nominal delay, where every link is cleared outside the fault).
        let ended = self.active_was && !is_active;
        if is_active != self.active_was {
            let detail = if is_active {
                format!(
                    "neighbour messages lost with probability {p}, delayed by {delay} MPC steps ({} s)",
                    delay as f64 * self.mpc_dt_s
                )
            } else {
                "neighbour messages nominal again".to_owned()
            };
            let kind = if is_active {
                EventKind::CommsFaultStart
            } else {
                EventKind::CommsFaultEnd
            };
            log.push(t_s, 0, kind, detail);
            self.active_was = is_active;
        }
        for i in 0..ns {
            let mut k = 0;
            for j in 0..ns {
                if j == i {
                    continue;
                }
                let link = &mut self.links[i * ns + j];
                let msg = if sends { sent[j] } else { None };
                if ended {
                    link.clear();
                }
                if !is_active && self.delay == 0 {
                    link.clear();
                    inbox[i][k] = msg;
                } else {
                    if let Some(m) = msg {
                        if !is_active {
                            link.push_back((step + self.delay, step, m));
                        } else {
                            log.counts.messages.sent += 1;
                            if self.rng.next_f64() < p {
                                log.counts.messages.lost += 1;
                            } else {
                                log.counts.messages.delivered += 1;
                                link.push_back((step + self.delay + delay, step, m));
                            }
                        }
                    }
                    let mut newest = None;
                    while link.front().is_some_and(|(d, _, _)| *d <= step) {
                        newest = link.pop_front();
                    }
                    inbox[i][k] = newest.map(|(_, s, m)| NeighbourState {
                        age_s: (step - s) as f64 * self.mpc_dt_s,
                        ..m
                    });
                }
                k += 1;
            }
        }
    }
}

//! The sensor chain: the only path from the truth to a servicer's flight software.
//!
//! Assumption 1 of the paper: relative position and velocity of the target and of the other
//! servicers are available from on-board navigation. The chain delivers it in one of two
//! forms, after the scenario's `[navigation] filter`:
//!
//! - **`none`: the complete navigation solution** every integrator step (below);
//! - **`kalman`: raw sensors** at their own rates ([`SensorSchedule`]): the relative
//!   navigation (`r`, `ṙ` in LVLH), the gyro (`ω`), the star tracker (`R`) and the target pose
//!   sensor (`R_d`), each with the white noise of the solution below at its own rate (the
//!   same `σ`: `σ_r`, `σ_v` on the relative navigation, `σ_φ` on the star tracker and the
//!   pose, `σ_ω` on the gyro), each taken `latency` before it arrives (the measurement waits
//!   in a bounded queue), and the exact LVLH frame every tick. A sensor samples the truth at
//!   the ticks that are whole multiples of its period; the draws of one tick are made
//!   servicer by servicer in the order relative (`n_r`, `n_v`), gyro, star tracker, pose, for
//!   the sensors that sample then. A fault window acts on what arrives during it.
//!
//! [`SensorChain::measure`] builds the complete solution of servicer `i` at one instant in
//! three stages:
//!
//! 1. **exact** ([`exact_own_state`], [`exact_target_view`]): the truth as a servicer's
//!    navigation would report it;
//! 2. **noise** (optional, [`NavigationNoise`]): zero-mean white Gaussian noise, independent
//!    per axis, per servicer and per instant,
//!
//!    ```text
//!      r̃ = r + σ_r n₁      ṽ = v + σ_v n₂      R̃ = R exp((σ_φ n₃)^×)      ω̃ = ω + σ_ω n₄     (own)
//!      R̃_d = R_d exp((σ_φ n₅)^×)               ω̃_d = ω_d + σ_ω n₆                          (target)
//!    ```
//!
//!    with `nₖ ~ N(0, I₃)`. Each servicer measures the target on its own (independent `n₅, n₆`).
//!    `ω̇_d` and the LVLH frame are not perturbed. One sample is drawn per integrator step
//!    ([`SensorChain::refresh`]); every read at the same instant returns the same sample. The
//!    stream is a PCG-64 seeded by the caller, and the draws are made in a fixed order
//!    (servicer by servicer: own `n₁…n₄`, then target `n₅, n₆`), so a seed gives the same
//!    noise on any machine and thread count;
//! 3. **faults** (the scenario's `[[faults.navigation]]`): during a fault window the servicer's
//!    navigation delivers nothing (`dropout`) or a measurement full of NaN (`nan`). The
//!    servicer is not told; its [navigation guard](crate::agent::nav) notices.
//!
//! A neighbour's message is not a measurement: each servicer broadcasts its own navigation
//! estimate ([`crate::agent::Agent::state_message`]), so a receiver sees the sender's
//! navigation error.

use std::collections::VecDeque;

use nalgebra::{Rotation3, Vector3};
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;

use super::truth::Truth;
use crate::agent::Measurements;
use crate::control::{NeighbourState, OwnState, TargetView};
use crate::math::so3;
use crate::scenario::{NavFaultMode, NavigationFault};
use crate::sim::{EventKind, EventLog};

/// 1-σ of the navigation noise, per axis.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NavigationNoise {
    /// Relative position (m).
    pub position_m: f64,
    /// Relative velocity (m/s).
    pub velocity_mps: f64,
    /// Attitude, own and target (rad).
    pub attitude_rad: f64,
    /// Body rate, own and target (rad/s).
    pub angular_velocity_radps: f64,
}

impl NavigationNoise {
    /// Every σ is 0.
    pub fn is_zero(&self) -> bool {
        self.position_m == 0.0
            && self.velocity_mps == 0.0
            && self.attitude_rad == 0.0
            && self.angular_velocity_radps == 0.0
    }
}

/// Servicer `i`'s exact measurement of itself (0-based index).
pub fn exact_own_state(truth: &Truth, i: usize) -> OwnState {
    let (r, v) = truth.translation[i].lvlh(&truth.orbit);
    let a = &truth.attitude[i];
    OwnState {
        position_m: r,
        velocity_mps: v,
        attitude: a.r,
        angular_velocity_radps: a.omega_radps,
    }
}

/// The exact target and LVLH frame.
pub fn exact_target_view(truth: &Truth) -> TargetView {
    TargetView {
        attitude: truth.target.state.r,
        angular_velocity_radps: truth.target.state.omega_radps,
        angular_acceleration_radps2: truth.target.omega_dot_radps2(),
        lvlh: truth.orbit.lvlh(),
    }
}

/// The state message servicer `j` would broadcast with exact navigation: its relative position
/// and velocity and its port `port_m` (tests and tools; in a run each agent broadcasts its own
/// estimate).
pub fn exact_state_message(truth: &Truth, j: usize, port_m: &Vector3<f64>) -> NeighbourState {
    let own = exact_own_state(truth, j);
    NeighbourState::new(own.position_m, own.velocity_mps, *port_m)
}

/// The noisy samples of the current instant.
#[derive(Debug, Clone)]
struct Noisy {
    noise: NavigationNoise,
    rng: Pcg64,
    own: Vec<OwnState>,
    target: Vec<TargetView>,
}

fn normal3(rng: &mut Pcg64, sigma: f64) -> Vector3<f64> {
    let n: [f64; 3] = std::array::from_fn(|_| StandardNormal.sample(rng));
    Vector3::from(n) * sigma
}

impl Noisy {
    fn refresh(&mut self, truth: &Truth) {
        let ns = truth.bodies.len();
        let view = exact_target_view(truth);
        let s = self.noise;
        self.own.clear();
        self.target.clear();
        for i in 0..ns {
            let mut own = exact_own_state(truth, i);
            own.position_m += normal3(&mut self.rng, s.position_m);
            own.velocity_mps += normal3(&mut self.rng, s.velocity_mps);
            own.attitude *= so3::exp(&normal3(&mut self.rng, s.attitude_rad));
            own.angular_velocity_radps += normal3(&mut self.rng, s.angular_velocity_radps);
            let mut v = view;
            v.attitude *= so3::exp(&normal3(&mut self.rng, s.attitude_rad));
            v.angular_velocity_radps += normal3(&mut self.rng, s.angular_velocity_radps);
            self.own.push(own);
            self.target.push(v);
        }
    }
}

/// When the raw sensors sample and deliver (`filter = "kalman"`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorSchedule {
    /// The integrator step (s): one tick.
    pub dt_s: f64,
    /// Per sensor (relative navigation, gyro, star tracker, target pose): its period and its
    /// latency, in ticks (period ≥ 1).
    pub steps: [(usize, usize); 4],
}

/// One raw reading.
#[derive(Debug, Clone, Copy)]
enum Reading {
    Relative(Vector3<f64>, Vector3<f64>),
    Gyro(Vector3<f64>),
    StarTracker(Rotation3<f64>),
    TargetPose(Rotation3<f64>),
}

/// A reading in flight: taken at `taken`, delivered from tick `due` on.
#[derive(Debug, Clone, Copy)]
struct InFlight {
    taken: u64,
    due: u64,
    reading: Reading,
}

/// The raw sensors of every servicer.
#[derive(Debug, Clone)]
struct Raw {
    schedule: SensorSchedule,
    noise: NavigationNoise,
    rng: Option<Pcg64>,
    /// The tick of the next refresh.
    tick: u64,
    /// Per servicer and sensor, the readings in flight (oldest first).
    queues: Vec<[VecDeque<InFlight>; 4]>,
}

impl Raw {
    fn new(servicers: usize, schedule: SensorSchedule) -> Self {
        let queue = |k: usize| {
            let (period, latency) = schedule.steps[k];
            VecDeque::with_capacity(latency / period.max(1) + 3)
        };
        Self {
            schedule,
            noise: NavigationNoise::default(),
            rng: None,
            tick: 0,
            queues: (0..servicers).map(|_| std::array::from_fn(queue)).collect(),
        }
    }

    fn refresh(&mut self, truth: &Truth) {
        let k = self.tick;
        let view = exact_target_view(truth);
        let s = self.noise;
        for i in 0..self.queues.len() {
            for sensor in 0..4 {
                let (period, latency) = self.schedule.steps[sensor];
                if k % period as u64 != 0 {
                    continue;
                }
                let mut draw = |sigma: f64| match self.rng.as_mut() {
                    Some(rng) => normal3(rng, sigma),
                    None => Vector3::zeros(),
                };
                let reading = match sensor {
                    0 => {
                        let (r, v) = truth.translation[i].lvlh(&truth.orbit);
                        let nr = draw(s.position_m);
                        let nv = draw(s.velocity_mps);
                        Reading::Relative(r + nr, v + nv)
                    }
                    1 => Reading::Gyro(
                        truth.attitude[i].omega_radps + draw(s.angular_velocity_radps),
                    ),
                    2 => {
                        Reading::StarTracker(truth.attitude[i].r * so3::exp(&draw(s.attitude_rad)))
                    }
                    _ => Reading::TargetPose(view.attitude * so3::exp(&draw(s.attitude_rad))),
                };
                let q = &mut self.queues[i][sensor];
                q.push_back(InFlight {
                    taken: k,
                    due: k + latency as u64,
                    reading,
                });
                // A reading superseded by a newer one that is also due is never delivered.
                while q.len() >= 2 && q[1].due <= k {
                    q.pop_front();
                }
            }
        }
        self.tick += 1;
    }

    /// What servicer `i`'s sensors deliver at `t_s`: the newest due reading of each.
    fn deliver(&mut self, truth: &Truth, i: usize, t_s: f64) -> Measurements {
        let now = (t_s / self.schedule.dt_s).round().max(0.0) as u64;
        let dt = self.schedule.dt_s;
        let mut m = Measurements {
            lvlh: Some(truth.orbit.lvlh()),
            ..Measurements::default()
        };
        for q in self.queues[i].iter_mut() {
            let mut newest = None;
            while q.front().is_some_and(|r| r.due <= now) {
                newest = q.pop_front();
            }
            let Some(r) = newest else {
                continue;
            };
            let age = Some(now.saturating_sub(r.taken) as f64 * dt);
            match r.reading {
                Reading::Relative(p, v) => {
                    m.position_m = Some(p);
                    m.velocity_mps = Some(v);
                    m.relative_age_s = age;
                }
                Reading::Gyro(w) => {
                    m.angular_velocity_radps = Some(w);
                    m.angular_velocity_age_s = age;
                }
                Reading::StarTracker(a) => {
                    m.attitude = Some(a);
                    m.attitude_age_s = age;
                }
                Reading::TargetPose(a) => {
                    m.target_attitude = Some(a);
                    m.target_attitude_age_s = age;
                }
            }
        }
        m
    }
}

/// The sensors of every servicer: exact, optionally noisy, and the navigation faults.
#[derive(Debug, Clone)]
pub struct SensorChain {
    noisy: Option<Noisy>,
    raw: Option<Raw>,
    faults: Vec<NavigationFault>,
    /// Per servicer, the fault mode of the last measurement (for the event log).
    mode_was: Vec<Option<NavFaultMode>>,
}

impl SensorChain {
    /// Exact sensors for `servicers` servicers, with the scenario's navigation faults.
    pub fn exact(servicers: usize, faults: Vec<NavigationFault>) -> Self {
        Self {
            noisy: None,
            raw: None,
            faults,
            mode_was: vec![None; servicers],
        }
    }

    /// Deliver raw sensors on `schedule` instead of the complete solution (call before
    /// [`SensorChain::with_noise`]).
    pub fn with_schedule(mut self, schedule: SensorSchedule) -> Self {
        self.raw = Some(Raw::new(self.mode_was.len(), schedule));
        self
    }

    /// Add white noise of `noise` drawn from `rng` (nothing when every σ is 0).
    pub fn with_noise(mut self, noise: NavigationNoise, rng: Pcg64) -> Self {
        if let Some(raw) = self.raw.as_mut() {
            if !noise.is_zero() {
                raw.noise = noise;
                raw.rng = Some(rng);
            }
        } else if !noise.is_zero() {
            self.noisy = Some(Noisy {
                noise,
                rng,
                own: Vec::new(),
                target: Vec::new(),
            });
        }
        self
    }

    /// Take a new noise sample of the current truth, or let the raw sensors sample it (once
    /// at the start and after every integrator step).
    pub fn refresh(&mut self, truth: &Truth) {
        if let Some(n) = self.noisy.as_mut() {
            n.refresh(truth);
        }
        if let Some(r) = self.raw.as_mut() {
            r.refresh(truth);
        }
    }

    /// Servicer `i`'s own state and target view before the fault stage.
    pub fn sample(&self, truth: &Truth, i: usize) -> (OwnState, TargetView) {
        match &self.noisy {
            Some(n) => (n.own[i], n.target[i]),
            None => (exact_own_state(truth, i), exact_target_view(truth)),
        }
    }

    /// The navigation fault acting on servicer `i` (0-based) at `t_s`, if any.
    pub fn fault(&self, i: usize, t_s: f64) -> Option<NavFaultMode> {
        self.faults
            .iter()
            .find(|n| n.servicer == i + 1 && t_s >= n.start_s - 1e-9 && t_s < n.end_s - 1e-9)
            .map(|n| n.mode)
    }

    /// What servicer `i`'s sensors deliver at `t_s`; a fault's start and end go to `log`.
    pub fn measure(
        &mut self,
        truth: &Truth,
        i: usize,
        t_s: f64,
        log: &mut EventLog,
    ) -> Measurements {
        let mode = self.fault(i, t_s);
        if mode != self.mode_was[i] {
            let (kind, detail) = match mode {
                Some(NavFaultMode::Dropout) => (EventKind::NavFaultStart, "navigation dropout"),
                Some(NavFaultMode::Nan) => (
                    EventKind::NavFaultStart,
                    "navigation delivers NaN measurements",
                ),
                None => (EventKind::NavFaultEnd, "navigation back"),
            };
            log.push(t_s, i + 1, kind, detail.to_owned());
            self.mode_was[i] = mode;
        }
        if let Some(raw) = self.raw.as_mut() {
            let m = raw.deliver(truth, i, t_s);
            return match mode {
                None => m,
                // The orbit knowledge goes on; the servicer's own sensors are silent.
                Some(NavFaultMode::Dropout) => Measurements {
                    lvlh: m.lvlh,
                    ..Measurements::default()
                },
                Some(NavFaultMode::Nan) => nan_raw(&m),
            };
        }
        let (own, view) = self.sample(truth, i);
        match mode {
            None => Measurements::complete(&own, &view),
            Some(NavFaultMode::Dropout) => Measurements::none(),
            Some(NavFaultMode::Nan) => nan_measurement(&view),
        }
    }
}

/// Raw measurements corrupted: every reading that arrived is NaN (the LVLH frame stays).
fn nan_raw(m: &Measurements) -> Measurements {
    let nan3 = Vector3::from_element(f64::NAN);
    let nan_r = Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_element(f64::NAN));
    Measurements {
        position_m: m.position_m.map(|_| nan3),
        velocity_mps: m.velocity_mps.map(|_| nan3),
        attitude: m.attitude.map(|_| nan_r),
        angular_velocity_radps: m.angular_velocity_radps.map(|_| nan3),
        target_attitude: m.target_attitude.map(|_| nan_r),
        ..*m
    }
}

/// The measurement of a corrupted navigation solution: every own-state number and the target's
/// attitude and rate NaN (the target's angular acceleration and the LVLH frame, which come
/// from the orbit and the target model, stay as they are).
fn nan_measurement(view: &TargetView) -> Measurements {
    let nan3 = Vector3::from_element(f64::NAN);
    let nan_r = Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_element(f64::NAN));
    let own = OwnState {
        position_m: nan3,
        velocity_mps: nan3,
        attitude: nan_r,
        angular_velocity_radps: nan3,
    };
    let view = TargetView {
        attitude: nan_r,
        angular_velocity_radps: nan3,
        ..*view
    };
    Measurements::complete(&own, &view)
}

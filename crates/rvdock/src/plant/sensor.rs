//! The sensor chain: the only path from the truth to a servicer's flight software.
//!
//! Assumption 1 of the paper: relative position and velocity of the target and of the other
//! servicers are available from on-board navigation. [`SensorChain::measure`] builds what
//! servicer `i` measures at one instant in three stages:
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

/// The sensors of every servicer: exact, optionally noisy, and the navigation faults.
#[derive(Debug, Clone)]
pub struct SensorChain {
    noisy: Option<Noisy>,
    faults: Vec<NavigationFault>,
    /// Per servicer, the fault mode of the last measurement (for the event log).
    mode_was: Vec<Option<NavFaultMode>>,
}

impl SensorChain {
    /// Exact sensors for `servicers` servicers, with the scenario's navigation faults.
    pub fn exact(servicers: usize, faults: Vec<NavigationFault>) -> Self {
        Self {
            noisy: None,
            faults,
            mode_was: vec![None; servicers],
        }
    }

    /// Add white noise of `noise` drawn from `rng` (nothing when every σ is 0).
    pub fn with_noise(mut self, noise: NavigationNoise, rng: Pcg64) -> Self {
        if !noise.is_zero() {
            self.noisy = Some(Noisy {
                noise,
                rng,
                own: Vec::new(),
                target: Vec::new(),
            });
        }
        self
    }

    /// Take a new noise sample of the current truth (after every integrator step).
    pub fn refresh(&mut self, truth: &Truth) {
        if let Some(n) = self.noisy.as_mut() {
            n.refresh(truth);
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
        let (own, view) = self.sample(truth, i);
        match mode {
            None => Measurements::complete(&own, &view),
            Some(NavFaultMode::Dropout) => Measurements::none(),
            Some(NavFaultMode::Nan) => nan_measurement(&view),
        }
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

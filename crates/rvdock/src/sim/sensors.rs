//! Navigation noise: what the servicers measure when their sensors are not perfect.
//!
//! [`Sensors`] wraps the noise-free functions of [`super::measure`] (still the only path from
//! the truth to a controller) and adds zero-mean white Gaussian noise, independent per axis,
//! per servicer and per instant:
//!
//! ```text
//!   r̃ = r + σ_r n₁      ṽ = v + σ_v n₂      R̃ = R exp((σ_φ n₃)^×)      ω̃ = ω + σ_ω n₄     (own)
//!   R̃_d = R_d exp((σ_φ n₅)^×)               ω̃_d = ω_d + σ_ω n₆                          (target)
//! ```
//!
//! with `nₖ ~ N(0, I₃)`. Each servicer measures the target on its own (independent `n₅, n₆`).
//! A neighbour message carries the sender's own measured position and velocity (`r̃_j, ṽ_j`), so
//! the receiver sees the sender's navigation error. `ω̇_d` and the LVLH frame are not perturbed.
//!
//! One sample is drawn per integrator step ([`Sensors::refresh`]); every read at the same
//! instant returns the same sample, so the MPC and the first inner-loop step of a period see
//! the same measurement. The stream is a PCG-64 (`rand_pcg::Pcg64`) seeded by the caller, and
//! the draws are made in a fixed order (servicer by servicer: own `n₁…n₄`, then target
//! `n₅, n₆`), so a seed gives the same noise on any machine and thread count.

use nalgebra::Vector3;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;

use super::measure;
use super::truth::Truth;
use crate::control::{NeighbourState, OwnState, TargetView};
use crate::math::so3;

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

/// Noisy sensors of every servicer, with the current sample.
#[derive(Debug, Clone)]
pub struct Sensors {
    noise: NavigationNoise,
    rng: Pcg64,
    own: Vec<OwnState>,
    target: Vec<TargetView>,
}

fn normal3(rng: &mut Pcg64, sigma: f64) -> Vector3<f64> {
    let n: [f64; 3] = std::array::from_fn(|_| StandardNormal.sample(rng));
    Vector3::from(n) * sigma
}

impl Sensors {
    /// Sensors with noise `noise` drawn from `rng`; call [`refresh`](Self::refresh) before the
    /// first read.
    pub fn new(noise: NavigationNoise, rng: Pcg64) -> Self {
        Self {
            noise,
            rng,
            own: Vec::new(),
            target: Vec::new(),
        }
    }

    /// Take a new sample of every servicer's measurements of the current truth.
    pub fn refresh(&mut self, truth: &Truth) {
        let ns = truth.bodies.len();
        let view = measure::target_view(truth);
        let s = self.noise;
        self.own.clear();
        self.target.clear();
        for i in 0..ns {
            let mut own = measure::own_state(truth, i);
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

    /// Servicer `i`'s measurement of itself (0-based).
    pub fn own_state(&self, i: usize) -> OwnState {
        self.own[i]
    }

    /// Servicer `i`'s measurement of the target and LVLH frame.
    pub fn target_view(&self, i: usize) -> TargetView {
        self.target[i]
    }

    /// The message servicer `j` sends: its own measured position and velocity, and its port.
    pub fn neighbour_message(&self, j: usize, port_m: &Vector3<f64>) -> NeighbourState {
        NeighbourState::new(self.own[j].position_m, self.own[j].velocity_mps, *port_m)
    }
}

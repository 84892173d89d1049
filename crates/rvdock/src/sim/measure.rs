//! The measurement interface: the only path from the truth to a controller.
//!
//! Assumption 1 of the paper: relative position and velocity of the target and of the other
//! servicers are available from on-board navigation. The functions here build what a servicer
//! measures from the truth; everything a controller sees passes through them. With navigation
//! noise on (Monte Carlo), [`super::Sensors`] adds it on top of these exact measurements.

use crate::control::{NeighbourState, OwnState, TargetView};
use crate::sim::truth::Truth;

/// Servicer `i`'s measurement of itself (0-based index).
pub fn own_state(truth: &Truth, i: usize) -> OwnState {
    let (r, v) = truth.translation[i].lvlh(&truth.orbit);
    let a = &truth.attitude[i];
    OwnState {
        position_m: r,
        velocity_mps: v,
        attitude: a.r,
        angular_velocity_radps: a.omega_radps,
    }
}

/// The target and LVLH frame as measured.
pub fn target_view(truth: &Truth) -> TargetView {
    TargetView {
        attitude: truth.target.state.r,
        angular_velocity_radps: truth.target.state.omega_radps,
        angular_acceleration_radps2: truth.target.omega_dot_radps2(),
        lvlh: truth.orbit.lvlh(),
    }
}

/// The message servicer `j` sends: its current relative position and velocity and its port.
pub fn neighbour_message(
    truth: &Truth,
    j: usize,
    port_m: &nalgebra::Vector3<f64>,
) -> NeighbourState {
    let (r, v) = truth.translation[j].lvlh(&truth.orbit);
    NeighbourState::new(r, v, *port_m)
}

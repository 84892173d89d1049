//! Rotations, frames and orbits.

pub mod orbit;
pub mod so3;

pub use orbit::{KeplerElements, LvlhFrame, MU_EARTH_M3PS2};

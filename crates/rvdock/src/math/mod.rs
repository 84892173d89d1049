//! Rotations, frames, orbits and empirical quantiles.

pub mod orbit;
pub mod so3;
pub mod stats;

pub use orbit::{KeplerElements, LvlhFrame, MU_EARTH_M3PS2};
pub use stats::quantile;

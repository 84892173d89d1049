//! Rotations, frames, orbits and empirical quantiles.

pub mod orbit;
pub mod so3;
pub mod stats;

pub use orbit::{KeplerElements, LvlhFrame, MU_EARTH_M3PS2};
pub use stats::quantile;

/// Uniform samples in `[−0.5, 0.5)` from a xorshift64 stream started at `seed`: the same
/// random inputs on every run, for the bit-for-bit tests.
#[cfg(test)]
pub(crate) fn xorshift(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

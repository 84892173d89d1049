//! Seeds and random streams.
//!
//! A campaign seed `S` and a run index `k` give the run's seed `s_k` = [`run_seed`]`(S, k)`,
//! a SplitMix64 hash of both and of nothing else, so a run's draws do not depend on which
//! other runs are made, in which order, on how many threads or on which shard. A run seed
//! gives one independent PCG-64 stream per [`Stream`] purpose, so that switching one kind of
//! dispersion on or off does not change the draws of the others.
//!
//! The generators are `rand_pcg::Pcg64` (PCG XSL-RR 128/64, a portable, specified algorithm)
//! and `rand_distr::StandardNormal`; `Cargo.lock` pins both, and a test pins the first draws
//! of a fixed seed, so an upgrade that changed a stream would be noticed.

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;

const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// The SplitMix64 finalizer (Steele, Lea, Flood 2014): a bijective 64-bit mix.
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of run `index` (0-based) of the campaign with seed `campaign_seed`: the
/// `index + 1`-th output of a SplitMix64 generator started at `mix64(campaign_seed)`.
pub fn run_seed(campaign_seed: u64, index: u64) -> u64 {
    let h = mix64(campaign_seed ^ 0x6A09_E667_F3BC_C908);
    mix64(h.wrapping_add(index.wrapping_add(1).wrapping_mul(GOLDEN)))
}

/// What a random stream of a run is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Stream {
    /// Initial conditions of servicers and target, obstacle centres.
    Initial = 1,
    /// True mass and inertia.
    Bodies = 2,
    /// Actuator scale factors and misalignments.
    Actuators = 3,
    /// Navigation noise.
    Navigation = 4,
}

/// The PCG-64 `(state, stream)` of purpose `purpose` of the run with seed `seed`.
pub fn stream_seed(seed: u64, purpose: Stream) -> (u128, u128) {
    let p = purpose as u64;
    let hi = mix64(seed ^ p.wrapping_mul(GOLDEN));
    let lo = mix64(hi ^ seed.rotate_left(32) ^ 0xBB67_AE85_84CA_A73B);
    (((hi as u128) << 64) | lo as u128, p as u128)
}

/// The generator of purpose `purpose` of the run with seed `seed`.
pub fn stream(seed: u64, purpose: Stream) -> Pcg64 {
    let (state, inc) = stream_seed(seed, purpose);
    Pcg64::new(state, inc)
}

/// A standard normal draw.
pub fn normal(rng: &mut Pcg64) -> f64 {
    StandardNormal.sample(rng)
}

/// A uniform draw in `[0, 1)` with 53 random bits (specified here, not by a library).
pub fn uniform(rng: &mut Pcg64) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

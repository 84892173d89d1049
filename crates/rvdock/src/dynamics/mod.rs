//! The truth model (the plant; docs/design.md, § Truth model): translation of target and
//! servicers, servicer attitude, target attitude, and the fixed-step integrator they share.
//!
//! # Models
//!
//! **Translation** ([`TranslationModel`], [`TargetOrbit`], [`RelativeState`],
//! [`step_translation`]).
//!
//! * `Nonlinear { j2 }` (the default): the target's ECI state obeys `r̈_t = g(r_t)` and each
//!   servicer's ECI offset `δr = r_i − r_t` obeys
//!   `δr̈ = g(r_t + δr) − g(r_t) + a_i`, with `g = g₀ (+ g_J2)`,
//!   `g₀(r) = −μ r/|r|³` and the J2 zonal term ([`j2_accel_mps2`]). The point-mass difference is
//!   computed in Encke/Battin form ([`point_mass_difference_mps2`]), so a 20 m offset keeps its
//!   full float64 relative precision rather than the ~1e-9 m absolute precision of a 7e6 m
//!   position. The relative state is reported in the exact LVLH frame of the propagated target,
//!   `ρ = R_OI δr`, `ρ' = R_OI δv − ω_O × ρ`, with `ω_O = [r (a·ẑ)/|h|, 0, |h|/r²]` (non-zero
//!   `ω_x` under J2). The LVLH frame's `ω̇_O` uses the analytic gravity jerk
//!   ([`gravity_jerk_mps3`], J2 part included).
//! * `Cw`: the paper's eq. (1), `ρ̈ = A_v ρ' + A_r ρ + a_i`,
//!   `A_v = [[0, 2n, 0], [−2n, 0, 0], [0, 0, 0]]`, `A_r = diag(3n², 0, −n²)`,
//!   `n = sqrt(μ/a³)`; its LVLH frame rotates uniformly at `n` about `ẑ_O`.
//!
//! **Servicer attitude** ([`AttitudeState`], [`step_servicer_attitude`]), paper eq. (3)–(4):
//! `Ṙ_i = R_i ω_i^×`, `ω̇_i = J⁻¹(τ_i − ω_i × L)`, `L` constant (body).
//!
//! **Target attitude** ([`TargetAttitude`], [`TargetMotion`]): prescribed `ω̇_d` (the paper's
//! case; `ω̇_d = 0` gives a constant body rate) or torque-free Euler's equations
//! `ω̇_d = −J_T⁻¹(ω_d × J_T ω_d)`.
//!
//! # Integration and step-holding assumptions
//!
//! * Fixed-step classical RK4 ([`rk4_step`]) for vector states. Translation, Nonlinear: the
//!   target's RK4 stages are shared with every servicer's offset RK4 — exactly RK4 on the
//!   stacked `[r_t, v_t, δr_i, δv_i]`, so the relative motion sees the same target trajectory
//!   as the frame.
//! * Rotations: RKMK4 (Runge–Kutta–Munthe-Kaas), `R(t₀ + s) = R₀ exp(θ(s)^×)`,
//!   `θ̇ = J_r⁻¹(θ) ω`; the new rotation is composed as a unit quaternion and renormalised. No
//!   rotation matrix is ever updated by addition, and the result is orthonormal to ~1e-15.
//! * Inputs are held over a step (zero-order hold): the servicer's thrust acceleration is
//!   constant **in ECI** over a Nonlinear step (the LVLH value rotated once with `R_OI` at the
//!   step start) and constant **in LVLH** over a Cw step; the body torque is constant in the
//!   body frame.
//!
//! # What is exact and what is approximate
//!
//! * Exact (to rounding): the models' equations themselves; the LVLH frame, its rate and rate
//!   derivative for the integrated target state; the constant-rate prescribed target step
//!   `R_d exp(h ω_d^×)`; a servicer with constant `ω` (`L = 0`, `τ = 0`, or `τ = ω × L`), whose
//!   RKMK4 step is `R exp(h ω^×)`; the linear `ω_d(t)` of a prescribed target.
//! * Approximate: RK4 truncation error, `O(h⁴)` globally — for the paper's orbit and
//!   `h = 0.01 s` far below a micrometre over a run (see `tests/truth_dynamics.rs`); the
//!   zero-order hold of thrust and torque (a property of the plant/controller interface, not a
//!   numerical error); J2 only among Earth's harmonics; no drag, third bodies or SRP.
//!
//! Nothing here allocates or panics on finite input.

mod attitude;
mod integrator;
mod target;
mod translation;

pub(crate) use attitude::rkmk4_step;
pub use attitude::{step_servicer_attitude, AttitudeState};
pub use integrator::rk4_step;
pub use target::{TargetAttitude, TargetMotion};
pub use translation::{
    gravity_difference_mps2, gravity_jerk_mps3, gravity_mps2, j2_accel_mps2, j2_jerk_mps3,
    point_mass_difference_mps2, step_translation, RelativeState, TargetOrbit, TranslationModel,
};

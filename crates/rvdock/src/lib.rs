//! # rvdock
//!
//! Decentralized guidance and control for rendezvous and docking of several servicer
//! spacecraft with one tumbling target, after Jönsson et al., "Decentralized Guidance and
//! Control for Rendezvous and Docking with a Tumbling Target using Multiple Servicers" (the
//! *paper*), as docs/design.md states it.
//!
//! ## The problem
//!
//! Servicer `i` of `S = {1 … N_s}` moves relative to the target in the target's LVLH frame `O`
//! (x radial, y along-track, z orbit normal). The controller's model is the CW equation (paper
//! eq. (1)) and rigid-body attitude with a constant momentum term (eq. (3)–(4)):
//!
//! ```text
//!   r̈ = A_v ṙ + A_r r + R_OC f / m,      Ṙ = R ω^×,      ω̇ = J⁻¹ (τ − ω × L)
//! ```
//!
//! Its docking port `p_i`, fixed in the tumbling target's body frame, defines the reference
//! `r_d = R_OT p_i` and the errors `Δr = r − r_d`, `Δṙ = ṙ − ṙ_d`, `Δφ = log(R R_dᵀ)`,
//! `Δω = R_d (ω − ω_d)`. An inner loop ([`control::inner`], eq. (17) and (21)) turns them into the
//! LTI system `Ẋ = A X + B U` with `X = [Δr, Δṙ, Δφ, Δω]`, `U = [Δα, Δβ]`
//! ([`control::model`], eq. (22)–(27)). Every `Δt` an MPC ([`control::mpc`], eq. (29)–(34)) solves
//!
//! ```text
//!   min_U  Σ_{k<N_p} |X_k|²_Q + |U_k|²_R + |X_{N_p}|²_P
//!   s.t.   X_{k+1} = A_d X_k + B_d U_k,
//!          |f_k| ≤ f_max, |τ_k| ≤ τ_max                 (body frame, hard)
//!          |ṙ_k| ≤ v_max, |ω_k| ≤ ω_max                 (soft docking, soft)
//!          target, servicer and obstacle keep-outs       (linearized, soft)
//! ```
//!
//! with `P` from the DARE. Each servicer is an [`agent::Agent`]: it sees its own
//! measured state, the measured target, and each neighbour's current relative position,
//! velocity and port — never another servicer's plan ([`agent`]).
//!
//! ## Modules
//!
//! - [`math`]: SO(3) maps, Kepler elements, the LVLH frame.
//! - [`dynamics`]: the truth models (nonlinear with optional J2, or CW; attitude on SO(3);
//!   prescribed or torque-free target).
//! - [`control`]: inner loop, error model, docking reference, MPC.
//! - [`qp`]: the QP-solver seam; rvdock's dual active-set backend and Clarabel.
//! - [`agent`]: one servicer's controller behind its observation boundary.
//! - [`scenario`]: the TOML schema (docs/scenarios.md) and its validation.
//! - [`sim`]: the closed loop, the measurement interface, the summary and the output files
//!   (docs/outputs.md).
//! - [`mc`]: Monte Carlo campaigns: dispersions, the seeded parallel runner, statistics.
//! - [`runfile`]: the rows of `trajectory.csv`, `target.csv` and `runs.csv`, written and read.
//! - [`time`]: the scenario epoch in UTC, with leap seconds.
#![warn(missing_docs)]

pub mod agent;
pub mod control;
pub mod dynamics;
pub mod math;
pub mod mc;
pub mod plant;
pub mod qp;
pub mod runfile;
pub mod scenario;
pub mod sim;
pub mod time;

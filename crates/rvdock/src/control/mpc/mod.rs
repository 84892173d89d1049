//! The outer-loop MPC of one servicer (paper §III-C, eq. (29)–(34); docs/design.md,
//! § Condensed QP).
//!
//! # The condensed QP
//!
//! With `X_{k+1} = A_d X_k + B_d U_k` the predicted errors are
//! `X_k = A_d^k X_0 + Σ_{j<k} A_d^{k−1−j} B_d U_j`, stacked as `X = Φ X_0 + Γ U` for
//! `X = [X_1 … X_N]`, `U = [U_0 … U_{N−1}]` (66 variables for `N_p = 11`). The cost
//! `Σ_{k<N} |X_k|²_Q + |U_k|²_R + |X_N|²_P` becomes `½ Uᵀ H U + fᵀ U` with the constant
//! `H = 2 (Γᵀ Q̄ Γ + R̄)`, `Q̄ = diag(Q, …, Q, P)`, and `f = 2 Γᵀ Q̄ Φ X_0`.
//!
//! Every constraint (docs/design.md, § Constraint rows) is one affine row
//! `lb ≤ cᵀ X_k + dᵀ U_k + e ≤ ub` in the error state, and so, through `Γ`, a row of the QP:
//!
//! | rows | k | kind |
//! |---|---|---|
//! | body force `f_k`, 3 per step: `m c_aᵀ(r̈_d − A_r r_d − A_v ṙ_d − (A_r+K_p)Δr − (A_v+K_v)Δṙ + Δα)`, `c_aᵀ` row `a` of `R_CO,k` | 0…N−1 | hard |
//! | body torque `τ_k`, 3 per step: `−L^×ω_d + Jω̇_d + G_ω Δω − k_c J R_dᵀ Δφ + J R_dᵀ Δβ`, `G_ω = −(L^× + J ω_d^× + k_w J) R_dᵀ` | 0…N−1 | hard |
//! | body force and torque at the end of hold interval k, the same at `(X_{k+1}, U_k)` | 0…N−1 | soft (N, N m) |
//! | LVLH velocity `Δṙ_k + ṙ_d,k` | 1…N | soft (m/s) |
//! | body rate `R_d,kᵀ Δω_k + ω_d,k` | 1…N | soft (rad/s) |
//! | target keep-out `n̂_kᵀ(Δr_k + r_d,k) ≥ r_hold` (eq. (12)) | 1…N | soft (m) |
//! | servicer keep-out, per neighbour j: `n̂ᵀ(r_k − r_j,k) ≥ (r_CAS² + ‖r̄‖²)/(2‖r̄‖)`, `n̂ = r̄/‖r̄‖` (eq. (14) divided by `2‖r̄‖`) | 1…N | soft (m) |
//! | obstacle o: the same with `c_o`, `ρ_o` | 1…N | soft (m) |
//! | approach corridor, per face (with a corridor) | 1…N | soft (m) |
//! | braking at `k = N`, per neighbour and obstacle (with `braking_deceleration_mps2`) | N | soft (m) |
//!
//! A soft row's slack is in the row's own unit. The keep-out rows are scaled to metres so that
//! one penalty weight fits all of them. The
//! linearization points `r̄_k` and the predicted attitudes `exp(Δφ̄_k) R_d,k` behind `R_CO,k` are
//! those of the previous solution shifted by one step (the free response `U = 0` on the first
//! solve and after a fallback that left no plan). A neighbour's `r_j,k` is its current error,
//! computed from the message it sent (position, velocity, docking port), propagated with the
//! stabilized model `U = 0` and added to its predicted docking reference. A message `a`
//! seconds old is first propagated over its age (`A_d^{a/Δt}`, its error taken against its
//! reference at the send time); a neighbour flagged as drifting ([`NeighbourTracker`]) is
//! predicted by CW free drift `Φ_CW^{a/Δt + k}` from its received state instead.
//!
//! # Faults
//!
//! A solve that fails (any status but `Solved`) never stops the run. First the reference
//! solver (Clarabel) re-solves the same QP, unless `reference_fallback` is off; if that fails
//! too, the previous plan is
//! shifted by one step and its next correction applied; once no plan is left, `U = 0`, which
//! is the stabilizing inner loop alone. Each is reported in [`MpcOutcome::status`].

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, SMatrix, Vector3, Vector6};
use std::time::Instant;

mod layout;
mod neighbours;

pub use layout::MpcLayout;

pub use neighbours::{DriftDetection, FreeDrift, NeighbourTracker, TrackerEvent, TrackerEvents};

use super::corridor::Corridor;
use super::inner::{InnerLoop, OwnState};
use super::model::{zoh, ErrorModel, Input6, Mat12, State12};
use super::reference::{DockingReference, TargetView};
use crate::math::so3;
use crate::qp::{
    ActiveSetSettings, ActiveSetSettingsError, ClarabelSolver, ColumnPattern, QpOutcome, QpProblem,
    QpSolver, QpStatus, SolverKind, StateRow, StateRows,
};

/// What the MPC needs that does not change during a run.
#[derive(Debug, Clone, PartialEq)]
pub struct MpcSetup {
    /// `N_p`.
    pub horizon: usize,
    /// The prediction model.
    pub model: ErrorModel,
    /// The inner loop's nominal vehicle and gains.
    pub inner: InnerLoop,
    /// `f_max` (N).
    pub max_force_n: f64,
    /// `τ_max` (N m).
    pub max_torque_nm: f64,
    /// `v_max` (m/s).
    pub max_velocity_mps: f64,
    /// `ω_max` (rad/s).
    pub max_angular_velocity_radps: f64,
    /// `r_CAS` (m).
    pub servicer_safety_distance_m: f64,
    /// Fixed obstacles.
    pub obstacles: Vec<Obstacle>,
    /// Number of neighbour slots (rows are reserved for each).
    pub neighbours: usize,
    /// Relative tightening of `f_max`, `τ_max`, `v_max`, `ω_max` inside the MPC, covering the
    /// mismatch between the continuous inner loop of the model and the digital one at the
    /// integrator rate, and the truth's departures from CW.
    pub constraint_margin: f64,
    /// Distance (m) added to every keep-out radius inside the MPC, for the same reason.
    pub keep_out_margin_m: f64,
    /// `ρ₁`.
    pub soft_penalty_l1: f64,
    /// `ρ₂`.
    pub soft_penalty_l2: f64,
    /// QP backend.
    pub solver: SolverKind,
    /// Settings of the active-set backend (when `solver` is [`SolverKind::ActiveSet`]).
    pub active_set: ActiveSetSettings,
    /// When the backend fails, re-solve with the reference (Clarabel) before falling back to the
    /// shifted plan.
    pub reference_fallback: bool,
    /// The approach corridor of this servicer's port, if any: inside it the target keep-out
    /// sphere gives way to the corridor's faces.
    pub corridor: Option<Corridor>,
    /// `k` of the navigation margins: every keep-out radius grows by `k σ_r` (`k √2 σ_r` for a
    /// neighbour, whose estimate is as uncertain as one's own), and the velocity and body-rate
    /// limits shrink by `k σ_v`, `k σ_ω`, with the σ's of [`NavQuality`] (0: no margins).
    pub nav_sigma_margin: f64,
    /// `c`: the velocity, body-rate, target, corridor, obstacle and braking rows are scaled
    /// by `c` (their slack penalized `c ρ₁`, `c² ρ₂`), the neighbour rows are not: when the
    /// soft rows conflict, a predicted neighbour conflict gives way first (1: the paper's
    /// single `ρ`).
    pub soft_priority: f64,
    /// With `Some(a)`, a braking row at the end of the horizon for every obstacle:
    /// the point where the servicer would stop, decelerating at `a` (m/s²) against its
    /// closing speed, stays out of the keep-out (see [`MpcLayout`]).
    pub braking_deceleration_mps2: Option<f64>,
    /// How the neighbours are predicted along the horizon.
    pub neighbour_prediction: NeighbourPredictionKind,
}

/// How a servicer predicts its neighbours along the MPC horizon (`[controller]
/// neighbour_prediction`; [`crate::control::mpc`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NeighbourPredictionKind {
    /// The paper's prediction: the neighbour's error propagated by the stabilized model
    /// `A_d^k` toward its port, which ignores saturation.
    #[default]
    Stabilized,
    /// The stabilized prediction kept, per LVLH axis, inside the set the neighbour can reach
    /// from its broadcast state under the velocity limit and its thrust.
    Limited,
    /// The neighbour's inner loop flown with its thrust and velocity limits: from its broadcast
    /// state, the paper's PD law toward its port, its acceleration saturated at `f_max / m` and
    /// its velocity at `v_max` per LVLH axis, on the CW model ([`Mpc`], § Neighbours).
    Saturated,
}

impl NeighbourPredictionKind {
    /// The paper's prediction.
    pub fn is_stabilized(&self) -> bool {
        *self == Self::Stabilized
    }

    /// The saturated rollout.
    pub fn is_saturated(&self) -> bool {
        *self == Self::Saturated
    }
}

/// A keep-out sphere fixed in LVLH (an obstacle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obstacle {
    /// Centre `c_o` (m, LVLH).
    pub center_m: Vector3<f64>,
    /// Radius `ρ_o` (m).
    pub radius_m: f64,
}

/// A neighbour as servicer i knows it: the relative state j sent to i, its port and the point
/// it tracks, how old the message is, and whether i judges j to be drifting
/// ([`NeighbourTracker`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeighbourState {
    /// `r_j` in LVLH (m), when sent.
    pub position_m: Vector3<f64>,
    /// `ṙ_j` in LVLH (m/s), when sent.
    pub velocity_mps: Vector3<f64>,
    /// `p_j` in the target body frame (m).
    pub docking_port_m: Vector3<f64>,
    /// The point of the target body j tracks now (m): `p_j`, or its corridor waypoint, or its
    /// intercept point ([`crate::agent::ApproachAim`]). j is predicted toward it.
    pub aim_m: Vector3<f64>,
    /// Time since it was sent (s); the MPC propagates the state forward by this much.
    pub age_s: f64,
    /// Predict j by free drift from this state instead of by its stabilized model.
    pub drifting: bool,
}

impl NeighbourState {
    /// A fresh message (age 0, not drifting) from a neighbour that tracks its port.
    pub fn new(
        position_m: Vector3<f64>,
        velocity_mps: Vector3<f64>,
        docking_port_m: Vector3<f64>,
    ) -> Self {
        Self {
            position_m,
            velocity_mps,
            docking_port_m,
            aim_m: docking_port_m,
            age_s: 0.0,
            drifting: false,
        }
    }

    /// The same message from a neighbour that tracks `aim_m` (target body, m).
    pub fn aiming_at(self, aim_m: Vector3<f64>) -> Self {
        Self { aim_m, ..self }
    }
}

/// A row's coefficients on one subsystem's error state at its step `k`: `p` on the
/// position-like components (`Δr`, or `Δφ` for a rotational row) and `q` on the rate-like ones
/// (`Δṙ`, or `Δω`), stored as `[p; q]`. Every row of the MPC reads one subsystem only.
#[derive(Debug, Clone, Copy, Default)]
struct RowCoeffs {
    /// On `[Δφ, Δω]` (components 6 … 11 of `X_k`) rather than `[Δr, Δṙ]` (0 … 5).
    rotational: bool,
    /// `[p; q]`.
    pq: [f64; 6],
}

impl RowCoeffs {
    /// `pᵀΔr_k + qᵀΔṙ_k`.
    fn translational(p: &Vector3<f64>, q: &Vector3<f64>) -> Self {
        Self {
            rotational: false,
            pq: [p.x, p.y, p.z, q.x, q.y, q.z],
        }
    }

    /// `pᵀΔφ_k + qᵀΔω_k`.
    fn rotational(p: &Vector3<f64>, q: &Vector3<f64>) -> Self {
        Self {
            rotational: true,
            pq: [p.x, p.y, p.z, q.x, q.y, q.z],
        }
    }

    /// `pᵀΔr_k`.
    fn position(p: &Vector3<f64>) -> Self {
        Self::translational(p, &Vector3::zeros())
    }

    /// The first component of `X_k` that `pq` multiplies.
    fn first(&self) -> usize {
        if self.rotational {
            6
        } else {
            0
        }
    }
}

/// One body-force or body-torque row of the state at some step `k`: `pᵀ, qᵀ` on the
/// subsystem's error state plus `e`, plus `dᵀ` on the subsystem's three components of a
/// correction (`Δα` for a force row, `Δβ` for a torque row).
#[derive(Debug, Clone, Copy, Default)]
struct InputRow {
    /// `p`, `q`.
    coeffs: RowCoeffs,
    /// `e`, in the row's unit (N or N m).
    constant: f64,
    /// `d`.
    input: Vector3<f64>,
}

/// How a neighbour is predicted along the horizon (one per slot, refreshed every step).
#[derive(Debug, Clone, Copy)]
enum NeighbourPrediction {
    /// No message: its rows are off.
    Off,
    /// The stabilized model: its error now (aged), propagated by `A_d^k`, plus its reference;
    /// with `Some`, kept inside the set it can reach from its broadcast state.
    Stabilized(State12, Vector3<f64>, Option<Reach>),
    /// Free drift: its `[r, ṙ]` now (aged), propagated by `Φ_CW^k`.
    Drift(nalgebra::Vector6<f64>),
    /// Its saturated closed loop, rolled out into the slot's positions of `Mpc::nb_traj`.
    Rollout,
}

/// Integration substeps per MPC period of the saturated neighbour rollout.
const ROLLOUT_SUBSTEPS: usize = 5;

/// The first steps of the horizon whose neighbour keep-out rows carry the priority of the
/// servicer's own rows ([`MpcSetup::soft_priority`]): a conflict that close is not resolved
/// by the other's avoidance in time.
pub const NEAR_NEIGHBOUR_STEPS: usize = 3;

/// The oldest message (in MPC periods) rolled out from its send time; an older one is
/// predicted by free drift, as a silent neighbour is.
const ROLLOUT_MAX_AGE_STEPS: usize = 100;

/// A neighbour's broadcast state, from which its reachable set grows.
#[derive(Debug, Clone, Copy)]
struct Reach {
    /// Position when it was sent (m, LVLH).
    position_m: Vector3<f64>,
    /// Velocity when it was sent (m/s, LVLH).
    velocity_mps: Vector3<f64>,
    /// Its age now (s).
    age_s: f64,
}

impl Reach {
    /// The state `(r, ṙ)` predicted at `t_s` after now, kept per LVLH axis inside what the
    /// neighbour can reach from its broadcast state `(r₀, v₀)` in `τ = age + t_s`: with the
    /// per-axis velocity limit `v_max` and acceleration bound `a`,
    ///
    /// ```text
    ///   ṙ ∈ [max(v₀ − aτ, −v_max), min(v₀ + aτ, v_max)],
    ///   r − r₀ ∈ [max(v₀τ − aτ²/2, −v_max τ), min(v₀τ + aτ²/2, v_max τ)],
    /// ```
    ///
    /// (each velocity-limit bound dropped when it contradicts the kinematic one, as for a
    /// neighbour that is faster than the limit now).
    fn limit(
        &self,
        t_s: f64,
        v_max: f64,
        a: f64,
        r: &Vector3<f64>,
        v: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let tau = self.age_s + t_s;
        let bound = |lo_kin: f64, hi_kin: f64, lim: f64| {
            let lo = lo_kin.max(-lim);
            let hi = hi_kin.min(lim);
            if lo <= hi {
                (lo, hi)
            } else {
                (lo_kin, hi_kin)
            }
        };
        let mut r_out = *r;
        let mut v_out = *v;
        for i in 0..3 {
            let v0 = self.velocity_mps[i];
            let (lo, hi) = bound(v0 - a * tau, v0 + a * tau, v_max);
            v_out[i] = v[i].clamp(lo, hi);
            let half = 0.5 * a * tau * tau;
            let (lo, hi) = bound(v0 * tau - half, v0 * tau + half, v_max * tau);
            r_out[i] = self.position_m[i] + (r[i] - self.position_m[i]).clamp(lo, hi);
        }
        (r_out, v_out)
    }
}

/// What one MPC step is computed from: the servicer's estimates now.
#[derive(Debug, Clone, Copy)]
pub struct MpcInput<'a> {
    /// The tracking error `X_0`.
    pub x0: &'a State12,
    /// The own state (for `R_CO,0`).
    pub own: &'a OwnState,
    /// The target and LVLH frame.
    pub view: &'a TargetView,
    /// The point of the target body tracked (the port, or a corridor waypoint) (m).
    pub port_m: &'a Vector3<f64>,
    /// One slot per neighbour (`None`: no message, its rows are switched off).
    pub neighbours: &'a [Option<NeighbourState>],
    /// The current `r_hold` (m).
    pub holding_radius_m: f64,
    /// How well the servicer knows its own state, for the margins ([`NavQuality`]).
    pub nav: NavQuality,
}

/// The 1-σ uncertainty of a servicer's navigation, and its estimates of the disturbances it
/// compensates (offset-free tracking): all zero for a servicer that trusts its measurements
/// exactly.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NavQuality {
    /// Own position (m).
    pub position_sigma_m: f64,
    /// Own velocity (m/s).
    pub velocity_sigma_mps: f64,
    /// Own body rate (rad/s).
    pub rate_sigma_radps: f64,
    /// The estimated acceleration bias `b̂`, body frame (m/s²): what the thrusters deliver
    /// beyond the nominal `f / m`. The inner loop commands `m (a − b̂)`.
    pub accel_bias_body_mps2: Vector3<f64>,
    /// The estimated angular-acceleration bias `b̂_α`, body frame (rad/s²). The inner loop
    /// commands `τ − J b̂_α`.
    pub angular_accel_bias_body_radps2: Vector3<f64>,
}

/// How one MPC step ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MpcStatus {
    /// The QP was solved; its first correction is applied.
    Solved,
    /// The configured backend failed and the reference solver (Clarabel) solved the same QP.
    SolvedReference,
    /// The QP failed; the previous plan, shifted, supplies the correction.
    FallbackShifted,
    /// The QP failed and no plan was left: `U = 0`.
    FallbackZero,
}

impl MpcStatus {
    /// The name written to `trajectory.csv`.
    pub fn as_str(self) -> &'static str {
        match self {
            MpcStatus::Solved => "solved",
            MpcStatus::SolvedReference => "solved_reference",
            MpcStatus::FallbackShifted => "fallback_shifted",
            MpcStatus::FallbackZero => "fallback_zero",
        }
    }
}

/// The result of one MPC step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MpcOutcome {
    /// What was applied.
    pub status: MpcStatus,
    /// What the QP backend reported.
    pub qp: QpOutcome,
    /// The correction `U_0 = [Δα, Δβ]` to hold until the next step.
    pub correction: Input6,
    /// Largest slack any soft row needed in the solution, in that row's own unit: N and N m
    /// (end-of-hold force and torque rows), m/s (velocity), rad/s (body rate), m (keep-out,
    /// corridor and braking rows).
    pub max_slack: f64,
    /// Time spent assembling the QP (µs).
    pub assembly_us: f64,
    /// Time spent in the backend (µs).
    pub solve_us: f64,
}

/// The MPC of one servicer, with every buffer allocated at construction.
pub struct Mpc {
    setup: MpcSetup,
    layout: MpcLayout,
    /// `A_d^k`, k = 0 … N+1.
    pow: Vec<Mat12>,
    /// The per-axis forms of `A_d^k`, and of `(A_d, B_d)`, when the gains are scalar.
    pow_axes: Option<Vec<AxisMat12>>,
    model_axes: Option<(AxisMat12, AxisInput12)>,
    /// Markov parameters `A_d^d B_d`, d = 0 … N−1, row-major 12×6 blocks: the blocks of `Γ`.
    markov: Vec<f64>,
    /// `2 Γᵀ Q̄ Φ` (6N × 12): `f = F X_0`.
    f_of_x0: DMatrix<f64>,
    /// Its per-axis form when the gains are scalar: row `6j + 3σ + i` (block `j`, subsystem
    /// `σ`, axis `i`) is `F[6j + 3σ + i, 6σ + 3a + i] = f[j][σ][a]` and zero elsewhere.
    f_axes: Option<Vec<[[f64; 2]; 2]>>,
    qp: QpProblem,
    solver: Box<dyn QpSolver>,
    /// The reference backend, built on first need.
    reference: Option<Box<dyn QpSolver>>,
    /// The QP variable `U`.
    u: DVector<f64>,
    /// The current plan (last solution, shifted on fallback).
    plan: DVector<f64>,
    /// Steps of the plan still unused after failures.
    plan_left: usize,
    /// Predicted errors `X_0 … X_{N+1}` of the last plan.
    pred: Vec<State12>,
    have_pred: bool,
    /// Scratch: free response, linearization, views and references, k = 0 … N+1.
    free: Vec<State12>,
    lin: Vec<State12>,
    views: Vec<TargetView>,
    refs: Vec<DockingReference>,
    x0_buf: DVector<f64>,
    f_buf: DVector<f64>,
    ax_buf: DVector<f64>,
    /// Where the assembly may write `A` ([`MpcLayout::pattern`]).
    pattern: std::sync::Arc<ColumnPattern>,
    /// The CW free motion, for neighbours that drift.
    drift: FreeDrift,
    /// Per neighbour slot, this step's prediction.
    nb_pred: Vec<NeighbourPrediction>,
    /// Per neighbour slot, its rolled-out positions at k = 0 … N (slot `j` at `j (N+1) + k`).
    nb_traj: Vec<Vector6<f64>>,
    /// The own saturated rollout (`r`, `ṙ` at k = 0 … N), the linearization point of a first
    /// plan with the saturated prediction.
    own_traj: Vec<Vector6<f64>>,
    /// The translational block of the error model's ZOH over one rollout substep `h`:
    /// `[Δr, Δṙ]⁺ = Φ_h [Δr, Δṙ] + Γ_h w`.
    rollout_phi: Matrix6<f64>,
    rollout_gamma: SMatrix<f64, 6, 3>,
    /// `Φ_h`, `Γ_h` per axis when they act on each axis alone, as they do with scalar gains.
    rollout_axes: Option<AxisStep>,
    /// The navigation quality of the step being assembled.
    nav: NavQuality,
    /// Per row of `A`: every coefficient is zero (an inactive row, [`Mpc::off_row`]), so
    /// that switching a row off again only sets its bounds.
    row_off: Vec<bool>,
    /// The scale of each row (`soft_priority` on the servicer's own soft rows, else 1).
    row_scale: Vec<f64>,
    /// The coefficients of the velocity rows (`Δṙ_k`, scenario-only) are in `A`.
    velocity_rows_written: bool,
    /// The body-force rows of the states at steps 0 … N, then the body-torque rows.
    input_rows: Vec<[InputRow; 3]>,
    /// Scratch of the state rows' product in the slack check.
    predicted: Vec<[f64; 6]>,
    /// The last QP with `A` whole, formed on the first [`Mpc::last_qp`] after a step.
    dense: std::sync::OnceLock<QpProblem>,
    /// [`Mpc::step`] has run (the MPC is no longer as built).
    stepped: bool,
}

impl std::fmt::Debug for Mpc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mpc")
            .field("horizon", &self.setup.horizon)
            .field("rows", &self.layout.rows)
            .field("solver", &self.solver.name())
            .finish()
    }
}

impl Mpc {
    /// Build the condensed matrices, the constant Hessian, and the workspace, with the
    /// backend `setup.solver` names.
    pub fn new(setup: MpcSetup) -> Result<Self, ActiveSetSettingsError> {
        Ok(Self::with_solver(
            setup.solver.build(&setup.active_set)?,
            setup,
        ))
    }

    /// The MPC that [`Mpc::new`] builds for `setup`, copied from this one when it is as
    /// built (it has not stepped) and `setup` builds the same: every field of the two setups
    /// equal but the corridor's geometry, of which the build reads only the number of faces
    /// (the steps read the rest, from `setup`). The condensed matrices, the QP's `H`, its
    /// pattern and row chains and the rollout's transition are then copied instead of formed
    /// again: about 2.5 M instructions for a paper servicer, the same numbers. `Ok(None)`
    /// when it does not apply.
    pub fn twin(&self, setup: &MpcSetup) -> Result<Option<Self>, ActiveSetSettingsError> {
        let faces = |s: &MpcSetup| s.corridor.as_ref().map(|c| c.face_normals.len());
        let bare = |s: &MpcSetup| MpcSetup {
            corridor: None,
            ..s.clone()
        };
        if self.stepped || faces(&self.setup) != faces(setup) || bare(&self.setup) != bare(setup) {
            return Ok(None);
        }
        Ok(Some(Self {
            setup: setup.clone(),
            layout: self.layout,
            pow: self.pow.clone(),
            pow_axes: self.pow_axes.clone(),
            model_axes: self.model_axes,
            markov: self.markov.clone(),
            f_of_x0: self.f_of_x0.clone(),
            f_axes: self.f_axes.clone(),
            qp: self.qp.clone(),
            solver: setup.solver.build(&setup.active_set)?,
            reference: None,
            u: self.u.clone(),
            plan: self.plan.clone(),
            plan_left: self.plan_left,
            pred: self.pred.clone(),
            have_pred: self.have_pred,
            free: self.free.clone(),
            lin: self.lin.clone(),
            views: self.views.clone(),
            refs: self.refs.clone(),
            x0_buf: self.x0_buf.clone(),
            f_buf: self.f_buf.clone(),
            ax_buf: self.ax_buf.clone(),
            pattern: self.pattern.clone(),
            drift: self.drift.clone(),
            nb_pred: self.nb_pred.clone(),
            nb_traj: self.nb_traj.clone(),
            own_traj: self.own_traj.clone(),
            rollout_phi: self.rollout_phi,
            rollout_gamma: self.rollout_gamma,
            rollout_axes: self.rollout_axes,
            nav: self.nav,
            row_off: self.row_off.clone(),
            row_scale: self.row_scale.clone(),
            velocity_rows_written: self.velocity_rows_written,
            input_rows: self.input_rows.clone(),
            predicted: self.predicted.clone(),
            dense: std::sync::OnceLock::new(),
            stepped: false,
        }))
    }

    /// As [`Mpc::new`] with a given backend (tests inject faulty ones).
    pub fn with_solver(solver: Box<dyn QpSolver>, setup: MpcSetup) -> Self {
        let n = setup.horizon;
        let nu = 6 * n;
        let m = &setup.model;
        let mut pow = Vec::with_capacity(n + 2);
        pow.push(Mat12::identity());
        for k in 1..n + 2 {
            let next = m.ad * pow[k - 1];
            pow.push(next);
        }
        // Γ block (k−1, j) = A^{k−1−j} B for j < k.
        let mut gamma = DMatrix::zeros(12 * n, nu);
        for k in 1..=n {
            for j in 0..k {
                let blk = pow[k - 1 - j] * m.bd;
                gamma
                    .view_mut((12 * (k - 1), 6 * j), (12, 6))
                    .copy_from(&blk);
            }
        }
        // Q̄ Γ and Q̄ Φ.
        let mut qg = gamma.clone();
        let mut qphi = DMatrix::zeros(12 * n, 12);
        for k in 1..=n {
            let w = if k == n { m.p } else { m.q };
            let rows = 12 * (k - 1);
            let g = gamma.view((rows, 0), (12, nu)).into_owned();
            qg.view_mut((rows, 0), (12, nu)).copy_from(&(w * g));
            qphi.view_mut((rows, 0), (12, 12)).copy_from(&(w * pow[k]));
        }
        let mut h = 2.0 * gamma.transpose() * &qg;
        for k in 0..n {
            for i in 0..6 {
                h[(6 * k + i, 6 * k + i)] += 2.0 * m.r[(i, i)];
            }
        }
        let h = 0.5 * (&h + h.transpose());
        let f_of_x0 = 2.0 * gamma.transpose() * &qphi;
        let (ad_h, bd_h) = zoh(&m.a, &m.b, m.dt_s / ROLLOUT_SUBSTEPS as f64);
        let rollout_phi: Matrix6<f64> = ad_h.fixed_view::<6, 6>(0, 0).into_owned();
        let rollout_gamma: SMatrix<f64, 6, 3> = bd_h.fixed_view::<6, 3>(0, 0).into_owned();
        let scalar_markov = scalar_markov(&pow, &m.bd, n);
        let mut markov = vec![0.0; n * 72];
        for d in 0..n {
            let blk = pow[d] * m.bd;
            for i in 0..12 {
                for c in 0..6 {
                    markov[(d * 12 + i) * 6 + c] = blk[(i, c)];
                }
            }
        }

        let layout = MpcLayout::new(n, setup.neighbours, setup.obstacles.len())
            .with_corridor(setup.corridor.as_ref().map_or(0, |c| c.face_normals.len()))
            .with_braking(setup.braking_deceleration_mps2.is_some());
        let rows = layout.rows;
        let force_end = layout.force_end;
        let mut qp = QpProblem::zeros(nu, rows);
        qp.h = h;
        qp.h_version = 1;
        qp.soft_l1_weight = setup.soft_penalty_l1;
        qp.soft_l2_weight = setup.soft_penalty_l2;
        let pattern = std::sync::Arc::new(layout.pattern());
        qp.pattern = Some(pattern.clone());
        qp.row_chains = Some(std::sync::Arc::new(layout.row_chains()));
        qp.state_rows = scalar_markov
            .as_ref()
            .map(|(alpha, beta)| StateRows::new(alpha.clone(), beta.clone(), rows));
        if qp.state_rows.is_some() {
            // The state rows are `A`; the dense matrix is formed only for a reader of
            // `last_qp` or a backend that needs it.
            qp.a = DMatrix::zeros(0, 0);
        }
        for r in force_end..rows {
            qp.soft[r] = true;
        }
        let mut row_scale = vec![1.0; rows];
        let own = (layout.velocity..layout.servicer).chain(layout.obstacle..rows);
        for r in own {
            row_scale[r] = setup.soft_priority;
        }
        // A neighbour conflict in the next steps is as real as an obstacle: both servicers
        // are too close to resolve it by the other's avoidance.
        for jn in 0..setup.neighbours {
            for k in 0..NEAR_NEIGHBOUR_STEPS.min(n) {
                row_scale[layout.servicer + jn * n + k] = setup.soft_priority;
            }
        }
        let zero_view = TargetView {
            attitude: Default::default(),
            angular_velocity_radps: Vector3::zeros(),
            angular_acceleration_radps2: Vector3::zeros(),
            lvlh: crate::math::LvlhFrame {
                r_oi: Default::default(),
                omega_radps: Vector3::zeros(),
                omega_dot_radps2: Vector3::zeros(),
            },
        };
        let zero_ref = DockingReference {
            position_m: Vector3::zeros(),
            velocity_mps: Vector3::zeros(),
            acceleration_mps2: Vector3::zeros(),
        };
        let pow_axes = pow.iter().map(AxisMat12::of).collect::<Option<Vec<_>>>();
        let model_axes = AxisMat12::of(&m.ad).zip(AxisInput12::of(&m.bd));
        let f_axes = f_per_axis(&f_of_x0);
        Self {
            layout,
            pow_axes,
            model_axes,
            pow,
            markov,
            f_of_x0,
            f_axes,
            qp,
            solver,
            reference: None,
            u: DVector::zeros(nu),
            plan: DVector::zeros(nu),
            plan_left: 0,
            pred: vec![State12::zeros(); n + 2],
            have_pred: false,
            free: vec![State12::zeros(); n + 2],
            lin: vec![State12::zeros(); n + 2],
            views: vec![zero_view; n + 2],
            refs: vec![zero_ref; n + 2],
            x0_buf: DVector::zeros(12),
            f_buf: DVector::zeros(nu),
            ax_buf: DVector::zeros(rows),
            pattern,
            drift: FreeDrift::new(&setup.inner.a_v, &setup.inner.a_r, m.dt_s, n + 1),
            nb_pred: vec![NeighbourPrediction::Off; setup.neighbours],
            nb_traj: vec![Vector6::zeros(); setup.neighbours * (n + 1)],
            own_traj: vec![Vector6::zeros(); n + 1],
            rollout_phi,
            rollout_gamma,
            rollout_axes: AxisStep::of(&rollout_phi, &rollout_gamma),
            nav: NavQuality::default(),
            row_off: vec![true; rows],
            row_scale,
            velocity_rows_written: false,
            input_rows: vec![[InputRow::default(); 3]; 2 * (n + 1)],
            predicted: vec![[0.0; 6]; 2 * (n + 1)],
            dense: std::sync::OnceLock::new(),
            stepped: false,
            setup,
        }
    }

    /// Neighbour slot `slot`'s predicted LVLH position at horizon step `k` (0 … N) of the last
    /// step, as its collision-avoidance rows used it (`None`: no message yet).
    pub fn predicted_neighbour_position(&self, slot: usize, k: usize) -> Option<Vector3<f64>> {
        if slot >= self.setup.neighbours || k > self.setup.horizon {
            return None;
        }
        self.neighbour_position(slot, k)
    }

    /// The CW free motion it predicts drifting neighbours with.
    pub fn free_drift(&self) -> &FreeDrift {
        &self.drift
    }

    /// The set-up this MPC was built from.
    pub fn setup(&self) -> &MpcSetup {
        &self.setup
    }

    /// Where each constraint group sits in the rows of its QP.
    pub fn layout(&self) -> &MpcLayout {
        &self.layout
    }

    /// The QP of the last step (for recording and benchmarks), with `A` whole in `a` (the step
    /// itself keeps `A` as its state rows; the first call after a step forms the matrix).
    pub fn last_qp(&self) -> &QpProblem {
        if self.qp.given_rows().is_none() {
            return &self.qp;
        }
        self.dense.get_or_init(|| {
            let mut qp = self.qp.clone();
            qp.fill_dense_a();
            qp
        })
    }

    /// The last solution `U` (6N).
    pub fn last_solution(&self) -> &DVector<f64> {
        &self.u
    }

    /// The predicted errors `X_0 … X_N` of the current plan.
    pub fn predicted_errors(&self) -> &[State12] {
        &self.pred[..=self.setup.horizon]
    }

    /// The predicted target views `t_k`, k = 0 … N, of the last step.
    pub fn predicted_views(&self) -> &[TargetView] {
        &self.views[..=self.setup.horizon]
    }

    /// The predicted own docking references, k = 0 … N, of the last step.
    pub fn predicted_references(&self) -> &[DockingReference] {
        &self.refs[..=self.setup.horizon]
    }

    /// Forget the plan and the linearization (the next step starts from the free response).
    pub fn reset(&mut self) {
        self.have_pred = false;
        self.plan_left = 0;
        self.plan.fill(0.0);
    }

    /// One MPC step from `input` ([`MpcInput`]).
    pub fn step(&mut self, input: &MpcInput) -> MpcOutcome {
        self.stepped = true;
        let x0 = input.x0;
        self.dense.take();
        let t0 = Instant::now();
        self.assemble(input);
        let t1 = Instant::now();
        // Warm guess: the shifted plan.
        let nu = self.u.len();
        for i in 0..nu {
            self.u[i] = if i + 6 < nu { self.plan[i + 6] } else { 0.0 };
        }
        let qp_out = if x0.iter().all(|v| v.is_finite()) {
            self.solver.solve(&self.qp, &mut self.u)
        } else {
            QpOutcome {
                status: QpStatus::NumericalError,
                iterations: 0,
            }
        };
        let mut solved = qp_out.status == QpStatus::Solved && self.u.iter().all(|v| v.is_finite());
        let mut by_reference = false;
        if !solved && self.setup.reference_fallback && x0.iter().all(|v| v.is_finite()) {
            // The configured backend failed: try the reference interior-point solver once.
            let reference = self
                .reference
                .get_or_insert_with(|| Box::new(ClarabelSolver::default()));
            for i in 0..nu {
                self.u[i] = if i + 6 < nu { self.plan[i + 6] } else { 0.0 };
            }
            let out = reference.solve(&self.qp, &mut self.u);
            solved = out.status == QpStatus::Solved && self.u.iter().all(|v| v.is_finite());
            by_reference = solved;
        }
        let t2 = Instant::now();
        let status = if solved {
            self.plan.copy_from(&self.u);
            self.plan_left = self.setup.horizon;
            if by_reference {
                MpcStatus::SolvedReference
            } else {
                MpcStatus::Solved
            }
        } else if self.plan_left > 1 {
            // Shift the plan by one step.
            for i in 0..nu {
                self.plan[i] = if i + 6 < nu { self.plan[i + 6] } else { 0.0 };
            }
            self.plan_left -= 1;
            MpcStatus::FallbackShifted
        } else {
            self.plan.fill(0.0);
            self.plan_left = 0;
            MpcStatus::FallbackZero
        };
        // Predicted errors of the plan actually in force.
        self.predict_plan(x0);
        let max_slack = if solved {
            // The soft rows are `force_end ..`: `A x` on them, as the backend formed it for its
            // optimality test (the same numbers), else through the predicted states when the
            // state rows are `A`, else over the pattern.
            let r0 = self.layout.force_end;
            let formed = if by_reference {
                None
            } else {
                self.solver.row_values()
            };
            let ax = match (formed, self.qp.given_rows()) {
                (Some(ax), _) => ax,
                (None, Some(rows)) => {
                    rows.mul_rows(
                        self.u.as_slice(),
                        r0..self.layout.rows,
                        self.ax_buf.as_mut_slice(),
                        &mut self.predicted,
                    );
                    self.ax_buf.as_slice()
                }
                (None, None) => {
                    self.pattern.gemv_in_column_order(
                        self.qp.a.as_slice(),
                        self.u.as_slice(),
                        r0..self.layout.rows,
                        self.ax_buf.as_mut_slice(),
                    );
                    self.ax_buf.as_slice()
                }
            };
            // Each row's slack in its own unit (a row of priority `c` is scaled by `c`).
            let mut worst: f64 = 0.0;
            for r in r0..self.layout.rows {
                if self.qp.soft[r] {
                    let ax = ax[r];
                    let v = (self.qp.lb[r] - ax).max(ax - self.qp.ub[r]);
                    worst = worst.max(v / self.row_scale[r]);
                }
            }
            worst
        } else {
            f64::NAN
        };
        let mut correction = Input6::zeros();
        for i in 0..6 {
            correction[i] = self.plan[i];
        }
        MpcOutcome {
            status,
            qp: qp_out,
            correction,
            max_slack,
            assembly_us: (t1 - t0).as_secs_f64() * 1e6,
            solve_us: (t2 - t1).as_secs_f64() * 1e6,
        }
    }

    fn predict_plan(&mut self, x0: &State12) {
        let n = self.setup.horizon;
        self.pred[0] = *x0;
        for k in 0..n {
            let mut u = Input6::zeros();
            for i in 0..6 {
                u[i] = self.plan[6 * k + i];
            }
            self.pred[k + 1] = match &self.model_axes {
                Some((ad, bd)) => ad.mul(&self.pred[k]) + bd.mul(&u),
                None => self.setup.model.ad * self.pred[k] + self.setup.model.bd * u,
            };
        }
        self.pred[n + 1] = match &self.model_axes {
            Some((ad, _)) => ad.mul(&self.pred[n]),
            None => self.setup.model.ad * self.pred[n],
        };
        self.have_pred = x0.iter().all(|v| v.is_finite());
    }

    /// Fill `self.qp` for the current measurement.
    fn assemble(&mut self, input: &MpcInput) {
        let MpcInput {
            x0,
            own,
            view,
            port_m,
            neighbours,
            holding_radius_m,
            nav,
        } = *input;
        self.nav = nav;
        let n = self.setup.horizon;
        let dt = self.setup.model.dt_s;
        // Free response, horizon views and references.
        for k in 0..n + 2 {
            self.free[k] = self.pow_mul(k, x0);
        }
        self.views[0] = *view;
        for k in 1..n + 2 {
            self.views[k] = self.views[k - 1].predict(dt);
        }
        for k in 0..n + 2 {
            self.refs[k] = self.views[k].docking_reference(port_m);
        }
        // Linearization: the previous prediction shifted by one step, else the free response
        // (with the saturated prediction, its translation from the own saturated rollout: the
        // free response of the unsaturated model runs far ahead of a servicer that starts far
        // from its port).
        for k in 0..n + 1 {
            self.lin[k] = if self.have_pred {
                self.pred[k + 1]
            } else {
                self.free[k]
            };
        }
        if !self.have_pred && self.setup.neighbour_prediction.is_saturated() {
            let r = self.refs[0].position_m + x0.fixed_rows::<3>(0);
            let v = self.refs[0].velocity_mps + x0.fixed_rows::<3>(3);
            let mut traj = std::mem::take(&mut self.own_traj);
            self.saturated_rollout(port_m, &r, &v, 0, &mut traj);
            for k in 0..n + 1 {
                for i in 0..3 {
                    self.lin[k][i] = traj[k][i] - self.refs[k].position_m[i];
                    self.lin[k][3 + i] = traj[k][3 + i] - self.refs[k].velocity_mps[i];
                }
            }
            self.own_traj = traj;
        }
        // Linear cost f = F X_0.
        match &self.f_axes {
            // Each entry the dense product's sum without its zero terms, in the same order.
            Some(fa) => {
                for (j, fj) in fa.iter().enumerate() {
                    for (sg, [f0, f1]) in fj.iter().enumerate() {
                        for i in 0..3 {
                            self.qp.f[6 * j + 3 * sg + i] =
                                f0 * x0[6 * sg + i] + f1 * x0[6 * sg + 3 + i];
                        }
                    }
                }
            }
            None => {
                self.x0_buf.copy_from(x0);
                self.f_buf.gemv(1.0, &self.f_of_x0, &self.x0_buf, 0.0);
                self.qp.f.copy_from(&self.f_buf);
            }
        }

        let margin = 1.0 - self.setup.constraint_margin;
        let (f_max, tau_max) = (
            margin * self.setup.max_force_n,
            margin * self.setup.max_torque_nm,
        );
        let lay = self.layout;

        // Input rows at the start (hard) and at the end (soft) of hold interval k: the rows of
        // the state at step `ks` are the same for both intervals that `ks` bounds, so they are
        // formed once per step.
        let mut rows = std::mem::take(&mut self.input_rows);
        for ks in 0..=n {
            rows[ks] = self.force_coeffs(ks, own);
            rows[n + 1 + ks] = self.torque_coeffs(ks);
        }
        for k in 0..n {
            self.write_input_rows(lay.force + 3 * k, k, k, &rows[k], f_max);
            self.write_input_rows(lay.force_end + 3 * k, k + 1, k, &rows[k + 1], f_max);
            self.write_input_rows(lay.torque + 3 * k, k, k, &rows[n + 1 + k], tau_max);
            self.write_input_rows(lay.torque_end + 3 * k, k + 1, k, &rows[n + 2 + k], tau_max);
        }
        self.input_rows = rows;

        // Each neighbour's state now, from its (possibly aged) message.
        for jn in 0..self.setup.neighbours {
            self.nb_pred[jn] = match neighbours.get(jn) {
                Some(Some(nb))
                    if !nb.drifting && self.setup.neighbour_prediction.is_saturated() =>
                {
                    self.rollout(jn, nb)
                }
                Some(Some(nb)) => self.neighbour_now(nb),
                _ => NeighbourPrediction::Off,
            };
        }

        let k_sigma = self.setup.nav_sigma_margin;
        let d_keep = self.setup.keep_out_margin_m + k_sigma * nav.position_sigma_m;
        let r_cas = self.setup.servicer_safety_distance_m
            + self.setup.keep_out_margin_m
            + k_sigma * std::f64::consts::SQRT_2 * nav.position_sigma_m;
        let v_max = margin * self.setup.max_velocity_mps - k_sigma * nav.velocity_sigma_mps;
        let w_max = margin * self.setup.max_angular_velocity_radps - k_sigma * nav.rate_sigma_radps;
        for k in 1..=n {
            let v = self.views[k];
            let rf = self.refs[k];
            let kk = k - 1;
            // Velocity and body-rate rows. The velocity rows' coefficients (on `Δṙ_k`) are
            // the scenario's: after the first step only their bounds change.
            let rd_t = v.attitude.inverse();
            let m = rd_t.matrix();
            for a in 0..3 {
                let row = lay.velocity + 3 * kk + a;
                let on_rate = RowCoeffs::translational(&Vector3::zeros(), &Vector3::ith(a, 1.0));
                if self.velocity_rows_written {
                    self.state_bounds(row, k, &on_rate, rf.velocity_mps[a], -v_max, v_max);
                } else {
                    self.state_row(row, k, &on_rate, rf.velocity_mps[a], -v_max, v_max);
                }
                let coeffs = RowCoeffs::rotational(&Vector3::zeros(), &m.row(a).transpose());
                self.state_row(
                    lay.angular_velocity + 3 * kk + a,
                    k,
                    &coeffs,
                    v.angular_velocity_radps[a],
                    -w_max,
                    w_max,
                );
            }
            // Own predicted position (linearization point).
            let r_bar = self.lin[k].fixed_rows::<3>(0).into_owned() + rf.position_m;
            // Target keep-out: the sphere, or the corridor's faces where the linearization
            // point is in the corridor (or closer to entering it than to leaving the sphere).
            if self.in_corridor(k, &r_bar, holding_radius_m + d_keep) {
                self.off_row(lay.target + kk);
                self.corridor_rows(k, d_keep);
            } else {
                let nhat = unit_or(&r_bar, &rf.position_m);
                self.keep_out_row(
                    lay.target + kk,
                    k,
                    &nhat,
                    nhat.dot(&rf.position_m),
                    holding_radius_m + d_keep,
                );
                for f in 0..lay.corridor_faces {
                    self.off_row(lay.corridor + f * n + kk);
                }
            }
            // Neighbours.
            for jn in 0..neighbours.len().min(self.setup.neighbours) {
                let row = lay.servicer + jn * n + kk;
                match self.neighbour_position(jn, k) {
                    Some(rj) => self.sphere_row(row, k, &r_bar, &rf.position_m, &rj, r_cas),
                    None => self.off_row(row),
                }
            }
            for o in 0..self.setup.obstacles.len() {
                let ob = self.setup.obstacles[o];
                let row = lay.obstacle + o * n + kk;
                self.sphere_row(
                    row,
                    k,
                    &r_bar,
                    &rf.position_m,
                    &ob.center_m,
                    ob.radius_m + d_keep,
                );
            }
        }
        for jn in neighbours.len()..self.setup.neighbours {
            for kk in 0..n {
                self.off_row(lay.servicer + jn * n + kk);
            }
        }
        if let Some(a) = self.setup.braking_deceleration_mps2 {
            self.braking_rows(a, d_keep);
        }
        self.velocity_rows_written = true;
    }

    /// The braking rows at the end of the horizon, one per obstacle: with `n̂` the unit vector
    /// from the obstacle's centre `c` to the linearization point `r̄_N`, and `v̄_c = −n̂ᵀv̄_N` the
    /// closing speed there (0 if opening), the point where the servicer would stop,
    ///
    /// ```text
    ///   n̂ᵀ(r_N − c) + τ n̂ᵀṙ_N ≥ (ρ² + ‖r̄_N − c‖²)/(2‖r̄_N − c‖),   τ = v̄_c / (2a),
    /// ```
    ///
    /// stays outside the sphere: at `ṙ_N = v̄_N` the left side is the distance minus the
    /// stopping distance `v̄_c²/(2a)`. It sees an obstacle that the horizon reaches too late to
    /// brake for. Neighbours get none: they move, and both of a pair would brake.
    fn braking_rows(&mut self, a: f64, d_keep: f64) {
        let n = self.setup.horizon;
        let lay = self.layout;
        let rf = self.refs[n];
        let r_bar = self.lin[n].fixed_rows::<3>(0).into_owned() + rf.position_m;
        let v_bar = self.lin[n].fixed_rows::<3>(3).into_owned() + rf.velocity_mps;
        for o in 0..self.setup.obstacles.len() {
            let ob = self.setup.obstacles[o];
            self.braking_row(
                lay.braking + o,
                a,
                &r_bar,
                &v_bar,
                &ob.center_m,
                ob.radius_m + d_keep,
            );
        }
    }

    fn braking_row(
        &mut self,
        row: usize,
        a: f64,
        r_bar: &Vector3<f64>,
        v_bar: &Vector3<f64>,
        c: &Vector3<f64>,
        rho: f64,
    ) {
        let n = self.setup.horizon;
        let rf = self.refs[n];
        let d = r_bar - c;
        let dn = d.norm().max(1e-9);
        let nhat = d / dn;
        let closing = (-nhat.dot(v_bar)).max(0.0);
        let tau = closing / (2.0 * a);
        let lb = (rho * rho + dn * dn) / (2.0 * dn);
        let coeffs = RowCoeffs::translational(&nhat, &(tau * nhat));
        let e = nhat.dot(&(rf.position_m - c)) + tau * nhat.dot(&rf.velocity_mps);
        self.state_row(row, n, &coeffs, e, lb, f64::INFINITY);
    }

    /// Whether step `k` uses the corridor instead of the target sphere of radius `r_hold_m`:
    /// the linearization point `r̄_k` lies within the corridor's axial extent and violates its
    /// faces by no more than it violates the sphere.
    fn in_corridor(&self, k: usize, r_bar: &Vector3<f64>, r_hold_m: f64) -> bool {
        let Some(c) = &self.setup.corridor else {
            return false;
        };
        let rho = self.views[k].r_ot().inverse() * r_bar;
        if !c.within_extent(&rho) {
            return false;
        }
        let cone = c.face_violation_m(&rho).max(0.0);
        let sphere = (r_hold_m - r_bar.norm()).max(0.0);
        cone <= sphere
    }

    /// The corridor rows of step `k`: `n_f,kᵀ(Δr_k + r_d,k − a_k) ≤ −d` for every face, with
    /// `n_f,k = R_OT,k n_f`, `a_k = R_OT,k a` from the predicted target attitude.
    fn corridor_rows(&mut self, k: usize, margin_m: f64) {
        let Some(c) = self.setup.corridor.take() else {
            return;
        };
        let n = self.setup.horizon;
        let r_ot = self.views[k].r_ot();
        let rd = self.refs[k].position_m;
        let apex = r_ot * c.apex_m;
        for (f, nf) in c.face_normals.iter().enumerate() {
            let nk = r_ot * nf;
            let coeffs = RowCoeffs::position(&nk);
            let row = self.layout.corridor + f * n + (k - 1);
            self.state_row(
                row,
                k,
                &coeffs,
                nk.dot(&(rd - apex)),
                f64::NEG_INFINITY,
                -margin_m,
            );
        }
        self.setup.corridor = Some(c);
    }

    /// The three body-force rows of the state at step `ks` (see [`InputRow`]): with `c_aᵀ`
    /// row `a` of `m R_CO,ks`, the coefficients `−(A_r + K_p)ᵀ c_a` on `Δr`, `−(A_v + K_v)ᵀ c_a`
    /// on `Δṙ`, the constant `c_aᵀ(r̈_d − A_r r_d − A_v ṙ_d) − m b̂_a`, and `c_a` on `Δα`.
    fn force_coeffs(&self, ks: usize, own: &OwnState) -> [InputRow; 3] {
        let inner = &self.setup.inner;
        let [kp, kv, _, _] = inner.gains;
        let m_r = inner.a_r + kp * Matrix3::identity();
        let m_v = inner.a_v + kv * Matrix3::identity();
        let v = &self.views[ks];
        let rf = &self.refs[ks];
        let r_i = if ks == 0 {
            own.attitude
        } else {
            so3::exp(&self.lin[ks].fixed_rows::<3>(6).into_owned()) * v.attitude
        };
        let r_co = (v.lvlh.r_oi * r_i).inverse();
        let ff = rf.acceleration_mps2 - inner.a_r * rf.position_m - inner.a_v * rf.velocity_mps;
        std::array::from_fn(|a| {
            let c: Vector3<f64> = r_co.matrix().row(a).transpose() * inner.mass_kg;
            let cr = -(m_r.transpose() * c);
            let cv = -(m_v.transpose() * c);
            let bias = inner.mass_kg * self.nav.accel_bias_body_mps2[a];
            InputRow {
                coeffs: RowCoeffs::translational(&cr, &cv),
                constant: c.dot(&ff) - bias,
                input: c,
            }
        })
    }

    /// The three body-torque rows of the state at step `ks` (see [`InputRow`]): `G_φ = −k_c J
    /// R_dᵀ` on `Δφ`, `G_ω` on `Δω`, the constant `−L^×ω_d + Jω̇_d − J b̂_α`, and `J R_dᵀ` on `Δβ`.
    fn torque_coeffs(&self, ks: usize) -> [InputRow; 3] {
        let inner = &self.setup.inner;
        let [_, _, kc, kw] = inner.gains;
        let j = inner.inertia_kgm2;
        let l_hat = so3::hat(&inner.angular_momentum);
        let v = &self.views[ks];
        let rd_t = v.attitude.inverse();
        let rd_t = rd_t.matrix();
        let wd = v.angular_velocity_radps;
        let g_w = -(l_hat + j * so3::hat(&wd) + kw * j) * rd_t;
        let g_phi = -kc * j * rd_t;
        let g_beta = j * rd_t;
        let tau0 = -(l_hat * wd) + j * v.angular_acceleration_radps2
            - j * self.nav.angular_accel_bias_body_radps2;
        std::array::from_fn(|a| InputRow {
            coeffs: RowCoeffs::rotational(&g_phi.row(a).transpose(), &g_w.row(a).transpose()),
            constant: tau0[a],
            input: g_beta.row(a).transpose(),
        })
    }

    /// Rows `row0 … row0 + 2`, `±limit`, from `rows`: the state at step `ks` and the
    /// correction `U_ku`.
    fn write_input_rows(
        &mut self,
        row0: usize,
        ks: usize,
        ku: usize,
        rows: &[InputRow; 3],
        limit: f64,
    ) {
        for (a, r) in rows.iter().enumerate() {
            self.state_row(row0 + a, ks, &r.coeffs, r.constant, -limit, limit);
            self.input_coeffs(row0 + a, ks, ku, &r.coeffs, &r.input);
        }
    }

    /// Neighbour j's state now from its message sent `age` ago: whole MPC periods of its
    /// stabilized error model (the error taken against its reference at the send time, from
    /// the target view predicted back by the age), or of free drift.
    fn neighbour_now(&self, nb: &NeighbourState) -> NeighbourPrediction {
        let steps = self.drift.steps(nb.age_s);
        if nb.drifting {
            return self.drift_now(nb, steps);
        }
        let view = if steps == 0 {
            self.views[0]
        } else {
            self.views[0].predict(-(steps as f64) * self.setup.model.dt_s)
        };
        let rf0 = view.docking_reference(&nb.aim_m);
        let mut xj = State12::zeros();
        xj.fixed_rows_mut::<3>(0)
            .copy_from(&(nb.position_m - rf0.position_m));
        xj.fixed_rows_mut::<3>(3)
            .copy_from(&(nb.velocity_mps - rf0.velocity_mps));
        if steps > 0 {
            xj = mat_pow(&self.setup.model.ad, steps) * xj;
        }
        let reach = match self.setup.neighbour_prediction {
            NeighbourPredictionKind::Stabilized | NeighbourPredictionKind::Saturated => None,
            NeighbourPredictionKind::Limited => Some(Reach {
                position_m: nb.position_m,
                velocity_mps: nb.velocity_mps,
                age_s: nb.age_s,
            }),
        };
        NeighbourPrediction::Stabilized(xj, nb.aim_m, reach)
    }

    /// Free drift of a neighbour's message `steps` periods old.
    fn drift_now(&self, nb: &NeighbourState, steps: usize) -> NeighbourPrediction {
        let mut x = nalgebra::Vector6::zeros();
        x.fixed_rows_mut::<3>(0).copy_from(&nb.position_m);
        x.fixed_rows_mut::<3>(3).copy_from(&nb.velocity_mps);
        NeighbourPrediction::Drift(self.drift.power(steps) * x)
    }

    /// Neighbour slot `jn`'s saturated closed loop from its message, sent `s` whole periods
    /// ago, into `nb_traj`: from the broadcast `(r, ṙ)` at `t = −s Δt` to `t = N Δt`, in
    /// [`ROLLOUT_SUBSTEPS`] steps of `h` per period. The neighbour's inner loop (eq. (17), per
    /// unit mass, with its MPC's correction left out) asks for
    ///
    /// ```text
    ///   a = r̈_d − A_r r − A_v ṙ − K_p Δr − K_v Δṙ
    /// ```
    ///
    /// and gets `sat(a)`, `a` scaled onto the ball of radius `f_max / m`. On the CW plant
    /// (eq. (1)) its error then obeys the error model with the input `w = sat(a) − a`:
    ///
    /// ```text
    ///   Δr̈ = −K_p Δr − K_v Δṙ + w,    [Δr, Δṙ]⁺ = Φ_h [Δr, Δṙ] + Γ_h w,
    /// ```
    ///
    /// the translational block of the model's ZOH over `h`, with `w` held over the substep.
    /// `Δr, Δṙ` are the errors against the port's true reference, whatever its motion; the
    /// reference's values at the substeps are needed only for `a` and the velocity clamp, and
    /// come from the target view at both ends of each period with the jerk between them
    /// constant. After each substep the velocity `ṙ = ṙ_d + Δṙ` is clamped to `±v_max` per LVLH axis,
    /// as the neighbour's own velocity rows hold it (a component already faster is not cut
    /// further). Unsaturated (`w = 0`, no
    /// clamp) the positions at the period ends are those of the paper's stabilized
    /// prediction, up to round-off; saturated, it flies toward its port as fast as it can
    /// and no faster. Its mass, gains and limits are taken to be this servicer's.
    fn rollout(&mut self, jn: usize, nb: &NeighbourState) -> NeighbourPrediction {
        let back = self.drift.steps(nb.age_s);
        if back > ROLLOUT_MAX_AGE_STEPS {
            return self.drift_now(nb, back);
        }
        let n = self.setup.horizon;
        let mut traj = std::mem::take(&mut self.nb_traj);
        let base = jn * (n + 1);
        self.saturated_rollout(
            &nb.aim_m,
            &nb.position_m,
            &nb.velocity_mps,
            back,
            &mut traj[base..base + n + 1],
        );
        self.nb_traj = traj;
        NeighbourPrediction::Rollout
    }

    /// The saturated closed loop of a servicer tracking `port` (target body), from `(r, ṙ)`
    /// (LVLH) at `t = −back Δt`: its `(r, ṙ)` at `t = k Δt`, `k = 0 … N`, into `out` (see
    /// [`Mpc::rollout`] for the model).
    fn saturated_rollout(
        &self,
        port: &Vector3<f64>,
        r0: &Vector3<f64>,
        v0: &Vector3<f64>,
        back: usize,
        out: &mut [Vector6<f64>],
    ) {
        let n = self.setup.horizon;
        let dt = self.setup.model.dt_s;
        let h = dt / ROLLOUT_SUBSTEPS as f64;
        let inner = &self.setup.inner;
        let [kp, kv, _, _] = inner.gains;
        let a_max = self.setup.max_force_n / inner.mass_kg;
        let v_max = self.setup.max_velocity_mps;
        let reference = |m: i64| {
            if m >= 0 {
                self.views[m as usize].docking_reference(port)
            } else {
                self.views[0].predict(m as f64 * dt).docking_reference(port)
            }
        };
        let store = |e: &Vector6<f64>, rf: &crate::control::DockingReference| {
            let mut x = *e;
            for i in 0..3 {
                x[i] += rf.position_m[i];
                x[3 + i] += rf.velocity_mps[i];
            }
            x
        };
        let mut rf0 = reference(-(back as i64));
        let mut e = Vector6::zeros();
        e.fixed_rows_mut::<3>(0).copy_from(&(r0 - rf0.position_m));
        e.fixed_rows_mut::<3>(3).copy_from(&(v0 - rf0.velocity_mps));
        for m in -(back as i64)..n as i64 {
            let rf1 = reference(m + 1);
            if m >= 0 {
                out[m as usize] = store(&e, &rf0);
            }
            let jerk = (rf1.acceleration_mps2 - rf0.acceleration_mps2) / dt;
            let at = |tau: f64| {
                let rd = rf0.position_m
                    + tau * rf0.velocity_mps
                    + (tau * tau / 2.0) * rf0.acceleration_mps2
                    + (tau * tau * tau / 6.0) * jerk;
                let vd = rf0.velocity_mps + tau * rf0.acceleration_mps2 + (tau * tau / 2.0) * jerk;
                let ad = rf0.acceleration_mps2 + tau * jerk;
                (rd, vd, ad)
            };
            // The reference at a substep's end is the next substep's start (the same
            // argument, so the same bits): evaluated once.
            let mut now = at(0.0);
            for sub in 0..ROLLOUT_SUBSTEPS {
                let (rd, vd, ad) = now;
                let dr = e.fixed_rows::<3>(0).into_owned();
                let dv = e.fixed_rows::<3>(3).into_owned();
                let (r, v) = (rd + dr, vd + dv);
                let a = ad - inner.a_r * r - inner.a_v * v - kp * dr - kv * dv;
                let a_norm = a.norm();
                let w = if a_norm > a_max {
                    a * (a_max / a_norm - 1.0)
                } else {
                    Vector3::zeros()
                };
                match &self.rollout_axes {
                    Some(axes) => axes.apply(&mut e, (a_norm > a_max).then_some(&w)),
                    None => e = self.rollout_phi * e + self.rollout_gamma * w,
                }
                now = at((sub + 1) as f64 * h);
                let vd_next = now.1;
                for i in 0..3 {
                    let lim = v_max.max(v[i].abs());
                    let vi = vd_next[i] + e[3 + i];
                    e[3 + i] = vi.clamp(-lim, lim) - vd_next[i];
                }
            }
            rf0 = rf1;
        }
        out[n] = store(&e, &rf0);
    }

    /// `A_d^k x` (its per-axis form when the gains are scalar: the same numbers).
    fn pow_mul(&self, k: usize, x: &State12) -> State12 {
        match &self.pow_axes {
            Some(p) => p[k].mul(x),
            None => self.pow[k] * x,
        }
    }

    /// A neighbour's stabilized prediction at step `k`, `(r, ṙ)`, limited to its reachable
    /// set when `reach` is given. The acceleration bound is `√3 f_max / m` of this servicer
    /// (neighbours are taken to fly under the same limits; a body-axis force box gives at most
    /// √3 times its side along an LVLH axis).
    fn stabilized_state(
        &self,
        xj: &State12,
        port: &Vector3<f64>,
        reach: &Option<Reach>,
        k: usize,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let xk = self.pow_mul(k, xj);
        let rfk = self.views[k].docking_reference(port);
        let r = xk.fixed_rows::<3>(0).into_owned() + rfk.position_m;
        let v = xk.fixed_rows::<3>(3).into_owned() + rfk.velocity_mps;
        match reach {
            None => (r, v),
            Some(reach) => {
                let a = 3f64.sqrt() * self.setup.max_force_n / self.setup.inner.mass_kg;
                let t = k as f64 * self.setup.model.dt_s;
                reach.limit(t, self.setup.max_velocity_mps, a, &r, &v)
            }
        }
    }

    /// Neighbour slot `jn`'s predicted position at step k (`None`: no message yet).
    fn neighbour_position(&self, jn: usize, k: usize) -> Option<Vector3<f64>> {
        match self.nb_pred[jn] {
            NeighbourPrediction::Off => None,
            NeighbourPrediction::Stabilized(xj, port, None) => {
                let rfk = self.views[k].r_ot() * port;
                let r = match &self.pow_axes {
                    Some(p) => p[k].position(&xj),
                    None => position_rows(&self.pow[k], &xj),
                };
                Some(r + rfk)
            }
            NeighbourPrediction::Stabilized(xj, port, reach) => {
                Some(self.stabilized_state(&xj, &port, &reach, k).0)
            }
            NeighbourPrediction::Drift(x) => {
                Some((self.drift.power(k) * x).fixed_rows::<3>(0).into_owned())
            }
            NeighbourPrediction::Rollout => Some(
                self.nb_traj[jn * (self.setup.horizon + 1) + k]
                    .fixed_rows::<3>(0)
                    .into_owned(),
            ),
        }
    }

    /// `n̂ᵀ(r_k − c) ≥ (ρ² + ‖r̄ − c‖²)/(2‖r̄ − c‖)`, the linearized sphere of radius `ρ` about `c`.
    fn sphere_row(
        &mut self,
        row: usize,
        k: usize,
        r_bar: &Vector3<f64>,
        r_d: &Vector3<f64>,
        c: &Vector3<f64>,
        rho: f64,
    ) {
        let d = r_bar - c;
        let dn = d.norm().max(1e-9);
        let nhat = d / dn;
        let lb = (rho * rho + dn * dn) / (2.0 * dn);
        self.keep_out_row(row, k, &nhat, nhat.dot(&(r_d - c)), lb);
    }

    /// `n̂ᵀ Δr_k + e ≥ lb`.
    fn keep_out_row(&mut self, row: usize, k: usize, nhat: &Vector3<f64>, e: f64, lb: f64) {
        self.state_row(row, k, &RowCoeffs::position(nhat), e, lb, f64::INFINITY);
    }

    fn off_row(&mut self, row: usize) {
        if let Some(rows) = &mut self.qp.state_rows {
            rows.rows[row] = StateRow::OFF;
        } else if !self.row_off[row] {
            for c in 0..self.qp.n() {
                self.qp.a[(row, c)] = 0.0;
            }
            self.row_off[row] = true;
        }
        self.qp.lb[row] = f64::NEG_INFINITY;
        self.qp.ub[row] = f64::INFINITY;
    }

    /// Row `row` as `lb ≤ pᵀx_k + qᵀy_k + e ≤ ub` through `X_k = A^k X_0 + Γ_k U`, with
    /// `[x_k; y_k]` the subsystem's six components of `X_k` ([`RowCoeffs`]): its bounds, and
    /// its coefficients on `U`. Block `j < k` of the row is `[p; q]ᵀ A^{k−1−j} B`, from the
    /// Markov parameters. The error model is block-diagonal, so translational rows touch only
    /// the `Δα` columns and rotational rows only the `Δβ` columns; the other half of every
    /// block is zero.
    ///
    /// With scalar gains (`K_p = k_p I` etc.) each Markov block is `[α_d I; β_d I]`, so block
    /// `j` is `α_d p + β_d q`: the row is kept as `(k, p, q)` in the QP's [`StateRows`], and
    /// `A` is not formed. Otherwise the row is written into `A`.
    #[inline]
    fn state_row(&mut self, row: usize, k: usize, c: &RowCoeffs, e: f64, lb: f64, ub: f64) {
        self.state_bounds(row, k, c, e, lb, ub);
        self.row_off[row] = false;
        let s = self.row_scale[row];
        if let Some(rows) = &mut self.qp.state_rows {
            rows.rows[row] = StateRow {
                on: true,
                step: k,
                rotational: c.rotational,
                scale: s,
                // `0 + c`: a coefficient of −0 is stored as +0, so that `A`'s entries hold
                // no negative zeros.
                pq: c.pq.map(|v| 0.0 + v),
                direct: None,
            };
            return;
        }
        self.dense_state_row(row, k, c, s);
    }

    /// The coefficients of [`Mpc::state_row`] written into `A` (gains that are not scalar),
    /// scaled by `s`: a function of its own, so that the path of the kept rows, the common
    /// one, stays a small function.
    #[inline(never)]
    fn dense_state_row(&mut self, row: usize, k: usize, c: &RowCoeffs, s: f64) {
        let m = self.layout.rows;
        let kk = k.min(self.qp.n() / 6);
        let a = self.qp.a.as_mut_slice();
        let o = c.first();
        let cols = if c.rotational { 3..6 } else { 0..3 };
        for j in 0..kk {
            let d = k - 1 - j;
            let blk = &self.markov[d * 72..d * 72 + 72];
            for col in cols.clone() {
                let mut v = 0.0;
                for (i, &ci) in c.pq.iter().enumerate() {
                    if ci != 0.0 {
                        v += ci * blk[(o + i) * 6 + col];
                    }
                }
                a[(6 * j + col) * m + row] = s * v;
            }
        }
        // Blocks k and later hold no state term. Block k holds the direct input term of a
        // row at the start of its hold interval, which `input_coeffs` sets; every other
        // entry there stays zero from `QpProblem::zeros` or `off_row`, since a row's `k` and
        // subsystem never change.
    }

    /// The bounds of the row `lb ≤ pᵀx_k + qᵀy_k + e ≤ ub` of [`Mpc::state_row`], whose
    /// coefficients are already in place: `lb − c`, `ub − c` with `c = e + [p; q]ᵀ [x_k; y_k]`
    /// on the free response `A^k X_0`.
    #[inline]
    fn state_bounds(&mut self, row: usize, k: usize, c: &RowCoeffs, e: f64, lb: f64, ub: f64) {
        let free = &self.free[k].as_slice()[c.first()..c.first() + 6];
        let mut constant = e;
        for (ci, xi) in c.pq.iter().zip(free) {
            constant += ci * xi;
        }
        let s = self.row_scale[row];
        self.qp.lb.as_mut_slice()[row] = s * (lb - constant);
        self.qp.ub.as_mut_slice()[row] = s * (ub - constant);
    }

    /// Add `d` on the subsystem's components of `U_k` to row `row`, whose state part at
    /// step `ks` was just written by [`Mpc::state_row`]: for `ks > k` the entries already
    /// hold the state term of block `k`, for `ks = k` they are set to `0 + d` (the state part
    /// has no block `k`).
    fn input_coeffs(&mut self, row: usize, ks: usize, k: usize, c: &RowCoeffs, d: &Vector3<f64>) {
        if let Some(rows) = &mut self.qp.state_rows {
            rows.rows[row].direct = Some((k, *d));
            return;
        }
        let s = self.row_scale[row];
        // The subsystem's three components of `U_k`: `Δα` (0 … 2) or `Δβ` (3 … 5).
        let offset = if c.rotational { 3 } else { 0 };
        for i in 0..3 {
            let e = &mut self.qp.a[(row, 6 * k + offset + i)];
            let base = if ks > k { *e } else { 0.0 };
            *e = base + s * d[i];
        }
    }
}

/// `(α, β)`: `α[s][d]`, `β[s][d]` per subsystem s (translation, rotation) and lag d.
type ScalarMarkov = ([Vec<f64>; 2], [Vec<f64>; 2]);

/// `α_d`, `β_d` when each subsystem's Markov block `A_d^d B_d` is `[α_d I; β_d I]` (and zero
/// across subsystems), to a relative 1e-14; `None` otherwise.
fn scalar_markov(pow: &[Mat12], bd: &super::model::Mat12x6, n: usize) -> Option<ScalarMarkov> {
    let mut alpha = [vec![0.0; n], vec![0.0; n]];
    let mut beta = [vec![0.0; n], vec![0.0; n]];
    for d in 0..n {
        let blk = pow[d] * bd;
        let scale = blk.amax().max(f64::MIN_POSITIVE);
        for sub in 0..2 {
            let (r0, c0) = (6 * sub, 3 * sub);
            let (al, be) = (blk[(r0, c0)], blk[(r0 + 3, c0)]);
            for i in 0..12 {
                for c in 0..6 {
                    let want = if c / 3 != sub || i / 6 != sub {
                        continue;
                    } else if i - r0 == c - c0 {
                        al
                    } else if i - r0 == c - c0 + 3 {
                        be
                    } else {
                        0.0
                    };
                    if (blk[(i, c)] - want).abs() > 1e-14 * scale {
                        return None;
                    }
                }
            }
            // Nothing across subsystems.
            for i in 0..12 {
                for c in 0..6 {
                    if i / 6 != c / 3 && blk[(i, c)].abs() > 1e-14 * scale {
                        return None;
                    }
                }
            }
            alpha[sub][d] = al;
            beta[sub][d] = be;
        }
    }
    Some((alpha, beta))
}

fn unit_or(v: &Vector3<f64>, fallback: &Vector3<f64>) -> Vector3<f64> {
    let n = v.norm();
    if n > 1e-9 {
        v / n
    } else {
        let f = fallback.norm();
        if f > 1e-9 {
            fallback / f
        } else {
            Vector3::x()
        }
    }
}

/// The position rows 0…2 of `p x`, each summed over the columns in order,
/// `y_i = ((p_i0 x_0 + p_i1 x_1) + …) + p_i11 x_11`, as nalgebra's product sums them (each
/// addition is commutative, so the same bits as `(p * x).fixed_rows::<3>(0)`), without the
/// nine other rows.
fn position_rows(p: &Mat12, x: &State12) -> Vector3<f64> {
    let mut y = Vector3::new(p[(0, 0)] * x[0], p[(1, 0)] * x[0], p[(2, 0)] * x[0]);
    for j in 1..12 {
        for i in 0..3 {
            y[i] += p[(i, j)] * x[j];
        }
    }
    y
}

/// `a^k` by repeated squaring.
fn mat_pow(a: &Mat12, k: usize) -> Mat12 {
    let mut result = Mat12::identity();
    let mut base = *a;
    let mut e = k;
    while e > 0 {
        if e & 1 == 1 {
            result *= base;
        }
        base = base * base;
        e >>= 1;
    }
    result
}

/// The per-axis form of `F = 2 Γᵀ Q̄ Φ` (see `Mpc::f_axes`), if every entry off the pattern is
/// zero and the axes' entries are equal; `None` otherwise.
fn f_per_axis(f: &DMatrix<f64>) -> Option<Vec<[[f64; 2]; 2]>> {
    if f.ncols() != 12 || f.nrows() % 6 != 0 {
        return None;
    }
    let fa: Vec<[[f64; 2]; 2]> = (0..f.nrows() / 6)
        .map(|j| {
            std::array::from_fn(|sg| std::array::from_fn(|a| f[(6 * j + 3 * sg, 6 * sg + 3 * a)]))
        })
        .collect();
    let fits = (0..f.nrows()).all(|r| {
        (0..12).all(|c| {
            let (j, sg, i) = (r / 6, r % 6 / 3, r % 3);
            let (sc, a, ic) = (c / 6, c % 6 / 3, c % 3);
            let v = if sg == sc && i == ic {
                fa[j][sg][a]
            } else {
                0.0
            };
            f[(r, c)] == v
        })
    });
    fits.then_some(fa)
}

/// A 12 × 12 matrix of the error model that acts on each axis of each subsystem alone, as the
/// ZOH transition with scalar gains and its powers do: with the state's index
/// `6σ + 3a + i` (subsystem `σ`, position-like `a = 0` or rate-like `a = 1`, axis `i`),
/// `M[6σ + 3a + i, 6σ + 3b + i] = m[σ][a][b]` and every other entry zero. A product with a
/// state costs 24 multiplications instead of the dense 144.
#[derive(Debug, Clone, Copy, PartialEq)]
struct AxisMat12 {
    m: [[[f64; 2]; 2]; 2],
}

impl AxisMat12 {
    /// The per-axis form of `a`, if every entry off the pattern is zero and the axes' entries
    /// are equal; `None` otherwise.
    fn of(a: &Mat12) -> Option<Self> {
        let s = AxisMat12 {
            m: std::array::from_fn(|sg| {
                std::array::from_fn(|p| {
                    std::array::from_fn(|q| a[(6 * sg + 3 * p, 6 * sg + 3 * q)])
                })
            }),
        };
        let fits = (0..12).all(|r| {
            (0..12).all(|c| {
                let (sr, pr, ir) = (r / 6, r % 6 / 3, r % 3);
                let (sc, pc, ic) = (c / 6, c % 6 / 3, c % 3);
                let v = if sr == sc && ir == ic {
                    s.m[sr][pr][pc]
                } else {
                    0.0
                };
                a[(r, c)] == v
            })
        });
        fits.then_some(s)
    }

    /// `M x`: each entry the dense product's sum with its zero terms left out, in the same
    /// order, so the same number (up to the sign of a zero result).
    fn mul(&self, x: &State12) -> State12 {
        let mut y = State12::zeros();
        for (sg, m) in self.m.iter().enumerate() {
            for i in 0..3 {
                let (p, v) = (x[6 * sg + i], x[6 * sg + 3 + i]);
                y[6 * sg + i] = m[0][0] * p + m[0][1] * v;
                y[6 * sg + 3 + i] = m[1][0] * p + m[1][1] * v;
            }
        }
        y
    }

    /// The first three entries of `M x` (the position), as [`AxisMat12::mul`] gives them.
    fn position(&self, x: &State12) -> Vector3<f64> {
        let m = &self.m[0];
        Vector3::from_fn(|i, _| m[0][0] * x[i] + m[0][1] * x[3 + i])
    }
}

/// A 12 × 6 input matrix of the error model that acts on each axis alone: the correction
/// `3σ + i` (subsystem `σ`, axis `i`) enters state `6σ + 3a + i` with `g[σ][a]`, nothing else.
#[derive(Debug, Clone, Copy, PartialEq)]
struct AxisInput12 {
    g: [[f64; 2]; 2],
}

impl AxisInput12 {
    /// The per-axis form of `b`, or `None`.
    fn of(b: &super::model::Mat12x6) -> Option<Self> {
        let s = AxisInput12 {
            g: std::array::from_fn(|sg| std::array::from_fn(|p| b[(6 * sg + 3 * p, 3 * sg)])),
        };
        let fits = (0..12).all(|r| {
            (0..6).all(|c| {
                let (sr, pr, ir) = (r / 6, r % 6 / 3, r % 3);
                let v = if sr == c / 3 && ir == c % 3 {
                    s.g[sr][pr]
                } else {
                    0.0
                };
                b[(r, c)] == v
            })
        });
        fits.then_some(s)
    }

    /// `B u`, as the dense product gives it.
    fn mul(&self, u: &Input6) -> State12 {
        State12::from_fn(|r, _| self.g[r / 6][r % 6 / 3] * u[3 * (r / 6) + r % 3])
    }
}

/// A translational transition `[Δr, Δṙ]⁺ = Φ [Δr, Δṙ] + Γ w` that acts on each axis alone:
/// `Φ = [[φ_rr I, φ_rv I], [φ_vr I, φ_vv I]]` and `Γ = [γ_r I; γ_v I]`, as the error model's
/// ZOH is with scalar gains. Each axis then costs six products instead of the dense 54.
#[derive(Debug, Clone, Copy, PartialEq)]
struct AxisStep {
    phi: [[f64; 2]; 2],
    gamma: [f64; 2],
}

impl AxisStep {
    /// The per-axis form of `(Φ, Γ)`, if every entry off the per-axis pattern is zero and
    /// the three axes' entries are equal; `None` otherwise.
    fn of(phi: &Matrix6<f64>, gamma: &SMatrix<f64, 6, 3>) -> Option<AxisStep> {
        let s = AxisStep {
            phi: [[phi[(0, 0)], phi[(0, 3)]], [phi[(3, 0)], phi[(3, 3)]]],
            gamma: [gamma[(0, 0)], gamma[(3, 0)]],
        };
        let phi_fits = (0..6).all(|i| {
            (0..6).all(|j| {
                let v = if i % 3 == j % 3 {
                    s.phi[i / 3][j / 3]
                } else {
                    0.0
                };
                phi[(i, j)] == v
            })
        });
        let gamma_fits = (0..6).all(|i| {
            (0..3).all(|c| gamma[(i, c)] == if i % 3 == c { s.gamma[i / 3] } else { 0.0 })
        });
        (phi_fits && gamma_fits).then_some(s)
    }

    /// `e ← Φ e + Γ w` (`w` = `None`: zero). Each sum is the dense product's with its zero
    /// terms left out, in the same order, so it is the same number (up to the sign of a zero
    /// result).
    fn apply(&self, e: &mut Vector6<f64>, w: Option<&Vector3<f64>>) {
        let [[rr, rv], [vr, vv]] = self.phi;
        for i in 0..3 {
            let (dr, dv) = (e[i], e[3 + i]);
            let (mut r, mut v) = (rr * dr + rv * dv, vr * dr + vv * dv);
            if let Some(w) = w {
                r += self.gamma[0] * w[i];
                v += self.gamma[1] * w[i];
            }
            e[i] = r;
            e[3 + i] = v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::{Agent, Measurements};
    use crate::plant::{exact_own_state, exact_target_view, Truth};
    use crate::scenario::Scenario;

    /// The scalar-gain state rows give the same QP as the general path, which writes `A` from
    /// the Markov parameters.
    #[test]
    fn scalar_markov_path_matches_general_path() {
        let sc = Scenario::paper();
        let truth = Truth::new(&sc);
        let slots: Vec<Option<NeighbourState>> = (1..3)
            .map(|j| {
                let own = exact_own_state(&truth, j);
                Some(NeighbourState::new(
                    own.position_m,
                    own.velocity_mps,
                    sc.servicers[j].docking_port_m,
                ))
            })
            .collect();
        let meas = Measurements::complete(&exact_own_state(&truth, 0), &exact_target_view(&truth));
        let mut agent = Agent::new(sc.agent_config(0).unwrap()).unwrap();
        agent.sense(0.0, &meas);
        agent.plan(0.0, &slots);
        agent.plan(0.0, &slots);
        let fast = agent.mpc().last_qp().clone();
        assert!(fast.given_rows().is_some(), "paper gains are scalar");
        let mut general = Agent::new(sc.agent_config(0).unwrap()).unwrap();
        let (n, m) = (general.mpc.qp.n(), general.mpc.qp.m());
        general.mpc.qp.state_rows = None;
        general.mpc.qp.a = DMatrix::zeros(m, n);
        general.sense(0.0, &meas);
        general.plan(0.0, &slots);
        general.plan(0.0, &slots);
        let slow = general.mpc().last_qp();
        let da = (&fast.a - &slow.a).amax();
        assert!(da < 1e-12 * fast.a.amax(), "A differs by {da}");
        for i in 0..fast.m() {
            for (x, y) in [(fast.lb[i], slow.lb[i]), (fast.ub[i], slow.ub[i])] {
                assert!(
                    x == y || (x - y).abs() < 1e-12 * x.abs().max(1.0),
                    "row {i}: {x} vs {y}"
                );
            }
        }
    }

    /// A twin is the MPC that the build gives, to the bit: over the approach of the robust
    /// scenario (each servicer with its own corridor), the twin of servicer 1's MPC for
    /// servicer 2's setup forms the same QPs and plans as the MPC built for it. A setup that
    /// builds another MPC, or an MPC that has stepped, gets none.
    #[test]
    fn a_twin_is_the_built_mpc() {
        let text = include_str!("../../../../../scenarios/paper-mc.toml");
        let sc = Scenario::from_toml_str(text, std::path::Path::new("paper-mc.toml")).unwrap();
        let truth = Truth::new(&sc);
        let (cfg0, cfg1) = (sc.agent_config(0).unwrap(), sc.agent_config(1).unwrap());
        assert_ne!(cfg0.mpc.corridor, cfg1.mpc.corridor, "ports differ");
        let first = Agent::new(cfg0.clone()).unwrap();
        let mut built = Agent::new(cfg1.clone()).unwrap();
        let mut twin = Agent::new_among(cfg1.clone(), std::slice::from_ref(&first)).unwrap();
        let slots: Vec<Option<NeighbourState>> = [0, 2]
            .iter()
            .map(|&j| {
                let own = exact_own_state(&truth, j);
                Some(NeighbourState::new(
                    own.position_m,
                    own.velocity_mps,
                    sc.servicers[j].docking_port_m,
                ))
            })
            .collect();
        let mut own = exact_own_state(&truth, 1);
        for k in 0..30 {
            own.position_m *= 0.9;
            let meas = Measurements::complete(&own, &exact_target_view(&truth));
            let t = f64::from(k) * 0.1;
            built.sense(t, &meas);
            twin.sense(t, &meas);
            // Everything but the wall times.
            let untimed = |mut r: crate::agent::MpcReport| {
                r.plan_us = 0.0;
                if let Some(o) = r.outcome.as_mut() {
                    (o.assembly_us, o.solve_us) = (0.0, 0.0);
                }
                format!("{r:?}")
            };
            let (a, b) = (built.plan(t, &slots), twin.plan(t, &slots));
            assert_eq!(untimed(a), untimed(b), "step {k}");
            let (qa, qb) = (built.mpc().last_qp(), twin.mpc().last_qp());
            assert!(qa.h == qb.h && qa.f == qb.f && qa.lb == qb.lb && qa.ub == qb.ub);
            assert_eq!(qa.a, qb.a);
        }
        assert!(built.mpc.twin(&cfg1.mpc).unwrap().is_none(), "stepped");
        let mut other = cfg1.mpc.clone();
        other.horizon += 1;
        assert!(first.mpc.twin(&other).unwrap().is_none(), "another horizon");
        other = cfg1.mpc.clone();
        other.corridor = None;
        assert!(first.mpc.twin(&other).unwrap().is_none(), "no corridor");
    }

    /// With the paper's scalar gains `A_d^k` and `(A_d, B_d)` act per axis, and their
    /// per-axis products are the dense ones for random states and inputs; a matrix off the
    /// pattern has no per-axis form.
    #[test]
    fn per_axis_model_products_are_the_dense_ones() {
        let sc = Scenario::paper();
        let agent = Agent::new(sc.agent_config(0).unwrap()).unwrap();
        let mpc = &agent.mpc;
        let pows = mpc.pow_axes.as_ref().expect("scalar gains act per axis");
        let (ad, bd) = mpc.model_axes.expect("scalar gains act per axis");
        let mut rnd = crate::math::xorshift(11);
        for _ in 0..500 {
            let x = State12::from_fn(|_, _| 4.0 * rnd());
            let u = Input6::from_fn(|_, _| rnd());
            for (p, dense) in pows.iter().zip(&mpc.pow) {
                assert_eq!(p.mul(&x), dense * x);
                assert_eq!(p.position(&x), position_rows(dense, &x));
            }
            assert_eq!(
                ad.mul(&x) + bd.mul(&u),
                mpc.setup.model.ad * x + mpc.setup.model.bd * u
            );
            let dense = &mpc.f_of_x0 * DVector::from_column_slice(x.as_slice());
            let fa = mpc.f_axes.as_ref().expect("scalar gains act per axis");
            for (j, fj) in fa.iter().enumerate() {
                for (sg, [f0, f1]) in fj.iter().enumerate() {
                    for i in 0..3 {
                        let got = f0 * x[6 * sg + i] + f1 * x[6 * sg + 3 + i];
                        assert_eq!(got, dense[6 * j + 3 * sg + i]);
                    }
                }
            }
        }
        let mut f = mpc.f_of_x0.clone();
        f[(0, 7)] = 1e-3;
        assert_eq!(f_per_axis(&f), None);
        let mut coupled = mpc.setup.model.ad;
        coupled[(0, 7)] = 1e-3;
        assert_eq!(AxisMat12::of(&coupled), None);
        let mut uneven = mpc.setup.model.ad;
        uneven[(1, 4)] += 1e-12;
        assert_eq!(AxisMat12::of(&uneven), None);
        let mut crossed = mpc.setup.model.bd;
        crossed[(0, 4)] = 1e-3;
        assert_eq!(AxisInput12::of(&crossed), None);
    }

    /// With the paper's scalar gains the rollout's `(Φ_h, Γ_h)` act per axis, and the
    /// per-axis step gives the dense product's numbers for random errors and inputs; a
    /// coupled `Φ` has no per-axis form.
    #[test]
    fn per_axis_rollout_step_is_the_dense_one() {
        let sc = Scenario::paper();
        let agent = Agent::new(sc.agent_config(0).unwrap()).unwrap();
        let (phi, gamma) = (agent.mpc.rollout_phi, agent.mpc.rollout_gamma);
        let axes = AxisStep::of(&phi, &gamma).expect("scalar gains act per axis");
        assert_eq!(agent.mpc.rollout_axes, Some(axes));
        let mut rnd = crate::math::xorshift(7);
        for _ in 0..2000 {
            let e = Vector6::from_fn(|_, _| 4.0 * rnd());
            let w = Vector3::from_fn(|_, _| rnd());
            let mut got = e;
            axes.apply(&mut got, Some(&w));
            assert_eq!(got, phi * e + gamma * w);
            let mut free = e;
            axes.apply(&mut free, None);
            assert_eq!(free, phi * e + gamma * Vector3::zeros());
        }
        let mut coupled = phi;
        coupled[(0, 1)] = 1e-3;
        assert_eq!(AxisStep::of(&coupled, &gamma), None);
        let mut uneven = phi;
        uneven[(2, 2)] += 1e-12;
        assert_eq!(AxisStep::of(&uneven, &gamma), None);
    }
}

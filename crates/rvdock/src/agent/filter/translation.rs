//! The Kalman filter of the relative translation, with the actuator errors as states.
//!
//! State `x = [r, ṙ, b, s, θ]` (15): the LVLH position and rotating-frame velocity; and, in
//! the body frame, an acceleration bias `b` (m/s²), per-axis scale factors `s` (1) and a
//! misalignment rotation vector `θ` (rad). The model is the controller's CW equation (paper
//! eq. (1)) driven by the delivered acceleration `a_b`, a function of the commanded
//! acceleration `u = f/m` (the saturated body force the actuators report, over the nominal
//! mass):
//!
//! ```text
//!   r̈ = A_v ṙ + A_r r + R_OC a_b + w_a,    a_b = (I + θ^×)(I + diag(s)) u + b,
//!   ḃ = w_b,   ṡ = w_s,   θ̇ = w_θ
//! ```
//!
//! `R_OC = R_OI R̂` uses the estimated attitude at the start of the step and is held over it
//! (as the plant holds the force). This is the plant's actuator chain: a thruster assembly
//! `E = exp(θ^×) diag(1 + ε)` on a vehicle of true mass `m(1 + δ)` delivers
//! `E u/(1 + δ)`, i.e. `s_k = (1 + ε_k)/(1 + δ) − 1` and the misalignment `θ` (to first order
//! in `θ`). The bias `b` takes the rest (the truth's departure from CW). Near docking the
//! servicer's body follows the target's, the force is nearly constant in the body frame,
//! and so is the whole bias `a_b − u` ([`TranslationState::bias_mps2`], what the controller
//! needs for offset-free tracking); `s` and `θ` become separable from `b` as the command
//! varies.
//!
//! Discretized exactly for a zero-order hold over `h`: the core `[r, ṙ]` by
//! `Φ = exp(A_c h)`, `A_c = [[0, I], [A_r, A_v]]`, the held acceleration by
//! `Γ = ∫₀ʰ exp(A_c σ) dσ [0; I]`:
//!
//! ```text
//!   [r, ṙ]⁺ = Φ [r, ṙ] + Γ R_OC a_b,    F = [[Φ, Γ R_OC ∂a_b/∂(b, s, θ)], [0, I]],
//!   ∂a_b/∂(b, s, θ) = [I, (I + θ̂^×) diag(u), −((I + diag(ŝ)) u)^×]
//! ```
//!
//! The parameters reach the core only through the three axes of `a_b`: `F`'s parameter block
//! is the channel `C = Γ R_OC` times `D = ∂a_b/∂(b, s, θ)`.
//!
//! **The covariance is propagated when it is used**, at a measurement update or when it is
//! read ([`TranslationModel::covariance`]), not at every step: the relative navigation
//! delivers at a tenth of the step rate by default (10 Hz against 100 Hz), and nothing reads
//! `P` in between. The mean is
//! propagated at every step as above. The `n` steps since `P` was last propagated have the
//! exact transition
//!
//! ```text
//!   F₁…ₙ = [[Φⁿ, G], [0, I]],    G = Σₖ Φⁿ⁻¹⁻ᵏ C_k D_k = Φⁿ W,    W = Σₖ Φ⁻⁽ᵏ⁺¹⁾ Γ R_OC,k D_k
//! ```
//!
//! (`k = 0 … n−1`; `Φ⁻ʲ Γ` and `Φʲ` are tabulated for the nominal step), so each step adds
//! one 6×3 by 3×9 product to `W`. At use, `P ← F₁…ₙ P F₁…ₙᵀ + Q_Δ` over the span's length
//! `Δ = n h`: the transition of the span is exact. Its process noise is the kinematic form of
//! `Δ` on the core (the exact discretization of white acceleration on a double integrator,
//! so the sum of the steps' to `O(n_orbit h)`), the walks `Q_p = diag(q²) Δ` on the
//! parameters, and the coupling the steps give the walks through the parameter block: a walk
//! added at the end of step `k` reaches the core through `G_{k+1…n}`, which for a steady
//! channel (and `Φ ≈ I` over the span) is `(n − 1 − k)/n G`, so that summed over the steps
//!
//! ```text
//!   Q_cp = (n − 1)/(2n) G Q_p,    Q_cc += (n − 1)(2n − 1)/(6n²) G Q_p Gᵀ
//! ```
//!
//! (none for `n = 1`: one step is the step-by-step filter). What remains is the channel's
//! change over the span times the walks, well inside the walks' own effect (the test
//! `span_covariance_is_the_product_of_its_steps` holds it to a hundredth of `Q_Δ` for random
//! commands and attitudes at every step). A span is closed after [`DEFERRED_STEPS`] steps,
//! and at a step of another length.
//!
//! The process noise: `w_a` white with density `q_a` per LVLH axis (the kinematic
//! `q_a² [[h³/3, h²/2], [h²/2, h]]` on `[r, ṙ]`), random walks of densities `q_b`, `q_s`,
//! `q_θ`. The relative navigation measures `r` and `ṙ` (either or both), `H` the matching
//! rows of `[I₆ 0]`.
//!
//! Priors: `r`, `ṙ` from the first fix (its 1-σ); `b` with `σ_b`; `s` with the covariance
//! `σ_δ² 1 1ᵀ + σ_ε² I` of a common mass error and independent scale errors (first order);
//! `θ` with `σ_θ² I`.

use nalgebra::{Matrix, Matrix3, SMatrix, SVector, Vector3};

use super::history::Model;
use super::linalg::{
    joseph_update, kinematic_q, propagate_factored, propagate_transition, BlockNoise,
};
use crate::control::model::{zoh, Mat12, Mat12x6};
use crate::math::so3;

/// The number of states.
pub const N: usize = 15;
/// The most steps the covariance waits for before it is propagated.
pub const DEFERRED_STEPS: usize = 16;
/// 15 × 15.
pub type Mat15 = SMatrix<f64, N, N>;

/// The translation filter's mean and covariance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TranslationState {
    /// `[r, ṙ, b, s, θ]`.
    pub x: SVector<f64, N>,
    /// Its covariance at the end of the last propagated span: [`TranslationModel::covariance`]
    /// gives it at the state's own time.
    pub(crate) p: Mat15,
    /// The commanded acceleration `u` of the last step (m/s², body).
    pub u_mps2: Vector3<f64>,
    /// The steps `P` has not been propagated over yet.
    pub(crate) pending: PendingSpan,
}

/// The steps since the covariance was last propagated ([`TranslationModel::covariance`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct PendingSpan {
    /// `n`, each of the model's nominal step.
    steps: usize,
    /// `W = Σₖ Φ⁻⁽ᵏ⁺¹⁾ Γ R_OC,k D_k`.
    w: SMatrix<f64, 6, 9>,
}

/// `∂a_b/∂(b, s, θ)` at the parameters of `x` and the command `u`.
fn drive_jacobian(x: &SVector<f64, N>, u: &Vector3<f64>) -> SMatrix<f64, 3, 9> {
    let s = x.fixed_rows::<3>(9).into_owned();
    let th = x.fixed_rows::<3>(12).into_owned();
    let mut j = SMatrix::<f64, 3, 9>::zeros();
    j.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&Matrix3::identity());
    j.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&((Matrix3::identity() + so3::hat(&th)) * Matrix3::from_diagonal(u)));
    j.fixed_view_mut::<3, 3>(0, 6)
        .copy_from(&(-so3::hat(&(u + u.component_mul(&s)))));
    j
}

/// `a_b = (I + θ^×)(I + diag(s)) u + b`.
fn delivered(x: &SVector<f64, N>, u: &Vector3<f64>) -> Vector3<f64> {
    let b = x.fixed_rows::<3>(6).into_owned();
    let s = x.fixed_rows::<3>(9).into_owned();
    let th = x.fixed_rows::<3>(12).into_owned();
    let us = u + u.component_mul(&s);
    us + th.cross(&us) + b
}

impl TranslationState {
    /// `r` (m, LVLH).
    pub fn position_m(&self) -> Vector3<f64> {
        self.x.fixed_rows::<3>(0).into_owned()
    }
    /// `ṙ` (m/s, LVLH).
    pub fn velocity_mps(&self) -> Vector3<f64> {
        self.x.fixed_rows::<3>(3).into_owned()
    }
    /// The body-frame acceleration bias at the last command, `a_b − u` (m/s²): what the
    /// delivered acceleration departs from the commanded one by.
    pub fn bias_mps2(&self) -> Vector3<f64> {
        delivered(&self.x, &self.u_mps2) - self.u_mps2
    }
}

/// One step's input: the held rotation and command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TranslationInput {
    /// `R_OC = R_OI R̂` at the start of the step.
    pub r_oc: Matrix3<f64>,
    /// `u = f/m` (m/s², body).
    pub u_mps2: Vector3<f64>,
    /// Step (s).
    pub dt_s: f64,
}

/// A relative-navigation measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelativeFix {
    /// Measured `r` (m, LVLH).
    pub position_m: Option<Vector3<f64>>,
    /// Measured `ṙ` (m/s, LVLH).
    pub velocity_mps: Option<Vector3<f64>>,
}

/// The tuning of the translation filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TranslationTuning {
    /// 1-σ of a measured position, per axis (m).
    pub position_sigma_m: f64,
    /// 1-σ of a measured velocity, per axis (m/s).
    pub velocity_sigma_mps: f64,
    /// `q_a`: white acceleration noise density, per LVLH axis (m/s² per √Hz).
    pub accel_noise: f64,
    /// `q_b`: random-walk density of `b`, per body axis (m/s² per √s).
    pub bias_walk: f64,
    /// `q_s`: random-walk density of `s` (1 per √s).
    pub scale_walk: f64,
    /// `q_θ`: random-walk density of `θ` (rad per √s).
    pub misalignment_walk: f64,
    /// Prior 1-σ of `b` (m/s²).
    pub bias_prior_mps2: f64,
    /// Prior 1-σ of the mass error `δ` common to every axis of `s` (1).
    pub mass_prior: f64,
    /// Prior 1-σ of the per-axis scale errors `ε` (1).
    pub scale_prior: f64,
    /// Prior 1-σ of `θ`, per axis (rad).
    pub misalignment_prior_rad: f64,
}

/// The model of the delayed-measurement ring ([`super::history`]) for the translation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TranslationModel {
    a_c: SMatrix<f64, 6, 6>,
    tuning: TranslationTuning,
    /// The step of the cached `Φ`, `Γ`.
    dt_s: f64,
    phi: SMatrix<f64, 6, 6>,
    gamma: SMatrix<f64, 6, 3>,
    /// `Φʲ`, `j = 0 … DEFERRED_STEPS`.
    phi_pow: [SMatrix<f64, 6, 6>; DEFERRED_STEPS + 1],
    /// `Φ⁻⁽ʲ⁺¹⁾ Γ`, `j = 0 … DEFERRED_STEPS − 1`.
    phi_inv_gamma: [SMatrix<f64, 6, 3>; DEFERRED_STEPS],
}

impl TranslationModel {
    /// The model for the CW matrices `A_v`, `A_r`, at a nominal step `dt_s`.
    pub fn new(
        a_v: &Matrix3<f64>,
        a_r: &Matrix3<f64>,
        tuning: TranslationTuning,
        dt_s: f64,
    ) -> Self {
        let mut a_c = SMatrix::<f64, 6, 6>::zeros();
        a_c.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&Matrix3::identity());
        a_c.fixed_view_mut::<3, 3>(3, 0).copy_from(a_r);
        a_c.fixed_view_mut::<3, 3>(3, 3).copy_from(a_v);
        let (phi, gamma) = discretize(&a_c, dt_s);
        let (phi_inv, _) = discretize(&a_c, -dt_s);
        let mut phi_pow = [SMatrix::<f64, 6, 6>::identity(); DEFERRED_STEPS + 1];
        for j in 1..=DEFERRED_STEPS {
            phi_pow[j] = phi * phi_pow[j - 1];
        }
        let mut phi_inv_gamma = [phi_inv * gamma; DEFERRED_STEPS];
        for j in 1..DEFERRED_STEPS {
            phi_inv_gamma[j] = phi_inv * phi_inv_gamma[j - 1];
        }
        Self {
            a_c,
            tuning,
            dt_s,
            phi,
            gamma,
            phi_pow,
            phi_inv_gamma,
        }
    }

    /// The covariance of `st` at its own time: its pending span propagated.
    pub fn covariance(&self, st: &TranslationState) -> Mat15 {
        let mut settled = *st;
        self.settle(&mut settled);
        settled.p
    }

    /// The covariance of [`TranslationState::bias_mps2`]: `T P Tᵀ` with
    /// `T = [0, ∂a_b/∂(b, s, θ)]`. A pending span changes the parameter block by its walks
    /// alone, so this needs no propagation.
    pub fn bias_covariance(&self, st: &TranslationState) -> Matrix3<f64> {
        let j = drive_jacobian(&st.x, &st.u_mps2);
        let mut pp = st.p.fixed_view::<9, 9>(6, 6).into_owned();
        if st.pending.steps > 0 {
            let walks = self.noise(self.span_s(&st.pending)).walks;
            for m in 0..9 {
                pp[(m, m)] += walks[m];
            }
        }
        j * pp * j.transpose()
    }

    /// The length of a pending span (s).
    fn span_s(&self, span: &PendingSpan) -> f64 {
        span.steps as f64 * self.dt_s
    }

    /// Propagate `P` over the pending span (the module's § on deferred propagation).
    fn settle(&self, st: &mut TranslationState) {
        let n = st.pending.steps;
        if n == 0 {
            return;
        }
        let e = self.phi_pow[n];
        let g = e * st.pending.w;
        let q = self.noise(self.span_s(&st.pending));
        propagate_transition::<N, 9>(&mut st.p, &e, &g, &q);
        // The walks' coupling over the span (the module's § on deferred propagation).
        let nf = n as f64;
        let (c1, c2) = (
            (nf - 1.0) / (2.0 * nf),
            (nf - 1.0) * (2.0 * nf - 1.0) / (6.0 * nf * nf),
        );
        let gq: SMatrix<f64, 6, 9> = g * Matrix::from_diagonal(&q.walks);
        let qcc: SMatrix<f64, 6, 6> = gq * g.transpose() * c2;
        for j in 0..6 {
            for i in j..6 {
                let v = st.p[(i, j)] + qcc[(i, j)];
                st.p[(i, j)] = v;
                st.p[(j, i)] = v;
            }
            for m in 0..9 {
                let v = st.p[(j, 6 + m)] + c1 * gq[(j, m)];
                st.p[(j, 6 + m)] = v;
                st.p[(6 + m, j)] = v;
            }
        }
        st.pending = PendingSpan::default();
    }

    /// `Φ` and `Γ` for the nominal step.
    pub fn transition(&self) -> (SMatrix<f64, 6, 6>, SMatrix<f64, 6, 3>) {
        (self.phi, self.gamma)
    }

    /// The full `F` for an input at the state `x` (for tests and tools; the filter
    /// propagates by blocks).
    pub fn jacobian(&self, x: &SVector<f64, N>, u: &TranslationInput) -> Mat15 {
        let (phi, c, d) = self.blocks(x, u);
        let mut f = Mat15::identity();
        f.fixed_view_mut::<6, 6>(0, 0).copy_from(&phi);
        f.fixed_view_mut::<6, 9>(0, 6).copy_from(&(c * d));
        f
    }

    /// `Φ` and the two factors of the parameter block `Γ R_OC ∂a_b/∂(b, s, θ)` of `F`: the
    /// channel `Γ R_OC` (6×3) and `∂a_b/∂(b, s, θ)` (3×9).
    fn blocks(
        &self,
        x: &SVector<f64, N>,
        u: &TranslationInput,
    ) -> (SMatrix<f64, 6, 6>, SMatrix<f64, 6, 3>, SMatrix<f64, 3, 9>) {
        let (phi, gamma) = self.discrete(u.dt_s);
        (phi, gamma * u.r_oc, drive_jacobian(x, &u.u_mps2))
    }

    /// The process noise over `dt_s`.
    pub fn process_noise(&self, dt_s: f64) -> Mat15 {
        self.noise(dt_s).dense()
    }

    /// [`Self::process_noise`] by its non-zero entries.
    fn noise(&self, dt_s: f64) -> BlockNoise<9> {
        let t = &self.tuning;
        let mut walks = SVector::<f64, 9>::zeros();
        for k in 0..3 {
            walks[k] = t.bias_walk * t.bias_walk * dt_s;
            walks[3 + k] = t.scale_walk * t.scale_walk * dt_s;
            walks[6 + k] = t.misalignment_walk * t.misalignment_walk * dt_s;
        }
        BlockNoise {
            kinematic: kinematic_q(t.accel_noise, dt_s),
            walks,
        }
    }

    fn discrete(&self, dt_s: f64) -> (SMatrix<f64, 6, 6>, SMatrix<f64, 6, 3>) {
        if dt_s == self.dt_s {
            (self.phi, self.gamma)
        } else {
            discretize(&self.a_c, dt_s)
        }
    }
}

/// `Φ = exp(A_c h)` and `Γ = ∫₀ʰ exp(A_c σ) dσ [0; I]`, from the exponential of the augmented
/// matrix ([`zoh`]).
fn discretize(a_c: &SMatrix<f64, 6, 6>, dt_s: f64) -> (SMatrix<f64, 6, 6>, SMatrix<f64, 6, 3>) {
    let mut a = Mat12::zeros();
    a.fixed_view_mut::<6, 6>(0, 0).copy_from(a_c);
    let mut b = Mat12x6::zeros();
    b.fixed_view_mut::<3, 3>(3, 0)
        .copy_from(&Matrix3::identity());
    let (ad, bd) = zoh(&a, &b, dt_s);
    (
        ad.fixed_view::<6, 6>(0, 0).into_owned(),
        bd.fixed_view::<6, 3>(0, 0).into_owned(),
    )
}

impl Model for TranslationModel {
    type State = TranslationState;
    type Input = TranslationInput;
    type Meas = RelativeFix;

    fn slot(_m: &RelativeFix) -> usize {
        0
    }

    fn propagate(&self, st: &mut TranslationState, u: &TranslationInput) {
        let (phi, gamma) = self.discrete(u.dt_s);
        if u.dt_s == self.dt_s {
            if st.pending.steps == DEFERRED_STEPS {
                self.settle(st);
            }
            let pending = &mut st.pending;
            let v = self.phi_inv_gamma[pending.steps] * u.r_oc;
            pending.w += v * drive_jacobian(&st.x, &u.u_mps2);
            pending.steps += 1;
        } else {
            self.settle(st);
            let (c, d) = (gamma * u.r_oc, drive_jacobian(&st.x, &u.u_mps2));
            propagate_factored::<N, 9>(&mut st.p, &phi, &c, &d, &self.noise(u.dt_s));
        }
        let core = phi * st.x.fixed_rows::<6>(0) + gamma * (u.r_oc * delivered(&st.x, &u.u_mps2));
        st.x.fixed_rows_mut::<6>(0).copy_from(&core);
        st.u_mps2 = u.u_mps2;
    }

    fn update(&self, st: &mut TranslationState, m: &RelativeFix) -> Option<(f64, usize)> {
        self.settle(st);
        let t = &self.tuning;
        let mut dx = SVector::<f64, N>::zeros();
        let (r_hat, v_hat) = (st.position_m(), st.velocity_mps());
        let nis = match (m.position_m, m.velocity_mps) {
            (Some(r), Some(v)) => {
                let mut y = SVector::<f64, 6>::zeros();
                y.fixed_rows_mut::<3>(0).copy_from(&(r - r_hat));
                y.fixed_rows_mut::<3>(3).copy_from(&(v - v_hat));
                let mut rm = SMatrix::<f64, 6, 6>::zeros();
                for k in 0..3 {
                    rm[(k, k)] = t.position_sigma_m.powi(2);
                    rm[(3 + k, 3 + k)] = t.velocity_sigma_mps.powi(2);
                }
                (joseph_update(&mut dx, &mut st.p, 0, &y, &rm)?, 6)
            }
            (Some(r), None) => (
                update3(&mut dx, &mut st.p, 0, &(r - r_hat), t.position_sigma_m)?,
                3,
            ),
            (None, Some(v)) => (
                update3(&mut dx, &mut st.p, 3, &(v - v_hat), t.velocity_sigma_mps)?,
                3,
            ),
            (None, None) => return None,
        };
        st.x += dx;
        Some(nis)
    }

    fn init(&mut self, m: &RelativeFix, _tick: u64) -> Option<TranslationState> {
        let (r, v) = (m.position_m?, m.velocity_mps?);
        let t = &self.tuning;
        let mut x = SVector::<f64, N>::zeros();
        x.fixed_rows_mut::<3>(0).copy_from(&r);
        x.fixed_rows_mut::<3>(3).copy_from(&v);
        let mut p = Mat15::zeros();
        for i in 0..3 {
            p[(i, i)] = t.position_sigma_m.powi(2);
            p[(3 + i, 3 + i)] = t.velocity_sigma_mps.powi(2);
            p[(6 + i, 6 + i)] = t.bias_prior_mps2.powi(2);
            for j in 0..3 {
                p[(9 + i, 9 + j)] = t.mass_prior.powi(2);
            }
            p[(9 + i, 9 + i)] += t.scale_prior.powi(2);
            p[(12 + i, 12 + i)] = t.misalignment_prior_rad.powi(2);
        }
        Some(TranslationState {
            x,
            p,
            u_mps2: Vector3::zeros(),
            pending: PendingSpan::default(),
        })
    }
}

/// A 3-row update on the rows `off..off + 3` of the state.
fn update3(
    dx: &mut SVector<f64, N>,
    p: &mut Mat15,
    off: usize,
    y: &Vector3<f64>,
    sigma: f64,
) -> Option<f64> {
    let r = Matrix3::identity() * sigma * sigma;
    joseph_update(dx, p, off, y, &r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::inner::cw_matrices;

    const N_RADPS: f64 = 1.1e-3;

    fn tuning() -> TranslationTuning {
        TranslationTuning {
            position_sigma_m: 0.01,
            velocity_sigma_mps: 0.001,
            accel_noise: 1e-3,
            bias_walk: 1e-3,
            scale_walk: 0.0,
            misalignment_walk: 0.0,
            bias_prior_mps2: 0.01,
            mass_prior: 0.0,
            scale_prior: 0.0,
            misalignment_prior_rad: 0.0,
        }
    }

    /// The closed-form Clohessy–Wiltshire transition (x radial, y along-track, z normal).
    fn cw_closed_form(n: f64, t: f64) -> SMatrix<f64, 6, 6> {
        let (s, c) = (n * t).sin_cos();
        #[rustfmt::skip]
        let m = SMatrix::<f64, 6, 6>::from_row_slice(&[
            4.0 - 3.0 * c, 0.0, 0.0, s / n, 2.0 * (1.0 - c) / n, 0.0,
            6.0 * (s - n * t), 1.0, 0.0, -2.0 * (1.0 - c) / n, (4.0 * s - 3.0 * n * t) / n, 0.0,
            0.0, 0.0, c, 0.0, 0.0, s / n,
            3.0 * n * s, 0.0, 0.0, c, 2.0 * s, 0.0,
            -6.0 * n * (1.0 - c), 0.0, 0.0, -2.0 * s, 4.0 * c - 3.0, 0.0,
            0.0, 0.0, -n * s, 0.0, 0.0, c,
        ]);
        m
    }

    /// `Φ` is the closed-form CW transition, for one control step and over a long span; `Γ`
    /// is its integral (checked by Simpson's rule on the closed form).
    #[test]
    fn transition_is_the_closed_form_cw() {
        let (a_v, a_r) = cw_matrices(N_RADPS);
        for dt in [0.01, 1.0, 600.0] {
            let m = TranslationModel::new(&a_v, &a_r, tuning(), dt);
            let (phi, gamma) = m.transition();
            let want = cw_closed_form(N_RADPS, dt);
            assert!(
                (phi - want).norm() < 1e-12 * want.norm(),
                "dt {dt}: {:e}",
                (phi - want).norm()
            );
            // Γ = ∫₀ʰ Φ(σ) dσ [0; I], by composite Simpson on the closed form.
            let k = 2000;
            let mut integral = SMatrix::<f64, 6, 6>::zeros();
            for i in 0..=k {
                let w = if i == 0 || i == k {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                integral += cw_closed_form(N_RADPS, dt * i as f64 / k as f64) * w;
            }
            integral *= dt / (3.0 * k as f64);
            let g_want = integral.fixed_view::<6, 3>(0, 3).into_owned();
            assert!(
                (gamma - g_want).norm() < 1e-10 * g_want.norm(),
                "dt {dt}: {:e}",
                (gamma - g_want).norm() / g_want.norm()
            );
        }
    }

    /// The structured doubling algorithm for the filter Riccati equation
    /// `P = F P Fᵀ − F P Hᵀ (H P Hᵀ + R)⁻¹ H P Fᵀ + Q` (the dual of the control DARE: `A = Fᵀ`,
    /// `G = Hᵀ R⁻¹ H`, `H₀ = Q`): an independent route to the steady prior covariance.
    fn filter_dare<const S: usize, const M: usize>(
        f: &SMatrix<f64, S, S>,
        h: &SMatrix<f64, M, S>,
        q: &SMatrix<f64, S, S>,
        r: &SMatrix<f64, M, M>,
    ) -> SMatrix<f64, S, S> {
        let mut a = f.transpose();
        let mut g = h.transpose() * r.try_inverse().unwrap() * h;
        let mut hh = *q;
        let i = SMatrix::<f64, S, S>::identity();
        for _ in 0..60 {
            let w = (i + g * hh).try_inverse().unwrap();
            let a2 = a * w * a;
            let g2 = g + a * w * g * a.transpose();
            let h2 = hh + a.transpose() * hh * w * a;
            a = a2;
            g = 0.5 * (g2 + g2.transpose());
            hh = 0.5 * (h2 + h2.transpose());
        }
        hh
    }

    /// A servicer at rest, aligned with LVLH, measured every step: the filter's prior
    /// covariance converges to the steady state of the Riccati equation of the same model
    /// (the scale and misalignment states, with zero prior and zero walk, stay out of it).
    #[test]
    fn steady_covariance_is_the_riccati_solution() {
        let (a_v, a_r) = cw_matrices(N_RADPS);
        let dt = 0.1;
        let mut m = TranslationModel::new(&a_v, &a_r, tuning(), dt);
        let input = TranslationInput {
            r_oc: Matrix3::identity(),
            u_mps2: Vector3::zeros(),
            dt_s: dt,
        };
        let fix = RelativeFix {
            position_m: Some(Vector3::zeros()),
            velocity_mps: Some(Vector3::zeros()),
        };
        let mut st = m.init(&fix, 0).unwrap();
        m.propagate(&mut st, &input);
        for _ in 0..5000 {
            m.update(&mut st, &fix).unwrap();
            m.propagate(&mut st, &input);
        }
        let f = m
            .jacobian(&st.x, &input)
            .fixed_view::<9, 9>(0, 0)
            .into_owned();
        let q = m.process_noise(dt).fixed_view::<9, 9>(0, 0).into_owned();
        let mut h = SMatrix::<f64, 6, 9>::zeros();
        h.fixed_view_mut::<6, 6>(0, 0)
            .copy_from(&SMatrix::<f64, 6, 6>::identity());
        let mut r = SMatrix::<f64, 6, 6>::zeros();
        for k in 0..3 {
            r[(k, k)] = 0.01f64.powi(2);
            r[(3 + k, 3 + k)] = 0.001f64.powi(2);
        }
        let want = filter_dare(&f, &h, &q, &r);
        let got = m.covariance(&st).fixed_view::<9, 9>(0, 0).into_owned();
        assert!(
            (got - want).norm() < 1e-9 * want.norm(),
            "{:e}",
            (got - want).norm() / want.norm()
        );
    }

    /// Over a span the covariance is propagated once, with the exact transition of the span:
    /// without process noise that is the product of the steps' `F` to rounding, whatever the
    /// commands and attitudes over it; with process noise it departs from the steps' product
    /// by less than a hundredth of the span's own process noise.
    #[test]
    fn span_covariance_is_the_product_of_its_steps() {
        let (a_v, a_r) = cw_matrices(N_RADPS);
        let dt = 0.01;
        let mut rnd = crate::math::xorshift(0x2545_f491_4f6c_dd1d_u64);
        for noisy in [false, true] {
            let mut tn = tuning();
            if !noisy {
                tn.accel_noise = 0.0;
                tn.bias_walk = 0.0;
            } else {
                tn.scale_walk = 1e-4;
                tn.misalignment_walk = 1e-4;
            }
            let m = TranslationModel::new(&a_v, &a_r, tn, dt);
            let l = Mat15::from_fn(|i, j| if j <= i { 1e-2 * rnd() } else { 0.0 });
            let mut x = SVector::<f64, N>::zeros();
            for k in 6..N {
                x[k] = 0.01 * rnd();
            }
            let mut st = TranslationState {
                x,
                p: l * l.transpose(),
                u_mps2: Vector3::zeros(),
                pending: PendingSpan::default(),
            };
            let mut want = st.p;
            for _ in 0..DEFERRED_STEPS {
                let u = TranslationInput {
                    r_oc: so3::exp(&Vector3::new(rnd(), rnd(), rnd())).into_inner(),
                    u_mps2: Vector3::new(rnd(), rnd(), rnd()) * 0.5,
                    dt_s: dt,
                };
                let f = m.jacobian(&st.x, &u);
                want = f * want * f.transpose() + m.process_noise(dt);
                m.propagate(&mut st, &u);
            }
            assert_eq!(st.pending.steps, DEFERRED_STEPS);
            let got = m.covariance(&st);
            let err = (got - want).amax();
            if noisy {
                let q = m.process_noise(DEFERRED_STEPS as f64 * dt).amax();
                assert!(err < 1e-2 * q, "{err:e} against Q {q:e}");
            } else {
                assert!(err < 1e-13 * want.amax(), "{err:e}");
            }
        }
    }

    /// Noise-free fixes of a servicer under a constant body bias, per-axis scale errors and a
    /// misalignment, with a command that varies on every axis: `b`, `s` and `θ` converge to
    /// the true values.
    #[test]
    fn actuator_errors_converge_to_the_truth() {
        let (a_v, a_r) = cw_matrices(N_RADPS);
        let dt = 0.01;
        let mut tn = tuning();
        tn.bias_walk = 1e-6;
        tn.mass_prior = 0.05;
        tn.scale_prior = 0.02;
        tn.misalignment_prior_rad = 0.005;
        let mut m = TranslationModel::new(&a_v, &a_r, tn, dt);
        let b_true = Vector3::new(0.004, -0.003, 0.002);
        let s_true = Vector3::new(-0.08, 0.05, 0.02);
        let th_true = Vector3::new(0.004, -0.006, 0.003);
        let e_true = so3::exp(&th_true).into_inner()
            * Matrix3::from_diagonal(&(Vector3::repeat(1.0) + s_true));
        let r_oc = so3::exp(&Vector3::new(0.3, -0.2, 0.5)).into_inner();
        let (phi, gamma) = m.transition();
        let mut truth = SVector::<f64, 6>::new(1.0, -2.0, 3.0, 0.0, 0.01, 0.0);
        let fix = |x: &SVector<f64, 6>| RelativeFix {
            position_m: Some(x.fixed_rows::<3>(0).into_owned()),
            velocity_mps: Some(x.fixed_rows::<3>(3).into_owned()),
        };
        let mut st = m.init(&fix(&truth), 0).unwrap();
        for k in 0..12000 {
            let t = k as f64 * dt;
            let u = Vector3::new(
                0.4 * (0.7 * t).sin(),
                0.3 * (1.1 * t).cos(),
                0.1 + 0.4 * (0.4 * t).sin(),
            );
            truth = phi * truth + gamma * (r_oc * (e_true * u + b_true));
            m.propagate(
                &mut st,
                &TranslationInput {
                    r_oc,
                    u_mps2: u,
                    dt_s: dt,
                },
            );
            if k % 10 == 9 {
                m.update(&mut st, &fix(&truth)).unwrap();
            }
        }
        let p = m.covariance(&st);
        for (off, want, name) in [(6, b_true, "b"), (9, s_true, "s"), (12, th_true, "θ")] {
            let got = st.x.fixed_rows::<3>(off).into_owned();
            for k in 0..3 {
                let sg = p[(off + k, off + k)].sqrt();
                assert!(
                    (got[k] - want[k]).abs() < 3.0 * sg + 1e-5 * want.norm(),
                    "{name}: {got} σ {sg:e}"
                );
            }
            assert!(
                (got - want).norm() < 0.02 * want.norm(),
                "{name}: {got} vs {want}"
            );
        }
    }
}

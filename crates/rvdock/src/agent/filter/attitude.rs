//! The multiplicative extended Kalman filter (MEKF) of the servicer's own attitude and rate,
//! with the errors of its inertia and torque actuators as states.
//!
//! The global state is the attitude `R̂` (body → ECI), the body rate `ω̂`, and five body-frame
//! parameter vectors: an angular-acceleration bias `b` (rad/s²), per-axis inertia scale
//! factors `s_J`, torque scale factors `s_τ` and a torque misalignment `θ_τ` (rad). The error
//! state is `δx = [δθ, δω, δb, δs_J, δs_τ, δθ_τ]` (18) with `R = R̂ exp(δθ^×)` (a body-frame
//! attitude error). The model is the nominal vehicle's Euler equation (paper eq. (3)–(4)) with
//! the applied torque `τ` (saturated, as reported) through the actuator errors:
//!
//! ```text
//!   Ṙ = R ω^×,    ω̇ = (I + diag(s_J)) J⁻¹ (τ_d − ω × L) + b + w_α,    τ_d = (I + θ_τ^×)(I + diag(s_τ)) τ,
//!   ḃ = w_b,   ṡ_J = w_s,   ṡ_τ = w_s,   θ̇_τ = w_θ
//! ```
//!
//! This is the plant's: a vehicle with principal moments `J_k (1 + δ_k)` (a diagonal `J`)
//! has `J_true⁻¹ = (I + diag(s_J)) J⁻¹` with `s_J,k = 1/(1 + δ_k) − 1`, and its torque chain
//! `E_τ = exp(θ_τ^×) diag(1 + ε_τ)` delivers `τ_d` (to first order in `θ_τ`). The bias `b`
//! takes the rest. The angular-acceleration bias the controller sees
//! ([`AttitudeModel::total_bias_radps2`]) is the model's `ω̇` minus the nominal
//! `J⁻¹(τ − ω × L)`.
//!
//! **Mean propagation** over `h`: one Runge–Kutta–Munthe-Kaas step of order 4 on SO(3), the
//! truth's integrator (`docs/design.md`, § Servicer attitude) on the model's `ω̇`; for a
//! constant rate it is the exact `R̂ exp(h ω^×)`. (A lower order leaves a drift the gyro
//! sees: with no process noise the filter's rate covariance shrinks like `1/t`, and an
//! `O(h³)` error per step becomes visible within a minute.)
//!
//! **Error propagation**: `F = exp(A h) = [[E, Φ₁ A_p], [0, I]]` for the continuous Jacobian
//! at the step start, `A = [[A_c, A_p], [0, 0]]`, with the core `[δθ, δω]`
//!
//! ```text
//!   A_c = [[−ω̂^×, I], [0, G J⁻¹ L^×]],    G = I + diag(ŝ_J),
//!   A_p = [[0], [I, diag(J⁻¹(τ̂_d − ω̂ × L)), G J⁻¹ (I + θ̂_τ^×) diag(τ), −G J⁻¹ ((I + diag(ŝ_τ)) τ)^×]]
//! ```
//!
//! (`E = exp(A_c h)`, `Φ₁ = ∫₀ʰ exp(A_c σ) dσ`), and the process noise of the white `w_α`
//! (density `q_α`, the kinematic form on `[δθ, δω]`) and the walks. The parameters act
//! through `ω̇` alone (`A_p`'s attitude rows are zero), so `Φ₁ A_p` is the rate columns of
//! `Φ₁` times the rate rows of `A_p`, and the covariance is propagated through that channel
//! without forming the product.
//!
//! **Measurements**: the star tracker's `R̃ = R exp(n^×)`, innovation `log(R̂ᵀ R̃)`,
//! `H = [I 0 …]`; the gyro's `ω̃ = ω + n`, `H = [0 I 0 …]`. After an update the attitude part
//! of the correction is moved into `R̂` (`R̂ ← R̂ exp(δθ^×)`, the error reset to zero, its
//! covariance by the reset Jacobian `I − ½ δθ^×`).
//!
//! **Priors**: `R̂` from the first star-tracker fix, `ω̂ = 0` with a broad 1-σ until the gyro
//! speaks, the parameters with their 1-σ.

use nalgebra::{Matrix3, Matrix6, Rotation3, SMatrix, SVector, Vector3};

use super::history::Model;
use super::linalg::{
    columns, exp_phi1, joseph_update, kinematic_q, propagate_factored, renormalized,
    reset_symmetric, BlockNoise,
};
use crate::dynamics::rkmk4_step;
use crate::math::so3;

/// The number of error states.
pub const N: usize = 18;
/// 18 × 18.
pub type Mat18 = SMatrix<f64, N, N>;

/// The attitude filter's mean and covariance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeState {
    /// `R̂`: body → ECI.
    pub attitude: Rotation3<f64>,
    /// `ω̂` (rad/s, body).
    pub angular_velocity_radps: Vector3<f64>,
    /// `[b̂, ŝ_J, ŝ_τ, θ̂_τ]`.
    pub params: SVector<f64, 12>,
    /// Covariance of `[δθ, δω, δb, δs_J, δs_τ, δθ_τ]`.
    pub p: Mat18,
    /// The applied torque of the last step (N m, body).
    pub torque_nm: Vector3<f64>,
}

impl AttitudeState {
    fn b(&self) -> Vector3<f64> {
        self.params.fixed_rows::<3>(0).into_owned()
    }
    fn s_j(&self) -> Vector3<f64> {
        self.params.fixed_rows::<3>(3).into_owned()
    }
    fn s_tau(&self) -> Vector3<f64> {
        self.params.fixed_rows::<3>(6).into_owned()
    }
    fn th_tau(&self) -> Vector3<f64> {
        self.params.fixed_rows::<3>(9).into_owned()
    }
}

/// One step's input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeInput {
    /// The applied body torque (N m).
    pub torque_nm: Vector3<f64>,
    /// Step (s).
    pub dt_s: f64,
}

/// A measurement of the own attitude or rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AttitudeMeas {
    /// Star tracker: `R̃` (body → ECI).
    StarTracker(Rotation3<f64>),
    /// Gyro: `ω̃` (rad/s, body).
    Gyro(Vector3<f64>),
}

/// The tuning of the attitude filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeTuning {
    /// 1-σ of the star tracker, per axis (rad).
    pub attitude_sigma_rad: f64,
    /// 1-σ of the gyro, per axis (rad/s).
    pub rate_sigma_radps: f64,
    /// `q_α`: white angular-acceleration noise density (rad/s² per √Hz).
    pub accel_noise: f64,
    /// `q_b`: random-walk density of `b` (rad/s² per √s).
    pub bias_walk: f64,
    /// `q_s`: random-walk density of `s_J` and `s_τ` (1 per √s).
    pub scale_walk: f64,
    /// `q_θ`: random-walk density of `θ_τ` (rad per √s).
    pub misalignment_walk: f64,
    /// Prior 1-σ of `b` (rad/s²).
    pub bias_prior_radps2: f64,
    /// Prior 1-σ of `s_J` (1).
    pub inertia_prior: f64,
    /// Prior 1-σ of `s_τ` (1).
    pub torque_scale_prior: f64,
    /// Prior 1-σ of `θ_τ`, per axis (rad).
    pub misalignment_prior_rad: f64,
    /// Prior 1-σ of `ω` before the first gyro measurement (rad/s).
    pub rate_prior_radps: f64,
}

/// The model of the delayed-measurement ring ([`super::history`]) for the own attitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeModel {
    inertia_inv: Matrix3<f64>,
    momentum: Vector3<f64>,
    tuning: AttitudeTuning,
}

impl AttitudeModel {
    /// The model of a vehicle with nominal inertia `J` and the paper's momentum `L`.
    pub fn new(
        inertia_kgm2: &Matrix3<f64>,
        momentum: &Vector3<f64>,
        tuning: AttitudeTuning,
    ) -> Self {
        Self {
            inertia_inv: inertia_kgm2.try_inverse().unwrap_or_else(Matrix3::identity),
            momentum: *momentum,
            tuning,
        }
    }

    /// `τ_d = (I + θ_τ^×)(I + diag(s_τ)) τ`.
    fn delivered_torque(st: &AttitudeState, tau: &Vector3<f64>) -> Vector3<f64> {
        let ts = tau + tau.component_mul(&st.s_tau());
        ts + st.th_tau().cross(&ts)
    }

    /// The model's `ω̇` at rate `w`.
    fn omega_dot(&self, st: &AttitudeState, w: &Vector3<f64>, tau: &Vector3<f64>) -> Vector3<f64> {
        let a = self.inertia_inv * (Self::delivered_torque(st, tau) - w.cross(&self.momentum));
        a + a.component_mul(&st.s_j()) + st.b()
    }

    /// `A_c` and the rate rows of `A_p` (its attitude rows are zero) of the continuous
    /// error dynamics at `st` under `tau`.
    fn continuous(
        &self,
        st: &AttitudeState,
        tau: &Vector3<f64>,
    ) -> (Matrix6<f64>, SMatrix<f64, 3, 12>) {
        let w = st.angular_velocity_radps;
        let g = Matrix3::from_diagonal(&(Vector3::repeat(1.0) + st.s_j()));
        let gj = g * self.inertia_inv;
        let mut ac = Matrix6::zeros();
        ac.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-so3::hat(&w)));
        ac.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&Matrix3::identity());
        ac.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(gj * so3::hat(&self.momentum)));
        let a_nom = self.inertia_inv * (Self::delivered_torque(st, tau) - w.cross(&self.momentum));
        let ts = tau + tau.component_mul(&st.s_tau());
        let mut ap = SMatrix::<f64, 3, 12>::zeros();
        ap.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&Matrix3::identity());
        ap.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&Matrix3::from_diagonal(&a_nom));
        ap.fixed_view_mut::<3, 3>(0, 6).copy_from(
            &(gj * (Matrix3::identity() + so3::hat(&st.th_tau())) * Matrix3::from_diagonal(tau)),
        );
        ap.fixed_view_mut::<3, 3>(0, 9)
            .copy_from(&(-gj * so3::hat(&ts)));
        (ac, ap)
    }

    /// `E` and the two factors of the parameter block `Φ₁ A_p` of the error-state
    /// transition over one step: the parameters act through `ω̇` alone, so `Φ₁ A_p` is the
    /// rate columns of `Φ₁` (6×3) times the rate rows of `A_p` (3×12).
    fn blocks(
        &self,
        st: &AttitudeState,
        u: &AttitudeInput,
    ) -> (Matrix6<f64>, SMatrix<f64, 6, 3>, SMatrix<f64, 3, 12>) {
        let (ac, ap) = self.continuous(st, &u.torque_nm);
        let (e, phi1) = exp_phi1(&ac, u.dt_s);
        (e, columns::<6, 6, 3>(&phi1, 3), ap)
    }

    /// The full error-state transition over one step from `st` under `u` (for tests and
    /// tools; the filter propagates by blocks).
    pub fn jacobian(&self, st: &AttitudeState, u: &AttitudeInput) -> Mat18 {
        let (e, c, d) = self.blocks(st, u);
        let mut f = Mat18::identity();
        f.fixed_view_mut::<6, 6>(0, 0).copy_from(&e);
        f.fixed_view_mut::<6, 12>(0, 6).copy_from(&(c * d));
        f
    }

    /// The process noise over `dt_s`.
    pub fn process_noise(&self, dt_s: f64) -> Mat18 {
        self.noise(dt_s).dense()
    }

    /// [`Self::process_noise`] by its non-zero entries.
    fn noise(&self, dt_s: f64) -> BlockNoise<12> {
        let t = &self.tuning;
        let mut walks = SVector::<f64, 12>::zeros();
        for k in 0..3 {
            walks[k] = t.bias_walk * t.bias_walk * dt_s;
            walks[3 + k] = t.scale_walk * t.scale_walk * dt_s;
            walks[6 + k] = t.scale_walk * t.scale_walk * dt_s;
            walks[9 + k] = t.misalignment_walk * t.misalignment_walk * dt_s;
        }
        BlockNoise {
            kinematic: kinematic_q(t.accel_noise, dt_s),
            walks,
        }
    }

    /// The angular-acceleration bias of `st` at its last torque and rate: the model's `ω̇`
    /// minus the nominal `J⁻¹(τ − ω × L)`.
    pub fn total_bias_radps2(&self, st: &AttitudeState) -> Vector3<f64> {
        let w = st.angular_velocity_radps;
        let tau = st.torque_nm;
        self.omega_dot(st, &w, &tau) - self.inertia_inv * (tau - w.cross(&self.momentum))
    }

    /// The covariance of [`Self::total_bias_radps2`] (through the parameter rows of `A_p`).
    pub fn total_bias_covariance(&self, st: &AttitudeState) -> Matrix3<f64> {
        let (_, t) = self.continuous(st, &st.torque_nm);
        t * st.p.fixed_view::<12, 12>(6, 6) * t.transpose()
    }

    /// Move the error estimate `dx` into the mean and reset it.
    fn inject(st: &mut AttitudeState, dx: &SVector<f64, N>) {
        let dth = dx.fixed_rows::<3>(0).into_owned();
        st.attitude = renormalized(&(st.attitude * so3::exp(&dth)));
        st.angular_velocity_radps += dx.fixed_rows::<3>(3);
        st.params += dx.fixed_rows::<12>(6);
        reset_symmetric(&mut st.p, &(Matrix3::identity() - 0.5 * so3::hat(&dth)));
    }
}

impl Model for AttitudeModel {
    type State = AttitudeState;
    type Input = AttitudeInput;
    type Meas = AttitudeMeas;

    fn slot(m: &AttitudeMeas) -> usize {
        match m {
            AttitudeMeas::StarTracker(_) => 0,
            AttitudeMeas::Gyro(_) => 1,
        }
    }

    fn propagate(&self, st: &mut AttitudeState, u: &AttitudeInput) {
        let (e, c, d) = self.blocks(st, u);
        let h = u.dt_s;
        let next = rkmk4_step(
            &crate::dynamics::AttitudeState {
                r: st.attitude,
                omega_radps: st.angular_velocity_radps,
            },
            h,
            |w| self.omega_dot(st, w, &u.torque_nm),
        );
        st.attitude = next.r;
        st.angular_velocity_radps = next.omega_radps;
        st.torque_nm = u.torque_nm;
        propagate_factored::<N, 12>(&mut st.p, &e, &c, &d, &self.noise(h));
    }

    fn update(&self, st: &mut AttitudeState, m: &AttitudeMeas) -> Option<(f64, usize)> {
        let mut dx = SVector::<f64, N>::zeros();
        let (off, y, sigma) = match m {
            AttitudeMeas::StarTracker(r) => (
                0,
                so3::log(&(st.attitude.inverse() * r)),
                self.tuning.attitude_sigma_rad,
            ),
            AttitudeMeas::Gyro(w) => (
                3,
                w - st.angular_velocity_radps,
                self.tuning.rate_sigma_radps,
            ),
        };
        let r = Matrix3::identity() * sigma * sigma;
        let nis = joseph_update(&mut dx, &mut st.p, off, &y, &r)?;
        Self::inject(st, &dx);
        Some((nis, 3))
    }

    fn init(&mut self, m: &AttitudeMeas, _tick: u64) -> Option<AttitudeState> {
        let AttitudeMeas::StarTracker(r) = m else {
            return None;
        };
        let t = &self.tuning;
        let mut p = Mat18::zeros();
        for k in 0..3 {
            p[(k, k)] = t.attitude_sigma_rad.powi(2);
            p[(3 + k, 3 + k)] = t.rate_prior_radps.powi(2);
            p[(6 + k, 6 + k)] = t.bias_prior_radps2.powi(2);
            p[(9 + k, 9 + k)] = t.inertia_prior.powi(2);
            p[(12 + k, 12 + k)] = t.torque_scale_prior.powi(2);
            p[(15 + k, 15 + k)] = t.misalignment_prior_rad.powi(2);
        }
        Some(AttitudeState {
            attitude: *r,
            angular_velocity_radps: Vector3::zeros(),
            params: SVector::zeros(),
            p,
            torque_nm: Vector3::zeros(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tuning() -> AttitudeTuning {
        AttitudeTuning {
            attitude_sigma_rad: 1e-3,
            rate_sigma_radps: 5e-4,
            accel_noise: 1e-3,
            bias_walk: 1e-4,
            scale_walk: 0.0,
            misalignment_walk: 0.0,
            bias_prior_radps2: 0.01,
            inertia_prior: 0.0,
            torque_scale_prior: 0.0,
            misalignment_prior_rad: 0.0,
            rate_prior_radps: 1.0,
        }
    }

    fn model() -> AttitudeModel {
        AttitudeModel::new(
            &Matrix3::from_diagonal(&Vector3::new(85.0, 94.0, 92.0)),
            &Vector3::new(34.0, 28.2, 0.0),
            tuning(),
        )
    }

    /// With the torque that holds the rate (`τ = ω × L`), the mean is the exact rotation
    /// `R₀ exp(t ω^×)`, and the attitude block of the transition is `exp(−h ω^×)`.
    #[test]
    fn constant_rate_propagation_is_the_exact_rotation() {
        let mut m = model();
        let r0 = so3::exp(&Vector3::new(0.4, -1.1, 2.0));
        let w = Vector3::new(0.31, -0.12, 0.44);
        let mut st = m.init(&AttitudeMeas::StarTracker(r0), 0).unwrap();
        st.angular_velocity_radps = w;
        let u = AttitudeInput {
            torque_nm: w.cross(&Vector3::new(34.0, 28.2, 0.0)),
            dt_s: 0.01,
        };
        let f = m.jacobian(&st, &u);
        let want_f = so3::exp(&(-0.01 * w));
        assert!((f.fixed_view::<3, 3>(0, 0) - want_f.matrix()).norm() < 1e-12);
        for _ in 0..1000 {
            m.propagate(&mut st, &u);
        }
        let want = r0 * so3::exp(&(10.0 * w));
        assert!(
            so3::log(&(want.inverse() * st.attitude)).norm() < 1e-12,
            "{:e}",
            so3::log(&(want.inverse() * st.attitude)).norm()
        );
        assert!((st.angular_velocity_radps - w).norm() < 1e-14);
    }

    /// At rest, measured by star tracker and gyro every step: the prior covariance converges
    /// to the solution of the filter Riccati equation of the same (linear, constant) model,
    /// found by iterating it to a fixed point in closed form for one axis.
    #[test]
    fn steady_covariance_is_the_riccati_solution() {
        // With ω = 0 and L = 0 the axes decouple into [θ, ω, b] chains with F =
        // [[1, h, h²/2], [0, 1, h], [0, 0, 1]] (exactly exp(A h)).
        let mut m = AttitudeModel::new(&Matrix3::identity(), &Vector3::zeros(), tuning());
        let h = 0.01;
        let u = AttitudeInput {
            torque_nm: Vector3::zeros(),
            dt_s: h,
        };
        let mut st = m
            .init(&AttitudeMeas::StarTracker(Rotation3::identity()), 0)
            .unwrap();
        for _ in 0..20000 {
            let (r, w) = (st.attitude, st.angular_velocity_radps);
            m.update(&mut st, &AttitudeMeas::StarTracker(r)).unwrap();
            m.update(&mut st, &AttitudeMeas::Gyro(w)).unwrap();
            m.propagate(&mut st, &u);
        }
        let f = SMatrix::<f64, 3, 3>::new(1.0, h, h * h / 2.0, 0.0, 1.0, h, 0.0, 0.0, 1.0);
        let mq = m.process_noise(h);
        let q = SMatrix::<f64, 3, 3>::new(
            mq[(0, 0)],
            mq[(0, 3)],
            0.0,
            mq[(3, 0)],
            mq[(3, 3)],
            0.0,
            0.0,
            0.0,
            mq[(6, 6)],
        );
        let hm = SMatrix::<f64, 2, 3>::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0);
        let r = SMatrix::<f64, 2, 2>::new(1e-6, 0.0, 0.0, 2.5e-7);
        // The doubling algorithm on the dual control Riccati equation.
        let mut a = f.transpose();
        let mut g = hm.transpose() * r.try_inverse().unwrap() * hm;
        let mut hh = q;
        for _ in 0..60 {
            let w = (SMatrix::<f64, 3, 3>::identity() + g * hh)
                .try_inverse()
                .unwrap();
            let a2 = a * w * a;
            let g2 = g + a * w * g * a.transpose();
            hh = hh + a.transpose() * hh * w * a;
            a = a2;
            g = g2;
        }
        for axis in 0..3 {
            let idx = [axis, 3 + axis, 6 + axis];
            let got = SMatrix::<f64, 3, 3>::from_fn(|i, j| st.p[(idx[i], idx[j])]);
            assert!(
                (got - hh).norm() < 1e-8 * hh.norm(),
                "axis {axis}: {:e}",
                (got - hh).norm() / hh.norm()
            );
        }
    }

    /// A vehicle whose true angular acceleration has a constant extra term: noise-free gyro and
    /// star tracker data make the bias estimate converge to it.
    #[test]
    fn bias_converges_to_a_constant_bias() {
        let mut m = model();
        let j = Matrix3::from_diagonal(&Vector3::new(85.0, 94.0, 92.0));
        let l = Vector3::new(34.0, 28.2, 0.0);
        let bias = Vector3::new(0.003, -0.002, 0.001);
        let h = 0.01;
        let mut r = so3::exp(&Vector3::new(0.1, 0.2, 0.3));
        let mut w = Vector3::new(0.05, -0.02, 0.01);
        let mut st = m.init(&AttitudeMeas::StarTracker(r), 0).unwrap();
        for k in 0..3000 {
            let tau = Vector3::new(0.5 * (0.3 * k as f64 * h).sin(), 0.2, -0.3);
            // Truth: fine RK4 substeps of the biased Euler equation.
            for _ in 0..10 {
                let dt = h / 10.0;
                let f = |w: &Vector3<f64>| j.try_inverse().unwrap() * (tau - w.cross(&l)) + bias;
                let k1 = f(&w);
                let k2 = f(&(w + 0.5 * dt * k1));
                let k3 = f(&(w + 0.5 * dt * k2));
                let k4 = f(&(w + dt * k3));
                let w1 = w + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
                r *= so3::exp(&(0.5 * dt * (w + w1)));
                w = w1;
            }
            m.propagate(
                &mut st,
                &AttitudeInput {
                    torque_nm: tau,
                    dt_s: h,
                },
            );
            m.update(&mut st, &AttitudeMeas::Gyro(w)).unwrap();
            if k % 10 == 9 {
                m.update(&mut st, &AttitudeMeas::StarTracker(r)).unwrap();
            }
        }
        let b = st.b();
        for k in 0..3 {
            let sb = st.p[(6 + k, 6 + k)].sqrt();
            assert!((b[k] - bias[k]).abs() < 3.0 * sb + 1e-7, "b {b} σ {sb}");
        }
        assert!((b - bias).norm() < 2e-4, "{b}");
    }
}

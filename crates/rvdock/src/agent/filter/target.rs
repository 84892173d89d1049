//! The MEKF of the target's tumble, from the pose sensor alone.
//!
//! The global state is the target attitude `R̂_d` (target body → ECI), its body rate `ω̂_d`
//! and its rate derivative `α̂_d = ω̇_d` (both in the target body frame); the error state is
//! `[δθ, δω, δα]` (9) with `R_d = R̂_d exp(δθ^×)`. The target is not modelled beyond
//! kinematics (its inertia is unknown to a servicer): the rate derivative is a random walk,
//!
//! ```text
//!   Ṙ_d = R_d ω_d^×,    ω̇_d = α_d + w_ω,    α̇_d = w_j
//! ```
//!
//! which holds the paper's prescribed `ω_d(t) = ω_d(0) + ω̇_d t` exactly and follows a
//! torque-free tumble's slowly turning body rate through `w_j` (density `q_j`, rad/s³ per
//! √Hz) and `w_ω` (density `q_ω`, rad/s² per √Hz).
//!
//! **Propagation** over `h`: `ω₁ = ω₀ + α h`, `R̂_d ← R̂_d exp(h (ω₀ + ω₁)/2)` (exact for a
//! constant rate and for a linear rate about a fixed axis, as [`TargetView::predict`]);
//! `F = exp(A h)` with `δθ̇ = −ω̂^× δθ + δω`, `δω̇ = δα`, `δα̇ = 0`; the process noise of the
//! chains `[δθ, δω, δα]` driven by `w_j` (`q_j² [[h⁵/20, h⁴/8, h³/6], [h⁴/8, h³/3, h²/2],
//! [h³/6, h²/2, h]]` per axis) and `[δθ, δω]` driven by `w_ω`.
//!
//! **Covariance when it is used.** `P` is propagated at a pose update or when it is read
//! ([`TargetModel::covariance`]), over the whole span since it was last propagated (the
//! pose sensor delivers at a tenth of the step rate by default, and nothing reads `P` in
//! between), by one `F = exp(A Δt)` with `ω̂` at the span's midpoint and the process noise
//! of one step of length `Δt`. The rate is linear in time over the span (`α̂` changes only at updates), so
//! `A(ω̂_mid) Δt = ∫ A dt` is the first term of the Magnus expansion of the span's exact
//! transition; the next, `½ ∫∫ [A(t₁), A(t₂)]`, is of the order `‖α̂‖ Δt³` in the attitude
//! block, and for a constant rate the span's `F` is the product of its steps'. The mean is
//! propagated at every step. A span is closed after [`DEFERRED_STEPS`] steps.
//!
//! **Measurement**: the pose sensor's `R̃_d = R_d exp(n^×)`, innovation `log(R̂_dᵀ R̃_d)`,
//! `H = [I 0 0]`; the rate is never measured.
//!
//! **Initialization**, without the truth: from the first two pose fixes `R̃₁`, `R̃₂`, `Δt`
//! apart, `ω̂_d = log(R̃₁ᵀ R̃₂)/Δt` (the mean rate over the interval), `R̂_d = R̃₂`, `α̂_d = 0`.
//! To first order the errors are `δθ = n₂`, `δω = (n₂ − n₁)/Δt + δα Δt/2`, so
//!
//! ```text
//!   P_θθ = σ² I,   P_θω = σ²/Δt I,   P_ωω = (2σ²/Δt² + σ_α² Δt²/4) I,   P_ωα = σ_α² Δt/2 I,   P_αα = σ_α² I
//! ```
//!
//! with `σ` the pose sensor's 1-σ and `σ_α` the prior on `α_d`.
//!
//! **Handover prior.** When the tumble was characterised before the final approach (a
//! far-range inspection, ground light curves), [`TargetTuning::rate_prior`] gives its rate
//! `ω̄_d ± σ_ω` per axis, and the filter starts at the *first* fix: `R̂_d = R̃₁`, `ω̂_d =
//! ω̄_d`, `α̂_d = 0`, `P = diag(σ² I, σ_ω² I, σ_α² I)`. The servicer then plans from its
//! first tick instead of waiting one pose period for the second fix.
//!
//! [`TargetView::predict`]: crate::control::TargetView::predict

use nalgebra::{Matrix3, Rotation3, SMatrix, SVector, Vector3};

use super::history::Model;
use super::linalg::{
    expm, inf_norm, joseph_update, kinematic_q, renormalized, reset_symmetric, symmetrize,
};
use crate::math::so3;

/// 9 × 9.
pub type Mat9 = SMatrix<f64, 9, 9>;

/// The most steps the covariance waits for before it is propagated.
pub const DEFERRED_STEPS: usize = 16;

/// The steps since the covariance was last propagated.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct PendingSpan {
    steps: usize,
    /// Their total length `Δt` (s).
    span_s: f64,
    /// `ω̂` at the span's start (rad/s, target body).
    rate_start_radps: Vector3<f64>,
}

/// The target filter's mean and covariance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetState {
    /// `R̂_d`: target body → ECI.
    pub attitude: Rotation3<f64>,
    /// `ω̂_d` (rad/s, target body).
    pub angular_velocity_radps: Vector3<f64>,
    /// `α̂_d = ω̇_d` (rad/s², target body).
    pub angular_acceleration_radps2: Vector3<f64>,
    /// Covariance of `[δθ, δω, δα]` at the end of the last propagated span:
    /// [`TargetModel::covariance`] gives it at the state's own time.
    pub(crate) p: Mat9,
    /// The steps `P` has not been propagated over yet.
    pub(crate) pending: PendingSpan,
}

/// The tuning of the target filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetTuning {
    /// 1-σ of the pose sensor, per axis (rad).
    pub attitude_sigma_rad: f64,
    /// `q_ω`: white angular-acceleration noise density (rad/s² per √Hz).
    pub rate_noise: f64,
    /// `q_j`: random-walk density of `α_d` (rad/s³ per √Hz).
    pub jerk_noise: f64,
    /// Prior 1-σ of `α_d` (rad/s²).
    pub accel_prior_radps2: f64,
    /// The longest interval between the two fixes that initialize the rate (s).
    pub max_init_gap_s: f64,
    /// The handover prior of the rate, `(ω̄_d` (rad/s, target body)`, σ_ω` (rad/s, per
    /// axis)`)`: the filter starts at the first fix. `None`: from the first two fixes.
    pub rate_prior: Option<(Vector3<f64>, f64)>,
    /// The control step, to turn ticks into seconds (s).
    pub dt_s: f64,
}

/// The model of the delayed-measurement ring ([`super::history`]) for the target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetModel {
    tuning: TargetTuning,
    /// The first fix of a pending initialization: its tick and attitude.
    first: Option<(u64, Rotation3<f64>)>,
}

impl TargetModel {
    /// A model with `tuning`.
    pub fn new(tuning: TargetTuning) -> Self {
        Self {
            tuning,
            first: None,
        }
    }

    /// The error-state transition over `dt_s` from `st`.
    pub fn jacobian(&self, st: &TargetState, dt_s: f64) -> Mat9 {
        expm(&Self::scaled_generator(&st.angular_velocity_radps, dt_s))
    }

    /// `A h`, the argument of [`expm`] in [`Self::jacobian`].
    fn scaled_generator(w: &Vector3<f64>, h: f64) -> Mat9 {
        let mut a = Mat9::zeros();
        a.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-so3::hat(w)));
        a.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&Matrix3::identity());
        a.fixed_view_mut::<3, 3>(3, 6)
            .copy_from(&Matrix3::identity());
        a * h
    }

    /// `P ← F P Fᵀ + Q` for `F = exp(A h)` ([`Self::jacobian`]), by blocks. The generator
    /// `X = A h = [[W, h I, 0], [0, 0, h I], [0, 0, 0]]` (`W = −ω̂^× h`) makes every term
    /// `Xᵏ/k!` of [`expm`]'s series zero below its first block row for `k ≥ 2`, so
    ///
    /// ```text
    ///   F = [[E, F₁, F₂], [0, I, h I], [0, 0, I]],   E = Σ Wᵏ/k!,   F₁ = h Σ Wᵏ⁻¹/k!,   F₂ = h² Σ Wᵏ⁻²/k!
    /// ```
    ///
    /// with each block summed term by term as the dense series does (`T₀₀ ← T₀₀ W/k`,
    /// `T₀₁ ← T₀₀ h/k`, `T₀₂ ← T₀₁ h/k` from the terms before), and the rows and columns of
    /// `F` below the first block are `1` and `h` at known places. Each entry of the result is
    /// the dense formula's sum in its order without its zero terms: the same value, at a
    /// tenth of the 9 × 9 products. The series converges with `‖W‖∞` alone (the other
    /// blocks are nilpotent): for `‖W‖∞ ≤ 1/8` its eight terms leave a relative error below
    /// `2 (1/8)⁷/9! ≈ 3e-12` in `F₂`, `(1/8)⁹/9!` in `E`. Beyond (a tumble faster than about
    /// 0.6 rad/s over a span of 0.1 s) it needs scaling and squaring, and the dense [`expm`]
    /// is used.
    fn propagate_covariance(p: &mut Mat9, w: &Vector3<f64>, h: f64, q: &Mat9) {
        let x = Self::scaled_generator(w, h);
        if inf_norm(&x.fixed_view::<3, 3>(0, 0).into_owned()) > 0.125 {
            let f = expm(&x);
            *p = f * *p * f.transpose() + q;
            symmetrize(p);
            return;
        }
        let x00 = x.fixed_view::<3, 3>(0, 0).into_owned();
        let (mut t00, mut t01) = (Matrix3::identity(), Matrix3::zeros());
        let (mut e, mut f1, mut f2) = (Matrix3::identity(), Matrix3::zeros(), Matrix3::zeros());
        for k in 1..=8 {
            let inv = 1.0 / k as f64;
            let n00 = Matrix3::from_fn(|i, j| {
                (t00[(i, 0)] * x00[(0, j)] + t00[(i, 1)] * x00[(1, j)] + t00[(i, 2)] * x00[(2, j)])
                    * inv
            });
            let n01 = (t00 * h) * inv;
            let n02 = (t01 * h) * inv;
            e += n00;
            f1 += n01;
            f2 += n02;
            t00 = n00;
            t01 = n01;
        }
        // Row `i < 3` of F.
        let f_top = |i: usize, l: usize| match l / 3 {
            0 => e[(i, l)],
            1 => f1[(i, l - 3)],
            _ => f2[(i, l - 6)],
        };
        // F P.
        let mut fp = Mat9::zeros();
        for j in 0..9 {
            for i in 0..3 {
                let mut acc = f_top(i, 0) * p[(0, j)];
                for l in 1..9 {
                    acc += f_top(i, l) * p[(l, j)];
                }
                fp[(i, j)] = acc;
            }
            for m in 0..3 {
                fp[(3 + m, j)] = p[(3 + m, j)] + h * p[(6 + m, j)];
                fp[(6 + m, j)] = p[(6 + m, j)];
            }
        }
        // (F P) Fᵀ + Q.
        for i in 0..9 {
            for j in 0..3 {
                let mut acc = fp[(i, 0)] * f_top(j, 0);
                for l in 1..9 {
                    acc += fp[(i, l)] * f_top(j, l);
                }
                p[(i, j)] = acc + q[(i, j)];
            }
            for m in 0..3 {
                p[(i, 3 + m)] = (fp[(i, 3 + m)] + fp[(i, 6 + m)] * h) + q[(i, 3 + m)];
                p[(i, 6 + m)] = fp[(i, 6 + m)] + q[(i, 6 + m)];
            }
        }
        symmetrize(p);
    }

    /// The covariance of `st` at its own time: its pending span propagated.
    pub fn covariance(&self, st: &TargetState) -> Mat9 {
        let mut settled = *st;
        self.settle(&mut settled);
        settled.p
    }

    /// Propagate `P` over the pending span (the module's § on the covariance).
    fn settle(&self, st: &mut TargetState) {
        let span = st.pending;
        if span.steps == 0 {
            return;
        }
        let w_mid = 0.5 * (span.rate_start_radps + st.angular_velocity_radps);
        Self::propagate_covariance(
            &mut st.p,
            &w_mid,
            span.span_s,
            &self.process_noise(span.span_s),
        );
        st.pending = PendingSpan::default();
    }

    /// The process noise over `dt_s`.
    pub fn process_noise(&self, dt_s: f64) -> Mat9 {
        let t = &self.tuning;
        let h = dt_s;
        let j2 = t.jerk_noise * t.jerk_noise;
        let (qtt, qtw, qww) = kinematic_q(t.rate_noise, h);
        let mut q = Mat9::zeros();
        for k in 0..3 {
            let (a, w, al) = (k, 3 + k, 6 + k);
            q[(a, a)] = qtt + j2 * h.powi(5) / 20.0;
            q[(a, w)] = qtw + j2 * h.powi(4) / 8.0;
            q[(a, al)] = j2 * h.powi(3) / 6.0;
            q[(w, w)] = qww + j2 * h.powi(3) / 3.0;
            q[(w, al)] = j2 * h * h / 2.0;
            q[(al, al)] = j2 * h;
            q[(w, a)] = q[(a, w)];
            q[(al, a)] = q[(a, al)];
            q[(al, w)] = q[(w, al)];
        }
        q
    }
}

impl Model for TargetModel {
    type State = TargetState;
    type Input = f64;
    type Meas = Rotation3<f64>;

    fn slot(_m: &Rotation3<f64>) -> usize {
        0
    }

    fn propagate(&self, st: &mut TargetState, dt_s: &f64) {
        let h = *dt_s;
        if st.pending.steps == DEFERRED_STEPS {
            self.settle(st);
        }
        if st.pending.steps == 0 {
            st.pending.rate_start_radps = st.angular_velocity_radps;
        }
        st.pending.steps += 1;
        st.pending.span_s += h;
        let w0 = st.angular_velocity_radps;
        let w1 = w0 + st.angular_acceleration_radps2 * h;
        st.attitude = renormalized(&(st.attitude * so3::exp(&(0.5 * h * (w0 + w1)))));
        st.angular_velocity_radps = w1;
    }

    fn update(&self, st: &mut TargetState, m: &Rotation3<f64>) -> Option<(f64, usize)> {
        self.settle(st);
        let y = so3::log(&(st.attitude.inverse() * m));
        let s2 = self.tuning.attitude_sigma_rad.powi(2);
        let mut dx = SVector::<f64, 9>::zeros();
        let nis = joseph_update(&mut dx, &mut st.p, 0, &y, &(Matrix3::identity() * s2))?;
        let dth = dx.fixed_rows::<3>(0).into_owned();
        st.attitude = renormalized(&(st.attitude * so3::exp(&dth)));
        st.angular_velocity_radps += dx.fixed_rows::<3>(3);
        st.angular_acceleration_radps2 += dx.fixed_rows::<3>(6);
        reset_symmetric(&mut st.p, &(Matrix3::identity() - 0.5 * so3::hat(&dth)));
        Some((nis, 3))
    }

    fn init(&mut self, m: &Rotation3<f64>, tick: u64) -> Option<TargetState> {
        let t = self.tuning;
        let max_gap = (t.max_init_gap_s / t.dt_s).round() as u64;
        if let Some((w, sw)) = t.rate_prior {
            let (s2, w2, a2) = (
                t.attitude_sigma_rad.powi(2),
                sw * sw,
                t.accel_prior_radps2.powi(2),
            );
            let mut p = Mat9::zeros();
            for k in 0..3 {
                p[(k, k)] = s2;
                p[(3 + k, 3 + k)] = w2;
                p[(6 + k, 6 + k)] = a2;
            }
            return Some(TargetState {
                attitude: *m,
                angular_velocity_radps: w,
                angular_acceleration_radps2: Vector3::zeros(),
                p,
                pending: PendingSpan::default(),
            });
        }
        match self.first {
            Some((k1, r1)) if tick > k1 && tick - k1 <= max_gap => {
                let dt = (tick - k1) as f64 * t.dt_s;
                let w = so3::log(&(r1.inverse() * m)) / dt;
                let s2 = t.attitude_sigma_rad.powi(2);
                let a2 = t.accel_prior_radps2.powi(2);
                let mut p = Mat9::zeros();
                for k in 0..3 {
                    let (a, r, al) = (k, 3 + k, 6 + k);
                    p[(a, a)] = s2;
                    p[(a, r)] = s2 / dt;
                    p[(r, a)] = s2 / dt;
                    p[(r, r)] = 2.0 * s2 / (dt * dt) + a2 * dt * dt / 4.0;
                    p[(r, al)] = a2 * dt / 2.0;
                    p[(al, r)] = a2 * dt / 2.0;
                    p[(al, al)] = a2;
                }
                Some(TargetState {
                    attitude: *m,
                    angular_velocity_radps: w,
                    angular_acceleration_radps2: Vector3::zeros(),
                    p,
                    pending: PendingSpan::default(),
                })
            }
            _ => {
                self.first = Some((tick, *m));
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tuning() -> TargetTuning {
        TargetTuning {
            attitude_sigma_rad: 1e-3,
            rate_noise: 0.0,
            jerk_noise: 1e-5,
            accel_prior_radps2: 1e-3,
            max_init_gap_s: 0.25,
            dt_s: 0.01,
            rate_prior: None,
        }
    }

    /// The block propagation of the covariance is the dense `F P Fᵀ + Q` with `F` from
    /// [`TargetModel::jacobian`], to the bit, on random rates (slow tumbles and one fast
    /// enough to need the dense fallback) and random covariances.
    #[test]
    fn block_covariance_propagation_is_the_dense_one() {
        let m = TargetModel::new(TargetTuning {
            rate_noise: 1e-4,
            ..tuning()
        });
        let mut rnd = crate::math::xorshift(0x2545_f491_4f6c_dd1d_u64);
        for trial in 0..200 {
            // Trial 0: ‖A h‖∞ = 0.61, beyond the series' reach (the dense fallback).
            let w = if trial == 0 {
                Vector3::new(30.0, -20.0, 10.0)
            } else {
                Vector3::new(rnd(), rnd(), rnd()) * 2.0
            };
            let h = [0.01, 0.04, 0.02][trial % 3];
            assert_eq!(
                inf_norm(&TargetModel::scaled_generator(&w, h)) > 0.125,
                trial == 0
            );
            let l = Mat9::from_fn(|i, j| if j <= i { rnd() } else { 0.0 });
            let p0 = l * l.transpose();
            let st = TargetState {
                attitude: Rotation3::identity(),
                angular_velocity_radps: w,
                angular_acceleration_radps2: Vector3::zeros(),
                p: p0,
                pending: PendingSpan::default(),
            };
            let f = m.jacobian(&st, h);
            let mut want = f * p0 * f.transpose() + m.process_noise(h);
            symmetrize(&mut want);
            let mut got = p0;
            TargetModel::propagate_covariance(&mut got, &w, h, &m.process_noise(h));
            assert!(
                got.iter().zip(want.iter()).all(|(a, b)| a == b),
                "trial {trial}: {:e}",
                (got - want).amax()
            );
        }
    }

    /// Over a span longer than a step, `‖X‖∞` exceeds 1/8 while the rotation block `W` stays
    /// within it: the block series then still matches the dense, scaled-and-squared
    /// exponential, to its truncation error.
    #[test]
    fn block_series_holds_over_a_span() {
        let m = TargetModel::new(TargetTuning {
            rate_noise: 1e-4,
            ..tuning()
        });
        let mut rnd = crate::math::xorshift(0x9e37_79b9_7f4a_7c15_u64);
        for trial in 0..100 {
            let w = Vector3::new(rnd(), rnd(), rnd()) * 0.3;
            let h = [0.13, 0.16][trial % 2];
            let x = TargetModel::scaled_generator(&w, h);
            assert!(inf_norm(&x) > 0.125);
            assert!(inf_norm(&x.fixed_view::<3, 3>(0, 0).into_owned()) <= 0.125);
            let l = Mat9::from_fn(|i, j| if j <= i { rnd() } else { 0.0 });
            let p0 = l * l.transpose();
            let f = expm(&x);
            let want = f * p0 * f.transpose() + m.process_noise(h);
            let mut got = p0;
            TargetModel::propagate_covariance(&mut got, &w, h, &m.process_noise(h));
            let bound = f.abs() * p0.abs() * f.abs().transpose();
            for (i, (a, b)) in got.iter().zip(want.iter()).enumerate() {
                assert!(
                    (a - b).abs() <= 1e-11 * bound[i],
                    "trial {trial} entry {i}: {:e} against {:e}",
                    a - b,
                    bound[i]
                );
            }
        }
    }

    /// Over a span the covariance is propagated once: for a constant rate without process
    /// noise that is the product of the steps' transitions, to rounding; with a rate
    /// derivative and process noise it departs from the steps' product by less than a
    /// hundredth of the span's own process noise.
    #[test]
    fn span_covariance_is_the_product_of_its_steps() {
        let mut rnd = crate::math::xorshift(0x853c_49e6_748f_ea9b_u64);
        let h = 0.01;
        for (noisy, alpha) in [(false, 0.0), (true, 0.0), (true, 0.05)] {
            let m = TargetModel::new(TargetTuning {
                rate_noise: if noisy { 1e-3 } else { 0.0 },
                jerk_noise: if noisy { 1e-3 } else { 0.0 },
                ..tuning()
            });
            let l = Mat9::from_fn(|i, j| if j <= i { 1e-2 * rnd() } else { 0.0 });
            let p0 = l * l.transpose();
            let w0 = Vector3::new(0.4, 0.3, 0.2);
            let a = Vector3::new(1.0, -2.0, 0.5) * alpha;
            let mut st = TargetState {
                attitude: Rotation3::identity(),
                angular_velocity_radps: w0,
                angular_acceleration_radps2: a,
                p: p0,
                pending: PendingSpan::default(),
            };
            let mut want = p0;
            for k in 0..10 {
                let w_mid = w0 + a * ((k as f64 + 0.5) * h);
                TargetModel::propagate_covariance(&mut want, &w_mid, h, &m.process_noise(h));
                m.propagate(&mut st, &h);
            }
            let got = m.covariance(&st);
            let err = (got - want).amax();
            if noisy {
                let q = m.process_noise(10.0 * h).amax();
                assert!(err < 1e-2 * q, "α {alpha}: {err:e} against Q {q:e}");
            } else {
                assert!(err < 1e-13 * want.amax(), "{err:e}");
            }
        }
    }

    /// With a handover prior the filter starts at the first fix; a prior rate off by about
    /// 1.3 σ_ω is pulled to the truth by the pose fixes alone, and the rate error stays
    /// inside 3 σ of the filter's own covariance at every fix.
    #[test]
    fn handover_prior_starts_at_the_first_fix() {
        let w_true = Vector3::new(0.4, 0.3, 0.2);
        let prior = w_true + Vector3::new(0.02, -0.01, 0.015);
        let mut m = TargetModel::new(TargetTuning {
            rate_prior: Some((prior, 0.02)),
            ..tuning()
        });
        let r0 = so3::exp(&Vector3::new(2.3, -2.0, 0.0));
        let truth = |t: f64| r0 * so3::exp(&(w_true * t));
        let mut st = m.init(&truth(0.0), 0).expect("the first fix initializes");
        assert_eq!(st.angular_velocity_radps, prior);
        assert!((st.p[(3, 3)] - 4e-4).abs() < 1e-15 && st.p[(0, 3)] == 0.0);
        for k in 1..=200u64 {
            m.propagate(&mut st, &0.01);
            if k % 10 == 0 {
                m.update(&mut st, &truth(k as f64 * 0.01)).unwrap();
                let e = st.angular_velocity_radps - w_true;
                for a in 0..3 {
                    let bound = 3.0 * st.p[(3 + a, 3 + a)].sqrt();
                    assert!(
                        e[a].abs() <= bound,
                        "fix {k}: axis {a} error {} > 3σ {bound}",
                        e[a]
                    );
                }
            }
        }
        let ew = (st.angular_velocity_radps - w_true).norm();
        assert!(ew < 1e-4, "rate error after 2 s: {ew:e}");
    }

    /// A prescribed tumble with a constant `ω̇_d` about a fixed axis: propagation alone follows
    /// it exactly, and noise-free fixes at 10 Hz identify the rate and its derivative from the
    /// first two fixes on.
    #[test]
    fn prescribed_tumble_is_tracked() {
        let mut m = TargetModel::new(tuning());
        let axis = Vector3::new(0.4, 0.3, 0.2).normalize();
        let (w0, wd) = (0.5, 0.004);
        let r0 = so3::exp(&Vector3::new(2.3, -2.0, 0.0));
        // R_d(t) = R₀ exp((w₀ t + ½ ẇ t²) â^×), ω_d = (w₀ + ẇ t) â.
        let truth = |t: f64| r0 * so3::exp(&(axis * (w0 * t + 0.5 * wd * t * t)));
        assert!(m.init(&truth(0.0), 0).is_none());
        let mut st = m.init(&truth(0.1), 10).unwrap();
        // The two-point rate is the mean rate over [0, 0.1].
        assert!((st.angular_velocity_radps - axis * (w0 + wd * 0.05)).norm() < 1e-12);
        for k in 11..=3000u64 {
            m.propagate(&mut st, &0.01);
            if k % 10 == 0 {
                m.update(&mut st, &truth(k as f64 * 0.01)).unwrap();
            }
        }
        let t = 30.0;
        let e = so3::log(&(truth(t).inverse() * st.attitude)).norm();
        assert!(e < 1e-6, "attitude error {e:e}");
        let ew = (st.angular_velocity_radps - axis * (w0 + wd * t)).norm();
        assert!(ew < 1e-5, "rate error {ew:e}");
        let ea = (st.angular_acceleration_radps2 - axis * wd).norm();
        assert!(ea < 1e-4, "ω̇ error {ea:e}");
        // Pure propagation of the exact state is exact.
        let mut exact = st;
        exact.attitude = truth(t);
        exact.angular_velocity_radps = axis * (w0 + wd * t);
        exact.angular_acceleration_radps2 = axis * wd;
        for _ in 0..500 {
            m.propagate(&mut exact, &0.01);
        }
        let e = so3::log(&(truth(t + 5.0).inverse() * exact.attitude)).norm();
        assert!(e < 1e-12, "{e:e}");
    }

    /// Two fixes too far apart do not initialize: the second becomes the new first.
    #[test]
    fn initialization_needs_two_close_fixes() {
        let mut m = TargetModel::new(tuning());
        let r = Rotation3::identity();
        assert!(m.init(&r, 0).is_none());
        assert!(m.init(&r, 26).is_none());
        assert!(m.init(&r, 36).is_some());
    }
}

//! Servicer attitude truth (paper eq. (3)–(4); docs/design.md, § Servicer attitude) and the
//! Lie-group RK4 it shares with the target.
//!
//! ```text
//! Ṙ = R ω^×,        ω̇ = J⁻¹ (τ − ω × L)
//! ```
//!
//! `R` body→ECI, `ω` the body rate w.r.t. ECI in body coordinates, `L` the constant vector of
//! the paper's Table 1 (body coordinates), `τ` the body torque, held over the step.
//!
//! The step is Runge–Kutta–Munthe-Kaas of order 4 (RKMK4): write `R(t₀ + s) = R₀ exp(θ(s)^×)`,
//! then `θ` lives in a vector space and obeys `θ̇ = J_r⁻¹(θ) ω` ([`so3::right_jacobian_inv`]),
//! which classical RK4 integrates jointly with `ω̇ = f(ω)` from `θ(0) = 0`. The new rotation is
//! `R₀ exp(θ(h))`, composed as unit quaternions and renormalised, so the matrix is orthonormal to
//! a few ulp whatever the number of steps — the rotation is never updated by adding to a matrix.
//! For constant `ω`, `θ(s) = s ω` exactly, so the step reproduces `R₀ exp(h ω^×)`.

use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};

use crate::math::so3;

/// Attitude and body rate of a rigid body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeState {
    /// Attitude, body → ECI.
    pub r: Rotation3<f64>,
    /// Body angular velocity w.r.t. ECI, in body coordinates (rad/s).
    pub omega_radps: Vector3<f64>,
}

/// The unit quaternion of `exp(θ^×)`: `(cos(|θ|/2), sin(|θ|/2) θ/|θ|)`, with the series
/// `sin(x/2)/x = 1/2 − x²/48` below 1e-4 rad.
fn quat_exp(theta: &Vector3<f64>) -> Quaternion<f64> {
    let th2 = theta.norm_squared();
    let th = th2.sqrt();
    let s = if th < 1e-4 {
        0.5 - th2 / 48.0
    } else {
        (0.5 * th).sin() / th
    };
    Quaternion::new((0.5 * th).cos(), s * theta.x, s * theta.y, s * theta.z)
}

/// `R exp(θ^×)`, composed as unit quaternions, renormalised, and returned as an orthonormal
/// matrix.
pub(crate) fn compose_exp(r: &Rotation3<f64>, theta: &Vector3<f64>) -> Rotation3<f64> {
    let q0 = UnitQuaternion::from_rotation_matrix(r);
    let q1 = UnitQuaternion::new_normalize(q0.into_inner() * quat_exp(theta));
    q1.to_rotation_matrix()
}

/// One RKMK4 step of `Ṙ = R ω^×`, `ω̇ = f(ω)` (see the module docs).
pub(crate) fn rkmk4_step(
    state: &AttitudeState,
    dt_s: f64,
    f: impl Fn(&Vector3<f64>) -> Vector3<f64>,
) -> AttitudeState {
    let h = dt_s;
    let h2 = 0.5 * h;
    let w1 = state.omega_radps;
    // Stage 1 at θ = 0, where J_r⁻¹ = I.
    let (kt1, kw1) = (w1, f(&w1));
    let th2 = kt1 * h2;
    let w2 = w1 + kw1 * h2;
    let (kt2, kw2) = (so3::right_jacobian_inv(&th2) * w2, f(&w2));
    let th3 = kt2 * h2;
    let w3 = w1 + kw2 * h2;
    let (kt3, kw3) = (so3::right_jacobian_inv(&th3) * w3, f(&w3));
    let th4 = kt3 * h;
    let w4 = w1 + kw3 * h;
    let (kt4, kw4) = (so3::right_jacobian_inv(&th4) * w4, f(&w4));
    let k = h / 6.0;
    let theta = (kt1 + (kt2 + kt3) * 2.0 + kt4) * k;
    AttitudeState {
        r: compose_exp(&state.r, &theta),
        omega_radps: w1 + (kw1 + (kw2 + kw3) * 2.0 + kw4) * k,
    }
}

/// Servicer attitude truth (paper eq. (3)–(4); docs/design.md, § Servicer attitude):
/// `Ṙ = R ω^×`, `ω̇ = J⁻¹(τ − ω × L)`, `L` the constant vector of the paper (body coordinates,
/// N·m·s), `τ` (body, N·m) held over the step; one RKMK4 step on SO(3) (module docs).
///
/// `inertia_inv` is `J⁻¹` (1/(kg·m²)) and is what the model uses. `inertia_kgm2` (`J`) does not
/// enter the model — the paper's `L` is the constant total momentum that absorbs the
/// gyroscopic term — and is accepted so that callers hold `J` and `J⁻¹` together; it is not
/// read.
pub fn step_servicer_attitude(
    state: &AttitudeState,
    inertia_kgm2: &Matrix3<f64>,
    inertia_inv: &Matrix3<f64>,
    momentum_l: &Vector3<f64>,
    torque_body_nm: &Vector3<f64>,
    dt_s: f64,
) -> AttitudeState {
    let _ = inertia_kgm2;
    rkmk4_step(state, dt_s, |w| {
        inertia_inv * (torque_body_nm - w.cross(momentum_l))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn orth_err(r: &Rotation3<f64>) -> f64 {
        (r.matrix().transpose() * r.matrix() - Matrix3::identity()).norm()
    }

    #[test]
    fn quat_exp_matches_so3_exp() {
        for th in [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(1e-9, -2e-9, 3e-10),
            Vector3::new(3e-5, 1e-5, -2e-5),
            Vector3::new(0.4, -2.0, 1.1),
        ] {
            let a = compose_exp(&Rotation3::identity(), &th);
            assert!((a.matrix() - so3::exp(&th).matrix()).norm() < 1e-15);
            assert!(orth_err(&a) < 1e-15);
        }
    }

    /// Many steps keep the matrix orthonormal at rounding level (no drift).
    #[test]
    fn stays_orthonormal_over_many_steps() {
        let j = Matrix3::from_diagonal(&Vector3::new(85.0, 94.0, 92.0));
        let ji = j.try_inverse().unwrap();
        let mut s = AttitudeState {
            r: so3::exp(&Vector3::new(0.4, 0.6, -0.3)),
            omega_radps: Vector3::new(0.3, -0.2, 0.4),
        };
        let l = Vector3::new(34.0, 28.2, 0.0);
        for _ in 0..20_000 {
            s = step_servicer_attitude(&s, &j, &ji, &l, &Vector3::new(1.0, -2.0, 0.5), 0.01);
        }
        assert!(orth_err(&s.r) < 2e-15, "{}", orth_err(&s.r));
        assert!((s.r.matrix().determinant() - 1.0).abs() < 2e-15);
    }
}

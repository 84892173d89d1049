//! Property tests of the SO(3) maps (`math::so3`): exp/log inverse pairs, hat/vee, and the
//! group structure of `exp` (orthonormal, det +1), plus the right-Jacobian identity the
//! Lie-group integrator relies on.

use std::f64::consts::PI;

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3, Vector4};
use proptest::prelude::*;
use rvdock::math::so3;

/// A unit axis, uniformly from the cube's directions (rejecting near-zero draws).
fn axis() -> impl Strategy<Value = Vector3<f64>> {
    (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64)
        .prop_map(|(x, y, z)| Vector3::new(x, y, z))
        .prop_filter("non-degenerate", |v| v.norm() > 1e-3)
        .prop_map(|v| v.normalize())
}

/// Rotation vectors with `|φ| < π − 1e-6`: angles uniform, and log-uniform down to 1e-12 so
/// that the small-angle series branches are exercised.
fn phi_inside() -> impl Strategy<Value = Vector3<f64>> {
    let angle = prop_oneof![
        0.0..(PI - 1e-6),
        (-12.0..0.0f64).prop_map(|u| 10f64.powf(u))
    ];
    (axis(), angle).prop_map(|(a, th)| a * th)
}

/// Rotation vectors with `|φ| ∈ [π − 1e-6, π]`.
fn phi_near_pi() -> impl Strategy<Value = Vector3<f64>> {
    (axis(), (PI - 1e-6)..=PI).prop_map(|(a, th)| a * th)
}

/// A random rotation from a normalised 4-vector (uniform on SO(3) up to the cube's bias).
fn rotation() -> impl Strategy<Value = Rotation3<f64>> {
    (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64)
        .prop_map(|(w, x, y, z)| Vector4::new(w, x, y, z))
        .prop_filter("non-degenerate", |q| q.norm() > 1e-2)
        .prop_map(|q| {
            UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]))
                .to_rotation_matrix()
        })
}

fn vec3() -> impl Strategy<Value = Vector3<f64>> {
    (-10.0..10.0f64, -10.0..10.0f64, -10.0..10.0f64).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// `log(exp φ) = φ` for `|φ| < π` (strictly inside, where the log is unique).
    #[test]
    fn log_inverts_exp_inside(phi in phi_inside()) {
        let back = so3::log(&so3::exp(&phi));
        let err = (back - phi).norm();
        // Relative: the small-angle branch must keep full precision too.
        prop_assert!(err <= 1e-13 * phi.norm(), "φ = {phi:?}, log(exp φ) = {back:?}, err {err:e}");
        prop_assert!(back.norm() <= PI);
    }

    /// Near and at `π` (`φ` and `−φ` give the same rotation there): compare rotations, and the
    /// returned vector has `|φ| ≤ π` and the right angle.
    #[test]
    fn log_inverts_exp_near_pi(phi in phi_near_pi()) {
        let r = so3::exp(&phi);
        let back = so3::log(&r);
        let err = (so3::exp(&back).matrix() - r.matrix()).norm();
        prop_assert!(err < 1e-13, "φ = {phi:?}, err {err:e}");
        prop_assert!(back.norm() <= PI + 1e-15);
        prop_assert!((back.norm() - phi.norm()).abs() < 1e-9);
        // Same axis up to sign.
        prop_assert!((back.normalize().dot(&phi.normalize()).abs() - 1.0).abs() < 1e-12);
    }

    /// `exp(log R) = R` for random rotations.
    #[test]
    fn exp_inverts_log(r in rotation()) {
        let phi = so3::log(&r);
        prop_assert!(phi.norm() <= PI + 1e-15);
        let err = (so3::exp(&phi).matrix() - r.matrix()).norm();
        prop_assert!(err < 1e-13, "R = {r:?}, err {err:e}");
    }

    /// `vee(hat v) = v`, `hat(vee S) = S` for skew `S`, and `hat(v) w = v × w`.
    #[test]
    fn hat_vee_inverse(v in vec3(), w in vec3()) {
        prop_assert_eq!(so3::vee(&so3::hat(&v)), v);
        let s = so3::hat(&w);
        prop_assert_eq!(so3::hat(&so3::vee(&s)), s);
        prop_assert!((s.transpose() + s).norm() == 0.0);
        prop_assert!((so3::hat(&v) * w - v.cross(&w)).norm() <= 1e-13 * (v.norm() * w.norm()).max(1.0));
    }

    /// `exp φ` is orthonormal with det +1, for any magnitude (several turns included).
    #[test]
    fn exp_is_a_rotation(a in axis(), th in 0.0..(6.0 * PI)) {
        let r = so3::exp(&(a * th));
        let m = r.matrix();
        prop_assert!((m.transpose() * m - Matrix3::identity()).norm() < 2e-15);
        prop_assert!((m.determinant() - 1.0).abs() < 2e-15);
        // The axis is fixed by the rotation.
        prop_assert!((m * a - a).norm() < 1e-14);
    }

    /// The right-Jacobian identity used by the RKMK integrator:
    /// `d/dε exp(φ + ε J_r⁻¹(φ) ω) = exp(φ) ω^×` at ε = 0, i.e.
    /// `log(exp(φ)ᵀ exp(φ + ε J_r⁻¹ ω)) / ε → ω` (central difference, ε = 1e-5).
    #[test]
    fn right_jacobian_inverse_identity(a in axis(), th in 0.0..(PI - 0.1), w in vec3()) {
        let phi = a * th;
        let k = so3::right_jacobian_inv(&phi) * w;
        let eps = 1e-5;
        let r = so3::exp(&phi);
        let rel = |e: f64| so3::log(&Rotation3::from_matrix_unchecked(
            r.matrix().transpose() * so3::exp(&(phi + k * e)).matrix()));
        let fd = (rel(eps) - rel(-eps)) / (2.0 * eps);
        prop_assert!((fd - w).norm() < 1e-7 * w.norm().max(1.0), "err {:e}", (fd - w).norm());
    }
}

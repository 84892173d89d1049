//! The rotation group SO(3): hat, exp and log.
//!
//! `hat(v) = v^×` is the skew matrix with `v^× w = v × w`. `exp(φ) = I + sinθ/θ φ^× +
//! (1 − cosθ)/θ² (φ^×)²` with `θ = |φ|` (Rodrigues). `log` is its inverse on `|φ| ≤ π`, computed
//! so that it stays accurate near 0 (Taylor series) and near π (axis from the symmetric part).

use nalgebra::{Matrix3, Rotation3, Vector3};

/// `v^×`, the skew-symmetric matrix of `v`.
pub fn hat(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The vector of a skew-symmetric matrix (inverse of [`hat`]); uses the skew part of `m`.
pub fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    0.5 * Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    )
}

/// `exp(φ^×)`: the rotation by `|φ|` about `φ/|φ|`.
pub fn exp(phi: &Vector3<f64>) -> Rotation3<f64> {
    let th2 = phi.norm_squared();
    let th = th2.sqrt();
    // sinθ/θ and (1 − cosθ)/θ², by series below 1e-4 rad, where the closed forms cancel.
    let (a, b) = if th < 1e-4 {
        (1.0 - th2 / 6.0, 0.5 - th2 / 24.0)
    } else {
        (th.sin() / th, (1.0 - th.cos()) / th2)
    };
    let k = hat(phi);
    Rotation3::from_matrix_unchecked(Matrix3::identity() + a * k + b * (k * k))
}

/// `log(R)`: the rotation vector `φ`, `|φ| ≤ π`, with `exp(φ) = R`.
///
/// Near `θ = π` the skew part of `R` vanishes, so the axis comes from `R + Rᵀ = 2 cosθ I +
/// 2(1 − cosθ) â âᵀ` (its largest column), and the sign from the small skew part.
pub fn log(r: &Rotation3<f64>) -> Vector3<f64> {
    let m = r.matrix();
    let cos_th = ((m.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    let w = vee(m); // = sinθ â
    let sin_th = w.norm();
    let th = sin_th.atan2(cos_th);
    if th < 1e-4 {
        // θ/sinθ = 1 + θ²/6 + …
        return w * (1.0 + th * th / 6.0);
    }
    if cos_th > -0.99 {
        return w * (th / sin_th);
    }
    // Near π: â âᵀ = (R + Rᵀ − 2 cosθ I) / (2 (1 − cosθ)).
    let s = (m + m.transpose() - 2.0 * cos_th * Matrix3::identity()) / (2.0 * (1.0 - cos_th));
    let mut col = 0;
    for j in 1..3 {
        if s[(j, j)] > s[(col, col)] {
            col = j;
        }
    }
    let mut axis: Vector3<f64> = s.column(col).into_owned() / s[(col, col)].max(0.0).sqrt();
    axis.normalize_mut();
    if axis.dot(&w) < 0.0 {
        axis = -axis;
    }
    axis * th
}

/// The inverse of the right Jacobian of SO(3): `φ̇ = J_r⁻¹(φ) ω` for `Ṙ = R ω^×`, and the left
/// one for `Ṙ = ω^× R` is `J_r⁻¹(−φ)`.
pub fn right_jacobian_inv(phi: &Vector3<f64>) -> Matrix3<f64> {
    let th2 = phi.norm_squared();
    let th = th2.sqrt();
    let k = hat(phi);
    // (1/θ² − (1 + cosθ)/(2θ sinθ)), series 1/12 + θ²/720 near 0.
    let c = if th < 1e-3 {
        1.0 / 12.0 + th2 / 720.0
    } else {
        1.0 / th2 - (1.0 + th.cos()) / (2.0 * th * th.sin())
    };
    Matrix3::identity() + 0.5 * k + c * (k * k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hat_is_cross_product() {
        let v = Vector3::new(0.3, -1.2, 2.0);
        let w = Vector3::new(-0.7, 0.1, 0.4);
        assert!((hat(&v) * w - v.cross(&w)).norm() < 1e-15);
        assert!((vee(&hat(&v)) - v).norm() < 1e-15);
    }

    #[test]
    fn exp_matches_nalgebra_axis_angle() {
        let phi = Vector3::new(0.4, -2.0, 1.1);
        let want = Rotation3::from_scaled_axis(phi);
        assert!((exp(&phi).matrix() - want.matrix()).norm() < 1e-14);
    }

    #[test]
    fn log_near_pi_and_at_pi() {
        for th in [std::f64::consts::PI, std::f64::consts::PI - 1e-9, 3.0] {
            let axis = Vector3::new(1.0, -2.0, 0.5).normalize();
            let phi = axis * th;
            let back = log(&exp(&phi));
            let r_err = (exp(&back).matrix() - exp(&phi).matrix()).norm();
            assert!(r_err < 1e-12, "θ = {th}: {r_err}");
            assert!(back.norm() <= std::f64::consts::PI + 1e-12);
        }
    }
}

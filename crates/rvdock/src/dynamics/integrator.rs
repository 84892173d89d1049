//! Fixed-step explicit integration.
//!
//! The truth model uses the classical fourth-order Runge–Kutta scheme (docs/design.md,
//! § Integration):
//!
//! ```text
//! k₁ = f(t, x)
//! k₂ = f(t + h/2, x + h/2 k₁)
//! k₃ = f(t + h/2, x + h/2 k₂)
//! k₄ = f(t + h,   x + h k₃)
//! x(t + h) ≈ x + h/6 (k₁ + 2k₂ + 2k₃ + k₄)
//! ```
//!
//! Vector-space states only: rotations are stepped on SO(3) by the Lie-group variant in
//! [`super::attitude`], and the relative translation by a stage-synchronised variant in
//! [`super::translation`].

use nalgebra::SVector;

/// One classical RK4 step of `ẋ = f(t, x)` from `(t_s, x)` over `dt_s`. Local error
/// `O(dt⁵)`, global `O(dt⁴)`. Allocates nothing (stack `SVector`s only).
pub fn rk4_step<const N: usize>(
    f: impl Fn(f64, &SVector<f64, N>) -> SVector<f64, N>,
    t_s: f64,
    x: &SVector<f64, N>,
    dt_s: f64,
) -> SVector<f64, N> {
    let h = dt_s;
    let h2 = 0.5 * h;
    let k1 = f(t_s, x);
    let k2 = f(t_s + h2, &(x + k1 * h2));
    let k3 = f(t_s + h2, &(x + k2 * h2));
    let k4 = f(t_s + h, &(x + k3 * h));
    x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    /// `ẋ = t³` is integrated exactly by RK4 (it is exact for polynomials of degree ≤ 3 in t).
    #[test]
    fn exact_for_cubic_quadrature() {
        let f = |t: f64, _x: &SVector<f64, 1>| SVector::<f64, 1>::new(t * t * t);
        let mut x = SVector::<f64, 1>::new(0.0);
        let dt = 0.25;
        for k in 0..8 {
            x = rk4_step(f, k as f64 * dt, &x, dt);
        }
        // ∫₀² t³ dt = 4.
        assert!((x[0] - 4.0).abs() < 1e-14, "{}", x[0]);
    }

    /// Harmonic oscillator: the global error falls by ≈ 2⁴ when dt halves (oracle: cos/sin).
    #[test]
    fn fourth_order_on_oscillator() {
        let f = |_t: f64, x: &Vector2<f64>| Vector2::new(x[1], -x[0]);
        let err = |n: usize| {
            let dt = 2.0 / n as f64;
            let mut x = Vector2::new(1.0, 0.0);
            for k in 0..n {
                x = rk4_step(f, k as f64 * dt, &x, dt);
            }
            (x - Vector2::new(2f64.cos(), -(2f64.sin()))).norm()
        };
        let (e1, e2) = (err(20), err(40));
        let ratio = e1 / e2;
        assert!((ratio - 16.0).abs() < 1.0, "ratio {ratio}");
    }
}

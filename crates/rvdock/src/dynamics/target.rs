//! Target attitude truth (`[target] motion`; docs/design.md, § Target attitude).
//!
//! * `Prescribed`: the paper's target, `ω_d(t) = ω_d0 + ω̇_d t` with a given constant `ω̇_d`
//!   (body), `Ṙ_d = R_d ω_d^×`. With `ω̇_d = 0` each step is the exact `R_d ← R_d exp(h ω_d^×)`;
//!   otherwise RKMK4 on SO(3) with the linear `ω_d(t)` (which RK4 reproduces exactly).
//! * `TorqueFree`: Euler's equations with the target's own inertia,
//!   `ω̇_d = −J⁻¹(ω_d × J ω_d)`, RKMK4 on SO(3). Angular momentum in ECI `R_d J ω_d` and the
//!   energy `½ ω_dᵀ J ω_d` are invariants of the flow, conserved to the RK4 truncation error.

use nalgebra::{Matrix3, Rotation3, Vector3};

use super::attitude::{compose_exp, rkmk4_step, AttitudeState};

/// How the target's attitude evolves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TargetMotion {
    /// Constant body angular acceleration `ω̇_d` (rad/s², body).
    Prescribed {
        /// `ω̇_d` (rad/s², body coordinates).
        omega_dot_radps2: Vector3<f64>,
    },
    /// Torque-free rigid body with inertia `J` (kg·m², body). A singular `J` gives `ω̇_d = 0`
    /// (scenario validation should reject it before).
    TorqueFree {
        /// `J` (kg·m², body coordinates).
        inertia_kgm2: Matrix3<f64>,
    },
}

/// The target's attitude truth: its state and how it moves.
#[derive(Debug, Clone)]
pub struct TargetAttitude {
    /// `R_d` (body → ECI) and `ω_d` (body, rad/s).
    pub state: AttitudeState,
    /// The motion model.
    pub motion: TargetMotion,
    /// Time since construction (s).
    t_s: f64,
}

impl TargetAttitude {
    /// The target at `R_d(0) = r0`, `ω_d(0) = omega0_radps` (body), time 0.
    pub fn new(r0: Rotation3<f64>, omega0_radps: Vector3<f64>, motion: TargetMotion) -> Self {
        Self {
            state: AttitudeState {
                r: r0,
                omega_radps: omega0_radps,
            },
            motion,
            t_s: 0.0,
        }
    }

    /// Time since construction (s).
    pub fn time_s(&self) -> f64 {
        self.t_s
    }

    /// `ω̇_d` now (rad/s², body): Prescribed: the given constant; TorqueFree:
    /// `−J⁻¹(ω_d × J ω_d)`.
    pub fn omega_dot_radps2(&self) -> Vector3<f64> {
        match self.motion {
            TargetMotion::Prescribed { omega_dot_radps2 } => omega_dot_radps2,
            TargetMotion::TorqueFree { inertia_kgm2 } => euler_rhs(
                &inertia_kgm2,
                &inverse_or_zero(&inertia_kgm2),
                &self.state.omega_radps,
            ),
        }
    }

    /// Advance by `dt_s`. Prescribed: `ω_d ← ω_d + ω̇_d h` and `R_d` on SO(3) (exact exp step
    /// when `ω̇_d = 0`). TorqueFree: Euler's equations, RKMK4 on SO(3).
    pub fn step(&mut self, dt_s: f64) {
        match self.motion {
            TargetMotion::Prescribed { omega_dot_radps2 } => {
                if omega_dot_radps2 == Vector3::zeros() {
                    let w = self.state.omega_radps;
                    self.state.r = compose_exp(&self.state.r, &(w * dt_s));
                } else {
                    self.state = rkmk4_step(&self.state, dt_s, |_| omega_dot_radps2);
                }
            }
            TargetMotion::TorqueFree { inertia_kgm2 } => {
                let ji = inverse_or_zero(&inertia_kgm2);
                self.state = rkmk4_step(&self.state, dt_s, |w| euler_rhs(&inertia_kgm2, &ji, w));
            }
        }
        self.t_s += dt_s;
    }
}

/// `J⁻¹`, or zero for a singular `J`.
fn inverse_or_zero(j: &Matrix3<f64>) -> Matrix3<f64> {
    j.try_inverse().unwrap_or_else(Matrix3::zeros)
}

/// Euler's equations, torque-free: `ω̇ = −J⁻¹(ω × J ω)`.
fn euler_rhs(j: &Matrix3<f64>, j_inv: &Matrix3<f64>, w: &Vector3<f64>) -> Vector3<f64> {
    -(j_inv * w.cross(&(j * w)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::so3;

    /// Prescribed with ω̇ ≠ 0: ω_d is linear in t (oracle ω_d0 + ω̇_d t); with ω̇_d ∥ ω_d0 the
    /// axis is fixed and R_d = R_d0 exp(â (|ω_d0| t + ½ |ω̇_d| t²)) (closed form).
    #[test]
    fn prescribed_rate_is_linear() {
        let w0 = Vector3::new(0.4, 0.3, 0.2);
        let wd = Vector3::new(0.01, -0.02, 0.005);
        let mut t = TargetAttitude::new(
            so3::exp(&Vector3::new(2.3, -2.0, 0.0)),
            w0,
            TargetMotion::Prescribed {
                omega_dot_radps2: wd,
            },
        );
        for _ in 0..1000 {
            t.step(0.01);
        }
        let err = (t.state.omega_radps - (w0 + wd * t.time_s())).norm();
        // 1000 additions of h ω̇_d to |ω| ≈ 0.5: rounding ≤ 1000 · ulp(0.5) ≈ 1e-13.
        assert!(err < 1e-13, "{err}");
        assert_eq!(t.omega_dot_radps2(), wd);

        let r0 = so3::exp(&Vector3::new(0.3, 1.0, -0.4));
        let axis = Vector3::new(1.0, -2.0, 0.5).normalize();
        let (w0, wd) = (0.4, 0.05);
        let mut t = TargetAttitude::new(
            r0,
            axis * w0,
            TargetMotion::Prescribed {
                omega_dot_radps2: axis * wd,
            },
        );
        for _ in 0..1000 {
            t.step(0.01);
        }
        let tt = t.time_s();
        let want = r0 * so3::exp(&(axis * (w0 * tt + 0.5 * wd * tt * tt)));
        let err = (t.state.r.matrix() - want.matrix()).norm();
        assert!(err < 1e-12, "{err}");
    }

    /// An axisymmetric torque-free body: ω̇ from the closed form of the precession
    /// (J = diag(a, a, c): ω_z constant, (ω_x, ω_y) turns at λ = (c − a)/a ω_z about ẑ).
    #[test]
    fn torque_free_axisymmetric_closed_form() {
        let (a, c) = (2.0, 3.0);
        let j = Matrix3::from_diagonal(&Vector3::new(a, a, c));
        let w0 = Vector3::new(0.3, -0.1, 0.5);
        let mut t = TargetAttitude::new(
            Rotation3::identity(),
            w0,
            TargetMotion::TorqueFree { inertia_kgm2: j },
        );
        let lam = (c - a) / a * w0.z;
        let want0 = Vector3::new(-lam * w0.y, lam * w0.x, 0.0);
        assert!((t.omega_dot_radps2() - want0).norm() < 1e-15);
        for _ in 0..2000 {
            t.step(0.01);
        }
        let tt = t.time_s();
        let (cs, sn) = ((lam * tt).cos(), (lam * tt).sin());
        let want = Vector3::new(w0.x * cs - w0.y * sn, w0.x * sn + w0.y * cs, w0.z);
        assert!(
            (t.state.omega_radps - want).norm() < 1e-11,
            "{}",
            (t.state.omega_radps - want).norm()
        );
    }
}

//! The LTI error model of the inner loop (paper eq. (22)–(27)) and its discretization.
//!
//! With the stabilizing laws of [`super::inner`], the error `X = [Δr, Δṙ, Δφ, Δω]` obeys
//!
//! ```text
//!   Ẋ = A X + B U,   A = diag(A_p, A_a),  A_p = [0 I; −K_p −K_v],  A_a = [0 I; −K_c −K_w],
//!                    B = diag(B_p, B_a),  B_p = B_a = [0; I],       U = [Δα, Δβ]
//! ```
//!
//! (eq. (24)–(27)), discretized by zero-order hold (eq. (28)):
//! `exp([[A, B], [0, 0]] Δt) = [[A_d, B_d], [0, I]]`.
//! The terminal weight `P` solves the discrete algebraic Riccati equation
//! `P = Q + A_dᵀ P A_d − A_dᵀ P B_d (R + B_dᵀ P B_d)⁻¹ B_dᵀ P A_d`, computed by the structured
//! doubling algorithm (quadratic convergence; Chu, Fan & Lin 2005).

use nalgebra::{Matrix3, SMatrix, SVector};

/// 12×12.
pub type Mat12 = SMatrix<f64, 12, 12>;
/// 12×6.
pub type Mat12x6 = SMatrix<f64, 12, 6>;
/// 6×6.
pub type Mat6 = SMatrix<f64, 6, 6>;
/// The error state `X`.
pub type State12 = SVector<f64, 12>;
/// The correction `U = [Δα, Δβ]`.
pub type Input6 = SVector<f64, 6>;

/// Why the model could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// The Riccati iteration did not converge, or met a singular matrix.
    #[error("the discrete algebraic Riccati equation did not converge (residual {residual:e})")]
    Dare {
        /// The last residual norm.
        residual: f64,
    },
}

/// The MPC's cost weights (paper eq. (29)): `Q = diag(q_r I, q_v I, q_φ I, q_ω I)` on
/// `[Δr, Δṙ, Δφ, Δω]` and `R = diag(r_α I, r_β I)` on `[Δα, Δβ]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostWeights {
    /// `q_r`, `q_v`, `q_φ`, `q_ω`.
    pub q: [f64; 4],
    /// `r_α`, `r_β`.
    pub r: [f64; 2],
}

/// The prediction model of one servicer.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorModel {
    /// Continuous `A` (eq. (26)–(27)).
    pub a: Mat12,
    /// Continuous `B`.
    pub b: Mat12x6,
    /// ZOH `A_d`.
    pub ad: Mat12,
    /// ZOH `B_d`.
    pub bd: Mat12x6,
    /// Stage weight `Q = diag(q_r I, q_v I, q_φ I, q_ω I)`.
    pub q: Mat12,
    /// Input weight `R = diag(r_α I, r_β I)`.
    pub r: Mat6,
    /// Terminal weight `P` (DARE).
    pub p: Mat12,
    /// Sample time `Δt` (s).
    pub dt_s: f64,
}

impl ErrorModel {
    /// Build `A, B` for the inner-loop gains `[k_p, k_v, k_c, k_w]`, discretize at `dt_s`, and
    /// solve the DARE for `weights`.
    pub fn new(gains: [f64; 4], weights: &CostWeights, dt_s: f64) -> Result<Self, ModelError> {
        let [kp, kv, kc, kw] = gains;
        let (a, b) = continuous(kp, kv, kc, kw);
        let (ad, bd) = zoh(&a, &b, dt_s);
        let mut q = Mat12::zeros();
        for blk in 0..4 {
            for i in 0..3 {
                q[(3 * blk + i, 3 * blk + i)] = weights.q[blk];
            }
        }
        let mut r = Mat6::zeros();
        for i in 0..3 {
            r[(i, i)] = weights.r[0];
            r[(3 + i, 3 + i)] = weights.r[1];
        }
        let p = dare(&ad, &bd, &q, &r)?;
        Ok(Self {
            a,
            b,
            ad,
            bd,
            q,
            r,
            p,
            dt_s,
        })
    }
}

/// `A`, `B` of eq. (26)–(27) for `K_p = k_p I`, `K_v = k_v I`, `K_c = k_c I`, `K_w = k_w I`.
pub fn continuous(kp: f64, kv: f64, kc: f64, kw: f64) -> (Mat12, Mat12x6) {
    let mut a = Mat12::zeros();
    let mut b = Mat12x6::zeros();
    let i3 = Matrix3::<f64>::identity();
    for (off, k0, k1) in [(0, kp, kv), (6, kc, kw)] {
        a.fixed_view_mut::<3, 3>(off, off + 3).copy_from(&i3);
        a.fixed_view_mut::<3, 3>(off + 3, off)
            .copy_from(&(-k0 * i3));
        a.fixed_view_mut::<3, 3>(off + 3, off + 3)
            .copy_from(&(-k1 * i3));
    }
    b.fixed_view_mut::<3, 3>(3, 0).copy_from(&i3);
    b.fixed_view_mut::<3, 3>(9, 3).copy_from(&i3);
    (a, b)
}

/// Zero-order-hold discretization via the matrix exponential of the augmented matrix.
pub fn zoh(a: &Mat12, b: &Mat12x6, dt_s: f64) -> (Mat12, Mat12x6) {
    let mut m = SMatrix::<f64, 18, 18>::zeros();
    m.fixed_view_mut::<12, 12>(0, 0).copy_from(&(a * dt_s));
    m.fixed_view_mut::<12, 6>(0, 12).copy_from(&(b * dt_s));
    let e = m.exp();
    (
        e.fixed_view::<12, 12>(0, 0).into_owned(),
        e.fixed_view::<12, 6>(0, 12).into_owned(),
    )
}

/// The residual of the DARE at `P`:
/// `Q + AᵀPA − AᵀPB (R + BᵀPB)⁻¹ BᵀPA − P`.
pub fn dare_residual(ad: &Mat12, bd: &Mat12x6, q: &Mat12, r: &Mat6, p: &Mat12) -> Option<Mat12> {
    let s = r + bd.transpose() * p * bd;
    let s_inv = s.try_inverse()?;
    let k = s_inv * bd.transpose() * p * ad;
    Some(q + ad.transpose() * p * ad - ad.transpose() * p * bd * k - p)
}

/// Solve the DARE by the structured doubling algorithm:
/// `A₀ = A`, `G₀ = B R⁻¹ Bᵀ`, `H₀ = Q`, and with `W = (I + G H)⁻¹`:
/// `A ← A W A`, `G ← G + A W G Aᵀ`, `H ← H + Aᵀ H W A`; `H → P`.
pub fn dare(ad: &Mat12, bd: &Mat12x6, q: &Mat12, r: &Mat6) -> Result<Mat12, ModelError> {
    let r_inv = r
        .try_inverse()
        .ok_or(ModelError::Dare { residual: f64::NAN })?;
    let mut a = *ad;
    let mut g = bd * r_inv * bd.transpose();
    let mut h = *q;
    let i = Mat12::identity();
    for _ in 0..64 {
        let w = (i + g * h)
            .try_inverse()
            .ok_or(ModelError::Dare { residual: f64::NAN })?;
        let a_next = a * w * a;
        let g_next = g + a * w * g * a.transpose();
        let h_next = h + a.transpose() * h * w * a;
        let change = (h_next - h).norm() / h_next.norm().max(1.0);
        a = a_next;
        g = 0.5 * (g_next + g_next.transpose());
        h = 0.5 * (h_next + h_next.transpose());
        if change < 1e-15 {
            break;
        }
    }
    let res = dare_residual(ad, bd, q, r, &h)
        .map(|m| m.norm() / h.norm().max(1.0))
        .unwrap_or(f64::NAN);
    if res.is_finite() && res < 1e-9 {
        Ok(h)
    } else {
        Err(ModelError::Dare { residual: res })
    }
}

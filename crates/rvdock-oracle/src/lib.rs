//! # rvdock-oracle
//!
//! The exact minimizer of a QP of [`rvdock::qp`], computed independently of rvdock's solvers:
//! the oracle that `crates/rvdock/tests/mpc_kkt.rs` checks the MPC's solutions against and
//! that `rvdock bench` compares every backend's re-solve with.
//!
//! It is a crate of its own, not a module of the core library, so that the oracle can never
//! call into the code it checks (it sees only the [`QpProblem`] data) and the core library
//! carries no test-only API. The core library uses it as a dev-dependency (its integration
//! tests link the same `rvdock` as this crate), the CLI as a dependency.
//!
//! The QP is
//!
//! ```text
//!   min ½ xᵀHx + fᵀx + Σ_soft (ρ₁ sᵢ + ½ ρ₂ sᵢ²)   s.t.  lbᵢ − sᵢ ≤ aᵢᵀx ≤ ubᵢ + sᵢ  (sᵢ ≡ 0 hard)
//! ```
//!
//! Clarabel at a 1e-12 gap leaves its iterate ~`√μ ≈ 1e-5` off the faces that the condensed
//! MPC's QPs rest on degenerately (a row on its bound with a zero multiplier), so a raw
//! interior-point solution cannot tell a 1e-8 difference. As OSQP's *polish* step does, the
//! active set read off that solution fixes an equality-constrained KKT system, solved by a
//! dense full-pivot LU (independent of rvdock's dual active-set code), and rows are moved
//! between the sets until every sign, bound and slack is consistent. The fixed point satisfies
//! the KKT conditions to rounding: it is the minimizer.
//!
//! With `S` the rows held on a bound (free multiplier `λ_S`) and `V` the soft rows beyond a
//! bound (slack `sᵢ = side (aᵢᵀx − bᵢ) > 0`, multiplier `side ρ₁ + ρ₂ (aᵢᵀx − bᵢ)`):
//!
//! ```text
//!   [ H + ρ₂ A_Vᵀ A_V   A_Sᵀ ] [ x   ]   [ −f − A_Vᵀ (side ρ₁ − ρ₂ b_V) ]
//!   [ A_S                0   ] [ λ_S ] = [ b_S                         ]
//! ```
//!
//! and the fixed point has: `side·λᵢ ≥ 0` on `S` (and `≤ ρ₁` for a soft row), no row outside
//! `S ∪ V` beyond a bound, a positive slack on `V`.
#![warn(missing_docs)]

use nalgebra::{DMatrix, DVector};
use rvdock::qp::QpProblem;

/// Rows within this distance (in `x`-space, `|aᵢᵀx − bᵢ| / ‖aᵢ‖`) of a bound start in `S`.
const START_TOL: f64 = 1e-6;
/// A soft row whose violation exceeds this starts in `V`.
const SLACK_TOL: f64 = 1e-7;
/// Sign errors below this fraction of `ρ₁`, and bound errors below this distance, are
/// rounding.
const SIGN_TOL: f64 = 1e-9;
const BOUND_TOL: f64 = 1e-10;

fn bound(qp: &QpProblem, i: usize, side: f64) -> f64 {
    if side > 0.0 {
        qp.ub[i]
    } else {
        qp.lb[i]
    }
}

/// The exact minimizer of `qp`, polished from the approximate solution `x0` (the start sets
/// are the rows `x0` rests on or violates); `None` when the iteration does not settle in 50
/// moves or a KKT matrix is singular.
pub fn polish(qp: &QpProblem, x0: &DVector<f64>) -> Option<DVector<f64>> {
    let (n, m) = (qp.n(), qp.m());
    let (rho1, rho2) = (qp.soft_l1_weight, qp.soft_l2_weight);
    let a = qp.dense_a();
    let norms: Vec<f64> = (0..m).map(|i| a.row(i).norm()).collect();
    // state[i]: 0 inactive, ±1 in S on that side, ±2 in V on that side.
    let mut state = vec![0i8; m];
    let ax0 = &*a * x0;
    for i in 0..m {
        if norms[i] == 0.0 {
            continue;
        }
        let up = ax0[i] - qp.ub[i];
        let lo = qp.lb[i] - ax0[i];
        let side: i8 = if up >= -START_TOL * norms[i] {
            1
        } else if lo >= -START_TOL * norms[i] {
            -1
        } else {
            0
        };
        state[i] = if qp.soft[i] && qp.row_violation(i, x0) > SLACK_TOL {
            2 * side
        } else {
            side
        };
    }
    for _ in 0..50 {
        let s_rows: Vec<usize> = (0..m).filter(|&i| state[i].abs() == 1).collect();
        let ns = s_rows.len();
        let mut k = DMatrix::zeros(n + ns, n + ns);
        let mut rhs = DVector::zeros(n + ns);
        k.view_mut((0, 0), (n, n)).copy_from(&qp.h);
        rhs.rows_mut(0, n).copy_from(&(-&qp.f));
        for (i, &st) in state.iter().enumerate() {
            if st.abs() == 2 {
                let side = f64::from(st.signum());
                let a = a.row(i).transpose();
                let mut kk = k.view_mut((0, 0), (n, n));
                kk += rho2 * &a * a.transpose();
                let mut r = rhs.rows_mut(0, n);
                r -= &a * (side * rho1 - rho2 * bound(qp, i, side));
            }
        }
        for (c, &i) in s_rows.iter().enumerate() {
            for j in 0..n {
                k[(n + c, j)] = a[(i, j)];
                k[(j, n + c)] = a[(i, j)];
            }
            rhs[n + c] = bound(qp, i, f64::from(state[i]));
        }
        let lu = k.clone().full_piv_lu();
        let mut sol = lu.solve(&rhs)?;
        // One step of iterative refinement.
        let r = &rhs - &k * &sol;
        sol += lu.solve(&r)?;
        let x = sol.rows(0, n).into_owned();
        let ax = &*a * &x;
        // The worst inconsistency, fixed one at a time.
        let mut worst: Option<(f64, usize, i8)> = None;
        let mut consider = |score: f64, i: usize, to: i8| {
            if score > 0.0 && worst.is_none_or(|w| score > w.0) {
                worst = Some((score, i, to));
            }
        };
        for (c, &i) in s_rows.iter().enumerate() {
            let side = f64::from(state[i]);
            let lam = sol[n + c];
            consider(-side * lam / rho1 - SIGN_TOL, i, 0);
            if qp.soft[i] {
                consider((side * lam - rho1) / rho1 - SIGN_TOL, i, 2 * state[i]);
            }
        }
        for i in 0..m {
            if norms[i] == 0.0 {
                continue;
            }
            match state[i] {
                0 => {
                    consider((ax[i] - qp.ub[i]) / norms[i] - BOUND_TOL, i, 1);
                    consider((qp.lb[i] - ax[i]) / norms[i] - BOUND_TOL, i, -1);
                }
                s if s.abs() == 2 => {
                    let side = f64::from(s.signum());
                    let slack = side * (ax[i] - bound(qp, i, side));
                    consider(-slack / norms[i] - BOUND_TOL, i, s.signum());
                }
                _ => {}
            }
        }
        match worst {
            None => return Some(x),
            Some((_, i, to)) => state[i] = to,
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// min ½|x − c|² over the box [−1, 1]³, started from a point a little off: the projection.
    #[test]
    fn polishes_a_box_projection() {
        let mut qp = QpProblem::zeros(3, 3);
        qp.f = DVector::from_vec(vec![-2.0, 0.5, -0.3]);
        qp.a = DMatrix::identity(3, 3);
        qp.ub = DVector::from_element(3, 1.0);
        qp.lb = DVector::from_element(3, -1.0);
        let x0 = DVector::from_vec(vec![1.0 - 1e-7, -0.5 + 1e-6, 0.3]);
        let x = polish(&qp, &x0).unwrap();
        for (got, want) in x.iter().zip([1.0, -0.5, 0.3]) {
            assert!((got - want).abs() < 1e-14, "{got} vs {want}");
        }
    }

    /// A soft row that cannot hold (closed form x = 1.5, see clarabel_backend's test), started
    /// from a point that guesses the slack zero.
    #[test]
    fn polishes_onto_the_soft_piece() {
        let mut qp = QpProblem::zeros(1, 1);
        qp.a[(0, 0)] = 1.0;
        qp.lb[0] = 2.0;
        qp.soft[0] = true;
        qp.soft_l1_weight = 1.0;
        qp.soft_l2_weight = 1.0;
        let x = polish(&qp, &DVector::from_element(1, 2.0)).unwrap();
        assert!((x[0] - 1.5).abs() < 1e-14, "{}", x[0]);
    }
}

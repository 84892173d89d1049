//! The reference backend: Clarabel's interior-point method on the slack-augmented QP.
//!
//! Variables are `z = [x; s]` with one slack per soft row. Every finite bound becomes one row
//! of Clarabel's nonnegative cone (`Az + σ = b`, `σ ≥ 0`):
//!
//! ```text
//!   hard:  aᵢᵀx ≤ ubᵢ,        −aᵢᵀx ≤ −lbᵢ
//!   soft:  aᵢᵀx − sₖ ≤ ubᵢ,   −aᵢᵀx − sₖ ≤ −lbᵢ,   −sₖ ≤ 0
//! ```
//!
//! The CSC data are rebuilt on every call: this backend is the accurate reference, not the fast
//! path.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT,
    SolverStatus,
};
use nalgebra::{DMatrix, DVector};

use super::{QpOutcome, QpProblem, QpSolver, QpStatus};

/// Clarabel with tight tolerances.
#[derive(Debug, Clone)]
pub struct ClarabelSolver {
    settings: DefaultSettings<f64>,
}

impl Default for ClarabelSolver {
    fn default() -> Self {
        Self::with_tolerance(1e-10)
    }
}

impl ClarabelSolver {
    /// A solver whose gap and feasibility tolerances are `tol` (absolute and relative).
    pub fn with_tolerance(tol: f64) -> Self {
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(200)
            .tol_gap_abs(tol)
            .tol_gap_rel(tol)
            .tol_feas(tol)
            .tol_ktratio(tol.max(1e-12))
            .build()
            .expect("static Clarabel settings are valid");
        Self { settings }
    }
}

fn all_finite(qp: &QpProblem, a: &DMatrix<f64>) -> bool {
    qp.h.iter().all(|v| v.is_finite())
        && qp.f.iter().all(|v| v.is_finite())
        && a.iter().all(|v| v.is_finite())
        && qp.lb.iter().all(|v| !v.is_nan() && *v != f64::INFINITY)
        && qp.ub.iter().all(|v| !v.is_nan() && *v != f64::NEG_INFINITY)
        && qp.soft_l1_weight.is_finite()
        && qp.soft_l2_weight.is_finite()
}

impl QpSolver for ClarabelSolver {
    fn name(&self) -> &'static str {
        "clarabel"
    }

    fn solve(&mut self, qp: &QpProblem, x: &mut DVector<f64>) -> QpOutcome {
        let a = qp.dense_a();
        if a.shape() != (qp.m(), qp.n()) || !all_finite(qp, &a) {
            return QpOutcome {
                status: QpStatus::NumericalError,
                iterations: 0,
            };
        }
        let n = qp.n();
        let m = qp.m();
        let soft_index: Vec<Option<usize>> = {
            let mut k = 0;
            qp.soft
                .iter()
                .map(|&s| {
                    s.then(|| {
                        k += 1;
                        k - 1
                    })
                })
                .collect()
        };
        let ns = soft_index.iter().flatten().count();
        let nz = n + ns;

        // Rows of [A_x | A_s] z ≤ b, collected row-wise first.
        let mut rows: Vec<(usize, f64, f64)> = Vec::with_capacity(2 * m + ns); // (i, sign, b)
        let mut slack_of_row: Vec<Option<usize>> = Vec::with_capacity(2 * m + ns);
        for (i, &slack) in soft_index.iter().enumerate() {
            if qp.ub[i].is_finite() {
                rows.push((i, 1.0, qp.ub[i]));
                slack_of_row.push(slack);
            }
            if qp.lb[i].is_finite() {
                rows.push((i, -1.0, -qp.lb[i]));
                slack_of_row.push(slack);
            }
        }
        let n_constraint_rows = rows.len();
        let total_rows = n_constraint_rows + ns;

        // CSC of A, column by column.
        let mut colptr = Vec::with_capacity(nz + 1);
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        colptr.push(0);
        for j in 0..n {
            for (r, &(i, sign, _)) in rows.iter().enumerate() {
                let v = a[(i, j)];
                if v != 0.0 {
                    rowval.push(r);
                    nzval.push(sign * v);
                }
            }
            colptr.push(rowval.len());
        }
        for k in 0..ns {
            for (r, s) in slack_of_row.iter().enumerate() {
                if *s == Some(k) {
                    rowval.push(r);
                    nzval.push(-1.0);
                }
            }
            rowval.push(n_constraint_rows + k);
            nzval.push(-1.0);
            colptr.push(rowval.len());
        }
        let a = CscMatrix::new(total_rows, nz, colptr, rowval, nzval);
        let mut b: Vec<f64> = rows.iter().map(|&(_, _, b)| b).collect();
        b.extend(std::iter::repeat_n(0.0, ns));

        // Upper triangle of blkdiag(H, ρ₂ I).
        let mut pcol = Vec::with_capacity(nz + 1);
        let mut prow = Vec::new();
        let mut pval = Vec::new();
        pcol.push(0);
        for j in 0..n {
            for i in 0..=j {
                let v = 0.5 * (qp.h[(i, j)] + qp.h[(j, i)]);
                if v != 0.0 {
                    prow.push(i);
                    pval.push(v);
                }
            }
            pcol.push(prow.len());
        }
        for k in 0..ns {
            if qp.soft_l2_weight != 0.0 {
                prow.push(n + k);
                pval.push(qp.soft_l2_weight);
            }
            pcol.push(prow.len());
        }
        let p = CscMatrix::new(nz, nz, pcol, prow, pval);
        let mut q: Vec<f64> = qp.f.iter().copied().collect();
        q.extend(std::iter::repeat_n(qp.soft_l1_weight, ns));

        let cones = [NonnegativeConeT(total_rows)];
        let Ok(mut solver) = DefaultSolver::new(&p, &q, &a, &b, &cones, self.settings.clone())
        else {
            return QpOutcome {
                status: QpStatus::NumericalError,
                iterations: 0,
            };
        };
        solver.solve();
        let sol = &solver.solution;
        let status = match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => QpStatus::Solved,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                QpStatus::Infeasible
            }
            SolverStatus::MaxIterations | SolverStatus::MaxTime => QpStatus::MaxIterations,
            _ => QpStatus::NumericalError,
        };
        if status == QpStatus::Solved {
            for j in 0..n {
                x[j] = sol.x[j];
            }
        }
        QpOutcome {
            status,
            iterations: sol.iterations,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    /// Box-constrained least squares with a closed-form answer: min ½|x − c|², x ≤ 1.
    #[test]
    fn projection_onto_box() {
        let mut qp = QpProblem::zeros(3, 3);
        qp.f = DVector::from_vec(vec![-2.0, 0.5, -0.3]);
        qp.a = DMatrix::identity(3, 3);
        qp.ub = DVector::from_element(3, 1.0);
        qp.lb = DVector::from_element(3, -1.0);
        let mut x = DVector::zeros(3);
        let out = ClarabelSolver::default().solve(&qp, &mut x);
        assert_eq!(out.status, QpStatus::Solved);
        for (got, want) in x.iter().zip([1.0, -0.5, 0.3]) {
            assert!((got - want).abs() < 1e-8, "{got} vs {want}");
        }
    }

    /// A soft row that cannot hold: min ½x², x ≥ 2 (soft, ρ₁ = 1, ρ₂ = 1). With s = 2 − x the
    /// stationarity condition x = ρ₁ + ρ₂ (2 − x) gives x = 1.5.
    #[test]
    fn soft_row_closed_form() {
        let mut qp = QpProblem::zeros(1, 1);
        qp.a[(0, 0)] = 1.0;
        qp.lb[0] = 2.0;
        qp.soft[0] = true;
        qp.soft_l1_weight = 1.0;
        qp.soft_l2_weight = 1.0;
        let mut x = DVector::zeros(1);
        let out = ClarabelSolver::default().solve(&qp, &mut x);
        assert_eq!(out.status, QpStatus::Solved);
        assert!((x[0] - 1.5).abs() < 1e-8, "{}", x[0]);
    }

    #[test]
    fn infeasible_hard_rows_are_reported() {
        let mut qp = QpProblem::zeros(1, 2);
        qp.a[(0, 0)] = 1.0;
        qp.a[(1, 0)] = 1.0;
        qp.lb[0] = 1.0;
        qp.ub[1] = -1.0;
        let mut x = DVector::zeros(1);
        let out = ClarabelSolver::default().solve(&qp, &mut x);
        assert_eq!(out.status, QpStatus::Infeasible);
    }

    #[test]
    fn nan_data_is_a_numerical_error() {
        let mut qp = QpProblem::zeros(2, 0);
        qp.f[0] = f64::NAN;
        let mut x = DVector::zeros(2);
        let out = ClarabelSolver::default().solve(&qp, &mut x);
        assert_eq!(out.status, QpStatus::NumericalError);
    }
}

//! The QP-solver seam.
//!
//! Every MPC step of [`crate::control::mpc`] condenses the paper's problem (eq. (29)–(34)) into one
//! dense, strictly convex QP with box-bounded affine rows, some of them soft:
//!
//! ```text
//!   minimize    ½ xᵀ H x + fᵀ x + Σ_{i ∈ soft} ( ρ₁ sᵢ + ½ ρ₂ sᵢ² )
//!   subject to  lbᵢ      ≤ aᵢᵀ x ≤ ubᵢ        i hard
//!               lbᵢ − sᵢ ≤ aᵢᵀ x ≤ ubᵢ + sᵢ   i soft,  sᵢ ≥ 0
//! ```
//!
//! `lbᵢ = −∞` or `ubᵢ = +∞` switch a side off. The L1 weight `ρ₁` makes the penalty exact: when
//! the hard problem is feasible and `ρ₁` exceeds its largest multiplier, every `sᵢ = 0`. The
//! small quadratic weight `ρ₂` keeps the problem strictly convex in `(x, s)`, so the solution is
//! unique and every backend must find the same one.
//!
//! Backends implement [`QpSolver`]. [`ClarabelSolver`] (interior point, `clarabel` crate) is the
//! reference and the fallback; [`ActiveSetSolver`] (dense dual active set with warm start) is
//! the fast path for the MPC loop.

mod active_set;
mod chains;
mod clarabel_backend;
mod condensed;
mod pattern;
pub mod record;
mod separable;

pub use active_set::{ActiveSetSettings, ActiveSetSettingsError, ActiveSetSolver};
pub use chains::RowChains;
pub use clarabel_backend::ClarabelSolver;
pub use condensed::{StateRow, StateRows, SubsystemRows};
pub use pattern::ColumnPattern;

use std::borrow::Cow;
use std::sync::Arc;

use nalgebra::{DMatrix, DVector};

/// One QP instance in the form of the module docs. All storage is owned and pre-sized, so the
/// MPC overwrites it in place every step.
#[derive(Debug, Clone)]
pub struct QpProblem {
    /// Hessian `H` (n×n, symmetric positive definite).
    pub h: DMatrix<f64>,
    /// Incremented by whoever changes `h`, so that backends can keep a factorization.
    pub h_version: u64,
    /// Linear cost `f` (n).
    pub f: DVector<f64>,
    /// Constraint matrix `A` (m×n), one row per constraint. When [`QpProblem::state_rows`]
    /// gives the rows ([`QpProblem::given_rows`]), they are `A` and `a` need not hold it (the
    /// MPC leaves it 0×0): read `A` through [`QpProblem::a_entry`] or [`QpProblem::dense_a`].
    pub a: DMatrix<f64>,
    /// Where `A` may be non-zero, when its owner knows (`None`: anywhere). Every entry outside
    /// the pattern must be zero; a backend may then skip them (the active set does, in its
    /// violation scan `A x`, bit for bit the dense result). A pattern of another size than `A`
    /// is ignored.
    pub pattern: Option<Arc<ColumnPattern>>,
    /// `A` by its rows' coefficients on the predicted states, when its owner has them
    /// (`None`: not given; rows of another count, or blocks of another size, than the
    /// problem's are not given either). The active set then takes `A x` through the predicted
    /// states and forms a row only when it enters the working set.
    pub state_rows: Option<StateRows>,
    /// Lower bounds (m); `-inf` for none.
    pub lb: DVector<f64>,
    /// Upper bounds (m); `+inf` for none.
    pub ub: DVector<f64>,
    /// Which rows are soft (m).
    pub soft: Vec<bool>,
    /// L1 penalty weight `ρ₁` on each soft row's slack.
    pub soft_l1_weight: f64,
    /// Quadratic penalty weight `ρ₂` on each soft row's slack.
    pub soft_l2_weight: f64,
    /// The rows as constraints continued over the steps of a receding horizon, when the
    /// owner has them (`None`: none; chains of another row count are ignored). A warm start
    /// of the active set then moves the previous working set along with the horizon
    /// ([`RowChains`]). The solution is the same either way.
    pub row_chains: Option<Arc<RowChains>>,
}

impl QpProblem {
    /// A problem with `n` variables and `m` rows, all zero, all rows hard and unbounded.
    pub fn zeros(n: usize, m: usize) -> Self {
        Self {
            h: DMatrix::identity(n, n),
            h_version: 0,
            f: DVector::zeros(n),
            a: DMatrix::zeros(m, n),
            pattern: None,
            state_rows: None,
            lb: DVector::from_element(m, f64::NEG_INFINITY),
            ub: DVector::from_element(m, f64::INFINITY),
            soft: vec![false; m],
            soft_l1_weight: 1.0e4,
            soft_l2_weight: 1.0,
            row_chains: None,
        }
    }

    /// Number of variables `n`.
    pub fn n(&self) -> usize {
        self.f.len()
    }

    /// Number of constraint rows `m`.
    pub fn m(&self) -> usize {
        self.lb.len()
    }

    /// The state rows, when they give this problem's `A` (`m` rows over its `n` variables:
    /// `6N`, or `3N` for one subsystem's).
    pub fn given_rows(&self) -> Option<&StateRows> {
        self.state_rows
            .as_ref()
            .filter(|s| s.rows.len() == self.m() && s.cols() == self.n())
    }

    /// Entry `(i, j)` of `A`.
    pub fn a_entry(&self, i: usize, j: usize) -> f64 {
        match self.given_rows() {
            Some(rows) => rows.entry(i, j),
            None => self.a[(i, j)],
        }
    }

    /// `A` whole: `a`, or formed from the state rows when they give it.
    pub fn dense_a(&self) -> Cow<'_, DMatrix<f64>> {
        match self.given_rows() {
            Some(rows) => Cow::Owned(DMatrix::from_fn(self.m(), self.n(), |i, j| {
                rows.entry(i, j)
            })),
            None => Cow::Borrowed(&self.a),
        }
    }

    /// Make `a` hold `A` whole (from the state rows when they give it), for a reader of `a`.
    pub fn fill_dense_a(&mut self) {
        if let Cow::Owned(a) = self.dense_a() {
            self.a = a;
        }
    }

    /// The slack a soft row needs at `x`: how far `aᵢᵀx` lies outside `[lbᵢ, ubᵢ]` (0 inside).
    pub fn row_violation(&self, i: usize, x: &DVector<f64>) -> f64 {
        let mut ax = 0.0;
        for j in 0..x.len() {
            ax += self.a_entry(i, j) * x[j];
        }
        (self.lb[i] - ax).max(ax - self.ub[i]).max(0.0)
    }

    /// The objective including the soft penalties of the slacks that `x` needs.
    pub fn objective(&self, x: &DVector<f64>) -> f64 {
        let mut j = 0.5 * (x.transpose() * &self.h * x)[(0, 0)] + self.f.dot(x);
        for i in 0..self.m() {
            if self.soft[i] {
                let s = self.row_violation(i, x);
                j += self.soft_l1_weight * s + 0.5 * self.soft_l2_weight * s * s;
            }
        }
        j
    }
}

/// How a solve ended. An outcome, not an error: the caller decides what to do with it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum QpStatus {
    /// Solved to the backend's tolerance.
    Solved,
    /// The iteration cap was reached; the iterate is not optimal.
    MaxIterations,
    /// The hard rows admit no point.
    Infeasible,
    /// Non-finite data, or a factorization that broke down.
    NumericalError,
}

/// What one solve reports besides the solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QpOutcome {
    /// How the solve ended.
    pub status: QpStatus,
    /// Iterations the backend used.
    pub iterations: u32,
}

/// A QP backend. `solve` writes the minimizer into `x` (length `qp.n()`); on input `x` holds
/// the caller's guess, which a backend may use or ignore. After set-up for a given size, a
/// backend should not allocate in `solve`.
pub trait QpSolver: Send {
    /// A short name for reports (`"clarabel"`, `"active_set"`).
    fn name(&self) -> &'static str;
    /// Solve `qp`, writing the solution into `x`.
    fn solve(&mut self, qp: &QpProblem, x: &mut DVector<f64>) -> QpOutcome;
    /// `aᵢᵀx` of every row `i` at the solution of the last solve, when that solve returned
    /// [`QpStatus::Solved`] on a problem that gives its rows ([`QpProblem::given_rows`]) and
    /// the backend formed these products on its way: the numbers [`StateRows::mul`] gives for
    /// that solution, to the bit. `None` otherwise (the default).
    fn row_values(&self) -> Option<&[f64]> {
        None
    }
}

/// Which backend a scenario asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SolverKind {
    /// The `clarabel` interior-point solver: the reference.
    Clarabel,
    /// rvdock's dense dual active-set solver, [`ActiveSetSolver`]: the default.
    #[default]
    ActiveSet,
}

impl SolverKind {
    /// The name used in scenario files and reports.
    pub fn as_str(self) -> &'static str {
        match self {
            SolverKind::Clarabel => "clarabel",
            SolverKind::ActiveSet => "active_set",
        }
    }

    /// A fresh backend of this kind with the default settings.
    pub fn build_default(self) -> Box<dyn QpSolver> {
        match self {
            SolverKind::Clarabel => Box::new(ClarabelSolver::default()),
            SolverKind::ActiveSet => Box::new(ActiveSetSolver::default()),
        }
    }

    /// A fresh backend of this kind; `active_set` configures the active-set backend (and is
    /// checked even when unused, so that a bad setting never waits for a fallback to matter).
    pub fn build(
        self,
        active_set: &ActiveSetSettings,
    ) -> Result<Box<dyn QpSolver>, ActiveSetSettingsError> {
        let solver = ActiveSetSolver::with_settings(*active_set)?;
        Ok(match self {
            SolverKind::Clarabel => Box::new(ClarabelSolver::default()),
            SolverKind::ActiveSet => Box::new(solver),
        })
    }
}

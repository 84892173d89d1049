//! rvdock's own backend: a dense dual active-set method for the QP of [`super`], after
//! Goldfarb & Idnani, "A numerically stable dual method for solving strictly convex quadratic
//! programs", Math. Programming 27, 1983, and the DAQP method of Arnström, Bemporad &
//! Axehill, "A dual active-set solver for embedded quadratic programming using recursive
//! LDLᵀ updates", IEEE TAC 67(8), 2022 (*DAQP* below), including its elimination of the
//! slacks of soft constraints. Written from the published algorithms.
//!
//! # The dual problem
//!
//! Factor `H = RᵀR` once per `h_version` (`R` upper triangular) and keep `R⁻¹`. With the
//! unconstrained minimizer `x_u = −H⁻¹f` and `x = x_u + R⁻¹u`, the cost becomes
//! `½‖u‖² + const` and row `i` reads `aᵢᵀx = mᵢᵀu + aᵢᵀx_u` with `mᵢ = R⁻ᵀaᵢ`
//! (DAQP's change of variables; the rows of `M = AR⁻¹`). Only the rows that enter the working set are ever
//! transformed: `A` changes every MPC step, and forming all of `M` would cost `m n²`.
//!
//! One signed multiplier `λᵢ` per row stands for both sides: `λᵢ > 0` means the upper side
//! is active, `λᵢ < 0` the lower one (`λᵢ = λᵢᵘᵇ − λᵢˡᵇ`), so stationarity is
//! `Hx + f + Aᵀλ = 0`, that is `u = −Mᵀλ`. Write `σᵢ = sign λᵢ` for the side and
//! `dᵢ(σ) = bᵢ(σ) − aᵢᵀx_u` with `bᵢ(+1) = ubᵢ`, `bᵢ(−1) = lbᵢ`.
//!
//! For a soft row, minimizing the Lagrangian over its slack,
//! `min_{s≥0} ρ₁s + ½ρ₂s² − |λᵢ|s = −(|λᵢ| − ρ₁)₊² / (2ρ₂)`, attained at
//! `sᵢ = (|λᵢ| − ρ₁)₊ / ρ₂`, eliminates `sᵢ` (DAQP eliminates the slacks of its quadratic
//! soft-constraint penalty in the same way; the L1 part adds the cap `ρ₁`). The dual is then
//!
//! ```text
//!   minimize  Φ(λ) = ½‖Mᵀλ‖² + Σᵢ dᵢ(σᵢ) λᵢ + Σ_{i soft} (|λᵢ| − ρ₁)₊² / (2ρ₂)
//!   over      σᵢλᵢ ≥ 0  (a row with an infinite side may only take the other sign),
//! ```
//!
//! a convex piecewise quadratic. Each multiplier lives on a *piece*: zero (row inactive);
//! the *hard piece* `0 ≤ σλ ≤ ρ₁` (`σλ ≥ 0` for a hard row, free for a hard equality,
//! `|λ| ≤ ρ₁` for a soft equality), where the slack is zero; or, for a soft row, the *soft
//! piece* `σλ ≥ ρ₁`, where `s = (σλ − ρ₁)/ρ₂ > 0`. With the pieces of the working set `W`
//! fixed, Φ is quadratic and its minimizer over `λ_W` solves (implemented in `solve_dual`)
//!
//! ```text
//!   (M_W M_Wᵀ + D_W) λ_W = −d̃_W,    D_ii = 1/ρ₂, d̃ᵢ = dᵢ − σᵢρ₁/ρ₂   on the soft piece,
//!                                    D_ii = 0,    d̃ᵢ = dᵢ             on the hard piece:
//! ```
//!
//! a soft row adds `1/ρ₂` to the diagonal and shifts its bound once `ρ₁`'s multiplier cap is
//! passed. The primal iterate is `u = −M_Wᵀλ_W`, `x = x_u + R⁻¹u`. At `λᵢ = 0` the one-sided
//! derivatives of Φ are `dᵢ(+1) − mᵢᵀu = ubᵢ − aᵢᵀx` and `aᵢᵀx − lbᵢ`, so a zero multiplier is
//! optimal exactly when row `i` holds: primal feasibility of the dual iterate is the dual's
//! optimality test.
//!
//! # The iteration (a primal active-set method on Φ, as DAQP is on its dual)
//!
//! 1. Solve the system above for `λ*`. If a multiplier of `λ*` leaves its piece by more than
//!    `dual_tol · max(1, ‖λ*‖∞)`, step `λ ← λ + α(λ* − λ)` to the first piece boundary and act on the row
//!    that reached it: a multiplier at zero leaves `W`; at `ρ₁` from below the row switches
//!    to the soft piece, from above back to the hard piece. Repeat.
//! 2. Otherwise `λ = λ*`; form `x` and `Ax`. If no row outside `W` is violated by more than
//!    `primal_tol`, `(x, λ)` satisfies the KKT conditions: done, once the rows of `W` are seen
//!    to hold as equations (slack included); if round-off in the updated factor has made them
//!    drift, the factor is rebuilt from its rows (at most twice per solve) and the loop goes on.
//! 3. Add the most violated row `j` on the violated side, on the hard piece, with `λⱼ = 0`.
//!    If `mⱼ` depends linearly on the hard-piece rows of `W` (the new LDLᵀ pivot falls below
//!    `singular_tol ‖mⱼ‖²`, or `n` rows are already on the hard piece),
//!    `v = (−K_W⁻¹ k, 1)`, `k = M_W mⱼ`, is a null vector of the enlarged matrix: moving `λ`
//!    along `±v` leaves `u` unchanged and changes Φ at the constant rate `±(d̃ⱼ − d̃_Wᵀ K_W⁻¹k)`.
//!    Move in the descending direction (for the entering `j`, towards its violated side)
//!    until a multiplier reaches a piece boundary (act on it as in 1, then add `j`); if none
//!    ever does, Φ is unbounded below and the hard rows are infeasible (Farkas), as in
//!    Goldfarb–Idnani's infeasibility test. A row switching back from the soft to the hard
//!    piece is re-entered the same way.
//!
//! `K_W = M_W M_Wᵀ + D_W = L D Lᵀ` is kept factored: adding a row appends one row of `L`
//! (`O(|W| n + |W|²)`), removing row `p` deletes it and restores the trailing block by the
//! rank-one update `L₃₃D₃L₃₃ᵀ + D_pp l lᵀ` (Gill, Golub, Murray & Saunders, "Methods for
//! modifying matrix factorizations", Math. Comp. 28, 1974, method C1), a positive update and
//! stable. A switch of piece is a removal followed by an append.
//!
//! A soft row with `lb > ub` forces `s ≥ w = (lb − ub)/2`; with `c = (lb + ub)/2` and
//! `t = aᵀx − c` its penalty is `const + (ρ₁ + ρ₂w)|t| + ½ρ₂t²`, so it is solved as a soft
//! equality `aᵀx = c` with the row weight `ρ₁ + ρ₂w`.
//!
//! # Warm start
//!
//! The previous optimal working set (rows, sides, pieces, multipliers) and its factor are
//! kept. On the next solve of the same size, a row whose side is now infinite is dropped, and
//! each multiplier is clamped into its piece. A row whose `aᵢ` is bitwise unchanged (same
//! `h_version`, same `ρ₂`, same piece) keeps its `mᵢ` and its part of `L D Lᵀ`; the others
//! are removed from the factor (back to front) and appended again with the new data, and
//! one that now makes `K_W` singular is dropped. In the condensed MPC the thrust-box and
//! dynamics rows do not change between steps, so only the rows that move with the target are
//! refactored. Any such `λ` is a feasible start for the iteration above, and the first step
//! of 1 removes the rows whose multipliers now have the wrong sign.
//!
//! When the problem chains its rows over a receding horizon ([`QpProblem::row_chains`]), the
//! previous working set is first moved along the chains ([`RowChains`]: an interval of active
//! steps moves down the horizon with time, a terminal row stays), each row with its side,
//! piece and multiplier, and the factor is rebuilt from the moved rows. This is done only
//! after a solve that changed its working set (more than one iteration): a set that stood
//! still has settled, and keeps its factor row for row, which costs nothing.
//!
//! # Cost
//!
//! Per solve: `w = R⁻ᵀf` (`n²/2`; `x_u = −R⁻¹w` is never formed, `aᵢᵀx_u = −mᵢᵀw`); per changed working-set row `mᵢ` (`n²/2`, less for
//! sparse rows) and its factor row (`|W| n + |W|²/2`); per iteration the dual solve (`|W|²`),
//! `x` (`n²/2`) and the violation scan `Ax` (`m n`, or the non-zeros of
//! [`QpProblem::pattern`]: about `m n / 4` for the condensed MPC). Nothing is allocated once
//! the workspace is sized for `(n, m)`.
//!
//! # Limits
//!
//! `ρ₂` must be positive when a row is soft (the problem of [`super`] assumes it; with
//! `ρ₂ = 0` the slack would not be unique) and `ρ₁ ≥ 0`; otherwise the outcome is
//! [`QpStatus::NumericalError`], as for non-finite data or an `H` that is not positive definite.
//! A hard row with `lb > ub` is [`QpStatus::Infeasible`].

use nalgebra::DVector;

use super::separable::Separable;
use super::{QpOutcome, QpProblem, QpSolver, QpStatus, RowChains, SubsystemRows};

/// Settings of [`ActiveSetSolver`], plain data.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ActiveSetSettings {
    /// Cap on iterations (working-set changes plus optimality checks). Default `500` (a cold
    /// start of the random n = 66, m = 250 stress problem with ~90 active rows takes ~370;
    /// some random problems take more, 520 for one with n = 27, m = 143 and 58 active rows,
    /// while the MPC's cold first solves take up to about 130 and its warm ones a few).
    pub max_iter: u32,
    /// A row counts as violated when `aᵢᵀx` lies more than this outside `[lbᵢ, ubᵢ]`, in the
    /// row's own units. Default `1e-9`.
    pub primal_tol: f64,
    /// A multiplier may leave its piece (`σλ < 0`, or the wrong side of `ρ₁`) by this much
    /// times `max(1, ‖λ*‖∞)` before the working set changes, so that round-off in large
    /// multipliers does not cycle. Dimensionless. Default `1e-11`.
    pub dual_tol: f64,
    /// A new row is linearly dependent on the working set when its LDLᵀ pivot falls below
    /// this fraction of `‖mᵢ‖²` (the squared sine of its angle to the span, in the metric of
    /// `H⁻¹`), or when `n` rows are already on the hard piece. Dimensionless. Default `1e-10`.
    pub singular_tol: f64,
    /// Start from the previous optimal working set when the problem size is unchanged.
    /// Default `true`.
    pub warm_start: bool,
}

impl Default for ActiveSetSettings {
    fn default() -> Self {
        Self {
            max_iter: 500,
            primal_tol: 1e-9,
            dual_tol: 1e-11,
            singular_tol: 1e-10,
            warm_start: true,
        }
    }
}

/// A setting that [`ActiveSetSolver::with_settings`] rejects.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ActiveSetSettingsError {
    /// A tolerance is negative or not finite.
    #[error("active-set setting `{name}` must be finite and non-negative, got {value}")]
    BadTolerance {
        /// Which field.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// `max_iter` is zero.
    #[error("active-set setting `max_iter` must be at least 1")]
    ZeroMaxIter,
}

impl ActiveSetSettings {
    /// Checks that every tolerance is finite and non-negative and `max_iter ≥ 1`.
    pub fn validate(&self) -> Result<(), ActiveSetSettingsError> {
        for (name, value) in [
            ("primal_tol", self.primal_tol),
            ("dual_tol", self.dual_tol),
            ("singular_tol", self.singular_tol),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ActiveSetSettingsError::BadTolerance { name, value });
            }
        }
        if self.max_iter == 0 {
            return Err(ActiveSetSettingsError::ZeroMaxIter);
        }
        Ok(())
    }
}

/// The dense dual active-set backend (see the module docs). Holds the factor of `H`, the
/// workspace and the last working set; allocates only when the problem size changes.
///
/// A problem given by its state rows whose `H` couples no translational variable with a
/// rotational one is solved as its two parts (`qp/separable.rs`), each with its own
/// factor, workspace and warm start.
#[derive(Debug, Clone, Default)]
pub struct ActiveSetSolver {
    settings: ActiveSetSettings,
    ws: Workspace,
    parts: Separable,
    /// The last solve was of the two parts.
    split: bool,
    /// The last solve returned [`QpStatus::Solved`] on rows the problem gave, so that the
    /// `Ax` of its optimality test is the state rows' product of its solution.
    row_values: bool,
}

impl ActiveSetSolver {
    /// A solver with the given settings, validated.
    pub fn with_settings(settings: ActiveSetSettings) -> Result<Self, ActiveSetSettingsError> {
        settings.validate()?;
        Ok(Self {
            settings,
            ..Self::default()
        })
    }

    /// The settings in use.
    pub fn settings(&self) -> &ActiveSetSettings {
        &self.settings
    }

    /// Rows in the working set after the last solve (the active rows at a solution).
    pub fn active_set_size(&self) -> usize {
        if self.split {
            self.parts.active_set_size()
        } else {
            self.ws.q
        }
    }

    /// The signed multipliers of the last solve, one per row: `λᵢ > 0` upper side active,
    /// `λᵢ < 0` lower side active, so that `Hx + f + Aᵀλ = 0`; a soft row's slack is
    /// `(|λᵢ| − ρ₁)₊ / ρ₂`. Meaningful after [`QpStatus::Solved`]; empty before the first solve.
    pub fn multipliers(&self) -> &[f64] {
        if self.split {
            &self.parts.lam
        } else {
            &self.ws.lam
        }
    }

    /// Forget the previous working set, so that the next solve starts cold.
    pub fn reset_warm_start(&mut self) {
        self.ws.warm_valid = false;
        self.parts.reset_warm_start();
    }
}

impl QpSolver for ActiveSetSolver {
    fn name(&self) -> &'static str {
        "active_set"
    }

    fn solve(&mut self, qp: &QpProblem, x: &mut DVector<f64>) -> QpOutcome {
        let given = qp.given_rows();
        let out = match given.and_then(|rows| self.parts.solve(&self.settings, qp, rows, x)) {
            Some(out) => {
                self.split = true;
                out
            }
            None => {
                self.split = false;
                let carry = qp.row_chains.as_deref().map_or(Carry::Same, Carry::Chains);
                let (status, iterations) = self.ws.solve(&self.settings, qp, Rows::Own, carry, x);
                QpOutcome { status, iterations }
            }
        };
        self.row_values = given.is_some() && out.status == QpStatus::Solved;
        out
    }

    /// The `Ax` that the optimality test of the last iterate formed: [`StateRows::mul`] on
    /// the rows the problem gave (each part's through [`SubsystemRows::mul`], the same
    /// products on the part's own copy of its variables).
    ///
    /// [`StateRows::mul`]: super::StateRows::mul
    /// [`SubsystemRows::mul`]: super::SubsystemRows::mul
    fn row_values(&self) -> Option<&[f64]> {
        match (self.row_values, self.split) {
            (false, _) => None,
            (true, true) => Some(&self.parts.ax),
            (true, false) => Some(&self.ws.ax),
        }
    }
}

/// Where a [`Workspace`] solve reads the rows of its constraint matrix from.
#[derive(Debug, Clone, Copy)]
pub(super) enum Rows<'a> {
    /// The problem's own: [`QpProblem::given_rows`] when it gives them, else `A` (over its
    /// pattern when it has one).
    Own,
    /// One subsystem's rows of a larger problem (a part of a separable QP); the problem's
    /// `a` and `state_rows` are not read.
    Part(SubsystemRows<'a>),
}

/// Why a solve stopped early.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stop {
    Infeasible,
    Numerical,
    MaxIter,
}

impl Stop {
    fn status(self) -> QpStatus {
        match self {
            Stop::Infeasible => QpStatus::Infeasible,
            Stop::Numerical => QpStatus::NumericalError,
            Stop::MaxIter => QpStatus::MaxIterations,
        }
    }
}

/// What happens to a row whose multiplier reaches the end of its piece.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Event {
    /// `λ` reached zero: the row leaves the working set.
    Zero,
    /// `σλ` reached `ρ₁` from below: switch to the soft piece on side `σ`.
    ToSoft(f64),
    /// `σλ` reached `ρ₁` from above: switch back to the hard piece.
    ToHard,
}

const NONE: u32 = u32::MAX;
const HAS_LO: u8 = 1;
const HAS_HI: u8 = 2;
const EQ: u8 = 4;
const SOFT: u8 = 8;

/// Start of row `r` of the strictly lower triangle of `L`, packed by rows.
#[inline]
fn tri(r: usize) -> usize {
    r * r.saturating_sub(1) / 2
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    // Four accumulators let the compiler vectorize without reassociating.
    let mut acc = [0.0; 4];
    let (ac, ar) = a.split_at(a.len() - a.len() % 4);
    let (bc, br) = b[..a.len()].split_at(ac.len());
    for (x, y) in ac.chunks_exact(4).zip(bc.chunks_exact(4)) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    let mut s = (acc[0] + acc[2]) + (acc[1] + acc[3]);
    for (x, y) in ar.iter().zip(br) {
        s += x * y;
    }
    s
}

#[inline]
fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += alpha * xi;
    }
}

/// `y += Σ_k x_k · a[k·ld .. k·ld + len(k)]`, four columns at a time (one store per four
/// multiply-adds). `len(k)` is `y.len()` for a full matrix, or the triangle's `k + 1`-row
/// prefix when `upper` (entries below the diagonal must be stored as zeros).
fn gemv_cols(a: &[f64], ld: usize, x: &[f64], y: &mut [f64], upper: bool) {
    let rows = y.len();
    let len = |k: usize| if upper { (k + 1).min(rows) } else { rows };
    let mut k = 0;
    while k + 4 <= x.len() {
        let l = len(k + 3);
        let (x0, x1, x2, x3) = (x[k], x[k + 1], x[k + 2], x[k + 3]);
        let c0 = &a[k * ld..k * ld + l];
        let c1 = &a[(k + 1) * ld..(k + 1) * ld + l];
        let c2 = &a[(k + 2) * ld..(k + 2) * ld + l];
        let c3 = &a[(k + 3) * ld..(k + 3) * ld + l];
        for ((((yi, a0), a1), a2), a3) in y[..l].iter_mut().zip(c0).zip(c1).zip(c2).zip(c3) {
            *yi += (x0 * a0 + x1 * a1) + (x2 * a2 + x3 * a3);
        }
        k += 4;
    }
    while k < x.len() {
        let l = len(k);
        axpy(x[k], &a[k * ld..k * ld + l], &mut y[..l]);
        k += 1;
    }
}

/// `y += A x` for a full column-major `A` with `ld` rows: the dense kernel that
/// [`super::ColumnPattern::gemv`] reproduces bit for bit.
#[cfg(test)]
pub(super) fn gemv_dense(a: &[f64], ld: usize, x: &[f64], y: &mut [f64]) {
    gemv_cols(a, ld, x, y, false);
}

/// `outₖ = a[k·ld ..][..len]ᵀ v` for every column `k` (the transposed product of
/// [`gemv_cols`]), four columns at a time so that each load of `v` serves four sums.
fn gemv_cols_t(a: &[f64], ld: usize, v: &[f64], out: &mut [f64], upper: bool) {
    let rows = v.len();
    let len = |k: usize| if upper { (k + 1).min(rows) } else { rows };
    let cols = out.len();
    let mut k = 0;
    while k + 4 <= cols {
        let l = len(k + 3);
        let c0 = &a[k * ld..k * ld + l];
        let c1 = &a[(k + 1) * ld..(k + 1) * ld + l];
        let c2 = &a[(k + 2) * ld..(k + 2) * ld + l];
        let c3 = &a[(k + 3) * ld..(k + 3) * ld + l];
        let mut acc = [[0.0; 2]; 4];
        let pairs = l / 2;
        for p in 0..pairs {
            let (i, j) = (2 * p, 2 * p + 1);
            let (vi, vj) = (v[i], v[j]);
            acc[0][0] += c0[i] * vi;
            acc[0][1] += c0[j] * vj;
            acc[1][0] += c1[i] * vi;
            acc[1][1] += c1[j] * vj;
            acc[2][0] += c2[i] * vi;
            acc[2][1] += c2[j] * vj;
            acc[3][0] += c3[i] * vi;
            acc[3][1] += c3[j] * vj;
        }
        let mut sums = [
            acc[0][0] + acc[0][1],
            acc[1][0] + acc[1][1],
            acc[2][0] + acc[2][1],
            acc[3][0] + acc[3][1],
        ];
        if l % 2 == 1 {
            let i = l - 1;
            sums[0] += c0[i] * v[i];
            sums[1] += c1[i] * v[i];
            sums[2] += c2[i] * v[i];
            sums[3] += c3[i] * v[i];
        }
        out[k..k + 4].copy_from_slice(&sums);
        k += 4;
    }
    while k < cols {
        let l = len(k);
        out[k] = dot(&a[k * ld..k * ld + l], &v[..l]);
        k += 1;
    }
}

/// Where a multiplier `lam` on its piece, moving at rate `delta`, reaches the piece's end:
/// `(t, event, speed)` with `speed` the rate at which it would leave the piece past `t`.
fn piece_limit(
    flags: u8,
    soft_on: bool,
    sigma: f64,
    rho1: f64,
    lam: f64,
    delta: f64,
) -> Option<(f64, Event, f64)> {
    if delta == 0.0 {
        return None;
    }
    if soft_on {
        let sd = sigma * delta;
        (sd < 0.0).then(|| (((sigma * lam - rho1) / -sd).max(0.0), Event::ToHard, -sd))
    } else if flags & EQ != 0 {
        (flags & SOFT != 0).then(|| {
            let sg = delta.signum();
            let speed = delta.abs();
            (
                ((rho1 - sg * lam) / speed).max(0.0),
                Event::ToSoft(sg),
                speed,
            )
        })
    } else {
        let sd = sigma * delta;
        if sd < 0.0 {
            Some(((sigma * lam / -sd).max(0.0), Event::Zero, -sd))
        } else if flags & SOFT != 0 {
            Some((
                ((rho1 - sigma * lam) / sd).max(0.0),
                Event::ToSoft(sigma),
                sd,
            ))
        } else {
            None
        }
    }
}

/// Everything sized for one `(n, m)`; see the module docs for the symbols.
#[derive(Debug, Clone, Default)]
pub(super) struct Workspace {
    n: usize,
    m: usize,
    /// `h_version` that `rinv` belongs to; `None` when there is no valid factor.
    h_version: Option<u64>,
    /// The last factorization of this `h_version` failed.
    h_failed: Option<u64>,
    /// Scratch for the Cholesky factor `L = Rᵀ` (n×n, column-major).
    chol: Vec<f64>,
    /// `R⁻¹`, column `k` at `k n .. k n + k + 1` (upper triangle only).
    rinv: Vec<f64>,
    /// `R⁻¹` by rows: row `l` at `l n .. l n + n`, zeros left of the diagonal.
    rinv_rows: Vec<f64>,
    /// Positions of the nonzeros of `arow`.
    nz: Vec<usize>,
    /// `w = R⁻ᵀf`, so that `x_u = −R⁻¹w` and `aᵢᵀx_u = −mᵢᵀw`.
    wf: Vec<f64>,
    x: Vec<f64>,
    u: Vec<f64>,
    arow: Vec<f64>,
    rho2: f64,
    /// Effective bounds and L1 weight per row (see the `lb > ub` remark).
    lo: Vec<f64>,
    hi: Vec<f64>,
    rho1: Vec<f64>,
    flags: Vec<u8>,
    /// `mᵢ = R⁻ᵀaᵢ` (row-wise, m×n), computed from the copy `asrc` of `aᵢ` with the factor
    /// of epoch `mstamp[i]`; reused while `aᵢ` and the factor are unchanged (bitwise).
    mrows: Vec<f64>,
    asrc: Vec<f64>,
    mstamp: Vec<u64>,
    fac_epoch: u64,
    /// `aᵢᵀx_u`, current when `xstamp[i] == solve_epoch`.
    axu: Vec<f64>,
    xstamp: Vec<u64>,
    solve_epoch: u64,
    /// The `ρ₂` that the soft-piece diagonals of the factor were built with.
    fac_rho2: f64,
    /// `Ax` of the last primal iterate.
    pub(super) ax: Vec<f64>,
    /// Scratch of [`super::StateRows::mul`]: the predicted states of both subsystems.
    predicted: Vec<[f64; 6]>,
    // The working set: rows in factor order, per-row position, side, piece, multiplier.
    pub(super) q: usize,
    /// Rows of the working set on the hard piece.
    n_hard: usize,
    w_row: Vec<u32>,
    pos: Vec<u32>,
    sigma: Vec<f64>,
    soft_on: Vec<bool>,
    pub(super) lam: Vec<f64>,
    /// Strictly lower `L` packed by rows, and `D`, of `K_W = L D Lᵀ`.
    ldl: Vec<f64>,
    dpiv: Vec<f64>,
    // Scratch of length m.
    lstar: Vec<f64>,
    kvec: Vec<f64>,
    yvec: Vec<f64>,
    cvec: Vec<f64>,
    zvec: Vec<f64>,
    // The previous working set, for the warm start.
    pub(super) warm_valid: bool,
    prev_row: Vec<u32>,
    prev_sigma: Vec<f64>,
    prev_soft: Vec<bool>,
    prev_lam: Vec<f64>,
    /// Scratch of [`RowChains::carry`] on the problem's own rows.
    chain_count: Vec<u32>,
    chain_carry: Vec<[u32; 2]>,
    /// Iterations of the last solve: 1 when its working set did not change.
    last_iterations: u32,
}

/// Where a warm start takes the previous working set's rows.
#[derive(Debug, Clone, Copy)]
pub(super) enum Carry<'a> {
    /// Each row as itself.
    Same,
    /// Along the problem's row chains ([`RowChains::carry`]).
    Chains(&'a RowChains),
    /// Given: entry `r` holds the rows (of this problem; `u32::MAX` for none) that continue
    /// row `r` of the previous working set, in its order.
    Given(&'a [[u32; 2]]),
}

impl Workspace {
    fn resize(&mut self, n: usize, m: usize) {
        if self.n == n && self.m == m && self.x.len() == n && self.lo.len() == m {
            return;
        }
        *self = Workspace {
            n,
            m,
            chol: vec![0.0; n * n],
            rinv: vec![0.0; n * n],
            rinv_rows: vec![0.0; n * n],
            nz: vec![0; n],
            wf: vec![0.0; n],
            x: vec![0.0; n],
            u: vec![0.0; n],
            arow: vec![0.0; n],
            lo: vec![0.0; m],
            hi: vec![0.0; m],
            rho1: vec![0.0; m],
            flags: vec![0; m],
            mrows: vec![0.0; m * n],
            asrc: vec![0.0; m * n],
            mstamp: vec![0; m],
            axu: vec![0.0; m],
            xstamp: vec![0; m],
            ax: vec![0.0; m],
            predicted: vec![[0.0; 6]; 2 * (n / 3 + 1)],
            w_row: vec![NONE; m],
            pos: vec![NONE; m],
            sigma: vec![1.0; m],
            soft_on: vec![false; m],
            lam: vec![0.0; m],
            ldl: vec![0.0; tri(m + 1)],
            dpiv: vec![0.0; m],
            lstar: vec![0.0; m],
            kvec: vec![0.0; m],
            yvec: vec![0.0; m],
            cvec: vec![0.0; m],
            zvec: vec![0.0; m],
            prev_row: vec![0; m],
            prev_sigma: vec![0.0; m],
            prev_soft: vec![false; m],
            prev_lam: vec![0.0; m],
            chain_count: vec![0; m],
            chain_carry: Vec::with_capacity(m),
            ..Workspace::default()
        };
    }

    /// Cholesky `H_sym = L Lᵀ` and `R⁻¹ = L⁻ᵀ`; false if `H` is not finite and positive
    /// definite.
    fn factor_h(&mut self, qp: &QpProblem) -> bool {
        let n = self.n;
        let h = qp.h.as_slice();
        let l = &mut self.chol;
        // Symmetrized lower triangle, column-major.
        for j in 0..n {
            for i in j..n {
                let v = 0.5 * (h[j * n + i] + h[i * n + j]);
                if !v.is_finite() {
                    return false;
                }
                l[j * n + i] = v;
            }
        }
        for j in 0..n {
            let hjj = l[j * n + j];
            let mut s = hjj;
            for k in 0..j {
                s -= l[k * n + j] * l[k * n + j];
            }
            if s.is_nan() || s <= 1e-14 * hjj.abs() || !s.is_finite() {
                return false;
            }
            let djj = s.sqrt();
            l[j * n + j] = djj;
            for i in j + 1..n {
                let mut s = l[j * n + i];
                for k in 0..j {
                    s -= l[k * n + i] * l[k * n + j];
                }
                l[j * n + i] = s / djj;
            }
        }
        // Column c of L⁻¹ by forward substitution; (L⁻¹)[i][c] = R⁻¹[c][i] goes to column i
        // of R⁻¹, row c.
        let rinv = &mut self.rinv;
        rinv.iter_mut().for_each(|v| *v = 0.0);
        let z = &mut self.wf; // scratch of length n, overwritten by every solve
        for c in 0..n {
            for i in c..n {
                let mut s = if i == c { 1.0 } else { 0.0 };
                for k in c..i {
                    s -= l[k * n + i] * z[k];
                }
                z[i] = s / l[i * n + i];
                rinv[i * n + c] = z[i];
            }
        }
        for l in 0..n {
            for k in 0..n {
                self.rinv_rows[l * n + k] = rinv[k * n + l];
            }
        }
        self.fac_epoch += 1;
        rinv.iter().all(|v| v.is_finite())
    }

    /// `out = R⁻ᵀ v`: `outₖ = Σ_{l≤k} R⁻¹[l][k] v_l`.
    fn rinv_t_mul(rinv: &[f64], n: usize, v: &[f64], out: &mut [f64]) {
        gemv_cols_t(rinv, n, &v[..n], &mut out[..n], true);
    }

    /// Makes `mᵢ` and `aᵢᵀx_u` current; true if `mᵢ` had to be recomputed.
    fn load_row(&mut self, qp: &QpProblem, rows: Rows<'_>, i: usize) -> bool {
        if self.xstamp[i] == self.solve_epoch && self.mstamp[i] == self.fac_epoch {
            return false;
        }
        let (n, m) = (self.n, self.m);
        match (rows, qp.given_rows()) {
            (Rows::Part(part), _) => part.row_into(i, &mut self.arow[..n]),
            (Rows::Own, Some(rows)) => rows.row_into(i, &mut self.arow[..n]),
            (Rows::Own, None) => {
                let a = qp.a.as_slice();
                for k in 0..n {
                    self.arow[k] = a[k * m + i];
                }
            }
        }
        self.xstamp[i] = self.solve_epoch;
        let src = &mut self.asrc[i * n..(i + 1) * n];
        if self.mstamp[i] == self.fac_epoch && *src == self.arow[..] {
            self.axu[i] = -dot(&self.mrows[i * n..(i + 1) * n], &self.wf);
            return false;
        }
        src.copy_from_slice(&self.arow);
        // mᵢ = R⁻ᵀaᵢ = Σ_l a_l (row l of R⁻¹), skipping zeros: the condensed MPC's rows are
        // sparse (unit rows of the thrust box, one axis or two per state row). Four rows of
        // R⁻¹ at a time over the first one's range (the others are zero there).
        let mut cnt = 0;
        for (l, &v) in self.arow.iter().enumerate() {
            if v != 0.0 {
                self.nz[cnt] = l;
                cnt += 1;
            }
        }
        let out = &mut self.mrows[i * n..(i + 1) * n];
        out.iter_mut().for_each(|v| *v = 0.0);
        let (rr, av) = (&self.rinv_rows, &self.arow);
        let mut g = 0;
        while g + 4 <= cnt {
            let l = [self.nz[g], self.nz[g + 1], self.nz[g + 2], self.nz[g + 3]];
            let (v0, v1, v2, v3) = (av[l[0]], av[l[1]], av[l[2]], av[l[3]]);
            let row = |k: usize| &rr[l[k] * n + l[0]..(l[k] + 1) * n];
            let (r0, r1, r2, r3) = (row(0), row(1), row(2), row(3));
            for ((((o, a0), a1), a2), a3) in out[l[0]..].iter_mut().zip(r0).zip(r1).zip(r2).zip(r3)
            {
                *o += (v0 * a0 + v1 * a1) + (v2 * a2 + v3 * a3);
            }
            g += 4;
        }
        for &l in &self.nz[g..cnt] {
            axpy(av[l], &rr[l * n + l..(l + 1) * n], &mut out[l..]);
        }
        self.axu[i] = -dot(out, &self.wf);
        self.mstamp[i] = self.fac_epoch;
        true
    }

    /// `d̃ᵢ` of the module docs for row `i` on its current side and piece.
    #[inline]
    fn dtilde(&self, i: usize) -> f64 {
        let s = self.sigma[i];
        let b = if s > 0.0 { self.hi[i] } else { self.lo[i] };
        let d = b - self.axu[i];
        if self.soft_on[i] {
            d - s * self.rho1[i] / self.rho2
        } else {
            d
        }
    }

    /// Appends row `i` (with `mᵢ` loaded) to the factor on the given piece. Returns false,
    /// leaving the factor unchanged and `K_W⁻¹`'s forward part `L⁻¹k` in `yvec`, when the
    /// pivot shows linear dependence.
    fn append(&mut self, i: usize, soft: bool, singular_tol: f64) -> bool {
        let (n, q) = (self.n, self.q);
        let mi = &self.mrows[i * n..(i + 1) * n];
        for r in 0..q {
            let w = self.w_row[r] as usize;
            self.kvec[r] = dot(&self.mrows[w * n..(w + 1) * n], mi);
        }
        let mm = dot(mi, mi);
        let kjj = if soft { mm + 1.0 / self.rho2 } else { mm };
        let base = tri(q);
        let mut piv = kjj;
        for r in 0..q {
            let y = self.kvec[r] - dot(&self.ldl[tri(r)..tri(r) + r], &self.yvec[..r]);
            self.yvec[r] = y;
            let l = y / self.dpiv[r];
            self.ldl[base + r] = l;
            piv -= y * l;
        }
        // More than n hard-piece rows are dependent whatever the pivot's round-off says.
        let ok = if soft {
            piv > 0.0
        } else {
            piv > singular_tol * kjj && kjj > 0.0 && self.n_hard < n
        };
        if !ok || !piv.is_finite() {
            return false;
        }
        self.dpiv[q] = piv;
        self.w_row[q] = i as u32;
        self.pos[i] = q as u32;
        self.soft_on[i] = soft;
        self.n_hard += usize::from(!soft);
        self.q = q + 1;
        true
    }

    /// Removes position `p` from the working set and the factor (module docs, method C1).
    fn remove(&mut self, p: usize) {
        let q = self.q;
        let tail = q - p - 1;
        for r in p + 1..q {
            self.zvec[r - p - 1] = self.ldl[tri(r) + p];
        }
        for r in p + 1..q {
            let (src, dst) = (tri(r), tri(r - 1));
            for c in 0..p {
                self.ldl[dst + c] = self.ldl[src + c];
            }
            for c in p + 1..r {
                self.ldl[dst + c - 1] = self.ldl[src + c];
            }
        }
        let alpha0 = self.dpiv[p];
        let removed = self.w_row[p] as usize;
        for r in p..q - 1 {
            self.dpiv[r] = self.dpiv[r + 1];
            self.w_row[r] = self.w_row[r + 1];
            self.pos[self.w_row[r] as usize] = r as u32;
        }
        self.pos[removed] = NONE;
        self.n_hard -= usize::from(!self.soft_on[removed]);
        self.soft_on[removed] = false;
        self.q = q - 1;
        let q = self.q;
        let mut a = alpha0;
        for jj in p..p + tail {
            let pz = self.zvec[jj - p];
            if pz == 0.0 {
                continue;
            }
            let dj = self.dpiv[jj];
            let dnew = dj + a * pz * pz;
            let beta = pz * a / dnew;
            a *= dj / dnew;
            self.dpiv[jj] = dnew;
            for r in jj + 1..q {
                let l = &mut self.ldl[tri(r) + jj];
                self.zvec[r - p] -= pz * *l;
                *l += beta * self.zvec[r - p];
            }
        }
    }

    /// Solves `L D Lᵀ out = rhs` in place on `buf[..q]`.
    fn ldl_solve(ldl: &[f64], dpiv: &[f64], q: usize, buf: &mut [f64]) {
        for r in 0..q {
            let s = dot(&ldl[tri(r)..tri(r) + r], &buf[..r]);
            buf[r] -= s;
        }
        for r in 0..q {
            buf[r] /= dpiv[r];
        }
        for r in (0..q).rev() {
            let v = buf[r];
            axpy(-v, &ldl[tri(r)..tri(r) + r], &mut buf[..r]);
        }
    }

    /// `λ*` of the working set into `lstar[..q]`.
    fn solve_dual(&mut self) {
        for r in 0..self.q {
            self.lstar[r] = -self.dtilde(self.w_row[r] as usize);
        }
        Self::ldl_solve(&self.ldl, &self.dpiv, self.q, &mut self.lstar);
    }

    /// `x = x_u + R⁻¹u = R⁻¹(u − w)` with `u = −M_Wᵀλ_W`, and `ax = A x` (through the
    /// predicted states when the problem gives its state rows, else over the pattern of `A`
    /// when it has one); false if `x` or `Ax` is not finite.
    fn primal(&mut self, qp: &QpProblem, rows: Rows<'_>) -> bool {
        let (n, m) = (self.n, self.m);
        self.u.iter_mut().for_each(|v| *v = 0.0);
        for r in 0..self.q {
            let w = self.w_row[r] as usize;
            axpy(-self.lam[w], &self.mrows[w * n..(w + 1) * n], &mut self.u);
        }
        for (u, w) in self.u.iter_mut().zip(&self.wf) {
            *u -= w;
        }
        self.x.iter_mut().for_each(|v| *v = 0.0);
        gemv_cols(&self.rinv, n, &self.u, &mut self.x, true);
        match (rows, qp.given_rows(), &qp.pattern) {
            (Rows::Part(part), _, _) => part.mul(&self.x, &mut self.ax, &mut self.predicted),
            (Rows::Own, Some(s), _) => s.mul(&self.x, &mut self.ax, &mut self.predicted),
            (Rows::Own, None, Some(p)) if p.rows() == m && p.cols() == n => {
                self.ax.iter_mut().for_each(|v| *v = 0.0);
                p.gemv(qp.a.as_slice(), &self.x, &mut self.ax)
            }
            _ => {
                self.ax.iter_mut().for_each(|v| *v = 0.0);
                gemv_cols(qp.a.as_slice(), m, &self.x, &mut self.ax, false)
            }
        }
        // `x` first: the pattern's product skips the zero entries that would turn a
        // non-finite `x` into NaN in the dense one.
        self.x.iter().all(|v| v.is_finite()) && self.ax.iter().all(|v| v.is_finite())
    }

    /// Acts on `event` of the working-set row `i` whose multiplier is at its piece's end.
    fn apply_event(
        &mut self,
        i: usize,
        event: Event,
        set: &ActiveSetSettings,
        iter: &mut u32,
    ) -> Result<(), Stop> {
        let p = self.pos[i] as usize;
        match event {
            Event::Zero => {
                self.lam[i] = 0.0;
                self.remove(p);
            }
            Event::ToSoft(s) => {
                self.sigma[i] = s;
                self.lam[i] = s * self.rho1[i];
                self.remove(p);
                if !self.append(i, true, set.singular_tol) {
                    return Err(Stop::Numerical);
                }
            }
            Event::ToHard => {
                self.lam[i] = self.sigma[i] * self.rho1[i];
                self.remove(p);
                self.enter_hard(i, false, set, iter)?;
            }
        }
        Ok(())
    }

    /// Brings row `j` (not in `W`, multiplier `lam[j]` on its hard piece, side `sigma[j]`)
    /// into the working set on the hard piece, taking null-space steps while it is linearly
    /// dependent on `W` (module docs, step 3). `entering`: `j` is a violated row at `λⱼ = 0`
    /// (else it is leaving the soft piece at `σλⱼ = ρ₁`).
    fn enter_hard(
        &mut self,
        j: usize,
        entering: bool,
        set: &ActiveSetSettings,
        iter: &mut u32,
    ) -> Result<(), Stop> {
        let mut soft = false;
        loop {
            if self.append(j, soft, set.singular_tol) {
                return Ok(());
            }
            if soft || !self.lam[j].is_finite() {
                return Err(Stop::Numerical);
            }
            if *iter >= set.max_iter {
                return Err(Stop::MaxIter);
            }
            *iter += 1;
            // c = K_W⁻¹ k from the forward part left in yvec.
            let q = self.q;
            self.cvec[..q].copy_from_slice(&self.yvec[..q]);
            for r in 0..q {
                self.cvec[r] /= self.dpiv[r];
            }
            for r in (0..q).rev() {
                let v = self.cvec[r];
                axpy(-v, &self.ldl[tri(r)..tri(r) + r], &mut self.cvec[..r]);
            }
            let mut rate = self.dtilde(j);
            let mut cmax: f64 = 0.0;
            for r in 0..q {
                rate -= self.cvec[r] * self.dtilde(self.w_row[r] as usize);
                cmax = cmax.max(self.cvec[r].abs());
            }
            if !rate.is_finite() {
                return Err(Stop::Numerical);
            }
            // A violated row entering at λⱼ = 0 moves to its violated side (the exact rate
            // is minus its violation); a row leaving the soft piece at λⱼ = σρ₁ moves down Φ.
            let s = if entering {
                self.sigma[j]
            } else if rate < 0.0 {
                1.0
            } else if rate > 0.0 {
                -1.0
            } else {
                -self.sigma[j]
            };
            // The first piece boundary along λ_j += t s, λ_W −= t s c.
            let mut best: Option<(f64, usize, Event)> = piece_limit(
                self.flags[j],
                false,
                self.sigma[j],
                self.rho1[j],
                self.lam[j],
                s,
            )
            .map(|(t, e, _)| (t, j, e));
            let tiny = 1e-13 * cmax.max(1.0);
            for r in 0..q {
                let i = self.w_row[r] as usize;
                let delta = -s * self.cvec[r];
                if self.soft_on[i] || delta.abs() <= tiny {
                    continue;
                }
                if let Some((t, e, _)) = piece_limit(
                    self.flags[i],
                    false,
                    self.sigma[i],
                    self.rho1[i],
                    self.lam[i],
                    delta,
                ) {
                    if best.is_none_or(|b| t < b.0) {
                        best = Some((t, i, e));
                    }
                }
            }
            let Some((t, b, event)) = best else {
                return Err(Stop::Infeasible);
            };
            self.lam[j] += t * s;
            for r in 0..q {
                let i = self.w_row[r] as usize;
                if !self.soft_on[i] {
                    self.lam[i] -= t * s * self.cvec[r];
                }
            }
            if b == j {
                match event {
                    Event::Zero => {
                        self.lam[j] = 0.0;
                        return Ok(());
                    }
                    Event::ToSoft(sg) => {
                        self.sigma[j] = sg;
                        self.lam[j] = sg * self.rho1[j];
                        soft = true;
                    }
                    Event::ToHard => return Err(Stop::Numerical),
                }
            } else {
                match event {
                    Event::Zero => {
                        self.lam[b] = 0.0;
                        self.remove(self.pos[b] as usize);
                    }
                    Event::ToSoft(sg) => {
                        self.sigma[b] = sg;
                        self.lam[b] = sg * self.rho1[b];
                        self.remove(self.pos[b] as usize);
                        if !self.append(b, true, set.singular_tol) {
                            return Err(Stop::Numerical);
                        }
                    }
                    Event::ToHard => return Err(Stop::Numerical),
                }
            }
        }
    }

    /// Validates scalars and bounds and fills the effective row data. Returns the status
    /// that ends the solve before it starts, if any.
    fn load_rows(&mut self, qp: &QpProblem) -> Option<Stop> {
        let (r1, r2) = (qp.soft_l1_weight, qp.soft_l2_weight);
        if !(r1.is_finite() && r2.is_finite() && r1 >= 0.0 && r2 >= 0.0) {
            return Some(Stop::Numerical);
        }
        self.rho2 = r2;
        let m = self.m;
        // Slices of one length, so that the loop indexes them without bounds checks.
        let (lb, ub, soft) = (
            &qp.lb.as_slice()[..m],
            &qp.ub.as_slice()[..m],
            &qp.soft[..m],
        );
        let (los, his) = (&mut self.lo[..m], &mut self.hi[..m]);
        let (rho1s, flags) = (&mut self.rho1[..m], &mut self.flags[..m]);
        let (mut bad, mut infeasible) = (false, false);
        for i in 0..m {
            let (mut lo, mut hi, soft) = (lb[i], ub[i], soft[i]);
            // Checked for the whole problem after the loop: a problem with a bad bound is
            // refused whole, and these rows are loaded again at the next solve.
            bad |= lo.is_nan() || hi.is_nan() || lo == f64::INFINITY || hi == f64::NEG_INFINITY;
            bad |= soft && r2 <= 0.0;
            let mut rho1 = r1;
            if lo > hi {
                if soft {
                    let c = 0.5 * (lo + hi);
                    rho1 += r2 * 0.5 * (lo - hi);
                    lo = c;
                    hi = c;
                } else {
                    infeasible = true;
                }
            }
            let mut fl = 0;
            if lo > f64::NEG_INFINITY {
                fl |= HAS_LO;
            }
            if hi < f64::INFINITY {
                fl |= HAS_HI;
            }
            if lo == hi {
                fl |= EQ;
            }
            if soft {
                fl |= SOFT;
            }
            los[i] = lo;
            his[i] = hi;
            rho1s[i] = rho1;
            flags[i] = fl;
        }
        if bad {
            return Some(Stop::Numerical);
        }
        infeasible.then_some(Stop::Infeasible)
    }

    /// Empties the working set and its factor.
    fn clear_working_set(&mut self) {
        for r in 0..self.q {
            let i = self.w_row[r] as usize;
            self.pos[i] = NONE;
            self.soft_on[i] = false;
        }
        self.q = 0;
        self.n_hard = 0;
    }

    /// Rebuilds `L D Lᵀ` from the working set's rows, in order, dropping (with a zero
    /// multiplier) any row that is now found dependent: the cure for accumulated round-off.
    fn refactor(&mut self, set: &ActiveSetSettings) {
        let q0 = self.q;
        for r in 0..q0 {
            let i = self.w_row[r] as usize;
            self.prev_row[r] = i as u32;
            self.prev_soft[r] = self.soft_on[i];
        }
        self.clear_working_set();
        for k in 0..q0 {
            let i = self.prev_row[k] as usize;
            if !self.append(i, self.prev_soft[k], set.singular_tol) {
                self.lam[i] = 0.0;
            }
        }
    }

    /// The side, multiplier and piece that entry `k` of the previous working set takes in the
    /// new data, or `None` if its side is gone (module docs, warm start).
    fn warm_row(&self, k: usize) -> Option<(f64, f64, bool)> {
        let i = self.prev_row[k] as usize;
        let fl = self.flags[i];
        let mut sg = self.prev_sigma[k];
        let mut lam = self.prev_lam[k];
        let soft_row = fl & SOFT != 0;
        let soft = self.prev_soft[k] && soft_row;
        let rho1 = self.rho1[i];
        if fl & EQ != 0 {
            if soft {
                lam = sg * (sg * lam).max(rho1);
            } else if soft_row {
                lam = lam.clamp(-rho1, rho1);
            }
        } else {
            let need = if sg > 0.0 { HAS_HI } else { HAS_LO };
            if fl & need == 0 {
                return None;
            }
            let mut a = (sg * lam).max(0.0);
            if soft {
                a = a.max(rho1);
            } else if soft_row {
                a = a.min(rho1);
            }
            lam = sg * a;
        }
        if !lam.is_finite() {
            return None;
        }
        if lam != 0.0 {
            sg = lam.signum();
        }
        Some((sg, lam, soft))
    }

    /// Carries the previous working set over to the new data (module docs, warm start).
    /// Rows whose `aᵢ` and piece are unchanged keep their part of the factor (`full` = false:
    /// same `H` and `ρ₂`); the others are taken out and appended again with the new data.
    ///
    /// With `carry` ([`Carry::Given`]) each row goes where it says, with its side, piece and
    /// multiplier; the rows change, so the factor is rebuilt from them.
    fn warm_start(
        &mut self,
        set: &ActiveSetSettings,
        qp: &QpProblem,
        rows: Rows<'_>,
        full: bool,
        carry: Option<&[[u32; 2]]>,
    ) {
        let q0 = self.q;
        let mut kept = 0;
        for r in 0..q0 {
            let i = self.w_row[r] as usize;
            let to = carry.map_or([i as u32, NONE], |c| c[r]);
            for j in to {
                if j != NONE && (j as usize) < self.m && kept < self.m {
                    self.prev_row[kept] = j;
                    self.prev_sigma[kept] = self.sigma[i];
                    self.prev_soft[kept] = self.soft_on[i];
                    self.prev_lam[kept] = self.lam[i];
                    kept += 1;
                }
            }
            if carry.is_some() {
                self.lam[i] = 0.0;
            }
        }
        let full = full || carry.is_some();
        let q0 = kept;
        if full {
            self.clear_working_set();
        } else {
            // Back to front, so that removals leave the earlier positions in place.
            for r in (0..q0).rev() {
                let i = self.w_row[r] as usize;
                let changed = self.load_row(qp, rows, i);
                match self.warm_row(r) {
                    Some((sg, lam, soft)) if !changed && soft == self.soft_on[i] => {
                        self.sigma[i] = sg;
                        self.lam[i] = lam;
                    }
                    _ => {
                        self.lam[i] = 0.0;
                        self.remove(r);
                    }
                }
            }
        }
        for k in 0..q0 {
            let i = self.prev_row[k] as usize;
            if self.pos[i] != NONE {
                continue;
            }
            let Some((sg, lam, soft)) = self.warm_row(k) else {
                continue;
            };
            self.sigma[i] = sg;
            self.load_row(qp, rows, i);
            if self.append(i, soft, set.singular_tol) {
                self.lam[i] = lam;
            }
        }
    }

    /// Whether the next warm start moves the working set along given row chains: only after
    /// a solve that changed it (more than one iteration). A set that stood still has
    /// settled where it is, and stays in place with its factor.
    pub(super) fn moves_set(&self) -> bool {
        self.last_iterations > 1
    }

    /// The rows of the working set, in factor order.
    pub(super) fn working_rows(&self) -> &[u32] {
        &self.w_row[..self.q]
    }

    pub(super) fn solve(
        &mut self,
        set: &ActiveSetSettings,
        qp: &QpProblem,
        rows: Rows<'_>,
        carry: Carry<'_>,
        xout: &mut DVector<f64>,
    ) -> (QpStatus, u32) {
        let (n, m) = (qp.f.len(), qp.lb.len());
        let rows_fit = match (rows, qp.given_rows()) {
            (Rows::Part(part), _) => part.len() == m && part.cols() == n,
            (Rows::Own, Some(_)) => true,
            (Rows::Own, None) => qp.a.nrows() == m && qp.a.ncols() == n,
        };
        if qp.h.nrows() != n
            || qp.h.ncols() != n
            || !rows_fit
            || qp.ub.len() != m
            || qp.soft.len() != m
            || xout.len() != n
        {
            return (QpStatus::NumericalError, 0);
        }
        self.resize(n, m);
        let warm = set.warm_start && self.warm_valid;
        self.warm_valid = false;
        // The previous working set stays in place (with its factor) for the warm start.
        if !warm {
            self.clear_working_set();
        }
        for (l, &p) in self.lam.iter_mut().zip(&self.pos) {
            if p == NONE {
                *l = 0.0;
            }
        }

        if !qp.f.iter().all(|v| v.is_finite()) {
            return (QpStatus::NumericalError, 0);
        }
        let mut refactored = false;
        if self.h_version != Some(qp.h_version) {
            refactored = true;
            if self.h_failed == Some(qp.h_version) {
                return (QpStatus::NumericalError, 0);
            }
            if !self.factor_h(qp) {
                self.h_version = None;
                self.h_failed = Some(qp.h_version);
                return (QpStatus::NumericalError, 0);
            }
            self.h_version = Some(qp.h_version);
            self.h_failed = None;
        }
        if let Some(stop) = self.load_rows(qp) {
            return (stop.status(), 0);
        }
        // w = R⁻ᵀf (x_u = −R⁻¹w is never formed).
        Self::rinv_t_mul(&self.rinv, n, qp.f.as_slice(), &mut self.wf);
        self.solve_epoch += 1;
        if warm {
            let full = refactored || self.fac_rho2 != self.rho2;
            match carry {
                Carry::Same => self.warm_start(set, qp, rows, full, None),
                Carry::Given(_) | Carry::Chains(_) if !self.moves_set() => {
                    self.warm_start(set, qp, rows, full, None)
                }
                Carry::Given(c) => self.warm_start(set, qp, rows, full, Some(c)),
                Carry::Chains(chains) if chains.len() == m => {
                    let mut out = std::mem::take(&mut self.chain_carry);
                    chains.carry(&self.w_row[..self.q], &mut self.chain_count, &mut out);
                    self.warm_start(set, qp, rows, full, Some(&out));
                    self.chain_carry = out;
                }
                Carry::Chains(_) => self.warm_start(set, qp, rows, full, None),
            }
        } else {
            self.clear_working_set();
        }
        self.fac_rho2 = self.rho2;

        let mut iter = 0u32;
        let result = self.iterate(set, qp, rows, &mut iter);
        self.last_iterations = iter;
        match result {
            Ok(()) | Err(Stop::MaxIter) => {
                if result.is_err() && !self.primal(qp, rows) {
                    return (QpStatus::NumericalError, iter);
                }
                xout.as_mut_slice().copy_from_slice(&self.x);
                self.warm_valid = true;
                let status = if result.is_ok() {
                    QpStatus::Solved
                } else {
                    QpStatus::MaxIterations
                };
                (status, iter)
            }
            Err(stop) => {
                self.clear_working_set();
                (stop.status(), iter)
            }
        }
    }

    /// Whether every working-set row meets its equation `aᵢᵀx = bᵢ(σ) + σsᵢ` to
    /// `10 primal_tol (1 + |bᵢ|)`, with `ax` current.
    fn working_rows_hold(&self, set: &ActiveSetSettings) -> bool {
        (0..self.q).all(|r| {
            let i = self.w_row[r] as usize;
            let sg = self.sigma[i];
            let b = if sg > 0.0 { self.hi[i] } else { self.lo[i] };
            let slack = if self.soft_on[i] {
                (sg * self.lam[i] - self.rho1[i]) / self.rho2
            } else {
                0.0
            };
            (self.ax[i] - b - sg * slack).abs() <= 10.0 * set.primal_tol * (1.0 + b.abs())
        })
    }

    /// The main loop of the module docs. On `Ok`, `x` holds the solution.
    fn iterate(
        &mut self,
        set: &ActiveSetSettings,
        qp: &QpProblem,
        rows: Rows<'_>,
        iter: &mut u32,
    ) -> Result<(), Stop> {
        let mut refactors = 0;
        loop {
            if *iter >= set.max_iter {
                return Err(Stop::MaxIter);
            }
            *iter += 1;
            // 1. The minimizer of Φ on the working set's pieces, and the first boundary.
            self.solve_dual();
            let q = self.q;
            let mut lmax: f64 = 1.0;
            for &ls in &self.lstar[..q] {
                if !ls.is_finite() {
                    return Err(Stop::Numerical);
                }
                lmax = lmax.max(ls.abs());
            }
            let tol = set.dual_tol * lmax;
            let mut best: Option<(f64, usize)> = None;
            let mut event = Event::Zero;
            for r in 0..q {
                let i = self.w_row[r] as usize;
                let ls = self.lstar[r];
                let lam = self.lam[i];
                if let Some((t, e, speed)) = piece_limit(
                    self.flags[i],
                    self.soft_on[i],
                    self.sigma[i],
                    self.rho1[i],
                    lam,
                    ls - lam,
                ) {
                    if t < 1.0 && (1.0 - t) * speed > tol && best.is_none_or(|b| t < b.0) {
                        best = Some((t, i));
                        event = e;
                    }
                }
            }
            if let Some((t, b)) = best {
                for r in 0..q {
                    let i = self.w_row[r] as usize;
                    self.lam[i] += t * (self.lstar[r] - self.lam[i]);
                }
                self.apply_event(b, event, set, iter)?;
                continue;
            }
            for r in 0..q {
                let i = self.w_row[r] as usize;
                self.lam[i] = self.lstar[r];
                if self.flags[i] & EQ != 0 && !self.soft_on[i] && self.lam[i] != 0.0 {
                    self.sigma[i] = self.lam[i].signum();
                }
            }
            // 2. The primal iterate and the most violated row outside W.
            if !self.primal(qp, rows) {
                return Err(Stop::Numerical);
            }
            let mut worst = set.primal_tol;
            let mut jbest = NONE;
            let mut side = 1.0;
            let m = self.m;
            let (ax, his, los, pos) = (&self.ax[..m], &self.hi[..m], &self.lo[..m], &self.pos[..m]);
            for i in 0..m {
                let axi = ax[i];
                let vhi = axi - his[i];
                let vlo = los[i] - axi;
                let v = vhi.max(vlo);
                if v > worst && pos[i] == NONE {
                    worst = v;
                    jbest = i as u32;
                    side = if vhi >= vlo { 1.0 } else { -1.0 };
                }
            }
            if jbest == NONE {
                // The working set's own rows must hold as equations (slack included); if
                // round-off in the updated factor says otherwise, refactor and go on.
                if self.working_rows_hold(set) {
                    return Ok(());
                }
                if refactors >= 2 {
                    return Err(Stop::Numerical);
                }
                refactors += 1;
                self.refactor(set);
                continue;
            }
            // 3. Add it on the hard piece (straight to the soft piece when ρ₁ = 0).
            let j = jbest as usize;
            self.sigma[j] = side;
            self.lam[j] = 0.0;
            self.load_row(qp, rows, j);
            if self.flags[j] & SOFT != 0 && self.rho1[j] == 0.0 {
                if !self.append(j, true, set.singular_tol) {
                    return Err(Stop::Numerical);
                }
            } else {
                self.enter_hard(j, true, set, iter)?;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    /// `L D Lᵀ` of the working set against `M_W M_Wᵀ + D_W` built directly.
    fn factor_error(ws: &Workspace) -> f64 {
        let (n, q) = (ws.n, ws.q);
        let mut worst: f64 = 0.0;
        for r in 0..q {
            for c in 0..=r {
                let (wr, wc) = (ws.w_row[r] as usize, ws.w_row[c] as usize);
                let mut k = dot(
                    &ws.mrows[wr * n..(wr + 1) * n],
                    &ws.mrows[wc * n..(wc + 1) * n],
                );
                if r == c && ws.soft_on[wr] {
                    k += 1.0 / ws.rho2;
                }
                let l = |i: usize, j: usize| match i.cmp(&j) {
                    std::cmp::Ordering::Equal => 1.0,
                    std::cmp::Ordering::Greater => ws.ldl[tri(i) + j],
                    std::cmp::Ordering::Less => 0.0,
                };
                let ldl: f64 = (0..q).map(|j| l(r, j) * ws.dpiv[j] * l(c, j)).sum();
                worst = worst.max((ldl - k).abs());
            }
        }
        worst
    }

    /// Appends and removals in random order keep the factor exact; a dependent row is refused.
    #[test]
    fn ldl_updates_track_the_gram_matrix() {
        let (n, m) = (6, 12);
        let mut qp = QpProblem::zeros(n, m);
        let mut seed = 1u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        qp.a = DMatrix::from_fn(m, n, |_, _| rnd());
        qp.h = DMatrix::from_fn(n, n, |_, _| rnd());
        qp.h = &qp.h * qp.h.transpose() + DMatrix::identity(n, n);
        // Row 11 duplicates row 0 (dependent when both on the hard piece).
        for k in 0..n {
            qp.a[(11, k)] = qp.a[(0, k)];
        }
        let mut ws = Workspace::default();
        ws.resize(n, m);
        assert!(ws.factor_h(&qp));
        ws.rho2 = 0.5;
        ws.solve_epoch = 1;
        for i in 0..m {
            ws.load_row(&qp, Rows::Own, i);
        }
        for i in 0..5 {
            assert!(ws.append(i, i % 2 == 1, 1e-12));
        }
        assert!(factor_error(&ws) < 1e-12);
        assert!(!ws.append(11, false, 1e-12), "duplicate of a hard row");
        assert!(ws.append(11, true, 1e-12), "soft duplicate is regular");
        assert!(factor_error(&ws) < 1e-12);
        for p in [2, 0, 3] {
            ws.remove(p);
            assert!(factor_error(&ws) < 1e-12, "after removing {p}");
        }
        for i in 5..9 {
            assert!(ws.append(i, false, 1e-12));
        }
        assert!(factor_error(&ws) < 1e-12);
        ws.remove(ws.q - 1);
        ws.remove(1);
        assert!(factor_error(&ws) < 1e-12);
    }

    /// `R⁻¹` of the Cholesky factor: `R⁻ᵀ H R⁻¹ = I`.
    #[test]
    fn inverse_factor_whitens_h() {
        let n = 5;
        let b = DMatrix::from_fn(n, n, |i, j| ((i * 7 + j * 3) % 5) as f64 - 2.0);
        let mut qp = QpProblem::zeros(n, 0);
        qp.h = &b * b.transpose() + DMatrix::identity(n, n);
        let mut ws = Workspace::default();
        ws.resize(n, 0);
        assert!(ws.factor_h(&qp));
        let rinv = DMatrix::from_fn(n, n, |l, k| if l <= k { ws.rinv[k * n + l] } else { 0.0 });
        let w = rinv.transpose() * &qp.h * &rinv;
        assert!((w - DMatrix::identity(n, n)).amax() < 1e-12);
    }
}

//! KKT conditions of the MPC's QP solution on recorded closed-loop steps of the paper scenario.
//!
//! The QP of `rvdock::qp` is
//!
//! ```text
//!   min ½ xᵀHx + fᵀx + Σ_soft (ρ₁ sᵢ + ½ ρ₂ sᵢ²)   s.t.  lbᵢ − sᵢ ≤ aᵢᵀx ≤ ubᵢ + sᵢ  (sᵢ ≡ 0 hard)
//! ```
//!
//! Sign convention: one multiplier `λᵢ` per row, with the Lagrangian
//! `½xᵀHx + fᵀx + Σ λᵢ aᵢᵀx + …`, so stationarity in `x` reads `Hx + f + Aᵀλ = 0` and
//! `λᵢ ≥ 0` when row i rests on (or beyond) its upper bound, `λᵢ ≤ 0` on its lower bound, `λᵢ = 0`
//! strictly inside. Stationarity in a soft row's slack gives `ρ₁ + ρ₂ sᵢ = |λᵢ| + νᵢ` with
//! `νᵢ ≥ 0` the multiplier of `sᵢ ≥ 0`: `|λᵢ| ≤ ρ₁ + ρ₂ sᵢ`, with equality when `sᵢ > 0`.
//!
//! The checks, on every agent at every MPC step of the first 2 s of the closed loop:
//!
//! 1. **KKT at the applied solution.** With `sᵢ` the violation of soft row i at the returned
//!    `x`, the multipliers of the violated soft rows are *fixed* to `±(ρ₁ + ρ₂ sᵢ)` (so the
//!    equality case is checked through stationarity), and those of the rows resting on a bound
//!    are recovered by least squares from `Hx + f + Aᵀλ = 0`. Then: stationarity, hard-row
//!    feasibility (1e-7), multiplier signs, `|λᵢ| ≤ ρ₁ + ρ₂ sᵢ`, and complementarity
//!    `Σ|λᵢ|·gapᵢ ≈ 0`. A point 1e-3 off the solution must fail the same check.
//! 2. **An exact oracle.** [`rvdock_oracle::polish`], a primal–dual active-set solve (dense LU
//!    on the equality-constrained KKT system, independent of the interior point and of rvdock's
//!    solvers) started from the tight re-solve, gives the minimizer `x*` to rounding; KKT there
//!    holds to ~1e-15.
//! 3. **Independent re-solve.** `ClarabelSolver::with_tolerance(1e-12)` from a cold start. Both
//!    it and the applied solution must be hard-feasible, above `J*` by no more than their
//!    tolerance, and obey the strong-convexity bound `½ λ_min(H) ‖x − x*‖² ≤ J(x) − J*`.
//!
//! Why `x` agrees only to ~1e-5, not 1e-6: at these steps some rows sit on their bound with a
//! zero multiplier (degenerate). An interior point approaches such a row like `√μ`, so even at a
//! 1e-12 gap the iterate is ~1e-5 off the face (measured: tight re-solve within 1.0e-5 of `x*`,
//! applied solution within 9.2e-5, both consistent with their objective gaps). The exact
//! active-set solution is the oracle that pins the minimizer down.

use nalgebra::{DMatrix, DVector};
use rvdock::agent::Agent;
use rvdock::control::{MpcOutcome, MpcStatus};
use rvdock::qp::{ClarabelSolver, QpProblem, QpSolver, QpStatus};
use rvdock::scenario::Scenario;
use rvdock::sim::{Monitor, Simulation};

/// Residuals of the KKT conditions at `x`. (The counts and diagnostics are read through `Debug`
/// in failure messages.)
#[derive(Debug, Clone, Copy)]
#[allow(dead_code)]
struct Kkt {
    /// `‖Hx + f + Aᵀλ‖∞ / max(‖Hx‖∞, ‖f‖∞, ‖Aᵀλ‖∞, 1)`.
    stationarity_rel: f64,
    /// Largest violation of a hard row (in the row's unit).
    hard_infeasibility: f64,
    /// Largest sign error: `max(−λᵢ)` on upper-active rows, `max(λᵢ)` on lower-active rows,
    /// relative to `ρ₁`.
    sign_error_rel: f64,
    /// Largest `|λᵢ| − (ρ₁ + ρ₂ sᵢ)` over soft rows resting on a bound, relative to `ρ₁`.
    soft_bound_excess_rel: f64,
    /// Complementarity: `Σ |λᵢ|·gapᵢ` over the candidate rows (gapᵢ ≥ 0: distance of `aᵢᵀx`
    /// to the bound it rests on), relative to `max(|J|, 1)`.
    complementarity_rel: f64,
    /// Candidate rows on a bound (hard, and soft with zero slack); of those, rows with a
    /// multiplier above `1e-6 ρ₁`; soft rows beyond a bound.
    active: usize,
    strongly_active: usize,
    violated: usize,
    /// Largest slack.
    max_slack: f64,
    /// Smallest distance in `x`-space to a bound among the rows counted inactive.
    min_inactive_gap: f64,
    /// Condition number of the candidate rows `A_F` (the least squares is well posed).
    cond_af: f64,
}

/// A row is a candidate for resting on a bound when `x` lies within this distance of the row's
/// bounding hyperplane (in `x`-space: the gap divided by `‖aᵢ‖`). The applied interior-point
/// solution is ~1e-5 off degenerate faces; candidates that are in fact inactive get `λᵢ ≈ 0`
/// from the least squares, and complementarity `Σ|λᵢ|·gapᵢ ≈ 0` is checked over all of them.
const ACTIVE_TOL: f64 = 1e-4;
/// A soft row counts as violated when its slack exceeds this.
const SLACK_TOL: f64 = 1e-7;

fn kkt(qp: &QpProblem, x: &DVector<f64>, active_tol: f64) -> Kkt {
    let n = qp.n();
    let m = qp.m();
    let (rho1, rho2) = (qp.soft_l1_weight, qp.soft_l2_weight);
    let ax = &qp.a * x;
    let hx = &qp.h * x;
    let g = &hx + &qp.f;
    // side[i]: +1 on/above ub, −1 on/below lb, 0 inside; fixed multipliers for violated rows.
    let mut lam = DVector::zeros(m);
    let mut free: Vec<(usize, f64, f64)> = Vec::new(); // (row, side, gap ≥ 0)
    let mut hard_infeasibility: f64 = 0.0;
    let mut min_inactive_gap = f64::INFINITY;
    let mut violated = 0;
    let mut max_slack: f64 = 0.0;
    for i in 0..m {
        let norm = qp.a.row(i).norm();
        if norm == 0.0 {
            continue; // a switched-off row
        }
        let up = ax[i] - qp.ub[i];
        let lo = qp.lb[i] - ax[i];
        if !qp.soft[i] {
            hard_infeasibility = hard_infeasibility.max(up).max(lo);
        }
        let s = if qp.soft[i] {
            qp.row_violation(i, x)
        } else {
            0.0
        };
        max_slack = max_slack.max(s);
        let tol = active_tol * norm;
        let side = if up >= -tol {
            1.0
        } else if lo >= -tol {
            -1.0
        } else {
            min_inactive_gap = min_inactive_gap.min((-up).min(-lo) / norm);
            0.0
        };
        if side == 0.0 {
            continue;
        }
        if qp.soft[i] && s > SLACK_TOL {
            lam[i] = side * (rho1 + rho2 * s);
            violated += 1;
        } else {
            let gap = if side > 0.0 { -up } else { -lo };
            free.push((i, side, gap.max(0.0)));
        }
    }
    // Least squares for the multipliers of the rows on a bound: A_Fᵀ λ_F = −(g + A_Vᵀ λ_V).
    let rhs = -(&g + qp.a.transpose() * &lam);
    let mut af_t = DMatrix::zeros(n, free.len());
    for (c, &(i, _, _)) in free.iter().enumerate() {
        af_t.set_column(c, &qp.a.row(i).transpose());
    }
    let mut cond_af = 1.0;
    if !free.is_empty() {
        // Minimum-norm least squares by SVD (the candidate rows may be dependent), with two
        // steps of iterative refinement.
        let svd = af_t.clone().svd(true, true);
        let (smax, smin) = (svd.singular_values.max(), svd.singular_values.min());
        cond_af = smax / smin;
        let solve = |b: &DVector<f64>| svd.solve(b, 1e-12 * smax).unwrap();
        let mut lf = solve(&rhs);
        for _ in 0..2 {
            let r1 = &rhs - &af_t * &lf;
            lf += solve(&r1);
        }
        for (c, &(i, _, _)) in free.iter().enumerate() {
            lam[i] = lf[c];
        }
    }
    let at_lam = qp.a.transpose() * &lam;
    let res = &g + &at_lam;
    let scale = hx.amax().max(qp.f.amax()).max(at_lam.amax()).max(1.0);
    let mut sign_error: f64 = 0.0;
    let mut soft_excess = f64::NEG_INFINITY;
    let mut comp = 0.0;
    let mut strongly_active = 0;
    for &(i, side, gap) in &free {
        sign_error = sign_error.max(-side * lam[i]);
        comp += lam[i].abs() * gap;
        if lam[i].abs() > 1e-6 * rho1 {
            strongly_active += 1;
        }
        if qp.soft[i] {
            let s = qp.row_violation(i, x);
            soft_excess = soft_excess.max(lam[i].abs() - (rho1 + rho2 * s));
        }
    }
    Kkt {
        stationarity_rel: res.amax() / scale,
        hard_infeasibility,
        sign_error_rel: sign_error / rho1,
        soft_bound_excess_rel: soft_excess / rho1,
        complementarity_rel: comp / qp.objective(x).abs().max(1.0),
        active: free.len(),
        strongly_active,
        violated,
        max_slack,
        min_inactive_gap,
        cond_af,
    }
}

/// Thresholds of one KKT check.
struct Tol {
    /// Candidate distance (see [`ACTIVE_TOL`]).
    active: f64,
    stationarity: f64,
    complementarity: f64,
    hard: f64,
    sign: f64,
}

/// The applied (production) solution: Clarabel at a 1e-10 relative gap. Near-degenerate rows
/// (on a bound with `λ ≈ 0`) leave an interior-point iterate ~√μ ≈ 1e-5 off the active face,
/// so stationarity with exact active-set multipliers holds to a few 1e-6, not to rounding.
const APPLIED: Tol = Tol {
    active: ACTIVE_TOL,
    stationarity: 2e-5,
    complementarity: 1e-5,
    hard: 1e-7,
    sign: 1e-6,
};
/// The exact active-set solution: everything to rounding.
const EXACT: Tol = Tol {
    active: 1e-9,
    stationarity: 1e-10,
    complementarity: 1e-12,
    hard: 1e-9,
    sign: 1e-9,
};

fn kkt_holds(k: &Kkt, t: &Tol) -> bool {
    k.stationarity_rel < t.stationarity
        && k.complementarity_rel < t.complementarity
        && k.hard_infeasibility < t.hard
        && k.sign_error_rel < t.sign
        && k.soft_bound_excess_rel < t.sign
}

/// `J(x) − J(y)`, evaluated in difference form to avoid cancellation.
fn objective_gap(qp: &QpProblem, x: &DVector<f64>, y: &DVector<f64>) -> f64 {
    let d = x - y;
    let sum = x + y;
    let mut j = 0.5 * d.dot(&(&qp.h * &sum)) + qp.f.dot(&d);
    for i in 0..qp.m() {
        if qp.soft[i] {
            let (sx, sy) = (qp.row_violation(i, x), qp.row_violation(i, y));
            j += qp.soft_l1_weight * (sx - sy) + 0.5 * qp.soft_l2_weight * (sx - sy) * (sx + sy);
        }
    }
    j
}

/// What one agent's check measured.
#[derive(Debug, Clone, Copy)]
struct Measured {
    /// KKT at the applied solution and at the exact one.
    applied: Kkt,
    exact: Kkt,
    /// `|x_applied − x*|∞`, `|x_tight − x*|∞`, `|x_applied − x_tight|∞`.
    dx_applied: f64,
    dx_tight: f64,
    dx_applied_tight: f64,
    /// `J(x_applied) − J(x*)` and `J(x_tight) − J(x*)`, relative to `|J*|`.
    dj_applied_rel: f64,
    dj_tight_rel: f64,
}

/// `x` is a hard-feasible point whose objective exceeds the minimum by `dj`: since `J` is
/// `λ_min(H)`-strongly convex, `½ λ_min ‖x − x*‖² ≤ J(x) − J(x*)`.
fn assert_quadratic_growth(
    label: &str,
    qp: &QpProblem,
    lmin: f64,
    x: &DVector<f64>,
    xs: &DVector<f64>,
) -> f64 {
    let dj = objective_gap(qp, x, xs);
    let j_star = qp.objective(xs).abs().max(1.0);
    let d = (x - xs).norm();
    assert!(
        dj >= -1e-13 * j_star,
        "{label}: J below the minimum by {dj:e}"
    );
    assert!(
        0.5 * lmin * d * d <= dj.max(0.0) + 1e-13 * j_star,
        "{label}: |x − x*| = {d:e} not explained by J(x) − J* = {dj:e}"
    );
    dj / j_star
}

/// Check one agent's last step: KKT at the applied solution; an exact active-set solve
/// satisfies KKT to rounding; an independent tight re-solve and the applied solution are
/// consistent with it.
fn check_agent(label: &str, agent: &Agent, out: &MpcOutcome) -> Measured {
    assert_eq!(out.status, MpcStatus::Solved, "{label}");
    let qp = agent.mpc().last_qp();
    let x = agent.mpc().last_solution();
    let applied = kkt(qp, x, APPLIED.active);
    assert!(
        kkt_holds(&applied, &APPLIED),
        "{label}: KKT at the applied solution {applied:?}"
    );
    // The correction applied is the first block of the solution; the reported slack is the
    // largest soft-row violation.
    for i in 0..6 {
        assert_eq!(out.correction[i], x[i], "{label}");
    }
    assert!(
        (out.max_slack - applied.max_slack).abs() <= 1e-12 * applied.max_slack.max(1.0),
        "{label}"
    );

    // Independent re-solve, cold start, tighter tolerance.
    let mut x2 = DVector::zeros(qp.n());
    let o = ClarabelSolver::with_tolerance(1e-12).solve(qp, &mut x2);
    assert_eq!(o.status, QpStatus::Solved, "{label}");
    // The exact minimizer, by active set from the tight solution.
    let xs = rvdock_oracle::polish(qp, &x2).unwrap_or_else(|| panic!("{label}: active set stalls"));
    let exact = kkt(qp, &xs, EXACT.active);
    assert!(
        kkt_holds(&exact, &EXACT),
        "{label}: KKT at the exact solution {exact:?}"
    );

    let lmin = qp.h.clone().symmetric_eigen().eigenvalues.min();
    let dj_applied_rel = assert_quadratic_growth(label, qp, lmin, x, &xs);
    let dj_tight_rel = assert_quadratic_growth(label, qp, lmin, &x2, &xs);
    // Within the backends' tolerances (relative duality gap 1e-10 and 1e-12).
    assert!(dj_applied_rel < 1e-9, "{label}: ΔJ/J = {dj_applied_rel:e}");
    assert!(dj_tight_rel < 1e-11, "{label}: ΔJ/J = {dj_tight_rel:e}");
    let m = Measured {
        applied,
        exact,
        dx_applied: (x - &xs).amax(),
        dx_tight: (&x2 - &xs).amax(),
        dx_applied_tight: (x - &x2).amax(),
        dj_applied_rel,
        dj_tight_rel,
    };
    // The same minimizer, to the accuracy the interior point reaches at near-degenerate rows.
    assert!(m.dx_tight < 1e-4, "{label}: {m:?}");
    assert!(m.dx_applied < 1e-3, "{label}: {m:?}");
    m
}

/// Checks every MPC solution of the closed loop as it is made.
struct KktCheck(Vec<Measured>);

impl Monitor for KktCheck {
    fn on_sample(&mut self, sim: &Simulation) {
        for i in 0..sim.servicers() {
            let Some(out) = sim.report(i).outcome else {
                continue;
            };
            let label = format!("t = {:.1} s, servicer {}", sim.time_s(), i + 1);
            let agent = sim.agent(i).expect("in-process agents");
            let m = check_agent(&label, agent, &out);
            // Not vacuous: rows rest on bounds with nonzero multipliers at every step.
            assert!(m.applied.strongly_active > 0, "{label}: {m:?}");
            // The oracle can fail: a 1e-3 step off the solution breaks the conditions.
            let mut bad = agent.mpc().last_solution().clone();
            bad[0] += 1e-3;
            let kb = kkt(agent.mpc().last_qp(), &bad, APPLIED.active);
            assert!(
                !kkt_holds(&kb, &APPLIED),
                "{label}: perturbed point passes {kb:?}"
            );
            self.0.push(m);
        }
    }
}

#[test]
fn mpc_solutions_satisfy_kkt_on_recorded_steps() {
    let mut sc = Scenario::paper();
    sc.sim.mpc_steps = 20;
    let mut check = KktCheck(Vec::new());
    Simulation::new(&sc).unwrap().run_to_end(&mut check);
    let all = check.0;
    assert_eq!(all.len(), 21 * sc.servicers.len());
    let max = |f: fn(&Measured) -> f64| all.iter().map(f).fold(0.0, f64::max);
    eprintln!(
        "{} solves. applied: stationarity {:.2e}, complementarity {:.2e}, sign {:.2e}, \
         soft-bound excess {:.2e}, hard {:.2e}; exact: stationarity {:.2e}, complementarity \
         {:.2e}; |x−x*|∞ {:.2e}, |x_tight−x*|∞ {:.2e}, |x−x_tight|∞ {:.2e}, ΔJ/J applied \
         {:.2e}, tight {:.2e}; violated soft rows {}",
        all.len(),
        max(|m| m.applied.stationarity_rel),
        max(|m| m.applied.complementarity_rel),
        max(|m| m.applied.sign_error_rel),
        all.iter()
            .map(|m| m.applied.soft_bound_excess_rel)
            .fold(f64::NEG_INFINITY, f64::max),
        max(|m| m.applied.hard_infeasibility),
        max(|m| m.exact.stationarity_rel),
        max(|m| m.exact.complementarity_rel),
        max(|m| m.dx_applied),
        max(|m| m.dx_tight),
        max(|m| m.dx_applied_tight),
        max(|m| m.dj_applied_rel),
        max(|m| m.dj_tight_rel),
        all.iter().map(|m| m.applied.violated).sum::<usize>(),
    );
    // Some soft rows were violated (their multipliers fixed at ρ₁ + ρ₂ s by stationarity).
    assert!(all.iter().any(|m| m.applied.violated > 0));
}

//! The dual active-set backend against its oracles: the KKT conditions of the problem in
//! `rvdock::qp`, Clarabel on the same data, closed forms, and cold-vs-warm agreement.

use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use rvdock::qp::{
    ActiveSetSettings, ActiveSetSolver, ClarabelSolver, QpProblem, QpSolver, QpStatus, RowChains,
    SolverKind, StateRow, StateRows,
};

/// SplitMix64: a tiny deterministic generator, so that a failing proptest seed reproduces.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    fn unif(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [lo, hi).
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unif()
    }
    fn below(&mut self, k: usize) -> usize {
        (self.next_u64() % k as u64) as usize
    }
}

/// What a random problem may contain.
#[derive(Clone, Copy)]
struct Mix {
    /// Probability that a row is soft.
    soft: f64,
    /// Allow hard equality rows (at most n/3 of them).
    equalities: bool,
    /// Allow soft rows with `lb > ub`.
    crossed_soft: bool,
    /// Soft rows are centred up to this far from `a·x₀` (0: they hold at `x₀` like hard ones).
    soft_shift: f64,
    /// The unconstrained minimizer lies up to this far from the origin (or from `x₀`, with
    /// `pull_from_x0`), per coordinate.
    pull: f64,
    pull_from_x0: bool,
}

const FULL: Mix = Mix {
    soft: 0.33,
    equalities: true,
    crossed_soft: true,
    soft_shift: 1.5,
    pull: 4.0,
    pull_from_x0: false,
};

/// A random strictly convex QP whose hard rows hold at a random point `x₀`; soft rows are
/// placed anywhere (often violated at the optimum), and the cost pulls `x` away from `x₀` so
/// that many rows are active.
fn random_qp(seed: u64, n: usize, m: usize, mix: Mix) -> QpProblem {
    let mut g = Rng(seed);
    let mut qp = QpProblem::zeros(n, m);
    let b = DMatrix::from_fn(n, n, |_, _| g.range(-1.0, 1.0));
    qp.h = b.transpose() * &b / n as f64 + DMatrix::identity(n, n) * g.range(0.05, 1.0);
    qp.h_version = seed;
    let x0 = DVector::from_fn(n, |_, _| g.range(-1.0, 1.0));
    let mut xt = DVector::from_fn(n, |_, _| g.range(-mix.pull, mix.pull));
    if mix.pull_from_x0 {
        xt += &x0;
    }
    qp.f = -(&qp.h * &xt);
    qp.a = DMatrix::from_fn(m, n, |_, _| g.range(-1.0, 1.0));
    let r0 = &qp.a * &x0;
    let mut n_eq = 0;
    for i in 0..m {
        let soft = g.unif() < mix.soft;
        qp.soft[i] = soft;
        // Soft rows sit anywhere near r0; hard ones contain it.
        let c = if soft {
            r0[i] + g.range(-mix.soft_shift, mix.soft_shift)
        } else {
            r0[i]
        };
        let (lo, hi) = (c - g.range(0.0, 1.0), c + g.range(0.0, 1.0));
        match g.below(10) {
            0 | 1 => qp.ub[i] = hi,
            2 | 3 => qp.lb[i] = lo,
            4 if mix.equalities && (soft || n_eq < n / 3) => {
                n_eq += usize::from(!soft);
                qp.lb[i] = c;
                qp.ub[i] = c;
            }
            5 if soft && mix.crossed_soft => {
                qp.lb[i] = hi;
                qp.ub[i] = lo;
            }
            9 if g.unif() < 0.3 => {}
            _ => {
                qp.lb[i] = lo;
                qp.ub[i] = hi;
            }
        }
    }
    qp.soft_l1_weight = [0.0, 0.5, 5.0, 50.0][g.below(4)];
    qp.soft_l2_weight = [0.1, 1.0, 10.0][g.below(3)];
    qp
}

/// Scaled KKT residuals of `(x, λ)`: stationarity, primal feasibility, sign and
/// complementarity, and the soft rows' multiplier bound `|λ| ≤ ρ₁ + ρ₂s` (with equality when
/// `s > 0`). Returns the largest.
fn kkt_residual(qp: &QpProblem, x: &DVector<f64>, lam: &[f64]) -> f64 {
    let lam = DVector::from_column_slice(lam);
    let grad = &qp.h * x + &qp.f + qp.a.transpose() * &lam;
    let scale = 1.0 + qp.f.amax() + (&qp.h * x).amax() + (qp.a.transpose() * lam.abs()).amax();
    let mut worst = grad.amax() / scale;
    let ax = &qp.a * x;
    let (r1, r2) = (qp.soft_l1_weight, qp.soft_l2_weight);
    for i in 0..qp.m() {
        let (lb, ub, l) = (qp.lb[i], qp.ub[i], lam[i]);
        let rs = 1.0 + ax[i].abs();
        let ls = 1.0 + l.abs();
        if qp.soft[i] {
            let s = qp.row_violation(i, x);
            worst = worst.max((l.abs() - (r1 + r2 * s)).max(0.0) / ls);
            if lb <= ub && s > 1e-9 * rs {
                // Violated: the multiplier is on the violated side and at ρ₁ + ρ₂s.
                let side = if ax[i] > ub { 1.0 } else { -1.0 };
                worst = worst.max((side * l - (r1 + r2 * s)).abs() / ls);
            }
        } else {
            worst = worst.max((lb - ax[i]).max(ax[i] - ub).max(0.0) / rs);
        }
        // A multiplier pushes only on a side that binds (slack included for soft rows).
        let s = if qp.soft[i] {
            qp.row_violation(i, x)
        } else {
            0.0
        };
        if l > 0.0 {
            let gap = (ub + s - ax[i]).abs().min(f64::MAX);
            worst = worst.max(l * gap / (ls * rs));
        } else if l < 0.0 {
            let gap = (ax[i] - lb + s).abs().min(f64::MAX);
            worst = worst.max(-l * gap / (ls * rs));
        }
    }
    worst
}

fn solve_as(qp: &QpProblem) -> (ActiveSetSolver, DVector<f64>, QpStatus, u32) {
    solve_as_capped(qp, ActiveSetSettings::default().max_iter)
}

/// [`solve_as`] with a cap of `max_iter` iterations.
fn solve_as_capped(
    qp: &QpProblem,
    max_iter: u32,
) -> (ActiveSetSolver, DVector<f64>, QpStatus, u32) {
    let settings = ActiveSetSettings {
        max_iter,
        ..Default::default()
    };
    let mut s = ActiveSetSolver::with_settings(settings).unwrap();
    let mut x = DVector::zeros(qp.n());
    let out = s.solve(qp, &mut x);
    (s, x, out.status, out.iterations)
}

/// The reference: Clarabel at gap and feasibility tolerance 1e-12, or, where it stalls there
/// (a few random problems), the tightest of 1e-11 and its default 1e-10 that solves. The
/// default alone leaves `x` errors up to a few 1e-7 on some soft problems; see
/// `clarabel_default_tolerance_is_the_looser_oracle`.
fn solve_cl(qp: &QpProblem) -> (DVector<f64>, QpStatus) {
    let mut x = DVector::zeros(qp.n());
    let mut status = QpStatus::NumericalError;
    for tol in [1e-12, 1e-11, 1e-10] {
        status = ClarabelSolver::with_tolerance(tol).solve(qp, &mut x).status;
        if status == QpStatus::Solved {
            break;
        }
    }
    (x, status)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// Oracle 1: the KKT conditions hold to 1e-8 (scaled) at the returned `(x, λ)`.
    #[test]
    fn kkt_holds_on_random_feasible_problems(
        seed in any::<u64>(), n in 1usize..14, m in 0usize..40,
    ) {
        let qp = random_qp(seed, n, m, FULL);
        let (s, x, status, _) = solve_as(&qp);
        prop_assert_eq!(status, QpStatus::Solved);
        let r = kkt_residual(&qp, &x, s.multipliers());
        prop_assert!(r <= 1e-8, "KKT residual {r:e}");
    }

    /// Oracle 2: the same minimizer as Clarabel, `|x_as − x_cl|∞ ≤ 1e-7`. Where an interior
    /// point stops short of that on a nearly degenerate row (a multiplier ~1e-7), the gap must
    /// be Clarabel's own: the objective is λ_min(H)-strongly convex, so
    /// `‖x_cl − x*‖₂ ≤ √(2 (J(x_cl) − J(x*)) / λ_min)`, and `J(x_as)` must not exceed `J(x_cl)`.
    /// (A rare fallback: two seeds in several thousand cases needed it.)
    #[test]
    fn agrees_with_clarabel_on_random_problems(
        seed in any::<u64>(), n in 1usize..12, m in 0usize..30,
    ) {
        let qp = random_qp(seed, n, m, FULL);
        let (s, x, status, _) = solve_as(&qp);
        prop_assert_eq!(status, QpStatus::Solved);
        let (xc, sc) = solve_cl(&qp);
        if sc != QpStatus::Solved {
            // The reference gave up (rare); the KKT oracle still applies.
            let r = kkt_residual(&qp, &x, s.multipliers());
            prop_assert!(r <= 1e-8, "Clarabel {sc:?}, KKT residual {r:e}");
            return Ok(());
        }
        let d = (&x - &xc).amax();
        if d > 1e-7 {
            let (j, jc) = (qp.objective(&x), qp.objective(&xc));
            prop_assert!(j <= jc + 1e-12 * (1.0 + jc.abs()), "J_as {j} > J_cl {jc}");
            let lmin = nalgebra::SymmetricEigen::new(qp.h.clone()).eigenvalues.min();
            let bound = (2.0 * (jc - j).max(0.0) / lmin).sqrt() * 1.01;
            prop_assert!(
                (&x - &xc).norm() <= bound,
                "|x_as − x_cl|∞ = {d:e} and Clarabel's objective gap {:e} does not explain it",
                jc - j
            );
        }
    }

    /// Oracle 5: three hard rows a₁ᵀx ≤ u₁, a₂ᵀx ≤ u₂, (a₁ + a₂)ᵀx ≥ u₁ + u₂ + δ admit no
    /// point (Farkas, with multipliers 1, 1, 1); hidden among random rows they must be found,
    /// and Clarabel must agree.
    #[test]
    fn farkas_infeasible_rows_are_detected(
        seed in any::<u64>(), n in 2usize..10, m in 0usize..20, delta in 0.01f64..1.0,
    ) {
        let base = random_qp(seed, n, m, FULL);
        let mut g = Rng(seed ^ 0x5151);
        let mut qp = QpProblem::zeros(n, m + 3);
        qp.h = base.h.clone();
        qp.f = base.f.clone();
        qp.soft_l1_weight = base.soft_l1_weight;
        qp.soft_l2_weight = base.soft_l2_weight;
        // The contradiction goes to random positions among the rows.
        let slots: Vec<usize> = {
            let mut v: Vec<usize> = (0..m + 3).collect();
            for k in (1..v.len()).rev() {
                v.swap(k, g.below(k + 1));
            }
            v
        };
        for (k, &i) in slots[..m].iter().enumerate() {
            qp.a.row_mut(i).copy_from(&base.a.row(k));
            qp.lb[i] = base.lb[k];
            qp.ub[i] = base.ub[k];
            qp.soft[i] = base.soft[k];
        }
        let a1 = DVector::from_fn(n, |_, _| g.range(-1.0, 1.0));
        let a2 = DVector::from_fn(n, |_, _| g.range(-1.0, 1.0));
        let (u1, u2) = (g.range(-1.0, 1.0), g.range(-1.0, 1.0));
        let (i1, i2, i3) = (slots[m], slots[m + 1], slots[m + 2]);
        qp.a.row_mut(i1).copy_from(&a1.transpose());
        qp.ub[i1] = u1;
        qp.a.row_mut(i2).copy_from(&a2.transpose());
        qp.ub[i2] = u2;
        qp.a.row_mut(i3).copy_from(&(&a1 + &a2).transpose());
        qp.lb[i3] = u1 + u2 + delta;
        let (_, x, status, iters) = solve_as(&qp);
        let mut xc = DVector::zeros(n);
        if status != QpStatus::Infeasible {
            let o = ClarabelSolver::default().solve(&qp, &mut xc);
            println!("as {status:?} {iters} x {x} cl {:?}", o.status);
            println!("lb {} ub {} soft {:?} rows {i1} {i2} {i3}", qp.lb, qp.ub, qp.soft);
            let ax = &qp.a * &x;
            println!("ax {}", ax);
        }
        prop_assert_eq!(status, QpStatus::Infeasible);
        prop_assert_eq!(ClarabelSolver::default().solve(&qp, &mut xc).status, QpStatus::Infeasible);
    }

    /// Oracle 4: a warm start from a neighbour's working set lands on the cold answer.
    #[test]
    fn warm_start_matches_cold_start(seed in any::<u64>(), n in 2usize..10, m in 1usize..25) {
        let qp = random_qp(seed, n, m, FULL);
        let mut warm = ActiveSetSolver::default();
        let mut x = DVector::zeros(n);
        prop_assert_eq!(warm.solve(&qp, &mut x).status, QpStatus::Solved);
        let next = perturbed(&qp, seed ^ 0xABCD, 0.05);
        let sw = warm.solve(&next, &mut x).status;
        let (_, xc, sc, _) = solve_as(&next);
        // The perturbation may, rarely, make tight hard rows contradictory.
        prop_assert_eq!(sw, sc);
        if sc == QpStatus::Solved {
            prop_assert!((&x - &xc).amax() <= 1e-9 * (1.0 + xc.amax()));
        }
    }
}

/// `qp` with `f`, `A` and the finite bounds moved by up to `eps` (relative), `H` kept.
fn perturbed(qp: &QpProblem, seed: u64, eps: f64) -> QpProblem {
    let mut g = Rng(seed);
    let mut p = qp.clone();
    p.f.iter_mut()
        .for_each(|v| *v += eps * (1.0 + v.abs()) * g.range(-1.0, 1.0));
    p.a.iter_mut()
        .for_each(|v| *v += 0.2 * eps * g.range(-1.0, 1.0));
    for i in 0..p.m() {
        let d = eps * g.range(-1.0, 1.0);
        if p.lb[i].is_finite() {
            p.lb[i] += d;
        }
        if p.ub[i].is_finite() {
            p.ub[i] += d;
        }
    }
    p
}

/// Regression (a proptest case): with ρ₁ = 50, ρ₂ = 0.1 Clarabel at its default tolerance
/// stops 2.7e-7 away from the minimizer; at 1e-13 it agrees with the active set to 3e-11, and
/// the active-set objective is the lower one.
#[test]
fn clarabel_default_tolerance_is_the_looser_oracle() {
    let qp = random_qp(14772452849995626399, 6, 3, FULL);
    let (s, x, status, _) = solve_as(&qp);
    assert_eq!(status, QpStatus::Solved);
    assert!(kkt_residual(&qp, &x, s.multipliers()) < 1e-14);
    let mut loose = DVector::zeros(6);
    ClarabelSolver::default().solve(&qp, &mut loose);
    let mut tight = DVector::zeros(6);
    let out = ClarabelSolver::with_tolerance(1e-13).solve(&qp, &mut tight);
    assert_eq!(out.status, QpStatus::Solved);
    assert!((&x - &tight).amax() < 1e-9);
    assert!((&x - &loose).amax() > 1e-7);
    assert!(qp.objective(&x) <= qp.objective(&loose));
}

/// Regression (a proptest case): a row with multiplier 4e-7 is nearly degenerate, and
/// Clarabel's `x` converges to ours only as its tolerance shrinks (4e-7 away at 1e-13), with
/// its objective above ours at every tolerance.
#[test]
fn nearly_degenerate_row_clarabel_converges_to_active_set() {
    let qp = random_qp(12951082124184124936, 11, 3, FULL);
    let (s, x, status, _) = solve_as(&qp);
    assert_eq!(status, QpStatus::Solved);
    assert!(kkt_residual(&qp, &x, s.multipliers()) < 1e-14);
    let mut last = f64::INFINITY;
    for tol in [1e-9, 1e-11, 1e-13] {
        let mut y = DVector::zeros(11);
        assert_eq!(
            ClarabelSolver::with_tolerance(tol)
                .solve(&qp, &mut y)
                .status,
            QpStatus::Solved
        );
        let d = (&x - &y).amax();
        assert!(d < last, "tol {tol:e}: {d:e}");
        assert!(qp.objective(&x) <= qp.objective(&y));
        last = d;
    }
}

/// Oracle 3: min ½|x − c|² over a box is the clamp of `c`.
#[test]
fn box_projection_closed_form() {
    let c = [-2.0, 0.5, -0.3, 3.0, 0.99];
    let mut qp = QpProblem::zeros(5, 5);
    qp.f = -DVector::from_column_slice(&c);
    qp.a = DMatrix::identity(5, 5);
    qp.lb.fill(-1.0);
    qp.ub.fill(1.0);
    let (s, x, status, _) = solve_as(&qp);
    assert_eq!(status, QpStatus::Solved);
    for (k, &ck) in c.iter().enumerate() {
        assert!((x[k] - ck.clamp(-1.0, 1.0)).abs() < 1e-12, "{x}");
    }
    assert_eq!(s.active_set_size(), 2);
}

/// Oracle 3: min ½x², x ≥ 2 soft with ρ₁ = ρ₂ = 1: x = ρ₁ + ρ₂(2 − x) gives x = 1.5, λ = −1.5.
#[test]
fn soft_row_closed_form() {
    let mut qp = QpProblem::zeros(1, 1);
    qp.a[(0, 0)] = 1.0;
    qp.lb[0] = 2.0;
    qp.soft[0] = true;
    qp.soft_l1_weight = 1.0;
    qp.soft_l2_weight = 1.0;
    let (s, x, status, _) = solve_as(&qp);
    assert_eq!(status, QpStatus::Solved);
    assert!((x[0] - 1.5).abs() < 1e-14, "{}", x[0]);
    assert!((s.multipliers()[0] + 1.5).abs() < 1e-14);
}

/// Oracle 3: with ρ₁ above the hard multiplier (2 here) the L1 penalty is exact: x = 2.
#[test]
fn exact_penalty_closed_form() {
    let mut qp = QpProblem::zeros(1, 1);
    qp.a[(0, 0)] = 1.0;
    qp.lb[0] = 2.0;
    qp.soft[0] = true;
    qp.soft_l1_weight = 3.0;
    qp.soft_l2_weight = 1.0;
    let (_, x, status, _) = solve_as(&qp);
    assert_eq!(status, QpStatus::Solved);
    assert!((x[0] - 2.0).abs() < 1e-14);
}

/// Oracle 3: min ½|x|² s.t. Σx = 1 gives x = 1/n; a soft crossed row lb > ub behaves like a
/// soft equality at the midpoint with weight ρ₁ + ρ₂(lb − ub)/2.
#[test]
fn equality_and_crossed_soft_closed_form() {
    let n = 4;
    let mut qp = QpProblem::zeros(n, 1);
    qp.a.fill(1.0);
    qp.lb[0] = 1.0;
    qp.ub[0] = 1.0;
    let (_, x, status, _) = solve_as(&qp);
    assert_eq!(status, QpStatus::Solved);
    assert!(x.iter().all(|v| (v - 0.25).abs() < 1e-14), "{x}");

    // min ½(x − 5)², soft 3 ≤ x ≤ 1 (crossed): s = max(3 − x, x − 1); for x > 2 the cost is
    // ½(x−5)² + ρ₁(x−1) + ½ρ₂(x−1)², minimized at x = (5 + ρ₂ − ρ₁)/(1 + ρ₂) = 2.5.
    let mut qp = QpProblem::zeros(1, 1);
    qp.f[0] = -5.0;
    qp.a[(0, 0)] = 1.0;
    qp.lb[0] = 3.0;
    qp.ub[0] = 1.0;
    qp.soft[0] = true;
    qp.soft_l1_weight = 1.0;
    qp.soft_l2_weight = 1.0;
    let (_, x, status, _) = solve_as(&qp);
    assert_eq!(status, QpStatus::Solved);
    assert!((x[0] - 2.5).abs() < 1e-14, "{}", x[0]);
    let (xc, _) = solve_cl(&qp);
    assert!((x[0] - xc[0]).abs() < 1e-7);
}

/// Oracle 4: along a sequence of slightly perturbed problems, warm starts give the cold
/// answers in fewer iterations.
#[test]
fn warm_start_sequence_is_cheaper_and_identical() {
    let mut base = random_qp(7, 20, 70, FULL);
    let mut warm = ActiveSetSolver::default();
    let mut xw = DVector::zeros(20);
    let (mut it_warm, mut it_cold) = (0, 0);
    for k in 0..30 {
        base = perturbed(&base, 100 + k, 0.01);
        let out = warm.solve(&base, &mut xw);
        assert_eq!(out.status, QpStatus::Solved);
        let (_, xc, sc, ic) = solve_as(&base);
        assert_eq!(sc, QpStatus::Solved);
        assert!((&xw - &xc).amax() < 1e-9, "step {k}");
        if k > 0 {
            it_warm += out.iterations;
            it_cold += ic;
        }
    }
    assert!(
        2 * it_warm < it_cold,
        "warm {it_warm} vs cold {it_cold} iterations"
    );
}

/// Oracle 4 on the reuse path: when only some rows of `A` change (and `f`, bounds, ρ₁ and ρ₂
/// move), the factor rows of the unchanged ones are kept; the answers still equal cold ones.
#[test]
fn warm_start_with_partly_unchanged_rows_matches_cold() {
    let mut qp = random_qp(21, 15, 60, FULL);
    let mut warm = ActiveSetSolver::default();
    let mut x = DVector::zeros(15);
    let mut g = Rng(77);
    for k in 0..40 {
        let next = perturbed(&qp, 300 + k, 0.02);
        // Only the last third of the rows takes the new A; f and the bounds all move.
        qp.f.copy_from(&next.f);
        qp.lb.copy_from(&next.lb);
        qp.ub.copy_from(&next.ub);
        for i in 40..60 {
            for j in 0..15 {
                qp.a[(i, j)] = next.a[(i, j)];
            }
        }
        match k % 10 {
            3 => qp.soft_l2_weight *= 2.0,
            6 => qp.soft_l1_weight += g.range(0.0, 1.0),
            9 => {
                qp.h += DMatrix::identity(15, 15) * 0.01;
                qp.h_version += 1;
            }
            _ => {}
        }
        let out = warm.solve(&qp, &mut x);
        let (_, xc, sc, _) = solve_as(&qp);
        assert_eq!(out.status, sc, "step {k}");
        if sc == QpStatus::Solved {
            assert!((&x - &xc).amax() < 1e-9, "step {k}");
        }
    }
}

/// Oracle 5: contradictory hard rows are infeasible, both as a crossed hard row and through
/// linear dependence (x₀ + x₁ ≥ 1, x₀ ≤ 0, x₁ ≤ 0).
#[test]
fn infeasible_hard_rows_are_reported() {
    let mut qp = QpProblem::zeros(1, 1);
    qp.a[(0, 0)] = 1.0;
    qp.lb[0] = 1.0;
    qp.ub[0] = -1.0;
    assert_eq!(solve_as(&qp).2, QpStatus::Infeasible);

    let mut qp = QpProblem::zeros(2, 3);
    qp.a = DMatrix::from_row_slice(3, 2, &[1.0, 1.0, 1.0, 0.0, 0.0, 1.0]);
    qp.lb[0] = 1.0;
    qp.ub[1] = 0.0;
    qp.ub[2] = 0.0;
    assert_eq!(solve_as(&qp).2, QpStatus::Infeasible);
    // The same rows made soft are always feasible.
    qp.soft = vec![true; 3];
    let (s, x, status, _) = solve_as(&qp);
    assert_eq!(status, QpStatus::Solved);
    assert!(kkt_residual(&qp, &x, s.multipliers()) < 1e-12);
    // And a solver that met an infeasible problem solves the next feasible one.
    let mut solver = ActiveSetSolver::default();
    let mut x = DVector::zeros(2);
    qp.soft = vec![false; 3];
    assert_eq!(solver.solve(&qp, &mut x).status, QpStatus::Infeasible);
    qp.lb[0] = -1.0;
    assert_eq!(solver.solve(&qp, &mut x).status, QpStatus::Solved);
}

/// Oracle 5: non-finite data are a numerical error, never a panic, and the solver recovers.
#[test]
fn non_finite_data_is_a_numerical_error() {
    let good = random_qp(3, 5, 12, FULL);
    let mut solver = ActiveSetSolver::default();
    let mut x = DVector::zeros(5);
    let cases: [fn(&mut QpProblem); 8] = [
        |q| q.f[0] = f64::NAN,
        |q| q.a[(3, 2)] = f64::NAN,
        |q| q.a[(0, 0)] = f64::INFINITY,
        |q| {
            q.h[(1, 1)] = f64::NAN;
            q.h_version += 1000;
        },
        |q| q.lb[2] = f64::NAN,
        |q| q.ub[2] = f64::NEG_INFINITY,
        |q| q.soft_l1_weight = f64::INFINITY,
        |q| {
            q.soft[0] = true;
            q.soft_l2_weight = 0.0;
        },
    ];
    for (k, spoil) in cases.iter().enumerate() {
        let mut qp = good.clone();
        spoil(&mut qp);
        assert_eq!(
            solver.solve(&qp, &mut x).status,
            QpStatus::NumericalError,
            "case {k}"
        );
        assert_eq!(solver.solve(&good, &mut x).status, QpStatus::Solved);
    }
    // An indefinite H, and mismatched sizes.
    let mut qp = good.clone();
    qp.h[(0, 0)] = -1.0;
    qp.h_version += 1;
    assert_eq!(solver.solve(&qp, &mut x).status, QpStatus::NumericalError);
    let mut short = DVector::zeros(4);
    assert_eq!(
        solver.solve(&good, &mut short).status,
        QpStatus::NumericalError
    );
}

/// Oracle 5: an iteration cap below what the problem needs is reported as such.
#[test]
fn max_iter_is_reported() {
    let qp = random_qp(11, 8, 30, FULL);
    let (_, _, status, iters) = solve_as(&qp);
    assert_eq!(status, QpStatus::Solved);
    assert!(iters > 2);
    let mut capped = ActiveSetSolver::with_settings(ActiveSetSettings {
        max_iter: 1,
        ..Default::default()
    })
    .unwrap();
    let mut x = DVector::zeros(8);
    let out = capped.solve(&qp, &mut x);
    assert_eq!(out.status, QpStatus::MaxIterations);
    assert_eq!(out.iterations, 1);
    assert!(ActiveSetSolver::with_settings(ActiveSetSettings {
        primal_tol: -1.0,
        ..Default::default()
    })
    .is_err());
}

/// A problem of the MPC's size: n = 66, m = 250, a third of the rows soft, most of those
/// violated (a stress case: ~90 active rows).
fn mpc_sized(seed: u64) -> QpProblem {
    random_qp(
        seed,
        66,
        250,
        Mix {
            soft: 0.33,
            equalities: false,
            crossed_soft: false,
            soft_shift: 1.5,
            pull: 4.0,
            pull_from_x0: false,
        },
    )
}

/// The same size with soft rows that hold at `x₀` and a milder pull: ~20 active rows, as in
/// an MPC away from saturation.
fn mpc_sized_moderate(seed: u64) -> QpProblem {
    random_qp(
        seed,
        66,
        250,
        Mix {
            soft: 0.33,
            equalities: false,
            crossed_soft: false,
            soft_shift: 0.2,
            pull: 0.06,
            pull_from_x0: true,
        },
    )
}

/// Oracles 1, 2 and 4 at the MPC's size.
#[test]
fn realistic_size_matches_clarabel_and_kkt() {
    let mut warm = ActiveSetSolver::default();
    let mut xw = DVector::zeros(66);
    let mut qp = mpc_sized(2024);
    for k in 0..4 {
        if k > 0 {
            qp = perturbed(&qp, k, 0.01);
        }
        let (cold, x, status, iters) = solve_as(&qp);
        assert_eq!(status, QpStatus::Solved);
        let r = kkt_residual(&qp, &x, cold.multipliers());
        assert!(r <= 1e-8, "KKT residual {r:e}");
        let (xc, sc) = solve_cl(&qp);
        assert_eq!(sc, QpStatus::Solved);
        let d = (&x - &xc).amax();
        assert!(d <= 1e-7, "|x_as − x_cl|∞ = {d:e}");
        let out = warm.solve(&qp, &mut xw);
        assert_eq!(out.status, QpStatus::Solved);
        assert!((&xw - &x).amax() <= 1e-9);
        println!(
            "step {k}: active {} cold {iters} warm {} iterations, |Δx|∞ vs clarabel {d:.1e}",
            cold.active_set_size(),
            out.iterations
        );
        if k > 0 {
            assert!(out.iterations < iters);
        }
    }
}

#[test]
fn solver_kind_builds_the_active_set_backend() {
    let kind: SolverKind = serde_json::from_str("\"active_set\"").unwrap();
    assert_eq!(kind, SolverKind::ActiveSet);
    assert_eq!(kind.build_default().name(), "active_set");
    assert_eq!(SolverKind::Clarabel.build_default().name(), "clarabel");
}

/// A condensed MPC of the project's shape: a 3-axis double integrator (dt = 2 s) over
/// N = 22 steps, so n = 66 thrusts; rows: the thrust box (66, hard), the velocity box (66,
/// hard) and a 4-face approach cone about an axis that turns with the target (88, soft), so
/// m = 220 with 40 % soft. Run in closed loop from 300 m out, which cruises at the velocity
/// limit for about 300 steps before station keeping; returns every step's QP.
fn mpc_sequence(steps: usize) -> Vec<QpProblem> {
    const N: usize = 22;
    let (dt, umax, vmax, tan_cone, c_cone) = (2.0, 0.02, 0.5, 0.36, 1.0);
    let (n, m) = (3 * N, 3 * N + 3 * N + 4 * N);
    // p_k = p0 + k dt v0 + Σ_{j<k} (k − j − ½) dt² u_j,  v_k = v0 + Σ_{j<k} dt u_j.
    let gp = |k: usize, j: usize| if j < k { (k - j) as f64 - 0.5 } else { 0.0 } * dt * dt;
    let gv = |k: usize, j: usize| if j < k { dt } else { 0.0 };
    // H = Σ_k (q_p Γpₖᵀ Γpₖ + q_v Γvₖᵀ Γvₖ) + r I, per axis (the axes decouple in the cost).
    let (qp_w, qv_w, r_w) = (1e-3, 1e-1, 10.0);
    let mut h1 = DMatrix::<f64>::zeros(N, N);
    for k in 1..=N {
        let wp = if k == N { 100.0 * qp_w } else { qp_w };
        for a in 0..N {
            for b in 0..N {
                h1[(a, b)] += wp * gp(k, a) * gp(k, b) + qv_w * gv(k, a) * gv(k, b);
            }
        }
    }
    let mut h = DMatrix::<f64>::identity(n, n) * r_w;
    for a in 0..N {
        for b in 0..N {
            for ax in 0..3 {
                h[(3 * a + ax, 3 * b + ax)] += h1[(a, b)];
            }
        }
    }
    let reference = [2.0, 0.0, 0.0];
    let (mut p, mut v) = ([300.0, 40.0, -30.0], [0.0, -0.2, 0.1]);
    let mut solver = ActiveSetSolver::default();
    let mut u = DVector::zeros(n);
    let mut out = Vec::with_capacity(steps);
    for step in 0..steps {
        let mut qp = QpProblem::zeros(n, m);
        qp.h = h.clone();
        qp.h_version = 1;
        qp.soft_l1_weight = 1e3;
        qp.soft_l2_weight = 10.0;
        // f = Σ_k q (Γₖᵀ (free response − reference)).
        for k in 1..=N {
            let wp = if k == N { 100.0 * qp_w } else { qp_w };
            for ax in 0..3 {
                let pf = p[ax] + k as f64 * dt * v[ax] - reference[ax];
                let vf = v[ax];
                for j in 0..k {
                    qp.f[3 * j + ax] += wp * gp(k, j) * pf + qv_w * gv(k, j) * vf;
                }
            }
        }
        // The cone axis turns about z at 0.5 mrad/s; its faces are ±e₂ − tan θ e₁ and
        // ±e₃ − tan θ e₁ in the axis frame.
        let ang = 1e-3 * step as f64;
        let (ca, sa) = (ang.cos(), ang.sin());
        let e1 = [ca, sa, 0.0];
        let e2 = [-sa, ca, 0.0];
        let e3 = [0.0, 0.0, 1.0];
        let mut row = 0;
        for k in 0..N {
            for ax in 0..3 {
                qp.a[(row, 3 * k + ax)] = 1.0;
                qp.lb[row] = -umax;
                qp.ub[row] = umax;
                row += 1;
            }
        }
        for k in 1..=N {
            for (ax, vax) in v.iter().enumerate() {
                for j in 0..k {
                    qp.a[(row, 3 * j + ax)] = gv(k, j);
                }
                qp.lb[row] = -vmax - vax;
                qp.ub[row] = vmax - vax;
                row += 1;
            }
        }
        for k in 1..=N {
            for (side, e) in [(1.0, e2), (-1.0, e2), (1.0, e3), (-1.0, e3)] {
                let normal: Vec<f64> = (0..3).map(|ax| side * e[ax] - tan_cone * e1[ax]).collect();
                let mut free = 0.0;
                for ax in 0..3 {
                    free += normal[ax] * (p[ax] + k as f64 * dt * v[ax]);
                    for j in 0..k {
                        qp.a[(row, 3 * j + ax)] = normal[ax] * gp(k, j);
                    }
                }
                qp.ub[row] = c_cone - free;
                qp.soft[row] = true;
                row += 1;
            }
        }
        let status = solver.solve(&qp, &mut u).status;
        assert_eq!(status, QpStatus::Solved, "closed-loop step {step}");
        for ax in 0..3 {
            p[ax] += dt * v[ax] + 0.5 * dt * dt * u[ax];
            v[ax] += dt * u[ax];
        }
        out.push(qp);
    }
    out
}

/// Oracles 1 and 2 along the closed-loop MPC sequence, and warm iterations below cold ones.
#[test]
fn closed_loop_mpc_sequence_matches_clarabel() {
    let seq = mpc_sequence(40);
    let mut warm = ActiveSetSolver::default();
    let mut x = DVector::zeros(66);
    for (k, qp) in seq.iter().enumerate() {
        let out = warm.solve(qp, &mut x);
        assert_eq!(out.status, QpStatus::Solved);
        let (cold, xc, _, cold_iters) = solve_as(qp);
        assert!((&x - &xc).amax() <= 1e-9 * (1.0 + xc.amax()), "step {k}");
        let r = kkt_residual(qp, &xc, cold.multipliers());
        assert!(r <= 1e-8, "step {k}: KKT residual {r:e}");
        if k % 4 == 0 {
            let (xl, sl) = solve_cl(qp);
            assert_eq!(sl, QpStatus::Solved);
            let (j, jl) = (qp.objective(&x), qp.objective(&xl));
            assert!(
                j <= jl + 1e-10 * (1.0 + jl.abs()),
                "step {k}: J {j} vs {jl}"
            );
            let d = (&x - &xl).amax();
            println!("step {k}: |x_as − x_cl|∞ = {d:.1e}");
            assert!(d <= 1e-7, "step {k}: |x_as − x_cl|∞ = {d:e}");
        }
        if k > 0 {
            assert!(out.iterations <= cold_iters, "step {k}");
        }
    }
}

/// The same closed-loop sequence with its rows chained over the horizon (each axis's input
/// and velocity rows, each cone face's rows): the warm start that moves the working set
/// along the chains (after a solve that changed it) gives the cold solution at every step,
/// like the row-for-row one.
#[test]
fn chained_warm_start_matches_cold() {
    const N: usize = 22;
    let seq = mpc_sequence(40);
    let m = seq[0].m();
    let mut chains = RowChains::new(m);
    for ax in 0..3 {
        chains.link(&(0..N).map(|k| 3 * k + ax).collect::<Vec<_>>());
        chains.link(&(0..N).map(|k| 3 * N + 3 * k + ax).collect::<Vec<_>>());
    }
    for face in 0..4 {
        chains.link(&(0..N).map(|k| 6 * N + 4 * k + face).collect::<Vec<_>>());
    }
    let chains = std::sync::Arc::new(chains);
    let (mut chained, mut plain) = (ActiveSetSolver::default(), ActiveSetSolver::default());
    let (mut xc, mut xp) = (DVector::zeros(66), DVector::zeros(66));
    let (mut it_chained, mut it_plain) = (0, 0);
    for (k, qp) in seq.iter().enumerate() {
        let mut with = qp.clone();
        with.row_chains = Some(chains.clone());
        let a = chained.solve(&with, &mut xc);
        let b = plain.solve(qp, &mut xp);
        assert_eq!((a.status, b.status), (QpStatus::Solved, QpStatus::Solved));
        let (_, x_cold, _, _) = solve_as(qp);
        assert!(
            (&xc - &x_cold).amax() <= 1e-9 * (1.0 + x_cold.amax()),
            "step {k}"
        );
        assert!(
            (&xp - &x_cold).amax() <= 1e-9 * (1.0 + x_cold.amax()),
            "step {k}"
        );
        it_chained += a.iterations;
        it_plain += b.iterations;
    }
    println!("iterations over 40 steps: {it_chained} chained, {it_plain} row for row");
}

/// Timing at the MPC's size, warm-started along the closed-loop MPC of [`mpc_sequence`]. Run
/// with `cargo test --release --test qp_active_set -- --ignored --nocapture timing`.
#[test]
#[ignore = "timing report, run in release"]
fn timing_mpc_sequence() {
    report_timing("closed-loop MPC n=66 m=220", &mpc_sequence(400));
}

/// Timing on random `n = 66, m = 250` sequences where every entry of `A`, `f` and the bounds
/// moves by up to 0.2 % between solves: a moderate (~20 active) and a stress (~90) case.
#[test]
#[ignore = "timing report, run in release"]
fn timing_random_sequences() {
    for (label, base) in [
        ("random n=66 m=250, moderate", mpc_sized_moderate(98)),
        ("random n=66 m=250, stress", mpc_sized(99)),
    ] {
        let seq: Vec<QpProblem> = (0..400)
            .map(|k| perturbed(&base, 5000 + k as u64, 0.002))
            .collect();
        report_timing(label, &seq);
    }
}

/// Per-solve time with the data hot in cache, as in the MPC loop, which writes `A`, `f` and
/// the bounds into one `QpProblem` right before solving. Reports the median and the mean
/// (the machine may be shared: the median is robust to preemption).
fn report_timing(label: &str, seq: &[QpProblem]) {
    use std::time::Instant;
    let reps = 10;
    let mut work = seq[0].clone();
    let mut x = DVector::zeros(work.n());
    let load = |work: &mut QpProblem, p: &QpProblem| {
        work.a.copy_from(&p.a);
        work.f.copy_from(&p.f);
        work.lb.copy_from(&p.lb);
        work.ub.copy_from(&p.ub);
        work.soft.copy_from_slice(&p.soft);
    };
    let stats = |t: &mut Vec<f64>| {
        t.sort_by(f64::total_cmp);
        (t[t.len() / 2], t.iter().sum::<f64>() / t.len() as f64)
    };
    for warm_start in [true, false] {
        let mut solver = ActiveSetSolver::default();
        solver.solve(&work, &mut x);
        let (mut iters, mut active) = (0u64, 0usize);
        let mut times = Vec::with_capacity(reps * seq.len());
        for _ in 0..if warm_start { reps } else { 1 } {
            for p in seq {
                load(&mut work, p);
                if !warm_start {
                    solver.reset_warm_start();
                }
                let t0 = Instant::now();
                let out = solver.solve(&work, &mut x);
                times.push(t0.elapsed().as_secs_f64() * 1e6);
                assert_eq!(out.status, QpStatus::Solved);
                iters += u64::from(out.iterations);
                active += solver.active_set_size();
            }
        }
        let solves = times.len() as f64;
        let (median, mean) = stats(&mut times);
        println!(
            "{label}, {}: median {median:.2} µs, mean {mean:.2} µs per solve; {:.2} iterations, {:.1} active",
            if warm_start { "warm" } else { "cold" },
            iters as f64 / solves,
            active as f64 / solves,
        );
    }
}

/// The iteration cap of [`kkt_and_warm_start_on_larger_problems`].
const LARGER_CAP: u32 = 4000;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Oracles 1 and 4 on larger problems (n up to 40, m up to 150, tens of active rows),
    /// with a cap of 4000 iterations: a cold start with some 60 active rows can take more
    /// than the default 500 (seed 18326847969234113713 with n = 27, m = 143: 520 iterations
    /// to 58 active rows). A cycle would still reach the cap.
    #[test]
    fn kkt_and_warm_start_on_larger_problems(
        seed in any::<u64>(), n in 10usize..40, m in 20usize..150,
    ) {
        let qp = random_qp(seed, n, m, FULL);
        let (mut warm, x, status, iters) = solve_as_capped(&qp, LARGER_CAP);
        prop_assert_eq!(status, QpStatus::Solved, "after {} iterations", iters);
        let r = kkt_residual(&qp, &x, warm.multipliers());
        prop_assert!(r <= 1e-8, "KKT residual {r:e}");
        let next = perturbed(&qp, seed ^ 0xABCD, 0.05);
        let mut xw = DVector::zeros(n);
        let sw = warm.solve(&next, &mut xw).status;
        let (_, xc, sc, _) = solve_as_capped(&next, LARGER_CAP);
        prop_assert_eq!(sw, sc);
        if sc == QpStatus::Solved {
            let d = (&xw - &xc).amax();
            prop_assert!(d <= 1e-8 * (1.0 + xc.amax()), "warm vs cold {d:e}");
        }
    }
}
proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Oracle 1 with `H = Q diag(10^…) Qᵀ` of condition number 1e2 … 1e6 (at 1e8 the residual
    /// reaches ~1e-8, as `ε cond(H)` predicts). Where the backend does not solve, Clarabel
    /// must report the same status.
    #[test]
    fn kkt_holds_with_ill_conditioned_hessians(seed in any::<u64>(), n in 2usize..30, m in 1usize..90, dec in 2.0f64..6.0) {
        let mut qp = random_qp(seed, n, m, FULL);
        let mut g = Rng(seed ^ 99);
        let b = DMatrix::from_fn(n, n, |_, _| g.range(-1.0, 1.0));
        let qr = b.qr();
        let q = qr.q();
        let d = DVector::from_fn(n, |i, _| 10f64.powf(-dec / 2.0 + dec * i as f64 / (n.max(2) - 1) as f64));
        qp.h = &q * DMatrix::from_diagonal(&d) * q.transpose();
        let (s, x, status, iters) = solve_as(&qp);
        if status != QpStatus::Solved {
            let (_, sc) = solve_cl(&qp);
            prop_assert_eq!(status, sc, "iters {}", iters);
            return Ok(());
        }
        let r = kkt_residual(&qp, &x, s.multipliers());
        prop_assert!(r <= 1e-8, "KKT residual {r:e} cond 1e{dec}");
    }
}
proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Never a panic: entries of every field replaced by NaN, ±∞, 0, huge or tiny values,
    /// zero rows, an indefinite `H`, extreme weights; repeated solves on one solver (warm).
    #[test]
    fn never_panics_on_hostile_data(seed in any::<u64>(), n in 1usize..8, m in 0usize..16) {
        let specials = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, 1e300, -1e300, 1e-300];
        let mut g = Rng(seed);
        let mut solver = ActiveSetSolver::default();
        let mut x = DVector::zeros(n);
        let mut qp = random_qp(seed, n, m, FULL);
        for round in 0..6 {
            let spoil = |v: &mut f64, g: &mut Rng| {
                if g.unif() < 0.08 {
                    *v = specials[g.below(specials.len())];
                }
            };
            match round % 3 {
                0 => qp.a.iter_mut().for_each(|v| spoil(v, &mut g)),
                1 => {
                    qp.f.iter_mut().for_each(|v| spoil(v, &mut g));
                    qp.lb.iter_mut().for_each(|v| spoil(v, &mut g));
                    qp.ub.iter_mut().for_each(|v| spoil(v, &mut g));
                }
                _ => {
                    qp.h.iter_mut().for_each(|v| spoil(v, &mut g));
                    qp.h_version += 1;
                    spoil(&mut qp.soft_l1_weight, &mut g);
                    spoil(&mut qp.soft_l2_weight, &mut g);
                }
            }
            if m > 0 && g.unif() < 0.3 {
                let i = g.below(m);
                qp.a.row_mut(i).fill(0.0);
            }
            let out = solver.solve(&qp, &mut x);
            if out.status == QpStatus::Solved {
                prop_assert!(x.iter().all(|v| v.is_finite()));
            }
            // A fresh, clean problem still solves afterwards.
            if round == 5 {
                let clean = random_qp(seed, n, m, FULL);
                prop_assert_eq!(solver.solve(&clean, &mut x).status, QpStatus::Solved);
            }
        }
    }
}

/// A random problem given by its state rows (`StateRows`, over `N` blocks of six), with an `H`
/// that couples no translational variable (`6j + 0…2`) with a rotational one (`6j + 3…5`)
/// unless `coupled`, hard rows that hold at a random point and soft rows shifted off it.
fn random_state_row_qp(seed: u64, nb: usize, coupled: bool) -> QpProblem {
    let mut g = Rng(seed);
    let n = 6 * nb;
    let m = 3 * n;
    let mut gains = || (0..nb).map(|_| g.range(-1.0, 1.0)).collect::<Vec<_>>();
    let alpha = [gains(), gains()];
    let beta = [gains(), gains()];
    let mut rows = StateRows::new(alpha, beta, m);
    for row in rows.rows.iter_mut() {
        *row = StateRow {
            on: g.unif() < 0.9,
            step: g.below(nb + 1),
            rotational: g.unif() < 0.4,
            scale: g.range(1.0, 10.0),
            pq: std::array::from_fn(|_| g.range(-1.0, 1.0)),
            direct: (g.unif() < 0.5).then(|| {
                let d = nalgebra::Vector3::new(g.range(-1.0, 1.0), g.range(-1.0, 1.0), 0.3);
                (g.below(nb), d)
            }),
        };
    }
    let mut qp = QpProblem::zeros(n, m);
    qp.a = DMatrix::zeros(0, 0);
    qp.state_rows = Some(rows);
    let rot = |i: usize| i % 6 >= 3;
    let b = DMatrix::from_fn(n, n, |i, j| {
        if rot(i) == rot(j) {
            g.range(-1.0, 1.0)
        } else {
            0.0
        }
    });
    qp.h = b.transpose() * &b / n as f64 + DMatrix::identity(n, n) * g.range(0.05, 1.0);
    if coupled {
        qp.h[(0, 3)] = 0.01;
        qp.h[(3, 0)] = 0.01;
    }
    qp.h_version = seed;
    qp.f = DVector::from_fn(n, |_, _| g.range(-2.0, 2.0));
    random_state_row_bounds(qp, seed ^ 0xb0)
}

/// Bounds for the rows of `qp`: hard rows that hold at a random point, soft rows shifted off
/// it, some rows one-sided, some unbounded.
fn random_state_row_bounds(mut qp: QpProblem, seed: u64) -> QpProblem {
    let mut g = Rng(seed);
    let x0 = DVector::from_fn(qp.n(), |_, _| g.range(-1.0, 1.0));
    let r0 = qp.dense_a().as_ref() * &x0;
    for i in 0..qp.m() {
        let soft = g.unif() < 0.3;
        qp.soft[i] = soft;
        let c = r0[i] + if soft { g.range(-0.5, 0.5) } else { 0.0 };
        let (lo, hi) = (c - g.range(0.0, 1.0), c + g.range(0.0, 1.0));
        (qp.lb[i], qp.ub[i]) = match g.below(4) {
            0 => (f64::NEG_INFINITY, hi),
            1 => (lo, f64::INFINITY),
            2 => (lo, hi),
            _ => (f64::NEG_INFINITY, f64::INFINITY),
        };
    }
    qp
}

/// The same problem with `A` formed and the state rows dropped: solved whole.
fn formed(qp: &QpProblem) -> QpProblem {
    let mut d = qp.clone();
    d.fill_dense_a();
    d.state_rows = None;
    d
}

/// A problem given by its state rows that separates by subsystem is solved as two parts
/// (`qp::separable`): along warm-started sequences of random problems the solution is the
/// whole problem's (solved whole, with `A` formed) and, with the parts' multipliers, meets
/// the KKT conditions of the whole, also when one part has no rows. A coupled `H` is solved
/// whole, with the same checks.
#[test]
fn separable_state_row_problems_are_solved_as_two_parts() {
    for seed in 0..24u64 {
        let nb = 2 + (seed as usize % 10);
        let coupled = seed % 6 == 5;
        let mut split = ActiveSetSolver::default();
        let mut whole = ActiveSetSolver::default();
        let mut qp = random_state_row_qp(0xa11ce ^ seed, nb, coupled);
        if seed % 6 == 2 {
            // No rotational row: the rotational part has no rows.
            if let Some(rows) = qp.state_rows.as_mut() {
                rows.rows.iter_mut().for_each(|r| r.rotational = false);
            }
            qp = random_state_row_bounds(qp, seed);
        }
        let mut g = Rng(seed);
        for step in 0..6 {
            let dense = formed(&qp);
            let mut x = DVector::zeros(qp.n());
            let out = split.solve(&qp, &mut x);
            let mut xw = DVector::zeros(qp.n());
            let out_w = whole.solve(&dense, &mut xw);
            assert_eq!(out.status, QpStatus::Solved, "seed {seed} step {step}");
            assert_eq!(out_w.status, QpStatus::Solved, "seed {seed} step {step}");
            let dx = (&x - &xw).amax();
            assert!(
                dx <= 1e-9 * (1.0 + xw.amax()),
                "seed {seed} step {step}: |dx| {dx}"
            );
            // The tolerance of the other KKT checks here (the solver's `primal_tol` is 1e-9).
            let r = kkt_residual(&dense, &x, split.multipliers());
            assert!(r <= 1e-8, "seed {seed} step {step}: KKT residual {r}");
            // The next step: the same rows, a moved cost, and the bounds moved with the point
            // that the hard rows hold at (so that they still do).
            for v in qp.f.iter_mut() {
                *v += g.range(-0.2, 0.2);
            }
            let delta = DVector::from_fn(qp.n(), |_, _| g.range(-0.05, 0.05));
            let shift = dense.a * delta;
            qp.lb += &shift;
            qp.ub += &shift;
        }
    }
}

/// The row values the active set reports after a solve are the state rows' product of its
/// solution, bit for bit (what the MPC would compute again for its slacks), whether the
/// problem was solved as two parts or whole; a problem whose rows are `A`, or a solve that
/// did not succeed, reports none.
#[test]
fn row_values_are_the_state_rows_product_of_the_solution() {
    for seed in 0..12u64 {
        let nb = 2 + (seed as usize % 7);
        let coupled = seed % 4 == 3;
        let mut solver = ActiveSetSolver::default();
        let mut qp = random_state_row_qp(0x5eed ^ seed, nb, coupled);
        let mut g = Rng(seed);
        for step in 0..4 {
            let mut x = DVector::zeros(qp.n());
            let out = solver.solve(&qp, &mut x);
            assert_eq!(out.status, QpStatus::Solved, "seed {seed} step {step}");
            let rows = qp.given_rows().expect("state rows");
            let mut want = vec![f64::NAN; qp.m()];
            let mut scratch = vec![[0.0; 6]; 2 * (nb + 1)];
            rows.mul(x.as_slice(), &mut want, &mut scratch);
            let got = solver.row_values().expect("formed on the way");
            assert_eq!(got.len(), want.len());
            for (i, (a, b)) in got.iter().zip(&want).enumerate() {
                assert_eq!(
                    a.to_bits(),
                    b.to_bits(),
                    "seed {seed} step {step} row {i}: {a} vs {b}"
                );
            }
            for v in qp.f.iter_mut() {
                *v += g.range(-0.2, 0.2);
            }
        }
        let dense = formed(&qp);
        let mut x = DVector::zeros(dense.n());
        assert_eq!(solver.solve(&dense, &mut x).status, QpStatus::Solved);
        assert!(solver.row_values().is_none(), "seed {seed}: rows of A");
        let mut bad = qp.clone();
        bad.f[0] = f64::NAN;
        assert_ne!(solver.solve(&bad, &mut x).status, QpStatus::Solved);
        assert!(solver.row_values().is_none(), "seed {seed}: a failed solve");
    }
}

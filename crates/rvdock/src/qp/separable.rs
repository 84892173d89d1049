//! A QP that separates by subsystem, solved by the active set as two.
//!
//! With scalar gains the condensed MPC's QP separates exactly. The error model is
//! block-diagonal and the cost is diagonal per subsystem (`docs/design.md`, § Error model), so
//! `H` couples no translational correction `Δα_j` with a rotational one `Δβ_l`; and every row
//! reads one subsystem ([`StateRows`]). The QP is then two independent QPs:
//!
//! ```text
//!   min ½ αᵀH_α α + f_αᵀα + (soft terms)   s.t. the translational rows, on the 3N Δα,
//!   min ½ βᵀH_β β + f_βᵀβ + (soft terms)   s.t. the rotational rows, on the 3N Δβ,
//! ```
//!
//! and the solution of the whole is the two side by side, its multipliers theirs (the KKT
//! conditions of the whole are those of the two parts, row by row). Solving the parts apart
//! costs a quarter of the dense work per iteration: each iteration of a part forms its
//! iterate `x = R⁻¹u` on `3N` variables instead of `6N`, transforms an entering row with a
//! `3N × 3N` factor, and takes `A x` over its own rows only; the iterations are shared out
//! between the parts rather than added.
//!
//! A part reads its rows in the whole problem's state rows through a row map
//! ([`SubsystemRows`]), without copying them. Its `f` and bounds are gathered from the whole
//! at every solve (the bounds a run of consecutive rows at a time; `H` when its version
//! changes) into storage that is sized once, and each part keeps its own warm start. A row
//! that is off (all zero) goes with the translational part, so a row keeps its part while the
//! MPC switches it on and off.

use nalgebra::{DMatrix, DVector};

use super::active_set::{ActiveSetSettings, Carry, Rows, Workspace};
use super::{QpOutcome, QpProblem, QpStatus, RowChains, StateRows, SubsystemRows};

/// The two parts and the multipliers of the whole.
#[derive(Debug, Clone, Default)]
pub(super) struct Separable {
    /// The `h_version` of the whole that [`Separable::separable`] and the parts' `H` are of.
    h_version: Option<u64>,
    /// `H` couples no translational variable with a rotational one.
    separable: bool,
    /// Translational, rotational.
    parts: [Part; 2],
    /// Row of the whole → (part, row of the part), of the current solve.
    local: Vec<(u8, u32)>,
    /// Scratch of the carried warm start ([`RowChains::carry`] on rows of the whole).
    working: Vec<u32>,
    chain_count: Vec<u32>,
    whole_carry: Vec<[u32; 2]>,
    /// The signed multipliers of the whole, by row, after the last solve.
    pub(super) lam: Vec<f64>,
    /// `Ax` of the whole, by row, at the last solve's solution (each part's optimality test).
    pub(super) ax: Vec<f64>,
}

#[derive(Debug, Clone)]
struct Part {
    /// Sized on first use; its rows are read in the whole's ([`Part::map`]), so its `a` is
    /// empty and it has no state rows of its own.
    qp: QpProblem,
    /// The whole problem's rows that the part's rows are, in order, as runs `(first, count)`
    /// of consecutive rows (the MPC's rows come in blocks of one subsystem, so there are a
    /// few): gathered and scattered a run at a time.
    runs: Vec<(usize, usize)>,
    /// The whole problem's row of each of the part's rows.
    map: Vec<u32>,
    /// `map` of the previous solve.
    prev_map: Vec<u32>,
    /// Where each row of the previous working set goes, in this part's rows.
    carry: Vec<[u32; 2]>,
    ws: Workspace,
    x: DVector<f64>,
}

impl Default for Part {
    fn default() -> Self {
        Self {
            qp: QpProblem::zeros(0, 0),
            runs: Vec::new(),
            map: Vec::new(),
            prev_map: Vec::new(),
            carry: Vec::new(),
            ws: Workspace::default(),
            x: DVector::zeros(0),
        }
    }
}

/// Variable `i` of the whole (`6j + 3σ + c`) is rotational (`σ = 1`).
fn rotational(i: usize) -> bool {
    i % 6 >= 3
}

/// Variable `3j + c` of part `σ` in the whole.
fn whole(sub: usize, i: usize) -> usize {
    6 * (i / 3) + 3 * sub + i % 3
}

/// How bad a status is, for the whole's status: the worse of the parts'.
fn severity(s: QpStatus) -> u8 {
    match s {
        QpStatus::Solved => 0,
        QpStatus::MaxIterations => 1,
        QpStatus::Infeasible => 2,
        QpStatus::NumericalError => 3,
    }
}

impl Separable {
    /// Rows in the working sets after the last solve.
    pub(super) fn active_set_size(&self) -> usize {
        self.parts.iter().map(|p| p.ws.q).sum()
    }

    /// Forget both warm starts.
    pub(super) fn reset_warm_start(&mut self) {
        for p in &mut self.parts {
            p.ws.warm_valid = false;
        }
    }

    /// Solves `qp`, whose `A` is `rows` over `6N` variables, as its two parts; `None` (nothing
    /// written) when `H` couples the subsystems or its size is not `qp`'s, so that the whole
    /// is solved instead.
    pub(super) fn solve(
        &mut self,
        set: &ActiveSetSettings,
        qp: &QpProblem,
        rows: &StateRows,
        x: &mut DVector<f64>,
    ) -> Option<QpOutcome> {
        let n = qp.n();
        if qp.h.nrows() != n || qp.h.ncols() != n || x.len() != n || rows.cols() != n {
            return None;
        }
        let fresh_h = self.h_version != Some(qp.h_version);
        if fresh_h {
            self.h_version = Some(qp.h_version);
            let h = &qp.h;
            self.separable =
                (0..n).all(|j| (0..n).all(|i| rotational(i) == rotational(j) || h[(i, j)] == 0.0));
        }
        if !self.separable {
            return None;
        }
        // The rows of each part, as runs of consecutive rows of the whole.
        // Every scratch below is sized for all the rows at once, so that no later split of
        // the rows or working set makes it grow.
        let m_all = rows.rows.len();
        for p in &mut self.parts {
            std::mem::swap(&mut p.prev_map, &mut p.map);
            p.runs.clear();
            p.map.clear();
            p.map.reserve(m_all);
        }
        let part = |r: &super::StateRow| usize::from(r.on && r.rotational);
        let mut start = 0;
        for i in 1..=rows.rows.len() {
            if i == rows.rows.len() || part(&rows.rows[i]) != part(&rows.rows[start]) {
                let p = &mut self.parts[part(&rows.rows[start])];
                p.runs.push((start, i - start));
                p.map.extend(start as u32..i as u32);
                start = i;
            }
        }
        // Only a part whose working set moves needs the chains ([`Workspace::moves_set`]).
        let chains = qp
            .row_chains
            .as_deref()
            .filter(|c| c.len() == rows.rows.len())
            .filter(|_| self.parts.iter().any(|p| p.ws.moves_set()));
        if chains.is_some() {
            self.working.clear();
            self.working.reserve(m_all);
            self.whole_carry.clear();
            self.whole_carry.reserve(m_all);
            for p in &mut self.parts {
                p.carry.clear();
                p.carry.reserve(m_all);
            }
            self.local.clear();
            self.local.resize(rows.rows.len(), (0, u32::MAX));
            for (sub, p) in self.parts.iter().enumerate() {
                for (l, &w) in p.map.iter().enumerate() {
                    self.local[w as usize] = (sub as u8, l as u32);
                }
            }
            self.chain_count.resize(rows.rows.len(), 0);
        }
        let nb = rows.blocks();
        let mut status = QpStatus::Solved;
        let mut iterations = 0;
        self.lam.resize(qp.m(), 0.0);
        self.ax.resize(qp.m(), 0.0);
        for (sub, part) in self.parts.iter_mut().enumerate() {
            let m = part.map.len();
            let p = &mut part.qp;
            let fits = p.m() == m && p.n() == 3 * nb;
            if !fits {
                *p = QpProblem::zeros(3 * nb, m);
                p.a = DMatrix::zeros(0, 0);
                part.x = DVector::zeros(3 * nb);
            }
            if fresh_h || !fits {
                for j in 0..3 * nb {
                    for i in 0..3 * nb {
                        p.h[(i, j)] = qp.h[(whole(sub, i), whole(sub, j))];
                    }
                }
                p.h_version = qp.h_version;
            }
            let f = qp.f.as_slice();
            for (i, v) in p.f.as_mut_slice().iter_mut().enumerate() {
                *v = f[whole(sub, i)];
            }
            p.soft_l1_weight = qp.soft_l1_weight;
            p.soft_l2_weight = qp.soft_l2_weight;
            let mut l = 0;
            for &(r, len) in &part.runs {
                let (src, dst) = (r..r + len, l..l + len);
                p.lb.as_mut_slice()[dst.clone()].copy_from_slice(&qp.lb.as_slice()[src.clone()]);
                p.ub.as_mut_slice()[dst.clone()].copy_from_slice(&qp.ub.as_slice()[src.clone()]);
                p.soft[dst].copy_from_slice(&qp.soft[src]);
                l += len;
            }
            let part_rows = Rows::Part(SubsystemRows::new(rows, sub == 1, &part.map));
            let carried = |c: &RowChains| {
                part.ws.working_rows().iter().all(|&l| {
                    part.prev_map
                        .get(l as usize)
                        .is_some_and(|&w| (w as usize) < c.len())
                })
            };
            let carry = match chains {
                Some(c) if part.ws.moves_set() && carried(c) => {
                    // The previous working set as rows of the whole, carried along the
                    // chains there, and back to this part's rows of this solve.
                    self.working.clear();
                    self.working.extend(
                        part.ws
                            .working_rows()
                            .iter()
                            .map(|&l| part.prev_map[l as usize]),
                    );
                    c.carry(&self.working, &mut self.chain_count, &mut self.whole_carry);
                    let local = &self.local;
                    part.carry.clear();
                    part.carry.extend(self.whole_carry.iter().map(|to| {
                        to.map(|w| match local.get(w as usize) {
                            Some(&(ps, l)) if ps as usize == sub => l,
                            _ => u32::MAX,
                        })
                    }));
                    Carry::Given(&part.carry)
                }
                _ => Carry::Same,
            };
            let (s, it) = part.ws.solve(set, p, part_rows, carry, &mut part.x);
            iterations += it;
            if severity(s) > severity(status) {
                status = s;
            }
            let xs = x.as_mut_slice();
            for (i, v) in part.x.iter().enumerate() {
                xs[whole(sub, i)] = *v;
            }
            let mut l = 0;
            for &(r, len) in &part.runs {
                self.lam[r..r + len].copy_from_slice(&part.ws.lam[l..l + len]);
                self.ax[r..r + len].copy_from_slice(&part.ws.ax[l..l + len]);
                l += len;
            }
        }
        Some(QpOutcome { status, iterations })
    }
}

//! `A` given by its rows' coefficients on the predicted states, and the product `A x` taken
//! through the predicted states instead of through `A`.
//!
//! Every row of the condensed MPC bounds a linear function of one predicted error state
//! `X_k = A_d^k X_0 + Γ_k U`, and an input row also reads the correction `U_u` of its hold
//! interval directly. With scalar gains (`docs/design.md`, § Error model) every Markov block
//! `A_d^d B_d` of `Γ` is `[α_d I; β_d I]` per subsystem (translation on the `Δα` columns,
//! rotation on the `Δβ` columns), so row `r` of subsystem `σ`, step `k`, scale `s`, with
//! coefficients `p` on the subsystem's position-like error (`Δr` or `Δφ`) and `q` on its
//! rate-like error (`Δṙ` or `Δω`), holds in column `c` of block `j < k`
//!
//! ```text
//!   a_{r, 6j + 3σ + c} = s (α_{k−1−j} p_c + β_{k−1−j} q_c),
//! ```
//!
//! plus `s d_c` in block `u` for an input row. Its product with `x` (blocks `x_j`, the
//! subsystem's three components `x_j^σ`) is then
//!
//! ```text
//!   aᵣᵀx = s (pᵀ P_k^σ + qᵀ V_k^σ) + s dᵀ x_u^σ,
//!   P_k^σ = Σ_{j<k} α_{k−1−j} x_j^σ,   V_k^σ = Σ_{j<k} β_{k−1−j} x_j^σ,
//! ```
//!
//! where `P_k^σ`, `V_k^σ` are the subsystem's predicted position-like and rate-like errors
//! that `x` causes at step `k`. They are `6 N (N + 1)` multiply-adds for all steps of both
//! subsystems, and each row then costs six (nine with a direct term), against the `3k` of its
//! row of `A`: about 2800 multiply-adds for the paper's QP against its 4752 structural
//! non-zeros, without the per-span overhead of [`super::ColumnPattern::gemv`].
//!
//! **Not the same bits.** The sums are associated differently from the dense product, so each
//! `aᵣᵀx` may differ from it in the last bits. The active set uses `A x` only to pick the most
//! violated row and to check that its working rows hold, never to form its iterate, so its
//! solution changes only when two violations tie to the last bits.

use nalgebra::Vector3;

/// One row of [`StateRows`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateRow {
    /// The row is in use; `false`: every coefficient is zero.
    pub on: bool,
    /// The step `k ≤ N` of the predicted state the row reads (`0`: none).
    pub step: usize,
    /// Rotational (the `Δβ` columns) rather than translational (the `Δα` columns).
    pub rotational: bool,
    /// The row's scale `s`.
    pub scale: f64,
    /// `[p; q]`: the coefficients on the position-like and on the rate-like error.
    pub pq: [f64; 6],
    /// The direct input term `(u, d)`: `s dᵀ` on the subsystem's columns of block `u`.
    pub direct: Option<(usize, Vector3<f64>)>,
}

impl StateRow {
    /// A row with every coefficient zero.
    pub const OFF: StateRow = StateRow {
        on: false,
        step: 0,
        rotational: false,
        scale: 1.0,
        pq: [0.0; 6],
        direct: None,
    };
}

/// An `m × 6N` constraint matrix by its rows' coefficients on the predicted states (module
/// docs): the scalar Markov gains `α_d`, `β_d` of each subsystem and one [`StateRow`] per row.
/// [`SubsystemRows`] reads the rows of one subsystem over that subsystem's own corrections.
#[derive(Debug, Clone, PartialEq)]
pub struct StateRows {
    /// `α[σ][d]`, `β[σ][d]`, `d = 0 … N−1`.
    alpha: [Vec<f64>; 2],
    beta: [Vec<f64>; 2],
    /// The rows.
    pub rows: Vec<StateRow>,
}

/// Where the corrections of a product sit in `x`: every block of six (the whole matrix), or
/// one subsystem's three per block (its rows over its own corrections).
#[derive(Debug, Clone, Copy)]
enum Layout {
    Whole,
    One(usize),
}

impl Layout {
    /// The subsystem that `row` is read as.
    #[inline]
    fn sub(self, row: &StateRow) -> usize {
        match self {
            Layout::Whole => usize::from(row.rotational),
            Layout::One(sub) => sub,
        }
    }

    /// The index of subsystem `sub`'s first component in block `j` of `x`.
    #[inline]
    fn start(self, sub: usize, j: usize) -> usize {
        match self {
            Layout::Whole => 6 * j + 3 * sub,
            Layout::One(_) => 3 * j,
        }
    }

    /// The number of variables of `nb` blocks.
    fn cols(self, nb: usize) -> usize {
        match self {
            Layout::Whole => 6 * nb,
            Layout::One(_) => 3 * nb,
        }
    }

    /// Subsystem `sub` has corrections in `x`.
    fn has(self, sub: usize) -> bool {
        match self {
            Layout::Whole => true,
            Layout::One(s) => s == sub,
        }
    }
}

impl StateRows {
    /// `m` rows, all off, over `N = alpha[σ].len()` blocks of six corrections.
    ///
    /// # Panics
    /// If the four gain sequences are not all of one length.
    pub fn new(alpha: [Vec<f64>; 2], beta: [Vec<f64>; 2], m: usize) -> Self {
        let n = alpha[0].len();
        assert!(
            alpha[1].len() == n && beta[0].len() == n && beta[1].len() == n,
            "one gain per lag and subsystem"
        );
        Self {
            alpha,
            beta,
            rows: vec![StateRow::OFF; m],
        }
    }

    /// `N`, the number of blocks.
    pub fn blocks(&self) -> usize {
        self.alpha[0].len()
    }

    /// The number of variables, `6N`.
    pub fn cols(&self) -> usize {
        6 * self.blocks()
    }

    /// `y = A x` (module docs), with `scratch` holding at least `2 (N + 1)` entries. `y` and
    /// `x` must have `m` and [`StateRows::cols`] entries.
    pub fn mul(&self, x: &[f64], y: &mut [f64], scratch: &mut [[f64; 6]]) {
        self.mul_rows(x, 0..self.rows.len(), y, scratch);
    }

    /// `yᵣ = aᵣᵀx` for the rows `r` of `rows` only (the other entries of `y` untouched), as
    /// [`StateRows::mul`] gives them.
    pub fn mul_rows(
        &self,
        x: &[f64],
        rows: std::ops::Range<usize>,
        y: &mut [f64],
        scratch: &mut [[f64; 6]],
    ) {
        assert!(y.len() == self.rows.len());
        self.predict(Layout::Whole, x, scratch);
        for (yr, row) in y[rows.clone()].iter_mut().zip(&self.rows[rows]) {
            *yr = self.value(Layout::Whole, row, x, scratch);
        }
    }

    /// `scratch[σ (N + 1) + k] = [P_k^σ; V_k^σ]` of `x`, for the subsystems `layout` has.
    fn predict(&self, layout: Layout, x: &[f64], scratch: &mut [[f64; 6]]) {
        let nb = self.blocks();
        assert!(x.len() == layout.cols(nb) && scratch.len() >= 2 * (nb + 1));
        for sub in (0..2).filter(|&s| layout.has(s)) {
            let (al, be) = (&self.alpha[sub], &self.beta[sub]);
            let pv = &mut scratch[sub * (nb + 1)..(sub + 1) * (nb + 1)];
            pv[0] = [0.0; 6];
            for k in 1..=nb {
                let mut acc = [0.0; 6];
                for j in 0..k {
                    let d = k - 1 - j;
                    let at = layout.start(sub, j);
                    let xj = &x[at..at + 3];
                    for c in 0..3 {
                        acc[c] += al[d] * xj[c];
                        acc[3 + c] += be[d] * xj[c];
                    }
                }
                pv[k] = acc;
            }
        }
    }

    /// `aᵣᵀx` of `row` from the predicted states of [`StateRows::predict`] (inlined into the
    /// loops over the rows: it is most of a product's work).
    #[inline(always)]
    fn value(&self, layout: Layout, row: &StateRow, x: &[f64], scratch: &[[f64; 6]]) -> f64 {
        if !row.on {
            return 0.0;
        }
        let nb = self.blocks();
        debug_assert!(row.step <= nb, "a row reads a step of the horizon");
        let sub = layout.sub(row);
        let pv = &scratch[sub * (nb + 1) + row.step];
        let mut v = 0.0;
        for c in 0..6 {
            v += row.pq[c] * pv[c];
        }
        let mut v = row.scale * v;
        if let Some((u, d)) = &row.direct {
            let at = layout.start(sub, *u);
            let xu = &x[at..at + 3];
            v += row.scale * (d[0] * xu[0] + d[1] * xu[1] + d[2] * xu[2]);
        }
        v
    }

    /// Row `r` of `A` into `out` ([`StateRows::cols`] entries), each entry
    /// [`StateRows::entry`] bit for bit.
    pub fn row_into(&self, r: usize, out: &mut [f64]) {
        assert!(out.len() == self.cols());
        self.write_row(Layout::Whole, &self.rows[r], out);
    }

    /// The entries of `row` into `out`, zero outside its subsystem's columns.
    fn write_row(&self, layout: Layout, row: &StateRow, out: &mut [f64]) {
        out.iter_mut().for_each(|v| *v = 0.0);
        if !row.on {
            return;
        }
        let sub = layout.sub(row);
        let (al, be) = (&self.alpha[sub], &self.beta[sub]);
        for j in 0..row.step {
            let d = row.step - 1 - j;
            let at = layout.start(sub, j);
            let blk = &mut out[at..at + 3];
            for c in 0..3 {
                blk[c] = row.scale * (al[d] * row.pq[c] + be[d] * row.pq[3 + c]);
            }
        }
        if let Some((u, d)) = &row.direct {
            let at = layout.start(sub, *u);
            let blk = &mut out[at..at + 3];
            for c in 0..3 {
                blk[c] += row.scale * d[c];
            }
        }
    }

    /// Entry `(r, col)` of `A`, as the MPC writes it: `s (α_d p_c + β_d q_c)` in a block before
    /// the row's step, and the direct term added to it (`0 + s d_c` after the step).
    pub fn entry(&self, r: usize, col: usize) -> f64 {
        let row = &self.rows[r];
        let (j, sub, c) = (col / 6, (col % 6) / 3, col % 3);
        if !row.on || sub != usize::from(row.rotational) {
            return 0.0;
        }
        let state = if j < row.step {
            let d = row.step - 1 - j;
            let (al, be) = (self.alpha[sub][d], self.beta[sub][d]);
            row.scale * (al * row.pq[c] + be * row.pq[3 + c])
        } else {
            0.0
        };
        match &row.direct {
            Some((u, d)) if *u == j => state + row.scale * d[c],
            _ => state,
        }
    }
}

/// Some rows of a [`StateRows`] read as rows of one subsystem `σ` over its own `3N`
/// corrections (column `3j + c` for the whole matrix's `6j + 3σ + c`): the rows of one part
/// of a QP that separates by subsystem, which the active set solves apart
/// ([`super::ActiveSetSolver`]). It borrows the whole's rows, so a part costs no copy of
/// them; its row `l` is row `map[l]` of the whole, and its products and entries are the
/// whole's restricted to `σ`'s columns, bit for bit.
#[derive(Debug, Clone, Copy)]
pub struct SubsystemRows<'a> {
    whole: &'a StateRows,
    layout: Layout,
    map: &'a [u32],
}

impl<'a> SubsystemRows<'a> {
    /// The rows `map` of `whole`, read as rows of the rotational subsystem (`rotational`) or
    /// of the translational one. (A product or a row panics on a row of `map` that `whole`
    /// does not have.)
    pub fn new(whole: &'a StateRows, rotational: bool, map: &'a [u32]) -> Self {
        Self {
            whole,
            layout: Layout::One(usize::from(rotational)),
            map,
        }
    }

    /// The number of rows.
    pub fn len(&self) -> usize {
        self.map.len()
    }

    /// No rows.
    pub fn is_empty(&self) -> bool {
        self.map.is_empty()
    }

    /// The number of variables, `3N`.
    pub fn cols(&self) -> usize {
        3 * self.whole.blocks()
    }

    /// `y = A x` over the subsystem's corrections ([`StateRows::mul`]).
    pub fn mul(&self, x: &[f64], y: &mut [f64], scratch: &mut [[f64; 6]]) {
        assert!(y.len() == self.map.len());
        self.whole.predict(self.layout, x, scratch);
        for (yr, &r) in y.iter_mut().zip(self.map) {
            *yr = self
                .whole
                .value(self.layout, &self.whole.rows[r as usize], x, scratch);
        }
    }

    /// Row `l` into `out` ([`SubsystemRows::cols`] entries).
    pub fn row_into(&self, l: usize, out: &mut [f64]) {
        assert!(out.len() == self.cols());
        let row = &self.whole.rows[self.map[l] as usize];
        self.whole.write_row(self.layout, row, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::xorshift;

    fn random_rows(rnd: &mut impl FnMut() -> f64, nb: usize, m: usize) -> StateRows {
        let g = |rnd: &mut dyn FnMut() -> f64| (0..nb).map(|_| rnd()).collect::<Vec<_>>();
        let alpha = [g(rnd), g(rnd)];
        let beta = [g(rnd), g(rnd)];
        let mut rows = StateRows::new(alpha, beta, m);
        for row in rows.rows.iter_mut() {
            let step = ((rnd() + 0.5) * (nb + 1) as f64) as usize;
            *row = StateRow {
                on: rnd() > -0.4,
                step: step.min(nb),
                rotational: rnd() > 0.0,
                scale: 1.0 + 9.0 * (rnd() + 0.5),
                pq: std::array::from_fn(|_| rnd()),
                direct: (rnd() > 0.0).then(|| {
                    let u = ((rnd() + 0.5) * nb as f64) as usize;
                    (u.min(nb - 1), Vector3::new(rnd(), rnd(), rnd()))
                }),
            };
        }
        rows
    }

    /// `A x` through the predicted states equals the dense product of the entries, to
    /// rounding, on random rows of every kind (off, no state part, direct terms before, at
    /// and after the row's step).
    #[test]
    fn product_through_the_states_is_the_dense_product() {
        let mut rnd = xorshift(0x9e37_79b9_7f4a_7c15);
        for &(nb, m) in &[(1, 5), (3, 17), (11, 264), (7, 40)] {
            let rows = random_rows(&mut rnd, nb, m);
            let n = 6 * nb;
            let x: Vec<f64> = (0..n).map(|_| 4.0 * rnd()).collect();
            let mut y = vec![f64::NAN; m];
            let mut scratch = vec![[0.0; 6]; 2 * (nb + 1)];
            rows.mul(&x, &mut y, &mut scratch);
            // A range of rows: the same values there, nothing written elsewhere.
            let mut part = vec![f64::NAN; m];
            rows.mul_rows(&x, m / 3..m, &mut part, &mut scratch);
            for r in 0..m {
                if r < m / 3 {
                    assert!(part[r].is_nan(), "row {r} outside the range was written");
                } else {
                    assert_eq!(part[r].to_bits(), y[r].to_bits(), "row {r}");
                }
            }
            for (r, yr) in y.iter().enumerate() {
                let (mut dense, mut mag) = (0.0, 0.0);
                for (c, xc) in x.iter().enumerate() {
                    let e = rows.entry(r, c);
                    dense += e * xc;
                    mag += (e * xc).abs();
                }
                assert!(
                    (yr - dense).abs() <= 1e-14 * (1.0 + mag),
                    "N {nb}, row {r}: {yr} against {dense}"
                );
            }
        }
    }

    /// An entry outside the row's subsystem, and every entry of an off row, is zero; a block
    /// at or after the row's step holds only the direct term. A whole row is its entries bit
    /// for bit.
    #[test]
    fn entries_have_the_structure_of_the_module_docs() {
        let mut rnd = xorshift(0x2545_f491_4f6c_dd1d);
        let nb = 6;
        let rows = random_rows(&mut rnd, nb, 60);
        let mut whole = vec![f64::NAN; 6 * nb];
        for (r, row) in rows.rows.iter().enumerate() {
            rows.row_into(r, &mut whole);
            for (col, v) in whole.iter().enumerate() {
                assert_eq!(
                    v.to_bits(),
                    rows.entry(r, col).to_bits(),
                    "row {r}, column {col}"
                );
            }
            for col in 0..6 * nb {
                let (j, sub) = (col / 6, (col % 6) / 3);
                let direct = matches!(row.direct, Some((u, _)) if u == j);
                let may = row.on && sub == usize::from(row.rotational) && (j < row.step || direct);
                if !may {
                    assert_eq!(rows.entry(r, col), 0.0, "row {r}, column {col}");
                }
            }
        }
    }

    /// One subsystem's rows over its own corrections ([`SubsystemRows`]) are the whole
    /// matrix's rows restricted to that subsystem's columns, bit for bit: the product with
    /// the part of `x` and each row, for rows picked in any order.
    #[test]
    fn subsystem_rows_are_the_whole_restricted_to_its_columns() {
        let mut rnd = xorshift(0x1b87_3593_c2b2_ae35);
        for &(nb, m) in &[(1, 7), (4, 30), (11, 80)] {
            let whole = random_rows(&mut rnd, nb, m);
            for rot in [false, true] {
                let sub = usize::from(rot);
                // Every other row, backwards: the view must follow its map.
                let map: Vec<u32> = (0..m as u32).rev().step_by(2).collect();
                let part = SubsystemRows::new(&whole, rot, &map);
                let mut whole_of_sub = whole.clone();
                for w in whole_of_sub.rows.iter_mut() {
                    w.rotational = rot;
                }
                let xp: Vec<f64> = (0..3 * nb).map(|_| 4.0 * rnd()).collect();
                let mut xw = vec![0.0; 6 * nb];
                for (i, v) in xp.iter().enumerate() {
                    xw[6 * (i / 3) + 3 * sub + i % 3] = *v;
                }
                let mut scratch = vec![[0.0; 6]; 2 * (nb + 1)];
                let (mut yp, mut yw) = (vec![f64::NAN; map.len()], vec![f64::NAN; m]);
                part.mul(&xp, &mut yp, &mut scratch);
                whole_of_sub.mul(&xw, &mut yw, &mut scratch);
                let (mut rp, mut rw) = (vec![0.0; 3 * nb], vec![0.0; 6 * nb]);
                for (l, &r) in map.iter().enumerate() {
                    let r = r as usize;
                    assert_eq!(yp[l].to_bits(), yw[r].to_bits(), "N {nb}, row {r}");
                    part.row_into(l, &mut rp);
                    whole_of_sub.row_into(r, &mut rw);
                    for (i, v) in rp.iter().enumerate() {
                        let col = 6 * (i / 3) + 3 * sub + i % 3;
                        assert_eq!(v.to_bits(), rw[col].to_bits(), "N {nb}, row {r}, col {i}");
                    }
                }
            }
        }
    }
}

//! The structural zeros of a constraint matrix, and the product `A x` that skips them.
//!
//! The condensed MPC's `A` (`m × n`, column-major) is mostly zero by construction: a row
//! of the state at step `k` reads only the corrections of the blocks before `k`, and only
//! those of its own subsystem (translation or rotation). About a quarter of its entries can
//! be non-zero. A [`ColumnPattern`] records, for each group of four columns of the dense
//! product, the row spans where any of the four may be non-zero and which of the four those
//! are; [`ColumnPattern::gemv`] then does only their multiply-adds.
//!
//! **Same bits as the dense product.** The dense kernel adds, to `yᵢ` (which starts at `+0`),
//! `(x₀a₀ + x₁a₁) + (x₂a₂ + x₃a₃)` for each group of four columns and `xₖaₖ` for each column
//! past the last whole group. A structural zero contributes a product `±0`, and `t + (±0)`
//! is `t` for every non-zero `t`; a sum that is zero is `+0` once added to `yᵢ`, because
//! `yᵢ` itself is never `−0` (it starts at `+0`, and a round-to-nearest sum is `−0` only when
//! both terms are). So dropping those products, and keeping the association of the others,
//! gives `y` bit for bit, as long as `x` is finite (`0 · ∞` would be NaN in the dense
//! product). The unit tests check this against the dense kernel on random patterns.

use std::ops::Range;

/// The entries of an `m × n` matrix that may be non-zero, per group of four columns.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ColumnPattern {
    rows: usize,
    cols: usize,
    /// Spans of group `g`: `spans[starts[g] .. starts[g + 1]]`. Groups `0 … n/4 − 1` are four
    /// columns each; the `n mod 4` columns after them are one group each.
    starts: Vec<usize>,
    spans: Vec<Span>,
}

/// Rows `start .. end` of one group, where the columns of `mask` (bit `c` for the group's
/// column `c`) may be non-zero and the others are zero.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Span {
    start: u32,
    end: u32,
    mask: u8,
}

impl ColumnPattern {
    /// The pattern of an `rows × cols` matrix whose entry `(i, j)` may be non-zero exactly
    /// when `may_be_nonzero(i, j)`.
    pub fn from_fn(
        rows: usize,
        cols: usize,
        may_be_nonzero: impl Fn(usize, usize) -> bool,
    ) -> Self {
        let mut starts = vec![0];
        let mut spans: Vec<Span> = Vec::new();
        for cs in group_columns(cols) {
            let first = spans.len();
            for i in 0..rows {
                let mask = cs
                    .clone()
                    .enumerate()
                    .filter(|&(_, j)| may_be_nonzero(i, j))
                    .fold(0u8, |m, (c, _)| m | (1 << c));
                if mask == 0 {
                    continue;
                }
                let in_group = spans.len() > first;
                match spans.last_mut() {
                    Some(s) if in_group && s.end as usize == i && s.mask == mask => {
                        s.end += 1;
                    }
                    _ => spans.push(Span {
                        start: i as u32,
                        end: i as u32 + 1,
                        mask,
                    }),
                }
            }
            starts.push(spans.len());
        }
        Self {
            rows,
            cols,
            starts,
            spans,
        }
    }

    /// Rows of the matrix.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Columns of the matrix.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Whether entry `(i, j)` may be non-zero.
    pub fn contains(&self, i: usize, j: usize) -> bool {
        if i >= self.rows || j >= self.cols {
            return false;
        }
        let whole = self.cols / 4;
        let (g, c) = if j < 4 * whole {
            (j / 4, j % 4)
        } else {
            (whole + j - 4 * whole, 0)
        };
        self.spans[self.starts[g]..self.starts[g + 1]]
            .iter()
            .any(|s| (s.start as usize..s.end as usize).contains(&i) && s.mask & (1 << c) != 0)
    }

    /// The entries that may be non-zero.
    pub fn nonzeros(&self) -> usize {
        (0..self.starts.len() - 1)
            .map(|g| {
                self.spans[self.starts[g]..self.starts[g + 1]]
                    .iter()
                    .map(|s| (s.end - s.start) as usize * s.mask.count_ones() as usize)
                    .sum::<usize>()
            })
            .sum()
    }

    /// `y += A x` for the column-major `A` (leading dimension `rows`) whose entries outside
    /// the pattern are zero, bit for bit the dense kernel's result when `y` starts at zero
    /// and `x` is finite (module docs).
    pub(crate) fn gemv(&self, a: &[f64], x: &[f64], y: &mut [f64]) {
        let ld = self.rows;
        debug_assert!(a.len() >= ld * self.cols && x.len() == self.cols && y.len() == ld);
        for (g, cs) in group_columns(self.cols).enumerate() {
            let spans = &self.spans[self.starts[g]..self.starts[g + 1]];
            if cs.len() == 1 {
                let k = cs.start;
                for s in spans {
                    axpy_rows(
                        x[k],
                        &a[k * ld..(k + 1) * ld],
                        s.start as usize..s.end as usize,
                        y,
                    );
                }
                continue;
            }
            let k = cs.start;
            let xs = [x[k], x[k + 1], x[k + 2], x[k + 3]];
            let c = |o: usize| &a[(k + o) * ld..(k + o + 1) * ld];
            let cols = [c(0), c(1), c(2), c(3)];
            for s in spans {
                let r = s.start as usize..s.end as usize;
                group(s.mask, &cols, &xs, r, y);
            }
        }
    }

    /// `y[r] = Σⱼ aᵣⱼ xⱼ` for the rows `r` of `rows`, each row's products added one column at
    /// a time in column order from `0`: the order of nalgebra's column-major `gemv` (with
    /// `α = 1`, `β = 0`), whose value it gives for every row (a row of structural zeros only
    /// may differ in the sign of its zero). `y` is indexed by row.
    pub fn gemv_in_column_order(&self, a: &[f64], x: &[f64], rows: Range<usize>, y: &mut [f64]) {
        let ld = self.rows;
        debug_assert!(a.len() >= ld * self.cols && x.len() == self.cols && y.len() == ld);
        y[rows.clone()].iter_mut().for_each(|v| *v = 0.0);
        for (g, cs) in group_columns(self.cols).enumerate() {
            let spans = &self.spans[self.starts[g]..self.starts[g + 1]];
            for (c, j) in cs.enumerate() {
                for s in spans.iter().filter(|s| s.mask & (1 << c) != 0) {
                    let r = (s.start as usize).max(rows.start)..(s.end as usize).min(rows.end);
                    axpy_rows(x[j], &a[j * ld..(j + 1) * ld], r, y);
                }
            }
        }
    }
}

/// `y[r] += x · col[r]` (nothing for an empty `r`).
#[inline]
fn axpy_rows(x: f64, col: &[f64], r: Range<usize>, y: &mut [f64]) {
    if r.is_empty() {
        return;
    }
    for (yi, ai) in y[r.clone()].iter_mut().zip(&col[r]) {
        *yi += x * ai;
    }
}

/// The column ranges of the dense kernel's groups for `cols` columns.
fn group_columns(cols: usize) -> impl Iterator<Item = Range<usize>> {
    let whole = cols / 4;
    (0..whole)
        .map(|g| 4 * g..4 * g + 4)
        .chain((4 * whole..cols).map(|k| k..k + 1))
}

/// One span of a four-column group, by its mask.
fn group(mask: u8, cols: &[&[f64]; 4], x: &[f64; 4], r: Range<usize>, y: &mut [f64]) {
    macro_rules! dispatch {
        ($($m:literal)*) => {
            match mask {
                $($m => span::<$m>(cols, x, r, y),)*
                _ => {}
            }
        };
    }
    dispatch!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15);
}

/// `yᵢ += (x₀a₀ + x₁a₁) + (x₂a₂ + x₃a₃)` over the rows `r`, without the terms of the
/// columns outside `M` (their association kept).
#[inline(always)]
fn span<const M: u8>(cols: &[&[f64]; 4], x: &[f64; 4], r: Range<usize>, y: &mut [f64]) {
    let on = |c: u8| M & (1 << c) != 0;
    let (c0, c1, c2, c3) = (
        &cols[0][r.clone()],
        &cols[1][r.clone()],
        &cols[2][r.clone()],
        &cols[3][r.clone()],
    );
    for ((((yi, a0), a1), a2), a3) in y[r].iter_mut().zip(c0).zip(c1).zip(c2).zip(c3) {
        let lo = match (on(0), on(1)) {
            (true, true) => Some(x[0] * a0 + x[1] * a1),
            (true, false) => Some(x[0] * a0),
            (false, true) => Some(x[1] * a1),
            (false, false) => None,
        };
        let hi = match (on(2), on(3)) {
            (true, true) => Some(x[2] * a2 + x[3] * a3),
            (true, false) => Some(x[2] * a2),
            (false, true) => Some(x[3] * a3),
            (false, false) => None,
        };
        *yi += match (lo, hi) {
            (Some(l), Some(h)) => l + h,
            (Some(l), None) => l,
            (None, Some(h)) => h,
            (None, None) => 0.0,
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::xorshift;

    /// The pattern product is the dense kernel's bit for bit, on random patterns with signed
    /// values, accidental zeros inside the pattern and every remainder of `n mod 4`.
    #[test]
    fn pattern_product_is_the_dense_one_bit_for_bit() {
        let mut rnd = xorshift(0x51_7cc1_b727_220a_u64);
        for (trial, &(m, n)) in [(7, 4), (13, 9), (40, 66), (31, 11), (5, 1), (64, 67)]
            .iter()
            .enumerate()
        {
            for density in [0.05, 0.3, 0.8] {
                let keep: Vec<bool> = (0..m * n).map(|_| rnd() + 0.5 < density).collect();
                let pat = ColumnPattern::from_fn(m, n, |i, j| keep[j * m + i]);
                let a: Vec<f64> = (0..m * n)
                    .map(|e| {
                        let v = rnd();
                        // Some pattern entries are zero by accident.
                        if !keep[e] || v.abs() < 0.05 {
                            0.0
                        } else {
                            v * 10f64.powi((trial % 3) as i32)
                        }
                    })
                    .collect();
                let x: Vec<f64> = (0..n).map(|_| rnd() * 3.0).collect();
                let mut dense = vec![0.0; m];
                super::super::active_set::gemv_dense(&a, m, &x, &mut dense);
                let mut sparse = vec![0.0; m];
                pat.gemv(&a, &x, &mut sparse);
                for i in 0..m {
                    assert_eq!(
                        dense[i].to_bits(),
                        sparse[i].to_bits(),
                        "{m}×{n} density {density} row {i}: {} vs {}",
                        dense[i],
                        sparse[i]
                    );
                }
                for i in 0..m {
                    for j in 0..n {
                        assert_eq!(pat.contains(i, j), keep[j * m + i], "({i}, {j})");
                    }
                }
                assert_eq!(pat.nonzeros(), keep.iter().filter(|&&k| k).count());
                // The column-order product against nalgebra's gemv on a block of rows.
                let am = nalgebra::DMatrix::from_column_slice(m, n, &a);
                let xv = nalgebra::DVector::from_column_slice(&x);
                let r0 = m / 3;
                let mut want = nalgebra::DVector::<f64>::zeros(m - r0);
                want.gemv(1.0, &am.rows(r0, m - r0), &xv, 0.0);
                let mut got = vec![f64::NAN; m];
                pat.gemv_in_column_order(&a, &x, r0..m, &mut got);
                for i in r0..m {
                    let w = want[i - r0];
                    assert!(
                        got[i].to_bits() == w.to_bits() || (w == 0.0 && got[i] == 0.0),
                        "{m}×{n} density {density} row {i}: {} vs {w}",
                        got[i]
                    );
                }
            }
        }
    }
}

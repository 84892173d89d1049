//! The rows of a receding-horizon QP as constraints continued over its steps.
//!
//! In the condensed MPC each constraint is written once per step of the horizon: the row of
//! step `k` and the row of step `k + 1` are the same constraint, one period apart. One period
//! later the horizon has moved: what was the row of step `k` is now the row of step `k − 1`.
//! A chain lists one constraint's rows in step order, and a warm start can then move the
//! previous working set along with the horizon instead of keeping it row for row
//! ([`RowChains::carry`]).
//!
//! # The rule
//!
//! Per chain, from the previous working set:
//!
//! - **only its last row works** (a terminal constraint, active at the horizon's end and nowhere
//!   else, as the target keep-out sphere of a docked servicer): it is kept as it is;
//! - **otherwise** each working row moves one step down the chain (the row of step `k` becomes
//!   that of `k − 1`; the first step's row has passed and leaves), and a working last row is
//!   also kept: an interval of active steps that reaches the horizon's end goes on beyond it,
//!   so the new last step is active too.
//!
//! A limit reached at a fixed time (a velocity limit from `t₁` until `t₂`) is active on the steps
//! `t₁ − t … t₂ − t` of the horizon at time `t`: kept row for row, the working set is two rows
//! wrong per period (one to add at the front, one to remove at the back) and costs the
//! iterations to fix them; moved, it is right. A row in no chain is kept as itself.
//!
//! The rule only chooses where the active-set iteration starts: it finds the same exact
//! solution from any working set.

/// No row.
const NONE: u32 = u32::MAX;

/// The chains of a QP's rows ([`super::QpProblem::row_chains`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RowChains {
    /// The row of the same chain one step earlier (`NONE` for the first, or a row in no
    /// chain).
    prev: Vec<u32>,
    /// The last row of the chain (the row itself when it is in no chain).
    last: Vec<u32>,
}

impl RowChains {
    /// `rows` rows, each in no chain.
    pub fn new(rows: usize) -> Self {
        Self {
            prev: vec![NONE; rows],
            last: (0..rows as u32).collect(),
        }
    }

    /// Make `chain` (rows in step order) one chain.
    ///
    /// # Panics
    ///
    /// If a row is out of range or already in a chain: the chains are the QP owner's layout,
    /// fixed when it is built.
    pub fn link(&mut self, chain: &[usize]) {
        let Some(&tail) = chain.last() else {
            return;
        };
        for (k, &r) in chain.iter().enumerate() {
            assert!(
                r < self.prev.len() && self.prev[r] == NONE && self.last[r] == r as u32,
                "row {r} is out of range or already in a chain"
            );
            if k > 0 {
                self.prev[r] = chain[k - 1] as u32;
            }
            self.last[r] = tail as u32;
        }
    }

    /// The number of rows.
    pub fn len(&self) -> usize {
        self.prev.len()
    }

    /// No rows.
    pub fn is_empty(&self) -> bool {
        self.prev.is_empty()
    }

    /// Where the previous working rows `working` go in the next problem ([the
    /// rule](self#the-rule)): `out[r]` holds the one or two rows that continue `working[r]`
    /// (`u32::MAX` for none). `count` is scratch of [`Self::len`] entries, all zero, and is
    /// left so.
    pub(crate) fn carry(&self, working: &[u32], count: &mut [u32], out: &mut Vec<[u32; 2]>) {
        debug_assert!(count.len() == self.len() && count.iter().all(|&c| c == 0));
        for &w in working {
            count[self.last[w as usize] as usize] += 1;
        }
        out.clear();
        for &w in working {
            let last = self.last[w as usize];
            let only_last = w == last && count[last as usize] == 1;
            out.push(match (only_last, w == last) {
                (true, _) => [w, NONE],
                (false, true) => [self.prev[w as usize], w],
                (false, false) => [self.prev[w as usize], NONE],
            });
        }
        for &w in working {
            count[self.last[w as usize] as usize] = 0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two chains of four rows (0–3 and 4–7) and a row in none (8).
    fn chains() -> RowChains {
        let mut c = RowChains::new(9);
        c.link(&[0, 1, 2, 3]);
        c.link(&[4, 5, 6, 7]);
        c
    }

    fn carried(c: &RowChains, working: &[u32]) -> Vec<[u32; 2]> {
        let mut count = vec![0; c.len()];
        let mut out = Vec::new();
        c.carry(working, &mut count, &mut out);
        assert!(count.iter().all(|&n| n == 0), "the scratch is left zeroed");
        out
    }

    #[test]
    fn an_interval_moves_down_its_chain() {
        let c = chains();
        // Steps 1 and 2 of the first chain: steps 0 and 1 one period later.
        assert_eq!(carried(&c, &[1, 2]), vec![[0, NONE], [1, NONE]]);
        // The first step's row has passed.
        assert_eq!(carried(&c, &[0]), vec![[NONE, NONE]]);
    }

    #[test]
    fn an_interval_reaching_the_end_goes_on_beyond_it() {
        let c = chains();
        assert_eq!(carried(&c, &[6, 7]), vec![[5, NONE], [6, 7]]);
        // The whole horizon stays the whole horizon.
        assert_eq!(
            carried(&c, &[0, 1, 2, 3]),
            vec![[NONE, NONE], [0, NONE], [1, NONE], [2, 3]]
        );
    }

    #[test]
    fn a_terminal_row_alone_and_a_row_in_no_chain_stay() {
        let c = chains();
        assert_eq!(
            carried(&c, &[3, 8, 5]),
            vec![[3, NONE], [8, NONE], [4, NONE]]
        );
    }

    #[test]
    #[should_panic(expected = "already in a chain")]
    fn a_row_in_two_chains_is_refused() {
        let mut c = chains();
        c.link(&[8, 3]);
    }
}

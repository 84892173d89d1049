//! Where each constraint group sits in the rows of the condensed QP.

use crate::qp::{ColumnPattern, RowChains};

/// Row offsets of each constraint group of one servicer's QP (`N_p` = horizon), in the order
/// of the table in the [module docs](super):
///
/// | group | rows | soft |
/// |---|---|---|
/// | body force at the start of hold interval k = 0 … N−1 | 3 N | hard |
/// | body torque at the start of interval k | 3 N | hard |
/// | body force at the end of interval k | 3 N | soft |
/// | body torque at the end of interval k | 3 N | soft |
/// | LVLH velocity, k = 1 … N | 3 N | soft |
/// | body rate, k = 1 … N | 3 N | soft |
/// | target keep-out, k = 1 … N | N | soft |
/// | servicer keep-out, per neighbour slot | N each | soft |
/// | obstacle keep-out, per obstacle | N each | soft |
/// | approach corridor, per face of its pyramid (with a corridor) | N each | soft |
/// | braking at k = N, per obstacle (when on) | 1 each | soft |
///
/// The MPC, the scenario validation (to bound memory) and the benchmark all count rows
/// with this one type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MpcLayout {
    /// First body-force row.
    pub force: usize,
    /// First body-torque row.
    pub torque: usize,
    /// First end-of-hold body-force row.
    pub force_end: usize,
    /// First end-of-hold body-torque row.
    pub torque_end: usize,
    /// First velocity row.
    pub velocity: usize,
    /// First body-rate row.
    pub angular_velocity: usize,
    /// First target keep-out row.
    pub target: usize,
    /// First servicer keep-out row (neighbour slot `j` at `servicer + j N`).
    pub servicer: usize,
    /// First obstacle row (obstacle `o` at `obstacle + o N`).
    pub obstacle: usize,
    /// First corridor row (face `f` at `corridor + f N`).
    pub corridor: usize,
    /// Faces of the corridor's pyramid (0: no corridor).
    pub corridor_faces: usize,
    /// First braking row (obstacle `o` at `braking + o`).
    pub braking: usize,
    /// Braking rows (0: off).
    pub braking_rows: usize,
    neighbours: usize,
    obstacles: usize,
    /// Number of rows `m`.
    pub rows: usize,
    /// Number of variables `n = 6 N`.
    pub variables: usize,
}

impl MpcLayout {
    /// The layout for a horizon of `horizon` steps, `neighbours` neighbour slots and
    /// `obstacles` obstacles.
    pub const fn new(horizon: usize, neighbours: usize, obstacles: usize) -> Self {
        let n = horizon;
        let force = 0;
        let torque = force + 3 * n;
        let force_end = torque + 3 * n;
        let torque_end = force_end + 3 * n;
        let velocity = torque_end + 3 * n;
        let angular_velocity = velocity + 3 * n;
        let target = angular_velocity + 3 * n;
        let servicer = target + n;
        let obstacle = servicer + neighbours * n;
        let corridor = obstacle + obstacles * n;
        let rows = corridor;
        Self {
            force,
            torque,
            force_end,
            torque_end,
            velocity,
            angular_velocity,
            target,
            servicer,
            obstacle,
            corridor,
            corridor_faces: 0,
            braking: rows,
            braking_rows: 0,
            neighbours,
            obstacles,
            rows,
            variables: 6 * n,
        }
    }

    /// The same layout with the rows of an approach corridor of `faces` faces.
    pub const fn with_corridor(mut self, faces: usize) -> Self {
        self.corridor_faces = faces;
        self.braking = self.corridor + faces * (self.variables / 6);
        self.rows = self.braking + self.braking_rows;
        self
    }

    /// The same layout with (or without) the braking rows.
    pub const fn with_braking(mut self, on: bool) -> Self {
        self.braking_rows = if on { self.obstacles } else { 0 };
        self.rows = self.braking + self.braking_rows;
        self
    }

    /// The step `k` of the predicted state that row `row` bounds, whether that row is
    /// rotational (body torque and body rate: it reads `[Δφ, Δω]` and the `Δβ` columns)
    /// rather than translational, and whether it is an input row (which also reads the
    /// correction of its hold interval `k`, directly).
    fn row_kind(&self, row: usize) -> (usize, bool, Option<usize>) {
        let n = self.variables / 6;
        if row < self.velocity {
            // Force and torque at the start of hold interval k, then at its end: 3N rows each.
            let (g, k) = (
                (row - self.force) / (3 * n),
                (row - self.force) % (3 * n) / 3,
            );
            (k + g / 2, g % 2 == 1, Some(k))
        } else if row < self.target {
            // Velocity, then body rate, at step k = 1 … N: 3N rows each.
            let g = (row - self.velocity) / (3 * n);
            ((row - self.velocity) % (3 * n) / 3 + 1, g == 1, None)
        } else if row < self.braking {
            // Target, neighbour, obstacle and corridor keep-outs: N rows each, k = 1 … N.
            ((row - self.target) % n + 1, false, None)
        } else {
            (n, false, None)
        }
    }

    /// Each constraint's rows over the horizon as one chain ([`RowChains`]): per axis, the
    /// input, velocity and body-rate rows of steps `0 … N − 1`; the target, neighbour,
    /// obstacle and corridor-face rows of each step. The braking rows (the horizon's end
    /// only) are in none.
    pub fn row_chains(&self) -> RowChains {
        let n = self.variables / 6;
        let mut chains = RowChains::new(self.rows);
        let mut chain: Vec<usize> = Vec::with_capacity(n);
        for group in 0..6 {
            for a in 0..3 {
                chain.clear();
                chain.extend((0..n).map(|k| self.force + group * 3 * n + 3 * k + a));
                chains.link(&chain);
            }
        }
        let singles = 1 + self.neighbours + self.obstacles + self.corridor_faces;
        for g in 0..singles {
            chain.clear();
            chain.extend((0..n).map(|k| self.target + g * n + k));
            chains.link(&chain);
        }
        chains
    }

    /// The entries of `A` that the condensed MPC may write (every other entry stays zero):
    /// a row of the state at step `k` reads the blocks `j < k` of the corrections `U_j`
    /// (through `Γ_k`), an input row of hold interval `k` also block `k` (directly), and
    /// either kind only the three columns of its subsystem in each block (`Δα` for the
    /// translational rows, `Δβ` for the rotational ones): the error model is block-diagonal.
    pub fn pattern(&self) -> ColumnPattern {
        ColumnPattern::from_fn(self.rows, self.variables, |row, col| {
            let (k, rotational, direct) = self.row_kind(row);
            let (j, rot_col) = (col / 6, col % 6 >= 3);
            rot_col == rotational && (j < k || direct == Some(j))
        })
    }

    /// Matrix entries of the condensed QP: the constraint matrix (`m × n`), the condensed
    /// prediction `Γ` (`12 N × n`) and the Hessian (`n × n`).
    pub const fn matrix_entries(&self) -> usize {
        let n = self.variables;
        self.rows * n + 2 * n * n + n * n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_tile_the_rows_in_order() {
        let l = MpcLayout::new(11, 2, 3);
        let starts = [
            l.force,
            l.torque,
            l.force_end,
            l.torque_end,
            l.velocity,
            l.angular_velocity,
            l.target,
            l.servicer,
            l.obstacle,
            l.rows,
        ];
        let sizes = [33, 33, 33, 33, 33, 33, 11, 22, 33];
        for (k, size) in sizes.iter().enumerate() {
            assert_eq!(starts[k + 1] - starts[k], *size, "group {k}");
        }
        assert_eq!(l.rows, 264, "the paper's QP has 264 rows");
        assert_eq!(l.variables, 66);
    }

    /// The pattern's size in closed form, for horizon `N`: an input row of hold interval `k`
    /// reads `k + 1` blocks, any other row of step `k` reads `k` blocks, three columns each;
    /// summed over `k`, `3 · 3 · N(N+1)/2` per input or vector group of `3N` rows and
    /// `3 · N(N+1)/2` per group of `N` rows.
    #[test]
    fn pattern_has_the_closed_form_size() {
        for (n, nb, ob, faces, braking) in [(11, 2, 3, 0, false), (7, 5, 1, 6, true)] {
            let l = MpcLayout::new(n, nb, ob)
                .with_corridor(faces)
                .with_braking(braking);
            let tri = n * (n + 1) / 2;
            let groups_of_n = 1 + nb + ob + faces;
            let braking_rows = if braking { ob * 3 * n } else { 0 };
            let want = 4 * 9 * tri + 2 * 9 * tri + groups_of_n * 3 * tri + braking_rows;
            let p = l.pattern();
            assert_eq!(p.nonzeros(), want, "N {n}");
            // A force row of interval 0 reads only U₀'s force columns.
            assert!((0..3).all(|c| p.contains(l.force, c)));
            assert!((3..l.variables).all(|c| !p.contains(l.force, c)));
            // A body-rate row of step N reads the torque columns of every block.
            let last = l.angular_velocity + 3 * (n - 1);
            assert!((0..l.variables).all(|c| p.contains(last, c) == (c % 6 >= 3)));
        }
    }
}

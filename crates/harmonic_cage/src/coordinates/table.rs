//! The weights table of a grid solve: one row of cage-vertex weights per valued grid node.
//!
//! # Layout, and why
//! The columns are stored in blocks of [`LANES`] (the last block holds what is left), each block
//! row after row: `[block][row][lane]`. That is the multigrid solver's own vector layout, four
//! cage vertices side by side, so it solves each block *in the table*, with no solution vector of
//! its own to copy from (at 1024 x 1024 that vector is 12 MiB a thread). The columns may be
//! stored in any order (`order`: the multigrid solver puts the vertices it derives last); every
//! method here speaks in the caller's vertex numbering.
//!
//! The multigrid solve reads a zero at row `unknowns` (its absent-neighbour index), so the table
//! always has a row past the unknowns: the first boundary node's, filled after the solve, or a
//! spare.

use std::ops::Range;

use crate::error::SolveError;

/// How many cage vertices one thread solves side by side: every stencil pass reads the
/// hierarchy's arrays once for all of them, and the lanes fill the vector unit. Measured at
/// 1024 x 1024: 4 lanes are 1.4-2x faster than 1 and faster than 8. The weights table stores
/// its columns in blocks of as many, so a block is solved where it is kept.
pub(crate) const LANES: usize = 4;

/// One row of weights per valued node, columns in blocks of [`LANES`] (see the module docs).
#[derive(Debug, Clone)]
pub(crate) struct WeightTable {
    rows: usize,
    /// Stored column `s` holds cage vertex `order[s]`.
    order: Vec<usize>,
    /// Cage vertex `v` is stored in column `position[v]`.
    position: Vec<usize>,
    data: Vec<f64>,
}

impl WeightTable {
    /// `rows` rows of zeros, cage vertex `order[s]` stored in column `s` (`order` is a
    /// permutation of `0..n`). Refuses with a typed error when the memory cannot be reserved.
    pub fn zeros(rows: usize, order: Vec<usize>) -> Result<Self, SolveError> {
        let mut position = vec![0; order.len()];
        for (s, &v) in order.iter().enumerate() {
            position[v] = s;
        }
        let len = rows * order.len();
        let mut data = Vec::new();
        data.try_reserve_exact(len)
            .map_err(|e| SolveError::Factorisation(format!("weights table: {e}")))?;
        data.resize(len, 0.0);
        Ok(Self {
            rows,
            order,
            position,
            data,
        })
    }

    /// Cage vertices (the row length).
    pub fn vertices(&self) -> usize {
        self.order.len()
    }

    /// The cage vertex stored in column `s`.
    pub fn vertex(&self, s: usize) -> usize {
        self.order[s]
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        std::mem::size_of_val(&self.data[..])
    }

    /// The blocks: each one's first stored column and width.
    fn blocks(&self) -> impl Iterator<Item = (usize, usize)> + use<> {
        let n = self.vertices();
        (0..n)
            .step_by(LANES)
            .map(move |first| (first, LANES.min(n - first)))
    }

    /// Where stored column `s` of `row` is.
    #[inline]
    fn index(&self, row: usize, s: usize) -> usize {
        let first = s - s % LANES;
        let width = LANES.min(self.vertices() - first);
        first * self.rows + row * width + s % LANES
    }

    /// The weight of cage vertex `vertex` in `row`.
    pub fn get(&self, row: usize, vertex: usize) -> f64 {
        self.data[self.index(row, self.position[vertex])]
    }

    /// Sets the weight of cage vertex `vertex` in `row`.
    pub fn set(&mut self, row: usize, vertex: usize, value: f64) {
        let at = self.index(row, self.position[vertex]);
        self.data[at] = value;
    }

    /// Sets `row` to `values` (vertex order).
    pub fn set_row(&mut self, row: usize, values: &[f64]) {
        for (v, &value) in values.iter().enumerate() {
            self.set(row, v, value);
        }
    }

    /// `out += f * row` (`out` in vertex order).
    pub fn add_row(&self, row: usize, f: f64, out: &mut [f64]) {
        for (first, width) in self.blocks() {
            let start = first * self.rows + row * width;
            for (k, w) in self.data[start..start + width].iter().enumerate() {
                out[self.order[first + k]] += f * w;
            }
        }
    }

    /// Row `row` into `out` (vertex order).
    pub fn row(&self, row: usize, out: &mut [f64]) {
        out.fill(0.0);
        self.add_row(row, 1.0, out);
    }

    /// Calls `f(row, weights)` for every row in `rows` with that row's weights in vertex order,
    /// and stores what `f` leaves there.
    pub fn map_rows(&mut self, rows: Range<usize>, mut f: impl FnMut(usize, &mut [f64])) {
        let mut values = vec![0.0; self.vertices()];
        for row in rows {
            self.row(row, &mut values);
            f(row, &mut values);
            self.set_row(row, &values);
        }
    }

    /// The first `len` rows of every full-width block as lane vectors (`None` for a last block
    /// narrower than [`LANES`]), for solvers that work a block at a time; block `k` holds stored
    /// columns `k * LANES ..`.
    pub fn lane_blocks_mut(&mut self, len: usize) -> Vec<Option<&mut [[f64; LANES]]>> {
        let rows = self.rows;
        let widths: Vec<usize> = self.blocks().map(|(_, width)| width).collect();
        let mut rest = &mut self.data[..];
        let mut blocks = Vec::with_capacity(widths.len());
        for width in widths {
            let (block, tail) = rest.split_at_mut(rows * width);
            rest = tail;
            blocks.push((width == LANES).then(|| &mut block.as_chunks_mut::<LANES>().0[..len]));
        }
        blocks
    }

    /// Fills the first rows with the columns of `x` (one row per unknown, one column per cage
    /// vertex in vertex order), a block of columns at a time: every block row is written once,
    /// reading `LANES` column streams side by side.
    pub fn fill_from_columns(&mut self, x: &faer::Mat<f64>) {
        let blocks: Vec<(usize, usize)> = self.blocks().collect();
        for (first, width) in blocks {
            let columns: Vec<&[f64]> = (first..first + width)
                .map(|s| x.col_as_slice(self.order[s]))
                .collect();
            let start = first * self.rows;
            let block = &mut self.data[start..start + x.nrows() * width];
            for (row, values) in block.chunks_exact_mut(width).enumerate() {
                for (value, column) in values.iter_mut().zip(&columns) {
                    *value = column[row];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_read_back_in_vertex_order_whatever_the_stored_order() {
        // Six vertices: a full block and one of two; stored in a shuffled order.
        let order = vec![4, 0, 5, 2, 1, 3];
        let mut table = WeightTable::zeros(3, order).unwrap();
        table.map_rows(0..3, |row, w| {
            for (v, w) in w.iter_mut().enumerate() {
                *w = (10 * row + v) as f64;
            }
        });
        let mut out = vec![0.0; 6];
        for row in 0..3 {
            table.row(row, &mut out);
            let expected: Vec<f64> = (0..6).map(|v| (10 * row + v) as f64).collect();
            assert_eq!(out, expected);
            for v in 0..6 {
                assert_eq!(table.get(row, v), (10 * row + v) as f64);
            }
        }
        // The full block is stored columns 0..4 (vertices 4, 0, 5, 2), lane by lane; the
        // narrower last block has no lane view.
        let mut blocks = table.lane_blocks_mut(2);
        assert_eq!(
            blocks[0].as_deref(),
            Some(&[[4.0, 0.0, 5.0, 2.0], [14.0, 10.0, 15.0, 12.0]][..])
        );
        assert!(blocks[1].is_none());
        blocks[0].as_mut().unwrap()[1][2] = -1.0;
        assert_eq!(table.get(1, 5), -1.0);
    }

    #[test]
    fn columns_fill_in_vertex_order() {
        let x = faer::Mat::from_fn(2, 5, |r, c| (10 * r + c) as f64);
        let mut table = WeightTable::zeros(3, vec![0, 1, 2, 3, 4]).unwrap();
        table.fill_from_columns(&x);
        let mut out = vec![0.0; 5];
        table.row(1, &mut out);
        assert_eq!(out, [10.0, 11.0, 12.0, 13.0, 14.0]);
        table.row(2, &mut out);
        assert_eq!(out, [0.0; 5], "rows past the solution stay zero");
    }
}

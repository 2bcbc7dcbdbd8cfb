//! Labelling the grid: which nodes and cells are inside the cage, outside it, or on its boundary.
//!
//! Nodes are labelled by a scanline parity test along each grid row, using the same crossing lists
//! the solver uses for its cut distances, so "inside" and "has a boundary crossing towards an
//! outside neighbour" can never disagree. Nodes within a hair (`1e-9` cell) of the boundary are
//! labelled boundary and take the boundary values. Nothing here recurses: a 4096 x 4096 grid needs
//! no stack.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::cage::{Cage, closest_on_segment, point_on_edge};
use crate::grid::Grid;

/// What a node or a cell is, relative to the cage.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Label {
    /// Outside the cage.
    Exterior,
    /// On the cage boundary (a node), or touched by a cage edge (a cell).
    Boundary,
    /// Strictly inside the cage: an unknown of the solve (a node), or a cell no edge touches.
    Interior,
}

/// Fraction of a cell within which a node counts as lying on the boundary.
pub(crate) const SNAP: f64 = 1e-9;

/// Where one cage edge crosses one grid line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Crossing {
    /// Coordinate along the line (x for a row, y for a column).
    pub along: f64,
    /// The cage edge.
    pub edge: u32,
    /// Parameter along the edge.
    pub t: f64,
    /// Whether this crossing counts for the half-open parity rule.
    pub parity: bool,
}

/// The crossings of every grid line, sorted along each line.
#[derive(Debug, Clone, Default)]
pub(crate) struct LineCrossings {
    offsets: Vec<usize>,
    items: Vec<Crossing>,
}

impl LineCrossings {
    /// Crossings of line `k`, sorted by `along`.
    pub fn line(&self, k: usize) -> &[Crossing] {
        &self.items[self.offsets[k]..self.offsets[k + 1]]
    }

    /// The first crossing strictly after `from` and at most at `to`, on line `k`.
    pub fn first_after(&self, k: usize, from: f64, to: f64) -> Option<Crossing> {
        let line = self.line(k);
        let start = line.partition_point(|c| c.along <= from);
        line.get(start).copied().filter(|c| c.along <= to)
    }

    /// The last crossing at least at `to` and strictly before `from`, on line `k`.
    pub fn last_before(&self, k: usize, from: f64, to: f64) -> Option<Crossing> {
        let line = self.line(k);
        let end = line.partition_point(|c| c.along < from);
        end.checked_sub(1)
            .map(|i| line[i])
            .filter(|c| c.along >= to)
    }

    /// Builds the crossing lists of `lines` parallel lines at `origin + k * spacing` (measured on
    /// the axis `across`), for the edges of `cage`. Edges parallel to the lines are skipped: their
    /// nodes are caught as boundary nodes by distance.
    fn build(cage: &Cage, lines: usize, origin: f64, spacing: f64, across: usize) -> Self {
        let along = 1 - across;
        let mut per_line: Vec<Vec<Crossing>> = vec![Vec::new(); lines];
        for (edge, a, b) in cage.edges() {
            let (ya, yb) = (a[across], b[across]);
            if ya == yb {
                continue;
            }
            let (lo, hi) = (ya.min(yb), ya.max(yb));
            // One line more on each side than the division says, and the exact test below
            // decides: `lo / spacing` can round past a line whose `origin + k * spacing` is `lo`
            // exactly (a cage vertex on a grid line), and dropping that line from one of the
            // vertex's two edges but not the other flips the parity of the whole row.
            let first = (((lo - origin) / spacing).ceil() - 1.0).max(0.0) as usize;
            let last =
                ((((hi - origin) / spacing).floor() + 1.0).max(-1.0) as i64).min(lines as i64 - 1);
            for k in first as i64..=last {
                let y = origin + k as f64 * spacing;
                if y < lo || y > hi {
                    continue;
                }
                let t = if y == ya {
                    0.0
                } else if y == yb {
                    1.0
                } else {
                    (y - ya) / (yb - ya)
                };
                per_line[k as usize].push(Crossing {
                    along: point_on_edge(a, b, t)[along],
                    edge: edge as u32,
                    t,
                    parity: (ya > y) != (yb > y),
                });
            }
        }
        let mut offsets = Vec::with_capacity(lines + 1);
        let mut items = Vec::new();
        offsets.push(0);
        for mut line in per_line {
            line.sort_by(|p, q| p.along.total_cmp(&q.along));
            items.extend(line);
            offsets.push(items.len());
        }
        Self { offsets, items }
    }
}

/// Labels of every node and cell of a grid, for one cage.
#[derive(Debug, Clone)]
pub struct Labels {
    grid: Grid,
    nodes: Vec<Label>,
    cells: Vec<Label>,
    interior_nodes: usize,
    pub(crate) rows: LineCrossings,
    pub(crate) columns: LineCrossings,
}

impl Labels {
    /// Labels `grid` for `cage`. The grid must cover the cage ([`Grid::check_covers`]).
    pub fn new(cage: &Cage, grid: &Grid) -> Self {
        let rows = LineCrossings::build(cage, grid.nodes_y(), grid.origin.y, grid.spacing, 1);
        let columns = LineCrossings::build(cage, grid.nodes_x(), grid.origin.x, grid.spacing, 0);
        let mut nodes = vec![Label::Exterior; grid.node_count()];
        for j in 0..grid.nodes_y() {
            let line = rows.line(j);
            // Parity of the crossings to the right of the node decides inside.
            let mut right = line.iter().filter(|c| c.parity).count();
            let mut k = 0;
            for i in 0..grid.nodes_x() {
                let x = grid.x(i);
                while k < line.len() && line[k].along <= x {
                    right -= line[k].parity as usize;
                    k += 1;
                }
                if right % 2 == 1 {
                    nodes[grid.node_index(i, j)] = Label::Interior;
                }
            }
        }
        let snap = SNAP * grid.spacing;
        let mut cells = vec![Label::Exterior; grid.cell_count()];
        for (_, a, b) in cage.edges() {
            for_each_cell_touching(grid, a, b, |ci, cj| {
                cells[cj * grid.cells_x as usize + ci] = Label::Boundary;
                for (i, j) in [(ci, cj), (ci + 1, cj), (ci, cj + 1), (ci + 1, cj + 1)] {
                    let p = grid.node_position(i, j);
                    if p.distance(closest_on_segment(p, a, b).1) <= snap {
                        nodes[grid.node_index(i, j)] = Label::Boundary;
                    }
                }
            });
        }
        for cj in 0..grid.cells_y as usize {
            for ci in 0..grid.cells_x as usize {
                let cell = &mut cells[cj * grid.cells_x as usize + ci];
                let corners = [(ci, cj), (ci + 1, cj), (ci, cj + 1), (ci + 1, cj + 1)]
                    .map(|(i, j)| nodes[grid.node_index(i, j)]);
                // Untouched cells are all-in or all-out; a boundary corner or mixed corners (an
                // edge through a corner, met only by rounding) make a boundary cell.
                if *cell != Label::Boundary {
                    *cell = if corners.iter().all(|l| *l == corners[0])
                        && corners[0] != Label::Boundary
                    {
                        corners[0]
                    } else {
                        Label::Boundary
                    };
                }
            }
        }
        let interior_nodes = nodes.iter().filter(|l| **l == Label::Interior).count();
        Self {
            grid: *grid,
            nodes,
            cells,
            interior_nodes,
            rows,
            columns,
        }
    }

    /// The grid these labels belong to.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Node labels, row-major (`Grid::node_index`).
    pub fn nodes(&self) -> &[Label] {
        &self.nodes
    }

    /// Label of node `(i, j)`.
    pub fn node(&self, i: usize, j: usize) -> Label {
        self.nodes[self.grid.node_index(i, j)]
    }

    /// Cell labels, row-major (`j * cells_x + i`).
    pub fn cells(&self) -> &[Label] {
        &self.cells
    }

    /// Label of cell `(i, j)`.
    pub fn cell(&self, i: usize, j: usize) -> Label {
        self.cells[j * self.grid.cells_x as usize + i]
    }

    /// Number of interior nodes: the unknowns of the solve.
    pub fn interior_nodes(&self) -> usize {
        self.interior_nodes
    }
}

/// Calls `f(i, j)` for every cell whose closed square the segment `a-b` touches, strip by strip
/// along x. Cells are visited at most a few times each; callers only mark them.
pub(crate) fn for_each_cell_touching(
    grid: &Grid,
    a: DVec2,
    b: DVec2,
    mut f: impl FnMut(usize, usize),
) {
    let ua = (a - grid.origin) / grid.spacing;
    let ub = (b - grid.origin) / grid.spacing;
    let (lo, hi) = if ua.x <= ub.x { (ua, ub) } else { (ub, ua) };
    let max_i = grid.cells_x as i64 - 1;
    let max_j = grid.cells_y as i64 - 1;
    let first = (lo.x.floor() as i64 - 1).max(0);
    let last = (hi.x.floor() as i64).min(max_i);
    for i in first..=last {
        let (x0, x1) = ((i as f64).max(lo.x), ((i + 1) as f64).min(hi.x));
        if x0 > x1 {
            continue;
        }
        let y_at = |x: f64| {
            if hi.x == lo.x {
                None
            } else {
                Some(lo.y + (x - lo.x) / (hi.x - lo.x) * (hi.y - lo.y))
            }
        };
        let (y0, y1) = match (y_at(x0), y_at(x1)) {
            (Some(p), Some(q)) => (p.min(q), p.max(q)),
            _ => (lo.y.min(hi.y), lo.y.max(hi.y)),
        };
        // A segment on a cell's side touches the cells on both sides of it.
        let j0 = ((y0.floor() as i64) - i64::from(y0 == y0.floor())).max(0);
        let j1 = (y1.floor() as i64).min(max_j);
        for j in j0..=j1 {
            f(i as usize, j as usize);
        }
    }
}

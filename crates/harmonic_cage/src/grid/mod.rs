//! The grid that covers the cage: square cells of side `spacing`, nodes at the cell corners.
//!
//! Node `(i, j)` sits at `origin + (i, j) * spacing` for `i in 0..=cells_x`, `j in 0..=cells_y`;
//! `origin` is the lower-left corner (y up). Cell `(i, j)` has node `(i, j)` as its lower-left corner.

pub(crate) mod labels;

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::cage::Cage;
use crate::error::{SettingsError, human_bytes};

/// "No unknown here" (or "no row here") in the maps from grid nodes to the solve's unknowns and
/// to the weights table's rows, and in neighbour lists.
pub(crate) const NONE: u32 = u32::MAX;

/// How fine a grid to fit around a cage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub enum Resolution {
    /// The prototype's way: `2^s` cells in all, the longer side getting `2^ceil(s/2)` of them.
    Exponent(u32),
    /// This many cells along the longer side of the cage's bounding box (margin included).
    CellsOnLongerSide(u32),
    /// 128 cells on the longer side: a fine default for game characters.
    #[default]
    Default,
}

impl Resolution {
    fn cells_on_longer_side(self) -> Result<(u64, Option<u64>), SettingsError> {
        match self {
            Resolution::Exponent(s) => {
                if s < 4 {
                    return Err(SettingsError::TooSmall {
                        name: "s",
                        min: 4,
                        value: s as u64,
                    });
                }
                let long = 1u64.checked_shl(s.div_ceil(2)).unwrap_or(u64::MAX);
                let short = 1u64.checked_shl(s / 2).unwrap_or(u64::MAX);
                Ok((long, Some(short)))
            }
            Resolution::CellsOnLongerSide(n) => {
                if n < 4 {
                    return Err(SettingsError::TooSmall {
                        name: "cells",
                        min: 4,
                        value: n as u64,
                    });
                }
                Ok((n as u64, None))
            }
            Resolution::Default => Ok((128, None)),
        }
    }
}

/// A uniform grid of square cells.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    /// Lower-left corner (node `(0, 0)`).
    pub origin: DVec2,
    /// Side of a cell.
    pub spacing: f64,
    /// Cells along x.
    pub cells_x: u32,
    /// Cells along y.
    pub cells_y: u32,
}

/// Default memory budget for a solve: 1 GiB, what one rig's bind may take on a player's machine
/// (the default character's solve at 128 cells takes about 5 MiB; 2048 cells with multigrid,
/// far past what a game character needs, 340 MiB). Tools that solve offline may raise it.
pub const DEFAULT_MEMORY_BUDGET: u64 = 1 << 30;

impl Grid {
    /// A grid given explicitly. Fails on a spacing that is not positive and finite, a non-finite
    /// origin, or fewer than 2 cells along a side.
    pub fn new(
        origin: DVec2,
        spacing: f64,
        cells_x: u32,
        cells_y: u32,
    ) -> Result<Self, SettingsError> {
        if !(spacing.is_finite() && spacing > 0.0) {
            return Err(SettingsError::NotPositiveFinite {
                name: "spacing",
                value: spacing,
            });
        }
        for (name, value) in [("origin.x", origin.x), ("origin.y", origin.y)] {
            if !value.is_finite() {
                return Err(SettingsError::NotPositiveFinite { name, value });
            }
        }
        for (name, value) in [("cells_x", cells_x), ("cells_y", cells_y)] {
            if value < 2 {
                return Err(SettingsError::TooSmall {
                    name,
                    min: 2,
                    value: value as u64,
                });
            }
        }
        Ok(Self {
            origin,
            spacing,
            cells_x,
            cells_y,
        })
    }

    /// The prototype's framing: the corner of cell (row 0, col 0) at `top_left`, rows growing down.
    pub fn from_top_left(
        top_left: DVec2,
        spacing: f64,
        cells_x: u32,
        cells_y: u32,
    ) -> Result<Self, SettingsError> {
        Self::new(
            DVec2::new(top_left.x, top_left.y - spacing * cells_y as f64),
            spacing,
            cells_x,
            cells_y,
        )
    }

    /// A grid around `cage` at the given resolution, with at least one cell of margin on each side
    /// and the cage centred. Refuses grids whose nodes alone would take more than
    /// `memory_budget` bytes (their labels alone); each solver prices its own solve when it runs
    /// (`crate::solve::cost`), and [`crate::BindSettings::estimate`] says what that will be.
    pub fn fit(
        cage: &Cage,
        resolution: Resolution,
        memory_budget: u64,
    ) -> Result<Self, SettingsError> {
        let (min, max) = cage.bounds();
        let extent = max - min;
        let (long, short) = resolution.cells_on_longer_side()?;
        let x_is_long = extent.x >= extent.y;
        let (long_extent, short_extent) = if x_is_long {
            (extent.x, extent.y)
        } else {
            (extent.y, extent.x)
        };
        // Two cells of margin in all along each side keep every cage vertex strictly inside.
        let mut spacing = long_extent / (long as f64 - 2.0);
        let short = match short {
            Some(short) => {
                spacing = spacing.max(short_extent / (short as f64 - 2.0));
                short
            }
            None => ((short_extent / spacing).ceil() as u64 + 2).max(2),
        };
        let (cells_x, cells_y) = if x_is_long {
            (long, short)
        } else {
            (short, long)
        };
        check_fits(cells_x, cells_y, cage.len(), memory_budget)?;
        let size = DVec2::new(cells_x as f64, cells_y as f64) * spacing;
        let origin = (min + max) * 0.5 - size * 0.5;
        Self::new(origin, spacing, cells_x as u32, cells_y as u32)
    }

    /// Nodes along x (`cells_x + 1`).
    pub fn nodes_x(&self) -> usize {
        self.cells_x as usize + 1
    }

    /// Nodes along y (`cells_y + 1`).
    pub fn nodes_y(&self) -> usize {
        self.cells_y as usize + 1
    }

    /// Total number of nodes.
    pub fn node_count(&self) -> usize {
        self.nodes_x() * self.nodes_y()
    }

    /// Total number of cells.
    pub fn cell_count(&self) -> usize {
        self.cells_x as usize * self.cells_y as usize
    }

    /// Row-major index of node `(i, j)`.
    pub fn node_index(&self, i: usize, j: usize) -> usize {
        j * self.nodes_x() + i
    }

    /// Position of node `(i, j)`.
    pub fn node_position(&self, i: usize, j: usize) -> DVec2 {
        self.origin + DVec2::new(i as f64, j as f64) * self.spacing
    }

    /// x of grid column `i`.
    pub fn x(&self, i: usize) -> f64 {
        self.origin.x + i as f64 * self.spacing
    }

    /// y of grid row `j`.
    pub fn y(&self, j: usize) -> f64 {
        self.origin.y + j as f64 * self.spacing
    }

    /// Upper corner of the grid.
    pub fn max(&self) -> DVec2 {
        self.origin + DVec2::new(self.cells_x as f64, self.cells_y as f64) * self.spacing
    }

    /// The cell containing `p` (clamped to the grid), and `p`'s position inside it in `[0, 1]^2`.
    pub fn cell_of(&self, p: DVec2) -> ((usize, usize), DVec2) {
        let u = (p - self.origin) / self.spacing;
        let i = (u.x.floor().max(0.0) as usize).min(self.cells_x as usize - 1);
        let j = (u.y.floor().max(0.0) as usize).min(self.cells_y as usize - 1);
        ((i, j), u - DVec2::new(i as f64, j as f64))
    }

    /// Checks that every cage vertex lies strictly inside the grid, so border nodes are exterior.
    pub fn check_covers(&self, cage: &Cage) -> Result<(), SettingsError> {
        let max = self.max();
        for (vertex, v) in cage.vertices().iter().enumerate() {
            if !(v.x > self.origin.x && v.x < max.x && v.y > self.origin.y && v.y < max.y) {
                return Err(SettingsError::CageOutsideGrid {
                    vertex,
                    x: v.x,
                    y: v.y,
                });
            }
        }
        Ok(())
    }
}

/// The budget check of [`Grid::fit`]: a grid whose labels alone (two bytes per node, which every
/// grid solve allocates before anything else) are over the budget.
fn check_fits(
    cells_x: u64,
    cells_y: u64,
    vertices: usize,
    budget: u64,
) -> Result<(), SettingsError> {
    let nodes = (cells_x as u128 + 1).saturating_mul(cells_y as u128 + 1);
    check_needed(
        cells_x,
        cells_y,
        vertices,
        nodes.saturating_mul(2),
        budget,
        true,
    )
}

/// Refuses a solve that needs more than `budget` bytes, saying how much it would need (`at
/// least`: a lower bound).
fn check_needed(
    cells_x: u64,
    cells_y: u64,
    vertices: usize,
    needed: u128,
    budget: u64,
    at_least: bool,
) -> Result<(), SettingsError> {
    if needed > budget as u128 {
        return Err(SettingsError::OverMemoryBudget {
            cells_x,
            cells_y,
            vertices,
            needed_bytes: needed,
            needed_human: human_bytes(needed),
            budget_bytes: budget,
            at_least,
        });
    }
    Ok(())
}

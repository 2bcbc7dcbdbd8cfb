//! Typed errors. Every error names what is wrong and where (vertex or edge index, setting name), so a
//! caller can point the user at the offending input instead of printing "invalid cage".

use glam::DVec2;
use thiserror::Error;

/// Why a polygon is not a usable cage.
///
/// Vertex and edge indices are the caller's own: edge `i` joins vertex `i` to vertex `(i + 1) % n`.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum CageError {
    /// A cage needs at least three vertices to enclose anything.
    #[error("a cage needs at least 3 vertices, got {count}")]
    TooFewVertices {
        /// How many vertices were given.
        count: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("cage vertex {vertex} has a non-finite coordinate ({x}, {y})")]
    NonFinite {
        /// Index of the offending vertex.
        vertex: usize,
        /// Its x coordinate as given.
        x: f64,
        /// Its y coordinate as given.
        y: f64,
    },
    /// Two consecutive vertices coincide, so edge `vertex` has zero length.
    #[error(
        "cage vertices {vertex} and {next} coincide at ({x}, {y}): edge {vertex} has zero length"
    )]
    RepeatedVertex {
        /// Index of the first of the two equal vertices.
        vertex: usize,
        /// Index of the second one (`(vertex + 1) % n`).
        next: usize,
        /// Their common x coordinate.
        x: f64,
        /// Their common y coordinate.
        y: f64,
    },
    /// All vertices are (nearly) collinear: the cage encloses no area.
    #[error("the cage encloses zero area (signed area {area})")]
    ZeroArea {
        /// The signed area that was computed.
        area: f64,
    },
    /// Two edges cross or touch where they should not.
    #[error(
        "the cage intersects itself: edge {first} ({first}-{first_end}) meets edge {second} ({second}-{second_end}) near ({x}, {y})"
    )]
    SelfIntersection {
        /// The lower edge index.
        first: usize,
        /// End vertex of the first edge.
        first_end: usize,
        /// The higher edge index.
        second: usize,
        /// End vertex of the second edge.
        second_end: usize,
        /// A point where they meet.
        x: f64,
        /// A point where they meet.
        y: f64,
    },
}

/// Why a grid or a solver setting was refused.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SettingsError {
    /// A number that must be positive and finite is not.
    #[error("setting `{name}` must be a positive finite number, got {value}")]
    NotPositiveFinite {
        /// The setting's name.
        name: &'static str,
        /// The value that was given.
        value: f64,
    },
    /// A grid needs at least two cells along each side.
    #[error("setting `{name}` must be at least {min}, got {value}")]
    TooSmall {
        /// The setting's name.
        name: &'static str,
        /// The smallest accepted value.
        min: u64,
        /// The value that was given.
        value: u64,
    },
    /// No grid node (or graded mesh point) lies strictly inside the cage: the settings' grid is
    /// too coarse for it. The same words as [`SolveError::NoInteriorNodes`], which the solve
    /// itself raises; this one is the check before it.
    #[error("no grid node lies inside the cage: use a finer grid (spacing {spacing})")]
    NoInteriorNodes {
        /// The grid spacing used.
        spacing: f64,
    },
    /// The grid would need more memory than the budget allows.
    #[error(
        "a grid of {cells_x} x {cells_y} cells for {vertices} cage vertices needs {} {needed_human} ({needed_bytes} bytes), over the memory budget of {} ({budget_bytes} bytes): lower `cells`, or raise the memory budget (`memory_budget` of `BindSettings` in code, of `CageLoaderSettings` in a Bevy game; `--memory-budget` on the command line)",
        if *at_least { "at least" } else { "about" },
        human_bytes(*budget_bytes as u128)
    )]
    OverMemoryBudget {
        /// Cells along x.
        cells_x: u64,
        /// Cells along y.
        cells_y: u64,
        /// Number of cage vertices (columns of weights).
        vertices: usize,
        /// Estimated bytes the solve would need.
        needed_bytes: u128,
        /// The same, readable.
        needed_human: String,
        /// The budget in force.
        budget_bytes: u64,
        /// Whether `needed_bytes` is only a lower bound: the grid or mesh was too large to count
        /// its unknowns within the budget, so counting stopped.
        at_least: bool,
    },
    /// The grid does not cover the cage: vertex `vertex` lies on or beyond the grid's border.
    #[error("cage vertex {vertex} at ({x}, {y}) is not strictly inside the grid")]
    CageOutsideGrid {
        /// Index of the first vertex found outside.
        vertex: usize,
        /// Its x coordinate.
        x: f64,
        /// Its y coordinate.
        y: f64,
    },
}

/// Why coordinates could not be computed at a point.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum LookupError {
    /// The query point is NaN or infinite.
    #[error("query point ({}, {}) is not finite", .point.x, .point.y)]
    NonFinitePoint {
        /// The point as given.
        point: DVec2,
    },
    /// The point is outside the cage and the caller's policy is [`crate::Outside::Error`].
    #[error("point ({}, {}) is outside the cage, {distance} from its boundary", .point.x, .point.y)]
    OutsideCage {
        /// The point as given.
        point: DVec2,
        /// Its distance to the cage boundary.
        distance: f64,
    },
    /// The coordinates have no value at this point (the prototype's exterior cells).
    #[error("no coordinates are defined at ({}, {})", .point.x, .point.y)]
    NoValueHere {
        /// The point as given.
        point: DVec2,
    },
    /// The output slice has the wrong length.
    #[error("output slice has length {got}, the cage has {expected} vertices")]
    WrongOutputLength {
        /// Number of cage vertices.
        expected: usize,
        /// Length of the slice given.
        got: usize,
    },
}

/// Why a solve failed.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SolveError {
    /// The settings were refused before any work started.
    #[error(transparent)]
    Settings(#[from] SettingsError),
    /// No grid node lies strictly inside the cage: the grid is too coarse for it.
    #[error("no grid node lies inside the cage: use a finer grid (spacing {spacing})")]
    NoInteriorNodes {
        /// The grid spacing used.
        spacing: f64,
    },
    /// The sparse factorisation failed (out of memory, or a matrix that is not positive definite,
    /// which would be a bug in the assembly).
    #[error("sparse factorisation failed: {0}")]
    Factorisation(String),
    /// The iteration stopped before reaching the requested residual.
    #[error(
        "the solve stopped at relative residual {residual:e} after {rounds} rounds, above the tolerance {tolerance:e}"
    )]
    NotConverged {
        /// Relative residual reached.
        residual: f64,
        /// Tolerance asked for.
        tolerance: f64,
        /// Rounds spent.
        rounds: usize,
    },
    /// The graded mesh could not follow the cage (points that rounding made coincide, or
    /// constraints that rounding made cross: a cage with edges far closer than its size).
    #[error("the graded mesh could not be built: {0}")]
    Mesh(String),
    /// The solve was asked to stop ([`Progress::cancel`](crate::Progress::cancel)) and did.
    #[error("the solve was cancelled")]
    Cancelled,
}

/// `1536` -> `"1.5 KiB"`: the sizes the budget errors print.
pub fn human_bytes(bytes: u128) -> String {
    const UNITS: [&str; 7] = ["B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut value = bytes as f64;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{bytes} B")
    } else {
        format!("{value:.1} {}", UNITS[unit])
    }
}

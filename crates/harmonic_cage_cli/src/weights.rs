//! `harmonic-cage weights`: coordinates at a list of points, written as CSV.

use std::io::Write;
use std::path::PathBuf;

use clap::{Args, ValueEnum};
use harmonic_cage::{
    Coordinates, GreenCoordinates, HarmonicSolver, HarmonicSolvers, MeanValueCoordinates, Outside,
    Resolution,
};

use crate::input::{InputError, budget_bytes, read_cage, read_points};

/// Which coordinates to compute.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// Harmonic coordinates (grid solve).
    Harmonic,
    /// Mean value coordinates (closed form).
    Mvc,
    /// Green coordinates: one column per vertex (phi), then one per edge (psi).
    Green,
}

/// Which grid solver computes harmonic coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SolverArg {
    /// On the uniform grid: Cholesky for small grids, multigrid for large ones.
    Auto,
    /// Sparse Cholesky: fastest up to about 512 x 512, about 7x the weights' memory.
    Cholesky,
    /// Multigrid V-cycles: peak memory about 1.4x the weights.
    Multigrid,
    /// Linear finite elements on a mesh graded toward the cage's corners: accurate where the
    /// uniform grid is not.
    Graded,
}

impl From<SolverArg> for HarmonicSolver {
    fn from(s: SolverArg) -> Self {
        match s {
            SolverArg::Auto => HarmonicSolver::Auto,
            SolverArg::Cholesky => HarmonicSolver::Cholesky,
            SolverArg::Multigrid => HarmonicSolver::Multigrid,
            SolverArg::Graded => HarmonicSolver::Graded,
        }
    }
}

/// What to do with points outside the cage.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum OutsideArg {
    /// Fail, naming the first point outside.
    Error,
    /// Use the closest boundary point's coordinates.
    Clamp,
    /// Extrapolate with mean value coordinates.
    Extrapolate,
}

impl From<OutsideArg> for Outside {
    fn from(o: OutsideArg) -> Self {
        match o {
            OutsideArg::Error => Outside::Error,
            OutsideArg::Clamp => Outside::Clamp,
            OutsideArg::Extrapolate => Outside::Extrapolate,
        }
    }
}

/// `weights` arguments.
#[derive(Debug, Args)]
pub struct WeightsArgs {
    /// A `.cage.ron` rig file, or a JSON file with a `"cage": [[x, y], ...]` key.
    pub cage: PathBuf,
    /// Points, one `x,y` per line (a header line is allowed).
    #[arg(long)]
    pub at: PathBuf,
    /// Which coordinates (default: the rig file's, else harmonic).
    #[arg(long, value_enum)]
    pub method: Option<MethodArg>,
    /// Grid cells along the cage's longer side (harmonic).
    #[arg(long, conflicts_with = "s")]
    pub cells: Option<u32>,
    /// The prototype's grid size: 2^S cells in all (harmonic).
    #[arg(long)]
    pub s: Option<u32>,
    /// Relative residual of the solve (harmonic).
    #[arg(long)]
    pub tolerance: Option<f64>,
    /// Solver (harmonic; default: the rig file's, else graded).
    #[arg(long, value_enum)]
    pub solver: Option<SolverArg>,
    /// Threads for the multigrid solver (the Cholesky solver runs on one).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Largest solve accepted, in MiB (default 1024, what a game's bind may take; the message of
    /// a refused solve says how much it needs).
    #[arg(long, value_name = "MIB")]
    pub memory_budget: Option<u64>,
    /// Points outside the cage.
    #[arg(long, value_enum, default_value = "error")]
    pub outside: OutsideArg,
    /// The CSV file to write: one row per point, one column per cage vertex.
    #[arg(long)]
    pub out: PathBuf,
    /// The part of a layered rig file whose cage the points are weighed in.
    #[arg(long, value_name = "NAME")]
    pub part: Option<String>,
}

pub fn run(args: WeightsArgs) -> Result<(), InputError> {
    let budget = budget_bytes(args.memory_budget);
    let input = read_cage(&args.cage, budget, args.part.as_deref())?;
    let points = read_points(&args.at)?;
    let from_file = input.rig.as_ref().map(|r| r.settings);
    let method = args.method.unwrap_or(match from_file.map(|s| s.method) {
        Some(harmonic_cage::Method::MeanValue) => MethodArg::Mvc,
        Some(harmonic_cage::Method::Green) => MethodArg::Green,
        _ => MethodArg::Harmonic,
    });
    let resolution = match (args.cells, args.s) {
        (Some(cells), _) => Resolution::CellsOnLongerSide(cells),
        (None, Some(s)) => Resolution::Exponent(s),
        _ => from_file.map_or(Resolution::Default, |s| s.resolution),
    };
    let tolerance = args
        .tolerance
        .unwrap_or(from_file.map_or(1e-10, |s| s.tolerance));
    let outside = Outside::from(args.outside);
    let cage = input.cage;
    let n = cage.len();
    let rows: Vec<Vec<f64>> = match method {
        MethodArg::Harmonic => {
            let solver = args
                .solver
                .map(HarmonicSolver::from)
                .or(from_file.map(|s| s.solver))
                .unwrap_or_default();
            let settings = harmonic_cage::BindSettings {
                resolution,
                memory_budget: budget,
                solver,
                ..Default::default()
            };
            let grid = settings.grid(&cage)?;
            let solvers = HarmonicSolvers::new(tolerance, budget, args.threads);
            let (coords, report, fallback) =
                solver.solve(&solvers, &cage, &grid, &harmonic_cage::Progress::new())?;
            if let Some(why) = fallback {
                eprintln!("harmonic: the multigrid solve failed ({why}); solved directly instead");
            }
            eprintln!(
                "harmonic ({}): {}x{} cells, {} interior nodes, {} iterations, residual {:.1e}, {:.3} s",
                report.solver,
                report.cells.0,
                report.cells.1,
                report.interior,
                report.rounds,
                report.residual,
                report.seconds
            );
            lookup(&coords, &points, outside)?
        }
        MethodArg::Mvc => lookup(&MeanValueCoordinates::new(cage.clone()), &points, outside)?,
        MethodArg::Green => {
            if outside != Outside::Error {
                return Err(
                    "--outside clamp and extrapolate are not available with --method green: \
                    Green coordinates are defined strictly inside the cage"
                        .into(),
                );
            }
            let green = GreenCoordinates::new(cage.clone());
            let tolerance = harmonic_cage::BOUNDARY_TOLERANCE * cage.diagonal();
            points
                .iter()
                .enumerate()
                .map(|(k, p)| match cage.locate(*p, tolerance) {
                    harmonic_cage::Location::Inside => {
                        let w = green.evaluate(*p);
                        Ok(w.phi.into_iter().chain(w.psi).collect())
                    }
                    _ => Err(format!(
                        "point {} ({}, {}) is not strictly inside the cage: Green coordinates are defined inside only",
                        k + 1,
                        p.x,
                        p.y
                    )),
                })
                .collect::<Result<_, _>>()?
        }
    };
    let file =
        std::fs::File::create(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    let mut out = std::io::BufWriter::new(file);
    for row in &rows {
        let line: Vec<String> = row.iter().map(|w| format!("{w:?}")).collect();
        writeln!(out, "{}", line.join(","))?;
    }
    out.flush()?;
    eprintln!(
        "wrote {} rows x {} columns to {}",
        rows.len(),
        rows.first().map_or(n, Vec::len),
        args.out.display()
    );
    Ok(())
}

/// Coordinates at every point; the first failure names the point (1-based, as in the file).
fn lookup(
    coords: &dyn Coordinates,
    points: &[glam::DVec2],
    outside: Outside,
) -> Result<Vec<Vec<f64>>, InputError> {
    let mut row = vec![0.0; coords.vertex_count()];
    points
        .iter()
        .enumerate()
        .map(|(k, p)| {
            coords
                .coordinates_at(*p, outside, &mut row)
                .map_err(|e| format!("point {} ({}, {}): {e}", k + 1, p.x, p.y))?;
            Ok(row.clone())
        })
        .collect()
}

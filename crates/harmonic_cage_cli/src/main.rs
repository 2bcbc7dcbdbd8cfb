//! `harmonic-cage`: the command-line tool of the harmonic_cage workspace, for the work done outside
//! the game: compute coordinates, bake rigs, check cage files, draw pictures, benchmark.
//!
//! ```text
//! harmonic-cage new ART.png --out RIG.cage.ron [--vertices N] [--margin PX] [--gap PX]
//!                   [--threshold A] [--scale S] [--preview PNG] [--force]
//! harmonic-cage weights CAGE --at POINTS.csv [--method harmonic|mvc|green] [--cells N | --s S]
//!                            [--tolerance T] [--solver auto|cholesky|multigrid|graded] [--threads N]
//!                            [--outside error|clamp|extrapolate] [--memory-budget MIB] --out W.csv
//! harmonic-cage bake RIG.cage.ron [--out FILE] [--memory-budget MIB]
//! harmonic-cage validate FILE... [--memory-budget MIB]
//! harmonic-cage render RIG.cage.ron [--clip NAME --time T | --frames N]
//!                      [--overlay labels|weights:I|mesh|rigging|vertices] [--part NAME]
//!                      [--background paper|transparent] --out PNG
//! harmonic-cage bench [--json | --markdown] [--quick] [--estimates-only | --trace-only] [--memory-budget MIB]
//! ```
//!
//! Exit status: 0 on success; `validate` exits 1 when it found problems; 2 when an input cannot
//! be read or parsed (or any other failure).

mod alloc;
mod bake;
mod bench;
mod input;
mod new;
mod render;
mod validate;
mod weights;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[global_allocator]
static ALLOCATOR: alloc::Counting = alloc::Counting;

#[derive(Parser)]
#[command(
    name = "harmonic-cage",
    version,
    about = "Harmonic coordinates for 2D cages: weights, baking, validation, pictures, benchmarks"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Make a rig file from a picture: a cage traced from its alpha, the sprite's settings, a
    /// check as `validate` makes, and a preview PNG of the art, the cage and its vertex indices.
    New(new::NewArgs),
    /// Coordinates at points from a CSV file, written as CSV (full f64 precision).
    Weights(weights::WeightsArgs),
    /// Solve a rig file and write its baked weights next to it (`x.cage.ron` -> `x.cage.weights`;
    /// a layered file's part `arm` -> `x.cage.arm.weights`).
    Bake {
        /// The rig file.
        rig: PathBuf,
        /// Where to write (default: next to the rig file; one-part files only).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Largest solve accepted, in MiB (default 1024, what a game's bind may take).
        #[arg(long, value_name = "MIB")]
        memory_budget: Option<u64>,
    },
    /// Check cage files: one line per problem. Exit 0 clean, 1 problems, 2 unreadable.
    Validate {
        /// The files to check.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Largest solve accepted, in MiB (default 1024, what a game's bind may take): files
        /// whose solve is estimated over it are refused, as the game's loader refuses them.
        #[arg(long, value_name = "MIB")]
        memory_budget: Option<u64>,
    },
    /// Draw the (posed) mesh, its cage and overlays to a PNG, on the CPU.
    Render(render::RenderArgs),
    /// Benchmark tables: the prototype's table rerun beside the real solver, and a scaling table.
    Bench {
        /// One JSON object per line instead of tables.
        #[arg(long, conflicts_with = "markdown")]
        json: bool,
        /// A whole Markdown document (`docs/benchmarks.md`): the machine, the command, a caption
        /// under each table.
        #[arg(long)]
        markdown: bool,
        /// Only what fits in about a minute (no 1024 and 2048 grids, no cage of 2000 vertices,
        /// the estimates to a budget of at most 32 MiB).
        #[arg(long)]
        quick: bool,
        /// Only the table of estimates against measured solves.
        #[arg(long)]
        estimates_only: bool,
        /// Only the tracing table (what `new` makes of generated pictures up to 2048 x 2048).
        #[arg(long, conflicts_with = "estimates_only")]
        trace_only: bool,
        /// The budget the estimates table sweeps up to, in MiB (default 1024).
        #[arg(long, value_name = "MIB")]
        memory_budget: Option<u64>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::New(args) => new::run(args),
        Command::Weights(args) => weights::run(args),
        Command::Bake {
            rig,
            out,
            memory_budget,
        } => bake::run(&rig, out, input::budget_bytes(memory_budget)),
        Command::Validate {
            files,
            memory_budget,
        } => {
            let budget = input::budget_bytes(memory_budget);
            return ExitCode::from(validate::run(&files, budget) as u8);
        }
        Command::Render(args) => render::run(args),
        Command::Bench {
            json,
            markdown,
            quick,
            estimates_only,
            trace_only,
            memory_budget,
        } => {
            let format = match (json, markdown) {
                (true, _) => bench::Format::Json,
                (_, true) => bench::Format::Markdown,
                _ => bench::Format::Tables,
            };
            let budget = input::budget_bytes(memory_budget);
            if trace_only {
                bench::trace_table(format, quick)
            } else if estimates_only {
                bench::estimates_table(format, quick, budget)
            } else {
                bench::run(format, quick, budget)
            }
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // A reader that stops early (`| head`) is not a failure.
        Err(e)
            if e.downcast_ref::<std::io::Error>()
                .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe) =>
        {
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("harmonic-cage: {e}");
            ExitCode::from(2)
        }
    }
}

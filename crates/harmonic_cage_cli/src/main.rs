//! `harmonic-cage`: the command-line tool of the harmonic_cage workspace.
//!
//! ```text
//! harmonic-cage bench [--json] [--quick]
//! ```

mod alloc;
mod bench;

use clap::{Parser, Subcommand};

#[global_allocator]
static ALLOCATOR: alloc::Counting = alloc::Counting;

#[derive(Parser)]
#[command(
    name = "harmonic-cage",
    version,
    about = "Harmonic coordinates for 2D cages: benchmarks and tools"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Benchmark tables: the prototype's table rerun beside the real solver, and a scaling table.
    Bench {
        /// One JSON object per line instead of tables.
        #[arg(long)]
        json: bool,
        /// Only what fits in about a minute (no 1024 and 2048 grids).
        #[arg(long)]
        quick: bool,
    },
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Bench { json, quick } => bench::run(json, quick),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        // A reader that stops early (`| head`) is not a failure.
        Err(e)
            if e.downcast_ref::<std::io::Error>()
                .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe) =>
        {
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("harmonic-cage: {e}");
            std::process::ExitCode::from(2)
        }
    }
}

//! The `grdf` command line (clap): global options and the dispatch to the commands
//! (`crate::commands`, one file each). Every command returns a clear error message and a
//! non-zero exit status on bad input; nothing panics on user input.

use crate::commands;
use clap::{Parser, Subcommand};

#[derive(Parser, Debug)]
#[command(
    name = "grdf",
    version,
    about = "A research testbed for bidirectional light transport (Lafortune & Willems 1994): path tracing and bidirectional path tracing with pluggable weight schemes, experiments and figures."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    /// Memory a render may need, in GiB (default: half of this machine's memory); larger
    /// images are refused before anything is allocated.
    #[arg(long, global = true, value_name = "GIB")]
    pub max_memory: Option<f64>,
    /// Most cells an experiment may expand to (default 1000000); larger grids are refused
    /// before they are expanded.
    #[arg(long, global = true, value_name = "N")]
    pub max_cells: Option<usize>,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render a scene with one weight scheme; writes OpenEXR, a PNG preview and a JSON sidecar.
    Render(commands::render::Args),
    /// Measure the flux onto every sensor of a scene (shapes with `"sensor": true`) with one
    /// weight scheme: a table, and JSON with 95 % confidence intervals from independent batches.
    Flux(commands::flux::Args),
    /// List the built-in weight schemes and their parameters.
    Schemes,
    /// Render (or continue, or add samples to) a scene's reference image in reference/NAME.exr
    /// with provenance in NAME.json; checkpointed in NAME.checkpoint, so it resumes.
    Reference(commands::reference::Args),
    /// Run every cell of an experiment file (scenes × schemes × roulette depths × budgets ×
    /// seeds), one JSON line
    /// per cell in OUT/results.jsonl plus OUT/aggregate.jsonl; re-running skips finished cells.
    Sweep(commands::sweep::Args),
    /// Join results files (e.g. the shards of a sweep), detect duplicates, recompute the aggregate.
    Merge(commands::merge::Args),
    /// Noise-versus-work plots (log-log relMSE vs rays and vs CPU seconds, HDR-FLIP vs rays, 95%
    /// CI) from results.
    Plot(commands::plot::Args),
    /// Labelled side-by-side figure of rendered EXRs (captions from their JSON sidecars; relMSE,
    /// trimmed relMSE, HDR-FLIP and SSIM against a reference if given; FLIP error maps with
    /// --error-maps).
    Figure(commands::figure::Args),
    /// Reproduce the paper's test A / test B comparison end to end: figures, plots, results and
    /// a summary table with confidence intervals, using the committed references.
    Paper(commands::paper::Args),
}

/// Runs the command line; returns the process exit status.
pub fn main() -> i32 {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            1
        }
    }
}

pub fn run(cli: Cli) -> Result<(), String> {
    if let Some(g) = cli.max_memory
        && !(g.is_finite() && g > 0.0)
    {
        return Err(format!(
            "--max-memory {g}: must be a positive number of GiB"
        ));
    }
    if cli.max_cells == Some(0) {
        return Err("--max-cells 0: must be at least 1".into());
    }
    crate::limits::set(
        cli.max_memory.map(|g| (g * (1u64 << 30) as f64) as u64),
        cli.max_cells,
    );
    match cli.command {
        Command::Render(a) => commands::render::run(a),
        Command::Flux(a) => commands::flux::run(a),
        Command::Schemes => commands::schemes::run(),
        Command::Reference(a) => commands::reference::run(a),
        Command::Sweep(a) => commands::sweep::run(a),
        Command::Merge(a) => commands::merge::run(a),
        Command::Plot(a) => commands::plot::run(a),
        Command::Figure(a) => commands::figure::run(a),
        Command::Paper(a) => commands::paper::run(a),
    }
}

//! `grdf plot RESULTS.jsonl --out DIR [--baseline SCHEME]` (see [`crate::noise_plots`]).

use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Results file (JSON lines) of a sweep or merge.
    pub results: PathBuf,
    /// Output directory of the plots.
    #[arg(long)]
    pub out: PathBuf,
    /// Also write the relMSE ratio of this scheme over every other, paired by seed, per scene,
    /// budget and setting (`ratios.md`, `ratios.json`).
    #[arg(long)]
    pub baseline: Option<String>,
}

pub fn run(a: Args) -> Result<(), String> {
    crate::noise_plots::run(&a.results, &a.out, a.baseline.as_deref()).map(|_| ())
}

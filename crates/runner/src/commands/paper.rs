//! `grdf paper`: the test A / test B comparison end to end (see [`crate::paper`]).

use crate::paper::{PaperOptions, run as reproduce};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Multiply every budget by this factor (1: a few minutes on 2 cores).
    #[arg(long, default_value_t = 1.0)]
    pub budget: f64,
    /// Output directory.
    #[arg(long, default_value = "out/paper")]
    pub out: PathBuf,
    /// Worker threads (0: one per core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Number of seeds (default: the experiment's, 4).
    #[arg(long)]
    pub seeds: Option<u64>,
    /// Replace the scenes (comma-separated scene files; each needs a reference).
    #[arg(long, value_delimiter = ',')]
    pub scenes: Option<Vec<String>>,
    /// Directory of the references.
    #[arg(long)]
    pub reference_dir: Option<PathBuf>,
    /// Exposure of the figures in stops (default: automatic, the reference's median
    /// luminance mapped to 0.18).
    #[arg(long, allow_negative_numbers = true)]
    pub exposure: Option<f32>,
}

pub fn run(a: Args) -> Result<(), String> {
    crate::progress::install_interrupt_handler();
    reproduce(&PaperOptions {
        budget: a.budget,
        out: a.out,
        threads: a.threads,
        scenes: a.scenes,
        seeds: a.seeds,
        reference_dir: a.reference_dir,
        exposure: a.exposure,
        show: true,
    })
    .map(|_| ())
}

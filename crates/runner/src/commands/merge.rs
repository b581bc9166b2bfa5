//! `grdf merge A.jsonl B.jsonl … --out merged.jsonl` (see [`crate::merge`]).

use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Results files (JSON lines).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// Merged results file.
    #[arg(long)]
    pub out: PathBuf,
    /// Aggregate file (default: aggregate.jsonl beside a results.jsonl, else STEM.aggregate.jsonl).
    #[arg(long)]
    pub aggregate: Option<PathBuf>,
}

pub fn run(a: Args) -> Result<(), String> {
    crate::merge::run(&a.inputs, &a.out, a.aggregate.as_deref()).map(|_| ())
}

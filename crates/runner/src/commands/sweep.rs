//! `grdf sweep EXPERIMENT`: run, list or check the cells of an experiment (see
//! [`crate::sweep`]).

use crate::experiment::{Experiment, parse_shard};
use crate::sweep::{SweepOptions, check_references, list, shard_jobs};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Experiment file (JSON; see experiments/README.md).
    pub experiment: PathBuf,
    /// Output directory (default: results/NAME).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run only shard K of N: the jobs (scene, scheme, roulette depth, seed) whose index mod N
    /// is K−1.
    #[arg(long)]
    pub shard: Option<String>,
    /// Worker threads (0: one per core). Does not change any number but the timings.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Directory of the references (default: the experiment's `reference_dir`, else reference/).
    #[arg(long)]
    pub reference_dir: Option<PathBuf>,
    /// Only list the cells (of the shard) and exit.
    #[arg(long)]
    pub list: bool,
    /// Only check the experiment and that every scene has an up-to-date reference, and exit.
    #[arg(long)]
    pub check: bool,
}

pub fn run(a: Args) -> Result<(), String> {
    let exp = Experiment::load(&a.experiment)?;
    let shard = a.shard.as_deref().map(parse_shard).transpose()?;
    if a.list {
        for line in list(&exp, shard) {
            println!("{line}");
        }
        return Ok(());
    }
    if a.check {
        let dir = a
            .reference_dir
            .clone()
            .unwrap_or_else(|| exp.reference_dir.clone());
        check_references(&exp, &dir)?;
        let jobs = shard_jobs(&exp, shard).len();
        println!(
            "{}: ok, {} cells in {jobs} jobs{}",
            a.experiment.display(),
            exp.cell_count(),
            shard.map_or(String::new(), |(k, n)| format!(
                " (shard {k}/{n}: {jobs} jobs)"
            ))
        );
        return Ok(());
    }
    let out = a
        .out
        .unwrap_or_else(|| PathBuf::from("results").join(&exp.name));
    let opts = SweepOptions {
        out,
        shard,
        threads: a.threads,
        reference_dir: a.reference_dir,
        show: true,
        stop_after_jobs: None,
    };
    crate::progress::install_interrupt_handler();
    let s = crate::sweep::run(&exp, &opts)?;
    if s.interrupted {
        return Err("interrupted; run the same command again to resume".into());
    }
    Ok(())
}

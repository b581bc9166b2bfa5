//! `grdf reference SCENE`: render, continue or extend a scene's reference image (see
//! [`crate::reference`]).

use crate::commands::Sampling;
use crate::reference::{DEFAULT_DIR, ReferenceJob, ReferenceOutcome};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub sampling: Sampling,
    /// Total samples per pixel wanted (a larger value than before adds samples).
    #[arg(long, default_value_t = 1024)]
    pub spp: u32,
    /// Weight scheme of the estimator (any unbiased one).
    #[arg(long, default_value = "balance")]
    pub scheme: String,
    /// Write a checkpoint every this many passes (samples per pixel).
    #[arg(long, default_value_t = 16)]
    pub checkpoint_every: u32,
    /// Directory of the references.
    #[arg(long, default_value = DEFAULT_DIR)]
    pub dir: PathBuf,
    /// Reference name (default: the scene file's stem).
    #[arg(long)]
    pub name: Option<String>,
    /// Discard an existing reference and checkpoint and start from scratch.
    #[arg(long)]
    pub restart: bool,
    /// Store the EXR as 32-bit floats (default: half floats).
    #[arg(long)]
    pub float32: bool,
}

pub fn run(a: Args) -> Result<(), String> {
    crate::progress::install_interrupt_handler();
    let s = a.sampling;
    let job = ReferenceJob {
        scene: s.scene,
        spp: a.spp,
        scheme: a.scheme,
        seed: s.seed,
        threads: s.threads,
        max_depth: s.max_depth,
        sampler: s.sampler,
        checkpoint_every: a.checkpoint_every,
        dir: a.dir,
        name: a.name,
        restart: a.restart,
        float32: a.float32,
        show: true,
        stop_after: None,
    };
    match crate::reference::run(&job)? {
        ReferenceOutcome::Done { .. } => Ok(()),
        ReferenceOutcome::Interrupted { passes, target } => Err(format!(
            "interrupted at {passes} of {target} spp; run the same command again to continue"
        )),
    }
}

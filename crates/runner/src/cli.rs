//! The `grdf` command line (clap). Every command returns a clear error message and a non-zero
//! exit status on bad input; nothing panics on user input.

use crate::render_cmd;
use clap::{Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(name = "grdf", version, about = "A research testbed for bidirectional light transport (Lafortune & Willems 1994): path tracing and bidirectional path tracing with pluggable weight schemes, experiments and figures.")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render a scene with one weight scheme; writes OpenEXR, a PNG preview and a JSON sidecar.
    Render(RenderArgs),
    /// List the built-in weight schemes and their parameters.
    Schemes,
}

#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// Scene file (JSON; see the README for the format).
    pub scene: PathBuf,
    /// Samples per pixel.
    #[arg(long, default_value_t = 16)]
    pub spp: u32,
    /// Seed of all random numbers: the image depends on it and on nothing else.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Worker threads (0: one per core). Does not change the image.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Maximum path length in segments from the camera (1: emitters seen directly, 2: direct
    /// lighting, -1: unlimited, ended by Russian roulette).
    #[arg(long, default_value_t = -1, allow_negative_numbers = true)]
    pub max_depth: i32,
    /// Weight scheme, `name[:key=value,...]` (see `grdf schemes`).
    #[arg(long, default_value = "path-tracing")]
    pub scheme: String,
    /// Sampler: `sobol` (stratified) or `independent`.
    #[arg(long, default_value = "sobol")]
    pub sampler: transport::SamplerKind,
    /// Output image (OpenEXR, linear float RGB). The sidecar is the same path with `.json`.
    #[arg(long, default_value = "render.exr")]
    pub out: PathBuf,
    /// Also write an sRGB PNG preview here.
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Write the EXR as half floats.
    #[arg(long)]
    pub half: bool,
    /// Exposure of the PNG previews in stops.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub exposure: f32,
    /// Write every strategy's weighted and unweighted image (EXR) and PNG pyramids here.
    #[arg(long)]
    pub strategies: Option<PathBuf>,
    /// Longest path (segments) with per-strategy images.
    #[arg(long, default_value_t = 4)]
    pub strategy_depth: usize,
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
    match cli.command {
        Command::Render(a) => {
            if a.spp == 0 {
                return Err("--spp 0: at least one sample per pixel is needed".into());
            }
            render_cmd::run(&render_cmd::RenderJob {
                scene: a.scene,
                scheme: a.scheme,
                spp: a.spp,
                seed: a.seed,
                threads: a.threads,
                max_depth: a.max_depth,
                sampler: a.sampler,
                out: a.out,
                png: a.png,
                half: a.half,
                exposure: a.exposure,
                strategies: a.strategies,
                strategy_depth: a.strategy_depth,
            })
        }
        Command::Schemes => {
            for (name, _, help) in transport::schemes::REGISTRY {
                println!("{name:14} {help}");
            }
            Ok(())
        }
    }
}

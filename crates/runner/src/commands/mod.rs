//! The commands of `grdf`, one file each: a command's options (clap) and how it maps them
//! onto the library layer (`crate::render`, `crate::sweep`, `crate::reference`, …) and prints
//! what it did. Commands depend on the library and on the options shared below, never on one
//! another.

use std::path::PathBuf;

pub mod figure;
pub mod flux;
pub mod merge;
pub mod paper;
pub mod plot;
pub mod reference;
pub mod render;
pub mod schemes;
pub mod sweep;

/// The options of every command that renders: the scene and how its estimator samples.
#[derive(clap::Args, Debug)]
pub struct Sampling {
    /// Scene file (JSON; see the README for the format).
    pub scene: PathBuf,
    /// Seed of all random numbers: the result depends on it and on nothing else.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Worker threads (0: one per core). Does not change the result.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Maximum path length in segments from the camera or sensor (1: emitters seen directly,
    /// 2: direct lighting, -1: unlimited, ended by Russian roulette).
    #[arg(long, default_value_t = -1, allow_negative_numbers = true)]
    pub max_depth: i32,
    /// Sampler: `sobol` (stratified), `zsobol` (stratified, laid out over the image in Z order:
    /// error spread as blue noise; needs the spp budget) or `independent`.
    #[arg(long, default_value = "sobol")]
    pub sampler: transport::SamplerKind,
}

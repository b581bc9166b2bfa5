//! The `grdf` command line (clap). Every command returns a clear error message and a non-zero
//! exit status on bad input; nothing panics on user input.

use crate::{experiment, flux, merge, paper, plot_cmd, reference, render_cmd, sweep};
use clap::{Parser, Subcommand};
use std::path::PathBuf;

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
    Render(RenderArgs),
    /// Measure the flux onto every sensor of a scene (shapes with `"sensor": true`) with one
    /// weight scheme: a table, and JSON with 95 % confidence intervals from independent batches.
    Flux(FluxArgs),
    /// List the built-in weight schemes and their parameters.
    Schemes,
    /// Render (or continue, or add samples to) a scene's reference image in reference/NAME.exr
    /// with provenance in NAME.json; checkpointed in NAME.checkpoint, so it resumes.
    Reference(ReferenceArgs),
    /// Run every cell of an experiment file (scenes × schemes × budgets × seeds), one JSON line
    /// per cell in OUT/results.jsonl plus OUT/aggregate.jsonl; re-running skips finished cells.
    Sweep(SweepArgs),
    /// Join results files (e.g. the shards of a sweep), detect duplicates, recompute the aggregate.
    Merge(MergeArgs),
    /// Noise-versus-work plots (log-log relMSE vs rays and vs CPU seconds, HDR-FLIP vs rays, 95%
    /// CI) from results.
    Plot(PlotArgs),
    /// Labelled side-by-side figure of rendered EXRs (captions from their JSON sidecars; relMSE,
    /// trimmed relMSE, HDR-FLIP and SSIM against a reference if given; FLIP error maps with
    /// --error-maps).
    Figure(FigureArgs),
    /// Reproduce the paper's test A / test B comparison end to end: figures, plots, results and
    /// a summary table with confidence intervals, using the committed references.
    Paper(PaperArgs),
}

#[derive(clap::Args, Debug)]
pub struct ReferenceArgs {
    /// Scene file.
    pub scene: PathBuf,
    /// Total samples per pixel wanted (a larger value than before adds samples).
    #[arg(long, default_value_t = 1024)]
    pub spp: u32,
    /// Weight scheme of the estimator (any unbiased one).
    #[arg(long, default_value = "balance")]
    pub scheme: String,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Worker threads (0: one per core). Does not change the image.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Write a checkpoint every this many passes (samples per pixel).
    #[arg(long, default_value_t = 16)]
    pub checkpoint_every: u32,
    #[arg(long, default_value_t = -1, allow_negative_numbers = true)]
    pub max_depth: i32,
    /// Sampler: `sobol` (stratified) or `independent`.
    #[arg(long, default_value = "sobol")]
    pub sampler: transport::SamplerKind,
    /// Directory of the references.
    #[arg(long, default_value = reference::DEFAULT_DIR)]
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

#[derive(clap::Args, Debug)]
pub struct SweepArgs {
    /// Experiment file (JSON; see experiments/README.md).
    pub experiment: PathBuf,
    /// Output directory (default: results/NAME).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run only shard K of N: the jobs (scene, scheme, seed) whose index mod N is K−1.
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

#[derive(clap::Args, Debug)]
pub struct MergeArgs {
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

#[derive(clap::Args, Debug)]
pub struct PlotArgs {
    /// Results file (JSON lines) of a sweep or merge.
    pub results: PathBuf,
    /// Output directory of the plots.
    #[arg(long)]
    pub out: PathBuf,
    /// Also write the relMSE ratio of this scheme over every other, paired by seed, per scene
    /// and budget (`ratios.md`, `ratios.json`).
    #[arg(long)]
    pub baseline: Option<String>,
}

#[derive(clap::Args, Debug)]
pub struct FigureArgs {
    /// Images (OpenEXR), each `PATH` or `PATH=LABEL`, left to right.
    #[arg(required = true)]
    pub images: Vec<String>,
    /// Reference image: adds each panel's errors (relMSE, relMSE without the 0.1 % largest
    /// pixel errors, HDR-FLIP at 67 pixels per degree, SSIM of the tone-mapped images) and a
    /// reference panel.
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Draw each render's HDR-FLIP error map against the reference under it (magma: black is
    /// no error); needs --reference.
    #[arg(long)]
    pub error_maps: bool,
    /// Output PNG.
    #[arg(long, default_value = "figure.png")]
    pub out: PathBuf,
    /// Title line above the panels.
    #[arg(long)]
    pub title: Option<String>,
    /// Exposure in stops (default: the reference's, or the first image's, median luminance
    /// mapped to 0.18).
    #[arg(long, allow_negative_numbers = true)]
    pub exposure: Option<f32>,
}

#[derive(clap::Args, Debug)]
pub struct PaperArgs {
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

#[derive(clap::Args, Debug)]
pub struct FluxArgs {
    /// Scene file with at least one sensor.
    pub scene: PathBuf,
    /// Samples (eye subpaths) per sensor, rounded up to a multiple of 256 (the batches).
    #[arg(long, default_value_t = 65536)]
    pub samples: u64,
    /// Weight scheme, `name[:key=value,...]` (see `grdf schemes`).
    #[arg(long, default_value = "balance")]
    pub scheme: String,
    /// Seed of all random numbers.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Worker threads (0: one per core). Does not change the result.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Maximum path length in segments from the sensor (-1: unlimited).
    #[arg(long, default_value_t = -1, allow_negative_numbers = true)]
    pub max_depth: i32,
    /// Sampler: `sobol` (stratified) or `independent`.
    #[arg(long, default_value = "sobol")]
    pub sampler: transport::SamplerKind,
    /// Write the measurement as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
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
    /// Switch off Russian roulette (needs --max-depth).
    #[arg(long)]
    pub no_roulette: bool,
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
    /// A learning scheme's pilot: this share of the spp budget (default: the scheme's, e.g.
    /// 0.1 for variance-aware); ignored by static schemes.
    #[arg(long, allow_negative_numbers = true)]
    pub pilot: Option<f64>,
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
                roulette: !a.no_roulette,
                sampler: a.sampler,
                out: a.out,
                png: a.png,
                half: a.half,
                exposure: a.exposure,
                strategies: a.strategies,
                strategy_depth: a.strategy_depth,
                pilot: a.pilot,
            })
        }
        Command::Reference(a) => {
            let job = reference::ReferenceJob {
                scene: a.scene,
                spp: a.spp,
                scheme: a.scheme,
                seed: a.seed,
                threads: a.threads,
                max_depth: a.max_depth,
                sampler: a.sampler,
                checkpoint_every: a.checkpoint_every,
                dir: a.dir,
                name: a.name,
                restart: a.restart,
                float32: a.float32,
                show: true,
                stop_after: None,
            };
            match reference::run(&job)? {
                reference::ReferenceOutcome::Done { .. } => Ok(()),
                reference::ReferenceOutcome::Interrupted { passes, target } => Err(format!(
                    "interrupted at {passes} of {target} spp; run the same command again to continue"
                )),
            }
        }
        Command::Sweep(a) => {
            let exp = experiment::Experiment::load(&a.experiment)?;
            let shard = a
                .shard
                .as_deref()
                .map(experiment::parse_shard)
                .transpose()?;
            if a.list {
                for line in sweep::list(&exp, shard) {
                    println!("{line}");
                }
                return Ok(());
            }
            if a.check {
                let dir = a
                    .reference_dir
                    .clone()
                    .unwrap_or_else(|| exp.reference_dir.clone());
                sweep::check_references(&exp, &dir)?;
                let jobs = sweep::shard_jobs(&exp, shard).len();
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
            let opts = sweep::SweepOptions {
                out,
                shard,
                threads: a.threads,
                reference_dir: a.reference_dir,
                show: true,
                stop_after_jobs: None,
            };
            let s = sweep::run(&exp, &opts)?;
            if s.interrupted {
                return Err("interrupted; run the same command again to resume".into());
            }
            Ok(())
        }
        Command::Merge(a) => merge::run(&a.inputs, &a.out, a.aggregate.as_deref()).map(|_| ()),
        Command::Plot(a) => plot_cmd::run(&a.results, &a.out, a.baseline.as_deref()).map(|_| ()),
        Command::Figure(a) => {
            if a.exposure.is_some_and(|e| !e.is_finite()) {
                return Err("--exposure must be a finite number of stops".into());
            }
            crate::figure_cmd::run(&crate::figure_cmd::FigureJob {
                images: a.images,
                reference: a.reference,
                out: a.out,
                title: a.title,
                exposure: a.exposure,
                error_maps: a.error_maps,
            })
        }
        Command::Paper(a) => {
            let opts = paper::PaperOptions {
                budget: a.budget,
                out: a.out,
                threads: a.threads,
                scenes: a.scenes,
                seeds: a.seeds,
                reference_dir: a.reference_dir,
                exposure: a.exposure,
                show: true,
            };
            paper::run(&opts).map(|_| ())
        }
        Command::Flux(a) => flux::run(&flux::FluxJob {
            scene: a.scene,
            samples: a.samples,
            scheme: a.scheme,
            seed: a.seed,
            threads: a.threads,
            max_depth: a.max_depth,
            sampler: a.sampler,
            json: a.json,
        }),
        Command::Schemes => {
            for (name, _, help) in transport::schemes::REGISTRY {
                println!("{name:14} {help}");
            }
            Ok(())
        }
    }
}

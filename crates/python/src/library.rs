//! The one place where the Python package calls into `runner`: a thin adapter over the
//! library functions the CLI uses (budgets and the pass loop, the sidecar, images, metrics,
//! experiments, sweeps, results). Everything else in this crate talks to `transport` and
//! `scene` directly, or to this module; nothing here knows about Python.

use std::path::{Path, PathBuf};
use transport::{RenderSettings, WeightScheme};

pub use runner::experiment::Experiment;
pub use runner::image::Image;
pub use runner::metrics::{Metrics, Pointwise, REL_MSE_EPSILON};
/// Renders through the runner's one pass loop, as `grdf render` does, calling a hook on the
/// calling thread after every pass (`ControlFlow::Break` stops the render).
pub use runner::render::render_hooked;
pub use runner::render::{Budget, RenderOptions, RenderRecord, Rendered, Spent, StrategyImages};
pub use runner::results::CellRecord;
pub use runner::sweep::SweepSummary;

/// The version string the CLI writes into sidecars and results.
pub fn version() -> &'static str {
    runner::provenance::VERSION
}

/// The transport settings of `opts`, checked as the CLI checks its options; errors name the
/// options as Python spells them (`max_depth`, `roulette=False`, …).
pub fn settings(opts: &RenderOptions) -> Result<RenderSettings, String> {
    opts.settings(&|o| match o {
        "no-roulette" => "roulette=False".to_string(),
        o => o.replace('-', "_"),
    })
}

/// The render's sidecar, as `grdf render` writes it beside its image (`command`: `python`;
/// no outputs).
pub fn sidecar(
    scene_path: &Path,
    scene: &scene::Scene,
    scheme: &dyn WeightScheme,
    opts: &RenderOptions,
    r: &Rendered,
) -> RenderRecord {
    runner::render::sidecar("python", scene_path, scene, scheme, opts, r, Vec::new())
}

/// Every strategy's weighted and unweighted image, as `grdf render --strategies` writes them.
pub fn strategy_images(sf: &transport::film::StrategyFilm, passes: u32) -> Vec<StrategyImages> {
    runner::render::strategy_images(sf, passes)
}

/// Reads an OpenEXR image (as the runner reads references and renders).
pub fn read_exr(path: &Path) -> Result<Image, String> {
    Image::read_exr(path)
}

/// Writes an OpenEXR image atomically (full or half floats), as `grdf render` does.
pub fn write_exr(image: &Image, path: &Path, half: bool) -> Result<(), String> {
    image.write_exr(path, half)
}

/// Every error metric of `image` against `reference`, as sweeps compute them.
pub fn metrics(image: &Image, reference: &Image) -> Result<Metrics, String> {
    runner::metrics::compute(image, reference)
}

/// The pixel-by-pixel metrics with `eps` in the relative MSE.
pub fn pointwise(image: &Image, reference: &Image, eps: f64) -> Result<Pointwise, String> {
    runner::metrics::pointwise(image, reference, eps)
}

/// Pixels the trimmed relMSE leaves out of an image of `pixels` pixels.
pub fn trimmed_count(pixels: u64) -> u64 {
    runner::metrics::trimmed_count(pixels)
}

/// Loads and checks an experiment file.
pub fn load_experiment(path: &Path) -> Result<Experiment, String> {
    Experiment::load(path)
}

/// Parses `K/N` as `grdf sweep --shard` does.
pub fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    runner::experiment::parse_shard(s)
}

/// Runs (or resumes) a sweep as `grdf sweep` does (`out` None: `results/NAME`). The sweep runs
/// on a thread of its own while this one calls `stop` every 50 ms; once `stop` says so, the
/// sweep is asked to stop after the current pass ([`runner::progress::request_interrupt`]),
/// keeping every finished cell, as Ctrl-C does to `grdf sweep`.
pub fn sweep(
    exp: &Experiment,
    out: Option<PathBuf>,
    shard: Option<(usize, usize)>,
    threads: usize,
    reference_dir: Option<PathBuf>,
    show: bool,
    stop: &mut dyn FnMut() -> bool,
) -> Result<SweepSummary, String> {
    let out = out.unwrap_or_else(|| PathBuf::from("results").join(&exp.name));
    let opts = runner::sweep::SweepOptions {
        out,
        shard,
        threads,
        reference_dir,
        show,
        stop_after_jobs: None,
    };
    runner::progress::clear_interrupt();
    let result = std::thread::scope(|s| {
        let running = s.spawn(|| runner::sweep::run(exp, &opts));
        while !running.is_finished() {
            std::thread::sleep(std::time::Duration::from_millis(50));
            if stop() {
                runner::progress::request_interrupt();
            }
        }
        running
            .join()
            .unwrap_or_else(|_| Err("the sweep panicked".to_string()))
    });
    runner::progress::clear_interrupt();
    result
}

/// The records of a results file (JSON lines), as `grdf plot` and `grdf merge` read them; an
/// incomplete last line (a killed writer's) is ignored, its length returned.
pub fn read_results(path: &Path) -> Result<(Vec<CellRecord>, usize), String> {
    let r = runner::results::read_results(path, false)?;
    Ok((r.records, r.truncated_bytes))
}

//! The one place where the Python package calls into `runner`: a thin adapter over the
//! library functions the CLI uses (budgets and the pass loop, the sidecar, images, metrics,
//! experiments, sweeps, results). Everything else in this crate talks to `transport` and
//! `scene` directly, or to this module; nothing here knows about Python.

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;
use transport::{Render, RenderSettings, Strategy, WeightScheme};

pub use runner::experiment::Experiment;
pub use runner::image::Image;
pub use runner::metrics::{Metrics, REL_MSE_EPSILON};
pub use runner::render_cmd::{Budget, RenderRecord, Rendered};
pub use runner::results::CellRecord;
pub use runner::sweep::SweepSummary;

/// The version string the CLI writes into sidecars and results.
pub fn version() -> &'static str {
    runner::provenance::VERSION
}

/// `max_depth` is −1 or ≥ 1 (the error starts with the value, as the CLI's `--max-depth`).
pub fn check_max_depth(max_depth: i32) -> Result<(), String> {
    runner::render_cmd::check_max_depth(max_depth)
}

/// Renders `scene` with `scheme` until `budget` is spent, as `grdf render` does
/// (`render_cmd::render_with_pilot`), calling `hook` on the calling thread after every pass;
/// `Break` stops the render (`Rendered::interrupted`).
///
/// This mirrors `runner::render_cmd::run_budget` pass for pass (same budget test, same pilot
/// handling), so the image is bit-identical to the CLI's; it is to be replaced by the runner's
/// own hooked pass loop once the runner has one.
#[allow(clippy::too_many_arguments)]
pub fn render_hooked(
    scene: &scene::Scene,
    scheme: &dyn WeightScheme,
    settings: RenderSettings,
    budget: Budget,
    pilot: Option<f64>,
    threads: usize,
    show: Option<&str>,
    hook: &mut dyn FnMut(&Render<'_>) -> ControlFlow<()>,
) -> Result<Rendered, String> {
    use runner::render_cmd::{end_pilot_if_spent, pilot_budget, pilot_share, pool, reached};
    budget.validate()?;
    runner::limits::check_render(scene, &settings)?;
    let pool = pool(threads)?;
    let mut r = Render::new(scene, scheme, settings);
    let share = pilot_share(&r, pilot)?;
    let pilot_end = pilot_budget(budget, share);
    let cpu = runner::provenance::cpu_seconds;
    let t0 = Instant::now();
    let c0 = cpu();
    let bar = show.map(|what| {
        let len = match budget {
            Budget::Spp(n) => n as u64,
            Budget::Rays(n) => n,
            Budget::Seconds(s) => s.ceil() as u64,
        };
        runner::progress::bar(len, what)
    });
    let mut interrupted = false;
    while !reached(budget, &r, cpu() - c0) {
        end_pilot_if_spent(&mut r, pilot_end, cpu() - c0);
        pool.install(|| r.pass());
        if let Some(b) = &bar {
            b.set_position(match budget {
                Budget::Spp(_) => r.passes as u64,
                Budget::Rays(_) => r.counts.total(),
                Budget::Seconds(_) => (cpu() - c0) as u64,
            });
        }
        if hook(&r).is_break() {
            interrupted = true;
            break;
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let (wall, cpu_used) = (t0.elapsed().as_secs_f64(), cpu() - c0);
    let learning = runner::results::LearningRecord::of(&r, share);
    Ok(Rendered {
        image: Image {
            width: r.film.width,
            height: r.film.height,
            pixels: r.image(),
        },
        passes: r.passes,
        counts: r.counts,
        lost: r.lost,
        wall_seconds: wall,
        cpu_seconds: cpu_used,
        interrupted,
        strategies: r.strategies.take(),
        learning,
    })
}

/// The JSON sidecar `grdf render` writes beside its image, for a render of `scene` (read from
/// `scene_path`) with the scheme named `scheme_name`; `outputs` lists the files written
/// (none from Python). Field for field what `render_cmd::run` writes.
pub fn sidecar(
    scene_path: &str,
    scene: &scene::Scene,
    scheme_name: &str,
    settings: &RenderSettings,
    threads: usize,
    r: &Rendered,
    outputs: Vec<String>,
) -> RenderRecord {
    let samples = r.passes as f64 * (scene.camera.width * scene.camera.height) as f64;
    RenderRecord {
        grdf_version: runner::provenance::VERSION,
        command: "render",
        scene: scene_path.to_string(),
        scene_hash: scene.hash.clone(),
        scheme: scheme_name.to_string(),
        spp: r.passes,
        seed: settings.seed,
        max_depth: settings.max_depth,
        russian_roulette: settings.russian_roulette,
        sampler: settings.sampler.to_string(),
        threads,
        width: scene.camera.width,
        height: scene.camera.height,
        wall_seconds: r.wall_seconds,
        cpu_seconds: r.cpu_seconds,
        rays: r.counts.into(),
        samples_per_cpu_second: samples / r.cpu_seconds,
        rays_per_cpu_second: r.counts.total() as f64 / r.cpu_seconds,
        peak_memory_bytes: runner::provenance::peak_memory_bytes(),
        lost: r.lost.into(),
        learning: r.learning.clone(),
        mean_rgb: r.image.mean().to_array(),
        outputs,
    }
}

/// Every strategy's weighted and unweighted image, as `grdf render --strategies` writes them
/// (`render_cmd::write_strategy_images`: the sums divided by the passes).
pub fn strategy_images(
    sf: &transport::film::StrategyFilm,
    passes: u32,
) -> Vec<(Strategy, Image, Image)> {
    let to_image = |sums: &Vec<[f64; 3]>| Image {
        width: sf.width,
        height: sf.height,
        pixels: sums
            .iter()
            .map(|p| glam::Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32) / passes.max(1) as f32)
            .collect(),
    };
    sf.weighted
        .iter()
        .filter_map(|(st, w)| {
            let u = sf.unweighted.get(st)?;
            Some((*st, to_image(w), to_image(u)))
        })
        .collect()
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

/// Keeps Python's own Ctrl-C handling for the life of the process. `runner::sweep::run` installs
/// the CLI's handler (`runner::progress::install_interrupt_handler`: a process-wide SIGINT
/// handler, once; it sets a flag that never resets, and a second Ctrl-C exits the process) the
/// first time it runs; installing it here once and putting back the handlers that were there
/// before means no later call replaces Python's: a Ctrl-C during a sweep then reaches Python,
/// which raises `KeyboardInterrupt` once the sweep has returned.
pub fn keep_python_signal_handlers() {
    #[cfg(unix)]
    // SAFETY: `sigaction` with a null new action only reads the current one into `old`, which
    // is then put back as it was; no handler is called here.
    unsafe {
        let signals = [libc::SIGINT, libc::SIGTERM];
        let mut old: [libc::sigaction; 2] = std::mem::zeroed();
        for (sig, slot) in signals.iter().zip(old.iter_mut()) {
            libc::sigaction(*sig, std::ptr::null(), slot);
        }
        runner::progress::install_interrupt_handler();
        for (sig, slot) in signals.iter().zip(old.iter()) {
            libc::sigaction(*sig, slot, std::ptr::null_mut());
        }
    }
}

/// Runs (or resumes) a sweep as `grdf sweep` does; `out` None: `results/NAME`, as the CLI.
pub fn sweep(
    exp: &Experiment,
    out: Option<PathBuf>,
    shard: Option<(usize, usize)>,
    threads: usize,
    reference_dir: Option<PathBuf>,
    show: bool,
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
    runner::sweep::run(exp, &opts)
}

/// The records of a results file (JSON lines), as `grdf plot` and `grdf merge` read them; an
/// incomplete last line (a killed writer's) is ignored, its length returned.
pub fn read_results(path: &Path) -> Result<(Vec<CellRecord>, usize), String> {
    let r = runner::results::read_results(path, false)?;
    Ok((r.records, r.truncated_bytes))
}

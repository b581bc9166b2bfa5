//! Rendering with a budget (samples per pixel, total rays, or seconds) on a thread pool of a
//! given size, with progress and interruption; and the `grdf render` command, which writes
//! the image (OpenEXR), a PNG preview, per-strategy images and a JSON sidecar.

use crate::image::Image;
use crate::progress;
use crate::provenance::{Rays, VERSION, cpu_seconds};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;
use transport::{Render, RenderSettings, WeightScheme};

/// How much work a render may do. It always runs whole passes (one sample per pixel each).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Budget {
    /// Exactly this many samples per pixel.
    Spp(u32),
    /// Passes until at least this many rays (camera + extension + shadow) have been traced.
    Rays(u64),
    /// Passes until the render has used this many CPU seconds (all threads): equal work
    /// whatever the thread count or the machine's other load.
    Seconds(f64),
}

impl Budget {
    pub fn validate(&self) -> Result<(), String> {
        match *self {
            Budget::Spp(0) => Err("budget of 0 samples per pixel".into()),
            Budget::Rays(0) => Err("budget of 0 rays".into()),
            Budget::Seconds(s) if !(s.is_finite() && s > 0.0) => {
                Err(format!("budget of {s} seconds is not a positive number"))
            }
            _ => Ok(()),
        }
    }

    pub fn describe(&self) -> String {
        match *self {
            Budget::Spp(n) => format!("{n} spp"),
            Budget::Rays(n) => format!("{n:.3e} rays"),
            Budget::Seconds(s) => format!("{s} s"),
        }
    }
}

/// A finished (or interrupted) render.
pub struct Rendered {
    pub image: Image,
    pub passes: u32,
    pub counts: geometry::RayCounts,
    pub lost: transport::Lost,
    pub wall_seconds: f64,
    pub cpu_seconds: f64,
    pub interrupted: bool,
    pub strategies: Option<transport::film::StrategyFilm>,
    /// What a learning scheme did (None for static schemes).
    pub learning: Option<crate::results::LearningRecord>,
}

/// `max_depth` is −1 (unlimited) or at least one path segment; the error starts with the value.
pub fn check_max_depth(max_depth: i32) -> Result<(), String> {
    if max_depth < -1 || max_depth == 0 {
        Err(format!(
            "{max_depth}: must be −1 (unlimited) or ≥ 1 path segments"
        ))
    } else {
        Ok(())
    }
}

/// Whether a render has spent `budget`, `cpu` being the CPU seconds it has used.
pub fn reached(budget: Budget, render: &Render<'_>, cpu: f64) -> bool {
    match budget {
        Budget::Spp(n) => render.passes >= n,
        Budget::Rays(n) => render.counts.total() >= n,
        Budget::Seconds(s) => cpu >= s,
    }
}

/// Builds a thread pool of `threads` workers (0: one per core).
pub fn pool(threads: usize) -> Result<rayon::ThreadPool, String> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| format!("cannot start {threads} threads: {e}"))
}

/// The pilot's share of the budget for `render`'s scheme: `requested`, else the scheme's
/// default; 0 for static schemes. An error unless in [0, 1).
pub fn pilot_share(render: &Render<'_>, requested: Option<f64>) -> Result<f64, String> {
    let Some(l) = render.learning else {
        return Ok(0.0);
    };
    let share = requested.unwrap_or(l.default_pilot);
    if (0.0..1.0).contains(&share) {
        Ok(share)
    } else {
        Err(format!(
            "pilot share {share}: must be at least 0 and below 1"
        ))
    }
}

/// The part `share` of a budget (whole passes: at least one for a positive share of spp).
pub fn pilot_budget(budget: Budget, share: f64) -> Budget {
    match budget {
        Budget::Spp(n) => Budget::Spp((n as f64 * share).ceil() as u32),
        Budget::Rays(n) => Budget::Rays((n as f64 * share) as u64),
        Budget::Seconds(s) => Budget::Seconds(s * share),
    }
}

/// Ends a learning render's pilot once `pilot` (counted from the render's start) is spent.
pub fn end_pilot_if_spent(render: &mut Render<'_>, pilot: Budget, cpu: f64) {
    if render.in_pilot && reached(pilot, render, cpu) {
        render.end_pilot();
    }
}

/// Renders until `budget` is spent, continuing `render` (which may already hold passes, e.g.
/// from a checkpoint). A learning scheme's pilot takes the share `pilot` of the budget (of a
/// render started here). `show` draws a progress bar.
pub fn run_budget(
    render: &mut Render<'_>,
    budget: Budget,
    pilot: f64,
    pool: &rayon::ThreadPool,
    show: Option<&str>,
) -> (f64, f64, bool) {
    let t0 = Instant::now();
    let c0 = cpu_seconds();
    let start_passes = render.passes;
    let start_rays = render.counts.total();
    let pilot = pilot_budget(budget, pilot);
    let bar = show.map(|what| {
        let len = match budget {
            Budget::Spp(n) => n as u64,
            Budget::Rays(n) => n,
            Budget::Seconds(s) => s.ceil() as u64,
        };
        progress::bar(len, what)
    });
    let mut interrupted = false;
    pool.install(|| {
        loop {
            let done = match budget {
                Budget::Spp(n) => render.passes - start_passes >= n,
                Budget::Rays(n) => render.counts.total() - start_rays >= n,
                Budget::Seconds(s) => cpu_seconds() - c0 >= s,
            };
            if done {
                break;
            }
            if progress::interrupted() {
                interrupted = true;
                break;
            }
            end_pilot_if_spent(render, pilot, cpu_seconds() - c0);
            render.pass();
            if let Some(b) = &bar {
                b.set_position(match budget {
                    Budget::Spp(_) => (render.passes - start_passes) as u64,
                    Budget::Rays(_) => render.counts.total() - start_rays,
                    Budget::Seconds(_) => (cpu_seconds() - c0) as u64,
                });
            }
        }
    });
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    (t0.elapsed().as_secs_f64(), cpu_seconds() - c0, interrupted)
}

/// Renders `scene` with `scheme` from scratch.
pub fn render(
    scene: &scene::Scene,
    scheme: &dyn WeightScheme,
    settings: RenderSettings,
    budget: Budget,
    threads: usize,
    show: Option<&str>,
) -> Result<Rendered, String> {
    render_with_pilot(scene, scheme, settings, budget, None, threads, show)
}

/// [`render`] with a learning scheme's pilot share (`None`: the scheme's default).
pub fn render_with_pilot(
    scene: &scene::Scene,
    scheme: &dyn WeightScheme,
    settings: RenderSettings,
    budget: Budget,
    pilot: Option<f64>,
    threads: usize,
    show: Option<&str>,
) -> Result<Rendered, String> {
    budget.validate()?;
    crate::limits::check_render(scene, &settings)?;
    let pool = pool(threads)?;
    let mut r = Render::new(scene, scheme, settings);
    let share = pilot_share(&r, pilot)?;
    let (wall, cpu, interrupted) = run_budget(&mut r, budget, share, &pool, show);
    let learning = crate::results::LearningRecord::of(&r, share);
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
        cpu_seconds: cpu,
        interrupted,
        strategies: r.strategies.take(),
        learning,
    })
}

/// The JSON sidecar of `grdf render`.
#[derive(Serialize)]
pub struct RenderRecord {
    pub grdf_version: &'static str,
    pub command: &'static str,
    pub scene: String,
    pub scene_hash: String,
    pub scheme: String,
    pub spp: u32,
    pub seed: u64,
    pub max_depth: i32,
    pub russian_roulette: bool,
    pub sampler: String,
    pub threads: usize,
    pub width: u32,
    pub height: u32,
    pub wall_seconds: f64,
    pub cpu_seconds: f64,
    pub rays: Rays,
    pub samples_per_cpu_second: f64,
    pub rays_per_cpu_second: f64,
    /// Peak resident memory of the process (scene, film and outputs included), where known.
    pub peak_memory_bytes: Option<u64>,
    /// Estimates lost (non-finite, weightless, overflowing).
    pub lost: crate::results::LostRecord,
    /// A learning scheme's pilot and direct estimates (absent for static schemes).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub learning: Option<crate::results::LearningRecord>,
    pub mean_rgb: [f32; 3],
    pub outputs: Vec<String>,
}

/// Options of `grdf render`.
pub struct RenderJob {
    pub scene: PathBuf,
    pub scheme: String,
    pub spp: u32,
    pub seed: u64,
    pub threads: usize,
    pub max_depth: i32,
    pub roulette: bool,
    pub sampler: transport::SamplerKind,
    pub out: PathBuf,
    pub png: Option<PathBuf>,
    pub half: bool,
    pub exposure: f32,
    pub strategies: Option<PathBuf>,
    pub strategy_depth: usize,
    /// A learning scheme's pilot share (None: the scheme's default).
    pub pilot: Option<f64>,
}

pub fn sidecar_path(out: &Path) -> PathBuf {
    out.with_extension("json")
}

pub fn run(job: &RenderJob) -> Result<(), String> {
    let scene = scene::load(&job.scene).map_err(|e| e.to_string())?;
    let mut outputs = vec![job.out.clone(), sidecar_path(&job.out)];
    outputs.extend(job.png.clone());
    let _inputs = crate::inputs::guard(&scene.files, &outputs)?;
    let scheme = transport::parse_scheme(&job.scheme)?;
    check_max_depth(job.max_depth).map_err(|e| format!("--max-depth {e}"))?;
    if job.strategies.is_some() && !(1..=12).contains(&job.strategy_depth) {
        return Err(format!(
            "--strategy-depth {}: must be in 1..=12",
            job.strategy_depth
        ));
    }
    if !job.roulette && job.max_depth < 0 {
        return Err("--no-roulette needs --max-depth: without Russian roulette only the path length ends a path".into());
    }
    progress::install_interrupt_handler();
    let settings = RenderSettings {
        seed: job.seed,
        max_depth: job.max_depth,
        sampler: job.sampler,
        russian_roulette: job.roulette,
        strategy_images: job.strategies.as_ref().map(|_| job.strategy_depth),
    };
    if let Some(p) = job.pilot
        && !(0.0..1.0).contains(&p)
    {
        return Err(format!("--pilot {p}: must be at least 0 and below 1"));
    }
    let r = render_with_pilot(
        &scene,
        scheme.as_ref(),
        settings,
        Budget::Spp(job.spp),
        job.pilot,
        job.threads,
        Some("render"),
    )?;
    if r.interrupted {
        return Err(format!(
            "interrupted after {} of {} passes; nothing written",
            r.passes, job.spp
        ));
    }
    let mut outputs = vec![job.out.display().to_string()];
    r.image.write_exr(&job.out, job.half)?;
    if let Some(png) = &job.png {
        r.image.write_png(png, job.exposure)?;
        outputs.push(png.display().to_string());
    }
    if let (Some(dir), Some(sf)) = (&job.strategies, &r.strategies) {
        outputs.extend(write_strategy_images(dir, sf, r.passes, job.exposure)?);
    }
    let side = sidecar_path(&job.out);
    outputs.push(side.display().to_string());
    let m = r.image.mean();
    let samples = r.passes as f64 * (scene.camera.width * scene.camera.height) as f64;
    let rec = RenderRecord {
        grdf_version: VERSION,
        command: "render",
        scene: job.scene.display().to_string(),
        scene_hash: scene.hash.clone(),
        scheme: scheme.name(),
        spp: r.passes,
        seed: job.seed,
        max_depth: job.max_depth,
        russian_roulette: job.roulette,
        sampler: job.sampler.to_string(),
        threads: job.threads,
        width: scene.camera.width,
        height: scene.camera.height,
        wall_seconds: r.wall_seconds,
        cpu_seconds: r.cpu_seconds,
        rays: r.counts.into(),
        samples_per_cpu_second: samples / r.cpu_seconds,
        rays_per_cpu_second: r.counts.total() as f64 / r.cpu_seconds,
        peak_memory_bytes: crate::provenance::peak_memory_bytes(),
        lost: r.lost.into(),
        learning: r.learning.clone(),
        mean_rgb: m.to_array(),
        outputs,
    };
    let json = serde_json::to_string_pretty(&rec).map_err(|e| e.to_string())?;
    crate::atomic::write_atomic_bytes(&side, json.as_bytes())?;
    eprintln!(
        "{}: {} spp, {:.2} s, {:.3e} rays, mean {:.4} {:.4} {:.4}{}",
        job.out.display(),
        r.passes,
        r.wall_seconds,
        r.counts.total() as f64,
        m.x,
        m.y,
        m.z,
        crate::results::describe_lost(&r.lost)
    );
    Ok(())
}

/// Per-strategy images: `s{S}_t{T}_weighted.exr` / `_unweighted.exr` for every (s,t), and
/// `pyramid_weighted.png` / `pyramid_unweighted.png` (rows: path length in segments; columns:
/// s, the number of light-subpath vertices).
pub fn write_strategy_images(
    dir: &Path,
    sf: &transport::film::StrategyFilm,
    passes: u32,
    exposure: f32,
) -> Result<Vec<String>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let to_image = |sums: &Vec<[f64; 3]>| Image {
        width: sf.width,
        height: sf.height,
        pixels: sums
            .iter()
            .map(|p| glam::Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32) / passes.max(1) as f32)
            .collect(),
    };
    let mut outputs = Vec::new();
    for (kind, map) in [("weighted", &sf.weighted), ("unweighted", &sf.unweighted)] {
        let mut images = std::collections::BTreeMap::new();
        for (st, sums) in map {
            let img = to_image(sums);
            let p = dir.join(format!("s{}_t{}_{kind}.exr", st.s, st.t));
            img.write_exr(&p, false)?;
            outputs.push(p.display().to_string());
            images.insert(*st, img);
        }
        let l = sf.max_segments;
        let rows: Vec<Vec<Option<&Image>>> = (1..=l)
            .map(|len| {
                (0..=l)
                    .map(|s| {
                        if s <= len {
                            images.get(&transport::Strategy { s, t: len + 1 - s })
                        } else {
                            None
                        }
                    })
                    .collect()
            })
            .collect();
        let row_labels: Vec<String> = (1..=l).map(|len| format!("length {len}")).collect();
        let col_labels: Vec<String> = (0..=l).map(|s| format!("s={s}")).collect();
        let style = crate::figure::FigureStyle {
            exposure,
            title: Some(format!(
                "{kind} contribution of each strategy (s,t); t = length + 1 − s"
            )),
            ..Default::default()
        };
        let p = dir.join(format!("pyramid_{kind}.png"));
        crate::figure::write_label_grid(&p, &rows, &row_labels, &col_labels, &style)?;
        outputs.push(p.display().to_string());
    }
    Ok(outputs)
}

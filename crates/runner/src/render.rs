//! Rendering with a budget (samples per pixel, total rays, or CPU seconds) on a thread pool of
//! a given size, with progress and interruption: the one budgeted pass loop ([`run_passes`],
//! with a per-pass hook) under every front end, a render's JSON sidecar ([`sidecar`]) and its
//! per-strategy images.

use crate::image::Image;
use crate::progress;
use crate::provenance::{Rays, VERSION, cpu_seconds};
use serde::Serialize;
use std::ops::ControlFlow;
use std::path::Path;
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

/// `roulette_depth` is at least one path segment and at most the segment cap; the error starts
/// with the value.
pub fn check_roulette_depth(k: u32) -> Result<(), String> {
    let cap = transport::render::SEGMENT_CAP;
    if (1..=cap as u32).contains(&k) {
        Ok(())
    } else {
        Err(format!("{k}: must be in 1..={cap} path segments"))
    }
}

/// What a front end asks of a render besides its scene, scheme and budget.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderOptions {
    pub seed: u64,
    /// Worker threads (0: one per core); the image does not depend on it.
    pub threads: usize,
    /// −1 (unlimited, ended by Russian roulette) or at least one path segment.
    pub max_depth: i32,
    pub russian_roulette: bool,
    /// Segments a subpath has before Russian roulette applies (None: 1, from the first
    /// bounce).
    pub roulette_depth: Option<u32>,
    pub sampler: transport::SamplerKind,
    /// Per-strategy images up to this path length (1..=12), if wanted.
    pub strategy_depth: Option<usize>,
    /// A learning scheme's pilot share in [0, 1) (None: the scheme's default).
    pub pilot: Option<f64>,
}

impl Default for RenderOptions {
    fn default() -> RenderOptions {
        RenderOptions {
            seed: 0,
            threads: 0,
            max_depth: -1,
            russian_roulette: true,
            roulette_depth: None,
            sampler: transport::SamplerKind::Sobol,
            strategy_depth: None,
            pilot: None,
        }
    }
}

impl RenderOptions {
    /// The roulette depth asked for, or the default: 1, from the first bounce.
    pub fn roulette_depth(&self) -> u32 {
        self.roulette_depth.unwrap_or(1)
    }

    /// The transport settings, after checking every option; an error names the option as
    /// `name` spells it for the front end (`--max-depth` on the command line, `max_depth` in
    /// Python), given its hyphenated name (`max-depth`, `strategy-depth`, `pilot`,
    /// `no-roulette`, `roulette-depth`).
    pub fn settings(&self, name: &dyn Fn(&str) -> String) -> Result<RenderSettings, String> {
        check_max_depth(self.max_depth).map_err(|e| format!("{} {e}", name("max-depth")))?;
        if let Some(d) = self.strategy_depth
            && !(1..=12).contains(&d)
        {
            return Err(format!("{} {d}: must be in 1..=12", name("strategy-depth")));
        }
        if !self.russian_roulette && self.max_depth < 0 {
            return Err(format!(
                "{} needs {}: without Russian roulette only the path length ends a path",
                name("no-roulette"),
                name("max-depth")
            ));
        }
        if let Some(k) = self.roulette_depth {
            if !self.russian_roulette {
                return Err(format!(
                    "{} {k} and {} contradict each other",
                    name("roulette-depth"),
                    name("no-roulette")
                ));
            }
            check_roulette_depth(k).map_err(|e| format!("{} {e}", name("roulette-depth")))?;
        }
        if let Some(p) = self.pilot
            && !(0.0..1.0).contains(&p)
        {
            return Err(format!(
                "{} {p}: must be at least 0 and below 1",
                name("pilot")
            ));
        }
        Ok(RenderSettings {
            seed: self.seed,
            max_depth: self.max_depth,
            sampler: self.sampler,
            russian_roulette: self.russian_roulette,
            roulette_depth: self.roulette_depth(),
            strategy_images: self.strategy_depth,
            planned_spp: None,
        })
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

/// What a run of passes has spent since it started: passes, rays, and the wall-clock and CPU
/// seconds (all threads) of the passes themselves. Time spent between passes (in the hook, e.g.
/// on metrics or checkpoints) is not counted, so budgets measure rendering alone.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Spent {
    pub passes: u32,
    pub rays: u64,
    pub wall_seconds: f64,
    pub cpu_seconds: f64,
}

impl Spent {
    /// Whether `budget` (counted from the start of the run) is spent.
    pub fn reached(&self, budget: Budget) -> bool {
        self.fraction(budget) >= 1.0
    }

    /// The share of `budget` spent, in [0, 1].
    pub fn fraction(&self, budget: Budget) -> f64 {
        let f = match budget {
            Budget::Spp(n) => self.passes as f64 / n as f64,
            Budget::Rays(n) => self.rays as f64 / n as f64,
            Budget::Seconds(s) => self.cpu_seconds / s,
        };
        f.min(1.0)
    }
}

/// How a run of passes ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ran {
    pub spent: Spent,
    /// Stopped by Ctrl-C ([`progress::interrupted`]) or by the hook before every budget was
    /// spent.
    pub interrupted: bool,
}

/// A per-pass hook of [`run_passes`]: called on the calling thread after every pass with the
/// render and what the run has spent; `Break` stops the run (counted as an interruption unless
/// every budget is spent), an error aborts it.
pub type PassHook<'h> = dyn FnMut(&Render<'_>, &Spent) -> Result<ControlFlow<()>, String> + 'h;

/// A hook that never stops a run.
pub fn no_hook(_: &Render<'_>, _: &Spent) -> Result<ControlFlow<()>, String> {
    Ok(ControlFlow::Continue(()))
}

/// The one budgeted pass loop of grdf: renders whole passes (one sample per pixel each, on
/// `pool`) continuing `render` until every budget of `until` is spent (counted from this call;
/// with no budget, until the hook breaks), Ctrl-C is pressed or the hook breaks. A learning
/// scheme's pilot ends once `pilot` (also counted from this call) is spent. `show` draws a
/// progress bar (the least spent share of the budgets). Every command that renders an image
/// — render, flux, reference, sweep, paper, the Python package — goes through here.
pub fn run_passes(
    render: &mut Render<'_>,
    until: &[Budget],
    pilot: Option<Budget>,
    pool: &rayon::ThreadPool,
    show: Option<&str>,
    hook: &mut PassHook<'_>,
) -> Result<Ran, String> {
    let start_passes = render.passes;
    let start_rays = render.counts.total();
    let mut spent = Spent::default();
    let bar = show.map(|what| progress::bar(1000, what));
    let done = |spent: &Spent| !until.is_empty() && until.iter().all(|&b| spent.reached(b));
    let mut interrupted = false;
    let result = loop {
        if done(&spent) {
            break Ok(());
        }
        if progress::interrupted() {
            interrupted = true;
            break Ok(());
        }
        let (t0, c0) = (Instant::now(), cpu_seconds());
        if let Some(p) = pilot
            && render.in_pilot
            && spent.reached(p)
        {
            render.end_pilot();
        }
        pool.install(|| render.pass());
        spent.wall_seconds += t0.elapsed().as_secs_f64();
        spent.cpu_seconds += cpu_seconds() - c0;
        spent.passes = render.passes - start_passes;
        spent.rays = render.counts.total() - start_rays;
        if let Some(b) = &bar {
            let f = until
                .iter()
                .map(|&u| spent.fraction(u))
                .fold(f64::INFINITY, f64::min);
            b.set_position((f.min(1.0) * 1000.0) as u64);
        }
        match hook(render, &spent) {
            Ok(ControlFlow::Continue(())) => {}
            Ok(ControlFlow::Break(())) => {
                interrupted = !done(&spent);
                break Ok(());
            }
            Err(e) => break Err(e),
        }
    };
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    result.map(|()| Ran { spent, interrupted })
}

/// Renders `scene` with `scheme` from scratch; a learning scheme's pilot takes the share
/// `pilot` of the budget (`None`: the scheme's default).
pub fn render(
    scene: &scene::Scene,
    scheme: &dyn WeightScheme,
    settings: RenderSettings,
    budget: Budget,
    pilot: Option<f64>,
    threads: usize,
    show: Option<&str>,
) -> Result<Rendered, String> {
    render_hooked(
        scene,
        scheme,
        settings,
        budget,
        pilot,
        threads,
        show,
        &mut no_hook,
    )
}

/// `settings` planned for `budget`: its spp, which the `zsobol` sampler lays out its sequence
/// for; an error for `zsobol` with a budget in rays or seconds, whose sample count is not
/// known ahead.
pub fn plan(settings: RenderSettings, budget: Budget) -> Result<RenderSettings, String> {
    match budget {
        Budget::Spp(n) => Ok(RenderSettings {
            planned_spp: Some(n),
            ..settings
        }),
        _ if settings.sampler == transport::SamplerKind::ZSobol => Err(format!(
            "sampler zsobol lays out each pixel's samples for a known count: it needs a budget in spp, not {}",
            budget.describe()
        )),
        _ => Ok(settings),
    }
}

/// [`render`] calling `hook` after every pass (see [`run_passes`]).
#[allow(clippy::too_many_arguments)]
pub fn render_hooked(
    scene: &scene::Scene,
    scheme: &dyn WeightScheme,
    settings: RenderSettings,
    budget: Budget,
    pilot: Option<f64>,
    threads: usize,
    show: Option<&str>,
    hook: &mut PassHook<'_>,
) -> Result<Rendered, String> {
    budget.validate()?;
    let settings = plan(settings, budget)?;
    crate::limits::check_render(scene, &settings)?;
    let pool = pool(threads)?;
    let mut r = Render::new(scene, scheme, settings);
    let share = pilot_share(&r, pilot)?;
    let ran = run_passes(
        &mut r,
        &[budget],
        Some(pilot_budget(budget, share)),
        &pool,
        show,
        hook,
    )?;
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
        wall_seconds: ran.spent.wall_seconds,
        cpu_seconds: ran.spent.cpu_seconds,
        interrupted: ran.interrupted,
        strategies: r.strategies.take(),
        learning,
    })
}

/// The JSON sidecar of a render (`grdf render`'s `OUT.json`, `grdf.render(…, info=True)`).
#[derive(Serialize)]
pub struct RenderRecord {
    pub grdf_version: &'static str,
    /// The front end that rendered: `render` (the CLI) or `python`.
    pub command: &'static str,
    pub scene: String,
    pub scene_hash: String,
    pub scheme: String,
    pub spp: u32,
    pub seed: u64,
    pub max_depth: i32,
    pub russian_roulette: bool,
    /// Segments before Russian roulette applies (1: from the first bounce).
    pub roulette_depth: u32,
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

/// The sidecar of render `r` of `scene` (loaded from `scene_path`) with `scheme` and `opts`.
pub fn sidecar(
    command: &'static str,
    scene_path: &Path,
    scene: &scene::Scene,
    scheme: &dyn WeightScheme,
    opts: &RenderOptions,
    r: &Rendered,
    outputs: Vec<String>,
) -> RenderRecord {
    let samples = r.passes as f64 * (r.image.width * r.image.height) as f64;
    RenderRecord {
        grdf_version: VERSION,
        command,
        scene: scene_path.display().to_string(),
        scene_hash: scene.hash.clone(),
        scheme: scheme.name(),
        spp: r.passes,
        seed: opts.seed,
        max_depth: opts.max_depth,
        russian_roulette: opts.russian_roulette,
        roulette_depth: opts.roulette_depth(),
        sampler: opts.sampler.to_string(),
        threads: opts.threads,
        width: r.image.width,
        height: r.image.height,
        wall_seconds: r.wall_seconds,
        cpu_seconds: r.cpu_seconds,
        rays: r.counts.into(),
        samples_per_cpu_second: samples / r.cpu_seconds,
        rays_per_cpu_second: r.counts.total() as f64 / r.cpu_seconds,
        peak_memory_bytes: crate::provenance::peak_memory_bytes(),
        lost: r.lost.into(),
        learning: r.learning.clone(),
        mean_rgb: r.image.mean().to_array(),
        outputs,
    }
}

/// One strategy's contribution to a render: its weighted and its unweighted image (per sample,
/// like the render).
pub struct StrategyImages {
    pub strategy: transport::Strategy,
    pub weighted: Image,
    pub unweighted: Image,
}

/// The per-strategy images of a render of `passes` passes, in (s,t) order.
pub fn strategy_images(sf: &transport::film::StrategyFilm, passes: u32) -> Vec<StrategyImages> {
    let to_image = |sums: &Vec<[f64; 3]>| Image {
        width: sf.width,
        height: sf.height,
        pixels: sums
            .iter()
            .map(|p| glam::Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32) / passes.max(1) as f32)
            .collect(),
    };
    // Both maps hold every (s,t) up to `max_segments` (see `StrategyFilm::new`).
    sf.weighted
        .iter()
        .zip(&sf.unweighted)
        .map(|((st, w), (_, u))| StrategyImages {
            strategy: *st,
            weighted: to_image(w),
            unweighted: to_image(u),
        })
        .collect()
}

/// Writes per-strategy images into `dir`: `s{S}_t{T}_weighted.exr` / `_unweighted.exr` for
/// every (s,t), and `pyramid_weighted.png` / `pyramid_unweighted.png` (rows: path length in
/// segments; columns: s, the number of light-subpath vertices).
pub fn write_strategy_images(
    dir: &Path,
    sf: &transport::film::StrategyFilm,
    passes: u32,
    exposure: f32,
) -> Result<Vec<String>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let images = strategy_images(sf, passes);
    let mut outputs = Vec::new();
    for kind in ["weighted", "unweighted"] {
        let mut by_strategy = std::collections::BTreeMap::new();
        for si in &images {
            let img = if kind == "weighted" {
                &si.weighted
            } else {
                &si.unweighted
            };
            let p = dir.join(format!("s{}_t{}_{kind}.exr", si.strategy.s, si.strategy.t));
            img.write_exr(&p, false)?;
            outputs.push(p.display().to_string());
            by_strategy.insert(si.strategy, img);
        }
        let l = sf.max_segments;
        let rows: Vec<Vec<Option<&Image>>> = (1..=l)
            .map(|len| {
                (0..=l)
                    .map(|s| {
                        if s <= len {
                            by_strategy
                                .get(&transport::Strategy { s, t: len + 1 - s })
                                .copied()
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

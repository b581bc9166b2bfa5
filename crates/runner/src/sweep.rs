//! Sweeps (`grdf sweep`, `grdf.sweep`): run every cell of an experiment, append one JSON line
//! per finished cell to `OUT/results.jsonl`, then write `OUT/aggregate.jsonl` and say, per
//! scene, how far the reference's estimated relMSE lies below the smallest error measured.
//!
//! Work is organised in *jobs*: one (scene, scheme, roulette depth, seed) rendered once up to
//! its largest budget and measured each time the render passes one of its budgets. Because a
//! render with a given seed is deterministic and sample indices continue from pass to pass, the
//! image at a budget is bit-identical to a separate render to that budget, so every cell's
//! numbers are the same as if it had been rendered on its own (only timing fields differ).
//!
//! `--shard K/N` runs the jobs whose index mod N is K−1 (jobs, and so cells, are enumerated in
//! a fixed order); the union of the N shards is the unsharded run, cell for cell. Re-running
//! skips cells already in `results.jsonl`; an incomplete last line left by a kill is ignored
//! and cut off.

use crate::experiment::{Cell, Experiment, Images, Job, Measure, budget_parts};
use crate::flux::FluxReference;
use crate::image::Image;
use crate::metrics;
use crate::progress;
use crate::provenance::{Rays, VERSION};
use crate::reference::{ReferenceInfo, load_reference_in};
use crate::render::{Budget, Spent, run_passes};
use crate::results::{self, CellRecord, ResultsWriter};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget};
use std::collections::HashSet;
use std::io::IsTerminal;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;
use transport::Render;

/// Options of `grdf sweep`.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    pub out: PathBuf,
    /// `(K, N)`: run jobs with index mod N == K−1.
    pub shard: Option<(usize, usize)>,
    pub threads: usize,
    /// Overrides the experiment's `reference_dir`.
    pub reference_dir: Option<PathBuf>,
    /// Progress bars (drawn only on a terminal) and one line per finished job otherwise.
    pub show: bool,
    /// Stop (as if interrupted) after this many jobs: for tests.
    pub stop_after_jobs: Option<usize>,
}

impl SweepOptions {
    pub fn new(out: impl Into<PathBuf>) -> SweepOptions {
        SweepOptions {
            out: out.into(),
            shard: None,
            threads: 0,
            reference_dir: None,
            show: false,
            stop_after_jobs: None,
        }
    }
}

/// What a sweep did.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepSummary {
    pub results: PathBuf,
    pub aggregate: PathBuf,
    /// Cells in this shard.
    pub cells: usize,
    /// Cells already in the results file (skipped).
    pub skipped: usize,
    /// Cells run now.
    pub ran: usize,
    pub interrupted: bool,
    pub wall_seconds: f64,
}

/// The results file of an output directory.
pub fn results_path(out: &Path) -> PathBuf {
    out.join("results.jsonl")
}

/// Where a cell's image goes when the experiment keeps images.
pub fn image_path(out: &Path, exp: &Experiment, c: &Cell) -> PathBuf {
    let (kind, amount) = budget_parts(&c.budget);
    let slug: String = exp.schemes[c.scheme]
        .name
        .chars()
        .map(|ch| {
            if ch.is_ascii_alphanumeric() || "-.=".contains(ch) {
                ch
            } else {
                '_'
            }
        })
        .collect();
    out.join("images")
        .join(&exp.scenes[c.scene].name)
        .join(format!("{slug}__{kind}-{amount}__seed{}.exr", c.seed))
}

fn keeps_image(exp: &Experiment, c: &Cell) -> bool {
    match exp.images {
        Images::None => false,
        Images::All => true,
        Images::FirstSeed => exp.seeds.first() == Some(&c.seed),
    }
}

/// The jobs of a shard.
pub fn shard_jobs(exp: &Experiment, shard: Option<(usize, usize)>) -> Vec<Job> {
    exp.jobs()
        .into_iter()
        .filter(|j| shard.is_none_or(|(k, n)| j.index % n == k - 1))
        .collect()
}

/// Loads the reference of every scene of the experiment (refusing missing or stale ones).
pub fn load_references(
    exp: &Experiment,
    dir: &Path,
) -> Result<Vec<(Image, ReferenceInfo)>, String> {
    exp.loaded
        .iter()
        .map(|s| load_reference_in(dir, s))
        .collect()
}

/// Loads the flux reference of every scene of a flux experiment.
pub fn load_flux_references(exp: &Experiment, dir: &Path) -> Result<Vec<FluxReference>, String> {
    exp.loaded
        .iter()
        .zip(&exp.scenes)
        .map(|(s, e)| crate::flux::load_reference(dir, s, &e.name))
        .collect()
}

/// Checks that every scene of the experiment has an up-to-date reference of the kind it
/// measures (`grdf sweep --check`).
pub fn check_references(exp: &Experiment, dir: &Path) -> Result<(), String> {
    match exp.measure {
        Measure::Image => load_references(exp, dir).map(|_| ()),
        Measure::Flux => load_flux_references(exp, dir).map(|_| ()),
    }
}

/// One sensor's measurement at a cell's budget, and the work it took.
struct SensorAtBudget {
    flux: crate::flux::SensorFlux,
    passes: u32,
    counts: geometry::RayCounts,
    lost: transport::Lost,
    wall: f64,
}

/// Measures one job of a flux experiment: each sensor in turn is rendered up to the job's
/// largest budget (budgets are per sensor) and measured as the render passes each budget; a
/// cell's record combines the sensors at its budget. `done` gets the fluxes as a
/// sensors × 1 image. Returns false if interrupted.
#[allow(clippy::too_many_arguments)]
pub fn run_flux_job(
    exp: &Experiment,
    job: &Job,
    reference: &FluxReference,
    pool: &rayon::ThreadPool,
    threads: usize,
    skip: &HashSet<usize>,
    bar: Option<&ProgressBar>,
    done: &mut dyn FnMut(&Cell, CellRecord, &Image) -> Result<(), String>,
) -> Result<bool, String> {
    let entry = &exp.schemes[job.scheme];
    let scheme = transport::parse_scheme(&entry.name)?;
    let settings = exp.settings(job);
    // A copy of the scene whose eye end can move from sensor to sensor.
    let path = &exp.scenes[job.scene].path;
    let mut scene = scene::load(Path::new(path)).map_err(|e| e.to_string())?;
    if scene.hash != exp.loaded[job.scene].hash {
        return Err(format!("{path} changed while the sweep ran"));
    }
    let pending: Vec<&Cell> = job
        .cells
        .iter()
        .filter(|c| !skip.contains(&c.index))
        .collect();
    let sensors = scene.sensors.len();
    let mut at: Vec<Vec<SensorAtBudget>> = pending.iter().map(|_| Vec::new()).collect();
    for k in 0..sensors {
        scene
            .set_eye(scene::Eye::Sensor(k as u32))
            .map_err(|e| e.to_string())?;
        let name = scene.sensors[k].name.clone();
        let mut render = Render::new(&scene, scheme.as_ref(), settings.clone());
        let budgets: Vec<Budget> = pending.iter().map(|c| c.budget).collect();
        let mut open: Vec<usize> = (0..pending.len()).collect();
        let mut hook = |render: &Render<'_>, spent: &Spent| -> Result<ControlFlow<()>, String> {
            let mut still = Vec::new();
            for &i in &open {
                if !spent.reached(pending[i].budget) {
                    still.push(i);
                    continue;
                }
                at[i].push(SensorAtBudget {
                    flux: crate::flux::sensor_flux(
                        name.clone(),
                        &render.image(),
                        render.passes,
                        render.counts,
                        spent.cpu_seconds,
                    )?,
                    passes: render.passes,
                    counts: render.counts,
                    lost: render.lost,
                    wall: spent.wall_seconds,
                });
            }
            open = still;
            Ok(ControlFlow::Continue(()))
        };
        if run_passes(&mut render, &budgets, None, pool, None, &mut hook)?.interrupted {
            return Ok(false);
        }
        if let Some(b) = bar {
            b.set_position(((k + 1) * 1000 / sensors) as u64);
        }
    }
    for (c, sensors_at) in pending.iter().zip(at) {
        let measured: Vec<[f64; 3]> = sensors_at.iter().map(|s| s.flux.flux).collect();
        let (mse, rel_mse, bias) = crate::flux::errors(&measured, &reference.flux);
        let mut counts = geometry::RayCounts::default();
        let mut lost = transport::Lost::default();
        for s in &sensors_at {
            counts += s.counts;
            lost += s.lost;
        }
        let wall: f64 = sensors_at.iter().map(|s| s.wall).sum();
        let cpu: f64 = sensors_at.iter().map(|s| s.flux.cpu_seconds).sum();
        let rec = CellRecord {
            mse,
            rel_mse,
            rel_mse_trimmed: rel_mse,
            bias_r: bias[0],
            bias_g: bias[1],
            bias_b: bias[2],
            nonfinite_pixels: measured.iter().flatten().filter(|x| !x.is_finite()).count() as u64,
            efficiency_rays: 1.0 / (rel_mse * counts.total() as f64),
            efficiency_seconds: 1.0 / (rel_mse * cpu),
            measure: "flux".into(),
            sensors: sensors_at
                .iter()
                .zip(&reference.flux)
                .map(|(s, r)| crate::results::CellSensor {
                    name: s.flux.name.clone(),
                    flux: s.flux.flux,
                    ci95_low: s.flux.ci95_low,
                    ci95_high: s.flux.ci95_high,
                    samples: s.flux.samples,
                    reference: *r,
                })
                .collect(),
            ..record_base(
                exp,
                c,
                entry,
                &scene.hash,
                Work {
                    width: sensors as u32,
                    height: 1,
                    spp: sensors_at.iter().map(|s| s.passes).max().unwrap_or(0),
                    counts,
                    lost,
                    wall,
                    cpu,
                    threads,
                },
                (reference.samples / transport::eye::SENSOR_BATCHES as u64).min(u32::MAX as u64)
                    as u32,
                &reference.estimator,
            )
        };
        let image = Image {
            width: sensors as u32,
            height: 1,
            pixels: measured
                .iter()
                .map(|f| glam::Vec3::new(f[0] as f32, f[1] as f32, f[2] as f32))
                .collect(),
        };
        done(c, rec, &image)?;
    }
    Ok(true)
}

/// The work a cell's measurement took.
struct Work {
    width: u32,
    height: u32,
    spp: u32,
    counts: geometry::RayCounts,
    lost: transport::Lost,
    wall: f64,
    cpu: f64,
    threads: usize,
}

/// A cell's record with everything but its errors (those are "not measured" here: an image
/// measurement fills them in, a flux measurement those that apply to it).
#[allow(clippy::too_many_arguments)]
fn record_base(
    exp: &Experiment,
    c: &Cell,
    entry: &crate::experiment::SchemeEntry,
    scene_hash: &str,
    work: Work,
    reference_spp: u32,
    reference_estimator: &str,
) -> CellRecord {
    let rays: Rays = work.counts.into();
    let (kind, amount) = budget_parts(&c.budget);
    CellRecord {
        experiment: exp.name.clone(),
        cell: c.index as u64,
        scene: exp.scenes[c.scene].path.clone(),
        scene_name: exp.scenes[c.scene].name.clone(),
        scene_hash: scene_hash.to_string(),
        width: work.width,
        height: work.height,
        scheme: entry.name.clone(),
        scheme_family: entry.family.clone(),
        params: entry.params.clone(),
        budget_kind: kind.to_string(),
        budget: amount,
        seed: c.seed,
        max_depth: exp.max_depth,
        roulette_depth: c.roulette_depth,
        sampler: exp.sampler.to_string(),
        spp: work.spp,
        rays: rays.total,
        rays_camera: rays.camera,
        rays_eye_extension: rays.eye_extension,
        rays_light_extension: rays.light_extension,
        rays_shadow: rays.shadow,
        wall_seconds: work.wall,
        cpu_seconds: work.cpu,
        threads: work.threads,
        mse: f64::NAN,
        rel_mse: f64::NAN,
        rel_mse_trimmed: f64::NAN,
        trimmed_pixels: 0,
        flip: f64::NAN,
        flip_ppd: f64::NAN,
        flip_start_exposure: f64::NAN,
        flip_stop_exposure: f64::NAN,
        flip_exposures: 0,
        ssim: f64::NAN,
        display_exposure: f64::NAN,
        bias_r: f64::NAN,
        bias_g: f64::NAN,
        bias_b: f64::NAN,
        lost_nonfinite: work.lost.nonfinite,
        lost_weightless: work.lost.weightless,
        lost_overflow: work.lost.overflow,
        nonfinite_pixels: 0,
        efficiency_rays: f64::NAN,
        efficiency_seconds: f64::NAN,
        reference_spp,
        reference_estimator: reference_estimator.to_string(),
        grdf_version: VERSION.to_string(),
        measure: "image".into(),
        sensors: Vec::new(),
        learning: None,
    }
}

/// Renders one job, calling `done` with each finished cell's record (and image) in budget
/// order as the render passes each budget. Cells in `skip` are rendered through (the render
/// must pass their budgets anyway) but not reported. Returns false if interrupted.
#[allow(clippy::too_many_arguments)]
pub fn run_job(
    exp: &Experiment,
    job: &Job,
    reference: &(Image, ReferenceInfo),
    pool: &rayon::ThreadPool,
    threads: usize,
    skip: &HashSet<usize>,
    bar: Option<&ProgressBar>,
    done: &mut dyn FnMut(&Cell, CellRecord, &Image) -> Result<(), String>,
) -> Result<bool, String> {
    let scene = &exp.loaded[job.scene];
    let entry = &exp.schemes[job.scheme];
    let scheme = transport::parse_scheme(&entry.name)?;
    let settings = exp.settings(job);
    let prepared = pool
        .install(|| metrics::Reference::new(&reference.0))
        .map_err(|e| format!("{}: {e}", exp.scenes[job.scene].path))?;
    let pending: Vec<&Cell> = job
        .cells
        .iter()
        .filter(|c| !skip.contains(&c.index))
        .collect();
    // A scheme with a pilot learns from a share of its cell's budget, so each cell is a
    // render of its own; other jobs are one render measured at each budget.
    if pending.is_empty() {
        return Ok(true);
    }
    let per_cell = scheme.learning().is_some_and(|l| l.moments);
    let groups: Vec<Vec<&Cell>> = if per_cell {
        pending.iter().map(|c| vec![*c]).collect()
    } else {
        vec![pending]
    };
    let (w, h) = (scene.camera.width, scene.camera.height);
    let cells_total = groups.iter().map(Vec::len).sum::<usize>().max(1);
    let mut cells_done = 0;
    for pending in groups {
        let mut render = Render::new(scene, scheme.as_ref(), settings.clone());
        let share = crate::render::pilot_share(&render, exp.pilot)?;
        let pilot = crate::render::pilot_budget(pending[0].budget, share);
        let budgets: Vec<Budget> = pending.iter().map(|c| c.budget).collect();
        let mut open: Vec<&Cell> = pending;
        // Each cell is measured once the render passes its budget; the time spent on metrics
        // is not the render's (see `Spent`). Progress: cells done plus the least spent share of
        // the open ones.
        let mut hook = |render: &Render<'_>, spent: &Spent| -> Result<ControlFlow<()>, String> {
            let (reached, still): (Vec<&Cell>, Vec<&Cell>) =
                open.iter().partition(|c| spent.reached(c.budget));
            open = still;
            for c in reached {
                let image = Image {
                    width: w,
                    height: h,
                    pixels: render.image(),
                };
                let m = pool
                    .install(|| metrics::compute_against(&image, &prepared))
                    .map_err(|e| format!("{}: {e}", exp.scenes[c.scene].path))?;
                let (wall, cpu) = (spent.wall_seconds, spent.cpu_seconds);
                let rec = CellRecord {
                    mse: m.mse,
                    rel_mse: m.rel_mse,
                    rel_mse_trimmed: m.rel_mse_trimmed,
                    trimmed_pixels: m.trimmed_pixels,
                    flip: m.flip,
                    flip_ppd: crate::flip::DEFAULT_PPD as f64,
                    flip_start_exposure: m.flip_start_exposure,
                    flip_stop_exposure: m.flip_stop_exposure,
                    flip_exposures: m.flip_exposures,
                    ssim: m.ssim,
                    display_exposure: m.display_exposure,
                    bias_r: m.bias[0],
                    bias_g: m.bias[1],
                    bias_b: m.bias[2],
                    nonfinite_pixels: m.nonfinite,
                    efficiency_rays: 1.0 / (m.rel_mse * render.counts.total() as f64),
                    efficiency_seconds: 1.0 / (m.rel_mse * cpu),
                    learning: crate::results::LearningRecord::of(render, share),
                    ..record_base(
                        exp,
                        c,
                        entry,
                        &scene.hash,
                        Work {
                            width: w,
                            height: h,
                            spp: render.passes,
                            counts: render.counts,
                            lost: render.lost,
                            wall,
                            cpu,
                            threads,
                        },
                        reference.1.spp,
                        &reference.1.estimator,
                    )
                };
                done(c, rec, &image)?;
                cells_done += 1;
            }
            if let Some(b) = bar {
                let f = open
                    .iter()
                    .map(|c| spent.fraction(c.budget))
                    .fold(1.0, f64::min);
                let f = if open.is_empty() { 0.0 } else { f };
                b.set_position(((cells_done as f64 + f) / cells_total as f64 * 1000.0) as u64);
            }
            Ok(ControlFlow::Continue(()))
        };
        let ran = run_passes(&mut render, &budgets, Some(pilot), pool, None, &mut hook)?;
        if ran.interrupted {
            return Ok(false);
        }
    }
    Ok(true)
}

/// Runs a sweep (see the module documentation).
pub fn run(exp: &Experiment, opts: &SweepOptions) -> Result<SweepSummary, String> {
    let t_start = Instant::now();
    let ref_dir = opts
        .reference_dir
        .clone()
        .unwrap_or_else(|| exp.reference_dir.clone());
    let (references, flux_references) = match exp.measure {
        Measure::Image => (load_references(exp, &ref_dir)?, Vec::new()),
        Measure::Flux => (Vec::new(), load_flux_references(exp, &ref_dir)?),
    };
    let _references = crate::inputs::protect(exp.loaded.iter().flat_map(|s| {
        let name = crate::reference::scene_name(s);
        let p = crate::reference::ReferencePaths::new(&ref_dir, &name);
        [
            p.image,
            p.info,
            p.checkpoint,
            crate::flux::reference_path(&ref_dir, &name),
        ]
    }));
    crate::inputs::check_output(&results_path(&opts.out))?;
    std::fs::create_dir_all(&opts.out)
        .map_err(|e| format!("cannot create {}: {e}", opts.out.display()))?;
    let results_file = results_path(&opts.out);
    let (mut writer, existing) = ResultsWriter::open(&results_file)?;

    // Results of an older version of a scene in the same file would mix two experiments.
    for r in &existing.records {
        if let Some(i) = exp.scenes.iter().position(|s| s.path == r.scene)
            && exp.loaded[i].hash != r.scene_hash
        {
            return Err(format!(
                "{} holds results for {} made with scene hash {}…, but the scene now hashes to {}…; use a new --out directory",
                results_file.display(),
                r.scene,
                &r.scene_hash[..12.min(r.scene_hash.len())],
                &exp.loaded[i].hash[..12]
            ));
        }
    }
    // Records of an older grdf without the perceptual metrics would leave holes in every table.
    let old = existing
        .records
        .iter()
        .filter(|r| r.lacks_perceptual_metrics())
        .count();
    if old > 0 {
        return Err(format!(
            "{} holds {old} result(s) written before grdf measured flip, ssim and rel_mse_trimmed; use a new --out directory (grdf merge and grdf plot still read them)",
            results_file.display()
        ));
    }
    let done_keys: HashSet<_> = existing.records.iter().map(|r| r.key()).collect();
    let jobs = shard_jobs(exp, opts.shard);
    let cells: usize = jobs.iter().map(|j| j.cells.len()).sum();
    let skip: HashSet<usize> = jobs
        .iter()
        .flat_map(|j| &j.cells)
        .filter(|c| done_keys.contains(&exp.cell_key(c)))
        .map(|c| c.index)
        .collect();
    let todo: Vec<&Job> = jobs
        .iter()
        .filter(|j| j.cells.iter().any(|c| !skip.contains(&c.index)))
        .collect();

    // Keep a copy of the experiment beside its results.
    let copy = serde_json::to_string_pretty(&exp.file).map_err(|e| e.to_string())?;
    crate::atomic::write_atomic_bytes(opts.out.join("experiment.json"), copy.as_bytes())?;

    let pool = crate::render::pool(opts.threads)?;
    let terminal = std::io::stderr().is_terminal();
    let multi = MultiProgress::with_draw_target(if opts.show && terminal {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    });
    let overall = multi.add(progress::bar(cells as u64, "cells"));
    overall.set_position(skip.len() as u64);
    if opts.show {
        let shard = opts
            .shard
            .map_or(String::new(), |(k, n)| format!(" (shard {k}/{n})"));
        eprintln!(
            "{}: {} cells{shard}, {} already in {}, {} jobs to run",
            exp.name,
            cells,
            skip.len(),
            results_file.display(),
            todo.len()
        );
    }
    let mut ran = 0usize;
    let mut interrupted = false;
    let mut run_result = Ok(());
    for (k, job) in todo.iter().enumerate() {
        if opts.stop_after_jobs.is_some_and(|n| k >= n) || progress::interrupted() {
            interrupted = true;
            break;
        }
        let label = format!(
            "{} {} seed {}",
            exp.scenes[job.scene].name, exp.schemes[job.scheme].name, job.seed
        );
        let bar = multi.add(progress::bar(1000, &label));
        let mut done = |c: &Cell, rec: CellRecord, img: &Image| -> Result<(), String> {
            if keeps_image(exp, c) {
                img.write_exr(image_path(&opts.out, exp, c), false)?;
            }
            writer.append(&rec)?;
            ran += 1;
            overall.inc(1);
            if opts.show && !terminal {
                eprintln!(
                    "[{}/{}] {} {} {} seed {}: {} spp, {:.3e} rays, relMSE {:.4e}, FLIP {:.4}, {:.2} s{}",
                    overall.position(),
                    cells,
                    rec.scene_name,
                    rec.scheme,
                    exp.budgets
                        .iter()
                        .find(|b| **b == c.budget)
                        .map_or(String::new(), |b| b.describe()),
                    rec.seed,
                    rec.spp,
                    rec.rays as f64,
                    rec.rel_mse,
                    rec.flip,
                    rec.wall_seconds,
                    crate::results::describe_lost(&rec.lost())
                );
            }
            Ok(())
        };
        let r = match exp.measure {
            Measure::Image => run_job(
                exp,
                job,
                &references[job.scene],
                &pool,
                opts.threads,
                &skip,
                Some(&bar),
                &mut done,
            ),
            Measure::Flux => run_flux_job(
                exp,
                job,
                &flux_references[job.scene],
                &pool,
                opts.threads,
                &skip,
                Some(&bar),
                &mut done,
            ),
        };
        bar.finish_and_clear();
        multi.remove(&bar);
        match r {
            Ok(true) => {}
            Ok(false) => {
                interrupted = true;
                break;
            }
            Err(e) => {
                run_result = Err(e);
                break;
            }
        }
    }
    overall.finish_and_clear();
    drop(writer);

    // The aggregate covers everything in the results file (also cells of other shards or
    // experiments written to the same directory).
    let all = results::read_results(&results_file, true)?;
    let aggregate = results::aggregate_path(&results_file);
    results::write_aggregate(&aggregate, &all.records)?;
    run_result?;
    if opts.show && exp.measure == Measure::Image {
        // The references' own noise against the smallest error measured, as `grdf paper`
        // checks it: a cell's relMSE is about its true relMSE plus the reference's own.
        for q in reference_quality(exp, &references, &all.records) {
            if let Some(f) = q.factor {
                eprintln!(
                    "reference {}: estimated relMSE {:.2e}, {f:.0}× below the smallest mean relMSE \
                     of a cell ({:.2e}, {}){}",
                    q.scene,
                    q.estimated_rel_mse.unwrap_or(f64::NAN),
                    q.smallest_cell_rel_mse,
                    q.smallest_cell,
                    if f < 10.0 {
                        ": WARNING, less than 10×: render a better reference"
                    } else {
                        ""
                    }
                );
            }
        }
    }
    let summary = SweepSummary {
        results: results_file,
        aggregate,
        cells,
        skipped: skip.len(),
        ran,
        interrupted,
        wall_seconds: t_start.elapsed().as_secs_f64(),
    };
    if opts.show {
        eprintln!(
            "{}: {} of {} cells run now, {} skipped (already done){}; {:.1} s; aggregate in {}",
            summary.results.display(),
            summary.ran,
            summary.cells,
            summary.skipped,
            if interrupted {
                ", INTERRUPTED: run the same command again to resume"
            } else {
                ""
            },
            summary.wall_seconds,
            summary.aggregate.display()
        );
    }
    Ok(summary)
}

/// How a scene's reference compares with the smallest error measured against it.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ReferenceQuality {
    pub scene: String,
    pub estimator: String,
    pub spp: u32,
    pub estimated_rel_mse: Option<f64>,
    /// The smallest mean (over seeds) relMSE of a (scheme, budget) of this scene.
    pub smallest_cell_rel_mse: f64,
    pub smallest_cell: String,
    /// smallest_cell_rel_mse / estimated_rel_mse (≥ 10 wanted).
    pub factor: Option<f64>,
}

/// [`ReferenceQuality`] of every scene.
pub fn reference_quality(
    exp: &Experiment,
    references: &[(Image, ReferenceInfo)],
    records: &[CellRecord],
) -> Vec<ReferenceQuality> {
    let agg = crate::results::aggregate(records);
    exp.scenes
        .iter()
        .zip(references)
        .map(|(scene, (_, info))| {
            let best = agg
                .iter()
                .filter(|a| a.scene_name == scene.name)
                .filter_map(|a| {
                    a.rel_mse_mean
                        .map(|m| (m, format!("{} at {} {}", a.scheme, a.budget, a.budget_kind)))
                })
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .unwrap_or((f64::NAN, String::new()));
            ReferenceQuality {
                scene: scene.name.clone(),
                estimator: info.estimator.clone(),
                spp: info.spp,
                estimated_rel_mse: info.estimated_rel_mse,
                smallest_cell_rel_mse: best.0,
                smallest_cell: best.1,
                factor: info
                    .estimated_rel_mse
                    .map(|e| best.0 / e)
                    .filter(|f| f.is_finite()),
            }
        })
        .collect()
}

/// Lists the cells of a shard (for `grdf sweep --list`).
pub fn list(exp: &Experiment, shard: Option<(usize, usize)>) -> Vec<String> {
    shard_jobs(exp, shard)
        .iter()
        .flat_map(|j| j.cells.clone())
        .map(|c| {
            // The roulette depth only where it is not the default alone.
            let roulette = if exp.roulette_depths == [1] {
                String::new()
            } else {
                format!("  roulette_depth {}", c.roulette_depth)
            };
            format!(
                "{:5} job {:4}  {}  {}  {}{roulette}  seed {}",
                c.index,
                c.job,
                exp.scenes[c.scene].path,
                exp.schemes[c.scheme].name,
                c.budget.describe(),
                c.seed
            )
        })
        .collect()
}

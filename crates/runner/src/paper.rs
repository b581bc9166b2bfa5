//! `grdf paper`: the test A / test B comparison of Lafortune & Willems (1994) end to end.
//!
//! It runs the built-in experiment — exactly `experiments/paper-ab.json`, compiled in, with
//! every budget multiplied by `--budget` — through the sweep code into `OUT/` (so it resumes
//! like any sweep), then writes
//! - `OUT/figure-a.png`, `OUT/figure-b.png`: for each scene, the first seed's images of every
//!   scheme side by side at the largest (equal-rays) budget, each labelled with its scheme, rays
//!   and errors (relMSE, trimmed relMSE, HDR-ꟻLIP, SSIM) with its HDR-ꟻLIP error map under
//!   it, and the reference last; the EXRs beside them in `OUT/figure-a/`;
//! - `OUT/SCENE-relmse-vs-rays.{svg,png}`, `OUT/SCENE-relmse-vs-seconds.{svg,png}`,
//!   `OUT/SCENE-flip-vs-rays.{svg,png}` and `OUT/table.md` (see [`crate::noise_plots`]);
//! - `OUT/results.jsonl`, `OUT/aggregate.jsonl` (the sweep's);
//! - `OUT/summary.md` and `OUT/summary.json`: per scene and budget, the ratio PT / scheme of
//!   every metric in [`METRICS`] with a 95% confidence interval, and per scene and scheme
//!   whether the verdict (less noise / alike / more noise) depends on the metric.
//!
//! The ratio's interval: renders of one seed are paired (same seed, same budget); with
//! `d_i = ln(relMSE_PT,i / relMSE_X,i)` over the n seeds, the Student-t interval (n−1 degrees of
//! freedom) of the mean of `d` is exponentiated. It is an interval for the geometric mean of the
//! per-seed ratios. A second ratio divides out the small differences in rays that whole passes
//! leave: `ln((relMSE·rays)_PT / (relMSE·rays)_X)`, the efficiency ratio at equal work.
//!
//! Every metric is an error (larger is worse) except SSIM, a similarity; its ratio is taken of
//! `1 − SSIM`, so that for every metric a ratio above 1 means the scheme is closer to the
//! reference than path tracing. A ratio's interval above 1 is "less noise", below 1 "more
//! noise", containing 1 "alike".

use crate::experiment::{Cell, Experiment, ExperimentFile, Images};
use crate::figure::{FigureStyle, Panel, write_side_by_side};
use crate::image::Image;
use crate::ratios::{fmt_interval as interval, log_ratio_interval};
use crate::results::{CellKey, CellRecord};
use crate::stats;
use crate::sweep::{self, ReferenceQuality, SweepOptions, reference_quality};
use serde::Serialize;
use std::collections::HashSet;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The built-in experiment: `experiments/paper-ab.json`.
pub const PAPER_AB_JSON: &str = include_str!("../../../experiments/paper-ab.json");

/// Options of `grdf paper`.
#[derive(Clone, Debug)]
pub struct PaperOptions {
    /// Multiplies every budget.
    pub budget: f64,
    pub out: PathBuf,
    pub threads: usize,
    /// Replaces the experiment's scenes (e.g. to try it on another scene).
    pub scenes: Option<Vec<String>>,
    /// Replaces the number of seeds.
    pub seeds: Option<u64>,
    pub reference_dir: Option<PathBuf>,
    /// Exposure of the figures in stops (None: automatic per figure, see
    /// [`crate::image::auto_exposure`]).
    pub exposure: Option<f32>,
    pub show: bool,
}

impl PaperOptions {
    pub fn new(out: impl Into<PathBuf>) -> PaperOptions {
        PaperOptions {
            budget: 1.0,
            out: out.into(),
            threads: 0,
            scenes: None,
            seeds: None,
            reference_dir: None,
            exposure: None,
            show: false,
        }
    }
}

/// The built-in experiment file, parsed.
pub fn paper_experiment_file() -> Result<ExperimentFile, String> {
    serde_json::from_str(PAPER_AB_JSON)
        .map_err(|e| format!("built-in experiments/paper-ab.json: {e}"))
}

/// The built-in experiment with the options applied.
pub fn paper_experiment(opts: &PaperOptions) -> Result<Experiment, String> {
    let mut file = paper_experiment_file()?;
    if let Some(s) = &opts.scenes {
        file.scenes = s.clone();
    }
    if let Some(n) = opts.seeds {
        file.seeds = serde_json::Value::from(n);
    }
    file.images = Some(Images::FirstSeed);
    let mut exp = Experiment::from_file(
        file,
        "built-in experiment paper-ab (experiments/paper-ab.json)",
        "paper-ab",
    )?;
    exp.scale_budgets(opts.budget)?;
    Ok(exp)
}

/// The metrics whose PT / scheme ratios the summary gives: (key in [`MetricRatio::metric`],
/// name in tables).
pub const METRICS: &[(&str, &str)] = &[
    ("rel_mse", "relMSE"),
    ("rel_mse_trimmed", "relMSE trimmed 0.1 %"),
    ("flip", "HDR-FLIP"),
    ("one_minus_ssim", "1 − SSIM"),
];

/// A record's value of one of [`METRICS`] (an error: larger is worse).
pub fn metric_value(r: &CellRecord, metric: &str) -> f64 {
    match metric {
        "rel_mse" => r.rel_mse,
        "rel_mse_trimmed" => r.rel_mse_trimmed,
        "flip" => r.flip,
        "one_minus_ssim" => 1.0 - r.ssim,
        _ => f64::NAN,
    }
}

/// PT / scheme ratio of one metric, paired by seed, with its interval and verdict.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MetricRatio {
    /// A key of [`METRICS`].
    pub metric: String,
    /// Means over seeds of the metric for path tracing and for the scheme.
    pub pt: f64,
    pub scheme: f64,
    /// Geometric mean over seeds of metric_PT / metric_scheme, with its 95% interval.
    pub ratio: f64,
    pub ratio_lo: Option<f64>,
    pub ratio_hi: Option<f64>,
    /// [`verdict_word`] of the interval.
    pub verdict: &'static str,
}

/// A PT / scheme ratio with its interval.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Ratio {
    pub scene: String,
    pub scheme: String,
    pub budget_kind: String,
    pub budget: f64,
    pub seeds: usize,
    pub pt_rel_mse: f64,
    pub scheme_rel_mse: f64,
    pub pt_rays: f64,
    pub scheme_rays: f64,
    /// Geometric mean over seeds of relMSE_PT / relMSE_scheme, with its 95% interval.
    pub ratio: f64,
    pub ratio_lo: Option<f64>,
    pub ratio_hi: Option<f64>,
    /// The same for relMSE·rays (equal-work efficiency ratio).
    pub work_ratio: f64,
    pub work_ratio_lo: Option<f64>,
    pub work_ratio_hi: Option<f64>,
    /// The ratio of every metric of [`METRICS`] (relMSE first, the same as `ratio`).
    pub metrics: Vec<MetricRatio>,
    /// Whether the metrics' verdicts differ (seeds enough for every interval).
    pub verdict_depends_on_metric: bool,
}

/// Ratios PT / every other scheme, per scene and budget, from records paired by seed.
pub fn ratios(records: &[CellRecord]) -> Vec<Ratio> {
    let Some(pt) = records
        .iter()
        .find(|r| r.scheme_family == "path-tracing")
        .map(|r| r.scheme.clone())
    else {
        return Vec::new();
    };
    crate::ratios::pair_by_seed(records, &pt)
        .into_iter()
        .map(|p| {
            let pairs = &p.pairs;
            let a: Vec<f64> = pairs.iter().map(|(p, _)| p.rel_mse).collect();
            let b: Vec<f64> = pairs.iter().map(|(_, x)| x.rel_mse).collect();
            let aw: Vec<f64> = pairs
                .iter()
                .map(|(p, _)| p.rel_mse * p.rays as f64)
                .collect();
            let bw: Vec<f64> = pairs
                .iter()
                .map(|(_, x)| x.rel_mse * x.rays as f64)
                .collect();
            let (ratio, ratio_lo, ratio_hi) = log_ratio_interval(&a, &b);
            let (work_ratio, work_ratio_lo, work_ratio_hi) = log_ratio_interval(&aw, &bw);
            let metrics: Vec<MetricRatio> = METRICS
                .iter()
                .map(|(m, _)| {
                    let pa: Vec<f64> = pairs.iter().map(|(p, _)| metric_value(p, m)).collect();
                    let xa: Vec<f64> = pairs.iter().map(|(_, x)| metric_value(x, m)).collect();
                    let (ratio, lo, hi) = log_ratio_interval(&pa, &xa);
                    MetricRatio {
                        metric: m.to_string(),
                        pt: stats::mean(&pa),
                        scheme: stats::mean(&xa),
                        ratio,
                        ratio_lo: lo,
                        ratio_hi: hi,
                        verdict: verdict_word(lo, hi),
                    }
                })
                .collect();
            let words: Vec<&str> = metrics.iter().map(|m| m.verdict).collect();
            let verdict_depends_on_metric =
                !words.contains(&"too few seeds") && words.iter().any(|w| *w != words[0]);
            Ratio {
                scene: p.scene.to_string(),
                scheme: p.scheme.to_string(),
                budget_kind: p.budget_kind.to_string(),
                budget: p.budget,
                seeds: pairs.len(),
                pt_rel_mse: stats::mean(&a),
                scheme_rel_mse: stats::mean(&b),
                pt_rays: stats::mean(&pairs.iter().map(|(p, _)| p.rays as f64).collect::<Vec<_>>()),
                scheme_rays: stats::mean(
                    &pairs.iter().map(|(_, x)| x.rays as f64).collect::<Vec<_>>(),
                ),
                ratio,
                ratio_lo,
                ratio_hi,
                work_ratio,
                work_ratio_lo,
                work_ratio_hi,
                metrics,
                verdict_depends_on_metric,
            }
        })
        .collect()
}

/// What a ratio interval says.
pub fn verdict(lo: Option<f64>, hi: Option<f64>) -> &'static str {
    match (lo, hi) {
        (Some(l), _) if l > 1.0 => "less noise than path tracing",
        (_, Some(h)) if h < 1.0 => "more noise than path tracing",
        (Some(_), Some(_)) => "no significant difference from path tracing",
        _ => "too few seeds for an interval",
    }
}

/// The verdict of a ratio interval in a word or two: `less noise` (interval above 1), `more
/// noise` (below 1), `alike` (containing 1), `too few seeds` (no interval).
pub fn verdict_word(lo: Option<f64>, hi: Option<f64>) -> &'static str {
    match (lo, hi) {
        (Some(l), _) if l > 1.0 => "less noise",
        (_, Some(h)) if h < 1.0 => "more noise",
        (Some(_), Some(_)) => "alike",
        _ => "too few seeds",
    }
}

/// The figure's name for a scene: `figure-a` for `test-a`, else `figure-SCENE`.
pub fn figure_name(scene: &str) -> String {
    format!("figure-{}", scene.strip_prefix("test-").unwrap_or(scene))
}

/// `Figure A` for `test-a`, else `Figure SCENE`.
pub fn figure_title(scene: &str) -> String {
    match scene.strip_prefix("test-") {
        Some(x) => format!("Figure {}", x.to_uppercase()),
        None => format!("Figure {scene}"),
    }
}

/// The summary written by `grdf paper` (also as `summary.json`).
#[derive(Clone, Debug, Serialize)]
pub struct PaperSummary {
    pub grdf_version: &'static str,
    pub budget_factor: f64,
    pub seeds: usize,
    pub sampler: String,
    pub max_depth: i32,
    pub threads: usize,
    pub wall_seconds: f64,
    pub cells: usize,
    pub ratios: Vec<Ratio>,
    pub figures: Vec<String>,
    pub plots: Vec<String>,
    pub reference_quality: Vec<ReferenceQuality>,
}

/// Runs `grdf paper`.
pub fn run(opts: &PaperOptions) -> Result<PaperSummary, String> {
    let t0 = Instant::now();
    let exp = paper_experiment(opts)?;
    let sweep_opts = SweepOptions {
        out: opts.out.clone(),
        shard: None,
        threads: opts.threads,
        reference_dir: opts.reference_dir.clone(),
        show: opts.show,
        stop_after_jobs: None,
    };
    let s = sweep::run(&exp, &sweep_opts)?;
    if s.interrupted {
        return Err(format!(
            "interrupted; {} of {} cells done; run the same command again to resume",
            s.skipped + s.ran,
            s.cells
        ));
    }
    // Only this experiment's cells (the directory may hold results of other budgets).
    let mine: HashSet<CellKey> = exp
        .jobs()
        .iter()
        .flat_map(|j| j.cells.clone())
        .map(|c| exp.cell_key(&c))
        .collect();
    let all = crate::results::read_results(&s.results, false)?;
    let records: Vec<CellRecord> = all
        .records
        .into_iter()
        .filter(|r| mine.contains(&r.key()))
        .collect();
    let mut dedup = HashSet::new();
    let records: Vec<CellRecord> = records
        .into_iter()
        .filter(|r| dedup.insert(r.key()))
        .collect();

    let plots = crate::noise_plots::plot_records(&records, &opts.out, "")?;
    let ref_dir = opts
        .reference_dir
        .clone()
        .unwrap_or_else(|| exp.reference_dir.clone());
    let references = sweep::load_references(&exp, &ref_dir)?;
    let figures = write_figures(&exp, &records, &references, opts)?;

    let ratios = ratios(&records);
    let summary = PaperSummary {
        grdf_version: crate::provenance::VERSION,
        budget_factor: opts.budget,
        seeds: exp.seeds.len(),
        sampler: exp.sampler.to_string(),
        max_depth: exp.max_depth,
        threads: opts.threads,
        wall_seconds: t0.elapsed().as_secs_f64(),
        cells: records.len(),
        ratios,
        figures: figures.iter().map(|p| p.display().to_string()).collect(),
        plots: plots
            .files
            .iter()
            .map(|p| p.display().to_string())
            .collect(),
        reference_quality: reference_quality(&exp, &references, &records),
    };
    let md = summary_markdown(&exp, &summary, &records);
    crate::atomic::write_atomic_bytes(opts.out.join("summary.md"), md.as_bytes())?;
    let json = serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?;
    crate::atomic::write_atomic_bytes(opts.out.join("summary.json"), json.as_bytes())?;
    if opts.show {
        eprint!("{md}");
        eprintln!(
            "wrote {}/summary.md, figures, plots and results in {:.1} s",
            opts.out.display(),
            summary.wall_seconds
        );
    }
    Ok(summary)
}

/// The largest budget of the experiment (its equal-rays comparison).
fn figure_budget(exp: &Experiment) -> crate::render::Budget {
    use crate::render::Budget;
    let rank = |b: &Budget| match *b {
        Budget::Rays(n) => (2, n as f64),
        Budget::Spp(n) => (1, n as f64),
        Budget::Seconds(s) => (0, s),
    };
    *exp.budgets
        .iter()
        .max_by(|a, b| {
            let (ka, va) = rank(a);
            let (kb, vb) = rank(b);
            ka.cmp(&kb).then(va.total_cmp(&vb))
        })
        .expect("an experiment has budgets")
}

fn write_figures(
    exp: &Experiment,
    records: &[CellRecord],
    references: &[(Image, crate::reference::ReferenceInfo)],
    opts: &PaperOptions,
) -> Result<Vec<PathBuf>, String> {
    let budget = figure_budget(exp);
    let seed = exp.seeds[0];
    let by_key = crate::results::by_key(records);
    let pool = crate::render::pool(opts.threads)?;
    let mut written = Vec::new();
    for (si, scene) in exp.scenes.iter().enumerate() {
        let name = figure_name(&scene.name);
        let exr_dir = opts.out.join(&name);
        let mut images: Vec<(Image, Vec<String>)> = Vec::new();
        for (ki, scheme) in exp.schemes.iter().enumerate() {
            let job = exp
                .jobs()
                .into_iter()
                .find(|j| j.scene == si && j.scheme == ki && j.seed == seed)
                .expect("the job exists");
            let cell: Cell = *job
                .cells
                .iter()
                .find(|c| c.budget == budget)
                .expect("the cell exists");
            let path = sweep::image_path(&opts.out, exp, &cell);
            let rec = by_key.get(&exp.cell_key(&cell)).ok_or_else(|| {
                format!("no result for {} {} seed {seed}", scene.path, scheme.name)
            })?;
            let img = match Image::read_exr(&path) {
                Ok(i) => i,
                Err(_) => {
                    // Not kept by an earlier run: render it again (same seed, same image).
                    let skip: HashSet<usize> = job
                        .cells
                        .iter()
                        .filter(|c| c.index != cell.index)
                        .map(|c| c.index)
                        .collect();
                    let mut got = None;
                    sweep::run_job(
                        exp,
                        &job,
                        &references[si],
                        &pool,
                        opts.threads,
                        &skip,
                        None,
                        &mut |_, _, img| {
                            got = Some(img.clone());
                            Ok(())
                        },
                    )?;
                    let img = got.ok_or("interrupted")?;
                    img.write_exr(&path, false)?;
                    img
                }
            };
            img.write_exr(
                exr_dir.join(format!("{}.exr", scheme.name.replace([':', ','], "_"))),
                false,
            )?;
            let mut caption = vec![
                scheme.name.clone(),
                format!("{:.3e} rays ({} spp)", rec.rays as f64, rec.spp),
            ];
            caption.extend(crate::figure::metric_caption_lines(
                rec.rel_mse,
                rec.rel_mse_trimmed,
                rec.flip,
                rec.ssim,
            ));
            images.push((img, caption));
        }
        let reference = &references[si];
        let flip_ref = pool.install(|| {
            crate::flip::FlipReference::new(&reference.0, crate::flip::DEFAULT_PPD)
                .map_err(|e| format!("{}: {e}", scene.path))
        })?;
        let mut maps = Vec::new();
        for (img, _) in &images {
            let m = pool.install(|| flip_ref.error_map(img))?;
            maps.push(crate::figure::Rgb8Image {
                width: m.width,
                height: m.height,
                data: m.to_magma_rgb8(),
            });
        }
        reference
            .0
            .write_exr(exr_dir.join("reference.exr"), false)?;
        images.push((
            reference.0.clone(),
            vec![
                "reference".into(),
                format!("{} {} spp", reference.1.estimator, reference.1.spp),
                format!("FLIP at {:.1} pixels/degree,", flip_ref.ppd),
                format!(
                    "{} exposures {:+.2}…{:+.2} stops",
                    flip_ref.exposures.count, flip_ref.exposures.start, flip_ref.exposures.stop
                ),
            ],
        ));
        let panels: Vec<Panel<'_>> = images
            .iter()
            .enumerate()
            .map(|(k, (i, c))| Panel {
                image: i,
                caption: c.clone(),
                error_map: maps.get(k),
            })
            .collect();
        let exposure = opts
            .exposure
            .unwrap_or_else(|| crate::image::auto_exposure(&reference.0));
        let style = FigureStyle {
            exposure,
            title: Some(format!(
                "{} ({}): path tracing vs bidirectional at equal rays ({}), seed {seed}, exposure {exposure:+} stops",
                figure_title(&scene.name),
                scene.name,
                budget.describe()
            )),
            ..Default::default()
        };
        let png = opts.out.join(format!("{name}.png"));
        write_side_by_side(&png, &panels, &style)?;
        written.push(png);
    }
    Ok(written)
}

fn summary_markdown(exp: &Experiment, s: &PaperSummary, records: &[CellRecord]) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# grdf paper: test A / test B, path tracing vs bidirectional at equal rays\n"
    );
    let _ = writeln!(
        md,
        "grdf {}; budget factor {}; {} seeds; {} sampler; max depth {}; {} cells; {:.1} s wall.\n",
        s.grdf_version, s.budget_factor, s.seeds, s.sampler, s.max_depth, s.cells, s.wall_seconds
    );
    let _ = writeln!(
        md,
        "Ratio = relMSE of path tracing / relMSE of the scheme (> 1: the scheme has less noise), the geometric mean over \
         seeds of the per-seed ratios (renders paired by seed), with a 95% interval: Student t on the mean of the log \
         ratios (n−1 degrees of freedom), exponentiated. Work ratio: the same for relMSE·rays, which divides out the \
         small difference in rays that whole passes leave at a rays budget.\n"
    );
    let _ = writeln!(
        md,
        "The same ratio PT / scheme, with the same interval, for every metric: relMSE; relMSE trimmed 0.1 % (the \
         0.1 % of pixels of largest relative squared error left out, so that a few fireflies do not decide it); \
         HDR-FLIP (the mean of the HDR-FLIP error map against the reference, at {:.1} pixels per degree, over the \
         exposures HDR-FLIP derives from the reference); 1 − SSIM (SSIM of the images tone mapped as in the figures). \
         Verdict: interval above 1 = less noise, below 1 = more noise, containing 1 = alike.\n",
        crate::flip::DEFAULT_PPD
    );
    let figure_budget = figure_budget(exp);
    let names: Vec<&str> = METRICS.iter().map(|(_, n)| *n).collect();
    for scene in &exp.scenes {
        let _ = writeln!(md, "## {} ({})\n", scene.name, scene.path);
        let _ = writeln!(
            md,
            "| budget | scheme | rays (mean) | relMSE PT | relMSE scheme | ratio PT/scheme [95% CI] | work ratio [95% CI] |"
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|---|");
        for r in s.ratios.iter().filter(|r| r.scene == scene.name) {
            let _ = writeln!(
                md,
                "| {} {} | {} | {:.3e} | {:.3e} | {:.3e} | {} | {} |",
                r.budget,
                r.budget_kind,
                r.scheme,
                r.scheme_rays,
                r.pt_rel_mse,
                r.scheme_rel_mse,
                interval(r.ratio, r.ratio_lo, r.ratio_hi),
                interval(r.work_ratio, r.work_ratio_lo, r.work_ratio_hi)
            );
        }
        let _ = writeln!(
            md,
            "\nEvery metric, PT value / scheme value and ratio PT/scheme [95% CI]:\n"
        );
        let _ = writeln!(md, "| budget | scheme | {} | verdicts |", names.join(" | "));
        let _ = writeln!(md, "|---|---|{}---|", "---|".repeat(names.len()));
        for r in s.ratios.iter().filter(|r| r.scene == scene.name) {
            let cells: Vec<String> = r
                .metrics
                .iter()
                .map(|m| {
                    format!(
                        "{:.3e} / {:.3e}: {}",
                        m.pt,
                        m.scheme,
                        interval(m.ratio, m.ratio_lo, m.ratio_hi)
                    )
                })
                .collect();
            let _ = writeln!(
                md,
                "| {} {} | {} | {} | {} |",
                r.budget,
                r.budget_kind,
                r.scheme,
                cells.join(" | "),
                if r.verdict_depends_on_metric {
                    "**depend on the metric**".to_string()
                } else {
                    format!("all {}", r.metrics.first().map_or("", |m| m.verdict))
                }
            );
        }
        let mut lost = transport::Lost::default();
        for r in records.iter().filter(|r| r.scene_name == scene.name) {
            lost += r.lost();
        }
        let _ = writeln!(
            md,
            "\nEstimates lost over all cells: {} non-finite, {} weightless, {} overflowing.\n",
            lost.nonfinite, lost.weightless, lost.overflow
        );
        let (kind, amount) = crate::experiment::budget_parts(&figure_budget);
        let at_figure: Vec<&Ratio> = s
            .ratios
            .iter()
            .filter(|r| r.scene == scene.name && r.budget_kind == kind && r.budget == amount)
            .collect();
        for r in &at_figure {
            let by: Vec<String> = r
                .metrics
                .iter()
                .zip(&names)
                .map(|(m, n)| {
                    format!(
                        "{} by {n} ({})",
                        m.verdict,
                        interval(m.ratio, m.ratio_lo, m.ratio_hi)
                    )
                })
                .collect();
            let _ = writeln!(
                md,
                "- at {}: {} has {} (ratio {}); {}: {}",
                figure_budget.describe(),
                r.scheme,
                verdict(r.ratio_lo, r.ratio_hi),
                interval(r.ratio, r.ratio_lo, r.ratio_hi),
                if r.verdict_depends_on_metric {
                    "the verdict depends on the metric"
                } else {
                    "the verdict does not depend on the metric"
                },
                by.join(", ")
            );
        }
        let depends: Vec<&str> = at_figure
            .iter()
            .filter(|r| r.verdict_depends_on_metric)
            .map(|r| r.scheme.as_str())
            .collect();
        let _ = writeln!(
            md,
            "- {}: at {}, the verdict depends on the metric for {}.",
            scene.name,
            figure_budget.describe(),
            if depends.is_empty() {
                "no scheme".to_string()
            } else {
                depends.join(", ")
            }
        );
        let _ = writeln!(md);
    }
    let _ = writeln!(md, "## Reference quality\n");
    let _ = writeln!(
        md,
        "A cell's relMSE against a noisy reference is about its true relMSE plus the reference's own; the reference \
         should be at least 10× below the smallest cell relMSE. The reference's own relMSE is estimated from its per-pass \
         variance (`estimated_rel_mse` in its JSON; conservative with the sobol sampler).\n"
    );
    let _ = writeln!(
        md,
        "| scene | reference | spp | estimated relMSE | smallest mean relMSE of a cell | factor | |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|");
    for q in &s.reference_quality {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.3e} ({}) | {} | {} |",
            q.scene,
            q.estimator,
            q.spp,
            q.estimated_rel_mse
                .map_or("–".into(), |v| format!("{v:.3e}")),
            q.smallest_cell_rel_mse,
            q.smallest_cell,
            q.factor.map_or("–".into(), |f| format!("{f:.1}×")),
            match q.factor {
                Some(f) if f >= 10.0 => "ok",
                Some(_) => "**too noisy: add samples with `grdf reference`**",
                None => "unknown",
            }
        );
    }
    let _ = writeln!(md);
    let _ = writeln!(
        md,
        "Figures: {}. Plots: {}.",
        s.figures.join(", "),
        s.plots.join(", ")
    );
    md
}

/// Where `grdf paper` writes by default.
pub fn default_out() -> &'static Path {
    Path::new("out/paper")
}

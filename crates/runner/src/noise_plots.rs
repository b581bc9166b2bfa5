//! `grdf plot RESULTS.jsonl --out DIR [--baseline SCHEME]`: noise-versus-work plots from sweep
//! results: for each scene, log-log relMSE against rays and against CPU seconds and HDR-ꟻLIP
//! against rays, one curve per scheme, points at the mean over seeds with 95% confidence-
//! interval bars, as SVG and PNG; with several scenes also small multiples of all scenes in one
//! PNG per plot kind (`all-relmse-vs-rays.png`, `all-relmse-vs-seconds.png`,
//! `all-flip-vs-rays.png`); a Markdown table of the aggregate (`DIR/table.md`), best scheme
//! first at each budget; and with `--baseline` the paired relMSE ratios baseline / scheme per
//! scene and budget (`DIR/ratios.md`, `DIR/ratios.json`).
use crate::plot::{Plot, PlotPoint};
use crate::results::{self, AggregateRecord, CellRecord};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Files written by [`plot_records`].
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct PlotFiles {
    pub files: Vec<PathBuf>,
}

fn series_label(a: &AggregateRecord, several_settings: bool) -> String {
    if several_settings {
        format!(
            "{} (depth {}, roulette from {}, {})",
            a.scheme, a.max_depth, a.roulette_depth, a.sampler
        )
    } else {
        a.scheme.clone()
    }
}

/// The file-name stem of a plot: the scene name, made safe.
fn safe(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Plots of the aggregate of `records` into `dir`: `SCENE-relmse-vs-rays.{svg,png}`,
/// `SCENE-relmse-vs-seconds.{svg,png}` and (when the records have it) `SCENE-flip-vs-rays.{svg,png}`
/// per scene, and `table.md`.
pub fn plot_records(
    records: &[CellRecord],
    dir: &Path,
    title_prefix: &str,
) -> Result<PlotFiles, String> {
    if records.is_empty() {
        return Err("no results to plot".into());
    }
    let agg = results::aggregate(records);
    let mut by_scene: BTreeMap<&str, Vec<&AggregateRecord>> = BTreeMap::new();
    for a in &agg {
        by_scene.entry(&a.scene_name).or_default().push(a);
    }
    let mut files = PlotFiles::default();
    // Small-multiples panels per plot kind, in scene order.
    let mut tiles: BTreeMap<&str, Vec<Vec<u8>>> = BTreeMap::new();
    for (scene, rows) in &by_scene {
        let settings: std::collections::BTreeSet<_> = rows
            .iter()
            .map(|a| (a.max_depth, a.roulette_depth, a.sampler.clone()))
            .collect();
        let several = settings.len() > 1;
        // Curves in order of first appearance of the scheme in the results (the experiment's order).
        let mut order: Vec<String> = Vec::new();
        for r in records.iter().filter(|r| r.scene_name == *scene) {
            for a in rows.iter().filter(|a| {
                a.scheme == r.scheme
                    && a.max_depth == r.max_depth
                    && a.roulette_depth == r.roulette_depth
                    && a.sampler == r.sampler
            }) {
                let l = series_label(a, several);
                if !order.contains(&l) {
                    order.push(l);
                }
            }
        }
        let n_seeds = rows.iter().map(|a| a.n).max().unwrap_or(0);
        type Getter = fn(&AggregateRecord) -> (Option<f64>, Option<f64>, Option<f64>);
        let relmse: Getter = |a| (a.rel_mse_mean, a.rel_mse_lo, a.rel_mse_hi);
        let flip: Getter = |a| (a.flip_mean, a.flip_lo, a.flip_hi);
        let has_flip = rows.iter().any(|a| a.flip_mean.is_some());
        let rays_label = "rays traced (camera + extension + shadow)";
        let plots = [
            ("rays", rays_label, "relmse-vs-rays", "relative MSE", relmse),
            (
                "seconds",
                "CPU seconds",
                "relmse-vs-seconds",
                "relative MSE",
                relmse,
            ),
            ("rays", rays_label, "flip-vs-rays", "HDR-FLIP", flip),
        ];
        for (axis, x_label, file, y_label, get) in plots {
            if file == "flip-vs-rays" && !has_flip {
                continue;
            }
            let mut plot = Plot::new(
                format!(
                    "{title_prefix}{scene}: {} vs {axis} (mean, 95% CI over {n_seeds} seeds)",
                    if y_label == "relative MSE" {
                        "relative MSE"
                    } else {
                        "mean HDR-FLIP error"
                    }
                ),
                x_label,
                y_label,
            );
            for label in &order {
                let mut pts: Vec<PlotPoint> = rows
                    .iter()
                    .filter(|a| series_label(a, several) == *label)
                    .filter_map(|a| {
                        let x = if axis == "rays" {
                            a.rays_mean
                        } else {
                            a.cpu_seconds_mean
                        }?;
                        let (y, lo, hi) = get(a);
                        let y = y?;
                        Some(PlotPoint {
                            x,
                            y,
                            y_lo: lo.unwrap_or(y),
                            y_hi: hi.unwrap_or(y),
                        })
                    })
                    .collect();
                pts.sort_by(|a, b| a.x.total_cmp(&b.x));
                plot = plot.with_series(label.clone(), pts);
            }
            let stem = format!("{}-{file}", safe(scene));
            let svg = dir.join(format!("{stem}.svg"));
            let png = dir.join(format!("{stem}.png"));
            plot.write_svg(&svg)?;
            plot.write_png(&png)?;
            files.files.push(svg);
            files.files.push(png);
            if by_scene.len() > 1 {
                let mut small = plot.clone();
                small.title = format!("{scene} ({n_seeds} seeds)");
                (small.width, small.height) = TILE;
                tiles.entry(file).or_default().push(small.to_rgb8()?.0);
            }
        }
    }
    for (file, panels) in &tiles {
        let (w, h, rgb) = tile_rgb8(panels, TILE, TILE_COLUMNS);
        let path = dir.join(format!("all-{file}.png"));
        crate::image::write_png_rgb8(&path, w, h, &rgb)?;
        files.files.push(path);
    }
    let table = dir.join("table.md");
    crate::atomic::write_atomic_bytes(&table, table_markdown(&agg).as_bytes())?;
    files.files.push(table);
    Ok(files)
}

/// Size of one small-multiples panel and panels per row.
const TILE: (u32, u32) = (600, 400);
const TILE_COLUMNS: usize = 3;

/// Lays out RGB8 panels of size `tile` in rows of `columns` on white.
fn tile_rgb8(panels: &[Vec<u8>], tile: (u32, u32), columns: usize) -> (u32, u32, Vec<u8>) {
    let cols = columns.min(panels.len()).max(1);
    let rows = panels.len().div_ceil(cols);
    let (tw, th) = (tile.0 as usize, tile.1 as usize);
    let (w, h) = (cols * tw, rows * th);
    let mut out = vec![255u8; w * h * 3];
    for (i, p) in panels.iter().enumerate() {
        let (x0, y0) = ((i % cols) * tw, (i / cols) * th);
        for y in 0..th {
            let src = &p[y * tw * 3..(y + 1) * tw * 3];
            let start = ((y0 + y) * w + x0) * 3;
            out[start..start + tw * 3].copy_from_slice(src);
        }
    }
    (w as u32, h as u32, out)
}

fn fmt_opt(x: Option<f64>) -> String {
    x.map_or("–".into(), |v| format!("{v:.4e}"))
}

fn ci(m: Option<f64>, lo: Option<f64>, hi: Option<f64>) -> String {
    match (m, lo, hi) {
        (Some(m), Some(l), Some(h)) => format!("{m:.4e} [{l:.3e}, {h:.3e}]"),
        (m, _, _) => fmt_opt(m),
    }
}

/// The aggregate as Markdown: one table per scene and budget, schemes by mean relMSE.
pub fn table_markdown(agg: &[AggregateRecord]) -> String {
    let mut s = String::new();
    type Group = (String, String, u64, i32, u32, String);
    let mut groups: BTreeMap<Group, Vec<&AggregateRecord>> = BTreeMap::new();
    for a in agg {
        groups
            .entry((
                a.scene_name.clone(),
                a.budget_kind.clone(),
                a.budget.to_bits(),
                a.max_depth,
                a.roulette_depth,
                a.sampler.clone(),
            ))
            .or_default()
            .push(a);
    }
    let _ = writeln!(s, "# Aggregate over seeds (mean [95% CI])\n");
    for ((scene, kind, bits, depth, roulette, sampler), mut rows) in groups {
        rows.sort_by(|a, b| {
            a.rel_mse_mean
                .unwrap_or(f64::INFINITY)
                .total_cmp(&b.rel_mse_mean.unwrap_or(f64::INFINITY))
        });
        let _ = writeln!(
            s,
            "## {scene}, budget {} {kind}, max_depth {depth}, roulette_depth {roulette}, {sampler} sampler\n",
            f64::from_bits(bits)
        );
        let _ = writeln!(
            s,
            "| scheme | seeds | spp | rays | relMSE | relMSE trimmed 0.1 % | HDR-FLIP | SSIM | MSE | 1/(relMSE·rays) | CPU s | estimates lost |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|");
        for a in rows {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                a.scheme,
                a.n,
                a.spp_mean.map_or("–".into(), |v| format!("{v:.1}")),
                fmt_opt(a.rays_mean),
                ci(a.rel_mse_mean, a.rel_mse_lo, a.rel_mse_hi),
                ci(
                    a.rel_mse_trimmed_mean,
                    a.rel_mse_trimmed_lo,
                    a.rel_mse_trimmed_hi
                ),
                ci(a.flip_mean, a.flip_lo, a.flip_hi),
                ci(a.ssim_mean, a.ssim_lo, a.ssim_hi),
                fmt_opt(a.mse_mean),
                ci(
                    a.efficiency_rays_mean,
                    a.efficiency_rays_lo,
                    a.efficiency_rays_hi
                ),
                a.cpu_seconds_mean.map_or("–".into(), |v| format!("{v:.2}")),
                a.lost_nonfinite + a.lost_weightless + a.lost_overflow
            );
        }
        let _ = writeln!(s);
    }
    s
}

/// Runs `grdf plot`; with `baseline`, also the paired ratios against that scheme.
pub fn run(results_path: &Path, out: &Path, baseline: Option<&str>) -> Result<PlotFiles, String> {
    let _inputs = crate::inputs::guard(
        [results_path],
        [
            out.join("table.md"),
            out.join("ratios.md"),
            out.join("ratios.json"),
        ],
    )?;
    let r = results::read_results(results_path, false)?;
    if r.truncated_bytes > 0 {
        eprintln!(
            "warning: {}: ignoring an incomplete last line",
            results_path.display()
        );
    }
    if let Some(b) = baseline
        && !r.records.iter().any(|c| c.scheme == b)
    {
        let mut names: Vec<&str> = r.records.iter().map(|c| c.scheme.as_str()).collect();
        names.sort();
        names.dedup();
        return Err(format!(
            "--baseline {b}: no such scheme in {} (it has: {})",
            results_path.display(),
            names.join(", ")
        ));
    }
    let mut files = plot_records(&r.records, out, "")?;
    if let Some(b) = baseline {
        let ratios = crate::ratios::paired_ratios(&r.records, b);
        let md = out.join("ratios.md");
        let json = out.join("ratios.json");
        crate::atomic::write_atomic_bytes(&md, crate::ratios::ratios_markdown(&ratios).as_bytes())?;
        let text = serde_json::to_string_pretty(&ratios).map_err(|e| e.to_string())?;
        crate::atomic::write_atomic_bytes(&json, text.as_bytes())?;
        files.files.push(md);
        files.files.push(json);
    }
    for f in &files.files {
        eprintln!("wrote {}", f.display());
    }
    Ok(files)
}

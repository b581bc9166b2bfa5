//! `grdf merge` (duplicates kept once, conflicts refused, truncated inputs tolerated),
//! `grdf plot` (files written) and `grdf paper` end to end on tiny scenes.

mod common;

use runner::experiment::Experiment;
use runner::results::{self, CellRecord};
use runner::sweep::{self, SweepOptions};
use serde_json::json;
use std::path::{Path, PathBuf};

fn small_sweep(d: &Path) -> (PathBuf, Vec<CellRecord>) {
    let (f, c, r) = common::tiny_setup(d);
    let p = common::write_experiment(
        d,
        "small",
        json!({
            "scenes": [f, c],
            "schemes": ["path-tracing", "balance"],
            "budgets": {"spp": [1, 2, 4]},
            "seeds": 2,
            "reference_dir": r
        }),
    );
    let exp = Experiment::load(&p).unwrap();
    let mut o = SweepOptions::new(d.join("out"));
    o.threads = 1;
    let s = sweep::run(&exp, &o).unwrap();
    let recs = results::read_results(&s.results, false).unwrap().records;
    (s.results, recs)
}

#[test]
fn merge_keeps_identical_duplicates_once_and_refuses_conflicts() {
    let d = common::tmp("merge");
    let (path, recs) = small_sweep(&d);
    assert_eq!(recs.len(), 24);
    // Two overlapping files: first 16 and last 12 records; the overlap has other timings.
    let a = d.join("a.jsonl");
    let b = d.join("b.jsonl");
    results::write_results(&a, &recs[..16]).unwrap();
    let mut tail: Vec<CellRecord> = recs[12..].to_vec();
    for r in &mut tail {
        r.wall_seconds += 1.0;
        r.cpu_seconds += 1.0;
        r.threads = 7;
    }
    results::write_results(&b, &tail).unwrap();
    // An incomplete last line in one input is ignored.
    let mut bytes = std::fs::read(&b).unwrap();
    bytes.extend_from_slice(b"{\"experiment\":\"small\",\"cel");
    std::fs::write(&b, bytes).unwrap();
    let out = d.join("m/merged.jsonl");
    let m = runner::merge::run(&[a.clone(), b.clone()], &out, None).unwrap();
    assert_eq!((m.records, m.duplicates, m.truncated_inputs), (24, 4, 1));
    assert_eq!(m.aggregate, d.join("m/merged.aggregate.jsonl"));
    let merged = results::read_results(&out, false).unwrap().records;
    assert_eq!(common::numbers(&merged), common::numbers(&recs));
    assert_eq!(results::read_aggregate(&m.aggregate).unwrap().len(), 12);
    // Sorted by cell.
    assert!(merged.windows(2).all(|w| w[0].cell <= w[1].cell));

    // Merging rewrites every number exactly: the lines are the sweep's own, byte for byte.
    let again = d.join("again.jsonl");
    runner::merge::run(std::slice::from_ref(&path), &again, None).unwrap();
    let mut x: Vec<String> = std::fs::read_to_string(&path)
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    let mut y: Vec<String> = std::fs::read_to_string(&again)
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    x.sort();
    y.sort();
    assert_eq!(x, y);

    // A conflicting duplicate (same cell, other numbers) is an error naming both places.
    let mut bad = recs[3].clone();
    bad.rel_mse *= 1.5;
    let c = d.join("c.jsonl");
    results::write_results(&c, &[bad]).unwrap();
    let e = runner::merge::run(&[path.clone(), c.clone()], &d.join("m2.jsonl"), None).unwrap_err();
    assert!(
        e.contains("conflicting") && e.contains("rel_mse") && e.contains("c.jsonl"),
        "{e}"
    );
    assert!(!d.join("m2.jsonl").exists());
}

#[test]
fn plot_writes_svg_png_and_table() {
    let d = common::tmp("plot");
    let (path, _) = small_sweep(&d);
    let out = d.join("plots");
    let files = runner::noise_plots::run(&path, &out, None).unwrap();
    for scene in ["furnace8", "cornell12"] {
        for kind in ["relmse-vs-rays", "relmse-vs-seconds", "flip-vs-rays"] {
            let svg = out.join(format!("{scene}-{kind}.svg"));
            let png = out.join(format!("{scene}-{kind}.png"));
            assert!(files.files.contains(&svg) && files.files.contains(&png));
            let text = std::fs::read_to_string(&svg).unwrap();
            assert!(
                text.contains("<svg") && text.contains("balance") && text.contains("path-tracing")
            );
            let (w, h, _) = runner::image::read_png_rgb8(&png).unwrap();
            assert!(w >= 200 && h >= 150);
        }
    }
    let table = std::fs::read_to_string(out.join("table.md")).unwrap();
    assert!(table.contains("| balance |") && table.contains("cornell12"));
    // Two scenes: small multiples side by side, one panel per scene.
    for kind in ["relmse-vs-rays", "relmse-vs-seconds"] {
        let png = out.join(format!("all-{kind}.png"));
        assert!(files.files.contains(&png));
        let (w, h, _) = runner::image::read_png_rgb8(&png).unwrap();
        assert_eq!((w, h), (1200, 400), "{kind}");
    }
    assert!(!out.join("ratios.md").exists());
    // With a baseline: paired ratios per scene and budget.
    let files = runner::noise_plots::run(&path, &out, Some("balance")).unwrap();
    assert!(files.files.contains(&out.join("ratios.md")));
    let md = std::fs::read_to_string(out.join("ratios.md")).unwrap();
    assert!(md.contains("relMSE ratio balance / scheme") && md.contains("| path-tracing |"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("ratios.json")).unwrap()).unwrap();
    let rows = json.as_array().unwrap();
    assert!(!rows.is_empty());
    for r in rows {
        assert_eq!(r["baseline"], "balance");
        assert_eq!(r["scheme"], "path-tracing");
        let (ratio, lo, hi) = (
            r["ratio"].as_f64().unwrap(),
            r["ratio_lo"].as_f64().unwrap(),
            r["ratio_hi"].as_f64().unwrap(),
        );
        // The geometric mean of the paired ratios lies inside its interval.
        assert!(lo <= ratio && ratio <= hi && ratio > 0.0, "{r}");
        let direct =
            r["baseline_rel_mse"].as_f64().unwrap() / r["scheme_rel_mse"].as_f64().unwrap();
        assert!((direct / ratio).ln().abs() < 1.0, "{r}");
    }
    let e = runner::noise_plots::run(&path, &out, Some("nonesuch")).unwrap_err();
    assert!(
        e.contains("--baseline nonesuch") && e.contains("balance"),
        "{e}"
    );
    // No results: a clear error.
    let empty = d.join("empty.jsonl");
    std::fs::write(&empty, "").unwrap();
    assert!(
        runner::noise_plots::run(&empty, &out, None)
            .unwrap_err()
            .contains("no results")
    );
}

/// Ratios pair the baseline with each scheme under the same setting: records of two roulette
/// depths give one ratio per depth, each from its own records.
#[test]
fn ratios_pair_within_one_setting() {
    let d = common::tmp("ratios-settings");
    let (_, recs) = small_sweep(&d);
    let mut both = recs.clone();
    for r in &recs {
        let mut x = r.clone();
        x.roulette_depth = 3;
        if x.scheme == "path-tracing" {
            x.rel_mse *= 2.0;
        }
        both.push(x);
    }
    let one = runner::ratios::paired_ratios(&recs, "balance");
    let two = runner::ratios::paired_ratios(&both, "balance");
    assert!(!one.is_empty());
    assert_eq!(two.len(), 2 * one.len());
    for r in &one {
        let at = |k| {
            two.iter()
                .find(|x| {
                    (
                        x.scene.as_str(),
                        x.budget_kind.as_str(),
                        x.budget,
                        x.roulette_depth,
                    ) == (r.scene.as_str(), r.budget_kind.as_str(), r.budget, k)
                })
                .unwrap()
        };
        assert_eq!(at(1).ratio, r.ratio);
        assert!((at(3).ratio / r.ratio - 0.5).abs() < 1e-9, "{:?}", at(3));
        assert_eq!(at(3).seeds, r.seeds);
    }
    let md = runner::ratios::ratios_markdown(&two);
    assert!(md.contains("roulette_depth 1") && md.contains("roulette_depth 3"));
    assert!(!runner::ratios::ratios_markdown(&one).contains("roulette_depth"));
}

#[test]
fn paper_runs_end_to_end_on_tiny_scenes() {
    let d = common::tmp("paper");
    let a = common::tiny_scene(&d, "cornell-box", "test-a", 12);
    let b = common::tiny_scene(&d, "furnace", "test-b", 8);
    common::reference(&d, &a, 8);
    let r = common::reference(&d, &b, 8);
    let mut o = runner::paper::PaperOptions::new(d.join("paper"));
    o.scenes = Some(vec![a.display().to_string(), b.display().to_string()]);
    o.reference_dir = Some(r);
    o.budget = 0.0006; // base budget 4e6 rays -> 2400 rays
    o.seeds = Some(3);
    o.threads = 1;
    let s = runner::paper::run(&o).unwrap();
    let out = d.join("paper");
    for f in [
        "figure-a.png",
        "figure-b.png",
        "figure-a/path-tracing.exr",
        "figure-a/balance.exr",
        "figure-a/reference.exr",
        "test-a-relmse-vs-rays.svg",
        "test-b-relmse-vs-seconds.png",
        "test-a-flip-vs-rays.svg",
        "test-b-flip-vs-rays.png",
        "results.jsonl",
        "aggregate.jsonl",
        "summary.md",
        "summary.json",
        "table.md",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    // 2 scenes x 4 schemes x 3 budgets x 3 seeds.
    assert_eq!(s.cells, 72);
    // Ratios: 3 schemes vs PT at 3 budgets per scene, with intervals.
    assert_eq!(s.ratios.len(), 2 * 3 * 3);
    assert!(
        s.ratios
            .iter()
            .all(|r| r.seeds == 3 && r.ratio > 0.0 && r.ratio_lo.is_some())
    );
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(
        md.contains("## test-a") && md.contains("ratio PT/scheme") && md.contains("log ratios")
    );
    // Every metric's ratio, and per test whether the verdict depends on the metric.
    let keys: Vec<&str> = runner::paper::METRICS.iter().map(|(k, _)| *k).collect();
    assert_eq!(
        keys,
        ["rel_mse", "rel_mse_trimmed", "flip", "one_minus_ssim"]
    );
    for r in &s.ratios {
        let got: Vec<&str> = r.metrics.iter().map(|m| m.metric.as_str()).collect();
        assert_eq!(got, keys);
        assert_eq!(r.metrics[0].ratio, r.ratio);
        for m in &r.metrics {
            assert!(m.ratio > 0.0 && m.ratio_lo.is_some(), "{r:?}");
            assert_eq!(
                m.verdict,
                runner::paper::verdict_word(m.ratio_lo, m.ratio_hi)
            );
        }
        let words: Vec<&str> = r.metrics.iter().map(|m| m.verdict).collect();
        assert_eq!(
            r.verdict_depends_on_metric,
            words.iter().any(|w| *w != words[0])
        );
    }
    for scene in ["test-a", "test-b"] {
        assert!(
            md.contains(&format!("- {scene}: at "))
                && md.contains("the verdict depends on the metric for"),
            "{md}"
        );
    }
    assert!(
        md.contains("HDR-FLIP") && md.contains("relMSE trimmed 0.1 %") && md.contains("1 − SSIM")
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["ratios"][0]["metrics"][2]["metric"], "flip");
    // Every record has the new metrics, in range.
    let recs = results::read_results(&out.join("results.jsonl"), false)
        .unwrap()
        .records;
    for r in &recs {
        assert!(r.flip > 0.0 && r.flip < 1.0, "{}", r.flip);
        assert!(r.ssim > -1.0 && r.ssim < 1.0, "{}", r.ssim);
        // (Under 1000 pixels nothing is left out: equal to rounding.)
        assert!(r.rel_mse_trimmed <= r.rel_mse * (1.0 + 1e-12) && r.rel_mse_trimmed > 0.0);
        assert!(r.flip_exposures >= 2 && (r.flip_ppd - 67.02).abs() < 0.01);
        assert!(!r.lacks_perceptual_metrics());
    }
    // Rerunning resumes: nothing to render, same numbers.
    let s2 = runner::paper::run(&o).unwrap();
    assert_eq!(s2.cells, 72);
    assert_eq!(
        s2.ratios.iter().map(|r| r.ratio).collect::<Vec<_>>(),
        s.ratios.iter().map(|r| r.ratio).collect::<Vec<_>>()
    );
}

/// Records written before the perceptual metrics (no `flip`, `ssim`, `rel_mse_trimmed`…) still
/// load, merge, aggregate and plot (the new metrics as NaN / null); a sweep refuses to add new
/// records to such a file.
#[test]
fn records_without_the_perceptual_metrics_load_and_are_not_resumed() {
    let d = common::tmp("old-records");
    let (_, recs) = small_sweep(&d);
    let new_keys = [
        "rel_mse_trimmed",
        "trimmed_pixels",
        "flip",
        "flip_ppd",
        "flip_start_exposure",
        "flip_stop_exposure",
        "flip_exposures",
        "ssim",
        "display_exposure",
    ];
    let mut text = String::new();
    for r in &recs {
        let mut v = serde_json::to_value(r).unwrap();
        for k in new_keys {
            assert!(v.as_object_mut().unwrap().remove(k).is_some(), "{k}");
        }
        text += &serde_json::to_string(&v).unwrap();
        text.push('\n');
    }
    let old_dir = d.join("old");
    std::fs::create_dir_all(&old_dir).unwrap();
    let old = old_dir.join("results.jsonl");
    std::fs::write(&old, &text).unwrap();
    let back = results::read_results(&old, false).unwrap().records;
    assert_eq!(back.len(), recs.len());
    for (b, r) in back.iter().zip(&recs) {
        assert!(b.flip.is_nan() && b.ssim.is_nan() && b.rel_mse_trimmed.is_nan());
        assert!(b.lacks_perceptual_metrics());
        assert_eq!((b.rel_mse, b.mse, b.trimmed_pixels), (r.rel_mse, r.mse, 0));
    }
    let agg = results::aggregate(&back);
    assert!(
        agg.iter()
            .all(|a| a.flip_mean.is_none() && a.rel_mse_mean.is_some())
    );
    // An old aggregate line (without the new fields) reads too.
    let agg_line = {
        let mut v = serde_json::to_value(&agg[0]).unwrap();
        for k in ["flip", "ssim", "rel_mse_trimmed"] {
            for s in ["mean", "lo", "hi"] {
                v.as_object_mut().unwrap().remove(&format!("{k}_{s}"));
            }
        }
        serde_json::to_string(&v).unwrap()
    };
    let agg_path = d.join("old.aggregate.jsonl");
    std::fs::write(&agg_path, agg_line + "\n").unwrap();
    assert!(
        results::read_aggregate(&agg_path).unwrap()[0]
            .flip_mean
            .is_none()
    );
    // merge and plot read them.
    let m = runner::merge::run(std::slice::from_ref(&old), &d.join("m.jsonl"), None).unwrap();
    assert_eq!(m.records, recs.len());
    let plots = runner::noise_plots::run(&old, &d.join("plots"), None).unwrap();
    // No HDR-FLIP in them: no HDR-FLIP plot, the relMSE plots as before.
    assert!(
        plots
            .files
            .iter()
            .all(|f| !f.to_string_lossy().contains("flip"))
    );
    assert!(d.join("plots/cornell12-relmse-vs-rays.svg").exists());
    // A sweep does not mix them with new records: a clear error, nothing appended.
    let (f, c, r) = (
        d.join("furnace8.json"),
        d.join("cornell12.json"),
        d.join("ref"),
    );
    let p = common::write_experiment(
        &d,
        "small",
        json!({
            "scenes": [f, c],
            "schemes": ["path-tracing", "balance"],
            "budgets": {"spp": [1, 2, 4, 8]},
            "seeds": 2,
            "reference_dir": r
        }),
    );
    let exp = Experiment::load(&p).unwrap();
    let e = sweep::run(&exp, &SweepOptions::new(&old_dir)).unwrap_err();
    assert!(
        e.contains("results.jsonl")
            && e.contains("written before grdf measured flip")
            && e.contains("new --out"),
        "{e}"
    );
    assert_eq!(std::fs::read_to_string(&old).unwrap(), text);
}

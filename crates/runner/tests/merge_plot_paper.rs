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
    let files = runner::plot_cmd::run(&path, &out, None).unwrap();
    for scene in ["furnace8", "cornell12"] {
        for kind in ["relmse-vs-rays", "relmse-vs-seconds"] {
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
    let files = runner::plot_cmd::run(&path, &out, Some("balance")).unwrap();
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
    let e = runner::plot_cmd::run(&path, &out, Some("nonesuch")).unwrap_err();
    assert!(
        e.contains("--baseline nonesuch") && e.contains("balance"),
        "{e}"
    );
    // No results: a clear error.
    let empty = d.join("empty.jsonl");
    std::fs::write(&empty, "").unwrap();
    assert!(
        runner::plot_cmd::run(&empty, &out, None)
            .unwrap_err()
            .contains("no results")
    );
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
    // Rerunning resumes: nothing to render, same numbers.
    let s2 = runner::paper::run(&o).unwrap();
    assert_eq!(s2.cells, 72);
    assert_eq!(
        s2.ratios.iter().map(|r| r.ratio).collect::<Vec<_>>(),
        s.ratios.iter().map(|r| r.ratio).collect::<Vec<_>>()
    );
}

//! Sweeps: shards union to the unsharded run, resuming skips finished cells, an incomplete last
//! line (a kill mid-write) is ignored and cut off, results load as flat JSON lines, the
//! aggregate is right, references are required and stale ones refused, roulette depths are an
//! axis whose cells render as they say.

mod common;

use runner::experiment::Experiment;
use runner::results::{self, CellRecord};
use runner::sweep::{self, SweepOptions};
use serde_json::json;
use std::path::Path;

fn experiment(dir: &Path, f: &Path, c: &Path, refdir: &Path) -> Experiment {
    let p = common::write_experiment(
        dir,
        "tiny",
        json!({
            "scenes": [f, c],
            "schemes": ["path-tracing", {"name": "extended-pt", "grid": {"w": [0.5]}}, "balance"],
            "budgets": {"spp": [1, 3], "rays": [600]},
            "seeds": 3,
            "reference_dir": refdir,
            "images": "first_seed"
        }),
    );
    Experiment::load(&p).unwrap()
}

fn opts(out: &Path) -> SweepOptions {
    let mut o = SweepOptions::new(out);
    o.threads = 1;
    o
}

fn read(out: &Path) -> Vec<CellRecord> {
    results::read_results(&sweep::results_path(out), false)
        .unwrap()
        .records
}

#[test]
fn shards_union_equals_unsharded_run() {
    let d = common::tmp("sweep-shards");
    let (f, c, r) = common::tiny_setup(&d);
    let exp = experiment(&d, &f, &c, &r);
    let full = sweep::run(&exp, &opts(&d.join("full"))).unwrap();
    assert_eq!(
        (full.cells, full.ran, full.skipped, full.interrupted),
        (54, 54, 0, false)
    );
    let all = read(&d.join("full"));
    assert_eq!(all.len(), 54);

    let n = 4;
    let mut union = Vec::new();
    let mut sizes = Vec::new();
    for k in 1..=n {
        let mut o = opts(&d.join(format!("shard{k}")));
        o.shard = Some((k, n));
        o.threads = 2; // thread count must not change any number
        let s = sweep::run(&exp, &o).unwrap();
        let recs = read(&d.join(format!("shard{k}")));
        assert_eq!(recs.len(), s.cells);
        sizes.push(s.cells);
        union.extend(recs);
    }
    assert!(sizes.iter().all(|&s| s > 0), "{sizes:?}");
    assert_eq!(union.len(), all.len());
    // Cell for cell the same numbers (timing fields aside), and the same cell indices.
    assert_eq!(common::numbers(&union), common::numbers(&all));
    let mut a: Vec<u64> = all.iter().map(|r| r.cell).collect();
    let mut b: Vec<u64> = union.iter().map(|r| r.cell).collect();
    a.sort();
    b.sort();
    assert_eq!(a, b);
    assert_eq!(a, (0..54).collect::<Vec<u64>>());

    // Merging the shards gives the unsharded aggregate (timing aside).
    let inputs: Vec<_> = (1..=n)
        .map(|k| sweep::results_path(&d.join(format!("shard{k}"))))
        .collect();
    let merged = d.join("merged/results.jsonl");
    let m = runner::merge::run(&inputs, &merged, None).unwrap();
    assert_eq!((m.records, m.duplicates), (54, 0));
    let strip = |p: &Path| -> Vec<serde_json::Value> {
        results::read_aggregate(p)
            .unwrap()
            .into_iter()
            .map(|a| {
                let mut v = serde_json::to_value(a).unwrap();
                let o = v.as_object_mut().unwrap();
                o.retain(|k, _| !k.contains("seconds"));
                v
            })
            .collect()
    };
    assert_eq!(
        strip(&d.join("merged/aggregate.jsonl")),
        strip(&full.aggregate)
    );
}

#[test]
fn cells_match_separate_renders() {
    // A job measures all its budgets from one render; each must equal a render of its own.
    let d = common::tmp("sweep-separate");
    let (f, c, r) = common::tiny_setup(&d);
    let exp = experiment(&d, &f, &c, &r);
    let mut o = opts(&d.join("out"));
    o.shard = Some((2, 18)); // 18 jobs: only job 1 = furnace, path-tracing, seed 1
    sweep::run(&exp, &o).unwrap();
    let recs = read(&d.join("out"));
    assert_eq!(recs.len(), 3);
    let scene = scene::load(&f).unwrap();
    let (reference, _) = runner::reference::load_reference_in(&r, &scene).unwrap();
    for rec in &recs {
        assert_eq!((rec.scheme.as_str(), rec.seed), ("path-tracing", 1));
        let budget = match rec.budget_kind.as_str() {
            "spp" => runner::render::Budget::Spp(rec.budget as u32),
            _ => runner::render::Budget::Rays(rec.budget as u64),
        };
        let scheme = transport::parse_scheme("path-tracing").unwrap();
        let settings = transport::RenderSettings {
            seed: 1,
            max_depth: -1,
            sampler: transport::SamplerKind::Independent,
            russian_roulette: true,
            roulette_depth: 1,
            strategy_images: None,
            planned_spp: None,
        };
        let alone =
            runner::render::render(&scene, scheme.as_ref(), settings, budget, None, 1, None)
                .unwrap();
        let m = runner::metrics::compute(&alone.image, &reference).unwrap();
        assert_eq!(alone.passes, rec.spp);
        assert_eq!(alone.counts.total(), rec.rays);
        assert_eq!(m.rel_mse, rec.rel_mse);
        assert_eq!(m.bias, [rec.bias_r, rec.bias_g, rec.bias_b]);
    }
}

#[test]
fn roulette_depths_are_an_axis_of_the_sweep() {
    let d = common::tmp("sweep-roulette");
    let (_, c, r) = common::tiny_setup(&d);
    let p = common::write_experiment(
        &d,
        "rr",
        json!({
            "scenes": [c],
            "schemes": ["path-tracing"],
            "budgets": {"spp": [4]},
            "seeds": 2,
            "roulette_depth": [3, 1],
            "reference_dir": r,
        }),
    );
    let exp = Experiment::load(&p).unwrap();
    assert_eq!(exp.cell_count(), 4);
    // Jobs in the order scene, scheme, roulette depth, seed.
    let jobs: Vec<(u32, u64)> = exp
        .jobs()
        .iter()
        .map(|j| (j.roulette_depth, j.seed))
        .collect();
    assert_eq!(jobs, [(3, 0), (3, 1), (1, 0), (1, 1)]);
    sweep::run(&exp, &opts(&d.join("out"))).unwrap();
    let recs = read(&d.join("out"));
    assert_eq!(recs.len(), 4);
    let scene = scene::load(&c).unwrap();
    let scheme = transport::parse_scheme("path-tracing").unwrap();
    for rec in &recs {
        let job = exp
            .jobs()
            .into_iter()
            .find(|j| (j.roulette_depth, j.seed) == (rec.roulette_depth, rec.seed))
            .unwrap();
        let alone = runner::render::render(
            &scene,
            scheme.as_ref(),
            exp.settings(&job),
            runner::render::Budget::Spp(4),
            None,
            1,
            None,
        )
        .unwrap();
        assert_eq!(alone.counts.total(), rec.rays, "{}", rec.key());
    }
    let rays = |k: u32| -> u64 {
        recs.iter()
            .filter(|r| r.roulette_depth == k)
            .map(|r| r.rays)
            .sum()
    };
    assert!(rays(1) < rays(3), "roulette from depth 3 traces more rays");
    // One aggregate per roulette depth.
    let agg = results::aggregate(&recs);
    let mut depths: Vec<u32> = agg.iter().map(|a| a.roulette_depth).collect();
    depths.sort();
    assert_eq!(depths, [1, 3]);
    assert!(agg.iter().all(|a| a.n == 2));
}

#[test]
fn resume_skips_done_cells_and_ignores_a_truncated_line() {
    let d = common::tmp("sweep-resume");
    let (f, c, r) = common::tiny_setup(&d);
    let exp = experiment(&d, &f, &c, &r);
    let reference = {
        sweep::run(&exp, &opts(&d.join("ref-run"))).unwrap();
        read(&d.join("ref-run"))
    };

    // Interrupted after 5 jobs: 15 cells written.
    let out = d.join("out");
    let mut o = opts(&out);
    o.stop_after_jobs = Some(5);
    let s = sweep::run(&exp, &o).unwrap();
    assert!(s.interrupted);
    assert_eq!(s.ran, 15);
    assert_eq!(read(&out).len(), 15);

    // A kill in the middle of writing a line leaves an incomplete last line.
    let path = sweep::results_path(&out);
    let text = std::fs::read_to_string(&path).unwrap();
    let last = text.lines().last().unwrap().to_string();
    let cut = &last[..last.len() / 2];
    let without_last: String = text.lines().take(14).map(|l| format!("{l}\n")).collect();
    std::fs::write(&path, format!("{without_last}{cut}")).unwrap();
    let rr = results::read_results(&path, false).unwrap();
    assert_eq!(rr.records.len(), 14);
    assert_eq!(rr.truncated_bytes, cut.len());

    // Resume: the 14 complete cells are skipped, everything else runs, the cut line is gone.
    let s = sweep::run(&exp, &opts(&out)).unwrap();
    assert_eq!((s.skipped, s.ran, s.interrupted), (14, 40, false));
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.ends_with('\n'));
    assert_eq!(text.lines().count(), 54);
    assert!(
        text.lines()
            .all(|l| serde_json::from_str::<CellRecord>(l).is_ok())
    );
    assert_eq!(common::numbers(&read(&out)), common::numbers(&reference));

    // A third run has nothing to do.
    let s = sweep::run(&exp, &opts(&out)).unwrap();
    assert_eq!((s.skipped, s.ran), (54, 0));

    // Kept images: the first seed's, one per cell.
    let imgs = std::fs::read_dir(out.join("images/furnace8"))
        .unwrap()
        .count();
    assert_eq!(imgs, 3 * 3);

    // A corrupt line in the middle is an error naming the file and line.
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    lines[3] = "{\"not\": \"a record\"}".into();
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    let e = sweep::run(&exp, &opts(&out)).unwrap_err();
    assert!(e.contains("results.jsonl:4"), "{e}");
}

#[test]
fn records_are_flat_and_aggregate_is_right() {
    let d = common::tmp("sweep-records");
    let (f, c, r) = common::tiny_setup(&d);
    let exp = experiment(&d, &f, &c, &r);
    let s = sweep::run(&exp, &opts(&d.join("out"))).unwrap();
    let text = std::fs::read_to_string(&s.results).unwrap();
    for line in text.lines() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        for (k, x) in v.as_object().unwrap() {
            // Flat: only `params` is an object; numbers are numbers.
            assert!(!x.is_array(), "{k}");
            assert!(!x.is_object() || k == "params", "{k}");
        }
        for k in [
            "rel_mse",
            "mse",
            "bias_r",
            "rays",
            "spp",
            "wall_seconds",
            "cpu_seconds",
            "efficiency_rays",
            "seed",
            "budget",
        ] {
            assert!(v[k].is_number(), "{k} in {line}");
        }
        let rec: CellRecord = serde_json::from_str(line).unwrap();
        assert_eq!(
            rec.rays,
            rec.rays_camera + rec.rays_eye_extension + rec.rays_light_extension + rec.rays_shadow
        );
        assert!((rec.efficiency_rays * rec.rel_mse * rec.rays as f64 - 1.0).abs() < 1e-9);
        if rec.budget_kind == "rays" {
            assert!(rec.rays >= 600);
        }
    }
    let recs = read(&d.join("out"));
    let agg = results::read_aggregate(&s.aggregate).unwrap();
    assert_eq!(agg.len(), 54 / 3);
    let a = agg
        .iter()
        .find(|a| {
            a.scene_name == "cornell12"
                && a.scheme == "balance"
                && a.budget_kind == "spp"
                && a.budget == 3.0
        })
        .unwrap();
    let xs: Vec<f64> = recs
        .iter()
        .filter(|r| {
            r.scene_name == "cornell12"
                && r.scheme == "balance"
                && r.budget_kind == "spp"
                && r.budget == 3.0
        })
        .map(|r| r.rel_mse)
        .collect();
    assert_eq!((a.n, a.seeds.clone()), (3, vec![0, 1, 2]));
    let ci = runner::stats::confidence_interval(&xs).unwrap();
    assert!((a.rel_mse_mean.unwrap() - ci.mean).abs() < 1e-15);
    assert!(
        (a.rel_mse_lo.unwrap() - ci.lo).abs() < 1e-15
            && (a.rel_mse_hi.unwrap() - ci.hi).abs() < 1e-15
    );
}

#[test]
fn missing_and_stale_references_are_refused() {
    let d = common::tmp("sweep-refs");
    let f = common::tiny_scene(&d, "furnace", "furnace8", 8);
    let c = common::tiny_scene(&d, "cornell-box", "cornell12", 12);
    let r = common::reference(&d, &f, 4);
    let exp = experiment(&d, &f, &c, &r);
    let e = sweep::run(&exp, &opts(&d.join("out"))).unwrap_err();
    assert!(e.contains("no reference") && e.contains("cornell12"), "{e}");
    common::reference(&d, &c, 4);
    // The scene changes after its reference was made.
    let text = std::fs::read_to_string(&f).unwrap().replace("0.8", "0.7");
    std::fs::write(&f, text).unwrap();
    let exp = experiment(&d, &f, &c, &r);
    let e = sweep::run(&exp, &opts(&d.join("out"))).unwrap_err();
    assert!(e.contains("stale") && e.contains("furnace8"), "{e}");
}

/// A `seconds` budget counts CPU seconds of the render (all threads), not wall-clock time: each
/// cell stops at the first pass past its budget in CPU time, whatever the thread count.
#[test]
fn seconds_budgets_are_cpu_seconds() {
    let d = common::tmp("cpu-seconds");
    let (f, c, r) = common::tiny_setup(&d);
    let p = common::write_experiment(
        &d,
        "cpu",
        json!({
            "scenes": [f, c],
            "schemes": ["balance"],
            "budgets": {"seconds": [0.15, 0.3]},
            "seeds": 1,
            "reference_dir": r
        }),
    );
    let exp = Experiment::load(&p).unwrap();
    let mut o = SweepOptions::new(d.join("out"));
    o.threads = 2;
    sweep::run(&exp, &o).unwrap();
    let recs = read(&d.join("out"));
    assert_eq!(recs.len(), 4);
    for r in &recs {
        assert_eq!(r.budget_kind, "seconds");
        assert!(
            r.cpu_seconds >= r.budget,
            "{}: {} CPU s for a budget of {} s",
            r.scene_name,
            r.cpu_seconds,
            r.budget
        );
    }
}

/// A flux experiment: every cell measures each sensor against `NAME.flux.json`, records the
/// sensors, computes its errors from them, resumes, and refuses scenes without sensors and
/// missing, malformed or stale flux references.
#[test]
fn flux_experiments_measure_sensors_against_their_reference() {
    let d = common::tmp("sweep-flux");
    let scene = d.join("squares.json");
    std::fs::copy(common::root().join("scenes/flux-squares.json"), &scene).unwrap();
    let refdir = d.join("ref");
    std::fs::create_dir_all(&refdir).unwrap();
    let exact = [0.6277684243304007, 0.6284560573148482];
    let write_ref = |names: [&str; 2], hash: Option<&str>| {
        let mut v = json!({"sensors": [
            {"name": names[0], "flux": [exact[0], exact[0], exact[0]]},
            {"name": names[1], "flux": [exact[1], exact[1], exact[1]]}
        ]});
        if let Some(h) = hash {
            v["scene_hash"] = h.into();
        }
        std::fs::write(refdir.join("squares.flux.json"), v.to_string()).unwrap();
    };
    write_ref(["detector", "wall"], None);
    let body = json!({
        "scenes": [&scene],
        "schemes": ["path-tracing", "balance"],
        "budgets": {"rays": [20000, 60000]},
        "seeds": 2,
        "measure": "flux",
        "reference_dir": &refdir,
        "images": "first_seed"
    });
    let exp = Experiment::load(&common::write_experiment(&d, "flux", body.clone())).unwrap();
    let out = d.join("out");
    let s = sweep::run(&exp, &opts(&out)).unwrap();
    assert_eq!((s.cells, s.ran), (8, 8));
    let recs = read(&out);
    assert_eq!(recs.len(), 8);
    for r in &recs {
        assert_eq!((r.measure.as_str(), r.width, r.height), ("flux", 2, 1));
        assert_eq!(r.reference_estimator, "analytic");
        assert_eq!(r.sensors.len(), 2);
        assert_eq!(r.sensors[0].name, "detector");
        assert!(r.sensors.iter().all(|s| s.samples >= 256));
        assert!(
            r.rays >= 2 * r.budget as u64,
            "{} rays for {}",
            r.rays,
            r.budget
        );
        let measured: Vec<[f64; 3]> = r.sensors.iter().map(|s| s.flux).collect();
        let (mse, rel, bias) = runner::flux::errors(&measured, &[[exact[0]; 3], [exact[1]; 3]]);
        assert_eq!((r.mse, r.rel_mse, r.bias_r), (mse, rel, bias[0]));
        assert!(rel > 0.0 && rel < 0.01, "relMSE {rel}");
        assert!(r.flip.is_nan() && !r.lacks_perceptual_metrics());
    }
    // The kept "image" is the fluxes, one pixel a sensor.
    let img =
        runner::image::Image::read_exr(sweep::image_path(&out, &exp, &exp.jobs()[0].cells[0]))
            .unwrap();
    assert_eq!((img.width, img.height), (2, 1));
    // Resuming skips every cell; the numbers do not depend on the thread count.
    let again = sweep::run(&exp, &opts(&out)).unwrap();
    assert_eq!((again.ran, again.skipped), (0, 8));
    let mut o = opts(&d.join("two-threads"));
    o.threads = 2;
    sweep::run(&exp, &o).unwrap();
    assert_eq!(
        common::numbers(&read(&d.join("two-threads"))),
        common::numbers(&recs)
    );

    // A reference without one of the scene's sensors, or of another version of the scene.
    write_ref(["detector", "floor"], None);
    let e = sweep::run(&exp, &opts(&d.join("o2"))).unwrap_err();
    assert!(
        e.contains("squares.flux.json") && e.contains("`wall`"),
        "{e}"
    );
    write_ref(["detector", "wall"], Some("0123456789abcdef0123"));
    let e = sweep::run(&exp, &opts(&d.join("o3"))).unwrap_err();
    assert!(e.contains("another version"), "{e}");
    std::fs::write(
        refdir.join("squares.flux.json"),
        "{\"sensors\": [{\"name\": 3}]}",
    )
    .unwrap();
    let e = sweep::run(&exp, &opts(&d.join("o4"))).unwrap_err();
    assert!(
        e.contains("squares.flux.json") && e.contains("sensors[0].name"),
        "{e}"
    );
    std::fs::remove_file(refdir.join("squares.flux.json")).unwrap();
    let e = sweep::run(&exp, &opts(&d.join("o5"))).unwrap_err();
    assert!(
        e.contains("no flux reference") && e.contains("grdf flux"),
        "{e}"
    );
    // A flux experiment over a scene without sensors.
    let mut no_sensor = body;
    no_sensor["scenes"] = json!([common::root().join("scenes/furnace.json")]);
    let p = common::write_experiment(&d, "flux-furnace", no_sensor);
    let e = Experiment::load(&p).err().unwrap();
    assert!(
        e.contains("scenes[0]") && e.contains("has no sensor"),
        "{e}"
    );
}

/// Learning schemes in a sweep: a scheme with a pilot renders each cell on its own (its pilot
/// is a share of that cell's budget), equal to a separate render with the same pilot; the
/// records say what was learned; optimal MIS, which has no pilot, measures nested budgets from
/// one render, as static schemes do.
#[test]
fn learning_schemes_in_sweeps() {
    let d = common::tmp("sweep-learning");
    let (_, c, r) = common::tiny_setup(&d);
    let p = common::write_experiment(
        &d,
        "learned",
        json!({
            "scenes": [&c],
            "schemes": ["variance-aware", "optimal"],
            "budgets": {"spp": [2, 8], "rays": [20000]},
            "seeds": [3],
            "pilot": 0.5,
            "reference_dir": &r
        }),
    );
    let exp = Experiment::load(&p).unwrap();
    assert_eq!(exp.pilot, Some(0.5));
    let out = d.join("out");
    sweep::run(&exp, &opts(&out)).unwrap();
    let recs = read(&out);
    assert_eq!(recs.len(), 6);
    let scene = scene::load(&c).unwrap();
    let (reference, _) = runner::reference::load_reference_in(&r, &scene).unwrap();
    for rec in &recs {
        let l = rec.learning.as_ref().expect("learning recorded");
        let budget = match rec.budget_kind.as_str() {
            "spp" => runner::render::Budget::Spp(rec.budget as u32),
            _ => runner::render::Budget::Rays(rec.budget as u64),
        };
        if rec.scheme == "variance-aware" {
            assert_eq!(l.pilot_share, 0.5);
            if rec.budget_kind == "spp" {
                assert_eq!(l.pilot_spp, (rec.budget as u32).div_ceil(2), "{l:?}");
            }
        } else {
            assert_eq!((l.pilot_spp, l.direct_estimates), (0, 12 * 12 * 6), "{l:?}");
        }
        let scheme = transport::parse_scheme(&rec.scheme).unwrap();
        let alone = runner::render::render(
            &scene,
            scheme.as_ref(),
            exp.settings(&exp.jobs()[0]),
            budget,
            Some(0.5),
            1,
            None,
        )
        .unwrap();
        let m = runner::metrics::compute(&alone.image, &reference).unwrap();
        assert_eq!(alone.passes, rec.spp, "{} {}", rec.scheme, rec.budget);
        assert_eq!(m.rel_mse, rec.rel_mse, "{} {}", rec.scheme, rec.budget);
        assert_eq!(alone.learning.as_ref(), Some(l));
    }
    // A pilot share outside [0, 1) is refused, naming the field.
    let mut bad: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    bad["pilot"] = json!(1.5);
    let p = common::write_experiment(&d, "bad-pilot", bad);
    let e = Experiment::load(&p).err().unwrap();
    assert!(e.contains("pilot") && e.contains("1.5"), "{e}");
}

//! Experiment files: every mistake names the file and the field; the shipped experiments parse.

mod common;

use runner::experiment::{Experiment, parse_shard};
use runner::render::Budget;
use serde_json::{Value, json};

fn base(scene: &str) -> Value {
    json!({
        "scenes": [scene],
        "schemes": ["path-tracing", {"name": "extended-pt", "grid": {"w": [0, 0.5, 1]}}],
        "budgets": {"spp": [1, 2], "rays": [1e4]},
        "seeds": 2
    })
}

fn parse(v: &Value) -> Result<Experiment, String> {
    Experiment::from_json(&v.to_string(), "exp.json", "exp")
}

fn expect_err(v: Value, needles: &[&str]) {
    let e = match parse(&v) {
        Ok(_) => panic!("accepted {v}"),
        Err(e) => e,
    };
    assert!(
        e.starts_with("exp.json: "),
        "error does not name the file: {e}"
    );
    for n in needles {
        assert!(e.contains(n), "error {e:?} lacks {n:?}");
    }
}

#[test]
fn valid_experiment_enumerates_cells_in_fixed_order() {
    let d = common::tmp("exp-valid");
    let scene = common::tiny_scene(&d, "furnace", "f", 4);
    let s = scene.to_str().unwrap();
    let exp = parse(&base(s)).unwrap();
    let names: Vec<&str> = exp.schemes.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "path-tracing",
            "extended-pt:w=0",
            "extended-pt:w=0.5",
            "extended-pt:w=1"
        ]
    );
    assert_eq!(exp.schemes[2].params["w"], json!(0.5));
    assert_eq!(
        exp.budgets,
        vec![Budget::Spp(1), Budget::Spp(2), Budget::Rays(10000)]
    );
    assert_eq!(exp.seeds, vec![0, 1]);
    assert_eq!(exp.sampler, transport::SamplerKind::Independent);
    assert_eq!(exp.max_depth, -1);
    let jobs = exp.jobs();
    assert_eq!(jobs.len(), 4 * 2);
    assert_eq!(exp.cell_count(), 24);
    let idx: Vec<usize> = jobs
        .iter()
        .flat_map(|j| j.cells.iter().map(|c| c.index))
        .collect();
    assert_eq!(idx, (0..24).collect::<Vec<_>>());
    assert_eq!((jobs[1].scheme, jobs[1].seed), (0, 1));
    assert_eq!((jobs[2].scheme, jobs[2].seed), (1, 0));

    // A grid over two parameters is a Cartesian product; fixed params are kept.
    let mut v = base(s);
    v["schemes"] = json!([{"name": "power", "params": {"t1": false}, "grid": {"beta": [2, 3]}}]);
    v["seeds"] = json!([7, 3]);
    let exp = parse(&v).unwrap();
    let names: Vec<&str> = exp.schemes.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["power:beta=2,t1=false", "power:beta=3,t1=false"]);
    assert_eq!(exp.seeds, vec![7, 3]);
}

#[test]
fn errors_name_the_field() {
    let d = common::tmp("exp-errors");
    let scene = common::tiny_scene(&d, "furnace", "f", 4);
    let s = scene.to_str().unwrap();
    let with = |path: &[&str], value: Value| {
        let mut v = base(s);
        let mut at = &mut v;
        for p in &path[..path.len() - 1] {
            at = match p.parse::<usize>() {
                Ok(i) => &mut at[i],
                Err(_) => &mut at[*p],
            };
        }
        let last = path[path.len() - 1];
        match last.parse::<usize>() {
            Ok(i) => at[i] = value,
            Err(_) => at[last] = value,
        }
        v
    };
    // Unknown fields, at the top and in budgets.
    expect_err(with(&["scene"], json!("x")), &["unknown field `scene`"]);
    expect_err(
        with(&["budgets", "sp"], json!([1])),
        &["budgets", "unknown field `sp`"],
    );
    // Unknown scheme, bad parameter, empty grid, unknown grid key.
    expect_err(
        with(&["schemes", "0"], json!("path-tracin")),
        &["schemes[0]", "unknown weight scheme `path-tracin`"],
    );
    expect_err(
        with(
            &["schemes", "1"],
            json!({"name": "extended-pt", "grid": {"w": [0.5, 2]}}),
        ),
        &["schemes[1].grid", "extended-pt:w=2", "out of range"],
    );
    expect_err(
        with(
            &["schemes", "1"],
            json!({"name": "extended-pt", "grid": {"w": []}}),
        ),
        &["schemes[1].grid.w", "empty grid"],
    );
    expect_err(
        with(
            &["schemes", "1"],
            json!({"name": "extended-pt", "grid": {}}),
        ),
        &["schemes[1].grid", "empty grid"],
    );
    expect_err(
        with(
            &["schemes", "1"],
            json!({"name": "extended-pt", "grid": {"q": [1]}}),
        ),
        &["schemes[1].grid", "unknown parameter `q`"],
    );
    expect_err(
        with(
            &["schemes", "1"],
            json!({"name": "extended-pt", "params": {"w": "x"}}),
        ),
        &["schemes[1]", "not a number"],
    );
    expect_err(
        with(&["schemes", "1"], json!({"grid": {"w": [1]}})),
        &["schemes[1]", "missing field `name`"],
    );
    expect_err(
        with(&["schemes", "1"], json!({"name": "balance", "grids": {}})),
        &["schemes[1]", "unknown field `grids`"],
    );
    expect_err(
        with(&["schemes", "1"], json!(3)),
        &["schemes[1]", "scheme string"],
    );
    expect_err(
        with(&["schemes"], json!(["balance", "power:beta=1"])),
        &["schemes[1]", "same scheme"],
    );
    expect_err(with(&["schemes"], json!([])), &["schemes", "empty"]);
    // Scenes.
    expect_err(
        with(&["scenes", "0"], json!("/nonexistent/scene.json")),
        &["scenes[0]", "/nonexistent/scene.json"],
    );
    expect_err(with(&["scenes"], json!([])), &["scenes", "empty"]);
    expect_err(with(&["scenes"], json!([s, s])), &["scenes[1]", "twice"]);
    // Budgets.
    expect_err(
        with(&["budgets", "spp", "0"], json!(0)),
        &["budgets.spp[0]", "whole number"],
    );
    expect_err(
        with(&["budgets", "spp", "1"], json!(1.5)),
        &["budgets.spp[1]"],
    );
    expect_err(
        with(&["budgets", "rays", "0"], json!(-5)),
        &["budgets.rays[0]", "positive"],
    );
    expect_err(
        with(&["budgets", "rays", "0"], json!("many")),
        &["budgets.rays[0]", "not a number"],
    );
    expect_err(
        with(&["budgets", "seconds"], json!([])),
        &["budgets.seconds", "empty"],
    );
    expect_err(
        with(&["budgets", "seconds"], json!([0])),
        &["budgets.seconds[0]", "positive"],
    );
    expect_err(with(&["budgets"], json!({})), &["budgets", "at least one"]);
    expect_err(
        with(&["budgets", "spp"], json!([2, 2])),
        &["budgets.spp[1]", "twice"],
    );
    // Seeds and settings.
    expect_err(with(&["seeds"], json!(0)), &["seeds", "positive"]);
    expect_err(with(&["seeds"], json!([])), &["seeds", "empty"]);
    expect_err(with(&["seeds"], json!([1, -1])), &["seeds[1]"]);
    expect_err(with(&["seeds"], json!([1, 1])), &["seeds[1]", "twice"]);
    expect_err(with(&["max_depth"], json!(0)), &["max_depth"]);
    expect_err(
        with(&["roulette_depth"], json!(0)),
        &["roulette_depth", "0: must be in 1..=1000"],
    );
    expect_err(
        with(&["roulette_depth"], json!(-2)),
        &["roulette_depth", "-2"],
    );
    expect_err(
        with(&["roulette_depth"], json!(2.5)),
        &["roulette_depth", "2.5"],
    );
    expect_err(
        with(&["roulette_depth"], json!([])),
        &["roulette_depth", "empty"],
    );
    expect_err(
        with(&["roulette_depth"], json!([1, 5000])),
        &["roulette_depth[1]", "5000: must be in 1..=1000"],
    );
    expect_err(
        with(&["roulette_depth"], json!([3, 3])),
        &["roulette_depth[1]", "twice"],
    );
    expect_err(with(&["sampler"], json!("halton")), &["sampler", "halton"]);
    // The base has a budget in rays, whose sample count zsobol cannot lay out ahead.
    expect_err(
        with(&["sampler"], json!("zsobol")),
        &["sampler", "zsobol", "spp budgets", "rays"],
    );
    expect_err(with(&["images"], json!("some")), &["images"]);
    // Not JSON at all.
    let e = Experiment::from_json("{", "exp.json", "exp").err().unwrap();
    assert!(e.starts_with("exp.json"), "{e}");
}

#[test]
fn shard_argument() {
    assert_eq!(parse_shard("3/8").unwrap(), (3, 8));
    for bad in ["0/2", "3/2", "1/0", "1", "a/b", "1/2/3"] {
        assert!(parse_shard(bad).is_err(), "{bad}");
    }
}

/// The shipped experiment files parse (scene paths made absolute: tests run in the crate dir).
#[test]
fn shipped_experiments_parse() {
    let root = common::root();
    for name in ["paper-ab", "weights", "equal-work", "roulette-depth"] {
        let p = root.join("experiments").join(format!("{name}.json"));
        let text = std::fs::read_to_string(&p).unwrap();
        let mut v: Value = serde_json::from_str(&text).unwrap();
        let scenes: Vec<Value> = v["scenes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| json!(root.join(s.as_str().unwrap()).to_str().unwrap()))
            .collect();
        v["scenes"] = json!(scenes);
        let exp = Experiment::from_json(&v.to_string(), &p.display().to_string(), name)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(exp.name, name);
        assert!(exp.cell_count() > 0);
    }
    // The built-in experiment of `grdf paper` is that file.
    let file = runner::paper::paper_experiment_file().unwrap();
    let shipped: Value = serde_json::from_str(
        &std::fs::read_to_string(root.join("experiments/paper-ab.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(
        serde_json::to_value(&file).unwrap()["schemes"],
        shipped["schemes"]
    );
    assert_eq!(
        serde_json::to_value(&file).unwrap()["budgets"],
        shipped["budgets"]
    );
}

/// Found by fuzzing: a grid of four unknown parameters with 100 values each was expanded
/// (10⁸ schemes, gigabytes) before its first parameter was rejected. Names and ranges are now
/// checked per value first, and the size of a grid and the number of cells are bounded.
#[test]
fn grids_are_checked_before_they_are_expanded() {
    let d = common::tmp("exp-grid");
    let scene = common::tiny_scene(&d, "furnace", "f", 4);
    let mut v = base(scene.to_str().unwrap());
    let values: Vec<u32> = (0..100).collect();
    v["schemes"][1] = json!({"name": "extended-pt",
        "grid": {"a": values, "b": values, "c": values, "d": values}});
    let t0 = std::time::Instant::now();
    expect_err(v, &["schemes[1].grid.a[0]", "unknown parameter `a`"]);
    assert!(t0.elapsed().as_secs_f64() < 1.0, "took {:?}", t0.elapsed());
    // Known parameters, one value out of range: named with its index.
    let mut v = base(scene.to_str().unwrap());
    v["schemes"][1] = json!({"name": "power", "grid": {"beta": [1, 2, -1], "t1": [true, false]}});
    expect_err(v, &["schemes[1].grid.beta[2]", "out of range"]);
    // Valid but too many cells: 2000 × 1000 grid points.
    let mut v = base(scene.to_str().unwrap());
    let betas: Vec<f64> = (1..=2000).map(|i| i as f64 * 0.01).collect();
    let alphas: Vec<f64> = (0..1000).map(|i| i as f64 * 0.001).collect();
    v["schemes"][1] = json!({"name": "power", "grid": {"beta": betas, "alpha": alphas}});
    expect_err(v, &["schemes[1].grid.alpha[0]"]);
    let mut v = base(scene.to_str().unwrap());
    v["schemes"][1] = json!({"name": "power", "grid": {"beta": betas}});
    v["seeds"] = json!(1000);
    expect_err(v, &["cells", "--max-cells"]);
}

/// Found by fuzzing: `"name": "../../X"` wrote results outside `results/`.
#[test]
fn names_are_safe_file_names() {
    let d = common::tmp("exp-names");
    let scene = common::tiny_scene(&d, "furnace", "f", 4);
    for bad in ["../../X", "/abs", ".hidden", "a/b", "", "x y", "a\\b"] {
        let mut v = base(scene.to_str().unwrap());
        v["name"] = json!(bad);
        expect_err(v, &["name", "not a safe name"]);
    }
    let mut v = base(scene.to_str().unwrap());
    v["name"] = json!("ok_name-1.2");
    assert_eq!(parse(&v).unwrap().name, "ok_name-1.2");
}

/// Anything but white space after the experiment object is an error (it was ignored).
#[test]
fn trailing_garbage_after_the_experiment() {
    let d = common::tmp("exp-trailing");
    let scene = common::tiny_scene(&d, "furnace", "f", 4);
    let text = base(scene.to_str().unwrap()).to_string();
    let e = Experiment::from_json(&format!("{text} {{}}"), "exp.json", "exp")
        .err()
        .unwrap();
    assert!(
        e.contains("exp.json") && e.contains("trailing characters"),
        "{e}"
    );
    assert!(Experiment::from_json(&format!("{text}\n "), "exp.json", "exp").is_ok());
}

/// Found by fuzzing: `specularity:n0=1e-6` was accepted but named with an f32 value below the
/// range, so a sweep could not read its own scheme names back.
#[test]
fn scheme_names_in_an_experiment_read_back() {
    let d = common::tmp("exp-roundtrip");
    let scene = common::tiny_scene(&d, "furnace", "f", 4);
    let mut v = base(scene.to_str().unwrap());
    v["schemes"] = json!([{"name": "specularity", "grid": {"n0": [1e-6, 1e9, 0.3]}}]);
    let exp = parse(&v).unwrap();
    for s in &exp.schemes {
        assert_eq!(transport::parse_scheme(&s.name).unwrap().name(), s.name);
    }
}

/// A `zsobol` sweep is planned for the largest spp budget of each job: one sequence over the
/// image, of which the smaller budgets are the first passes.
#[test]
fn zsobol_sweeps_are_planned_for_their_largest_budget() {
    let d = common::tmp("exp-zsobol");
    let scene = common::tiny_scene(&d, "furnace", "f", 4);
    let mut v = base(scene.to_str().unwrap());
    v["budgets"] = json!({"spp": [4, 16, 8]});
    v["sampler"] = json!("zsobol");
    let exp = parse(&v).unwrap();
    assert_eq!(exp.sampler, transport::SamplerKind::ZSobol);
    for job in exp.jobs() {
        assert_eq!(exp.settings(&job).planned_spp, Some(16));
    }
    // Flux intervals need independent batches, which zsobol's pixels are not.
    v["measure"] = json!("flux");
    expect_err(v, &["sampler", "zsobol", "independent batches"]);
}

//! The `grdf render` command on bad input: a non-zero exit, a message naming the file, field or
//! option, never a panic; and a good render writes its EXR, PNG and sidecar.

use std::path::{Path, PathBuf};
use std::process::Command;

fn grdf(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_grdf"))
        .args(args)
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&out.stderr).to_string() + &String::from_utf8_lossy(&out.stdout);
    assert!(
        !text.contains("panicked"),
        "grdf {args:?} panicked:\n{text}"
    );
    (out.status.code().unwrap_or(-1), text)
}

fn scenes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

/// A fresh folder owned by one test, removed when the test ends.
fn tmpdir() -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix("grdf-cli-")
        .tempdir()
        .unwrap()
}

fn expect_error(args: &[&str], needles: &[&str]) {
    let (code, text) = grdf(args);
    assert_ne!(code, 0, "grdf {args:?} succeeded:\n{text}");
    for n in needles {
        assert!(
            text.contains(n),
            "grdf {args:?}: message does not mention `{n}`:\n{text}"
        );
    }
}

#[test]
fn unknown_scheme_is_named() {
    let s = scenes().join("furnace.json");
    expect_error(
        &["render", s.to_str().unwrap(), "--scheme", "bogus"],
        &["bogus", "known:"],
    );
}

#[test]
fn bad_scheme_parameters_are_named() {
    let s = scenes().join("furnace.json");
    let s = s.to_str().unwrap();
    expect_error(
        &["render", s, "--scheme", "extended-pt:w=2"],
        &["w=2", "out of range"],
    );
    expect_error(&["render", s, "--scheme", "power:beta=NaN"], &["beta"]);
    expect_error(&["render", s, "--scheme", "balance:gamma=1"], &["gamma"]);
    expect_error(
        &["render", s, "--scheme", "balance:t1=maybe"],
        &["t1=maybe"],
    );
}

#[test]
fn missing_and_malformed_scene_files_are_named() {
    expect_error(
        &["render", "/nonexistent/scene.json"],
        &["/nonexistent/scene.json"],
    );
    let d = tmpdir();
    let bad = d.path().join("bad.json");
    std::fs::write(&bad, "{ \"camera\": ").unwrap();
    expect_error(&["render", bad.to_str().unwrap()], &["bad.json"]);
    let unknown = d.path().join("unknown.json");
    let text = std::fs::read_to_string(scenes().join("furnace.json"))
        .unwrap()
        .replace("\"radius\"", "\"radious\"");
    std::fs::write(&unknown, text).unwrap();
    expect_error(
        &["render", unknown.to_str().unwrap()],
        &["unknown.json", "radious"],
    );
}

#[test]
fn out_of_range_options_are_refused() {
    let s = scenes().join("furnace.json");
    let s = s.to_str().unwrap();
    expect_error(&["render", s, "--spp", "0"], &["--spp"]);
    expect_error(&["render", s, "--spp", "-3"], &["-3"]);
    expect_error(&["render", s, "--max-depth", "-5"], &["--max-depth"]);
    expect_error(
        &["render", s, "--roulette-depth", "0"],
        &["--roulette-depth 0"],
    );
    expect_error(
        &["render", s, "--roulette-depth", "5000"],
        &["--roulette-depth 5000"],
    );
    expect_error(
        &[
            "render",
            s,
            "--roulette-depth",
            "3",
            "--no-roulette",
            "--max-depth",
            "5",
        ],
        &["--roulette-depth 3", "--no-roulette"],
    );
    expect_error(&["render", s, "--sampler", "halton"], &["halton"]);
    expect_error(&["render", s, "--seed", "x"], &["--seed"]);
}

#[test]
fn a_render_writes_image_preview_and_sidecar() {
    let s = scenes().join("furnace.json");
    let d = tmpdir();
    let out = d.path().join("furnace.exr");
    let png = d.path().join("furnace.png");
    let (code, text) = grdf(&[
        "render",
        s.to_str().unwrap(),
        "--spp",
        "2",
        "--out",
        out.to_str().unwrap(),
        "--png",
        png.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{text}");
    assert!(out.exists() && png.exists());
    let side: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.with_extension("json")).unwrap())
            .unwrap();
    for key in [
        "scene_hash",
        "seed",
        "spp",
        "scheme",
        "rays",
        "wall_seconds",
        "grdf_version",
    ] {
        assert!(side.get(key).is_some(), "sidecar lacks `{key}`");
    }
    assert_eq!(side["spp"], 2);
    let mean = side["mean_rgb"][0].as_f64().unwrap();
    assert!((mean - 5.0).abs() < 0.5, "furnace mean {mean}");
    // No temporary files are left beside the outputs (this test's own folder, after its
    // command has ended).
    let leftovers: Vec<_> = std::fs::read_dir(d.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

#[test]
fn figure_composes_renders_and_names_bad_inputs() {
    let s = scenes().join("furnace.json");
    let d = tmpdir();
    let a = d.path().join("fig-a.exr");
    let b = d.path().join("fig-b.exr");
    for (out, scheme) in [(&a, "path-tracing"), (&b, "balance")] {
        let (code, text) = grdf(&[
            "render",
            s.to_str().unwrap(),
            "--spp",
            "1",
            "--scheme",
            scheme,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{text}");
    }
    let fig = d.path().join("fig.png");
    let a_label = format!("{}=PT", a.display());
    let (code, text) = grdf(&[
        "figure",
        &a_label,
        b.to_str().unwrap(),
        "--reference",
        a.to_str().unwrap(),
        "--out",
        fig.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{text}");
    let (w, h, _) = runner::image::read_png_rgb8(&fig).unwrap();
    assert!(
        w > 3 * 64 && h > 64,
        "figure of three 64² panels is {w}×{h}"
    );
    // With the FLIP error maps: a second row of 64² maps (and a gap) under the renders; the
    // map of the reference against itself (panel 1) is black (no error), the other is not.
    let maps = d.path().join("maps.png");
    let (code, text) = grdf(&[
        "figure",
        &a_label,
        b.to_str().unwrap(),
        "--reference",
        a.to_str().unwrap(),
        "--error-maps",
        "--out",
        maps.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{text}");
    let (mw, mh, rgb) = runner::image::read_png_rgb8(&maps).unwrap();
    assert_eq!((mw, mh), (w, h + 8 + 64), "{text}");
    // Row 2 of the maps (above the colour scale that the reference's column shows).
    let y = 8 + 64 + 8 + 2;
    let row = &rgb[(y * mw * 3) as usize..((y + 1) * mw * 3) as usize];
    // Black of magma at 0 is (0, 0, 4); the balance render's map has brighter pixels.
    let dark = row
        .chunks_exact(3)
        .filter(|p| p[0] == 0 && p[1] == 0 && p[2] == 4)
        .count();
    let bright = row
        .chunks_exact(3)
        .filter(|p| p[0] > 40 && p[2] > 20 && p[0] != 255)
        .count();
    assert!(dark >= 60, "{dark} black map pixels in the row");
    assert!(bright >= 10, "{bright} bright map pixels in the row");
    assert!(text.contains("exposure"), "{text}");
    expect_error(
        &[
            "figure",
            &a_label,
            "--error-maps",
            "--out",
            maps.to_str().unwrap(),
        ],
        &["--error-maps needs --reference"],
    );
    expect_error(
        &[
            "figure",
            "/nonexistent/x.exr",
            "--out",
            fig.to_str().unwrap(),
        ],
        &["/nonexistent/x.exr"],
    );
    expect_error(&["figure"], &["IMAGES"]);
}

/// Found by fuzzing: `grdf render s.json --out s.exr` replaced the scene with the sidecar
/// `s.json`. No output may overwrite an input (scene, OBJ, MTL); the run is refused before
/// rendering and the inputs are unchanged.
#[test]
fn outputs_never_overwrite_inputs() {
    let d = tmpdir();
    let dir = d.path();
    std::fs::create_dir_all(dir.join("test-room")).unwrap();
    for f in ["room.obj", "room.mtl"] {
        std::fs::copy(
            scenes().join("test-room").join(f),
            dir.join("test-room").join(f),
        )
        .unwrap();
    }
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(scenes().join("test-a.json")).unwrap())
            .unwrap();
    v["camera"]["width"] = 8.into();
    v["camera"]["height"] = 8.into();
    let s = dir.join("s.json");
    std::fs::write(&s, v.to_string()).unwrap();
    let snapshot = || {
        ["s.json", "test-room/room.obj", "test-room/room.mtl"]
            .map(|f| std::fs::read(dir.join(f)).unwrap())
    };
    let before = snapshot();
    let p = |f: &str| dir.join(f).display().to_string();
    let sp = p("s.json");
    for args in [
        vec!["--out", &p("s.exr")],  // sidecar s.json = the scene
        vec!["--out", &p("s.json")], // the image itself
        vec![
            "--out",
            &p("test-room/room.exr"),
            "--png",
            &p("test-room/room.obj"),
        ],
        vec!["--out", &p("test-room/room.mtl")],
        vec!["--out", &p("./test-room/../s.exr")], // another spelling of the same path
    ] {
        let mut a = vec!["render", sp.as_str(), "--spp", "1"];
        a.extend(args.iter().copied());
        expect_error(&a, &["refusing to write", "input"]);
        assert_eq!(snapshot(), before, "grdf {a:?} changed an input");
    }
    // A hard link to the scene is the scene.
    std::fs::hard_link(&s, dir.join("link.json")).unwrap();
    expect_error(
        &["render", &sp, "--spp", "1", "--out", &p("link.exr")],
        &["refusing to write", "link.json"],
    );
    assert_eq!(snapshot(), before);
    // Nothing was rendered or left behind.
    let names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names
            .iter()
            .all(|n| !n.ends_with(".exr") && !n.contains(".tmp")),
        "{names:?}"
    );
    // A figure, a merge and a plot refuse to write over their inputs too.
    let (code, text) = grdf(&["render", &sp, "--spp", "1", "--out", &p("a.exr")]);
    assert_eq!(code, 0, "{text}");
    let a_before = std::fs::read(dir.join("a.exr")).unwrap();
    expect_error(
        &["figure", &p("a.exr"), "--out", &p("a.exr")],
        &["refusing to write"],
    );
    assert_eq!(std::fs::read(dir.join("a.exr")).unwrap(), a_before);
    std::fs::write(dir.join("r.jsonl"), "").unwrap();
    expect_error(
        &["merge", &p("r.jsonl"), "--out", &p("r.jsonl")],
        &["refusing to write"],
    );
}

/// Found by fuzzing: a 16384×16384 scene passed validation and aborted allocating its film.
/// The memory a render needs is checked against a limit first (`--max-memory`).
/// Outputs of one render that are the same file (the image as its own sidecar, the preview
/// over the image or the sidecar, in any spelling) and images named as another format are
/// refused before anything is rendered, naming the options; a good render with the same
/// folder then works.
#[test]
fn outputs_of_one_render_are_distinct_files_named_by_format() {
    let d = tmpdir();
    let dir = d.path();
    let s = scenes().join("furnace.json");
    let s = s.to_str().unwrap();
    let p = |f: &str| dir.join(f).display().to_string();
    for (args, needles) in [
        (
            vec!["--out", &p("a.json")],
            &["a.json", "--out image", "sidecar"][..],
        ),
        (
            vec!["--out", &p("b.exr"), "--png", &p("b.exr")],
            &["b.exr", "--out image", "--png preview"][..],
        ),
        (
            vec!["--out", &p("c.exr"), "--png", &p("./sub/../c.json")],
            &["c.json", "sidecar", "--png preview"][..],
        ),
        (vec!["--out", &p("d.png")], &["--out", "d.png", ".exr"][..]),
        (
            vec!["--out", &p("e.exr"), "--png", &p("e-preview.exr")],
            &["--png", "e-preview.exr", ".png"][..],
        ),
    ] {
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        let mut a = vec!["render", s, "--spp", "1"];
        a.extend(args.iter().copied());
        expect_error(&a, needles);
        let names: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n != "sub")
            .collect();
        assert!(names.is_empty(), "grdf {a:?} wrote {names:?}");
    }
    let (code, text) = grdf(&[
        "render",
        s,
        "--spp",
        "1",
        "--out",
        &p("f.EXR"),
        "--png",
        &p("f.png"),
    ]);
    assert_eq!(code, 0, "{text}");
    for f in ["f.EXR", "f.json", "f.png"] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
}

#[test]
fn renders_that_need_too_much_memory_are_refused() {
    let d = tmpdir();
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(scenes().join("furnace.json")).unwrap())
            .unwrap();
    v["camera"]["width"] = 16384.into();
    v["camera"]["height"] = 16384.into();
    let big = d.path().join("big.json");
    std::fs::write(&big, v.to_string()).unwrap();
    let out = d.path().join("render.exr");
    // 2.7·10⁸ pixels need tens of GiB: over half of any machine this runs on.
    expect_error(
        &[
            "render",
            big.to_str().unwrap(),
            "--spp",
            "1",
            "--max-memory",
            "8",
            "--out",
            out.to_str().unwrap(),
        ],
        &["big.json", "camera.width", "GiB", "--max-memory"],
    );
    // The limit is overridable: a tiny one refuses even the shipped furnace.
    let s = scenes().join("furnace.json");
    expect_error(
        &[
            "--max-memory",
            "0.0001",
            "render",
            s.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        &["furnace.json", "MiB", "more than the limit"],
    );
    expect_error(
        &["render", s.to_str().unwrap(), "--max-memory=-1"],
        &["--max-memory -1"],
    );
    assert!(!out.exists());
}

#[test]
fn flux_measures_sensors_and_names_bad_input() {
    let s = scenes().join("flux-squares.json");
    let s = s.to_str().unwrap();
    let d = tmpdir();
    let json = d.path().join("flux.json");
    let (code, text) = grdf(&[
        "flux",
        s,
        "--samples",
        "20000",
        "--threads",
        "2",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{text}");
    assert!(text.contains("detector") && text.contains("wall"), "{text}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["command"], "flux");
    assert_eq!(v["scheme"], "balance");
    assert_eq!(v["batches"], 256);
    assert_eq!(v["seed"], 0);
    assert_eq!(v["scene_hash"].as_str().unwrap().len(), 64);
    let sensors = v["sensors"].as_array().unwrap();
    assert_eq!(sensors.len(), 2);
    let det = &sensors[0];
    assert_eq!(det["name"], "detector");
    assert_eq!(det["samples"], 20224); // rounded up to 79 passes of 256
    assert!(det["rays"].as_u64().unwrap() > 20224);
    // The exact flux between the two unit squares one apart: π · 0.199825 (Howell C-11).
    let (lo, hi) = (
        det["ci95_low"][0].as_f64().unwrap(),
        det["ci95_high"][0].as_f64().unwrap(),
    );
    let f = det["flux"][0].as_f64().unwrap();
    assert!(lo < f && f < hi && hi - lo < 0.05 * f, "{det}");
    assert!((f / 0.627768 - 1.0).abs() < 0.02, "{det}");

    // Bad input: no sensor, a bad scheme, no samples, output over the input.
    let furnace = scenes().join("furnace.json");
    expect_error(
        &["flux", furnace.to_str().unwrap()],
        &["furnace.json", "no shape is a sensor"],
    );
    expect_error(&["flux", s, "--scheme", "bogus"], &["bogus"]);
    expect_error(&["flux", s, "--samples", "0"], &["--samples"]);
    expect_error(&["flux", s, "--max-depth", "0"], &["--max-depth"]);
    let copy = d.path().join("scene.json");
    std::fs::copy(s, &copy).unwrap();
    let before = std::fs::read(&copy).unwrap();
    let c = copy.to_str().unwrap();
    expect_error(&["flux", c, "--json", c], &["scene.json"]);
    assert_eq!(
        std::fs::read(&copy).unwrap(),
        before,
        "the input was changed"
    );
}

#[test]
fn learning_schemes_record_their_pilot_and_refuse_bad_ones() {
    let s = scenes().join("furnace.json");
    let s = s.to_str().unwrap();
    let d = tmpdir();
    let out = d.path().join("va.exr");
    let (code, text) = grdf(&[
        "render",
        s,
        "--spp",
        "20",
        "--scheme",
        "variance-aware",
        "--pilot",
        "0.25",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{text}");
    let side: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path().join("va.json")).unwrap()).unwrap();
    let l = &side["learning"];
    assert_eq!(l["pilot_share"], 0.25, "{side}");
    assert_eq!(l["pilot_spp"], 5, "{side}");
    assert_eq!(l["pilot_in_image"], true);
    let out = d.path().join("opt.exr");
    let (code, text) = grdf(&[
        "render",
        s,
        "--spp",
        "4",
        "--scheme",
        "optimal",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{text}");
    let side: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path().join("opt.json")).unwrap()).unwrap();
    // 64² pixels × 6 lengths estimated directly.
    assert_eq!(side["learning"]["direct_estimates"], 64 * 64 * 6, "{side}");
    let bal = d.path().join("bal.exr");
    let (code, _) = grdf(&[
        "render",
        s,
        "--spp",
        "1",
        "--scheme",
        "balance",
        "--out",
        bal.to_str().unwrap(),
    ]);
    assert_eq!(code, 0);
    let side = std::fs::read_to_string(d.path().join("bal.json")).unwrap();
    assert!(
        !side.contains("\"learning\""),
        "a static scheme records no learning: {side}"
    );

    expect_error(
        &["render", s, "--scheme", "variance-aware", "--pilot", "1"],
        &["--pilot"],
    );
    expect_error(
        &["render", s, "--scheme", "variance-aware", "--pilot", "-0.1"],
        &["-0.1"],
    );
    expect_error(
        &["render", s, "--scheme", "optimal:len=9"],
        &["len=9", "out of range"],
    );
    expect_error(
        &["render", s, "--scheme", "variance-aware:tile=0"],
        &["tile=0"],
    );
    let refdir = d.path().join("ref");
    expect_error(
        &[
            "reference",
            s,
            "--scheme",
            "optimal",
            "--dir",
            refdir.to_str().unwrap(),
        ],
        &["static", "optimal"],
    );
}

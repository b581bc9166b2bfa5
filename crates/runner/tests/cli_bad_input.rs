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

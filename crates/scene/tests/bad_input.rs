//! Bad input: every malformed or physically impossible scene file makes
//! `scene::load` return an error — never a panic — whose message names the offending file and
//! the field. Also: every shipped scene in `scenes/*.json` loads.
//!
//! Each test writes its files into a fresh temporary folder of its own, removed when the test
//! ends, so the tests share nothing and can run in any order and in parallel.

use serde_json::{Value, json};
use std::path::{Path, PathBuf};

/// A fresh, empty folder for one test, removed when it is dropped.
fn dir(test: &str) -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix(&format!("grdf-bad-input-{test}-"))
        .tempdir()
        .unwrap()
}

/// A small valid scene: a floor triangle, a quad light and a Phong sphere.
fn base() -> Value {
    json!({
        "camera": {
            "position": [0.0, 1.0, 3.0], "look_at": [0.0, 1.0, 0.0], "up": [0.0, 1.0, 0.0],
            "fov_deg": 45.0, "fov_axis": "vertical", "width": 8, "height": 8
        },
        "materials": {
            "white": { "type": "lambert", "albedo": [0.5, 0.5, 0.5] },
            "shiny": { "type": "phong", "kd": [0.5, 0.5, 0.5], "ks": [0.2, 0.2, 0.2], "n": 10.0 }
        },
        "shapes": [
            { "type": "triangles", "name": "floor", "material": "white",
              "triangles": [[[-1.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 0.0, -1.0]]] },
            { "type": "quad", "name": "light", "material": "white", "origin": [-0.5, 2.0, -0.5],
              "edge_u": [1.0, 0.0, 0.0], "edge_v": [0.0, 0.0, 1.0], "emission": [1.0, 1.0, 1.0] },
            { "type": "sphere", "name": "ball", "material": "shiny",
              "center": [0.0, 0.5, 0.0], "radius": 0.5 }
        ]
    })
}

/// `base()` with the value at a JSON pointer replaced.
fn with(pointer: &str, v: Value) -> Value {
    let mut s = base();
    *s.pointer_mut(pointer)
        .unwrap_or_else(|| panic!("no {pointer} in the base scene")) = v;
    s
}

/// `base()` with a key added to (or replaced in) the object at a JSON pointer.
fn with_key(pointer: &str, key: &str, v: Value) -> Value {
    let mut s = base();
    s.pointer_mut(pointer)
        .unwrap()
        .as_object_mut()
        .unwrap()
        .insert(key.into(), v);
    s
}

/// Writes `text` as `scene.json` in the test's folder (plus any extra files) and loads it.
fn load_text(
    test: &str,
    text: &str,
    extra: &[(&str, &str)],
) -> (PathBuf, Result<scene::Scene, scene::SceneError>) {
    // The folder is removed when this function returns; the path stays for the messages.
    let d = dir(test);
    let d = d.path();
    for (name, content) in extra {
        std::fs::write(d.join(name), content).unwrap();
    }
    let path = d.join("scene.json");
    std::fs::write(&path, text).unwrap();
    let r = load(&path);
    (path, r)
}

/// `scene::load`, turning a panic into a test failure that says so.
fn load(path: &Path) -> Result<scene::Scene, scene::SceneError> {
    std::panic::catch_unwind(|| scene::load(path)).unwrap_or_else(|_| {
        panic!(
            "scene::load panicked on {} instead of returning an error",
            path.display()
        )
    })
}

/// Asserts that loading fails with a message that names `file` and contains every one of
/// `needles` (the field and what is wrong with it); returns the message.
fn expect_err(
    file: &Path,
    r: Result<scene::Scene, scene::SceneError>,
    field: &str,
    needles: &[&str],
) -> String {
    let e = match r {
        Ok(_) => panic!(
            "{} loaded, but it should have been rejected (field `{field}`)",
            file.display()
        ),
        Err(e) => e,
    };
    let msg = e.to_string();
    eprintln!("{msg}");
    assert!(
        msg.contains(&file.display().to_string()),
        "message does not name the file {}: {msg}",
        file.display()
    );
    assert!(
        msg.contains(field),
        "message does not name the field `{field}`: {msg}"
    );
    for n in needles {
        assert!(msg.contains(n), "message lacks `{n}`: {msg}");
    }
    msg
}

fn bad(test: &str, scene: Value, field: &str, needles: &[&str]) -> String {
    let (path, r) = load_text(test, &serde_json::to_string_pretty(&scene).unwrap(), &[]);
    expect_err(&path, r, field, needles)
}

#[test]
fn base_scene_loads() {
    let (path, r) = load_text("base", &serde_json::to_string_pretty(&base()).unwrap(), &[]);
    if let Err(e) = r {
        panic!(
            "{}: the base scene of these tests must load: {e}",
            path.display()
        );
    }
}

#[test]
fn every_shipped_scene_loads() {
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let mut n = 0;
    for entry in std::fs::read_dir(&scenes).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "json") {
            if let Err(e) = load(&p) {
                panic!("shipped scene does not load: {e}");
            }
            n += 1;
        }
    }
    assert!(n >= 2, "found only {n} scenes in {}", scenes.display());
}

// --- Syntax and structure -------------------------------------------------------------------

#[test]
fn malformed_json() {
    let text = serde_json::to_string_pretty(&base()).unwrap();
    // Drop the comma after the camera object: a syntax error in the middle of the file.
    let broken = text.replacen("},\n  \"materials\"", "}\n  \"materials\"", 1);
    assert_ne!(broken, text);
    let (path, r) = load_text("malformed_json", &broken, &[]);
    expect_err(&path, r, "line", &["column"]);
}

#[test]
fn truncated_json() {
    let text = serde_json::to_string_pretty(&base()).unwrap();
    let (path, r) = load_text("truncated_json", &text[..text.len() / 2], &[]);
    expect_err(&path, r, "EOF", &[]);
}

#[test]
fn nan_literal_is_malformed() {
    let text = serde_json::to_string_pretty(&base())
        .unwrap()
        .replacen("45.0", "NaN", 1);
    let (path, r) = load_text("nan_literal", &text, &[]);
    expect_err(&path, r, "camera.fov_deg", &["line"]);
}

#[test]
fn infinity_literal_is_malformed() {
    let text = serde_json::to_string_pretty(&base())
        .unwrap()
        .replacen("0.5", "Infinity", 1);
    let (path, r) = load_text("infinity_literal", &text, &[]);
    expect_err(&path, r, "line", &[]);
}

#[test]
fn unknown_top_level_field() {
    bad(
        "unknown_top",
        with_key("", "lights", json!([])),
        "lights",
        &["unknown field"],
    );
}

#[test]
fn unknown_camera_field() {
    bad(
        "unknown_camera",
        with_key("/camera", "aperture", json!(0.1)),
        "camera",
        &["unknown field", "aperture"],
    );
}

#[test]
fn unknown_material_field() {
    bad(
        "unknown_material",
        with_key("/materials/white", "roughness", json!(0.1)),
        "materials.white",
        &["unknown field", "roughness"],
    );
}

#[test]
fn unknown_shape_field() {
    bad(
        "unknown_shape",
        with_key("/shapes/2", "radius2", json!(0.1)),
        "shapes[2]",
        &["unknown field", "radius2"],
    );
}

#[test]
fn unknown_material_type() {
    bad(
        "unknown_material_type",
        with("/materials/white/type", json!("velvet")),
        "materials.white",
        &["velvet"],
    );
}

#[test]
fn unknown_shape_type() {
    bad(
        "unknown_shape_type",
        with("/shapes/2/type", json!("cylinder")),
        "shapes[2]",
        &["cylinder"],
    );
}

#[test]
fn missing_required_field() {
    let mut s = base();
    s["camera"].as_object_mut().unwrap().remove("up");
    bad("missing_field", s, "camera", &["missing field", "up"]);
}

#[test]
fn wrong_type() {
    bad(
        "wrong_type",
        with("/camera/width", json!("wide")),
        "camera.width",
        &[],
    );
}

#[test]
fn bad_fov_axis() {
    bad(
        "bad_fov_axis",
        with("/camera/fov_axis", json!("diagonal")),
        "camera.fov_axis",
        &["diagonal"],
    );
}

#[test]
fn missing_scene_file() {
    let d = dir("missing_scene");
    let path = d.path().join("nowhere.json");
    expect_err(&path, load(&path), "cannot read scene file", &[]);
}

#[test]
fn scene_file_is_a_directory() {
    let d = dir("scene_is_dir");
    expect_err(d.path(), load(d.path()), "cannot read scene file", &[]);
}

// --- Numbers --------------------------------------------------------------------------------

#[test]
fn number_too_large_for_f32() {
    // Finite for JSON (and f64) but beyond f32::MAX: becomes infinity, which is rejected.
    let text = serde_json::to_string_pretty(&base()).unwrap();
    let radius = text.replacen("\"radius\": 0.5", "\"radius\": 1e39", 1);
    assert_ne!(radius, text);
    // serde_json either rounds such a number to infinity (rejected by the validation as not
    // finite) or, with its `float_roundtrip` feature (enabled in the workspace by the runner),
    // refuses it as out of range: both name the field.
    let (path, r) = load_text("too_large_f32_radius", &radius, &[]);
    let msg = expect_err(&path, r, "shapes[2].radius", &[]);
    assert!(
        msg.contains("finite") || msg.contains("out of range"),
        "{msg}"
    );
    let position = text.replacen("3.0", "-1e39", 1);
    assert_ne!(position, text);
    let (path, r) = load_text("too_large_f32_position", &position, &[]);
    let msg = expect_err(&path, r, "camera.position", &[]);
    assert!(
        msg.contains("finite") || msg.contains("out of range"),
        "{msg}"
    );
    let emission = with("/shapes/1/emission", json!([1.0, 1e300, 1.0]));
    bad(
        "too_large_f32_emission",
        emission,
        "shapes[1].emission",
        &["finite"],
    );
}

#[test]
fn number_too_large_for_f64() {
    let text = serde_json::to_string_pretty(&base())
        .unwrap()
        .replacen("45.0", "1e400", 1);
    let (path, r) = load_text("too_large_f64", &text, &[]);
    expect_err(&path, r, "camera.fov_deg", &["out of range"]);
}

#[test]
fn huge_coordinates() {
    // Finite, but areas and cross products would overflow f32.
    let t = with("/shapes/0/triangles/0/0", json!([-3e38, 0.0, 3e38]));
    bad("huge_coordinates", t, "shapes[0].triangles[0]", &["beyond"]);
    bad(
        "huge_radius",
        with("/shapes/2/radius", json!(1e30)),
        "shapes[2].radius",
        &["positive finite"],
    );
}

#[test]
fn emitter_power_overflows() {
    let mut s = with("/shapes/1/edge_u", json!([1e15, 0.0, 0.0]));
    s["shapes"][1]["edge_v"] = json!([0.0, 0.0, 1e15]);
    s["shapes"][1]["emission"] = json!([1e10, 1e10, 1e10]);
    bad("power_overflow", s, "shapes", &["overflows"]);
}

#[test]
fn negative_albedo() {
    bad(
        "negative_albedo",
        with("/materials/white/albedo", json!([0.5, -0.1, 0.5])),
        "materials.white.albedo",
        &["negative"],
    );
}

#[test]
fn albedo_above_one() {
    bad(
        "albedo_above_one",
        with("/materials/white/albedo", json!([0.5, 1.2, 0.5])),
        "materials.white.albedo",
        &["energy"],
    );
}

#[test]
fn phong_kd_plus_ks_above_one() {
    bad(
        "phong_sum",
        with("/materials/shiny/ks", json!([0.6, 0.2, 0.2])),
        "materials.shiny",
        &["kd"],
    );
}

#[test]
fn phong_negative_exponent() {
    bad(
        "phong_exponent",
        with("/materials/shiny/n", json!(-1.0)),
        "materials.shiny.n",
        &[],
    );
}

#[test]
fn mirror_reflectance_above_one() {
    let s = with_key(
        "/materials",
        "m",
        json!({ "type": "mirror", "reflectance": [1.0, 1.5, 1.0] }),
    );
    bad("mirror_above_one", s, "materials.m.reflectance", &[]);
}

#[test]
fn glass_bad_ior() {
    for (i, ior) in [0.0, -1.5].into_iter().enumerate() {
        let s = with_key("/materials", "g", json!({ "type": "glass", "ior": ior }));
        bad(&format!("glass_ior_{i}"), s, "materials.g.ior", &[]);
    }
}

#[test]
fn negative_emission() {
    bad(
        "negative_emission",
        with("/shapes/1/emission", json!([1.0, -1.0, 1.0])),
        "shapes[1].emission",
        &["negative"],
    );
}

#[test]
fn zero_sphere_radius() {
    bad(
        "zero_radius",
        with("/shapes/2/radius", json!(0.0)),
        "shapes[2].radius",
        &["positive"],
    );
}

#[test]
fn negative_sphere_radius() {
    bad(
        "negative_radius",
        with("/shapes/2/radius", json!(-0.5)),
        "shapes[2].radius",
        &["positive"],
    );
}

// --- Geometry -------------------------------------------------------------------------------

#[test]
fn degenerate_triangle() {
    let t = json!([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]]);
    bad(
        "degenerate_triangle",
        with("/shapes/0/triangles", t),
        "shapes[0].triangles[0]",
        &["degenerate"],
    );
}

#[test]
fn triangle_with_repeated_vertex() {
    let t = json!([
        [[-1.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.0, 0.0, -1.0]],
        [[1.0, 2.0, 3.0], [1.0, 2.0, 3.0], [0.0, 0.0, 0.0]]
    ]);
    bad(
        "repeated_vertex",
        with("/shapes/0/triangles", t),
        "shapes[0].triangles[1]",
        &["degenerate"],
    );
}

#[test]
fn degenerate_quad() {
    bad(
        "degenerate_quad",
        with("/shapes/1/edge_v", json!([2.0, 0.0, 0.0])),
        "shapes[1].edge_v",
        &["degenerate"],
    );
}

#[test]
fn zero_quad_edge() {
    bad(
        "zero_quad_edge",
        with("/shapes/1/edge_u", json!([0.0, 0.0, 0.0])),
        "shapes[1]",
        &["degenerate"],
    );
}

#[test]
fn empty_triangles_list() {
    bad(
        "empty_triangles",
        with("/shapes/0/triangles", json!([])),
        "shapes[0].triangles",
        &["no triangles"],
    );
}

#[test]
fn no_shapes() {
    bad(
        "no_shapes",
        with("/shapes", json!([])),
        "shapes",
        &["no shapes"],
    );
}

#[test]
fn no_emitter() {
    let mut s = base();
    s["shapes"][1].as_object_mut().unwrap().remove("emission");
    bad("no_emitter", s, "shapes", &["emission"]);
}

#[test]
fn zero_emission_is_no_emitter() {
    bad(
        "zero_emission",
        with("/shapes/1/emission", json!([0.0, 0.0, 0.0])),
        "shapes",
        &["emission"],
    );
}

#[test]
fn undefined_material() {
    bad(
        "undefined_material",
        with("/shapes/2/material", json!("gold")),
        "shapes[2].material",
        &["gold"],
    );
}

// --- Camera ---------------------------------------------------------------------------------

#[test]
fn camera_up_parallel_to_view() {
    bad(
        "up_parallel",
        with("/camera/up", json!([0.0, 0.0, -2.0])),
        "camera.up",
        &["parallel"],
    );
}

#[test]
fn camera_up_zero() {
    bad(
        "up_zero",
        with("/camera/up", json!([0.0, 0.0, 0.0])),
        "camera.up",
        &[],
    );
}

#[test]
fn camera_look_at_equals_position() {
    bad(
        "look_at_position",
        with("/camera/look_at", json!([0.0, 1.0, 3.0])),
        "camera.look_at",
        &["position"],
    );
}

#[test]
fn camera_fov_out_of_range() {
    for (i, fov) in [0.0, -10.0, 180.0, 720.0].into_iter().enumerate() {
        bad(
            &format!("fov_{i}"),
            with("/camera/fov_deg", json!(fov)),
            "camera.fov_deg",
            &[],
        );
    }
}

#[test]
fn camera_zero_width() {
    bad(
        "zero_width",
        with("/camera/width", json!(0)),
        "camera.width",
        &[],
    );
}

#[test]
fn camera_zero_height() {
    bad(
        "zero_height",
        with("/camera/height", json!(0)),
        "camera.height",
        &[],
    );
}

#[test]
fn camera_negative_width() {
    bad(
        "negative_width",
        with("/camera/width", json!(-256)),
        "camera.width",
        &[],
    );
}

// --- OBJ / MTL ------------------------------------------------------------------------------

const CUBE_MTL: &str = "newmtl grey\nKd 0.5 0.5 0.5\n";

/// `base()` with its sphere replaced by an OBJ shape.
fn with_obj(file: &str) -> Value {
    with(
        "/shapes/2",
        json!({ "type": "obj", "name": "mesh", "file": file }),
    )
}

fn bad_obj(test: &str, obj: &str, mtl: Option<&str>, field: &str, needles: &[&str]) -> String {
    let mut extra = vec![("mesh.obj", obj)];
    if let Some(m) = mtl {
        extra.push(("mesh.mtl", m));
    }
    let text = serde_json::to_string_pretty(&with_obj("mesh.obj")).unwrap();
    let (path, r) = load_text(test, &text, &extra);
    expect_err(&path, r, field, needles)
}

#[test]
fn obj_good_loads() {
    let obj =
        "mtllib mesh.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\no panel\nusemtl grey\nf 1 2 3 4\n";
    let text = serde_json::to_string_pretty(&with_obj("mesh.obj")).unwrap();
    let (path, r) = load_text(
        "obj_good",
        &text,
        &[("mesh.obj", obj), ("mesh.mtl", CUBE_MTL)],
    );
    if let Err(e) = r {
        panic!("{}: {e}", path.display());
    }
}

#[test]
fn missing_obj_file() {
    let text = serde_json::to_string_pretty(&with_obj("meshes/absent.obj")).unwrap();
    let (path, r) = load_text("missing_obj", &text, &[]);
    expect_err(&path, r, "shapes[2].file", &["absent.obj"]);
}

#[test]
fn obj_with_missing_mtl() {
    let obj = "mtllib absent.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\no panel\nusemtl grey\nf 1 2 3\n";
    bad_obj("obj_missing_mtl", obj, None, "shapes[2]", &["absent.mtl"]);
}

#[test]
fn obj_with_undefined_mtl_material() {
    let obj = "mtllib mesh.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\no panel\nusemtl gold\nf 1 2 3\n";
    bad_obj(
        "obj_undefined_usemtl",
        obj,
        Some(CUBE_MTL),
        "shapes[2]",
        &["gold"],
    );
}

#[test]
fn obj_without_material() {
    let obj = "v 0 0 0\nv 1 0 0\nv 1 1 0\no panel\nf 1 2 3\n";
    bad_obj(
        "obj_no_material",
        obj,
        None,
        "shapes[2].material",
        &["panel"],
    );
}

#[test]
fn obj_degenerate_face() {
    let obj = "mtllib mesh.mtl\nv 0 0 0\nv 1 0 0\nv 2 0 0\nv 1 1 0\no panel\nusemtl grey\nf 1 2 4\nf 1 2 3\n";
    bad_obj(
        "obj_degenerate",
        obj,
        Some(CUBE_MTL),
        "shapes[2]",
        &["mesh.obj", "panel", "face 1", "degenerate"],
    );
}

#[test]
fn obj_index_out_of_range() {
    let obj = "mtllib mesh.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\no panel\nusemtl grey\nf 1 2 9\n";
    bad_obj(
        "obj_bad_index",
        obj,
        Some(CUBE_MTL),
        "shapes[2]",
        &["mesh.obj"],
    );
}

#[test]
fn obj_garbage() {
    bad_obj(
        "obj_garbage",
        "v 0 0 zero\nf 1 2 3\n",
        None,
        "shapes[2]",
        &["mesh.obj"],
    );
}

#[test]
fn mtl_albedo_above_one() {
    let obj = "mtllib mesh.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\no panel\nusemtl hot\nf 1 2 3\n";
    bad_obj(
        "mtl_albedo",
        obj,
        Some("newmtl hot\nKd 0.5 1.5 0.5\n"),
        "shapes[2]",
        &["hot", "albedo"],
    );
}

#[test]
fn mtl_phong_sum_above_one() {
    let obj = "mtllib mesh.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\no panel\nusemtl hot\nf 1 2 3\n";
    bad_obj(
        "mtl_phong",
        obj,
        Some("newmtl hot\nKd 0.8 0.8 0.8\nKs 0.3 0.3 0.3\nNs 20\n"),
        "shapes[2]",
        &["hot"],
    );
}

#[test]
fn mtl_ks_without_ns() {
    let obj = "mtllib mesh.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\no panel\nusemtl hot\nf 1 2 3\n";
    bad_obj(
        "mtl_no_ns",
        obj,
        Some("newmtl hot\nKd 0.5 0.5 0.5\nKs 0.3 0.3 0.3\n"),
        "shapes[2]",
        &["Ns"],
    );
}

#[test]
fn mtl_negative_emission() {
    let obj = "mtllib mesh.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\no panel\nusemtl hot\nf 1 2 3\n";
    bad_obj(
        "mtl_negative_ke",
        obj,
        Some("newmtl hot\nKd 0.5 0.5 0.5\nKe -1 -1 -1\n"),
        "shapes[2]",
        &["Ke", "negative"],
    );
}

#[test]
fn obj_material_override_undefined() {
    let obj = "v 0 0 0\nv 1 0 0\nv 1 1 0\no panel\nf 1 2 3\n";
    let mut s = with_obj("mesh.obj");
    s["shapes"][2]["material"] = json!("gold");
    let (path, r) = load_text(
        "obj_override_undefined",
        &serde_json::to_string_pretty(&s).unwrap(),
        &[("mesh.obj", obj)],
    );
    expect_err(&path, r, "shapes[2].material", &["gold"]);
}

// --- Found by fuzzing -------------------------------------------------------------------------

/// An MTL colour with fewer than three numbers made tobj panic (`parse_float3`); now the file,
/// the line and the key are named.
#[test]
fn mtl_colour_with_too_few_numbers() {
    let obj = "mtllib mesh.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\no panel\nusemtl grey\nf 1 2 3\n";
    for (key, line) in [
        ("Kd", "Kd 0.5"),
        ("Ks", "Ks"),
        ("Ke", "Ke 1 1"),
        ("Ka", "Ka 0 x 1"),
    ] {
        let mtl = format!("newmtl grey\n{line}\n");
        bad_obj(
            &format!("mtl_short_{key}"),
            obj,
            Some(&mtl),
            "shapes[2]",
            &[
                "mesh.mtl",
                "line 2",
                &format!("`{key}` needs three numbers"),
            ],
        );
    }
    bad_obj(
        "mtl_bad_illum",
        obj,
        Some("newmtl grey\nKd 0.5 0.5 0.5\nillum 300\n"),
        "shapes[2]",
        &["mesh.mtl", "line 3", "`illum`"],
    );
}

/// An `mtllib` naming a device or a directory is refused without being read (a device such
/// as /dev/zero never ends).
#[test]
fn mtllib_naming_a_device_or_directory() {
    for (test, lib) in [("mtl_dev_zero", "/dev/zero"), ("mtl_dir", ".")] {
        let obj =
            format!("mtllib {lib}\nv 0 0 0\nv 1 0 0\nv 1 1 0\no panel\nusemtl grey\nf 1 2 3\n");
        bad_obj(test, &obj, None, "shapes[2]", &["not a regular file"]);
    }
}

/// A scene file that is a device is refused without being read.
#[test]
fn scene_file_is_a_device() {
    let p = Path::new("/dev/zero");
    if p.exists() {
        expect_err(p, load(p), "", &["not a regular file"]);
    }
}

/// Anything but white space after the scene object is an error (it was ignored).
#[test]
fn trailing_garbage_after_the_scene() {
    let text = serde_json::to_string_pretty(&base()).unwrap();
    for (test, tail) in [
        ("trailing_object", "\n{\"x\": 1}"),
        ("trailing_text", " junk"),
    ] {
        let (path, r) = load_text(test, &format!("{text}{tail}"), &[]);
        expect_err(
            &path,
            r,
            "",
            &["after the scene object", "trailing characters"],
        );
    }
    let (path, r) = load_text("trailing_space", &format!("{text}\n\n  \t"), &[]);
    assert!(r.is_ok(), "{}: white space after the scene", path.display());
}

/// A type error inside a shape or material names the innermost field (it named only
/// `shapes[N]` or `materials.X`).
#[test]
fn type_errors_inside_shapes_and_materials_name_the_inner_field() {
    bad(
        "inner_radius",
        with("/shapes/2/radius", json!("big")),
        "shapes[2].radius",
        &["invalid type"],
    );
    bad(
        "inner_center",
        with("/shapes/2/center/1", json!("y")),
        "shapes[2].center[1]",
        &["invalid type"],
    );
    bad(
        "inner_albedo",
        with("/materials/white/albedo", json!([0.5, "x", 0.5])),
        "materials.white.albedo[1]",
        &["invalid type"],
    );
    bad(
        "inner_unknown_type",
        with("/shapes/2/type", json!("cube")),
        "shapes[2].type",
        &["unknown variant `cube`"],
    );
    bad(
        "inner_unknown_field",
        with_key("/shapes/2", "radious", json!(1)),
        "shapes[2]",
        &["radious"],
    );
    let mut no_type = base();
    no_type["shapes"][2].as_object_mut().unwrap().remove("type");
    bad(
        "inner_no_type",
        no_type,
        "shapes[2]",
        &["missing field `type`"],
    );
}

/// The MTL mapping by value: the test room's materials become the BSDFs their MTL lines say
/// (`Kd` → Lambert, `Kd`+`Ks`+`Ns` → modified Phong), named `OBJ:material`.
#[test]
fn test_room_materials_map_by_value() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let scene = scene::load(&root.join("test-a.json")).unwrap();
    let by_name = |name: &str| {
        let i = scene
            .material_names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("no material {name} in {:?}", scene.material_names));
        scene.materials[i]
    };
    let s = radiometry::Spectrum::splat;
    match by_name("test-room/room.obj:floor") {
        radiometry::Bsdf::Phong(p) => {
            assert_eq!((p.kd, p.ks, p.n), (s(0.5), s(0.15), 20.0), "floor: {p:?}")
        }
        other => panic!("floor is {other:?}, not Phong"),
    }
    match by_name("test-room/room.obj:white") {
        radiometry::Bsdf::Lambert(l) => assert_eq!(l.albedo, s(0.75)),
        other => panic!("white is {other:?}, not Lambert"),
    }
    match by_name("test-room/room.obj:red") {
        radiometry::Bsdf::Lambert(l) => {
            assert_eq!(l.albedo, radiometry::Spectrum::new(0.63, 0.065, 0.05))
        }
        other => panic!("red is {other:?}, not Lambert"),
    }
}

#[test]
fn sensors_load_with_their_cone() {
    let mut s = with_key("/shapes/1", "sensor", json!(true));
    s.pointer_mut("/shapes/2")
        .unwrap()
        .as_object_mut()
        .unwrap()
        .extend([
            ("sensor".to_string(), json!(true)),
            ("sensor_cone_deg".to_string(), json!(30.0)),
        ]);
    let (path, r) = load_text("sensors", &serde_json::to_string_pretty(&s).unwrap(), &[]);
    let scene = r.unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(scene.sensors.len(), 2);
    let (light, ball) = (&scene.sensors[0], &scene.sensors[1]);
    assert_eq!((light.name.as_str(), light.prims.len()), ("light", 2));
    assert!((light.area - 1.0).abs() < 1e-6, "quad area {}", light.area);
    assert_eq!((light.cos_cone, light.sin2_cone), (0.0, 1.0));
    assert_eq!(ball.name, "ball");
    assert!((ball.area - std::f32::consts::PI).abs() < 1e-5);
    assert!((ball.cos_cone - 0.75f32.sqrt()).abs() < 1e-6);
    assert!((ball.sin2_cone - 0.25).abs() < 1e-6);
    assert_eq!(scene.eye, scene::Eye::Camera);
}

#[test]
fn bad_sensor_fields_are_named() {
    for (i, cone) in [json!(0.0), json!(-5.0), json!(90.5), json!(1e30)]
        .into_iter()
        .enumerate()
    {
        let mut s = with_key("/shapes/2", "sensor", json!(true));
        s["shapes"][2]["sensor_cone_deg"] = cone;
        bad(
            &format!("cone{i}"),
            s,
            "shapes[2].sensor_cone_deg",
            &["not an angle in (0, 90]"],
        );
    }
    bad(
        "cone-without-sensor",
        with_key("/shapes/1", "sensor_cone_deg", json!(20.0)),
        "shapes[1].sensor_cone_deg",
        &["not a sensor"],
    );
    bad(
        "sensor-not-bool",
        with_key("/shapes/1", "sensor", json!("yes")),
        "shapes[1].sensor",
        &["expected a boolean"],
    );
    let mut twins = with_key("/shapes/1", "sensor", json!(true));
    twins["shapes"][2]["sensor"] = json!(true);
    twins["shapes"][2]["name"] = json!("light");
    bad("twin-sensors", twins, "shapes[2].name", &["unique"]);
}

#[test]
fn flux_needs_a_sensor() {
    let (path, r) = load_text(
        "no-sensor",
        &serde_json::to_string_pretty(&base()).unwrap(),
        &[],
    );
    let mut scene = r.unwrap();
    let e = scene
        .set_eye(scene::Eye::Sensor(0))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(&path.display().to_string()) && e.contains("no shape is a sensor"),
        "{e}"
    );
    let mut s = with_key("/shapes/1", "sensor", json!(true));
    s["shapes"][0]["sensor"] = json!(true);
    let (_, r) = load_text(
        "one-sensor",
        &serde_json::to_string_pretty(&s).unwrap(),
        &[],
    );
    let mut scene = r.unwrap();
    assert!(scene.set_eye(scene::Eye::Sensor(1)).is_ok());
    let e = scene
        .set_eye(scene::Eye::Sensor(2))
        .unwrap_err()
        .to_string();
    assert!(e.contains("there is no sensor 2: the scene has 2"), "{e}");
}

//! The fuzz harness of the normal test suite: a seeded mutator of the shipped scenes, of the
//! test room's OBJ/MTL files and of the shipped experiment files drives the library's
//! load → validate → build path (`scene::load`, `Experiment::from_json`, the memory check of a
//! render, and one small render pass of some of the scenes that load) in this process, at
//! least 20 000 cases. Every case must end in `Ok` or an error naming its file, without a
//! panic and within a time bound; the process's peak memory stays bounded.
//!
//! The mutations are those of a hostile user: byte flips, insertions, deletions and
//! truncations of the text; structural changes of the JSON (deleted, duplicated, swapped and
//! retyped values, unknown keys, extreme numbers, thousands of copies of one shape or
//! triangle); semantic ones (image sizes, type tags, file names including directories and
//! devices, grids of unknown parameters, names with `..`); and line-level changes of OBJ/MTL
//! (missing numbers, bad indices, duplicated faces, `mtllib` pointing anywhere). Deterministic
//! (fixed seeds): a failure prints the case's kind, number and input, and reproduces.
//!
//! For longer campaigns with coverage guidance see `fuzz/` (cargo fuzz, nightly).

use serde_json::{Value, json};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// No case may take longer than this (they take about a millisecond).
const CASE_LIMIT: Duration = Duration::from_secs(3);
/// Peak resident memory of the test process.
const MEMORY_LIMIT_BYTES: u64 = 4 << 30;

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e3779b97f4a7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn chance(&mut self, p: f64) -> bool {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64 <= p
    }
    fn pick<'a, T>(&mut self, xs: &'a [T]) -> &'a T {
        &xs[self.below(xs.len())]
    }
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Values a hostile file might hold anywhere.
fn interesting_value(rng: &mut Rng) -> Value {
    let long = "x".repeat(1000);
    let vals = [
        json!(null),
        json!(true),
        json!(""),
        json!("x"),
        json!("../../escape"),
        json!(long),
        json!(0),
        json!(-1),
        json!(1),
        json!(0.5),
        json!(-0.0),
        json!(1e-45),
        json!(1e39),
        json!(-1e39),
        json!(1e308),
        json!(4294967296u64),
        json!(u64::MAX),
        json!(i64::MIN),
        json!(16384),
        json!(16385),
        json!(65536),
        json!([]),
        json!({}),
        json!([0, 0, 0]),
        json!([1e30, 1e30, 1e30]),
        json!([-1, 0.5, 2]),
        json!([[0, 0, 0], [0, 0, 0], [0, 0, 0]]),
        json!("sphere"),
        json!("phong"),
        json!("cube"),
        json!("/dev/zero"),
        json!("."),
    ];
    rng.pick(&vals).clone()
}

/// Every node of a JSON tree as a path of keys/indices.
fn nodes(v: &Value, path: &mut Vec<Value>, out: &mut Vec<Vec<Value>>) {
    out.push(path.clone());
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                path.push(json!(k));
                nodes(x, path, out);
                path.pop();
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                path.push(json!(i));
                nodes(x, path, out);
                path.pop();
            }
        }
        _ => {}
    }
}

fn at<'a>(v: &'a mut Value, path: &[Value]) -> &'a mut Value {
    path.iter().fold(v, |v, k| match k {
        Value::String(s) => &mut v[s.as_str()],
        Value::Number(n) => &mut v[n.as_u64().unwrap() as usize],
        _ => unreachable!(),
    })
}

/// One structural or semantic change of a JSON document.
fn mutate_value(rng: &mut Rng, doc: &mut Value, semantic: &[(&str, Vec<Value>)]) {
    let mut all = Vec::new();
    nodes(doc, &mut Vec::new(), &mut all);
    let path = rng.pick(&all).clone();
    match rng.below(9) {
        // Replace by an interesting value.
        0 | 1 => *at(doc, &path) = interesting_value(rng),
        // Delete the node (a key of an object, an element of an array).
        2 if !path.is_empty() => {
            let (last, parent) = path.split_last().unwrap();
            match (at(doc, parent), last) {
                (Value::Object(m), Value::String(k)) => {
                    m.remove(k);
                }
                (Value::Array(a), Value::Number(i)) => {
                    a.remove(i.as_u64().unwrap() as usize);
                }
                _ => {}
            }
        }
        // Duplicate an array element, sometimes thousands of times (coincident shapes).
        3 => {
            if let Value::Array(a) = at(doc, &path)
                && !a.is_empty()
            {
                let x = a[rng.below(a.len())].clone();
                let copies = *rng.pick(&[1usize, 2, 10, 1000, 5000]);
                a.extend(std::iter::repeat_n(x, copies));
            }
        }
        // An unknown key.
        4 => {
            if let Value::Object(m) = at(doc, &path) {
                m.insert("unexpected".into(), interesting_value(rng));
            }
        }
        // Scale a number.
        5 => {
            let v = at(doc, &path);
            if let Some(x) = v.as_f64() {
                let k = *rng.pick(&[-1.0, 0.0, 1e-30, 1e6, 1e30, 1.0000001]);
                *v = serde_json::Number::from_f64(x * k).map_or(Value::Null, Value::Number);
            }
        }
        // Swap with another node's value.
        6 => {
            let other = rng.pick(&all).clone();
            let x = at(doc, &other).clone();
            if !other.starts_with(&path) && !path.starts_with(&other) {
                *at(doc, &path) = x;
            }
        }
        // A semantic mutation: a known field set to a chosen hostile value.
        _ => {
            let (field, values) = rng.pick(semantic);
            let value = rng.pick(values).clone();
            set_field(doc, field, value, rng);
        }
    }
}

/// Sets `field` (a dotted path; `*` picks a random element or key) to `value`, if it exists.
fn set_field(doc: &mut Value, field: &str, value: Value, rng: &mut Rng) {
    let parts: Vec<&str> = field.split('.').collect();
    set_path(doc, &parts, value, rng);
}

fn set_path(v: &mut Value, parts: &[&str], value: Value, rng: &mut Rng) {
    let Some((p, rest)) = parts.split_first() else {
        return;
    };
    let child = if *p == "*" {
        match v {
            Value::Array(a) if !a.is_empty() => {
                let k = rng.below(a.len());
                Some(&mut a[k])
            }
            Value::Object(m) if !m.is_empty() => {
                let k = rng.below(m.len());
                m.values_mut().nth(k)
            }
            _ => None,
        }
    } else if let Value::Object(m) = v {
        if rest.is_empty() {
            m.insert(p.to_string(), value);
            return;
        }
        m.get_mut(*p)
    } else {
        None
    };
    if let Some(c) = child {
        if rest.is_empty() {
            *c = value;
        } else {
            set_path(c, rest, value, rng);
        }
    }
}

/// Byte-level damage: flips, insertions, deletions, truncation, duplicated chunks.
fn mutate_bytes(rng: &mut Rng, text: &mut Vec<u8>) {
    if text.is_empty() {
        text.push(b'{');
        return;
    }
    let i = rng.below(text.len());
    match rng.below(6) {
        0 => text[i] ^= 1 << rng.below(8),
        1 => {
            let b = *rng.pick(b"{}[],:\"0123456789eE.-+ \n\\\x00\xff");
            text.insert(i, b);
        }
        2 => {
            let n = rng.below(16).min(text.len() - i);
            text.drain(i..i + n);
        }
        3 => text.truncate(i),
        4 => {
            let n = rng.below(64).min(text.len() - i);
            let chunk: Vec<u8> = text[i..i + n].to_vec();
            let j = rng.below(text.len());
            text.splice(j..j, chunk);
        }
        _ => text[i] = *rng.pick(b"{}[],:\"0e-"),
    }
}

/// Line-level damage of an OBJ or MTL file.
fn mutate_lines(rng: &mut Rng, text: &str, mtl: bool) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for _ in 0..1 + rng.below(3) {
        if lines.is_empty() {
            lines.push(String::new());
        }
        let i = rng.below(lines.len());
        let tokens: Vec<String> = lines[i].split_whitespace().map(str::to_string).collect();
        match rng.below(7) {
            // Drop trailing tokens: `Kd 0.5`, `f 1 2`, `v 1`.
            0 if tokens.len() > 1 => {
                let keep = 1 + rng.below(tokens.len() - 1);
                lines[i] = tokens[..keep].join(" ");
            }
            // Replace a token.
            1 if !tokens.is_empty() => {
                let mut t = tokens.clone();
                let k = rng.below(t.len());
                t[k] = rng
                    .pick(&[
                        "0",
                        "-1",
                        "-100000",
                        "99999999999",
                        "nan",
                        "inf",
                        "-inf",
                        "1e39",
                        "",
                        "1/2/3",
                        "//",
                        "1//",
                        "x",
                        "-0",
                        "1e-45",
                        "255",
                        "256",
                        "7",
                        "3",
                    ])
                    .to_string();
                lines[i] = t.join(" ");
            }
            // Duplicate a line, sometimes thousands of times (coincident faces).
            2 => {
                let n = *rng.pick(&[1usize, 5, 2000]);
                let l = lines[i].clone();
                for _ in 0..n {
                    lines.insert(i, l.clone());
                }
            }
            3 => {
                lines.remove(i);
            }
            // A hostile directive.
            _ => {
                let line = if mtl {
                    rng.pick(&[
                        "Kd 0.5",
                        "Ks",
                        "Ke 1 1",
                        "Ns -5",
                        "Ni 0",
                        "illum 7",
                        "illum 3",
                        "illum 300",
                        "illum x",
                        "newmtl",
                        "newmtl white",
                        "Kd 2 2 2",
                        "Ks 0.9 0.9 0.9",
                        "Tf 1",
                        "d",
                        "map_Kd",
                    ])
                    .to_string()
                } else {
                    rng.pick(&[
                        "mtllib room.mtl",
                        "mtllib missing.mtl",
                        "mtllib /dev/zero",
                        "mtllib .",
                        "mtllib room.obj",
                        "usemtl nothing",
                        "usemtl",
                        "o",
                        "g x",
                        "f 1 2 3 4 5 6 7",
                        "f -1 -2 -3",
                        "f 0 0 0",
                        "f 1 1 1",
                        "vn 0 0 0",
                        "v nan 0 0",
                        "v 1e39 0 0",
                        "f 1/1/1 2/2/2 3/3/3",
                    ])
                    .to_string()
                };
                lines.insert(i, line);
            }
        }
    }
    lines.join("\n") + "\n"
}

#[derive(Default)]
struct Tally {
    cases: usize,
    ok: usize,
    errors: usize,
    rendered: usize,
    slowest: (Duration, String),
    failures: Vec<String>,
}

impl Tally {
    /// Runs one case: no panic, within the time bound, an error naming `file_hint`.
    fn case(
        &mut self,
        label: String,
        input: &[u8],
        file_hint: &str,
        f: impl FnOnce() -> Result<(), String>,
    ) {
        self.cases += 1;
        let t0 = Instant::now();
        let r = catch_unwind(AssertUnwindSafe(f));
        let dt = t0.elapsed();
        if dt > self.slowest.0 {
            self.slowest = (dt, label.clone());
        }
        let show = || String::from_utf8_lossy(&input[..input.len().min(600)]).into_owned();
        match r {
            Err(p) => {
                let msg = p
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                self.failures
                    .push(format!("{label}: PANIC {msg}\ninput: {}", show()));
            }
            Ok(Ok(())) => self.ok += 1,
            Ok(Err(e)) => {
                self.errors += 1;
                if !e.contains(file_hint) {
                    self.failures
                        .push(format!("{label}: error does not name `{file_hint}`: {e}"));
                }
            }
        }
        if dt > CASE_LIMIT {
            self.failures
                .push(format!("{label}: took {dt:?}\ninput: {}", show()));
        }
    }
}

/// A scene that loaded: the memory check, and for small images one pass of a render.
fn exercise(scene: &scene::Scene, k: usize, tally_rendered: &mut usize) -> Result<(), String> {
    let settings = transport::RenderSettings::default();
    runner::limits::check_render(scene, &settings)?;
    let (w, h) = (scene.camera.width, scene.camera.height);
    if k.is_multiple_of(16) && w * h <= 1024 {
        let scheme = transport::parse_scheme(if k.is_multiple_of(32) {
            "balance"
        } else {
            "path-tracing"
        })
        .unwrap();
        let mut r = transport::Render::new(scene, scheme.as_ref(), settings);
        r.pass();
        *tally_rendered += 1;
    }
    Ok(())
}

fn scene_semantics() -> Vec<(&'static str, Vec<Value>)> {
    vec![
        (
            "camera.width",
            vec![
                json!(0),
                json!(1),
                json!(16384),
                json!(16385),
                json!(u32::MAX),
            ],
        ),
        (
            "camera.height",
            vec![json!(0), json!(1), json!(16384), json!(70000)],
        ),
        (
            "camera.fov_deg",
            vec![json!(0), json!(179), json!(180), json!(1e-30)],
        ),
        (
            "camera.up",
            vec![json!([0, 0, 0]), json!([0, 0, -1]), json!([0, 1, 0])],
        ),
        ("camera.fov_axis", vec![json!("diagonal"), json!("smaller")]),
        (
            "shapes.*.type",
            vec![
                json!("sphere"),
                json!("quad"),
                json!("triangles"),
                json!("obj"),
                json!("cube"),
            ],
        ),
        (
            "shapes.*.file",
            vec![
                json!("test-room/room.obj"),
                json!("nonexistent.obj"),
                json!("."),
                json!("/dev/zero"),
                json!("/dev/null"),
                json!("test-room/room.mtl"),
                json!("../../../../etc/passwd"),
            ],
        ),
        (
            "shapes.*.radius",
            vec![json!(0), json!(-1), json!(1e16), json!(1e-30)],
        ),
        (
            "shapes.*.emission",
            vec![
                json!([1e30, 1e30, 1e30]),
                json!([-1, 0, 0]),
                json!([0, 0, 0]),
            ],
        ),
        (
            "shapes.*.material",
            vec![json!("nothing"), json!(""), json!(7)],
        ),
        (
            "materials.*.type",
            vec![
                json!("lambert"),
                json!("phong"),
                json!("mirror"),
                json!("glass"),
                json!("metal"),
            ],
        ),
        (
            "materials.*.ior",
            vec![json!(0), json!(1), json!(-1.5), json!(1e30)],
        ),
        ("materials.*.n", vec![json!(-1), json!(1e30), json!(0)]),
        (
            "materials.*.kd",
            vec![json!([0.9, 0.9, 0.9]), json!([2, 0, 0])],
        ),
        ("materials.*.ks", vec![json!([0.9, 0.9, 0.9])]),
    ]
}

fn experiment_semantics() -> Vec<(&'static str, Vec<Value>)> {
    let huge_grid: serde_json::Map<String, Value> = ["a", "b", "c", "d"]
        .iter()
        .map(|k| (k.to_string(), json!((0..100).collect::<Vec<_>>())))
        .collect();
    vec![
        (
            "name",
            vec![
                json!("../../escape"),
                json!("/abs"),
                json!(".hidden"),
                json!(""),
                json!("ok-name"),
            ],
        ),
        (
            "schemes.*",
            vec![
                json!({"name": "extended-pt", "grid": Value::Object(huge_grid)}),
                json!({"name": "specularity", "grid": {"n0": [1e-6, 1e9, 0]}}),
                json!({"name": "power", "grid": {"beta": (0..2000).map(|i| i as f64 * 0.01 + 0.01).collect::<Vec<_>>()}}),
                json!("specularity:n0=1e-6"),
                json!("bogus"),
                json!("balance:t1=maybe"),
                json!({"name": "balance:t1=false"}),
            ],
        ),
        (
            "seeds",
            vec![
                json!(0),
                json!(1e18),
                json!(100001),
                json!([1, 1]),
                json!(-1),
            ],
        ),
        (
            "budgets.spp",
            vec![json!([0]), json!([1e12]), json!([1.5]), json!([])],
        ),
        (
            "budgets.rays",
            vec![json!([1e30]), json!([-1]), json!([1, 1])],
        ),
        ("max_depth", vec![json!(0), json!(-2), json!(1000000)]),
        ("sampler", vec![json!("halton"), json!("sobol")]),
        ("images", vec![json!("everything"), json!("all")]),
        ("reference_dir", vec![json!("/dev/null"), json!("")]),
    ]
}

#[test]
fn hostile_scene_obj_mtl_and_experiment_files_never_panic() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    // The shipped scenes with their OBJ/MTL beside them, and a tiny scene for experiments.
    let room = root().join("scenes/test-room");
    std::fs::create_dir_all(dir.join("test-room")).unwrap();
    for f in ["room.obj", "room.mtl"] {
        std::fs::copy(room.join(f), dir.join("test-room").join(f)).unwrap();
    }
    let mut tiny: Value =
        serde_json::from_str(&std::fs::read_to_string(root().join("scenes/furnace.json")).unwrap())
            .unwrap();
    tiny["camera"]["width"] = 4.into();
    tiny["camera"]["height"] = 4.into();
    let tiny_path = dir.join("tiny.json");
    std::fs::write(&tiny_path, tiny.to_string()).unwrap();

    let mut tally = Tally::default();
    let mut rng = Rng(20261215);
    let scene_path = dir.join("scene.json");
    let semantics = scene_semantics();

    // 1. Scene files: structural and semantic mutations, then byte damage.
    let scenes = ["cornell-box", "furnace", "test-a", "test-b"];
    for k in 0..9000 {
        let name = scenes[k % scenes.len()];
        let text = std::fs::read_to_string(root().join(format!("scenes/{name}.json"))).unwrap();
        let mut doc: Value = serde_json::from_str(&text).unwrap();
        // Small images, so that the scenes that load can render a pass.
        doc["camera"]["width"] = 16.into();
        doc["camera"]["height"] = 12.into();
        for _ in 0..1 + rng.below(3) {
            mutate_value(&mut rng, &mut doc, &semantics);
        }
        let mut bytes = doc.to_string().into_bytes();
        if rng.chance(0.4) {
            for _ in 0..1 + rng.below(3) {
                mutate_bytes(&mut rng, &mut bytes);
            }
        }
        let text = String::from_utf8_lossy(&bytes).into_owned();
        let mut rendered = 0;
        tally.case(format!("scene {name} #{k}"), &bytes, "scene.json", || {
            let scene = scene::Scene::from_json(&text, &scene_path).map_err(|e| e.to_string())?;
            exercise(&scene, k, &mut rendered)
        });
        tally.rendered += rendered;
    }

    // 2. OBJ and MTL files of the test room, loaded through test-a.
    let obj_text = std::fs::read_to_string(room.join("room.obj")).unwrap();
    let mtl_text = std::fs::read_to_string(room.join("room.mtl")).unwrap();
    let mut test_a: Value =
        serde_json::from_str(&std::fs::read_to_string(root().join("scenes/test-a.json")).unwrap())
            .unwrap();
    test_a["camera"]["width"] = 16.into();
    test_a["camera"]["height"] = 12.into();
    let test_a = test_a
        .to_string()
        .replace("test-room/room.obj", "m/room.obj");
    std::fs::create_dir_all(dir.join("m")).unwrap();
    for k in 0..6000 {
        let (obj, mtl) = match k % 3 {
            0 => (mutate_lines(&mut rng, &obj_text, false), mtl_text.clone()),
            1 => (obj_text.clone(), mutate_lines(&mut rng, &mtl_text, true)),
            _ => {
                let mut b = obj_text.clone().into_bytes();
                mutate_bytes(&mut rng, &mut b);
                let mut m = mtl_text.clone().into_bytes();
                mutate_bytes(&mut rng, &mut m);
                (
                    String::from_utf8_lossy(&b).into_owned(),
                    String::from_utf8_lossy(&m).into_owned(),
                )
            }
        };
        std::fs::write(dir.join("m/room.obj"), &obj).unwrap();
        std::fs::write(dir.join("m/room.mtl"), &mtl).unwrap();
        let input = format!("--- room.obj\n{obj}\n--- room.mtl\n{mtl}");
        let mut rendered = 0;
        tally.case(
            format!("obj/mtl #{k}"),
            input.as_bytes(),
            "scene.json",
            || {
                let scene =
                    scene::Scene::from_json(&test_a, &scene_path).map_err(|e| e.to_string())?;
                exercise(&scene, k, &mut rendered)
            },
        );
        tally.rendered += rendered;
    }

    // 3. Experiment files (their scenes replaced by the tiny one).
    let semantics = experiment_semantics();
    let tiny_s = tiny_path.display().to_string();
    for k in 0..6000 {
        let name = ["paper-ab", "weights"][k % 2];
        let text =
            std::fs::read_to_string(root().join(format!("experiments/{name}.json"))).unwrap();
        let mut doc: Value = serde_json::from_str(&text).unwrap();
        doc["scenes"] = json!([tiny_s]);
        for _ in 0..1 + rng.below(3) {
            mutate_value(&mut rng, &mut doc, &semantics);
        }
        let mut bytes = doc.to_string().into_bytes();
        if rng.chance(0.3) {
            mutate_bytes(&mut rng, &mut bytes);
        }
        let text = String::from_utf8_lossy(&bytes).into_owned();
        tally.case(
            format!("experiment {name} #{k}"),
            &bytes,
            "fuzz.json",
            || {
                runner::experiment::Experiment::from_json(&text, "fuzz.json", "fuzz").map(|e| {
                    // Canonical scheme names read back.
                    for s in &e.schemes {
                        let back = transport::parse_scheme(&s.name).expect("canonical name parses");
                        assert_eq!(back.name(), s.name);
                    }
                })
            },
        );
    }

    let peak = peak_memory();
    eprintln!(
        "{} cases: {} loaded, {} errors, {} rendered a pass; slowest {:?} ({}); peak memory {} MiB",
        tally.cases,
        tally.ok,
        tally.errors,
        tally.rendered,
        tally.slowest.0,
        tally.slowest.1,
        peak.map_or(-1, |p| (p >> 20) as i64)
    );
    assert!(
        tally.failures.is_empty(),
        "{} of {} cases failed; the first:\n{}",
        tally.failures.len(),
        tally.cases,
        tally.failures[..tally.failures.len().min(5)].join("\n\n")
    );
    assert!(tally.cases >= 20_000);
    // The mutator must reach both outcomes often, or it tests little.
    assert!(
        tally.ok > 1000 && tally.errors > 5000,
        "{} ok, {} errors",
        tally.ok,
        tally.errors
    );
    if let Some(p) = peak {
        assert!(p < MEMORY_LIMIT_BYTES, "peak memory {} MiB", p >> 20);
    }
}

/// Peak resident memory of this process (VmHWM), where the system reports it.
fn peak_memory() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    Some(line.split_whitespace().nth(1)?.parse::<u64>().ok()? * 1024)
}

/// The harness finds what it is built to find: a loader that panics on a malformed MTL line
/// (as tobj's did) is reported as a failure, not passed.
#[test]
fn the_harness_reports_a_panic() {
    let mut tally = Tally::default();
    tally.case("probe".into(), b"Kd 0.5", "x", || -> Result<(), String> {
        let v: Vec<f32> = "0.5"
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect();
        let _: [f32; 3] = v.try_into().unwrap();
        Ok(())
    });
    assert_eq!(tally.failures.len(), 1);
    assert!(tally.failures[0].contains("PANIC"));
}

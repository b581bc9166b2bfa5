//! Helpers of the runner's integration tests: temporary directories, tiny copies of the
//! shipped scenes, small references.
#![allow(dead_code)]

use runner::reference::{ReferenceJob, ReferenceOutcome};
use std::path::{Path, PathBuf};

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

/// A fresh, empty temporary directory owned by one test and removed when it is dropped; it
/// dereferences to its path. Nothing is shared between tests (no per-process folder).
pub struct TestDir(tempfile::TempDir);

impl std::ops::Deref for TestDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        self.0.path()
    }
}

impl AsRef<Path> for TestDir {
    fn as_ref(&self) -> &Path {
        self.0.path()
    }
}

/// A fresh, empty temporary directory for one test; `name` only makes it recognisable.
pub fn tmp(name: &str) -> TestDir {
    TestDir(
        tempfile::Builder::new()
            .prefix(&format!("grdf-{name}-"))
            .tempdir()
            .expect("creating a temporary directory"),
    )
}

/// Writes a copy of `scenes/SRC.json` with a `size`×`size` camera as `dir/NAME.json`.
pub fn tiny_scene(dir: &Path, src: &str, name: &str, size: u32) -> PathBuf {
    let text = std::fs::read_to_string(root().join("scenes").join(format!("{src}.json"))).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["camera"]["width"] = size.into();
    v["camera"]["height"] = size.into();
    let p = dir.join(format!("{name}.json"));
    std::fs::write(&p, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    p
}

/// A small reference of `scene` in `dir/ref`.
pub fn reference(dir: &Path, scene: &Path, spp: u32) -> PathBuf {
    let refdir = dir.join("ref");
    let mut job = ReferenceJob::new(scene, spp);
    job.dir = refdir.clone();
    job.threads = 1;
    match runner::reference::run(&job).unwrap() {
        ReferenceOutcome::Done { .. } => {}
        o => panic!("{o:?}"),
    }
    refdir
}

/// A tiny furnace and Cornell box with references, in `dir`.
pub fn tiny_setup(dir: &Path) -> (PathBuf, PathBuf, PathBuf) {
    let f = tiny_scene(dir, "furnace", "furnace8", 8);
    let c = tiny_scene(dir, "cornell-box", "cornell12", 12);
    reference(dir, &f, 16);
    let r = reference(dir, &c, 16);
    (f, c, r)
}

/// An experiment file over the tiny scenes.
pub fn write_experiment(dir: &Path, name: &str, body: serde_json::Value) -> PathBuf {
    let p = dir.join(format!("{name}.json"));
    std::fs::write(&p, serde_json::to_string_pretty(&body).unwrap()).unwrap();
    p
}

/// Records without timing fields, keyed and sorted, for comparisons.
pub fn numbers(
    records: &[runner::results::CellRecord],
) -> Vec<(runner::results::CellKey, serde_json::Value)> {
    let mut v: Vec<_> = records.iter().map(|r| (r.key(), r.numbers())).collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    v
}

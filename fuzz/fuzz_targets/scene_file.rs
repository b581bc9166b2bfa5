//! Scene JSON through parsing, validation, the build (BVH, emitters) and the memory check of a
//! render. Seed corpus: `scenes/*.json`. Every input must give `Ok` or an error; never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    // OBJ paths resolve against scenes/, as for the shipped scenes.
    let path = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/fuzz.json"));
    if let Ok(scene) = scene::Scene::from_json(text, path) {
        let _ = runner::limits::check_render(&scene, &transport::RenderSettings::default());
    }
});

//! OBJ and MTL text through the scene loader: the input is split at the first line `%%%` into
//! an OBJ and an MTL file, written to a temporary folder and loaded as the room of test-a.
//! Seed corpus: `scenes/test-room/room.obj` + `%%%` + `room.mtl`.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let (obj, mtl) = text.split_once("\n%%%\n").unwrap_or((text, ""));
    let dir = std::env::temp_dir().join(format!("grdf-fuzz-obj-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("room.obj"), obj).unwrap();
    std::fs::write(dir.join("room.mtl"), mtl).unwrap();
    let scene = include_str!("../../scenes/test-a.json").replace("test-room/room.obj", "room.obj");
    let _ = scene::Scene::from_json(&scene, &dir.join("scene.json"));
});

//! How grdf's costs grow (`cargo bench -p runner --bench scaling`): not a timed test, a
//! measurement to compare changes by.
//!
//! 1. Ray throughput against triangle count: the Cornell box with a generated mesh (a bumpy
//!    sphere of 10² … 10⁶ triangles, written as an OBJ and loaded like any scene) in its middle;
//!    closest-hit and occlusion rays per second on one thread for the incoherent rays of
//!    path-traced eye subpaths (extension rays and next-event shadow rays), best of three; with
//!    the BVH build time and the scene's memory.
//! 2. Memory against samples per pixel: `grdf render` of the Cornell box at 4 … 1024 spp; the
//!    peak resident memory its sidecar records stays flat (the film is the only per-pixel
//!    state; nothing grows with the sample count).
//!
//! Writes `target/bench-scaling/scaling.json` and `ray-scaling.png` (copied into `docs/images/`
//! for `docs/results.md`). `GRDF_SCALING_MAX=100000` stops at a smaller mesh.

use geometry::{Ray, RayCounts, RayKind};
use runner::plot::{Plot, PlotPoint};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// An OBJ of a sphere of radius 0.35 at (0, −0.3, 0) with a bumpy surface, about `n` triangles.
fn bumpy_sphere_obj(n: usize) -> String {
    // stacks × slices × 2 triangles.
    let stacks = ((n as f64 / 4.0).sqrt().round() as usize).max(3);
    let slices = 2 * stacks;
    let mut s = String::with_capacity(n * 60);
    for i in 0..=stacks {
        let th = std::f64::consts::PI * i as f64 / stacks as f64;
        for j in 0..slices {
            let ph = 2.0 * std::f64::consts::PI * j as f64 / slices as f64;
            let r = 0.35 * (1.0 + 0.05 * (7.0 * th).sin() * (9.0 * ph).cos());
            let (x, y, z) = (
                r * th.sin() * ph.cos(),
                -0.3 + r * th.cos(),
                r * th.sin() * ph.sin(),
            );
            writeln!(s, "v {x:.6} {y:.6} {z:.6}").unwrap();
        }
    }
    let idx = |i: usize, j: usize| i * slices + (j % slices) + 1;
    for i in 0..stacks {
        for j in 0..slices {
            let (a, b, c, d) = (idx(i, j), idx(i, j + 1), idx(i + 1, j), idx(i + 1, j + 1));
            if i > 0 {
                writeln!(s, "f {a} {c} {b}").unwrap();
            }
            if i + 1 < stacks {
                writeln!(s, "f {b} {c} {d}").unwrap();
            }
        }
    }
    s
}

/// The Cornell box scene file with one more shape: the OBJ `mesh.obj` beside it.
fn scene_with_mesh(dir: &Path, n: usize) -> PathBuf {
    let text = std::fs::read_to_string(root().join("scenes/cornell-box.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["shapes"].as_array_mut().unwrap().push(serde_json::json!({
        "type": "obj", "name": "mesh", "file": "mesh.obj", "material": "white"
    }));
    std::fs::write(dir.join("mesh.obj"), bumpy_sphere_obj(n)).unwrap();
    let p = dir.join("scene.json");
    std::fs::write(&p, serde_json::to_string(&v).unwrap()).unwrap();
    p
}

/// Rays per second of `f` over `rays`, best of three.
fn rate(rays: &[Ray], f: impl Fn(&Ray) -> bool) -> f64 {
    (0..3)
        .map(|_| {
            let t = Instant::now();
            let hits = rays.iter().filter(|r| f(r)).count();
            std::hint::black_box(hits);
            rays.len() as f64 / t.elapsed().as_secs_f64()
        })
        .fold(0.0, f64::max)
}

fn main() {
    // `cargo bench` passes --bench; nothing to parse.
    let max: usize = std::env::var("GRDF_SCALING_MAX")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1_000_000);
    let out = root().join("target/bench-scaling");
    std::fs::create_dir_all(&out).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let mut rows = Vec::new();
    println!("triangles  build-s  memory-MiB  closest-hit-Mrays/s  occlusion-Mrays/s");
    for n in [100usize, 1_000, 10_000, 100_000, 1_000_000] {
        if n > max {
            break;
        }
        let path = scene_with_mesh(tmp.path(), n);
        let t = Instant::now();
        let scene = scene::load(&path).expect("generated scene loads");
        let build = t.elapsed().as_secs_f64();
        let tris = scene.accel.shapes().len();
        let (ext, shadow) = transport::walk::path_traced_rays(&scene, 200_000, 3);
        let closest = rate(&ext, |r| {
            let mut c = RayCounts::default();
            scene
                .accel
                .intersect(r, RayKind::EyeExtension, &mut c)
                .is_some()
        });
        let occlusion = rate(&shadow, |r| {
            let mut c = RayCounts::default();
            scene.accel.unoccluded(r, &mut c)
        });
        let mem = scene.memory_bytes() as f64 / (1 << 20) as f64;
        println!(
            "{tris:>9}  {build:7.3}  {mem:10.1}  {:19.2}  {:17.2}",
            closest / 1e6,
            occlusion / 1e6
        );
        rows.push(serde_json::json!({
            "triangles": tris, "load_and_build_seconds": build, "scene_memory_bytes": scene.memory_bytes(),
            "closest_hit_rays_per_second": closest, "occlusion_rays_per_second": occlusion,
        }));
    }

    // Memory against spp.
    let grdf = env!("CARGO_BIN_EXE_grdf");
    let mut memory = Vec::new();
    println!("spp  peak-resident-MiB (grdf render, Cornell box 256², path-tracing)");
    for spp in [4u32, 16, 64, 256, 1024] {
        let exr = tmp.path().join(format!("m{spp}.exr"));
        let st = std::process::Command::new(grdf)
            .arg("render")
            .arg(root().join("scenes/cornell-box.json"))
            .args(["--spp", &spp.to_string(), "--out"])
            .arg(&exr)
            .output()
            .expect("grdf runs");
        assert!(
            st.status.success(),
            "{}",
            String::from_utf8_lossy(&st.stderr)
        );
        let side: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(exr.with_extension("json")).unwrap())
                .unwrap();
        let peak = side["peak_memory_bytes"].as_u64();
        println!(
            "{spp:>4}  {}",
            peak.map_or("unknown".into(), |b| format!(
                "{:.1}",
                b as f64 / (1 << 20) as f64
            ))
        );
        memory.push(serde_json::json!({ "spp": spp, "peak_memory_bytes": peak }));
    }

    let json = serde_json::json!({
        "grdf_version": env!("CARGO_PKG_VERSION"),
        "rays": rows, "memory_vs_spp": memory,
        "note": "one thread; rays from path-traced eye subpaths of the Cornell box with a bumpy sphere mesh",
    });
    std::fs::write(
        out.join("scaling.json"),
        serde_json::to_string_pretty(&json).unwrap(),
    )
    .unwrap();
    plot(&out.join("ray-scaling.png"), &rows);
    println!("wrote {}", out.display());
}

/// Log-log plot of both ray rates against triangle count, with the runner's plotting code.
fn plot(path: &Path, rows: &[serde_json::Value]) {
    let pts = |key: &str| -> Vec<PlotPoint> {
        rows.iter()
            .map(|r| PlotPoint::new(r["triangles"].as_f64().unwrap(), r[key].as_f64().unwrap()))
            .collect()
    };
    runner::plot::register_embedded_font();
    let plot = Plot::new(
        "Ray throughput vs triangle count (one thread)",
        "triangles",
        "rays per second",
    )
    .with_series("closest hit", pts("closest_hit_rays_per_second"))
    .with_series("occlusion", pts("occlusion_rays_per_second"));
    plot.write_png(path).unwrap();
}

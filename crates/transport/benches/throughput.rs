//! Speed of grdf, for comparing changes (`cargo bench -p transport`): on the Cornell box and
//! the paper's test scenes at 256×256, on one thread,
//! - closest-hit and occlusion rays per second for incoherent rays taken from path tracing
//!   (the extension rays of eye subpaths and their next-event shadow rays), on the Cornell box
//!   and test-b;
//! - path-tracing, `pt-mis` and balance-BDPT samples per second (unlimited depth, Russian
//!   roulette).
//!
//! Criterion reports them as elements per second ("thrpt").

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use geometry::{RayCounts, RayKind};
use std::path::Path;
use transport::{Render, RenderSettings, parse_scheme};

fn load(name: &str) -> Option<scene::Scene> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(name);
    if !p.exists() {
        eprintln!("skipping {name}: not found");
        return None;
    }
    Some(scene::load(&p).expect("shipped scene loads"))
}

fn rays(c: &mut Criterion) {
    for name in ["cornell-box", "test-b"] {
        let Some(scene) = load(&format!("{name}.json")) else {
            continue;
        };
        let (ext, shadow) = transport::walk::path_traced_rays(&scene, 200_000, 3);
        let mut g = c.benchmark_group(format!("rays/{name}"));
        g.sample_size(10);
        g.throughput(Throughput::Elements(ext.len() as u64));
        g.bench_function("closest-hit", |b| {
            b.iter(|| {
                let mut counts = RayCounts::default();
                ext.iter()
                    .filter(|r| {
                        scene
                            .accel
                            .intersect(r, RayKind::EyeExtension, &mut counts)
                            .is_some()
                    })
                    .count()
            })
        });
        g.throughput(Throughput::Elements(shadow.len() as u64));
        g.bench_function("occlusion", |b| {
            b.iter(|| {
                let mut counts = RayCounts::default();
                shadow
                    .iter()
                    .filter(|r| scene.accel.unoccluded(r, &mut counts))
                    .count()
            })
        });
        g.finish();
    }
}

fn samples(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    for (scene_name, schemes) in [
        (
            "cornell-box.json",
            &["path-tracing", "pt-mis", "balance"][..],
        ),
        ("test-a.json", &["path-tracing", "pt-mis"][..]),
        ("test-b.json", &["path-tracing", "pt-mis", "balance"][..]),
    ] {
        let Some(scene) = load(scene_name) else {
            continue;
        };
        let mut g = c.benchmark_group(format!("samples/{}", scene_name.trim_end_matches(".json")));
        g.sample_size(10);
        let pixels = (scene.camera.width * scene.camera.height) as u64;
        g.throughput(Throughput::Elements(pixels));
        for name in schemes {
            let scheme = parse_scheme(name).unwrap();
            g.bench_function(*name, |b| {
                let mut r = Render::new(&scene, scheme.as_ref(), RenderSettings::default());
                b.iter(|| pool.install(|| r.pass()))
            });
        }
        g.finish();
    }
}

criterion_group!(benches, rays, samples);
criterion_main!(benches);

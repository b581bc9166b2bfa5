//! Speed of grdf, for comparing changes (`cargo bench -p transport`): on the Cornell box and
//! the paper's test scenes at 256×256, on one thread,
//! - closest-hit and occlusion rays per second for incoherent rays taken from path tracing
//!   (the extension rays of eye subpaths and their next-event shadow rays);
//! - path-tracing, `pt-mis` and balance-BDPT samples per second (unlimited depth, Russian
//!   roulette).
//!
//! Criterion reports them as elements per second ("thrpt").

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use geometry::{Ray, RayCounts, RayKind, spawn_ray, spawn_ray_to};
use std::path::Path;
use transport::sampler::{SampleStream, SamplerKind, Stream};
use transport::walk::{WalkLimits, eye_subpath};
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

/// Extension rays and next-event shadow rays of path-traced eye subpaths.
fn path_rays(scene: &scene::Scene, count: usize) -> (Vec<Ray>, Vec<Ray>) {
    let (mut ext, mut shadow) = (Vec::new(), Vec::new());
    let mut path = Vec::new();
    let mut counts = RayCounts::default();
    let (w, h) = (scene.camera.width, scene.camera.height);
    let mut k = 0u32;
    while ext.len() < count {
        let pixel = k % (w * h);
        let mut s = SampleStream::new(SamplerKind::Independent, 3, pixel, k, Stream::Eye);
        let mut l = SampleStream::new(SamplerKind::Independent, 3, pixel, k, Stream::NextEvent);
        k += 1;
        let r = glam::Vec2::new((pixel % w) as f32, (pixel / w) as f32) + s.next_2d();
        let limits = WalkLimits {
            max_vertices: 64,
            roulette: true,
            densities: false,
        };
        eye_subpath(scene, r, &mut s, limits, None, &mut path, &mut counts);
        for pair in path.windows(2).skip(1) {
            let (a, b) = (&pair[0], &pair[1]);
            ext.push(spawn_ray(a.p, a.ng, (b.p - a.p).normalize()));
        }
        for v in path.iter().skip(1) {
            if let Some(ls) = scene.lights.sample(&scene.accel, l.next_1d(), l.next_2d()) {
                shadow.push(spawn_ray_to(v.p, v.ng, ls.point.p, ls.point.ng));
            }
        }
    }
    (ext, shadow)
}

fn rays(c: &mut Criterion) {
    let Some(scene) = load("cornell-box.json") else {
        return;
    };
    let (ext, shadow) = path_rays(&scene, 200_000);
    let mut g = c.benchmark_group("rays/cornell-box");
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

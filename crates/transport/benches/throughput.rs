//! Speed of grdf, for comparing changes (`cargo bench -p transport`): on the Cornell box and
//! the paper's test scenes at 256×256, on one thread,
//! - closest-hit and occlusion rays per second for incoherent rays taken from path tracing
//!   (the extension rays of eye subpaths and their next-event shadow rays), on the Cornell box
//!   and test-b;
//! - path-tracing, `pt-mis` and balance-BDPT samples per second (unlimited depth, Russian
//!   roulette);
//! - four-dimensional sets of the padded Owen-scrambled Sobol sampler per second (`sampler`),
//!   independent ones and ones that each wait for the last, and of the Z-order sampler as a
//!   stream hands them out.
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

fn sampler(c: &mut Criterion) {
    use transport::sampler::{mix64, sobol_set, sobol_sets2};
    const SETS: u64 = 100_000;
    let mut g = c.benchmark_group("sampler");
    g.throughput(Throughput::Elements(SETS));
    // Independent sets (how many the CPU can overlap) and sets each of which needs the last
    // (the latency of one, which a walk pays where nothing else is left to overlap with it).
    g.bench_function("sobol-set", |b| {
        b.iter(|| {
            let mut sum = 0.0f32;
            for k in 0..SETS {
                let v = sobol_set(std::hint::black_box(k as u32).reverse_bits(), mix64(k));
                sum += v[0] + v[1] + v[2] + v[3];
            }
            sum
        })
    });
    g.bench_function("sobol-set-chained", |b| {
        b.iter(|| {
            let mut x = 0u64;
            for k in 0..SETS {
                let v = sobol_set((k as u32).reverse_bits(), x ^ k);
                // Both pairs' seeds depend on the last set.
                x = ((v[0].to_bits() as u64) << 32) | v[3].to_bits() as u64;
            }
            x
        })
    });
    // Two sets of one index, the eye walk's per bounce (its bounce's and its next-event set):
    // independent calls, and calls each of which needs the last.
    g.bench_function("sobol-sets2", |b| {
        b.iter(|| {
            let mut sum = 0.0f32;
            for k in 0..SETS {
                let h = [mix64(k), mix64(k ^ 0x55)];
                let v = sobol_sets2(std::hint::black_box(k as u32).reverse_bits(), h);
                sum += v[0][0] + v[0][3] + v[1][0] + v[1][3];
            }
            sum
        })
    });
    g.bench_function("sobol-sets2-chained", |b| {
        b.iter(|| {
            let mut x = 0u64;
            for k in 0..SETS {
                let v = sobol_sets2((k as u32).reverse_bits(), [x ^ k, x.rotate_left(17)]);
                x = ((v[0][0].to_bits() as u64) << 32) | v[1][3].to_bits() as u64;
            }
            x
        })
    });
    // Sets of the Z-order sampler (`zsobol`) as a stream hands them out, for a 256×256 image
    // at 256 samples per pixel: twelve base-4 digits, each permuted by a hash, per pair.
    g.bench_function("zsobol-set", |b| {
        use transport::sampler::{SampleStream, Stream, ZOrder};
        let z = ZOrder::new(256, 256, 256);
        b.iter(|| {
            let mut sum = 0.0f32;
            for k in 0..SETS / 8 {
                let (x, y) = ((k % 256) as u32, ((k / 256) % 256) as u32);
                let mut s = SampleStream::z_sobol(0, z, x, y, (k % 256) as u32, Stream::Eye);
                for _ in 0..8 {
                    s.align();
                    sum += s.next_1d() + s.next_1d() + s.next_1d() + s.next_1d();
                }
            }
            sum
        })
    });
    g.finish();
}

criterion_group!(benches, rays, samples, sampler);
criterion_main!(benches);

//! Determinism: the same seed gives bit-identical images (and EXR files) with 1 and 2 threads,
//! for path tracing and for bidirectional schemes whose light-tracing splats land in other
//! pixels than their own, and for the schemes that learn (a pilot and per-pixel factors; the
//! direct estimator's per-pixel sums).

mod common;
use common::*;
use runner::render::{Budget, render};
use transport::{RenderSettings, SamplerKind};

fn image(scheme: &str, threads: usize, sampler: SamplerKind) -> runner::image::Image {
    let scene = scene_at("cornell-box.json", 40, 40);
    let scheme = transport::parse_scheme(scheme).unwrap();
    let settings = RenderSettings {
        seed: 17,
        max_depth: -1,
        sampler,
        russian_roulette: true,
        roulette_depth: 1,
        strategy_images: None,
        planned_spp: None,
    };
    render(
        &scene,
        scheme.as_ref(),
        settings,
        Budget::Spp(6),
        None,
        threads,
        None,
    )
    .unwrap()
    .image
}

#[test]
fn same_seed_same_image_with_one_and_two_threads() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    // variance-aware: a pilot of 1 of the 6 passes, factors learned from it; optimal: the
    // direct estimates of every pixel.
    for scheme in [
        "path-tracing",
        "balance",
        "light-tracing",
        "specularity",
        "variance-aware:tile=8",
        "optimal",
    ] {
        for sampler in [
            SamplerKind::Sobol,
            SamplerKind::ZSobol,
            SamplerKind::Independent,
        ] {
            let a = image(scheme, 1, sampler);
            let b = image(scheme, 2, sampler);
            let bits = |i: &runner::image::Image| {
                i.pixels
                    .iter()
                    .flat_map(|p| p.to_array().map(f32::to_bits))
                    .collect::<Vec<_>>()
            };
            assert_eq!(
                bits(&a),
                bits(&b),
                "{scheme} {sampler}: images differ between 1 and 2 threads"
            );
            let (pa, pb) = (dir.join("a.exr"), dir.join("b.exr"));
            a.write_exr(&pa, false).unwrap();
            b.write_exr(&pb, false).unwrap();
            assert_eq!(
                std::fs::read(&pa).unwrap(),
                std::fs::read(&pb).unwrap(),
                "{scheme}: EXR files differ"
            );
        }
    }
}

#[test]
fn different_seeds_give_different_images() {
    let scene = scene_at("cornell-box.json", 16, 16);
    let scheme = transport::parse_scheme("path-tracing").unwrap();
    let r = |seed| {
        let s = RenderSettings {
            seed,
            ..Default::default()
        };
        render(&scene, scheme.as_ref(), s, Budget::Spp(2), None, 1, None)
            .unwrap()
            .image
            .pixels
    };
    assert_ne!(r(1), r(2));
}

//! Equal work means equal work: a scheme that can give no more weight to strategies using a
//! longer subpath ends the walk there (`WeightScheme::extends_eye`). For `light-tracing` and
//! `specularity` the images are bit-identical to those of the same scheme walking on (the
//! strategies cut off all had weight zero), with fewer rays: on the Cornell box (all Lambert)
//! fewer than 0.05 eye-extension rays per sample, from 1.7. Deterministic.

mod common;
use common::*;
use transport::WeightScheme;

fn render(
    scene: &scene::Scene,
    scheme: &dyn WeightScheme,
    sampler: transport::SamplerKind,
) -> (Vec<u32>, geometry::RayCounts, transport::Lost) {
    let settings = transport::RenderSettings {
        seed: 5,
        sampler,
        ..Default::default()
    };
    let mut r = transport::Render::new(scene, scheme, settings);
    for _ in 0..4 {
        r.pass();
    }
    let bits = r
        .image()
        .iter()
        .flat_map(|p| p.to_array().map(f32::to_bits))
        .collect();
    (bits, r.counts, r.lost)
}

#[test]
fn walks_end_where_no_weight_is_left_and_images_do_not_change() {
    for name in ["light-tracing", "specularity"] {
        for (file, size) in [
            ("cornell-box.json", 32),
            ("test-a.json", 24),
            ("test-b.json", 24),
        ] {
            let scene = scene_at(file, size, size);
            for sampler in [
                transport::SamplerKind::Sobol,
                transport::SamplerKind::Independent,
            ] {
                let short = render(
                    &scene,
                    transport::parse_scheme(name).unwrap().as_ref(),
                    sampler,
                );
                let long = render(
                    &scene,
                    &Generic {
                        inner: transport::parse_scheme(name).unwrap(),
                        walks_on: true,
                    },
                    sampler,
                );
                assert_eq!(
                    short.0, long.0,
                    "{name} on {file} ({sampler}): the image changed"
                );
                assert_eq!(short.2, transport::Lost::default());
                let samples = (4 * size * size) as f64;
                let (se, le) = (
                    short.1.eye_extension as f64 / samples,
                    long.1.eye_extension as f64 / samples,
                );
                eprintln!(
                    "{name} {file} {sampler}: eye-extension rays per sample {se:.3} (walking on: {le:.3})"
                );
                assert!(se < le, "{name} on {file}: no rays saved");
                assert_eq!(short.1.shadow, long.1.shadow, "{name}: shadow rays differ");
                if file == "cornell-box.json" {
                    assert!(
                        se < 0.05,
                        "{name} on the Cornell box: {se} eye-extension rays per sample"
                    );
                }
            }
        }
    }
}

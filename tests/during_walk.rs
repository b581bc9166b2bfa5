//! Strategies estimated while the eye walk goes on are weighted right. Without a light
//! subpath, `bdpt::estimate` evaluates each eye vertex's (0,t) and (1,t) as soon as the walk
//! finds it, from the densities recorded so far and, for the power family, from running sums
//! kept up to date as the walk goes on (`PowerSums::extend_eye`). Both must see what a weight
//! computed after the walk sees: `pt-mis` (O(1) sums) and `path-tracing` (O(1)
//! all-or-nothing) against their weights through the generic framework (`analyse_path` on the
//! densities the walk records), the same images to 10⁻⁵ per pixel. (Before the walk handed a
//! vertex over after recording its densities, the generic `pt-mis` failed this; the images of
//! both equal those of the estimator that weighed every strategy after the walk to the byte,
//! which `docs/results.md` records.) Deterministic.

mod common;
use common::*;
use transport::WeightScheme;

fn image(scene: &scene::Scene, scheme: &dyn WeightScheme) -> Vec<[f32; 3]> {
    let settings = transport::RenderSettings {
        seed: 3,
        ..Default::default()
    };
    let mut r = transport::Render::new(scene, scheme, settings);
    for _ in 0..4 {
        r.pass();
    }
    r.image().iter().map(|p| p.to_array()).collect()
}

#[test]
fn strategies_weighed_during_the_walk_equal_their_generic_weights() {
    for (file, size) in [
        ("cornell-box.json", 32),
        ("test-a.json", 24),
        ("test-b.json", 24),
        ("veach-mis.json", 24),
    ] {
        let scene = scene_at(file, size, size);
        for name in ["pt-mis", "pt-mis:beta=1", "path-tracing"] {
            let fast = image(&scene, transport::parse_scheme(name).unwrap().as_ref());
            let generic = Generic {
                inner: transport::parse_scheme(name).unwrap(),
                walks_on: false,
            };
            let generic = image(&scene, &generic);
            let peak = fast.iter().flatten().fold(0f32, |m, &v| m.max(v));
            assert!(peak > 0.0, "{name} on {file}: black image");
            let mut worst = 0f32;
            for (a, b) in fast.iter().flatten().zip(generic.iter().flatten()) {
                worst = worst.max((a - b).abs() / (a.abs().max(b.abs()) + 1e-3 * peak));
            }
            // The O(1) weights equal the generic ones to 1e-5 (`fast_weights.rs`).
            assert!(worst < 1e-5, "{name} on {file}: differs by {worst:e}");
        }
    }
}

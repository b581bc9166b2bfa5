//! Path tracing in lanes (`transport::wavefront`) computes exactly what the general
//! estimator computes: the same film to the bit, the same ray counts and the same lost
//! estimates, on every shipped scene it applies to, at several sizes (rows that do not fill the
//! lanes, and that end with lanes empty), depths, roulette settings and seeds; and it is used
//! only where that holds. Deterministic.

mod common;
use common::*;
use transport::{Render, RenderSettings, SamplerKind};

/// The film, ray counts and lost estimates of `passes` passes, in lanes or not.
fn film(
    scene: &scene::Scene,
    scheme: &str,
    settings: &RenderSettings,
    lanes: bool,
    passes: u32,
) -> (Vec<[u64; 3]>, geometry::RayCounts, transport::Lost) {
    film_bits(scene, scheme, settings, passes, |r| {
        assert!(
            r.wavefront.is_some(),
            "{}: lanes apply",
            scene.path.display()
        );
        if !lanes {
            r.wavefront = None;
        }
    })
}

#[test]
fn lanes_give_the_general_estimators_bits() {
    let mut compared = 0;
    for (file, w, h) in [
        ("cornell-box.json", 37, 19),
        ("cornell-box.json", 16, 4),
        ("cornell-box.json", 5, 3),
        ("door-ajar.json", 29, 17),
        ("furnace.json", 21, 9),
        ("flux-squares.json", 23, 11),
    ] {
        let scene = scene_at(file, w, h);
        for (max_depth, russian_roulette, roulette_depth) in [
            (-1, true, 1),
            (-1, true, 3),
            (6, false, 1),
            (2, true, 1),
            (1, true, 1),
            (0, false, 1),
        ] {
            for seed in [0, 11] {
                let settings = RenderSettings {
                    seed,
                    max_depth,
                    sampler: SamplerKind::Sobol,
                    russian_roulette,
                    roulette_depth,
                    strategy_images: None,
                    planned_spp: None,
                };
                let what = format!(
                    "{file} {w}x{h}, depth {max_depth}, rr {russian_roulette}/{roulette_depth}, seed {seed}"
                );
                // `extended-pt:w=0` is path tracing too (on the Cornell box only: the same code).
                let schemes: &[&str] = if file == "cornell-box.json" {
                    &["path-tracing", "extended-pt:w=0"]
                } else {
                    &["path-tracing"]
                };
                for scheme in schemes {
                    let lanes = film(&scene, scheme, &settings, true, 3);
                    let general = film(&scene, scheme, &settings, false, 3);
                    assert_eq!(lanes.1, general.1, "ray counts, {scheme}, {what}");
                    assert_eq!(lanes.2, general.2, "lost, {scheme}, {what}");
                    assert!(lanes.0 == general.0, "film, {scheme}, {what}");
                    compared += 1;
                }
            }
        }
    }
    assert_eq!(compared, (6 + 3) * 6 * 2);
}

/// Where the lanes would not compute what the general estimator does, it is used instead:
/// other schemes, delta and glossy materials, the other samplers, per-strategy images and
/// sensors.
#[test]
fn lanes_are_used_only_where_they_are_exact() {
    let uses = |file: &str, scheme: &str, settings: RenderSettings| {
        let scene = scene_at(file, 8, 8);
        let scheme = transport::parse_scheme(scheme).unwrap();
        Render::new(&scene, scheme.as_ref(), settings)
            .wavefront
            .is_some()
    };
    let sobol = RenderSettings::default;
    assert!(uses("cornell-box.json", "path-tracing", sobol()));
    assert!(uses("cornell-box.json", "extended-pt:w=0", sobol()));
    for scheme in [
        "pt-mis",
        "balance",
        "light-tracing",
        "specularity",
        "extended-pt:w=0.5",
        "hit-only",
    ] {
        assert!(!uses("cornell-box.json", scheme, sobol()), "{scheme}");
    }
    for file in [
        "test-a.json",
        "test-b.json",
        "veach-mis.json",
        "caustic.json",
    ] {
        assert!(!uses(file, "path-tracing", sobol()), "{file}");
    }
    for sampler in [SamplerKind::ZSobol, SamplerKind::Independent] {
        let settings = RenderSettings { sampler, ..sobol() };
        assert!(!uses("cornell-box.json", "path-tracing", settings));
    }
    let strategies = RenderSettings {
        strategy_images: Some(3),
        ..sobol()
    };
    assert!(!uses("cornell-box.json", "path-tracing", strategies));
    // A sensor as the eye end (flux measurement).
    let mut scene = scene_at("flux-squares.json", 8, 8);
    scene.set_eye(scene::Eye::Sensor(0)).unwrap();
    let scheme = transport::parse_scheme("path-tracing").unwrap();
    assert!(
        Render::new(&scene, scheme.as_ref(), sobol())
            .wavefront
            .is_none()
    );
}

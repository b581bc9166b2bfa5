//! The power weights' walks and joinings in lanes (`transport::walk_lanes`,
//! `transport::joinings`) compute exactly what the general estimator computes: the same film
//! to the bit (light-tracing splats included), the same ray counts and the same lost
//! estimates, for the balance and power heuristics with and without light tracing, on the
//! shipped scenes they apply to (Lambert and delta materials) and on a Cornell box with a
//! panel with shading normals, at sizes whose batches leave lanes empty and rows longer than
//! one run of walks in lanes (64 samples), several depths (0 among them), roulette settings,
//! samplers and seeds; and they are used only where that holds. Deterministic.

mod common;
use common::*;
use transport::{Render, RenderSettings, SamplerKind};

/// The film (pixels and splats), ray counts and lost estimates of `passes` passes, in lanes
/// or not.
fn film(
    scene: &scene::Scene,
    scheme: &str,
    settings: &RenderSettings,
    lanes: bool,
    passes: u32,
) -> (Vec<[u64; 3]>, geometry::RayCounts, transport::Lost) {
    film_bits(scene, scheme, settings, passes, |r| {
        assert!(
            r.joinings.is_some(),
            "{}: lanes apply",
            scene.path.display()
        );
        if !lanes {
            r.joinings = None;
        }
    })
}

/// The Cornell box with a Lambert panel on its floor whose vertex normals are tilted from its
/// geometric normal (shading normals: the adjoint correction, and no flat shortcut).
fn cornell_with_shading_normals(dir: &std::path::Path, w: u32, h: u32) -> scene::Scene {
    let scene = cornell_with_tilted_panel(dir, "newmtl panel\nKd 0.6 0.5 0.4\n", w, h);
    assert!(
        scene
            .accel
            .shapes()
            .iter()
            .any(|s| matches!(s, geometry::Shape::Triangle(t) if t.n.is_some())),
        "the panel has shading normals"
    );
    scene
}

#[test]
fn lanes_give_the_general_estimators_bits() {
    let tmp = tempfile::tempdir().unwrap();
    let mut compared = 0;
    let scenes = [
        ("cornell-box.json", 37, 19),
        ("cornell-box.json", 150, 2),
        ("cornell-box.json", 5, 3),
        ("caustic.json", 23, 13),
        ("door-ajar.json", 19, 11),
        ("furnace.json", 13, 7),
        ("shading normals", 17, 9),
    ];
    for (file, w, h) in scenes {
        let scene = if file == "shading normals" {
            cornell_with_shading_normals(tmp.path(), w, h)
        } else {
            scene_at(file, w, h)
        };
        for (max_depth, russian_roulette, roulette_depth) in [
            (-1, true, 1),
            (-1, true, 3),
            (5, false, 1),
            (2, true, 1),
            (1, true, 1),
            (0, false, 1),
        ] {
            for (seed, sampler) in [(0, SamplerKind::Sobol), (7, SamplerKind::Independent)] {
                let settings = RenderSettings {
                    seed,
                    max_depth,
                    sampler,
                    russian_roulette,
                    roulette_depth,
                    strategy_images: None,
                    planned_spp: None,
                };
                let what = format!(
                    "{file} {w}x{h}, depth {max_depth}, rr {russian_roulette}/{roulette_depth}, \
                     seed {seed}, {sampler:?}"
                );
                let schemes: &[&str] = if file == "cornell-box.json" && w > 5 {
                    &["balance", "power", "power:beta=3", "balance:t1=false"]
                } else {
                    &["balance", "power"]
                };
                for scheme in schemes {
                    let lanes = film(&scene, scheme, &settings, true, 2);
                    let general = film(&scene, scheme, &settings, false, 2);
                    assert_eq!(lanes.1, general.1, "ray counts, {scheme}, {what}");
                    assert_eq!(lanes.2, general.2, "lost, {scheme}, {what}");
                    assert!(lanes.0 == general.0, "film, {scheme}, {what}");
                    compared += 1;
                }
            }
        }
    }
    assert_eq!(compared, (2 * 4 + 2 * 5) * 6 * 2);
}

/// Where the lanes would not compute what the general estimator does, or would be slower, it
/// is used instead: schemes outside the power family, `pt-mis` (no light subpaths), glossy
/// materials, per-strategy images and sensors.
#[test]
fn lanes_are_used_only_where_they_apply() {
    let uses = |file: &str, scheme: &str, settings: RenderSettings| {
        let scene = scene_at(file, 8, 8);
        let scheme = transport::parse_scheme(scheme).unwrap();
        Render::new(&scene, scheme.as_ref(), settings)
            .joinings
            .is_some()
    };
    let sobol = RenderSettings::default;
    for scheme in ["balance", "power", "power:beta=3", "balance:t1=false"] {
        assert!(uses("cornell-box.json", scheme, sobol()), "{scheme}");
    }
    for scheme in [
        "path-tracing",
        "pt-mis",
        "maximum",
        "cutoff",
        "uniform",
        "light-tracing",
        "variance-aware",
        "optimal",
    ] {
        assert!(!uses("cornell-box.json", scheme, sobol()), "{scheme}");
    }
    assert!(uses("caustic.json", "balance", sobol()));
    for file in ["test-a.json", "test-b.json", "veach-mis.json"] {
        assert!(!uses(file, "balance", sobol()), "{file}");
    }
    let strategies = RenderSettings {
        strategy_images: Some(3),
        ..sobol()
    };
    assert!(!uses("cornell-box.json", "balance", strategies));
    let mut scene = scene_at("flux-squares.json", 8, 8);
    scene.set_eye(scene::Eye::Sensor(0)).unwrap();
    let scheme = transport::parse_scheme("balance").unwrap();
    assert!(
        Render::new(&scene, scheme.as_ref(), sobol())
            .joinings
            .is_none()
    );
}

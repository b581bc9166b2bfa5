//! Furnace tests: inside a closed Lambert sphere of albedo a = 0.8 that emits
//! Le = 1 everywhere, the radiance is Le / (1 − a) = 5 in every direction. Every built-in
//! scheme's image mean must be within 0.5 % of 5 (1.5 % with glass, 1 % with the mirror,
//! whose paths are noisier), and a t-test of the mean against 5 must
//! not reject at family-wise level 0.001, Šidák-corrected over every t-test the file makes
//! (`t_tests()`, counted from the registry and the case lists below): the false-positive rate
//! of this file is at most 0.1 %. Glass (no absorption) and a mirror of reflectance 1 inside
//! the furnace leave the radiance unchanged.

mod common;
use common::*;
use transport::schemes::unbiased;

const ALPHA: f64 = 1e-3;
/// Schemes rendered with a glass sphere, and with a mirror sphere, inside the furnace.
const GLASS_SCHEMES: [&str; 4] = ["path-tracing", "balance", "specularity", "light-tracing"];
const MIRROR_SCHEMES: [&str; 4] = ["path-tracing", "balance", "uniform", "light-tracing"];
/// Schemes rendered with the camera inside a glass sphere.
const CAMERA_IN_GLASS_SCHEMES: [&str; 3] = ["path-tracing", "light-tracing", "balance"];

/// The path-length cases: (scheme, max_depth, roulette, expected radiance, passes).
fn depth_cases() -> [(&'static str, i32, bool, f64, u32); 6] {
    [
        ("path-tracing", 1, true, 1.0, 50),
        ("path-tracing", 2, true, 1.8, 50),
        ("balance", 2, true, 1.8, 200),
        ("light-tracing", 3, true, 1.0 + 0.8 + 0.64, 4000),
        (
            "path-tracing",
            60,
            false,
            5.0 * (1.0 - 0.8f64.powi(60)),
            200,
        ),
        ("balance", 8, false, 5.0 * (1.0 - 0.8f64.powi(8)), 200),
    ]
}

/// Every t-test of the file that can fail by chance: three channels for each scheme of each
/// furnace, one per path-length case. (The wrong furnace is expected to fail.)
fn t_tests() -> usize {
    3 * (unbiased().count()
        + GLASS_SCHEMES.len()
        + MIRROR_SCHEMES.len()
        + CAMERA_IN_GLASS_SCHEMES.len())
        + depth_cases().len()
}

fn check(name: &str, scene: &scene::Scene, scheme_name: &str, passes: u32, tolerance: f64) {
    check_value(name, scene, scheme_name, passes, tolerance, 5.0)
}

fn check_value(
    name: &str,
    scene: &scene::Scene,
    scheme_name: &str,
    passes: u32,
    tolerance: f64,
    expected: f64,
) {
    let scheme = transport::parse_scheme(scheme_name).unwrap();
    let stats = render_passes(scene, scheme.as_ref(), passes, 5, 1);
    assert_eq!(
        stats.lost,
        transport::Lost::default(),
        "{name} {scheme_name}: estimates lost"
    );
    for c in 0..3 {
        let xs = column(&stats.channel, c);
        let (m, se) = mean_se(&xs);
        let p = t_p(&xs, expected);
        eprintln!("{name} {scheme_name} channel {c}: mean {m:.5} ± {se:.5}, p = {p:.3}");
        assert!(
            (m - expected).abs() < expected * tolerance,
            "{name} {scheme_name}: mean {m} is not within {} % of {expected}",
            tolerance * 100.0
        );
        assert!(
            p > sidak(ALPHA, t_tests()),
            "{name} {scheme_name}: mean {m} ± {se} rejects {expected} (p = {p})"
        );
    }
}

#[test]
fn every_scheme_reaches_the_furnace_radiance() {
    let scene = scene_at("furnace.json", 32, 32);
    for name in unbiased() {
        check("furnace", &scene, name, 400, 0.005);
    }
}

const FURNACE_WITH: &str = r#"{
  "camera": {"position": [0, 0, 0.9], "look_at": [0, 0, 0], "up": [0, 1, 0], "fov_deg": 70,
             "fov_axis": "vertical", "width": 24, "height": 24},
  "materials": {"grey": {"type": "lambert", "albedo": [0.8, 0.8, 0.8]},
                "inner": INNER},
  "shapes": [
    {"type": "sphere", "material": "grey", "center": [0, 0, 0], "radius": 1.0, "inward": true,
     "emission": [1, 1, 1]},
    {"type": "sphere", "material": "inner", "center": [0, 0, 0], "radius": 0.4}
  ]
}"#;

#[test]
fn glass_sphere_leaves_the_furnace_unchanged() {
    let scene = scene_from(&FURNACE_WITH.replace("INNER", r#"{"type": "glass", "ior": 1.5}"#));
    for s in GLASS_SCHEMES {
        check("glass furnace", &scene, s, 256, 0.015);
    }
}

#[test]
fn perfect_mirror_leaves_the_furnace_unchanged() {
    let scene = scene_from(
        &FURNACE_WITH.replace("INNER", r#"{"type": "mirror", "reflectance": [1, 1, 1]}"#),
    );
    for s in MIRROR_SCHEMES {
        check("mirror furnace", &scene, s, 128, 0.01);
    }
}

/// The camera at the centre of a glass sphere (ior 1.5) in the furnace: every camera ray meets
/// the glass at normal incidence, is transmitted with probability 1 − F or reflected back
/// through the centre, and radiance is η² times larger inside glass than outside (Veach's
/// thesis §5.2): the image is 5·η² = 11.25 exactly. Swapping the transport modes (importance
/// on the eye subpath, with no η² at refraction) would give 5.
#[test]
fn radiance_inside_glass_is_eta_squared_times_larger() {
    let eta = 1.5f64;
    let json = FURNACE_WITH
        .replace("INNER", &format!(r#"{{"type": "glass", "ior": {eta}}}"#))
        .replace(
            r#""position": [0, 0, 0.9], "look_at": [0, 0, 0]"#,
            r#""position": [0, 0, 0], "look_at": [0, 0, -1]"#,
        );
    assert!(json.contains(r#""position": [0, 0, 0]"#));
    let scene = scene_from(&json);
    for s in CAMERA_IN_GLASS_SCHEMES {
        check_value("camera in glass", &scene, s, 200, 0.015, 5.0 * eta * eta);
    }
}

/// The test of the test: a furnace of albedo 0.79 (radiance 4.76) must fail the check.
#[test]
#[should_panic(expected = "not within 0.5 % of 5")]
fn a_wrong_furnace_fails() {
    let json = std::fs::read_to_string(scene_path("furnace.json"))
        .unwrap()
        .replace("0.8", "0.79");
    let scene = scene_from(&json);
    check("wrong furnace", &scene, "path-tracing", 64, 0.005);
}

/// The path-length convention (segments from the camera, as Mitsuba counts them): with
/// `max_depth` D the furnace radiance is Σ_{k<D} a^k (1 for D = 1: the emission seen directly;
/// 1.8 for D = 2). And without Russian roulette, D = 60 reaches 5 (1 − 0.8^60), D = 8
/// 5 (1 − 0.8^8). Same
/// tolerance and t-test as above.
#[test]
fn path_length_and_roulette_options() {
    let scene = scene_at("furnace.json", 16, 16);
    for (scheme, depth, roulette, expected, passes) in depth_cases() {
        let settings = transport::RenderSettings {
            max_depth: depth,
            russian_roulette: roulette,
            roulette_depth: 1,
            ..independent(9)
        };
        let s = transport::parse_scheme(scheme).unwrap();
        let stats = render_passes_with(&scene, s.as_ref(), passes, 1, settings);
        let xs = column(&stats.channel, 0);
        let (m, se) = mean_se(&xs);
        eprintln!(
            "{scheme} depth {depth} roulette {roulette}: {m:.5} ± {se:.5} (expected {expected})"
        );
        assert!(
            (m - expected).abs() < 0.005 * expected,
            "{scheme} max_depth {depth}: mean {m}, expected {expected}"
        );
        // Some of these estimators are exact up to float rounding (no variance): no t-test there.
        if se > 1e-6 * expected {
            assert!(
                t_p(&xs, expected) > sidak(ALPHA, t_tests()),
                "{scheme} max_depth {depth}: mean {m} ± {se} rejects {expected}"
            );
        }
    }
}

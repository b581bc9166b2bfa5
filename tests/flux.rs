//! Flux onto sensors against closed-form values: the only tests besides the furnace that compare
//! grdf with an exact answer rather than with itself. Each case is a scene with one sensor whose
//! incident flux is known analytically (formula and source at each case); every built-in scheme
//! must agree with it, and a 1 % error in the emitter's radiance or in the sensor's area must be
//! caught.
//!
//! Statistics: a flux measurement gives the mean of 256 independent batches (independent
//! sampler) and its standard error; each (case, scheme) is one Student-t test (255 degrees of
//! freedom) of the exact value (the three channels are equal in these grey scenes, so one test,
//! not three). The tests are Šidák-corrected over every such test of the file, so that the
//! family-wise false-positive rate of this file is at most 0.1 %. The 1 % perturbations must be
//! rejected at the same per-test level (|t| > 4.3); their sample counts make the expected shift
//! ≥ 8.5 standard errors, so each is missed with probability below 10⁻⁴.

use runner::flux::{SensorFlux, measure};
use runner::render::Budget;
use runner::stats::{sidak, t_two_sided_p};
use std::f64::consts::PI;
use transport::schemes::unbiased;
use transport::{RenderSettings, SamplerKind};

const ALPHA: f64 = 1e-3;
const BATCHES: f64 = transport::eye::SENSOR_BATCHES as f64;

/// One analytic case: the scene (with its emitter radiance scaled by a factor), the exact flux
/// for factor 1, the passes (of 256 samples) per scheme, and the passes of balance for the
/// sensitivity test (set from measured standard errors so that a 1 % shift is ≥ 8.5 of them).
struct Case {
    name: &'static str,
    scene: fn(radiance: f64) -> String,
    exact: f64,
    passes: u32,
    sensitivity_passes: u32,
}

fn scene_json(shapes: &str, albedo: f64) -> String {
    format!(
        r#"{{ "camera": {{ "position": [0, -5, 0.5], "look_at": [0, 0, 0.5], "up": [0, 0, 1],
               "fov_deg": 40, "fov_axis": "smaller", "width": 8, "height": 8 }},
           "materials": {{ "m": {{ "type": "lambert", "albedo": [{albedo}, {albedo}, {albedo}] }} }},
           "shapes": [ {shapes} ] }}"#
    )
}

/// Howell's catalogue C-11: two parallel, directly opposed a × b rectangles at distance c.
fn view_factor_parallel(a: f64, b: f64, c: f64) -> f64 {
    let (x, y) = (a / c, b / c);
    let (x2, y2) = (x * x, y * y);
    2.0 / (PI * x * y)
        * (((1.0 + x2) * (1.0 + y2) / (1.0 + x2 + y2)).sqrt().ln()
            + x * (1.0 + y2).sqrt() * (x / (1.0 + y2).sqrt()).atan()
            + y * (1.0 + x2).sqrt() * (y / (1.0 + x2).sqrt()).atan()
            - x * x.atan()
            - y * y.atan())
}

/// Howell's catalogue C-14: from a w × l rectangle to a perpendicular h × l rectangle sharing
/// its edge of length l. (Checked against a 60×60 Gauss–Legendre quadrature of the
/// point-to-polygon contour formula: agreement to 1e-7.)
fn view_factor_perpendicular(w: f64, h: f64, l: f64) -> f64 {
    let (ww, hh) = (w / l, h / l);
    let (w2, h2) = (ww * ww, hh * hh);
    let s = (w2 + h2).sqrt();
    let a = (1.0 + w2) * (1.0 + h2) / (1.0 + w2 + h2);
    let b = (w2 * (1.0 + w2 + h2) / ((1.0 + w2) * (w2 + h2))).powf(w2);
    let c = (h2 * (1.0 + h2 + w2) / ((1.0 + h2) * (h2 + w2))).powf(h2);
    1.0 / (PI * ww)
        * (ww * (1.0 / ww).atan() + hh * (1.0 / hh).atan() - s * (1.0 / s).atan()
            + 0.25 * (a * b * c).ln())
}

/// Irradiance at a point with normal +z at `x` from a Lambertian sphere of radiance `l`, radius
/// `r`, centre `c` entirely above the point's horizon: E = π L (R/d)² cos β (Modest, Radiative
/// Heat Transfer, sphere-to-differential-area view factor (R/d)² cos β).
fn sphere_irradiance(x: [f64; 2], c: [f64; 3], r: f64, l: f64) -> f64 {
    let d = [c[0] - x[0], c[1] - x[1], c[2]];
    let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let cos_beta = d[2] / dist;
    assert!(dist * cos_beta >= r, "the sphere dips below the horizon");
    PI * l * (r / dist).powi(2) * cos_beta
}

/// ∫ E dA over the square [−s/2, s/2]² by 16×16-point Gauss–Legendre quadrature (E is smooth
/// there: the quadrature error is far below the statistical one).
fn patch_flux_from_sphere(s: f64, c: [f64; 3], r: f64) -> f64 {
    // Nodes and weights of 16-point Gauss–Legendre on [−1, 1] (positive half).
    const X: [f64; 8] = [
        0.0950125098376374,
        0.2816035507792589,
        0.4580167776572274,
        0.6178762444026438,
        0.755404408355003,
        0.8656312023878318,
        0.9445750230732326,
        0.9894009349916499,
    ];
    const W: [f64; 8] = [
        0.1894506104550685,
        0.1826034150449236,
        0.1691565193950025,
        0.1495959888165767,
        0.1246289712555339,
        0.0951585116824928,
        0.0622535239386479,
        0.0271524594117541,
    ];
    let nodes: Vec<(f64, f64)> = X
        .iter()
        .zip(W)
        .flat_map(|(&x, w)| [(x, w), (-x, w)])
        .collect();
    let mut sum = 0.0;
    for &(u, wu) in &nodes {
        for &(v, wv) in &nodes {
            sum += wu * wv * sphere_irradiance([0.5 * s * u, 0.5 * s * v], c, r, 1.0);
        }
    }
    sum * 0.25 * s * s
}

fn cases() -> Vec<Case> {
    vec![
        // (1) Two parallel, directly opposed rectangles 1 × 2 at distance 1.5: the emitter
        // (radiance L) above, the sensor below. Φ = π L A₁ F₁₂ (reciprocity A₁F₁₂ = A₂F₂₁).
        Case {
            name: "parallel rectangles",
            scene: |l| {
                let (u, v) = (1.0, 2.0);
                scene_json(
                    &format!(
                        r#"{{ "type": "quad", "material": "m", "origin": [-0.5, -1, 1.5],
                             "edge_u": [0, 2, 0], "edge_v": [1, 0, 0], "emission": [{l}, {l}, {l}] }},
                           {{ "type": "quad", "name": "s", "material": "m", "sensor": true,
                             "origin": [{o1}, {o2}, 0], "edge_u": [{u}, 0, 0], "edge_v": [0, {v}, 0] }}"#,
                        o1 = -0.5 * u,
                        o2 = -0.5 * v
                    ),
                    0.0,
                )
            },
            exact: PI * 2.0 * view_factor_parallel(1.0, 2.0, 1.5),
            passes: 400,
            sensitivity_passes: 2000,
        },
        // (2) Perpendicular rectangles sharing an edge of length l = 1.2: the emitter w = 0.8
        // wide in the plane z = 0 facing +z, the sensor h = 0.5 high in the plane x = 0 facing
        // +x. Φ = π L A_emitter F(emitter → sensor) by C-14 (w the emitter's width).
        Case {
            name: "perpendicular rectangles",
            scene: |l| {
                let h = 0.5;
                scene_json(
                    &format!(
                        r#"{{ "type": "quad", "material": "m", "origin": [0, 0, 0],
                             "edge_u": [0.8, 0, 0], "edge_v": [0, 1.2, 0], "emission": [{l}, {l}, {l}] }},
                           {{ "type": "quad", "name": "s", "material": "m", "sensor": true,
                             "origin": [0, 0, 0], "edge_u": [0, 1.2, 0], "edge_v": [0, 0, {h}] }}"#
                    ),
                    0.0,
                )
            },
            exact: PI * 0.8 * 1.2 * view_factor_perpendicular(0.8, 0.5, 1.2),
            passes: 400,
            sensitivity_passes: 4000,
        },
        // (3) A 0.3 × 0.3 patch facing a Lambertian sphere emitter (R = 0.5, centre 1.5 above
        // the patch's centre): irradiance π L (R/d)² cos β, integrated over the patch.
        Case {
            name: "patch under a sphere",
            scene: |l| {
                let s = 0.3;
                scene_json(
                    &format!(
                        r#"{{ "type": "sphere", "material": "m", "center": [0, 0, 1.5], "radius": 0.5,
                             "emission": [{l}, {l}, {l}] }},
                           {{ "type": "quad", "name": "s", "material": "m", "sensor": true,
                             "origin": [{o}, {o}, 0], "edge_u": [{s}, 0, 0], "edge_v": [0, {s}, 0] }}"#,
                        o = -0.5 * s
                    ),
                    0.0,
                )
            },
            exact: patch_flux_from_sphere(0.3, [0.0, 0.0, 1.5], 0.5),
            passes: 400,
            sensitivity_passes: 8000,
        },
        // (4) Inside the furnace: a sphere sensor (r = 0.2) of the enclosure's own material
        // (albedo a = 0.5) and emission (Le = 1) at the centre of a closed sphere of radius 1.
        // Every surface emits Le and reflects a times the uniform field, so the field stays
        // uniform at L = Le / (1 − a) and Φ = π A L (a closed sensor keeps the field uniform;
        // a flat patch would shadow the enclosure with its unlit back).
        Case {
            name: "furnace",
            scene: |l| {
                let r = 0.2;
                scene_json(
                    &format!(
                        r#"{{ "type": "sphere", "material": "m", "center": [0, 0, 0.5], "radius": 1,
                             "inward": true, "emission": [{l}, {l}, {l}] }},
                           {{ "type": "sphere", "name": "s", "material": "m", "sensor": true,
                             "center": [0, 0, 0.5], "radius": {r}, "emission": [{l}, {l}, {l}] }}"#
                    ),
                    0.5,
                )
            },
            exact: PI * (4.0 * PI * 0.2 * 0.2) * 1.0 / (1.0 - 0.5),
            passes: 400,
            sensitivity_passes: 600,
        },
        // (5) A sensor cone: a 0.2 × 0.2 patch with a 30° cone under a 40 × 40 emitter at
        // distance 1, which fills every direction of the cone from every point of the patch
        // (tan 30° + 0.15 ≪ 20): Φ = L A π sin² 30°.
        Case {
            name: "sensor cone",
            scene: |l| {
                let s = 0.2;
                scene_json(
                    &format!(
                        r#"{{ "type": "quad", "material": "m", "origin": [-20, -20, 1],
                             "edge_u": [0, 40, 0], "edge_v": [40, 0, 0], "emission": [{l}, {l}, {l}] }},
                           {{ "type": "quad", "name": "s", "material": "m", "sensor": true,
                             "sensor_cone_deg": 30,
                             "origin": [{o}, {o}, 0], "edge_u": [{s}, 0, 0], "edge_v": [0, {s}, 0] }}"#,
                        o = -0.5 * s
                    ),
                    0.0,
                )
            },
            exact: 1.0 * 0.04 * PI * 0.25,
            passes: 400,
            sensitivity_passes: 100,
        },
    ]
}

fn scene_of(json: &str) -> scene::Scene {
    scene::Scene::from_json(json, std::path::Path::new("flux-test.json")).unwrap()
}

fn measure_one(json: &str, scheme: &str, passes: u32, seed: u64, threads: usize) -> SensorFlux {
    let mut scene = scene_of(json);
    let scheme = transport::parse_scheme(scheme).unwrap();
    let settings = RenderSettings {
        seed,
        sampler: SamplerKind::Independent,
        ..RenderSettings::default()
    };
    let m = measure(
        &mut scene,
        scheme.as_ref(),
        &settings,
        Budget::Spp(passes),
        threads,
        false,
    )
    .unwrap();
    assert_eq!(m.lost.total(), 0, "estimates lost: {:?}", m.lost);
    assert!(!m.interrupted);
    m.sensors.into_iter().next().unwrap()
}

/// Two-sided p-value of `expected` against the measurement `flux` ± `se` (red channel; all
/// are equal). The standard error gets a floor of 10⁻⁵ of the value for single-precision
/// rounding, which matters only where an estimator has no variance at all (every sample of
/// hit-only or path tracing in the cone case is exact).
fn p_value(flux: f64, se: f64, expected: f64) -> f64 {
    let se = se.hypot(1e-5 * expected);
    t_two_sided_p((flux - expected) / se, BATCHES - 1.0)
}

fn grey(f: &SensorFlux) -> (f64, f64) {
    assert_eq!(f.flux[0], f.flux[1]);
    assert_eq!(f.flux[1], f.flux[2]);
    (f.flux[0], f.std_error[0])
}

/// The t tests that may fail by chance: one per case and scheme.
fn tests_in_file() -> usize {
    cases().len() * unbiased().count()
}

#[test]
fn every_scheme_measures_the_exact_flux() {
    let level = sidak(ALPHA, tests_in_file());
    let mut failures = Vec::new();
    for case in cases() {
        let json = (case.scene)(1.0);
        for (i, name) in unbiased().enumerate() {
            let (flux, se) = grey(&measure_one(&json, name, case.passes, 7 + i as u64, 0));
            let p = p_value(flux, se, case.exact);
            eprintln!(
                "{:24} {name:14} flux {flux:.6} exact {:.6} ({:+.4}, se {:.4}) p = {p:.3}",
                case.name,
                case.exact,
                flux / case.exact - 1.0,
                se / case.exact
            );
            if p < level {
                failures.push(format!("{} / {name}: p = {p:.2e}", case.name));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "disagree with the exact flux: {failures:?}"
    );
}

/// The emitter's radiance 1 % too high in the scene file, end to end; and the sensor's area
/// 1 % too large or too small where grdf uses it (the area multiplies every estimate of the
/// sensor, `transport::eye::start`), i.e. the measurement scaled by 1.01 or 0.99. (A 1 %
/// larger sensor in the scene file would not change the flux by exactly 1 %: its added rim
/// is lit differently.) Every one must be rejected at the level of the agreement tests.
#[test]
fn a_one_percent_error_in_radiance_or_area_is_caught() {
    let level = sidak(ALPHA, tests_in_file());
    for case in cases() {
        let passes = case.sensitivity_passes;
        let (bright, se_bright) = grey(&measure_one(&(case.scene)(1.01), "balance", passes, 3, 0));
        let (flux, se) = grey(&measure_one(&(case.scene)(1.0), "balance", passes, 3, 0));
        for (what, f, se) in [
            ("radiance +1 %", bright, se_bright),
            ("area +1 %", 1.01 * flux, 1.01 * se),
            ("area −1 %", 0.99 * flux, 0.99 * se),
        ] {
            let p = p_value(f, se, case.exact);
            eprintln!(
                "{:24} {what:14} flux {f:.6} exact {:.6}: {:.1} se, p = {p:.1e}",
                case.name,
                case.exact,
                (f - case.exact) / se
            );
            assert!(
                p < level,
                "{}: {what} was not caught (p = {p:.2e})",
                case.name
            );
        }
    }
}

#[test]
fn flux_is_the_same_for_any_thread_count() {
    let case = &cases()[2];
    let json = (case.scene)(1.0);
    let a = measure_one(&json, "balance", 4, 1, 1);
    let b = measure_one(&json, "balance", 4, 1, 2);
    assert_eq!(a.flux, b.flux);
    assert_eq!(a.ci95_low, b.ci95_low);
    assert_eq!(a.rays, b.rays);
}

//! Weight audit: for random paths, every scheme's weights over the strategies that
//! can sample the path sum to one and are zero on the others (the audit itself is
//! `transport::audit`). Also checks that the densities recorded by the random walk agree with
//! densities recomputed from the path's vertices by independent code. Deterministic (fixed
//! seeds); no statistical false positives.

use scene::Scene;
use transport::audit::{audit, densities, random_paths, split};
use transport::schemes::REGISTRY;
use transport::weights::{WeightScratch, weight};
use transport::{StrategySet, parse_scheme};

fn load(name: &str) -> Scene {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(name);
    scene::load(&p).unwrap()
}

fn audit_all(scene_name: &str, count: usize) {
    let scene = load(scene_name);
    for (name, _, _) in REGISTRY {
        let scheme = parse_scheme(name).unwrap();
        match audit(&scene, scheme.as_ref(), count, 7) {
            Ok(r) => eprintln!(
                "{scene_name} {name}: {} paths, worst |Σw − 1| = {:e}",
                r.paths, r.worst
            ),
            Err(e) => panic!("{scene_name}: {e}"),
        }
    }
}

/// Sensors as the eye end (flux measurement): z0 on a surface with a density of its own, a
/// cone-limited direction density, light tracing landing in the sample's own pixel; on
/// flux-squares and on the Cornell box with sensors (long paths).
#[test]
fn weights_sum_to_one_with_sensors_as_the_eye() {
    for mut scene in [load("flux-squares.json"), cornell_with_sensors()] {
        for k in 0..2 {
            scene.set_eye(scene::Eye::Sensor(k)).unwrap();
            for (name, _, _) in REGISTRY {
                let scheme = parse_scheme(name).unwrap();
                for (what, r) in [
                    ("recomputed", audit(&scene, scheme.as_ref(), 5_000, 7)),
                    (
                        "recorded",
                        transport::audit::audit_recorded(&scene, scheme.as_ref(), 5_000, 9),
                    ),
                ] {
                    match r {
                        Ok(r) => eprintln!(
                            "{} sensor {k} {name} ({what}): {} paths, worst |Σw − 1| = {:e}",
                            scene.path.display(),
                            r.paths,
                            r.worst
                        ),
                        Err(e) => panic!("{} sensor {k} ({what}): {e}", scene.path.display()),
                    }
                }
            }
        }
    }
}

#[test]
fn weights_sum_to_one_cornell_box() {
    audit_all("cornell-box.json", 10_000);
}

/// test-b has a glossy floor, a glass sphere and a mirror sphere: delta vertices make some
/// strategies unable to sample a path.
#[test]
fn weights_sum_to_one_test_b() {
    audit_all("test-b.json", 10_000);
}

#[test]
fn weights_sum_to_one_test_a() {
    audit_all("test-a.json", 10_000);
}

#[test]
fn weights_sum_to_one_furnace() {
    audit_all("furnace.json", 10_000);
}

/// The scene suite: glossy plates of exponents up to 10⁴ and spherical lights (veach-mis), a
/// door ajar (long paths through a gap), a glass sphere over a caustic (delta chains).
#[test]
fn weights_sum_to_one_veach_mis() {
    audit_all("veach-mis.json", 10_000);
}

#[test]
fn weights_sum_to_one_door_ajar() {
    audit_all("door-ajar.json", 10_000);
}

#[test]
fn weights_sum_to_one_caustic() {
    audit_all("caustic.json", 10_000);
}

/// The walk's recorded densities equal the independently recomputed ones, except the four
/// that a joining changes (recomputed by the weight code itself).
/// On the Cornell box through the camera, and from its floor and its large box as sensors (the
/// latter with a 40° cone).
#[test]
fn recorded_densities_match_recomputed() {
    check_recorded_densities(&load("cornell-box.json"));
    let mut scene = cornell_with_sensors();
    for k in 0..scene.sensors.len() as u32 {
        scene.set_eye(scene::Eye::Sensor(k)).unwrap();
        check_recorded_densities(&scene);
    }
}

/// The Cornell box with its floor a sensor and its large box a sensor with a 40° cone.
fn cornell_with_sensors() -> Scene {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/cornell-box.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    for shape in v["shapes"].as_array_mut().unwrap() {
        match shape["name"].as_str() {
            Some("floor") => shape["sensor"] = true.into(),
            Some("large-box") => {
                shape["sensor"] = true.into();
                shape["sensor_cone_deg"] = 40.0.into();
            }
            _ => {}
        }
    }
    let scene = Scene::from_json(&v.to_string(), &p).unwrap();
    assert_eq!(scene.sensors.len(), 2);
    scene
}

fn check_recorded_densities(scene: &Scene) {
    let paths = random_paths(scene, 5_000, 11);
    let mut checked = 0;
    for (x, s) in &paths {
        let n = x.len();
        let (pl, pe) = densities(scene, x);
        let t = n - s;
        for j in 0..n {
            let v = &x[j];
            // Vertices closer than 1e-2 to a neighbour are skipped: the walk measures
            // directions from offset ray origins, which differ from the vertex positions by
            // ~1e-5, and area densities there are too sensitive to compare.
            let close = |a: usize, b: usize| b < n && (x[a].p - x[b].p).length() < 1e-2;
            if close(j, j + 1)
                || (j > 0 && close(j - 1, j))
                || close(j + 1, j + 2)
                || (j > 1 && close(j - 2, j - 1))
            {
                continue;
            }
            let changed = [s.wrapping_sub(2), s.wrapping_sub(1), *s, s + 1].contains(&j);
            if changed {
                continue;
            }
            let (fwd, rev) = if j < *s {
                (pl[j], pe[j])
            } else {
                (pe[j], pl[j])
            };
            // The eye end has no reverse density (nothing samples the pinhole; light paths
            // are not joined to sensors by hitting them, t = 0).
            let rec_rev_known = j != n - 1;
            assert!(
                (v.pdf_fwd - fwd).abs() <= 1e-2 * fwd.abs().max(1e-6),
                "pdf_fwd of x{j} (s={s}, t={t}): walk {} vs {fwd}",
                v.pdf_fwd
            );
            if rec_rev_known {
                assert!(
                    (v.pdf_rev - rev).abs() <= 1e-2 * rev.abs().max(1e-6),
                    "pdf_rev of x{j} (s={s}, t={t}): walk {} vs {rev}",
                    v.pdf_rev
                );
            }
            checked += 1;
        }
    }
    assert!(checked > 5_000, "only {checked} densities compared");
}

/// The renderer's own densities (recorded by the walks, updated at the joining by the weight
/// code) give weights that sum to one on every split, for every scheme, on test-a and test-b
/// (glossy Phong floor, glass and mirror: delta vertices on the paths).
#[test]
fn recorded_densities_give_weights_that_sum_to_one() {
    for scene_name in ["test-a.json", "test-b.json"] {
        let scene = load(scene_name);
        let paths = transport::audit::recorded_paths(&scene, 2_000, 5);
        let delta = paths
            .iter()
            .filter(|(x, ..)| x.iter().skip(1).any(|v| v.delta))
            .count();
        let phong = paths
            .iter()
            .filter(|(x, ..)| {
                x.iter().any(|v| {
                    v.kind == transport::vertex::VertexKind::Surface
                        && matches!(scene.bsdf(v.prim), radiometry::Bsdf::Phong(_))
                })
            })
            .count();
        assert!(
            delta > 100 && phong > 100,
            "{scene_name}: {delta} paths with delta vertices, {phong} with Phong"
        );
        for (name, _, _) in REGISTRY {
            let scheme = parse_scheme(name).unwrap();
            match transport::audit::audit_recorded(&scene, scheme.as_ref(), 10_000, 9) {
                Ok(r) => eprintln!(
                    "{scene_name} {name} (recorded): {} paths, worst |Σw − 1| = {:e}",
                    r.paths, r.worst
                ),
                Err(e) => panic!("{scene_name}: {e}"),
            }
        }
    }
}

/// A scheme that prefers itself: balance, but the raw weight of the strategy being weighted is
/// doubled when it is s = 1 (next-event estimation). Each split still normalises, yet the
/// weights of a path no longer sum to one over its splits: both audits must say so.
struct PrefersNextEvent(Box<dyn transport::WeightScheme>);
impl transport::WeightScheme for PrefersNextEvent {
    fn name(&self) -> String {
        "broken-prefers-next-event".into()
    }
    fn strategies(&self) -> StrategySet {
        self.0.strategies()
    }
    fn needs_pdfs(&self) -> bool {
        true
    }
    fn raw_weights(&self, path: &transport::PathView, raw: &mut [f64]) {
        self.0.raw_weights(path, raw);
        if path.s == 1 {
            raw[1] *= 2.0;
        }
    }
}

/// The test of the test: the audits reject a scheme whose weights scale one strategy by 2.
#[test]
fn audit_catches_a_broken_normalisation() {
    let broken = PrefersNextEvent(parse_scheme("balance").unwrap());
    for scene_name in ["cornell-box.json", "test-a.json"] {
        let scene = load(scene_name);
        let e = audit(&scene, &broken, 2_000, 3).expect_err("audit passed a broken scheme");
        assert!(e.contains("weights sum to"), "{e}");
        let e = transport::audit::audit_recorded(&scene, &broken, 2_000, 3)
            .expect_err("audit of recorded densities passed a broken scheme");
        assert!(e.contains("weights sum to"), "{e}");
    }
    // And the weights of balance over the splits of a path do sum to one, checked by hand
    // for a few paths (the audit's arithmetic).
    let scene = load("cornell-box.json");
    let balance = parse_scheme("balance").unwrap();
    let mut sc = WeightScratch::default();
    for (x, _) in random_paths(&scene, 50, 4) {
        let (pl, pe) = densities(&scene, &x);
        let sum: f64 = (0..x.len())
            .map(|i| {
                let (light, eye) = split(&x, &pl, &pe, i);
                weight(&scene, balance.as_ref(), &light, &eye, &mut sc)
            })
            .sum();
        assert!((sum - 1.0).abs() < 1e-5, "{sum}");
    }
}

/// The normalisation's edge cases: a zero, infinite or NaN sum of valid raw weights gives
/// weight 0 (never NaN), invalid strategies never count, and the weight code counts the
/// first as weightless and the others as overflowing (found missing by mutation testing).
#[test]
fn normalisation_edge_cases_and_loss_counts() {
    use transport::weights::normalise;
    let valid = [true, false, true, true];
    assert_eq!(normalise(&valid, &[1.0, 5.0, 1.0, 2.0], 0), 0.25);
    assert_eq!(normalise(&valid, &[1.0, 5.0, 1.0, 2.0], 3), 0.5);
    assert_eq!(
        normalise(&valid, &[1.0, 5.0, 1.0, 2.0], 1),
        0.0,
        "invalid strategy"
    );
    assert_eq!(
        normalise(&valid, &[0.0, 5.0, 0.0, 0.0], 0),
        0.0,
        "all valid raw zero"
    );
    assert_eq!(
        normalise(&valid, &[f64::INFINITY, 0.0, 1.0, 1.0], 2),
        0.0,
        "infinite sum"
    );
    assert_eq!(
        normalise(&valid, &[f64::NAN, 0.0, 1.0, 1.0], 2),
        0.0,
        "NaN sum"
    );

    /// Raw weights all equal to `value`.
    struct Constant(f64);
    impl transport::WeightScheme for Constant {
        fn name(&self) -> String {
            "constant".into()
        }
        fn strategies(&self) -> StrategySet {
            StrategySet::ALL
        }
        fn raw_weights(&self, path: &transport::PathView, raw: &mut [f64]) {
            // One raw weight per strategy i in 0..=n, as the trait promises.
            assert_eq!(raw.len(), path.n + 1);
            raw.fill(self.0);
        }
    }
    let scene = load("cornell-box.json");
    let (x, s) = random_paths(&scene, 1, 5).remove(0);
    let (pl, pe) = densities(&scene, &x);
    let (light, eye) = split(&x, &pl, &pe, s);
    let mut sc = WeightScratch::default();
    for (value, weightless, overflow) in [
        (0.0, 1, 0),
        (f64::INFINITY, 0, 1),
        (f64::NAN, 0, 1),
        (1.0, 0, 0),
    ] {
        sc.weightless = 0;
        sc.overflow = 0;
        let w = weight(&scene, &Constant(value), &light, &eye, &mut sc);
        assert!(w.is_finite() && w >= 0.0, "raw {value}: weight {w}");
        assert_eq!(
            (sc.weightless, sc.overflow),
            (weightless, overflow),
            "raw {value}"
        );
    }
}

/// Learning schemes: variance-aware weights with random learned factors (per pixel, length and
/// strategy, from 1 to 10) sum to one on every path of the Cornell box, test-b and veach-mis,
/// as the renderer applies them (the factors of the path's pixel); a learned context that
/// differs between the splits of one path breaks that, and the audit says so.
#[test]
fn learned_weights_sum_to_one() {
    use transport::learn::{Learned, strategy_count};
    let random_factors = |scene: &Scene, max_len: usize, seed: u64| {
        let (w, h) = transport::eye::film_size(scene);
        let mut l = Learned::ones(w, h, max_len);
        let mut x = seed;
        for f in &mut l.factors {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            // (A wider spread multiplies the single-precision rounding of the densities, which
            // the balance heuristic alone brings to 7·10⁻⁶ of the audit's 10⁻⁵ on veach-mis.)
            *f = 1.0 + 9.0 * ((x >> 40) as f32 / (1u64 << 24) as f32);
        }
        assert_eq!(l.factors.len(), (w * h) as usize * strategy_count(max_len));
        l
    };
    let scheme = parse_scheme("variance-aware").unwrap();
    for name in ["cornell-box.json", "test-b.json", "veach-mis.json"] {
        let scene = load(name);
        let learned = random_factors(&scene, 6, 3);
        let r = transport::audit::audit_learned(&scene, scheme.as_ref(), &learned, 10_000, 7)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        eprintln!(
            "{name} variance-aware (random factors): {} paths, worst {:e}",
            r.paths, r.worst
        );
    }
    // The test of the test: factors that depend on the strategy being weighted (not only on
    // the path) make the weights of a path sum to something else.
    struct SelfPreferring(Box<dyn transport::WeightScheme>);
    impl transport::WeightScheme for SelfPreferring {
        fn name(&self) -> String {
            "broken-self-preferring".into()
        }
        fn strategies(&self) -> StrategySet {
            self.0.strategies()
        }
        fn needs_pdfs(&self) -> bool {
            true
        }
        fn raw_weights(&self, path: &transport::PathView, raw: &mut [f64]) {
            self.0.raw_weights(path, raw);
        }
        fn raw_weights_learned(
            &self,
            path: &transport::PathView,
            factors: Option<&[f32]>,
            raw: &mut [f64],
        ) {
            self.0.raw_weights_learned(path, factors, raw);
            raw[path.s] *= 3.0;
        }
    }
    let scene = load("cornell-box.json");
    let learned = random_factors(&scene, 6, 3);
    let broken = SelfPreferring(parse_scheme("variance-aware").unwrap());
    assert!(
        transport::audit::audit_learned(&scene, &broken, &learned, 2_000, 7).is_err(),
        "a self-preferring learned scheme passed the audit"
    );
}

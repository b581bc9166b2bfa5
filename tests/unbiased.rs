//! Unbiasedness and equivalence. Every built-in scheme — light tracing, path
//! tracing and balance BDPT among them — renders the Cornell box (at 24×24) and is compared
//! with one common high-sample image (balance, independent seed): per channel, the mean over
//! the image, and per block of a 4×4 grid, by Welch t-tests on the means of independent passes.
//! Light tracing, path tracing and the specularity scheme are also compared with balance on
//! test-a (glossy floor, glass and mirror spheres) at 16×16, light tracing and path tracing on
//! a Cornell box whose floor has tilted shading normals (the adjoint correction), and the scene
//! suite's veach-mis, door-ajar and caustic at 16×12 and 16×16 against balance.
//! Family-wise level 0.001 with a Šidák correction over all tests of the file, so this file
//! fails by chance with probability at most 0.1 %. A deliberately broken scheme (it drops the
//! paths whose only valid strategy is the emitter hit, so its weights sum to 0 there) must fail.

mod common;
use common::*;
use transport::schemes::unbiased;
use transport::{PathView, StrategySet, WeightScheme};

const ALPHA: f64 = 1e-3;
const BLOCKS: u32 = 4;
const TESTS_PER_SCHEME: usize = 3 * (1 + (BLOCKS * BLOCKS) as usize);
/// Schemes compared with balance on test-a (with their pass counts), and under shading normals.
const TEST_A_SCHEMES: [(&str, u32); 3] = [
    ("light-tracing", 800),
    ("path-tracing", 1500),
    ("specularity", 800),
];
const SHADING_SCHEMES: [(&str, u32); 2] = [("light-tracing", 1000), ("path-tracing", 1500)];
/// Schemes compared with balance on the Cornell box with three more emitters of unequal power
/// (one of them two triangles of unequal area), and on a 48×24 image.
const LIGHTS_SCHEMES: [(&str, u32); 3] = [
    ("hit-only", 1500),
    ("path-tracing", 600),
    ("light-tracing", 400),
];
const WIDE_SCHEMES: [(&str, u32); 1] = [("light-tracing", 300)];
/// Schemes rendered with Russian roulette only from the fourth segment on
/// (`RenderSettings::roulette_depth`), compared with balance's default roulette.
const ROULETTE_DEPTH_SCHEMES: [(&str, u32); 2] = [("path-tracing", 600), ("balance", 300)];
/// The scene suite at small sizes: (scene, width, height, balance reference passes, schemes
/// with their pass counts and whether their 4×4 blocks are tested), each strategy kind on the
/// scene built for it: next-event and BSDF-sampled hits on the glossy plates, light tracing
/// through the door and onto the caustic. Path tracing on veach-mis is tested on its channel
/// means only: next-event estimation on the n = 10⁴ plate reflecting the r = 1/30 light is
/// heavy-tailed (rare samples in the lobe carry weights ~10⁴ times the mean), so a block's mean
/// over 1500 passes is usually low with an underestimated standard error (block 6: p ≈ 3·10⁻⁹
/// with seed 3), which makes its block t-tests invalid, as for `specularity` on the Cornell box.
/// Light tracing on caustic likewise: where the camera sees the glass sphere's silhouette, (s,1)
/// cannot sample the path and the scheme falls back on emitter hits through the glass, which
/// find the small light rarely (block 5: 0.128 against balance's 0.206 in one pixel after 2·10⁴
/// passes); its channel means are tested, and `power` is tested by blocks there instead.
/// A scheme of the suite test: name, passes, whether its blocks are tested.
type SuiteScheme = (&'static str, u32, bool);
const SUITE: [(&str, u32, u32, u32, &[SuiteScheme]); 3] = [
    (
        "veach-mis.json",
        16,
        12,
        1500,
        &[
            ("path-tracing", 1500, false),
            ("hit-only", 1500, false),
            ("pt-mis", 1500, true),
            ("power", 800, true),
        ],
    ),
    (
        "door-ajar.json",
        16,
        16,
        1200,
        &[("path-tracing", 1500, true), ("light-tracing", 1000, true)],
    ),
    (
        "caustic.json",
        16,
        16,
        1500,
        &[("light-tracing", 1500, false), ("power", 1000, true)],
    ),
];
const SUITE_TESTS: usize = SUITE[0].4.len() + SUITE[1].4.len() + SUITE[2].4.len();
/// Tests of the file: every registered scheme and the broken one on the Cornell box (counting
/// the broken one is conservative), the test-a schemes and the shading-normal schemes.
fn level() -> f64 {
    sidak(
        ALPHA,
        TESTS_PER_SCHEME
            * (unbiased().count()
                + 1
                + TEST_A_SCHEMES.len()
                + SHADING_SCHEMES.len()
                + LIGHTS_SCHEMES.len()
                + WIDE_SCHEMES.len()
                + ROULETTE_DEPTH_SCHEMES.len()
                + SUITE_TESTS),
    )
}

/// Number of rejected tests comparing `scheme` to `reference`.
fn rejections(name: &str, stats: &PassStats, reference: &PassStats, level: f64) -> usize {
    rejections_of(name, stats, reference, level, true)
}

/// Schemes whose estimator has infinite variance on the Cornell box: `specularity` puts all
/// weight on the t = 2 connection, whose 1/d² is unbounded where a light vertex and the first
/// eye vertex meet in a corner of the box. The mean of a block is then usually a few per cent
/// low with an underestimated standard error and occasionally far high (seed 1: block 15 at
/// −9 % with p = 5·10⁻⁷; seed 5: +58 %), so a t-test of blocks is invalid for it. Its image
/// means are still tested here, and its blocks on test-a and in the furnaces.
const INFINITE_VARIANCE_ON_CORNELL: &[&str] = &["specularity"];

/// Number of rejected tests; with `blocks` false only the image means are tested.
fn rejections_of(
    name: &str,
    stats: &PassStats,
    reference: &PassStats,
    level: f64,
    blocks: bool,
) -> usize {
    if name != "broken" {
        assert_eq!(
            stats.lost,
            transport::Lost::default(),
            "{name}: estimates lost"
        );
        assert_eq!(
            reference.lost,
            transport::Lost::default(),
            "reference: estimates lost"
        );
    }
    welch_rejections(name, stats, reference, level, blocks).0
}

/// The schemes of `schemes` (name, passes, whether blocks are tested) whose renders of `scene`
/// with `seed` disagree with `reference`, labelled `{prefix}{name}`.
fn disagreeing<'a>(
    scene: &scene::Scene,
    reference: &PassStats,
    schemes: impl IntoIterator<Item = (&'a str, u32, bool)>,
    seed: u64,
    prefix: &str,
) -> Vec<String> {
    let mut failed = Vec::new();
    for (name, passes, blocks) in schemes {
        let scheme = transport::parse_scheme(name).unwrap();
        let stats = render_passes(scene, scheme.as_ref(), passes, seed, BLOCKS);
        let label = format!("{prefix}{name}");
        if rejections_of(&label, &stats, reference, level(), blocks) > 0 {
            failed.push(label);
        }
    }
    failed
}

/// A broken scheme: path tracing without its fallback to emitter hits.
struct NextEventOnly;
impl WeightScheme for NextEventOnly {
    fn name(&self) -> String {
        "broken-next-event-only".into()
    }
    fn strategies(&self) -> StrategySet {
        StrategySet::PATH_TRACING
    }
    fn raw_weights(&self, _: &PathView, raw: &mut [f64]) {
        raw[1] = 1.0;
    }
}

#[test]
fn every_scheme_matches_the_reference_on_the_cornell_box() {
    let scene = scene_at("cornell-box.json", 24, 24);
    let balance = transport::parse_scheme("balance").unwrap();
    let reference = render_passes(&scene, balance.as_ref(), 1500, 1000, BLOCKS);
    let level = level();
    let schemes = unbiased().map(|name| {
        let scheme = transport::parse_scheme(name).unwrap();
        let passes = if scheme.strategies().needs_light_subpath() {
            300
        } else {
            600
        };
        (name, passes, !INFINITE_VARIANCE_ON_CORNELL.contains(&name))
    });
    let failed = disagreeing(&scene, &reference, schemes, 1, "");
    assert!(
        failed.is_empty(),
        "schemes that disagree with the reference: {failed:?}"
    );
    // The test of the test.
    let broken = render_passes(&scene, &NextEventOnly, 600, 1, BLOCKS);
    assert!(
        rejections("broken", &broken, &reference, level) > 0,
        "a scheme that drops emitter hits passed"
    );
    // And its losses are not silent: every path it drops is counted as weightless.
    assert!(broken.lost.weightless > 0, "{:?}", broken.lost);
}

/// Russian roulette that starts at a later depth (Mitsuba's `rr_depth`) leaves the estimate
/// unbiased, on the eye subpath (path tracing) and on both (balance), and it does start later:
/// the eye walks trace more rays.
#[test]
fn roulette_from_a_later_depth_matches_the_reference() {
    let scene = scene_at("cornell-box.json", 24, 24);
    let balance = transport::parse_scheme("balance").unwrap();
    let reference = render_passes(&scene, balance.as_ref(), 1500, 1000, BLOCKS);
    let later = |seed| transport::RenderSettings {
        roulette_depth: 4,
        ..independent(seed)
    };
    let mut failed = Vec::new();
    for (name, passes) in ROULETTE_DEPTH_SCHEMES {
        let scheme = transport::parse_scheme(name).unwrap();
        let stats = render_passes_with(&scene, scheme.as_ref(), passes, BLOCKS, later(7));
        if rejections(name, &stats, &reference, level()) > 0 {
            failed.push(name);
        }
    }
    assert!(failed.is_empty(), "disagree with the reference: {failed:?}");
    // Without roulette before the fourth segment, only leaving the box or landing on the
    // light (which scatters nothing) ends an eye walk early: about 3.2 extensions per camera
    // ray instead of 1.7.
    let pt = transport::parse_scheme("path-tracing").unwrap();
    let rays = |settings| {
        let mut r = transport::Render::new(&scene, pt.as_ref(), settings);
        r.pass();
        r.counts
    };
    let (first, fourth) = (rays(independent(7)), rays(later(7)));
    assert!(
        fourth.eye_extension as f64 > 1.5 * first.eye_extension as f64,
        "{first:?} {fourth:?}"
    );
}

/// Light tracing (importance transport on the light subpath), path tracing (radiance on the
/// eye subpath) and balance BDPT agree on test-a, with its glossy floor, glass and mirror.
#[test]
fn importance_and_radiance_transport_agree_on_test_a() {
    let scene = scene_at("test-a.json", 16, 16);
    let balance = transport::parse_scheme("balance").unwrap();
    let reference = render_passes(&scene, balance.as_ref(), 1500, 2000, BLOCKS);
    let schemes = TEST_A_SCHEMES.map(|(name, passes)| (name, passes, true));
    let failed = disagreeing(&scene, &reference, schemes, 3, "");
    assert!(
        failed.is_empty(),
        "schemes that disagree with balance on test-a: {failed:?}"
    );
}

#[test]
fn the_suite_scenes_agree_with_balance() {
    let mut failed = Vec::new();
    for (name, w, h, ref_passes, schemes) in SUITE {
        let scene = scene_at(name, w, h);
        let balance = transport::parse_scheme("balance").unwrap();
        let reference = render_passes(&scene, balance.as_ref(), ref_passes, 2000, BLOCKS);
        let prefix = format!("{name} ");
        failed.extend(disagreeing(
            &scene,
            &reference,
            schemes.iter().copied(),
            3,
            &prefix,
        ));
    }
    assert!(
        failed.is_empty(),
        "schemes that disagree with balance on the suite scenes: {failed:?}"
    );
}

/// Shading normals make the BSDF non-reciprocal; light subpaths need the adjoint correction
/// (Veach §5.3) for light tracing to agree with path tracing. A glossy panel on the Cornell box
/// floor has vertex normals tilted by up to ~25°.
#[test]
fn light_and_path_tracing_agree_with_shading_normals() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let mtl = "newmtl panel\nKd 0.5 0.5 0.5\nKs 0.3 0.3 0.3\nNs 30\n";
    let scene = cornell_with_tilted_panel(dir, mtl, 16, 16);
    // The panel really has shading normals, tilted from its geometric normal.
    let tilts: Vec<f32> = scene
        .accel
        .shapes()
        .iter()
        .filter_map(|s| match s {
            geometry::Shape::Triangle(t) => t.n.map(|n| (t, n)),
            _ => None,
        })
        .flat_map(|(t, n)| {
            let ng = t.cross().normalize();
            n.map(|v| v.angle_between(ng).to_degrees())
        })
        .collect();
    assert_eq!(
        tilts.len(),
        6,
        "the panel's two triangles with three shading normals each"
    );
    assert!(
        tilts.iter().all(|&a| a > 5.0) && tilts.iter().any(|&a| a > 20.0),
        "shading normals not tilted: {tilts:?}"
    );
    let balance = transport::parse_scheme("balance").unwrap();
    let reference = render_passes(&scene, balance.as_ref(), 1500, 3000, BLOCKS);
    let schemes = SHADING_SCHEMES.map(|(name, passes)| (name, passes, true));
    let failed = disagreeing(&scene, &reference, schemes, 4, "");
    assert!(
        failed.is_empty(),
        "disagree with balance under shading normals: {failed:?}"
    );
}

/// Light selection: the Cornell box with a small bright sphere and a dim emitter made of two
/// triangles of very unequal area (light choice by power, then uniform by area within the
/// emitter) besides its ceiling light. Emitter hits (which never select lights), next-event
/// estimation and light tracing (which do) must agree with balance.
#[test]
fn emitters_of_unequal_power_and_area_are_selected_correctly() {
    let scene = scene_edited("cornell-box.json", |v| {
        v["camera"]["width"] = 16.into();
        v["camera"]["height"] = 16.into();
        let shapes = v["shapes"].as_array_mut().unwrap();
        shapes.push(
            serde_json::json!({"type": "sphere", "name": "bulb", "material": "white",
            "center": [-0.5, -0.6, 0.3], "radius": 0.08, "emission": [30, 25, 20]}),
        );
        shapes.push(
            serde_json::json!({"type": "triangles", "name": "panel", "material": "white",
            "emission": [0.6, 0.8, 1.0], "triangles": [
                [[-0.9, -0.9, -0.99], [0.6, -0.9, -0.99], [-0.9, 0.6, -0.99]],
                [[0.7, 0.7, -0.99], [0.9, 0.7, -0.99], [0.7, 0.9, -0.99]]]}),
        );
    });
    assert_eq!(scene.lights.emitters.len(), 3);
    let balance = transport::parse_scheme("balance").unwrap();
    let reference = render_passes(&scene, balance.as_ref(), 800, 5000, BLOCKS);
    let schemes = LIGHTS_SCHEMES.map(|(name, passes)| (name, passes, true));
    let failed = disagreeing(&scene, &reference, schemes, 5001, "");
    assert!(failed.is_empty(), "disagree with balance: {failed:?}");
}

/// A wide image (48×24, horizontal field of view): an x/y or aspect mix-up between camera
/// rays and light tracing's projection onto the film shows here, not in square images.
#[test]
fn light_and_path_tracing_agree_on_a_wide_image() {
    let scene = scene_edited("cornell-box.json", |v| {
        v["camera"]["width"] = 48.into();
        v["camera"]["height"] = 24.into();
        v["camera"]["fov_axis"] = "horizontal".into();
        v["camera"]["fov_deg"] = 70.into();
    });
    let pt = transport::parse_scheme("path-tracing").unwrap();
    let reference = render_passes(&scene, pt.as_ref(), 600, 6000, BLOCKS);
    let schemes = WIDE_SCHEMES.map(|(name, passes)| (name, passes, true));
    let failed = disagreeing(&scene, &reference, schemes, 6001, "");
    assert!(
        failed.is_empty(),
        "disagree with path tracing on a 48×24 image: {failed:?}"
    );
}

//! The O(1) weights equal the generic framework's (`weights::weight_in`: validity of every
//! strategy, `raw_weights`, renormalisation) for every strategy (s,t) of random subpath pairs
//! of every shipped scene, including next-event estimation with a fresh light point and paths
//! through delta vertices:
//! - the power heuristic from running sums along each subpath (`weights::power_weight`), for
//!   every scheme of the power family, to 1e-5 (the generic path takes the whole path's
//!   density ratios). The estimator takes the four densities a joining changes from the
//!   joining's own BSDF evaluations (`connect::join`): they equal `weights::join_densities`
//!   bit for bit (the same directions, normalised the same way: a Phong lobe of exponent 10⁴
//!   would turn a rounding difference into 10⁻⁴ of a density), and the weights from them the
//!   generic ones (1e-5);
//! - the all-or-nothing weights of schemes that name a preference
//!   (`weights::exclusive_weight`: path tracing, hit-only, light tracing, extended path
//!   tracing at W = 0 and 1), exactly, with the same count of weightless paths.
//!
//! Also: what the walks record and keep for these weights (the densities of each vertex, its
//! link to its predecessor, its robust ray origin) equals recomputing it, bit for bit.
//!
//! Deterministic (fixed seeds); no statistical false positives.

use geometry::RayCounts;
use scene::Scene;
use transport::connect::join;
use transport::parse_scheme;
use transport::sampler::{SampleStream, SamplerKind, Stream};
use transport::vertex::{Link, Vertex};
use transport::walk::{WalkLimits, eye_subpath, light_subpath, light_vertex};
use transport::weights::{
    PowerSums, WeightScratch, exclusive_weight, join_densities, pdf_area_from, power_weight,
    power_weight_with, weight, weight_in,
};

const SCHEMES: [&str; 5] = [
    "balance",
    "power",
    "balance:t1=false",
    "power:beta=3.5",
    "pt-mis",
];

fn shipped_scenes() -> Vec<(String, Scene)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension().is_some_and(|x| x == "json")).then_some(p)
        })
        .collect();
    names.sort();
    assert!(names.len() >= 4, "the shipped scenes are missing");
    names
        .into_iter()
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, scene::load(&p).unwrap())
        })
        .collect()
}

/// Calls `f(light, eye)` for every joining (s,t) the estimator makes of random subpath pairs
/// of `scene` (emitter hits, next-event estimation with a fresh light point, connections and
/// light tracing), after `pair(light, eye)` once per pair, until `f` has returned true
/// `wanted` times or 10⁵ pairs were made.
fn each_joining(
    scene: &Scene,
    wanted: usize,
    mut pair: impl FnMut(&[Vertex], &[Vertex]),
    mut f: impl FnMut(&[Vertex], &[Vertex]) -> bool,
) {
    let (mut eye, mut light) = (Vec::new(), Vec::new());
    let mut counts = RayCounts::default();
    let (w, h) = transport::eye::film_size(scene);
    let limits = WalkLimits {
        max_vertices: 10,
        roulette: true,
        roulette_after: 0,
        densities: true,
    };
    let mut found = 0;
    for k in 0..100_000u32 {
        if found >= wanted {
            break;
        }
        let pixel = k % (w * h);
        let mut es = SampleStream::new(SamplerKind::Independent, 11, pixel, k, Stream::Eye);
        let mut ls = SampleStream::new(SamplerKind::Independent, 11, pixel, k, Stream::Light);
        let mut ns = SampleStream::new(SamplerKind::Independent, 11, pixel, k, Stream::NextEvent);
        let raster = glam::Vec2::new((pixel % w) as f32, (pixel / w) as f32) + es.next_2d();
        eye_subpath(
            scene,
            raster,
            &mut es,
            limits,
            None,
            &mut eye,
            &mut counts,
            None,
        );
        light_subpath(scene, &mut ls, limits, None, &mut light, &mut counts);
        pair(&light, &eye);
        for t in 1..=eye.len() {
            if t >= 2 {
                found += usize::from(f(&[], &eye[..t]));
                // Next-event estimation: a fresh light point, no light subpath.
                if let Some(ls) = scene
                    .lights
                    .sample(&scene.accel, ns.next_1d(), ns.next_2d())
                {
                    found += usize::from(f(&[light_vertex(&ls)], &eye[..t]));
                }
            }
            for s in 1..=light.len() {
                found += usize::from(f(&light[..s], &eye[..t]));
            }
        }
    }
}

/// Compares the two power-heuristic computations on every joining of random subpath pairs
/// until `wanted` non-zero weights were compared; returns how many weights were compared and
/// how many of them were non-zero.
fn compare(scene_name: &str, scene: &Scene, spec: &str, wanted: usize) -> (usize, usize) {
    let scheme = parse_scheme(spec).unwrap();
    let beta = scheme.power_exponent().expect("a power-family scheme");
    let set = scheme.strategies();
    let sums = std::cell::RefCell::new(PowerSums::default());
    let (mut generic, mut fast) = (WeightScratch::default(), WeightScratch::default());
    let mut fused = WeightScratch::default();
    let (mut compared, mut nonzero) = (0, 0);
    each_joining(
        scene,
        wanted,
        |light, eye| sums.borrow_mut().prepare(set, beta, light, eye),
        |l, e| {
            let sums = sums.borrow();
            let a = weight(scene, scheme.as_ref(), l, e, &mut generic);
            let b = power_weight(scene, set, beta, l, e, &sums, &mut fast);
            assert!(
                (a - b).abs() <= 1e-5 * a.abs().max(1e-3) || (a - b).abs() < 1e-9,
                "{scene_name} {spec} (s,t) = ({}, {}): generic {a}, running sums {b}",
                l.len(),
                e.len()
            );
            let mut fused_d = transport::weights::JoinDensities::default();
            if join(scene, l, e, Some(&mut fused_d)).is_some() {
                let d = join_densities(scene, l, e);
                assert!(
                    fused_d == d,
                    "{scene_name} (s,t) = ({}, {}): joining's densities {fused_d:?}, generic {d:?}",
                    l.len(),
                    e.len()
                );
                let c = power_weight_with(set, beta, l, e, &sums, &fused_d, &mut fused);
                assert!(
                    (a - c).abs() <= 1e-5 * a.abs().max(1e-3) || (a - c).abs() < 1e-9,
                    "{scene_name} {spec} (s,t) = ({}, {}): generic {a}, from the joining {c}",
                    l.len(),
                    e.len()
                );
            }
            compared += 1;
            nonzero += usize::from(a > 0.0);
            a > 0.0
        },
    );
    assert_eq!(
        generic.overflow, fast.overflow,
        "{scene_name} {spec}: overflow counts"
    );
    (compared, nonzero)
}

/// Calls `f` with every shipped scene seen from each of its eyes: the camera, then each
/// sensor as the eye end.
fn every_eye_of_every_scene(mut f: impl FnMut(&str, scene::Eye, &Scene)) {
    for (name, mut scene) in shipped_scenes() {
        let eyes: Vec<scene::Eye> = std::iter::once(scene::Eye::Camera)
            .chain((0..scene.sensors.len() as u32).map(scene::Eye::Sensor))
            .collect();
        for eye in eyes {
            scene.set_eye(eye).unwrap();
            f(&name, eye, &scene);
        }
    }
}

/// The densities a walk records (`pdf_fwd`, `pdf_rev` of every vertex), the link each vertex
/// keeps to its predecessor and its robust origin (for the side it was reached from) are the
/// bits `pdf_area_from`, `Link::to` and `robust_origin` give afresh, on both subpaths of every
/// eye of every shipped scene.
#[test]
fn what_the_walks_keep_equals_recomputing_it() {
    every_eye_of_every_scene(|name, eye, scene| {
        let mut vertices = 0;
        let bits = |x: f32| x.to_bits();
        each_joining(
            scene,
            10_000,
            |light, eye| {
                for path in [light, eye] {
                    for (j, v) in path.iter().enumerate().skip(1) {
                        let prev = &path[j - 1];
                        let pprev = j.checked_sub(2).map(|i| &path[i]);
                        if !prev.delta {
                            let fwd = pdf_area_from(scene, pprev, prev, v);
                            assert_eq!(bits(v.pdf_fwd), bits(fwd), "{name} pdf_fwd of {j}");
                        }
                        if j + 1 < path.len() && !v.delta {
                            let rev = pdf_area_from(scene, Some(&path[j + 1]), v, prev);
                            assert_eq!(
                                bits(prev.pdf_rev),
                                bits(rev),
                                "{name} pdf_rev of {}",
                                j - 1
                            );
                        }
                        let link = Link::to(v.p, prev);
                        assert_eq!(
                            (
                                v.link.dir.to_array().map(bits),
                                bits(v.link.cos_at_prev),
                                bits(v.link.dist2)
                            ),
                            (
                                link.dir.to_array().map(bits),
                                bits(link.cos_at_prev),
                                bits(link.dist2)
                            ),
                            "{name} link of {j}"
                        );
                        // Back towards the predecessor: the kept origin where the walk
                        // arrived from that side.
                        let back = prev.p - v.p;
                        let spawned = geometry::spawn_ray(v.p, v.ng, back).o;
                        let kept = v.origin_towards(back);
                        assert_eq!(kept.to_array().map(bits), spawned.to_array().map(bits));
                        vertices += 1;
                    }
                }
            },
            |_, _| true,
        );
        assert!(vertices >= 1000, "{name} {eye:?}: {vertices} vertices");
    });
}

#[test]
fn running_sums_equal_the_generic_weights_on_every_scene() {
    every_eye_of_every_scene(|name, eye, scene| {
        for spec in SCHEMES {
            let (compared, nonzero) = compare(name, scene, spec, 10_000);
            eprintln!("{name} {eye:?} {spec}: {compared} weights compared, {nonzero} non-zero");
            assert!(
                nonzero >= 10_000,
                "{name} {eye:?} {spec}: only {nonzero} non-zero weights compared"
            );
        }
    });
}

/// The test above can fail: the running sums of a scheme with another exponent differ.
#[test]
fn a_different_exponent_is_detected() {
    let (_, scene) = shipped_scenes().remove(0);
    let scheme = parse_scheme("balance").unwrap();
    let set = scheme.strategies();
    let limits = WalkLimits {
        max_vertices: 10,
        roulette: true,
        roulette_after: 0,
        densities: true,
    };
    let (mut eye, mut light) = (Vec::new(), Vec::new());
    let mut counts = RayCounts::default();
    let mut sums = PowerSums::default();
    let mut sc = WeightScratch::default();
    let mut differ = 0;
    for k in 0..200u32 {
        let mut es = SampleStream::new(SamplerKind::Independent, 5, k, k, Stream::Eye);
        let mut ls = SampleStream::new(SamplerKind::Independent, 5, k, k, Stream::Light);
        let raster = glam::Vec2::new((k % scene.camera.width) as f32 + 0.5, 100.5);
        eye_subpath(
            &scene,
            raster,
            &mut es,
            limits,
            None,
            &mut eye,
            &mut counts,
            None,
        );
        light_subpath(&scene, &mut ls, limits, None, &mut light, &mut counts);
        sums.prepare(set, 1.1, &light, &eye);
        for t in 2..=eye.len() {
            for s in 2..=light.len() {
                let a = weight(&scene, scheme.as_ref(), &light[..s], &eye[..t], &mut sc);
                let b = power_weight(&scene, set, 1.1, &light[..s], &eye[..t], &sums, &mut sc);
                differ += usize::from((a - b).abs() > 1e-5 * a.abs().max(1e-3));
            }
        }
    }
    assert!(differ > 100, "only {differ} weights differ");
}

/// The schemes that put each path's whole weight on one strategy.
const EXCLUSIVE: [&str; 5] = [
    "path-tracing",
    "hit-only",
    "light-tracing",
    "extended-pt:w=0",
    "extended-pt:w=1",
];

#[test]
fn exclusive_weights_equal_the_generic_weights_on_every_scene() {
    every_eye_of_every_scene(|name, eye, scene| {
        for spec in EXCLUSIVE {
            let scheme = parse_scheme(spec).unwrap();
            let preference = scheme.exclusive_preference().expect("exclusive");
            let (mut generic, mut fast) = (WeightScratch::default(), WeightScratch::default());
            let (mut compared, mut ones) = (0, 0);
            each_joining(
                scene,
                10_000,
                |_, _| {},
                |l, e| {
                    let a = weight_in(scene, scheme.as_ref(), l, e, None, &mut generic);
                    let b = exclusive_weight(scheme.strategies(), preference, l, e, &mut fast);
                    assert_eq!(
                        a,
                        b,
                        "{name} {eye:?} {spec} (s,t) = ({}, {})",
                        l.len(),
                        e.len()
                    );
                    compared += 1;
                    ones += usize::from(a == 1.0);
                    a == 1.0
                },
            );
            eprintln!("{name} {eye:?} {spec}: {compared} weights compared, {ones} of them 1");
            assert_eq!(
                generic.weightless, fast.weightless,
                "{name} {eye:?} {spec}: weightless counts"
            );
            assert!(
                ones >= 10_000 || compared >= 50_000,
                "{name} {eye:?} {spec}: only {compared} weights compared ({ones} of them 1)"
            );
        }
    });
}

/// The test above can fail: a preference that is not the scheme's rule differs from it.
#[test]
fn a_wrong_preference_is_detected() {
    let (_, scene) = shipped_scenes().remove(0);
    let scheme = parse_scheme("path-tracing").unwrap();
    let wrong = [transport::Pick::S(0), transport::Pick::S(1)];
    let (mut a_sc, mut b_sc) = (WeightScratch::default(), WeightScratch::default());
    let mut differ = 0;
    each_joining(
        &scene,
        1000,
        |_, _| {},
        |l, e| {
            let a = weight_in(&scene, scheme.as_ref(), l, e, None, &mut a_sc);
            let b = exclusive_weight(scheme.strategies(), &wrong, l, e, &mut b_sc);
            differ += usize::from(a != b);
            a != b
        },
    );
    assert!(differ >= 1000, "only {differ} weights differ");
}

//! The O(1) power-heuristic weights (`weights::power_weight`, running sums along each subpath)
//! equal the generic framework's (`weights::weight`: the whole path's density ratios,
//! `raw_weights`, renormalisation) to 1e-5 for every strategy (s,t) of random subpath pairs
//! of every shipped scene, for every scheme of the power family, including next-event
//! estimation with a fresh light point and paths through delta vertices. The estimator takes
//! the four densities a joining changes from the joining's own BSDF evaluations
//! (`connect::join`): they equal `weights::join_densities` bit for bit (the same directions,
//! normalised the same way: a Phong lobe of exponent 10⁴ would turn a rounding difference into
//! 10⁻⁴ of a density), and the weights from them the generic ones (1e-5). Deterministic
//! (fixed seeds); no statistical false positives.

use geometry::RayCounts;
use scene::Scene;
use transport::connect::join;
use transport::parse_scheme;
use transport::sampler::{SampleStream, SamplerKind, Stream};
use transport::vertex::Vertex;
use transport::walk::{WalkLimits, eye_subpath, light_subpath, light_vertex};
use transport::weights::{
    PowerSums, WeightScratch, join_densities, power_weight, power_weight_with, weight,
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

/// Compares the two weight computations on every joining of random subpath pairs until
/// `wanted` non-zero weights were compared (at most 10⁵ pairs); returns how many weights were
/// compared and how many of them were non-zero.
fn compare(scene_name: &str, scene: &Scene, spec: &str, wanted: usize) -> (usize, usize) {
    let scheme = parse_scheme(spec).unwrap();
    let beta = scheme.power_exponent().expect("a power-family scheme");
    let set = scheme.strategies();
    let (mut eye, mut light) = (Vec::new(), Vec::new());
    let mut counts = RayCounts::default();
    let mut sums = PowerSums::default();
    let (mut generic, mut fast) = (WeightScratch::default(), WeightScratch::default());
    let mut fused = WeightScratch::default();
    let (w, h) = transport::eye::film_size(scene);
    let (mut compared, mut nonzero) = (0, 0);
    let limits = WalkLimits {
        max_vertices: 10,
        roulette: true,
        roulette_after: 0,
        densities: true,
    };
    let mut check = |l: &[Vertex], e: &[Vertex], sums: &PowerSums, nonzero: &mut usize| {
        let a = weight(scene, scheme.as_ref(), l, e, &mut generic);
        let b = power_weight(scene, set, beta, l, e, sums, &mut fast);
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
            let c = power_weight_with(set, beta, l, e, sums, &fused_d, &mut fused);
            assert!(
                (a - c).abs() <= 1e-5 * a.abs().max(1e-3) || (a - c).abs() < 1e-9,
                "{scene_name} {spec} (s,t) = ({}, {}): generic {a}, from the joining {c}",
                l.len(),
                e.len()
            );
        }
        compared += 1;
        *nonzero += usize::from(a > 0.0);
    };
    for k in 0..100_000u32 {
        if nonzero >= wanted {
            break;
        }
        let pixel = k % (w * h);
        let mut es = SampleStream::new(SamplerKind::Independent, 11, pixel, k, Stream::Eye);
        let mut ls = SampleStream::new(SamplerKind::Independent, 11, pixel, k, Stream::Light);
        let mut ns = SampleStream::new(SamplerKind::Independent, 11, pixel, k, Stream::NextEvent);
        let raster = glam::Vec2::new((pixel % w) as f32, (pixel / w) as f32) + es.next_2d();
        eye_subpath(scene, raster, &mut es, limits, None, &mut eye, &mut counts);
        light_subpath(scene, &mut ls, limits, None, &mut light, &mut counts);
        sums.prepare(set, beta, &light, &eye);
        for t in 1..=eye.len() {
            if t >= 2 {
                check(&[], &eye[..t], &sums, &mut nonzero);
                // Next-event estimation: a fresh light point, no light subpath.
                if let Some(ls) = scene
                    .lights
                    .sample(&scene.accel, ns.next_1d(), ns.next_2d())
                {
                    check(&[light_vertex(&ls)], &eye[..t], &sums, &mut nonzero);
                }
            }
            for s in 1..=light.len() {
                check(&light[..s], &eye[..t], &sums, &mut nonzero);
            }
        }
    }
    assert_eq!(
        generic.overflow, fast.overflow,
        "{scene_name} {spec}: overflow counts"
    );
    (compared, nonzero)
}

#[test]
fn running_sums_equal_the_generic_weights_on_every_scene() {
    for (name, mut scene) in shipped_scenes() {
        // The camera, then each sensor as the eye end.
        let eyes: Vec<scene::Eye> = std::iter::once(scene::Eye::Camera)
            .chain((0..scene.sensors.len() as u32).map(scene::Eye::Sensor))
            .collect();
        for eye in eyes {
            scene.set_eye(eye).unwrap();
            for spec in SCHEMES {
                let (compared, nonzero) = compare(&name, &scene, spec, 10_000);
                eprintln!("{name} {eye:?} {spec}: {compared} weights compared, {nonzero} non-zero");
                assert!(
                    nonzero >= 10_000,
                    "{name} {eye:?} {spec}: only {nonzero} non-zero weights compared"
                );
            }
        }
    }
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
        eye_subpath(&scene, raster, &mut es, limits, None, &mut eye, &mut counts);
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

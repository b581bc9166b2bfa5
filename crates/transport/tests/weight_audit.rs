//! Weight audit (DESIGN §6): for random paths, every scheme's weights over the strategies that
//! can sample the path sum to one and are zero on the others. Also checks that the densities
//! recorded by the random walk agree with densities recomputed from the path's vertices by
//! independent code. Deterministic (fixed seeds); no statistical false positives.

use geometry::{RayCounts, Vec3};
use radiometry::warp;
use scene::Scene;
use transport::sampler::{SampleStream, SamplerKind, Stream};
use transport::schemes::REGISTRY;
use transport::vertex::{Vertex, VertexKind};
use transport::walk::{SurfaceBsdf, eye_subpath, light_subpath};
use transport::weights::{WeightScratch, analyse_path, weight};
use transport::{StrategySet, parse_scheme};

fn load(name: &str) -> Scene {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes").join(name);
    scene::load(&p).unwrap()
}

fn to_area(pdf_dir: f32, from: Vec3, to: &Vertex) -> f32 {
    let d = to.p - from;
    let d2 = d.length_squared();
    let cos = if to.kind == VertexKind::Camera { 1.0 } else { (to.ng.dot(d) / d2.sqrt()).abs() };
    pdf_dir * cos / d2
}

/// Light-side and eye-side area densities of every vertex of a full path, from scratch.
fn densities(scene: &Scene, x: &[Vertex]) -> (Vec<f32>, Vec<f32>) {
    let n = x.len();
    let delta = |j: usize| x[j].kind == VertexKind::Surface && scene.bsdf(x[j].prim).is_delta();
    let bsdf_pdf = |at: usize, from: usize, to: usize| -> f32 {
        if delta(at) {
            return 0.0;
        }
        let wo = (x[from].p - x[at].p).normalize();
        let wi = (x[to].p - x[at].p).normalize();
        to_area(SurfaceBsdf::at(scene, &x[at]).pdf(wo, wi), x[at].p, &x[to])
    };
    let mut pl = vec![0.0; n];
    let mut pe = vec![0.0; n];
    pl[0] = scene.lights.pdf_area(scene.emitter(x[0].prim).unwrap());
    let w = (x[1].p - x[0].p).normalize();
    pl[1] = to_area(warp::cosine_hemisphere_pdf(x[0].ng.dot(w)), x[0].p, &x[1]);
    for j in 2..n {
        pl[j] = bsdf_pdf(j - 1, j - 2, j);
    }
    pe[n - 1] = 1.0;
    let w = (x[n - 2].p - x[n - 1].p).normalize();
    pe[n - 2] = to_area(scene.camera.pdf_direction(w), x[n - 1].p, &x[n - 2]);
    for j in (0..n.saturating_sub(2)).rev() {
        pe[j] = bsdf_pdf(j + 1, j + 2, j);
    }
    (pl, pe)
}

/// The subpaths of split i of the full path, with densities from `densities`.
fn split(x: &[Vertex], pl: &[f32], pe: &[f32], i: usize) -> (Vec<Vertex>, Vec<Vertex>) {
    let n = x.len();
    let light = (0..i)
        .map(|j| {
            let mut v = x[j];
            if j == 0 {
                v.kind = VertexKind::Light;
                v.ns = v.ng;
            }
            v.pdf_fwd = pl[j];
            v.pdf_rev = pe[j];
            v
        })
        .collect();
    let eye = (i..n)
        .rev()
        .map(|j| {
            let mut v = x[j];
            v.pdf_fwd = pe[j];
            v.pdf_rev = pl[j];
            v
        })
        .collect();
    (light, eye)
}

/// Random full paths: the eye subpath prefixes that end on an emitter, and joinings of light
/// and eye subpath prefixes whose ends see each other.
fn random_paths(scene: &Scene, count: usize, seed: u64) -> Vec<(Vec<Vertex>, usize)> {
    let mut out = Vec::new();
    let mut eye = Vec::new();
    let mut light = Vec::new();
    let mut counts = RayCounts::default();
    let (w, h) = (scene.camera.width, scene.camera.height);
    let mut k = 0u32;
    while out.len() < count {
        let pixel = k % (w * h);
        let mut es = SampleStream::new(SamplerKind::Independent, seed, pixel, k, Stream::Eye);
        let mut ls = SampleStream::new(SamplerKind::Independent, seed, pixel, k, Stream::Light);
        k += 1;
        let raster = glam::Vec2::new((pixel % w) as f32, (pixel / w) as f32) + es.next_2d();
        eye_subpath(scene, raster, &mut es, 12, &mut eye, &mut counts);
        light_subpath(scene, &mut ls, 12, &mut light, &mut counts);
        for t in 2..=eye.len() {
            if scene.emitter(eye[t - 1].prim).is_some() {
                let mut x: Vec<Vertex> = eye[..t].iter().rev().copied().collect();
                x[0].kind = VertexKind::Light;
                out.push((x, 0));
            }
        }
        for s in 1..=light.len() {
            for t in 1..=eye.len() {
                if s + t > 12 {
                    continue;
                }
                if transport::connect::join(scene, &light[..s], &eye[..t]).is_none()
                    || !transport::connect::visible(scene, &light[s - 1], &eye[t - 1], &mut counts)
                {
                    continue;
                }
                let mut x: Vec<Vertex> = light[..s].to_vec();
                x.extend(eye[..t].iter().rev());
                out.push((x, s));
            }
        }
    }
    out.truncate(count);
    out
}

fn audit(scene_name: &str, count: usize) {
    let scene = load(scene_name);
    let paths = random_paths(&scene, count, 7);
    let mut sc = WeightScratch::default();
    for (name, _, _) in REGISTRY {
        let scheme = parse_scheme(name).unwrap();
        let set = scheme.strategies();
        let mut worst = 0.0f64;
        for (x, _) in &paths {
            let n = x.len();
            let (pl, pe) = densities(&scene, x);
            let mut sum = 0.0;
            let mut any_valid = false;
            for i in 0..n {
                let (light, eye) = split(x, &pl, &pe, i);
                let w = weight(&scene, scheme.as_ref(), &light, &eye, &mut sc);
                analyse_path(&scene, set, &light, &eye, false, &mut sc);
                let valid = sc.valid[i];
                any_valid |= valid;
                assert!(w.is_finite() && w >= 0.0, "{name}: weight {w} of strategy {i} of {n}");
                if !valid {
                    assert_eq!(w, 0.0, "{name}: strategy ({i},{}) cannot sample the path but has weight {w}", n - i);
                }
                sum += w;
            }
            if any_valid {
                worst = worst.max((sum - 1.0).abs());
                assert!((sum - 1.0).abs() < 1e-5, "{name} on {scene_name}: weights of a {n}-vertex path sum to {sum}");
            }
        }
        eprintln!("{scene_name} {name}: {} paths, worst |Σw − 1| = {worst:e}", paths.len());
    }
}

#[test]
fn weights_sum_to_one_cornell_box() {
    audit("cornell-box.json", 10_000);
}

/// test-b has a glossy floor, a glass sphere and a mirror sphere: delta vertices make some
/// strategies unable to sample a path.
#[test]
fn weights_sum_to_one_test_b() {
    audit("test-b.json", 10_000);
}

#[test]
fn weights_sum_to_one_test_a() {
    audit("test-a.json", 10_000);
}

#[test]
fn weights_sum_to_one_furnace() {
    audit("furnace.json", 10_000);
}

/// The walk's recorded densities equal the independently recomputed ones, except the four
/// that a joining changes (recomputed by the weight code itself).
#[test]
fn recorded_densities_match_recomputed() {
    let scene = load("cornell-box.json");
    let paths = random_paths(&scene, 5_000, 11);
    let mut checked = 0;
    for (x, s) in &paths {
        let n = x.len();
        let (pl, pe) = densities(&scene, x);
        let t = n - s;
        for j in 0..n {
            let v = &x[j];
            // Vertices closer than 1e-2 to a neighbour are skipped: the walk measures
            // directions from offset ray origins, which differ from the vertex positions by
            // ~1e-5, and area densities there are too sensitive to compare.
            let close = |a: usize, b: usize| b < n && (x[a].p - x[b].p).length() < 1e-2;
            if close(j, j + 1) || (j > 0 && close(j - 1, j)) || close(j + 1, j + 2) || (j > 1 && close(j - 2, j - 1)) {
                continue;
            }
            let changed = [s.wrapping_sub(2), s.wrapping_sub(1), *s, s + 1].contains(&j);
            if changed {
                continue;
            }
            let (fwd, rev) = if j < *s { (pl[j], pe[j]) } else { (pe[j], pl[j]) };
            // The camera has no reverse density, and the end of a subpath none either.
            let rec_rev_known = !(j >= *s && j == n - 1) && !(j < *s && j == s - 1) && !(j >= *s && j == *s);
            assert!((v.pdf_fwd - fwd).abs() <= 1e-2 * fwd.abs().max(1e-6), "pdf_fwd of x{j} (s={s}, t={t}): walk {} vs {fwd}", v.pdf_fwd);
            if rec_rev_known {
                assert!((v.pdf_rev - rev).abs() <= 1e-2 * rev.abs().max(1e-6), "pdf_rev of x{j} (s={s}, t={t}): walk {} vs {rev}", v.pdf_rev);
            }
            checked += 1;
        }
    }
    assert!(checked > 5_000, "only {checked} densities compared");
}

/// A scheme whose weights do not sum to one must fail the audit: the test of the test.
#[test]
fn audit_catches_a_broken_normalisation() {
    let scene = load("cornell-box.json");
    let paths = random_paths(&scene, 200, 3);
    let scheme = parse_scheme("balance").unwrap();
    let mut sc = WeightScratch::default();
    let mut bad = 0;
    for (x, _) in &paths {
        let (pl, pe) = densities(&scene, x);
        let mut sum = 0.0;
        for i in 0..x.len() {
            let (light, eye) = split(x, &pl, &pe, i);
            // Broken: the raw balance weight without renormalisation.
            analyse_path(&scene, StrategySet::ALL, &light, &eye, true, &mut sc);
            let raw: f64 = sc.rel.iter().zip(&sc.valid).filter(|(_, v)| **v).map(|(r, _)| r).sum();
            sum += if sc.valid[i] { 1.0 / raw.max(1e-300) * 2.0 } else { 0.0 };
            let _ = weight(&scene, scheme.as_ref(), &light, &eye, &mut sc);
        }
        if (sum - 1.0).abs() >= 1e-5 {
            bad += 1;
        }
    }
    assert!(bad > 100, "the audit did not notice weights that sum to 2");
}


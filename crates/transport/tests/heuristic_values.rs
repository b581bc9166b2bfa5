//! The weight schemes' values, not only their sums: for random full paths of three scenes
//! (the furnace sphere, whose cosine-sampled densities tie exactly; test-b with a glossy floor,
//! a glass and a mirror sphere; and a room built here whose emitter is a mirror, so that x0 of
//! emitter-hit paths is a delta vertex), every split (s, n−s) is weighted by the framework
//! (`weights::weight`, and `weights::power_weight` for the power family) and compared with
//! the heuristic's formula evaluated by hand in this file: the strategy densities
//! `p_i = Π_{j<i} pl[j] · Π_{j≥i} pe[j]` from the audit's independent densities
//! (`audit::densities`, zero densities read as 1), the validity rule (kind in the scheme's set,
//! neither end of the joining a delta vertex, x0 never counting as one) from the materials, and
//! then `p_s/Σp` (balance), `p_s^β/Σp^β` (power), the argmax with its 1 % tie rule (maximum),
//! and so on. The weight audit only checks that weights sum to one, which any valid partition
//! does; these tests pin the partition. Also: the walks stop where a scheme's `extends_eye`
//! says (light tracing, specularity) and nowhere else (every other scheme), and `PathView`'s
//! accessors. Deterministic (fixed seeds); no statistical false positives. Found missing by
//! mutation testing (`docs/testing.md`).

use geometry::RayCounts;
use scene::Scene;
use std::sync::atomic::{AtomicUsize, Ordering};
use transport::audit::{densities, random_paths, split};
use transport::sampler::{SampleStream, SamplerKind, Stream};
use transport::vertex::{Vertex, VertexKind};
use transport::walk::{WalkLimits, eye_subpath, light_subpath};
use transport::weights::{PowerSums, WeightScratch, power_weight, weight, weight_in};
use transport::{PathView, StrategySet, WeightScheme, parse_scheme};

fn load(name: &str) -> Scene {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(name);
    scene::load(&p).unwrap()
}

/// A closed room of Lambert walls (one of them Phong) with a glass sphere, lit by a quad under
/// the ceiling whose material is a mirror: eye subpaths that hit it end on a delta vertex.
fn mirror_emitter_room() -> Scene {
    let json = r#"{
      "camera": { "position": [0, 0, 0.9], "look_at": [0, 0, 0], "up": [0, 1, 0],
                  "fov_deg": 60, "fov_axis": "vertical", "width": 16, "height": 16 },
      "materials": {
        "white": { "type": "lambert", "albedo": [0.7, 0.7, 0.7] },
        "gloss": { "type": "phong", "kd": [0.3, 0.3, 0.3], "ks": [0.5, 0.5, 0.5], "n": 30 },
        "mirror": { "type": "mirror", "reflectance": [0.9, 0.9, 0.9] },
        "glass": { "type": "glass", "ior": 1.5 }
      },
      "shapes": [
        { "type": "quad", "material": "white", "origin": [-1, -1, -1], "edge_u": [0, 0, 2], "edge_v": [2, 0, 0] },
        { "type": "quad", "material": "white", "origin": [-1, 1, -1], "edge_u": [2, 0, 0], "edge_v": [0, 0, 2] },
        { "type": "quad", "material": "white", "origin": [-1, -1, -1], "edge_u": [2, 0, 0], "edge_v": [0, 2, 0] },
        { "type": "quad", "material": "white", "origin": [-1, -1, 1], "edge_u": [0, 2, 0], "edge_v": [2, 0, 0] },
        { "type": "quad", "material": "gloss", "origin": [-1, -1, -1], "edge_u": [0, 2, 0], "edge_v": [0, 0, 2] },
        { "type": "quad", "material": "white", "origin": [1, -1, -1], "edge_u": [0, 0, 2], "edge_v": [0, 2, 0] },
        { "type": "quad", "material": "mirror", "origin": [-0.4, 0.99, -0.4], "edge_u": [0.8, 0, 0],
          "edge_v": [0, 0, 0.8], "emission": [5, 5, 5] },
        { "type": "sphere", "material": "glass", "center": [0.4, -0.6, -0.3], "radius": 0.3 }
      ]
    }"#;
    Scene::from_json(json, std::path::Path::new("mirror-emitter-room.json")).unwrap()
}

/// The scenes and how many random paths of each are weighted.
fn scenes() -> Vec<(&'static str, Scene, usize)> {
    vec![
        ("furnace", load("furnace.json"), 200),
        ("test-b", load("test-b.json"), 400),
        ("mirror-emitter-room", mirror_emitter_room(), 400),
    ]
}

/// Whether x_j counts as a delta vertex for the validity rule (x0 never does).
fn is_delta(scene: &Scene, x: &[Vertex], j: usize) -> bool {
    j > 0 && x[j].kind == VertexKind::Surface && scene.bsdf(x[j].prim).is_delta()
}

/// `valid[i]` for i in 0..=n: strategy (i, n−i) is of a kind in `set` and neither x(i−1) nor
/// x(i) is a delta vertex; `valid[n]` is false.
fn hand_valid(scene: &Scene, set: StrategySet, x: &[Vertex]) -> Vec<bool> {
    let n = x.len();
    let mut v: Vec<bool> = (0..n)
        .map(|i| {
            set.contains(i, n - i)
                && !is_delta(scene, x, i)
                && !(i >= 1 && is_delta(scene, x, i - 1))
        })
        .collect();
    v.push(false);
    v
}

/// `p_i` for i in 0..n from the light-side and eye-side densities (zero read as 1).
fn hand_pdfs(pl: &[f32], pe: &[f32]) -> Vec<f64> {
    let one = |x: f32| if x == 0.0 { 1.0 } else { x as f64 };
    let n = pl.len();
    (0..n)
        .map(|i| {
            let a: f64 = pl[..i].iter().map(|&x| one(x)).product();
            let b: f64 = pe[i..].iter().map(|&x| one(x)).product();
            a * b
        })
        .collect()
}

/// Everything a hand formula needs about a path.
struct Path<'a> {
    scene: &'a Scene,
    x: &'a [Vertex],
    p: &'a [f64],
}

impl Path<'_> {
    fn n(&self) -> usize {
        self.x.len()
    }
    fn valid(&self, set: StrategySet) -> Vec<bool> {
        hand_valid(self.scene, set, self.x)
    }
    /// `raw[s] / Σ_{valid} raw`, 0 for an invalid s or an empty sum.
    fn share(&self, set: StrategySet, raw: &[f64], s: usize) -> f64 {
        let valid = self.valid(set);
        let sum: f64 = (0..self.n()).filter(|&i| valid[i]).map(|i| raw[i]).sum();
        if !valid[s] || sum == 0.0 {
            0.0
        } else {
            raw[s] / sum
        }
    }
    /// σ of x_j for the specularity scheme (0 at the ends and off surfaces).
    fn sigma(&self, j: usize, n0: f32) -> f64 {
        let v = &self.x[j];
        if j == 0 || j == self.n() - 1 || v.kind != VertexKind::Surface {
            0.0
        } else {
            self.scene.bsdf(v.prim).specularity(n0) as f64
        }
    }
}

/// The expected weight of strategy s, or None where the test cannot decide it robustly (a
/// density ratio within 0.1 % of a threshold of the maximum or cutoff heuristic).
type Formula = fn(&Path, usize) -> Option<f64>;

fn power_formula(path: &Path, s: usize, set: StrategySet, beta: f64) -> Option<f64> {
    let raw: Vec<f64> = path.p.iter().map(|p| p.powf(beta)).collect();
    Some(path.share(set, &raw, s))
}

fn maximum_formula(path: &Path, s: usize) -> Option<f64> {
    let valid = path.valid(StrategySet::ALL);
    let idx: Vec<usize> = (0..path.n()).filter(|&i| valid[i]).collect();
    for &i in &idx {
        for &j in &idx {
            let r = path.p[i] / path.p[j];
            if (r / 1.01 - 1.0).abs() < 1e-3 {
                return None;
            }
        }
    }
    // The first valid strategy, replaced by a later one only if its density exceeds the
    // best so far by more than 1 %: ties go to the smallest s.
    let mut best: Option<usize> = None;
    for &i in &idx {
        if best.is_none_or(|b| path.p[i] > 1.01 * path.p[b]) {
            best = Some(i);
        }
    }
    Some(if best == Some(s) { 1.0 } else { 0.0 })
}

fn cutoff_formula(path: &Path, s: usize, alpha: f64) -> Option<f64> {
    let valid = path.valid(StrategySet::ALL);
    let max = (0..path.n())
        .filter(|&i| valid[i])
        .map(|i| path.p[i])
        .fold(0.0, f64::max);
    let mut raw = vec![0.0; path.n() + 1];
    for i in (0..path.n()).filter(|&i| valid[i]) {
        let r = path.p[i] / max;
        if (r / alpha - 1.0).abs() < 1e-3 {
            return None;
        }
        raw[i] = if r >= alpha { path.p[i] } else { 0.0 };
    }
    Some(path.share(StrategySet::ALL, &raw, s))
}

/// `w(s,t) ∝ (1 − σ(x_s)) Π_{valid i, s<i≤n−2} σ(x_i)` for 1 ≤ s ≤ n−2, and
/// `w(0,n) ∝ Π_{valid i, 1≤i≤n−2} σ(x_i)`.
fn specularity_formula(path: &Path, s: usize, n0: f32) -> Option<f64> {
    let set = StrategySet::NO_LIGHT_TRACING;
    let valid = path.valid(set);
    let n = path.n();
    let tail = |from: usize| -> f64 {
        (from..=n.saturating_sub(2))
            .filter(|&i| i >= 1 && valid[i])
            .map(|i| path.sigma(i, n0))
            .product()
    };
    let mut raw = vec![0.0; n + 1];
    raw[0] = tail(1);
    for (i, r) in raw.iter_mut().enumerate().take(n.saturating_sub(1)).skip(1) {
        *r = (1.0 - path.sigma(i, n0)) * tail(i + 1);
    }
    Some(path.share(set, &raw, s))
}

fn extended_pt_formula(path: &Path, s: usize, w: f64) -> Option<f64> {
    let set = StrategySet::PATH_TRACING;
    let valid = path.valid(set);
    let mut raw = vec![0.0; path.n() + 1];
    raw[0] = if valid[1] { w } else { 1.0 };
    raw[1] = 1.0 - w;
    Some(path.share(set, &raw, s))
}

/// (scheme, its formula). Every scheme of the registry, with parameters away from their
/// defaults where a default would hide a swap (w = 0.3 rather than 0.5).
fn cases() -> Vec<(&'static str, Formula)> {
    vec![
        ("balance", |p, s| power_formula(p, s, StrategySet::ALL, 1.0)),
        ("balance:t1=false", |p, s| {
            power_formula(p, s, StrategySet::NO_LIGHT_TRACING, 1.0)
        }),
        ("power", |p, s| power_formula(p, s, StrategySet::ALL, 2.0)),
        ("power:beta=3.5", |p, s| {
            power_formula(p, s, StrategySet::ALL, 3.5)
        }),
        ("power:beta=2,t1=false", |p, s| {
            power_formula(p, s, StrategySet::NO_LIGHT_TRACING, 2.0)
        }),
        ("pt-mis", |p, s| {
            power_formula(p, s, StrategySet::PATH_TRACING, 2.0)
        }),
        ("pt-mis:beta=1.5", |p, s| {
            power_formula(p, s, StrategySet::PATH_TRACING, 1.5)
        }),
        ("maximum", maximum_formula),
        ("cutoff", |p, s| cutoff_formula(p, s, 0.1)),
        ("cutoff:alpha=0.5", |p, s| cutoff_formula(p, s, 0.5)),
        ("uniform", |p, s| {
            let raw = vec![1.0; p.n() + 1];
            Some(p.share(StrategySet::NO_LIGHT_TRACING, &raw, s))
        }),
        ("specularity", |p, s| specularity_formula(p, s, 10.0)),
        ("specularity:n0=50", |p, s| specularity_formula(p, s, 50.0)),
        ("extended-pt:w=0.3", |p, s| extended_pt_formula(p, s, 0.3)),
        ("extended-pt:w=0", |p, s| extended_pt_formula(p, s, 0.0)),
        ("extended-pt:w=1", |p, s| extended_pt_formula(p, s, 1.0)),
        ("path-tracing", |p, s| {
            let valid = p.valid(StrategySet::PATH_TRACING);
            let mut raw = vec![0.0; p.n() + 1];
            raw[0] = if valid[1] { 0.0 } else { 1.0 };
            raw[1] = 1.0;
            Some(p.share(StrategySet::PATH_TRACING, &raw, s))
        }),
        ("hit-only", |p, s| {
            let set = StrategySet {
                next_event: false,
                ..StrategySet::PATH_TRACING
            };
            let mut raw = vec![0.0; p.n() + 1];
            raw[0] = 1.0;
            Some(p.share(set, &raw, s))
        }),
        ("light-tracing", |p, s| {
            let set = StrategySet {
                emitter_hits: true,
                next_event: false,
                connections: false,
                light_tracing: true,
            };
            let valid = p.valid(set);
            let lt = p.n() - 1;
            let mut raw = vec![0.0; p.n() + 1];
            raw[lt] = 1.0;
            raw[0] = if valid[lt] { 0.0 } else { 1.0 };
            Some(p.share(set, &raw, s))
        }),
    ]
}

/// Every scheme's weight of every split of every path equals its formula (to 1e-4; the
/// framework recomputes the joining's four densities from the vertices in f32), and so do the
/// O(1) running-sum weights of the power family. Also checks that at least one path of each
/// scene had a delta vertex where one was expected and that the comparisons were not all
/// skipped.
#[test]
fn every_scheme_weighs_every_split_by_its_formula() {
    let mut sc = WeightScratch::default();
    let mut fast = WeightScratch::default();
    let mut sums = PowerSums::default();
    for (scene_name, scene, count) in scenes() {
        let paths = random_paths(&scene, count, 23);
        let delta_x0 = paths
            .iter()
            .filter(|(x, _)| scene.bsdf(x[0].prim).is_delta())
            .count();
        let delta_inner = paths
            .iter()
            .filter(|(x, _)| (1..x.len()).any(|j| is_delta(&scene, x, j)))
            .count();
        if scene_name == "mirror-emitter-room" {
            assert!(
                delta_x0 > 10,
                "{scene_name}: {delta_x0} paths from the mirror emitter"
            );
        }
        if scene_name != "furnace" {
            assert!(
                delta_inner > 20,
                "{scene_name}: {delta_inner} paths with delta vertices"
            );
        }
        for (spec, formula) in cases() {
            let scheme = parse_scheme(spec).unwrap();
            let (mut compared, mut nonzero, mut skipped) = (0, 0, 0);
            for (k, (x, _)) in paths.iter().enumerate() {
                let (pl, pe) = densities(&scene, x);
                let p = hand_pdfs(&pl, &pe);
                let path = Path {
                    scene: &scene,
                    x,
                    p: &p,
                };
                let n = x.len();
                let valid = hand_valid(&scene, scheme.strategies(), x);
                for s in 0..n {
                    let (light, eye) = split(x, &pl, &pe, s);
                    // The generic framework (its validity is checked), and what the
                    // estimator uses (O(1) for some schemes), which must agree.
                    let w = weight_in(&scene, scheme.as_ref(), &light, &eye, None, &mut sc);
                    let used = weight(&scene, scheme.as_ref(), &light, &eye, &mut fast);
                    assert!(
                        (used - w).abs() <= 1e-12,
                        "{scene_name} {spec} path {k} (s,t) = ({s},{}): generic {w}, used {used}",
                        n - s
                    );
                    assert_eq!(
                        sc.valid,
                        valid,
                        "{scene_name} {spec} path {k} (s,t) = ({s},{}): validity",
                        n - s
                    );
                    let Some(want) = formula(&path, s) else {
                        skipped += 1;
                        continue;
                    };
                    assert!(
                        (w - want).abs() <= 1e-4,
                        "{scene_name} {spec} path {k} ({n} vertices, valid {valid:?}, p {p:?}) \
                         (s,t) = ({s},{}): weight {w}, by hand {want}",
                        n - s
                    );
                    if let Some(beta) = scheme.power_exponent() {
                        sums.prepare(scheme.strategies(), beta, &light, &eye);
                        let f = power_weight(
                            &scene,
                            scheme.strategies(),
                            beta,
                            &light,
                            &eye,
                            &sums,
                            &mut fast,
                        );
                        assert!(
                            (f - want).abs() <= 1e-4,
                            "{scene_name} {spec} path {k} (s,t) = ({s},{}): running sums {f}, \
                             by hand {want}",
                            n - s
                        );
                    }
                    compared += 1;
                    nonzero += usize::from(want > 0.0);
                }
            }
            eprintln!(
                "{scene_name} {spec}: {compared} compared, {nonzero} non-zero, {skipped} skipped"
            );
            assert!(
                skipped * 20 < compared && nonzero * 4 >= paths.len(),
                "{scene_name} {spec}: {compared} compared, {nonzero} non-zero, {skipped} skipped"
            );
        }
    }
}

/// Hand-sized cases of the maximum heuristic's tie rule and of balance against power on one
/// path of the furnace, where the cosine-sampled densities of a sphere's interior tie: every
/// strategy of the ALL set has the same density up to rounding, so balance gives each of the
/// k valid strategies 1/k, power 1/k too, and maximum all weight to s = 0 (ties go to the
/// smallest s; a rule that let the last tie win, or compared without the 1 % slack, would move
/// it).
#[test]
fn ties_in_the_furnace() {
    let scene = load("furnace.json");
    let mut sc = WeightScratch::default();
    let mut checked = 0;
    for (x, _) in random_paths(&scene, 50, 3) {
        let n = x.len();
        if n < 4 {
            continue;
        }
        let (pl, pe) = densities(&scene, &x);
        let p = hand_pdfs(&pl, &pe);
        // The camera's density differs from the sphere's: only strategies that share it tie.
        // Inside the sphere, p_i for 0 ≤ i ≤ n−2 all contain the camera's pe[n−2] and tie.
        let inner = &p[..n - 1];
        let spread = inner.iter().cloned().fold(0.0, f64::max)
            / inner.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(
            spread < 1.0 + 1e-3,
            "path of {n}: densities {p:?} do not tie"
        );
        let maximum = parse_scheme("maximum:t1=false").unwrap();
        let balance = parse_scheme("balance:t1=false").unwrap();
        let power = parse_scheme("power:t1=false").unwrap();
        for s in 0..n {
            let (light, eye) = split(&x, &pl, &pe, s);
            let wm = weight(&scene, maximum.as_ref(), &light, &eye, &mut sc);
            assert_eq!(wm, if s == 0 { 1.0 } else { 0.0 }, "maximum, n {n}, s {s}");
            let k = (n - 1) as f64; // strategies 0..=n−2 are valid, light tracing is not in the set
            let wb = weight(&scene, balance.as_ref(), &light, &eye, &mut sc);
            let wp = weight(&scene, power.as_ref(), &light, &eye, &mut sc);
            let want = if s < n - 1 { 1.0 / k } else { 0.0 };
            assert!((wb - want).abs() < 1e-4, "balance, n {n}, s {s}: {wb}");
            assert!((wp - want).abs() < 1e-4, "power, n {n}, s {s}: {wp}");
        }
        checked += 1;
    }
    assert!(checked >= 10, "{checked} paths of four or more vertices");
}

/// A scheme that checks what `PathView` tells it against the path the test built: `n`, `s`,
/// `t(i)`, every vertex, the BSDFs of the surface vertices (none at the two ends), the validity
/// and, if it asks for densities, the density ratios `p_i / p_s` (the test's own).
struct Probe {
    x: Vec<Vertex>,
    valid: Vec<bool>,
    rel: Vec<f64>,
    pdfs: bool,
    calls: AtomicUsize,
}

impl WeightScheme for Probe {
    fn name(&self) -> String {
        "probe".into()
    }
    fn strategies(&self) -> StrategySet {
        StrategySet::ALL
    }
    fn needs_pdfs(&self) -> bool {
        self.pdfs
    }
    fn raw_weights(&self, path: &PathView, raw: &mut [f64]) {
        let n = self.x.len();
        assert_eq!(path.n, n);
        assert_eq!(path.valid, &self.valid[..]);
        for i in 0..=n {
            assert_eq!(path.t(i), n - i, "t({i}) with n = {n}");
        }
        for j in 0..n {
            assert_eq!(path.vertex(j).p, self.x[j].p, "vertex {j}");
            let v = &self.x[j];
            let bsdf = path.bsdf(j);
            if j == 0 || j == n - 1 {
                assert!(bsdf.is_none(), "an end vertex has a BSDF");
            } else {
                assert_eq!(bsdf.is_some(), v.kind == VertexKind::Surface, "BSDF at {j}");
            }
        }
        match path.rel_pdf {
            None => assert!(!self.pdfs, "densities asked for but not given"),
            Some(rel) => {
                assert!(self.pdfs, "densities given unasked");
                assert_eq!(rel[path.s], 1.0);
                for (i, (&r, &p)) in rel.iter().zip(&self.rel).enumerate().take(n) {
                    let want = p / self.rel[path.s];
                    assert!(
                        (r - want).abs() <= 1e-4 * want,
                        "rel[{i}] with s = {}: {r} vs {want}",
                        path.s
                    );
                }
            }
        }
        self.calls.fetch_add(1, Ordering::Relaxed);
        raw.fill(1.0);
    }
}

/// `PathView`'s accessors against the path the test built, for every split, with and without
/// densities; on emitter-hit splits the emitter end is a surface vertex, as the renderer makes
/// it, and still has no BSDF for the schemes (it is x0, the light end).
#[test]
fn path_view_reports_the_path() {
    let scene = load("test-b.json");
    let mut sc = WeightScratch::default();
    let mut with_bsdf = 0;
    for (k, (x, _)) in random_paths(&scene, 200, 31).into_iter().enumerate() {
        let (pl, pe) = densities(&scene, &x);
        for pdfs in [false, true] {
            let probe = Probe {
                valid: hand_valid(&scene, StrategySet::ALL, &x),
                rel: hand_pdfs(&pl, &pe),
                x: x.clone(),
                pdfs,
                calls: AtomicUsize::new(0),
            };
            for s in 0..x.len() {
                let (light, mut eye) = split(&x, &pl, &pe, s);
                if s == 0 {
                    // As the renderer has it: the eye subpath ends on a surface that emits.
                    eye.last_mut().unwrap().kind = VertexKind::Surface;
                }
                weight(&scene, &probe, &light, &eye, &mut sc);
            }
            let valid = probe.valid.iter().filter(|v| **v).count();
            assert_eq!(
                probe.calls.load(Ordering::Relaxed),
                valid,
                "path {k}: raw_weights is called once per valid split"
            );
        }
        with_bsdf += usize::from((1..x.len() - 1).any(|j| x[j].kind == VertexKind::Surface));
    }
    assert!(
        with_bsdf > 100,
        "{with_bsdf} paths with inner surface vertices"
    );
}

/// Where a walk guided by `scheme` must stop: the first prefix of the unguided walk (same
/// random numbers) for which `extends(prefix)` is false, else its end.
fn guided_len(full: &[Vertex], max: usize, extends: &dyn Fn(&[Vertex]) -> bool) -> usize {
    for m in 2..full.len() {
        if m < max && !extends(&full[..m]) {
            return m;
        }
    }
    full.len()
}

/// Walks guided by each scheme are prefixes of the unguided walks with the same random
/// numbers, and end exactly where the scheme's `extends_eye` rule, written out here, says:
/// light tracing at z1 unless z1 is a delta surface; specularity once the mass Π σ over the
/// eye vertices whose strategies can sample longer paths is zero; every other scheme never
/// (the default `extends_eye` and `extends_light` are `true`).
#[test]
fn walks_stop_where_the_scheme_says() {
    let limits = WalkLimits {
        max_vertices: 10,
        roulette: true,
        roulette_after: 0,
        densities: true,
    };
    for (scene_name, scene) in [
        ("test-b", load("test-b.json")),
        ("mirror-emitter-room", mirror_emitter_room()),
        ("cornell-box", load("cornell-box.json")),
    ] {
        let delta = |v: &Vertex| v.kind == VertexKind::Surface && scene.bsdf(v.prim).is_delta();
        let sigma = |v: &Vertex, n0: f32| {
            if v.kind == VertexKind::Surface {
                scene.bsdf(v.prim).specularity(n0) as f64
            } else {
                0.0
            }
        };
        let lt = |e: &[Vertex]| e.len() < 2 || delta(&e[1]);
        let spec = |e: &[Vertex], n0: f32| {
            let m = e.len() - 1;
            let mut mass = 1.0;
            for k in 1..=m {
                let next_delta = if k < m {
                    delta(&e[k + 1])
                } else {
                    scene.has_delta_material
                };
                if !delta(&e[k]) && !next_delta {
                    mass *= sigma(&e[k], n0);
                }
            }
            mass > 0.0
        };
        type Rule<'a> = Box<dyn Fn(&[Vertex]) -> bool + 'a>;
        let rules: Vec<(&str, Rule)> = vec![
            ("light-tracing", Box::new(lt)),
            ("specularity", Box::new(|e: &[Vertex]| spec(e, 10.0))),
            ("specularity:n0=0.5", Box::new(|e: &[Vertex]| spec(e, 0.5))),
            ("balance", Box::new(|_: &[Vertex]| true)),
            ("path-tracing", Box::new(|_: &[Vertex]| true)),
            ("uniform", Box::new(|_: &[Vertex]| true)),
        ];
        let (mut full, mut guided) = (Vec::new(), Vec::new());
        let (mut lfull, mut lguided) = (Vec::new(), Vec::new());
        let mut counts = RayCounts::default();
        let (w, h) = (scene.camera.width, scene.camera.height);
        for (spec_name, rule) in &rules {
            let scheme = parse_scheme(spec_name).unwrap();
            let (mut shorter, mut longer_than_two) = (0, 0);
            for k in 0..300u32 {
                let pixel = (k * 7919) % (w * h);
                let raster = glam::Vec2::new((pixel % w) as f32 + 0.5, (pixel / w) as f32 + 0.5);
                let stream =
                    |s: Stream| SampleStream::new(SamplerKind::Independent, 17, pixel, k, s);
                eye_subpath(
                    &scene,
                    raster,
                    &mut stream(Stream::Eye),
                    limits,
                    None,
                    &mut full,
                    &mut counts,
                    None,
                );
                eye_subpath(
                    &scene,
                    raster,
                    &mut stream(Stream::Eye),
                    limits,
                    Some(scheme.as_ref()),
                    &mut guided,
                    &mut counts,
                    None,
                );
                let want = guided_len(&full, limits.max_vertices, rule.as_ref());
                assert_eq!(
                    guided.len(),
                    want,
                    "{scene_name} {spec_name} sample {k}: guided eye walk of {} vertices, \
                     unguided {}",
                    guided.len(),
                    full.len()
                );
                for (a, b) in guided.iter().zip(&full) {
                    assert_eq!(a.p, b.p, "{scene_name} {spec_name}: not a prefix");
                }
                shorter += usize::from(guided.len() < full.len());
                longer_than_two += usize::from(guided.len() > 2);
                // Every shipped scheme extends light subpaths as far as the walk goes.
                light_subpath(
                    &scene,
                    &mut stream(Stream::Light),
                    limits,
                    None,
                    &mut lfull,
                    &mut counts,
                );
                light_subpath(
                    &scene,
                    &mut stream(Stream::Light),
                    limits,
                    Some(scheme.as_ref()),
                    &mut lguided,
                    &mut counts,
                );
                assert_eq!(
                    lguided.len(),
                    lfull.len(),
                    "{scene_name} {spec_name}: light walk"
                );
            }
            let cuts = !matches!(*spec_name, "balance" | "path-tracing" | "uniform");
            if cuts {
                assert!(
                    shorter > 10,
                    "{scene_name} {spec_name}: only {shorter} walks cut short"
                );
            }
            if *spec_name == "light-tracing" && scene_name != "cornell-box" {
                assert!(
                    longer_than_two > 5,
                    "{scene_name}: no walk went on past a delta z1"
                );
            }
        }
    }
}

/// A scheme that checks what `SubpathView` tells it while the walks ask whether to go on:
/// its length, vertices, BSDFs (surface vertices only) and whether the next vertex may be
/// delta (the scene has a mirror or glass).
struct ViewProbe<'a> {
    scene: &'a Scene,
    calls: AtomicUsize,
}

impl ViewProbe<'_> {
    fn check(&self, view: &transport::weights::SubpathView, first: VertexKind) -> bool {
        let v = view.vertices;
        assert!(view.len() == v.len() && view.len() >= 2 && !view.is_empty());
        assert_eq!(v[0].kind, first);
        for (j, x) in v.iter().enumerate() {
            assert_eq!(view.vertex(j).p, x.p);
            match x.kind {
                VertexKind::Surface => {
                    assert_eq!(view.bsdf(j), Some(self.scene.bsdf(x.prim)), "vertex {j}")
                }
                _ => assert!(view.bsdf(j).is_none(), "vertex {j} of kind {:?}", x.kind),
            }
        }
        assert_eq!(view.next_may_be_delta(), self.scene.has_delta_material);
        self.calls.fetch_add(1, Ordering::Relaxed);
        true
    }
}

impl WeightScheme for ViewProbe<'_> {
    fn name(&self) -> String {
        "view-probe".into()
    }
    fn strategies(&self) -> StrategySet {
        StrategySet::ALL
    }
    fn raw_weights(&self, _: &PathView, raw: &mut [f64]) {
        raw.fill(1.0);
    }
    fn extends_eye(&self, eye: &transport::weights::SubpathView) -> bool {
        self.check(eye, VertexKind::Camera)
    }
    fn extends_light(&self, light: &transport::weights::SubpathView) -> bool {
        self.check(light, VertexKind::Light)
    }
}

#[test]
fn subpath_view_reports_the_subpath() {
    let limits = WalkLimits {
        max_vertices: 8,
        roulette: true,
        roulette_after: 0,
        densities: false,
    };
    for scene in [load("test-b.json"), load("cornell-box.json")] {
        let probe = ViewProbe {
            scene: &scene,
            calls: AtomicUsize::new(0),
        };
        let mut path = Vec::new();
        let mut counts = RayCounts::default();
        for k in 0..200u32 {
            let raster = glam::Vec2::new((k % 16) as f32 * 4.0 + 0.5, (k / 16) as f32 * 4.0 + 0.5);
            let mut es = SampleStream::new(SamplerKind::Independent, 2, k, k, Stream::Eye);
            eye_subpath(
                &scene,
                raster,
                &mut es,
                limits,
                Some(&probe),
                &mut path,
                &mut counts,
                None,
            );
            let mut ls = SampleStream::new(SamplerKind::Independent, 2, k, k, Stream::Light);
            light_subpath(
                &scene,
                &mut ls,
                limits,
                Some(&probe),
                &mut path,
                &mut counts,
            );
        }
        assert!(probe.calls.load(Ordering::Relaxed) > 200);
    }
}

/// The O(1) power weights count an overflow and give weight 0 (never NaN) where a density
/// ratio raised to β is infinite: here a light vertex whose recorded forward density is 10⁻³⁰
/// under the power heuristic with β = 100. The generic weights scale by the largest density
/// first and stay finite.
#[test]
fn power_weight_counts_overflow() {
    let scene = load("cornell-box.json");
    let scheme = parse_scheme("power:beta=100").unwrap();
    let set = scheme.strategies();
    let (x, _) = random_paths(&scene, 400, 13)
        .into_iter()
        .find(|(x, _)| x.len() >= 4)
        .expect("a path of four vertices");
    let (pl, pe) = densities(&scene, &x);
    let (mut light, eye) = split(&x, &pl, &pe, 2);
    light[0].pdf_fwd = 1e-30;
    let mut sums = PowerSums::default();
    sums.prepare(set, 100.0, &light, &eye);
    let mut sc = WeightScratch::default();
    let w = power_weight(&scene, set, 100.0, &light, &eye, &sums, &mut sc);
    assert_eq!(
        (w, sc.overflow),
        (0.0, 1),
        "power weight {w}, {} overflows",
        sc.overflow
    );
    let mut generic = WeightScratch::default();
    let g = weight(&scene, scheme.as_ref(), &light, &eye, &mut generic);
    assert!(
        g.is_finite() && g < 1e-6 && generic.overflow == 0,
        "generic weight {g}"
    );
    // Unchanged densities and β = 2: no overflow.
    let (light, eye) = split(&x, &pl, &pe, 2);
    sums.prepare(set, 2.0, &light, &eye);
    let w = power_weight(&scene, set, 2.0, &light, &eye, &sums, &mut sc);
    assert!(
        w > 0.0 && w <= 1.0 && sc.overflow == 1,
        "{w}, {}",
        sc.overflow
    );
}

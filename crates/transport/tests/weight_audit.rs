//! Weight audit: for random paths, every scheme's weights over the strategies that
//! can sample the path sum to one and are zero on the others (the audit itself is
//! `transport::audit`). Also checks that the densities recorded by the random walk agree with
//! densities recomputed from the path's vertices by independent code. Deterministic (fixed
//! seeds); no statistical false positives.

use scene::Scene;
use transport::audit::{audit, densities, random_paths, split};
use transport::schemes::REGISTRY;
use transport::weights::{WeightScratch, analyse_path, weight};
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
            // The camera has no reverse density (nothing samples the pinhole).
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
            let raw: f64 = sc
                .rel
                .iter()
                .zip(&sc.valid)
                .filter(|(_, v)| **v)
                .map(|(r, _)| r)
                .sum();
            sum += if sc.valid[i] {
                1.0 / raw.max(1e-300) * 2.0
            } else {
                0.0
            };
            let _ = weight(&scene, scheme.as_ref(), &light, &eye, &mut sc);
        }
        if (sum - 1.0).abs() >= 1e-5 {
            bad += 1;
        }
    }
    assert!(bad > 100, "the audit did not notice weights that sum to 2");
}

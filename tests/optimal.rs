//! Optimal MIS (`optimal`, the direct estimator) in the renderer is consistent: at 64 spp the
//! mean over 16 independent seeds equals the furnace's exact radiance 5 and the Cornell box's
//! balance estimate (16 seeds of `balance:t1=false`, the same strategies), also in a room where
//! most connections are occluded. It is a ratio estimator, biased at finite sample counts
//! (measured in docs/results.md: about 2 % at 4 spp on the Cornell box, 0.1 % at 64), so the
//! tests allow a bias of 0.5 % (0.1 % at 512 spp) on top of the statistical error. Three z/Welch
//! tests at |t| < 4.5: false-positive rate below 10⁻⁴.

mod common;
use common::*;

fn seed_means(scene: &scene::Scene, scheme: &str, spp: u32, seeds: u64) -> Vec<f64> {
    let scheme = transport::parse_scheme(scheme).unwrap();
    (0..seeds)
        .map(|seed| {
            let mut r = transport::Render::new(scene, scheme.as_ref(), independent(seed));
            for _ in 0..spp {
                r.pass();
            }
            assert_eq!(r.lost.total(), 0, "{:?}", r.lost);
            let img = r.image();
            img.iter()
                .map(|p| (p.x + p.y + p.z) as f64 / 3.0)
                .sum::<f64>()
                / img.len() as f64
        })
        .collect()
}

#[test]
fn optimal_mis_converges_to_the_exact_furnace_radiance() {
    let scene = scene_at("furnace.json", 8, 8);
    let xs = seed_means(&scene, "optimal", 64, 16);
    let (m, se) = mean_se(&xs);
    eprintln!("furnace, optimal, 64 spp: {m:.5} ± {se:.5} (exact 5)");
    assert!((m - 5.0).abs() < 4.5 * se + 0.005 * 5.0, "{m} ± {se}");
    assert!(se < 0.01, "too noisy to say: {se}");
}

#[test]
fn optimal_mis_agrees_with_balance_on_the_cornell_box() {
    let scene = scene_at("cornell-box.json", 12, 12);
    let opt = seed_means(&scene, "optimal", 64, 16);
    let bal = seed_means(&scene, "balance:t1=false", 64, 16);
    let ((mo, so), (mb, sb)) = (mean_se(&opt), mean_se(&bal));
    eprintln!("cornell 12², 64 spp: optimal {mo:.5} ± {so:.5}, balance {mb:.5} ± {sb:.5}");
    let tol = 4.5 * so.hypot(sb) + 0.005 * mb;
    assert!(
        (mo - mb).abs() < tol,
        "optimal {mo} vs balance {mb} (tolerance {tol})"
    );
}

/// Test-b's lights face their walls from 0.2 m, so most connections to them from the room are
/// occluded by the lights' own backs: a scene where getting the densities of paths that carry
/// nothing wrong biases the direct estimate by percent (occluded connections read as paths
/// other strategies could sample gave +2 % at any sample count). All-Lambert, black lights.
#[test]
fn optimal_mis_agrees_with_balance_where_most_connections_are_occluded() {
    let scene = scene_edited("test-b.json", |v| {
        v["camera"]["width"] = 8.into();
        v["camera"]["height"] = 8.into();
        v["materials"]["light"] = serde_json::json!({"type": "lambert", "albedo": [0, 0, 0]});
        v["materials"]["grey"] = serde_json::json!({"type": "lambert", "albedo": [0.5, 0.5, 0.5]});
        v["materials"]["glass"] = v["materials"]["grey"].clone();
        v["materials"]["mirror"] = v["materials"]["grey"].clone();
        for s in v["shapes"].as_array_mut().unwrap() {
            if s["type"] == "obj" {
                s["material"] = "grey".into();
            }
        }
    });
    let opt = seed_means(&scene, "optimal", 512, 16);
    let bal = seed_means(&scene, "balance:t1=false", 512, 16);
    let ((mo, so), (mb, sb)) = (mean_se(&opt), mean_se(&bal));
    eprintln!("occluded test-b 8², 512 spp: optimal {mo:.6} ± {so:.6}, balance {mb:.6} ± {sb:.6}");
    // At 512 spp the ratio estimator's own bias is below 0.1 % here.
    let tol = 4.5 * so.hypot(sb) + 0.001 * mb;
    assert!(
        (mo - mb).abs() < tol,
        "optimal {mo} vs balance {mb} (tolerance {tol})"
    );
    assert!(
        tol < 0.015 * mb,
        "too noisy to see a 2 % bias: {tol} of {mb}"
    );
}

//! Template for checking a new weight scheme: copy this file to `tests/my_scheme.rs`, set
//! `SCHEME` to your scheme string, and run `cargo test --test my_scheme`. It runs the weight
//! audit (weights over the strategies that can sample a path sum to one, zero elsewhere) on
//! random paths of the Cornell box and of test-b (glossy, glass, mirror), and the unbiasedness
//! test: the scheme's image of the Cornell box (24×24) against balance BDPT, per channel and
//! per block of a 4×4 grid, Welch t-tests at family-wise level 0.001 (Šidák): a correct scheme
//! fails by chance with probability at most 0.1 %. As shipped it checks the worked example of
//! the README, `cutoff`.

mod common;
use common::*;

const SCHEME: &str = "cutoff:alpha=0.1";

#[test]
fn scheme_passes_the_weight_audit() {
    let scheme = transport::parse_scheme(SCHEME).unwrap();
    for name in ["cornell-box.json", "test-b.json"] {
        let scene = scene::load(&scene_path(name)).unwrap();
        let report = transport::audit::audit(&scene, scheme.as_ref(), 5_000, 1)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        eprintln!(
            "{name}: {} paths audited, worst |Σw − 1| = {:e}",
            report.paths, report.worst
        );
    }
}

#[test]
fn scheme_is_unbiased() {
    let scene = scene_at("cornell-box.json", 24, 24);
    let scheme = transport::parse_scheme(SCHEME).unwrap();
    let balance = transport::parse_scheme("balance").unwrap();
    let reference = render_passes(&scene, balance.as_ref(), 1000, 1000, 4);
    let stats = render_passes(&scene, scheme.as_ref(), 400, 1, 4);
    let tests = 3 * (1 + 16);
    let level = sidak(1e-3, tests);
    for c in 0..3 {
        let p = welch_p(&column(&stats.channel, c), &column(&reference.channel, c));
        assert!(
            p > level,
            "channel {c}: the image mean differs from balance (p = {p:e})"
        );
        for b in 0..16 {
            let xs: Vec<f64> = stats.block.iter().map(|r| r[b][c]).collect();
            let ys: Vec<f64> = reference.block.iter().map(|r| r[b][c]).collect();
            let p = welch_p(&xs, &ys);
            assert!(
                p > level,
                "block {b} channel {c}: differs from balance (p = {p:e})"
            );
        }
    }
}

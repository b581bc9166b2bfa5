//! Negative controls of the unbiasedness test: estimators wrong by 2 % in one kind of strategy
//! must be rejected by the tests that prove unbiasedness, and the same harness with nothing
//! changed must pass. Light tracing with its (s,1) contributions × 1.02, on the Cornell box,
//! against a balance reference with the Welch t-tests of `tests/unbiased.rs` (image means per
//! channel and a 4×4 grid of blocks); hit-only with 2 % of its (0,t) contributions dropped, in
//! the furnace against its exact radiance with the t-test of `tests/furnace.rs`. The changes
//! are made to the per-strategy films of a render (`RenderSettings::strategy_images`), so they
//! are exactly these and nothing else; path lengths are capped at 12 segments so that every
//! contribution is in a strategy film. Family-wise level 0.001 for each comparison that must
//! pass (Šidák over its 51 or 3 tests): false-positive rate ≤ 0.2 % for the file.

mod common;
use common::*;
use transport::{RenderSettings, SamplerKind, Strategy};

const BLOCKS: u32 = 4;
const DEPTH: usize = 12;

fn settings(seed: u64, strategies: bool) -> RenderSettings {
    RenderSettings {
        seed,
        max_depth: DEPTH as i32,
        sampler: SamplerKind::Independent,
        russian_roulette: true,
        roulette_depth: 1,
        strategy_images: strategies.then_some(DEPTH),
        planned_spp: None,
    }
}

/// Per-pass statistics of a render whose strategy (s,t) contributions are multiplied by
/// `factor(s,t)`.
fn modified(
    scene: &scene::Scene,
    scheme: &str,
    passes: u32,
    seed: u64,
    factor: impl Fn(Strategy) -> f64,
) -> PassStats {
    let scheme = transport::parse_scheme(scheme).unwrap();
    render_passes_by(
        scene,
        scheme.as_ref(),
        passes,
        BLOCKS,
        settings(seed, true),
        |r, now| {
            now.fill([0.0; 3]);
            for (st, img) in &r.strategies.as_ref().unwrap().weighted {
                let k = factor(*st);
                for (acc, p) in now.iter_mut().zip(img) {
                    for c in 0..3 {
                        acc[c] += k * p[c];
                    }
                }
            }
        },
    )
}

/// How many of the 51 tests (channel and block means) reject at `level`.
fn compare(name: &str, a: &PassStats, b: &PassStats, level: f64) -> usize {
    let (rejected, min_p) = welch_rejections(name, a, b, level, true);
    eprintln!("{name}: smallest p = {min_p:.3e}, {rejected} of 51 tests rejected");
    rejected
}

#[test]
fn estimators_two_percent_wrong_are_rejected() {
    let scene = scene_at("cornell-box.json", 24, 24);
    let balance = transport::parse_scheme("balance").unwrap();
    let reference = render_passes_with(
        &scene,
        balance.as_ref(),
        1500,
        BLOCKS,
        settings(1000, false),
    );
    let level = sidak(1e-3, 3 * (1 + (BLOCKS * BLOCKS) as usize));
    // The harness itself is unbiased: light tracing through the strategy films passes.
    let same = modified(&scene, "light-tracing", 600, 1, |_| 1.0);
    assert_eq!(same.lost, transport::Lost::default());
    let rejected = compare("light-tracing, unchanged", &same, &reference, level);
    assert_eq!(rejected, 0, "the unchanged estimator was rejected");
    // (s,1) contributions × 1.02.
    let more = modified(&scene, "light-tracing", 600, 1, |st| {
        if st.t == 1 { 1.02 } else { 1.0 }
    });
    let rejected = compare("light-tracing, (s,1) × 1.02", &more, &reference, level);
    assert!(rejected > 0, "light tracing 2 % too bright passed");
    // 2 % of (0,t) dropped, where emitter hits carry the image: `hit-only` in the furnace
    // (radiance Σ_{k<12} 0.8^k = 5(1 − 0.8¹²) at 12 segments), t-tests against the exact value.
    let furnace = scene_at("furnace.json", 16, 16);
    let exact = 5.0 * (1.0 - 0.8f64.powi(DEPTH as i32));
    let furnace_level = sidak(1e-3, 3);
    for (k, must_pass) in [(1.0, true), (0.98, false)] {
        let stats = modified(&furnace, "hit-only", 100, 3, |st| {
            if st.s == 0 { k } else { 1.0 }
        });
        let p = (0..3)
            .map(|c| t_p(&column(&stats.channel, c), exact))
            .fold(1.0f64, f64::min);
        let (m, se) = mean_se(&column(&stats.channel, 0));
        eprintln!(
            "hit-only in the furnace, (0,t) × {k}: {m:.5} ± {se:.5} vs {exact:.5}, p = {p:.3e}"
        );
        assert_eq!(
            p > furnace_level,
            must_pass,
            "hit-only with (0,t) × {k}: p = {p:e}"
        );
    }
}

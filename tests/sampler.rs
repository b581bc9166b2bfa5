//! The default sampler (padded Owen-scrambled Sobol). Every dimension is stratified: over the
//! 256 samples of a pixel, each of the four dimensions of each of a stream's first eight sets
//! (a bounce's numbers) puts exactly one point into each of 256 equal intervals, and each of
//! the two pairs of a set exactly one into each cell of a 16×16 grid, for every pixel and
//! stream tried, where independent numbers leave about a third of the cells empty; pairs of
//! different sets are not aligned with each other (padding: their joint 16×16 grid has empty
//! cells, as for independent pairs). And it is unbiased: the mean over
//! independent scrambles (seeds) of Sobol-sampled path-tracing and balance renders of the
//! Cornell box equals an independent-sampler render of many passes (Welch t-tests per channel
//! and 4×4 block, family-wise level 0.001 with Šidák over 2 × 51 tests: false-positive rate
//! ≤ 0.1 %; the stratification checks are deterministic).

mod common;
use common::*;
use transport::RenderSettings;
use transport::SamplerKind;
use transport::sampler::{SampleStream, Stream};

/// Set `set` (four dimensions, as one bounce takes them) of 256 samples of one pixel.
fn nth_set(kind: SamplerKind, seed: u64, pixel: u32, stream: Stream, set: usize) -> Vec<[f32; 4]> {
    (0..256)
        .map(|i| {
            let mut s = SampleStream::new(kind, seed, pixel, i, stream);
            for _ in 0..set {
                s.next_1d();
                s.align();
            }
            [s.next_1d(), s.next_1d(), s.next_1d(), s.next_1d()]
        })
        .collect()
}

/// Cells of a `k`×`k` grid over the pairs (`a[i][da]`, `b[i][db]`) that hold no point.
fn empty_cells(a: &[[f32; 4]], da: usize, b: &[[f32; 4]], db: usize, k: usize) -> usize {
    let mut count = vec![0; k * k];
    for (p, q) in a.iter().zip(b) {
        let (x, y) = ((p[da] * k as f32) as usize, (q[db] * k as f32) as usize);
        count[y.min(k - 1) * k + x.min(k - 1)] += 1;
    }
    count.iter().filter(|&&c| c == 0).count()
}

#[test]
fn every_dimension_is_stratified() {
    for (seed, pixel) in [(0u64, 0u32), (7, 1234), (123456789, 65535)] {
        for stream in [Stream::Eye, Stream::Light, Stream::NextEvent] {
            let sets: Vec<_> = (0..8)
                .map(|k| nth_set(SamplerKind::Sobol, seed, pixel, stream, k))
                .collect();
            for (k, pts) in sets.iter().enumerate() {
                for d in 0..4 {
                    let mut bins = [0u32; 256];
                    for p in pts {
                        bins[((p[d] * 256.0) as usize).min(255)] += 1;
                    }
                    assert!(
                        bins.iter().all(|&b| b == 1),
                        "seed {seed} pixel {pixel} {stream:?} set {k} dim {d}: not one point per 1/256"
                    );
                }
                for pair in [0, 2] {
                    assert_eq!(
                        empty_cells(pts, pair, pts, pair + 1, 16),
                        0,
                        "{stream:?} set {k} dims {pair},{}: the 16×16 grid has empty cells",
                        pair + 1
                    );
                }
            }
            // Padding: pairs across sets and within a set are decorrelated, not one net.
            for (a, da, b, db) in [(0, 0, 1, 0), (1, 1, 2, 0), (3, 0, 3, 2)] {
                let empty = empty_cells(&sets[a], da, &sets[b], db, 16);
                assert!(
                    empty > 50,
                    "{stream:?}: set {a} dim {da} and set {b} dim {db} are aligned ({empty} empty cells)"
                );
            }
        }
    }
    // Independent numbers: about 256·e⁻¹ ≈ 94 of 256 cells stay empty.
    let pts = nth_set(SamplerKind::Independent, 7, 1234, Stream::Eye, 0);
    let empty = empty_cells(&pts, 0, &pts, 1, 16);
    assert!(
        empty > 50,
        "independent numbers look stratified: {empty} empty cells"
    );
}

#[test]
fn sobol_renders_are_unbiased_over_scrambles() {
    let scene = scene_at("cornell-box.json", 16, 16);
    let level = sidak(1e-3, 2 * 3 * 17);
    for (name, seeds, reference_passes) in [("path-tracing", 60, 3000), ("balance", 40, 1500)] {
        let scheme = transport::parse_scheme(name).unwrap();
        let reference = render_passes(&scene, scheme.as_ref(), reference_passes, 77, 4);
        // One sample of the Sobol estimator per seed: the mean of 16 passes.
        let mut channel = Vec::new();
        let mut block = Vec::new();
        for seed in 0..seeds {
            let settings = RenderSettings {
                seed: 1000 + seed,
                sampler: SamplerKind::Sobol,
                ..independent(0)
            };
            let s = render_passes_with(&scene, scheme.as_ref(), 16, 4, settings);
            assert_eq!(s.lost, transport::Lost::default());
            let mean = |rows: &[[f64; 3]]| {
                [0, 1, 2].map(|c| rows.iter().map(|r| r[c]).sum::<f64>() / rows.len() as f64)
            };
            channel.push(mean(&s.channel));
            block.push(
                (0..16)
                    .map(|b| mean(&s.block.iter().map(|r| r[b]).collect::<Vec<_>>()))
                    .collect::<Vec<_>>(),
            );
        }
        let sobol = PassStats {
            channel,
            block,
            image: Vec::new(),
            lost: transport::Lost::default(),
        };
        let (rejected, _) =
            welch_rejections(&format!("{name} sobol"), &sobol, &reference, level, true);
        assert_eq!(rejected, 0, "{name}: the Sobol sampler is biased");
    }
}

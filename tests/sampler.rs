//! The default sampler (Owen-scrambled Sobol). Its first dimensions are stratified: over the
//! 256 samples of a pixel, each of the four dimensions of a stream's first set puts exactly one
//! point into each of 256 equal intervals, and the raster jitter (dimensions 0 and 1) exactly
//! one into each cell of a 16×16 grid, for every pixel and stream tried, where independent
//! numbers leave about a third of the cells empty. And it is unbiased: the mean over
//! independent scrambles (seeds) of Sobol-sampled path-tracing and balance renders of the
//! Cornell box equals an independent-sampler render of many passes (Welch t-tests per channel
//! and 4×4 block, family-wise level 0.001 with Šidák over 2 × 51 tests: false-positive rate
//! ≤ 0.1 %; the stratification checks are deterministic).

mod common;
use common::*;
use transport::RenderSettings;
use transport::SamplerKind;
use transport::sampler::{SampleStream, Stream};

fn first_set(kind: SamplerKind, seed: u64, pixel: u32, stream: Stream) -> Vec<[f32; 4]> {
    (0..256)
        .map(|i| {
            let mut s = SampleStream::new(kind, seed, pixel, i, stream);
            [s.next_1d(), s.next_1d(), s.next_1d(), s.next_1d()]
        })
        .collect()
}

/// Cells of a `k`×`k` grid over dimensions (0, 1) that hold no point.
fn empty_cells(points: &[[f32; 4]], k: usize) -> usize {
    let mut count = vec![0; k * k];
    for p in points {
        let (x, y) = ((p[0] * k as f32) as usize, (p[1] * k as f32) as usize);
        count[y.min(k - 1) * k + x.min(k - 1)] += 1;
    }
    count.iter().filter(|&&c| c == 0).count()
}

#[test]
fn the_first_dimensions_are_stratified() {
    for (seed, pixel) in [(0u64, 0u32), (7, 1234), (123456789, 65535)] {
        for stream in [Stream::Eye, Stream::Light, Stream::NextEvent] {
            let pts = first_set(SamplerKind::Sobol, seed, pixel, stream);
            for d in 0..4 {
                let mut bins = [0u32; 256];
                for p in &pts {
                    bins[((p[d] * 256.0) as usize).min(255)] += 1;
                }
                assert!(
                    bins.iter().all(|&b| b == 1),
                    "seed {seed} pixel {pixel} {stream:?} dim {d}: not one point per 1/256"
                );
            }
            assert_eq!(
                empty_cells(&pts, 16),
                0,
                "{stream:?}: the 16×16 grid has empty cells"
            );
        }
    }
    // Independent numbers: about 256·e⁻¹ ≈ 94 of 256 cells stay empty.
    let pts = first_set(SamplerKind::Independent, 7, 1234, Stream::Eye);
    let empty = empty_cells(&pts, 16);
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

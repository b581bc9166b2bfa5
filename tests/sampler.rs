//! The samplers. The default (padded Owen-scrambled Sobol): every dimension is stratified: over the
//! 256 samples of a pixel, each of the four dimensions of each of a stream's first eight sets
//! (a bounce's numbers) puts exactly one point into each of 256 equal intervals, and each of
//! the two pairs of a set exactly one into each cell of a 16×16 grid, for every pixel and
//! stream tried, where independent numbers leave about a third of the cells empty; pairs of
//! different sets are not aligned with each other (padding: their joint 16×16 grid has empty
//! cells, as for independent pairs). And it is unbiased: the mean over
//! independent scrambles (seeds) of Sobol-sampled path-tracing and balance renders of the
//! Cornell box equals an independent-sampler render of many passes (Welch t-tests per channel
//! and 4×4 block, family-wise level 0.001 with Šidák over 2 × 2 × 51 tests: false-positive rate
//! ≤ 0.1 %; the stratification checks are deterministic). The Z-order sampler (`zsobol`) is
//! stratified in the same way within each pixel, and beyond: the samples of each aligned 2×2
//! and 4×4 block of pixels together put one point into each of as many equal intervals of
//! every dimension, which is what spreads its error as blue noise; for a number of samples
//! that is not a power of four (an odd power of two) as well; and its renders are unbiased over
//! scrambles like Sobol's.

mod common;
use common::*;
use transport::RenderSettings;
use transport::SamplerKind;
use transport::sampler::{SampleStream, Stream, ZOrder};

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

/// The `dims` numbers of set `set` of stream `stream` of every sample of the `side`×`side`
/// block of pixels at (`x0`, `y0`), `spp` samples each, in a 256×256 image planned for `spp`.
fn z_block(
    seed: u64,
    spp: u32,
    x0: u32,
    y0: u32,
    side: u32,
    stream: Stream,
    set: usize,
) -> Vec<[f32; 4]> {
    let z = ZOrder::new(256, 256, spp);
    let mut out = Vec::new();
    for y in y0..y0 + side {
        for x in x0..x0 + side {
            for i in 0..spp {
                let mut s = SampleStream::z_sobol(seed, z, x, y, i, stream);
                for _ in 0..set {
                    s.next_1d();
                    s.align();
                }
                out.push([s.next_1d(), s.next_1d(), s.next_1d(), s.next_1d()]);
            }
        }
    }
    out
}

/// True when the `pts` put exactly one number of dimension `d` into each of `pts.len()` equal
/// intervals.
fn one_per_interval(pts: &[[f32; 4]], d: usize) -> bool {
    let n = pts.len();
    let mut bins = vec![0u32; n];
    for p in pts {
        bins[((p[d] * n as f32) as usize).min(n - 1)] += 1;
    }
    bins.iter().all(|&b| b == 1)
}

#[test]
fn zsobol_is_stratified_in_pixels_and_blocks_of_pixels() {
    for (seed, spp) in [(0u64, 64u32), (5, 32), (99, 16)] {
        for stream in [Stream::Eye, Stream::Light, Stream::NextEvent] {
            for set in [0, 1, 5] {
                for (x0, y0) in [(0, 0), (6, 10), (128, 252)] {
                    let pixel = z_block(seed, spp, x0, y0, 1, stream, set);
                    for d in 0..4 {
                        assert!(
                            one_per_interval(&pixel, d),
                            "spp {spp} {stream:?} set {set} pixel ({x0}, {y0}) dim {d}: not stratified"
                        );
                    }
                    for pair in [0, 2] {
                        let k = (spp as f64).sqrt() as usize;
                        if k * k == spp as usize {
                            assert_eq!(empty_cells(&pixel, pair, &pixel, pair + 1, k), 0);
                        }
                    }
                    for side in [2, 4] {
                        let (bx, by) = (x0 / side * side, y0 / side * side);
                        let block = z_block(seed, spp, bx, by, side, stream, set);
                        for d in 0..4 {
                            assert!(
                                one_per_interval(&block, d),
                                "spp {spp} {stream:?} set {set} block {side}×{side} at ({bx}, {by}) dim {d}: not stratified"
                            );
                        }
                    }
                }
            }
            // Different sets and the two pairs of a set are decorrelated.
            let (a, b) = (
                z_block(seed, spp, 8, 8, 2, stream, 0),
                z_block(seed, spp, 8, 8, 2, stream, 1),
            );
            // n points in a k×k grid (k² ≤ n): independent ones leave about k²·e^(−n/k²) cells
            // empty, a net none; half of the former is the bound.
            let n = a.len();
            let k = (n as f64).sqrt() as usize;
            let bound = (k * k) as f64 * (-(n as f64) / (k * k) as f64).exp() / 2.0;
            let sets = empty_cells(&a, 0, &b, 0, k);
            let pairs = empty_cells(&a, 0, &a, 2, k);
            assert!(
                sets as f64 > bound,
                "{stream:?}: sets 0 and 1 aligned ({sets} empty)"
            );
            assert!(
                pairs as f64 > bound,
                "{stream:?}: pairs of a set aligned ({pairs} empty)"
            );
        }
    }
    // Independent numbers in a 2×2 block leave intervals empty.
    let mut s = 7u64;
    let pts: Vec<[f32; 4]> = (0..256)
        .map(|_| {
            s = transport::sampler::mix64(s);
            [(s >> 40) as f32 / (1u64 << 24) as f32, 0.0, 0.0, 0.0]
        })
        .collect();
    assert!(!one_per_interval(&pts, 0));
}

/// Passes past the plan are further runs of the sequence, each stratified on its own.
#[test]
fn zsobol_past_its_plan_starts_a_new_run() {
    let z = ZOrder::new(256, 256, 16);
    let run = |first: u32| -> Vec<[f32; 4]> {
        (first..first + 16)
            .map(|i| {
                let mut s = SampleStream::z_sobol(3, z, 40, 41, i, Stream::Eye);
                [s.next_1d(), s.next_1d(), s.next_1d(), s.next_1d()]
            })
            .collect()
    };
    let (a, b) = (run(0), run(16));
    for d in 0..4 {
        assert!(one_per_interval(&a, d) && one_per_interval(&b, d));
    }
    assert_ne!(a[0], b[0], "the second run repeats the first");
}

#[test]
fn sobol_renders_are_unbiased_over_scrambles() {
    let scene = scene_at("cornell-box.json", 16, 16);
    let level = sidak(1e-3, 2 * 2 * 3 * 17);
    for (name, seeds, reference_passes) in [("path-tracing", 60, 3000), ("balance", 40, 1500)] {
        let scheme = transport::parse_scheme(name).unwrap();
        let reference = render_passes(&scene, scheme.as_ref(), reference_passes, 77, 4);
        for sampler in [SamplerKind::Sobol, SamplerKind::ZSobol] {
            // One sample of the estimator per seed: the mean of 16 passes (ZSobol planned for
            // them: one sequence over the image).
            let mut channel = Vec::new();
            let mut block = Vec::new();
            for seed in 0..seeds {
                let settings = RenderSettings {
                    seed: 1000 + seed,
                    sampler,
                    planned_spp: Some(16),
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
            let stats = PassStats {
                channel,
                block,
                image: Vec::new(),
                lost: transport::Lost::default(),
            };
            let (rejected, _) = welch_rejections(
                &format!("{name} {sampler}"),
                &stats,
                &reference,
                level,
                true,
            );
            assert_eq!(rejected, 0, "{name}: the {sampler} sampler is biased");
        }
    }
}

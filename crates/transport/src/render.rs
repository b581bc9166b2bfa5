//! Rendering in passes: each pass takes one sample in every pixel (sample index = pass
//! number), rows in parallel (rayon). Every pixel's sum is written only by its own row's task
//! and the light-tracing splats of a pass are added afterwards in row order, so an image is
//! bit-identical for any number of threads. Callers loop over passes, which gives budgets in
//! samples, rays or seconds, progress, interruption and resumption.

use crate::bdpt::{Lost, Scratch, Splat, StrategyRecord, Streams, estimate};
use crate::film::{Film, StrategyFilm, add};
use crate::sampler::{SampleStream, SamplerKind, Stream};
use crate::weights::WeightScheme;
use geometry::{RayCounts, Vec2};
use rayon::prelude::*;
use scene::Scene;

/// The most path segments an "unlimited" path may have: a safety cap that Russian roulette
/// makes practically unreachable (a path of albedo-0.9 bounces reaches it with p ≈ 1e-46).
pub const SEGMENT_CAP: usize = 1000;

#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    pub seed: u64,
    /// Path segments from the camera, Mitsuba's convention: 1 = emitters seen directly, 2 =
    /// direct lighting, −1 = unlimited (up to [`SEGMENT_CAP`]).
    pub max_depth: i32,
    pub sampler: SamplerKind,
    /// Russian roulette (default on). Without it, set `max_depth`: paths end only at the cap.
    pub russian_roulette: bool,
    /// Keep per-strategy images for paths of up to this many segments.
    pub strategy_images: Option<usize>,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            seed: 0,
            max_depth: -1,
            sampler: SamplerKind::Sobol,
            russian_roulette: true,
            strategy_images: None,
        }
    }
}

impl RenderSettings {
    pub fn max_segments(&self) -> usize {
        if self.max_depth < 0 {
            SEGMENT_CAP
        } else {
            (self.max_depth as usize).min(SEGMENT_CAP)
        }
    }
}

/// A render in progress.
pub struct Render<'a> {
    pub scene: &'a Scene,
    pub scheme: &'a dyn WeightScheme,
    pub settings: RenderSettings,
    pub film: Film,
    pub strategies: Option<StrategyFilm>,
    /// Passes done = samples per pixel.
    pub passes: u32,
    pub counts: RayCounts,
    /// Estimates lost (non-finite, weightless, overflowing): counted, never silent.
    pub lost: Lost,
}

struct RowOut {
    splats: Vec<Splat>,
    records: Vec<(u32, StrategyRecord)>,
    counts: RayCounts,
    lost: Lost,
}

impl<'a> Render<'a> {
    /// About how many bytes a `width`×`height` render with `settings` allocates: the film
    /// (camera and splat sums, 48 B a pixel), the finished image and its encodings (about 28 B),
    /// one pass's light-tracing splats and strategy records (about 64 B), and with strategy
    /// images two sums per strategy (48 B a pixel each). The scene itself is not included.
    pub fn memory_estimate(width: u32, height: u32, settings: &RenderSettings) -> u64 {
        let pixels = width as u64 * height as u64;
        let strategies = settings.strategy_images.map_or(0, |l| {
            let l = l as u64;
            l * (l + 3) / 2
        });
        pixels.saturating_mul(48 + 28 + 64 + 48 * strategies)
    }

    pub fn new(scene: &'a Scene, scheme: &'a dyn WeightScheme, settings: RenderSettings) -> Self {
        let (w, h) = crate::eye::film_size(scene);
        let strategies = settings.strategy_images.map(|l| StrategyFilm::new(w, h, l));
        Render {
            scene,
            scheme,
            settings,
            film: Film::new(w, h),
            strategies,
            passes: 0,
            counts: RayCounts::default(),
            lost: Lost::default(),
        }
    }

    /// One sample in every pixel.
    pub fn pass(&mut self) {
        let (scene, scheme) = (self.scene, self.scheme);
        let width = self.film.width;
        let index = self.passes;
        let seed = self.settings.seed;
        let kind = self.settings.sampler;
        let max_segments = self.settings.max_segments();
        let roulette = self.settings.russian_roulette;
        let keep = self.strategies.is_some();
        let outs: Vec<RowOut> = self
            .film
            .pixels
            .par_chunks_mut(width as usize)
            .enumerate()
            .map_init(Scratch::default, |scratch, (y, row)| {
                let mut out = RowOut {
                    splats: Vec::new(),
                    records: Vec::new(),
                    counts: RayCounts::default(),
                    lost: Lost::default(),
                };
                let mut recs = Vec::new();
                for (x, acc) in row.iter_mut().enumerate() {
                    let pixel = y as u32 * width + x as u32;
                    let mut streams = Streams {
                        eye: SampleStream::new(kind, seed, pixel, index, Stream::Eye),
                        light: SampleStream::new(kind, seed, pixel, index, Stream::Light),
                        next_event: SampleStream::new(kind, seed, pixel, index, Stream::NextEvent),
                    };
                    let raster = Vec2::new(x as f32, y as f32) + streams.eye.next_2d();
                    let first_splat = out.splats.len();
                    recs.clear();
                    let l = estimate(
                        scene,
                        scheme,
                        max_segments,
                        roulette,
                        raster,
                        &mut streams,
                        scratch,
                        &mut out.counts,
                        &mut out.splats,
                        &mut out.lost,
                        keep.then_some(&mut recs),
                    );
                    let splats_ok = out.splats[first_splat..]
                        .iter()
                        .all(|s| s.value.is_finite());
                    if l.is_finite() && splats_ok {
                        add(acc, l);
                        out.records.extend(recs.iter().map(|r| (pixel, *r)));
                    } else {
                        // Finite estimates whose sum overflowed.
                        out.lost.nonfinite += 1;
                        out.splats.truncate(first_splat);
                    }
                }
                out
            })
            .collect();
        for out in outs {
            for s in &out.splats {
                let i = self.film.index(s.raster.x, s.raster.y);
                add(&mut self.film.splats[i], s.value);
            }
            if let Some(sf) = self.strategies.as_mut() {
                for (pixel, r) in &out.records {
                    let i = match r.raster {
                        Some(p) => self.film.index(p.x, p.y),
                        None => *pixel as usize,
                    };
                    if let Some(img) = sf.weighted.get_mut(&r.strategy) {
                        add(&mut img[i], r.unweighted * r.weight);
                    }
                    if let Some(img) = sf.unweighted.get_mut(&r.strategy) {
                        add(&mut img[i], r.unweighted);
                    }
                }
            }
            self.counts += out.counts;
            self.lost += out.lost;
        }
        self.passes += 1;
    }

    /// The current image (mean over the passes done).
    pub fn image(&self) -> Vec<glam::Vec3> {
        self.film.image(self.passes)
    }
}

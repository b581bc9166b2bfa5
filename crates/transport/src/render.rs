//! Rendering in passes: each pass takes one sample in every pixel (sample index = pass
//! number), rows in parallel (rayon). Every pixel's sum is written only by its own row's task
//! and the light-tracing splats of a pass are added afterwards in row order, so an image is
//! bit-identical for any number of threads. Callers loop over passes, which gives budgets in
//! samples, rays or seconds, progress, interruption and resumption.

use crate::bdpt::{LearnMode, Lost, Scratch, Splat, StrategyRecord, Streams, add_sample, estimate};
use crate::film::{Film, StrategyFilm, add};
use crate::joinings::{Joinings, RowScratch};
use crate::learn::{
    Learned, Learning, OptimalRecord, OptimalSums, PixelMoments, strategy_count, strategy_index,
};
use crate::sampler::{SampleStream, SamplerKind, Stream, ZOrder, pixel_seed};
use crate::wavefront::Wavefront;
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
    /// Segments a subpath has before Russian roulette may end it: 1 (the default) applies the
    /// paper's subcritical pdf from the first bounce on; 5 is Mitsuba's `rr_depth` default.
    /// The continuation probabilities are not MIS densities, so any depth is unbiased.
    pub roulette_depth: u32,
    /// Keep per-strategy images for paths of up to this many segments.
    pub strategy_images: Option<usize>,
    /// The samples per pixel the render is planned for, where known: the `zsobol` sampler
    /// lays its sequence over the image for them ([`crate::sampler::ZOrder`]; rounded up to a
    /// power of two). Without a plan every pass is a sequence of its own (one sample per pixel,
    /// spread as blue noise over the image, not stratified per pixel). Other samplers ignore it.
    pub planned_spp: Option<u32>,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            seed: 0,
            max_depth: -1,
            sampler: SamplerKind::Sobol,
            russian_roulette: true,
            roulette_depth: 1,
            strategy_images: None,
            planned_spp: None,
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
    /// What the scheme learns, if it does (`crate::learn`).
    pub learning: Option<Learning>,
    /// In the pilot phase: gathering moments, weights without learned context. Ends with
    /// [`Render::end_pilot`].
    pub in_pilot: bool,
    /// Passes of the pilot.
    pub pilot_passes: u32,
    /// Passes whose samples are in the film (all of them, unless the pilot's were dropped).
    pub image_passes: u32,
    pub moments: Option<PixelMoments>,
    pub learned: Option<Learned>,
    pub optimal: Option<OptimalSums>,
    /// The pass being gathered into the moments (pilot only).
    pass_sums: Vec<f64>,
    /// The image's layout for the `zsobol` sampler (None for the others).
    z_order: Option<ZOrder>,
    /// Path tracing in lanes, where it computes what the general estimator does
    /// ([`Wavefront::new`]; None makes every pass use the general estimator, as tests do to
    /// compare the two).
    pub wavefront: Option<Wavefront>,
    /// The power weights' joinings in lanes (`crate::joinings`), where they apply and nothing
    /// is kept per strategy; None: the general estimator.
    pub joinings: Option<Joinings>,
}

/// What a learning render reports.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LearnReport {
    pub pilot_passes: u32,
    pub pilot_in_image: bool,
    /// Pixel-lengths whose direct estimate fell back to balance (optimal MIS).
    pub fallbacks: u64,
    /// Pixel-lengths with a direct estimate.
    pub solved: u64,
    /// Bytes of the learning statistics and factors.
    pub bytes: u64,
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
        let z_order = (settings.sampler == SamplerKind::ZSobol)
            .then(|| ZOrder::new(w, h, settings.planned_spp.unwrap_or(1)));
        let learning = scheme.learning();
        let moments = learning
            .filter(|l| l.moments)
            .map(|l| PixelMoments::new(w, h, l.max_len));
        let optimal = learning
            .filter(|l| l.optimal_sums)
            .map(|l| OptimalSums::new(w, h, l.max_len));
        // Lanes keep nothing per strategy; `Wavefront::new` admits no scheme that learns (so
        // no moments or optimal sums either), which no pass changes.
        let wavefront = (settings.sampler == SamplerKind::Sobol && strategies.is_none())
            .then(|| Wavefront::new(scene, scheme))
            .flatten();
        let joinings = strategies
            .is_none()
            .then(|| Joinings::new(scene, scheme))
            .flatten();
        Render {
            scene,
            scheme,
            settings,
            film: Film::new(w, h),
            strategies,
            passes: 0,
            counts: RayCounts::default(),
            lost: Lost::default(),
            learning,
            in_pilot: moments.is_some(),
            pilot_passes: 0,
            image_passes: 0,
            moments,
            learned: None,
            optimal,
            pass_sums: Vec::new(),
            z_order,
            wavefront,
            joinings,
        }
    }

    /// Ends the pilot of a learning scheme: the scheme learns its factors from the pilot's
    /// moments, and the pilot's samples leave the film unless the scheme keeps them. Nothing
    /// happens for other schemes or a second time.
    pub fn end_pilot(&mut self) {
        if !self.in_pilot {
            return;
        }
        self.in_pilot = false;
        self.pilot_passes = self.passes;
        if let Some(m) = self.moments.take() {
            self.learned = self.scheme.learn(&m);
        }
        self.pass_sums = Vec::new();
        if !self.learning.is_some_and(|l| l.pilot_in_image) {
            let (w, h) = (self.film.width, self.film.height);
            self.film = Film::new(w, h);
            if let Some(sf) = &self.strategies {
                self.strategies = Some(StrategyFilm::new(w, h, sf.max_segments));
            }
            self.image_passes = 0;
        }
    }

    /// One sample in every pixel.
    pub fn pass(&mut self) {
        let (scene, scheme) = (self.scene, self.scheme);
        let width = self.film.width;
        let index = self.passes;
        let seed = self.settings.seed;
        let kind = self.settings.sampler;
        let z_order = self.z_order;
        let max_segments = self.settings.max_segments();
        let roulette = self
            .settings
            .russian_roulette
            .then_some(self.settings.roulette_depth as usize);
        let gather_moments = self.in_pilot && self.moments.is_some();
        let keep = self.strategies.is_some() || gather_moments;
        let wavefront = self.wavefront.as_ref();
        let joinings = self.joinings.as_ref();
        let learned = if self.in_pilot {
            None
        } else {
            self.learned.as_ref()
        };
        // Optimal-MIS sums: each row task adds into its own pixels' sums.
        let optimal_len = self.optimal.as_ref().map_or(0, |o| o.max_len);
        let stride = self.optimal.as_ref().map_or(0, |o| o.stride());
        let mut no_sums = Vec::new();
        let (sums, chunk) = match self.optimal.as_mut() {
            Some(o) => (&mut o.sums, width as usize * stride),
            None => {
                no_sums.resize(self.film.height as usize, 0.0);
                (&mut no_sums, 1)
            }
        };
        let outs: Vec<RowOut> = self
            .film
            .pixels
            .par_chunks_mut(width as usize)
            .zip(sums.par_chunks_mut(chunk))
            .enumerate()
            .map_init(
                || {
                    let records = Vec::<OptimalRecord>::new();
                    (Scratch::default(), records, RowScratch::default())
                },
                |(scratch, optimal_records, row_scratch), (y, (row, row_sums))| {
                    let mut out = RowOut {
                        splats: Vec::new(),
                        records: Vec::new(),
                        counts: RayCounts::default(),
                        lost: Lost::default(),
                    };
                    if let Some(wf) = wavefront {
                        let (counts, lost) = (&mut out.counts, &mut out.lost);
                        let y = y as u32;
                        wf.row(
                            scene,
                            y,
                            index,
                            seed,
                            max_segments,
                            roulette,
                            row,
                            counts,
                            lost,
                        );
                        return out;
                    }
                    // The sample of pixel x of this row: its film position and streams.
                    let sample = |x: u32| {
                        let pixel = y as u32 * width + x;
                        let mut streams =
                            sample_streams(kind, z_order, seed, index, x, y as u32, pixel);
                        let raster = Vec2::new(x as f32, y as f32) + streams.eye.next_2d_alone();
                        (raster, streams)
                    };
                    if let Some(j) = joinings {
                        j.row(
                            scene,
                            scheme,
                            max_segments,
                            roulette,
                            sample,
                            row,
                            &mut out.splats,
                            &mut out.counts,
                            &mut out.lost,
                            row_scratch,
                        );
                        return out;
                    }
                    let mut recs = Vec::new();
                    for (x, acc) in row.iter_mut().enumerate() {
                        let pixel = y as u32 * width + x as u32;
                        let (raster, mut streams) = sample(x as u32);
                        let first_splat = out.splats.len();
                        recs.clear();
                        optimal_records.clear();
                        let learn = if optimal_len > 0 {
                            LearnMode::Optimal {
                                max_len: optimal_len,
                                out: optimal_records,
                            }
                        } else if let Some(learned) = learned {
                            LearnMode::Learned {
                                learned,
                                pixel: pixel as usize,
                            }
                        } else {
                            LearnMode::Off
                        };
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
                            learn,
                        );
                        if add_sample(acc, l, &mut out.splats, first_splat, &mut out.lost) {
                            out.records.extend(recs.iter().map(|r| (pixel, *r)));
                        }
                        for r in optimal_records.iter() {
                            if r.value.is_finite() && r.sum_rel.is_finite() {
                                OptimalSums::add(&mut row_sums[x * stride..(x + 1) * stride], r);
                            } else {
                                out.lost.nonfinite += 1;
                            }
                        }
                    }
                    out
                },
            )
            .collect();
        for out in &outs {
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
        if gather_moments {
            self.gather_moments(&outs);
        }
        self.passes += 1;
        self.image_passes += 1;
    }

    /// Adds this pass's unweighted estimate of every pixel and strategy (light tracing's
    /// summed over the pass's splats into the pixel) and its square to the moments.
    fn gather_moments(&mut self, outs: &[RowOut]) {
        let film = &self.film;
        let Some(m) = self.moments.as_mut() else {
            return;
        };
        let k = strategy_count(m.max_len);
        let pass = &mut self.pass_sums;
        pass.resize(m.sums.len(), 0.0);
        let mut touched = Vec::new();
        for out in outs {
            for (pixel, r) in &out.records {
                let (s, t) = (r.strategy.s, r.strategy.t);
                let len = s + t - 1;
                if len > m.max_len {
                    continue;
                }
                let p = match r.raster {
                    Some(q) => film.index(q.x, q.y),
                    None => *pixel as usize,
                };
                let i = p * k + strategy_index(len, s);
                pass[i] += radiometry::spectrum::luminance(r.unweighted) as f64;
                touched.push(i);
            }
        }
        for i in touched {
            let v = std::mem::take(&mut pass[i]);
            if v != 0.0 {
                m.sums[i][0] += v;
                m.sums[i][1] += v * v;
            }
        }
        m.passes += 1;
    }

    /// What the learning of this render did (None for static schemes). Computes the direct
    /// estimates to count their fallbacks.
    pub fn learning_report(&self) -> Option<LearnReport> {
        let l = self.learning?;
        let mut r = LearnReport {
            pilot_passes: if self.in_pilot {
                self.passes
            } else {
                self.pilot_passes
            },
            pilot_in_image: l.pilot_in_image,
            bytes: self
                .moments
                .as_ref()
                .map_or(0, |m| m.sums.len() as u64 * 16)
                + self.pass_sums.len() as u64 * 8
                + self.learned.as_ref().map_or(0, |x| x.bytes() as u64)
                + self.optimal.as_ref().map_or(0, |o| o.bytes() as u64),
            ..LearnReport::default()
        };
        if let Some(o) = &self.optimal {
            for p in 0..(o.width * o.height) as usize {
                for len in 1..=o.max_len {
                    if let Some((_, fell_back)) =
                        self.scheme.direct_estimate(&o.block(p, len), self.passes)
                    {
                        r.solved += 1;
                        r.fallbacks += u64::from(fell_back);
                    }
                }
            }
        }
        Some(r)
    }
    /// The current image: the mean over the passes in the film, plus, for optimal MIS, every
    /// pixel's direct estimates of the lengths it gathered.
    pub fn image(&self) -> Vec<glam::Vec3> {
        let mut image = self.film.image(self.image_passes);
        if let Some(o) = &self.optimal {
            let (scheme, passes) = (self.scheme, self.passes);
            image.par_iter_mut().enumerate().for_each(|(p, px)| {
                for len in 1..=o.max_len {
                    if let Some((v, _)) = scheme.direct_estimate(&o.block(p, len), passes) {
                        *px += glam::Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32);
                    }
                }
            });
        }
        image
    }
}

/// The three random-number streams of pixel sample `index` of pixel (x, y) (number `pixel`).
fn sample_streams(
    kind: SamplerKind,
    z_order: Option<ZOrder>,
    seed: u64,
    index: u32,
    x: u32,
    y: u32,
    pixel: u32,
) -> Streams {
    match z_order {
        Some(z) => {
            let stream = |s| SampleStream::z_sobol(seed, z, x, y, index, s);
            Streams {
                eye: stream(Stream::Eye),
                light: stream(Stream::Light),
                next_event: stream(Stream::NextEvent),
            }
        }
        None => {
            // The pixel's hash once for its three streams.
            let pix = pixel_seed(seed, pixel);
            Streams {
                eye: SampleStream::of_pixel(kind, pix, index, Stream::Eye),
                light: SampleStream::of_pixel(kind, pix, index, Stream::Light),
                next_event: SampleStream::of_pixel(kind, pix, index, Stream::NextEvent),
            }
        }
    }
}

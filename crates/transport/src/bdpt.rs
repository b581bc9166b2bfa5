//! The bidirectional estimator of one pixel sample: an eye subpath, a light subpath
//! when the weight scheme needs one, every strategy (s,t) of the scheme's set evaluated, each
//! unweighted estimate multiplied by its weight. Path tracing is this estimator with the
//! `path-tracing` scheme: the light subpath is then not traced at all.

use crate::connect::{join, visible};
use crate::sampler::SampleStream;
use crate::strategy::Strategy;
use crate::vertex::Vertex;
use crate::walk::{WalkLimits, eye_subpath, light_subpath, light_vertex};
use crate::weights::{PowerSums, WeightScheme, WeightScratch, power_weight, weight};
use geometry::{RayCounts, Vec2};
use radiometry::Spectrum;
use scene::Scene;

/// One weighted strategy estimate of a sample, for per-strategy images.
#[derive(Clone, Copy, Debug)]
pub struct StrategyRecord {
    pub strategy: Strategy,
    pub unweighted: Spectrum,
    pub weight: f32,
    /// Film position for t = 1 (light tracing); None means the sample's own pixel.
    pub raster: Option<Vec2>,
}

/// A light-tracing contribution to be added at a film position.
#[derive(Clone, Copy, Debug)]
pub struct Splat {
    pub raster: Vec2,
    pub value: Spectrum,
}

/// Estimates lost, counted so that no loss is silent: strategy estimates that were NaN or
/// infinite (dropped alone, the rest of the sample is kept), and strategy estimates of paths
/// whose valid strategies all got raw weight zero from the scheme (`weightless`) or whose raw
/// weights summed to infinity or NaN (`overflow`); both of the latter get weight zero.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Lost {
    pub nonfinite: u64,
    pub weightless: u64,
    pub overflow: u64,
}

impl Lost {
    pub fn total(&self) -> u64 {
        self.nonfinite + self.weightless + self.overflow
    }
}

impl std::ops::AddAssign for Lost {
    fn add_assign(&mut self, o: Lost) {
        self.nonfinite += o.nonfinite;
        self.weightless += o.weightless;
        self.overflow += o.overflow;
    }
}

/// Per-worker buffers, reused from sample to sample.
#[derive(Default)]
pub struct Scratch {
    pub eye: Vec<Vertex>,
    pub light: Vec<Vertex>,
    pub weights: WeightScratch,
    pub sums: PowerSums,
}

/// The random-number streams of one pixel sample.
pub struct Streams {
    pub eye: SampleStream,
    pub light: SampleStream,
    pub next_event: SampleStream,
}

/// Estimates one pixel sample through `raster`. Returns the contribution to the sample's own
/// pixel; light-tracing contributions go to `splats`; with `records`, every non-zero strategy
/// estimate is also listed there.
#[allow(clippy::too_many_arguments)]
pub fn estimate(
    scene: &Scene,
    scheme: &dyn WeightScheme,
    max_segments: usize,
    roulette: bool,
    raster: Vec2,
    streams: &mut Streams,
    scratch: &mut Scratch,
    counts: &mut RayCounts,
    splats: &mut Vec<Splat>,
    lost: &mut Lost,
    mut records: Option<&mut Vec<StrategyRecord>>,
) -> Spectrum {
    let set = scheme.strategies();
    let Scratch {
        eye,
        light,
        weights,
        sums,
    } = scratch;
    let limits = WalkLimits {
        max_vertices: max_segments + 1,
        roulette,
        densities: scheme.needs_pdfs(),
    };
    eye_subpath(
        scene,
        raster,
        &mut streams.eye,
        limits,
        Some(scheme),
        eye,
        counts,
    );
    if set.needs_light_subpath() {
        let limits = WalkLimits {
            max_vertices: max_segments,
            ..limits
        };
        light_subpath(
            scene,
            &mut streams.light,
            limits,
            Some(scheme),
            light,
            counts,
        );
    } else {
        light.clear();
    }
    // The power family is weighted in O(1) per strategy from running sums.
    let power = scheme.power_exponent();
    if let Some(beta) = power {
        sums.prepare(set, beta, light, eye);
    }
    let mut weigh = |l: &[Vertex], e: &[Vertex]| match power {
        Some(beta) => power_weight(scene, set, beta, l, e, sums, weights),
        None => weight(scene, scheme, l, e, weights),
    };
    let mut pixel = Spectrum::ZERO;
    let mut nonfinite = 0;
    let mut add = |strategy: Strategy, value: Spectrum, w: f64, raster: Option<Vec2>| {
        let weighted = value * w as f32;
        if !weighted.is_finite() {
            nonfinite += 1;
            return;
        }
        match raster {
            Some(r) => splats.push(Splat {
                raster: r,
                value: weighted,
            }),
            None => pixel += weighted,
        }
        if let Some(rec) = records.as_deref_mut() {
            rec.push(StrategyRecord {
                strategy,
                unweighted: value,
                weight: w as f32,
                raster,
            });
        }
    };
    for t in 1..=eye.len() {
        let z = &eye[t - 1];
        let z_connectible = !z.delta;
        if t >= 2 && set.emitter_hits && t - 1 <= max_segments {
            // (0,t)
            if let Some(j) = join(scene, &[], &eye[..t]) {
                let w = weigh(&[], &eye[..t]);
                if w > 0.0 {
                    add(Strategy { s: 0, t }, j.value, w, None);
                }
            }
        }
        if t >= 2 && set.next_event {
            // (1,t) with a fresh light point, from a stream of its own.
            streams.next_event.align();
            let u_pos = streams.next_event.next_2d();
            let u_sel = streams.next_event.next_1d();
            let light_point = (t <= max_segments && z_connectible)
                .then(|| scene.lights.sample(&scene.accel, u_sel, u_pos))
                .flatten();
            if let Some(ls) = light_point {
                let y = [light_vertex(&ls)];
                if let Some(j) = join(scene, &y, &eye[..t]) {
                    let w = weigh(&y, &eye[..t]);
                    if w > 0.0 && visible(scene, &y[0], z, counts) {
                        add(Strategy { s: 1, t }, j.value, w, None);
                    }
                }
            }
        }
        if !z_connectible || (t == 1 && !set.light_tracing) || (t >= 2 && !set.connections) {
            continue;
        }
        let s_min = if t == 1 { 1 } else { 2 };
        for s in s_min..=light.len() {
            if s + t - 1 > max_segments {
                break;
            }
            let y = &light[s - 1];
            if y.delta {
                continue;
            }
            let Some(j) = join(scene, &light[..s], &eye[..t]) else {
                continue;
            };
            let w = weigh(&light[..s], &eye[..t]);
            if w > 0.0 && visible(scene, y, z, counts) {
                add(Strategy { s, t }, j.value, w, j.raster);
            }
        }
    }
    lost.nonfinite += nonfinite;
    lost.weightless += std::mem::take(&mut weights.weightless);
    lost.overflow += std::mem::take(&mut weights.overflow);
    pixel
}

//! The bidirectional estimator of one pixel sample: an eye subpath, a light subpath
//! when the weight scheme needs one, every strategy (s,t) of the scheme's set evaluated, each
//! unweighted estimate multiplied by its weight. Path tracing is this estimator with the
//! `path-tracing` scheme: the light subpath is then not traced at all.

use crate::connect::{Joined, join, visible};
use crate::learn::{Learned, MAX_LEARN_LEN, OptimalRecord};
use crate::sampler::SampleStream;
use crate::strategy::{Strategy, StrategySet};
use crate::vertex::Vertex;
use crate::walk::{NextEventDraws, WalkLimits, eye_subpath, light_subpath, set_light_vertex};
use crate::weights::{
    JoinDensities, PowerSums, WeightScheme, WeightScratch, analyse_path, exclusive_weight,
    power_weight_with, weight_in,
};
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
    /// Next-event numbers of the eye vertices (`walk::NextEventDraws`).
    pub next_event: Vec<(Vec2, f32)>,
}

/// The random-number streams of one pixel sample.
pub struct Streams {
    pub eye: SampleStream,
    pub light: SampleStream,
    pub next_event: SampleStream,
}

/// What a learning scheme's estimate does (see `crate::learn`).
pub enum LearnMode<'a> {
    /// Weights without learned context: static schemes, and learning ones in their pilot.
    Off,
    /// Weights with the factors the scheme learned, of the pixel each path lands in.
    Learned { learned: &'a Learned, pixel: usize },
    /// Optimal-MIS records of every path of up to `max_len` segments that a strategy with
    /// t ≥ 2 forms (their weighted sum is not added: the scheme's direct estimate replaces it).
    Optimal {
        max_len: usize,
        out: &'a mut Vec<OptimalRecord>,
    },
}

/// The optimal-MIS record of the path that `light` and `eye` form, with unweighted estimate
/// `value`: the density ratios `p_i/p_s` of the strategies with t ≥ 2 that can sample it.
/// Unlike the weights' ratios (`analyse_path`), a density that is zero for a geometric reason
/// (emission or scattering away from the next vertex: paths that carry nothing) makes the
/// strategies that need it zero instead of being read as a delta vertex's 1, since optimal
/// MIS integrates the densities of such paths too; zeros next to a delta vertex are the
/// weights' convention and cancel as there.
fn optimal_record(
    scene: &Scene,
    set: StrategySet,
    light: &[Vertex],
    eye: &[Vertex],
    value: Spectrum,
    sc: &mut WeightScratch,
) -> OptimalRecord {
    let s = light.len();
    let n = s + eye.len();
    let len = n - 1;
    analyse_path(scene, set, light, eye, true, sc);
    let delta = |j: usize| crate::weights::is_delta(light, eye, j);
    let near_delta = |j: usize, from: usize| delta(j) || delta(from);
    let ratio = |a: f32, b: f32| {
        let r = |x: f32| if x == 0.0 { 1.0 } else { x as f64 };
        r(a) / r(b)
    };
    let mut r = [0.0; MAX_LEARN_LEN + 1];
    r[s] = 1.0;
    // Strategies with more light vertices: x_j (j ≥ s) from the light side, from x_{j−1}.
    for i in s + 1..len {
        let j = i - 1;
        if sc.pl[j] == 0.0 && !near_delta(j, j.wrapping_sub(1).min(n - 1)) {
            break;
        }
        r[i] = r[i - 1] * ratio(sc.pl[j], sc.pe[j]);
    }
    // Fewer: x_j (j < s) from the eye side, from x_{j+1}.
    for i in (0..s).rev() {
        if sc.pe[i] == 0.0 && !near_delta(i, i + 1) {
            break;
        }
        r[i] = r[i + 1] * ratio(sc.pe[i], sc.pl[i]);
    }
    let mut v = [0.0; MAX_LEARN_LEN];
    let mut sum = 0.0;
    for ((x, &valid), &ri) in v.iter_mut().zip(&sc.valid).zip(&r).take(len) {
        if valid {
            *x = ri;
            sum += ri;
        }
    }
    for x in &mut v[..len] {
        *x /= sum;
    }
    OptimalRecord {
        len,
        s,
        sum_rel: sum,
        v,
        value,
    }
}

/// Adds the optimal-MIS record of a gathered path to `learn`'s records (optimal mode only).
fn gather(
    learn: &mut LearnMode<'_>,
    scene: &Scene,
    set: StrategySet,
    light: &[Vertex],
    eye: &[Vertex],
    value: Spectrum,
    sc: &mut WeightScratch,
) {
    if let LearnMode::Optimal { out, .. } = learn {
        out.push(optimal_record(scene, set, light, eye, value, sc));
    }
}

/// Estimates one pixel sample through `raster`, with Russian roulette from `roulette` path
/// segments on (None: none). Returns the contribution to the sample's own pixel;
/// light-tracing contributions go to `splats`; with `records`, every non-zero strategy
/// estimate is also listed there.
#[allow(clippy::too_many_arguments)]
pub fn estimate(
    scene: &Scene,
    scheme: &dyn WeightScheme,
    max_segments: usize,
    roulette: Option<usize>,
    raster: Vec2,
    streams: &mut Streams,
    scratch: &mut Scratch,
    counts: &mut RayCounts,
    splats: &mut Vec<Splat>,
    lost: &mut Lost,
    mut records: Option<&mut Vec<StrategyRecord>>,
    mut learn: LearnMode<'_>,
) -> Spectrum {
    let set = scheme.strategies();
    let Scratch {
        eye,
        light,
        weights,
        sums,
        next_event: nee,
    } = scratch;
    // Optimal MIS gathers paths of up to `optimal_len` segments and needs the exact sampling
    // densities of their subpaths: no roulette on them.
    let optimal_len = match &learn {
        LearnMode::Optimal { max_len, .. } => *max_len,
        _ => 0,
    };
    // A subpath of k segments holds k + 1 vertices.
    let roulette_after = roulette.unwrap_or(0).max(optimal_len) + 1;
    let limits = WalkLimits {
        max_vertices: max_segments + 1,
        roulette: roulette.is_some(),
        roulette_after,
        densities: scheme.needs_pdfs(),
    };
    nee.clear();
    eye_subpath(
        scene,
        raster,
        &mut streams.eye,
        limits,
        Some(scheme),
        eye,
        counts,
        set.next_event.then_some(NextEventDraws {
            stream: &mut streams.next_event,
            out: nee,
        }),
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
    // The power weights take the joining's densities from `join` (one BSDF evaluation for
    // the estimate and its weight); other weights compute what they need themselves.
    let fused = power.is_some();
    // All-or-nothing schemes (path tracing, light tracing, ...) are weighted in O(1) too
    // ([`weight`]'s rule, with the scheme asked once per sample rather than per joining).
    let exclusive = scheme.exclusive_preference();
    let mut dens = JoinDensities::default();
    let (learned, own_pixel) = match &learn {
        LearnMode::Learned { learned, pixel } => (Some(*learned), *pixel),
        _ => (None, 0),
    };
    // The weight of strategy (l.len(), e.len()); `landing` is where a light-tracing path lands.
    let weigh =
        |l: &[Vertex], e: &[Vertex], j: &Joined, d: &JoinDensities, sc: &mut WeightScratch| {
            if let Some(learned) = learned {
                let pixel = j.raster.map_or(own_pixel, |r| learned.pixel_of(r));
                let factors = learned.factors(pixel, l.len() + e.len() - 1);
                return weight_in(scene, scheme, l, e, factors, sc);
            }
            match (power, exclusive) {
                (Some(beta), _) => power_weight_with(set, beta, l, e, sums, d, sc),
                (None, Some(preference)) => exclusive_weight(set, preference, l, e, sc),
                (None, None) => weight_in(scene, scheme, l, e, None, sc),
            }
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
    // The next-event light point, made in place ([`set_light_vertex`]).
    let mut y = [Vertex::camera(glam::Vec3::ZERO)];
    for t in 1..=eye.len() {
        let z = &eye[t - 1];
        let z_connectible = !z.delta;
        // Optimal MIS gathers the paths of t ≥ 2 strategies of up to `optimal_len` segments.
        let gathers = |s: usize| t >= 2 && s + t - 1 <= optimal_len;
        if t >= 2 && set.emitter_hits && t - 1 <= max_segments {
            // (0,t)
            let j = join(scene, &[], &eye[..t], fused.then_some(&mut dens));
            if gathers(0) {
                // Only (0,t) can form a path whose x0 is not on an emitter.
                if scene.emitter(z.prim).is_some() {
                    let value = j.map_or(Spectrum::ZERO, |j| j.value);
                    gather(&mut learn, scene, set, &[], &eye[..t], value, weights);
                }
            } else if let Some(j) = j {
                let w = weigh(&[], &eye[..t], &j, &dens, weights);
                if w > 0.0 {
                    add(Strategy { s: 0, t }, j.value, w, None);
                }
            }
        }
        if t >= 2 && set.next_event {
            // (1,t) with a fresh light point, from a stream of its own.
            let (u_pos, u_sel) = nee[t - 2];
            let light_point = (t <= max_segments && z_connectible)
                .then(|| scene.lights.sample(&scene.accel, u_sel, u_pos))
                .flatten();
            if let Some(ls) = light_point {
                set_light_vertex(&mut y[0], &ls);
                let j = join(scene, &y, &eye[..t], fused.then_some(&mut dens));
                if gathers(1) {
                    // An occluded connection forms a path that no other strategy can sample
                    // (they trace that segment): v = e_s, which is what a failure adds.
                    if visible(scene, &y[0], z, counts) {
                        let value = j.map_or(Spectrum::ZERO, |j| j.value);
                        gather(&mut learn, scene, set, &y, &eye[..t], value, weights);
                    }
                } else if let Some(j) = j {
                    let w = weigh(&y, &eye[..t], &j, &dens, weights);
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
            let j = join(scene, &light[..s], &eye[..t], fused.then_some(&mut dens));
            if gathers(s) {
                if visible(scene, y, z, counts) {
                    let value = j.map_or(Spectrum::ZERO, |j| j.value);
                    gather(
                        &mut learn,
                        scene,
                        set,
                        &light[..s],
                        &eye[..t],
                        value,
                        weights,
                    );
                }
                continue;
            }
            let Some(j) = j else {
                continue;
            };
            let w = weigh(&light[..s], &eye[..t], &j, &dens, weights);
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

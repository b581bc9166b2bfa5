//! The bidirectional estimator of one pixel sample: an eye subpath, a light subpath
//! when the weight scheme needs one, every strategy (s,t) of the scheme's set evaluated, each
//! unweighted estimate multiplied by its weight. Path tracing is this estimator with the
//! `path-tracing` scheme: the light subpath is then not traced at all, and each eye vertex's
//! strategies are evaluated as soon as the walk finds it (`Strategies` holds what every
//! strategy needs and where its estimate goes; the order of the estimates, and so the image's
//! bits, is the same either way). `crate::wavefront` (path tracing) and `crate::joinings` (the
//! power weights' joinings) compute the same estimates many at a time where they apply, to the
//! bit: a change here must be made there too (`tests/wavefront.rs`, `tests/joinings.rs`).

use crate::connect::{Joined, join, visible};
use crate::learn::{Learned, MAX_LEARN_LEN, OptimalRecord};
use crate::sampler::SampleStream;
use crate::strategy::{Strategy, StrategySet};
use crate::vertex::Vertex;
use crate::walk::{NextEventDraws, WalkLimits, eye_subpath, light_subpath, set_light_vertex};
use crate::weights::{
    JoinDensities, Pick, PowerSums, WeightScheme, WeightScratch, analyse_path, power_weight_with,
    weight_given, weight_in,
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

/// Adds a sample's weighted strategy estimate to its pixel sum, or with `raster` (light
/// tracing) to the splats; false, adding nothing, where it is not finite (the caller counts it
/// as lost).
#[inline(always)]
pub(crate) fn add_estimate(
    weighted: Spectrum,
    raster: Option<Vec2>,
    pixel: &mut Spectrum,
    splats: &mut Vec<Splat>,
) -> bool {
    if !weighted.is_finite() {
        return false;
    }
    match raster {
        Some(r) => splats.push(Splat {
            raster: r,
            value: weighted,
        }),
        None => *pixel += weighted,
    }
    true
}

/// Adds a pixel sample's sum `pixel` to its pixel `acc`, unless it or one of its splats (those
/// from `first_splat` on) is not finite (finite estimates whose sum overflowed): then the
/// sample is lost, counted in `lost`, and its splats are removed. True where it was added.
pub(crate) fn add_sample(
    acc: &mut [f64; 3],
    pixel: Spectrum,
    splats: &mut Vec<Splat>,
    first_splat: usize,
    lost: &mut Lost,
) -> bool {
    let splats_ok = splats[first_splat..].iter().all(|s| s.value.is_finite());
    if pixel.is_finite() && splats_ok {
        crate::film::add(acc, pixel);
        true
    } else {
        lost.nonfinite += 1;
        splats.truncate(first_splat);
        false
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
    records: Option<&mut Vec<StrategyRecord>>,
    learn: LearnMode<'_>,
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
    let limits = walk_limits(scheme, max_segments, roulette, optimal_len);
    let (learned, own_pixel) = match &learn {
        LearnMode::Learned { learned, pixel } => (Some(*learned), *pixel),
        _ => (None, 0),
    };
    let power = scheme.power_exponent();
    let mut at = Strategies {
        scene,
        scheme,
        set,
        max_segments,
        optimal_len,
        power,
        exclusive: scheme.exclusive_preference(),
        learned,
        own_pixel,
        learn,
        sums,
        weights,
        dens: JoinDensities::default(),
        pixel: Spectrum::ZERO,
        nonfinite: 0,
        splats,
        records,
    };
    // Without a light subpath, (0,t) and (1,t) are estimated at each eye vertex as soon as the
    // walk has found it: their next-event shadow ray overlaps the walk's next traversal
    // (independent work), where after the walk the shadow rays would only have one another to
    // overlap with. The power weights' eye sums are then kept up to date as the walk goes on.
    let during_walk = set.next_event && !set.needs_light_subpath();
    if during_walk {
        at.sums.eye.clear();
    }
    let plain = at.exclusive.is_some() && power.is_none() && learned.is_none() && optimal_len == 0;
    // The next-event light point, made in place ([`set_light_vertex`]).
    let mut y = [Vertex::camera(glam::Vec3::ZERO)];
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
            out: &mut |path, numbers, counts| {
                if during_walk && plain {
                    at.near::<true>(&mut y, path, Some(numbers), counts);
                } else if during_walk {
                    if let Some(beta) = power {
                        at.sums
                            .extend_eye(set, beta, path, path.len().saturating_sub(2));
                    }
                    at.near::<false>(&mut y, path, Some(numbers), counts);
                } else {
                    nee.push(numbers);
                }
            },
        }),
    );
    light_walk(scene, scheme, limits, &mut streams.light, light, counts);
    // The power family is weighted in O(1) per strategy from running sums.
    if let (Some(beta), false) = (power, during_walk) {
        at.sums.prepare(set, beta, light, eye);
    }
    for t in 1..=eye.len() {
        if t >= 2 && !during_walk {
            at.near::<false>(&mut y, &eye[..t], nee.get(t - 2).copied(), counts);
        }
        at.connections(light, &eye[..t], counts);
    }
    lost.nonfinite += at.nonfinite;
    lost.weightless += std::mem::take(&mut at.weights.weightless);
    lost.overflow += std::mem::take(&mut at.weights.overflow);
    at.pixel
}

/// The limits of a pixel sample's eye walk: at most `max_segments` segments, Russian roulette
/// from `roulette` segments on (None: none) but not before `optimal_len` (the paths optimal MIS
/// gathers), the densities recorded where `scheme` reads them.
pub(crate) fn walk_limits(
    scheme: &dyn WeightScheme,
    max_segments: usize,
    roulette: Option<usize>,
    optimal_len: usize,
) -> WalkLimits {
    // A subpath of k segments holds k + 1 vertices.
    WalkLimits {
        max_vertices: max_segments + 1,
        roulette: roulette.is_some(),
        roulette_after: roulette.unwrap_or(0).max(optimal_len) + 1,
        densities: scheme.needs_pdfs(),
    }
}

/// The limits of a pixel sample's light walk, from its eye walk's `limits`: a light subpath
/// holds one vertex fewer (a path of k segments has k + 1 vertices, one of them z0).
pub(crate) fn light_limits(limits: WalkLimits) -> WalkLimits {
    WalkLimits {
        max_vertices: limits.max_vertices - 1,
        ..limits
    }
}

/// The light subpath of a pixel sample into `light` where `scheme` needs one (else `light` is
/// left empty), with the eye walk's `limits` ([`light_limits`]).
pub(crate) fn light_walk(
    scene: &Scene,
    scheme: &dyn WeightScheme,
    limits: WalkLimits,
    stream: &mut SampleStream,
    light: &mut Vec<Vertex>,
    counts: &mut RayCounts,
) {
    if scheme.strategies().needs_light_subpath() {
        light_subpath(
            scene,
            stream,
            light_limits(limits),
            Some(scheme),
            light,
            counts,
        );
    } else {
        light.clear();
    }
}

/// The strategies of one pixel sample as [`estimate`] evaluates them, with what they need
/// and where their estimates go.
struct Strategies<'a, 'b> {
    scene: &'a Scene,
    scheme: &'a dyn WeightScheme,
    set: StrategySet,
    max_segments: usize,
    optimal_len: usize,
    power: Option<f64>,
    /// The preference of an all-or-nothing scheme, weighted in O(1) too ([`weight`]'s rule,
    /// with the scheme asked once per sample rather than per joining).
    exclusive: Option<&'static [Pick]>,
    learned: Option<&'a Learned>,
    own_pixel: usize,
    learn: LearnMode<'b>,
    sums: &'a mut PowerSums,
    weights: &'a mut WeightScratch,
    /// The densities a joining changes, from `join` for the power weights (one BSDF
    /// evaluation for the estimate and its weight); other weights compute what they need.
    dens: JoinDensities,
    pixel: Spectrum,
    nonfinite: u64,
    splats: &'a mut Vec<Splat>,
    records: Option<&'a mut Vec<StrategyRecord>>,
}

impl Strategies<'_, '_> {
    /// Optimal MIS gathers the paths of t ≥ 2 strategies of up to `optimal_len` segments.
    #[inline]
    fn gathers(&self, s: usize, t: usize) -> bool {
        t >= 2 && s + t - 1 <= self.optimal_len
    }

    /// Where the joining's densities go (the power weights read them).
    #[inline]
    fn dens(&mut self) -> Option<&mut JoinDensities> {
        self.power.is_some().then_some(&mut self.dens)
    }

    /// The weight of strategy (l.len(), e.len()) of the joining `j`; `PLAIN`: see
    /// [`Strategies::near`].
    #[inline(always)]
    fn weigh<const PLAIN: bool>(&mut self, l: &[Vertex], e: &[Vertex], j: &Joined) -> f64 {
        let (scene, scheme, sc) = (self.scene, self.scheme, &mut *self.weights);
        if !PLAIN {
            if let Some(learned) = self.learned {
                let pixel = j.raster.map_or(self.own_pixel, |r| learned.pixel_of(r));
                let factors = learned.factors(pixel, l.len() + e.len() - 1);
                return weight_in(scene, scheme, l, e, factors, sc);
            }
            if let Some(beta) = self.power {
                return power_weight_with(self.set, beta, l, e, self.sums, &self.dens, sc);
            }
        }
        weight_given(scene, scheme, self.set, self.exclusive, l, e, sc)
    }

    /// Adds a weighted estimate to the sample's pixel (or, with `raster`, to the splats).
    #[inline(always)]
    fn add(&mut self, strategy: Strategy, value: Spectrum, w: f64, raster: Option<Vec2>) {
        if !add_estimate(value * w as f32, raster, &mut self.pixel, self.splats) {
            self.nonfinite += 1;
            return;
        }
        if let Some(rec) = self.records.as_deref_mut() {
            rec.push(StrategyRecord {
                strategy,
                unweighted: value,
                weight: w as f32,
                raster,
            });
        }
    }

    /// The strategies without a light subpath at eye vertex z(t−1), t = `eye.len()` ≥ 2:
    /// (0,t), and (1,t) with a fresh light point from the next-event `numbers` of that vertex
    /// (None where the scheme has no (1,t): only its walks draw them), made in `y` (in place:
    /// a vertex copied whole is copied through the stack in pieces of other sizes than it was
    /// written in, and the joining would wait on the copy).
    /// `PLAIN`, for an all-or-nothing scheme that learns nothing: compiled without the
    /// densities, the gathering and the other weights (the same estimates).
    #[inline(always)]
    fn near<const PLAIN: bool>(
        &mut self,
        y: &mut [Vertex; 1],
        eye: &[Vertex],
        numbers: Option<(Vec2, f32)>,
        counts: &mut RayCounts,
    ) {
        let (scene, set, t) = (self.scene, self.set, eye.len());
        let z = &eye[t - 1];
        if set.emitter_hits && t - 1 <= self.max_segments {
            let j = join(scene, &[], eye, if PLAIN { None } else { self.dens() });
            if !PLAIN && self.gathers(0, t) {
                // Only (0,t) can form a path whose x0 is not on an emitter.
                if scene.emitter(z.prim).is_some() {
                    let value = j.map_or(Spectrum::ZERO, |j| j.value);
                    gather(&mut self.learn, scene, set, &[], eye, value, self.weights);
                }
            } else if let Some(j) = j {
                let w = self.weigh::<PLAIN>(&[], eye, &j);
                if w > 0.0 {
                    self.add(Strategy { s: 0, t }, j.value, w, None);
                }
            }
        }
        let Some((u_pos, u_sel)) = numbers else {
            return;
        };
        // (1,t) with a fresh light point, from a stream of its own.
        let light_point = (t <= self.max_segments && !z.delta)
            .then(|| scene.lights.sample(&scene.accel, u_sel, u_pos))
            .flatten();
        let Some(ls) = light_point else {
            return;
        };
        set_light_vertex(&mut y[0], &ls);
        let y = &y[..];
        let j = join(scene, y, eye, if PLAIN { None } else { self.dens() });
        if !PLAIN && self.gathers(1, t) {
            // An occluded connection forms a path that no other strategy can sample (they
            // trace that segment): v = e_s, which is what a failure adds.
            if visible(scene, &y[0], z, counts) {
                let value = j.map_or(Spectrum::ZERO, |j| j.value);
                gather(&mut self.learn, scene, set, y, eye, value, self.weights);
            }
        } else if let Some(j) = j {
            let w = self.weigh::<PLAIN>(y, eye, &j);
            if w > 0.0 && visible(scene, &y[0], z, counts) {
                self.add(Strategy { s: 1, t }, j.value, w, None);
            }
        }
    }

    /// The strategies that join a light subpath prefix of s ≥ 2 vertices (s ≥ 1 for light
    /// tracing, t = 1) to eye vertex z(t−1), t = `eye.len()`.
    fn connections(&mut self, light: &[Vertex], eye: &[Vertex], counts: &mut RayCounts) {
        let (scene, set, t) = (self.scene, self.set, eye.len());
        let z = &eye[t - 1];
        if z.delta || (t == 1 && !set.light_tracing) || (t >= 2 && !set.connections) {
            return;
        }
        let s_min = if t == 1 { 1 } else { 2 };
        for s in s_min..=light.len() {
            if s + t - 1 > self.max_segments {
                break;
            }
            let y = &light[s - 1];
            if y.delta {
                continue;
            }
            let j = join(scene, &light[..s], eye, self.dens());
            if self.gathers(s, t) {
                if visible(scene, y, z, counts) {
                    let value = j.map_or(Spectrum::ZERO, |j| j.value);
                    gather(
                        &mut self.learn,
                        scene,
                        set,
                        &light[..s],
                        eye,
                        value,
                        self.weights,
                    );
                }
                continue;
            }
            let Some(j) = j else {
                continue;
            };
            let w = self.weigh::<false>(&light[..s], eye, &j);
            if w > 0.0 && visible(scene, y, z, counts) {
                self.add(Strategy { s, t }, j.value, w, j.raster);
            }
        }
    }
}

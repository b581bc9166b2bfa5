//! Weights of strategies: the one place where a weighting rule is applied.
//!
//! For a path x0…x(n−1) (x0 on the emitter, x(n−1) the pinhole), strategy `i` means
//! (s,t) = (i, n−i). The framework determines which strategies can sample the path (`valid`:
//! the kind is in the scheme's [`StrategySet`] and neither connection endpoint is a delta
//! vertex), asks the scheme for raw preferences, sets those of invalid strategies to zero and
//! renormalises over the valid ones. The weights of every path therefore sum to one and the
//! estimator is unbiased for any scheme whose raw weights are finite, non-negative and not
//! all zero on the valid strategies. This generic path is O(n) per connection; schemes of the
//! power family (balance, power, `pt-mis`) declare [`WeightScheme::power_exponent`] and are
//! weighted in O(1) per connection from running sums along each subpath ([`PowerSums`],
//! [`power_weight`]), and schemes that put each path's whole weight on one strategy (path
//! tracing, light tracing, hit-only) declare [`WeightScheme::exclusive_preference`] and are
//! weighted in O(1) by [`exclusive_weight`]; a test keeps both equal to the generic weights.
//!
//! Densities: `pl[j]` is the area density of x_j when generated from the light side (from
//! x_{j−1}; for x0 the light-selection density), `pe[j]` the density when generated from the
//! eye side (from x_{j+1}; for the pinhole 1). The density of strategy i is
//! `p_i = Π_{j<i} pl[j] · Π_{j≥i} pe[j]`, so `p_{i+1}/p_i = pl[i]/pe[i]` (Veach's thesis
//! §10.2); a zero density (delta vertex) is replaced by 1 in these ratios, as in pbrt.

use crate::learn::{Learned, Learning, OptimalBlock, PixelMoments};
use crate::strategy::StrategySet;
use crate::vertex::{Vertex, VertexKind};
use radiometry::Bsdf;
use scene::Scene;

/// The path being weighted, as a weight scheme sees it.
pub struct PathView<'a> {
    /// Number of vertices n.
    pub n: usize,
    /// The strategy that produced the sample being weighted (index i = s).
    pub s: usize,
    /// `valid[i]`: strategy (i, n−i) can sample this path (length n+1; `valid[n]` is false).
    pub valid: &'a [bool],
    /// `rel_pdf[i] = p_i / p_s` (length n+1), present when the scheme asked for densities.
    pub rel_pdf: Option<&'a [f64]>,
    pub(crate) light: &'a [Vertex],
    pub(crate) eye: &'a [Vertex],
    pub(crate) scene: &'a Scene,
}

impl PathView<'_> {
    /// Eye-subpath length of strategy i.
    #[inline]
    pub fn t(&self, i: usize) -> usize {
        self.n - i
    }

    /// Vertex x_j of the full path (x0 on the emitter).
    #[inline]
    pub fn vertex(&self, j: usize) -> &Vertex {
        let s = self.light.len();
        if j < s {
            &self.light[j]
        } else {
            &self.eye[self.n - 1 - j]
        }
    }

    /// The BSDF at x_j, for surface vertices (None for the emitter end and the pinhole).
    #[inline]
    pub fn bsdf(&self, j: usize) -> Option<&Bsdf> {
        if j == 0 || j == self.n - 1 {
            return None;
        }
        let v = self.vertex(j);
        (v.kind == VertexKind::Surface).then(|| self.scene.bsdf(v.prim))
    }
}

/// A subpath as far as it has been traced, as a weight scheme sees it when deciding whether the
/// walk should go on: eye subpaths start at the pinhole (`vertex(0)`), light subpaths on an
/// emitter.
pub struct SubpathView<'a> {
    pub vertices: &'a [Vertex],
    pub(crate) scene: &'a Scene,
}

impl SubpathView<'_> {
    #[inline]
    pub fn len(&self) -> usize {
        self.vertices.len()
    }

    #[inline]
    pub fn is_empty(&self) -> bool {
        self.vertices.is_empty()
    }

    #[inline]
    pub fn vertex(&self, j: usize) -> &Vertex {
        &self.vertices[j]
    }

    /// The BSDF at vertex j, for surface vertices.
    #[inline]
    pub fn bsdf(&self, j: usize) -> Option<&Bsdf> {
        let v = &self.vertices[j];
        (v.kind == VertexKind::Surface).then(|| self.scene.bsdf(v.prim))
    }

    /// Whether the next vertex of the walk could be a delta vertex (the scene has a mirror or
    /// glass material); where it cannot, a strategy ending at the last vertex is valid for
    /// every longer path.
    #[inline]
    pub fn next_may_be_delta(&self) -> bool {
        self.scene.has_delta_material
    }
}

/// A weight scheme: raw, relative preferences between the strategies that can sample a path.
/// Implement it in a file of `schemes/` and register it in `schemes/mod.rs`.
pub trait WeightScheme: Send + Sync {
    /// The scheme's name with its parameters, as written on the command line
    /// (e.g. `extended-pt:w=0.5`).
    fn name(&self) -> String;
    /// The strategies the estimator should evaluate for this scheme.
    fn strategies(&self) -> StrategySet;
    /// Whether `raw_weights` reads `path.rel_pdf` (computing it costs O(n) BSDF evaluations).
    fn needs_pdfs(&self) -> bool {
        false
    }
    /// `Some(β)` when the raw weights are exactly `p_i^β` over the valid strategies of
    /// [`WeightScheme::strategies`] (Veach's power heuristic; balance is β = 1). The estimator
    /// then evaluates them in O(1) per connection from running sums along each subpath
    /// ([`PowerSums`]) instead of calling `raw_weights`, which must implement the same rule
    /// (the weight audit uses it, and a test checks that the two agree). Default: `None`.
    fn power_exponent(&self) -> Option<f64> {
        None
    }
    /// `Some(preference)` when the raw weights put a path's whole weight on one strategy: the
    /// first of `preference` that can sample the path (where none can, the path gets no
    /// weight). The estimator then weights in O(1) per connection ([`exclusive_weight`])
    /// instead of calling `raw_weights`, which must implement the same rule (the weight audit
    /// uses it, and a test checks that the two agree). Default: `None`.
    fn exclusive_preference(&self) -> Option<&'static [Pick]> {
        None
    }
    /// Writes a non-negative raw weight for every strategy i in `0..=path.n` into `raw`. Values
    /// for invalid strategies are ignored; the framework renormalises over the valid ones.
    fn raw_weights(&self, path: &PathView, raw: &mut [f64]);
    /// Whether some strategy that uses one more eye vertex than `eye` holds (t > eye.len())
    /// can still get a non-zero weight on some path. `false` ends the eye walk at its last
    /// vertex: no extension ray, and so no next-event sample or connection, beyond it. Must be
    /// conservative (`false` only where every such weight is zero), or the image loses
    /// energy; the audit of such a scheme and `tests/unbiased.rs` catch that. Default: `true`.
    fn extends_eye(&self, _eye: &SubpathView) -> bool {
        true
    }
    /// The same for the light subpath (s > light.len()). Default: `true`.
    fn extends_light(&self, _light: &SubpathView) -> bool {
        true
    }
    /// Whether and what the scheme learns (`crate::learn`). Default: `None`, a static scheme.
    fn learning(&self) -> Option<Learning> {
        None
    }
    /// Per-pixel factors from the pilot's moments, for schemes whose [`Learning`] asks for
    /// moments; they become the context of [`WeightScheme::raw_weights_learned`]. Default:
    /// none.
    fn learn(&self, _moments: &PixelMoments) -> Option<Learned> {
        None
    }
    /// Raw weights of a path whose pixel's learned factors for the path's length are
    /// `factors` (indexed by s; `None` before the scheme has learned, and for paths longer
    /// than its `max_len`). Default: [`WeightScheme::raw_weights`].
    fn raw_weights_learned(&self, path: &PathView, _factors: Option<&[f32]>, raw: &mut [f64]) {
        self.raw_weights(path, raw)
    }
    /// For schemes that gather optimal-MIS sums: a pixel's estimate of its paths of one length
    /// from their sums after `passes` samples, and whether it fell back to the balance
    /// estimate (a singular or ill-conditioned system). Default: `None`.
    fn direct_estimate(&self, _block: &OptimalBlock, _passes: u32) -> Option<([f64; 3], bool)> {
        None
    }
}

/// A strategy named from one end of the path, whatever its length n: `S(k)` is (k, n − k),
/// `T(k)` is (n − k, k) (for [`WeightScheme::exclusive_preference`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pick {
    S(usize),
    T(usize),
}

/// Reusable buffers for weight computations (no allocation per sample after the first).
#[derive(Default)]
pub struct WeightScratch {
    /// Weights set to zero since the caller last took these: all valid raw weights were zero,
    /// or their sum was not finite.
    pub weightless: u64,
    pub overflow: u64,
    pub valid: Vec<bool>,
    pub raw: Vec<f64>,
    pub rel: Vec<f64>,
    /// Light-side and eye-side area densities of the path's vertices as `analyse_path` used
    /// them (recorded by the walks, the four a joining changes recomputed), for audits.
    pub pl: Vec<f32>,
    pub pe: Vec<f32>,
}

#[inline]
fn remap0(x: f32) -> f64 {
    if x == 0.0 { 1.0 } else { x as f64 }
}

/// Area density of `next` when sampled at `v` whose predecessor on the walk is `prev` (the
/// camera and emitter ends sample directions by their own densities). The one density
/// function of grdf: the walk records its values and the connections recompute with it.
pub fn pdf_area_from(scene: &Scene, prev: Option<&Vertex>, v: &Vertex, next: &Vertex) -> f32 {
    let d = next.p - v.p;
    let dist2 = d.length_squared();
    if dist2 == 0.0 {
        return 0.0;
    }
    // Directions are normalised as `connect::join` and `pdf_area_both_ways` do, so that their
    // densities are bit-identical to these (a Phong lobe of exponent 10⁴ turns a rounding
    // difference of the direction into 10⁻⁴ of the density).
    let w = d.normalize();
    let pdf_dir = match v.kind {
        VertexKind::Camera => crate::eye::pdf_direction(scene, v, w),
        VertexKind::Light => (v.ng.dot(w)).max(0.0) * std::f32::consts::FRAC_1_PI,
        VertexKind::Surface => {
            let prev = prev.expect("a surface vertex has a predecessor");
            let wo = (prev.p - v.p).normalize();
            crate::walk::SurfaceBsdf::at(scene, v).pdf(wo, w)
        }
    };
    crate::vertex::solid_angle_to_area(pdf_dir, v.p, next.p, next.ng)
}

/// Both area densities at the surface vertex `v` between its neighbours on a walk: of `next`
/// sampled at `v` reached from `prev`, and of `prev` sampled at `v` reached from `next` —
/// [`pdf_area_from`] both ways with one BSDF set-up (bit-identical to it).
/// `prev` must be `v`'s predecessor and `v` `next`'s, whose segments `v.link` and `next.link`
/// keep (the direction from `v` to `next` is `-next.link.dir` to the bit: negation commutes
/// with the difference and the normalisation).
pub fn pdf_area_both_ways(scene: &Scene, prev: &Vertex, v: &Vertex, next: &Vertex) -> (f32, f32) {
    if next.link.dist2 == 0.0 || v.link.dist2 == 0.0 {
        return (
            pdf_area_from(scene, Some(prev), v, next),
            pdf_area_from(scene, Some(next), v, prev),
        );
    }
    let (wn, wp) = (-next.link.dir, v.link.dir);
    let (fwd, rev) = crate::walk::SurfaceBsdf::at(scene, v).pdf_both_ways(wp, wn);
    (
        crate::vertex::solid_angle_to_area(fwd, v.p, next.p, next.ng),
        v.link.area(rev),
    )
}

/// The four area densities that joining y = y(s−1) and z = z(t−1) changes: the walks recorded
/// the others. [`join_densities`] computes them from [`pdf_area_from`]; the estimator takes
/// them from the joining's own evaluation (`connect::join`), which a test keeps equal.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JoinDensities {
    /// `pe[s−1]`: y(s−1) sampled from z(t−1) (0 for s = 0).
    pub pe_y: f32,
    /// `pe[s−2]`: y(s−2) sampled from y(s−1) reached from z(t−1) (s ≥ 2).
    pub pe_yprev: Option<f32>,
    /// `pl[s]`: z(t−1) sampled from y(s−1) (for s = 0 the emitter's area density).
    pub pl_z: f32,
    /// `pl[s+1]`: z(t−2) sampled from z(t−1) reached from y(s−1) (for s = 0, emitted from
    /// z(t−1)) (t ≥ 2).
    pub pl_zprev: Option<f32>,
}

/// [`JoinDensities`] of joining `light` (y0…y(s−1)) and `eye` (z0…z(t−1)), from
/// [`pdf_area_from`].
pub fn join_densities(scene: &Scene, light: &[Vertex], eye: &[Vertex]) -> JoinDensities {
    let (s, t) = (light.len(), eye.len());
    let zt = &eye[t - 1];
    let zprev = (t >= 2).then(|| &eye[t - 2]);
    let (pe_y, pe_yprev) = if s >= 1 {
        let y = &light[s - 1];
        let pe1 = pdf_area_from(scene, zprev, zt, y);
        let pe2 = (s >= 2).then(|| pdf_area_from(scene, Some(zt), y, &light[s - 2]));
        (pe1, pe2)
    } else {
        (0.0, None)
    };
    let pl_z = if s == 0 {
        scene
            .emitter(zt.prim)
            .map_or(0.0, |e| scene.lights.pdf_area(e))
    } else {
        let yprev = (s >= 2).then(|| &light[s - 2]);
        pdf_area_from(scene, yprev, &light[s - 1], zt)
    };
    let pl_zprev = zprev.map(|z2| {
        if s == 0 {
            // z(t−1) acts as the emitter: cosine-weighted emission towards z(t−2).
            let mut as_light = *zt;
            as_light.kind = VertexKind::Light;
            pdf_area_from(scene, None, &as_light, z2)
        } else {
            pdf_area_from(scene, Some(&light[s - 1]), zt, z2)
        }
    });
    JoinDensities {
        pe_y,
        pe_yprev,
        pl_z,
        pl_zprev,
    }
}

/// Whether vertex x_j of the path made of `light` (y0…y(s−1)) and `eye` (z0…z(t−1)) is a delta
/// vertex as connections see it: a surface whose material scatters only by delta lobes (x0 acts
/// as the emitter, and the pinhole can be connected to).
#[inline]
pub(crate) fn is_delta(light: &[Vertex], eye: &[Vertex], j: usize) -> bool {
    let (s, n) = (light.len(), light.len() + eye.len());
    j != 0
        && if j < s {
            light[j].delta
        } else {
            eye[n - 1 - j].delta
        }
}

/// Whether strategy i (< n) can sample the path of `light` and `eye`: its kind is in `set` and
/// neither vertex it joins, x(i−1) and x(i), is delta ([`is_delta`]). The one validity rule.
#[inline]
fn strategy_valid(set: StrategySet, light: &[Vertex], eye: &[Vertex], i: usize) -> bool {
    let n = light.len() + eye.len();
    (i == 0 || !is_delta(light, eye, i - 1)) && !is_delta(light, eye, i) && set.contains(i, n - i)
}

/// Fills `scratch.valid` (and `scratch.rel` if `pdfs`) for the path made of `light`
/// (y0…y(s−1)) and `eye` (z0…z(t−1)) joined by strategy (s, t).
pub fn analyse_path(
    scene: &Scene,
    set: StrategySet,
    light: &[Vertex],
    eye: &[Vertex],
    pdfs: bool,
    sc: &mut WeightScratch,
) {
    let (s, t) = (light.len(), eye.len());
    let n = s + t;
    // Written by index into buffers sized once: this runs for every weighted estimate.
    sized(&mut sc.valid, n + 1, false);
    sc.valid[n] = false;
    for (i, ok) in sc.valid[..n].iter_mut().enumerate() {
        *ok = strategy_valid(set, light, eye, i);
    }
    if pdfs {
        sc.pl.clear();
        sc.pe.clear();
        sc.pl.resize(n, 0.0);
        sc.pe.resize(n, 0.0);
        for (j, v) in light.iter().enumerate() {
            (sc.pl[j], sc.pe[j]) = (v.pdf_fwd, v.pdf_rev);
        }
        for (k, v) in eye.iter().enumerate() {
            (sc.pl[n - 1 - k], sc.pe[n - 1 - k]) = (v.pdf_rev, v.pdf_fwd);
        }
    }
    if !pdfs {
        return;
    }
    // The four densities a connection changes.
    let d = join_densities(scene, light, eye);
    if s >= 1 {
        sc.pe[s - 1] = d.pe_y;
    }
    if let Some(p) = d.pe_yprev {
        sc.pe[s - 2] = p;
    }
    sc.pl[s] = d.pl_z;
    if let Some(p) = d.pl_zprev {
        sc.pl[s + 1] = p;
    }
    sc.rel.clear();
    sc.rel.resize(n + 1, 0.0);
    sc.rel[s] = 1.0;
    for i in s + 1..=n {
        sc.rel[i] = sc.rel[i - 1] * remap0(sc.pl[i - 1]) / remap0(sc.pe[i - 1]);
    }
    for i in (0..s).rev() {
        sc.rel[i] = sc.rel[i + 1] * remap0(sc.pe[i]) / remap0(sc.pl[i]);
    }
}

/// The normalised weight of strategy (s, t) = (light.len(), eye.len()) for this path.
pub fn weight(
    scene: &Scene,
    scheme: &dyn WeightScheme,
    light: &[Vertex],
    eye: &[Vertex],
    sc: &mut WeightScratch,
) -> f64 {
    let (set, preference) = (scheme.strategies(), scheme.exclusive_preference());
    weight_given(scene, scheme, set, preference, light, eye, sc)
}

/// [`weight`] given the scheme's strategies `set` and
/// [`WeightScheme::exclusive_preference`] (which an estimator asks once per sample, not once
/// per joining): in O(1) for an all-or-nothing scheme, else through the generic framework.
#[inline]
pub fn weight_given(
    scene: &Scene,
    scheme: &dyn WeightScheme,
    set: StrategySet,
    preference: Option<&[Pick]>,
    light: &[Vertex],
    eye: &[Vertex],
    sc: &mut WeightScratch,
) -> f64 {
    match preference {
        Some(preference) => exclusive_weight(set, preference, light, eye, sc),
        None => weight_in(scene, scheme, light, eye, None, sc),
    }
}

/// The weight of strategy (s, t) = (light.len(), eye.len()) under a scheme that puts all weight
/// on the first strategy of `preference` that can sample the path
/// ([`WeightScheme::exclusive_preference`]), in O(1): only the validity of the strategies
/// named is determined, by the rule `analyse_path` applies to all. Equal to [`weight_in`] for
/// such a scheme (the same 1 and 0, and the same count of weightless paths).
pub fn exclusive_weight(
    set: StrategySet,
    preference: &[Pick],
    light: &[Vertex],
    eye: &[Vertex],
    sc: &mut WeightScratch,
) -> f64 {
    let (s, n) = (light.len(), light.len() + eye.len());
    let valid = |i: usize| i < n && strategy_valid(set, light, eye, i);
    if !valid(s) {
        return 0.0;
    }
    for p in preference {
        let i = match *p {
            Pick::S(k) => k,
            Pick::T(k) => n.wrapping_sub(k),
        };
        // The first valid strategy of the preference takes the whole weight (s is valid).
        if i == s {
            return 1.0;
        }
        if valid(i) {
            return 0.0;
        }
    }
    sc.weightless += 1;
    0.0
}

/// [`weight`] with a learning scheme's factors for the path's pixel and length (see
/// [`WeightScheme::raw_weights_learned`]).
pub fn weight_in(
    scene: &Scene,
    scheme: &dyn WeightScheme,
    light: &[Vertex],
    eye: &[Vertex],
    factors: Option<&[f32]>,
    sc: &mut WeightScratch,
) -> f64 {
    let set = scheme.strategies();
    let pdfs = scheme.needs_pdfs();
    analyse_path(scene, set, light, eye, pdfs, sc);
    let n = light.len() + eye.len();
    let s = light.len();
    if !sc.valid[s] {
        return 0.0;
    }
    sc.raw.clear();
    sc.raw.resize(n + 1, 0.0);
    let view = PathView {
        n,
        s,
        valid: &sc.valid,
        rel_pdf: pdfs.then_some(&sc.rel[..]),
        light,
        eye,
        scene,
    };
    scheme.raw_weights_learned(&view, factors, &mut sc.raw);
    let sum = valid_sum(&sc.valid, &sc.raw);
    if sum == 0.0 {
        sc.weightless += 1;
    } else if !sum.is_finite() {
        sc.overflow += 1;
    }
    share(sc.raw[s], sum)
}

/// Sets `v`'s length to `len`, filling new entries with `x` and leaving the old ones as they
/// are, for a caller that overwrites them all (no `memset`, unlike `clear` + `resize`).
#[inline]
fn sized<T: Copy>(v: &mut Vec<T>, len: usize, x: T) {
    if v.len() < len {
        v.resize(len, x);
    } else {
        v.truncate(len);
    }
}

/// `Σ_{valid i} raw[i]`.
#[inline]
fn valid_sum(valid: &[bool], raw: &[f64]) -> f64 {
    raw.iter()
        .zip(valid)
        .filter(|(_, v)| **v)
        .map(|(r, _)| r)
        .sum()
}

/// `r / sum`, or 0 if the sum is not positive and finite.
#[inline]
fn share(r: f64, sum: f64) -> f64 {
    if sum > 0.0 && sum.is_finite() {
        r / sum
    } else {
        0.0
    }
}

/// `raw[s] / Σ_{valid i} raw[i]`, or 0 if the sum is not positive and finite or strategy s is
/// not valid.
#[inline]
pub fn normalise(valid: &[bool], raw: &[f64], s: usize) -> f64 {
    if valid[s] {
        share(raw[s], valid_sum(valid, raw))
    } else {
        0.0
    }
}

/// The power heuristic in O(1) per connection (Veach's thesis §10.2 written as running sums, as
/// in Georgiev et al. 2012, "Implementing Vertex Connection and Merging", and SmallVCM).
///
/// With `q_j = (pe[j]/pl[j])^β` and `r_j = (pl[j]/pe[j])^β` (zero densities read as 1), the
/// weight of strategy s on a path of n vertices is `1 / (1 + A + B)` with
/// `A = Σ_{i<s valid} Π_{j=i}^{s−1} q_j` (the light side) and
/// `B = Σ_{i>s valid} Π_{j=s}^{i−1} r_j` (the eye side). A joining changes only the densities
/// of its two endpoints and their neighbours (`pe[s−1]`, `pe[s−2]`, `pl[s]`, `pl[s+1]`), so
/// the rest of each sum is a prefix of its own subpath, computed once per subpath:
/// `G_k = valid_k + q_{k−1} G_{k−1}` (`G_0 = valid_0`) over light vertices, and
/// `H_u = valid(t'=u) + r_{u−1} H_{u−1}` (`H_0 = 0`) over eye vertices, where eye
/// vertex z_u is path vertex x_{n−1−u} and strategy t' = u has i = n − u light vertices. Then
/// `A = q_{s−1}(valid_{s−1} + q_{s−2}(valid_{s−2} + q_{s−3} G_{s−3}))` and
/// `B = r_{t−1}(valid(t−1) + r_{t−2}(valid(t−2) + r_{t−3} H_{t−3}))`, terms absent where the
/// indices run out. The kind of an eye-side strategy t' is light tracing for t' = 1 and a
/// connection otherwise, except t' = t − 1 when s = 0 (next-event estimation, i = 1).
/// A weight reads the prefix sums only in these innermost products, so the products are what
/// is kept. `crate::joinings` computes [`PowerTerms::weight`] for many joinings at once by the
/// same operations (`tests/joinings.rs` holds the two to the bit): a change here must be made
/// there too.
#[derive(Debug, Default)]
pub struct PowerSums {
    /// `light[k] = q_k G_k` (so that `G_{k+1} = valid_{k+1} + light[k]`).
    pub light: Vec<f64>,
    /// `eye[u] = r_u H_u` (so that `H_{u+1} = valid(t'=u+1) + eye[u]`).
    pub eye: Vec<f64>,
}

#[inline]
fn pow_beta(x: f64, beta: f64) -> f64 {
    if beta == 1.0 {
        x
    } else if beta == 2.0 {
        x * x
    } else {
        x.powf(beta)
    }
}

/// `(a/b)^β` of two densities, zero densities read as 1: the `q_j` and `r_j` of the sums.
#[inline]
fn ratio_pow(a: f32, b: f32, beta: f64) -> f64 {
    pow_beta(remap0(a) / remap0(b), beta)
}

#[inline]
fn flag(b: bool) -> f64 {
    if b { 1.0 } else { 0.0 }
}

/// Whether light-side strategy i (i light vertices, more than one eye vertex: the emitter hit
/// for i = 0, next-event estimation for i = 1, a connection beyond) can sample the path: its
/// kind is in `set` and neither end of its joining, y_(i−1) and y_i, is a delta vertex (y0
/// never counts as one).
#[inline]
fn light_side_valid(set: StrategySet, light: &[Vertex], i: usize) -> bool {
    set.contains(i, 2) && (i == 0 || (!light[i].delta && (i == 1 || !light[i - 1].delta)))
}

/// Whether eye-side strategy (i, u) (u eye vertices) can sample the path: its kind is in `set`
/// and neither end of its joining, z_u and z_(u−1), is a delta vertex (z_u is x0, which never
/// counts as one, when i = 1).
#[inline]
fn eye_side_valid(set: StrategySet, eye: &[Vertex], i: usize, u: usize) -> bool {
    set.contains(i, u) && (i == 1 || !eye[u].delta) && !eye[u - 1].delta
}

impl PowerSums {
    /// The products `q_k G_k` of the light subpath and `r_u H_u` of the eye subpath (from
    /// recorded densities; the walks must have recorded them).
    pub fn prepare(&mut self, set: StrategySet, beta: f64, light: &[Vertex], eye: &[Vertex]) {
        self.light.clear();
        for (k, p) in light.iter().enumerate() {
            let valid = flag(light_side_valid(set, light, k));
            let g = if k == 0 {
                valid
            } else {
                valid + self.light[k - 1]
            };
            self.light.push(ratio_pow(p.pdf_rev, p.pdf_fwd, beta) * g);
        }
        self.eye.clear();
        self.extend_eye(set, beta, eye, eye.len());
    }

    /// Appends the eye subpath's products `r_u H_u` for the vertices from `self.eye.len()` to
    /// `upto − 1`, whose densities must be final: a walk can keep them up to date while it
    /// goes on (z_u's reverse density is recorded when z_(u+2) is found, and a weight of a
    /// strategy with t eye vertices reads them up to u = t − 3). The same numbers as
    /// [`PowerSums::prepare`].
    pub fn extend_eye(&mut self, set: StrategySet, beta: f64, eye: &[Vertex], upto: usize) {
        for u in self.eye.len()..upto {
            let p = &eye[u];
            let h = if u == 0 {
                0.0
            } else {
                // The sums are used for t' = u ≤ t − 3, where i = n − u ≥ 3 light vertices:
                // every i ≥ 2 gives the same kind (light tracing for u = 1, else a connection).
                flag(eye_side_valid(set, eye, 2, u)) + self.eye[u - 1]
            };
            self.eye.push(ratio_pow(p.pdf_rev, p.pdf_fwd, beta) * h);
        }
    }
}

/// The normalised power-heuristic weight of strategy (s, t) = (light.len(), eye.len()), in
/// O(1) from `sums` (prepared for subpaths of which `light` and `eye` are prefixes; for
/// next-event estimation `light` is the fresh light vertex alone, which needs no sums).
/// Equal to [`weight`] for a scheme whose [`WeightScheme::power_exponent`] is `Some(beta)`.
pub fn power_weight(
    scene: &Scene,
    set: StrategySet,
    beta: f64,
    light: &[Vertex],
    eye: &[Vertex],
    sums: &PowerSums,
    sc: &mut WeightScratch,
) -> f64 {
    let d = join_densities(scene, light, eye);
    power_weight_with(set, beta, light, eye, sums, &d, sc)
}

/// [`power_weight`] from the joining's densities `d` (as `connect::join` returns them).
#[inline]
pub fn power_weight_with(
    set: StrategySet,
    beta: f64,
    light: &[Vertex],
    eye: &[Vertex],
    sums: &PowerSums,
    d: &JoinDensities,
    sc: &mut WeightScratch,
) -> f64 {
    match PowerTerms::of(set, light, eye, sums) {
        Some(terms) => terms.weight(beta, d, sc),
        None => 0.0,
    }
}

/// What the power weight of strategy (s, t) reads of the subpaths besides the joining's
/// densities: the forward densities of the joined vertices and of their predecessors, and the
/// sums beyond them, each with its strategy's validity ([`PowerSums`]' notation: the light
/// side's `q` ratios divide by the densities of `light`, the eye side's `r` ratios by those of
/// `eye`). `crate::joinings` weighs many joinings at once from these.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PowerTerms {
    /// s ≥ 1: `light[s−1].pdf_fwd` and `valid_{s−1}`; s ≥ 2: `light[s−2].pdf_fwd` and
    /// `valid_{s−2} + q_{s−3} G_{s−3}`.
    pub light: [Option<(f32, f64)>; 2],
    /// t ≥ 2: `eye[t−1].pdf_fwd` and `valid(t−1)`; t ≥ 3: `eye[t−2].pdf_fwd` and
    /// `valid(t−2) + r_{t−3} H_{t−3}`.
    pub eye: [Option<(f32, f64)>; 2],
}

impl PowerTerms {
    /// The terms of strategy (s, t) = (light.len(), eye.len()) from `sums` (as
    /// [`power_weight`] takes them), or None where its weight is zero whatever the joining: its
    /// kind is not in `set` or it would join at a delta vertex.
    #[inline]
    pub fn of(
        set: StrategySet,
        light: &[Vertex],
        eye: &[Vertex],
        sums: &PowerSums,
    ) -> Option<PowerTerms> {
        let (s, t) = (light.len(), eye.len());
        let zt = &eye[t - 1];
        // The strategy's own validity.
        let own_delta = s >= 1 && ((s >= 2 && light[s - 1].delta) || (t >= 2 && zt.delta));
        if !set.contains(s, t) || own_delta {
            return None;
        }
        Some(PowerTerms {
            light: Self::light_side(set, light, sums),
            eye: Self::eye_side(set, eye, s, sums),
        })
    }

    /// The light side's terms of the strategies with s = `light.len()` light vertices.
    #[inline]
    pub fn light_side(
        set: StrategySet,
        light: &[Vertex],
        sums: &PowerSums,
    ) -> [Option<(f32, f64)>; 2] {
        let s = light.len();
        let valid = |i: usize| flag(light_side_valid(set, light, i));
        [
            (s >= 1).then(|| (light[s - 1].pdf_fwd, valid(s - 1))),
            (s >= 2).then(|| {
                let tail = if s >= 3 { sums.light[s - 3] } else { 0.0 };
                (light[s - 2].pdf_fwd, valid(s - 2) + tail)
            }),
        ]
    }

    /// The eye side's terms of strategy (s, t = `eye.len()`): for s ≥ 1 the same for every s
    /// (the eye-side strategies i > s then all have i ≥ 2 light vertices).
    #[inline]
    pub fn eye_side(
        set: StrategySet,
        eye: &[Vertex],
        s: usize,
        sums: &PowerSums,
    ) -> [Option<(f32, f64)>; 2] {
        let t = eye.len();
        let n = s + t;
        let valid = |u: usize| flag(eye_side_valid(set, eye, n - u, u));
        [
            (t >= 2).then(|| (eye[t - 1].pdf_fwd, valid(t - 1))),
            (t >= 3).then(|| {
                let tail = if t >= 4 { sums.eye[t - 3] } else { 0.0 };
                (eye[t - 2].pdf_fwd, valid(t - 2) + tail)
            }),
        ]
    }

    /// The normalised weight given the joining's densities `d` (an infinite or NaN sum counts
    /// in `sc.overflow` and gets weight zero).
    #[inline]
    pub fn weight(&self, beta: f64, d: &JoinDensities, sc: &mut WeightScratch) -> f64 {
        let ratio = |a: f32, b: f32| ratio_pow(a, b, beta);
        // Light side, strategies i < s; innermost first: valid_{s−2} + q_{s−3} G_{s−3}.
        let mut a = 0.0;
        if let Some((dl1, valid1)) = self.light[0] {
            let inner =
                self.light[1].map_or(0.0, |(dl2, g2)| ratio(d.pe_yprev.unwrap_or(0.0), dl2) * g2);
            a = ratio(d.pe_y, dl1) * (valid1 + inner);
        }
        // Eye side: strategies with t' < t eye vertices.
        let mut b = 0.0;
        if let Some((de1, valid1)) = self.eye[0] {
            let inner =
                self.eye[1].map_or(0.0, |(de2, h2)| ratio(d.pl_zprev.unwrap_or(0.0), de2) * h2);
            b = ratio(d.pl_z, de1) * (valid1 + inner);
        }
        let sum = 1.0 + a + b;
        if !sum.is_finite() {
            sc.overflow += 1;
            return 0.0;
        }
        1.0 / sum
    }
}

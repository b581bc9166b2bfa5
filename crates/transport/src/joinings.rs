//! The joinings of bidirectional path tracing weighed many at a time: for the power family of
//! weights (balance, power) on scenes whose non-delta materials are all Lambert, seen through
//! the pinhole, the strategies of a batch of a row's pixel samples are listed first, and their
//! joinings are computed [`LANES`] at a time in vector lanes whenever that many are listed:
//! the unweighted estimate without visibility (`connect::join`: both ends' BSDFs, z0's
//! projection for light tracing), the four densities it changes, the O(1) power weight
//! ([`crate::weights::PowerTerms`]) and the shadow ray's robust ends, where the general
//! estimator computes them one by one between branches that depend on each joining. What
//! differs per path stays scalar: the walks ([`crate::walk`]), the next-event light points,
//! the emitter hits (0,t) and the shadow rays, traced in the estimator's order once the
//! batch's joinings are weighed.
//!
//! It computes exactly what [`crate::bdpt::estimate`] computes for such a scheme, in the same
//! order (the same images to the byte, `tests/joinings.rs`), and is used where that holds
//! ([`Joinings::new`]; the caller checks that nothing is kept per strategy). A change to the
//! joining (`connect.rs`), to Lambert's evaluation or to the power weights must be made here
//! too, which the test enforces. Glossy (Phong) ends were tried in the lanes and were slower
//! than the general estimator on test-a, test-b and Veach's plates, whose joinings end
//! early there (docs/results.md, "Joinings in lanes").

#![allow(clippy::needless_range_loop)] // lane-by-lane loops: index `l` of every array is lane `l`
use crate::Lost;
use crate::bdpt::{
    Splat, Streams, add_estimate, add_sample, light_limits, light_walk, walk_limits,
};
use crate::connect::join;
use crate::lane::{
    D, F, LANES, M, V, consistent, get, select, select_v, shading_normal_correction,
};
use crate::strategy::StrategySet;
use crate::vertex::{Vertex, VertexKind};
use crate::walk::{NextEventDraws, eye_subpath, light_start, light_vertex};
use crate::walk_lanes::{self, Start};
use crate::weights::{
    JoinDensities, PowerSums, PowerTerms, WeightScheme, WeightScratch, power_weight_with,
};
use geometry::{Ray, RayCounts, Shape, Vec2, Vec3};
use radiometry::Camera;
use radiometry::{Bsdf, Spectrum, TransportMode};
use scene::{Eye, Scene};
use std::f32::consts::FRAC_1_PI;

/// Pixel samples listed before their shadow rays are traced: enough that the last, partly
/// filled lanes of a batch cost little (the lanes are weighed whenever all are filled), few
/// enough that the batch's joinings stay in the first-level cache beside the walks' data.
const BATCH: usize = 16;

/// Pixel samples whose subpaths are walked together in lanes before their strategies are
/// listed: enough that few lanes idle at the end of a run, few enough that the subpaths stay
/// in the second-level cache.
const CHUNK: usize = 64;

/// The power weights' joinings in lanes for one scene and scheme ([`Joinings::new`]).
pub struct Joinings {
    beta: f64,
    /// Every shape is a triangle without shading normals or a sphere: every vertex's shading
    /// normal is its geometric one, which the lanes then neither copy nor compare.
    flat: bool,
}

impl Joinings {
    /// The lanes for `scene` under `scheme`, or None where they would not compute what the
    /// general estimator does (a scheme outside the power family or one that learns, a
    /// non-delta material other than Lambert, a sensor as the eye end) or would be slower (a
    /// scheme without light subpaths).
    pub fn new(scene: &Scene, scheme: &dyn WeightScheme) -> Option<Joinings> {
        let beta = scheme.power_exponent()?;
        let bsdfs = || (0..scene.prim_material.len() as u32).map(|prim| scene.bsdf(prim));
        let supported = bsdfs().all(|b| b.is_delta() || matches!(b, Bsdf::Lambert(_)));
        let pinhole = matches!(scene.eye, Eye::Camera);
        let flat = scene.accel.shapes().iter().all(|s| match s {
            Shape::Triangle(t) => t.n.is_none(),
            Shape::Sphere(_) => true,
        });
        // Without a light subpath (`pt-mis`) the general estimator weighs each eye vertex's
        // strategies while the walk goes on, which overlaps their shadow rays with its
        // traversals: faster there than the lanes (0.94×, measured).
        let set = scheme.strategies();
        let applies = supported && pinhole && set.needs_light_subpath();
        (applies && scheme.learning().is_none() && scheme.needs_pdfs())
            .then_some(Joinings { beta, flat })
    }

    /// One pass's sample of every pixel `x` of row `y` (film positions and streams from
    /// `sample`), added to `row` as the general estimator and `Render::pass` add them, with
    /// light-tracing splats appended to `splats`; rays counted in `counts`, lost estimates in
    /// `lost`.
    #[allow(clippy::too_many_arguments)]
    pub fn row(
        &self,
        scene: &Scene,
        scheme: &dyn WeightScheme,
        max_segments: usize,
        roulette: Option<usize>,
        sample: impl Fn(u32) -> (Vec2, Streams),
        row: &mut [[f64; 3]],
        splats: &mut Vec<Splat>,
        counts: &mut RayCounts,
        lost: &mut Lost,
        sc: &mut RowScratch,
    ) {
        let mut walks = std::mem::take(&mut sc.walks);
        let mut chunk = 0;
        while chunk < row.len() {
            let chunk_end = (chunk + CHUNK).min(row.len());
            self.walk(
                scene,
                scheme,
                max_segments,
                roulette,
                &sample,
                chunk..chunk_end,
                counts,
                &mut walks,
            );
            let mut first = chunk;
            while first < chunk_end {
                let end = (first + BATCH).min(chunk_end);
                sc.clear();
                for x in first..end {
                    let k = x - chunk;
                    let (eye, light, nee) = (&walks.eyes[k], &walks.lights[k], &walks.nees[k]);
                    self.list(scene, scheme, max_segments, eye, light, nee, sc);
                    sc.samples.push(sc.entries.len());
                }
                sc.weigh(self, &scene.camera);
                let mut from = 0;
                for (acc, &to) in row[first..end].iter_mut().zip(&sc.samples) {
                    let first_splat = splats.len();
                    let mut pixel = Spectrum::ZERO;
                    for e in &sc.entries[from..to] {
                        let (value, raster) = match *e {
                            Entry::Done(value) => (value, None),
                            Entry::Joining(k) => {
                                let j = &sc.joined[k as usize];
                                // `connect::visible`.
                                let ray = Ray::with_max(j.ray_o, j.ray_d, j.ray_t);
                                if !j.keep || !scene.accel.unoccluded(&ray, counts) {
                                    continue;
                                }
                                (j.value, j.raster)
                            }
                        };
                        // `Strategies::add`.
                        if !add_estimate(value, raster, &mut pixel, splats) {
                            lost.nonfinite += 1;
                        }
                    }
                    from = to;
                    // As `Render::pass` adds a sample.
                    add_sample(acc, pixel, splats, first_splat, lost);
                }
                lost.overflow += std::mem::take(&mut sc.weights.overflow);
                first = end;
            }
            chunk = chunk_end;
        }
        sc.walks = walks;
    }

    /// The walks of the samples of pixels `xs` of the row (film positions and streams from
    /// `sample`) into `walks`: in vector lanes ([`crate::walk_lanes`]) for `sobol` streams,
    /// else one by one.
    #[allow(clippy::too_many_arguments)]
    fn walk(
        &self,
        scene: &Scene,
        scheme: &dyn WeightScheme,
        max_segments: usize,
        roulette: Option<usize>,
        sample: &impl Fn(u32) -> (Vec2, Streams),
        xs: std::ops::Range<usize>,
        counts: &mut RayCounts,
        walks: &mut Walks,
    ) {
        let set = scheme.strategies();
        let limits = walk_limits(scheme, max_segments, roulette, 0);
        let light_limits = light_limits(limits);
        let n = xs.len();
        if walks.eyes.len() < n {
            walks.eyes.resize_with(n, Vec::new);
            walks.lights.resize_with(n, Vec::new);
            walks.nees.resize_with(n, Vec::new);
        }
        walks.eye_starts.clear();
        walks.light_starts.clear();
        let mut index_rev = None;
        for (k, x) in xs.enumerate() {
            let (raster, mut streams) = sample(x as u32);
            let (eye, light, nee) = (&mut walks.eyes[k], &mut walks.lights[k], &mut walks.nees[k]);
            nee.clear();
            let sobol = match (
                streams.eye.sobol_state(),
                streams.next_event.sobol_state(),
                streams.light.sobol_state(),
            ) {
                (Some(e), Some(ne), Some(l)) if *index_rev.get_or_insert(e.2) == e.2 => {
                    Some((e, ne, l))
                }
                _ => None,
            };
            let Some((e, ne, _)) = sobol else {
                // One by one, as `bdpt::estimate` walks.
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
                        out: &mut |_, numbers, _| nee.push(numbers),
                    }),
                );
                light_walk(scene, scheme, limits, &mut streams.light, light, counts);
                walks.eye_starts.push(None);
                walks.light_starts.push(None);
                continue;
            };
            // `walk::eye_subpath` and `walk::light_subpath` up to their walks.
            eye.clear();
            let (z0, ray, beta) = crate::eye::start(scene, raster, &mut streams.eye);
            eye.push(z0);
            walks.eye_starts.push(Some(Start {
                ray,
                beta,
                stream: (e.0, e.1),
                next_event: (ne.0, ne.1),
            }));
            let light_start = light_start(scene, &mut streams.light, light_limits, light);
            // The light stream's state once y0 and its direction have taken their numbers.
            let l = streams.light.sobol_state().expect("a sobol stream");
            walks
                .light_starts
                .push(light_start.map(|(ray, beta)| Start {
                    ray,
                    beta,
                    stream: (l.0, l.1),
                    next_event: (0, 0),
                }));
        }
        if let Some(index_rev) = index_rev {
            walk_lanes::walk(
                scene,
                TransportMode::Radiance,
                index_rev,
                limits,
                scheme,
                &walks.eye_starts,
                &mut walks.eyes[..n],
                set.next_event.then_some(&mut walks.nees[..n]),
                counts,
            );
            walk_lanes::walk(
                scene,
                TransportMode::Importance,
                index_rev,
                light_limits,
                scheme,
                &walks.light_starts,
                &mut walks.lights[..n],
                None,
                counts,
            );
        }
    }

    /// The list of one pixel sample's strategies' estimates, given its subpaths and
    /// next-event numbers, in the order in which [`crate::bdpt::estimate`] adds them: emitter
    /// hits weighed at once, joinings put in the lanes.
    #[allow(clippy::too_many_arguments)]
    fn list(
        &self,
        scene: &Scene,
        scheme: &dyn WeightScheme,
        max_segments: usize,
        eye: &[Vertex],
        light: &[Vertex],
        nee: &[(Vec2, f32)],
        sc: &mut RowScratch,
    ) {
        let set = scheme.strategies();
        let beta = self.beta;
        sc.sums.prepare(set, beta, light, eye);
        // Each vertex's record once, for all its joinings.
        // (Joinings copy their ends' records into the lanes: they are kept for one sample.)
        sc.ys.clear();
        sc.zs.clear();
        for t in 1..=eye.len() {
            let terms = PowerTerms::eye_side(set, &eye[..t], 1, &sc.sums);
            sc.zs.push(Record::of(scene, &eye[t - 1], terms));
        }
        for s in 1..=light.len() {
            let terms = PowerTerms::light_side(set, &light[..s], &sc.sums);
            sc.ys.push(Record::of(scene, &light[s - 1], terms));
        }
        let mut dens = JoinDensities::default();
        for t in 1..=eye.len() {
            let z = &eye[t - 1];
            let zi = t as u32 - 1;
            if t >= 2 {
                // `Strategies::near`: (0,t), then (1,t) with a fresh light point.
                if set.emitter_hits && t - 1 <= max_segments {
                    let e = &eye[..t];
                    if let Some(j) = join(scene, &[], e, Some(&mut dens)) {
                        let w =
                            power_weight_with(set, beta, &[], e, &sc.sums, &dens, &mut sc.weights);
                        if w > 0.0 {
                            sc.entries.push(Entry::Done(j.value * w as f32));
                        }
                    }
                }
                let light_point = nee.get(t - 2).and_then(|&(u_pos, u_sel)| {
                    (t <= max_segments && !z.delta)
                        .then(|| scene.lights.sample(&scene.accel, u_sel, u_pos))
                        .flatten()
                });
                if let Some(ls) = light_point {
                    let y = [light_vertex(&ls)];
                    let yi = sc.ys.len() as u32;
                    let terms = PowerTerms::light_side(set, &y, &sc.sums);
                    sc.ys.push(Record::of(scene, &y[0], terms));
                    sc.push(self, &scene.camera, set, &y, &eye[..t], yi, zi);
                }
            }
            // `Strategies::connections`.
            if z.delta || (t == 1 && !set.light_tracing) || (t >= 2 && !set.connections) {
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
                // A light vertex that the pinhole does not see lands nowhere: the general
                // estimator's projection (`eye::toward`) drops it before anything else, and
                // so does this one (by a cheaper filter that admits a little more), for lanes
                // that would compute nothing (the lanes project exactly, for the importance
                // and the density, and drop the rest).
                if t == 1 && !scene.camera.may_see(y.p - z.p) {
                    continue;
                }
                sc.push(
                    self,
                    &scene.camera,
                    set,
                    &light[..s],
                    &eye[..t],
                    s as u32 - 1,
                    zi,
                );
            }
        }
    }
}

/// A strategy's estimate of a pixel sample, in the estimator's order.
#[derive(Clone, Copy)]
enum Entry {
    /// Weighed already (an emitter hit): the weighted estimate.
    Done(Spectrum),
    /// A joining in the lanes (its index in [`RowScratch::joined`]).
    Joining(u32),
}

/// A joining as the lanes left it: its weighted estimate without visibility, whether it has
/// one (and so a shadow ray to trace), its shadow ray, and where it lands (t = 1).
#[derive(Clone, Copy)]
struct Joined {
    value: Spectrum,
    keep: bool,
    ray_o: Vec3,
    ray_d: Vec3,
    ray_t: f32,
    raster: Option<Vec2>,
}

/// The subpaths of a run of a row's samples ([`Joinings::walk`]): sample `k`'s eye subpath,
/// light subpath and next-event numbers, and the walks to take in lanes (None: walked already).
#[derive(Default)]
struct Walks {
    eyes: Vec<Vec<Vertex>>,
    lights: Vec<Vec<Vertex>>,
    nees: Vec<Vec<(Vec2, f32)>>,
    eye_starts: Vec<Option<Start>>,
    light_starts: Vec<Option<Start>>,
}

/// Per-worker buffers of [`Joinings::row`], reused from batch to batch.
#[derive(Default)]
pub struct RowScratch {
    walks: Walks,
    sums: PowerSums,
    weights: WeightScratch,
    /// The records of the sample's light-side end vertices (light subpaths and next-event light
    /// points) and eye vertices.
    ys: Vec<Record>,
    zs: Vec<Record>,
    entries: Vec<Entry>,
    /// Where each sample's entries end.
    samples: Vec<usize>,
    /// The batch's joinings weighed so far, and those in `block` (the first `lanes`), which
    /// is weighed when it is full, while what was put into it is still in the cache.
    joined: Vec<Joined>,
    block: Box<Block>,
    lanes: usize,
}

impl RowScratch {
    fn clear(&mut self) {
        self.entries.clear();
        self.samples.clear();
        self.joined.clear();
        self.lanes = 0;
    }

    /// Weighs the joinings in `block` (for `jn`'s scene, seen by `camera`) and moves them to
    /// `joined`.
    fn weigh(&mut self, jn: &Joinings, camera: &Camera) {
        let (block, overflow) = (&mut *self.block, &mut self.weights.overflow);
        let (used, beta) = (self.lanes, jn.beta);
        if used == 0 {
            return;
        }
        if jn.flat {
            block.weigh::<true>(camera, beta, used, overflow);
        } else {
            block.weigh::<false>(camera, beta, used, overflow);
        }
        for l in 0..used {
            self.joined.push(Joined {
                value: get(&block.out, l),
                keep: block.keep[l],
                ray_o: get(&block.ray_o, l),
                ray_d: get(&block.ray_d, l),
                ray_t: block.ray_t[l],
                raster: block.z.camera[l]
                    .then(|| Vec2::new(block.raster[0][l], block.raster[1][l])),
            });
        }
        self.lanes = 0;
    }

    /// Lists strategy (light.len(), eye.len()) (s, t ≥ 1) for the lanes, with the records of
    /// its end vertices at `ys[yi]` and `zs[zi]`, unless (t = 1) its path lands outside the
    /// image: then the estimator adds nothing either. (The strategies listed are all in the
    /// scheme's set and join at no delta vertex, so their terms are their end vertices'.)
    #[allow(clippy::too_many_arguments)]
    fn push(
        &mut self,
        jn: &Joinings,
        camera: &Camera,
        set: StrategySet,
        light: &[Vertex],
        eye: &[Vertex],
        yi: u32,
        zi: u32,
    ) {
        debug_assert!(PowerTerms::of(set, light, eye, &self.sums).is_some());
        if self.lanes == LANES {
            self.weigh(jn, camera);
        }
        let k = self.joined.len() + self.lanes;
        self.entries.push(Entry::Joining(k as u32));
        let l = self.lanes;
        self.lanes += 1;
        let block = &mut *self.block;
        let (y, z) = (&self.ys[yi as usize], &self.zs[zi as usize]);
        if jn.flat {
            block.put::<true>(l, y, z);
        } else {
            block.put::<false>(l, y, z);
        }
    }
}

/// What the lanes read of an end vertex of joinings, made once per vertex: its position,
/// normals, throughput and link, its albedo (Lambert surfaces) and the power weights' terms of
/// its side ([`PowerTerms::light_side`] or [`PowerTerms::eye_side`]).
#[derive(Clone, Copy)]
struct Record {
    p: Vec3,
    ng: Vec3,
    ns: Vec3,
    beta: Spectrum,
    dir: Vec3,
    cos_at_prev: f32,
    dist2: f32,
    albedo: Spectrum,
    /// The vertex is an emitter (y0 or a next-event light point), or z0; neither: a surface.
    emitter: bool,
    camera: bool,
    terms: [Option<(f32, f64)>; 2],
}

impl Record {
    #[inline]
    fn of(scene: &Scene, v: &Vertex, terms: [Option<(f32, f64)>; 2]) -> Record {
        let albedo = match v.kind {
            VertexKind::Surface => match scene.bsdf(v.prim) {
                Bsdf::Lambert(b) => b.albedo,
                // Never joined (`Joinings::new` admits no other material).
                Bsdf::Phong(_) | Bsdf::Mirror(_) | Bsdf::Glass(_) => Spectrum::ZERO,
            },
            _ => Spectrum::ZERO,
        };
        Record {
            p: v.p,
            ng: v.ng,
            ns: v.ns,
            beta: v.beta,
            dir: v.link.dir,
            cos_at_prev: v.link.cos_at_prev,
            dist2: v.link.dist2,
            albedo,
            emitter: v.kind == VertexKind::Light,
            camera: v.kind == VertexKind::Camera,
            terms,
        }
    }
}

/// One end vertex of [`LANES`] joinings.
#[derive(Clone, Copy, Default)]
struct End {
    p: [[f32; LANES]; 3],
    ng: [[f32; LANES]; 3],
    ns: [[f32; LANES]; 3],
    beta: [[f32; LANES]; 3],
    /// The vertex's [`crate::vertex::Link`] (unused at z0 and emitters).
    dir: [[f32; LANES]; 3],
    cos_at_prev: [f32; LANES],
    dist2: [f32; LANES],
    /// The Lambert albedo (unused at z0 and emitters).
    albedo: [[f32; LANES]; 3],
    emitter: [bool; LANES],
    camera: [bool; LANES],
    terms: [Term; 2],
}

impl End {
    #[inline(always)]
    fn put<const FLAT: bool>(&mut self, l: usize, r: &Record) {
        let set = |a: &mut [[f32; LANES]; 3], x: Vec3| {
            a[0][l] = x.x;
            a[1][l] = x.y;
            a[2][l] = x.z;
        };
        set(&mut self.p, r.p);
        set(&mut self.ng, r.ng);
        if !FLAT {
            set(&mut self.ns, r.ns);
        }
        set(&mut self.beta, r.beta);
        set(&mut self.dir, r.dir);
        self.cos_at_prev[l] = r.cos_at_prev;
        self.dist2[l] = r.dist2;
        set(&mut self.albedo, r.albedo);
        self.emitter[l] = r.emitter;
        self.camera[l] = r.camera;
        for (slot, v) in self.terms.iter_mut().zip(r.terms) {
            slot.on[l] = v.is_some();
            let (d, g) = v.unwrap_or((1.0, 0.0));
            slot.density[l] = d;
            slot.sum[l] = g;
        }
    }

    /// The shading normal (the geometric one where no shape has shading normals: `FLAT`).
    #[inline(always)]
    fn ns<const FLAT: bool>(&self) -> V {
        V::of(if FLAT { &self.ng } else { &self.ns })
    }

    /// `Vertex::origin_towards(d)` in every lane: the robust origin on the side of `d`, which
    /// is what a vertex keeps where `d` is on its own side (the same bits either way).
    #[inline(always)]
    fn origin_towards(&self, d: V) -> V {
        let (p, ng) = (V::of(&self.p), V::of(&self.ng));
        let side = ng.dot(d).ge(F::splat(0.0));
        p.offset(select_v(side, ng, -ng))
    }
}

/// A term of [`PowerTerms`] in lanes (`on`: present).
#[derive(Clone, Copy)]
struct Term {
    on: [bool; LANES],
    density: [f32; LANES],
    sum: [f64; LANES],
}

impl Default for Term {
    fn default() -> Self {
        Term {
            on: [false; LANES],
            density: [1.0; LANES],
            sum: [0.0; LANES],
        }
    }
}

/// [`LANES`] joinings: their end vertices, what their weights read of the subpaths, and what
/// [`Block::weigh`] makes of them.
#[derive(Clone, Copy, Default)]
struct Block {
    /// y: an emitter (y0 or a next-event light point) or a surface vertex; z: z0 (t = 1,
    /// light tracing) or a surface vertex.
    y: End,
    z: End,
    /// Where a path through z0 lands on the film (t = 1).
    raster: [[f32; LANES]; 2],
    /// The weighted estimate without visibility, where `keep`.
    out: [[f32; LANES]; 3],
    /// The joining sends something and has weight: its shadow ray decides.
    keep: [bool; LANES],
    /// The shadow ray (`connect::visible`).
    ray_o: [[f32; LANES]; 3],
    ray_d: [[f32; LANES]; 3],
    ray_t: [f32; LANES],
}

/// What a Lambert vertex with geometric normal `ng`, shading normal `ns` and albedo `albedo`
/// sends from `wi` towards `wo` (its BSDF times the cosine at `wi`, times the shading-normal
/// correction for importance), with the densities of sampling `wi` from `wo` and `wo` from
/// `wi`: `walk::SurfaceBsdf::eval_both_ways`' steps for `Bsdf::Lambert`.
#[inline(always)]
fn lambert(albedo: V, ng: V, ns: V, wo: V, wi: V, importance: bool) -> (V, F, F) {
    let zero = F::splat(0.0);
    let (lo, li) = (wo.dot(ns), wi.dot(ns));
    let ok = consistent(ng, wo, lo) & consistent(ng, wi, li);
    let up = lo.gt(zero) & li.gt(zero);
    let f = select_v(up, albedo * F::splat(FRAC_1_PI), V::splat(0.0));
    let fwd = select(lo.gt(zero), cos_pdf(li), zero);
    let rev = select(li.gt(zero), cos_pdf(lo), zero);
    let mut f = f * li.abs();
    if importance {
        f = f * shading_normal_correction(wo, wi, ng, ns);
    }
    (
        select_v(ok, f, V::splat(0.0)),
        select(ok, fwd, zero),
        select(ok, rev, zero),
    )
}

/// `Link::area`: the area density at `e`'s predecessor of the solid-angle density `pdf` at `e`.
#[inline(always)]
fn link_area(pdf: F, e: &End) -> F {
    let zero = F::splat(0.0);
    let dist2 = F(e.dist2);
    select(dist2.eq(zero), zero, pdf * F(e.cos_at_prev) / dist2)
}

/// `weights::ratio_pow`: `(a/b)^β`, zero densities read as 1.
#[inline(always)]
fn ratio(beta: f64, a: F, b: F) -> D {
    let remap0 = |x: F| {
        let mut r = [0.0; LANES];
        for l in 0..LANES {
            r[l] = if x.0[l] == 0.0 { 1.0 } else { x.0[l] as f64 };
        }
        D(r)
    };
    let x = remap0(a) / remap0(b);
    if beta == 1.0 {
        x
    } else if beta == 2.0 {
        x * x
    } else {
        x.map(|v| v.powf(beta))
    }
}

/// One side's sum of [`PowerTerms::weight`] (`a` or `b`) from its terms, the density the
/// joining gives its end vertex (`pe`) and its end's predecessor (`pe_far`).
#[inline(always)]
fn side(beta: f64, terms: &[Term; 2], pe: F, pe_far: F) -> D {
    let (near, far) = (&terms[0], &terms[1]);
    let zero = D::splat(0.0);
    let inner = D::select(
        M(far.on),
        ratio(beta, pe_far, F(far.density)) * D(far.sum),
        zero,
    );
    D::select(
        M(near.on),
        ratio(beta, pe, F(near.density)) * (D(near.sum) + inner),
        zero,
    )
}

/// `Camera::project` of the unit directions `d` from the pinhole: whether they land inside the
/// image, where, the importance times the cosine, and the direction's density.
#[inline(always)]
fn project(camera: &Camera, d: V) -> (M, (F, F), F, F) {
    let v = V::from_vec3;
    let c = d.dot(v(camera.forward));
    let zero = F::splat(0.0);
    let one = F::splat(1.0);
    let half = F::splat(0.5);
    let (w, h) = (
        F::splat(camera.width as f32),
        F::splat(camera.height as f32),
    );
    let px = d.dot(v(camera.right)) / c;
    let py = d.dot(v(camera.up)) / c;
    let x = (px / F::splat(camera.tan_half_x) + one) * half * w;
    let y = (one - py / F::splat(camera.tan_half_y)) * half * h;
    let inside = !c.le(zero) & x.ge(zero) & x.lt(w) & y.ge(zero) & y.lt(h);
    let area = F::splat(camera.image_area());
    let we = one / (area * c * c * c * c);
    let pdf = one / (area * c * c * c);
    (inside, (x, y), we * c, pdf)
}

/// `warp::cosine_hemisphere_pdf`.
#[inline(always)]
fn cos_pdf(c: F) -> F {
    let zero = F::splat(0.0);
    select(c.gt(zero), c * F::splat(FRAC_1_PI), zero)
}

/// `vertex::cos_at`: the cosine at the end with normal `ng` of segment `d` (squared length
/// `d2`), 1 where the normal is zero (the pinhole).
#[inline(always)]
fn cos_at(ng: V, d: V, d2: F) -> F {
    let zero = F::splat(0.0);
    let none = ng.x.eq(zero) & ng.y.eq(zero) & ng.z.eq(zero);
    select(none, F::splat(1.0), (ng.dot(d) / d2.sqrt()).abs())
}

impl Block {
    /// Puts a joining of the vertices of records `y` and `z` in lane `l`.
    #[inline(always)]
    fn put<const FLAT: bool>(&mut self, l: usize, y: &Record, z: &Record) {
        self.y.put::<FLAT>(l, y);
        self.z.put::<FLAT>(l, z);
    }

    /// The joinings' estimates without visibility and their power weights (exponent `beta`):
    /// `connect::join` with densities and [`PowerTerms::weight`], lane by lane the same
    /// operations, in the first `used` lanes (the others hold an earlier batch's joinings);
    /// infinite or NaN weight sums counted in `overflow`.
    #[inline(never)]
    fn weigh<const FLAT: bool>(
        &mut self,
        camera: &Camera,
        beta: f64,
        used: usize,
        overflow: &mut u64,
    ) {
        let zero = F::splat(0.0);
        let (y, z) = (&self.y, &self.z);
        let (yp, zp) = (V::of(&y.p), V::of(&z.p));
        let (yng, zng) = (V::of(&y.ng), V::of(&z.ng));
        let y_light = M(y.emitter);
        let z_camera = M(z.camera);
        // `connect::join_ends`.
        let d = zp - yp;
        let d2 = d.dot(d);
        let w = d.normalize();
        let mut ok = M(std::array::from_fn(|l| l < used)) & !d2.eq(zero);
        ok = ok & !yng.dot(w).le(zero);
        ok = ok & (z_camera | !(-w).dot(zng).le(zero));
        // y's end: an emitter or a Lambert surface (importance).
        let c = yng.dot(w).max(zero);
        let (fy_s, y_fwd_s, y_rev) = lambert(
            V::of(&y.albedo),
            yng,
            y.ns::<FLAT>(),
            V::of(&y.dir),
            w,
            true,
        );
        let fy = select_v(y_light, V::splat_f(c), fy_s);
        let y_fwd = select(y_light, c * F::splat(FRAC_1_PI), y_fwd_s);
        ok = ok & !fy.max_element().le(zero);
        // z's end: z0 or a Lambert surface (radiance).
        let (fz_s, z_fwd_s, z_rev) = lambert(
            V::of(&z.albedo),
            zng,
            z.ns::<FLAT>(),
            V::of(&z.dir),
            -w,
            false,
        );
        // z0's end and where the path lands (`eye::toward`, the pinhole).
        let (inside, raster, we_cos, camera_pdf) = project(camera, (yp - zp).normalize());
        ok = ok & (!z_camera | inside);
        let fz = select_v(z_camera, V::splat_f(we_cos), fz_s);
        let z_fwd = select(z_camera, camera_pdf, z_fwd_s);
        self.raster = [raster.0.0, raster.1.0];
        let value = V::of(&y.beta) * fy * fz * V::of(&z.beta) / d2;
        ok = ok & !value.max_element().le(zero);
        // The densities the joining changes (`vertex::area_along`, `Link::area`).
        let pe_y = z_fwd * cos_at(yng, d, d2) / d2;
        let pe_yprev = link_area(y_rev, y);
        let pl_z = y_fwd * cos_at(zng, d, d2) / d2;
        let pl_zprev = link_area(z_rev, z);
        // `PowerTerms::weight`.
        let a = side(beta, &y.terms, pe_y, pe_yprev);
        let b = side(beta, &z.terms, pl_z, pl_zprev);
        let sum = D::splat(1.0) + a + b;
        let finite = sum.is_finite();
        for l in 0..LANES {
            *overflow += (ok.0[l] && !finite.0[l]) as u64;
        }
        let weight = D::select(finite, D::splat(1.0) / sum, D::splat(0.0));
        let keep = ok & weight.gt(D::splat(0.0));
        (value * weight.to_f32()).store(&mut self.out);
        self.keep = keep.0;
        // The shadow ray between the two ends' robust origins (`geometry::ray_between`).
        let (o_y, o_z) = (y.origin_towards(d), z.origin_towards(-d));
        let sd = o_z - o_y;
        let dist = sd.dot(sd).sqrt();
        o_y.store(&mut self.ray_o);
        (sd / dist).store(&mut self.ray_d);
        self.ray_t = dist.0;
    }
}

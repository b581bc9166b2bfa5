//! The joinings of bidirectional path tracing weighed many at a time: for the power family of
//! weights (balance, power) on scenes whose non-delta materials are Lambert or Phong, the
//! strategies of a batch of a row's pixel samples are listed first, and their joinings (the
//! unweighted estimate without visibility, the four densities it changes and the O(1) power
//! weight, [`crate::weights::PowerTerms`]) are then computed [`LANES`] at a time in vector
//! lanes, where the general estimator computes them one by one between branches that
//! depend on each joining. What differs per path stays scalar: the walks
//! ([`crate::walk`]), the next-event light points, the emitter hits (0,t), the camera's
//! projection for light tracing (t = 1), and the shadow rays, traced in the estimator's order
//! once a batch's joinings are weighed.
//!
//! It computes exactly what [`crate::bdpt::estimate`] computes for such a scheme, in the same
//! order (the same images to the byte, `tests/joinings.rs`), and is used where that holds
//! ([`Joinings::new`]; the caller checks that nothing is kept per strategy). A change to
//! `connect.rs` or to the power weights must be made here too, which the test enforces.

#![allow(clippy::needless_range_loop)] // lane-by-lane loops: index `l` of every array is lane `l`
use crate::Lost;
use crate::bdpt::{Splat, Streams};
use crate::connect::join;
use crate::film::add;
use crate::lane::{D, F, LANES, M, V, select, select_v};
use crate::strategy::StrategySet;
use crate::vertex::{Vertex, VertexKind};
use crate::walk::{NextEventDraws, WalkLimits, eye_subpath, light_subpath, light_vertex};
use crate::weights::{
    JoinDensities, PowerSums, PowerTerms, WeightScheme, WeightScratch, power_weight_with,
};
use geometry::{Ray, RayCounts, Shape, Vec2, Vec3};
use radiometry::Camera;
use radiometry::{Bsdf, Spectrum};
use scene::{Eye, Scene};
use std::f32::consts::FRAC_1_PI;

/// Pixel samples whose joinings are weighed together (enough to fill the lanes many times
/// over, few enough that their vertices and joinings stay in the cache).
const BATCH: usize = 32;

/// The power weights' joinings in lanes for one scene and scheme ([`Joinings::new`]).
pub struct Joinings {
    beta: f64,
    /// Every shape is a triangle without shading normals or a sphere: every vertex's shading
    /// normal is its geometric one, which the lanes then neither copy nor compare.
    flat: bool,
    /// Some material is Phong (else all are Lambert or delta).
    glossy: bool,
}

impl Joinings {
    /// The lanes for `scene` under `scheme`, or None where they would not compute what the
    /// general estimator does (a scheme outside the power family or one that learns, a
    /// non-delta material other than Lambert and Phong, a sensor as the eye end) or would be
    /// slower (a scheme without light subpaths).
    pub fn new(scene: &Scene, scheme: &dyn WeightScheme) -> Option<Joinings> {
        let beta = scheme.power_exponent()?;
        let bsdfs = || (0..scene.prim_material.len() as u32).map(|prim| scene.bsdf(prim));
        let glossy = bsdfs().any(|b| matches!(b, Bsdf::Phong(_)));
        let supported =
            bsdfs().all(|b| b.is_delta() || matches!(b, Bsdf::Lambert(_) | Bsdf::Phong(_)));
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
        (applies && scheme.learning().is_none() && scheme.needs_pdfs()).then_some(Joinings {
            beta,
            flat,
            glossy,
        })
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
        let mut first = 0;
        while first < row.len() {
            let end = (first + BATCH).min(row.len());
            sc.clear();
            (sc.flat, sc.glossy) = (self.flat, self.glossy);
            for x in first..end {
                let (raster, mut streams) = sample(x as u32);
                self.list(
                    scene,
                    scheme,
                    max_segments,
                    roulette,
                    raster,
                    &mut streams,
                    counts,
                    sc,
                );
                sc.samples.push(sc.entries.len());
            }
            let jobs = sc.jobs;
            for b in 0..jobs.div_ceil(LANES) {
                let used = (jobs - b * LANES).min(LANES);
                let (block, overflow) = (&mut sc.blocks[b], &mut sc.weights.overflow);
                let (cam, beta) = (&scene.camera, self.beta);
                match (self.flat, self.glossy) {
                    (true, false) => block.weigh::<true, false>(cam, beta, used, overflow),
                    (true, true) => block.weigh::<true, true>(cam, beta, used, overflow),
                    (false, false) => block.weigh::<false, false>(cam, beta, used, overflow),
                    (false, true) => block.weigh::<false, true>(cam, beta, used, overflow),
                }
            }
            let mut from = 0;
            for (acc, &to) in row[first..end].iter_mut().zip(&sc.samples) {
                let first_splat = splats.len();
                let mut pixel = Spectrum::ZERO;
                for e in &sc.entries[from..to] {
                    let (value, raster) = match *e {
                        Entry::Done(value) => (value, None),
                        Entry::Joining(k) => {
                            let (b, l) = (k as usize / LANES, k as usize % LANES);
                            let block = &sc.blocks[b];
                            if !block.keep[l] {
                                continue;
                            }
                            // `connect::visible`.
                            let get = |a: &[[f32; LANES]; 3]| Vec3::new(a[0][l], a[1][l], a[2][l]);
                            let ray =
                                Ray::with_max(get(&block.ray_o), get(&block.ray_d), block.ray_t[l]);
                            if !scene.accel.unoccluded(&ray, counts) {
                                continue;
                            }
                            let raster = block.z.camera[l]
                                .then(|| Vec2::new(block.raster[0][l], block.raster[1][l]));
                            (get(&block.out), raster)
                        }
                    };
                    // `Strategies::add`.
                    if !value.is_finite() {
                        lost.nonfinite += 1;
                        continue;
                    }
                    match raster {
                        Some(r) => splats.push(Splat { raster: r, value }),
                        None => pixel += value,
                    }
                }
                from = to;
                // As `Render::pass` adds a sample.
                let splats_ok = splats[first_splat..].iter().all(|s| s.value.is_finite());
                if pixel.is_finite() && splats_ok {
                    add(acc, pixel);
                } else {
                    lost.nonfinite += 1;
                    splats.truncate(first_splat);
                }
            }
            lost.overflow += std::mem::take(&mut sc.weights.overflow);
            first = end;
        }
    }

    /// The walks of one pixel sample and the list of its strategies' estimates, in the order
    /// in which [`crate::bdpt::estimate`] adds them: emitter hits weighed at once, joinings
    /// put in the lanes.
    #[allow(clippy::too_many_arguments)]
    fn list(
        &self,
        scene: &Scene,
        scheme: &dyn WeightScheme,
        max_segments: usize,
        roulette: Option<usize>,
        raster: Vec2,
        streams: &mut Streams,
        counts: &mut RayCounts,
        sc: &mut RowScratch,
    ) {
        let set = scheme.strategies();
        let beta = self.beta;
        let limits = WalkLimits {
            max_vertices: max_segments + 1,
            roulette: roulette.is_some(),
            roulette_after: roulette.unwrap_or(0) + 1,
            densities: true,
        };
        // The walks' buffers, out of `sc` while the strategies are listed into it.
        let (mut eye, mut light, mut nee) = (
            std::mem::take(&mut sc.eye),
            std::mem::take(&mut sc.light),
            std::mem::take(&mut sc.nee),
        );
        nee.clear();
        eye_subpath(
            scene,
            raster,
            &mut streams.eye,
            limits,
            Some(scheme),
            &mut eye,
            counts,
            set.next_event.then_some(NextEventDraws {
                stream: &mut streams.next_event,
                out: &mut |_, numbers, _| nee.push(numbers),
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
                &mut light,
                counts,
            );
        } else {
            light.clear();
        }
        sc.sums.prepare(set, beta, &light, &eye);
        // Each vertex's record once, for all its joinings.
        let (z0, y0) = (sc.zs.len() as u32, sc.ys.len() as u32);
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
            let zi = z0 + t as u32 - 1;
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
                    sc.push(set, &y, &eye[..t], yi, zi);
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
                if light[s - 1].delta {
                    continue;
                }
                sc.push(set, &light[..s], &eye[..t], y0 + s as u32 - 1, zi);
            }
        }
        (sc.eye, sc.light, sc.nee) = (eye, light, nee);
    }
}

/// A strategy's estimate of a pixel sample, in the estimator's order.
#[derive(Clone, Copy)]
enum Entry {
    /// Weighed already (an emitter hit): the weighted estimate.
    Done(Spectrum),
    /// A joining in the lanes (its index: block `k / LANES`, lane `k % LANES`).
    Joining(u32),
}

/// Per-worker buffers of [`Joinings::row`], reused from batch to batch.
#[derive(Default)]
pub struct RowScratch {
    eye: Vec<Vertex>,
    light: Vec<Vertex>,
    nee: Vec<(Vec2, f32)>,
    sums: PowerSums,
    weights: WeightScratch,
    /// The records of the batch's light-side end vertices (light subpaths and next-event light
    /// points) and eye vertices.
    ys: Vec<Record>,
    zs: Vec<Record>,
    entries: Vec<Entry>,
    /// Where each sample's entries end.
    samples: Vec<usize>,
    /// Joinings in the lanes.
    jobs: usize,
    /// [`Joinings::flat`] and [`Joinings::glossy`], for `push`.
    flat: bool,
    glossy: bool,
    blocks: Vec<Block>,
}

impl RowScratch {
    fn clear(&mut self) {
        self.ys.clear();
        self.zs.clear();
        self.entries.clear();
        self.samples.clear();
        self.jobs = 0;
    }

    /// Lists strategy (light.len(), eye.len()) (s, t ≥ 1) for the lanes, with the records of
    /// its end vertices at `ys[yi]` and `zs[zi]`, unless (t = 1) its path lands outside the
    /// image: then the estimator adds nothing either. (The strategies listed are all in the
    /// scheme's set and join at no delta vertex, so their terms are their end vertices'.)
    #[allow(clippy::too_many_arguments)]
    fn push(&mut self, set: StrategySet, light: &[Vertex], eye: &[Vertex], yi: u32, zi: u32) {
        debug_assert!(PowerTerms::of(set, light, eye, &self.sums).is_some());
        let k = self.jobs;
        self.jobs += 1;
        self.entries.push(Entry::Joining(k as u32));
        let (b, l) = (k / LANES, k % LANES);
        if b == self.blocks.len() {
            self.blocks.push(Block::default());
        }
        let block = &mut self.blocks[b];
        let (y, z) = (&self.ys[yi as usize], &self.zs[zi as usize]);
        match (self.flat, self.glossy) {
            (true, false) => block.put::<true, false>(l, y, z),
            (true, true) => block.put::<true, true>(l, y, z),
            (false, false) => block.put::<false, false>(l, y, z),
            (false, true) => block.put::<false, true>(l, y, z),
        }
    }
}

/// What the lanes read of an end vertex of joinings, made once per vertex: its position,
/// normals, throughput and link, its albedo (Lambert surfaces) and the power weights' terms of its side ([`PowerTerms::light_side`] or
/// [`PowerTerms::eye_side`]).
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
    /// An emitter (y0 or a next-event light point) or z0, else a surface vertex.
    emitter: bool,
    camera: bool,
    terms: [Option<(f32, f64)>; 2],
    glossy: Option<PhongTerms>,
}

impl Record {
    #[inline]
    fn of(scene: &Scene, v: &Vertex, terms: [Option<(f32, f64)>; 2]) -> Record {
        let (albedo, glossy) = match v.kind {
            VertexKind::Surface => match scene.bsdf(v.prim) {
                Bsdf::Lambert(b) => (b.albedo, None),
                Bsdf::Phong(b) => (b.kd, Some(PhongTerms::of(b))),
                // Never joined.
                Bsdf::Mirror(_) | Bsdf::Glass(_) => (Spectrum::ZERO, None),
            },
            _ => (Spectrum::ZERO, None),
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
            glossy,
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
    /// A Phong surface's lobe (`on`; the albedo is its `kd`).
    glossy: Glossy,
}

/// The modified Phong BSDF of a vertex, as its evaluation takes it: `ks`, the exponent `n`,
/// and the factors `(n + 2)/2π` of `f`'s lobe, `ps (n + 1)/2π` of the density's and `1 − ps`
/// of its diffuse part (`ps` the glossy probability), each computed as `Phong` computes it.
#[derive(Clone, Copy, Debug, Default)]
struct PhongTerms {
    ks: Spectrum,
    n: f32,
    f_scale: f32,
    pdf_scale: f32,
    diffuse: f32,
}

impl PhongTerms {
    fn of(b: &radiometry::bsdf::Phong) -> PhongTerms {
        let ps = b.glossy_probability();
        PhongTerms {
            ks: b.ks,
            n: b.n,
            f_scale: (b.n + 2.0) * 0.5 * FRAC_1_PI,
            pdf_scale: ps * (b.n + 1.0) * 0.5 * FRAC_1_PI,
            diffuse: 1.0 - ps,
        }
    }
}

/// [`PhongTerms`] in lanes.
#[derive(Clone, Copy, Default)]
struct Glossy {
    on: [bool; LANES],
    ks: [[f32; LANES]; 3],
    n: [f32; LANES],
    f_scale: [f32; LANES],
    pdf_scale: [f32; LANES],
    diffuse: [f32; LANES],
}

impl End {
    #[inline(always)]
    fn put<const FLAT: bool, const GLOSSY: bool>(&mut self, l: usize, r: &Record) {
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
        if GLOSSY {
            let g = &mut self.glossy;
            g.on[l] = r.glossy.is_some();
            let p = r.glossy.unwrap_or_default();
            set(&mut g.ks, p.ks);
            g.n[l] = p.n;
            g.f_scale[l] = p.f_scale;
            g.pdf_scale[l] = p.pdf_scale;
            g.diffuse[l] = p.diffuse;
        }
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

/// What a surface vertex with geometric normal `ng` and shading normal `ns` sends from `wi`
/// towards `wo` (its BSDF times the cosine at `wi`, times the shading-normal correction for
/// importance), with the densities of sampling `wi` from `wo` and `wo` from `wi`:
/// `walk::SurfaceBsdf::eval_both_ways`' steps for `Bsdf::Lambert` (albedo `e.albedo`) and, in
/// the lanes where `e.glossy` (`GLOSSY`: some are), `Bsdf::Phong`, whose lobe's power is
/// computed only in the lanes that `need` the result (scalar work, as the general estimator
/// does it only for a joining that got this far).
#[inline(always)]
fn surface<const GLOSSY: bool>(
    e: &End,
    ng: V,
    ns: V,
    wo: V,
    wi: V,
    importance: bool,
    need: M,
) -> (V, F, F) {
    let zero = F::splat(0.0);
    let albedo = V::of(&e.albedo);
    let (lo, li) = (wo.dot(ns), wi.dot(ns));
    let ok = consistent(ng, wo, lo) & consistent(ng, wi, li);
    let up = lo.gt(zero) & li.gt(zero);
    let mut f = select_v(up, albedo * F::splat(FRAC_1_PI), V::splat(0.0));
    let mut fwd = select(lo.gt(zero), cos_pdf(li), zero);
    let mut rev = select(li.gt(zero), cos_pdf(lo), zero);
    if GLOSSY {
        // `Phong::eval_both_ways` in the shading frame (`Frame::from_z`, `Frame::to_local`).
        let g = &e.glossy;
        let one = F::splat(1.0);
        let sign = one.copysign(ns.z);
        let a = F::splat(-1.0) / (sign + ns.z);
        let b = ns.x * ns.y * a;
        let fx = V {
            x: one + sign * ns.x * ns.x * a,
            y: sign * b,
            z: -sign * ns.x,
        };
        let fy = V {
            x: b,
            y: sign + ns.y * ns.y * a,
            z: -ns.y,
        };
        let (lox, loy, lix, liy) = (wo.dot(fx), wo.dot(fy), wi.dot(fx), wi.dot(fy));
        // `Phong::mirror(wo).dot(wi)` and its lobe, `powf` lane by lane where it is read.
        let cos_alpha = -lox * lix + -loy * liy + lo * li;
        let mut lobe = [0.0f32; LANES];
        for l in 0..LANES {
            if need.0[l] && g.on[l] && up.0[l] && cos_alpha.0[l] > 0.0 {
                lobe[l] = cos_alpha.0[l].min(1.0).powf(g.n[l]);
            }
        }
        let c = F(lobe);
        let f_glossy = albedo * F::splat(FRAC_1_PI) + V::of(&g.ks) * (F(g.f_scale) * c);
        let glossy = F(g.pdf_scale) * c;
        let fwd_glossy = F(g.diffuse) * li * F::splat(FRAC_1_PI) + glossy;
        let rev_glossy = F(g.diffuse) * lo * F::splat(FRAC_1_PI) + glossy;
        let on = M(g.on) & up;
        let off = M(g.on) & !up;
        f = select_v(on, f_glossy, select_v(off, V::splat(0.0), f));
        fwd = select(on, fwd_glossy, select(off, zero, fwd));
        rev = select(on, rev_glossy, select(off, zero, rev));
    }
    let mut f = f * li.abs();
    if importance {
        // `radiometry::bsdf::shading_normal_correction`.
        let den = wo.dot(ng).abs() * wi.dot(ns).abs();
        let flat = ns.x.eq(ng.x) & ns.y.eq(ng.y) & ns.z.eq(ng.z);
        let c = select(
            den.eq(zero),
            zero,
            select(
                flat,
                F::splat(1.0),
                wo.dot(ns).abs() * wi.dot(ng).abs() / den,
            ),
        );
        f = f * c;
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

/// `walk::SurfaceBsdf::consistent`: `w` (with `l = w·ns`) is on the same side of both normals.
#[inline(always)]
fn consistent(ng: V, w: V, l: F) -> M {
    let zero = F::splat(0.0);
    w.dot(ng).gt(zero).same(l.gt(zero)) & !l.eq(zero)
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
    fn put<const FLAT: bool, const GLOSSY: bool>(&mut self, l: usize, y: &Record, z: &Record) {
        self.y.put::<FLAT, GLOSSY>(l, y);
        self.z.put::<FLAT, GLOSSY>(l, z);
    }

    /// The joinings' estimates without visibility and their power weights (exponent `beta`):
    /// `connect::join` with densities and [`PowerTerms::weight`], lane by lane the same
    /// operations, in the first `used` lanes (the others hold an earlier batch's joinings);
    /// infinite or NaN weight sums counted in `overflow`.
    #[inline(never)]
    fn weigh<const FLAT: bool, const GLOSSY: bool>(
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
        // y's end: an emitter or a surface (importance).
        let c = yng.dot(w).max(zero);
        let (fy_s, y_fwd_s, y_rev) = surface::<GLOSSY>(
            y,
            yng,
            y.ns::<FLAT>(),
            V::of(&y.dir),
            w,
            true,
            ok & !y_light,
        );
        let fy = select_v(y_light, V::splat_f(c), fy_s);
        let y_fwd = select(y_light, c * F::splat(FRAC_1_PI), y_fwd_s);
        ok = ok & !fy.max_element().le(zero);
        // z's end: z0 or a surface (radiance).
        let (fz_s, z_fwd_s, z_rev) = surface::<GLOSSY>(
            z,
            zng,
            z.ns::<FLAT>(),
            V::of(&z.dir),
            -w,
            false,
            ok & !z_camera,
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

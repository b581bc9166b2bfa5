//! Path tracing of many pixels at once: the `path-tracing` scheme's estimator (next-event
//! estimation at every eye vertex, emitter hits only where the camera sees the emitter) run
//! for [`LANES`] pixels of a row side by side, stage by stage, so that the work of a bounce
//! that is the same for every path (the sampler's sets, the joining's arithmetic, the shadow
//! rays' origins, the BSDF sample and Russian roulette; on flat triangles the surface points
//! and light points) is done over all lanes in vector registers, and only what differs per
//! path (traversal, the choice of emitter and primitive, an emitter the camera sees) lane by
//! lane. A lane whose path ends takes the next pixel of the row, so the lanes stay full.
//!
//! It computes exactly what [`crate::bdpt::estimate`] computes for such a scheme, in the same
//! order (the same images to the byte, `tests/wavefront.rs`), and is used where that holds:
//! the pinhole camera, Lambert materials only (no delta vertices, so the weights are fixed:
//! 1 for next-event estimation, 1 for an emitter seen directly, 0 for other emitter hits), the
//! `sobol` sampler and nothing kept per strategy ([`Wavefront::new`]). A scheme gets the
//! lanes by its strategies and weights: `path-tracing`, and `extended-pt:w=0`, which is the
//! same scheme.

#![allow(clippy::needless_range_loop)] // lane-by-lane loops: index `l` of every array is lane `l`
use crate::Lost;
use crate::film::add;
use crate::lane::{self, consistent, get, put};
use crate::sampler::{
    Stream, pixel_seed, sobol_pair, sobol_set_hash, sobol_sets_lanes, sobol_stream_seed,
};
use crate::strategy::StrategySet;
use crate::weights::{Pick, WeightScheme};
use geometry::{Ray, RayCounts, RayKind, Shape, Vec2, Vec3};
use radiometry::{Bsdf, Spectrum};
use scene::{Eye, Scene};
use std::f32::consts::FRAC_1_PI;

/// Paths traced side by side.
pub use crate::lane::LANES;

/// Path tracing in lanes for one scene and scheme ([`Wavefront::new`]).
pub struct Wavefront {
    /// Every shape is a triangle without shading normals: the lanes compute the surface points
    /// and light points themselves (`Triangle::point_with_normal`); else lane by lane.
    flat: bool,
}

impl Wavefront {
    /// The lanes for `scene` under `scheme`, or None where they would not compute what the
    /// general estimator does (see the module's documentation; the caller checks the sampler
    /// and what is kept).
    pub fn new(scene: &Scene, scheme: &dyn WeightScheme) -> Option<Wavefront> {
        let pt = scheme.strategies() == StrategySet::PATH_TRACING
            && scheme.exclusive_preference() == Some(&[Pick::S(1), Pick::S(0)][..])
            && scheme.power_exponent().is_none()
            && scheme.learning().is_none()
            && !scheme.needs_pdfs();
        let lambert = (0..scene.prim_material.len() as u32)
            .all(|prim| matches!(scene.bsdf(prim), Bsdf::Lambert(_)));
        if !pt || !lambert || !matches!(scene.eye, Eye::Camera) || scene.lights.is_empty() {
            return None;
        }
        let flat = scene
            .accel
            .shapes()
            .iter()
            .all(|s| matches!(s, Shape::Triangle(t) if t.n.is_none()));
        Some(Wavefront { flat })
    }

    /// One pass's sample (index `index`, seed `seed`) of every pixel of row `y`, added to
    /// `row` as the general estimator adds them; rays counted in `counts`, lost estimates in
    /// `lost`.
    #[allow(clippy::too_many_arguments)]
    pub fn row(
        &self,
        scene: &Scene,
        y: u32,
        index: u32,
        seed: u64,
        max_segments: usize,
        roulette: Option<usize>,
        row: &mut [[f64; 3]],
        counts: &mut RayCounts,
        lost: &mut Lost,
    ) {
        let width = row.len() as u32;
        let max_vertices = max_segments + 1;
        if max_vertices <= 1 {
            // No segment: every walk ends at z0, before it draws or traces anything.
            for acc in row.iter_mut() {
                add(acc, Spectrum::ZERO);
            }
            return;
        }
        let roulette_after = roulette.map_or(usize::MAX, |k| k + 1);
        let index_rev = index.reverse_bits();
        let cam = &scene.camera;
        let chooses = scene.lights.chooses();
        let mut st = State::default();
        let mut next_x = 0u32;
        // What every pixel's sample starts from, for the whole row in one go (loops the
        // compiler takes in vector registers): its streams' seeds and its camera ray.
        let n = width as usize;
        let (mut eye_seeds, mut nee_seeds) = (vec![0u64; n], vec![0u64; n]);
        let mut dirs = vec![[0.0f32; 3]; n];
        for (x, (e, ne)) in eye_seeds.iter_mut().zip(&mut nee_seeds).enumerate() {
            let pix = pixel_seed(seed, y * width + x as u32);
            *e = sobol_stream_seed(pix, Stream::Eye);
            *ne = sobol_stream_seed(pix, Stream::NextEvent);
        }
        for (x, (d, e)) in dirs.iter_mut().zip(&eye_seeds).enumerate() {
            // The pixel position: the eye stream's first set alone.
            let [jx, jy] = sobol_pair(index_rev, sobol_set_hash(*e, 0) as u32);
            let raster = Vec2::new(x as f32, y as f32) + Vec2::new(jx, jy);
            *d = cam.direction(raster).to_array();
        }
        // Starts the sample of the next pixel in lane `l` (or leaves the lane empty).
        let start = |st: &mut State, l: usize, next_x: &mut u32| {
            st.live[l] = *next_x < width;
            if !st.live[l] {
                return;
            }
            let x = *next_x as usize;
            *next_x += 1;
            st.x[l] = x as u32;
            st.eye_seed[l] = eye_seeds[x];
            st.nee_seed[l] = nee_seeds[x];
            put(&mut st.o, l, cam.position);
            put(&mut st.d, l, Vec3::from_array(dirs[x]));
            put(&mut st.prev, l, cam.position);
            put(&mut st.beta, l, Spectrum::ONE);
            put(&mut st.sum, l, Spectrum::ZERO);
            st.nv[l] = 1;
        };
        for l in 0..LANES {
            start(&mut st, l, &mut next_x);
        }
        let mut nums = [[0.0f32; LANES]; 8];
        let mut nonfinite = 0u64;
        while st.live.iter().any(|&b| b) {
            // The numbers of the vertex each ray finds: the eye set after the pixel's and
            // the next-event set, both drawn before the traversal as the walk draws them.
            let mut he = [0u64; LANES];
            let mut hn = [0u64; LANES];
            for l in 0..LANES {
                // Walk step j (the subpath holds j + 1 vertices) draws eye set j + 1 (set 0 was
                // the pixel position's) and next-event set j.
                he[l] = sobol_set_hash(st.eye_seed[l], st.nv[l]);
                hn[l] = sobol_set_hash(st.nee_seed[l], st.nv[l].wrapping_sub(1));
            }
            sobol_sets_lanes(index_rev, [&he, &hn], &mut nums);
            // Per lane: traversal, the choice of light point, and where the triangles are not
            // all flat, the surface points and light points.
            let mut hit = [false; LANES];
            let mut has_light = [false; LANES];
            let mut prim = [0u32; LANES];
            let mut v = Surf::default();
            let mut y = Surf::default();
            let mut y_beta = [[0.0f32; LANES]; 3];
            // Barycentrics of the hits and of the light points on flat triangles, and the
            // triangles (vertices and normal).
            let (mut hb, mut yb) = ([[0.0f32; LANES]; 2], [[0.0f32; LANES]; 2]);
            let (mut ht, mut yt) = ([[0.0f32; LANES]; 12], [[0.0f32; LANES]; 12]);
            for l in 0..LANES {
                if !st.live[l] {
                    continue;
                }
                let ray = Ray::new(get(&st.o, l), get(&st.d, l));
                let kind = if st.nv[l] == 1 {
                    RayKind::Camera
                } else {
                    RayKind::EyeExtension
                };
                let Some(h) = scene.accel.intersect(&ray, kind, counts) else {
                    continue;
                };
                hit[l] = true;
                prim[l] = h.prim;
                if self.flat {
                    [hb[0][l], hb[1][l]] = [h.b1, h.b2];
                    triangle(scene, h.prim, &mut ht, l);
                } else {
                    let sp = scene.accel.surface_point(&ray, &h);
                    put(&mut v.p, l, sp.p);
                    put(&mut v.ng, l, sp.ng);
                    put(&mut v.ns, l, sp.ns);
                }
                let Bsdf::Lambert(material) = scene.bsdf(h.prim) else {
                    unreachable!("Wavefront::new admits Lambert materials only")
                };
                put(&mut v.albedo, l, material.albedo);
                let t = st.nv[l] as usize + 1;
                if t <= max_segments {
                    let u_pos = Vec2::new(nums[4][l], nums[5][l]);
                    let u_sel = if chooses { nums[6][l] } else { 0.0 };
                    if let Some((e, lp, u)) = scene.lights.choose(u_sel, u_pos) {
                        has_light[l] = true;
                        // `LightSample::radiance / pdf_area`, as `set_light_vertex` takes it.
                        let le = scene.lights.emitters[e as usize].emission.radiance;
                        put(&mut y_beta, l, le / scene.lights.pdf_area(e));
                        if self.flat {
                            [yb[0][l], yb[1][l]] = [u.x, u.y];
                            triangle(scene, lp, &mut yt, l);
                        } else {
                            let sp = scene.accel.sample_point(lp, u);
                            put(&mut y.p, l, sp.p);
                            put(&mut y.ng, l, sp.ng);
                        }
                    }
                }
            }
            if self.flat {
                use lane::{F, V};
                // `Triangle::point_with_normal` of the hits, and of the light points after
                // `Triangle::sample_barycentrics`.
                let point = |t: &[[f32; LANES]; 12], b1: F, b2: F| {
                    let b0 = F::splat(1.0) - b1 - b2;
                    let c = |k: usize| V {
                        x: F(t[3 * k]),
                        y: F(t[3 * k + 1]),
                        z: F(t[3 * k + 2]),
                    };
                    (c(0) * b0 + c(1) * b1 + c(2) * b2, c(3))
                };
                let (p, ng) = point(&ht, F(hb[0]), F(hb[1]));
                p.store(&mut v.p);
                ng.store(&mut v.ng);
                ng.store(&mut v.ns);
                let su = F(yb[0]).sqrt();
                let uy = F(yb[1]);
                let (p, ng) = point(&yt, su * (F::splat(1.0) - uy), su * uy);
                p.store(&mut y.p);
                ng.store(&mut y.ng);
            }
            // (0,2): the camera sees an emitter (weight 1; other emitter hits get 0).
            for l in 0..LANES {
                if hit[l] && st.nv[l] == 1 {
                    let (z0, beta) = (get(&st.prev, l), get(&st.beta, l));
                    let (p, ng) = (get(&v.p, l), get(&v.ng, l));
                    if let Some(e) = emitter_hit(scene, prim[l], p, ng, z0, beta, &mut nonfinite) {
                        let sum = get(&st.sum, l) + e;
                        put(&mut st.sum, l, sum);
                    }
                }
            }
            // The joinings to the light points, their shadow rays, the BSDF samples and
            // roulette: the same steps in every lane.
            let (shadow, value, s_o, s_d, s_t, cont) = {
                use lane::{F, M, V, select, select_v};
                let zero = F::splat(0.0);
                let one = F::splat(1.0);
                let (p, ng, ns) = (V::of(&v.p), V::of(&v.ng), V::of(&v.ns));
                let dir = V::of(&st.d);
                let beta = V::of(&st.beta);
                let albedo = V::of(&v.albedo);
                let prev = V::of(&st.prev);
                let mut nv = [0.0f32; LANES];
                for l in 0..LANES {
                    nv[l] = st.nv[l] as f32;
                }
                // The vertex's robust origin on the side the ray came from, and
                // `Vertex::origin_towards`.
                let front = ng.dot(-dir).ge(zero);
                let origin = p.offset(select_v(front, ng, -ng));
                let towards = |w: V| {
                    let side = ng.dot(w).ge(zero);
                    select_v(front.same(side), origin, p.offset(select_v(side, ng, -ng)))
                };
                // (1,t): `connect::join_in` of the light point and this vertex.
                let (yp, yng, ybeta) = (V::of(&y.p), V::of(&y.ng), V::of(&y_beta));
                let d = p - yp;
                let d2 = d.dot(d);
                let w = d.normalize();
                let wn = -w;
                let c = yng.dot(w).max(zero);
                let wo = (prev - p).normalize();
                let (lo, li) = (wo.dot(ns), wn.dot(ns));
                let lit =
                    lo.gt(zero) & li.gt(zero) & consistent(ng, wo, lo) & consistent(ng, wn, li);
                let fz = albedo * F::splat(FRAC_1_PI) * li.abs();
                let fz = select_v(
                    lit,
                    fz,
                    V {
                        x: zero,
                        y: zero,
                        z: zero,
                    },
                );
                let val = ybeta * c * fz * beta / d2;
                let joined = M(has_light)
                    & !d2.eq(zero)
                    & !yng.dot(w).le(zero)
                    & !wn.dot(ng).le(zero)
                    & !c.le(zero)
                    & !val.max_element().le(zero);
                let shadow = M(hit) & joined;
                // Its shadow ray (`connect::visible`), from the light point (which keeps no
                // origin) to the vertex: `geometry::ray_between`.
                let o_y = yp.offset(select_v(yng.dot(d).ge(zero), yng, -yng));
                let o_z = towards(-d);
                let sd = o_z - o_y;
                let dist = sd.dot(sd).sqrt();
                let s_d = sd / dist;
                // The BSDF sample (`walk::scatter`, Lambert).
                let wol_z = (-dir).dot(ns);
                let (wiw, wz, pdf) = lane::cosine_sample(ns, F(nums[0]), F(nums[1]));
                let weight = albedo * F::splat(FRAC_1_PI) * (wz.abs() / pdf);
                let late = !F(nv).lt(F::splat(roulette_after as f32 - 1.0));
                let q = select(late, weight.max_element().min(one), one);
                let sampled = consistent(ng, -dir, wol_z)
                    & !wol_z.le(zero)
                    & !pdf.le(zero)
                    & consistent(ng, wiw, wz)
                    & !q.is_nan()
                    & !q.le(zero)
                    & !F(nums[3]).ge(q);
                let room = F(nv).lt(F::splat(max_vertices as f32 - 1.0));
                let cont = M(hit) & room & sampled;
                (beta * (weight / q)).store(&mut st.beta);
                towards(wiw).store(&mut st.o);
                wiw.store(&mut st.d);
                p.store(&mut st.prev);
                let (mut s_o, mut s_dd) = ([[0.0; LANES]; 3], [[0.0; LANES]; 3]);
                let mut value = [[0.0; LANES]; 3];
                o_y.store(&mut s_o);
                s_d.store(&mut s_dd);
                val.store(&mut value);
                (shadow.0, value, s_o, s_dd, dist.0, cont.0)
            };
            // The shadow rays and the estimates they let through, then the walks that end.
            for l in 0..LANES {
                if shadow[l] {
                    let ray = Ray::with_max(get(&s_o, l), get(&s_d, l), s_t[l]);
                    if scene.accel.unoccluded(&ray, counts) {
                        let weighted = get(&value, l) * 1.0f32;
                        if weighted.is_finite() {
                            let sum = get(&st.sum, l) + weighted;
                            put(&mut st.sum, l, sum);
                        } else {
                            nonfinite += 1;
                        }
                    }
                }
                if !st.live[l] {
                    continue;
                }
                if cont[l] {
                    st.nv[l] += 1;
                    continue;
                }
                let sum = get(&st.sum, l);
                if sum.is_finite() {
                    add(&mut row[st.x[l] as usize], sum);
                } else {
                    lost.nonfinite += 1;
                }
                start(&mut st, l, &mut next_x);
            }
        }
        lost.nonfinite += nonfinite;
    }
}

/// (0,2): the emitter that the camera ray of a lane hit, as `connect::join_in` takes it and
/// weighted 1, if it is finite (counted in `nonfinite` if it is not).
#[inline]
fn emitter_hit(
    scene: &Scene,
    prim: u32,
    p: Vec3,
    ng: Vec3,
    z0: Vec3,
    beta: Spectrum,
    nonfinite: &mut u64,
) -> Option<Spectrum> {
    let e = scene.emitter(prim)?;
    let w = (z0 - p).normalize();
    let le = scene.lights.emitters[e as usize].emission.le(ng, w);
    let value = beta * le;
    if value.max_element() <= 0.0 {
        return None;
    }
    let weighted = value * 1.0f32;
    if !weighted.is_finite() {
        *nonfinite += 1;
        return None;
    }
    Some(weighted)
}

/// Triangle `prim`'s vertices and unit normal into lane `l` of `t` (by coordinate: vertex k's
/// in `t[3k..3k + 3]`, the normal's in `t[9..12]`).
#[inline(always)]
fn triangle(scene: &Scene, prim: u32, t: &mut [[f32; LANES]; 12], l: usize) {
    let Shape::Triangle(tri) = scene.accel.shape(prim) else {
        unreachable!("Wavefront::new admits flat triangles only here")
    };
    for (k, v) in [tri.p[0], tri.p[1], tri.p[2], scene.accel.normal(prim)]
        .iter()
        .enumerate()
    {
        t[3 * k][l] = v.x;
        t[3 * k + 1][l] = v.y;
        t[3 * k + 2][l] = v.z;
    }
}

/// Lane `l` of three arrays of lanes, as a vector.
/// The paths in the lanes.
#[derive(Default)]
struct State {
    live: [bool; LANES],
    x: [u32; LANES],
    eye_seed: [u64; LANES],
    nee_seed: [u64; LANES],
    /// Vertices of the eye subpath so far (z0 included).
    nv: [u32; LANES],
    o: [[f32; LANES]; 3],
    d: [[f32; LANES]; 3],
    /// The previous vertex (z0 at first).
    prev: [[f32; LANES]; 3],
    beta: [[f32; LANES]; 3],
    sum: [[f32; LANES]; 3],
}

/// The vertices the lanes' rays found.
#[derive(Default)]
struct Surf {
    p: [[f32; LANES]; 3],
    ng: [[f32; LANES]; 3],
    ns: [[f32; LANES]; 3],
    albedo: [[f32; LANES]; 3],
}

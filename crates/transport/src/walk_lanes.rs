//! The random walks of many pixel samples side by side, for [`crate::joinings`]: the eye
//! subpaths (with their next-event numbers) or the light subpaths of a run of a row's samples
//! walked [`LANES`] at a time, stage by stage, so that the work of a bounce that is the same
//! for every walk (the sampler's sets of the `sobol` streams, and at Lambert vertices the
//! BSDF sample of the next direction, its weight and Russian roulette) is done over all lanes
//! in vector registers, and what differs per walk (traversal, the surface point, the vertex and
//! its densities, the scheme's say on walking on, other materials' samples) lane by lane. A
//! lane whose walk ends takes the next sample's, so the lanes stay full.
//!
//! It computes exactly what [`crate::walk::random_walk`] computes, in the same order per
//! subpath (the same subpaths to the bit, `tests/joinings.rs`); the caller checks that the
//! streams are `sobol` ones ([`SampleStream::sobol_state`]). The vertex a ray finds and the
//! scattering at non-Lambert vertices are `walk.rs`'s own steps (`walk::push_surface_vertex`,
//! `walk::scatter`); a change to the rest of the walk, to Lambert's sample or to the
//! sampler's sets must be made here too.

#![allow(clippy::needless_range_loop)] // lane-by-lane loops: index `l` of every array is lane `l`
use crate::lane::{self, F, LANES, M, V, consistent, get, put, select};
use crate::sampler::{sobol_set_hash, sobol_sets_lanes};
use crate::vertex::Vertex;
use crate::walk::{WalkLimits, push_surface_vertex, scatter};
use crate::weights::{SubpathView, WeightScheme};
use geometry::{Ray, RayCounts, RayKind, Vec2};
use radiometry::{Bsdf, Spectrum, TransportMode};
use scene::Scene;
use std::f32::consts::FRAC_1_PI;

/// A walk to take: its first ray and throughput, and the `sobol` seed and next set of its
/// stream and (eye walks) of its next-event stream ([`SampleStream::sobol_state`]).
///
/// [`SampleStream::sobol_state`]: crate::sampler::SampleStream::sobol_state
#[derive(Clone, Copy)]
pub(crate) struct Start {
    pub ray: Ray,
    pub beta: Spectrum,
    pub stream: (u64, u32),
    pub next_event: (u64, u32),
}

/// The walks' lanes between bounces.
#[derive(Default)]
struct State {
    live: [bool; LANES],
    /// The sample whose walk the lane takes.
    sample: [usize; LANES],
    seed: [u64; LANES],
    set: [u32; LANES],
    nee_seed: [u64; LANES],
    nee_set: [u32; LANES],
    camera: [bool; LANES],
    o: [[f32; LANES]; 3],
    d: [[f32; LANES]; 3],
    beta: [[f32; LANES]; 3],
}

/// Walks `starts[i]` (None: no walk) onward from `paths[i]`, which holds its start vertex,
/// as [`crate::walk::random_walk`] walks it in `mode` with `limits` under `scheme`, with index
/// `index_rev` (reversed) for every stream; the first ray of an eye walk counts as a camera
/// ray. Eye walks draw one set of next-event numbers per vertex they find into `nee[i]`
/// ([`crate::walk::NextEventDraws`]).
#[allow(clippy::too_many_arguments)]
pub(crate) fn walk(
    scene: &Scene,
    mode: TransportMode,
    index_rev: u32,
    limits: WalkLimits,
    scheme: &dyn WeightScheme,
    starts: &[Option<Start>],
    paths: &mut [Vec<Vertex>],
    mut nee: Option<&mut [Vec<(Vec2, f32)>]>,
    counts: &mut RayCounts,
) {
    let eye = mode == TransportMode::Radiance;
    let (first_kind, later_kind) = if eye {
        (RayKind::Camera, RayKind::EyeExtension)
    } else {
        (RayKind::LightExtension, RayKind::LightExtension)
    };
    let max_vertices = limits.max_vertices;
    let chooses = scene.lights.chooses();
    let mut st = State::default();
    let mut next = 0;
    // Starts the next walk in lane `l` (or leaves the lane empty).
    let start = |st: &mut State, l: usize, next: &mut usize, paths: &[Vec<Vertex>]| {
        st.live[l] = false;
        while *next < starts.len() {
            let i = *next;
            *next += 1;
            let Some(s) = starts[i] else { continue };
            if paths[i].len() >= max_vertices {
                continue;
            }
            st.live[l] = true;
            st.sample[l] = i;
            (st.seed[l], st.set[l]) = s.stream;
            (st.nee_seed[l], st.nee_set[l]) = s.next_event;
            st.camera[l] = eye;
            put(&mut st.o, l, s.ray.o);
            put(&mut st.d, l, s.ray.d);
            put(&mut st.beta, l, s.beta);
            return;
        }
    };
    for l in 0..LANES {
        start(&mut st, l, &mut next, paths);
    }
    let mut nums = [[0.0f32; LANES]; 8];
    // What the lanes read of the vertices that sample their next direction by Lambert.
    let (mut ns, mut ng, mut albedo) = ([[0.0; LANES]; 3], [[0.0; LANES]; 3], [[0.0; LANES]; 3]);
    while st.live.iter().any(|&b| b) {
        // The numbers of the vertex each ray finds, drawn before the traversal as the walk
        // draws them: the walk's set and (eye walks) the next-event set.
        let mut h = [0u64; LANES];
        let mut hn = [0u64; LANES];
        for l in 0..LANES {
            h[l] = sobol_set_hash(st.seed[l], st.set[l]);
            hn[l] = sobol_set_hash(st.nee_seed[l], st.nee_set[l]);
            st.set[l] = st.set[l].wrapping_add(1);
            st.nee_set[l] = st.nee_set[l].wrapping_add(1);
        }
        if eye {
            sobol_sets_lanes(index_rev, [&h, &hn], &mut nums);
        } else {
            sobol_sets_lanes(index_rev, [&h], &mut nums);
        }
        // Per lane: traversal, the vertex, its densities and whether the walk goes on; the
        // next direction of other materials than Lambert.
        let mut lambert = [false; LANES];
        let mut late = [false; LANES];
        for l in 0..LANES {
            if !st.live[l] {
                continue;
            }
            let i = st.sample[l];
            let path = &mut paths[i];
            let ray = Ray::new(get(&st.o, l), get(&st.d, l));
            let kind = if st.camera[l] { first_kind } else { later_kind };
            st.camera[l] = false;
            let hit = scene.accel.intersect(&ray, kind, counts);
            let goes_on = hit.is_some_and(|hit| {
                let sp = push_surface_vertex(scene, &ray, &hit, get(&st.beta, l), limits, path);
                let bsdf = scene.bsdf(hit.prim);
                if let Some(nee) = nee.as_deref_mut() {
                    let u_pos = Vec2::new(nums[4][l], nums[5][l]);
                    let u_sel = if chooses { nums[6][l] } else { 0.0 };
                    nee[i].push((u_pos, u_sel));
                }
                if path.len() >= max_vertices {
                    return false;
                }
                let view = SubpathView {
                    vertices: path,
                    scene,
                };
                let extend = if eye {
                    scheme.extends_eye(&view)
                } else {
                    scheme.extends_light(&view)
                };
                if !extend {
                    return false;
                }
                if let Bsdf::Lambert(b) = bsdf {
                    lambert[l] = true;
                    late[l] = limits.roulette && path.len() >= limits.roulette_after;
                    put(&mut ns, l, sp.ns);
                    put(&mut ng, l, sp.ng);
                    put(&mut albedo, l, b.albedo);
                    return true;
                }
                let u = (Vec2::new(nums[0][l], nums[1][l]), nums[2][l], nums[3][l]);
                let v = path.last().unwrap();
                let beta = get(&st.beta, l);
                match scatter(scene, v, ray.d, u, mode, limits, path.len(), beta) {
                    Some((r, beta)) => {
                        put(&mut st.o, l, r.o);
                        put(&mut st.d, l, r.d);
                        put(&mut st.beta, l, beta);
                        true
                    }
                    None => false,
                }
            });
            if !goes_on {
                start(&mut st, l, &mut next, paths);
            }
        }
        // The Lambert vertices' next directions: `walk::scatter`'s steps in every lane.
        let (wi, beta, cont) = {
            let zero = F::splat(0.0);
            let one = F::splat(1.0);
            let (ns, ng) = (V::of(&ns), V::of(&ng));
            let wo = -V::of(&st.d);
            let lo = wo.dot(ns);
            let (wi, wz, pdf) = lane::cosine_sample(ns, F(nums[0]), F(nums[1]));
            let mut weight = V::of(&albedo) * F::splat(FRAC_1_PI) * (wz.abs() / pdf);
            if !eye {
                weight = weight * lane::shading_normal_correction(wo, wi, ng, ns);
            }
            let q = select(M(late), weight.max_element().min(one), one);
            let cont = M(lambert)
                & consistent(ng, wo, lo)
                & !lo.le(zero)
                & !pdf.le(zero)
                & consistent(ng, wi, wz)
                & !q.is_nan()
                & !q.le(zero)
                & !F(nums[3]).ge(q);
            let mut w = [[0.0; LANES]; 3];
            let mut b = [[0.0; LANES]; 3];
            wi.store(&mut w);
            (V::of(&st.beta) * (weight / q)).store(&mut b);
            (w, b, cont.0)
        };
        for l in 0..LANES {
            if !lambert[l] {
                continue;
            }
            if cont[l] {
                // A Lambert walk goes on to the side it came from: the vertex's kept origin
                // (`Vertex::origin_towards`).
                let v = paths[st.sample[l]].last().unwrap();
                let d = get(&wi, l);
                put(&mut st.o, l, v.origin_towards(d));
                put(&mut st.d, l, d);
                put(&mut st.beta, l, get(&beta, l));
            } else {
                start(&mut st, l, &mut next, paths);
            }
        }
    }
}

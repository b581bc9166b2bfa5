//! The one random-walk routine that builds both subpaths: by the reciprocity of the
//! BSDF the eye subpath (radiance) and the light subpath (importance) are sampled by the same
//! algorithm, differing only in where they start and in the transport mode.
//!
//! Russian roulette is the paper's *subcritical pdf*: after sampling a direction with weight
//! `w = f·|cos θ|/pdf` (times the shading-normal correction on light subpaths), the walk
//! continues with probability `q = min(1, max channel of w · η²)` and divides the throughput by
//! `q`, where `η²` undoes the radiance compression of a refraction (1 elsewhere; it is not
//! absorption, and without it most eye paths would end on entering glass).
//! By default it applies from the first bounce on; `grdf render --roulette-depth k` starts it
//! once a subpath has k segments (Mitsuba's `rr_depth`), and optimal MIS starts it after the
//! paths it gathers (`WalkLimits::roulette_after`); it can be switched off
//! (`WalkLimits::roulette`, `grdf render --no-roulette`). For an importance-sampled Lambert
//! surface `q` is its albedo and the throughput stays unchanged. Continuation probabilities
//! are not part of the MIS densities (weights only need to sum to one).
//!
//! `crate::wavefront` takes the same steps for path tracing's eye walks in vector lanes (a
//! Lambert bounce, roulette, the next ray's origin): a change here must be made there too,
//! which `tests/wavefront.rs` (the same films to the bit) enforces.

use crate::sampler::SampleStream;
use crate::vertex::{Link, Vertex, VertexKind, robust_origin};
use crate::weights::{SubpathView, WeightScheme, pdf_area_both_ways, pdf_area_from};
use geometry::{Ray, RayCounts, RayKind, Vec2, Vec3, spawn_ray, spawn_ray_to};
use radiometry::bsdf::shading_normal_correction;
use radiometry::{Frame, Spectrum, TransportMode, warp};
use scene::Scene;

/// The BSDF of a surface vertex in world space: evaluation and density, with the shading-
/// normal adjoint correction for importance transport and the light-leak guard (a direction
/// counts only if the geometric and shading normals agree about its side). The shading frame
/// is built only for materials whose evaluation needs more than the cosines
/// ([`radiometry::Bsdf::reads_cosines_only`]). `crate::joinings` evaluates it for Lambert in
/// vector lanes by the same operations (`tests/joinings.rs`).
#[derive(Clone, Copy)]
pub struct SurfaceBsdf<'a> {
    pub bsdf: &'a radiometry::Bsdf,
    pub ns: Vec3,
    pub ng: Vec3,
    frame: Option<Frame>,
}

impl<'a> SurfaceBsdf<'a> {
    #[inline(always)]
    pub fn at(scene: &'a Scene, v: &Vertex) -> Self {
        let bsdf = scene.bsdf(v.prim);
        SurfaceBsdf {
            bsdf,
            ns: v.ns,
            ng: v.ng,
            frame: (!bsdf.reads_cosines_only()).then(|| Frame::from_z(v.ns)),
        }
    }

    /// The shading frame (`z` = shading normal).
    #[inline]
    pub fn frame(&self) -> Frame {
        self.frame.unwrap_or_else(|| Frame::from_z(self.ns))
    }

    /// `w` in local coordinates as far as the BSDF reads them (only `z` where it reads cosines
    /// only; `z` is `w·ns` either way).
    #[inline]
    fn local(&self, w: Vec3) -> Vec3 {
        match &self.frame {
            Some(f) => f.to_local(w),
            None => Vec3::new(0.0, 0.0, w.dot(self.ns)),
        }
    }

    #[inline(always)]
    fn consistent(&self, w: Vec3, local: Vec3) -> bool {
        (w.dot(self.ng) > 0.0) == (local.z > 0.0) && local.z != 0.0
    }

    /// `wo` and `wi` in local coordinates, or None where either is inconsistent (the
    /// light-leak guard).
    #[inline(always)]
    fn locals(&self, wo: Vec3, wi: Vec3) -> Option<(Vec3, Vec3)> {
        let (lo, li) = (self.local(wo), self.local(wi));
        (self.consistent(wo, lo) && self.consistent(wi, li)).then_some((lo, li))
    }

    /// [`SurfaceBsdf::f_cos`] given the local directions.
    #[inline(always)]
    fn f_cos_local(&self, wo: Vec3, wi: Vec3, lo: Vec3, li: Vec3, mode: TransportMode) -> Spectrum {
        self.cos_and_correction(wo, wi, li, self.bsdf.eval(lo, li, mode), mode)
    }

    /// `f` times `|wi·ns|` and, in importance mode, the adjoint correction.
    #[inline(always)]
    fn cos_and_correction(
        &self,
        wo: Vec3,
        wi: Vec3,
        li: Vec3,
        f: Spectrum,
        mode: TransportMode,
    ) -> Spectrum {
        let f = f * li.z.abs();
        match mode {
            TransportMode::Radiance => f,
            TransportMode::Importance => f * shading_normal_correction(wo, wi, self.ng, self.ns),
        }
    }

    /// `f(wo, wi) · |wi·ns|` (times the adjoint correction in importance mode), world space.
    #[inline]
    pub fn f_cos(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Spectrum {
        // A `match`, not `map_or`, which the compiler kept out of line.
        match self.locals(wo, wi) {
            Some((lo, li)) => self.f_cos_local(wo, wi, lo, li, mode),
            None => Spectrum::ZERO,
        }
    }

    /// A joining's evaluation at this vertex in one go: [`SurfaceBsdf::f_cos`]`(wo, wi,
    /// mode)`, and the solid-angle densities of sampling `wi` given `wo` (forward) and `wo`
    /// given `wi` (reverse), as two [`SurfaceBsdf::pdf`] calls would give them.
    #[inline(always)]
    pub fn eval_both_ways(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> (Spectrum, f32, f32) {
        match self.locals(wo, wi) {
            Some((lo, li)) => {
                let (f, fwd, rev) = self.bsdf.eval_both_ways(lo, li, mode);
                (self.cos_and_correction(wo, wi, li, f, mode), fwd, rev)
            }
            None => (Spectrum::ZERO, 0.0, 0.0),
        }
    }

    /// The solid-angle densities of sampling `wi` given `wo` and `wo` given `wi`, with one set-up.
    #[inline]
    pub fn pdf_both_ways(&self, wo: Vec3, wi: Vec3) -> (f32, f32) {
        match self.locals(wo, wi) {
            Some((lo, li)) => self.bsdf.pdf_both_ways(lo, li),
            None => (0.0, 0.0),
        }
    }

    /// Solid-angle density of sampling `wi` given `wo`, world space.
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        match self.locals(wo, wi) {
            Some((lo, li)) => self.bsdf.pdf(lo, li),
            None => 0.0,
        }
    }
}

/// How far a walk goes and what it records.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WalkLimits {
    /// Most vertices of the subpath, its start vertex included.
    pub max_vertices: usize,
    /// Russian roulette (the subcritical pdf); without it only `max_vertices`, absorption or
    /// leaving the scene end the walk.
    pub roulette: bool,
    /// Vertices the subpath must hold before roulette applies (0, 1 or 2: from the first
    /// bounce). Below it the walk goes on even where the throughput is zero, so that subpaths
    /// of up to this many vertices are sampled with exactly the densities the weights see
    /// (optimal MIS needs that; elsewhere such a walk costs at most this many rays).
    pub roulette_after: usize,
    /// Record the MIS densities `pdf_fwd` and `pdf_rev` (schemes that read no densities do not
    /// need them).
    pub densities: bool,
}

/// Extends `path` (which holds its start vertex) by tracing `ray` and sampling BSDFs until the
/// walk is absorbed, leaves the scene, `path` holds `limits.max_vertices` vertices, or `scheme`
/// says that no strategy using a longer subpath can get weight
/// ([`WeightScheme::extends_eye`] / [`WeightScheme::extends_light`]; `None`: walk on).
/// `first_kind` says how its first ray is counted. With `next_event` (eye walks), one set of
/// next-event numbers is drawn for each vertex the walk finds ([`NextEventDraws`]).
#[allow(clippy::too_many_arguments)]
pub fn random_walk(
    scene: &Scene,
    mut ray: Ray,
    mut beta: Spectrum,
    stream: &mut SampleStream,
    mode: TransportMode,
    first_kind: RayKind,
    limits: WalkLimits,
    scheme: Option<&dyn WeightScheme>,
    path: &mut Vec<Vertex>,
    counts: &mut RayCounts,
    mut next_event: Option<NextEventDraws<'_>>,
) {
    let later_kind = match mode {
        TransportMode::Radiance => RayKind::EyeExtension,
        TransportMode::Importance => RayKind::LightExtension,
    };
    let mut kind = first_kind;
    let max_vertices = limits.max_vertices;
    while path.len() < max_vertices {
        // The numbers of the bounce at the vertex this ray finds, drawn before the ray is
        // traced so that computing them overlaps with the traversal (the sampler's set is a
        // long chain of dependent multiplications); unused when the walk ends there. The
        // same for the next-event numbers of that vertex, which the estimator reads later.
        let nee = match next_event.as_mut() {
            Some(n) => {
                SampleStream::next_sets_of_both(stream, n.stream);
                Some(light_point_in_set(n.stream, &scene.lights))
            }
            None => {
                stream.align();
                None
            }
        };
        let u = stream.next_2d();
        let uc = stream.next_1d();
        let u_rr = stream.next_1d();
        let Some(hit) = scene.accel.intersect(&ray, kind, counts) else {
            break;
        };
        kind = later_kind;
        push_surface_vertex(scene, &ray, &hit, beta, limits, path);
        // After the densities: the estimator may weigh the vertex's strategies at once.
        if let (Some(n), Some(x)) = (next_event.as_mut(), nee) {
            (n.out)(path, x, counts);
        }
        if path.len() >= max_vertices {
            break;
        }
        if let Some(scheme) = scheme {
            let view = SubpathView {
                vertices: path,
                scene,
            };
            let extend = match mode {
                TransportMode::Radiance => scheme.extends_eye(&view),
                TransportMode::Importance => scheme.extends_light(&view),
            };
            if !extend {
                break;
            }
        }
        let v = path.last().unwrap();
        let numbers = (u, uc, u_rr);
        let Some((next, b)) = scatter(scene, v, ray.d, numbers, mode, limits, path.len(), beta)
        else {
            break;
        };
        (ray, beta) = (next, b);
    }
}

/// The walk's step at its newest vertex `v` (the subpath holding `len` vertices), reached
/// along `d`: the BSDF's sample of the next direction with the bounce's numbers (`u`, `uc`,
/// `u_rr`), Russian roulette, and the next ray with the throughput `beta` times the sample's
/// weight over the continuation probability; None where the walk ends there.
/// `crate::walk_lanes` takes this step for Lambert vertices in vector lanes by the same
/// operations, and calls this for the others.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn scatter(
    scene: &Scene,
    v: &Vertex,
    d: Vec3,
    (u, uc, u_rr): (Vec2, f32, f32),
    mode: TransportMode,
    limits: WalkLimits,
    len: usize,
    beta: Spectrum,
) -> Option<(Ray, Spectrum)> {
    let surf = SurfaceBsdf::at(scene, v);
    let frame = surf.frame();
    let wo = -d;
    let lo = frame.to_local(wo);
    if !surf.consistent(wo, lo) {
        return None;
    }
    let bs = surf.bsdf.sample(lo, u, uc, mode)?;
    let wi = frame.to_world(bs.wi);
    if bs.pdf <= 0.0 || !surf.consistent(wi, bs.wi) {
        return None;
    }
    let mut weight = bs.f * (bs.wi.z.abs() / bs.pdf);
    if mode == TransportMode::Importance {
        weight *= shading_normal_correction(wo, wi, surf.ng, surf.ns);
    }
    // The η² compression of radiance at a refraction is not absorption: it is divided out
    // of the continuation probability (pbrt's η scale), so paths are not killed for
    // entering glass.
    let q = if !limits.roulette || len < limits.roulette_after {
        1.0
    } else {
        (weight.max_element() * bs.eta_scale).min(1.0)
    };
    // `q` is NaN-safe: a NaN weight ends the walk.
    if q.is_nan() || q <= 0.0 || u_rr >= q {
        return None;
    }
    Some((Ray::new(v.origin_towards(wi), wi), beta * (weight / q)))
}

/// Appends the surface vertex that `ray` found at `hit`, with throughput `beta`, to `path`,
/// with its robust origin, its link to the vertex before and (where the walk keeps them) the
/// densities it fixes; returns its surface point. One step of [`random_walk`] and of
/// `crate::walk_lanes`' walks.
#[inline(always)]
pub(crate) fn push_surface_vertex(
    scene: &Scene,
    ray: &Ray,
    hit: &geometry::Hit,
    beta: Spectrum,
    limits: WalkLimits,
    path: &mut Vec<Vertex>,
) -> geometry::SurfacePoint {
    let sp = scene.accel.surface_point(ray, hit);
    let (origin, front) = robust_origin(sp.p, sp.ng, -ray.d);
    let link = match path.last() {
        Some(prev) if limits.densities => Link::to(sp.p, prev),
        _ => Link::NONE,
    };
    path.push(Vertex {
        kind: VertexKind::Surface,
        p: sp.p,
        ng: sp.ng,
        ns: sp.ns,
        prim: hit.prim,
        beta,
        pdf_fwd: 0.0,
        pdf_rev: 0.0,
        delta: scene.bsdf(hit.prim).is_delta(),
        origin,
        front,
        link,
    });
    // Densities for MIS are computed from the vertex positions (not from the offset ray
    // origins), by the same function the connections use, so that every strategy's density
    // of a path is computed from the same numbers.
    if limits.densities {
        record_densities(scene, path);
    }
    sp
}

/// Records the MIS densities that the walk's newest vertex x(m) fixes: its own forward
/// density from x(m−1), and the reverse density of x(m−2) from x(m−1) reached from x(m) (none
/// through a delta vertex). Kept out of line: walks without densities stay small.
#[inline(never)]
fn record_densities(scene: &Scene, path: &mut [Vertex]) {
    let m = path.len() - 1;
    if path[m - 1].delta {
        return;
    }
    if m >= 2 {
        let (fwd, rev) = pdf_area_both_ways(scene, &path[m - 2], &path[m - 1], &path[m]);
        path[m].pdf_fwd = fwd;
        path[m - 2].pdf_rev = rev;
    } else {
        path[m].pdf_fwd = pdf_area_from(scene, None, &path[m - 1], &path[m]);
    }
}

/// The numbers of next-event estimation at each eye vertex (a light point's position and the
/// light's choice, one set of the next-event stream per vertex, in the order of the vertices),
/// drawn by the eye walk before it traces the ray to the vertex, so that computing them
/// overlaps with the traversal as the walk's own numbers do.
pub struct NextEventDraws<'a> {
    pub stream: &'a mut SampleStream,
    /// Called with the subpath as soon as it holds a new vertex, that vertex's numbers and the
    /// walk's ray counts: the estimator keeps the numbers for later or estimates the vertex's
    /// strategies at once (`bdpt::estimate`), and those strategies' shadow rays then overlap
    /// the walk's next traversal. Out of line (a `dyn` call), so that the walk's loop stays
    /// small.
    #[allow(clippy::type_complexity)]
    pub out: &'a mut dyn FnMut(&[Vertex], (Vec2, f32), &mut RayCounts),
}

/// The eye subpath of film position `raster`: z0 (the pinhole or a point on a sensor,
/// [`crate::eye::start`]), then the walk; with `next_event`, the walk also draws the
/// next-event numbers of each vertex it finds ([`NextEventDraws`]).
#[allow(clippy::too_many_arguments)]
pub fn eye_subpath(
    scene: &Scene,
    raster: Vec2,
    stream: &mut SampleStream,
    limits: WalkLimits,
    scheme: Option<&dyn WeightScheme>,
    path: &mut Vec<Vertex>,
    counts: &mut RayCounts,
    next_event: Option<NextEventDraws<'_>>,
) {
    path.clear();
    let (z0, ray, beta) = crate::eye::start(scene, raster, stream);
    path.push(z0);
    random_walk(
        scene,
        ray,
        beta,
        stream,
        TransportMode::Radiance,
        RayKind::Camera,
        limits,
        scheme,
        path,
        counts,
        next_event,
    );
}

/// A vertex on an emitter from a light sample: the start of a light subpath or the light end of
/// next-event estimation. Its throughput is `Le / pdf_area`. It keeps no robust origin (most
/// next-event light points are never joined; [`light_subpath`] gives y0 one).
#[inline]
pub fn light_vertex(ls: &scene::LightSample) -> Vertex {
    let mut v = Vertex::camera(Vec3::ZERO);
    set_light_vertex(&mut v, ls);
    v
}

/// Makes `v` the [`light_vertex`] of `ls` field by field, in place: a vertex made whole and
/// then copied in was copied through the stack in pieces of other sizes than they were
/// written in, and next-event estimation waited on the copy (store forwarding). Every
/// field is named, so a new one cannot be left out.
#[inline]
pub fn set_light_vertex(v: &mut Vertex, ls: &scene::LightSample) {
    let Vertex {
        kind,
        p,
        ng,
        ns,
        prim,
        beta,
        pdf_fwd,
        pdf_rev,
        delta,
        origin,
        front,
        link,
    } = v;
    *kind = VertexKind::Light;
    *p = ls.point.p;
    *ng = ls.point.ng;
    *ns = ls.point.ng;
    *prim = ls.prim;
    *beta = ls.radiance / ls.pdf_area;
    *pdf_fwd = ls.pdf_area;
    *pdf_rev = 0.0;
    *delta = false;
    *origin = ls.point.p;
    *front = None;
    *link = Link::NONE;
}

/// The numbers of a point on an emitter ([`scene::Lights::sample`]) from the next set of
/// `stream`: [`light_point_in_set`], the set's second pair computed only where there is an
/// emitter to choose.
#[inline]
fn light_point_numbers(stream: &mut SampleStream, lights: &scene::Lights) -> (Vec2, f32) {
    if lights.chooses() {
        stream.align();
        light_point_in_set(stream, lights)
    } else {
        (stream.next_2d_alone(), 0.0)
    }
}

/// The numbers of a point on an emitter from the set `stream` has just started: its first
/// pair for the position and its third number for the choice of emitter where there is one
/// to choose (0 otherwise, which `Lights::sample` does not read).
#[inline]
fn light_point_in_set(stream: &mut SampleStream, lights: &scene::Lights) -> (Vec2, f32) {
    let u_pos = stream.next_2d();
    let u_sel = if lights.chooses() {
        stream.next_1d()
    } else {
        0.0
    };
    (u_pos, u_sel)
}

/// The light subpath: y0 on an emitter (chosen by power, uniform by area), a cosine-weighted
/// emission direction, then the walk in importance mode.
pub fn light_subpath(
    scene: &Scene,
    stream: &mut SampleStream,
    limits: WalkLimits,
    scheme: Option<&dyn WeightScheme>,
    path: &mut Vec<Vertex>,
    counts: &mut RayCounts,
) {
    if let Some((ray, beta)) = light_start(scene, stream, limits, path) {
        random_walk(
            scene,
            ray,
            beta,
            stream,
            TransportMode::Importance,
            RayKind::LightExtension,
            limits,
            scheme,
            path,
            counts,
            None,
        );
    }
}

/// The start of [`light_subpath`]: `path` cleared and given y0, and the walk's first ray and
/// throughput, None where there is no walk (no vertex allowed, no emitter, no direction).
pub(crate) fn light_start(
    scene: &Scene,
    stream: &mut SampleStream,
    limits: WalkLimits,
    path: &mut Vec<Vertex>,
) -> Option<(Ray, Spectrum)> {
    path.clear();
    // The point on the light (the 2-D stratified first two dimensions) and the light choice
    // from one 4-D set, the emission direction from the next, as every bounce takes its
    // numbers from one set (stratified for the first two sets).
    let (u_pos, u_sel) = light_point_numbers(stream, &scene.lights);
    let u_dir = stream.next_2d_alone();
    if limits.max_vertices == 0 {
        return None;
    }
    let ls = scene.lights.sample(&scene.accel, u_sel, u_pos)?;
    let mut y0 = light_vertex(&ls);
    // y0 starts the walk and may be joined at every eye vertex: it keeps its origin.
    (y0.origin, y0.front) = robust_origin(y0.p, y0.ng, y0.ng);
    path.push(y0);
    let local = warp::cosine_hemisphere(u_dir);
    let pdf_dir = warp::cosine_hemisphere_pdf(local.z);
    if pdf_dir <= 0.0 {
        return None;
    }
    let d = Frame::from_z(y0.ng).to_world(local);
    let beta = y0.beta * (local.z / pdf_dir);
    Some((Ray::new(y0.origin_towards(d), d), beta))
}

/// Incoherent rays as path tracing traces them, for measuring ray throughput: the extension
/// rays of independent-sampled eye subpaths of `scene` (unlimited depth, Russian roulette) and
/// one next-event shadow ray per surface vertex, until at least `count` extension rays (none
/// if 2²⁰ camera rays hit nothing).
pub fn path_traced_rays(scene: &Scene, count: usize, seed: u64) -> (Vec<Ray>, Vec<Ray>) {
    use crate::sampler::{SamplerKind, Stream};
    let (mut ext, mut shadow) = (Vec::new(), Vec::new());
    let mut path = Vec::new();
    let mut counts = RayCounts::default();
    let (w, h) = crate::eye::film_size(scene);
    let limits = WalkLimits {
        max_vertices: 64,
        roulette: true,
        roulette_after: 0,
        densities: false,
    };
    let mut k = 0u32;
    while ext.len() < count {
        let pixel = k % (w * h);
        let mut s = SampleStream::new(SamplerKind::Independent, seed, pixel, k, Stream::Eye);
        let mut l = SampleStream::new(SamplerKind::Independent, seed, pixel, k, Stream::NextEvent);
        k += 1;
        let r = Vec2::new((pixel % w) as f32, (pixel / w) as f32) + s.next_2d();
        eye_subpath(scene, r, &mut s, limits, None, &mut path, &mut counts, None);
        for pair in path.windows(2).skip(1) {
            let (a, b) = (&pair[0], &pair[1]);
            ext.push(spawn_ray(a.p, a.ng, (b.p - a.p).normalize()));
        }
        for v in path.iter().skip(1) {
            if let Some(ls) = scene.lights.sample(&scene.accel, l.next_1d(), l.next_2d()) {
                shadow.push(spawn_ray_to(v.p, v.ng, ls.point.p, ls.point.ng));
            }
        }
        if ext.is_empty() && k >= 1 << 20 {
            break; // the camera sees nothing: there are no such rays
        }
    }
    (ext, shadow)
}

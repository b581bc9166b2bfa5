//! The unweighted estimate `C*_{s,t} = α^L_s · c_{s,t} · α^E_t` of joining the light subpath
//! prefix y0…y(s−1) with the eye subpath prefix z0…z(t−1), split into the part
//! without visibility (cheap, evaluated first) and the shadow ray.
//!
//! With shading normals, the joining term uses shading cosines at both ends and the adjoint
//! correction at the light-subpath end (see `walk::SurfaceBsdf::f_cos`).
//!
//! `crate::wavefront` joins next-event light points to Lambert vertices in vector lanes by the
//! same steps (`tests/wavefront.rs` holds the two to the bit), and `crate::joinings` every
//! joining of the power weights on Lambert scenes (`tests/joinings.rs`).

use crate::vertex::{Vertex, VertexKind, area_along, solid_angle_to_area};
use crate::walk::SurfaceBsdf;
use crate::weights::JoinDensities;
use geometry::{RayCounts, Vec2, Vec3, ray_between};
use radiometry::{Spectrum, TransportMode};
use scene::Scene;

/// A joining of two subpaths before its visibility test.
#[derive(Clone, Copy, Debug)]
pub struct Joined {
    pub value: Spectrum,
    /// For t = 1 through the pinhole: where the path lands on the film (None: in the sample's
    /// own pixel).
    pub raster: Option<Vec2>,
}

/// What an end vertex `v` of a joining, an emitter or a surface, sends along the unit direction
/// `w` towards the other end (its BSDF times the cosine at the vertex; for the emitter end the
/// cosine and the one-sidedness), with the solid-angle densities of sampling `w`
/// at `v` (forward) and, for a surface vertex, of sampling the direction to its predecessor
/// from `w` (reverse): one evaluation for the estimate and its weight. Without `DENSITIES` only
/// what it sends.
#[inline(always)]
fn end<const DENSITIES: bool>(
    scene: &Scene,
    v: &Vertex,
    prev: Option<&Vertex>,
    w: Vec3,
    mode: TransportMode,
) -> (Spectrum, f32, Option<f32>) {
    match v.kind {
        // z0's end is `join_in`'s own (`eye::toward`, with the landing); a light subpath and
        // the eye vertices past z0 hold no camera vertex.
        VertexKind::Camera => unreachable!("z0's end is evaluated by join_in"),
        VertexKind::Light => {
            let c = v.ng.dot(w).max(0.0);
            (Spectrum::splat(c), c * std::f32::consts::FRAC_1_PI, None)
        }
        VertexKind::Surface => {
            let surf = SurfaceBsdf::at(scene, v);
            if DENSITIES {
                // The direction to the predecessor, which walks that record densities keep.
                let (f, fwd, rev) = surf.eval_both_ways(v.link.dir, w, mode);
                (f, fwd, Some(rev))
            } else {
                let prev = prev.expect("surface vertex has a predecessor");
                (surf.f_cos((prev.p - v.p).normalize(), w, mode), 0.0, None)
            }
        }
    }
}

/// True when `v` sends nothing along `w` because `w` lies below it: an emitter (one-sided) or a
/// one-sided material ([`radiometry::Bsdf::one_sided`]; with the light-leak guard a direction
/// counts only on the same side of both normals, and it tests `w·ng` as this does).
#[inline(always)]
fn below(scene: &Scene, v: &Vertex, w: Vec3) -> bool {
    match v.kind {
        VertexKind::Camera => false,
        VertexKind::Light => v.ng.dot(w) <= 0.0,
        VertexKind::Surface => w.dot(v.ng) <= 0.0 && scene.bsdf(v.prim).one_sided(),
    }
}

/// `C*_{s,t}` without the visibility factor, or None where it is zero. With `densities`, also
/// writes there the densities the joining changes, from the same evaluations (for the O(1)
/// power weights; bit-identical to [`crate::weights::join_densities`]) where it returns Some.
#[inline]
pub fn join(
    scene: &Scene,
    light: &[Vertex],
    eye: &[Vertex],
    densities: Option<&mut JoinDensities>,
) -> Option<Joined> {
    // Compiled twice, so that a joining without densities carries none of their code.
    match densities {
        None => join_in::<false>(scene, light, eye, &mut JoinDensities::default()),
        Some(out) => join_in::<true>(scene, light, eye, out),
    }
}

fn join_in<const DENSITIES: bool>(
    scene: &Scene,
    light: &[Vertex],
    eye: &[Vertex],
    out: &mut JoinDensities,
) -> Option<Joined> {
    let (s, t) = (light.len(), eye.len());
    debug_assert!(t >= 1 && s + t >= 2);
    if s == 0 {
        // (0,t): the eye subpath ends on an emitter.
        let z = &eye[t - 1];
        let e = scene.emitter(z.prim)?;
        let z2 = &eye[t - 2];
        let w = (z2.p - z.p).normalize();
        let le = scene.lights.emitters[e as usize].emission.le(z.ng, w);
        let value = z.beta * le;
        if value.max_element() <= 0.0 {
            return None;
        }
        if DENSITIES {
            // As the emitter end, z emits cosine-weighted towards z(t−2).
            let emit = z.ng.dot(w).max(0.0) * std::f32::consts::FRAC_1_PI;
            *out = JoinDensities {
                pe_y: 0.0,
                pe_yprev: None,
                pl_z: scene.lights.pdf_area(e),
                pl_zprev: Some(solid_angle_to_area(emit, z.p, z2.p, z2.ng)),
            };
        }
        return Some(Joined {
            value,
            raster: None,
        });
    }
    let (y, z) = (&light[s - 1], &eye[t - 1]);
    let yprev = s.checked_sub(2).map(|i| &light[i]);
    if t == 1 {
        // z0's end and where the path lands, from one projection.
        let (raster, we_cos, pdf) = crate::eye::toward(scene, z, (y.p - z.p).normalize())?;
        let z0_end = |_| (Spectrum::splat(we_cos), pdf, None);
        return join_ends::<DENSITIES>(scene, y, yprev, z, z0_end, raster, out);
    }
    let zprev = &eye[t - 2];
    let z_end = |w: Vec3| end::<DENSITIES>(scene, z, Some(zprev), -w, TransportMode::Radiance);
    join_ends::<DENSITIES>(scene, y, yprev, z, z_end, None, out)
}

/// [`join_in`] of the end vertices `y` and `z` (s, t ≥ 1), `z_end` evaluating `z`'s end
/// towards `-w` (compiled once for z0, once for the other eye vertices).
#[inline(always)]
fn join_ends<const DENSITIES: bool>(
    scene: &Scene,
    y: &Vertex,
    yprev: Option<&Vertex>,
    z: &Vertex,
    z_end: impl FnOnce(Vec3) -> (Spectrum, f32, Option<f32>),
    raster: Option<Vec2>,
    out: &mut JoinDensities,
) -> Option<Joined> {
    let d = z.p - y.p;
    let d2 = d.length_squared();
    if d2 == 0.0 {
        return None;
    }
    let w = d.normalize();
    // What is sure to send nothing along the joining is dropped before either end is
    // evaluated: the same side tests that the evaluations would make first.
    if below(scene, y, w) || below(scene, z, -w) {
        return None;
    }
    let (fy, y_fwd, y_rev) = end::<DENSITIES>(scene, y, yprev, w, TransportMode::Importance);
    if fy.max_element() <= 0.0 {
        return None;
    }
    let (fz, z_fwd, z_rev) = z_end(w);
    let value = y.beta * fy * fz * z.beta / d2;
    if value.max_element() <= 0.0 {
        return None;
    }
    if DENSITIES {
        // Towards a predecessor (where the end vertex has one: then it has a reverse density).
        let area = |pdf: Option<f32>, from: &Vertex| pdf.map(|p| from.link.area(p));
        *out = JoinDensities {
            // (`d = z.p − y.p`: the joining's own segment, either way.)
            pe_y: area_along(z_fwd, d, d2, y.ng),
            pe_yprev: area(y_rev, y),
            pl_z: area_along(y_fwd, d, d2, z.ng),
            pl_zprev: area(z_rev, z),
        };
    }
    Some(Joined { value, raster })
}

/// The shadow ray of a joining (s ≥ 1): true when the two end vertices see each other.
#[inline]
pub fn visible(scene: &Scene, y: &Vertex, z: &Vertex, counts: &mut RayCounts) -> bool {
    let d = z.p - y.p;
    let ray = ray_between(y.origin_towards(d), z.origin_towards(-d));
    scene.accel.unoccluded(&ray, counts)
}

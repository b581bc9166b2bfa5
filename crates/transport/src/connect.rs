//! The unweighted estimate `C*_{s,t} = α^L_s · c_{s,t} · α^E_t` of joining the light subpath
//! prefix y0…y(s−1) with the eye subpath prefix z0…z(t−1), split into the part
//! without visibility (cheap, evaluated first) and the shadow ray.
//!
//! With shading normals, the joining term uses shading cosines at both ends and the adjoint
//! correction at the light-subpath end (see `walk::SurfaceBsdf::f_cos`).

use crate::eye::Landing;
use crate::vertex::{Vertex, VertexKind};
use crate::walk::SurfaceBsdf;
use geometry::{RayCounts, Vec2, Vec3, spawn_ray_to};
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

/// What a vertex sends towards `q` (its BSDF times the cosine at the vertex; for the emitter
/// end the cosine and the one-sidedness; for the eye end `We · cos`).
#[inline]
fn toward(
    scene: &Scene,
    v: &Vertex,
    prev: Option<&Vertex>,
    q: Vec3,
    mode: TransportMode,
) -> Spectrum {
    let w = (q - v.p).normalize();
    match v.kind {
        VertexKind::Camera => Spectrum::splat(crate::eye::importance_cos(scene, v, w)),
        VertexKind::Light => Spectrum::splat(v.ng.dot(w).max(0.0)),
        VertexKind::Surface => {
            let prev = prev.expect("surface vertex has a predecessor");
            SurfaceBsdf::at(scene, v).f_cos((prev.p - v.p).normalize(), w, mode)
        }
    }
}

/// `C*_{s,t}` without the visibility factor, or None where it is zero.
pub fn join(scene: &Scene, light: &[Vertex], eye: &[Vertex]) -> Option<Joined> {
    let (s, t) = (light.len(), eye.len());
    debug_assert!(t >= 1 && s + t >= 2);
    if s == 0 {
        // (0,t): the eye subpath ends on an emitter.
        let z = &eye[t - 1];
        let e = scene.emitter(z.prim)?;
        let le = scene.lights.emitters[e as usize]
            .emission
            .le(z.ng, (eye[t - 2].p - z.p).normalize());
        let value = z.beta * le;
        return (value.max_element() > 0.0).then_some(Joined {
            value,
            raster: None,
        });
    }
    let (y, z) = (&light[s - 1], &eye[t - 1]);
    let raster = if t == 1 {
        match crate::eye::landing(scene, (y.p - z.p).normalize()) {
            Landing::At(r) => Some(r),
            Landing::OwnPixel => None,
            Landing::Outside => return None,
        }
    } else {
        None
    };
    let d2 = (y.p - z.p).length_squared();
    if d2 == 0.0 {
        return None;
    }
    let fy = toward(
        scene,
        y,
        s.checked_sub(2).map(|i| &light[i]),
        z.p,
        TransportMode::Importance,
    );
    if fy.max_element() <= 0.0 {
        return None;
    }
    let fz = toward(
        scene,
        z,
        t.checked_sub(2).map(|i| &eye[i]),
        y.p,
        TransportMode::Radiance,
    );
    let value = y.beta * fy * fz * z.beta / d2;
    (value.max_element() > 0.0).then_some(Joined { value, raster })
}

/// The shadow ray of a joining (s ≥ 1): true when the two end vertices see each other.
#[inline]
pub fn visible(scene: &Scene, y: &Vertex, z: &Vertex, counts: &mut RayCounts) -> bool {
    let ray = spawn_ray_to(y.p, y.ng, z.p, z.ng);
    scene.accel.unoccluded(&ray, counts)
}

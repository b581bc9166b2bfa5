//! Subpath vertices. Densities are stored as *area* densities (pbrt's convention): `pdf_fwd`
//! is the density of this vertex when sampled from its predecessor on the same subpath,
//! `pdf_rev` the density with which the next vertex would sample it walking the other way.
//! A delta vertex (a surface whose material scatters only by delta lobes: mirror, glass)
//! cannot be an endpoint of a connection; the densities of its neighbours with respect to it
//! (the next vertex's `pdf_fwd`, the previous one's `pdf_rev`) are 0, which the weights read
//! as "delta, cancels" (its own `pdf_fwd` is the ordinary density from its predecessor).

use geometry::{Vec3, facing, offset_ray_origin};
use radiometry::Spectrum;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VertexKind {
    /// The eye end z0: the pinhole, or a point on a sensor (then `prim` is the sensor's index
    /// and the normals are the sensor's; see `crate::eye`).
    Camera,
    /// A point on an emitter where a light subpath starts (y0).
    Light,
    /// A scattering event on a surface.
    Surface,
}

#[derive(Clone, Copy, Debug)]
pub struct Vertex {
    pub kind: VertexKind,
    pub p: Vec3,
    /// Geometric normal (zero for the pinhole).
    pub ng: Vec3,
    /// Shading normal (zero for the pinhole).
    pub ns: Vec3,
    /// Primitive the vertex lies on (`u32::MAX` for the pinhole, the sensor's index for z0 on
    /// a sensor).
    pub prim: u32,
    /// The subpath throughput α up to and including this vertex's position: for an eye subpath
    /// the factor multiplying the radiance arriving here, for a light subpath the importance-
    /// weighted power arriving here.
    pub beta: Spectrum,
    pub pdf_fwd: f32,
    pub pdf_rev: f32,
    /// The vertex is on a delta material (set when the vertex is made).
    pub delta: bool,
    /// The robust origin of rays leaving the vertex to the side it was reached from (or, for
    /// y0 and a sensor point, the side they face): `p` offset off its surface, computed once
    /// for the extension ray and every shadow ray that leave there
    /// ([`Vertex::origin_towards`]). `p` itself for the pinhole.
    pub origin: Vec3,
    /// The side of `origin`: `Some(true)` for that of `ng`; None where the vertex keeps no
    /// origin (a next-event light point, most of which are never joined: a shadow ray from
    /// it computes its own).
    pub front: Option<bool>,
    /// The segment back to the predecessor on the subpath, kept by walks that record densities
    /// ([`Link::NONE`] for z0 and y0, and on walks that record none).
    pub link: Link,
}

/// What a vertex keeps of the segment to its predecessor on its subpath, computed once when
/// the vertex is made, for every joining at the vertex that computes densities and for the
/// walk's densities: the unit direction there, `(prev.p − p).normalize()`, and what
/// [`solid_angle_to_area`] takes to turn a solid-angle density at the vertex towards the
/// predecessor into an area density there (the cosine at the predecessor and the squared
/// distance). The same bits as computing them at each use.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Link {
    pub dir: Vec3,
    pub cos_at_prev: f32,
    pub dist2: f32,
}

impl Link {
    /// No predecessor.
    pub const NONE: Link = Link {
        dir: Vec3::ZERO,
        cos_at_prev: 0.0,
        dist2: 0.0,
    };

    /// The link of a vertex at `p` whose predecessor is `prev`.
    #[inline]
    pub fn to(p: Vec3, prev: &Vertex) -> Link {
        let d = prev.p - p;
        let dist2 = d.length_squared();
        Link {
            dir: d.normalize(),
            // As `solid_angle_to_area(_, p, prev.p, prev.ng)` takes it (unused for dist2 = 0).
            cos_at_prev: cos_at(prev.ng, d, dist2),
            dist2,
        }
    }

    /// `solid_angle_to_area(pdf_dir, p, prev.p, prev.ng)`.
    #[inline]
    pub fn area(&self, pdf_dir: f32) -> f32 {
        if self.dist2 == 0.0 {
            0.0
        } else {
            pdf_dir * self.cos_at_prev / self.dist2
        }
    }
}

impl Vertex {
    /// z0 at the pinhole.
    pub fn camera(p: Vec3) -> Self {
        Vertex {
            kind: VertexKind::Camera,
            p,
            ng: Vec3::ZERO,
            ns: Vec3::ZERO,
            prim: u32::MAX,
            beta: Spectrum::ONE,
            pdf_fwd: 1.0,
            pdf_rev: 0.0,
            delta: false,
            // Offset by nothing, as `spawn_ray_to` offsets a zero normal (bit for bit).
            origin: offset_ray_origin(p, Vec3::ZERO),
            front: Some(true),
            link: Link::NONE,
        }
    }

    /// The robust origin of a ray leaving the vertex in direction `d`: the kept one on its own
    /// side, computed on the other (transmission) or where none is kept; the same bits as
    /// `geometry::spawn_ray(p, ng, d)`'s either way. Always inlined: small, and on the way of
    /// every shadow ray.
    #[inline(always)]
    pub fn origin_towards(&self, d: Vec3) -> Vec3 {
        if self.front == Some(self.ng.dot(d) >= 0.0) {
            self.origin
        } else {
            offset_ray_origin(self.p, facing(self.ng, d))
        }
    }

    pub fn is_surface(&self) -> bool {
        self.kind == VertexKind::Surface
    }
}

/// [`Vertex::origin`] and [`Vertex::front`] of a vertex at `p` with geometric normal `ng` whose
/// own side is the one `towards` points to.
#[inline]
pub fn robust_origin(p: Vec3, ng: Vec3, towards: Vec3) -> (Vec3, Option<bool>) {
    let front = ng.dot(towards) >= 0.0;
    (
        offset_ray_origin(p, if front { ng } else { -ng }),
        Some(front),
    )
}

/// Converts a solid-angle density at `from` for the direction to `to` into an area density at
/// `to` (`ng_to` zero for the camera, which has no surface).
#[inline]
pub fn solid_angle_to_area(pdf_dir: f32, from: Vec3, to: Vec3, ng_to: Vec3) -> f32 {
    let d = to - from;
    area_along(pdf_dir, d, d.length_squared(), ng_to)
}

/// [`solid_angle_to_area`] from `d = to − from` (or its negation: the same bits, the cosine
/// takes an absolute value) and its squared length, for callers that have them.
#[inline]
pub fn area_along(pdf_dir: f32, d: Vec3, dist2: f32, ng_to: Vec3) -> f32 {
    if dist2 == 0.0 {
        return 0.0;
    }
    pdf_dir * cos_at(ng_to, d, dist2) / dist2
}

/// The cosine at the far end of segment `d` (squared length `dist2`) with normal `ng_to`, as
/// the area densities take it: 1 where there is no surface (the pinhole's zero normal).
#[inline]
fn cos_at(ng_to: Vec3, d: Vec3, dist2: f32) -> f32 {
    if ng_to == Vec3::ZERO {
        1.0
    } else {
        (ng_to.dot(d) / dist2.sqrt()).abs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geometry::{spawn_ray, spawn_ray_to};

    /// The kept origin gives the rays `spawn_ray` and `spawn_ray_to` would give, bit for bit,
    /// whichever side a ray leaves to (points near the world origin, where the offset is
    /// absolute, and far from it; directions on both sides and in the surface's plane).
    #[test]
    fn kept_origins_are_the_spawned_ones() {
        let normals = [
            Vec3::Y,
            Vec3::new(0.3, -0.5, 0.8).normalize(),
            Vec3::new(-0.9, 0.1, 0.2).normalize(),
        ];
        let points = [
            Vec3::ZERO,
            Vec3::new(0.01, -0.02, 0.005),
            Vec3::new(1.5, -2.25, 300.0),
            Vec3::new(-1e4, 3.0, 0.5),
        ];
        let mut compared = 0;
        for &ng in &normals {
            let t = ng.any_orthonormal_vector();
            let dirs = [
                ng,
                -ng,
                t,
                -t,
                (ng + t).normalize(),
                (t - 0.5 * ng).normalize(),
            ];
            for &p in &points {
                for &seen_from in &dirs {
                    let (origin, front) = robust_origin(p, ng, seen_from);
                    let v = Vertex {
                        kind: VertexKind::Surface,
                        ng,
                        ns: ng,
                        prim: 0,
                        origin,
                        front,
                        ..Vertex::camera(p)
                    };
                    for &d in &dirs {
                        let o = v.origin_towards(d);
                        assert_eq!(
                            o.to_array().map(f32::to_bits),
                            spawn_ray(p, ng, d).o.to_array().map(f32::to_bits)
                        );
                        // The shadow ray to a point beyond (the pinhole: no offset there).
                        let q = p + 2.0 * d;
                        let d0 = q - p;
                        let w = Vertex::camera(q);
                        let a = geometry::ray_between(v.origin_towards(d0), w.origin_towards(-d0));
                        let b = spawn_ray_to(p, ng, q, Vec3::ZERO);
                        assert_eq!((a.o, a.d, a.t_max), (b.o, b.d, b.t_max));
                        compared += 1;
                    }
                }
            }
        }
        assert_eq!(compared, 3 * 4 * 6 * 6);
    }
}

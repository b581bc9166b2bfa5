//! Subpath vertices. Densities are stored as *area* densities (pbrt's convention): `pdf_fwd`
//! is the density of this vertex when sampled from its predecessor on the same subpath,
//! `pdf_rev` the density with which the next vertex would sample it walking the other way.
//! A delta vertex (a surface whose material scatters only by delta lobes: mirror, glass)
//! cannot be an endpoint of a connection; the densities of its neighbours with respect to it
//! (the next vertex's `pdf_fwd`, the previous one's `pdf_rev`) are 0, which the weights read
//! as "delta, cancels" (its own `pdf_fwd` is the ordinary density from its predecessor).

use geometry::Vec3;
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
        }
    }

    pub fn is_surface(&self) -> bool {
        self.kind == VertexKind::Surface
    }
}

/// Converts a solid-angle density at `from` for the direction to `to` into an area density at
/// `to` (`ng_to` zero for the camera, which has no surface).
#[inline]
pub fn solid_angle_to_area(pdf_dir: f32, from: Vec3, to: Vec3, ng_to: Vec3) -> f32 {
    let d = to - from;
    let dist2 = d.length_squared();
    if dist2 == 0.0 {
        return 0.0;
    }
    let cos = if ng_to == Vec3::ZERO {
        1.0
    } else {
        (ng_to.dot(d) / dist2.sqrt()).abs()
    };
    pdf_dir * cos / dist2
}

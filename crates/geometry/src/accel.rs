//! The bounding volume hierarchy over the scene's shapes ([`crate::wide_bvh`]), with
//! closest-hit and occlusion queries that count the rays they trace.

use crate::counters::{RayCounts, RayKind};
use crate::ray::Ray;
use crate::shape::{Shape, SurfacePoint, Triangle};
use crate::wide_bvh::WideBvh;
use glam::{Vec2, Vec3};

pub use crate::wide_bvh::Hit;

/// Shapes (in input order, for lookups by index, with their unit geometric normals computed
/// once) and the BVH over them.
pub struct Accel {
    shapes: Vec<Shape>,
    normals: Vec<Vec3>,
    bvh: WideBvh,
}

impl Accel {
    pub fn new(shapes: Vec<Shape>) -> Self {
        let normals = shapes
            .iter()
            .map(|s| match s {
                Shape::Triangle(t) => t.cross().normalize(),
                Shape::Sphere(_) => Vec3::ZERO,
            })
            .collect();
        let bvh = crate::bvh_build::build(&shapes);
        Accel {
            shapes,
            normals,
            bvh,
        }
    }

    /// The tree rays traverse.
    pub fn bvh(&self) -> &WideBvh {
        &self.bvh
    }

    pub fn shapes(&self) -> &[Shape] {
        &self.shapes
    }

    /// The unit geometric normal of triangle `prim` (zero for a sphere), as its surface points
    /// carry it.
    #[inline]
    pub fn normal(&self, prim: u32) -> Vec3 {
        self.normals[prim as usize]
    }

    pub fn shape(&self, prim: u32) -> &Shape {
        &self.shapes[prim as usize]
    }

    /// Closest hit along `ray` within `(0, ray.t_max)`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, kind: RayKind, counts: &mut RayCounts) -> Option<Hit> {
        counts.count(kind);
        self.bvh.closest(ray.o, ray.d, ray.t_max)
    }

    /// True when nothing lies on `ray` within `(0, ray.t_max)`.
    #[inline]
    pub fn unoccluded(&self, ray: &Ray, counts: &mut RayCounts) -> bool {
        counts.count(RayKind::Shadow);
        self.bvh.unoccluded(ray.o, ray.d, ray.t_max)
    }

    /// The surface point of a hit found by `intersect` for the same ray.
    #[inline]
    pub fn surface_point(&self, ray: &Ray, hit: &Hit) -> SurfacePoint {
        match &self.shapes[hit.prim as usize] {
            Shape::Triangle(tri) => {
                tri.point_with_normal(hit.b1, hit.b2, self.normals[hit.prim as usize])
            }
            Shape::Sphere(s) => s.point_at(ray.at(hit.t)),
        }
    }

    /// A point uniformly distributed by area on shape `prim` ([`Shape::sample`]).
    #[inline(always)]
    pub fn sample_point(&self, prim: u32, u: Vec2) -> SurfacePoint {
        match &self.shapes[prim as usize] {
            Shape::Triangle(tri) => {
                let (b1, b2) = Triangle::sample_barycentrics(u);
                tri.point_with_normal(b1, b2, self.normals[prim as usize])
            }
            Shape::Sphere(s) => s.sample(u),
        }
    }
}

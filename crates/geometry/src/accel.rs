//! The bounding volume hierarchy (obvhs compressed-wide BVH) over the scene's shapes, with
//! closest-hit and occlusion queries that count the rays they trace.

use crate::counters::{RayCounts, RayKind};
use crate::ray::Ray;
use crate::shape::{Shape, SurfacePoint};
use glam::Vec3A;
use obvhs::aabb::Aabb;
use obvhs::cwbvh::CwBvh;
use obvhs::ray::RayHit;

/// The closest hit of a ray: distance, the index of the shape (in input order) and, for
/// triangles, the barycentric coordinates of `p[1]` and `p[2]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f32,
    pub prim: u32,
    pub b1: f32,
    pub b2: f32,
}

/// Shapes and the BVH over them. Shapes are kept in input order (for lookups by index) and in
/// BVH leaf order (for traversal, which avoids one indirection per intersection test).
pub struct Accel {
    shapes: Vec<Shape>,
    ordered: Vec<Shape>,
    order: Vec<u32>,
    bvh: Option<CwBvh>,
}

impl Accel {
    pub fn new(shapes: Vec<Shape>) -> Self {
        if shapes.is_empty() {
            return Accel {
                shapes,
                ordered: Vec::new(),
                order: Vec::new(),
                bvh: None,
            };
        }
        let aabbs: Vec<Aabb> = shapes
            .iter()
            .map(|s| {
                let (lo, hi) = s.bounds();
                Aabb::new(Vec3A::from(lo), Vec3A::from(hi))
            })
            .collect();
        let bvh = crate::bvh_build::build(&aabbs);
        let order = bvh.primitive_indices.clone();
        let ordered = order.iter().map(|&i| shapes[i as usize]).collect();
        Accel {
            shapes,
            ordered,
            order,
            bvh: Some(bvh),
        }
    }

    pub fn shapes(&self) -> &[Shape] {
        &self.shapes
    }

    pub fn shape(&self, prim: u32) -> &Shape {
        &self.shapes[prim as usize]
    }

    /// Closest hit along `ray` within `(0, ray.t_max)`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, kind: RayKind, counts: &mut RayCounts) -> Option<Hit> {
        counts.count(kind);
        let bvh = self.bvh.as_ref()?;
        let r = obvhs::ray::Ray::new(Vec3A::from(ray.o), Vec3A::from(ray.d), 0.0, ray.t_max);
        let mut hit = RayHit::none();
        let (o, d) = (ray.o, ray.d);
        // The traversal accepts exactly the hits the closure reports below `tmax`, so the last
        // one reported is the closest: keep its barycentrics instead of intersecting again.
        let mut bary = (0.0f32, 0.0f32);
        let found = bvh.ray_traverse(r, &mut hit, |r, id| match &self.ordered[id] {
            Shape::Triangle(tri) => match tri.intersect(o, d, r.tmax) {
                Some((t, b1, b2)) => {
                    bary = (b1, b2);
                    t
                }
                None => f32::INFINITY,
            },
            s => s.intersect_t(o, d, r.tmax).unwrap_or(f32::INFINITY),
        });
        found.then(|| Hit {
            t: hit.t,
            prim: self.order[hit.primitive_id as usize],
            b1: bary.0,
            b2: bary.1,
        })
    }

    /// True when nothing lies on `ray` within `(0, ray.t_max)`.
    #[inline]
    pub fn unoccluded(&self, ray: &Ray, counts: &mut RayCounts) -> bool {
        counts.count(RayKind::Shadow);
        let Some(bvh) = self.bvh.as_ref() else {
            return true;
        };
        let r = obvhs::ray::Ray::new(Vec3A::from(ray.o), Vec3A::from(ray.d), 0.0, ray.t_max);
        let (o, d) = (ray.o, ray.d);
        bvh.ray_traverse_miss(r, |r, id| {
            self.ordered[id]
                .intersect_t(o, d, r.tmax)
                .unwrap_or(f32::INFINITY)
        })
    }

    /// The surface point of a hit found by `intersect` for the same ray.
    pub fn surface_point(&self, ray: &Ray, hit: &Hit) -> SurfacePoint {
        match &self.shapes[hit.prim as usize] {
            Shape::Triangle(tri) => tri.point(hit.b1, hit.b2),
            Shape::Sphere(s) => s.point_at(ray.at(hit.t)),
        }
    }
}

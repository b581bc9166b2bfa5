//! The bounding volume hierarchy (obvhs compressed-wide BVH) over the scene's shapes, with
//! closest-hit and occlusion queries that count the rays they trace.

use crate::counters::{RayCounts, RayKind};
use crate::ray::Ray;
use crate::shape::{Shape, Sphere, SurfacePoint, Triangle};
use glam::{Vec2, Vec3, Vec3A};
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

/// A shape as traversal tests it: a triangle by its first vertex and two edges (computed once,
/// as `Triangle::intersect` computes them, so the results are the same bits).
#[derive(Clone, Copy, Debug)]
enum Prim {
    Triangle { p0: Vec3, e1: Vec3, e2: Vec3 },
    Sphere(Sphere),
}

impl Prim {
    fn of(shape: &Shape) -> Prim {
        match shape {
            Shape::Triangle(t) => Prim::Triangle {
                p0: t.p[0],
                e1: t.p[1] - t.p[0],
                e2: t.p[2] - t.p[0],
            },
            Shape::Sphere(s) => Prim::Sphere(*s),
        }
    }

    /// `(t, b1, b2)` of the hit within `(0, t_max)` (barycentrics zero for spheres).
    #[inline(always)]
    fn intersect(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<(f32, f32, f32)> {
        match self {
            Prim::Triangle { p0, e1, e2 } => Triangle::intersect_edges(*p0, *e1, *e2, o, d, t_max),
            Prim::Sphere(s) => s.intersect(o, d, t_max).map(|t| (t, 0.0, 0.0)),
        }
    }
}

/// Shapes and the BVH over them. Shapes are kept in input order (for lookups by index, with
/// their unit geometric normals computed once) and in BVH leaf order as [`Prim`]s (for
/// traversal, which avoids one indirection per intersection test).
pub struct Accel {
    shapes: Vec<Shape>,
    normals: Vec<Vec3>,
    ordered: Vec<Prim>,
    order: Vec<u32>,
    bvh: Option<CwBvh>,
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
        if shapes.is_empty() {
            return Accel {
                shapes,
                normals,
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
        let ordered = order
            .iter()
            .map(|&i| Prim::of(&shapes[i as usize]))
            .collect();
        Accel {
            shapes,
            normals,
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
        let found = bvh.ray_traverse(r, &mut hit, |r, id| {
            match self.ordered[id].intersect(o, d, r.tmax) {
                Some((t, b1, b2)) => {
                    bary = (b1, b2);
                    t
                }
                None => f32::INFINITY,
            }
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
                .intersect(o, d, r.tmax)
                .map_or(f32::INFINITY, |h| h.0)
        })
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
    #[inline]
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

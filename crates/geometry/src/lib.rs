//! Geometry for grdf: rays, shapes (triangles with optional per-vertex shading normals,
//! analytic spheres), the bounding volume hierarchy over them (an eight-wide BVH of our own,
//! the SAH-optimal collapse of a binary one refined by obvhs's reinsertion optimiser, whose
//! boxes and triangles are tested eight at a time in [`lanes::F8`]: the crate's only `unsafe`,
//! AVX intrinsics compiled where the target has AVX),
//! closest-hit and occlusion queries, robust ray origins, uniform-by-area sampling of shapes,
//! and counters of rays traced by kind.
//!
//! May depend on: `glam`, `obvhs`. Nothing radiometric lives here: a surface point carries
//! positions and normals only; materials and emitters are attached by index in `scene`.

pub mod accel;
pub mod bvh_build;
pub mod counters;
pub mod lanes;
pub mod offset;
pub mod ray;
pub mod shape;
pub mod wide_bvh;

pub use accel::{Accel, Hit};
pub use counters::{RayCounts, RayKind};
pub use offset::{
    facing, offset_ray_origin, offset_ray_origin_lanes, ray_between, spawn_ray, spawn_ray_to,
};
pub use ray::Ray;
pub use shape::{Shape, Sphere, SurfacePoint, Triangle};

pub use glam::{Vec2, Vec3};

//! Robust ray origins: "A Fast and Robust Method for Avoiding Self-Intersection"
//! (Wächter & Binder, Ray Tracing Gems, ch. 6). The origin is moved off the surface along the
//! geometric normal by a few units in the last place of its coordinates (integer offset of the
//! float bits), with a small absolute offset near the world origin where ulps are tiny.

use crate::ray::Ray;
use glam::Vec3;

const ORIGIN: f32 = 1.0 / 32.0;
const FLOAT_SCALE: f32 = 1.0 / 65536.0;
const INT_SCALE: f32 = 256.0;

/// Offsets `p` along `n` (which must point to the side the ray leaves towards).
#[inline]
pub fn offset_ray_origin(p: Vec3, n: Vec3) -> Vec3 {
    // The same steps in every lane, without branches, so that they compile to vector code.
    let (p, n) = ([p.x, p.y, p.z, 0.0], [n.x, n.y, n.z, 0.0]);
    let mut out = [0.0f32; 4];
    for i in 0..4 {
        let of_i = (INT_SCALE * n[i]) as i32;
        let bits = p[i].to_bits() as i32;
        let step = if p[i] < 0.0 { -of_i } else { of_i };
        let moved = f32::from_bits(bits.wrapping_add(step) as u32);
        out[i] = if p[i].abs() < ORIGIN {
            p[i] + FLOAT_SCALE * n[i]
        } else {
            moved
        };
    }
    Vec3::new(out[0], out[1], out[2])
}

/// `n` turned to the side that direction `d` points to (`n` itself when `d` lies in its plane).
#[inline]
pub fn facing(n: Vec3, d: Vec3) -> Vec3 {
    if n.dot(d) >= 0.0 { n } else { -n }
}

/// A ray leaving the surface point `p` (geometric normal `ng`) in direction `d`.
#[inline]
pub fn spawn_ray(p: Vec3, ng: Vec3, d: Vec3) -> Ray {
    Ray::new(offset_ray_origin(p, facing(ng, d)), d)
}

/// A shadow ray from surface point `p0` (normal `n0`) to `p1` (normal `n1`; zero for a point
/// that is not on a surface, such as the pinhole). Both ends are offset towards each other and
/// the ray ends at the offset far end: what it may miss near either end is decided by the
/// robust offsets alone, as for the rays that find emitter hits (a relative shortening would
/// let an occluder close to a light through). (A zero normal offsets by nothing.)
#[inline]
pub fn spawn_ray_to(p0: Vec3, n0: Vec3, p1: Vec3, n1: Vec3) -> Ray {
    let d0 = p1 - p0;
    ray_between(
        offset_ray_origin(p0, facing(n0, d0)),
        offset_ray_origin(p1, facing(n1, -d0)),
    )
}

/// The shadow ray of [`spawn_ray_to`] from its two offset ends, for callers that keep the
/// offset origins of their points.
#[inline]
pub fn ray_between(o: Vec3, target: Vec3) -> Ray {
    let d = glam::Vec3A::from(target - o);
    let dist = d.length();
    Ray::with_max(o, Vec3::from(d / dist), dist)
}

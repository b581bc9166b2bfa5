//! Robust ray origins: "A Fast and Robust Method for Avoiding Self-Intersection"
//! (Wächter & Binder, Ray Tracing Gems, ch. 6). The origin is moved off the surface along the
//! geometric normal by a few units in the last place of its coordinates (integer offset of the
//! float bits), with a small absolute offset near the world origin where ulps are tiny.

use crate::ray::Ray;
use glam::Vec3;

const ORIGIN: f32 = 1.0 / 32.0;
const FLOAT_SCALE: f32 = 1.0 / 65536.0;
const INT_SCALE: f32 = 256.0;

/// Offsets `p` along `n` (which must point to the side the ray leaves towards): the three
/// coordinates as lanes of [`offset_ray_origin_lanes`], the same steps in every lane, without
/// branches, so that they compile to vector code.
#[inline]
pub fn offset_ray_origin(p: Vec3, n: Vec3) -> Vec3 {
    let out = offset_ray_origin_lanes([p.x, p.y, p.z, 0.0], [n.x, n.y, n.z, 0.0]);
    Vec3::new(out[0], out[1], out[2])
}

/// [`offset_ray_origin`] by coordinate in `L` lanes (coordinate `p[l]` of a point moved along
/// coordinate `n[l]` of its normal), also for callers that hold many points by coordinate.
/// The offset is `n` scaled and truncated to an integer number of units in the last place;
/// that integer is taken as `trunc` and the bits of a sum with 1.5·2²³ (exact below 2²² in
/// magnitude; a normal coordinate has at most 1), which compiles to vector code, where a
/// saturating `as i32` is expanded lane by lane. (A NaN normal moves nothing by bits.)
#[inline(always)]
pub fn offset_ray_origin_lanes<const L: usize>(p: [f32; L], n: [f32; L]) -> [f32; L] {
    const MAGIC: f32 = 12_582_912.0; // 1.5 · 2²³: the integers near 0 in its last bits
    const LIMIT: f32 = 4_194_304.0; // 2²²
    let mut out = [0.0f32; L];
    for i in 0..L {
        let x = (INT_SCALE * n[i]).trunc().clamp(-LIMIT, LIMIT);
        let of_i = if x.is_nan() {
            0
        } else {
            ((x + MAGIC).to_bits() as i32).wrapping_sub(MAGIC.to_bits() as i32)
        };
        let bits = p[i].to_bits() as i32;
        let step = if p[i] < 0.0 {
            of_i.wrapping_neg()
        } else {
            of_i
        };
        let moved = f32::from_bits(bits.wrapping_add(step) as u32);
        out[i] = if p[i].abs() < ORIGIN {
            p[i] + FLOAT_SCALE * n[i]
        } else {
            moved
        };
    }
    out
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The offset of one coordinate with the integer step a saturating `as i32` (Wächter &
    /// Binder's form).
    fn reference(p: f32, n: f32) -> f32 {
        let of_i = (INT_SCALE * n) as i32;
        let step = if p < 0.0 { of_i.wrapping_neg() } else { of_i };
        let moved = f32::from_bits((p.to_bits() as i32).wrapping_add(step) as u32);
        if p.abs() < ORIGIN {
            p + FLOAT_SCALE * n
        } else {
            moved
        }
    }

    /// The lanes, and so `offset_ray_origin`, give the reference's bits: points near the world
    /// origin (the absolute offset), far from it and of either sign, ±0, with unit normals of
    /// every direction and the normals' extremes (±1, ±0, tiny, NaN).
    #[test]
    fn lanes_are_the_scalar_offset() {
        let mut coords = vec![
            0.0f32, -0.0, 1e-30, -1e-30, 0.03125, -0.03125, 0.031, 1.0, -1.0,
        ];
        coords.extend([3.5e4, -2.75e7, f32::MAX, f32::MIN_POSITIVE, 0.5, -0.75]);
        let mut x = 0x1234_5678u32;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            x as f32 / u32::MAX as f32 * 2.0 - 1.0
        };
        let mut normals = vec![1.0f32, -1.0, 0.0, -0.0, 1e-7, -1e-7, 0.999_999_9, f32::NAN];
        for _ in 0..2000 {
            coords.push(next() * 10f32.powi((next() * 6.0) as i32));
            normals.push(next());
        }
        let mut compared = 0;
        for chunk_p in coords.chunks(4) {
            for chunk_n in normals.chunks(4) {
                let (k, m) = (chunk_p.len().min(chunk_n.len()), 4);
                let mut p = [0.5f32; 4];
                let mut n = [0.0f32; 4];
                p[..k].copy_from_slice(&chunk_p[..k]);
                n[..k].copy_from_slice(&chunk_n[..k]);
                let lanes = offset_ray_origin_lanes(p, n);
                for i in 0..m {
                    let r = reference(p[i], n[i]);
                    assert_eq!(lanes[i].to_bits(), r.to_bits(), "p {} n {}", p[i], n[i]);
                    let s = offset_ray_origin(Vec3::splat(p[i]), Vec3::splat(n[i]));
                    assert_eq!(s.to_array().map(f32::to_bits), [r.to_bits(); 3]);
                    compared += 1;
                }
            }
        }
        assert!(compared > 1_000_000);
    }
}

//! Sampling warps from the unit square to directions and their densities (solid angle).

use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_1_PI, PI};

/// Cosine-weighted direction on the hemisphere around +z (Malley's method, concentric disk).
#[inline(always)]
pub fn cosine_hemisphere(u: Vec2) -> Vec3 {
    let d = concentric_disk(u);
    let z = (1.0 - d.length_squared()).max(0.0).sqrt();
    Vec3::new(d.x, d.y, z)
}

#[inline]
pub fn cosine_hemisphere_pdf(cos_theta: f32) -> f32 {
    if cos_theta > 0.0 {
        cos_theta * FRAC_1_PI
    } else {
        0.0
    }
}

/// Cosine-weighted direction within the cone of half angle θc around +z (`sin2_max` = sin²θc):
/// the concentric disk scaled to radius sin θc and lifted to the hemisphere. Its density is
/// [`cosine_cone_pdf`].
#[inline]
pub fn cosine_cone(u: Vec2, sin2_max: f32) -> Vec3 {
    let d = concentric_disk(u) * sin2_max.sqrt();
    let z = (1.0 - d.length_squared()).max(0.0).sqrt();
    Vec3::new(d.x, d.y, z)
}

/// Solid-angle density of [`cosine_cone`]: cos θ / (π sin²θc) inside the cone.
#[inline]
pub fn cosine_cone_pdf(cos_theta: f32, cos_max: f32, sin2_max: f32) -> f32 {
    if cos_theta > cos_max.max(0.0) {
        cos_theta * FRAC_1_PI / sin2_max
    } else {
        0.0
    }
}

/// Shirley–Chiu concentric map of the unit square onto the unit disk.
#[inline(always)]
pub fn concentric_disk(u: Vec2) -> Vec2 {
    let o = 2.0 * u - Vec2::ONE;
    if o.x == 0.0 && o.y == 0.0 {
        return Vec2::ZERO;
    }
    // θ = π/4 · (y/x), or π/2 − π/4 · (x/y), whose cosine and sine are the sine and cosine
    // of π/4 · (x/y): one angle in [−π/4, π/4] either way.
    if o.x.abs() > o.y.abs() {
        let (sin, cos) = sin_cos_quarter(PI / 4.0 * (o.y / o.x));
        Vec2::new(o.x * cos, o.x * sin)
    } else {
        let (sin, cos) = sin_cos_quarter(PI / 4.0 * (o.x / o.y));
        Vec2::new(o.y * sin, o.y * cos)
    }
}

/// `(sin a, cos a)` for `|a| ≤ π/4` by their Taylor polynomials up to a⁹ and a¹⁰ (truncation
/// below 2·10⁻⁹; within one `f32` unit in the last place at 1, `tests/bsdf_values.rs`),
/// without the range reduction and library call of a general sine.
#[inline]
pub fn sin_cos_quarter(a: f32) -> (f32, f32) {
    let a2 = a * a;
    let sin = a
        * (1.0
            + a2 * (-1.0 / 6.0
                + a2 * (1.0 / 120.0 + a2 * (-1.0 / 5040.0 + a2 * (1.0 / 362_880.0)))));
    let cos = 1.0
        + a2 * (-0.5
            + a2 * (1.0 / 24.0
                + a2 * (-1.0 / 720.0 + a2 * (1.0 / 40_320.0 + a2 * (-1.0 / 3_628_800.0)))));
    (sin, cos)
}

/// Uniform direction on the unit sphere.
#[inline]
pub fn uniform_sphere(u: Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

pub const UNIFORM_SPHERE_PDF: f32 = 1.0 / (4.0 * PI);

/// Direction around +z with density ∝ cosⁿθ: `pdf = (n+1)/(2π) cosⁿθ` (the Phong lobe).
#[inline]
pub fn cos_power_lobe(u: Vec2, n: f32) -> Vec3 {
    let cos_theta = u.x.powf(1.0 / (n + 1.0));
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    Vec3::new(sin_theta * phi.cos(), sin_theta * phi.sin(), cos_theta)
}

#[inline]
pub fn cos_power_lobe_pdf(cos_theta: f32, n: f32) -> f32 {
    if cos_theta > 0.0 {
        (n + 1.0) * 0.5 * FRAC_1_PI * cos_theta.powf(n)
    } else {
        0.0
    }
}

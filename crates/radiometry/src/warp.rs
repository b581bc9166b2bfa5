//! Sampling warps from the unit square to directions and their densities (solid angle).

use glam::{Vec2, Vec3};
use std::f32::consts::{FRAC_1_PI, PI};

/// Cosine-weighted direction on the hemisphere around +z (Malley's method, concentric disk).
#[inline]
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
#[inline]
pub fn concentric_disk(u: Vec2) -> Vec2 {
    let o = 2.0 * u - Vec2::ONE;
    if o.x == 0.0 && o.y == 0.0 {
        return Vec2::ZERO;
    }
    let (r, theta) = if o.x.abs() > o.y.abs() {
        (o.x, PI / 4.0 * (o.y / o.x))
    } else {
        (o.y, PI / 2.0 - PI / 4.0 * (o.x / o.y))
    };
    Vec2::new(r * theta.cos(), r * theta.sin())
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

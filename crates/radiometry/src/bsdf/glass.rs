//! Smooth dielectric interface (delta reflection and refraction), two-sided: `wo.z > 0` means
//! the path is outside (on the side the shading normal points to), `wo.z < 0` inside.
//!
//! Reflection is chosen with probability equal to the exact unpolarised Fresnel reflectance F
//! (always under total internal reflection), refraction otherwise, so every sample's weight
//! `f |cos θi| / pdf` is 1, or `1/η_rel²` for refraction in radiance mode: radiance is
//! compressed by `η²` when it enters a denser medium, importance is not (Veach's thesis, ch. 5).

use crate::bsdf::{BsdfSample, TransportMode};
use crate::spectrum::Spectrum;
use glam::Vec3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Glass {
    /// Index of refraction of the interior relative to the exterior.
    pub eta: f32,
}

/// Exact unpolarised Fresnel reflectance of a dielectric interface. `cos_i` is the cosine of
/// the incident direction with the normal (negative: the direction is inside, and the relative
/// index becomes `1/eta`); `eta` is the interior index relative to the exterior. Returns 1 under
/// total internal reflection.
#[inline]
pub fn fresnel_dielectric(cos_i: f32, eta: f32) -> f32 {
    let (cos_i, eta) = if cos_i < 0.0 {
        ((-cos_i).min(1.0), 1.0 / eta)
    } else {
        (cos_i.min(1.0), eta)
    };
    let sin2_i = (1.0 - cos_i * cos_i).max(0.0);
    let sin2_t = sin2_i / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let r_par = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let r_perp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    (0.5 * (r_par * r_par + r_perp * r_perp)).clamp(0.0, 1.0)
}

impl Glass {
    /// A validated dielectric: `eta` finite and `> 0`. The message names the offending
    /// parameter; the caller adds the file and field.
    pub fn new(eta: f32) -> Result<Glass, String> {
        if !eta.is_finite() {
            return Err(format!("index of refraction eta = {eta} is not finite"));
        }
        if eta <= 0.0 {
            return Err(format!("index of refraction eta = {eta} must be > 0"));
        }
        Ok(Glass { eta })
    }

    /// Reflect (`uc < F`) or refract. Reflection: `f = F/|cos θi|`, pdf F. Refraction:
    /// `f = (1−F)/|cos θi|` (divided by `η_rel²` in radiance mode, `η_rel = eta` entering,
    /// `1/eta` leaving), pdf `1−F`. `None` for a grazing `wo` (`wo.z == 0`).
    #[inline]
    pub fn sample(&self, wo: Vec3, uc: f32, mode: TransportMode) -> Option<BsdfSample> {
        if wo.z == 0.0 || !wo.z.is_finite() {
            return None;
        }
        let entering = wo.z > 0.0;
        let eta_rel = if entering { self.eta } else { 1.0 / self.eta };
        let cos_o = wo.z.abs().min(1.0);
        let f_r = fresnel_dielectric(wo.z, self.eta);
        if uc < f_r {
            let wi = Vec3::new(-wo.x, -wo.y, wo.z);
            return Some(BsdfSample {
                wi,
                f: Spectrum::splat(f_r / cos_o),
                pdf: f_r,
                delta: true,
                eta_scale: 1.0,
            });
        }
        // Refraction (F < 1 here, so sin²θt < 1).
        let sin2_t = (1.0 - cos_o * cos_o).max(0.0) / (eta_rel * eta_rel);
        let cos_t = (1.0 - sin2_t).max(0.0).sqrt();
        if cos_t <= 0.0 {
            return None;
        }
        let sign = if entering { 1.0 } else { -1.0 };
        let wi = Vec3::new(-wo.x / eta_rel, -wo.y / eta_rel, -sign * cos_t);
        let pdf = 1.0 - f_r;
        let mut f = pdf / cos_t;
        let mut eta_scale = 1.0;
        if mode == TransportMode::Radiance {
            f /= eta_rel * eta_rel;
            eta_scale = eta_rel * eta_rel;
        }
        Some(BsdfSample {
            wi,
            f: Spectrum::splat(f),
            pdf,
            delta: true,
            eta_scale,
        })
    }
}

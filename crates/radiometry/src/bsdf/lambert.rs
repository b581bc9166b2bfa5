//! Lambertian (ideal diffuse) reflection, one-sided.
//!
//! `transport::wavefront` and `transport::joinings` evaluate and sample it in vector lanes by
//! the same operations (`tests/wavefront.rs` and `tests/joinings.rs` hold them to the bit): a
//! change here must be made there too.

use crate::bsdf::BsdfSample;
use crate::spectrum::Spectrum;
use crate::warp;
use glam::{Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lambert {
    pub albedo: Spectrum,
}

impl Lambert {
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Spectrum {
        if wo.z > 0.0 && wi.z > 0.0 {
            self.albedo * FRAC_1_PI
        } else {
            Spectrum::ZERO
        }
    }

    #[inline(always)]
    pub fn sample(&self, wo: Vec3, u: Vec2) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let wi = warp::cosine_hemisphere(u);
        let pdf = warp::cosine_hemisphere_pdf(wi.z);
        if pdf <= 0.0 {
            return None;
        }
        Some(BsdfSample {
            wi,
            f: self.albedo * FRAC_1_PI,
            pdf,
            delta: false,
            eta_scale: 1.0,
        })
    }

    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z > 0.0 {
            warp::cosine_hemisphere_pdf(wi.z)
        } else {
            0.0
        }
    }
}

//! Perfect mirror (delta reflection), one-sided, with an RGB reflectance.

use crate::bsdf::BsdfSample;
use crate::spectrum::Spectrum;
use glam::Vec3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mirror {
    /// Reflectance per channel, in `[0, 1]`.
    pub r: Spectrum,
}

impl Mirror {
    /// A validated mirror: every channel of `r` finite and in `[0, 1]`. The message names the
    /// offending parameter; the caller adds the file and field.
    pub fn new(r: Spectrum) -> Result<Mirror, String> {
        if !r.is_finite() {
            return Err(format!("mirror reflectance r = {r} is not finite"));
        }
        if r.min_element() < 0.0 {
            return Err(format!("mirror reflectance r = {r} has a negative channel"));
        }
        if r.max_element() > 1.0 {
            return Err(format!(
                "mirror reflectance r = {r} exceeds 1: the material would create energy"
            ));
        }
        Ok(Mirror { r })
    }

    /// `wi = (-wo.x, -wo.y, wo.z)`, `f = r / |cos θi|`, pdf 1 (the only lobe), delta.
    #[inline]
    pub fn sample(&self, wo: Vec3) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let wi = Vec3::new(-wo.x, -wo.y, wo.z);
        Some(BsdfSample {
            wi,
            f: self.r / wi.z,
            pdf: 1.0,
            delta: true,
            eta_scale: 1.0,
        })
    }
}

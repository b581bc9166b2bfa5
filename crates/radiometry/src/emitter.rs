//! Diffuse area emitters: one-sided, constant radiance towards the side the surface faces.

use crate::spectrum::Spectrum;
use glam::Vec3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiffuseEmitter {
    pub radiance: Spectrum,
}

impl DiffuseEmitter {
    /// Radiance leaving a point with geometric normal `ng` in direction `w`.
    #[inline]
    pub fn le(&self, ng: Vec3, w: Vec3) -> Spectrum {
        if ng.dot(w) > 0.0 {
            self.radiance
        } else {
            Spectrum::ZERO
        }
    }
}

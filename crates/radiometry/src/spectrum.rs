//! The spectrum type. Linear RGB today; every colour in grdf goes through this one name so that
//! a spectral version can replace it.

/// Linear RGB (Rec. 709 primaries), one value per channel.
pub type Spectrum = glam::Vec3;

/// Rec. 709 luminance.
#[inline]
pub fn luminance(s: Spectrum) -> f32 {
    0.2126 * s.x + 0.7152 * s.y + 0.0722 * s.z
}

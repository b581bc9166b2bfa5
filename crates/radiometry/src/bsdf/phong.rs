//! Lafortune & Willems' physically plausible modified Phong BRDF, one-sided:
//!
//! `f(wo, wi) = kd/π + ks (n+2)/(2π) cosⁿα`,
//!
//! α the angle between `wi` and the mirror reflection of `wo` about the shading normal, with
//! `cos α` clamped at 0. It is reciprocal (α is symmetric in `wo` and `wi`) and, for
//! `kd + ks ≤ 1` per channel, energy conserving: the `(n+2)/(2π)` factor makes the glossy lobe's
//! directional albedo exactly 1 at normal incidence and less elsewhere (the lobe is cut by the
//! horizon and tilted away from the normal).
//!
//! Sampling picks a lobe by its albedo (luminance of `kd` against luminance of `ks`), then a
//! cosine-weighted direction for the diffuse lobe or a `cosⁿ` direction around the mirror
//! direction for the glossy one. Glossy samples that fall below the horizon are discarded
//! (`sample` returns `None`); `pdf` is the density of the directions that are returned, i.e. the
//! mixture density on the upper hemisphere, so it integrates to less than 1 by the lost mass.

use crate::bsdf::BsdfSample;
use crate::frame::Frame;
use crate::spectrum::{Spectrum, luminance};
use crate::warp;
use glam::{Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;

/// Slack on `kd + ks ≤ 1` for f32 rounding of decimal inputs (a few ulps of 1).
pub const KD_KS_SUM_TOLERANCE: f32 = 1e-6;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Phong {
    /// Diffuse reflectance.
    pub kd: Spectrum,
    /// Glossy (specular) reflectance.
    pub ks: Spectrum,
    /// Phong exponent.
    pub n: f32,
}

impl Phong {
    /// A validated modified Phong BRDF. Rejects non-finite or negative `kd`, `ks` or `n` and
    /// `kd + ks > 1` in any channel (that material would create energy; a sum within
    /// [`KD_KS_SUM_TOLERANCE`] of 1 is accepted so that decimal inputs such as 0.3 + 0.7 are not
    /// refused for f32 rounding). The message names the offending parameter; the caller adds the
    /// file and field.
    pub fn new(kd: Spectrum, ks: Spectrum, n: f32) -> Result<Phong, String> {
        for (name, s) in [("kd", kd), ("ks", ks)] {
            if !s.is_finite() {
                return Err(format!("{name} = {s} is not finite"));
            }
            if s.min_element() < 0.0 {
                return Err(format!("{name} = {s} has a negative channel"));
            }
        }
        if !n.is_finite() {
            return Err(format!("Phong exponent n = {n} is not finite"));
        }
        if n < 0.0 {
            return Err(format!("Phong exponent n = {n} is negative"));
        }
        let sum = kd + ks;
        for (i, channel) in ["r", "g", "b"].iter().enumerate() {
            if sum[i] > 1.0 + KD_KS_SUM_TOLERANCE {
                return Err(format!(
                    "kd + ks = {sum} exceeds 1 in channel {channel}: the material would create \
                     energy (need kd + ks <= 1 per channel)"
                ));
            }
        }
        Ok(Phong { kd, ks, n })
    }

    /// Probability of sampling the glossy lobe: `lum(ks) / (lum(kd) + lum(ks))`, 0 when both
    /// are black.
    #[inline]
    pub fn glossy_probability(&self) -> f32 {
        let d = luminance(self.kd).max(0.0);
        let s = luminance(self.ks).max(0.0);
        let total = d + s;
        if total > 0.0 { s / total } else { 0.0 }
    }

    /// Mirror reflection of `wo` about the shading normal.
    #[inline]
    fn mirror(wo: Vec3) -> Vec3 {
        Vec3::new(-wo.x, -wo.y, wo.z)
    }

    /// `cosⁿα` clamped at zero (also for `n = 0`, so that `f` and `pdf` agree on the support).
    #[inline]
    fn lobe_cos_pow(&self, cos_alpha: f32) -> f32 {
        if cos_alpha > 0.0 {
            cos_alpha.min(1.0).powf(self.n)
        } else {
            0.0
        }
    }

    /// `f` from the clamped lobe term `cosⁿα` (shared by `eval` and `eval_pdf`).
    #[inline]
    fn f_from_lobe(&self, cos_pow: f32) -> Spectrum {
        self.kd * FRAC_1_PI + self.ks * ((self.n + 2.0) * 0.5 * FRAC_1_PI * cos_pow)
    }

    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Spectrum {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Spectrum::ZERO;
        }
        self.f_from_lobe(self.lobe_cos_pow(Self::mirror(wo).dot(wi)))
    }

    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        self.eval_pdf(wo, wi).1
    }

    /// `f` and the mixture pdf together (they share the lobe term).
    #[inline]
    fn eval_pdf(&self, wo: Vec3, wi: Vec3) -> (Spectrum, f32) {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return (Spectrum::ZERO, 0.0);
        }
        let c = self.lobe_cos_pow(Self::mirror(wo).dot(wi));
        let f = self.f_from_lobe(c);
        let ps = self.glossy_probability();
        let pdf = (1.0 - ps) * wi.z * FRAC_1_PI + ps * (self.n + 1.0) * 0.5 * FRAC_1_PI * c;
        (f, pdf)
    }

    /// `f(wo, wi)`, `pdf(wo, wi)` and `pdf(wi, wo)` with one lobe term: the mirror of `wo`
    /// dotted with `wi` and the mirror of `wi` dotted with `wo` are the same sums of the same
    /// products (a product's sign is the XOR of its factors' signs), so this is bit-identical
    /// to the three calls.
    #[inline(always)]
    pub fn eval_both_ways(&self, wo: Vec3, wi: Vec3) -> (Spectrum, f32, f32) {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return (Spectrum::ZERO, 0.0, 0.0);
        }
        let c = self.lobe_cos_pow(Self::mirror(wo).dot(wi));
        let (fwd, rev) = self.pdfs_from_lobe(wo, wi, c);
        (self.f_from_lobe(c), fwd, rev)
    }

    /// `pdf(wo, wi)` and `pdf(wi, wo)` with one lobe term (as [`Phong::eval_both_ways`]).
    #[inline(always)]
    pub fn pdf_both_ways(&self, wo: Vec3, wi: Vec3) -> (f32, f32) {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return (0.0, 0.0);
        }
        self.pdfs_from_lobe(wo, wi, self.lobe_cos_pow(Self::mirror(wo).dot(wi)))
    }

    /// The two mixture densities of `eval_pdf` from the clamped lobe term `c`.
    #[inline]
    fn pdfs_from_lobe(&self, wo: Vec3, wi: Vec3, c: f32) -> (f32, f32) {
        let ps = self.glossy_probability();
        let glossy = ps * (self.n + 1.0) * 0.5 * FRAC_1_PI * c;
        (
            (1.0 - ps) * wi.z * FRAC_1_PI + glossy,
            (1.0 - ps) * wo.z * FRAC_1_PI + glossy,
        )
    }

    /// Samples `wi`: the glossy lobe when `uc < glossy_probability()`, else the diffuse lobe.
    /// Returns the full `f` and the full mixture pdf; `None` below the horizon.
    #[inline]
    pub fn sample(&self, wo: Vec3, u: Vec2, uc: f32) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let wi = if uc < self.glossy_probability() {
            let local = warp::cos_power_lobe(u, self.n);
            Frame::from_z(Self::mirror(wo)).to_world(local)
        } else {
            warp::cosine_hemisphere(u)
        };
        if wi.z <= 0.0 {
            return None;
        }
        let (f, pdf) = self.eval_pdf(wo, wi);
        if pdf <= 0.0 || !pdf.is_finite() {
            return None;
        }
        Some(BsdfSample {
            wi,
            f,
            pdf,
            delta: false,
            eta_scale: 1.0,
        })
    }

    /// Upper bound on the directional albedo: `kd + ks`. Exact at normal incidence; at other
    /// angles the glossy lobe loses the part cut off by the horizon (and is weighted by a
    /// smaller cosine), so the true albedo is lower. No Monte Carlo estimate is made.
    #[inline]
    pub fn albedo(&self) -> Spectrum {
        self.kd + self.ks
    }

    /// Specularity `σ = lum(ks)/(lum(kd)+lum(ks)) · n/(n+n0)`: the glossy fraction of the
    /// reflectance times a saturation of the exponent, with `n0 > 0` the exponent at which the
    /// lobe counts as "half specular". 0 for black or purely diffuse materials (and for
    /// `n + n0 <= 0`), tends to the glossy fraction as `n → ∞`; clamped to `[0, 1]`.
    #[inline]
    pub fn specularity(&self, n0: f32) -> f32 {
        let denom = self.n + n0;
        let sharp = if denom > 0.0 { self.n / denom } else { 0.0 };
        (self.glossy_probability() * sharp).clamp(0.0, 1.0)
    }
}

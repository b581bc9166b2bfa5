//! The BSDF interface. Every material is a variant of [`Bsdf`] (an enum, so the hot loops pay
//! no dynamic dispatch) implemented in its own file. All directions are in the local shading
//! frame (`z` = shading normal) and point away from the surface: `wo` towards where the path
//! came from, `wi` towards where it goes next. The surfaces are one-sided unless a material
//! says otherwise (only [`Glass`] is two-sided): a `wo` below the shading hemisphere sees no
//! scattering.
//!
//! Materials: [`Lambert`] (σ = 0), [`Phong`] (Lafortune & Willems' modified Phong, glossy),
//! [`Mirror`] and [`Glass`] (delta, σ = 1).

mod glass;
mod lambert;
mod mirror;
mod phong;

pub use glass::{Glass, fresnel_dielectric};
pub use lambert::Lambert;
pub use mirror::Mirror;
pub use phong::{KD_KS_SUM_TOLERANCE, Phong};

use crate::spectrum::Spectrum;
use glam::{Vec2, Vec3};

/// What a subpath carries: radiance (eye subpaths) or importance (light subpaths). Only
/// non-reciprocal scattering (refraction) and shading normals treat the two differently.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TransportMode {
    Radiance,
    Importance,
}

/// A sampled direction. `f` is the BSDF value (for a delta lobe, the value that makes
/// `f · |cos θi| / pdf` the lobe's weight), `pdf` the solid-angle density (for a delta lobe, the
/// discrete probability of choosing it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BsdfSample {
    pub wi: Vec3,
    pub f: Spectrum,
    pub pdf: f32,
    pub delta: bool,
    /// The factor by which radiance transport compressed this sample's weight (`η_rel²` for a
    /// refraction in radiance mode, else 1): Russian roulette multiplies it back, since it is
    /// not absorption.
    pub eta_scale: f32,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bsdf {
    Lambert(Lambert),
    Phong(Phong),
    Mirror(Mirror),
    Glass(Glass),
}

impl Bsdf {
    /// `f(wo, wi)`; zero for delta materials.
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> Spectrum {
        let _ = mode;
        match self {
            Bsdf::Lambert(b) => b.eval(wo, wi),
            Bsdf::Phong(b) => b.eval(wo, wi),
            Bsdf::Mirror(_) | Bsdf::Glass(_) => Spectrum::ZERO,
        }
    }

    /// Samples `wi` given `wo`, from two uniform numbers for the direction and one for the
    /// choice of lobe. `None` when nothing is scattered (e.g. `wo` below a one-sided surface, or
    /// a glossy sample below the horizon). For non-delta materials the returned `f` and `pdf`
    /// equal `eval(wo, wi)` and `pdf(wo, wi)`. Always inlined: the walks' hot loop calls it
    /// from two places (the scalar walk and the walks in lanes' fallback), where plain `#[inline]`
    /// let the compiler keep it out of line, costing path tracing with MIS about 3 %.
    #[inline(always)]
    pub fn sample(&self, wo: Vec3, u: Vec2, uc: f32, mode: TransportMode) -> Option<BsdfSample> {
        match self {
            Bsdf::Lambert(b) => b.sample(wo, u),
            Bsdf::Phong(b) => b.sample(wo, u, uc),
            Bsdf::Mirror(b) => b.sample(wo),
            Bsdf::Glass(b) => b.sample(wo, uc, mode),
        }
    }

    /// Solid-angle density with which `sample` returns `wi` given `wo` (zero for delta lobes).
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        match self {
            Bsdf::Lambert(b) => b.pdf(wo, wi),
            Bsdf::Phong(b) => b.pdf(wo, wi),
            Bsdf::Mirror(_) | Bsdf::Glass(_) => 0.0,
        }
    }

    /// `eval(wo, wi, mode)`, `pdf(wo, wi)` and `pdf(wi, wo)` at once, bit-identical to the three
    /// calls (Phong computes its lobe term once for all three).
    #[inline(always)]
    pub fn eval_both_ways(&self, wo: Vec3, wi: Vec3, mode: TransportMode) -> (Spectrum, f32, f32) {
        let _ = mode;
        match self {
            Bsdf::Lambert(b) => (b.eval(wo, wi), b.pdf(wo, wi), b.pdf(wi, wo)),
            Bsdf::Phong(b) => b.eval_both_ways(wo, wi),
            Bsdf::Mirror(_) | Bsdf::Glass(_) => (Spectrum::ZERO, 0.0, 0.0),
        }
    }

    /// `pdf(wo, wi)` and `pdf(wi, wo)` at once, bit-identical to the two calls.
    #[inline(always)]
    pub fn pdf_both_ways(&self, wo: Vec3, wi: Vec3) -> (f32, f32) {
        match self {
            Bsdf::Lambert(b) => (b.pdf(wo, wi), b.pdf(wi, wo)),
            Bsdf::Phong(b) => b.pdf_both_ways(wo, wi),
            Bsdf::Mirror(_) | Bsdf::Glass(_) => (0.0, 0.0),
        }
    }

    /// True when `eval` and `pdf` read only the `z` components (cosines) of their arguments, so
    /// that callers may skip building the tangents of the shading frame (Lambert).
    #[inline]
    pub fn reads_cosines_only(&self) -> bool {
        matches!(self, Bsdf::Lambert(_))
    }

    /// True when `eval` is zero unless both directions lie above the surface (local `z > 0`):
    /// one-sided reflection (Lambert, Phong). Joinings use it to drop, before any evaluation,
    /// a direction below such a vertex's geometric normal (the light-leak guard of
    /// `transport::walk::SurfaceBsdf` ties the two normals' sides).
    #[inline]
    pub fn one_sided(&self) -> bool {
        match self {
            Bsdf::Lambert(_) | Bsdf::Phong(_) => true,
            Bsdf::Mirror(_) | Bsdf::Glass(_) => false,
        }
    }

    /// True when the material scatters only into discrete directions (mirror, glass): paths
    /// cannot be connected at such a vertex.
    #[inline]
    pub fn is_delta(&self) -> bool {
        match self {
            Bsdf::Lambert(_) | Bsdf::Phong(_) => false,
            Bsdf::Mirror(_) | Bsdf::Glass(_) => true,
        }
    }

    /// Directional-hemispherical reflectance for light leaving in `wo` (per channel). Exact for
    /// Lambert and Mirror; for Phong the upper bound `kd + ks` (exact at normal incidence); for
    /// Glass 1 (reflection plus transmission, importance mode; in radiance mode the transmitted
    /// part is further scaled by `1/η_rel²`).
    pub fn albedo(&self, wo: Vec3) -> Spectrum {
        let _ = wo;
        match self {
            Bsdf::Lambert(b) => b.albedo,
            Bsdf::Phong(b) => b.albedo(),
            Bsdf::Mirror(b) => b.r,
            Bsdf::Glass(_) => Spectrum::ONE,
        }
    }

    /// The degree of specularity σ ∈ [0, 1] of the paper's specularity-based weights:
    /// 0 for Lambert, 1 for delta materials; for glossy materials a function of the glossy
    /// fraction and exponent with the scheme's parameter `n0` (documented per material; Phong:
    /// `σ = lum(ks)/(lum(kd)+lum(ks)) · n/(n+n0)`, see [`Phong::specularity`]).
    pub fn specularity(&self, n0: f32) -> f32 {
        match self {
            Bsdf::Lambert(_) => 0.0,
            Bsdf::Phong(b) => b.specularity(n0),
            Bsdf::Mirror(_) | Bsdf::Glass(_) => 1.0,
        }
    }
}

/// Adjoint correction for shading normals on importance-carrying (light) subpaths (Veach's
/// thesis, §5.3): `|wo·ns| |wi·ng| / (|wo·ng| |wi·ns|)`, world-space directions. Radiance
/// subpaths need none.
#[inline(always)]
pub fn shading_normal_correction(wo: Vec3, wi: Vec3, ng: Vec3, ns: Vec3) -> f32 {
    let den = wo.dot(ng).abs() * wi.dot(ns).abs();
    if den == 0.0 {
        0.0
    } else if ns == ng {
        // Flat shading: the quotient of a number by itself (skipped, not approximated).
        1.0
    } else {
        wo.dot(ns).abs() * wi.dot(ng).abs() / den
    }
}

//! The emitters of a scene and how a light subpath (or next-event estimation) picks a point on
//! one: an emitter chosen with probability proportional to its power, a primitive of it
//! proportional to area, a point uniform on that primitive. The area density of a point on
//! emitter `e` is therefore `P(e) / area(e)`.

use geometry::{Accel, SurfacePoint, Vec2};
use radiometry::spectrum::luminance;
use radiometry::{DiffuseEmitter, Spectrum};

/// One emitter: a set of primitives sharing one radiance.
#[derive(Clone, Debug)]
pub struct Emitter {
    pub emission: DiffuseEmitter,
    pub prims: Vec<u32>,
    /// Cumulative areas of `prims`, last entry = total area.
    cdf: Vec<f32>,
    pub area: f32,
}

impl Emitter {
    pub fn new(emission: DiffuseEmitter, prims: Vec<u32>, accel: &Accel) -> Self {
        let (cdf, area) = area_cdf(&prims, accel);
        Emitter {
            emission,
            prims,
            cdf,
            area,
        }
    }

    /// Power of the emitter in the luminance of its radiance: `π · area · L`.
    pub fn power(&self) -> f32 {
        std::f32::consts::PI * self.area * luminance(self.emission.radiance)
    }
}

/// A point sampled on an emitter.
#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    pub point: SurfacePoint,
    pub prim: u32,
    pub emitter: u32,
    pub radiance: Spectrum,
    /// Area density of the point (`P(e) / area(e)`).
    pub pdf_area: f32,
}

#[derive(Clone, Debug, Default)]
pub struct Lights {
    pub emitters: Vec<Emitter>,
    /// Cumulative selection probabilities, last entry 1.
    cdf: Vec<f32>,
    pmf: Vec<f32>,
}

/// Cumulative areas of `prims` (last entry the total) and the total area.
pub(crate) fn area_cdf(prims: &[u32], accel: &Accel) -> (Vec<f32>, f32) {
    let mut cdf = Vec::with_capacity(prims.len());
    let mut total = 0.0f64;
    for &p in prims {
        total += accel.shape(p).area() as f64;
        cdf.push(total as f32);
    }
    (cdf, total as f32)
}

/// The entry of a cumulative table that `u` ∈ [0,1) falls in.
pub(crate) fn pick(cdf: &[f32], u: f32) -> usize {
    let total = *cdf.last().unwrap_or(&1.0);
    let x = u * total;
    cdf.partition_point(|&c| c <= x).min(cdf.len() - 1)
}

impl Lights {
    pub fn new(emitters: Vec<Emitter>) -> Self {
        let total: f64 = emitters.iter().map(|e| e.power() as f64).sum();
        let pmf: Vec<f32> = emitters
            .iter()
            .map(|e| (e.power() as f64 / total) as f32)
            .collect();
        let mut acc = 0.0f64;
        let cdf = emitters
            .iter()
            .map(|e| {
                acc += e.power() as f64 / total;
                acc as f32
            })
            .collect();
        Lights { emitters, cdf, pmf }
    }

    pub fn is_empty(&self) -> bool {
        self.emitters.is_empty()
    }

    /// Area density of a point on emitter `e` under [`Lights::sample`].
    #[inline]
    pub fn pdf_area(&self, e: u32) -> f32 {
        self.pmf[e as usize] / self.emitters[e as usize].area
    }

    /// A point on an emitter from one number for the choice and two for the position.
    #[inline]
    pub fn sample(&self, accel: &Accel, u_select: f32, u_pos: Vec2) -> Option<LightSample> {
        if self.emitters.is_empty() {
            return None;
        }
        let e = pick(&self.cdf, u_select);
        let em = &self.emitters[e];
        let i = pick(&em.cdf, u_select_remap(u_select, &self.cdf, e));
        let prim = em.prims[i];
        let point = accel.sample_point(prim, u_pos);
        Some(LightSample {
            point,
            prim,
            emitter: e as u32,
            radiance: em.emission.radiance,
            pdf_area: self.pdf_area(e as u32),
        })
    }
}

/// Reuses the selection number within the chosen interval of the emitter CDF.
#[inline]
pub(crate) fn u_select_remap(u: f32, cdf: &[f32], e: usize) -> f32 {
    let lo = if e == 0 { 0.0 } else { cdf[e - 1] };
    let hi = cdf[e];
    if hi > lo {
        ((u - lo) / (hi - lo)).clamp(0.0, 1.0 - f32::EPSILON)
    } else {
        0.5
    }
}

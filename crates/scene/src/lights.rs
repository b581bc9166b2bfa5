//! The emitters of a scene and how a light subpath (or next-event estimation) picks a point on
//! one: an emitter chosen with probability proportional to its power, a primitive of it
//! proportional to area, a point uniform on that primitive. The area density of a point on
//! emitter `e` is therefore `P(e) / area(e)`. The primitive is chosen by the position's second
//! number, which is then reused within the primitive's interval (as Mitsuba's mesh emitters
//! do), so that a stratified pair of position numbers is stratified over the whole emitter,
//! not over each of its triangles apart.

use geometry::{Accel, SurfacePoint, Vec2};
use radiometry::spectrum::luminance;
use radiometry::{DiffuseEmitter, Spectrum};

/// One emitter: a set of primitives sharing one radiance.
#[derive(Clone, Debug)]
pub struct Emitter {
    pub emission: DiffuseEmitter,
    pub prims: Vec<u32>,
    /// The areas of `prims` over the total.
    cdf: Cdf,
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
    /// The emitters' selection probabilities.
    cdf: Cdf,
    pmf: Vec<f32>,
}

/// A cumulative table of `n ≥ 1` entries: `c[i]` is the sum of the entries before entry `i`,
/// `c[n]` the total, so that entry `i` spans `[c[i], c[i+1])` (no special first entry).
#[derive(Clone, Debug, Default)]
pub(crate) struct Cdf(Vec<f32>);

impl Cdf {
    /// The entry that `u` ∈ [0,1) falls in (scaled by the total).
    #[inline]
    pub(crate) fn pick(&self, u: f32) -> usize {
        let c = &self.0[1..];
        let x = u * c[c.len() - 1];
        c.partition_point(|&v| v <= x).min(c.len() - 1)
    }

    /// `u` reused within entry `i`'s interval, for a table whose total is 1: in [0, 1), 0.5
    /// for an empty interval.
    #[inline]
    pub(crate) fn remap(&self, u: f32, i: usize) -> f32 {
        let (lo, hi) = (self.0[i], self.0[i + 1]);
        if hi > lo {
            ((u - lo) / (hi - lo)).clamp(0.0, 1.0 - f32::EPSILON)
        } else {
            0.5
        }
    }
}

/// The table of the areas of `prims` (not empty) over their total, and the total.
pub(crate) fn area_cdf(prims: &[u32], accel: &Accel) -> (Cdf, f32) {
    let mut sums = Vec::with_capacity(prims.len());
    let mut total = 0.0f64;
    for &p in prims {
        total += accel.shape(p).area() as f64;
        sums.push(total as f32);
    }
    let area = total as f32;
    let cdf = std::iter::once(0.0).chain(sums.into_iter().map(|c| c / area));
    (Cdf(cdf.collect()), area)
}

impl Lights {
    pub fn new(emitters: Vec<Emitter>) -> Self {
        let total: f64 = emitters.iter().map(|e| e.power() as f64).sum();
        let pmf: Vec<f32> = emitters
            .iter()
            .map(|e| (e.power() as f64 / total) as f32)
            .collect();
        let mut acc = 0.0f64;
        let cdf = std::iter::once(0.0).chain(emitters.iter().map(|e| {
            acc += e.power() as f64 / total;
            acc as f32
        }));
        Lights {
            cdf: Cdf(cdf.collect()),
            emitters,
            pmf,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.emitters.is_empty()
    }

    /// Whether [`Lights::sample`] has an emitter to choose (reads its `u_select`).
    #[inline]
    pub fn chooses(&self) -> bool {
        self.emitters.len() > 1
    }

    /// Area density of a point on emitter `e` under [`Lights::sample`].
    #[inline]
    pub fn pdf_area(&self, e: u32) -> f32 {
        self.pmf[e as usize] / self.emitters[e as usize].area
    }

    /// A point on an emitter from one number for the choice of emitter (read only where
    /// [`Lights::chooses`]) and two for the position on it (the second of which also picks the
    /// primitive).
    #[inline]
    pub fn sample(&self, accel: &Accel, u_select: f32, u_pos: Vec2) -> Option<LightSample> {
        let (e, prim, u) = self.choose(u_select, u_pos)?;
        let em = &self.emitters[e as usize];
        let point = accel.sample_point(prim, u);
        Some(LightSample {
            point,
            prim,
            emitter: e,
            radiance: em.emission.radiance,
            pdf_area: self.pdf_area(e),
        })
    }

    /// The choices of [`Lights::sample`]: the emitter, its primitive and the numbers of the
    /// point on that primitive (`accel.sample_point(prim, u)` is the point), None without
    /// emitters. Always inlined: path tracing in lanes calls it for one lane after another.
    #[inline(always)]
    pub fn choose(&self, u_select: f32, u_pos: Vec2) -> Option<(u32, u32, Vec2)> {
        if self.emitters.is_empty() {
            return None;
        }
        let e = self.cdf.pick(u_select);
        let em = &self.emitters[e];
        // The second number picks the primitive: the first one's square root (the triangle
        // warp's) does not wait for the choice.
        let i = em.cdf.pick(u_pos.y);
        let uy = em.cdf.remap(u_pos.y, i);
        Some((e as u32, em.prims[i], Vec2::new(u_pos.x, uy)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geometry::{Shape, Triangle, Vec3};
    use radiometry::Spectrum;

    /// A table with an empty entry: every `u` lands in a non-empty entry, and is reused within
    /// it as a number in [0, 1) that is 0 at the entry's start.
    #[test]
    fn cdf_picks_and_reuses_within_entries() {
        let cdf = Cdf(vec![0.0, 0.25, 0.25, 1.0]);
        for (u, entry, reused) in [
            (0.0, 0, 0.0),
            (0.125, 0, 0.5),
            (0.25, 2, 0.0),
            (0.625, 2, 0.5),
        ] {
            assert_eq!(cdf.pick(u), entry, "u = {u}");
            assert_eq!(cdf.remap(u, entry), reused, "u = {u}");
        }
        let last = 1.0 - f32::EPSILON / 2.0;
        assert_eq!(cdf.pick(last), 2);
        assert!(cdf.remap(last, 2) < 1.0);
        assert_eq!(cdf.remap(0.3, 1), 0.5, "an empty entry");
    }

    /// One emitter of two triangles of areas 1 and 3: a stratified grid of position numbers
    /// (n × n cells, one point each) puts exactly a quarter of its points on the small triangle
    /// (the primitive's choice reuses a position number, so the grid's strata are shared out
    /// by area), and every point lies on the triangle it is reported on.
    #[test]
    fn a_stratified_grid_is_shared_out_over_the_emitter_by_area() {
        let small = Triangle::new(Vec3::ZERO, Vec3::X, Vec3::new(0.0, 2.0, 0.0));
        let large = Triangle::new(
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(5.0, 0.0, 0.0),
            Vec3::new(2.0, 2.0, 0.0),
        );
        let accel = Accel::new(vec![Shape::Triangle(small), Shape::Triangle(large)]);
        let emission = DiffuseEmitter {
            radiance: Spectrum::ONE,
        };
        let lights = Lights::new(vec![Emitter::new(emission, vec![0, 1], &accel)]);
        assert!(!lights.chooses());
        let n = 64;
        let mut on_small = 0;
        for i in 0..n {
            for j in 0..n {
                let u = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
                let ls = lights.sample(&accel, 0.0, u).unwrap();
                let p = ls.point.p;
                if ls.prim == 0 {
                    on_small += 1;
                    assert!(
                        p.x >= 0.0 && p.x <= 1.0 && p.y <= 2.0 - 2.0 * p.x + 1e-5,
                        "{p}"
                    );
                } else {
                    assert!(
                        p.x >= 2.0 && p.y <= 2.0 - 2.0 * (p.x - 2.0) / 3.0 + 1e-5,
                        "{p}"
                    );
                }
                assert_eq!(ls.pdf_area, 0.25);
            }
        }
        assert_eq!(on_small, n * n / 4);
    }
}

//! Shared helpers for the radiometry integration tests: a small deterministic RNG, direction
//! helpers, Gauss–Legendre quadrature and a chi-square goodness-of-fit harness for direction
//! samplers (in the style of Mitsuba's and pbrt's BSDF tests).
#![allow(dead_code)]

use glam::{Vec2, Vec3};
use statrs::distribution::{ChiSquared, ContinuousCDF};
use std::f64::consts::PI;

/// SplitMix64 (Steele, Lea & Flood 2014): tiny, fast, good enough for tests, fully deterministic.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed ^ 0x5DEE_CE66_D1CE_4E5B)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in the *open* interval (0, 1) on a 2⁻²³ grid (offset by half a step), so that no
    /// warp ever sees an exact 0 or 1 (where e.g. the concentric map lands on the horizon).
    pub fn f32(&mut self) -> f32 {
        ((self.next_u64() >> 41) as f32 + 0.5) * (1.0 / (1u64 << 23) as f32)
    }

    /// Uniform in [0, 1) with 53 bits.
    pub fn f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    pub fn vec2(&mut self) -> Vec2 {
        Vec2::new(self.f32(), self.f32())
    }

    /// Uniform direction on the upper hemisphere (z > 0).
    pub fn upper_hemisphere(&mut self) -> Vec3 {
        loop {
            let z = self.f64();
            let phi = 2.0 * PI * self.f64();
            let r = (1.0 - z * z).max(0.0).sqrt();
            let w = Vec3::new((r * phi.cos()) as f32, (r * phi.sin()) as f32, z as f32);
            if w.z > 1e-4 {
                return w.normalize();
            }
        }
    }
}

/// Unit direction from polar angle θ (from +z) and azimuth φ (radians).
pub fn dir(theta: f64, phi: f64) -> Vec3 {
    dir_cos(theta.cos(), phi)
}

/// Unit direction from cos θ and φ.
pub fn dir_cos(cos_theta: f64, phi: f64) -> Vec3 {
    let c = cos_theta.clamp(-1.0, 1.0);
    let s = (1.0 - c * c).max(0.0).sqrt();
    Vec3::new((s * phi.cos()) as f32, (s * phi.sin()) as f32, c as f32)
}

/// `|a − b| ≤ rel · max(|a|, |b|)` (plus a tiny absolute floor for values near zero).
pub fn close(a: f32, b: f32, rel: f32) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()) + 1e-30
}

/// Per-test significance level for `m` tests at family-wise level `alpha` (Šidák).
pub fn sidak(alpha: f64, m: usize) -> f64 {
    1.0 - (1.0 - alpha).powf(1.0 / m as f64)
}

/// Gauss–Legendre nodes and weights on [-1, 1] (Newton iteration on Pₙ).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n.div_ceil(2) {
        let mut z = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 0 { 1.0 } else { p1 };
            let pn1 = if n == 1 { 1.0 } else { p0 };
            dp = n as f64 * (z * pn - pn1) / (z * z - 1.0);
            let dz = pn / dp;
            z -= dz;
            if dz.abs() < 1e-15 {
                break;
            }
        }
        x[i] = -z;
        x[n - 1 - i] = z;
        let wi = 2.0 / ((1.0 - z * z) * dp * dp);
        w[i] = wi;
        w[n - 1 - i] = wi;
    }
    (x, w)
}

/// A grid over the whole sphere in (cos θ, φ − φ0), with arbitrary sorted edges; the horizon
/// cos θ = 0 is always an edge of the coarse part. Measure `dω = d(cos θ) dφ`.
#[derive(Clone, Debug)]
pub struct Binning {
    pub cos_edges: Vec<f64>,
    pub phi_edges: Vec<f64>,
    pub phi0: f64,
}

fn dedup_sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let mut out: Vec<f64> = Vec::with_capacity(v.len());
    for e in v {
        if out.last().is_none_or(|&l| e - l > 1e-9) {
            out.push(e);
        }
    }
    out
}

impl Binning {
    /// `nc` uniform bins in cos θ over [-1, 1] (use an even number so that the horizon is an
    /// edge) by `np` uniform bins in φ.
    pub fn uniform(nc: usize, np: usize, phi0: f64) -> Self {
        let cos_edges = (0..=nc).map(|k| (2 * k) as f64 / nc as f64 - 1.0).collect();
        let phi_edges = (0..=np).map(|k| 2.0 * PI * k as f64 / np as f64).collect();
        Binning {
            cos_edges,
            phi_edges,
            phi0,
        }
    }

    /// The uniform grid refined around a narrow lobe centred at polar angle `theta_c` and
    /// relative azimuth π (i.e. absolute azimuth φ0 + π), of angular width `width` (radians,
    /// about one standard deviation): `k` extra bins over ±`span`·width in θ and (where the
    /// lobe does not wrap around the pole) in φ.
    pub fn around_lobe(
        nc: usize,
        np: usize,
        phi0: f64,
        theta_c: f64,
        width: f64,
        span: f64,
        k: usize,
    ) -> Self {
        let mut b = Binning::uniform(nc, np, phi0);
        let t0 = (theta_c - span * width).max(0.0);
        let t1 = (theta_c + span * width).min(PI);
        for i in 0..=k {
            let t = t0 + (t1 - t0) * i as f64 / k as f64;
            b.cos_edges.push(t.cos());
        }
        let s = theta_c.sin();
        if s > 0.0 && span * width / s < 0.9 * PI {
            let half = span * width / s;
            for i in 0..=k {
                b.phi_edges
                    .push(PI - half + 2.0 * half * i as f64 / k as f64);
            }
        }
        b.cos_edges = dedup_sorted(b.cos_edges);
        b.phi_edges = dedup_sorted(b.phi_edges);
        b
    }

    pub fn n_cos(&self) -> usize {
        self.cos_edges.len() - 1
    }

    pub fn n_phi(&self) -> usize {
        self.phi_edges.len() - 1
    }

    pub fn cells(&self) -> usize {
        self.n_cos() * self.n_phi()
    }

    fn rel_phi(&self, w: Vec3) -> f64 {
        let phi = (w.y as f64).atan2(w.x as f64) - self.phi0;
        phi.rem_euclid(2.0 * PI)
    }

    pub fn index(&self, w: Vec3) -> usize {
        let c = (w.z as f64).clamp(-1.0, 1.0);
        let p = self.rel_phi(w);
        let ic = self.cos_edges.partition_point(|&e| e <= c);
        let ip = self.phi_edges.partition_point(|&e| e <= p);
        let ic = ic.clamp(1, self.n_cos()) - 1;
        let ip = ip.clamp(1, self.n_phi()) - 1;
        ic * self.n_phi() + ip
    }

    /// ∫ pdf dω over every cell, each cell split into `sub × sub` parts with an
    /// `order × order` Gauss–Legendre rule.
    pub fn integrate(&self, pdf: &dyn Fn(Vec3) -> f64, sub: usize, order: usize) -> Vec<f64> {
        let (gx, gw) = gauss_legendre(order);
        let mut out = Vec::with_capacity(self.cells());
        for ic in 0..self.n_cos() {
            let (c0, c1) = (self.cos_edges[ic], self.cos_edges[ic + 1]);
            for ip in 0..self.n_phi() {
                let (p0, p1) = (self.phi_edges[ip], self.phi_edges[ip + 1]);
                let hc = (c1 - c0) / sub as f64;
                let hp = (p1 - p0) / sub as f64;
                let mut sum = 0.0;
                for sc in 0..sub {
                    for sp in 0..sub {
                        for (a, wa) in gx.iter().zip(&gw) {
                            let c = c0 + hc * (sc as f64 + 0.5 * (a + 1.0));
                            for (b, wb) in gx.iter().zip(&gw) {
                                let p = p0 + hp * (sp as f64 + 0.5 * (b + 1.0));
                                sum += wa * wb * pdf(dir_cos(c, p + self.phi0));
                            }
                        }
                    }
                }
                out.push(sum * 0.25 * hc * hp);
            }
        }
        out
    }
}

/// Outcome of a chi-square goodness-of-fit test.
#[derive(Clone, Debug)]
pub struct Chi2Outcome {
    pub p_value: f64,
    pub statistic: f64,
    pub dof: usize,
    /// Numerical ∫ pdf dω over the sphere.
    pub mass: f64,
    /// Samples the sampler declined (`None`) and their expected number `N · (1 − mass)`.
    pub observed_none: u64,
    pub expected_none: f64,
    /// Samples that fell into cells of (numerically) zero expected count; any makes p = 0.
    pub impossible: u64,
    pub categories: usize,
}

/// Expected counts below this are pooled into one category.
pub const MIN_EXPECTED: f64 = 5.0;

/// Draws `n` samples from `sampler` (which may decline with `None`), bins them, compares with
/// `n · ∫_cell pdf` and returns the chi-square p-value. Cells with expected count < 5 are
/// pooled (and the pool merged into the smallest regular category if it is still < 5); the
/// declined samples form one more category with expected count `n · declined` when the
/// fraction `declined` is known analytically, else `n · (1 − ∫ pdf)`. (At n = 1000 the
/// numerical ∫ pdf is off by ~10⁻⁵ because `wo` is a unit vector only to f32 precision and
/// cos¹⁰⁰⁰ amplifies that 1000-fold; 10⁻⁵ · 10⁶ samples would be a spurious 10 declined
/// samples, hence the analytic value.)
pub fn chi2_test(
    binning: &Binning,
    n: u64,
    rng: &mut Rng,
    mut sampler: impl FnMut(&mut Rng) -> Option<Vec3>,
    pdf: &dyn Fn(Vec3) -> f64,
    declined: Option<f64>,
) -> Chi2Outcome {
    let mass_cells = binning.integrate(pdf, 2, 6);
    let mass: f64 = mass_cells.iter().sum();
    let mut observed = vec![0u64; binning.cells()];
    let mut observed_none = 0u64;
    for _ in 0..n {
        match sampler(rng) {
            Some(w) => observed[binning.index(w)] += 1,
            None => observed_none += 1,
        }
    }
    let nf = n as f64;
    let expected_none = nf * declined.unwrap_or(1.0 - mass).max(0.0);
    let mut cats: Vec<(f64, f64)> = mass_cells
        .iter()
        .zip(&observed)
        .map(|(&m, &o)| (nf * m, o as f64))
        .collect();
    cats.push((expected_none, observed_none as f64));

    let impossible: u64 = cats
        .iter()
        .filter(|(e, _)| *e < 1e-9)
        .map(|(_, o)| *o as u64)
        .sum();

    let (mut pool_e, mut pool_o) = (0.0, 0.0);
    let mut regular: Vec<(f64, f64)> = Vec::new();
    for (e, o) in cats {
        if e < MIN_EXPECTED {
            pool_e += e;
            pool_o += o;
        } else {
            regular.push((e, o));
        }
    }
    if pool_e >= MIN_EXPECTED || regular.is_empty() {
        regular.push((pool_e, pool_o));
    } else if pool_e > 0.0 || pool_o > 0.0 {
        let smallest = regular
            .iter_mut()
            .min_by(|a, b| a.0.partial_cmp(&b.0).unwrap())
            .unwrap();
        smallest.0 += pool_e;
        smallest.1 += pool_o;
    }
    let statistic: f64 = regular
        .iter()
        .filter(|(e, _)| *e > 0.0)
        .map(|(e, o)| (o - e) * (o - e) / e)
        .sum();
    let dof = regular.len().saturating_sub(1).max(1);
    let p_value = if impossible > 0 {
        0.0
    } else {
        ChiSquared::new(dof as f64).unwrap().sf(statistic)
    };
    Chi2Outcome {
        p_value,
        statistic,
        dof,
        mass,
        observed_none,
        expected_none,
        impossible,
        categories: regular.len(),
    }
}

/// Mass of the normalised cosⁿ lobe `(n+1)/(2π) cosⁿα` (around a mirror direction at polar
/// angle `theta_r` from the normal) that lies below the horizon, by Simpson's rule in μ = cos α:
/// `∫₀^{sin θr} (n+1) μⁿ · acos(μ cot θr / √(1−μ²)) / π dμ` (the acos term is the fraction of the
/// circle of directions at angle α from the lobe axis that lies below the horizon).
pub fn lobe_mass_below_horizon(theta_r: f64, n: f64) -> f64 {
    let s = theta_r.sin();
    if s <= 0.0 {
        return 0.0;
    }
    let cot = theta_r.cos() / s;
    let g = |mu: f64| {
        let c = (mu * cot / (1.0 - mu * mu).max(1e-300).sqrt()).min(1.0);
        (n + 1.0) * mu.powf(n) * c.acos() / PI
    };
    let m = 400_000usize; // even
    let h = s / m as f64;
    let mut sum = g(0.0) + g(s);
    for i in 1..m {
        let x = i as f64 * h;
        sum += if i % 2 == 1 { 4.0 } else { 2.0 } * g(x);
    }
    sum * h / 3.0
}

//! Variance-aware MIS (Grittmann, Georgiev, Slusallek and Křivánek, "Variance-Aware Multiple
//! Importance Sampling", ACM TOG 38(6), 2019): the balance heuristic with a factor per pixel,
//! path length and strategy, `w_i ∝ c_i p_i`, learned in a pilot.
//!
//! **Why factors.** The balance heuristic `w_i = n_i p_i / Σ_k n_k p_k` is derived (Veach)
//! from a bound on the combined variance in which each strategy's estimator `F_i = f/p_i`
//! enters through its second moment `E[F_i²]`, as if its variance were that large, i.e. as if
//! its mean were negligible against its spread. Where a strategy does much better — its
//! estimate of this pixel is nearly constant, because it matches the integrand, or its samples
//! are stratified or correlated — the balance heuristic gives it too little weight. Using the
//! actual variances instead turns each sample count into an *effective* one,
//! `n_i → n_i · E[F_i²] / V[F_i]`, so the factor (the authors' "second moment over variance",
//! as in their public implementation) is
//!
//! `c_i = E[F_i²] / V[F_i] = 1 + μ_i² / σ_i²`,
//!
//! where μ_i and σ_i² are the mean and variance of strategy i's *unweighted* estimate of the
//! pixel. `c_i ≥ 1`, and `c_i = 1` for every strategy makes this the balance heuristic.
//!
//! **Estimating them, and guarding against noise.** The pilot (a share of the budget, 10 % by
//! default; its balance-weighted samples stay in the image) gathers, per pixel and strategy,
//! the sum and sum of squares of the strategy's unweighted per-pass estimate (`crate::learn`).
//! As in the authors' implementation, the estimates are pooled over square tiles of
//! `tile × tile` pixels (default 16) — a pilot of a few samples per pixel says almost nothing
//! about one pixel's variance — and the factor is 1 where the pooled variance or mean is
//! zero. Pooling also counts the tile's spatial variation of the mean as variance, which only
//! pulls the factors towards 1 (balance). Factors are capped at 10⁴, so that a variance
//! estimate near zero (a tile seen by a handful of identical values) cannot give a strategy
//! all the weight. Paths longer than `len` (default 6 segments) and the pilot itself are
//! weighted by the balance heuristic. The factors are fixed before the samples they weight
//! are drawn and the weights of every path sum to one, so the estimator stays unbiased.

use super::Params;
use crate::learn::{Learned, Learning, MAX_LEARN_LEN, PixelMoments, strategy_count};
use crate::strategy::StrategySet;
use crate::weights::{PathView, WeightScheme};

/// The largest factor a strategy can get.
pub const MAX_FACTOR: f64 = 1e4;

pub struct VarianceAware {
    /// Longest path (segments) with learned factors.
    pub max_len: usize,
    /// Side of the tiles over which the pilot's estimates are pooled.
    pub tile: u32,
    /// Default share of the budget for the pilot.
    pub pilot: f64,
}

pub fn new(p: &mut Params) -> Result<Box<dyn WeightScheme>, String> {
    Ok(Box::new(VarianceAware {
        max_len: p.number("len", 6.0, 1.0, MAX_LEARN_LEN as f64)?.round() as usize,
        tile: p.number("tile", 16.0, 1.0, 1024.0)?.round() as u32,
        pilot: 0.1,
    }))
}

impl VarianceAware {
    /// The factor `E[F²]/V[F] = 1 + μ²/σ²` from `count` pooled values with sum `s` and sum of
    /// squares `q`; 1 where the variance or the mean is zero or there are fewer than 2 values.
    pub fn factor(s: f64, q: f64, count: f64) -> f64 {
        if count < 2.0 {
            return 1.0;
        }
        let mean = s / count;
        let second = q / count;
        let var = second - mean * mean;
        if var.is_nan() || var <= 0.0 || mean == 0.0 {
            return 1.0;
        }
        (second / var).clamp(1.0, MAX_FACTOR)
    }
}

impl WeightScheme for VarianceAware {
    fn name(&self) -> String {
        let mut p = Vec::new();
        if self.max_len != 6 {
            p.push(format!("len={}", self.max_len));
        }
        if self.tile != 16 {
            p.push(format!("tile={}", self.tile));
        }
        if p.is_empty() {
            "variance-aware".into()
        } else {
            format!("variance-aware:{}", p.join(","))
        }
    }
    fn strategies(&self) -> StrategySet {
        StrategySet::ALL
    }
    fn needs_pdfs(&self) -> bool {
        true
    }
    fn learning(&self) -> Option<Learning> {
        Some(Learning {
            max_len: self.max_len,
            default_pilot: self.pilot,
            pilot_in_image: true,
            moments: true,
            optimal_sums: false,
        })
    }
    fn learn(&self, m: &PixelMoments) -> Option<Learned> {
        let (w, h) = (m.width, m.height);
        let k = strategy_count(m.max_len);
        let mut learned = Learned::ones(w, h, m.max_len);
        let tile = self.tile.max(1);
        for ty in (0..h).step_by(tile as usize) {
            for tx in (0..w).step_by(tile as usize) {
                let pixels: Vec<usize> = (ty..(ty + tile).min(h))
                    .flat_map(|y| (tx..(tx + tile).min(w)).map(move |x| (y * w + x) as usize))
                    .collect();
                let count = pixels.len() as f64 * m.passes as f64;
                for i in 0..k {
                    let (mut s, mut q) = (0.0, 0.0);
                    for &p in &pixels {
                        let v = m.pixel(p)[i];
                        s += v[0];
                        q += v[1];
                    }
                    let c = Self::factor(s, q, count) as f32;
                    for &p in &pixels {
                        learned.pixel_mut(p)[i] = c;
                    }
                }
            }
        }
        Some(learned)
    }
    fn raw_weights(&self, path: &PathView, raw: &mut [f64]) {
        self.raw_weights_learned(path, None, raw)
    }
    fn raw_weights_learned(&self, path: &PathView, factors: Option<&[f32]>, raw: &mut [f64]) {
        let rel = path.rel_pdf.expect("densities requested");
        for (i, r) in raw.iter_mut().enumerate() {
            let c = factors.and_then(|f| f.get(i)).map_or(1.0, |&c| c as f64);
            *r = c * rel[i];
        }
    }
}

//! Optimal MIS (Kondapaneni, Vévoda, Grittmann, Šik, Hachisuka and Křivánek, "Optimal Multiple
//! Importance Sampling", ACM TOG 38(4), 2019), its *direct estimator*, per pixel and path
//! length.
//!
//! **The optimal weights.** For one pixel and one path length L, the strategies
//! i = 0 … L−1 ((s,t) = (i, L+1−i), t ≥ 2: each takes exactly one sample per pixel sample) have
//! path densities `p_i` and the integrand is `f`. Among all weightings that sum to one, the
//! variance of the MIS estimator is smallest for
//!
//! `w_i(x) = α_i p_i(x)/f(x) + (p_i(x)/Σ_k p_k(x)) · (1 − Σ_k α_k p_k(x)/f(x))`,
//!
//! where α solves `A α = b` with `A_ik = ∫ p_i p_k / Σ_j p_j` and `b_i = ∫ f p_i / Σ_j p_j`.
//! These weights can be negative. With them the estimator is
//! `Σ_i α_i ∫ p_i + ∫ (f − Σ_k α_k p_k)/Σ_j p_j · Σ_j p_j`: a control variate `Σ α_k p_k`
//! whose integral is known, plus the balance-heuristic estimate of the residual.
//!
//! **The direct estimator.** A and b are integrals of the same kind as the pixel, so one
//! estimates them from the pixel's own samples with the balance heuristic: a sample x of
//! strategy s with `r_i = p_i(x)/p_s(x)` and unweighted estimate `C* = f/p_s` adds
//! `v_i v_k` to A (`v = r/Σr`) and `C* v_i/Σr` to b. With α̂ = Â⁻¹ b̂ the balance estimate of
//! the residual is exactly zero (`Σ_i (b̂ − Â α̂)_i` is that estimate), leaving `Σ_i α̂_i ∫ p_i`.
//! The paper assumes `∫ p_i = 1`. A renderer's strategies do not always produce a path of
//! length L (the walk is absorbed or leaves the scene, a connection would need a delta
//! vertex, x0 is not on an emitter): such a sample is a point of its own in an extended
//! domain where only its strategy has density, f = 0 and `v = e_i`, so it adds 1 to `A_ii`
//! and nothing to b. Then every `∫ p_i = 1` holds exactly and the estimate is `Σ_i α̂_i`,
//! per colour channel (A is shared). (Leaving those failures out would turn a single strategy's
//! estimate into mean/P(success): biased.) The densities must be the sampling procedures'
//! own, also for paths that carry nothing: an occluded connection forms a path that no other
//! strategy can produce (they trace the occluded segment), so it too adds `e_s e_sᵀ` (the
//! shadow ray is traced even where the joining's value is zero); densities that are zero for
//! a geometric reason stay zero (`bdpt::optimal_record`); and the walks use no Russian
//! roulette on the subpaths gathered (`WalkLimits::roulette_after`), since the weights'
//! densities leave it out. (Each of the three, got wrong, biased test-b by 1–20 % at any
//! sample count.)
//!
//! **Bias and fallbacks.** α̂ is a ratio of estimates: the estimator is consistent but biased
//! at finite sample counts (measured in docs/results.md). Where Â is singular or ill-
//! conditioned (strategies with identical densities; too few samples) the Cholesky pivots
//! show it: if one falls below 10⁻¹⁰ of the largest (after a ridge of 10⁻¹² of the largest
//! diagonal entry), the pixel's estimate of that length is the balance estimate `Σ_i b̂_i`,
//! and the fallback is counted (`grdf render`'s sidecar: `learning.fallbacks`). Paths longer
//! than `len` (default 6 segments) are weighted by the balance heuristic over the same
//! strategies. Light tracing (t = 1) is left out: its samples of a pixel come from every
//! pixel's light subpaths, not one per pixel sample.

use super::Params;
use crate::learn::{Learning, MAX_LEARN_LEN, OptimalBlock, packed};
use crate::strategy::StrategySet;
use crate::weights::{PathView, WeightScheme};

pub struct Optimal {
    /// Longest path (segments) estimated directly.
    pub max_len: usize,
}

pub fn new(p: &mut Params) -> Result<Box<dyn WeightScheme>, String> {
    Ok(Box::new(Optimal {
        max_len: p.number("len", 6.0, 1.0, MAX_LEARN_LEN as f64)?.round() as usize,
    }))
}

/// Solves `A x = b` for one right-hand side per channel by Cholesky factorisation of the
/// symmetric `a` (m × m, row-major, overwritten). None if a pivot is not positive or below
/// `1e-10` of the largest.
#[allow(clippy::needless_range_loop)] // index arithmetic reads as the textbook algorithm
pub fn cholesky_solve(a: &mut [f64], m: usize, b: &mut [[f64; 3]]) -> Option<()> {
    let mut largest: f64 = 0.0;
    for j in 0..m {
        let mut d = a[j * m + j];
        for k in 0..j {
            d -= a[j * m + k] * a[j * m + k];
        }
        largest = largest.max(d);
        if d.is_nan() || d <= 1e-10 * largest || !d.is_finite() {
            return None;
        }
        let l = d.sqrt();
        a[j * m + j] = l;
        for i in j + 1..m {
            let mut x = a[i * m + j];
            for k in 0..j {
                x -= a[i * m + k] * a[j * m + k];
            }
            a[i * m + j] = x / l;
        }
    }
    for c in 0..3 {
        // L y = b, then Lᵀ x = y.
        for i in 0..m {
            let mut x = b[i][c];
            for k in 0..i {
                x -= a[i * m + k] * b[k][c];
            }
            b[i][c] = x / a[i * m + i];
        }
        for i in (0..m).rev() {
            let mut x = b[i][c];
            for k in i + 1..m {
                x -= a[k * m + i] * b[k][c];
            }
            b[i][c] = x / a[i * m + i];
        }
    }
    Some(())
}

impl WeightScheme for Optimal {
    fn name(&self) -> String {
        if self.max_len == 6 {
            "optimal".into()
        } else {
            format!("optimal:len={}", self.max_len)
        }
    }
    fn strategies(&self) -> StrategySet {
        StrategySet::NO_LIGHT_TRACING
    }
    fn needs_pdfs(&self) -> bool {
        true
    }
    fn learning(&self) -> Option<Learning> {
        Some(Learning {
            max_len: self.max_len,
            default_pilot: 0.0,
            pilot_in_image: true,
            moments: false,
            optimal_sums: true,
        })
    }
    /// The balance heuristic: for paths longer than `len`, and what the audit checks.
    fn raw_weights(&self, path: &PathView, raw: &mut [f64]) {
        let rel = path.rel_pdf.expect("densities requested");
        raw.copy_from_slice(&rel[..raw.len()]);
    }
    fn direct_estimate(&self, block: &OptimalBlock, passes: u32) -> Option<([f64; 3], bool)> {
        let m = block.m;
        if passes == 0 {
            return Some(([0.0; 3], false));
        }
        let mut a = [0.0; MAX_LEARN_LEN * MAX_LEARN_LEN];
        let mut b = [[0.0; 3]; MAX_LEARN_LEN];
        let mut diag: f64 = 0.0;
        for i in 0..m {
            for k in i..m {
                let x = block.a[packed(m, i, k)];
                a[i * m + k] = x;
                a[k * m + i] = x;
            }
            // Samples in which strategy i formed no path of this length: v = e_i.
            a[i * m + i] += passes as f64 - block.formed[i];
            diag = diag.max(a[i * m + i]);
            b[i] = [block.b[3 * i], block.b[3 * i + 1], block.b[3 * i + 2]];
        }
        let balance = |b: &[[f64; 3]]| {
            let mut f = [0.0; 3];
            for bi in &b[..m] {
                for c in 0..3 {
                    f[c] += bi[c] / passes as f64;
                }
            }
            f
        };
        let fallback = balance(&b);
        for i in 0..m {
            a[i * m + i] += 1e-12 * diag;
        }
        if cholesky_solve(&mut a[..m * m], m, &mut b[..m]).is_none() {
            return Some((fallback, true));
        }
        let mut f = [0.0; 3];
        for bi in &b[..m] {
            for c in 0..3 {
                f[c] += bi[c];
            }
        }
        if f.iter().all(|x| x.is_finite()) {
            Some((f, false))
        } else {
            Some((fallback, true))
        }
    }
}

//! Veach & Guibas (1995) multiple importance sampling over all strategies that can sample the
//! path: the power heuristic `w_i ∝ p_i^β` (balance β = 1, power β = 2 by default, maximum:
//! all weight on the strategy of largest density). `t1=false` leaves out light tracing.
//! `pt-mis` is the power heuristic over the two strategies of a path tracer alone, emitter
//! hits (0,t) and next-event estimation (1,t): path tracing with multiple importance sampling
//! of BSDF sampling and light sampling, as Mitsuba's and pbrt's `path` integrators.

use super::{Params, fmt_param};
use crate::strategy::StrategySet;
use crate::weights::{PathView, WeightScheme};

pub struct PowerHeuristic {
    /// β; `f64::INFINITY` is the maximum heuristic.
    pub beta: f64,
    /// The strategies weighted: all, all but light tracing (`t1=false`), or the path tracer's.
    pub set: StrategySet,
}

fn with_t1(p: &mut Params, beta: f64) -> Result<Box<dyn WeightScheme>, String> {
    let set = if p.boolean("t1", true)? {
        StrategySet::ALL
    } else {
        StrategySet::NO_LIGHT_TRACING
    };
    Ok(Box::new(PowerHeuristic { beta, set }))
}

pub fn pt_mis(p: &mut Params) -> Result<Box<dyn WeightScheme>, String> {
    Ok(Box::new(PowerHeuristic {
        beta: p.number("beta", 2.0, 1e-3, 100.0)?,
        set: StrategySet::PATH_TRACING,
    }))
}

pub fn balance(p: &mut Params) -> Result<Box<dyn WeightScheme>, String> {
    with_t1(p, 1.0)
}

pub fn power(p: &mut Params) -> Result<Box<dyn WeightScheme>, String> {
    let beta = p.number("beta", 2.0, 1e-3, 100.0)?;
    with_t1(p, beta)
}

pub fn maximum(p: &mut Params) -> Result<Box<dyn WeightScheme>, String> {
    with_t1(p, f64::INFINITY)
}

impl WeightScheme for PowerHeuristic {
    fn name(&self) -> String {
        if self.set == StrategySet::PATH_TRACING {
            return if self.beta == 2.0 {
                "pt-mis".to_string()
            } else {
                format!("pt-mis:beta={}", fmt_param(self.beta))
            };
        }
        let base = if self.beta == 1.0 {
            "balance".to_string()
        } else if self.beta.is_infinite() {
            "maximum".to_string()
        } else {
            format!("power:beta={}", fmt_param(self.beta))
        };
        match (self.set.light_tracing, base.contains(':')) {
            (true, _) => base,
            (false, true) => format!("{base},t1=false"),
            (false, false) => format!("{base}:t1=false"),
        }
    }
    fn strategies(&self) -> StrategySet {
        self.set
    }
    fn needs_pdfs(&self) -> bool {
        true
    }
    fn power_exponent(&self) -> Option<f64> {
        self.beta.is_finite().then_some(self.beta)
    }
    fn raw_weights(&self, path: &PathView, raw: &mut [f64]) {
        let rel = path.rel_pdf.expect("densities requested");
        if self.beta.is_infinite() {
            // All weight on the valid strategy of largest density. Densities within a relative
            // 1% count as tied and the tie goes to the smallest s: the ratios are computed
            // from a different base strategy for each (s,t) and differ by rounding, and exact
            // ties are common (inside a sphere every cosine-sampled point has the same area
            // density), so an exact comparison would break ties inconsistently.
            let mut best = None;
            for i in 0..path.n {
                if path.valid[i] && best.is_none_or(|b: usize| rel[i] > rel[b] * 1.01) {
                    best = Some(i);
                }
            }
            raw.fill(0.0);
            if let Some(b) = best {
                raw[b] = 1.0;
            }
        } else {
            // Scaled by the largest valid density ratio so that p^β cannot overflow.
            let scale = (0..path.n)
                .filter(|&i| path.valid[i])
                .map(|i| rel[i])
                .fold(0.0f64, f64::max);
            let scale = if scale > 0.0 && scale.is_finite() {
                scale
            } else {
                1.0
            };
            for (r, &p) in raw.iter_mut().zip(rel) {
                *r = if self.beta == 1.0 {
                    p / scale
                } else {
                    (p / scale).powf(self.beta)
                };
            }
        }
    }
}

//! `cutoff:alpha=A`: Veach's cutoff heuristic (thesis §9.2.2), the worked example of adding a
//! scheme (README, "Adding a weight scheme"). Strategies whose density is below `alpha` times
//! the largest density of the strategies that can sample the path get no weight; the others
//! share it in proportion to their densities (alpha = 0 is the balance heuristic, alpha = 1
//! the maximum heuristic). Light tracing is included.

use super::{Params, fmt_param};
use crate::strategy::StrategySet;
use crate::weights::{PathView, WeightScheme};

pub struct Cutoff {
    pub alpha: f64,
}

/// The constructor named in the registry: reads the parameters it knows.
pub fn new(p: &mut Params) -> Result<Box<dyn WeightScheme>, String> {
    Ok(Box::new(Cutoff {
        alpha: p.number("alpha", 0.1, 0.0, 1.0)?,
    }))
}

impl WeightScheme for Cutoff {
    fn name(&self) -> String {
        format!("cutoff:alpha={}", fmt_param(self.alpha))
    }

    fn strategies(&self) -> StrategySet {
        StrategySet::ALL
    }

    fn needs_pdfs(&self) -> bool {
        true
    }

    fn raw_weights(&self, path: &PathView, raw: &mut [f64]) {
        let rel = path.rel_pdf.expect("densities requested");
        let max = (0..path.n)
            .filter(|&i| path.valid[i])
            .map(|i| rel[i])
            .fold(0.0, f64::max);
        for (r, &p) in raw.iter_mut().zip(rel) {
            *r = if p >= self.alpha * max { p } else { 0.0 };
        }
    }
}

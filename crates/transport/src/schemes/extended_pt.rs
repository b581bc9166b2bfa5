//! `extended-pt:w=W`: the paper's extended path tracing (§6.1, second example): weight W on
//! the emitter hit (0,t) and 1−W on next-event estimation (1,t), renormalised over those that
//! can sample the path; no connections. W = 0 is `path-tracing`, W = 1 is `hit-only`.

use super::{Params, fmt_param};
use crate::strategy::StrategySet;
use crate::weights::{PathView, Pick, WeightScheme};

pub struct ExtendedPathTracing {
    pub w: f64,
}

pub fn new(p: &mut Params) -> Result<Box<dyn WeightScheme>, String> {
    Ok(Box::new(ExtendedPathTracing {
        w: p.number("w", 0.5, 0.0, 1.0)?,
    }))
}

impl WeightScheme for ExtendedPathTracing {
    fn name(&self) -> String {
        format!("extended-pt:w={}", fmt_param(self.w))
    }
    fn strategies(&self) -> StrategySet {
        StrategySet::PATH_TRACING
    }
    /// W = 0 is `path-tracing`'s rule, W = 1 `hit-only`'s.
    fn exclusive_preference(&self) -> Option<&'static [Pick]> {
        if self.w == 0.0 {
            Some(&[Pick::S(1), Pick::S(0)])
        } else if self.w == 1.0 {
            Some(&[Pick::S(0)])
        } else {
            None
        }
    }
    fn raw_weights(&self, path: &PathView, raw: &mut [f64]) {
        // With W = 0 the hit still carries paths that next-event estimation cannot sample.
        raw[0] = if path.valid[1] { self.w } else { 1.0 };
        raw[1] = 1.0 - self.w;
    }
}

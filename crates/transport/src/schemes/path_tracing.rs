//! `path-tracing`: classical path tracing as a weight choice (paper §6.1, first example): all
//! weight on next-event estimation (1,t) where it can sample the path, else on the emitter hit
//! (0,t) — a camera ray or a chain of delta bounces that reaches the light.

use super::Params;
use crate::strategy::StrategySet;
use crate::weights::{PathView, Pick, WeightScheme};

pub struct PathTracing;

pub fn new(_: &mut Params) -> Result<Box<dyn WeightScheme>, String> {
    Ok(Box::new(PathTracing))
}

impl WeightScheme for PathTracing {
    fn name(&self) -> String {
        "path-tracing".into()
    }
    fn strategies(&self) -> StrategySet {
        StrategySet::PATH_TRACING
    }
    fn exclusive_preference(&self) -> Option<&'static [Pick]> {
        Some(&[Pick::S(1), Pick::S(0)])
    }
    fn raw_weights(&self, path: &PathView, raw: &mut [f64]) {
        raw[0] = if path.valid[1] { 0.0 } else { 1.0 };
        raw[1] = 1.0;
    }
}

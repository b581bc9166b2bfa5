//! `hit-only`: all weight on emitter hits (0,t): pure BSDF-sampled path tracing, the baseline.

use super::Params;
use crate::strategy::StrategySet;
use crate::weights::{PathView, Pick, WeightScheme};

pub struct HitOnly;

pub fn new(_: &mut Params) -> Result<Box<dyn WeightScheme>, String> {
    Ok(Box::new(HitOnly))
}

impl WeightScheme for HitOnly {
    fn name(&self) -> String {
        "hit-only".into()
    }
    fn strategies(&self) -> StrategySet {
        StrategySet {
            emitter_hits: true,
            next_event: false,
            connections: false,
            light_tracing: false,
        }
    }
    fn exclusive_preference(&self) -> Option<&'static [Pick]> {
        Some(&[Pick::S(0)])
    }
    fn raw_weights(&self, _: &PathView, raw: &mut [f64]) {
        raw[0] = 1.0;
    }
}

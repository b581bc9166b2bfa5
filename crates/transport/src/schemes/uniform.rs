//! `uniform`: equal weight on every strategy with t ≥ 2 that can sample the path (the paper's
//! third example, reconstructed: its formula was lost in extraction).

use super::Params;
use crate::strategy::StrategySet;
use crate::weights::{PathView, WeightScheme};

pub struct Uniform;

pub fn new(_: &mut Params) -> Result<Box<dyn WeightScheme>, String> {
    Ok(Box::new(Uniform))
}

impl WeightScheme for Uniform {
    fn name(&self) -> String {
        "uniform".into()
    }
    fn strategies(&self) -> StrategySet {
        StrategySet::NO_LIGHT_TRACING
    }
    fn raw_weights(&self, _: &PathView, raw: &mut [f64]) {
        raw.fill(1.0);
    }
}

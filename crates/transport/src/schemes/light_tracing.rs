//! `light-tracing`: all weight on (s,1), light-subpath vertices joined to the camera. Paths
//! whose second-to-last vertex is a delta surface (a mirror seen by the camera) cannot be
//! sampled that way; they keep the emitter-hit strategy (0,n) so the image stays unbiased.

use super::Params;
use crate::strategy::StrategySet;
use crate::weights::{PathView, Pick, SubpathView, WeightScheme};

pub struct LightTracing;

pub fn new(_: &mut Params) -> Result<Box<dyn WeightScheme>, String> {
    Ok(Box::new(LightTracing))
}

impl WeightScheme for LightTracing {
    fn name(&self) -> String {
        "light-tracing".into()
    }
    fn strategies(&self) -> StrategySet {
        StrategySet {
            emitter_hits: true,
            next_event: false,
            connections: false,
            light_tracing: true,
        }
    }
    fn exclusive_preference(&self) -> Option<&'static [Pick]> {
        Some(&[Pick::T(1), Pick::S(0)])
    }
    fn raw_weights(&self, path: &PathView, raw: &mut [f64]) {
        let lt = path.n - 1;
        raw[lt] = 1.0;
        raw[0] = if path.valid[lt] { 0.0 } else { 1.0 };
    }
    /// Beyond z1 only emitter hits (0,t) can get weight, and only where (n−1,1) cannot sample
    /// the path: where z1 is a delta surface. Otherwise the eye walk ends at z1.
    fn extends_eye(&self, eye: &SubpathView) -> bool {
        eye.len() < 2 || eye.vertex(1).delta
    }
}

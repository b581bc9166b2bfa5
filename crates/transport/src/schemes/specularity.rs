//! `specularity:n0=N0`: the paper's last example, reconstructed — weight proportional to the
//! degree of specularity of the eye-path points, i.e. connect at the first eye vertex that is
//! not specular. With σ_j the specularity of x_j (0 Lambert, 1 delta, glossy in between; see
//! `Bsdf::specularity`, whose glossy form uses n0) and the eye vertices z_m = x_{n−1−m}:
//!
//! `w(s,t) ∝ (1 − σ(z_{t−1})) Π_{1≤m<t−1} σ(z_m)` for 1 ≤ s ≤ n−2, and
//! `w(0,n) ∝ Π_{1≤m≤n−2} σ(z_m)`.
//!
//! These telescope to 1 over t ≥ 2. On diffuse surfaces this puts all weight on joining the
//! light subpath to the first eye vertex (t = 2); behind mirrors it moves along the eye path.
//! Where the favoured strategy cannot sample the path (the vertex on its light side is a delta
//! surface), its share moves on to the next strategy towards the light.

use super::{Params, fmt_param_f32};
use crate::strategy::StrategySet;
use crate::weights::{PathView, SubpathView, WeightScheme};

pub struct Specularity {
    pub n0: f32,
}

pub fn new(p: &mut Params) -> Result<Box<dyn WeightScheme>, String> {
    Ok(Box::new(Specularity {
        n0: p.number("n0", 10.0, 1e-6, 1e9)? as f32,
    }))
}

impl WeightScheme for Specularity {
    fn name(&self) -> String {
        // n0 is stored as f32: its shortest f32 form reads back to the same value (the f64
        // form of a rounded f32 may fall outside the accepted range).
        format!("specularity:n0={}", fmt_param_f32(self.n0))
    }
    fn strategies(&self) -> StrategySet {
        StrategySet::NO_LIGHT_TRACING
    }
    fn raw_weights(&self, path: &PathView, raw: &mut [f64]) {
        let n = path.n;
        let sigma = |j: usize| path.bsdf(j).map_or(0.0, |b| b.specularity(self.n0) as f64);
        // Walk from the eye: `mass` = Π σ_j over the eye vertices passed so far. A strategy that
        // cannot sample the path (its light-side neighbour is a delta vertex) takes no share
        // and passes the whole mass on, so the weights still telescope to one over the valid
        // strategies; (0,n) is always valid and takes what is left.
        let mut mass = 1.0;
        for i in (1..=n.saturating_sub(2)).rev() {
            if path.valid[i] {
                raw[i] = (1.0 - sigma(i)) * mass;
                mass *= sigma(i);
            }
        }
        raw[0] = mass;
    }
    /// The strategies that use eye vertex z(m+1) get at most the mass left after z1…zm. The
    /// strategy ending at zk (k < m) is valid on such paths where zk and z(k+1) are not delta;
    /// the one ending at zm where zm is not delta and z(m+1) cannot be (no delta material in the
    /// scene). Once the mass is zero (a σ = 0 vertex that takes it all), the eye walk ends.
    fn extends_eye(&self, eye: &SubpathView) -> bool {
        let m = eye.len() - 1;
        let sigma = |k: usize| eye.bsdf(k).map_or(0.0, |b| b.specularity(self.n0) as f64);
        let mut mass = 1.0;
        for k in 1..=m {
            let next_delta = if k < m {
                eye.vertex(k + 1).delta
            } else {
                eye.next_may_be_delta()
            };
            if !eye.vertex(k).delta && !next_delta {
                mass *= sigma(k);
            }
        }
        mass > 0.0
    }
}

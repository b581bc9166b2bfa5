//! The built-in weight schemes and the registry that makes them
//! selectable by name. A scheme is one file implementing [`WeightScheme`] plus one line in
//! [`REGISTRY`].
//!
//! Scheme strings are `name` or `name:key=value,key=value`, e.g. `extended-pt:w=0.5`,
//! `power:beta=2,t1=false`, `specularity:n0=50`.

mod cutoff;
mod extended_pt;
mod hit_only;
mod light_tracing;
mod mis;
mod optimal;
mod path_tracing;
mod specularity;
mod uniform;
mod variance_aware;

pub use cutoff::Cutoff;
pub use extended_pt::ExtendedPathTracing;
pub use hit_only::HitOnly;
pub use light_tracing::LightTracing;
pub use mis::PowerHeuristic;
pub use optimal::{Optimal, cholesky_solve};
pub use path_tracing::PathTracing;
pub use specularity::Specularity;
pub use uniform::Uniform;
pub use variance_aware::VarianceAware;

use crate::weights::WeightScheme;
use std::collections::BTreeMap;

/// A scheme's constructor from its parameters.
pub type Constructor = fn(&mut Params) -> Result<Box<dyn WeightScheme>, String>;

/// Every selectable scheme: name, constructor, one-line description with parameters.
pub const REGISTRY: &[(&str, Constructor, &str)] = &[
    (
        "path-tracing",
        path_tracing::new,
        "all weight on next-event estimation (1,t), else on emitter hits (0,t) [paper §6.1]",
    ),
    (
        "hit-only",
        hit_only::new,
        "all weight on emitter hits (0,t): BSDF-sampled path tracing",
    ),
    (
        "light-tracing",
        light_tracing::new,
        "all weight on light tracing (s,1), emitter hits where (s,1) cannot sample the path",
    ),
    (
        "extended-pt",
        extended_pt::new,
        "w on (0,t), 1-w on (1,t) [paper §6.1]; w in [0,1], default 0.5",
    ),
    (
        "uniform",
        uniform::new,
        "equal weight on every valid strategy with t >= 2 [paper, reconstructed]",
    ),
    (
        "specularity",
        specularity::new,
        "connect at the first non-specular eye vertex [paper, reconstructed]; n0 > 0, default 10",
    ),
    (
        "balance",
        mis::balance,
        "Veach's balance heuristic; t1=true|false includes light tracing (default true)",
    ),
    (
        "power",
        mis::power,
        "Veach's power heuristic; beta > 0 (default 2), t1=true|false (default true)",
    ),
    (
        "maximum",
        mis::maximum,
        "Veach's maximum heuristic; t1=true|false (default true)",
    ),
    (
        "pt-mis",
        mis::pt_mis,
        "path tracing with MIS: power heuristic over (0,t) and (1,t) only; beta > 0 (default 2)",
    ),
    (
        "cutoff",
        cutoff::new,
        "Veach's cutoff heuristic; alpha in [0,1] (default 0.1) [README worked example]",
    ),
    (
        "variance-aware",
        variance_aware::new,
        "balance with per-pixel factors 1 + mean^2/variance from a pilot [Grittmann 2019]; len (default 6), tile (default 16)",
    ),
    (
        "optimal",
        optimal::new,
        "optimal MIS, direct estimator per pixel and length, t >= 2 [Kondapaneni 2019]; len (default 6)",
    ),
];

/// The registered schemes whose estimate is the weighted sum of their strategies' estimates
/// and so unbiased: all but the direct estimators (`optimal`: consistent, biased at finite
/// sample counts), in registry order.
pub fn unbiased() -> impl Iterator<Item = &'static str> {
    REGISTRY.iter().map(|r| r.0).filter(|name| {
        parse_scheme(name).is_ok_and(|s| !s.learning().is_some_and(|l| l.optimal_sums))
    })
}

/// Parses `name[:key=value,...]` into a scheme.
pub fn parse_scheme(spec: &str) -> Result<Box<dyn WeightScheme>, String> {
    let (name, rest) = match spec.split_once(':') {
        Some((n, r)) => (n.trim(), Some(r)),
        None => (spec.trim(), None),
    };
    let Some((_, ctor, _)) = REGISTRY.iter().find(|(n, _, _)| *n == name) else {
        let names: Vec<&str> = REGISTRY.iter().map(|r| r.0).collect();
        return Err(format!(
            "unknown weight scheme `{name}` (known: {})",
            names.join(", ")
        ));
    };
    let mut params =
        Params::parse(rest.unwrap_or("")).map_err(|e| format!("scheme `{spec}`: {e}"))?;
    let scheme = ctor(&mut params).map_err(|e| format!("scheme `{spec}`: {e}"))?;
    params
        .finish()
        .map_err(|e| format!("scheme `{spec}`: {e}"))?;
    Ok(scheme)
}

/// A parameter a scheme's constructor reads: its key and what it accepts.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamSpec {
    /// A number in `[lo, hi]`.
    Number {
        key: String,
        default: f64,
        lo: f64,
        hi: f64,
    },
    /// `true` or `false`.
    Boolean { key: String, default: bool },
}

/// The parameters registered scheme `name` reads, in the order its constructor reads them
/// (found by constructing it with none: every constructor asks [`Params`] for each key with
/// its default).
pub fn parameters(name: &str) -> Result<Vec<ParamSpec>, String> {
    let Some((_, ctor, _)) = REGISTRY.iter().find(|(n, _, _)| *n == name) else {
        return Err(format!("unknown weight scheme `{name}`"));
    };
    let mut params = Params::default();
    ctor(&mut params).map_err(|e| format!("scheme `{name}`: {e}"))?;
    Ok(params.read)
}

/// Parameters of a scheme string; each constructor takes the keys it knows and [`Params::finish`]
/// rejects the rest.
#[derive(Debug, Default)]
pub struct Params {
    map: BTreeMap<String, String>,
    /// What the constructor asked for (see [`parameters`]).
    read: Vec<ParamSpec>,
}

impl Params {
    pub fn parse(s: &str) -> Result<Params, String> {
        let mut map = BTreeMap::new();
        for kv in s.split(',').map(str::trim).filter(|kv| !kv.is_empty()) {
            let (k, v) = kv
                .split_once('=')
                .ok_or_else(|| format!("parameter `{kv}` is not key=value"))?;
            if map
                .insert(k.trim().to_string(), v.trim().to_string())
                .is_some()
            {
                return Err(format!("parameter `{}` given twice", k.trim()));
            }
        }
        Ok(Params {
            map,
            read: Vec::new(),
        })
    }

    /// A number in `[lo, hi]`.
    pub fn number(&mut self, key: &str, default: f64, lo: f64, hi: f64) -> Result<f64, String> {
        self.read.push(ParamSpec::Number {
            key: key.to_string(),
            default,
            lo,
            hi,
        });
        match self.map.remove(key) {
            None => Ok(default),
            Some(v) => {
                let x: f64 = v
                    .parse()
                    .map_err(|_| format!("parameter `{key}={v}` is not a number"))?;
                if !(x.is_finite() && x >= lo && x <= hi) {
                    return Err(format!(
                        "parameter `{key}={v}` is out of range [{lo}, {hi}]"
                    ));
                }
                Ok(x)
            }
        }
    }

    pub fn boolean(&mut self, key: &str, default: bool) -> Result<bool, String> {
        self.read.push(ParamSpec::Boolean {
            key: key.to_string(),
            default,
        });
        match self.map.remove(key).as_deref() {
            None => Ok(default),
            Some("true") => Ok(true),
            Some("false") => Ok(false),
            Some(v) => Err(format!("parameter `{key}={v}` is not true or false")),
        }
    }

    pub fn finish(self) -> Result<(), String> {
        match self.map.keys().next() {
            None => Ok(()),
            Some(k) => Err(format!("unknown parameter `{k}`")),
        }
    }
}

/// Formats a parameter value for a scheme's name (shortest form that reads back the same).
pub fn fmt_param(x: f64) -> String {
    format!("{x}")
}

/// [`fmt_param`] for a parameter a scheme keeps as `f32`.
pub fn fmt_param_f32(x: f32) -> String {
    format!("{x}")
}

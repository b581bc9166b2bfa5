//! Light transport for grdf: the eye end of a path (camera or sensors), subpath vertices and
//! the one random-walk routine, the joining of subpaths into strategies (s,t), the weight
//! schemes and the single place where weights are normalised, the bidirectional estimator
//! (path tracing is one of its weight choices; `wavefront` computes it for path tracing over
//! many pixels at once, `joinings` the power weights' joinings many at a time), the film with
//! splats, and deterministic sampling.
//!
//! May depend on: `geometry`, `radiometry`, `scene`, `rayon`. It does no file
//! input or output: images leave as arrays of linear RGB.

pub mod audit;
pub mod bdpt;
pub mod connect;
pub mod eye;
pub mod film;
pub mod joinings;
mod lane;
pub mod learn;
pub mod render;
pub mod sampler;
pub mod schemes;
pub mod strategy;
pub mod vertex;
pub mod walk;
mod walk_lanes;
pub mod wavefront;
pub mod weights;

pub use bdpt::Lost;
pub use render::{Render, RenderSettings};
pub use sampler::SamplerKind;
pub use schemes::parse_scheme;
pub use strategy::{Strategy, StrategySet};
pub use weights::{PathView, Pick, WeightScheme};

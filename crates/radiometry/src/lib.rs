//! Radiometry for grdf: the spectrum type, local shading frames and sampling warps, the BSDF
//! interface with its materials (each in a file of `bsdf/`), diffuse area emitters and the
//! pinhole camera with its importance function.
//!
//! May depend on: `glam`, `geometry` (for vectors only). It knows nothing of scenes or paths:
//! every function here is a pure function of directions in a local frame or of camera data.

pub mod bsdf;
pub mod camera;
pub mod emitter;
pub mod frame;
pub mod spectrum;
pub mod warp;

pub use bsdf::{Bsdf, BsdfSample, TransportMode};
pub use camera::{Camera, FovAxis};
pub use emitter::DiffuseEmitter;
pub use frame::Frame;
pub use spectrum::Spectrum;

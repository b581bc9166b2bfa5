//! Scenes for grdf: the JSON scene file format (with OBJ/MTL meshes through tobj), its
//! validation with errors that name the file and the field, and the render-ready [`Scene`]:
//! shapes in a BVH, a material and an emitter per shape, the light-selection distribution and
//! the camera and the sensors, plus a content hash of the scene file and every file it references.
//!
//! May depend on: `geometry`, `radiometry`, `serde`/`serde_json`, `tobj`, `sha2`.

mod build;
pub mod error;
pub mod format;
mod lights;
mod obj;
mod sensors;

pub use build::{MAX_SCENE_BYTES, Scene, load};
pub use error::SceneError;
pub use lights::{LightSample, Lights};
pub use obj::read_bounded;
pub use sensors::{Eye, Sensor};

//! The scene file format (JSON). Unknown fields are rejected. Lengths are in the scene's own
//! units (metres for grdf's rooms), colours are linear RGB triples, angles in degrees.
//!
//! ```json
//! {
//!   "camera": { "position": [0,0,3.9], "look_at": [0,0,2.9], "up": [0,1,0],
//!               "fov_deg": 39.3077, "fov_axis": "smaller", "width": 256, "height": 256 },
//!   "materials": {
//!     "white": { "type": "lambert", "albedo": [0.8, 0.8, 0.8] },
//!     "floor": { "type": "phong", "kd": [0.5,0.5,0.5], "ks": [0.15,0.15,0.15], "n": 20 },
//!     "mirror": { "type": "mirror", "reflectance": [0.95,0.95,0.95] },
//!     "glass": { "type": "glass", "ior": 1.5 }
//!   },
//!   "shapes": [
//!     { "type": "triangles", "name": "floor", "material": "white",
//!       "triangles": [[[x,y,z],[x,y,z],[x,y,z]], ...] },
//!     { "type": "quad", "name": "light", "material": "white", "origin": [..],
//!       "edge_u": [..], "edge_v": [..], "emission": [17, 12, 4] },
//!     { "type": "sphere", "name": "ball", "material": "glass", "center": [..], "radius": 0.3 },
//!     { "type": "obj", "name": "room", "file": "test-a/room.obj" }
//!   ]
//! }
//! ```
//! Triangles face the side about which their vertices wind counter-clockwise; a quad faces
//! `edge_u × edge_v`; spheres face outwards unless `"inward": true`. Surfaces are one-sided
//! (glass excepted) and emitters emit only towards the side they face.

use serde::Deserialize;
use std::collections::BTreeMap;

pub type V3 = [f32; 3];

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    pub camera: CameraSpec,
    #[serde(default)]
    pub materials: BTreeMap<String, MaterialSpec>,
    pub shapes: Vec<ShapeSpec>,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum FovAxisSpec {
    Horizontal,
    Vertical,
    Smaller,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    pub position: V3,
    pub look_at: V3,
    pub up: V3,
    /// Full field of view along `fov_axis`, degrees.
    pub fov_deg: f32,
    pub fov_axis: FovAxisSpec,
    pub width: u32,
    pub height: u32,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum MaterialSpec {
    Lambert { albedo: V3 },
    Phong { kd: V3, ks: V3, n: f32 },
    Mirror { reflectance: V3 },
    Glass { ior: f32 },
}

#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
pub enum ShapeSpec {
    Triangles {
        #[serde(default)]
        name: String,
        material: String,
        triangles: Vec<[V3; 3]>,
        #[serde(default)]
        emission: Option<V3>,
    },
    Quad {
        #[serde(default)]
        name: String,
        material: String,
        origin: V3,
        edge_u: V3,
        edge_v: V3,
        #[serde(default)]
        emission: Option<V3>,
    },
    Sphere {
        #[serde(default)]
        name: String,
        material: String,
        center: V3,
        radius: f32,
        #[serde(default)]
        inward: bool,
        #[serde(default)]
        emission: Option<V3>,
    },
    /// A Wavefront OBJ file (path relative to the scene file). Each OBJ object takes its MTL
    /// material (Kd → Lambert; Kd+Ks+Ns → Phong; illum 3 → mirror with Ks; illum 7 → glass
    /// with Ni; Ke → emission) unless `material` / `emission` override it for the whole file.
    Obj {
        #[serde(default)]
        name: String,
        file: String,
        #[serde(default)]
        material: Option<String>,
        #[serde(default)]
        emission: Option<V3>,
    },
}

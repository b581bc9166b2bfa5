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
//!
//! A triangles, quad or sphere shape with `"sensor": true` is also a sensor for `grdf flux`: it
//! measures the flux arriving at the side it faces, from the whole hemisphere or, with
//! `"sensor_cone_deg": θ` (0 < θ ≤ 90), from the directions within θ of its normal. It is
//! otherwise the surface it is (use a black Lambert material for a pure detector).

use serde::Deserialize;
use std::collections::BTreeMap;

pub type V3 = [f32; 3];

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    pub camera: CameraSpec,
    #[serde(default, deserialize_with = "tagged::map")]
    pub materials: BTreeMap<String, MaterialSpec>,
    #[serde(deserialize_with = "tagged::list")]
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

/// A material; in the file an object whose `type` names the variant.
#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum MaterialSpec {
    Lambert { albedo: V3 },
    Phong { kd: V3, ks: V3, n: f32 },
    Mirror { reflectance: V3 },
    Glass { ior: f32 },
}

/// A shape; in the file an object whose `type` names the variant.
#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum ShapeSpec {
    Triangles {
        #[serde(default)]
        name: String,
        material: String,
        triangles: Vec<[V3; 3]>,
        #[serde(default)]
        emission: Option<V3>,
        #[serde(default)]
        sensor: bool,
        #[serde(default)]
        sensor_cone_deg: Option<f32>,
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
        #[serde(default)]
        sensor: bool,
        #[serde(default)]
        sensor_cone_deg: Option<f32>,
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
        #[serde(default)]
        sensor: bool,
        #[serde(default)]
        sensor_cone_deg: Option<f32>,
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

/// Objects tagged by a `type` field (`{"type": "sphere", "radius": 1}`), read so that errors
/// name the innermost field. serde's internally tagged enums buffer the object and lose the
/// path inside it; here the object is rewritten to the externally tagged form
/// (`{"sphere": {"radius": 1}}`) and deserialized with its own path tracking, and the inner
/// path travels to the caller inside the error message between [`PATH_MARK`](tagged::PATH_MARK)s.
pub mod tagged {
    use serde::de::{DeserializeOwned, Error};
    use serde::{Deserialize, Deserializer};
    use serde_json::{Map, Value};
    use std::collections::BTreeMap;

    /// Brackets the inner path at the start of an error message: `\u{1f}PATH\u{1f}MESSAGE`.
    pub const PATH_MARK: char = '\u{1f}';

    fn one<T: DeserializeOwned>(value: Value) -> Result<T, (String, String)> {
        let Value::Object(mut obj) = value else {
            return Err((
                String::new(),
                format!("expected an object with a `type`, found {value}"),
            ));
        };
        let tag = match obj.remove("type") {
            Some(Value::String(t)) => t,
            Some(other) => {
                return Err(("type".into(), format!("expected a string, found {other}")));
            }
            None => return Err((String::new(), "missing field `type`".into())),
        };
        let mut outer = Map::new();
        outer.insert(tag, Value::Object(obj));
        serde_path_to_error::deserialize(Value::Object(outer)).map_err(|e| {
            let path = e.path().to_string();
            let msg = e.into_inner().to_string();
            // The first segment is the variant (the `type`); an unknown one is the type's fault.
            match path.split_once('.') {
                Some((_, inner)) if !inner.is_empty() => (inner.to_string(), msg),
                _ => ("type".into(), msg),
            }
        })
    }

    fn marked<E: Error>(prefix: &str, (inner, msg): (String, String)) -> E {
        let path = match (prefix.is_empty(), inner.is_empty()) {
            (_, true) => prefix.to_string(),
            (true, false) => inner,
            (false, false) => format!("{prefix}.{inner}"),
        };
        E::custom(format!("{PATH_MARK}{path}{PATH_MARK}{msg}"))
    }

    pub fn list<'de, D: Deserializer<'de>, T: DeserializeOwned>(d: D) -> Result<Vec<T>, D::Error> {
        let values = Vec::<Value>::deserialize(d)?;
        values
            .into_iter()
            .enumerate()
            .map(|(i, v)| one(v).map_err(|e| marked(&format!("[{i}]"), e)))
            .collect()
    }

    pub fn map<'de, D: Deserializer<'de>, T: DeserializeOwned>(
        d: D,
    ) -> Result<BTreeMap<String, T>, D::Error> {
        let values = BTreeMap::<String, Value>::deserialize(d)?;
        values
            .into_iter()
            .map(|(k, v)| match one(v) {
                Ok(t) => Ok((k, t)),
                Err(e) => Err(marked(&k, e)),
            })
            .collect()
    }
}

impl ShapeSpec {
    /// The shape's `name` (empty if it has none).
    pub fn name(&self) -> &str {
        match self {
            ShapeSpec::Triangles { name, .. }
            | ShapeSpec::Quad { name, .. }
            | ShapeSpec::Sphere { name, .. }
            | ShapeSpec::Obj { name, .. } => name,
        }
    }

    /// `sensor` and `sensor_cone_deg` (OBJ shapes cannot be sensors).
    pub fn sensor(&self) -> (bool, Option<f32>) {
        match self {
            ShapeSpec::Triangles {
                sensor,
                sensor_cone_deg,
                ..
            }
            | ShapeSpec::Quad {
                sensor,
                sensor_cone_deg,
                ..
            }
            | ShapeSpec::Sphere {
                sensor,
                sensor_cone_deg,
                ..
            } => (*sensor, *sensor_cone_deg),
            ShapeSpec::Obj { .. } => (false, None),
        }
    }
}

//! From a scene file to the render-ready [`Scene`], validating every field on the way.

use crate::error::SceneError;
use crate::format::{CameraSpec, FovAxisSpec, MaterialSpec, SceneFile, ShapeSpec, V3};
use crate::lights::{Emitter, Lights};
use crate::obj;
use crate::sensors::{Eye, Sensor};
use geometry::{Accel, Shape, Sphere, Triangle, Vec3};
use radiometry::bsdf::{Glass, Lambert, Mirror, Phong};
use radiometry::{Bsdf, Camera, DiffuseEmitter, FovAxis};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// No emitter on this primitive.
pub const NO_EMITTER: u32 = u32::MAX;

/// A scene ready to render. Primitives are indexed as in `accel.shapes()`; each has a material
/// and possibly an emitter.
pub struct Scene {
    pub path: PathBuf,
    pub accel: Accel,
    pub camera: Camera,
    pub materials: Vec<Bsdf>,
    pub material_names: Vec<String>,
    pub prim_material: Vec<u32>,
    pub prim_emitter: Vec<u32>,
    pub lights: Lights,
    /// The shapes marked `sensor`, in file order.
    pub sensors: Vec<Sensor>,
    /// Where eye subpaths start: the camera (images) or the sensors (flux).
    pub eye: Eye,
    /// SHA-256 of the scene file and of every OBJ/MTL file it references, hex.
    pub hash: String,
    /// The files the scene was read from: the scene file, then every OBJ and MTL file (the
    /// runner never writes over them).
    pub files: Vec<PathBuf>,
    /// Some material is a delta material (mirror, glass).
    pub has_delta_material: bool,
}

impl Scene {
    /// About how many bytes the scene holds: its shapes twice (input and BVH order), the BVH
    /// and the per-primitive tables.
    pub fn memory_bytes(&self) -> u64 {
        let prims = self.accel.shapes().len() as u64;
        prims * (2 * std::mem::size_of::<geometry::Shape>() as u64 + 64)
    }

    #[inline]
    pub fn bsdf(&self, prim: u32) -> &Bsdf {
        &self.materials[self.prim_material[prim as usize] as usize]
    }

    /// The emitter on a primitive, if any.
    #[inline]
    pub fn emitter(&self, prim: u32) -> Option<u32> {
        let e = self.prim_emitter[prim as usize];
        (e != NO_EMITTER).then_some(e)
    }

    /// Sets where eye subpaths start: the camera, or sensor k (for flux measurement). An error
    /// if there is no such sensor.
    pub fn set_eye(&mut self, eye: Eye) -> Result<(), SceneError> {
        if let Eye::Sensor(k) = eye
            && k as usize >= self.sensors.len()
        {
            let why = match self.sensors.len() {
                0 => "no shape is a sensor (`\"sensor\": true`): there is no flux to measure"
                    .to_string(),
                n => format!("there is no sensor {k}: the scene has {n}"),
            };
            return Err(SceneError::new(&self.path, "shapes", why));
        }
        self.eye = eye;
        Ok(())
    }

    /// Parses and builds a scene from JSON text; `path` names it in errors and resolves OBJ
    /// files relative to its folder.
    pub fn from_json(text: &str, path: &Path) -> Result<Scene, SceneError> {
        let de = &mut serde_json::Deserializer::from_str(text);
        let spec: SceneFile = serde_path_to_error::deserialize(&mut *de).map_err(|e| {
            let field = e.path().to_string();
            // `.` is the top level; `?` an unknown position (a syntax error: the message then
            // gives the line and column).
            let field = if field == "." || field == "?" {
                String::new()
            } else {
                field
            };
            let msg = e.into_inner().to_string();
            // A tagged object (shape, material) names its inner field in the message.
            let mark = crate::format::tagged::PATH_MARK;
            match msg.strip_prefix(mark).and_then(|m| m.split_once(mark)) {
                Some((inner, rest)) => {
                    let sep = if inner.starts_with('[') { "" } else { "." };
                    // serde_json appends " at line L column C" to custom errors.
                    SceneError::new(path, format!("{field}{sep}{inner}"), rest.to_string())
                }
                None => SceneError::new(path, field, msg),
            }
        })?;
        // Nothing but white space may follow the scene object.
        de.end()
            .map_err(|e| SceneError::new(path, "", format!("after the scene object: {e}")))?;
        let mut hasher = Sha256::new();
        hasher.update(text.as_bytes());
        build(spec, path, &mut hasher)
    }
}

/// Loads a scene file.
pub fn load(path: &Path) -> Result<Scene, SceneError> {
    let text = obj::read_bounded(path, MAX_SCENE_BYTES, "scene file")
        .map_err(|e| SceneError::new(path, "", format!("cannot read scene file: {e}")))?;
    Scene::from_json(&text, path)
}

/// The largest scene file read (inline triangles included).
pub const MAX_SCENE_BYTES: u64 = 256 << 20;

fn finite3(v: V3) -> bool {
    v.iter().all(|c| c.is_finite())
}

fn check_color(file: &Path, field: &str, v: V3, max: Option<f32>) -> Result<Vec3, SceneError> {
    if !finite3(v) {
        return Err(SceneError::new(
            file,
            field,
            "values must be finite numbers",
        ));
    }
    if v.iter().any(|&c| c < 0.0) {
        return Err(SceneError::new(
            file,
            field,
            format!("negative value in {v:?}"),
        ));
    }
    if let Some(m) = max
        && v.iter().any(|&c| c > m)
    {
        return Err(SceneError::new(
            file,
            field,
            format!("{v:?} exceeds {m}: the material would create energy"),
        ));
    }
    Ok(Vec3::from(v))
}

/// The largest coordinate (and sphere radius) accepted: areas and cross products of such
/// lengths still fit an f32.
const MAX_COORD: f32 = 1e15;

fn check_point(file: &Path, field: &str, v: V3) -> Result<Vec3, SceneError> {
    if !finite3(v) {
        return Err(SceneError::new(
            file,
            field,
            "coordinates must be finite numbers",
        ));
    }
    if v.iter().any(|c| c.abs() > MAX_COORD) {
        return Err(SceneError::new(
            file,
            field,
            format!("{v:?} has a coordinate beyond ±{MAX_COORD:e}"),
        ));
    }
    Ok(Vec3::from(v))
}

fn camera(file: &Path, c: &CameraSpec) -> Result<Camera, SceneError> {
    let pos = check_point(file, "camera.position", c.position)?;
    let at = check_point(file, "camera.look_at", c.look_at)?;
    let up = check_point(file, "camera.up", c.up)?;
    let view = at - pos;
    if view.length() < 1e-6 {
        return Err(SceneError::new(
            file,
            "camera.look_at",
            "equals camera.position: no view direction",
        ));
    }
    if up.length() < 1e-6 || view.normalize().cross(up.normalize()).length() < 1e-4 {
        return Err(SceneError::new(
            file,
            "camera.up",
            "is zero or parallel to the view direction (look_at − position): the image orientation is undefined",
        ));
    }
    if !(c.fov_deg.is_finite() && c.fov_deg > 0.0 && c.fov_deg < 179.0) {
        return Err(SceneError::new(
            file,
            "camera.fov_deg",
            format!("{} is not in (0, 179) degrees", c.fov_deg),
        ));
    }
    for (name, v) in [("camera.width", c.width), ("camera.height", c.height)] {
        if v == 0 || v > 16384 {
            return Err(SceneError::new(
                file,
                name,
                format!("{v} is not in 1..=16384 pixels"),
            ));
        }
    }
    let axis = match c.fov_axis {
        FovAxisSpec::Horizontal => FovAxis::Horizontal,
        FovAxisSpec::Vertical => FovAxis::Vertical,
        FovAxisSpec::Smaller => FovAxis::Smaller,
    };
    Ok(Camera::new(pos, at, up, c.fov_deg, axis, c.width, c.height))
}

/// Converts a material description into a BSDF, validating it.
pub fn material(file: &Path, field: &str, m: &MaterialSpec) -> Result<Bsdf, SceneError> {
    Ok(match *m {
        MaterialSpec::Lambert { albedo } => Bsdf::Lambert(Lambert {
            albedo: check_color(file, &format!("{field}.albedo"), albedo, Some(1.0))?,
        }),
        MaterialSpec::Phong { kd, ks, n } => {
            let kd = check_color(file, &format!("{field}.kd"), kd, Some(1.0))?;
            let ks = check_color(file, &format!("{field}.ks"), ks, Some(1.0))?;
            if !(n.is_finite() && n >= 0.0) {
                return Err(SceneError::new(
                    file,
                    format!("{field}.n"),
                    format!("{n} is not a finite exponent ≥ 0"),
                ));
            }
            Bsdf::Phong(Phong::new(kd, ks, n).map_err(|e| SceneError::new(file, field, e))?)
        }
        MaterialSpec::Mirror { reflectance } => {
            let r = check_color(
                file,
                &format!("{field}.reflectance"),
                reflectance,
                Some(1.0),
            )?;
            Bsdf::Mirror(Mirror::new(r).map_err(|e| SceneError::new(file, field, e))?)
        }
        MaterialSpec::Glass { ior } => {
            if !(ior.is_finite() && ior > 0.0) {
                return Err(SceneError::new(
                    file,
                    format!("{field}.ior"),
                    format!("{ior} is not a positive finite index of refraction"),
                ));
            }
            Bsdf::Glass(
                Glass::new(ior).map_err(|e| SceneError::new(file, format!("{field}.ior"), e))?,
            )
        }
    })
}

struct Builder<'a> {
    file: &'a Path,
    shapes: Vec<Shape>,
    prim_material: Vec<u32>,
    /// Emitter groups: one per scene shape (or OBJ object) that emits.
    groups: Vec<(Vec3, Vec<u32>)>,
    materials: Vec<Bsdf>,
    material_names: Vec<String>,
    by_name: BTreeMap<String, u32>,
}

impl Builder<'_> {
    /// Opens the emitter group that the primitives of one shape entry join (if it emits).
    fn open_group(&mut self, emission: Option<Vec3>) {
        if let Some(e) = emission {
            self.groups.push((e, Vec::new()));
        }
    }

    fn material_id(&self, field: &str, name: &str) -> Result<u32, SceneError> {
        self.by_name.get(name).copied().ok_or_else(|| {
            SceneError::new(
                self.file,
                field,
                format!("material `{name}` is not defined in `materials`"),
            )
        })
    }

    fn triangle(&self, field: &str, t: &[V3; 3], n: Option<&[V3; 3]>) -> Result<Shape, SceneError> {
        let p = [
            check_point(self.file, field, t[0])?,
            check_point(self.file, field, t[1])?,
            check_point(self.file, field, t[2])?,
        ];
        let tri = Triangle::new(p[0], p[1], p[2]);
        let scale = (p[1] - p[0]).length().max((p[2] - p[0]).length());
        // `<=` alone would let a NaN area through.
        if tri.area().partial_cmp(&(1e-10 * scale * scale)) != Some(std::cmp::Ordering::Greater) {
            return Err(SceneError::new(
                self.file,
                field,
                format!("degenerate triangle (zero area): {t:?}"),
            ));
        }
        let mut tri = tri;
        if let Some(n) = n {
            let ns = [Vec3::from(n[0]), Vec3::from(n[1]), Vec3::from(n[2])];
            if ns.iter().all(|v| v.is_finite() && v.length() > 1e-8) {
                tri.n = Some(ns.map(|v| v.normalize()));
            }
        }
        Ok(Shape::Triangle(tri))
    }

    fn emission(&self, field: &str, e: Option<V3>) -> Result<Option<Vec3>, SceneError> {
        match e {
            None => Ok(None),
            Some(v) => {
                let c = check_color(self.file, field, v, None)?;
                Ok((c.max_element() > 0.0).then_some(c))
            }
        }
    }
}

fn build(spec: SceneFile, file: &Path, hasher: &mut Sha256) -> Result<Scene, SceneError> {
    let camera = camera(file, &spec.camera)?;
    let mut files = vec![file.to_path_buf()];
    let mut b = Builder {
        file,
        shapes: Vec::new(),
        prim_material: Vec::new(),
        groups: Vec::new(),
        materials: Vec::new(),
        material_names: Vec::new(),
        by_name: BTreeMap::new(),
    };
    for (name, m) in &spec.materials {
        let bsdf = material(file, &format!("materials.{name}"), m)?;
        b.by_name.insert(name.clone(), b.materials.len() as u32);
        b.materials.push(bsdf);
        b.material_names.push(name.clone());
    }
    if spec.shapes.is_empty() {
        return Err(SceneError::new(file, "shapes", "the scene has no shapes"));
    }
    let base = file.parent().unwrap_or(Path::new("."));
    // Sensors: name, first and one-past-last primitive, cone half angle.
    let mut sensor_specs: Vec<(String, u32, u32, f32)> = Vec::new();
    for (i, s) in spec.shapes.iter().enumerate() {
        let f = format!("shapes[{i}]");
        let first_prim = b.shapes.len() as u32;
        match s {
            ShapeSpec::Triangles {
                material,
                triangles,
                emission,
                ..
            } => {
                let m = b.material_id(&format!("{f}.material"), material)?;
                let e = b.emission(&format!("{f}.emission"), *emission)?;
                if triangles.is_empty() {
                    return Err(SceneError::new(
                        file,
                        format!("{f}.triangles"),
                        "no triangles",
                    ));
                }
                b.open_group(e);
                for (j, t) in triangles.iter().enumerate() {
                    let shape = b.triangle(&format!("{f}.triangles[{j}]"), t, None)?;
                    push_grouped(&mut b, shape, m, e);
                }
            }
            ShapeSpec::Quad {
                material,
                origin,
                edge_u,
                edge_v,
                emission,
                ..
            } => {
                let m = b.material_id(&format!("{f}.material"), material)?;
                let e = b.emission(&format!("{f}.emission"), *emission)?;
                let o = check_point(file, &format!("{f}.origin"), *origin)?;
                let u = check_point(file, &format!("{f}.edge_u"), *edge_u)?;
                let v = check_point(file, &format!("{f}.edge_v"), *edge_v)?;
                if u.cross(v).length() <= 1e-10 * u.length_squared().max(v.length_squared()) {
                    return Err(SceneError::new(
                        file,
                        format!("{f}.edge_v"),
                        "is parallel to edge_u or zero: degenerate quad",
                    ));
                }
                b.open_group(e);
                for t in [[o, o + u, o + u + v], [o, o + u + v, o + v]] {
                    push_grouped(
                        &mut b,
                        Shape::Triangle(Triangle::new(t[0], t[1], t[2])),
                        m,
                        e,
                    );
                }
            }
            ShapeSpec::Sphere {
                material,
                center,
                radius,
                inward,
                emission,
                ..
            } => {
                let m = b.material_id(&format!("{f}.material"), material)?;
                let e = b.emission(&format!("{f}.emission"), *emission)?;
                let c = check_point(file, &format!("{f}.center"), *center)?;
                if !(radius.is_finite() && *radius > 0.0 && *radius <= MAX_COORD) {
                    return Err(SceneError::new(
                        file,
                        format!("{f}.radius"),
                        format!("{radius} is not a positive finite number ≤ {MAX_COORD:e}"),
                    ));
                }
                b.open_group(e);
                push_grouped(
                    &mut b,
                    Shape::Sphere(Sphere {
                        center: c,
                        radius: *radius,
                        inward: *inward,
                    }),
                    m,
                    e,
                );
            }
            ShapeSpec::Obj {
                file: obj_file,
                material: mat_name,
                emission,
                ..
            } => {
                let path = base.join(obj_file);
                let field = format!("{f}.file");
                let obj = obj::load_obj(file, &field, &path, mat_name.is_none())?;
                hash_file(hasher, file, &field, &path)?;
                files.push(path.clone());
                for mtl in obj.mtl_files {
                    if mtl.is_file() {
                        hash_file(hasher, file, &field, &mtl)?;
                        files.push(mtl);
                    }
                }
                let meshes = obj.meshes;
                let override_m = match mat_name {
                    Some(name) => Some(b.material_id(&format!("{f}.material"), name)?),
                    None => None,
                };
                let override_e = b.emission(&format!("{f}.emission"), *emission)?;
                for mesh in meshes {
                    let mf = format!("{f} ({}, object `{}`)", path.display(), mesh.name);
                    let m = match (override_m, &mesh.material) {
                        (Some(m), _) => m,
                        (None, Some((name, spec))) => {
                            let key = format!("{obj_file}:{name}");
                            match b.by_name.get(&key) {
                                Some(&id) => id,
                                None => {
                                    let bsdf =
                                        material(file, &format!("{mf}.material `{name}`"), spec)?;
                                    let id = b.materials.len() as u32;
                                    b.by_name.insert(key.clone(), id);
                                    b.materials.push(bsdf);
                                    b.material_names.push(key);
                                    id
                                }
                            }
                        }
                        (None, None) => {
                            return Err(SceneError::new(
                                file,
                                format!("{f}.material"),
                                format!(
                                    "object `{}` of {} has no MTL material and the shape names none",
                                    mesh.name,
                                    path.display()
                                ),
                            ));
                        }
                    };
                    let e = override_e.or(mesh.emission.map(Vec3::from));
                    if let Some(e) = e {
                        check_color(file, &format!("{mf}.Ke"), e.into(), None)?;
                    }
                    b.open_group(e);
                    for (j, t) in mesh.triangles.iter().enumerate() {
                        let n = mesh.normals.as_ref().map(|n| &n[j]);
                        let shape = b.triangle(&format!("{mf} face {j}"), t, n)?;
                        push_grouped(&mut b, shape, m, e);
                    }
                }
            }
        }
        if let Some(cone_deg) = sensor_cone(file, &f, s)? {
            let name = match s.name() {
                "" => f.clone(),
                n => n.to_string(),
            };
            if sensor_specs.iter().any(|x| x.0 == name) {
                return Err(SceneError::new(
                    file,
                    format!("{f}.name"),
                    format!("another sensor is named `{name}`: sensor names must be unique"),
                ));
            }
            sensor_specs.push((name, first_prim, b.shapes.len() as u32, cone_deg));
        }
    }
    let accel = Accel::new(std::mem::take(&mut b.shapes));
    let sensors = sensor_specs
        .into_iter()
        .map(|(name, a, z, cone)| Sensor::new(name, (a..z).collect(), cone, &accel))
        .collect();
    let mut prim_emitter = vec![NO_EMITTER; accel.shapes().len()];
    let mut emitters = Vec::new();
    for (radiance, prims) in b.groups.into_iter().filter(|g| !g.1.is_empty()) {
        for &p in &prims {
            prim_emitter[p as usize] = emitters.len() as u32;
        }
        emitters.push(Emitter::new(DiffuseEmitter { radiance }, prims, &accel));
    }
    if emitters.is_empty() {
        return Err(SceneError::new(
            file,
            "shapes",
            "no shape has a positive `emission`: the image would be black",
        ));
    }
    if !emitters
        .iter()
        .map(|e| e.power() as f64)
        .sum::<f64>()
        .is_finite()
    {
        return Err(SceneError::new(
            file,
            "shapes",
            "the emitters' power (π · area · radiance) overflows: `emission` or emitter size too large",
        ));
    }
    let lights = Lights::new(emitters);
    let hash = hasher
        .clone()
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    let has_delta_material = b.materials.iter().any(|m| m.is_delta());
    Ok(Scene {
        path: file.to_path_buf(),
        accel,
        camera,
        materials: b.materials,
        material_names: b.material_names,
        prim_material: b.prim_material,
        prim_emitter,
        lights,
        sensors,
        eye: Eye::Camera,
        hash,
        files,
        has_delta_material,
    })
}

/// The cone half angle of a shape that is a sensor (90° for the hemisphere), None if it is not.
fn sensor_cone(file: &Path, f: &str, s: &ShapeSpec) -> Result<Option<f32>, SceneError> {
    match s.sensor() {
        (false, None) => Ok(None),
        (false, Some(_)) => Err(SceneError::new(
            file,
            format!("{f}.sensor_cone_deg"),
            "is given but the shape is not a sensor (`\"sensor\": true`)",
        )),
        (true, None) => Ok(Some(90.0)),
        (true, Some(c)) if c.is_finite() && c > 0.0 && c <= 90.0 => Ok(Some(c)),
        (true, Some(c)) => Err(SceneError::new(
            file,
            format!("{f}.sensor_cone_deg"),
            format!("{c} is not an angle in (0, 90] degrees"),
        )),
    }
}

/// Adds a primitive to the scene and, if it emits, to the emitter group opened for its shape.
fn push_grouped(b: &mut Builder<'_>, shape: Shape, m: u32, e: Option<Vec3>) {
    let id = b.shapes.len() as u32;
    b.shapes.push(shape);
    b.prim_material.push(m);
    if e.is_some() {
        b.groups
            .last_mut()
            .expect("group opened by caller")
            .1
            .push(id);
    }
}

fn hash_file(h: &mut Sha256, scene: &Path, field: &str, path: &Path) -> Result<(), SceneError> {
    let bytes = std::fs::read(path).map_err(|e| {
        SceneError::new(scene, field, format!("cannot read {}: {e}", path.display()))
    })?;
    h.update(
        path.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default()
            .as_bytes(),
    );
    h.update((bytes.len() as u64).to_le_bytes());
    h.update(&bytes);
    Ok(())
}

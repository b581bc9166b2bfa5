//! OBJ/MTL meshes through tobj, mapped onto grdf materials.

use crate::error::SceneError;
use crate::format::MaterialSpec;
use std::path::Path;

/// One OBJ object: triangles (with shading normals if the file has them) and its material.
pub struct ObjMesh {
    pub name: String,
    pub triangles: Vec<[[f32; 3]; 3]>,
    pub normals: Option<Vec<[[f32; 3]; 3]>>,
    pub material: Option<(String, MaterialSpec)>,
    pub emission: Option<[f32; 3]>,
}

/// Maps an MTL material onto a grdf material: `illum 7` → glass (Ni), `illum 3` → mirror (Ks),
/// a non-zero Ks → Phong (Kd, Ks, Ns), otherwise Lambert (Kd).
fn map_mtl(m: &tobj::Material) -> Result<MaterialSpec, String> {
    let kd = m.diffuse.unwrap_or([0.0; 3]);
    let ks = m.specular.unwrap_or([0.0; 3]);
    Ok(match m.illumination_model {
        Some(7) => MaterialSpec::Glass {
            ior: m.optical_density.unwrap_or(1.5),
        },
        Some(3) => MaterialSpec::Mirror { reflectance: ks },
        _ if ks.iter().any(|&c| c > 0.0) => MaterialSpec::Phong {
            kd,
            ks,
            n: m.shininess
                .ok_or_else(|| format!("material `{}` has Ks but no Ns", m.name))?,
        },
        _ => MaterialSpec::Lambert { albedo: kd },
    })
}

/// The largest OBJ and MTL files read: beyond these a file is refused before it is parsed
/// (bounded time and memory on any input).
pub const MAX_OBJ_BYTES: u64 = 1 << 30;
pub const MAX_MTL_BYTES: u64 = 64 << 20;

/// Reads a text file of at most `limit` bytes that must be a regular file (not a directory,
/// device or pipe, which could be endless).
pub fn read_bounded(path: &Path, limit: u64, what: &str) -> Result<String, String> {
    let meta = std::fs::metadata(path)
        .map_err(|e| format!("cannot read {what} {}: {e}", path.display()))?;
    if !meta.is_file() {
        return Err(format!("{what} {} is not a regular file", path.display()));
    }
    if meta.len() > limit {
        return Err(format!(
            "{what} {} is {} bytes, more than the {limit} accepted",
            path.display(),
            meta.len()
        ));
    }
    let bytes =
        std::fs::read(path).map_err(|e| format!("cannot read {what} {}: {e}", path.display()))?;
    String::from_utf8(bytes)
        .map_err(|e| format!("{what} {} is not UTF-8 text: {e}", path.display()))
}

/// Checks the lines of an MTL file that tobj would otherwise mis-parse: a colour (`Ka`, `Kd`,
/// `Ks`, `Ke`, `Tf`) needs three numbers, `Ns`, `Ni`, `d`, `Tr` one, `illum` an integer.
fn check_mtl(path: &Path, text: &str) -> Result<(), String> {
    for (n, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let Some(key) = words.next() else { continue };
        let want = match key {
            "Ka" | "Kd" | "Ks" | "Ke" | "Tf" => 3,
            "Ns" | "Ni" | "d" | "Tr" | "illum" => 1,
            _ => continue,
        };
        let values: Vec<&str> = words.collect();
        let numbers = values
            .iter()
            .take(want)
            .filter(|w| w.parse::<f32>().is_ok())
            .count();
        let int_ok = key != "illum" || values.first().is_some_and(|w| w.parse::<u8>().is_ok());
        if numbers < want || !int_ok {
            return Err(format!(
                "{}: line {}: `{key}` needs {} {}, found `{}`",
                path.display(),
                n + 1,
                if want == 3 { "three" } else { "one" },
                if key == "illum" {
                    "integer 0..=255"
                } else if want == 3 {
                    "numbers"
                } else {
                    "number"
                },
                values.join(" ")
            ));
        }
    }
    Ok(())
}

/// An OBJ file's meshes and the MTL files it read.
pub struct ObjFile {
    pub meshes: Vec<ObjMesh>,
    pub mtl_files: Vec<std::path::PathBuf>,
}

/// Loads an OBJ file. With `need_materials` (the scene shape names no material override),
/// every `usemtl` must name a material of the OBJ's MTL files. Files are size-checked and MTL
/// lines validated before tobj parses them; a panic inside tobj becomes an error.
pub fn load_obj(
    scene_file: &Path,
    field: &str,
    obj_path: &Path,
    need_materials: bool,
) -> Result<ObjFile, SceneError> {
    let err = |msg: String| SceneError::new(scene_file, field, msg);
    if !obj_path.is_file() {
        return Err(err(format!(
            "OBJ file {} does not exist",
            obj_path.display()
        )));
    }
    let text = read_bounded(obj_path, MAX_OBJ_BYTES, "OBJ file").map_err(err)?;
    let dir = obj_path.parent().unwrap_or(Path::new("."));
    let mtl_read = std::cell::RefCell::new(Vec::new());
    let mtl_error = std::cell::RefCell::new(None::<String>);
    let loader = |mat: &Path| -> tobj::MTLLoadResult {
        let full = dir.join(mat);
        let checked = read_bounded(&full, MAX_MTL_BYTES, "MTL file")
            .and_then(|t| check_mtl(&full, &t).map(|()| t));
        mtl_read.borrow_mut().push(full);
        match checked {
            Ok(t) => tobj::load_mtl_buf(&mut t.as_bytes()),
            Err(e) => {
                mtl_error.borrow_mut().get_or_insert(e);
                Err(tobj::LoadError::MaterialParseError)
            }
        }
    };
    let parsed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        tobj::load_obj_buf(&mut text.as_bytes(), &tobj::GPU_LOAD_OPTIONS, loader)
    }))
    .map_err(|_| {
        err(format!(
            "cannot read OBJ file {}: the OBJ parser failed on it",
            obj_path.display()
        ))
    })?;
    if let Some(e) = mtl_error.into_inner() {
        return Err(err(e));
    }
    let mtl_files = mtl_read.into_inner();
    let (models, materials) =
        parsed.map_err(|e| err(format!("cannot read OBJ file {}: {e}", obj_path.display())))?;
    // tobj silently drops a `usemtl` whose material it did not find: check them here.
    let used: Vec<&str> = text
        .lines()
        .filter_map(|l| l.trim().strip_prefix("usemtl "))
        .map(str::trim)
        .collect();
    let materials = match materials {
        Ok(m) => m,
        Err(e) => {
            if models.iter().any(|m| m.mesh.material_id.is_some())
                || (need_materials && !used.is_empty())
            {
                let libs: Vec<String> = mtl_files.iter().map(|p| p.display().to_string()).collect();
                return Err(err(format!(
                    "cannot read the MTL file of {} (mtllib: {}): {e}",
                    obj_path.display(),
                    if libs.is_empty() {
                        "none".to_string()
                    } else {
                        libs.join(", ")
                    }
                )));
            }
            Vec::new()
        }
    };
    if need_materials
        && let Some(name) = used
            .iter()
            .find(|&&n| !materials.iter().any(|m| m.name == n))
    {
        return Err(err(format!(
            "{}: `usemtl {name}` names a material that its MTL files do not define",
            obj_path.display()
        )));
    }
    let mut out = Vec::new();
    for model in models {
        let mesh = &model.mesh;
        let p = |i: u32| {
            let i = i as usize * 3;
            [
                mesh.positions[i],
                mesh.positions[i + 1],
                mesh.positions[i + 2],
            ]
        };
        let has_normals = mesh.normals.len() == mesh.positions.len() && !mesh.normals.is_empty();
        let nrm = |i: u32| {
            let i = i as usize * 3;
            [mesh.normals[i], mesh.normals[i + 1], mesh.normals[i + 2]]
        };
        let mut triangles = Vec::with_capacity(mesh.indices.len() / 3);
        let mut normals = Vec::new();
        for f in mesh.indices.chunks_exact(3) {
            triangles.push([p(f[0]), p(f[1]), p(f[2])]);
            if has_normals {
                normals.push([nrm(f[0]), nrm(f[1]), nrm(f[2])]);
            }
        }
        let (material, emission) = match mesh.material_id {
            Some(id) => {
                let m = materials.get(id).ok_or_else(|| {
                    err(format!(
                        "{}: object `{}` uses a material missing from its MTL",
                        obj_path.display(),
                        model.name
                    ))
                })?;
                let spec = map_mtl(m).map_err(|e| err(format!("{}: {e}", obj_path.display())))?;
                let ke = m
                    .unknown_param
                    .get("Ke")
                    .and_then(|s| parse3(s))
                    .or(m.emissive);
                // Keep negative values: the scene builder rejects them.
                (
                    Some((m.name.clone(), spec)),
                    ke.filter(|k| k.iter().any(|&c| c != 0.0)),
                )
            }
            None => (None, None),
        };
        out.push(ObjMesh {
            name: model.name,
            triangles,
            normals: has_normals.then_some(normals),
            material,
            emission,
        });
    }
    Ok(ObjFile {
        meshes: out,
        mtl_files,
    })
}

fn parse3(s: &str) -> Option<[f32; 3]> {
    let v: Vec<f32> = s
        .split_whitespace()
        .filter_map(|x| x.parse().ok())
        .collect();
    (v.len() == 3).then(|| [v[0], v[1], v[2]])
}

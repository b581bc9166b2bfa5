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

/// Loads an OBJ file. With `need_materials` (the scene shape names no material override),
/// every `usemtl` must name a material of the OBJ's MTL files.
pub fn load_obj(
    scene_file: &Path,
    field: &str,
    obj_path: &Path,
    need_materials: bool,
) -> Result<Vec<ObjMesh>, SceneError> {
    let err = |msg: String| SceneError::new(scene_file, field, msg);
    if !obj_path.is_file() {
        return Err(err(format!(
            "OBJ file {} does not exist",
            obj_path.display()
        )));
    }
    let (models, materials) = tobj::load_obj(obj_path, &tobj::GPU_LOAD_OPTIONS)
        .map_err(|e| err(format!("cannot read OBJ file {}: {e}", obj_path.display())))?;
    // tobj silently drops a `usemtl` whose material it did not find: check them here.
    let text = std::fs::read_to_string(obj_path)
        .map_err(|e| err(format!("cannot read OBJ file {}: {e}", obj_path.display())))?;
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
                let libs: Vec<String> = mtl_files(obj_path, &text)
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect();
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
    Ok(out)
}

fn parse3(s: &str) -> Option<[f32; 3]> {
    let v: Vec<f32> = s
        .split_whitespace()
        .filter_map(|x| x.parse().ok())
        .collect();
    (v.len() == 3).then(|| [v[0], v[1], v[2]])
}

/// The MTL files an OBJ file names (`mtllib`), for the scene content hash.
pub fn mtl_files(obj_path: &Path, obj_text: &str) -> Vec<std::path::PathBuf> {
    let dir = obj_path.parent().unwrap_or(Path::new("."));
    obj_text
        .lines()
        .filter_map(|l| l.trim().strip_prefix("mtllib"))
        .flat_map(|rest| {
            rest.split_whitespace()
                .map(|f| dir.join(f))
                .collect::<Vec<_>>()
        })
        .collect()
}

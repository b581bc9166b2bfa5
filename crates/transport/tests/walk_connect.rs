//! The random walk (`walk.rs`) and the joining of subpaths (`connect.rs`) against values
//! worked out by hand: Russian roulette's continuation probability replayed from the same
//! random numbers, the throughputs it leaves (unchanged on an importance-sampled Lambert
//! surface, divided by `η²` on entering glass in radiance mode and not in importance mode),
//! the densities a walk records (the furnace sphere's area density is `1/area` everywhere;
//! zero around delta vertices; none when not asked for), `max_vertices`, the shading-normal
//! correction of light subpaths on a mesh with tilted vertex normals, the unweighted
//! contribution `C*_{s,t}` of every joining of random subpaths of the Cornell box, and the
//! shadow ray. Deterministic (fixed seeds); no statistical false positives. One test writes a
//! scene with an OBJ mesh into its own temporary folder and removes it. Found missing by
//! mutation testing (`docs/testing.md`).

use geometry::{RayCounts, Vec3};
use radiometry::{Bsdf, Spectrum};
use scene::Scene;
use transport::connect::{join, visible};
use transport::sampler::{SampleStream, SamplerKind, Stream};
use transport::vertex::{Link, Vertex, VertexKind, robust_origin};
use transport::walk::{WalkLimits, eye_subpath, light_subpath};

fn load(name: &str) -> Scene {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(name);
    scene::load(&p).unwrap()
}

fn from_json(json: &str) -> Scene {
    Scene::from_json(json, std::path::Path::new("walk-connect.json")).unwrap()
}

fn stream(seed: u64, pixel: u32, k: u32, s: Stream) -> SampleStream {
    SampleStream::new(SamplerKind::Independent, seed, pixel, k, s)
}

fn close(a: f32, b: f32, rel: f32) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-30)
}

fn close3(a: Spectrum, b: Spectrum, rel: f32) -> bool {
    (0..3).all(|i| close(a[i], b[i], rel))
}

const LIMITS: WalkLimits = WalkLimits {
    max_vertices: 24,
    roulette: true,
    roulette_after: 0,
    densities: true,
};

/// In the furnace (a closed Lambert sphere of albedo 0.8 seen from inside), every bounce's
/// sample weight `f cos / pdf` is 0.8, so roulette continues with q = 0.8 and leaves the
/// throughput at 1; the walk's length is the one replayed from the same random numbers
/// (continue while u < q), with no minimum depth. Without roulette the walk runs to
/// `max_vertices` and the throughput of vertex j is 0.8^(j−1).
#[test]
fn roulette_in_the_furnace() {
    let scene = load("furnace.json");
    let q = 0.8f32;
    let mut path = Vec::new();
    let mut counts = RayCounts::default();
    let (mut ended_early, mut went_on) = (0, 0);
    for k in 0..400u32 {
        let raster = glam::Vec2::new((k % 64) as f32 + 0.5, (k / 64) as f32 + 0.5);
        eye_subpath(
            &scene,
            raster,
            &mut stream(3, k, k, Stream::Eye),
            LIMITS,
            None,
            &mut path,
            &mut counts,
            None,
        );
        // Replay: each bounce takes a 2-D and two 1-D numbers from an aligned set, the last one
        // for roulette.
        let mut r = stream(3, k, k, Stream::Eye);
        let mut len = 2;
        let mut borderline = false;
        while len < LIMITS.max_vertices {
            r.align();
            r.next_2d();
            r.next_1d();
            let u = r.next_1d();
            borderline |= (u - q).abs() < 1e-4;
            if u >= q {
                break;
            }
            len += 1;
        }
        if borderline {
            continue;
        }
        assert_eq!(
            path.len(),
            len,
            "sample {k}: walk of {} vertices, replay {len}",
            path.len()
        );
        ended_early += usize::from(len == 2);
        went_on += usize::from(len > 4);
        for (j, v) in path.iter().enumerate() {
            assert!(
                close3(v.beta, Spectrum::ONE, 1e-4),
                "sample {k} vertex {j}: β {}",
                v.beta
            );
        }
    }
    assert!(
        ended_early > 20 && went_on > 20,
        "{ended_early} walks ended at once, {went_on} went on"
    );

    let limits = WalkLimits {
        max_vertices: 8,
        roulette: false,
        roulette_after: 0,
        densities: false,
    };
    for k in 0..50u32 {
        let raster = glam::Vec2::new(10.5 + k as f32, 20.5);
        eye_subpath(
            &scene,
            raster,
            &mut stream(4, k, k, Stream::Eye),
            limits,
            None,
            &mut path,
            &mut counts,
            None,
        );
        assert_eq!(path.len(), 8, "no roulette: the walk runs to max_vertices");
        for (j, v) in path.iter().enumerate().skip(1) {
            let want = 0.8f32.powi(j as i32 - 1);
            assert!(
                close3(v.beta, Spectrum::splat(want), 1e-4),
                "vertex {j}: β {} vs {want}",
                v.beta
            );
        }
        light_subpath(
            &scene,
            &mut stream(4, k, k, Stream::Light),
            limits,
            None,
            &mut path,
            &mut counts,
        );
        assert_eq!(
            path.len(),
            8,
            "no roulette: the light walk runs to max_vertices"
        );
        // β of y0 is Le / pdf_area (area 4π, radiance 1), times cos / pdf = π for the
        // cosine-sampled emission, then 0.8 per bounce.
        let area = 4.0 * std::f32::consts::PI;
        for (j, v) in path.iter().enumerate() {
            let want = if j == 0 {
                area
            } else {
                area * std::f32::consts::PI * 0.8f32.powi(j as i32 - 1)
            };
            assert!(
                close3(v.beta, Spectrum::splat(want), 1e-4),
                "light vertex {j}: β {} vs {want}",
                v.beta
            );
        }
    }
}

/// `max_vertices` counts the start vertex: 0 gives an empty light subpath, 1 the start vertex
/// alone, 2 one hit.
#[test]
fn max_vertices_counts_the_start_vertex() {
    let scene = load("furnace.json");
    let mut path = Vec::new();
    let mut counts = RayCounts::default();
    for (max, eye_len, light_len) in [(0, 1, 0), (1, 1, 1), (2, 2, 2), (3, 3, 3)] {
        let limits = WalkLimits {
            max_vertices: max,
            roulette: false,
            roulette_after: 0,
            densities: true,
        };
        let raster = glam::Vec2::new(32.5, 32.5);
        eye_subpath(
            &scene,
            raster,
            &mut stream(1, 0, 0, Stream::Eye),
            limits,
            None,
            &mut path,
            &mut counts,
            None,
        );
        assert_eq!(path.len(), eye_len, "eye subpath with max_vertices {max}");
        light_subpath(
            &scene,
            &mut stream(1, 0, 0, Stream::Light),
            limits,
            None,
            &mut path,
            &mut counts,
        );
        assert_eq!(
            path.len(),
            light_len,
            "light subpath with max_vertices {max}"
        );
    }
}

/// The densities a walk records: inside the furnace sphere every cosine-sampled vertex has
/// area density `1/(4π)` in both directions; the first hit's `pdf_fwd` is the camera's
/// density converted to area and the pinhole's `pdf_rev` the first hit's cosine density
/// converted with no cosine at the pinhole; the last two vertices have no `pdf_rev` yet. Without
/// `densities` nothing is recorded.
#[test]
fn recorded_densities_in_the_furnace() {
    let scene = load("furnace.json");
    let mut path = Vec::new();
    let mut counts = RayCounts::default();
    let inv_area = 1.0 / (4.0 * std::f32::consts::PI);
    let limits = WalkLimits {
        max_vertices: 6,
        roulette: false,
        roulette_after: 0,
        densities: true,
    };
    for k in 0..50u32 {
        let raster = glam::Vec2::new(3.5 + k as f32, 40.5);
        eye_subpath(
            &scene,
            raster,
            &mut stream(8, k, k, Stream::Eye),
            limits,
            None,
            &mut path,
            &mut counts,
            None,
        );
        assert_eq!(path.len(), 6);
        let (z0, z1) = (&path[0], &path[1]);
        let d = z1.p - z0.p;
        let w = d.normalize();
        let want = scene.camera.pdf_direction(w) * z1.ng.dot(w).abs() / d.length_squared();
        assert!(
            close(z1.pdf_fwd, want, 1e-3),
            "z1 pdf_fwd {} vs {want}",
            z1.pdf_fwd
        );
        let back = (z0.p - z1.p).normalize();
        let want = z1.ns.dot(back).max(0.0) / std::f32::consts::PI / d.length_squared();
        assert!(
            close(z0.pdf_rev, want, 1e-3),
            "z0 pdf_rev {} vs {want}",
            z0.pdf_rev
        );
        for (j, v) in path.iter().enumerate() {
            if j >= 2 {
                assert!(
                    close(v.pdf_fwd, inv_area, 1e-3),
                    "z{j} pdf_fwd {}",
                    v.pdf_fwd
                );
            }
            if (1..4).contains(&j) {
                assert!(
                    close(v.pdf_rev, inv_area, 1e-3),
                    "z{j} pdf_rev {}",
                    v.pdf_rev
                );
            }
        }
        // The reverse densities of the last two vertices need a vertex beyond them.
        assert_eq!(
            (path[4].pdf_rev, path[5].pdf_rev),
            (0.0, 0.0),
            "no reverse density yet"
        );

        light_subpath(
            &scene,
            &mut stream(8, k, k, Stream::Light),
            limits,
            None,
            &mut path,
            &mut counts,
        );
        assert_eq!(path.len(), 6);
        assert!(
            close(path[0].pdf_fwd, inv_area, 1e-4),
            "y0: light-selection density"
        );
        for (j, v) in path.iter().enumerate() {
            if j >= 1 {
                assert!(
                    close(v.pdf_fwd, inv_area, 1e-3),
                    "y{j} pdf_fwd {}",
                    v.pdf_fwd
                );
            }
            if j < 4 {
                assert!(
                    close(v.pdf_rev, inv_area, 1e-3),
                    "y{j} pdf_rev {}",
                    v.pdf_rev
                );
            }
        }

        let none = WalkLimits {
            densities: false,
            ..limits
        };
        eye_subpath(
            &scene,
            raster,
            &mut stream(8, k, k, Stream::Eye),
            none,
            None,
            &mut path,
            &mut counts,
            None,
        );
        for v in &path[1..] {
            assert_eq!(
                (v.pdf_fwd, v.pdf_rev),
                (0.0, 0.0),
                "densities recorded unasked"
            );
        }
    }
}

/// A glass sphere (η = 1.5) in a lit room, with a mirror sphere: on eye subpaths a glass
/// vertex keeps the throughput on reflection, divides it by η² on entering and multiplies it
/// by η² on leaving (radiance compression, with roulette continuing with probability 1:
/// the η² scale undoes the compression); on light subpaths (importance) it keeps it either
/// way. The densities next to a delta vertex are not recorded (zero).
#[test]
fn glass_scales_radiance_not_importance() {
    let scene = from_json(
        r#"{
      "camera": { "position": [0, 0, 2], "look_at": [0, 0, 0], "up": [0, 1, 0],
                  "fov_deg": 50, "fov_axis": "vertical", "width": 16, "height": 16 },
      "materials": {
        "white": { "type": "lambert", "albedo": [0.6, 0.6, 0.6] },
        "mirror": { "type": "mirror", "reflectance": [0.9, 0.9, 0.9] },
        "glass": { "type": "glass", "ior": 1.5 }
      },
      "shapes": [
        { "type": "sphere", "material": "white", "center": [0, 0, 0], "radius": 2.5,
          "inward": true, "emission": [1, 1, 1] },
        { "type": "sphere", "material": "glass", "center": [0, 0, 0], "radius": 1 },
        { "type": "sphere", "material": "mirror", "center": [0, 1.6, 0], "radius": 0.4 }
      ]
    }"#,
    );
    let eta2 = 1.5f32 * 1.5;
    let mut path = Vec::new();
    let mut counts = RayCounts::default();
    let (mut entered, mut left, mut reflected, mut light_glass) = (0, 0, 0, 0);
    let mut delta_seen = 0;
    for roulette in [true, false] {
        let limits = WalkLimits {
            max_vertices: 12,
            roulette,
            roulette_after: 0,
            densities: true,
        };
        for k in 0..300u32 {
            let raster = glam::Vec2::new((k % 16) as f32 + 0.5, ((k / 16) % 16) as f32 + 0.5);
            eye_subpath(
                &scene,
                raster,
                &mut stream(6, k, k, Stream::Eye),
                limits,
                None,
                &mut path,
                &mut counts,
                None,
            );
            for j in 1..path.len().saturating_sub(1) {
                let v = &path[j];
                if !matches!(scene.bsdf(v.prim), Bsdf::Glass(_)) {
                    continue;
                }
                let wo = (path[j - 1].p - v.p).normalize();
                let wi = (path[j + 1].p - v.p).normalize();
                let (co, ci) = (wo.dot(v.ng), wi.dot(v.ng));
                let want = if co.signum() == ci.signum() {
                    reflected += 1;
                    v.beta
                } else if co > 0.0 {
                    entered += 1;
                    v.beta / eta2
                } else {
                    left += 1;
                    v.beta * eta2
                };
                let next = path[j + 1].beta;
                assert!(
                    close3(next, want, 1e-4),
                    "roulette {roulette}, sample {k}, glass vertex {j}: β {} → {next}, want {want}",
                    v.beta
                );
            }
            delta_seen += check_delta_densities(&path);
            light_subpath(
                &scene,
                &mut stream(6, k, k, Stream::Light),
                limits,
                None,
                &mut path,
                &mut counts,
            );
            for j in 1..path.len().saturating_sub(1) {
                if matches!(scene.bsdf(path[j].prim), Bsdf::Glass(_)) {
                    light_glass += 1;
                    assert!(
                        close3(path[j + 1].beta, path[j].beta, 1e-4),
                        "light subpath: glass changed β {} → {}",
                        path[j].beta,
                        path[j + 1].beta
                    );
                }
            }
            delta_seen += check_delta_densities(&path);
        }
    }
    assert!(delta_seen > 100, "{delta_seen} delta vertices");
    assert!(
        entered > 50 && left > 50 && reflected > 5 && light_glass > 5,
        "entered {entered}, left {left}, reflected {reflected}, light-subpath glass {light_glass}"
    );
}

/// No density is recorded across a delta vertex: neither the `pdf_fwd` of the vertex after it
/// nor the `pdf_rev` of the vertex before it (those are sampled by the delta lobe). Returns
/// how many delta vertices it saw.
fn check_delta_densities(path: &[Vertex]) -> usize {
    let mut seen = 0;
    for j in 1..path.len() {
        if path[j].delta {
            if j + 1 < path.len() {
                assert_eq!(path[j + 1].pdf_fwd, 0.0, "pdf_fwd after delta vertex {j}");
            }
            assert_eq!(path[j - 1].pdf_rev, 0.0, "pdf_rev before delta vertex {j}");
            seen += 1;
        }
    }
    seen
}

/// A closed box as an OBJ mesh whose vertex normals are tilted against the faces (every face
/// has one shading normal, 0.4 of an edge direction off its geometric normal), lit by a quad:
/// on light subpaths (importance) each Lambert bounce multiplies the throughput by the albedo
/// and the adjoint correction `|wo·ns| |wi·ng| / (|wo·ng| |wi·ns|)`, on eye subpaths by the
/// albedo alone; no bounce leaves a surface through the side its geometric normal does not
/// face. Written to and read from this test's own temporary folder.
#[test]
fn shading_normal_correction_on_light_subpaths_only() {
    let dir = std::env::temp_dir().join(format!("grdf-walk-connect-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut obj = String::new();
    let mut nv = 0;
    // (origin, edge u, edge v) with u × v pointing into the box.
    let faces: [([f32; 3], [f32; 3], [f32; 3]); 6] = [
        ([-1., -1., -1.], [0., 0., 2.], [2., 0., 0.]),
        ([-1., 1., -1.], [2., 0., 0.], [0., 0., 2.]),
        ([-1., -1., -1.], [2., 0., 0.], [0., 2., 0.]),
        ([-1., -1., 1.], [0., 2., 0.], [2., 0., 0.]),
        ([-1., -1., -1.], [0., 2., 0.], [0., 0., 2.]),
        ([1., -1., -1.], [0., 0., 2.], [0., 2., 0.]),
    ];
    for (f, (o, u, v)) in faces.iter().enumerate() {
        let (o, u, v) = (Vec3::from(*o), Vec3::from(*u), Vec3::from(*v));
        let ng = u.cross(v).normalize();
        let ns = (ng + 0.4 * u.normalize()).normalize();
        for c in [o, o + u, o + u + v, o + v] {
            obj += &format!("v {} {} {}\n", c.x, c.y, c.z);
        }
        obj += &format!("vn {} {} {}\n", ns.x, ns.y, ns.z);
        let (a, b, c, d) = (nv + 1, nv + 2, nv + 3, nv + 4);
        let n = f + 1;
        obj += &format!("f {a}//{n} {b}//{n} {c}//{n}\nf {a}//{n} {c}//{n} {d}//{n}\n");
        nv += 4;
    }
    std::fs::write(dir.join("box.obj"), obj).unwrap();
    let json = r#"{
      "camera": { "position": [0, 0, 0.8], "look_at": [0, 0, 0], "up": [0, 1, 0],
                  "fov_deg": 70, "fov_axis": "vertical", "width": 16, "height": 16 },
      "materials": { "white": { "type": "lambert", "albedo": [0.7, 0.7, 0.7] } },
      "shapes": [
        { "type": "obj", "file": "box.obj", "material": "white" },
        { "type": "sphere", "material": "white", "center": [0, 0, 0], "radius": 3, "inward": true },
        { "type": "quad", "material": "white", "origin": [-0.3, 0.9, -0.3], "edge_u": [0.6, 0, 0],
          "edge_v": [0, 0, 0.6], "emission": [4, 4, 4] }
      ]
    }"#;
    let path_json = dir.join("scene.json");
    std::fs::write(&path_json, json).unwrap();
    let scene = scene::load(&path_json).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();

    let limits = WalkLimits {
        max_vertices: 8,
        roulette: false,
        roulette_after: 0,
        densities: false,
    };
    let mut path = Vec::new();
    let mut counts = RayCounts::default();
    let (mut corrected, mut checked) = (0, 0);
    for k in 0..400u32 {
        for importance in [true, false] {
            if importance {
                light_subpath(
                    &scene,
                    &mut stream(9, k, k, Stream::Light),
                    limits,
                    None,
                    &mut path,
                    &mut counts,
                );
            } else {
                // Off the image's diagonals: a camera ray along one hits the box exactly on an
                // edge, where a bounce can slip through the adjacent face (offset origins).
                let raster = glam::Vec2::new((k % 16) as f32 + 0.37, ((k / 16) % 16) as f32 + 0.61);
                eye_subpath(
                    &scene,
                    raster,
                    &mut stream(9, k, k, Stream::Eye),
                    limits,
                    None,
                    &mut path,
                    &mut counts,
                    None,
                );
            }
            for j in 1..path.len().saturating_sub(1) {
                let v = &path[j];
                let wo = (path[j - 1].p - v.p).normalize();
                let wi = (path[j + 1].p - v.p).normalize();
                let cos = [wo.dot(v.ns), wi.dot(v.ng), wo.dot(v.ng), wi.dot(v.ns)];
                // The light-leak guard: a walk never leaves a surface through the side its
                // geometric normal does not face, even where the shading hemisphere reaches
                // below it (a leaking walk would go on to the sphere around the box).
                assert!(
                    (path[j + 1].p - v.p).dot(v.ng) > 0.0 && (path[j - 1].p - v.p).dot(v.ng) > 0.0,
                    "subpath {k} leaves vertex {j} through the wrong side"
                );
                let short = (path[j - 1].p - v.p)
                    .length()
                    .min((path[j + 1].p - v.p).length());
                if cos.iter().any(|c| c.abs() < 0.05) || short < 0.05 {
                    continue; // grazing or near a corner: offset ray origins skew the cosines
                }
                let corr = if importance {
                    (cos[0] * cos[1] / (cos[2] * cos[3])).abs()
                } else {
                    1.0
                };
                let want = v.beta * 0.7 * corr;
                let got = path[j + 1].beta;
                assert!(
                    close3(got, want, 2e-3),
                    "{} subpath {k} vertex {j}: β {} → {got}, want {want} (correction {corr}, cosines {cos:?}, {short})",
                    if importance { "light" } else { "eye" },
                    v.beta
                );
                checked += 1;
                corrected += usize::from(importance && (corr - 1.0).abs() > 0.05);
            }
        }
    }
    assert!(
        checked > 400 && corrected > 100,
        "{checked} bounces checked, {corrected} corrected"
    );
}

/// What a vertex sends towards `q`, by hand: a light vertex its cosine (one-sided), the camera
/// `We · cos`, a Lambert surface `albedo/π · |cos|` where both directions lie on the side its
/// normals face (shading and geometric normals agree in the Cornell box), else nothing.
fn hand_toward(scene: &Scene, v: &Vertex, prev: Option<&Vertex>, q: Vec3) -> Spectrum {
    let w = (q - v.p).normalize();
    match v.kind {
        VertexKind::Camera => {
            Spectrum::splat(scene.camera.importance(w) * scene.camera.cos_theta(w))
        }
        VertexKind::Light => Spectrum::splat(v.ng.dot(w).max(0.0)),
        VertexKind::Surface => {
            let Bsdf::Lambert(l) = scene.bsdf(v.prim) else {
                panic!("the Cornell box is all Lambert");
            };
            assert_eq!(v.ns, v.ng, "flat shading");
            let wo = (prev.unwrap().p - v.p).normalize();
            if wo.dot(v.ng) > 0.0 && w.dot(v.ng) > 0.0 {
                l.albedo * (w.dot(v.ns) / std::f32::consts::PI)
            } else {
                Spectrum::ZERO
            }
        }
    }
}

/// `C*_{s,t}` of every joining (s ≥ 0, t ≥ 1) of random light and eye subpaths of the Cornell
/// box, against `α^L · f_y · f_z · α^E / d²` by hand (the emitted radiance times `α^E` for
/// s = 0; the camera's raster position for t = 1); zero values must come back as `None`.
#[test]
fn join_values_by_hand() {
    let scene = load("cornell-box.json");
    let (mut eye, mut light) = (Vec::new(), Vec::new());
    let mut counts = RayCounts::default();
    let (mut some, mut none, mut hits, mut splats) = (0, 0, 0, 0);
    let (w, h) = (scene.camera.width, scene.camera.height);
    for k in 0..300u32 {
        let pixel = (k * 104_729) % (w * h);
        let raster = glam::Vec2::new((pixel % w) as f32 + 0.5, (pixel / w) as f32 + 0.5);
        eye_subpath(
            &scene,
            raster,
            &mut stream(2, pixel, k, Stream::Eye),
            LIMITS,
            None,
            &mut eye,
            &mut counts,
            None,
        );
        light_subpath(
            &scene,
            &mut stream(2, pixel, k, Stream::Light),
            LIMITS,
            None,
            &mut light,
            &mut counts,
        );
        for t in 1..=eye.len() {
            if t >= 2 {
                let z = &eye[t - 1];
                let got = join(&scene, &[], &eye[..t], None);
                let want = scene.emitter(z.prim).map_or(Spectrum::ZERO, |e| {
                    let le = scene.lights.emitters[e as usize].emission.radiance;
                    let w = (eye[t - 2].p - z.p).normalize();
                    if z.ng.dot(w) > 0.0 {
                        z.beta * le
                    } else {
                        Spectrum::ZERO
                    }
                });
                match got {
                    None => assert_eq!(want.max_element(), 0.0, "(0,{t}): None, want {want}"),
                    Some(j) => {
                        assert!(
                            close3(j.value, want, 1e-5),
                            "(0,{t}): {} vs {want}",
                            j.value
                        );
                        assert!(j.value.max_element() > 0.0, "(0,{t}): zero is None");
                        assert!(j.raster.is_none());
                        hits += 1;
                    }
                }
            }
            for s in 1..=light.len() {
                let (y, z) = (&light[s - 1], &eye[t - 1]);
                let got = join(&scene, &light[..s], &eye[..t], None);
                let fy = hand_toward(&scene, y, s.checked_sub(2).map(|i| &light[i]), z.p);
                let fz = hand_toward(&scene, z, t.checked_sub(2).map(|i| &eye[i]), y.p);
                let d2 = (y.p - z.p).length_squared();
                let want = y.beta * fy * fz * z.beta / d2;
                match got {
                    None => {
                        assert!(want.max_element() <= 0.0, "({s},{t}): None, want {want}");
                        none += 1;
                    }
                    Some(j) => {
                        assert!(
                            close3(j.value, want, 1e-4),
                            "({s},{t}): {} vs {want}",
                            j.value
                        );
                        assert!(j.value.max_element() > 0.0, "({s},{t}): zero is None");
                        if t == 1 {
                            let r = j.raster.expect("a splat has a raster position");
                            let want_r = scene
                                .camera
                                .raster_of_direction((y.p - z.p).normalize())
                                .unwrap();
                            assert!((r - want_r).length() < 1e-3);
                            splats += 1;
                        } else {
                            assert!(j.raster.is_none());
                        }
                        some += 1;
                    }
                }
            }
        }
    }
    assert!(
        some > 1000 && none > 100 && hits > 10 && splats > 50,
        "{some} joinings with a value, {none} without, {hits} emitter hits, {splats} splats"
    );
}

/// The shadow ray: two points on a floor with a wall between them do not see each other;
/// moved to the same side of it, they do; the same for the pinhole (no normal).
#[test]
fn visibility_by_hand() {
    let scene = from_json(
        r#"{
      "camera": { "position": [-1.5, 1, 3], "look_at": [0, 0, 0], "up": [0, 1, 0],
                  "fov_deg": 50, "fov_axis": "vertical", "width": 8, "height": 8 },
      "materials": { "white": { "type": "lambert", "albedo": [0.5, 0.5, 0.5] } },
      "shapes": [
        { "type": "quad", "material": "white", "origin": [-2, 0, -2], "edge_u": [0, 0, 4], "edge_v": [4, 0, 0] },
        { "type": "quad", "material": "white", "origin": [0, 0, -2], "edge_u": [0, 1, 0], "edge_v": [0, 0, 4],
          "emission": [1, 1, 1] }
      ]
    }"#,
    );
    let at = |x: f32, z: f32| {
        let p = Vec3::new(x, 0.0, z);
        // Reached from above the floor.
        let (origin, front) = robust_origin(p, Vec3::Y, Vec3::Y);
        Vertex {
            kind: VertexKind::Surface,
            p,
            ng: Vec3::Y,
            ns: Vec3::Y,
            prim: 0,
            beta: Spectrum::ONE,
            pdf_fwd: 0.0,
            pdf_rev: 0.0,
            delta: false,
            origin,
            front,
            link: Link::NONE,
        }
    };
    let mut counts = RayCounts::default();
    assert!(
        !visible(&scene, &at(-1.0, 0.0), &at(1.0, 0.0), &mut counts),
        "through the wall"
    );
    assert!(
        !visible(&scene, &at(1.0, 0.5), &at(-1.0, -0.5), &mut counts),
        "through the wall"
    );
    assert!(
        visible(&scene, &at(-1.5, 0.0), &at(-0.5, 1.0), &mut counts),
        "same side"
    );
    assert!(
        visible(&scene, &at(0.5, 0.0), &at(1.5, -1.0), &mut counts),
        "same side"
    );
    // The pinhole is on the wall's −x side: it sees the floor there, not behind the wall.
    let cam = Vertex::camera(scene.camera.position);
    assert!(
        visible(&scene, &at(-1.0, 1.0), &cam, &mut counts),
        "the pinhole sees the floor"
    );
    assert!(
        !visible(&scene, &at(1.0, -1.0), &cam, &mut counts),
        "behind the wall"
    );
}

/// `SurfaceBsdf`, the world-space BSDF of a vertex, on a vertex with a shading normal tilted
/// against its geometric normal: `f_cos` is `f · |wi·ns|` (times the adjoint correction in
/// importance mode) and `pdf` the material's density, both in the shading frame (`z` = ns; the
/// Phong lobe needs the whole frame, Lambert only the cosines), and both are zero wherever the
/// geometric and shading normals disagree about the side of `wo` or `wi` (the light-leak
/// guard), including a direction exactly in the geometric tangent plane.
#[test]
fn surface_bsdf_values_and_light_leak_guard() {
    use radiometry::bsdf::shading_normal_correction;
    use radiometry::{Frame, TransportMode};
    use transport::walk::SurfaceBsdf;
    let scene = from_json(
        r#"{
      "camera": { "position": [0, 1, 3], "look_at": [0, 0, 0], "up": [0, 1, 0],
                  "fov_deg": 50, "fov_axis": "vertical", "width": 8, "height": 8 },
      "materials": {
        "white": { "type": "lambert", "albedo": [0.5, 0.6, 0.7] },
        "gloss": { "type": "phong", "kd": [0.2, 0.2, 0.2], "ks": [0.6, 0.5, 0.4], "n": 20 }
      },
      "shapes": [
        { "type": "quad", "material": "white", "origin": [-2, 0, -2], "edge_u": [0, 0, 4], "edge_v": [4, 0, 0],
          "emission": [1, 1, 1] },
        { "type": "quad", "material": "gloss", "origin": [-2, 1, -2], "edge_u": [0, 0, 4], "edge_v": [4, 0, 0] }
      ]
    }"#,
    );
    let prims = scene.prim_material.len() as u32;
    let find = |lambert: bool| {
        (0..prims)
            .find(|&p| matches!(scene.bsdf(p), Bsdf::Lambert(_)) == lambert)
            .unwrap()
    };
    let ng = Vec3::Z;
    let ns = Vec3::new(0.5, 0.2, 1.0).normalize();
    let wo = Vec3::new(0.3, 0.2, 0.9).normalize();
    let good = [
        Vec3::new(-0.2, 0.3, 0.8).normalize(),
        Vec3::new(-0.3, -0.2, 0.9).normalize(), // near the mirror direction of wo
        Vec3::new(0.7, -0.1, 0.3).normalize(),
    ];
    // wi·ng > 0 > wi·ns, wi·ns > 0 > wi·ng, wi·ng = 0 < wi·ns, and wi below both.
    let leaks = [
        Vec3::new(-0.9, 0.0, 0.2).normalize(),
        Vec3::new(0.9, 0.0, -0.2).normalize(),
        Vec3::new(0.6, 0.8, 0.0),
        Vec3::new(0.1, 0.1, -0.9).normalize(),
    ];
    for lambert in [true, false] {
        let v = Vertex {
            kind: VertexKind::Surface,
            p: Vec3::ZERO,
            ng,
            ns,
            prim: find(lambert),
            beta: Spectrum::ONE,
            pdf_fwd: 0.0,
            pdf_rev: 0.0,
            delta: false,
            origin: robust_origin(Vec3::ZERO, ng, wo).0,
            front: Some(true),
            link: Link::NONE,
        };
        let surf = SurfaceBsdf::at(&scene, &v);
        let frame = Frame::from_z(ns);
        assert_eq!(surf.frame().z, ns);
        let bsdf = scene.bsdf(v.prim);
        for (k, wi) in good.into_iter().enumerate() {
            let (lo, li) = (frame.to_local(wo), frame.to_local(wi));
            let f = bsdf.eval(lo, li, TransportMode::Radiance) * wi.dot(ns).abs();
            assert!(f.max_element() > 0.0);
            let got = surf.f_cos(wo, wi, TransportMode::Radiance);
            assert!(
                close3(got, f, 1e-5),
                "lambert {lambert} dir {k}: f cos {got} vs {f}"
            );
            let corr = shading_normal_correction(wo, wi, ng, ns);
            assert!((corr - 1.0).abs() > 0.01);
            let got = surf.f_cos(wo, wi, TransportMode::Importance);
            assert!(
                close3(got, f * corr, 1e-5),
                "importance: {got} vs {}",
                f * corr
            );
            let pdf = bsdf.pdf(lo, li);
            assert!(
                pdf > 0.0 && close(surf.pdf(wo, wi), pdf, 1e-5),
                "pdf {} vs {pdf}",
                surf.pdf(wo, wi)
            );
            // A leaking wo sees nothing either.
            for bad in leaks {
                for mode in [TransportMode::Radiance, TransportMode::Importance] {
                    assert_eq!(surf.f_cos(bad, wi, mode), Spectrum::ZERO, "wo {bad} leaks");
                }
                assert_eq!(surf.pdf(bad, wi), 0.0, "wo {bad} leaks");
            }
        }
        for bad in leaks {
            for mode in [TransportMode::Radiance, TransportMode::Importance] {
                assert_eq!(surf.f_cos(wo, bad, mode), Spectrum::ZERO, "wi {bad} leaks");
            }
            assert_eq!(surf.pdf(wo, bad), 0.0, "wi {bad} leaks");
        }
    }
}

/// `path_traced_rays` (the rays of the throughput benchmarks) follows eye subpaths pixel by
/// pixel: in the furnace each subpath's extension rays form a chain (each starts where the
/// previous one ends), the first one of subpath k starts at the camera ray's hit through pixel
/// k (inside a unit sphere around the pinhole, the hit is the direction itself), and there is
/// one shadow ray per surface vertex, so the number of subpaths walked is the number of shadow
/// rays less the number of extension rays; the walk stops with the subpath that reaches
/// `count`. Where the camera's rays never bounce twice it gives up after 2²⁰ camera rays,
/// with their 2²⁰ shadow rays.
#[test]
fn path_traced_rays_follow_eye_subpaths_pixel_by_pixel() {
    use transport::walk::path_traced_rays;
    let scene = load("furnace.json");
    let cam = &scene.camera;
    let count = 3000;
    let (ext, shadow) = path_traced_rays(&scene, count, 9);
    assert!(ext.len() >= count, "{} extension rays", ext.len());
    let continues = |a: &geometry::Ray, b: &geometry::Ray| {
        let v = b.o - a.o;
        v.dot(a.d) > 0.0 && v.cross(a.d).length() < 1e-3
    };
    let mut starts = vec![0];
    for i in 1..ext.len() {
        assert!(close(ext[i].d.length(), 1.0, 1e-5));
        if !continues(&ext[i - 1], &ext[i]) {
            starts.push(i);
        }
    }
    let walked = shadow.len() - ext.len();
    let mut last_pixel = None;
    for &i in &starts {
        // The raster position of z1, without the image test (the offset ray origin can put a
        // hit on the image's edge a hair outside it).
        let d = (ext[i].o - cam.position).normalize();
        let c = d.dot(cam.forward);
        let rx = (d.dot(cam.right) / c / cam.tan_half_x + 1.0) * 0.5 * cam.width as f32;
        let ry = (1.0 - d.dot(cam.up) / c / cam.tan_half_y) * 0.5 * cam.height as f32;
        let r = glam::Vec2::new(rx, ry).clamp(
            glam::Vec2::ZERO,
            glam::Vec2::new(cam.width as f32 - 1e-3, cam.height as f32 - 1e-3),
        );
        assert!(
            (rx - r.x).abs() < 1e-2 && (ry - r.y).abs() < 1e-2,
            "ray {i}: z1 at raster ({rx}, {ry}), outside the image"
        );
        let (px, py) = (r.x.floor() as u32, r.y.floor() as u32);
        let pixel = py * cam.width + px;
        if let Some(p) = last_pixel {
            assert!(pixel > p, "subpaths out of pixel order: {p} then {pixel}");
        }
        last_pixel = Some(pixel);
    }
    assert_eq!(
        last_pixel,
        Some(walked as u32 - 1),
        "the last subpath walked reached the count"
    );
    assert!(
        starts.len() > 100 && walked > starts.len(),
        "{} subpaths",
        starts.len()
    );
    let mut counts = RayCounts::default();
    assert!(
        shadow
            .iter()
            .all(|r| scene.accel.unoccluded(r, &mut counts))
    );
    // Asked for exactly as many rays as it gave, it walks the same subpaths.
    let (again, _) = path_traced_rays(&scene, ext.len(), 9);
    assert_eq!(again.len(), ext.len());
    assert!(
        again
            .iter()
            .zip(&ext)
            .all(|(a, b)| a.o == b.o && a.d == b.d)
    );
    let (other, _) = path_traced_rays(&scene, count, 10);
    assert!(other[0].o != ext[0].o, "the seed matters");

    let open = from_json(
        r#"{
      "camera": { "position": [0, 1, 0], "look_at": [0, 0, 0], "up": [0, 0, -1],
                  "fov_deg": 60, "fov_axis": "vertical", "width": 4, "height": 4 },
      "materials": { "white": { "type": "lambert", "albedo": [0.5, 0.5, 0.5] } },
      "shapes": [
        { "type": "quad", "material": "white", "origin": [-50, 0, -50], "edge_u": [0, 0, 100],
          "edge_v": [100, 0, 0], "emission": [1, 1, 1] }
      ]
    }"#,
    );
    let (ext, shadow) = path_traced_rays(&open, 10, 1);
    assert!(ext.is_empty());
    assert_eq!(
        shadow.len(),
        1 << 20,
        "one shadow ray per camera ray until it gives up"
    );
}

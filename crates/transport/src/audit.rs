//! The weight audit, as a library so that a researcher's own scheme can be audited
//! from a test (see `tests/scheme_template.rs`): random full paths of a scene, their densities
//! recomputed from the vertices by code independent of `weights.rs`, and the check that a
//! scheme's weights over every split (s,t) of each path sum to one and vanish on strategies
//! that cannot sample it.

use crate::connect::{join, visible};
use crate::learn::Learned;
use crate::sampler::{SampleStream, SamplerKind, Stream};
use crate::vertex::{Vertex, VertexKind};
use crate::walk::{SurfaceBsdf, WalkLimits, eye_subpath, light_subpath};
use crate::weights::{WeightScheme, WeightScratch, analyse_path, weight_in};
use geometry::{RayCounts, Vec3};
use radiometry::warp;
use scene::Scene;

fn to_area(pdf_dir: f32, from: Vec3, to: &Vertex) -> f32 {
    let d = to.p - from;
    let d2 = d.length_squared();
    // The pinhole has no surface (its normal is zero); a sensor has.
    let cos = if to.ng == Vec3::ZERO {
        1.0
    } else {
        (to.ng.dot(d) / d2.sqrt()).abs()
    };
    pdf_dir * cos / d2
}

/// Light-side and eye-side area densities of every vertex of a full path, from scratch.
pub fn densities(scene: &Scene, x: &[Vertex]) -> (Vec<f32>, Vec<f32>) {
    let n = x.len();
    let delta = |j: usize| x[j].kind == VertexKind::Surface && scene.bsdf(x[j].prim).is_delta();
    let bsdf_pdf = |at: usize, from: usize, to: usize| -> f32 {
        if delta(at) {
            return 0.0;
        }
        let wo = (x[from].p - x[at].p).normalize();
        let wi = (x[to].p - x[at].p).normalize();
        to_area(SurfaceBsdf::at(scene, &x[at]).pdf(wo, wi), x[at].p, &x[to])
    };
    let mut pl = vec![0.0; n];
    let mut pe = vec![0.0; n];
    pl[0] = scene.lights.pdf_area(scene.emitter(x[0].prim).unwrap());
    let w = (x[1].p - x[0].p).normalize();
    pl[1] = to_area(warp::cosine_hemisphere_pdf(x[0].ng.dot(w)), x[0].p, &x[1]);
    for (j, p) in pl.iter_mut().enumerate().skip(2) {
        *p = bsdf_pdf(j - 1, j - 2, j);
    }
    // z0: the pinhole (position a delta, density 1 by convention) or uniform on a sensor.
    pe[n - 1] = match scene.eye {
        scene::Eye::Camera => 1.0,
        scene::Eye::Sensor(k) => 1.0 / scene.sensors[k as usize].area,
    };
    let w = (x[n - 2].p - x[n - 1].p).normalize();
    let pdf_dir = crate::eye::pdf_direction(scene, &x[n - 1], w);
    pe[n - 2] = to_area(pdf_dir, x[n - 1].p, &x[n - 2]);
    for j in (0..n.saturating_sub(2)).rev() {
        pe[j] = bsdf_pdf(j + 1, j + 2, j);
    }
    (pl, pe)
}

/// The subpaths of split i of the full path, with densities from `densities`.
pub fn split(x: &[Vertex], pl: &[f32], pe: &[f32], i: usize) -> (Vec<Vertex>, Vec<Vertex>) {
    let n = x.len();
    let light = (0..i)
        .map(|j| {
            let mut v = x[j];
            if j == 0 {
                v.kind = VertexKind::Light;
                v.ns = v.ng;
            }
            v.pdf_fwd = pl[j];
            v.pdf_rev = pe[j];
            v
        })
        .collect();
    let eye = (i..n)
        .rev()
        .map(|j| {
            let mut v = x[j];
            v.pdf_fwd = pe[j];
            v.pdf_rev = pl[j];
            v
        })
        .collect();
    (light, eye)
}

/// Random full paths: the eye subpath prefixes that end on an emitter, and joinings of light
/// and eye subpath prefixes whose ends see each other.
pub fn random_paths(scene: &Scene, count: usize, seed: u64) -> Vec<(Vec<Vertex>, usize)> {
    let mut out = Vec::new();
    let mut eye = Vec::new();
    let mut light = Vec::new();
    let mut counts = RayCounts::default();
    let (w, h) = crate::eye::film_size(scene);
    let mut k = 0u32;
    while out.len() < count {
        let pixel = k % (w * h);
        let mut es = SampleStream::new(SamplerKind::Independent, seed, pixel, k, Stream::Eye);
        let mut ls = SampleStream::new(SamplerKind::Independent, seed, pixel, k, Stream::Light);
        k += 1;
        let raster = glam::Vec2::new((pixel % w) as f32, (pixel / w) as f32) + es.next_2d();
        let limits = WalkLimits {
            max_vertices: 12,
            roulette: true,
            roulette_after: 0,
            densities: true,
        };
        // Whole subpaths (no scheme cuts them short): every strategy of every scheme is audited.
        eye_subpath(
            scene,
            raster,
            &mut es,
            limits,
            None,
            &mut eye,
            &mut counts,
            None,
        );
        light_subpath(scene, &mut ls, limits, None, &mut light, &mut counts);
        for t in 2..=eye.len() {
            if scene.emitter(eye[t - 1].prim).is_some() {
                let mut x: Vec<Vertex> = eye[..t].iter().rev().copied().collect();
                x[0].kind = VertexKind::Light;
                out.push((x, 0));
            }
        }
        for s in 1..=light.len() {
            for t in 1..=eye.len() {
                if s + t > 12 {
                    continue;
                }
                if join(scene, &light[..s], &eye[..t], None).is_none()
                    || !visible(scene, &light[s - 1], &eye[t - 1], &mut counts)
                {
                    continue;
                }
                let mut x: Vec<Vertex> = light[..s].to_vec();
                x.extend(eye[..t].iter().rev());
                out.push((x, s));
            }
        }
    }
    out.truncate(count);
    out
}

/// A full path, the strategy s that joined it, and the light-side and eye-side densities of
/// its vertices.
pub type RecordedPath = (Vec<Vertex>, usize, Vec<f32>, Vec<f32>);

/// The renderer's own subpaths: for `count` joinings (s,t) of random light and eye subpaths
/// of `scene` (emitter hits and visible connections, as the estimator makes them), the path
/// with its densities as the weight code uses them: recorded by the walks, with its own
/// updates at the joining. Unlike [`random_paths`] + [`densities`], nothing is recomputed by
/// independent code: this is what the renderer weights.
pub fn recorded_paths(scene: &Scene, count: usize, seed: u64) -> Vec<RecordedPath> {
    let mut sc = WeightScratch::default();
    random_paths(scene, count, seed)
        .into_iter()
        .map(|(x, s)| {
            let eye: Vec<Vertex> = x[s..].iter().rev().copied().collect();
            analyse_path(scene, crate::StrategySet::ALL, &x[..s], &eye, true, &mut sc);
            (x, s, sc.pl.clone(), sc.pe.clone())
        })
        .collect()
}

/// Audits `scheme` on the renderer's own densities ([`recorded_paths`]): for each path, every
/// split (i, n−i) is weighted from the recorded light-side and eye-side densities, and the
/// weights must sum to one (within 1e-5) and vanish on strategies that cannot sample the path.
pub fn audit_recorded(
    scene: &Scene,
    scheme: &dyn WeightScheme,
    count: usize,
    seed: u64,
) -> Result<AuditReport, String> {
    let paths = recorded_paths(scene, count, seed)
        .into_iter()
        .map(|(x, _, pl, pe)| (x, pl, pe));
    audit_paths(scene, scheme, paths, "recorded path", None)
}

/// Audits a learning `scheme` with the factors `learned` (e.g. random ones): every split of a
/// path is weighted with the factors of the path's pixel (where it meets the film) and
/// length, as the renderer weights it, on [`random_paths`] with recomputed densities.
pub fn audit_learned(
    scene: &Scene,
    scheme: &dyn WeightScheme,
    learned: &Learned,
    count: usize,
    seed: u64,
) -> Result<AuditReport, String> {
    audit_recomputed(scene, scheme, Some(learned), count, seed)
}

/// [`random_paths`] with independently recomputed densities, audited.
fn audit_recomputed(
    scene: &Scene,
    scheme: &dyn WeightScheme,
    learned: Option<&Learned>,
    count: usize,
    seed: u64,
) -> Result<AuditReport, String> {
    let paths = random_paths(scene, count, seed).into_iter().map(|(x, _)| {
        let (pl, pe) = densities(scene, &x);
        (x, pl, pe)
    });
    audit_paths(scene, scheme, paths, "path", learned)
}

/// The pixel a full path (x(n−1) the eye end) meets the film in.
fn path_pixel(scene: &Scene, x: &[Vertex], learned: &Learned) -> usize {
    let n = x.len();
    let w = (x[n - 2].p - x[n - 1].p).normalize();
    match crate::eye::landing(scene, w) {
        crate::eye::Landing::At(r) => learned.pixel_of(r),
        _ => 0,
    }
}

/// The audit of paths with their light-side and eye-side densities.
fn audit_paths(
    scene: &Scene,
    scheme: &dyn WeightScheme,
    paths: impl Iterator<Item = (Vec<Vertex>, Vec<f32>, Vec<f32>)>,
    what: &str,
    learned: Option<&Learned>,
) -> Result<AuditReport, String> {
    let mut sc = WeightScratch::default();
    let name = scheme.name();
    let (mut worst, mut count) = (0.0f64, 0);
    for (k, (x, pl, pe)) in paths.enumerate() {
        count += 1;
        let n = x.len();
        let mut sum = 0.0;
        let mut any_valid = false;
        let factors = learned.and_then(|l| l.factors(path_pixel(scene, &x, l), n - 1));
        for i in 0..n {
            let (light, eye) = split(&x, &pl, &pe, i);
            // `weight_in` fills `sc.valid` for this split.
            let w = weight_in(scene, scheme, &light, &eye, factors, &mut sc);
            let valid = sc.valid[i];
            any_valid |= valid;
            if !(w.is_finite() && w >= 0.0) {
                return Err(format!(
                    "{name}: {what} {k}: weight {w} of strategy ({i},{})",
                    n - i
                ));
            }
            if !valid && w != 0.0 {
                return Err(format!(
                    "{name}: {what} {k}: strategy ({i},{}) cannot sample the path but has weight {w}",
                    n - i
                ));
            }
            sum += w;
        }
        if any_valid {
            worst = worst.max((sum - 1.0).abs());
            if (sum - 1.0).abs() >= 1e-5 {
                return Err(format!(
                    "{name}: {what} {k} ({n} vertices): weights sum to {sum}"
                ));
            }
        }
    }
    Ok(AuditReport {
        paths: count,
        worst,
    })
}

/// What an audit found.
#[derive(Clone, Debug)]
pub struct AuditReport {
    pub paths: usize,
    /// Largest |Σ_s w − 1| over the paths.
    pub worst: f64,
}

/// Audits `scheme` on `count` random paths of `scene`: Err names the first path whose weights
/// do not sum to one (within 1e-5), or a strategy that cannot sample a path but has weight.
pub fn audit(
    scene: &Scene,
    scheme: &dyn WeightScheme,
    count: usize,
    seed: u64,
) -> Result<AuditReport, String> {
    audit_recomputed(scene, scheme, None, count, seed)
}

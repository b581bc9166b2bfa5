//! Flux measurement: the flux Φ(S) onto every sensor of a scene (Lafortune &
//! Willems §4) with any weight scheme, each sensor as the eye end of the estimator
//! (`transport::eye`), with a 95 % confidence interval from its independent batches.
//!
//! A sensor's film holds [`transport::eye::SENSOR_BATCHES`] pixels, each an independent
//! estimate of Φ (its own scrambles); the flux is their mean and the interval the Student-t
//! interval of that mean over the batches. The budget applies to each sensor in turn.

use crate::provenance::Rays;
use crate::render::{Budget, no_hook, pilot_budget, pool, run_passes};
use crate::stats::ConfidenceInterval;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use transport::{Render, RenderSettings, WeightScheme};

/// The measured flux onto one sensor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorFlux {
    pub name: String,
    /// Φ per colour channel (watts in the scene's units: radiance × area × solid angle).
    pub flux: [f64; 3],
    pub ci95_low: [f64; 3],
    pub ci95_high: [f64; 3],
    /// Standard error of `flux` (from the batches).
    #[serde(default)]
    pub std_error: [f64; 3],
    /// Eye subpaths started on the sensor.
    pub samples: u64,
    /// Rays traced for this sensor (camera = first rays from the sensor, extension, shadow).
    pub rays: u64,
    #[serde(default)]
    pub cpu_seconds: f64,
}

/// The measurement of every sensor of a scene.
pub struct Measured {
    pub sensors: Vec<SensorFlux>,
    pub counts: geometry::RayCounts,
    pub lost: transport::Lost,
    pub wall_seconds: f64,
    pub cpu_seconds: f64,
    pub interrupted: bool,
}

/// Why a flux measurement refuses the `zsobol` sampler.
pub const ZSOBOL_REFUSED: &str = "zsobol correlates the samples of neighbouring batches (that is \
     how it spreads error as blue noise), and a flux's confidence interval needs independent \
     batches: use `sobol` or `independent`";

/// Measures every sensor of `scene` with `budget` each (passes of
/// [`SENSOR_BATCHES`](transport::eye::SENSOR_BATCHES) samples: `Budget::Spp(n)` is
/// `n · SENSOR_BATCHES` samples). The scene's eye is the camera again afterwards.
pub fn measure(
    scene: &mut scene::Scene,
    scheme: &dyn WeightScheme,
    settings: &RenderSettings,
    budget: Budget,
    threads: usize,
    show: bool,
) -> Result<Measured, String> {
    budget.validate()?;
    if settings.sampler == transport::SamplerKind::ZSobol {
        return Err(ZSOBOL_REFUSED.into());
    }
    if scene.sensors.is_empty() {
        // The error names the scene file and says that it has no sensor.
        return Err(scene
            .set_eye(scene::Eye::Sensor(0))
            .err()
            .map_or_else(String::new, |e| e.to_string()));
    }
    let pool = pool(threads)?;
    let mut out = Measured {
        sensors: Vec::new(),
        counts: geometry::RayCounts::default(),
        lost: transport::Lost::default(),
        wall_seconds: 0.0,
        cpu_seconds: 0.0,
        interrupted: false,
    };
    for k in 0..scene.sensors.len() {
        scene
            .set_eye(scene::Eye::Sensor(k as u32))
            .map_err(|e| e.to_string())?;
        let name = scene.sensors[k].name.clone();
        let label = format!("flux {name}");
        let mut render = Render::new(scene, scheme, settings.clone());
        let share = crate::render::pilot_share(&render, None)?;
        let ran = run_passes(
            &mut render,
            &[budget],
            Some(pilot_budget(budget, share)),
            &pool,
            show.then_some(label.as_str()),
            &mut no_hook,
        )?;
        let (cpu, interrupted) = (ran.spent.cpu_seconds, ran.interrupted);
        out.wall_seconds += ran.spent.wall_seconds;
        out.cpu_seconds += cpu;
        out.counts += render.counts;
        out.lost += render.lost;
        if interrupted {
            out.interrupted = true;
            break;
        }
        out.sensors.push(sensor_flux(
            name,
            &render.image(),
            render.passes,
            render.counts,
            cpu,
        )?);
    }
    scene
        .set_eye(scene::Eye::Camera)
        .map_err(|e| e.to_string())?;
    Ok(out)
}

/// The flux and its interval from a sensor film's batches.
pub fn sensor_flux(
    name: String,
    batches: &[glam::Vec3],
    passes: u32,
    counts: geometry::RayCounts,
    cpu_seconds: f64,
) -> Result<SensorFlux, String> {
    let mut f = SensorFlux {
        name,
        flux: [0.0; 3],
        ci95_low: [0.0; 3],
        ci95_high: [0.0; 3],
        std_error: [0.0; 3],
        samples: passes as u64 * batches.len() as u64,
        rays: counts.total(),
        cpu_seconds,
    };
    for c in 0..3 {
        let xs: Vec<f64> = batches.iter().map(|b| b[c] as f64).collect();
        let ci = ConfidenceInterval::from_samples(&xs, 0.95)
            .map_err(|e| format!("sensor `{}`: {e}", f.name))?;
        f.flux[c] = ci.mean;
        f.ci95_low[c] = ci.lo;
        f.ci95_high[c] = ci.hi;
        f.std_error[c] = crate::stats::standard_error(&xs);
    }
    Ok(f)
}

/// The JSON written by `grdf flux --json`.
#[derive(Serialize, Deserialize)]
pub struct FluxRecord {
    pub grdf_version: String,
    pub command: String,
    pub scene: String,
    pub scene_hash: String,
    pub scheme: String,
    pub seed: u64,
    pub sampler: String,
    pub max_depth: i32,
    pub russian_roulette: bool,
    pub threads: usize,
    /// Independent batches per sensor (the interval's degrees of freedom + 1).
    pub batches: u32,
    pub samples_requested: u64,
    pub wall_seconds: f64,
    pub cpu_seconds: f64,
    pub rays: Rays,
    pub lost: crate::results::LostRecord,
    pub sensors: Vec<SensorFlux>,
}

/// Writes a flux record atomically.
pub fn write_record(path: &Path, rec: &FluxRecord) -> Result<(), String> {
    let json = serde_json::to_string_pretty(rec).map_err(|e| e.to_string())?;
    crate::atomic::write_atomic_bytes(path, json.as_bytes())
}

/// The reference flux of a scene for flux experiments: `DIR/NAME.flux.json`, either the JSON of
/// a long `grdf flux --json` measurement or a file written by hand with exact values,
/// `{"sensors": [{"name": "detector", "flux": [r, g, b]}, …]}` (`scene_hash`, `scheme` and a
/// sensor's `samples` and `std_error` are optional; a `scene_hash` that is not the scene's is
/// refused as stale).
#[derive(Clone, Debug)]
pub struct FluxReference {
    pub path: PathBuf,
    /// Per sensor of the scene, in the scene's order.
    pub flux: Vec<[f64; 3]>,
    /// The scheme that measured it, or `analytic` for a file without one.
    pub estimator: String,
    /// Samples per sensor (0 for an analytic reference).
    pub samples: u64,
}

#[derive(Deserialize)]
struct ReferenceFile {
    #[serde(default)]
    scene_hash: Option<String>,
    #[serde(default)]
    scheme: Option<String>,
    sensors: Vec<ReferenceSensor>,
}

#[derive(Deserialize)]
struct ReferenceSensor {
    name: String,
    flux: [f64; 3],
    #[serde(default)]
    samples: Option<u64>,
}

/// Where the flux reference of the scene named `name` lives.
pub fn reference_path(dir: &Path, name: &str) -> PathBuf {
    dir.join(format!("{name}.flux.json"))
}

/// Loads and checks the flux reference of `scene` (named `name`, the file stem) from `dir`.
pub fn load_reference(
    dir: &Path,
    scene: &scene::Scene,
    name: &str,
) -> Result<FluxReference, String> {
    let path = reference_path(dir, name);
    let text = match scene::read_bounded(&path, 16 << 20, "flux reference") {
        Ok(t) => t,
        Err(e) => {
            return Err(format!(
                "no flux reference for {}: {e}; measure one with `grdf flux {} --samples N --json {}` or write the exact values there",
                scene.path.display(),
                scene.path.display(),
                path.display()
            ));
        }
    };
    let de = &mut serde_json::Deserializer::from_str(&text);
    let file: ReferenceFile = serde_path_to_error::deserialize(&mut *de)
        .map_err(|e| format!("{}: field `{}`: {}", path.display(), e.path(), e.inner()))?;
    if let Some(h) = &file.scene_hash
        && *h != scene.hash
    {
        return Err(format!(
            "{} was measured on another version of {} (scene hash {}…, now {}…): measure it again",
            path.display(),
            scene.path.display(),
            &h[..12.min(h.len())],
            &scene.hash[..12]
        ));
    }
    let mut flux = Vec::new();
    let mut samples = u64::MAX;
    for s in &scene.sensors {
        let Some((i, r)) = file
            .sensors
            .iter()
            .enumerate()
            .find(|(_, r)| r.name == s.name)
        else {
            return Err(format!(
                "{}: field `sensors`: no entry named `{}` (a sensor of {})",
                path.display(),
                s.name,
                scene.path.display()
            ));
        };
        if !r.flux.iter().all(|x| x.is_finite() && *x >= 0.0) || r.flux.iter().all(|x| *x == 0.0) {
            return Err(format!(
                "{}: field `sensors[{i}].flux`: {:?} is not a non-negative, finite and non-zero flux",
                path.display(),
                r.flux
            ));
        }
        flux.push(r.flux);
        samples = samples.min(r.samples.unwrap_or(0));
    }
    Ok(FluxReference {
        path,
        flux,
        estimator: file.scheme.unwrap_or_else(|| "analytic".into()),
        samples: if samples == u64::MAX { 0 } else { samples },
    })
}

/// Errors of measured fluxes against a reference: the means over sensors and channels of
/// `(Φ−Φref)²` and of `((Φ−Φref)/Φref)²` (channels whose reference is zero left out of the
/// latter), and per channel the mean of `Φ−Φref`.
pub fn errors(measured: &[[f64; 3]], reference: &[[f64; 3]]) -> (f64, f64, [f64; 3]) {
    let (mut se, mut rel, mut n_rel) = (0.0, 0.0, 0usize);
    let mut bias = [0.0; 3];
    for (m, r) in measured.iter().zip(reference) {
        for c in 0..3 {
            let d = m[c] - r[c];
            se += d * d;
            bias[c] += d;
            if r[c] > 0.0 {
                rel += (d / r[c]).powi(2);
                n_rel += 1;
            }
        }
    }
    let n = measured.len().max(1) as f64;
    (
        se / (3.0 * n),
        rel / n_rel.max(1) as f64,
        bias.map(|b| b / n),
    )
}

//! `grdf flux SCENE`: the flux onto every sensor of a scene with one weight scheme, as a table
//! and optionally JSON (see [`crate::flux`]).

use crate::commands::Sampling;
use crate::flux::{FluxRecord, SensorFlux, measure, write_record};
use crate::provenance::VERSION;
use crate::render::{Budget, RenderOptions};
use std::path::PathBuf;
use transport::eye::SENSOR_BATCHES;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The scene needs at least one sensor.
    #[command(flatten)]
    pub sampling: Sampling,
    /// Samples (eye subpaths) per sensor, rounded up to a multiple of 256 (the batches).
    #[arg(long, default_value_t = 65536)]
    pub samples: u64,
    /// Weight scheme, `name[:key=value,...]` (see `grdf schemes`).
    #[arg(long, default_value = "balance")]
    pub scheme: String,
    /// Write the measurement as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// Passes of [`SENSOR_BATCHES`] samples that give at least `samples` samples.
fn passes_for(samples: u64) -> Result<u32, String> {
    if samples == 0 {
        return Err("--samples 0: at least one sample per sensor is needed".into());
    }
    let passes = samples.div_ceil(SENSOR_BATCHES as u64);
    u32::try_from(passes).map_err(|_| {
        format!(
            "--samples {samples}: more than {} samples per sensor",
            u32::MAX as u64 * SENSOR_BATCHES as u64
        )
    })
}

pub fn run(a: Args) -> Result<(), String> {
    let s = &a.sampling;
    let mut scene = scene::load(&s.scene).map_err(|e| e.to_string())?;
    let outputs: Vec<PathBuf> = a.json.iter().cloned().collect();
    let _inputs = crate::inputs::guard(&scene.files, &outputs)?;
    let scheme = transport::parse_scheme(&a.scheme)?;
    let settings = RenderOptions {
        seed: s.seed,
        max_depth: s.max_depth,
        sampler: s.sampler,
        ..RenderOptions::default()
    }
    .settings(&|o| format!("--{o}"))?;
    let passes = passes_for(a.samples)?;
    crate::progress::install_interrupt_handler();
    let m = measure(
        &mut scene,
        scheme.as_ref(),
        &settings,
        Budget::Spp(passes),
        s.threads,
        true,
    )?;
    if m.interrupted {
        return Err(format!(
            "interrupted after {} of {} sensors; nothing written",
            m.sensors.len(),
            scene.sensors.len()
        ));
    }
    print!("{}", table(&m.sensors));
    eprintln!(
        "{}: {} sensor(s), scheme {}, {:.2} s, {:.3e} rays{}",
        s.scene.display(),
        m.sensors.len(),
        scheme.name(),
        m.wall_seconds,
        m.counts.total() as f64,
        crate::results::describe_lost(&m.lost)
    );
    if let Some(path) = &a.json {
        let rec = FluxRecord {
            grdf_version: VERSION.to_string(),
            command: "flux".into(),
            scene: s.scene.display().to_string(),
            scene_hash: scene.hash.clone(),
            scheme: scheme.name(),
            seed: s.seed,
            sampler: s.sampler.to_string(),
            max_depth: s.max_depth,
            russian_roulette: true,
            threads: s.threads,
            batches: SENSOR_BATCHES,
            samples_requested: a.samples,
            wall_seconds: m.wall_seconds,
            cpu_seconds: m.cpu_seconds,
            rays: m.counts.into(),
            lost: m.lost.into(),
            sensors: m.sensors,
        };
        write_record(path, &rec)?;
    }
    Ok(())
}

/// The measurements as a plain-text table (one line a sensor, the channels' flux with ±
/// the 95 % half width).
fn table(sensors: &[SensorFlux]) -> String {
    let mut s = format!(
        "{:<20} {:>28} {:>28} {:>28} {:>12}\n",
        "sensor", "flux R (± 95 %)", "flux G (± 95 %)", "flux B (± 95 %)", "samples"
    );
    for f in sensors {
        let cell = |c: usize| {
            format!(
                "{:.6e} ± {:.2e}",
                f.flux[c],
                0.5 * (f.ci95_high[c] - f.ci95_low[c])
            )
        };
        s += &format!(
            "{:<20} {:>28} {:>28} {:>28} {:>12}\n",
            f.name,
            cell(0),
            cell(1),
            cell(2),
            f.samples
        );
    }
    s
}

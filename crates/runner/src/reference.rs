//! Reference images: a high-sample render per scene, stored as
//! `DIR/NAME.exr` with provenance in `DIR/NAME.json`, accumulated with checkpoints in
//! `DIR/NAME.checkpoint` so that an interrupted run continues where it stopped and a finished
//! reference can be given more samples: the result is bit-identical to one uninterrupted run
//! with the same total, because sample indices continue from the passes done.
//!
//! A reference or checkpoint whose scene hash differs from the scene's current content hash is
//! *stale* and refused.
//!
//! Checkpoint format (little endian): the magic `GRDFCKP1`, a u64 header length, the header as
//! JSON ([`CheckpointHeader`]), then three arrays of `width·height·3` f64: the film's pixel
//! sums, its splat sums and the per-pixel sums of squared per-pass values (for the reference's
//! own error estimate), then a u64 FNV-1a hash of everything before it.
//!
//! The reference's own error: every pass is one independent estimate of each pixel (its
//! camera sample plus the splats that landed in it), so the per-pixel variance over passes
//! gives the expected relative MSE of the mean, `mean over pixels and channels of
//! s²/(N·(r²+ε))`, recorded as `estimated_rel_mse`. With the stratified `sobol` sampler the
//! passes are not independent and the estimate is conservative (too large).

use crate::image::Image;
use crate::provenance::{Rays, VERSION};
use crate::render::{Budget, Spent, run_passes};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use transport::{Render, RenderSettings, SamplerKind};

/// The default directory of references.
pub const DEFAULT_DIR: &str = "reference";

const MAGIC: &[u8; 8] = b"GRDFCKP1";

/// What a checkpoint must agree with to be continued.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CheckpointHeader {
    pub grdf_version: String,
    pub scene: String,
    pub scene_hash: String,
    pub estimator: String,
    pub seed: u64,
    pub max_depth: i32,
    pub sampler: String,
    pub width: u32,
    pub height: u32,
    pub passes: u32,
    pub rays: Rays,
    pub nonfinite_samples: u64,
    /// Accumulated over every run that contributed.
    pub wall_seconds: f64,
    pub cpu_seconds: f64,
    /// Number of runs (sessions) that contributed passes.
    pub runs: u32,
}

/// A checkpoint: header and film sums.
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    pub header: CheckpointHeader,
    pub pixels: Vec<[f64; 3]>,
    pub splats: Vec<[f64; 3]>,
    pub sumsq: Vec<[f64; 3]>,
}

fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

impl Checkpoint {
    pub fn to_bytes(&self) -> Vec<u8> {
        let header = serde_json::to_vec(&self.header).expect("header serialises");
        let n = self.pixels.len();
        let mut out = Vec::with_capacity(8 + 8 + header.len() + 3 * n * 24 + 8);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&(header.len() as u64).to_le_bytes());
        out.extend_from_slice(&header);
        for arr in [&self.pixels, &self.splats, &self.sumsq] {
            for p in arr.iter() {
                for c in p {
                    out.extend_from_slice(&c.to_le_bytes());
                }
            }
        }
        let h = fnv1a(&out);
        out.extend_from_slice(&h.to_le_bytes());
        out
    }

    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Checkpoint, String> {
        let bad = |why: &str| {
            format!(
                "{}: not a valid grdf checkpoint ({why}); delete it or run with --restart",
                path.display()
            )
        };
        if bytes.len() < 24 || &bytes[..8] != MAGIC {
            return Err(bad("wrong magic number"));
        }
        let (body, tail) = bytes.split_at(bytes.len() - 8);
        if fnv1a(body) != u64::from_le_bytes(tail.try_into().expect("8 bytes")) {
            return Err(bad("checksum mismatch"));
        }
        // Every length read from the file is checked against the file's size before use.
        let hlen = u64::from_le_bytes(body[8..16].try_into().expect("8 bytes"));
        if hlen > (body.len() - 16) as u64 {
            return Err(bad("header runs past the end"));
        }
        let hlen = hlen as usize;
        let header: CheckpointHeader = serde_json::from_slice(&body[16..16 + hlen])
            .map_err(|e| bad(&format!("header: {e}")))?;
        let n = header.width as usize * header.height as usize;
        let data = &body[16 + hlen..];
        if Some(data.len()) != n.checked_mul(3 * 24) {
            return Err(bad("data size does not match the image size"));
        }
        let read = |k: usize| -> Vec<[f64; 3]> {
            let a = &data[k * n * 24..(k + 1) * n * 24];
            a.chunks_exact(24)
                .map(|p| {
                    let f = |i: usize| {
                        f64::from_le_bytes(p[i * 8..i * 8 + 8].try_into().expect("8 bytes"))
                    };
                    [f(0), f(1), f(2)]
                })
                .collect()
        };
        Ok(Checkpoint {
            header,
            pixels: read(0),
            splats: read(1),
            sumsq: read(2),
        })
    }

    pub fn read(path: &Path) -> Result<Option<Checkpoint>, String> {
        match std::fs::read(path) {
            Ok(b) => Checkpoint::from_bytes(&b, path).map(Some),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(format!("cannot read {}: {e}", path.display())),
        }
    }

    pub fn write(&self, path: &Path) -> Result<(), String> {
        crate::atomic::write_atomic_bytes(path, &self.to_bytes())
    }

    /// The image: `(pixel sum + splat sum) / passes`, as `Film::image` computes it.
    pub fn image(&self) -> Image {
        let film = transport::film::Film {
            width: self.header.width,
            height: self.header.height,
            pixels: self.pixels.clone(),
            splats: self.splats.clone(),
        };
        Image {
            width: self.header.width,
            height: self.header.height,
            pixels: film.image(self.header.passes),
        }
    }

    /// Expected MSE and relative MSE of the image against the truth, from the per-pass
    /// variance (NaN with fewer than two passes).
    pub fn estimated_error(&self) -> (f64, f64) {
        let n = self.header.passes as f64;
        if n < 2.0 {
            return (f64::NAN, f64::NAN);
        }
        let (mut mse, mut rel) = (0.0, 0.0);
        for ((p, s), q) in self.pixels.iter().zip(&self.splats).zip(&self.sumsq) {
            for c in 0..3 {
                let mean = (p[c] + s[c]) / n;
                let var = ((q[c] - n * mean * mean) / (n - 1.0)).max(0.0);
                let v = var / n;
                mse += v;
                rel += v / (mean * mean + crate::metrics::REL_MSE_EPSILON);
            }
        }
        let k = 3.0 * self.pixels.len() as f64;
        (mse / k, rel / k)
    }
}

/// The provenance of a reference (`DIR/NAME.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReferenceInfo {
    pub grdf_version: String,
    pub command: String,
    pub scene: String,
    pub scene_name: String,
    pub scene_hash: String,
    /// The weight scheme that rendered it (canonical name).
    pub estimator: String,
    pub spp: u32,
    pub seed: u64,
    pub max_depth: i32,
    pub sampler: String,
    pub width: u32,
    pub height: u32,
    pub rays: Rays,
    /// Accumulated over all runs.
    pub wall_seconds: f64,
    pub cpu_seconds: f64,
    pub runs: u32,
    pub nonfinite_samples: u64,
    /// Expected MSE / relative MSE of the reference itself (per-pass variance / spp).
    pub estimated_mse: Option<f64>,
    pub estimated_rel_mse: Option<f64>,
    pub half_float: bool,
    pub mean_rgb: [f32; 3],
    pub image: String,
    pub checkpoint: String,
}

/// Where a scene's reference files are.
#[derive(Clone, Debug)]
pub struct ReferencePaths {
    pub image: PathBuf,
    pub info: PathBuf,
    pub checkpoint: PathBuf,
}

impl ReferencePaths {
    pub fn new(dir: &Path, name: &str) -> ReferencePaths {
        ReferencePaths {
            image: dir.join(format!("{name}.exr")),
            info: dir.join(format!("{name}.json")),
            checkpoint: dir.join(format!("{name}.checkpoint")),
        }
    }
}

/// The reference name of a scene: its file stem.
pub fn scene_name(scene: &scene::Scene) -> String {
    scene
        .path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "scene".into())
}

fn stale_message(what: &Path, made: &str, scene: &scene::Scene) -> String {
    format!(
        "{} is stale: it was made from a scene with hash {}…, but {} now hashes to {}… (the scene file or its OBJ/MTL files changed); \
         regenerate it with `grdf reference {} --restart`",
        what.display(),
        &made[..made.len().min(12)],
        scene.path.display(),
        &scene.hash[..scene.hash.len().min(12)],
        scene.path.display()
    )
}

/// Reads a reference's provenance, refusing a stale one.
pub fn load_reference_info_in(dir: &Path, scene: &scene::Scene) -> Result<ReferenceInfo, String> {
    let paths = ReferencePaths::new(dir, &scene_name(scene));
    let text = match std::fs::read_to_string(&paths.info) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(format!(
                "no reference for {}: {} not found; make one with `grdf reference {}`",
                scene.path.display(),
                paths.info.display(),
                scene.path.display()
            ));
        }
        Err(e) => return Err(format!("cannot read {}: {e}", paths.info.display())),
    };
    let info: ReferenceInfo = serde_json::from_str(&text)
        .map_err(|e| format!("{}: not a grdf reference record: {e}", paths.info.display()))?;
    if info.scene_hash != scene.hash {
        return Err(stale_message(&paths.image, &info.scene_hash, scene));
    }
    if (info.width, info.height) != (scene.camera.width, scene.camera.height) {
        return Err(format!(
            "{} is {}x{} but {} renders {}x{}",
            paths.image.display(),
            info.width,
            info.height,
            scene.path.display(),
            scene.camera.width,
            scene.camera.height
        ));
    }
    Ok(info)
}

/// Loads the reference image of `scene` from `dir`, refusing a stale or missing one.
pub fn load_reference_in(
    dir: &Path,
    scene: &scene::Scene,
) -> Result<(Image, ReferenceInfo), String> {
    let info = load_reference_info_in(dir, scene)?;
    let paths = ReferencePaths::new(dir, &scene_name(scene));
    let img = Image::read_exr(&paths.image)?;
    if (img.width, img.height) != (info.width, info.height) {
        return Err(format!(
            "{}: image size does not match {}",
            paths.image.display(),
            paths.info.display()
        ));
    }
    let bad = img.count_nonfinite();
    if bad > 0 {
        return Err(format!(
            "{}: {bad} non-finite pixel(s); regenerate it",
            paths.image.display()
        ));
    }
    Ok((img, info))
}

/// Loads the committed reference of `scene` (from `reference/`), refusing a stale one.
pub fn load_reference(scene: &scene::Scene) -> Result<Image, String> {
    load_reference_in(Path::new(DEFAULT_DIR), scene).map(|(i, _)| i)
}

/// Options of `grdf reference`.
#[derive(Clone, Debug)]
pub struct ReferenceJob {
    pub scene: PathBuf,
    /// Total samples per pixel wanted.
    pub spp: u32,
    pub scheme: String,
    pub seed: u64,
    pub threads: usize,
    pub max_depth: i32,
    pub sampler: SamplerKind,
    /// Write a checkpoint every this many passes.
    pub checkpoint_every: u32,
    pub dir: PathBuf,
    /// Reference name (default: the scene file's stem).
    pub name: Option<String>,
    /// Ignore (and replace) an existing reference and checkpoint.
    pub restart: bool,
    /// Store the EXR as 32-bit floats instead of half floats.
    pub float32: bool,
    /// Draw a progress bar.
    pub show: bool,
    /// Stop (as if interrupted) after this many passes in this run: for tests.
    pub stop_after: Option<u32>,
}

impl ReferenceJob {
    pub fn new(scene: impl Into<PathBuf>, spp: u32) -> ReferenceJob {
        ReferenceJob {
            scene: scene.into(),
            spp,
            scheme: "balance".into(),
            seed: 0,
            threads: 0,
            max_depth: -1,
            sampler: SamplerKind::Sobol,
            checkpoint_every: 16,
            dir: PathBuf::from(DEFAULT_DIR),
            name: None,
            restart: false,
            float32: false,
            show: false,
            stop_after: None,
        }
    }
}

/// What a `grdf reference` run did.
#[derive(Clone, Debug, PartialEq)]
pub enum ReferenceOutcome {
    /// The reference now has `spp` samples per pixel (`added` of them in this run).
    Done {
        info: Box<ReferenceInfo>,
        added: u32,
    },
    /// Stopped early (Ctrl-C or `stop_after`); the checkpoint holds `passes` passes.
    Interrupted { passes: u32, target: u32 },
}

/// Runs `grdf reference`.
pub fn run(job: &ReferenceJob) -> Result<ReferenceOutcome, String> {
    if job.spp == 0 {
        return Err("--spp 0: a reference needs at least one sample per pixel".into());
    }
    if job.sampler == SamplerKind::ZSobol {
        // Its sequence is laid out for a fixed count, and a reference grows by passes added.
        return Err(
            "--sampler zsobol: a reference takes `sobol` or `independent` samples (zsobol lays out \
             each pixel's samples for a fixed count, and a reference can be given more)"
                .into(),
        );
    }
    if job.checkpoint_every == 0 {
        return Err("--checkpoint-every 0: must be at least 1 pass".into());
    }
    crate::render::check_max_depth(job.max_depth).map_err(|e| format!("--max-depth {e}"))?;
    let scene = scene::load(&job.scene).map_err(|e| e.to_string())?;
    let scheme = transport::parse_scheme(&job.scheme)?;
    if scheme.learning().is_some() {
        return Err(format!(
            "--scheme {}: a reference needs a static (unbiased, non-learning) scheme, e.g. balance",
            job.scheme
        ));
    }
    let estimator = scheme.name();
    let name = job.name.clone().unwrap_or_else(|| scene_name(&scene));
    crate::experiment::check_safe_name(&name).map_err(|e| format!("reference name: {e}"))?;
    let paths = ReferencePaths::new(&job.dir, &name);
    let _inputs =
        crate::inputs::guard(&scene.files, [&paths.image, &paths.info, &paths.checkpoint])?;
    crate::limits::check_render(&scene, &transport::RenderSettings::default())?;
    let (w, h) = (scene.camera.width, scene.camera.height);
    let n = (w * h) as usize;
    let want = CheckpointHeader {
        grdf_version: VERSION.into(),
        scene: job.scene.display().to_string(),
        scene_hash: scene.hash.clone(),
        estimator: estimator.clone(),
        seed: job.seed,
        max_depth: job.max_depth,
        sampler: job.sampler.to_string(),
        width: w,
        height: h,
        passes: 0,
        rays: Rays::default(),
        nonfinite_samples: 0,
        wall_seconds: 0.0,
        cpu_seconds: 0.0,
        runs: 0,
    };

    // What exists already.
    let existing_info: Option<ReferenceInfo> = if job.restart {
        None
    } else {
        match std::fs::read_to_string(&paths.info) {
            Ok(t) => Some(serde_json::from_str(&t).map_err(|e| {
                format!(
                    "{}: not a grdf reference record: {e}; delete it or run with --restart",
                    paths.info.display()
                )
            })?),
            Err(_) => None,
        }
    };
    let checkpoint = if job.restart {
        None
    } else {
        Checkpoint::read(&paths.checkpoint)?
    };
    if let Some(info) = &existing_info
        && info.scene_hash != scene.hash
    {
        return Err(stale_message(&paths.image, &info.scene_hash, &scene));
    }
    let mut ck = match checkpoint {
        Some(c) => {
            let hd = &c.header;
            if hd.scene_hash != scene.hash {
                return Err(stale_message(&paths.checkpoint, &hd.scene_hash, &scene));
            }
            let mismatch = [
                (
                    "estimator (--scheme)",
                    hd.estimator.clone(),
                    estimator.clone(),
                ),
                ("seed", hd.seed.to_string(), job.seed.to_string()),
                (
                    "max depth",
                    hd.max_depth.to_string(),
                    job.max_depth.to_string(),
                ),
                ("sampler", hd.sampler.clone(), job.sampler.to_string()),
                (
                    "image size",
                    format!("{}x{}", hd.width, hd.height),
                    format!("{w}x{h}"),
                ),
            ]
            .into_iter()
            .find(|(_, a, b)| a != b);
            if let Some((what, have, asked)) = mismatch {
                return Err(format!(
                    "{} was accumulated with {what} {have}, but this run asks for {asked}; \
                     run with the same settings to continue it, or with --restart to start over",
                    paths.checkpoint.display()
                ));
            }
            c
        }
        None => {
            if let Some(info) = existing_info.clone()
                && info.spp >= job.spp
                && (
                    info.estimator.as_str(),
                    info.seed,
                    info.max_depth,
                    info.sampler.as_str(),
                ) == (
                    estimator.as_str(),
                    job.seed,
                    job.max_depth,
                    job.sampler.to_string().as_str(),
                )
            {
                eprintln!(
                    "{}: up to date ({} spp; no checkpoint kept)",
                    paths.image.display(),
                    info.spp
                );
                return Ok(ReferenceOutcome::Done {
                    info: Box::new(info),
                    added: 0,
                });
            }
            if let Some(info) = &existing_info {
                return Err(format!(
                    "{} exists ({} spp) but its checkpoint {} is missing, so samples cannot be added exactly; \
                     run with --restart to render it from scratch",
                    paths.image.display(),
                    info.spp,
                    paths.checkpoint.display()
                ));
            }
            Checkpoint {
                header: want.clone(),
                pixels: vec![[0.0; 3]; n],
                splats: vec![[0.0; 3]; n],
                sumsq: vec![[0.0; 3]; n],
            }
        }
    };

    let start = ck.header.passes;
    let up_to_date = existing_info
        .as_ref()
        .is_some_and(|i| i.spp == ck.header.passes);
    if start >= job.spp {
        if start > job.spp {
            eprintln!(
                "{}: already has {} spp, more than the {} asked for; samples cannot be removed (use --restart for a smaller reference)",
                paths.checkpoint.display(),
                start,
                job.spp
            );
        }
        if up_to_date && let Some(info) = existing_info {
            eprintln!("{}: up to date ({} spp)", paths.image.display(), info.spp);
            return Ok(ReferenceOutcome::Done {
                info: Box::new(info),
                added: 0,
            });
        }
        // A checkpoint ahead of the image (killed between writing the two): finish from it.
        let info = write_outputs(&ck, &paths, &name, job.float32)?;
        return Ok(ReferenceOutcome::Done {
            info: Box::new(info),
            added: 0,
        });
    }

    let pool = crate::render::pool(job.threads)?;
    let settings = RenderSettings {
        seed: job.seed,
        max_depth: job.max_depth,
        sampler: job.sampler,
        russian_roulette: true,
        roulette_depth: 1,
        strategy_images: None,
        planned_spp: None,
    };
    let mut render = Render::new(&scene, scheme.as_ref(), settings);
    render.film.pixels = std::mem::take(&mut ck.pixels);
    render.film.splats = std::mem::take(&mut ck.splats);
    render.passes = ck.header.passes;
    render.counts = ck.header.rays.counts();
    render.lost.nonfinite = ck.header.nonfinite_samples;
    let mut sumsq = std::mem::take(&mut ck.sumsq);
    let base_wall = ck.header.wall_seconds;
    let base_cpu = ck.header.cpu_seconds;
    let runs = ck.header.runs + 1;
    let snapshot = |render: &Render<'_>, sumsq: &Vec<[f64; 3]>, spent: &Spent| Checkpoint {
        header: CheckpointHeader {
            passes: render.passes,
            rays: render.counts.into(),
            nonfinite_samples: render.lost.nonfinite,
            wall_seconds: base_wall + spent.wall_seconds,
            cpu_seconds: base_cpu + spent.cpu_seconds,
            runs,
            ..want.clone()
        },
        pixels: render.film.pixels.clone(),
        splats: render.film.splats.clone(),
        sumsq: sumsq.clone(),
    };
    // The variance sums: each pass's own estimate is the change of the film's sums.
    let sum = |p: &[f64; 3], s: &[f64; 3]| [p[0] + s[0], p[1] + s[1], p[2] + s[2]];
    let mut prev: Vec<[f64; 3]> = (render.film.pixels.iter().zip(&render.film.splats))
        .map(|(p, s)| sum(p, s))
        .collect();
    let mut hook = |render: &Render<'_>, spent: &Spent| -> Result<ControlFlow<()>, String> {
        for ((acc, q), (p, s)) in sumsq
            .iter_mut()
            .zip(prev.iter_mut())
            .zip(render.film.pixels.iter().zip(&render.film.splats))
        {
            let now = sum(p, s);
            for c in 0..3 {
                let d = now[c] - q[c];
                acc[c] += d * d;
            }
            *q = now;
        }
        if spent.passes.is_multiple_of(job.checkpoint_every) && render.passes < job.spp {
            snapshot(render, &sumsq, spent).write(&paths.checkpoint)?;
        }
        Ok(if job.stop_after.is_some_and(|k| spent.passes >= k) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        })
    };
    let ran = run_passes(
        &mut render,
        &[Budget::Spp(job.spp - start)],
        None,
        &pool,
        job.show.then(|| format!("reference {name}")).as_deref(),
        &mut hook,
    )?;
    let interrupted = ran.interrupted;
    let ck = snapshot(&render, &sumsq, &ran.spent);
    if render.lost.weightless + render.lost.overflow > 0 {
        eprintln!(
            "warning: {}: {} estimates of weightless paths and {} of overflowing weights were lost in this run (estimator {})",
            paths.image.display(),
            render.lost.weightless,
            render.lost.overflow,
            job.scheme
        );
    }
    ck.write(&paths.checkpoint)?;
    if interrupted {
        eprintln!(
            "{}: stopped at {} of {} spp; checkpoint written, run the same command again to continue",
            paths.checkpoint.display(),
            ck.header.passes,
            job.spp
        );
        return Ok(ReferenceOutcome::Interrupted {
            passes: ck.header.passes,
            target: job.spp,
        });
    }
    let info = write_outputs(&ck, &paths, &name, job.float32)?;
    Ok(ReferenceOutcome::Done {
        added: info.spp - start,
        info: Box::new(info),
    })
}

fn write_outputs(
    ck: &Checkpoint,
    paths: &ReferencePaths,
    name: &str,
    float32: bool,
) -> Result<ReferenceInfo, String> {
    let img = ck.image();
    img.write_exr(&paths.image, !float32)?;
    let (mse, rel) = ck.estimated_error();
    let hd = &ck.header;
    let info = ReferenceInfo {
        grdf_version: VERSION.into(),
        command: "reference".into(),
        scene: hd.scene.clone(),
        scene_name: name.to_string(),
        scene_hash: hd.scene_hash.clone(),
        estimator: hd.estimator.clone(),
        spp: hd.passes,
        seed: hd.seed,
        max_depth: hd.max_depth,
        sampler: hd.sampler.clone(),
        width: hd.width,
        height: hd.height,
        rays: hd.rays.clone(),
        wall_seconds: hd.wall_seconds,
        cpu_seconds: hd.cpu_seconds,
        runs: hd.runs,
        nonfinite_samples: hd.nonfinite_samples,
        estimated_mse: mse.is_finite().then_some(mse),
        estimated_rel_mse: rel.is_finite().then_some(rel),
        half_float: !float32,
        mean_rgb: img.mean().to_array(),
        image: paths
            .image
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        checkpoint: paths
            .checkpoint
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
    };
    let json = serde_json::to_string_pretty(&info).map_err(|e| e.to_string())?;
    crate::atomic::write_atomic(&paths.info, |w| {
        w.write_all(json.as_bytes())
            .and_then(|_| w.write_all(b"\n"))
    })?;
    eprintln!(
        "{}: {} spp, {:.3e} rays, {:.1} CPU s in {} run(s), estimated relMSE of the reference {}{}",
        paths.image.display(),
        info.spp,
        info.rays.total as f64,
        info.cpu_seconds,
        info.runs,
        info.estimated_rel_mse
            .map_or("n/a".into(), |r| format!("{r:.3e}")),
        if info.nonfinite_samples > 0 {
            format!(", {} non-finite samples left out", info.nonfinite_samples)
        } else {
            String::new()
        }
    );
    Ok(info)
}

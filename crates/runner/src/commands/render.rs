//! `grdf render SCENE`: one image with one weight scheme, written as OpenEXR with a PNG
//! preview, per-strategy images on request and a JSON sidecar (see [`crate::render`]).

use crate::commands::Sampling;
use crate::render::{Budget, RenderOptions, render, sidecar, write_strategy_images};
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub sampling: Sampling,
    /// Samples per pixel.
    #[arg(long, default_value_t = 16)]
    pub spp: u32,
    /// Switch off Russian roulette (needs --max-depth).
    #[arg(long)]
    pub no_roulette: bool,
    /// Path segments before Russian roulette applies (1: from the first bounce, the paper's;
    /// 5: Mitsuba's `rr_depth` default) [default: 1].
    #[arg(long)]
    pub roulette_depth: Option<u32>,
    /// Weight scheme, `name[:key=value,...]` (see `grdf schemes`).
    #[arg(long, default_value = "path-tracing")]
    pub scheme: String,
    /// Output image (OpenEXR, linear float RGB). The sidecar is the same path with `.json`.
    #[arg(long, default_value = "render.exr")]
    pub out: PathBuf,
    /// Also write an sRGB PNG preview here.
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Write the EXR as half floats.
    #[arg(long)]
    pub half: bool,
    /// Exposure of the PNG previews in stops.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub exposure: f32,
    /// Write every strategy's weighted and unweighted image (EXR) and PNG pyramids here.
    #[arg(long)]
    pub strategies: Option<PathBuf>,
    /// Longest path (segments) with per-strategy images.
    #[arg(long, default_value_t = 4)]
    pub strategy_depth: usize,
    /// A learning scheme's pilot: this share of the spp budget (default: the scheme's, e.g.
    /// 0.1 for variance-aware); ignored by static schemes.
    #[arg(long, allow_negative_numbers = true)]
    pub pilot: Option<f64>,
}

pub fn run(a: Args) -> Result<(), String> {
    if a.spp == 0 {
        return Err("--spp 0: at least one sample per pixel is needed".into());
    }
    let s = &a.sampling;
    let scene = scene::load(&s.scene).map_err(|e| e.to_string())?;
    let side = a.out.with_extension("json");
    let mut outputs = vec![
        ("--out image", a.out.as_path()),
        ("sidecar (--out as .json)", &side),
    ];
    outputs.extend(a.png.as_deref().map(|p| ("--png preview", p)));
    let _inputs = crate::inputs::guard_named(&scene.files, &outputs)?;
    check_extension(
        "--out",
        &a.out,
        "exr",
        "the image is OpenEXR; a PNG preview is --png",
    )?;
    if let Some(png) = &a.png {
        check_extension(
            "--png",
            png,
            "png",
            "the preview is PNG; the image is --out",
        )?;
    }
    let scheme = transport::parse_scheme(&a.scheme)?;
    let opts = RenderOptions {
        seed: s.seed,
        threads: s.threads,
        max_depth: s.max_depth,
        russian_roulette: !a.no_roulette,
        roulette_depth: a.roulette_depth,
        sampler: s.sampler,
        strategy_depth: a.strategies.as_ref().map(|_| a.strategy_depth),
        pilot: a.pilot,
    };
    let settings = opts.settings(&|o| format!("--{o}"))?;
    crate::progress::install_interrupt_handler();
    let r = render(
        &scene,
        scheme.as_ref(),
        settings,
        Budget::Spp(a.spp),
        a.pilot,
        s.threads,
        Some("render"),
    )?;
    if r.interrupted {
        return Err(format!(
            "interrupted after {} of {} passes; nothing written",
            r.passes, a.spp
        ));
    }
    let mut written = vec![a.out.display().to_string()];
    r.image.write_exr(&a.out, a.half)?;
    if let Some(png) = &a.png {
        r.image.write_png(png, a.exposure)?;
        written.push(png.display().to_string());
    }
    if let (Some(dir), Some(sf)) = (&a.strategies, &r.strategies) {
        written.extend(write_strategy_images(dir, sf, r.passes, a.exposure)?);
    }
    written.push(side.display().to_string());
    let rec = sidecar(
        "render",
        &s.scene,
        &scene,
        scheme.as_ref(),
        &opts,
        &r,
        written,
    );
    let json = serde_json::to_string_pretty(&rec).map_err(|e| e.to_string())?;
    crate::atomic::write_atomic_bytes(&side, json.as_bytes())?;
    let m = rec.mean_rgb;
    eprintln!(
        "{}: {} spp, {:.2} s, {:.3e} rays, mean {:.4} {:.4} {:.4}{}",
        a.out.display(),
        r.passes,
        r.wall_seconds,
        r.counts.total() as f64,
        m[0],
        m[1],
        m[2],
        crate::results::describe_lost(&r.lost)
    );
    Ok(())
}

/// An error unless `path` ends in `.ext` (any case): an image in a file named as another format
/// misleads whoever opens it.
fn check_extension(option: &str, path: &Path, ext: &str, why: &str) -> Result<(), String> {
    match path.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case(ext) => Ok(()),
        _ => Err(format!(
            "{option} {}: the file name must end in .{ext} ({why})",
            path.display()
        )),
    }
}

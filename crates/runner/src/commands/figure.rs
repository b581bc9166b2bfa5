//! `grdf figure`: labelled side-by-side figures from renders, for comparisons like the paper's
//! Figures A and B made from any `grdf render` outputs. Each panel is captioned with its label,
//! and, where the render's JSON sidecar is beside it, its scheme, spp and rays; with a
//! reference, also its errors against it ([`metric_caption`]: relMSE, trimmed relMSE,
//! HDR-ꟻLIP, SSIM) and, with `--error-maps`, its HDR-ꟻLIP error map under it.

use crate::figure::{FigureStyle, Panel, write_side_by_side};
use crate::image::Image;
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Images (OpenEXR), each `PATH` or `PATH=LABEL`, left to right.
    #[arg(required = true)]
    pub images: Vec<String>,
    /// Reference image: adds each panel's errors (relMSE, relMSE without the 0.1 % largest
    /// pixel errors, HDR-FLIP at 67 pixels per degree, SSIM of the tone-mapped images) and a
    /// reference panel.
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Draw each render's HDR-FLIP error map against the reference under it (magma: black is
    /// no error); needs --reference.
    #[arg(long)]
    pub error_maps: bool,
    /// Output PNG.
    #[arg(long, default_value = "figure.png")]
    pub out: PathBuf,
    /// Title line above the panels.
    #[arg(long)]
    pub title: Option<String>,
    /// Exposure in stops (default: the reference's, or the first image's, median luminance
    /// mapped to 0.18).
    #[arg(long, allow_negative_numbers = true)]
    pub exposure: Option<f32>,
}

/// The caption lines of a render's errors (see [`crate::figure::metric_caption_lines`]).
fn metric_caption(m: &crate::metrics::Metrics) -> Vec<String> {
    crate::figure::metric_caption_lines(m.rel_mse, m.rel_mse_trimmed, m.flip, m.ssim)
}

fn sidecar_lines(exr: &Path) -> Vec<String> {
    let Ok(text) = std::fs::read_to_string(exr.with_extension("json")) else {
        return Vec::new();
    };
    let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) else {
        return Vec::new();
    };
    let mut lines = Vec::new();
    if let Some(s) = v["scheme"].as_str() {
        lines.push(s.to_string());
    }
    if let (Some(spp), Some(rays)) = (v["spp"].as_u64(), v["rays"]["total"].as_u64()) {
        lines.push(format!("{spp} spp, {:.3e} rays", rays as f64));
    }
    lines
}

pub fn run(job: Args) -> Result<(), String> {
    if job.exposure.is_some_and(|e| !e.is_finite()) {
        return Err("--exposure must be a finite number of stops".into());
    }
    if job.images.is_empty() {
        return Err("give at least one image".into());
    }
    if job.error_maps && job.reference.is_none() {
        return Err("--error-maps needs --reference (the maps are HDR-ꟻLIP against it)".into());
    }
    // Each image is `PATH` or `PATH=LABEL`.
    let specs: Vec<(PathBuf, Option<String>)> = job
        .images
        .iter()
        .map(|spec| match spec.split_once('=') {
            Some((p, l)) => (PathBuf::from(p), Some(l.to_string())),
            None => (PathBuf::from(spec), None),
        })
        .collect();
    let inputs = specs.iter().map(|(p, _)| p.clone());
    let _inputs = crate::inputs::guard(inputs.chain(job.reference.clone()), [&job.out])?;
    let reference = match &job.reference {
        Some(p) => Some(Image::read_exr(p)?),
        None => None,
    };
    let prepared = match (&reference, &job.reference) {
        (Some(r), Some(p)) => {
            Some(crate::metrics::Reference::new(r).map_err(|e| format!("{}: {e}", p.display()))?)
        }
        _ => None,
    };
    let mut loaded = Vec::new();
    let mut maps = Vec::new();
    for (path, label) in specs {
        let img = Image::read_exr(&path)?;
        let mut caption = vec![label.unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default()
        })];
        caption.extend(sidecar_lines(&path));
        if let Some(r) = &prepared {
            let m = crate::metrics::compute_against(&img, r)
                .map_err(|e| format!("{}: {e}", path.display()))?;
            caption.extend(metric_caption(&m));
            if job.error_maps {
                let map = r
                    .flip
                    .as_ref()
                    .ok_or_else(|| {
                        format!(
                            "--error-maps: the reference {} is black, so HDR-ꟻLIP has no exposure range",
                            job.reference.as_ref().map(|p| p.display().to_string()).unwrap_or_default()
                        )
                    })?
                    .error_map(&img)
                    .map_err(|e| format!("{}: {e}", path.display()))?;
                maps.push(crate::figure::Rgb8Image {
                    width: map.width,
                    height: map.height,
                    data: map.to_magma_rgb8(),
                });
            }
        }
        loaded.push((img, caption));
    }
    let exposure = job
        .exposure
        .unwrap_or_else(|| crate::image::auto_exposure(reference.as_ref().unwrap_or(&loaded[0].0)));
    let mut panels: Vec<Panel<'_>> = loaded
        .iter()
        .enumerate()
        .map(|(i, (image, caption))| Panel {
            image,
            caption: caption.clone(),
            error_map: maps.get(i),
        })
        .collect();
    if let Some(r) = &reference {
        panels.push(Panel {
            image: r,
            caption: vec!["reference".into()],
            error_map: None,
        });
    }
    let style = FigureStyle {
        exposure,
        title: job.title.clone(),
        ..Default::default()
    };
    let (w, h) = write_side_by_side(&job.out, &panels, &style)?;
    eprintln!(
        "{}: {w}×{h}, exposure {exposure:+} stops",
        job.out.display()
    );
    Ok(())
}

//! `grdf figure`: labelled side-by-side figures from renders, for comparisons like the paper's
//! Figures A and B made from any `grdf render` outputs (see
//! [`crate::figure::figure_of_renders`]).

use std::path::PathBuf;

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
    let (w, h, exposure) = crate::figure::figure_of_renders(
        &specs,
        job.reference.as_deref(),
        job.error_maps,
        &job.out,
        job.title,
        job.exposure,
    )?;
    eprintln!(
        "{}: {w}×{h}, exposure {exposure:+} stops",
        job.out.display()
    );
    Ok(())
}

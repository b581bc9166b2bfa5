//! Error metrics of an image against a reference: MSE, relative MSE, relative MSE without the
//! 0.1 % of pixels of largest error, HDR-ꟻLIP ([`crate::flip`]), SSIM of the displayed images
//! ([`crate::ssim`]) and per-channel bias.
//!
//! Conventions: averages run over pixels *and* channels, in f64. A pixel of the image with any
//! NaN or infinite channel is counted in `nonfinite` and left out of every average (it is never
//! averaged in); ꟻLIP and SSIM, which look at neighbourhoods, see such a pixel as black. A
//! reference with non-finite pixels is refused.

use serde::{Deserialize, Serialize};

use crate::flip::{self, FlipReference};
use crate::image::Image;

/// ε in the relative MSE `(x−r)²/(r²+ε)`.
pub const REL_MSE_EPSILON: f64 = 0.01;

/// Pixels the trimmed relative MSE leaves out of `pixels` (those of largest relative squared
/// error): 0.1 %, rounded down, ⌊pixels/1000⌋.
pub fn trimmed_count(pixels: u64) -> u64 {
    pixels / 1000
}

/// A reference prepared for [`compute_against`]: checked, with its HDR-ꟻLIP side computed
/// once and the exposure at which SSIM looks at images.
pub struct Reference<'a> {
    pub image: &'a Image,
    /// None when the reference is black (HDR-ꟻLIP has no exposure range then; `flip` is NaN).
    pub flip: Option<FlipReference>,
    /// Exposure (stops) at which SSIM compares the tone-mapped images: the figures' automatic
    /// one, the reference's median luminance mapped to 0.18 ([`crate::image::auto_exposure`]).
    pub display_exposure: f32,
}

impl<'a> Reference<'a> {
    /// Checks `image` (finite pixels) and prepares it.
    pub fn new(image: &'a Image) -> Result<Reference<'a>, String> {
        check_reference(image)?;
        let flip = flip::FlipReference::new(image, flip::DEFAULT_PPD).ok();
        Ok(Reference {
            image,
            flip,
            display_exposure: crate::image::auto_exposure(image),
        })
    }
}

/// Error of one image against a reference.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Mean over finite pixels and channels of `(x−r)²`.
    pub mse: f64,
    /// Mean over finite pixels and channels of `(x−r)²/(r²+ε)`, ε = [`REL_MSE_EPSILON`].
    pub rel_mse: f64,
    /// `rel_mse` without the [`trimmed_count`] pixels (0.1 %) of largest per-pixel
    /// `Σ_c (x−r)²/(r²+ε)`: what is left when a few fireflies are taken out.
    pub rel_mse_trimmed: f64,
    /// Pixels left out of `rel_mse_trimmed`.
    pub trimmed_pixels: u64,
    /// Mean HDR-ꟻLIP error against the reference at [`flip::DEFAULT_PPD`] pixels per degree
    /// (0 = identical, 1 = the largest error); NaN for a black reference.
    pub flip: f64,
    /// SSIM of the two images tone mapped at `display_exposure` (1 = identical).
    pub ssim: f64,
    /// HDR-ꟻLIP's exposure range for the reference (stops) and its number of exposures.
    pub flip_start_exposure: f64,
    pub flip_stop_exposure: f64,
    pub flip_exposures: u32,
    /// The exposure (stops) at which SSIM compared the images.
    pub display_exposure: f64,
    /// Per channel (R, G, B), mean over finite pixels of `x−r`.
    pub bias: [f64; 3],
    /// Pixels of the image with a NaN or infinite channel (excluded from the averages).
    pub nonfinite: u64,
    /// Pixels that entered the averages.
    pub pixels: u64,
}

/// The metrics that compare pixel by pixel, for any ε of the relative MSE.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pointwise {
    pub mse: f64,
    /// Mean over finite pixels and channels of `(x−r)²/(r²+ε)`.
    pub rel_mse: f64,
    pub rel_mse_trimmed: f64,
    pub trimmed_pixels: u64,
    pub bias: [f64; 3],
    pub nonfinite: u64,
    pub pixels: u64,
}

/// [`Pointwise`] metrics of `image` against `reference` (same size, finite reference) with
/// `eps` in the relative MSE (ε > 0; [`Metrics`] uses [`REL_MSE_EPSILON`]).
pub fn pointwise(image: &Image, reference: &Image, eps: f64) -> Result<Pointwise, String> {
    if !(eps.is_finite() && eps > 0.0) {
        return Err(format!("eps {eps}: must be a positive number"));
    }
    check_reference(reference)?;
    pointwise_checked(image, reference, eps)
}

/// A reference must have finite pixels only.
fn check_reference(reference: &Image) -> Result<(), String> {
    let bad_ref = reference.count_nonfinite();
    if bad_ref > 0 {
        return Err(format!(
            "the reference has {bad_ref} non-finite pixel(s); regenerate it"
        ));
    }
    Ok(())
}

/// [`pointwise`] against a reference already checked (and a valid `eps`).
fn pointwise_checked(image: &Image, reference: &Image, eps: f64) -> Result<Pointwise, String> {
    if (image.width, image.height) != (reference.width, reference.height) {
        return Err(format!(
            "image is {}x{} but the reference is {}x{}",
            image.width, image.height, reference.width, reference.height
        ));
    }
    if image.pixels.len() != reference.pixels.len() {
        return Err("image and reference have different pixel counts".to_string());
    }
    let mut se = 0f64;
    let mut rel = 0f64;
    let mut diff = [0f64; 3];
    let mut n = 0u64;
    let mut nonfinite = 0u64;
    // Per finite pixel, Σ_c (x−r)²/(r²+ε), for the trimmed mean.
    let mut per_pixel: Vec<f64> = Vec::with_capacity(image.pixels.len());
    for (x, r) in image.pixels.iter().zip(&reference.pixels) {
        if !x.is_finite() {
            nonfinite += 1;
            continue;
        }
        n += 1;
        let mut pixel_rel = 0.0;
        for c in 0..3 {
            let (xv, rv) = (x[c] as f64, r[c] as f64);
            let d = xv - rv;
            se += d * d;
            let e = d * d / (rv * rv + eps);
            rel += e;
            pixel_rel += e;
            diff[c] += d;
        }
        per_pixel.push(pixel_rel);
    }
    let (nf, nc) = (n as f64, 3.0 * n as f64);
    let (rel_mse_trimmed, trimmed_pixels) = trimmed_mean(&mut per_pixel);
    Ok(Pointwise {
        mse: se / nc,
        rel_mse: rel / nc,
        rel_mse_trimmed,
        trimmed_pixels,
        bias: diff.map(|d| d / nf),
        nonfinite,
        pixels: n,
    })
}

/// Computes [`Metrics`] of `image` against `reference` (same size required). If every pixel is
/// non-finite the averages are NaN.
pub fn compute(image: &Image, reference: &Image) -> Result<Metrics, String> {
    compute_against(image, &Reference::new(reference)?)
}

/// [`compute`] against a prepared reference (which saves preparing it for every image).
pub fn compute_against(image: &Image, prepared: &Reference<'_>) -> Result<Metrics, String> {
    let reference = prepared.image;
    // `Reference::new` checked the reference.
    let p = pointwise_checked(image, reference, REL_MSE_EPSILON)?;
    let (flip, exposures) = match &prepared.flip {
        Some(f) => (f.error_map(image)?.mean(), Some(f.exposures)),
        None => (f64::NAN, None),
    };
    let ssim = crate::ssim::ssim(image, reference, prepared.display_exposure)?;
    Ok(Metrics {
        mse: p.mse,
        rel_mse: p.rel_mse,
        rel_mse_trimmed: p.rel_mse_trimmed,
        trimmed_pixels: p.trimmed_pixels,
        flip,
        ssim,
        flip_start_exposure: exposures.map_or(f64::NAN, |e| e.start as f64),
        flip_stop_exposure: exposures.map_or(f64::NAN, |e| e.stop as f64),
        flip_exposures: exposures.map_or(0, |e| e.count as u32),
        display_exposure: prepared.display_exposure as f64,
        bias: p.bias,
        nonfinite: p.nonfinite,
        pixels: p.pixels,
    })
}

/// The mean over pixels and channels of per-pixel sums over channels, without the
/// [`trimmed_count`] largest; returns it and how many were left out. (Reorders `per_pixel`.)
pub fn trimmed_mean(per_pixel: &mut [f64]) -> (f64, u64) {
    let n = per_pixel.len();
    let k = trimmed_count(n as u64) as usize;
    if k > 0 {
        // The k largest go to the end.
        per_pixel.select_nth_unstable_by(n - k, |a, b| a.total_cmp(b));
    }
    let kept = &per_pixel[..n - k];
    (
        kept.iter().sum::<f64>() / (3.0 * kept.len() as f64),
        k as u64,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn known_images() {
        let reference = Image::filled(2, 2, Vec3::new(1.0, 0.0, 2.0));
        let mut img = reference.clone();
        // One pixel off by (+1, +0.1, -2).
        img.set(1, 0, Vec3::new(2.0, 0.1, 0.0));
        let m = compute(&img, &reference).unwrap();
        let mse = (1.0 + 0.01 + 4.0) / 12.0;
        assert!((m.mse - mse).abs() < 1e-7, "{}", m.mse);
        let rel = (1.0 / 1.01 + 0.01 / 0.01 + 4.0 / 4.01) / 12.0;
        assert!((m.rel_mse - rel).abs() < 1e-7, "{}", m.rel_mse);
        assert!((m.bias[0] - 0.25).abs() < 1e-9);
        assert!((m.bias[1] - 0.025).abs() < 1e-8);
        assert!((m.bias[2] + 0.5).abs() < 1e-9);
        assert_eq!((m.nonfinite, m.pixels), (0, 4));

        let same = compute(&reference, &reference).unwrap();
        assert_eq!((same.mse, same.rel_mse, same.bias), (0.0, 0.0, [0.0; 3]));

        // Another ε: the pointwise metrics alone.
        let p = pointwise(&img, &reference, 0.1).unwrap();
        let rel = (1.0 / 1.1 + 0.01 / 0.1 + 4.0 / 4.1) / 12.0;
        assert!((p.rel_mse - rel).abs() < 1e-7, "{}", p.rel_mse);
        assert_eq!((p.mse, p.bias), (m.mse, m.bias));
        for eps in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = pointwise(&img, &reference, eps).unwrap_err();
            assert!(e.contains("must be a positive number"), "{e}");
        }
    }

    #[test]
    fn trimmed_rel_mse_by_hand() {
        // Fewer than 1000 pixels: nothing is left out, trimmed = relMSE.
        let reference = Image::filled(30, 30, Vec3::ONE);
        let img = Image::from_fn(30, 30, |x, _| Vec3::splat(1.0 + 0.01 * x as f32));
        let m = compute(&img, &reference).unwrap();
        assert_eq!(m.trimmed_pixels, 0);
        // (Summed per pixel first: equal to rounding.)
        assert!((m.rel_mse_trimmed - m.rel_mse).abs() <= 1e-12 * m.rel_mse);

        // 2000 pixels, every one off by the same amount (no outliers): 2 are left out, and the
        // trimmed mean is the same number.
        let reference = Image::filled(50, 40, Vec3::new(1.0, 0.5, 2.0));
        let img = Image::filled(50, 40, Vec3::new(1.5, 0.5, 2.0));
        let m = compute(&img, &reference).unwrap();
        assert_eq!(m.trimmed_pixels, 2);
        let e = 0.25 / (1.0 + REL_MSE_EPSILON) / 3.0;
        assert!((m.rel_mse - e).abs() < 1e-12 && (m.rel_mse_trimmed - e).abs() < 1e-12);

        // The same with two fireflies of 100: relMSE counts them, the trimmed mean drops them.
        let mut img = img;
        img.set(3, 4, Vec3::splat(100.0));
        img.set(40, 30, Vec3::splat(100.0));
        let m = compute(&img, &reference).unwrap();
        let fly: f64 = [(100.0f64, 1.0f64), (100.0, 0.5), (100.0, 2.0)]
            .iter()
            .map(|(x, r)| (x - r) * (x - r) / (r * r + REL_MSE_EPSILON))
            .sum();
        let want = (1998.0 * 3.0 * e + 2.0 * fly) / (3.0 * 2000.0);
        assert!(
            (m.rel_mse - want).abs() < 1e-9 * want,
            "{} vs {want}",
            m.rel_mse
        );
        assert!(
            (m.rel_mse_trimmed - e).abs() < 1e-12,
            "{}",
            m.rel_mse_trimmed
        );
        // A third firefly stays in (only 2 of 2000 go).
        img.set(0, 0, Vec3::splat(100.0));
        let m = compute(&img, &reference).unwrap();
        let want = (1997.0 * 3.0 * e + fly) / (3.0 * 1998.0);
        assert!((m.rel_mse_trimmed - want).abs() < 1e-9 * want);
    }

    #[test]
    fn flip_and_ssim_of_identical_and_flat_images() {
        let reference = Image::from_fn(24, 16, |x, y| {
            Vec3::new(0.1 * x as f32, 0.05 * y as f32, 0.3) + Vec3::splat(((x * y) % 3) as f32)
        });
        let m = compute(&reference, &reference).unwrap();
        assert_eq!((m.flip, m.ssim, m.rel_mse_trimmed), (0.0, 1.0, 0.0));
        assert!(m.flip_exposures >= 2 && m.flip_start_exposure < m.flip_stop_exposure);
        // A black reference has no HDR-FLIP exposure range: flip is NaN, the rest is measured.
        let m = compute(&reference, &Image::new(24, 16)).unwrap();
        assert!(m.flip.is_nan() && m.ssim.is_finite() && m.rel_mse > 0.0);

        // LDR-FLIP of flat black against flat white, by hand: both filters keep a flat image
        // and its edges and points are zero, so the error is the colour term alone. White is
        // L* = 100, black L* = 0 (a* = b* = 0), HyAB = 100; sRGB green and blue are
        // (87.735, −86.183, 83.179) and (32.301, 79.194, −107.864) in CIELab, Hunt-scaled by
        // L*/100.
        let hunt = |l: f64, a: f64, b: f64| (l, 0.01 * l * a, 0.01 * l * b);
        let (g, b) = (
            hunt(87.735, -86.183, 83.179),
            hunt(32.301, 79.194, -107.864),
        );
        let cmax =
            ((g.0 - b.0).abs() + ((g.1 - b.1).powi(2) + (g.2 - b.2).powi(2)).sqrt()).powf(0.7);
        let pccmax = 0.4 * cmax;
        let c = 100f64.powf(0.7);
        let want = 0.95 + (c - pccmax) / (cmax - pccmax) * 0.05;
        let map = crate::flip::ldr_flip(
            &vec![[0.0; 3]; 64],
            &vec![[1.0; 3]; 64],
            8,
            8,
            crate::flip::DEFAULT_PPD,
        )
        .unwrap();
        assert!(
            map.values.iter().all(|v| (*v as f64 - want).abs() < 2e-4),
            "{:?} vs {want}",
            &map.values[..3]
        );
    }

    #[test]
    fn nonfinite_pixels_are_counted_and_excluded() {
        let reference = Image::filled(3, 1, Vec3::ONE);
        let mut img = Image::filled(3, 1, Vec3::splat(2.0));
        img.set(0, 0, Vec3::new(f32::NAN, 1.0, 1.0));
        img.set(1, 0, Vec3::new(1.0, f32::INFINITY, 1.0));
        let m = compute(&img, &reference).unwrap();
        assert_eq!((m.nonfinite, m.pixels), (2, 1));
        assert!((m.mse - 1.0).abs() < 1e-12);
        assert!((m.rel_mse - 1.0 / 1.01).abs() < 1e-12);
        assert_eq!(m.bias, [1.0; 3]);

        let all_bad = Image::filled(3, 1, Vec3::splat(f32::NAN));
        let m = compute(&all_bad, &reference).unwrap();
        assert_eq!(m.nonfinite, 3);
        assert!(m.mse.is_nan());
    }

    #[test]
    fn size_mismatch_and_bad_reference_are_errors() {
        let e = compute(&Image::new(2, 3), &Image::new(3, 2)).unwrap_err();
        assert!(e.contains("2x3") && e.contains("3x2"), "{e}");
        let mut r = Image::new(2, 2);
        r.set(0, 0, Vec3::splat(f32::NAN));
        assert!(
            compute(&Image::new(2, 2), &r)
                .unwrap_err()
                .contains("reference")
        );
    }
}

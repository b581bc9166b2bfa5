//! SSIM, the structural similarity index (Wang, Bovik, Sheikh & Simoncelli, "Image Quality
//! Assessment: From Error Visibility to Structural Similarity", IEEE TIP 2004), of two images
//! as they are looked at: both tone mapped like grdf's PNGs and figures (multiplied by
//! `2^exposure`, clamped to [0, 1], sRGB-encoded, kept as floats, not rounded to 8 bits).
//!
//! Per channel, with Gaussian-weighted local statistics (σ = 1.5 pixels, an 11×11 window,
//! weights summing to 1; the paper's `C1 = (0.01 L)²`, `C2 = (0.03 L)²` with `L = 1`; variances
//! without a sample correction, as in the paper):
//! `SSIM = (2 μx μy + C1)(2 σxy + C2) / ((μx² + μy² + C1)(σx² + σy² + C2))`.
//! The score is the mean of the map over every pixel and the three channels. Windows that reach
//! over the image's edge repeat its border pixels (so images smaller than the window have a
//! score too); away from the borders the map equals scikit-image's
//! `structural_similarity(gaussian_weights=True, sigma=1.5, use_sample_covariance=False,
//! data_range=1)` (checked in `crates/runner/tests/flip_reference.rs`), which instead crops
//! 5 pixels at the borders before averaging. 1 means identical; it falls with noise.

use crate::image::{Image, srgb_encode};

/// σ of the Gaussian window, in pixels.
pub const SIGMA: f64 = 1.5;
/// The window's radius (an 11×11 window).
pub const RADIUS: usize = 5;
const C1: f64 = 0.01 * 0.01;
const C2: f64 = 0.03 * 0.03;

/// A displayed value: `v·2^exposure` clamped to [0, 1], sRGB-encoded; NaN as 0.
pub fn display_value(v: f32, scale: f32) -> f32 {
    let v = v * scale;
    if v.is_nan() {
        0.0
    } else {
        srgb_encode(v.clamp(0.0, 1.0))
    }
}

/// One channel of an image as displayed at `exposure` stops.
pub fn display_channel(img: &Image, channel: usize, exposure: f32) -> Vec<f64> {
    let scale = exposure.exp2();
    img.pixels
        .iter()
        .map(|p| display_value(p[channel], scale) as f64)
        .collect()
}

fn window() -> Vec<f64> {
    let g: Vec<f64> = (0..=2 * RADIUS)
        .map(|i| {
            let x = i as f64 - RADIUS as f64;
            (-x * x / (2.0 * SIGMA * SIGMA)).exp()
        })
        .collect();
    let sum: f64 = g.iter().sum();
    g.into_iter().map(|v| v / sum).collect()
}

/// Separable Gaussian filter with clamped (repeated) borders: along rows, then columns.
fn blur(v: &[f64], w: usize, h: usize, g: &[f64]) -> Vec<f64> {
    blur_pass(&blur_pass(v, w, h, g, true), w, h, g, false)
}

/// One pass of the filter `g` along rows (`along_x`) or columns, borders repeated.
fn blur_pass(v: &[f64], w: usize, h: usize, g: &[f64], along_x: bool) -> Vec<f64> {
    let r = RADIUS as isize;
    let (len, step) = if along_x { (w, 1) } else { (h, w) };
    let mut out = vec![0.0; w * h];
    for y in 0..h {
        for x in 0..w {
            let (pos, start) = if along_x { (x, y * w) } else { (y, x) };
            let mut s = 0.0;
            for (k, &gk) in g.iter().enumerate() {
                let j = (pos as isize + k as isize - r).clamp(0, len as isize - 1) as usize;
                s += gk * v[start + j * step];
            }
            out[y * w + x] = s;
        }
    }
    out
}

/// The SSIM map of one channel (`a` and `b` row-major, `w`×`h`, values in [0, 1]).
pub fn ssim_map(a: &[f64], b: &[f64], w: usize, h: usize) -> Vec<f64> {
    let g = window();
    let prod = |p: &[f64], q: &[f64]| -> Vec<f64> { p.iter().zip(q).map(|(x, y)| x * y).collect() };
    let (mu_a, mu_b) = (blur(a, w, h, &g), blur(b, w, h, &g));
    let aa = blur(&prod(a, a), w, h, &g);
    let bb = blur(&prod(b, b), w, h, &g);
    let ab = blur(&prod(a, b), w, h, &g);
    (0..w * h)
        .map(|i| {
            let (ma, mb) = (mu_a[i], mu_b[i]);
            let va = aa[i] - ma * ma;
            let vb = bb[i] - mb * mb;
            let cov = ab[i] - ma * mb;
            ((2.0 * ma * mb + C1) * (2.0 * cov + C2)) / ((ma * ma + mb * mb + C1) * (va + vb + C2))
        })
        .collect()
}

/// SSIM of `image` against `reference`, both displayed at `exposure` stops: the mean of the
/// three channels' maps. Errors if the sizes differ or the images are empty.
pub fn ssim(image: &Image, reference: &Image, exposure: f32) -> Result<f64, String> {
    if (image.width, image.height) != (reference.width, reference.height) {
        return Err(format!(
            "image is {}x{} but the reference is {}x{}",
            image.width, image.height, reference.width, reference.height
        ));
    }
    let (w, h) = (image.width as usize, image.height as usize);
    if w * h == 0 || image.pixels.len() != w * h || reference.pixels.len() != w * h {
        return Err(format!("SSIM of an empty or malformed {w}x{h} image"));
    }
    let mut total = 0.0;
    for c in 0..3 {
        let a = display_channel(image, c, exposure);
        let b = display_channel(reference, c, exposure);
        total += ssim_map(&a, &b, w, h).iter().sum::<f64>();
    }
    Ok(total / (3 * w * h) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn pattern(w: u32, h: u32, amp: f32) -> Image {
        Image::from_fn(w, h, |x, y| {
            let n = ((x * 7 + y * 13) % 5) as f32 / 5.0;
            Vec3::new(0.2 + amp * n, 0.1 + 0.02 * x as f32, 0.05 * (y % 3) as f32)
        })
    }

    #[test]
    fn an_image_with_itself_is_one_and_noise_lowers_it() {
        let a = pattern(20, 15, 0.3);
        assert_eq!(ssim(&a, &a, 0.0).unwrap(), 1.0);
        let b = pattern(20, 15, 0.6);
        let s = ssim(&b, &a, 0.0).unwrap();
        assert!(s < 0.99 && s > 0.0, "{s}");
        // Symmetric.
        assert!((ssim(&a, &b, 0.0).unwrap() - s).abs() < 1e-12);
        assert!(
            ssim(&a, &pattern(3, 3, 0.3), 0.0)
                .unwrap_err()
                .contains("20x15")
        );
    }

    #[test]
    fn constant_images_by_hand() {
        // Two flat images: μ = the displayed values, σ = 0, so SSIM = (2xy + C1)/(x² + y² + C1)
        // per channel (the contrast term is C2/C2 = 1).
        let x = Image::filled(6, 4, Vec3::splat(0.5));
        let y = Image::filled(6, 4, Vec3::splat(0.25));
        let (dx, dy) = (srgb_encode(0.5) as f64, srgb_encode(0.25) as f64);
        let want = (2.0 * dx * dy + C1) / (dx * dx + dy * dy + C1);
        let got = ssim(&x, &y, 0.0).unwrap();
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        // One stop of exposure doubles both before display: 1.0 and 0.5.
        let (ex, ey) = (srgb_encode(1.0) as f64, srgb_encode(0.5) as f64);
        let want = (2.0 * ex * ey + C1) / (ex * ex + ey * ey + C1);
        assert!((ssim(&x, &y, 1.0).unwrap() - want).abs() < 1e-12);
    }

    #[test]
    fn window_sums_to_one_and_matches_sigma() {
        let g = window();
        assert_eq!(g.len(), 11);
        assert!((g.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        // The ratio of neighbouring weights is exp(-(2i+1)/(2σ²)).
        assert!((g[6] / g[5] - (-1.0 / (2.0 * SIGMA * SIGMA)).exp()).abs() < 1e-15);
    }
}

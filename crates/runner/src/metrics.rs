//! Error metrics of an image against a reference: MSE, relative MSE, per-channel bias.
//!
//! Conventions: averages run over pixels *and* channels, in f64. A pixel of the image with any
//! NaN or infinite channel is counted in `nonfinite` and left out of every average (it is never
//! averaged in); a reference with non-finite pixels is refused.

use serde::{Deserialize, Serialize};

use crate::image::Image;

/// ε in the relative MSE `(x−r)²/(r²+ε)`.
pub const REL_MSE_EPSILON: f64 = 0.01;

/// Error of one image against a reference.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Mean over finite pixels and channels of `(x−r)²`.
    pub mse: f64,
    /// Mean over finite pixels and channels of `(x−r)²/(r²+ε)`, ε = [`REL_MSE_EPSILON`].
    pub rel_mse: f64,
    /// Per channel (R, G, B), mean over finite pixels of `x−r`.
    pub bias: [f64; 3],
    /// Pixels of the image with a NaN or infinite channel (excluded from the averages).
    pub nonfinite: u64,
    /// Pixels that entered the averages.
    pub pixels: u64,
}

/// Computes [`Metrics`] of `image` against `reference` (same size required). If every pixel is
/// non-finite the averages are NaN.
pub fn compute(image: &Image, reference: &Image) -> Result<Metrics, String> {
    if (image.width, image.height) != (reference.width, reference.height) {
        return Err(format!(
            "image is {}x{} but the reference is {}x{}",
            image.width, image.height, reference.width, reference.height
        ));
    }
    if image.pixels.len() != reference.pixels.len() {
        return Err("image and reference have different pixel counts".to_string());
    }
    let bad_ref = reference.count_nonfinite();
    if bad_ref > 0 {
        return Err(format!(
            "the reference has {bad_ref} non-finite pixel(s); regenerate it"
        ));
    }
    let mut se = 0f64;
    let mut rel = 0f64;
    let mut diff = [0f64; 3];
    let mut n = 0u64;
    let mut nonfinite = 0u64;
    for (x, r) in image.pixels.iter().zip(&reference.pixels) {
        if !x.is_finite() {
            nonfinite += 1;
            continue;
        }
        n += 1;
        for c in 0..3 {
            let (xv, rv) = (x[c] as f64, r[c] as f64);
            let d = xv - rv;
            se += d * d;
            rel += d * d / (rv * rv + REL_MSE_EPSILON);
            diff[c] += d;
        }
    }
    let (nf, nc) = (n as f64, 3.0 * n as f64);
    Ok(Metrics {
        mse: se / nc,
        rel_mse: rel / nc,
        bias: diff.map(|d| d / nf),
        nonfinite,
        pixels: n,
    })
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

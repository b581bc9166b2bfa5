//! ꟻLIP and HDR-ꟻLIP, perceptual error maps of a rendered image against a reference
//! (Andersson et al., "ꟻLIP: A Difference Evaluator for Alternating Images", HPG 2020;
//! Andersson et al., "Visualizing Errors in Rendered High Dynamic Range Images", Eurographics
//! 2021 short papers). Written after NVIDIA's reference implementation (`src/cpp/FLIP.h` of
//! NVlabs/flip, version 1.7, the code behind the `flip-evaluator` Python package), with its
//! constants, its separable filters, its clamped image borders and its f32 arithmetic in the same
//! order, so that the error maps agree with that package's to float rounding
//! (`crates/runner/tests/flip_reference.rs` compares them on shipped images).
//!
//! - **LDR-ꟻLIP** ([`ldr_flip`]): images in [0, 1] as displayed. The colour pipeline filters
//!   both images in the opponent space YCxCz with the contrast sensitivity functions of the
//!   achromatic, red–green and blue–yellow channels (scaled to the viewing distance, given as
//!   pixels per degree of visual angle), moves to CIELab with the Hunt adjustment and takes the
//!   HyAB distance, compressed to [0, 1]; the feature pipeline compares edges and points (first
//!   and second derivatives of a Gaussian of the lightness); the error is
//!   `colour^(1 − feature)`.
//! - **HDR-ꟻLIP** ([`FlipReference`], [`hdr_flip`]): linear renders. Both images are exposed
//!   by `2^c` and tone mapped (the ACES fit ꟻLIP uses) for exposures `c` evenly spaced from
//!   `c_start = log2(x_0.85 / Y_max)` to `c_stop = log2(x_0.85 / Y_median)` of the reference's
//!   luminance, `x_0.85` being where the tone curve reaches 0.85 (the HDR-ꟻLIP paper's choice:
//!   at the first exposure the reference's brightest pixel tone maps to 0.85, at the last its
//!   median pixel does; a median below f32's epsilon counts as epsilon, as in ꟻLIP 1.7),
//!   `max(2, ⌈c_stop − c_start⌉)` of them; a pixel's error is its largest LDR-ꟻLIP error over
//!   the exposures. Non-finite pixels are taken as black.
//!
//! The viewing condition is [`DEFAULT_PPD`] ≈ 67.02 pixels per degree (0.7 m from a 0.7 m wide
//! monitor of 3840 pixels, ꟻLIP's default). The mean of the error map is the scalar metric.

use crate::image::Image;
use rayon::prelude::*;

type Rgb = [f32; 3];

/// π in f32 (ꟻLIP's `3.14159265358979f` is the same number).
const PI: f32 = std::f32::consts::PI;
const PI_SQ: f32 = PI * PI;

/// Pixels per degree of visual angle for a viewer `distance_m` metres from a monitor
/// `width_m` metres and `width_px` pixels wide.
pub const fn pixels_per_degree(distance_m: f32, width_px: f32, width_m: f32) -> f32 {
    distance_m * (width_px / width_m) * (PI / 180.0)
}

/// ꟻLIP's default viewing condition: 0.7 m from a 0.7 m wide 4K monitor, ≈ 67.02 pixels per
/// degree.
pub const DEFAULT_PPD: f32 = pixels_per_degree(0.7, 3840.0, 0.7);

// ꟻLIP's constants (the paper's q_c, p_c, p_t, w, q_f).
const QC: f32 = 0.7;
const PC: f32 = 0.4;
const PT: f32 = 0.95;
const GW: f32 = 0.082;
const QF: f32 = 0.5;
// Contrast sensitivity functions as sums of Gaussians, per channel (Y, Cx, Cz).
const A1: Rgb = [1.0, 1.0, 34.1];
const B1: Rgb = [0.0047, 0.0053, 0.04];
const A2: Rgb = [0.0, 0.0, 13.5];
const B2: Rgb = [1.0e-5, 1.0e-5, 0.025];
/// The ACES fit's rational coefficients (0.6 is the pre-exposure cancellation), as in ꟻLIP.
const ACES: [f32; 6] = [
    0.6 * 0.6 * 2.51,
    0.6 * 0.03,
    0.0,
    0.6 * 0.6 * 2.43,
    0.6 * 0.59,
    0.14,
];
/// D65 white and its inverse.
const ILLUMINANT: Rgb = [0.950_428_55, 1.0, 1.088_900_3];
const INV_ILLUMINANT: Rgb = [1.052_156_9, 1.0, 0.918_357_7];

/// ꟻLIP's `Max` and `Min` macros (NaN goes to the second argument of `Max`).
#[inline]
fn fmax(x: f32, y: f32) -> f32 {
    if x > y { x } else { y }
}
#[inline]
fn fmin(x: f32, y: f32) -> f32 {
    if x > y { y } else { x }
}
#[inline]
fn clamp01(c: Rgb) -> Rgb {
    c.map(|v| fmin(fmax(v, 0.0), 1.0))
}

fn linear_rgb_to_xyz(c: Rgb) -> Rgb {
    // sRGB primaries, D65 (the fractions ꟻLIP uses).
    const A11: f32 = 10_135_552.0 / 24_577_794.0;
    const A12: f32 = 8_788_810.0 / 24_577_794.0;
    const A13: f32 = 4_435_075.0 / 24_577_794.0;
    const A21: f32 = 2_613_072.0 / 12_288_897.0;
    const A22: f32 = 8_788_810.0 / 12_288_897.0;
    const A23: f32 = 887_015.0 / 12_288_897.0;
    const A31: f32 = 1_425_312.0 / 73_733_382.0;
    const A32: f32 = 8_788_810.0 / 73_733_382.0;
    const A33: f32 = 70_074_185.0 / 73_733_382.0;
    [
        A11 * c[0] + A12 * c[1] + A13 * c[2],
        A21 * c[0] + A22 * c[1] + A23 * c[2],
        A31 * c[0] + A32 * c[1] + A33 * c[2],
    ]
}

fn xyz_to_linear_rgb(c: Rgb) -> Rgb {
    [
        3.241_003_3 * c[0] + -1.537_398_9 * c[1] + -0.498_615_86 * c[2],
        -0.969_224_33 * c[0] + 1.875_930_1 * c[1] + 0.041_554_224 * c[2],
        0.055_639_423 * c[0] + -0.204_011_2 * c[1] + 1.057_148_9 * c[2],
    ]
}

fn xyz_to_ycxcz(c: Rgb) -> Rgb {
    let (x, y, z) = (
        c[0] * INV_ILLUMINANT[0],
        c[1] * INV_ILLUMINANT[1],
        c[2] * INV_ILLUMINANT[2],
    );
    [116.0 * y - 16.0, 500.0 * (x - y), 200.0 * (y - z)]
}

fn ycxcz_to_xyz(c: Rgb) -> Rgb {
    let y = (c[0] + 16.0) / 116.0;
    let cx = c[1] / 500.0;
    let cz = c[2] / 200.0;
    [
        (y + cx) * ILLUMINANT[0],
        y * ILLUMINANT[1],
        (y - cz) * ILLUMINANT[2],
    ]
}

fn xyz_to_cielab(c: Rgb) -> Rgb {
    const DELTA: f32 = 6.0 / 29.0;
    const DELTA_SQ: f32 = DELTA * DELTA;
    const DELTA_CUBE: f32 = DELTA * DELTA_SQ;
    const FACTOR: f32 = 1.0 / (3.0 * DELTA_SQ);
    const TERM: f32 = 4.0 / 29.0;
    let f = |v: f32| {
        if v > DELTA_CUBE {
            v.powf(1.0 / 3.0)
        } else {
            FACTOR * v + TERM
        }
    };
    let (x, y, z) = (
        f(c[0] * INV_ILLUMINANT[0]),
        f(c[1] * INV_ILLUMINANT[1]),
        f(c[2] * INV_ILLUMINANT[2]),
    );
    [116.0 * y - 16.0, 500.0 * (x - y), 200.0 * (y - z)]
}

/// The Hunt adjustment of a CIELab colour: chroma scaled by 0.01·L.
fn hunt(lab: Rgb) -> Rgb {
    [lab[0], 0.01 * lab[0] * lab[1], 0.01 * lab[0] * lab[2]]
}

fn hyab(a: Rgb, b: Rgb) -> f32 {
    let l = (a[0] - b[0]).abs();
    let ab = ((a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2])).sqrt();
    l + ab
}

/// The largest colour distance, between pure green and pure blue, to the power q_c.
fn max_distance() -> f32 {
    let green = hunt(xyz_to_cielab(linear_rgb_to_xyz([0.0, 1.0, 0.0])));
    let blue = hunt(xyz_to_cielab(linear_rgb_to_xyz([0.0, 0.0, 1.0])));
    hyab(green, blue).powf(QC)
}

/// The sRGB decoding curve (encoded → linear), as ꟻLIP applies it to LDR inputs.
pub fn srgb_to_linear(v: f32) -> f32 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

fn gaussian_ab(x2: f32, a: f32, b: f32) -> f32 {
    a * (PI / b).sqrt() * (-PI_SQ * x2 / b).exp()
}

fn gaussian_ab_sqrt(x2: f32, a: f32, b: f32) -> f32 {
    (a * (PI / b).sqrt()).sqrt() * (-PI_SQ * x2 / b).exp()
}

/// The separable contrast sensitivity filters: per tap, the weights of Y and Cx, and the two
/// square-root Gaussians whose products sum to the Cz filter (ꟻLIP's `separatedConvolutions`).
#[derive(Clone, Debug)]
struct SpatialFilter {
    ycx: Vec<[f32; 2]>,
    cz: Vec<[f32; 2]>,
}

fn spatial_filter(ppd: f32) -> SpatialFilter {
    let max_b = [B1[0], B1[1], B1[2], B2[0], B2[1], B2[2]]
        .into_iter()
        .fold(f32::NEG_INFINITY, f32::max);
    let radius = (3.0 * (max_b / (2.0 * PI_SQ)).sqrt() * ppd).ceil() as i32;
    let dx = 1.0 / ppd;
    let mut ycx = Vec::new();
    let mut cz = Vec::new();
    let (mut sum_y, mut sum_cx, mut sum_cz1, mut sum_cz2) = (0f32, 0f32, 0f32, 0f32);
    for x in 0..2 * radius + 1 {
        let ix = (x - radius) as f32 * dx;
        let ix2 = ix * ix;
        let g = [
            gaussian_ab(ix2, A1[0], B1[0]),
            gaussian_ab(ix2, A1[1], B1[1]),
        ];
        let h = [
            gaussian_ab_sqrt(ix2, A1[2], B1[2]),
            gaussian_ab_sqrt(ix2, A2[2], B2[2]),
        ];
        sum_y += g[0];
        sum_cx += g[1];
        sum_cz1 += h[0];
        sum_cz2 += h[1];
        ycx.push(g);
        cz.push(h);
    }
    let (ny, ncx) = (1.0 / sum_y, 1.0 / sum_cx);
    let ncz = 1.0 / (sum_cz1 * sum_cz1 + sum_cz2 * sum_cz2).sqrt();
    for w in &mut ycx {
        *w = [w[0] * ny, w[1] * ncx];
    }
    for w in &mut cz {
        *w = [w[0] * ncz, w[1] * ncz];
    }
    SpatialFilter { ycx, cz }
}

/// The edge and point filters: per tap the Gaussian and its first and second derivatives,
/// normalised (the Gaussian to sum 1, the positive and negative parts of the derivatives to ±1).
fn feature_filter(ppd: f32) -> Vec<Rgb> {
    let sd = 0.5 * GW * ppd;
    let radius = (3.0 * sd).ceil() as i32;
    let mut taps = Vec::new();
    let (mut g_sum, mut dg_neg, mut dg_pos, mut ddg_neg, mut ddg_pos) =
        (0f32, 0f32, 0f32, 0f32, 0f32);
    for x in 0..2 * radius + 1 {
        let xx = (x - radius) as f32;
        let g = (-(xx * xx) / (2.0 * sd * sd)).exp();
        g_sum += g;
        let dg = -xx * g;
        if dg > 0.0 {
            dg_pos += dg;
        } else {
            dg_neg -= dg;
        }
        let ddg = (xx * xx / (sd * sd) - 1.0) * g;
        if ddg > 0.0 {
            ddg_pos += ddg;
        } else {
            ddg_neg -= ddg;
        }
        taps.push([g, dg, ddg]);
    }
    for t in &mut taps {
        *t = [
            t[0] / g_sum,
            t[1] / if t[1] > 0.0 { dg_pos } else { dg_neg },
            t[2] / if t[2] > 0.0 { ddg_pos } else { ddg_neg },
        ];
    }
    taps
}

/// What LDR-ꟻLIP needs of one image: per pixel, the filtered colour in Hunt-adjusted CIELab
/// and the edge and point strengths of its lightness. The reference's is computed once and
/// compared with any number of test images.
#[derive(Clone, Debug)]
struct Side {
    lab: Vec<Rgb>,
    edge: Vec<f32>,
    point: Vec<f32>,
}

/// Row-parallel pass: `out[y*w + x] = f(x, y)`.
fn per_pixel<T: Send + Copy + Default>(
    w: usize,
    h: usize,
    f: impl Fn(usize, usize) -> T + Sync,
) -> Vec<T> {
    let mut out = vec![T::default(); w * h];
    out.par_chunks_mut(w.max(1))
        .enumerate()
        .for_each(|(y, row)| {
            for (x, o) in row.iter_mut().enumerate() {
                *o = f(x, y);
            }
        });
    out
}

/// `linear` holds linear RGB in [0, 1], row-major.
fn side(linear: &[Rgb], w: usize, h: usize, spatial: &SpatialFilter, feature: &[Rgb]) -> Side {
    let ycxcz: Vec<Rgb> = linear
        .iter()
        .map(|&c| xyz_to_ycxcz(linear_rgb_to_xyz(c)))
        .collect();
    let clampx = |x: isize| x.clamp(0, w as isize - 1) as usize;
    let clampy = |y: isize| y.clamp(0, h as isize - 1) as usize;
    // Colour pipeline: filter along x, then along y, back to linear RGB (clamped), to CIELab.
    let r = (spatial.ycx.len() / 2) as isize;
    let inter: Vec<[f32; 4]> = per_pixel(w, h, |x, y| {
        let mut acc = [0f32; 4];
        for i in -r..=r {
            let c = ycxcz[y * w + clampx(x as isize + i)];
            let wy = spatial.ycx[(i + r) as usize];
            let wz = spatial.cz[(i + r) as usize];
            acc[0] += wy[0] * c[0];
            acc[1] += wy[1] * c[1];
            acc[2] += wz[0] * c[2];
            acc[3] += wz[1] * c[2];
        }
        acc
    });
    let lab: Vec<Rgb> = per_pixel(w, h, |x, y| {
        let mut acc = [0f32; 4];
        for i in -r..=r {
            let c = inter[clampy(y as isize + i) * w + x];
            let wy = spatial.ycx[(i + r) as usize];
            let wz = spatial.cz[(i + r) as usize];
            acc[0] += wy[0] * c[0];
            acc[1] += wy[1] * c[1];
            acc[2] += wz[0] * c[2];
            acc[3] += wz[1] * c[3];
        }
        let filtered = [acc[0], acc[1], acc[2] + acc[3]];
        let rgb = clamp01(xyz_to_linear_rgb(ycxcz_to_xyz(filtered)));
        hunt(xyz_to_cielab(linear_rgb_to_xyz(rgb)))
    });
    // Feature pipeline on the lightness normalised to [0, 1].
    let fr = (feature.len() / 2) as isize;
    let (one_over_116, sixteen_over_116) = (1.0f32 / 116.0, 16.0f32 / 116.0);
    let inter: Vec<Rgb> = per_pixel(w, h, |x, y| {
        let (mut dx, mut ddx, mut g) = (0f32, 0f32, 0f32);
        for i in -fr..=fr {
            let t = feature[(i + fr) as usize];
            let v = ycxcz[y * w + clampx(x as isize + i)][0] * one_over_116 + sixteen_over_116;
            dx += t[1] * v;
            ddx += t[2] * v;
            g += t[0] * v;
        }
        [dx, ddx, g]
    });
    let features: Vec<[f32; 2]> = per_pixel(w, h, |x, y| {
        let (mut dx, mut ddx, mut dy, mut ddy) = (0f32, 0f32, 0f32, 0f32);
        for i in -fr..=fr {
            let t = feature[(i + fr) as usize];
            let c = inter[clampy(y as isize + i) * w + x];
            dx += t[0] * c[0];
            ddx += t[0] * c[1];
            dy += t[1] * c[2];
            ddy += t[2] * c[2];
        }
        [(dx * dx + dy * dy).sqrt(), (ddx * ddx + ddy * ddy).sqrt()]
    });
    Side {
        lab,
        edge: features.iter().map(|f| f[0]).collect(),
        point: features.iter().map(|f| f[1]).collect(),
    }
}

/// The per-pixel LDR-ꟻLIP error between two prepared images.
fn ldr_error(reference: &Side, test: &Side, out: &mut [f32]) {
    let cmax = max_distance();
    let pccmax = PC * cmax;
    let norm = 1.0 / 2f32.sqrt();
    out.par_iter_mut().enumerate().for_each(|(i, o)| {
        let mut colour = hyab(reference.lab[i], test.lab[i]).powf(QC);
        if colour < pccmax {
            colour *= PT / pccmax;
        } else {
            colour = PT + ((colour - pccmax) / (cmax - pccmax)) * (1.0 - PT);
        }
        let edge = (reference.edge[i] - test.edge[i]).abs();
        let point = (reference.point[i] - test.point[i]).abs();
        let feature = (norm * fmax(edge, point)).powf(QF);
        *o = colour.powf(1.0 - feature);
    });
}

/// A per-pixel ꟻLIP error map, values in [0, 1], row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct ErrorMap {
    pub width: u32,
    pub height: u32,
    pub values: Vec<f32>,
}

impl ErrorMap {
    /// The mean error (summed in f64; ꟻLIP's own tool sums in f32, which differs by float
    /// rounding only).
    pub fn mean(&self) -> f64 {
        self.values.iter().map(|&v| v as f64).sum::<f64>() / self.values.len() as f64
    }

    /// The map in the magma colour map as 8-bit sRGB, 3 bytes per pixel (ꟻLIP's
    /// visualisation: black is no error, light yellow the largest).
    pub fn to_magma_rgb8(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.values.len() * 3);
        for &v in &self.values {
            let c = MAGMA[magma_index(v)];
            out.extend(c.map(|x| (x * 255.0 + 0.5) as u8));
        }
        out
    }
}

/// ꟻLIP's index into its 256-entry colour map: `int(v·255 + 0.5) mod 256`, NaN as 0.
fn magma_index(v: f32) -> usize {
    let i = (v * 255.0 + 0.5) as i64;
    i.rem_euclid(256) as usize
}

/// LDR-ꟻLIP of two images given as sRGB-encoded values in [0, 1] (as a PNG holds them),
/// row-major; values outside [0, 1] are clamped, as ꟻLIP does.
pub fn ldr_flip(
    reference_srgb: &[Rgb],
    test_srgb: &[Rgb],
    width: u32,
    height: u32,
    ppd: f32,
) -> Result<ErrorMap, String> {
    let n = width as usize * height as usize;
    if reference_srgb.len() != n || test_srgb.len() != n {
        return Err(format!(
            "LDR-ꟻLIP of a {width}x{height} image needs {n} pixels in both images, not {} and {}",
            reference_srgb.len(),
            test_srgb.len()
        ));
    }
    check_ppd(ppd)?;
    let (w, h) = (width as usize, height as usize);
    let spatial = spatial_filter(ppd);
    let feature = feature_filter(ppd);
    let decode =
        |img: &[Rgb]| -> Vec<Rgb> { img.iter().map(|c| clamp01(c.map(srgb_to_linear))).collect() };
    let r = side(&decode(reference_srgb), w, h, &spatial, &feature);
    let t = side(&decode(test_srgb), w, h, &spatial, &feature);
    let mut values = vec![0f32; n];
    ldr_error(&r, &t, &mut values);
    Ok(ErrorMap {
        width,
        height,
        values,
    })
}

fn check_ppd(ppd: f32) -> Result<(), String> {
    if ppd.is_finite() && (0.1..=10_000.0).contains(&ppd) {
        Ok(())
    } else {
        Err(format!(
            "pixels per degree {ppd}: must be between 0.1 and 10000"
        ))
    }
}

/// The exposures HDR-ꟻLIP uses for a reference (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Exposures {
    /// `c_start = log2(x_0.85 / Y_max)`, in stops.
    pub start: f32,
    /// `c_stop = log2(x_0.85 / Y_median)` (the median at least f32's epsilon), in stops.
    pub stop: f32,
    /// `max(2, ⌈c_stop − c_start⌉)`.
    pub count: usize,
}

impl Exposures {
    /// The exposures of `reference`'s luminance (non-finite pixels count as black). A black
    /// reference has none (its brightest pixel is 0) and is an error.
    pub fn of(reference: &Image) -> Result<Exposures, String> {
        let t = 0.85f32;
        let (a, b, c) = (
            ACES[0] - t * ACES[3],
            ACES[1] - t * ACES[4],
            ACES[2] - t * ACES[5],
        );
        // The larger root of a x² + b x + c = 0: where the tone curve reaches t.
        let x_max = if a == 0.0 {
            -c / b
        } else {
            let d1 = -0.5 * (b / a);
            let d2 = ((d1 * d1) - (c / a)).sqrt();
            d1 + d2
        };
        let mut lum: Vec<f32> = reference
            .pixels
            .iter()
            .map(|p| luminance(finite_or_black(p.to_array())))
            .collect();
        if lum.is_empty() {
            return Err("HDR-ꟻLIP of an empty image".into());
        }
        let y_max = lum.iter().copied().fold(-1e30f32, fmax);
        let mid = lum.len() / 2;
        let (_, median, _) = lum.select_nth_unstable_by(mid, |p, q| p.total_cmp(q));
        let y_median = fmax(*median, f32::EPSILON);
        let (start, stop) = ((x_max / y_max).log2(), (x_max / y_median).log2());
        if !(y_max > 0.0 && start.is_finite() && stop.is_finite() && start <= stop) {
            return Err(format!(
                "HDR-ꟻLIP needs a reference with some light: its brightest luminance is {y_max}"
            ));
        }
        let count = fmax(2.0, (stop - start).ceil()) as usize;
        Ok(Exposures { start, stop, count })
    }

    /// The i-th exposure in stops.
    pub fn exposure(&self, i: usize) -> f32 {
        let step = (self.stop - self.start) / (self.count - 1) as f32;
        self.start + i as f32 * step
    }
}

fn luminance(c: Rgb) -> f32 {
    0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]
}

fn finite_or_black(c: Rgb) -> Rgb {
    if c.iter().all(|v| v.is_finite()) {
        c
    } else {
        [0.0; 3]
    }
}

/// Exposes by `2^exposure`, tone maps with ACES and clamps to [0, 1].
fn tone_map(img: &Image, exposure: f32) -> Vec<Rgb> {
    let m = 2f32.powf(exposure);
    img.pixels
        .iter()
        .map(|p| {
            let c = finite_or_black(p.to_array()).map(|v| v * m);
            clamp01(c.map(|v| {
                (v * v * ACES[0] + v * ACES[1] + ACES[2])
                    / (v * v * ACES[3] + v * ACES[4] + ACES[5])
            }))
        })
        .collect()
}

/// A reference prepared for HDR-ꟻLIP: its exposures and, per exposure, what LDR-ꟻLIP needs of
/// it, so that many renders are compared with it at the cost of their own side only.
#[derive(Clone, Debug)]
pub struct FlipReference {
    pub width: u32,
    pub height: u32,
    pub ppd: f32,
    pub exposures: Exposures,
    spatial: SpatialFilter,
    feature: Vec<Rgb>,
    sides: Vec<Side>,
}

impl FlipReference {
    /// Prepares `reference` (linear RGB) for HDR-ꟻLIP at `ppd` pixels per degree, with the
    /// exposures of [`Exposures::of`].
    pub fn new(reference: &Image, ppd: f32) -> Result<FlipReference, String> {
        check_ppd(ppd)?;
        let exposures = Exposures::of(reference)?;
        let (w, h) = (reference.width as usize, reference.height as usize);
        let s = spatial_filter(ppd);
        let feature = feature_filter(ppd);
        let sides = (0..exposures.count)
            .map(|i| {
                side(
                    &tone_map(reference, exposures.exposure(i)),
                    w,
                    h,
                    &s,
                    &feature,
                )
            })
            .collect();
        Ok(FlipReference {
            width: reference.width,
            height: reference.height,
            ppd,
            exposures,
            spatial: s,
            feature,
            sides,
        })
    }

    /// The HDR-ꟻLIP error map of `test` (linear RGB; non-finite pixels are taken as black)
    /// against the reference.
    pub fn error_map(&self, test: &Image) -> Result<ErrorMap, String> {
        if (test.width, test.height) != (self.width, self.height) {
            return Err(format!(
                "image is {}x{} but the reference is {}x{}",
                test.width, test.height, self.width, self.height
            ));
        }
        let (w, h) = (self.width as usize, self.height as usize);
        let mut values = vec![0f32; w * h];
        let mut ldr = vec![0f32; w * h];
        for (i, reference) in self.sides.iter().enumerate() {
            let t = side(
                &tone_map(test, self.exposures.exposure(i)),
                w,
                h,
                &self.spatial,
                &self.feature,
            );
            ldr_error(reference, &t, &mut ldr);
            for (v, &e) in values.iter_mut().zip(&ldr) {
                if e > *v {
                    *v = e;
                }
            }
        }
        Ok(ErrorMap {
            width: self.width,
            height: self.height,
            values,
        })
    }
}

/// HDR-ꟻLIP of `test` against `reference` (linear RGB) at `ppd` pixels per degree.
pub fn hdr_flip(reference: &Image, test: &Image, ppd: f32) -> Result<ErrorMap, String> {
    FlipReference::new(reference, ppd)?.error_map(test)
}

/// The magma colour map (matplotlib's, as ꟻLIP tabulates it; sRGB-encoded values).
#[rustfmt::skip]
const MAGMA: [Rgb; 256] = [
    [0.001462, 0.000466, 0.013866], [0.002258, 0.001295, 0.018331], [0.003279, 0.002305, 0.023708], [0.004512, 0.003490, 0.029965],
    [0.005950, 0.004843, 0.037130], [0.007588, 0.006356, 0.044973], [0.009426, 0.008022, 0.052844], [0.011465, 0.009828, 0.060750],
    [0.013708, 0.011771, 0.068667], [0.016156, 0.013840, 0.076603], [0.018815, 0.016026, 0.084584], [0.021692, 0.018320, 0.092610],
    [0.024792, 0.020715, 0.100676], [0.028123, 0.023201, 0.108787], [0.031696, 0.025765, 0.116965], [0.035520, 0.028397, 0.125209],
    [0.039608, 0.031090, 0.133515], [0.043830, 0.033830, 0.141886], [0.048062, 0.036607, 0.150327], [0.052320, 0.039407, 0.158841],
    [0.056615, 0.042160, 0.167446], [0.060949, 0.044794, 0.176129], [0.065330, 0.047318, 0.184892], [0.069764, 0.049726, 0.193735],
    [0.074257, 0.052017, 0.202660], [0.078815, 0.054184, 0.211667], [0.083446, 0.056225, 0.220755], [0.088155, 0.058133, 0.229922],
    [0.092949, 0.059904, 0.239164], [0.097833, 0.061531, 0.248477], [0.102815, 0.063010, 0.257854], [0.107899, 0.064335, 0.267289],
    [0.113094, 0.065492, 0.276784], [0.118405, 0.066479, 0.286321], [0.123833, 0.067295, 0.295879], [0.129380, 0.067935, 0.305443],
    [0.135053, 0.068391, 0.315000], [0.140858, 0.068654, 0.324538], [0.146785, 0.068738, 0.334011], [0.152839, 0.068637, 0.343404],
    [0.159018, 0.068354, 0.352688], [0.165308, 0.067911, 0.361816], [0.171713, 0.067305, 0.370771], [0.178212, 0.066576, 0.379497],
    [0.184801, 0.065732, 0.387973], [0.191460, 0.064818, 0.396152], [0.198177, 0.063862, 0.404009], [0.204935, 0.062907, 0.411514],
    [0.211718, 0.061992, 0.418647], [0.218512, 0.061158, 0.425392], [0.225302, 0.060445, 0.431742], [0.232077, 0.059889, 0.437695],
    [0.238826, 0.059517, 0.443256], [0.245543, 0.059352, 0.448436], [0.252220, 0.059415, 0.453248], [0.258857, 0.059706, 0.457710],
    [0.265447, 0.060237, 0.461840], [0.271994, 0.060994, 0.465660], [0.278493, 0.061978, 0.469190], [0.284951, 0.063168, 0.472451],
    [0.291366, 0.064553, 0.475462], [0.297740, 0.066117, 0.478243], [0.304081, 0.067835, 0.480812], [0.310382, 0.069702, 0.483186],
    [0.316654, 0.071690, 0.485380], [0.322899, 0.073782, 0.487408], [0.329114, 0.075972, 0.489287], [0.335308, 0.078236, 0.491024],
    [0.341482, 0.080564, 0.492631], [0.347636, 0.082946, 0.494121], [0.353773, 0.085373, 0.495501], [0.359898, 0.087831, 0.496778],
    [0.366012, 0.090314, 0.497960], [0.372116, 0.092816, 0.499053], [0.378211, 0.095332, 0.500067], [0.384299, 0.097855, 0.501002],
    [0.390384, 0.100379, 0.501864], [0.396467, 0.102902, 0.502658], [0.402548, 0.105420, 0.503386], [0.408629, 0.107930, 0.504052],
    [0.414709, 0.110431, 0.504662], [0.420791, 0.112920, 0.505215], [0.426877, 0.115395, 0.505714], [0.432967, 0.117855, 0.506160],
    [0.439062, 0.120298, 0.506555], [0.445163, 0.122724, 0.506901], [0.451271, 0.125132, 0.507198], [0.457386, 0.127522, 0.507448],
    [0.463508, 0.129893, 0.507652], [0.469640, 0.132245, 0.507809], [0.475780, 0.134577, 0.507921], [0.481929, 0.136891, 0.507989],
    [0.488088, 0.139186, 0.508011], [0.494258, 0.141462, 0.507988], [0.500438, 0.143719, 0.507920], [0.506629, 0.145958, 0.507806],
    [0.512831, 0.148179, 0.507648], [0.519045, 0.150383, 0.507443], [0.525270, 0.152569, 0.507192], [0.531507, 0.154739, 0.506895],
    [0.537755, 0.156894, 0.506551], [0.544015, 0.159033, 0.506159], [0.550287, 0.161158, 0.505719], [0.556571, 0.163269, 0.505230],
    [0.562866, 0.165368, 0.504692], [0.569172, 0.167454, 0.504105], [0.575490, 0.169530, 0.503466], [0.581819, 0.171596, 0.502777],
    [0.588158, 0.173652, 0.502035], [0.594508, 0.175701, 0.501241], [0.600868, 0.177743, 0.500394], [0.607238, 0.179779, 0.499492],
    [0.613617, 0.181811, 0.498536], [0.620005, 0.183840, 0.497524], [0.626401, 0.185867, 0.496456], [0.632805, 0.187893, 0.495332],
    [0.639216, 0.189921, 0.494150], [0.645633, 0.191952, 0.492910], [0.652056, 0.193986, 0.491611], [0.658483, 0.196027, 0.490253],
    [0.664915, 0.198075, 0.488836], [0.671349, 0.200133, 0.487358], [0.677786, 0.202203, 0.485819], [0.684224, 0.204286, 0.484219],
    [0.690661, 0.206384, 0.482558], [0.697098, 0.208501, 0.480835], [0.703532, 0.210638, 0.479049], [0.709962, 0.212797, 0.477201],
    [0.716387, 0.214982, 0.475290], [0.722805, 0.217194, 0.473316], [0.729216, 0.219437, 0.471279], [0.735616, 0.221713, 0.469180],
    [0.742004, 0.224025, 0.467018], [0.748378, 0.226377, 0.464794], [0.754737, 0.228772, 0.462509], [0.761077, 0.231214, 0.460162],
    [0.767398, 0.233705, 0.457755], [0.773695, 0.236249, 0.455289], [0.779968, 0.238851, 0.452765], [0.786212, 0.241514, 0.450184],
    [0.792427, 0.244242, 0.447543], [0.798608, 0.247040, 0.444848], [0.804752, 0.249911, 0.442102], [0.810855, 0.252861, 0.439305],
    [0.816914, 0.255895, 0.436461], [0.822926, 0.259016, 0.433573], [0.828886, 0.262229, 0.430644], [0.834791, 0.265540, 0.427671],
    [0.840636, 0.268953, 0.424666], [0.846416, 0.272473, 0.421631], [0.852126, 0.276106, 0.418573], [0.857763, 0.279857, 0.415496],
    [0.863320, 0.283729, 0.412403], [0.868793, 0.287728, 0.409303], [0.874176, 0.291859, 0.406205], [0.879464, 0.296125, 0.403118],
    [0.884651, 0.300530, 0.400047], [0.889731, 0.305079, 0.397002], [0.894700, 0.309773, 0.393995], [0.899552, 0.314616, 0.391037],
    [0.904281, 0.319610, 0.388137], [0.908884, 0.324755, 0.385308], [0.913354, 0.330052, 0.382563], [0.917689, 0.335500, 0.379915],
    [0.921884, 0.341098, 0.377376], [0.925937, 0.346844, 0.374959], [0.929845, 0.352734, 0.372677], [0.933606, 0.358764, 0.370541],
    [0.937221, 0.364929, 0.368567], [0.940687, 0.371224, 0.366762], [0.944006, 0.377643, 0.365136], [0.947180, 0.384178, 0.363701],
    [0.950210, 0.390820, 0.362468], [0.953099, 0.397563, 0.361438], [0.955849, 0.404400, 0.360619], [0.958464, 0.411324, 0.360014],
    [0.960949, 0.418323, 0.359630], [0.963310, 0.425390, 0.359469], [0.965549, 0.432519, 0.359529], [0.967671, 0.439703, 0.359810],
    [0.969680, 0.446936, 0.360311], [0.971582, 0.454210, 0.361030], [0.973381, 0.461520, 0.361965], [0.975082, 0.468861, 0.363111],
    [0.976690, 0.476226, 0.364466], [0.978210, 0.483612, 0.366025], [0.979645, 0.491014, 0.367783], [0.981000, 0.498428, 0.369734],
    [0.982279, 0.505851, 0.371874], [0.983485, 0.513280, 0.374198], [0.984622, 0.520713, 0.376698], [0.985693, 0.528148, 0.379371],
    [0.986700, 0.535582, 0.382210], [0.987646, 0.543015, 0.385210], [0.988533, 0.550446, 0.388365], [0.989363, 0.557873, 0.391671],
    [0.990138, 0.565296, 0.395122], [0.990871, 0.572706, 0.398714], [0.991558, 0.580107, 0.402441], [0.992196, 0.587502, 0.406299],
    [0.992785, 0.594891, 0.410283], [0.993326, 0.602275, 0.414390], [0.993834, 0.609644, 0.418613], [0.994309, 0.616999, 0.422950],
    [0.994738, 0.624350, 0.427397], [0.995122, 0.631696, 0.431951], [0.995480, 0.639027, 0.436607], [0.995810, 0.646344, 0.441361],
    [0.996096, 0.653659, 0.446213], [0.996341, 0.660969, 0.451160], [0.996580, 0.668256, 0.456192], [0.996775, 0.675541, 0.461314],
    [0.996925, 0.682828, 0.466526], [0.997077, 0.690088, 0.471811], [0.997186, 0.697349, 0.477182], [0.997254, 0.704611, 0.482635],
    [0.997325, 0.711848, 0.488154], [0.997351, 0.719089, 0.493755], [0.997351, 0.726324, 0.499428], [0.997341, 0.733545, 0.505167],
    [0.997285, 0.740772, 0.510983], [0.997228, 0.747981, 0.516859], [0.997138, 0.755190, 0.522806], [0.997019, 0.762398, 0.528821],
    [0.996898, 0.769591, 0.534892], [0.996727, 0.776795, 0.541039], [0.996571, 0.783977, 0.547233], [0.996369, 0.791167, 0.553499],
    [0.996162, 0.798348, 0.559820], [0.995932, 0.805527, 0.566202], [0.995680, 0.812706, 0.572645], [0.995424, 0.819875, 0.579140],
    [0.995131, 0.827052, 0.585701], [0.994851, 0.834213, 0.592307], [0.994524, 0.841387, 0.598983], [0.994222, 0.848540, 0.605696],
    [0.993866, 0.855711, 0.612482], [0.993545, 0.862859, 0.619299], [0.993170, 0.870024, 0.626189], [0.992831, 0.877168, 0.633109],
    [0.992440, 0.884330, 0.640099], [0.992089, 0.891470, 0.647116], [0.991688, 0.898627, 0.654202], [0.991332, 0.905763, 0.661309],
    [0.990930, 0.912915, 0.668481], [0.990570, 0.920049, 0.675675], [0.990175, 0.927196, 0.682926], [0.989815, 0.934329, 0.690198],
    [0.989434, 0.941470, 0.697519], [0.989077, 0.948604, 0.704863], [0.988717, 0.955742, 0.712242], [0.988367, 0.962878, 0.719649],
    [0.988033, 0.970012, 0.727077], [0.987691, 0.977154, 0.734536], [0.987387, 0.984288, 0.742002], [0.987053, 0.991438, 0.749504],
];

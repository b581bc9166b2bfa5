//! grdf's ꟻLIP and SSIM against the reference implementations, on the shipped references.
//!
//! The cases are the committed references (`reference/*.exr`) and PNG (`docs/images/test-a.png`)
//! against copies changed in ways a render differs from a reference: deterministic noise with a
//! few fireflies, a one-pixel shift, a darker exposure, a half-black image. The expected numbers
//! come from NVIDIA's `flip-evaluator` 1.7 (PyPI; the C++ `FLIP.h` through nanobind) and
//! scikit-image 0.26's `structural_similarity`, produced with
//!
//! ```sh
//! GRDF_FLIP_EXPORT=/tmp/flipcases cargo test -p runner --test flip_reference -- --nocapture
//! pip install flip-evaluator==1.7 scikit-image==0.26.0
//! python3 scripts/flip-evaluator-check.py /tmp/flipcases
//! ```
//!
//! which writes each case's images as EXR/PNG and prints the lines pasted into `EXPECTED`. CI
//! has no Python: the numbers are stored here.

use glam::Vec3;
use runner::flip::{self, FlipReference};
use runner::image::Image;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn shipped(name: &str) -> Image {
    Image::read_exr(root().join("reference").join(format!("{name}.exr"))).unwrap()
}

/// A uniform number in [0, 1) from a pixel, a channel and a salt (exact in f32).
fn hash01(x: u32, y: u32, c: u32, salt: u32) -> f32 {
    let mut h = x
        .wrapping_mul(0x8da6_b343)
        .wrapping_add(y.wrapping_mul(0xd816_3841))
        .wrapping_add(c.wrapping_mul(0xcb1a_b31f))
        .wrapping_add(salt.wrapping_mul(0x1656_67b1));
    h ^= h >> 15;
    h = h.wrapping_mul(0x2c1b_3c6d);
    h ^= h >> 12;
    h = h.wrapping_mul(0x297a_2d39);
    h ^= h >> 15;
    (h >> 8) as f32 / 16_777_216.0
}

/// `img` with multiplicative noise of relative size `amp` and fireflies (×`firefly` on about
/// one pixel in 2000).
fn noisy(img: &Image, amp: f32, firefly: f32, salt: u32) -> Image {
    Image::from_fn(img.width, img.height, |x, y| {
        let p = img.get(x, y);
        let n = Vec3::new(
            1.0 + amp * (hash01(x, y, 0, salt) - 0.5),
            1.0 + amp * (hash01(x, y, 1, salt) - 0.5),
            1.0 + amp * (hash01(x, y, 2, salt) - 0.5),
        );
        let f = if hash01(x, y, 3, salt) < 0.0005 {
            firefly
        } else {
            1.0
        };
        p * n * f
    })
}

fn shifted(img: &Image) -> Image {
    Image::from_fn(img.width, img.height, |x, y| {
        img.get(x.saturating_sub(1), y)
    })
}

/// The HDR cases: (name, reference, test).
fn hdr_cases() -> Vec<(&'static str, Image, Image)> {
    let a = shipped("test-a");
    let b = shipped("test-b");
    let c = shipped("cornell-box");
    let half_black = Image::from_fn(c.width, c.height, |x, y| {
        if y < c.height * 6 / 10 {
            Vec3::ZERO
        } else {
            c.get(x, y)
        }
    });
    vec![
        ("test-a-noise", a.clone(), noisy(&a, 0.6, 40.0, 1)),
        (
            "test-b-dark-noise",
            b.clone(),
            noisy(&b.scaled(0.8), 0.3, 10.0, 2),
        ),
        ("cornell-shift", c.clone(), shifted(&c)),
        (
            "cornell-half-black",
            half_black.clone(),
            noisy(&half_black, 0.4, 5.0, 3),
        ),
    ]
}

fn read_png01(path: &Path) -> (u32, u32, Vec<[f32; 3]>) {
    let (w, h, rgb) = runner::image::read_png_rgb8(path).unwrap();
    let px = rgb
        .chunks_exact(3)
        .map(|c| {
            [
                c[0] as f32 / 255.0,
                c[1] as f32 / 255.0,
                c[2] as f32 / 255.0,
            ]
        })
        .collect();
    (w, h, px)
}

/// The LDR case: docs/images/test-a.png against itself with 8-bit noise (as sRGB values / 255).
fn ldr_case() -> (u32, u32, Vec<[f32; 3]>, Vec<[f32; 3]>) {
    let (w, h, r) = read_png01(&root().join("docs/images/test-a.png"));
    let t = r
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let (x, y) = (i as u32 % w, i as u32 / w);
            let mut q = [0f32; 3];
            for c in 0..3 {
                let v = (p[c] * 255.0 + 40.0 * (hash01(x, y, c as u32, 9) - 0.5)).round();
                q[c] = v.clamp(0.0, 255.0) / 255.0;
            }
            q
        })
        .collect();
    (w, h, r, t)
}

/// Pixels whose error-map values are compared one by one.
const PROBES: [(u32, u32); 5] = [(0, 0), (17, 200), (128, 128), (201, 33), (255, 255)];

/// What the reference implementations gave, per case: mean ꟻLIP as flip-evaluator returns
/// it (f32 sum), the map's mean in f64 (numpy), start and stop exposure, number of exposures,
/// the map at [`PROBES`], and scikit-image's SSIM map mean over the interior (5-pixel border
/// cropped) of the displayed images.
struct Expected {
    name: &'static str,
    mean_f32: f64,
    mean_f64: f64,
    start: f32,
    stop: f32,
    count: usize,
    probes: [f32; 5],
    ssim_interior: f64,
}

/// Printed by `scripts/flip-evaluator-check.py` (flip-evaluator 1.7, scikit-image 0.26.0).
#[rustfmt::skip]
const EXPECTED: &[Expected] = &[
    Expected {
        name: "test-a-noise",
        mean_f32: 0.11490462720394135,
        mean_f64: 0.11490484639806198,
        start: -1.962061,
        stop: 4.241215,
        count: 7,
        probes: [0.21120447, 0.10830559, 0.0959762, 0.09689724, 0.16177633],
        ssim_interior: 0.5699250021725636,
    },
    Expected {
        name: "test-b-dark-noise",
        mean_f32: 0.306776225566864,
        mean_f64: 0.3067751116184354,
        start: 0.61495656,
        stop: 6.4857492,
        count: 6,
        probes: [0.3030482, 0.28427842, 0.30026874, 0.33178306, 0.32610196],
        ssim_interior: 0.8444582600187528,
    },
    Expected {
        name: "cornell-shift",
        mean_f32: 0.1063273549079895,
        mean_f64: 0.10632774722552574,
        start: -2.7848694,
        stop: 5.1694922,
        count: 8,
        probes: [0.01951394, 0.05032481, 0.10781556, 0.02694022, 0.03930965],
        ssim_interior: 0.9347764932232406,
    },
    Expected {
        name: "cornell-half-black",
        mean_f32: 0.03252079337835312,
        mean_f64: 0.032520828900156284,
        start: 2.5800712,
        stop: 24.083298,
        count: 22,
        probes: [0.0, 0.04421743, 0.0, 0.0, 0.0018991487],
        ssim_interior: 0.917138031261716,
    },
    Expected {
        name: "ldr-test-a",
        mean_f32: 0.09280300885438919,
        mean_f64: 0.09280321791909074,
        start: f32::NAN,
        stop: f32::NAN,
        count: 0,
        probes: [0.17537524, 0.08550275, 0.08909072, 0.1224329, 0.2201596],
        ssim_interior: f64::NAN,
    },
];

fn export(dir: &Path) {
    std::fs::create_dir_all(dir).unwrap();
    for (name, r, t) in hdr_cases() {
        r.write_exr(dir.join(format!("{name}.ref.exr")), false)
            .unwrap();
        t.write_exr(dir.join(format!("{name}.test.exr")), false)
            .unwrap();
        let e = runner::image::auto_exposure(&r);
        std::fs::write(dir.join(format!("{name}.exposure")), format!("{e}")).unwrap();
    }
    let (w, h, r, t) = ldr_case();
    let bytes = |v: &[[f32; 3]]| -> Vec<u8> {
        v.iter()
            .flat_map(|p| p.map(|c| (c * 255.0).round() as u8))
            .collect()
    };
    runner::image::write_png_rgb8(dir.join("ldr-test-a.ref.png"), w, h, &bytes(&r)).unwrap();
    runner::image::write_png_rgb8(dir.join("ldr-test-a.test.png"), w, h, &bytes(&t)).unwrap();
    eprintln!("wrote the cases to {}", dir.display());
}

#[test]
fn export_cases_for_the_reference_implementations() {
    // Only with GRDF_FLIP_EXPORT set (how EXPECTED was made); otherwise checks the cases build.
    match std::env::var_os("GRDF_FLIP_EXPORT") {
        Some(d) => export(Path::new(&d)),
        None => assert_eq!(hdr_cases().len() + 1, EXPECTED.len()),
    }
}

/// How far grdf's per-pixel errors may be from flip-evaluator's: both are f32 computations of
/// the same operations; libm's `powf`/`expf` may differ in the last bit between builds.
const PIXEL_TOL: f32 = 2e-5;

#[test]
fn hdr_flip_equals_flip_evaluator() {
    for ((name, r, t), e) in hdr_cases().iter().zip(EXPECTED) {
        assert_eq!(*name, e.name);
        let f = FlipReference::new(r, flip::DEFAULT_PPD).unwrap();
        assert_eq!(f.exposures.count, e.count, "{name}: number of exposures");
        assert!(
            (f.exposures.start - e.start).abs() < 1e-5,
            "{name}: start {} vs {}",
            f.exposures.start,
            e.start
        );
        assert!(
            (f.exposures.stop - e.stop).abs() < 1e-5,
            "{name}: stop {} vs {}",
            f.exposures.stop,
            e.stop
        );
        let map = f.error_map(t).unwrap();
        let mean = map.mean();
        let worst = PROBES
            .iter()
            .zip(&e.probes)
            .map(|(&(x, y), &want)| (map.values[(y * map.width + x) as usize] - want).abs())
            .fold(0f32, f32::max);
        eprintln!(
            "{name}: mean {mean:.9} vs flip-evaluator {:.9} (difference {:.1e}); largest probe difference {worst:.1e}",
            e.mean_f64,
            (mean - e.mean_f64).abs()
        );
        // The f64 mean of the same map, and flip-evaluator's own f32 sum (off by its rounding).
        assert!(
            (mean - e.mean_f64).abs() < 1e-6,
            "{name}: mean {mean} vs {}",
            e.mean_f64
        );
        assert!(
            (mean - e.mean_f32).abs() < 1e-5,
            "{name}: mean {mean} vs {}",
            e.mean_f32
        );
        for (&(x, y), &want) in PROBES.iter().zip(&e.probes) {
            let got = map.values[(y * map.width + x) as usize];
            assert!(
                (got - want).abs() < PIXEL_TOL,
                "{name} ({x}, {y}): {got} vs {want}"
            );
        }
        // Every pixel is in [0, 1], and the same call gives the same map.
        assert!(map.values.iter().all(|v| (0.0..=1.0).contains(v)));
        assert_eq!(flip::hdr_flip(r, t, flip::DEFAULT_PPD).unwrap(), map);
    }
}

#[test]
fn ldr_flip_equals_flip_evaluator() {
    let (w, h, r, t) = ldr_case();
    let e = EXPECTED.iter().find(|e| e.name == "ldr-test-a").unwrap();
    let map = flip::ldr_flip(&r, &t, w, h, flip::DEFAULT_PPD).unwrap();
    assert!(
        (map.mean() - e.mean_f64).abs() < 1e-6,
        "{} vs {}",
        map.mean(),
        e.mean_f64
    );
    for (&(x, y), &want) in PROBES.iter().zip(&e.probes) {
        let got = map.values[(y * w + x) as usize];
        assert!(
            (got - want).abs() < PIXEL_TOL,
            "({x}, {y}): {got} vs {want}"
        );
    }
}

#[test]
fn ssim_equals_scikit_image_away_from_the_borders() {
    for ((name, r, t), e) in hdr_cases().iter().zip(EXPECTED) {
        let exposure = runner::image::auto_exposure(r);
        let (w, h) = (r.width as usize, r.height as usize);
        let b = runner::ssim::RADIUS;
        let mut sum = 0.0;
        let mut n = 0usize;
        for c in 0..3 {
            let x = runner::ssim::display_channel(t, c, exposure);
            let y = runner::ssim::display_channel(r, c, exposure);
            let map = runner::ssim::ssim_map(&x, &y, w, h);
            for yy in b..h - b {
                for xx in b..w - b {
                    sum += map[yy * w + xx];
                    n += 1;
                }
            }
        }
        let interior = sum / n as f64;
        assert!(
            (interior - e.ssim_interior).abs() < 1e-6,
            "{name}: {interior} vs {}",
            e.ssim_interior
        );
        // The whole-image score (borders with repeated pixels) is close to the interior one.
        let whole = runner::ssim::ssim(t, r, exposure).unwrap();
        assert!(
            (whole - interior).abs() < 0.05,
            "{name}: {whole} vs {interior}"
        );
    }
}

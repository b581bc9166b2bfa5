//! Linear RGB images: OpenEXR for data (float32 or half, lossless), PNG for looking (sRGB,
//! tonemapped by an exposure), and composition helpers. All writes are atomic.

use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use glam::Vec3;

use crate::atomic::write_atomic;

/// A linear RGB image, row-major, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    /// `width * height` pixels, index `y * width + x`.
    pub pixels: Vec<Vec3>,
}

impl Image {
    /// A black image.
    pub fn new(width: u32, height: u32) -> Image {
        Image::filled(width, height, Vec3::ZERO)
    }

    /// An image filled with `color`.
    pub fn filled(width: u32, height: u32, color: Vec3) -> Image {
        Image {
            width,
            height,
            pixels: vec![color; width as usize * height as usize],
        }
    }

    /// An image whose pixel (x, y) is `f(x, y)`.
    pub fn from_fn(width: u32, height: u32, mut f: impl FnMut(u32, u32) -> Vec3) -> Image {
        let mut pixels = Vec::with_capacity(width as usize * height as usize);
        for y in 0..height {
            for x in 0..width {
                pixels.push(f(x, y));
            }
        }
        Image {
            width,
            height,
            pixels,
        }
    }

    #[inline]
    fn index(&self, x: u32, y: u32) -> usize {
        assert!(
            x < self.width && y < self.height,
            "pixel ({x}, {y}) outside a {}x{} image",
            self.width,
            self.height
        );
        y as usize * self.width as usize + x as usize
    }

    /// Pixel (x, y); panics outside the image.
    #[inline]
    pub fn get(&self, x: u32, y: u32) -> Vec3 {
        self.pixels[self.index(x, y)]
    }

    /// Sets pixel (x, y); panics outside the image.
    #[inline]
    pub fn set(&mut self, x: u32, y: u32, c: Vec3) {
        let i = self.index(x, y);
        self.pixels[i] = c;
    }

    /// Per-channel mean over all pixels, accumulated in f64 (non-finite values propagate;
    /// zero for an empty image).
    pub fn mean(&self) -> Vec3 {
        if self.pixels.is_empty() {
            return Vec3::ZERO;
        }
        let mut s = [0f64; 3];
        for p in &self.pixels {
            s[0] += p.x as f64;
            s[1] += p.y as f64;
            s[2] += p.z as f64;
        }
        let n = self.pixels.len() as f64;
        Vec3::new((s[0] / n) as f32, (s[1] / n) as f32, (s[2] / n) as f32)
    }

    /// Number of pixels with a NaN or infinite channel.
    pub fn count_nonfinite(&self) -> u64 {
        self.pixels.iter().filter(|p| !p.is_finite()).count() as u64
    }

    /// Every channel multiplied by `s`.
    pub fn scaled(&self, s: f32) -> Image {
        Image {
            width: self.width,
            height: self.height,
            pixels: self.pixels.iter().map(|p| *p * s).collect(),
        }
    }

    /// Nearest-neighbour enlargement by an integer factor (for looking at tiny images).
    pub fn upscaled(&self, factor: u32) -> Image {
        let f = factor.max(1);
        Image::from_fn(self.width * f, self.height * f, |x, y| {
            self.get(x / f, y / f)
        })
    }

    /// Writes an RGB OpenEXR file (linear; 32-bit float, or 16-bit half when `half`), with
    /// lossless ZIP compression, atomically.
    pub fn write_exr(&self, path: impl AsRef<Path>, half: bool) -> Result<(), String> {
        use exr::prelude::*;
        let path = path.as_ref();
        if self.width == 0 || self.height == 0 {
            return Err(format!(
                "cannot write OpenEXR file {}: the image is empty ({}x{})",
                path.display(),
                self.width,
                self.height
            ));
        }
        if self.pixels.len() != self.width as usize * self.height as usize {
            return Err(format!(
                "cannot write OpenEXR file {}: {} pixels for a {}x{} image",
                path.display(),
                self.pixels.len(),
                self.width,
                self.height
            ));
        }
        let size = (self.width as usize, self.height as usize);
        let w = self.width as usize;
        let px = |pos: Vec2<usize>| self.pixels[pos.y() * w + pos.x()];
        write_atomic(path, |out| {
            if half {
                let channels = SpecificChannels::rgb(|pos: Vec2<usize>| {
                    let p = px(pos);
                    (f16::from_f32(p.x), f16::from_f32(p.y), f16::from_f32(p.z))
                });
                exr::prelude::Image::from_encoded_channels(size, Encoding::SMALL_LOSSLESS, channels)
                    .write()
                    .to_buffered(out)
            } else {
                let channels = SpecificChannels::rgb(|pos: Vec2<usize>| {
                    let p = px(pos);
                    (p.x, p.y, p.z)
                });
                exr::prelude::Image::from_encoded_channels(size, Encoding::SMALL_LOSSLESS, channels)
                    .write()
                    .to_buffered(out)
            }
        })
    }

    /// Reads the first RGB(A) layer of an OpenEXR file (any sample type, converted to f32;
    /// alpha is ignored).
    pub fn read_exr(path: impl AsRef<Path>) -> Result<Image, String> {
        use exr::prelude::*;
        let path = path.as_ref();
        if !path.exists() {
            return Err(format!("OpenEXR file {} does not exist", path.display()));
        }
        // The size in the header is checked before anything that large is allocated.
        let meta = exr::meta::MetaData::read_from_file(path, false)
            .map_err(|e| format!("cannot read OpenEXR file {}: {e}", path.display()))?;
        for h in &meta.headers {
            let px = h.layer_size.width() as u64 * h.layer_size.height() as u64;
            if px > u32::MAX as u64 || px.saturating_mul(16) > crate::limits::max_memory() {
                return Err(format!(
                    "OpenEXR file {} is {}×{}: too large to read",
                    path.display(),
                    h.layer_size.width(),
                    h.layer_size.height()
                ));
            }
        }
        let read = std::panic::catch_unwind(|| {
            read_first_rgba_layer_from_file(
                path,
                |res, _| crate::image::Image::new(res.width() as u32, res.height() as u32),
                |img: &mut crate::image::Image, pos, (r, g, b, _a): (f32, f32, f32, f32)| {
                    img.set(pos.x() as u32, pos.y() as u32, Vec3::new(r, g, b))
                },
            )
        })
        .map_err(|_| {
            format!(
                "cannot read OpenEXR file {}: the decoder failed on it",
                path.display()
            )
        })?;
        let image =
            read.map_err(|e| format!("cannot read OpenEXR file {}: {e}", path.display()))?;
        Ok(image.layer_data.channel_data.pixels)
    }

    /// Tonemaps to 8-bit sRGB, 3 bytes per pixel, row 0 first: multiply by `2^exposure`
    /// (exposure in stops), clamp to [0, 1], apply the sRGB transfer curve. NaN becomes 0.
    pub fn to_srgb8(&self, exposure: f32) -> Vec<u8> {
        let scale = exposure.exp2();
        let mut out = Vec::with_capacity(self.pixels.len() * 3);
        for p in &self.pixels {
            let p = *p * scale;
            out.push(linear_to_srgb8(p.x));
            out.push(linear_to_srgb8(p.y));
            out.push(linear_to_srgb8(p.z));
        }
        out
    }

    /// Writes an 8-bit sRGB PNG (see [`Image::to_srgb8`]), atomically.
    pub fn write_png(&self, path: impl AsRef<Path>, exposure: f32) -> Result<(), String> {
        write_png_rgb8(path, self.width, self.height, &self.to_srgb8(exposure))
    }
}

/// An exposure (in half stops, within ±8) that maps the median luminance of `reference` to
/// 0.18, so that dim and bright scenes are both readable; every panel of a figure gets the same.
pub fn auto_exposure(reference: &Image) -> f32 {
    let mut lum: Vec<f32> = reference
        .pixels
        .iter()
        .map(|p| 0.2126 * p.x + 0.7152 * p.y + 0.0722 * p.z)
        .filter(|l| l.is_finite() && *l > 0.0)
        .collect();
    if lum.is_empty() {
        return 0.0;
    }
    let mid = lum.len() / 2;
    let (_, median, _) = lum.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    ((2.0 * (0.18 / *median).log2()).round() / 2.0).clamp(-8.0, 8.0)
}

/// The sRGB transfer curve (linear → encoded), for a value in [0, 1].
#[inline]
pub fn srgb_encode(v: f32) -> f32 {
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// Linear value → 8-bit sRGB with clamping (NaN → 0, +∞ → 255).
#[inline]
pub fn linear_to_srgb8(v: f32) -> u8 {
    if v.is_nan() {
        return 0;
    }
    let v = v.clamp(0.0, 1.0);
    (srgb_encode(v) * 255.0 + 0.5) as u8
}

/// Encodes 8-bit RGB data (`width * height * 3` bytes, row 0 at the top) as PNG and writes it
/// atomically.
pub fn write_png_rgb8(
    path: impl AsRef<Path>,
    width: u32,
    height: u32,
    rgb: &[u8],
) -> Result<(), String> {
    let path = path.as_ref();
    if width == 0 || height == 0 {
        return Err(format!(
            "cannot write PNG file {}: the image is empty ({width}x{height})",
            path.display()
        ));
    }
    if rgb.len() != width as usize * height as usize * 3 {
        return Err(format!(
            "cannot write PNG file {}: {} bytes for a {width}x{height} RGB image",
            path.display(),
            rgb.len()
        ));
    }
    write_atomic(path, |out| -> Result<(), png::EncodingError> {
        let mut enc = png::Encoder::new(out, width, height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header()?;
        writer.write_image_data(rgb)?;
        writer.finish()
    })
}

/// Decodes a PNG file into (width, height, 8-bit RGB data); grey, alpha and palette images are
/// converted to RGB. Mainly for tests and for checking outputs.
pub fn read_png_rgb8(path: impl AsRef<Path>) -> Result<(u32, u32, Vec<u8>), String> {
    let path = path.as_ref();
    let err = |e: &dyn std::fmt::Display| format!("cannot read PNG file {}: {e}", path.display());
    let file = File::open(path).map_err(|e| err(&e))?;
    let mut dec = png::Decoder::new(BufReader::new(file));
    dec.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = dec.read_info().map_err(|e| err(&e))?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| err(&"image too large"))?;
    let mut buf = vec![0u8; size];
    let info = reader.next_frame(&mut buf).map_err(|e| err(&e))?;
    buf.truncate(info.buffer_size());
    let (w, h) = (info.width, info.height);
    let n = w as usize * h as usize;
    let rgb = match info.color_type {
        png::ColorType::Rgb => buf,
        png::ColorType::Rgba => buf
            .chunks_exact(4)
            .flat_map(|c| [c[0], c[1], c[2]])
            .collect(),
        png::ColorType::Grayscale => buf.iter().flat_map(|&g| [g, g, g]).collect(),
        png::ColorType::GrayscaleAlpha => buf
            .chunks_exact(2)
            .flat_map(|c| [c[0], c[0], c[0]])
            .collect(),
        png::ColorType::Indexed => return Err(err(&"unexpanded palette image")),
    };
    if rgb.len() != n * 3 {
        return Err(err(&"unexpected decoded size"));
    }
    Ok((w, h, rgb))
}

/// Composes images in a grid: `rows[r][c]` is placed in row r, column c (`None` leaves the
/// cell empty). Every column is as wide as its widest image and every row as tall as its tallest;
/// images sit at the top-left of their cell. `gap` pixels of `background` separate cells (and
/// surround nothing: there is no outer border).
pub fn grid(rows: &[Vec<Option<&Image>>], gap: u32, background: Vec3) -> Image {
    let ncols = rows.iter().map(|r| r.len()).max().unwrap_or(0);
    let mut col_w = vec![0u32; ncols];
    let mut row_h = vec![0u32; rows.len()];
    for (r, row) in rows.iter().enumerate() {
        for (c, cell) in row.iter().enumerate() {
            if let Some(img) = cell {
                col_w[c] = col_w[c].max(img.width);
                row_h[r] = row_h[r].max(img.height);
            }
        }
    }
    let sum_gaps = |n: usize| gap * (n.saturating_sub(1) as u32);
    let width = col_w.iter().sum::<u32>() + sum_gaps(ncols);
    let height = row_h.iter().sum::<u32>() + sum_gaps(rows.len());
    let mut out = Image::filled(width, height, background);
    let mut y0 = 0;
    for (r, row) in rows.iter().enumerate() {
        let mut x0 = 0;
        for (c, w) in col_w.iter().enumerate() {
            if let Some(Some(img)) = row.get(c) {
                blit(&mut out, img, x0, y0);
            }
            x0 += w + gap;
        }
        y0 += row_h[r] + gap;
    }
    out
}

/// Places images side by side, `gap` pixels of `background` apart, top-aligned.
pub fn hstack(images: &[&Image], gap: u32, background: Vec3) -> Image {
    grid(
        &[images.iter().map(|i| Some(*i)).collect()],
        gap,
        background,
    )
}

/// Copies `src` into `dst` with its top-left corner at (x0, y0), clipped to `dst`.
pub fn blit(dst: &mut Image, src: &Image, x0: u32, y0: u32) {
    for y in 0..src.height {
        let dy = y0 + y;
        if dy >= dst.height {
            break;
        }
        for x in 0..src.width {
            let dx = x0 + x;
            if dx >= dst.width {
                break;
            }
            dst.set(dx, dy, src.get(x, y));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh folder owned by one test, removed when it is dropped.
    fn test_dir(name: &str) -> tempfile::TempDir {
        tempfile::Builder::new()
            .prefix(&format!("grdf-image-{name}-"))
            .tempdir()
            .unwrap()
    }

    fn ramp(w: u32, h: u32) -> Image {
        Image::from_fn(w, h, |x, y| {
            Vec3::new(
                x as f32 * 0.37 + 0.001,
                y as f32 * 1.5e3,
                (x * y) as f32 * 1e-4 - 0.5,
            )
        })
    }

    #[test]
    fn get_set_mean() {
        let mut img = Image::new(3, 2);
        img.set(2, 1, Vec3::new(6.0, 12.0, -6.0));
        assert_eq!(img.get(2, 1), Vec3::new(6.0, 12.0, -6.0));
        assert_eq!(img.pixels[5], Vec3::new(6.0, 12.0, -6.0));
        assert_eq!(img.mean(), Vec3::new(1.0, 2.0, -1.0));
        assert_eq!(Image::new(0, 0).mean(), Vec3::ZERO);
        img.set(0, 0, Vec3::new(f32::NAN, 0.0, 0.0));
        assert_eq!(img.count_nonfinite(), 1);
    }

    #[test]
    #[should_panic]
    fn get_out_of_range_panics() {
        Image::new(2, 2).get(2, 0);
    }

    #[test]
    fn exr_round_trip_float_and_half() {
        let tmp = test_dir("exr");
        let dir = tmp.path();
        let img = ramp(37, 23);
        let p = dir.join("f32.exr");
        img.write_exr(&p, false).unwrap();
        let back = Image::read_exr(&p).unwrap();
        assert_eq!(back, img, "float EXR must round-trip exactly");

        let p = dir.join("f16.exr");
        img.write_exr(&p, true).unwrap();
        let back = Image::read_exr(&p).unwrap();
        assert_eq!((back.width, back.height), (37, 23));
        for (a, b) in back.pixels.iter().zip(&img.pixels) {
            for c in 0..3 {
                let (a, b) = (a[c], b[c]);
                assert!((a - b).abs() <= 1e-3 * b.abs() + 1e-4, "{a} vs {b}");
            }
        }
        // No temporary files left behind.
        let names: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap())
            .collect();
        assert_eq!(names.len(), 2);
    }

    #[test]
    fn exr_errors_name_the_file() {
        let tmp = test_dir("exr-err");
        let dir = tmp.path();
        let missing = dir.join("missing.exr");
        let e = Image::read_exr(&missing).unwrap_err();
        assert!(e.contains("missing.exr"), "{e}");
        let junk = dir.join("junk.exr");
        std::fs::write(&junk, b"this is not an exr file").unwrap();
        let e = Image::read_exr(&junk).unwrap_err();
        assert!(e.contains("junk.exr"), "{e}");
        let e = Image::new(0, 5)
            .write_exr(dir.join("empty.exr"), false)
            .unwrap_err();
        assert!(e.contains("empty.exr"), "{e}");
    }

    #[test]
    fn srgb_curve() {
        assert_eq!(linear_to_srgb8(0.0), 0);
        assert_eq!(linear_to_srgb8(1.0), 255);
        assert_eq!(linear_to_srgb8(2.0), 255);
        assert_eq!(linear_to_srgb8(-1.0), 0);
        assert_eq!(linear_to_srgb8(f32::NAN), 0);
        assert_eq!(linear_to_srgb8(f32::INFINITY), 255);
        // 18% grey encodes to about 118; 0.5 to 188.
        assert_eq!(linear_to_srgb8(0.18), 118);
        assert_eq!(linear_to_srgb8(0.5), 188);
        let img = Image::filled(1, 1, Vec3::splat(0.25));
        // +1 stop: 0.25 -> 0.5.
        assert_eq!(img.to_srgb8(1.0), vec![188, 188, 188]);
    }

    #[test]
    fn png_writes_a_valid_file() {
        let tmp = test_dir("png");
        let dir = tmp.path();
        let img = Image::from_fn(5, 3, |x, y| Vec3::new(x as f32 / 4.0, y as f32 / 2.0, 0.5));
        let p = dir.join("a.png");
        img.write_png(&p, 0.0).unwrap();
        let (w, h, rgb) = read_png_rgb8(&p).unwrap();
        assert_eq!((w, h), (5, 3));
        assert_eq!(rgb, img.to_srgb8(0.0));
        // Pixel (4, 0) is (1, 0, 0.5).
        assert_eq!(&rgb[12..15], &[255, 0, 188]);
        let e = write_png_rgb8(dir.join("bad.png"), 2, 2, &[0; 5]).unwrap_err();
        assert!(e.contains("bad.png"));
        assert_eq!(std::fs::read_dir(dir).unwrap().count(), 1);
    }

    #[test]
    fn grid_and_hstack() {
        let a = Image::filled(2, 2, Vec3::X);
        let b = Image::filled(3, 1, Vec3::Y);
        let s = hstack(&[&a, &b], 1, Vec3::Z);
        assert_eq!((s.width, s.height), (6, 2));
        assert_eq!(s.get(0, 0), Vec3::X);
        assert_eq!(s.get(2, 0), Vec3::Z);
        assert_eq!(s.get(3, 0), Vec3::Y);
        assert_eq!(s.get(3, 1), Vec3::Z);

        let g = grid(&[vec![Some(&a), None], vec![None, Some(&b)]], 2, Vec3::ZERO);
        assert_eq!((g.width, g.height), (2 + 2 + 3, 2 + 2 + 1));
        assert_eq!(g.get(1, 1), Vec3::X);
        assert_eq!(g.get(4, 4), Vec3::Y);
        assert_eq!(g.get(4, 0), Vec3::ZERO);
        assert_eq!(grid(&[], 3, Vec3::ZERO).pixels.len(), 0);
        assert_eq!(a.upscaled(3).width, 6);
    }
}

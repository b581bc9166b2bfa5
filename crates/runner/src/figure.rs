//! Labelled image figures as PNG: panels side by side with caption lines under each (the
//! paper's Figure A / B, "PT | BDPT at equal rays"), and grids of small images with row and
//! column labels (per-strategy (s,t) pyramids: rows by path length, columns by s).
//!
//! Every panel of a figure is tonemapped with the same exposure, so brightness is comparable.
//! A panel may carry an error map (an 8-bit image, e.g. the ꟻLIP map in magma), drawn in a
//! second row under its image; a panel without one (the reference) gets the colour scale there.
//! Text uses the embedded DejaVu Sans (see [`crate::plot::register_embedded_font`]).

use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::image::{Image, write_png_rgb8};
use crate::plot::{FONT, register_embedded_font};

/// An 8-bit sRGB image, 3 bytes per pixel, row 0 at the top.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rgb8Image {
    pub width: u32,
    pub height: u32,
    pub data: Vec<u8>,
}

impl Rgb8Image {
    /// Writes the image as PNG, atomically.
    pub fn write_png(&self, path: impl AsRef<Path>) -> Result<(), String> {
        write_png_rgb8(path, self.width, self.height, &self.data)
    }

    /// Pixel (x, y) as [r, g, b].
    pub fn get(&self, x: u32, y: u32) -> [u8; 3] {
        let i = (y as usize * self.width as usize + x as usize) * 3;
        [self.data[i], self.data[i + 1], self.data[i + 2]]
    }
}

/// The caption lines of a render's errors against a reference, as `grdf figure` and `grdf paper`
/// write them: `relMSE R`, `relMSE 0.1 % trimmed T`, `FLIP F, SSIM S`.
pub fn metric_caption_lines(rel_mse: f64, trimmed: f64, flip: f64, ssim: f64) -> Vec<String> {
    vec![
        format!("relMSE {rel_mse:.3e}"),
        format!("relMSE 0.1 % trimmed {trimmed:.3e}"),
        format!("FLIP {flip:.4}, SSIM {ssim:.4}"),
    ]
}

/// One panel of a side-by-side figure.
#[derive(Clone, Debug)]
pub struct Panel<'a> {
    pub image: &'a Image,
    /// Caption lines drawn under the image, e.g. `["path-tracing", "rays 1.2e7",
    /// "relMSE 0.0123"]`.
    pub caption: Vec<String>,
    /// An error map drawn under the image (same scale), above the caption.
    pub error_map: Option<&'a Rgb8Image>,
}

/// Layout and tonemapping of a figure.
#[derive(Clone, Debug, PartialEq)]
pub struct FigureStyle {
    /// Exposure in stops applied to every panel (0 = unchanged).
    pub exposure: f32,
    /// Pixels between panels and around the figure.
    pub gap: u32,
    /// Text height in pixels.
    pub font_px: u32,
    /// Integer nearest-neighbour enlargement of every image (≥ 1).
    pub scale: u32,
    /// Optional title line above everything.
    pub title: Option<String>,
    /// Background colour.
    pub background: [u8; 3],
    /// Colour of empty grid cells (a strategy that does not exist), distinct from black.
    pub empty_cell: [u8; 3],
}

impl Default for FigureStyle {
    fn default() -> Self {
        FigureStyle {
            exposure: 0.0,
            gap: 8,
            font_px: 18,
            scale: 1,
            title: None,
            background: [255, 255, 255],
            empty_cell: [225, 225, 225],
        }
    }
}

const TEXT: RGBColor = RGBColor(20, 20, 20);
const MAX_SIDE: u32 = 16384;

impl FigureStyle {
    fn line_h(&self) -> u32 {
        (self.font_px as f64 * 1.35).ceil() as u32
    }
    fn pad(&self) -> u32 {
        (self.font_px / 2).max(2)
    }
    fn title_h(&self) -> u32 {
        if self.title.is_some() {
            self.line_h() + self.gap
        } else {
            0
        }
    }
    /// The regular face (`FontDesc::style` would keep the regular glyphs, so the bold face is
    /// made with `FontDesc::new`).
    fn font(&self) -> FontDesc<'static> {
        (FONT, self.font_px as f64).into_font()
    }
    /// Width of `text` in pixels.
    fn text_w(&self, text: &str) -> Result<u32, String> {
        if text.is_empty() {
            return Ok(0);
        }
        self.font()
            .box_size(text)
            .map(|(w, _)| w)
            .map_err(|e| format!("measuring text {text:?}: {e}"))
    }
}

/// A canvas: background-filled RGB buffer plus text queued for drawing.
struct Canvas {
    width: u32,
    height: u32,
    data: Vec<u8>,
    texts: Vec<(String, (i32, i32), HPos, bool)>,
}

impl Canvas {
    fn new(width: u32, height: u32, bg: [u8; 3]) -> Result<Canvas, String> {
        if width == 0 || height == 0 || width > MAX_SIDE || height > MAX_SIDE {
            return Err(format!(
                "figure size {width}x{height} is outside 1x1 ..= {MAX_SIDE}x{MAX_SIDE}"
            ));
        }
        let n = width as usize * height as usize;
        Ok(Canvas {
            width,
            height,
            data: bg.iter().copied().cycle().take(n * 3).collect(),
            texts: Vec::new(),
        })
    }

    fn fill_rect(&mut self, x0: u32, y0: u32, w: u32, h: u32, c: [u8; 3]) {
        for y in y0..(y0 + h).min(self.height) {
            for x in x0..(x0 + w).min(self.width) {
                let i = (y as usize * self.width as usize + x as usize) * 3;
                self.data[i..i + 3].copy_from_slice(&c);
            }
        }
    }

    /// Copies tonemapped, upscaled `img` with its top-left at (x0, y0).
    fn blit(&mut self, img: &Image, x0: u32, y0: u32, style: &FigureStyle) {
        let rgb = Rgb8Image {
            width: img.width,
            height: img.height,
            data: img.to_srgb8(style.exposure),
        };
        self.blit_rgb8(&rgb, x0, y0, style);
    }

    /// Copies the 8-bit `img`, upscaled by the style's scale, with its top-left at (x0, y0).
    fn blit_rgb8(&mut self, img: &Rgb8Image, x0: u32, y0: u32, style: &FigureStyle) {
        let s = style.scale.max(1);
        for y in 0..img.height * s {
            let dy = y0 + y;
            if dy >= self.height {
                break;
            }
            for x in 0..img.width * s {
                let dx = x0 + x;
                if dx >= self.width {
                    break;
                }
                let di = (dy as usize * self.width as usize + dx as usize) * 3;
                self.data[di..di + 3].copy_from_slice(&img.get(x / s, y / s));
            }
        }
    }

    /// Queues a text line whose vertical centre is at `y`; `x` is its left edge, centre or
    /// right edge according to `h`.
    fn text(&mut self, text: &str, x: i32, y: i32, h: HPos, bold: bool) {
        if !text.is_empty() {
            self.texts.push((text.to_string(), (x, y), h, bold));
        }
    }

    /// The style's title line, centred at the top, if it has one.
    fn title(&mut self, style: &FigureStyle, width: u32) {
        if let Some(t) = &style.title {
            let y = style.gap + style.line_h() / 2;
            self.text(t, (width / 2) as i32, y as i32, HPos::Center, true);
        }
    }

    fn finish(mut self, style: &FigureStyle) -> Result<Rgb8Image, String> {
        register_embedded_font();
        {
            let root = BitMapBackend::with_buffer(&mut self.data, (self.width, self.height))
                .into_drawing_area();
            for (text, pos, h, bold) in &self.texts {
                let font = if *bold {
                    FontDesc::new(
                        FontFamily::Name(FONT),
                        style.font_px as f64,
                        FontStyle::Bold,
                    )
                } else {
                    style.font()
                };
                let ts = TextStyle::from(font)
                    .color(&TEXT)
                    .pos(Pos::new(*h, VPos::Center));
                root.draw_text(text, &ts, *pos)
                    .map_err(|e| format!("drawing text {text:?}: {e}"))?;
            }
            root.present().map_err(|e| format!("drawing figure: {e}"))?;
        }
        Ok(Rgb8Image {
            width: self.width,
            height: self.height,
            data: self.data,
        })
    }
}

/// Composes panels side by side with their captions underneath. Each column is as wide as its
/// (scaled) image or its widest caption line, whichever is larger; images are centred in their
/// column and top-aligned. Size: width = gap + Σ(column + gap), height = gap + title +
/// tallest image + maps + caption strip + gap, where maps = gap + the tallest error map when a
/// panel has one (else 0) and the caption strip is `pad + lines·line_h` with
/// line_h = ⌈1.35·font_px⌉ and pad = font_px/2 (see [`FigureStyle`]). In the map row, the first
/// panel without a map shows the colour scale of [`crate::flip::ErrorMap::to_magma_rgb8`].
pub fn side_by_side(panels: &[Panel<'_>], style: &FigureStyle) -> Result<Rgb8Image, String> {
    if panels.is_empty() {
        return Err("a figure needs at least one panel".to_string());
    }
    register_embedded_font();
    let s = style.scale.max(1);
    let (gap, pad, line_h) = (style.gap, style.pad(), style.line_h());
    let mut col_w = Vec::with_capacity(panels.len());
    for p in panels {
        let mut w = (p.image.width * s).max(p.error_map.map_or(0, |m| m.width * s));
        for line in &p.caption {
            w = w.max(style.text_w(line)? + 2 * pad);
        }
        col_w.push(w);
    }
    let img_h = panels.iter().map(|p| p.image.height * s).max().unwrap_or(0);
    let map_h = panels
        .iter()
        .filter_map(|p| p.error_map.map(|m| m.height * s))
        .max();
    let maps_h = map_h.map_or(0, |h| gap + h);
    let lines = panels.iter().map(|p| p.caption.len()).max().unwrap_or(0) as u32;
    let caption_h = if lines > 0 { pad + lines * line_h } else { 0 };
    let mut width = gap + col_w.iter().map(|w| w + gap).sum::<u32>();
    if let Some(t) = &style.title {
        width = width.max(style.text_w(t)? + 2 * gap);
    }
    let title_h = style.title_h();
    let height = gap + title_h + img_h + maps_h + caption_h + gap;
    let mut canvas = Canvas::new(width, height, style.background)?;
    canvas.title(style, width);
    let mut x0 = gap;
    let top = gap + title_h;
    let mut scale_drawn = false;
    for (p, &w) in panels.iter().zip(&col_w) {
        let iw = p.image.width * s;
        canvas.blit(p.image, x0 + (w - iw) / 2, top, style);
        if let Some(mh) = map_h {
            let my = top + img_h + gap;
            match p.error_map {
                Some(m) => canvas.blit_rgb8(m, x0 + (w - m.width * s) / 2, my, style),
                None if !scale_drawn => {
                    scale_drawn = true;
                    colour_scale(
                        &mut canvas,
                        x0 + pad,
                        my,
                        w.saturating_sub(2 * pad),
                        mh,
                        style,
                    );
                }
                None => {}
            }
        }
        let cx = (x0 + w / 2) as i32;
        for (k, line) in p.caption.iter().enumerate() {
            let cy = top + img_h + maps_h + pad + k as u32 * line_h + line_h / 2;
            canvas.text(line, cx, cy as i32, HPos::Center, false);
        }
        x0 += w + gap;
    }
    canvas.finish(style)
}

/// The magma scale of ꟻLIP error maps as a horizontal bar, labelled, in a `w`×`h` box.
fn colour_scale(canvas: &mut Canvas, x0: u32, y0: u32, w: u32, h: u32, style: &FigureStyle) {
    let line_h = style.line_h();
    let bar_h = (h / 6).clamp(4, line_h);
    let bar_y = y0 + h / 2 - bar_h / 2;
    if w < 2 {
        return;
    }
    let ramp = crate::flip::ErrorMap {
        width: w,
        height: 1,
        values: (0..w).map(|x| x as f32 / (w - 1) as f32).collect(),
    }
    .to_magma_rgb8();
    for x in 0..w {
        canvas.fill_rect(
            x0 + x,
            bar_y,
            1,
            bar_h,
            [
                ramp[3 * x as usize],
                ramp[3 * x as usize + 1],
                ramp[3 * x as usize + 2],
            ],
        );
    }
    let cx = (x0 + w / 2) as i32;
    canvas.text(
        "FLIP error",
        cx,
        bar_y as i32 - (line_h / 2) as i32,
        HPos::Center,
        false,
    );
    let ty = (bar_y + bar_h + line_h / 2) as i32;
    canvas.text("0", x0 as i32, ty, HPos::Left, false);
    canvas.text("1", (x0 + w) as i32, ty, HPos::Right, false);
}

/// [`side_by_side`], written as PNG atomically; returns the figure's size.
pub fn write_side_by_side(
    path: impl AsRef<Path>,
    panels: &[Panel<'_>],
    style: &FigureStyle,
) -> Result<(u32, u32), String> {
    let path = path.as_ref();
    let fig = side_by_side(panels, style).map_err(|e| format!("{}: {e}", path.display()))?;
    fig.write_png(path)?;
    Ok((fig.width, fig.height))
}

/// A grid of images with row labels on the left and column labels on top; `cells[r][c]` is
/// row r, column c, and `None` (or a missing entry) is drawn as an empty cell in
/// `style.empty_cell`. All cells have one size (the largest scaled image), widened to fit the
/// column labels; images sit centred in their cell. `row_labels` / `col_labels` may be shorter
/// than the grid (missing labels are blank).
pub fn label_grid(
    cells: &[Vec<Option<&Image>>],
    row_labels: &[String],
    col_labels: &[String],
    style: &FigureStyle,
) -> Result<Rgb8Image, String> {
    let nrows = cells.len().max(row_labels.len());
    let ncols = cells
        .iter()
        .map(|r| r.len())
        .max()
        .unwrap_or(0)
        .max(col_labels.len());
    if nrows == 0 || ncols == 0 {
        return Err("a label grid needs at least one row and one column".to_string());
    }
    register_embedded_font();
    let s = style.scale.max(1);
    let (gap, pad, line_h) = (style.gap, style.pad(), style.line_h());
    let images = cells.iter().flatten().flatten();
    let mut cell_w = images.clone().map(|i| i.width * s).max().unwrap_or(0);
    let cell_h = images.map(|i| i.height * s).max().unwrap_or(0).max(line_h);
    for l in col_labels {
        cell_w = cell_w.max(style.text_w(l)? + 2 * pad);
    }
    let mut label_w = 0;
    for l in row_labels {
        label_w = label_w.max(style.text_w(l)?);
    }
    let label_col = if label_w > 0 { label_w + pad + gap } else { 0 };
    let label_row = if col_labels.iter().any(|l| !l.is_empty()) {
        line_h + pad
    } else {
        0
    };
    let title_h = style.title_h();
    let mut width = gap + label_col + ncols as u32 * (cell_w + gap);
    if let Some(t) = &style.title {
        width = width.max(style.text_w(t)? + 2 * gap);
    }
    let height = gap + title_h + label_row + nrows as u32 * (cell_h + gap);
    let mut canvas = Canvas::new(width, height, style.background)?;
    canvas.title(style, width);
    let x_of = |c: usize| gap + label_col + c as u32 * (cell_w + gap);
    let y_of = |r: usize| gap + title_h + label_row + r as u32 * (cell_h + gap);
    for (c, l) in col_labels.iter().enumerate() {
        let cx = (x_of(c) + cell_w / 2) as i32;
        canvas.text(
            l,
            cx,
            (gap + title_h + line_h / 2) as i32,
            HPos::Center,
            false,
        );
    }
    for r in 0..nrows {
        if let Some(l) = row_labels.get(r) {
            let cy = (y_of(r) + cell_h / 2) as i32;
            canvas.text(l, (gap + label_w) as i32, cy, HPos::Right, false);
        }
        for c in 0..ncols {
            let (x, y) = (x_of(c), y_of(r));
            match cells.get(r).and_then(|row| row.get(c)).copied().flatten() {
                Some(img) => {
                    let (iw, ih) = (img.width * s, img.height * s);
                    if iw < cell_w || ih < cell_h {
                        canvas.fill_rect(x, y, cell_w, cell_h, style.empty_cell);
                    }
                    canvas.blit(img, x + (cell_w - iw) / 2, y + (cell_h - ih) / 2, style);
                }
                None => canvas.fill_rect(x, y, cell_w, cell_h, style.empty_cell),
            }
        }
    }
    canvas.finish(style)
}

/// [`label_grid`], written as PNG atomically; returns the figure's size.
pub fn write_label_grid(
    path: impl AsRef<Path>,
    cells: &[Vec<Option<&Image>>],
    row_labels: &[String],
    col_labels: &[String],
    style: &FigureStyle,
) -> Result<(u32, u32), String> {
    let path = path.as_ref();
    let fig = label_grid(cells, row_labels, col_labels, style)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    fig.write_png(path)?;
    Ok((fig.width, fig.height))
}

/// The side-by-side figure of renders (`grdf figure`): each of `images` (an OpenEXR file and
/// an optional label, default its file stem) captioned with its label, what its JSON sidecar
/// says (scheme, spp, rays) and, with `reference_path`, its errors against it (relMSE, trimmed
/// relMSE, HDR-ꟻLIP, SSIM), with the reference as the last panel; `error_maps` draws each
/// render's HDR-ꟻLIP error map under it. Exposure: `exposure` stops, or the reference's (else
/// the first image's) median luminance mapped to 0.18. Writes the PNG `out`; returns its size
/// and the exposure.
pub fn figure_of_renders(
    images: &[(std::path::PathBuf, Option<String>)],
    reference_path: Option<&Path>,
    error_maps: bool,
    out: &Path,
    title: Option<String>,
    exposure: Option<f32>,
) -> Result<(u32, u32, f32), String> {
    let inputs = images.iter().map(|(p, _)| p.clone());
    let _inputs = crate::inputs::guard(inputs.chain(reference_path.map(Path::to_path_buf)), [out])?;
    let reference = match reference_path {
        Some(p) => Some(Image::read_exr(p)?),
        None => None,
    };
    let prepared = match (&reference, reference_path) {
        (Some(r), Some(p)) => {
            Some(crate::metrics::Reference::new(r).map_err(|e| format!("{}: {e}", p.display()))?)
        }
        _ => None,
    };
    let mut loaded = Vec::new();
    let mut maps = Vec::new();
    for (path, label) in images {
        let img = Image::read_exr(path)?;
        let mut caption = vec![label.clone().unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default()
        })];
        caption.extend(sidecar_lines(path));
        if let Some(r) = &prepared {
            let m = crate::metrics::compute_against(&img, r)
                .map_err(|e| format!("{}: {e}", path.display()))?;
            caption.extend(metric_caption_lines(
                m.rel_mse,
                m.rel_mse_trimmed,
                m.flip,
                m.ssim,
            ));
            if error_maps {
                let map = r
                    .flip
                    .as_ref()
                    .ok_or_else(|| {
                        format!(
                            "--error-maps: the reference {} is black, so HDR-ꟻLIP has no exposure range",
                            reference_path.map(|p| p.display().to_string()).unwrap_or_default()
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
    let exposure = exposure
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
        title,
        ..Default::default()
    };
    let (w, h) = write_side_by_side(out, &panels, &style)?;
    Ok((w, h, exposure))
}

/// Caption lines from a render's JSON sidecar beside its EXR (none if it has none).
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::read_png_rgb8;
    use glam::Vec3;

    /// A fresh folder owned by one test, removed when it is dropped.
    fn test_dir(name: &str) -> tempfile::TempDir {
        tempfile::Builder::new()
            .prefix(&format!("grdf-figure-{name}-"))
            .tempdir()
            .unwrap()
    }

    /// A noisy-looking test image: a gradient with a bright square.
    fn test_image(w: u32, h: u32, noise: f32) -> Image {
        Image::from_fn(w, h, |x, y| {
            let hash =
                ((x.wrapping_mul(73_856_093) ^ y.wrapping_mul(19_349_663)) % 1000) as f32 / 1000.0;
            let base = Vec3::new(0.6, 0.45, 0.3) * (y as f32 / h as f32);
            let light = if x > w / 3 && x < 2 * w / 3 && y < h / 5 {
                Vec3::splat(4.0)
            } else {
                Vec3::ZERO
            };
            base + light + Vec3::splat(noise * (hash - 0.5))
        })
    }

    fn caption(lines: &[&str]) -> Vec<String> {
        lines.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn side_by_side_has_the_expected_size() {
        let tmp = test_dir("sbs");
        let dir = tmp.path();
        let a = test_image(200, 150, 0.6);
        let b = test_image(200, 150, 0.2);
        let style = FigureStyle::default();
        let panels = [
            Panel {
                image: &a,
                caption: caption(&["path-tracing", "rays 1.2e7", "relMSE 0.0123"]),
                error_map: None,
            },
            Panel {
                image: &b,
                caption: caption(&["bdpt-balance", "rays 1.2e7", "relMSE 0.0031"]),
                error_map: None,
            },
        ];
        let p = dir.join("fig.png");
        let (w, h) = write_side_by_side(&p, &panels, &style).unwrap();
        // Captions are narrower than 200 px, so columns are the image width.
        let line_h = (18.0f64 * 1.35).ceil() as u32;
        assert_eq!(w, 8 + (200 + 8) * 2);
        assert_eq!(h, 8 + 150 + (9 + 3 * line_h) + 8);
        let (pw, ph, rgb) = read_png_rgb8(&p).unwrap();
        assert_eq!((pw, ph), (w, h));
        // The first image's top-left pixel is at (gap, gap), tonemapped.
        let i = (8 * w as usize + 8) * 3;
        assert_eq!(&rgb[i..i + 3], &a.to_srgb8(0.0)[0..3]);
        // Caption text was drawn: dark pixels in the caption strip.
        let dark = (158..h - 8)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                let i = (y as usize * w as usize + x as usize) * 3;
                rgb[i] < 100
            })
            .count();
        assert!(dark > 200, "{dark}");
        if let Ok(out) = std::env::var("GRDF_TEST_OUTPUT") {
            let style = FigureStyle {
                title: Some("Test A: PT | BDPT at equal rays".into()),
                ..FigureStyle::default()
            };
            write_side_by_side(Path::new(&out).join("figure.png"), &panels, &style).unwrap();
        }
    }

    #[test]
    fn error_maps_go_under_their_images_and_the_scale_under_the_reference() {
        let a = test_image(40, 30, 0.5);
        let r = test_image(40, 30, 0.0);
        // A 40x30 map: left half no error (magma 0), right half the largest (magma 1).
        let map = crate::flip::ErrorMap {
            width: 40,
            height: 30,
            values: (0..40 * 30)
                .map(|i| if i % 40 < 20 { 0.0 } else { 1.0 })
                .collect(),
        };
        let map = Rgb8Image {
            width: 40,
            height: 30,
            data: map.to_magma_rgb8(),
        };
        let style = FigureStyle::default();
        let panels = [
            Panel {
                image: &a,
                caption: caption(&["x"]),
                error_map: Some(&map),
            },
            Panel {
                image: &r,
                caption: caption(&["reference"]),
                error_map: None,
            },
        ];
        let with = side_by_side(&panels, &style).unwrap();
        let without = side_by_side(
            &[
                Panel {
                    error_map: None,
                    ..panels[0].clone()
                },
                panels[1].clone(),
            ],
            &style,
        )
        .unwrap();
        // One more row: gap + the map's height; same width (the captions set the columns).
        assert_eq!(with.width, without.width);
        assert_eq!(with.height, without.height + 8 + 30);
        // The first column is as wide as the widest of image, map and captions: 40 here, so
        // the map's top-left is at (8, 8 + 30 + 8).
        let (x0, y0) = (8, 8 + 30 + 8);
        assert_eq!(with.get(x0 + 5, y0 + 5), [0, 0, 4]); // magma(0)
        assert_eq!(with.get(x0 + 30, y0 + 5), [252, 253, 191]); // magma(1)
        // The reference's column holds the colour scale: magma's dark and light ends on one row.
        let row: Vec<[u8; 3]> = (8 + 40 + 8..with.width - 8)
            .map(|x| with.get(x, y0 + 15))
            .collect();
        assert!(
            row.contains(&[0, 0, 4]) && row.contains(&[252, 253, 191]),
            "{row:?}"
        );
    }

    #[test]
    fn wide_captions_widen_columns_and_title_fits() {
        let a = test_image(20, 10, 0.0);
        let style = FigureStyle {
            scale: 2,
            title: Some("a rather long title for a tiny figure".into()),
            ..FigureStyle::default()
        };
        let fig = side_by_side(
            &[Panel {
                image: &a,
                caption: caption(&["a caption much wider than forty pixels"]),
                error_map: None,
            }],
            &style,
        )
        .unwrap();
        assert!(fig.width > 8 + 40 + 8 + 100, "{}", fig.width);
        assert!(side_by_side(&[], &style).is_err());
        // Empty images and no captions still work.
        let empty = Image::new(0, 0);
        let fig = side_by_side(
            &[Panel {
                image: &empty,
                caption: vec![],
                error_map: None,
            }],
            &FigureStyle::default(),
        )
        .unwrap();
        assert_eq!((fig.width, fig.height), (16, 16));
    }

    #[test]
    fn label_grid_pyramid() {
        let tmp = test_dir("grid");
        let dir = tmp.path();
        // Rows by path length n = 2..4, columns s = 0..=n (a triangle).
        let imgs: Vec<Vec<Image>> = (2..=4)
            .map(|n| {
                (0..=n)
                    .map(|s| test_image(48, 36, 0.1 * s as f32))
                    .collect()
            })
            .collect();
        let cells: Vec<Vec<Option<&Image>>> = imgs
            .iter()
            .map(|row| row.iter().map(Some).collect())
            .collect();
        let rows: Vec<String> = (2..=4).map(|n| format!("length {n}")).collect();
        let cols: Vec<String> = (0..=4).map(|s| format!("s={s}")).collect();
        let style = FigureStyle {
            scale: 2,
            ..FigureStyle::default()
        };
        let p = dir.join("grid.png");
        let (w, h) = write_label_grid(&p, &cells, &rows, &cols, &style).unwrap();
        let (pw, ph, _) = read_png_rgb8(&p).unwrap();
        assert_eq!((pw, ph), (w, h));
        let fig = label_grid(&cells, &rows, &cols, &style).unwrap();
        // Cells are 96 x 72; rows 3, columns 5.
        assert!(w > 8 + 5 * (96 + 8) && w < 8 + 5 * (96 + 8) + 150, "{w}");
        let line_h = (18.0f64 * 1.35).ceil() as u32;
        assert_eq!(h, 8 + line_h + 9 + 3 * (72 + 8));
        // The missing (row 0, column 4) cell is drawn in the empty colour.
        let x = w - 8 - 96 / 2;
        let y = 8 + line_h + 9 + 72 / 2;
        assert_eq!(fig.get(x, y), style.empty_cell);
        if let Ok(out) = std::env::var("GRDF_TEST_OUTPUT") {
            fig.write_png(Path::new(&out).join("grid.png")).unwrap();
        }
        assert!(label_grid(&[], &[], &[], &style).is_err());
    }
}

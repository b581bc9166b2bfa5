//! Noise-versus-work plots: log-log axes, one coloured line with markers per series, vertical
//! confidence-interval bars and a legend, written as SVG and PNG.
//!
//! Text uses DejaVu Sans compiled into the binary ([`register_embedded_font`]); no system font
//! is needed. Degenerate input never panics: points that cannot be drawn on log axes (zero,
//! negative or non-finite x or y) are skipped and counted in the [`PlotReport`], an empty series
//! still gets a legend entry, and a plot with no drawable point at all shows empty axes marked
//! "no data".

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use serde::{Deserialize, Serialize};

use crate::atomic::write_atomic_bytes;
use crate::image::write_png_rgb8;
use crate::stats::ConfidenceInterval;

/// The font family name under which the embedded DejaVu Sans is registered.
pub const FONT: &str = "sans-serif";

static FONT_ONCE: Once = Once::new();

/// Registers DejaVu Sans (regular and bold) with plotters as "sans-serif". Idempotent; every
/// drawing function here calls it.
pub fn register_embedded_font() {
    FONT_ONCE.call_once(|| {
        // The bytes are a valid TTF shipped by the `dejavu` crate; failure would be a build bug.
        if plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_err()
            || plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold()).is_err()
        {
            panic!("the embedded DejaVu Sans font failed to load");
        }
    });
}

/// One point of a curve with its confidence interval on y.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlotPoint {
    pub x: f64,
    pub y: f64,
    pub y_lo: f64,
    pub y_hi: f64,
}

impl PlotPoint {
    /// A point without an error bar.
    pub fn new(x: f64, y: f64) -> PlotPoint {
        PlotPoint {
            x,
            y,
            y_lo: y,
            y_hi: y,
        }
    }

    /// A point at the interval's mean with the interval as error bar.
    pub fn with_ci(x: f64, ci: &ConfidenceInterval) -> PlotPoint {
        PlotPoint {
            x,
            y: ci.mean,
            y_lo: ci.lo,
            y_hi: ci.hi,
        }
    }
}

/// One curve.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Series {
    pub label: String,
    pub points: Vec<PlotPoint>,
}

/// A log-log plot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Plot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// Size in pixels (SVG user units); text scales with it. Default 900 × 600.
    pub width: u32,
    pub height: u32,
}

/// What was drawn.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlotReport {
    /// Points drawn.
    pub drawn: usize,
    /// Points skipped because x or y is zero, negative or non-finite.
    pub skipped: usize,
    /// Series with no drawable point.
    pub empty_series: usize,
}

/// Tableau 10 colours.
const PALETTE: [(u8, u8, u8); 10] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
];

fn color(i: usize) -> RGBColor {
    let (r, g, b) = PALETTE[i % PALETTE.len()];
    RGBColor(r, g, b)
}

/// Marker outline (pixel offsets around the centre) for series `i`: circle, square, triangle,
/// diamond, inverted triangle.
fn marker(i: usize, r: f64) -> Vec<(i32, i32)> {
    let poly = |pts: &[(f64, f64)]| -> Vec<(i32, i32)> {
        pts.iter()
            .map(|&(x, y)| ((x * r).round() as i32, (y * r).round() as i32))
            .collect()
    };
    match (i / PALETTE.len() + i) % 5 {
        0 => (0..16)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 16.0;
                ((a.cos() * r).round() as i32, (a.sin() * r).round() as i32)
            })
            .collect(),
        1 => poly(&[(-0.85, -0.85), (0.85, -0.85), (0.85, 0.85), (-0.85, 0.85)]),
        2 => poly(&[(0.0, -1.15), (1.05, 0.75), (-1.05, 0.75)]),
        3 => poly(&[(0.0, -1.2), (1.2, 0.0), (0.0, 1.2), (-1.2, 0.0)]),
        _ => poly(&[(0.0, 1.15), (1.05, -0.75), (-1.05, -0.75)]),
    }
}

impl Plot {
    /// An empty 900 × 600 plot.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Plot {
        Plot {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            width: 900,
            height: 600,
        }
    }

    /// Adds a series (builder style).
    pub fn with_series(mut self, label: impl Into<String>, points: Vec<PlotPoint>) -> Plot {
        self.series.push(Series {
            label: label.into(),
            points,
        });
        self
    }

    /// Renders to an SVG document.
    pub fn to_svg(&self) -> Result<(String, PlotReport), String> {
        self.check_size()?;
        register_embedded_font();
        let mut svg = String::new();
        let report = {
            let root =
                SVGBackend::with_string(&mut svg, (self.width, self.height)).into_drawing_area();
            let report = self.draw(&root)?;
            root.present().map_err(|e| format!("drawing plot: {e}"))?;
            report
        };
        Ok((svg, report))
    }

    /// Renders to 8-bit RGB pixels (`width * height * 3` bytes, row 0 at the top).
    pub fn to_rgb8(&self) -> Result<(Vec<u8>, PlotReport), String> {
        self.check_size()?;
        register_embedded_font();
        let mut buf = vec![255u8; self.width as usize * self.height as usize * 3];
        let report = {
            let root =
                BitMapBackend::with_buffer(&mut buf, (self.width, self.height)).into_drawing_area();
            let report = self.draw(&root)?;
            root.present().map_err(|e| format!("drawing plot: {e}"))?;
            report
        };
        Ok((buf, report))
    }

    /// Writes the plot as SVG, atomically.
    pub fn write_svg(&self, path: impl AsRef<Path>) -> Result<PlotReport, String> {
        let path = path.as_ref();
        let (svg, report) = self
            .to_svg()
            .map_err(|e| format!("{}: {e}", path.display()))?;
        write_atomic_bytes(path, svg.as_bytes())?;
        Ok(report)
    }

    /// Writes the plot as PNG, atomically.
    pub fn write_png(&self, path: impl AsRef<Path>) -> Result<PlotReport, String> {
        let path = path.as_ref();
        let (rgb, report) = self
            .to_rgb8()
            .map_err(|e| format!("{}: {e}", path.display()))?;
        write_png_rgb8(path, self.width, self.height, &rgb)?;
        Ok(report)
    }

    fn check_size(&self) -> Result<(), String> {
        if self.width < 200 || self.height < 150 || self.width > 16384 || self.height > 16384 {
            return Err(format!(
                "plot size {}x{} is outside 200x150 ..= 16384x16384",
                self.width, self.height
            ));
        }
        Ok(())
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<PlotReport, String> {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("drawing plot: {e}");
        let s = (self.width as f64 / 900.0).min(self.height as f64 / 600.0);
        let px = |v: f64| (v * s).round().max(1.0) as i32;
        root.fill(&WHITE).map_err(err)?;

        // Valid points per series, sorted by x.
        let mut report = PlotReport::default();
        let valid: Vec<Vec<PlotPoint>> = self
            .series
            .iter()
            .map(|series| {
                let mut v: Vec<PlotPoint> = series
                    .points
                    .iter()
                    .filter(|p| p.x.is_finite() && p.x > 0.0 && p.y.is_finite() && p.y > 0.0)
                    .copied()
                    .collect();
                report.skipped += series.points.len() - v.len();
                report.drawn += v.len();
                if v.is_empty() {
                    report.empty_series += 1;
                }
                v.sort_by(|a, b| a.x.total_cmp(&b.x));
                v
            })
            .collect();

        let mut xs = Vec::new();
        let mut ys = Vec::new();
        for p in valid.iter().flatten() {
            xs.push(p.x);
            ys.push(p.y);
            for b in [p.y_lo, p.y_hi] {
                if b.is_finite() && b > 0.0 {
                    ys.push(b);
                }
            }
        }
        let (x0, x1) = log_range(&xs);
        let (y0, y1) = log_range(&ys);
        let (xb, xl) = log_ticks(x0, x1);
        let (yb, yl) = log_ticks(y0, y1);
        let (xb_c, yb_c) = (xb.clone(), yb.clone());

        // Not `.style(Bold)`: that keeps the regular face's glyphs.
        let title_font = FontDesc::new(FontFamily::Name(FONT), px(24.0) as f64, FontStyle::Bold);
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, title_font)
            .margin(px(18.0))
            .x_label_area_size(px(60.0))
            .y_label_area_size(px(90.0))
            .build_cartesian_2d(
                (x0..x1)
                    .log_scale()
                    .with_key_points(xb)
                    .with_light_points(xl),
                (y0..y1)
                    .log_scale()
                    .with_key_points(yb)
                    .with_light_points(yl),
            )
            .map_err(err)?;
        // One notation per axis: powers of ten as soon as one label needs them.
        let sci = |ticks: &[f64]| ticks.iter().any(|v| needs_power_notation(*v));
        let (x_sci, y_sci) = (sci(&xb_c), sci(&yb_c));
        let x_fmt = move |v: &f64| format_tick_as(*v, x_sci);
        let y_fmt = move |v: &f64| format_tick_as(*v, y_sci);
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .label_style((FONT, px(16.0)))
            .axis_desc_style((FONT, px(19.0)))
            .bold_line_style(RGBColor(200, 200, 200).stroke_width(1))
            .light_line_style(RGBColor(236, 236, 236).stroke_width(1))
            .axis_style(BLACK.stroke_width(1))
            .draw()
            .map_err(err)?;

        if report.drawn == 0 {
            let pos = (
                (x0 * x1).sqrt(), // the geometric middle of a log axis
                (y0 * y1).sqrt(),
            );
            let style = TextStyle::from((FONT, px(28.0)).into_font())
                .color(&RGBColor(150, 150, 150))
                .pos(plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Center,
                    plotters::style::text_anchor::VPos::Center,
                ));
            chart
                .draw_series(std::iter::once(Text::new("no data", pos, style)))
                .map_err(err)?;
        }

        let line_w = px(2.0) as u32;
        let r = 5.0 * s;
        for (i, (series, pts)) in self.series.iter().zip(&valid).enumerate() {
            let c = color(i);
            let shape = marker(i, r);
            // Error bars first, so that lines and markers are drawn over them.
            let bar_style = c.mix(0.8).stroke_width(px(1.5) as u32);
            let cap = px(4.0);
            // (x, lo, hi, cap at lo, cap at hi); a bound off the axis gets no cap.
            let bars: Vec<(f64, f64, f64, bool, bool)> = pts
                .iter()
                .filter(|p| !p.y_lo.is_nan() && !p.y_hi.is_nan() && p.y_lo != p.y_hi)
                .filter_map(|p| {
                    let (lo, hi) = if p.y_lo <= p.y_hi {
                        (p.y_lo, p.y_hi)
                    } else {
                        (p.y_hi, p.y_lo)
                    };
                    // A lower bound at or below zero runs to the bottom of the axis.
                    let (lo, lo_cap) = if lo > 0.0 {
                        (lo.max(y0), lo >= y0)
                    } else {
                        (y0, false)
                    };
                    let (hi, hi_cap) = if hi.is_finite() {
                        (hi.min(y1), hi <= y1)
                    } else {
                        (y1, false)
                    };
                    (lo < hi).then_some((p.x, lo, hi, lo_cap, hi_cap))
                })
                .collect();
            chart
                .draw_series(
                    bars.iter()
                        .map(|b| PathElement::new(vec![(b.0, b.1), (b.0, b.2)], bar_style)),
                )
                .map_err(err)?;
            chart
                .draw_series(bars.iter().flat_map(|&(x, lo, hi, lo_cap, hi_cap)| {
                    [(lo, lo_cap), (hi, hi_cap)]
                        .into_iter()
                        .filter(|c| c.1)
                        .map(move |(y, _)| {
                            EmptyElement::at((x, y))
                                + PathElement::new(vec![(-cap, 0), (cap, 0)], bar_style)
                        })
                }))
                .map_err(err)?;

            let line_style = c.stroke_width(line_w);
            let label = if pts.is_empty() {
                format!("{} (no data)", series.label)
            } else {
                series.label.clone()
            };
            let legend_shape = shape.clone();
            let lw = px(12.0);
            chart
                .draw_series(LineSeries::new(pts.iter().map(|p| (p.x, p.y)), line_style))
                .map_err(err)?
                .label(label)
                .legend(move |(x, y)| {
                    EmptyElement::at((x + lw, y))
                        + PathElement::new(vec![(-lw, 0), (lw, 0)], line_style)
                        + Polygon::new(legend_shape.clone(), c.filled())
                });
            chart
                .draw_series(pts.iter().map(|p| {
                    EmptyElement::at((p.x, p.y))
                        + Polygon::new(shape.clone(), c.filled())
                        + PathElement::new(
                            shape
                                .iter()
                                .chain(shape.first())
                                .copied()
                                .collect::<Vec<_>>(),
                            WHITE.stroke_width(1),
                        )
                }))
                .map_err(err)?;
        }

        if !self.series.is_empty() {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .margin(px(10.0))
                .legend_area_size(px(34.0))
                .label_font((FONT, px(16.0)))
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(160, 160, 160))
                .draw()
                .map_err(err)?;
        }
        Ok(report)
    }
}

/// The log-axis range covering `vals` (all positive and finite), padded by 4 % of the span in
/// log space each side; a single value gets a factor 2 either side; none gives [1, 10].
fn log_range(vals: &[f64]) -> (f64, f64) {
    let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !(lo.is_finite() && hi.is_finite()) {
        return (1.0, 10.0);
    }
    let (l, h) = (lo.log10(), hi.log10());
    let span = h - l;
    if span < 1e-9 {
        return (lo / 2.0, hi * 2.0);
    }
    let pad = 0.04 * span;
    (10f64.powf(l - pad), 10f64.powf(h + pad))
}

/// Tick values for a log axis over [lo, hi]: (labelled, grid-only). Decades when the range
/// holds at least two of them; otherwise 1-2-5 or 1…9 multiples; otherwise evenly spaced
/// "nice" values, so that even a narrow range gets labels.
fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let inside = |v: f64| v >= lo * (1.0 - 1e-12) && v <= hi * (1.0 + 1e-12);
    let e0 = lo.log10().floor() as i32;
    let e1 = hi.log10().ceil() as i32;
    let mults = |ms: &[f64]| -> Vec<f64> {
        (e0..=e1)
            .flat_map(|e| ms.iter().map(move |m| m * 10f64.powi(e)))
            .filter(|v| inside(*v))
            .collect()
    };
    let all: Vec<f64> = mults(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]);
    let decades = mults(&[1.0]);
    if decades.len() >= 2 {
        let step = decades.len().div_ceil(9);
        let bold: Vec<f64> = decades.iter().copied().step_by(step).collect();
        let light = if decades.len() <= 7 { all } else { decades };
        return (bold, light);
    }
    let one_two_five = mults(&[1.0, 2.0, 5.0]);
    if one_two_five.len() >= 3 {
        return (one_two_five, all);
    }
    if all.len() >= 3 {
        return (all.clone(), all);
    }
    // Narrow range: linear nice steps.
    let raw = (hi - lo) / 4.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut v = (lo / step).ceil() * step;
    let mut bold = Vec::new();
    while v <= hi && bold.len() < 20 {
        bold.push(v);
        v += step;
    }
    (bold.clone(), bold)
}

/// Decimal exponent of `v`, robust to rounding at exact powers of ten.
fn exponent(v: f64) -> i32 {
    let e = v.abs().log10().floor() as i32;
    if v.abs() / 10f64.powi(e) >= 9.999_999 {
        e + 1
    } else {
        e
    }
}

/// Whether `v` is outside the range written as a plain decimal (0.001 to 99999).
fn needs_power_notation(v: f64) -> bool {
    v != 0.0 && v.is_finite() && !(-3..=4).contains(&exponent(v))
}

/// Formats a tick value: plain decimals between 0.001 and 99999, otherwise `10⁷` or `2×10⁷`.
pub fn format_tick(v: f64) -> String {
    format_tick_as(v, needs_power_notation(v))
}

/// Formats a tick value as a plain decimal or (`power`) as `10⁷` / `2×10⁷`.
pub fn format_tick_as(v: f64, power: bool) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let e = exponent(v);
    if !power {
        let prec = (3 - e).max(0) as usize + 1;
        let s = format!("{v:.prec$}");
        return if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        };
    }
    let m = v / 10f64.powi(e);
    let exp = superscript(e);
    if (m - 1.0).abs() < 1e-6 {
        format!("10{exp}")
    } else {
        let ms = format!("{m:.2}");
        let ms = ms.trim_end_matches('0').trim_end_matches('.');
        format!("{ms}×10{exp}")
    }
}

fn superscript(e: i32) -> String {
    e.to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            '0' => '⁰',
            '1' => '¹',
            '2' => '²',
            '3' => '³',
            '4' => '⁴',
            '5' => '⁵',
            '6' => '⁶',
            '7' => '⁷',
            '8' => '⁸',
            _ => '⁹',
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::read_png_rgb8;

    /// A fresh folder owned by one test, removed when it is dropped.
    fn test_dir(name: &str) -> tempfile::TempDir {
        tempfile::Builder::new()
            .prefix(&format!("grdf-plot-{name}-"))
            .tempdir()
            .unwrap()
    }

    /// relMSE ∝ 1/rays with noise, two schemes.
    pub(crate) fn example_plot() -> Plot {
        let curve = |k: f64| -> Vec<PlotPoint> {
            (0..6)
                .map(|i| {
                    let x = 1e6 * 4f64.powi(i);
                    let y = k * 1e5 / x;
                    PlotPoint {
                        x,
                        y,
                        y_lo: y * 0.8,
                        y_hi: y * 1.25,
                    }
                })
                .collect()
        };
        Plot::new(
            "Cornell box: relative MSE versus work",
            "total rays",
            "relative MSE",
        )
        .with_series("path-tracing", curve(1.0))
        .with_series("bdpt-balance", curve(0.4))
        .with_series("uniform & <friends>", curve(0.6))
    }

    #[test]
    fn writes_svg_and_png_with_legend() {
        let tmp = test_dir("basic");
        let dir = tmp.path();
        let plot = example_plot();
        let r = plot.write_svg(dir.join("p.svg")).unwrap();
        assert_eq!(
            r,
            PlotReport {
                drawn: 18,
                skipped: 0,
                empty_series: 0
            }
        );
        let svg = std::fs::read_to_string(dir.join("p.svg")).unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..80.min(svg.len())]);
        for text in [
            "path-tracing",
            "bdpt-balance",
            "total rays",
            "relative MSE",
            "10⁷",
        ] {
            assert!(svg.contains(text), "SVG lacks {text}");
        }
        assert!(
            svg.contains("&lt;friends&gt;"),
            "special characters are escaped"
        );

        plot.write_png(dir.join("p.png")).unwrap();
        let (w, h, rgb) = read_png_rgb8(dir.join("p.png")).unwrap();
        assert_eq!((w, h), (900, 600));
        // Something other than white was drawn, including the series colours.
        let blue = rgb.chunks_exact(3).filter(|c| c == &[31, 119, 180]).count();
        assert!(blue > 100, "{blue}");
        assert_eq!(std::fs::read_dir(dir).unwrap().count(), 2);
        if let Ok(out) = std::env::var("GRDF_TEST_OUTPUT") {
            plot.write_png(Path::new(&out).join("plot.png")).unwrap();
            plot.write_svg(Path::new(&out).join("plot.svg")).unwrap();
        }
    }

    #[test]
    fn degenerate_input_does_not_panic() {
        let tmp = test_dir("degenerate");
        let dir = tmp.path();
        let p = |x, y| PlotPoint::new(x, y);
        let plot = Plot::new("degenerate", "x", "y")
            .with_series("single", vec![p(5.0, 3.0)])
            .with_series(
                "bad",
                vec![
                    p(0.0, 1.0),
                    p(-1.0, 1.0),
                    p(1.0, 0.0),
                    p(f64::NAN, 1.0),
                    p(1.0, f64::INFINITY),
                ],
            )
            .with_series("empty", vec![])
            .with_series(
                "wide ci",
                vec![PlotPoint {
                    x: 6.0,
                    y: 2.0,
                    y_lo: -1.0,
                    y_hi: f64::INFINITY,
                }],
            );
        let r = plot.write_svg(dir.join("d.svg")).unwrap();
        assert_eq!(
            r,
            PlotReport {
                drawn: 2,
                skipped: 5,
                empty_series: 2
            }
        );
        plot.write_png(dir.join("d.png")).unwrap();
        if let Ok(out) = std::env::var("GRDF_TEST_OUTPUT") {
            plot.write_png(Path::new(&out).join("degenerate.png"))
                .unwrap();
        }
        assert!(
            std::fs::read_to_string(dir.join("d.svg"))
                .unwrap()
                .contains("empty (no data)")
        );

        // Nothing drawable at all, and no series at all.
        let none = Plot::new("nothing", "x", "y").with_series("zeros", vec![p(0.0, 0.0)]);
        let (svg, r) = none.to_svg().unwrap();
        assert!(svg.contains("no data"));
        assert_eq!((r.drawn, r.skipped, r.empty_series), (0, 1, 1));
        none.to_rgb8().unwrap();
        Plot::new("no series", "x", "y").to_rgb8().unwrap();

        // Narrow range (within one decade) and a huge one.
        let narrow = Plot::new("narrow", "x", "y").with_series(
            "a",
            vec![p(1.10e6, 0.0123), p(1.15e6, 0.0125), p(1.3e6, 0.0119)],
        );
        let (svg, _) = narrow.to_svg().unwrap();
        assert!(svg.contains("0.012"), "narrow y range gets labels");
        let huge =
            Plot::new("huge", "x", "y").with_series("a", vec![p(1e-30, 1e-20), p(1e30, 1e20)]);
        huge.to_svg().unwrap();
        huge.to_rgb8().unwrap();

        let mut tiny = example_plot();
        tiny.width = 10;
        assert!(tiny.to_svg().is_err());
    }

    #[test]
    fn tick_format_and_positions() {
        assert_eq!(format_tick(1e7), "10⁷");
        assert_eq!(format_tick(2e7), "2×10⁷");
        assert_eq!(format_tick(2.5e-5), "2.5×10⁻⁵");
        assert_eq!(format_tick(0.001), "0.001");
        assert_eq!(format_tick(0.0125), "0.0125");
        assert_eq!(format_tick(1000.0), "1000");
        assert_eq!(format_tick(1.0), "1");
        assert_eq!(format_tick(1e5), "10⁵");
        assert_eq!(format_tick_as(0.01, true), "10⁻²");
        assert_eq!(format_tick_as(0.0123, true), "1.23×10⁻²");
        assert_eq!(format_tick_as(1.2e-7, false), "0.00000012");
        let (bold, _) = log_ticks(0.9e6, 1.1e8);
        assert_eq!(bold, vec![1e6, 1e7, 1e8]);
        let (bold, _) = log_ticks(1.5, 8.0);
        assert_eq!(bold, vec![2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
        let (bold, _) = log_ticks(1.09e6, 1.31e6);
        assert!(bold.len() >= 2, "{bold:?}");
        assert!(bold.iter().all(|v| (1.09e6..=1.31e6).contains(v)));
    }
}

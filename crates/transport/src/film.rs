//! The film: per-pixel sums of camera-side estimates (box filter: a sample lands in its own
//! pixel with weight 1) and of light-tracing splats, both in f64, and optional per-strategy
//! sums. The pixel value is `(pixel sum + splat sum) / passes`.

use crate::strategy::Strategy;
use glam::Vec3;
use radiometry::Spectrum;
use std::collections::BTreeMap;

#[derive(Clone, Debug)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<[f64; 3]>,
    pub splats: Vec<[f64; 3]>,
}

#[inline]
pub fn add(acc: &mut [f64; 3], v: Spectrum) {
    acc[0] += v.x as f64;
    acc[1] += v.y as f64;
    acc[2] += v.z as f64;
}

impl Film {
    pub fn new(width: u32, height: u32) -> Self {
        let n = (width * height) as usize;
        Film {
            width,
            height,
            pixels: vec![[0.0; 3]; n],
            splats: vec![[0.0; 3]; n],
        }
    }

    /// Pixel index of a raster position, clamped into the image.
    #[inline]
    pub fn index(&self, x: f32, y: f32) -> usize {
        let px = (x as u32).min(self.width - 1);
        let py = (y as u32).min(self.height - 1);
        (py * self.width + px) as usize
    }

    /// The image after `passes` samples per pixel, linear RGB, row 0 at the top.
    pub fn image(&self, passes: u32) -> Vec<Vec3> {
        let k = 1.0 / passes.max(1) as f64;
        self.pixels
            .iter()
            .zip(&self.splats)
            .map(|(p, s)| {
                Vec3::new(
                    ((p[0] + s[0]) * k) as f32,
                    ((p[1] + s[1]) * k) as f32,
                    ((p[2] + s[2]) * k) as f32,
                )
            })
            .collect()
    }
}

/// Per-strategy sums: for each (s,t) the weighted and the unweighted contributions.
#[derive(Clone, Debug)]
pub struct StrategyFilm {
    pub max_segments: usize,
    pub width: u32,
    pub height: u32,
    pub weighted: BTreeMap<Strategy, Vec<[f64; 3]>>,
    pub unweighted: BTreeMap<Strategy, Vec<[f64; 3]>>,
}

impl StrategyFilm {
    /// Every strategy with s + t − 1 ≤ `max_segments` path segments (t ≥ 1, s + t ≥ 2).
    pub fn new(width: u32, height: u32, max_segments: usize) -> Self {
        let n = (width * height) as usize;
        let mut weighted = BTreeMap::new();
        for len in 1..=max_segments {
            for s in 0..=len {
                let t = len + 1 - s;
                weighted.insert(Strategy { s, t }, vec![[0.0; 3]; n]);
            }
        }
        let unweighted = weighted.clone();
        StrategyFilm {
            max_segments,
            width,
            height,
            weighted,
            unweighted,
        }
    }
}

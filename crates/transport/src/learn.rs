//! Schemes that learn: what a learning weight scheme declares ([`Learning`]) and the per-pixel
//! statistics the renderer keeps for it.
//!
//! Two kinds of statistic, each grouped by path length (segments) L ≤ `max_len` and strategy s
//! (t = L + 1 − s):
//!
//! - **Moments** ([`PixelMoments`]), gathered in a *pilot phase* (a share of the budget): per
//!   pixel and strategy the count, sum and sum of squares of the strategy's *unweighted*
//!   per-pass estimate of the pixel (luminance; light tracing's summed over the splats a pass
//!   puts into the pixel). After the pilot the scheme turns them into per-pixel factors
//!   ([`Learned`], [`crate::WeightScheme::learn`]) and is asked for raw weights with the
//!   path's pixel and length as context ([`crate::WeightScheme::raw_weights_learned`]); paths
//!   longer than `max_len` get the context `None`.
//! - **Optimal-MIS sums** ([`OptimalSums`]) over the whole render: per pixel and length the
//!   matrix A and vector b of Kondapaneni et al.'s direct estimator
//!   ([`crate::schemes::Optimal`] has the derivation), from which the scheme computes the
//!   pixel's estimate of that length ([`crate::WeightScheme::direct_estimate`]).
//!
//! Memory (stated, bounded): moments take 16 B per strategy per pixel, `max_len(max_len+3)/2`
//! strategies, plus 8 B per strategy per pixel for the pass being gathered and 4 B for the
//! learned factors; optimal sums `8 · Σ_{L ≤ max_len} (L(L+1)/2 + 4L)` B per pixel. With the
//! default `max_len` 6: 756 B and 1.1 KiB a pixel, 50 MB and 73 MB for a 256² image; at the
//! largest `max_len`, 8: 1.2 KiB and 2.1 KiB a pixel, 80 MB and 138 MB.
//!
//! Static schemes declare nothing ([`crate::WeightScheme::learning`] is `None`) and pay nothing:
//! the estimator checks a flag once per sample.

use radiometry::Spectrum;

/// The longest `max_len` a learning scheme may ask for.
pub const MAX_LEARN_LEN: usize = 8;

/// What a learning scheme asks of the renderer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Learning {
    /// Longest path, in segments, with per-pixel statistics (1 ..= [`MAX_LEARN_LEN`]).
    pub max_len: usize,
    /// Share of the budget spent in the pilot phase unless the user says otherwise (0: no
    /// pilot).
    pub default_pilot: f64,
    /// Whether the pilot's samples (weighted as with context `None`) stay in the image.
    pub pilot_in_image: bool,
    /// Gather [`PixelMoments`] in the pilot.
    pub moments: bool,
    /// Gather [`OptimalSums`] over the whole render, and let the scheme's direct estimate
    /// replace the weighted sum for paths of up to `max_len` segments.
    pub optimal_sums: bool,
}

/// Index of strategy (s, t = L + 1 − s), s ∈ 0..=L, among the strategies of lengths 1..=max_len.
#[inline]
pub fn strategy_index(len: usize, s: usize) -> usize {
    (len - 1) * (len + 2) / 2 + s
}

/// Strategies of lengths 1..=max_len.
#[inline]
pub fn strategy_count(max_len: usize) -> usize {
    max_len * (max_len + 3) / 2
}

/// Per pixel and strategy: pilot passes' count, sum and sum of squares of the unweighted
/// estimate (luminance).
#[derive(Clone, Debug)]
pub struct PixelMoments {
    pub width: u32,
    pub height: u32,
    pub max_len: usize,
    /// Passes gathered (the count of every pixel's every strategy: a pass with no path of a
    /// strategy counts a zero estimate).
    pub passes: u32,
    /// `[pixel][strategy] = (sum, sum of squares)`.
    pub sums: Vec<[f64; 2]>,
}

impl PixelMoments {
    pub fn new(width: u32, height: u32, max_len: usize) -> Self {
        let n = width as usize * height as usize * strategy_count(max_len);
        PixelMoments {
            width,
            height,
            max_len,
            passes: 0,
            sums: vec![[0.0; 2]; n],
        }
    }

    /// The sums of one pixel (all strategies, [`strategy_index`] order).
    #[inline]
    pub fn pixel(&self, pixel: usize) -> &[[f64; 2]] {
        let k = strategy_count(self.max_len);
        &self.sums[pixel * k..(pixel + 1) * k]
    }
}

/// Per-pixel factors a scheme learned from its pilot: `factors[pixel][strategy]`.
#[derive(Clone, Debug)]
pub struct Learned {
    pub width: u32,
    pub height: u32,
    pub max_len: usize,
    pub factors: Vec<f32>,
}

impl Learned {
    /// Factors all equal to 1 (which makes the variance-aware heuristic the balance heuristic).
    pub fn ones(width: u32, height: u32, max_len: usize) -> Self {
        let n = width as usize * height as usize * strategy_count(max_len);
        Learned {
            width,
            height,
            max_len,
            factors: vec![1.0; n],
        }
    }

    /// The pixel a film position lies in (clamped into the image).
    #[inline]
    pub fn pixel_of(&self, r: glam::Vec2) -> usize {
        let x = (r.x as usize).min(self.width as usize - 1);
        let y = (r.y as usize).min(self.height as usize - 1);
        y * self.width as usize + x
    }

    /// The factors of one pixel, all lengths ([`strategy_index`] order), to be written.
    #[inline]
    pub fn pixel_mut(&mut self, pixel: usize) -> &mut [f32] {
        let k = strategy_count(self.max_len);
        &mut self.factors[pixel * k..(pixel + 1) * k]
    }

    /// The factors of strategies s = 0..=len of paths of `len` segments through `pixel`, or
    /// `None` for paths longer than `max_len`.
    #[inline]
    pub fn factors(&self, pixel: usize, len: usize) -> Option<&[f32]> {
        if len == 0 || len > self.max_len {
            return None;
        }
        let base = pixel * strategy_count(self.max_len) + strategy_index(len, 0);
        Some(&self.factors[base..base + len + 1])
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.factors.len() * 4
    }
}

/// One sample of optimal-MIS statistics: a path of `len` segments formed by strategy
/// (s, len + 1 − s), t ≥ 2, with `v[i] = p_i / Σ_k p_k` over the strategies i = 0..len of the
/// scheme that have t ≥ 2 (zero where i cannot sample the path) and its unweighted estimate
/// `value` (zero where the path carries nothing: blocked, back-facing, not on an emitter).
#[derive(Clone, Copy, Debug)]
pub struct OptimalRecord {
    pub len: usize,
    pub s: usize,
    /// `Σ_k p_k / p_s`.
    pub sum_rel: f64,
    pub v: [f64; MAX_LEARN_LEN],
    pub value: Spectrum,
}

/// Per pixel and length L ≤ max_len: the sums Σ v vᵀ (A, symmetric, packed), Σ value·v/Σr
/// (b, RGB) and the number of samples each strategy formed. See [`crate::schemes::Optimal`].
#[derive(Clone, Debug)]
pub struct OptimalSums {
    pub width: u32,
    pub height: u32,
    pub max_len: usize,
    /// f64s per pixel.
    stride: usize,
    pub sums: Vec<f64>,
}

/// Offset of length `len`'s block within a pixel's sums (m = len strategies with t ≥ 2: the
/// packed upper triangle of A, m(m+1)/2, then b, 3m, then the formed counts, m).
#[inline]
fn block_offset(len: usize) -> usize {
    (1..len).map(block_size).sum()
}

#[inline]
fn block_size(m: usize) -> usize {
    m * (m + 1) / 2 + 4 * m
}

/// One length's sums of one pixel.
pub struct OptimalBlock<'a> {
    /// Strategies (t ≥ 2): s = 0..m.
    pub m: usize,
    /// Packed upper triangle of A, row by row: (0,0), (0,1), …, (0,m−1), (1,1), ….
    pub a: &'a [f64],
    /// b, `[i][channel]` flattened.
    pub b: &'a [f64],
    /// Samples in which strategy i formed a path of this length.
    pub formed: &'a [f64],
}

/// Index of A_ik (i ≤ k) in the packed upper triangle of an m × m matrix.
#[inline]
pub fn packed(m: usize, i: usize, k: usize) -> usize {
    debug_assert!(i <= k && k < m);
    i * m - i * (i + 1) / 2 + k
}

impl OptimalSums {
    pub fn new(width: u32, height: u32, max_len: usize) -> Self {
        let stride = block_offset(max_len + 1);
        OptimalSums {
            width,
            height,
            max_len,
            stride,
            sums: vec![0.0; width as usize * height as usize * stride],
        }
    }

    /// f64s per pixel.
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// Adds one sample's record to a pixel's sums (`pixel_sums`: that pixel's `stride()` values).
    #[inline]
    pub fn add(pixel_sums: &mut [f64], r: &OptimalRecord) {
        let m = r.len;
        let block = &mut pixel_sums[block_offset(m)..block_offset(m) + block_size(m)];
        let (a, rest) = block.split_at_mut(m * (m + 1) / 2);
        let (b, formed) = rest.split_at_mut(3 * m);
        for i in 0..m {
            if r.v[i] == 0.0 {
                continue;
            }
            for k in i..m {
                a[packed(m, i, k)] += r.v[i] * r.v[k];
            }
            let g = r.v[i] / r.sum_rel;
            b[3 * i] += r.value.x as f64 * g;
            b[3 * i + 1] += r.value.y as f64 * g;
            b[3 * i + 2] += r.value.z as f64 * g;
        }
        formed[r.s] += 1.0;
    }

    /// The sums of `pixel` for paths of `len` segments.
    pub fn block(&self, pixel: usize, len: usize) -> OptimalBlock<'_> {
        let m = len;
        let base = pixel * self.stride + block_offset(len);
        let block = &self.sums[base..base + block_size(m)];
        let (a, rest) = block.split_at(m * (m + 1) / 2);
        let (b, formed) = rest.split_at(3 * m);
        OptimalBlock { m, a, b, formed }
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.sums.len() * 8
    }
}

//! Deterministic random numbers for a pixel sample. Every number a sample uses is a function of
//! (seed, pixel, sample index, stream, dimension) only, so an image depends on the seed and not
//! on the thread count or the order in which pixels are rendered.
//!
//! Two kinds: `Sobol` (Owen-scrambled Sobol points, Burley 2020, through `sobol_burley`: the
//! pixel position and the first bounces are stratified across a pixel's samples, each 4-D set
//! padded from the first four Sobol dimensions with a scramble of its own) and
//! `Independent` (a hashed PCG stream: independent samples, as statistical tests need). Each
//! sample has three streams (eye subpath, light subpath, next-event light points), so that
//! their dimensions do not shift into each other when a subpath's length changes. Dimensions
//! past the Sobol table continue with hashed independent numbers.

use glam::Vec2;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SamplerKind {
    Sobol,
    Independent,
}

impl std::str::FromStr for SamplerKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "sobol" => Ok(SamplerKind::Sobol),
            "independent" => Ok(SamplerKind::Independent),
            _ => Err(format!(
                "unknown sampler `{s}` (expected `sobol` or `independent`)"
            )),
        }
    }
}

impl std::fmt::Display for SamplerKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            SamplerKind::Sobol => "sobol",
            SamplerKind::Independent => "independent",
        })
    }
}

/// Which subpath a stream feeds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stream {
    Eye = 0,
    Light = 1,
    /// Light points for next-event estimation, three numbers per eye vertex.
    NextEvent = 2,
}

/// Four-dimensional Sobol sets per stream (the camera sample and the first bounce, where
/// stratification matters most) before the stream continues with hashed independent numbers
/// (each Sobol set costs about 300 instructions).
const SOBOL_SETS_PER_STREAM: u32 = 2;

#[inline]
pub fn mix64(mut x: u64) -> u64 {
    // splitmix64 finaliser
    x ^= x >> 30;
    x = x.wrapping_mul(0xbf58476d1ce4e5b9);
    x ^= x >> 27;
    x = x.wrapping_mul(0x94d049bb133111eb);
    x ^ (x >> 31)
}

/// The random numbers of one stream of one pixel sample. Sobol numbers are computed four
/// dimensions at a time (`sobol_burley::sample_4d`) and handed out one by one.
#[derive(Clone, Debug)]
pub struct SampleStream {
    kind: SamplerKind,
    sobol_seed: u32,
    sobol_index: u32,
    set: u32,
    set_base: u32,
    buf: [f32; 4],
    used: usize,
    rng: u64,
}

impl SampleStream {
    pub fn new(kind: SamplerKind, seed: u64, pixel: u32, index: u32, stream: Stream) -> Self {
        let pix = mix64(seed ^ mix64(pixel as u64 + 1));
        // Sobol supports 2^16 samples per sequence: later blocks use independent scrambles.
        let block = (index >> 16) as u64;
        let sobol_seed = mix64(pix ^ mix64(block + 0x5bd1e995)) as u32;
        let rng = mix64(pix ^ mix64(((index as u64) << 2) | stream as u64) ^ 0x9e3779b97f4a7c15);
        SampleStream {
            kind,
            sobol_seed,
            sobol_index: index & 0xffff,
            set: 0,
            set_base: stream as u32 * SOBOL_SETS_PER_STREAM,
            buf: [0.0; 4],
            used: 4,
            rng,
        }
    }

    #[inline]
    fn next_independent(&mut self) -> f32 {
        // A hashed counter; 24 random bits → [0, 1).
        self.rng = self.rng.wrapping_add(0x9e3779b97f4a7c15);
        (mix64(self.rng) >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
    }

    #[inline]
    pub fn next_1d(&mut self) -> f32 {
        if self.used == 4 {
            if self.kind == SamplerKind::Sobol && self.set < SOBOL_SETS_PER_STREAM {
                // Burley's padding: every 4-D set is the first four Sobol dimensions (whose
                // first two form a (0,2)-sequence, stratified in 2-D), scrambled and shuffled
                // with a seed of its own, so sets are decorrelated. Higher Sobol dimensions
                // are stratified only one at a time.
                let set_seed =
                    mix64(self.sobol_seed as u64 ^ (((self.set_base + self.set) as u64 + 1) << 32));
                self.buf = sobol_burley::sample_4d(self.sobol_index, 0, set_seed as u32);
            } else {
                for i in 0..4 {
                    self.buf[i] = self.next_independent();
                }
            }
            self.set += 1;
            self.used = 0;
        }
        let x = self.buf[self.used];
        self.used += 1;
        x
    }

    #[inline]
    pub fn next_2d(&mut self) -> Vec2 {
        let x = self.next_1d();
        let y = self.next_1d();
        Vec2::new(x, y)
    }

    /// Skips to the start of the next four-dimensional set, so that the numbers of each
    /// bounce come from one stratified 4-D set.
    #[inline]
    pub fn align(&mut self) {
        self.used = 4;
    }
}

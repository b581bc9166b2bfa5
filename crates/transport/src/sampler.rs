//! Deterministic random numbers for a pixel sample. Every number a sample uses is a function of
//! (seed, pixel, sample index, stream, dimension) only, so an image depends on the seed and not
//! on the thread count or the order in which pixels are rendered.
//!
//! Two kinds: `Sobol`, padded Owen-scrambled Sobol points (Burley 2020, "Practical Hash-based
//! Owen Scrambling"; pbrt-v4's `PaddedSobolSampler`): every 2-D pair of dimensions of every set
//! of every stream is the (0,2)-sequence of Sobol dimensions 0 and 1, with its own
//! nested-uniform shuffle of the sample index and its own Owen scramble, so that every pair a
//! bounce uses is stratified over a pixel's samples and different pairs are decorrelated; and
//! `Independent` (a hashed PCG stream: independent samples, as statistical tests need). Each
//! sample has three streams (eye subpath, light subpath, next-event light points), so that
//! their dimensions do not shift into each other when a subpath's length changes. Numbers are
//! handed out in four-dimensional sets (two pairs); a bounce takes its numbers from one set
//! ([`SampleStream::align`]).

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

#[inline]
pub fn mix64(mut x: u64) -> u64 {
    // splitmix64 finaliser
    x ^= x >> 30;
    x = x.wrapping_mul(0xbf58476d1ce4e5b9);
    x ^= x >> 27;
    x = x.wrapping_mul(0x94d049bb133111eb);
    x ^ (x >> 31)
}

/// A 32-bit hash (Wellons' lowbias32), for per-dimension seeds.
#[inline]
fn hash32(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846ca68b);
    x ^ (x >> 16)
}

/// Laine–Karras-style permutation with Vegdahl's constants: every bit of the result depends
/// only on the same and lower bits of `x`, so on bit-reversed numbers it is an Owen scramble.
#[inline]
fn lk_permutation(mut x: u32, seed: u32) -> u32 {
    x ^= x.wrapping_mul(0x3d20adea);
    x = x.wrapping_add(seed);
    x = x.wrapping_mul((seed >> 16) | 1);
    x ^= x.wrapping_mul(0x05526c56);
    x ^= x.wrapping_mul(0x53a22864);
    x
}

/// The generator matrix of Sobol dimension 1 (Pascal's triangle mod 2), bit-reversed, as byte
/// tables: dimension 1 of index `i`, bit-reversed, is the XOR of `SOBOL1_REV[k][byte k of i]`.
const SOBOL1_REV: [[u32; 256]; 4] = sobol1_tables();

const fn sobol1_tables() -> [[u32; 256]; 4] {
    let mut v = [0u32; 32];
    v[0] = 1 << 31;
    let mut k = 1;
    while k < 32 {
        v[k] = v[k - 1] ^ (v[k - 1] >> 1);
        k += 1;
    }
    let mut t = [[0u32; 256]; 4];
    let mut byte = 0;
    while byte < 4 {
        let mut b = 0;
        while b < 256 {
            let mut x = 0u32;
            let mut bit = 0;
            while bit < 8 {
                if b & (1 << bit) != 0 {
                    x ^= v[byte * 8 + bit];
                }
                bit += 1;
            }
            t[byte][b] = x.reverse_bits();
            b += 1;
        }
        byte += 1;
    }
    t
}

/// Sobol dimension 1 of index `i`, bit-reversed.
#[inline]
fn sobol1_rev(i: u32) -> u32 {
    SOBOL1_REV[0][(i & 0xff) as usize]
        ^ SOBOL1_REV[1][((i >> 8) & 0xff) as usize]
        ^ SOBOL1_REV[2][((i >> 16) & 0xff) as usize]
        ^ SOBOL1_REV[3][(i >> 24) as usize]
}

/// 32 random bits → [0, 1) (the top 24, so that the result is never rounded up to 1).
#[inline]
fn to_unit(x: u32) -> f32 {
    (x >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
}

/// Point `index` of the Owen-scrambled (0,2)-sequence (Sobol dimensions 0 and 1), with the
/// sample order shuffled by `seed` (a nested uniform scramble of the index, as Burley's): the
/// first 2^k points of any seed form a (0,k,2)-net. `index_rev` is `index.reverse_bits()`.
///
/// Owen scrambling of a value is `rev(P(rev(x)))` with `P` a Laine–Karras permutation; Sobol
/// dimension 0 is `rev(index)`; the reversals that cancel are left out.
#[inline]
pub fn sobol_pair(index_rev: u32, seed: u32) -> [f32; 2] {
    // Three decorrelated seeds from one (an odd-multiplier LCG step, then hashed by P itself).
    let s0 = hash32(seed);
    let s1 = s0.wrapping_mul(0x2c1b3c6d).wrapping_add(0x297a2d39);
    let s2 = s1.wrapping_mul(0x2c1b3c6d).wrapping_add(0x297a2d39);
    let i = lk_permutation(index_rev, s0).reverse_bits();
    let x = lk_permutation(i, s1).reverse_bits();
    let y = lk_permutation(sobol1_rev(i), s2).reverse_bits();
    [to_unit(x), to_unit(y)]
}

/// The four numbers of a set: pair a with seed `h as u32`, then pair b with `(h >> 32) as u32`.
#[inline]
pub fn sobol_set(index_rev: u32, h: u64) -> [f32; 4] {
    let a = sobol_pair(index_rev, h as u32);
    let b = sobol_pair(index_rev, (h >> 32) as u32);
    [a[0], a[1], b[0], b[1]]
}

/// The random numbers of one stream of one pixel sample, handed out one by one from
/// four-dimensional sets.
#[derive(Clone, Debug)]
pub struct SampleStream {
    kind: SamplerKind,
    /// Sobol: seed of this pixel and stream, from which every set's scrambles derive.
    sobol_seed: u64,
    /// The sample index, bit-reversed.
    sobol_index_rev: u32,
    set: u32,
    buf: [f32; 4],
    used: usize,
    rng: u64,
}

impl SampleStream {
    pub fn new(kind: SamplerKind, seed: u64, pixel: u32, index: u32, stream: Stream) -> Self {
        let pix = mix64(seed ^ mix64(pixel as u64 + 1));
        let sobol_seed = mix64(pix ^ mix64(stream as u64 + 0x5bd1e995));
        let rng = mix64(pix ^ mix64(((index as u64) << 2) | stream as u64) ^ 0x9e3779b97f4a7c15);
        SampleStream {
            kind,
            sobol_seed,
            sobol_index_rev: index.reverse_bits(),
            set: 0,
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
            self.next_set();
        }
        let x = self.buf[self.used];
        self.used += 1;
        x
    }

    /// Fills the buffer with the next four-dimensional set. Out of line, so that the numbers
    /// handed out from the buffer cost a load, not the set-up of this.
    #[inline(never)]
    fn next_set(&mut self) {
        match self.kind {
            SamplerKind::Sobol => {
                // Padding: each pair of the set has a seed of its own.
                let h = mix64(self.sobol_seed ^ ((self.set as u64 + 1) << 32));
                self.buf = sobol_set(self.sobol_index_rev, h);
            }
            SamplerKind::Independent => {
                for i in 0..4 {
                    self.buf[i] = self.next_independent();
                }
            }
        }
        self.set += 1;
        self.used = 0;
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

//! Deterministic random numbers for a pixel sample. Every number a sample uses is a function of
//! (seed, pixel, sample index, stream, dimension) only, so an image depends on the seed and not
//! on the thread count or the order in which pixels are rendered.
//!
//! Three kinds: `Sobol`, padded Owen-scrambled Sobol points (Burley 2020, "Practical Hash-based
//! Owen Scrambling"; pbrt-v4's `PaddedSobolSampler`): every 2-D pair of dimensions of every set
//! of every stream is the (0,2)-sequence of Sobol dimensions 0 and 1, with its own
//! nested-uniform shuffle of the sample index and its own Owen scramble, so that every pair a
//! bounce uses is stratified over a pixel's samples and different pairs are decorrelated;
//! `ZSobol`, the same pairs drawn from one global sequence over the image in Z (Morton) order
//! (Ahmed & Wonka 2020, "Screen-space blue-noise diffusion of Monte Carlo sampling error via
//! hierarchical ordering of pixels"; pbrt-v4's `ZSobolSampler`, [`ZOrder`]): each pixel's
//! samples are still a stratified net in every pair, and neighbouring pixels' samples together
//! form the next larger net, so that the error is spread as blue noise over the image; and
//! `Independent` (a hashed PCG stream: independent samples, as statistical tests need). Each
//! sample has three streams (eye subpath, light subpath, next-event light points), so that
//! their dimensions do not shift into each other when a subpath's length changes. Numbers are
//! handed out in four-dimensional sets (two pairs); a bounce takes its numbers from one set
//! ([`SampleStream::align`]).

use glam::Vec2;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SamplerKind {
    Sobol,
    ZSobol,
    Independent,
}

impl std::str::FromStr for SamplerKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "sobol" => Ok(SamplerKind::Sobol),
            "zsobol" => Ok(SamplerKind::ZSobol),
            "independent" => Ok(SamplerKind::Independent),
            _ => Err(format!(
                "unknown sampler `{s}` (expected `sobol`, `zsobol` or `independent`)"
            )),
        }
    }
}

impl std::fmt::Display for SamplerKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            SamplerKind::Sobol => "sobol",
            SamplerKind::ZSobol => "zsobol",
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
/// Bit-reversed, index bit `k` contributes `(1 + x)^k`, whose bit `j` is set where `j` is a
/// subset of `k` (Lucas): result bit `j` is the parity of the index bits at the supersets of
/// `j`.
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

/// Sobol dimension 1 of a 64-bit index, bit-reversed (32 bits of it). Index bit `k + 32`
/// contributes what bit `k` does (the subsets of `k + 32` below 32 are those of `k`; pbrt's
/// 52-column matrices continue Pascal's rule so), hence one 32-bit product of both halves.
#[inline]
fn sobol1_rev64(i: u64) -> u32 {
    sobol1_rev(i as u32 ^ (i >> 32) as u32)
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
    let [s0, s1, s2] = pair_seeds(seed);
    let i = lk_permutation(index_rev, s0).reverse_bits();
    let x = lk_permutation(i, s1).reverse_bits();
    let y = lk_permutation(sobol1_rev(i), s2).reverse_bits();
    [to_unit(x), to_unit(y)]
}

/// The three seeds of a pair (the index shuffle's and the two scrambles'): decorrelated from
/// one by an odd-multiplier LCG step each, then hashed by the Laine–Karras permutation itself.
#[inline(always)]
fn pair_seeds(seed: u32) -> [u32; 3] {
    let s0 = hash32(seed);
    let s1 = s0.wrapping_mul(0x2c1b3c6d).wrapping_add(0x297a2d39);
    [s0, s1, s1.wrapping_mul(0x2c1b3c6d).wrapping_add(0x297a2d39)]
}

/// The four numbers of a set: pair a with seed `h as u32`, then pair b with `(h >> 32) as u32`.
#[inline]
pub fn sobol_set(index_rev: u32, h: u64) -> [f32; 4] {
    let a = sobol_pair(index_rev, h as u32);
    let b = sobol_pair(index_rev, (h >> 32) as u32);
    [a[0], a[1], b[0], b[1]]
}

/// Two sets of one index ([`sobol_set`] of `h[0]` and of `h[1]`), their eight numbers
/// computed lane by lane so that the compiler can take all four pairs at once in vector
/// registers (the same operations as [`sobol_pair`]'s, so the same bits).
#[inline]
pub fn sobol_sets2(index_rev: u32, h: [u64; 2]) -> [[f32; 4]; 2] {
    let seeds = [
        h[0] as u32,
        (h[0] >> 32) as u32,
        h[1] as u32,
        (h[1] >> 32) as u32,
    ];
    let mut s = [[0u32; 2]; 4];
    let mut v = [0u32; 8];
    for k in 0..4 {
        let [s0, s1, s2] = pair_seeds(seeds[k]);
        s[k] = [s1, s2];
        v[2 * k] = lk_permutation(index_rev, s0).reverse_bits();
    }
    for k in 0..4 {
        v[2 * k + 1] = sobol1_rev(v[2 * k]);
    }
    let mut out = [0.0f32; 8];
    for m in 0..8 {
        out[m] = to_unit(lk_permutation(v[m], s[m / 2][m % 2]).reverse_bits());
    }
    [
        [out[0], out[1], out[2], out[3]],
        [out[4], out[5], out[6], out[7]],
    ]
}

/// [`sobol_set`] of `S` hashes in `L` lanes (with `S = 2`, [`sobol_sets2`]): lane `l` gets the
/// sets of index `index_rev` with hashes `h[j][l]`, number `k` of set `j` in `out[4j + k][l]`
/// (`out` holds at least `4S` rows); written stage by stage over the lanes, so that the
/// compiler takes them in vector registers (the same operations, so the same bits; for
/// [`crate::wavefront`] and [`crate::walk_lanes`]).
#[inline(always)]
pub fn sobol_sets_lanes<const L: usize, const S: usize>(
    index_rev: u32,
    h: [&[u64; L]; S],
    out: &mut [[f32; L]],
) {
    assert!(out.len() >= 4 * S);
    for k in 0..2 * S {
        let src = h[k / 2];
        let mut s1 = [0u32; L];
        let mut s2 = [0u32; L];
        let mut v0 = [0u32; L];
        for l in 0..L {
            let seed = if k % 2 == 0 {
                src[l] as u32
            } else {
                (src[l] >> 32) as u32
            };
            let [a, b, c] = pair_seeds(seed);
            s1[l] = b;
            s2[l] = c;
            v0[l] = lk_permutation(index_rev, a).reverse_bits();
        }
        let mut v1 = [0u32; L];
        for l in 0..L {
            v1[l] = sobol1_rev(v0[l]);
        }
        let (x, y) = out.split_at_mut(2 * k + 1);
        for l in 0..L {
            x[2 * k][l] = to_unit(lk_permutation(v0[l], s1[l]).reverse_bits());
            y[0][l] = to_unit(lk_permutation(v1[l], s2[l]).reverse_bits());
        }
    }
}

/// The seed of `Sobol` stream `stream` of the pixel whose [`pixel_seed`] is `pix`, from which
/// every set's scrambles derive ([`sobol_set_hash`]).
#[inline(always)]
pub fn sobol_stream_seed(pix: u64, stream: Stream) -> u64 {
    mix64(pix ^ mix64(stream as u64 + 0x5bd1e995))
}

/// The scrambles of set `set` of the `Sobol` stream seeded `seed` (its two pairs' seeds, the
/// low and high halves). Padding: each pair of every set has a seed of its own.
#[inline(always)]
pub fn sobol_set_hash(seed: u64, set: u32) -> u64 {
    mix64(seed ^ ((set as u64 + 1) << 32))
}

/// The layout of a `ZSobol` image: how many base-4 digits its Morton indices have (those of the
/// pixel, for a square of side the film's larger side rounded up to a power of two, and those
/// of the sample index, for the samples per pixel rounded up to a power of two, `2^log2_spp`),
/// as pbrt-v4's `ZSobolSampler` lays it out. The layout is fixed when a render starts: its
/// first `2^log2_spp` passes are one sequence over the image, and every later run of as many
/// passes is another one, independently scrambled (an epoch: [`SampleStream::z_sobol`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ZOrder {
    pub log2_spp: u32,
    /// Base-4 digits of a Morton index (the odd bit of an odd `log2_spp` apart).
    digits: u32,
}

impl ZOrder {
    /// The layout for a `width`×`height` film and `spp` samples per pixel (at least 1). A
    /// Morton index keeps to 62 bits (the pixel's first): a plan for more samples than leave
    /// room for is cut to what does, and its further passes are further epochs.
    pub fn new(width: u32, height: u32, spp: u32) -> ZOrder {
        let res = width
            .max(height)
            .max(1)
            .checked_next_power_of_two()
            .map_or(32, u32::trailing_zeros);
        let log2_spp = spp
            .max(1)
            .checked_next_power_of_two()
            .map_or(32, u32::trailing_zeros)
            .min(62u32.saturating_sub(2 * res));
        ZOrder {
            log2_spp,
            digits: res + log2_spp.div_ceil(2),
        }
    }
}

/// The 24 permutations of four digits.
const PERMUTATIONS4: [[u8; 4]; 24] = [
    [0, 1, 2, 3],
    [0, 1, 3, 2],
    [0, 2, 1, 3],
    [0, 2, 3, 1],
    [0, 3, 2, 1],
    [0, 3, 1, 2],
    [1, 0, 2, 3],
    [1, 0, 3, 2],
    [1, 2, 0, 3],
    [1, 2, 3, 0],
    [1, 3, 2, 0],
    [1, 3, 0, 2],
    [2, 1, 0, 3],
    [2, 1, 3, 0],
    [2, 0, 1, 3],
    [2, 0, 3, 1],
    [2, 3, 0, 1],
    [2, 3, 1, 0],
    [3, 1, 2, 0],
    [3, 1, 0, 2],
    [3, 2, 1, 0],
    [3, 2, 0, 1],
    [3, 0, 2, 1],
    [3, 0, 1, 2],
];

/// Interleaves the bits of `x` (even positions) and `y` (odd positions).
#[inline]
fn morton2(x: u32, y: u32) -> u64 {
    #[inline]
    fn spread(v: u32) -> u64 {
        let mut v = v as u64;
        v = (v | (v << 16)) & 0x0000_ffff_0000_ffff;
        v = (v | (v << 8)) & 0x00ff_00ff_00ff_00ff;
        v = (v | (v << 4)) & 0x0f0f_0f0f_0f0f_0f0f;
        v = (v | (v << 2)) & 0x3333_3333_3333_3333;
        (v | (v << 1)) & 0x5555_5555_5555_5555
    }
    spread(x) | (spread(y) << 1)
}

/// The index into the Sobol sequence of Morton index `morton` for the pair keyed `key`
/// (pbrt-v4's `ZSobolSampler::GetSampleIndex`): every base-4 digit permuted by one of the 24
/// permutations, chosen by a hash of the digits above it and the key, so that each subtree of
/// the Morton order (a block of pixels and their samples) is shuffled on its own. The first
/// `4^k` indices of any subtree stay a block of the sequence, which keeps the nets.
#[inline]
fn z_index(morton: u64, z: ZOrder, key: u64) -> u64 {
    let odd = z.log2_spp & 1;
    let mut index = 0u64;
    for i in (odd..z.digits).rev() {
        let shift = 2 * i - odd;
        let digit = ((morton >> shift) & 3) as usize;
        let higher = morton >> (shift + 2);
        let p = ((mix64(higher ^ key) >> 32) * 24) >> 32;
        index |= (PERMUTATIONS4[p as usize][digit] as u64) << shift;
    }
    if odd == 1 {
        index |= (morton & 1) ^ (mix64((morton >> 1) ^ key) & 1);
    }
    index
}

/// Point `index` of the Owen-scrambled (0,2)-sequence (Sobol dimensions 0 and 1) without a
/// shuffle of the index, the scrambles seeded by the two halves of `h` (`ZSobol`'s pairs: the
/// digit permutations of [`z_index`] shuffle instead).
#[inline]
fn sobol_pair_at(index: u64, h: u64) -> [f32; 2] {
    let x = lk_permutation(index as u32, h as u32).reverse_bits();
    let y = lk_permutation(sobol1_rev64(index), (h >> 32) as u32).reverse_bits();
    [to_unit(x), to_unit(y)]
}

/// The random numbers of one stream of one pixel sample, handed out one by one from
/// four-dimensional sets.
#[derive(Clone, Debug)]
pub struct SampleStream {
    kind: SamplerKind,
    /// Sobol: seed of this pixel and stream, from which every set's scrambles derive; ZSobol:
    /// seed of this stream and epoch.
    sobol_seed: u64,
    /// Sobol: the sample index, bit-reversed.
    sobol_index_rev: u32,
    /// ZSobol: the sample's Morton index and the image's layout.
    morton: u64,
    z: ZOrder,
    set: u32,
    buf: [f32; 4],
    used: usize,
    rng: u64,
}

/// What every stream of pixel `pixel` under `seed` derives from ([`SampleStream::of_pixel`]):
/// computed once for a sample's three streams.
#[inline]
pub fn pixel_seed(seed: u64, pixel: u32) -> u64 {
    mix64(seed ^ mix64(pixel as u64 + 1))
}

impl SampleStream {
    pub fn new(kind: SamplerKind, seed: u64, pixel: u32, index: u32, stream: Stream) -> Self {
        Self::of_pixel(kind, pixel_seed(seed, pixel), index, stream)
    }

    /// [`SampleStream::new`] from the pixel's [`pixel_seed`] `pix`. Always inlined, so that a
    /// stream named by a constant has its stream hash folded away.
    #[inline(always)]
    pub fn of_pixel(kind: SamplerKind, pix: u64, index: u32, stream: Stream) -> Self {
        assert!(
            kind != SamplerKind::ZSobol,
            "a ZSobol stream needs its pixel's position and the image's layout: SampleStream::z_sobol"
        );
        // Each kind sets up only its own state.
        let (sobol_seed, rng) = match kind {
            SamplerKind::Independent => (
                0,
                mix64(pix ^ mix64(((index as u64) << 2) | stream as u64) ^ 0x9e3779b97f4a7c15),
            ),
            _ => (sobol_stream_seed(pix, stream), 0),
        };
        SampleStream {
            kind,
            sobol_seed,
            sobol_index_rev: index.reverse_bits(),
            morton: 0,
            z: ZOrder {
                log2_spp: 0,
                digits: 0,
            },
            set: 0,
            buf: [0.0; 4],
            used: 4,
            rng,
        }
    }

    /// The `ZSobol` stream of sample `index` of pixel (`x`, `y`) in an image laid out as `z`.
    /// Sample `index` belongs to epoch `index >> z.log2_spp`; each epoch has scrambles of its
    /// own, so that a render may take more passes than it planned for (each further run of
    /// `2^log2_spp` passes is stratified on its own).
    pub fn z_sobol(seed: u64, z: ZOrder, x: u32, y: u32, index: u32, stream: Stream) -> Self {
        let epoch = (index as u64) >> z.log2_spp;
        let in_epoch = (index as u64) & ((1u64 << z.log2_spp) - 1);
        let key = mix64(mix64(seed ^ mix64(epoch + 0x2545f4914f6cdd1d)) ^ (stream as u64 + 1));
        SampleStream {
            kind: SamplerKind::ZSobol,
            sobol_seed: key,
            sobol_index_rev: 0,
            morton: (morton2(x, y) << z.log2_spp) | in_epoch,
            z,
            set: 0,
            buf: [0.0; 4],
            used: 4,
            rng: 0,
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
        self.fill_set(true);
        self.used = 0;
    }

    /// The seeds of the next `Sobol` set's two pairs (its low and high halves). Padding: each
    /// pair of every set has a seed of its own.
    #[inline(always)]
    fn sobol_set_hash(&self) -> u64 {
        sobol_set_hash(self.sobol_seed, self.set)
    }

    /// The next set into the buffer: all four numbers, or (`whole` false) only its first
    /// pair, the same two numbers as the whole set's. The independent kind always draws four,
    /// so that its later numbers do not depend on how many of a set were read.
    #[inline(always)]
    fn fill_set(&mut self, whole: bool) {
        match self.kind {
            SamplerKind::Sobol => {
                let h = self.sobol_set_hash();
                if whole {
                    self.buf = sobol_set(self.sobol_index_rev, h);
                } else {
                    let a = sobol_pair(self.sobol_index_rev, h as u32);
                    self.buf[..2].copy_from_slice(&a);
                }
            }
            SamplerKind::ZSobol => self.z_set(whole),
            SamplerKind::Independent => {
                for i in 0..4 {
                    self.buf[i] = self.next_independent();
                }
            }
        }
        self.set += 1;
    }

    /// The next `ZSobol` set (or its first pair): each of its pairs is a dimension of its
    /// own, with its own digit permutations (from one hash) and Owen scrambles (from another).
    /// Out of line, so that the other kinds' set-up stays as small as it was.
    #[inline(never)]
    fn z_set(&mut self, whole: bool) {
        let (seed, set, morton, z) = (self.sobol_seed, self.set as u64, self.morton, self.z);
        let pair = |j: u64| {
            let dim = mix64(seed ^ ((set << 1 | j) + 1));
            sobol_pair_at(z_index(morton, z, dim), mix64(dim))
        };
        let a = pair(0);
        self.buf[..2].copy_from_slice(&a);
        if whole {
            let b = pair(1);
            self.buf[2..].copy_from_slice(&b);
        }
    }

    /// The next set of `a` and of `b`, streams of one sample (`align`, then four numbers to
    /// read from each): for two `Sobol` streams computed together, in one pass of eight lanes
    /// (an eye walk draws its bounce's and its next-event numbers so).
    #[inline(never)]
    pub fn next_sets_of_both(a: &mut SampleStream, b: &mut SampleStream) {
        if a.kind == SamplerKind::Sobol
            && b.kind == SamplerKind::Sobol
            && a.sobol_index_rev == b.sobol_index_rev
        {
            let h = [a.sobol_set_hash(), b.sobol_set_hash()];
            [a.buf, b.buf] = sobol_sets2(a.sobol_index_rev, h);
            a.set += 1;
            b.set += 1;
        } else {
            a.fill_set(true);
            b.fill_set(true);
        }
        a.used = 0;
        b.used = 0;
    }

    /// A 2-D sample that is a set of its own: the numbers `align` then `next_2d` give, with
    /// the set's other two numbers, which the caller would not read, never computed (for the
    /// scrambled kinds a set's pairs are computed apart). The next number read comes from the
    /// following set. For draws whose set holds nothing else: the pixel position, a sensor's
    /// or an emitter's direction, a light point where no emitter is to be chosen.
    #[inline(never)]
    pub fn next_2d_alone(&mut self) -> Vec2 {
        self.fill_set(false);
        self.used = 4;
        Vec2::new(self.buf[0], self.buf[1])
    }

    #[inline]
    pub fn next_2d(&mut self) -> Vec2 {
        let x = self.next_1d();
        let y = self.next_1d();
        Vec2::new(x, y)
    }

    /// A `Sobol` stream's seed, the set it hands out next and its index (reversed), from which
    /// [`crate::walk_lanes`] computes the stream's sets itself ([`sobol_set_hash`],
    /// [`sobol_sets_lanes`]); None for the other kinds.
    pub(crate) fn sobol_state(&self) -> Option<(u64, u32, u32)> {
        (self.kind == SamplerKind::Sobol).then_some((
            self.sobol_seed,
            self.set,
            self.sobol_index_rev,
        ))
    }

    /// Skips to the start of the next four-dimensional set, so that the numbers of each
    /// bounce come from one stratified 4-D set.
    #[inline]
    pub fn align(&mut self) {
        self.used = 4;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `next_sets_of_both` gives each stream the set that `align` and four `next_1d` give,
    /// for every kind, for the streams of one sample (computed together) and of two (apart).
    #[test]
    fn sets_of_two_streams_together_are_each_streams_own() {
        let z = ZOrder::new(64, 32, 16);
        let make = |kind, index, stream| match kind {
            SamplerKind::ZSobol => SampleStream::z_sobol(5, z, 7, 3, index, stream),
            _ => SampleStream::new(kind, 5, 99, index, stream),
        };
        let four = |s: &mut SampleStream| [s.next_1d(), s.next_1d(), s.next_1d(), s.next_1d()];
        for kind in [
            SamplerKind::Sobol,
            SamplerKind::ZSobol,
            SamplerKind::Independent,
        ] {
            for (ia, ib) in [(0, 0), (13, 13), (2, 3)] {
                let mut a = make(kind, ia, Stream::Eye);
                let mut b = make(kind, ib, Stream::NextEvent);
                let (mut a2, mut b2) = (a.clone(), b.clone());
                for set in 0..5 {
                    if set % 2 == 1 {
                        a.next_1d();
                        a2.next_1d();
                    }
                    SampleStream::next_sets_of_both(&mut a, &mut b);
                    a2.align();
                    b2.align();
                    let what = format!("{kind:?} #{ia}/#{ib}, set {set}");
                    assert_eq!(four(&mut a), four(&mut a2), "{what}");
                    assert_eq!(four(&mut b), four(&mut b2), "{what}");
                }
            }
        }
    }

    /// The sets in lanes are each lane's `sobol_sets2` (two sets) and `sobol_set` (one), bit for bit.
    #[test]
    #[allow(clippy::needless_range_loop)] // lane `l` of every array
    fn sets_in_lanes_are_each_lanes_own() {
        for index in [0u32, 1, 5, 255, 1 << 20, u32::MAX] {
            let mut h = [[0u64; 16]; 2];
            for l in 0..16 {
                h[0][l] = mix64(index as u64 * 31 + l as u64);
                h[1][l] = mix64(!(l as u64) ^ index as u64);
            }
            let mut out = [[0.0f32; 16]; 8];
            sobol_sets_lanes(index.reverse_bits(), [&h[0], &h[1]], &mut out);
            for l in 0..16 {
                let [a, b] = sobol_sets2(index.reverse_bits(), [h[0][l], h[1][l]]);
                let lane: Vec<u32> = (0..8).map(|k| out[k][l].to_bits()).collect();
                let own: Vec<u32> = a.iter().chain(&b).map(|x| x.to_bits()).collect();
                assert_eq!(lane, own, "index {index}, lane {l}");
            }
            // One set per lane.
            let mut one = [[0.0f32; 16]; 4];
            sobol_sets_lanes(index.reverse_bits(), [&h[1]], &mut one);
            for l in 0..16 {
                let own = sobol_set(index.reverse_bits(), h[1][l]).map(f32::to_bits);
                assert_eq!(one.map(|k| k[l].to_bits()), own, "index {index}, lane {l}");
            }
        }
    }

    /// Sobol dimension 1 (its tables, and of 64-bit indices) is the generator matrix's product
    /// (columns `v[k] = v[k−1] ^ (v[k−1] >> 1)`, 64 of them), for single bits and random
    /// indices.
    #[test]
    fn sobol_dimension_1_is_pascals_matrix() {
        let mut v = [0u32; 64];
        v[0] = 1 << 31;
        for k in 1..64 {
            v[k] = v[k - 1] ^ (v[k - 1] >> 1);
        }
        let product = |i: u64| {
            (0..64)
                .filter(|k| (i >> k) & 1 == 1)
                .fold(0u32, |y, k| y ^ v[k])
                .reverse_bits()
        };
        let mut indices: Vec<u64> = (0..64).map(|k| 1u64 << k).collect();
        indices.extend((0..4096u64).map(|k| mix64(k) >> (k % 64)));
        indices.extend([0, u64::MAX, u32::MAX as u64]);
        for i in indices {
            assert_eq!(sobol1_rev64(i), product(i), "index {i:#x}");
            assert_eq!(
                sobol1_rev(i as u32),
                product(i as u32 as u64),
                "index {i:#x}"
            );
        }
    }

    /// `next_2d_alone` gives the numbers that `align` then `next_2d` give, for every kind, at
    /// every set of a stream, and the number read after it comes from the following set.
    #[test]
    fn a_pair_alone_is_the_first_pair_of_its_set() {
        let z = ZOrder::new(64, 32, 16);
        let make = |kind, index| match kind {
            SamplerKind::ZSobol => SampleStream::z_sobol(5, z, 7, 3, index, Stream::NextEvent),
            _ => SampleStream::new(kind, 5, 99, index, Stream::NextEvent),
        };
        for kind in [
            SamplerKind::Sobol,
            SamplerKind::ZSobol,
            SamplerKind::Independent,
        ] {
            for index in [0, 1, 13] {
                let (mut whole, mut alone) = (make(kind, index), make(kind, index));
                for set in 0..6 {
                    // Sets read in part before: only the first number, or three of four.
                    whole.next_1d();
                    alone.next_1d();
                    if set % 2 == 1 {
                        whole.next_2d();
                        alone.next_2d();
                    }
                    whole.align();
                    let a = whole.next_2d();
                    let b = alone.next_2d_alone();
                    assert_eq!(a, b, "{kind:?} #{index}, set {set}");
                    whole.align();
                }
                assert_eq!(whole.next_1d(), alone.next_1d(), "{kind:?} #{index}");
            }
        }
    }

    /// Layouts at the limits (a film 2³¹ wide, 2³² − 1 samples planned) keep their Morton
    /// indices within 62 bits and their streams give numbers in [0, 1), in every epoch.
    #[test]
    fn extreme_zsobol_layouts_stay_in_range() {
        for (w, h, spp) in [
            (1, 1, 1),
            (1 << 31, 1, u32::MAX),
            (1 << 20, 3, 1 << 30),
            (65535, 65535, 4096),
            (256, 256, 3),
        ] {
            let z = ZOrder::new(w, h, spp);
            assert!(
                2 * z.digits - (z.log2_spp & 1) <= 62,
                "{w}x{h} {spp}: {z:?}"
            );
            for (x, y) in [(0, 0), (w - 1, h - 1)] {
                for index in [0, 1, spp - 1, u32::MAX] {
                    let mut s = SampleStream::z_sobol(9, z, x, y, index, Stream::Light);
                    for _ in 0..12 {
                        let v = s.next_1d();
                        assert!(
                            (0.0..1.0).contains(&v),
                            "{w}x{h} {spp} ({x},{y}) #{index}: {v}"
                        );
                    }
                }
            }
        }
    }
}

//! Eight `f32` lanes side by side, for the wide BVH's box and triangle tests: each operation
//! is the IEEE single-precision operation of every lane (one AVX instruction where the target
//! has AVX, two of glam's four-lane operations elsewhere: SSE2 on baseline x86-64, NEON on
//! AArch64). Every lane computes exactly what the scalar expression computes, no operation is
//! fused, so results never depend on the machine.
//!
//! `max`/`min` are `a > b ? a : b` and `a < b ? a : b` (pbrt's form, and x86's `maxps` /
//! `minps`): the second operand survives a NaN. Comparisons return a bit per lane.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Lanes per vector: the children of a wide BVH node, the triangles of a leaf.
pub const LANES: usize = 8;

#[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
mod imp {
    //! One AVX register. The intrinsics are `unsafe` only because they need AVX, which this
    //! module is compiled only for (`target_feature = "avx"`): every `unsafe` below is that.
    use core::arch::x86_64::*;

    pub type Inner = __m256;

    #[inline(always)]
    pub fn splat(x: f32) -> Inner {
        // SAFETY: the target has AVX (see above).
        unsafe { _mm256_set1_ps(x) }
    }
    #[inline(always)]
    pub fn from_array(a: [f32; 8]) -> Inner {
        // SAFETY: `__m256` and `[f32; 8]` have the same size, and every bit pattern is valid.
        unsafe { std::mem::transmute(a) }
    }
    #[inline(always)]
    pub fn to_array(v: Inner) -> [f32; 8] {
        // SAFETY: as in `from_array`.
        unsafe { std::mem::transmute(v) }
    }
    #[inline(always)]
    pub fn add(a: Inner, b: Inner) -> Inner {
        // SAFETY: the target has AVX (see above).
        unsafe { _mm256_add_ps(a, b) }
    }
    #[inline(always)]
    pub fn sub(a: Inner, b: Inner) -> Inner {
        // SAFETY: the target has AVX (see above).
        unsafe { _mm256_sub_ps(a, b) }
    }
    #[inline(always)]
    pub fn mul(a: Inner, b: Inner) -> Inner {
        // SAFETY: the target has AVX (see above).
        unsafe { _mm256_mul_ps(a, b) }
    }
    #[inline(always)]
    pub fn div(a: Inner, b: Inner) -> Inner {
        // SAFETY: the target has AVX (see above).
        unsafe { _mm256_div_ps(a, b) }
    }
    #[inline(always)]
    pub fn max(a: Inner, b: Inner) -> Inner {
        // SAFETY: the target has AVX (see above).
        unsafe { _mm256_max_ps(a, b) }
    }
    #[inline(always)]
    pub fn min(a: Inner, b: Inner) -> Inner {
        // SAFETY: the target has AVX (see above).
        unsafe { _mm256_min_ps(a, b) }
    }
    #[inline(always)]
    pub fn neg(a: Inner) -> Inner {
        // SAFETY: the target has AVX (see above).
        unsafe { _mm256_xor_ps(a, _mm256_set1_ps(-0.0)) }
    }
    #[inline(always)]
    pub fn abs(a: Inner) -> Inner {
        // SAFETY: the target has AVX (see above).
        unsafe { _mm256_andnot_ps(_mm256_set1_ps(-0.0), a) }
    }
    #[inline(always)]
    pub fn signum(a: Inner) -> Inner {
        // SAFETY: the target has AVX (see above).
        unsafe {
            let one = _mm256_or_ps(_mm256_and_ps(a, _mm256_set1_ps(-0.0)), _mm256_set1_ps(1.0));
            _mm256_blendv_ps(one, a, _mm256_cmp_ps::<_CMP_UNORD_Q>(a, a))
        }
    }
    #[inline(always)]
    pub fn cmple(a: Inner, b: Inner) -> u32 {
        // SAFETY: the target has AVX (see above).
        unsafe { _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(a, b)) as u32 }
    }
    #[inline(always)]
    pub fn cmplt(a: Inner, b: Inner) -> u32 {
        // SAFETY: the target has AVX (see above).
        unsafe { _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(a, b)) as u32 }
    }
    #[inline(always)]
    pub fn cmpge(a: Inner, b: Inner) -> u32 {
        // SAFETY: the target has AVX (see above).
        unsafe { _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_GE_OQ>(a, b)) as u32 }
    }
    #[inline(always)]
    pub fn cmpgt(a: Inner, b: Inner) -> u32 {
        // SAFETY: the target has AVX (see above).
        unsafe { _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(a, b)) as u32 }
    }
    #[inline(always)]
    pub fn cmpne(a: Inner, b: Inner) -> u32 {
        // SAFETY: the target has AVX (see above).
        unsafe { _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_NEQ_UQ>(a, b)) as u32 }
    }
}

#[cfg(not(all(target_arch = "x86_64", target_feature = "avx")))]
mod imp {
    //! Two of glam's four-lane vectors (SSE2 on x86-64, NEON on AArch64, floats elsewhere),
    //! whose `max`/`min` are the same `a > b ? a : b` / `a < b ? a : b` on every backend.
    use glam::Vec4;

    pub type Inner = [Vec4; 2];

    #[inline(always)]
    fn both(a: Inner, b: Inner, f: impl Fn(Vec4, Vec4) -> Vec4) -> Inner {
        [f(a[0], b[0]), f(a[1], b[1])]
    }
    #[inline(always)]
    fn bits(a: Inner, b: Inner, f: impl Fn(Vec4, Vec4) -> glam::BVec4A) -> u32 {
        f(a[0], b[0]).bitmask() | (f(a[1], b[1]).bitmask() << 4)
    }
    #[inline(always)]
    pub fn splat(x: f32) -> Inner {
        [Vec4::splat(x); 2]
    }
    #[inline(always)]
    pub fn from_array(a: [f32; 8]) -> Inner {
        [Vec4::from_slice(&a[..4]), Vec4::from_slice(&a[4..])]
    }
    #[inline(always)]
    pub fn to_array(v: Inner) -> [f32; 8] {
        let (a, b) = (v[0].to_array(), v[1].to_array());
        [a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3]]
    }
    #[inline(always)]
    pub fn add(a: Inner, b: Inner) -> Inner {
        both(a, b, |x, y| x + y)
    }
    #[inline(always)]
    pub fn sub(a: Inner, b: Inner) -> Inner {
        both(a, b, |x, y| x - y)
    }
    #[inline(always)]
    pub fn mul(a: Inner, b: Inner) -> Inner {
        both(a, b, |x, y| x * y)
    }
    #[inline(always)]
    pub fn div(a: Inner, b: Inner) -> Inner {
        both(a, b, |x, y| x / y)
    }
    #[inline(always)]
    pub fn max(a: Inner, b: Inner) -> Inner {
        both(a, b, Vec4::max)
    }
    #[inline(always)]
    pub fn min(a: Inner, b: Inner) -> Inner {
        both(a, b, Vec4::min)
    }
    #[inline(always)]
    pub fn neg(a: Inner) -> Inner {
        [-a[0], -a[1]]
    }
    #[inline(always)]
    pub fn abs(a: Inner) -> Inner {
        [a[0].abs(), a[1].abs()]
    }
    #[inline(always)]
    pub fn signum(a: Inner) -> Inner {
        [a[0].signum(), a[1].signum()]
    }
    #[inline(always)]
    pub fn cmple(a: Inner, b: Inner) -> u32 {
        bits(a, b, Vec4::cmple)
    }
    #[inline(always)]
    pub fn cmplt(a: Inner, b: Inner) -> u32 {
        bits(a, b, Vec4::cmplt)
    }
    #[inline(always)]
    pub fn cmpge(a: Inner, b: Inner) -> u32 {
        bits(a, b, Vec4::cmpge)
    }
    #[inline(always)]
    pub fn cmpgt(a: Inner, b: Inner) -> u32 {
        bits(a, b, Vec4::cmpgt)
    }
    #[inline(always)]
    pub fn cmpne(a: Inner, b: Inner) -> u32 {
        bits(a, b, Vec4::cmpne)
    }
}

/// Eight `f32` lanes.
#[derive(Clone, Copy)]
#[repr(C, align(32))]
pub struct F8(imp::Inner);

impl std::fmt::Debug for F8 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.to_array().fmt(f)
    }
}

impl PartialEq for F8 {
    fn eq(&self, o: &F8) -> bool {
        self.to_array() == o.to_array()
    }
}

impl F8 {
    pub const ZERO: F8 = F8::from_const([0.0; LANES]);
    pub const INFINITY: F8 = F8::from_const([f32::INFINITY; LANES]);
    pub const NEG_INFINITY: F8 = F8::from_const([f32::NEG_INFINITY; LANES]);

    const fn from_const(a: [f32; LANES]) -> F8 {
        // SAFETY: `Inner` is 32 bytes of floats, as `[f32; 8]` is, whichever it is.
        F8(unsafe { std::mem::transmute::<[f32; LANES], imp::Inner>(a) })
    }

    #[inline(always)]
    pub fn splat(x: f32) -> F8 {
        F8(imp::splat(x))
    }

    #[inline(always)]
    pub fn from_array(a: [f32; LANES]) -> F8 {
        F8(imp::from_array(a))
    }

    #[inline(always)]
    pub fn to_array(self) -> [f32; LANES] {
        imp::to_array(self.0)
    }

    /// Lane `i` set to `x`.
    pub fn with(self, i: usize, x: f32) -> F8 {
        let mut a = self.to_array();
        a[i] = x;
        F8::from_array(a)
    }

    /// `self > o ? self : o` per lane.
    #[inline(always)]
    pub fn max(self, o: F8) -> F8 {
        F8(imp::max(self.0, o.0))
    }

    /// `self < o ? self : o` per lane.
    #[inline(always)]
    pub fn min(self, o: F8) -> F8 {
        F8(imp::min(self.0, o.0))
    }

    #[inline(always)]
    pub fn abs(self) -> F8 {
        F8(imp::abs(self.0))
    }

    /// ±1 with the lane's sign (also for ±0), NaN for NaN (glam's `signum`).
    #[inline(always)]
    pub fn signum(self) -> F8 {
        F8(imp::signum(self.0))
    }

    #[inline(always)]
    pub fn cmple(self, o: F8) -> u32 {
        imp::cmple(self.0, o.0)
    }

    #[inline(always)]
    pub fn cmplt(self, o: F8) -> u32 {
        imp::cmplt(self.0, o.0)
    }

    #[inline(always)]
    pub fn cmpge(self, o: F8) -> u32 {
        imp::cmpge(self.0, o.0)
    }

    #[inline(always)]
    pub fn cmpgt(self, o: F8) -> u32 {
        imp::cmpgt(self.0, o.0)
    }

    /// True also where either lane is NaN.
    #[inline(always)]
    pub fn cmpne(self, o: F8) -> u32 {
        imp::cmpne(self.0, o.0)
    }
}

impl Add for F8 {
    type Output = F8;
    #[inline(always)]
    fn add(self, o: F8) -> F8 {
        F8(imp::add(self.0, o.0))
    }
}

impl Sub for F8 {
    type Output = F8;
    #[inline(always)]
    fn sub(self, o: F8) -> F8 {
        F8(imp::sub(self.0, o.0))
    }
}

impl Mul for F8 {
    type Output = F8;
    #[inline(always)]
    fn mul(self, o: F8) -> F8 {
        F8(imp::mul(self.0, o.0))
    }
}

impl Div for F8 {
    type Output = F8;
    #[inline(always)]
    fn div(self, o: F8) -> F8 {
        F8(imp::div(self.0, o.0))
    }
}

impl Neg for F8 {
    type Output = F8;
    #[inline(always)]
    fn neg(self) -> F8 {
        F8(imp::neg(self.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every operation is the scalar one lane by lane, NaNs, infinities and signed zeros
    /// included.
    #[test]
    fn lanes_are_the_scalar_operations() {
        let xs = [
            0.0,
            -0.0,
            1.5,
            -2.25,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            3e38,
        ];
        let bits = |v: F8| v.to_array().map(f32::to_bits);
        for r in 0..LANES {
            let a = F8::from_array(xs);
            let mut ys = xs;
            ys.rotate_left(r);
            let b = F8::from_array(ys);
            for i in 0..LANES {
                let (x, y) = (xs[i], ys[i]);
                assert_eq!(bits(a + b)[i], (x + y).to_bits());
                assert_eq!(bits(a - b)[i], (x - y).to_bits());
                assert_eq!(bits(a * b)[i], (x * y).to_bits());
                assert_eq!(bits(a / b)[i], (x / y).to_bits());
                assert_eq!(bits(-a)[i], (-x).to_bits());
                assert_eq!(bits(a.abs())[i], x.abs().to_bits());
                assert_eq!(bits(a.max(b))[i], (if x > y { x } else { y }).to_bits());
                assert_eq!(bits(a.min(b))[i], (if x < y { x } else { y }).to_bits());
                let g = glam::Vec4::splat(x).signum().x;
                assert_eq!(bits(a.signum())[i], g.to_bits(), "signum({x})");
                assert_eq!((a.cmple(b) >> i) & 1 == 1, x <= y);
                assert_eq!((a.cmplt(b) >> i) & 1 == 1, x < y);
                assert_eq!((a.cmpge(b) >> i) & 1 == 1, x >= y);
                assert_eq!((a.cmpgt(b) >> i) & 1 == 1, x > y);
                assert_eq!((a.cmpne(b) >> i) & 1 == 1, x != y);
            }
        }
    }
}

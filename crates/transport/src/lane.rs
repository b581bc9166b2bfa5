//! Numbers and vectors in lanes, for the estimators that run many paths side by side
//! (`crate::wavefront`, `crate::walk_lanes`, `crate::joinings`): every operation one loop over the lanes (a vector
//! instruction once compiled), each lane the scalar IEEE operation that the general estimator
//! performs (glam's, in its order), so that the lanes give its bits.

#![allow(clippy::needless_range_loop)] // index `i` of every array is lane `i`

/// Lanes of every operation.
pub const LANES: usize = 16;
use LANES as L;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

#[derive(Clone, Copy)]
pub struct F(pub [f32; L]);
#[derive(Clone, Copy)]
pub struct M(pub [bool; L]);
#[derive(Clone, Copy)]
pub struct V {
    pub x: F,
    pub y: F,
    pub z: F,
}

#[inline(always)]
fn map(a: F, f: impl Fn(f32) -> f32) -> F {
    let mut r = [0.0; L];
    for i in 0..L {
        r[i] = f(a.0[i]);
    }
    F(r)
}

#[inline(always)]
fn zip(a: F, b: F, f: impl Fn(f32, f32) -> f32) -> F {
    let mut r = [0.0; L];
    for i in 0..L {
        r[i] = f(a.0[i], b.0[i]);
    }
    F(r)
}

#[inline(always)]
fn cmp(a: F, b: F, f: impl Fn(f32, f32) -> bool) -> M {
    let mut r = [false; L];
    for i in 0..L {
        r[i] = f(a.0[i], b.0[i]);
    }
    M(r)
}

impl F {
    #[inline(always)]
    pub fn splat(x: f32) -> F {
        F([x; L])
    }
    #[inline(always)]
    pub fn sqrt(self) -> F {
        map(self, f32::sqrt)
    }
    #[inline(always)]
    pub fn abs(self) -> F {
        map(self, f32::abs)
    }
    /// `f32::max` (the other number where one is NaN).
    #[inline(always)]
    pub fn max(self, o: F) -> F {
        zip(self, o, f32::max)
    }
    #[inline(always)]
    pub fn min(self, o: F) -> F {
        zip(self, o, f32::min)
    }
    /// `f32::copysign`.
    #[inline(always)]
    pub fn copysign(self, o: F) -> F {
        zip(self, o, f32::copysign)
    }
    #[inline(always)]
    pub fn gt(self, o: F) -> M {
        cmp(self, o, |a, b| a > b)
    }
    #[inline(always)]
    pub fn ge(self, o: F) -> M {
        cmp(self, o, |a, b| a >= b)
    }
    #[inline(always)]
    pub fn le(self, o: F) -> M {
        cmp(self, o, |a, b| a <= b)
    }
    #[inline(always)]
    pub fn lt(self, o: F) -> M {
        cmp(self, o, |a, b| a < b)
    }
    #[inline(always)]
    pub fn eq(self, o: F) -> M {
        cmp(self, o, |a, b| a == b)
    }
    #[inline(always)]
    pub fn is_nan(self) -> M {
        cmp(self, self, |a, _| a.is_nan())
    }
}

/// `if m { a } else { b }` in every lane.
#[inline(always)]
pub fn select(m: M, a: F, b: F) -> F {
    let mut r = [0.0; L];
    for i in 0..L {
        r[i] = if m.0[i] { a.0[i] } else { b.0[i] };
    }
    F(r)
}

#[inline(always)]
pub fn select_v(m: M, a: V, b: V) -> V {
    V {
        x: select(m, a.x, b.x),
        y: select(m, a.y, b.y),
        z: select(m, a.z, b.z),
    }
}

macro_rules! binop {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F {
            type Output = F;
            #[inline(always)]
            fn $f(self, o: F) -> F {
                zip(self, o, |a, b| a $op b)
            }
        }
        impl $tr<F> for V {
            type Output = V;
            #[inline(always)]
            fn $f(self, o: F) -> V {
                V { x: self.x $op o, y: self.y $op o, z: self.z $op o }
            }
        }
        impl $tr for V {
            type Output = V;
            #[inline(always)]
            fn $f(self, o: V) -> V {
                V { x: self.x $op o.x, y: self.y $op o.y, z: self.z $op o.z }
            }
        }
    };
}
binop!(Add, add, +);
binop!(Sub, sub, -);
binop!(Mul, mul, *);
binop!(Div, div, /);

impl Neg for F {
    type Output = F;
    #[inline(always)]
    fn neg(self) -> F {
        map(self, |a| -a)
    }
}
impl Neg for V {
    type Output = V;
    #[inline(always)]
    fn neg(self) -> V {
        V {
            x: -self.x,
            y: -self.y,
            z: -self.z,
        }
    }
}

impl BitAnd for M {
    type Output = M;
    #[inline(always)]
    fn bitand(self, o: M) -> M {
        let mut r = [false; L];
        for i in 0..L {
            r[i] = self.0[i] & o.0[i];
        }
        M(r)
    }
}
impl BitOr for M {
    type Output = M;
    #[inline(always)]
    fn bitor(self, o: M) -> M {
        let mut r = [false; L];
        for i in 0..L {
            r[i] = self.0[i] | o.0[i];
        }
        M(r)
    }
}
impl Not for M {
    type Output = M;
    #[inline(always)]
    fn not(self) -> M {
        let mut r = [false; L];
        for i in 0..L {
            r[i] = !self.0[i];
        }
        M(r)
    }
}
impl M {
    /// Lane by lane `==` of two masks.
    #[inline(always)]
    pub fn same(self, o: M) -> M {
        let mut r = [false; L];
        for i in 0..L {
            r[i] = self.0[i] == o.0[i];
        }
        M(r)
    }
}

impl V {
    #[inline(always)]
    pub fn splat(x: f32) -> V {
        V::splat_f(F::splat(x))
    }
    /// The vector `v` in every lane.
    #[inline(always)]
    pub fn from_vec3(v: glam::Vec3) -> V {
        V {
            x: F::splat(v.x),
            y: F::splat(v.y),
            z: F::splat(v.z),
        }
    }
    /// `(x, x, x)` in every lane.
    #[inline(always)]
    pub fn splat_f(x: F) -> V {
        V { x, y: x, z: x }
    }
    #[inline(always)]
    pub fn of(a: &[[f32; L]; 3]) -> V {
        V {
            x: F(a[0]),
            y: F(a[1]),
            z: F(a[2]),
        }
    }
    #[inline(always)]
    pub fn store(self, a: &mut [[f32; L]; 3]) {
        *a = [self.x.0, self.y.0, self.z.0];
    }
    /// glam's `Vec3::dot`: `(x·x' + y·y') + z·z'`.
    #[inline(always)]
    pub fn dot(self, o: V) -> F {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    /// glam's `Vec3::normalize`: times `1 / sqrt(dot)`.
    #[inline(always)]
    pub fn normalize(self) -> V {
        self * (F::splat(1.0) / self.dot(self).sqrt())
    }
    /// glam's `Vec3::max_element` (`if a > b { a } else { b }`, in its order).
    #[inline(always)]
    pub fn max_element(self) -> F {
        let m = |a: F, b: F| select(a.gt(b), a, b);
        m(m(self.x, self.y), self.z)
    }
    /// `geometry::offset_ray_origin(self, n)`.
    #[inline(always)]
    pub fn offset(self, n: V) -> V {
        V {
            x: F(geometry::offset_ray_origin_lanes(self.x.0, n.x.0)),
            y: F(geometry::offset_ray_origin_lanes(self.y.0, n.y.0)),
            z: F(geometry::offset_ray_origin_lanes(self.z.0, n.z.0)),
        }
    }
}

/// Numbers in double precision in lanes (the weights' sums).
#[derive(Clone, Copy)]
pub struct D(pub [f64; L]);

impl D {
    #[inline(always)]
    pub fn splat(x: f64) -> D {
        D([x; L])
    }
    /// Every lane `x as f32`.
    #[inline(always)]
    pub fn to_f32(self) -> F {
        let mut r = [0.0; L];
        for i in 0..L {
            r[i] = self.0[i] as f32;
        }
        F(r)
    }
    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> D {
        let mut r = [0.0; L];
        for i in 0..L {
            r[i] = f(self.0[i]);
        }
        D(r)
    }
    #[inline(always)]
    pub fn is_finite(self) -> M {
        let mut r = [false; L];
        for i in 0..L {
            r[i] = self.0[i].is_finite();
        }
        M(r)
    }
    #[inline(always)]
    pub fn gt(self, o: D) -> M {
        let mut r = [false; L];
        for i in 0..L {
            r[i] = self.0[i] > o.0[i];
        }
        M(r)
    }
    /// `if m { a } else { b }` in every lane.
    #[inline(always)]
    pub fn select(m: M, a: D, b: D) -> D {
        let mut r = [0.0; L];
        for i in 0..L {
            r[i] = if m.0[i] { a.0[i] } else { b.0[i] };
        }
        D(r)
    }
}

macro_rules! binop_d {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for D {
            type Output = D;
            #[inline(always)]
            fn $f(self, o: D) -> D {
                let mut r = [0.0; L];
                for i in 0..L {
                    r[i] = self.0[i] $op o.0[i];
                }
                D(r)
            }
        }
    };
}
binop_d!(Add, add, +);
binop_d!(Mul, mul, *);
binop_d!(Div, div, /);

/// `warp::sin_cos_quarter` in lanes.
#[inline(always)]
pub fn sin_cos_quarter(a: F) -> (F, F) {
    let k = F::splat;
    let a2 = a * a;
    let sin = a
        * (k(1.0)
            + a2 * (k(-1.0 / 6.0)
                + a2 * (k(1.0 / 120.0) + a2 * (k(-1.0 / 5040.0) + a2 * k(1.0 / 362_880.0)))));
    let cos = k(1.0)
        + a2 * (k(-0.5)
            + a2 * (k(1.0 / 24.0)
                + a2 * (k(-1.0 / 720.0) + a2 * (k(1.0 / 40_320.0) + a2 * k(-1.0 / 3_628_800.0)))));
    (sin, cos)
}

/// A Lambert surface's sample of the next direction at shading normal `ns` with the numbers
/// `(u0, u1)`: `warp::cosine_hemisphere` taken to the world by `Frame::from_z(ns)`, with its
/// local cosine and its density (`warp::cosine_hemisphere_pdf`); for `crate::wavefront` and
/// `crate::walk_lanes`, the same operations as `Lambert::sample` and `walk::scatter`.
#[inline(always)]
pub fn cosine_sample(ns: V, u0: F, u1: F) -> (V, F, F) {
    let zero = F::splat(0.0);
    let one = F::splat(1.0);
    // `Frame::from_z`.
    let sign = one.copysign(ns.z);
    let a = F::splat(-1.0) / (sign + ns.z);
    let b = ns.x * ns.y * a;
    let fx = V {
        x: one + sign * ns.x * ns.x * a,
        y: sign * b,
        z: -sign * ns.x,
    };
    let fy = V {
        x: b,
        y: sign + ns.y * ns.y * a,
        z: -ns.y,
    };
    // `warp::concentric_disk`, lifted to the hemisphere.
    let two = F::splat(2.0);
    let (ox, oy) = (two * u0 - one, two * u1 - one);
    let big = ox.abs().gt(oy.abs());
    let r = select(big, oy / ox, ox / oy);
    let (sn, cs) = sin_cos_quarter(F::splat(std::f32::consts::PI / 4.0) * r);
    let centre = ox.eq(zero) & oy.eq(zero);
    let dx = select(centre, zero, select(big, ox * cs, oy * sn));
    let dy = select(centre, zero, select(big, ox * sn, oy * cs));
    let wz = (one - (dx * dx + dy * dy)).max(zero).sqrt();
    let pdf = select(
        wz.gt(zero),
        wz * F::splat(std::f32::consts::FRAC_1_PI),
        zero,
    );
    (fx * dx + fy * dy + ns * wz, wz, pdf)
}

/// `SurfaceBsdf::consistent` in lanes: direction `w`, whose cosine with the shading normal is
/// `l`, lies on the same side of the geometric normal `ng` as of the shading normal.
#[inline(always)]
pub fn consistent(ng: V, w: V, l: F) -> M {
    let zero = F::splat(0.0);
    w.dot(ng).gt(zero).same(l.gt(zero)) & !l.eq(zero)
}

/// `radiometry::bsdf::shading_normal_correction` in lanes: the adjoint factor of importance
/// transport from `wo` to `wi` at normals `ng` (geometric) and `ns` (shading).
#[inline(always)]
pub fn shading_normal_correction(wo: V, wi: V, ng: V, ns: V) -> F {
    let zero = F::splat(0.0);
    let den = wo.dot(ng).abs() * wi.dot(ns).abs();
    let flat = ns.x.eq(ng.x) & ns.y.eq(ng.y) & ns.z.eq(ng.z);
    select(
        den.eq(zero),
        zero,
        select(
            flat,
            F::splat(1.0),
            wo.dot(ns).abs() * wi.dot(ng).abs() / den,
        ),
    )
}

/// Lane `l` of the vectors `a` (coordinates by row) as a `Vec3`.
#[inline(always)]
pub fn get(a: &[[f32; L]; 3], l: usize) -> glam::Vec3 {
    glam::Vec3::new(a[0][l], a[1][l], a[2][l])
}

/// Sets lane `l` of the vectors `a` (coordinates by row) to `v`.
#[inline(always)]
pub fn put(a: &mut [[f32; L]; 3], l: usize, v: glam::Vec3) {
    a[0][l] = v.x;
    a[1][l] = v.y;
    a[2][l] = v.z;
}

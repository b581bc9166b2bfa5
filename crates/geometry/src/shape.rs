//! Shapes: triangles (optionally with per-vertex shading normals) and analytic spheres, their
//! ray intersection, and uniform-by-area point sampling.

use glam::{Vec2, Vec3};

/// A point on a surface: position, geometric normal (the side the surface faces: CCW winding
/// for triangles, outward or inward for spheres) and shading normal (in the hemisphere of `ng`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    pub p: Vec3,
    pub ng: Vec3,
    pub ns: Vec3,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    pub p: [Vec3; 3],
    /// Per-vertex shading normals, if the mesh has them.
    pub n: Option<[Vec3; 3]>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    pub center: Vec3,
    pub radius: f32,
    /// Normals point to the centre: the surface faces inwards (an enclosure such as a furnace).
    pub inward: bool,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    Triangle(Triangle),
    Sphere(Sphere),
}

impl Triangle {
    pub fn new(p0: Vec3, p1: Vec3, p2: Vec3) -> Self {
        Triangle {
            p: [p0, p1, p2],
            n: None,
        }
    }

    /// Twice the area vector `e1 × e2`.
    /// The edges `p[1] − p[0]` and `p[2] − p[0]`, as every intersection test takes them.
    #[inline]
    pub fn edges(&self) -> (Vec3, Vec3) {
        (self.p[1] - self.p[0], self.p[2] - self.p[0])
    }

    /// `e1 × e2` of [`Triangle::edges`]: twice the area times the unit normal.
    #[inline]
    pub fn cross(&self) -> Vec3 {
        let (e1, e2) = self.edges();
        e1.cross(e2)
    }

    pub fn area(&self) -> f32 {
        0.5 * self.cross().length()
    }

    /// Möller–Trumbore: `(t, b1, b2)` of the hit within `(0, t_max)`, barycentrics of `p[1]`
    /// and `p[2]`.
    #[inline]
    pub fn intersect(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<(f32, f32, f32)> {
        let (e1, e2) = self.edges();
        Self::intersect_edges(self.p[0], e1, e2, self.cross(), o, d, t_max)
    }

    /// [`Triangle::intersect`] of the triangle with vertex `p0`, edges `e1 = p1 − p0`,
    /// `e2 = p2 − p0` and normal `n = e1 × e2`, in the form of Embree's Möller–Trumbore test:
    /// with `c = p0 − o`, `r = c × d` and `den = d · n`, `b1 = e2 · r / den`,
    /// `b2 = −e1 · r / den` and `t = c · n / den`. The inside and distance tests compare the
    /// numerators, signed by `den`, with `|den|` (no division); the hit's three divisions come
    /// last. The BVH's eight-lane test ([`crate::wide_bvh`]) performs exactly these operations.
    #[inline(always)]
    pub fn intersect_edges(
        p0: Vec3,
        e1: Vec3,
        e2: Vec3,
        n: Vec3,
        o: Vec3,
        d: Vec3,
        t_max: f32,
    ) -> Option<(f32, f32, f32)> {
        let c = p0 - o;
        let r = c.cross(d);
        let den = d.dot(n);
        let (sign, abs) = (den.signum(), den.abs());
        let u = e2.dot(r) * sign;
        let v = -e1.dot(r) * sign;
        let tn = c.dot(n) * sign;
        let inside = den != 0.0 && u >= 0.0 && v >= 0.0 && u + v <= abs;
        if !(inside && tn > 0.0 && tn < abs * t_max) {
            return None;
        }
        let t = tn / abs;
        (t > 0.0 && t < t_max).then(|| (t, u / abs, v / abs))
    }

    pub fn point(&self, b1: f32, b2: f32) -> SurfacePoint {
        self.point_with_normal(b1, b2, self.cross().normalize())
    }

    /// [`Triangle::point`] given the triangle's unit geometric normal `ng` (as computed there).
    #[inline(always)]
    pub fn point_with_normal(&self, b1: f32, b2: f32, ng: Vec3) -> SurfacePoint {
        let b0 = 1.0 - b1 - b2;
        let p = self.p[0] * b0 + self.p[1] * b1 + self.p[2] * b2;
        let ns = match self.n {
            Some(n) => {
                let ns = (n[0] * b0 + n[1] * b1 + n[2] * b2).normalize_or_zero();
                if ns == Vec3::ZERO {
                    ng
                } else if ns.dot(ng) < 0.0 {
                    -ns
                } else {
                    ns
                }
            }
            None => ng,
        };
        SurfacePoint { p, ng, ns }
    }

    /// Uniform by area (Osada et al.'s square-root warp).
    pub fn sample(&self, u: Vec2) -> SurfacePoint {
        let (b1, b2) = Self::sample_barycentrics(u);
        self.point(b1, b2)
    }

    /// The barycentrics of `p[1]` and `p[2]` of [`Triangle::sample`].
    #[inline]
    pub fn sample_barycentrics(u: Vec2) -> (f32, f32) {
        let su = u.x.sqrt();
        (su * (1.0 - u.y), su * u.y)
    }
}

impl Sphere {
    pub fn area(&self) -> f32 {
        4.0 * std::f32::consts::PI * self.radius * self.radius
    }

    /// Nearest root in `(0, t_max)`, solved in a numerically careful form.
    #[inline]
    pub fn intersect(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<f32> {
        let f = o - self.center;
        let b = f.dot(d);
        // Discriminant as in Ray Tracing Gems ch. 7: r² − |f − (f·d)d|², exact for small hits.
        let l = f - b * d;
        let disc = self.radius * self.radius - l.length_squared();
        if disc < 0.0 {
            return None;
        }
        let c = f.length_squared() - self.radius * self.radius;
        let q = -b - b.signum() * disc.sqrt();
        let (mut t0, mut t1) = (c / q, q);
        if q == 0.0 {
            t0 = 0.0;
            t1 = 0.0;
        }
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        if t0 > 0.0 && t0 < t_max {
            Some(t0)
        } else if t1 > 0.0 && t1 < t_max {
            Some(t1)
        } else {
            None
        }
    }

    pub fn point_at(&self, p: Vec3) -> SurfacePoint {
        let out = (p - self.center).normalize();
        let n = if self.inward { -out } else { out };
        // Re-project onto the surface to keep the point within float error of it.
        let p = self.center + out * self.radius;
        SurfacePoint { p, ng: n, ns: n }
    }

    pub fn sample(&self, u: Vec2) -> SurfacePoint {
        let z = 1.0 - 2.0 * u.x;
        let r = (1.0 - z * z).max(0.0).sqrt();
        let phi = 2.0 * std::f32::consts::PI * u.y;
        let dir = Vec3::new(r * phi.cos(), r * phi.sin(), z);
        self.point_at(self.center + dir * self.radius)
    }
}

impl Shape {
    pub fn area(&self) -> f32 {
        match self {
            Shape::Triangle(t) => t.area(),
            Shape::Sphere(s) => s.area(),
        }
    }

    #[inline]
    pub fn intersect_t(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<f32> {
        match self {
            Shape::Triangle(tri) => tri.intersect(o, d, t_max).map(|h| h.0),
            Shape::Sphere(s) => s.intersect(o, d, t_max),
        }
    }

    /// A point uniformly distributed by area; its density is `1 / area()`.
    pub fn sample(&self, u: Vec2) -> SurfacePoint {
        match self {
            Shape::Triangle(t) => t.sample(u),
            Shape::Sphere(s) => s.sample(u),
        }
    }

    pub fn bounds(&self) -> (Vec3, Vec3) {
        match self {
            Shape::Triangle(t) => (
                t.p[0].min(t.p[1]).min(t.p[2]),
                t.p[0].max(t.p[1]).max(t.p[2]),
            ),
            Shape::Sphere(s) => (
                s.center - Vec3::splat(s.radius),
                s.center + Vec3::splat(s.radius),
            ),
        }
    }
}

//! The BVH against brute force: for 10^4 random rays over a few thousand random triangles and
//! spheres, the closest hit is the same primitive at the same distance (the same bits: the
//! BVH's four-lane triangle test performs the scalar test's operations), and occlusion queries
//! agree with the closest hit; rays lying in the planes of axis-aligned boxes, and hits nearer
//! than any fixed epsilon, are found. Deterministic (fixed seeds).

use geometry::{Accel, Ray, RayCounts, RayKind, Shape, Sphere, Triangle, Vec3};

struct Rng(u64);
impl Rng {
    fn f(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9e3779b97f4a7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    }
    fn v(&mut self, lo: f32, hi: f32) -> Vec3 {
        Vec3::new(self.f(), self.f(), self.f()) * (hi - lo) + Vec3::splat(lo)
    }
    fn dir(&mut self) -> Vec3 {
        loop {
            let v = self.v(-1.0, 1.0);
            if v.length_squared() > 1e-4 && v.length_squared() <= 1.0 {
                return v.normalize();
            }
        }
    }
}

fn random_scene(rng: &mut Rng) -> Vec<Shape> {
    let mut shapes = Vec::new();
    for _ in 0..3000 {
        let c = rng.v(-10.0, 10.0);
        let s = 0.2 + rng.f();
        let t = Triangle::new(c + rng.v(-s, s), c + rng.v(-s, s), c + rng.v(-s, s));
        if t.area() > 1e-3 {
            shapes.push(Shape::Triangle(t));
        }
    }
    for _ in 0..500 {
        shapes.push(Shape::Sphere(Sphere {
            center: rng.v(-10.0, 10.0),
            radius: 0.05 + 0.5 * rng.f(),
            inward: rng.f() < 0.5,
        }));
    }
    shapes
}

fn brute(shapes: &[Shape], ray: &Ray) -> Option<(f32, u32)> {
    let mut best: Option<(f32, u32)> = None;
    for (i, s) in shapes.iter().enumerate() {
        if let Some(t) = s.intersect_t(ray.o, ray.d, ray.t_max)
            && best.is_none_or(|b| t < b.0)
        {
            best = Some((t, i as u32));
        }
    }
    best
}

#[test]
fn closest_hit_and_occlusion_agree_with_brute_force() {
    let mut rng = Rng(42);
    let shapes = random_scene(&mut rng);
    let accel = Accel::new(shapes.clone());
    let mut counts = RayCounts::default();
    let (mut hits, mut misses) = (0, 0);
    for _ in 0..10_000 {
        let ray = Ray::new(rng.v(-12.0, 12.0), rng.dir());
        let b = brute(&shapes, &ray);
        let h = accel.intersect(&ray, RayKind::Camera, &mut counts);
        match (b, h) {
            (None, None) => misses += 1,
            (Some((t, prim)), Some(hit)) => {
                hits += 1;
                if hit.prim == prim {
                    assert_eq!(
                        hit.t.to_bits(),
                        t.to_bits(),
                        "t {} vs brute force {t}",
                        hit.t
                    );
                }
                assert!(
                    (hit.t - t).abs() <= 1e-5 * t.max(1.0),
                    "t {} vs brute force {t}",
                    hit.t
                );
                // Equal distances (within 1e-5) may come from different primitives.
                if hit.prim != prim {
                    let other = shapes[hit.prim as usize].intersect_t(ray.o, ray.d, f32::INFINITY);
                    assert!(
                        other.is_some_and(|o| (o - t).abs() <= 1e-5 * t.max(1.0)),
                        "primitive {} vs {prim}",
                        hit.prim
                    );
                }
                // Occlusion: blocked just beyond the hit, free just before it.
                let beyond = Ray::with_max(ray.o, ray.d, t * 1.001);
                assert!(
                    !accel.unoccluded(&beyond, &mut counts),
                    "occlusion missed a hit at t = {t}"
                );
                if t > 1e-3 {
                    let before = Ray::with_max(ray.o, ray.d, t * 0.999);
                    assert!(
                        accel.unoccluded(&before, &mut counts),
                        "occlusion reported a hit before t = {t}"
                    );
                }
            }
            (b, h) => panic!("brute force {b:?} vs BVH {h:?}"),
        }
    }
    assert!(
        hits > 2000 && misses > 500,
        "{hits} hits, {misses} misses: the test scene is unbalanced"
    );
    assert_eq!(counts.camera, 10_000);
}

/// Unit squares on the integer grid planes of a 4³ lattice (every box of the BVH lies on grid
/// planes) and axis-aligned rays from grid and half-grid points, whose direction has exact
/// zeros (of both signs): the slab test meets `0 · ∞` on every axis the ray does not move
/// along, and the ray runs along triangle edges and box faces. The BVH must find what brute
/// force finds.
#[test]
fn rays_in_box_planes_agree_with_brute_force() {
    let mut shapes = Vec::new();
    for a in 0..4 {
        for b in 0..4 {
            for c in 0..5 {
                let (a, b, c) = (a as f32, b as f32, c as f32);
                for axis in 0..3 {
                    let p = |u: f32, v: f32| match axis {
                        0 => Vec3::new(c, a + u, b + v),
                        1 => Vec3::new(a + u, c, b + v),
                        _ => Vec3::new(a + u, b + v, c),
                    };
                    if (a + b + c) as i32 % 3 == axis {
                        shapes.push(Shape::Triangle(Triangle::new(
                            p(0., 0.),
                            p(1., 0.),
                            p(1., 1.),
                        )));
                        shapes.push(Shape::Triangle(Triangle::new(
                            p(0., 0.),
                            p(1., 1.),
                            p(0., 1.),
                        )));
                    }
                }
            }
        }
    }
    let accel = Accel::new(shapes.clone());
    let mut counts = RayCounts::default();
    let (mut rays, mut hits) = (0, 0);
    let coords = [-0.5f32, 0.0, 0.5, 1.0, 1.5, 2.0, 3.5, 4.0];
    for &x in &coords {
        for &y in &coords {
            for &z in &coords {
                for axis in 0..3 {
                    for sign in [1.0f32, -1.0] {
                        let mut d = Vec3::new(-0.0, 0.0, -0.0) * sign;
                        d[axis] = sign;
                        let ray = Ray::new(Vec3::new(x, y, z), d);
                        let b = brute(&shapes, &ray);
                        let h = accel.intersect(&ray, RayKind::Camera, &mut counts);
                        rays += 1;
                        hits += b.is_some() as usize;
                        assert_eq!(
                            h.map(|h| h.t),
                            b.map(|b| b.0),
                            "ray from ({x}, {y}, {z}) along {d}"
                        );
                        if let Some((t, _)) = b {
                            let beyond = Ray::with_max(ray.o, ray.d, t * 1.001 + 1e-3);
                            assert!(!accel.unoccluded(&beyond, &mut counts));
                        }
                    }
                }
            }
        }
    }
    assert!(
        hits > rays / 4,
        "{hits} of {rays} rays hit: the lattice is too sparse"
    );
}

/// The slab test relies on its lanes' `max`/`min` (`geometry::lanes::F8`: AVX, or glam's
/// `Vec4` without AVX) returning their second operand where the first is NaN
/// (`a > b ? a : b`), on every backend; lanes that changed this would make rays lying in box
/// planes miss.
#[test]
fn glam_min_max_keep_the_second_operand_over_nan() {
    use geometry::lanes::F8;
    use glam::Vec4;
    let nan = Vec4::splat(f32::NAN);
    assert_eq!(nan.max(Vec4::ONE), Vec4::ONE);
    assert_eq!(nan.min(Vec4::ONE), Vec4::ONE);
    assert_eq!(Vec4::ZERO.max(Vec4::ONE), Vec4::ONE);
    assert_eq!(Vec4::ZERO.min(Vec4::ONE), Vec4::ZERO);
    let (nan, one) = (F8::splat(f32::NAN), F8::splat(1.0));
    assert_eq!(nan.max(one), one);
    assert_eq!(nan.min(one), one);
    assert_eq!(F8::ZERO.max(one), one);
    assert_eq!(F8::ZERO.min(one), F8::ZERO);
}

/// Hits at 10⁻⁶ and 10⁻⁸ (a fixed minimum distance in the traversal would miss them).
#[test]
fn very_near_hits_are_found() {
    let mut counts = RayCounts::default();
    for t in [1e-6f32, 1e-8] {
        let tri = Triangle::new(
            Vec3::new(-1.0, -1.0, t),
            Vec3::new(1.0, -1.0, t),
            Vec3::new(0.0, 1.0, t),
        );
        let accel = Accel::new(vec![Shape::Triangle(tri)]);
        let ray = Ray::new(Vec3::ZERO, Vec3::Z);
        let h = accel.intersect(&ray, RayKind::Camera, &mut counts);
        assert!(
            h.is_some_and(|h| (h.t - t).abs() <= 1e-6 * t),
            "t = {t}: {h:?}"
        );
        assert!(!accel.unoccluded(&ray, &mut counts));
    }
}

#[test]
fn empty_and_single_primitive_scenes() {
    let mut counts = RayCounts::default();
    let empty = Accel::new(Vec::new());
    let ray = Ray::new(Vec3::ZERO, Vec3::Z);
    assert!(
        empty
            .intersect(&ray, RayKind::Camera, &mut counts)
            .is_none()
    );
    assert!(empty.unoccluded(&ray, &mut counts));
    let one = Accel::new(vec![Shape::Sphere(Sphere {
        center: Vec3::new(0.0, 0.0, 5.0),
        radius: 1.0,
        inward: false,
    })]);
    let h = one.intersect(&ray, RayKind::Camera, &mut counts).unwrap();
    assert!((h.t - 4.0).abs() < 1e-5);
    let sp = one.surface_point(&ray, &h);
    assert!((sp.ng - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-5);
}

/// The k-th triangle of a test input.
type TriangleAt = fn(usize) -> Triangle;

/// Inputs on which a bottom-up (nearest-neighbour) build degenerates into a chain: 10^5
/// coincident triangles, 10^5 nested ones (every union is the larger box) and 10^5 whose
/// sizes grow geometrically. Each builds in well under 2 s (about 0.2 s here) with a
/// logarithmic depth that the traversal stack holds, and closest-hit and occlusion queries
/// stay exact.
#[test]
fn degenerate_inputs_build_in_n_log_n_with_bounded_depth() {
    let n = 100_000;
    let cases: [(&str, TriangleAt); 3] = [
        ("coincident", |_| {
            Triangle::new(Vec3::ZERO, Vec3::X, Vec3::Y)
        }),
        ("nested", |k| {
            let s = (k + 1) as f32;
            Triangle::new(Vec3::ZERO, Vec3::X * s, Vec3::Y * s)
        }),
        ("geometric", |k| {
            let s = 1.0001f32.powi(k as i32);
            Triangle::new(Vec3::ZERO, Vec3::X * s, Vec3::Y * s)
        }),
    ];
    let mut rng = Rng(7);
    let mut depths = Vec::new();
    for (name, tri) in cases {
        let shapes: Vec<Shape> = (0..n).map(|k| Shape::Triangle(tri(k))).collect();
        let t0 = std::time::Instant::now();
        let accel = Accel::new(shapes.clone());
        let secs = t0.elapsed().as_secs_f64();
        assert!(
            secs < 2.0,
            "{name}: BVH build of {n} triangles took {secs:.2} s"
        );
        let wide = accel.bvh();
        assert!(
            wide.depth() <= geometry::wide_bvh::MAX_DEPTH,
            "{name}: wide BVH depth {}",
            wide.depth()
        );
        // Every primitive in one leaf, boxes enclosing their contents, depth as recorded.
        wide.check(&shapes)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let mut counts = RayCounts::default();
        for _ in 0..50 {
            let o = Vec3::new(rng.f() * 0.5, rng.f() * 0.5, 1.0);
            let ray = Ray::new(o, Vec3::new(0.0, 0.0, -1.0));
            let h = accel.intersect(&ray, RayKind::Camera, &mut counts);
            let b = brute(&shapes, &ray);
            assert_eq!(h.map(|h| h.t), b.map(|b| b.0), "{name}: closest hit");
            assert_eq!(
                accel.unoccluded(&ray, &mut counts),
                b.is_none(),
                "{name}: occlusion"
            );
        }
        depths.push(wide.depth());
    }
    // Trees deeper than 4 and than 10 levels traverse with the larger stacks (here 5, 8 and
    // 15 levels): both are exercised, the short one by every other test.
    assert!(
        depths.iter().any(|&d| (5..=10).contains(&d)) && depths.iter().any(|&d| d > 10),
        "depths {depths:?}"
    );
}

/// Ray–shape precision: spheres of radius 10⁻³, 1 and 10³ (near and far from the origin) and
/// triangles 10⁴ away from it. Hit distances match an f64 solve, and rays spawned from a hit
/// (outwards, and into a sphere) never re-hit the surface they leave.
#[test]
fn hits_are_precise_and_spawned_rays_do_not_rehit() {
    let mut rng = Rng(99);
    let mut counts = RayCounts::default();
    for (radius, center) in [
        (1e-3f32, Vec3::ZERO),
        (1.0, Vec3::new(3.0, -2.0, 1.0)),
        (1e3, Vec3::new(2e3, -1e3, 5e2)),
        (1e-3, Vec3::new(10.0, 10.0, 10.0)),
    ] {
        let sphere = Sphere {
            center,
            radius,
            inward: false,
        };
        let accel = Accel::new(vec![Shape::Sphere(sphere)]);
        for _ in 0..2000 {
            let target = center + rng.dir() * radius;
            let o = center + rng.dir() * (3.0 * radius);
            let d = (target - o).normalize();
            let Some(h) = accel.intersect(&Ray::new(o, d), RayKind::Camera, &mut counts) else {
                continue; // the sampled target was on the far side; a miss is fine
            };
            // f64 solve of |o + t d − c|² = r².
            let (o64, d64, c64) = (o.as_dvec3(), d.as_dvec3(), center.as_dvec3());
            let oc = o64 - c64;
            let b = oc.dot(d64);
            let disc = b * b - (oc.length_squared() - (radius as f64).powi(2));
            let t64 = -b - disc.max(0.0).sqrt();
            // Near the silhouette the root is ill-conditioned (dt/d(disc) is unbounded), for
            // any precision: compare where the ray meets the sphere at more than ~18°.
            if disc > 0.1 * (radius as f64).powi(2) {
                assert!(
                    ((h.t as f64) - t64).abs() <= 1e-5 * t64.abs() + 1e-6 * radius as f64,
                    "r {radius}: t {} vs f64 {t64}",
                    h.t
                );
            }
            let sp = accel.surface_point(&Ray::new(o, d), &h);
            // Outwards: nothing to hit (a convex surface).
            let mut out = rng.dir();
            if out.dot(sp.ng) < 0.0 {
                out = -out;
            }
            let r = geometry::spawn_ray(sp.p, sp.ng, out);
            assert!(
                accel.intersect(&r, RayKind::Camera, &mut counts).is_none(),
                "r {radius}: a ray leaving the sphere hit it again"
            );
            // Inwards: the far side (the far root of an f64 solve from the spawned origin),
            // not the point left; compared away from grazing, where the root is well
            // conditioned.
            let inward = -out;
            let r = geometry::spawn_ray(sp.p, sp.ng, inward);
            let far = accel.intersect(&r, RayKind::Camera, &mut counts);
            let oc = r.o.as_dvec3() - c64;
            let b = oc.dot(inward.as_dvec3());
            let disc = b * b - (oc.length_squared() - (radius as f64).powi(2));
            let t_far = -b + disc.max(0.0).sqrt();
            if t_far > 0.3 * radius as f64 {
                let t = far.map_or(0.0, |h| h.t) as f64;
                assert!(
                    (t - t_far).abs() <= 1e-4 * t_far + 1e-6 * radius as f64,
                    "r {radius}: a ray into the sphere hit at {t}, the far side is at {t_far}"
                );
            }
        }
    }
    // Triangles far from the origin.
    for offset in [Vec3::splat(1e4), Vec3::new(-3e4, 2e4, 1e4)] {
        let tri = Triangle::new(
            offset,
            offset + Vec3::new(1.0, 0.0, 0.2),
            offset + Vec3::new(0.1, 1.0, -0.3),
        );
        let accel = Accel::new(vec![Shape::Triangle(tri)]);
        let n = tri.cross().normalize();
        for _ in 0..2000 {
            let (a, b) = (rng.f(), rng.f());
            let (a, b) = if a + b > 1.0 {
                (1.0 - a, 1.0 - b)
            } else {
                (a, b)
            };
            let target = tri.p[0] + (tri.p[1] - tri.p[0]) * a + (tri.p[2] - tri.p[0]) * b;
            let side = if rng.f() < 0.5 { 1.0 } else { -1.0 };
            let o = target + (n * side + rng.dir() * 0.5).normalize() * 2.0;
            let d = (target - o).normalize();
            let Some(h) = accel.intersect(&Ray::new(o, d), RayKind::Camera, &mut counts) else {
                continue; // grazing or outside after rounding
            };
            let t64 = ((target.as_dvec3() - o.as_dvec3()).dot(n.as_dvec3()))
                / d.as_dvec3().dot(n.as_dvec3());
            // Within a few units in the last place of the coordinates (≈ 10⁻³ at 10⁴).
            let ulp = (f32::EPSILON * offset.abs().max_element()) as f64;
            assert!(
                ((h.t as f64) - t64).abs() <= 8.0 * ulp,
                "far triangle: t {} vs f64 {t64}",
                h.t
            );
            let sp = accel.surface_point(&Ray::new(o, d), &h);
            for dir in [-d, d.reflect(n)] {
                let r = geometry::spawn_ray(sp.p, sp.ng, dir);
                assert!(
                    accel.intersect(&r, RayKind::Camera, &mut counts).is_none(),
                    "far triangle: a spawned ray re-hit it"
                );
            }
            // Through the triangle (refraction-like): must not re-hit either.
            let r = geometry::spawn_ray(sp.p, sp.ng, d);
            assert!(accel.intersect(&r, RayKind::Camera, &mut counts).is_none());
        }
    }
}

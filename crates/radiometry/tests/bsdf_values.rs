//! The materials' values at chosen directions against the formulas of their doc comments,
//! written out here: Lambert, the modified Phong BRDF (value, mixture density, lobe choice,
//! the clamped lobe at n = 0, coloured lobe probabilities by luminance), the mirror, the glass
//! interface (Fresnel-weighted choice of reflection or refraction, Snell's law, the η² factor
//! and η scale in radiance mode only, total internal reflection), the `Bsdf` dispatch and the
//! shading-normal correction, and the polynomial sine and cosine of the concentric disk map
//! (within 1.2·10⁻⁷, an f32 unit in the last place at 1, of the f64 functions). Pure
//! arithmetic: deterministic, no statistical false positives.
//! Complements `chi2.rs` and `reciprocity_energy.rs` (distributions and energy); found missing
//! by mutation testing (`docs/testing.md`).

use glam::{Vec2, Vec3};
use radiometry::bsdf::{
    Bsdf, Glass, Lambert, Mirror, Phong, TransportMode, fresnel_dielectric,
    shading_normal_correction,
};
use radiometry::spectrum::Spectrum;
use radiometry::{Frame, warp};
use std::f32::consts::PI;

fn close(a: f32, b: f32, rel: f32) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-30)
}

fn close3(a: Vec3, b: Vec3, rel: f32) -> bool {
    (0..3).all(|i| close(a[i], b[i], rel) || (a[i] - b[i]).abs() < 1e-7)
}

fn lum(s: Spectrum) -> f32 {
    0.2126 * s.x + 0.7152 * s.y + 0.0722 * s.z
}

const MODES: [TransportMode; 2] = [TransportMode::Radiance, TransportMode::Importance];

#[test]
fn lambert_values() {
    let albedo = Spectrum::new(0.2, 0.5, 0.8);
    let l = Lambert { albedo };
    let b = Bsdf::Lambert(l);
    let wo = Vec3::new(0.3, -0.4, 0.7).normalize();
    let wi = Vec3::new(-0.5, 0.1, 0.4).normalize();
    for mode in MODES {
        assert_eq!(b.eval(wo, wi, mode), albedo / PI);
        assert_eq!(b.eval(wo, -wi, mode), Spectrum::ZERO, "wi below");
        assert_eq!(b.eval(-wo, wi, mode), Spectrum::ZERO, "wo below");
        assert_eq!(b.eval(-wo, -wi, mode), Spectrum::ZERO, "both below");
    }
    // Exactly tangent directions scatter nothing either.
    for mode in MODES {
        assert_eq!(b.eval(Vec3::X, wi, mode), Spectrum::ZERO, "wo tangent");
        assert_eq!(b.eval(wo, Vec3::Y, mode), Spectrum::ZERO, "wi tangent");
    }
    assert!(close(b.pdf(wo, wi), wi.z / PI, 1e-6));
    assert_eq!(b.pdf(-wo, wi), 0.0, "wo below");
    assert_eq!(b.pdf(Vec3::new(1.0, 0.0, 0.0), wi), 0.0, "wo tangent");
    for (k, u) in [(0.1, 0.2), (0.7, 0.9), (0.45, 0.01)]
        .into_iter()
        .enumerate()
    {
        let u = Vec2::new(u.0, u.1);
        let s = b
            .sample(wo, u, 0.3, TransportMode::Radiance)
            .expect("a sample");
        assert_eq!(s.wi, warp::cosine_hemisphere(u), "sample {k}");
        assert!(close(s.pdf, s.wi.z / PI, 1e-6));
        assert_eq!(s.f, albedo / PI);
        assert!(!s.delta && s.eta_scale == 1.0);
        assert!(
            b.sample(-wo, u, 0.3, TransportMode::Radiance).is_none(),
            "wo below"
        );
        assert!(
            b.sample(Vec3::X, u, 0.3, TransportMode::Radiance).is_none(),
            "wo tangent"
        );
    }
    assert_eq!(b.albedo(wo), albedo);
    assert!(b.reads_cosines_only() && !b.is_delta());
    assert_eq!(b.specularity(3.0), 0.0);
}

/// `f = kd/π + ks (n+2)/(2π) cosⁿα`, `pdf = (1−ps) cos θi/π + ps (n+1)/(2π) cosⁿα` with
/// `ps = lum(ks)/(lum(kd)+lum(ks))` and α the angle to the mirror direction of wo.
fn phong_by_hand(kd: Spectrum, ks: Spectrum, n: f32, wo: Vec3, wi: Vec3) -> (Spectrum, f32) {
    if wo.z <= 0.0 || wi.z <= 0.0 {
        return (Spectrum::ZERO, 0.0);
    }
    let r = Vec3::new(-wo.x, -wo.y, wo.z);
    let c = r.dot(wi);
    let lobe = if c > 0.0 { c.min(1.0).powf(n) } else { 0.0 };
    let ps = lum(ks) / (lum(kd) + lum(ks));
    let f = kd / PI + ks * ((n + 2.0) / (2.0 * PI) * lobe);
    let pdf = (1.0 - ps) * wi.z / PI + ps * (n + 1.0) / (2.0 * PI) * lobe;
    (f, pdf)
}

#[test]
fn phong_values() {
    let (kd, ks) = (Spectrum::new(0.2, 0.3, 0.1), Spectrum::new(0.5, 0.4, 0.6));
    let wo = Vec3::new(0.3, -0.2, 0.9).normalize();
    for n in [0.0f32, 1.0, 12.0, 150.0] {
        let p = Phong::new(kd, ks, n).unwrap();
        let b = Bsdf::Phong(p);
        let ps = lum(ks) / (lum(kd) + lum(ks));
        assert!(close(p.glossy_probability(), ps, 1e-6));
        let r = Vec3::new(-wo.x, -wo.y, wo.z);
        let frame = Frame::from_z(r);
        // Directions near the mirror direction, off it, below the horizon and opposite it.
        let dirs = [
            r,
            frame.to_world(Vec3::new(0.2, 0.1, 0.97).normalize()),
            frame.to_world(Vec3::new(-0.5, 0.3, 0.8).normalize()),
            Vec3::new(-0.9, 0.1, 0.2).normalize(),
            Vec3::new(0.2, 0.3, -0.9).normalize(),
            Vec3::new(wo.x, wo.y, 0.05).normalize(),
        ];
        for (k, wi) in dirs.into_iter().enumerate() {
            let (f, pdf) = phong_by_hand(kd, ks, n, wo, wi);
            for mode in MODES {
                let got = b.eval(wo, wi, mode);
                assert!(close3(got, f, 2e-5), "n {n} dir {k}: f {got} vs {f}");
            }
            let got = b.pdf(wo, wi);
            assert!(
                close(got, pdf, 2e-5) || (got - pdf).abs() < 1e-9,
                "n {n} dir {k}: pdf {got} vs {pdf}"
            );
            // Reciprocal in value, one-sided in both arguments.
            assert!(close3(b.eval(wi, wo, TransportMode::Radiance), f, 2e-5) || wi.z <= 0.0);
            assert_eq!(b.eval(-wo, wi, TransportMode::Radiance), Spectrum::ZERO);
            assert_eq!(b.pdf(-wo, wi), 0.0);
        }
        // Sampling: the glossy lobe around the mirror direction for uc < ps, else the cosine
        // lobe; f and pdf are the full mixture's at the sampled direction.
        for (k, (u, uc)) in [
            (Vec2::new(0.3, 0.6), 0.5 * ps),
            (Vec2::new(0.8, 0.1), 0.999 * ps),
            (Vec2::new(0.3, 0.6), ps + 0.5 * (1.0 - ps)),
            (Vec2::new(0.05, 0.95), 1.001 * ps),
        ]
        .into_iter()
        .enumerate()
        {
            let want_wi = if uc < ps {
                frame.to_world(warp::cos_power_lobe(u, n))
            } else {
                warp::cosine_hemisphere(u)
            };
            let s = b.sample(wo, u, uc, TransportMode::Radiance);
            if want_wi.z <= 0.0 {
                assert!(s.is_none(), "n {n} sample {k}: below the horizon");
                continue;
            }
            let s = s.expect("a sample above the horizon");
            assert!(
                close3(s.wi, want_wi, 1e-5),
                "n {n} sample {k}: {} vs {want_wi}",
                s.wi
            );
            let (f, pdf) = phong_by_hand(kd, ks, n, wo, s.wi);
            assert!(close3(s.f, f, 2e-5), "n {n} sample {k}: f {} vs {f}", s.f);
            assert!(
                close(s.pdf, pdf, 2e-5),
                "n {n} sample {k}: pdf {} vs {pdf}",
                s.pdf
            );
            assert!(!s.delta && s.eta_scale == 1.0);
        }
        assert!(
            b.sample(-wo, Vec2::new(0.3, 0.3), 0.1, TransportMode::Radiance)
                .is_none()
        );
        assert_eq!(b.albedo(wo), kd + ks);
        assert!(!b.reads_cosines_only() && !b.is_delta());
        // σ = ps · n/(n + n0).
        for n0 in [0.5f32, 10.0, 1000.0] {
            let want = ps * n / (n + n0);
            assert!(close(b.specularity(n0), want, 1e-5), "σ(n {n}, n0 {n0})");
        }
    }
    // A glossy sample below the horizon: wo at grazing angle, broad lobe, sample far from the
    // mirror direction.
    let p = Phong::new(Spectrum::ZERO, Spectrum::splat(0.9), 1.0).unwrap();
    let grazing = Vec3::new(0.99, 0.0, 0.141).normalize();
    let below = (0..50)
        .filter(|&i| {
            let u = Vec2::new((i as f32 + 0.5) / 50.0, 0.37);
            let wi = Frame::from_z(Vec3::new(-grazing.x, -grazing.y, grazing.z))
                .to_world(warp::cos_power_lobe(u, 1.0));
            let s = p.sample(grazing, u, 0.2);
            assert_eq!(s.is_none(), wi.z <= 0.0, "u {u}");
            s.is_none()
        })
        .count();
    assert!(below > 0);
    // At n = 0 the lobe is still clamped at cos α = 0: wi = wo at 45° is exactly
    // perpendicular to the mirror direction (the products cancel exactly in f32), where the
    // glossy term vanishes (0⁰ would count it).
    let p0 = Phong::new(kd, ks, 0.0).unwrap();
    let w45 = Vec3::new(
        std::f32::consts::FRAC_1_SQRT_2,
        0.0,
        std::f32::consts::FRAC_1_SQRT_2,
    );
    assert_eq!(Vec3::new(-w45.x, -w45.y, w45.z).dot(w45), 0.0);
    assert!(
        close3(p0.eval(w45, w45), kd / PI, 1e-6),
        "{}",
        p0.eval(w45, w45)
    );
    // uc = ps exactly picks the diffuse lobe (glossy only for uc < ps).
    let p = Phong::new(kd, ks, 12.0).unwrap();
    let ps = p.glossy_probability();
    let u = Vec2::new(0.3, 0.6);
    let s = p.sample(wo, u, ps).unwrap();
    assert!(
        close3(s.wi, warp::cosine_hemisphere(u), 1e-6),
        "uc = ps: diffuse lobe"
    );
    // A purely glossy Phong sampled on the rim of its lobe (u.x = 0: cos α = 0, so the
    // density cos²⁰α vanishes) gives no sample rather than one of density 0.
    let rim = Phong::new(Spectrum::ZERO, Spectrum::splat(0.9), 20.0).unwrap();
    let mut above = 0;
    for k in 0..8 {
        let u = Vec2::new(0.0, k as f32 / 8.0);
        let wi =
            Frame::from_z(Vec3::new(-wo.x, -wo.y, wo.z)).to_world(warp::cos_power_lobe(u, 20.0));
        above += usize::from(wi.z > 0.0);
        assert!(
            rim.sample(wo, u, 0.5).is_none(),
            "rim sample {k} (wi.z = {})",
            wi.z
        );
    }
    assert!(above >= 2, "{above} rim directions above the horizon");
    // Black Phong: no lobe is preferred, nothing is specular.
    let black = Phong::new(Spectrum::ZERO, Spectrum::ZERO, 5.0).unwrap();
    assert_eq!(black.glossy_probability(), 0.0);
    assert_eq!(black.specularity(1.0), 0.0);
}

#[test]
fn mirror_values() {
    let r = Spectrum::new(0.9, 0.5, 0.2);
    let b = Bsdf::Mirror(Mirror::new(r).unwrap());
    let wo = Vec3::new(0.3, -0.4, 0.6).normalize();
    for mode in MODES {
        let s = b
            .sample(wo, Vec2::new(0.2, 0.7), 0.4, mode)
            .expect("a sample");
        assert_eq!(s.wi, Vec3::new(-wo.x, -wo.y, wo.z));
        assert!(close3(s.f, r / wo.z, 1e-6));
        assert_eq!((s.pdf, s.delta, s.eta_scale), (1.0, true, 1.0));
        assert!(
            b.sample(-wo, Vec2::new(0.2, 0.7), 0.4, mode).is_none(),
            "one-sided"
        );
        assert!(
            b.sample(Vec3::X, Vec2::new(0.2, 0.7), 0.4, mode).is_none(),
            "tangent"
        );
        assert_eq!(b.eval(wo, s.wi, mode), Spectrum::ZERO);
    }
    assert_eq!(b.pdf(wo, Vec3::new(-wo.x, -wo.y, wo.z)), 0.0);
    assert_eq!(b.albedo(wo), r);
    assert!(b.is_delta() && !b.reads_cosines_only());
    assert_eq!(b.specularity(5.0), 1.0);
}

/// Unpolarised Fresnel reflectance by hand, from the side of `wo` (`cos_i < 0`: inside).
fn fresnel_by_hand(cos_i: f64, eta: f64) -> f64 {
    let (c, e) = if cos_i < 0.0 {
        (-cos_i, 1.0 / eta)
    } else {
        (cos_i, eta)
    };
    let s2t = (1.0 - c * c) / (e * e);
    if s2t >= 1.0 {
        return 1.0;
    }
    let ct = (1.0 - s2t).sqrt();
    let rs = (c - e * ct) / (c + e * ct);
    let rp = (e * c - ct) / (e * c + ct);
    0.5 * (rs * rs + rp * rp)
}

#[test]
fn fresnel_values() {
    for eta in [1.5f32, 1.33, 2.4, 0.8] {
        for cos_i in [1.0f32, 0.9, 0.5, 0.2, 0.01, -0.01, -0.3, -0.7, -0.95, -1.0] {
            let got = fresnel_dielectric(cos_i, eta);
            let want = fresnel_by_hand(cos_i as f64, eta as f64) as f32;
            assert!(
                (got - want).abs() < 1e-5,
                "F({cos_i}, {eta}) = {got}, by hand {want}"
            );
        }
    }
    // Normal incidence: ((η−1)/(η+1))², from either side.
    let f0 = (0.5f32 / 2.5).powi(2);
    assert!(close(fresnel_dielectric(1.0, 1.5), f0, 1e-5));
    assert!(close(fresnel_dielectric(-1.0, 1.5), f0, 1e-5));
    // Total internal reflection inside glass beyond the critical angle (sin θc = 1/1.5).
    assert_eq!(fresnel_dielectric(-0.5, 1.5), 1.0);
    assert!(fresnel_dielectric(-0.8, 1.5) < 1.0);
    // Cosines past 1 are clamped.
    assert!(close(fresnel_dielectric(1.2, 1.5), f0, 1e-5));
}

#[test]
fn glass_values() {
    for eta in [1.5f32, 0.7] {
        let b = Bsdf::Glass(Glass::new(eta).unwrap());
        for wo in [
            Vec3::new(0.3, 0.1, 0.8).normalize(),
            Vec3::new(-0.2, 0.4, -0.85).normalize(),
            Vec3::new(0.6, -0.5, 0.2).normalize(),
        ] {
            let entering = wo.z > 0.0;
            let eta_rel = if entering { eta } else { 1.0 / eta };
            let cos_o = wo.z.abs();
            let f_r = fresnel_by_hand(wo.z as f64, eta as f64) as f32;
            for mode in MODES {
                // Reflection for uc < F.
                let s = b
                    .sample(wo, Vec2::new(0.5, 0.5), f_r * 0.9, mode)
                    .expect("reflection");
                assert_eq!(s.wi, Vec3::new(-wo.x, -wo.y, wo.z));
                assert!(
                    close(s.pdf, f_r, 1e-4),
                    "reflection pdf {} vs F {f_r}",
                    s.pdf
                );
                assert!(close3(s.f, Spectrum::splat(f_r / cos_o), 1e-4));
                assert!(s.delta && s.eta_scale == 1.0);
                if f_r >= 1.0 {
                    continue; // total internal reflection: no refraction
                }
                // Refraction for uc ≥ F (uc = F exactly included): Snell's law, the other
                // side, pdf 1 − F.
                let exact = fresnel_dielectric(wo.z, eta);
                let s = b
                    .sample(wo, Vec2::ZERO, exact, mode)
                    .expect("refraction at uc = F");
                assert!(s.wi.z * wo.z < 0.0, "uc = F refracts");
                let uc = f_r + 0.5 * (1.0 - f_r);
                let s = b
                    .sample(wo, Vec2::new(0.5, 0.5), uc, mode)
                    .expect("refraction");
                let sin2_t = (1.0 - cos_o * cos_o) / (eta_rel * eta_rel);
                let cos_t = (1.0 - sin2_t).sqrt();
                let sign = if entering { -1.0 } else { 1.0 };
                let want_wi = Vec3::new(-wo.x / eta_rel, -wo.y / eta_rel, sign * cos_t);
                assert!(close3(s.wi, want_wi, 1e-5), "{} vs {want_wi}", s.wi);
                assert!(close(s.wi.length(), 1.0, 1e-5));
                assert!(close(s.pdf, 1.0 - f_r, 1e-4));
                let (f, scale) = match mode {
                    TransportMode::Radiance => {
                        ((1.0 - f_r) / cos_t / (eta_rel * eta_rel), eta_rel * eta_rel)
                    }
                    TransportMode::Importance => ((1.0 - f_r) / cos_t, 1.0),
                };
                assert!(
                    close3(s.f, Spectrum::splat(f), 1e-4),
                    "{mode:?}: f {} vs {f}",
                    s.f
                );
                assert!(
                    close(s.eta_scale, scale, 1e-6),
                    "{mode:?}: η scale {}",
                    s.eta_scale
                );
                assert!(s.delta);
                // The sample's weight: 1, or 1/η_rel² for radiance.
                let weight = s.f.x * s.wi.z.abs() / s.pdf;
                let want = if mode == TransportMode::Radiance {
                    1.0 / (eta_rel * eta_rel)
                } else {
                    1.0
                };
                assert!(close(weight, want, 1e-4));
            }
        }
        // Total internal reflection from inside at a steep angle: reflection whatever uc.
        if eta > 1.0 {
            let wo = Vec3::new(0.8, 0.0, -0.6);
            let s = b
                .sample(wo, Vec2::ZERO, 0.999, TransportMode::Radiance)
                .unwrap();
            assert_eq!(s.wi, Vec3::new(-0.8, 0.0, -0.6));
            assert_eq!(s.pdf, 1.0);
        }
        for wo in [Vec3::X, Vec3::new(0.3, 0.2, f32::NAN)] {
            assert!(
                b.sample(wo, Vec2::ZERO, 0.5, TransportMode::Radiance)
                    .is_none()
            );
        }
        let (wo, wi) = (
            Vec3::new(0.1, 0.2, 0.9).normalize(),
            Vec3::new(-0.1, -0.2, 0.9).normalize(),
        );
        for mode in MODES {
            assert_eq!(b.eval(wo, wi, mode), Spectrum::ZERO);
        }
        assert_eq!(b.pdf(wo, wi), 0.0);
        assert_eq!(b.albedo(wo), Spectrum::ONE);
        assert!(b.is_delta() && !b.reads_cosines_only());
        assert_eq!(b.specularity(0.1), 1.0);
    }
}

/// `|wo·ns| |wi·ng| / (|wo·ng| |wi·ns|)`, and 0 where the denominator vanishes.
#[test]
fn shading_normal_correction_values() {
    let ng = Vec3::Z;
    let ns = Vec3::new(0.3, 0.0, 1.0).normalize();
    let wo = Vec3::new(0.5, 0.2, 0.6).normalize();
    let wi = Vec3::new(-0.4, 0.1, 0.7).normalize();
    let want = (wo.dot(ns).abs() * wi.dot(ng).abs()) / (wo.dot(ng).abs() * wi.dot(ns).abs());
    assert!(close(shading_normal_correction(wo, wi, ng, ns), want, 1e-6));
    assert!((want - 1.0).abs() > 0.05, "the example corrects something");
    // Swapping the directions inverts it; equal normals give 1.
    let swapped = shading_normal_correction(wi, wo, ng, ns);
    assert!(close(swapped * want, 1.0, 1e-5));
    assert_eq!(shading_normal_correction(wo, wi, ng, ng), 1.0);
    // Signs do not matter.
    assert!(close(
        shading_normal_correction(-wo, wi, ng, ns),
        want,
        1e-6
    ));
    // wo in the geometric tangent plane, or wi in the shading one: 0.
    assert_eq!(shading_normal_correction(Vec3::X, wi, ng, ns), 0.0);
    let tangent_s = Vec3::new(1.0, 0.0, -0.3).normalize();
    assert_eq!(shading_normal_correction(wo, tangent_s, ng, ns), 0.0);
}

/// `warp::sin_cos_quarter` against f64's sine and cosine on 2·10⁵ angles spanning
/// [−π/4, π/4] and at its ends, and the concentric map built on it: on the unit disk, and at
/// the polar angle the Shirley–Chiu formula gives.
#[test]
fn polynomial_sine_and_cosine_of_the_concentric_map() {
    let n = 100_000;
    let mut worst = 0.0f64;
    for i in -n..=n {
        let a = (PI / 4.0) * (i as f32 / n as f32);
        let (s, c) = warp::sin_cos_quarter(a);
        let a64 = a as f64;
        worst = worst
            .max((s as f64 - a64.sin()).abs())
            .max((c as f64 - a64.cos()).abs());
        assert!(s.abs() <= 1.0 && c <= 1.0 && c > 0.7, "{a}: {s} {c}");
    }
    assert!(worst < 1.2e-7, "largest error {worst:e}");
    for k in 0..=64 {
        for j in 0..=64 {
            let u = Vec2::new(k as f32 / 64.0, j as f32 / 64.0);
            let d = warp::concentric_disk(u);
            let o = 2.0 * u - Vec2::ONE;
            let (r, theta) = if o.x.abs() > o.y.abs() {
                (o.x, PI / 4.0 * (o.y / o.x))
            } else if o.y != 0.0 {
                (o.y, PI / 2.0 - PI / 4.0 * (o.x / o.y))
            } else {
                (0.0, 0.0)
            };
            assert!((d.length() - r.abs()).abs() < 1e-6, "{u}: {d}");
            let want = Vec2::new(r * theta.cos(), r * theta.sin());
            assert!((d - want).length() < 1e-6, "{u}: {d} vs {want}");
        }
    }
}

/// `Bsdf::one_sided` is what joinings rely on to drop directions below a vertex unevaluated:
/// a one-sided material's value and densities are zero as soon as either direction is not
/// above the surface (and a material that says otherwise, glass, does send light below).
#[test]
fn one_sided_materials_send_nothing_below() {
    let materials = [
        Bsdf::Lambert(Lambert {
            albedo: Spectrum::splat(0.7),
        }),
        Bsdf::Phong(Phong::new(Spectrum::splat(0.3), Spectrum::splat(0.5), 20.0).unwrap()),
        Bsdf::Phong(Phong::new(Spectrum::ZERO, Spectrum::splat(0.9), 1.0).unwrap()),
    ];
    let above = [
        Vec3::new(0.3, -0.2, 0.9).normalize(),
        Vec3::new(-0.7, 0.1, 0.05).normalize(),
        Vec3::Z,
    ];
    let below = [
        Vec3::new(0.3, -0.2, -0.9).normalize(),
        Vec3::new(0.6, 0.8, 0.0),
        Vec3::new(-0.2, 0.1, -1e-6).normalize(),
    ];
    for bsdf in &materials {
        assert!(bsdf.one_sided());
        for &a in &above {
            // Reflection above is not zero (so the zeros below are not trivial).
            assert!(
                bsdf.eval(a, above[0], TransportMode::Radiance)
                    .max_element()
                    > 0.0
            );
            for &b in &below {
                for mode in MODES {
                    assert_eq!(bsdf.eval(a, b, mode), Spectrum::ZERO);
                    assert_eq!(bsdf.eval(b, a, mode), Spectrum::ZERO);
                }
                assert_eq!((bsdf.pdf(a, b), bsdf.pdf(b, a)), (0.0, 0.0));
            }
        }
    }
    let glass = Bsdf::Glass(Glass::new(1.5).unwrap());
    assert!(!glass.one_sided() && !Bsdf::Mirror(Mirror::new(Spectrum::ONE).unwrap()).one_sided());
    let through = glass.sample(
        Vec3::Z,
        Vec2::new(0.5, 0.5),
        0.99,
        TransportMode::Importance,
    );
    assert!(
        through.is_some_and(|s| s.wi.z < 0.0),
        "glass refracts below"
    );
}

/// `Bsdf::eval_both_ways` and `Bsdf::pdf_both_ways` (one lobe term for Phong) give the bits of
/// `eval`, `pdf(wo, wi)` and `pdf(wi, wo)` for every material, on directions all over the
/// sphere (both below the surface, one, none; grazing; the mirror direction itself).
#[test]
fn both_ways_evaluations_are_the_separate_ones() {
    let materials = [
        Bsdf::Lambert(Lambert {
            albedo: Spectrum::new(0.7, 0.5, 0.2),
        }),
        Bsdf::Phong(Phong::new(Spectrum::splat(0.5), Spectrum::splat(0.15), 20.0).unwrap()),
        Bsdf::Phong(
            Phong::new(Spectrum::new(0.1, 0.2, 0.0), Spectrum::splat(0.8), 1000.0).unwrap(),
        ),
        Bsdf::Phong(Phong::new(Spectrum::ZERO, Spectrum::splat(0.9), 0.0).unwrap()),
        Bsdf::Mirror(Mirror::new(Spectrum::splat(0.9)).unwrap()),
        Bsdf::Glass(Glass::new(1.5).unwrap()),
    ];
    let mut dirs = Vec::new();
    let mut x = 0x2545f4914f6cdd1du64;
    let mut u = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 40) as f32 / (1u64 << 24) as f32
    };
    for _ in 0..2000 {
        dirs.push(warp::uniform_sphere(Vec2::new(u(), u())));
    }
    let o = Vec3::new(0.3, -0.4, 0.866).normalize();
    dirs.extend([
        o,
        Vec3::new(-o.x, -o.y, o.z),
        Vec3::Z,
        Vec3::X,
        Vec3::new(0.0, 0.6, 0.8),
    ]);
    let bits = |v: Spectrum| v.to_array().map(f32::to_bits);
    let mut compared = 0;
    for b in &materials {
        for pair in dirs.windows(2) {
            let (wo, wi) = (pair[0], pair[1]);
            for mode in [TransportMode::Radiance, TransportMode::Importance] {
                let (f, fwd, rev) = b.eval_both_ways(wo, wi, mode);
                assert_eq!(bits(f), bits(b.eval(wo, wi, mode)), "{b:?} {wo} {wi}");
                assert_eq!(fwd.to_bits(), b.pdf(wo, wi).to_bits(), "{b:?} {wo} {wi}");
                assert_eq!(rev.to_bits(), b.pdf(wi, wo).to_bits(), "{b:?} {wo} {wi}");
            }
            let (fwd, rev) = b.pdf_both_ways(wo, wi);
            assert_eq!(
                (fwd.to_bits(), rev.to_bits()),
                (b.pdf(wo, wi).to_bits(), b.pdf(wi, wo).to_bits())
            );
            compared += 1;
        }
        // The mirror pair: the lobe's peak.
        let (f, fwd, rev) =
            b.eval_both_ways(o, Vec3::new(-o.x, -o.y, o.z), TransportMode::Radiance);
        assert_eq!(
            bits(f),
            bits(b.eval(o, Vec3::new(-o.x, -o.y, o.z), TransportMode::Radiance))
        );
        assert_eq!(
            (fwd, rev),
            (
                b.pdf(o, Vec3::new(-o.x, -o.y, o.z)),
                b.pdf(Vec3::new(-o.x, -o.y, o.z), o)
            )
        );
    }
    assert_eq!(compared, materials.len() * (dirs.len() - 1));
}

//! Reciprocity, energy conservation and the delta materials (mirror, glass), plus the
//! validating constructors.
//!
//! Statistical checks use fixed seeds and bounds of `k_sigma()` standard errors, where the
//! number of checks (`statistical_checks()`, counted from the loop bounds below) sets `k` by
//! Bonferroni so that, if the code is correct, the chance that any of them fails (the
//! false-positive rate of the file) is at most `ALPHA` = 1 % (about 3800 checks, k ≈ 4.7).
//! Since the seeds are fixed, a run is reproducible (a false positive would be deterministic,
//! not flaky). The other checks are exact up to stated float tolerances.

mod common;

use common::{Rng, close, dir};
use glam::Vec3;
use radiometry::bsdf::{Bsdf, Glass, Lambert, Mirror, Phong, TransportMode, fresnel_dielectric};
use radiometry::spectrum::Spectrum;
use std::f64::consts::PI;

/// Family-wise false-positive rate of the statistical checks of this file.
const ALPHA: f64 = 0.01;

/// Phong energy test: (kd, ks) mixes with kd + ks = 1 in every channel (the limit) and one
/// below it, exponents and outgoing polar angles.
const PHONG_MIXES: [([f32; 3], [f32; 3]); 4] = [
    ([0.0; 3], [1.0; 3]),
    ([0.5; 3], [0.5; 3]),
    ([0.2, 0.5, 0.9], [0.8, 0.5, 0.1]),
    ([0.3, 0.1, 0.0], [0.4, 0.2, 0.6]),
];
const PHONG_EXPONENTS: [f32; 9] = [0.0, 1.0, 2.0, 5.0, 10.0, 30.0, 100.0, 300.0, 1000.0];
const PHONG_THETAS: [f64; 8] = [0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 85.0, 89.0];
const LAMBERT_THETAS: [f64; 3] = [0.0, 45.0, 89.0];
const GLASS_ETAS: [f32; 5] = [1.0, 1.33, 1.5, 2.4, 0.75];
/// Random outgoing directions per η and side in the glass energy test.
const GLASS_DIRECTIONS: usize = 200;

/// Every check of this file that can fail by chance.
fn statistical_checks() -> usize {
    let normal_thetas = PHONG_THETAS.iter().filter(|&&t| t == 0.0).count();
    // Phong: per channel, albedo ≤ 1 and ≤ bound at every angle, = bound at normal incidence.
    let phong =
        PHONG_MIXES.len() * PHONG_EXPONENTS.len() * 3 * (2 * PHONG_THETAS.len() + normal_thetas);
    let lambert = LAMBERT_THETAS.len() * 3;
    // Glass: the fraction of reflections per η, side and direction.
    let glass = GLASS_ETAS.len() * 2 * GLASS_DIRECTIONS;
    phong + lambert + glass
}

/// The bound in standard errors: two-sided level ALPHA / checks per check (Bonferroni; the
/// one-sided checks are then more conservative still).
fn k_sigma() -> f64 {
    use statrs::distribution::{ContinuousCDF, Normal};
    let per_check = ALPHA / statistical_checks() as f64;
    Normal::new(0.0, 1.0)
        .unwrap()
        .inverse_cdf(1.0 - per_check / 2.0)
}

fn phong(kd: [f32; 3], ks: [f32; 3], n: f32) -> Bsdf {
    Bsdf::Phong(Phong::new(Spectrum::from(kd), Spectrum::from(ks), n).unwrap())
}

#[test]
fn lambert_and_phong_are_reciprocal() {
    let materials = [
        Bsdf::Lambert(Lambert {
            albedo: Spectrum::new(0.8, 0.4, 0.1),
        }),
        phong([0.0; 3], [1.0; 3], 0.0),
        phong([0.5, 0.3, 0.2], [0.4, 0.6, 0.3], 1.0),
        phong([0.2; 3], [0.7; 3], 10.0),
        phong([0.0; 3], [0.9, 0.8, 0.7], 37.5),
        phong([0.1; 3], [0.8; 3], 100.0),
        phong([0.0; 3], [1.0; 3], 1000.0),
    ];
    let mut rng = Rng::new(11);
    for b in &materials {
        let mut nonzero = 0;
        for _ in 0..100_000 {
            let wo = rng.upper_hemisphere();
            // Half the pairs near the mirror direction so that narrow lobes are exercised.
            let wi = if rng.f32() < 0.5 {
                rng.upper_hemisphere()
            } else {
                let r = Vec3::new(-wo.x, -wo.y, wo.z);
                let j = Vec3::new(rng.f32() - 0.5, rng.f32() - 0.5, rng.f32() - 0.5) * 0.1;
                let w = (r + j).normalize();
                if w.z <= 0.0 {
                    continue;
                }
                w
            };
            let a = b.eval(wo, wi, TransportMode::Radiance);
            let c = b.eval(wi, wo, TransportMode::Radiance);
            if a.max_element() > 0.0 {
                nonzero += 1;
            }
            for ch in 0..3 {
                assert!(
                    close(a[ch], c[ch], 1e-5),
                    "{b:?}: f(wo,wi) = {a} but f(wi,wo) = {c} for wo = {wo}, wi = {wi}"
                );
            }
            // Importance transport evaluates the same reflection.
            assert_eq!(a, b.eval(wo, wi, TransportMode::Importance));
            // One-sided: nothing through or from below.
            let below = Vec3::new(wi.x, wi.y, -wi.z);
            assert_eq!(b.eval(wo, below, TransportMode::Radiance), Spectrum::ZERO);
            assert_eq!(b.eval(below, wo, TransportMode::Radiance), Spectrum::ZERO);
            assert_eq!(b.pdf(below, wi), 0.0);
            assert!(
                b.sample(below, rng.vec2(), rng.f32(), TransportMode::Radiance)
                    .is_none()
            );
        }
        assert!(nonzero > 10_000, "{b:?}: too few non-zero values tested");
    }
}

/// Monte Carlo estimate of the directional albedo `∫ f cos θi dωi` per channel:
/// (mean, standard error). Directions come from the BSDF's own sampling (validated against
/// `pdf` by `chi2.rs`), the integrand from `eval` and the density from `pdf`, so a wrong `f`
/// shows here even where `sample` agrees with itself.
fn albedo_estimate(b: &Bsdf, wo: Vec3, n: usize, rng: &mut Rng) -> ([f64; 3], [f64; 3]) {
    let mut s1 = [0.0f64; 3];
    let mut s2 = [0.0f64; 3];
    for _ in 0..n {
        if let Some(s) = b.sample(wo, rng.vec2(), rng.f32(), TransportMode::Radiance) {
            let f = b.eval(wo, s.wi, TransportMode::Radiance);
            let w = f * s.wi.z.abs() / b.pdf(wo, s.wi);
            for c in 0..3 {
                s1[c] += w[c] as f64;
                s2[c] += (w[c] as f64).powi(2);
            }
        }
    }
    let nf = n as f64;
    let mean = s1.map(|x| x / nf);
    let se = [0, 1, 2].map(|c| ((s2[c] / nf - mean[c] * mean[c]).max(0.0) / nf).sqrt());
    (mean, se)
}

#[test]
fn phong_conserves_energy_and_albedo_is_an_upper_bound() {
    let k_sigma = k_sigma();
    let mut rng = Rng::new(12);
    let mut worst = (f64::NEG_INFINITY, String::new());
    for (kd, ks) in PHONG_MIXES {
        for n in PHONG_EXPONENTS {
            let b = phong(kd, ks, n);
            for theta in PHONG_THETAS {
                let wo = dir(theta.to_radians(), 2.0 * PI * rng.f64());
                let (mean, se) = albedo_estimate(&b, wo, 100_000, &mut rng);
                let bound = b.albedo(wo);
                for c in 0..3 {
                    let tol = k_sigma * se[c] + 1e-5;
                    if mean[c] - 1.0 > worst.0 {
                        worst = (
                            mean[c] - 1.0,
                            format!(
                                "kd={kd:?} ks={ks:?} n={n} θo={theta}° channel {c}: {:.6} ± {:.6}",
                                mean[c], se[c]
                            ),
                        );
                    }
                    assert!(
                        mean[c] <= 1.0 + tol,
                        "kd={kd:?} ks={ks:?} n={n} θo={theta}°: albedo {:.6} ± {:.6} exceeds 1 \
                         (channel {c})",
                        mean[c],
                        se[c]
                    );
                    assert!(
                        mean[c] <= bound[c] as f64 + tol,
                        "kd={kd:?} ks={ks:?} n={n} θo={theta}°: albedo {:.6} ± {:.6} exceeds \
                         the bound albedo() = {} (channel {c})",
                        mean[c],
                        se[c],
                        bound[c]
                    );
                    // At normal incidence the bound kd + ks is exact: nothing is lost below the
                    // horizon, and the (n+2)/(2π) factor normalises cosⁿα cos θi to 1.
                    if theta == 0.0 {
                        assert!(
                            (mean[c] - bound[c] as f64).abs() <= tol + 1e-5,
                            "kd={kd:?} ks={ks:?} n={n}: normal-incidence albedo {:.6} ± {:.6} \
                             should equal kd + ks = {} (channel {c})",
                            mean[c],
                            se[c],
                            bound[c]
                        );
                    }
                }
            }
        }
    }
    eprintln!("largest albedo estimate over all Phong cases: {}", worst.1);
}

#[test]
fn lambert_albedo_is_exact() {
    let b = Bsdf::Lambert(Lambert {
        albedo: Spectrum::new(0.9, 0.5, 0.1),
    });
    let mut rng = Rng::new(13);
    for theta in LAMBERT_THETAS {
        let wo = dir(theta.to_radians(), 1.0);
        let (mean, se) = albedo_estimate(&b, wo, 20_000, &mut rng);
        for c in 0..3 {
            assert!(
                (mean[c] - b.albedo(wo)[c] as f64).abs() <= k_sigma() * se[c] + 1e-5,
                "Lambert albedo estimate {mean:?} vs {}",
                b.albedo(wo)
            );
        }
    }
}

#[test]
fn mirror_reflects_with_weight_r() {
    let r = Spectrum::new(0.9, 0.6, 0.3);
    let b = Bsdf::Mirror(Mirror::new(r).unwrap());
    assert!(b.is_delta());
    assert_eq!(b.specularity(10.0), 1.0);
    let mut rng = Rng::new(14);
    for _ in 0..10_000 {
        let wo = rng.upper_hemisphere();
        let s = b
            .sample(wo, rng.vec2(), rng.f32(), TransportMode::Radiance)
            .expect("mirror must reflect an upper-hemisphere wo");
        assert!(s.delta);
        assert_eq!(s.pdf, 1.0);
        assert_eq!(s.wi, Vec3::new(-wo.x, -wo.y, wo.z));
        let w = s.f * s.wi.z.abs() / s.pdf;
        for c in 0..3 {
            assert!(close(w[c], r[c], 1e-6), "weight {w} != r {r}");
        }
        assert_eq!(b.eval(wo, s.wi, TransportMode::Radiance), Spectrum::ZERO);
        assert_eq!(b.pdf(wo, s.wi), 0.0);
        // Importance transport: the same.
        assert_eq!(
            Some(s),
            b.sample(wo, rng.vec2(), rng.f32(), TransportMode::Importance)
        );
        // One-sided.
        let below = Vec3::new(wo.x, wo.y, -wo.z);
        assert!(
            b.sample(below, rng.vec2(), rng.f32(), TransportMode::Radiance)
                .is_none()
        );
    }
    assert_eq!(b.albedo(Vec3::Z), r);
}

/// Reference Fresnel reflectance by the sine/tangent forms (an independent formula):
/// `Rs = sin²(θi−θt)/sin²(θi+θt)`, `Rp = tan²(θi−θt)/tan²(θi+θt)`, for light arriving from the
/// medium of index 1 into one of index `eta` (or the reverse with `eta` < 1).
fn fresnel_reference(theta_i: f64, eta: f64) -> f64 {
    let sin_t = theta_i.sin() / eta;
    if sin_t >= 1.0 {
        return 1.0;
    }
    let theta_t = sin_t.asin();
    if theta_i == 0.0 {
        return ((eta - 1.0) / (eta + 1.0)).powi(2);
    }
    let rs = ((theta_i - theta_t).sin() / (theta_i + theta_t).sin()).powi(2);
    let rp = ((theta_i - theta_t).tan() / (theta_i + theta_t).tan()).powi(2);
    0.5 * (rs + rp)
}

#[test]
fn fresnel_limits_and_values() {
    for eta in [1.0f32, 1.2, 1.33, 1.5, 2.4, 0.75] {
        let f0 = ((eta - 1.0) / (eta + 1.0)).powi(2);
        // Normal incidence, from either side.
        assert!(close(fresnel_dielectric(1.0, eta), f0, 1e-5) || f0 == 0.0);
        assert!(close(fresnel_dielectric(-1.0, eta), f0, 1e-5) || f0 == 0.0);
        assert!(fresnel_dielectric(1.0, eta) < 1e-6 || f0 > 0.0);
        // Against the independent sine/tangent formulas at many angles, both sides.
        for k in 0..=89 {
            let t = (k as f64).to_radians();
            let got_out = fresnel_dielectric(t.cos() as f32, eta) as f64;
            let want_out = fresnel_reference(t, eta as f64);
            assert!(
                (got_out - want_out).abs() < 1e-5,
                "F({k}°, η={eta}) = {got_out}, want {want_out}"
            );
            let got_in = fresnel_dielectric(-(t.cos() as f32), eta) as f64;
            let want_in = fresnel_reference(t, 1.0 / eta as f64);
            assert!(
                (got_in - want_in).abs() < 1e-5,
                "F(inside {k}°, η={eta}) = {got_in}, want {want_in}"
            );
        }
        // Grazing incidence reflects (nearly) everything.
        assert!(fresnel_dielectric(1e-5, eta) > 0.999 || eta == 1.0);
    }
    // Index-matched: no reflection at all.
    for c in [1.0f32, 0.5, 0.01, -0.3] {
        assert!(fresnel_dielectric(c, 1.0).abs() < 1e-6);
    }
    // Total internal reflection leaving glass (η = 1.5, critical angle 41.81°).
    let eta = 1.5f32;
    for deg in [42.0f32, 50.0, 70.0, 85.0, 89.9] {
        assert_eq!(
            fresnel_dielectric(-deg.to_radians().cos(), eta),
            1.0,
            "{deg}°"
        );
    }
    assert!(fresnel_dielectric(-41.0f32.to_radians().cos(), eta) < 1.0);
    // Brewster's angle: the p-polarised part vanishes, F = Rs/2.
    let tb = (eta as f64).atan();
    let rs = ((tb - (PI / 2.0 - tb)).sin() / (PI / 2.0).sin()).powi(2);
    assert!((fresnel_dielectric(tb.cos() as f32, eta) as f64 - 0.5 * rs).abs() < 1e-5);
    // Stokes relation: the same reflectance for the reversed path through the interface.
    for deg in [0.0f64, 10.0, 30.0, 60.0, 80.0] {
        let ti = deg.to_radians();
        let tt = (ti.sin() / eta as f64).asin();
        let a = fresnel_dielectric(ti.cos() as f32, eta);
        let b = fresnel_dielectric(-(tt.cos() as f32), eta);
        assert!((a - b).abs() < 1e-5, "{deg}°: {a} vs {b}");
    }
}

fn glass(eta: f32) -> Bsdf {
    Bsdf::Glass(Glass::new(eta).unwrap())
}

/// Random wo on the upper (`outside`) or lower hemisphere.
fn random_wo(rng: &mut Rng, outside: bool) -> Vec3 {
    let w = rng.upper_hemisphere();
    if outside {
        w
    } else {
        Vec3::new(w.x, w.y, -w.z)
    }
}

#[test]
fn glass_conserves_energy_in_importance_mode() {
    let mut rng = Rng::new(15);
    let k_sigma = k_sigma();
    for eta in GLASS_ETAS {
        let b = glass(eta);
        for outside in [true, false] {
            for _ in 0..GLASS_DIRECTIONS {
                let wo = random_wo(&mut rng, outside);
                let f_r = fresnel_dielectric(wo.z, eta) as f64;
                let n = 2000;
                let (mut sum_w, mut reflections) = (0.0f64, 0u32);
                for _ in 0..n {
                    let s = b
                        .sample(wo, rng.vec2(), rng.f32(), TransportMode::Importance)
                        .expect("glass always scatters");
                    assert!(s.delta);
                    let w = s.f * s.wi.z.abs() / s.pdf;
                    // Every sample's weight is 1: the lobe probabilities are F and 1 − F
                    // exactly.
                    assert!(
                        (0..3).all(|c| close(w[c], 1.0, 1e-4)),
                        "η={eta} wo={wo}: weight {w} (pdf {})",
                        s.pdf
                    );
                    sum_w += w.x as f64;
                    if s.wi.z * wo.z > 0.0 {
                        reflections += 1;
                        assert!(close(s.pdf, f_r as f32, 1e-5));
                    } else {
                        assert!(close(s.pdf, 1.0 - f_r as f32, 1e-5));
                    }
                }
                // E[weight] = F·1 + (1−F)·1 = 1: energy is conserved.
                assert!((sum_w / n as f64 - 1.0).abs() < 1e-4);
                // Reflection is chosen with probability F.
                let frac = reflections as f64 / n as f64;
                let sd = (f_r * (1.0 - f_r) / n as f64).sqrt();
                assert!(
                    (frac - f_r).abs() <= k_sigma * sd + 1.0 / n as f64,
                    "η={eta} wo={wo}: reflected {frac}, F = {f_r}"
                );
            }
        }
        assert_eq!(b.albedo(Vec3::Z), Spectrum::ONE);
    }
}

#[test]
fn glass_radiance_mode_scales_refraction_by_inverse_eta_squared() {
    let mut rng = Rng::new(16);
    for eta in [1.33f32, 1.5, 2.4, 0.75] {
        let b = glass(eta);
        for outside in [true, false] {
            let eta_rel = if outside { eta } else { 1.0 / eta };
            let mut refractions = 0;
            for _ in 0..5000 {
                let wo = random_wo(&mut rng, outside);
                let (u, uc) = (rng.vec2(), rng.f32());
                let r = b.sample(wo, u, uc, TransportMode::Radiance).unwrap();
                let i = b.sample(wo, u, uc, TransportMode::Importance).unwrap();
                assert_eq!(r.wi, i.wi);
                assert_eq!(r.pdf, i.pdf);
                let (wr, wi) = (r.f * r.wi.z.abs() / r.pdf, i.f * i.wi.z.abs() / i.pdf);
                if r.wi.z * wo.z > 0.0 {
                    assert_eq!(r.f, i.f, "reflection is not scaled");
                } else {
                    refractions += 1;
                    for c in 0..3 {
                        assert!(
                            close(wr[c], wi[c] / (eta_rel * eta_rel), 1e-5),
                            "η={eta} outside={outside}: radiance weight {wr}, importance {wi}"
                        );
                    }
                }
            }
            assert!(
                refractions > 100,
                "η={eta} outside={outside}: {refractions}"
            );
        }
    }
}

#[test]
fn glass_refraction_obeys_snell_and_reflection_mirrors() {
    let mut rng = Rng::new(17);
    for eta in [1.0f32, 1.33, 1.5, 2.4, 0.75] {
        let b = glass(eta);
        for outside in [true, false] {
            let eta_rel = if outside { eta } else { 1.0 / eta };
            for _ in 0..5000 {
                let wo = random_wo(&mut rng, outside);
                let f_r = fresnel_dielectric(wo.z, eta);
                // uc just below F reflects, uc at or above F refracts.
                if f_r > 1e-3 {
                    let s = b.sample(wo, rng.vec2(), f_r * 0.999, TransportMode::Radiance);
                    assert_eq!(s.unwrap().wi, Vec3::new(-wo.x, -wo.y, wo.z));
                }
                if f_r >= 1.0 {
                    continue;
                }
                let s = b
                    .sample(wo, rng.vec2(), f_r.max(0.0), TransportMode::Radiance)
                    .unwrap();
                let wi = s.wi;
                assert!((wi.length() - 1.0).abs() < 1e-5, "|wi| = {}", wi.length());
                assert!(wi.z * wo.z < 0.0, "refraction must cross the interface");
                // η_o sin θo = η_i sin θi with η_rel = η_i / η_o.
                let sin_o = (1.0 - (wo.z as f64).powi(2)).max(0.0).sqrt();
                let sin_i = (1.0 - (wi.z as f64).powi(2)).max(0.0).sqrt();
                assert!(
                    (sin_o - eta_rel as f64 * sin_i).abs() < 2e-4,
                    "Snell: sin θo = {sin_o}, η_rel sin θi = {}",
                    eta_rel as f64 * sin_i
                );
                // Coplanar with the normal, on the other side of it.
                let cross = wo.x * wi.y - wo.y * wi.x;
                let dot = wo.x * wi.x + wo.y * wi.y;
                assert!(cross.abs() < 1e-5 && dot <= 1e-7, "wo={wo} wi={wi}");
            }
        }
    }
}

#[test]
fn glass_samples_from_inside_and_outside() {
    let b = glass(1.5);
    assert!(b.is_delta());
    assert_eq!(b.specularity(5.0), 1.0);
    let mut rng = Rng::new(18);
    for outside in [true, false] {
        let (mut refl, mut refr) = (0, 0);
        for _ in 0..20_000 {
            let wo = random_wo(&mut rng, outside);
            let s = b
                .sample(wo, rng.vec2(), rng.f32(), TransportMode::Radiance)
                .expect("glass scatters from both sides");
            assert!(s.delta && s.pdf > 0.0 && s.pdf <= 1.0 && s.f.min_element() > 0.0);
            if s.wi.z * wo.z > 0.0 {
                refl += 1;
            } else {
                refr += 1;
            }
            assert_eq!(b.eval(wo, s.wi, TransportMode::Radiance), Spectrum::ZERO);
            assert_eq!(b.pdf(wo, s.wi), 0.0);
        }
        assert!(
            refl > 100 && refr > 1000,
            "outside={outside}: {refl} / {refr}"
        );
    }
    // Leaving at grazing angles: total internal reflection, every uc reflects with pdf 1.
    let wo = dir(80f64.to_radians(), 0.3);
    let wo = Vec3::new(wo.x, wo.y, -wo.z);
    for k in 0..100 {
        let uc = (k as f32 + 0.5) / 100.0;
        let s = b
            .sample(wo, rng.vec2(), uc, TransportMode::Radiance)
            .unwrap();
        assert_eq!(s.wi, Vec3::new(-wo.x, -wo.y, wo.z));
        assert_eq!(s.pdf, 1.0);
        assert!(close(s.f.x * s.wi.z.abs(), 1.0, 1e-5));
    }
    // Exactly tangent: nothing to do.
    assert!(
        b.sample(Vec3::X, rng.vec2(), 0.5, TransportMode::Radiance)
            .is_none()
    );
}

#[test]
fn constructors_validate() {
    let s = Spectrum::splat;
    // Phong.
    assert!(Phong::new(s(0.5), s(0.5), 10.0).is_ok());
    assert!(Phong::new(s(0.0), s(0.0), 0.0).is_ok());
    assert!(
        Phong::new(
            Spectrum::new(0.2, 0.5, 0.9),
            Spectrum::new(0.8, 0.5, 0.1),
            1.0
        )
        .is_ok()
    );
    // Decimal inputs that sum to 1 are accepted despite f32 rounding; 1 + 10⁻⁵ is not.
    for k in 0..=100 {
        let (kd, ks) = (k as f32 / 100.0, (100 - k) as f32 / 100.0);
        assert!(Phong::new(s(kd), s(ks), 5.0).is_ok(), "kd={kd} ks={ks}");
    }
    assert!(Phong::new(s(0.5), s(0.50001), 5.0).is_err());
    let bad = [
        (
            Spectrum::new(0.5, 0.5, 0.5),
            Spectrum::new(0.4, 0.6, 0.4),
            10.0,
            "kd + ks",
        ),
        (s(0.6), s(0.6), 1.0, "kd + ks"),
        (Spectrum::new(f32::NAN, 0.1, 0.1), s(0.1), 1.0, "kd ="),
        (s(0.1), Spectrum::new(0.1, f32::NAN, 0.1), 1.0, "ks ="),
        (s(0.1), s(0.1), f32::NAN, "exponent n"),
        (s(0.1), s(0.1), f32::INFINITY, "exponent n"),
        (s(0.1), s(0.1), -1.0, "exponent n"),
        (Spectrum::new(-0.1, 0.1, 0.1), s(0.1), 1.0, "kd ="),
        (s(0.1), Spectrum::new(0.1, 0.1, -0.01), 1.0, "ks ="),
        (s(f32::INFINITY), s(0.0), 1.0, "kd ="),
    ];
    for (kd, ks, n, field) in bad {
        let e = Phong::new(kd, ks, n).expect_err(&format!("kd={kd} ks={ks} n={n} accepted"));
        assert!(e.contains(field), "message {e:?} should name {field}");
    }
    // Mirror.
    assert!(Mirror::new(s(1.0)).is_ok());
    assert!(Mirror::new(s(0.0)).is_ok());
    for r in [
        Spectrum::new(1.01, 0.5, 0.5),
        Spectrum::new(0.5, -0.1, 0.5),
        Spectrum::new(0.5, 0.5, f32::NAN),
        s(f32::INFINITY),
    ] {
        let e = Mirror::new(r).expect_err(&format!("mirror r={r} accepted"));
        assert!(e.contains("reflectance r ="), "{e:?}");
    }
    // Glass.
    for eta in [1.5f32, 1.0, 0.75, 2.4] {
        assert!(Glass::new(eta).is_ok());
    }
    for eta in [
        0.0f32,
        -0.0,
        -1.5,
        f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
    ] {
        let e = Glass::new(eta).expect_err(&format!("glass eta={eta} accepted"));
        assert!(e.contains("eta ="), "{e:?}");
    }
}

#[test]
fn specularity_albedo_and_flags() {
    let lambert = Bsdf::Lambert(Lambert {
        albedo: Spectrum::splat(0.5),
    });
    assert_eq!(lambert.specularity(10.0), 0.0);
    assert!(!lambert.is_delta());
    let p = phong([0.5; 3], [0.5; 3], 10.0);
    assert!(!p.is_delta());
    // σ = lum(ks)/(lum(kd)+lum(ks)) · n/(n+n0) = 0.5 · 10/20.
    assert!(close(p.specularity(10.0), 0.25, 1e-6));
    assert_eq!(p.albedo(Vec3::Z), Spectrum::ONE);
    assert_eq!(phong([0.5; 3], [0.0; 3], 1000.0).specularity(10.0), 0.0);
    assert_eq!(phong([0.0; 3], [0.0; 3], 10.0).specularity(10.0), 0.0);
    assert_eq!(phong([0.0; 3], [0.5; 3], 0.0).specularity(0.0), 0.0);
    assert!(phong([0.0; 3], [0.9; 3], 1e6).specularity(10.0) > 0.9999);
    let mut last = -1.0;
    for n in [0.0f32, 1.0, 10.0, 100.0, 1000.0] {
        let s = phong([0.3; 3], [0.6; 3], n).specularity(20.0);
        assert!((0.0..=1.0).contains(&s) && s > last, "σ must grow with n");
        last = s;
    }
    assert!(glass(1.5).is_delta() && glass(1.5).specularity(1.0) == 1.0);
}

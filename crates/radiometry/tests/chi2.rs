//! Chi-square goodness of fit of `Bsdf::sample` against `Bsdf::pdf` (as in pbrt's and Mitsuba's
//! BSDF test suites) for Lambert and modified Phong.
//!
//! For every configuration (material × incident angle θo ∈ {0°, 30°, 60°, 85°}) 10⁶ directions
//! are sampled and binned on the whole sphere in (cos θ, φ), 20 × 40 bins, refined around the
//! mirror direction with 20 × 20 extra edges over ±5 lobe widths when the Phong lobe is narrow
//! (n ≥ 30). Expected counts integrate `pdf` numerically over each bin (2×2 sub-cells, 6×6
//! Gauss–Legendre points each); samples that `sample` declines (glossy directions below the
//! horizon) form one more category with expected count N·(1 − ∫pdf). Bins with expected count
//! < 5 are pooled. Any sample in a bin of zero expected count fails the test outright.
//!
//! Significance: family-wise α = 0.01 over all `CONFIGS` configurations of this file, Šidák
//! per configuration (α₁ = 1 − 0.99^(1/CONFIGS) ≈ 1.9·10⁻⁴). So if the implementation is
//! correct, the probability that any configuration fails (the false-positive rate of the whole
//! file) is 1 %, up to the chi-square approximation; the seeds are fixed, so a run is
//! reproducible and a false positive would be deterministic, not flaky.
//!
//! Every sample is also checked against `eval` and `pdf` (relative 1e-4), and the numerical
//! total mass against the analytic mass `1 − p_s · (lobe mass below the horizon)`.
//! `chi2_rejects_wrong_pdfs` tests the test: wrong pdfs and a wrong sampler must be rejected.

mod common;

use common::{Binning, Chi2Outcome, Rng, chi2_test, close, lobe_mass_below_horizon, sidak};
use glam::Vec3;
use radiometry::bsdf::{Bsdf, Lambert, Phong, TransportMode};
use radiometry::frame::Frame;
use radiometry::spectrum::Spectrum;
use radiometry::warp;
use std::f64::consts::PI;

const ALPHA: f64 = 0.01;
const THETAS_DEG: [f64; 4] = [0.0, 30.0, 60.0, 85.0];
const EXPONENTS: [f32; 4] = [1.0, 10.0, 100.0, 1000.0];
/// (kd, ks) mixes: pure glossy, half and half (coloured), mostly diffuse.
const MIXES: [([f32; 3], [f32; 3]); 3] = [
    ([0.0, 0.0, 0.0], [0.9, 0.8, 0.7]),
    ([0.5, 0.3, 0.2], [0.4, 0.6, 0.3]),
    ([0.7, 0.7, 0.6], [0.1, 0.2, 0.3]),
];
/// Lambert angles + Phong angles × exponents × mixes.
const CONFIGS: usize = THETAS_DEG.len() + THETAS_DEG.len() * EXPONENTS.len() * MIXES.len();
const N_SAMPLES: u64 = 1_000_000;
/// Azimuth of wo (arbitrary, off the axes so that frame mix-ups show).
const PHI_O: f64 = 0.7;

fn wo_at(theta_deg: f64) -> Vec3 {
    common::dir(theta_deg.to_radians(), PHI_O)
}

fn binning_for(theta_deg: f64, n: Option<f32>) -> Binning {
    match n {
        Some(n) if n >= 30.0 => {
            let width = 1.0 / (n as f64 + 1.0).sqrt();
            Binning::around_lobe(20, 40, PHI_O, theta_deg.to_radians(), width, 5.0, 20)
        }
        _ => Binning::uniform(20, 40, PHI_O),
    }
}

struct Run {
    label: String,
    outcome: Chi2Outcome,
    mismatches: u64,
    analytic_mass: f64,
}

/// Chi-square of the real `sample` against the real `pdf`, with per-sample consistency checks.
fn run_bsdf(label: String, bsdf: Bsdf, theta_deg: f64, n: Option<f32>, seed: u64) -> Run {
    let wo = wo_at(theta_deg);
    let binning = binning_for(theta_deg, n);
    let mut rng = Rng::new(seed);
    let mut mismatches = 0u64;
    let sampler = |rng: &mut Rng| {
        let u = rng.vec2();
        let uc = rng.f32();
        let s = bsdf.sample(wo, u, uc, TransportMode::Radiance)?;
        let pdf = bsdf.pdf(wo, s.wi);
        let f = bsdf.eval(wo, s.wi, TransportMode::Radiance);
        let ok = !s.delta
            && (s.wi.length() - 1.0).abs() < 1e-4
            && s.wi.z > 0.0
            && close(s.pdf, pdf, 1e-4)
            && (0..3).all(|c| close(s.f[c], f[c], 1e-4));
        if !ok {
            mismatches += 1;
        }
        Some(s.wi)
    };
    let pdf = |wi: Vec3| bsdf.pdf(wo, wi) as f64;
    let analytic_mass = match bsdf {
        Bsdf::Phong(p) => {
            1.0 - p.glossy_probability() as f64
                * lobe_mass_below_horizon(theta_deg.to_radians(), p.n as f64)
        }
        _ => 1.0,
    };
    let declined = Some(1.0 - analytic_mass);
    let outcome = chi2_test(&binning, N_SAMPLES, &mut rng, sampler, &pdf, declined);
    Run {
        label,
        outcome,
        mismatches,
        analytic_mass,
    }
}

fn check(runs: &[Run]) {
    let alpha1 = sidak(ALPHA, CONFIGS);
    let mut failures = Vec::new();
    for r in runs {
        let o = &r.outcome;
        eprintln!(
            "{:<44} p = {:.4e}  chi2 = {:9.1}  dof = {:4}  mass = {:.6} (analytic {:.6})  \
             none = {} (exp {:.1})",
            r.label,
            o.p_value,
            o.statistic,
            o.dof,
            o.mass,
            r.analytic_mass,
            o.observed_none,
            o.expected_none
        );
        if o.p_value < alpha1 {
            failures.push(format!(
                "{}: p = {:.3e} < {alpha1:.3e} (impossible samples: {})",
                r.label, o.p_value, o.impossible
            ));
        }
        if r.mismatches > 0 {
            failures.push(format!(
                "{}: {} samples whose f/pdf disagree with eval/pdf",
                r.label, r.mismatches
            ));
        }
        if (o.mass - r.analytic_mass).abs() > 2e-4 {
            failures.push(format!(
                "{}: integrated pdf mass {:.6} vs analytic {:.6}",
                r.label, o.mass, r.analytic_mass
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "chi-square failures:\n{}",
        failures.join("\n")
    );
}

fn phong_runs(n_index: usize) -> Vec<Run> {
    let n = EXPONENTS[n_index];
    let mut runs = Vec::new();
    for (mi, (kd, ks)) in MIXES.iter().enumerate() {
        let phong = Phong::new(Spectrum::from(*kd), Spectrum::from(*ks), n).unwrap();
        for (ti, &theta) in THETAS_DEG.iter().enumerate() {
            let seed = 1000 + (n_index * 100 + mi * 10 + ti) as u64;
            runs.push(run_bsdf(
                format!("phong n={n} kd={kd:?} ks={ks:?} θo={theta}°"),
                Bsdf::Phong(phong),
                theta,
                Some(n),
                seed,
            ));
        }
    }
    runs
}

#[test]
fn lambert_chi2() {
    let b = Bsdf::Lambert(Lambert {
        albedo: Spectrum::new(0.8, 0.5, 0.2),
    });
    let runs: Vec<Run> = THETAS_DEG
        .iter()
        .enumerate()
        .map(|(i, &t)| run_bsdf(format!("lambert θo={t}°"), b, t, None, 1 + i as u64))
        .collect();
    check(&runs);
}

#[test]
fn phong_chi2_n1() {
    check(&phong_runs(0));
}

#[test]
fn phong_chi2_n10() {
    check(&phong_runs(1));
}

#[test]
fn phong_chi2_n100() {
    check(&phong_runs(2));
}

#[test]
fn phong_chi2_n1000() {
    check(&phong_runs(3));
}

/// The test of the test: plausible mistakes must be rejected at the per-configuration level.
#[test]
fn chi2_rejects_wrong_pdfs() {
    let alpha1 = sidak(ALPHA, CONFIGS);
    let n_samples = 300_000;
    let mut report = Vec::new();

    // (a) A glossy lobe checked against the cosine pdf.
    let glossy = Phong::new(Spectrum::ZERO, Spectrum::splat(0.9), 10.0).unwrap();
    let b = Bsdf::Phong(glossy);
    let wo = wo_at(30.0);
    let mut rng = Rng::new(77);
    let o = chi2_test(
        &binning_for(30.0, Some(10.0)),
        n_samples,
        &mut rng,
        |r| Some(b.sample(wo, r.vec2(), r.f32(), TransportMode::Radiance)?.wi),
        &|wi| warp::cosine_hemisphere_pdf(wi.z) as f64,
        None,
    );
    report.push(("phong n=10 vs cosine pdf", o.p_value));

    // (b) Lambert against its pdf scaled by 1.1.
    let b = Bsdf::Lambert(Lambert {
        albedo: Spectrum::splat(0.5),
    });
    let wo = wo_at(30.0);
    let mut rng = Rng::new(78);
    let o = chi2_test(
        &binning_for(30.0, None),
        n_samples,
        &mut rng,
        |r| Some(b.sample(wo, r.vec2(), r.f32(), TransportMode::Radiance)?.wi),
        &|wi| 1.1 * b.pdf(wo, wi) as f64,
        None,
    );
    report.push(("lambert vs 1.1 × pdf", o.p_value));

    // (c) A 10 % wrong exponent: sampled with n = 100, pdf of n = 110.
    let mix = |n| Phong::new(Spectrum::splat(0.3), Spectrum::splat(0.6), n).unwrap();
    let (right, wrong) = (Bsdf::Phong(mix(100.0)), Bsdf::Phong(mix(110.0)));
    let wo = wo_at(60.0);
    let mut rng = Rng::new(79);
    let o = chi2_test(
        &binning_for(60.0, Some(100.0)),
        n_samples,
        &mut rng,
        |r| {
            Some(
                right
                    .sample(wo, r.vec2(), r.f32(), TransportMode::Radiance)?
                    .wi,
            )
        },
        &|wi| wrong.pdf(wo, wi) as f64,
        None,
    );
    report.push(("phong n=100 sampled vs n=110 pdf", o.p_value));

    // (d) A wrong sampler: the glossy lobe drawn around the normal instead of the mirror
    // direction, checked against the correct pdf.
    let p = mix(100.0);
    let b = Bsdf::Phong(p);
    let wo = wo_at(30.0);
    let mut rng = Rng::new(80);
    let o = chi2_test(
        &binning_for(30.0, Some(100.0)),
        n_samples,
        &mut rng,
        |r| {
            let (u, uc) = (r.vec2(), r.f32());
            let wi = if uc < p.glossy_probability() {
                warp::cos_power_lobe(u, p.n)
            } else {
                warp::cosine_hemisphere(u)
            };
            Some(wi)
        },
        &|wi| b.pdf(wo, wi) as f64,
        None,
    );
    report.push(("phong lobe sampled around the normal", o.p_value));

    // (e) A subtly wrong sampler: the lobe axis tilted by 2° away from the mirror direction
    // (a fifth of the lobe's angular width at n = 100).
    let wo = wo_at(60.0);
    let mut rng = Rng::new(81);
    let tilted = common::dir(62f64.to_radians(), PHI_O + PI);
    let o = chi2_test(
        &binning_for(60.0, Some(100.0)),
        n_samples,
        &mut rng,
        |r| {
            let (u, uc) = (r.vec2(), r.f32());
            let wi = if uc < p.glossy_probability() {
                Frame::from_z(tilted).to_world(warp::cos_power_lobe(u, p.n))
            } else {
                warp::cosine_hemisphere(u)
            };
            (wi.z > 0.0).then_some(wi)
        },
        &|wi| b.pdf(wo, wi) as f64,
        None,
    );
    report.push(("phong lobe axis tilted by 2°", o.p_value));

    for (label, p) in &report {
        eprintln!("{label:<40} p = {p:.3e}");
    }
    for (label, p) in &report {
        assert!(
            *p < alpha1,
            "{label}: the wrong distribution was not rejected (p = {p:.3e}, need < {alpha1:.3e})"
        );
    }
}

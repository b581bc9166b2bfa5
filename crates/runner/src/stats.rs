//! Small statistics for experiments: means, variances, Student-t confidence intervals, Welch's
//! two-sample t-test, one-sample z and t tests, and the Šidák correction for many tests.
//!
//! p-values use the survival function (`sf`), which stays accurate far in the tail.

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, Normal, StudentsT};

/// The default confidence level of intervals.
pub const DEFAULT_LEVEL: f64 = 0.95;

/// Arithmetic mean (NaN for no samples).
pub fn mean(xs: &[f64]) -> f64 {
    if xs.is_empty() {
        return f64::NAN;
    }
    xs.iter().sum::<f64>() / xs.len() as f64
}

/// Unbiased sample variance, divisor n−1 (NaN for fewer than 2 samples). Two-pass, so it is
/// accurate for data with a large mean.
pub fn sample_variance(xs: &[f64]) -> f64 {
    if xs.len() < 2 {
        return f64::NAN;
    }
    let m = mean(xs);
    let (mut ss, mut s) = (0.0, 0.0);
    for &x in xs {
        let d = x - m;
        ss += d * d;
        s += d;
    }
    // Compensated: subtract the rounding error of the mean.
    (ss - s * s / xs.len() as f64) / (xs.len() - 1) as f64
}

/// Standard error of the mean, `sqrt(s²/n)` (NaN for fewer than 2 samples).
pub fn standard_error(xs: &[f64]) -> f64 {
    (sample_variance(xs) / xs.len() as f64).sqrt()
}

/// Quantile `p` of Student's t distribution with `df` degrees of freedom (normal for very
/// large or infinite `df`).
pub fn t_quantile(p: f64, df: f64) -> f64 {
    if !df.is_finite() || df > 1e7 {
        return normal().inverse_cdf(p);
    }
    StudentsT::new(0.0, 1.0, df)
        .expect("degrees of freedom must be positive")
        .inverse_cdf(p)
}

/// Two-sided p-value of a t statistic: `2·P(T > |t|)`.
pub fn t_two_sided_p(t: f64, df: f64) -> f64 {
    if t.is_nan() || df.is_nan() {
        return f64::NAN;
    }
    if !df.is_finite() || df > 1e7 {
        return normal_two_sided_p(t);
    }
    let d = StudentsT::new(0.0, 1.0, df).expect("degrees of freedom must be positive");
    (2.0 * d.sf(t.abs())).min(1.0)
}

/// Two-sided p-value of a standard normal statistic: `2·P(Z > |z|)`.
pub fn normal_two_sided_p(z: f64) -> f64 {
    if z.is_nan() {
        return f64::NAN;
    }
    (2.0 * normal().sf(z.abs())).min(1.0)
}

fn normal() -> Normal {
    Normal::new(0.0, 1.0).expect("standard normal")
}

/// A two-sided confidence interval for a mean.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConfidenceInterval {
    pub mean: f64,
    pub lo: f64,
    pub hi: f64,
    /// Number of samples.
    pub n: usize,
    /// Confidence level, e.g. 0.95.
    pub level: f64,
}

impl ConfidenceInterval {
    /// Student-t interval for the mean of `xs` at confidence `level` (in (0, 1)):
    /// `mean ± t_{(1+level)/2, n−1} · s/√n`. Needs at least 2 finite samples.
    pub fn from_samples(xs: &[f64], level: f64) -> Result<ConfidenceInterval, String> {
        if !(level > 0.0 && level < 1.0) {
            return Err(format!("confidence level {level} is not in (0, 1)"));
        }
        if xs.len() < 2 {
            return Err(format!(
                "a confidence interval needs at least 2 samples, got {}",
                xs.len()
            ));
        }
        if let Some(x) = xs.iter().find(|x| !x.is_finite()) {
            return Err(format!("non-finite sample {x} in a confidence interval"));
        }
        let m = mean(xs);
        let half = t_quantile(0.5 + 0.5 * level, (xs.len() - 1) as f64) * standard_error(xs);
        Ok(ConfidenceInterval {
            mean: m,
            lo: m - half,
            hi: m + half,
            n: xs.len(),
            level,
        })
    }

    /// Half the width of the interval.
    pub fn half_width(&self) -> f64 {
        0.5 * (self.hi - self.lo)
    }

    /// Whether `x` lies in the closed interval.
    pub fn contains(&self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }
}

/// Student-t interval at the default 95 % level (see [`ConfidenceInterval::from_samples`]).
pub fn confidence_interval(xs: &[f64]) -> Result<ConfidenceInterval, String> {
    ConfidenceInterval::from_samples(xs, DEFAULT_LEVEL)
}

/// The result of a two-sided test.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TestResult {
    /// The t or z statistic.
    pub statistic: f64,
    /// Degrees of freedom (`None` for a z test).
    pub df: Option<f64>,
    /// Two-sided p-value.
    pub p: f64,
}

/// One-sample z test of `estimate` against `expected` with a known standard error:
/// `z = (estimate − expected)/std_error`. A zero standard error gives p = 1 if the values are
/// equal and p = 0 otherwise.
pub fn z_test(estimate: f64, std_error: f64, expected: f64) -> TestResult {
    let d = estimate - expected;
    let z = if std_error > 0.0 {
        d / std_error
    } else if d == 0.0 {
        0.0
    } else {
        d.signum() * f64::INFINITY
    };
    TestResult {
        statistic: z,
        df: None,
        p: normal_two_sided_p(z),
    }
}

/// One-sample Student t test of the mean of `xs` against `mu0` (n−1 degrees of freedom).
pub fn t_test_one_sample(xs: &[f64], mu0: f64) -> Result<TestResult, String> {
    if xs.len() < 2 {
        return Err(format!(
            "a t test needs at least 2 samples, got {}",
            xs.len()
        ));
    }
    let df = (xs.len() - 1) as f64;
    let t = ratio(mean(xs) - mu0, standard_error(xs));
    Ok(TestResult {
        statistic: t,
        df: Some(df),
        p: t_two_sided_p(t, df),
    })
}

/// Welch's two-sample t test (unequal variances) of equal means; Welch–Satterthwaite degrees of
/// freedom. Both samples need at least 2 values.
pub fn welch_t_test(a: &[f64], b: &[f64]) -> Result<TestResult, String> {
    if a.len() < 2 || b.len() < 2 {
        return Err(format!(
            "Welch's t test needs at least 2 samples on each side, got {} and {}",
            a.len(),
            b.len()
        ));
    }
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let (va, vb) = (sample_variance(a) / na, sample_variance(b) / nb);
    let se2 = va + vb;
    let t = ratio(mean(a) - mean(b), se2.sqrt());
    let df = if se2 > 0.0 {
        se2 * se2 / (va * va / (na - 1.0) + vb * vb / (nb - 1.0))
    } else {
        na + nb - 2.0
    };
    Ok(TestResult {
        statistic: t,
        df: Some(df),
        p: t_two_sided_p(t, df),
    })
}

/// `d / se`, with 0/0 = 0 and x/0 = ±∞.
fn ratio(d: f64, se: f64) -> f64 {
    if se > 0.0 {
        d / se
    } else if d == 0.0 {
        0.0
    } else {
        d.signum() * f64::INFINITY
    }
}

/// Šidák-corrected per-test significance level for `m` independent tests at family-wise level
/// `alpha`: `1 − (1 − alpha)^(1/m)`.
pub fn sidak(alpha: f64, m: usize) -> f64 {
    let m = m.max(1) as f64;
    -((-alpha).ln_1p() / m).exp_m1()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn mean_and_variance() {
        let xs: Vec<f64> = (1..=10).map(f64::from).collect();
        assert_eq!(mean(&xs), 5.5);
        assert!(close(sample_variance(&xs), 55.0 / 6.0, 1e-12));
        assert!(mean(&[]).is_nan());
        assert!(sample_variance(&[1.0]).is_nan());
        // Large offset: the two-pass formula stays exact.
        let big: Vec<f64> = xs.iter().map(|x| x + 1e9).collect();
        assert!(close(sample_variance(&big), 55.0 / 6.0, 1e-6));
    }

    #[test]
    fn t_quantiles_known_values() {
        assert!(close(t_quantile(0.975, 9.0), 2.262_157_162_8, 1e-8));
        assert!(close(t_quantile(0.975, 1.0), 12.706_204_736, 1e-6));
        assert!(close(t_quantile(0.95, 4.0), 2.131_846_786, 1e-8));
        assert!(close(t_quantile(0.975, f64::INFINITY), 1.959_963_985, 1e-8));
    }

    #[test]
    fn confidence_interval_known_data() {
        let xs: Vec<f64> = (1..=10).map(f64::from).collect();
        let ci = confidence_interval(&xs).unwrap();
        // 5.5 ± 2.2621572 · sqrt(9.1666667/10) = 5.5 ± 2.1658506.
        assert_eq!(ci.n, 10);
        assert_eq!(ci.mean, 5.5);
        assert!(close(ci.lo, 3.334_149_4, 1e-6), "{}", ci.lo);
        assert!(close(ci.hi, 7.665_850_6, 1e-6), "{}", ci.hi);
        assert!(ci.contains(5.5) && !ci.contains(8.0));
        let ci90 = ConfidenceInterval::from_samples(&xs, 0.9).unwrap();
        assert!(ci90.half_width() < ci.half_width());
        // Constant data: a zero-width interval.
        let c = confidence_interval(&[2.0, 2.0, 2.0]).unwrap();
        assert_eq!((c.lo, c.hi), (2.0, 2.0));
        assert!(confidence_interval(&[1.0]).is_err());
        assert!(ConfidenceInterval::from_samples(&xs, 1.0).is_err());
        assert!(confidence_interval(&[1.0, f64::NAN]).is_err());
    }

    #[test]
    fn welch_exact_two_df_case() {
        // Equal variances and sizes n = 2: df = 2 exactly, where the t cdf is closed form:
        // P(T > t) = 1/2 − t/(2 sqrt(2 + t²)).
        let r = welch_t_test(&[0.0, 2.0], &[3.0, 5.0]).unwrap();
        let t = -3.0 / 2f64.sqrt();
        assert!(close(r.statistic, t, 1e-12));
        assert!(close(r.df.unwrap(), 2.0, 1e-12));
        let p = 1.0 - t.abs() / (2.0 + t * t).sqrt();
        assert!(close(r.p, p, 1e-10), "{} vs {p}", r.p);
    }

    #[test]
    fn welch_unequal_variances() {
        let r = welch_t_test(&[1.0, 2.0, 3.0, 4.0, 5.0], &[2.0, 4.0, 6.0, 8.0, 10.0]).unwrap();
        // se = sqrt(2.5/5 + 10/5) = sqrt(2.5); df = 6.25 / (0.25/4 + 4/4) = 5.882353.
        assert!(close(r.statistic, -3.0 / 2.5f64.sqrt(), 1e-12));
        assert!(close(r.df.unwrap(), 6.25 / 1.0625, 1e-12));
        // R: t.test(1:5, c(2,4,6,8,10)) gives p-value = 0.1077.
        assert!(close(r.p, 0.1077, 5e-4), "{}", r.p);
        // Identical samples: p = 1; constant different samples: p = 0.
        assert_eq!(welch_t_test(&[1.0, 2.0], &[1.0, 2.0]).unwrap().p, 1.0);
        assert_eq!(welch_t_test(&[1.0, 1.0], &[2.0, 2.0]).unwrap().p, 0.0);
        assert!(welch_t_test(&[1.0], &[1.0, 2.0]).is_err());
    }

    #[test]
    fn one_sample_tests() {
        let z = z_test(1.96, 1.0, 0.0);
        assert!(close(z.p, 0.049_995_790, 1e-8), "{}", z.p);
        assert_eq!(z.df, None);
        assert_eq!(z_test(3.0, 0.0, 3.0).p, 1.0);
        assert_eq!(z_test(3.0, 0.0, 2.0).p, 0.0);
        // Far tail stays accurate (no 1 − cdf cancellation).
        let far = z_test(10.0, 1.0, 0.0).p;
        assert!(far > 1e-24 && far < 2e-23, "{far}");

        // df = 2 closed form again: xs = [0, 2, 4], mean 2, s = 2, se = 2/sqrt(3).
        let r = t_test_one_sample(&[0.0, 2.0, 4.0], 0.0).unwrap();
        let t = 3f64.sqrt();
        assert!(close(r.statistic, t, 1e-12));
        assert_eq!(r.df, Some(2.0));
        assert!(close(r.p, 1.0 - t / (2.0 + t * t).sqrt(), 1e-10));
    }

    #[test]
    fn sidak_correction() {
        assert!(close(sidak(0.05, 1), 0.05, 1e-15));
        assert!(close(sidak(0.05, 10), 1.0 - 0.95f64.powf(0.1), 1e-15));
        // Accurate for tiny levels and many tests.
        let s = sidak(1e-9, 1000);
        assert!(close(s / 1e-12, 1.0, 1e-6), "{s}");
    }
}

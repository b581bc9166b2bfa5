//! The direct estimator of optimal MIS (`schemes::Optimal::direct_estimate`) on a problem with
//! a known answer: I = ∫₀¹ f with f(x) = x² + 0.1, two strategies with densities p₀ = 1 and
//! p₁ = 2x, one sample of each per "pixel sample", fed through the same sums the renderer
//! keeps (`learn::OptimalSums`). Checked: failures (a strategy that forms no sample) count as
//! the extended domain says (a single strategy's estimate is then its plain mean), the estimate
//! is consistent and its bias falls with the sample count, and at many samples its variance is
//! below the balance heuristic's (it is the variance-optimal combination). Fixed seeds; each
//! statistical assertion is a z test at |z| < 4.5 (false-positive rate below 10⁻⁵ each, 4·10⁻⁵
//! for the file).

use radiometry::Spectrum;
use transport::WeightScheme;
use transport::learn::{MAX_LEARN_LEN, OptimalRecord, OptimalSums};
use transport::schemes::Optimal;

const EXACT: f64 = 1.0 / 3.0 + 0.1;

fn f(x: f64) -> f64 {
    x * x + 0.1
}

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
}

/// The record of a sample x of strategy s (0: uniform, 1: density 2x) of a path of length 2
/// (two strategies with t ≥ 2).
fn record(x: f64, s: usize) -> OptimalRecord {
    let p = [1.0, 2.0 * x];
    let sum_rel = (p[0] + p[1]) / p[s];
    let mut v = [0.0; MAX_LEARN_LEN];
    v[0] = p[0] / (p[0] + p[1]);
    v[1] = p[1] / (p[0] + p[1]);
    let c = (f(x) / p[s]) as f32;
    OptimalRecord {
        len: 2,
        s,
        sum_rel,
        v,
        value: Spectrum::new(c, c, c),
    }
}

/// Direct and balance estimates from `n` pixel samples (one sample per strategy each).
fn estimates(n: u32, rng: &mut Rng) -> (f64, f64) {
    let mut sums = OptimalSums::new(1, 1, 2);
    let mut balance = 0.0;
    for _ in 0..n {
        let x0 = rng.next();
        let x1 = rng.next().sqrt(); // density 2x
        for (x, s) in [(x0, 0), (x1, 1)] {
            let r = record(x, s);
            balance += r.value.x as f64 / r.sum_rel;
            OptimalSums::add(&mut sums.sums, &r);
        }
    }
    let scheme = Optimal { max_len: 2 };
    let (v, fell_back) = scheme.direct_estimate(&sums.block(0, 2), n).unwrap();
    assert!(!fell_back);
    (v[0], balance / n as f64)
}

fn mean_se(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let m = xs.iter().sum::<f64>() / n;
    let v = xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, (v / n).sqrt())
}

#[test]
fn a_strategy_that_fails_counts_its_failures() {
    // One strategy (length 1: only (0,2)) that forms a sample in every other pass: the direct
    // estimate is the plain mean over all passes, zeros included.
    let mut sums = OptimalSums::new(1, 1, 1);
    let mut total = 0.0;
    for k in 0..10 {
        if k % 2 == 0 {
            let c = 1.0 + k as f32;
            total += c as f64;
            let mut v = [0.0; MAX_LEARN_LEN];
            v[0] = 1.0;
            let r = OptimalRecord {
                len: 1,
                s: 0,
                sum_rel: 1.0,
                v,
                value: Spectrum::new(c, 2.0 * c, 0.0),
            };
            OptimalSums::add(&mut sums.sums, &r);
        }
    }
    let scheme = Optimal { max_len: 1 };
    let (v, fell_back) = scheme.direct_estimate(&sums.block(0, 1), 10).unwrap();
    assert!(!fell_back);
    // (The ridge of 10⁻¹² of the diagonal shifts it by that much.)
    assert!((v[0] - total / 10.0).abs() < 1e-9, "{v:?}");
    assert!(
        (v[1] - 2.0 * total / 10.0).abs() < 1e-9 && v[2] == 0.0,
        "{v:?}"
    );
    // Nothing formed: zero, not a division by zero.
    let empty = OptimalSums::new(1, 1, 3);
    let scheme = Optimal { max_len: 3 };
    assert_eq!(
        scheme.direct_estimate(&empty.block(0, 3), 5),
        Some(([0.0; 3], false))
    );
}

#[test]
fn identical_strategies_fall_back_to_balance() {
    // Two strategies with the same density everywhere: A is singular, α is not unique, and
    // the estimate is the balance heuristic's, counted as a fallback.
    let mut sums = OptimalSums::new(1, 1, 2);
    let mut balance = 0.0;
    for k in 0..8 {
        for s in 0..2 {
            let mut v = [0.0; MAX_LEARN_LEN];
            v[0] = 0.5;
            v[1] = 0.5;
            let c = 1.0 + (k + s) as f32;
            balance += c as f64 / 2.0;
            let r = OptimalRecord {
                len: 2,
                s,
                sum_rel: 2.0,
                v,
                value: Spectrum::splat(c),
            };
            OptimalSums::add(&mut sums.sums, &r);
        }
    }
    let scheme = Optimal { max_len: 2 };
    let (v, fell_back) = scheme.direct_estimate(&sums.block(0, 2), 8).unwrap();
    assert!(fell_back);
    assert!(
        (v[0] - balance / 8.0).abs() < 1e-9,
        "{v:?} vs {}",
        balance / 8.0
    );
}

#[test]
fn the_direct_estimate_converges_and_its_bias_falls() {
    let mut rng = Rng(17);
    let mut bias = Vec::new();
    for (n, reps) in [(4u32, 40_000usize), (256, 4_000)] {
        let est: Vec<f64> = (0..reps).map(|_| estimates(n, &mut rng).0).collect();
        let (m, se) = mean_se(&est);
        eprintln!(
            "N = {n}: mean {m:.6} (exact {EXACT:.6}), bias {:+.2e} ± {se:.1e}",
            m - EXACT
        );
        bias.push((m - EXACT, se));
    }
    let (b4, se4) = bias[0];
    let (b256, se256) = bias[1];
    // Consistent: no bias left at 256 samples that 4.5 standard errors would show.
    assert!(b256.abs() < 4.5 * se256, "bias {b256} ± {se256} at N = 256");
    // Biased at 4 samples (a ratio estimator), by far more than at 256.
    assert!(b4.abs() > 4.5 * se4, "no bias at N = 4: {b4} ± {se4}");
    assert!(b4.abs() > 10.0 * b256.abs().max(se256), "{b4} vs {b256}");
}

#[test]
fn at_many_samples_it_has_less_variance_than_balance() {
    let mut rng = Rng(5);
    let (direct, balance): (Vec<f64>, Vec<f64>) =
        (0..3_000).map(|_| estimates(256, &mut rng)).unzip();
    let var = |xs: &[f64]| {
        let (m, se) = mean_se(xs);
        (m, se * se * xs.len() as f64)
    };
    let ((md, vd), (mb, vb)) = (var(&direct), var(&balance));
    eprintln!("N = 256: direct {md:.6} var {vd:.3e}; balance {mb:.6} var {vb:.3e}");
    // With 3000 replicates a variance is known to about ±2.6 % (χ²): require a clear gain.
    assert!(vd < 0.8 * vb, "direct {vd:e} not below balance {vb:e}");
}

#[test]
fn cholesky_solves_symmetric_positive_definite_systems() {
    // A = M Mᵀ + I for a fixed 6×6 M, three right-hand sides b = A x for known x.
    let m = 6;
    let mut rng = Rng(99);
    let mm: Vec<f64> = (0..m * m).map(|_| rng.next() - 0.5).collect();
    let mut a = vec![0.0; m * m];
    for i in 0..m {
        for k in 0..m {
            a[i * m + k] = (0..m).map(|j| mm[i * m + j] * mm[k * m + j]).sum::<f64>()
                + if i == k { 1.0 } else { 0.0 };
        }
    }
    let x: Vec<[f64; 3]> = (0..m)
        .map(|i| [i as f64 + 1.0, -2.0 * i as f64, 0.5])
        .collect();
    let mut b: Vec<[f64; 3]> = (0..m)
        .map(|i| {
            let mut r = [0.0; 3];
            for (k, xk) in x.iter().enumerate() {
                for c in 0..3 {
                    r[c] += a[i * m + k] * xk[c];
                }
            }
            r
        })
        .collect();
    let mut work = a.clone();
    transport::schemes::cholesky_solve(&mut work, m, &mut b).expect("positive definite");
    for (got, want) in b.iter().zip(&x) {
        for c in 0..3 {
            assert!((got[c] - want[c]).abs() < 1e-9, "{got:?} vs {want:?}");
        }
    }
    // Singular (two equal rows and columns) and indefinite matrices are refused.
    let mut singular = vec![1.0, 1.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    assert!(transport::schemes::cholesky_solve(&mut singular, 3, &mut [[1.0; 3]; 3]).is_none());
    let mut indefinite = vec![1.0, 2.0, 2.0, 1.0];
    assert!(transport::schemes::cholesky_solve(&mut indefinite, 2, &mut [[1.0; 3]; 2]).is_none());
}

//! The learning schemes' pieces by value: variance-aware's factor and its pooling over tiles,
//! what each scheme declares, and optimal MIS's direct estimate of a 6-strategy system against
//! an independent solve of the same sums. Deterministic (fixed numbers, no statistics).

#![allow(clippy::needless_range_loop)] // index arithmetic as in the textbook elimination

use radiometry::Spectrum;
use transport::WeightScheme;
use transport::learn::{MAX_LEARN_LEN, OptimalRecord, OptimalSums, PixelMoments, strategy_index};
use transport::schemes::{Optimal, VarianceAware};

#[test]
fn the_variance_aware_factor_by_hand() {
    // Values 1 and 3: mean 2, second moment 5, variance 1 → E[F²]/V[F] = 5.
    assert_eq!(VarianceAware::factor(4.0, 10.0, 2.0), 5.0);
    // Values 0, 0, 0, 4: mean 1, second moment 4, variance 3 → 4/3.
    assert!((VarianceAware::factor(4.0, 16.0, 4.0) - 4.0 / 3.0).abs() < 1e-15);
    // No variance, no mean, one value: 1 (balance).
    assert_eq!(VarianceAware::factor(6.0, 18.0, 2.0), 1.0);
    assert_eq!(VarianceAware::factor(0.0, 8.0, 2.0), 1.0);
    assert_eq!(VarianceAware::factor(3.0, 9.0, 1.0), 1.0);
    // Nearly constant: capped.
    assert_eq!(VarianceAware::factor(2.0, 2.0 + 1e-9, 2.0), 1e4);
}

#[test]
fn variance_aware_pools_its_pilot_over_tiles() {
    // A 2×2 image, paths of up to 1 segment (strategies (0,2) and (1,1)), 2 passes. Pixel 2
    // (second row) saw (0,2) estimates 1 and 3; pixel 3 saw 2 and 2; the first row nothing.
    let mut m = PixelMoments::new(2, 2, 1);
    m.passes = 2;
    let i = strategy_index(1, 0);
    let k = m.sums.len() / 4;
    m.sums[2 * k + i] = [4.0, 10.0];
    m.sums[3 * k + i] = [4.0, 8.0];
    let per_pixel = VarianceAware {
        max_len: 1,
        tile: 1,
        pilot: 0.1,
    };
    let l = per_pixel.learn(&m).unwrap();
    assert_eq!(l.factors(2, 1).unwrap(), &[5.0, 1.0]);
    assert_eq!(l.factors(3, 1).unwrap(), &[1.0, 1.0]); // constant 2: variance 0 → 1
    assert_eq!(l.factors(0, 1).unwrap(), &[1.0, 1.0]); // nothing seen → 1
    assert!(l.factors(2, 2).is_none(), "longer paths get no factors");
    // One 2×2 tile: values 0, 0, 0, 0, 1, 3, 2, 2 → mean 1, second 2.25, variance 1.25 → 1.8.
    let pooled = VarianceAware {
        max_len: 1,
        tile: 2,
        pilot: 0.1,
    };
    let l = pooled.learn(&m).unwrap();
    for p in 0..4 {
        let f = l.factors(p, 1).unwrap();
        assert!((f[0] - 1.8).abs() < 1e-6 && f[1] == 1.0, "pixel {p}: {f:?}");
    }
}

#[test]
fn what_the_learning_schemes_declare() {
    let va = transport::parse_scheme("variance-aware")
        .unwrap()
        .learning()
        .unwrap();
    assert_eq!(
        (va.max_len, va.default_pilot, va.pilot_in_image),
        (6, 0.1, true)
    );
    assert!(va.moments && !va.optimal_sums);
    let opt = transport::parse_scheme("optimal:len=4")
        .unwrap()
        .learning()
        .unwrap();
    assert_eq!((opt.max_len, opt.default_pilot), (4, 0.0));
    assert!(opt.optimal_sums && !opt.moments);
    assert!(
        transport::parse_scheme("balance")
            .unwrap()
            .learning()
            .is_none()
    );
}

/// Gaussian elimination with partial pivoting, written apart from the scheme's Cholesky.
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .unwrap();
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..n {
            let f = a[r][c] / a[c][c];
            for k in c..n {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    x
}

#[test]
fn the_direct_estimate_of_six_strategies_equals_an_independent_solve() {
    let m = 6;
    let passes = 40u32;
    let mut sums = OptimalSums::new(1, 1, m);
    let mut x = 12345u64;
    let mut next = || {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((x >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    // The same sums by hand: A (with failures), b per channel.
    let mut a = vec![vec![0.0; m]; m];
    let mut b = vec![vec![0.0; m]; 3];
    let mut formed = [0.0; MAX_LEARN_LEN];
    for _ in 0..passes {
        for s in 0..m {
            if next() < 0.2 {
                continue; // this strategy formed no path in this sample
            }
            let p: Vec<f64> = (0..m).map(|_| 0.1 + next()).collect();
            let sum_rel = p.iter().sum::<f64>() / p[s];
            let mut v = [0.0; MAX_LEARN_LEN];
            let total: f64 = p.iter().sum();
            for i in 0..m {
                v[i] = p[i] / total;
            }
            let value = Spectrum::new(next() as f32, 2.0 * next() as f32, 0.5);
            let r = OptimalRecord {
                len: m,
                s,
                sum_rel,
                v,
                value,
            };
            OptimalSums::add(&mut sums.sums, &r);
            formed[s] += 1.0;
            for i in 0..m {
                for k in 0..m {
                    a[i][k] += v[i] * v[k];
                }
                let g = v[i] / sum_rel;
                for (c, bc) in b.iter_mut().enumerate() {
                    bc[i] += [value.x, value.y, value.z][c] as f64 * g;
                }
            }
        }
    }
    for i in 0..m {
        a[i][i] += passes as f64 - formed[i];
    }
    let (f, fell_back) = Optimal { max_len: m }
        .direct_estimate(&sums.block(0, m), passes)
        .unwrap();
    assert!(!fell_back);
    for c in 0..3 {
        let alpha = solve(a.clone(), b[c].clone());
        let want: f64 = alpha.iter().sum();
        assert!(
            (f[c] - want).abs() < 1e-8 * want.abs().max(1.0),
            "channel {c}: {} vs {want}",
            f[c]
        );
    }
}

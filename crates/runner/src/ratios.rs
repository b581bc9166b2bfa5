//! Paired error ratios of every scheme against a baseline scheme, per scene and budget: the
//! paper-style comparison (`grdf paper` compares against path tracing; `grdf plot --baseline`
//! against any scheme, e.g. balance for the scene suite).
//!
//! Renders are paired by seed (same scene, budget and seed). With `d_i = ln(relMSE_base,i /
//! relMSE_X,i)`, the ratio is `exp(mean d)` (the geometric mean of the per-seed ratios) with the
//! exponentiated Student-t 95% interval of the mean of `d`. Ratio > 1: the scheme has less
//! noise than the baseline.

use crate::results::CellRecord;
use crate::stats;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// The exponentiated t interval of the mean of `ln(a_i / b_i)`: the geometric mean of the
/// paired ratios and its 95 % interval (None with fewer than two finite pairs).
pub fn log_ratio_interval(a: &[f64], b: &[f64]) -> (f64, Option<f64>, Option<f64>) {
    let d: Vec<f64> = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x / y).ln())
        .filter(|v| v.is_finite())
        .collect();
    let m = stats::mean(&d).exp();
    match stats::confidence_interval(&d) {
        Ok(ci) => (m, Some(ci.lo.exp()), Some(ci.hi.exp())),
        Err(_) => (m, None, None),
    }
}

/// The renders of one scheme paired by seed with the baseline's, at one scene, budget and
/// setting (max depth, roulette depth, sampler: the baseline is compared under the same).
pub struct Pairing<'a> {
    pub scene: &'a str,
    pub scheme: &'a str,
    pub budget_kind: &'a str,
    pub budget: f64,
    pub max_depth: i32,
    pub roulette_depth: u32,
    pub sampler: &'a str,
    /// (baseline, scheme), by seed.
    pub pairs: Vec<(&'a CellRecord, &'a CellRecord)>,
}

/// Every other scheme's renders paired by seed with `baseline`'s at the same setting: scenes
/// in the records' order, then budget kinds, then budgets ascending, then settings, then
/// schemes in the records' order. Budgets without a baseline render and schemes without a
/// common seed are left out.
pub fn pair_by_seed<'a>(records: &'a [CellRecord], baseline: &str) -> Vec<Pairing<'a>> {
    type Key<'a> = (&'a str, &'a str, u64, i32, u32, &'a str);
    let mut by: BTreeMap<(Key<'a>, &'a str), Vec<&'a CellRecord>> = BTreeMap::new();
    let mut scenes: Vec<&str> = Vec::new();
    let mut schemes: Vec<&str> = Vec::new();
    for r in records {
        let key = (
            r.scene_name.as_str(),
            r.budget_kind.as_str(),
            r.budget.to_bits(),
            r.max_depth,
            r.roulette_depth,
            r.sampler.as_str(),
        );
        by.entry((key, r.scheme.as_str())).or_default().push(r);
        if !scenes.contains(&r.scene_name.as_str()) {
            scenes.push(&r.scene_name);
        }
        if !schemes.contains(&r.scheme.as_str()) {
            schemes.push(&r.scheme);
        }
    }
    let mut budgets: Vec<Key> = by.keys().map(|(k, _)| *k).collect();
    budgets.dedup();
    budgets.sort_by(|a, b| {
        let (sa, sb) = (
            scenes.iter().position(|s| *s == a.0),
            scenes.iter().position(|s| *s == b.0),
        );
        sa.cmp(&sb)
            .then(a.1.cmp(b.1))
            .then(f64::from_bits(a.2).total_cmp(&f64::from_bits(b.2)))
            .then((a.3, a.4, a.5).cmp(&(b.3, b.4, b.5)))
    });
    let mut out = Vec::new();
    for key in budgets {
        let Some(base) = by.get(&(key, baseline)) else {
            continue;
        };
        for s in schemes.iter().filter(|s| **s != baseline) {
            let Some(xs) = by.get(&(key, *s)) else {
                continue;
            };
            let mut pairs: Vec<(&CellRecord, &CellRecord)> = base
                .iter()
                .filter_map(|b| xs.iter().find(|x| x.seed == b.seed).map(|x| (*b, *x)))
                .collect();
            if pairs.is_empty() {
                continue;
            }
            pairs.sort_by_key(|(b, _)| b.seed);
            out.push(Pairing {
                scene: key.0,
                scheme: s,
                budget_kind: key.1,
                budget: f64::from_bits(key.2),
                max_depth: key.3,
                roulette_depth: key.4,
                sampler: key.5,
                pairs,
            });
        }
    }
    out
}

/// relMSE of the baseline over that of `scheme`, paired by seed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PairedRatio {
    pub scene: String,
    pub baseline: String,
    pub scheme: String,
    pub budget_kind: String,
    pub budget: f64,
    pub max_depth: i32,
    pub roulette_depth: u32,
    pub sampler: String,
    pub seeds: usize,
    pub baseline_rel_mse: f64,
    pub scheme_rel_mse: f64,
    pub ratio: f64,
    pub ratio_lo: Option<f64>,
    pub ratio_hi: Option<f64>,
}

impl PairedRatio {
    /// `better`, `worse` or `alike` than the baseline (interval above 1, below 1, or
    /// containing 1); `n/a` without an interval.
    pub fn verdict(&self) -> &'static str {
        match (self.ratio_lo, self.ratio_hi) {
            (Some(l), _) if l > 1.0 => "better",
            (_, Some(h)) if h < 1.0 => "worse",
            (Some(_), Some(_)) => "alike",
            _ => "n/a",
        }
    }
}

/// Ratios of `baseline` over every other scheme, in [`pair_by_seed`]'s order.
pub fn paired_ratios(records: &[CellRecord], baseline: &str) -> Vec<PairedRatio> {
    pair_by_seed(records, baseline)
        .into_iter()
        .map(|p| {
            let a: Vec<f64> = p.pairs.iter().map(|(b, _)| b.rel_mse).collect();
            let b: Vec<f64> = p.pairs.iter().map(|(_, x)| x.rel_mse).collect();
            let (ratio, ratio_lo, ratio_hi) = log_ratio_interval(&a, &b);
            PairedRatio {
                scene: p.scene.to_string(),
                baseline: baseline.to_string(),
                scheme: p.scheme.to_string(),
                budget_kind: p.budget_kind.to_string(),
                budget: p.budget,
                max_depth: p.max_depth,
                roulette_depth: p.roulette_depth,
                sampler: p.sampler.to_string(),
                seeds: p.pairs.len(),
                baseline_rel_mse: stats::mean(&a),
                scheme_rel_mse: stats::mean(&b),
                ratio,
                ratio_lo,
                ratio_hi,
            }
        })
        .collect()
}

/// A ratio with its interval, `m [lo, hi]` to three decimals (the ratio alone without one).
pub fn fmt_interval(m: f64, lo: Option<f64>, hi: Option<f64>) -> String {
    match (lo, hi) {
        (Some(l), Some(h)) => format!("{m:.3} [{l:.3}, {h:.3}]"),
        _ => format!("{m:.3}"),
    }
}

/// The ratios as Markdown: per scene and budget kind one table (schemes × budgets), then per
/// scene and budget kind the schemes ranked at the largest budget.
pub fn ratios_markdown(ratios: &[PairedRatio]) -> String {
    let mut s = String::new();
    let Some(first) = ratios.first() else {
        return "No paired results.\n".to_string();
    };
    let _ = writeln!(
        s,
        "# relMSE ratio {} / scheme (geometric mean over seeds, 95% CI; > 1: less noise than {})\n",
        first.baseline, first.baseline
    );
    let setting = |r: &PairedRatio| (r.max_depth, r.roulette_depth, r.sampler.clone());
    let mut groups: Vec<(String, String, (i32, u32, String))> = Vec::new();
    for r in ratios {
        let g = (r.scene.clone(), r.budget_kind.clone(), setting(r));
        if !groups.contains(&g) {
            groups.push(g);
        }
    }
    // The setting is named only where the results hold more than one.
    let several = ratios.iter().any(|r| setting(r) != setting(first));
    for (scene, kind, set) in &groups {
        let rows: Vec<&PairedRatio> = ratios
            .iter()
            .filter(|r| &r.scene == scene && &r.budget_kind == kind && &setting(r) == set)
            .collect();
        let mut budgets: Vec<f64> = rows.iter().map(|r| r.budget).collect();
        budgets.sort_by(f64::total_cmp);
        budgets.dedup();
        let mut schemes: Vec<&str> = Vec::new();
        for r in &rows {
            if !schemes.contains(&r.scheme.as_str()) {
                schemes.push(&r.scheme);
            }
        }
        if several {
            let (depth, roulette, sampler) = set;
            let _ = writeln!(
                s,
                "## {scene}, equal {kind}, max_depth {depth}, roulette_depth {roulette}, {sampler}\n"
            );
        } else {
            let _ = writeln!(s, "## {scene}, equal {kind}\n");
        }
        let _ = write!(s, "| scheme |");
        for b in &budgets {
            let _ = write!(s, " {b:e} {kind} |");
        }
        let _ = writeln!(s, " verdict at {:e} |", budgets.last().unwrap_or(&0.0));
        let _ = writeln!(s, "|---|{}---|", "---|".repeat(budgets.len()));
        let last = *budgets.last().unwrap_or(&0.0);
        let mut ranked: Vec<&PairedRatio> =
            rows.iter().copied().filter(|r| r.budget == last).collect();
        ranked.sort_by(|a, b| b.ratio.total_cmp(&a.ratio));
        for scheme in ranked.iter().map(|r| r.scheme.as_str()) {
            let _ = write!(s, "| {scheme} |");
            for b in &budgets {
                match rows.iter().find(|r| r.scheme == scheme && r.budget == *b) {
                    Some(r) => {
                        let _ = write!(s, " {} |", fmt_interval(r.ratio, r.ratio_lo, r.ratio_hi));
                    }
                    None => {
                        let _ = write!(s, " – |");
                    }
                }
            }
            let verdict = rows
                .iter()
                .find(|r| r.scheme == scheme && r.budget == last)
                .map_or("n/a", |r| r.verdict());
            let _ = writeln!(s, " {verdict} |");
        }
        let _ = writeln!(s);
    }
    s
}

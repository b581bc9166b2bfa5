//! `grdf merge A.jsonl B.jsonl … --out merged.jsonl`: joins results files (the shards of a
//! sweep), detects duplicates and recomputes the aggregate.
//!
//! Two records of the same cell (same [`crate::results::CellKey`]) with the same numbers
//! (timing fields aside) are kept once and counted; with different numbers the merge fails,
//! naming both places, except for seconds budgets, whose renders are not reproducible: there
//! the first record is kept and a warning printed. An incomplete last line of an input (a
//! killed shard) is ignored with a warning.

use crate::results::{self, CellKey, CellRecord};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// What a merge did.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MergeSummary {
    pub records: usize,
    /// Records dropped as exact duplicates (timing aside).
    pub duplicates: usize,
    /// Seconds-budget duplicates with different numbers (first kept).
    pub differing_seconds_duplicates: usize,
    /// Inputs with an incomplete last line.
    pub truncated_inputs: usize,
    pub out: PathBuf,
    pub aggregate: PathBuf,
    pub groups: usize,
}

/// Merges record lists; `origins[i]` names where `inputs[i]` came from.
pub fn merge_records(
    inputs: &[(String, Vec<CellRecord>)],
) -> Result<(Vec<CellRecord>, usize, usize), String> {
    let mut out: Vec<CellRecord> = Vec::new();
    let mut at: HashMap<CellKey, (usize, String)> = HashMap::new();
    let (mut dups, mut seconds_dups) = (0, 0);
    for (origin, records) in inputs {
        for (line, r) in records.iter().enumerate() {
            let key = r.key();
            let here = format!("{origin} record {}", line + 1);
            match at.get(&key) {
                None => {
                    at.insert(key, (out.len(), here));
                    out.push(r.clone());
                }
                Some((i, first)) => {
                    if out[*i].same_numbers(r) {
                        dups += 1;
                    } else if r.budget_kind == "seconds" {
                        seconds_dups += 1;
                        eprintln!(
                            "warning: cell {key} appears twice with different numbers ({first} and {here}); seconds budgets are not reproducible, keeping the first"
                        );
                    } else {
                        let (a, b) = (out[*i].numbers(), r.numbers());
                        let diff: Vec<String> = a
                            .as_object()
                            .into_iter()
                            .flatten()
                            .filter(|(k, v)| b.get(k.as_str()) != Some(v))
                            .map(|(k, v)| {
                                format!(
                                    "{k}: {v} vs {}",
                                    b.get(k.as_str()).unwrap_or(&serde_json::Value::Null)
                                )
                            })
                            .collect();
                        return Err(format!(
                            "conflicting results for cell {key}: {first} and {here} differ in {}",
                            diff.join(", ")
                        ));
                    }
                }
            }
        }
    }
    out.sort_by(|a, b| {
        (&a.experiment, a.cell)
            .cmp(&(&b.experiment, b.cell))
            .then_with(|| a.key().cmp(&b.key()))
    });
    Ok((out, dups, seconds_dups))
}

/// Runs `grdf merge`. The aggregate goes to `aggregate` or, by default, beside `out`
/// (see [`results::aggregate_path`]).
pub fn run(
    inputs: &[PathBuf],
    out: &Path,
    aggregate: Option<&Path>,
) -> Result<MergeSummary, String> {
    if inputs.is_empty() {
        return Err("merge: give at least one results file".into());
    }
    let _inputs = crate::inputs::guard(inputs, std::iter::once(out).chain(aggregate))?;
    let mut lists = Vec::new();
    let mut truncated = 0;
    for p in inputs {
        let r = results::read_results(p, false)?;
        if r.truncated_bytes > 0 {
            truncated += 1;
            eprintln!(
                "warning: {}: ignoring an incomplete last line ({} bytes; an interrupted shard?)",
                p.display(),
                r.truncated_bytes
            );
        }
        lists.push((p.display().to_string(), r.records));
    }
    let (merged, dups, sdups) = merge_records(&lists)?;
    results::write_results(out, &merged)?;
    let agg = aggregate
        .map(Path::to_path_buf)
        .unwrap_or_else(|| results::aggregate_path(out));
    let groups = results::write_aggregate(&agg, &merged)?;
    if dups > 0 {
        eprintln!("{dups} duplicate record(s) with identical numbers kept once");
    }
    eprintln!(
        "{}: {} records from {} file(s); aggregate ({groups} groups) in {}",
        out.display(),
        merged.len(),
        inputs.len(),
        agg.display()
    );
    Ok(MergeSummary {
        records: merged.len(),
        duplicates: dups,
        differing_seconds_duplicates: sdups,
        truncated_inputs: truncated,
        out: out.to_path_buf(),
        aggregate: agg,
        groups,
    })
}

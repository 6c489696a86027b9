//! `merge`: joins the cell files of sweep shards into one sweep directory.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use super::cells::{cell_file_name, CellRecord, CellStatus};
use super::summary::write_summaries;
use super::SweepMeta;
use crate::experiment::runner::Outcome;
use crate::experiment::{read_file, to_json, write_file, ExperimentError, Result};

/// What `merge` did.
#[derive(Debug, Clone)]
pub struct MergeReport {
    /// Records merged (duplicates removed).
    pub records: Vec<CellRecord>,
    /// Identical duplicates dropped.
    pub duplicates: usize,
    /// Items of the whole grid (from the shards' `sweep.toml`), if known.
    pub expected: Option<usize>,
}

/// `sensorimotor merge <shard dirs...> --out DIR`: joins the shards' cell files into one sweep
/// directory with `summary.csv` and `aggregate.csv`. Identical duplicates are dropped; two
/// different results for the same (cell, seed), or shards of different experiments, are an error.
pub fn merge(inputs: &[PathBuf], out: &Path) -> Result<MergeReport> {
    let mut by_item: BTreeMap<(String, u64), (CellRecord, PathBuf)> = BTreeMap::new();
    let mut duplicates = 0;
    let mut experiment: Option<(String, PathBuf)> = None;
    let mut expected = None;
    for input in inputs {
        let d = if input.is_file() {
            input
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_else(|| PathBuf::from("."))
        } else {
            input.clone()
        };
        if let Ok(text) = std::fs::read_to_string(d.join("sweep.toml")) {
            if let Ok(meta) = toml::from_str::<SweepMeta>(&text) {
                expected = Some(meta.total_items);
            }
        }
        let cells = d.join("cells");
        let rd = std::fs::read_dir(&cells)
            .map_err(|e| ExperimentError::io("reading the cell files of shard", &cells, e))?;
        let mut files: Vec<PathBuf> = rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("json"))
            .collect();
        files.sort();
        for f in files {
            let text = read_file(&f)?;
            let rec: CellRecord =
                serde_json::from_str(&text).map_err(|source| ExperimentError::BadJson {
                    path: f.clone(),
                    what: "a cell file",
                    source,
                })?;
            match &experiment {
                None => experiment = Some((rec.experiment.clone(), d.clone())),
                Some((e, first)) if *e != rec.experiment => {
                    return Err(ExperimentError::MixedExperiments {
                        first: first.clone(),
                        first_experiment: e.clone(),
                        second: d.clone(),
                        second_experiment: rec.experiment.clone(),
                    })
                }
                _ => {}
            }
            let key = (rec.cell.clone(), rec.seed);
            match by_item.get(&key) {
                Some((prev, prev_dir)) => {
                    if prev.same_result(&rec) {
                        duplicates += 1;
                    } else {
                        return Err(ExperimentError::MergeConflict {
                            cell: rec.cell.clone(),
                            seed: rec.seed,
                            first: prev_dir.clone(),
                            second: d.clone(),
                        });
                    }
                }
                None => {
                    by_item.insert(key, (rec, d.clone()));
                }
            }
        }
    }
    let records: Vec<CellRecord> = by_item.into_values().map(|(r, _)| r).collect();
    let cells_dir = out.join("cells");
    for r in &records {
        write_file(
            &cells_dir.join(cell_file_name(&r.cell, r.seed)),
            &to_json("a cell file", r)?,
        )?;
    }
    write_summaries(out, &records)?;
    Ok(MergeReport {
        records,
        duplicates,
        expected,
    })
}

/// `merge` with a printed summary. [`Outcome::Fail`] if the merged grid is incomplete or has
/// failed cells.
pub fn merge_command(inputs: &[PathBuf], out_dir: &Path, out: &mut dyn Write) -> Result<Outcome> {
    let r = merge(inputs, out_dir)?;
    let failed = r
        .records
        .iter()
        .filter(|r| r.status != CellStatus::Ok)
        .count();
    let _ = writeln!(
        out,
        "merged {} items from {} shard(s) ({} identical duplicates dropped, {} failed){} -> {}",
        r.records.len(),
        inputs.len(),
        r.duplicates,
        failed,
        match r.expected {
            Some(n) if n != r.records.len() => format!(
                "; the grid has {n} items: {} missing",
                n.saturating_sub(r.records.len())
            ),
            _ => String::new(),
        },
        out_dir.display()
    );
    let complete = r.expected.is_none_or(|n| n == r.records.len());
    Ok(if failed == 0 && complete {
        Outcome::Pass
    } else {
        Outcome::Fail
    })
}

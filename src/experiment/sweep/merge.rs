//! `merge`: joins the cell files of sweep shards into one sweep directory.

use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::cells::{cell_file_name, CellRecord, CellStatus};
use super::summary::write_summaries;
use super::SweepMeta;
use crate::experiment::runner::Outcome;
use crate::experiment::spec::Spec;
use crate::experiment::{read_file, to_json, to_toml, write_file, ExperimentError, Result};

/// What `merge` did.
#[derive(Debug, Clone)]
pub struct MergeReport {
    /// Records merged (duplicates removed).
    pub records: Vec<CellRecord>,
    /// Duplicates dropped (the same result; wall-clock values may differ: the first is kept).
    pub duplicates: usize,
    /// Items of the whole grid (from the shards' `sweep.toml`), if known.
    pub expected: Option<usize>,
}

/// `merge.toml`: what a merged directory holds (so a later merge into it can tell it apart
/// from a sweep or other files).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MergeMeta {
    /// Experiment name.
    pub experiment: String,
    /// The shard directories merged, as given.
    pub inputs: Vec<String>,
    /// Items merged.
    pub items: usize,
    /// Items of the whole grid, if the shards recorded it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expected: Option<usize>,
}

/// The directory of a `merge` input: the shard directory, or the directory of a given file.
fn shard_dir(input: &Path) -> PathBuf {
    if input.is_file() {
        input
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."))
    } else {
        input.to_path_buf()
    }
}

/// The metrics a shard's spec marks as wall-clock (`[check.tolerance.<m>] skip = true`).
fn wall_clock_metrics(dir: &Path) -> BTreeSet<String> {
    Spec::load(&dir.join("spec.resolved.toml"))
        .map(|s| {
            s.check
                .tolerance
                .iter()
                .filter(|(_, t)| t.skip)
                .map(|(m, _)| m.clone())
                .collect()
        })
        .unwrap_or_default()
}

/// The cell files of a directory, sorted.
pub(crate) fn read_cells(d: &Path) -> Result<Vec<(PathBuf, CellRecord)>> {
    let cells = d.join("cells");
    let rd = std::fs::read_dir(&cells)
        .map_err(|e| ExperimentError::io("reading the cell files of", &cells, e))?;
    let mut files: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("json"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|f| {
            let text = read_file(&f)?;
            let rec: CellRecord =
                serde_json::from_str(&text).map_err(|source| ExperimentError::BadJson {
                    path: f.clone(),
                    what: "a cell file",
                    source,
                })?;
            Ok((f, rec))
        })
        .collect()
}

/// Refuses an `--out` that is an input shard, a sweep directory, or holds other files than an
/// earlier merge; returns the earlier merge's records, if there is one.
fn claim_merge_out(inputs: &[PathBuf], out: &Path) -> Result<Vec<CellRecord>> {
    for input in inputs {
        let d = shard_dir(input);
        if crate::util::is_within(out, &d) {
            return Err(ExperimentError::OutputIsInput {
                flag: "merge --out",
                out: out.to_path_buf(),
                input: d,
            });
        }
    }
    if out.join("sweep.toml").exists() {
        return Err(ExperimentError::OccupiedOut {
            dir: out.to_path_buf(),
            what: "a sweep (sweep.toml)".into(),
        });
    }
    if out.join("merge.toml").is_file() {
        return Ok(if out.join("cells").is_dir() {
            read_cells(out)?.into_iter().map(|(_, r)| r).collect()
        } else {
            Vec::new()
        });
    }
    for f in ["cells", "summary.csv", "aggregate.csv"] {
        if out.join(f).exists() {
            return Err(ExperimentError::OccupiedOut {
                dir: out.to_path_buf(),
                what: format!("`{f}` but no merge.toml (not a directory `merge` wrote)"),
            });
        }
    }
    Ok(Vec::new())
}

/// `sensorimotor merge <shard dirs...> --out DIR`: joins the shards' cell files into one sweep
/// directory with `summary.csv` and `aggregate.csv`. Duplicates with the same result are dropped
/// (their wall-clock metrics may differ: the first is kept); two different results for the same
/// (cell, seed), shards of different experiments or sweeps, an `--out` that is an input or holds
/// anything but an earlier merge, and an earlier merge with results this one lacks are errors.
pub fn merge(inputs: &[PathBuf], out: &Path) -> Result<MergeReport> {
    let earlier = claim_merge_out(inputs, out)?;
    let mut by_item: BTreeMap<(String, u64), (CellRecord, PathBuf)> = BTreeMap::new();
    let mut duplicates = 0;
    let mut experiment: Option<(String, PathBuf)> = None;
    let mut sweep: Option<(SweepMeta, PathBuf)> = None;
    let mut wall_clock = BTreeSet::new();
    let mut identities: BTreeMap<String, (Option<String>, PathBuf)> = BTreeMap::new();
    let mut inputs_seen: Option<(String, PathBuf)> = None;
    for input in inputs {
        let d = shard_dir(input);
        if let Ok(text) = std::fs::read_to_string(d.join("sweep.toml")) {
            if let Ok(meta) = toml::from_str::<SweepMeta>(&text) {
                match &sweep {
                    None => sweep = Some((meta, d.clone())),
                    Some((first, first_dir)) => {
                        let mut what = Vec::new();
                        if first.grid != meta.grid {
                            what.push(format!("grid `{}` and `{}`", first.grid, meta.grid));
                        }
                        if first.seeds != meta.seeds {
                            what.push("other seeds".to_string());
                        }
                        if first.identity_hash != meta.identity_hash {
                            what.push(match (&first.identity, &meta.identity) {
                                (Some(a), Some(b)) => a.differences(b).join("; "),
                                _ => "another result identity".into(),
                            });
                        }
                        if !what.is_empty() && first.experiment == meta.experiment {
                            return Err(ExperimentError::MixedShards {
                                first: first_dir.clone(),
                                second: d.clone(),
                                what: what.join("; "),
                            });
                        }
                    }
                }
            }
        }
        wall_clock.extend(wall_clock_metrics(&d));
        for (_, rec) in read_cells(&d)? {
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
            // Each cell's own identity: every record of a cell (any seed, any shard) was
            // computed from the same spec on the same inputs, and every cell on the same inputs.
            if let Some((first, first_dir)) = identities.get(&rec.cell) {
                if *first != rec.identity {
                    return Err(ExperimentError::MixedShards {
                        first: first_dir.clone(),
                        second: d.clone(),
                        what: format!(
                            "cell `{}` has result identity {} there and {} here (another spec, model file or version)",
                            rec.cell,
                            first.as_deref().unwrap_or("(not recorded)"),
                            rec.identity.as_deref().unwrap_or("(not recorded)")
                        ),
                    });
                }
            } else {
                identities.insert(rec.cell.clone(), (rec.identity.clone(), d.clone()));
            }
            if let Some(now) = &rec.inputs {
                match &inputs_seen {
                    Some((first, first_dir)) if first != now => {
                        return Err(ExperimentError::MixedShards {
                            first: first_dir.clone(),
                            second: d.clone(),
                            what: format!(
                                "cell `{}` was computed on {now}, an earlier one on {first}",
                                rec.cell
                            ),
                        });
                    }
                    Some(_) => {}
                    None => inputs_seen = Some((now.clone(), d.clone())),
                }
            }
            let key = (rec.cell.clone(), rec.seed);
            match by_item.get(&key) {
                Some((prev, prev_dir)) => {
                    if prev.same_result(&rec, &wall_clock) {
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
    // Nothing of an earlier merge into `out` may be lost.
    for r in &earlier {
        let how = match by_item.get(&(r.cell.clone(), r.seed)) {
            None => Some("missing from"),
            Some((now, _)) if !now.same_result(r, &wall_clock) => Some("different in"),
            Some(_) => None,
        };
        if let Some(how) = how {
            return Err(ExperimentError::MergeWouldLose {
                dir: out.to_path_buf(),
                cell: r.cell.clone(),
                seed: r.seed,
                how,
            });
        }
    }
    let expected = sweep.as_ref().map(|(m, _)| m.total_items);
    let records: Vec<CellRecord> = by_item.into_values().map(|(r, _)| r).collect();
    let cells_dir = out.join("cells");
    for r in &records {
        write_file(
            &cells_dir.join(cell_file_name(&r.experiment, &r.cell, r.seed)),
            &to_json("a cell file", r)?,
        )?;
    }
    if sweep.is_some() {
        // The spec of the merged sweep (the shards share it), for the wall-clock metrics of a
        // later merge into this directory.
        if let Some(first) = inputs.first() {
            let src = shard_dir(first).join("spec.resolved.toml");
            if let Ok(bytes) = std::fs::read(&src) {
                write_file(&out.join("spec.resolved.toml"), &bytes)?;
            }
        }
    }
    let meta = MergeMeta {
        experiment: experiment.map(|(e, _)| e).unwrap_or_default(),
        inputs: inputs.iter().map(|p| p.display().to_string()).collect(),
        items: records.len(),
        expected,
    };
    write_file(
        &out.join("merge.toml"),
        to_toml("merge.toml", &meta)?.as_bytes(),
    )?;
    write_summaries(out, &records)?;
    Ok(MergeReport {
        records,
        duplicates,
        expected,
    })
}

/// `merge` with a printed summary. [`Outcome::Fail`] if the merged grid is incomplete, has
/// failed cells, or a claim failed in some (cell, seed).
pub fn merge_command(inputs: &[PathBuf], out_dir: &Path, out: &mut dyn Write) -> Result<Outcome> {
    let r = merge(inputs, out_dir)?;
    let failed = r
        .records
        .iter()
        .filter(|r| r.status != CellStatus::Ok)
        .count();
    writeln!(
        out,
        "merged {} items from {} shard(s) ({} duplicates dropped, {} failed){} -> {}",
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
    )
    .map_err(ExperimentError::Output)?;
    let claims_failed = super::claims_failed(&r.records);
    if !claims_failed.is_empty() {
        writeln!(out, "  claims failing: {}", claims_failed.join(", "))
            .map_err(ExperimentError::Output)?;
    }
    let complete = r.expected.is_none_or(|n| n == r.records.len());
    Ok(if failed == 0 && complete && claims_failed.is_empty() {
        Outcome::Pass
    } else {
        Outcome::Fail
    })
}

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
    /// The grid's (cell, seed) items that no shard holds a readable result for, in grid order
    /// (`None`: no input declares its grid, so what is missing is unknown).
    pub missing: Option<Vec<(String, u64)>>,
    /// Cell files that could not be read (truncated, not JSON), with why: their items are
    /// missing.
    pub unreadable: Vec<(PathBuf, String)>,
    /// Shares `K/N` of the declared sharding that no input is.
    pub shards_missing: Vec<String>,
}

impl MergeReport {
    /// Whether the merge holds every item of a known grid.
    pub fn complete(&self) -> bool {
        self.missing.as_ref().is_some_and(|m| m.is_empty())
    }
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
    /// The grid's items missing from the merge (`<cell> seed <N>`), when the grid is known.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub missing: Vec<String>,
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

/// The cell files of a directory, sorted: the records read, and the files that are not cell
/// files (truncated, not JSON) with why.
#[allow(clippy::type_complexity)]
fn read_cells_lenient(
    d: &Path,
) -> Result<(Vec<(PathBuf, CellRecord)>, Vec<(PathBuf, ExperimentError)>)> {
    let cells = d.join("cells");
    let rd = std::fs::read_dir(&cells)
        .map_err(|e| ExperimentError::io("reading the cell files of", &cells, e))?;
    let mut files: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("json"))
        .collect();
    files.sort();
    let (mut good, mut bad) = (Vec::new(), Vec::new());
    for f in files {
        let text = read_file(&f)?;
        match serde_json::from_str::<CellRecord>(&text) {
            Ok(rec) => good.push((f, rec)),
            Err(source) => {
                let e = ExperimentError::BadJson {
                    path: f.clone(),
                    what: "a cell file",
                    source,
                };
                bad.push((f, e));
            }
        }
    }
    Ok((good, bad))
}

/// The cell files of a directory, sorted; one that is not a cell file is an error.
pub(crate) fn read_cells(d: &Path) -> Result<Vec<(PathBuf, CellRecord)>> {
    let (good, bad) = read_cells_lenient(d)?;
    match bad.into_iter().next() {
        Some((_, e)) => Err(e),
        None => Ok(good),
    }
}

/// The (cell, seed) items of the grid a `sweep.toml` declares, in grid order (cell-major).
fn declared_items(meta: &SweepMeta, path: &Path) -> Result<Vec<(String, u64)>> {
    let bad = |reason: String| ExperimentError::BadShardMeta {
        path: path.to_path_buf(),
        reason,
    };
    let axes = meta
        .axes
        .iter()
        .map(|a| super::parse_axis(a))
        .collect::<Result<Vec<_>>>()
        .map_err(|e| bad(format!("its axes do not parse: {e}")))?;
    let cells = super::grid(&axes);
    if cells.len() != meta.cells || cells.len() * meta.seeds.len() != meta.total_items {
        return Err(bad(format!(
            "its axes and seeds make {} cells and {} items, but it records cells = {} and total_items = {}",
            cells.len(),
            cells.len() * meta.seeds.len(),
            meta.cells,
            meta.total_items
        )));
    }
    if !meta.grid.is_empty() && super::canonical_grid(&axes) != meta.grid {
        return Err(bad(format!(
            "its axes make the grid `{}`, but it records grid = `{}`",
            super::canonical_grid(&axes),
            meta.grid
        )));
    }
    Ok(cells
        .iter()
        .flat_map(|c| {
            let key = super::cell_key(c);
            meta.seeds.iter().map(move |&s| (key.clone(), s))
        })
        .collect())
}

/// The shares `K/N` of the sharding the inputs declare that none of them is (empty when an
/// input is the whole grid, or the inputs declare no sharding or different N).
fn missing_shards(metas: &[(SweepMeta, PathBuf)]) -> Vec<String> {
    let shares: Vec<Option<(usize, usize)>> = metas
        .iter()
        .map(|(m, _)| super::parse_shard(&m.shard).ok())
        .collect();
    let Some(Some((_, n))) = shares.first() else {
        return Vec::new();
    };
    if shares.iter().any(|s| s.is_none_or(|(_, m)| m != *n)) {
        return Vec::new();
    }
    (1..=*n)
        .filter(|k| !shares.iter().any(|s| s.is_some_and(|(j, _)| j == *k)))
        .map(|k| format!("{k}/{n}"))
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
    let mut metas: Vec<(SweepMeta, PathBuf)> = Vec::new();
    let mut unreadable: Vec<(PathBuf, String)> = Vec::new();
    let mut files: BTreeMap<(String, u64), PathBuf> = BTreeMap::new();
    for input in inputs {
        let d = shard_dir(input);
        if !d.join("cells").is_dir() {
            return Err(ExperimentError::NotAShard {
                input: input.clone(),
                reason: if !input.exists() {
                    "does not exist"
                } else if d.join("sweep.toml").is_file() {
                    "has a sweep.toml but no cells/ folder (its cell files were removed?)"
                } else {
                    "has no cells/ folder of cell files"
                },
            });
        }
        let meta_path = d.join("sweep.toml");
        if meta_path.exists() {
            let text = read_file(&meta_path)?;
            let meta =
                toml::from_str::<SweepMeta>(&text).map_err(|e| ExperimentError::BadShardMeta {
                    path: meta_path.clone(),
                    reason: format!("not a sweep.toml: {}", e.message().trim()),
                })?;
            metas.push((meta.clone(), d.clone()));
            {
                match &sweep {
                    None => sweep = Some((meta, d.clone())),
                    Some((first, first_dir)) => {
                        let mut what = Vec::new();
                        if first.experiment != meta.experiment {
                            what.push(format!(
                                "experiment `{}` and `{}`",
                                first.experiment, meta.experiment
                            ));
                        }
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
                        if !what.is_empty() {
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
        let (cells, bad) = read_cells_lenient(&d)?;
        unreadable.extend(bad.into_iter().map(|(f, e)| {
            let why = match e {
                ExperimentError::BadJson { source, .. } => source.to_string(),
                other => other.to_string(),
            };
            (f, why)
        }));
        for (file, rec) in cells {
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
                    files.insert(key.clone(), file);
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
    // What the grid the shards declare holds: every record must be one of its items, and the
    // items no readable record covers are missing.
    let declared = match &sweep {
        Some((meta, dir)) => Some(declared_items(meta, &dir.join("sweep.toml"))?),
        None => None,
    };
    if let (Some(items), Some((meta, _))) = (&declared, &sweep) {
        let set: BTreeSet<&(String, u64)> = items.iter().collect();
        if let Some(key) = by_item.keys().find(|k| !set.contains(k)) {
            return Err(ExperimentError::MergeOutsideGrid {
                path: files[key].clone(),
                cell: key.0.clone(),
                seed: key.1,
                grid: if meta.grid.is_empty() {
                    meta.axes.join(" ")
                } else {
                    meta.grid.clone()
                },
                seeds: super::fmt_seeds(&meta.seeds),
            });
        }
    }
    let missing: Option<Vec<(String, u64)>> = declared.map(|items| {
        items
            .into_iter()
            .filter(|k| !by_item.contains_key(k))
            .collect()
    });
    if by_item.is_empty() && missing.is_none() {
        return Err(ExperimentError::NotAShard {
            input: inputs.first().cloned().unwrap_or_default(),
            reason: "holds no readable cell file, and no input has a sweep.toml: nothing to merge",
        });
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
        missing: missing
            .iter()
            .flatten()
            .map(|(c, seed)| format!("{c} seed {seed}"))
            .collect(),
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
        missing,
        unreadable,
        shards_missing: missing_shards(&metas),
    })
}

/// At most this many cells are listed by name in `merge`'s summary (`merge.toml` lists every
/// missing item).
const LISTED_CELLS: usize = 20;

/// `merge` with a printed summary. [`Outcome::Fail`] if the merged grid is incomplete or
/// unknown (no input declares it), a cell file could not be read, cells failed, or a claim
/// failed in some (cell, seed).
pub fn merge_command(inputs: &[PathBuf], out_dir: &Path, out: &mut dyn Write) -> Result<Outcome> {
    let r = merge(inputs, out_dir)?;
    let failed = r
        .records
        .iter()
        .filter(|r| r.status != CellStatus::Ok)
        .count();
    let w = |out: &mut dyn Write, line: String| {
        writeln!(out, "{line}").map_err(ExperimentError::Output)
    };
    w(
        out,
        format!(
            "merged {} items from {} shard(s) ({} duplicates dropped, {} failed) -> {}",
            r.records.len(),
            inputs.len(),
            r.duplicates,
            failed,
            out_dir.display()
        ),
    )?;
    match &r.missing {
        None => w(
            out,
            format!(
                "  grid unknown: no input has a sweep.toml declaring the grid, so whether these {} items are all of it cannot be told (merge the shard directories `sweep` wrote)",
                r.records.len()
            ),
        )?,
        Some(m) if m.is_empty() => w(
            out,
            format!("  complete: every item of the grid ({})", r.records.len()),
        )?,
        Some(m) => {
            w(
                out,
                format!(
                    "  incomplete: {} of the grid's {} items missing (listed in {}):",
                    m.len(),
                    r.expected.unwrap_or(m.len() + r.records.len()),
                    out_dir.join("merge.toml").display()
                ),
            )?;
            let mut by_cell: Vec<(&str, Vec<u64>)> = Vec::new();
            for (cell, seed) in m {
                match by_cell.last_mut() {
                    Some((c, seeds)) if c == cell => seeds.push(*seed),
                    _ => by_cell.push((cell, vec![*seed])),
                }
            }
            for (cell, seeds) in by_cell.iter().take(LISTED_CELLS) {
                let name = if cell.is_empty() { "(the one cell)" } else { cell };
                w(out, format!("    {name}: seeds {}", super::fmt_seeds(seeds)))?;
            }
            if by_cell.len() > LISTED_CELLS {
                w(
                    out,
                    format!("    ... and {} more cells", by_cell.len() - LISTED_CELLS),
                )?;
            }
        }
    }
    if !r.shards_missing.is_empty() {
        w(
            out,
            format!(
                "  shard(s) {} of the sweep not among the inputs",
                r.shards_missing.join(", ")
            ),
        )?;
    }
    for (f, why) in &r.unreadable {
        w(
            out,
            format!(
                "  unreadable cell file {} ({why}): its item counts as missing; rerun its shard's sweep, which recomputes it",
                f.display()
            ),
        )?;
    }
    let claims_failed = super::claims_failed(&r.records);
    if !claims_failed.is_empty() {
        w(
            out,
            format!("  claims failing: {}", claims_failed.join(", ")),
        )?;
    }
    Ok(
        if failed == 0 && r.complete() && r.unreadable.is_empty() && claims_failed.is_empty() {
            Outcome::Pass
        } else {
            Outcome::Fail
        },
    )
}

//! `sweep` and `merge`: an experiment over the cartesian product of `--set key=v1,v2` axes ×
//! seeds, in parallel (rayon), resumable, shardable.
//!
//! Layout of a sweep directory (default `sweeps/<experiment>/`):
//! ```text
//! sweep.toml             experiment, axes, seeds, shard, grid size
//! spec.resolved.toml     the base spec (before the axes)
//! cells/<cell>-<hash>-seed<s>.json   one finished (cell, seed), written atomically
//! summary.csv            one row per (cell, seed) of this share
//! aggregate.csv          one row per cell: mean, std, 95% t-interval per metric, claim pass rate
//! aggregate_long.csv     the same statistics, one row per cell and metric or claim
//! ```
//! A rerun skips every (cell, seed) whose cell file exists with the same identity (experiment,
//! resolved spec, input files' SHA-256, crate version; failed ones too, unless `retry_failed`);
//! a directory that holds another sweep (its `sweep.toml` differs) is refused before anything is
//! written. A failing cell (error or panic) is recorded with its
//! message and the sweep goes on. `--shard K/N` takes the items whose index (cell-major, then
//! seed) satisfies `index % N == K - 1`.
//!
//! | file | job |
//! |---|---|
//! | `grid.rs` | `--seeds`, `--shard`, the axes, their product, cell keys |
//! | `cells.rs` | the cell files ([`CellRecord`], [`CellStatus`]): what resuming reads |
//! | `summary.rs` | `summary.csv`, `aggregate.csv`, `aggregate_long.csv` |
//! | `merge.rs` | `merge`: shards into one sweep directory |
//! | this file | the sweep: prepare every cell, resume, run the rest in parallel |

mod cells;
mod grid;
mod merge;
mod summary;

pub use cells::{cell_file_name, CellClaim, CellRecord, CellStatus};
pub use grid::{cell_key, grid, grid_size, in_shard, parse_axis, parse_seeds, parse_shard};
pub(crate) use merge::read_cells;
pub use merge::{merge, merge_command, MergeReport};
pub use summary::write_summaries;

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use toml::Value;

use super::claims::{self, SeedClaims};
use super::identity::Identity;
use super::inputs::InputFiles;
use super::profile::Profile;
use super::progress::{Progress, ProgressMode};
use super::runner::{self, Outcome, Prepared, RunOptions};
use super::spec::{self, Spec};
use super::study::{self, RunCtx, RunOutput, SeedFailure};
use super::{
    check_bound, check_jobs, check_seed, error_chain, to_json, to_toml, write_file,
    ExperimentError, Registry, Result,
};
use crate::util::limits;

/// Options of `sensorimotor sweep`.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// Grid axes: `key=v1,v2,...` (keys relative to `[params]`, like `--set`).
    pub axes: Vec<String>,
    /// Seeds (each cell runs every seed).
    pub seeds: Vec<u64>,
    /// Worker threads (None: all cores).
    pub jobs: Option<usize>,
    /// Output directory (None: `sweeps/<experiment>`).
    pub out: Option<PathBuf>,
    /// `(K, N)`: run the K-th (1-based) of N shares.
    pub shard: Option<(usize, usize)>,
    /// Rerun cells recorded as failed.
    pub retry_failed: bool,
    /// Progress on stderr: a bar on a terminal, a line per finished (cell, seed) elsewhere, or
    /// nothing (`--quiet`).
    pub progress: ProgressMode,
    /// `--model other.xml`.
    pub model: Option<PathBuf>,
    /// `--label NAME`: recorded in `sweep.toml`; the default directory is
    /// `sweeps/<experiment>-<label>`.
    pub label: Option<String>,
    /// The working directory: command-line paths (`--set`, the axes) resolve against it, and a
    /// spec's without a file; a spec file's own against its experiment root ([`spec::root_of`]).
    pub base_dir: PathBuf,
    /// The defaults every cell starts from (`--profile`; below the axes).
    pub profile: Profile,
}

impl Default for SweepOptions {
    fn default() -> Self {
        SweepOptions {
            axes: Vec::new(),
            seeds: vec![0, 1, 2, 3, 4],
            jobs: None,
            out: None,
            shard: None,
            retry_failed: false,
            progress: ProgressMode::Auto,
            label: None,
            model: None,
            base_dir: std::env::current_dir().unwrap_or_else(|_| PathBuf::from(".")),
            profile: Profile::Ours,
        }
    }
}

/// What a sweep did.
#[derive(Debug, Clone)]
pub struct SweepReport {
    /// The sweep directory.
    pub dir: PathBuf,
    /// Every record of this share, in grid order.
    pub records: Vec<CellRecord>,
    /// Items run now.
    pub ran: usize,
    /// Items skipped because a cell file existed.
    pub skipped: usize,
    /// Items recorded as failed (now or before).
    pub failed: usize,
}

/// `sweep.toml`: what a sweep directory holds.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SweepMeta {
    /// Experiment name.
    pub experiment: String,
    /// Axes as given (`key=v1,v2`).
    pub axes: Vec<String>,
    /// Seeds.
    pub seeds: Vec<u64>,
    /// `K/N`, or empty for the whole grid.
    pub shard: String,
    /// Cells in the whole grid.
    pub cells: usize,
    /// (cell, seed) items in the whole grid.
    pub total_items: usize,
    /// Items in this share.
    pub share_items: usize,
    /// Hash of the base resolved spec.
    pub base_spec_hash: String,
    /// The grid, canonical: `key=[v1, v2]` per axis in key order, `;`-joined (absent in
    /// directories written before it was recorded, which are then not resumed).
    #[serde(default)]
    pub grid: String,
    /// Hash of the base spec's identity ([`Identity::hash`]).
    #[serde(default)]
    pub identity_hash: String,
    /// The base spec's identity: experiment, spec hash, `--model`, input files with their
    /// SHA-256, crate version.
    #[serde(default)]
    pub identity: Option<Identity>,
    /// `--label`, if given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
}

/// One cell of the grid, prepared (resolved and checked by its study).
struct GridCell {
    /// Canonical key ([`cell_key`]).
    key: String,
    /// The axes' values.
    values: BTreeMap<String, Value>,
    /// The spec with the cell's values set.
    prepared: Prepared,
    /// Hash of the cell's identity (what its cell files must carry to be reused).
    identity_hash: String,
    /// [`Identity::inputs_label`] of the cell.
    inputs: String,
}

/// `key=[v1, v2]` per axis in key order, `;`-joined: two sweeps have the same grid iff these
/// are equal (whatever the order of their `--set` flags).
fn canonical_grid(axes: &[(String, Vec<Value>)]) -> String {
    grid::axes_by_key(axes)
        .iter()
        .map(|(k, v)| {
            let vals: Vec<String> = v.iter().map(|x| x.to_string()).collect();
            format!("{k}=[{}]", vals.join(", "))
        })
        .collect::<Vec<_>>()
        .join(";")
}

/// Seeds for a message: all of them, or the first one and the count.
fn fmt_seeds(seeds: &[u64]) -> String {
    if seeds.len() <= 8 {
        format!("{seeds:?}")
    } else {
        format!("[{}, ... ({} seeds)]", seeds[0], seeds.len())
    }
}

/// Makes sure `dir` holds no other sweep (nor other files a sweep writes) before anything is
/// written there: a directory with a `sweep.toml` of the same experiment, grid, seeds, shard and
/// identity is this sweep (resumed); any other is refused.
fn claim_sweep_dir(dir: &Path, meta: &SweepMeta) -> Result<()> {
    let path = dir.join("sweep.toml");
    if !path.exists() {
        for f in [
            "cells",
            "summary.csv",
            "aggregate.csv",
            "aggregate_long.csv",
            "spec.resolved.toml",
            "merge.toml",
        ] {
            if dir.join(f).exists() {
                return Err(ExperimentError::OccupiedOut {
                    dir: dir.to_path_buf(),
                    what: format!("`{f}` but no sweep.toml (it is not a sweep directory)"),
                });
            }
        }
        return Ok(());
    }
    let text = super::read_file(&path)?;
    let Ok(old) = toml::from_str::<SweepMeta>(&text) else {
        return Err(ExperimentError::OtherSweep {
            dir: dir.to_path_buf(),
            what: "its sweep.toml is not one `sweep` writes".into(),
        });
    };
    let mut what = Vec::new();
    if old.experiment != meta.experiment {
        what.push(format!(
            "experiment `{}`, not `{}`",
            old.experiment, meta.experiment
        ));
    } else if old.identity_hash != meta.identity_hash {
        match (&old.identity, &meta.identity) {
            (Some(o), Some(n)) => {
                let d = n.differences(o);
                if d.is_empty() {
                    what.push("another result identity".into());
                } else {
                    what.extend(d);
                }
            }
            _ => what.push(
                "written by an earlier version of sensorimotor, without the identity of its results"
                    .into(),
            ),
        }
    }
    if old.label != meta.label {
        let f = |l: &Option<String>| l.as_deref().map_or("none".into(), |l| format!("`{l}`"));
        what.push(format!("label {}, not {}", f(&old.label), f(&meta.label)));
    }
    if old.grid != meta.grid {
        what.push(format!("grid `{}`, not `{}`", old.grid, meta.grid));
    }
    if old.seeds != meta.seeds {
        what.push(format!(
            "seeds {}, not {}",
            fmt_seeds(&old.seeds),
            fmt_seeds(&meta.seeds)
        ));
    }
    if old.shard != meta.shard {
        let f = |s: &str| {
            if s.is_empty() {
                "none".to_string()
            } else {
                s.to_string()
            }
        };
        what.push(format!("shard {}, not {}", f(&old.shard), f(&meta.shard)));
    }
    if what.is_empty() {
        Ok(())
    } else {
        Err(ExperimentError::OtherSweep {
            dir: dir.to_path_buf(),
            what: what.join("; "),
        })
    }
}

/// One (cell, seed) still to run.
struct Todo {
    /// Position in this share's items.
    pos: usize,
    /// Index of the cell.
    cell: usize,
    seed: u64,
    /// Its cell file.
    path: PathBuf,
}

/// Runs a sweep of one experiment.
/// A sweep's axes: each key with its values, in the order given.
type Axes = Vec<(String, Vec<Value>)>;

/// The sweep's axes and grid size, after checking `--jobs`, the seeds and the grid's bounds.
fn check_sweep_args(opts: &SweepOptions) -> Result<(Axes, usize)> {
    check_jobs(opts.jobs)?;
    if let Some(l) = &opts.label {
        super::check_label(l)?;
    }
    if opts.seeds.is_empty() {
        return Err(ExperimentError::BadSeeds {
            arg: String::new(),
            reason: "no seeds".into(),
        });
    }
    check_bound(
        "--seeds (number of seeds)",
        opts.seeds.len() as u128,
        "MAX_SEEDS",
        limits::MAX_SEEDS as u128,
        "each seed is a whole run of the study",
    )?;
    for &s in &opts.seeds {
        check_seed("--seeds", s)?;
    }
    let axes: Vec<(String, Vec<Value>)> = opts
        .axes
        .iter()
        .map(|a| parse_axis(a))
        .collect::<Result<_>>()?;
    // One axis per key: a second `--set` of the same key would silently replace the first.
    for (i, (k, v)) in axes.iter().enumerate() {
        if let Some((_, first)) = axes[..i].iter().find(|(k0, _)| k0 == k) {
            let list = |v: &[Value]| v.iter().map(Value::to_string).collect::<Vec<_>>().join(",");
            return Err(ExperimentError::InvalidKey {
                origin: "--set".into(),
                key: format!("params.{k}"),
                reason: format!(
                    "is given as two axes (`--set {k}={}` and `--set {k}={}`): give one axis with every value, `--set {k}={},{}`",
                    list(first),
                    list(v),
                    list(first),
                    list(v)
                ),
            });
        }
    }
    let n_cells = grid_size(&axes)?;
    check_bound(
        "sweep grid (items: cells x seeds)",
        n_cells as u128 * opts.seeds.len() as u128,
        "MAX_SWEEP_ITEMS",
        limits::MAX_SWEEP_ITEMS as u128,
        "each (cell, seed) is a run of the study and a cell file",
    )?;
    Ok((axes, n_cells))
}

/// Every cell of the grid prepared (spec resolved and checked, identity hashed) before anything
/// runs, so that a bad axis value stops everything; two cells that resolve to one spec are an
/// error. Also returns the base (axis-free) preparation and its identity.
fn prepare_cells(
    spec: &Spec,
    registry: &Registry,
    opts: &SweepOptions,
    axes: &[(String, Vec<Value>)],
    n_cells: usize,
    files: &InputFiles,
) -> Result<(runner::Prepared, Identity, Vec<GridCell>)> {
    let model = opts.model.as_deref();
    let identity_of = |p: &Prepared| Identity::of_read(p, model, &opts.base_dir, files);
    let profile = opts.profile.overrides();
    let base = runner::prepare(spec, registry, &profile)?;
    let base_identity = identity_of(&base)?;
    let mut cells = Vec::with_capacity(n_cells);
    let mut seen: BTreeMap<String, String> = BTreeMap::new();
    for values in grid(axes) {
        let sets: Vec<String> = profile
            .iter()
            .cloned()
            .chain(values.iter().map(|(k, v)| format!("{k}={v}")))
            .collect();
        let prepared = runner::prepare(spec, registry, &sets)?;
        let key = cell_key(&values);
        let identity = identity_of(&prepared)?;
        let identity_hash = identity.hash();
        if let Some(first) = seen.insert(identity_hash.clone(), key.clone()) {
            return Err(ExperimentError::DuplicateCell { first, second: key });
        }
        cells.push(GridCell {
            key,
            values,
            prepared,
            identity_hash,
            inputs: identity.inputs_label(),
        });
    }
    if let Some(m) = model {
        reject_axes_under_model(&cells, m, &opts.base_dir)?;
    }
    Ok((base, base_identity, cells))
}

/// With `--model`, an axis that chooses the model file (`arm.model`) would sweep nothing: each
/// cell would run the `--model` arm. Found by content, whatever the study calls its model key:
/// two cells that read different files without `--model`, and the same ones with it.
fn reject_axes_under_model(cells: &[GridCell], model: &Path, base_dir: &Path) -> Result<()> {
    let read_without_model = |c: &GridCell| -> Vec<PathBuf> {
        let ctx = RunCtx {
            experiment: &c.prepared.resolved.spec.name,
            seed: 0,
            model_override: None,
            root: c.prepared.root.as_deref().unwrap_or(base_dir),
            cwd: base_dir,
            cli_overrides: &c.prepared.resolved.overrides,
            true_model: false,
            inputs: None,
            work: None,
        };
        let mut paths: Vec<PathBuf> = c
            .prepared
            .study
            .inputs(&ctx)
            .iter()
            .map(|p| crate::util::canonical_path(&base_dir.join(p)))
            .collect();
        paths.sort();
        paths
    };
    let Some(first) = cells.first() else {
        return Ok(());
    };
    let first_paths = read_without_model(first);
    for c in &cells[1..] {
        if c.inputs == first.inputs && read_without_model(c) != first_paths {
            let axes: Vec<String> = c
                .values
                .iter()
                .filter(|(k, v)| first.values.get(*k) != Some(v))
                .map(|(k, _)| format!("`{k}`"))
                .collect();
            return Err(ExperimentError::AxisOverriddenByModel {
                axes: axes.join(", "),
                model: model.to_path_buf(),
            });
        }
    }
    Ok(())
}

pub fn sweep(spec: &Spec, registry: &Registry, opts: &SweepOptions) -> Result<SweepReport> {
    let (axes, n_cells) = check_sweep_args(opts)?;
    let n_seeds = opts.seeds.len();
    // Prepare every cell before anything runs: a bad axis stops everything.
    // Every input read once, for the identities and every cell's seeds.
    let files = InputFiles::new();
    let (base, base_identity, cells) = prepare_cells(spec, registry, opts, &axes, n_cells, &files)?;
    // Every cell on the run's inputs before anything runs (e.g. targets the arm cannot reach).
    if let Some(&first) = opts.seeds.first() {
        let inputs = RunOptions {
            model: opts.model.clone(),
            base_dir: opts.base_dir.clone(),
            inputs: files.clone(),
            ..RunOptions::default()
        };
        for c in &cells {
            runner::preflight(&c.prepared, first, &inputs)?;
        }
    }
    // The sweep directory: this sweep's (resumed) or new.
    let dir = opts
        .out
        .clone()
        .unwrap_or_else(|| default_dir(&spec.name, opts.label.as_deref()));
    let cells_dir = dir.join("cells");
    let total = cells.len() * n_seeds;
    let items: Vec<(usize, usize)> = (0..total)
        .filter(|&i| in_shard(i, opts.shard))
        .map(|i| (i / n_seeds, i % n_seeds))
        .collect();
    let meta = SweepMeta {
        experiment: spec.name.clone(),
        axes: opts.axes.clone(),
        seeds: opts.seeds.clone(),
        shard: opts
            .shard
            .map(|(k, n)| format!("{k}/{n}"))
            .unwrap_or_default(),
        cells: cells.len(),
        total_items: total,
        share_items: items.len(),
        base_spec_hash: base.resolved.hash(),
        grid: canonical_grid(&axes),
        identity_hash: base_identity.hash(),
        identity: Some(base_identity.clone()),
        label: opts.label.clone(),
    };
    claim_sweep_dir(&dir, &meta)?;
    std::fs::create_dir_all(&cells_dir)
        .map_err(|e| ExperimentError::io("creating", &cells_dir, e))?;
    let stale = crate::util::remove_stale_temp_files(&cells_dir);
    if stale > 0 {
        eprintln!(
            "note: removed {stale} temporary file(s) of an interrupted sweep from {}",
            cells_dir.display()
        );
    }
    write_file(
        &dir.join("sweep.toml"),
        to_toml("sweep.toml", &meta)?.as_bytes(),
    )?;
    write_file(
        &dir.join("spec.resolved.toml"),
        base.resolved.to_toml_string_with(&base_identity).as_bytes(),
    )?;
    // Resume: the items whose cell file already holds this cell's result.
    let (mut done, todo) = finished(&spec.name, &cells, &items, &cells_dir, opts);
    let skipped = done.len();
    // Run the rest in parallel, each written to its cell file as it finishes.
    let pb = Progress::new(
        opts.progress,
        todo.len(),
        "items",
        &spec.name,
        "{prefix} [{elapsed_precise}] {wide_bar} {pos}/{len} cells (eta {eta}) {msg}",
    );
    let failed_now = AtomicUsize::new(0);
    // A sweep measures the loop as configured; the studies' true-model baselines (minutes per
    // cell) are not run. `--set 'agent.dynamics="gp","true"'` sweeps the true model itself.
    let run_opts = RunOptions {
        model: opts.model.clone(),
        base_dir: opts.base_dir.clone(),
        true_model: Some(false),
        inputs: files.clone(),
        ..RunOptions::default()
    };
    let new: Vec<Result<(usize, CellRecord)>> = runner::pool(opts.jobs)?.install(|| {
        todo.par_iter()
            .map(|t| {
                let work = pb.work_reporter(item_name(&cells[t.cell].key, t.seed));
                let rec = run_cell(&spec.name, &cells[t.cell], t, &run_opts, work.as_ref());
                let failed = rec.status != CellStatus::Ok;
                if failed {
                    let f = failed_now.fetch_add(1, Ordering::Relaxed) + 1;
                    pb.set_message(format!("{f} failed"));
                }
                write_file(&t.path, &to_json("a cell file", &rec)?)?;
                pb.item_done(&item_name(&rec.cell, t.seed), failed);
                Ok((t.pos, rec))
            })
            .collect()
    });
    pb.finish();
    let ran = new.len();
    for r in new {
        let (pos, rec) = r?;
        done.insert(pos, rec);
    }
    let records: Vec<CellRecord> = done.into_values().collect();
    let failed = records
        .iter()
        .filter(|r| r.status != CellStatus::Ok)
        .count();
    write_summaries(&dir, &records)?;
    // A claim on a metric no cell wrote is a spec error, found once the cells ran.
    let mut ok = records
        .iter()
        .filter(|r| r.status == CellStatus::Ok)
        .peekable();
    if ok.peek().is_some() {
        runner::check_claim_metrics(spec, ok.flat_map(|r| r.metrics.keys()))?;
    }
    Ok(SweepReport {
        dir,
        records,
        ran,
        skipped,
        failed,
    })
}

/// Splits this share's items into those a cell file already records (same cell key, seed and
/// resolved-spec hash; a failed one only without `retry_failed`) and those still to run.
fn finished(
    experiment: &str,
    cells: &[GridCell],
    items: &[(usize, usize)],
    cells_dir: &Path,
    opts: &SweepOptions,
) -> (BTreeMap<usize, CellRecord>, Vec<Todo>) {
    let mut done = BTreeMap::new();
    let mut todo = Vec::new();
    for (pos, &(ci, si)) in items.iter().enumerate() {
        let c = &cells[ci];
        let seed = opts.seeds[si];
        let path = cells_dir.join(cell_file_name(experiment, &c.key, seed));
        match cells::read_record(&path) {
            Some(rec)
                if rec.identity.as_deref() == Some(c.identity_hash.as_str())
                    && rec.experiment == experiment
                    && rec.spec_hash == c.prepared.resolved.hash()
                    && rec.cell == c.key
                    && rec.seed == seed
                    && (rec.status == CellStatus::Ok || !opts.retry_failed) =>
            {
                done.insert(pos, rec);
            }
            _ => todo.push(Todo {
                pos,
                cell: ci,
                seed,
                path,
            }),
        }
    }
    (done, todo)
}

/// A sweep's directory without `--out`: `sweeps/<experiment>`, or `sweeps/<experiment>-<label>`
/// with `--label`.
pub fn default_dir(experiment: &str, label: Option<&str>) -> PathBuf {
    let name = match label {
        Some(l) => format!("{experiment}-{l}"),
        None => experiment.to_string(),
    };
    PathBuf::from("sweeps").join(name)
}

/// A (cell, seed) as progress names it: `agent.babble_samples=40 seed 1` (`seed 1` without axes).
fn item_name(cell: &str, seed: u64) -> String {
    if cell.is_empty() {
        format!("seed {seed}")
    } else {
        format!("{cell} seed {seed}")
    }
}

/// Runs one (cell, seed) and records it: its metrics and claims, or its failure.
fn run_cell(
    experiment: &str,
    cell: &GridCell,
    t: &Todo,
    opts: &RunOptions,
    work: Option<&crate::util::work::WorkReporter>,
) -> CellRecord {
    let t0 = Instant::now();
    let prepared = &cell.prepared;
    let ctx = RunCtx {
        work,
        ..runner::ctx(prepared, t.seed, opts)
    };
    let out = study::run_seed(prepared.study.as_ref(), &ctx);
    let claim_specs = &prepared.resolved.spec.claims;
    let (status, error, metrics, claims) = match out {
        Ok(o) => {
            let (metrics, claims) = measured(&o, t.seed, claim_specs);
            (CellStatus::Ok, None, metrics, claims)
        }
        Err(e) => (
            CellStatus::Error,
            Some(failure_message(&e)),
            BTreeMap::new(),
            {
                let failed = CellClaim {
                    value: None,
                    passed: false,
                    censored: false,
                };
                claim_specs
                    .keys()
                    .map(|id| (id.clone(), failed.clone()))
                    .collect()
            },
        ),
    };
    CellRecord {
        experiment: experiment.to_string(),
        cell_index: t.cell,
        cell: cell.key.clone(),
        params: cell
            .values
            .iter()
            .map(|(k, v)| (k.clone(), v.to_string()))
            .collect(),
        seed: t.seed,
        spec_hash: prepared.resolved.hash(),
        identity: Some(cell.identity_hash.clone()),
        inputs: Some(cell.inputs.clone()),
        status,
        error,
        metrics,
        claims,
        duration_s: t0.elapsed().as_secs_f64(),
    }
}

type Measured = (BTreeMap<String, Option<f64>>, BTreeMap<String, CellClaim>);

/// A cell's metrics (non-finite as None) and its claims evaluated on its one seed.
fn measured(
    o: &RunOutput,
    seed: u64,
    claim_specs: &BTreeMap<String, claims::ClaimSpec>,
) -> Measured {
    let metrics = o
        .metrics
        .iter()
        .map(|(k, v)| (k.clone(), summary::finite(*v)))
        .collect();
    let sc = SeedClaims::of(seed, o);
    let claims = claims::evaluate(claim_specs, &[sc])
        .into_iter()
        .map(|c| {
            (
                c.id,
                CellClaim {
                    value: c.value,
                    passed: c.passed,
                    censored: c.per_seed.iter().any(|p| p.censored),
                },
            )
        })
        .collect();
    (metrics, claims)
}

/// The `error` of a failed cell: the failure and its causes on one line.
fn failure_message(e: &SeedFailure) -> String {
    error_chain(e)
}

/// `sensorimotor sweep`: runs and prints a one-line summary. [`Outcome::Fail`] if a cell failed
/// or a claim failed in some (cell, seed) (the exit codes of `run`: 1 when a claim fails).
pub fn sweep_command(
    target: &str,
    dir: &Path,
    registry: &Registry,
    opts: &SweepOptions,
    out: &mut dyn Write,
) -> Result<Outcome> {
    let spec = Spec::load(&spec::locate(target, dir)?)?;
    // The sweep writes `spec.resolved.toml` and `sweep.toml` into its directory: inside the
    // experiments directory they would be read as experiments (`run all`), and around it a
    // resumed sweep would treat the specs as its own files.
    if let Some(sweep_out) = &opts.out {
        if crate::util::is_within(sweep_out, dir) || crate::util::is_within(dir, sweep_out) {
            return Err(ExperimentError::OutputOverlaps {
                flag: "sweep --out",
                out: sweep_out.clone(),
                input: dir.to_path_buf(),
                what: "--experiments",
            });
        }
    }
    let r = sweep(&spec, registry, opts)?;
    writeln!(
        out,
        "{}: {} items ({} run now, {} reused from cell files), {} failed -> {}",
        spec.name,
        r.records.len(),
        r.ran,
        r.skipped,
        r.failed,
        r.dir.display()
    )
    .map_err(ExperimentError::Output)?;
    for rec in r.records.iter().filter(|r| r.status != CellStatus::Ok) {
        writeln!(
            out,
            "  failed: {} seed {}: {}",
            rec.cell,
            rec.seed,
            rec.error.as_deref().unwrap_or("")
        )
        .map_err(ExperimentError::Output)?;
    }
    let claims_failed = claims_failed(&r.records);
    if !claims_failed.is_empty() {
        writeln!(out, "  claims failing: {}", claims_failed.join(", "))
            .map_err(ExperimentError::Output)?;
    }
    Ok(if r.failed == 0 && claims_failed.is_empty() {
        Outcome::Pass
    } else {
        Outcome::Fail
    })
}

/// Each claim that failed in some successful (cell, seed), with in how many of the records it
/// was measured (`C3 in 4/6`).
pub(crate) fn claims_failed(records: &[CellRecord]) -> Vec<String> {
    let mut by_claim: BTreeMap<&str, (usize, usize)> = BTreeMap::new();
    for r in records.iter().filter(|r| r.status == CellStatus::Ok) {
        for (id, c) in &r.claims {
            let e = by_claim.entry(id.as_str()).or_default();
            e.1 += 1;
            if !c.passed {
                e.0 += 1;
            }
        }
    }
    by_claim
        .into_iter()
        .filter(|(_, (f, _))| *f > 0)
        .map(|(id, (f, n))| format!("{id} in {f}/{n}"))
        .collect()
}

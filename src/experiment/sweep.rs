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
//! ```
//! A rerun skips every (cell, seed) whose cell file exists with the same resolved-spec hash
//! (failed ones too, unless `retry_failed`). A failing cell (error or panic) is recorded with its
//! message and the sweep goes on. `--shard K/N` takes the items whose index (cell-major, then
//! seed) satisfies `index % N == K - 1`.

use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use toml::Value;

use super::claims::{self, SeedClaims};
use super::runner::{self, Outcome, RunOptions};
use super::spec::{self, ResolvedSpec, Spec};
use super::table;
use super::{read_file, write_file, ExperimentError, Registry, Result};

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
    /// Show the progress bar (on stderr; indicatif hides it when stderr is not a terminal).
    pub progress: bool,
    /// `--model other.xml`.
    pub model: Option<PathBuf>,
    /// Directory relative paths in `[params]` resolve against.
    pub base_dir: PathBuf,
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
            progress: true,
            model: None,
            base_dir: std::env::current_dir().unwrap_or_else(|_| PathBuf::from(".")),
        }
    }
}

/// One claim's value in one cell and seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellClaim {
    /// Measured value (None: not measured or not finite).
    pub value: Option<f64>,
    /// Whether it passed.
    pub passed: bool,
}

/// A finished (cell, seed): the JSON cell file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellRecord {
    /// Experiment name.
    pub experiment: String,
    /// Index of the cell in the grid (cell-major order).
    pub cell_index: usize,
    /// Canonical cell key: `key=value` pairs (TOML literals), `,`-joined, keys sorted.
    pub cell: String,
    /// The cell's parameters (key → TOML literal).
    pub params: BTreeMap<String, String>,
    /// The seed.
    pub seed: u64,
    /// FNV-1a hash of the cell's resolved spec (a rerun reuses the record only if it matches).
    pub spec_hash: String,
    /// `"ok"` or `"error"`.
    pub status: String,
    /// The error or panic message, for a failed cell.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Metrics (non-finite values are stored as null).
    pub metrics: BTreeMap<String, Option<f64>>,
    /// Claims.
    pub claims: BTreeMap<String, CellClaim>,
    /// Wall time of this cell, seconds.
    pub duration_s: f64,
}

impl CellRecord {
    /// Whether two records carry the same result (ignoring the wall time).
    pub fn same_result(&self, other: &CellRecord) -> bool {
        self.cell == other.cell
            && self.seed == other.seed
            && self.status == other.status
            && self.error == other.error
            && self.metrics == other.metrics
            && self.claims == other.claims
            && self.spec_hash == other.spec_hash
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

/// Parses `--seeds`: a half-open range `0..8`, an inclusive `0..=7`, a list `1,2,5`, or one seed.
pub fn parse_seeds(s: &str) -> Result<Vec<u64>> {
    let bad = || {
        ExperimentError::Sweep(format!(
            "--seeds `{s}`: expected a range `0..8` (half-open), `0..=7`, or a list `1,2,5`"
        ))
    };
    let s = s.trim();
    let seeds: Vec<u64> = if let Some((a, b)) = s.split_once("..=") {
        let (a, b): (u64, u64) = (
            a.trim().parse().map_err(|_| bad())?,
            b.trim().parse().map_err(|_| bad())?,
        );
        (a..=b).collect()
    } else if let Some((a, b)) = s.split_once("..") {
        let (a, b): (u64, u64) = (
            a.trim().parse().map_err(|_| bad())?,
            b.trim().parse().map_err(|_| bad())?,
        );
        (a..b).collect()
    } else {
        s.split(',')
            .map(|x| x.trim().parse::<u64>().map_err(|_| bad()))
            .collect::<Result<_>>()?
    };
    if seeds.is_empty() {
        return Err(bad());
    }
    let set: BTreeSet<_> = seeds.iter().collect();
    if set.len() != seeds.len() {
        return Err(ExperimentError::Sweep(format!(
            "--seeds `{s}` lists a seed twice"
        )));
    }
    Ok(seeds)
}

/// Parses `--shard K/N` (1 <= K <= N).
pub fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let bad = || {
        ExperimentError::Sweep(format!(
            "--shard `{s}`: expected K/N with 1 <= K <= N, e.g. `2/8`"
        ))
    };
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if k == 0 || n == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

/// Splits on commas outside brackets, braces and quotes.
fn split_top_level(s: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut depth = 0i32;
    let mut quote: Option<char> = None;
    let mut cur = String::new();
    for c in s.chars() {
        match quote {
            Some(q) => {
                if c == q {
                    quote = None;
                }
                cur.push(c);
            }
            None => match c {
                '"' | '\'' => {
                    quote = Some(c);
                    cur.push(c);
                }
                '[' | '{' => {
                    depth += 1;
                    cur.push(c);
                }
                ']' | '}' => {
                    depth -= 1;
                    cur.push(c);
                }
                ',' if depth == 0 => out.push(std::mem::take(&mut cur)),
                _ => cur.push(c),
            },
        }
    }
    out.push(cur);
    out
}

/// Parses one axis `key=v1,v2,...` (commas inside `[..]`, `{..}` or quotes do not split).
pub fn parse_axis(arg: &str) -> Result<(String, Vec<Value>)> {
    let (key, values) = arg
        .split_once('=')
        .ok_or_else(|| ExperimentError::BadOverride {
            arg: arg.to_string(),
        })?;
    let key = spec::normalise_key(key.trim());
    if key.is_empty() {
        return Err(ExperimentError::BadOverride {
            arg: arg.to_string(),
        });
    }
    let vals: Vec<Value> = split_top_level(values)
        .iter()
        .map(|v| v.trim())
        .filter(|v| !v.is_empty())
        .map(spec::parse_value)
        .collect();
    if vals.is_empty() {
        return Err(ExperimentError::Sweep(format!("--set `{arg}`: no values")));
    }
    Ok((key, vals))
}

/// The grid: the cartesian product of the axes, keys in sorted order (a key given twice: the
/// last one wins). Each cell maps key → value.
pub fn grid(axes: &[(String, Vec<Value>)]) -> Vec<BTreeMap<String, Value>> {
    let mut by_key: BTreeMap<String, Vec<Value>> = BTreeMap::new();
    for (k, v) in axes {
        by_key.insert(k.clone(), v.clone());
    }
    let mut cells = vec![BTreeMap::new()];
    for (k, vals) in &by_key {
        let mut next = Vec::with_capacity(cells.len() * vals.len());
        for c in &cells {
            for v in vals {
                let mut c2 = c.clone();
                c2.insert(k.clone(), v.clone());
                next.push(c2);
            }
        }
        cells = next;
    }
    cells
}

/// The canonical key of a cell: `a=1,b="x"` (empty for the single cell of an axis-less sweep).
pub fn cell_key(cell: &BTreeMap<String, Value>) -> String {
    cell.iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// The cell file name: a readable, sanitised key, a hash of the exact key, and the seed.
pub fn cell_file_name(key: &str, seed: u64) -> String {
    let mut readable: String = key
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '-' || c == '_' || c == '=' {
                c
            } else {
                '_'
            }
        })
        .collect();
    readable.truncate(80);
    if readable.is_empty() {
        readable.push_str("base");
    }
    let h = super::provenance::fnv1a_hex(key.as_bytes());
    format!("{readable}-{}-seed{seed}.json", &h[..8])
}

/// Whether the item at `index` is in shard `(k, n)`.
pub fn in_shard(index: usize, shard: Option<(usize, usize)>) -> bool {
    match shard {
        None => true,
        Some((k, n)) => index % n == k - 1,
    }
}

fn read_record(path: &Path) -> Option<CellRecord> {
    let text = std::fs::read_to_string(path).ok()?;
    serde_json::from_str(&text).ok()
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// Two-sided 97.5% quantile of Student's t with `df` degrees of freedom (table to 30, then the
/// Cornish-Fisher expansion around the normal quantile).
pub fn t975(df: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    if df == 0 {
        return f64::NAN;
    }
    if df <= 30 {
        return T[df - 1];
    }
    let z = 1.959_964;
    let d = df as f64;
    z + (z * z * z + z) / (4.0 * d)
        + (5.0 * z.powi(5) + 16.0 * z.powi(3) + 3.0 * z) / (96.0 * d * d)
}

/// Mean, sample standard deviation, and the 95% t-interval of the mean of the finite values.
pub fn mean_std_ci(xs: &[f64]) -> (f64, f64, f64, f64, usize) {
    let v: Vec<f64> = xs.iter().copied().filter(|x| x.is_finite()).collect();
    let n = v.len();
    if n == 0 {
        return (f64::NAN, f64::NAN, f64::NAN, f64::NAN, 0);
    }
    let mean = v.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return (mean, f64::NAN, f64::NAN, f64::NAN, 1);
    }
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    let std = var.sqrt();
    let half = t975(n - 1) * std / (n as f64).sqrt();
    (mean, std, mean - half, mean + half, n)
}

/// Writes `summary.csv` and `aggregate.csv` for the records (sorted by cell index, then seed).
pub fn write_summaries(dir: &Path, records: &[CellRecord]) -> Result<()> {
    let mut recs: Vec<&CellRecord> = records.iter().collect();
    recs.sort_by(|a, b| (a.cell_index, &a.cell, a.seed).cmp(&(b.cell_index, &b.cell, b.seed)));
    let pkeys: BTreeSet<&String> = recs.iter().flat_map(|r| r.params.keys()).collect();
    let mkeys: BTreeSet<&String> = recs.iter().flat_map(|r| r.metrics.keys()).collect();
    let ckeys: BTreeSet<&String> = recs.iter().flat_map(|r| r.claims.keys()).collect();
    let f = |x: Option<f64>| x.map(table::fmt_f64).unwrap_or_default();
    // summary.csv
    let mut header: Vec<String> = pkeys.iter().map(|k| format!("param_{k}")).collect();
    header.extend(["seed".to_string(), "status".to_string()]);
    header.extend(mkeys.iter().map(|k| k.to_string()));
    for c in &ckeys {
        header.push(format!("claim_{c}"));
        header.push(format!("claim_{c}_passed"));
    }
    header.extend(["duration_s".to_string(), "error".to_string()]);
    let rows: Vec<Vec<String>> = recs
        .iter()
        .map(|r| {
            let mut row: Vec<String> = pkeys
                .iter()
                .map(|k| r.params.get(*k).cloned().unwrap_or_default())
                .collect();
            row.push(r.seed.to_string());
            row.push(r.status.clone());
            row.extend(
                mkeys
                    .iter()
                    .map(|k| f(r.metrics.get(*k).copied().flatten())),
            );
            for c in &ckeys {
                let cl = r.claims.get(*c);
                row.push(f(cl.and_then(|c| c.value)));
                row.push(
                    cl.map(|c| if c.passed { "1" } else { "0" })
                        .unwrap_or("0")
                        .to_string(),
                );
            }
            row.push(table::fmt_f64(r.duration_s));
            row.push(r.error.clone().unwrap_or_default());
            row
        })
        .collect();
    write_file(
        &dir.join("summary.csv"),
        &table::strings_to_csv(&header, &rows)?,
    )?;
    // aggregate.csv: group by cell (in order of first appearance).
    let mut groups: Vec<(&str, Vec<&CellRecord>)> = Vec::new();
    for r in &recs {
        match groups.iter_mut().find(|(k, _)| *k == r.cell) {
            Some((_, g)) => g.push(r),
            None => groups.push((&r.cell, vec![r])),
        }
    }
    let mut header: Vec<String> = pkeys.iter().map(|k| format!("param_{k}")).collect();
    header.extend(["n_seeds", "n_ok", "n_error"].map(String::from));
    for m in &mkeys {
        for s in ["mean", "std", "ci95_lo", "ci95_hi"] {
            header.push(format!("{m}_{s}"));
        }
    }
    for c in &ckeys {
        header.push(format!("claim_{c}_mean"));
        header.push(format!("claim_{c}_pass_rate"));
    }
    let rows: Vec<Vec<String>> = groups
        .iter()
        .map(|(_, g)| {
            let first = g[0];
            let mut row: Vec<String> = pkeys
                .iter()
                .map(|k| first.params.get(*k).cloned().unwrap_or_default())
                .collect();
            let ok: Vec<&&CellRecord> = g.iter().filter(|r| r.status == "ok").collect();
            row.push(g.len().to_string());
            row.push(ok.len().to_string());
            row.push((g.len() - ok.len()).to_string());
            for m in &mkeys {
                let xs: Vec<f64> = ok
                    .iter()
                    .filter_map(|r| r.metrics.get(*m).copied().flatten())
                    .collect();
                let (mean, std, lo, hi, _) = mean_std_ci(&xs);
                for x in [mean, std, lo, hi] {
                    row.push(f(finite(x)));
                }
            }
            for c in &ckeys {
                let xs: Vec<f64> = ok
                    .iter()
                    .filter_map(|r| r.claims.get(*c).and_then(|c| c.value))
                    .collect();
                row.push(f(finite(mean_std_ci(&xs).0)));
                let passed = g
                    .iter()
                    .filter(|r| r.claims.get(*c).is_some_and(|c| c.passed))
                    .count();
                row.push(table::fmt_f64(passed as f64 / g.len() as f64));
            }
            row
        })
        .collect();
    write_file(
        &dir.join("aggregate.csv"),
        &table::strings_to_csv(&header, &rows)?,
    )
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
}

/// Runs a sweep of one experiment.
pub fn sweep(spec: &Spec, registry: &Registry, opts: &SweepOptions) -> Result<SweepReport> {
    let study = runner::study_for(spec, registry)?;
    let base = spec::resolve_with_study(spec, study.as_ref(), &[])?;
    let axes: Vec<(String, Vec<Value>)> = opts
        .axes
        .iter()
        .map(|a| parse_axis(a))
        .collect::<Result<_>>()?;
    let cells = grid(&axes);
    if opts.seeds.is_empty() {
        return Err(ExperimentError::Sweep("--seeds: no seeds".into()));
    }
    // Resolve and validate every cell before anything runs: a bad axis stops everything.
    let mut resolved: Vec<(String, BTreeMap<String, Value>, ResolvedSpec)> =
        Vec::with_capacity(cells.len());
    for c in &cells {
        let sets: Vec<String> = c.iter().map(|(k, v)| format!("{k}={v}")).collect();
        let r = spec::resolve_with_study(spec, study.as_ref(), &sets)?;
        resolved.push((cell_key(c), c.clone(), r));
    }
    let dir = opts
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("sweeps").join(&spec.name));
    let cells_dir = dir.join("cells");
    std::fs::create_dir_all(&cells_dir)
        .map_err(|e| ExperimentError::io("creating", &cells_dir, e))?;
    let n_seeds = opts.seeds.len();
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
        base_spec_hash: base.hash(),
    };
    write_file(
        &dir.join("sweep.toml"),
        toml::to_string(&meta)
            .map_err(|e| ExperimentError::Sweep(format!("serialising sweep.toml: {e}")))?
            .as_bytes(),
    )?;
    write_file(
        &dir.join("spec.resolved.toml"),
        base.to_toml_string().as_bytes(),
    )?;

    // Which items are already done?
    let mut done: BTreeMap<usize, CellRecord> = BTreeMap::new();
    let mut todo = Vec::new();
    for (pos, &(ci, si)) in items.iter().enumerate() {
        let (key, _, r) = &resolved[ci];
        let seed = opts.seeds[si];
        let path = cells_dir.join(cell_file_name(key, seed));
        match read_record(&path) {
            Some(rec)
                if rec.spec_hash == r.hash()
                    && rec.cell == *key
                    && rec.seed == seed
                    && (rec.status == "ok" || !opts.retry_failed) =>
            {
                done.insert(pos, rec);
            }
            _ => todo.push((pos, ci, seed, path)),
        }
    }
    let skipped = done.len();
    let pb = if opts.progress {
        indicatif::ProgressBar::with_draw_target(
            Some(todo.len() as u64),
            indicatif::ProgressDrawTarget::stderr(),
        )
    } else {
        indicatif::ProgressBar::hidden()
    };
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{prefix} [{elapsed_precise}] {wide_bar} {pos}/{len} cells (eta {eta}) {msg}",
    ) {
        pb.set_style(style);
    }
    pb.set_prefix(spec.name.clone());
    let failed_now = AtomicUsize::new(0);
    let run_opts = RunOptions {
        model: opts.model.clone(),
        base_dir: opts.base_dir.clone(),
        ..RunOptions::default()
    };
    let pool = runner::pool(opts.jobs)?;
    let new: Vec<Result<(usize, CellRecord)>> = pool.install(|| {
        todo.par_iter()
            .map(|(pos, ci, seed, path)| {
                let (key, cell, r) = &resolved[*ci];
                let t0 = Instant::now();
                let out = runner::run_study_once(
                    study.as_ref(),
                    &runner::study_input(r, *seed, &run_opts),
                );
                let mut rec = CellRecord {
                    experiment: spec.name.clone(),
                    cell_index: *ci,
                    cell: key.clone(),
                    params: cell
                        .iter()
                        .map(|(k, v)| (k.clone(), v.to_string()))
                        .collect(),
                    seed: *seed,
                    spec_hash: r.hash(),
                    status: "ok".into(),
                    error: None,
                    metrics: BTreeMap::new(),
                    claims: BTreeMap::new(),
                    duration_s: 0.0,
                };
                match out {
                    Ok(o) => {
                        rec.metrics = o
                            .metrics
                            .iter()
                            .map(|(k, v)| (k.clone(), finite(*v)))
                            .collect();
                        let sc = SeedClaims {
                            seed: *seed,
                            values: o.claim_values.clone(),
                            notes: o.claim_notes.clone(),
                        };
                        for c in claims::evaluate(&r.spec.claims, &[sc]) {
                            rec.claims.insert(
                                c.id.clone(),
                                CellClaim {
                                    value: c.value,
                                    passed: c.passed,
                                },
                            );
                        }
                    }
                    Err(msg) => {
                        failed_now.fetch_add(1, Ordering::Relaxed);
                        rec.status = "error".into();
                        rec.error = Some(msg);
                        for id in r.spec.claims.keys() {
                            rec.claims.insert(
                                id.clone(),
                                CellClaim {
                                    value: None,
                                    passed: false,
                                },
                            );
                        }
                    }
                }
                rec.duration_s = t0.elapsed().as_secs_f64();
                let json = serde_json::to_vec_pretty(&rec)
                    .map_err(|e| ExperimentError::Sweep(format!("serialising a cell: {e}")))?;
                write_file(path, &json)?;
                let f = failed_now.load(Ordering::Relaxed);
                if f > 0 {
                    pb.set_message(format!("{f} failed"));
                }
                pb.inc(1);
                Ok((*pos, rec))
            })
            .collect()
    });
    pb.finish_and_clear();
    let ran = new.len();
    for r in new {
        let (pos, rec) = r?;
        done.insert(pos, rec);
    }
    let records: Vec<CellRecord> = done.into_values().collect();
    let failed = records.iter().filter(|r| r.status != "ok").count();
    write_summaries(&dir, &records)?;
    Ok(SweepReport {
        dir,
        records,
        ran,
        skipped,
        failed,
    })
}

/// `sensorimotor sweep`: runs and prints a one-line summary. [`Outcome::Fail`] if a cell failed.
pub fn sweep_command(
    target: &str,
    dir: &Path,
    registry: &Registry,
    opts: &SweepOptions,
    out: &mut dyn Write,
) -> Result<Outcome> {
    let spec = Spec::load(&spec::locate(target, dir)?)?;
    let r = sweep(&spec, registry, opts)?;
    let _ = writeln!(
        out,
        "{}: {} items ({} run now, {} reused from cell files), {} failed -> {}",
        spec.name,
        r.records.len(),
        r.ran,
        r.skipped,
        r.failed,
        r.dir.display()
    );
    for rec in r.records.iter().filter(|r| r.status != "ok") {
        let _ = writeln!(
            out,
            "  failed: {} seed {}: {}",
            rec.cell,
            rec.seed,
            rec.error.as_deref().unwrap_or("")
        );
    }
    Ok(if r.failed == 0 {
        Outcome::Pass
    } else {
        Outcome::Fail
    })
}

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
                serde_json::from_str(&text).map_err(|e| ExperimentError::Malformed {
                    path: f.clone(),
                    message: format!("not a cell file: {e}"),
                })?;
            match &experiment {
                None => experiment = Some((rec.experiment.clone(), d.clone())),
                Some((e, first)) if *e != rec.experiment => {
                    return Err(ExperimentError::Sweep(format!(
                        "merge: {} holds experiment `{e}` but {} holds `{}`",
                        first.display(),
                        d.display(),
                        rec.experiment
                    )))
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
        let json = serde_json::to_vec_pretty(r)
            .map_err(|e| ExperimentError::Sweep(format!("serialising a cell: {e}")))?;
        write_file(&cells_dir.join(cell_file_name(&r.cell, r.seed)), &json)?;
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
    let failed = r.records.iter().filter(|r| r.status != "ok").count();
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_and_shards_parse() {
        assert_eq!(parse_seeds("0..3").unwrap(), vec![0, 1, 2]);
        assert_eq!(parse_seeds("0..=2").unwrap(), vec![0, 1, 2]);
        assert_eq!(parse_seeds("5, 1").unwrap(), vec![5, 1]);
        assert!(parse_seeds("3..3").is_err());
        assert!(parse_seeds("a").is_err());
        assert!(parse_seeds("1,1").is_err());
        assert_eq!(parse_shard("2/8").unwrap(), (2, 8));
        assert!(parse_shard("0/8").is_err());
        assert!(parse_shard("9/8").is_err());
    }

    #[test]
    fn axes_split_outside_brackets() {
        let (k, v) = parse_axis("params.control.starts=1,3,5").unwrap();
        assert_eq!(k, "control.starts");
        assert_eq!(
            v,
            vec![Value::Integer(1), Value::Integer(3), Value::Integer(5)]
        );
        let (_, v) = parse_axis("t=[1,2],[3,4]").unwrap();
        assert_eq!(v.len(), 2);
        let (_, v) = parse_axis("m=\"a,b\",c").unwrap();
        assert_eq!(
            v,
            vec![Value::String("a,b".into()), Value::String("c".into())]
        );
    }

    #[test]
    fn grid_is_cartesian_in_key_order() {
        let g = grid(&[
            ("b".into(), vec![Value::Integer(1), Value::Integer(2)]),
            (
                "a".into(),
                vec![
                    Value::Boolean(true),
                    Value::Boolean(false),
                    Value::Integer(0),
                ],
            ),
        ]);
        assert_eq!(g.len(), 6);
        assert_eq!(cell_key(&g[0]), "a=true,b=1");
        assert_eq!(cell_key(&g[1]), "a=true,b=2");
        assert_eq!(grid(&[]).len(), 1);
    }

    #[test]
    fn shards_partition_the_items() {
        let n = 3;
        for i in 0..20 {
            let owners: Vec<usize> = (1..=n).filter(|&k| in_shard(i, Some((k, n)))).collect();
            assert_eq!(owners.len(), 1);
        }
    }

    #[test]
    fn t_interval() {
        assert_eq!(t975(1), 12.706);
        assert!((t975(31) - 2.0395).abs() < 1e-3);
        assert!((t975(1000) - 1.9623).abs() < 1e-3);
        let (m, s, lo, hi, n) = mean_std_ci(&[1.0, 2.0, 3.0, f64::NAN]);
        assert_eq!((m, s, n), (2.0, 1.0, 3));
        assert!((hi - m - 4.303 / 3f64.sqrt()).abs() < 1e-9 && (m - lo - (hi - m)).abs() < 1e-12);
    }

    #[test]
    fn cell_file_names_are_safe_and_distinct() {
        let a = cell_file_name("m=\"a/b\"", 1);
        assert!(!a.contains('/') && a.ends_with("-seed1.json"));
        assert_ne!(cell_file_name("x=1", 0), cell_file_name("x=1.0", 0));
    }
}

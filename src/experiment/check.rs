//! `check`: run the default experiments (every spec in the experiments directory, at its default
//! seeds) and compare them with the committed baseline.
//!
//! Baseline layout: `<baseline>/<experiment>/{metrics.csv, claims.json, provenance.toml,
//! spec.resolved.toml}`, i.e. the run-level files of a run directory (no per-seed trajectories).
//! A metric regresses when its mean over seeds, or its value on a seed present in both, moves
//! out of the spec's `[check]` tolerance (`|now - base| <= abs + rel * |base|`), or when it
//! disappears; a claim regresses when it passed in the baseline and fails now. The baseline is
//! only ever written explicitly: `check --update` (or `UPDATE_BASELINES=1`).

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::claims::{fmt_value, ClaimResult, Comparison};
use super::runner::{self, Outcome, RunOptions, RunReport};
use super::spec::{self, CheckSpec, Spec, Tolerance};
use super::table::{parse_f64, Csv};
use super::{read_file, write_file, ExperimentError, Registry, Result};
use crate::util::stats::mean;

/// Files of a run directory that make up a baseline.
pub const BASELINE_FILES: [&str; 4] = [
    "metrics.csv",
    "claims.json",
    "provenance.toml",
    "spec.resolved.toml",
];

/// Options of `sensorimotor check`.
#[derive(Debug, Clone)]
pub struct CheckOptions {
    /// Baseline directory (default `results/baseline`).
    pub baseline: PathBuf,
    /// Write the baseline from this run instead of comparing.
    pub update: bool,
    /// Only these experiments (default: all in the experiments directory).
    pub only: Vec<String>,
    /// Print every compared value, not only what moved.
    pub verbose: bool,
    /// How to run (experiments dir, output dir for the run directories, jobs, base dir).
    /// `overrides` (`check --set`) try a change against the baseline; `seed` and `model` must be
    /// unset (the baseline is at the specs' seeds, on their models), and `update` takes no
    /// overrides (a baseline is always the specs' defaults).
    pub run: RunOptions,
    /// Also write the outcome as JSON here (`check --report FILE.json`).
    pub report: Option<PathBuf>,
    /// Also write it as JUnit XML here (`check --junit FILE.xml`): one test case per claim and
    /// per regressed value.
    pub junit: Option<PathBuf>,
}

/// Which way a value is better: declared once, for claims by their comparison and for metrics
/// by [`direction`]'s table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// Smaller is better (an error, a settling time, a wall-clock time).
    Lower,
    /// Larger is better (a pass fraction, a ratio a claim wants above 1).
    Higher,
    /// No better side: any move out of tolerance is a regression.
    Neither,
}

/// The relative tolerance of a wall-clock timing metric that the spec's `[check]` does not
/// name: timings on shared machines vary by tens of percent, so only a slowdown past half the
/// baseline's value regresses (a speed-up is an improvement).
pub const TIMING_REL: f64 = 0.5;

/// Whether a metric is a wall-clock time (compared by [`TIMING_REL`]): a `_s` metric of the
/// decision, fit, refit, selection or planning work. Robot time (`babble_robot_s`,
/// `settle_s_worst`, `load_time_s`) is simulated and deterministic, so it is not.
pub fn is_timing(metric: &str) -> bool {
    let m = metric.rsplit('.').next().unwrap_or(metric);
    m.ends_with("_s")
        && !m.contains("robot")
        && !m.contains("settle")
        && !m.starts_with("load_time")
        && ["decide", "fit", "refit", "select", "plan_"]
            .iter()
            .any(|w| m.contains(w))
}

/// The declared direction of each metric the studies write, by name. References measured on
/// something else (`true_model.*`, `pid.*`) and the arm a claim compares against (`*without*`,
/// the greedy controller of the planning study) have none.
pub fn direction(metric: &str) -> Direction {
    use Direction::*;
    if metric.starts_with("true_model.") || metric.starts_with("pid.") {
        return Neither;
    }
    if is_timing(metric) {
        return Lower;
    }
    const HIGHER: [&str; 7] = [
        "_ratio_without_over_with",
        "gd_over_rprop_cost",
        "rprop_win_rate",
        "own_joint_output_fraction",
        "settled_fraction",
        "holding_torque_change",
        "replaced_after_loading",
    ];
    const LOWER: [&str; 12] = [
        "err",
        "unsettled",
        "settle_iters",
        "settle_s_worst",
        "settle_worst_planned",
        "settle_worst_with_relevance",
        "excess",
        "rprop_over_grid",
        "rprop_cost_mean",
        "reacquire_iters",
        "hold_settle_iters",
        "overshoot_planned",
    ];
    if HIGHER.iter().any(|w| metric.contains(w)) {
        Higher
    } else if metric.contains("without_relevance") || metric.contains("greedy") {
        Neither
    } else if LOWER.iter().any(|w| metric.contains(w)) || metric.ends_with("iae_with_relevance") {
        Lower
    } else {
        Neither
    }
}

/// A claim's direction: the side its comparison passes on.
pub fn claim_direction(c: Comparison) -> Direction {
    match c {
        Comparison::Lt | Comparison::Le => Direction::Lower,
        Comparison::Gt | Comparison::Ge => Direction::Higher,
    }
}

/// The status of one compared value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Within tolerance.
    Ok,
    /// Out of tolerance on a value with no better side (a regression).
    Moved,
    /// Out of tolerance on the worse side (a regression).
    Worse,
    /// Out of tolerance on the better side (reported, not a regression).
    Better,
    /// In the baseline, absent now (a regression).
    Missing,
    /// Absent from the baseline (a regression: a baseline that lacks a value its experiment
    /// writes is damaged or older than the code, and `check` fails closed; refresh it with
    /// `check --update` when the value is new).
    New,
    /// Not compared (`skip = true`).
    Skipped,
    /// A claim that passed in the baseline fails now (a regression).
    ClaimRegressed,
    /// A claim that failed in the baseline passes now (reported).
    ClaimImproved,
}

impl Status {
    /// Whether this is a regression.
    pub fn is_regression(self) -> bool {
        matches!(
            self,
            Status::Moved | Status::Worse | Status::Missing | Status::New | Status::ClaimRegressed
        )
    }

    /// The status as printed.
    pub fn label(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Moved => "MOVED",
            Status::Worse => "WORSE",
            Status::Better => "better",
            Status::Missing => "MISSING",
            Status::New => "NOT IN BASELINE",
            Status::Skipped => "skipped",
            Status::ClaimRegressed => "REGRESSED",
            Status::ClaimImproved => "improved",
        }
    }
}

/// One compared value.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Experiment.
    pub experiment: String,
    /// `metric` (mean over seeds), `metric[seed N]`, or `claim C3`.
    pub what: String,
    /// Baseline value.
    pub baseline: Option<f64>,
    /// Current value.
    pub now: Option<f64>,
    /// Allowed deviation at this baseline value.
    pub allowed: Option<f64>,
    /// Status.
    pub status: Status,
    /// Which way is better.
    pub direction: Direction,
}

impl Row {
    /// Whether this row is about a claim (`claim C3`).
    pub fn is_claim(&self) -> bool {
        self.what.starts_with("claim ")
    }
}

/// Per-seed metrics from a run-level `metrics.csv`.
pub fn metrics_by_seed(csv: &Csv) -> BTreeMap<u64, BTreeMap<String, f64>> {
    let mut out = BTreeMap::new();
    for row in csv.numeric_rows() {
        if let Some(seed) = row.get("seed").copied() {
            let mut m = row.clone();
            m.remove("seed");
            out.insert(seed as u64, m);
        }
    }
    out
}

/// Compares a run with a baseline (metrics per seed, claims) under `check`'s tolerances.
pub fn compare(
    experiment: &str,
    tol: &CheckSpec,
    base_metrics: &BTreeMap<u64, BTreeMap<String, f64>>,
    base_claims: &[ClaimResult],
    now_metrics: &BTreeMap<u64, BTreeMap<String, f64>>,
    now_claims: &[ClaimResult],
) -> Vec<Row> {
    let mut rows = Vec::new();
    let names = |m: &BTreeMap<u64, BTreeMap<String, f64>>| -> std::collections::BTreeSet<String> {
        m.values().flat_map(|x| x.keys().cloned()).collect()
    };
    let base_names = names(base_metrics);
    let now_names = names(now_metrics);
    let row = |what: String,
               b: Option<f64>,
               n: Option<f64>,
               status: Status,
               allowed: Option<f64>,
               direction: Direction| Row {
        experiment: experiment.to_string(),
        what,
        baseline: b,
        now: n,
        allowed,
        status,
        direction,
    };
    for m in base_names.union(&now_names) {
        let dir = direction(m);
        let t = match tol.tolerance.get(m.as_str()) {
            Some(t) => *t,
            None if is_timing(m) => Tolerance {
                abs: 0.0,
                rel: TIMING_REL,
                skip: false,
            },
            None => tol.default,
        };
        let row = |what, b, n, status, allowed| row(what, b, n, status, allowed, dir);
        let col = |src: &BTreeMap<u64, BTreeMap<String, f64>>| -> Vec<f64> {
            src.values().filter_map(|x| x.get(m).copied()).collect()
        };
        let (b, n) = (col(base_metrics), col(now_metrics));
        if !base_names.contains(m) {
            rows.push(row(m.clone(), None, Some(mean(&n)), Status::New, None));
            continue;
        }
        if !now_names.contains(m) {
            rows.push(row(m.clone(), Some(mean(&b)), None, Status::Missing, None));
            continue;
        }
        let judge = |bv: f64, nv: f64| {
            if t.skip {
                Status::Skipped
            } else if t.accepts(bv, nv) {
                Status::Ok
            } else {
                match (dir, nv > bv) {
                    // A value that became (or stopped being) NaN has no better side.
                    _ if bv.is_nan() || nv.is_nan() => Status::Moved,
                    (Direction::Neither, _) => Status::Moved,
                    (Direction::Lower, true) | (Direction::Higher, false) => Status::Worse,
                    _ => Status::Better,
                }
            }
        };
        let (bm, nm) = (mean(&b), mean(&n));
        rows.push(row(
            m.clone(),
            Some(bm),
            Some(nm),
            judge(bm, nm),
            Some(t.abs + t.rel * bm.abs()),
        ));
        for (seed, bmap) in base_metrics {
            let (Some(bv), Some(nv)) = (bmap.get(m), now_metrics.get(seed).and_then(|x| x.get(m)))
            else {
                continue;
            };
            rows.push(row(
                format!("{m}[seed {seed}]"),
                Some(*bv),
                Some(*nv),
                judge(*bv, *nv),
                Some(t.abs + t.rel * bv.abs()),
            ));
        }
    }
    for c in now_claims {
        let b = base_claims.iter().find(|b| b.id == c.id);
        let status = match b {
            None => Status::New,
            Some(b) if b.passed && !c.passed => Status::ClaimRegressed,
            Some(b) if !b.passed && c.passed => Status::ClaimImproved,
            Some(_) => Status::Ok,
        };
        rows.push(row(
            format!("claim {}", c.id),
            b.and_then(|b| b.value),
            c.value,
            status,
            None,
            claim_direction(c.comparison),
        ));
    }
    for b in base_claims {
        if !now_claims.iter().any(|c| c.id == b.id) {
            let status = if b.passed {
                Status::Missing
            } else {
                Status::New
            };
            rows.push(row(
                format!("claim {}", b.id),
                b.value,
                None,
                status,
                None,
                claim_direction(b.comparison),
            ));
        }
    }
    rows
}

/// Metrics per seed: seed -> metric -> value.
pub type SeedMetrics = BTreeMap<u64, BTreeMap<String, f64>>;

/// Reads one baseline file; a missing, unreadable or empty file is [`ExperimentError::BadBaseline`].
fn baseline_file(path: &Path) -> Result<String> {
    let text = std::fs::read_to_string(path).map_err(|e| ExperimentError::BadBaseline {
        path: path.to_path_buf(),
        reason: if e.kind() == std::io::ErrorKind::NotFound {
            "is missing".to_string()
        } else {
            format!("cannot be read: {e}")
        },
    })?;
    if text.trim().is_empty() {
        return Err(ExperimentError::BadBaseline {
            path: path.to_path_buf(),
            reason: "is empty".into(),
        });
    }
    Ok(text)
}

/// The checksum list `check --update` writes beside an experiment's baseline files, in
/// `sha256sum`'s format (`<hex>  <file>` per line): a file changed after the update (truncated
/// by a copy, a value edited by hand) is refused instead of compared.
pub const CHECKSUMS: &str = "SHA256SUMS";

/// The SHA-256 of a baseline file as [`CHECKSUMS`] records it: of its bytes with CRLF line ends
/// read as LF, so a checkout that converts line ends still matches.
fn baseline_digest(bytes: &[u8]) -> String {
    let mut lf = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'\r' && bytes.get(i + 1) == Some(&b'\n') {
            i += 1;
            continue;
        }
        lf.push(bytes[i]);
        i += 1;
    }
    crate::util::sha256_hex(&lf)
}

/// The text of [`CHECKSUMS`] for these (file name, bytes).
fn checksum_list(files: &[(&str, &[u8])]) -> String {
    files
        .iter()
        .map(|(name, bytes)| format!("{}  {name}\n", baseline_digest(bytes)))
        .collect()
}

/// Verifies the files of `<experiment dir>` against its [`CHECKSUMS`]: `Ok(false)` when the
/// baseline has none (one written before `check --update` recorded them), `Ok(true)` when every
/// file of [`BASELINE_FILES`] is listed and matches.
fn verify_checksums(d: &Path) -> Result<bool> {
    let path = d.join(CHECKSUMS);
    if !path.exists() {
        return Ok(false);
    }
    let bad = |reason: String| ExperimentError::BadBaseline {
        path: path.clone(),
        reason,
    };
    let text = baseline_file(&path)?;
    let mut listed = BTreeMap::new();
    for (i, line) in text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
    {
        let (hex, name) = line
            .split_once("  ")
            .filter(|(h, _)| h.len() == 64 && h.bytes().all(|b| b.is_ascii_hexdigit()))
            .ok_or_else(|| {
                bad(format!(
                    "line {} is not `<64 hex digits>  <file>`: `{line}`",
                    i + 1
                ))
            })?;
        if !BASELINE_FILES.contains(&name) {
            return Err(bad(format!(
                "line {} lists `{name}`, not a baseline file ({})",
                i + 1,
                BASELINE_FILES.join(", ")
            )));
        }
        listed.insert(name.to_string(), hex.to_ascii_lowercase());
    }
    for f in BASELINE_FILES {
        let want = listed
            .get(f)
            .ok_or_else(|| bad(format!("lists no checksum of `{f}`")))?;
        let fp = d.join(f);
        let bytes = std::fs::read(&fp).map_err(|e| ExperimentError::io("reading", &fp, e))?;
        if baseline_digest(&bytes) != *want {
            return Err(ExperimentError::BadBaseline {
                path: fp,
                reason: format!(
                    "does not match its SHA-256 in {}: it changed after `check --update` wrote it (truncated, edited or replaced), so its values are not the baseline's",
                    path.display()
                ),
            });
        }
    }
    Ok(true)
}

/// A baseline as `check` reads it: one experiment's values per seed, claims and provenance.
#[derive(Debug, Clone)]
pub struct Baseline {
    /// Metrics per seed (`metrics.csv`).
    pub metrics: SeedMetrics,
    /// Claims (`claims.json`).
    pub claims: Vec<ClaimResult>,
    /// `provenance.toml`.
    pub provenance: super::provenance::Provenance,
    /// Whether [`CHECKSUMS`] vouched for the files (false: a baseline without it, checked by
    /// its structure and consistency only).
    pub checksummed: bool,
}

/// Reads and verifies `<dir>/<spec's name>/`: every file of [`BASELINE_FILES`] must be there and
/// non-empty and match [`CHECKSUMS`] (where the baseline has it); `provenance.toml` and
/// `spec.resolved.toml` must be this experiment's (its name, its study); `metrics.csv` must hold
/// one row of numbers (or empty cells) per seed the provenance lists, and `claims.json` every
/// claim the spec declares, consistent, on those seeds. Anything else is an error: `check`
/// fails closed and never reads a damaged baseline as "0 regressions".
pub fn read_baseline(dir: &Path, spec: &Spec) -> Result<Baseline> {
    let experiment = &spec.name;
    let d = dir.join(experiment);
    if !d.is_dir() && dir.join("claims.json").is_file() {
        return Err(ExperimentError::BadBaseline {
            path: dir.to_path_buf(),
            reason: format!(
                "holds one experiment's baseline files (claims.json), but --baseline names the folder that holds a folder per experiment: give its parent, `--baseline {}`",
                dir.parent().unwrap_or(Path::new(".")).display()
            ),
        });
    }
    if !d.is_dir() {
        return Err(ExperimentError::NoBaseline {
            experiment: experiment.to_string(),
            dir: dir.to_path_buf(),
        });
    }
    for f in BASELINE_FILES {
        baseline_file(&d.join(f))?;
    }
    let checksummed = verify_checksums(&d)?;
    let bad = |path: &Path, reason: String| ExperimentError::BadBaseline {
        path: path.to_path_buf(),
        reason,
    };
    let ppath = d.join("provenance.toml");
    let provenance: super::provenance::Provenance = toml::from_str(&baseline_file(&ppath)?)
        .map_err(|e| {
            bad(
                &ppath,
                format!("is not a run's provenance.toml: {}", e.message().trim()),
            )
        })?;
    let of_another = |path: &Path, what: &str, theirs: &str, ours: &str| {
        bad(
            path,
            format!("was written for {what} `{theirs}`, not `{ours}` (the baseline of another experiment copied here?)"),
        )
    };
    if provenance.experiment != *experiment {
        return Err(of_another(
            &ppath,
            "experiment",
            &provenance.experiment,
            experiment,
        ));
    }
    let spath = d.join("spec.resolved.toml");
    let resolved: toml::Table = baseline_file(&spath)?
        .parse()
        .map_err(|e: toml::de::Error| {
            bad(&spath, format!("is not TOML: {}", e.message().trim()))
        })?;
    for (key, ours) in [("name", experiment), ("study", &spec.study)] {
        match resolved.get(key).and_then(toml::Value::as_str) {
            Some(theirs) if theirs == ours.as_str() => {}
            Some(theirs) => {
                return Err(of_another(
                    &spath,
                    if key == "name" { "experiment" } else { "study" },
                    theirs,
                    ours,
                ))
            }
            None => return Err(bad(&spath, format!("has no `{key}` (a truncated file?)"))),
        }
    }
    // The provenance records the hash of the resolved spec the run wrote: a spec file cut
    // short, or edited, no longer has it.
    let spec_hash = Spec::from_toml_str(&baseline_file(&spath)?, None)
        .map(|s| crate::util::short_hash(s.to_toml_string().as_bytes()))
        .map_err(|e| bad(&spath, format!("is not a resolved spec: {e}")))?;
    if spec_hash != provenance.spec_hash {
        return Err(bad(
            &spath,
            format!(
                "hashes to {spec_hash}, but {} records spec_hash = {} for the spec it ran (cut short or edited after the run?)",
                ppath.display(),
                provenance.spec_hash
            ),
        ));
    }
    let mut seeds = provenance.seeds.clone();
    seeds.sort_unstable();
    let m = d.join("metrics.csv");
    let csv = Csv::parse(&baseline_file(&m)?).map_err(|e| bad(&m, format!("is not CSV: {e}")))?;
    let seed_col = csv
        .index("seed")
        .ok_or_else(|| bad(&m, "has no `seed` column".into()))?;
    if csv.rows.is_empty() {
        return Err(bad(
            &m,
            "has a header but no rows (one row per seed)".into(),
        ));
    }
    let mut metrics = SeedMetrics::new();
    for (r, row) in csv.rows.iter().enumerate() {
        let seed: u64 = row
            .get(seed_col)
            .and_then(|s| s.trim().parse().ok())
            .ok_or_else(|| bad(&m, format!("row {} has no whole-number seed", r + 1)))?;
        let mut values = BTreeMap::new();
        for (c, cell) in csv.columns.iter().zip(row) {
            if c == "seed" {
                continue;
            }
            let v = parse_f64(cell).ok_or_else(|| {
                bad(
                    &m,
                    format!(
                        "row {} (seed {seed}), column `{c}`: `{cell}` is not a number",
                        r + 1
                    ),
                )
            })?;
            values.insert(c.clone(), v);
        }
        if metrics.insert(seed, values).is_some() {
            return Err(bad(&m, format!("lists seed {seed} twice")));
        }
    }
    let on_seeds = |path: &Path, what: &str, have: Vec<u64>| {
        if have == seeds {
            Ok(())
        } else {
            Err(bad(
                path,
                format!(
                    "{what} seeds {have:?}, but {} lists {seeds:?} (a truncated or mixed copy?)",
                    ppath.display()
                ),
            ))
        }
    };
    on_seeds(&m, "has rows for", metrics.keys().copied().collect())?;
    let cpath = d.join("claims.json");
    let claims: Vec<ClaimResult> = serde_json::from_str(&baseline_file(&cpath)?).map_err(|e| {
        bad(
            &cpath,
            format!("is not a claims.json written by `run`: {e}"),
        )
    })?;
    super::claims::check_consistent(&claims).map_err(|reason| bad(&cpath, reason))?;
    for c in &claims {
        let mut have: Vec<u64> = c.per_seed.iter().map(|p| p.seed).collect();
        have.sort_unstable();
        on_seeds(&cpath, &format!("has claim {} on", c.id), have)?;
    }
    let missing: Vec<&str> = spec
        .claims
        .keys()
        .filter(|id| !claims.iter().any(|c| &c.id == *id))
        .map(String::as_str)
        .collect();
    if !missing.is_empty() {
        return Err(bad(
            &cpath,
            format!(
                "lacks claim(s) {} that the spec declares",
                missing.join(", ")
            ),
        ));
    }
    Ok(Baseline {
        metrics,
        claims,
        provenance,
        checksummed,
    })
}

/// Where `check --update` stages the new baseline (inside the baseline directory).
const STAGING: &str = ".update.partial";
/// Written last into the staging directory: the experiments staged, one per line.
const STAGED_LIST: &str = "COMPLETE";

/// Writes every run's baseline files into the staging directory, then the list that marks it
/// complete. Nothing of the live baseline changes.
fn stage_baseline(runs: &[RunReport], baseline: &Path) -> Result<PathBuf> {
    let st = baseline.join(STAGING);
    if st.exists() {
        std::fs::remove_dir_all(&st).map_err(|e| ExperimentError::io("removing", &st, e))?;
    }
    for run in runs {
        let d = st.join(&run.experiment);
        let mut files = Vec::new();
        for f in BASELINE_FILES {
            let src = run.run_dir.join(f);
            let bytes = std::fs::read(&src).map_err(|e| ExperimentError::io("reading", &src, e))?;
            write_file(&d.join(f), &bytes)?;
            files.push((f, bytes));
        }
        let list: Vec<(&str, &[u8])> = files.iter().map(|(f, b)| (*f, b.as_slice())).collect();
        write_file(&d.join(CHECKSUMS), checksum_list(&list).as_bytes())?;
    }
    let list: String = runs.iter().map(|r| format!("{}\n", r.experiment)).collect();
    write_file(&st.join(STAGED_LIST), list.as_bytes())?;
    Ok(st)
}

/// Moves a complete staging directory's experiments into the baseline (each by renames: the old
/// one aside, the new one in), then removes the staging directory. Safe to repeat after an
/// interruption at any point: an experiment already swapped is left as it is.
fn swap_in(baseline: &Path) -> Result<Vec<String>> {
    let st = baseline.join(STAGING);
    let list = read_file(&st.join(STAGED_LIST))?;
    let io = |what: &str, p: &Path, e| ExperimentError::io(what, p, e);
    let mut done = Vec::new();
    for exp in list.lines().map(str::trim).filter(|l| !l.is_empty()) {
        let staged = st.join(exp);
        let live = baseline.join(exp);
        let old = st.join(format!("{exp}.old"));
        if staged.is_dir() {
            if live.exists() && !old.exists() {
                std::fs::rename(&live, &old).map_err(|e| io("moving aside", &live, e))?;
            } else if live.exists() {
                std::fs::remove_dir_all(&live).map_err(|e| io("removing", &live, e))?;
            }
            std::fs::rename(&staged, &live).map_err(|e| io("moving into place", &live, e))?;
        }
        done.push(exp.to_string());
    }
    std::fs::remove_dir_all(&st).map_err(|e| io("removing", &st, e))?;
    Ok(done)
}

/// Before `check --update` writes: finishes the swap of an update that was interrupted after it
/// staged everything, or removes one interrupted while staging (the baseline was not touched).
fn recover_update(baseline: &Path, out: &mut dyn Write) -> Result<()> {
    let st = baseline.join(STAGING);
    if !st.exists() {
        return Ok(());
    }
    if st.join(STAGED_LIST).is_file() {
        let done = swap_in(baseline)?;
        writeln!(
            out,
            "note: finished an interrupted `check --update` ({} written to {})",
            done.join(", "),
            baseline.display()
        )
        .map_err(ExperimentError::Output)?;
    } else {
        std::fs::remove_dir_all(&st).map_err(|e| ExperimentError::io("removing", &st, e))?;
        writeln!(
            out,
            "note: removed {}, an interrupted `check --update` (the baseline was not changed)",
            st.display()
        )
        .map_err(ExperimentError::Output)?;
    }
    Ok(())
}

/// Copies a run's baseline files into `<baseline>/<experiment>/`, as a whole: staged, then
/// swapped in (see [`check`] with `update`).
pub fn write_baseline(run: &RunReport, baseline: &Path) -> Result<PathBuf> {
    stage_baseline(std::slice::from_ref(run), baseline)?;
    swap_in(baseline)?;
    Ok(baseline.join(&run.experiment))
}

fn fmt_opt(x: Option<f64>) -> String {
    x.map(fmt_value).unwrap_or_else(|| "-".into())
}

/// Formats the rows as a table.
pub fn format_rows(rows: &[&Row]) -> String {
    let header = [
        "experiment",
        "what",
        "baseline",
        "now",
        "change",
        "allowed",
        "status",
    ]
    .map(String::from);
    let cells: Vec<[String; 7]> = rows
        .iter()
        .map(|r| {
            let change = match (r.baseline, r.now) {
                (Some(b), Some(n)) if b.is_finite() && n.is_finite() => {
                    let d = n - b;
                    if b != 0.0 {
                        format!(
                            "{}{} ({:+.1}%)",
                            if d >= 0.0 { "+" } else { "" },
                            fmt_value(d),
                            100.0 * d / b.abs()
                        )
                    } else {
                        format!("{}{}", if d >= 0.0 { "+" } else { "" }, fmt_value(d))
                    }
                }
                _ => "-".into(),
            };
            [
                r.experiment.clone(),
                r.what.clone(),
                fmt_opt(r.baseline),
                fmt_opt(r.now),
                change,
                fmt_opt(r.allowed),
                r.status.label().to_string(),
            ]
        })
        .collect();
    let rows: Vec<Vec<String>> = cells.into_iter().map(Vec::from).collect();
    crate::util::text_table(&header, &rows)
}

/// Where a row is printed: claims first, then regressions, then the rest.
fn display_group(r: &Row) -> u8 {
    if r.is_claim() {
        0
    } else if r.status.is_regression() {
        1
    } else {
        2
    }
}

/// A `[params]` key (or `seeds`) whose value differs between the baseline's spec and this run's.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpecDifference {
    /// Dotted key relative to `[params]`, or `seeds`.
    pub key: String,
    /// The baseline's value as TOML (`absent` if it has none).
    pub baseline: String,
    /// This run's value as TOML (`absent` if it has none).
    pub now: String,
}

fn flatten(prefix: &str, v: &toml::Value, out: &mut BTreeMap<String, String>) {
    match v {
        toml::Value::Table(t) => {
            for (k, x) in t {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, x, out);
            }
        }
        other => {
            out.insert(prefix.to_string(), other.to_string());
        }
    }
}

/// The resolved `[params]` (and seeds) of this run against the baseline's `spec.resolved.toml`.
pub fn spec_differences(baseline_spec: &Path, now: &Spec) -> Result<Vec<SpecDifference>> {
    let text = baseline_file(baseline_spec)?;
    let base: toml::Table =
        text.parse()
            .map_err(|e: toml::de::Error| ExperimentError::BadBaseline {
                path: baseline_spec.to_path_buf(),
                reason: format!("is not TOML: {}", e.message()),
            })?;
    let mut b = BTreeMap::new();
    let mut n = BTreeMap::new();
    if let Some(p) = base.get("params") {
        flatten("", p, &mut b);
    }
    flatten("", &toml::Value::Table(now.params.clone()), &mut n);
    if let Some(seeds) = base.get("seeds") {
        b.insert("seeds".into(), seeds.to_string());
    }
    let seeds: Vec<toml::Value> = now
        .seeds
        .iter()
        .map(|&s| toml::Value::Integer(s as i64))
        .collect();
    n.insert("seeds".into(), toml::Value::Array(seeds).to_string());
    let keys: std::collections::BTreeSet<&String> = b.keys().chain(n.keys()).collect();
    let absent = || "absent".to_string();
    Ok(keys
        .into_iter()
        .filter(|k| b.get(*k) != n.get(*k))
        .map(|k| SpecDifference {
            key: k.clone(),
            baseline: b.get(k).cloned().unwrap_or_else(absent),
            now: n.get(k).cloned().unwrap_or_else(absent),
        })
        .collect())
}

/// A claim's outcome in this run (for the report).
#[derive(Debug, Clone, Serialize)]
pub struct ClaimOutcome {
    /// Claim id.
    pub id: String,
    /// Passed on every seed.
    pub passed: bool,
    /// Worst value over seeds.
    pub value: Option<f64>,
}

/// One experiment of a check (for the report).
#[derive(Debug, Clone, Serialize)]
pub struct ExperimentReport {
    /// Experiment name.
    pub name: String,
    /// This run's directory.
    pub run_dir: PathBuf,
    /// Seeds run.
    pub seeds: Vec<u64>,
    /// Its claims now.
    pub claims: Vec<ClaimOutcome>,
    /// Where its spec differs from the baseline's.
    pub spec_differences: Vec<SpecDifference>,
}

/// One compared value (for the report).
#[derive(Debug, Clone, Serialize)]
pub struct RowReport {
    /// Experiment.
    pub experiment: String,
    /// `metric`, `metric[seed N]` or `claim ID`.
    pub what: String,
    /// Baseline value (null: none, or NaN).
    pub baseline: Option<f64>,
    /// Current value.
    pub now: Option<f64>,
    /// Allowed deviation.
    pub allowed: Option<f64>,
    /// Status as printed (`ok`, `WORSE`, `better`, `MOVED`, `REGRESSED`, ...).
    pub status: &'static str,
    /// `lower`, `higher` or `neither`: which way is better.
    pub direction: Direction,
    /// Whether it is a regression.
    pub regression: bool,
}

impl RowReport {
    fn of(r: &Row) -> RowReport {
        RowReport {
            experiment: r.experiment.clone(),
            what: r.what.clone(),
            baseline: r.baseline,
            now: r.now,
            allowed: r.allowed,
            status: r.status.label(),
            direction: r.direction,
            regression: r.status.is_regression(),
        }
    }
}

/// The outcome of `check`, as `--report FILE.json` writes it.
#[derive(Debug, Clone, Serialize)]
pub struct CheckReport {
    /// No regression.
    pub passed: bool,
    /// Number of regressions.
    pub regressions: usize,
    /// The baseline directory.
    pub baseline: PathBuf,
    /// The `--set` overrides tried.
    pub overrides: Vec<String>,
    /// Per experiment.
    pub experiments: Vec<ExperimentReport>,
    /// Every compared value.
    pub rows: Vec<RowReport>,
}

fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if (c as u32) < 0x20 && !matches!(c, '\n' | '\t' | '\r') => {}
            c => out.push(c),
        }
    }
    out
}

/// The report as JUnit XML: a test suite per experiment, a test case per claim (failed when it
/// regressed, skipped when it fails in the baseline too) and per regressed value (failed).
pub fn junit_xml(report: &CheckReport) -> String {
    let mut suites = String::new();
    let (mut total, mut failures) = (0usize, 0usize);
    for e in &report.experiments {
        let mut cases = String::new();
        let (mut n, mut failed, mut skipped) = (0usize, 0usize, 0usize);
        let class = xml_escape(&format!("sensorimotor.check.{}", e.name));
        for r in report.rows.iter().filter(|r| r.experiment == e.name) {
            let is_claim = r.what.starts_with("claim ");
            if !is_claim && !r.regression {
                continue;
            }
            n += 1;
            let detail = format!(
                "{}: baseline {}, now {}{}, {} ({} is better)",
                r.what,
                fmt_opt(r.baseline),
                fmt_opt(r.now),
                r.allowed
                    .map(|a| format!(", allowed deviation {}", fmt_value(a)))
                    .unwrap_or_default(),
                r.status,
                match r.direction {
                    Direction::Lower => "lower",
                    Direction::Higher => "higher",
                    Direction::Neither => "neither side",
                }
            );
            let body = if r.regression {
                failed += 1;
                format!(
                    "<failure message=\"{}\" type=\"{}\">{}</failure>",
                    xml_escape(&detail),
                    xml_escape(r.status),
                    xml_escape(&detail)
                )
            } else if is_claim
                && e.claims
                    .iter()
                    .any(|c| format!("claim {}", c.id) == r.what && !c.passed)
            {
                skipped += 1;
                format!(
                    "<skipped message=\"{}\"/>",
                    xml_escape(&format!("{}: fails now and in the baseline", r.what))
                )
            } else {
                String::new()
            };
            cases.push_str(&format!(
                "    <testcase classname=\"{class}\" name=\"{}\">{body}</testcase>\n",
                xml_escape(&r.what)
            ));
        }
        total += n;
        failures += failed;
        suites.push_str(&format!(
            "  <testsuite name=\"{}\" tests=\"{n}\" failures=\"{failed}\" errors=\"0\" skipped=\"{skipped}\">\n{cases}  </testsuite>\n",
            xml_escape(&e.name)
        ));
    }
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"sensorimotor check\" tests=\"{total}\" failures=\"{failures}\" errors=\"0\">\n{suites}</testsuites>\n"
    )
}

/// `sensorimotor check`: runs the default experiments and compares them with the baseline
/// (or, with `update`, writes the baseline). [`Outcome::Fail`] on a regression.
pub fn check(registry: &Registry, opts: &CheckOptions, out: &mut dyn Write) -> Result<Outcome> {
    if opts.run.seed.is_some()
        || opts.run.model.is_some()
        || (opts.update
            && opts
                .run
                .overrides
                .iter()
                .any(|a| !super::profile::Profile::is_profile_entry(a)))
    {
        return Err(ExperimentError::CheckTakesDefaults);
    }
    // The run directories must lie outside the baseline (an update replaces it whole, with
    // whatever was written inside), and the baseline outside them; likewise the specs.
    let run_out = &opts.run.out;
    for (input, what) in [
        (&opts.baseline, "--baseline"),
        (&opts.run.experiments_dir, "--experiments"),
    ] {
        if crate::util::is_within(run_out, input) || crate::util::is_within(input, run_out) {
            return Err(ExperimentError::OutputOverlaps {
                flag: "check --out",
                out: run_out.clone(),
                input: input.clone(),
                what,
            });
        }
    }
    let dir = &opts.run.experiments_dir;
    let specs: Vec<Spec> = if opts.only.is_empty() {
        runner::specs_for_target("all", dir)?
    } else {
        opts.only
            .iter()
            .map(|n| Spec::load(&spec::locate(n, dir)?))
            .collect::<Result<_>>()?
    };
    spec::refuse_duplicate_names(&specs)?;
    if opts.baseline.exists() && !opts.baseline.is_dir() {
        return Err(ExperimentError::BadBaseline {
            path: opts.baseline.clone(),
            reason: "is not a folder: --baseline names the folder that holds a folder per experiment (checked before anything runs, so an update cannot fail after it)".into(),
        });
    }
    // Fail before running anything if a baseline is missing, empty or unreadable, or an
    // interrupted update left it half-written; an update first finishes or undoes that one.
    if opts.update {
        recover_update(&opts.baseline, out)?;
    } else {
        let st = opts.baseline.join(STAGING);
        if st.exists() {
            return Err(ExperimentError::BadBaseline {
                path: st,
                reason: "is left by an interrupted `check --update`, so the baseline may be half-updated; rerun `sensorimotor check --update` to finish it (or remove that directory and restore the baseline with git)".into(),
            });
        }
        for s in &specs {
            read_baseline(&opts.baseline, s)?;
        }
    }
    // Prepare every spec before anything runs: a bad spec stops the check up front.
    let prepared = specs
        .iter()
        .map(|s| runner::prepare(s, registry, &opts.run.overrides))
        .collect::<Result<Vec<_>>>()?;
    let mut all_rows = Vec::new();
    let mut reports = Vec::new();
    let results = runner::run_all_prepared(&prepared, &opts.run)?;
    let mut experiments = Vec::new();
    for ((s, report), p) in specs.iter().zip(results).zip(&prepared) {
        let report = report?;
        if opts.update {
            reports.push(report);
            continue;
        }
        writeln!(
            out,
            "{}: claims {}/{} pass over seeds {:?} -> {}",
            s.name,
            report.claims.iter().filter(|c| c.passed).count(),
            report.claims.len(),
            report.provenance.seeds,
            report.run_dir.display()
        )
        .map_err(ExperimentError::Output)?;
        let base = read_baseline(&opts.baseline, s)?;
        let (bm, bc) = (&base.metrics, &base.claims);
        let nm: BTreeMap<u64, BTreeMap<String, f64>> = report.metrics.iter().cloned().collect();
        let base_seeds: Vec<u64> = bm.keys().copied().collect();
        let now_seeds: Vec<u64> = nm.keys().copied().collect();
        if !base.checksummed {
            writeln!(
                out,
                "note: {}: the baseline has no {CHECKSUMS}, so only its structure was verified (a value edited by hand would be compared as the baseline's); `sensorimotor check --update` records the checksums",
                s.name
            )
            .map_err(ExperimentError::Output)?;
        }
        // The baseline's inputs (the model file, by SHA-256), where its provenance records them:
        // a changed model explains moved metrics.
        let base_inputs = &base.provenance.inputs;
        let now = &report.provenance.inputs;
        // By content: the same file in another checkout has another absolute path.
        let shas = |v: &[super::identity::InputFile]| {
            v.iter().map(|i| i.sha256.clone()).collect::<Vec<_>>()
        };
        if !base_inputs.is_empty() && shas(base_inputs) != shas(now) {
            let f = |v: &[super::identity::InputFile]| {
                v.iter()
                    .map(|i| format!("{} ({})", i.path, &i.sha256[..12.min(i.sha256.len())]))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            writeln!(
                out,
                "note: {}: the baseline was computed on {}, this run on {}",
                s.name,
                f(base_inputs),
                f(now)
            )
            .map_err(ExperimentError::Output)?;
        }
        if base_seeds != now_seeds {
            writeln!(
                out,
                "note: {}: baseline seeds {base_seeds:?} differ from the spec's {now_seeds:?}; means are compared, per-seed values where both have them",
                s.name
            )
.map_err(ExperimentError::Output)?;
        }
        let differences = spec_differences(
            &opts.baseline.join(&s.name).join("spec.resolved.toml"),
            &p.resolved.spec,
        )?;
        if !differences.is_empty() {
            let list: Vec<String> = differences
                .iter()
                .map(|d| format!("{} = {} (baseline: {})", d.key, d.now, d.baseline))
                .collect();
            writeln!(
                out,
                "note: {}: the spec differs from the baseline's: {}",
                s.name,
                list.join(", ")
            )
            .map_err(ExperimentError::Output)?;
        }
        all_rows.extend(compare(&s.name, &s.check, bm, bc, &nm, &report.claims));
        experiments.push(ExperimentReport {
            name: s.name.clone(),
            run_dir: report.run_dir.clone(),
            seeds: now_seeds,
            claims: report
                .claims
                .iter()
                .map(|c| ClaimOutcome {
                    id: c.id.clone(),
                    passed: c.passed,
                    value: c.value,
                })
                .collect(),
            spec_differences: differences,
        });
    }
    if opts.update {
        // Atomic as a whole: every experiment ran; stage all their files, then swap them in.
        stage_baseline(&reports, &opts.baseline)?;
        swap_in(&opts.baseline)?;
        for report in &reports {
            let passed = report.claims.iter().filter(|c| c.passed).count();
            writeln!(
                out,
                "{}: baseline written to {} ({} seeds; claims {passed}/{} pass)",
                report.experiment,
                opts.baseline.join(&report.experiment).display(),
                report.metrics.len(),
                report.claims.len()
            )
            .map_err(ExperimentError::Output)?;
        }
        return Ok(Outcome::Pass);
    }
    let regressions = all_rows.iter().filter(|r| r.status.is_regression()).count();
    // Claims first, then regressions, then what moved without regressing.
    let mut shown: Vec<&Row> = all_rows
        .iter()
        .filter(|r| opts.verbose || !matches!(r.status, Status::Ok | Status::Skipped))
        .collect();
    shown.sort_by_key(|r| display_group(r));
    let report = CheckReport {
        passed: regressions == 0,
        regressions,
        baseline: opts.baseline.clone(),
        overrides: opts.run.overrides.clone(),
        experiments,
        rows: all_rows.iter().map(RowReport::of).collect(),
    };
    if let Some(path) = &opts.report {
        let json = serde_json::to_string_pretty(&report).expect("a check report serialises");
        write_file(path, format!("{json}\n").as_bytes())?;
    }
    if let Some(path) = &opts.junit {
        write_file(path, junit_xml(&report).as_bytes())?;
    }
    if all_rows.iter().any(|r| r.status == Status::New) {
        writeln!(
            out,
            "note: values the baseline lacks count as regressions (a damaged baseline fails closed); if they are new metrics, refresh the baseline with `sensorimotor check --update`"
        )
        .map_err(ExperimentError::Output)?;
    }
    if shown.is_empty() {
        writeln!(out, "nothing moved").map_err(ExperimentError::Output)?;
    } else {
        write!(out, "{}", format_rows(&shown)).map_err(ExperimentError::Output)?;
    }
    writeln!(
        out,
        "check: {} experiment(s), {} values compared, {} regression(s) (baseline {})",
        specs.len(),
        all_rows.len(),
        regressions,
        opts.baseline.display()
    )
    .map_err(ExperimentError::Output)?;
    Ok(if regressions == 0 {
        Outcome::Pass
    } else {
        Outcome::Fail
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(pairs: &[(u64, &str, f64)]) -> BTreeMap<u64, BTreeMap<String, f64>> {
        let mut out: BTreeMap<u64, BTreeMap<String, f64>> = BTreeMap::new();
        for (s, k, v) in pairs {
            out.entry(*s).or_default().insert(k.to_string(), *v);
        }
        out
    }

    #[test]
    fn compare_flags_moved_missing_and_new() {
        let tol = CheckSpec::default();
        let base = m(&[(0, "a", 1.0), (0, "b", 2.0), (1, "a", 1.0), (1, "b", 2.0)]);
        let same = compare("e", &tol, &base, &[], &base, &[]);
        assert!(same.iter().all(|r| r.status == Status::Ok), "{same:?}");
        let now = m(&[(0, "a", 1.5), (1, "a", 1.0), (0, "c", 3.0)]);
        let rows = compare("e", &tol, &base, &[], &now, &[]);
        let st = |w: &str| rows.iter().find(|r| r.what == w).map(|r| r.status);
        assert_eq!(st("a"), Some(Status::Moved));
        assert_eq!(st("a[seed 0]"), Some(Status::Moved));
        assert_eq!(st("a[seed 1]"), Some(Status::Ok));
        assert_eq!(st("b"), Some(Status::Missing));
        assert_eq!(st("c"), Some(Status::New));
    }

    #[test]
    fn directions_decide_worse_from_better_and_timings_are_relative() {
        let tol = CheckSpec::default();
        let base = m(&[
            (0, "final_err_max_rad", 1.0),
            (0, "decide_p99_s", 1.0),
            (0, "samples_added", 4.0),
        ]);
        let now = m(&[
            (0, "final_err_max_rad", 0.5),
            (0, "decide_p99_s", 1.4),
            (0, "samples_added", 5.0),
        ]);
        let rows = compare("e", &tol, &base, &[], &now, &[]);
        let st = |w: &str| rows.iter().find(|r| r.what == w).map(|r| r.status);
        assert_eq!(st("final_err_max_rad"), Some(Status::Better));
        assert!(!Status::Better.is_regression());
        // Within TIMING_REL of the baseline: ok; a slowdown past it is worse, a speed-up better.
        assert_eq!(st("decide_p99_s"), Some(Status::Ok));
        assert_eq!(st("samples_added"), Some(Status::Moved));
        let slow = m(&[
            (0, "final_err_max_rad", 2.0),
            (0, "decide_p99_s", 1.6),
            (0, "samples_added", 4.0),
        ]);
        let rows = compare("e", &tol, &base, &[], &slow, &[]);
        let st = |w: &str| rows.iter().find(|r| r.what == w).map(|r| r.status);
        assert_eq!(st("final_err_max_rad"), Some(Status::Worse));
        assert_eq!(st("decide_p99_s"), Some(Status::Worse));
        let fast = m(&[
            (0, "final_err_max_rad", f64::NAN),
            (0, "decide_p99_s", 0.2),
            (0, "samples_added", 4.0),
        ]);
        let rows = compare("e", &tol, &base, &[], &fast, &[]);
        let st = |w: &str| rows.iter().find(|r| r.what == w).map(|r| r.status);
        assert_eq!(st("decide_p99_s"), Some(Status::Better));
        assert_eq!(
            st("final_err_max_rad"),
            Some(Status::Moved),
            "NaN has no better side"
        );
    }

    #[test]
    fn xml_is_escaped() {
        assert_eq!(
            xml_escape("a<b & \"c\" 'd'>\u{1}"),
            "a&lt;b &amp; &quot;c&quot; &apos;d&apos;&gt;"
        );
    }

    #[test]
    fn tolerances_apply() {
        let mut tol = CheckSpec::default();
        tol.tolerance.insert(
            "a".into(),
            spec::Tolerance {
                abs: 0.0,
                rel: 0.6,
                skip: false,
            },
        );
        tol.tolerance.insert(
            "t".into(),
            spec::Tolerance {
                abs: 0.0,
                rel: 0.0,
                skip: true,
            },
        );
        let base = m(&[(0, "a", 1.0), (0, "t", 1.0)]);
        let now = m(&[(0, "a", 1.5), (0, "t", 9.0)]);
        let rows = compare("e", &tol, &base, &[], &now, &[]);
        assert!(rows.iter().all(|r| !r.status.is_regression()), "{rows:?}");
    }
}

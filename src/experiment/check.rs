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

use super::claims::{fmt_value, ClaimResult};
use super::runner::{self, Outcome, RunOptions, RunReport};
use super::spec::{self, CheckSpec, Spec};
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
    /// How to run (experiments dir, output dir for the run directories, jobs, base dir). `seed`,
    /// `overrides` and `model` must be unset: `check` runs the defaults.
    pub run: RunOptions,
}

/// The status of one compared value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Within tolerance.
    Ok,
    /// Out of tolerance (a regression).
    Moved,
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
            Status::Moved | Status::Missing | Status::New | Status::ClaimRegressed
        )
    }

    fn label(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Moved => "MOVED",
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
    let row =
        |what: String, b: Option<f64>, n: Option<f64>, status: Status, allowed: Option<f64>| Row {
            experiment: experiment.to_string(),
            what,
            baseline: b,
            now: n,
            allowed,
            status,
        };
    for m in base_names.union(&now_names) {
        let t = tol.for_metric(m);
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
                Status::Moved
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
        ));
    }
    for b in base_claims {
        if !now_claims.iter().any(|c| c.id == b.id) {
            let status = if b.passed {
                Status::Missing
            } else {
                Status::New
            };
            rows.push(row(format!("claim {}", b.id), b.value, None, status, None));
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

/// Reads `<dir>/<experiment>/`: every file of [`BASELINE_FILES`] must be there and non-empty,
/// `metrics.csv` must hold a row per seed with numbers (or empty cells) only, and `claims.json`
/// must list every claim the spec declares. Anything else is an error: `check` fails closed.
fn load_baseline(dir: &Path, spec: &Spec) -> Result<(SeedMetrics, Vec<ClaimResult>)> {
    let experiment = &spec.name;
    let d = dir.join(experiment);
    if !d.is_dir() {
        return Err(ExperimentError::NoBaseline {
            experiment: experiment.to_string(),
            dir: dir.to_path_buf(),
        });
    }
    for f in BASELINE_FILES {
        baseline_file(&d.join(f))?;
    }
    let m = d.join("metrics.csv");
    let bad = |path: &Path, reason: String| ExperimentError::BadBaseline {
        path: path.to_path_buf(),
        reason,
    };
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
    let cpath = d.join("claims.json");
    let claims: Vec<ClaimResult> =
        serde_json::from_str(&baseline_file(&cpath)?).map_err(|source| {
            ExperimentError::BadJson {
                path: cpath.clone(),
                what: "a claims.json written by `run`",
                source,
            }
        })?;
    let missing: Vec<&String> = spec
        .claims
        .keys()
        .filter(|id| !claims.iter().any(|c| &c.id == *id))
        .collect();
    if !missing.is_empty() {
        let ids: Vec<&str> = missing.iter().map(|s| s.as_str()).collect();
        return Err(bad(
            &cpath,
            format!("lacks claim(s) {} that the spec declares", ids.join(", ")),
        ));
    }
    Ok((metrics, claims))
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
        for f in BASELINE_FILES {
            let src = run.run_dir.join(f);
            let bytes = std::fs::read(&src).map_err(|e| ExperimentError::io("reading", &src, e))?;
            write_file(&d.join(f), &bytes)?;
        }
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

/// `sensorimotor check`: runs the default experiments and compares them with the baseline
/// (or, with `update`, writes the baseline). [`Outcome::Fail`] on a regression.
pub fn check(registry: &Registry, opts: &CheckOptions, out: &mut dyn Write) -> Result<Outcome> {
    if opts.run.seed.is_some() || !opts.run.overrides.is_empty() || opts.run.model.is_some() {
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
            load_baseline(&opts.baseline, s)?;
        }
    }
    // Prepare every spec before anything runs: a bad spec stops the check up front.
    let prepared = specs
        .iter()
        .map(|s| runner::prepare(s, registry, &[]))
        .collect::<Result<Vec<_>>>()?;
    let mut all_rows = Vec::new();
    let mut reports = Vec::new();
    let results = runner::run_all_prepared(&prepared, &opts.run)?;
    for (s, report) in specs.iter().zip(results) {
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
        let (bm, bc) = load_baseline(&opts.baseline, s)?;
        let nm: BTreeMap<u64, BTreeMap<String, f64>> = report.metrics.iter().cloned().collect();
        let base_seeds: Vec<u64> = bm.keys().copied().collect();
        let now_seeds: Vec<u64> = nm.keys().copied().collect();
        // The baseline's inputs (the model file, by SHA-256), where its provenance records them:
        // a changed model explains moved metrics.
        let prov = opts.baseline.join(&s.name).join("provenance.toml");
        if let Ok(base_prov) = toml::from_str::<super::provenance::Provenance>(&read_file(&prov)?) {
            let now = &report.provenance.inputs;
            // By content: the same file in another checkout has another absolute path.
            let shas = |v: &[super::identity::InputFile]| {
                v.iter().map(|i| i.sha256.clone()).collect::<Vec<_>>()
            };
            if !base_prov.inputs.is_empty() && shas(&base_prov.inputs) != shas(now) {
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
                    f(&base_prov.inputs),
                    f(now)
                )
                .map_err(ExperimentError::Output)?;
            }
        }
        if base_seeds != now_seeds {
            writeln!(
                out,
                "note: {}: baseline seeds {base_seeds:?} differ from the spec's {now_seeds:?}; means are compared, per-seed values where both have them",
                s.name
            )
.map_err(ExperimentError::Output)?;
        }
        all_rows.extend(compare(&s.name, &s.check, &bm, &bc, &nm, &report.claims));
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
    let shown: Vec<&Row> = all_rows
        .iter()
        .filter(|r| opts.verbose || !matches!(r.status, Status::Ok | Status::Skipped))
        .collect();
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

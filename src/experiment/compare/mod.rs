//! `compare`: configurations side by side, with interval estimates over seeds instead of point
//! means (rliable's advice for results over seeds).
//!
//! Each argument names arms ([`arms`]): a run directory, a sweep directory (every cell an arm,
//! labelled by its axis values) or `SWEEP_DIR@cell`. For every claim and every `--metric`
//! pattern's metrics, each arm gets its number of seeds, mean, standard deviation, a 95%
//! percentile-bootstrap interval of the mean over seeds ([`Bootstrap`]: stated resamples and
//! seed) and, for claims, the pass rate. Each arm but the reference (`--against`, default the
//! first) gets its difference from the reference (arm − reference): **paired** over the seeds
//! both measured (mean of the per-seed differences, bootstrap interval of that mean, exact
//! Wilcoxon signed-rank and exact sign tests), or, when they share no seed, **unpaired** (the
//! difference of the means, both arms resampled independently, no test), which the row says.
//! Non-finite values and failed seeds are left out of every statistic (`util::stats`'s rule);
//! a failed seed counts as not passed in the pass rate. `docs/FORMATS.md` documents the files.
//!
//! | file | job |
//! |---|---|
//! | `arms.rs` | reading arms from run, sweep and merged directories |
//! | `report.rs` | the terminal table, `comparison.csv`, `comparison.md`, `comparison.json` |
//! | this file | options, labels, identity checks, the statistics |

pub mod arms;
mod report;

pub use arms::{Arm, ArmKind, SeedClaim, SeedResult};

use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::runner::Outcome;
use super::{ExperimentError, Result};
use crate::util::stats::{self, Bootstrap};

/// Options of `sensorimotor compare`.
#[derive(Debug, Clone, Default)]
pub struct CompareOptions {
    /// `--metric` patterns (shell globs: `*`, `?`, `[..]`) over metric names, besides the claims.
    pub metrics: Vec<String>,
    /// `--against LABEL`: the reference arm (default: the first).
    pub against: Option<String>,
    /// `--out DIR`: where `comparison.{csv,md,json}` and the figures go.
    pub out: Option<PathBuf>,
    /// `--allow-mixed`: compare arms of different experiments.
    pub allow_mixed: bool,
    /// The bootstrap of the intervals.
    pub bootstrap: Bootstrap,
}

/// Whether a compared quantity is a claim or a metric.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// A claim of the spec (its per-seed value and pass).
    Claim,
    /// A metric the study reported.
    Metric,
}

impl Kind {
    /// `claim` or `metric`.
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Claim => "claim",
            Kind::Metric => "metric",
        }
    }
}

/// How an arm's difference from the reference was computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Pairing {
    /// The reference arm itself (no difference).
    Reference,
    /// Over the seeds both arms measured.
    Paired,
    /// No shared seed: the difference of the means.
    Unpaired,
}

impl Pairing {
    /// `reference`, `paired` or `unpaired`.
    pub fn as_str(self) -> &'static str {
        match self {
            Pairing::Reference => "reference",
            Pairing::Paired => "paired",
            Pairing::Unpaired => "unpaired",
        }
    }
}

/// One arm × one claim or metric: a row of `comparison.csv`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// The claim id or metric name.
    pub metric: String,
    /// Claim or metric.
    pub kind: Kind,
    /// The arm's label.
    pub arm: String,
    /// The arm's seeds (failed ones included).
    pub n_seeds: usize,
    /// Seeds with a finite value (what the statistics use).
    pub n: usize,
    /// Claims: of those, the seeds whose value is censored (the measure's "never" value, e.g.
    /// `iterations + 1` for a target that never settled).
    pub n_censored: Option<usize>,
    /// Median over those seeds (censored values at their "never" value: the median stays a
    /// measurement while fewer than half are censored, and is "never" otherwise).
    pub median: Option<f64>,
    /// Mean over those seeds; None when a value is censored (a mean of bounds is no estimate).
    pub mean: Option<f64>,
    /// Their sample standard deviation (None when a value is censored).
    pub std: Option<f64>,
    /// 95% expanded percentile-bootstrap interval of the mean, lower end (None when a value is
    /// censored).
    pub ci95_lo: Option<f64>,
    /// Upper end.
    pub ci95_hi: Option<f64>,
    /// Claims: seeds passed / all seeds.
    pub pass_rate: Option<f64>,
    /// Claims: seeds passed.
    pub passed: Option<usize>,
    /// Claims: the threshold (the reference arm's spec).
    pub threshold: Option<f64>,
    /// Claims: `value <comparison> threshold` passes.
    pub comparison: Option<String>,
    /// How the difference was computed.
    pub pairing: Pairing,
    /// Seeds both arms measured (the pairs; 0 when unpaired).
    pub n_shared: usize,
    /// Mean difference arm − reference (paired: over the shared seeds); None when a value of
    /// either arm is censored (the rank tests remain: a censored value still ranks above every
    /// measured one).
    pub diff_mean: Option<f64>,
    /// 95% bootstrap interval of the difference, lower end.
    pub diff_ci95_lo: Option<f64>,
    /// Upper end.
    pub diff_ci95_hi: Option<f64>,
    /// Two-sided Wilcoxon signed-rank p-value of the paired differences.
    pub p_wilcoxon: Option<f64>,
    /// Whether that p-value is exact (else the normal approximation).
    pub wilcoxon_exact: Option<bool>,
    /// Two-sided exact sign-test p-value of the paired differences.
    pub p_sign: Option<f64>,
    /// The smallest two-sided p-value either test can give on these pairs (`2 / 2^n`, n the
    /// non-zero differences): a p at this floor is as small as the seeds allow.
    pub p_min: Option<f64>,
    /// Claims: `p_wilcoxon` adjusted by Holm's method over the claims of the comparison.
    pub p_wilcoxon_holm: Option<f64>,
    /// Claims: `p_sign` adjusted by Holm's method over the claims of the comparison.
    pub p_sign_holm: Option<f64>,
}

/// What `compare` found.
#[derive(Debug, Clone)]
pub struct CompareReport {
    /// The arms, in argument order.
    pub arms: Vec<Arm>,
    /// The reference arm's label.
    pub reference: String,
    /// Rows: per claim or metric (claims first, then metrics, each sorted), every arm.
    pub rows: Vec<Row>,
    /// Differences of provenance the user should know (other model files, crate versions).
    pub warnings: Vec<String>,
    /// The bootstrap used.
    pub bootstrap: Bootstrap,
}

/// Checks `--resamples`: at least [`stats::MIN_RESAMPLES`], at most
/// [`crate::util::limits::MAX_BOOTSTRAP_RESAMPLES`].
pub fn check_bootstrap(b: &Bootstrap) -> Result<()> {
    if b.resamples < stats::MIN_RESAMPLES {
        return Err(ExperimentError::BadFlag {
            flag: format!("--resamples {}", b.resamples),
            reason: format!(
                "a percentile interval needs at least {} resamples (its ends are the 2.5% and 97.5% quantiles of the resampled means)",
                stats::MIN_RESAMPLES
            ),
        });
    }
    super::check_bound(
        "--resamples",
        b.resamples as u128,
        "MAX_BOOTSTRAP_RESAMPLES",
        crate::util::limits::MAX_BOOTSTRAP_RESAMPLES as u128,
        "each resample draws one value per seed, for every arm and quantity compared",
    )
}

/// Reads the arms, checks them, and computes the comparison (nothing is written).
pub fn compare(args: &[String], opts: &CompareOptions) -> Result<CompareReport> {
    check_bootstrap(&opts.bootstrap)?;
    let mut arms = Vec::new();
    for a in args {
        arms.extend(arms::load(a)?);
    }
    compare_arms(arms, opts)
}

/// [`compare`] on arms already read.
pub fn compare_arms(mut arms: Vec<Arm>, opts: &CompareOptions) -> Result<CompareReport> {
    if arms.len() < 2 {
        return Err(ExperimentError::CompareRefused {
            reason: format!(
                "needs at least two arms, got {} ({}); give two run or sweep directories, or a sweep with two cells",
                arms.len(),
                arms.iter().map(|a| a.label.as_str()).collect::<Vec<_>>().join(", ")
            ),
        });
    }
    short_labels(&mut arms);
    unique_labels(&mut arms)?;
    let experiments: BTreeSet<&str> = arms.iter().map(|a| a.experiment.as_str()).collect();
    if experiments.len() > 1 && !opts.allow_mixed {
        let list: Vec<String> = arms
            .iter()
            .map(|a| format!("`{}` ({})", a.experiment, a.label))
            .collect();
        return Err(ExperimentError::CompareRefused {
            reason: format!(
                "arms of different experiments: {}; their metrics measure different things: compare arms of one experiment, or pass --allow-mixed",
                list.join(", ")
            ),
        });
    }
    let ref_idx = match &opts.against {
        None => 0,
        Some(l) => arms
            .iter()
            .position(|a| {
                [&a.label, &a.cell]
                    .iter()
                    .any(|x| !x.is_empty() && (*x == l || arms::unquoted(x) == *l))
            })
            .ok_or_else(|| ExperimentError::CompareRefused {
                reason: format!(
                    "--against `{l}`: no arm has that label; the arms: {}",
                    arms.iter()
                        .map(|a| a.label.as_str())
                        .collect::<Vec<_>>()
                        .join(" | ")
                ),
            })?,
    };
    let quantities = select(&arms, &opts.metrics, "compare")?;
    let reference = &arms[ref_idx];
    let mut rows = Vec::new();
    for (name, kind) in &quantities {
        let spec = arms
            .iter()
            .find(|a| a.claim_specs.contains_key(name))
            .map(|a| &a.claim_specs[name]);
        let spec = reference.claim_specs.get(name).or(spec);
        for (i, arm) in arms.iter().enumerate() {
            let mut row = arm_row(arm, name, *kind, &opts.bootstrap);
            if *kind == Kind::Claim {
                row.threshold = spec.map(|s| s.threshold);
                row.comparison = spec.map(|s| s.comparison.as_str().to_string());
            }
            if i != ref_idx {
                versus(&mut row, arm, reference, name, *kind, &opts.bootstrap);
            }
            rows.push(row);
        }
    }
    holm_over_claims(&mut rows);
    Ok(CompareReport {
        warnings: provenance_warnings(&arms),
        reference: reference.label.clone(),
        arms,
        rows,
        bootstrap: opts.bootstrap,
    })
}

/// Drops from the sweep cells' labels the axis values every cell arm shares (a fixed
/// `--set targets.count=2` says nothing about the difference between arms); a label that would
/// be empty keeps its whole cell key.
fn short_labels(arms: &mut [Arm]) {
    let cells: Vec<&Arm> = arms
        .iter()
        .filter(|a| a.kind == ArmKind::Cell && !a.cell.is_empty())
        .collect();
    if cells.len() < 2 {
        return;
    }
    let shared: BTreeSet<(String, String)> = cells[0]
        .params
        .iter()
        .filter(|(k, v)| cells.iter().all(|a| a.params.get(*k) == Some(*v)))
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    for a in arms
        .iter_mut()
        .filter(|a| a.kind == ArmKind::Cell && !a.cell.is_empty())
    {
        let kept: Vec<String> = a
            .params
            .iter()
            .filter(|(k, v)| !shared.contains(&(k.to_string(), v.to_string())))
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        if !kept.is_empty() {
            a.label = kept.join(",");
        }
    }
}

/// Makes the labels unique: arms whose labels collide are prefixed by their directory's name
/// (`DIR@label`); a collision left after that is the same arm given twice.
fn unique_labels(arms: &mut [Arm]) -> Result<()> {
    let count = |arms: &[Arm], l: &str| arms.iter().filter(|a| a.label == l).count();
    let clashing: Vec<bool> = arms.iter().map(|a| count(arms, &a.label) > 1).collect();
    for (a, clash) in arms.iter_mut().zip(clashing) {
        if clash {
            let dir = arms::dir_name(&a.source);
            a.label = match a.kind {
                ArmKind::Cell => format!("{dir}@{}", a.label),
                ArmKind::Run => format!(
                    "{}/{dir}",
                    a.source
                        .parent()
                        .map(arms::dir_name)
                        .unwrap_or_else(|| ".".into())
                ),
            };
        }
    }
    for a in arms.iter() {
        if count(arms, &a.label) > 1 {
            return Err(ExperimentError::CompareRefused {
                reason: format!(
                    "arm `{}` is given twice ({}); give each arm once",
                    a.label,
                    a.source.display()
                ),
            });
        }
    }
    Ok(())
}

/// The claims of the arms (sorted), then the metrics the patterns match (sorted). A pattern
/// that is not a valid glob, or matches no metric of any arm, is an error naming it.
pub fn select(arms: &[Arm], patterns: &[String], command: &str) -> Result<Vec<(String, Kind)>> {
    let claims: BTreeSet<&String> = arms
        .iter()
        .flat_map(|a| {
            a.claim_specs
                .keys()
                .chain(a.seeds.iter().flat_map(|s| s.claims.keys()))
        })
        .collect();
    let metrics: BTreeSet<&String> = arms
        .iter()
        .flat_map(|a| a.seeds.iter().flat_map(|s| s.metrics.keys()))
        .collect();
    let mut out: Vec<(String, Kind)> = claims
        .iter()
        .map(|c| (c.to_string(), Kind::Claim))
        .collect();
    let mut chosen: BTreeSet<&String> = BTreeSet::new();
    for p in patterns {
        let glob = glob::Pattern::new(p).map_err(|e| ExperimentError::BadMetric {
            command: command.to_string(),
            pattern: p.clone(),
            reason: format!("not a valid pattern ({e})"),
        })?;
        let hits: Vec<&&String> = metrics.iter().filter(|m| glob.matches(m)).collect();
        if hits.is_empty() {
            let shown: Vec<&str> = metrics.iter().take(12).map(|m| m.as_str()).collect();
            return Err(ExperimentError::BadMetric {
                command: command.to_string(),
                pattern: p.clone(),
                reason: format!(
                    "matches no metric of the arms; they have {} metrics: {}{} (patterns: `*`, `?`, `[..]`)",
                    metrics.len(),
                    shown.join(", "),
                    if metrics.len() > shown.len() { ", ..." } else { "" }
                ),
            });
        }
        chosen.extend(hits.into_iter().copied());
    }
    out.extend(chosen.into_iter().map(|m| (m.clone(), Kind::Metric)));
    Ok(out)
}

/// Holm's adjustment of the paired claim rows' p-values, one family per test: every claim of
/// every arm against the reference, the hypotheses a comparison's reader judges together.
/// Metric rows (`--metric`, chosen after the fact, often many) are not part of it.
fn holm_over_claims(rows: &mut [Row]) {
    let family: Vec<usize> = (0..rows.len())
        .filter(|&i| rows[i].kind == Kind::Claim && rows[i].pairing == Pairing::Paired)
        .collect();
    let nan = |x: Option<f64>| x.unwrap_or(f64::NAN);
    let w = stats::holm(
        &family
            .iter()
            .map(|&i| nan(rows[i].p_wilcoxon))
            .collect::<Vec<_>>(),
    );
    let s = stats::holm(
        &family
            .iter()
            .map(|&i| nan(rows[i].p_sign))
            .collect::<Vec<_>>(),
    );
    for (k, &i) in family.iter().enumerate() {
        rows[i].p_wilcoxon_holm = opt(w[k]);
        rows[i].p_sign_holm = opt(s[k]);
    }
}

/// The arm's value of a claim or metric per seed (NaN for a failed seed or a missing value).
pub fn values(arm: &Arm, name: &str, kind: Kind) -> Vec<(u64, f64)> {
    arm.seeds
        .iter()
        .map(|s| {
            let v = if !s.ok {
                f64::NAN
            } else {
                match kind {
                    Kind::Claim => s.claims.get(name).map(|c| c.value).unwrap_or(f64::NAN),
                    Kind::Metric => s.metrics.get(name).copied().unwrap_or(f64::NAN),
                }
            };
            (s.seed, v)
        })
        .collect()
}

/// The seeds on which the arm's value of a claim is censored (none for a metric).
pub fn censored_seeds(arm: &Arm, name: &str, kind: Kind) -> BTreeSet<u64> {
    if kind == Kind::Metric {
        return BTreeSet::new();
    }
    arm.seeds
        .iter()
        .filter(|s| s.ok && s.claims.get(name).is_some_and(|c| c.censored))
        .map(|s| s.seed)
        .collect()
}

fn opt(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// The statistics of one arm (no difference yet: [`versus`]).
fn arm_row(arm: &Arm, name: &str, kind: Kind, b: &Bootstrap) -> Row {
    let xs: Vec<f64> = values(arm, name, kind).into_iter().map(|v| v.1).collect();
    let s = stats::Summary::of(&xs);
    let censored = censored_seeds(arm, name, kind).len();
    // A mean, and so its interval, of values some of which are bounds is no estimate: left out.
    let (lo, hi) = match censored {
        0 => b.mean_ci(&xs),
        _ => (f64::NAN, f64::NAN),
    };
    let uncensored = |x: f64| opt(x).filter(|_| censored == 0);
    let passed = (kind == Kind::Claim).then(|| {
        arm.seeds
            .iter()
            .filter(|s| s.ok && s.claims.get(name).is_some_and(|c| c.passed))
            .count()
    });
    Row {
        metric: name.to_string(),
        kind,
        arm: arm.label.clone(),
        n_seeds: arm.seeds.len(),
        n: s.n,
        n_censored: (kind == Kind::Claim).then_some(censored),
        median: opt(stats::median(&xs)),
        mean: uncensored(s.mean),
        std: uncensored(s.std),
        ci95_lo: opt(lo),
        ci95_hi: opt(hi),
        pass_rate: passed.map(|p| p as f64 / arm.seeds.len().max(1) as f64),
        passed,
        threshold: None,
        comparison: None,
        pairing: Pairing::Reference,
        n_shared: 0,
        diff_mean: None,
        diff_ci95_lo: None,
        diff_ci95_hi: None,
        p_wilcoxon: None,
        wilcoxon_exact: None,
        p_sign: None,
        p_min: None,
        p_wilcoxon_holm: None,
        p_sign_holm: None,
    }
}

/// The arm's difference from the reference: paired over the seeds both measured (finite in
/// both), else unpaired.
fn versus(row: &mut Row, arm: &Arm, reference: &Arm, name: &str, kind: Kind, b: &Bootstrap) {
    let mine: BTreeMap<u64, f64> = values(arm, name, kind)
        .into_iter()
        .filter(|v| v.1.is_finite())
        .collect();
    let theirs: BTreeMap<u64, f64> = values(reference, name, kind)
        .into_iter()
        .filter(|v| v.1.is_finite())
        .collect();
    let paired: Vec<u64> = mine
        .keys()
        .filter(|s| theirs.contains_key(s))
        .copied()
        .collect();
    let diffs: Vec<f64> = paired.iter().map(|s| mine[s] - theirs[s]).collect();
    // Differences of means of bounds are no estimates either (see `arm_row`); the rank tests
    // stay valid: a censored value ranks above every measured one.
    let (mine_c, theirs_c) = (
        censored_seeds(arm, name, kind),
        censored_seeds(reference, name, kind),
    );
    let means_valid = if diffs.is_empty() {
        mine_c.is_empty() && theirs_c.is_empty()
    } else {
        !paired
            .iter()
            .any(|s| mine_c.contains(s) || theirs_c.contains(s))
    };
    let valid = |x: f64| opt(x).filter(|_| means_valid);
    if diffs.is_empty() {
        let a: Vec<f64> = theirs.values().copied().collect();
        let m: Vec<f64> = mine.values().copied().collect();
        let (lo, hi) = b.diff_ci(&a, &m);
        row.pairing = Pairing::Unpaired;
        row.diff_mean = valid(stats::mean(&m) - stats::mean(&a));
        row.diff_ci95_lo = valid(lo);
        row.diff_ci95_hi = valid(hi);
        return;
    }
    let (lo, hi) = b.mean_ci(&diffs);
    let w = stats::wilcoxon_signed_rank(&diffs);
    row.pairing = Pairing::Paired;
    row.n_shared = diffs.len();
    row.diff_mean = valid(stats::mean(&diffs));
    row.diff_ci95_lo = valid(lo);
    row.diff_ci95_hi = valid(hi);
    row.p_wilcoxon = Some(w.p);
    row.wilcoxon_exact = Some(w.exact);
    row.p_sign = Some(stats::sign_test(&diffs).p);
    row.p_min = Some(stats::min_two_sided_p(w.n));
}

/// Warnings when arms ran on different input files (the model, by SHA-256) or crate versions.
fn provenance_warnings(arms: &[Arm]) -> Vec<String> {
    let mut w = Vec::new();
    let inputs = |a: &Arm| -> String {
        if a.inputs.is_empty() {
            return "(not recorded)".into();
        }
        a.inputs
            .iter()
            .map(|i| {
                let name = Path::new(&i.path)
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_else(|| i.path.clone());
                format!("{name} sha256:{}", &i.sha256[..12.min(i.sha256.len())])
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    let distinct = |f: &dyn Fn(&Arm) -> String| -> Option<String> {
        let set: BTreeSet<String> = arms.iter().map(f).collect();
        (set.len() > 1).then(|| {
            arms.iter()
                .map(|a| format!("{}: {}", a.label, f(a)))
                .collect::<Vec<_>>()
                .join("; ")
        })
    };
    let files = |a: &Arm| -> String {
        let mut v: Vec<&str> = a.inputs.iter().map(|i| i.sha256.as_str()).collect();
        v.sort_unstable();
        v.join(",")
    };
    if distinct(&files).is_some() {
        if let Some(d) = distinct(&inputs) {
            w.push(format!(
                "the arms ran on different model files (their results are not of one arm model): {d}"
            ));
        }
    }
    let version = |a: &Arm| {
        if a.crate_version.is_empty() {
            "(not recorded)".to_string()
        } else {
            a.crate_version.clone()
        }
    };
    if let Some(d) = distinct(&version) {
        w.push(format!(
            "the arms were computed by different sensorimotor versions: {d}"
        ));
    }
    w
}

/// `sensorimotor compare`: prints the table (warnings on stderr) and, with `--out`, writes the
/// files and figures. Always [`Outcome::Pass`]: a comparison has no failing result; bad input
/// is an error.
pub fn compare_command(
    args: &[String],
    opts: &CompareOptions,
    out: &mut dyn Write,
) -> Result<Outcome> {
    if let Some(dir) = &opts.out {
        check_out(args, dir)?;
    }
    let r = compare(args, opts)?;
    for w in &r.warnings {
        eprintln!("warning: {w}");
    }
    let text = report::terminal(&r);
    out.write_all(text.as_bytes())
        .map_err(|e| ExperimentError::io("writing the table to", "stdout", e))?;
    if let Some(dir) = &opts.out {
        let files = report::write_all(&r, dir)?;
        for f in files {
            writeln!(out, "wrote {}", f.display())
                .map_err(|e| ExperimentError::io("writing to", "stdout", e))?;
        }
    }
    Ok(Outcome::Pass)
}

/// `--out` must not be (or lie inside) an input, and must be new, empty, or an earlier
/// comparison (`comparison.json`), so no input and no other file is replaced.
fn check_out(args: &[String], dir: &Path) -> Result<()> {
    for a in args {
        let input = match Path::new(a).is_dir() {
            true => PathBuf::from(a),
            false => match a
                .match_indices('@')
                .map(|(i, _)| &a[..i])
                .find(|p| Path::new(p).is_dir())
            {
                Some(p) => PathBuf::from(p),
                None => continue,
            },
        };
        if crate::util::is_within(dir, &input) {
            return Err(ExperimentError::OutputIsInput {
                flag: "compare --out",
                out: dir.to_path_buf(),
                input,
            });
        }
    }
    if dir.is_dir() && !dir.join(report::JSON).is_file() {
        let occupied = std::fs::read_dir(dir)
            .map_err(|e| ExperimentError::io("reading", dir, e))?
            .next()
            .is_some();
        if occupied {
            return Err(ExperimentError::OccupiedOut {
                dir: dir.to_path_buf(),
                what: "files but no comparison.json (not a directory `compare` wrote)".into(),
            });
        }
    } else if dir.exists() && !dir.is_dir() {
        return Err(ExperimentError::OccupiedOut {
            dir: dir.to_path_buf(),
            what: "a file, not a directory,".into(),
        });
    }
    Ok(())
}

//! The comparison as a terminal table, `comparison.csv` (tidy: one row per arm × claim or
//! metric), `comparison.md`, `comparison.json`, and one interval figure per claim or metric.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::{CompareReport, Kind, Pairing, Row};
use crate::experiment::claims::fmt_value;
use crate::experiment::identity::InputFile;
use crate::experiment::table::{fmt_f64, strings_to_csv};
use crate::experiment::{plot, to_json, write_file, ExperimentError, Result};
use crate::util::stats::WILCOXON_EXACT_MAX;

pub(super) const CSV: &str = "comparison.csv";
pub(super) const MD: &str = "comparison.md";
pub(super) const JSON: &str = "comparison.json";

/// The statistics used, in words (the tables' footer, `comparison.md`, `comparison.json`).
#[derive(Debug, Clone, Serialize)]
struct Statistics {
    interval: String,
    resamples: usize,
    bootstrap_seed: u64,
    difference: String,
    tests: String,
    min_p: String,
    holm: String,
    censored: String,
    missing: String,
}

fn statistics(r: &CompareReport) -> Statistics {
    Statistics {
        interval: "95% expanded percentile bootstrap of the mean over seeds (Hesterberg 2015: the percentile interval at the levels Phi(-sqrt(n/(n-1)) t(0.975, n-1)) and its complement)".into(),
        resamples: r.bootstrap.resamples,
        bootstrap_seed: r.bootstrap.seed,
        difference: format!(
            "arm - reference (`{}`): paired = the mean of the per-seed differences over the seeds both arms measured, its interval a bootstrap of those differences; unpaired (no shared seed) = the difference of the means, each arm resampled on its own, no test",
            r.reference
        ),
        tests: format!(
            "two-sided Wilcoxon signed-rank (zero differences dropped, tied |d| share their mean rank; exact up to {WILCOXON_EXACT_MAX} pairs, normal approximation beyond) and two-sided exact sign test, on the paired differences"
        ),
        min_p: "min p = 2 / 2^n (n the non-zero paired differences), the smallest two-sided p-value either exact test can give on those pairs, reached when every difference has one sign; a p at this floor is marked (floor): with few seeds 'not significant' may be the tests' floor, not evidence of no difference".into(),
        holm: "Holm's step-down correction over the claims of the comparison (every claim of every arm against the reference; one family per test), beside the raw p; metrics (--metric) are not part of the family".into(),
        censored: "a claim's value is censored on a seed when the measure hit its 'never' value (e.g. iterations + 1: a target that never settled); such a value is a bound, not a measurement, so the mean, its interval and the mean difference are left out (n/a) wherever a value is censored, while the median, the pass rate and the rank tests (a censored value ranks above every measured one) remain".into(),
        missing: "failed seeds and non-finite values are left out of every statistic; a failed seed counts as not passed".into(),
    }
}

fn f(x: Option<f64>) -> String {
    x.map(fmt_value).unwrap_or_else(|| "-".into())
}

fn interval(lo: Option<f64>, hi: Option<f64>) -> String {
    match (lo, hi) {
        (Some(a), Some(b)) => format!("[{}, {}]", fmt_value(a), fmt_value(b)),
        _ => "-".into(),
    }
}

/// One row for the terminal and Markdown tables.
fn cells(r: &Row) -> Vec<String> {
    let metric = match (&r.comparison, r.threshold) {
        (Some(c), Some(t)) => format!("{} ({c} {})", r.metric, fmt_value(t)),
        _ => r.metric.clone(),
    };
    let mut n = if r.n == r.n_seeds {
        r.n.to_string()
    } else {
        format!("{}/{}", r.n, r.n_seeds)
    };
    let censored = r.n_censored.unwrap_or(0);
    if censored > 0 {
        n.push_str(&format!(" ({censored} censored)"));
    }
    // With a censored value the mean is left out; say why instead of a bare "-".
    let mean = match (r.mean, censored) {
        (None, c) if c > 0 => "n/a (censored)".to_string(),
        (m, _) => f(m),
    };
    // The median is "never" (a bound) when it rests on a censored value: half or more are.
    let median = match r.median {
        Some(m) if censored > 0 && 2 * censored >= r.n => format!("{} (censored)", fmt_value(m)),
        m => f(m),
    };
    let pass = r
        .passed
        .map(|p| format!("{p}/{}", r.n_seeds))
        .unwrap_or_else(|| "-".into());
    // A p-value at the smallest the pairs allow is marked: it cannot be smaller with these seeds.
    let p = |x: Option<f64>| match (x, r.p_min) {
        (Some(p), Some(m)) if p <= m => format!("{} (floor)", fmt_value(p)),
        (p, _) => f(p),
    };
    let empty = || vec![String::new(); 6];
    let (diff, diff_ci, tests) = match r.pairing {
        Pairing::Reference => ("(reference)".into(), String::new(), empty()),
        Pairing::Paired => (
            f(r.diff_mean),
            interval(r.diff_ci95_lo, r.diff_ci95_hi),
            vec![
                r.n_shared.to_string(),
                match (r.p_wilcoxon, r.wilcoxon_exact) {
                    (Some(p), Some(false)) => format!("{} (normal)", fmt_value(p)),
                    (x, _) => p(x),
                },
                f(r.p_wilcoxon_holm),
                p(r.p_sign),
                f(r.p_sign_holm),
                f(r.p_min),
            ],
        ),
        Pairing::Unpaired => (
            f(r.diff_mean),
            interval(r.diff_ci95_lo, r.diff_ci95_hi),
            vec![
                "unpaired".into(),
                "-".into(),
                "-".into(),
                "-".into(),
                "-".into(),
                "-".into(),
            ],
        ),
    };
    let mut out = vec![
        metric,
        r.arm.clone(),
        n,
        median,
        mean,
        interval(r.ci95_lo, r.ci95_hi),
        pass,
        diff,
        diff_ci,
    ];
    out.extend(tests);
    out
}

const HEADER: [&str; 15] = [
    "claim / metric",
    "arm",
    "n",
    "median",
    "mean",
    "95% CI",
    "pass",
    "diff vs ref",
    "diff 95% CI",
    "pairs",
    "p signed-rank",
    "p signed-rank Holm",
    "p sign",
    "p sign Holm",
    "min p",
];

fn experiments(r: &CompareReport) -> String {
    let mut e: Vec<&str> = r.arms.iter().map(|a| a.experiment.as_str()).collect();
    e.dedup();
    e.sort_unstable();
    e.dedup();
    e.iter()
        .map(|x| format!("`{x}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The table printed by `compare`, with a line naming the arms and the statistics below.
pub(super) fn terminal(r: &CompareReport) -> String {
    let rows: Vec<Vec<String>> = r.rows.iter().map(cells).collect();
    let s = statistics(r);
    let mut out = format!(
        "compare: {} arms of {}; reference `{}`\n",
        r.arms.len(),
        experiments(r),
        r.reference
    );
    out.push_str(&crate::util::text_table(&HEADER, &rows));
    out.push_str(&format!(
        "95% CI: expanded percentile bootstrap of the mean over seeds, {} resamples, seed {}. diff = arm - reference, paired over shared seeds (`pairs`), else unpaired. p: two-sided Wilcoxon signed-rank (exact) and exact sign test on the paired differences.\n",
        s.resamples, s.bootstrap_seed
    ));
    out.push_str("Holm: p adjusted over the claims of this comparison. Censored claim values (the \"never\" value) leave the mean out (n/a): read the median and the pass rate.\n");
    for n in few_seeds(r).into_iter().chain(floor_note(r)) {
        out.push_str(&format!("note: {n}\n"));
    }
    out
}

/// A note when some paired test's smallest attainable p is above 0.05: with that many pairs no
/// result can reach the usual level, which a reader of "not significant" should know.
fn floor_note(r: &CompareReport) -> Option<String> {
    let p = r
        .rows
        .iter()
        .filter(|row| row.pairing == Pairing::Paired)
        .filter_map(|row| row.p_min)
        .filter(|m| *m > 0.05)
        .max_by(f64::total_cmp)?;
    // p_min = 2 / 2^n: the non-zero differences it rests on.
    let n = (1.0 - p.log2()).round().max(0.0);
    Some(format!(
        "with {n} non-zero paired difference(s) the smallest p-value the exact tests can give is {} (all differences of one sign), above 0.05: a p there says the seeds are too few to tell, not that the arms agree; run more seeds (10 non-zero differences reach 0.002)",
        fmt_value(p)
    ))
}

/// Fewest seeds below which a bootstrap interval says little (it cannot reach past the data:
/// simulated coverage of a nominal 95% is about 0.5 at 2 seeds, 0.75 at 3, 0.92 at 5).
const FEW_SEEDS: usize = 5;

/// A note when some interval rests on fewer than [`FEW_SEEDS`] values.
fn few_seeds(r: &CompareReport) -> Option<String> {
    let few = r.rows.iter().any(|row| {
        (2..FEW_SEEDS).contains(&row.n)
            || (row.pairing == Pairing::Paired && (2..FEW_SEEDS).contains(&row.n_shared))
    });
    few.then(|| format!("some intervals rest on fewer than {FEW_SEEDS} seeds; a bootstrap cannot reach past the data, so they are too narrow (about 0.5 coverage at 2 seeds, 0.75 at 3): run more seeds"))
}

fn md_escape(s: &str) -> String {
    s.replace('|', "\\|")
}

fn markdown(r: &CompareReport) -> String {
    let s = statistics(r);
    let mut out = format!(
        "# Comparison of {} arms of {}\n\nReference arm: `{}`.\n\n",
        r.arms.len(),
        experiments(r),
        r.reference
    );
    out.push_str(&format!(
        "- Intervals: {}, {} resamples, seed {}.\n- Differences: {}.\n- Tests: {}.\n- Missing values: {}.\n\n",
        s.interval, s.resamples, s.bootstrap_seed, s.difference, s.tests, s.missing
    ));
    out.push_str(&format!(
        "- Smallest p: {}.\n- Multiple claims: {}.\n- Censored values: {}.\n\n",
        s.min_p, s.holm, s.censored
    ));
    for n in few_seeds(r).into_iter().chain(floor_note(r)) {
        out.push_str(&format!("Note: {n}.\n\n"));
    }
    out.push_str(&format!("| {} |\n", HEADER.join(" | ")));
    out.push_str(&format!("|{}\n", "---|".repeat(HEADER.len())));
    for row in &r.rows {
        let c: Vec<String> = cells(row).iter().map(|c| md_escape(c)).collect();
        out.push_str(&format!("| {} |\n", c.join(" | ")));
    }
    out.push_str("\n## Arms\n\n| arm | kind | source | experiment | seeds | input files | sensorimotor |\n|---|---|---|---|---|---|---|\n");
    for a in &r.arms {
        let inputs: Vec<String> = a
            .inputs
            .iter()
            .map(|i| {
                format!(
                    "{} (sha256 {})",
                    i.path,
                    &i.sha256[..12.min(i.sha256.len())]
                )
            })
            .collect();
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} |\n",
            md_escape(&a.label),
            match a.kind {
                super::ArmKind::Run => "run",
                super::ArmKind::Cell => "sweep cell",
            },
            md_escape(&a.source.display().to_string()),
            a.experiment,
            crate::experiment::run_dir::seeds_label(&a.seed_list()),
            md_escape(&inputs.join(", ")),
            a.crate_version
        ));
    }
    if !r.warnings.is_empty() {
        out.push_str("\n## Warnings\n\n");
        for w in &r.warnings {
            out.push_str(&format!("- {}\n", md_escape(w)));
        }
    }
    out
}

const CSV_COLUMNS: [&str; 29] = [
    "metric",
    "kind",
    "arm",
    "reference",
    "pairing",
    "n_seeds",
    "n",
    "n_censored",
    "median",
    "mean",
    "std",
    "ci95_lo",
    "ci95_hi",
    "pass_rate",
    "passed",
    "threshold",
    "comparison",
    "n_shared",
    "diff_mean",
    "diff_ci95_lo",
    "diff_ci95_hi",
    "p_wilcoxon",
    "wilcoxon_exact",
    "p_sign",
    "p_min",
    "p_wilcoxon_holm",
    "p_sign_holm",
    "resamples",
    "bootstrap_seed",
];

fn csv(r: &CompareReport) -> Result<Vec<u8>> {
    let x = |v: Option<f64>| v.map(fmt_f64).unwrap_or_default();
    let header: Vec<String> = CSV_COLUMNS.iter().map(|c| c.to_string()).collect();
    let rows: Vec<Vec<String>> = r
        .rows
        .iter()
        .map(|row| {
            vec![
                row.metric.clone(),
                row.kind.as_str().into(),
                row.arm.clone(),
                r.reference.clone(),
                row.pairing.as_str().into(),
                row.n_seeds.to_string(),
                row.n.to_string(),
                row.n_censored.map(|c| c.to_string()).unwrap_or_default(),
                x(row.median),
                x(row.mean),
                x(row.std),
                x(row.ci95_lo),
                x(row.ci95_hi),
                x(row.pass_rate),
                row.passed.map(|p| p.to_string()).unwrap_or_default(),
                x(row.threshold),
                row.comparison.clone().unwrap_or_default(),
                if row.pairing == Pairing::Paired {
                    row.n_shared.to_string()
                } else {
                    String::new()
                },
                x(row.diff_mean),
                x(row.diff_ci95_lo),
                x(row.diff_ci95_hi),
                x(row.p_wilcoxon),
                row.wilcoxon_exact
                    .map(|e| if e { "1" } else { "0" }.to_string())
                    .unwrap_or_default(),
                x(row.p_sign),
                x(row.p_min),
                x(row.p_wilcoxon_holm),
                x(row.p_sign_holm),
                r.bootstrap.resamples.to_string(),
                r.bootstrap.seed.to_string(),
            ]
        })
        .collect();
    strings_to_csv(&header, &rows)
}

#[derive(Serialize)]
struct ArmJson<'a> {
    label: &'a str,
    kind: &'a super::ArmKind,
    source: String,
    experiment: &'a str,
    cell: &'a str,
    params: &'a BTreeMap<String, String>,
    seeds: Vec<u64>,
    inputs: &'a [InputFile],
    crate_version: &'a str,
}

#[derive(Serialize)]
struct Json<'a> {
    reference: &'a str,
    statistics: Statistics,
    arms: Vec<ArmJson<'a>>,
    warnings: &'a [String],
    rows: &'a [Row],
    files: Vec<String>,
}

/// The figures' file names for a claim or metric (`compare_<name>.svg`, `.png`).
fn figure_stem(name: &str, kind: Kind) -> String {
    let safe: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    match kind {
        Kind::Claim => format!("compare_claim_{safe}"),
        Kind::Metric => format!("compare_{safe}"),
    }
}

/// Writes the figures, then the three files, into `dir` (each file atomically; the three are
/// computed before the first figure is written, so a failure leaves no half-written file and
/// an earlier comparison's tables in place). Figures of an earlier comparison there that this
/// one does not draw (other metrics) are removed. Returns the files written.
pub(super) fn write_all(r: &CompareReport, dir: &Path) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| ExperimentError::io("creating", dir, e))?;
    let earlier: Vec<String> = std::fs::read_to_string(dir.join(JSON))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| {
            v.get("files")?.as_array().map(|a| {
                a.iter()
                    .filter_map(|x| x.as_str().map(String::from))
                    .collect()
            })
        })
        .unwrap_or_default();
    let mut quantities: Vec<(&str, Kind)> = Vec::new();
    for row in &r.rows {
        if !quantities.contains(&(row.metric.as_str(), row.kind)) {
            quantities.push((row.metric.as_str(), row.kind));
        }
    }
    let figures: Vec<(String, Vec<&Row>)> = quantities
        .iter()
        .map(|(m, k)| {
            (
                figure_stem(m, *k),
                r.rows
                    .iter()
                    .filter(|row| row.metric == *m && row.kind == *k)
                    .collect(),
            )
        })
        .collect();
    let mut names: Vec<String> = vec![CSV.into(), MD.into(), JSON.into()];
    for (stem, _) in &figures {
        names.push(format!("{stem}.svg"));
        names.push(format!("{stem}.png"));
    }
    let json = Json {
        reference: &r.reference,
        statistics: statistics(r),
        arms: r
            .arms
            .iter()
            .map(|a| ArmJson {
                label: &a.label,
                kind: &a.kind,
                source: a.source.display().to_string(),
                experiment: &a.experiment,
                cell: &a.cell,
                params: &a.params,
                seeds: a.seed_list(),
                inputs: &a.inputs,
                crate_version: &a.crate_version,
            })
            .collect(),
        warnings: &r.warnings,
        rows: &r.rows,
        files: names.clone(),
    };
    let csv_bytes = csv(r)?;
    let md = markdown(r);
    let json_bytes = to_json("comparison.json", &json)?;
    let mut written = Vec::new();
    for (stem, rows) in &figures {
        written.extend(plot::compare_figure(rows, &r.arms, stem, dir)?);
    }
    for (name, bytes) in [
        (CSV, &csv_bytes),
        (MD, &md.into_bytes()),
        (JSON, &json_bytes),
    ] {
        let p = dir.join(name);
        write_file(&p, bytes)?;
        written.push(p);
    }
    for old in earlier {
        let is_ours = old.starts_with("compare_") && !old.contains('/') && !old.contains('\\');
        if is_ours && !names.contains(&old) {
            let p = dir.join(&old);
            match std::fs::remove_file(&p) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                    return Err(ExperimentError::io(
                        "removing an earlier comparison's figure",
                        &p,
                        e,
                    ))
                }
                _ => {}
            }
        }
    }
    Ok(written)
}

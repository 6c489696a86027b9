//! `summary.csv` (one row per (cell, seed)), `aggregate.csv` (one row per cell: mean, std,
//! 95% interval per metric, claim median, pass rate and censored count) and `aggregate_long.csv`
//! (the same statistics, one row per cell and metric or claim). The statistics are
//! [`crate::util::stats`]'s, over the seeds whose cell succeeded and whose value is finite.
//!
//! **One interval method** across `aggregate.csv`, `compare` and `plot SWEEP_DIR`: the 95%
//! expanded percentile bootstrap of the mean ([`Bootstrap`], at its defaults: 10 000 resamples,
//! seed 0, those of `compare` and `plot`), so one cell shows one interval wherever it is read.
//! Why the bootstrap rather than Student's t: the values over seeds are often skewed or bounded
//! (iteration counts, fractions, errors near zero), where the t interval's normal assumption is
//! what fails; the expansion gives the bootstrap the t interval's coverage at few seeds.
//!
//! **Censored claims**: where some seed's claim value is censored (the measure's "never" value),
//! its mean, std and interval are left empty (a mean of bounds is no estimate); the median, the
//! pass rate and the number censored are written.

use std::collections::BTreeSet;
use std::path::Path;

use super::cells::{CellRecord, CellStatus};
use crate::experiment::table;
use crate::experiment::{write_file, Result};
use crate::util::stats::{self, Bootstrap};

pub(crate) fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// Writes `summary.csv`, `aggregate.csv` and `aggregate_long.csv` for the records (sorted by cell index, then seed).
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
            row.push(r.status.as_str().to_string());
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
    // Group by cell (in order of first appearance), then the statistics once per cell.
    let mut groups: Vec<(&str, Vec<&CellRecord>)> = Vec::new();
    for r in &recs {
        match groups.iter_mut().find(|(k, _)| *k == r.cell) {
            Some((_, g)) => g.push(r),
            None => groups.push((&r.cell, vec![r])),
        }
    }
    let cells: Vec<CellStats> = groups
        .iter()
        .map(|(_, g)| CellStats::of(g, &mkeys, &ckeys))
        .collect();
    let params = |c: &CellStats| -> Vec<String> {
        pkeys
            .iter()
            .map(|k| c.first.params.get(*k).cloned().unwrap_or_default())
            .collect()
    };
    let stat = |x: f64| f(finite(x));
    // aggregate.csv: one wide row per cell.
    let mut header: Vec<String> = pkeys.iter().map(|k| format!("param_{k}")).collect();
    header.extend(["n_seeds", "n_ok", "n_error"].map(String::from));
    for m in &mkeys {
        for s in ["mean", "std", "ci95_lo", "ci95_hi"] {
            header.push(format!("{m}_{s}"));
        }
    }
    for c in &ckeys {
        for s in ["mean", "median", "pass_rate", "n_censored"] {
            header.push(format!("claim_{c}_{s}"));
        }
    }
    let rows: Vec<Vec<String>> = cells
        .iter()
        .map(|c| {
            let mut row = params(c);
            row.push(c.n_seeds.to_string());
            row.push(c.n_ok.to_string());
            row.push((c.n_seeds - c.n_ok).to_string());
            for s in &c.metrics {
                for x in [s.mean, s.std, s.ci95_lo, s.ci95_hi] {
                    row.push(stat(x));
                }
            }
            for (s, rate) in &c.claims {
                row.push(stat(s.mean));
                row.push(stat(s.median));
                row.push(table::fmt_f64(*rate));
                row.push(s.n_censored.to_string());
            }
            row
        })
        .collect();
    write_file(
        &dir.join("aggregate.csv"),
        &table::strings_to_csv(&header, &rows)?,
    )?;
    // aggregate_long.csv: one row per cell and metric (then claim), the tidy form.
    let mut header: Vec<String> = vec!["cell".into()];
    header.extend(pkeys.iter().map(|k| format!("param_{k}")));
    header.extend(
        [
            "metric",
            "kind",
            "n_seeds",
            "n",
            "n_censored",
            "median",
            "mean",
            "std",
            "ci95_lo",
            "ci95_hi",
            "pass_rate",
        ]
        .map(String::from),
    );
    let mut rows: Vec<Vec<String>> = Vec::new();
    for c in &cells {
        let lead = |name: &str, kind: &str| {
            let mut row = vec![c.first.cell.clone()];
            row.extend(params(c));
            row.extend([name.to_string(), kind.to_string(), c.n_seeds.to_string()]);
            row
        };
        let values = |row: &mut Vec<String>, s: &Stat, kind: &str| {
            row.push(s.n.to_string());
            row.push(match kind {
                "claim" => s.n_censored.to_string(),
                _ => String::new(),
            });
            for x in [s.median, s.mean, s.std, s.ci95_lo, s.ci95_hi] {
                row.push(stat(x));
            }
        };
        for (m, s) in mkeys.iter().zip(&c.metrics) {
            let mut row = lead(m, "metric");
            values(&mut row, s, "metric");
            row.push(String::new());
            rows.push(row);
        }
        for (id, (s, rate)) in ckeys.iter().zip(&c.claims) {
            let mut row = lead(id, "claim");
            values(&mut row, s, "claim");
            row.push(table::fmt_f64(*rate));
            rows.push(row);
        }
    }
    write_file(
        &dir.join("aggregate_long.csv"),
        &table::strings_to_csv(&header, &rows)?,
    )
}

/// The statistics of one quantity over a cell's seeds.
struct Stat {
    n: usize,
    n_censored: usize,
    median: f64,
    /// NaN (written empty) when a value is censored, as are `std` and the interval.
    mean: f64,
    std: f64,
    ci95_lo: f64,
    ci95_hi: f64,
}

impl Stat {
    fn of(xs: &[f64], n_censored: usize) -> Stat {
        let (mean, std, (ci95_lo, ci95_hi)) = if n_censored == 0 {
            (
                stats::mean(xs),
                stats::std_dev(xs),
                Bootstrap::default().mean_ci(xs),
            )
        } else {
            (f64::NAN, f64::NAN, (f64::NAN, f64::NAN))
        };
        Stat {
            n: stats::finite(xs).len(),
            n_censored,
            median: stats::median(xs),
            mean,
            std,
            ci95_lo,
            ci95_hi,
        }
    }
}

/// The statistics of one cell: per metric (in `mkeys` order) and per claim (in `ckeys` order,
/// with its pass rate over all seeds; a failed cell counts as not passed).
struct CellStats<'a> {
    first: &'a CellRecord,
    n_seeds: usize,
    n_ok: usize,
    metrics: Vec<Stat>,
    claims: Vec<(Stat, f64)>,
}

impl<'a> CellStats<'a> {
    fn of(g: &[&'a CellRecord], mkeys: &BTreeSet<&String>, ckeys: &BTreeSet<&String>) -> Self {
        let ok: Vec<&CellRecord> = g
            .iter()
            .copied()
            .filter(|r| r.status == CellStatus::Ok)
            .collect();
        let metrics = mkeys
            .iter()
            .map(|m| {
                let xs: Vec<f64> = ok
                    .iter()
                    .filter_map(|r| r.metrics.get(*m).copied().flatten())
                    .collect();
                Stat::of(&xs, 0)
            })
            .collect();
        let claims = ckeys
            .iter()
            .map(|c| {
                let xs: Vec<f64> = ok
                    .iter()
                    .filter_map(|r| r.claims.get(*c).and_then(|c| c.value))
                    .collect();
                let passed = g
                    .iter()
                    .filter(|r| r.claims.get(*c).is_some_and(|c| c.passed))
                    .count();
                let censored = ok
                    .iter()
                    .filter(|r| r.claims.get(*c).is_some_and(|c| c.censored))
                    .count();
                (Stat::of(&xs, censored), passed as f64 / g.len() as f64)
            })
            .collect();
        CellStats {
            first: g[0],
            n_seeds: g.len(),
            n_ok: ok.len(),
            metrics,
            claims,
        }
    }
}

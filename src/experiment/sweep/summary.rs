//! `summary.csv` (one row per (cell, seed)) and `aggregate.csv` (one row per cell: mean, std,
//! 95% t-interval per metric, claim pass rate).

use std::collections::BTreeSet;
use std::path::Path;

use super::cells::{CellRecord, CellStatus};
use crate::experiment::table;
use crate::experiment::{write_file, Result};

pub(crate) fn finite(x: f64) -> Option<f64> {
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
            let ok: Vec<&&CellRecord> = g.iter().filter(|r| r.status == CellStatus::Ok).collect();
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_interval() {
        assert_eq!(t975(1), 12.706);
        assert!((t975(31) - 2.0395).abs() < 1e-3);
        assert!((t975(1000) - 1.9623).abs() < 1e-3);
        let (m, s, lo, hi, n) = mean_std_ci(&[1.0, 2.0, 3.0, f64::NAN]);
        assert_eq!((m, s, n), (2.0, 1.0, 3));
        assert!((hi - m - 4.303 / 3f64.sqrt()).abs() < 1e-9 && (m - lo - (hi - m)).abs() < 1e-12);
    }
}

//! CSV in and out: [`Table`] → CSV bytes (numbers with full round-trip precision, NaN as `NaN`),
//! metric rows, and a small reader ([`Csv`]) for `plot`, `check` and `merge`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use super::study::{Cell, Table};
use super::{ExperimentError, Result};

/// Formats a number for CSV: Rust's shortest round-trip representation; `NaN`, `inf`, `-inf`.
pub fn fmt_f64(x: f64) -> String {
    if x.is_nan() {
        "NaN".to_string()
    } else {
        format!("{x}")
    }
}

fn cell_string(c: &Cell) -> String {
    match c {
        Cell::F(x) => fmt_f64(*x),
        Cell::I(i) => i.to_string(),
        Cell::S(s) => s.clone(),
    }
}

fn csv_bytes(header: &[String], rows: impl Iterator<Item = Vec<String>>) -> Result<Vec<u8>> {
    crate::data::csv_bytes(header, rows).map_err(|e| ExperimentError::Serialise {
        what: "a CSV table",
        source: e.into(),
    })
}

/// A [`Table`] as CSV bytes. Rows with the wrong number of cells are an error naming the table.
pub fn table_to_csv(name: &str, t: &Table) -> Result<Vec<u8>> {
    for (i, r) in t.rows.iter().enumerate() {
        if r.len() != t.columns.len() {
            return Err(ExperimentError::Malformed {
                path: format!("{name}.csv").into(),
                message: format!(
                    "row {i} has {} cells but the table has {} columns (a study bug)",
                    r.len(),
                    t.columns.len()
                ),
            });
        }
    }
    csv_bytes(
        &t.columns,
        t.rows.iter().map(|r| r.iter().map(cell_string).collect()),
    )
}

/// Rows of key → number as CSV: `lead` columns first (e.g. `seed`), then the union of the
/// metric names in sorted order; a missing metric is an empty cell.
pub fn rows_to_csv(
    lead: &[&str],
    rows: &[(Vec<String>, BTreeMap<String, f64>)],
) -> Result<Vec<u8>> {
    let keys: BTreeSet<&String> = rows.iter().flat_map(|(_, m)| m.keys()).collect();
    let mut header: Vec<String> = lead.iter().map(|s| s.to_string()).collect();
    header.extend(keys.iter().map(|k| k.to_string()));
    csv_bytes(
        &header,
        rows.iter().map(|(lead, m)| {
            let mut r = lead.clone();
            r.extend(
                keys.iter()
                    .map(|k| m.get(*k).map(|x| fmt_f64(*x)).unwrap_or_default()),
            );
            r
        }),
    )
}

/// Writes generic string rows as CSV.
pub fn strings_to_csv(header: &[String], rows: &[Vec<String>]) -> Result<Vec<u8>> {
    csv_bytes(header, rows.iter().cloned())
}

/// A CSV file of the harness read back (`plot`, `check`, `merge`): header and text cells.
///
/// Separate from the study's [`Table`] it was usually written from: the reader does not know
/// a column's type (a cell is text until a caller asks for a number; an unparsable or empty one
/// is then NaN), and it reads files of earlier runs whose columns may differ. Separate from
/// [`crate::data::Table`], the strict reader of outside data whose every used cell must be a
/// finite number.
#[derive(Debug, Clone, Default)]
pub struct Csv {
    /// Column names.
    pub columns: Vec<String>,
    /// Rows of cells.
    pub rows: Vec<Vec<String>>,
}

/// Parses a number as written by [`fmt_f64`] (empty → NaN).
pub fn parse_f64(s: &str) -> Option<f64> {
    let s = s.trim();
    match s {
        "" | "NaN" | "nan" => Some(f64::NAN),
        "inf" | "+inf" => Some(f64::INFINITY),
        "-inf" => Some(f64::NEG_INFINITY),
        _ => s.parse().ok(),
    }
}

impl Csv {
    /// Reads a CSV file.
    pub fn read(path: &Path) -> Result<Csv> {
        let text = super::read_file(path)?;
        Csv::parse(&text).map_err(|source| ExperimentError::BadCsv {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Parses CSV text.
    pub fn parse(text: &str) -> std::result::Result<Csv, csv::Error> {
        let mut r = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_reader(text.as_bytes());
        let columns = r.headers()?.iter().map(|s| s.trim().to_string()).collect();
        let mut rows = Vec::new();
        for rec in r.records() {
            let rec = rec?;
            rows.push(rec.iter().map(str::to_string).collect());
        }
        Ok(Csv { columns, rows })
    }

    /// Index of a column.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// A column as numbers (unparsable cells are NaN); None if the column is absent.
    pub fn f64s(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.index(name)?;
        Some(
            self.rows
                .iter()
                .map(|r| r.get(i).and_then(|s| parse_f64(s)).unwrap_or(f64::NAN))
                .collect(),
        )
    }

    /// A column as strings; None if absent.
    pub fn strings(&self, name: &str) -> Option<Vec<String>> {
        let i = self.index(name)?;
        Some(
            self.rows
                .iter()
                .map(|r| r.get(i).cloned().unwrap_or_default())
                .collect(),
        )
    }

    /// The suffixes of the columns named `<prefix><suffix>`, in column order (e.g. joint names
    /// from `q.`).
    pub fn suffixes(&self, prefix: &str) -> Vec<String> {
        self.columns
            .iter()
            .filter_map(|c| c.strip_prefix(prefix).map(str::to_string))
            .filter(|s| !s.is_empty())
            .collect()
    }

    /// Each row as a map column → number (non-numeric cells skipped).
    pub fn numeric_rows(&self) -> Vec<BTreeMap<String, f64>> {
        self.rows
            .iter()
            .map(|r| {
                self.columns
                    .iter()
                    .zip(r)
                    .filter_map(|(c, v)| parse_f64(v).map(|x| (c.clone(), x)))
                    .collect()
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_round_trip_keeps_precision() {
        let t = Table {
            columns: vec!["time".into(), "phase".into(), "n".into()],
            rows: vec![
                vec![Cell::F(0.1 + 0.2), Cell::S("babble".into()), Cell::I(3)],
                vec![Cell::F(f64::NAN), Cell::S("a,b".into()), Cell::I(-1)],
            ],
        };
        let bytes = table_to_csv("t", &t).unwrap();
        let c = Csv::parse(std::str::from_utf8(&bytes).unwrap()).unwrap();
        assert_eq!(c.columns, t.columns);
        let time = c.f64s("time").unwrap();
        assert_eq!(time[0], 0.1 + 0.2);
        assert!(time[1].is_nan());
        assert_eq!(c.strings("phase").unwrap()[1], "a,b");
        let bad = Table {
            columns: vec!["a".into()],
            rows: vec![vec![]],
        };
        assert!(table_to_csv("bad", &bad).is_err());
    }

    #[test]
    fn metric_rows_union_columns() {
        let mut a = BTreeMap::new();
        a.insert("x".to_string(), 1.0);
        let mut b = BTreeMap::new();
        b.insert("y".to_string(), 2.0);
        let bytes =
            rows_to_csv(&["seed"], &[(vec!["0".into()], a), (vec!["1".into()], b)]).unwrap();
        assert_eq!(String::from_utf8(bytes).unwrap(), "seed,x,y\n0,1,\n1,,2\n");
    }
}

//! Strict CSV tables of named numeric columns (the `babble` log, a user's robot log, `predict`'s
//! output).
//!
//! Reading is strict where it matters and lazy where it does not: every row must have as many
//! cells as the header, and every cell of a column that is *used* must parse as a finite number.
//! Errors name the file, the data row (1-based, the header excluded), its line in the file and
//! the column, and say how to fix it.

use std::path::{Path, PathBuf};

/// Errors reading or writing data tables.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DataError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The CSV itself is malformed (bad quoting, invalid UTF-8).
    #[error("{path}: malformed CSV: {message}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// Above one of the bounds on a CSV input (`MAX_CSV_BYTES`, `MAX_CSV_ROWS`).
    #[error("{path}: {message}")]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Which bound, and what to do.
        message: String,
    },
    /// No header row, or an empty column name.
    #[error("{path}: {message}")]
    Header {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A requested column is not in the header.
    #[error(
        "{path}: missing column `{column}` (the header has: {available}); check the column names"
    )]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// The column asked for.
        column: String,
        /// The header, comma-separated.
        available: String,
    },
    /// A row has a different number of cells than the header.
    #[error(
        "{path}: row {row} (line {line}) has {got} cells but the header has {expected}; {column}"
    )]
    Ragged {
        /// The file.
        path: PathBuf,
        /// Data row, 1-based.
        row: usize,
        /// Line in the file, 1-based.
        line: u64,
        /// Which column is missing or extra, as a phrase.
        column: String,
        /// Header width.
        expected: usize,
        /// Cells in the row.
        got: usize,
    },
    /// A cell is not a number.
    #[error("{path}: row {row} (line {line}), column `{column}`: `{value}` is not a number")]
    NonNumeric {
        /// The file.
        path: PathBuf,
        /// Data row, 1-based.
        row: usize,
        /// Line in the file, 1-based.
        line: u64,
        /// The column.
        column: String,
        /// The cell.
        value: String,
    },
    /// A cell is NaN or infinite.
    #[error("{path}: row {row} (line {line}), column `{column}`: `{value}` is not finite; remove or repair the row")]
    NonFinite {
        /// The file.
        path: PathBuf,
        /// Data row, 1-based.
        row: usize,
        /// Line in the file, 1-based.
        line: u64,
        /// The column.
        column: String,
        /// The cell.
        value: String,
    },
    /// A row to be written has a different width than the header (a bug of the writer).
    #[error("writing {path}: row {row} has {got} values for the {expected} columns of the header (a bug in the program, not in the file); nothing was written")]
    RowWidth {
        /// The file.
        path: PathBuf,
        /// Row, 1-based.
        row: usize,
        /// Values in the row.
        got: usize,
        /// Columns in the header.
        expected: usize,
    },
    /// The table has a header but no data rows.
    #[error("{path}: no data rows after the header")]
    NoRows {
        /// The file.
        path: PathBuf,
    },
}

/// A CSV table read from outside the crate (a robot log, a `babble` file): a header of column
/// names and rows of cells (kept as text until a column is used).
///
/// One of three table types, each for its own job: this one reads data strictly (every row as
/// wide as the header, every used cell a finite number, errors naming the file, row, line and
/// column) into the numeric matrices `fit` and `predict` work on. A study's output table is
/// [`crate::experiment::study::Table`] (typed cells, written by the harness), and the
/// harness reads its own CSVs back leniently (text cells, NaN for what does not parse) as
/// [`crate::experiment::table::Csv`]. All three write through [`csv_bytes`].
#[derive(Debug, Clone)]
pub struct Table {
    path: PathBuf,
    columns: Vec<String>,
    rows: Vec<(u64, Vec<String>)>,
}

impl Table {
    /// Reads `path`: a header row, then rows with exactly as many cells as the header. Cells and
    /// names are trimmed.
    pub fn read(path: &Path) -> Result<Table, DataError> {
        let file = std::fs::File::open(path).map_err(|source| DataError::Io {
            path: path.into(),
            source,
        })?;
        Self::from_reader(file, path)
    }

    /// Parses CSV text (`path` only names it in errors).
    pub fn from_reader<R: std::io::Read>(r: R, path: &Path) -> Result<Table, DataError> {
        use std::io::Read as _;
        let mut bytes = Vec::new();
        let max_bytes = crate::util::limits::MAX_CSV_BYTES;
        r.take(max_bytes + 1)
            .read_to_end(&mut bytes)
            .map_err(|source| DataError::Io {
                path: path.into(),
                source,
            })?;
        if bytes.len() as u64 > max_bytes {
            return Err(DataError::TooLarge {
                path: path.into(),
                message: format!(
                    "is larger than MAX_CSV_BYTES = {max_bytes} bytes (1 GiB): split it, or fit a subset of its rows"
                ),
            });
        }
        // Line numbers from the records' byte offsets: the csv crate's own line count is one
        // short per CRLF line ending.
        let line_starts = line_starts(&bytes);
        // (The crate puts a record that follows a CRLF at the `\n`: skip the terminator.)
        let line_of = |byte: u64| {
            let mut b = byte as usize;
            while matches!(bytes.get(b), Some(b'\r' | b'\n')) {
                b += 1;
            }
            line_starts.partition_point(|&s| s <= b as u64) as u64
        };
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(true)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(bytes.as_slice());
        let csv_err = |e: csv::Error| DataError::Csv {
            path: path.into(),
            message: e.to_string(),
        };
        let columns: Vec<String> = rdr
            .headers()
            .map_err(csv_err)?
            .iter()
            .map(str::to_string)
            .collect();
        if columns.is_empty() || columns.iter().all(|c| c.is_empty()) {
            return Err(DataError::Header {
                path: path.into(),
                message: "no header row: the first line must name the columns".into(),
            });
        }
        let max_columns = crate::util::limits::MAX_CSV_COLUMNS;
        if columns.len() > max_columns {
            return Err(DataError::Header {
                path: path.into(),
                message: format!(
                    "has {} columns, above MAX_CSV_COLUMNS = {max_columns}: every row is parsed into every column; keep the columns you fit",
                    columns.len()
                ),
            });
        }
        if let Some(i) = columns.iter().position(|c| c.is_empty()) {
            return Err(DataError::Header {
                path: path.into(),
                message: format!("column {} has an empty name in the header", i + 1),
            });
        }
        let mut seen = std::collections::HashSet::with_capacity(columns.len());
        for c in &columns {
            if !seen.insert(c) {
                return Err(DataError::Header {
                    path: path.into(),
                    message: format!("column `{c}` appears twice in the header"),
                });
            }
        }
        let mut rows = Vec::new();
        let max_rows = crate::util::limits::MAX_CSV_ROWS;
        for (k, rec) in rdr.records().enumerate() {
            if k == max_rows {
                return Err(DataError::TooLarge {
                    path: path.into(),
                    message: format!(
                        "has more than MAX_CSV_ROWS = {max_rows} data rows: split it, or fit a subset of its rows"
                    ),
                });
            }
            let rec = rec.map_err(csv_err)?;
            let line = rec.position().map_or(k as u64 + 2, |p| line_of(p.byte()));
            if rec.len() != columns.len() {
                let column = if rec.len() < columns.len() {
                    format!("column `{}` is missing", columns[rec.len()])
                } else {
                    format!(
                        "column {} is beyond the header's last (`{}`)",
                        columns.len() + 1,
                        columns[columns.len() - 1]
                    )
                };
                return Err(DataError::Ragged {
                    path: path.into(),
                    row: k + 1,
                    line,
                    column,
                    expected: columns.len(),
                    got: rec.len(),
                });
            }
            rows.push((line, rec.iter().map(str::to_string).collect()));
        }
        Ok(Table {
            path: path.into(),
            columns,
            rows,
        })
    }

    /// Column names.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// Number of data rows.
    pub fn n_rows(&self) -> usize {
        self.rows.len()
    }

    /// Index of column `name`.
    pub fn column_index(&self, name: &str) -> Result<usize, DataError> {
        self.columns
            .iter()
            .position(|c| c == name)
            .ok_or_else(|| DataError::MissingColumn {
                path: self.path.clone(),
                column: name.to_string(),
                available: self.columns.join(","),
            })
    }

    /// The named columns as finite numbers, row by row (`rows[r][k]` is column `names[k]`).
    pub fn numeric(&self, names: &[String]) -> Result<Vec<Vec<f64>>, DataError> {
        let idx: Vec<usize> = names
            .iter()
            .map(|n| self.column_index(n))
            .collect::<Result<_, _>>()?;
        if self.rows.is_empty() {
            return Err(DataError::NoRows {
                path: self.path.clone(),
            });
        }
        let mut out = Vec::with_capacity(self.rows.len());
        for (r, (line, cells)) in self.rows.iter().enumerate() {
            let mut row = Vec::with_capacity(idx.len());
            for (k, &c) in idx.iter().enumerate() {
                let cell = &cells[c];
                let v: f64 = cell.parse().map_err(|_| DataError::NonNumeric {
                    path: self.path.clone(),
                    row: r + 1,
                    line: *line,
                    column: names[k].clone(),
                    value: cell.clone(),
                })?;
                if !v.is_finite() {
                    return Err(DataError::NonFinite {
                        path: self.path.clone(),
                        row: r + 1,
                        line: *line,
                        column: names[k].clone(),
                        value: cell.clone(),
                    });
                }
                row.push(v);
            }
            out.push(row);
        }
        Ok(out)
    }
}

/// The byte offset at which each line starts (line 1 at 0); a line ends at `\n`, `\r\n` or a
/// lone `\r`.
fn line_starts(bytes: &[u8]) -> Vec<u64> {
    let mut starts = vec![0u64];
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'\n' => starts.push(i as u64 + 1),
            b'\r' if bytes.get(i + 1) == Some(&b'\n') => {
                starts.push(i as u64 + 2);
                i += 1;
            }
            b'\r' => starts.push(i as u64 + 1),
            _ => {}
        }
        i += 1;
    }
    starts
}

/// A header and rows of text cells as CSV bytes (quoted where a cell needs it), the one CSV
/// writer of the crate.
pub fn csv_bytes(
    header: &[String],
    rows: impl Iterator<Item = Vec<String>>,
) -> Result<Vec<u8>, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header)?;
    for r in rows {
        w.write_record(&r)?;
    }
    w.into_inner().map_err(|e| e.into_error().into())
}

/// Writes a numeric CSV (header, then one line per row; numbers in shortest round-trip form)
/// atomically through [`crate::util::write_atomic`]. A row whose width differs from the header's
/// is refused before anything is written (the caller's bug, not the file's).
pub fn write_csv(path: &Path, header: &[String], rows: &[Vec<f64>]) -> Result<(), DataError> {
    if let Some((r, row)) = rows
        .iter()
        .enumerate()
        .find(|(_, r)| r.len() != header.len())
    {
        return Err(DataError::RowWidth {
            path: path.into(),
            row: r + 1,
            got: row.len(),
            expected: header.len(),
        });
    }
    let bytes = csv_bytes(
        header,
        rows.iter()
            .map(|r| r.iter().map(|v| format!("{v:?}")).collect()),
    )
    .map_err(|e| DataError::Csv {
        path: path.into(),
        message: e.to_string(),
    })?;
    crate::util::write_atomic_output(path, &bytes).map_err(|source| DataError::Io {
        path: path.into(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<Table, DataError> {
        Table::from_reader(s.as_bytes(), Path::new("t.csv"))
    }
    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn reads_named_columns() {
        let t = parse("a, b ,c\n1,2,3\n4,5e-1,-6\n").unwrap();
        assert_eq!(t.columns(), &names(&["a", "b", "c"]));
        assert_eq!(
            t.numeric(&names(&["c", "a"])).unwrap(),
            vec![vec![3.0, 1.0], vec![-6.0, 4.0]]
        );
    }

    #[test]
    fn errors_name_row_and_column() {
        let e = parse("a,b\n1,2\n3,4\n")
            .unwrap()
            .numeric(&names(&["a", "z"]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing column `z`") && e.contains("a,b"), "{e}");
        let e = parse("a,b,c\n1,2,3\n4,5\n").unwrap_err().to_string();
        assert!(
            e.contains("row 2 (line 3)") && e.contains("column `c` is missing"),
            "{e}"
        );
        let e = parse("a,b\n1,2,3\n").unwrap_err().to_string();
        assert!(e.contains("row 1 (line 2)") && e.contains("beyond"), "{e}");
        let e = parse("a,b\n1,2\n3,x\n")
            .unwrap()
            .numeric(&names(&["a", "b"]))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("row 2 (line 3), column `b`: `x` is not a number"),
            "{e}"
        );
        let e = parse("a,b\nNaN,2\n")
            .unwrap()
            .numeric(&names(&["a"]))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("row 1 (line 2), column `a`") && e.contains("not finite"),
            "{e}"
        );
        let e = parse("a,a\n1,2\n").unwrap_err().to_string();
        assert!(e.contains("twice"), "{e}");
        assert!(matches!(
            parse("a\n").unwrap().numeric(&names(&["a"])),
            Err(DataError::NoRows { .. })
        ));
    }

    #[test]
    fn crlf_files_report_the_same_lines_as_lf_files() {
        for nl in ["\n", "\r\n", "\r"] {
            let text = ["a,b", "1,2", "3,4", "5,x", ""].join(nl);
            let e = parse(&text)
                .unwrap()
                .numeric(&names(&["a", "b"]))
                .unwrap_err()
                .to_string();
            assert!(e.contains("row 3 (line 4)"), "{nl:?}: {e}");
            let text = ["a,b", "1,2", "3", ""].join(nl);
            let e = parse(&text).unwrap_err().to_string();
            assert!(e.contains("row 2 (line 3)"), "{nl:?}: {e}");
        }
    }

    #[test]
    fn unused_text_columns_are_fine() {
        let t = parse("label,x\nfoo,1\nbar,2\n").unwrap();
        assert_eq!(
            t.numeric(&names(&["x"])).unwrap(),
            vec![vec![1.0], vec![2.0]]
        );
    }

    #[test]
    fn write_then_read_round_trips() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("o.csv");
        write_csv(
            &p,
            &names(&["u", "v"]),
            &[vec![0.1, 1e-300], vec![-2.5, 3.0]],
        )
        .unwrap();
        let t = Table::read(&p).unwrap();
        assert_eq!(
            t.numeric(&names(&["u", "v"])).unwrap(),
            vec![vec![0.1, 1e-300], vec![-2.5, 3.0]]
        );
    }
}

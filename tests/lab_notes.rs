//! Comments say what the code is; measurements and their dates live on the results pages
//! (`docs/results/`). A comment in `src/` or `tests/` that reports a measurement ("measured:
//! 43%", "on the seeds measured (0-9) ...") or carries a date goes stale the day the code or
//! the machine changes, so none is allowed; a link to a dated results page is, and so is an
//! RFC 3339 timestamp written as an example of a format.

use super::common::{root, rust_files};

/// Whether `line` holds a date `YYYY-MM` (a year of this century) that is neither part of a
/// `docs/results/` page's name nor an RFC 3339 timestamp (`...T19:50:00Z`).
fn has_date(line: &str) -> bool {
    let b = line.as_bytes();
    (0..b.len().saturating_sub(6)).any(|i| {
        let digits = |r: std::ops::Range<usize>| r.clone().all(|k| b[k].is_ascii_digit());
        let date = b[i] == b'2'
            && b[i + 1] == b'0'
            && digits(i + 2..i + 4)
            && b[i + 4] == b'-'
            && digits(i + 5..i + 7)
            && (i == 0 || !b[i - 1].is_ascii_digit());
        if !date {
            return false;
        }
        let in_page = line[..i].ends_with("docs/results/") || line[..i].ends_with("results/");
        let timestamp = b.len() > i + 11 && b[i + 10] == b'T' && b[i + 11].is_ascii_digit();
        !(in_page || timestamp)
    })
}

/// Whether `line` reports a measurement: "measured" followed by a number or a colon, or the
/// seeds a measurement was taken on.
fn reports_a_measurement(line: &str) -> bool {
    let l = line.to_lowercase();
    if l.contains("on the seeds measured") || l.contains("measured over seeds") {
        return true;
    }
    l.match_indices("measured").any(|(i, m)| {
        let rest = l[i + m.len()..].trim_start_matches([' ', '(']);
        rest.starts_with(':') || rest.starts_with(|c: char| c.is_ascii_digit())
    })
}

#[test]
fn no_comment_in_src_or_tests_reports_a_measurement_or_a_date() {
    let mut files = Vec::new();
    for dir in ["src", "tests", "benches"] {
        rust_files(&root().join(dir), &mut files);
    }
    let this = root().join("tests/lab_notes.rs");
    let mut found = Vec::new();
    for f in files.iter().filter(|f| **f != this) {
        let text = std::fs::read_to_string(f).unwrap();
        for (n, line) in text.lines().enumerate() {
            let t = line.trim_start();
            if !t.starts_with("//") {
                continue;
            }
            if has_date(t) || reports_a_measurement(t) {
                let rel = f.strip_prefix(root()).unwrap_or(f);
                found.push(format!("{}:{}: {}", rel.display(), n + 1, t));
            }
        }
    }
    assert!(
        found.is_empty(),
        "comments that are lab notes (move the figure to a results page, link it):\n{}",
        found.join("\n")
    );
}

#[test]
fn the_rules_tell_a_lab_note_from_a_comment() {
    let notes = [
        "// Measured: 20 iterations per start stop 43% above".to_string(),
        "/// the held-out error falling (measured 1.94 to 0.2)".to_string(),
        "/// C2 and C3 on seeds 0-9 (measured: worst 3-7 iterations).".to_string(),
        "/// draws: on the seeds measured (0-9) its cut share fell".to_string(),
        // Dates built from parts, so that this file itself carries none.
        format!("// default until {}-{}", 2026, 12),
        format!("// as of {}-12-17 the search", 2026),
    ];
    for note in &notes {
        assert!(
            has_date(note) || reports_a_measurement(note),
            "not caught: {note}"
        );
    }
    let fine = [
        "/// The measured value (None: the study did not measure it).".to_string(),
        "/// Over the seeds both arms measured.".to_string(),
        format!("/// Start time, RFC 3339 UTC (`{}-12-14T19:50:00Z`).", 2026),
        format!("/// (simulated, `docs/results/{}-12-17-compare.md`)", 2026),
        "/// Wilson 1927; Newcombe 1998, Table I".to_string(),
    ];
    for fine in &fine {
        assert!(
            !has_date(fine) && !reports_a_measurement(fine),
            "wrongly caught: {fine}"
        );
    }
}

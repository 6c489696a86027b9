//! Plain-text tables for the terminal (the claims after `run`, `check`'s changes, `compare`),
//! laid out by `comfy-table`: columns two spaces apart, a rule of dashes under the header, no
//! borders, no trailing spaces, never wrapped (the same rows print the same table on any
//! terminal).

use comfy_table::{presets, Table, TableComponent};

/// `header` and `rows` as a table, one line each plus the rule, each line ending in `\n`.
/// Rows shorter than the header leave their last cells empty.
pub fn text_table<S: AsRef<str>>(header: &[S], rows: &[Vec<String>]) -> String {
    let mut t = Table::new();
    t.load_preset(presets::NOTHING);
    t.set_style(TableComponent::HeaderLines, '-');
    t.set_style(TableComponent::MiddleHeaderIntersections, ' ');
    t.set_style(TableComponent::VerticalLines, ' ');
    t.set_header(header.iter().map(|h| h.as_ref().to_string()));
    for r in rows {
        t.add_row(r.clone());
    }
    for c in t.column_iter_mut() {
        c.set_padding((0, 1));
    }
    let mut s = t.trim_fmt();
    s.push('\n');
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_align_two_spaces_apart() {
        let t = text_table(
            &["id", "what"],
            &[
                vec!["C1".into(), "ä wide".into()],
                vec!["C22".into(), "x".into()],
            ],
        );
        assert_eq!(t, "id   what\n---- -------\nC1   ä wide\nC22  x\n");
    }
}

//! Markdown helpers: table rows.

/// A table row; `|` in cells is escaped.
pub(super) fn row(cells: &[String]) -> String {
    format!(
        "| {} |\n",
        cells
            .iter()
            .map(|c| c.replace('|', "\\|"))
            .collect::<Vec<_>>()
            .join(" | ")
    )
}

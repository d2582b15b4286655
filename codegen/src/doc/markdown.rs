//! Markdown helpers: LaTeX of a symbolic expression and table rows.

use symbolica::atom::Atom;

use crate::latex::latex;
use crate::symbolic::Bridge;

/// The LaTeX of atom `a`.
pub(super) fn tex(br: &Bridge, a: &Atom) -> String {
    latex(&br.expr(a))
}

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

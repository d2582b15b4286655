//! `[scalars]` (docs/spec.md 4.16): every scalar output.

use std::fmt::Write;

use super::Sections;
use crate::latex::latex;

/// Every scalar output: unit, doc and expression.
pub(super) fn scalars(d: &mut String, s: &Sections) {
    let m = s.m;
    for s in &m.scalars {
        let _ = writeln!(
            d,
            "- scalar **{}** [{}]{}: ${}$",
            s.name,
            s.unit,
            if s.doc.is_empty() {
                String::new()
            } else {
                format!(" ({})", s.doc)
            },
            latex(&s.expr)
        );
    }
}

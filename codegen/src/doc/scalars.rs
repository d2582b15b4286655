//! `[scalars]` (docs/spec.md 4.16): every scalar output.

use std::fmt::Write;

use super::Sections;

/// Every scalar output: unit, doc and expression.
pub(super) fn scalars(d: &mut String, s: &Sections) {
    let (m, eq, r) = (s.m, s.eq, &s.r);
    for (k, s) in m.scalars.iter().enumerate() {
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
            r.tex(&format!("scalar {}", s.name), &eq.scalars[k])
        );
    }
}

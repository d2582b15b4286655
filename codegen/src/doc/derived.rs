//! `[derived]` (docs/spec.md 4.4): the table of derived parameters.

use std::fmt::Write;

use crate::latex::{latex, symbol};

use super::Sections;
use super::markdown::row;

/// The table of derived parameters: name, definition, unit and description.
pub(super) fn derived(d: &mut String, s: &Sections) {
    let m = s.m;
    if !m.derived.is_empty() {
        let _ = writeln!(d, "\n## Derived parameters\n");
        d.push_str(&row(&[
            "name".into(),
            "definition".into(),
            "unit".into(),
            "description".into(),
        ]));
        d.push_str("|---|---|---|---|\n");
        for p in &m.derived {
            d.push_str(&row(&[
                format!("${}$", symbol(&p.name)),
                format!("${}$", latex(&p.expr)),
                p.unit.clone(),
                p.doc.clone(),
            ]));
        }
    }
}

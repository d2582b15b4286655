//! `[parameters]` (docs/spec.md 4.3): the parameter table.

use std::fmt::Write;

use super::Sections;
use super::markdown::row;

/// The table of parameters: name, default, unit and description.
pub(super) fn parameters(d: &mut String, s: &Sections) {
    let m = s.m;
    let _ = writeln!(d, "## Parameters\n");
    d.push_str(&row(&[
        "name".into(),
        "default".into(),
        "unit".into(),
        "description".into(),
    ]));
    d.push_str("|---|---|---|---|\n");
    for p in &m.params {
        d.push_str(&row(&[
            format!("`{}`", p.name),
            format!("{}", p.default),
            p.unit.clone(),
            p.doc.clone(),
        ]));
    }
}

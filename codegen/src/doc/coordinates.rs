//! `[coordinates]` (docs/spec.md 4.5): the coordinate vector.

use std::fmt::Write;

use super::Sections;
use crate::latex::symbol;

/// The coordinate vector $q$ and every coordinate's unit and doc.
pub(super) fn coordinates(d: &mut String, s: &Sections) {
    let (m, q) = (s.m, &s.q);
    let _ = writeln!(d, "\n## Coordinates\n");
    let _ = writeln!(d, "$$q = \\left({}\\right)^T$$\n", q.join(",\\ "));
    for c in &m.coords {
        let _ = writeln!(d, "- ${}$ [{}]: {}", symbol(&c.name), c.unit, c.doc);
    }
}

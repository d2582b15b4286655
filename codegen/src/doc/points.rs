//! `[points]` (docs/spec.md 4.15): the position of every point.

use std::fmt::Write;

use super::Sections;
use super::markdown::tex;

/// The `## Outputs` heading and every point's position $(X, Y)$.
pub(super) fn points(d: &mut String, s: &Sections) {
    let (m, eq, br) = (s.m, s.eq, s.br);
    let _ = writeln!(d, "## Outputs\n");
    for (pi, p) in m.points.iter().enumerate() {
        let pe = &eq.points[pi];
        let _ = writeln!(
            d,
            "- point **{}**{}: $X = {}$, $Y = {}$",
            p.name,
            if p.doc.is_empty() {
                String::new()
            } else {
                format!(" ({})", p.doc)
            },
            tex(br, &pe.value[0]),
            tex(br, &pe.value[1])
        );
    }
}

//! `[points]` (docs/spec.md 4.15): the position of every point.

use std::fmt::Write;

use super::Sections;

/// The `## Outputs` heading and every point's position $(X, Y)$.
pub(super) fn points(d: &mut String, s: &Sections) {
    let (m, eq, r) = (s.m, s.eq, &s.r);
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
            r.tex(&format!("point {} X", p.name), &pe.value[0]),
            r.tex(&format!("point {} Y", p.name), &pe.value[1])
        );
    }
}

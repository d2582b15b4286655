//! `[bodies]` (docs/spec.md 4.10): masses, inertias and positions.

use std::fmt::Write;

use crate::latex::latex;

use super::Sections;

/// Every body: mass, inertia and position $(X, Y)$ in the slope frame.
pub(super) fn bodies(d: &mut String, s: &Sections) {
    let (m, br, r) = (s.m, s.br, &s.r);
    let _ = writeln!(
        d,
        "\n## Bodies (positions in the slope frame, $x$ downhill along the slope)\n"
    );
    for b in &m.bodies {
        let _ = writeln!(
            d,
            "- **{}** (mass ${}${}): ",
            b.name,
            latex(&b.mass),
            b.inertia
                .as_ref()
                .map(|i| format!(", inertia ${}$", latex(i)))
                .unwrap_or_default()
        );
        let what = |axis: &str| format!("body {} {axis}", b.name);
        let _ = writeln!(d, "  $$X = {}$$", r.tex(&what("X"), &br.atom(&b.x)));
        let _ = writeln!(d, "  $$Y = {}$$", r.tex(&what("Y"), &br.atom(&b.y)));
    }
}

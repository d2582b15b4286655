//! `[constraints]` (docs/spec.md 4.14): $g$, $G = \partial g/\partial q$ and $\dot G \dot q$.

use std::fmt::Write;

use super::Sections;

/// Every constraint's rows, their Jacobian and velocity-product term (thesis 5.20–5.24).
pub(super) fn constraints(d: &mut String, s: &Sections) {
    let (m, eq, q, rd) = (s.m, s.eq, &s.q, &s.r);
    if !m.constraints.is_empty() {
        let _ = writeln!(d, "## Holonomic constraints\n");
        let _ = writeln!(
            d,
            "Each constraint $g(q)$ is held at its value when it becomes active; $G = \\partial g/\\partial q$ and the velocity-product term $\\dot G \\dot q$ enter the multiplier solve (thesis 5.20–5.24).\n"
        );
        for (ci, c) in m.constraints.iter().enumerate() {
            let ce = &eq.constraints[ci];
            let _ = writeln!(d, "### `{}`\n", c.name);
            if !c.doc.is_empty() {
                let _ = writeln!(d, "{}\n", c.doc);
            }
            for (r, v) in ce.value.iter().enumerate() {
                let what = format!("constraint {} row {}", c.name, r + 1);
                let _ = writeln!(d, "$$g_{{{}}} = {}$$", r + 1, rd.tex(&what, v));
                for (k, j) in ce.jac[r].iter().enumerate() {
                    if !j.is_zero() {
                        let _ = writeln!(
                            d,
                            "$$\\partial g_{{{}}}/\\partial {} = {}$$",
                            r + 1,
                            q[k],
                            rd.tex(&format!("{what} ∂/∂{}", m.coords[k].name), j)
                        );
                    }
                }
                let _ = writeln!(
                    d,
                    "$$(\\dot G \\dot q)_{{{}}} = {}$$",
                    r + 1,
                    rd.tex(&format!("{what} Ġq̇"), &ce.bias[r])
                );
            }
            d.push('\n');
        }
    }
}

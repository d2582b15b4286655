//! `[[modes]]` and `[[modes.guards]]` (docs/spec.md 4.17).

use std::fmt::Write;

use crate::resolve::{Action, Direction};

use super::Sections;

/// Every mode: free and locked coordinates, constraints, $h_f$ (thesis 3.18, 5.23–5.24) and
/// its guards.
pub(super) fn modes(d: &mut String, s: &Sections) {
    let (m, eq, br, q, r) = (s.m, s.eq, s.br, &s.q, &s.r);
    let _ = writeln!(d, "\n## Modes\n");
    let _ = writeln!(
        d,
        "In each mode the locked coordinates are held fixed with zero velocity and the free ones obey \
         $M_{{ff}} \\ddot q_f + h_f = G_f^T \\lambda$, $G_f \\ddot q_f = -\\dot G \\dot q$ (thesis 3.18, 5.23–5.24), \
         with $h = N \\dot q + V'$.\n"
    );
    for (mi, md) in m.modes.iter().enumerate() {
        let me = &eq.modes[mi];
        let free: Vec<String> = me.free.iter().map(|&i| format!("${}$", q[i])).collect();
        let locked: Vec<String> = md.locked.iter().map(|&i| format!("${}$", q[i])).collect();
        let _ = writeln!(d, "### Mode `{}`\n", md.name);
        if !md.doc.is_empty() {
            let _ = writeln!(d, "{}\n", md.doc);
        }
        let _ = writeln!(
            d,
            "Free: {}. Locked: {}. Constraints: {}.\n",
            free.join(", "),
            if locked.is_empty() {
                "none".into()
            } else {
                locked.join(", ")
            },
            if md.constraints.is_empty() {
                "none".to_string()
            } else {
                md.constraints
                    .iter()
                    .map(|&c| format!("`{}`", m.constraints[c].name))
                    .collect::<Vec<_>>()
                    .join(", ")
            }
        );
        for (k, &i) in me.free.iter().enumerate() {
            let _ = writeln!(
                d,
                "$$h_{{{}}} = {}$$",
                q[i],
                r.tex(
                    &format!("mode {} h[{}]", md.name, m.coords[i].name),
                    &me.h[k]
                )
            );
        }
        let _ = writeln!(d, "\nGuards:\n");
        for g in &md.guards {
            let dir = match g.direction {
                Direction::Rising => "rising",
                Direction::Falling => "falling",
                Direction::Either => "either way",
            };
            let what = match &g.action {
                Action::Transition { next, reset } => format!(
                    "→ mode `{}`{}",
                    m.modes[*next].name,
                    reset
                        .map(|r| format!(" via reset `{}`", m.resets[r].name))
                        .unwrap_or_default()
                ),
                Action::Fail { message } => format!("**fails**: {message}"),
            };
            let conds: Vec<String> = g
                .conditions
                .iter()
                .map(|c| {
                    let what = format!("guard {} condition", g.name);
                    format!("${} > 0$", r.tex(&what, &br.atom(c)))
                })
                .collect();
            let _ = writeln!(
                d,
                "- `{}`: ${}$ crosses zero ({dir}){}; {what}",
                g.name,
                r.tex(&format!("guard {}", g.name), &br.atom(&g.function)),
                if conds.is_empty() {
                    String::new()
                } else {
                    format!(" while {}", conds.join(" and "))
                }
            );
        }
        d.push('\n');
    }
}

//! `[resets.NAME]` (docs/spec.md 4.18): impact laws and assignments.

use std::fmt::Write;

use super::Sections;
use crate::impact::impact_matrices;
use crate::resolve::ImpactLaw;

/// Every reset: its impact law (thesis 3.28–3.29), contact, leg swap and assignments.
pub(super) fn resets(d: &mut String, s: &Sections) {
    let (m, q) = (s.m, &s.q);
    if !m.resets.is_empty() {
        let _ = writeln!(d, "## Resets\n");
        for (ri, r) in m.resets.iter().enumerate() {
            let law = match &r.law {
                ImpactLaw::None => "no impact (velocities carried over)".to_string(),
                ImpactLaw::Plastic => "plastic impact, solved after the relabelling: impulses act only on the next mode's locked coordinates and contact constraints, so the generalized momentum of every free coordinate is conserved — for a walker, the angular momentum about the new contact and that of the trailing leg about the hip (thesis 3.28–3.29)".to_string(),
                ImpactLaw::EnergyConserving { push_off } => format!(
                    "energy-conserving collision: plastic impulses at the new contact plus a push-off impulse along ${}$ sized so that $K^+ = K^-$",
                    q[*push_off]
                ),
            };
            let _ = writeln!(
                d,
                "### `{}`\n\n{}{}\n",
                r.name,
                if r.doc.is_empty() {
                    String::new()
                } else {
                    format!("{}\n\n", r.doc)
                },
                law
            );
            if !r.contact.is_empty() {
                let _ = writeln!(
                    d,
                    "Impulse carried by: {}.",
                    r.contact
                        .iter()
                        .map(|&c| format!("`{}`", m.constraints[c].name))
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
            if r.swap_legs {
                let _ = writeln!(d, "The legs exchange roles after the impact.");
            }
            for (what, e) in &r.text {
                let _ = writeln!(d, "- {what} := `{e}`");
            }
            d.push('\n');
            impact(d, s, ri);
        }
    }
}

/// The matrices $Q^-$, $Q^+$ of $\dot q^+ = (Q^+)^{-1} Q^- \dot q^-$ (thesis 3.34) of reset `ri`
/// for every transition through it, where the reset has that form ([`crate::impact`]).
fn impact(d: &mut String, s: &Sections, ri: usize) {
    let (m, q, r) = (s.m, &s.q, &s.r);
    let Some(all) = impact_matrices(m, s.eq, s.br, ri) else {
        return;
    };
    let name = &m.resets[ri].name;
    for im in all {
        let vel = |set: &[usize], sign: &str| {
            set.iter()
                .map(|&i| format!("\\dot{{{}}}^{{{sign}}}", q[i]))
                .collect::<Vec<_>>()
                .join(",\\ ")
        };
        let _ = writeln!(
            d,
            "From mode `{}` to mode `{}`, in the form of thesis 3.34: $\\left({}\\right)^T = (Q^+)^{{-1}} Q^- \\left({}\\right)^T$, \
             with $Q^+ = M_{{FF}}(q^+)$ and $Q^- = \\left(M(q^+)\\, \\partial q^+/\\partial q^-\\right)_{{FP}}$ (rows: the conserved momenta of the free coordinates $F$ after the impact; \
             columns: the free velocities $P$ before it; $q^+$ is the relabelled configuration{}), \
             as functions of the pre-impact configuration. Zero entries omitted.\n",
            m.modes[im.before].name,
            m.modes[im.after].name,
            vel(&im.free_after, "+"),
            vel(&im.free_before, "-"),
            if m.resets[ri].swap_legs {
                ", the legs' parameters exchanged"
            } else {
                ""
            }
        );
        for (label, mat, cols) in [
            ("-", &im.q_minus, &im.free_before),
            ("+", &im.q_plus, &im.free_after),
        ] {
            for (a, &i) in im.free_after.iter().enumerate() {
                for (b, &j) in cols.iter().enumerate() {
                    let what = format!("reset {name} Q{label}[{a},{b}]");
                    let simplified = r.simplified(&what, &mat[a][b]);
                    if !simplified.is_zero() {
                        let _ = writeln!(
                            d,
                            "$$Q^{{{label}}}_{{{},{}}} = {}$$",
                            q[i],
                            q[j],
                            r.render(&what, &simplified)
                        );
                    }
                }
            }
        }
        d.push('\n');
    }
}

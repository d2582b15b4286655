//! `[resets.NAME]` (docs/spec.md 4.18): impact laws and assignments.

use std::fmt::Write;

use super::Sections;
use crate::resolve::ImpactLaw;

/// Every reset: its impact law (thesis 3.28–3.29), contact, leg swap and assignments.
pub(super) fn resets(d: &mut String, s: &Sections) {
    let (m, q) = (s.m, &s.q);
    if !m.resets.is_empty() {
        let _ = writeln!(d, "## Resets\n");
        for r in &m.resets {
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
        }
    }
}

//! `[resets.NAME]` (docs/spec.md 4.18): impact laws and assignments.

use std::fmt::Write;

use symbolica::atom::Atom;

use super::Sections;
use crate::impact::{ImpactMatrices, impact_matrices};
use crate::resolve::ImpactLaw;

/// Terms of a transition's expanded `Q⁻` and `Q⁺` entries (together) above which the document
/// prints the matrices as the product they are, `(M(q⁺) ∂q⁺/∂q⁻)`, with the relabelling's
/// Jacobian simplified, instead of simplifying every entry: in relative link angles the
/// relabelled first angle is a sum of every link's, and the simplified entries of a
/// multi-segment walker would take most of its derivation (and be too long to read). The
/// bundled walkers' matrices have a few hundred terms.
pub const IMPACT_TERMS: usize = 2000;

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
    let (m, q) = (s.m, &s.q);
    let Some(all) = impact_matrices(m, s.eq, s.br, ri) else {
        return;
    };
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
        if im.expanded_terms_exceed(IMPACT_TERMS) {
            as_product(d, s, ri, &im);
        } else {
            entries(d, s, ri, &im);
        }
        d.push('\n');
    }
}

/// Every nonzero entry of `Q⁻` and `Q⁺`, simplified.
fn entries(d: &mut String, s: &Sections, ri: usize, im: &ImpactMatrices) {
    let q = &s.q;
    let name = &s.m.resets[ri].name;
    for (label, mat, cols) in [
        ("-", &im.q_minus, &im.free_before),
        ("+", &im.q_plus, &im.free_after),
    ] {
        for (a, &i) in im.free_after.iter().enumerate() {
            for (b, &j) in cols.iter().enumerate() {
                let what = format!("reset {name} Q{label}[{a},{b}]");
                let lhs = format!("Q^{{{label}}}_{{{},{}}}", q[i], q[j]);
                display_nonzero(d, s, &what, &lhs, &mat[a][b]);
            }
        }
    }
}

/// `Q⁻` and `Q⁺` as products of what the document prints elsewhere: the mass matrix (section
/// "Equations of motion") at the relabelled configuration (the map above), and the nonzero
/// entries of the relabelling's Jacobian ∂q⁺/∂q⁻ in the columns `P`, simplified.
fn as_product(d: &mut String, s: &Sections, ri: usize, im: &ImpactMatrices) {
    let (m, q) = (s.m, &s.q);
    let reset = &m.resets[ri];
    let n = m.nq();
    let _ = writeln!(
        d,
        "Expanded, the entries of $Q^-$ and $Q^+$ have more than {IMPACT_TERMS} terms together, \
         more than this document simplifies, so they are given as the products they are: \
         $Q^+_{{ij}} = M_{{ij}}(q^+)$ for $i, j \\in F$ and \
         $Q^-_{{ij}} = \\sum_k M_{{ik}}(q^+)\\, \\partial q^+_k/\\partial q^-_j$ for $i \\in F$, \
         $j \\in P$, with $M$ the mass matrix above evaluated at $q^+$ (the map above{}). \
         The nonzero entries of $\\partial q^+/\\partial q^-$ in the columns $P$:\n",
        if reset.swap_legs {
            ", the legs' parameters exchanged"
        } else {
            ""
        }
    );
    let Some(jac) = s.eq.resets[ri].map_jac.as_ref() else {
        return;
    };
    for k in 0..n {
        for &p in &im.free_before {
            let what = format!(
                "reset {} d{}+/d{}-",
                reset.name, m.coords[k].name, m.coords[p].name
            );
            let lhs = format!(
                "\\frac{{\\partial {}^{{+}}}}{{\\partial {}^{{-}}}}",
                q[k], q[p]
            );
            display_nonzero(d, s, &what, &lhs, &jac[k * n + p]);
        }
    }
}

/// `$$lhs = a$$` with `a` simplified (checked, recorded under `what`), unless it is zero.
fn display_nonzero(d: &mut String, s: &Sections, what: &str, lhs: &str, a: &Atom) {
    let simplified = s.r.simplified(what, a);
    if !simplified.is_zero() {
        let _ = writeln!(d, "$${lhs} = {}$$", s.r.render(what, &simplified));
    }
}

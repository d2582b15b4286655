//! The plastic impact in the form of thesis 3.34, `q̇⁺ = (Q⁺)⁻¹ Q⁻ q̇⁻`, where a reset has it.
//!
//! The runtime relabels first (`q⁺ = map(q⁻)`, velocities through `∂map/∂q`, the legs swap)
//! and then conserves the generalized momentum of every free coordinate `F` of the next mode
//! (its locked coordinates take the impulse). With `P` the free coordinates of the mode before
//! (its locked velocities are zero):
//!
//! ```text
//! M_FF(q⁺) q̇⁺_F = (M(q⁺) ∂map/∂q)_{F,P} q̇⁻_P,   i.e.   Q⁺ = M_FF(q⁺),  Q⁻ = (M(q⁺) ∂map/∂q)_{F,P}
//! ```
//!
//! where `M(q⁺)` is the mass matrix at `map(q⁻)` with every role-bound parameter of one leg
//! exchanged for the other's when the legs swap (`R_1 ↔ R_2`, and the derived parameters that
//! are each other's image, `m_1 = m_H/μ_1 ↔ m_2 = m_H/μ_2`). Both are functions of the
//! pre-impact configuration. For a walker the `θ₁` row is (minus) the angular momentum about
//! the new contact and the `θ₂` row that of the trailing leg about the hip (thesis 3.28–3.29).
//! A reset has this form when its law is plastic, it has a `map`, no `set` and no `contact`
//! constraints (impulses through constraints need the multiplier solve instead).

use symbolica::atom::{Atom, AtomCore, AtomView};
use symbolica::symbol;

use crate::derive::Equations;
use crate::expr::Expr;
use crate::resolve::{Action, ImpactLaw, Model};
use crate::simplify::canonical;
use crate::symbolic::Bridge;

/// `Q⁻` (rows `F`, columns `P`) and `Q⁺` (rows and columns `F`) of one reset between two modes.
pub struct ImpactMatrices {
    /// The mode before the impact and the next mode.
    pub before: usize,
    pub after: usize,
    pub free_before: Vec<usize>,
    pub free_after: Vec<usize>,
    pub q_minus: Vec<Vec<Atom>>,
    pub q_plus: Vec<Vec<Atom>>,
}

impl ImpactMatrices {
    /// Whether the expanded entries of `Q⁻` and `Q⁺` add up to more than `limit` terms (the
    /// entries after the one that crosses it are not expanded).
    pub fn expanded_terms_exceed(&self, limit: usize) -> bool {
        let mut total = 0;
        for a in self.q_minus.iter().chain(&self.q_plus).flatten() {
            total += match a.expand().as_view() {
                AtomView::Add(sum) => sum.iter().count(),
                _ => 1,
            };
            if total > limit {
                return true;
            }
        }
        false
    }
}

/// The matrices of reset `r` for every transition through it (`None` when the reset is not of
/// the form of thesis 3.34, or a role-bound derived parameter has no image under the swap).
pub fn impact_matrices(
    m: &Model,
    eq: &Equations,
    br: &Bridge,
    r: usize,
) -> Option<Vec<ImpactMatrices>> {
    let reset = &m.resets[r];
    let re = &eq.resets[r];
    if reset.law != ImpactLaw::Plastic || re.set.is_some() || !reset.contact.is_empty() {
        return None;
    }
    let (map, jac) = (re.map.as_ref()?, re.map_jac.as_ref()?);
    let swap = if reset.swap_legs {
        leg_swap(m, br)?
    } else {
        Vec::new()
    };
    let n = m.nq();
    let coords: Vec<(Atom, Atom)> = (0..n)
        .map(|i| (Atom::var(br.coord(i)), map[i].clone()))
        .collect();
    // M(q⁺) with the parameters of the legs' new roles.
    let after_impact = |a: &Atom| substitute(&substitute(a, &swap), &coords);
    let mass_after: Vec<Vec<Atom>> = eq
        .mass
        .iter()
        .map(|row| row.iter().map(after_impact).collect())
        .collect();
    let mut out = Vec::new();
    for (before, md) in m.modes.iter().enumerate() {
        for g in &md.guards {
            let Action::Transition {
                next,
                reset: Some(gr),
            } = g.action
            else {
                continue;
            };
            if gr != r
                || out
                    .iter()
                    .any(|x: &ImpactMatrices| x.before == before && x.after == next)
            {
                continue;
            }
            let free_before = md.free(n);
            let free_after = m.modes[next].free(n);
            let q_plus = free_after
                .iter()
                .map(|&i| {
                    free_after
                        .iter()
                        .map(|&j| mass_after[i][j].clone())
                        .collect()
                })
                .collect();
            let q_minus = free_after
                .iter()
                .map(|&i| {
                    free_before
                        .iter()
                        .map(|&p| {
                            (0..n)
                                .fold(Atom::num(0), |s, k| s + &mass_after[i][k] * &jac[k * n + p])
                        })
                        .collect()
                })
                .collect();
            out.push(ImpactMatrices {
                before,
                after: next,
                free_before,
                free_after,
                q_minus,
                q_plus,
            });
        }
    }
    Some(out)
}

/// Simultaneous substitution `from → to` (through fresh symbols, so that a `to` containing a
/// later `from` is not substituted again).
fn substitute(a: &Atom, pairs: &[(Atom, Atom)]) -> Atom {
    let temps: Vec<Atom> = (0..pairs.len())
        .map(|k| Atom::var(symbol!(format!("gaitlab_impact::t{k}"))))
        .collect();
    let mut cur = a.clone();
    for ((from, _), t) in pairs.iter().zip(&temps) {
        cur = cur.replace(from.clone()).with(t.clone());
    }
    for ((_, to), t) in pairs.iter().zip(&temps) {
        cur = cur.replace(t.clone()).with(to.clone());
    }
    cur
}

/// The exchange of the legs' roles on the parameters: every role-bound parameter with its
/// other-role twin, and every derived parameter with the one whose definition is its image
/// (compared symbolically, in declaration order so that earlier images are known). `None` if a
/// derived parameter that changes under the exchange has no image.
fn leg_swap(m: &Model, br: &Bridge) -> Option<Vec<(Atom, Atom)>> {
    let sym = |name: &str| br.atom(&Expr::sym(name));
    let mut pairs: Vec<(Atom, Atom)> = Vec::new();
    for p in &m.role_params {
        let twin = m
            .role_params
            .iter()
            .find(|t| t.base == p.base && t.role != p.role)?;
        pairs.push((sym(&p.name), sym(&twin.name)));
    }
    for d in &m.derived {
        let def = br.atom(&d.expr);
        let image = substitute(&def, &pairs);
        if canonical(&(&image - &def)).is_zero() {
            continue;
        }
        let twin = m
            .derived
            .iter()
            .find(|t| canonical(&(&br.atom(&t.expr) - &image)).is_zero())?;
        pairs.push((sym(&d.name), sym(&twin.name)));
    }
    Some(pairs)
}

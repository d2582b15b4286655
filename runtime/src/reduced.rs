//! Floquet multipliers of the reduced step map: the multipliers that are zero (or one) by the
//! structure of the walker, not by its dynamics, are removed and said why.
//!
//! The step map P^k acts on the start mode's free state x ∈ ℝⁿ, but its image is smaller:
//!
//! * every state after an event lies in the range of that event's linearised map
//!   `A = ∂R/∂y (I − f⁻∇hᵀ/(∇h·f⁻))` ([`event_map_rank`]): the guard surface has one dimension
//!   less than the mode's state space (the *guard*), a mode of fewer free coordinates holds the
//!   others locked (*locked*), and a reset may map onto fewer dimensions still (*reset*: impulses
//!   that hold contact constraints through the impact, momenta that vanish, as for the point
//!   feet of the simplest walker);
//! * so rank D(P^k) ≤ r = min over the orbit's events of rank A, and D(P^k) has at least n − r
//!   zero multipliers. They are the n − r of smallest modulus.
//!
//! For conservative walkers the energy level set is invariant, so D(P^k) has the multiplier 1
//! along it (*energy*); [`crate::gait::floquet`] already restricts the map to the level set's
//! tangent space, where the n − r structural zeros remain (the image lies in the level set too).

use nalgebra::Complex;

use crate::error::SimError;
use crate::gait::{FixedPoint, period_map, target_energy};
use crate::hybrid::{EventRecord, SimOptions};
use crate::model::Model;
use crate::variational::event_map_rank;
use crate::walker::Walker;

/// Why a multiplier was removed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Reason {
    /// The trivial multiplier 1 along the energy of a conservative walker.
    Energy,
    /// A mode of the orbit locks coordinates that are free at the section.
    Locked,
    /// The orbit's states at a guard lie on its surface, one dimension less.
    Guard,
    /// A reset maps the guard surface onto fewer dimensions than it has.
    Reset,
}

/// A removed multiplier: its computed value, why it is structural, and where.
#[derive(Clone, Debug, PartialEq)]
pub struct Removed {
    pub multiplier: (f64, f64),
    pub reason: Reason,
    /// In words: the mode, guard or reset responsible.
    pub detail: String,
}

/// The multipliers of the reduced map and those removed.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Reduced {
    /// By decreasing modulus, as [`crate::gait::floquet`] orders them.
    pub multipliers: Vec<(f64, f64)>,
    pub removed: Vec<Removed>,
}

/// The reduced multipliers of the gait `fp` whose multipliers (from [`crate::gait::floquet`],
/// by decreasing modulus) are `multipliers`: the structural zeros (module doc) and, for
/// conservative walkers, the energy's multiplier 1 (its value: the eigenvalue of the full
/// monodromy nearest 1) are removed.
pub fn reduced_multipliers<M: Model>(
    walker: &Walker<M>,
    fp: &FixedPoint,
    multipliers: &[(f64, f64)],
    opts: &SimOptions,
) -> Result<Reduced, SimError> {
    let (_, _, events) = period_map(walker, &fp.point, fp.steps, opts, false)?;
    let mut removed = Vec::new();
    if target_energy(walker).is_some() {
        removed.push(Removed {
            multiplier: nearest_eigenvalue(fp, 1.0),
            reason: Reason::Energy,
            detail: "the energy level set is invariant (conservative walker)".into(),
        });
    }
    let zeros = structural_zeros(walker, &events, fp.point.x.len())?;
    let keep = multipliers.len().saturating_sub(zeros.len());
    for (m, (reason, detail)) in multipliers[keep..].iter().zip(zeros) {
        removed.push(Removed {
            multiplier: *m,
            reason,
            detail,
        });
    }
    Ok(Reduced {
        multipliers: multipliers[..keep].to_vec(),
        removed,
    })
}

/// The structural zero multipliers of a step map on `n` section coordinates whose orbit has
/// the events `events`, each with its reason: at the event of lowest [`event_map_rank`] r (the
/// section's own event where several tie), n − r zeros — first those of a mode with fewer
/// state dimensions than the section (locked), then one for the guard surface, then the rest
/// for the reset.
pub fn structural_zeros<M: Model>(
    walker: &Walker<M>,
    events: &[EventRecord],
    n: usize,
) -> Result<Vec<(Reason, String)>, SimError> {
    let info = walker.info;
    let section = info.gait.map(|g| g.section);
    let mut lowest: Option<(usize, &EventRecord)> = None;
    for e in events {
        let r = event_map_rank(walker, e)?;
        let is_section = Some((e.mode, e.guard)) == section;
        if lowest.is_none_or(|(lr, _)| r < lr || (r == lr && is_section)) {
            lowest = Some((r, e));
        }
    }
    let Some((rank, e)) = lowest else {
        return Ok(Vec::new());
    };
    let md = &info.modes[e.mode];
    let guard = &md.guards[e.guard];
    let dim_pre = 2 * md.free.len();
    let total = n.saturating_sub(rank);
    let locked = n.saturating_sub(dim_pre).min(total);
    let on_guard = usize::from(total > locked);
    let mut out = Vec::with_capacity(total);
    let locked_why = format!(
        "mode `{}` has {} state dimensions, the section {n}",
        md.name, dim_pre
    );
    out.extend(std::iter::repeat_n((Reason::Locked, locked_why), locked));
    if on_guard == 1 {
        out.push((
            Reason::Guard,
            format!(
                "the states at `{}.{}` lie on its surface",
                md.name, guard.name
            ),
        ));
    }
    let reset_why = format!(
        "the reset at `{}.{}` maps its surface onto {rank} dimensions",
        md.name, guard.name
    );
    out.extend(std::iter::repeat_n(
        (Reason::Reset, reset_why),
        total - locked - on_guard,
    ));
    Ok(out)
}

/// The eigenvalue of the gait's full monodromy nearest `target`.
fn nearest_eigenvalue(fp: &FixedPoint, target: f64) -> (f64, f64) {
    fp.monodromy
        .complex_eigenvalues()
        .iter()
        .min_by(|a, b| {
            (*a - Complex::new(target, 0.0))
                .norm()
                .total_cmp(&(*b - Complex::new(target, 0.0)).norm())
        })
        .map_or((f64::NAN, f64::NAN), |c| (c.re, c.im))
}

/// Relative threshold of printed multipliers: a real or imaginary part smaller than this times
/// the largest modulus of the gait's multipliers is printed as 0 (JSON keeps every digit).
pub const PRINT_ZERO: f64 = 1e-8;

/// `v` as printed: 0 where `|v| < PRINT_ZERO · scale`.
pub fn shown(v: f64, scale: f64) -> f64 {
    if v.abs() < PRINT_ZERO * scale { 0.0 } else { v }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gait::{NewtonOptions, find_fixed_point, floquet};
    use crate::testing::{self, ALPHA, section_point as point, wheel};

    /// The rimless wheel's step map on (θ, θ̇) has the multipliers 0 and η² ([`crate::testing`],
    /// Coleman et al. 1997): the section's position θ⁺ = −α is fixed (the guard surface is one
    /// position, the reset maps it onto one velocity), so exactly one is removed, as a guard
    /// zero, and η² is kept.
    #[test]
    fn the_rimless_wheel_keeps_eta_squared_and_drops_the_guard_zero() {
        let (w, b) = (testing::walker(), wheel());
        let opts = SimOptions::default();
        let fp = find_fixed_point(
            &w,
            &point(-ALPHA, b.omega_star()),
            1,
            &opts,
            &NewtonOptions::default(),
        )
        .unwrap();
        let m = floquet(&w, &fp);
        let r = reduced_multipliers(&w, &fp, &m, &opts).unwrap();
        assert_eq!(r.removed.len(), 1, "{r:?}");
        assert_eq!(r.removed[0].reason, Reason::Guard);
        assert!(r.removed[0].multiplier.0.abs() < 1e-9);
        assert_eq!(r.multipliers.len(), 1);
        let eta2 = b.eta() * b.eta();
        assert!((r.multipliers[0].0 - eta2).abs() < 1e-8, "{r:?} vs {eta2}");
    }

    #[test]
    fn printed_values_below_the_threshold_are_zero() {
        assert_eq!(shown(4e-27, 1.0), 0.0);
        assert_eq!(shown(1.98e-9, 0.9), 0.0);
        assert_eq!(shown(2e-8, 1.0), 2e-8);
        assert_eq!(shown(-0.5, 1.0), -0.5);
    }
}

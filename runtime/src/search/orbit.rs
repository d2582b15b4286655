//! Orbits of the step map: the minimal period of a fixed point, the section points of its orbit,
//! and whether two fixed points lie on the same orbit (any phase, any leg labelling).

use crate::gait::{FixedPoint, SectionPoint, legs_symmetric, period_map};
use crate::hybrid::SimOptions;
use crate::model::Model;
use crate::walker::Walker;

/// Relative tolerance under which two section states are the same point.
pub const SAME_POINT_TOL: f64 = 1e-6;

/// Whether two section states agree to `tol` (relative to 1 + |b|, componentwise).
pub fn same_state(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(u, v)| (u - v).abs() <= tol * (1.0 + v.abs()))
}

/// Smallest p dividing `fp.steps` with P^p(x) = x (p even when the legs differ, so that the same
/// leg is in stance again).
pub fn minimal_period<M: Model>(walker: &Walker<M>, fp: &FixedPoint, opts: &SimOptions) -> usize {
    let k = fp.steps;
    let symmetric = legs_symmetric(walker);
    for p in 1..k {
        if k % p != 0 || (!symmetric && p % 2 == 1) {
            continue;
        }
        if let Ok((q, _, _)) = period_map(walker, &fp.point, p, opts, false) {
            if same_state(&q.x, &fp.point.x, 1e-7) {
                return p;
            }
        }
    }
    k
}

/// The section points of the orbit through `start`, in step order: `start`, P(start), …,
/// P^(period−1)(start), each with its stance leg.
pub fn orbit_points<M: Model>(
    walker: &Walker<M>,
    start: &SectionPoint,
    period: usize,
    opts: &SimOptions,
) -> Vec<SectionPoint> {
    let mut out = vec![start.clone()];
    let mut p = start.clone();
    for _ in 1..period {
        match period_map(walker, &p, 1, opts, false) {
            Ok((q, _, _)) => {
                out.push(q.clone());
                p = q;
            }
            Err(_) => break,
        }
    }
    out
}

/// Whether the point `x` lies on the orbit `orbit` (with its leg in stance, unless the legs
/// are equal and the labelling does not matter).
pub fn on_orbit(orbit: &[SectionPoint], x: &SectionPoint, symmetric: bool) -> bool {
    on_orbit_within(orbit, x, symmetric, SAME_POINT_TOL)
}

/// [`on_orbit`] to a relative tolerance `tol`.
pub fn on_orbit_within(
    orbit: &[SectionPoint],
    x: &SectionPoint,
    symmetric: bool,
    tol: f64,
) -> bool {
    orbit
        .iter()
        .any(|o| (symmetric || o.legs == x.legs) && same_state(&o.x, &x.x, tol))
}

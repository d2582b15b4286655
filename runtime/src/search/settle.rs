//! Settle runs: simulate from a start until the section points repeat, then refine the gait
//! the walker settled into by Newton on the detected period.

use crate::error::SettleError;
use crate::gait::{
    FixedPoint, NewtonOptions, SectionPoint, detect_period_within, find_fixed_point,
    legs_symmetric, simulate_steps,
};
use crate::hybrid::SimOptions;
use crate::model::Model;
use crate::walker::Walker;

/// Repetition to this relative tolerance over the window ends a run early.
const SETTLED_TOL: f64 = 1e-8;
/// At the end of a run, repetition to this looser tolerance still gives Newton a start.
const NEARLY_SETTLED_TOL: f64 = 1e-4;

/// Within this relative distance of a point of a known stable orbit, a run is taken to settle
/// into that gait (the linearised map contracts there).
const NEAR_KNOWN_TOL: f64 = 1e-3;

/// What a settle run found.
#[derive(Clone, Debug)]
pub enum Settled {
    /// A gait (fixed point of the detected period) after the given number of steps.
    New(FixedPoint, usize),
    /// The run came next to one of the known stable orbit points.
    Known,
}

/// Simulates up to `max_steps` steps from `start`, stopping as soon as the last `window`
/// section points repeat with a period p ≤ `window` (then the gait is refined by Newton on the
/// p-step map from the last point with `start`'s leg in stance), or as soon as the run comes
/// within [`NEAR_KNOWN_TOL`] of a point of `known_stable` (orbit points of stable gaits already
/// found).
pub fn settle<M: Model>(
    walker: &Walker<M>,
    start: &SectionPoint,
    max_steps: usize,
    window: usize,
    known_stable: &[SectionPoint],
    opts: &SimOptions,
) -> Result<Settled, SettleError> {
    let symmetric = legs_symmetric(walker);
    let window = window.max(1);
    let chunk = (2 * window).max(50);
    let mut points = vec![start.clone()];
    let mut period = None;
    while points.len() - 1 < max_steps {
        let n = chunk.min(max_steps - (points.len() - 1));
        let run = simulate_steps(walker, points.last().unwrap(), n, opts)?;
        points.extend(run.points.into_iter().skip(1));
        let last = points.last().unwrap();
        if crate::search::orbit::on_orbit_within(known_stable, last, symmetric, NEAR_KNOWN_TOL) {
            return Ok(Settled::Known);
        }
        period = detect_period_within(&points, symmetric, SETTLED_TOL, window);
        if period.is_some() {
            break;
        }
    }
    let steps = points.len() - 1;
    let period = period
        .or_else(|| detect_period_within(&points, symmetric, NEARLY_SETTLED_TOL, window))
        .ok_or(SettleError::NoPeriod { window, steps })?;
    let from = points
        .iter()
        .rev()
        .find(|q| q.legs == start.legs)
        .unwrap_or(points.last().unwrap());
    let fp = find_fixed_point(walker, from, period, opts, &NewtonOptions::default())
        .map_err(|source| SettleError::Newton { period, source })?;
    Ok(Settled::New(fp, steps))
}

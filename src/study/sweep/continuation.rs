//! Continuation sweeps: the gait followed along the parameter grid, around folds and onto
//! doubled branches.

use gaitlab_runtime::error::GaitError;
use gaitlab_runtime::gait::legs_symmetric;
use gaitlab_runtime::model::Model;
use gaitlab_runtime::walker::Walker;

use crate::app::{self, AppError, Gait, WalkOptions};
use crate::study::arclength::Continued;

/// Follows the gait of the spec's guess over all grid values (sequential; deterministic, and
/// computed in full by every shard so that branch numbers agree): the main branch starts at the
/// grid value closest to the spec's default of the varied parameter (where the gait is easiest
/// to find) and is followed both ways with [`gaitlab_runtime::continuation::continuation`].
/// Where that value has no gait the start is sought along the grid ([`starting_gait`]).
pub fn continuation<M: Model>(
    model: &M,
    base: &[f64],
    pis: &[usize],
    values: &[f64],
    opts: &WalkOptions,
    switch_branches: bool,
) -> Result<Continued, AppError> {
    continuation_until(model, base, pis, values, opts, switch_branches, &|| false)
}

/// [`continuation`], given up early once `stop()` is true (a cancelled study): from then on
/// no walker is built, so the continuation fails at its next grid value with an error saying
/// it was stopped (the caller then reports the cancellation, see [`crate::study::Control`]).
pub fn continuation_until<M: Model>(
    model: &M,
    base: &[f64],
    pis: &[usize],
    values: &[f64],
    opts: &WalkOptions,
    switch_branches: bool,
    stop: &(dyn Fn() -> bool + Sync),
) -> Result<Continued, AppError> {
    let walker_at = |v: f64| -> Result<Walker<M>, GaitError> {
        if stop() {
            return Err(GaitError::NotFound {
                reasons: vec!["the continuation was stopped (the study was cancelled)".into()],
            });
        }
        let mut p = base.to_vec();
        for &i in pis {
            p[i] = v;
        }
        Ok(Walker::new(model.clone(), p)?)
    };
    let default = base[pis[0]];
    let (anchor, w0, g0) = starting_gait(&walker_at, values, default, opts)?;
    // Where the legs differ somewhere on the grid (a per-leg parameter varies, or the base
    // parameters differ), a gait repeats every two steps at least: follow the two-step map
    // (a period-1 orbit at a symmetric point is a fixed point of it too).
    // (Varying both legs' parameters together keeps the legs equal.)
    let per_leg =
        (pis.len() == 1 && model.info().parameters[pis[0]].leg.is_some()) || !legs_symmetric(&w0);
    let start = if per_leg {
        g0.fixed_point.on_even_map()
    } else {
        g0.fixed_point
    };
    Ok(gaitlab_runtime::continuation::continuation(
        &walker_at,
        values,
        anchor,
        start,
        &opts.sim,
        switch_branches,
    )?)
}

/// Grid indices by distance from `default` (nearest first; of two equally near, the lower
/// index first).
pub fn search_order(values: &[f64], default: f64) -> Vec<usize> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| {
        (values[a] - default)
            .abs()
            .total_cmp(&(values[b] - default).abs())
    });
    order
}

/// The gait the continuation starts from: at the grid value nearest `default`, or — where that
/// value has no gait (or is no valid walker) — at the next nearest that has one
/// ([`search_order`]). Returns its grid index, walker and gait; the error of the nearest value
/// when no value has a gait.
fn starting_gait<M: Model>(
    walker_at: &dyn Fn(f64) -> Result<Walker<M>, GaitError>,
    values: &[f64],
    default: f64,
    opts: &WalkOptions,
) -> Result<(usize, Walker<M>, Gait), AppError> {
    let mut first_err: Option<AppError> = None;
    for i in search_order(values, default) {
        let found = walker_at(values[i])
            .map_err(AppError::from)
            .and_then(|w| app::find_gait(&w, opts).map(|g| (w, g)));
        match found {
            Ok((w, g)) => return Ok((i, w, g)),
            Err(e) => {
                first_err.get_or_insert(e);
            }
        }
    }
    Err(first_err.unwrap_or_else(|| GaitError::NotFound { reasons: vec![] }.into()))
}

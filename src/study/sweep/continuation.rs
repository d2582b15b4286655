//! Continuation sweeps: the gait followed along the parameter grid, around folds and onto
//! doubled branches.

use gaitlab_runtime::error::GaitError;
use gaitlab_runtime::gait::legs_symmetric;
use gaitlab_runtime::model::Model;
use gaitlab_runtime::walker::Walker;

use crate::app::{self, AppError, WalkOptions};
use crate::study::arclength::Continued;

/// Follows the gait of the spec's guess over all grid values (sequential; deterministic, and
/// computed in full by every shard so that branch numbers agree): the main branch starts at the
/// grid value closest to the spec's default of the varied parameter (where the gait is easiest
/// to find) and is followed both ways with [`gaitlab_runtime::continuation::continuation`].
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
    let anchor = (0..values.len())
        .min_by(|&a, &b| {
            (values[a] - default)
                .abs()
                .total_cmp(&(values[b] - default).abs())
        })
        .unwrap_or(0);
    let w0 = walker_at(values[anchor])?;
    let g0 = app::find_gait(&w0, opts)?;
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

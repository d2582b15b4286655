//! Gaits reached from the spec's default parameters (where its guess is meant to walk) by
//! continuation along the straight line p(s) = p₀ + s (p₁ − p₀), s ∈ [0, 1], to the requested
//! parameters p₁.

use super::{Catalogue, SearchSettings, Start, guess_point};
use crate::continuation::continuation;
use crate::error::{GaitError, HomotopyError};
use crate::gait::{NewtonOptions, find_fixed_point, target_energy, with_energy};
use crate::model::Model;
use crate::walker::Walker;

/// Grid of the homotopy parameter s (the continuation refines between grid values where it
/// needs to, around folds by pseudo-arclength).
const HOMOTOPY_INTERVALS: usize = 10;
/// At most this many gaits of the defaults are continued.
const MAX_CONTINUED: usize = 4;

/// The walker at p(s); exactly the requested parameters at s = 1.
fn walker_at<M: Model>(w: &Walker<M>, p0: &[f64], s: f64) -> Result<Walker<M>, GaitError> {
    let p: Vec<f64> = if s >= 1.0 {
        w.params.clone()
    } else {
        p0.iter()
            .zip(&w.params)
            .map(|(a, b)| a + s * (b - a))
            .collect()
    };
    Ok(Walker::new(w.model.clone(), p)?)
}

/// Source 3 of [`super`]: every gait found at the defaults, followed to the target.
pub(super) fn from_defaults<M: Model>(
    cat: &mut Catalogue<'_, M>,
    start: &Start,
    settings: &SearchSettings,
) {
    let walker = cat.walker;
    let p0 = walker.info.default_params();
    if p0 == walker.params {
        return;
    }
    let w0 = match Walker::new(walker.model.clone(), p0.clone()) {
        Ok(w) => w,
        Err(e) => return cat.fail("continuation from the default parameters", e),
    };
    let s0 = if start.from_spec {
        guess_point(&w0)
    } else {
        Ok(match target_energy(&w0) {
            Some(e) => with_energy(&w0, &start.point, e).unwrap_or(start.point.clone()),
            None => start.point.clone(),
        })
    };
    let s0 = match s0 {
        Ok(p) => p,
        Err(e) => return cat.fail("the start at the default parameters", e),
    };
    // The gaits at the defaults.
    let mut at_defaults = Catalogue::new(&w0, cat.sim);
    let k0 = at_defaults.k0();
    let what = format!("{} at the default parameters", start.label);
    at_defaults.newton_then_settle(&s0, &what, settings);
    at_defaults.deflate_from(&s0, k0, &what, 2);
    let values: Vec<f64> = (0..=HOMOTOPY_INTERVALS)
        .map(|i| i as f64 / HOMOTOPY_INTERVALS as f64)
        .collect();
    let target_k0 = cat.k0();
    let walker_at = |s: f64| walker_at(walker, &p0, s);
    for g in at_defaults.gaits.iter().take(MAX_CONTINUED) {
        let fp = if target_k0 == 2 {
            g.fixed_point.clone().on_even_map()
        } else {
            g.fixed_point.clone()
        };
        let period0 = g.period;
        match continuation(&walker_at, &values, 0, fp, cat.sim, true) {
            Ok(c) => {
                for (_, fp) in c.gaits.last().cloned().unwrap_or_default() {
                    let by = format!(
                        "continuation from the spec's default parameters (from the period-{period0} gait there), then Newton on the {}-step map",
                        fp.steps
                    );
                    cat.add(fp, by);
                }
            }
            Err(e) => cat.fail(
                &format!("continuation of the period-{period0} gait of the default parameters"),
                e.reason(),
            ),
        }
    }
}

/// [`super::Strategy::Guess`]'s last resort: natural-parameter continuation from the spec's
/// guess at the defaults, Newton at each intermediate parameter set from the previous fixed
/// point, halving the step on failure.
pub(super) fn natural_from_defaults<M: Model>(cat: &mut Catalogue<'_, M>, start: &Start) {
    match natural(cat, start) {
        Ok((fp, steps)) => {
            let by = format!(
                "continuation in {steps} steps from the spec's default parameters, then Newton on the {}-step map",
                fp.steps
            );
            cat.add(fp, by);
        }
        Err(e) => cat.fail("continuation from the default parameters", e),
    }
}

fn natural<M: Model>(
    cat: &Catalogue<'_, M>,
    start: &Start,
) -> Result<(crate::gait::FixedPoint, usize), HomotopyError> {
    let walker = cat.walker;
    let p0 = walker.info.default_params();
    if p0 == walker.params {
        return Err(HomotopyError::AtDefaults);
    }
    let w0 = Walker::new(walker.model.clone(), p0.clone()).map_err(HomotopyError::Defaults)?;
    let nopts = NewtonOptions::default();
    let s0 = if start.from_spec {
        guess_point(&w0).map_err(HomotopyError::Start)?
    } else {
        start.point.clone()
    };
    let k0 = if crate::gait::legs_symmetric(&w0) {
        1
    } else {
        2
    };
    let k = if cat.symmetric && k0 == 1 { 1 } else { 2 };
    // A period-1 gait at the defaults is also a fixed point of the two-step map.
    let mut fp =
        find_fixed_point(&w0, &s0, k0, cat.sim, &nopts).map_err(HomotopyError::NewtonAtDefaults)?;
    let (mut s, mut ds) = (0.0f64, 0.1f64);
    let mut steps = 0;
    while s < 1.0 {
        let s1 = (s + ds).min(1.0);
        let w = walker_at(walker, &p0, s1).map_err(|source| HomotopyError::Intermediate {
            percent: 100.0 * s1,
            source,
        })?;
        // The guess may need the target energy of this intermediate walker.
        let mut guess = fp.point.clone();
        if let Some(e) = target_energy(&w) {
            guess = with_energy(&w, &guess, e).unwrap_or(guess);
        }
        match find_fixed_point(&w, &guess, k, cat.sim, &nopts) {
            Ok(f) => {
                fp = f;
                s = s1;
                steps += 1;
                ds = (ds * 1.5).min(0.25);
            }
            Err(e) => {
                ds *= 0.5;
                if ds < 1e-3 {
                    return Err(HomotopyError::Lost {
                        percent: 100.0 * s1,
                        source: e,
                    });
                }
            }
        }
    }
    // Refine at the target itself (same parameters; this also recomputes the monodromy).
    let fp =
        find_fixed_point(walker, &fp.point, k, cat.sim, &nopts).map_err(HomotopyError::AtTarget)?;
    Ok((fp, steps))
}

//! Study axes shared by sweep, domain and basin: the check that an axis can be drawn, the
//! row-major grid index, and display values and labels (angles in degrees).

use crate::app;
use crate::error::{AppError, AxisProblem};

/// Multi-index of task `i` on a row-major grid with the last axis fastest.
pub fn unravel(mut i: usize, counts: &[usize]) -> Vec<usize> {
    let mut idx = vec![0; counts.len()];
    for d in (0..counts.len()).rev() {
        idx[d] = i % counts[d];
        i /= counts[d];
    }
    idx
}

/// Checks that an axis's values can be drawn: strictly monotone (or a single value).
pub fn check_axis(what: &str, start: f64, stop: f64, count: usize) -> Result<(), AppError> {
    let problem = if count == 0 {
        AxisProblem::ZeroCount
    } else if !start.is_finite() || !stop.is_finite() {
        AxisProblem::NotFinite
    } else if !(stop - start).is_finite() {
        AxisProblem::Span
    } else if count > 1 && start == stop {
        AxisProblem::Equal
    } else if ![start, stop, stop - start]
        .iter()
        .all(|x| x.to_degrees().is_finite())
    {
        // The heat map's cells are (stop − start)/count wide, shown in degrees for angles.
        AxisProblem::TooWide
    } else {
        return Ok(());
    };
    Err(AppError::Axis {
        what: what.into(),
        problem,
    })
}

/// Axis values and unit for display (angles in degrees; empty for ratios).
pub fn display_unit(unit: &str, values: &[f64]) -> (Vec<f64>, &'static str) {
    match unit {
        "rad" => (values.iter().map(|x| x.to_degrees()).collect(), "deg"),
        _ => (values.to_vec(), ""),
    }
}

/// Axis values and label for display: angles in degrees.
pub fn display_axis(name: &str, unit: &str, values: &[f64]) -> (Vec<f64>, String) {
    let (v, u) = display_unit(unit, values);
    let u = if u.is_empty() { unit } else { u };
    if u.is_empty() || u == "1" {
        (v, name.to_string())
    } else {
        (v, format!("{name} [{u}]"))
    }
}

/// Cell centres for the heat map (increasing) and the map from a grid index to its position.
pub fn increasing(values: Vec<f64>) -> (Vec<f64>, bool) {
    if values.len() > 1 && values[1] < values[0] {
        (values.into_iter().rev().collect(), true)
    } else {
        (values, false)
    }
}

/// The unit of parameter `name` of the bundled model `model` (empty if unknown).
pub fn param_unit(model: &str, name: &str) -> &'static str {
    app::info(model)
        .and_then(|i| {
            app::param_targets(i, name)
                .and_then(|t| t.first().copied())
                .map(|k| i.parameters[k].unit)
        })
        .unwrap_or("")
}

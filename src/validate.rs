//! The one validation layer of the values a user gives: the flags every command shares
//! (`--tol`, `--set`, `--vary`, `--grid`, counts), checked the same way by the CLI, the study
//! files and the Python package, before anything is allocated or written. Every bound is listed
//! in docs/limits.md with what happens at it.

use gaitlab_runtime::model::ModelInfo;

use crate::app::{self, AppError};
use crate::model_ops::bundled_model;
use crate::study::Vary;

/// Most values of one sweep (`--vary NAME=START:STOP:COUNT`, COUNT).
pub const MAX_SWEEP_VALUES: usize = 100_000;
/// Most cells of a domain or basin grid (the product of the axes' counts).
pub const MAX_GRID_CELLS: usize = 1_048_576;
/// Most steps of a run: `simulate --steps`, `sweep --steps`, `basin --max-steps`.
pub const MAX_STEPS: usize = 100_000;
/// Most steps of an animation (`animate --steps`).
pub const MAX_ANIMATION_STEPS: usize = 1_000;
/// Most frames of an animation (steps × step time × fps).
pub const MAX_FRAMES: usize = 10_000;
/// Largest `animate --fps`.
pub const MAX_FPS: f64 = 1_000.0;
/// Most strides of a phase portrait (`phase --periods`).
pub const MAX_PERIODS: usize = 1_000;
/// Most rows of a time series (`simulate --csv` at `--dt`).
pub const MAX_CSV_ROWS: usize = 1_000_000;
/// Smallest `simulate --dt` [s] (one microsecond; every step of the bundled walkers lasts
/// more than 0.1 s, and a finer grid would not advance the sampling time in floating point).
pub const MIN_DT: f64 = 1e-6;
/// Largest study file read (bytes); the bound of spec files is codegen's.
pub const MAX_STUDY_FILE_BYTES: u64 = 1 << 20;

/// `--tol`: the integration tolerance (relative and absolute) must lie in (0, 1).
pub fn tolerance(tol: f64) -> Result<f64, AppError> {
    if tol > 0.0 && tol < 1.0 {
        Ok(tol)
    } else {
        Err(AppError::Tolerance(tol))
    }
}

/// A count flag within `min ..= max` ([`AppError::OutOfRange`] names the flag).
pub fn count(flag: &'static str, value: usize, min: usize, max: usize) -> Result<usize, AppError> {
    if (min..=max).contains(&value) {
        Ok(value)
    } else {
        Err(AppError::OutOfRange {
            flag,
            value,
            min,
            max,
        })
    }
}

/// A count flag whose 0 is refused elsewhere (with its own message): at most `max`.
pub fn at_most(flag: &'static str, value: usize, max: usize) -> Result<usize, AppError> {
    if value > max {
        return Err(AppError::OutOfRange {
            flag,
            value,
            min: 1,
            max,
        });
    }
    Ok(value)
}

/// The number of cells of a grid with these axis counts, at most `max` (checked before any
/// grid is allocated; the product is computed without overflow).
pub fn cells(
    what: &str,
    counts: &[usize],
    unit: &'static str,
    max: usize,
) -> Result<usize, AppError> {
    let n = counts
        .iter()
        .fold(1u128, |acc, &c| acc.saturating_mul(c as u128));
    if n > max as u128 {
        return Err(AppError::TooLarge {
            what: what.into(),
            count: n,
            unit,
            max,
        });
    }
    Ok(n as usize)
}

/// One parameter point of a study: the indices set and their values.
pub type Point = Vec<(usize, f64)>;

/// The parameters of a study: the defaults with the `--set` values, which must be valid
/// (finite, the spec's `[[checks]]`, positive masses, as `walk` requires) at one point of the
/// study at least. `points` yields the study's points in task order (the varied parameters'
/// indices and values); the first point where the parameters are valid ends the search. When
/// none is, the error is the one `walk` gives at the first point.
pub fn study_parameters(
    name: &str,
    sets: &[String],
    points: impl Iterator<Item = Point>,
) -> Result<Vec<f64>, AppError> {
    let ops = bundled_model(name)?;
    let base = app::parameters(ops.info(), sets)?;
    let mut first = None;
    for point in points {
        let mut p = base.clone();
        for (i, v) in point {
            p[i] = v;
        }
        match ops.check_params(&p) {
            Ok(()) => return Ok(base),
            Err(e) => {
                first.get_or_insert(e);
            }
        }
    }
    match first {
        Some(e) => Err(e.into()),
        None => ops.check_params(&base).map(|_| base).map_err(Into::into),
    }
}

/// The points of a grid over `axes` in task order (the last axis fastest, as the studies
/// number their tasks).
pub fn grid_points<'a>(info: &'a ModelInfo, axes: &'a [Vary]) -> impl Iterator<Item = Point> + 'a {
    let counts: Vec<usize> = axes.iter().map(|v| v.count).collect();
    let total: usize = counts.iter().product();
    (0..total).map(move |mut i| {
        let mut point = Vec::new();
        for (d, v) in axes.iter().enumerate().rev() {
            let k = i % counts[d];
            i /= counts[d];
            let x = v.value(k);
            point.extend(v.targets(info).into_iter().map(|t| (t, x)));
        }
        point
    })
}

/// A sweep's settings: `--tol`, the number of values, `--steps`/`--keep`, and the `--set`
/// values valid at one value of the sweep at least ([`study_parameters`]).
pub fn sweep(name: &str, s: &crate::study::sweep::SweepSettings) -> Result<(), AppError> {
    tolerance(s.tol)?;
    let info = bundled_model(name)?.info();
    cells(
        &format!("`--vary {}`", s.vary.name),
        &[s.vary.count],
        "values",
        MAX_SWEEP_VALUES,
    )?;
    if s.method == crate::study::sweep::Method::Brute {
        count("--steps", s.steps, 1, MAX_STEPS)?;
        count("--keep", s.keep, 1, s.steps)?;
    }
    study_parameters(
        name,
        &s.sets,
        grid_points(info, std::slice::from_ref(&s.vary)),
    )?;
    Ok(())
}

/// A domain's settings: `--tol`, the number of cells, the `--set` values valid at one cell.
pub fn domain(name: &str, s: &crate::study::domain::DomainSettings) -> Result<(), AppError> {
    tolerance(s.tol)?;
    let info = bundled_model(name)?.info();
    let counts: Vec<usize> = s.vary.iter().map(|v| v.count).collect();
    cells(
        "the domain's grid (`--vary`)",
        &counts,
        "cells",
        MAX_GRID_CELLS,
    )?;
    study_parameters(name, &s.sets, grid_points(info, &s.vary))?;
    Ok(())
}

/// A basin's settings: `--tol`, the number of cells, `--max-steps`.
pub fn basin(s: &crate::study::basin::BasinSettings) -> Result<(), AppError> {
    tolerance(s.tol)?;
    let counts = [s.axes[0].count, s.axes[1].count];
    cells(
        "the basin's grid (`--grid`)",
        &counts,
        "cells",
        MAX_GRID_CELLS,
    )?;
    at_most("--max-steps", s.max_steps, MAX_STEPS)?;
    Ok(())
}

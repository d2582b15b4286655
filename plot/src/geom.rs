//! Data-space geometry: axis ranges, clipping and tick labels.

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::Ranged;

use crate::Panel;

pub(crate) type Range = (f64, f64);

/// Fraction of the data span added on each side when fitting a range to data.
const MARGIN: f64 = 0.05;

fn finite(p: (f64, f64)) -> bool {
    p.0.is_finite() && p.1.is_finite()
}

fn within(v: f64, r: Option<Range>) -> bool {
    r.is_none_or(|(lo, hi)| v >= lo && v <= hi)
}

/// Checks a user-given range.
pub(crate) fn check_range(name: &str, r: Range) -> Result<(), String> {
    if r.0.is_finite() && r.1.is_finite() && r.0 < r.1 {
        Ok(())
    } else {
        Err(format!(
            "{name} must be finite with lo < hi, got ({}, {})",
            r.0, r.1
        ))
    }
}

/// The range of the finite `values` widened by [`MARGIN`]; `(0, 1)` without values, and a
/// padded range around a single value.
pub(crate) fn fit(values: impl IntoIterator<Item = f64>) -> Range {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.into_iter().filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    if span <= f64::EPSILON * lo.abs().max(hi.abs()).max(f64::MIN_POSITIVE) {
        let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return (lo - pad, hi + pad);
    }
    let (lo, hi) = (lo - MARGIN * span, hi + MARGIN * span);
    if lo.is_finite() && hi.is_finite() {
        (lo, hi)
    } else {
        (f64::MIN / 2.0, f64::MAX / 2.0)
    }
}

/// The panel's x and y ranges: given ones are checked; a missing one is fitted to the finite
/// points that lie within the other axis's given range (if any).
pub(crate) fn panel_ranges(panel: &Panel) -> Result<(Range, Range), String> {
    if let Some(r) = panel.x_range {
        check_range("x_range", r)?;
    }
    if let Some(r) = panel.y_range {
        check_range("y_range", r)?;
    }
    let points = || {
        panel
            .series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .filter(|&p| finite(p))
    };
    let x = panel
        .x_range
        .unwrap_or_else(|| fit(points().filter(|p| within(p.1, panel.y_range)).map(|p| p.0)));
    let y = panel
        .y_range
        .unwrap_or_else(|| fit(points().filter(|p| within(p.0, panel.x_range)).map(|p| p.1)));
    Ok((x, y))
}

/// A clipped segment: its end points and whether the start and the end were moved.
type Clipped = ((f64, f64), (f64, f64), bool, bool);

/// Liang–Barsky clipping of the segment a→b to the box.
fn clip_segment(a: (f64, f64), b: (f64, f64), (x0, x1): Range, (y0, y1): Range) -> Option<Clipped> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for (p, q) in [
        (-dx, a.0 - x0),
        (dx, x1 - a.0),
        (-dy, a.1 - y0),
        (dy, y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                if r > t1 {
                    return None;
                }
                t0 = t0.max(r);
            } else {
                if r < t0 {
                    return None;
                }
                t1 = t1.min(r);
            }
        }
    }
    let at = |t: f64| {
        if t == 0.0 {
            a
        } else if t == 1.0 {
            b
        } else {
            (a.0 + t * dx, a.1 + t * dy)
        }
    };
    Some((at(t0), at(t1), t0 > 0.0, t1 < 1.0))
}

/// Splits a polyline into the pieces inside the box: broken at non-finite points and where it
/// leaves the box. Pieces have at least two points.
pub(crate) fn clip_polyline(points: &[(f64, f64)], xr: Range, yr: Range) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    let flush = |current: &mut Vec<(f64, f64)>, out: &mut Vec<Vec<(f64, f64)>>| {
        if current.len() >= 2 {
            out.push(std::mem::take(current));
        }
        current.clear();
    };
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        if !finite(a) || !finite(b) {
            flush(&mut current, &mut out);
            continue;
        }
        match clip_segment(a, b, xr, yr) {
            None => flush(&mut current, &mut out),
            Some((s, e, start_moved, end_moved)) => {
                if start_moved || current.is_empty() {
                    flush(&mut current, &mut out);
                    current.push(s);
                }
                current.push(e);
                if end_moved {
                    flush(&mut current, &mut out);
                }
            }
        }
    }
    flush(&mut current, &mut out);
    out
}

/// The finite points inside the box.
pub(crate) fn points_inside(points: &[(f64, f64)], xr: Range, yr: Range) -> Vec<(f64, f64)> {
    points
        .iter()
        .copied()
        .filter(|&p| finite(p) && within(p.0, Some(xr)) && within(p.1, Some(yr)))
        .collect()
}

/// Formats tick labels of an axis over `r` with at most `n` labels: the same number of
/// decimals on every tick (enough for the tick step), scientific notation for very large or
/// very small magnitudes.
pub(crate) fn tick_formatter(r: Range, n: usize) -> impl Fn(&f64) -> String {
    let keys = RangedCoordf64::from(r.0..r.1).key_points(n);
    let step = match keys.as_slice() {
        [a, b, ..] => (b - a).abs(),
        _ => (r.1 - r.0).abs(),
    };
    let max_abs = r.0.abs().max(r.1.abs());
    let scientific = max_abs >= 1e5 || (max_abs > 0.0 && max_abs < 1e-3);
    let decimals = if step > 0.0 && step.is_finite() {
        if scientific {
            (max_abs.log10().floor() - step.log10().floor()).clamp(0.0, 6.0) as usize
        } else {
            (-step.log10() - 1e-9).ceil().clamp(0.0, 8.0) as usize
        }
    } else {
        2
    };
    move |v: &f64| {
        let s = if scientific {
            if *v == 0.0 {
                "0".to_string()
            } else {
                format!("{v:.decimals$e}")
            }
        } else {
            format!("{v:.decimals$}")
        };
        match s.strip_prefix('-') {
            Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
            _ => s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_adds_margins_and_handles_degenerate_data() {
        assert_eq!(fit([]), (0.0, 1.0));
        assert_eq!(fit([f64::NAN, f64::INFINITY]), (0.0, 1.0));
        assert_eq!(fit([0.0, 0.0]), (-1.0, 1.0));
        let (lo, hi) = fit([2.0]);
        assert!((lo - 1.8).abs() < 1e-12 && (hi - 2.2).abs() < 1e-12);
        let (lo, hi) = fit([0.0, f64::NAN, 10.0]);
        assert!((lo + 0.5).abs() < 1e-12 && (hi - 10.5).abs() < 1e-12);
    }

    #[test]
    fn clipping_breaks_at_nan_and_box_edges() {
        let pts = [
            (0.0, 0.0),
            (1.0, 1.0),
            (f64::NAN, 0.0),
            (2.0, 0.0),
            (3.0, 0.0),
        ];
        let pieces = clip_polyline(&pts, (-10.0, 10.0), (-10.0, 10.0));
        assert_eq!(
            pieces,
            vec![vec![(0.0, 0.0), (1.0, 1.0)], vec![(2.0, 0.0), (3.0, 0.0)]]
        );

        // Leaves the box through x = 1 and comes back.
        let pts = [(0.0, 0.0), (2.0, 0.0), (2.0, 0.5), (0.0, 0.5)];
        let pieces = clip_polyline(&pts, (-1.0, 1.0), (-1.0, 1.0));
        assert_eq!(
            pieces,
            vec![vec![(0.0, 0.0), (1.0, 0.0)], vec![(1.0, 0.5), (0.0, 0.5)]]
        );

        // Entirely outside.
        assert!(clip_polyline(&[(5.0, 5.0), (6.0, 6.0)], (0.0, 1.0), (0.0, 1.0)).is_empty());
    }

    #[test]
    fn ranges_fit_within_the_other_given_range() {
        let panel = Panel::new("", "", "")
            .with_series(crate::Series::new(
                "",
                crate::Color::Blue,
                crate::Style::Solid,
                vec![(0.0, 0.0), (1.0, 1.0), (100.0, 50.0)],
            ))
            .with_x_range(0.0, 1.0);
        let (x, y) = panel_ranges(&panel).unwrap();
        assert_eq!(x, (0.0, 1.0));
        assert!(y.1 < 2.0, "{y:?}");
        assert!(panel_ranges(&Panel::new("", "", "").with_y_range(1.0, 1.0)).is_err());
    }

    #[test]
    fn tick_labels_have_consistent_decimals() {
        let f = tick_formatter((0.0, 1.0), 7);
        assert_eq!(f(&0.0), "0.0");
        assert_eq!(f(&0.5), "0.5");
        let f = tick_formatter((0.0, 400.0), 7);
        assert_eq!(f(&100.0), "100");
        let f = tick_formatter((-1.0, 1.0), 7);
        assert_eq!(f(&-0.0), "0.0");
        let f = tick_formatter((0.0, 2e6), 7);
        assert_eq!(f(&5e5), "5.0e5");
        let f = tick_formatter((0.0, 2e-4), 7);
        assert_eq!(f(&1.5e-4), "1.5e-4");
    }
}

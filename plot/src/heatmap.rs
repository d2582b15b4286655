//! Categorical heat maps on a regular grid.

use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::canvas::State;
use crate::geom;
use crate::render::render;
use crate::{Category, HEATMAP_SIZE, Options, PlotError, font, format_of};

const TICKS: usize = 7;
/// Width of the legend strip on the right.
const LEGEND_WIDTH: u32 = 170;

/// Cell edges for strictly increasing cell centres: midpoints inside, half a spacing beyond
/// the ends (±0.5 for a single centre).
fn edges(centres: &[f64]) -> Vec<f64> {
    let n = centres.len();
    if n == 1 {
        return vec![centres[0] - 0.5, centres[0] + 0.5];
    }
    let mut e = Vec::with_capacity(n + 1);
    e.push(centres[0] - (centres[1] - centres[0]) / 2.0);
    e.extend(centres.windows(2).map(|w| (w[0] + w[1]) / 2.0));
    e.push(centres[n - 1] + (centres[n - 1] - centres[n - 2]) / 2.0);
    e
}

fn check_axis(name: &str, v: &[f64]) -> Result<(), String> {
    if v.is_empty() {
        return Err(format!("{name} is empty"));
    }
    if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
        return Err(format!("{name} contains the non-finite value {bad}"));
    }
    if let Some(i) = v.windows(2).position(|w| w[1] <= w[0]) {
        return Err(format!(
            "{name} must be strictly increasing ({name}[{}] = {} <= {name}[{i}] = {})",
            i + 1,
            v[i + 1],
            v[i]
        ));
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
pub(crate) fn heatmap(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    xs: &[f64],
    ys: &[f64],
    cells: &[Option<usize>],
    legend: &[Category],
    options: &Options,
) -> Result<(), PlotError> {
    let format = format_of(path, false)?;
    check_axis("xs", xs).map_err(|e| PlotError::invalid(path, e))?;
    check_axis("ys", ys).map_err(|e| PlotError::invalid(path, e))?;
    let (nx, ny) = (xs.len(), ys.len());
    if cells.len() != nx * ny {
        return Err(PlotError::invalid(
            path,
            format!(
                "cells has {} entries, expected xs.len() * ys.len() = {nx} * {ny} = {}",
                cells.len(),
                nx * ny
            ),
        ));
    }
    if let Some((i, k)) = cells
        .iter()
        .enumerate()
        .find_map(|(i, c)| c.filter(|&k| k >= legend.len()).map(|k| (i, k)))
    {
        return Err(PlotError::invalid(
            path,
            format!(
                "cells[{i}] = {k} is not a category index (legend has {})",
                legend.len()
            ),
        ));
    }
    let xe = edges(xs);
    let ye = edges(ys);
    let xr = (xe[0], xe[nx]);
    let yr = (ye[0], ye[ny]);

    render(path, format, HEATMAP_SIZE, title, options, |root, state| {
        root.fill(&WHITE)?;
        let (main, side) = root.split_horizontally(HEATMAP_SIZE.0 - LEGEND_WIDTH);
        let mut builder = ChartBuilder::on(&main);
        builder
            .margin(10)
            .margin_right(16)
            .x_label_area_size(if x_label.is_empty() { 30 } else { 50 })
            .y_label_area_size(if y_label.is_empty() { 56 } else { 76 });
        if !title.is_empty() {
            builder.caption(title, font::text(20.0));
        }
        let mut chart = builder.build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;
        let fx = geom::tick_formatter(xr, TICKS);
        let fy = geom::tick_formatter(yr, TICKS);
        let mut mesh = chart.configure_mesh();
        mesh.disable_mesh()
            .x_labels(TICKS)
            .y_labels(TICKS)
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .label_style(font::text(12.0))
            .axis_desc_style(font::text(14.0))
            .axis_style(BLACK);
        if !x_label.is_empty() {
            mesh.x_desc(x_label);
        }
        if !y_label.is_empty() {
            mesh.y_desc(y_label);
        }
        mesh.draw()?;

        State::open_group(state, "cells");
        chart.draw_series(cells.iter().enumerate().filter_map(|(i, cell)| {
            let k = (*cell)?;
            let (ix, iy) = (i % nx, i / nx);
            Some(Rectangle::new(
                [(xe[ix], ye[iy + 1]), (xe[ix + 1], ye[iy])],
                legend[k].color.plotters().filled(),
            ))
        }))?;
        State::close_group(state);

        let plot = chart.plotting_area().strip_coord_spec();
        let (w, h) = plot.dim_in_pixel();
        plot.draw(&Rectangle::new(
            [(0, 0), (w as i32 - 1, h as i32 - 1)],
            BLACK.stroke_width(1),
        ))?;

        // Legend: one swatch and label per category, top-aligned with the plotting area.
        State::open_group(state, "legend");
        let top = plot.get_base_pixel().1 - side.get_base_pixel().1;
        let label_style = font::text(13.0).pos(Pos::new(HPos::Left, VPos::Center));
        for (i, cat) in legend.iter().enumerate() {
            let y = top + 4 + 22 * i as i32;
            side.draw(&Rectangle::new(
                [(4, y), (20, y + 16)],
                cat.color.plotters().filled(),
            ))?;
            side.draw(&Rectangle::new(
                [(4, y), (20, y + 16)],
                RGBColor(120, 120, 120).stroke_width(1),
            ))?;
            side.draw(&Text::new(
                cat.label.clone(),
                (28, y + 8),
                label_style.clone(),
            ))?;
        }
        State::close_group(state);
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edges_are_midpoints_extended_by_half_a_step() {
        assert_eq!(edges(&[0.0, 1.0, 2.0]), vec![-0.5, 0.5, 1.5, 2.5]);
        assert_eq!(edges(&[3.0]), vec![2.5, 3.5]);
        assert!(check_axis("xs", &[0.0, 0.0]).is_err());
        assert!(check_axis("xs", &[0.0, f64::NAN]).is_err());
        assert!(check_axis("xs", &[]).is_err());
    }
}

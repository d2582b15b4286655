//! Grids of x–y panels.

use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::canvas::{Dash, Shared, State};
use crate::geom::{self, Range};
use crate::render::{Area, DrawResult, render};
use crate::{Options, Panel, PlotError, Series, Style, TITLE_HEIGHT, figure_size, font, format_of};

/// Maximum number of tick labels per axis.
const TICKS: usize = 7;
const LINE_WIDTH: u32 = 2;
const POINT_RADIUS: u32 = 2;

pub(crate) fn figure(
    path: &Path,
    title: &str,
    panels: &[Panel],
    cols: usize,
    options: &Options,
) -> Result<(), PlotError> {
    let format = format_of(path, false)?;
    if cols == 0 {
        return Err(PlotError::invalid(path, "cols must be at least 1"));
    }
    if panels.is_empty() {
        return Err(PlotError::invalid(
            path,
            "a figure needs at least one panel",
        ));
    }
    let (pw, ph) = options.panel_size;
    if pw < 100 || ph < 100 {
        return Err(PlotError::invalid(
            path,
            "panel_size must be at least 100x100",
        ));
    }
    let ranges = panels
        .iter()
        .enumerate()
        .map(|(i, p)| {
            geom::panel_ranges(p)
                .map_err(|e| PlotError::invalid(path, format!("panel {i} ({:?}): {e}", p.title)))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let size = figure_size(panels.len(), cols, !title.is_empty(), options);
    render(path, format, size, title, options, |root, state| {
        root.fill(&WHITE)?;
        let body = if title.is_empty() {
            root.clone()
        } else {
            let (top, body) = root.split_vertically(TITLE_HEIGHT);
            let center = Pos::new(HPos::Center, VPos::Center);
            top.draw(&Text::new(
                title.to_string(),
                (size.0 as i32 / 2, TITLE_HEIGHT as i32 / 2),
                font::text(22.0).pos(center),
            ))?;
            body
        };
        let cols = cols.min(panels.len());
        let rows = panels.len().div_ceil(cols);
        let areas = body.split_evenly((rows, cols));
        for ((panel, &(xr, yr)), area) in panels.iter().zip(&ranges).zip(&areas) {
            State::open_group(state, "panel");
            draw_panel(area, state, panel, xr, yr)?;
            State::close_group(state);
        }
        Ok(())
    })
}

pub(crate) fn dash_of(style: Style) -> Dash {
    match style {
        Style::Dotted => Dash::Dotted,
        Style::Dashed => Dash::Dashed,
        Style::Solid | Style::Points => Dash::Solid,
    }
}

fn draw_panel(area: &Area<'_>, state: &Shared, panel: &Panel, xr: Range, yr: Range) -> DrawResult {
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(10)
        .margin_right(20)
        .x_label_area_size(if panel.x_label.is_empty() { 30 } else { 50 })
        .y_label_area_size(if panel.y_label.is_empty() { 56 } else { 76 });
    if !panel.title.is_empty() {
        builder.caption(&panel.title, font::text(17.0));
    }
    let mut chart = builder.build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)?;

    let fx = geom::tick_formatter(xr, TICKS);
    let fy = geom::tick_formatter(yr, TICKS);
    let mut mesh = chart.configure_mesh();
    mesh.x_labels(TICKS)
        .y_labels(TICKS)
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .label_style(font::text(12.0))
        .axis_desc_style(font::text(14.0))
        .bold_line_style(RGBColor(225, 225, 225))
        .max_light_lines(0)
        .axis_style(BLACK);
    if !panel.x_label.is_empty() {
        mesh.x_desc(panel.x_label.clone());
    }
    if !panel.y_label.is_empty() {
        mesh.y_desc(panel.y_label.clone());
    }
    mesh.draw()?;

    // Pixel positions (relative to the plotting area) of what is drawn, to keep the legend
    // off the data.
    let base = chart.plotting_area().get_base_pixel();
    let mut occupied: Vec<(i32, i32)> = Vec::new();
    let mut occupy = |p: (f64, f64)| {
        let (x, y) = chart.backend_coord(&p);
        occupied.push((x - base.0, y - base.1));
    };
    for series in &panel.series {
        if series.style == Style::Points {
            geom::points_inside(&series.points, xr, yr)
                .into_iter()
                .for_each(&mut occupy);
        } else {
            for piece in geom::clip_polyline(&series.points, xr, yr) {
                for w in piece.windows(2) {
                    // A few samples along each segment, so long segments count too.
                    for k in 0..8 {
                        let s = f64::from(k) / 8.0;
                        occupy((
                            w[0].0 + s * (w[1].0 - w[0].0),
                            w[0].1 + s * (w[1].1 - w[0].1),
                        ));
                    }
                }
                if let Some(&last) = piece.last() {
                    occupy(last);
                }
            }
        }
    }

    for series in &panel.series {
        State::open_group(state, "series");
        let color = series.color.plotters();
        match series.style {
            Style::Points => {
                let points = geom::points_inside(&series.points, xr, yr);
                chart.draw_series(
                    points
                        .into_iter()
                        .map(|p| Circle::new(p, POINT_RADIUS, color.filled())),
                )?;
            }
            style => {
                State::set_dash(state, dash_of(style));
                let drawn = geom::clip_polyline(&series.points, xr, yr)
                    .into_iter()
                    .try_for_each(|piece| {
                        chart
                            .draw_series(LineSeries::new(piece, color.stroke_width(LINE_WIDTH)))
                            .map(|_| ())
                    });
                State::set_dash(state, Dash::Solid);
                drawn?;
            }
        }
        State::close_group(state);
    }

    // Frame around the plotting area.
    let plot = chart.plotting_area().strip_coord_spec();
    let (w, h) = plot.dim_in_pixel();
    plot.draw(&Rectangle::new(
        [(0, 0), (w as i32 - 1, h as i32 - 1)],
        BLACK.stroke_width(1),
    ))?;

    let entries: Vec<&Series> = panel
        .series
        .iter()
        .filter(|s| !s.label.is_empty())
        .collect();
    if !entries.is_empty() {
        draw_legend(&plot, state, &entries, &occupied)?;
    }
    Ok(())
}

/// A legend box in the top-right corner of the plotting area.
/// A legend box in the corner of the plotting area that covers the fewest `occupied` pixels
/// (preferring top right, top left, bottom right, bottom left on ties).
fn draw_legend(
    plot: &Area<'_>,
    state: &Shared,
    entries: &[&Series],
    occupied: &[(i32, i32)],
) -> DrawResult {
    const PAD: i32 = 8;
    const SAMPLE: i32 = 26;
    const GAP: i32 = 6;
    const LINE_H: i32 = 20;
    let style = font::text(13.0);
    let mut text_w = 0;
    for e in entries {
        let (w, _) = plot.estimate_text_size(&e.label, &style)?;
        text_w = text_w.max(w as i32);
    }
    let (pw, ph) = plot.dim_in_pixel();
    let (pw, ph) = (pw as i32, ph as i32);
    let box_w = PAD + SAMPLE + GAP + text_w + PAD;
    let box_h = 2 * PAD - 4 + LINE_H * entries.len() as i32;
    let (left, right) = (8, (pw - box_w - 8).max(0));
    let (top, bottom) = (8, (ph - box_h - 8).max(0));
    let covered = |&(x0, y0): &(i32, i32)| {
        occupied
            .iter()
            .filter(|&&(x, y)| {
                x >= x0 - 2 && x <= x0 + box_w + 2 && y >= y0 - 2 && y <= y0 + box_h + 2
            })
            .count()
    };
    let corners = [(right, top), (left, top), (right, bottom), (left, bottom)];
    let mut best = corners[0];
    let mut best_count = covered(&best);
    for c in &corners[1..] {
        let n = covered(c);
        if n < best_count {
            (best, best_count) = (*c, n);
        }
    }
    let (x0, y0) = best;

    State::open_group(state, "legend");
    plot.draw(&Rectangle::new(
        [(x0, y0), (x0 + box_w, y0 + box_h)],
        WHITE.mix(0.85).filled(),
    ))?;
    plot.draw(&Rectangle::new(
        [(x0, y0), (x0 + box_w, y0 + box_h)],
        RGBColor(160, 160, 160).stroke_width(1),
    ))?;
    let label_style = style.pos(Pos::new(HPos::Left, VPos::Center));
    for (i, e) in entries.iter().enumerate() {
        let cy = y0 + PAD - 2 + LINE_H * i as i32 + LINE_H / 2;
        let sx = x0 + PAD;
        let color = e.color.plotters();
        match e.style {
            Style::Points => {
                plot.draw(&Circle::new((sx + SAMPLE / 2, cy), 3, color.filled()))?;
            }
            style => {
                State::set_dash(state, dash_of(style));
                let drawn = plot.draw(&PathElement::new(
                    vec![(sx, cy), (sx + SAMPLE, cy)],
                    color.stroke_width(LINE_WIDTH),
                ));
                State::set_dash(state, Dash::Solid);
                drawn?;
            }
        }
        plot.draw(&Text::new(
            e.label.clone(),
            (sx + SAMPLE + GAP, cy),
            label_style.clone(),
        ))?;
    }
    State::close_group(state);
    Ok(())
}

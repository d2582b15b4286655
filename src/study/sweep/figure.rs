//! The figure of a sweep, drawn from its CSV.

use std::path::Path;

use crate::app::AppError;

/// Draws the figure of a sweep from its CSV: one panel per characteristic, steps on leg A in
/// blue, on leg B in red (thesis convention).
pub fn figure_from_csv(csv: &str, param: &str, model: &str, path: &Path) -> Result<(), AppError> {
    use gaitlab_plot::{Color, Panel, Series, Style};
    let table = crate::study::table::Table::parse(csv);
    let header: Vec<&str> = table.header.iter().map(String::as_str).collect();
    let rows: Vec<Vec<&str>> = table.rows.iter().map(|r| r.iter().collect()).collect();
    let col = |name: &str| header.iter().position(|h| *h == name);
    let leg = col("stance_leg").unwrap_or(3);
    let skip = [
        "branch",
        "step",
        "stance_leg",
        "stable",
        "period",
        "status",
        param,
    ];
    // The varied parameter on the x axis, angles in degrees.
    let unit = crate::study::axis::param_unit(model, param);
    let x_scale = if unit == "rad" {
        180.0 / std::f64::consts::PI
    } else {
        1.0
    };
    let (_, x_label) = crate::study::axis::display_axis(param, unit, &[]);
    let mut panels = Vec::new();
    for (ci, name) in header.iter().enumerate() {
        if skip.contains(name) {
            continue;
        }
        let (scale, unit) = match *name {
            "interleg_angle" => (180.0 / std::f64::consts::PI, "deg"),
            "energy_loss_fraction" => (100.0, "%"),
            "step_time" | "stance_time" | "double_support_time" => (1.0, "s"),
            "step_length" => (1.0, "m"),
            "speed" => (1.0, "m/s"),
            "fy1" | "fy2" => (1.0, "N"),
            "impulse_x" => (1.0, "N s"),
            _ => (1.0, ""),
        };
        let mut series = Vec::new();
        // Gaits on unstable branches (continuation) in a light tint; brute-force rows without a
        // period (chaos) are what the walker does, drawn like stable ones.
        let unstable = |r: &Vec<&str>| {
            col("stable").and_then(|c| r.get(c)) == Some(&"false")
                && col("period").and_then(|c| r.get(c)) != Some(&"0")
        };
        let tints = [
            ("A", Color::Blue, Color::Rgb(0xa6, 0xc8, 0xe6)),
            ("B", Color::Red, Color::Rgb(0xf0, 0xa8, 0xa8)),
        ];
        for (l, color, tint) in tints {
            for unstable_branch in [false, true] {
                let pts: Vec<(f64, f64)> = rows
                    .iter()
                    .filter(|r| r.get(leg) == Some(&l) && unstable(r) == unstable_branch)
                    .filter_map(|r| {
                        Some((
                            r.first()?.parse::<f64>().ok()? * x_scale,
                            r.get(ci)?.parse::<f64>().ok()? * scale,
                        ))
                    })
                    .collect();
                if unstable_branch && pts.is_empty() {
                    continue;
                }
                series.push(Series::new(
                    if unstable_branch {
                        format!("leg {l} in stance, unstable gait")
                    } else {
                        format!("leg {l} in stance")
                    },
                    if unstable_branch { tint } else { color },
                    Style::Points,
                    pts,
                ));
            }
        }
        let mut p = Panel::new(
            name.replace('_', " "),
            &x_label,
            if unit.is_empty() {
                name.to_string()
            } else {
                format!("{} [{unit}]", name.replace('_', " "))
            },
        );
        for s in series {
            p = p.with_series(s);
        }
        panels.push(p);
    }
    gaitlab_plot::figure(path, &format!("{model}: sweep over {param}"), &panels, 3)?;
    Ok(())
}

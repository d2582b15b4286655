//! Writes one example of every figure kind into a directory (default `target/plot-gallery`):
//!
//! ```text
//! cargo run -p gaitlab-plot --example gallery [-- OUT_DIR]
//! ```

use std::f64::consts::PI;
use std::path::PathBuf;

use gaitlab_plot::{Category, Color, Frame, Panel, PlotError, Series, Style};

fn main() -> Result<(), PlotError> {
    let dir = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("target/plot-gallery"));
    std::fs::create_dir_all(&dir).map_err(|source| PlotError::Io {
        path: dir.clone(),
        source,
    })?;

    // Ground-reaction forces of both legs over one stride.
    let t: Vec<f64> = (0..=400).map(|i| f64::from(i) / 400.0).collect();
    let grf = |phase: f64| -> Vec<(f64, f64)> {
        t.iter()
            .map(|&t| {
                let s = (t + phase).rem_euclid(1.0);
                (t, if s < 0.6 { (PI * s / 0.6).sin() } else { 0.0 })
            })
            .collect()
    };
    let grf_panel = Panel::new("Vertical GRF", "time [stride]", "force [mg]")
        .with_series(Series::new("leg A", Color::Blue, Style::Solid, grf(0.0)))
        .with_series(Series::new("leg B", Color::Red, Style::Dashed, grf(0.5)));

    // A period-doubling bifurcation: one panel per gait characteristic.
    let mut branch = Vec::new();
    for i in 0..300 {
        let r = 2.8 + 1.2 * f64::from(i) / 300.0;
        let mut x = 0.5;
        for _ in 0..200 {
            x = r * x * (1.0 - x);
        }
        for _ in 0..32 {
            x = r * x * (1.0 - x);
            branch.push((r, x));
        }
    }
    let period: Vec<(f64, f64)> = branch.iter().map(|&(r, x)| (r, 0.5 + 0.4 * x)).collect();
    let bifurcation = [
        Panel::new("Step length", "slope γ [rad]", "length [m]").with_series(Series::new(
            "",
            Color::Black,
            Style::Points,
            branch,
        )),
        Panel::new("Step period", "slope γ [rad]", "period [s]").with_series(Series::new(
            "",
            Color::Purple,
            Style::Points,
            period,
        )),
    ];

    // A phase portrait of the stance leg.
    let cycle: Vec<(f64, f64)> = (0..=300)
        .map(|i| {
            let s = 2.0 * PI * f64::from(i) / 300.0;
            (0.3 * s.cos(), -1.1 * s.sin() + 0.2 * (2.0 * s).sin())
        })
        .collect();
    let phase = Panel::new("Phase portrait", "θ [rad]", "θ̇ [rad/s]")
        .with_series(Series::new("limit cycle", Color::Blue, Style::Solid, cycle))
        .with_series(Series::new(
            "impact",
            Color::Red,
            Style::Dotted,
            vec![(0.3, -0.5), (-0.3, 0.5)],
        ));

    for ext in ["svg", "png"] {
        gaitlab_plot::figure(
            &dir.join(format!("grf.{ext}")),
            "Ground reaction forces",
            std::slice::from_ref(&grf_panel),
            1,
        )?;
        gaitlab_plot::figure(
            &dir.join(format!("bifurcation.{ext}")),
            "Bifurcation diagram",
            &bifurcation,
            2,
        )?;
        gaitlab_plot::figure(
            &dir.join(format!("phase.{ext}")),
            "",
            std::slice::from_ref(&phase),
            1,
        )?;
    }

    // A basin of attraction on a 80 × 60 grid.
    let xs: Vec<f64> = (0..80).map(|i| -0.4 + 0.01 * f64::from(i)).collect();
    let ys: Vec<f64> = (0..60).map(|j| -2.0 + 0.05 * f64::from(j)).collect();
    let mut cells = Vec::with_capacity(xs.len() * ys.len());
    for &y in &ys {
        for &x in &xs {
            let r = (x / 0.3).powi(2) + ((y + 0.5) / 1.2).powi(2);
            cells.push(if r < 0.6 {
                Some(0)
            } else if r < 1.0 {
                Some(1)
            } else if x > 0.3 {
                None
            } else {
                Some(2)
            });
        }
    }
    let legend = [
        Category::new("period-1 gait", Color::Blue),
        Category::new("period-2 gait", Color::Green),
        Category::new("falls", Color::Gray),
    ];
    for ext in ["svg", "png"] {
        gaitlab_plot::heatmap(
            &dir.join(format!("basin.{ext}")),
            "Basin of attraction",
            "θ₀ [rad]",
            "θ̇₀ [rad/s]",
            &xs,
            &ys,
            &cells,
            &legend,
        )?;
    }

    // A compass-gait walker taking two steps.
    let frames: Vec<Frame> = (0..60)
        .map(|k| {
            let s = f64::from(k) / 30.0; // steps taken
            let step = s.floor();
            let u = s - step;
            let half = 0.35;
            let stance_foot = (step * 2.0 * half, 0.0);
            let angle = half * (1.0 - 2.0 * u); // stance leg from +0.35 to -0.35 rad
            let hip = (stance_foot.0 - angle.sin(), angle.cos());
            let swing = (hip.0 + angle.sin() * (1.0 - 2.0 * u), hip.1 - 0.97);
            let (a, b) = if step as i64 % 2 == 0 {
                (stance_foot, swing)
            } else {
                (swing, stance_foot)
            };
            Frame {
                t: f64::from(k) / 30.0,
                lines: vec![(hip, a, Color::Blue), (hip, b, Color::Red)],
                dots: vec![(hip, 0.06, Color::Black)],
            }
        })
        .collect();
    for ext in ["svg", "gif"] {
        gaitlab_plot::animation(
            &dir.join(format!("walker.{ext}")),
            "Compass gait",
            &frames,
            30.0,
        )?;
    }
    println!("wrote the gallery to {}", dir.display());
    Ok(())
}

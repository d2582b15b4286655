//! `gaitlab phase`: the phase portrait of the periodic gait (thesis figs 3-7, 3-8, 5-5).
//!
//! For each physical leg, its absolute angle against its angular velocity over one (or more)
//! periods, from a touchdown of leg A; spring-legged walkers get a second panel with each leg's
//! length against time.
//!
//! The legs are measured as [`super::legs`] describes.
//!
//! # Window and figure
//!
//! A *period* here is the gait's stride: its period in steps, doubled when odd, so that both
//! legs go through a stance phase (as `gaitlab grf`). The window starts just after the
//! touchdown of leg A and lasts `periods` strides (to just before the touchdown of leg A that
//! ends it). Colours by leg (thesis convention: leg A blue, leg B red); solid while the leg is
//! in stance, dotted while it swings. (Thesis fig 3-7 colours by role instead; colouring by
//! leg shows gaits with asymmetric legs apart. For a gait symmetric in the legs the curves of
//! A and B coincide, and leg B's red is drawn over leg A's blue.) Lines are never joined
//! across an event (touchdown, heel strike, lift-off): the jumps of the rates at impacts show
//! as gaps, and the states just before and after each event are marked by black dots.

use std::io::Write;

use gaitlab_runtime::model::Model;
use gaitlab_runtime::walker::Walker;
use serde::{Deserialize, Serialize};

use super::legs::{Geometry, leg_state};
use super::output::{MANIFEST, Origin, Output, check_figure};
use super::table::{CsvText, num};
use super::trace::{Boundary, Sample, Tracer, stride, walk_options};
use super::{Manifest, Run, StudyCtx};
use crate::app::{self, AppError};
use crate::model_ops::bundled_model;

/// The figure's file name inside the output directory.
pub const DEFAULT_FIGURE: &str = "phase.svg";
/// The CSV file of a phase portrait.
pub const CSV_NAME: &str = "phase.csv";

/// Settings of `gaitlab phase` (recorded in its manifest).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct PhaseSettings {
    /// Parameter overrides `NAME=VALUE`.
    pub sets: Vec<String>,
    /// Integration tolerance (relative and absolute).
    pub tol: f64,
    /// Figure file name inside the output directory (`.svg` or `.png`).
    pub figure: String,
    /// Periods (strides) to draw, from a touchdown of leg A.
    pub periods: usize,
}

impl Default for PhaseSettings {
    fn default() -> Self {
        PhaseSettings {
            sets: vec![],
            tol: crate::app::DEFAULT_TOL,
            figure: DEFAULT_FIGURE.into(),
            periods: 1,
        }
    }
}

/// Samples per step of the phase portrait's uniform time grid.
const SAMPLES_PER_STEP: f64 = 500.0;

// ---------------------------------------------------------------------------------------------
// The phase study.

/// One row of `phase.csv` (with the piece it belongs to, for the figure).
#[derive(Clone, Debug)]
struct Row {
    t: f64,
    leg: usize,
    stance: bool,
    angle: f64,
    rate: f64,
    length: f64,
    step: usize,
    piece: usize,
}

pub struct Phase<'a> {
    pub s: &'a PhaseSettings,
    pub ctx: &'a StudyCtx,
    pub out: &'a mut dyn Write,
}

impl Phase<'_> {
    /// Runs the request on the model `m` (see [`crate::model_ops::ModelOps`]).
    pub(crate) fn run<M: Model>(self, m: M) -> Result<(), AppError> {
        let run = Run::start();
        let s = self.s;
        let info = m.info();
        if s.periods == 0 {
            return Err(AppError::Zero { flag: "--periods" });
        }
        crate::validate::at_most("--periods", s.periods, crate::validate::MAX_PERIODS)?;
        if self.ctx.shard.is_some_and(|sh| sh.n > 1) {
            return Err(AppError::PhaseSharded);
        }
        check_figure(&s.figure, Origin::Flag("--figure"))?;
        let params = app::parameters(info, &s.sets)?;
        let walker = Walker::new(m, params.clone())?;
        let opts = walk_options(s.tol)?;
        let gait = app::find_gait(&walker, &opts)?;
        let g = info.gait.unwrap();
        let geo = Geometry::new(&walker)?;
        let stride = stride(gait.period);
        let mean_step =
            gait.steps.iter().map(|c| c.step_time).sum::<f64>() / gait.steps.len().max(1) as f64;
        let dt = if mean_step.is_finite() && mean_step > 0.0 {
            mean_step / SAMPLES_PER_STEP
        } else {
            1e-3
        };
        // Two extra steps reach the first touchdown of leg A wherever the section lies.
        let n_steps = s.periods * stride + 2;
        let mut tracer = Tracer::new(dt, true, g.section);
        gaitlab_runtime::gait::simulate_steps_observed(
            &walker,
            &gait.fixed_point.point,
            n_steps,
            &opts.sim,
            &mut tracer,
        )
        .map_err(|e| AppError::Gait(e.into()))?;
        let touchdowns: Vec<&Boundary> = tracer
            .boundaries
            .iter()
            .filter(|b| (b.mode, b.guard) == g.touchdown)
            .collect();
        let first = touchdowns
            .iter()
            .position(|b| b.legs.leg_in_role(1) == 0)
            .ok_or(AppError::NoTouchdown)?;
        let start = touchdowns[first];
        let end = touchdowns
            .get(first + s.periods * stride)
            .ok_or(AppError::WindowNotReached)?;
        let (t0, p0, p1) = (start.t, start.piece, end.piece);
        let kept: Vec<&Sample> = tracer
            .samples
            .iter()
            .filter(|x| x.piece >= p0 && x.piece < p1)
            .collect();
        let step0 = kept.first().map(|x| x.step).unwrap_or(0);
        let mut rows = Vec::new();
        for x in &kept {
            for leg in 0..2 {
                if let Some(l) = leg_state(&walker, &geo, x, leg) {
                    rows.push(Row {
                        t: x.t - t0,
                        leg,
                        stance: l.on_ground,
                        angle: l.angle,
                        rate: l.rate,
                        length: l.length,
                        step: x.step - step0 + 1,
                        piece: x.piece,
                    });
                }
            }
        }
        let mut output = Output::create(&self.ctx.out)?;
        let mut csv = CsvText::new([
            "time",
            "leg",
            "stance",
            "angle",
            "angle_rate",
            "length",
            "step",
        ]);
        for r in &rows {
            csv.row([
                num(r.t),
                geo.names[r.leg].into(),
                r.stance.to_string(),
                num(r.angle),
                num(r.rate),
                num(r.length),
                r.step.to_string(),
            ]);
        }
        output.write(CSV_NAME, csv.finish().as_bytes())?;
        let title = format!(
            "{}: phase portrait, {} period{} ({} steps)",
            info.name,
            s.periods,
            if s.periods == 1 { "" } else { "s" },
            s.periods * stride,
        );
        output.draw(&s.figure, |p| figure(&rows, &geo, &title, p))?;
        let manifest = Manifest {
            threads: 1,
            seconds: run.seconds(),
            outputs: vec![CSV_NAME.into(), s.figure.clone()],
            rows: Some(rows.len()),
            ..Manifest::new("phase", info, &params, s, self.ctx.seed, None, 0..1, 1)?
        };
        output.finish(MANIFEST, &manifest)?;
        let _ = writeln!(
            self.out,
            "phase portrait of {} ({} gait, period {}): {} samples over {:.4} s -> {}",
            info.name,
            if gait.stable { "stable" } else { "UNSTABLE" },
            gait.period,
            rows.len(),
            end.t - t0,
            self.ctx.out.display()
        );
        Ok(())
    }
}

/// The points of one (leg, stance) series: pieces separated by NaN, so that lines are never
/// joined across an event nor across the other phase of the leg.
fn series_points(
    rows: &[Row],
    leg: usize,
    stance: bool,
    f: impl Fn(&Row) -> (f64, f64),
) -> Vec<(f64, f64)> {
    let mut pts = Vec::new();
    let mut last: Option<usize> = None;
    for r in rows.iter().filter(|r| r.leg == leg) {
        if r.stance != stance {
            last = None;
            continue;
        }
        if last != Some(r.piece) && !pts.is_empty() {
            pts.push((f64::NAN, f64::NAN));
        }
        pts.push(f(r));
        last = Some(r.piece);
    }
    pts
}

fn figure(
    rows: &[Row],
    geo: &Geometry,
    title: &str,
    path: &std::path::Path,
) -> Result<(), AppError> {
    use gaitlab_plot::{Color, Panel, Series, Style};
    let colors = [Color::Blue, Color::Red];
    let mut phase = Panel::new(
        "leg angle against its rate",
        "leg angle from the slope normal [rad]",
        "angular velocity [rad/s]",
    );
    let mut length = Panel::new("leg length", "time [s]", "leg length [m]");
    for (leg, &color) in colors.iter().enumerate() {
        for (stance, style, what) in [
            (true, Style::Solid, "stance"),
            (false, Style::Dotted, "swing"),
        ] {
            let pts = series_points(rows, leg, stance, |r| (r.angle, r.rate));
            if pts.is_empty() {
                continue;
            }
            let label = format!("leg {} {what}", geo.names[leg]);
            phase = phase.with_series(Series::new(label.clone(), color, style, pts));
            let pts = series_points(rows, leg, stance, |r| (r.t, r.length));
            length = length.with_series(Series::new(label, color, style, pts));
        }
    }
    // The states just before and after each event, where consecutive rows of a leg change
    // piece: the jumps of the rates at impacts.
    let mut marks = Vec::new();
    for leg in 0..2 {
        let legs: Vec<&Row> = rows.iter().filter(|r| r.leg == leg).collect();
        for w in legs.windows(2) {
            if w[0].piece != w[1].piece && (w[1].t - w[0].t).abs() < 1e-12 {
                marks.push((w[0].angle, w[0].rate));
                marks.push((w[1].angle, w[1].rate));
            }
        }
    }
    if !marks.is_empty() {
        phase = phase.with_series(Series::new(
            "before and after events",
            Color::Black,
            Style::Points,
            marks,
        ));
    }
    let mut panels = vec![phase];
    let (lo, hi) = rows
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| {
            (a.min(r.length), b.max(r.length))
        });
    if hi - lo > 1e-9 * hi.abs().max(1.0) {
        panels.push(length);
    }
    let cols = panels.len();
    gaitlab_plot::figure(path, title, &panels, cols)?;
    Ok(())
}

/// `gaitlab phase`: writes `phase.csv`, the figure and `manifest.json` into `ctx.out`.
///
/// `phase.csv` has one row per sample and modelled leg: `time` (from the touchdown of leg A
/// that starts the window), `leg` (its name), `stance` (the foot is on the ground), `angle`
/// [rad], `angle_rate` [rad/s], `length` [m] (see the module documentation) and `step`
/// (1-based within the window; steps end at the gait's section event). Samples lie on a uniform
/// grid of 500 per mean step time, plus the states just before and just after every event
/// (two rows at the same time: the rates jump at impacts).
pub fn phase(
    name: &str,
    s: &PhaseSettings,
    ctx: &StudyCtx,
    out: &mut dyn Write,
) -> Result<(), AppError> {
    bundled_model(name)?.phase(Phase { s, ctx, out })
}

//! `gaitlab basin`: the basin of attraction of the walker's gait over a 2-D slice of initial
//! states (thesis future work; Schwab & Wisse 2001).
//!
//! * The gait is found first ([`app::find_gait`]): its fixed point x* (leg A in stance) and its
//!   periodic orbit (the section points of one full stride, both stance legs).
//! * The slice goes through x*: the two named components of the start mode's free state
//!   (`theta1`, `theta1_dot`, ...) take the grid values, all others stay at x*. For
//!   conservative walkers (an energy parameter, e.g. slip's `E`) the velocities of each
//!   initial state are rescaled to the walker's energy ([`with_energy`]); where that is
//!   impossible (the configuration's potential energy exceeds it, or no velocity to scale) the
//!   cell is `invalid`. The CSV lists the grid values, before any rescaling.
//! * Tasks are the cells in row-major order (the second axis fastest), run in chunks of
//!   [`CHUNK`] consecutive cells (one rayon task each). The cells of a chunk are simulated
//!   step by step through one [`BatchSimulator`] ([`LANES`] walkers in lockstep, a queue
//!   feeding the lanes; `gaitlab_runtime::batch`); each cell starts as a fresh scalar
//!   `Simulator` would (no step-size hint carried over from other cells) and the lanes are
//!   independent, so an outcome does not depend on the chunking, the lane or the thread
//!   count. Up to `max_steps` steps:
//!   `converges` when a section state comes within 1e-6 of a point of the periodic orbit with
//!   the same stance leg — ‖x − x_orbit‖∞ ≤ 1e-6 · max(1, ‖x_orbit‖∞), checked from the
//!   initial state on (step 0) — recording the number of steps; `falls` when the simulation
//!   fails, recording the step it failed in (from 1) and the kind (`fell`, `step too long`,
//!   `other`); `wanders` otherwise.
//! * `basin.csv`: `<coord1>,<coord2>,outcome,steps,detail` (`detail`: the kind of fall, or the
//!   reason a cell is invalid).
//! * The figure, drawn from the CSV text: a heat map (first axis on x) with the categories
//!   `converges in 0-5 steps`, `6-10`, `11-20`, `> 20` (greens, darker is faster), `falls`
//!   (white), `wanders` (orange) and `invalid` (grey); only categories that occur are listed.

use std::io::Write;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use gaitlab_plot::{Category, Color};
use gaitlab_runtime::batch::{BatchSimulator, Flow};
use gaitlab_runtime::error::{GaitError, SimError};
use gaitlab_runtime::gait::{self, SectionPoint, section_state, simulate_steps, with_energy};
use gaitlab_runtime::hybrid::{HybridState, SimOptions};
use gaitlab_runtime::model::{LegAssignment, Model, ModelInfo};
use gaitlab_runtime::walker::Walker;
use serde::{Deserialize, Serialize};

use super::axis::{check_axis, increasing, unravel};
use super::merge::{Column, ShardKind, merge_shards, model_of, write_merged};
use super::output::{Figures, Origin, Output, StudyCsv, check_figure};
use super::table::{CsvText, Table, num, sanitize};
use super::{Control, Manifest, Run, StudyCtx, Vary, run_chunks_with};
use crate::app::{self, AppError, WalkOptions};
use crate::model_ops::bundled_model;
use crate::settings::DEFAULTS;

/// Default number of steps simulated from each initial state: [`DEFAULTS`]`.max_steps`.
pub const DEFAULT_MAX_STEPS: usize = DEFAULTS.max_steps;
/// The figure's file name inside the output directory.
pub const DEFAULT_FIGURE: &str = "basin.svg";
/// Relative distance (max-norm) to the periodic orbit at which a state has converged.
pub const CONVERGED: f64 = 1e-6;
pub const CSV_NAME: &str = "basin.csv";
/// Cells per batch: each chunk of consecutive cells is one rayon task and one
/// [`BatchSimulator`] run (the outcomes do not depend on it: lanes are independent).
const CHUNK: usize = 64;
/// Lanes of the batch simulator.
const LANES: usize = 8;
/// The outcomes of a cell, in the order of the run summary.
const OUTCOMES: [&str; 5] = ["converges", "falls", "wanders", "invalid", "not run"];
/// The shards of a basin: one CSV row per cell.
const SHARDS: ShardKind = ShardKind {
    command: "basin",
    csv: CSV_NAME,
    task: "cell",
    one_row_per_task: true,
    columns: &[
        ("outcome", Column::Choice(&OUTCOMES)),
        ("steps", Column::OptCount),
        ("detail", Column::Text),
    ],
};

/// One axis of the grid of initial states: `NAME=START:STOP:COUNT`, NAME a free coordinate of
/// the gait's start mode or its velocity `<coord>_dot`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BasinAxis {
    pub coord: String,
    pub start: f64,
    pub stop: f64,
    pub count: usize,
}

/// The names of the free state components at the section (positions, then velocities).
pub fn state_components(info: &ModelInfo) -> Vec<String> {
    let Some(g) = info.gait else { return vec![] };
    let free = info.modes[g.start_mode].free;
    let names = free.iter().map(|&i| info.coordinates[i].name.to_string());
    names
        .clone()
        .chain(names.map(|n| format!("{n}_dot")))
        .collect()
}

/// Index of a named component in the section's free state, or an error listing the valid names.
pub fn component_index(info: &ModelInfo, name: &str) -> Result<usize, AppError> {
    let names = state_components(info);
    names.iter().position(|n| n == name).ok_or_else(|| {
        let mode = info
            .gait
            .map(|g| info.modes[g.start_mode].name)
            .unwrap_or("?");
        AppError::NotFreeComponent {
            name: name.into(),
            model: info.name,
            mode,
            names: names.clone(),
        }
    })
}

impl BasinAxis {
    /// The axis of a parsed `--grid` argument, resolved against the model's state and units
    /// (the errors of [`BasinAxis::parse`]).
    pub fn resolve(info: &ModelInfo, arg: &super::RangeArg) -> Result<BasinAxis, AppError> {
        BasinAxis::parse(info, &arg.text)
    }

    /// Parses `NAME=START:STOP:COUNT` (values may carry the coordinate's units, e.g. `deg`;
    /// velocities `deg/s`).
    pub fn parse(info: &ModelInfo, s: &str) -> Result<BasinAxis, AppError> {
        let bad = || AppError::Syntax {
            flag: "--grid",
            value: s.into(),
            expected: "NAME=START:STOP:COUNT, e.g. --grid theta1=-0.5:-0.2:64".into(),
        };
        let bad_value = |e: &dyn std::fmt::Display| AppError::BadValue {
            flag: "--grid",
            value: s.into(),
            reason: e.to_string(),
        };
        let (name, rest) = s.split_once('=').ok_or_else(bad)?;
        let name = name.trim();
        let k = component_index(info, name).map_err(|e| bad_value(&e))?;
        let g = info.gait.expect("a [gait] section");
        let free = info.modes[g.start_mode].free;
        let nf = free.len();
        let unit = info.coordinates[free[k % nf]].unit;
        let velocity = k >= nf;
        let parts: Vec<&str> = rest.split(':').collect();
        if parts.len() != 3 {
            return Err(bad());
        }
        let parse = |t: &str| {
            let t = t.trim();
            let t = if velocity {
                t.strip_suffix("/s").unwrap_or(t)
            } else {
                t
            };
            crate::units::parse_value(t, unit).map_err(|e| bad_value(&e))
        };
        let (start, stop) = (parse(parts[0])?, parse(parts[1])?);
        let count: usize = parts[2].trim().parse().map_err(|_| bad())?;
        let axis = BasinAxis {
            coord: name.into(),
            start,
            stop,
            count,
        };
        check_axis(&format!("`--grid {s}`"), start, stop, count)?;
        Ok(axis)
    }

    /// The values, evenly spaced, both ends included (as [`Vary::values`]).
    pub fn values(&self) -> Vec<f64> {
        Vary {
            name: self.coord.clone(),
            start: self.start,
            stop: self.stop,
            count: self.count,
        }
        .values()
    }
}

/// Settings of a basin study (recorded in its manifest).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct BasinSettings {
    pub axes: [BasinAxis; 2],
    /// Steps simulated from each initial state (default [`DEFAULT_MAX_STEPS`]).
    pub max_steps: usize,
    /// `NAME=VALUE` parameter overrides.
    pub sets: Vec<String>,
    /// Integration tolerance (relative and absolute).
    pub tol: f64,
    /// Figure file name inside the output directory (`.svg` or `.png`).
    pub figure: String,
}

/// The outcome of one initial state.
#[derive(Clone, Debug, PartialEq)]
enum Outcome {
    Converges(usize),
    Falls(usize, &'static str),
    Wanders(usize),
    Invalid(String),
    NotRun,
}

impl Outcome {
    fn fields(&self) -> (&'static str, String, String) {
        match self {
            Outcome::Converges(n) => ("converges", n.to_string(), String::new()),
            Outcome::Falls(n, kind) => ("falls", n.to_string(), kind.to_string()),
            Outcome::Wanders(n) => ("wanders", n.to_string(), String::new()),
            Outcome::Invalid(m) => ("invalid", String::new(), sanitize(m)),
            Outcome::NotRun => ("not run", String::new(), "interrupted".into()),
        }
    }
}

fn fall_kind(e: &SimError) -> &'static str {
    match e {
        SimError::Fell { .. } => "fell",
        SimError::StepTooLong { .. } => "step too long",
        _ => "other",
    }
}

/// The periodic orbit at the section: its points with their leg assignments.
struct Orbit {
    points: Vec<(LegAssignment, Vec<f64>, f64)>,
}

impl Orbit {
    fn new(points: &[SectionPoint]) -> Orbit {
        Orbit {
            points: points
                .iter()
                .map(|p| {
                    let scale = p.x.iter().fold(1.0f64, |m, v| m.max(v.abs()));
                    (p.legs, p.x.clone(), CONVERGED * scale)
                })
                .collect(),
        }
    }

    /// Whether the free state `get(k)` (k over the free state) with `legs` in stance is near
    /// the orbit.
    fn near(&self, legs: LegAssignment, get: impl Fn(usize) -> f64) -> bool {
        self.points.iter().any(|(l, x, tol)| {
            *l == legs
                && x.iter()
                    .enumerate()
                    .all(|(k, v)| (get(k) - v).abs() <= *tol)
        })
    }

    fn near_state(&self, st: &HybridState, free: &[usize]) -> bool {
        let nf = free.len();
        self.near(st.legs, |k| {
            if k < nf {
                st.q[free[k]]
            } else {
                st.qd[free[k - nf]]
            }
        })
    }
}

/// Everything a cell needs, shared by all cells.
struct Slice<'w, M: Model> {
    walker: &'w Walker<M>,
    xstar: SectionPoint,
    comps: [usize; 2],
    energy: Option<f64>,
    orbit: Orbit,
    max_steps: usize,
    opts: SimOptions,
}

impl<M: Model> Slice<'_, M> {
    /// The outcomes of a chunk of cells (grid values `cells`), the cells that need a
    /// simulation run together through one [`BatchSimulator`]. A panic makes every cell of
    /// the chunk `invalid` (internal error).
    fn chunk(&self, cells: &[[f64; 2]]) -> Vec<Outcome> {
        catch_unwind(AssertUnwindSafe(|| self.chunk_inner(cells))).unwrap_or_else(|e| {
            let msg = e
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            let o = Outcome::Invalid(format!("internal error ({msg})"));
            vec![o; cells.len()]
        })
    }

    /// The start of a cell: `Err` with its outcome when it needs no simulation (invalid, or
    /// already on the orbit at step 0), else the hybrid state at the section.
    fn prepare(&self, v: [f64; 2]) -> Result<HybridState, Outcome> {
        let w = self.walker;
        let mut p = self.xstar.clone();
        p.x[self.comps[0]] = v[0];
        p.x[self.comps[1]] = v[1];
        if let Some(e) = self.energy {
            match with_energy(w, &p, e) {
                Ok(q) => p = q,
                Err(m) => return Err(Outcome::Invalid(m.to_string())),
            }
        }
        if self.orbit.near(p.legs, |k| p.x[k]) {
            return Err(Outcome::Converges(0));
        }
        Ok(section_state(w, &p, &w.guess_q))
    }

    fn chunk_inner(&self, cells: &[[f64; 2]]) -> Vec<Outcome> {
        let w = self.walker;
        let info = w.info;
        let free = info.modes[info.gait.expect("gait").start_mode].free;
        let mut out: Vec<Option<Outcome>> = vec![None; cells.len()];
        let (mut starts, mut which) = (vec![], vec![]);
        for (i, &v) in cells.iter().enumerate() {
            match self.prepare(v) {
                Ok(st) => {
                    starts.push(st);
                    which.push(i);
                }
                Err(o) => out[i] = Some(o),
            }
        }
        let mut sim = match BatchSimulator::<M, LANES>::new(w, self.opts.clone()) {
            Ok(sim) => sim,
            Err(e) => return vec![Outcome::Invalid(e.to_string()); cells.len()],
        };
        let mut found: Vec<Option<Outcome>> = vec![None; starts.len()];
        let ends = sim.run(&starts, |t, st| {
            let k = st.step - starts[t].step;
            if self.orbit.near_state(st, free) {
                found[t] = Some(Outcome::Converges(k));
            } else if k >= self.max_steps {
                found[t] = Some(Outcome::Wanders(self.max_steps));
            } else {
                return Flow::Continue;
            }
            Flow::Stop
        });
        for (end, i) in ends.into_iter().zip(which) {
            out[i] = Some(match end.error {
                Some(e) => {
                    Outcome::Falls(end.state.step - starts[end.task].step + 1, fall_kind(&e))
                }
                None => found[end.task]
                    .take()
                    .expect("a stopped task has its outcome"),
            });
        }
        out.into_iter()
            .map(|o| o.expect("every cell has an outcome"))
            .collect()
    }
}

fn validate(info: &ModelInfo, s: &BasinSettings) -> Result<[usize; 2], AppError> {
    let c0 = component_index(info, &s.axes[0].coord)?;
    let c1 = component_index(info, &s.axes[1].coord)?;
    if c0 == c1 {
        return Err(AppError::SameGridAxis(s.axes[0].coord.clone()));
    }
    for a in &s.axes {
        check_axis(
            &format!("grid axis `{}`", a.coord),
            a.start,
            a.stop,
            a.count,
        )?;
    }
    if s.max_steps == 0 {
        return Err(AppError::Zero {
            flag: "`--max-steps`",
        });
    }
    check_figure(&s.figure, Origin::Flag("--figure"))?;
    Ok([c0, c1])
}

pub struct Basin<'a> {
    pub settings: &'a BasinSettings,
    pub ctx: &'a StudyCtx,
    /// Cancel flag and progress counts of this run ([`Control`]).
    pub control: &'a Control,
    pub out: &'a mut dyn Write,
}

impl Basin<'_> {
    /// Runs the request on the model `m` (see [`crate::model_ops::ModelOps`]).
    pub(crate) fn run<M: Model>(self, m: M) -> Result<(), AppError> {
        let run = Run::start();
        let info = m.info();
        let s = self.settings;
        let comps = validate(info, s)?;
        let base = app::parameters(info, &s.sets)?;
        let walker = Walker::new(m.clone(), base.clone())?;
        let wopts = WalkOptions::default().with_tol(s.tol);
        let g = app::find_gait(&walker, &wopts)?;
        self.control.check()?;
        // One full stride: both legs in stance at least once.
        let n = if g.period % 2 == 1 {
            2 * g.period
        } else {
            g.period
        };
        let stride = simulate_steps(&walker, &g.fixed_point.point, n - 1, &wopts.sim)
            .map_err(GaitError::from)?;
        let slice = Slice {
            walker: &walker,
            xstar: g.fixed_point.point.clone(),
            comps,
            energy: gait::target_energy(&walker),
            orbit: Orbit::new(&stride.points),
            max_steps: s.max_steps,
            opts: wopts.sim.clone(),
        };
        let values = [s.axes[0].values(), s.axes[1].values()];
        let counts = [s.axes[0].count, s.axes[1].count];
        let total = counts[0] * counts[1];
        let range = self.ctx.shard.map(|sh| sh.slice(total)).unwrap_or(0..total);
        let output = Output::create(&self.ctx.out)?;
        let at = |i: usize| {
            let idx = unravel(i, &counts);
            [values[0][idx[0]], values[1][idx[1]]]
        };
        let tasks: Vec<usize> = range.clone().collect();
        let outcomes = run_chunks_with(
            &tasks,
            CHUNK,
            "basin",
            self.ctx.progress,
            self.control,
            |c| slice.chunk(&c.iter().map(|&i| at(i)).collect::<Vec<_>>()),
        )?;
        let complete = outcomes.iter().all(|o| o.is_some());
        let mut csv = CsvText::new(columns(&s.axes[0].coord, &s.axes[1].coord));
        for (&i, o) in tasks.iter().zip(&outcomes) {
            let [a, b] = at(i);
            let (outcome, steps, detail) = o.as_ref().unwrap_or(&Outcome::NotRun).fields();
            csv.row([num(a), num(b), outcome.into(), steps, detail]);
        }
        let csv = csv.finish();
        let manifest = Manifest {
            complete,
            ..Manifest::new(
                "basin",
                info,
                &base,
                s,
                self.ctx.seed,
                self.ctx.shard,
                range.clone(),
                total,
            )?
        };
        let figure = |o: &mut Output| draw_figure(o, &csv, s, info.name);
        output.study(
            StudyCsv {
                name: CSV_NAME,
                text: &csv,
                rows: tasks.len(),
            },
            self.ctx.shard.is_none().then_some(&figure as Figures),
            manifest,
            Some(&run),
        )?;
        let counts_text: Vec<String> = outcome_counts(&csv)
            .iter()
            .map(|(o, n)| format!("{n} {o}"))
            .collect();
        let names = state_components(info);
        let fp: Vec<String> = names
            .iter()
            .zip(&g.fixed_point.point.x)
            .map(|(n, v)| format!("{n} = {v:.6}"))
            .collect();
        let _ = writeln!(
            self.out,
            "basin of the period-{} {} gait of {} ({}) over {} × {} ({} of {} cells{}): {} in {:.2} s -> {}",
            g.period,
            if g.stable { "stable" } else { "unstable" },
            info.name,
            fp.join(", "),
            s.axes[0].coord,
            s.axes[1].coord,
            range.len(),
            total,
            if complete { "" } else { ", interrupted" },
            counts_text.join(", "),
            run.seconds(),
            self.ctx.out.display()
        );
        Ok(())
    }
}

fn columns<'a>(a: &'a str, b: &'a str) -> [&'a str; 5] {
    [a, b, "outcome", "steps", "detail"]
}

/// The CSV header of a basin over two state components (without a line break).
pub fn csv_header(a: &str, b: &str) -> String {
    columns(a, b).join(",")
}

/// `gaitlab basin`: writes `basin.csv`, the figure (unsharded runs only) and `manifest.json`
/// into `ctx.out`.
pub fn basin(
    name: &str,
    settings: &BasinSettings,
    ctx: &StudyCtx,
    out: &mut dyn Write,
) -> Result<(), AppError> {
    basin_with(name, settings, ctx, &Control::default(), out)
}

/// [`basin`] under a [`Control`]: the caller can follow its progress and cancel it (then it
/// returns [`AppError::Cancelled`] and writes no outputs).
pub fn basin_with(
    name: &str,
    settings: &BasinSettings,
    ctx: &StudyCtx,
    control: &Control,
    out: &mut dyn Write,
) -> Result<(), AppError> {
    crate::validate::basin(settings)?;
    bundled_model(name)?.basin(Basin {
        settings,
        ctx,
        control,
        out,
    })
}

/// How many cells of a basin CSV have each outcome (`converges`, `falls`, `wanders`,
/// `invalid`, `not run`), in that order, omitting outcomes that do not occur.
pub fn outcome_counts(csv: &str) -> Vec<(String, usize)> {
    let mut n = [0usize; 5];
    for r in Table::parse(csv).rows {
        if let Some(k) = r.get(2).and_then(|o| OUTCOMES.iter().position(|x| *x == o)) {
            n[k] += 1;
        }
    }
    OUTCOMES
        .iter()
        .zip(n)
        .filter(|(_, c)| *c > 0)
        .map(|(o, c)| (o.to_string(), c))
        .collect()
}

/// The categories of the basin figure, in legend order.
const CATEGORIES: [(&str, Color); 7] = [
    ("converges in 0-5 steps", Color::Rgb(0x00, 0x5a, 0x32)),
    ("converges in 6-10 steps", Color::Rgb(0x23, 0x8b, 0x45)),
    ("converges in 11-20 steps", Color::Rgb(0x74, 0xc4, 0x76)),
    ("converges in > 20 steps", Color::Rgb(0xc7, 0xe9, 0xc0)),
    ("falls", Color::Rgb(0xff, 0xff, 0xff)),
    ("wanders", Color::Orange),
    ("invalid", Color::Gray),
];

fn category_of(outcome: &str, steps: &str) -> Option<usize> {
    match outcome {
        "converges" => {
            let n: usize = steps.parse().ok()?;
            Some(match n {
                0..=5 => 0,
                6..=10 => 1,
                11..=20 => 2,
                _ => 3,
            })
        }
        "falls" => Some(4),
        "wanders" => Some(5),
        "invalid" => Some(6),
        _ => None,
    }
}

fn coord_unit(model: &str, coord: &str) -> String {
    let Some(info) = app::info(model) else {
        return String::new();
    };
    let (name, dot) = match coord.strip_suffix("_dot") {
        Some(n) if info.coord_index(coord).is_none() => (n, true),
        _ => (coord, false),
    };
    match info.coord_index(name) {
        Some(i) => {
            let u = info.coordinates[i].unit;
            if dot { format!("{u}/s") } else { u.into() }
        }
        None => String::new(),
    }
}

/// Draws the basin figure from the CSV text.
pub fn basin_figure(
    csv: &str,
    s: &BasinSettings,
    model: &str,
    path: &Path,
) -> Result<(), AppError> {
    let (nx, ny) = (s.axes[0].count, s.axes[1].count);
    let classes: Vec<Option<usize>> = Table::parse(csv)
        .rows
        .iter()
        .map(|f| category_of(f.get(2).unwrap_or(""), f.get(3).unwrap_or("")))
        .collect();
    if classes.len() != nx * ny {
        return Err(AppError::CsvRows {
            file: CSV_NAME,
            rows: classes.len(),
            cells: nx * ny,
        });
    }
    let mut used = [false; CATEGORIES.len()];
    for c in classes.iter().flatten() {
        used[*c] = true;
    }
    // Legend index of each used category.
    let mut index = [None; CATEGORIES.len()];
    let mut legend = Vec::new();
    for (k, (label, color)) in CATEGORIES.iter().enumerate() {
        if used[k] {
            index[k] = Some(legend.len());
            legend.push(Category::new(*label, *color));
        }
    }
    let (xs, xf) = increasing(s.axes[0].values());
    let (ys, yf) = increasing(s.axes[1].values());
    let mut cells = vec![None; nx * ny];
    for (r, c) in classes.iter().enumerate() {
        let (i0, i1) = (r / ny, r % ny);
        let ix = if xf { nx - 1 - i0 } else { i0 };
        let iy = if yf { ny - 1 - i1 } else { i1 };
        cells[iy * nx + ix] = c.and_then(|c| index[c]);
    }
    let label = |c: &str| {
        let u = coord_unit(model, c);
        if u.is_empty() {
            c.to_string()
        } else {
            format!("{c} [{u}]")
        }
    };
    gaitlab_plot::heatmap(
        path,
        &format!("{model}: basin of attraction ({} steps)", s.max_steps),
        &label(&s.axes[0].coord),
        &label(&s.axes[1].coord),
        &xs,
        &ys,
        &cells,
        &legend,
    )?;
    Ok(())
}

/// Draws the basin figure of the CSV text `csv` into `o`.
fn draw_figure(
    o: &mut Output,
    csv: &str,
    s: &BasinSettings,
    model: &str,
) -> Result<Vec<String>, AppError> {
    o.draw(&s.figure, |p| basin_figure(csv, s, model, p))?;
    Ok(vec![s.figure.clone()])
}

/// Merges basin shards (the directories of `--shard K/N` runs) into `out`: the CSV, figure
/// and manifest a single run writes.
pub fn merge_basins(dirs: &[PathBuf], out: &Path, w: &mut dyn Write) -> Result<(), AppError> {
    let merged = merge_shards(dirs, out, SHARDS)?;
    let settings: BasinSettings = merged.settings()?;
    merged.check_figure(&settings.figure)?;
    let model = model_of(&merged.first);
    write_merged(out, &merged, SHARDS, &|o| {
        draw_figure(o, &merged.csv, &settings, &model)
    })?;
    let counts: Vec<String> = outcome_counts(&merged.csv)
        .iter()
        .map(|(o, n)| format!("{n} {o}"))
        .collect();
    let _ = writeln!(
        w,
        "merged {} shards of the basin of {model} into {}: {}",
        dirs.len(),
        out.display(),
        counts.join(", ")
    );
    Ok(())
}

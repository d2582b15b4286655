//! `gaitlab domain`: the stable-walking region over two or three parameters, classified by the
//! number of vertical GRF peaks (thesis figs 4-8, 5-6).
//!
//! * Tasks are the grid cells in row-major order (the last `--vary` varies fastest); a shard is
//!   a contiguous slice of that order ([`Shard::slice`]).
//! * Each cell is independent of every other: the walker at the cell's parameters (invalid
//!   parameters give the status `invalid: <message>`), its gait found by [`app::find_gait`]
//!   (Newton from the spec's guess, a long run, continuation from the spec's defaults), its
//!   stability, period and — for walkers with double support — the number of vertical GRF peaks
//!   of leg A's stance.
//! * `domain.csv`: one row per cell: the varied parameters (SI units), `status` (`walks`,
//!   `unstable`, `no gait: …`, `invalid: …`; commas in messages are replaced by `;`), `stable`,
//!   `period`, `grf_peaks`, `speed` and `step_length` (means over the reported steps), `fy1`,
//!   `fy2` (GRF peaks of leg A's stance).
//! * Figures are drawn from the CSV text (so merged shards reproduce a single run byte for
//!   byte): a categorical heat map with the first `--vary` on the x axis and the second on the
//!   y axis (angles shown in degrees). Categories: `N peaks` for each peak count seen among the
//!   stable gaits (2 peaks green), or `stable period p` for walkers without GRF peaks (pw),
//!   then `no stable gait` (white: unstable or no gait) and `invalid parameters` (grey).
//!   With a third `--vary`, one heat map per value of the third parameter: the figure name
//!   with `_slice_<k>` before its extension (`domain_slice_1.svg`, …, k from 1), each with
//!   the same legend (categories of the whole grid) and the slice's value in its title.

use std::io::Write;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use gaitlab_plot::{Category, Color};
use gaitlab_runtime::error::GaitError;
use gaitlab_runtime::model::{Model, ModelInfo};
use gaitlab_runtime::walker::Walker;
use serde::{Deserialize, Serialize};

use super::axis::{check_axis, display_axis, display_unit, increasing, param_unit, unravel};
use super::merge::{Column, ShardKind, merge_shards, model_of, write_merged};
use super::output::{Figures, Origin, Output, StudyCsv, check_figure};
use super::table::{CsvText, Table, num, opt, opt_num, sanitize};
use super::{Control, Manifest, Run, StudyCtx, Vary, run_tasks_with};
use crate::app::{self, AppError, WalkOptions};
use crate::model_ops::bundled_model;

/// Settings of a domain study (recorded in its manifest).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct DomainSettings {
    /// Two or three varied parameters; the last varies fastest in the task order.
    pub vary: Vec<Vary>,
    /// `NAME=VALUE` overrides of the other parameters.
    pub sets: Vec<String>,
    /// Integration tolerance (relative and absolute).
    pub tol: f64,
    /// Figure file name inside the output directory (`.svg` or `.png`); with three varied
    /// parameters the slices are `<stem>_slice_<k>.<ext>`.
    pub figure: String,
}

/// What happened at one grid cell; its `Display` is the CSV's `status` text.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum CellStatus {
    /// A stable gait (`walks`).
    Walks,
    /// A gait, unstable (`unstable`).
    Unstable,
    /// No gait was found (`no gait: <why>`).
    NoGait(String),
    /// The parameters are invalid (`invalid: <why>`).
    Invalid(String),
    /// Not run because the study was interrupted (`not run: interrupted`).
    #[default]
    NotRun,
}

impl std::fmt::Display for CellStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CellStatus::Walks => f.write_str("walks"),
            CellStatus::Unstable => f.write_str("unstable"),
            CellStatus::NoGait(why) => write!(f, "no gait: {why}"),
            CellStatus::Invalid(why) => write!(f, "invalid: {why}"),
            CellStatus::NotRun => f.write_str("not run: interrupted"),
        }
    }
}

impl CellStatus {
    /// The status of a CSV `status` field (its reason as written, with `;` for commas).
    pub fn from_csv(text: &str) -> CellStatus {
        match text {
            "walks" => CellStatus::Walks,
            "unstable" => CellStatus::Unstable,
            t if t.starts_with("invalid") => {
                CellStatus::Invalid(t.strip_prefix("invalid: ").unwrap_or_default().to_string())
            }
            t if t.starts_with("not run") => CellStatus::NotRun,
            t => CellStatus::NoGait(t.strip_prefix("no gait: ").unwrap_or(t).to_string()),
        }
    }

    /// The column of the run summary it is counted in (walk, unstable, no gait, invalid);
    /// `None` for cells not run.
    fn summary_column(&self) -> Option<usize> {
        match self {
            CellStatus::Walks => Some(0),
            CellStatus::Unstable => Some(1),
            CellStatus::NoGait(_) => Some(2),
            CellStatus::Invalid(_) => Some(3),
            CellStatus::NotRun => None,
        }
    }
}

/// The result of one grid cell.
#[derive(Clone, Debug, Default, PartialEq)]
struct Cell {
    status: CellStatus,
    stable: Option<bool>,
    period: Option<usize>,
    grf_peaks: Option<usize>,
    speed: Option<f64>,
    step_length: Option<f64>,
    fy1: Option<f64>,
    fy2: Option<f64>,
}

impl Cell {
    fn status(s: CellStatus) -> Cell {
        Cell {
            status: s,
            ..Cell::default()
        }
    }
}

pub const CSV_NAME: &str = "domain.csv";
/// The figure's file name inside the output directory.
pub const DEFAULT_FIGURE: &str = "domain.svg";
/// The shards of a domain: one CSV row per cell.
const SHARDS: ShardKind = ShardKind {
    command: "domain",
    csv: CSV_NAME,
    task: "cell",
    one_row_per_task: true,
    columns: &[
        ("status", Column::Text),
        ("stable", Column::OptBool),
        ("period", Column::OptCount),
        ("grf_peaks", Column::OptCount),
        ("speed", Column::OptNumber),
        ("step_length", Column::OptNumber),
        ("fy1", Column::OptNumber),
        ("fy2", Column::OptNumber),
    ],
};
const COLUMNS: [&str; 8] = [
    "status",
    "stable",
    "period",
    "grf_peaks",
    "speed",
    "step_length",
    "fy1",
    "fy2",
];

/// The column names of a domain over `names`.
fn columns<'a>(names: &[&'a str]) -> Vec<&'a str> {
    let mut h: Vec<&str> = names.to_vec();
    h.extend(COLUMNS);
    h
}

/// The CSV header of a domain over `names` (without a line break).
pub fn csv_header(names: &[&str]) -> String {
    columns(names).join(",")
}

fn row(values: &[f64], c: &Cell) -> Vec<String> {
    let mut f: Vec<String> = values.iter().map(|&v| num(v)).collect();
    f.push(sanitize(&c.status.to_string()));
    f.push(opt(c.stable));
    f.push(opt(c.period));
    f.push(opt(c.grf_peaks));
    for v in [c.speed, c.step_length, c.fy1, c.fy2] {
        f.push(opt_num(v));
    }
    f
}

fn validate(info: &ModelInfo, s: &DomainSettings) -> Result<(), AppError> {
    if !(2..=3).contains(&s.vary.len()) {
        return Err(AppError::DomainDimensions(s.vary.len()));
    }
    for (k, v) in s.vary.iter().enumerate() {
        let Some(t) = app::param_targets(info, &v.name) else {
            return Err(app::unknown_param(info, &v.name));
        };
        if s.vary[..k]
            .iter()
            .any(|u| u.targets(info).iter().any(|i| t.contains(i)))
        {
            return Err(AppError::VaryOverlap(v.name.clone()));
        }
        check_axis(&format!("`--vary {}`", v.name), v.start, v.stop, v.count)?;
    }
    check_figure(&s.figure, Origin::Flag("--figure"))?;
    Ok(())
}

/// The gait at one cell's parameters (never panics: a panic is reported as the cell's status).
fn domain_cell<M: Model>(m: &M, p: Vec<f64>, opts: &WalkOptions) -> Cell {
    catch_unwind(AssertUnwindSafe(|| domain_cell_inner(m, p, opts))).unwrap_or_else(|e| {
        let msg = e
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default();
        Cell::status(CellStatus::NoGait(format!("internal error ({msg})")))
    })
}

fn domain_cell_inner<M: Model>(m: &M, p: Vec<f64>, opts: &WalkOptions) -> Cell {
    let w = match Walker::new(m.clone(), p) {
        Ok(w) => w,
        Err(e) => return Cell::status(CellStatus::Invalid(e.to_string())),
    };
    let info = w.info;
    let g = match app::find_gait(&w, opts) {
        Ok(g) => g,
        Err(AppError::Params(e)) | Err(AppError::Gait(GaitError::Params(e))) => {
            return Cell::status(CellStatus::Invalid(e.to_string()));
        }
        Err(e) => return Cell::status(CellStatus::NoGait(e.to_string())),
    };
    let leg_a = info.legs.map(|l| l.names[0]).unwrap_or("A");
    let with_grf = info.gait.is_some_and(|g| g.liftoff.is_some());
    let a = g.steps.iter().find(|c| c.stance_leg == leg_a);
    let n = g.steps.len().max(1) as f64;
    let mean = |f: fn(&gaitlab_runtime::gait::StepCharacteristics) -> f64| {
        (!g.steps.is_empty()).then(|| g.steps.iter().map(f).sum::<f64>() / n)
    };
    Cell {
        status: if g.stable {
            CellStatus::Walks
        } else {
            CellStatus::Unstable
        },
        stable: Some(g.stable),
        period: Some(g.period),
        grf_peaks: if with_grf {
            a.and_then(|c| c.grf_peaks)
        } else {
            None
        },
        speed: mean(|c| c.speed),
        step_length: mean(|c| c.step_length),
        fy1: a.and_then(|c| c.fy1),
        fy2: a.and_then(|c| c.fy2),
    }
}

pub struct Domain<'a> {
    pub settings: &'a DomainSettings,
    pub ctx: &'a StudyCtx,
    /// Cancel flag and progress counts of this run ([`Control`]).
    pub control: &'a Control,
    pub out: &'a mut dyn Write,
}

impl Domain<'_> {
    /// Runs the request on the model `m` (see [`crate::model_ops::ModelOps`]).
    pub(crate) fn run<M: Model>(self, m: M) -> Result<(), AppError> {
        let run = Run::start();
        let info = m.info();
        let s = self.settings;
        validate(info, s)?;
        let base = app::parameters(info, &s.sets)?;
        let pis: Vec<Vec<usize>> = s.vary.iter().map(|v| v.targets(info)).collect();
        let axes: Vec<Vec<f64>> = s.vary.iter().map(Vary::values).collect();
        let counts: Vec<usize> = s.vary.iter().map(|v| v.count).collect();
        let total: usize = counts.iter().product();
        let range = self.ctx.shard.map(|sh| sh.slice(total)).unwrap_or(0..total);
        let wopts = WalkOptions::single_gait().with_tol(s.tol);
        let output = Output::create(&self.ctx.out)?;
        let values_at = |i: usize| -> Vec<f64> {
            unravel(i, &counts)
                .iter()
                .enumerate()
                .map(|(d, &k)| axes[d][k])
                .collect()
        };
        let tasks: Vec<usize> = range.clone().collect();
        let cells = run_tasks_with(&tasks, "domain", self.ctx.progress, self.control, |i| {
            let mut p = base.clone();
            for (d, v) in values_at(i).into_iter().enumerate() {
                for &k in &pis[d] {
                    p[k] = v;
                }
            }
            domain_cell(&m, p, &wopts)
        })?;
        let complete = cells.iter().all(|c| c.is_some());
        let names: Vec<&str> = s.vary.iter().map(|v| v.name.as_str()).collect();
        let mut csv = CsvText::new(columns(&names));
        let mut counted = [0usize; 4];
        for (&i, c) in tasks.iter().zip(&cells) {
            let c = c
                .clone()
                .unwrap_or_else(|| Cell::status(CellStatus::NotRun));
            if let Some(k) = c.status.summary_column() {
                counted[k] += 1;
            }
            csv.row(row(&values_at(i), &c));
        }
        let csv = csv.finish();
        let manifest = Manifest {
            complete,
            ..Manifest::new(
                "domain",
                info,
                &base,
                s,
                self.ctx.seed,
                self.ctx.shard,
                range.clone(),
                total,
            )?
        };
        let figures = |o: &mut Output| domain_figures(&csv, s, info.name, o);
        output.study(
            StudyCsv {
                name: CSV_NAME,
                text: &csv,
                rows: tasks.len(),
            },
            self.ctx.shard.is_none().then_some(&figures as Figures),
            manifest,
            Some(&run),
        )?;
        let _ = writeln!(
            self.out,
            "domain of {} over {} ({} of {} cells{}): {} walk, {} unstable, {} no gait, {} invalid in {:.2} s -> {}",
            info.name,
            names.join(" × "),
            range.len(),
            total,
            if complete { "" } else { ", interrupted" },
            counted[0],
            counted[1],
            counted[2],
            counted[3],
            run.seconds(),
            self.ctx.out.display()
        );
        Ok(())
    }
}

/// `gaitlab domain`: writes `domain.csv`, the figure(s) (unsharded runs only) and
/// `manifest.json` into `ctx.out`.
pub fn domain(
    name: &str,
    settings: &DomainSettings,
    ctx: &StudyCtx,
    out: &mut dyn Write,
) -> Result<(), AppError> {
    domain_with(name, settings, ctx, &Control::default(), out)
}

/// [`domain`] under a [`Control`]: the caller can follow its progress and cancel it (then it
/// returns [`AppError::Cancelled`] and writes no outputs).
pub fn domain_with(
    name: &str,
    settings: &DomainSettings,
    ctx: &StudyCtx,
    control: &Control,
    out: &mut dyn Write,
) -> Result<(), AppError> {
    crate::validate::domain(name, settings)?;
    bundled_model(name)?.domain(Domain {
        settings,
        ctx,
        control,
        out,
    })
}

/// The class of a CSV row, for the figure.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Class {
    Peaks(usize),
    Period(usize),
    NoStableGait,
    Invalid,
}

impl Class {
    fn label(self) -> String {
        match self {
            Class::Peaks(1) => "1 peak".into(),
            Class::Peaks(n) => format!("{n} peaks"),
            Class::Period(p) => format!("stable period {p}"),
            Class::NoStableGait => "no stable gait".into(),
            Class::Invalid => "invalid parameters".into(),
        }
    }
}

/// Distinct colours for the walking categories other than the highlighted one.
const PALETTE: [Color; 8] = [
    Color::Blue,
    Color::Orange,
    Color::Purple,
    Color::Red,
    Color::Rgb(0x8c, 0x56, 0x4b),
    Color::Rgb(0xe3, 0x77, 0xc2),
    Color::Rgb(0x17, 0xbe, 0xcf),
    Color::Black,
];

/// The legend for the classes seen: walking categories (by peak count, or by period), then
/// `no stable gait`, then `invalid parameters`. 2 peaks (or period 1) is green.
fn legend(classes: &[Class]) -> Vec<(Class, Category)> {
    let mut seen: Vec<Class> = classes.to_vec();
    seen.sort();
    seen.dedup();
    let mut next = 0;
    seen.into_iter()
        .map(|c| {
            let color = match c {
                Class::Peaks(2) | Class::Period(1) => Color::Green,
                Class::Peaks(_) | Class::Period(_) => {
                    next += 1;
                    PALETTE[(next - 1) % PALETTE.len()]
                }
                Class::NoStableGait => Color::Rgb(0xff, 0xff, 0xff),
                Class::Invalid => Color::Rgb(0xbb, 0xbb, 0xbb),
            };
            (c, Category::new(c.label(), color))
        })
        .collect()
}

/// A value for a title: six decimals, trailing zeros dropped.
fn short(v: f64) -> String {
    let t = format!("{v:.6}");
    let t = t.trim_end_matches('0').trim_end_matches('.');
    if t == "-0" { "0".into() } else { t.into() }
}

/// The file name of slice `k` (from 1) of a 3-D domain's figure.
pub fn slice_name(figure: &str, k: usize) -> String {
    match figure.rsplit_once('.') {
        Some((stem, ext)) => format!("{stem}_slice_{k}.{ext}"),
        None => format!("{figure}_slice_{k}"),
    }
}

/// Draws the domain figure(s) from the CSV text into `out`; returns the file names written.
pub fn domain_figures(
    csv: &str,
    s: &DomainSettings,
    model: &str,
    out: &mut Output,
) -> Result<Vec<String>, AppError> {
    let table = Table::parse(csv);
    let col = |name: &str| {
        table.column(name).ok_or_else(|| AppError::CsvColumn {
            file: CSV_NAME,
            column: name.into(),
        })
    };
    let (cs, cp, cg) = (col("status")?, col("period")?, col("grf_peaks")?);
    let counts: Vec<usize> = s.vary.iter().map(|v| v.count).collect();
    let total: usize = counts.iter().product();
    // One class per row (`None`: not run).
    let classes: Vec<Option<Class>> = table
        .rows
        .iter()
        .map(|f| match CellStatus::from_csv(f.get(cs).unwrap_or("")) {
            CellStatus::Walks => match f.get(cg).and_then(|v| v.parse().ok()) {
                Some(n) => Some(Class::Peaks(n)),
                None => Some(Class::Period(
                    f.get(cp).and_then(|v| v.parse().ok()).unwrap_or(0),
                )),
            },
            CellStatus::Invalid(_) => Some(Class::Invalid),
            CellStatus::NotRun => None,
            CellStatus::Unstable | CellStatus::NoGait(_) => Some(Class::NoStableGait),
        })
        .collect();
    if classes.len() != total {
        return Err(AppError::CsvRows {
            file: CSV_NAME,
            rows: classes.len(),
            cells: total,
        });
    }
    let seen: Vec<Class> = classes.iter().flatten().copied().collect();
    let leg = legend(&seen);
    let cats: Vec<Category> = leg.iter().map(|(_, c)| c.clone()).collect();
    let index = |c: Class| leg.iter().position(|(k, _)| *k == c);
    let axis = |d: usize| {
        let v = &s.vary[d];
        let (vals, label) = display_axis(&v.name, param_unit(model, &v.name), &v.values());
        let (vals, flipped) = increasing(vals);
        (vals, label, flipped)
    };
    let (xs, xl, xf) = axis(0);
    let (ys, yl, yf) = axis(1);
    let (nx, ny) = (counts[0], counts[1]);
    let n3 = counts.get(2).copied().unwrap_or(1);
    let mut written = Vec::new();
    for k in 0..n3 {
        let mut cells = vec![None; nx * ny];
        for i0 in 0..nx {
            for i1 in 0..ny {
                let r = (i0 * ny + i1) * n3 + k;
                let ix = if xf { nx - 1 - i0 } else { i0 };
                let iy = if yf { ny - 1 - i1 } else { i1 };
                cells[iy * nx + ix] = classes[r].and_then(index);
            }
        }
        let (file, title) = if s.vary.len() == 3 {
            let v = &s.vary[2];
            let unit = param_unit(model, &v.name);
            let (vals, shown) = display_unit(unit, &v.values());
            let shown = if shown.is_empty() { unit } else { shown };
            let shown = if shown == "1" { "" } else { shown };
            (
                slice_name(&s.figure, k + 1),
                format!(
                    "{model}: walking domain at {} = {} {shown}",
                    v.name,
                    short(vals[k])
                )
                .trim_end()
                .to_string(),
            )
        } else {
            (s.figure.clone(), format!("{model}: walking domain"))
        };
        out.draw(&file, |p| {
            gaitlab_plot::heatmap(p, &title, &xl, &yl, &xs, &ys, &cells, &cats)?;
            Ok(())
        })?;
        written.push(file);
    }
    Ok(written)
}

/// Merges domain shards (the directories of `--shard K/N` runs) into `out`: the CSV, figure(s)
/// and manifest a single run writes.
pub fn merge_domains(dirs: &[PathBuf], out: &Path, w: &mut dyn Write) -> Result<(), AppError> {
    let merged = merge_shards(dirs, out, SHARDS)?;
    let settings: DomainSettings = merged.settings()?;
    merged.check_figure(&settings.figure)?;
    let model = model_of(&merged.first);
    write_merged(out, &merged, SHARDS, &|o| {
        domain_figures(&merged.csv, &settings, &model, o)
    })?;
    let _ = writeln!(
        w,
        "merged {} shards of the domain of {model} into {}",
        dirs.len(),
        out.display()
    );
    Ok(())
}

//! `gaitlab sweep`: the gait as one parameter varies (bifurcation diagrams, thesis figs 3-10,
//! 3-12 to 3-14, 4-9, 4-11, 4-13, 5-8, 5-9, 5-11, 5-13).
//!
//! * `continuation`: the periodic orbit followed from one solution along the parameter grid
//!   (secant predictor, Newton corrector on the n-step map). Where Newton fails at the next
//!   value, or a Floquet multiplier crosses +1 between two values, the branch is followed by
//!   pseudo-arclength continuation ([`super::arclength`]): around a fold (saddle-node, a
//!   multiplier through +1; its value is reported as `fold at NAME = value`) and back over the
//!   grid as a new branch, which is continued like the others. At a period doubling (a
//!   multiplier crossing −1) the doubled branch is started along the critical eigenvector and
//!   followed too.
//! * `brute`: the thesis's method — at each value, run N steps from the continued gait (or random
//!   initial conditions) and keep the last 32 steps, which shows period doubling and chaos.

use std::io::Write;
use std::path::Path;

use gaitlab_runtime::gait::{StepCharacteristics, characteristics, floquet};
use gaitlab_runtime::model::{Model, ModelInfo};
use gaitlab_runtime::walker::Walker;
use serde::{Deserialize, Serialize};

use super::arclength::{self, Continued};
use super::merge::{Merged, ShardKind, merge_shards, model_of};
use super::{
    Control, Manifest, Run, StudyCtx, Vary, create_dir, run_tasks_with, task_seed, write_manifest,
};
use crate::app::{self, AppError, WalkOptions};
use crate::model_ops::bundled_model;

mod brute;
mod continuation;
mod figure;

use brute::brute_value;
pub use continuation::{continuation, continuation_until};
pub use figure::figure_from_csv;

/// How a sweep finds the gait at each value.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Follow the periodic orbits, switching to doubled branches.
    Continuation,
    /// Run `steps` steps at each value and keep the last `keep`.
    Brute,
}

impl Method {
    /// The method named `text` (`continuation`, `brute`), with the error of a bad `--method`.
    pub fn parse(text: &str) -> Result<Method, AppError> {
        <Method as clap::ValueEnum>::from_str(text, false).map_err(|_| AppError::UnknownChoice {
            flag: "--method",
            value: text.into(),
            expected: "`continuation` or `brute`",
        })
    }
}

/// Steps per value of a brute-force sweep (`--steps`, a study file's `steps`).
pub const DEFAULT_STEPS: usize = 300;
/// Final steps kept per value of a brute-force sweep (`--keep`, a study file's `keep`).
pub const DEFAULT_KEEP: usize = 32;
/// The figure's file name inside the output directory.
pub const DEFAULT_FIGURE: &str = "sweep.svg";

/// Settings of a sweep (recorded in its manifest).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SweepSettings {
    pub vary: Vary,
    pub method: Method,
    /// Brute force: steps per value and how many final steps are kept.
    pub steps: usize,
    pub keep: usize,
    pub sets: Vec<String>,
    pub tol: f64,
    pub figure: String,
}

/// One CSV row: a step of a gait at a parameter value on a branch.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    pub value: f64,
    pub branch: usize,
    pub step: usize,
    pub stance_leg: String,
    pub stable: Option<bool>,
    pub period: Option<usize>,
    pub ch: Option<StepCharacteristics>,
    pub status: String,
}

/// Per-step keys of `gaitlab walk --json` (spring-legged walkers add the GRF keys).
fn step_keys(info: &ModelInfo) -> Vec<&'static str> {
    let mut k = vec![
        "interleg_angle",
        "step_time",
        "stance_time",
        "step_length",
        "speed",
        "energy_loss_fraction",
    ];
    if info.gait.is_some_and(|g| g.liftoff.is_some()) {
        k.extend([
            "double_support_time",
            "fy1",
            "fy2",
            "grf_peaks",
            "impulse_x",
        ]);
    }
    k
}

fn fmt(v: Option<f64>) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{x:.12e}"),
        _ => String::new(),
    }
}

fn row_fields(r: &Row, keys: &[&str]) -> Vec<String> {
    let mut f = vec![
        format!("{:.12e}", r.value),
        r.branch.to_string(),
        r.step.to_string(),
        r.stance_leg.clone(),
        r.stable.map(|b| b.to_string()).unwrap_or_default(),
        r.period.map(|p| p.to_string()).unwrap_or_default(),
    ];
    for k in keys {
        let v = r.ch.as_ref().and_then(|c| match *k {
            "interleg_angle" => Some(c.interleg_angle),
            "step_time" => Some(c.step_time),
            "stance_time" => Some(c.stance_time),
            "step_length" => Some(c.step_length),
            "speed" => Some(c.speed),
            "energy_loss_fraction" => Some(c.energy_loss_fraction),
            "double_support_time" => c.double_support_time,
            "fy1" => c.fy1,
            "fy2" => c.fy2,
            "grf_peaks" => c.grf_peaks.map(|n| n as f64),
            "impulse_x" => c.impulse_x,
            _ => None,
        });
        if *k == "grf_peaks" {
            f.push(v.map(|n| (n as usize).to_string()).unwrap_or_default());
        } else {
            f.push(fmt(v));
        }
    }
    f.push(r.status.replace([',', '\n'], ";"));
    f
}

pub fn csv_header(param: &str, info: &ModelInfo) -> String {
    let mut h = vec![
        param.to_string(),
        "branch".into(),
        "step".into(),
        "stance_leg".into(),
        "stable".into(),
        "period".into(),
    ];
    h.extend(step_keys(info).iter().map(|s| s.to_string()));
    h.push("status".into());
    h.join(",")
}

pub struct Sweep<'a> {
    pub settings: &'a SweepSettings,
    pub ctx: &'a StudyCtx,
    /// Cancel flag and progress counts of this run ([`Control`]).
    pub control: &'a Control,
    pub out: &'a mut dyn Write,
}

impl Sweep<'_> {
    /// Runs the request on the model `m` (see [`crate::model_ops::ModelOps`]).
    pub(crate) fn run<M: Model>(self, m: M) -> Result<(), AppError> {
        let run = Run::start();
        let info = m.info();
        let s = self.settings;
        let base = app::parameters(info, &s.sets)?;
        let pis = s.vary.targets(info);
        let values = s.vary.values();
        let total = values.len();
        let range = self.ctx.shard.map(|sh| sh.slice(total)).unwrap_or(0..total);
        let wopts = WalkOptions::single_gait().with_tol(s.tol);
        let opts = wopts.sim.clone();
        create_dir(&self.ctx.out)?;
        let walker_at = |v: f64| -> Result<Walker<M>, AppError> {
            let mut p = base.clone();
            for &i in &pis {
                p[i] = v;
            }
            Ok(Walker::new(m.clone(), p)?)
        };
        // Continuation over the whole grid (so that every shard sees the same gaits): it gives
        // the gaits of `continuation` and the starting states of `brute`, for which the base
        // branch suffices (no branch switching; the runs themselves show the doublings).
        let Continued { gaits: cont, folds } = if range.is_empty() {
            Continued::default()
        } else {
            let switch = s.method == Method::Continuation;
            let stop = || self.control.is_cancelled();
            continuation_until(&m, &base, &pis, &values, &wopts, switch, &stop).unwrap_or_default()
        };
        self.control.check()?;
        let tasks: Vec<usize> = range.clone().collect();
        let (bar, control) = (self.ctx.progress, self.control);
        let rows: Vec<Option<Vec<Row>>> = match s.method {
            Method::Continuation => run_tasks_with(&tasks, "continuation", bar, control, |i| {
                let v = values[i];
                let sols = cont.get(i).cloned().unwrap_or_default();
                if sols.is_empty() {
                    return vec![Row {
                        value: v,
                        branch: 0,
                        step: 0,
                        stance_leg: String::new(),
                        stable: None,
                        period: None,
                        ch: None,
                        status: "no gait on the continued branches".into(),
                    }];
                }
                let Ok(w) = walker_at(v) else { return vec![] };
                let mut rows = Vec::new();
                for (id, fp) in sols {
                    let mult = floquet(&w, &fp);
                    let stable = gaitlab_runtime::search::max_modulus(&mult) < 1.0;
                    let nsteps = if fp.steps % 2 == 1 {
                        2 * fp.steps
                    } else {
                        fp.steps
                    };
                    match characteristics(&w, &fp.point, nsteps, &opts) {
                        Ok(ch) => {
                            for (k, c) in ch.into_iter().enumerate() {
                                rows.push(Row {
                                    value: v,
                                    branch: id,
                                    step: k + 1,
                                    stance_leg: c.stance_leg.clone(),
                                    stable: Some(stable),
                                    period: Some(fp.steps),
                                    ch: Some(c),
                                    status: "ok".into(),
                                });
                            }
                        }
                        Err(e) => rows.push(Row {
                            value: v,
                            branch: id,
                            step: 0,
                            stance_leg: String::new(),
                            stable: Some(stable),
                            period: Some(fp.steps),
                            ch: None,
                            status: e.to_string(),
                        }),
                    }
                }
                rows
            })?,
            Method::Brute => run_tasks_with(&tasks, "brute force", bar, control, |i| {
                let v = values[i];
                let Ok(w) = walker_at(v) else { return vec![] };
                brute_value(
                    &w,
                    v,
                    cont.get(i)
                        .and_then(|s| s.first().map(|x| x.1.point.clone())),
                    s,
                    task_seed(self.ctx.seed, i),
                    &opts,
                )
            })?,
        };
        let complete = rows.iter().all(|r| r.is_some());
        let mut csv = csv_header(&s.vary.name, info);
        csv.push('\n');
        let keys = step_keys(info);
        let mut n_rows = 0;
        for r in rows.iter().flatten().flatten() {
            csv.push_str(&row_fields(r, &keys).join(","));
            csv.push('\n');
            n_rows += 1;
        }
        let csv_path = self.ctx.out.join("sweep.csv");
        std::fs::write(&csv_path, &csv).map_err(|source| AppError::Write {
            path: csv_path.clone(),
            source,
        })?;
        let mut outputs = vec!["sweep.csv".to_string()];
        if self.ctx.shard.is_none() {
            let fig = self.ctx.out.join(&s.figure);
            figure_from_csv(&csv, &s.vary.name, info.name, &fig)?;
            outputs.push(s.figure.clone());
        }
        let manifest = Manifest {
            complete,
            seconds: run.seconds(),
            outputs,
            folds: folds.iter().map(|f| f.value).collect(),
            ..Manifest::new(
                "sweep",
                info,
                &base,
                s,
                self.ctx.seed,
                self.ctx.shard,
                range.clone(),
                total,
            )?
        };
        write_manifest(&self.ctx.out, &manifest)?;
        let _ = writeln!(
            self.out,
            "sweep of {} over {} ({} of {} values{}): {} rows in {:.2} s -> {}",
            info.name,
            s.vary.name,
            range.len(),
            total,
            if complete { "" } else { ", interrupted" },
            n_rows,
            run.seconds(),
            self.ctx.out.display()
        );
        for f in &folds {
            let _ = writeln!(
                self.out,
                "fold at {} = {}",
                s.vary.name,
                arclength::fmt_value(f.value)
            );
        }
        Ok(())
    }
}

/// `gaitlab sweep`.
pub fn sweep(
    name: &str,
    settings: &SweepSettings,
    ctx: &StudyCtx,
    out: &mut dyn Write,
) -> Result<(), AppError> {
    sweep_with(name, settings, ctx, &Control::default(), out)
}

/// [`sweep`] under a [`Control`]: the caller can follow its progress and cancel it (then it
/// returns [`AppError::Cancelled`] and writes no outputs).
pub fn sweep_with(
    name: &str,
    settings: &SweepSettings,
    ctx: &StudyCtx,
    control: &Control,
    out: &mut dyn Write,
) -> Result<(), AppError> {
    bundled_model(name)?.sweep(Sweep {
        settings,
        ctx,
        control,
        out,
    })
}

/// Merges sweep shards (the directories of `--shard K/N` runs) into `out`.
pub fn merge_sweeps(
    dirs: &[std::path::PathBuf],
    out: &Path,
    w: &mut dyn Write,
) -> Result<(), AppError> {
    let Merged {
        first,
        csv,
        seconds,
    } = merge_shards(
        dirs,
        ShardKind {
            command: "sweep",
            csv: "sweep.csv",
            task: "value",
            one_row_per_task: false,
        },
    )?;
    let settings: SweepSettings = serde_json::from_value(first.settings.clone())?;
    create_dir(out)?;
    let path = out.join("sweep.csv");
    std::fs::write(&path, &csv).map_err(|source| AppError::Stream { path, source })?;
    let model = model_of(&first);
    figure_from_csv(
        &csv,
        &settings.vary.name,
        &model,
        &out.join(&settings.figure),
    )?;
    let mut m = first.clone();
    m.shard = None;
    m.tasks = (0, first.total_tasks);
    m.seconds = seconds;
    m.outputs = vec!["sweep.csv".into(), settings.figure.clone()];
    write_manifest(out, &m)?;
    let _ = writeln!(
        w,
        "merged {} shards of the sweep over {} into {}",
        dirs.len(),
        settings.vary.name,
        out.display()
    );
    Ok(())
}

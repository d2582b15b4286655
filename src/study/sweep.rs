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

use gaitlab_runtime::error::GaitError;
use gaitlab_runtime::gait::{
    self, SectionPoint, StepCharacteristics, characteristics, detect_period, floquet,
    legs_symmetric, random_search, simulate_steps, with_energy,
};
use gaitlab_runtime::hybrid::SimOptions;
use gaitlab_runtime::model::{LegAssignment, Model, ModelInfo};
use gaitlab_runtime::walker::Walker;
use serde::{Deserialize, Serialize};

use super::arclength::{self, Continued};
use super::{Manifest, Run, StudyCtx, Vary, create_dir, run_tasks, task_seed, write_manifest};
use crate::app::{self, AppError, WalkOptions};
use crate::models::{self, ModelVisitor};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    Continuation,
    Brute,
}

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

/// Follows the gait of the spec's guess over all grid values (sequential; deterministic, and
/// computed in full by every shard so that branch numbers agree): the main branch starts at the
/// grid value closest to the spec's default of the varied parameter (where the gait is easiest
/// to find) and is followed both ways with [`gaitlab_runtime::continuation::continuation`].
pub fn continuation<M: Model>(
    model: &M,
    base: &[f64],
    pis: &[usize],
    values: &[f64],
    opts: &WalkOptions,
    switch_branches: bool,
) -> Result<Continued, AppError> {
    let walker_at = |v: f64| -> Result<Walker<M>, GaitError> {
        let mut p = base.to_vec();
        for &i in pis {
            p[i] = v;
        }
        Ok(Walker::new(model.clone(), p)?)
    };
    let default = base[pis[0]];
    let anchor = (0..values.len())
        .min_by(|&a, &b| {
            (values[a] - default)
                .abs()
                .total_cmp(&(values[b] - default).abs())
        })
        .unwrap_or(0);
    let w0 = walker_at(values[anchor])?;
    let g0 = app::find_gait(&w0, opts)?;
    // Where the legs differ somewhere on the grid (a per-leg parameter varies, or the base
    // parameters differ), a gait repeats every two steps at least: follow the two-step map
    // (a period-1 orbit at a symmetric point is a fixed point of it too).
    // (Varying both legs' parameters together keeps the legs equal.)
    let per_leg =
        (pis.len() == 1 && model.info().parameters[pis[0]].leg.is_some()) || !legs_symmetric(&w0);
    let start = if per_leg {
        g0.fixed_point.on_even_map()
    } else {
        g0.fixed_point
    };
    Ok(gaitlab_runtime::continuation::continuation(
        &walker_at,
        values,
        anchor,
        start,
        &opts.sim,
        switch_branches,
    )?)
}

struct Sweep<'a> {
    settings: &'a SweepSettings,
    ctx: &'a StudyCtx,
    out: &'a mut dyn Write,
}

impl ModelVisitor for Sweep<'_> {
    type Output = Result<(), AppError>;
    fn visit<M: Model>(self, m: M) -> Result<(), AppError> {
        let run = Run::start();
        let info = m.info();
        let s = self.settings;
        let base = app::parameters(info, &s.sets)?;
        let pis = s.vary.targets(info);
        let values = s.vary.values();
        let total = values.len();
        let range = self.ctx.shard.map(|sh| sh.slice(total)).unwrap_or(0..total);
        let mut wopts = WalkOptions::single_gait();
        wopts.sim.ode.rtol = s.tol;
        wopts.sim.ode.atol = s.tol;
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
            continuation(&m, &base, &pis, &values, &wopts, switch).unwrap_or_default()
        };
        let tasks: Vec<usize> = range.clone().collect();
        let rows: Vec<Option<Vec<Row>>> = match s.method {
            Method::Continuation => run_tasks(&tasks, "continuation", self.ctx.progress, |i| {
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
            }),
            Method::Brute => run_tasks(&tasks, "brute force", self.ctx.progress, |i| {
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
            }),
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
        std::fs::write(&csv_path, &csv)
            .map_err(|e| AppError::Io(format!("cannot write {}: {e}", csv_path.display())))?;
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

/// Brute force at one value: N steps from the continued gait (slightly perturbed, so an
/// unstable orbit is left) or from random initial conditions; the last `keep` steps.
fn brute_value<M: Model>(
    w: &Walker<M>,
    v: f64,
    start: Option<SectionPoint>,
    s: &SweepSettings,
    seed: u64,
    opts: &SimOptions,
) -> Vec<Row> {
    let fail = |msg: String| {
        vec![Row {
            value: v,
            branch: 0,
            step: 0,
            stance_leg: String::new(),
            stable: None,
            period: None,
            ch: None,
            status: msg,
        }]
    };
    let mut start = match start {
        Some(mut p) => {
            for x in p.x.iter_mut() {
                *x *= 1.0 + 1e-6;
            }
            if let Some(e) = gait::target_energy(w) {
                p = with_energy(w, &p, e).unwrap_or(p);
            }
            p
        }
        None => match app::guess_point(w) {
            Ok(p) => p,
            Err(e) => return fail(e.to_string()),
        },
    };
    let transient = s.steps.saturating_sub(s.keep);
    let mut run = simulate_steps(w, &start, transient, opts);
    if run.is_err() {
        // Random initial conditions, as the thesis does when a walker falls.
        let guess = app::guess_point(w).unwrap_or(start.clone());
        match random_search(w, &guess, seed, 20, transient.max(1), opts) {
            Ok((fp, _)) => {
                start = fp.point;
                run = simulate_steps(w, &start, transient, opts);
            }
            Err(e) => return fail(format!("fell: {e}")),
        }
    }
    let run = match run {
        Ok(r) => r,
        Err(e) => return fail(format!("fell: {e}")),
    };
    let last = run.points.last().unwrap().clone();
    let tail = match simulate_steps(w, &last, s.keep, opts) {
        Ok(t) => t,
        Err(e) => return fail(format!("fell: {e}")),
    };
    // The period of the last `keep` steps (compared with up to 32 steps before them).
    let mut all = run.points.clone();
    all.extend(tail.points.iter().skip(1).cloned());
    let period = detect_period(&all, legs_symmetric(w), 1e-6);
    // Characteristics of the kept steps, starting at the first with leg A in stance.
    let from = tail
        .points
        .iter()
        .position(|p| p.legs == LegAssignment::A_STANCE)
        .unwrap_or(0);
    let ch = match characteristics(w, &tail.points[from], s.keep, opts) {
        Ok(c) => c,
        Err(e) => return fail(format!("fell: {e}")),
    };
    ch.into_iter()
        .enumerate()
        .map(|(k, c)| Row {
            value: v,
            branch: 0,
            step: k + 1,
            stance_leg: c.stance_leg.clone(),
            stable: Some(period.is_some()),
            period: Some(period.unwrap_or(0)),
            ch: Some(c),
            status: if period.is_some() {
                "ok".into()
            } else {
                "no period up to 32 (chaotic or transient)".into()
            },
        })
        .collect()
}

/// Draws the figure of a sweep from its CSV: one panel per characteristic, steps on leg A in
/// blue, on leg B in red (thesis convention).
pub fn figure_from_csv(csv: &str, param: &str, model: &str, path: &Path) -> Result<(), AppError> {
    use gaitlab_plot::{Color, Panel, Series, Style};
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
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
    let unit = super::domain::param_unit(model, param);
    let x_scale = if unit == "rad" {
        180.0 / std::f64::consts::PI
    } else {
        1.0
    };
    let (_, x_label) = super::domain::display_axis(param, unit, &[]);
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
    gaitlab_plot::figure(path, &format!("{model}: sweep over {param}"), &panels, 3)
        .map_err(|e| AppError::Io(e.to_string()))
}

/// `gaitlab sweep`.
pub fn sweep(
    name: &str,
    settings: &SweepSettings,
    ctx: &StudyCtx,
    out: &mut dyn Write,
) -> Result<(), AppError> {
    models::visit(name, Sweep { settings, ctx, out }).expect("resolved model")
}

/// Merges sweep shards (the directories of `--shard K/N` runs) into `out`.
pub fn merge_sweeps(
    dirs: &[std::path::PathBuf],
    out: &Path,
    w: &mut dyn Write,
) -> Result<(), AppError> {
    let mut parts = Vec::new();
    for d in dirs {
        let m = super::read_manifest(d)?;
        parts.push((
            m,
            std::fs::read_to_string(d.join("sweep.csv"))
                .map_err(|e| AppError::Io(format!("{}: {e}", d.display())))?,
        ));
    }
    parts.sort_by_key(|(m, _)| m.tasks.0);
    let first = &parts[0].0;
    let settings: SweepSettings =
        serde_json::from_value(first.settings.clone()).map_err(|e| AppError::Io(e.to_string()))?;
    let mut covered = 0;
    let mut csv = String::new();
    for (i, (m, text)) in parts.iter().enumerate() {
        if m.command != "sweep"
            || m.spec_hash != first.spec_hash
            || m.settings != first.settings
            || m.parameters != first.parameters
            || m.seed != first.seed
        {
            return Err(AppError::Spec(format!(
                "shard {} does not belong to the same sweep as the first",
                m.shard
                    .map(|s| format!("{}/{}", s.k, s.n))
                    .unwrap_or_default()
            )));
        }
        if m.tasks.0 != covered {
            return Err(AppError::Spec(format!(
                "shards leave a gap or overlap at value {covered} (a shard starts at {})",
                m.tasks.0
            )));
        }
        if !m.complete {
            return Err(AppError::Spec(format!(
                "shard covering values {}..{} was interrupted; rerun it",
                m.tasks.0, m.tasks.1
            )));
        }
        covered = m.tasks.1;
        let mut lines = text.lines();
        let header = lines.next().unwrap_or("");
        if i == 0 {
            csv.push_str(header);
            csv.push('\n');
        }
        for l in lines {
            csv.push_str(l);
            csv.push('\n');
        }
    }
    if covered != first.total_tasks {
        return Err(AppError::Spec(format!(
            "the shards cover {covered} of {} values",
            first.total_tasks
        )));
    }
    create_dir(out)?;
    std::fs::write(out.join("sweep.csv"), &csv).map_err(|e| AppError::Io(e.to_string()))?;
    let model = first
        .spec
        .trim_start_matches("specs/")
        .trim_end_matches(".toml");
    figure_from_csv(
        &csv,
        &settings.vary.name,
        model,
        &out.join(&settings.figure),
    )?;
    let mut m = first.clone();
    m.shard = None;
    m.tasks = (0, first.total_tasks);
    m.seconds = parts.iter().map(|p| p.0.seconds).sum();
    m.outputs = vec!["sweep.csv".into(), settings.figure.clone()];
    write_manifest(out, &m)?;
    let _ = writeln!(
        w,
        "merged {} shards of the sweep over {} into {}",
        parts.len(),
        settings.vary.name,
        out.display()
    );
    Ok(())
}

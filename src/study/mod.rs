//! Studies: sweeps, parameter domains, basins of attraction — parallel, deterministic,
//! interruptible, shardable.
//!
//! Every study evaluates independent *tasks* (a parameter value, a grid cell, ...) whose
//! results depend only on their inputs and the seed, never on the thread count or on which
//! shard runs them. Results are written as CSV rows in task order; figures are drawn from those
//! rows, so `gaitlab merge` of shards reproduces a single run exactly.

pub mod animate;
pub use gaitlab_runtime::arclength;
pub mod axis;
pub mod basin;
pub mod domain;
pub mod file;
mod legs;
pub mod merge;
pub mod output;
pub mod phase;
pub mod sweep;
pub mod table;
mod trace;

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::app::AppError;
use gaitlab_runtime::model::ModelInfo;

/// One varied parameter: `NAME=START:STOP:COUNT` (values may carry units). NAME may be the base
/// name of a per-leg parameter (`k`), which varies both legs together ([`crate::app::param_targets`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Vary {
    pub name: String,
    pub start: f64,
    pub stop: f64,
    pub count: usize,
}

impl Vary {
    pub fn parse(info: &ModelInfo, s: &str) -> Result<Vary, AppError> {
        let bad = || AppError::Syntax {
            flag: "--vary",
            value: s.into(),
            expected: "NAME=START:STOP:COUNT, e.g. --vary mu_B=3:5:200".into(),
        };
        let (name, rest) = s.split_once('=').ok_or_else(bad)?;
        let name = name.trim();
        let targets = crate::app::param_targets(info, name)
            .ok_or_else(|| crate::app::unknown_param(info, name))?;
        let i = targets[0];
        let parts: Vec<&str> = rest.split(':').collect();
        if parts.len() != 3 {
            return Err(bad());
        }
        let unit = info.parameters[i].unit;
        let parse = |t: &str| {
            crate::units::parse_value(t, unit).map_err(|reason| AppError::BadValue {
                flag: "--vary",
                value: s.into(),
                reason,
            })
        };
        let (start, stop) = (parse(parts[0])?, parse(parts[1])?);
        let count: usize = parts[2].trim().parse().map_err(|_| bad())?;
        if count == 0 {
            return Err(AppError::BadValue {
                flag: "--vary",
                value: s.into(),
                reason: crate::error::AxisProblem::ZeroCount.to_string(),
            });
        }
        let vary = Vary {
            name: name.into(),
            start,
            stop,
            count,
        };
        let p = &info.parameters[i];
        if let Some(v) = vary.values().into_iter().find(|v| !p.accepts(*v)) {
            return Err(AppError::BadValue {
                flag: "--vary",
                value: s.into(),
                reason: format!(
                    "`{}` is an integer parameter (`integer = true`, line {} of the spec): every grid value must be a whole number, and this grid has {v}; choose COUNT so that (STOP - START)/(COUNT - 1) is whole",
                    p.name, p.line
                ),
            });
        }
        Ok(vary)
    }

    /// The range of a parsed `--vary` argument, resolved against the model's parameters and
    /// units (the errors of [`Vary::parse`]).
    pub fn resolve(info: &ModelInfo, arg: &RangeArg) -> Result<Vary, AppError> {
        Vary::parse(info, &arg.text)
    }

    /// The indices of the parameters this varies (one, or both legs' for a base name).
    pub fn targets(&self, info: &ModelInfo) -> Vec<usize> {
        crate::app::param_targets(info, &self.name).unwrap_or_default()
    }

    /// The values, evenly spaced, both ends included ([`Vary::value`]).
    pub fn values(&self) -> Vec<f64> {
        (0..self.count).map(|i| self.value(i)).collect()
    }

    /// The `i`-th value: `start + (stop − start)·i/(count − 1)`; when `stop − start`
    /// overflows (`-1e308:1e308`), `start·(1 − t) + stop·t` with `t = i/(count − 1)`, which
    /// stays finite for finite ends.
    pub fn value(&self, i: usize) -> f64 {
        if self.count <= 1 {
            return self.start;
        }
        let span = self.stop - self.start;
        if span.is_finite() {
            self.start + span * i as f64 / (self.count - 1) as f64
        } else {
            let t = i as f64 / (self.count - 1) as f64;
            self.start * (1.0 - t) + self.stop * t
        }
    }
}

/// A range argument `NAME=START:STOP:COUNT` as written on the command line (`--vary`,
/// `--grid`): its form is checked when it is parsed; its name, values and units are checked
/// against the model when it is resolved ([`Vary::resolve`],
/// [`basin::BasinAxis::resolve`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RangeArg {
    /// The argument's text.
    pub text: String,
}

/// A range argument not of the form `NAME=START:STOP:COUNT`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("expected NAME=START:STOP:COUNT")]
pub struct RangeSyntax;

impl std::str::FromStr for RangeArg {
    type Err = RangeSyntax;
    fn from_str(s: &str) -> Result<RangeArg, RangeSyntax> {
        let (_, rest) = s.split_once('=').ok_or(RangeSyntax)?;
        let parts: Vec<&str> = rest.split(':').collect();
        match parts[..] {
            [_, _, count] if count.trim().parse::<usize>().is_ok() => Ok(RangeArg {
                text: s.to_string(),
            }),
            _ => Err(RangeSyntax),
        }
    }
}

/// The K-th of N deterministic slices of a study (1-based K).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub k: usize,
    pub n: usize,
}

impl std::str::FromStr for Shard {
    type Err = AppError;
    fn from_str(s: &str) -> Result<Shard, AppError> {
        Shard::parse(s)
    }
}

impl Shard {
    /// Parses `K/N` (1 <= K <= N), with the error of a bad `--shard`.
    pub fn parse(s: &str) -> Result<Shard, AppError> {
        let bad = || AppError::Syntax {
            flag: "--shard",
            value: s.into(),
            expected: "K/N with 1 <= K <= N, e.g. --shard 2/8".into(),
        };
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (k, n): (usize, usize) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if n == 0 || k == 0 || k > n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }

    /// The contiguous range of task indices of this shard out of `total`.
    pub fn slice(&self, total: usize) -> std::ops::Range<usize> {
        let lo = (self.k - 1) * total / self.n;
        let hi = self.k * total / self.n;
        lo..hi
    }
}

/// Settings common to all studies.
#[derive(Clone, Debug)]
pub struct StudyCtx {
    pub out: PathBuf,
    pub seed: u64,
    pub shard: Option<Shard>,
    /// Show a progress bar (default: when stderr is a terminal).
    pub progress: bool,
}

static INTERRUPTED: AtomicBool = AtomicBool::new(false);
static HANDLER: OnceLock<()> = OnceLock::new();

/// Installs the Ctrl-C handler (once): the first Ctrl-C stops scheduling new tasks, keeps what
/// is done and writes it; a second one exits at once.
pub fn install_interrupt_handler() {
    HANDLER.get_or_init(|| {
        let _ = ctrlc::set_handler(|| {
            if INTERRUPTED.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
            eprintln!("\ngaitlab: interrupted — finishing the running tasks and writing what is done (Ctrl-C again to abort)");
        });
    });
}

/// For embedders that keep the host's own signal handling (the Python package, where Ctrl-C
/// must raise `KeyboardInterrupt`): marks the handler as installed without installing it, so
/// that no study ever replaces the host's SIGINT/SIGTERM handlers. Call before any study runs.
pub fn leave_interrupts_to_host() {
    HANDLER.get_or_init(|| ());
}

pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// How the host of a study run follows and stops it (the Python package: `abandon` on
/// KeyboardInterrupt, `progress(job)`): a cancel flag, checked before every task like the
/// command's Ctrl-C flag, and the counts of the tasks done and to do. Clones share the flag and
/// the counts; the default is a run nobody cancels.
///
/// Unlike the command's Ctrl-C (which keeps what is done and writes it, with `complete:
/// false`), a cancelled run writes nothing more: [`run_tasks_with`] returns
/// [`AppError::Cancelled`] and the study returns that error before writing its CSV, figures or
/// manifest.
#[derive(Clone, Debug, Default)]
pub struct Control {
    cancel: Arc<AtomicBool>,
    done: Arc<AtomicUsize>,
    total: Arc<AtomicUsize>,
}

impl Control {
    /// Asks the run to stop: no task starts after this; the running ones finish.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::SeqCst);
    }

    /// Whether [`Control::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.cancel.load(Ordering::SeqCst)
    }

    /// `Err(AppError::Cancelled)` once the run is cancelled.
    pub fn check(&self) -> Result<(), AppError> {
        if self.is_cancelled() {
            Err(AppError::Cancelled)
        } else {
            Ok(())
        }
    }

    /// (tasks done, tasks in the run): (0, 0) until the run's tasks start.
    pub fn progress(&self) -> (usize, usize) {
        (
            self.done.load(Ordering::SeqCst),
            self.total.load(Ordering::SeqCst),
        )
    }

    fn start(&self, total: usize) {
        self.done.store(0, Ordering::SeqCst);
        self.total.store(total, Ordering::SeqCst);
    }

    fn task_done(&self) {
        self.done.fetch_add(1, Ordering::SeqCst);
    }
}

/// Runs `f(i)` for every task index in `tasks` in parallel (rayon), with a progress bar, under
/// a [`Control`]: counts the tasks done in it, and starts no task once it is cancelled or the
/// command's Ctrl-C flag is set ([`interrupted`]). Returns `Err(AppError::Cancelled)` when
/// `control` was cancelled (the results are dropped: the caller writes nothing), else the
/// results in task order, `None` for the tasks an interrupt skipped.
pub fn run_tasks_with<T: Send>(
    tasks: &[usize],
    label: &str,
    progress: bool,
    control: &Control,
    f: impl Fn(usize) -> T + Sync + Send,
) -> Result<Vec<Option<T>>, AppError> {
    let out = run_counted(tasks, label, progress, control, f);
    control.check()?;
    Ok(out)
}

/// [`run_tasks_with`] for tasks run in chunks of `chunk` consecutive tasks (one call
/// `f(chunk)`, returning the chunk's results in order, per rayon task): counted per task in
/// `control` and the bar; after an interrupt or a cancel no chunk starts (its tasks are
/// `None`).
pub fn run_chunks_with<T: Send>(
    tasks: &[usize],
    chunk: usize,
    label: &str,
    progress: bool,
    control: &Control,
    f: impl Fn(&[usize]) -> Vec<T> + Sync + Send,
) -> Result<Vec<Option<T>>, AppError> {
    control.start(tasks.len());
    let bar = progress_bar(tasks.len(), label, progress);
    let chunks: Vec<Vec<Option<T>>> = tasks
        .par_chunks(chunk.max(1))
        .map(|c| {
            if interrupted() || control.is_cancelled() {
                return c.iter().map(|_| None).collect();
            }
            let r = f(c);
            for _ in c {
                control.task_done();
            }
            if let Some(b) = &bar {
                b.inc(c.len() as u64);
            }
            r.into_iter().map(Some).collect()
        })
        .collect();
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    control.check()?;
    Ok(chunks.into_iter().flatten().collect())
}

/// The progress bar of a run of `len` tasks, on stderr: only when `progress` and stderr is a
/// terminal.
fn progress_bar(len: usize, label: &str, progress: bool) -> Option<indicatif::ProgressBar> {
    if !(progress && std::io::stderr().is_terminal()) {
        return None;
    }
    let b = indicatif::ProgressBar::new(len as u64);
    b.set_style(
        indicatif::ProgressStyle::with_template("{prefix} [{bar:40}] {pos}/{len} ({eta} left)")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    b.set_prefix(label.to_string());
    Some(b)
}

/// The tasks in parallel, counted in `control`, the bar drawn when `progress` and stderr is a
/// terminal; a task that would start after an interrupt or a cancel is `None`.
fn run_counted<T: Send>(
    tasks: &[usize],
    label: &str,
    progress: bool,
    control: &Control,
    f: impl Fn(usize) -> T + Sync + Send,
) -> Vec<Option<T>> {
    control.start(tasks.len());
    let bar = progress_bar(tasks.len(), label, progress);
    let out: Vec<Option<T>> = tasks
        .par_iter()
        .map(|&i| {
            if interrupted() || control.is_cancelled() {
                return None;
            }
            let r = f(i);
            control.task_done();
            if let Some(b) = &bar {
                b.inc(1);
            }
            Some(r)
        })
        .collect();
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    out
}

/// The record of a study run, written next to its outputs as `manifest.json`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Manifest {
    pub command: String,
    pub spec: String,
    pub spec_hash: String,
    pub parameters: serde_json::Map<String, serde_json::Value>,
    /// The study's own settings (ranges, method, steps, grid, ...), enough to rerun it.
    pub settings: serde_json::Value,
    pub tool_version: String,
    pub seed: u64,
    pub shard: Option<Shard>,
    /// Task indices covered (start..end of the whole study's task list).
    pub tasks: (usize, usize),
    pub total_tasks: usize,
    pub complete: bool,
    pub threads: usize,
    pub seconds: f64,
    pub outputs: Vec<String>,
    /// Continuation sweeps: the parameter values of the folds found (every shard finds all).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub folds: Vec<f64>,
    /// The rows of the study's CSV (below its header): `merge` refuses a shard whose CSV has
    /// another number of rows (a truncated or replaced file). Absent from the manifests of
    /// earlier versions and of outputs without a CSV.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rows: Option<usize>,
}

impl Manifest {
    /// The manifest of a run of `command` over `tasks` of `total_tasks` tasks, with the spec,
    /// parameter values, settings, tool version, seed and shard filled in; a complete run on
    /// the current thread pool, with no outputs and no time yet (set them with `..`).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        command: &str,
        info: &ModelInfo,
        params: &[f64],
        settings: &impl Serialize,
        seed: u64,
        shard: Option<Shard>,
        tasks: std::ops::Range<usize>,
        total_tasks: usize,
    ) -> Result<Manifest, AppError> {
        Ok(Manifest {
            command: command.into(),
            spec: info.spec_file.into(),
            spec_hash: format!("{:#018x}", info.spec_hash),
            parameters: params_json(info, params),
            settings: serde_json::to_value(settings)?,
            tool_version: env!("CARGO_PKG_VERSION").into(),
            seed,
            shard,
            tasks: (tasks.start, tasks.end),
            total_tasks,
            complete: true,
            threads: rayon::current_num_threads(),
            seconds: 0.0,
            outputs: vec![],
            folds: vec![],
            rows: None,
        })
    }

    /// The manifest of the merge of shards whose first (in task order) is `first`: a complete
    /// run over every task, taking the shards' summed run time `seconds`.
    pub fn merged(first: &Manifest, seconds: f64) -> Manifest {
        Manifest {
            shard: None,
            tasks: (0, first.total_tasks),
            complete: true,
            seconds,
            ..first.clone()
        }
    }
}

pub fn read_manifest(dir: &Path) -> Result<Manifest, AppError> {
    let p = dir.join(output::MANIFEST);
    let s = std::fs::read_to_string(&p).map_err(|source| AppError::Read {
        path: p.clone(),
        source,
    })?;
    serde_json::from_str(&s).map_err(|source| AppError::Manifest { path: p, source })
}

/// A timer and bookkeeping for one study run.
pub struct Run {
    pub started: Instant,
}

impl Run {
    pub fn start() -> Self {
        install_interrupt_handler();
        Run {
            started: Instant::now(),
        }
    }
    pub fn seconds(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }
}

/// Parameters as a JSON map (in spec order).
pub fn params_json(info: &ModelInfo, p: &[f64]) -> serde_json::Map<String, serde_json::Value> {
    info.parameters
        .iter()
        .zip(p)
        .map(|(d, v)| (d.name.to_string(), (*v).into()))
        .collect()
}

/// Per-task deterministic seed (independent of threads and shards).
pub fn task_seed(seed: u64, task: usize) -> u64 {
    use gaitlab_runtime::splitmix::{GOLDEN_GAMMA, mix64};
    mix64(seed ^ (task as u64).wrapping_mul(GOLDEN_GAMMA))
}

/// Serialises writes of progress messages from worker threads.
pub static LOG: Mutex<()> = Mutex::new(());

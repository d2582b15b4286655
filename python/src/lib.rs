//! `gaitlab._native`: the Rust side of the `gaitlab` Python package.
//!
//! Each function takes one JSON object of arguments (built by `gaitlab/__init__.py`) and
//! returns a string. The module is written without pyo3's proc macros (`default-features =
//! false`): then this crate's dependency graph has exactly the features of the CLI's
//! (`cargo build --release --no-default-features`), and a shared target directory reuses the
//! CLI's compiled `gaitlab` instead of compiling it a second time.
//!
//! Every function here goes through the same library functions the `gaitlab` command calls
//! (`gaitlab::app`, `gaitlab::commands`, `gaitlab::study`), so results are the CLI's: `walk`
//! returns the text `gaitlab walk --json` prints, studies write the CLI's CSV and
//! manifest.json into a directory that the Python layer reads back. The GIL is released while
//! computing; errors become the exceptions of `gaitlab._errors` (by the CLI's exit code and
//! error variant); a panic becomes `gaitlab.GaitlabError` instead of crossing the boundary.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use gaitlab::app::{self, AppError, WalkOptions};
use gaitlab::study::{self, Control, Shard, StudyCtx};
use gaitlab_runtime::error::{GaitError, SimError};
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, channel};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use pyo3::exceptions::{PyRuntimeError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyCFunction, PyDict, PyModule, PyTuple};
use pyo3::{ffi, intern};
use serde_json::Value;

/// An error on its way to Python: the exception class name in `gaitlab._errors`, the message
/// (what the CLI prints after `gaitlab: error: `), the CLI's exit code and details.
struct Failure {
    class: &'static str,
    message: String,
    exit_code: i32,
    reason: Option<String>,
    kind: &'static str,
}

impl From<AppError> for Failure {
    fn from(e: AppError) -> Failure {
        let message = e.to_string();
        let exit_code = e.exit_code();
        let (class, kind, reason) = match &e {
            AppError::Params(_) | AppError::Gait(GaitError::Params(_)) => {
                ("ParameterError", "parameter", None)
            }
            AppError::Gait(GaitError::Sim(s)) => (
                "NoGaitError",
                if matches!(s, SimError::Fell { .. }) {
                    "fell"
                } else {
                    "simulation"
                },
                Some(s.to_string()),
            ),
            AppError::Gait(GaitError::NoGait(r)) => ("NoGaitError", "no_gait", Some(r.to_string())),
            AppError::Gait(g @ GaitError::NoGaitSection(_)) => {
                ("NoGaitError", "no_gait_section", Some(g.to_string()))
            }
            AppError::Cancelled => ("GaitlabError", "cancelled", None),
            e if e.is_io() => ("GaitlabIOError", "io", None),
            // Variants added later: classified by the exit code the CLI would use.
            #[allow(unreachable_patterns)]
            _ => match exit_code {
                2 => ("SpecError", "spec", None),
                3 => ("NoGaitError", "no_gait", Some(message.clone())),
                _ => ("GaitlabError", "other", None),
            },
        };
        Failure {
            class,
            message,
            exit_code,
            reason,
            kind,
        }
    }
}

impl Failure {
    fn panic(payload: Box<dyn std::any::Any + Send>) -> Failure {
        let what = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        Failure {
            class: "GaitlabError",
            message: format!("internal error in gaitlab (please report it): {what}"),
            exit_code: 101,
            reason: None,
            kind: "panic",
        }
    }

    fn into_py(self, py: Python<'_>) -> PyErr {
        let make = || -> PyResult<PyErr> {
            let cls = py.import("gaitlab._errors")?.getattr(self.class)?;
            let kwargs = PyDict::new(py);
            kwargs.set_item("exit_code", self.exit_code)?;
            kwargs.set_item("reason", self.reason.as_deref())?;
            kwargs.set_item("kind", self.kind)?;
            let exc = cls.call((self.message.as_str(),), Some(&kwargs))?;
            Ok(PyErr::from_value(exc))
        };
        match make() {
            Ok(e) => e,
            Err(e) => e,
        }
    }
}

/// Runs `f` without the GIL, turning errors and panics into Python exceptions.
fn compute(py: Python<'_>, f: impl FnOnce() -> Result<String, AppError> + Send) -> PyResult<String> {
    let r = py.detach(move || match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(Failure::from(e)),
        Err(p) => Err(Failure::panic(p)),
    });
    r.map_err(|f| f.into_py(py))
}

/// The arguments of a native function: one JSON object.
struct Args(serde_json::Map<String, Value>);

impl Args {
    fn bad(&self, key: &str, what: &'static str) -> AppError {
        AppError::Argument { key: key.into(), expected: what }
    }
    fn str(&self, key: &str) -> Result<String, AppError> {
        self.0.get(key).and_then(Value::as_str).map(str::to_string).ok_or_else(|| self.bad(key, "a string"))
    }
    fn opt_str(&self, key: &str) -> Result<Option<String>, AppError> {
        match self.0.get(key) {
            None | Some(Value::Null) => Ok(None),
            Some(_) => self.str(key).map(Some),
        }
    }
    fn strs(&self, key: &str) -> Result<Vec<String>, AppError> {
        self.0
            .get(key)
            .and_then(Value::as_array)
            .and_then(|a| a.iter().map(|v| v.as_str().map(str::to_string)).collect())
            .ok_or_else(|| self.bad(key, "a list of strings"))
    }
    fn f64(&self, key: &str) -> Result<f64, AppError> {
        self.0.get(key).and_then(Value::as_f64).ok_or_else(|| self.bad(key, "a number"))
    }
    fn u64(&self, key: &str) -> Result<u64, AppError> {
        self.0.get(key).and_then(Value::as_u64).ok_or_else(|| self.bad(key, "a non-negative integer"))
    }
    fn usize(&self, key: &str) -> Result<usize, AppError> {
        self.u64(key).map(|v| v as usize)
    }
    fn opt_usize(&self, key: &str) -> Result<Option<usize>, AppError> {
        match self.0.get(key) {
            None | Some(Value::Null) => Ok(None),
            Some(_) => self.usize(key).map(Some),
        }
    }
    fn bool(&self, key: &str) -> Result<bool, AppError> {
        self.0.get(key).and_then(Value::as_bool).ok_or_else(|| self.bad(key, "a boolean"))
    }
}

/// Runs `f` on a pool of `threads` worker threads (all cores when `None`).
fn in_pool<T: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> Result<T, AppError> + Send,
) -> Result<T, AppError> {
    match threads {
        None => f(),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build()
            .map_err(|source| AppError::StartThreads { threads: n, source })?
            .install(f),
    }
}

fn utf8(buf: Vec<u8>) -> String {
    String::from_utf8_lossy(&buf).into_owned()
}

/// The walk options of `gaitlab walk` (built as the CLI builds them).
fn walk_options(tol: f64, search: &str, seed: u64, attempts: usize) -> Result<WalkOptions, AppError> {
    app::walk_options(tol, search, seed, attempts.max(1))
}

fn study_ctx(out: &str, seed: u64, shard: Option<&str>, progress: bool) -> Result<StudyCtx, AppError> {
    Ok(StudyCtx {
        out: PathBuf::from(out),
        seed,
        shard: shard.map(Shard::parse).transpose()?,
        progress,
    })
}


/// JSON list of the bundled models: name, title, spec file, parameters (name, default, unit,
/// doc, leg), legs, coordinates, the state components a basin grid can use, and whether the
/// model has double support (so `grf` applies).
fn models_json(_: &Args, _: &Control) -> Result<String, AppError> {
    let mut list = Vec::new();
    for name in app::bundled() {
        let info = app::info(name).ok_or_else(|| AppError::UnknownModel(name.to_string()))?;
        let leg_name = |leg: usize| info.legs.map(|l| l.names[leg]).unwrap_or(["A", "B"][leg]);
        let params: Vec<Value> = info
            .parameters
            .iter()
            .map(|p| {
                serde_json::json!({
                    "name": p.name,
                    "default": p.default,
                    "unit": p.unit,
                    "doc": p.doc,
                    "leg": p.leg.map(|(base, leg)| serde_json::json!({"base": base, "leg": leg_name(leg)})),
                })
            })
            .collect();
        let coords: Vec<Value> = info
            .coordinates
            .iter()
            .map(|c| serde_json::json!({"name": c.name, "unit": c.unit, "doc": c.doc}))
            .collect();
        list.push(serde_json::json!({
            "name": info.name,
            "title": info.title,
            "spec_file": info.spec_file,
            "parameters": params,
            "legs": info.legs.map(|l| serde_json::json!({"names": l.names, "per_leg": l.per_leg})),
            "coordinates": coords,
            "state_components": study::basin::state_components(info),
            "double_support": info.gait.is_some_and(|g| g.liftoff.is_some()),
        }));
    }
    Ok(serde_json::to_string(&list)?)
}

/// Resolves a spec argument (`pw`, `specs/pw.toml`) and parameter overrides: JSON
/// `{"model": name, "parameters": {name: value, ...}}`.
fn resolve(a: &Args, _: &Control) -> Result<String, AppError> {
    let name = app::resolve_spec(&a.str("spec")?)?;
    let info = app::info(name).expect("resolved model");
    let p = app::parameters(info, &a.strs("sets")?)?;
    Ok(serde_json::json!({"model": name, "parameters": study::params_json(info, &p)}).to_string())
}

/// `gaitlab walk SPEC --set ... --json`: the JSON text the CLI prints.
fn walk_json(a: &Args, _: &Control) -> Result<String, AppError> {
    let name = app::resolve_spec(&a.str("spec")?)?;
    let search = a.opt_str("search")?.unwrap_or_else(|| "all".into());
    let opts = walk_options(a.f64("tol")?, &search, a.u64("seed")?, a.usize("attempts")?)?;
    let mut out = Vec::new();
    gaitlab::commands::walk(name, &a.strs("sets")?, &[], None, &opts, true, &mut out)?;
    Ok(utf8(out))
}

/// `gaitlab simulate SPEC --steps N --dt DT --csv CSV --quiet`: returns what it prints.
fn simulate(a: &Args, _: &Control) -> Result<String, AppError> {
    let name = app::resolve_spec(&a.str("spec")?)?;
    let opts = walk_options(a.f64("tol")?, "guess", 0, 0)?;
    let csv = a.str("csv")?;
    let mut out = Vec::new();
    gaitlab::commands::simulate(
        name,
        &a.strs("sets")?,
        &[],
        &opts.sim,
        a.usize("steps")?,
        Some(Path::new(&csv)),
        a.f64("dt")?,
        true,
        &mut out,
    )?;
    Ok(utf8(out))
}

/// `gaitlab grf SPEC --csv CSV [--plot PLOT]`: returns what it prints.
fn grf(a: &Args, _: &Control) -> Result<String, AppError> {
    let name = app::resolve_spec(&a.str("spec")?)?;
    let opts = walk_options(a.f64("tol")?, "all", 1, 1)?;
    let (csv, plot) = (a.str("csv")?, a.opt_str("plot")?);
    let mut out = Vec::new();
    gaitlab::commands::grf(
        name,
        &a.strs("sets")?,
        &opts,
        Some(Path::new(&csv)),
        plot.as_deref().map(Path::new),
        &mut out,
    )?;
    Ok(utf8(out))
}

/// The settings common to the studies: context and thread count.
fn study_of(a: &Args) -> Result<(StudyCtx, Option<usize>), AppError> {
    let ctx = study_ctx(
        &a.str("out")?,
        a.u64("seed")?,
        a.opt_str("shard")?.as_deref(),
        a.bool("progress")?,
    )?;
    Ok((ctx, a.opt_usize("threads")?))
}

/// `gaitlab sweep`: writes sweep.csv, the figure and manifest.json into `out`; returns what
/// the CLI prints.
fn sweep(a: &Args, control: &Control) -> Result<String, AppError> {
    let name = app::resolve_spec(&a.str("spec")?)?;
    let info = app::info(name).expect("resolved model");
    let method = study::sweep::Method::parse(&a.str("method")?)?;
    let settings = study::sweep::SweepSettings {
        vary: study::Vary::parse(info, &a.str("vary")?)?,
        method,
        steps: a.usize("steps")?,
        keep: a.usize("keep")?,
        sets: a.strs("sets")?,
        tol: a.f64("tol")?,
        figure: a.str("figure")?,
    };
    let (ctx, threads) = study_of(a)?;
    let mut w = Vec::new();
    in_pool(threads, || {
        study::sweep::sweep_with(name, &settings, &ctx, control, &mut w)
    })?;
    Ok(utf8(w))
}

/// `gaitlab domain`: writes domain.csv, the figure(s) and manifest.json into `out`.
fn domain(a: &Args, control: &Control) -> Result<String, AppError> {
    let name = app::resolve_spec(&a.str("spec")?)?;
    let info = app::info(name).expect("resolved model");
    let settings = study::domain::DomainSettings {
        vary: a
            .strs("vary")?
            .iter()
            .map(|v| study::Vary::parse(info, v))
            .collect::<Result<_, _>>()?,
        sets: a.strs("sets")?,
        tol: a.f64("tol")?,
        figure: a.str("figure")?,
    };
    let (ctx, threads) = study_of(a)?;
    let mut w = Vec::new();
    in_pool(threads, || {
        study::domain::domain_with(name, &settings, &ctx, control, &mut w)
    })?;
    Ok(utf8(w))
}

/// `gaitlab basin`: writes basin.csv, the figure and manifest.json into `out`.
fn basin(a: &Args, control: &Control) -> Result<String, AppError> {
    let name = app::resolve_spec(&a.str("spec")?)?;
    let info = app::info(name).expect("resolved model");
    let grid = a.strs("grid")?;
    if grid.len() != 2 {
        return Err(AppError::BasinAxes(grid.len()));
    }
    let axis = |s: &str| study::basin::BasinAxis::parse(info, s);
    let settings = study::basin::BasinSettings {
        axes: [axis(&grid[0])?, axis(&grid[1])?],
        max_steps: a.usize("max_steps")?,
        sets: a.strs("sets")?,
        tol: a.f64("tol")?,
        figure: a.str("figure")?,
    };
    let (ctx, threads) = study_of(a)?;
    let mut w = Vec::new();
    in_pool(threads, || {
        study::basin::basin_with(name, &settings, &ctx, control, &mut w)
    })?;
    Ok(utf8(w))
}

/// `gaitlab merge DIRS --out OUT`.
fn merge(a: &Args, _: &Control) -> Result<String, AppError> {
    let dirs: Vec<PathBuf> = a.strs("dirs")?.iter().map(Into::into).collect();
    let out = a.str("out")?;
    let mut w = Vec::new();
    study::merge::merge(&dirs, Path::new(&out), &mut w)?;
    Ok(utf8(w))
}

/// Whether the library's study interrupt flag is set (never from Python: see
/// `keep_python_sigint`).
fn interrupted(_: &Args, _: &Control) -> Result<String, AppError> {
    Ok(study::interrupted().to_string())
}

/// The studies install a Ctrl-C handler (the `ctrlc` crate) the first time one runs, which
/// would replace Python's SIGINT handler for the rest of the session (and make a second
/// Ctrl-C exit the interpreter). Tell the library never to install it: Ctrl-C always raises
/// KeyboardInterrupt in Python, which abandons and cancels the running job (`_run` in
/// gaitlab/__init__.py, `abandon` here).
fn keep_python_sigint() {
    study::leave_interrupts_to_host();
}

/// A native function: its arguments and the [`Control`] of its run (studies count their tasks
/// in it and stop when it is cancelled; the other functions ignore it).
type Native = fn(&Args, &Control) -> Result<String, AppError>;

/// The native functions: name, docstring, implementation. Each is called as `f(json_args)`
/// (in the calling thread, without the GIL) or started in a thread of its own with `start`.
const FUNCTIONS: &[(&std::ffi::CStr, &std::ffi::CStr, Native)] = &[
    (c"models_json", c"models_json(args_json) -> str: the bundled models as JSON.", models_json),
    (c"resolve", c"resolve(args_json) -> str: model name and parameter values as JSON.", resolve),
    (c"walk_json", c"walk_json(args_json) -> str: what `gaitlab walk --json` prints.", walk_json),
    (c"simulate", c"simulate(args_json) -> str: `gaitlab simulate --csv`.", simulate),
    (c"grf", c"grf(args_json) -> str: `gaitlab grf --csv`.", grf),
    (c"sweep", c"sweep(args_json) -> str: `gaitlab sweep --out`.", sweep),
    (c"domain", c"domain(args_json) -> str: `gaitlab domain --out`.", domain),
    (c"basin", c"basin(args_json) -> str: `gaitlab basin --out`.", basin),
    (c"merge", c"merge(args_json) -> str: `gaitlab merge --out`.", merge),
    (c"interrupted", c"interrupted(args_json) -> str: the library's interrupt flag.", interrupted),
];

fn parse_args(text: &str) -> PyResult<Args> {
    match serde_json::from_str(text) {
        Ok(Value::Object(m)) => Ok(Args(m)),
        _ => Err(PyTypeError::new_err("expected a JSON object of arguments")),
    }
}

fn one_string(args: &Bound<'_, PyTuple>, what: &str) -> PyResult<String> {
    match args.len() {
        0 => Ok("{}".into()),
        1 => args.get_item(0)?.extract(),
        n => Err(PyTypeError::new_err(format!("expected {what}, got {n} arguments"))),
    }
}

fn add_function(
    m: &Bound<'_, PyModule>,
    name: &'static std::ffi::CStr,
    doc: &'static std::ffi::CStr,
    f: impl Fn(&Bound<'_, PyTuple>) -> PyResult<Py<PyAny>> + Send + 'static,
) -> PyResult<()> {
    let closure = move |args: &Bound<'_, PyTuple>, _kw: Option<&Bound<'_, PyDict>>| f(args);
    let func = PyCFunction::new_closure(m.py(), Some(name), Some(doc), closure)?;
    m.add(name.to_str().expect("ascii name"), func)
}

// Jobs: a computation in a Rust thread of its own, which never touches Python. The Python
// thread that started it waits for it in short, GIL-free slices (`wait`), so Ctrl-C raises
// KeyboardInterrupt at once; `abandon` then cancels the job (its study starts no further task,
// so the thread ends within about one task and writes no outputs) and the thread removes the
// job's temporary directory when it ends.

struct Job {
    rx: Receiver<Result<String, Failure>>,
    /// Set by `abandon`: a directory to remove once the computation has finished.
    cleanup: Arc<Mutex<Option<PathBuf>>>,
    /// The run's cancel flag and task counts (shared with the job's thread).
    control: Control,
}

static JOBS: Mutex<Option<HashMap<u64, Job>>> = Mutex::new(None);
static NEXT_JOB: AtomicU64 = AtomicU64::new(1);
/// Job threads that have not ended yet (abandoned ones included).
static RUNNING: AtomicUsize = AtomicUsize::new(0);

fn jobs() -> std::sync::MutexGuard<'static, Option<HashMap<u64, Job>>> {
    JOBS.lock().unwrap_or_else(|e| e.into_inner())
}

/// Counts a job thread in [`RUNNING`] while it lives (dropped last, after the cleanup).
struct Running;

impl Running {
    fn enter() -> Running {
        RUNNING.fetch_add(1, Ordering::SeqCst);
        Running
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        RUNNING.fetch_sub(1, Ordering::SeqCst);
    }
}

/// The body of a job's thread: runs `f`, sends its result (or its panic as a failure), then
/// removes the directory `abandon` left to it, if any.
fn run_job(
    f: Native,
    a: Args,
    control: Control,
    tx: std::sync::mpsc::Sender<Result<String, Failure>>,
    cleanup: Arc<Mutex<Option<PathBuf>>>,
    running: Running,
) {
    let r = match catch_unwind(AssertUnwindSafe(|| f(&a, &control))) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(Failure::from(e)),
        Err(p) => Err(Failure::panic(p)),
    };
    let _ = tx.send(r);
    // Only `abandon` sets a directory; whichever of it and this thread comes second removes it.
    if let Some(d) = cleanup.lock().unwrap_or_else(|e| e.into_inner()).take() {
        let _ = std::fs::remove_dir_all(d);
    }
    drop(running);
}

/// `start(name, args_json) -> int`: starts native function `name` in a thread of its own.
fn start(args: &Bound<'_, PyTuple>) -> PyResult<Py<PyAny>> {
    let py = args.py();
    let (name, text): (String, String) = args.extract()?;
    let f = FUNCTIONS
        .iter()
        .find(|(n, _, _)| n.to_str().ok() == Some(name.as_str()))
        .map(|t| t.2)
        .ok_or_else(|| PyTypeError::new_err(format!("no native function `{name}`")))?;
    let a = parse_args(&text)?;
    let (tx, rx) = channel();
    let cleanup: Arc<Mutex<Option<PathBuf>>> = Arc::default();
    let control = Control::default();
    let (cleanup2, control2, running) = (cleanup.clone(), control.clone(), Running::enter());
    std::thread::Builder::new()
        .name(format!("gaitlab-{name}"))
        .stack_size(64 << 20)
        .spawn(move || run_job(f, a, control2, tx, cleanup2, running))
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start a thread: {e}")))?;
    let id = NEXT_JOB.fetch_add(1, Ordering::Relaxed);
    jobs().get_or_insert_with(HashMap::new).insert(id, Job { rx, cleanup, control });
    Ok(id.into_pyobject(py)?.into_any().unbind())
}

/// `wait(id, timeout_s) -> (str, done, total) | None`: the job's result and its study's final
/// task counts once it is done (its error raised), `None` while it runs. Waits at most
/// `timeout_s` seconds, without the GIL. The counts come with the result because the job is
/// forgotten once its result is taken: a job that ends before its first `progress` call still
/// reports how many tasks it did.
fn wait(args: &Bound<'_, PyTuple>) -> PyResult<Py<PyAny>> {
    let py = args.py();
    let (id, timeout): (u64, f64) = args.extract()?;
    let rx = {
        let mut g = jobs();
        let job = g
            .as_mut()
            .and_then(|m| m.remove(&id))
            .ok_or_else(|| PyTypeError::new_err(format!("no job {id}")))?;
        job
    };
    let d = Duration::from_secs_f64(timeout.clamp(0.0, 3600.0));
    let (rx, r) = py.detach(move || {
        let r = rx.rx.recv_timeout(d);
        (rx, r)
    });
    match r {
        Ok(Ok(s)) => {
            let (done, total) = rx.control.progress();
            Ok((s, done, total).into_pyobject(py)?.into_any().unbind())
        }
        Ok(Err(f)) => Err(f.into_py(py)),
        Err(RecvTimeoutError::Timeout) => {
            jobs().get_or_insert_with(HashMap::new).insert(id, rx);
            Ok(py.None())
        }
        Err(RecvTimeoutError::Disconnected) => Err(PyRuntimeError::new_err(format!(
            "gaitlab job {id} ended without a result"
        ))),
    }
}

/// `progress(id) -> (done, total)`: the tasks the job's study has done and has in all;
/// `(0, 0)` before its tasks start (and for jobs that are not studies).
fn progress(args: &Bound<'_, PyTuple>) -> PyResult<Py<PyAny>> {
    let py = args.py();
    let (id,): (u64,) = args.extract()?;
    let counts = jobs()
        .as_ref()
        .and_then(|m| m.get(&id))
        .map(|j| j.control.progress())
        .ok_or_else(|| PyTypeError::new_err(format!("no job {id}")))?;
    Ok(counts.into_pyobject(py)?.into_any().unbind())
}

/// `running_jobs() -> int`: job threads that have not ended yet, abandoned ones included.
fn running_jobs(args: &Bound<'_, PyTuple>) -> PyResult<Py<PyAny>> {
    let py = args.py();
    if !args.is_empty() {
        return Err(PyTypeError::new_err("running_jobs() takes no arguments"));
    }
    Ok(RUNNING.load(Ordering::SeqCst).into_pyobject(py)?.into_any().unbind())
}

/// `abandon(id, cleanup_dir=None)`: forgets a running job and cancels it (a study starts no
/// further task, returns without writing its outputs, and its thread ends), and removes
/// `cleanup_dir` once the thread is done with it.
fn abandon(args: &Bound<'_, PyTuple>) -> PyResult<Py<PyAny>> {
    let py = args.py();
    let (id, dir): (u64, Option<String>) = args.extract()?;
    let job = jobs().as_mut().and_then(|m| m.remove(&id));
    if let Some(job) = job {
        job.control.cancel();
        *job.cleanup.lock().unwrap_or_else(|e| e.into_inner()) = dir.map(PathBuf::from);
        // Dropping the receiver tells the thread its result is not wanted; if it already
        // finished, remove the directory here.
        if job.rx.try_recv().is_ok() {
            if let Some(d) = job.cleanup.lock().unwrap_or_else(|e| e.into_inner()).take() {
                let _ = std::fs::remove_dir_all(d);
            }
        }
    }
    Ok(py.None())
}

fn init(m: &Bound<'_, PyModule>) -> PyResult<()> {
    keep_python_sigint();
    m.add(intern!(m.py(), "__version__"), env!("CARGO_PKG_VERSION"))?;
    for &(name, doc, f) in FUNCTIONS {
        add_function(m, name, doc, move |args| {
            let py = args.py();
            let a = parse_args(&one_string(args, "one JSON argument")?)?;
            let s = compute(py, move || f(&a, &Control::default()))?;
            Ok(s.into_pyobject(py)?.into_any().unbind())
        })?;
    }
    add_function(m, c"start", c"start(name, args_json) -> int: runs a native function in a thread of its own.", start)?;
    add_function(m, c"wait", c"wait(job, timeout_s) -> str | None: the job's result (None while it runs).", wait)?;
    add_function(m, c"abandon", c"abandon(job, cleanup_dir=None): cancel and forget a job; remove the directory when it ends.", abandon)?;
    add_function(m, c"progress", c"progress(job) -> (done, total): the tasks done and in all of the job's study.", progress)?;
    add_function(m, c"running_jobs", c"running_jobs() -> int: job threads not ended yet (abandoned ones included).", running_jobs)?;
    Ok(())
}

static mut MODULE_DEF: ffi::PyModuleDef = ffi::PyModuleDef {
    m_base: ffi::PyModuleDef_HEAD_INIT,
    m_name: c"gaitlab._native".as_ptr(),
    m_doc: c"The Rust side of the gaitlab package (use the functions of `gaitlab`).".as_ptr(),
    m_size: -1,
    m_methods: std::ptr::null_mut(),
    m_slots: std::ptr::null_mut(),
    m_traverse: None,
    m_clear: None,
    m_free: None,
};

/// The module's initialisation function (single-phase), called by Python's import.
///
/// # Safety
/// Called by the interpreter with the GIL held, once per process.
#[allow(non_snake_case)]
#[unsafe(no_mangle)]
pub unsafe extern "C" fn PyInit__native() -> *mut ffi::PyObject {
    let r = catch_unwind(|| {
        Python::attach(|py| {
            let module = unsafe { ffi::PyModule_Create(&raw mut MODULE_DEF) };
            if module.is_null() {
                return std::ptr::null_mut();
            }
            let m = match unsafe { Bound::from_owned_ptr(py, module) }.cast_into::<PyModule>() {
                Ok(m) => m,
                Err(e) => {
                    PyErr::from(e).restore(py);
                    return std::ptr::null_mut();
                }
            };
            match init(&m) {
                Ok(()) => m.into_ptr(),
                Err(e) => {
                    e.restore(py);
                    std::ptr::null_mut()
                }
            }
        })
    });
    r.unwrap_or(std::ptr::null_mut())
}

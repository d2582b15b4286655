//! `gaitlab._native`: the Rust side of the `gaitlab` Python package.
//!
//! Every function here goes through the same library functions the `gaitlab` command calls
//! (`gaitlab::app`, `gaitlab::commands`, `gaitlab::study`), so results are the CLI's: `walk`
//! returns the text `gaitlab walk --json` prints, studies write the CLI's CSV and
//! manifest.json into a directory that the Python layer reads back. The GIL is released while
//! computing; errors become the exceptions of `gaitlab._errors` (by the CLI's exit code and
//! error variant); a panic becomes `gaitlab.GaitlabError` instead of crossing the boundary.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use gaitlab::app::{self, AppError, Search, WalkOptions};
use gaitlab::study::{self, Shard, StudyCtx};
use gaitlab_runtime::error::{GaitError, SimError};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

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
            AppError::Spec(_) => ("SpecError", "spec", None),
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
            AppError::Gait(GaitError::NoGait(r)) => ("NoGaitError", "no_gait", Some(r.clone())),
            AppError::Gait(g @ GaitError::NoGaitSection(_)) => {
                ("NoGaitError", "no_gait_section", Some(g.to_string()))
            }
            AppError::Io(_) => ("GaitlabIOError", "io", None),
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
fn compute<T: Send>(
    py: Python<'_>,
    f: impl FnOnce() -> Result<T, AppError> + Send,
) -> PyResult<T> {
    let r = py.detach(move || match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(Failure::from(e)),
        Err(p) => Err(Failure::panic(p)),
    });
    r.map_err(|f| f.into_py(py))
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
            .map_err(|e| AppError::Io(format!("cannot start {n} threads: {e}")))?
            .install(f),
    }
}

fn utf8(buf: Vec<u8>) -> String {
    String::from_utf8_lossy(&buf).into_owned()
}

/// The walk options of `gaitlab walk` (the CLI builds them the same way in src/main.rs).
fn walk_options(tol: f64, search: &str, seed: u64, attempts: usize) -> Result<WalkOptions, AppError> {
    let mut o = WalkOptions::default();
    o.sim.ode.rtol = tol;
    o.sim.ode.atol = tol;
    o.search = match search {
        "guess" => Search::Guess,
        "random" => Search::Random {
            seed,
            attempts,
            steps: 200,
        },
        other => {
            return Err(AppError::Spec(format!(
                "unknown --search `{other}` (expected `guess` or `random`)"
            )));
        }
    };
    Ok(o)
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
#[pyfunction]
fn models_json() -> PyResult<String> {
    let mut list = Vec::new();
    for name in app::bundled() {
        let info = app::info(name).ok_or_else(|| PyRuntimeError::new_err(format!("no model {name}")))?;
        let params: Vec<serde_json::Value> = info
            .parameters
            .iter()
            .map(|p| {
                serde_json::json!({
                    "name": p.name,
                    "default": p.default,
                    "unit": p.unit,
                    "doc": p.doc,
                    "leg": p.leg.map(|(base, leg)| serde_json::json!({
                        "base": base,
                        "leg": info.legs.map(|l| l.names[leg]).unwrap_or(["A", "B"][leg]),
                    })),
                })
            })
            .collect();
        let coords: Vec<serde_json::Value> = info
            .coordinates
            .iter()
            .map(|c| serde_json::json!({"name": c.name, "unit": c.unit, "doc": c.doc}))
            .collect();
        list.push(serde_json::json!({
            "name": info.name,
            "title": info.title,
            "spec_file": info.spec_file,
            "parameters": params,
            "legs": info.legs.map(|l| serde_json::json!({
                "names": l.names,
                "per_leg": l.per_leg,
            })),
            "coordinates": coords,
            "state_components": if info.gait.is_some() {
                study::basin::state_components(info)
            } else {
                vec![]
            },
            "double_support": info.gait.is_some_and(|g| g.liftoff.is_some()),
        }));
    }
    serde_json::to_string(&list).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// Resolves a spec argument (`pw`, `specs/pw.toml`) and parameter overrides: JSON
/// `{"model": name, "parameters": {name: value, ...}}`.
#[pyfunction]
fn resolve(py: Python<'_>, spec: String, sets: Vec<String>) -> PyResult<String> {
    compute(py, move || {
        let name = app::resolve_spec(&spec)?;
        let info = app::info(name).expect("resolved model");
        let p = app::parameters(info, &sets)?;
        let v = serde_json::json!({
            "model": name,
            "parameters": study::params_json(info, &p),
        });
        Ok(v.to_string())
    })
}

/// `gaitlab walk SPEC --set ... --json`: the JSON text the CLI prints.
#[pyfunction]
#[pyo3(signature = (spec, sets, tol, search, seed, attempts))]
fn walk_json(
    py: Python<'_>,
    spec: String,
    sets: Vec<String>,
    tol: f64,
    search: String,
    seed: u64,
    attempts: usize,
) -> PyResult<String> {
    compute(py, move || {
        let name = app::resolve_spec(&spec)?;
        let opts = walk_options(tol, &search, seed, attempts)?;
        let mut out = Vec::new();
        gaitlab::commands::walk(name, &sets, &opts, true, &mut out)?;
        Ok(utf8(out))
    })
}

/// `gaitlab simulate SPEC --steps N --dt DT --csv CSV --quiet`: returns what it prints.
#[pyfunction]
#[pyo3(signature = (spec, sets, tol, steps, dt, csv))]
fn simulate(
    py: Python<'_>,
    spec: String,
    sets: Vec<String>,
    tol: f64,
    steps: usize,
    dt: f64,
    csv: String,
) -> PyResult<String> {
    compute(py, move || {
        let name = app::resolve_spec(&spec)?;
        let opts = walk_options(tol, "guess", 0, 0)?;
        let mut out = Vec::new();
        gaitlab::commands::simulate(name, &sets, &opts.sim, steps, Some(&csv), dt, true, &mut out)?;
        Ok(utf8(out))
    })
}

/// `gaitlab grf SPEC --csv CSV [--plot PLOT]`: returns what it prints.
#[pyfunction]
#[pyo3(signature = (spec, sets, tol, csv, plot=None))]
fn grf(
    py: Python<'_>,
    spec: String,
    sets: Vec<String>,
    tol: f64,
    csv: String,
    plot: Option<String>,
) -> PyResult<String> {
    compute(py, move || {
        let name = app::resolve_spec(&spec)?;
        let opts = walk_options(tol, "guess", 0, 0)?;
        let mut out = Vec::new();
        gaitlab::commands::grf(name, &sets, &opts, Some(&csv), plot.as_deref(), &mut out)?;
        Ok(utf8(out))
    })
}

/// `gaitlab sweep`: writes sweep.csv, the figure and manifest.json into `out`; returns what
/// the CLI prints.
#[pyfunction]
#[pyo3(signature = (spec, sets, tol, vary, method, steps, keep, out, seed, shard, threads, progress, figure))]
#[allow(clippy::too_many_arguments)]
fn sweep(
    py: Python<'_>,
    spec: String,
    sets: Vec<String>,
    tol: f64,
    vary: String,
    method: String,
    steps: usize,
    keep: usize,
    out: String,
    seed: u64,
    shard: Option<String>,
    threads: Option<usize>,
    progress: bool,
    figure: String,
) -> PyResult<String> {
    compute(py, move || {
        let name = app::resolve_spec(&spec)?;
        let info = app::info(name).expect("resolved model");
        let method = match method.as_str() {
            "continuation" => study::sweep::Method::Continuation,
            "brute" => study::sweep::Method::Brute,
            other => {
                return Err(AppError::Spec(format!(
                    "unknown --method `{other}` (expected `continuation` or `brute`)"
                )));
            }
        };
        let settings = study::sweep::SweepSettings {
            vary: study::Vary::parse(info, &vary)?,
            method,
            steps,
            keep,
            sets,
            tol,
            figure,
        };
        let ctx = study_ctx(&out, seed, shard.as_deref(), progress)?;
        let mut w = Vec::new();
        in_pool(threads, || study::sweep::sweep(name, &settings, &ctx, &mut w))?;
        Ok(utf8(w))
    })
}

/// `gaitlab domain`: writes domain.csv, the figure(s) and manifest.json into `out`.
#[pyfunction]
#[pyo3(signature = (spec, sets, tol, vary, out, seed, shard, threads, progress, figure))]
#[allow(clippy::too_many_arguments)]
fn domain(
    py: Python<'_>,
    spec: String,
    sets: Vec<String>,
    tol: f64,
    vary: Vec<String>,
    out: String,
    seed: u64,
    shard: Option<String>,
    threads: Option<usize>,
    progress: bool,
    figure: String,
) -> PyResult<String> {
    compute(py, move || {
        let name = app::resolve_spec(&spec)?;
        let info = app::info(name).expect("resolved model");
        let settings = study::domain::DomainSettings {
            vary: vary
                .iter()
                .map(|v| study::Vary::parse(info, v))
                .collect::<Result<_, _>>()?,
            sets,
            tol,
            figure,
        };
        let ctx = study_ctx(&out, seed, shard.as_deref(), progress)?;
        let mut w = Vec::new();
        in_pool(threads, || study::domain::domain(name, &settings, &ctx, &mut w))?;
        Ok(utf8(w))
    })
}

/// `gaitlab basin`: writes basin.csv, the figure and manifest.json into `out`.
#[pyfunction]
#[pyo3(signature = (spec, sets, tol, grid, max_steps, out, seed, shard, threads, progress, figure))]
#[allow(clippy::too_many_arguments)]
fn basin(
    py: Python<'_>,
    spec: String,
    sets: Vec<String>,
    tol: f64,
    grid: Vec<String>,
    max_steps: usize,
    out: String,
    seed: u64,
    shard: Option<String>,
    threads: Option<usize>,
    progress: bool,
    figure: String,
) -> PyResult<String> {
    compute(py, move || {
        let name = app::resolve_spec(&spec)?;
        let info = app::info(name).expect("resolved model");
        if grid.len() != 2 {
            return Err(AppError::Spec(format!(
                "`basin` needs exactly two --grid axes, got {}",
                grid.len()
            )));
        }
        let axis = |s: &str| study::basin::BasinAxis::parse(info, s);
        let settings = study::basin::BasinSettings {
            axes: [axis(&grid[0])?, axis(&grid[1])?],
            max_steps,
            sets,
            tol,
            figure,
        };
        let ctx = study_ctx(&out, seed, shard.as_deref(), progress)?;
        let mut w = Vec::new();
        in_pool(threads, || study::basin::basin(name, &settings, &ctx, &mut w))?;
        Ok(utf8(w))
    })
}

/// `gaitlab merge DIRS --out OUT`.
#[pyfunction]
fn merge(py: Python<'_>, dirs: Vec<String>, out: String) -> PyResult<String> {
    compute(py, move || {
        let dirs: Vec<PathBuf> = dirs.iter().map(Into::into).collect();
        if dirs.is_empty() {
            return Err(AppError::Spec("`merge` needs the shard directories".into()));
        }
        let m = study::read_manifest(&dirs[0])?;
        let out = Path::new(&out);
        let mut w = Vec::new();
        match m.command.as_str() {
            "sweep" => study::sweep::merge_sweeps(&dirs, out, &mut w)?,
            "domain" => study::domain::merge_domains(&dirs, out, &mut w)?,
            "basin" => study::basin::merge_basins(&dirs, out, &mut w)?,
            other => return Err(AppError::Spec(format!("cannot merge `{other}` outputs"))),
        }
        Ok(utf8(w))
    })
}

/// Whether the library's study interrupt flag is set (it is never set from Python: see
/// `keep_python_sigint`).
#[pyfunction]
fn interrupted() -> bool {
    study::interrupted()
}

/// The studies install a Ctrl-C handler (the `ctrlc` crate) the first time one runs, which
/// would replace Python's SIGINT handler for the rest of the session (and make a second
/// Ctrl-C exit the interpreter). Install it now, once, and put Python's handlers back, so that
/// Ctrl-C always raises KeyboardInterrupt in Python.
fn keep_python_sigint() {
    #[cfg(unix)]
    unsafe {
        let mut int: libc::sigaction = std::mem::zeroed();
        let mut term: libc::sigaction = std::mem::zeroed();
        libc::sigaction(libc::SIGINT, std::ptr::null(), &mut int);
        libc::sigaction(libc::SIGTERM, std::ptr::null(), &mut term);
        study::install_interrupt_handler();
        libc::sigaction(libc::SIGINT, &int, std::ptr::null_mut());
        libc::sigaction(libc::SIGTERM, &term, std::ptr::null_mut());
    }
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    keep_python_sigint();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(models_json, m)?)?;
    m.add_function(wrap_pyfunction!(resolve, m)?)?;
    m.add_function(wrap_pyfunction!(walk_json, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(grf, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(domain, m)?)?;
    m.add_function(wrap_pyfunction!(basin, m)?)?;
    m.add_function(wrap_pyfunction!(merge, m)?)?;
    m.add_function(wrap_pyfunction!(interrupted, m)?)?;
    Ok(())
}

//! The errors of the command-line tool and the library functions behind it: one variant per
//! failure, carrying what failed (the flag and its value, the file, the line and key), with
//! the message the CLI prints after `gaitlab: error: ` as its `Display`.

use std::io;
use std::path::PathBuf;

use gaitlab_codegen::CodegenError;
use gaitlab_plot::PlotError;
use gaitlab_runtime::error::{GaitError, ParamError};

use crate::study::merge::MergeError;
use crate::study::output::OutputError;

/// Errors of the command-line tool.
#[derive(Debug, thiserror::Error)]
pub enum AppError {
    // ---- the spec argument and the model ----
    /// A SPEC argument that names no bundled model.
    #[error(
        "spec `{arg}` is not compiled into this gaitlab (bundled: {}). Specs are derived at build time: put it in specs/ and run `cargo build`",
        bundled.join(", ")
    )]
    NotBundled {
        arg: String,
        bundled: Vec<&'static str>,
    },
    /// A SPEC path (`specs/x.toml`) that is not a file, though its stem is a bundled model.
    #[error("{arg}: no such spec file (the bundled `{name}` is run by its name alone: `{name}`)")]
    NoSpecFile { arg: String, name: &'static str },
    /// A SPEC file whose text differs from the one compiled in.
    #[error(
        "{arg} has changed since gaitlab was built; run `cargo build` to derive its equations again (nothing is derived at run time)"
    )]
    SpecChanged { arg: String },
    /// A SPEC given by name whose source (`NAME.toml` in the spec directory) differs from the
    /// text compiled in.
    #[error(
        "`{name}` was built from {}, which has changed since; run `cargo build` to derive its equations again (nothing is derived at run time)",
        path.display()
    )]
    BundledSpecChanged { name: &'static str, path: PathBuf },
    /// `gaitlab bless` in a gaitlab built without the `derive` feature: its models are the
    /// committed copies themselves, there is no derivation to write.
    #[error(
        "bless writes the models this gaitlab derived when it was built, but it was built without the `derive` feature (its models are the committed copies in models/); build with the default features (`cargo build --release`) and run bless again"
    )]
    NotDerived,
    /// A model name that is not bundled (library callers that skip [`crate::app::resolve_spec`]).
    #[error("no bundled model `{0}`")]
    UnknownModel(String),
    /// `gaitlab check`: the spec file is invalid (file, line, column and key in the error).
    #[error(transparent)]
    Check(#[from] CodegenError),
    /// `gaitlab check --deny-warnings`: the spec is valid but has warnings (printed before).
    #[error(
        "{}: {count} warning{} (printed above), and --deny-warnings makes warnings errors",
        path.display(),
        if *count == 1 { "" } else { "s" }
    )]
    DeniedWarnings { path: PathBuf, count: usize },
    #[error(transparent)]
    Params(#[from] ParamError),
    #[error("{0}")]
    Gait(#[from] GaitError),
    /// Settings the batch simulator cannot run (`basin`, `bench`: DOP853 only).
    #[error(transparent)]
    Batch(#[from] gaitlab_runtime::batch::BatchError),
    /// `sweep` (continuation): no value of the grid has a gait (`reason`: why at the value
    /// nearest the default, where the search started).
    #[error(
        "no value of {name} (the sweep's {values} values) has a gait (nearest the default: {reason})"
    )]
    NoGaitOnGrid {
        name: String,
        values: usize,
        reason: Box<AppError>,
    },

    // ---- files ----
    #[error("cannot read {}: {source}", path.display())]
    Read { path: PathBuf, source: io::Error },
    #[error("cannot write {}: {source}", path.display())]
    Write { path: PathBuf, source: io::Error },
    #[error("cannot create {}: {source}", path.display())]
    Create { path: PathBuf, source: io::Error },
    /// Writing a stream (a CSV being written row by row) failed; the message is the OS error.
    #[error("{source}")]
    Stream { path: PathBuf, source: io::Error },
    /// A `manifest.json` that is not a manifest.
    #[error("{}: {source}", path.display())]
    Manifest {
        path: PathBuf,
        source: serde_json::Error,
    },
    /// The settings recorded in a shard's manifest are not the study's.
    #[error("manifest settings: {0}")]
    ManifestSettings(serde_json::Error),
    #[error("{0}")]
    Json(#[from] serde_json::Error),
    /// `equations --format python` met generated code it cannot translate.
    #[error("cannot export the equations of `{model}` as Python: {source}")]
    Export {
        model: &'static str,
        source: crate::equations_python::ExportError,
    },
    #[error("{0}")]
    Plot(#[from] PlotError),
    /// A study CSV without a column its figure needs.
    #[error("{file} has no column `{column}`")]
    CsvColumn { file: &'static str, column: String },
    /// A study CSV whose row count is not the grid's.
    #[error("{file} has {rows} rows, the grid has {cells} cells")]
    CsvRows {
        file: &'static str,
        rows: usize,
        cells: usize,
    },
    #[error(transparent)]
    Merge(#[from] MergeError),
    /// An output that cannot be written (a figure name outside the output directory).
    #[error(transparent)]
    Output(#[from] OutputError),

    // ---- flags ----
    /// A flag value without the expected form: `` `--set x`: expected NAME=VALUE, e.g. … ``.
    #[error("`{flag} {value}`: expected {expected}")]
    Syntax {
        flag: &'static str,
        value: String,
        expected: String,
    },
    /// A flag value of the right form whose part cannot be used (a bad unit, a zero count).
    #[error("`{flag} {value}`: {reason}")]
    BadValue {
        flag: &'static str,
        value: String,
        reason: String,
    },
    /// A count flag outside its bounds.
    #[error("{flag} {value}: must be between {min} and {max}")]
    OutOfRange {
        flag: &'static str,
        value: usize,
        min: usize,
        max: usize,
    },
    /// `--tol` outside (0, 1).
    #[error("--tol {}: the integration tolerance must be in (0, 1), e.g. 1e-10", num(*.0))]
    Tolerance(f64),
    /// A value that must be positive (`--dt`; `--fps` and `--tol` say what they got).
    #[error("{flag} must be positive{}", got.map(|v| format!(", got {}", num(v))).unwrap_or_default())]
    NotPositive {
        flag: &'static str,
        got: Option<f64>,
    },
    /// A count that must be at least 1 (`--steps`, `--periods`, `` `--max-steps` ``).
    #[error("{flag} must be at least 1")]
    Zero { flag: &'static str },
    /// A grid or range with more cells (values) than accepted (docs/limits.md).
    #[error("{what}: {count} {unit}; at most {max} are accepted (docs/limits.md)")]
    TooLarge {
        what: String,
        count: u128,
        unit: &'static str,
        max: usize,
    },
    /// A value flag above its bound (`--fps`).
    #[error("{flag} {}: at most {} is accepted", num(*value), num(*max))]
    Exceeds {
        flag: &'static str,
        value: f64,
        max: f64,
    },
    /// A value flag below its bound (`simulate --dt`).
    #[error("{flag} {}: at least {} is accepted", num(*value), num(*min))]
    TooFine {
        flag: &'static str,
        value: f64,
        min: f64,
    },
    /// A time series sampled so finely that it would have more rows than accepted.
    #[error(
        "--dt {}: the time series of {steps} steps has more than {max} rows at this interval; give a larger --dt or fewer --steps (nothing was kept)",
        num(*dt)
    )]
    TooManyRows { dt: f64, steps: usize, max: usize },
    /// An animation with more frames than accepted.
    #[error(
        "the animation would have {frames} frames (--steps {steps} at --fps {}); at most {max} are drawn: lower --fps or --steps",
        num(*fps)
    )]
    TooManyFrames {
        frames: usize,
        steps: usize,
        fps: f64,
        max: usize,
    },
    /// A file larger than accepted (a study file).
    #[error("{}: the file is larger than {max} bytes, the largest accepted", path.display())]
    FileTooLarge { path: PathBuf, max: u64 },
    /// A choice flag with a value that is none of its choices.
    #[error("unknown {flag} `{value}` (expected {expected})")]
    UnknownChoice {
        flag: &'static str,
        value: String,
        expected: &'static str,
    },
    /// `--from NAME=…` with a NAME that is not a state component at the section.
    #[error(
        "`--from {arg}`: `{name}` is not a state component at the section of model `{model}`; its components are: {}",
        components.join(", ")
    )]
    UnknownComponent {
        arg: String,
        name: String,
        model: &'static str,
        components: Vec<String>,
    },
    /// `--section NAME` naming neither a guard nor a scalar.
    #[error(
        "--section {name}: model `{model}` has no guard or scalar of that name; its sections are: {}",
        sections.join(", ")
    )]
    UnknownSection {
        name: String,
        model: &'static str,
        sections: Vec<&'static str>,
    },
    /// `--threads N` could not start its pool.
    #[error("--threads {threads}: cannot start the threads: {source}")]
    Threads {
        threads: usize,
        source: rayon::ThreadPoolBuildError,
    },
    /// A pool of this many threads could not start (`bench-studies`, the Python package).
    #[error("cannot start {threads} threads: {source}")]
    StartThreads {
        threads: usize,
        source: rayon::ThreadPoolBuildError,
    },
    /// `bench-studies --threads` with a 0 or no count.
    #[error("--threads: give thread counts of at least 1")]
    ThreadCounts,
    /// An axis of a study that cannot be drawn (`what` names it: `` `--vary mu_B` ``).
    #[error("{what}: {problem}")]
    Axis { what: String, problem: AxisProblem },

    // ---- commands ----
    #[error("`domain` varies 2 or 3 parameters (one `--vary` each), got {0}")]
    DomainDimensions(usize),
    #[error("`--vary {0}` overlaps another `--vary`: each parameter may be varied once")]
    VaryOverlap(String),
    #[error("`basin` needs exactly two --grid axes, got {0}")]
    BasinAxes(usize),
    #[error("both grid axes vary `{0}`: give two different state components")]
    SameGridAxis(String),
    /// A `--grid` axis naming no free state component at the section.
    #[error(
        "`{name}` is not a free state component of model `{model}` at its section (start mode `{mode}`); valid names: {}",
        names.join(", ")
    )]
    NotFreeComponent {
        name: String,
        model: &'static str,
        mode: &'static str,
        names: Vec<String>,
    },
    #[error(
        "`{0}` has no double support: its ground reaction force is impulsive at heel strike; `grf` is for the spring-legged walkers"
    )]
    NoDoubleSupport(&'static str),
    #[error("`grf` needs --csv FILE and/or --plot FILE.svg")]
    GrfNeedsOutput,
    #[error("`{0}` has no [gait] section")]
    NoGaitSpec(&'static str),
    #[error(
        "`{model}` cannot be drawn as legs: its [gait] names no `{key}` point (`phase` and `animate` measure each leg from the hip to its foot; docs/spec.md 4.19)"
    )]
    NoLegGeometry {
        model: &'static str,
        key: &'static str,
    },
    #[error("`phase` is a single task: --shard does not apply")]
    PhaseSharded,
    #[error("leg A never touched down")]
    NoTouchdown,
    #[error("the simulation ended before the window")]
    WindowNotReached,

    // ---- study files ----
    /// A study file that is not valid TOML or has an unknown or mistyped key.
    #[error("{}:{line}:{column}: {message}", file.display())]
    StudyToml {
        file: PathBuf,
        line: usize,
        column: usize,
        message: String,
    },
    /// A key of a study file with a value that cannot be used.
    #[error("{}:{line}:{column}: key `{key}`: {reason}", file.display())]
    StudyKey {
        file: PathBuf,
        line: usize,
        column: usize,
        key: &'static str,
        reason: String,
    },
    #[error("{}: key `tol`: {} is not a tolerance (expected a value in (0, 0.01))", file.display(), num(*tol))]
    StudyTolerance { file: PathBuf, tol: f64 },
    #[error(
        "{}: keys `steps`/`keep`: keep {keep} of {steps} steps (need 1 <= keep <= steps)",
        file.display()
    )]
    StudyKeep {
        file: PathBuf,
        keep: usize,
        steps: usize,
    },

    /// An argument of a language binding (the Python package) of the wrong type.
    #[error("internal: argument `{key}` must be {expected}")]
    Argument { key: String, expected: &'static str },

    /// A study its host cancelled ([`crate::study::Control::cancel`]: the Python package on
    /// KeyboardInterrupt); it stopped before writing its outputs.
    #[error("the study was cancelled before it finished; its outputs were not written")]
    Cancelled,
}

/// A number for a message (see [`gaitlab_runtime::error::num`]).
pub use gaitlab_runtime::error::num;

/// Why a study axis `START:STOP:COUNT` cannot be drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum AxisProblem {
    #[error("COUNT must be at least 1")]
    ZeroCount,
    #[error("START and STOP must be finite")]
    NotFinite,
    /// STOP − START overflows (`-1e308:1e308`): the values between would not be finite.
    #[error("STOP - START must be finite (the values between START and STOP would overflow)")]
    Span,
    /// The span is finite but not in degrees (the heat map's axis of an angle).
    #[error(
        "START and STOP are too far apart to be drawn: STOP − START (in degrees for an angle) overflows"
    )]
    TooWide,
    #[error("START and STOP are equal; use COUNT 1 for a single value")]
    Equal,
}

impl AppError {
    /// Process exit code: 2 for bad input, 3 when the walker fails or no gait is found.
    pub fn exit_code(&self) -> i32 {
        match self {
            AppError::Gait(GaitError::Params(_)) => 2,
            AppError::Gait(_) | AppError::NoGaitOnGrid { .. } => 3,
            // As a process stopped by SIGINT (the command's own Ctrl-C exit code).
            AppError::Cancelled => 130,
            _ => 2,
        }
    }

    /// Whether reading or writing a file failed (rather than the input being wrong).
    pub fn is_io(&self) -> bool {
        matches!(
            self,
            AppError::Read { .. }
                | AppError::Write { .. }
                | AppError::Create { .. }
                | AppError::Stream { .. }
                | AppError::Manifest { .. }
                | AppError::ManifestSettings(_)
                | AppError::Json(_)
                | AppError::Plot(_)
                | AppError::CsvColumn { .. }
                | AppError::CsvRows { .. }
                | AppError::StartThreads { .. }
        )
    }
}

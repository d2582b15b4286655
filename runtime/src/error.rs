//! Layered errors of the runtime: parameters, dynamics, simulation, gait search.

use thiserror::Error;

/// Invalid parameter values.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum ParamError {
    #[error("model `{model}` has no parameter `{name}`{hint}; its parameters are: {known}")]
    Unknown {
        model: String,
        name: String,
        hint: String,
        known: String,
    },
    #[error("parameter `{name}` = {value}: {reason}")]
    Invalid {
        name: String,
        value: String,
        reason: String,
    },
    #[error("{message}: `{check}` fails with {values} (spec line {line})")]
    Check {
        message: String,
        check: String,
        values: String,
        line: u32,
    },
    #[error(
        "body `{body}` would have mass {mass} with these parameters ({values}); masses must be positive"
    )]
    Mass {
        body: String,
        mass: f64,
        values: String,
    },
    #[error("expected {expected} parameter values, got {got}")]
    Count { expected: usize, got: usize },
}

/// Failures of the equations of motion themselves.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum DynamicsError {
    #[error(
        "the {what} is singular in mode `{mode}` (no usable pivot in column {column}); the configuration is degenerate"
    )]
    Singular {
        mode: String,
        what: &'static str,
        column: usize,
    },
    #[error("non-finite state in mode `{mode}`")]
    NonFinite { mode: String },
}

/// Why a simulation stopped early.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum SimError {
    #[error("the walker fell at step {step} (t = {t:.4} s): {message}")]
    Fell {
        step: usize,
        t: f64,
        message: String,
    },
    #[error(
        "step {step} did not end within {max_time} s (no `{guard}` event): the walker stopped or rocks in place"
    )]
    StepTooLong {
        step: usize,
        max_time: f64,
        guard: String,
    },
    #[error("at t = {t:.6} s in mode `{mode}`: {source}")]
    Dynamics {
        t: f64,
        mode: String,
        source: DynamicsError,
    },
    #[error("integration failed at t = {t:.6} s in mode `{mode}`: {message}")]
    Integrate {
        t: f64,
        mode: String,
        message: String,
    },
    #[error("reset `{reset}` has no solution: {message}")]
    Reset { reset: String, message: String },
}

/// Failures of the periodic-gait search.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum GaitError {
    #[error(transparent)]
    Params(#[from] ParamError),
    #[error("from the initial guess: {0}")]
    Sim(#[from] SimError),
    #[error("no periodic gait found: {0}")]
    NoGait(String),
    #[error("the model `{0}` declares no [gait] section")]
    NoGaitSection(String),
    /// The search found no periodic gait: why each of its sources failed.
    #[error("no periodic gait found: {}", reasons.join("; "))]
    NotFound { reasons: Vec<String> },
}

impl GaitError {
    /// The message without the "no periodic gait found" prefix (for nesting in other messages).
    pub fn reason(&self) -> String {
        match self {
            GaitError::NoGait(s) => s.clone(),
            GaitError::NotFound { reasons } => reasons.join("; "),
            other => other.to_string(),
        }
    }
}

/// Why a run from a start did not settle into a periodic gait.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum SettleError {
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error("no periodic gait of period up to {window} after {steps} steps")]
    NoPeriod { window: usize, steps: usize },
    #[error("Newton on the {period}-step map from the end of the run: {reason}")]
    Newton { period: usize, reason: String },
}

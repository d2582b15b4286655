//! Layered errors of the runtime: parameters, dynamics, simulation, gait search.
//!
//! Every failure is its own variant and carries its data (numbers, names, the underlying error
//! as its `source`); the Display texts are user contracts (the CLI prints them, tests match
//! them).

use thiserror::Error;

use crate::ode::IntegrateError;

/// A number for a message: as Rust prints it (`0.5`, `-1`, `80`) when that is short, in
/// scientific notation (`1e300`, `1e-20`) when its magnitude is below 1e-4 or at least 1e6.
pub fn num(x: f64) -> String {
    let a = x.abs();
    if x.is_finite() && a != 0.0 && !(1e-4..1e6).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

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
    /// The energy parameter cannot be reached from the guess ([`crate::gait::with_energy`]).
    #[error("parameter `{name}` = {value}: {source}")]
    Energy {
        name: String,
        value: f64,
        source: EnergyError,
    },
}

/// Why the velocities of a section point cannot be scaled to a total energy
/// ([`crate::gait::with_energy`]).
#[derive(Clone, Debug, Error, PartialEq)]
pub enum EnergyError {
    #[error(
        "the energy {energy} is below the potential energy {potential:.6} of the initial configuration"
    )]
    BelowPotential { energy: f64, potential: f64 },
    #[error("the initial guess has no velocity to scale")]
    NoVelocity,
}

/// Why a reset (the transition of a guard) has no solution.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum ResetError {
    /// The guard stops the walker instead of resetting it (`GuardAction::Fail`).
    #[error("{message}")]
    Fail { message: &'static str },
    #[error("push-off coordinate `{coordinate}` is not free during the impact")]
    PushOffNotFree { coordinate: &'static str },
    #[error("singular impact system (column {column}): the contact is degenerate")]
    SingularImpact { column: usize },
    #[error("no push-off impulse restores the kinetic energy")]
    NoPushOff,
    /// ∇h · f⁻ = 0 at the event: no saltation matrix exists.
    #[error("the guard is crossed tangentially (grazing)")]
    Grazing,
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
    #[error("integration failed at t = {t:.6} s in mode `{mode}`: {source}")]
    Integrate {
        t: f64,
        mode: String,
        source: IntegrateError<DynamicsError>,
    },
    #[error("reset `{reset}` has no solution: {source}")]
    Reset { reset: String, source: ResetError },
}

impl SimError {
    /// A failed integration of mode `mode` started at `t_start`: a failure of the equations of
    /// motion at the time they failed, any other failure of the integrator at the start time.
    pub fn integrating(t_start: f64, mode: &str, e: IntegrateError<DynamicsError>) -> SimError {
        match e {
            IntegrateError::Rhs { t, source } => SimError::Dynamics {
                t,
                mode: mode.into(),
                source,
            },
            other => SimError::Integrate {
                t: t_start,
                mode: mode.into(),
                source: other,
            },
        }
    }
}

/// Failures of the periodic-gait search.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum GaitError {
    #[error(transparent)]
    Params(#[from] ParamError),
    #[error("from the initial guess: {0}")]
    Sim(#[from] SimError),
    #[error("no periodic gait found: {0}")]
    NoGait(#[from] NoGait),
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
            GaitError::NoGait(why) => why.to_string(),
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
    #[error(
        "Newton on the {period}-step map from the end of the run: {}",
        source.reason()
    )]
    Newton { period: usize, source: GaitError },
}

/// Why Newton's method or the random search found no periodic gait (the text after "no
/// periodic gait found: ").
#[derive(Clone, Debug, Error, PartialEq)]
pub enum NoGait {
    #[error("Newton iterate {iterate} left the gait: {source}")]
    LeftGait { iterate: usize, source: SimError },
    #[error("Newton made no progress in {iterations} iterations (residual {residual:.3e})")]
    NoProgress { iterations: usize, residual: f64 },
    /// The SVD solve of the Newton system failed (nalgebra's reason).
    #[error("singular Newton system: {reason}")]
    SingularNewton { reason: &'static str },
    #[error("deflated Newton step is singular (only known gaits nearby)")]
    SingularDeflation,
    /// No backtracked step kept the walker walking at a bounded residual; `last` is the last
    /// failed trial simulation, if any.
    #[error(
        "Newton iteration stalled at residual {residual:.3e} ({})",
        last.as_ref().map(ToString::to_string).unwrap_or_default()
    )]
    Stalled {
        residual: f64,
        last: Option<SimError>,
    },
    #[error("Newton iteration did not converge in {max_iter} iterations")]
    NotConverged { max_iter: usize },
    #[error("random search: no stable gait in {attempts} attempts of {steps} steps (last: {last})")]
    RandomSearch {
        attempts: usize,
        steps: usize,
        last: RandomAttempt,
    },
}

/// How the last attempt of the random search failed.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum RandomAttempt {
    #[error("no attempt")]
    None,
    #[error(transparent)]
    Sim(SimError),
    #[error("no periodic gait after the transient")]
    NoPeriod,
    #[error(transparent)]
    Newton(Box<GaitError>),
}

/// Why natural-parameter continuation from the spec's default parameters found no gait.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum HomotopyError {
    #[error("the parameters are the defaults")]
    AtDefaults,
    /// The default parameters themselves are invalid.
    #[error(transparent)]
    Defaults(ParamError),
    /// No start on the section at the default parameters.
    #[error(transparent)]
    Start(GaitError),
    #[error("at the defaults: {}", .0.reason())]
    NewtonAtDefaults(GaitError),
    /// The intermediate parameters `percent` % of the way are invalid.
    #[error("at {percent:.0}% of the way: {source}")]
    Intermediate { percent: f64, source: GaitError },
    #[error(
        "the gait is lost at {percent:.1}% of the way to these parameters: {}",
        source.reason()
    )]
    Lost { percent: f64, source: GaitError },
    /// Newton at the target parameters from the continued gait.
    #[error("{}", .0.reason())]
    AtTarget(GaitError),
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The messages are user contracts: these are the texts the CLI printed before the errors
    /// carried their data.
    #[test]
    fn messages_are_unchanged() {
        let reset = |source| SimError::Reset {
            reset: "heelstrike".into(),
            source,
        };
        let cases: Vec<(String, &str)> = vec![
            (
                reset(ResetError::NoPushOff).to_string(),
                "reset `heelstrike` has no solution: no push-off impulse restores the kinetic energy",
            ),
            (
                reset(ResetError::SingularImpact { column: 3 }).to_string(),
                "reset `heelstrike` has no solution: singular impact system (column 3): the contact is degenerate",
            ),
            (
                reset(ResetError::PushOffNotFree { coordinate: "phi" }).to_string(),
                "reset `heelstrike` has no solution: push-off coordinate `phi` is not free during the impact",
            ),
            (
                reset(ResetError::Grazing).to_string(),
                "reset `heelstrike` has no solution: the guard is crossed tangentially (grazing)",
            ),
            (
                GaitError::from(NoGait::NoProgress {
                    iterations: 5,
                    residual: 0.0123,
                })
                .to_string(),
                "no periodic gait found: Newton made no progress in 5 iterations (residual 1.230e-2)",
            ),
            (
                NoGait::Stalled {
                    residual: 2e-3,
                    last: None,
                }
                .to_string(),
                "Newton iteration stalled at residual 2.000e-3 ()",
            ),
            (
                NoGait::SingularNewton {
                    reason: "SVD solve failed",
                }
                .to_string(),
                "singular Newton system: SVD solve failed",
            ),
            (
                NoGait::RandomSearch {
                    attempts: 3,
                    steps: 40,
                    last: RandomAttempt::NoPeriod,
                }
                .to_string(),
                "random search: no stable gait in 3 attempts of 40 steps (last: no periodic gait after the transient)",
            ),
            (RandomAttempt::None.to_string(), "no attempt"),
            (
                ParamError::Energy {
                    name: "E".into(),
                    value: 2.5,
                    source: EnergyError::NoVelocity,
                }
                .to_string(),
                "parameter `E` = 2.5: the initial guess has no velocity to scale",
            ),
            (
                SettleError::Newton {
                    period: 2,
                    source: NoGait::NotConverged { max_iter: 40 }.into(),
                }
                .to_string(),
                "Newton on the 2-step map from the end of the run: Newton iteration did not converge in 40 iterations",
            ),
            (
                HomotopyError::Lost {
                    percent: 42.26,
                    source: NoGait::SingularDeflation.into(),
                }
                .to_string(),
                "the gait is lost at 42.3% of the way to these parameters: deflated Newton step is singular (only known gaits nearby)",
            ),
        ];
        for (got, want) in cases {
            assert_eq!(got, want);
        }
    }

    /// A failure of the equations of motion keeps its time; other integrator failures are
    /// reported at the start of the integration.
    #[test]
    fn integrator_failures_map_to_simulation_errors() {
        let singular = DynamicsError::NonFinite {
            mode: "stance".into(),
        };
        let e = SimError::integrating(
            0.5,
            "stance",
            IntegrateError::Rhs {
                t: 0.75,
                source: singular.clone(),
            },
        );
        assert_eq!(
            e,
            SimError::Dynamics {
                t: 0.75,
                mode: "stance".into(),
                source: singular
            }
        );
        let e = SimError::integrating(
            0.5,
            "stance",
            IntegrateError::MaxSteps {
                t: 2.0,
                max_steps: 7,
            },
        );
        assert_eq!(
            e.to_string(),
            "integration failed at t = 0.500000 s in mode `stance`: more than 7 steps before t = 2"
        );
        assert!(std::error::Error::source(&e).is_some());
    }

    #[test]
    fn reason_drops_the_prefix() {
        let e = GaitError::from(NoGait::NotConverged { max_iter: 3 });
        assert_eq!(
            e.reason(),
            "Newton iteration did not converge in 3 iterations"
        );
        let e = GaitError::NotFound {
            reasons: vec!["a".into(), "b".into()],
        };
        assert_eq!(e.to_string(), "no periodic gait found: a; b");
        assert_eq!(e.reason(), "a; b");
    }
}

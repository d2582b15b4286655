//! The one interface through which the commands use a bundled model, whatever its type:
//! [`ModelOps`], object-safe, implemented for every [`Model`] by a blanket impl whose methods
//! are the commands' cores monomorphised for that model. The registry ([`crate::registry`];
//! the bundled one is written by build.rs) hands out `&'static dyn ModelOps`, each a
//! [`crate::registry::DynModel`]: one model type for all models, so that every command is
//! compiled once, not once per model, and a spec edit recompiles only that model's equations
//! ([`gaitlab_runtime::erased`]; docs/build.md, "One model type for the commands").
//!
//! Each method takes its command's request (the settings and the output) and runs it on this
//! model. The trait names nothing of the CLI's argument parsing.

use gaitlab_runtime::error::ParamError;
use gaitlab_runtime::model::{Model, ModelInfo};
use gaitlab_runtime::walker::Walker;

use crate::app::AppError;
use crate::bench::Bench;
use crate::commands::{Grf, GrfCurves, Simulate, Walk};
use crate::study::animate::{Animation, Poses};
use crate::study::basin::Basin;
use crate::study::domain::Domain;
use crate::study::phase::Phase;
use crate::study::sweep::Sweep;

/// What the commands do with a model (see the module documentation).
pub trait ModelOps: Sync {
    /// The model's static information (names, units, defaults, modes).
    fn info(&self) -> &'static ModelInfo;
    /// Whether these parameters are valid for the model (finite, the spec's `[[checks]]`,
    /// positive masses: [`gaitlab_runtime::walker::Walker::new`]).
    fn check_params(&self, params: &[f64]) -> Result<(), ParamError>;
    /// `gaitlab walk`: finds the gaits and prints their report.
    fn walk(&self, req: Walk<'_>) -> Result<(), AppError>;
    /// `gaitlab simulate`: steps from a state on the section, printing (and writing) the run.
    fn simulate(&self, req: Simulate<'_>) -> Result<(), AppError>;
    /// `gaitlab grf`: one stride of the gait's ground reaction forces.
    fn grf(&self, req: Grf<'_>) -> Result<GrfCurves, AppError>;
    /// `gaitlab bench`: times the step map and the gait search.
    fn bench(&self, req: Bench<'_>) -> Result<(), AppError>;
    /// `gaitlab sweep`: the gait as one parameter varies.
    fn sweep(&self, req: Sweep<'_>) -> Result<(), AppError>;
    /// `gaitlab domain`: the stable-walking region over 2 or 3 parameters.
    fn domain(&self, req: Domain<'_>) -> Result<(), AppError>;
    /// `gaitlab basin`: the basin of attraction over a slice of initial states.
    fn basin(&self, req: Basin<'_>) -> Result<(), AppError>;
    /// `gaitlab phase`: the phase portrait of the gait.
    fn phase(&self, req: Phase<'_>) -> Result<(), AppError>;
    /// `gaitlab animate`: the walker's poses over a few steps of its gait.
    fn animation(&self, req: Poses<'_>) -> Result<Animation, AppError>;
}

impl<M: Model> ModelOps for M {
    fn info(&self) -> &'static ModelInfo {
        Model::info(self)
    }
    fn check_params(&self, params: &[f64]) -> Result<(), ParamError> {
        Walker::new(self.clone(), params.to_vec()).map(|_| ())
    }
    fn walk(&self, req: Walk<'_>) -> Result<(), AppError> {
        req.run(self.clone())
    }
    fn simulate(&self, req: Simulate<'_>) -> Result<(), AppError> {
        req.run(self.clone())
    }
    fn grf(&self, req: Grf<'_>) -> Result<GrfCurves, AppError> {
        req.run(self.clone())
    }
    fn bench(&self, req: Bench<'_>) -> Result<(), AppError> {
        req.run(self.clone())
    }
    fn sweep(&self, req: Sweep<'_>) -> Result<(), AppError> {
        req.run(self.clone())
    }
    fn domain(&self, req: Domain<'_>) -> Result<(), AppError> {
        req.run(self.clone())
    }
    fn basin(&self, req: Basin<'_>) -> Result<(), AppError> {
        req.run(self.clone())
    }
    fn phase(&self, req: Phase<'_>) -> Result<(), AppError> {
        req.run(self.clone())
    }
    fn animation(&self, req: Poses<'_>) -> Result<Animation, AppError> {
        req.run(self.clone())
    }
}

/// The bundled model named `name` (of the registry in effect: [`crate::registry::active`]),
/// or [`AppError::UnknownModel`].
pub fn bundled_model(name: &str) -> Result<&'static dyn ModelOps, AppError> {
    crate::registry::active()
        .get(name)
        .map(|e| e.ops)
        .ok_or_else(|| AppError::UnknownModel(name.into()))
}

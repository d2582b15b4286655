//! `[gravity]` (docs/spec.md 4.12): the gravity vector at bound parameters.

use crate::CodegenError;
use crate::derive::Equations;

use super::emitter::{Emitter, ParamFn};

impl Emitter<'_> {
    /// The two components of gravity in the slope frame (parameter-only).
    pub(super) fn gravity(&self, eq: &Equations) -> Result<ParamFn, CodegenError> {
        self.param_fn("gravity", &eq.gravity)
    }
}

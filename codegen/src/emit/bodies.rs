//! `[bodies]` (docs/spec.md 4.10): the body masses and the total mass at bound parameters, and
//! the body names of `INFO`.

use proc_macro2::TokenStream;

use crate::CodegenError;
use crate::derive::Equations;
use crate::resolve::Model;

use super::emitter::{Emitter, ParamFn};
use super::tokens::strs;

impl Emitter<'_> {
    /// The mass of every body (parameter-only).
    pub(super) fn masses(&self, eq: &Equations) -> Result<ParamFn, CodegenError> {
        self.param_fn("masses", &eq.masses)
    }

    /// The total mass (parameter-only).
    pub(super) fn total_mass(&self, eq: &Equations) -> Result<ParamFn, CodegenError> {
        self.param_fn("total mass", std::slice::from_ref(&eq.total_mass))
    }
}

/// The names of the bodies.
pub(super) fn body_names(m: &Model) -> TokenStream {
    let bodies: Vec<String> = m.bodies.iter().map(|b| b.name.clone()).collect();
    strs(&bodies)
}

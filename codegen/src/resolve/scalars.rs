//! `[scalars]` (docs/spec.md 4.16): scalar outputs of the state.

use crate::error::SpecError;
use crate::spec::Spec;

use super::ScalarOut;
use super::resolver::{Resolver, STATE, doc};

impl Resolver<'_> {
    /// Every scalar output.
    pub(super) fn scalars(&mut self, spec: &Spec) -> Result<Vec<ScalarOut>, SpecError> {
        let mut scalars = Vec::new();
        for (name, decl) in &spec.scalars {
            let key = format!("scalars.{}", name.get_ref());
            self.declare(name, &key, "a scalar output")?;
            let d = decl.get_ref();
            scalars.push(ScalarOut {
                name: name.get_ref().clone(),
                unit: d
                    .unit
                    .as_ref()
                    .map(|u| u.get_ref().clone())
                    .unwrap_or_default(),
                doc: doc(&d.doc),
                expr: self.expr(&d.expr, &format!("{key}.expr"), STATE)?,
            });
        }
        Ok(scalars)
    }
}

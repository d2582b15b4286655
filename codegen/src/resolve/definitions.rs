//! `[definitions]` (docs/spec.md 4.6): named expressions, inlined at every use.

use crate::error::SpecError;
use crate::spec::Spec;

use super::resolver::{Resolver, STATE};

impl Resolver<'_> {
    /// Every definition (each may use earlier ones).
    pub(super) fn definitions(&mut self, spec: &Spec) -> Result<(), SpecError> {
        for (name, s) in &spec.definitions {
            let key = format!("definitions.{}", name.get_ref());
            self.declare(name, &key, "a definition")?;
            let e = self.expr(s, &key, STATE)?;
            self.defs.insert(name.get_ref().clone(), e);
        }
        Ok(())
    }
}

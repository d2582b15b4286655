//! `[potentials]` (docs/spec.md 4.13): potential energies besides gravity.

use crate::error::SpecError;
use crate::spec::Spec;

use super::Potential;
use super::resolver::{CONFIG, Resolver, doc};

impl Resolver<'_> {
    /// Every potential.
    pub(super) fn potentials(&mut self, spec: &Spec) -> Result<Vec<Potential>, SpecError> {
        let mut potentials = Vec::new();
        for (name, decl) in &spec.potentials {
            let key = format!("potentials.{}", name.get_ref());
            self.declare(name, &key, "a potential")?;
            potentials.push(Potential {
                name: name.get_ref().clone(),
                doc: doc(&decl.get_ref().doc),
                expr: self.expr(&decl.get_ref().expr, &format!("{key}.expr"), CONFIG)?,
            });
        }
        Ok(potentials)
    }
}

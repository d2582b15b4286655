//! `[coordinates]` (docs/spec.md 4.5): the generalized coordinates and their velocities
//! `<coordinate>_dot`.

use crate::error::SpecError;
use crate::spec::Spec;

use super::resolver::Resolver;
use super::{Coord, SymKind};

impl Resolver<'_> {
    /// Every coordinate (at least one), declaring its velocity `<name>_dot` too.
    pub(super) fn coordinates(&mut self, spec: &Spec) -> Result<Vec<Coord>, SpecError> {
        let m = &spec.model;
        let mut coords = Vec::new();
        for (name, decl) in &spec.coordinates {
            let key = format!("coordinates.{}", name.get_ref());
            self.check_local(name, &key)?;
            self.declare(name, &key, "a coordinate")?;
            let i = coords.len();
            let vel = format!("{}_dot", name.get_ref());
            self.declare_generated(&vel, name, &key, "the velocity of a coordinate")?;
            self.symbols
                .insert(name.get_ref().clone(), SymKind::Coord(i));
            self.symbols.insert(vel, SymKind::Vel(i));
            coords.push(Coord {
                name: name.get_ref().clone(),
                unit: decl.get_ref().unit.get_ref().clone(),
                doc: decl.get_ref().doc.get_ref().clone(),
            });
        }
        if coords.is_empty() {
            return Err(self.err(&m.name, "coordinates", "the spec declares no [coordinates]; a walker needs at least one generalized coordinate"));
        }
        Ok(coords)
    }
}

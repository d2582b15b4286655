//! References by name to declared frames, constraints and coordinates.

use std::collections::HashMap;

use crate::error::SpecError;
use crate::spec::Str;

use super::SymKind;
use super::resolver::Resolver;
use super::suggest::did_you_mean;

impl Resolver<'_> {
    pub(super) fn frame_ref(&self, s: &Str, key: &str) -> Result<String, SpecError> {
        if self.frames.contains_key(s.get_ref()) {
            Ok(s.get_ref().clone())
        } else {
            let hint = did_you_mean(self.suggest_any(s.get_ref()));
            Err(self.err(s, key, format!("unknown frame `{}`{hint}", s.get_ref())))
        }
    }

    pub(super) fn constraint_index(
        &self,
        constraints: &HashMap<String, usize>,
        s: &Str,
        key: &str,
    ) -> Result<usize, SpecError> {
        constraints
            .get(s.get_ref())
            .copied()
            .ok_or_else(|| self.err(s, key, format!("unknown constraint `{}`", s.get_ref())))
    }

    pub(super) fn coord_ref(&self, s: &Str, key: &str) -> Result<usize, SpecError> {
        match self.symbols.get(s.get_ref()) {
            Some(SymKind::Coord(i)) => Ok(*i),
            _ => {
                let hint = did_you_mean(self.suggest(s.get_ref()));
                Err(self.err(
                    s,
                    key,
                    format!("`{}` is not a coordinate{hint}", s.get_ref()),
                ))
            }
        }
    }

    /// Name → index of the first declaration, for references in constant time.
    pub(super) fn first_index(names: impl Iterator<Item = String>) -> HashMap<String, usize> {
        let mut m = HashMap::new();
        for (i, n) in names.enumerate() {
            m.entry(n).or_insert(i);
        }
        m
    }
}

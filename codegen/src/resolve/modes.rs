//! `[[modes]]` and `[[modes.guards]]` (docs/spec.md 4.17).

use std::collections::HashMap;

use toml::Spanned;

use crate::error::SpecError;
use crate::spec::{GuardDecl, ModeDecl, Spec};

use super::resolver::{Resolver, STATE, doc};
use super::{Action, Direction, Guard, Mode};

impl Resolver<'_> {
    /// Declares every mode name (at least one), first, so that guards may refer to any mode.
    pub(super) fn mode_names(&mut self, spec: &Spec) -> Result<Vec<String>, SpecError> {
        let m = &spec.model;
        let mut mode_names: Vec<String> = Vec::new();
        for (i, md) in spec.modes.iter().enumerate() {
            let key = format!("modes[{i}].name");
            let n = &md.get_ref().name;
            self.declare(n, &key, "a mode")?;
            mode_names.push(n.get_ref().clone());
        }
        if spec.modes.is_empty() {
            return Err(self.err(
                &m.name,
                "modes",
                "the spec declares no [[modes]]; declare at least one",
            ));
        }
        Ok(mode_names)
    }

    /// Every mode: locked coordinates (at least one free), constraints and guards.
    pub(super) fn modes(
        &self,
        spec: &Spec,
        mode_names: &[String],
        nq: usize,
        constraint_ids: &HashMap<String, usize>,
    ) -> Result<Vec<Mode>, SpecError> {
        let reset_ids = Self::first_index(spec.resets.keys().map(|k| k.get_ref().clone()));
        let mode_ids = Self::first_index(mode_names.iter().cloned());
        let mut modes = Vec::new();
        for (mi, md) in spec.modes.iter().enumerate() {
            let d = md.get_ref();
            let mk = format!("modes[{mi}]");
            let mut locked = Vec::new();
            for s in &d.locked {
                let c = self.coord_ref(s, &format!("{mk}.locked"))?;
                if locked.contains(&c) {
                    return Err(self.err(
                        s,
                        &format!("{mk}.locked"),
                        format!("`{}` is locked twice", s.get_ref()),
                    ));
                }
                locked.push(c);
            }
            locked.sort();
            if locked.len() == nq {
                return Err(self.err(md, &mk, "a mode must leave at least one coordinate free"));
            }
            let cons = d
                .constraints
                .iter()
                .map(|s| self.constraint_index(constraint_ids, s, &format!("{mk}.constraints")))
                .collect::<Result<Vec<_>, _>>()?;
            let mut guards = Vec::new();
            for (gi, g) in d.guards.iter().enumerate() {
                let guard = self.guard(
                    g,
                    &format!("{mk}.guards[{gi}]"),
                    d,
                    &guards,
                    &mode_ids,
                    &reset_ids,
                )?;
                guards.push(guard);
            }
            modes.push(Mode {
                name: d.name.get_ref().clone(),
                doc: doc(&d.doc),
                locked,
                constraints: cons,
                guards,
            });
        }
        Ok(modes)
    }

    /// A guard `gk` of mode `d`: a unique name among the `earlier` guards of the mode, the
    /// guard function, its direction, side conditions, and what happens at the crossing.
    fn guard(
        &self,
        g: &Spanned<GuardDecl>,
        gk: &str,
        d: &ModeDecl,
        earlier: &[Guard],
        mode_ids: &HashMap<String, usize>,
        reset_ids: &HashMap<String, usize>,
    ) -> Result<Guard, SpecError> {
        let gd = g.get_ref();
        self.check_ident(&gd.name, &format!("{gk}.name"))?;
        if earlier.iter().any(|x: &Guard| &x.name == gd.name.get_ref()) {
            return Err(self.err(
                &gd.name,
                &format!("{gk}.name"),
                format!(
                    "duplicate guard `{}` in mode `{}`",
                    gd.name.get_ref(),
                    d.name.get_ref()
                ),
            ));
        }
        let function = self.expr(&gd.when, &format!("{gk}.when"), STATE)?;
        let direction = match gd.direction.get_ref().as_str() {
            "rising" => Direction::Rising,
            "falling" => Direction::Falling,
            "either" => Direction::Either,
            other => {
                return Err(self.err(
                    &gd.direction,
                    &format!("{gk}.direction"),
                    format!(
                        "unknown direction `{other}` (expected `rising`, `falling` or `either`)"
                    ),
                ));
            }
        };
        let mut conditions = Vec::new();
        let mut texts = vec![format!(
            "{} crosses zero ({})",
            gd.when.get_ref(),
            gd.direction.get_ref()
        )];
        for (ci, c) in gd.require.iter().enumerate() {
            let (e, t, _) = self.comparison(c, &format!("{gk}.require[{ci}]"), STATE)?;
            conditions.push(e);
            texts.push(t);
        }
        let action = match (&gd.fail, &gd.next) {
            (Some(msg), None) => {
                if let Some(r) = &gd.reset {
                    return Err(self.err(
                        r,
                        &format!("{gk}.reset"),
                        "a failing guard has no reset",
                    ));
                }
                Action::Fail {
                    message: msg.get_ref().clone(),
                }
            }
            (None, Some(n)) => {
                let next = mode_ids.get(n.get_ref()).copied().ok_or_else(|| {
                    self.err(
                        n,
                        &format!("{gk}.next"),
                        format!("unknown mode `{}`", n.get_ref()),
                    )
                })?;
                let reset = match &gd.reset {
                    None => None,
                    Some(r) => Some(reset_ids.get(r.get_ref()).copied().ok_or_else(|| {
                        self.err(
                            r,
                            &format!("{gk}.reset"),
                            format!("unknown reset `{}`", r.get_ref()),
                        )
                    })?),
                };
                Action::Transition { next, reset }
            }
            _ => {
                return Err(self.err(
                    g,
                    gk,
                    "a guard needs exactly one of `next` (with an optional `reset`) or `fail`",
                ));
            }
        };
        Ok(Guard {
            name: gd.name.get_ref().clone(),
            function,
            direction,
            conditions,
            action,
            text: texts.join("; "),
        })
    }
}

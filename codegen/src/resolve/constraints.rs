//! `[constraints]` (docs/spec.md 4.14): explicit equations, or rolling without slip (thesis
//! 5.20–5.21).

use crate::error::SpecError;
use crate::expr::Expr;
use crate::spec::Spec;

use super::Constraint;
use super::resolver::{CONFIG, Resolver, doc};

impl Resolver<'_> {
    /// Every constraint: exactly one of `equations` or `rolling`.
    pub(super) fn constraints(&mut self, spec: &Spec) -> Result<Vec<Constraint>, SpecError> {
        let mut constraints = Vec::new();
        for (name, decl) in &spec.constraints {
            let key = format!("constraints.{}", name.get_ref());
            self.declare(name, &key, "a constraint")?;
            let d = decl.get_ref();
            let equations = match (&d.equations, &d.rolling) {
                (Some(eqs), None) => {
                    if eqs.get_ref().is_empty() {
                        return Err(self.err(
                            eqs,
                            &format!("{key}.equations"),
                            "a constraint needs at least one equation",
                        ));
                    }
                    eqs.get_ref()
                        .iter()
                        .enumerate()
                        .map(|(i, s)| self.expr(s, &format!("{key}.equations[{i}]"), CONFIG))
                        .collect::<Result<Vec<_>, _>>()?
                }
                (None, Some(f)) => {
                    let rkey = format!("{key}.rolling");
                    let fs = f;
                    let f = self.frame_ref(fs, &rkey)?;
                    let at = self.content_start(fs);
                    let (cx, cy) = self.contact_point(&f, at, &rkey)?.ok_or_else(|| {
                        self.err(decl, &key, format!("frame `{f}` has no foot to roll on"))
                    })?;
                    let phi = self.frame_angle(&f);
                    let (_, _, arc) = self.foot_at(&f, &phi, at, &rkey)?;
                    // Rolling without slip (thesis 5.20–5.21): X_c − s(φ) and Y_c stay at their values at touch-down.
                    vec![
                        self.finish_at(Expr::sub(cx, arc), at, &rkey, &[])?,
                        self.finish_at(cy, at, &rkey, &[])?,
                    ]
                }
                _ => {
                    return Err(self.err(
                        decl,
                        &key,
                        "a constraint needs exactly one of `equations` or `rolling`",
                    ));
                }
            };
            constraints.push(Constraint {
                name: name.get_ref().clone(),
                doc: doc(&d.doc),
                equations,
            });
        }
        Ok(constraints)
    }
}

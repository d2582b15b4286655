//! `[gravity]` (docs/spec.md 4.12).

use crate::error::SpecError;
use crate::expr::Expr;
use crate::spec::Spec;

use super::resolver::{CONSTS, Resolver};

impl Resolver<'_> {
    /// Gravity `g` (not negative at the defaults) and the slope angle (default 0).
    pub(super) fn gravity(&self, spec: &Spec) -> Result<Option<(Expr, Expr)>, SpecError> {
        Ok(match &spec.gravity {
            None => None,
            Some(g) => {
                let gd = g.get_ref();
                let gg = self.expr(&gd.g, "gravity.g", CONSTS)?;
                for (assignment, values) in self.defaults.iter().enumerate() {
                    if let Ok(v) = gg.eval(&|s| values.get(s).copied())
                        && v < 0.0
                    {
                        return Err(self.err(
                            &gd.g,
                            "gravity.g",
                            format!(
                                "gravity is {v} at the default parameters{}; it cannot be negative (the slope sets its direction)",
                                self.assignment_note(assignment)
                            ),
                        ));
                    }
                }
                let slope = gd
                    .slope
                    .as_ref()
                    .map(|s| self.expr(s, "gravity.slope", CONSTS))
                    .transpose()?
                    .unwrap_or(Expr::num(0));
                Some((gg, slope))
            }
        })
    }
}

//! `[[checks]]` (docs/spec.md 4.20): conditions on the parameters, checked at the defaults.

use crate::error::SpecError;
use crate::expr::{self, Cmp};
use crate::spec::Spec;

use super::resolver::{CONSTS, Resolver};
use super::{Check, SymKind};

impl Resolver<'_> {
    /// Every check: a comparison of parameters that must hold at the defaults (with leg A in
    /// role 1).
    pub(super) fn checks(&self, spec: &Spec) -> Result<Vec<Check>, SpecError> {
        let mut checks = Vec::new();
        for (i, c) in spec.checks.iter().enumerate() {
            let key = format!("checks[{i}].require");
            let d = c.get_ref();
            let (expr, text, cmp) = self.comparison(&d.require, &key, CONSTS)?;
            let mut ps = Vec::new();
            if let Ok(base) = expr::parse_comparison(d.require.get_ref()) {
                for e in [&base.0, &base.2] {
                    e.visit_symbols(&mut |s, _| {
                        if self.symbols.get(s) == Some(&SymKind::Const)
                            && !ps.contains(&s.to_string())
                        {
                            ps.push(s.to_string())
                        }
                    });
                }
            }
            // Checked with leg A in role 1 (docs/spec.md 4.2), as the runtime does.
            if let Some(values) = self.defaults.first() {
                let v = expr.eval(&|s| values.get(s).copied());
                let holds = match (&v, cmp) {
                    (Ok(v), Cmp::Lt | Cmp::Gt) => *v > 0.0,
                    (Ok(v), Cmp::Le | Cmp::Ge) => *v >= 0.0,
                    (Err(_), _) => false,
                };
                if !holds {
                    let shown = ps
                        .iter()
                        .map(|p| format!("{p} = {}", values.get(p).copied().unwrap_or(f64::NAN)))
                        .collect::<Vec<_>>()
                        .join(", ");
                    return Err(self.err(
                        &d.require,
                        &key,
                        format!(
                            "the spec's own check fails at the default parameters: {}: `{}` fails{}",
                            d.message.get_ref(),
                            d.require.get_ref(),
                            if shown.is_empty() { String::new() } else { format!(" with {shown}") }
                        ),
                    ));
                }
            }
            checks.push(Check {
                expr,
                text,
                message: d.message.get_ref().clone(),
                params: ps,
                line: self.loc(d.require.span().start).line,
            });
        }
        Ok(checks)
    }
}

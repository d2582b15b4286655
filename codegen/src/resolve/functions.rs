//! `[functions]` (docs/spec.md 4.7): user functions, inlined at every call.

use std::collections::HashMap;

use crate::error::SpecError;
use crate::spec::Spec;

use super::MAX_NODES;
use super::resolver::{Resolver, STATE, UserFn};
use crate::expr::Expr;

impl Resolver<'_> {
    /// Every function: distinct arguments that shadow no declared name, and a body.
    pub(super) fn functions(&mut self, spec: &Spec) -> Result<(), SpecError> {
        for (name, decl) in &spec.functions {
            let key = format!("functions.{}", name.get_ref());
            self.declare(name, &key, "a function")?;
            let d = decl.get_ref();
            let mut locals = HashMap::new();
            let mut args = Vec::new();
            for a in d.args.get_ref() {
                self.check_ident(a, &format!("{key}.args"))?;
                if args.contains(a.get_ref()) {
                    return Err(self.err(
                        a,
                        &format!("{key}.args"),
                        format!("argument `{}` is declared twice", a.get_ref()),
                    ));
                }
                if self.names.contains_key(a.get_ref()) {
                    return Err(self.err(
                        a,
                        &format!("{key}.args"),
                        format!("argument `{}` shadows a declared name", a.get_ref()),
                    ));
                }
                locals.insert(a.get_ref().clone(), Expr::sym(a.get_ref()));
                args.push(a.get_ref().clone());
            }
            let ekey = format!("{key}.expr");
            let e = self.parse_expr(&d.expr, &ekey)?;
            let mut budget = MAX_NODES;
            let body = self.resolve(&e, &d.expr, &ekey, STATE, &locals, &mut budget)?;
            let body = self.finish(body, &d.expr, &ekey, &[])?;
            self.functions
                .insert(name.get_ref().clone(), UserFn { args, body });
        }
        Ok(())
    }
}

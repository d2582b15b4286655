//! `[derived]` (docs/spec.md 4.4): parameters computed from others, and the value of every
//! constant at the default parameters.

use std::collections::HashMap;

use crate::error::SpecError;
use crate::spec::Spec;

use super::resolver::{CONSTS, Resolver};
use super::{Derived, Legs, Param, RoleParam, SymKind};

impl Resolver<'_> {
    /// Derived parameters, in declaration order (each may use earlier ones).
    pub(super) fn derived(&mut self, spec: &Spec) -> Result<Vec<Derived>, SpecError> {
        let mut derived = Vec::new();
        for (name, decl) in &spec.derived {
            let key = format!("derived.{}", name.get_ref());
            self.check_param_name(name, &key)?;
            self.declare(name, &key, "a derived parameter")?;
            let d = decl.get_ref();
            let e = self.expr(&d.expr, &format!("{key}.expr"), CONSTS)?;
            derived.push(Derived {
                name: name.get_ref().clone(),
                expr: e,
                text: d.expr.get_ref().clone(),
                unit: d
                    .unit
                    .as_ref()
                    .map(|u| u.get_ref().clone())
                    .unwrap_or_default(),
                doc: d
                    .doc
                    .as_ref()
                    .map(|u| u.get_ref().clone())
                    .unwrap_or_default(),
            });
            self.symbols.insert(name.get_ref().clone(), SymKind::Const);
        }
        Ok(derived)
    }

    /// Every constant at the default parameters, for both leg assignments: from here on,
    /// every resolved expression is evaluated (`finish`).
    pub(super) fn evaluate_defaults(
        &mut self,
        spec: &Spec,
        params: &[Param],
        role_params: &[RoleParam],
        derived: &[Derived],
        legs: Option<&Legs>,
    ) -> Result<(), SpecError> {
        for assignment in 0..(if legs.is_some() { 2 } else { 1 }) {
            let values = default_constants(params, role_params, derived, legs, assignment)
                .map_err(|(n, msg)| {
                    let d = spec
                        .derived
                        .iter()
                        .find(|(k, _)| k.get_ref() == &n)
                        .map(|(_, v)| v.get_ref().expr.span().start)
                        .unwrap_or(0);
                    self.err_at(d, &format!("derived.{n}"), msg)
                })?;
            self.defaults.push(values);
        }
        for (d, (name, decl)) in derived.iter().zip(&spec.derived) {
            let s = &decl.get_ref().expr;
            let key = format!("derived.{}.expr", name.get_ref());
            self.check_finite(&d.expr, self.content_start(s), &key, &[])?;
        }
        Ok(())
    }
}

/// Values of every constant at the default parameters for a leg assignment (0: A in role 1).
pub fn default_constants(
    params: &[Param],
    role_params: &[RoleParam],
    derived: &[Derived],
    legs: Option<&Legs>,
    assignment: usize,
) -> Result<HashMap<String, f64>, (String, String)> {
    let mut v: HashMap<String, f64> = params.iter().map(|p| (p.name.clone(), p.default)).collect();
    v.insert("pi".into(), std::f64::consts::PI);
    if let Some(l) = legs {
        for r in role_params {
            let leg = (assignment + r.role) % 2;
            let src = format!("{}_{}", r.base, l.names[leg]);
            v.insert(r.name.clone(), v[&src]);
        }
    }
    for d in derived {
        let x = d
            .expr
            .eval(&|s| v.get(s).copied())
            .map_err(|e| (d.name.clone(), e))?;
        if !x.is_finite() {
            return Err((
                d.name.clone(),
                format!(
                    "derived parameter `{}` is {x} at the default parameters",
                    d.name
                ),
            ));
        }
        v.insert(d.name.clone(), x);
    }
    Ok(v)
}

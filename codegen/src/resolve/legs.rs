//! `[legs]` (docs/spec.md 4.2): the two legs, their roles, and the role-bound per-leg
//! parameters (`mu_1`, `mu_2` for `mu_A`, `mu_B`).

use toml::Spanned;

use crate::error::SpecError;
use crate::spec::{Spec, Str};

use super::naming::{hoisted_field_message, is_hoisted_field};
use super::resolver::Resolver;
use super::{Legs, Param, RoleParam, SymKind};

impl Resolver<'_> {
    /// The leg names and role suffixes: two different alphanumeric names each.
    pub(super) fn legs(&self, spec: &Spec) -> Result<Option<Legs>, SpecError> {
        let Some(l) = &spec.legs else {
            return Ok(None);
        };
        let two = |v: &Spanned<Vec<Str>>, key: &str| -> Result<[String; 2], SpecError> {
            match v.get_ref().as_slice() {
                [a, b] if a.get_ref() != b.get_ref() => {
                    Ok([a.get_ref().clone(), b.get_ref().clone()])
                }
                _ => Err(self.err(v, key, "expected exactly two different names")),
            }
        };
        let names = two(&l.names, "legs.names")?;
        let roles = two(&l.roles, "legs.roles")?;
        for (v, key) in [(&l.names, "legs.names"), (&l.roles, "legs.roles")] {
            for s in v.get_ref() {
                if !s.get_ref().chars().all(|c| c.is_ascii_alphanumeric()) || s.get_ref().is_empty()
                {
                    return Err(self.err(
                        s,
                        key,
                        "leg names and role suffixes must be alphanumeric",
                    ));
                }
            }
        }
        Ok(Some(Legs {
            names,
            roles,
            per_leg: l
                .per_leg
                .get_ref()
                .iter()
                .map(|s| s.get_ref().clone())
                .collect(),
        }))
    }

    /// The role-bound parameters `<base>_<role>` of every per-leg parameter `<base>`, which
    /// needs a parameter `<base>_<leg>` for both legs.
    pub(super) fn role_params(
        &mut self,
        spec: &Spec,
        legs: Option<&Legs>,
        params: &[Param],
    ) -> Result<Vec<RoleParam>, SpecError> {
        let mut role_params = Vec::new();
        if let (Some(l), Some(decl)) = (legs, &spec.legs) {
            for (bi, base) in l.per_leg.iter().enumerate() {
                let at = &decl.per_leg.get_ref()[bi];
                for ln in &l.names {
                    let pname = format!("{base}_{ln}");
                    if !params.iter().any(|p| p.name == pname) {
                        return Err(self.err(at, "legs.per_leg", format!("per-leg parameter `{base}` needs a parameter `{pname}` in [parameters]")));
                    }
                }
                for (role, suffix) in l.roles.iter().enumerate() {
                    let rname = format!("{base}_{suffix}");
                    if is_hoisted_field(&rname) {
                        return Err(self.err(at, "legs.per_leg", hoisted_field_message(&rname)));
                    }
                    self.declare_generated(
                        &rname,
                        at,
                        "legs.per_leg",
                        "a role-bound per-leg parameter",
                    )?;
                    self.symbols.insert(rname.clone(), SymKind::Const);
                    role_params.push(RoleParam {
                        name: rname,
                        base: base.clone(),
                        role,
                    });
                }
            }
        }
        Ok(role_params)
    }
}

//! Names of the generated functions (docs/spec.md §5): two keys must not lead to one function.

use std::collections::HashMap;

use crate::error::SpecError;
use crate::spec::{Spec, Str};

use super::resolver::Resolver;

impl Resolver<'_> {
    /// The generator turns names into function names (codegen/src/emit.rs): `point_P`,
    /// `point_P_jacobian`, `point_P_bias`, `constraint_C` (and `_jacobian`, `_bias`), `mode_M`,
    /// `scalar_S`, `reset_R_set`/`_map`/`_map_jacobian`, besides fixed ones such as
    /// `point_com`. Two keys must not lead to the same function.
    pub(super) fn check_generated_names(&self, spec: &Spec) -> Result<(), SpecError> {
        // function name -> (what it is, key, offset); key empty for the generator's own.
        let mut seen: HashMap<String, (String, String, usize)> = HashMap::new();
        for (f, what) in [
            ("mass_matrix", "the mass matrix"),
            ("coriolis_matrix", "the Coriolis matrix"),
            ("potential_gradient", "the potential gradient"),
            ("kinetic_energy", "the kinetic energy"),
            ("potential_energy", "the potential energy"),
            ("point_com", "the centre of mass"),
            ("point_com_jacobian", "the Jacobian of the centre of mass"),
            ("point_com_bias", "the bias term of the centre of mass"),
        ] {
            seen.insert(f.to_string(), (what.to_string(), String::new(), 0));
        }
        let mut names: Vec<(String, String, String, usize)> = Vec::new();
        let mut add = |kind: &str, name: &Str, key: String, parts: &[(&str, &str)]| {
            for (suffix, what) in parts {
                names.push((
                    format!("{kind}_{}{suffix}", name.get_ref()),
                    format!("{what}{kind} `{}`", name.get_ref()),
                    key.clone(),
                    name.span().start,
                ));
            }
        };
        let triple = [
            ("", ""),
            ("_jacobian", "the Jacobian of "),
            ("_bias", "the bias term of "),
        ];
        for (n, _) in &spec.constraints {
            add(
                "constraint",
                n,
                format!("constraints.{}", n.get_ref()),
                &triple,
            );
        }
        for (n, _) in &spec.points {
            add("point", n, format!("points.{}", n.get_ref()), &triple);
        }
        for (i, md) in spec.modes.iter().enumerate() {
            add(
                "mode",
                &md.get_ref().name,
                format!("modes[{i}].name"),
                &[("", "")],
            );
        }
        for (n, _) in &spec.scalars {
            add("scalar", n, format!("scalars.{}", n.get_ref()), &[("", "")]);
        }
        for (n, _) in &spec.resets {
            add(
                "reset",
                n,
                format!("resets.{}", n.get_ref()),
                &[
                    ("_set", "the `set` of "),
                    ("_map", "the `map` of "),
                    ("_map_jacobian", "the `map` Jacobian of "),
                ],
            );
        }
        for (f, what, key, at) in names {
            if let Some((other, okey, oat)) = seen.get(&f) {
                let whose = if okey.is_empty() {
                    format!("the generated function for {other}")
                } else {
                    let l = self.loc(*oat);
                    format!(
                        "the function for {other} (key `{okey}`, line {}, column {})",
                        l.line, l.column
                    )
                };
                return Err(self.err_at(
                    at,
                    &key,
                    format!(
                        "the generated function `{f}` for {what} would have the same name as {whose}; rename one of them"
                    ),
                ));
            }
            seen.insert(f, (what, key, at));
        }
        Ok(())
    }
}

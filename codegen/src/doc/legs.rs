//! `[legs]` (docs/spec.md 4.2): how the legs alternate roles.

use std::fmt::Write;

use super::Sections;

/// The legs, their role suffixes and the per-leg parameters.
pub(super) fn legs(d: &mut String, s: &Sections) {
    let m = s.m;
    if let Some(l) = &m.legs {
        let per = if l.per_leg.is_empty() {
            "both legs share every parameter".to_string()
        } else {
            format!(
                "per-leg parameters: {}",
                l.per_leg
                    .iter()
                    .map(|s| format!("`{s}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        let _ = writeln!(
            d,
            "\nLegs {} and {} alternate roles; in the equations the suffix `_{}` denotes the stance leg at the start of a step and `_{}` the swing leg ({per}).\n",
            l.names[0], l.names[1], l.roles[0], l.roles[1]
        );
    }
}

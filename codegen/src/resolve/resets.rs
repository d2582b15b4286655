//! `[resets.NAME]` (docs/spec.md 4.18): position assignments, relabelling maps and impact laws.

use std::collections::HashMap;

use crate::error::SpecError;
use crate::expr::Expr;
use crate::spec::{self, Spec, Str};

use super::resolver::{CONFIG, Resolver, doc};
use super::{Coord, ImpactLaw, Legs, Reset};

impl Resolver<'_> {
    /// Every reset: `set` and `map` (every coordinate, unassigned ones unchanged), the
    /// contact constraints of the impulse, the impact law and leg swap.
    pub(super) fn resets(
        &mut self,
        spec: &Spec,
        coords: &[Coord],
        constraint_ids: &HashMap<String, usize>,
        legs: Option<&Legs>,
    ) -> Result<Vec<Reset>, SpecError> {
        let mut resets = Vec::new();
        for (name, decl) in &spec.resets {
            let key = format!("resets.{}", name.get_ref());
            self.declare(name, &key, "a reset")?;
            let d = decl.get_ref();
            let mut text = Vec::new();
            let full = |table: &spec::Table<Str>,
                        what: &str,
                        text: &mut Vec<(String, String)>|
             -> Result<(Option<Vec<Expr>>, Vec<usize>), SpecError> {
                if table.is_empty() {
                    return Ok((None, vec![]));
                }
                let mut v: Vec<Expr> = coords.iter().map(|c| Expr::sym(&c.name)).collect();
                let mut which = Vec::new();
                for (c, e) in table {
                    let ci = self.coord_ref(c, &format!("{key}.{what}"))?;
                    v[ci] = self.expr(e, &format!("{key}.{what}.{}", c.get_ref()), CONFIG)?;
                    which.push(ci);
                    text.push((format!("{what} {}", c.get_ref()), e.get_ref().clone()));
                }
                Ok((Some(v), which))
            };
            let (set, set_coords) = full(&d.set, "set", &mut text)?;
            let (map, _) = full(&d.map, "map", &mut text)?;
            let contact = d
                .contact
                .iter()
                .map(|s| self.constraint_index(constraint_ids, s, &format!("{key}.contact")))
                .collect::<Result<Vec<_>, _>>()?;
            if let (Some(p), false) = (&d.push_off, d.impact.get_ref() == "energy_conserving") {
                return Err(self.err(
                    p,
                    &format!("{key}.push_off"),
                    "`push_off` applies only to `impact = \"energy_conserving\"`",
                ));
            }
            let law = match d.impact.get_ref().as_str() {
                "none" => ImpactLaw::None,
                "plastic" => ImpactLaw::Plastic,
                "energy_conserving" => {
                    let p = d.push_off.as_ref().ok_or_else(|| self.err(&d.impact, &format!("{key}.impact"), "an energy-conserving impact needs `push_off` (the coordinate along which the push-off impulse acts)"))?;
                    ImpactLaw::EnergyConserving { push_off: self.coord_ref(p, &format!("{key}.push_off"))? }
                }
                other => return Err(self.err(&d.impact, &format!("{key}.impact"), format!("unknown impact law `{other}` (expected `none`, `plastic` or `energy_conserving`)"))),
            };
            let swap_legs = d.swap_legs.as_ref().is_some_and(|s| *s.get_ref());
            if let (Some(sw), true, None) = (&d.swap_legs, swap_legs, legs) {
                return Err(self.err(
                    sw,
                    &format!("{key}.swap_legs"),
                    "swap_legs needs a [legs] section",
                ));
            }
            resets.push(Reset {
                name: name.get_ref().clone(),
                doc: doc(&d.doc),
                set,
                set_coords,
                law,
                contact,
                swap_legs,
                map,
                text,
            });
        }
        Ok(resets)
    }
}

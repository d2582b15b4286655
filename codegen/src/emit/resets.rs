//! `[resets.NAME]` (docs/spec.md 4.18): the `set`, `map` and `map` Jacobian of each reset, and
//! their `INFO` entries.

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

use crate::CodegenError;
use crate::derive::Equations;
use crate::resolve::{ImpactLaw, Model};

use super::emitter::{Emitter, write_each};
use super::tokens::usizes;

impl Emitter<'_> {
    /// `reset_<name>_set`, `reset_<name>_map` and `reset_<name>_map_jacobian` where the reset
    /// has them; returns the match arms of `reset_set`, `reset_map` and `reset_map_jacobian`.
    pub(super) fn resets(&mut self, eq: &Equations) -> Result<[TokenStream; 3], CodegenError> {
        let mut set_arms = TokenStream::new();
        let mut map_arms = TokenStream::new();
        let mut mapj_arms = TokenStream::new();
        for (ri, re) in eq.resets.iter().enumerate() {
            let l = Literal::usize_unsuffixed(ri);
            for (which, v, arms) in [
                ("set", &re.set, &mut set_arms),
                ("map", &re.map, &mut map_arms),
                ("map_jacobian", &re.map_jac, &mut mapj_arms),
            ] {
                if let Some(atoms) = v {
                    let name = &self.m.resets[ri].name;
                    let (body, outs) = self.compile(&format!("reset {name} {which}"), atoms)?;
                    let w = write_each(&outs);
                    let f = format_ident!("reset_{}_{}", name, which);
                    self.fns.extend(
                        quote! { pub fn #f<S: Scalar>(b: &Bound, q: &[S], out: &mut [S]) { #body #w } },
                    );
                    arms.extend(quote!(#l => #f(b, q, out),));
                }
            }
        }
        Ok([set_arms, map_arms, mapj_arms])
    }
}

/// The `ResetInfo` of every reset.
pub(super) fn reset_infos(m: &Model) -> Vec<TokenStream> {
    m.resets
        .iter()
        .map(|r| {
            let name = &r.name;
            let set = usizes(&r.set_coords);
            let law = match &r.law {
                ImpactLaw::None => quote!(ImpactLaw::None),
                ImpactLaw::Plastic => quote!(ImpactLaw::Plastic),
                ImpactLaw::EnergyConserving { push_off } => {
                    let p = Literal::usize_unsuffixed(*push_off);
                    quote!(ImpactLaw::EnergyConserving { push_off: #p })
                }
            };
            let contact = usizes(&r.contact);
            let swap = r.swap_legs;
            let has_map = r.map.is_some();
            quote!(ResetInfo { name: #name, set: #set, law: #law, contact: #contact, swap_legs: #swap, has_map: #has_map })
        })
        .collect()
}

//! `[legs]` (docs/spec.md 4.2): the role-bound per-leg parameters bound to a leg assignment,
//! and the legs' `INFO` entry.

use proc_macro2::TokenStream;
use quote::quote;

use crate::resolve::Model;

use super::tokens::{ident, strs};

/// `let <base>_<role> = if legs.0 == 0 { <base>_<leg> } else { <base>_<other leg> };` for
/// every role-bound parameter.
pub(super) fn role_bindings(m: &Model) -> TokenStream {
    let mut bind = TokenStream::new();
    if let Some(legs) = &m.legs {
        for r in &m.role_params {
            let f = ident(&r.name);
            let a = ident(&format!("{}_{}", r.base, legs.names[r.role]));
            let bb = ident(&format!("{}_{}", r.base, legs.names[1 - r.role]));
            bind.extend(quote!(let #f = if legs.0 == 0 { #a } else { #bb };));
        }
    }
    bind
}

/// `Some(LegsInfo { .. })`, or `None` without a `[legs]` section.
pub(super) fn legs_info(m: &Model) -> TokenStream {
    match &m.legs {
        Some(l) => {
            let (a, b) = (&l.names[0], &l.names[1]);
            let (r1, r2) = (&l.roles[0], &l.roles[1]);
            let per = strs(&l.per_leg);
            quote!(Some(LegsInfo { names: [#a, #b], roles: [#r1, #r2], per_leg: #per }))
        }
        None => quote!(None),
    }
}

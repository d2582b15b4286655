//! `[derived]` (docs/spec.md 4.4): derived parameters evaluated in `Bound::new`, and their
//! `INFO` entries.

use proc_macro2::TokenStream;
use quote::quote;

use crate::resolve::Model;

use super::const_expr::const_expr;
use super::tokens::{IntoTs, ident};

/// `let <name> = <expr>;` for every derived parameter, in declaration order.
pub(super) fn derived_bindings(m: &Model) -> TokenStream {
    let mut bind = TokenStream::new();
    for d in &m.derived {
        let f = ident(&d.name);
        let e = const_expr(&d.expr, &|s| ident(s).into_token_stream());
        bind.extend(quote!(let #f = #e;));
    }
    bind
}

/// The `DerivedInfo` of every derived parameter.
pub(super) fn derived_infos(m: &Model) -> Vec<TokenStream> {
    m.derived
        .iter()
        .map(|d| {
            let (name, unit, doc, e) = (&d.name, &d.unit, &d.doc, &d.text);
            quote!(DerivedInfo { name: #name, unit: #unit, doc: #doc, expr: #e })
        })
        .collect()
}

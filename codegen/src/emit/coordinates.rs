//! `[coordinates]` (docs/spec.md 4.5): the coordinates' `INFO` entries.

use proc_macro2::TokenStream;
use quote::quote;

use crate::resolve::Model;

/// The `CoordInfo` of every coordinate.
pub(super) fn coord_infos(m: &Model) -> Vec<TokenStream> {
    m.coords
        .iter()
        .map(|c| {
            let (name, unit, doc) = (&c.name, &c.unit, &c.doc);
            quote!(CoordInfo { name: #name, unit: #unit, doc: #doc })
        })
        .collect()
}

//! `[scalars]` (docs/spec.md 4.16): the function of each scalar output, and their `INFO`
//! entries.

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

use crate::CodegenError;
use crate::derive::Equations;
use crate::resolve::Model;

use super::emitter::Emitter;
use super::tokens::as_s;

impl Emitter<'_> {
    /// `scalar_<name>` for every scalar; returns the match arms of `scalar`.
    pub(super) fn scalars(&mut self, eq: &Equations) -> Result<TokenStream, CodegenError> {
        let mut s_arms = TokenStream::new();
        for (si, sa) in eq.scalars.iter().enumerate() {
            let name = &self.m.scalars[si].name;
            let (body, outs) = self.compile(&format!("scalar {name}"), std::slice::from_ref(sa))?;
            let v = as_s(&outs[0]);
            let f = format_ident!("scalar_{}", name);
            self.fns.extend(
                quote! { pub fn #f<S: Scalar>(b: &Bound, q: &[S], qd: &[S]) -> S { #body #v } },
            );
            let l = Literal::usize_unsuffixed(si);
            s_arms.extend(quote!(#l => #f(b, q, qd),));
        }
        Ok(s_arms)
    }
}

/// The `ScalarInfo` of every scalar.
pub(super) fn scalar_infos(m: &Model) -> Vec<TokenStream> {
    m.scalars
        .iter()
        .map(|s| {
            let (name, unit, doc) = (&s.name, &s.unit, &s.doc);
            quote!(ScalarInfo { name: #name, unit: #unit, doc: #doc })
        })
        .collect()
}

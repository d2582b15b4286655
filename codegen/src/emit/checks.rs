//! `[[checks]]` (docs/spec.md 4.20): each check as a function of raw parameters, and their
//! `INFO` entries.

use proc_macro2::{Literal, TokenStream};
use quote::quote;

use crate::CodegenError;
use crate::derive::Equations;
use crate::resolve::Model;

use super::emitter::Emitter;
use super::tokens::strs;

impl Emitter<'_> {
    /// The match arms of `check`: every check evaluated with leg A in stance.
    pub(super) fn checks(&self, eq: &Equations) -> Result<TokenStream, CodegenError> {
        let mut check_arms = TokenStream::new();
        for (ci, ca) in eq.checks.iter().enumerate() {
            let f = self.param_fn("check", std::slice::from_ref(ca))?;
            let (alias, body, v) = (&f.alias, &f.body, &f.outs[0]);
            let l = Literal::usize_unsuffixed(ci);
            check_arms.extend(quote!(#l => { let b = &Bound::new(params, LegAssignment::A_STANCE); #alias #body #v },));
        }
        Ok(check_arms)
    }
}

/// The `CheckInfo` of every check.
pub(super) fn check_infos(m: &Model) -> Vec<TokenStream> {
    m.checks
        .iter()
        .map(|c| {
            let (text, msg) = (&c.text, &c.message);
            let ps = strs(&c.params);
            let line = c.line as u32;
            quote!(CheckInfo { text: #text, message: #msg, params: #ps, line: #line })
        })
        .collect()
}

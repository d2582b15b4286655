//! `[constraints]` (docs/spec.md 4.14): the value, Jacobian and bias of each constraint, and
//! their `INFO` entries.

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};
use symbolica::atom::Atom;

use crate::CodegenError;
use crate::derive::Equations;
use crate::resolve::Model;

use super::emitter::{Emitter, write_each};

impl Emitter<'_> {
    /// `constraint_<name>`, `constraint_<name>_jacobian` and `constraint_<name>_bias`; returns
    /// the match arms of `constraint`, `constraint_jacobian` and `constraint_bias`.
    pub(super) fn constraints(&mut self, eq: &Equations) -> Result<[TokenStream; 3], CodegenError> {
        let mut c_val = TokenStream::new();
        let mut c_jac = TokenStream::new();
        let mut c_bias = TokenStream::new();
        for (ci, ce) in eq.constraints.iter().enumerate() {
            let name = &self.m.constraints[ci].name;
            let cil = Literal::usize_unsuffixed(ci);
            let (body, outs) = self.compile(&format!("constraint {name}"), &ce.value)?;
            let w = write_each(&outs);
            let f = format_ident!("constraint_{}", name);
            self.fns.extend(quote! {
                pub fn #f<S: Scalar>(b: &Bound, q: &[S], out: &mut [S]) { #body #w }
            });
            c_val.extend(quote!(#cil => #f(b, q, out),));
            let jac: Vec<Atom> = ce.jac.iter().flatten().cloned().collect();
            let (body, outs) = self.compile(&format!("constraint {name} Jacobian"), &jac)?;
            let w = write_each(&outs);
            let f = format_ident!("constraint_{}_jacobian", name);
            self.fns.extend(quote! {
                pub fn #f<S: Scalar>(b: &Bound, q: &[S], out: &mut [S]) { #body #w }
            });
            c_jac.extend(quote!(#cil => #f(b, q, out),));
            let (body, outs) = self.compile(&format!("constraint {name} bias"), &ce.bias)?;
            let w = write_each(&outs);
            let f = format_ident!("constraint_{}_bias", name);
            self.fns.extend(quote! {
                pub fn #f<S: Scalar>(b: &Bound, q: &[S], qd: &[S], out: &mut [S]) { #body #w }
            });
            c_bias.extend(quote!(#cil => #f(b, q, qd, out),));
        }
        Ok([c_val, c_jac, c_bias])
    }
}

/// The `ConstraintInfo` of every constraint: its rows and their offset among all rows.
pub(super) fn constraint_infos(m: &Model) -> Vec<TokenStream> {
    let mut off = 0usize;
    m.constraints
        .iter()
        .map(|c| {
            let name = &c.name;
            let rows = Literal::usize_unsuffixed(c.equations.len());
            let o = Literal::usize_unsuffixed(off);
            off += c.equations.len();
            quote!(ConstraintInfo { name: #name, rows: #rows, offset: #o })
        })
        .collect()
}

//! Small token builders shared by the emitters: identifiers, literals, slices, and the
//! `S`/`f64` typing of emitted values.

use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::quote;

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(super) enum Ty {
    /// `f64` (parameter-only).
    F,
    /// The generic scalar `S` (state-dependent).
    S,
}

pub(super) fn ident(s: &str) -> Ident {
    Ident::new(s, Span::call_site())
}

pub(super) fn lit(v: f64) -> TokenStream {
    if v.is_finite() {
        let l = Literal::f64_unsuffixed(v);
        if v < 0.0 {
            // Literal::f64_unsuffixed of a negative value prints "-x"; wrap for precedence.
            quote!((#l))
        } else {
            quote!(#l)
        }
    } else if v.is_nan() {
        quote!(f64::NAN)
    } else if v > 0.0 {
        quote!(f64::INFINITY)
    } else {
        quote!(f64::NEG_INFINITY)
    }
}

/// `type S = f64;` if an f64-only body still names `S` (state bindings).
pub(super) fn s_alias(body: &TokenStream) -> TokenStream {
    if body.to_string().contains(": S =") {
        quote!(
            type S = f64;
        )
    } else {
        TokenStream::new()
    }
}

pub(super) trait LitTs {
    fn into_token_stream_lit(self, v: f64) -> TokenStream;
}
impl LitTs for Literal {
    fn into_token_stream_lit(self, v: f64) -> TokenStream {
        if v < 0.0 {
            let l = Literal::f64_unsuffixed(-v);
            quote!(-#l)
        } else {
            quote!(#self)
        }
    }
}

pub(super) trait IntoTs {
    fn into_token_stream(self) -> TokenStream;
}
impl IntoTs for Ident {
    fn into_token_stream(self) -> TokenStream {
        quote!(#self)
    }
}

pub(super) fn as_s((t, ty): &(TokenStream, Ty)) -> TokenStream {
    match ty {
        Ty::S => t.clone(),
        Ty::F => quote!(S::cst(#t)),
    }
}
pub(super) fn as_f((t, ty): &(TokenStream, Ty)) -> TokenStream {
    match ty {
        Ty::S => quote!(#t.re()),
        Ty::F => t.clone(),
    }
}

pub(super) fn strs(v: &[String]) -> TokenStream {
    quote!(&[#(#v),*])
}

pub(super) fn usizes(v: &[usize]) -> TokenStream {
    let v = v.iter().map(|x| Literal::usize_unsuffixed(*x));
    quote!(&[#(#v),*])
}

pub(super) fn f64s(v: &[f64]) -> TokenStream {
    let v = v.iter().map(|x| lit(*x));
    quote!(&[#(#v),*])
}

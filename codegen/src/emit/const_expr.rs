//! Parameter-only expressions emitted directly as `f64` Rust (derived parameters).

use proc_macro2::{Literal, TokenStream};
use quote::quote;

use crate::expr::Expr;

use super::tokens::ident;

/// An f64 expression over constants (derived parameters, checks): `name(s)` maps a symbol.
/// Parenthesises by precedence only where needed.
pub(super) fn const_expr(e: &Expr, name: &dyn Fn(&str) -> TokenStream) -> TokenStream {
    const_expr_p(e, name).0
}

/// Returns the tokens and their precedence (1: sum, 2: product, 3: unary, 4: atom).
fn const_expr_p(e: &Expr, name: &dyn Fn(&str) -> TokenStream) -> (TokenStream, u8) {
    let r = |x: &Expr, min: u8| {
        let (t, p) = const_expr_p(x, name);
        if p < min { quote!((#t)) } else { t }
    };
    match e {
        Expr::Num(v) => {
            let x = v.to_f64();
            let l = Literal::f64_unsuffixed(x.abs());
            if x < 0.0 {
                (quote!(-#l), 3)
            } else {
                (quote!(#l), 4)
            }
        }
        Expr::Sym { name: n, .. } if n == "pi" => (quote!(::core::f64::consts::PI), 4),
        Expr::Sym { name: n, .. } => (name(n), 4),
        Expr::Neg(a) => {
            let a = r(a, 3);
            (quote!(-#a), 3)
        }
        Expr::Add(a, b) => {
            let (a, b) = (r(a, 1), r(b, 2));
            (quote!(#a + #b), 1)
        }
        Expr::Sub(a, b) => {
            let (a, b) = (r(a, 1), r(b, 2));
            (quote!(#a - #b), 1)
        }
        Expr::Mul(a, b) => {
            let (a, b) = (r(a, 2), r(b, 3));
            (quote!(#a * #b), 2)
        }
        Expr::Div(a, b) => {
            let (a, b) = (r(a, 2), r(b, 3));
            (quote!(#a / #b), 2)
        }
        Expr::Pow(a, b) => {
            let a = const_expr(a, name);
            let int = match &**b {
                Expr::Num(v) if v.is_int() && v.num.abs() < 64 => Some(v.num as i32),
                Expr::Neg(x) => match &**x {
                    Expr::Num(v) if v.is_int() && v.num < 64 => Some(-(v.num as i32)),
                    _ => None,
                },
                _ => None,
            };
            match int {
                Some(i) => {
                    let l = Literal::i32_unsuffixed(i);
                    (quote!(f64::powi(#a, #l)), 4)
                }
                None => {
                    let b = const_expr(b, name);
                    (quote!(f64::powf(#a, #b)), 4)
                }
            }
        }
        Expr::Call { name: f, args, .. } => {
            let x = const_expr(&args[0], name);
            let m = ident(match f.as_str() {
                "log" => "ln",
                other => other,
            });
            (quote!(f64::#m(#x)), 4)
        }
    }
}

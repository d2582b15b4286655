//! `[gait]` (docs/spec.md 4.19): the gait's `INFO` entry and the initial guess.

use proc_macro2::{Literal, TokenStream};
use quote::quote;

use crate::resolve::Model;

use super::tokens::{f64s, lit};

/// `(gait, guess_q, guess_qd)` of `INFO`: `Some(GaitInfo { .. })` and the guess, or `None`
/// and empty slices without a `[gait]`.
pub(super) fn gait_info(m: &Model) -> (TokenStream, TokenStream, TokenStream) {
    let Some(g) = &m.gait else {
        return (quote!(None), quote!(&[]), quote!(&[]));
    };
    let u = |x: usize| Literal::usize_unsuffixed(x);
    let (sm, s0, s1, t0, t1) = (
        u(g.start_mode),
        u(g.section.0),
        u(g.section.1),
        u(g.touchdown.0),
        u(g.touchdown.1),
    );
    let lo = match g.liftoff {
        Some((a, b)) => {
            let (a, b) = (u(a), u(b));
            quote!(Some((#a, #b)))
        }
        None => quote!(None),
    };
    let ep = match g.energy_param {
        Some(e) => {
            let e = u(e);
            quote!(Some(#e))
        }
        None => quote!(None),
    };
    let mst = lit(g.max_step_time);
    let (hp, sc, wc, il) = (
        u(g.hip_point),
        u(g.stance_contact_point),
        u(g.swing_contact_point),
        u(g.interleg_angle),
    );
    (
        quote!(Some(GaitInfo {
            start_mode: #sm, section: (#s0, #s1), touchdown: (#t0, #t1), liftoff: #lo, energy_param: #ep,
            max_step_time: #mst, hip_point: #hp, stance_contact_point: #sc, swing_contact_point: #wc, interleg_angle: #il,
        })),
        f64s(&g.guess_q),
        f64s(&g.guess_qd),
    )
}

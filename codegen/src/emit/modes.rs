//! `[[modes]]` and `[[modes.guards]]` (docs/spec.md 4.17): the dynamics of each mode, the guard
//! functions and side conditions, and their `INFO` entries.

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

use crate::CodegenError;
use crate::derive::Equations;
use crate::resolve::{Action, Direction, Guard, Model};

use super::emitter::Emitter;
use super::tokens::{as_f, as_s, s_alias, usizes};

impl Emitter<'_> {
    /// `mode_<name>` for every mode (the free-free block of M and the free part of
    /// N q̇ + V′); returns the match arms of `mode_dynamics`.
    pub(super) fn modes(&mut self, eq: &Equations) -> Result<ModeArms, CodegenError> {
        let m = self.m;
        let mut mode_arms = TokenStream::new();
        let mut accel_arms = TokenStream::new();
        for (mi, me) in eq.modes.iter().enumerate() {
            let nf = me.free.len();
            let mut atoms = Vec::new();
            let mut idx = Vec::new();
            for i in 0..nf {
                for j in i..nf {
                    atoms.push(me.m[i][j].clone());
                    idx.push((0usize, i, j));
                }
            }
            for i in 0..nf {
                atoms.push(me.h[i].clone());
                idx.push((1, i, 0));
            }
            let (body, outs) = self.compile(&format!("mode {}", m.modes[mi].name), &atoms)?;
            let mut w = TokenStream::new();
            for (k, o) in outs.iter().enumerate() {
                let v = as_s(o);
                let (which, i, j) = idx[k];
                if which == 0 {
                    let a = Literal::usize_unsuffixed(i * nf + j);
                    w.extend(quote!(m_out[#a] = #v;));
                    if i != j {
                        let bb = Literal::usize_unsuffixed(j * nf + i);
                        w.extend(quote!(m_out[#bb] = #v;));
                    }
                } else {
                    let a = Literal::usize_unsuffixed(i);
                    w.extend(quote!(h_out[#a] = #v;));
                }
            }
            let fname = format_ident!("mode_{}", m.modes[mi].name);
            let doc = format!(
                " Mode `{}`: free coordinates {:?}; writes the free-free block of M and the free part of N q̇ + V′ (locked velocities zero).",
                m.modes[mi].name,
                me.free
                    .iter()
                    .map(|&i| m.coords[i].name.as_str())
                    .collect::<Vec<_>>()
            );
            self.fns.extend(quote! {
                #[doc = #doc]
                #[inline(always)]
                pub fn #fname<S: Scalar>(b: &Bound, q: &[S], qd: &[S], m_out: &mut [S], h_out: &mut [S]) {
                    #body
                    #w
                }
            });
            let mil = Literal::usize_unsuffixed(mi);
            mode_arms.extend(quote!(#mil => #fname(b, q, qd, m_out, h_out),));
            if m.modes[mi].constraints.is_empty() && nf <= MAX_FUSED_FREE {
                let aname = format_ident!("accelerations_{}", m.modes[mi].name);
                self.fns
                    .extend(fused_accelerations(&aname, &fname, &m.modes[mi].name, nf));
                accel_arms.extend(quote!(#mil => Some(#aname(b, q, qd, qdd_f)),));
            }
        }
        Ok(ModeArms {
            dynamics: mode_arms,
            accelerations: accel_arms,
        })
    }

    /// `guard_<i>` and `condition_<i>` for every guard function and side condition (numbered
    /// across modes); returns the match arms of `guard` and `condition`.
    pub(super) fn guards(
        &mut self,
        eq: &Equations,
    ) -> Result<(TokenStream, TokenStream), CodegenError> {
        let mut g_arms = TokenStream::new();
        for (gi, ga) in eq.guards.iter().enumerate() {
            let (body, outs) = self.compile("guard", std::slice::from_ref(ga))?;
            let v = as_s(&outs[0]);
            let f = format_ident!("guard_{}", gi);
            self.fns.extend(
                // Inlined into its callers, so that the batch's copies for wider vector
                // instruction sets compile it too (runtime `simd`).
                quote! {
                    #[inline(always)]
                    fn #f<S: Scalar>(b: &Bound, q: &[S], qd: &[S]) -> S { #body #v }
                },
            );
            let l = Literal::usize_unsuffixed(gi);
            g_arms.extend(quote!(#l => #f(b, q, qd),));
        }
        let mut cond_arms = TokenStream::new();
        for (ci, ca) in eq.conditions.iter().enumerate() {
            let (body, outs) = self.compile("condition", std::slice::from_ref(ca))?;
            let v = as_f(&outs[0]);
            let f = format_ident!("condition_{}", ci);
            let alias = s_alias(&body);
            self.fns.extend(
                quote! { fn #f(b: &Bound, q: &[f64], qd: &[f64]) -> f64 { #alias #body #v } },
            );
            let l = Literal::usize_unsuffixed(ci);
            cond_arms.extend(quote!(#l => #f(b, q, qd),));
        }
        Ok((g_arms, cond_arms))
    }
}

/// Most free coordinates of a mode whose solve is fused into its generated function.
const MAX_FUSED_FREE: usize = 4;

/// The match arms of `mode_dynamics` and of `mode_accelerations` (only the fused modes).
pub(super) struct ModeArms {
    pub(super) dynamics: TokenStream,
    pub(super) accelerations: TokenStream,
}

/// `accelerations_<mode>`: `M_ff q̈_f = −h_f` (thesis 3.18) for an unconstrained mode with `nf`
/// free coordinates, the mode's reduced dynamics and the unrolled LDLᵀ solve in one function.
fn fused_accelerations(
    aname: &proc_macro2::Ident,
    fname: &proc_macro2::Ident,
    mode: &str,
    nf: usize,
) -> TokenStream {
    let doc = format!(
        " Mode `{mode}`: the accelerations of its {nf} free coordinates, M_ff q̈_f = −h_f solved in place (unrolled LDLᵀ); `Err` names the column of a pivot that is not positive."
    );
    let (nn, n) = (
        Literal::usize_unsuffixed(nf * nf),
        Literal::usize_unsuffixed(nf),
    );
    quote! {
        #[doc = #doc]
        pub fn #aname<S: Scalar>(b: &Bound, q: &[S], qd: &[S], qdd_f: &mut [S]) -> Result<(), ::gaitlab_runtime::linalg::Singular> {
            let mut m_ff = [S::zero(); #nn];
            let mut rhs = [S::zero(); #n];
            #fname(b, q, qd, &mut m_ff, &mut rhs);
            for r in rhs.iter_mut() {
                *r = -*r;
            }
            ::gaitlab_runtime::linalg::ldlt_solve_inline(&mut m_ff, #n, &mut rhs)?;
            ::gaitlab_runtime::linalg::copy(&mut qdd_f[..#n], &rhs);
            Ok(())
        }
    }
}

/// The `ModeInfo` of every mode, with its `GuardInfo`s (guard functions and conditions are
/// numbered across modes, in order).
pub(super) fn mode_infos(m: &Model) -> Vec<TokenStream> {
    let mut gidx = 0usize;
    let mut cidx = 0usize;
    let n = m.nq();
    m.modes
        .iter()
        .map(|md| {
            let guards: Vec<TokenStream> = md
                .guards
                .iter()
                .map(|g| {
                    let info = guard_info(g, gidx, cidx);
                    gidx += 1;
                    cidx += g.conditions.len();
                    info
                })
                .collect();
            let name = &md.name;
            let locked = usizes(&md.locked);
            let free = usizes(&md.free(n));
            let cons = usizes(&md.constraints);
            quote!(ModeInfo { name: #name, locked: #locked, free: #free, constraints: #cons, guards: &[#(#guards),*] })
        })
        .collect()
}

/// The `GuardInfo` of guard `g`, whose function is `guard_<function>` and whose conditions
/// start at `condition_<first_condition>`.
fn guard_info(g: &Guard, function: usize, first_condition: usize) -> TokenStream {
    let f = Literal::usize_unsuffixed(function);
    let conds: Vec<usize> = (first_condition..first_condition + g.conditions.len()).collect();
    let conds = usizes(&conds);
    let dir = match g.direction {
        Direction::Rising => quote!(Crossing::Rising),
        Direction::Falling => quote!(Crossing::Falling),
        Direction::Either => quote!(Crossing::Either),
    };
    let action = match &g.action {
        Action::Transition { next, reset } => {
            let nx = Literal::usize_unsuffixed(*next);
            let r = match reset {
                Some(r) => {
                    let r = Literal::usize_unsuffixed(*r);
                    quote!(Some(#r))
                }
                None => quote!(None),
            };
            quote!(GuardAction::Transition { next: #nx, reset: #r })
        }
        Action::Fail { message } => quote!(GuardAction::Fail { message: #message }),
    };
    let (name, text) = (&g.name, &g.text);
    quote!(GuardInfo { name: #name, function: #f, direction: #dir, conditions: #conds, action: #action, text: #text })
}

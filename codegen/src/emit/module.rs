//! The generated module around the emitted pieces: constants, `INFO`, `Bound`, the free
//! functions and the `Model` implementation; and its formatting as a Rust file.

use proc_macro2::{Ident, Literal, TokenStream};
use quote::quote;

use crate::CodegenError;
use crate::resolve::{Model, model_type_name};

use super::emitter::ParamFn;
use super::tokens::ident;

/// The emitted pieces of a model module.
pub(super) struct Parts {
    pub(super) info: TokenStream,
    pub(super) bound: TokenStream,
    pub(super) fns: TokenStream,
    pub(super) mode_arms: super::modes::ModeArms,
    /// Value, Jacobian, bias.
    pub(super) constraint_arms: [TokenStream; 3],
    pub(super) guard_arms: TokenStream,
    pub(super) condition_arms: TokenStream,
    /// `set`, `map`, `map` Jacobian.
    pub(super) reset_arms: [TokenStream; 3],
    /// Position, Jacobian, bias.
    pub(super) point_arms: [TokenStream; 3],
    /// The centre of mass's position, Jacobian and bias functions.
    pub(super) com: [Ident; 3],
    pub(super) scalar_arms: TokenStream,
    pub(super) masses: ParamFn,
    pub(super) total_mass: ParamFn,
    pub(super) gravity: ParamFn,
    pub(super) check_arms: TokenStream,
}

/// The tokens of the module `m.name`.
pub(super) fn module(m: &Model, source_name: &str, parts: Parts) -> TokenStream {
    let Parts {
        info,
        bound,
        fns,
        mode_arms:
            super::modes::ModeArms {
                dynamics: mode_arms,
                accelerations: accel_arms,
            },
        constraint_arms: [c_val, c_jac, c_bias],
        guard_arms: g_arms,
        condition_arms: cond_arms,
        reset_arms: [set_arms, map_arms, mapj_arms],
        point_arms: [p_val, p_jac, p_bias],
        com: [com1, com2, com3],
        scalar_arms: s_arms,
        masses,
        total_mass,
        gravity,
        check_arms,
    } = parts;
    let (malias, mbody, mouts) = (masses.alias, masses.body, masses.outs);
    let midx = (0..mouts.len()).map(Literal::usize_unsuffixed);
    let (talias, tbody, tout) = (total_mass.alias, total_mass.body, &total_mass.outs[0]);
    let (galias, gbody) = (gravity.alias, gravity.body);
    let (g0, g1) = (&gravity.outs[0], &gravity.outs[1]);
    let np = Literal::usize_unsuffixed(m.params.len());
    let model_ty = ident(&model_type_name(&m.name));
    // A space after `///`, as rustfmt writes doc comments.
    let model_doc = format!(" {} (generated from `{}`).", m.title, source_name);
    let mod_name = ident(&m.name);
    let nqv = Literal::usize_unsuffixed(m.nq());
    let max_free = m
        .modes
        .iter()
        .map(|md| md.free(m.nq()).len())
        .max()
        .unwrap_or(0);
    let max_free = Literal::usize_unsuffixed(max_free);
    let radius_arms = super::feet::radius_arms(m);
    let guess = super::gait::guess_method(m);
    quote! {
        #[doc = #model_doc]
        pub mod #mod_name {
            #![allow(non_snake_case, unused_variables, clippy::all)]
            use ::gaitlab_runtime::model::*;
            use ::gaitlab_runtime::Scalar;

            /// Number of generalized coordinates.
            pub const NQ: usize = #nqv;
            /// Number of parameters.
            pub const NP: usize = #np;

            #info

            #bound

            #fns

            /// Mode `mode`'s free-free block of M and free part of N q̇ + V′ (the trait's
            /// `mode_dynamics`), inlined into its lane callers: the batch's copies of the lane
            /// code for wider vector instructions compile it (runtime `simd`).
            #[inline(always)]
            fn mode_dynamics_inlined<S: Scalar>(mode: usize, b: &Bound, q: &[S], qd: &[S], m_out: &mut [S], h_out: &mut [S]) {
                match mode { #mode_arms _ => panic!("no mode {}", mode) }
            }

            /// [`mode_dynamics_inlined`] as one function per scalar type (every scalar but
            /// lanes calls it).
            fn mode_dynamics_called<S: Scalar>(mode: usize, b: &Bound, q: &[S], qd: &[S], m_out: &mut [S], h_out: &mut [S]) {
                mode_dynamics_inlined(mode, b, q, qd, m_out, h_out)
            }

            /// Guard `g` (the trait's `guard`), inlined into its lane callers as
            /// [`mode_dynamics_inlined`].
            #[inline(always)]
            fn guard_inlined<S: Scalar>(g: usize, b: &Bound, q: &[S], qd: &[S]) -> S {
                match g { #g_arms _ => panic!("no guard {}", g) }
            }

            /// [`guard_inlined`] as one function per scalar type.
            fn guard_called<S: Scalar>(g: usize, b: &Bound, q: &[S], qd: &[S]) -> S {
                guard_inlined(g, b, q, qd)
            }

            /// The generated model.
            #[derive(Clone, Copy, Debug, Default)]
            pub struct #model_ty;

            impl Model for #model_ty {
                type Bound = Bound;
                const MAX_FREE: usize = #max_free;
                fn info(&self) -> &'static ModelInfo { &INFO }
                fn bind(&self, params: &[f64], legs: LegAssignment) -> Bound { Bound::new(params, legs) }
                fn check(&self, i: usize, params: &[f64]) -> f64 {
                    match i { #check_arms _ => panic!("no check {}", i) }
                }
                fn body_masses(&self, b: &Bound, out: &mut [f64]) {
                    #malias
                    #mbody
                    #(out[#midx] = #mouts;)*
                }
                fn foot_radius(&self, foot: usize, b: &Bound) -> f64 {
                    match foot { #radius_arms _ => panic!("no foot {}", foot) }
                }
                #guess
                fn mass_matrix<S: Scalar>(&self, b: &Bound, q: &[S], out: &mut [S]) { mass_matrix(b, q, out) }
                fn coriolis_matrix<S: Scalar>(&self, b: &Bound, q: &[S], qd: &[S], out: &mut [S]) { coriolis_matrix(b, q, qd, out) }
                fn potential_gradient<S: Scalar>(&self, b: &Bound, q: &[S], out: &mut [S]) { potential_gradient(b, q, out) }
                fn kinetic_energy<S: Scalar>(&self, b: &Bound, q: &[S], qd: &[S]) -> S { kinetic_energy(b, q, qd) }
                fn potential_energy<S: Scalar>(&self, b: &Bound, q: &[S]) -> S { potential_energy(b, q) }
                #[inline(always)]
                fn mode_dynamics<S: Scalar>(&self, mode: usize, b: &Bound, q: &[S], qd: &[S], m_out: &mut [S], h_out: &mut [S]) {
                    if S::LANES {
                        mode_dynamics_inlined(mode, b, q, qd, m_out, h_out)
                    } else {
                        mode_dynamics_called(mode, b, q, qd, m_out, h_out)
                    }
                }
                fn mode_accelerations<S: Scalar>(&self, mode: usize, b: &Bound, q: &[S], qd: &[S], qdd_f: &mut [S]) -> Option<Result<(), ::gaitlab_runtime::linalg::Singular>> {
                    match mode { #accel_arms _ => None }
                }
                fn constraint<S: Scalar>(&self, c: usize, b: &Bound, q: &[S], out: &mut [S]) {
                    match c { #c_val _ => panic!("no constraint {}", c) }
                }
                fn constraint_jacobian<S: Scalar>(&self, c: usize, b: &Bound, q: &[S], out: &mut [S]) {
                    match c { #c_jac _ => panic!("no constraint {}", c) }
                }
                fn constraint_bias<S: Scalar>(&self, c: usize, b: &Bound, q: &[S], qd: &[S], out: &mut [S]) {
                    match c { #c_bias _ => panic!("no constraint {}", c) }
                }
                #[inline(always)]
                fn guard<S: Scalar>(&self, g: usize, b: &Bound, q: &[S], qd: &[S]) -> S {
                    if S::LANES { guard_inlined(g, b, q, qd) } else { guard_called(g, b, q, qd) }
                }
                fn condition(&self, c: usize, b: &Bound, q: &[f64], qd: &[f64]) -> f64 {
                    match c { #cond_arms _ => panic!("no condition {}", c) }
                }
                fn reset_set<S: Scalar>(&self, r: usize, b: &Bound, q: &[S], out: &mut [S]) {
                    match r { #set_arms _ => out.copy_from_slice(q) }
                }
                fn reset_map<S: Scalar>(&self, r: usize, b: &Bound, q: &[S], out: &mut [S]) {
                    match r { #map_arms _ => out.copy_from_slice(q) }
                }
                fn reset_map_jacobian<S: Scalar>(&self, r: usize, b: &Bound, q: &[S], out: &mut [S]) {
                    match r {
                        #mapj_arms
                        _ => {
                            for (i, o) in out.iter_mut().enumerate() {
                                *o = S::cst(if i % (NQ + 1) == 0 { 1.0 } else { 0.0 });
                            }
                        }
                    }
                }
                fn point<S: Scalar>(&self, i: usize, b: &Bound, q: &[S], out: &mut [S; 2]) {
                    match i { #p_val _ => panic!("no point {}", i) }
                }
                fn point_jacobian<S: Scalar>(&self, i: usize, b: &Bound, q: &[S], out: &mut [S]) {
                    match i { #p_jac _ => panic!("no point {}", i) }
                }
                fn point_bias<S: Scalar>(&self, i: usize, b: &Bound, q: &[S], qd: &[S], out: &mut [S; 2]) {
                    match i { #p_bias _ => panic!("no point {}", i) }
                }
                fn scalar<S: Scalar>(&self, i: usize, b: &Bound, q: &[S], qd: &[S]) -> S {
                    match i { #s_arms _ => panic!("no scalar {}", i) }
                }
                fn total_mass(&self, b: &Bound) -> f64 { #talias #tbody #tout }
                fn gravity(&self, b: &Bound) -> [f64; 2] { #galias #gbody [#g0, #g1] }
                fn com<S: Scalar>(&self, b: &Bound, q: &[S], out: &mut [S; 2]) { #com1(b, q, out) }
                fn com_jacobian<S: Scalar>(&self, b: &Bound, q: &[S], out: &mut [S]) { #com2(b, q, out) }
                fn com_bias<S: Scalar>(&self, b: &Bound, q: &[S], qd: &[S], out: &mut [S; 2]) { #com3(b, q, qd, out) }
            }
        }
    }
}

/// The module as a formatted Rust file, with the `@generated` header; tokens that do not
/// parse are written to a temporary file for inspection.
pub(super) fn format(
    m: &Model,
    tokens: TokenStream,
    source_name: &str,
) -> Result<String, CodegenError> {
    let text = tokens.to_string();
    let file: syn::File = syn::parse2(tokens).map_err(|e| {
        let dump = std::env::temp_dir().join(format!("gaitlab-emit-failed-{}.rs", m.name));
        let _ = std::fs::write(&dump, &text);
        CodegenError::Emit {
            spec: m.name.clone(),
            message: format!("{e}; tokens written to {}", dump.display()),
        }
    })?;
    let body = prettyplease::unparse(&file);
    let header = format!(
        "// @generated by gaitlab-codegen {} from {} (spec hash {:#018x}).\n\
         // Do not edit: edit the spec and rebuild. `cargo test` checks this copy against a fresh\n\
         // derivation; regenerate with `cargo build --release && ./target/release/gaitlab bless models`.\n\n",
        crate::GENERATOR_VERSION,
        source_name,
        m.spec_hash
    );
    Ok(header + body.as_str())
}

//! Derived equations (docs/spec.md 4.11): mass matrix, Coriolis matrix, potential gradient and
//! the energies.

use proc_macro2::Literal;
use quote::quote;
use symbolica::atom::Atom;

use crate::CodegenError;
use crate::derive::Equations;

use super::emitter::{Emitter, write, write_each};
use super::tokens::as_s;

impl Emitter<'_> {
    /// `mass_matrix`, `coriolis_matrix`, `potential_gradient`, `kinetic_energy` and
    /// `potential_energy`.
    pub(super) fn equations(&mut self, eq: &Equations) -> Result<(), CodegenError> {
        let n = self.m.nq();
        // Mass matrix: upper triangle, mirrored.
        let mut upper = Vec::new();
        let mut upper_idx = Vec::new();
        for i in 0..n {
            for j in i..n {
                upper.push(eq.mass[i][j].clone());
                upper_idx.push((i, j));
            }
        }
        let (body, outs) = self.compile("M", &upper)?;
        let w = write(&outs, &|k| {
            let (i, j) = upper_idx[k];
            if i == j {
                vec![i * n + j]
            } else {
                vec![i * n + j, j * n + i]
            }
        });
        let nq_lit = Literal::usize_unsuffixed(n);
        self.fns.extend(quote! {
            /// Mass matrix M(q), row-major `nq × nq` (thesis 3.17).
            pub fn mass_matrix<S: Scalar>(b: &Bound, q: &[S], out: &mut [S]) {
                debug_assert!(q.len() == #nq_lit && out.len() == #nq_lit * #nq_lit);
                #body
                #w
            }
        });

        let flat: Vec<Atom> = eq.coriolis.iter().flatten().cloned().collect();
        let (body, outs) = self.compile("N", &flat)?;
        let w = write_each(&outs);
        self.fns.extend(quote! {
            /// Coriolis/centrifugal matrix N(q, q̇) in Christoffel form, row-major; Ṁ − 2N is
            /// skew-symmetric and N q̇ equals the product of thesis 3.22.
            pub fn coriolis_matrix<S: Scalar>(b: &Bound, q: &[S], qd: &[S], out: &mut [S]) {
                #body
                #w
            }
        });

        let (body, outs) = self.compile("V'", &eq.grad_v)?;
        let w = write_each(&outs);
        self.fns.extend(quote! {
            /// Gradient of the potential energy V′(q) (thesis 3.21).
            pub fn potential_gradient<S: Scalar>(b: &Bound, q: &[S], out: &mut [S]) {
                #body
                #w
            }
        });

        let (body, outs) = self.compile("K", std::slice::from_ref(&eq.kinetic))?;
        let v = as_s(&outs[0]);
        self.fns.extend(quote! {
            /// Kinetic energy ½ q̇ᵀ M(q) q̇ (thesis 3.15).
            pub fn kinetic_energy<S: Scalar>(b: &Bound, q: &[S], qd: &[S]) -> S {
                #body
                #v
            }
        });
        let (body, outs) = self.compile("V", std::slice::from_ref(&eq.potential))?;
        let v = as_s(&outs[0]);
        self.fns.extend(quote! {
            /// Potential energy V(q): gravity (height along the true vertical) plus potentials.
            pub fn potential_energy<S: Scalar>(b: &Bound, q: &[S]) -> S {
                #body
                #v
            }
        });
        Ok(())
    }
}

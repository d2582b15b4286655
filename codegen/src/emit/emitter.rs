//! The emitter's state: the model, the compiler of equations into programs, and the generated
//! functions so far.

use proc_macro2::{Literal, TokenStream};
use quote::quote;
use symbolica::atom::Atom;

use crate::CodegenError;
use crate::resolve::Model;
use crate::symbolic::Bridge;

use super::program::Ctx;
use super::tokens::{Ty, as_f, as_s, s_alias};

/// A compiled program: its body and its outputs (tokens and type).
pub(super) type Compiled = (TokenStream, Vec<(TokenStream, Ty)>);

/// A parameter-only function: the `type S = f64;` alias it may need, its body and its
/// outputs as `f64`.
pub(super) struct ParamFn {
    pub(super) alias: TokenStream,
    pub(super) body: TokenStream,
    pub(super) outs: Vec<TokenStream>,
}

pub(super) struct Emitter<'a> {
    pub(super) m: &'a Model,
    br: &'a Bridge,
    pub(super) ctx: Ctx<'a>,
    /// Every generated free function so far.
    pub(super) fns: TokenStream,
}

impl<'a> Emitter<'a> {
    pub(super) fn new(m: &'a Model, br: &'a Bridge) -> Self {
        Emitter {
            m,
            br,
            ctx: Ctx {
                m,
                hoisted: Default::default(),
                programs: Default::default(),
            },
            fns: TokenStream::new(),
        }
    }

    fn err(&self, what: &str, e: String) -> CodegenError {
        CodegenError::Derivation {
            spec: self.m.name.clone(),
            what: what.to_string(),
            message: e,
        }
    }

    /// Compiles `atoms` (named `what` in errors) into a program whose parameter-only
    /// instructions are hoisted into the bound parameter struct.
    pub(super) fn compile(&self, what: &str, atoms: &[Atom]) -> Result<Compiled, CodegenError> {
        let p = self.br.compile(atoms).map_err(|e| self.err(what, e))?;
        self.ctx.program(&p, true).map_err(|e| self.err(what, e))
    }

    /// A parameter-only function: evaluated rarely, so nothing is hoisted.
    pub(super) fn param_fn(&self, what: &str, atoms: &[Atom]) -> Result<ParamFn, CodegenError> {
        let p = self.br.compile(atoms).map_err(|e| self.err(what, e))?;
        let (body, outs) = self.ctx.program(&p, false).map_err(|e| self.err(what, e))?;
        Ok(ParamFn {
            alias: s_alias(&body),
            body,
            outs: outs.iter().map(as_f).collect(),
        })
    }
}

/// Writes outputs into `out[..]` (as S): output `i` into every index of `idx(i)`.
pub(super) fn write(outs: &[(TokenStream, Ty)], idx: &dyn Fn(usize) -> Vec<usize>) -> TokenStream {
    let mut t = TokenStream::new();
    for (i, o) in outs.iter().enumerate() {
        let v = as_s(o);
        for k in idx(i) {
            let k = Literal::usize_unsuffixed(k);
            t.extend(quote!(out[#k] = #v;));
        }
    }
    t
}

/// Writes output `k` into `out[k]`.
pub(super) fn write_each(outs: &[(TokenStream, Ty)]) -> TokenStream {
    write(outs, &|k| vec![k])
}

//! Straight-line programs (compiled by symbolica, codegen/src/symbolic.rs) emitted as Rust:
//! input bindings, one `let` per instruction, parameter-only instructions hoisted into the
//! bound parameter struct.

use std::collections::HashMap;

use proc_macro2::{Ident, Literal, TokenStream};
use quote::{format_ident, quote};

use crate::resolve::Model;
use crate::symbolic::{Func, Input, Op, Program, Slot};

use super::tokens::{IntoTs, LitTs, Ty, ident, lit};

/// The tokens and type of each temporary (`false`) and output (`true`) slot written so far.
type Temps = HashMap<(bool, usize), (TokenStream, Ty)>;

pub(super) struct Ctx<'a> {
    pub(super) m: &'a Model,
    /// Parameter-only subexpressions moved into the bound parameter struct: they are computed
    /// once per parameter set instead of at every evaluation.
    pub(super) hoisted: std::cell::RefCell<Vec<(Ident, TokenStream)>>,
    pub(super) programs: std::cell::Cell<usize>,
}

impl Ctx<'_> {
    fn input(&self, i: Input) -> (TokenStream, Ty) {
        match i {
            Input::Coord(k) => (ident(&self.m.coords[k].name).into_token_stream(), Ty::S),
            Input::Vel(k) => (ident(&self.m.vel_name(k)).into_token_stream(), Ty::S),
            Input::Const(k) => {
                let f = ident(&self.m.consts[k]);
                (quote!(b.#f), Ty::F)
            }
            Input::Pi => (quote!(::core::f64::consts::PI), Ty::F),
        }
    }

    /// Emits a program: input bindings, instructions, and returns the output slot tokens.
    pub(super) fn program(
        &self,
        p: &Program,
        hoist: bool,
    ) -> Result<(TokenStream, Vec<(TokenStream, Ty)>), String> {
        let prog_id = self.programs.get();
        self.programs.set(prog_id + 1);
        let mut body = TokenStream::new();
        // Bind used coordinate and velocity inputs to readable names.
        let mut used = std::collections::BTreeSet::new();
        for ins in &p.instrs {
            for s in slots(&ins.op) {
                if let Slot::Input(i @ (Input::Coord(_) | Input::Vel(_))) = s {
                    used.insert(key(i));
                }
            }
        }
        for k in &used {
            let (i, name) = match *k {
                (0, c) => (c, ident(&self.m.coords[c].name)),
                (_, c) => (c, ident(&self.m.vel_name(c))),
            };
            let idx = Literal::usize_unsuffixed(i);
            if k.0 == 0 {
                body.extend(quote!(let #name: S = q[#idx];));
            } else {
                body.extend(quote!(let #name: S = qd[#idx];));
            }
        }
        // Current value of each temporary/output slot: its tokens and type.
        let mut temps: Temps = Default::default();
        let val = |s: &Slot, temps: &Temps| -> Result<(TokenStream, Ty), String> {
            Ok(match s {
                Slot::Input(i) => self.input(*i),
                Slot::Lit(v) => (lit(*v), Ty::F),
                Slot::Temp(t) => temps
                    .get(&(false, *t))
                    .cloned()
                    .ok_or("temporary read before write")?,
                Slot::Out(t) => temps
                    .get(&(true, *t))
                    .cloned()
                    .ok_or("output read before write")?,
            })
        };
        for ins in &p.instrs {
            let (expr, ty) = self.instruction(&ins.op, &|s: &Slot| val(s, &temps))?;
            let (name, k) = match ins.dst {
                Slot::Temp(t) => (format_ident!("t{}", t), (false, t)),
                Slot::Out(t) => (format_ident!("o{}", t), (true, t)),
                _ => return Err("instruction writes to an input".into()),
            };
            let is_trivial = matches!(ins.op, Op::Assign(_));
            if ty == Ty::F && hoist && !is_trivial {
                let mut h = self.hoisted.borrow_mut();
                let field = format_ident!("k{}_{}", prog_id, h.len());
                h.push((field.clone(), expr));
                temps.insert(k, (quote!(b.#field), Ty::F));
            } else if ty == Ty::S {
                temps.insert(k, (name.clone().into_token_stream(), ty));
                body.extend(quote!(let #name: S = #expr;));
            } else {
                temps.insert(k, (name.clone().into_token_stream(), ty));
                body.extend(quote!(let #name: f64 = #expr;));
            }
        }
        let mut outs = Vec::new();
        for i in 0..p.n_out {
            let o = temps
                .get(&(true, i))
                .cloned()
                .ok_or_else(|| format!("output {i} never written"))?;
            outs.push(o);
        }
        Ok((body, outs))
    }

    /// The value of one instruction `op`, its operands given by `val`: sums and products
    /// (state-dependent operands first, so that only `S op f64` is needed), integer and real
    /// powers, function calls (folded on literals) and assignments.
    fn instruction(
        &self,
        op: &Op,
        val: &dyn Fn(&Slot) -> Result<(TokenStream, Ty), String>,
    ) -> Result<(TokenStream, Ty), String> {
        Ok(match op {
            Op::Add(xs) | Op::Mul(xs) => {
                let is_add = matches!(op, Op::Add(_));
                // Readable forms: `a - 2.0` for a negative literal term, `-a` for a factor −1.
                let mut sign_flip = false;
                let mut sub_lits = Vec::new();
                let mut rest = Vec::new();
                for x in xs {
                    match x {
                        Slot::Lit(v) if is_add && *v < 0.0 => sub_lits.push(-*v),
                        Slot::Lit(v) if !is_add && *v == -1.0 => sign_flip = !sign_flip,
                        other => rest.push(*other),
                    }
                }
                if rest.is_empty() {
                    rest.push(Slot::Lit(if is_add { 0.0 } else { 1.0 }));
                }
                let vals: Vec<(TokenStream, Ty)> =
                    rest.iter().map(|x| val(x)).collect::<Result<_, _>>()?;
                let (mut s, f): (Vec<_>, Vec<_>) = vals.into_iter().partition(|(_, t)| *t == Ty::S);
                let ty = if s.is_empty() { Ty::F } else { Ty::S };
                s.extend(f);
                let single = s.len() == 1 && sub_lits.is_empty();
                let mut toks = s.into_iter().map(|(t, _)| t);
                let first = toks.next().ok_or("empty sum or product")?;
                let mut e = toks.fold(first, |acc, t| {
                    if is_add {
                        quote!(#acc + #t)
                    } else {
                        quote!(#acc * #t)
                    }
                });
                for v in sub_lits {
                    let l = Literal::f64_unsuffixed(v);
                    e = quote!(#e - #l);
                }
                if sign_flip {
                    e = if single { quote!(-#e) } else { quote!(-(#e)) };
                }
                (e, ty)
            }
            Op::Powi(b, e) => {
                let (bt, ty) = val(b)?;
                let e = *e;
                let x = match (e, ty) {
                    (1, _) => bt,
                    (-1, Ty::F) => quote!(1.0 / #bt),
                    (-1, Ty::S) => quote!(#bt.recip()),
                    (2, _) => quote!(#bt * #bt),
                    _ => {
                        let el = Literal::i32_unsuffixed(e as i32);
                        quote!(#bt.powi(#el))
                    }
                };
                (x, ty)
            }
            Op::Powf(b, e) => {
                let (bt, ty) = val(b)?;
                let ev = match e {
                    Slot::Lit(v) => *v,
                    _ => return Err("a non-constant exponent of a state-dependent base".into()),
                };
                let x = if ev == 0.5 {
                    quote!(#bt.sqrt())
                } else if ev == -0.5 {
                    if ty == Ty::F {
                        quote!(1.0 / #bt.sqrt())
                    } else {
                        quote!(#bt.sqrt().recip())
                    }
                } else {
                    let l = lit(ev);
                    quote!(#bt.powf(#l))
                };
                (x, ty)
            }
            Op::Call(f, x) => {
                if let Slot::Lit(v) = x {
                    let c = match f {
                        Func::Sin => v.sin(),
                        Func::Cos => v.cos(),
                        Func::Exp => v.exp(),
                        Func::Log => v.ln(),
                        Func::Sqrt => v.sqrt(),
                    };
                    (lit(c), Ty::F)
                } else {
                    let (xt, ty) = val(x)?;
                    let m = ident(match f {
                        Func::Sin => "sin",
                        Func::Cos => "cos",
                        Func::Exp => "exp",
                        Func::Log => "ln",
                        Func::Sqrt => "sqrt",
                    });
                    (quote!(#xt.#m()), ty)
                }
            }
            Op::Assign(Slot::Lit(v)) => {
                (Literal::f64_unsuffixed(*v).into_token_stream_lit(*v), Ty::F)
            }
            Op::Assign(x) => val(x)?,
        })
    }
}

fn key(i: Input) -> (u8, usize) {
    match i {
        Input::Coord(c) => (0, c),
        Input::Vel(c) => (1, c),
        _ => unreachable!(),
    }
}

fn slots(op: &Op) -> Vec<Slot> {
    match op {
        Op::Add(v) | Op::Mul(v) => v.clone(),
        Op::Powi(b, _) => vec![*b],
        Op::Powf(b, e) => vec![*b, *e],
        Op::Call(_, x) => vec![*x],
        Op::Assign(x) => vec![*x],
    }
}

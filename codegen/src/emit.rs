//! Rust emission: compiled programs and model metadata become a formatted Rust module.
//!
//! Generated functions are generic over `gaitlab_runtime::Scalar`, take parameters as the
//! bound struct and state as slices, and do not allocate. Parameter-only subexpressions are
//! computed in `f64`; the emitter orders mixed operands so that only `S op f64` is needed.

use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::{format_ident, quote};
use symbolica::atom::Atom;

use crate::CodegenError;
use crate::derive::{Equations, PointEq};
use crate::expr::Expr;
use crate::resolve::{Action, Direction, ImpactLaw, Model};
use crate::symbolic::{Bridge, Func, Input, Op, Program, Slot};

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Ty {
    F,
    S,
}

fn ident(s: &str) -> Ident {
    Ident::new(s, Span::call_site())
}

fn lit(v: f64) -> TokenStream {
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

struct Ctx<'a> {
    m: &'a Model,
    /// Parameter-only subexpressions moved into the bound parameter struct: they are computed
    /// once per parameter set instead of at every evaluation.
    hoisted: std::cell::RefCell<Vec<(Ident, TokenStream)>>,
    programs: std::cell::Cell<usize>,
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
    fn program(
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
        let mut temps: std::collections::HashMap<(bool, usize), (TokenStream, Ty)> =
            Default::default();
        let val = |s: &Slot,
                   temps: &std::collections::HashMap<(bool, usize), (TokenStream, Ty)>|
         -> Result<(TokenStream, Ty), String> {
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
            let (expr, ty) = match &ins.op {
                Op::Add(xs) | Op::Mul(xs) => {
                    let is_add = matches!(ins.op, Op::Add(_));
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
                    let vals: Vec<(TokenStream, Ty)> = rest
                        .iter()
                        .map(|x| val(x, &temps))
                        .collect::<Result<_, _>>()?;
                    let (mut s, f): (Vec<_>, Vec<_>) =
                        vals.into_iter().partition(|(_, t)| *t == Ty::S);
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
                    let (bt, ty) = val(b, &temps)?;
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
                    let (bt, ty) = val(b, &temps)?;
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
                        let (xt, ty) = val(x, &temps)?;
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
                Op::Assign(x) => val(x, &temps)?,
            };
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
}

/// `type S = f64;` if an f64-only body still names `S` (state bindings).
fn s_alias(body: &TokenStream) -> TokenStream {
    if body.to_string().contains(": S =") {
        quote!(
            type S = f64;
        )
    } else {
        TokenStream::new()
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

trait LitTs {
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

trait IntoTs {
    fn into_token_stream(self) -> TokenStream;
}
impl IntoTs for Ident {
    fn into_token_stream(self) -> TokenStream {
        quote!(#self)
    }
}

fn as_s((t, ty): &(TokenStream, Ty)) -> TokenStream {
    match ty {
        Ty::S => t.clone(),
        Ty::F => quote!(S::cst(#t)),
    }
}
fn as_f((t, ty): &(TokenStream, Ty)) -> TokenStream {
    match ty {
        Ty::S => quote!(#t.re()),
        Ty::F => t.clone(),
    }
}

/// An f64 expression over constants (derived parameters, checks): `name(s)` maps a symbol.
/// Parenthesises by precedence only where needed.
fn const_expr(e: &Expr, name: &dyn Fn(&str) -> TokenStream) -> TokenStream {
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

fn camel(s: &str) -> String {
    s.split('_')
        .filter(|p| !p.is_empty())
        .map(|p| {
            let mut c = p.chars();
            c.next()
                .map(|f| f.to_ascii_uppercase().to_string() + c.as_str())
                .unwrap_or_default()
        })
        .collect()
}

fn strs(v: &[String]) -> TokenStream {
    quote!(&[#(#v),*])
}

fn usizes(v: &[usize]) -> TokenStream {
    let v = v.iter().map(|x| Literal::usize_unsuffixed(*x));
    quote!(&[#(#v),*])
}

fn f64s(v: &[f64]) -> TokenStream {
    let v = v.iter().map(|x| lit(*x));
    quote!(&[#(#v),*])
}

pub struct Emitted {
    pub rust: String,
}

/// Emits the generated module for a model.
pub fn emit(
    m: &Model,
    eq: &Equations,
    br: &Bridge,
    source_name: &str,
) -> Result<Emitted, CodegenError> {
    let ctx = Ctx {
        m,
        hoisted: Default::default(),
        programs: Default::default(),
    };
    let n = m.nq();
    let err = |what: &str, e: String| CodegenError::Derivation {
        spec: m.name.clone(),
        what: what.to_string(),
        message: e,
    };
    let compile = |what: &str,
                   atoms: &[Atom]|
     -> Result<(TokenStream, Vec<(TokenStream, Ty)>), CodegenError> {
        let p = br.compile(atoms).map_err(|e| err(what, e))?;
        ctx.program(&p, true).map_err(|e| err(what, e))
    };
    // Parameter-only functions are evaluated rarely: nothing to hoist.
    let compile_f = |what: &str,
                     atoms: &[Atom]|
     -> Result<(TokenStream, Vec<(TokenStream, Ty)>), CodegenError> {
        let p = br.compile(atoms).map_err(|e| err(what, e))?;
        ctx.program(&p, false).map_err(|e| err(what, e))
    };
    // Writes outputs into `out[..]` (as S).
    let write = |outs: &[(TokenStream, Ty)], idx: &dyn Fn(usize) -> Vec<usize>| -> TokenStream {
        let mut t = TokenStream::new();
        for (i, o) in outs.iter().enumerate() {
            let v = as_s(o);
            for k in idx(i) {
                let k = Literal::usize_unsuffixed(k);
                t.extend(quote!(out[#k] = #v;));
            }
        }
        t
    };
    let mut fns = TokenStream::new();

    // Mass matrix: upper triangle, mirrored.
    let mut upper = Vec::new();
    let mut upper_idx = Vec::new();
    for i in 0..n {
        for j in i..n {
            upper.push(eq.mass[i][j].clone());
            upper_idx.push((i, j));
        }
    }
    let (body, outs) = compile("M", &upper)?;
    let w = write(&outs, &|k| {
        let (i, j) = upper_idx[k];
        if i == j {
            vec![i * n + j]
        } else {
            vec![i * n + j, j * n + i]
        }
    });
    let nq_lit = Literal::usize_unsuffixed(n);
    fns.extend(quote! {
        /// Mass matrix M(q), row-major `nq × nq` (thesis 3.17).
        pub fn mass_matrix<S: Scalar>(b: &Bound, q: &[S], out: &mut [S]) {
            debug_assert!(q.len() == #nq_lit && out.len() == #nq_lit * #nq_lit);
            #body
            #w
        }
    });

    let flat: Vec<Atom> = eq.coriolis.iter().flatten().cloned().collect();
    let (body, outs) = compile("N", &flat)?;
    let w = write(&outs, &|k| vec![k]);
    fns.extend(quote! {
        /// Coriolis/centrifugal matrix N(q, q̇) in Christoffel form, row-major; Ṁ − 2N is
        /// skew-symmetric and N q̇ equals the product of thesis 3.22.
        pub fn coriolis_matrix<S: Scalar>(b: &Bound, q: &[S], qd: &[S], out: &mut [S]) {
            #body
            #w
        }
    });

    let (body, outs) = compile("V'", &eq.grad_v)?;
    let w = write(&outs, &|k| vec![k]);
    fns.extend(quote! {
        /// Gradient of the potential energy V′(q) (thesis 3.21).
        pub fn potential_gradient<S: Scalar>(b: &Bound, q: &[S], out: &mut [S]) {
            #body
            #w
        }
    });

    let (body, outs) = compile("K", std::slice::from_ref(&eq.kinetic))?;
    let v = as_s(&outs[0]);
    fns.extend(quote! {
        /// Kinetic energy ½ q̇ᵀ M(q) q̇ (thesis 3.15).
        pub fn kinetic_energy<S: Scalar>(b: &Bound, q: &[S], qd: &[S]) -> S {
            #body
            #v
        }
    });
    let (body, outs) = compile("V", std::slice::from_ref(&eq.potential))?;
    let v = as_s(&outs[0]);
    fns.extend(quote! {
        /// Potential energy V(q): gravity (height along the true vertical) plus potentials.
        pub fn potential_energy<S: Scalar>(b: &Bound, q: &[S]) -> S {
            #body
            #v
        }
    });

    // Modes.
    let mut mode_arms = TokenStream::new();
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
        let (body, outs) = compile(&format!("mode {}", m.modes[mi].name), &atoms)?;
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
            "Mode `{}`: free coordinates {:?}; writes the free-free block of M and the free part of N q̇ + V′ (locked velocities zero).",
            m.modes[mi].name,
            me.free
                .iter()
                .map(|&i| m.coords[i].name.as_str())
                .collect::<Vec<_>>()
        );
        fns.extend(quote! {
            #[doc = #doc]
            pub fn #fname<S: Scalar>(b: &Bound, q: &[S], qd: &[S], m_out: &mut [S], h_out: &mut [S]) {
                #body
                #w
            }
        });
        let mil = Literal::usize_unsuffixed(mi);
        mode_arms.extend(quote!(#mil => #fname(b, q, qd, m_out, h_out),));
    }

    // Constraints.
    let mut c_val = TokenStream::new();
    let mut c_jac = TokenStream::new();
    let mut c_bias = TokenStream::new();
    for (ci, ce) in eq.constraints.iter().enumerate() {
        let name = &m.constraints[ci].name;
        let cil = Literal::usize_unsuffixed(ci);
        let (body, outs) = compile(&format!("constraint {name}"), &ce.value)?;
        let w = write(&outs, &|k| vec![k]);
        let f = format_ident!("constraint_{}", name);
        fns.extend(quote! {
            pub fn #f<S: Scalar>(b: &Bound, q: &[S], out: &mut [S]) { #body #w }
        });
        c_val.extend(quote!(#cil => #f(b, q, out),));
        let jac: Vec<Atom> = ce.jac.iter().flatten().cloned().collect();
        let (body, outs) = compile(&format!("constraint {name} Jacobian"), &jac)?;
        let w = write(&outs, &|k| vec![k]);
        let f = format_ident!("constraint_{}_jacobian", name);
        fns.extend(quote! {
            pub fn #f<S: Scalar>(b: &Bound, q: &[S], out: &mut [S]) { #body #w }
        });
        c_jac.extend(quote!(#cil => #f(b, q, out),));
        let (body, outs) = compile(&format!("constraint {name} bias"), &ce.bias)?;
        let w = write(&outs, &|k| vec![k]);
        let f = format_ident!("constraint_{}_bias", name);
        fns.extend(quote! {
            pub fn #f<S: Scalar>(b: &Bound, q: &[S], qd: &[S], out: &mut [S]) { #body #w }
        });
        c_bias.extend(quote!(#cil => #f(b, q, qd, out),));
    }

    // Guards and conditions.
    let mut g_arms = TokenStream::new();
    for (gi, ga) in eq.guards.iter().enumerate() {
        let (body, outs) = compile("guard", std::slice::from_ref(ga))?;
        let v = as_s(&outs[0]);
        let f = format_ident!("guard_{}", gi);
        fns.extend(quote! { fn #f<S: Scalar>(b: &Bound, q: &[S], qd: &[S]) -> S { #body #v } });
        let l = Literal::usize_unsuffixed(gi);
        g_arms.extend(quote!(#l => #f(b, q, qd),));
    }
    let mut cond_arms = TokenStream::new();
    for (ci, ca) in eq.conditions.iter().enumerate() {
        let (body, outs) = compile("condition", std::slice::from_ref(ca))?;
        let v = as_f(&outs[0]);
        let f = format_ident!("condition_{}", ci);
        let alias = s_alias(&body);
        fns.extend(quote! { fn #f(b: &Bound, q: &[f64], qd: &[f64]) -> f64 { #alias #body #v } });
        let l = Literal::usize_unsuffixed(ci);
        cond_arms.extend(quote!(#l => #f(b, q, qd),));
    }

    // Resets.
    let mut set_arms = TokenStream::new();
    let mut map_arms = TokenStream::new();
    let mut mapj_arms = TokenStream::new();
    for (ri, re) in eq.resets.iter().enumerate() {
        let l = Literal::usize_unsuffixed(ri);
        for (which, v, arms) in [
            ("set", &re.set, &mut set_arms),
            ("map", &re.map, &mut map_arms),
            ("map_jacobian", &re.map_jac, &mut mapj_arms),
        ] {
            if let Some(atoms) = v {
                let (body, outs) = compile(&format!("reset {} {which}", m.resets[ri].name), atoms)?;
                let w = write(&outs, &|k| vec![k]);
                let f = format_ident!("reset_{}_{}", m.resets[ri].name, which);
                fns.extend(
                    quote! { pub fn #f<S: Scalar>(b: &Bound, q: &[S], out: &mut [S]) { #body #w } },
                );
                arms.extend(quote!(#l => #f(b, q, out),));
            }
        }
    }

    // Points and COM.
    let mut p_val = TokenStream::new();
    let mut p_jac = TokenStream::new();
    let mut p_bias = TokenStream::new();
    let point_fns = |name: &str,
                     pe: &PointEq,
                     fns: &mut TokenStream|
     -> Result<(Ident, Ident, Ident), CodegenError> {
        let (body, outs) = compile(&format!("point {name}"), &pe.value)?;
        let w = write(&outs, &|k| vec![k]);
        let f1 = format_ident!("point_{}", name);
        fns.extend(
            quote! { pub fn #f1<S: Scalar>(b: &Bound, q: &[S], out: &mut [S; 2]) { #body #w } },
        );
        let jac: Vec<Atom> = pe.jac.iter().flatten().cloned().collect();
        let (body, outs) = compile(&format!("point {name} Jacobian"), &jac)?;
        let w = write(&outs, &|k| vec![k]);
        let f2 = format_ident!("point_{}_jacobian", name);
        fns.extend(
            quote! { pub fn #f2<S: Scalar>(b: &Bound, q: &[S], out: &mut [S]) { #body #w } },
        );
        let (body, outs) = compile(&format!("point {name} bias"), &pe.bias)?;
        let w = write(&outs, &|k| vec![k]);
        let f3 = format_ident!("point_{}_bias", name);
        fns.extend(quote! { pub fn #f3<S: Scalar>(b: &Bound, q: &[S], qd: &[S], out: &mut [S; 2]) { #body #w } });
        Ok((f1, f2, f3))
    };
    for (pi, pe) in eq.points.iter().enumerate() {
        let (f1, f2, f3) = point_fns(&m.points[pi].name, pe, &mut fns)?;
        let l = Literal::usize_unsuffixed(pi);
        p_val.extend(quote!(#l => #f1(b, q, out),));
        p_jac.extend(quote!(#l => #f2(b, q, out),));
        p_bias.extend(quote!(#l => #f3(b, q, qd, out),));
    }
    let (com1, com2, com3) = point_fns("com", &eq.com, &mut fns)?;

    let mut s_arms = TokenStream::new();
    for (si, sa) in eq.scalars.iter().enumerate() {
        let (body, outs) = compile(
            &format!("scalar {}", m.scalars[si].name),
            std::slice::from_ref(sa),
        )?;
        let v = as_s(&outs[0]);
        let f = format_ident!("scalar_{}", m.scalars[si].name);
        fns.extend(quote! { pub fn #f<S: Scalar>(b: &Bound, q: &[S], qd: &[S]) -> S { #body #v } });
        let l = Literal::usize_unsuffixed(si);
        s_arms.extend(quote!(#l => #f(b, q, qd),));
    }

    // Parameter-only functions: masses, total mass, gravity, checks.
    let cfun =
        |what: &str, atoms: &[Atom]| -> Result<(TokenStream, Vec<TokenStream>), CodegenError> {
            let (body, outs) = compile_f(what, atoms)?;
            Ok((body, outs.iter().map(as_f).collect()))
        };
    let (mbody, mouts) = cfun("masses", &eq.masses)?;
    let midx = (0..mouts.len()).map(Literal::usize_unsuffixed);
    let (tbody, touts) = cfun("total mass", std::slice::from_ref(&eq.total_mass))?;
    let tout = &touts[0];
    let (gbody, gouts) = cfun("gravity", &eq.gravity)?;
    let (g0, g1) = (&gouts[0], &gouts[1]);
    let (malias, talias, galias) = (s_alias(&mbody), s_alias(&tbody), s_alias(&gbody));
    let mut check_arms = TokenStream::new();
    for (ci, ca) in eq.checks.iter().enumerate() {
        let (body, outs) = cfun("check", std::slice::from_ref(ca))?;
        let v = &outs[0];
        let l = Literal::usize_unsuffixed(ci);
        let alias = s_alias(&body);
        check_arms.extend(quote!(#l => { let b = &Bound::new(params, LegAssignment::A_STANCE); #alias #body #v },));
    }

    // The bound parameter struct.
    let fields: Vec<Ident> = m.consts.iter().map(|c| ident(c)).collect();
    let mut bind = TokenStream::new();
    for (i, p) in m.params.iter().enumerate() {
        let f = ident(&p.name);
        let l = Literal::usize_unsuffixed(i);
        bind.extend(quote!(let #f = p[#l];));
    }
    if let Some(legs) = &m.legs {
        for r in &m.role_params {
            let f = ident(&r.name);
            let a = ident(&format!("{}_{}", r.base, legs.names[r.role]));
            let bb = ident(&format!("{}_{}", r.base, legs.names[1 - r.role]));
            bind.extend(quote!(let #f = if legs.0 == 0 { #a } else { #bb };));
        }
    }
    for d in &m.derived {
        let f = ident(&d.name);
        let e = const_expr(&d.expr, &|s| ident(s).into_token_stream());
        bind.extend(quote!(let #f = #e;));
    }
    let field_docs: Vec<String> = m
        .consts
        .iter()
        .map(|c| {
            if let Some(p) = m.params.iter().find(|p| &p.name == c) {
                format!("{} [{}]", p.doc, p.unit)
            } else if let Some(r) = m.role_params.iter().find(|r| &r.name == c) {
                format!("`{}` of the leg in role {}", r.base, r.role + 1)
            } else if let Some(d) = m.derived.iter().find(|d| &d.name == c) {
                format!("{} = {} [{}]", d.doc, d.text, d.unit)
            } else {
                String::new()
            }
        })
        .collect();
    let np = Literal::usize_unsuffixed(m.params.len());
    let hoisted = ctx.hoisted.borrow().clone();
    let hfields: Vec<Ident> = hoisted.iter().map(|(f, _)| f.clone()).collect();
    let hexprs: Vec<TokenStream> = hoisted.iter().map(|(_, e)| e.clone()).collect();

    // Static metadata.
    let info = info_tokens(m);
    let model_ty = ident(&camel(&m.name));
    let model_doc = format!("{} (generated from `{}`).", m.title, source_name);
    let mod_name = ident(&m.name);
    let nqv = Literal::usize_unsuffixed(n);

    let tokens = quote! {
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

            /// Parameters bound to a leg assignment, with every derived parameter evaluated.
            #[derive(Clone, Debug, PartialEq)]
            pub struct Bound {
                #(#[doc = #field_docs] pub #fields: f64,)*
                #(#[doc(hidden)] pub #hfields: f64,)*
            }

            impl Bound {
                /// Binds raw parameters (in `INFO.parameters` order) to a leg assignment, and
                /// precomputes the parameter-only subexpressions of the equations (`k*` fields).
                pub fn new(p: &[f64], legs: LegAssignment) -> Bound {
                    assert_eq!(p.len(), NP, "expected {} parameter values", NP);
                    #bind
                    let mut b = Bound { #(#fields,)* #(#hfields: 0.0,)* };
                    #(b.#hfields = #hexprs;)*
                    b
                }
            }

            #fns

            /// The generated model.
            #[derive(Clone, Copy, Debug, Default)]
            pub struct #model_ty;

            impl Model for #model_ty {
                type Bound = Bound;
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
                fn mass_matrix<S: Scalar>(&self, b: &Bound, q: &[S], out: &mut [S]) { mass_matrix(b, q, out) }
                fn coriolis_matrix<S: Scalar>(&self, b: &Bound, q: &[S], qd: &[S], out: &mut [S]) { coriolis_matrix(b, q, qd, out) }
                fn potential_gradient<S: Scalar>(&self, b: &Bound, q: &[S], out: &mut [S]) { potential_gradient(b, q, out) }
                fn kinetic_energy<S: Scalar>(&self, b: &Bound, q: &[S], qd: &[S]) -> S { kinetic_energy(b, q, qd) }
                fn potential_energy<S: Scalar>(&self, b: &Bound, q: &[S]) -> S { potential_energy(b, q) }
                fn mode_dynamics<S: Scalar>(&self, mode: usize, b: &Bound, q: &[S], qd: &[S], m_out: &mut [S], h_out: &mut [S]) {
                    match mode { #mode_arms _ => panic!("no mode {}", mode) }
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
                fn guard<S: Scalar>(&self, g: usize, b: &Bound, q: &[S], qd: &[S]) -> S {
                    match g { #g_arms _ => panic!("no guard {}", g) }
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
    };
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
         // derivation; regenerate with `GAITLAB_BLESS=1 cargo test --test bootstrap`.\n\n",
        crate::GENERATOR_VERSION,
        source_name,
        m.spec_hash
    );
    Ok(Emitted {
        rust: header + body.as_str(),
    })
}

fn info_tokens(m: &Model) -> TokenStream {
    let params = m.params.iter().map(|p| {
        let (name, unit, doc) = (&p.name, &p.unit, &p.doc);
        let d = lit(p.default);
        let line = p.line as u32;
        let leg = match &p.leg {
            Some((b, i)) => {
                let i = Literal::usize_unsuffixed(*i);
                quote!(Some((#b, #i)))
            }
            None => quote!(None),
        };
        quote!(ParamInfo { name: #name, default: #d, unit: #unit, doc: #doc, leg: #leg, line: #line })
    });
    let derived = m.derived.iter().map(|d| {
        let (name, unit, doc, e) = (&d.name, &d.unit, &d.doc, &d.text);
        quote!(DerivedInfo { name: #name, unit: #unit, doc: #doc, expr: #e })
    });
    let legs = match &m.legs {
        Some(l) => {
            let (a, b) = (&l.names[0], &l.names[1]);
            let (r1, r2) = (&l.roles[0], &l.roles[1]);
            let per = strs(&l.per_leg);
            quote!(Some(LegsInfo { names: [#a, #b], roles: [#r1, #r2], per_leg: #per }))
        }
        None => quote!(None),
    };
    let coords = m.coords.iter().map(|c| {
        let (name, unit, doc) = (&c.name, &c.unit, &c.doc);
        quote!(CoordInfo { name: #name, unit: #unit, doc: #doc })
    });
    let mut gidx = 0usize;
    let mut cidx = 0usize;
    let n = m.nq();
    let modes: Vec<TokenStream> = m
        .modes
        .iter()
        .map(|md| {
            let guards: Vec<TokenStream> = md
                .guards
                .iter()
                .map(|g| {
                    let f = Literal::usize_unsuffixed(gidx);
                    gidx += 1;
                    let conds: Vec<usize> = (cidx..cidx + g.conditions.len()).collect();
                    cidx += g.conditions.len();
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
                })
                .collect();
            let name = &md.name;
            let locked = usizes(&md.locked);
            let free = usizes(&md.free(n));
            let cons = usizes(&md.constraints);
            quote!(ModeInfo { name: #name, locked: #locked, free: #free, constraints: #cons, guards: &[#(#guards),*] })
        })
        .collect();
    let resets = m.resets.iter().map(|r| {
        let name = &r.name;
        let set = usizes(&r.set_coords);
        let law = match &r.law {
            ImpactLaw::None => quote!(ImpactLaw::None),
            ImpactLaw::Plastic => quote!(ImpactLaw::Plastic),
            ImpactLaw::EnergyConserving { push_off } => {
                let p = Literal::usize_unsuffixed(*push_off);
                quote!(ImpactLaw::EnergyConserving { push_off: #p })
            }
        };
        let contact = usizes(&r.contact);
        let swap = r.swap_legs;
        let has_map = r.map.is_some();
        quote!(ResetInfo { name: #name, set: #set, law: #law, contact: #contact, swap_legs: #swap, has_map: #has_map })
    });
    let mut off = 0usize;
    let constraints: Vec<TokenStream> = m
        .constraints
        .iter()
        .map(|c| {
            let name = &c.name;
            let rows = Literal::usize_unsuffixed(c.equations.len());
            let o = Literal::usize_unsuffixed(off);
            off += c.equations.len();
            quote!(ConstraintInfo { name: #name, rows: #rows, offset: #o })
        })
        .collect();
    let points = m.points.iter().map(|p| {
        let (name, doc) = (&p.name, &p.doc);
        quote!(PointInfo { name: #name, doc: #doc })
    });
    let scalars = m.scalars.iter().map(|s| {
        let (name, unit, doc) = (&s.name, &s.unit, &s.doc);
        quote!(ScalarInfo { name: #name, unit: #unit, doc: #doc })
    });
    let checks = m.checks.iter().map(|c| {
        let (text, msg) = (&c.text, &c.message);
        let ps = strs(&c.params);
        let line = c.line as u32;
        quote!(CheckInfo { text: #text, message: #msg, params: #ps, line: #line })
    });
    let (gait, gq, gqd) = match &m.gait {
        Some(g) => {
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
        None => (quote!(None), quote!(&[]), quote!(&[])),
    };
    let bodies: Vec<String> = m.bodies.iter().map(|b| b.name.clone()).collect();
    let bodies = strs(&bodies);
    let (name, title) = (&m.name, &m.title);
    let file = format!("specs/{}.toml", m.name);
    let hash = Literal::u64_unsuffixed(m.spec_hash);
    let generator = crate::GENERATOR_VERSION;
    quote! {
        /// Static description of the model.
        pub static INFO: ModelInfo = ModelInfo {
            name: #name,
            title: #title,
            spec_file: #file,
            spec_hash: #hash,
            generator: #generator,
            parameters: &[#(#params),*],
            derived: &[#(#derived),*],
            legs: #legs,
            coordinates: &[#(#coords),*],
            modes: &[#(#modes),*],
            resets: &[#(#resets),*],
            constraints: &[#(#constraints),*],
            points: &[#(#points),*],
            scalars: &[#(#scalars),*],
            checks: &[#(#checks),*],
            gait: #gait,
            guess_q: #gq,
            guess_qd: #gqd,
            bodies: #bodies,
        };
    }
}

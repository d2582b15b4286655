//! The bridge to symbolica: resolved expressions become atoms, are differentiated and
//! simplified, and come back either as an optimised instruction stream (for Rust emission) or
//! as expressions (for the equations document).
//!
//! Only documented public API of symbolica is used: atom construction, `derivative`, `expand`,
//! pattern `replace`, atom views, and `evaluator_multiple(..).export_instructions()` (its
//! common-subexpression elimination and Horner schemes).

use std::collections::HashMap;

use symbolica::atom::{Atom, AtomCore, AtomView, FunctionBuilder, Symbol};
use symbolica::coefficient::CoefficientView;
use symbolica::evaluate::{Instruction, Slot as SSlot};
use symbolica::{parse, symbol};

use crate::eliminate::{self, Rewrite};
use crate::expr::{Expr, Rational};
use crate::resolve::{Model, SymKind};

/// An input of generated code.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Input {
    Coord(usize),
    Vel(usize),
    /// Index into [`Model::consts`].
    Const(usize),
    Pi,
}

/// A value slot of a compiled program.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Slot {
    Input(Input),
    Lit(f64),
    Temp(usize),
    Out(usize),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Func {
    Sin,
    Cos,
    Exp,
    Log,
    Sqrt,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Op {
    Add(Vec<Slot>),
    Mul(Vec<Slot>),
    Powi(Slot, i64),
    Powf(Slot, Slot),
    Call(Func, Slot),
    Assign(Slot),
}

/// One straight-line instruction `dst = op`.
#[derive(Clone, Debug, PartialEq)]
pub struct Instr {
    pub dst: Slot,
    pub op: Op,
}

/// A straight-line program computing `n_out` outputs from the inputs.
#[derive(Clone, Debug, Default)]
pub struct Program {
    pub instrs: Vec<Instr>,
    pub n_out: usize,
}

pub struct Bridge {
    coords: Vec<Symbol>,
    vels: Vec<Symbol>,
    consts: Vec<Symbol>,
    pi: Symbol,
    by_symbol: HashMap<Symbol, Input>,
    names: HashMap<String, Input>,
    model_consts: Vec<String>,
    coord_names: Vec<String>,
    /// Constants written as other expressions ([`eliminate`]).
    rewrites: Vec<Rewrite>,
    /// The spec's symbolica namespace (`gaitlab_NAME`), of every symbol made for it.
    namespace: String,
}

impl Bridge {
    /// The bridge of a model, with the rewrites of linear derived parameters that make its
    /// structure smaller ([`eliminate::choose`]).
    pub fn new(m: &Model) -> Bridge {
        Bridge::with_rewrites(m, eliminate::choose(m))
    }

    /// The bridge writing each `rewrites[k].symbol` as its replacement.
    pub fn with_rewrites(m: &Model, rewrites: Vec<Rewrite>) -> Bridge {
        // One symbolica namespace per spec: symbolica orders the terms it prints by the order in
        // which symbols were first created, so sharing symbols between specs would make one
        // spec's generated code depend on which specs were derived before it in the process.
        let ns: String = m
            .name
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect();
        let namespace = format!("gaitlab_{ns}");
        let mk = |n: &str| symbol!(format!("{namespace}::{n}"));
        let coords: Vec<Symbol> = m.coords.iter().map(|c| mk(&c.name)).collect();
        let vels: Vec<Symbol> = (0..m.nq()).map(|i| mk(&m.vel_name(i))).collect();
        let consts: Vec<Symbol> = m.consts.iter().map(|c| mk(c)).collect();
        let pi = mk("pi");
        let mut by_symbol = HashMap::new();
        let mut names = HashMap::new();
        for (i, s) in coords.iter().enumerate() {
            by_symbol.insert(*s, Input::Coord(i));
            names.insert(m.coords[i].name.clone(), Input::Coord(i));
        }
        for (i, s) in vels.iter().enumerate() {
            by_symbol.insert(*s, Input::Vel(i));
            names.insert(m.vel_name(i), Input::Vel(i));
        }
        for (i, s) in consts.iter().enumerate() {
            by_symbol.insert(*s, Input::Const(i));
            names.insert(m.consts[i].clone(), Input::Const(i));
        }
        by_symbol.insert(pi, Input::Pi);
        names.insert("pi".into(), Input::Pi);
        debug_assert!(m.symbols.iter().all(|(n, k)| match k {
            SymKind::Const | SymKind::Coord(_) | SymKind::Vel(_) => names.contains_key(n),
        }));
        Bridge {
            coords,
            vels,
            consts,
            pi,
            by_symbol,
            names,
            model_consts: m.consts.clone(),
            coord_names: m.coords.iter().map(|c| c.name.clone()).collect(),
            rewrites,
            namespace,
        }
    }

    /// A helper symbol of this spec (namespace `gaitlab_NAME_aux`, apart from the spec's own
    /// names). Helper symbols that appear in printed output must be made here: symbolica
    /// orders printed terms by the order in which symbols were first created, so a helper
    /// shared between specs would make one spec's document depend on which specs were derived
    /// before it in the process (an incremental build and a fresh one would then differ).
    pub fn aux_symbol(&self, name: &str) -> Symbol {
        symbol!(format!("{}_aux::{name}", self.namespace))
    }

    /// The constants this bridge writes as other expressions.
    pub fn rewrites(&self) -> &[Rewrite] {
        &self.rewrites
    }

    /// The symbol of a coordinate, velocity, constant or `pi` by name.
    pub fn symbol_of(&self, name: &str) -> Option<Symbol> {
        self.names.get(name).map(|_| self.symbol(name))
    }

    pub fn coord(&self, i: usize) -> Symbol {
        self.coords[i]
    }
    pub fn vel(&self, i: usize) -> Symbol {
        self.vels[i]
    }
    pub fn vel_atom(&self, i: usize) -> Atom {
        Atom::var(self.vels[i])
    }

    /// Converts a resolved expression into an atom (`sin`/`cos` of a sum stay harmonics of the
    /// sum: [`Bridge::trig`]).
    pub fn atom(&self, e: &Expr) -> Atom {
        match e {
            Expr::Num(r) => Atom::num((r.num, r.den)),
            Expr::Sym { name, .. } => match self.rewrites.iter().find(|r| &r.symbol == name) {
                Some(e) => self.atom(&e.replacement),
                None => Atom::var(self.symbol(name)),
            },
            Expr::Neg(a) => -self.atom(a),
            Expr::Add(a, b) => self.atom(a) + self.atom(b),
            Expr::Sub(a, b) => self.atom(a) - self.atom(b),
            Expr::Mul(a, b) => self.atom(a) * self.atom(b),
            Expr::Div(a, b) => self.atom(a) / self.atom(b),
            Expr::Pow(a, b) => self.atom(a).pow(self.atom(b)),
            Expr::Call { name, args, .. } => {
                let x = &args[0];
                match name.as_str() {
                    "sin" | "cos" => self.trig(name == "sin", x),
                    "tan" => self.trig(true, x) / self.trig(false, x),
                    "exp" => fun(Symbol::EXP, self.atom(x)),
                    "log" => fun(Symbol::LOG, self.atom(x)),
                    "sqrt" => self.atom(x).pow(Atom::num((1, 2))),
                    other => {
                        unreachable!("resolution leaves only built-in functions, found `{other}`")
                    }
                }
            }
        }
    }

    fn symbol(&self, name: &str) -> Symbol {
        match self.names.get(name) {
            Some(Input::Coord(i)) => self.coords[*i],
            Some(Input::Vel(i)) => self.vels[*i],
            Some(Input::Const(i)) => self.consts[*i],
            Some(Input::Pi) => self.pi,
            None => unreachable!("unresolved symbol `{name}`"),
        }
    }

    /// sin/cos of `x`, its argument in symbolica's normal form: the harmonic of a linear
    /// angle combination stays one function, `cos(θ₁ + θ₂ + θ₃)`, and terms that cancel are
    /// gone (a frame's absolute angle `φ₁ + (φ₂ − φ₁)` in absolute link angles is `φ₂`). The
    /// simplifier's Fourier form works with such harmonics directly (product to sum), and the
    /// code forms write them out in single-angle sines and cosines ([`crate::simplify::code`]).
    ///
    /// Until 2026-12-21 the bridge expanded every sum here by the addition theorems, term by
    /// term: 2ᵏ⁻¹ products for an angle of k terms, before anything could combine them. A
    /// 6-link walker in relative angles had 15 257 expanded terms in N and derived in 100 s, in
    /// absolute angles its swing contact's J̇ q̇ had 4.5 million characters (170 s); now 14 s
    /// and 1.2 s (the n-link benchmark, both in one process). Every bundled model's generated
    /// code and document stayed byte for byte the same (docs/performance.md, "Cost as the
    /// model grows").
    fn trig(&self, is_sin: bool, x: &Expr) -> Atom {
        // The signed terms of the sum added up, so that `−(θ₁ + θ₂)` is the linear combination
        // `−θ₁ − θ₂` the simplifier recognises as an angle (a product of −1 and a sum would be
        // an opaque argument); the terms themselves as written (`2 (θ₁ + θ₂)` stays a product,
        // as before, so that the bundled models' code is unchanged).
        let mut terms = Vec::new();
        split_sum(x, false, &mut terms);
        let arg = terms.iter().fold(Atom::num(0), |sum, (negative, t)| {
            if *negative {
                sum - self.atom(t)
            } else {
                sum + self.atom(t)
            }
        });
        if arg.is_zero() {
            return Atom::num(if is_sin { 0 } else { 1 });
        }
        fun(if is_sin { Symbol::SIN } else { Symbol::COS }, arg)
    }

    /// ∂a/∂q_i.
    pub fn d(&self, a: &Atom, i: usize) -> Atom {
        a.derivative(self.coords[i])
    }
    /// ∂a/∂q̇_i.
    pub fn dv(&self, a: &Atom, i: usize) -> Atom {
        a.derivative(self.vels[i])
    }

    /// Time derivative along the motion of an expression of q only: Σ_k ∂a/∂q_k q̇_k.
    pub fn dt(&self, a: &Atom) -> Atom {
        let mut s = Atom::new();
        for k in 0..self.coords.len() {
            let dk = self.d(a, k);
            if !dk.is_zero() {
                s = s + dk * self.vel_atom(k);
            }
        }
        s
    }

    /// Expands and applies cos(x)^n → cos(x)^(n−2)(1 − sin(x)^2) until no power of a cosine
    /// above one is left: a canonical form in which sin² + cos² = 1 is recognised. This is a
    /// targeted rewrite, not a general simplification.
    pub fn reduce(&self, a: &Atom) -> Atom {
        let pattern = parse!("cos(x_)^n_");
        let rhs = parse!("cos(x_)^(n_-2)*(1-sin(x_)^2)");
        let mut cur = a.expand();
        for _ in 0..64 {
            let next = cur
                .replace(pattern.clone())
                .when(symbol!("n_").filter(|n| n > 1))
                .with(rhs.clone())
                .expand();
            if next == cur {
                return cur;
            }
            cur = next;
        }
        cur
    }

    /// Substitutes zero for the given velocities.
    pub fn zero_vels(&self, a: &Atom, vels: &[usize]) -> Atom {
        let mut cur = a.clone();
        for &v in vels {
            cur = cur.replace(Atom::var(self.vels[v])).with(Atom::num(0));
        }
        cur
    }

    /// Compiles outputs into an optimised straight-line program.
    pub fn compile(&self, outputs: &[Atom]) -> Result<Program, String> {
        if outputs.is_empty() {
            return Ok(Program::default());
        }
        let mut inputs: Vec<Atom> = Vec::new();
        let mut kinds: Vec<Input> = Vec::new();
        for (i, s) in self.coords.iter().enumerate() {
            inputs.push(Atom::var(*s));
            kinds.push(Input::Coord(i));
        }
        for (i, s) in self.vels.iter().enumerate() {
            inputs.push(Atom::var(*s));
            kinds.push(Input::Vel(i));
        }
        for (i, s) in self.consts.iter().enumerate() {
            inputs.push(Atom::var(*s));
            kinds.push(Input::Const(i));
        }
        inputs.push(Atom::var(self.pi));
        kinds.push(Input::Pi);
        let ev = Atom::evaluator_multiple(outputs, &inputs)
            .cores(1)
            .build()
            .map_err(|e| format!("{e:?}"))?;
        let ex = ev.export_instructions();
        let lits: Vec<f64> = ex.constants.iter().map(|c| c.re.to_f64()).collect();
        let slot = |s: &SSlot| -> Slot {
            match s {
                SSlot::Param(i) => Slot::Input(kinds[*i]),
                SSlot::Const(i) => Slot::Lit(lits[*i]),
                SSlot::Temp(i) => Slot::Temp(*i),
                SSlot::Out(i) => Slot::Out(*i),
            }
        };
        let mut instrs = Vec::new();
        for ins in &ex.instructions {
            let (dst, op) = match ins {
                Instruction::Add(o, a, _) => (o, Op::Add(a.iter().map(slot).collect())),
                Instruction::Mul(o, a, _) => (o, Op::Mul(a.iter().map(slot).collect())),
                Instruction::Pow(o, b, e, _) => (o, Op::Powi(slot(b), *e)),
                Instruction::Powf(o, b, e, _) => (o, Op::Powf(slot(b), slot(e))),
                Instruction::Fun(o, f, _) => {
                    let (sym, _tags, args) = &**f;
                    let func = if *sym == Symbol::SIN {
                        Func::Sin
                    } else if *sym == Symbol::COS {
                        Func::Cos
                    } else if *sym == Symbol::EXP {
                        Func::Exp
                    } else if *sym == Symbol::LOG {
                        Func::Log
                    } else if *sym == Symbol::SQRT {
                        Func::Sqrt
                    } else {
                        return Err(format!(
                            "unsupported function `{}` in derived expression",
                            sym.get_name()
                        ));
                    };
                    if args.len() != 1 {
                        return Err(format!(
                            "function `{}` with {} arguments",
                            sym.get_name(),
                            args.len()
                        ));
                    }
                    (o, Op::Call(func, slot(&args[0])))
                }
                Instruction::Assign(o, v) => (o, Op::Assign(slot(v))),
                other => return Err(format!("unsupported evaluator instruction {other:?}")),
            };
            instrs.push(Instr { dst: slot(dst), op });
        }
        Ok(Program {
            instrs,
            n_out: ex.output_count,
        })
    }

    /// Converts an atom back into an expression (for printing).
    pub fn expr(&self, a: &Atom) -> Expr {
        self.view_expr(a.as_view())
    }

    fn view_expr(&self, v: AtomView) -> Expr {
        match v {
            AtomView::Num(n) => match n.get_coeff_view() {
                CoefficientView::Natural(num, den, _, _) => {
                    Expr::Num(Rational::new(num as i128, den as i128))
                }
                _ => Expr::Num(
                    Rational::parse_decimal(&format!("{}", v)).unwrap_or(Rational::int(0)),
                ),
            },
            AtomView::Var(s) => {
                let name = match self.by_symbol.get(&s.get_symbol()) {
                    Some(Input::Coord(i)) => self.coord_names[*i].clone(),
                    Some(Input::Vel(i)) => format!("{}_dot", self.coord_names[*i]),
                    Some(Input::Const(i)) => self.model_consts[*i].clone(),
                    Some(Input::Pi) => "pi".into(),
                    None => s.get_symbol().get_name().to_string(),
                };
                Expr::sym(&name)
            }
            AtomView::Fun(f) => {
                let sym = f.get_symbol();
                let name = if sym == Symbol::SIN {
                    "sin"
                } else if sym == Symbol::COS {
                    "cos"
                } else if sym == Symbol::EXP {
                    "exp"
                } else if sym == Symbol::LOG {
                    "log"
                } else if sym == Symbol::SQRT {
                    "sqrt"
                } else {
                    "unknown"
                };
                Expr::call(name, f.iter().map(|a| self.view_expr(a)).collect())
            }
            AtomView::Pow(p) => {
                let (b, e) = p.get_base_exp();
                Expr::pow(self.view_expr(b), self.view_expr(e))
            }
            AtomView::Mul(m) => {
                let mut it = m.iter();
                let first = self.view_expr(it.next().unwrap());
                it.fold(first, |acc, x| Expr::mul(acc, self.view_expr(x)))
            }
            AtomView::Add(a) => {
                let mut it = a.iter();
                let first = self.view_expr(it.next().unwrap());
                it.fold(first, |acc, x| Expr::add(acc, self.view_expr(x)))
            }
        }
    }
}

fn fun(s: Symbol, x: Atom) -> Atom {
    FunctionBuilder::new(s).add_arg(&x).finish()
}

/// Flattens a sum into signed terms.
fn split_sum(e: &Expr, neg: bool, out: &mut Vec<(bool, Expr)>) {
    match e {
        Expr::Add(a, b) => {
            split_sum(a, neg, out);
            split_sum(b, neg, out);
        }
        Expr::Sub(a, b) => {
            split_sum(a, neg, out);
            split_sum(b, !neg, out);
        }
        Expr::Neg(a) => split_sum(a, !neg, out),
        other => out.push((neg, other.clone())),
    }
}

//! The expression resolver: parses an expression and resolves every name in it against the
//! declarations so far, inlining definitions, user functions and foot shapes (docs/spec.md §3).

use std::collections::HashMap;

use crate::error::SpecError;
use crate::expr::{self, Cmp, Expr, MAX_DEPTH};
use crate::spec::Str;

use super::resolver::{Allow, Resolver};
use super::suggest::did_you_mean;
use super::{BUILTIN_FUNCTIONS, MAX_NODES, SymKind};

impl Resolver<'_> {
    /// Parses the expression in `s`, refusing strings longer than [`expr::MAX_EXPR_LEN`].
    pub(super) fn parse_expr(&self, s: &Str, key: &str) -> Result<Expr, SpecError> {
        expr::parse(s.get_ref())
            .map_err(|pe| self.err_at(self.value_pos(s.span().start, pe.offset), key, pe.message))
    }

    /// Parses and resolves the expression in `s`, with every check of [`Resolver::finish`].
    pub(super) fn expr(&self, s: &Str, key: &str, allow: Allow) -> Result<Expr, SpecError> {
        let e = self.expr_unchecked(s, key, allow)?;
        self.finish(e, s, key, &[])
    }

    /// Parses and resolves the expression in `s`, bounding its size but not evaluating it
    /// (for keys with checks of their own, such as masses).
    pub(super) fn expr_unchecked(
        &self,
        s: &Str,
        key: &str,
        allow: Allow,
    ) -> Result<Expr, SpecError> {
        let e = self.parse_expr(s, key)?;
        let mut budget = MAX_NODES;
        let e = self.resolve(&e, s, key, allow, &HashMap::new(), &mut budget)?;
        self.bounded(&e, self.content_start(s), key)?;
        Ok(e)
    }

    /// Parses and resolves a comparison; returns the condition (positive when it holds), the
    /// text, and the operator.
    pub(super) fn comparison(
        &self,
        s: &Str,
        key: &str,
        allow: Allow,
    ) -> Result<(Expr, String, Cmp), SpecError> {
        let (l, cmp, r) = expr::parse_comparison(s.get_ref()).map_err(|pe| {
            self.err_at(self.value_pos(s.span().start, pe.offset), key, pe.message)
        })?;
        let mut budget = MAX_NODES;
        let l = self.resolve(&l, s, key, allow, &HashMap::new(), &mut budget)?;
        let r = self.resolve(&r, s, key, allow, &HashMap::new(), &mut budget)?;
        // Positive when the comparison holds.
        let v = match cmp {
            Cmp::Lt | Cmp::Le => Expr::sub(r, l),
            Cmp::Gt | Cmp::Ge => Expr::sub(l, r),
        };
        let v = self.finish(v, s, key, &[])?;
        Ok((v, s.get_ref().clone(), cmp))
    }

    pub(super) fn resolve(
        &self,
        e: &Expr,
        src: &Str,
        key: &str,
        allow: Allow,
        locals: &HashMap<String, Expr>,
        budget: &mut usize,
    ) -> Result<Expr, SpecError> {
        let start = src.span().start;
        let pos = |off: usize| self.value_pos(start, off);
        let whole = self.content_start(src);
        let node = |budget: &mut usize| -> Result<(), SpecError> {
            *budget = budget
                .checked_sub(1)
                .ok_or_else(|| self.too_large(whole, key, ""))?;
            Ok(())
        };
        let rec = |x: &Expr, budget: &mut usize| {
            self.resolve(x, src, key, allow, locals, budget)
                .map(Box::new)
        };
        Ok(match e {
            Expr::Num(_) => {
                node(budget)?;
                e.clone()
            }
            Expr::Sym { name, span } => {
                let too_large =
                    |_| self.too_large(pos(span.0), key, &format!(" when `{name}` is substituted"));
                if let Some(v) = locals.get(name) {
                    return v.clone_within(budget).map_err(too_large);
                }
                if name == "pi" {
                    node(budget)?;
                    return Ok(Expr::sym("pi"));
                }
                if let Some(d) = self.defs.get(name) {
                    self.check_allowed(d, pos(span.0), key, allow, name)?;
                    return d.clone_within(budget).map_err(too_large);
                }
                node(budget)?;
                self.symbol(name, pos(span.0), key, allow)?
            }
            Expr::Neg(a) => {
                node(budget)?;
                Expr::Neg(rec(a, budget)?)
            }
            Expr::Add(a, b) => {
                node(budget)?;
                Expr::Add(rec(a, budget)?, rec(b, budget)?)
            }
            Expr::Sub(a, b) => {
                node(budget)?;
                Expr::Sub(rec(a, budget)?, rec(b, budget)?)
            }
            Expr::Mul(a, b) => {
                node(budget)?;
                Expr::Mul(rec(a, budget)?, rec(b, budget)?)
            }
            Expr::Div(a, b) => {
                node(budget)?;
                Expr::Div(rec(a, budget)?, rec(b, budget)?)
            }
            Expr::Pow(a, b) => {
                node(budget)?;
                Expr::Pow(rec(a, budget)?, rec(b, budget)?)
            }
            Expr::Call { name, args, span } => {
                let at = pos(span.0);
                let before = *budget;
                let args: Vec<Expr> = args
                    .iter()
                    .map(|a| self.resolve(a, src, key, allow, locals, budget))
                    .collect::<Result<_, _>>()?;
                let arity = |n: usize| -> Result<(), SpecError> {
                    if args.len() != n {
                        Err(self.err_at(
                            at,
                            key,
                            format!(
                                "`{name}` takes {n} argument{}, {} given",
                                if n == 1 { "" } else { "s" },
                                args.len()
                            ),
                        ))
                    } else {
                        Ok(())
                    }
                };
                // The arguments are counted again as they are copied into the body.
                fn inline_with<'m>(
                    body: &Expr,
                    map: &dyn Fn(&str) -> Option<&'m Expr>,
                    budget: &mut usize,
                ) -> Result<Expr, expr::TooLarge> {
                    body.substitute_within(map, budget)
                }
                let inline = |e: Result<Expr, expr::TooLarge>| -> Result<Expr, SpecError> {
                    let e = e.map_err(|_| {
                        self.too_large(at, key, &format!(" when `{name}` is inlined"))
                    })?;
                    let (_, depth) = e.size_and_depth();
                    if depth > MAX_DEPTH {
                        return Err(self.err_at(
                            at,
                            key,
                            format!(
                                "inlining `{name}` here makes the expression {depth} levels deep; at most {MAX_DEPTH} are accepted"
                            ),
                        ));
                    }
                    Ok(e)
                };
                if BUILTIN_FUNCTIONS.contains(&name.as_str()) {
                    arity(1)?;
                    node(budget)?;
                    Expr::call(name, args)
                } else if let Some(f) = self.functions.get(name) {
                    arity(f.args.len())?;
                    let map: HashMap<&str, &Expr> =
                        f.args.iter().map(|s| s.as_str()).zip(args.iter()).collect();
                    *budget = before;
                    let body = inline(inline_with(&f.body, &|s| map.get(s).copied(), budget))?;
                    self.check_allowed(&body, at, key, allow, name)?;
                    body
                } else if let Some((foot, part)) = self.foot_function(name) {
                    arity(1)?;
                    let f = &self.feet[foot];
                    let body = match part {
                        'x' => &f.x,
                        'y' => &f.y,
                        _ => &f.arc,
                    };
                    let t = &args[0];
                    *budget = before;
                    inline(inline_with(body, &|s| (s == "t").then_some(t), budget))?
                } else {
                    let hint = did_you_mean(self.suggest_function(name));
                    return Err(self.err_at(at, key, format!("undefined function `{name}`{hint}")));
                }
            }
        })
    }

    /// A parameter, coordinate or velocity `name` at byte `at`, if `allow` admits it; the
    /// error for anything else (a function, another kind of name, an unknown name).
    fn symbol(&self, name: &str, at: usize, key: &str, allow: Allow) -> Result<Expr, SpecError> {
        match self.symbols.get(name) {
            Some(SymKind::Const) => Ok(Expr::sym(name)),
            Some(SymKind::Coord(_)) if allow.coords => Ok(Expr::sym(name)),
            Some(SymKind::Vel(_)) if allow.vels => Ok(Expr::sym(name)),
            Some(SymKind::Coord(_)) => Err(self.err_at(
                at,
                key,
                format!("coordinate `{name}` is not allowed here (only parameters)"),
            )),
            Some(SymKind::Vel(_)) => Err(self.err_at(
                at,
                key,
                format!("velocity `{name}` is not allowed here (only positions)"),
            )),
            None => {
                let what = if self.functions.contains_key(name) || BUILTIN_FUNCTIONS.contains(&name)
                {
                    format!("`{name}` is a function; call it with arguments")
                } else if let Some(decl) = self.names.get(name) {
                    format!("`{name}` is {decl} and cannot be used in an expression")
                } else {
                    let hint = did_you_mean(self.suggest(name));
                    format!("unknown symbol `{name}`{hint}")
                };
                Err(self.err_at(at, key, what))
            }
        }
    }

    pub(super) fn check_allowed(
        &self,
        d: &Expr,
        at: usize,
        key: &str,
        allow: Allow,
        name: &str,
    ) -> Result<(), SpecError> {
        let mut bad: Option<(&str, String)> = None;
        d.visit_symbols(&mut |s, _| {
            if bad.is_some() {
                return;
            }
            match self.symbols.get(s) {
                Some(SymKind::Coord(_)) if !allow.coords => {
                    bad = Some(("coordinate", s.to_string()))
                }
                Some(SymKind::Vel(_)) if !allow.vels => bad = Some(("velocity", s.to_string())),
                _ => {}
            }
        });
        match bad {
            Some((what, sym)) => Err(self.err_at(
                at,
                key,
                format!(
                    "`{name}` depends on {what} `{sym}`, which is not allowed here{}",
                    if what == "coordinate" {
                        " (only parameters)"
                    } else {
                        " (only positions)"
                    }
                ),
            )),
            None => Ok(()),
        }
    }

    pub(super) fn foot_function(&self, name: &str) -> Option<(&str, char)> {
        for suffix in ['x', 'y', 's'] {
            if let Some(stem) = name.strip_suffix(&format!("_{suffix}")) {
                if let Some((k, _)) = self.feet.get_key_value(stem) {
                    return Some((k.as_str(), suffix));
                }
            }
        }
        None
    }
}

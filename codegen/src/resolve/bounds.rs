//! Bounds on resolved expressions: size, depth, the spec's total size, and finite values at
//! the default parameters (docs/limits.md).

use std::collections::HashMap;

use crate::error::SpecError;
use crate::expr::{self, Expr, MAX_DEPTH};
use crate::spec::Str;

use super::resolver::Resolver;
use super::{MAX_NODES, MAX_TOTAL_NODES};

impl Resolver<'_> {
    /// The error for an expression that grew past [`MAX_NODES`] at byte `at`.
    pub(super) fn too_large(&self, at: usize, key: &str, what: &str) -> SpecError {
        self.err_at(
            at,
            key,
            format!(
                "the expression grows to more than {MAX_NODES} nodes{what} (definitions, functions, feet and frames are inlined: every use copies them); simplify it"
            ),
        )
    }

    /// Refuses a resolved expression of more than [`MAX_NODES`] nodes or [`MAX_DEPTH`] levels
    /// (reported at byte `at`); returns its node count.
    pub(super) fn bounded(&self, e: &Expr, at: usize, key: &str) -> Result<usize, SpecError> {
        let (nodes, depth) = e.size_and_depth();
        if nodes > MAX_NODES {
            return Err(self.too_large(at, key, ""));
        }
        if depth > MAX_DEPTH {
            return Err(self.err_at(
                at,
                key,
                format!(
                    "the expression is {depth} levels deep once definitions, functions, feet and frames are substituted; at most {MAX_DEPTH} are accepted (a sum or product of n terms is n levels deep)"
                ),
            ));
        }
        Ok(nodes)
    }

    /// Final checks of a resolved expression of key `key` (source `s`): size and depth, the
    /// spec's total size, every constant subexpression finite at the default parameters (both
    /// leg assignments), and with a gait its value finite at the guess (`extra` gives values
    /// of local symbols, e.g. `t = 0` for feet).
    pub(super) fn finish(
        &self,
        e: Expr,
        s: &Str,
        key: &str,
        extra: &[(&str, f64)],
    ) -> Result<Expr, SpecError> {
        let at = self.content_start(s);
        self.finish_at(e, at, key, extra)
    }

    pub(super) fn finish_at(
        &self,
        e: Expr,
        at: usize,
        key: &str,
        extra: &[(&str, f64)],
    ) -> Result<Expr, SpecError> {
        let nodes = self.bounded(&e, at, key)?;
        self.count(nodes, at, key)?;
        self.check_finite(&e, at, key, extra)?;
        Ok(e)
    }

    /// Counts `nodes` against [`MAX_TOTAL_NODES`].
    pub(super) fn count(&self, nodes: usize, at: usize, key: &str) -> Result<(), SpecError> {
        let total = self.total_nodes.get() + nodes;
        if total > MAX_TOTAL_NODES {
            return Err(self.err_at(
                at,
                key,
                format!(
                    "the spec's resolved expressions grow past {MAX_TOTAL_NODES} nodes in total here (definitions, functions, feet and frames are inlined: every use copies them)"
                ),
            ));
        }
        self.total_nodes.set(total);
        Ok(())
    }

    /// Every constant subexpression of `e` must be finite at the default parameters; with a
    /// gait, `e` itself must be finite at the guess.
    pub(super) fn check_finite(
        &self,
        e: &Expr,
        at: usize,
        key: &str,
        extra: &[(&str, f64)],
    ) -> Result<(), SpecError> {
        for (assignment, values) in self.defaults.iter().enumerate() {
            if let Err((sub, v)) = const_value(e, values) {
                return Err(self.err_at(
                    at,
                    key,
                    format!(
                        "`{}` is {v} at the default parameters{}; every part of an expression that depends only on parameters must be finite",
                        shorten(&sub.to_string()),
                        self.assignment_note(assignment)
                    ),
                ));
            }
        }
        if let (Some(state), Some(values)) = (&self.state, self.defaults.first()) {
            let v = e.eval(&|n| {
                values
                    .get(n)
                    .or_else(|| state.get(n))
                    .copied()
                    .or_else(|| extra.iter().find(|(x, _)| *x == n).map(|(_, v)| *v))
            });
            // `Err`: a symbol without a value (a function argument): nothing to evaluate.
            if let Ok(v) = v
                && !v.is_finite()
            {
                return Err(self.err_at(
                    at,
                    key,
                    format!(
                        "the expression is {v} at the default parameters and the `[gait] guess` state; it must be finite there"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// " with leg `B` in the first role" for the second leg assignment.
    pub(super) fn assignment_note(&self, assignment: usize) -> String {
        match (&self.legs_names, assignment) {
            (Some(names), 1) => format!(" with leg `{}` in the first role", names[1]),
            _ => String::new(),
        }
    }
}

/// The first `MAX` characters of `s`, with `…` if cut.
fn shorten(s: &str) -> String {
    const MAX: usize = 60;
    match s.char_indices().nth(MAX) {
        Some((i, _)) => format!("{}…", &s[..i]),
        None => s.to_string(),
    }
}

/// Value of `e` if it is constant (every symbol has a value in `values`), after checking that
/// every constant subexpression is finite: `Err` gives the smallest one that is not, with its
/// value. `Ok(None)`: `e` depends on something without a value (a coordinate, velocity, local).
fn const_value<'e>(
    e: &'e Expr,
    values: &HashMap<String, f64>,
) -> Result<Option<f64>, (&'e Expr, f64)> {
    let v = match e {
        Expr::Num(r) => r.to_f64(),
        Expr::Sym { name, .. } => match values.get(name) {
            Some(v) => *v,
            None => return Ok(None),
        },
        Expr::Neg(a) => match const_value(a, values)? {
            Some(x) => -x,
            None => return Ok(None),
        },
        Expr::Add(a, b) | Expr::Sub(a, b) | Expr::Mul(a, b) | Expr::Div(a, b) | Expr::Pow(a, b) => {
            let (x, y) = (const_value(a, values)?, const_value(b, values)?);
            let (Some(x), Some(y)) = (x, y) else {
                return Ok(None);
            };
            match e {
                Expr::Add(..) => x + y,
                Expr::Sub(..) => x - y,
                Expr::Mul(..) => x * y,
                Expr::Div(..) => x / y,
                _ => expr::pow_f64(x, y),
            }
        }
        Expr::Call { name, args, .. } => {
            let mut v = Vec::with_capacity(args.len());
            let mut constant = true;
            for a in args {
                match const_value(a, values)? {
                    Some(x) => v.push(x),
                    None => constant = false,
                }
            }
            if !constant {
                return Ok(None);
            }
            match expr::call_f64(name, &v) {
                Some(x) => x,
                None => return Ok(None),
            }
        }
    };
    if v.is_finite() {
        Ok(Some(v))
    } else {
        Err((e, v))
    }
}

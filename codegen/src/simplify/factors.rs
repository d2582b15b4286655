//! Products as lists of factors, and pulling the factors common to all terms of a sum out:
//!
//! ```text
//! Σ_i c_i Π_f f^{e_if} · t_i = C Π_f f^{ē_f} · Σ_i (c_i / C) Π_f f^{e_if − ē_f} · t_i
//! ```
//!
//! where `ē_f` is the smallest exponent of `f` over all terms when it is positive in all (the
//! largest when negative in all, i.e. a common denominator), and `C` the common rational
//! content `gcd(numerators) / gcd(denominators)`, negative when every `c_i` is.

use symbolica::atom::{Atom, AtomCore, AtomView};

use super::fourier::sum_atoms;
use super::harmonic::{Q, number, rational};
use super::rational::gcd;

/// A product `c · Π f^e` with a rational `c` (1 when the number is not a small rational).
#[derive(Clone, Debug)]
pub struct Product {
    pub coefficient: Q,
    /// Factors that are not small rationals, e.g. a big integer.
    pub other: Atom,
    pub factors: Vec<(Atom, i64)>,
}

impl Product {
    /// Splits an atom (typically the result of `factor()`) into its factors.
    pub fn of(a: &Atom) -> Product {
        let mut p = Product {
            coefficient: Q::int(1),
            other: Atom::num(1),
            factors: Vec::new(),
        };
        match a.as_view() {
            AtomView::Mul(m) => m.iter().for_each(|f| p.push(f)),
            v => p.push(v),
        }
        p
    }

    fn push(&mut self, f: AtomView) {
        if let Some(q) = rational(f) {
            self.coefficient *= q;
            return;
        }
        if let AtomView::Num(_) = f {
            self.other = &self.other * f.to_owned();
            return;
        }
        if let AtomView::Pow(p) = f {
            let (base, exp) = p.get_base_exp();
            if let Some(e) = rational(exp).filter(|e| e.is_integer()) {
                self.include(base.to_owned(), e.numer() as i64);
                return;
            }
        }
        self.include(f.to_owned(), 1);
    }

    fn include(&mut self, base: Atom, e: i64) {
        match self.factors.iter_mut().find(|(b, _)| *b == base) {
            Some((_, x)) => *x += e,
            None => self.factors.push((base, e)),
        }
    }

    fn exponent(&self, base: &Atom) -> i64 {
        self.factors
            .iter()
            .find(|(b, _)| b == base)
            .map_or(0, |(_, e)| *e)
    }

    /// The product as an atom.
    pub fn to_atom(&self) -> Atom {
        let mut a = number(self.coefficient) * &self.other;
        for (b, e) in &self.factors {
            if *e != 0 {
                a = a * b.pow(Atom::num(*e));
            }
        }
        a
    }
}

/// `Σ_i products_i · multipliers_i` with the factors common to all terms pulled out.
pub fn pull_common(terms: Vec<(Product, Atom)>) -> Atom {
    if terms.len() <= 1 {
        return sum_atoms(terms.into_iter().map(|(p, m)| p.to_atom() * m).collect());
    }
    let first = &terms[0].0;
    let mut common: Vec<(Atom, i64)> = Vec::new();
    for (base, _) in &first.factors {
        let exps: Vec<i64> = terms.iter().map(|(p, _)| p.exponent(base)).collect();
        let e = if exps.iter().all(|&e| e > 0) {
            *exps.iter().min().unwrap()
        } else if exps.iter().all(|&e| e < 0) {
            *exps.iter().max().unwrap()
        } else {
            0
        };
        if e != 0 {
            common.push((base.clone(), e));
        }
    }
    let content = common_content(terms.iter().map(|(p, _)| p.coefficient));
    let mut inner = Vec::with_capacity(terms.len());
    for (mut p, m) in terms {
        for (b, e) in &common {
            p.include(b.clone(), -e);
        }
        p.coefficient /= content;
        inner.push(p.to_atom() * m);
    }
    let outer = Product {
        coefficient: content,
        other: Atom::num(1),
        factors: common,
    };
    outer.to_atom() * sum_atoms(inner)
}

/// `gcd(numerators) / gcd(denominators)`, negative when all coefficients are.
fn common_content(cs: impl Iterator<Item = Q>) -> Q {
    let cs: Vec<Q> = cs.collect();
    let num = cs.iter().fold(0, |g, c| gcd(g, c.numer()));
    let den = cs.iter().fold(0, |g, c| gcd(g, c.denom()));
    if num == 0 || den == 0 {
        return Q::int(1);
    }
    let sign = if cs.iter().all(|c| c.is_negative()) {
        -1
    } else {
        1
    };
    Q::new(sign * num, den)
}

/// The factored form of a polynomial coefficient (symbolica's factorisation over ℚ), as a
/// [`Product`].
pub fn factored(c: &Atom) -> Product {
    Product::of(&c.factor())
}

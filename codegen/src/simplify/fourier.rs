//! The Fourier normal form of a trigonometric polynomial:
//!
//! ```text
//! e = Σ_h c_h(p, q, q̇) · h,   h ∈ {1, cos(k·θ), sin(k·θ)}  (k sign-normalised, see harmonic)
//! ```
//!
//! with every coefficient `c_h` an expanded polynomial in the remaining symbols (parameters,
//! non-angle coordinates, rates, and angles where they also occur outside sin/cos) and in
//! opaque factors (functions other than sin/cos of a linear angle, and non-integer or negative
//! powers of sums), whose arguments are mapped recursively. The form is obtained by expanding
//! and multiplying the trigonometric factors of every monomial out with the product-to-sum
//! identities; sin² + cos² = 1 and the angle-addition theorems hold in it automatically
//! (`sin²a = ½ − ½ cos 2a`, `cos²a = ½ + ½ cos 2a`).

use std::collections::BTreeMap;

use symbolica::atom::{Atom, AtomCore, AtomView, FunctionBuilder, Symbol};

use super::harmonic::{Frequency, Harmonic, Q, Series, number, rational, series_times};

/// Largest power of a sine or cosine multiplied out (higher powers stay opaque factors).
const MAX_TRIG_POWER: i64 = 32;

/// An expression as `Σ_h c_h · h`, harmonics in a fixed order, coefficients non-zero and in
/// rational-function normal form (`together`).
#[derive(Clone, Debug, PartialEq)]
pub struct Fourier {
    pub terms: BTreeMap<Harmonic, Atom>,
}

impl Fourier {
    /// The Fourier form of `a`; `opaque` maps the argument of an opaque factor (it is applied
    /// to the base and exponent of a power and to the arguments of a function).
    pub fn new(a: &Atom, opaque: &dyn Fn(&Atom) -> Atom) -> Fourier {
        let expanded = a.expand();
        let mut pieces: BTreeMap<Harmonic, Vec<Atom>> = BTreeMap::new();
        match expanded.as_view() {
            AtomView::Add(sum) => {
                for t in sum.iter() {
                    add_monomial(t, opaque, &mut pieces);
                }
            }
            other => add_monomial(other, opaque, &mut pieces),
        }
        let mut terms = BTreeMap::new();
        for (h, parts) in pieces {
            // Rational functions (a total mass in a denominator) over a common denominator,
            // reduced: `together` is symbolica's rational-function normal form.
            let c = sum_atoms(parts).expand().together();
            if !c.is_zero() {
                terms.insert(h, c);
            }
        }
        Fourier { terms }
    }

    /// `Σ_h c_h · h` as an atom (expanded: the canonical representative).
    pub fn to_atom(&self) -> Atom {
        sum_atoms(self.terms.iter().map(|(h, c)| c * h.to_atom()).collect())
    }
}

/// Sums atoms.
pub fn sum_atoms(parts: Vec<Atom>) -> Atom {
    let mut s = Atom::num(0);
    for p in parts {
        s = s + p;
    }
    s
}

/// `sin`/`cos` of a linear angle: `(is_sin, k)`.
fn trig_factor(v: AtomView) -> Option<(bool, Frequency)> {
    let AtomView::Fun(f) = v else { return None };
    let s = f.get_symbol();
    if (s != Symbol::SIN && s != Symbol::COS) || f.iter().count() != 1 {
        return None;
    }
    let arg = f.iter().next()?.to_owned().expand();
    Some((s == Symbol::SIN, Frequency::from_view(arg.as_view())?))
}

/// Multiplies out the trigonometric factors of one monomial of an expanded sum and adds the
/// resulting harmonics, each times the monomial's other factors.
fn add_monomial(
    t: AtomView,
    opaque: &dyn Fn(&Atom) -> Atom,
    pieces: &mut BTreeMap<Harmonic, Vec<Atom>>,
) {
    let mut rest = Atom::num(1);
    let mut series = Series::new();
    series.insert(Harmonic::One, Q::int(1));
    let mut factor = |f: AtomView, rest: &mut Atom| {
        if let Some((is_sin, k)) = trig_factor(f) {
            series = multiply(&series, is_sin, k, 1);
            return;
        }
        if let AtomView::Pow(p) = f {
            let (base, exp) = p.get_base_exp();
            if let (Some((is_sin, k)), Some(n)) = (trig_factor(base), rational(exp))
                && n.is_integer()
                && n.numer() > 0
                && n.numer() <= MAX_TRIG_POWER as i128
            {
                series = multiply(&series, is_sin, k, n.numer() as i64);
                return;
            }
        }
        *rest = &*rest * map_opaque(f, opaque);
    };
    match t {
        AtomView::Mul(m) => {
            for f in m.iter() {
                factor(f, &mut rest);
            }
        }
        other => factor(other, &mut rest),
    }
    for (h, c) in series {
        let coefficient = number(c) * &rest;
        pieces.entry(h).or_default().push(coefficient);
    }
}

/// `series · (sin|cos)(k·θ)^n`.
fn multiply(series: &Series, is_sin: bool, k: Frequency, n: i64) -> Series {
    let Some((sign, h)) = Harmonic::normalised(is_sin, k) else {
        return Series::new();
    };
    let mut out = series.clone();
    for _ in 0..n {
        out = series_times(&out, &h);
        if sign < 0 {
            out.values_mut().for_each(|c| *c = -*c);
        }
    }
    out
}

/// A non-trigonometric factor: numbers and symbols as they are, functions and powers with
/// their arguments mapped by `opaque`.
fn map_opaque(f: AtomView, opaque: &dyn Fn(&Atom) -> Atom) -> Atom {
    match f {
        AtomView::Num(_) | AtomView::Var(_) => f.to_owned(),
        AtomView::Pow(p) => {
            let (base, exp) = p.get_base_exp();
            if matches!(base, AtomView::Var(_)) && rational(exp).is_some() {
                return f.to_owned();
            }
            opaque(&base.to_owned()).pow(opaque(&exp.to_owned()))
        }
        AtomView::Fun(fun) => {
            let mut b = FunctionBuilder::new(fun.get_symbol());
            for a in fun.iter() {
                b = b.add_arg(&opaque(&a.to_owned()));
            }
            b.finish()
        }
        AtomView::Mul(_) | AtomView::Add(_) => opaque(&f.to_owned()),
    }
}

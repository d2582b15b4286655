//! Harmonics `cos(k·θ)` and `sin(k·θ)` of linear combinations of angle symbols, and their
//! products by the product-to-sum identities.
//!
//! ```text
//! cos a cos b = ½ (cos(a − b) + cos(a + b))      sin a sin b = ½ (cos(a − b) − cos(a + b))
//! sin a cos b = ½ (sin(a + b) + sin(a − b))      cos a sin b = ½ (sin(a + b) − sin(a − b))
//! cos(−k·θ) = cos(k·θ),  sin(−k·θ) = −sin(k·θ),  cos 0 = 1,  sin 0 = 0
//! ```
//!
//! A frequency vector k is sign-normalised (its first non-zero entry, in the order of the
//! symbols' names, is positive), so every harmonic has exactly one representation: the set
//! {1, cos(k·θ), sin(k·θ)} over normalised k is linearly independent, which makes the Fourier
//! form of [`super::fourier`] canonical.

use std::cmp::Ordering;
use std::collections::BTreeMap;

use symbolica::atom::{Atom, AtomView, FunctionBuilder, Symbol};
use symbolica::coefficient::CoefficientView;

pub use super::rational::Q;

/// One entry `k θ` of a frequency vector.
#[derive(Clone, Debug)]
pub struct AngleTerm {
    /// The symbol's full name, the sort key (symbol ids depend on creation order).
    pub name: String,
    pub symbol: Symbol,
    pub k: Q,
}

impl PartialEq for AngleTerm {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name && self.k == other.k
    }
}
impl Eq for AngleTerm {}
impl PartialOrd for AngleTerm {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for AngleTerm {
    fn cmp(&self, other: &Self) -> Ordering {
        (&self.name, self.k).cmp(&(&other.name, other.k))
    }
}

/// A linear combination `k·θ = Σ k_i θ_i` with rational `k_i ≠ 0`, sorted by symbol name.
#[derive(Clone, Debug, Default, PartialEq, Eq, PartialOrd, Ord)]
pub struct Frequency(pub Vec<AngleTerm>);

impl Frequency {
    /// Reads a linear combination of symbols with rational coefficients (`2 θ₁ − θ₂/3`) from an
    /// expanded atom; `None` for anything else (a constant offset, a product of symbols, …).
    pub fn from_view(v: AtomView) -> Option<Frequency> {
        let mut terms = Vec::new();
        match v {
            AtomView::Add(a) => {
                for t in a.iter() {
                    terms.push(linear_term(t)?);
                }
            }
            other => terms.push(linear_term(other)?),
        }
        Some(Frequency::normalised_sum(terms))
    }

    /// Sorts the entries and merges those of the same symbol, dropping zeros.
    fn normalised_sum(mut terms: Vec<AngleTerm>) -> Frequency {
        terms.sort_by(|a, b| a.name.cmp(&b.name));
        let mut out: Vec<AngleTerm> = Vec::with_capacity(terms.len());
        for t in terms {
            match out.last_mut() {
                Some(last) if last.name == t.name => last.k += t.k,
                _ => out.push(t),
            }
        }
        out.retain(|t| t.k != Q::int(0));
        Frequency(out)
    }

    /// `self + s·other`.
    fn combine(&self, other: &Frequency, s: i64) -> Frequency {
        let mut terms = self.0.clone();
        terms.extend(other.0.iter().map(|t| AngleTerm {
            k: t.k * s,
            ..t.clone()
        }));
        Frequency::normalised_sum(terms)
    }

    fn negated(&self) -> Frequency {
        Frequency(
            self.0
                .iter()
                .map(|t| AngleTerm {
                    k: -t.k,
                    ..t.clone()
                })
                .collect(),
        )
    }

    /// The angle `Σ k_i θ_i` as an atom.
    pub fn to_atom(&self) -> Atom {
        let mut sum = Atom::num(0);
        for t in &self.0 {
            sum = sum + number(t.k) * Atom::var(t.symbol);
        }
        sum
    }
}

/// `k θ` from `θ` or `k θ` (k a rational number).
fn linear_term(v: AtomView) -> Option<AngleTerm> {
    let var = |v: AtomView| match v {
        AtomView::Var(s) => Some(s.get_symbol()),
        _ => None,
    };
    let (symbol, k) = match v {
        AtomView::Var(s) => (s.get_symbol(), Q::int(1)),
        AtomView::Mul(m) => {
            let mut symbol = None;
            let mut k = None;
            for f in m.iter() {
                if let Some(q) = rational(f) {
                    k = Some(q);
                } else {
                    symbol = Some(var(f)?);
                }
            }
            if m.iter().count() != 2 {
                return None;
            }
            (symbol?, k?)
        }
        _ => return None,
    };
    Some(AngleTerm {
        name: symbol.get_name().to_string(),
        symbol,
        k,
    })
}

/// A small rational number atom as a [`Q`].
pub fn rational(v: AtomView) -> Option<Q> {
    match v {
        AtomView::Num(n) => match n.get_coeff_view() {
            CoefficientView::Natural(num, den, inum, iden) if inum == 0 && iden == 1 => {
                Some(Q::new(num as i128, den as i128))
            }
            _ => None,
        },
        _ => None,
    }
}

/// A trigonometric basis function: the constant 1, `cos(k·θ)` or `sin(k·θ)` with k
/// sign-normalised and non-zero.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Harmonic {
    One,
    Cos(Frequency),
    Sin(Frequency),
}

/// A finite sum `Σ c_h h` of harmonics with rational coefficients.
pub type Series = BTreeMap<Harmonic, Q>;

impl Harmonic {
    /// `sin(k·θ)` (`is_sin`) or `cos(k·θ)` as `(sign, harmonic)`, using the parity of cos and
    /// sin; `None` for `sin 0 = 0`.
    pub fn normalised(is_sin: bool, k: Frequency) -> Option<(i64, Harmonic)> {
        let Some(first) = k.0.first() else {
            return if is_sin {
                None
            } else {
                Some((1, Harmonic::One))
            };
        };
        let negative = first.k < Q::int(0);
        let k = if negative { k.negated() } else { k };
        Some(match (is_sin, negative) {
            (true, neg) => (if neg { -1 } else { 1 }, Harmonic::Sin(k)),
            (false, _) => (1, Harmonic::Cos(k)),
        })
    }

    /// The harmonic as an atom (`1`, `cos(k·θ)`, `sin(k·θ)`).
    pub fn to_atom(&self) -> Atom {
        let (s, k) = match self {
            Harmonic::One => return Atom::num(1),
            Harmonic::Cos(k) => (Symbol::COS, k),
            Harmonic::Sin(k) => (Symbol::SIN, k),
        };
        FunctionBuilder::new(s).add_arg(&k.to_atom()).finish()
    }

    /// `self · other` as a series, by the product-to-sum identities.
    pub fn times(&self, other: &Harmonic) -> Series {
        let half = Q::new(1, 2);
        let mut out = Series::new();
        let (a, b, a_sin, b_sin) = match (self, other) {
            (Harmonic::One, h) | (h, Harmonic::One) => {
                out.insert(h.clone(), Q::int(1));
                return out;
            }
            (Harmonic::Cos(a), Harmonic::Cos(b)) => (a, b, false, false),
            (Harmonic::Cos(a), Harmonic::Sin(b)) => (a, b, false, true),
            (Harmonic::Sin(a), Harmonic::Cos(b)) => (a, b, true, false),
            (Harmonic::Sin(a), Harmonic::Sin(b)) => (a, b, true, true),
        };
        let (sum, diff) = (a.combine(b, 1), a.combine(b, -1));
        // (is_sin, angle, coefficient) of the two resulting terms.
        let terms = match (a_sin, b_sin) {
            (false, false) => [(false, diff, half), (false, sum, half)],
            (true, true) => [(false, diff, half), (false, sum, -half)],
            (true, false) => [(true, sum, half), (true, diff, half)],
            (false, true) => [(true, sum, half), (true, diff, -half)],
        };
        for (is_sin, k, c) in terms {
            add_term(&mut out, is_sin, k, c);
        }
        out
    }
}

/// Adds `c · (sin|cos)(k·θ)` to a series.
pub fn add_term(series: &mut Series, is_sin: bool, k: Frequency, c: Q) {
    if let Some((sign, h)) = Harmonic::normalised(is_sin, k) {
        let entry = series.entry(h).or_insert(Q::int(0));
        *entry += c * sign;
    }
    series.retain(|_, c| *c != Q::int(0));
}

/// `series · h`.
pub fn series_times(series: &Series, h: &Harmonic) -> Series {
    let mut out = Series::new();
    for (g, c) in series {
        for (p, d) in g.times(h) {
            *out.entry(p).or_insert(Q::int(0)) += *c * d;
        }
    }
    out.retain(|_, c| *c != Q::int(0));
    out
}

/// A rational as an atom.
pub fn number(q: Q) -> Atom {
    match q.as_i64_pair() {
        Some(pair) => Atom::num(pair),
        None => symbolica::parse!(format!("{}/{}", q.numer(), q.denom())),
    }
}

//! The compact form of a Fourier form: collected by coordinate-rate monomial, then by
//! harmonic, each coefficient factored and the factors common to a sum pulled out:
//!
//! ```text
//! e = Σ_r q̇^r · G_r · Σ_h (c_rh / G_r) · h,   c_rh factored over ℚ
//! ```
//!
//! e.g. `(L² − 2 L a₂ + a₂²) m₂` → `m₂ (L − a₂)²` and
//! `m₂ (a₂ − L)(cos θ₁ cos θ₂ − sin θ₁ sin θ₂)` → `m₂ (a₂ − L) cos(θ₁ + θ₂)`.

use std::collections::BTreeMap;

use symbolica::atom::{Atom, AtomCore, AtomView, Symbol};

use super::factors::{Product, factored, pull_common};
use super::fourier::{Fourier, sum_atoms};
use super::harmonic::{Harmonic, rational};

/// A monomial in the rates, as `(symbol name, exponent)` sorted by name.
type RateKey = Vec<(String, i64)>;

/// The compact form of `f`; `rates` are the coordinate-rate symbols collected first.
pub fn compact(f: &Fourier, rates: &[Symbol]) -> Atom {
    // groups[r][h]: the monomials of c_h that carry the rate monomial r (without it).
    let mut groups: BTreeMap<RateKey, (Atom, BTreeMap<Harmonic, Vec<Atom>>)> = BTreeMap::new();
    for (h, c) in &f.terms {
        let mut add = |t: AtomView| {
            let (key, rate, rest) = split_rates(t, rates);
            groups
                .entry(key)
                .or_insert_with(|| (rate, BTreeMap::new()))
                .1
                .entry(h.clone())
                .or_default()
                .push(rest);
        };
        let c = c.expand();
        match c.as_view() {
            AtomView::Add(a) => a.iter().for_each(&mut add),
            v => add(v),
        }
    }
    let mut outer: Vec<(Product, Atom)> = Vec::new();
    for (_, (rate, by_harmonic)) in groups {
        let inner: Vec<(Product, Atom)> = by_harmonic
            .into_iter()
            .map(|(h, parts)| (factored(&sum_atoms(parts)), h.to_atom()))
            .collect();
        let group = pull_common(inner);
        outer.push((Product::of(&group), rate));
    }
    pull_common(outer)
}

/// Splits a monomial into its rate key, the rate monomial and the remaining factors.
fn split_rates(t: AtomView, rates: &[Symbol]) -> (RateKey, Atom, Atom) {
    let mut key = RateKey::new();
    let mut rate = Atom::num(1);
    let mut rest = Atom::num(1);
    let mut factor = |f: AtomView| {
        let (base, e) = match f {
            AtomView::Pow(p) => {
                let (b, e) = p.get_base_exp();
                (
                    b,
                    rational(e)
                        .filter(|e| e.is_integer())
                        .map(|e| e.numer() as i64),
                )
            }
            v => (v, Some(1)),
        };
        if let (AtomView::Var(s), Some(e)) = (base, e)
            && rates.contains(&s.get_symbol())
        {
            key.push((s.get_symbol().get_name().to_string(), e));
            rate = &rate * f.to_owned();
            return;
        }
        rest = &rest * f.to_owned();
    };
    match t {
        AtomView::Mul(m) => m.iter().for_each(&mut factor),
        v => factor(v),
    }
    key.sort();
    (key, rate, rest)
}

//! The built-in numerical check: the original and the simplified expression agree at
//! deterministic pseudo-random points,
//!
//! ```text
//! |e(p) − s(p)| ≤ 1e-9 · max(‖e‖(p), ‖s‖(p))
//! ```
//!
//! where `‖·‖` evaluates with every sum replaced by the sum of the absolute values of its terms
//! (the scale of the rounding error of the expanded form). The evaluator is written here, on
//! the atoms' public views, so that the check does not rely on the algebra it checks.

use std::collections::BTreeMap;

use symbolica::atom::{Atom, AtomView, Symbol};
use symbolica::coefficient::CoefficientView;

use super::error::SimplifyError;

/// Relative tolerance of the numerical check.
pub const RELATIVE_TOLERANCE: f64 = 1e-9;
/// Points tried.
const POINTS: usize = 8;
/// Points at which the original must be finite for the check to count.
const MIN_FINITE_POINTS: usize = 3;
/// Fixed seed: the same points in every run.
const SEED: u64 = 0x6761_6974_6c61_6221;

/// Checks that `simplified` equals `original` numerically.
pub fn check_numerically(original: &Atom, simplified: &Atom) -> Result<(), SimplifyError> {
    let mut names: BTreeMap<String, Symbol> = BTreeMap::new();
    collect_symbols(original.as_view(), &mut names);
    collect_symbols(simplified.as_view(), &mut names);
    let mut rng = SplitMix64(SEED);
    let mut finite = 0;
    for _ in 0..POINTS {
        // Values in [0.25, 1.75]: away from 0 (denominators, logarithms) and generic for
        // the trigonometric identities.
        let point: Vec<(Symbol, f64)> = names
            .values()
            .map(|s| (*s, 0.25 + 1.5 * rng.unit()))
            .collect();
        let value = |s: Symbol| point.iter().find(|(t, _)| *t == s).map(|(_, v)| *v);
        let (Ok(e), Ok(s)) = (
            eval(original.as_view(), &value, false),
            eval(simplified.as_view(), &value, false),
        ) else {
            continue;
        };
        if !e.is_finite() {
            continue;
        }
        finite += 1;
        let scale = eval(original.as_view(), &value, true)
            .unwrap_or(f64::INFINITY)
            .max(eval(simplified.as_view(), &value, true).unwrap_or(0.0));
        let ok = s.is_finite() && (e - s).abs() <= RELATIVE_TOLERANCE * scale;
        if !ok {
            return Err(SimplifyError::Mismatch {
                original: original.to_string(),
                simplified: simplified.to_string(),
                detail: format!(
                    "{e:e} against {s:e} at {}",
                    point
                        .iter()
                        .map(|(s, v)| format!("{}={v}", s.get_name()))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            });
        }
    }
    if finite < MIN_FINITE_POINTS {
        return Err(SimplifyError::Unverified {
            original: original.to_string(),
            reason: format!("finite at only {finite} of {POINTS} sample points"),
        });
    }
    Ok(())
}

/// All symbols of an atom, by name.
pub fn collect_symbols(v: AtomView, out: &mut BTreeMap<String, Symbol>) {
    match v {
        AtomView::Num(_) => {}
        AtomView::Var(s) => {
            out.insert(s.get_symbol().get_name().to_string(), s.get_symbol());
        }
        AtomView::Fun(f) => f.iter().for_each(|a| collect_symbols(a, out)),
        AtomView::Pow(p) => {
            let (b, e) = p.get_base_exp();
            collect_symbols(b, out);
            collect_symbols(e, out);
        }
        AtomView::Mul(m) => m.iter().for_each(|a| collect_symbols(a, out)),
        AtomView::Add(a) => a.iter().for_each(|t| collect_symbols(t, out)),
    }
}

/// Evaluates an atom in f64; with `magnitude`, sums add absolute values (the error scale).
pub fn eval(
    v: AtomView,
    value: &dyn Fn(Symbol) -> Option<f64>,
    magnitude: bool,
) -> Result<f64, String> {
    let abs = |x: f64| if magnitude { x.abs() } else { x };
    Ok(match v {
        AtomView::Num(n) => abs(match n.get_coeff_view() {
            CoefficientView::Natural(num, den, _, _) => num as f64 / den as f64,
            _ => parse_number(&v.to_owned().to_string())?,
        }),
        AtomView::Var(s) => {
            let s = s.get_symbol();
            abs(value(s).ok_or_else(|| format!("no value for `{}`", s.get_name()))?)
        }
        AtomView::Fun(f) => {
            let args: Vec<f64> = f
                .iter()
                .map(|a| eval(a, value, false))
                .collect::<Result<_, _>>()?;
            let s = f.get_symbol();
            let x = *args.first().ok_or("function without arguments")?;
            abs(if s == Symbol::SIN {
                x.sin()
            } else if s == Symbol::COS {
                x.cos()
            } else if s == Symbol::EXP {
                x.exp()
            } else if s == Symbol::LOG {
                x.ln()
            } else if s == Symbol::SQRT {
                x.sqrt()
            } else {
                return Err(format!("cannot evaluate `{}`", s.get_name()));
            })
        }
        AtomView::Pow(p) => {
            let (b, e) = p.get_base_exp();
            let (b, e) = (eval(b, value, magnitude)?, eval(e, value, false)?);
            if e.fract() == 0.0 && e.abs() < 1e9 {
                b.powi(e as i32)
            } else {
                b.powf(e)
            }
        }
        AtomView::Mul(m) => {
            let mut x = 1.0;
            for f in m.iter() {
                x *= eval(f, value, magnitude)?;
            }
            x
        }
        AtomView::Add(a) => {
            let mut x = 0.0;
            for t in a.iter() {
                x += eval(t, value, magnitude)?;
            }
            x
        }
    })
}

/// A number printed by symbolica (`p/q` or a decimal).
fn parse_number(s: &str) -> Result<f64, String> {
    let bad = || format!("cannot read the number `{s}`");
    match s.split_once('/') {
        Some((n, d)) => Ok(n.trim().parse::<f64>().map_err(|_| bad())?
            / d.trim().parse::<f64>().map_err(|_| bad())?),
        None => s.trim().parse::<f64>().map_err(|_| bad()),
    }
}

/// The SplitMix64 generator (Steele, Lea & Flood 2014): `z = (x += 0x9e3779b97f4a7c15)`, then
/// two xor-shift-multiply rounds. Deterministic and tiny; a crate would perturb the features of
/// the random-number crates symbolica shares.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1): the top 53 bits.
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

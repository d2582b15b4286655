//! Randomised trigonometric polynomials: the simplified form equals the original (its built-in
//! numerical and symbolic check passes, and the canonical forms agree). Run with
//! `--features symbolic -- --test-threads=1`.
#![cfg(feature = "symbolic")]

use gaitlab_codegen::simplify::{Simplifier, equivalent};
use proptest::prelude::*;
use symbolica::{parse, symbol};

/// Factors: sines and cosines of linear angle combinations (rational frequencies), their
/// powers, parameters, an angle outside a trig function, rates and a square root.
const FACTORS: [&str; 14] = [
    "sin(u)",
    "cos(u)",
    "sin(w)",
    "cos(w)",
    "sin(u+w)",
    "cos(2*u-w)",
    "sin(u/2)",
    "cos(w)^3",
    "sin(u-w)^2",
    "p",
    "(p-q)",
    "u",
    "u_dot",
    "sqrt(p+sin(u)^2+cos(u)^2)",
];

fn monomial() -> impl Strategy<Value = String> {
    (
        -4i32..=4,
        1i32..=3,
        prop::collection::vec(0..FACTORS.len(), 1..4),
    )
        .prop_map(|(n, d, fs)| {
            let factors: Vec<&str> = fs.iter().map(|&i| FACTORS[i]).collect();
            format!("({n}/{d})*{}", factors.join("*"))
        })
}

fn polynomial() -> impl Strategy<Value = String> {
    prop::collection::vec(monomial(), 1..6).prop_map(|ms| ms.join(" + "))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn simplified_random_trig_polynomials_are_equal(src in polynomial()) {
        let simplifier = Simplifier::with_rates([symbol!("u_dot")]);
        let e = parse!(&src);
        let s = simplifier.simplify(&e);
        prop_assert!(s.is_ok(), "{}: {}", src, s.unwrap_err());
        let s = s.unwrap();
        prop_assert!(equivalent(&e, &s), "{} -> {}", src, s);
    }
}

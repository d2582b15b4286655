//! Unit cases of the simplifier (`gaitlab_codegen::simplify`) on plain symbolica expressions.
//! Run with `--features symbolic -- --test-threads=1` (symbolica runs one thread at a time).
#![cfg(feature = "symbolic")]

use gaitlab_codegen::simplify::{
    Simplifier, SimplifyError, canonical, equivalent, verify::check_numerically,
};
use symbolica::atom::{Atom, AtomView};
use symbolica::{parse, symbol};

fn plain() -> Simplifier {
    Simplifier::with_rates([symbol!("u_dot"), symbol!("w_dot")])
}

fn simplify(src: &str) -> Atom {
    plain()
        .simplify(&parse!(src))
        .expect("the simplification verifies")
}

fn terms(a: &Atom) -> usize {
    match a.as_view() {
        AtomView::Add(s) => s.iter().count(),
        _ => 1,
    }
}

#[test]
fn angle_addition_folds_into_one_cosine() {
    // cos a cos b − sin a sin b = cos(a + b)
    assert_eq!(
        simplify("cos(a)*cos(b) - sin(a)*sin(b)"),
        parse!("cos(a+b)")
    );
    // sin a cos b − cos a sin b = sin(a − b)
    assert_eq!(
        simplify("sin(a)*cos(b) - cos(a)*sin(b)"),
        parse!("sin(a-b)")
    );
}

#[test]
fn pythagoras_is_one() {
    assert_eq!(simplify("sin(t)^2 + cos(t)^2"), Atom::num(1));
    assert_eq!(simplify("p*sin(t)^2 + p*cos(t)^2 - p"), Atom::num(0));
}

#[test]
fn parameter_polynomials_are_factored() {
    let s = simplify("-2*L*m2*a2 + m2*a2^2 + L^2*m2");
    assert!(
        s == parse!("m2*(L-a2)^2") || s == parse!("m2*(a2-L)^2"),
        "got {s}"
    );
}

#[test]
fn common_factors_are_pulled_out_of_the_harmonics() {
    // m (L − a)(cos u cos w − sin u sin w) + m (L − a) sin u: one product times two harmonics.
    let s = simplify("m*(L-a)*(cos(u)*cos(w) - sin(u)*sin(w)) + m*(L-a)*sin(u)");
    assert!(!matches!(s.as_view(), AtomView::Add(_)), "got {s}");
    assert!(equivalent(&s, &parse!("m*(L-a)*(cos(u+w) + sin(u))")));
}

#[test]
fn terms_are_collected_by_rate_monomial() {
    // K = ½ m u̇² + ½ n ẇ² + m u̇ ẇ cos(u − w) expanded: three rate monomials, no common factor.
    let k = "1/2*m*u_dot^2 + 1/2*n*w_dot^2 + m*u_dot*w_dot*(cos(u)*cos(w) + sin(u)*sin(w))";
    let s = simplify(k);
    assert_eq!(terms(&s), 3, "got {s}");
    assert!(equivalent(&s, &parse!(k)));
}

#[test]
fn rational_constants_stay_exact() {
    // sin² x / 3 = 1/6 − cos(2x)/6
    assert_eq!(
        canonical(&parse!("1/3*sin(x)^2")),
        canonical(&parse!("1/6 - 1/6*cos(2*x)"))
    );
    assert_eq!(
        canonical(&parse!("1/3*sin(x)^2")),
        parse!("1/6 - 1/6*cos(2*x)")
    );
}

#[test]
fn opaque_functions_keep_simplified_arguments() {
    assert_eq!(
        simplify("sqrt(sin(x)^2 + cos(x)^2 + y)"),
        parse!("sqrt(1+y)")
    );
    assert_eq!(
        simplify("exp(cos(a)*cos(b) - sin(a)*sin(b))"),
        parse!("exp(cos(a+b))")
    );
}

#[test]
fn canonical_form_tells_equal_from_different() {
    assert!(equivalent(&parse!("sin(2*x)"), &parse!("2*sin(x)*cos(x)")));
    assert!(!equivalent(&parse!("sin(2*x)"), &parse!("sin(x)*cos(x)")));
}

#[test]
fn output_is_deterministic() {
    let src =
        "L*m*sin(u)*sin(w) - L*m*cos(u)*cos(w) + a*m*cos(u)*cos(w) - a*m*sin(u)*sin(w) + x*y^2";
    let first = simplify(src).to_string();
    for _ in 0..3 {
        assert_eq!(simplify(src).to_string(), first);
    }
}

#[test]
fn numerical_check_rejects_a_wrong_result() {
    let e = parse!("cos(a)*cos(b) - sin(a)*sin(b)");
    assert!(check_numerically(&e, &parse!("cos(a+b)")).is_ok());
    let err = check_numerically(&e, &parse!("cos(a-b)")).unwrap_err();
    assert!(matches!(err, SimplifyError::Mismatch { .. }), "{err}");
    // A relative error of 1e-6 is far above the 1e-9 tolerance.
    let err = check_numerically(&e, &parse!("cos(a+b)*(1+1/1000000)")).unwrap_err();
    assert!(matches!(err, SimplifyError::Mismatch { .. }), "{err}");
}

#[test]
fn harmonics_get_short_names() {
    use gaitlab_codegen::simplify::names::name_harmonics;
    use symbolica::atom::AtomCore;
    let e = simplify("m*cos(a)*cos(b) - m*sin(a)*sin(b) + sin(a)");
    let label = |s: symbolica::atom::Symbol| s.get_name().rsplit("::").next().unwrap().to_string();
    let (renamed, named) = name_harmonics(std::slice::from_ref(&e), &label);
    let names: Vec<&str> = named.iter().map(|n| n.name.as_str()).collect();
    assert_eq!(names, ["c_ab", "s_a"]);
    assert_eq!(named[0].definition, parse!("cos(a+b)"));
    let text = renamed[0].to_string();
    assert!(!text.contains("cos") && !text.contains("sin"), "{text}");
    // Substituting the definitions back gives the expression again.
    let back = named.iter().fold(renamed[0].clone(), |acc, n| {
        acc.replace(Atom::var(n.symbol)).with(n.definition.clone())
    });
    assert!(equivalent(&back, &e));
}

//! Property tests of the spec expression language (`gaitlab_codegen::expr`): printing an
//! expression and parsing it again gives an expression of the same value.

use gaitlab_codegen::expr::parse;

proptest::proptest! {
    #[test]
    fn print_parse_roundtrip(a in -50i64..50, b in 1i64..50, c in -5i64..5) {
        let src = format!("({a}/{b} - x*y^{c})/(z + {b}) - -w");
        let e = parse(&src).unwrap();
        let again = parse(&e.to_string()).unwrap();
        let val = |n: &str| Some(match n { "x" => 1.3, "y" => 0.7, "z" => 2.1, _ => -0.4 });
        let (v1, v2) = (e.eval(&val).unwrap(), again.eval(&val).unwrap());
        proptest::prop_assert!((v1 - v2).abs() <= 1e-12 * v1.abs().max(1.0));
    }
}

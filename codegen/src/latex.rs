//! LaTeX rendering of expressions for the equations documents.

use crate::expr::{Expr, Rational};

const GREEK: &[&str] = &[
    "alpha", "beta", "gamma", "delta", "epsilon", "zeta", "eta", "theta", "iota", "kappa",
    "lambda", "mu", "nu", "xi", "pi", "rho", "sigma", "tau", "upsilon", "phi", "chi", "psi",
    "omega", "Gamma", "Delta", "Theta", "Lambda", "Xi", "Pi", "Sigma", "Phi", "Psi", "Omega",
];

fn base_name(b: &str) -> String {
    if GREEK.contains(&b) {
        format!("\\{b}")
    } else if b.chars().count() == 1 {
        b.to_string()
    } else {
        format!("\\mathrm{{{b}}}")
    }
}

/// `theta1` → `\theta_{1}`, `m_H` → `m_{H}`, `theta1_dot` → `\dot{\theta}_{1}`.
/// A name containing `{` is LaTeX already (a generated name such as `c_{12}`; no spec name can
/// contain a brace) and is returned as it is.
pub fn symbol(name: &str) -> String {
    if name.contains('{') {
        return name.to_string();
    }
    if let Some(stem) = name.strip_suffix("_dot") {
        let inner = symbol(stem);
        // Put the dot on the base, keep the subscript outside.
        return match inner.find("_{") {
            Some(i) => format!("\\dot{{{}}}{}", &inner[..i], &inner[i..]),
            None => format!("\\dot{{{inner}}}"),
        };
    }
    if name == "pi" {
        return "\\pi".into();
    }
    let (base, sub) = match name.split_once('_') {
        Some((b, s)) => (b.to_string(), Some(s.replace('_', ","))),
        None => {
            let digits = name.trim_start_matches(|c: char| !c.is_ascii_digit());
            let split = name.len() - digits.len();
            if split > 0 && !digits.is_empty() && digits.chars().all(|c| c.is_ascii_digit()) {
                (name[..split].to_string(), Some(digits.to_string()))
            } else {
                (name.to_string(), None)
            }
        }
    };
    match sub {
        Some(s) => format!("{}_{{{}}}", base_name(&base), s),
        None => base_name(&base),
    }
}

fn rational(r: Rational) -> String {
    if r.is_int() {
        r.num.abs().to_string()
    } else {
        format!("\\frac{{{}}}{{{}}}", r.num.abs(), r.den)
    }
}

/// A signed term: (negative?, factors as numerator/denominator LaTeX).
fn flatten_sum(e: &Expr, neg: bool, out: &mut Vec<(bool, Expr)>) {
    match e {
        Expr::Add(a, b) => {
            flatten_sum(a, neg, out);
            flatten_sum(b, neg, out);
        }
        Expr::Sub(a, b) => {
            flatten_sum(a, neg, out);
            flatten_sum(b, !neg, out);
        }
        Expr::Neg(a) => flatten_sum(a, !neg, out),
        other => out.push((neg, other.clone())),
    }
}

fn flatten_prod(e: &Expr, num: &mut Vec<Expr>, den: &mut Vec<Expr>, coeff: &mut Rational) {
    match e {
        Expr::Mul(a, b) => {
            flatten_prod(a, num, den, coeff);
            flatten_prod(b, num, den, coeff);
        }
        Expr::Div(a, b) => {
            flatten_prod(a, num, den, coeff);
            let mut c2 = Rational::int(1);
            flatten_prod(b, den, num, &mut c2);
            *coeff = Rational::new(coeff.num * c2.den, coeff.den * c2.num);
        }
        Expr::Num(r) => *coeff = Rational::new(coeff.num * r.num, coeff.den * r.den),
        Expr::Neg(a) => {
            *coeff = Rational::new(-coeff.num, coeff.den);
            flatten_prod(a, num, den, coeff);
        }
        Expr::Pow(b, x) => match &**x {
            Expr::Num(r) if r.num < 0 => {
                let p = Rational::new(-r.num, r.den);
                if p == Rational::int(1) {
                    den.push((**b).clone());
                } else {
                    den.push(Expr::pow((**b).clone(), Expr::Num(p)));
                }
            }
            Expr::Neg(inner) => match &**inner {
                Expr::Num(r) if *r == Rational::int(1) => den.push((**b).clone()),
                other => den.push(Expr::pow((**b).clone(), other.clone())),
            },
            _ => num.push(e.clone()),
        },
        other => num.push(other.clone()),
    }
}

fn factor(e: &Expr) -> String {
    match e {
        Expr::Add(..) | Expr::Sub(..) | Expr::Neg(..) => format!("\\left({}\\right)", latex(e)),
        _ => latex(e),
    }
}

fn product(num: &[Expr]) -> String {
    num.iter().map(factor).collect::<Vec<_>>().join(" ")
}

/// LaTeX for an expression.
pub fn latex(e: &Expr) -> String {
    let mut terms = Vec::new();
    flatten_sum(e, false, &mut terms);
    if terms.len() > 1 {
        let mut s = String::new();
        for (i, (neg, t)) in terms.iter().enumerate() {
            let (tn, body) = term(t);
            let negative = *neg != tn;
            if i == 0 {
                if negative {
                    s.push('-');
                }
            } else {
                s.push_str(if negative { " - " } else { " + " });
            }
            s.push_str(&body);
        }
        return s;
    }
    let (neg, t) = &terms[0];
    let (tn, body) = term(t);
    if *neg != tn { format!("-{body}") } else { body }
}

/// A single term: returns (negative, magnitude LaTeX).
fn term(e: &Expr) -> (bool, String) {
    match e {
        Expr::Mul(..) | Expr::Div(..) | Expr::Pow(..) | Expr::Num(_) | Expr::Neg(_) => {
            let (mut num, mut den, mut c) = (vec![], vec![], Rational::int(1));
            flatten_prod(e, &mut num, &mut den, &mut c);
            let neg = c.num < 0;
            let c = Rational::new(c.num.abs(), c.den);
            if den.is_empty()
                && num.len() == 1
                && c == Rational::int(1)
                && !matches!(e, Expr::Mul(..) | Expr::Div(..))
            {
                if let Expr::Pow(b, x) = &num[0] {
                    let base = match &**b {
                        Expr::Sym { .. } | Expr::Num(_) => latex(b),
                        Expr::Call { name, args, .. }
                            if matches!(name.as_str(), "sin" | "cos" | "tan") =>
                        {
                            return (
                                neg,
                                format!(
                                    "\\{name}^{{{}}}\\left({}\\right)",
                                    latex(x),
                                    latex(&args[0])
                                ),
                            );
                        }
                        _ => format!("\\left({}\\right)", latex(b)),
                    };
                    if let Expr::Num(r) = &**x {
                        if *r == Rational::new(1, 2) {
                            return (neg, format!("\\sqrt{{{}}}", latex(b)));
                        }
                    }
                    return (neg, format!("{base}^{{{}}}", latex(x)));
                }
            }
            let numer = product(&num);
            let coeff = if c == Rational::int(1) {
                String::new()
            } else {
                rational(c)
            };
            if den.is_empty() {
                let s = match (coeff.is_empty(), numer.is_empty()) {
                    (true, true) => "1".into(),
                    (true, false) => numer,
                    (false, true) => coeff,
                    (false, false) => format!("{coeff} {numer}"),
                };
                (neg, s)
            } else {
                // Fold the rational coefficient into the fraction: 3/5 · b/c = (3 b)/(5 c).
                let mut top = if c.num == 1 {
                    String::new()
                } else {
                    c.num.to_string()
                };
                if !numer.is_empty() {
                    if !top.is_empty() {
                        top.push(' ');
                    }
                    top.push_str(&numer);
                }
                if top.is_empty() {
                    top = "1".into();
                }
                let mut bottom = if c.den == 1 {
                    String::new()
                } else {
                    format!("{} ", c.den)
                };
                bottom.push_str(&product(&den));
                (neg, format!("\\frac{{{top}}}{{{bottom}}}"))
            }
        }
        Expr::Sym { name, .. } => (false, symbol(name)),
        Expr::Call { name, args, .. } => {
            let a = latex(&args[0]);
            let s = match name.as_str() {
                "sqrt" => format!("\\sqrt{{{a}}}"),
                "log" => format!("\\ln\\left({a}\\right)"),
                f => format!("\\{f}\\left({a}\\right)"),
            };
            (false, s)
        }
        Expr::Add(..) | Expr::Sub(..) => (false, format!("\\left({}\\right)", latex(e))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::parse;

    #[test]
    fn symbols() {
        assert_eq!(symbol("theta1"), "\\theta_{1}");
        assert_eq!(symbol("m_H"), "m_{H}");
        assert_eq!(symbol("theta1_dot"), "\\dot{\\theta}_{1}");
        assert_eq!(symbol("gamma"), "\\gamma");
        assert_eq!(symbol("x"), "x");
    }

    #[test]
    fn expressions() {
        assert_eq!(latex(&parse("a - 2*b*c^-1").unwrap()), "a - \\frac{2 b}{c}");
        assert_eq!(
            latex(&parse("-x^2 + sin(y)^2").unwrap()),
            "-x^{2} + \\sin^{2}\\left(y\\right)"
        );
        assert_eq!(
            latex(&parse("1/2*m*(a+b)").unwrap()),
            "\\frac{1}{2} m \\left(a + b\\right)"
        );
    }
}

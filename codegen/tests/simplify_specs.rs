//! The simplifier on the bundled specs: hand-derived compact forms of pw and compass compared
//! symbolically (canonical forms equal), and every derived expression of every spec simplified
//! with its built-in check. Run with `--features symbolic -- --test-threads=1`.
#![cfg(feature = "symbolic")]

use std::path::PathBuf;
use std::time::Instant;

use gaitlab_codegen::derive::{Equations, derive};
use gaitlab_codegen::simplify::equations::labelled_atoms;
use gaitlab_codegen::simplify::{Simplifier, canonical};
use gaitlab_codegen::symbolic::Bridge;
use gaitlab_codegen::{Model, expr, load};
use symbolica::atom::{Atom, AtomCore, AtomView};

const SPECS: [&str; 8] = [
    "compass",
    "pw",
    "simplest",
    "slip",
    "slpw",
    "kneed",
    "roundfoot",
    "torso",
];

fn spec_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../../specs/{name}.toml"))
}

struct Derived {
    model: Model,
    bridge: Bridge,
    eq: Equations,
    simplifier: Simplifier,
}

fn derived(name: &str) -> Derived {
    let model = load(&spec_path(name)).expect("bundled spec loads");
    let bridge = Bridge::new(&model);
    let eq = derive(&model, &bridge);
    let simplifier = Simplifier::new(&model, &bridge);
    Derived {
        model,
        bridge,
        eq,
        simplifier,
    }
}

impl Derived {
    /// A hand-written expression in the spec's names, through codegen's own parser.
    fn hand(&self, src: &str) -> Atom {
        self.bridge
            .atom(&expr::parse(src).unwrap_or_else(|e| panic!("`{src}`: {e:?}")))
    }

    fn coord(&self, name: &str) -> usize {
        self.model
            .coords
            .iter()
            .position(|c| c.name == name)
            .unwrap_or_else(|| panic!("no coordinate `{name}`"))
    }

    /// Simplifies `derived` and asserts it equals the hand form symbolically and prints no
    /// longer than the derived form.
    fn assert_simplifies_to(&self, what: &str, derived: &Atom, hand: &str) {
        let _checked = self.simplified_as(what, derived, hand);
    }

    fn simplified_as(&self, what: &str, derived: &Atom, hand: &str) -> Atom {
        let s = self
            .simplifier
            .simplify(derived)
            .unwrap_or_else(|e| panic!("{what}: {e}"));
        let hand_atom = self.hand(hand);
        assert_eq!(
            canonical(&s),
            canonical(&hand_atom),
            "{what}: simplified `{s}` is not `{hand}`"
        );
        assert!(
            s.to_string().len() <= derived.to_string().len(),
            "{what}: `{s}` is longer than the derived `{derived}`"
        );
        s
    }

    /// As [`Self::assert_simplifies_to`], and the result has no more top-level terms than the
    /// hand form (the examples, which are single products or short sums).
    fn assert_compact(&self, what: &str, derived: &Atom, hand: &str) {
        let s = self.simplified_as(what, derived, hand);
        assert!(
            terms(&s) <= terms(&self.hand(hand)),
            "{what}: `{s}` has more terms than `{hand}`"
        );
    }
}

fn terms(a: &Atom) -> usize {
    match a.as_view() {
        AtomView::Add(s) => s.iter().count(),
        _ => 1,
    }
}

// pw (specs/pw.toml), derived by hand. The stance foot, a circle of radius R_1, rolls: its centre
// is at (x + R_1 θ₁, y + R_1) and a point at height h on the stance leg (measured from the leg's
// end, along the leg at angle θ₁ from the slope normal) is at
//   P(h) = (x + R_1 θ₁ + (h − R_1) sin θ₁,  y + R_1 + (h − R_1) cos θ₁)
// (hip: h = L, mass m_H; stance leg mass: h = a_1, m_1). The swing leg hangs from the hip at the
// absolute angle θ₁ + θ₂; its mass m_2 sits L − a_2 below the hip along it:
//   P₂ = P(L) − (L − a_2) (sin(θ₁ + θ₂), cos(θ₁ + θ₂)).
// With M_jk = Σ m ∂_j P · ∂_k P (thesis 3.17), d = L − a_2, c₁₂ = cos(θ₁ + θ₂):
//   ∂P₂/∂θ₂ = (−d c₁₂, d s₁₂)  ⇒  M_θ2θ2 = m_2 d²,  M_θ2x = −m_2 d c₁₂,  M_θ2y = m_2 d s₁₂
//   ∂P₂/∂θ₁ = (R_1 + (L − R_1) cos θ₁ − d c₁₂, −(L − R_1) sin θ₁ + d s₁₂)
//   M_θ1θ2 = m_2 d (d − R_1 c₁₂ − (L − R_1) cos θ₂)      (cos θ₁ c₁₂ + sin θ₁ s₁₂ = cos θ₂)
//   M_θ1θ1 = Σ_{stance points} m (R_1² + 2 R_1 (h − R_1) cos θ₁ + (h − R_1)²)
//            + m_2 (R_1² + 2 R_1 (L − R_1) cos θ₁ + (L − R_1)² − 2 d R_1 c₁₂ − 2 d (L − R_1) cos θ₂ + d²)
//   M_θ1x = Σ m ∂X/∂θ₁,  M_θ1y = Σ m ∂Y/∂θ₁,  M_xx = M_yy = m_H + m_1 + m_2,  M_xy = 0.
// V = Σ m g (Y cos γ − X sin γ) (thesis 3.6), so with ∂_j (Y cos γ − X sin γ):
//   stance point: ∂θ₁ → −(h − R_1) sin(θ₁ + γ) − R_1 sin γ;  swing mass adds d sin(θ₁ + θ₂ + γ)
//   V′_θ2 = g m_2 d sin(θ₁ + θ₂ + γ),  V′_x = −g (m_H + m_1 + m_2) sin γ,  V′_y = g (m_H + m_1 + m_2) cos γ.
const PW_MASS: [(&str, &str, &str); 10] = [
    (
        "theta1",
        "theta1",
        "m_H*(R_1^2 + 2*R_1*(L - R_1)*cos(theta1) + (L - R_1)^2)
         + m_1*(R_1^2 + 2*R_1*(a_1 - R_1)*cos(theta1) + (a_1 - R_1)^2)
         + m_2*(R_1^2 + 2*R_1*(L - R_1)*cos(theta1) + (L - R_1)^2
                - 2*(L - a_2)*R_1*cos(theta1 + theta2) - 2*(L - a_2)*(L - R_1)*cos(theta2) + (L - a_2)^2)",
    ),
    (
        "theta1",
        "theta2",
        "m_2*(L - a_2)*((L - a_2) - R_1*cos(theta1 + theta2) - (L - R_1)*cos(theta2))",
    ),
    (
        "theta1",
        "x",
        "m_H*(R_1 + (L - R_1)*cos(theta1)) + m_1*(R_1 + (a_1 - R_1)*cos(theta1))
         + m_2*(R_1 + (L - R_1)*cos(theta1) - (L - a_2)*cos(theta1 + theta2))",
    ),
    (
        "theta1",
        "y",
        "-m_H*(L - R_1)*sin(theta1) - m_1*(a_1 - R_1)*sin(theta1)
         + m_2*(-(L - R_1)*sin(theta1) + (L - a_2)*sin(theta1 + theta2))",
    ),
    ("theta2", "theta2", "m_2*(L - a_2)^2"),
    ("theta2", "x", "-m_2*(L - a_2)*cos(theta1 + theta2)"),
    ("theta2", "y", "m_2*(L - a_2)*sin(theta1 + theta2)"),
    ("x", "x", "m_H + m_1 + m_2"),
    ("x", "y", "0"),
    ("y", "y", "m_H + m_1 + m_2"),
];

const PW_GRAD_V: [(&str, &str); 4] = [
    (
        "theta1",
        "g*(-(m_H*(L - R_1) + m_1*(a_1 - R_1) + m_2*(L - R_1))*sin(theta1 + gamma)
            - (m_H + m_1 + m_2)*R_1*sin(gamma) + m_2*(L - a_2)*sin(theta1 + theta2 + gamma))",
    ),
    ("theta2", "g*m_2*(L - a_2)*sin(theta1 + theta2 + gamma)"),
    ("x", "-g*(m_H + m_1 + m_2)*sin(gamma)"),
    ("y", "g*(m_H + m_1 + m_2)*cos(gamma)"),
];

#[test]
fn pw_mass_matrix_matches_the_hand_derivation() {
    let d = derived("pw");
    for (j, k, hand) in PW_MASS {
        let (j, k) = (d.coord(j), d.coord(k));
        let what = format!("M[{j}][{k}]");
        d.assert_simplifies_to(&what, &d.eq.mass[j][k], hand);
        d.assert_simplifies_to(&what, &d.eq.mass[k][j], hand);
        if j == d.coord("theta2") {
            // The examples: M_θ2θ2 = m_2 (L − a_2)², M_θ2x = −m_2 (L − a_2) cos(θ₁ + θ₂).
            d.assert_compact(&what, &d.eq.mass[j][k], hand);
        }
        if j == d.coord("theta2") {
            // The examples: M_θ2θ2 = m_2 (L − a_2)², M_θ2x = −m_2 (L − a_2) cos(θ₁ + θ₂).
            d.assert_compact(&what, &d.eq.mass[j][k], hand);
        }
    }
}

#[test]
fn pw_potential_gradient_matches_the_hand_derivation() {
    let d = derived("pw");
    for (j, hand) in PW_GRAD_V {
        let j = d.coord(j);
        d.assert_simplifies_to(&format!("V'[{j}]"), &d.eq.grad_v[j], hand);
    }
}

#[test]
fn pw_hip_is_compact() {
    let d = derived("pw");
    let hip = d
        .model
        .points
        .iter()
        .position(|p| p.name == "hip")
        .expect("pw has a hip point");
    let value = &d.eq.points[hip].value;
    d.assert_compact("hip X", &value[0], "x + R_1*theta1 + (L - R_1)*sin(theta1)");
    d.assert_compact("hip Y", &value[1], "y + R_1 + (L - R_1)*cos(theta1)");
}

// Goswami, Thuilot & Espiau (1998), compass gait with point feet: hip mass m_H, leg masses m at
// distance a from the foot and b from the hip, l = a + b. With the absolute angles θ_s (stance
// leg) and θ_ns (swing leg), both measured from the slope normal and oriented foot to hip, the
// hip moves with l θ̇_s (cos θ_s, −sin θ_s) and the swing mass with that minus
// b θ̇_ns (cos θ_ns, −sin θ_ns), so
//   T = ½ ((m_H + m) l² + m a²) θ̇_s² − m l b cos(θ_s − θ_ns) θ̇_s θ̇_ns + ½ m b² θ̇_ns²,
// i.e. Goswami's M(θ) = [[m b², −m l b cos(θ_s − θ_ns)], [−m l b cos(θ_s − θ_ns),
// (m_H + m) l² + m a²]] in the order (θ_ns, θ_s). The spec's coordinates are θ₁ = θ_s and
// θ₂ = θ_ns − θ_s, so θ̇_abs = T θ̇ with T = [[1, 0], [1, 1]] and M_spec = Tᵀ M_G T:
//   M_θ1θ1 = G_ss + 2 G_s,ns + G_ns,ns = (m_H + m) l² + m a² − 2 m l b cos θ₂ + m b²
//   M_θ1θ2 = G_s,ns + G_ns,ns          = m b² − m l b cos θ₂
//   M_θ2θ2 = G_ns,ns                   = m b²
// Spec names: mH = m_H, m, a, b, and L = a + b = l (a derived parameter, substituted here).
#[test]
fn compass_mass_matrix_is_goswamis() {
    let d = derived("compass");
    let l = d.hand("L");
    let a_plus_b = d.hand("a + b");
    let goswami = [
        (
            "theta1",
            "theta1",
            "(mH + m)*(a + b)^2 + m*a^2 - 2*m*(a + b)*b*cos(theta2) + m*b^2",
        ),
        ("theta1", "theta2", "m*b^2 - m*(a + b)*b*cos(theta2)"),
        ("theta2", "theta2", "m*b^2"),
    ];
    for (j, k, hand) in goswami {
        let (j, k) = (d.coord(j), d.coord(k));
        let s = d
            .simplifier
            .simplify(&d.eq.mass[j][k])
            .unwrap_or_else(|e| panic!("M[{j}][{k}]: {e}"));
        let in_goswamis_parameters = s.replace(l.clone()).with(a_plus_b.clone());
        assert_eq!(
            canonical(&in_goswamis_parameters),
            canonical(&d.hand(hand)),
            "M[{j}][{k}] = `{s}` is not Goswami's `{hand}`"
        );
    }
}

/// Every expression of every field of the derived equations of every bundled spec simplifies,
/// passing the built-in numerical and symbolic check; prints the time per spec.
#[test]
fn every_derived_expression_of_every_spec_simplifies() {
    for name in SPECS {
        let start = Instant::now();
        let d = derived(name);
        let derivation = start.elapsed().as_secs_f64();
        let start = Instant::now();
        let atoms = labelled_atoms(&d.eq);
        let (mut before, mut after) = (0, 0);
        for (label, a) in &atoms {
            let s = d
                .simplifier
                .simplify(a)
                .unwrap_or_else(|e| panic!("{name} {label}: {e}"));
            before += a.to_string().len();
            after += s.to_string().len();
        }
        let seconds = start.elapsed().as_secs_f64();
        eprintln!(
            "{name}: {} expressions, derivation {derivation:.3} s, simplification {seconds:.3} s, \
             printed length {before} -> {after} characters",
            atoms.len()
        );
    }
}

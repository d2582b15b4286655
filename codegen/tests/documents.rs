//! The equations documents from the simplifier: every bundled spec generates (every documented
//! expression simplified and checked; the time is printed, not asserted), and pw's document
//! shows the compact forms and the impact matrices of thesis 3.34. The documents
//! themselves are snapshot-tested by the committed models/*.md (tests/bootstrap.rs of the root
//! crate regenerates and compares them). Run with `--features symbolic -- --test-threads=1`.
#![cfg(feature = "symbolic")]

use std::path::PathBuf;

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

fn generate(name: &str) -> gaitlab_codegen::Generated {
    gaitlab_codegen::generate(&spec_path(name), &format!("specs/{name}.toml"))
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Every spec derives, simplifies and checks its document, and the document is the committed
/// models/NAME.md. The time per spec is printed: a benchmark figure, not a test (a wall-clock
/// limit here failed CI on a loaded machine, kneed in 2.01 s against 2 s, on 2026-12-21);
/// derivation times are measured in docs/build.md and docs/performance.md. The specs are
/// derived here in the reverse of the build script's (alphabetical) order, from which the
/// committed copies come: a document that depended on which specs were derived before it in
/// the process (symbolica orders printed terms by symbol creation) would differ.
#[test]
fn every_spec_generates_its_committed_document() {
    let models = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models");
    let mut names = SPECS.to_vec();
    names.sort_unstable();
    for name in names.into_iter().rev() {
        let g = generate(name);
        eprintln!(
            "{name}: derived, simplified and emitted in {:.3} s; document {} characters",
            g.seconds,
            g.doc.len()
        );
        if let Some(dir) = std::env::var_os("GAITLAB_DOC_DIR") {
            std::fs::write(PathBuf::from(dir).join(format!("{name}.md")), &g.doc).unwrap();
        }
        let committed = std::fs::read_to_string(models.join(format!("{name}.md"))).unwrap();
        assert!(
            g.doc == committed,
            "{name}: the document differs from models/{name}.md (re-bless, or it depends on the derivation order)"
        );
    }
}

mod pw_impact {
    //! pw's impact matrices (thesis 3.34) against the conservation laws they come from (thesis
    //! 3.28–3.29), written here from the body positions, and against entries derived by hand.
    use gaitlab_codegen::derive::derive;
    use gaitlab_codegen::impact::impact_matrices;
    use gaitlab_codegen::simplify::equivalent;
    use gaitlab_codegen::symbolic::Bridge;
    use gaitlab_codegen::{expr, load};
    use symbolica::atom::Atom;

    /// `r × w = r_x w_y − r_y w_x` in the plane.
    fn cross(r: [&Atom; 2], w: [&Atom; 2]) -> Atom {
        r[0] * w[1] - r[1] * w[0]
    }

    #[test]
    fn rows_are_the_conserved_angular_momenta_and_the_hand_entries() {
        let m = load(&super::spec_path("pw")).unwrap();
        let br = Bridge::new(&m);
        let eq = derive(&m, &br);
        let all = impact_matrices(&m, &eq, &br, 0).expect("pw's heel strike has the 3.34 form");
        assert_eq!(all.len(), 1);
        let im = &all[0];
        let theta = [0, 1];
        assert_eq!(im.free_before, theta);
        assert_eq!(im.free_after, theta);
        let body = |name: &str| {
            let b = m.bodies.iter().find(|b| b.name == name).unwrap();
            (br.atom(&b.mass), [br.atom(&b.x), br.atom(&b.y)])
        };
        let point = |name: &str| {
            let p = m.points.iter().position(|p| p.name == name).unwrap();
            eq.points[p].value.clone()
        };
        let contact = point("swing_contact");
        let (_, hip) = body("hip");
        let bodies: Vec<(Atom, [Atom; 2])> = ["hip", "leg_1", "leg_2"].map(body).into();
        for (col, &p) in im.free_before.iter().enumerate() {
            // Thesis 3.28/3.35: the whole walker's angular momentum about the new contact P_c;
            // the θ₁ momentum of the relabelled coordinates is its negative (the rolling stance
            // foot turns about P_c, clockwise for a growing θ₁).
            let about_contact = bodies.iter().fold(Atom::num(0), |s, (mass, pos)| {
                let r = [&pos[0] - &contact[0], &pos[1] - &contact[1]];
                let w = [br.d(&pos[0], p), br.d(&pos[1], p)];
                s + mass * cross([&r[0], &r[1]], [&w[0], &w[1]])
            });
            assert!(
                equivalent(&im.q_minus[0][col], &-about_contact),
                "Q-[θ1][{col}] is not minus the angular momentum about the new contact"
            );
            // Thesis 3.29/3.37: the trailing leg (the pre-impact stance leg) about the hip.
            let (m1, leg1) = &bodies[1];
            let r = [&leg1[0] - &hip[0], &leg1[1] - &hip[1]];
            let w = [br.d(&leg1[0], p), br.d(&leg1[1], p)];
            let about_hip = m1 * cross([&r[0], &r[1]], [&w[0], &w[1]]);
            assert!(
                equivalent(&im.q_minus[1][col], &-about_hip),
                "Q-[θ2][{col}] is not minus the trailing leg's angular momentum about the hip"
            );
        }
        // By hand (derivation in docs/models.md, "PW impact matrices"): d₁ = L − a₁, φ = θ₁ + θ₂.
        let hand = |s: &str| br.atom(&expr::parse(s).unwrap());
        let cases = [
            (
                &im.q_minus[0][1],
                "-m_2*(L - a_2)*(a_2 - R_2 + R_2*cos(theta1 + theta2))",
            ),
            (
                &im.q_minus[1][0],
                "-m_1*(L - a_1)*(a_1 - R_1 + R_1*cos(theta1))",
            ),
            (&im.q_minus[1][1], "0"),
            (&im.q_plus[1][1], "m_1*(L - a_1)^2"),
            (
                &im.q_plus[0][1],
                "m_1*(L - a_1)*(L - a_1 - R_2*cos(theta1) - (L - R_2)*cos(theta2))",
            ),
            (
                &im.q_plus[0][0],
                "m_H*(R_2^2 + 2*R_2*(L - R_2)*cos(theta1 + theta2) + (L - R_2)^2)
                 + m_2*(R_2^2 + 2*R_2*(a_2 - R_2)*cos(theta1 + theta2) + (a_2 - R_2)^2)
                 + m_1*(R_2^2 + 2*R_2*(L - R_2)*cos(theta1 + theta2) + (L - R_2)^2
                        - 2*(L - a_1)*R_2*cos(theta1) - 2*(L - a_1)*(L - R_2)*cos(theta2)
                        + (L - a_1)^2)",
            ),
        ];
        for (k, (derived, h)) in cases.into_iter().enumerate() {
            assert!(equivalent(derived, &hand(h)), "hand entry {k}: `{h}`");
        }
        assert!(
            equivalent(&im.q_plus[0][1], &im.q_plus[1][0]),
            "Q+ is symmetric"
        );
    }
}

/// A walker whose impact matrices are long (legs of three segments in relative link angles:
/// 2 946 terms expanded, against 658 for two segments) gets them as the product
/// `M(q⁺) ∂q⁺/∂q⁻` with the relabelling's Jacobian simplified, instead of simplified entries;
/// the bundled walkers keep their entries (the committed documents above).
#[test]
fn long_impact_matrices_are_printed_as_products() {
    let spec =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../bench/nlink/specs/nlink6.toml");
    let g = gaitlab_codegen::generate(&spec, "bench/nlink/specs/nlink6.toml").unwrap();
    let resets = &g.doc[g.doc.find("## Resets").expect("a resets section")..];
    assert!(
        resets.contains("so they are given as the products they are"),
        "{resets}"
    );
    assert!(!resets.contains("$$Q^{-}_"), "{resets}");
    // The swing contact becomes the stance contact: x⁺ depends on every link angle.
    let jacobian_entries = resets.matches("$$\\frac{\\partial x^{+}}").count();
    assert_eq!(jacobian_entries, 6, "{resets}");
    eprintln!("nlink6: derived in {:.3} s", g.seconds);
}

/// The bridge keeps sin and cos of a sum as one harmonic of the normalised linear combination
/// (`Bridge::trig`): a chain's frame angles, `φ₁ + (φ₂ − φ₁) + …` in absolute link angles and
/// `θ₁ + … + θₖ` in relative ones, used to be expanded by the addition theorems term by term
/// (the 6-link swing contact's x had 44 078 characters in absolute angles, its J̇ q̇ 4.5
/// million). The swing contact of either 6-link walker is its base plus one sine per link, and
/// its J̇ q̇ at most one term per pair of rates and link.
#[test]
fn chain_kinematics_keep_one_harmonic_per_link() {
    use gaitlab_codegen::derive::derive;
    use gaitlab_codegen::symbolic::Bridge;
    use symbolica::atom::{AtomCore, AtomView};
    let terms = |a: &symbolica::atom::Atom| match a.expand().as_view() {
        AtomView::Add(s) => s.iter().count(),
        _ => 1,
    };
    for name in ["nlink6a", "nlink6"] {
        let spec = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join(format!("../../bench/nlink/specs/{name}.toml"));
        let m = gaitlab_codegen::load(&spec).unwrap();
        let br = Bridge::new(&m);
        let eq = derive(&m, &br);
        let p = m
            .points
            .iter()
            .position(|p| p.name == "swing_contact")
            .unwrap();
        let contact = &eq.points[p];
        assert_eq!(
            terms(&contact.value[0]),
            7,
            "{name}: x = {}",
            contact.value[0]
        );
        assert!(
            terms(&contact.bias[0]) <= 6 * 6 * 6,
            "{name}: {} terms",
            terms(&contact.bias[0])
        );
    }
}

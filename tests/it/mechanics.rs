//! The derived equations: structure (symmetry, skew-symmetry, thesis form of N), a hand-derived
//! closed form, and the point-foot limit of the rolling foot.

use crate::common::{Rng, assert_close, walker};
use gaitlab::models::{ModelVisitor, compass::Compass, pw::Pw, simplest::Simplest};
use gaitlab_runtime::model::{LegAssignment, Model};
use gaitlab_runtime::scalar::{Dual, Scalar};
use gaitlab_runtime::walker::Walker;

const K: usize = 8;

fn random_state(rng: &mut Rng, n: usize) -> (Vec<f64>, Vec<f64>) {
    (
        (0..n).map(|_| rng.range(-0.6, 0.6)).collect(),
        (0..n).map(|_| rng.range(-2.0, 2.0)).collect(),
    )
}

/// M symmetric; Ṁ − 2N skew-symmetric; N q̇ equals the product of the thesis form (3.22)
/// N_ij = Σ_n ∂M_in/∂q_j q̇_n − ½ Σ_n ∂M_jn/∂q_i q̇_n.
fn check_structure<M: Model>(w: &Walker<M>, seed: u64) {
    let n = w.nq();
    assert!(n <= K);
    let mut rng = Rng(seed);
    for legs in [LegAssignment::A_STANCE, LegAssignment::B_STANCE] {
        let b = w.bound(legs);
        for _ in 0..20 {
            let (q, qd) = random_state(&mut rng, n);
            let mut m = vec![0.0; n * n];
            w.model.mass_matrix(b, &q, &mut m);
            // dM/dq_k via duals: qd[k] along the k-th infinitesimal.
            let qk: Vec<Dual<K>> = q
                .iter()
                .enumerate()
                .map(|(i, &v)| Dual::var(v, i))
                .collect();
            let mut md = vec![Dual::<K>::cst(0.0); n * n];
            w.model.mass_matrix(b, &qk, &mut md);
            let mut nmat = vec![0.0; n * n];
            w.model.coriolis_matrix(b, &q, &qd, &mut nmat);
            let scale = m.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            for i in 0..n {
                for j in 0..n {
                    assert_close(m[i * n + j], m[j * n + i], 1e-14, "M symmetric");
                    let mdot_ij: f64 = (0..n).map(|k| md[i * n + j].eps[k] * qd[k]).sum();
                    let mdot_ji: f64 = (0..n).map(|k| md[j * n + i].eps[k] * qd[k]).sum();
                    let s_ij = mdot_ij - 2.0 * nmat[i * n + j];
                    let s_ji = mdot_ji - 2.0 * nmat[j * n + i];
                    assert!(
                        (s_ij + s_ji).abs() < 1e-11 * scale.max(1.0),
                        "{}: (Mdot - 2N) not skew at ({i},{j}): {s_ij} vs {s_ji}",
                        w.info.name
                    );
                }
            }
            for i in 0..n {
                let nqd: f64 = (0..n).map(|j| nmat[i * n + j] * qd[j]).sum();
                let mut thesis = 0.0;
                for j in 0..n {
                    let mut nij = 0.0;
                    for k in 0..n {
                        nij += md[i * n + k].eps[j] * qd[k] - 0.5 * md[j * n + k].eps[i] * qd[k];
                    }
                    thesis += nij * qd[j];
                }
                assert!(
                    (nqd - thesis).abs() < 1e-11 * scale.max(1.0),
                    "{}: N q̇ {nqd} vs thesis (3.22) {thesis}",
                    w.info.name
                );
            }
        }
    }
}

#[test]
fn mass_matrix_symmetric_and_coriolis_in_christoffel_form() {
    check_structure(
        &walker(Pw, &[("mu_B", 4.5), ("beta_B", 0.8), ("R_B", 0.2)]),
        1,
    );
    check_structure(&walker(Compass, &[]), 2);
    check_structure(&walker(Simplest, &[("beta", 0.3)]), 3);
}

/// Goswami et al. (1998), derived by hand for these coordinates: hip mass mH, leg masses m at a
/// from the foot and b = L − a from the hip, absolute leg angles θ1 and φ = θ1 + θ2 from the
/// slope normal. In (θ1, φ): M = [[mH L² + m a² + m L², −m L b cos θ2], [·, m b²]]; with
/// φ = θ1 + θ2 (T = [[1,0],[1,1]], M = Tᵀ M_abs T), V = g (mH L + m a + m L) cos(θ1 + γ)
/// − g m b cos(θ1 + θ2 + γ), and Christoffel N = [[s θ̇2, s (θ̇1 + θ̇2)], [−s θ̇1, 0]] with
/// s = m L b sin θ2.
fn closed_form(
    mh: f64,
    m: f64,
    a: f64,
    b: f64,
    g: f64,
    gamma: f64,
    q: &[f64],
    qd: &[f64],
) -> ([f64; 4], [f64; 4], [f64; 2]) {
    let l = a + b;
    let (t1, t2) = (q[0], q[1]);
    let c2 = t2.cos();
    let m11 = mh * l * l + m * a * a + m * l * l - 2.0 * m * l * b * c2 + m * b * b;
    let m12 = -m * l * b * c2 + m * b * b;
    let m22 = m * b * b;
    let s = m * l * b * t2.sin();
    let n = [s * qd[1], s * (qd[0] + qd[1]), -s * qd[0], 0.0];
    let v1 =
        -g * (mh * l + m * a + m * l) * (t1 + gamma).sin() + m * g * b * (t1 + t2 + gamma).sin();
    let v2 = m * g * b * (t1 + t2 + gamma).sin();
    ([m11, m12, m12, m22], n, [v1, v2])
}

fn check_closed_form<M: Model>(w: &Walker<M>, mh: f64, m: f64, a: f64, b: f64, g: f64, gamma: f64) {
    let n = w.nq();
    let bd = w.bound(LegAssignment::A_STANCE);
    let mut rng = Rng(7);
    for _ in 0..50 {
        let (q, qd) = random_state(&mut rng, n);
        let (mc, nc, vc) = closed_form(mh, m, a, b, g, gamma, &q, &qd);
        let mut mm = vec![0.0; n * n];
        let mut nn = vec![0.0; n * n];
        let mut vv = vec![0.0; n];
        w.model.mass_matrix(bd, &q, &mut mm);
        w.model.coriolis_matrix(bd, &q, &qd, &mut nn);
        w.model.potential_gradient(bd, &q, &mut vv);
        for i in 0..2 {
            for j in 0..2 {
                assert!(
                    (mm[i * n + j] - mc[i * 2 + j]).abs() < 1e-12,
                    "{} M[{i}{j}] {} vs {}",
                    w.info.name,
                    mm[i * n + j],
                    mc[i * 2 + j]
                );
                assert!(
                    (nn[i * n + j] - nc[i * 2 + j]).abs() < 1e-12,
                    "{} N[{i}{j}] {} vs {}",
                    w.info.name,
                    nn[i * n + j],
                    nc[i * 2 + j]
                );
            }
            assert!(
                (vv[i] - vc[i]).abs() < 1e-12,
                "{} V'[{i}] {} vs {}",
                w.info.name,
                vv[i],
                vc[i]
            );
        }
    }
}

#[test]
fn compass_gait_matches_the_goswami_closed_form() {
    // Goswami et al. 1998: mH = 10 kg, m = 5 kg, a = b = 0.5 m, g = 9.8, slope 3 deg.
    let gamma = 3f64.to_radians();
    check_closed_form(&walker(Compass, &[]), 10.0, 5.0, 0.5, 0.5, 9.8, gamma);
    // The same walker through the thesis parametrisation with point feet.
    let pw = walker(
        Pw,
        &[
            ("M", 20.0),
            ("mu_A", 2.0),
            ("mu_B", 2.0),
            ("beta_A", 1.0),
            ("beta_B", 1.0),
            ("R_A", 0.0),
            ("R_B", 0.0),
            ("g", 9.8),
            ("gamma", gamma),
        ],
    );
    check_closed_form(&pw, 10.0, 5.0, 0.5, 0.5, 9.8, gamma);
    // An unequal walker exercises a ≠ b.
    let c = walker(
        Compass,
        &[
            ("mH", 7.0),
            ("m", 2.0),
            ("a", 0.3),
            ("b", 0.6),
            ("g", 9.81),
            ("gamma", 0.01),
        ],
    );
    check_closed_form(&c, 7.0, 2.0, 0.3, 0.6, 9.81, 0.01);
}

/// With R = 0 the rolling foot of the thesis walker reduces exactly to the point foot.
#[test]
fn rolling_foot_with_zero_radius_is_the_point_foot() {
    let gamma = 0.02;
    let pw = walker(
        Pw,
        &[
            ("M", 20.0),
            ("mu_A", 2.0),
            ("mu_B", 2.0),
            ("beta_A", 1.0),
            ("beta_B", 1.0),
            ("R_A", 0.0),
            ("R_B", 0.0),
            ("g", 9.81),
            ("gamma", gamma),
        ],
    );
    let cg = walker(Compass, &[("g", 9.81), ("gamma", gamma)]);
    let (bp, bc) = (
        pw.bound(LegAssignment::A_STANCE),
        cg.bound(LegAssignment::A_STANCE),
    );
    let mut rng = Rng(11);
    let n = 4;
    for _ in 0..50 {
        let (q, qd) = random_state(&mut rng, n);
        let (mut m1, mut m2) = (vec![0.0; 16], vec![0.0; 16]);
        let (mut n1, mut n2) = (vec![0.0; 16], vec![0.0; 16]);
        let (mut v1, mut v2) = (vec![0.0; 4], vec![0.0; 4]);
        pw.model.mass_matrix(bp, &q, &mut m1);
        cg.model.mass_matrix(bc, &q, &mut m2);
        pw.model.coriolis_matrix(bp, &q, &qd, &mut n1);
        cg.model.coriolis_matrix(bc, &q, &qd, &mut n2);
        pw.model.potential_gradient(bp, &q, &mut v1);
        cg.model.potential_gradient(bc, &q, &mut v2);
        for i in 0..16 {
            assert!(
                (m1[i] - m2[i]).abs() < 1e-12 && (n1[i] - n2[i]).abs() < 1e-12,
                "entry {i}"
            );
        }
        for i in 0..4 {
            assert!((v1[i] - v2[i]).abs() < 1e-12, "V' {i}");
        }
        assert!(
            (pw.model.kinetic_energy(bp, &q, &qd) - cg.model.kinetic_energy(bc, &q, &qd)).abs()
                < 1e-12
        );
        assert!(
            (pw.model.potential_energy(bp, &q) - cg.model.potential_energy(bc, &q)).abs() < 1e-12
        );
    }
}

/// Thesis eqs 3.2–3.4: the stance foot's contact point lies on the ground at the arc length
/// R θ1 from the step origin.
#[test]
fn rolling_contact_point_follows_the_arc_length() {
    let w = walker(Pw, &[("R_A", 0.25)]);
    let info = w.info;
    let b = w.bound(LegAssignment::A_STANCE);
    let sc = info.point_index("stance_contact").unwrap();
    let hip = info.point_index("hip").unwrap();
    for &t1 in &[-0.5, -0.1, 0.0, 0.3, 0.7] {
        let q = [t1, 0.2, 1.5, 0.0];
        let mut c = [0.0; 2];
        w.model.point(sc, b, &q, &mut c);
        assert_close(c[0], 1.5 + 0.25 * t1, 1e-14, "contact x");
        assert!(c[1].abs() < 1e-15, "contact on the ground");
        // The hip is at height R + (L − R) cos θ1 above the ground (circle centre at height R).
        let mut h = [0.0; 2];
        w.model.point(hip, b, &q, &mut h);
        assert_close(h[1], 0.25 + 0.75 * t1.cos(), 1e-14, "hip height");
        assert_close(h[0], 1.5 + 0.25 * t1 + 0.75 * t1.sin(), 1e-14, "hip x");
    }
}

struct Structure;
impl ModelVisitor for Structure {
    type Output = ();
    fn visit<M: Model>(self, m: M) {
        let w = Walker::with_defaults(m).unwrap();
        check_structure(&w, 99);
    }
}

/// Every bundled model, at its default parameters.
#[test]
fn every_bundled_model_has_a_consistent_structure() {
    for (name, _, _) in gaitlab::models::SOURCES {
        gaitlab::models::visit(name, Structure).unwrap();
    }
}

struct MaxFree;
impl ModelVisitor for MaxFree {
    type Output = (usize, usize);
    fn visit<M: Model>(self, m: M) -> (usize, usize) {
        let most = m.info().modes.iter().map(|md| md.free.len()).max();
        (M::MAX_FREE, most.unwrap_or(0))
    }
}

/// `Model::MAX_FREE` of every bundled model is its modes' largest number of free
/// coordinates: a `DynModel` compiles the model for dual numbers of at most twice that size,
/// so a smaller value would make the variational equations of the largest mode panic.
#[test]
fn every_bundled_model_declares_its_largest_free_set() {
    for (name, _, _) in gaitlab::models::SOURCES {
        let (declared, most) = gaitlab::models::visit(name, MaxFree).unwrap();
        assert_eq!(declared, most, "{name}");
    }
}

//! The spring-legged walkers of thesis chapters 4 and 5: energy conservation through every
//! mode switch, ground reaction forces (two ways), Geyer-type walking, leg symmetry, and clear
//! errors for impossible parameters.

use crate::common;

use crate::common::walker;
use gaitlab::app::{self, WalkOptions};
use gaitlab::models::{slip::Slip, slpw::Slpw};
use gaitlab_runtime::gait::{
    NewtonOptions, SectionPoint, find_fixed_point, simulate_steps_observed, with_energy,
};
use gaitlab_runtime::grf::{GrfRecorder, ground_forces};
use gaitlab_runtime::hybrid::{EventRecord, Observer, Segment, SimOptions};
use gaitlab_runtime::model::{LegAssignment, Model};
use gaitlab_runtime::ode::DenseStep;
use gaitlab_runtime::walker::{Walker, Work};

/// Records the worst energy deviation along the trajectory and across every event.
struct EnergyWatch {
    e: f64,
    worst: f64,
    events: usize,
    modes: std::collections::BTreeSet<usize>,
}

impl<M: Model> Observer<M> for EnergyWatch {
    const SEGMENTS: bool = true;
    fn segment(&mut self, seg: &Segment<'_, M>, dense: &DenseStep) {
        let n = seg.walker.nq();
        let (mut y, mut q, mut qd) = (vec![0.0; dense.dim()], vec![0.0; n], vec![0.0; n]);
        self.modes.insert(seg.mode);
        for k in 0..=8 {
            let t = dense.t0() + (dense.t1() - dense.t0()) * k as f64 / 8.0;
            dense.eval(t, &mut y);
            seg.full_state(&y, &mut q, &mut qd);
            let (kin, pot) = seg.walker.energies(seg.legs, &q, &qd);
            self.worst = self.worst.max(((kin + pot) - self.e).abs() / self.e);
        }
    }
    fn event(&mut self, rec: &EventRecord) {
        self.events += 1;
        // Kinetic energy is kept at every reset of these walkers; potential energy is
        // continuous (the configuration does not jump).
        self.worst = self.worst.max((rec.ke_plus - rec.ke_minus).abs() / self.e);
    }
}

fn check_energy<M: Model>(w: &Walker<M>) {
    let g = app::find_gait(w, &WalkOptions::default()).unwrap();
    let e = w.params[w.info.param_index("E").unwrap()];
    let mut watch = EnergyWatch {
        e,
        worst: 0.0,
        events: 0,
        modes: Default::default(),
    };
    let run = simulate_steps_observed(
        w,
        &g.fixed_point.point,
        g.period.max(2),
        &SimOptions::default(),
        &mut watch,
    )
    .unwrap();
    assert!(
        watch.events >= 4,
        "touch-downs and lift-offs: {}",
        watch.events
    );
    assert_eq!(
        watch.modes.len(),
        2,
        "both single and double support visited"
    );
    assert!(
        watch.worst < 1e-9,
        "{}: relative energy error {:e} over a period",
        w.info.name,
        watch.worst
    );
    assert_eq!(run.events.len(), watch.events);
}

#[test]
fn slip_and_slpw_conserve_energy_through_every_mode_switch() {
    check_energy(&walker(Slip, &[]));
    check_energy(&walker(
        Slip,
        &[("alpha_B", 19f64.to_radians()), ("k_B", 22000.0)],
    ));
    check_energy(&walker(Slpw, &[]));
}

/// The spring method of thesis appendix A for massless legs: the force passes through the
/// contact point and the hip, and its component along the leg is the spring force −k r.
fn appendix_a_force(contact: [f64; 2], hip: [f64; 2], leg_angle: f64, k: f64, r: f64) -> [f64; 2] {
    let (dx, dy) = (hip[0] - contact[0], hip[1] - contact[1]);
    let la = dx.atan2(dy); // line of action from the vertical (A.1)
    let axial = -k * r; // compression pushes the hip away from the foot (A.2)
    let fr = axial / (leg_angle - la).cos(); // resultant along the line of action (A.3)
    [fr * la.sin(), fr * la.cos()] // (A.4), (A.5)
}

#[test]
fn slip_forces_from_momentum_and_multipliers_match_the_spring_forces() {
    let w = walker(Slip, &[("alpha_B", 19f64.to_radians())]);
    let info = w.info;
    let g = app::find_gait(&w, &WalkOptions::default()).unwrap();
    let mut rec = GrfRecorder::new(&w);
    let run = simulate_steps_observed(
        &w,
        &g.fixed_point.point,
        2,
        &SimOptions::default(),
        &mut rec,
    )
    .unwrap();
    assert!(!run.events.is_empty());
    // Re-evaluate at states along the orbit, in both modes.
    let mut work: Work<f64> = Work::new(info);
    let (hip, sc, wc) = (
        info.point_index("hip").unwrap(),
        info.point_index("stance_contact").unwrap(),
        info.point_index("swing_contact").unwrap(),
    );
    let mut checked = [0, 0];
    for e in &run.events {
        // Just after each event: single support after lift-off, double support after touch-down.
        let (mode, legs, q, qd) = (e.next_mode, e.legs_after, &e.q_plus, &e.qd_plus);
        work.q.copy_from_slice(q);
        work.qd.copy_from_slice(qd);
        let f = ground_forces(&w, mode, legs, &mut work).unwrap();
        let b = w.bound(legs);
        let (mut h, mut c1, mut c2) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        w.model.point(hip, b, q, &mut h);
        w.model.point(sc, b, q, &mut c1);
        w.model.point(wc, b, q, &mut c2);
        let k = |role: usize| {
            w.params[info
                .param_index(&format!("k_{}", ["A", "B"][legs.leg_in_role(role)]))
                .unwrap()]
        };
        let rear = appendix_a_force(c1, h, q[0], k(0), q[1]);
        for c in 0..2 {
            assert!(
                (f[0][c] - rear[c]).abs() < 1e-8 * 800.0,
                "rear/stance foot: {:?} vs {:?}",
                f[0],
                rear
            );
        }
        if mode == 1 {
            let front = appendix_a_force(c2, h, q[0] + q[2], k(1), q[3]);
            for c in 0..2 {
                assert!(
                    (f[1][c] - front[c]).abs() < 1e-8 * 800.0,
                    "front foot: {:?} vs {:?}",
                    f[1],
                    front
                );
            }
        }
        checked[mode] += 1;
    }
    assert!(checked[0] >= 2 && checked[1] >= 2);
}

/// Over a period the vertical ground impulse (continuous forces plus any impulses at impacts)
/// equals the weight times the period: the vertical momentum returns to its initial value.
fn check_grf_balance<M: Model>(w: &Walker<M>) {
    let g = app::find_gait(w, &WalkOptions::default()).unwrap();
    let mut rec = GrfRecorder::new(w);
    let steps = g.period.max(2);
    let run = simulate_steps_observed(
        w,
        &g.fixed_point.point,
        steps,
        &SimOptions::default(),
        &mut rec,
    )
    .unwrap();
    let period = *run.times.last().unwrap();
    let b = w.bound(LegAssignment::A_STANCE);
    let weight = w.model.total_mass(b) * w.model.gravity(b)[1].abs();
    let fy: f64 = rec.integral[0][1]
        + rec.integral[1][1]
        + rec.impulses.iter().map(|i| i.impulse[1]).sum::<f64>();
    let fx: f64 = rec.integral[0][0]
        + rec.integral[1][0]
        + rec.impulses.iter().map(|i| i.impulse[0]).sum::<f64>();
    assert!(
        (fy - weight * period).abs() < 1e-6 * weight * period,
        "{}: ∫Fy = {fy}, W T = {}",
        w.info.name,
        weight * period
    );
    assert!(
        fx.abs() < 1e-6 * weight * period,
        "{}: net horizontal impulse {fx} over a period",
        w.info.name
    );
}

#[test]
fn vertical_ground_impulse_balances_the_weight_over_a_period() {
    check_grf_balance(&walker(Slip, &[]));
    check_grf_balance(&walker(Slip, &[("k_B", 23000.0)]));
    check_grf_balance(&walker(Slpw, &[]));
}

/// Geyer, Seyfarth & Blickhan (2006): the bipedal spring-mass model with point feet walks at
/// k ≈ 14 kN/m, angle of attack 69° from the horizontal, E ≈ 816 J with a symmetric gait and
/// the M-shaped (two-peaked) vertical GRF.
#[test]
fn geyer_spring_mass_walking() {
    let sets = [
        ("R_A", 0.0),
        ("R_B", 0.0),
        ("k_A", 14000.0),
        ("k_B", 14000.0),
        ("alpha_A", 21f64.to_radians()),
        ("alpha_B", 21f64.to_radians()),
        ("E", 816.0),
    ];
    let w = walker(Slip, &sets);
    // A first guess from a short search: mid-range leg compression, moderate forward speed.
    let guess = with_energy(
        &w,
        &SectionPoint {
            x: vec![-0.3, -0.06, 1.2, 0.0],
            legs: LegAssignment::A_STANCE,
        },
        816.0,
    )
    .unwrap();
    let run =
        gaitlab_runtime::gait::simulate_steps(&w, &guess, 60, &SimOptions::default()).unwrap();
    let fp = find_fixed_point(
        &w,
        run.points.last().unwrap(),
        1,
        &SimOptions::default(),
        &NewtonOptions::default(),
    )
    .unwrap();
    let mult = gaitlab_runtime::gait::floquet(&w, &fp);
    assert!(
        mult.iter().all(|(a, b)| a.hypot(*b) < 1.0),
        "stable: {mult:?}"
    );
    let ch =
        gaitlab_runtime::gait::characteristics(&w, &fp.point, 2, &SimOptions::default()).unwrap();
    for s in &ch {
        assert_eq!(s.grf_peaks, Some(2), "{s:?}");
        let (f1, f2) = (s.fy1.unwrap(), s.fy2.unwrap());
        assert!(
            f1 > 80.0 * 9.81 && f2 > 80.0 * 9.81,
            "peaks above body weight: {f1} {f2}"
        );
    }
    // Symmetric: both legs' steps agree to the integration accuracy.
    assert!((ch[0].step_time - ch[1].step_time).abs() < 1e-8);
    assert!((ch[0].fy1.unwrap() - ch[1].fy1.unwrap()).abs() < 1e-7 * ch[0].fy1.unwrap());
}

#[test]
fn symmetric_legs_share_their_forces_and_swapping_legs_swaps_them() {
    for w in [
        walker(Slip, &[]),
        walker(Slip, &[("R_A", 0.2), ("R_B", 0.2)]),
    ] {
        let g = app::find_gait(&w, &WalkOptions::default()).unwrap();
        let (a, b) = (&g.steps[0], &g.steps[1]);
        assert_eq!(a.grf_peaks, b.grf_peaks);
        // Identical to the integration accuracy (relative 1e-7 of the forces).
        assert!((a.fy1.unwrap() - b.fy1.unwrap()).abs() < 1e-7 * a.fy1.unwrap());
        assert!((a.fy2.unwrap() - b.fy2.unwrap()).abs() < 1e-7 * a.fy2.unwrap());
        assert!((a.impulse_x.unwrap() - b.impulse_x.unwrap()).abs() < 1e-6);
        assert!(
            a.impulse_x.unwrap().abs() < 1e-6,
            "net horizontal impulse per leg ≈ 0"
        );
    }
    let ab = [
        ("k_A", 25000.0),
        ("k_B", 22000.0),
        ("alpha_A", 0.35),
        ("alpha_B", 0.33),
    ];
    let ba = [
        ("k_A", 22000.0),
        ("k_B", 25000.0),
        ("alpha_A", 0.33),
        ("alpha_B", 0.35),
    ];
    let g1 = app::find_gait(&walker(Slip, &ab), &WalkOptions::default()).unwrap();
    let g2 = app::find_gait(&walker(Slip, &ba), &WalkOptions::default()).unwrap();
    let (a1, b1) = (
        g1.steps.iter().find(|s| s.stance_leg == "A").unwrap(),
        g1.steps.iter().find(|s| s.stance_leg == "B").unwrap(),
    );
    let (a2, b2) = (
        g2.steps.iter().find(|s| s.stance_leg == "A").unwrap(),
        g2.steps.iter().find(|s| s.stance_leg == "B").unwrap(),
    );
    for (x, y) in [(a1, b2), (b1, a2)] {
        assert!((x.fy1.unwrap() - y.fy1.unwrap()).abs() < 1e-6 * x.fy1.unwrap());
        assert!((x.fy2.unwrap() - y.fy2.unwrap()).abs() < 1e-6 * x.fy2.unwrap());
        assert!((x.impulse_x.unwrap() - y.impulse_x.unwrap()).abs() < 1e-6);
        assert!((x.stance_time - y.stance_time).abs() < 1e-9);
    }
    assert!(
        (a1.fy1.unwrap() - b1.fy1.unwrap()).abs() > 1.0,
        "the legs really differ"
    );
}

/// Thesis fig. 4-9b: an asymmetric touch-down angle changes step length and speed per leg
/// while the stance time stays symmetric.
#[test]
fn touch_down_angle_changes_speed_not_stance_time() {
    let g = app::find_gait(
        &walker(Slip, &[("alpha_B", 18f64.to_radians())]),
        &WalkOptions::default(),
    )
    .unwrap();
    let (a, b) = (&g.steps[0], &g.steps[1]);
    assert!(
        (a.stance_time - b.stance_time).abs() < 1e-6 * a.stance_time,
        "stance {} vs {}",
        a.stance_time,
        b.stance_time
    );
    assert!(
        (a.speed - b.speed).abs() > 0.02 * a.speed,
        "speeds differ: {} vs {}",
        a.speed,
        b.speed
    );
    assert!((a.step_length - b.step_length).abs() > 0.02 * a.step_length);
}

#[test]
fn impossible_spring_walkers_are_rejected_with_the_parameter_named() {
    let cases: &[(&[(&str, f64)], &str, &str)] = &[
        (&[("k_B", -100.0)], "k_B", "stiffnesses must be positive"),
        (&[("m", -80.0)], "m", "body mass must be positive"),
        (&[("E", 500.0)], "E", "energy is too low"),
        (&[("alpha_A", 2.0)], "alpha_A", "reach the ground"),
        (&[("alpha_B", -0.1)], "alpha_B", "ahead of the hip"),
    ];
    for (sets, name, msg) in cases {
        let p = common::params(&Slip, sets);
        let e = Walker::new(Slip, p).unwrap_err().to_string();
        assert!(e.contains(name) && e.contains(msg), "{e}");
    }
    let p = common::params(&Slpw, &[("E", 600.0)]);
    let e = Walker::new(Slpw, p).unwrap_err().to_string();
    assert!(e.contains("E = 600") && e.contains("too low"), "{e}");
    let p = common::params(&Slpw, &[("mu_B", -3.0)]);
    assert!(
        Walker::new(Slpw, p)
            .unwrap_err()
            .to_string()
            .contains("mu_B")
    );
}

/// The SLPW's swing spring extension r2 moves only the massless foot below the spring (thesis
/// 5.2, 5.7): its row and column of M vanish at every configuration. This is why a push-off
/// applied just before touch-down (swing spring locked) and one applied with the touch-down
/// impulse give the same post-touch-down state (docs/models.md).
#[test]
fn slpw_swing_spring_carries_no_mass() {
    let w = walker(Slpw, &[("mu_B", 4.2), ("beta_B", 0.7)]);
    let info = w.info;
    let n = info.nq();
    let r2 = info
        .coordinates
        .iter()
        .position(|c| c.name == "r2")
        .unwrap();
    let r1 = info
        .coordinates
        .iter()
        .position(|c| c.name == "r1")
        .unwrap();
    let mut rng = common::Rng(11);
    for legs in [LegAssignment::A_STANCE, LegAssignment::B_STANCE] {
        for _ in 0..20 {
            let q: Vec<f64> = (0..n).map(|_| 0.6 * (rng.next() - 0.5)).collect();
            let mut m = vec![0.0; n * n];
            w.model.mass_matrix(w.bound(legs), &q, &mut m);
            for j in 0..n {
                assert_eq!(m[r2 * n + j], 0.0, "M[r2][{j}] at {q:?}");
                assert_eq!(m[j * n + r2], 0.0, "M[{j}][r2] at {q:?}");
            }
            // The stance spring does carry the leg and hip masses.
            assert!(m[r1 * n + r1] > 1.0, "M[r1][r1] = {}", m[r1 * n + r1]);
        }
    }
}

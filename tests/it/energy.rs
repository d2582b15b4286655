//! Energy conservation of the continuous dynamics: for every bundled spec and each of its
//! modes, integrating with impacts disabled for 10 s of model time from a non-trivial state
//! keeps the total energy constant to 1e-9 relative (DOP853 at tolerance 1e-12).

use gaitlab::models::ModelVisitor;
use gaitlab_runtime::hybrid::ModeRhs;
use gaitlab_runtime::model::{LegAssignment, Model};
use gaitlab_runtime::ode::{DenseStep, NoEvents, Options, Solver};
use gaitlab_runtime::walker::Walker;

struct Conserves;

impl ModelVisitor for Conserves {
    type Output = Vec<String>;
    fn visit<M: Model>(self, m: M) -> Vec<String> {
        let info = m.info();
        let w = Walker::with_defaults(m).unwrap();
        let mut report = Vec::new();
        for (mode, md) in info.modes.iter().enumerate() {
            if !md.constraints.is_empty() {
                continue; // constrained modes are checked along real gaits (their initial state must satisfy the constraint)
            }
            for legs in [LegAssignment::A_STANCE, LegAssignment::B_STANCE] {
                // A non-trivial state: the guess, perturbed, with extra velocity.
                let mut q = info.guess_q.to_vec();
                let mut qd = info.guess_qd.to_vec();
                for &i in md.free {
                    q[i] += 0.05;
                    qd[i] = 1.3 * qd[i] + 0.2;
                }
                let nf = md.free.len();
                let mut rhs: ModeRhs<'_, M, f64> = ModeRhs::new(&w, mode, legs, &q);
                let y0: Vec<f64> = md
                    .free
                    .iter()
                    .map(|&i| q[i])
                    .chain(md.free.iter().map(|&i| qd[i]))
                    .collect();
                let (k0, v0) = w.energies(legs, &q, &qd);
                let e0 = k0 + v0;
                let mut worst = 0.0f64;
                let mut buf = vec![0.0; 2 * nf];
                let (mut qq, mut qqd) = (q.clone(), vec![0.0; q.len()]);
                let wref = &w;
                let mut obs = |d: &DenseStep| {
                    for s in 0..4 {
                        let t = d.t0() + (d.t1() - d.t0()) * (s as f64 + 1.0) / 4.0;
                        d.eval(t, &mut buf);
                        for (k, &i) in md.free.iter().enumerate() {
                            qq[i] = buf[k];
                            qqd[i] = buf[nf + k];
                        }
                        let (k, v) = wref.energies(legs, &qq, &qqd);
                        worst = worst.max(((k + v) - e0).abs() / e0.abs().max(k0));
                    }
                };
                let opts = Options {
                    rtol: 1e-12,
                    atol: 1e-12,
                    max_steps: 1_000_000,
                    ..Options::default()
                };
                let out = Solver::new(2 * nf)
                    .integrate(
                        &mut rhs,
                        &mut NoEvents,
                        0.0,
                        &y0,
                        10.0,
                        &opts,
                        Some(&mut obs),
                    )
                    .unwrap();
                assert_eq!(out.t, 10.0);
                assert!(
                    worst < 1e-9,
                    "{} mode {} ({:?}): relative energy drift {worst:e} over 10 s",
                    info.name,
                    md.name,
                    legs
                );
                report.push(format!(
                    "{} {} {:?}: {worst:.2e} in {} steps",
                    info.name, md.name, legs, out.stats.steps
                ));
            }
        }
        report
    }
}

#[test]
fn every_bundled_spec_conserves_energy_in_its_continuous_phases() {
    let mut checked = 0;
    for (name, _, _) in gaitlab::models::SOURCES {
        let r = gaitlab::models::visit(name, Conserves).unwrap();
        assert!(!r.is_empty(), "{name}: no mode checked");
        checked += r.len();
        for l in r {
            eprintln!("{l}");
        }
    }
    assert!(checked >= 6);
}

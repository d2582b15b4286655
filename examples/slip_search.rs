use gaitlab::models::slip::Slip;
use gaitlab_runtime::gait::*;
use gaitlab_runtime::hybrid::SimOptions;
use gaitlab_runtime::model::{LegAssignment, Model};
use gaitlab_runtime::walker::Walker;
fn main() {
    let info = Slip.info();
    let mut p = info.default_params();
    for (n, v) in [
        ("R_A", 0.0),
        ("R_B", 0.0),
        ("k_A", 14000.0),
        ("k_B", 14000.0),
        ("alpha_A", 21f64.to_radians()),
        ("alpha_B", 21f64.to_radians()),
        ("E", 816.0),
    ] {
        p[info.param_index(n).unwrap()] = v;
    }
    let w = Walker::new(Slip, p).unwrap();
    let opts = SimOptions::default();
    for &t1 in &[-0.3, -0.25, -0.2, -0.15, -0.1, -0.05] {
        for &r1 in &[-0.08, -0.06, -0.04, -0.02] {
            for &rd in &[-0.3, 0.0, 0.3, 0.6] {
                for &t1d in &[0.6, 0.9, 1.2, 1.5] {
                    let x = vec![t1, r1, t1d, rd];
                    let sp = match with_energy(
                        &w,
                        &SectionPoint {
                            x,
                            legs: LegAssignment::A_STANCE,
                        },
                        816.0,
                    ) {
                        Ok(s) => s,
                        Err(_) => continue,
                    };
                    if let Ok(r) = simulate_steps(&w, &sp, 60, &opts) {
                        println!(
                            "survived from {:?} -> {:?}",
                            sp.x,
                            r.points.last().unwrap().x
                        );
                        if let Ok(fp) = find_fixed_point(
                            &w,
                            r.points.last().unwrap(),
                            1,
                            &opts,
                            &NewtonOptions::default(),
                        ) {
                            println!(
                                "fp {:?} floquet {:?}",
                                fp.point.x,
                                floquet(&w, &fp)
                                    .iter()
                                    .map(|(a, b)| a.hypot(*b))
                                    .collect::<Vec<_>>()
                            );
                            return;
                        }
                    }
                }
            }
        }
    }
}

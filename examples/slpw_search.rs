use gaitlab::models::slpw::Slpw;
use gaitlab_runtime::gait::*;
use gaitlab_runtime::hybrid::SimOptions;
use gaitlab_runtime::model::LegAssignment;
use gaitlab_runtime::walker::Walker;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let e: f64 = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(710.0);
    let info = gaitlab_runtime::model::Model::info(&Slpw);
    let mut p = info.default_params();
    p[info.param_index("E").unwrap()] = e;
    let w = Walker::new(Slpw, p).unwrap();
    let opts = SimOptions::default();
    let mut best = (0usize, vec![]);
    for &t1 in &[-0.25, -0.2, -0.15, -0.1, -0.05] {
        for &f in &[0.7, 0.85, 1.0, 1.15, 1.3] {
            for &r1 in &[-0.06, -0.045, -0.03, -0.015] {
                for &rd in &[-0.2, 0.0, 0.2] {
                    for &t1d in &[0.5, 0.8, 1.1, 1.4] {
                        for &t2d in &[-3.0, -2.0, -1.0, 0.0, 1.0] {
                            let x = vec![t1, -2.0 * t1 * f, r1, t1d, t2d, rd];
                            let sp = match with_energy(
                                &w,
                                &SectionPoint {
                                    x,
                                    legs: LegAssignment::A_STANCE,
                                },
                                e,
                            ) {
                                Ok(s) => s,
                                Err(_) => continue,
                            };
                            let mut n = 0;
                            let mut cur = sp.clone();
                            for k in 0..40 {
                                match simulate_steps(&w, &cur, 1, &opts) {
                                    Ok(r) => {
                                        cur = r.points[1].clone();
                                        n = k + 1;
                                    }
                                    Err(_) => break,
                                }
                            }
                            if n > best.0 {
                                best = (n, sp.x.clone());
                                println!("{n} steps from {:?}", sp.x);
                            }
                            if n == 40 {
                                return;
                            }
                        }
                    }
                }
            }
        }
    }
    println!("best {:?}", best);
}

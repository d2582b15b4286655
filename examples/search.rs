use gaitlab::models::pw::Pw;
use gaitlab_runtime::gait::*;
use gaitlab_runtime::hybrid::SimOptions;
use gaitlab_runtime::model::{LegAssignment, Model};
use gaitlab_runtime::walker::Walker;
fn main() {
    let w = Walker::with_defaults(Pw).unwrap();
    let opts = SimOptions::default();
    let mut s: u64 = 12345;
    let mut rnd = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    for a in 0..3000 {
        let th1 = -0.05 - 0.35 * rnd();
        let th2 = -2.0 * th1 * (0.8 + 0.4 * rnd());
        let x = vec![th1, th2, 0.2 + 2.0 * rnd(), -2.0 + 2.5 * rnd()];
        let sp = SectionPoint {
            x,
            legs: LegAssignment::A_STANCE,
        };
        if let Ok(r) = simulate_steps(&w, &sp, 60, &opts) {
            let last = r.points.last().unwrap();
            println!("attempt {a}: survived, last {:?}", last);
            let p = detect_period(&r.points, true, 1e-6);
            println!(" period {p:?}");
            if let Ok(fp) = find_fixed_point(
                &w,
                &SectionPoint {
                    x: last.x.clone(),
                    legs: last.legs,
                },
                1,
                &opts,
                &NewtonOptions::default(),
            ) {
                println!(
                    " fp {:?} floquet {:?}",
                    fp.point,
                    floquet(&w, &fp)
                        .iter()
                        .map(|(a, b)| a.hypot(*b))
                        .collect::<Vec<_>>()
                );
                break;
            }
        }
    }
}

use gaitlab::models::pw::Pw;
use gaitlab_runtime::gait::*;
use gaitlab_runtime::hybrid::SimOptions;
use gaitlab_runtime::model::{LegAssignment, Model};
use gaitlab_runtime::variational::free_state;
use gaitlab_runtime::walker::Walker;
fn main() {
    let w = Walker::with_defaults(Pw).unwrap();
    let info = Pw.info();
    let g = info.gait.unwrap();
    let p = SectionPoint {
        x: free_state(info, g.start_mode, info.guess_q, info.guess_qd),
        legs: LegAssignment::A_STANCE,
    };
    let opts = SimOptions::default();
    let n = 2000;
    let t = std::time::Instant::now();
    for _ in 0..n {
        std::hint::black_box(period_map(&w, &p, 1, &opts, false).unwrap());
    }
    println!(
        "step map: {:.2} us",
        t.elapsed().as_secs_f64() / n as f64 * 1e6
    );
    let t = std::time::Instant::now();
    for _ in 0..200 {
        std::hint::black_box(period_map(&w, &p, 1, &opts, true).unwrap());
    }
    println!(
        "step map + jacobian: {:.2} us",
        t.elapsed().as_secs_f64() / 200.0 * 1e6
    );
    let mut sim = gaitlab_runtime::hybrid::Simulator::new(&w, opts.clone());
    let st0 = section_state(&w, &p, info.guess_q);
    let t = std::time::Instant::now();
    for _ in 0..n {
        let mut st = st0.clone();
        std::hint::black_box(
            sim.step(&mut st, &mut gaitlab_runtime::hybrid::Quiet)
                .unwrap(),
        );
    }
    println!(
        "step (reused simulator): {:.2} us",
        t.elapsed().as_secs_f64() / n as f64 * 1e6
    );
    let mut sim = gaitlab_runtime::hybrid::Simulator::new(&w, opts.clone());
    let mut st = section_state(&w, &p, info.guess_q);
    for k in 0..4 {
        sim.step(&mut st, &mut gaitlab_runtime::hybrid::Quiet)
            .unwrap();
        println!("stats after {} steps: {:?}", k + 1, sim.stats);
    }
}

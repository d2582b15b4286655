use gaitlab::models::pw::Pw;
use gaitlab_runtime::hybrid::ModeRhs;
use gaitlab_runtime::model::{LegAssignment, Model};
use gaitlab_runtime::ode::OdeRhs;
use gaitlab_runtime::walker::Walker;
fn main() {
    let w = Walker::with_defaults(Pw).unwrap();
    let info = Pw.info();
    let b = w.bound(LegAssignment::A_STANCE);
    let q = [-0.3, 0.6, 0.0, 0.0];
    let qd = [1.3, -0.9, 0.0, 0.0];
    let mut m = [0.0; 4];
    let mut h = [0.0; 2];
    let n = 2_000_000;
    let t = std::time::Instant::now();
    let mut acc = 0.0;
    for i in 0..n {
        let qq = [q[0] + i as f64 * 1e-9, q[1], 0.0, 0.0];
        Pw.mode_dynamics(0, b, std::hint::black_box(&qq), &qd, &mut m, &mut h);
        acc += m[0] + h[1];
    }
    println!(
        "mode_dynamics: {:.1} ns ({acc})",
        t.elapsed().as_secs_f64() / n as f64 * 1e9
    );
    let mut rhs: ModeRhs<'_, Pw, f64> = ModeRhs::new(&w, 0, LegAssignment::A_STANCE, info.guess_q);
    let mut dy = [0.0; 4];
    let t = std::time::Instant::now();
    for i in 0..n {
        let y = [q[0] + i as f64 * 1e-9, q[1], qd[0], qd[1]];
        rhs.rhs(0.0, std::hint::black_box(&y), &mut dy).unwrap();
        acc += dy[2];
    }
    println!(
        "full rhs: {:.1} ns ({acc})",
        t.elapsed().as_secs_f64() / n as f64 * 1e9
    );
    let t = std::time::Instant::now();
    for i in 0..n {
        let x = std::hint::black_box(0.3 + i as f64 * 1e-9);
        acc += x.sin() + x.cos();
    }
    println!(
        "sin+cos: {:.1} ns ({acc})",
        t.elapsed().as_secs_f64() / n as f64 * 1e9
    );
}

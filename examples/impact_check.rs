use gaitlab::models::simplest::Simplest;
use gaitlab_runtime::model::{LegAssignment, Model};
use gaitlab_runtime::walker::{Walker, Work};
fn main() {
    let info = Simplest.info();
    for beta in [1e-10, 1e-8, 1e-6] {
        let mut p = info.default_params();
        p[info.param_index("beta").unwrap()] = beta;
        let w = Walker::new(Simplest, p).unwrap();
        let mut work: Work<f64> = Work::new(info);
        // pre-impact state: theta = -0.2, phi = 2 theta, theta_dot, phi_dot arbitrary
        let th = -0.2003109;
        work.q.copy_from_slice(&[th, 2.0 * th, 0.0, 0.0]);
        work.qd.copy_from_slice(&[-0.2, -0.3, 0.0, 0.0]);
        let (_, _) = w
            .transition(0, 0, LegAssignment::A_STANCE, &mut work)
            .unwrap();
        let c = (2.0 * th).cos();
        println!("beta {beta:e}: q+ {:?} qd+ {:?}", work.q, work.qd);
        println!(
            "   theta_dot+ / garcia - 1 = {:e}, phi_dot+ garcia {:e} got {:e}",
            work.qd[0] / (c * -0.2) - 1.0,
            c * (1.0 - c) * -0.2,
            work.qd[1]
        );
    }
}

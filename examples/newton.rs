use gaitlab::models::{self, ModelVisitor};
use gaitlab_runtime::gait::*;
use gaitlab_runtime::hybrid::SimOptions;
use gaitlab_runtime::model::{LegAssignment, Model};
use gaitlab_runtime::variational::free_state;
use gaitlab_runtime::walker::Walker;

struct Run(Vec<(&'static str, f64)>);
impl ModelVisitor for Run {
    type Output = ();
    fn visit<M: Model>(self, m: M) {
        let info = m.info();
        let mut p = info.default_params();
        for (n, v) in &self.0 {
            p[info.param_index(n).unwrap()] = *v;
        }
        let w = Walker::new(m, p).unwrap();
        let g = info.gait.unwrap();
        let x0 = free_state(info, g.start_mode, info.guess_q, info.guess_qd);
        let sp = SectionPoint {
            x: x0,
            legs: LegAssignment::A_STANCE,
        };
        let opts = SimOptions::default();
        let t = std::time::Instant::now();
        let k = if legs_symmetric(&w) { 1 } else { 2 };
        match find_fixed_point(&w, &sp, k, &opts, &NewtonOptions::default()) {
            Ok(fp) => {
                println!(
                    "{} fixed point {:?} res {:e} it {} ({:?})",
                    info.name,
                    fp.point.x,
                    fp.residual,
                    fp.iterations,
                    t.elapsed()
                );
                let fl = floquet(&w, &fp);
                println!(
                    "  floquet {:?}",
                    fl.iter().map(|(a, b)| (a.hypot(*b))).collect::<Vec<_>>()
                );
                let fd = period_map_jacobian_fd(&w, &fp.point, k, &opts, 1e-6).unwrap();
                println!("  |J_var - J_fd| = {:e}", (&fp.monodromy - &fd).abs().max());
                let ch = characteristics(&w, &fp.point, 2, &opts).unwrap();
                for c in ch {
                    println!("  {:?}", c);
                }
            }
            Err(e) => println!("{}: {e}", info.name),
        }
    }
}
fn main() {
    models::visit("simplest", Run(vec![]));
    models::visit(
        "pw",
        Run(vec![
            ("M", 20.0),
            ("mu_A", 2.0),
            ("mu_B", 2.0),
            ("beta_A", 1.0),
            ("beta_B", 1.0),
            ("R_A", 0.0),
            ("R_B", 0.0),
            ("g", 9.8),
            ("gamma", 3f64.to_radians()),
        ]),
    );
    models::visit("pw", Run(vec![]));
}

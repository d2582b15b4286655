use gaitlab::models::pw::Pw;
use gaitlab_runtime::hybrid::ModeRhs;
use gaitlab_runtime::model::{LegAssignment, Model};
use gaitlab_runtime::ode::{DenseStep, NoEvents, Options, Solver};
use gaitlab_runtime::walker::Walker;
fn main() {
    let w = Walker::with_defaults(Pw).unwrap();
    let info = Pw.info();
    let y0 = [-0.336242946, 0.672485891, 1.304020992, -0.923737793];
    for h0 in [None, Some(0.05), Some(0.02)] {
        let mut rhs: ModeRhs<'_, Pw, f64> =
            ModeRhs::new(&w, 0, LegAssignment::A_STANCE, info.guess_q);
        let opts = Options {
            h0,
            ..Options::default()
        };
        let mut hs = vec![];
        let mut obs = |d: &DenseStep| hs.push((d.t0(), d.h()));
        let out = Solver::new(4)
            .integrate(
                &mut rhs,
                &mut NoEvents,
                0.0,
                &y0,
                0.6426,
                &opts,
                Some(&mut obs),
            )
            .unwrap();
        println!("h0 {h0:?}: {:?}", out.stats);
        println!(
            "   {:?}",
            hs.iter()
                .map(|(t, h)| format!("{t:.3}:{h:.4}"))
                .collect::<Vec<_>>()
        );
    }
}

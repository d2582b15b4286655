use gaitlab::models::{self, ModelVisitor};
use gaitlab_runtime::hybrid::{HybridState, Quiet, SimOptions, Simulator};
use gaitlab_runtime::model::{LegAssignment, Model};
use gaitlab_runtime::walker::Walker;

struct Run;
impl ModelVisitor for Run {
    type Output = ();
    fn visit<M: Model>(self, m: M) {
        let info = m.info();
        let mut p = info.default_params();
        if let (Some(i), Ok(v)) = (info.param_index("beta"), std::env::var("BETA")) {
            p[i] = v.parse().unwrap();
        }
        let w = Walker::new(m, p).unwrap();
        let mut o = SimOptions::default();
        if let Ok(t) = std::env::var("TOL") {
            o.ode.rtol = t.parse().unwrap();
            o.ode.atol = o.ode.rtol;
        }
        let mut sim = Simulator::new(&w, o);
        let mut st = HybridState {
            t: 0.0,
            mode: info.gait.unwrap().start_mode,
            legs: LegAssignment::A_STANCE,
            q: info.guess_q.to_vec(),
            qd: info.guess_qd.to_vec(),
            anchors: vec![],
            step: 0,
        };
        for _ in 0..30 {
            if std::env::var("RESETX").is_ok() {
                st.q[2] = 0.0;
                st.q[3] = 0.0;
            }
            match sim.step(&mut st, &mut Quiet) {
                Ok(ev) => {
                    let e = ev.last().unwrap();
                    println!(
                        "{} t={:.4} q={:?} qd={:?} ke {:.5}->{:.5}",
                        info.name, e.t, &st.q, &st.qd, e.ke_minus, e.ke_plus
                    );
                }
                Err(e) => {
                    println!("{}: {e}", info.name);
                    break;
                }
            }
        }
        println!("stats {:?}", sim.stats);
    }
}
fn main() {
    for n in ["simplest"] {
        models::visit(n, Run);
    }
}

//! `gaitlab_runtime::erased::DynModel`, the one model type the commands run on, against each
//! bundled model's own type: the same numbers bit for bit, through the scalar simulator
//! (`f64`), the step map's Jacobian (`Dual<2 nf>` in every mode a step passes through) and the
//! batch (`Lanes<8>`). A scalar group or a `Model::MAX_FREE` too small for a model makes the
//! erased side panic here.

use gaitlab::models::ModelVisitor;
use gaitlab_runtime::batch::{BatchSimulator, Flow};
use gaitlab_runtime::erased::DynModel;
use gaitlab_runtime::gait::{SectionPoint, section_state};
use gaitlab_runtime::hybrid::{HybridState, Quiet, SimOptions, Simulator};
use gaitlab_runtime::model::Model;
use gaitlab_runtime::search;
use gaitlab_runtime::variational::step_with_jacobian;
use gaitlab_runtime::walker::Walker;

/// What one walker computes from the spec's guess, as bits: three steps' section states (or
/// the error that ended them), the first step's Jacobian (or its error), and eight lanes of
/// the batch from starts around the guess for three steps each.
#[derive(Debug, PartialEq)]
struct Run {
    steps: Result<Vec<Vec<u64>>, String>,
    jacobian: Result<Vec<u64>, String>,
    batch: Vec<(Vec<Vec<u64>>, Option<String>)>,
}

fn bits(st: &HybridState) -> Vec<u64> {
    std::iter::once(st.t)
        .chain(st.q.iter().copied())
        .chain(st.qd.iter().copied())
        .map(f64::to_bits)
        .collect()
}

fn run<M: Model>(w: &Walker<M>) -> Run {
    let opts = SimOptions::default();
    let start = search::guess_point(w).expect("the spec's guess");
    let st0 = section_state(w, &start, &w.guess_q);
    let mut sim = Simulator::new(w, opts.clone());
    let mut st = st0.clone();
    let steps = (0..3)
        .map(|_| sim.step(&mut st, &mut Quiet).map(|_| bits(&st)))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| format!("{e:?}"));
    let jacobian = step_with_jacobian(w, &st0, &opts)
        .map(|r| r.jacobian.iter().map(|v| v.to_bits()).collect())
        .map_err(|e| format!("{e:?}"));
    let starts: Vec<HybridState> = (0..8)
        .map(|k| {
            let mut x = start.x.clone();
            x[0] += 0.002 * (k as f64 - 3.5);
            let p = SectionPoint {
                x,
                legs: start.legs,
            };
            section_state(w, &p, &w.guess_q)
        })
        .collect();
    let mut seen = vec![vec![]; starts.len()];
    let ends = BatchSimulator::<_, 8>::new(w, opts)
        .expect("a batch of the model")
        .run(&starts, |task, st| {
            seen[task].push(bits(st));
            if seen[task].len() == 3 {
                Flow::Stop
            } else {
                Flow::Continue
            }
        });
    let batch = seen
        .into_iter()
        .zip(ends)
        .map(|(v, e)| (v, e.error.map(|e| format!("{e:?}"))))
        .collect();
    Run {
        steps,
        jacobian,
        batch,
    }
}

/// The model's runs as its own type and as a `DynModel`.
struct OwnAndErased;
impl ModelVisitor for OwnAndErased {
    type Output = (Run, Run);
    fn visit<M: Model>(self, m: M) -> (Run, Run) {
        let erased = DynModel::new(Box::leak(Box::new(m.clone())));
        let own = Walker::with_defaults(m).expect("default parameters");
        let dynamic = Walker::with_defaults(erased).expect("default parameters");
        (run(&own), run(&dynamic))
    }
}

#[test]
fn every_bundled_model_computes_the_same_bits_through_dyn_model() {
    let mut walked = 0;
    for (name, _, _) in gaitlab::models::SOURCES {
        let info = gaitlab::app::info(name).expect("a bundled model");
        if info.gait.is_none() {
            continue;
        }
        let (own, erased) = gaitlab::models::visit(name, OwnAndErased).unwrap();
        assert_eq!(own, erased, "{name}");
        walked += own.steps.is_ok() as usize;
    }
    // Most bundled walkers take three steps from their guess: the comparison is not only of
    // errors.
    assert!(walked >= 6, "only {walked} models stepped from their guess");
}

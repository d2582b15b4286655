//! `gaitlab_runtime::erased::DynModel`, the one model type the commands run on, against each
//! bundled model's own type: the same numbers bit for bit, through the scalar simulator
//! (`f64`), the step map's Jacobian (`Dual<2 nf>` in every mode a step passes through) and the
//! batch (`Lanes<8>`). A scalar group or a `Model::MAX_FREE` too small for a model makes the
//! erased side panic here.

use crate::batch::{Trace, batch, bits, scalar, starts};
use gaitlab::models::ModelVisitor;
use gaitlab_runtime::erased::DynModel;
use gaitlab_runtime::gait::section_state;
use gaitlab_runtime::hybrid::SimOptions;
use gaitlab_runtime::model::Model;
use gaitlab_runtime::search;
use gaitlab_runtime::variational::step_with_jacobian;
use gaitlab_runtime::walker::Walker;

/// What one walker computes from the spec's guess, as bits (and the errors as printed): three
/// scalar steps, the first step's Jacobian, and eight lanes of the batch from starts around
/// the guess for three steps each (the traces of tests/it/batch.rs).
#[derive(Debug, PartialEq)]
struct Run {
    steps: ((Vec<Vec<u64>>, &'static str), String),
    jacobian: Result<Vec<u64>, String>,
    batch: Vec<((Vec<Vec<u64>>, &'static str), String)>,
}

fn traced(t: &Trace) -> ((Vec<Vec<u64>>, &'static str), String) {
    (bits(t), format!("{:?}", t.1))
}

fn run<M: Model>(w: &Walker<M>) -> Run {
    let start = search::guess_point(w).expect("the spec's guess");
    let st0 = section_state(w, &start, &w.guess_q);
    let jacobian = step_with_jacobian(w, &st0, &SimOptions::default())
        .map(|r| r.jacobian.iter().map(|v| v.to_bits()).collect())
        .map_err(|e| format!("{e:?}"));
    let shifts: Vec<f64> = (0..8).map(|k| 0.002 * (k as f64 - 3.5)).collect();
    Run {
        steps: traced(&scalar(w, &st0, 3)),
        jacobian,
        batch: batch::<_, 8>(w, &starts(w, &shifts), 3)
            .iter()
            .map(traced)
            .collect(),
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
        walked += (own.steps.0.0.len() == 3) as usize;
    }
    // Most bundled walkers take three steps from their guess: the comparison is not only of
    // errors.
    assert!(walked >= 6, "only {walked} models stepped from their guess");
}

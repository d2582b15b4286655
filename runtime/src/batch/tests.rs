//! The batch simulator against the scalar [`Simulator`] on the rimless wheel
//! ([`crate::testing`]); the bundled walkers (pw, slip) are tested in the root crate's
//! `tests/it/batch.rs`.

use super::*;
use crate::error::SimError;
use crate::hybrid::{Quiet, Simulator};
use crate::testing::{self, RimlessWheel, after_touchdown};

/// One section state: `(t, q, q̇)`.
type Section = (f64, Vec<f64>, Vec<f64>);
/// Per step the section state, and the error that ended the run.
type Trace = (Vec<Section>, Option<SimError>);

fn scalar_trace(w: &Walker<RimlessWheel>, s: &HybridState, steps: usize) -> Trace {
    let mut sim = Simulator::new(w, SimOptions::default());
    let mut st = s.clone();
    let mut out = vec![];
    for _ in 0..steps {
        if let Err(e) = sim.step(&mut st, &mut Quiet) {
            return (out, Some(e));
        }
        out.push((st.t, st.q.clone(), st.qd.clone()));
    }
    (out, None)
}

fn batch_traces<const L: usize>(
    w: &Walker<RimlessWheel>,
    starts: &[HybridState],
    steps: usize,
) -> Vec<Trace> {
    let mut sim = BatchSimulator::<_, L>::new(w, SimOptions::default()).unwrap();
    let mut seen: Vec<Vec<Section>> = vec![vec![]; starts.len()];
    let ends = sim.run(starts, |task, st| {
        seen[task].push((st.t, st.q.clone(), st.qd.clone()));
        if seen[task].len() == steps {
            Flow::Stop
        } else {
            Flow::Continue
        }
    });
    assert!(ends.iter().enumerate().all(|(i, e)| e.task == i));
    seen.into_iter()
        .zip(ends)
        .map(|(s, e)| (s, e.error))
        .collect()
}

/// Initial speeds: walking ones (ω* ≈ 1.2 here) and two that roll back and fall.
const OMEGAS: [f64; 7] = [1.7, 0.0, 1.0, 2.5, 0.05, 1.25, 3.0];

/// Step times and section states agree with the scalar simulator to 1e-12 (they differ only
/// through the lanes' sin/cos; measured 2.0e-13), falls are the same errors at the same
/// steps, and 7 tasks on 4 lanes (not a multiple) all run.
#[test]
fn batch_matches_the_scalar_simulator() {
    let w = testing::walker();
    let starts: Vec<HybridState> = OMEGAS.iter().map(|&o| after_touchdown(o)).collect();
    let batch = batch_traces::<4>(&w, &starts, 6);
    let mut worst = 0.0f64;
    for (s, (steps, err)) in starts.iter().zip(&batch) {
        let (want, want_err) = scalar_trace(&w, s, 6);
        assert_eq!(steps.len(), want.len(), "{:?}", s.qd);
        for ((t, q, qd), (tw, qw, qdw)) in steps.iter().zip(&want) {
            worst = worst.max((t - tw).abs());
            for (a, b) in q.iter().chain(qd).zip(qw.iter().chain(qdw)) {
                worst = worst.max((a - b).abs());
            }
        }
        match (err, &want_err) {
            (None, None) => {}
            (
                Some(SimError::Fell { step, message, t }),
                Some(SimError::Fell {
                    step: sw,
                    message: mw,
                    t: tw,
                }),
            ) => {
                assert_eq!((step, message), (sw, mw));
                worst = worst.max((t - tw).abs());
            }
            other => panic!("{other:?}"),
        }
    }
    assert!(worst <= 1e-12, "{worst:e}");
    eprintln!("rimless wheel: batch − scalar ≤ {worst:e}");
    assert!(batch[1].1.is_some() && batch[4].1.is_some());
    assert_eq!(batch[0].0.len(), 6);
}

/// A task's numbers are the same bit for bit alone in a batch, among others, in another lane
/// position, and with another lane count.
#[test]
fn lanes_are_independent() {
    let w = testing::walker();
    let starts: Vec<HybridState> = OMEGAS.iter().map(|&o| after_touchdown(o)).collect();
    let full = batch_traces::<4>(&w, &starts, 5);
    let mut reversed = starts.clone();
    reversed.reverse();
    let rev = batch_traces::<4>(&w, &reversed, 5);
    let eight = batch_traces::<8>(&w, &starts, 5);
    for (i, s) in starts.iter().enumerate() {
        let alone = batch_traces::<4>(&w, std::slice::from_ref(s), 5);
        for other in [&alone[0], &rev[starts.len() - 1 - i], &eight[i]] {
            assert_eq!(bits(&full[i]), bits(other), "task {i}");
        }
    }
}

fn bits(t: &Trace) -> (Vec<Vec<u64>>, Option<SimError>) {
    let steps =
        t.0.iter()
            .map(|(t, q, qd)| {
                std::iter::once(t)
                    .chain(q)
                    .chain(qd)
                    .map(|v| v.to_bits())
                    .collect()
            })
            .collect();
    (steps, t.1.clone())
}

/// The step-time limit is the scalar simulator's error, and other methods are refused.
#[test]
fn limits_and_methods() {
    let w = testing::walker();
    let opts = SimOptions {
        max_step_time: Some(0.01),
        ..SimOptions::default()
    };
    let mut sim = BatchSimulator::<_, 4>::new(&w, opts).unwrap();
    let ends = sim.run(&[after_touchdown(1.7)], |_, _| Flow::Continue);
    assert_eq!(
        ends[0].error,
        Some(SimError::StepTooLong {
            step: 0,
            max_time: 0.01,
            guard: "touchdown".into()
        })
    );
    let mut opts = SimOptions::default();
    opts.ode.method = Method::Dopri5;
    assert_eq!(
        BatchSimulator::<_, 4>::new(&w, opts).err(),
        Some(BatchError::Method {
            method: Method::Dopri5
        })
    );
    assert!(sim.run(&[], |_, _| Flow::Continue).is_empty());
}

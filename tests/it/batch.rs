//! The batch simulator (`gaitlab_runtime::batch`, issue 12 item 2) against the scalar
//! `Simulator` on the bundled walkers: pw (one mode, unconstrained: the lanes' path) and slip
//! (single and double support, the latter constrained: lanes in different modes, the
//! constrained mode evaluated per lane).

use crate::common::walker;
use gaitlab::models::{pw::Pw, slip::Slip};
use gaitlab_runtime::batch::{BatchSimulator, Flow};
use gaitlab_runtime::erased::DynModel;
use gaitlab_runtime::error::SimError;
use gaitlab_runtime::gait::{SectionPoint, section_state};
use gaitlab_runtime::hybrid::{HybridState, Quiet, SimOptions, Simulator};
use gaitlab_runtime::model::{LegAssignment, Model};
use gaitlab_runtime::simd::{self, Isa};
use gaitlab_runtime::walker::Walker;

/// Per step the section state `(t, q, q̇)`, and the error that ended the run.
pub(crate) type Trace = (Vec<Vec<f64>>, Option<SimError>);

/// Starts near the spec's guess: component 0 of the section's free state (the stance angle)
/// shifted by each of `shifts`.
pub(crate) fn starts<M: Model>(w: &Walker<M>, shifts: &[f64]) -> Vec<HybridState> {
    let info = w.info;
    let free = info.modes[info.gait.unwrap().start_mode].free;
    let x: Vec<f64> = free
        .iter()
        .map(|&i| w.guess_q[i])
        .chain(free.iter().map(|&i| w.guess_qd[i]))
        .collect();
    shifts
        .iter()
        .map(|d| {
            let mut x = x.clone();
            x[0] += d;
            let p = SectionPoint {
                x,
                legs: LegAssignment::A_STANCE,
            };
            section_state(w, &p, &w.guess_q)
        })
        .collect()
}

fn flat(st: &HybridState) -> Vec<f64> {
    std::iter::once(st.t)
        .chain(st.q.iter().copied())
        .chain(st.qd.iter().copied())
        .collect()
}

pub(crate) fn scalar<M: Model>(w: &Walker<M>, s: &HybridState, steps: usize) -> Trace {
    let mut sim = Simulator::new(w, SimOptions::default());
    let mut st = s.clone();
    let mut out = vec![];
    for _ in 0..steps {
        if let Err(e) = sim.step(&mut st, &mut Quiet) {
            return (out, Some(e));
        }
        out.push(flat(&st));
    }
    (out, None)
}

pub(crate) fn batch<M: Model, const L: usize>(
    w: &Walker<M>,
    s: &[HybridState],
    steps: usize,
) -> Vec<Trace> {
    let mut sim = BatchSimulator::<_, L>::new(w, SimOptions::default()).unwrap();
    let mut seen = vec![vec![]; s.len()];
    let ends = sim.run(s, |task, st| {
        seen[task].push(flat(st));
        if seen[task].len() == steps {
            Flow::Stop
        } else {
            Flow::Continue
        }
    });
    seen.into_iter()
        .zip(ends)
        .map(|(v, e)| (v, e.error))
        .collect()
}

fn kind(e: &Option<SimError>) -> &'static str {
    match e {
        None => "none",
        Some(SimError::Fell { .. }) => "fell",
        Some(SimError::StepTooLong { .. }) => "step too long",
        Some(_) => "other",
    }
}

/// Batch and scalar agree to `tol` on every step time and section state, and fail in the same
/// step with the same kind; returns the largest difference.
fn compare<M: Model>(
    w: &Walker<M>,
    s: &[HybridState],
    got: &[Trace],
    steps: usize,
    tol: f64,
) -> f64 {
    let mut worst = 0.0f64;
    for (i, (st, (b, be))) in s.iter().zip(got).enumerate() {
        let (want, we) = scalar(w, st, steps);
        assert_eq!(
            (b.len(), kind(be)),
            (want.len(), kind(&we)),
            "task {i}: {be:?} vs {we:?}"
        );
        for (x, y) in b.iter().zip(&want) {
            for (a, c) in x.iter().zip(y) {
                worst = worst.max((a - c).abs());
            }
        }
    }
    assert!(worst <= tol, "{worst:e}");
    eprintln!("{}: batch − scalar ≤ {worst:e}", w.info.name);
    worst
}

pub(crate) fn bits(t: &Trace) -> (Vec<Vec<u64>>, &'static str) {
    let steps =
        t.0.iter()
            .map(|x| x.iter().map(|v| v.to_bits()).collect())
            .collect();
    (steps, kind(&t.1))
}

/// pw from seven states (one far from the gait: it falls), on 4 lanes: ≤ 1e-10 against the
/// scalar simulator (measured 9.2e-13), the fall at the same step; each task bit-identical
/// alone, in reverse order and on 8 lanes.
#[test]
fn pw_batch_matches_scalar_and_lanes_are_independent() {
    let w = walker(Pw, &[]);
    let s = starts(&w, &[0.0, 0.01, -0.01, 0.4, 0.02, -0.02, 0.005]);
    let got = batch::<_, 4>(&w, &s, 8);
    compare(&w, &s, &got, 8, 1e-10);
    assert_eq!(kind(&got[3].1), "fell");
    assert!(got.iter().filter(|t| t.1.is_none()).count() >= 4);
    let mut rev = s.clone();
    rev.reverse();
    let rev = batch::<_, 4>(&w, &rev, 8);
    let eight = batch::<_, 8>(&w, &s, 8);
    for i in 0..s.len() {
        let alone = batch::<_, 4>(&w, &s[i..=i], 8);
        for other in [&alone[0], &rev[s.len() - 1 - i], &eight[i]] {
            assert_eq!(bits(&got[i]), bits(other), "task {i}");
        }
    }
}

/// slip: two modes, the double support constrained; lanes in different modes at once
/// (measured 7.7e-13 against the scalar simulator).
#[test]
fn slip_batch_matches_scalar() {
    let w = walker(Slip, &[]);
    let s = starts(&w, &[0.0, 0.01, -0.01, 0.03, 0.6]);
    let got = batch::<_, 4>(&w, &s, 4);
    compare(&w, &s, &got, 4, 1e-10);
    let alone = batch::<_, 4>(&w, &s[1..=1], 4);
    assert_eq!(bits(&got[1]), bits(&alone[0]));
}

/// The lane code's copies for wider instruction sets (`gaitlab_runtime::simd`: AVX2,
/// AVX-512) give the portable copy's bits: the commands' `DynModel` (its lockstep trial and
/// the erased model's lane functions have the copies) for pw on 4 and 8 lanes, and slip
/// (lanes in a constrained mode). On a processor without them only the portable copy runs, and
/// the test says so.
#[test]
fn every_instruction_set_gives_the_same_bits() {
    let isas = Isa::available();
    eprintln!("instruction sets of this processor: {isas:?}");
    fn under<M: Model, const L: usize>(
        isa: Isa,
        w: &Walker<M>,
        s: &[HybridState],
        n: usize,
    ) -> Vec<Trace> {
        simd::limited(isa, || {
            assert_eq!(simd::current(), isa);
            batch::<_, L>(w, s, n)
        })
    }
    fn same<M: Model, const L: usize>(isas: &[Isa], w: &Walker<M>, s: &[HybridState], n: usize) {
        let want = under::<_, L>(Isa::Portable, w, s, n);
        assert!(
            want.iter().any(|t| t.0.len() == n),
            "a task completes its steps"
        );
        for &isa in &isas[1..] {
            let got = under::<_, L>(isa, w, s, n);
            for (i, (g, x)) in got.iter().zip(&want).enumerate() {
                let name = w.info.name;
                assert_eq!(bits(g), bits(x), "{name}, {isa:?}, {L} lanes, task {i}");
            }
        }
    }
    let pw = walker(DynModel::new(&Pw), &[]);
    let s = starts(
        &pw,
        &[0.0, 0.01, -0.01, 0.4, 0.02, -0.02, 0.005, 0.015, -0.005],
    );
    same::<_, 4>(&isas, &pw, &s, 6);
    same::<_, 8>(&isas, &pw, &s, 6);
    let slip = walker(DynModel::new(&Slip), &[]);
    let s = starts(&slip, &[0.0, 0.01, -0.01, 0.03, 0.6]);
    same::<_, 4>(&isas, &slip, &s, 3);
}

//! Brute-force sweeps: at each value, many steps from the continued gait (or random starts)
//! and the last few kept.

use gaitlab_runtime::gait::{
    self, SectionPoint, characteristics, detect_period, legs_symmetric, random_search,
    simulate_steps, with_energy,
};
use gaitlab_runtime::hybrid::SimOptions;
use gaitlab_runtime::model::{LegAssignment, Model};
use gaitlab_runtime::walker::Walker;

use super::{Row, SweepSettings};
use crate::app;

/// Brute force at one value: N steps from the continued gait (slightly perturbed, so an
/// unstable orbit is left) or from random initial conditions; the last `keep` steps.
pub(super) fn brute_value<M: Model>(
    w: &Walker<M>,
    v: f64,
    start: Option<SectionPoint>,
    s: &SweepSettings,
    seed: u64,
    opts: &SimOptions,
) -> Vec<Row> {
    let fail = |msg: String| vec![Row::status_only(v, msg)];
    let mut start = match start {
        Some(mut p) => {
            for x in p.x.iter_mut() {
                *x *= 1.0 + 1e-6;
            }
            if let Some(e) = gait::target_energy(w) {
                p = with_energy(w, &p, e).unwrap_or(p);
            }
            p
        }
        None => match app::guess_point(w) {
            Ok(p) => p,
            Err(e) => return fail(e.to_string()),
        },
    };
    let transient = s.steps.saturating_sub(s.keep);
    let mut run = simulate_steps(w, &start, transient, opts);
    if run.is_err() {
        // Random initial conditions, as the thesis does when a walker falls.
        let guess = app::guess_point(w).unwrap_or(start.clone());
        match random_search(w, &guess, seed, 20, transient.max(1), opts) {
            Ok((fp, _)) => {
                start = fp.point;
                run = simulate_steps(w, &start, transient, opts);
            }
            Err(e) => return fail(format!("fell: {e}")),
        }
    }
    let run = match run {
        Ok(r) => r,
        Err(e) => return fail(format!("fell: {e}")),
    };
    let last = run.points.last().unwrap().clone();
    let tail = match simulate_steps(w, &last, s.keep, opts) {
        Ok(t) => t,
        Err(e) => return fail(format!("fell: {e}")),
    };
    // The period of the last `keep` steps (compared with up to 32 steps before them).
    let mut all = run.points.clone();
    all.extend(tail.points.iter().skip(1).cloned());
    let period = detect_period(&all, legs_symmetric(w), 1e-6);
    // Characteristics of the kept steps, starting at the first with leg A in stance.
    let from = tail
        .points
        .iter()
        .position(|p| p.legs == LegAssignment::A_STANCE)
        .unwrap_or(0);
    let ch = match characteristics(w, &tail.points[from], s.keep, opts) {
        Ok(c) => c,
        Err(e) => return fail(format!("fell: {e}")),
    };
    ch.into_iter()
        .enumerate()
        .map(|(k, c)| Row {
            value: v,
            branch: 0,
            step: k + 1,
            stance_leg: c.stance_leg.clone(),
            stable: Some(period.is_some()),
            period: Some(period.unwrap_or(0)),
            ch: Some(c),
            status: if period.is_some() {
                "ok".into()
            } else {
                "no period up to 32 (chaotic or transient)".into()
            },
        })
        .collect()
}

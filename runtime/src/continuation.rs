//! Natural-parameter continuation of periodic gaits over a grid of one scalar parameter, with
//! pseudo-arclength continuation around folds ([`crate::arclength`]) and branch switching at
//! period doublings. `gaitlab sweep` follows gaits over a parameter grid with it; the gait
//! search ([`crate::search`]) follows the gaits of the spec's default parameters to the
//! requested ones (a homotopy s ∈ [0, 1] between the two parameter sets).

use nalgebra::DMatrix;

use crate::arclength::{self, ArcSettings, Continued, Fold};
use crate::error::GaitError;
use crate::gait::{
    FixedPoint, NewtonOptions, detect_period, find_fixed_point, floquet, legs_symmetric,
    simulate_steps, target_energy, with_energy,
};
use crate::hybrid::SimOptions;
use crate::model::Model;
use crate::walker::Walker;

/// Continuation state along the grid for one branch.
struct Branch {
    id: usize,
    k: usize,
    /// +1: followed up the grid, −1: down.
    dir: isize,
    /// Solutions at the grid values visited (index, fixed point).
    points: Vec<(usize, FixedPoint)>,
}

/// Real eigenvector of `j` for the eigenvalue nearest `target` (by inverse iteration).
pub fn eigenvector(j: &DMatrix<f64>, target: f64) -> Option<nalgebra::DVector<f64>> {
    let n = j.nrows();
    let a = j - DMatrix::identity(n, n) * (target + 1e-7);
    let lu = a.lu();
    let mut v = nalgebra::DVector::from_element(n, 1.0);
    for _ in 0..30 {
        let w = lu.solve(&v)?;
        let nw = w.norm();
        if !(nw > 0.0) || !nw.is_finite() {
            return None;
        }
        v = w / nw;
    }
    Some(v)
}

/// Follows branches over all grid values (sequential and deterministic). The main branch starts
/// from `start`, a fixed point of the walker `walker_at(values[anchor])`, and is followed up and
/// down the grid; doubled branches are followed onwards in the direction in which they were
/// found.
///
/// On the grid each branch is continued at fixed parameter values (secant predictor, Newton on
/// P^k(x) − x = 0). With `switch_branches`, where that fails at the next value, or a real
/// Floquet multiplier crosses +1 between two values (Newton may have jumped to another branch
/// near a fold), the branch is followed from its last two solutions by pseudo-arclength
/// continuation ([`arclength::follow`]): through to the next grid value, or around a
/// fold (reported in `folds`) and back over the grid, where the gaits at the first two grid
/// values crossed start a new branch (new id, same k, opposite direction) that is continued
/// like any other. At most 10 branches are followed. Returns for each grid index the solutions
/// (branch id, fixed point), and the folds.
pub fn continuation<M: Model>(
    walker_at: &dyn Fn(f64) -> Result<Walker<M>, GaitError>,
    values: &[f64],
    anchor: usize,
    start: FixedPoint,
    opts: &SimOptions,
    switch_branches: bool,
) -> Result<Continued, GaitError> {
    let nopts = NewtonOptions::default();
    let n = values.len();
    let mut out: Vec<Vec<(usize, FixedPoint)>> = vec![Vec::new(); n];
    let mut folds: Vec<Fold> = Vec::new();
    let k0 = start.steps;
    let g0 = start;
    out[anchor].push((0, g0.clone()));
    let mut branches = vec![
        Branch {
            id: 0,
            k: k0,
            dir: 1,
            points: vec![(anchor, g0.clone())],
        },
        Branch {
            id: 0,
            k: k0,
            dir: -1,
            points: vec![(anchor, g0)],
        },
    ];
    let mut next_id = 1;
    let mut bi = 0;
    let count = |m: &[(f64, f64)]| {
        m.iter()
            .filter(|(a, b)| b.abs() < 1e-9 && *a < -1.0)
            .count()
    };
    // Real multipliers beyond +1 (their number changes at a fold).
    let count_up = |m: &[(f64, f64)]| m.iter().filter(|(a, b)| b.abs() < 1e-9 && *a > 1.0).count();
    let walker_opt = |v: f64| walker_at(v).ok();
    let arc_settings = ArcSettings::default();
    while bi < branches.len() {
        let dir = branches[bi].dir;
        let mut i = branches[bi].points.last().unwrap().0;
        let mut pending_flip = false;
        loop {
            let i1 = i as isize + dir;
            if i1 < 0 || i1 >= n as isize {
                break;
            }
            let i1 = i1 as usize;
            let w1 = walker_at(values[i1])?;
            let b = &branches[bi];
            let cur = b.points.last().unwrap().1.clone();
            // Secant predictor from the last two solutions of this branch.
            let mut guess = cur.point.clone();
            if b.points.len() >= 2 {
                let (ip, prev) = &b.points[b.points.len() - 2];
                let r = (values[i1] - values[i]) / (values[i] - values[*ip]);
                if r.is_finite() {
                    for (g, (a, c)) in guess
                        .x
                        .iter_mut()
                        .zip(prev.point.x.iter().zip(&cur.point.x))
                    {
                        *g = c + r * (c - a);
                    }
                }
            }
            if let Some(e) = target_energy(&w1) {
                guess = with_energy(&w1, &guess, e).unwrap_or(guess);
            }
            let k = b.k;
            let next = find_fixed_point(&w1, &guess, k, opts, &nopts)
                .or_else(|_| find_fixed_point(&w1, &cur.point, k, opts, &nopts));
            let mut m0 = floquet(&walker_at(values[i])?, &cur);
            // The new solutions on this branch: the next grid value, or (pseudo-arclength) the
            // grid values reached past a difficult stretch.
            let mut steps = Vec::new();
            let mut ended = false;
            match next {
                Ok(fp1) if !switch_branches || count_up(&m0) == count_up(&floquet(&w1, &fp1)) => {
                    steps.push((i1, fp1));
                }
                Err(_) if !switch_branches => break, // the branch ends (a fold, or the gait is lost)
                _ => {
                    let prev = (b.points.len() >= 2).then(|| {
                        let (ip, p) = &b.points[b.points.len() - 2];
                        (values[*ip], &p.point)
                    });
                    let arc = arclength::follow(
                        &walker_opt,
                        k,
                        prev,
                        (values[i], &cur.point),
                        dir,
                        values,
                        opts,
                        &nopts,
                        &arc_settings,
                    );
                    steps = arc.before;
                    if !arc.folds.is_empty() {
                        // Around a fold: this branch ends here and the other side, crossed on
                        // the way back, is a new branch.
                        ended = true;
                        for f in arc.folds {
                            let known = folds
                                .iter()
                                .any(|g| (g.value - f.value).abs() <= 1e-9 * (1.0 + f.value.abs()));
                            if !known {
                                folds.push(f);
                            }
                        }
                        let seen = arc.after.first().is_some_and(|(j, fp)| {
                            out[*j].iter().any(|(_, q)| {
                                q.steps == fp.steps
                                    && q.point
                                        .x
                                        .iter()
                                        .zip(&fp.point.x)
                                        .all(|(a, c)| (a - c).abs() < 1e-7 * (1.0 + c.abs()))
                            })
                        });
                        if !arc.after.is_empty() && !seen && branches.len() < 10 {
                            for (j, fp) in &arc.after {
                                out[*j].push((next_id, fp.clone()));
                            }
                            branches.push(Branch {
                                id: next_id,
                                k,
                                dir: arc.dir_after,
                                points: arc.after,
                            });
                            next_id += 1;
                        }
                    }
                    if steps.is_empty() {
                        break; // the branch ends (the gait is lost, or it turned at a fold)
                    }
                }
            }
            for (j, fp1) in steps {
                let m1 = floquet(&walker_at(values[j])?, &fp1);
                if count(&m0) != count(&m1) {
                    pending_flip = true;
                }
                let id = branches[bi].id;
                branches[bi].points.push((j, fp1.clone()));
                out[j].push((id, fp1.clone()));
                // Past a period doubling (a multiplier crossed −1) the doubled branch is sought
                // on the side where this branch is unstable, repeatedly at the next values until
                // it is found (near the bifurcation the doubled orbit is close and weakly
                // attracting).
                if switch_branches && pending_flip && count(&m1) > 0 && branches.len() < 10 {
                    let wj = walker_at(values[j])?;
                    if let Some(fp2) = doubled_branch(&wj, &fp1, k, opts, &nopts) {
                        out[j].push((next_id, fp2.clone()));
                        branches.push(Branch {
                            id: next_id,
                            k: 2 * k,
                            dir,
                            points: vec![(j, fp2)],
                        });
                        next_id += 1;
                        pending_flip = false;
                    }
                }
                m0 = m1;
                i = j;
            }
            if ended {
                break;
            }
        }
        bi += 1;
    }
    for o in out.iter_mut() {
        o.sort_by_key(|x| x.0);
    }
    Ok(Continued { gaits: out, folds })
}

/// A doubled orbit next to an orbit of the k-step map whose multiplier has passed −1.
pub fn doubled_branch<M: Model>(
    w: &Walker<M>,
    fp: &FixedPoint,
    k: usize,
    opts: &SimOptions,
    nopts: &NewtonOptions,
) -> Option<FixedPoint> {
    let distinct = |f: &FixedPoint| {
        f.point
            .x
            .iter()
            .zip(&fp.point.x)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
            > 1e-6
    };
    if let Some(v) = eigenvector(&fp.monodromy, -1.0) {
        for eps in [1e-3, 1e-2, 3e-2, 1e-1] {
            for sign in [1.0, -1.0] {
                let mut g = fp.point.clone();
                for (x, d) in g.x.iter_mut().zip(v.iter()) {
                    *x += sign * eps * d;
                }
                if let Some(e) = target_energy(w) {
                    g = with_energy(w, &g, e).unwrap_or(g);
                }
                if let Ok(f2) = find_fixed_point(w, &g, 2 * k, opts, nopts) {
                    if distinct(&f2) {
                        return Some(f2);
                    }
                }
            }
        }
    }
    // A run from next to the unstable orbit.
    let mut g = fp.point.clone();
    for x in g.x.iter_mut() {
        *x *= 1.0 + 1e-4;
    }
    let run = simulate_steps(w, &g, 400, opts).ok()?;
    let p = detect_period(&run.points, legs_symmetric(w), 1e-7)?;
    if p != 2 * k {
        return None;
    }
    let start = run.points.iter().rev().find(|q| q.legs == fp.point.legs)?;
    find_fixed_point(w, start, p, opts, nopts)
        .ok()
        .filter(distinct)
}

//! Natural-parameter continuation of periodic gaits over a grid of one scalar parameter, with
//! pseudo-arclength continuation around folds ([`crate::arclength`]) and branch switching at
//! period doublings. `gaitlab sweep` follows gaits over a parameter grid with it; the gait
//! search ([`crate::search`]) follows the gaits of the spec's default parameters to the
//! requested ones (a homotopy s ∈ [0, 1] between the two parameter sets).

use nalgebra::DMatrix;

use crate::arclength::{self, ArcSettings, Continued, Fold};
use crate::error::GaitError;
use crate::gait::{
    FixedPoint, NewtonOptions, SectionPoint, detect_period, find_fixed_point, floquet,
    legs_symmetric, simulate_steps, target_energy, with_energy,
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
    let mut grid = Grid::new(walker_at, values, anchor, start, opts, switch_branches);
    let mut bi = 0;
    while bi < grid.branches.len() {
        grid.follow_branch(bi)?;
        bi += 1;
    }
    for o in grid.out.iter_mut() {
        o.sort_by_key(|x| x.0);
    }
    Ok(Continued {
        gaits: grid.out,
        folds: grid.folds,
    })
}

/// Most branches followed in one continuation.
const MAX_BRANCHES: usize = 10;

/// Real multipliers beyond −1 (their number changes at a period doubling).
fn count_below_minus_one(m: &[(f64, f64)]) -> usize {
    m.iter()
        .filter(|(a, b)| b.abs() < 1e-9 && *a < -1.0)
        .count()
}

/// Real multipliers beyond +1 (their number changes at a fold).
fn count_above_one(m: &[(f64, f64)]) -> usize {
    m.iter().filter(|(a, b)| b.abs() < 1e-9 && *a > 1.0).count()
}

/// The state of a continuation over the grid: the solutions found at each value, the folds,
/// and the branches (followed one after the other, in the order they were found).
struct Grid<'a, M: Model> {
    walker_at: &'a dyn Fn(f64) -> Result<Walker<M>, GaitError>,
    values: &'a [f64],
    opts: &'a SimOptions,
    switch_branches: bool,
    nopts: NewtonOptions,
    arc_settings: ArcSettings,
    /// For each grid index: (branch id, fixed point).
    out: Vec<Vec<(usize, FixedPoint)>>,
    folds: Vec<Fold>,
    branches: Vec<Branch>,
    next_id: usize,
}

impl<'a, M: Model> Grid<'a, M> {
    /// The main branch (id 0) through `start` at `values[anchor]`, to be followed both ways.
    fn new(
        walker_at: &'a dyn Fn(f64) -> Result<Walker<M>, GaitError>,
        values: &'a [f64],
        anchor: usize,
        start: FixedPoint,
        opts: &'a SimOptions,
        switch_branches: bool,
    ) -> Self {
        let mut out: Vec<Vec<(usize, FixedPoint)>> = vec![Vec::new(); values.len()];
        let k0 = start.steps;
        out[anchor].push((0, start.clone()));
        let branches = vec![
            Branch {
                id: 0,
                k: k0,
                dir: 1,
                points: vec![(anchor, start.clone())],
            },
            Branch {
                id: 0,
                k: k0,
                dir: -1,
                points: vec![(anchor, start)],
            },
        ];
        Grid {
            walker_at,
            values,
            opts,
            switch_branches,
            nopts: NewtonOptions::default(),
            arc_settings: ArcSettings::default(),
            out,
            folds: Vec::new(),
            branches,
            next_id: 1,
        }
    }

    /// Follows branch `bi` value by value in its direction until it leaves the grid or ends.
    fn follow_branch(&mut self, bi: usize) -> Result<(), GaitError> {
        let dir = self.branches[bi].dir;
        let mut i = self.branches[bi].points.last().unwrap().0;
        let mut pending_flip = false;
        loop {
            let i1 = i as isize + dir;
            if i1 < 0 || i1 >= self.values.len() as isize {
                break;
            }
            let Some((steps, ended, m0)) = self.next_solutions(bi, i, i1 as usize)? else {
                break; // the branch ends (a fold, or the gait is lost)
            };
            i = self.accept(bi, i, steps, m0, &mut pending_flip)?;
            if ended {
                break;
            }
        }
        Ok(())
    }

    /// The secant predictor at `values[i1]` from the last two solutions of branch `b` (the last
    /// one, `cur`, at `values[i]`), moved onto the energy level of `w1` for conservative walkers.
    fn predict(
        &self,
        b: &Branch,
        i: usize,
        i1: usize,
        cur: &FixedPoint,
        w1: &Walker<M>,
    ) -> SectionPoint {
        let values = self.values;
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
        if let Some(e) = target_energy(w1) {
            guess = with_energy(w1, &guess, e).unwrap_or(guess);
        }
        guess
    }

    /// The new solutions of branch `bi` past `values[i]` towards `values[i1]`: the gait at the
    /// next value, or (pseudo-arclength, [`Grid::around`]) the grid values reached past a
    /// difficult stretch, whether the branch ended at a fold, and the multipliers at
    /// `values[i]`. None: the branch ends here.
    #[allow(clippy::type_complexity)]
    fn next_solutions(
        &mut self,
        bi: usize,
        i: usize,
        i1: usize,
    ) -> Result<Option<(Vec<(usize, FixedPoint)>, bool, Vec<(f64, f64)>)>, GaitError> {
        let (walker_at, values, opts) = (self.walker_at, self.values, self.opts);
        let w1 = walker_at(values[i1])?;
        let b = &self.branches[bi];
        let cur = b.points.last().unwrap().1.clone();
        let guess = self.predict(b, i, i1, &cur, &w1);
        let k = b.k;
        let next = find_fixed_point(&w1, &guess, k, opts, &self.nopts)
            .or_else(|_| find_fixed_point(&w1, &cur.point, k, opts, &self.nopts));
        let m0 = floquet(&walker_at(values[i])?, &cur);
        match next {
            Ok(fp1)
                if !self.switch_branches
                    || count_above_one(&m0) == count_above_one(&floquet(&w1, &fp1)) =>
            {
                return Ok(Some((vec![(i1, fp1)], false, m0)));
            }
            Err(_) if !self.switch_branches => return Ok(None),
            _ => {}
        }
        let (steps, ended) = self.around(bi, i, &cur);
        if steps.is_empty() {
            return Ok(None); // the gait is lost, or the branch turned at a fold
        }
        Ok(Some((steps, ended, m0)))
    }

    /// Pseudo-arclength continuation of branch `bi` from its last solution `cur` at
    /// `values[i]`: the grid solutions before any fold, and whether it went around a fold
    /// (then the folds are recorded, and the other side, crossed on the way back, becomes a
    /// new branch unless it is known already).
    fn around(
        &mut self,
        bi: usize,
        i: usize,
        cur: &FixedPoint,
    ) -> (Vec<(usize, FixedPoint)>, bool) {
        let (walker_at, values) = (self.walker_at, self.values);
        let b = &self.branches[bi];
        let (k, dir) = (b.k, b.dir);
        let prev = (b.points.len() >= 2).then(|| {
            let (ip, p) = &b.points[b.points.len() - 2];
            (values[*ip], &p.point)
        });
        let walker_opt = |v: f64| walker_at(v).ok();
        let arc = arclength::follow(
            &walker_opt,
            k,
            prev,
            (values[i], &cur.point),
            dir,
            values,
            self.opts,
            &self.nopts,
            &self.arc_settings,
        );
        if arc.folds.is_empty() {
            return (arc.before, false);
        }
        for f in arc.folds {
            let known = self
                .folds
                .iter()
                .any(|g| (g.value - f.value).abs() <= 1e-9 * (1.0 + f.value.abs()));
            if !known {
                self.folds.push(f);
            }
        }
        self.branch_after_fold(k, arc.after, arc.dir_after);
        (arc.before, true)
    }

    /// The solutions crossed after a fold start a new branch (of the k-step map, followed in
    /// direction `dir`), unless the first of them is known already or there are enough
    /// branches.
    fn branch_after_fold(&mut self, k: usize, after: Vec<(usize, FixedPoint)>, dir: isize) {
        let seen = after.first().is_some_and(|(j, fp)| {
            self.out[*j].iter().any(|(_, q)| {
                q.steps == fp.steps
                    && q.point
                        .x
                        .iter()
                        .zip(&fp.point.x)
                        .all(|(a, c)| (a - c).abs() < 1e-7 * (1.0 + c.abs()))
            })
        });
        if after.is_empty() || seen || self.branches.len() >= MAX_BRANCHES {
            return;
        }
        for (j, fp) in &after {
            self.out[*j].push((self.next_id, fp.clone()));
        }
        self.branches.push(Branch {
            id: self.next_id,
            k,
            dir,
            points: after,
        });
        self.next_id += 1;
    }

    /// Adds the new solutions `steps` to branch `bi` (last at `values[i]`, multipliers `m0`
    /// there) and returns the index of the last. Past a period doubling (a multiplier crossed
    /// −1) the doubled branch is sought on the side where this branch is unstable, repeatedly
    /// at the next values until it is found (near the bifurcation the doubled orbit is close
    /// and weakly attracting).
    fn accept(
        &mut self,
        bi: usize,
        mut i: usize,
        steps: Vec<(usize, FixedPoint)>,
        mut m0: Vec<(f64, f64)>,
        pending_flip: &mut bool,
    ) -> Result<usize, GaitError> {
        let (walker_at, values) = (self.walker_at, self.values);
        let (k, dir) = (self.branches[bi].k, self.branches[bi].dir);
        for (j, fp1) in steps {
            let m1 = floquet(&walker_at(values[j])?, &fp1);
            if count_below_minus_one(&m0) != count_below_minus_one(&m1) {
                *pending_flip = true;
            }
            let id = self.branches[bi].id;
            self.branches[bi].points.push((j, fp1.clone()));
            self.out[j].push((id, fp1.clone()));
            if self.switch_branches
                && *pending_flip
                && count_below_minus_one(&m1) > 0
                && self.branches.len() < MAX_BRANCHES
            {
                let wj = walker_at(values[j])?;
                if let Some(fp2) = doubled_branch(&wj, &fp1, k, self.opts, &self.nopts) {
                    self.out[j].push((self.next_id, fp2.clone()));
                    self.branches.push(Branch {
                        id: self.next_id,
                        k: 2 * k,
                        dir,
                        points: vec![(j, fp2)],
                    });
                    self.next_id += 1;
                    *pending_flip = false;
                }
            }
            m0 = m1;
            i = j;
        }
        Ok(i)
    }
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

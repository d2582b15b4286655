//! Pseudo-arclength continuation of periodic gaits through folds (saddle-node / turning points).
//!
//! A branch of gaits is a curve of solutions y = (x, λ) of
//!
//! ```text
//!   G(x, λ) = P^k(x; λ) − x = 0                       (k-step map P^k, section point x)
//!   E(x; λ) − E*(λ) = 0                               (conservative walkers only)
//! ```
//!
//! where λ is the varied parameter. Natural-parameter continuation (solving at fixed λ) breaks
//! down at a fold, where the curve turns back in λ and a Floquet multiplier passes +1. Here the
//! curve is parametrised by (pseudo-)arclength s instead: from a solution y₀ with unit tangent t₀
//! the next solution solves the augmented system
//!
//! ```text
//!   G(x, λ) = 0,   t₀ᵀ S⁻¹ (y − y₀) − Δs = 0,         S = diag(s_x, …, s_x, s_λ)
//! ```
//!
//! by Newton from the predictor y₀ + Δs S t₀, with the Jacobian
//! `[DP^k − I, ∂P^k/∂λ; t₀ᵀ S⁻¹]`, which stays regular at a simple fold. DP^k comes from the
//! variational equations with saltation matrices ([`period_map`]), ∂P^k/∂λ from a central
//! difference of the step map in λ (step 1e-7 · max(|λ|, grid spacing)). S scales the unknowns so that one grid spacing of λ and the
//! change of x over one grid spacing have unit length (s_λ = grid spacing, s_x = |Δx| per grid
//! spacing from the last two solutions). The tangent t at a solution spans the null space of
//! `[G_x, G_λ] S` (oriented along the previous tangent). A fold is a sign change of dλ/ds = t_λ;
//! it is located by solving t_λ(s) = 0 along the curve (regula falsi in s, each evaluation a
//! corrector solve). Where the curve crosses a grid value λ_i, the crossing λ(s) = λ_i is
//! located the same way and the gait there is corrected at fixed λ_i with [`find_fixed_point`],
//! so that grid solutions are those of the natural continuation.
//!
//! Conservative walkers (slip, slpw: `gait::target_energy(w).is_some()`) treat the energy like
//! [`find_fixed_point`]: far from the solution the overdetermined system (all of G = 0 and the
//! energy condition) is solved in the least-squares sense; close to it (residual < 1e-7) the
//! component of G along ∇E is replaced by the energy condition, a square consistent system.
//! The energy condition's derivative in λ, ∂E/∂λ − dE*/dλ, is also a central difference, which
//! covers λ being the energy parameter itself (then ∂P/∂λ = 0 and dE*/dλ = 1).
//!
//! Step size control: Δs starts at 0.5, halves when the corrector fails (or the tangent turns by
//! more than 45° in one step), grows by 1.5 after a corrector converging in at most 3 iterations,
//! and stays within [1e-3, 3] (about two grid spacings). Everything is sequential and
//! deterministic.

use nalgebra::{DMatrix, DVector};

use crate::gait::{
    FixedPoint, NewtonOptions, SectionPoint, energy_at, energy_gradient, find_fixed_point,
    orthonormal_complement, period_map, target_energy,
};
use crate::hybrid::SimOptions;
use crate::model::Model;
use crate::walker::Walker;

/// A fold (turning point) of a branch: the parameter value where the branch turns back, and the
/// gait there (its monodromy has a Floquet multiplier +1).
#[derive(Clone, Debug)]
pub struct Fold {
    pub value: f64,
    pub fixed_point: FixedPoint,
}

/// The result of a continuation over a parameter grid.
#[derive(Clone, Debug, Default)]
pub struct Continued {
    /// For each grid index the solutions found there: (branch id, fixed point), by branch id.
    pub gaits: Vec<Vec<(usize, FixedPoint)>>,
    /// The folds found on the branches, in the order they were found.
    pub folds: Vec<Fold>,
}

/// What one pseudo-arclength run found.
#[derive(Clone, Debug, Default)]
pub struct Arc {
    /// Solutions at the grid values crossed in the starting direction before any fold (grid
    /// index, fixed point corrected at that value with [`find_fixed_point`]). When there is no
    /// fold the run stops at the first step that crosses grid values: the branch goes on over
    /// the grid from there.
    pub before: Vec<(usize, FixedPoint)>,
    /// Folds passed, in order.
    pub folds: Vec<Fold>,
    /// Solutions at the grid values crossed after the last fold (at most 2, enough for the
    /// secant predictor of the grid continuation), in the order crossed.
    pub after: Vec<(usize, FixedPoint)>,
    /// Direction on the grid (+1 up, −1 down) in which `after` was crossed.
    pub dir_after: isize,
}

/// Settings of the pseudo-arclength run (scaled arclength units, see the module doc).
#[derive(Clone, Debug)]
pub struct ArcSettings {
    pub ds0: f64,
    pub ds_min: f64,
    pub ds_max: f64,
    pub max_steps: usize,
    /// Grid crossings recorded after a fold before the run stops.
    pub crossings_after_fold: usize,
}

impl Default for ArcSettings {
    fn default() -> Self {
        ArcSettings {
            ds0: 0.5,
            ds_min: 1e-3,
            ds_max: 3.0,
            max_steps: 300,
            crossings_after_fold: 2,
        }
    }
}

/// Formats a parameter value with 10 significant digits (for summaries).
pub fn fmt_value(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = (9 - v.abs().log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// The map and its derivatives at (x, λ).
#[derive(Clone)]
struct Eval {
    /// G = P^k(x; λ) − x.
    g: DVector<f64>,
    /// [DP^k − I, ∂P^k/∂λ] (n × (n+1)).
    a: DMatrix<f64>,
    /// DP^k (the monodromy).
    jac: DMatrix<f64>,
    /// Conservative walkers: (E − E*)/scale, its gradient in (x, λ) over scale, and ∇E.
    energy: Option<(f64, DVector<f64>, DVector<f64>)>,
}

/// A point of the solution curve.
#[derive(Clone)]
struct CurvePoint {
    x: SectionPoint,
    lambda: f64,
    ev: Eval,
    residual: f64,
    iterations: usize,
}

struct Curve<'a, M: Model> {
    walker_at: &'a dyn Fn(f64) -> Option<Walker<M>>,
    k: usize,
    opts: &'a SimOptions,
    tol: f64,
    /// Scales of x and λ (S in the module doc).
    sx: f64,
    sl: f64,
    /// Finite-difference step in λ.
    dl: f64,
}

impl<M: Model> Curve<'_, M> {
    fn n(&self, x: &SectionPoint) -> usize {
        x.x.len()
    }

    /// G, [G_x, G_λ] and the energy condition at (x, λ).
    fn eval(&self, x: &SectionPoint, lambda: f64) -> Option<Eval> {
        let n = self.n(x);
        let w = (self.walker_at)(lambda)?;
        let (px, jac, _) = period_map(&w, x, self.k, self.opts, true).ok()?;
        let jac = jac?;
        let g = DVector::from_iterator(n, (0..n).map(|i| px.x[i] - x.x[i]));
        // ∂P/∂λ: central difference of the step map in λ (one-sided where a neighbouring
        // value is not a valid walker).
        let side = |s: f64| -> Option<(Walker<M>, DVector<f64>)> {
            let ws = (self.walker_at)(lambda + s * self.dl)?;
            let (p, _, _) = period_map(&ws, x, self.k, self.opts, false).ok()?;
            Some((ws, DVector::from_vec(p.x)))
        };
        let (plus, minus) = (side(1.0), side(-1.0));
        let pxv = DVector::from_vec(px.x.clone());
        let dpdl = match (&plus, &minus) {
            (Some(p), Some(m)) => (&p.1 - &m.1) / (2.0 * self.dl),
            (Some(p), None) => (&p.1 - &pxv) / self.dl,
            (None, Some(m)) => (&pxv - &m.1) / self.dl,
            (None, None) => return None,
        };
        let mut a = &jac - DMatrix::identity(n, n);
        a = a.insert_column(n, 0.0);
        a.set_column(n, &dpdl);
        let energy = target_energy(&w).map(|e| {
            let scale = e.abs().max(1.0);
            let r = |wv: &Walker<M>| energy_at(wv, x) - target_energy(wv).unwrap_or(e);
            let r0 = r(&w);
            let drdl = match (&plus, &minus) {
                (Some(p), Some(m)) => (r(&p.0) - r(&m.0)) / (2.0 * self.dl),
                (Some(p), None) => (r(&p.0) - r0) / self.dl,
                (None, Some(m)) => (r0 - r(&m.0)) / self.dl,
                (None, None) => 0.0,
            };
            let ge = energy_gradient(&w, x);
            let mut grad = DVector::zeros(n + 1);
            for c in 0..n {
                grad[c] = ge[c] / scale;
            }
            grad[n] = drdl / scale;
            (r0 / scale, grad, ge)
        });
        Some(Eval { g, a, jac, energy })
    }

    /// The equations of the curve (without the arclength condition) and their Jacobian in
    /// (x, λ): G = 0 (and E = E*); least squares far from a solution, projected close to it.
    fn system(&self, ev: &Eval, projected: bool) -> (DVector<f64>, DMatrix<f64>) {
        let n = ev.g.len();
        match &ev.energy {
            None => (ev.g.clone(), ev.a.clone()),
            Some((r, grad, _)) if !projected => {
                let f = ev.g.clone().insert_row(n, *r);
                let mut m = ev.a.clone().insert_row(n, 0.0);
                m.set_row(n, &grad.transpose());
                (f, m)
            }
            Some((r, grad, ge)) => {
                let t = orthonormal_complement(ge);
                let f = (t.transpose() * &ev.g).insert_row(n - 1, *r);
                let mut m = (t.transpose() * &ev.a).insert_row(n - 1, 0.0);
                m.set_row(n - 1, &grad.transpose());
                (f, m)
            }
        }
    }

    /// Scaled coordinates ỹ = S⁻¹ y.
    fn scaled(&self, x: &SectionPoint, lambda: f64) -> DVector<f64> {
        let n = self.n(x);
        DVector::from_iterator(
            n + 1,
            x.x.iter()
                .map(|v| v / self.sx)
                .chain(std::iter::once(lambda / self.sl)),
        )
    }

    /// The unit tangent (scaled coordinates) at a solution: the null vector of [G_x, G_λ] S,
    /// oriented along `prev`.
    fn tangent(&self, ev: &Eval, prev: &DVector<f64>) -> Option<DVector<f64>> {
        let n = ev.g.len();
        let (_, mut m) = self.system(ev, true);
        for c in 0..=n {
            let s = if c < n { self.sx } else { self.sl };
            for r in 0..m.nrows() {
                m[(r, c)] *= s;
            }
        }
        let m = m.insert_row(n, 0.0);
        let mut m = m;
        m.set_row(n, &prev.transpose());
        let mut rhs = DVector::zeros(n + 1);
        rhs[n] = 1.0;
        let t = m.svd(true, true).solve(&rhs, 1e-14).ok()?;
        let nt = t.norm();
        if !(nt > 0.0) || !nt.is_finite() {
            return None;
        }
        let t = t / nt;
        Some(if t.dot(prev) < 0.0 { -t } else { t })
    }

    /// Newton on G = 0 (and E = E*) with tᵀ(ỹ − ỹ₀) = σ, from the predictor ỹ₀ + σ t.
    fn correct(
        &self,
        x0: &SectionPoint,
        l0: f64,
        t: &DVector<f64>,
        sigma: f64,
    ) -> Option<CurvePoint> {
        let n = self.n(x0);
        let y0 = self.scaled(x0, l0);
        let mut x = x0.clone();
        for i in 0..n {
            x.x[i] += sigma * t[i] * self.sx;
        }
        let mut lambda = l0 + sigma * t[n] * self.sl;
        let mut prev_res = f64::INFINITY;
        let mut first_res = None;
        for it in 0..12 {
            let ev = self.eval(&x, lambda)?;
            let (f_ls, a_ls) = self.system(&ev, false);
            let res_ls = f_ls.amax();
            let (f, a) = if ev.energy.is_some() && res_ls < 1e-7 {
                self.system(&ev, true)
            } else {
                (f_ls, a_ls)
            };
            let res = f.amax();
            let arc = t.dot(&(self.scaled(&x, lambda) - &y0)) - sigma;
            let stalled = res < 1e3 * self.tol && res > 0.25 * prev_res;
            if (res < self.tol || stalled) && arc.abs() < 1e-9 {
                return Some(CurvePoint {
                    x,
                    lambda,
                    ev,
                    residual: res,
                    iterations: it,
                });
            }
            let r0 = *first_res.get_or_insert(res);
            if it >= 3 && res > 10.0 * r0 {
                return None;
            }
            prev_res = res;
            // The arclength row, in unscaled unknowns.
            let rows = f.len();
            let mut fa = f.insert_row(rows, arc);
            let mut aa = a.insert_row(rows, 0.0);
            for c in 0..=n {
                aa[(rows, c)] = t[c] / if c < n { self.sx } else { self.sl };
            }
            fa.neg_mut();
            let d = aa.svd(true, true).solve(&fa, 1e-14).ok()?;
            if !d.iter().all(|v| v.is_finite()) {
                return None;
            }
            for i in 0..n {
                x.x[i] += d[i];
            }
            lambda += d[n];
        }
        None
    }
}

/// The root of `f` on [a, b] (f(a), f(b) of opposite signs) by the Illinois variant of regula
/// falsi; `f` returns the function value and the curve point there.
fn illinois<T>(
    mut a: f64,
    mut fa: f64,
    mut b: f64,
    mut fb: f64,
    tol: f64,
    mut f: impl FnMut(f64) -> Option<(f64, T)>,
) -> Option<(f64, T)> {
    let mut best: Option<(f64, f64, T)> = None;
    let mut side = 0;
    let mut last = f64::NAN;
    for _ in 0..40 {
        let c = if fb != fa {
            (a * fb - b * fa) / (fb - fa)
        } else {
            0.5 * (a + b)
        };
        let c = if c > a.min(b) && c < a.max(b) {
            c
        } else {
            0.5 * (a + b)
        };
        let (fc, pc) = f(c)?;
        // Converged: small enough, or the estimate no longer moves (the noise floor).
        let done = fc.abs() < tol || (b - a).abs() < 1e-12 || (c - last).abs() < 1e-11;
        last = c;
        if best.as_ref().is_none_or(|bst| fc.abs() < bst.1.abs()) {
            best = Some((c, fc, pc));
        }
        if done {
            break;
        }
        if (fc > 0.0) == (fb > 0.0) {
            b = c;
            fb = fc;
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        } else {
            a = c;
            fa = fc;
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        }
    }
    best.map(|(c, _, p)| (c, p))
}

/// Follows the branch through (x_prev, λ_prev) and (x_cur, λ_cur) onwards in direction `dir`
/// (+1: up the grid `values`, −1: down) by pseudo-arclength continuation: through a difficult
/// stretch to the next grid value, or around folds and back over grid values. At each crossed
/// grid value the gait is corrected at fixed λ with [`find_fixed_point`]. `walker_at` gives the
/// walker at a value of the varied parameter (None: not a valid walker).
#[allow(clippy::too_many_arguments)]
pub fn follow<M: Model>(
    walker_at: &dyn Fn(f64) -> Option<Walker<M>>,
    k: usize,
    prev: Option<(f64, &SectionPoint)>,
    cur: (f64, &SectionPoint),
    dir: isize,
    values: &[f64],
    opts: &SimOptions,
    nopts: &NewtonOptions,
    settings: &ArcSettings,
) -> Arc {
    let mut out = Arc {
        dir_after: dir,
        ..Arc::default()
    };
    let Some(h) = grid_spacing(values) else {
        return out;
    };
    let (l_cur, x_cur) = (cur.0, cur.1.clone());
    let xnorm = x_cur.x.iter().map(|v| v * v).sum::<f64>().sqrt();
    let mut curve = Curve {
        walker_at,
        k,
        opts,
        tol: nopts.tol,
        sx: 1.0,
        sl: h,
        dl: 1e-7 * l_cur.abs().max(h),
    };
    let Some(ev0) = curve.eval(&x_cur, l_cur) else {
        return out;
    };
    let Some(t) = first_tangent(&mut curve, prev, (l_cur, &x_cur), &ev0, dir, xnorm) else {
        return out;
    };
    let tracer = Tracer {
        curve,
        values,
        h,
        xnorm,
        nopts,
        settings,
    };
    let y = CurvePoint {
        x: x_cur,
        lambda: l_cur,
        ev: ev0,
        residual: 0.0,
        iterations: 0,
    };
    tracer.trace(y, t, &mut out);
    out
}

/// The spacing of the grid `values` (None with fewer than two distinct values).
fn grid_spacing(values: &[f64]) -> Option<f64> {
    let nv = values.len();
    if nv < 2 {
        return None;
    }
    let h = (values[nv - 1] - values[0]).abs() / (nv - 1) as f64;
    (h > 0.0).then_some(h)
}

/// Sets the scale s_x of the curve — the change of x over one grid spacing, from the secant
/// through `prev` and `cur` or else from the tangent, clamped to [1e-5, 0.1] · (1 + ‖x‖) —
/// and returns the unit tangent at `cur`, oriented along the secant (or along `dir` in λ).
fn first_tangent<M: Model>(
    curve: &mut Curve<'_, M>,
    prev: Option<(f64, &SectionPoint)>,
    (l_cur, x_cur): (f64, &SectionPoint),
    ev0: &Eval,
    dir: isize,
    xnorm: f64,
) -> Option<DVector<f64>> {
    let n = x_cur.x.len();
    let h = curve.sl;
    let mut secant = DVector::zeros(n + 1);
    secant[n] = dir as f64;
    let mut sx = None;
    if let Some((lp, xp)) = prev {
        let dl = (l_cur - lp) / h;
        let dx: f64 = x_cur
            .x
            .iter()
            .zip(&xp.x)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt();
        if dl.abs() > 1e-12 {
            sx = Some(dx / dl.abs());
            for i in 0..n {
                secant[i] = x_cur.x[i] - xp.x[i];
            }
            secant[n] = (l_cur - lp) / h;
        }
    }
    let sx = match sx {
        Some(s) => s,
        None => curve
            .tangent(ev0, &secant)
            .map(|t| {
                let tx = t.rows(0, n).norm();
                if t[n].abs() > 1e-12 {
                    tx / t[n].abs()
                } else {
                    f64::INFINITY
                }
            })
            .unwrap_or(0.0),
    };
    curve.sx = sx.clamp(1e-5 * (1.0 + xnorm), 0.1 * (1.0 + xnorm));
    // The secant in scaled coordinates (the orientation of the first tangent).
    for i in 0..n {
        secant[i] /= curve.sx;
    }
    curve.tangent(ev0, &secant)
}

/// A piece of one arclength step along which λ is monotone: (σ, λ) at both ends, the direction
/// of travel in λ, and the number of folds passed before it.
type Segment = ((f64, f64), (f64, f64), f64, usize);

/// One arclength step: the new curve point, its tangent, its pieces with λ monotone, and the
/// fold passed on the way, if any.
type ArcStep = (CurvePoint, DVector<f64>, Vec<Segment>, Option<Fold>);

/// One pseudo-arclength run over a grid: the curve and what the crossings are checked against.
struct Tracer<'a, M: Model> {
    curve: Curve<'a, M>,
    values: &'a [f64],
    /// Grid spacing.
    h: f64,
    /// ‖x‖ at the start (the scale of the agreement test of corrected grid solutions).
    xnorm: f64,
    nopts: &'a NewtonOptions,
    settings: &'a ArcSettings,
}

impl<M: Model> Tracer<'_, M> {
    /// Steps along the curve from (y, t), with step-size control, recording folds and grid
    /// crossings into `out`, until the run hands the branch back, enough crossings after a fold
    /// are recorded, λ leaves the grid by two spacings, or the step size falls below its minimum.
    fn trace(&self, mut y: CurvePoint, mut t: DVector<f64>, out: &mut Arc) {
        let n = t.len() - 1;
        let values = self.values;
        let (nv, h) = (values.len(), self.h);
        let (vmin, vmax) = (values[0].min(values[nv - 1]), values[0].max(values[nv - 1]));
        // Current direction of travel in λ (sign of dλ/ds).
        let mut travel = if t[n] >= 0.0 { 1.0 } else { -1.0 };
        let mut ds = self.settings.ds0;
        let mut after_folds = 0;
        for _ in 0..self.settings.max_steps {
            let Some((p, tn, segments, fold)) = self.step(&y, &t, ds, travel, out.folds.len())
            else {
                ds *= 0.5;
                if ds < self.settings.ds_min {
                    break;
                }
                continue;
            };
            if let Some(f) = fold {
                out.folds.push(f);
                travel = -travel;
            }
            let lam1 = p.lambda;
            let stop = self.record(&y, &t, segments, out, &mut after_folds);
            if stop || lam1 < vmin - 2.0 * h || lam1 > vmax + 2.0 * h {
                break;
            }
            if p.iterations <= 3 {
                ds = (1.5 * ds).min(self.settings.ds_max);
            }
            y = p;
            t = tn;
        }
    }

    /// One arclength step of length `ds` from (y, t): the new point, its tangent, the pieces
    /// with λ monotone, and the fold passed (where dλ/ds changed sign). None if the corrector
    /// fails, the tangent turns by more than 45°, or the fold cannot be located.
    fn step(
        &self,
        y: &CurvePoint,
        t: &DVector<f64>,
        ds: f64,
        travel: f64,
        nfolds: usize,
    ) -> Option<ArcStep> {
        let n = t.len() - 1;
        let curve = &self.curve;
        let (p, tn) = curve
            .correct(&y.x, y.lambda, t, ds)
            .and_then(|p| curve.tangent(&p.ev, t).map(|tn| (p, tn)))
            .filter(|(_, tn)| tn.dot(t) > std::f64::consts::FRAC_1_SQRT_2)?;
        let lam1 = p.lambda;
        if travel * tn[n] >= 0.0 {
            let segments = vec![((0.0, y.lambda), (ds, lam1), travel, nfolds)];
            return Some((p, tn, segments, None));
        }
        // dλ/ds changed sign: a fold between σ = 0 and ds, where t_λ(σ) = 0.
        let (sf, q) = illinois(0.0, t[n], ds, tn[n], 1e-9, |s| {
            let q = curve.correct(&y.x, y.lambda, t, s)?;
            let tq = curve.tangent(&q.ev, t)?;
            Some((tq[n], q))
        })?;
        let segments = vec![
            ((0.0, y.lambda), (sf, q.lambda), travel, nfolds),
            ((sf, q.lambda), (ds, lam1), -travel, nfolds + 1),
        ];
        let fold = Fold {
            value: q.lambda,
            fixed_point: FixedPoint {
                point: q.x,
                steps: curve.k,
                monodromy: q.ev.jac,
                residual: q.residual,
                iterations: q.iterations,
            },
        };
        Some((p, tn, segments, Some(fold)))
    }

    /// Records the grid solutions crossed on the pieces of a step: before any fold into
    /// `out.before`, after one into `out.after` (only those after the last fold). Returns
    /// whether the run stops: without a fold once grid values were crossed (the grid
    /// continuation takes over), after one once enough crossings are recorded.
    fn record(
        &self,
        y: &CurvePoint,
        t: &DVector<f64>,
        segments: Vec<Segment>,
        out: &mut Arc,
        after_folds: &mut usize,
    ) -> bool {
        for (a, b, d, nf) in segments {
            let sols = self.cross(y, t, a, b, d);
            if nf == 0 {
                // Without a fold the run hands the branch back to the grid continuation.
                out.before.extend(sols);
                if out.folds.is_empty() && !out.before.is_empty() {
                    return true;
                }
            } else {
                // Crossings between two folds are dropped: only those after the last count.
                if nf != *after_folds {
                    out.after.clear();
                    *after_folds = nf;
                }
                out.dir_after = d as isize;
                out.after.extend(sols);
                if out.after.len() >= self.settings.crossings_after_fold {
                    out.after.truncate(self.settings.crossings_after_fold);
                    return true;
                }
            }
        }
        false
    }

    /// Grid values strictly beyond `from` and up to `to` in the direction `d`, in order.
    fn crossed(&self, from: f64, to: f64, d: f64) -> Vec<usize> {
        let values = self.values;
        let mut v: Vec<usize> = (0..values.len())
            .filter(|&i| d * (values[i] - from) > 1e-12 * self.h && d * (to - values[i]) >= 0.0)
            .collect();
        if d < 0.0 {
            v.reverse();
        }
        v
    }

    /// Solutions at grid values crossed on the curve from (y, t) for σ in [a, b] (λ monotone
    /// there), located by [`illinois`] and corrected at fixed λ with [`find_fixed_point`]; a
    /// corrected gait counts if it lies within 1e-5 · (1 + ‖x‖) of the curve point.
    fn cross(
        &self,
        y: &CurvePoint,
        t: &DVector<f64>,
        (a, la): (f64, f64),
        (b, lb): (f64, f64),
        d: f64,
    ) -> Vec<(usize, FixedPoint)> {
        let curve = &self.curve;
        let mut found = Vec::new();
        for gi in self.crossed(la, lb, d) {
            let v = self.values[gi];
            let located = if (lb - v).abs() < 1e-14 * (1.0 + v.abs()) && b != a {
                curve.correct(&y.x, y.lambda, t, b).map(|p| (b, p))
            } else {
                illinois(a, la - v, b, lb - v, 1e-12 * self.h, |s| {
                    let p = curve.correct(&y.x, y.lambda, t, s)?;
                    Some((p.lambda - v, p))
                })
            };
            let Some((_, p)) = located else { continue };
            let Some(w) = (curve.walker_at)(v) else {
                continue;
            };
            if let Ok(fp) = find_fixed_point(&w, &p.x, curve.k, curve.opts, self.nopts) {
                let dist = fp
                    .point
                    .x
                    .iter()
                    .zip(&p.x.x)
                    .map(|(u, w)| (u - w).abs())
                    .fold(0.0, f64::max);
                if dist < 1e-5 * (1.0 + self.xnorm) {
                    found.push((gi, fp));
                }
            }
        }
        found
    }
}

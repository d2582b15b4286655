//! Guard sampling and root location for [`EventSet`](super::EventSet)s.
//!
//! Per accepted step the guards are known at `ns = guard_samples + 2` equally spaced samples,
//! stored sample-major (`g[j * ne + i]`, sample 0 = step start). Each guard carries the sign
//! of its last nonzero sample across steps (0 = none yet, e.g. a guard that started exactly
//! at zero). A bracket is a pair of samples where that sign flips in an admitted direction;
//! its root is located on the dense output by Brent's method (R. P. Brent, *Algorithms for
//! Minimization without Derivatives*, 1973, ch. 4, the `zeroin` algorithm). Candidates of all
//! guards are then offered to [`EventSet::accept`](super::EventSet::accept) in time order
//! until one is accepted; a vetoed guard moves on to its next bracket in the step.

use super::{Direction, EventSet, OdeRhs, Scheme};

/// The next crossing candidate of one guard within the current step.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Cand {
    /// Located crossing time.
    t: f64,
    /// Sample index of the bracket's right end (where the scan resumes).
    cursor: usize,
    /// Guard sign after the crossing.
    sign: f64,
    active: bool,
}

/// Sign of a guard value: ±1, or 0 for an exact zero (and NaN, which carries no sign).
#[inline]
pub(crate) fn sign_of(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Scans guard `i` from sample `from` (exclusive) on for the next sign change admitted by
/// `dir`, updating `sign` (the sign of the last nonzero sample) as it goes. Returns the
/// bracket as sample indices `(left, right)`: `right` is the first sample of the new sign and
/// `left` the sample before it (an exact zero when the crossing point is a zero sample).
/// Zero samples are skipped for the sign comparison; NaN samples are ignored entirely.
#[inline]
fn next_bracket(
    g: &[f64],
    ne: usize,
    ns: usize,
    i: usize,
    from: usize,
    sign: &mut f64,
    dir: Direction,
) -> Option<(usize, usize)> {
    let mut left = from;
    for j in from + 1..ns {
        let v = g[j * ne + i];
        if v.is_nan() {
            continue;
        }
        let s = sign_of(v);
        if s != 0.0 {
            let flipped = *sign != 0.0 && s != *sign;
            let rising = *sign < 0.0;
            *sign = s;
            if flipped && dir.admits(rising) {
                return Some((left, j));
            }
        }
        left = j;
    }
    None
}

/// Whether any guard has an admitted sign change in the current step's samples.
pub(crate) fn any_bracket(
    g: &[f64],
    ne: usize,
    ns: usize,
    sign: &[f64],
    dir: impl Fn(usize) -> Direction,
) -> bool {
    (0..ne).any(|i| {
        let mut s = sign[i];
        next_bracket(g, ne, ns, i, 0, &mut s, dir(i)).is_some()
    })
}

/// Carries each guard's sign to the end of the step (no event was accepted in it).
pub(crate) fn update_signs(g: &[f64], ne: usize, ns: usize, sign: &mut [f64]) {
    for (i, s) in sign.iter_mut().enumerate() {
        if let Some(v) = (1..ns)
            .rev()
            .map(|j| sign_of(g[j * ne + i]))
            .find(|&v| v != 0.0)
        {
            *s = v;
        }
    }
}

/// One accepted step as seen by the event search.
pub(crate) struct StepCtx<'a> {
    pub t0: f64,
    pub t1: f64,
    pub h: f64,
    /// Samples per step (including both ends).
    pub ns: usize,
    /// Number of guards.
    pub ne: usize,
    /// State at the step start.
    pub y0: &'a [f64],
    /// Continuous-extension coefficients of the step.
    pub cont: &'a [f64],
    pub g: &'a [f64],
    /// Guard signs at the step start.
    pub sign: &'a [f64],
    /// Time tolerance of root location.
    pub tol: f64,
    pub guard_evals: &'a mut usize,
}

impl StepCtx<'_> {
    /// Time of sample `j`.
    #[inline]
    fn sample_t(&self, j: usize) -> f64 {
        if j == 0 {
            self.t0
        } else if j == self.ns - 1 {
            self.t1
        } else {
            self.t0 + self.h * (j as f64 / (self.ns - 1) as f64)
        }
    }

    /// State at `t` (within the step) into `out`.
    #[inline]
    fn state<S: Scheme>(&self, t: f64, out: &mut [f64]) {
        state_at::<S>(self.t0, self.h, self.y0, self.cont, t, out);
    }

    /// The next crossing of guard `i` after sample `from`, where its sign was `sign`, located
    /// (inactive if there is none).
    #[allow(clippy::too_many_arguments)]
    fn candidate<S: Scheme, R: OdeRhs, E: EventSet<R>>(
        &mut self,
        rhs: &mut R,
        events: &mut E,
        i: usize,
        from: usize,
        mut sign: f64,
        ytmp: &mut [f64],
        gtmp: &mut [f64],
    ) -> Cand {
        let dir = events.direction(i);
        match next_bracket(self.g, self.ne, self.ns, i, from, &mut sign, dir) {
            Some(br) => Cand {
                t: self.locate::<S, R, E>(rhs, events, i, br, ytmp, gtmp),
                cursor: br.1,
                sign,
                active: true,
            },
            None => Cand::default(),
        }
    }

    /// Crossing time of guard `i` in the bracket `(left, right)`.
    fn locate<S: Scheme, R: OdeRhs, E: EventSet<R>>(
        &mut self,
        rhs: &mut R,
        events: &mut E,
        i: usize,
        (left, right): (usize, usize),
        ytmp: &mut [f64],
        gtmp: &mut [f64],
    ) -> f64 {
        let ga = self.g[left * self.ne + i];
        if ga == 0.0 {
            return self.sample_t(left);
        }
        let gb = self.g[right * self.ne + i];
        let (ta, tb) = (self.sample_t(left), self.sample_t(right));
        let (t0, h, y0, cont) = (self.t0, self.h, self.y0, self.cont);
        let guard_evals = &mut *self.guard_evals;
        brent(
            |t| {
                state_at::<S>(t0, h, y0, cont, t, ytmp);
                *guard_evals += 1;
                events.guard(rhs, i, t, ytmp, gtmp)
            },
            (ta, ga),
            (tb, gb),
            self.tol,
        )
    }
}

/// State at `t` of the step starting at (t0, y0) with continuous extension `cont`.
#[inline]
fn state_at<S: Scheme>(t0: f64, h: f64, y0: &[f64], cont: &[f64], t: f64, out: &mut [f64]) {
    if t == t0 {
        out.copy_from_slice(y0);
    } else {
        S::eval((t - t0) / h, cont, y0.len(), out);
    }
}

/// Finds the earliest accepted crossing of the step: returns the guard index and time, with
/// the state at that time in `ytmp`.
pub(crate) fn search<S: Scheme, R: OdeRhs, E: EventSet<R>>(
    ctx: &mut StepCtx,
    rhs: &mut R,
    events: &mut E,
    cand: &mut [Cand],
    ytmp: &mut [f64],
    gtmp: &mut [f64],
) -> Option<(usize, f64)> {
    for (i, c) in cand.iter_mut().enumerate() {
        *c = ctx.candidate::<S, R, E>(rhs, events, i, 0, ctx.sign[i], ytmp, gtmp);
    }
    loop {
        // Earliest candidate; ties go to the lower index.
        let mut best: Option<usize> = None;
        for (i, c) in cand.iter().enumerate() {
            if c.active && best.is_none_or(|b| c.t < cand[b].t) {
                best = Some(i);
            }
        }
        let i = best?;
        let te = cand[i].t;
        ctx.state::<S>(te, ytmp);
        if events.accept(rhs, i, te, ytmp) {
            return Some((i, te));
        }
        let (cursor, sign) = (cand[i].cursor, cand[i].sign);
        cand[i] = ctx.candidate::<S, R, E>(rhs, events, i, cursor, sign, ytmp, gtmp);
    }
}

/// Brent's root finder on a bracket `a`, `b` (as `(t, f(t))`, with f(a)·f(b) < 0). Stops when
/// the bracket is at most `tol + 4ε|t|` wide or an exact zero is hit, and returns the end of
/// the final bracket on the side of `b` (the sign of `f(b)`), or the exact zero.
pub(crate) fn brent<F: FnMut(f64) -> f64>(
    mut f: F,
    (mut a, mut fa): (f64, f64),
    (mut b, mut fb): (f64, f64),
    tol: f64,
) -> f64 {
    let far_side = fb > 0.0;
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..200 {
        if (fb > 0.0) == (fc > 0.0) {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol1 = 2.0 * f64::EPSILON * b.abs() + 0.5 * tol;
        let xm = 0.5 * (c - b);
        if xm.abs() <= tol1 || fb == 0.0 {
            break;
        }
        if e.abs() >= tol1 && fa.abs() > fb.abs() {
            // Inverse quadratic interpolation, or the secant rule if only two points.
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * xm * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * xm * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            }
            p = p.abs();
            let min1 = 3.0 * xm * q - (tol1 * q).abs();
            let min2 = (e * q).abs();
            if 2.0 * p < min1.min(min2) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol1 { d } else { tol1.copysign(xm) };
        fb = f(b);
    }
    if fb == 0.0 || (fb > 0.0) == far_side {
        b
    } else {
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brent_returns_far_side_within_tolerance() {
        // cos has its root at π/2; from the left cos > 0 (far side negative).
        let mut evals = 0;
        let t = brent(
            |t| {
                evals += 1;
                t.cos()
            },
            (1.0, 1f64.cos()),
            (2.0, 2f64.cos()),
            1e-13,
        );
        assert!((t - std::f64::consts::FRAC_PI_2).abs() <= 1e-13, "{t}");
        assert!(t.cos() < 0.0, "not on the far side: {t}");
        assert!(evals < 15, "{evals} evaluations");
        // Reversed bracket (backwards in time).
        let t = brent(|t| t.cos(), (2.0, 2f64.cos()), (1.0, 1f64.cos()), 1e-13);
        assert!((t - std::f64::consts::FRAC_PI_2).abs() <= 1e-13, "{t}");
        assert!(t.cos() > 0.0, "not on the far side: {t}");
    }

    #[test]
    fn brackets_skip_zero_samples() {
        // One guard, samples -1, 0, 2: the zero sample is the crossing point.
        let g = [-1.0, 0.0, 2.0];
        let mut s = -1.0;
        assert_eq!(
            next_bracket(&g, 1, 3, 0, 0, &mut s, Direction::Rising),
            Some((1, 2))
        );
        assert_eq!(s, 1.0);
        // A touch: -1, 0, -2 is no crossing.
        let g = [-1.0, 0.0, -2.0];
        let mut s = -1.0;
        assert_eq!(
            next_bracket(&g, 1, 3, 0, 0, &mut s, Direction::Either),
            None
        );
        // Starting at zero with no sign: 0, 1, -1 crosses once, falling, between 1 and 2.
        let g = [0.0, 1.0, -1.0];
        let mut s = 0.0;
        assert_eq!(
            next_bracket(&g, 1, 3, 0, 0, &mut s, Direction::Rising),
            None
        );
        let mut s = 0.0;
        assert_eq!(
            next_bracket(&g, 1, 3, 0, 0, &mut s, Direction::Falling),
            Some((1, 2))
        );
    }
}

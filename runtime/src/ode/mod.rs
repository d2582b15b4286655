//! Adaptive explicit Runge–Kutta integration with dense output and event location.
//!
//! Two embedded pairs of Dormand and Prince are provided, implemented after Hairer's codes
//! `dopri5.f` and `dop853.f` (E. Hairer, S. P. Nørsett, G. Wanner, *Solving Ordinary
//! Differential Equations I*, 2nd ed., Springer 1993, sections II.4–II.6):
//!
//! * [`Method::Dopri5`]: DOPRI5(4), order 5 with a 4th-order embedded estimate, FSAL, and the
//!   4th-order continuous extension of `dopri5.f` (`CONTD5`, no extra stage);
//! * [`Method::Dop853`]: DOP853, order 8 with the 5th/3rd-order combined error estimate of
//!   section II.10, FSAL, and the 7th-order continuous extension of `dop853.f` (`CONTD8`),
//!   which needs three extra stages. Those are evaluated lazily, only for accepted steps whose
//!   dense output is actually used (an observer, a guard sign change, or `guard_samples > 0`).
//!
//! Step-size control is Hairer's: `h_new = h · min(fac_max, max(fac_min, 0.9 / (err^α ·
//! err_old^-β)))`, α = 1/5 − 0.75β with Lund's β = 0.04 for DOPRI5, α = 1/8 and β = 0 for DOP853,
//! no increase right after a rejection, and the automatic initial step of `HINIT`. The error
//! norm is the RMS over the error-controlled components (see [`Options::error_dims`]) of the
//! local error estimate scaled by `atol + rtol · max(|y0_i|, |y1_i|)`.
//!
//! # Events
//! An [`EventSet`] provides guard functions `g_i(t, y)`; every event is terminal. After each
//! accepted step the guards are sampled at the step end and at [`Options::guard_samples`]
//! equally spaced interior points of the dense output (the step start is the previous step's
//! end). A sign change between two consecutive samples in the allowed [`Direction`] brackets
//! a crossing, which is located on the dense output by Brent's method to
//! [`Options::event_tol`]; the reported time is the end of the final bracket on the far
//! (post-crossing) side, so a continuation from the returned state does not see the same
//! crossing again. [`EventSet::accept`] may veto a located crossing; the search then continues
//! with later brackets, of that guard and of the others, and the earliest accepted crossing is
//! reported. Zeros are handled as follows:
//!
//! * a guard exactly `0.0` at the initial time has no sign yet: its first nonzero sample gives
//!   the reference sign, so a crossing at `t0` itself is never reported (restart after a
//!   reset map that left the state on the switching surface);
//! * a sample exactly `0.0` later on is the crossing point of its bracket: the sign change is
//!   judged between the nonzero samples before and after it (a touch that returns to the same
//!   sign is no crossing), and the crossing is reported at the zero sample itself (at the last
//!   one if several consecutive samples are zero).
//!
//! Directions refer to the direction of integration: [`Direction::Rising`] means the guard
//! goes from negative to positive as the integration proceeds (also when integrating
//! backwards in time).
//!
//! Two crossings of one guard between consecutive samples cancel and are not seen; raise
//! `guard_samples` where that can happen (for instance a guard that starts at zero, leaves it
//! and comes back within the first step). In particular, after a reset that leaves a guard at
//! zero, do not warm-start with an `h0` longer than the guard's next excursion: with
//! `h0 = None` the automatic initial step is short.

pub(crate) mod dop853;
mod dopri5;
pub(crate) mod events;

pub(crate) use dop853::Dop853;
use dopri5::Dopri5;

/// The right-hand side of the first-order system `y' = f(t, y)`.
pub trait OdeRhs {
    type Error: std::fmt::Debug;
    /// Dimension of the state.
    fn dim(&self) -> usize;
    /// dy = f(t, y)
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), Self::Error>;
    /// [`OdeRhs::rhs`] as the driver compiled for the state dimension `N` calls it
    /// (`y.len() == dy.len() == N`; `N = 0`: a run-time dimension): a right-hand side whose
    /// loops run over the state can give them a constant length. The default calls `rhs`.
    #[inline(always)]
    fn rhs_fixed<const N: usize>(
        &mut self,
        t: f64,
        y: &[f64],
        dy: &mut [f64],
    ) -> Result<(), Self::Error> {
        self.rhs(t, y, dy)
    }
}

/// The crossing direction an event reacts to, along the direction of integration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// g goes from < 0 to > 0.
    Rising,
    /// g goes from > 0 to < 0.
    Falling,
    /// Either crossing.
    Either,
}

impl Direction {
    /// Whether a crossing (rising if `rising`, else falling) is reported for this direction.
    #[inline]
    pub fn admits(self, rising: bool) -> bool {
        match self {
            Direction::Rising => rising,
            Direction::Falling => !rising,
            Direction::Either => true,
        }
    }
}

/// A set of (terminal) events: guard functions with crossing directions and side conditions.
pub trait EventSet<R: OdeRhs + ?Sized> {
    /// Number of guards.
    fn count(&self) -> usize;
    /// Crossing direction guard `i` reacts to.
    fn direction(&self, i: usize) -> Direction;
    /// all guard values at (t, y) into out[..count()]
    fn guards(&mut self, rhs: &mut R, t: f64, y: &[f64], out: &mut [f64]);
    /// The value of guard `i` alone at (t, y), what root location needs; the default
    /// evaluates them all (into `scratch`, of length `count()`).
    #[inline]
    fn guard(&mut self, rhs: &mut R, i: usize, t: f64, y: &[f64], scratch: &mut [f64]) -> f64 {
        self.guards(rhs, t, y, scratch);
        scratch[i]
    }
    /// side conditions at a located crossing of guard i; false = ignore this crossing
    fn accept(&mut self, rhs: &mut R, i: usize, t: f64, y: &[f64]) -> bool;
}

/// an event set with no events
#[derive(Clone, Copy, Debug, Default)]
pub struct NoEvents;

impl<R: OdeRhs + ?Sized> EventSet<R> for NoEvents {
    fn count(&self) -> usize {
        0
    }
    fn direction(&self, _i: usize) -> Direction {
        Direction::Either
    }
    fn guards(&mut self, _rhs: &mut R, _t: f64, _y: &[f64], _out: &mut [f64]) {}
    fn accept(&mut self, _rhs: &mut R, _i: usize, _t: f64, _y: &[f64]) -> bool {
        true
    }
}

/// The Runge–Kutta pair.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Dormand–Prince 5(4), `dopri5.f`.
    Dopri5,
    /// Dormand–Prince 8(5,3), `dop853.f`.
    Dop853,
}

/// Integration options.
#[derive(Clone, Debug)]
pub struct Options {
    /// Default [`Method::Dop853`].
    pub method: Method,
    /// Relative tolerance, default 1e-10.
    pub rtol: f64,
    /// Absolute tolerance, default 1e-10.
    pub atol: f64,
    /// initial step; None = Hairer's automatic guess
    pub h0: Option<f64>,
    /// Largest step size, default `f64::INFINITY`.
    pub hmax: f64,
    /// Largest number of attempted (accepted + rejected) steps in one call, default 100_000.
    pub max_steps: usize,
    /// error control only on the first k components (variational equations appended after
    /// the state); None = all
    pub error_dims: Option<usize>,
    /// absolute tolerance in time for located crossings, default 1e-13
    pub event_tol: f64,
    /// number of interior dense-output samples per step at which guards are also evaluated,
    /// to catch two crossings inside one step; default 0 (endpoints only)
    pub guard_samples: usize,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            method: Method::Dop853,
            rtol: 1e-10,
            atol: 1e-10,
            h0: None,
            hmax: f64::INFINITY,
            max_steps: 100_000,
            error_dims: None,
            event_tol: 1e-13,
            guard_samples: 0,
        }
    }
}

/// Work counters of one call.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct Stats {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps (error test failed, or a non-finite trial).
    pub rejected: usize,
    /// Calls of [`OdeRhs::rhs`].
    pub rhs_evals: usize,
    /// Calls of [`EventSet::guards`].
    pub guard_evals: usize,
}

/// A located, accepted crossing.
#[derive(Clone, Debug)]
pub struct EventHit {
    /// Index of the guard.
    pub index: usize,
    /// Crossing time.
    pub t: f64,
}

/// Result of [`Solver::integrate`].
#[derive(Clone, Debug)]
pub struct Outcome {
    /// final time (event time, or t_end)
    pub t: f64,
    /// state at t (from dense output if an event)
    pub y: Vec<f64>,
    /// None if t_end was reached
    pub event: Option<EventHit>,
    /// last accepted step size (to warm-start the next call); the full step also when the
    /// event lies inside it, the shortened one when the last step was clipped to `t_end`
    pub h_last: f64,
    /// the step size the controller proposed after the last accepted step (unsigned); the
    /// better warm start after a call that ended at `t_end` with a clipped step
    pub h_next: f64,
    /// Work counters.
    pub stats: Stats,
}

/// Integration failures.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum IntegrateError<E: std::fmt::Debug> {
    #[error("right-hand side failed at t = {t}: {source:?}")]
    Rhs { t: f64, source: E },
    #[error("step size {h:e} became too small at t = {t}")]
    StepTooSmall { t: f64, h: f64 },
    #[error("more than {max_steps} steps before t = {t}")]
    MaxSteps { t: f64, max_steps: usize },
    #[error("state became non-finite at t = {t}")]
    NonFinite { t: f64 },
}

/// An accepted step's continuous extension, handed to observers.
///
/// Valid on `[t0, t1]`; `t1` is the step end, or the event time on the last step of a call
/// that stopped at an event.
pub struct DenseStep<'a> {
    method: Method,
    t0: f64,
    t1: f64,
    h: f64,
    dim: usize,
    cont: &'a [f64],
}

impl DenseStep<'_> {
    /// Start of the step.
    pub fn t0(&self) -> f64 {
        self.t0
    }
    /// End of the valid range (step end, or event time).
    pub fn t1(&self) -> f64 {
        self.t1
    }
    /// Full size of the accepted step (`t0 + h` is the step end even if `t1` is an event time).
    pub fn h(&self) -> f64 {
        self.h
    }
    /// Dimension of the state.
    pub fn dim(&self) -> usize {
        self.dim
    }
    /// The method whose continuous extension this is.
    pub fn method(&self) -> Method {
        self.method
    }
    /// The interpolated state at `t` into `out[..dim]` (`t` should lie in `[t0, t1]`).
    pub fn eval(&self, t: f64, out: &mut [f64]) {
        let theta = (t - self.t0) / self.h;
        let out = &mut out[..self.dim];
        match self.method {
            Method::Dopri5 => Dopri5::eval(theta, self.cont, self.dim, out),
            Method::Dop853 => Dop853::eval(theta, self.cont, self.dim, out),
        }
    }
}

/// Tolerances of the error norm.
pub(crate) struct Tol {
    pub(crate) atol: f64,
    pub(crate) rtol: f64,
    /// Number of leading components under error control.
    pub(crate) nerr: usize,
}

/// One embedded Runge–Kutta pair with its continuous extension (implemented by zero-sized
/// types so that the driver is monomorphized per method).
pub(crate) trait Scheme {
    const METHOD: Method;
    /// Order used by the initial step guess (`IORD` of `HINIT`).
    const ORDER: i32;
    /// Stage vectors held in the work buffer (including the dense-output stages).
    const STAGES: usize;
    /// Index of the stage holding f(t + h, y1) after [`Scheme::finish`] (FSAL).
    const FSAL: usize;
    /// Coefficient vectors of the continuous extension.
    const NCONT: usize;
    /// Exponent α of the controller.
    const EXPO1: f64;
    /// Lund stabilisation exponent β.
    const BETA: f64;
    /// Smallest step ratio h_new / h.
    const FAC_MIN: f64;
    /// Largest step ratio h_new / h.
    const FAC_MAX: f64;

    /// `err^α` (α = `EXPO1`); overridden where a cheaper exact form exists.
    #[inline]
    fn pow_expo1(err: f64) -> f64 {
        err.powf(Self::EXPO1)
    }
    /// `x^β` (β = `BETA`).
    #[inline]
    fn pow_beta(x: f64) -> f64 {
        x.powf(Self::BETA)
    }

    /// Computes the stages 2.. of a step from (t, y) of size `h` (stage 1, f(t, y), is in
    /// `k[..n]`), the new state into `y1`, and returns the scaled error norm. `t1` is the
    /// step end (exactly `t + h` up to the clipping of the last step).
    #[allow(clippy::too_many_arguments)]
    fn attempt<R: OdeRhs, const N: usize>(
        rhs: &mut R,
        t: f64,
        t1: f64,
        h: f64,
        y: &[f64],
        k: &mut [f64],
        y1: &mut [f64],
        ytmp: &mut [f64],
        tol: &Tol,
        evals: &mut usize,
    ) -> Result<f64, IntegrateError<R::Error>>;

    /// After the error test passed: make `k[FSAL]` hold f(t1, y1).
    fn finish<R: OdeRhs, const N: usize>(
        rhs: &mut R,
        t1: f64,
        y1: &[f64],
        k: &mut [f64],
        evals: &mut usize,
    ) -> Result<(), IntegrateError<R::Error>>;

    /// Coefficients of the continuous extension of an accepted step into `cont`.
    #[allow(clippy::too_many_arguments)]
    fn dense<R: OdeRhs, const N: usize>(
        rhs: &mut R,
        t: f64,
        h: f64,
        y: &[f64],
        y1: &[f64],
        k: &mut [f64],
        ytmp: &mut [f64],
        cont: &mut [f64],
        evals: &mut usize,
    ) -> Result<(), IntegrateError<R::Error>>;

    /// Evaluates the continuous extension at `theta = (t - t0) / h`.
    fn eval(theta: f64, cont: &[f64], n: usize, out: &mut [f64]);
}

/// Safety factor of the step-size controller.
const SAFE: f64 = 0.9;
/// Unit roundoff as used by Hairer's codes for the step-too-small test.
const UROUND: f64 = 2.3e-16;
/// Consecutive non-finite trial steps after which the integration gives up.
const MAX_NONFINITE: usize = 50;

/// The state dimension of a call: `N` when the driver was compiled for it (the loops over
/// the components then have a constant length the compiler unrolls and vectorises, and the
/// buffers' bounds checks fold away), the run-time `n` for `N = 0`.
#[inline(always)]
pub(crate) fn dim<const N: usize>(n: usize) -> usize {
    if N == 0 {
        n
    } else {
        debug_assert_eq!(n, N, "a driver compiled for dimension {N} called with {n}");
        N
    }
}

/// `dst = y + h * Σ a_j k_j` over the nonzero entries `(j, a_j)` of a tableau row.
#[inline(always)]
fn combine(dst: &mut [f64], y: &[f64], h: f64, row: &[(usize, f64)], k: &[f64], n: usize) {
    for i in 0..n {
        let mut acc = 0.0;
        for &(j, a) in row {
            acc += a * k[j * n + i];
        }
        dst[i] = y[i] + h * acc;
    }
}

/// Evaluates the right-hand side into stage `s` of `k`.
#[inline(always)]
fn eval_stage<R: OdeRhs, const N: usize>(
    rhs: &mut R,
    t: f64,
    y: &[f64],
    k: &mut [f64],
    s: usize,
    n: usize,
    evals: &mut usize,
) -> Result<(), IntegrateError<R::Error>> {
    *evals += 1;
    rhs.rhs_fixed::<N>(t, y, &mut k[s * n..(s + 1) * n])
        .map_err(|source| IntegrateError::Rhs { t, source })
}

/// Hairer's initial step guess (`HINIT` of `dopri5.f` / `dop853.f`): an explicit Euler step
/// of size 0.01 · ‖y0‖ / ‖f0‖ estimates the second derivative, and h is chosen such that
/// h^order · max(‖f0‖, ‖y''‖) = 0.01, at most 100 times the Euler step and `hmax`.
#[allow(clippy::too_many_arguments)]
fn initial_step<R: OdeRhs>(
    rhs: &mut R,
    t: f64,
    y: &[f64],
    f0: &[f64],
    posneg: f64,
    order: i32,
    hmax: f64,
    tol: &Tol,
    y1: &mut [f64],
    f1: &mut [f64],
    evals: &mut usize,
) -> Result<f64, IntegrateError<R::Error>> {
    let n = y.len();
    let (mut dnf, mut dny) = (0.0, 0.0);
    for i in 0..tol.nerr {
        let sk = tol.atol + tol.rtol * y[i].abs();
        dnf += (f0[i] / sk).powi(2);
        dny += (y[i] / sk).powi(2);
    }
    let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        (dny / dnf).sqrt() * 0.01
    };
    h = h.min(hmax) * posneg;
    for i in 0..n {
        y1[i] = y[i] + h * f0[i];
    }
    *evals += 1;
    rhs.rhs(t + h, y1, f1)
        .map_err(|source| IntegrateError::Rhs { t: t + h, source })?;
    let mut der2 = 0.0;
    for i in 0..tol.nerr {
        let sk = tol.atol + tol.rtol * y[i].abs();
        der2 += ((f1[i] - f0[i]) / sk).powi(2);
    }
    let der2 = der2.sqrt() / h.abs();
    let der12 = der2.max(dnf.sqrt());
    let h1 = if der12 <= 1e-15 {
        (h.abs() * 1e-3).max(1e-6)
    } else {
        (0.01 / der12).powf(1.0 / order as f64)
    };
    Ok((100.0 * h.abs()).min(h1).min(hmax) * posneg)
}

/// Reusable integrator: holds work buffers (no allocation per step once created).
#[derive(Clone, Debug, Default)]
pub struct Solver {
    y: Vec<f64>,
    y1: Vec<f64>,
    ytmp: Vec<f64>,
    /// Stage vectors, stage-major: `k[s * n + i]`.
    k: Vec<f64>,
    /// Continuous-extension coefficients, `cont[r * n + i]`.
    cont: Vec<f64>,
    /// Guard samples of the current step, sample-major: `g[j * ne + i]`, j = 0 step start.
    g: Vec<f64>,
    /// Scratch guard values for root finding.
    gtmp: Vec<f64>,
    /// Sign of the last nonzero sample of each guard (0 = none yet).
    sign: Vec<f64>,
    cand: Vec<events::Cand>,
}

impl Solver {
    /// grows buffers automatically if a later call has a larger dim
    pub fn new(dim: usize) -> Self {
        let mut s = Solver::default();
        s.reserve(dim, 0, 2);
        s
    }

    /// Makes room for a state of dimension `n`, `ne` guards and `ns` samples per step.
    pub(crate) fn reserve(&mut self, n: usize, ne: usize, ns: usize) {
        fn grow<T: Clone + Default>(v: &mut Vec<T>, len: usize) {
            if v.len() < len {
                v.resize(len, T::default());
            }
        }
        grow(&mut self.y, n);
        grow(&mut self.y1, n);
        grow(&mut self.ytmp, n);
        grow(&mut self.k, 16 * n);
        grow(&mut self.cont, 8 * n);
        grow(&mut self.g, ne * ns);
        grow(&mut self.gtmp, ne);
        grow(&mut self.sign, ne);
        grow(&mut self.cand, ne);
    }

    /// Integrate from (t0, y0) until t_end or the first accepted event (all events are
    /// terminal).
    ///
    /// `observer`, if given, is called after every accepted step with its dense output (up to
    /// the event time on the last step; a step whose event lies exactly at its start is not
    /// passed). Dense output is computed only when an observer is present or a guard changed
    /// sign (or guard_samples > 0). `t_end < t0` integrates backwards.
    ///
    /// # Panics
    /// If `y0.len() != rhs.dim()`.
    #[allow(clippy::too_many_arguments)]
    pub fn integrate<R: OdeRhs, E: EventSet<R>>(
        &mut self,
        rhs: &mut R,
        events: &mut E,
        t0: f64,
        y0: &[f64],
        t_end: f64,
        opts: &Options,
        observer: Option<&mut dyn FnMut(&DenseStep)>,
    ) -> Result<Outcome, IntegrateError<R::Error>> {
        match opts.method {
            Method::Dopri5 => {
                self.run::<Dopri5, R, E, 0>(rhs, events, t0, y0, t_end, opts, observer)
            }
            // DOP853's driver is compiled for the dimensions of a walker's free state with one
            // to four free coordinates, and for 20, the variational system [y; Φ] of two
            // (`variational::VarRhs`, 4 + 4²); other dimensions, and Dormand–Prince 5, run the
            // driver with the dimension a run-time value.
            Method::Dop853 => match rhs.dim() {
                2 => self.run::<Dop853, R, E, 2>(rhs, events, t0, y0, t_end, opts, observer),
                4 => self.run::<Dop853, R, E, 4>(rhs, events, t0, y0, t_end, opts, observer),
                6 => self.run::<Dop853, R, E, 6>(rhs, events, t0, y0, t_end, opts, observer),
                8 => self.run::<Dop853, R, E, 8>(rhs, events, t0, y0, t_end, opts, observer),
                20 => self.run::<Dop853, R, E, 20>(rhs, events, t0, y0, t_end, opts, observer),
                _ => self.run::<Dop853, R, E, 0>(rhs, events, t0, y0, t_end, opts, observer),
            },
        }
    }

    /// [`Solver::integrate`] without events and observer.
    pub fn integrate_to<R: OdeRhs>(
        &mut self,
        rhs: &mut R,
        t0: f64,
        y0: &[f64],
        t_end: f64,
        opts: &Options,
    ) -> Result<Outcome, IntegrateError<R::Error>> {
        self.integrate(rhs, &mut NoEvents, t0, y0, t_end, opts, None)
    }

    /// The driver of [`Solver::integrate`] for the pair `S`: set-up, then one accepted or
    /// rejected trial step per iteration ([`Control::next_trial`], [`trial`], [`Control::accept`],
    /// [`step_events`], [`observe`]).
    #[allow(clippy::too_many_arguments)]
    fn run<S: Scheme, R: OdeRhs, E: EventSet<R>, const N: usize>(
        &mut self,
        rhs: &mut R,
        events: &mut E,
        t0: f64,
        y0: &[f64],
        t_end: f64,
        opts: &Options,
        mut observer: Option<&mut dyn FnMut(&DenseStep)>,
    ) -> Result<Outcome, IntegrateError<R::Error>> {
        let n = dim::<N>(rhs.dim());
        assert_eq!(
            y0.len(),
            n,
            "y0 has length {} but rhs.dim() = {n}",
            y0.len()
        );
        let ne = events.count();
        let m = if ne > 0 { opts.guard_samples } else { 0 };
        let ns = m + 2;
        self.reserve(n, ne, ns);
        let mut stats = Stats::default();
        if let Some(done) = trivial(t0, y0, t_end)? {
            return Ok(done);
        }
        let setup = Setup::new(opts, n, ne, m, t0, t_end);
        let mut b = self.buffers::<S>(n, ne, ns);
        let h = start::<S, R, E>(rhs, events, &setup, &mut b, opts, t0, y0, &mut stats)?;
        let mut ctl = Control::new::<S>(t0, h);
        loop {
            let (t1, last) = ctl.next_trial(&setup, opts.max_steps)?;
            let Some((err, fac11)) =
                trial::<S, R, N>(rhs, &setup, &mut b, &mut ctl, t1, &mut stats)?
            else {
                continue;
            };
            // Accepted step from (t, y) to (t1, y1).
            let hnew = ctl.accept::<S>(err, fac11, &setup);
            stats.steps += 1;
            let (t, h) = (ctl.t, ctl.h);
            let mut dense_ready = false;
            if ne > 0 {
                let hit = step_events::<S, R, E, N>(
                    rhs,
                    events,
                    &setup,
                    &mut b,
                    (t, t1, h),
                    opts.event_tol,
                    &mut dense_ready,
                    &mut stats,
                )?;
                if let Some((index, te)) = hit {
                    if te != t
                        && let Some(obs) = observer.as_mut()
                    {
                        obs(&dense_step::<S>(t, te, h, n, b.cont));
                    }
                    let event = Some(EventHit { index, t: te });
                    return Ok(outcome(te, b.ytmp, event, h, hnew, stats));
                }
            }
            if let Some(obs) = observer.as_mut() {
                observe::<S, R, N>(rhs, &mut b, (t, t1, h), dense_ready, obs, &mut stats)?;
            }
            crate::linalg::copy(b.y, b.y1);
            b.k.copy_within(S::FSAL * n..(S::FSAL + 1) * n, 0);
            ctl.t = t1;
            if last {
                return Ok(outcome(t_end, b.y, None, h, hnew, stats));
            }
            ctl.h = hnew;
        }
    }

    /// The work buffers cut to a call's dimensions (state `n`, `ne` guards, `ns` samples).
    #[inline(always)]
    pub(crate) fn buffers<S: Scheme>(&mut self, n: usize, ne: usize, ns: usize) -> Buffers<'_> {
        let Solver {
            y,
            y1,
            ytmp,
            k,
            cont,
            g,
            gtmp,
            sign,
            cand,
        } = self;
        Buffers {
            y: &mut y[..n],
            y1: &mut y1[..n],
            ytmp: &mut ytmp[..n],
            k: &mut k[..S::STAGES * n],
            cont: &mut cont[..S::NCONT * n],
            g: &mut g[..ne * ns],
            gtmp: &mut gtmp[..ne],
            sign: &mut sign[..ne],
            cand: &mut cand[..ne],
        }
    }
}

/// The outcome of a call without a step: an error for non-finite input, `t_end == t0` ends at
/// once.
pub(crate) fn trivial<X: std::fmt::Debug>(
    t0: f64,
    y0: &[f64],
    t_end: f64,
) -> Result<Option<Outcome>, IntegrateError<X>> {
    if !(t0.is_finite() && t_end.is_finite()) || y0.iter().any(|v| !v.is_finite()) {
        return Err(IntegrateError::NonFinite { t: t0 });
    }
    Ok((t_end == t0).then(|| Outcome {
        t: t0,
        y: y0.to_vec(),
        event: None,
        h_last: 0.0,
        h_next: 0.0,
        stats: Stats::default(),
    }))
}

/// The outcome of a call that ends at `t` in the state `y` after a step of size `h` (the
/// controller proposed `hnew` next).
fn outcome(t: f64, y: &[f64], event: Option<EventHit>, h: f64, hnew: f64, stats: Stats) -> Outcome {
    Outcome {
        t,
        y: y.to_vec(),
        event,
        h_last: h.abs(),
        h_next: hnew.abs(),
        stats,
    }
}

/// The work buffers of one call, cut to its dimensions (see [`Solver`]).
pub(crate) struct Buffers<'a> {
    pub(crate) y: &'a mut [f64],
    pub(crate) y1: &'a mut [f64],
    pub(crate) ytmp: &'a mut [f64],
    pub(crate) k: &'a mut [f64],
    pub(crate) cont: &'a mut [f64],
    pub(crate) g: &'a mut [f64],
    pub(crate) gtmp: &'a mut [f64],
    pub(crate) sign: &'a mut [f64],
    pub(crate) cand: &'a mut [events::Cand],
}

/// The fixed sizes and settings of one call.
pub(crate) struct Setup {
    /// Dimension of the state.
    pub(crate) n: usize,
    /// Number of guards.
    pub(crate) ne: usize,
    /// Interior guard samples per step.
    pub(crate) m: usize,
    /// Guard samples per step, both ends included (`m + 2`).
    pub(crate) ns: usize,
    /// Direction of integration, ±1.
    pub(crate) posneg: f64,
    /// Largest step size (positive).
    pub(crate) hmax: f64,
    pub(crate) t_end: f64,
    pub(crate) tol: Tol,
}

impl Setup {
    pub(crate) fn new(opts: &Options, n: usize, ne: usize, m: usize, t0: f64, t_end: f64) -> Setup {
        Setup {
            n,
            ne,
            m,
            ns: m + 2,
            posneg: (t_end - t0).signum(),
            hmax: if opts.hmax > 0.0 {
                opts.hmax.abs()
            } else {
                f64::INFINITY
            },
            t_end,
            tol: Tol {
                atol: opts.atol,
                rtol: opts.rtol,
                nerr: opts.error_dims.map_or(n, |e| e.min(n)),
            },
        }
    }
}

/// The state of the step-size controller between trial steps.
pub(crate) struct Control {
    /// Time of the last accepted step's end.
    pub(crate) t: f64,
    /// Size of the next trial step (signed).
    pub(crate) h: f64,
    /// facold^β of Hairer's codes (facold = max(err of the last accepted step, 1e-4)).
    pub(crate) facold_beta: f64,
    /// The last trial was rejected.
    pub(crate) reject: bool,
    /// Consecutive non-finite trials.
    pub(crate) nonfinite: usize,
    /// Trial steps so far (accepted and rejected).
    pub(crate) attempts: usize,
}

impl Control {
    /// The controller's verdict on a trial step with error norm `err` (NaN or infinite for a
    /// non-finite trial): `Ok(Some(fac11))` (`err^α`) when it is accepted; `Ok(None)` when it
    /// is rejected, with `h` reduced (by 10 after a non-finite trial, by
    /// `max(fac_min, 0.9 / err^α)` after a too large error) and `rejected` counted;
    /// `Err(t)` after [`MAX_NONFINITE`] non-finite trials in a row.
    #[inline(always)]
    pub(crate) fn judge<S: Scheme>(
        &mut self,
        err: f64,
        rejected: &mut usize,
    ) -> Result<Option<f64>, f64> {
        if !err.is_finite() {
            // A non-finite trial (overflow, or the rhs left its domain): retry smaller.
            *rejected += 1;
            self.nonfinite += 1;
            if self.nonfinite >= MAX_NONFINITE {
                return Err(self.t);
            }
            self.reject = true;
            self.h *= 0.1;
            return Ok(None);
        }
        self.nonfinite = 0;
        let fac11 = S::pow_expo1(err);
        if err > 1.0 {
            self.h *= S::FAC_MIN.max(SAFE / fac11);
            self.reject = true;
            *rejected += 1;
            return Ok(None);
        }
        Ok(Some(fac11))
    }

    pub(crate) fn new<S: Scheme>(t0: f64, h: f64) -> Control {
        Control {
            t: t0,
            h,
            facold_beta: S::pow_beta(1e-4),
            reject: false,
            nonfinite: 0,
            attempts: 0,
        }
    }

    /// The end of the next trial step and whether it is the last (clipped to `t_end`), or the
    /// failure that ends the call (too many steps, a step size that underflows).
    #[inline(always)]
    pub(crate) fn next_trial<X: std::fmt::Debug>(
        &mut self,
        s: &Setup,
        max_steps: usize,
    ) -> Result<(f64, bool), IntegrateError<X>> {
        let (t, h) = (self.t, self.h);
        if self.attempts >= max_steps {
            return Err(IntegrateError::MaxSteps { t, max_steps });
        }
        if h == 0.0 || !h.is_finite() || 0.1 * h.abs() <= t.abs() * UROUND {
            return Err(if self.nonfinite > 0 {
                IntegrateError::NonFinite { t }
            } else {
                IntegrateError::StepTooSmall { t, h }
            });
        }
        let mut last = false;
        if (t + 1.01 * h - s.t_end) * s.posneg > 0.0 {
            self.h = s.t_end - t;
            last = true;
        }
        self.attempts += 1;
        Ok((if last { s.t_end } else { t + self.h }, last))
    }

    /// After an accepted step with error norm `err` (`fac11 = err^α`): the next step size
    /// `h · clamp(0.9 · facold^β / err^α, fac_min, fac_max)`, at most `hmax`, and no larger
    /// than `h` right after a rejection.
    #[inline(always)]
    pub(crate) fn accept<S: Scheme>(&mut self, err: f64, fac11: f64, s: &Setup) -> f64 {
        let ratio = (SAFE * self.facold_beta / fac11).clamp(S::FAC_MIN, S::FAC_MAX);
        self.facold_beta = S::pow_beta(err.max(1e-4));
        let mut hnew = self.h * ratio;
        if hnew.abs() > s.hmax {
            hnew = s.posneg * s.hmax;
        }
        if self.reject {
            hnew = s.posneg * hnew.abs().min(self.h.abs());
        }
        self.reject = false;
        hnew
    }
}

/// Set-up at `t0`: f(t0, y0) into stage 1, the guards' initial signs, and the first step size
/// (`opts.h0`, or Hairer's [`initial_step`]).
#[allow(clippy::too_many_arguments)]
pub(crate) fn start<S: Scheme, R: OdeRhs, E: EventSet<R>>(
    rhs: &mut R,
    events: &mut E,
    s: &Setup,
    b: &mut Buffers,
    opts: &Options,
    t0: f64,
    y0: &[f64],
    stats: &mut Stats,
) -> Result<f64, IntegrateError<R::Error>> {
    let (n, ne) = (s.n, s.ne);
    b.y.copy_from_slice(y0);
    eval_stage::<R, 0>(rhs, t0, b.y, b.k, 0, n, &mut stats.rhs_evals)?;
    if b.k[..n].iter().any(|v| !v.is_finite()) {
        return Err(IntegrateError::NonFinite { t: t0 });
    }
    if ne > 0 {
        events.guards(rhs, t0, b.y, &mut b.g[..ne]);
        stats.guard_evals += 1;
        for i in 0..ne {
            b.sign[i] = events::sign_of(b.g[i]);
        }
    }
    Ok(match opts.h0 {
        Some(h0) if h0 != 0.0 && h0.is_finite() => h0.abs().min(s.hmax) * s.posneg,
        _ => {
            let (f0, f1) = b.k.split_at_mut(n);
            initial_step(
                rhs,
                t0,
                b.y,
                f0,
                s.posneg,
                S::ORDER,
                s.hmax,
                &s.tol,
                b.ytmp,
                &mut f1[..n],
                &mut stats.rhs_evals,
            )?
        }
    })
}

/// One trial step of size `ctl.h` from (`ctl.t`, y) to `t1`: `Some((err, err^α))` if the error
/// test passed (y1 and the FSAL stage hold the new state and its derivative), `None` after a
/// rejection, with `ctl.h` reduced (by 0.1 after a non-finite trial, else by the controller).
#[inline(always)]
fn trial<S: Scheme, R: OdeRhs, const N: usize>(
    rhs: &mut R,
    s: &Setup,
    b: &mut Buffers,
    ctl: &mut Control,
    t1: f64,
    stats: &mut Stats,
) -> Result<Option<(f64, f64)>, IntegrateError<R::Error>> {
    let n = dim::<N>(s.n);
    let (t, h) = (ctl.t, ctl.h);
    let mut err = S::attempt::<R, N>(
        rhs,
        t,
        t1,
        h,
        b.y,
        b.k,
        b.y1,
        b.ytmp,
        &s.tol,
        &mut stats.rhs_evals,
    )?;
    if err.is_finite() && err <= 1.0 {
        S::finish::<R, N>(rhs, t1, b.y1, b.k, &mut stats.rhs_evals)?;
        if b.k[S::FSAL * n..(S::FSAL + 1) * n]
            .iter()
            .any(|v| !v.is_finite())
        {
            err = f64::NAN;
        }
    }
    Ok(ctl
        .judge::<S>(err, &mut stats.rejected)
        .map_err(|t| IntegrateError::NonFinite { t })?
        .map(|fac11| (err, fac11)))
}

/// The guards over the accepted step `(t, t1, h)`: sampled at the step end (and at `m`
/// interior points of the dense output), then the earliest accepted crossing located
/// ([`locate_in_step`]); `Some((guard, time))` with the state there in `ytmp`. Without one the
/// signs move on to the step end. `dense_ready` tells (and is set when) `cont` holds the
/// step's continuous extension.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn step_events<S: Scheme, R: OdeRhs, E: EventSet<R>, const N: usize>(
    rhs: &mut R,
    events: &mut E,
    s: &Setup,
    b: &mut Buffers,
    (t, t1, h): (f64, f64, f64),
    event_tol: f64,
    dense_ready: &mut bool,
    stats: &mut Stats,
) -> Result<Option<(usize, f64)>, IntegrateError<R::Error>> {
    let (n, ne, ns, m) = (dim::<N>(s.n), s.ne, s.ns, s.m);
    if m > 0 {
        S::dense::<R, N>(
            rhs,
            t,
            h,
            b.y,
            b.y1,
            b.k,
            b.ytmp,
            b.cont,
            &mut stats.rhs_evals,
        )?;
        *dense_ready = true;
        for j in 1..=m {
            let theta = j as f64 / (m + 1) as f64;
            S::eval(theta, b.cont, n, b.ytmp);
            events.guards(rhs, t + h * theta, b.ytmp, &mut b.g[j * ne..(j + 1) * ne]);
        }
        stats.guard_evals += m;
    }
    events.guards(rhs, t1, b.y1, &mut b.g[(ns - 1) * ne..ns * ne]);
    stats.guard_evals += 1;
    locate_in_step::<S, R, E, N>(rhs, events, s, b, (t, t1, h), event_tol, dense_ready, stats)
}

/// [`step_events`] once the guards' samples of the accepted step `(t, t1, h)` are in
/// `b.g` (its last row the step end): a bracketed crossing is located on the dense output
/// (computed here unless `dense_ready`), and the first accepted one returned; without one the
/// signs and the step end's samples move on to the next step.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn locate_in_step<S: Scheme, R: OdeRhs, E: EventSet<R>, const N: usize>(
    rhs: &mut R,
    events: &mut E,
    s: &Setup,
    b: &mut Buffers,
    (t, t1, h): (f64, f64, f64),
    event_tol: f64,
    dense_ready: &mut bool,
    stats: &mut Stats,
) -> Result<Option<(usize, f64)>, IntegrateError<R::Error>> {
    let (ne, ns) = (s.ne, s.ns);
    if events::any_bracket(b.g, ne, ns, b.sign, |i| events.direction(i)) {
        if !*dense_ready {
            S::dense::<R, N>(
                rhs,
                t,
                h,
                b.y,
                b.y1,
                b.k,
                b.ytmp,
                b.cont,
                &mut stats.rhs_evals,
            )?;
            *dense_ready = true;
        }
        let mut ctx = events::StepCtx {
            t0: t,
            t1,
            h,
            ns,
            ne,
            y0: b.y,
            cont: b.cont,
            g: b.g,
            sign: b.sign,
            tol: event_tol,
            guard_evals: &mut stats.guard_evals,
        };
        if let Some(hit) = events::search::<S, R, E>(&mut ctx, rhs, events, b.cand, b.ytmp, b.gtmp)
        {
            return Ok(Some(hit));
        }
    }
    events::update_signs(b.g, ne, ns, b.sign);
    b.g.copy_within((ns - 1) * ne..ns * ne, 0);
    Ok(None)
}

/// Hands the accepted step `(t, t1, h)` to the observer (computing its dense output unless
/// `dense_ready`).
#[inline(always)]
fn observe<S: Scheme, R: OdeRhs, const N: usize>(
    rhs: &mut R,
    b: &mut Buffers,
    (t, t1, h): (f64, f64, f64),
    dense_ready: bool,
    obs: &mut &mut dyn FnMut(&DenseStep),
    stats: &mut Stats,
) -> Result<(), IntegrateError<R::Error>> {
    if !dense_ready {
        S::dense::<R, N>(
            rhs,
            t,
            h,
            b.y,
            b.y1,
            b.k,
            b.ytmp,
            b.cont,
            &mut stats.rhs_evals,
        )?;
    }
    obs(&dense_step::<S>(t, t1, h, b.y.len(), b.cont));
    Ok(())
}

/// The continuous extension of the step from `t0` of size `h`, valid up to `t1`.
#[inline(always)]
fn dense_step<S: Scheme>(t0: f64, t1: f64, h: f64, dim: usize, cont: &[f64]) -> DenseStep<'_> {
    DenseStep {
        method: S::METHOD,
        t0,
        t1,
        h,
        dim,
        cont,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `p` pendulums in a ring, each coupled to the next by a spring: q̈ᵢ = −sin qᵢ +
    /// 0.3 (qᵢ₊₁ − 2qᵢ + qᵢ₋₁); state `[q; q̇]` of dimension `2p`.
    struct Ring(usize);

    impl OdeRhs for Ring {
        type Error = std::convert::Infallible;
        fn dim(&self) -> usize {
            2 * self.0
        }
        fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), Self::Error> {
            let p = self.0;
            for i in 0..p {
                let (prev, next) = (y[(i + p - 1) % p], y[(i + 1) % p]);
                dy[i] = y[p + i];
                dy[p + i] = -y[i].sin() + 0.3 * (next - 2.0 * y[i] + prev);
            }
            Ok(())
        }
    }

    /// The first pendulum swinging through zero, downwards.
    struct FirstDown;

    impl EventSet<Ring> for FirstDown {
        fn count(&self) -> usize {
            1
        }
        fn direction(&self, _i: usize) -> Direction {
            Direction::Falling
        }
        fn guards(&mut self, _rhs: &mut Ring, _t: f64, y: &[f64], out: &mut [f64]) {
            out[0] = y[0];
        }
        fn accept(&mut self, _rhs: &mut Ring, _i: usize, _t: f64, _y: &[f64]) -> bool {
            true
        }
    }

    /// The driver compiled for a constant dimension computes the bits of the one with the
    /// dimension a run-time value: the same steps, evaluations, event and end state, in every
    /// dimension `integrate` has a constant driver for (and one it has not).
    #[test]
    fn the_driver_of_a_constant_dimension_gives_the_same_bits() {
        for p in [1, 2, 3, 4, 5, 10] {
            let n = 2 * p;
            let y0: Vec<f64> = (0..n).map(|i| 0.9 - 0.17 * i as f64).collect();
            let opts = Options::default();
            let (mut a, mut b) = (Solver::new(n), Solver::new(n));
            let fixed = a
                .integrate(&mut Ring(p), &mut FirstDown, 0.0, &y0, 20.0, &opts, None)
                .unwrap();
            let dynamic = b
                .run::<Dop853, Ring, FirstDown, 0>(
                    &mut Ring(p),
                    &mut FirstDown,
                    0.0,
                    &y0,
                    20.0,
                    &opts,
                    None,
                )
                .unwrap();
            let bits = |o: &Outcome| -> Vec<u64> {
                let mut v: Vec<u64> = o.y.iter().map(|x| x.to_bits()).collect();
                v.extend([o.t.to_bits(), o.h_next.to_bits()]);
                v
            };
            assert_eq!(bits(&fixed), bits(&dynamic), "dimension {n}");
            assert_eq!(fixed.stats, dynamic.stats, "dimension {n}");
            let hit = fixed.event.as_ref().map(|e| (e.index, e.t.to_bits()));
            assert!(
                hit.is_some(),
                "dimension {n}: the pendulum swings through zero"
            );
            assert_eq!(hit, dynamic.event.map(|e| (e.index, e.t.to_bits())));
        }
    }
}

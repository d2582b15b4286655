//! Integration tests of the Runge–Kutta integrator (`gaitlab_runtime::ode`): orders of
//! convergence, dense output, event location and its zero/veto/direction semantics, errors,
//! and snapshots of the work statistics.

use std::f64::consts::{PI, TAU};

use gaitlab_runtime::ode::{
    DenseStep, Direction, EventSet, IntegrateError, Method, NoEvents, OdeRhs, Options, Outcome,
    Solver, Stats,
};

const METHODS: [Method; 2] = [Method::Dopri5, Method::Dop853];

// ---------------------------------------------------------------------------------------------
// Problems

/// y0' = y1, y1' = -y0. From (1, 0) at t = 0: y = (cos t, -sin t).
struct Harmonic;
impl OdeRhs for Harmonic {
    type Error = ();
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), ()> {
        dy[0] = y[1];
        dy[1] = -y[0];
        Ok(())
    }
}

/// y' = -y + sin t. Solution y = (sin t - cos t)/2 + (y(0) + 1/2) e^{-t} (variation of
/// constants; particular solution A sin t + B cos t with A = 1/2, B = -1/2).
struct Forced;
impl OdeRhs for Forced {
    type Error = ();
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), ()> {
        dy[0] = -y[0] + t.sin();
        Ok(())
    }
}
fn forced_exact(y0: f64, t: f64) -> f64 {
    0.5 * (t.sin() - t.cos()) + (y0 + 0.5) * (-t).exp()
}

/// Ballistic flight x'' = -G: state (x, v).
struct Ball;
const G: f64 = 9.81;
impl OdeRhs for Ball {
    type Error = ();
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), ()> {
        dy[0] = y[1];
        dy[1] = -G;
        Ok(())
    }
}
/// First root after t = 0 of x0 + v0 t - G t²/2 (quadratic formula).
fn ball_landing(x0: f64, v0: f64) -> f64 {
    (v0 + (v0 * v0 + 2.0 * G * x0).sqrt()) / G
}

/// Van der Pol: y0' = y1, y1' = mu (1 - y0²) y1 - y0.
struct VanDerPol {
    mu: f64,
}
impl OdeRhs for VanDerPol {
    type Error = ();
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), ()> {
        dy[0] = y[1];
        dy[1] = self.mu * (1.0 - y[0] * y[0]) * y[1] - y[0];
        Ok(())
    }
}

/// y' = 1: y = y(0) + t, integrated exactly by both methods (and by their dense output).
struct Clock;
impl OdeRhs for Clock {
    type Error = ();
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, _y: &[f64], dy: &mut [f64]) -> Result<(), ()> {
        dy[0] = 1.0;
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Event sets

/// Guards given as closures of (t, y), with directions and an optional veto.
struct Guards<F: FnMut(usize, f64, &[f64]) -> f64> {
    dirs: Vec<Direction>,
    g: F,
    /// Vetoed crossings (index, t) are recorded here; `veto(i, t)` decides.
    veto: fn(usize, f64) -> bool,
    vetoed: Vec<(usize, f64)>,
}
impl<F: FnMut(usize, f64, &[f64]) -> f64> Guards<F> {
    fn new(dirs: &[Direction], g: F) -> Self {
        Guards {
            dirs: dirs.to_vec(),
            g,
            veto: |_, _| false,
            vetoed: Vec::new(),
        }
    }
}
impl<R: OdeRhs, F: FnMut(usize, f64, &[f64]) -> f64> EventSet<R> for Guards<F> {
    fn count(&self) -> usize {
        self.dirs.len()
    }
    fn direction(&self, i: usize) -> Direction {
        self.dirs[i]
    }
    fn guards(&mut self, _rhs: &mut R, t: f64, y: &[f64], out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate().take(self.dirs.len()) {
            *o = (self.g)(i, t, y);
        }
    }
    fn accept(&mut self, _rhs: &mut R, i: usize, t: f64, _y: &[f64]) -> bool {
        if (self.veto)(i, t) {
            self.vetoed.push((i, t));
            false
        } else {
            true
        }
    }
}

fn opts(method: Method, tol: f64) -> Options {
    Options {
        method,
        rtol: tol,
        atol: tol,
        ..Options::default()
    }
}

/// Options that make every step exactly `h` (a tolerance no step can fail).
fn fixed_step(method: Method, h: f64) -> Options {
    Options {
        method,
        rtol: 1e10,
        atol: 1e10,
        h0: Some(h),
        hmax: h,
        ..Options::default()
    }
}

fn run<R: OdeRhs, E: EventSet<R>>(
    rhs: &mut R,
    ev: &mut E,
    t0: f64,
    y0: &[f64],
    t1: f64,
    o: &Options,
) -> Outcome {
    Solver::new(y0.len())
        .integrate(rhs, ev, t0, y0, t1, o, None)
        .unwrap()
}

// ---------------------------------------------------------------------------------------------
// 1. Convergence order

/// Global error at t = 4 of y' = -y + sin t with fixed steps h, h/2, h/4: the ratios must be
/// about 2^p (p = 5 for DOPRI5, 8 for DOP853; observed 5.1–5.2 and 8.3–8.6 in this
/// pre-asymptotic range). This is the test that catches a mistyped weight: any error in b or
/// A drops the order.
#[test]
fn fixed_step_orders() {
    for (method, p, h) in [(Method::Dopri5, 5.0, 0.2), (Method::Dop853, 8.0, 1.0)] {
        let mut errs = Vec::new();
        for k in 0..3 {
            let hk = h / 2f64.powi(k);
            let out = Solver::new(1)
                .integrate_to(&mut Forced, 0.0, &[1.0], 4.0, &fixed_step(method, hk))
                .unwrap();
            assert_eq!(out.stats.rejected, 0);
            assert_eq!(out.stats.steps, (4.0 / hk).round() as usize);
            errs.push((out.y[0] - forced_exact(1.0, 4.0)).abs());
        }
        for w in errs.windows(2) {
            let order = (w[0] / w[1]).log2();
            assert!(
                (order - p).abs() < 0.7,
                "{method:?}: observed order {order} (errors {errs:?})"
            );
        }
    }
}

/// Adaptive control: the global error follows the tolerance (1e-6 vs 1e-9 must gain at least
/// a factor 100), stays within 100 × tol, and the work grows like tol^(-1/p).
#[test]
fn tolerance_proportionality() {
    for method in METHODS {
        let mut res = Vec::new();
        for tol in [1e-6, 1e-9] {
            let out = run(
                &mut Forced,
                &mut NoEvents,
                0.0,
                &[1.0],
                10.0,
                &opts(method, tol),
            );
            let err = (out.y[0] - forced_exact(1.0, 10.0)).abs();
            assert!(err < 100.0 * tol, "{method:?} tol {tol}: error {err}");
            res.push((err, out.stats.steps));
        }
        assert!(res[1].0 < res[0].0 / 100.0, "{method:?}: {res:?}");
        // Steps scale like tol^(-1/(q+1)) with q the order of the estimate: a factor 1000 in tol
        // costs 1000^(1/5) ≈ 4 steps more for DOPRI5, 1000^(1/8)≈2.4 for DOP853.
        let ratio = res[1].1 as f64 / res[0].1 as f64;
        let expect = match method {
            Method::Dopri5 => 1000f64.powf(0.2),
            Method::Dop853 => 1000f64.powf(0.125),
        };
        assert!(
            ratio > 0.6 * expect && ratio < 1.6 * expect,
            "{method:?}: step ratio {ratio}, expected ≈ {expect}"
        );
    }
}

/// DOP853 at rtol = atol = 1e-12 over 10 periods of the harmonic oscillator: error < 1e-10.
#[test]
fn dop853_harmonic_ten_periods() {
    let out = run(
        &mut Harmonic,
        &mut NoEvents,
        0.0,
        &[1.0, 0.0],
        10.0 * TAU,
        &opts(Method::Dop853, 1e-12),
    );
    // Exact: (cos 20π, -sin 20π) = (1, 0).
    let err = (out.y[0] - 1.0).abs().max(out.y[1].abs());
    assert!(err < 1e-10, "error {err}");
}

/// Published behaviour: DOP853 needs far fewer evaluations than DOPRI5 at tight tolerances
/// (the work–precision comparisons in Hairer, Nørsett & Wanner, Solving ODEs I, 2nd ed.,
/// section II.10). Here 2138 vs 9320 evaluations (see the snapshots).
#[test]
fn dop853_cheaper_than_dopri5_at_1e10() {
    let evals = |m| {
        run(
            &mut Harmonic,
            &mut NoEvents,
            0.0,
            &[1.0, 0.0],
            10.0 * TAU,
            &opts(m, 1e-10),
        )
        .stats
        .rhs_evals as f64
    };
    let (e5, e8) = (evals(Method::Dopri5), evals(Method::Dop853));
    assert!(e8 / e5 < 0.5, "DOP853 {e8} vs DOPRI5 {e5}");
}

/// rhs evaluations per step: DOPRI5 6 per attempt (FSAL), DOP853 11 per attempt plus the FSAL
/// evaluation on acceptance, plus 3 per step only when dense output is requested; 2 for the
/// start (f(t0) and the Euler step of the initial guess).
#[test]
fn evaluation_counts_and_lazy_dense_output() {
    for method in METHODS {
        let o = opts(method, 1e-10);
        let plain = run(
            &mut VanDerPol { mu: 5.0 },
            &mut NoEvents,
            0.0,
            &[2.0, 0.0],
            5.0,
            &o,
        );
        let s = plain.stats;
        assert!(s.rejected > 0, "want a problem with rejections: {s:?}");
        let expect = match method {
            Method::Dopri5 => 2 + 6 * (s.steps + s.rejected),
            Method::Dop853 => 2 + 12 * s.steps + 11 * s.rejected,
        };
        assert_eq!(s.rhs_evals, expect, "{method:?}");
        assert_eq!(s.guard_evals, 0);

        let mut steps = 0;
        let mut obs = |_: &DenseStep| steps += 1;
        let observed = Solver::new(2)
            .integrate(
                &mut VanDerPol { mu: 5.0 },
                &mut NoEvents,
                0.0,
                &[2.0, 0.0],
                5.0,
                &o,
                Some(&mut obs),
            )
            .unwrap();
        assert_eq!(steps, s.steps);
        let extra = if method == Method::Dop853 { 3 } else { 0 };
        assert_eq!(observed.stats.rhs_evals, s.rhs_evals + extra * s.steps);
        assert_eq!(
            observed.y, plain.y,
            "an observer must not change the solution"
        );

        // With a guard, the dense output (and its 3 extra DOP853 stages) is computed only for
        // the step in which the guard changes sign.
        let mut ev = Guards::new(&[Direction::Falling], |_, _, y: &[f64]| y[0]);
        let out = run(&mut Ball, &mut ev, 0.0, &[10.0, 2.0], 100.0, &o);
        let s = out.stats;
        assert!(out.event.is_some() && s.steps > 2);
        let expect = match method {
            Method::Dopri5 => 2 + 6 * (s.steps + s.rejected),
            Method::Dop853 => 2 + 12 * s.steps + 11 * s.rejected + 3,
        };
        assert_eq!(s.rhs_evals, expect, "{method:?}");
    }
}

// ---------------------------------------------------------------------------------------------
// 2. Dense output

/// Interpolation at 20 interior points of every accepted step against the exact solution:
/// error of the order of the tolerance; the steps tile [t0, t_end]; the interpolant meets the
/// step ends.
#[test]
fn dense_output_accuracy() {
    for method in METHODS {
        for tol in [1e-6, 1e-10] {
            let mut max_err: f64 = 0.0;
            let mut t_prev = 0.0;
            let mut buf = [0.0; 2];
            let mut obs = |d: &DenseStep| {
                assert_eq!(d.t0(), t_prev, "steps must tile the interval");
                t_prev = d.t1();
                for j in 0..=20 {
                    let t = d.t0() + (d.t1() - d.t0()) * j as f64 / 20.0;
                    d.eval(t, &mut buf);
                    max_err = max_err.max((buf[0] - t.cos()).abs().max((buf[1] + t.sin()).abs()));
                }
            };
            let out = Solver::new(2)
                .integrate(
                    &mut Harmonic,
                    &mut NoEvents,
                    0.0,
                    &[1.0, 0.0],
                    3.0 * TAU,
                    &opts(method, tol),
                    Some(&mut obs),
                )
                .unwrap();
            assert_eq!(t_prev, 3.0 * TAU);
            let end_err = (out.y[0] - 1.0).abs().max(out.y[1].abs());
            assert!(
                max_err < 50.0 * tol,
                "{method:?} tol {tol}: dense error {max_err}"
            );
            // The dense error is not much worse than the error at the grid points.
            assert!(
                max_err < 20.0 * end_err.max(tol * 1e-2),
                "{method:?}: {max_err} vs {end_err}"
            );
        }
    }
}

/// Order of the continuous extensions with fixed steps: the largest interpolation error over
/// a step's interior must fall by 2^(q+1) when h is halved (q = 4 for DOPRI5, 7 for DOP853;
/// the local interpolation error O(h^(q+1)) dominates the global error O(h^p) only for DOPRI5
/// where q + 1 = p, so measure the local error: one step from the exact state).
#[test]
fn dense_output_order() {
    for (method, q, h) in [(Method::Dopri5, 4.0, 0.2), (Method::Dop853, 7.0, 0.8)] {
        let mut errs = Vec::new();
        for k in 0..3 {
            let hk = h / 2f64.powi(k);
            let mut max_err: f64 = 0.0;
            let mut buf = [0.0];
            let mut obs = |d: &DenseStep| {
                for j in 1..10 {
                    let t = d.t0() + d.h() * j as f64 / 10.0;
                    d.eval(t, &mut buf);
                    max_err = max_err.max((buf[0] - forced_exact(1.0, t)).abs());
                }
            };
            Solver::new(1)
                .integrate(
                    &mut Forced,
                    &mut NoEvents,
                    0.0,
                    &[1.0],
                    hk,
                    &fixed_step(method, hk),
                    Some(&mut obs),
                )
                .unwrap();
            errs.push(max_err);
        }
        for w in errs.windows(2) {
            let order = (w[0] / w[1]).log2();
            assert!(
                (order - (q + 1.0)).abs() < 0.5,
                "{method:?}: dense local order {order} (errors {errs:?})"
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 3. Falling ball

#[test]
fn falling_ball_event_time() {
    let (x0, v0) = (10.0, 2.0);
    let exact = ball_landing(x0, v0);
    for method in METHODS {
        for samples in [0, 3] {
            let mut last: Option<(f64, f64, f64)> = None;
            let mut obs = |d: &DenseStep| last = Some((d.t0(), d.t1(), d.h()));
            let mut ev = Guards::new(&[Direction::Falling], |_, _, y: &[f64]| y[0]);
            let o = Options {
                hmax: 1e3,
                guard_samples: samples,
                ..opts(method, 1e-10)
            };
            let out = Solver::new(2)
                .integrate(
                    &mut Ball,
                    &mut ev,
                    0.0,
                    &[x0, v0],
                    100.0,
                    &o,
                    Some(&mut obs),
                )
                .unwrap();
            let hit = out.event.expect("the ball lands");
            assert_eq!(hit.index, 0);
            assert!(
                (hit.t - exact).abs() < 1e-12,
                "{method:?}: {} vs {exact}",
                hit.t
            );
            assert_eq!(out.t, hit.t);
            // State from the dense output, on the far side of the surface.
            assert!(out.y[0] <= 0.0 && out.y[0] > -1e-11, "x = {}", out.y[0]);
            assert!((out.y[1] - (v0 - G * exact)).abs() < 1e-10);
            // The crossing fell strictly inside the last step, whose dense output was handed
            // to the observer up to the event time only.
            let (t0, t1, h) = last.unwrap();
            assert_eq!(t1, hit.t);
            assert!(t0 < hit.t && hit.t < t0 + h, "{t0} {h}");
            assert!(h > 0.5, "large steps expected, h = {h}");
            assert_eq!(out.h_last, h);
        }
    }
}

/// A non-polynomial solution: first falling zero of cos t at π/2 (harmonic oscillator), at
/// the default tolerances and a loose one (the event error follows the dense-output error).
#[test]
fn harmonic_event_time() {
    for method in METHODS {
        for (tol, bound) in [(1e-10, 1e-9), (1e-12, 1e-11)] {
            let mut ev = Guards::new(&[Direction::Falling], |_, _, y: &[f64]| y[0]);
            let out = run(
                &mut Harmonic,
                &mut ev,
                0.0,
                &[1.0, 0.0],
                10.0,
                &opts(method, tol),
            );
            let t = out.event.unwrap().t;
            assert!((t - PI / 2.0).abs() < bound, "{method:?} tol {tol}: {t}");
        }
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
    /// Landing time of random throws, with random initial step and guard sampling.
    #[test]
    fn falling_ball_random(x0 in 0.01f64..50.0, v0 in -20.0f64..20.0, h0 in 1e-3f64..10.0,
                           samples in 0usize..4, dop853 in proptest::bool::ANY) {
        let method = if dop853 { Method::Dop853 } else { Method::Dopri5 };
        let mut ev = Guards::new(&[Direction::Falling], |_, _, y: &[f64]| y[0]);
        let o = Options { h0: Some(h0), guard_samples: samples, ..opts(method, 1e-10) };
        let out = run(&mut Ball, &mut ev, 0.0, &[x0, v0], 1e3, &o);
        let exact = ball_landing(x0, v0);
        let t = out.event.unwrap().t;
        proptest::prop_assert!((t - exact).abs() < 1e-11 * exact.max(1.0), "{} vs {}", t, exact);
    }
}

// ---------------------------------------------------------------------------------------------
// 4. Direction filtering

/// Harmonic oscillator started at t = 0.5 on (sin, cos): the guard y0 = sin t falls through
/// zero at π and rises at 2π.
#[test]
fn direction_filter() {
    let y0 = [0.5f64.sin(), 0.5f64.cos()];
    // (y0, y1) = (sin t, cos t) solves y0' = y1, y1' = -y0.
    for method in METHODS {
        for (dir, expect) in [
            (Direction::Rising, TAU),
            (Direction::Falling, PI),
            (Direction::Either, PI),
        ] {
            let mut ev = Guards::new(&[dir], |_, _, y: &[f64]| y[0]);
            let o = Options {
                hmax: 100.0,
                ..opts(method, 1e-12)
            };
            let out = run(&mut Harmonic, &mut ev, 0.5, &y0, 10.0, &o);
            let t = out.event.unwrap().t;
            assert!((t - expect).abs() < 1e-10, "{method:?} {dir:?}: {t}");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 5. Several guards in one step

#[test]
fn earliest_of_several_guards_in_one_step() {
    for method in METHODS {
        // On y = t (exact), one step of size 5: guard 0 rises at 0.7 (y² - 0.49), guard 1
        // falls at 0.3 (0.3 - y), guard 2 rises at 0.5 but only Falling is admitted.
        let o = Options {
            h0: Some(10.0),
            hmax: 10.0,
            ..opts(method, 1e-10)
        };
        let dirs = [Direction::Rising, Direction::Falling, Direction::Falling];
        let mut ev = Guards::new(&dirs, |i, _, y: &[f64]| match i {
            0 => y[0] * y[0] - 0.49,
            1 => 0.3 - y[0],
            _ => y[0] - 0.5,
        });
        let out = run(&mut Clock, &mut ev, 0.0, &[0.0], 5.0, &o);
        assert_eq!(out.stats.steps, 1, "both crossings must fall in one step");
        let hit = out.event.unwrap();
        assert_eq!(hit.index, 1);
        assert!((hit.t - 0.3).abs() < 1e-13, "{}", hit.t);
        assert!((out.y[0] - 0.3).abs() < 1e-13);

        // Swap the roles: the lower index is earliest.
        let mut ev = Guards::new(&dirs, |i, _, y: &[f64]| match i {
            0 => y[0] * y[0] - 0.04,
            1 => 0.3 - y[0],
            _ => y[0] - 0.5,
        });
        let out = run(&mut Clock, &mut ev, 0.0, &[0.0], 5.0, &o);
        assert_eq!(out.stats.steps, 1);
        let hit = out.event.unwrap();
        assert_eq!(hit.index, 0);
        assert!((hit.t - 0.2).abs() < 1e-13, "{}", hit.t);
    }
}

// ---------------------------------------------------------------------------------------------
// 6. Vetoes

/// Several crossings of one guard inside a single step (guard sampled at interior points):
/// sin(3y) on y = t crosses zero at kπ/3; vetoing all before t = 2.5 yields π (k = 3).
#[test]
fn veto_continues_with_same_guard_in_step() {
    for method in METHODS {
        let o = Options {
            h0: Some(10.0),
            hmax: 10.0,
            guard_samples: 20,
            ..opts(method, 1e-10)
        };
        let mut ev = Guards::new(&[Direction::Either], |_, _, y: &[f64]| (3.0 * y[0]).sin());
        ev.veto = |_, t| t < 2.5;
        let out = run(&mut Clock, &mut ev, 0.1, &[0.1], 5.0, &o);
        assert_eq!(out.stats.steps, 1);
        let hit = out.event.unwrap();
        assert!((hit.t - PI).abs() < 1e-12, "{}", hit.t);
        assert_eq!(ev.vetoed.len(), 2);
        assert!((ev.vetoed[0].1 - PI / 3.0).abs() < 1e-12);
        assert!((ev.vetoed[1].1 - 2.0 * PI / 3.0).abs() < 1e-12);
    }
}

/// A veto of one guard lets a later crossing of another guard in the same step through, and
/// a veto carries the search on to later steps.
#[test]
fn veto_across_guards_and_steps() {
    for method in METHODS {
        let o = Options {
            h0: Some(10.0),
            hmax: 10.0,
            ..opts(method, 1e-10)
        };
        let dirs = [Direction::Rising, Direction::Rising];
        let mut ev = Guards::new(&dirs, |i, _, y: &[f64]| y[0] - [0.4, 0.9][i]);
        ev.veto = |i, _| i == 0;
        let out = run(&mut Clock, &mut ev, 0.0, &[0.0], 5.0, &o);
        assert_eq!(out.stats.steps, 1);
        let hit = out.event.unwrap();
        assert_eq!((hit.index, ev.vetoed.len()), (1, 1));
        assert!((hit.t - 0.9).abs() < 1e-13);

        // Harmonic oscillator on (sin, cos) from 0.5, guard sin t (Either): vetoing the
        // crossing at π gives 2π, in a later step.
        let mut ev = Guards::new(&[Direction::Either], |_, _, y: &[f64]| y[0]);
        ev.veto = |_, t| t < 4.0;
        let y0 = [0.5f64.sin(), 0.5f64.cos()];
        let out = run(&mut Harmonic, &mut ev, 0.5, &y0, 10.0, &opts(method, 1e-12));
        assert!((out.event.unwrap().t - TAU).abs() < 1e-10);
        assert_eq!(ev.vetoed.len(), 1);
        assert!((ev.vetoed[0].1 - PI).abs() < 1e-10);
    }
}

// ---------------------------------------------------------------------------------------------
// 7. Restart at a zero

/// Ball thrown up from the ground (x = 0 exactly, as after a bounce reset): the guard must not
/// fire at t0, and the landing at 2 v0 / G is found — in a later step with guard_samples = 0,
/// and within the very first step with interior samples.
#[test]
fn restart_at_zero() {
    let v0 = 5.0;
    let exact = 2.0 * v0 / G; // x = v0 t - G t²/2 = 0
    for method in METHODS {
        for dir in [Direction::Falling, Direction::Either] {
            // Default step control: the first step is short, the landing comes later.
            let mut ev = Guards::new(&[dir], |_, _, y: &[f64]| y[0]);
            let out = run(
                &mut Ball,
                &mut ev,
                0.0,
                &[0.0, v0],
                10.0,
                &opts(method, 1e-10),
            );
            let hit = out.event.unwrap();
            assert!(
                (hit.t - exact).abs() < 1e-12,
                "{method:?} {dir:?}: {}",
                hit.t
            );
            assert!(out.stats.steps > 1);

            // One step spanning the whole flight: only an interior sample sees x > 0.
            let o = Options {
                h0: Some(10.0),
                hmax: 10.0,
                guard_samples: 3,
                ..opts(method, 1e-10)
            };
            let mut ev = Guards::new(&[dir], |_, _, y: &[f64]| y[0]);
            let out = run(&mut Ball, &mut ev, 0.0, &[0.0, v0], 2.0, &o);
            assert_eq!(out.stats.steps, 1);
            let hit = out.event.unwrap();
            assert!(
                (hit.t - exact).abs() < 1e-12,
                "{method:?} {dir:?}: {}",
                hit.t
            );
        }
        // Documented limitation: without interior samples, a guard that leaves zero and comes
        // back within the first step shows no sign change.
        let o = Options {
            h0: Some(10.0),
            hmax: 10.0,
            ..opts(method, 1e-10)
        };
        let mut ev = Guards::new(&[Direction::Falling], |_, _, y: &[f64]| y[0]);
        let out = run(&mut Ball, &mut ev, 0.0, &[0.0, v0], 2.0, &o);
        assert!(out.event.is_none());
        // A guard at zero whose first sample is on the Rising side: no event at t0.
        let mut ev = Guards::new(&[Direction::Rising], |_, _, y: &[f64]| y[0]);
        let out = run(
            &mut Ball,
            &mut ev,
            0.0,
            &[0.0, v0],
            1.0,
            &opts(method, 1e-10),
        );
        assert!(out.event.is_none() && out.t == 1.0);
    }
}

/// Bouncing ball: three impacts with restitution 0.8, each restarted from the event state
/// with x reset to exactly 0. Impact k+1 follows impact k after 2 e v_k / G, with impact
/// speeds v_1 = sqrt(v0² + 2 G x0), v_{k+1} = e v_k.
#[test]
fn bouncing_ball_restarts() {
    let (x0, v0, e) = (1.0, 0.0, 0.8);
    for method in METHODS {
        let mut solver = Solver::new(2);
        let mut ev = Guards::new(&[Direction::Falling], |_, _, y: &[f64]| y[0]);
        let mut t = 0.0;
        let mut y = vec![x0, v0];
        let o = opts(method, 1e-10);
        let mut t_exact = ball_landing(x0, v0);
        let mut v_exact = (v0 * v0 + 2.0 * G * x0).sqrt();
        for k in 0..3 {
            let out = solver
                .integrate(&mut Ball, &mut ev, t, &y, 100.0, &o, None)
                .unwrap();
            let hit = out.event.expect("impact");
            assert!(
                (hit.t - t_exact).abs() < 1e-11,
                "{method:?} impact {k}: {}",
                hit.t
            );
            assert!((out.y[1] + v_exact).abs() < 1e-9);
            t = hit.t;
            y = vec![0.0, -e * out.y[1]];
            // No warm start: on this polynomial solution the controller's proposal grows
            // without bound and a first step longer than the whole flight would hide the
            // landing of a guard that starts at zero (see `restart_at_zero`).
            assert!(out.h_next > 2.0 * e * v_exact / G);
            v_exact *= e;
            t_exact += 2.0 * v_exact / G;
        }
    }
}

/// An interior sample exactly at zero is the crossing point of its bracket; a touch of zero
/// (same sign on both sides) is no crossing.
#[test]
fn exact_zero_samples() {
    for method in METHODS {
        // One step [0, 4] with samples at 0, 1, 2, 3, 4 on y = t.
        let o = Options {
            h0: Some(10.0),
            hmax: 10.0,
            guard_samples: 3,
            ..opts(method, 1e-10)
        };
        // A guard of t alone is exactly zero at the sample t = 1 (the dense output of y is
        // exact only to rounding).
        let mut ev = Guards::new(&[Direction::Rising], |_, t, _: &[f64]| t - 1.0);
        let out = run(&mut Clock, &mut ev, 0.0, &[0.0], 4.0, &o);
        assert_eq!(out.event.unwrap().t, 1.0);
        assert!((out.y[0] - 1.0).abs() < 1e-12);
        assert_eq!(
            out.stats.guard_evals,
            1 + 4,
            "no root finding for an exact zero sample"
        );

        let mut ev = Guards::new(&[Direction::Either], |_, t, _: &[f64]| -(t - 1.0).powi(2));
        let out = run(&mut Clock, &mut ev, 0.0, &[0.0], 4.0, &o);
        assert!(out.event.is_none());
    }
}

// ---------------------------------------------------------------------------------------------
// 8. Errors

#[derive(Debug, PartialEq)]
struct Boom(f64);

/// y' = -y until t = 1, then an error.
struct FailsAfterOne;
impl OdeRhs for FailsAfterOne {
    type Error = Boom;
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), Boom> {
        if t > 1.0 {
            return Err(Boom(t));
        }
        dy[0] = -y[0];
        Ok(())
    }
}

/// y' = -sqrt(1 - t): NaN for t > 1.
struct NanAfterOne;
impl OdeRhs for NanAfterOne {
    type Error = ();
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, _y: &[f64], dy: &mut [f64]) -> Result<(), ()> {
        dy[0] = -(1.0 - t).sqrt();
        Ok(())
    }
}

#[test]
fn rhs_error_is_reported() {
    for method in METHODS {
        let err = Solver::new(1)
            .integrate_to(&mut FailsAfterOne, 0.0, &[1.0], 2.0, &opts(method, 1e-8))
            .unwrap_err();
        match err {
            IntegrateError::Rhs { t, source } => {
                assert!(t > 1.0 && t < 2.0, "{t}");
                assert_eq!(source, Boom(t));
            }
            e => panic!("{method:?}: {e:?}"),
        }
    }
}

#[test]
fn non_finite_is_reported() {
    for method in METHODS {
        let err = Solver::new(1)
            .integrate_to(&mut NanAfterOne, 0.0, &[1.0], 2.0, &opts(method, 1e-8))
            .unwrap_err();
        match err {
            IntegrateError::NonFinite { t } => assert!(t > 0.99 && t <= 1.0, "{t}"),
            e => panic!("{method:?}: {e:?}"),
        }
        // Non-finite initial state.
        let err = Solver::new(1)
            .integrate_to(&mut Forced, 0.0, &[f64::NAN], 2.0, &opts(method, 1e-8))
            .unwrap_err();
        assert!(matches!(err, IntegrateError::NonFinite { t } if t == 0.0));
    }
}

#[test]
fn max_steps_is_honoured() {
    for method in METHODS {
        let o = Options {
            max_steps: 10,
            ..opts(method, 1e-10)
        };
        let err = Solver::new(2)
            .integrate_to(&mut Harmonic, 0.0, &[1.0, 0.0], 1000.0, &o)
            .unwrap_err();
        match err {
            IntegrateError::MaxSteps { t, max_steps } => {
                assert_eq!(max_steps, 10);
                assert!(t > 0.0 && t < 1000.0);
            }
            e => panic!("{method:?}: {e:?}"),
        }
    }
}

/// y' = y² from y(0) = 1 blows up at t = 1 (y = 1 / (1 - t)).
#[test]
fn blow_up_stops_near_singularity() {
    struct Riccati;
    impl OdeRhs for Riccati {
        type Error = ();
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), ()> {
            dy[0] = y[0] * y[0];
            Ok(())
        }
    }
    for method in METHODS {
        let err = Solver::new(1)
            .integrate_to(&mut Riccati, 0.0, &[1.0], 2.0, &opts(method, 1e-8))
            .unwrap_err();
        let t = match err {
            IntegrateError::StepTooSmall { t, .. } | IntegrateError::NonFinite { t } => t,
            e => panic!("{method:?}: {e:?}"),
        };
        // (The last accepted steps may end a hair past the pole, within the tolerance.)
        assert!(t > 0.999 && t < 1.0 + 1e-6, "{method:?}: {t}");
    }
}

// ---------------------------------------------------------------------------------------------
// Misc: backwards integration, error_dims, solver reuse

#[test]
fn backwards_and_error_dims_and_reuse() {
    for method in METHODS {
        let mut solver = Solver::new(1);
        // Backwards from 0 to -5 on the harmonic oscillator (solver grows from dim 1).
        let out = solver
            .integrate_to(&mut Harmonic, 0.0, &[1.0, 0.0], -5.0, &opts(method, 1e-10))
            .unwrap();
        assert!((out.y[0] - 5f64.cos()).abs() < 1e-8 && (out.y[1] - 5f64.sin()).abs() < 1e-8);
        // Backward event: cos t falls through zero at -π/2 going backwards (y0 = cos t,
        // decreasing as t decreases from 0).
        let mut ev = Guards::new(&[Direction::Falling], |_, _, y: &[f64]| y[0]);
        let out = solver
            .integrate(
                &mut Harmonic,
                &mut ev,
                0.0,
                &[1.0, 0.0],
                -5.0,
                &opts(method, 1e-10),
                None,
            )
            .unwrap();
        assert!((out.event.unwrap().t + PI / 2.0).abs() < 1e-9);
        // Error control on the first component only changes the work, not correctness much.
        let o = Options {
            error_dims: Some(1),
            ..opts(method, 1e-8)
        };
        let a = solver
            .integrate_to(&mut Harmonic, 0.0, &[1.0, 0.0], 5.0, &o)
            .unwrap();
        let b = Solver::new(2)
            .integrate_to(&mut Harmonic, 0.0, &[1.0, 0.0], 5.0, &o)
            .unwrap();
        assert_eq!(a.y, b.y, "a reused solver must give identical results");
        assert_eq!(a.stats, b.stats);
        let full = solver
            .integrate_to(&mut Harmonic, 0.0, &[1.0, 0.0], 5.0, &opts(method, 1e-8))
            .unwrap();
        assert_ne!(a.stats, full.stats, "error_dims had no effect");
        assert!((a.y[0] - 5f64.cos()).abs() < 1e-6);
    }
}

// ---------------------------------------------------------------------------------------------
// 9. Snapshots of the work statistics

fn method_name(m: Method) -> &'static str {
    match m {
        Method::Dopri5 => "dopri5",
        Method::Dop853 => "dop853",
    }
}

fn stats_of(problem: &str, method: Method) -> Stats {
    let o = opts(method, 1e-10);
    match problem {
        "harmonic" => {
            run(
                &mut Harmonic,
                &mut NoEvents,
                0.0,
                &[1.0, 0.0],
                10.0 * TAU,
                &o,
            )
            .stats
        }
        "vanderpol" => {
            run(
                &mut VanDerPol { mu: 5.0 },
                &mut NoEvents,
                0.0,
                &[2.0, 0.0],
                20.0,
                &o,
            )
            .stats
        }
        "ball" => {
            let mut ev = Guards::new(&[Direction::Falling], |_, _, y: &[f64]| y[0]);
            let out = run(&mut Ball, &mut ev, 0.0, &[10.0, 2.0], 100.0, &o);
            assert!(out.event.is_some());
            out.stats
        }
        _ => unreachable!(),
    }
}

#[test]
fn stats_snapshots() {
    for problem in ["harmonic", "vanderpol", "ball"] {
        for method in METHODS {
            let name = format!("stats_{problem}_{}", method_name(method));
            insta::assert_debug_snapshot!(name, stats_of(problem, method));
        }
    }
}

//! Hybrid execution: integrate a mode until one of its guards fires, apply the transition,
//! continue; one *step* runs from the gait's section event to the next.

use crate::error::{DynamicsError, SimError};
use crate::model::{GuardAction, GuardInfo, LegAssignment, ModeInfo, Model, ModelInfo};
use crate::ode::{self, DenseStep, Direction, EventSet, OdeRhs, Solver};
use crate::scalar::Scalar;
use crate::walker::{Walker, Work};

/// The complete hybrid state: mode, leg assignment, full coordinates and velocities.
#[derive(Clone, Debug, PartialEq)]
pub struct HybridState {
    pub t: f64,
    pub mode: usize,
    pub legs: LegAssignment,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    /// Values of the active constraints when they were activated (stacked rows).
    pub anchors: Vec<f64>,
    /// Index of the current step (incremented at each section event).
    pub step: usize,
}

/// One fired guard.
#[derive(Clone, Debug, PartialEq)]
pub struct EventRecord {
    pub t: f64,
    pub step: usize,
    pub mode: usize,
    pub guard: usize,
    pub legs: LegAssignment,
    pub q_minus: Vec<f64>,
    pub qd_minus: Vec<f64>,
    pub q_plus: Vec<f64>,
    pub qd_plus: Vec<f64>,
    pub next_mode: usize,
    pub legs_after: LegAssignment,
    /// Kinetic energy just before and just after (potential energy is continuous).
    pub ke_minus: f64,
    pub ke_plus: f64,
    /// Impulses carried by the reset's contact constraints (the new contact's impulse, in the
    /// slope frame, for a rolling contact); empty without contact constraints.
    pub contact_impulse: Vec<f64>,
}

/// Simulation settings.
#[derive(Clone, Debug)]
pub struct SimOptions {
    pub ode: ode::Options,
    /// Overrides the spec's `max_step_time`.
    pub max_step_time: Option<f64>,
}

impl Default for SimOptions {
    fn default() -> Self {
        // Guards are compared at step ends only (no dense output unless a sign changes): the
        // walkers' guards start away from zero after a reset, or leave zero monotonically
        // (a spring that was at rest length), which the integrator handles.
        SimOptions {
            ode: ode::Options::default(),
            max_step_time: None,
        }
    }
}

impl SimOptions {
    /// The longest a step may last: [`SimOptions::max_step_time`], else the spec's
    /// `max_step_time`, else unbounded.
    pub fn step_time_limit(&self, info: &ModelInfo) -> f64 {
        self.max_step_time
            .or(info.gait.map(|g| g.max_step_time))
            .unwrap_or(f64::INFINITY)
    }
}

/// The ODE of one mode in the free state `y = [q_f, q̇_f]`.
pub struct ModeRhs<'w, M: Model, S: Scalar = f64> {
    pub walker: &'w Walker<M>,
    /// The mode, fixed at construction ([`ModeRhs::new`] for another one): its
    /// [`ModeInfo`] is looked up once.
    pub mode: usize,
    pub legs: LegAssignment,
    /// `walker.info.modes[mode]`, looked up once.
    md: &'static ModeInfo,
    /// Whether the free coordinates are the first `nf` ones (`free = [0, 1, …]`), so that
    /// [`ModeRhs::load`] copies the free state as two contiguous runs.
    free_prefix: bool,
    /// Full coordinates: locked entries hold their values (set with [`ModeRhs::set_locked`]).
    q_locked: Vec<f64>,
    /// Whether `work` holds the locked coordinates (and their zero velocities) of `q_locked`:
    /// they do not change while the mode is integrated, so [`ModeRhs::load`] writes them once.
    locked_loaded: bool,
    pub work: Work<S>,
}

impl<'w, M: Model, S: Scalar> ModeRhs<'w, M, S> {
    pub fn new(walker: &'w Walker<M>, mode: usize, legs: LegAssignment, q_locked: &[f64]) -> Self {
        let md = &walker.info.modes[mode];
        ModeRhs {
            walker,
            mode,
            legs,
            md,
            free_prefix: md.free.iter().enumerate().all(|(k, &i)| k == i),
            q_locked: q_locked.to_vec(),
            locked_loaded: false,
            work: Work::new(walker.info),
        }
    }

    /// The full coordinates whose locked entries the mode holds fixed.
    pub fn q_locked(&self) -> &[f64] {
        &self.q_locked
    }

    /// Sets the locked coordinates (from a full coordinate vector) and the leg assignment.
    pub fn set_locked(&mut self, q: &[f64], legs: LegAssignment) {
        self.q_locked.copy_from_slice(q);
        self.legs = legs;
        self.locked_loaded = false;
    }

    #[inline]
    pub fn nf(&self) -> usize {
        self.md.free.len()
    }

    /// Loads the full state from a free state (generic scalar).
    ///
    /// Free coordinates come from `y = [q_f, q̇_f]`; locked ones from the values set by
    /// [`ModeRhs::set_locked`], with zero velocity, written only after they were set.
    #[inline]
    pub fn load(&mut self, y: &[S]) {
        self.load_free(y, self.md.free.len());
    }

    /// [`ModeRhs::load`] with `nf` the mode's number of free coordinates (a constant where
    /// the caller's dimension is: [`OdeRhs::rhs_fixed`]).
    #[inline(always)]
    fn load_free(&mut self, y: &[S], nf: usize) {
        debug_assert!(
            std::ptr::eq(self.md, &self.walker.info.modes[self.mode]),
            "ModeRhs::mode changed after construction"
        );
        if !self.locked_loaded {
            self.load_locked();
        }
        let (yq, yv) = (&y[..nf], &y[nf..2 * nf]);
        // Index loops, not `zip`: the root crate is built without LTO (docs/build.md), and
        // `Zip::new` is not `#[inline]`, so a zip here would be a call per evaluation.
        if self.free_prefix {
            let (q, qd) = (&mut self.work.q[..nf], &mut self.work.qd[..nf]);
            for k in 0..nf {
                q[k] = yq[k];
                qd[k] = yv[k];
            }
            return;
        }
        let (q, qd) = (&mut self.work.q, &mut self.work.qd);
        let free = &self.md.free[..nf];
        for k in 0..nf {
            q[free[k]] = yq[k];
            qd[free[k]] = yv[k];
        }
    }

    /// The locked coordinates (and their zero velocities) into the work buffers, once after
    /// they were set.
    #[cold]
    #[inline(never)]
    fn load_locked(&mut self) {
        let (q, qd) = (&mut self.work.q, &mut self.work.qd);
        for &i in self.md.locked {
            q[i] = S::cst(self.q_locked[i]);
            qd[i] = S::zero();
        }
        self.locked_loaded = true;
    }

    /// dy = f(y) for a generic scalar ([`Walker::free_accelerations`]).
    #[inline]
    pub fn eval(&mut self, y: &[S], dy: &mut [S]) -> Result<(), DynamicsError> {
        self.eval_free(y, dy, self.md.free.len())
    }

    /// [`ModeRhs::eval`] with `nf` the mode's number of free coordinates.
    #[inline(always)]
    pub(crate) fn eval_free(
        &mut self,
        y: &[S],
        dy: &mut [S],
        nf: usize,
    ) -> Result<(), DynamicsError> {
        debug_assert_eq!(nf, self.nf());
        self.load_free(y, nf);
        let (dq, dv) = dy[..2 * nf].split_at_mut(nf);
        self.walker
            .free_accelerations(self.mode, self.legs, &mut self.work, dv)?;
        crate::linalg::copy_short(dq, &y[nf..2 * nf]);
        Ok(())
    }
}

impl<M: Model> OdeRhs for ModeRhs<'_, M, f64> {
    type Error = DynamicsError;
    fn dim(&self) -> usize {
        2 * self.nf()
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), DynamicsError> {
        self.eval(y, dy)
    }
    /// With `N` the driver's constant dimension, `nf = N / 2` is a constant too, and the
    /// copies of the free state are unrolled.
    #[inline]
    fn rhs_fixed<const N: usize>(
        &mut self,
        _t: f64,
        y: &[f64],
        dy: &mut [f64],
    ) -> Result<(), DynamicsError> {
        if N == 0 {
            return self.eval(y, dy);
        }
        // `eval_free` checks that N / 2 is the mode's number of free coordinates.
        self.eval_free(y, dy, N / 2)
    }
}

/// A right-hand side whose leading components are the free state `[q_f, q̇_f]` of a mode, so
/// that the mode's guards can be evaluated on it (a [`ModeRhs`], or the variational system
/// that carries one).
pub trait ModeGuarded {
    /// The mode's guard functions `h_k(q, q̇)` at the free state leading `y`, into `out`.
    fn guard_values(&mut self, y: &[f64], out: &mut [f64]);
    /// The mode's guard `i` alone at the free state leading `y`.
    fn guard_value(&mut self, i: usize, y: &[f64]) -> f64;
    /// Whether every side condition of guard `i` holds (is positive) at the free state leading
    /// `y`.
    fn conditions_hold(&mut self, i: usize, y: &[f64]) -> bool;
}

impl<M: Model> ModeGuarded for ModeRhs<'_, M, f64> {
    fn guard_values(&mut self, y: &[f64], out: &mut [f64]) {
        self.load(y);
        let b = self.walker.bound(self.legs);
        for (k, g) in self.md.guards.iter().enumerate() {
            out[k] = self
                .walker
                .model
                .guard(g.function, b, &self.work.q, &self.work.qd);
        }
    }
    fn guard_value(&mut self, i: usize, y: &[f64]) -> f64 {
        self.load(y);
        let b = self.walker.bound(self.legs);
        let g = &self.md.guards[i];
        self.walker
            .model
            .guard(g.function, b, &self.work.q, &self.work.qd)
    }
    fn conditions_hold(&mut self, i: usize, y: &[f64]) -> bool {
        self.load(y);
        let b = self.walker.bound(self.legs);
        let g = &self.md.guards[i];
        g.conditions.iter().all(|&c| {
            self.walker
                .model
                .condition(c, b, &self.work.q, &self.work.qd)
                > 0.0
        })
    }
}

/// Guards of one mode, as the integrator's events.
pub struct Guards {
    dirs: Vec<Direction>,
}

impl Guards {
    pub fn new<M: Model>(walker: &Walker<M>, mode: usize) -> Self {
        let g = walker.info.modes[mode].guards;
        Guards {
            dirs: g.iter().map(|g| g.direction).collect(),
        }
    }
}

impl<R: OdeRhs + ModeGuarded> EventSet<R> for Guards {
    fn count(&self) -> usize {
        self.dirs.len()
    }
    fn direction(&self, i: usize) -> Direction {
        self.dirs[i]
    }
    fn guards(&mut self, rhs: &mut R, _t: f64, y: &[f64], out: &mut [f64]) {
        rhs.guard_values(y, out);
    }
    fn guard(&mut self, rhs: &mut R, i: usize, _t: f64, y: &[f64], _scratch: &mut [f64]) -> f64 {
        rhs.guard_value(i, y)
    }
    fn accept(&mut self, rhs: &mut R, i: usize, _t: f64, y: &[f64]) -> bool {
        rhs.conditions_hold(i, y)
    }
}

/// The error of a step that ended without its section event before `max_time` had passed.
pub(crate) fn step_too_long<M: Model>(walker: &Walker<M>, step: usize, max_time: f64) -> SimError {
    let gait = walker.info.gait.expect("a [gait] section");
    let g = &walker.info.modes[gait.section.0].guards[gait.section.1];
    SimError::StepTooLong {
        step,
        max_time,
        guard: g.name.into(),
    }
}

/// `Err(SimError::Fell)` if the guard that fired at `t` stops the walker.
pub(crate) fn check_not_fallen(guard: &GuardInfo, step: usize, t: f64) -> Result<(), SimError> {
    match guard.action {
        GuardAction::Fail { message } => Err(SimError::Fell {
            step,
            t,
            message: message.into(),
        }),
        GuardAction::Transition { .. } => Ok(()),
    }
}

/// Where a trajectory segment lives: enough to rebuild full states from a free state.
pub struct Segment<'a, M: Model> {
    pub walker: &'a Walker<M>,
    pub mode: usize,
    pub legs: LegAssignment,
    pub q_locked: &'a [f64],
    pub step: usize,
}

impl<M: Model> Segment<'_, M> {
    /// Full coordinates and velocities from a free state `y = [q_f, q̇_f]`.
    pub fn full_state(&self, y: &[f64], q: &mut [f64], qd: &mut [f64]) {
        let free = self.walker.info.modes[self.mode].free;
        let nf = free.len();
        q.copy_from_slice(self.q_locked);
        qd.iter_mut().for_each(|v| *v = 0.0);
        for (k, &i) in free.iter().enumerate() {
            q[i] = y[k];
            qd[i] = y[nf + k];
        }
    }
}

/// Receives the trajectory: each accepted integrator step with its dense output, and events.
pub trait Observer<M: Model> {
    /// Whether [`Observer::segment`] wants dense output (costs three extra evaluations per
    /// DOP853 step).
    const SEGMENTS: bool = false;
    fn segment(&mut self, _seg: &Segment<'_, M>, _dense: &DenseStep) {}
    fn event(&mut self, _rec: &EventRecord) {}
}

/// Observes nothing.
pub struct Quiet;
impl<M: Model> Observer<M> for Quiet {}

/// Integrates hybrid steps.
pub struct Simulator<'w, M: Model> {
    pub walker: &'w Walker<M>,
    pub opts: SimOptions,
    solver: Solver,
    /// Per mode, the step size the controller proposed at the end of the last segment in that
    /// mode: the next segment of the same mode starts with it (no rejected first steps).
    h_hint: Vec<f64>,
    /// One right-hand side (with its work buffers) and guard set per mode, reused.
    rhs: Vec<ModeRhs<'w, M, f64>>,
    guards: Vec<Guards>,
    /// Accumulated integrator statistics.
    pub stats: ode::Stats,
}

impl<'w, M: Model> Simulator<'w, M> {
    pub fn new(walker: &'w Walker<M>, opts: SimOptions) -> Self {
        Simulator {
            walker,
            opts,
            solver: Solver::new(2 * walker.nq()),
            h_hint: vec![f64::NAN; walker.info.modes.len()],
            rhs: (0..walker.info.modes.len())
                .map(|m| ModeRhs::new(walker, m, LegAssignment::A_STANCE, &walker.guess_q))
                .collect(),
            guards: (0..walker.info.modes.len())
                .map(|m| Guards::new(walker, m))
                .collect(),
            stats: ode::Stats::default(),
        }
    }

    fn max_step_time(&self) -> f64 {
        self.opts.step_time_limit(self.walker.info)
    }

    /// Runs from `state` until the gait's section event (one step), recording every event.
    pub fn step<O: Observer<M>>(
        &mut self,
        state: &mut HybridState,
        obs: &mut O,
    ) -> Result<Vec<EventRecord>, SimError> {
        let gait = self
            .walker
            .info
            .gait
            .expect("stepping needs a [gait] section");
        let t_limit = state.t + self.max_step_time();
        let mut events = Vec::new();
        loop {
            let rec = self.run_mode(state, t_limit, obs)?;
            let done = (rec.mode, rec.guard) == gait.section;
            obs.event(&rec);
            events.push(rec);
            if done {
                state.step += 1;
                return Ok(events);
            }
        }
    }

    /// Integrates the current mode until a guard fires (or `t_limit`), applies its transition.
    pub fn run_mode<O: Observer<M>>(
        &mut self,
        state: &mut HybridState,
        t_limit: f64,
        obs: &mut O,
    ) -> Result<EventRecord, SimError> {
        let w = self.walker;
        let info = w.info;
        let md = &info.modes[state.mode];
        let nf = md.free.len();
        let rhs = &mut self.rhs[state.mode];
        rhs.set_locked(&state.q, state.legs);
        let guards = &mut self.guards[state.mode];
        let mut y = vec![0.0; 2 * nf];
        for (k, &i) in md.free.iter().enumerate() {
            y[k] = state.q[i];
            y[nf + k] = state.qd[i];
        }
        let step_idx = state.step;
        let hint = self.h_hint[state.mode];
        let mut ode_opts = self.opts.ode.clone();
        if ode_opts.h0.is_none() && hint.is_finite() && hint > 0.0 {
            ode_opts.h0 = Some(hint);
        }
        let out = if O::SEGMENTS {
            let seg = Segment {
                walker: w,
                mode: state.mode,
                legs: state.legs,
                q_locked: &state.q,
                step: step_idx,
            };
            let mut cb = |d: &DenseStep| obs.segment(&seg, d);
            self.solver
                .integrate(rhs, guards, state.t, &y, t_limit, &ode_opts, Some(&mut cb))
        } else {
            self.solver
                .integrate(rhs, guards, state.t, &y, t_limit, &ode_opts, None)
        };
        let out = out.map_err(|e| SimError::integrating(state.t, md.name, e))?;
        add_stats(&mut self.stats, &out.stats);
        if out.h_next.is_finite() && out.h_next > 0.0 {
            self.h_hint[state.mode] = out.h_next;
        }
        let Some(hit) = out.event else {
            return Err(step_too_long(w, state.step, self.max_step_time()));
        };
        apply_event(w, rhs, state, hit.index, hit.t, &out.y)
    }

    /// Values of the constraints of `mode` at `q` (held from now on).
    pub fn anchors(&self, mode: usize, legs: LegAssignment, q: &[f64]) -> Vec<f64> {
        mode_anchors(self.walker, mode, legs, q)
    }
}

/// Values of the constraints of `mode` at `q` (stacked rows).
pub(crate) fn mode_anchors<M: Model>(
    walker: &Walker<M>,
    mode: usize,
    legs: LegAssignment,
    q: &[f64],
) -> Vec<f64> {
    let info = walker.info;
    let mut v = Vec::new();
    for &c in info.modes[mode].constraints {
        let mut buf = vec![0.0; info.constraints[c].rows];
        walker.model.constraint(c, walker.bound(legs), q, &mut buf);
        v.extend(buf);
    }
    v
}

/// The end of a mode's integration at the located, accepted crossing of its guard `index` at
/// time `t`, free state `y`: a failing guard is the error ([`SimError::Fell`]); otherwise the
/// transition ([`Walker::transition`]) is applied to `state` and the event recorded (shared
/// by [`Simulator::run_mode`] and the batch simulator).
pub(crate) fn apply_event<M: Model>(
    w: &Walker<M>,
    rhs: &mut ModeRhs<'_, M, f64>,
    state: &mut HybridState,
    index: usize,
    t: f64,
    y: &[f64],
) -> Result<EventRecord, SimError> {
    let md = &w.info.modes[state.mode];
    // Full pre-event state.
    rhs.load(y);
    let q_minus = rhs.work.q.clone();
    let qd_minus = rhs.work.qd.clone();
    let guard = &md.guards[index];
    check_not_fallen(guard, state.step, t)?;
    let (ke_minus, _) = w.energies(state.legs, &q_minus, &qd_minus);
    let (next, legs_after) = w
        .transition(state.mode, index, state.legs, &mut rhs.work)
        .map_err(|source| SimError::Reset {
            reset: guard.name.into(),
            source,
        })?;
    let q_plus = rhs.work.q.clone();
    let qd_plus = rhs.work.qd.clone();
    let contact_impulse = rhs.work.lambda[..rhs.work.impulse_rows].to_vec();
    let (ke_plus, _) = w.energies(legs_after, &q_plus, &qd_plus);
    let rec = EventRecord {
        t,
        step: state.step,
        mode: state.mode,
        guard: index,
        legs: state.legs,
        q_minus,
        qd_minus,
        q_plus: q_plus.clone(),
        qd_plus: qd_plus.clone(),
        next_mode: next,
        legs_after,
        ke_minus,
        ke_plus,
        contact_impulse,
    };
    state.t = t;
    state.mode = next;
    state.legs = legs_after;
    state.q = q_plus;
    state.qd = qd_plus;
    state.anchors = mode_anchors(w, next, legs_after, &state.q);
    Ok(rec)
}

fn add_stats(a: &mut ode::Stats, b: &ode::Stats) {
    a.steps += b.steps;
    a.rejected += b.rejected;
    a.rhs_evals += b.rhs_evals;
    a.guard_evals += b.guard_evals;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{self, ALPHA, RimlessWheel, after_touchdown, close, wheel};

    /// Total energy at every dense-output sample of the trajectory.
    struct EnergyProbe<'w> {
        walker: &'w Walker<RimlessWheel>,
        energies: Vec<f64>,
    }
    impl Observer<RimlessWheel> for EnergyProbe<'_> {
        const SEGMENTS: bool = true;
        fn segment(&mut self, seg: &Segment<'_, RimlessWheel>, dense: &DenseStep) {
            let (mut y, mut q, mut qd) = (vec![0.0; dense.dim()], vec![0.0; 3], vec![0.0; 3]);
            for k in 0..=4 {
                let t = dense.t0() + (dense.t1() - dense.t0()) * k as f64 / 4.0;
                dense.eval(t, &mut y);
                seg.full_state(&y, &mut q, &mut qd);
                let (ke, pe) = self.walker.energies(seg.legs, &q, &qd);
                self.energies.push(ke + pe);
            }
        }
    }

    /// The touchdown guard fires at θ = α after `∫ dθ / θ̇` (quadrature of the energy
    /// integral), the energy is conserved until then, and the impact keeps the fraction η² of
    /// the kinetic energy ([`crate::testing`]).
    #[test]
    fn one_step_of_the_rimless_wheel() {
        let (w, b) = (testing::walker(), wheel());
        let omega = 1.7;
        let mut state = after_touchdown(omega);
        let (ke0, pe0) = w.energies(state.legs, &state.q, &state.qd);
        let mut sim = Simulator::new(&w, SimOptions::default());
        let mut probe = EnergyProbe {
            walker: &w,
            energies: vec![],
        };
        let events = sim.step(&mut state, &mut probe).unwrap();
        assert_eq!(events.len(), 1);
        let ev = &events[0];
        assert_eq!((ev.mode, ev.guard, ev.next_mode, ev.step), (0, 0, 0, 0));
        assert_eq!(state.step, 1);
        let t_closed_form = b.step_time(-ALPHA, omega, 4000);
        assert!(
            close(ev.t, t_closed_form, 1e-9),
            "{} vs {t_closed_form}",
            ev.t
        );
        assert!((ev.q_minus[2] - ALPHA).abs() < 1e-11, "{:?}", ev.q_minus);
        assert!(RimlessWheel.guard(0, &b, &ev.q_minus, &ev.qd_minus).abs() < 1e-11);
        assert!(probe.energies.len() > 4);
        for e in &probe.energies {
            assert!(close(*e, ke0 + pe0, 1e-9), "{e} vs {}", ke0 + pe0);
        }
        let pe_minus = w.energies(ev.legs, &ev.q_minus, &ev.qd_minus).1;
        assert!(close(ev.ke_minus + pe_minus, ke0 + pe0, 1e-9));
        assert!(close(ev.ke_plus / ev.ke_minus, b.eta().powi(2), 1e-12));
        assert!(close(state.qd[2], b.eta() * ev.qd_minus[2], 1e-12));
        assert!((state.q[2] + ALPHA).abs() < 1e-11);
        assert!(ev.contact_impulse.is_empty());
    }

    /// Without the speed to pass over the vertical the wheel rolls back until its hub hits the
    /// slope: the failing guard ends the run.
    #[test]
    fn rolling_back_is_a_fall() {
        let w = testing::walker();
        let mut state = after_touchdown(0.0);
        let mut sim = Simulator::new(&w, SimOptions::default());
        let e = sim.step(&mut state, &mut Quiet).unwrap_err();
        let SimError::Fell { step, t, message } = &e else {
            panic!("{e:?}")
        };
        assert_eq!((*step, message.as_str()), (0, "the hub touched the slope"));
        assert!(*t > 0.0);
        assert_eq!(
            e.to_string(),
            format!("the walker fell at step 0 (t = {t:.4} s): the hub touched the slope")
        );
    }

    #[test]
    fn a_step_longer_than_the_limit_is_an_error() {
        let w = testing::walker();
        let opts = SimOptions {
            max_step_time: Some(0.01),
            ..SimOptions::default()
        };
        let e = Simulator::new(&w, opts)
            .step(&mut after_touchdown(1.7), &mut Quiet)
            .unwrap_err();
        assert_eq!(
            e,
            SimError::StepTooLong {
                step: 0,
                max_time: 0.01,
                guard: "touchdown".into()
            }
        );
    }

    /// The guards of a mode use the directions of the model's guards.
    #[test]
    fn guards_follow_the_model() {
        let w = testing::walker();
        let g = Guards::new(&w, 0);
        let mut rhs: ModeRhs<'_, RimlessWheel> =
            ModeRhs::new(&w, 0, LegAssignment::A_STANCE, &[0.0; 3]);
        assert_eq!(EventSet::<ModeRhs<'_, RimlessWheel>>::count(&g), 2);
        assert_eq!(
            EventSet::<ModeRhs<'_, RimlessWheel>>::direction(&g, 0),
            Direction::Falling
        );
        let mut out = [0.0; 2];
        rhs.guard_values(&[ALPHA, 1.0], &mut out);
        assert!(
            out[0].abs() < 1e-15 && close(out[1], ALPHA.cos(), 1e-15),
            "{out:?}"
        );
        assert!(rhs.conditions_hold(0, &[ALPHA, 1.0]));
    }
}

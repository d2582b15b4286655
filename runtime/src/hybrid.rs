//! Hybrid execution: integrate a mode until one of its guards fires, apply the transition,
//! continue; one *step* runs from the gait's section event to the next.

use crate::error::{DynamicsError, SimError};
use crate::model::{Crossing, GuardAction, LegAssignment, Model};
use crate::ode::{self, DenseStep, Direction, EventSet, IntegrateError, OdeRhs, Solver};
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

/// The ODE of one mode in the free state `y = [q_f, q̇_f]`.
pub struct ModeRhs<'w, M: Model, S: Scalar = f64> {
    pub walker: &'w Walker<M>,
    pub mode: usize,
    pub legs: LegAssignment,
    /// Full coordinates: locked entries hold their values.
    pub q_locked: Vec<f64>,
    pub work: Work<S>,
}

impl<'w, M: Model, S: Scalar> ModeRhs<'w, M, S> {
    pub fn new(walker: &'w Walker<M>, mode: usize, legs: LegAssignment, q_locked: &[f64]) -> Self {
        ModeRhs {
            walker,
            mode,
            legs,
            q_locked: q_locked.to_vec(),
            work: Work::new(walker.info),
        }
    }

    pub fn nf(&self) -> usize {
        self.walker.info.modes[self.mode].free.len()
    }

    /// Loads the full state from a free state (generic scalar).
    pub fn load(&mut self, y: &[S]) {
        let free = self.walker.info.modes[self.mode].free;
        let nf = free.len();
        for (i, q) in self.work.q.iter_mut().enumerate() {
            *q = S::cst(self.q_locked[i]);
        }
        for v in self.work.qd.iter_mut() {
            *v = S::zero();
        }
        for (k, &i) in free.iter().enumerate() {
            self.work.q[i] = y[k];
            self.work.qd[i] = y[nf + k];
        }
    }

    /// dy = f(y) for a generic scalar.
    pub fn eval(&mut self, y: &[S], dy: &mut [S]) -> Result<(), DynamicsError> {
        self.load(y);
        self.walker
            .accelerations(self.mode, self.legs, &mut self.work)?;
        let free = self.walker.info.modes[self.mode].free;
        let nf = free.len();
        for (k, &i) in free.iter().enumerate() {
            dy[k] = y[nf + k];
            dy[nf + k] = self.work.qdd[i];
        }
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
}

fn direction(c: Crossing) -> Direction {
    match c {
        Crossing::Rising => Direction::Rising,
        Crossing::Falling => Direction::Falling,
        Crossing::Either => Direction::Either,
    }
}

/// Guards of the current mode of a [`ModeRhs`].
pub struct Guards {
    n: usize,
    dirs: Vec<Direction>,
}

impl Guards {
    pub fn new<M: Model>(walker: &Walker<M>, mode: usize) -> Self {
        let g = walker.info.modes[mode].guards;
        Guards {
            n: g.len(),
            dirs: g.iter().map(|g| direction(g.direction)).collect(),
        }
    }
}

impl<'w, M: Model> EventSet<ModeRhs<'w, M, f64>> for Guards {
    fn count(&self) -> usize {
        self.n
    }
    fn direction(&self, i: usize) -> Direction {
        self.dirs[i]
    }
    fn guards(&mut self, rhs: &mut ModeRhs<'w, M, f64>, _t: f64, y: &[f64], out: &mut [f64]) {
        rhs.load(y);
        let info = rhs.walker.info;
        let b = rhs.walker.bound(rhs.legs);
        for (k, g) in info.modes[rhs.mode].guards.iter().enumerate() {
            out[k] = rhs
                .walker
                .model
                .guard(g.function, b, &rhs.work.q, &rhs.work.qd);
        }
    }
    fn accept(&mut self, rhs: &mut ModeRhs<'w, M, f64>, i: usize, _t: f64, y: &[f64]) -> bool {
        rhs.load(y);
        let info = rhs.walker.info;
        let b = rhs.walker.bound(rhs.legs);
        let g = &info.modes[rhs.mode].guards[i];
        g.conditions
            .iter()
            .all(|&c| rhs.walker.model.condition(c, b, &rhs.work.q, &rhs.work.qd) > 0.0)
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
                .map(|m| ModeRhs::new(walker, m, LegAssignment::A_STANCE, walker.info.guess_q))
                .collect(),
            guards: (0..walker.info.modes.len())
                .map(|m| Guards::new(walker, m))
                .collect(),
            stats: ode::Stats::default(),
        }
    }

    fn max_step_time(&self) -> f64 {
        self.opts
            .max_step_time
            .or(self.walker.info.gait.map(|g| g.max_step_time))
            .unwrap_or(f64::INFINITY)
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
        rhs.legs = state.legs;
        rhs.q_locked.copy_from_slice(&state.q);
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
        let out = out.map_err(|e| match e {
            IntegrateError::Rhs { t, source } => SimError::Dynamics {
                t,
                mode: md.name.into(),
                source,
            },
            other => SimError::Integrate {
                t: state.t,
                mode: md.name.into(),
                message: other.to_string(),
            },
        })?;
        add_stats(&mut self.stats, &out.stats);
        if out.h_next.is_finite() && out.h_next > 0.0 {
            self.h_hint[state.mode] = out.h_next;
        }
        let Some(hit) = out.event else {
            let gait = info.gait.expect("gait");
            let g = &info.modes[gait.section.0].guards[gait.section.1];
            return Err(SimError::StepTooLong {
                step: state.step,
                max_time: self.max_step_time(),
                guard: g.name.into(),
            });
        };
        // Full pre-event state.
        rhs.load(&out.y);
        let q_minus = rhs.work.q.clone();
        let qd_minus = rhs.work.qd.clone();
        let guard = &md.guards[hit.index];
        if let GuardAction::Fail { message } = guard.action {
            return Err(SimError::Fell {
                step: state.step,
                t: hit.t,
                message: message.into(),
            });
        }
        let (ke_minus, _) = w.energies(state.legs, &q_minus, &qd_minus);
        let (next, legs_after) = w
            .transition(state.mode, hit.index, state.legs, &mut rhs.work)
            .map_err(|message| SimError::Reset {
                reset: guard.name.into(),
                message,
            })?;
        let q_plus = rhs.work.q.clone();
        let qd_plus = rhs.work.qd.clone();
        let contact_impulse = rhs.work.lambda[..rhs.work.impulse_rows].to_vec();
        let (ke_plus, _) = w.energies(legs_after, &q_plus, &qd_plus);
        let rec = EventRecord {
            t: hit.t,
            step: state.step,
            mode: state.mode,
            guard: hit.index,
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
        state.t = hit.t;
        state.mode = next;
        state.legs = legs_after;
        state.q = q_plus;
        state.qd = qd_plus;
        state.anchors = self.anchors(next, legs_after, &state.q);
        Ok(rec)
    }

    /// Values of the constraints of `mode` at `q` (held from now on).
    pub fn anchors(&self, mode: usize, legs: LegAssignment, q: &[f64]) -> Vec<f64> {
        let info = self.walker.info;
        let mut v = Vec::new();
        for &c in info.modes[mode].constraints {
            let mut buf = vec![0.0; info.constraints[c].rows];
            self.walker
                .model
                .constraint(c, self.walker.bound(legs), q, &mut buf);
            v.extend(buf);
        }
        v
    }
}

fn add_stats(a: &mut ode::Stats, b: &ode::Stats) {
    a.steps += b.steps;
    a.rejected += b.rejected;
    a.rhs_evals += b.rhs_evals;
    a.guard_evals += b.guard_evals;
}

//! Batched walkers (issue 12, item 2): many walkers of one model and one parameter set, from
//! different initial states, advanced step by step (heel strike to heel strike) with the
//! semantics of [`Simulator::step`](crate::hybrid::Simulator::step): guards, side conditions
//! that veto a crossing, resets, the step-time limit, falls as errors.
//!
//! # Design
//! DOP853 (`ode::dop853`, Hairer's `dop853.f`) in lockstep over `L` lanes ([`Lanes`]): every
//! lane has its own time, step size, error norm, accept/reject decision and controller state
//! (the scalar integrator's `Control`), and all lanes evaluate stage `s` of their trial step at
//! the same time, so the generated equations of motion run once per stage for `L` walkers.
//! The stage combination `y + h Σ a_sj k_j` and the error norm are lane-wise vector loops over
//! a structure of arrays. The evaluation groups the lanes by mode (and by leg assignment when
//! the two legs' bound parameters differ): an unconstrained mode runs
//! [`Model::mode_dynamics`] in lanes and the lane-wise LDLᵀ solve ([`solve`]) of
//! `M_ff q̈_f = −h_f` (thesis 3.18); a mode with constraints is evaluated per lane by the
//! scalar [`ModeRhs`] (the KKT system, thesis 5.23–5.24). Lanes outside a group hold a copy
//! of a member's state during the group's evaluation, and their results are discarded.
//!
//! The guards at a trial's end are evaluated in lanes too, with its FSAL stage (the state is
//! loaded for it already), and each lane's accepted step tests them for a sign change; a step
//! without one never leaves the lanes. Everything else that happens once per segment or per
//! bracketing step is the scalar code path, per lane: the start of a mode (f(t₀, y₀), the
//! guards' initial signs, the step-size hint or Hairer's initial step), the dense output of a
//! bracketing step, Brent's method and
//! [`EventSet::accept`](crate::ode::EventSet::accept) (the scalar `locate_in_step`; the
//! whole `step_events` in a constrained mode or with interior guard samples), the reset and
//! the transition ([`Walker::transition`]).
//!
//! A queue feeds the lanes: a lane whose task finished (the caller said stop after a step,
//! or the walker fell or failed) takes the next task at once. Each task starts with the
//! step-size hints of a fresh scalar [`Simulator`](crate::hybrid::Simulator) (none: Hairer's
//! initial step in every mode's first segment), and lanes are independent, so a task's
//! numbers do not depend on which lane or batch it ran in, nor on its neighbours. They differ
//! from the scalar simulator's only through `sin`/`cos` ([`crate::lanes`]: within an ulp or
//! two of libm's), by far less than the integration tolerance.
//!
//! Only DOP853 is batched ([`BatchError::Method`]).

mod solve;

pub use solve::ldlt_solve_lanes;

use crate::error::{DynamicsError, SimError};
use crate::hybrid::{
    EventRecord, Guards, HybridState, ModeRhs, SimOptions, apply_event, step_too_long,
};
use crate::lanes::Lanes;
use crate::model::{LegAssignment, Model};
use crate::ode::dop853::{A, BHH, C, ER};
use crate::ode::{
    self, Control, Dop853, IntegrateError, Method, Scheme, Setup, Solver, Stats, dim, events,
};
use crate::simd;
use crate::walker::Walker;

/// What the caller wants after a completed step of a task.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    Continue,
    Stop,
}

/// How a task ended: its last state (after its last completed step, or where it failed) and
/// the error that stopped it, if any.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskEnd {
    pub task: usize,
    pub state: HybridState,
    pub error: Option<SimError>,
}

/// Settings the batch simulator cannot honour.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BatchError {
    #[error("the batch simulator integrates with DOP853 only, not {method:?}")]
    Method { method: Method },
    #[error("the model `{model}` has no [gait] section: there are no steps to batch")]
    NoGait { model: &'static str },
}

/// The scalar side of one busy lane: its task, hybrid state and integrator state.
struct Lane {
    task: usize,
    state: HybridState,
    /// Per mode, the step size the controller proposed at the end of the last segment in that
    /// mode (as the scalar simulator's hint).
    h_hint: Vec<f64>,
    /// End of the current step's time window (`max_step_time` after its start).
    t_limit: f64,
    solver: Solver,
    setup: Setup,
    ctl: Control,
    /// End of the current trial step and whether it is clipped to `t_limit`.
    t1: f64,
    last: bool,
    /// State dimension `2 n_f` of the current mode.
    n: usize,
    /// Set when a stage evaluation failed in the current trial (with its time).
    failed: Option<(f64, DynamicsError)>,
    /// Error norm of the current trial.
    err: f64,
    /// The failure of the controller's `next_trial` (too many steps, a step size that
    /// underflows), which ends the task.
    refused: Option<IntegrateError<DynamicsError>>,
}

/// Advances batches of walkers of one model and one parameter set ([module docs](self)).
pub struct BatchSimulator<'w, M: Model, const L: usize> {
    pub walker: &'w Walker<M>,
    pub opts: SimOptions,
    /// Scalar right-hand sides and guard sets, one per mode (reset for each use by a lane).
    rhs: Vec<ModeRhs<'w, M, f64>>,
    guards: Vec<Guards>,
    slots: Vec<Option<Lane>>,
    /// Whether both leg assignments bind the same parameter values (one evaluation serves
    /// lanes of either).
    same_bound: bool,
    /// Largest state dimension over the modes.
    dim: usize,
    y: Vec<Lanes<L>>,
    y1: Vec<Lanes<L>>,
    ytmp: Vec<Lanes<L>>,
    /// Stages 0..=12, stage-major: `k[s * dim + i]`.
    k: Vec<Lanes<L>>,
    h: Lanes<L>,
    q: Vec<Lanes<L>>,
    qd: Vec<Lanes<L>>,
    /// Per lane the full coordinates at the start of its segment (the locked values).
    ql: Vec<Lanes<L>>,
    m: Vec<Lanes<L>>,
    hf: Vec<Lanes<L>>,
    /// The guards of each lane's mode at the end of its accepted trial, evaluated in lanes
    /// with the FSAL stage (`g_end[k]`: the mode's guard `k`), where `g_ready` says so.
    g_end: Vec<Lanes<L>>,
    g_ready: [bool; L],
    /// Scratch free states of one lane.
    ys: Vec<f64>,
    dys: Vec<f64>,
    /// Accumulated integrator statistics over every task (`rhs_evals` counts walker
    /// evaluations, one per lane).
    pub stats: Stats,
}

/// Which of the SoA state vectors a stage evaluates.
#[derive(Clone, Copy)]
enum Src {
    Ytmp,
    Y1,
}

impl<'w, M: Model, const L: usize> BatchSimulator<'w, M, L> {
    pub fn new(walker: &'w Walker<M>, opts: SimOptions) -> Result<Self, BatchError> {
        if opts.ode.method != Method::Dop853 {
            return Err(BatchError::Method {
                method: opts.ode.method,
            });
        }
        let info = walker.info;
        if info.gait.is_none() {
            return Err(BatchError::NoGait { model: info.name });
        }
        let nq = info.nq();
        let dim = info
            .modes
            .iter()
            .map(|m| 2 * m.free.len())
            .max()
            .unwrap_or(0);
        let z = Lanes::splat(0.0);
        let max_guards = info.modes.iter().map(|m| m.guards.len()).max().unwrap_or(0);
        let same_bound = format!("{:?}", walker.bound(LegAssignment::A_STANCE))
            == format!("{:?}", walker.bound(LegAssignment::B_STANCE));
        Ok(BatchSimulator {
            walker,
            opts,
            rhs: (0..info.modes.len())
                .map(|m| ModeRhs::new(walker, m, LegAssignment::A_STANCE, &walker.guess_q))
                .collect(),
            guards: (0..info.modes.len())
                .map(|m| Guards::new(walker, m))
                .collect(),
            slots: (0..L).map(|_| None).collect(),
            same_bound,
            dim,
            y: vec![z; dim],
            y1: vec![z; dim],
            ytmp: vec![z; dim],
            k: vec![z; 13 * dim],
            h: z,
            q: vec![z; nq],
            qd: vec![z; nq],
            ql: vec![z; nq],
            m: vec![z; nq * nq],
            hf: vec![z; nq],
            g_end: vec![z; max_guards],
            g_ready: [false; L],
            ys: vec![0.0; dim],
            dys: vec![0.0; dim],
            stats: Stats::default(),
        })
    }

    /// Runs every task (task `i` starts at `starts[i]`, a state just after a section event)
    /// step by step until `on_step` — called after each completed step with the task and its
    /// state — says [`Flow::Stop`], or the walker fails. Returns the ends in task order.
    pub fn run(
        &mut self,
        starts: &[HybridState],
        mut on_step: impl FnMut(usize, &HybridState) -> Flow,
    ) -> Vec<TaskEnd> {
        let mut ends: Vec<Option<TaskEnd>> = vec![None; starts.len()];
        let mut next = 0;
        loop {
            for l in 0..L {
                while self.slots[l].is_none() && next < starts.len() {
                    let task = next;
                    next += 1;
                    if let Err(e) = self.begin(l, task, starts[task].clone()) {
                        ends[task] = Some(*e);
                    }
                }
            }
            if self.slots.iter().all(Option::is_none) {
                break;
            }
            self.trial();
            for l in 0..L {
                if self.slots[l].is_some()
                    && let Some(end) = self.after_trial(l, &mut on_step)
                {
                    self.slots[l] = None;
                    let task = end.task;
                    ends[task] = Some(end);
                }
            }
        }
        ends.into_iter()
            .map(|e| e.expect("every task ran"))
            .collect()
    }

    /// Puts task `task` into the free lane `l` and starts its first segment.
    fn begin(&mut self, l: usize, task: usize, state: HybridState) -> Result<(), Box<TaskEnd>> {
        let nmodes = self.walker.info.modes.len();
        let t_limit = state.t + self.opts.step_time_limit(self.walker.info);
        let t0 = state.t;
        self.slots[l] = Some(Lane {
            task,
            state,
            h_hint: vec![f64::NAN; nmodes],
            t_limit,
            solver: Solver::new(self.dim),
            setup: Setup::new(&self.opts.ode, 0, 0, 0, t0, t_limit),
            ctl: Control::new::<Dop853>(t0, 0.0),
            t1: t0,
            last: false,
            n: 0,
            failed: None,
            err: 0.0,
            refused: None,
        });
        self.start_segment(l)
            .map_err(|e| Box::new(self.end(l, Some(e))))
    }

    /// Ends the task of lane `l` (the lane is freed by the caller).
    fn end(&mut self, l: usize, error: Option<SimError>) -> TaskEnd {
        let lane = self.slots[l].take().expect("a busy lane");
        TaskEnd {
            task: lane.task,
            state: lane.state,
            error,
        }
    }

    /// The start of a mode's integration in lane `l` (the scalar `run_mode` and `start`):
    /// f(t₀, y₀), the guards' signs, the first step size.
    fn start_segment(&mut self, l: usize) -> Result<(), SimError> {
        let w = self.walker;
        let lane = self.slots[l].as_mut().expect("a busy lane");
        let st = &lane.state;
        let md = &w.info.modes[st.mode];
        let nf = md.free.len();
        let n = 2 * nf;
        let rhs = &mut self.rhs[st.mode];
        rhs.set_locked(&st.q, st.legs);
        let guards = &mut self.guards[st.mode];
        let y0: Vec<f64> = md
            .free
            .iter()
            .map(|&i| st.q[i])
            .chain(md.free.iter().map(|&i| st.qd[i]))
            .collect();
        let hint = lane.h_hint[st.mode];
        let mut ode_opts = self.opts.ode.clone();
        if ode_opts.h0.is_none() && hint.is_finite() && hint > 0.0 {
            ode_opts.h0 = Some(hint);
        }
        let ne = md.guards.len();
        let m = if ne > 0 { ode_opts.guard_samples } else { 0 };
        let fail = |e| SimError::integrating(st.t, md.name, e);
        if ode::trivial::<DynamicsError>(st.t, &y0, lane.t_limit)
            .map_err(fail)?
            .is_some()
        {
            return Err(step_too_long(w, st.step, self.opts.step_time_limit(w.info)));
        }
        lane.solver.reserve(n, ne, m + 2);
        lane.setup = Setup::new(&ode_opts, n, ne, m, st.t, lane.t_limit);
        let mut b = lane.solver.buffers::<Dop853>(n, ne, m + 2);
        let h = ode::start::<Dop853, _, _>(
            rhs,
            guards,
            &lane.setup,
            &mut b,
            &ode_opts,
            st.t,
            &y0,
            &mut self.stats,
        )
        .map_err(fail)?;
        lane.ctl = Control::new::<Dop853>(st.t, h);
        lane.n = n;
        for (i, &q) in st.q.iter().enumerate() {
            self.ql[i].0[l] = q;
        }
        for i in 0..n {
            self.y[i].0[l] = b.y[i];
            self.k[i].0[l] = b.k[i];
        }
        Ok(())
    }

    /// One trial step in every busy lane, in lockstep: the next step size (the controller's
    /// `next_trial`), stages 1..=11, the 8th-order solution, the error norm, and the FSAL stage
    /// f(t₁, y₁) where the error test passed. For a [`Model::WIDE_BATCH`] model (the
    /// commands' `DynModel`) compiled also for AVX2 and AVX-512, and the processor's widest
    /// runs ([`crate::simd`]; the same bits in each copy).
    fn trial(&mut self) {
        if M::WIDE_BATCH {
            match simd::current() {
                #[cfg(target_arch = "x86_64")]
                // SAFETY: `current` names an instruction set the processor has.
                simd::Isa::Avx512 => unsafe { self.trial_avx512() },
                #[cfg(target_arch = "x86_64")]
                // SAFETY: as above.
                simd::Isa::Avx2 => unsafe { self.trial_avx2() },
                _ => self.trial_lanes(),
            }
        } else {
            self.trial_lanes()
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512dq,avx512vl")]
    fn trial_avx512(&mut self) {
        self.trial_lanes()
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn trial_avx2(&mut self) {
        self.trial_lanes()
    }

    /// [`BatchSimulator::trial`]'s body.
    #[allow(clippy::needless_range_loop)] // the index is the stage, component or lane
    #[inline(always)]
    fn trial_lanes(&mut self) {
        let mut busy = [false; L];
        self.g_ready = [false; L];
        for (l, slot) in self.slots.iter_mut().enumerate() {
            if let Some(lane) = slot {
                lane.failed = None;
                lane.err = f64::NAN;
                match lane
                    .ctl
                    .next_trial::<DynamicsError>(&lane.setup, self.opts.ode.max_steps)
                {
                    Ok((t1, last)) => {
                        lane.t1 = t1;
                        lane.last = last;
                        self.h.0[l] = lane.ctl.h;
                        busy[l] = true;
                    }
                    Err(e) => lane.refused = Some(e),
                }
            }
        }
        // Compiled for the dimensions of one to four free coordinates, as the scalar driver
        // (`ode::Solver::integrate`).
        match self.dim {
            2 => self.stages::<2>(busy),
            4 => self.stages::<4>(busy),
            6 => self.stages::<6>(busy),
            8 => self.stages::<8>(busy),
            _ => self.stages::<0>(busy),
        }
    }

    /// [`BatchSimulator::trial`]'s stages, error norms and FSAL stage for the largest state
    /// dimension `D` over the modes (0: a run-time value).
    #[inline(always)]
    fn stages<const D: usize>(&mut self, mut busy: [bool; L]) {
        let dim = dim::<D>(self.dim);
        for s in 1..12 {
            combine(&mut self.ytmp, &self.y, self.h, A[s], &self.k, dim);
            self.eval_stage::<D>(s, Src::Ytmp, &mut busy);
        }
        combine(&mut self.y1, &self.y, self.h, A[12], &self.k, dim);
        self.error_norms::<D>(&busy);
        for (l, b) in busy.iter_mut().enumerate() {
            let lane = self.slots[l].as_ref();
            *b = *b && lane.is_some_and(|ln| ln.err.is_finite() && ln.err <= 1.0);
        }
        self.eval_stage::<D>(12, Src::Y1, &mut busy);
    }

    /// The scaled error norm of each busy lane's trial (`Dop853::attempt`'s, lane-wise over
    /// the lane's own error-controlled components), into the lane.
    #[allow(clippy::needless_range_loop)] // the index is the stage, component or lane
    #[inline(always)]
    fn error_norms<const D: usize>(&mut self, busy: &[bool; L]) {
        let dim = dim::<D>(self.dim);
        let (y, y1, k) = (&self.y[..dim], &self.y1[..dim], &self.k[..13 * dim]);
        let (mut err5, mut err3) = (Lanes::<L>::splat(0.0), Lanes::<L>::splat(0.0));
        let mut nerr = [0usize; L];
        for (l, slot) in self.slots.iter().enumerate() {
            if let (Some(lane), true) = (slot, busy[l]) {
                nerr[l] = lane.setup.tol.nerr;
            }
        }
        let (atol, rtol) = (self.opts.ode.atol, self.opts.ode.rtol);
        for i in 0..dim {
            let sk = y[i].zip(y1[i], |a, b| atol + rtol * a.abs().max(b.abs()));
            let mut e3 = Lanes::splat(0.0);
            for &(j, b) in A[12] {
                e3 += k[j * dim + i] * b;
            }
            for &(j, w) in &BHH {
                e3 -= k[j * dim + i] * w;
            }
            let mut e5 = Lanes::splat(0.0);
            for &(j, w) in &ER {
                e5 += k[j * dim + i] * w;
            }
            let (r3, r5) = (e3 / sk, e5 / sk);
            for l in 0..L {
                if i < nerr[l] {
                    err3.0[l] += r3.0[l] * r3.0[l];
                    err5.0[l] += r5.0[l] * r5.0[l];
                }
            }
        }
        for (l, slot) in self.slots.iter_mut().enumerate() {
            let Some(lane) = slot else { continue };
            if !busy[l] || lane.failed.is_some() {
                continue;
            }
            lane.err = if nerr[l] == 0 {
                0.0
            } else {
                let mut deno = err5.0[l] + 0.01 * err3.0[l];
                if deno <= 0.0 {
                    deno = 1.0;
                }
                self.h.0[l].abs() * err5.0[l] * (1.0 / (nerr[l] as f64 * deno)).sqrt()
            };
        }
    }

    /// Stage `s` of every busy lane from the state `src`, grouped by mode (and leg assignment
    /// where the legs' parameters differ). A lane whose evaluation fails records the error
    /// and leaves `busy`.
    #[inline(always)]
    fn eval_stage<const D: usize>(&mut self, s: usize, src: Src, busy: &mut [bool; L]) {
        let mut done = [false; L];
        for l in 0..L {
            if !busy[l] || done[l] {
                continue;
            }
            let (mode, legs) = {
                let st = &self.slots[l].as_ref().expect("a busy lane").state;
                (st.mode, st.legs)
            };
            let mut group = [false; L];
            for (j, slot) in self.slots.iter().enumerate() {
                if let (Some(lane), true) = (slot, busy[j] && !done[j]) {
                    group[j] =
                        lane.state.mode == mode && (self.same_bound || lane.state.legs == legs);
                }
            }
            for j in 0..L {
                done[j] |= group[j];
            }
            self.stats.rhs_evals += group.iter().filter(|&&g| g).count();
            if self.walker.info.modes[mode].constraints.is_empty() {
                self.eval_group::<D>(s, src, mode, legs, &group, busy);
            } else {
                self.eval_scalar(s, src, mode, &group, busy);
            }
        }
    }

    /// Stage `s` of the lanes in `group` (an unconstrained `mode`) through
    /// the generated reduced dynamics in lanes and the lane-wise solve.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn eval_group<const D: usize>(
        &mut self,
        s: usize,
        src: Src,
        mode: usize,
        legs: LegAssignment,
        group: &[bool; L],
        busy: &mut [bool; L],
    ) {
        let w = self.walker;
        let md = &w.info.modes[mode];
        let dim = dim::<D>(self.dim);
        // A constant where the mode's free state has the largest dimension (every mode of a
        // compass-like walker).
        let nf = if D != 0 && 2 * md.free.len() == D {
            D / 2
        } else {
            md.free.len()
        };
        let yin = match src {
            Src::Ytmp => &self.ytmp,
            Src::Y1 => &self.y1,
        };
        // Whole vectors: lanes outside the group compute on their own (stale) values, which
        // are discarded.
        for &i in md.locked {
            self.q[i] = self.ql[i];
            self.qd[i] = Lanes::splat(0.0);
        }
        for (j, &i) in md.free.iter().enumerate() {
            self.q[i] = yin[j];
            self.qd[i] = yin[nf + j];
        }
        let b = w.bound(legs);
        lane_dynamics(
            w,
            mode,
            b,
            &self.q,
            &self.qd,
            &mut self.m[..nf * nf],
            &mut self.hf[..nf],
        );
        if let Src::Y1 = src {
            let end = EndGuards {
                values: &mut self.g_end,
                ready: &mut self.g_ready,
            };
            end.evaluate(w, mode, b, &self.q, &self.qd, group);
        }
        for h in &mut self.hf[..nf] {
            *h = -*h;
        }
        let (m, hf) = (&mut self.m[..nf * nf], &mut self.hf[..nf]);
        // The size a constant where it is small, so that the solve unrolls.
        let failed = match nf {
            1 => ldlt_solve_lanes(m, 1, hf),
            2 => ldlt_solve_lanes(m, 2, hf),
            3 => ldlt_solve_lanes(m, 3, hf),
            4 => ldlt_solve_lanes(m, 4, hf),
            _ => ldlt_solve_lanes(m, nf, hf),
        };
        if group.iter().all(|&g| g) && failed.iter().all(Option::is_none) {
            let k = &mut self.k[s * dim..s * dim + 2 * nf];
            crate::linalg::copy(&mut k[..nf], &yin[nf..2 * nf]);
            crate::linalg::copy(&mut k[nf..], &self.hf[..nf]);
            return;
        }
        for l in (0..L).filter(|&l| group[l]) {
            if let Some(column) = failed[l] {
                let e = DynamicsError::Singular {
                    mode: md.name.into(),
                    what: "mass matrix",
                    column,
                };
                fail(self.slots[l].as_mut(), s, e);
                busy[l] = false;
                continue;
            }
            for j in 0..nf {
                self.k[s * dim + j].0[l] = yin[nf + j].0[l];
                self.k[s * dim + nf + j].0[l] = self.hf[j].0[l];
            }
        }
    }

    /// Stage `s` of the lanes in `group` (a `mode` with constraints) one by one, through the
    /// scalar right-hand side ([`ModeRhs`]: the KKT system).
    #[allow(clippy::needless_range_loop)] // the index is the stage, component or lane
    fn eval_scalar(
        &mut self,
        s: usize,
        src: Src,
        mode: usize,
        group: &[bool; L],
        busy: &mut [bool; L],
    ) {
        let dim = self.dim;
        for l in (0..L).filter(|&l| group[l]) {
            let (n, res) = {
                let lane = self.slots[l].as_ref().expect("a busy lane");
                let yin = match src {
                    Src::Ytmp => &self.ytmp,
                    Src::Y1 => &self.y1,
                };
                let n = lane.n;
                for i in 0..n {
                    self.ys[i] = yin[i].0[l];
                }
                let rhs = &mut self.rhs[mode];
                rhs.set_locked(&lane.state.q, lane.state.legs);
                (n, rhs.eval(&self.ys[..n], &mut self.dys[..n]))
            };
            match res {
                Ok(()) => {
                    for i in 0..n {
                        self.k[s * dim + i].0[l] = self.dys[i];
                    }
                }
                Err(e) => {
                    fail(self.slots[l].as_mut(), s, e);
                    busy[l] = false;
                }
            }
        }
    }

    /// The scalar integrator's decisions after lane `l`'s trial (`trial` and the loop of
    /// `Solver::run`): reject, or accept and look for events; at an event the transition, and
    /// after a completed step `on_step`. `Some` when the task ended.
    fn after_trial(
        &mut self,
        l: usize,
        on_step: &mut impl FnMut(usize, &HybridState) -> Flow,
    ) -> Option<TaskEnd> {
        match self.advance(l) {
            Ok(None) => None,
            Ok(Some((index, te))) => self.event(l, index, te, on_step),
            Err(e) => Some(self.end(l, Some(e))),
        }
    }

    /// Accepts or rejects lane `l`'s trial; after an acceptance the events of the step
    /// (`Some((guard, time))` for a located, accepted crossing, the state there in the lane's
    /// scalar `ytmp`).
    fn advance(&mut self, l: usize) -> Result<Option<(usize, f64)>, SimError> {
        let w = self.walker;
        let dim = self.dim;
        let lane = self.slots[l].as_mut().expect("a busy lane");
        let md = &w.info.modes[lane.state.mode];
        let fail = |t: f64, e| SimError::integrating(t, md.name, e);
        let t_start = lane.state.t;
        if let Some(e) = lane.refused.take() {
            return Err(fail(t_start, e));
        }
        if let Some((t, source)) = lane.failed.take() {
            return Err(fail(t_start, IntegrateError::Rhs { t, source }));
        }
        let n = lane.n;
        let mut err = lane.err;
        if err.is_finite() && err <= 1.0 && (0..n).any(|i| !self.k[12 * dim + i].0[l].is_finite()) {
            err = f64::NAN;
        }
        let ctl = &mut lane.ctl;
        let verdict = ctl.judge::<Dop853>(err, &mut self.stats.rejected);
        let Some(fac11) = verdict.map_err(|t| fail(t_start, IntegrateError::NonFinite { t }))?
        else {
            return Ok(None);
        };
        let hnew = ctl.accept::<Dop853>(err, fac11, &lane.setup);
        self.stats.steps += 1;
        let (t, h, t1) = (ctl.t, ctl.h, lane.t1);
        let (ne, ns) = (lane.setup.ne, lane.setup.ns);
        let st = &lane.state;
        let guards = &mut self.guards[st.mode];
        let mut b = lane.solver.buffers::<Dop853>(n, ne, ns);
        // The step end's guards from the lanes (no interior samples asked for): a step
        // without a sign change stays in the lanes; one with a sign change, or without the
        // lanes' values (a constrained mode), goes to the scalar event search.
        let sampled = self.g_ready[l] && lane.setup.m == 0;
        if sampled {
            for (k, g) in b.g[(ns - 1) * ne..ns * ne].iter_mut().enumerate() {
                *g = self.g_end[k].0[l];
            }
            self.stats.guard_evals += 1;
        }
        let dir = |i| ode::EventSet::<ModeRhs<'w, M, f64>>::direction(&*guards, i);
        let hit = if sampled && !events::any_bracket(b.g, ne, ns, b.sign, dir) {
            events::update_signs(b.g, ne, ns, b.sign);
            b.g.copy_within((ns - 1) * ne..ns * ne, 0);
            None
        } else {
            for i in 0..n {
                b.y[i] = self.y[i].0[l];
                b.y1[i] = self.y1[i].0[l];
                for s in 0..13 {
                    b.k[s * n + i] = self.k[s * dim + i].0[l];
                }
            }
            let rhs = &mut self.rhs[st.mode];
            rhs.set_locked(&st.q, st.legs);
            let mut dense_ready = false;
            let located = if sampled {
                ode::locate_in_step::<Dop853, _, _, 0>
            } else {
                ode::step_events::<Dop853, _, _, 0>
            };
            located(
                rhs,
                guards,
                &lane.setup,
                &mut b,
                (t, t1, h),
                self.opts.ode.event_tol,
                &mut dense_ready,
                &mut self.stats,
            )
            .map_err(|e| fail(t_start, e))?
        };
        if hit.is_some() {
            if hnew.is_finite() && hnew != 0.0 {
                lane.h_hint[st.mode] = hnew.abs();
            }
            return Ok(hit);
        }
        for i in 0..n {
            self.y[i].0[l] = self.y1[i].0[l];
            self.k[i].0[l] = self.k[Dop853::FSAL * dim + i].0[l];
        }
        lane.ctl.t = t1;
        if lane.last {
            if hnew.is_finite() && hnew != 0.0 {
                lane.h_hint[st.mode] = hnew.abs();
            }
            return Err(step_too_long(w, st.step, self.opts.step_time_limit(w.info)));
        }
        lane.ctl.h = hnew;
        Ok(None)
    }

    /// The transition at lane `l`'s located crossing of guard `index` at `te`; a completed
    /// step goes to `on_step`; the next segment starts unless the task ended.
    fn event(
        &mut self,
        l: usize,
        index: usize,
        te: f64,
        on_step: &mut impl FnMut(usize, &HybridState) -> Flow,
    ) -> Option<TaskEnd> {
        let w = self.walker;
        let gait = w.info.gait.expect("a [gait] section");
        let lane = self.slots[l].as_mut().expect("a busy lane");
        let mode = lane.state.mode;
        let n = lane.n;
        let ytmp = lane.solver.buffers::<Dop853>(n, 0, 0).ytmp.to_vec();
        let rec: Result<EventRecord, SimError> =
            apply_event(w, &mut self.rhs[mode], &mut lane.state, index, te, &ytmp);
        let rec = match rec {
            Ok(r) => r,
            Err(e) => return Some(self.end(l, Some(e))),
        };
        if (rec.mode, rec.guard) == gait.section {
            lane.state.step += 1;
            if on_step(lane.task, &lane.state) == Flow::Stop {
                return Some(self.end(l, None));
            }
            lane.t_limit = lane.state.t + self.opts.step_time_limit(w.info);
        }
        match self.start_segment(l) {
            Ok(()) => None,
            Err(e) => Some(self.end(l, Some(e))),
        }
    }
}

/// Where the lanes' guard values at their trials' ends go ([`BatchSimulator`]'s `g_end`,
/// `g_ready`).
struct EndGuards<'a, const L: usize> {
    values: &'a mut [Lanes<L>],
    ready: &'a mut [bool; L],
}

impl<const L: usize> EndGuards<'_, L> {
    /// The guards of `mode` at `(q, q̇)` (the trial's end) for the lanes in `group`, in
    /// lanes: what the scalar [`Guards`] would give at the same state, with the lanes' sines.
    #[allow(clippy::needless_range_loop)] // the index is the lane
    #[inline(always)]
    fn evaluate<M: Model>(
        self,
        w: &Walker<M>,
        mode: usize,
        b: &M::Bound,
        q: &[Lanes<L>],
        qd: &[Lanes<L>],
        group: &[bool; L],
    ) {
        for (k, g) in w.info.modes[mode].guards.iter().enumerate() {
            let v = w.model.guard(g.function, b, q, qd);
            for l in 0..L {
                if group[l] {
                    self.values[k].0[l] = v.0[l];
                }
            }
        }
        for l in 0..L {
            self.ready[l] |= group[l];
        }
    }
}

/// The model's reduced dynamics in lanes ([`Model::mode_dynamics`]), out of line: the
/// trial's stages are unrolled, and a model's own type (whose lane functions are inlined into
/// their callers, for the erased model's wide copies: [`crate::simd`]) would otherwise be
/// compiled into each of them.
#[inline(never)]
fn lane_dynamics<M: Model, const L: usize>(
    w: &Walker<M>,
    mode: usize,
    b: &M::Bound,
    q: &[Lanes<L>],
    qd: &[Lanes<L>],
    m: &mut [Lanes<L>],
    hf: &mut [Lanes<L>],
) {
    w.model.mode_dynamics(mode, b, q, qd, m, hf)
}

/// Records the failure of a lane's stage `s` (at the stage's time).
fn fail(lane: Option<&mut Lane>, s: usize, e: DynamicsError) {
    let lane = lane.expect("a busy lane");
    let t = if C[s] == 1.0 {
        lane.t1
    } else {
        lane.ctl.t + C[s] * lane.ctl.h
    };
    lane.failed = Some((t, e));
}

/// `dst = y + h Σ a_j k_j` lane-wise over the nonzero entries `(j, a_j)` of a tableau row
/// (`ode::combine`'s operations in its order, per lane with the lane's own `h`).
#[inline(always)]
fn combine<const L: usize>(
    dst: &mut [Lanes<L>],
    y: &[Lanes<L>],
    h: Lanes<L>,
    row: &[(usize, f64)],
    k: &[Lanes<L>],
    n: usize,
) {
    let (dst, y, k) = (&mut dst[..n], &y[..n], &k[..13 * n]);
    for i in 0..n {
        let mut acc = Lanes::splat(0.0);
        for &(j, a) in row {
            acc += k[j * n + i] * a;
        }
        dst[i] = y[i] + h * acc;
    }
}

#[cfg(test)]
mod tests;

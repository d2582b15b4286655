//! The Jacobian of the step map from the variational equations and saltation matrices.
//!
//! Along a mode the sensitivity Φ = ∂y/∂x₀ obeys Φ' = (∂f/∂y) Φ, integrated together with the
//! state; ∂f/∂y comes from evaluating the generated equations in dual numbers. At a guard
//! h(y) = 0 with reset y⁺ = R(y⁻) the sensitivity jumps by the saltation matrix
//!
//! ```text
//! S = ∂R/∂y + (f⁺ − ∂R/∂y f⁻) ∇hᵀ / (∇h · f⁻)
//! ```
//!
//! and at the section event that ends the step, where time is not continued, by
//! `∂R/∂y (I − f⁻ ∇hᵀ / (∇h · f⁻))`.

use nalgebra::DMatrix;

use crate::error::{DynamicsError, ResetError, SimError};
use crate::hybrid::{
    EventRecord, Guards, HybridState, ModeGuarded, ModeRhs, SimOptions, check_not_fallen,
    step_too_long,
};
use crate::model::{LegAssignment, Model};
use crate::ode::{OdeRhs, Solver};
use crate::scalar::{Dual, Scalar};
use crate::walker::{Walker, Work};

/// Free state of `mode` in a full state.
pub fn free_state(info: &crate::model::ModelInfo, mode: usize, q: &[f64], qd: &[f64]) -> Vec<f64> {
    let free = info.modes[mode].free;
    free.iter()
        .map(|&i| q[i])
        .chain(free.iter().map(|&i| qd[i]))
        .collect()
}

/// Dispatches a const-generic dual computation on the free-state dimension.
macro_rules! with_dim {
    ($dim:expr, $k:ident => $body:expr) => {
        match $dim {
            2 => {
                const $k: usize = 2;
                $body
            }
            4 => {
                const $k: usize = 4;
                $body
            }
            6 => {
                const $k: usize = 6;
                $body
            }
            8 => {
                const $k: usize = 8;
                $body
            }
            10 => {
                const $k: usize = 10;
                $body
            }
            12 => {
                const $k: usize = 12;
                $body
            }
            14 => {
                const $k: usize = 14;
                $body
            }
            16 => {
                const $k: usize = 16;
                $body
            }
            d => panic!("variational equations support free states of dimension up to 16, not {d}"),
        }
    };
}

/// The variational system of one mode: `[y; Φ]` with Φ stored row-major `K × ncols`, where
/// `K` is the dimension of the mode's free state. The dual-number right-hand side and its
/// buffers are made once per mode and reused at every evaluation.
struct VarRhs<'w, M: Model, const K: usize> {
    dual: ModeRhs<'w, M, Dual<K>>,
    ncols: usize,
    yd: [Dual<K>; K],
    dy: [Dual<K>; K],
    /// f(y).
    f: [f64; K],
    /// ∂f/∂y, row-major `K × K`.
    jac: Vec<f64>,
    f64rhs: ModeRhs<'w, M, f64>,
}

impl<'w, M: Model, const K: usize> VarRhs<'w, M, K> {
    fn new(walker: &'w Walker<M>, st: &HybridState, ncols: usize) -> Self {
        VarRhs {
            dual: ModeRhs::new(walker, st.mode, st.legs, &st.q),
            ncols,
            yd: [Dual::cst(0.0); K],
            dy: [Dual::cst(0.0); K],
            f: [0.0; K],
            jac: vec![0.0; K * K],
            f64rhs: ModeRhs::new(walker, st.mode, st.legs, &st.q),
        }
    }

    /// f(y) and ∂f/∂y at the free state `y` (dual numbers with one infinitesimal per
    /// component of `y`).
    fn jacobian(&mut self, y: &[f64]) -> Result<(), DynamicsError> {
        let y = &y[..K];
        for i in 0..K {
            self.yd[i] = Dual::var(y[i], i);
        }
        // K = 2 n_f is a constant: the free-state copies unroll.
        self.dual.eval_free(&self.yd, &mut self.dy, K / 2)?;
        for (i, d) in self.dy.iter().enumerate() {
            self.f[i] = d.re;
            crate::linalg::copy(&mut self.jac[i * K..(i + 1) * K], &d.eps);
        }
        Ok(())
    }
}

impl<M: Model, const K: usize> OdeRhs for VarRhs<'_, M, K> {
    type Error = DynamicsError;
    fn dim(&self) -> usize {
        K + K * self.ncols
    }
    /// `[f(y); (∂f/∂y) Φ]`.
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), DynamicsError> {
        self.eval_with_columns(y, dy, self.ncols)
    }

    /// [`OdeRhs::rhs`] for the driver of dimension `N`: with Φ square (`N = K + K²`, the
    /// step map's Jacobian) the product `(∂f/∂y) Φ` runs over constant sizes.
    #[inline]
    fn rhs_fixed<const N: usize>(
        &mut self,
        _t: f64,
        y: &[f64],
        dy: &mut [f64],
    ) -> Result<(), DynamicsError> {
        if N == K + K * K && self.ncols == K {
            self.eval_with_columns(y, dy, K)
        } else {
            self.eval_with_columns(y, dy, self.ncols)
        }
    }
}

impl<M: Model, const K: usize> VarRhs<'_, M, K> {
    /// `[f(y); (∂f/∂y) Φ]` with `nc = self.ncols` columns of Φ (a constant where the caller's
    /// is).
    #[inline(always)]
    fn eval_with_columns(
        &mut self,
        y: &[f64],
        dy: &mut [f64],
        nc: usize,
    ) -> Result<(), DynamicsError> {
        self.jacobian(&y[..K])?;
        crate::linalg::copy(&mut dy[..K], &self.f);
        let (phi, out) = (&y[K..K + K * nc], &mut dy[K..K + K * nc]);
        let jac = &self.jac[..K * K];
        for i in 0..K {
            for c in 0..nc {
                let mut s = 0.0;
                for k in 0..K {
                    s += jac[i * K + k] * phi[k * nc + c];
                }
                out[i * nc + c] = s;
            }
        }
        Ok(())
    }
}

/// One mode of [`step_with_jacobian`]: integrates `[y; Φ]` from `st` (with `phi` the
/// sensitivity at the mode's start, `K × n0`) until a guard fires; returns the integrator's
/// outcome and f⁻ = f(y⁻) at the event (or `None` for the outcome without an event).
fn integrate_mode<M: Model, const K: usize>(
    walker: &Walker<M>,
    st: &HybridState,
    phi: &DMatrix<f64>,
    solver: &mut Solver,
    opts: &SimOptions,
    t_limit: f64,
) -> Result<(crate::ode::Outcome, Option<Vec<f64>>), SimError> {
    let md = &walker.info.modes[st.mode];
    let n0 = phi.ncols();
    let mut y0 = free_state(walker.info, st.mode, &st.q, &st.qd);
    for i in 0..K {
        for c in 0..n0 {
            y0.push(phi[(i, c)]);
        }
    }
    let mut rhs = VarRhs::<M, K>::new(walker, st, n0);
    let mut guards = Guards::new(walker, st.mode);
    let mut o = opts.ode.clone();
    o.error_dims = Some(K);
    let out = solver
        .integrate(&mut rhs, &mut guards, st.t, &y0, t_limit, &o, None)
        .map_err(|e| SimError::integrating(st.t, md.name, e))?;
    let Some(t_hit) = out.event.as_ref().map(|h| h.t) else {
        return Ok((out, None));
    };
    rhs.jacobian(&out.y[..K])
        .map_err(|source| SimError::Dynamics {
            t: t_hit,
            mode: md.name.into(),
            source,
        })?;
    Ok((out, Some(rhs.f.to_vec())))
}

/// The guards see the state part `y[..dim]` of `[y; Φ]`.
impl<M: Model, const K: usize> ModeGuarded for VarRhs<'_, M, K> {
    fn guard_values(&mut self, y: &[f64], out: &mut [f64]) {
        self.f64rhs.guard_values(&y[..K], out);
    }
    fn guard_value(&mut self, i: usize, y: &[f64]) -> f64 {
        self.f64rhs.guard_value(i, &y[..K])
    }
    fn conditions_hold(&mut self, i: usize, y: &[f64]) -> bool {
        self.f64rhs.conditions_hold(i, &y[..K])
    }
}

/// Pieces of a transition's linearisation at the pre-event free state.
struct Linearised {
    grad_h: Vec<f64>,
    dr: Vec<f64>, // row-major n_out × n_in
    y_plus: Vec<f64>,
    n_out: usize,
}

fn linearise_k<M: Model, const K: usize>(
    walker: &Walker<M>,
    mode: usize,
    guard: usize,
    legs: LegAssignment,
    q_locked: &[f64],
    y: &[f64],
) -> Result<(Linearised, usize, LegAssignment, Vec<f64>, Vec<f64>), ResetError> {
    let info = walker.info;
    let yd: Vec<Dual<K>> = y
        .iter()
        .enumerate()
        .map(|(i, &v)| Dual::var(v, i))
        .collect();
    let mut r: ModeRhs<'_, M, Dual<K>> = ModeRhs::new(walker, mode, legs, q_locked);
    r.load(&yd);
    let g = &info.modes[mode].guards[guard];
    let h = walker
        .model
        .guard(g.function, walker.bound(legs), &r.work.q, &r.work.qd);
    let mut work: Work<Dual<K>> = r.work.clone();
    let (next, legs_after) = walker.transition(mode, guard, legs, &mut work)?;
    let free = info.modes[next].free;
    let nf = free.len();
    let mut dr = vec![0.0; 2 * nf * K];
    let mut y_plus = vec![0.0; 2 * nf];
    for (k, &i) in free.iter().enumerate() {
        for (row, v) in [(k, work.q[i]), (nf + k, work.qd[i])] {
            y_plus[row] = v.re;
            dr[row * K..(row + 1) * K].copy_from_slice(&v.eps);
        }
    }
    let q_after: Vec<f64> = work.q.iter().map(|v| v.re).collect();
    let qd_after: Vec<f64> = work.qd.iter().map(|v| v.re).collect();
    Ok((
        Linearised {
            grad_h: h.eps.to_vec(),
            dr,
            y_plus,
            n_out: 2 * nf,
        },
        next,
        legs_after,
        q_after,
        qd_after,
    ))
}

/// The result of a step with its Jacobian.
pub struct StepWithJacobian {
    /// Full state after the step (just after the section event).
    pub state: HybridState,
    pub events: Vec<EventRecord>,
    /// ∂x⁺/∂x₀ of the section free states, row-major `n × n`.
    pub jacobian: DMatrix<f64>,
}

/// Runs one step from `state` (which must be at the section, in the start mode) and returns
/// the step map's Jacobian with respect to the start mode's free state.
pub fn step_with_jacobian<M: Model>(
    walker: &Walker<M>,
    start: &HybridState,
    opts: &SimOptions,
) -> Result<StepWithJacobian, SimError> {
    let info = walker.info;
    let gait = info.gait.expect("a [gait] section");
    let max_time = opts.step_time_limit(info);
    let t_limit = start.t + max_time;
    let mut st = start.clone();
    let n0 = 2 * info.modes[st.mode].free.len();
    // Φ as a dense matrix (rows: current free state, cols: initial free state).
    let mut phi = DMatrix::<f64>::identity(n0, n0);
    let mut solver = Solver::new(4);
    let mut events = Vec::new();
    loop {
        let md = &info.modes[st.mode];
        let dim = 2 * md.free.len();
        let (out, f_minus) = with_dim!(dim, K => integrate_mode::<M, K>(
            walker, &st, &phi, &mut solver, opts, t_limit
        ))?;
        let (Some(hit), Some(f_minus)) = (out.event, f_minus) else {
            return Err(step_too_long(walker, st.step, max_time));
        };
        let g = &md.guards[hit.index];
        check_not_fallen(g, st.step, hit.t)?;
        let y = &out.y[..dim];
        let phi_minus = DMatrix::from_row_slice(dim, n0, &out.y[dim..]);
        let f_minus = nalgebra::DVector::from_column_slice(&f_minus);
        let (lin, next, legs_after, q_after, qd_after) =
            with_dim!(dim, K => linearise_k::<M, K>(walker, st.mode, hit.index, st.legs, &st.q, y))
                .map_err(|source| SimError::Reset {
                    reset: g.name.into(),
                    source,
                })?;
        let grad = nalgebra::DVector::from_column_slice(&lin.grad_h);
        let hdot = grad.dot(&f_minus);
        if hdot.abs() < 1e-300 {
            return Err(SimError::Reset {
                reset: g.name.into(),
                source: ResetError::Grazing,
            });
        }
        let dr = DMatrix::from_row_slice(lin.n_out, dim, &lin.dr);
        let done = (st.mode, hit.index) == gait.section;
        // Record the event (f64 values).
        let mut r64: ModeRhs<'_, M, f64> = ModeRhs::new(walker, st.mode, st.legs, &st.q);
        r64.load(y);
        let (ke_minus, _) = walker.energies(st.legs, &r64.work.q, &r64.work.qd);
        let (ke_plus, _) = walker.energies(legs_after, &q_after, &qd_after);
        events.push(EventRecord {
            t: hit.t,
            step: st.step,
            mode: st.mode,
            guard: hit.index,
            legs: st.legs,
            q_minus: r64.work.q.clone(),
            qd_minus: r64.work.qd.clone(),
            q_plus: q_after.clone(),
            qd_plus: qd_after.clone(),
            next_mode: next,
            legs_after,
            ke_minus,
            ke_plus,
            contact_impulse: Vec::new(),
        });
        let proj = if done {
            // Time is not continued past the section: x⁺ = R(φ(τ(x₀), x₀)).
            &dr * (DMatrix::identity(dim, dim) - &f_minus * grad.transpose() / hdot)
        } else {
            let mut r_next: ModeRhs<'_, M, f64> = ModeRhs::new(walker, next, legs_after, &q_after);
            let mut f_plus = vec![0.0; lin.n_out];
            r_next
                .eval(&lin.y_plus, &mut f_plus)
                .map_err(|source| SimError::Dynamics {
                    t: hit.t,
                    mode: info.modes[next].name.into(),
                    source,
                })?;
            let f_plus = nalgebra::DVector::from_column_slice(&f_plus);
            &dr + (f_plus - &dr * &f_minus) * grad.transpose() / hdot
        };
        phi = proj * phi_minus;
        st.t = hit.t;
        st.mode = next;
        st.legs = legs_after;
        st.q = q_after;
        st.qd = qd_after;
        if done {
            st.step += 1;
            return Ok(StepWithJacobian {
                state: st,
                events,
                jacobian: phi,
            });
        }
    }
}

/// Relative size (to the largest) under which a singular value of an event map counts as zero
/// ([`event_map_rank`]): the maps are exact derivatives (dual numbers), so their structural
/// zeros sit at roundoff, far below this.
pub const EVENT_RANK_TOL: f64 = 1e-9;

/// The rank of the linearised event map of `event` (a transition recorded by the simulator):
/// the reset's Jacobian on the guard surface,
///
/// ```text
///   A = ∂R/∂y · (I − f⁻ ∇hᵀ / (∇h · f⁻))
/// ```
///
/// (the saltation matrix of the module doc without its flow term, which only carries the time
/// direction on). Every state after the event lies, to first order, in the range of A, so the
/// step map's Jacobian has at most this rank (the flows between events are invertible). A is
/// evaluated exactly (dual numbers); singular values below [`EVENT_RANK_TOL`] times the largest
/// count as zero.
pub fn event_map_rank<M: Model>(
    walker: &Walker<M>,
    event: &EventRecord,
) -> Result<usize, SimError> {
    let info = walker.info;
    let md = &info.modes[event.mode];
    let y = free_state(info, event.mode, &event.q_minus, &event.qd_minus);
    let dim = y.len();
    let mut f = vec![0.0; dim];
    ModeRhs::<'_, M, f64>::new(walker, event.mode, event.legs, &event.q_minus)
        .eval(&y, &mut f)
        .map_err(|source| SimError::Dynamics {
            t: event.t,
            mode: md.name.into(),
            source,
        })?;
    let guard = &md.guards[event.guard];
    let (lin, ..) = with_dim!(dim, K => linearise_k::<M, K>(
        walker, event.mode, event.guard, event.legs, &event.q_minus, &y
    ))
    .map_err(|source| SimError::Reset {
        reset: guard.name.into(),
        source,
    })?;
    let f = nalgebra::DVector::from_column_slice(&f);
    let grad = nalgebra::DVector::from_column_slice(&lin.grad_h);
    let hdot = grad.dot(&f);
    if hdot.abs() < 1e-300 {
        return Err(SimError::Reset {
            reset: guard.name.into(),
            source: ResetError::Grazing,
        });
    }
    let dr = DMatrix::from_row_slice(lin.n_out, dim, &lin.dr);
    let a = &dr * (DMatrix::identity(dim, dim) - &f * grad.transpose() / hdot);
    let sv = a.singular_values();
    let top = sv.iter().copied().fold(0.0, f64::max);
    Ok(sv.iter().filter(|&&s| s > EVENT_RANK_TOL * top).count())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gait::{period_map_jacobian_fd, section_state};
    use crate::hybrid::{Quiet, Simulator};
    use crate::testing::{self, ALPHA, section_point as point, wheel};

    /// At the fixed point the Jacobian from the variational equations and saltation is the
    /// closed form `[[0, 0], [a, η²]]` ([`crate::testing`]).
    #[test]
    fn jacobian_at_the_fixed_point_is_the_closed_form() {
        let (w, b) = (testing::walker(), wheel());
        let start = section_state(&w, &point(-ALPHA, b.omega_star()), &w.guess_q);
        let r = step_with_jacobian(&w, &start, &SimOptions::default()).unwrap();
        let closed = b.step_jacobian();
        for (i, row) in closed.iter().enumerate() {
            for (j, want) in row.iter().enumerate() {
                let d = (r.jacobian[(i, j)] - want).abs();
                assert!(d < 1e-8, "({i},{j}): {} vs {want}", r.jacobian);
            }
        }
        assert!((r.state.qd[2] - b.omega_star()).abs() < 1e-9);
        assert_eq!(r.state.step, 1);
    }

    /// Away from the fixed point the Jacobian equals central differences of the step map, and
    /// the state after the step is the one of plain simulation.
    #[test]
    fn jacobian_matches_finite_differences() {
        let w = testing::walker();
        let opts = SimOptions::default();
        let p = point(-ALPHA + 0.05, 1.9);
        let start = section_state(&w, &p, &w.guess_q);
        let r = step_with_jacobian(&w, &start, &opts).unwrap();
        let fd = period_map_jacobian_fd(&w, &p, 1, &opts, 1e-6).unwrap();
        for i in 0..2 {
            for j in 0..2 {
                let d = (r.jacobian[(i, j)] - fd[(i, j)]).abs();
                assert!(d < 1e-6, "({i},{j}): {} vs {fd}", r.jacobian);
            }
        }
        let mut plain = start.clone();
        let events = Simulator::new(&w, opts)
            .step(&mut plain, &mut Quiet)
            .unwrap();
        assert_eq!(events.len(), r.events.len());
        assert!((events[0].t - r.events[0].t).abs() < 1e-9);
        for (a, b) in plain.qd.iter().zip(&r.state.qd) {
            assert!((a - b).abs() < 1e-9, "{:?} vs {:?}", plain.qd, r.state.qd);
        }
    }

    #[test]
    fn a_fall_is_reported_with_the_jacobian_too() {
        let w = testing::walker();
        let start = section_state(&w, &point(-ALPHA, 0.0), &w.guess_q);
        let e = step_with_jacobian(&w, &start, &SimOptions::default())
            .err()
            .unwrap();
        assert!(matches!(e, SimError::Fell { step: 0, .. }), "{e:?}");
    }
}

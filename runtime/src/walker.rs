//! A model with bound, validated parameters: constrained dynamics of each mode and the
//! reset maps, all generic over [`Scalar`] so that their Jacobians come from dual numbers.

use crate::error::{DynamicsError, ParamError, ResetError};
use crate::linalg;
use crate::model::{GuardAction, ImpactLaw, LegAssignment, ModeInfo, Model, ModelInfo};
use crate::scalar::Scalar;

/// Reusable buffers for the dynamics of one scalar type (no allocation per evaluation).
#[derive(Clone, Debug)]
pub struct Work<S> {
    m: Vec<S>,
    h: Vec<S>,
    kkt: Vec<S>,
    rhs: Vec<S>,
    g: Vec<S>,
    gb: Vec<S>,
    gf: Vec<S>,
    pub q: Vec<S>,
    pub qd: Vec<S>,
    pub qdd: Vec<S>,
    pub lambda: Vec<S>,
    /// Rows of `lambda` holding contact impulses after the last impact (0 if none).
    pub impulse_rows: usize,
    full: Vec<S>,
    full2: Vec<S>,
}

impl<S: Scalar> Work<S> {
    pub fn new(info: &ModelInfo) -> Self {
        let n = info.nq();
        let r = info.n_constraint_rows().max(1);
        let k = n + r;
        let z = S::zero();
        Work {
            m: vec![z; n * n],
            h: vec![z; n],
            kkt: vec![z; k * k],
            rhs: vec![z; 2 * k],
            g: vec![z; r * n],
            gb: vec![z; r],
            gf: vec![z; r * n],
            q: vec![z; n],
            qd: vec![z; n],
            qdd: vec![z; n],
            lambda: vec![z; r],
            impulse_rows: 0,
            full: vec![z; n * n],
            full2: vec![z; n],
        }
    }
}

/// A model with parameter values bound to both leg assignments.
#[derive(Clone, Debug)]
pub struct Walker<M: Model> {
    pub model: M,
    pub info: &'static ModelInfo,
    pub params: Vec<f64>,
    bound: [M::Bound; 2],
    /// The spec's guess at the section with these parameters ([`Model::guess`]): full `q`
    /// and `q̇`, leg A in stance.
    pub guess_q: Vec<f64>,
    pub guess_qd: Vec<f64>,
}

/// Formats `name = value` pairs for messages.
fn values(info: &ModelInfo, params: &[f64], names: &[&str]) -> String {
    names
        .iter()
        .filter_map(|n| {
            info.param_index(n)
                .map(|i| format!("{n} = {}", crate::error::num(params[i])))
        })
        .collect::<Vec<_>>()
        .join(", ")
}

impl<M: Model> Walker<M> {
    /// Binds and validates parameters: finite values, the spec's `[[checks]]`, positive masses.
    pub fn new(model: M, params: Vec<f64>) -> Result<Self, ParamError> {
        let info = model.info();
        if params.len() != info.parameters.len() {
            return Err(ParamError::Count {
                expected: info.parameters.len(),
                got: params.len(),
            });
        }
        for (p, v) in info.parameters.iter().zip(&params) {
            if !v.is_finite() {
                return Err(ParamError::Invalid {
                    name: p.name.into(),
                    value: v.to_string(),
                    reason: "must be a finite number".into(),
                });
            }
        }
        for (i, c) in info.checks.iter().enumerate() {
            let v = model.check(i, &params);
            if !(v > 0.0) && !(v == 0.0 && (c.text.contains(">=") || c.text.contains("<="))) {
                return Err(ParamError::Check {
                    message: c.message.into(),
                    check: c.text.into(),
                    values: values(info, &params, c.params),
                    line: c.line,
                });
            }
        }
        let bound = [
            model.bind(&params, LegAssignment::A_STANCE),
            model.bind(&params, LegAssignment::B_STANCE),
        ];
        let mut masses = vec![0.0; info.bodies.len()];
        for b in &bound {
            model.body_masses(b, &mut masses);
            for (name, m) in info.bodies.iter().zip(&masses) {
                if !(*m > 0.0) || !m.is_finite() {
                    let names: Vec<&str> = info.parameters.iter().map(|p| p.name).collect();
                    return Err(ParamError::Mass {
                        body: (*name).into(),
                        mass: *m,
                        values: values(info, &params, &names),
                    });
                }
            }
        }
        let (mut guess_q, mut guess_qd) = (vec![0.0; info.nq()], vec![0.0; info.nq()]);
        if info.gait.is_some() {
            model.guess(&params, &mut guess_q, &mut guess_qd);
        }
        Ok(Walker {
            model,
            info,
            params,
            bound,
            guess_q,
            guess_qd,
        })
    }

    /// The walker with its default parameters.
    pub fn with_defaults(model: M) -> Result<Self, ParamError> {
        let p = model.info().default_params();
        Self::new(model, p)
    }

    pub fn bound(&self, legs: LegAssignment) -> &M::Bound {
        &self.bound[legs.0 as usize]
    }

    pub fn nq(&self) -> usize {
        self.info.nq()
    }

    /// Kinetic and potential energy at a full state.
    pub fn energies(&self, legs: LegAssignment, q: &[f64], qd: &[f64]) -> (f64, f64) {
        let b = self.bound(legs);
        (
            self.model.kinetic_energy(b, q, qd),
            self.model.potential_energy(b, q),
        )
    }

    /// The accelerations `q̈_f` of the free coordinates of `mode` at the full state in `w`,
    /// into `qdd_f`: the model's fused [`Model::mode_accelerations`] where it has one for the
    /// mode (no buffers of `w` but `q`, `q̇` are touched), else [`Walker::accelerations`].
    #[inline(always)]
    pub fn free_accelerations<S: Scalar>(
        &self,
        mode: usize,
        legs: LegAssignment,
        w: &mut Work<S>,
        qdd_f: &mut [S],
    ) -> Result<(), DynamicsError> {
        let b = self.bound(legs);
        match self.model.mode_accelerations(mode, b, &w.q, &w.qd, qdd_f) {
            Some(Ok(())) => Ok(()),
            Some(Err(s)) => Err(singular_mass_matrix(&self.info.modes[mode], s)),
            None => self.general_free_accelerations(mode, legs, w, qdd_f),
        }
    }

    /// [`Walker::free_accelerations`] of a mode without the fused form: [`Walker::accelerations`]
    /// and the free entries of its result.
    #[inline(never)]
    fn general_free_accelerations<S: Scalar>(
        &self,
        mode: usize,
        legs: LegAssignment,
        w: &mut Work<S>,
        qdd_f: &mut [S],
    ) -> Result<(), DynamicsError> {
        self.accelerations(mode, legs, w)?;
        for (k, &i) in self.info.modes[mode].free.iter().enumerate() {
            qdd_f[k] = w.qdd[i];
        }
        Ok(())
    }

    /// Accelerations of the free coordinates of `mode` and the multipliers λ of its active
    /// constraints at the full state (q, q̇): solves
    /// `[M_ff  −G_fᵀ; G_f  0] [q̈_f; λ] = [−h_f; −Ġq̇]` (thesis 5.23–5.24).
    pub fn accelerations<S: Scalar>(
        &self,
        mode: usize,
        legs: LegAssignment,
        w: &mut Work<S>,
    ) -> Result<(), DynamicsError> {
        let info = self.info;
        let md = &info.modes[mode];
        let (n, nf) = (info.nq(), md.free.len());
        let b = self.bound(legs);
        self.model
            .mode_dynamics(mode, b, &w.q, &w.qd, &mut w.m[..nf * nf], &mut w.h[..nf]);
        if md.constraints.is_empty() {
            return unconstrained_accelerations(md, w);
        }
        let rows: usize = md
            .constraints
            .iter()
            .map(|&c| info.constraints[c].rows)
            .sum();
        let mut r0 = 0;
        for &c in md.constraints {
            let cr = info.constraints[c].rows;
            self.model
                .constraint_jacobian(c, b, &w.q, &mut w.g[..cr * n]);
            self.model
                .constraint_bias(c, b, &w.q, &w.qd, &mut w.gb[r0..r0 + cr]);
            for r in 0..cr {
                for (j, &fj) in md.free.iter().enumerate() {
                    w.gf[(r0 + r) * nf + j] = w.g[r * n + fj];
                }
            }
            r0 += cr;
        }
        for i in 0..nf {
            w.rhs[i] = -w.h[i];
        }
        for r in 0..rows {
            w.rhs[nf + r] = -w.gb[r];
        }
        kkt_solve(
            nf,
            rows,
            &w.m[..nf * nf],
            &w.gf[..rows * nf],
            &mut w.rhs[..nf + rows],
            1,
            &mut w.kkt,
        )
        .map_err(|s| DynamicsError::Singular {
            mode: md.name.into(),
            what: "constrained (KKT) system",
            column: s.column,
        })?;
        for (i, &fi) in md.free.iter().enumerate() {
            w.qdd[fi] = w.rhs[i];
        }
        for r in 0..rows {
            w.lambda[r] = w.rhs[nf + r];
        }
        Ok(())
    }

    /// Applies the transition of guard `gi` of `mode` to the full state in `w.q`, `w.qd`
    /// (pre-event), in place. Returns the next mode and leg assignment.
    ///
    /// Order: (1) positions assigned by `set`; (2) the relabelling map (with the pre-swap
    /// parameters), velocities through its Jacobian, and the legs swap — a change of
    /// coordinates only, the configuration and the physical velocities are unchanged; (3) the
    /// impact in the next mode's coordinates: impulses act on the next mode's locked
    /// coordinates (e.g. the new stance foot) and through its `contact` constraints, so the
    /// generalized momentum of every other coordinate is conserved; (4) the next mode's locked
    /// velocities are zero.
    ///
    /// Solving the impact after relabelling keeps it well conditioned: a light trailing leg
    /// sits at the end of the new kinematic chain, so its small momentum is never the
    /// difference of large ones.
    pub fn transition<S: Scalar>(
        &self,
        mode: usize,
        gi: usize,
        legs: LegAssignment,
        w: &mut Work<S>,
    ) -> Result<(usize, LegAssignment), ResetError> {
        let info = self.info;
        let g = &info.modes[mode].guards[gi];
        let (next, reset) = match g.action {
            GuardAction::Transition { next, reset } => (next, reset),
            GuardAction::Fail { message } => return Err(ResetError::Fail { message }),
        };
        let n = info.nq();
        let b = self.bound(legs);
        let mut legs_after = legs;
        w.impulse_rows = 0;
        if let Some(r) = reset {
            let ri = &info.resets[r];
            if !ri.set.is_empty() {
                self.model.reset_set(r, b, &w.q, &mut w.full2);
                w.q.copy_from_slice(&w.full2);
            }
            if ri.has_map {
                self.model.reset_map_jacobian(r, b, &w.q, &mut w.full);
                for i in 0..n {
                    let mut s = S::zero();
                    for j in 0..n {
                        s += w.full[i * n + j] * w.qd[j];
                    }
                    w.qdd[i] = s;
                }
                w.qd.copy_from_slice(&w.qdd[..n]);
                self.model.reset_map(r, b, &w.q, &mut w.full2);
                w.q.copy_from_slice(&w.full2);
            }
            if ri.swap_legs {
                legs_after = legs.swapped();
            }
            if ri.law != ImpactLaw::None {
                self.impact(r, next, legs_after, w)?;
            }
        }
        for &l in info.modes[next].locked {
            w.qd[l] = S::zero();
        }
        Ok((next, legs_after))
    }

    /// The velocity jump of reset `r` in the next mode's coordinates, over its free set F:
    /// `M_FF q̇⁺_F − G_Fᵀ Λ = (M q̇⁻)_F (+ e σ)`, `G_F q̇⁺_F = 0`.
    fn impact<S: Scalar>(
        &self,
        r: usize,
        next: usize,
        legs: LegAssignment,
        w: &mut Work<S>,
    ) -> Result<(), ResetError> {
        let info = self.info;
        let ri = &info.resets[r];
        let n = info.nq();
        let b = self.bound(legs);
        let fset: &[usize] = info.modes[next].free;
        let nf = fset.len();
        self.model.mass_matrix(b, &w.q, &mut w.full);
        // Pre-impact generalized momentum of the F rows.
        let mut p = vec![S::zero(); nf];
        for (a, &i) in fset.iter().enumerate() {
            let mut s = S::zero();
            for j in 0..n {
                s += w.full[i * n + j] * w.qd[j];
            }
            p[a] = s;
        }
        let ke_before = {
            let mut s = S::zero();
            for i in 0..n {
                for j in 0..n {
                    s += w.qd[i] * w.full[i * n + j] * w.qd[j];
                }
            }
            s * 0.5
        };
        let rows: usize = ri.contact.iter().map(|&c| info.constraints[c].rows).sum();
        let mut gf = vec![S::zero(); rows * nf];
        let mut r0 = 0;
        let mut gbuf = vec![S::zero(); n * rows.max(1)];
        for &c in ri.contact {
            let cr = info.constraints[c].rows;
            self.model
                .constraint_jacobian(c, b, &w.q, &mut gbuf[..cr * n]);
            for rr in 0..cr {
                for (a, &j) in fset.iter().enumerate() {
                    gf[(r0 + rr) * nf + a] = gbuf[rr * n + j];
                }
            }
            r0 += cr;
        }
        let k = nf + rows;
        let mut mff = vec![S::zero(); nf * nf];
        for a in 0..nf {
            for c in 0..nf {
                mff[a * nf + c] = w.full[fset[a] * n + fset[c]];
            }
        }
        // Two right-hand sides: the momentum, and a unit push-off impulse.
        let mut rhs = vec![S::zero(); 2 * k];
        for a in 0..nf {
            rhs[a * 2] = p[a];
        }
        let push = match ri.law {
            ImpactLaw::EnergyConserving { push_off } => {
                let a =
                    fset.iter()
                        .position(|&i| i == push_off)
                        .ok_or(ResetError::PushOffNotFree {
                            coordinate: info.coordinates[push_off].name,
                        })?;
                rhs[a * 2 + 1] = S::cst(1.0);
                true
            }
            _ => false,
        };
        let mut buf = vec![S::zero(); k * k];
        kkt_solve(nf, rows, &mff, &gf, &mut rhs, 2, &mut buf)
            .map_err(|s| ResetError::SingularImpact { column: s.column })?;
        let va: Vec<S> = (0..nf).map(|a| rhs[a * 2]).collect();
        let mut v = va.clone();
        if push {
            let vb: Vec<S> = (0..nf).map(|a| rhs[a * 2 + 1]).collect();
            let quad = |x: &[S], y: &[S]| {
                let mut s = S::zero();
                for (a, &i) in fset.iter().enumerate() {
                    for (c, &j) in fset.iter().enumerate() {
                        s += x[a] * w.full[i * n + j] * y[c];
                    }
                }
                s
            };
            let (aa, bb, cc) = (quad(&va, &va), quad(&va, &vb), quad(&vb, &vb));
            // c σ² + 2 b σ + (a − 2 K⁻) = 0; the plastic part never gains energy, so a ≤ 2K⁻ and
            // exactly one root is non-negative.
            let disc = bb * bb - cc * (aa - ke_before * 2.0);
            if !(disc.re() >= 0.0) || !(cc.re() > 0.0) {
                return Err(ResetError::NoPushOff);
            }
            let sigma = (-bb + disc.sqrt()) / cc;
            for a in 0..nf {
                v[a] = va[a] + vb[a] * sigma;
            }
            // Contact impulses of the combined solution.
            for r in 0..rows {
                w.lambda[r] = rhs[(nf + r) * 2] + rhs[(nf + r) * 2 + 1] * sigma;
            }
        } else {
            for r in 0..rows {
                w.lambda[r] = rhs[(nf + r) * 2];
            }
        }
        w.impulse_rows = rows;
        for x in w.qd.iter_mut() {
            *x = S::zero();
        }
        for (a, &i) in fset.iter().enumerate() {
            w.qd[i] = v[a];
        }
        Ok(())
    }
}

/// Solves `[M  −Gᵀ; G  0] [x; λ] = [a; c]` (M: `nf × nf`, G: `rows × nf`, right-hand sides
/// row-major `(nf + rows) × ncol`, overwritten by the solution) after symmetric diagonal
/// equilibration `M̃ = D⁻¹ M D⁻¹`, `D = diag(√M_ii)`, and unit-scaled constraint rows.
/// Equilibration keeps walkers with very unequal masses (e.g. the simplest walker's
/// vanishing feet) accurate to working precision; it is exact, so derivatives carried by
/// dual numbers are unaffected.
pub fn kkt_solve<S: Scalar>(
    nf: usize,
    rows: usize,
    m: &[S],
    g: &[S],
    rhs: &mut [S],
    ncol: usize,
    buf: &mut [S],
) -> Result<(), linalg::Singular> {
    let k = nf + rows;
    let mut d = [1.0f64; 32];
    let mut sr = [1.0f64; 32];
    assert!(
        nf <= 32 && rows <= 32,
        "systems up to 32 coordinates and 32 constraint rows"
    );
    for i in 0..nf {
        let mii = m[i * nf + i].re().abs();
        d[i] = if mii > 0.0 { mii.sqrt() } else { 1.0 };
    }
    for r in 0..rows {
        let mx = (0..nf).fold(0.0f64, |a, j| a.max((g[r * nf + j].re() / d[j]).abs()));
        sr[r] = if mx > 0.0 { 1.0 / mx } else { 1.0 };
    }
    for i in 0..k {
        for j in 0..k {
            buf[i * k + j] = if i < nf && j < nf {
                m[i * nf + j] * (1.0 / (d[i] * d[j]))
            } else if i < nf {
                -g[(j - nf) * nf + i] * (sr[j - nf] / d[i])
            } else if j < nf {
                g[(i - nf) * nf + j] * (sr[i - nf] / d[j])
            } else {
                S::zero()
            };
        }
        let f = if i < nf { 1.0 / d[i] } else { sr[i - nf] };
        for c in 0..ncol {
            rhs[i * ncol + c] = rhs[i * ncol + c] * f;
        }
    }
    linalg::solve(&mut buf[..k * k], k, &mut rhs[..k * ncol], ncol)?;
    for i in 0..k {
        let f = if i < nf { 1.0 / d[i] } else { sr[i - nf] };
        for c in 0..ncol {
            rhs[i * ncol + c] = rhs[i * ncol + c] * f;
        }
    }
    Ok(())
}

/// The error of a mode whose mass matrix `M_ff` has no usable pivot.
fn singular_mass_matrix(md: &ModeInfo, s: linalg::Singular) -> DynamicsError {
    DynamicsError::Singular {
        mode: md.name.into(),
        what: "mass matrix",
        column: s.column,
    }
}

/// `M_ff q̈_f = −h_f` for a mode without constraints (thesis 3.18), from the `M_ff` and `h_f`
/// that `mode_dynamics` left in `w`.
fn unconstrained_accelerations<S: Scalar>(
    md: &ModeInfo,
    w: &mut Work<S>,
) -> Result<(), DynamicsError> {
    let nf = md.free.len();
    for i in 0..nf {
        w.rhs[i] = -w.h[i];
    }
    linalg::ldlt_solve(&mut w.m[..nf * nf], nf, &mut w.rhs[..nf])
        .map_err(|s| singular_mass_matrix(md, s))?;
    for (k, &fi) in md.free.iter().enumerate() {
        w.qdd[fi] = w.rhs[k];
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{self, ALPHA, RimlessWheel, close, wheel};

    /// `J θ̈ = m g L sin(θ + γ)` ([`crate::testing`]).
    #[test]
    fn accelerations_of_the_rimless_wheel() {
        let (w, b) = (testing::walker(), wheel());
        let mut work = Work::<f64>::new(w.info);
        work.q.copy_from_slice(&[0.4, 0.0, 0.2]);
        work.qd.copy_from_slice(&[0.0, 0.0, 1.1]);
        w.accelerations(0, LegAssignment::A_STANCE, &mut work)
            .unwrap();
        let expected = b.m * b.g * b.l * (0.2 + b.gamma).sin() / b.j();
        assert!(close(work.qdd[2], expected, 1e-14), "{}", work.qdd[2]);
    }

    /// At touchdown θ⁻ = α: θ⁺ = −α, θ̇⁺ = η θ̇⁻, the new stance foot 2 L sin α further down the
    /// slope and at rest ([`crate::testing`]).
    #[test]
    fn plastic_touchdown_of_the_rimless_wheel() {
        let (w, b) = (testing::walker(), wheel());
        let mut work = Work::<f64>::new(w.info);
        work.q.copy_from_slice(&[0.0, 0.0, ALPHA]);
        work.qd.copy_from_slice(&[0.0, 0.0, 2.0]);
        let (next, legs) = w
            .transition(0, 0, LegAssignment::A_STANCE, &mut work)
            .unwrap();
        assert_eq!((next, legs), (0, LegAssignment::A_STANCE));
        let expected_q = [2.0 * b.l * ALPHA.sin(), 0.0, -ALPHA];
        for (got, want) in work.q.iter().zip(expected_q) {
            assert!((got - want).abs() < 1e-14, "{:?}", work.q);
        }
        assert_eq!(&work.qd[..2], &[0.0, 0.0]);
        assert!(close(work.qd[2], b.eta() * 2.0, 1e-13), "{:?}", work.qd);
    }

    /// A failing guard has no reset: its message is the error.
    #[test]
    fn failing_guard_has_no_transition() {
        let w = testing::walker();
        let mut work = Work::<f64>::new(w.info);
        let e = w
            .transition(0, 1, LegAssignment::A_STANCE, &mut work)
            .unwrap_err();
        assert_eq!(
            e,
            ResetError::Fail {
                message: "the hub touched the slope"
            }
        );
        assert_eq!(e.to_string(), "the hub touched the slope");
    }

    /// The guess is bound with the parameters ([`Model::guess`]): the test wheel's
    /// `theta = -alpha` follows `alpha`, and the search starts there.
    #[test]
    fn the_guess_follows_the_parameters() {
        let w = testing::walker();
        assert_eq!(w.guess_q, INFO_GUESS_Q);
        let mut p = w.params.clone();
        p[4] = 0.3;
        let w = Walker::new(RimlessWheel, p).unwrap();
        assert_eq!(w.guess_q, [0.0, 0.0, -0.3]);
        assert_eq!(w.guess_qd, testing::INFO.guess_qd);
        let start = crate::search::guess_point(&w).unwrap();
        assert_eq!(start.x[0], -0.3);
    }
    const INFO_GUESS_Q: [f64; 3] = [0.0, 0.0, -ALPHA];

    #[test]
    fn parameters_are_validated() {
        let mut p = RimlessWheel.info().default_params();
        let e = Walker::new(RimlessWheel, p[..2].to_vec()).unwrap_err();
        assert_eq!(
            e,
            ParamError::Count {
                expected: 6,
                got: 2
            }
        );
        p[0] = -1.0;
        let e = Walker::new(RimlessWheel, p.clone()).unwrap_err();
        assert!(
            matches!(&e, ParamError::Mass { body, mass, .. } if body == "wheel" && *mass == -1.0),
            "{e:?}"
        );
        p[0] = f64::NAN;
        let e = Walker::new(RimlessWheel, p).unwrap_err();
        assert_eq!(
            e.to_string(),
            "parameter `m` = NaN: must be a finite number"
        );
    }
}

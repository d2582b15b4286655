//! The contract between generated walker code and the runtime.
//!
//! `gaitlab-codegen` turns a spec into a module with a unit struct implementing [`Model`]:
//! static metadata ([`ModelInfo`]) plus the derived equations, each generic over [`Scalar`] so
//! the runtime can evaluate them in `f64` or in dual numbers. Coordinates are always the full
//! set declared in the spec; a mode *locks* some of them (holds them fixed with zero velocity)
//! and activates holonomic constraints. The dynamics of a mode are
//!
//! ```text
//! M_ff(q) q̈_f + N_ff(q, q̇) q̇_f + V′_f(q) = G_fᵀ λ,      G_f q̈_f = −Ġ q̇      (thesis 3.18, 5.23–5.24)
//! ```
//!
//! where `f` are the mode's free coordinates and `G` the Jacobian of its active constraints.

use crate::scalar::Scalar;

/// Crossing direction of a guard: the integrator's event direction (generated code names it
/// `Crossing`).
pub use crate::ode::Direction as Crossing;

/// Documentation of one parameter of a spec.
#[derive(Clone, Copy, Debug)]
pub struct ParamInfo {
    pub name: &'static str,
    pub default: f64,
    pub unit: &'static str,
    pub doc: &'static str,
    /// For per-leg parameters (`mu_A`): the base name (`mu`) and the leg index (0 = A).
    pub leg: Option<(&'static str, usize)>,
    /// Line of the spec where the parameter is declared (for error messages).
    pub line: u32,
    /// Declared `integer = true`: only whole-number values are accepted ([`ParamInfo::accepts`]).
    pub integer: bool,
}

impl ParamInfo {
    /// Whether `value` is admissible *as input* for this parameter: any value for a real
    /// parameter, a whole number (`value.fract() == 0`) for an integer one. The front ends
    /// check their inputs with it; binding does not (continuations may pass through values in
    /// between, where the equations are just as smooth). Finiteness and the spec's checks are
    /// validated when binding.
    pub fn accepts(&self, value: f64) -> bool {
        !self.integer || value.fract() == 0.0
    }
}

/// A derived parameter (an expression of parameters), documented for users.
#[derive(Clone, Copy, Debug)]
pub struct DerivedInfo {
    pub name: &'static str,
    pub unit: &'static str,
    pub doc: &'static str,
    pub expr: &'static str,
}

#[derive(Clone, Copy, Debug)]
pub struct CoordInfo {
    pub name: &'static str,
    pub unit: &'static str,
    pub doc: &'static str,
}

/// Which physical leg plays which role. `roles[r]` is the leg (0 = A, 1 = B) in role `r`;
/// role 0 is the stance leg at the start of a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LegAssignment(pub u8);

impl LegAssignment {
    /// Leg A in role 1 (stance), leg B in role 2.
    pub const A_STANCE: LegAssignment = LegAssignment(0);
    pub const B_STANCE: LegAssignment = LegAssignment(1);
    pub fn swapped(self) -> Self {
        LegAssignment(1 - self.0)
    }
    /// The physical leg (0 = A, 1 = B) in role `role` (0 = stance/role 1, 1 = swing/role 2).
    pub fn leg_in_role(self, role: usize) -> usize {
        (self.0 as usize + role) % 2
    }
    pub fn stance_leg(self) -> usize {
        self.leg_in_role(0)
    }
}

#[derive(Clone, Copy, Debug)]
pub struct LegsInfo {
    /// Physical legs, e.g. `["A", "B"]`.
    pub names: [&'static str; 2],
    /// Role suffixes used in expressions, e.g. `["1", "2"]`.
    pub roles: [&'static str; 2],
    /// Base names of per-leg parameters, e.g. `["mu", "beta", "R"]`.
    pub per_leg: &'static [&'static str],
}

/// What happens when a guard fires.
#[derive(Clone, Copy, Debug)]
pub enum GuardAction {
    /// Apply `reset` (index into [`ModelInfo::resets`], if any) and continue in mode `next`.
    Transition { next: usize, reset: Option<usize> },
    /// Stop: the walker failed (fell, took off, ...). `message` explains why.
    Fail { message: &'static str },
}

#[derive(Clone, Copy, Debug)]
pub struct GuardInfo {
    pub name: &'static str,
    /// Index of the guard function ([`Model::guard`]).
    pub function: usize,
    pub direction: Crossing,
    /// Indices of side conditions ([`Model::condition`]) that must all be positive.
    pub conditions: &'static [usize],
    pub action: GuardAction,
    /// Human-readable guard and conditions, as written in the spec.
    pub text: &'static str,
}

#[derive(Clone, Copy, Debug)]
pub struct ModeInfo {
    pub name: &'static str,
    /// Coordinates held fixed (with zero velocity) in this mode.
    pub locked: &'static [usize],
    /// Free coordinates (complement of `locked`, in declaration order).
    pub free: &'static [usize],
    /// Active holonomic constraints (indices into [`ModelInfo::constraints`]).
    pub constraints: &'static [usize],
    pub guards: &'static [GuardInfo],
}

/// The velocity jump at a reset.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImpactLaw {
    /// Velocities are carried over unchanged (only projected onto the new mode).
    None,
    /// Perfectly plastic impact: `M (q̇⁺ − q̇⁻) = Gᵀ Λ`, `G q̇⁺ = 0` (no slip, no bounce).
    Plastic,
    /// Kinetic energy is kept: the plastic impulses plus a push-off impulse along the
    /// generalized coordinate `push_off`, sized so that `K⁺ = K⁻` (thesis 5.1.3, as read in
    /// docs/models.md).
    EnergyConserving { push_off: usize },
}

#[derive(Clone, Copy, Debug)]
pub struct ResetInfo {
    pub name: &'static str,
    /// Coordinates whose positions are assigned before the impact ([`Model::reset_set`]).
    pub set: &'static [usize],
    pub law: ImpactLaw,
    /// Constraints (in the next mode's coordinates) that carry the impulse, in addition to the
    /// next mode's locked coordinates.
    pub contact: &'static [usize],
    /// Legs exchange roles after the impact (the swing leg becomes the stance leg).
    pub swap_legs: bool,
    /// Whether a relabelling map is applied before the impact ([`Model::reset_map`]).
    pub has_map: bool,
}

#[derive(Clone, Copy, Debug)]
pub struct ConstraintInfo {
    pub name: &'static str,
    pub rows: usize,
    /// Offset of the first row in the stacked constraint vector.
    pub offset: usize,
}

#[derive(Clone, Copy, Debug)]
pub struct PointInfo {
    pub name: &'static str,
    pub doc: &'static str,
    /// The frame the point is given in (`frame = ...`), or whose foot's ground contact it is
    /// (`contact = ...`); `None` for points given by `x` and `y`.
    pub frame: Option<&'static str>,
    /// For a `contact` point: the foot touching the ground there (index into
    /// [`ModelInfo::feet`]).
    pub foot: Option<usize>,
    /// The first body placed at this point (same frame, same position; index into
    /// [`ModelInfo::bodies`]).
    pub body: Option<usize>,
}

/// The shape of a foot (`[feet]`, docs/spec.md 4.8).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FootShape {
    Point,
    /// A circle of radius [`Model::foot_radius`].
    Circle,
    /// A curve given by its contact point as a function of the contact angle.
    Curve,
}

#[derive(Clone, Copy, Debug)]
pub struct FootInfo {
    pub name: &'static str,
    pub shape: FootShape,
}

#[derive(Clone, Copy, Debug)]
pub struct ScalarInfo {
    pub name: &'static str,
    pub unit: &'static str,
    pub doc: &'static str,
}

#[derive(Clone, Copy, Debug)]
pub struct CheckInfo {
    pub text: &'static str,
    pub message: &'static str,
    /// Parameters the check depends on (named in the error).
    pub params: &'static [&'static str],
    pub line: u32,
}

/// Gait-level settings of a spec: where a step begins, the initial guess, limits.
#[derive(Clone, Copy, Debug)]
pub struct GaitInfo {
    /// Mode in which a step begins.
    pub start_mode: usize,
    /// The guard (mode index, guard index within the mode) whose firing ends a step; the
    /// Poincaré section is the state just after its reset.
    pub section: (usize, usize),
    /// Guard after which the *leading* foot touches down (for gait characteristics): (mode, guard).
    pub touchdown: (usize, usize),
    /// Guard at which the trailing foot lifts off, if it is not the same as `touchdown`.
    pub liftoff: Option<(usize, usize)>,
    /// Parameter holding the total mechanical energy, for conservative walkers.
    pub energy_param: Option<usize>,
    /// Longest a step may last before the walker is declared stuck (model time).
    pub max_step_time: f64,
    /// Output point giving the hip position (for `phase` and `animate`), where the spec
    /// names one.
    pub hip_point: Option<usize>,
    /// Output points giving the contact points of the stance and swing feet (the swing foot's
    /// where the spec names one).
    pub stance_contact_point: usize,
    pub swing_contact_point: Option<usize>,
    /// Scalar output giving the inter-leg angle (reported at touchdown), where the spec names
    /// one.
    pub interleg_angle: Option<usize>,
}

/// Static description of a generated model.
#[derive(Clone, Copy, Debug)]
pub struct ModelInfo {
    pub name: &'static str,
    pub title: &'static str,
    pub spec_file: &'static str,
    /// FNV-1a hash of the spec text the code was generated from.
    pub spec_hash: u64,
    pub generator: &'static str,
    pub parameters: &'static [ParamInfo],
    pub derived: &'static [DerivedInfo],
    pub legs: Option<LegsInfo>,
    pub coordinates: &'static [CoordInfo],
    pub modes: &'static [ModeInfo],
    pub resets: &'static [ResetInfo],
    pub constraints: &'static [ConstraintInfo],
    pub points: &'static [PointInfo],
    pub scalars: &'static [ScalarInfo],
    pub checks: &'static [CheckInfo],
    pub gait: Option<GaitInfo>,
    /// Initial guess at the section (leg A in stance): full coordinate vector.
    pub guess_q: &'static [f64],
    pub guess_qd: &'static [f64],
    /// Masses of all bodies, by name (validated positive).
    pub bodies: &'static [&'static str],
    /// Every `[feet]` entry, in declaration order.
    pub feet: &'static [FootInfo],
}

impl ModelInfo {
    pub fn nq(&self) -> usize {
        self.coordinates.len()
    }
    pub fn param_index(&self, name: &str) -> Option<usize> {
        self.parameters.iter().position(|p| p.name == name)
    }
    pub fn coord_index(&self, name: &str) -> Option<usize> {
        self.coordinates.iter().position(|c| c.name == name)
    }
    pub fn point_index(&self, name: &str) -> Option<usize> {
        self.points.iter().position(|c| c.name == name)
    }
    pub fn scalar_index(&self, name: &str) -> Option<usize> {
        self.scalars.iter().position(|c| c.name == name)
    }
    pub fn n_constraint_rows(&self) -> usize {
        self.constraints.iter().map(|c| c.rows).sum()
    }
    /// Names of the two legs (`[legs] names`; "A" and "B" for a spec without `[legs]`).
    pub fn leg_names(&self) -> [&'static str; 2] {
        self.legs.map(|l| l.names).unwrap_or(["A", "B"])
    }
    /// The label of physical leg `leg` in reports: its `[legs]` name, or "" for a spec
    /// without `[legs]` (whose steps are not labelled by leg).
    pub fn leg_label(&self, leg: usize) -> &'static str {
        self.legs.map(|l| l.names[leg]).unwrap_or("")
    }
    pub fn default_params(&self) -> Vec<f64> {
        self.parameters.iter().map(|p| p.default).collect()
    }
}

/// A generated walker model. All array arguments are full-length (every coordinate); matrices
/// are row-major `nq × nq`. `B` is the parameter set bound to a leg assignment.
pub trait Model: Clone + Send + Sync + 'static {
    /// Parameters bound to a leg assignment, with every derived parameter evaluated.
    type Bound: Clone + Send + Sync + std::fmt::Debug + 'static;

    fn info(&self) -> &'static ModelInfo;

    /// The largest number of free coordinates of any mode ([`ModeInfo::free`]). The
    /// variational equations of a mode with `nf` free coordinates evaluate the model in dual
    /// numbers with `2 nf` parts, so a [`crate::erased::DynModel`] compiles the model's
    /// functions for dual numbers of at most `2 MAX_FREE` parts. The default, 8, is the most
    /// the runtime supports; generated models give their own.
    const MAX_FREE: usize = 8;

    /// Whether the batch simulator's lockstep trial is compiled for wider vector instruction
    /// sets with this model ([`crate::simd`]): `true` for [`crate::erased::DynModel`], the
    /// model of the commands and studies, whose lane functions have their own copies. A
    /// model's own type runs the portable copy: each copy compiles the trial again for each
    /// model type and lane count, which the tests' many model types would pay in build time.
    const WIDE_BATCH: bool = false;

    /// Bind raw parameter values (in [`ModelInfo::parameters`] order) to a leg assignment.
    fn bind(&self, params: &[f64], legs: LegAssignment) -> Self::Bound;

    /// Value of check `i` ([`ModelInfo::checks`]); the check holds when the value is > 0.
    fn check(&self, i: usize, params: &[f64]) -> f64;

    /// Masses of the bodies (for validation), in [`ModelInfo::bodies`] order.
    fn body_masses(&self, b: &Self::Bound, out: &mut [f64]);

    /// Radius of foot `foot` ([`ModelInfo::feet`]) with the bound parameters: the spec's
    /// `radius` expression for a circle, 0 for a point foot and for a curve (whose radius
    /// varies along it).
    fn foot_radius(&self, foot: usize, b: &Self::Bound) -> f64;

    /// The `[gait] guess` at the section (leg A in stance) for raw parameter values `params`
    /// (in [`ModelInfo::parameters`] order): full `q` and `q̇`. Guess entries given as
    /// expressions of the parameters are evaluated with `params`; the default returns
    /// [`ModelInfo::guess_q`] and [`ModelInfo::guess_qd`] (every entry a number).
    fn guess(&self, params: &[f64], q: &mut [f64], qd: &mut [f64]) {
        let _ = params;
        q.copy_from_slice(self.info().guess_q);
        qd.copy_from_slice(self.info().guess_qd);
    }

    /// Mass matrix M(q) (thesis 3.17).
    fn mass_matrix<S: Scalar>(&self, b: &Self::Bound, q: &[S], out: &mut [S]);
    /// Coriolis/centrifugal matrix N(q, q̇) in Christoffel form (Ṁ − 2N skew-symmetric).
    fn coriolis_matrix<S: Scalar>(&self, b: &Self::Bound, q: &[S], qd: &[S], out: &mut [S]);
    /// Gradient of the potential V′(q) (thesis 3.21).
    fn potential_gradient<S: Scalar>(&self, b: &Self::Bound, q: &[S], out: &mut [S]);
    fn kinetic_energy<S: Scalar>(&self, b: &Self::Bound, q: &[S], qd: &[S]) -> S;
    fn potential_energy<S: Scalar>(&self, b: &Self::Bound, q: &[S]) -> S;

    /// Reduced dynamics of `mode`: the free-free block of M (row-major `nf × nf`) and the
    /// free part of `N q̇ + V′` with the locked velocities zero (length `nf`). `qd` is full
    /// length; locked entries are ignored.
    fn mode_dynamics<S: Scalar>(
        &self,
        mode: usize,
        b: &Self::Bound,
        q: &[S],
        qd: &[S],
        m_out: &mut [S],
        h_out: &mut [S],
    );

    /// The accelerations `q̈_f` of an unconstrained `mode` into `qdd_f` (length `nf`): the
    /// reduced dynamics of [`Model::mode_dynamics`] and the solve of `M_ff q̈_f = −h_f`
    /// (thesis 3.18) in one generated function, the solve unrolled
    /// ([`crate::linalg::ldlt_solve_inline`], the same operations as
    /// [`crate::linalg::ldlt_solve`]). `None` where the model has no such function (modes
    /// with constraints or more than four free coordinates): the caller solves. `Some(Err)`
    /// carries the column of a pivot that is not positive.
    fn mode_accelerations<S: Scalar>(
        &self,
        mode: usize,
        b: &Self::Bound,
        q: &[S],
        qd: &[S],
        qdd_f: &mut [S],
    ) -> Option<Result<(), crate::linalg::Singular>> {
        let _ = (mode, b, q, qd, qdd_f);
        None
    }

    /// Constraint `c`: its value (length `rows`), Jacobian (row-major `rows × nq`) and the
    /// velocity-product term `Ġ q̇` (length `rows`).
    fn constraint<S: Scalar>(&self, c: usize, b: &Self::Bound, q: &[S], out: &mut [S]);
    fn constraint_jacobian<S: Scalar>(&self, c: usize, b: &Self::Bound, q: &[S], out: &mut [S]);
    fn constraint_bias<S: Scalar>(
        &self,
        c: usize,
        b: &Self::Bound,
        q: &[S],
        qd: &[S],
        out: &mut [S],
    );

    /// Guard function `g` at (q, q̇).
    fn guard<S: Scalar>(&self, g: usize, b: &Self::Bound, q: &[S], qd: &[S]) -> S;
    /// Side condition `c` at (q, q̇): holds when positive.
    fn condition(&self, c: usize, b: &Self::Bound, q: &[f64], qd: &[f64]) -> f64;

    /// Positions assigned before the impact of reset `r`: writes the full coordinate vector.
    fn reset_set<S: Scalar>(&self, r: usize, b: &Self::Bound, q: &[S], out: &mut [S]);
    /// Relabelling map of reset `r` (applied before its impact): writes the full new
    /// coordinate vector (evaluated with the pre-swap parameters).
    fn reset_map<S: Scalar>(&self, r: usize, b: &Self::Bound, q: &[S], out: &mut [S]);
    /// Jacobian ∂map/∂q of the relabelling (row-major `nq × nq`; identity without a map), which
    /// carries velocities through the relabelling: `q̇⁺ = (∂map/∂q) q̇`.
    fn reset_map_jacobian<S: Scalar>(&self, r: usize, b: &Self::Bound, q: &[S], out: &mut [S]);

    /// Output point `i`: position (X, Y) in the slope frame, its Jacobian (row-major `2 × nq`)
    /// and `J̇ q̇` (length 2).
    fn point<S: Scalar>(&self, i: usize, b: &Self::Bound, q: &[S], out: &mut [S; 2]);
    fn point_jacobian<S: Scalar>(&self, i: usize, b: &Self::Bound, q: &[S], out: &mut [S]);
    fn point_bias<S: Scalar>(&self, i: usize, b: &Self::Bound, q: &[S], qd: &[S], out: &mut [S; 2]);
    /// Scalar output `i` at (q, q̇).
    fn scalar<S: Scalar>(&self, i: usize, b: &Self::Bound, q: &[S], qd: &[S]) -> S;

    /// Total mass and the slope-frame gravity vector (per unit mass), for ground reaction forces.
    fn total_mass(&self, b: &Self::Bound) -> f64;
    fn gravity(&self, b: &Self::Bound) -> [f64; 2];
    /// Centre of mass position, Jacobian (2 × nq) and J̇q̇.
    fn com<S: Scalar>(&self, b: &Self::Bound, q: &[S], out: &mut [S; 2]);
    fn com_jacobian<S: Scalar>(&self, b: &Self::Bound, q: &[S], out: &mut [S]);
    fn com_bias<S: Scalar>(&self, b: &Self::Bound, q: &[S], qd: &[S], out: &mut [S; 2]);
}

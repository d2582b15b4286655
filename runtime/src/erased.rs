//! A model behind a pointer: [`DynModel`], one concrete [`Model`] type for every generated
//! model, so that code generic over the model (the commands, the studies, the searches) is
//! compiled once rather than once per model.
//!
//! Each generated model is an [`ErasedModel`] (a blanket impl): an object-safe copy of
//! [`Model`] whose scalar-generic methods are instantiated for the scalar types the runtime
//! evaluates models in ([`ErasedEval`] for `f64`, [`Dual<K>`] with `K = 2, 4, …, 16` and
//! [`Lanes<L>`] with `L = 4, 8`). A model function is compiled only for the scalars its
//! method is used in (its groups in the list of methods in this module's source), and for
//! dual numbers of at most `2 ·` [`Model::MAX_FREE`] parts. [`DynModel`] implements [`Model`]
//! by calling them through the vtable, and its [`DynBound`] carries the model's own bound
//! parameters.
//!
//! What stays per model is the generated equations (their instances for those scalars); the
//! integrators, the hybrid executor and everything above them are instantiated for
//! `DynModel` once. The cost is one indirect call per evaluation of a model function (a
//! right-hand side of the pw walker is one call of about 60 ns).
//!
//! Evaluating a `DynModel` in a scalar type outside that set panics naming the type: use the
//! concrete model there (every scalar type the runtime itself uses is in the set).

use std::any::TypeId;
use std::fmt;
use std::sync::Arc;

use crate::lanes::Lanes;
use crate::linalg::Singular;
use crate::model::{LegAssignment, Model, ModelInfo};
use crate::scalar::{Dual, Scalar};

/// A model's bound parameters ([`Model::Bound`]) behind a shared pointer, with the type they
/// were made as.
#[derive(Clone)]
pub struct DynBound {
    type_id: TypeId,
    /// The address of `value`'s data, kept so that [`DynBound::get`] need not compute it from
    /// the vtable's alignment at every evaluation.
    data: *const (),
    value: Arc<dyn BoundValue>,
}

// SAFETY: `data` points into `value`, which is `Send + Sync` (`BoundValue`) and lives as long as
// the `DynBound` (and its clones, which share the `Arc`); it is only read through `get`.
unsafe impl Send for DynBound {}
unsafe impl Sync for DynBound {}

/// What a [`Model::Bound`] is: shareable between threads and printable.
trait BoundValue: fmt::Debug + Send + Sync + 'static {}
impl<T: fmt::Debug + Send + Sync + 'static> BoundValue for T {}

impl DynBound {
    /// `bound`, erased.
    pub fn new<B: fmt::Debug + Send + Sync + 'static>(bound: B) -> DynBound {
        let value: Arc<dyn BoundValue> = Arc::new(bound);
        DynBound {
            type_id: TypeId::of::<B>(),
            data: Arc::as_ptr(&value) as *const (),
            value,
        }
    }

    /// The bound parameters as the type `B` they were made as; `None` for another type.
    #[inline(always)]
    pub fn get<B: 'static>(&self) -> Option<&B> {
        if self.type_id == TypeId::of::<B>() {
            // SAFETY: `value` was made from an `Arc<B>` (`new`, the only constructor), as
            // `type_id` records, and `data` is its data pointer, so it points to a live `B`.
            Some(unsafe { &*(self.data as *const B) })
        } else {
            None
        }
    }
}

impl fmt::Debug for DynBound {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.value.fmt(f)
    }
}

/// `M`'s bound parameters in `b`. Panics when `b` was bound by another model: a
/// [`DynModel`] only ever receives the bounds it made (a [`crate::walker::Walker`] keeps its
/// model and bounds together).
#[inline(always)]
fn bound_of<M: Model>(b: &DynBound) -> &M::Bound {
    match b.get::<M::Bound>() {
        Some(b) => b,
        None => wrong_bound::<M>(b),
    }
}

#[cold]
#[inline(never)]
fn wrong_bound<M: Model>(b: &DynBound) -> ! {
    panic!(
        "model {} was given parameters bound by another model ({b:?})",
        std::any::type_name::<M>()
    )
}

/// `value` as the type `B`, which is the type `A`: the identity (callers check the
/// [`TypeId`]s, which the compiler folds).
#[inline(always)]
fn same_type<A: 'static, B: 'static>(value: A) -> B {
    assert!(TypeId::of::<A>() == TypeId::of::<B>());
    let value = std::mem::ManuallyDrop::new(value);
    // SAFETY: `A` and `B` are the same type (asserted above).
    unsafe { std::mem::transmute_copy::<A, B>(&value) }
}

/// `$yes` when the scalar group `$g` is one of the list, else `$no` (the groups of a method
/// in the list of methods below).
macro_rules! if_group {
    ($g:ident; []; $yes:block; $no:block) => { $no };
    (F64; [F64 $($rest:ident)*]; $yes:block; $no:block) => { $yes };
    (Dual; [Dual $($rest:ident)*]; $yes:block; $no:block) => { $yes };
    (Lanes; [Lanes $($rest:ident)*]; $yes:block; $no:block) => { $yes };
    ($g:ident; [$other:ident $($rest:ident)*]; $yes:block; $no:block) => {
        if_group!($g; [$($rest)*]; $yes; $no)
    };
}

/// Writes [`ErasedEval`] (the scalar-generic methods of [`Model`], for one scalar type), its
/// impl for every model, and [`DynModel`]'s [`Model`] impl, from one list of the methods.
/// Each entry is the scalar groups, then `name(args before the bound; b; args after it) ->
/// return`. The groups are those the runtime evaluates the method in: `F64`, `Dual` (the
/// variational equations and saltation matrices: [`crate::variational`]) and `Lanes` (the
/// batch: [`crate::batch`]). In the other groups the method panics, and its model function is
/// not compiled for those scalars. The three branches of the impl repeat the call: each must
/// be a branch on a constant of `S` of its own for rustc to leave the others uncompiled.
macro_rules! erased_model {
    ($(
        [$($group:ident)*] fn $name:ident($($pre:ident: $pty:ty),* ; b ; $($arg:ident: $aty:ty),*) $(-> $ret:ty)?;
    )*) => {
        /// The scalar-generic methods of [`Model`] for the scalar `S`, object-safe (the
        /// bound parameters erased into a [`DynBound`]). Documented on [`Model`].
        pub trait ErasedEval<S: Scalar>: Send + Sync {
            $(
                fn $name(&self, $($pre: $pty,)* b: &DynBound, $($arg: $aty),*) $(-> $ret)?;
            )*
        }

        impl<M: Model, S: Scalar> ErasedEval<S> for M {
            $(
                #[inline]
                #[allow(unused_variables)]
                fn $name(&self, $($pre: $pty,)* b: &DynBound, $($arg: $aty),*) $(-> $ret)? {
                    // The branches are constants of `S`: the model function is only compiled
                    // for the scalars of the method's groups.
                    if S::LANES {
                        if_group!(Lanes; [$($group)*];
                            {
                                // The copy for the processor's widest vector instructions
                                // (`crate::simd`: the same bits in each).
                                $crate::simd_dispatch! {
                                    #[inline]
                                    fn wide[M: Model, S: Scalar](
                                        m: &M, $($pre: $pty,)* b: &M::Bound, $($arg: $aty),*
                                    ) $(-> $ret)? {
                                        Model::$name(m, $($pre,)* b, $($arg),*)
                                    }
                                }
                                wide(self, $($pre,)* bound_of::<M>(b), $($arg),*)
                            };
                            { unsupported_method(stringify!($name), std::any::type_name::<S>()) })
                    } else if S::DUAL {
                        if DualFits::<M, S>::OK {
                            if_group!(Dual; [$($group)*];
                                { Model::$name(self, $($pre,)* bound_of::<M>(b), $($arg),*) };
                                { unsupported_method(stringify!($name), std::any::type_name::<S>()) })
                        } else {
                            dual_too_large::<M, S>()
                        }
                    } else {
                        if_group!(F64; [$($group)*];
                            { Model::$name(self, $($pre,)* bound_of::<M>(b), $($arg),*) };
                            { unsupported_method(stringify!($name), std::any::type_name::<S>()) })
                    }
                }
            )*
        }

        impl Model for DynModel {
            type Bound = DynBound;
            const WIDE_BATCH: bool = true;

            #[inline]
            fn info(&self) -> &'static ModelInfo {
                self.0.erased_info()
            }
            fn bind(&self, params: &[f64], legs: LegAssignment) -> DynBound {
                self.0.erased_bind(params, legs)
            }
            fn check(&self, i: usize, params: &[f64]) -> f64 {
                self.0.erased_check(i, params)
            }
            fn body_masses(&self, b: &DynBound, out: &mut [f64]) {
                self.0.erased_body_masses(b, out)
            }
            fn foot_radius(&self, foot: usize, b: &DynBound) -> f64 {
                self.0.erased_foot_radius(foot, b)
            }
            fn guess(&self, params: &[f64], q: &mut [f64], qd: &mut [f64]) {
                self.0.erased_guess(params, q, qd)
            }
            #[inline]
            fn condition(&self, c: usize, b: &DynBound, q: &[f64], qd: &[f64]) -> f64 {
                self.0.erased_condition(c, b, q, qd)
            }
            fn total_mass(&self, b: &DynBound) -> f64 {
                self.0.erased_total_mass(b)
            }
            fn gravity(&self, b: &DynBound) -> [f64; 2] {
                self.0.erased_gravity(b)
            }
            $(
                #[inline(always)]
                fn $name<S: Scalar>(&self, $($pre: $pty,)* b: &DynBound, $($arg: $aty),*) $(-> $ret)? {
                    evaluator::<S>(self.0).$name($($pre,)* b, $($arg),*)
                }
            )*
        }
    };
}

erased_model! {
    [F64 Dual] fn mass_matrix(; b; q: &[S], out: &mut [S]);
    [F64] fn coriolis_matrix(; b; q: &[S], qd: &[S], out: &mut [S]);
    [F64] fn potential_gradient(; b; q: &[S], out: &mut [S]);
    [F64] fn kinetic_energy(; b; q: &[S], qd: &[S]) -> S;
    [F64] fn potential_energy(; b; q: &[S]) -> S;
    [F64 Dual Lanes] fn mode_dynamics(mode: usize; b; q: &[S], qd: &[S], m_out: &mut [S], h_out: &mut [S]);
    [F64 Dual] fn mode_accelerations(mode: usize; b; q: &[S], qd: &[S], qdd_f: &mut [S])
        -> Option<Result<(), Singular>>;
    [F64] fn constraint(c: usize; b; q: &[S], out: &mut [S]);
    [F64 Dual] fn constraint_jacobian(c: usize; b; q: &[S], out: &mut [S]);
    [F64 Dual] fn constraint_bias(c: usize; b; q: &[S], qd: &[S], out: &mut [S]);
    [F64 Dual Lanes] fn guard(g: usize; b; q: &[S], qd: &[S]) -> S;
    [F64 Dual] fn reset_set(r: usize; b; q: &[S], out: &mut [S]);
    [F64 Dual] fn reset_map(r: usize; b; q: &[S], out: &mut [S]);
    [F64 Dual] fn reset_map_jacobian(r: usize; b; q: &[S], out: &mut [S]);
    [F64] fn point(i: usize; b; q: &[S], out: &mut [S; 2]);
    [F64] fn point_jacobian(i: usize; b; q: &[S], out: &mut [S]);
    [F64] fn point_bias(i: usize; b; q: &[S], qd: &[S], out: &mut [S; 2]);
    [F64] fn scalar(i: usize; b; q: &[S], qd: &[S]) -> S;
    [F64] fn com(; b; q: &[S], out: &mut [S; 2]);
    [F64] fn com_jacobian(; b; q: &[S], out: &mut [S]);
    [F64] fn com_bias(; b; q: &[S], qd: &[S], out: &mut [S; 2]);
}

/// Whether the model's variational equations use dual numbers of the scalar `S`'s size: at
/// most twice [`Model::MAX_FREE`] parts. A constant, so that the model's functions are not
/// compiled for larger dual numbers.
struct DualFits<M, S>(std::marker::PhantomData<(M, S)>);

impl<M: Model, S: Scalar> DualFits<M, S> {
    const OK: bool = S::DUAL_PARTS <= 2 * M::MAX_FREE;
}

/// A model function called through a [`DynModel`] in dual numbers larger than the model's
/// modes need ([`DualFits`]).
#[cold]
#[inline(never)]
fn dual_too_large<M: Model, S>() -> ! {
    panic!(
        "a DynModel of {} (at most {} free coordinates) does not evaluate in {}",
        std::any::type_name::<M>(),
        M::MAX_FREE,
        std::any::type_name::<S>()
    )
}

/// A model function called through a [`DynModel`] in a scalar type that the runtime does not
/// evaluate it in (the groups of the list of methods).
#[cold]
#[inline(never)]
fn unsupported_method(method: &str, scalar: &str) -> ! {
    panic!(
        "a DynModel does not evaluate {method} in {scalar}: use the concrete model for that, \
         or add the scalar's group to the method in gaitlab_runtime::erased"
    )
}

/// Writes [`ErasedModel`] with one [`ErasedEval`] supertrait per supported scalar type, and
/// [`evaluator`], which picks the one of a scalar type.
macro_rules! supported_scalars {
    ($($s:ty),+ $(,)?) => {
        /// A [`Model`] behind a pointer (see the module documentation): the methods of
        /// [`Model`] that do not depend on the scalar type, and through its supertraits the
        /// others for every supported scalar type. Every model is one (a blanket impl).
        pub trait ErasedModel: Send + Sync + 'static $(+ ErasedEval<$s>)+ {
            /// [`Model::info`].
            fn erased_info(&self) -> &'static ModelInfo;
            /// [`Model::bind`], erased.
            fn erased_bind(&self, params: &[f64], legs: LegAssignment) -> DynBound;
            /// [`Model::check`].
            fn erased_check(&self, i: usize, params: &[f64]) -> f64;
            /// [`Model::body_masses`].
            fn erased_body_masses(&self, b: &DynBound, out: &mut [f64]);
            /// [`Model::foot_radius`].
            fn erased_foot_radius(&self, foot: usize, b: &DynBound) -> f64;
            /// [`Model::guess`].
            fn erased_guess(&self, params: &[f64], q: &mut [f64], qd: &mut [f64]);
            /// [`Model::condition`].
            fn erased_condition(&self, c: usize, b: &DynBound, q: &[f64], qd: &[f64]) -> f64;
            /// [`Model::total_mass`].
            fn erased_total_mass(&self, b: &DynBound) -> f64;
            /// [`Model::gravity`].
            fn erased_gravity(&self, b: &DynBound) -> [f64; 2];
        }

        /// The methods of `model` for the scalar `S`. Panics for a scalar type outside the
        /// supported set (see the module documentation).
        #[inline(always)]
        fn evaluator<S: Scalar>(model: &'static dyn ErasedModel) -> &'static dyn ErasedEval<S> {
            $(
                if TypeId::of::<S>() == TypeId::of::<$s>() {
                    let e: &'static dyn ErasedEval<$s> = model;
                    return same_type(e);
                }
            )+
            unsupported_scalar::<S>()
        }

        /// The scalar types a [`DynModel`] evaluates in.
        pub const SUPPORTED_SCALARS: &[&str] = &[$(stringify!($s)),+];
    };
}

supported_scalars!(
    f64,
    Dual<2>,
    Dual<4>,
    Dual<6>,
    Dual<8>,
    Dual<10>,
    Dual<12>,
    Dual<14>,
    Dual<16>,
    Lanes<4>,
    Lanes<8>,
);

#[cold]
#[inline(never)]
fn unsupported_scalar<S>() -> ! {
    panic!(
        "a DynModel evaluates in {}, not in {}: use the concrete model for that scalar type",
        SUPPORTED_SCALARS.join(", "),
        std::any::type_name::<S>()
    )
}

impl<M: Model> ErasedModel for M {
    fn erased_info(&self) -> &'static ModelInfo {
        Model::info(self)
    }
    fn erased_bind(&self, params: &[f64], legs: LegAssignment) -> DynBound {
        DynBound::new(Model::bind(self, params, legs))
    }
    fn erased_check(&self, i: usize, params: &[f64]) -> f64 {
        Model::check(self, i, params)
    }
    fn erased_body_masses(&self, b: &DynBound, out: &mut [f64]) {
        Model::body_masses(self, bound_of::<M>(b), out)
    }
    fn erased_foot_radius(&self, foot: usize, b: &DynBound) -> f64 {
        Model::foot_radius(self, foot, bound_of::<M>(b))
    }
    fn erased_guess(&self, params: &[f64], q: &mut [f64], qd: &mut [f64]) {
        Model::guess(self, params, q, qd)
    }
    fn erased_condition(&self, c: usize, b: &DynBound, q: &[f64], qd: &[f64]) -> f64 {
        Model::condition(self, c, bound_of::<M>(b), q, qd)
    }
    fn erased_total_mass(&self, b: &DynBound) -> f64 {
        Model::total_mass(self, bound_of::<M>(b))
    }
    fn erased_gravity(&self, b: &DynBound) -> [f64; 2] {
        Model::gravity(self, bound_of::<M>(b))
    }
}

/// Any generated model, as one type (see the module documentation): `DynModel::new(&Pw)`.
#[derive(Clone, Copy)]
pub struct DynModel(&'static dyn ErasedModel);

impl DynModel {
    /// `model`, erased.
    pub const fn new(model: &'static dyn ErasedModel) -> DynModel {
        DynModel(model)
    }

    /// The erased model.
    pub fn erased(&self) -> &'static dyn ErasedModel {
        self.0
    }
}

impl fmt::Debug for DynModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "DynModel({})", self.0.erased_info().name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gait::{section_state, simulate_steps};
    use crate::hybrid::SimOptions;
    use crate::testing::{self, ALPHA, RimlessWheel};
    use crate::variational::step_with_jacobian;
    use crate::walker::Walker;

    static WHEEL: DynModel = DynModel::new(&RimlessWheel);

    fn dyn_walker() -> Walker<DynModel> {
        Walker::with_defaults(WHEEL).expect("valid parameters")
    }

    /// Ten steps of the erased wheel are the concrete wheel's, bit for bit.
    #[test]
    fn the_erased_model_steps_as_the_concrete_one() {
        let (w, d) = (testing::walker(), dyn_walker());
        let p = testing::section_point(-ALPHA + 0.05, 1.9);
        let opts = SimOptions::default();
        let a = simulate_steps(&w, &p, 10, &opts).unwrap();
        let b = simulate_steps(&d, &p, 10, &opts).unwrap();
        assert_eq!(a.times, b.times);
        for (x, y) in a.points.iter().zip(&b.points) {
            assert_eq!(x.x, y.x);
        }
        assert_eq!(a.events.len(), b.events.len());
    }

    /// The step map's Jacobian (dual numbers, `Dual<2>` for the wheel) is the same too.
    #[test]
    fn the_erased_model_has_the_same_step_jacobian() {
        let (w, d) = (testing::walker(), dyn_walker());
        let p = testing::section_point(-ALPHA + 0.05, 1.9);
        let opts = SimOptions::default();
        let a = step_with_jacobian(&w, &section_state(&w, &p, &w.guess_q), &opts).unwrap();
        let b = step_with_jacobian(&d, &section_state(&d, &p, &d.guess_q), &opts).unwrap();
        assert_eq!(a.jacobian, b.jacobian);
        assert_eq!(a.state.q, b.state.q);
        assert_eq!(a.state.qd, b.state.qd);
    }

    /// Every supported scalar reaches the concrete model's function: the mass matrix in dual
    /// numbers and the reduced dynamics in lanes, against `f64`.
    #[test]
    fn every_supported_scalar_evaluates_the_model() {
        let b = WHEEL.bind(&testing::INFO.default_params(), LegAssignment::A_STANCE);
        let q = [0.1, -0.2, 0.3];
        let mut want = [0.0; 9];
        Model::mass_matrix(&RimlessWheel, &testing::wheel(), &q, &mut want);
        let mut got = [0.0; 9];
        Model::mass_matrix(&WHEEL, &b, &q, &mut got);
        assert_eq!(got, want);
        fn dual<const K: usize>(b: &DynBound, q: &[f64; 3], want: &[f64; 9]) {
            let qd = q.map(Dual::<K>::cst);
            let mut out = [Dual::<K>::cst(0.0); 9];
            Model::mass_matrix(&WHEEL, b, &qd, &mut out);
            assert!(out.iter().zip(want).all(|(d, w)| d.re == *w), "Dual<{K}>");
        }
        // The wheel has one free coordinate, so only `Dual<2>` (see the next test).
        dual::<2>(&b, &q, &want);
        let qd = [0.0, 0.0, 1.3];
        let (mut m, mut h) = ([0.0; 1], [0.0; 1]);
        Model::mode_dynamics(&RimlessWheel, 0, &testing::wheel(), &q, &qd, &mut m, &mut h);
        let (ql, qdl) = (q.map(Lanes::<4>::splat), qd.map(Lanes::<4>::splat));
        let (mut ml, mut hl) = ([Lanes::<4>::splat(0.0); 1], [Lanes::<4>::splat(0.0); 1]);
        Model::mode_dynamics(&WHEEL, 0, &b, &ql, &qdl, &mut ml, &mut hl);
        assert_eq!((ml[0].0, hl[0].0), ([m[0]; 4], [h[0]; 4]));
    }

    /// The erased wheel's mass matrix with every coordinate `x`.
    fn erased_mass_matrix_in<S: Scalar>(x: S) -> [S; 9] {
        let b = WHEEL.bind(&testing::INFO.default_params(), LegAssignment::A_STANCE);
        let mut out = [S::zero(); 9];
        Model::mass_matrix(&WHEEL, &b, &[x; 3], &mut out);
        out
    }

    /// Dual numbers larger than twice the model's free coordinates are refused: the model's
    /// functions are not compiled for them.
    #[test]
    #[should_panic(
        expected = "(at most 1 free coordinates) does not evaluate in gaitlab_runtime::scalar::Dual<4>"
    )]
    fn dual_numbers_larger_than_the_model_needs_panic() {
        erased_mass_matrix_in(Dual::<4>::cst(0.1));
    }

    /// A method outside its scalar groups is refused by name (the batch evaluates only the
    /// reduced dynamics in lanes).
    #[test]
    #[should_panic(expected = "does not evaluate mass_matrix in gaitlab_runtime::lanes::Lanes<8>")]
    fn a_method_outside_its_groups_panics_naming_it() {
        erased_mass_matrix_in(Lanes::<8>::splat(0.1));
    }

    /// A scalar type outside the set is refused by name, not evaluated wrongly.
    #[test]
    #[should_panic(expected = "not in gaitlab_runtime::scalar::Dual<3>")]
    fn an_unsupported_scalar_panics_naming_it() {
        erased_mass_matrix_in(Dual::<3>::cst(0.1));
    }

    /// Parameters bound by one model are not read as another's.
    #[test]
    #[should_panic(expected = "was given parameters bound by another model")]
    fn a_bound_of_another_model_panics() {
        static TWICE: DynModel = DynModel::new(&WHEEL);
        let b = WHEEL.bind(&testing::INFO.default_params(), LegAssignment::A_STANCE);
        TWICE.total_mass(&b);
    }

    #[test]
    fn a_bound_is_printed_as_the_model_bound_it() {
        let b = WHEEL.bind(&testing::INFO.default_params(), LegAssignment::A_STANCE);
        assert_eq!(format!("{b:?}"), format!("{:?}", testing::wheel()));
        assert_eq!(
            format!("{WHEEL:?}"),
            format!("DynModel({})", testing::INFO.name)
        );
    }
}

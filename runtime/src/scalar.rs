//! The scalar type the generated equations are written over.
//!
//! Every generated function is generic over [`Scalar`], so the same code evaluates in `f64`
//! and in forward-mode dual numbers ([`Dual`]). Dual evaluation gives exact Jacobians of the
//! vector field, guards and reset maps — the ingredients of the variational equations and the
//! saltation matrices used for Floquet multipliers — without a second symbolic derivation.
//!
//! Mixed arithmetic is one-sided: `S op f64` is provided, `f64 op S` is not, and the code
//! generator orders operands accordingly (parameters are plain `f64`).

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// A real scalar: `f64`, or a dual number carrying derivatives.
pub trait Scalar:
    Copy
    + Debug
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
{
    /// Whether this is a dual number ([`Dual`]). With [`Scalar::LANES`], what
    /// [`crate::erased`] compiles a model's functions for.
    const DUAL: bool = false;
    /// The number of infinitesimal parts of a dual number (`K` of [`Dual<K>`]); 0 otherwise.
    const DUAL_PARTS: usize = 0;
    /// Whether this is a vector of lanes ([`crate::lanes::Lanes`]).
    const LANES: bool = false;
    /// A constant (all derivative parts zero).
    fn cst(v: f64) -> Self;
    /// The real (value) part.
    fn re(self) -> f64;
    fn sin(self) -> Self;
    fn cos(self) -> Self;
    fn tan(self) -> Self;
    fn exp(self) -> Self;
    fn ln(self) -> Self;
    fn sqrt(self) -> Self;
    fn powi(self, n: i32) -> Self;
    fn powf(self, e: f64) -> Self;
    #[inline(always)]
    fn recip(self) -> Self {
        Self::cst(1.0) / self
    }
    #[inline(always)]
    fn zero() -> Self {
        Self::cst(0.0)
    }
}

impl Scalar for f64 {
    #[inline(always)]
    fn cst(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn re(self) -> f64 {
        self
    }
    #[inline(always)]
    fn sin(self) -> Self {
        crate::trig::sin(self)
    }
    #[inline(always)]
    fn cos(self) -> Self {
        crate::trig::cos(self)
    }
    #[inline(always)]
    fn tan(self) -> Self {
        f64::tan(self)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        f64::exp(self)
    }
    #[inline(always)]
    fn ln(self) -> Self {
        f64::ln(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn powi(self, n: i32) -> Self {
        f64::powi(self, n)
    }
    #[inline(always)]
    fn powf(self, e: f64) -> Self {
        f64::powf(self, e)
    }
}

/// A forward-mode dual number `re + Σ eps[k] ε_k` with `K` independent infinitesimals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<const K: usize> {
    pub re: f64,
    pub eps: [f64; K],
}

impl<const K: usize> Dual<K> {
    /// The `k`-th independent variable with value `v` (derivative 1 along `k`).
    pub fn var(v: f64, k: usize) -> Self {
        let mut eps = [0.0; K];
        eps[k] = 1.0;
        Dual { re: v, eps }
    }
    #[inline(always)]
    fn chain(self, f: f64, df: f64) -> Self {
        let mut eps = self.eps;
        for e in &mut eps {
            *e *= df;
        }
        Dual { re: f, eps }
    }
}

impl<const K: usize> Add for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn add(mut self, o: Self) -> Self {
        self.re += o.re;
        for k in 0..K {
            self.eps[k] += o.eps[k];
        }
        self
    }
}
impl<const K: usize> Sub for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn sub(mut self, o: Self) -> Self {
        self.re -= o.re;
        for k in 0..K {
            self.eps[k] -= o.eps[k];
        }
        self
    }
}
impl<const K: usize> Mul for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        let mut eps = [0.0; K];
        for k in 0..K {
            eps[k] = self.eps[k] * o.re + self.re * o.eps[k];
        }
        Dual {
            re: self.re * o.re,
            eps,
        }
    }
}
impl<const K: usize> Div for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        let inv = 1.0 / o.re;
        let re = self.re * inv;
        let mut eps = [0.0; K];
        for k in 0..K {
            eps[k] = (self.eps[k] - re * o.eps[k]) * inv;
        }
        Dual { re, eps }
    }
}
impl<const K: usize> Neg for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.chain(-self.re, -1.0)
    }
}
impl<const K: usize> Add<f64> for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn add(mut self, o: f64) -> Self {
        self.re += o;
        self
    }
}
impl<const K: usize> Sub<f64> for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn sub(mut self, o: f64) -> Self {
        self.re -= o;
        self
    }
}
impl<const K: usize> Mul<f64> for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: f64) -> Self {
        self.chain(self.re * o, o)
    }
}
impl<const K: usize> Div<f64> for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: f64) -> Self {
        self.chain(self.re / o, 1.0 / o)
    }
}
impl<const K: usize> AddAssign for Dual<K> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}
impl<const K: usize> SubAssign for Dual<K> {
    #[inline(always)]
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}
impl<const K: usize> MulAssign for Dual<K> {
    #[inline(always)]
    fn mul_assign(&mut self, o: Self) {
        *self = *self * o;
    }
}

impl<const K: usize> Scalar for Dual<K> {
    const DUAL: bool = true;
    const DUAL_PARTS: usize = K;
    #[inline(always)]
    fn cst(v: f64) -> Self {
        Dual {
            re: v,
            eps: [0.0; K],
        }
    }
    #[inline(always)]
    fn re(self) -> f64 {
        self.re
    }
    #[inline]
    fn sin(self) -> Self {
        let (s, c) = crate::trig::sin_cos(self.re);
        self.chain(s, c)
    }
    #[inline]
    fn cos(self) -> Self {
        let (s, c) = crate::trig::sin_cos(self.re);
        self.chain(c, -s)
    }
    #[inline]
    fn tan(self) -> Self {
        let t = self.re.tan();
        self.chain(t, 1.0 + t * t)
    }
    #[inline]
    fn exp(self) -> Self {
        let e = self.re.exp();
        self.chain(e, e)
    }
    #[inline]
    fn ln(self) -> Self {
        self.chain(self.re.ln(), 1.0 / self.re)
    }
    #[inline]
    fn sqrt(self) -> Self {
        let r = self.re.sqrt();
        self.chain(r, 0.5 / r)
    }
    #[inline]
    fn powi(self, n: i32) -> Self {
        if n == 0 {
            return Self::cst(1.0);
        }
        let p = self.re.powi(n - 1);
        self.chain(p * self.re, n as f64 * p)
    }
    #[inline]
    fn powf(self, e: f64) -> Self {
        let p = self.re.powf(e - 1.0);
        self.chain(p * self.re, e * p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f<S: Scalar>(x: S, y: S) -> S {
        (x.sin() * y + x.powi(3) / y.exp()).sqrt() - (x * 2.0).cos() * y.ln().tan() + x.powf(1.5)
    }

    #[test]
    fn dual_matches_central_differences() {
        let (x, y) = (0.7, 1.3);
        let d = f(Dual::<2>::var(x, 0), Dual::<2>::var(y, 1));
        let h = 1e-6;
        let fx = (f(x + h, y) - f(x - h, y)) / (2.0 * h);
        let fy = (f(x, y + h) - f(x, y - h)) / (2.0 * h);
        assert!((d.re - f(x, y)).abs() < 1e-15);
        assert!((d.eps[0] - fx).abs() < 1e-8, "{} vs {}", d.eps[0], fx);
        assert!((d.eps[1] - fy).abs() < 1e-8, "{} vs {}", d.eps[1], fy);
    }

    #[test]
    fn powi_zero_and_negative() {
        let d = Dual::<1>::var(2.0, 0).powi(-2);
        assert_eq!(d.re, 0.25);
        assert!((d.eps[0] + 0.25).abs() < 1e-15);
        assert_eq!(Dual::<1>::var(2.0, 0).powi(0).eps[0], 0.0);
    }

    mod properties {
        //! Every operation of [`Dual`]: the value is the `f64` operation, and the derivative
        //! parts equal central differences of the `f64` operation and the closed-form
        //! derivative, on domains away from singularities.

        use super::super::*;
        use proptest::prelude::*;

        /// Step of the central differences `(f(x + h) − f(x − h)) / 2h` (truncation
        /// `h² f‴ / 6`, round-off `ε f / h`: both below 1e-9 on these domains).
        const H: f64 = 1e-5;

        fn central(f: impl Fn(f64) -> f64, x: f64) -> f64 {
            (f(x + H) - f(x - H)) / (2.0 * H)
        }

        fn assert_close(got: f64, want: f64, tol: f64, what: &str) -> Result<(), TestCaseError> {
            prop_assert!(
                (got - want).abs() <= tol * (1.0 + want.abs()),
                "{what}: {got} vs {want}"
            );
            Ok(())
        }

        /// `op` on `Dual::var(x)` against the `f64` operation `f` and its derivative `df`.
        fn check_unary(
            op: impl Fn(Dual<1>) -> Dual<1>,
            f: impl Fn(f64) -> f64,
            df: f64,
            x: f64,
        ) -> Result<(), TestCaseError> {
            let d = op(Dual::var(x, 0));
            assert_close(d.re, f(x), 1e-15, "value")?;
            assert_close(d.eps[0], df, 1e-13, "closed-form derivative")?;
            assert_close(d.eps[0], central(&f, x), 1e-6, "central differences")
        }

        /// `op` on `(Dual::var(x, 0), Dual::var(y, 1))` against `f` and its partials.
        fn check_binary(
            op: impl Fn(Dual<2>, Dual<2>) -> Dual<2>,
            f: impl Fn(f64, f64) -> f64,
            (dfdx, dfdy): (f64, f64),
            x: f64,
            y: f64,
        ) -> Result<(), TestCaseError> {
            let d = op(Dual::var(x, 0), Dual::var(y, 1));
            assert_close(d.re, f(x, y), 1e-15, "value")?;
            assert_close(d.eps[0], dfdx, 1e-13, "∂/∂x closed form")?;
            assert_close(d.eps[1], dfdy, 1e-13, "∂/∂y closed form")?;
            assert_close(d.eps[0], central(|x| f(x, y), x), 1e-6, "∂/∂x differences")?;
            assert_close(d.eps[1], central(|y| f(x, y), y), 1e-6, "∂/∂y differences")
        }

        /// Magnitudes in [0.2, 5] of either sign (divisors).
        fn nonzero() -> impl Strategy<Value = f64> {
            prop_oneof![0.2..5.0f64, -5.0..-0.2f64]
        }

        proptest! {
            #[test]
            fn add(x in -10.0..10.0f64, y in -10.0..10.0f64) {
                check_binary(|a, b| a + b, |a, b| a + b, (1.0, 1.0), x, y)?;
                check_binary(|mut a, b| { a += b; a }, |a, b| a + b, (1.0, 1.0), x, y)?;
                check_unary(|a| a + y, |a| a + y, 1.0, x)?;
            }

            #[test]
            fn sub(x in -10.0..10.0f64, y in -10.0..10.0f64) {
                check_binary(|a, b| a - b, |a, b| a - b, (1.0, -1.0), x, y)?;
                check_binary(|mut a, b| { a -= b; a }, |a, b| a - b, (1.0, -1.0), x, y)?;
                check_unary(|a| a - y, |a| a - y, 1.0, x)?;
                check_unary(|a| -a, |a| -a, -1.0, x)?;
            }

            #[test]
            fn mul(x in -10.0..10.0f64, y in -10.0..10.0f64) {
                check_binary(|a, b| a * b, |a, b| a * b, (y, x), x, y)?;
                check_binary(|mut a, b| { a *= b; a }, |a, b| a * b, (y, x), x, y)?;
                check_unary(|a| a * y, |a| a * y, y, x)?;
            }

            #[test]
            fn div(x in -10.0..10.0f64, y in nonzero()) {
                check_binary(|a, b| a / b, |a, b| a / b, (1.0 / y, -x / (y * y)), x, y)?;
                check_unary(|a| a / y, |a| a / y, 1.0 / y, x)?;
                check_unary(|a| a.recip(), |a| 1.0 / a, -1.0 / (y * y), y)?;
            }

            #[test]
            fn sin_cos(x in -6.0..6.0f64) {
                check_unary(|a| a.sin(), f64::sin, x.cos(), x)?;
                check_unary(|a| a.cos(), f64::cos, -x.sin(), x)?;
                // sin² + cos² = 1 has derivative zero.
                let d = Dual::<1>::var(x, 0);
                let one = d.sin() * d.sin() + d.cos() * d.cos();
                prop_assert!((one.re - 1.0).abs() < 1e-15 && one.eps[0].abs() < 1e-15);
            }

            #[test]
            fn tan(x in -1.4..1.4f64) {
                check_unary(|a| a.tan(), f64::tan, 1.0 / x.cos().powi(2), x)?;
            }

            #[test]
            fn exp_ln(x in -5.0..5.0f64, y in 0.05..20.0f64) {
                check_unary(|a| a.exp(), f64::exp, x.exp(), x)?;
                check_unary(|a| a.ln(), f64::ln, 1.0 / y, y)?;
                // ln(exp(x)) = x: derivative one.
                let d = Dual::<1>::var(x, 0).exp().ln();
                prop_assert!((d.eps[0] - 1.0).abs() < 1e-14);
            }

            #[test]
            fn sqrt(x in 0.05..20.0f64) {
                check_unary(|a| a.sqrt(), f64::sqrt, 0.5 / x.sqrt(), x)?;
                // √x · √x = x: derivative one.
                let r = Dual::<1>::var(x, 0).sqrt();
                prop_assert!(((r * r).eps[0] - 1.0).abs() < 1e-14);
            }

            #[test]
            fn powi(x in nonzero(), n in -4i32..=5) {
                let df = if n == 0 { 0.0 } else { n as f64 * x.powi(n - 1) };
                check_unary(|a| a.powi(n), |a| a.powi(n), df, x)?;
            }

            #[test]
            fn powf(x in 0.2..5.0f64, e in -2.5..2.5f64) {
                check_unary(|a| a.powf(e), |a| a.powf(e), e * x.powf(e - 1.0), x)?;
            }

            /// Constants carry no derivative; `zero` is the constant 0.
            #[test]
            fn constants(c in -10.0..10.0f64) {
                let k = Dual::<3>::cst(c);
                prop_assert_eq!((k.re, k.eps), (c, [0.0; 3]));
                prop_assert_eq!(Dual::<3>::zero(), Dual::<3>::cst(0.0));
                prop_assert_eq!(<Dual<3> as Scalar>::re(k), c);
            }
        }
    }
}

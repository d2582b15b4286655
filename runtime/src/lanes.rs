//! A scalar of `L` independent `f64` lanes, so that the generated, [`Scalar`]-generic model
//! functions evaluate `L` walkers at once (issue 12, item 2; the batch simulator of
//! [`crate::batch`]).
//!
//! Every operation is lane-wise: lane `l` of a result depends on lane `l` of the operands only,
//! so a walker's numbers do not depend on what the other lanes hold. Arithmetic (`+ − × ÷`,
//! `sqrt`) is the IEEE operation of each lane, bit for bit the `f64` one; the loops over
//! `[f64; L]` are vectorised by the compiler. `sin` and `cos` are own vector versions
//! ([`sin_lanes`], [`cos_lanes`]: Cody–Waite reduction and fdlibm's minimax kernels) within an
//! ulp or two of libm's; `tan`, `exp`, `ln`, `powi`, `powf` call `f64`'s per lane (the bundled
//! models' equations of motion do not use them).
//!
//! [`Scalar::re`] has no meaning for lanes and panics: a generic routine that takes decisions
//! on `re()` (a pivot test, a branch) would otherwise silently decide for lane 0 only. The
//! batch path has its own lane-wise solve ([`crate::batch`]).

// The fdlibm constants are quoted with their published digits; f64 rounds them.
#![allow(clippy::excessive_precision)]

use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

use crate::scalar::Scalar;

/// `L` independent `f64` lanes (aligned for 256-bit vectors).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct Lanes<const L: usize>(pub [f64; L]);

impl<const L: usize> Lanes<L> {
    /// Every lane `v`.
    #[inline(always)]
    pub fn splat(v: f64) -> Self {
        Lanes([v; L])
    }
    /// Lane-wise `f(self_l)`.
    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
        // Index loops over the lanes, not iterator adapters: the root crate is compiled
        // without LTO (docs/build.md, "No LTO"), and `Zip::new` and the drop of an array
        // iterator are not `#[inline]`; a call per lane operation would keep the lanes out of
        // registers.
        let mut o = self.0;
        for l in 0..L {
            o[l] = f(o[l]);
        }
        Lanes(o)
    }
    /// Lane-wise `f(self_l, o_l)`.
    #[inline(always)]
    pub fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let mut r = self.0;
        for l in 0..L {
            r[l] = f(r[l], o.0[l]);
        }
        Lanes(r)
    }
}

macro_rules! binop {
    ($tr:ident, $f:ident, $op:tt, $tra:ident, $fa:ident) => {
        impl<const L: usize> $tr for Lanes<L> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                self.zip(o, |a, b| a $op b)
            }
        }
        impl<const L: usize> $tr<f64> for Lanes<L> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: f64) -> Self {
                self.map(|a| a $op o)
            }
        }
        impl<const L: usize> $tra for Lanes<L> {
            #[inline(always)]
            fn $fa(&mut self, o: Self) {
                *self = *self $op o;
            }
        }
    };
}
binop!(Add, add, +, AddAssign, add_assign);
binop!(Sub, sub, -, SubAssign, sub_assign);
binop!(Mul, mul, *, MulAssign, mul_assign);

impl<const L: usize> Div for Lanes<L> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        self.zip(o, |a, b| a / b)
    }
}
impl<const L: usize> Div<f64> for Lanes<L> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: f64) -> Self {
        self.map(|a| a / o)
    }
}
impl<const L: usize> Neg for Lanes<L> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|a| -a)
    }
}

impl<const L: usize> Scalar for Lanes<L> {
    const LANES: bool = true;
    #[inline(always)]
    fn cst(v: f64) -> Self {
        Lanes::splat(v)
    }
    /// Panics: lanes have no single real part (see the module documentation).
    fn re(self) -> f64 {
        panic!("Scalar::re() called on Lanes: a lane-wise routine is needed here")
    }
    #[inline(always)]
    fn sin(self) -> Self {
        sin_lanes(self)
    }
    #[inline(always)]
    fn cos(self) -> Self {
        cos_lanes(self)
    }
    fn tan(self) -> Self {
        self.map(f64::tan)
    }
    fn exp(self) -> Self {
        self.map(f64::exp)
    }
    fn ln(self) -> Self {
        self.map(f64::ln)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }
    fn powi(self, n: i32) -> Self {
        self.map(|a| a.powi(n))
    }
    fn powf(self, e: f64) -> Self {
        self.map(|a| a.powf(e))
    }
}

// Cody–Waite reduction x = n π/2 + r, |r| ≤ π/4, with π/2 split as in fdlibm's
// `__ieee754_rem_pio2` (e_rem_pio2.c): PIO2_1 and PIO2_2, PIO2_3 hold 33 bits each, so
// n · PIO2_k is exact for |n| < 2²⁰; PIO2_3T is the rest of π/2.
const INVPIO2: f64 = std::f64::consts::FRAC_2_PI;
const PIO2_1: f64 = 1.57079632673412561417e+00;
const PIO2_2: f64 = 6.07710050630396597660e-11;
const PIO2_3: f64 = 2.02226624871116645580e-21;
const PIO2_3T: f64 = 8.47842766036889956997e-32;
/// 1.5 · 2⁵²: adding it rounds to an integer (ties to even) held in the low mantissa bits.
const SHIFT: f64 = 6755399441055744.0;
/// Largest |x| reduced by Cody–Waite (|n| < 2²⁰); larger, infinite and NaN lanes call libm.
const REDUCE_MAX: f64 = 1.6e6;

// fdlibm's minimax polynomials on [−π/4, π/4], shared with the scalar functions.
use crate::trig::{C1, C2, C3, C4, C5, C6, S1, S2, S3, S4, S5, S6};

/// Every lane `v` (short for [`Lanes::splat`]).
#[inline(always)]
fn c<const L: usize>(v: f64) -> Lanes<L> {
    Lanes::splat(v)
}

/// Whether Cody–Waite reduces `v` (|v| ≤ [`REDUCE_MAX`]; false for NaN and ±∞).
#[inline(always)]
fn reducible(v: f64) -> bool {
    v.abs() <= REDUCE_MAX
}

/// Lane-wise `f` on the bit patterns.
#[inline(always)]
fn bitwise<const L: usize>(x: Lanes<L>, f: impl Fn(u64) -> u64) -> Lanes<L> {
    x.map(|v| f64::from_bits(f(v.to_bits())))
}

/// `x = n π/2 + (y0 + y1)` with `|y0 + y1| ≤ π/4` (y1 the tail below y0's last bit), and
/// `n + 1.5·2⁵²` (whose low mantissa bits are `n mod 4`): three-part Cody–Waite, each partial
/// difference's rounding error kept in the tail. Written in whole-vector operations so that
/// it vectorises.
#[inline(always)]
fn reduce<const L: usize>(x: Lanes<L>) -> (Lanes<L>, Lanes<L>, Lanes<L>) {
    let shifted = x * INVPIO2 + c(SHIFT);
    let n = shifted - c(SHIFT);
    let r1 = x - n * PIO2_1; // exact
    let w2 = n * PIO2_2; // exact
    let r2 = r1 - w2;
    let e2 = (r1 - r2) - w2;
    let w3 = n * PIO2_3; // exact
    let r3 = r2 - w3;
    let e3 = (r2 - r3) - w3;
    let tail = (e2 + e3) - n * PIO2_3T;
    let y0 = r3 + tail;
    let y1 = (r3 - y0) + tail;
    (y0, y1, shifted)
}

/// sin(x + y) for |x| ≤ π/4, y the tail of x (fdlibm's `__kernel_sin`).
#[inline(always)]
fn kernel_sin<const L: usize>(x: Lanes<L>, y: Lanes<L>) -> Lanes<L> {
    let z = x * x;
    let v = z * x;
    let r = c::<L>(S2) + z * (c::<L>(S3) + z * (c::<L>(S4) + z * (c::<L>(S5) + z * S6)));
    x - ((z * (y * 0.5 - v * r) - y) - v * S1)
}

/// cos(x + y) for |x| ≤ π/4 (fdlibm's `__kernel_cos`, its branch on |x| as selects).
#[inline(always)]
fn kernel_cos<const L: usize>(x: Lanes<L>, y: Lanes<L>) -> Lanes<L> {
    let z = x * x;
    let r = z
        * (c::<L>(C1)
            + z * (c::<L>(C2) + z * (c::<L>(C3) + z * (c::<L>(C4) + z * (c::<L>(C5) + z * C6)))));
    let ax = x.map(f64::abs);
    let quarter = bitwise(ax, |b| {
        b.wrapping_sub(0x0020_0000_0000_0000) & 0xFFFF_FFFF_0000_0000
    });
    let qx = ax.zip(quarter, |a, q| {
        if a < 0.3 {
            0.0
        } else if a > 0.78125 {
            0.28125
        } else {
            q
        }
    });
    let hz = z * 0.5 - qx;
    let a = c::<L>(1.0) - qx;
    a - (hz - (z * r - x * y))
}

/// sin of every lane: `x = n π/2 + r`, then ±sin r or ±cos r by `n mod 4`. Within about an
/// ulp of libm on |x| ≤ 1.6e6; beyond (and for non-finite lanes) libm's value for that lane.
#[inline(always)]
pub fn sin_lanes<const L: usize>(x: Lanes<L>) -> Lanes<L> {
    trig::<L, false>(x)
}

/// cos of every lane ([`sin_lanes`]'s reduction, the quadrant shifted by one).
#[inline(always)]
pub fn cos_lanes<const L: usize>(x: Lanes<L>) -> Lanes<L> {
    trig::<L, true>(x)
}

/// When every lane is within π/4 (a walker's angles mostly are), the reduction would give
/// `n = 0` and `(y0, y1) = (x, 0)` exactly: the one kernel is evaluated on `x` directly, with
/// the same operations and so the same bits as the general path (a test checks this).
/// Otherwise branch-free: the kernel is chosen by a mask from the quadrant's low bit, the sign
/// flipped by its second bit (bit operations SSE2 has).
#[inline(always)]
fn trig<const L: usize, const COS: bool>(x: Lanes<L>) -> Lanes<L> {
    if x.0.iter().all(|&v| v.abs() <= std::f64::consts::FRAC_PI_4) {
        if COS {
            return kernel_cos(x, c(0.0));
        }
        let mut out = kernel_sin(x, c(0.0)).0;
        keep_signed_zeros(x, &mut out);
        return Lanes(out);
    }
    trig_reduced::<L, COS>(x)
}

/// sin(±0) = ±0: the lanes where `x` is a zero get it back (the kernel's and the reduction's
/// sums would lose the sign of zero).
#[inline(always)]
fn keep_signed_zeros<const L: usize>(x: Lanes<L>, out: &mut [f64; L]) {
    for l in 0..L {
        if x.0[l] == 0.0 {
            out[l] = x.0[l];
        }
    }
}

/// [`trig`] by the reduction, whatever the arguments.
#[inline(always)]
fn trig_reduced<const L: usize, const COS: bool>(x: Lanes<L>) -> Lanes<L> {
    let (y0, y1, shifted) = reduce(x);
    let (s, co) = (kernel_sin(y0, y1), kernel_cos(y0, y1));
    let mut out = [0.0; L];
    for (l, o) in out.iter_mut().enumerate() {
        let q = shifted.0[l].to_bits().wrapping_add(COS as u64);
        let odd = 0u64.wrapping_sub(q & 1);
        let m = (s.0[l].to_bits() & !odd) | (co.0[l].to_bits() & odd);
        *o = f64::from_bits(m ^ ((q & 2) << 62));
    }
    if !COS {
        keep_signed_zeros(x, &mut out);
    }
    if !x.0.iter().all(|&v| reducible(v)) {
        for l in 0..L {
            let v = x.0[l];
            if !reducible(v) {
                out[l] = if COS { v.cos() } else { v.sin() };
            }
        }
    }
    Lanes(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::splitmix::SplitMix64;

    /// The error of `got` against libm's `want` in units of the last place of `want`
    /// (libm's sin/cos are within an ulp of the exact value, so this bounds ours to about
    /// one more).
    fn ulps(got: f64, want: f64) -> f64 {
        if got == want {
            return 0.0;
        }
        let ulp = f64::from_bits(want.abs().to_bits() + 1) - want.abs();
        ((got - want) / ulp).abs()
    }

    /// Largest ulp error of sin and cos over `xs` (evaluated four at a time).
    fn max_error(xs: &[f64]) -> f64 {
        let mut worst = 0.0f64;
        for c in xs.chunks(4) {
            let mut a = [0.0; 4];
            a[..c.len()].copy_from_slice(c);
            let (s, co) = (sin_lanes(Lanes(a)), cos_lanes(Lanes(a)));
            for (l, &x) in c.iter().enumerate() {
                let e = ulps(s.0[l], x.sin()).max(ulps(co.0[l], x.cos()));
                assert!(e.is_finite(), "x = {x:e}: sin {} cos {}", s.0[l], co.0[l]);
                worst = worst.max(e);
            }
        }
        worst
    }

    fn uniform(seed: u64, n: usize, lo: f64, hi: f64) -> Vec<f64> {
        let mut r = SplitMix64(seed);
        (0..n).map(|_| lo + (hi - lo) * r.next_f64()).collect()
    }

    /// Random arguments in widening ranges: at most 2 ulps from libm (measured: 1 on the
    /// angle ranges of walkers, 1 up to 1.6e6).
    #[test]
    fn sin_cos_within_two_ulps_of_libm() {
        for (seed, hi) in [(1, 1.0), (2, 10.0), (3, 1e3), (4, 1e5), (5, 1.6e6)] {
            let e = max_error(&uniform(seed, 100_000, -hi, hi));
            assert!(e <= 2.0, "|x| ≤ {hi}: {e} ulps");
            eprintln!("|x| ≤ {hi}: at most {e} ulps from libm");
        }
    }

    /// Within π/4 the kernels alone give the bits of the reduction's path.
    #[test]
    fn small_arguments_skip_the_reduction_bit_for_bit() {
        let pio4 = std::f64::consts::FRAC_PI_4;
        let mut xs = vec![0.0, -0.0, 1e-300, -5e-324, 0.3, 0.78125, pio4, -pio4];
        xs.extend(uniform(7, 40_000, -pio4, pio4));
        for w in xs.chunks_exact(4) {
            let x = Lanes([w[0], w[1], w[2], w[3]]);
            for (fast, reduced) in [
                (trig::<4, false>(x), trig_reduced::<4, false>(x)),
                (trig::<4, true>(x), trig_reduced::<4, true>(x)),
            ] {
                for l in 0..4 {
                    assert_eq!(fast.0[l].to_bits(), reduced.0[l].to_bits(), "at {}", x.0[l]);
                }
            }
        }
    }

    /// Arguments next to multiples of π/2 (the reduction's cancellation), tiny and huge ones
    /// (libm's path), and the special values.
    #[test]
    fn hard_arguments() {
        let mut xs: Vec<f64> = (1..200_000)
            .step_by(7)
            .map(|k| k as f64 * std::f64::consts::FRAC_PI_2)
            .collect();
        xs.extend(xs.clone().iter().map(|x| f64::from_bits(x.to_bits() + 1)));
        xs.extend([
            1e-300, -1e-300, 5e-324, 0.0, -0.0, 1e-8, 0.3, 0.78125, 0.785,
        ]);
        xs.extend(uniform(6, 1000, 1.6e6, 1e300));
        xs.extend([1e22, 1e300, f64::MAX, -f64::MAX]);
        let e = max_error(&xs);
        assert!(e <= 2.0, "{e} ulps");
        eprintln!("hard arguments: at most {e} ulps from libm");
        let s = sin_lanes(Lanes([f64::NAN, f64::INFINITY, -0.0, 0.0]));
        assert!(s.0[0].is_nan() && s.0[1].is_nan());
        assert_eq!(s.0[2].to_bits(), (-0.0f64).to_bits());
        assert_eq!(cos_lanes(Lanes([0.0; 4])), Lanes([1.0; 4]));
    }

    /// A lane's value does not depend on the other lanes (a huge neighbour takes libm's path
    /// for itself only).
    #[test]
    fn lanes_are_independent() {
        let a = sin_lanes(Lanes([0.7, 1e10, -3.0, f64::NAN]));
        let b = sin_lanes(Lanes([-3.0, 0.2, 0.7, 0.7]));
        assert_eq!(a.0[0].to_bits(), b.0[2].to_bits());
        assert_eq!(a.0[2].to_bits(), b.0[0].to_bits());
        assert_eq!(a.0[1], 1e10f64.sin());
        let x = Lanes([1.0, 2.0, 3.0, 4.0]);
        assert_eq!((x * x / 2.0 - x).0, [-0.5, 0.0, 1.5, 4.0]);
    }

    #[test]
    #[should_panic(expected = "lane-wise")]
    fn re_is_refused() {
        let _ = Lanes([1.0; 4]).re();
    }
}

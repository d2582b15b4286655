//! `sin` and `cos` of an `f64` for the generated equations ([`crate::Scalar`] for `f64` and
//! the value part of [`crate::Dual`]): on |x| ≤ π/4, where a walker's angles mostly are, fdlibm's
//! minimax kernels without any argument reduction; elsewhere libm's functions.
//!
//! A walker's equations of motion take the sine and cosine of every angle at every evaluation,
//! and libm's `sincos` was the largest single cost of pw's step map (docs/performance.md). The
//! kernels are fdlibm's `__kernel_sin` and `__kernel_cos` (k_sin.c, k_cos.c) with a zero tail
//! (`iy = 0`): polynomials of degree 13 and 14 in x, with |error| < 2⁻⁵⁸ of the polynomial
//! against the function on [−π/4, π/4]. A test checks them against libm: within one ulp.
//! Inlined, the sine and cosine of one angle share x².

// The fdlibm constants are quoted with their published digits; f64 rounds them.
#![allow(clippy::excessive_precision)]

// fdlibm's minimax polynomials on [−π/4, π/4] (k_sin.c, k_cos.c; |error| < 2^-58).
pub(crate) const S1: f64 = -1.66666666666666324348e-01;
pub(crate) const S2: f64 = 8.33333333332248946124e-03;
pub(crate) const S3: f64 = -1.98412698298579493134e-04;
pub(crate) const S4: f64 = 2.75573137070700676789e-06;
pub(crate) const S5: f64 = -2.50507602534068634195e-08;
pub(crate) const S6: f64 = 1.58969099521155010221e-10;
pub(crate) const C1: f64 = 4.16666666666666019037e-02;
pub(crate) const C2: f64 = -1.38888888888741095749e-03;
pub(crate) const C3: f64 = 2.48015872894767294178e-05;
pub(crate) const C4: f64 = -2.75573143513906633035e-07;
pub(crate) const C5: f64 = 2.08757232129817482790e-09;
pub(crate) const C6: f64 = -1.13596475577881948265e-11;

/// π/4 (the double below it): the kernels' domain is |x| ≤ `PIO4`. fdlibm's own test on the
/// high word (`ix <= 0x3fe921fb`) admits arguments up to 2.2e-8 beyond.
const PIO4: f64 = std::f64::consts::FRAC_PI_4;
/// 2⁻²⁷: below it sin x rounds to x and cos x to 1 (k_sin.c's early return, which also keeps
/// the sign of −0).
const TINY: f64 = 7.450580596923828125e-9;

/// sin x (≤ 1 ulp from libm; libm's own value for |x| > π/4, NaN and ±∞).
#[inline(always)]
pub fn sin(x: f64) -> f64 {
    let ax = x.abs();
    if ax <= PIO4 {
        if ax < TINY {
            return x;
        }
        kernel_sin(x, x * x)
    } else {
        x.sin()
    }
}

/// cos x (≤ 1 ulp from libm; libm's own value for |x| > π/4, NaN and ±∞).
#[inline(always)]
pub fn cos(x: f64) -> f64 {
    let ax = x.abs();
    if ax <= PIO4 {
        kernel_cos(ax, x * x)
    } else {
        x.cos()
    }
}

/// (sin x, cos x), one range test for both.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let ax = x.abs();
    if ax <= PIO4 {
        let z = x * x;
        let s = if ax < TINY { x } else { kernel_sin(x, z) };
        (s, kernel_cos(ax, z))
    } else {
        x.sin_cos()
    }
}

/// sin x for |x| ≤ π/4, z = x²: `x + x³ (S1 + z (S2 + … + z⁴ S6))` (k_sin.c with iy = 0).
#[inline(always)]
fn kernel_sin(x: f64, z: f64) -> f64 {
    let v = z * x;
    let r = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
    x + v * (S1 + z * r)
}

/// cos x for |x| = ax ≤ π/4, z = x² (k_cos.c with iy = 0): `1 − (z/2 − z·r)` below 0.3;
/// above, `1 − z/2` is split as `(1 − qx) − (z/2 − qx)` with qx = x/4 rounded to its high word
/// (0.28125 above 0.78125), which keeps the subtraction exact.
#[inline(always)]
fn kernel_cos(ax: f64, z: f64) -> f64 {
    let r = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    let hz = 0.5 * z;
    if ax < 0.3 {
        1.0 - (hz - z * r)
    } else {
        let qx = if ax > 0.78125 {
            0.28125
        } else {
            f64::from_bits(ax.to_bits().wrapping_sub(0x0020_0000_0000_0000) & 0xFFFF_FFFF_0000_0000)
        };
        (1.0 - qx) - ((hz - qx) - z * r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::splitmix::SplitMix64;

    /// Distance in ulps between two finite doubles of the same sign.
    fn ulps(a: f64, b: f64) -> u64 {
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    /// Within one ulp of libm on random arguments over the kernels' domain and beyond (where
    /// libm's own value is returned), and at the kernels' breakpoints.
    #[test]
    fn within_one_ulp_of_libm() {
        let mut rng = SplitMix64(12);
        let mut xs: Vec<f64> = (0..400_000).map(|_| rng.range(-0.8, 0.8)).collect();
        xs.extend((0..20_000).map(|_| rng.range(-1e-6, 1e-6)));
        xs.extend([
            0.3,
            -0.3,
            0.78125,
            f64::from_bits(0.78125f64.to_bits() + 1),
            PIO4,
            -PIO4,
            f64::from_bits(PIO4.to_bits() + 1),
            TINY,
            f64::from_bits(TINY.to_bits() - 1),
            1e-300,
            5e-324,
        ]);
        let (mut worst, mut differ) = (0, 0);
        for &x in &xs {
            let (s, c) = sin_cos(x);
            assert_eq!(s.to_bits(), sin(x).to_bits(), "sin_cos and sin at {x}");
            assert_eq!(c.to_bits(), cos(x).to_bits(), "sin_cos and cos at {x}");
            for (got, want) in [(s, x.sin()), (c, x.cos())] {
                let d = ulps(got, want);
                assert!(
                    d <= 1,
                    "{d} ulps at x = {x:e}: {got:e} against libm's {want:e}"
                );
                worst = worst.max(d);
                differ += (d > 0) as usize;
            }
        }
        eprintln!(
            "{} arguments: at most {worst} ulp from libm, {differ} of {} values differ",
            xs.len(),
            2 * xs.len()
        );
    }

    #[test]
    fn special_values() {
        assert_eq!(sin(-0.0).to_bits(), (-0.0f64).to_bits());
        assert_eq!(sin(0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(cos(-0.0), 1.0);
        assert_eq!(sin_cos(-0.0).0.to_bits(), (-0.0f64).to_bits());
        for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert!(sin(v).is_nan() && cos(v).is_nan() && sin_cos(v).0.is_nan());
        }
        assert_eq!(sin(2.0), 2f64.sin());
        assert_eq!(cos(-3.0), (-3f64).cos());
    }
}

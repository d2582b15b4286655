//! Small dense linear algebra over any [`Scalar`] (so that dual numbers flow through solves).
//!
//! The systems here are the mass matrix and the constrained (KKT) systems of a walker: at most
//! a few dozen unknowns. Gaussian elimination with partial pivoting on the real parts; a pivot
//! below `1e-13 ·` (largest entry) is reported as singular rather than producing NaN.

use crate::scalar::Scalar;

/// The matrix was singular to working precision.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Singular {
    /// Column at which elimination found no usable pivot.
    pub column: usize,
}

/// `dst = src` for slices of equal length: `copy_from_slice` written as an index loop that is
/// always inlined. The root crate is compiled without LTO (docs/build.md, "No LTO"), and
/// `copy_from_slice`'s body (`core::slice::copy_from_slice_impl`) is not `#[inline]`, so in
/// the hot loop it would be a call per evaluation.
#[inline(always)]
pub fn copy<T: Copy>(dst: &mut [T], src: &[T]) {
    assert_eq!(
        dst.len(),
        src.len(),
        "copy between slices of different lengths"
    );
    let src = &src[..dst.len()];
    for i in 0..dst.len() {
        dst[i] = src[i];
    }
}

/// [`copy`] for the short vectors of a walker's state: lengths up to 8 are copied element by
/// element with the length a constant, longer ones by the loop. The loop alone, with a length
/// known only at run time, is turned into a call of `memcpy` by the compiler, which costs more
/// than the copy of a few numbers.
#[inline(always)]
pub fn copy_short<T: Copy>(dst: &mut [T], src: &[T]) {
    assert_eq!(
        dst.len(),
        src.len(),
        "copy between slices of different lengths"
    );
    macro_rules! fixed {
        ($($n:literal)*) => {
            match dst.len() {
                $($n => {
                    let (d, s) = (&mut dst[..$n], &src[..$n]);
                    for i in 0..$n {
                        d[i] = s[i];
                    }
                })*
                _ => copy(dst, src),
            }
        };
    }
    fixed!(0 1 2 3 4 5 6 7 8);
}

/// Solves `A X = B` in place: `a` is row-major `n × n` (destroyed), `b` is row-major `n × m`
/// (overwritten by `X`).
pub fn solve<S: Scalar>(a: &mut [S], n: usize, b: &mut [S], m: usize) -> Result<(), Singular> {
    debug_assert!(a.len() >= n * n && b.len() >= n * m);
    let scale = a[..n * n].iter().fold(0.0f64, |s, x| s.max(x.re().abs()));
    if !(scale > 0.0) || !scale.is_finite() {
        return Err(Singular { column: 0 });
    }
    let tiny = 1e-13 * scale;
    for k in 0..n {
        let mut p = k;
        let mut best = a[k * n + k].re().abs();
        for i in k + 1..n {
            let v = a[i * n + k].re().abs();
            if v > best {
                best = v;
                p = i;
            }
        }
        if !(best > tiny) {
            return Err(Singular { column: k });
        }
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
            for j in 0..m {
                b.swap(k * m + j, p * m + j);
            }
        }
        let inv = a[k * n + k].recip();
        for i in k + 1..n {
            let f = a[i * n + k] * inv;
            for j in k + 1..n {
                let t = a[k * n + j];
                a[i * n + j] -= f * t;
            }
            a[i * n + k] = S::zero();
            for j in 0..m {
                let t = b[k * m + j];
                b[i * m + j] -= f * t;
            }
        }
    }
    for k in (0..n).rev() {
        let inv = a[k * n + k].recip();
        for j in 0..m {
            let mut s = b[k * m + j];
            for i in k + 1..n {
                s -= a[k * n + i] * b[i * m + j];
            }
            b[k * m + j] = s * inv;
        }
    }
    Ok(())
}

/// Solves `A x = b` for symmetric positive definite `A` (row-major `n × n`, destroyed) by an
/// LDLᵀ factorisation, in place. Invariant under symmetric diagonal scaling, so badly scaled
/// mass matrices (light legs next to a heavy hip) lose no accuracy. A pivot that is not
/// positive (relative to the largest diagonal entry) means `A` is singular or indefinite.
///
/// Systems of up to four unknowns (every bundled mode) run a copy of the factorisation with
/// the size known at compile time, fully unrolled: the same operations in the same order, so
/// the same results bit for bit.
pub fn ldlt_solve<S: Scalar>(a: &mut [S], n: usize, b: &mut [S]) -> Result<(), Singular> {
    debug_assert!(a.len() >= n * n && b.len() >= n);
    match n {
        1 => ldlt_solve_inline(a, 1, b),
        2 => ldlt_solve_inline(a, 2, b),
        3 => ldlt_solve_inline(a, 3, b),
        4 => ldlt_solve_inline(a, 4, b),
        _ => ldlt_solve_inline(a, n, b),
    }
}

/// The factorisation and solve of [`ldlt_solve`], always inlined: into each of its
/// size-specific calls, and into generated code that calls it with a constant `n` on local
/// arrays (`Model::mode_accelerations`), where it unrolls completely.
#[inline(always)]
pub fn ldlt_solve_inline<S: Scalar>(a: &mut [S], n: usize, b: &mut [S]) -> Result<(), Singular> {
    let mut dmax = 0.0f64;
    for i in 0..n {
        dmax = dmax.max(a[i * n + i].re().abs());
    }
    ldlt_solve_with(a, n, b, |_, d| d.re() > 1e-15 * dmax)
}

/// The factorisation and solve of [`ldlt_solve_inline`] with the pivot test left to the
/// caller: `d_j = a_jj − Σ_k l_jk² d_k`, `l_ij = (a_ij − Σ_k l_ik l_jk d_k) / d_j`, then the
/// forward, diagonal and backward substitutions. `pivot_ok(j, d_j)` is asked once per column
/// before `d_j` is used; the first `false` ends the solve with `Err` naming that column (the
/// batch path's lane-wise solve records per lane and always goes on).
#[inline(always)]
pub(crate) fn ldlt_solve_with<S: Scalar>(
    a: &mut [S],
    n: usize,
    b: &mut [S],
    mut pivot_ok: impl FnMut(usize, S) -> bool,
) -> Result<(), Singular> {
    let (a, b) = (&mut a[..n * n], &mut b[..n]);
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            let l = a[j * n + k];
            d -= l * l * a[k * n + k];
        }
        if !pivot_ok(j, d) {
            return Err(Singular { column: j });
        }
        a[j * n + j] = d;
        let inv = d.recip();
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k] * a[k * n + k];
            }
            a[i * n + j] = s * inv;
        }
    }
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= a[i * n + k] * b[k];
        }
        b[i] = s;
    }
    for i in 0..n {
        b[i] = b[i] / a[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= a[k * n + i] * b[k];
        }
        b[i] = s;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scalar::Dual;

    #[test]
    fn solves_with_pivoting() {
        // A with a zero leading entry needs a row exchange.
        let mut a = [0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0];
        let x = [1.0, -2.0, 0.5];
        let mut b = [0.0; 3];
        for i in 0..3 {
            for j in 0..3 {
                b[i] += a[i * 3 + j] * x[j];
            }
        }
        solve(&mut a, 3, &mut b, 1).unwrap();
        for i in 0..3 {
            assert!((b[i] - x[i]).abs() < 1e-14);
        }
    }

    #[test]
    fn ldlt_solves_badly_scaled_spd_systems() {
        // A heavy and a nearly massless coordinate (the simplest walker's structure).
        let beta = 1e-10;
        let a0 = [1.0 + 2.0 * beta * 0.3, beta * 0.7, beta * 0.7, beta];
        let x = [0.4, -1.3];
        let b0 = [a0[0] * x[0] + a0[1] * x[1], a0[2] * x[0] + a0[3] * x[1]];
        let (mut a, mut b) = (a0, b0);
        ldlt_solve(&mut a, 2, &mut b).unwrap();
        assert!(
            (b[0] - x[0]).abs() < 1e-15 && (b[1] - x[1]).abs() < 1e-13,
            "{b:?}"
        );
        let mut s = [1.0, 2.0, 2.0, 4.0];
        assert!(ldlt_solve(&mut s, 2, &mut [1.0, 1.0]).is_err());
    }

    #[test]
    fn singular_is_an_error() {
        let mut a = [1.0, 2.0, 2.0, 4.0];
        let mut b = [1.0, 1.0];
        assert_eq!(solve(&mut a, 2, &mut b, 1), Err(Singular { column: 1 }));
    }

    #[test]
    fn duals_differentiate_the_solution() {
        // x(p) solves [[2+p, 1], [1, 3]] x = [1, p]; compare dx/dp with finite differences.
        let f = |p: f64| {
            let mut a = [2.0 + p, 1.0, 1.0, 3.0];
            let mut b = [1.0, p];
            solve(&mut a, 2, &mut b, 1).unwrap();
            b
        };
        let p = Dual::<1>::var(0.3, 0);
        let one = Dual::cst(1.0);
        let mut a = [p + 2.0, one, one, one * 3.0];
        let mut b = [one, p];
        solve(&mut a, 2, &mut b, 1).unwrap();
        let h = 1e-6;
        let (fp, fm) = (f(0.3 + h), f(0.3 - h));
        for i in 0..2 {
            assert!((b[i].eps[0] - (fp[i] - fm[i]) / (2.0 * h)).abs() < 1e-8);
        }
    }
}

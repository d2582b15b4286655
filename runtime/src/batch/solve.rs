//! The lane-wise LDLᵀ solve of the batch path: [`crate::linalg::ldlt_solve_inline`]'s
//! operations ([`ldlt_solve_with`]) in the same order on every lane, with a pivot test per
//! lane (a lane whose pivot fails reports its column; the other lanes are solved as if it were
//! not there).

use crate::lanes::Lanes;
use crate::linalg::ldlt_solve_with;

/// Solves `A x = b` per lane for symmetric positive definite `A` (row-major `n × n`,
/// destroyed; `b` overwritten by `x`): `d_j = a_jj − Σ_k l_jk² d_k`,
/// `l_ij = (a_ij − Σ_k l_ik l_jk d_k) / d_j`, then the forward, diagonal and backward
/// substitutions. Returns, per lane, the first column whose pivot is not positive (relative
/// to the largest diagonal entry: `d_j ≤ 1e-15 · max_i |a_ii|`), `None` where the lane solved.
#[inline(always)]
pub fn ldlt_solve_lanes<const L: usize>(
    a: &mut [Lanes<L>],
    n: usize,
    b: &mut [Lanes<L>],
) -> [Option<usize>; L] {
    let mut dmax = Lanes::<L>::splat(0.0);
    for i in 0..n {
        dmax = dmax.zip(a[i * n + i], |m, x| m.max(x.abs()));
    }
    let mut failed = [None; L];
    let solved = ldlt_solve_with(a, n, b, |j, d: Lanes<L>| {
        for (l, f) in failed.iter_mut().enumerate() {
            let positive = d.0[l] > 1e-15 * dmax.0[l];
            if f.is_none() && !positive {
                *f = Some(j);
            }
        }
        true
    });
    debug_assert!(
        solved.is_ok(),
        "the lane-wise pivot test never stops the solve"
    );
    failed
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::ldlt_solve;

    /// Each lane equals the scalar `ldlt_solve` of its own system bit for bit, and a singular
    /// lane fails alone (at the column the scalar solve names).
    #[test]
    fn lanes_match_the_scalar_solve() {
        let systems: [([f64; 9], [f64; 3]); 4] = [
            (
                [4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0],
                [1.0, -2.0, 0.5],
            ),
            (
                [1.0, 2.0, 0.0, 2.0, 4.0, 0.0, 0.0, 0.0, 1.0],
                [1.0, 1.0, 1.0],
            ),
            (
                [2.0, 1e-10, 0.0, 1e-10, 1e-9, 0.0, 0.0, 0.0, 7.0],
                [0.3, 1e-9, 2.0],
            ),
            (
                [9.0, -3.0, 1.0, -3.0, 5.0, 2.0, 1.0, 2.0, 6.0],
                [0.0, 1.0, -1.0],
            ),
        ];
        let mut a = [Lanes([0.0; 4]); 9];
        let mut b = [Lanes([0.0; 4]); 3];
        for (l, (sa, sb)) in systems.iter().enumerate() {
            for i in 0..9 {
                a[i].0[l] = sa[i];
            }
            for i in 0..3 {
                b[i].0[l] = sb[i];
            }
        }
        let failed = ldlt_solve_lanes(&mut a, 3, &mut b);
        for (l, (sa, sb)) in systems.iter().enumerate() {
            let (mut sa, mut sb) = (*sa, *sb);
            match ldlt_solve(&mut sa, 3, &mut sb) {
                Ok(()) => {
                    assert_eq!(failed[l], None, "lane {l}");
                    for i in 0..3 {
                        assert_eq!(b[i].0[l].to_bits(), sb[i].to_bits(), "lane {l}");
                    }
                }
                Err(s) => assert_eq!(failed[l], Some(s.column), "lane {l}"),
            }
        }
        assert_eq!(failed[1], Some(1));
    }
}

//! DOPRI5: the explicit Runge–Kutta pair 5(4) of Dormand and Prince (1980) with FSAL and
//! Shampine's 4th-order continuous extension.
//!
//! Coefficients as in Hairer, Nørsett & Wanner, *Solving ODEs I* (2nd ed.), Table II.5.2
//! (section II.5) and the code `dopri5.f` (`CDOPRI`, dense output `CONTD5`, section II.6),
//! including Hairer's defaults for the controller: fac_min = 0.2, fac_max = 10, β = 0.04.

use super::{IntegrateError, Method, OdeRhs, Scheme, Tol, combine, dim, eval_stage};

/// The DOPRI5 scheme (zero-sized; see the module docs).
pub(super) struct Dopri5;

/// Nodes c_i.
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];

/// Rows of the Runge–Kutta matrix as (column, a_ij); row 6 holds the weights b_j of the
/// 5th-order solution (FSAL: the 7th stage is evaluated at y1).
const A: [&[(usize, f64)]; 7] = [
    &[],
    &[(0, 1.0 / 5.0)],
    &[(0, 3.0 / 40.0), (1, 9.0 / 40.0)],
    &[(0, 44.0 / 45.0), (1, -56.0 / 15.0), (2, 32.0 / 9.0)],
    &[
        (0, 19372.0 / 6561.0),
        (1, -25360.0 / 2187.0),
        (2, 64448.0 / 6561.0),
        (3, -212.0 / 729.0),
    ],
    &[
        (0, 9017.0 / 3168.0),
        (1, -355.0 / 33.0),
        (2, 46732.0 / 5247.0),
        (3, 49.0 / 176.0),
        (4, -5103.0 / 18656.0),
    ],
    &[
        (0, 35.0 / 384.0),
        (2, 500.0 / 1113.0),
        (3, 125.0 / 192.0),
        (4, -2187.0 / 6784.0),
        (5, 11.0 / 84.0),
    ],
];

/// Error weights e_j = b_j − b̂_j (`E1..E7` of `dopri5.f`).
const E: [(usize, f64); 6] = [
    (0, 71.0 / 57600.0),
    (2, -71.0 / 16695.0),
    (3, 71.0 / 1920.0),
    (4, -17253.0 / 339200.0),
    (5, 22.0 / 525.0),
    (6, -1.0 / 40.0),
];

/// Dense-output weights `D1..D7` of `dopri5.f`.
const D: [(usize, f64); 6] = [
    (0, -12715105075.0 / 11282082432.0),
    (2, 87487479700.0 / 32700410799.0),
    (3, -10690763975.0 / 1880347072.0),
    (4, 701980252875.0 / 199316789632.0),
    (5, -1453857185.0 / 822651844.0),
    (6, 69997945.0 / 29380423.0),
];

impl Scheme for Dopri5 {
    const METHOD: Method = Method::Dopri5;
    const ORDER: i32 = 5;
    const STAGES: usize = 7;
    const FSAL: usize = 6;
    const NCONT: usize = 5;
    const EXPO1: f64 = 0.2 - Self::BETA * 0.75;
    const BETA: f64 = 0.04;
    const FAC_MIN: f64 = 0.2;
    const FAC_MAX: f64 = 10.0;

    #[inline]
    fn pow_expo1(err: f64) -> f64 {
        (Self::EXPO1 * err.ln()).exp()
    }
    #[inline]
    fn pow_beta(x: f64) -> f64 {
        (Self::BETA * x.ln()).exp()
    }

    #[inline]
    fn attempt<R: OdeRhs, const N: usize>(
        rhs: &mut R,
        t: f64,
        t1: f64,
        h: f64,
        y: &[f64],
        k: &mut [f64],
        y1: &mut [f64],
        ytmp: &mut [f64],
        tol: &Tol,
        evals: &mut usize,
    ) -> Result<f64, IntegrateError<R::Error>> {
        let n = dim::<N>(y.len());
        // Cut to the dimension, so that with `N` a constant every index below is known to be
        // in bounds.
        let (y, y1, ytmp) = (&y[..n], &mut y1[..n], &mut ytmp[..n]);
        let k = &mut k[..Self::STAGES * n];
        // Unrolled so that every row is a constant the compiler can fold into the loops.
        macro_rules! stage {
            ($s:expr) => {
                combine(ytmp, y, h, A[$s], k, n);
                let ts = if C[$s] == 1.0 { t1 } else { t + C[$s] * h };
                eval_stage::<R, N>(rhs, ts, ytmp, k, $s, n, evals)?;
            };
        }
        stage!(1);
        stage!(2);
        stage!(3);
        stage!(4);
        stage!(5);
        combine(y1, y, h, A[6], k, n);
        eval_stage::<R, N>(rhs, t1, y1, k, 6, n, evals)?;
        let mut err = 0.0;
        for i in 0..tol.nerr {
            let mut e = 0.0;
            for &(j, w) in &E {
                e += w * k[j * n + i];
            }
            let sk = tol.atol + tol.rtol * y[i].abs().max(y1[i].abs());
            err += (h * e / sk).powi(2);
        }
        Ok(if tol.nerr == 0 {
            0.0
        } else {
            (err / tol.nerr as f64).sqrt()
        })
    }

    #[inline]
    fn finish<R: OdeRhs, const N: usize>(
        _rhs: &mut R,
        _t1: f64,
        _y1: &[f64],
        _k: &mut [f64],
        _evals: &mut usize,
    ) -> Result<(), IntegrateError<R::Error>> {
        // The FSAL stage is part of the error estimate, already in k[6].
        Ok(())
    }

    fn dense<R: OdeRhs, const N: usize>(
        _rhs: &mut R,
        _t: f64,
        h: f64,
        y: &[f64],
        y1: &[f64],
        k: &mut [f64],
        _ytmp: &mut [f64],
        cont: &mut [f64],
        _evals: &mut usize,
    ) -> Result<(), IntegrateError<R::Error>> {
        let n = dim::<N>(y.len());
        let (y, y1) = (&y[..n], &y1[..n]);
        let k = &mut k[..Self::STAGES * n];
        let cont = &mut cont[..Self::NCONT * n];
        for i in 0..n {
            let ydiff = y1[i] - y[i];
            let bspl = h * k[i] - ydiff;
            cont[i] = y[i];
            cont[n + i] = ydiff;
            cont[2 * n + i] = bspl;
            cont[3 * n + i] = ydiff - h * k[6 * n + i] - bspl;
            let mut acc = 0.0;
            for &(j, w) in &D {
                acc += w * k[j * n + i];
            }
            cont[4 * n + i] = h * acc;
        }
        Ok(())
    }

    #[inline]
    fn eval(theta: f64, cont: &[f64], n: usize, out: &mut [f64]) {
        let th1 = 1.0 - theta;
        for i in 0..n {
            out[i] = cont[i]
                + theta
                    * (cont[n + i]
                        + th1
                            * (cont[2 * n + i]
                                + theta * (cont[3 * n + i] + th1 * cont[4 * n + i])));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row_dot(row: &[(usize, f64)], q: i32) -> f64 {
        row.iter().map(|&(j, a)| a * C[j].powi(q)).sum()
    }

    #[test]
    fn rows_sum_to_nodes() {
        for s in 1..7 {
            let sum: f64 = A[s].iter().map(|&(_, a)| a).sum();
            assert!((sum - C[s]).abs() < 1e-15, "row {s}: {sum} vs {}", C[s]);
        }
    }

    #[test]
    fn quadrature_conditions() {
        // Σ b_j c_j^q = 1/(q+1) for q < 5 (order 5).
        for q in 0..5 {
            let v = row_dot(A[6], q);
            assert!((v - 1.0 / (q + 1) as f64).abs() < 1e-15, "q = {q}: {v}");
        }
        // The embedded 4th-order weights b̂ = b − e satisfy them for q < 4 (and e differs
        // at q = 4, the error estimate is not trivial).
        for q in 0..4 {
            let v: f64 = E.iter().map(|&(j, e)| e * C[j].powi(q)).sum();
            assert!(v.abs() < 1e-15, "q = {q}: {v}");
        }
        let v4: f64 = E.iter().map(|&(j, e)| e * C[j].powi(4)).sum();
        assert!(v4.abs() > 1e-6);
        // The dense weights at θ = 1 vanish into y1: the CONTD5 form makes them multiply
        // θ²(1-θ)², so only Σ d_j = 0 is a consistency condition.
        let sd: f64 = D.iter().map(|&(_, d)| d).sum();
        assert!(sd.abs() < 1e-14, "{sd}");
    }
}

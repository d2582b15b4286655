//! Derived equations (docs/spec.md 4.11): energies, mass matrix, Coriolis matrix and
//! potential gradient.

use std::fmt::Write;

use super::Sections;

/// $K$ and $V$ (thesis 3.15, 3.6), $M(q)$ (thesis 3.17), $N(q, \dot q)$ in Christoffel form
/// and $V'(q)$ (thesis 3.21), zero entries omitted.
pub(super) fn equations(d: &mut String, s: &Sections) {
    let (eq, q, r) = (s.eq, &s.q, &s.r);
    let name = |i: usize| s.m.coords[i].name.as_str();
    let n = s.m.nq();
    let _ = writeln!(d, "\n## Energies\n");
    let _ = writeln!(
        d,
        "Kinetic energy $K = \\tfrac12 \\dot q^T M(q) \\dot q$ (thesis 3.15):\n"
    );
    let _ = writeln!(d, "$$K = {}$$\n", r.tex("K", &eq.kinetic));
    let _ = writeln!(
        d,
        "Potential energy (gravity along the true vertical on a slope $\\gamma$, plus the declared potentials; thesis 3.6):\n"
    );
    let _ = writeln!(d, "$$V = {}$$\n", r.tex("V", &eq.potential));

    let _ = writeln!(d, "## Mass matrix $M(q)$ (thesis 3.17)\n");
    let _ = writeln!(
        d,
        "$M_{{jk}} = \\sum_i m_i (\\partial_j X_i \\partial_k X_i + \\partial_j Y_i \\partial_k Y_i) + I_i \\partial_j \\varphi_i \\partial_k \\varphi_i$; symmetric, upper triangle shown (zero entries omitted).\n"
    );
    for i in 0..n {
        for j in i..n {
            if !eq.mass[i][j].is_zero() {
                let _ = writeln!(
                    d,
                    "$$M_{{{},{}}} = {}$$",
                    q[i],
                    q[j],
                    r.tex(&format!("M[{},{}]", name(i), name(j)), &eq.mass[i][j])
                );
            }
        }
    }

    let _ = writeln!(d, "\n## Coriolis and centrifugal matrix $N(q, \\dot q)$\n");
    let _ = writeln!(
        d,
        "Printed in **Christoffel form**: $N_{{ij}} = \\sum_k \\Gamma_{{ijk}} \\dot q_k$ with \
         $\\Gamma_{{ijk}} = \\tfrac12 (\\partial_k M_{{ij}} + \\partial_j M_{{ik}} - \\partial_i M_{{jk}})$, \
         for which $\\dot M - 2N$ is skew-symmetric. The thesis (3.22) writes \
         $N_{{ij}} = \\sum_n \\partial_j M_{{in}} \\dot q_n - \\tfrac12 \\sum_n \\partial_i M_{{jn}} \\dot q_n$: \
         a different matrix (not skew) with the same product $N \\dot q$. Zero entries omitted.\n"
    );
    for i in 0..n {
        for j in 0..n {
            if !eq.coriolis[i][j].is_zero() {
                let _ = writeln!(
                    d,
                    "$$N_{{{},{}}} = {}$$",
                    q[i],
                    q[j],
                    r.tex(&format!("N[{},{}]", name(i), name(j)), &eq.coriolis[i][j])
                );
            }
        }
    }

    let _ = writeln!(
        d,
        "\n## Potential gradient $V'(q) = \\partial V / \\partial q$ (thesis 3.21)\n"
    );
    for i in 0..n {
        if !eq.grad_v[i].is_zero() {
            let _ = writeln!(
                d,
                "$$V'_{{{}}} = {}$$",
                q[i],
                r.tex(&format!("V'[{}]", name(i)), &eq.grad_v[i])
            );
        }
    }
}

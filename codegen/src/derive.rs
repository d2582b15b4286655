//! The symbolic derivation: from bodies, potentials and constraints to M, N, V′, energies,
//! constraint Jacobians and velocity-product terms.
//!
//! ```text
//! M_jk   = Σ_i m_i (∂X_i/∂q_j ∂X_i/∂q_k + ∂Y_i/∂q_j ∂Y_i/∂q_k) + I_i ∂φ_i/∂q_j ∂φ_i/∂q_k   (thesis 3.17)
//! Γ_ijk  = ½ (∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i)                  (Christoffel symbols)
//! N_ij   = Σ_k Γ_ijk q̇_k       (Ṁ − 2N skew-symmetric; N q̇ equals that of thesis 3.22)
//! V′_j   = ∂V/∂q_j,  V = Σ_i m_i g (Y_i cos γ − X_i sin γ) + Σ potentials   (thesis 3.6, 3.21)
//! G      = ∂g/∂q,   Ġ q̇ = Σ_jk ∂²g/∂q_j∂q_k q̇_j q̇_k                    (thesis 5.24)
//! ```

use symbolica::atom::Atom;

use crate::resolve::{Constraint, Mode, Model, Reset};
use crate::symbolic::Bridge;

/// A planar point with its Jacobian and `J̇ q̇`.
pub struct PointEq {
    pub value: [Atom; 2],
    pub jac: [Vec<Atom>; 2],
    pub bias: [Atom; 2],
}

pub struct ConstraintEq {
    pub value: Vec<Atom>,
    pub jac: Vec<Vec<Atom>>,
    pub bias: Vec<Atom>,
}

pub struct ModeEq {
    pub free: Vec<usize>,
    /// Free-free block of M.
    pub m: Vec<Vec<Atom>>,
    /// Free part of N q̇ + V′ with locked velocities zero.
    pub h: Vec<Atom>,
}

pub struct ResetEq {
    pub set: Option<Vec<Atom>>,
    pub map: Option<Vec<Atom>>,
    /// ∂map_i/∂q_j (maps velocities through the relabelling).
    pub map_jac: Option<Vec<Atom>>,
}

pub struct Equations {
    pub mass: Vec<Vec<Atom>>,
    pub coriolis: Vec<Vec<Atom>>,
    pub grad_v: Vec<Atom>,
    pub kinetic: Atom,
    pub potential: Atom,
    pub modes: Vec<ModeEq>,
    pub constraints: Vec<ConstraintEq>,
    pub points: Vec<PointEq>,
    pub com: PointEq,
    pub scalars: Vec<Atom>,
    /// Guard functions, flattened over modes in declaration order.
    pub guards: Vec<Atom>,
    /// Side conditions, flattened over modes and guards.
    pub conditions: Vec<Atom>,
    pub resets: Vec<ResetEq>,
    pub masses: Vec<Atom>,
    pub total_mass: Atom,
    pub gravity: [Atom; 2],
    pub checks: Vec<Atom>,
}

/// Derives all equations of a model.
pub fn derive(m: &Model, br: &Bridge) -> Equations {
    let n = m.nq();
    let zero = || Atom::num(0);

    // Kinematics of the bodies.
    let mut mass = vec![vec![zero(); n]; n];
    let mut potential = zero();
    let (g, slope) = match &m.gravity {
        Some((g, s)) => (br.atom(g), br.atom(s)),
        None => (zero(), zero()),
    };
    let sin_slope = trig(&slope, true);
    let cos_slope = trig(&slope, false);
    let mut masses = Vec::new();
    let mut total_mass = zero();
    let mut com_num = [zero(), zero()];
    for b in &m.bodies {
        let mb = br.atom(&b.mass);
        let (x, y) = (br.atom(&b.x), br.atom(&b.y));
        let jx: Vec<Atom> = (0..n).map(|k| br.d(&x, k)).collect();
        let jy: Vec<Atom> = (0..n).map(|k| br.d(&y, k)).collect();
        let ja: Option<(Atom, Vec<Atom>)> = match (&b.inertia, &b.angle) {
            (Some(i), Some(a)) => {
                let a = br.atom(a);
                Some((br.atom(i), (0..n).map(|k| br.d(&a, k)).collect()))
            }
            _ => None,
        };
        for j in 0..n {
            for k in j..n {
                let mut term = &jx[j] * &jx[k] + &jy[j] * &jy[k];
                term = &mb * term;
                if let Some((inertia, jphi)) = &ja {
                    term = term + inertia * &jphi[j] * &jphi[k];
                }
                mass[j][k] = &mass[j][k] + term;
            }
        }
        // Gravity: height above the (sloped) ground along the true vertical.
        potential = potential + &mb * &g * (&y * &cos_slope - &x * &sin_slope);
        com_num[0] = &com_num[0] + &mb * &x;
        com_num[1] = &com_num[1] + &mb * &y;
        total_mass = total_mass + &mb;
        masses.push(mb);
    }
    for p in &m.potentials {
        potential = potential + br.atom(&p.expr);
    }
    for j in 0..n {
        for k in j..n {
            mass[j][k] = br.reduce(&mass[j][k]);
            if k > j {
                mass[k][j] = mass[j][k].clone();
            }
        }
    }
    let potential = br.reduce(&potential);
    let grad_v: Vec<Atom> = (0..n).map(|j| br.reduce(&br.d(&potential, j))).collect();

    let coriolis = coriolis_matrix(br, &mass);
    let kinetic = kinetic_energy(br, &mass);
    let modes = m
        .modes
        .iter()
        .map(|md| mode_eq(br, md, &mass, &coriolis, &grad_v))
        .collect();

    let constraints = m
        .constraints
        .iter()
        .map(|c| constraint_eq(br, c, n))
        .collect();
    let points = m
        .points
        .iter()
        .map(|p| point_eq(br, n, br.atom(&p.x), br.atom(&p.y)))
        .collect();
    let com = point_eq(br, n, &com_num[0] / &total_mass, &com_num[1] / &total_mass);
    let scalars = m.scalars.iter().map(|s| br.atom(&s.expr)).collect();
    let (guards, conditions) = guard_atoms(br, m);
    let resets = m.resets.iter().map(|r| reset_eq(br, r, n)).collect();
    let gravity = [&g * &sin_slope, -(&g * &cos_slope)];
    let checks = m.checks.iter().map(|c| br.atom(&c.expr)).collect();
    Equations {
        mass,
        coriolis,
        grad_v,
        kinetic,
        potential,
        modes,
        constraints,
        points,
        com,
        scalars,
        guards,
        conditions,
        resets,
        masses,
        total_mass,
        gravity,
        checks,
    }
}

/// `J̇ q̇` for one row `J = ∂f/∂q`: Σ_k ∂(J q̇)/∂q_k q̇_k.
fn bias(br: &Bridge, row: &[Atom]) -> Atom {
    let mut jqd = Atom::num(0);
    for (k, j) in row.iter().enumerate() {
        if !j.is_zero() {
            jqd = jqd + j * br.vel_atom(k);
        }
    }
    br.dt(&jqd)
}

fn trig(a: &Atom, sin: bool) -> Atom {
    use symbolica::atom::{FunctionBuilder, Symbol};
    FunctionBuilder::new(if sin { Symbol::SIN } else { Symbol::COS })
        .add_arg(a)
        .finish()
}

/// The Coriolis/centrifugal matrix in Christoffel form: `N_ij = Σ_k Γ_ijk q̇_k` with
/// `Γ_ijk = ½ (∂_k M_ij + ∂_j M_ik − ∂_i M_jk)`, for which Ṁ − 2N is skew-symmetric (the
/// product N q̇ is that of thesis 3.22).
fn coriolis_matrix(br: &Bridge, mass: &[Vec<Atom>]) -> Vec<Vec<Atom>> {
    let n = mass.len();
    let zero = || Atom::num(0);
    // dM[k][i][j] = ∂M_ij/∂q_k.
    let dm: Vec<Vec<Vec<Atom>>> = (0..n)
        .map(|k| {
            (0..n)
                .map(|i| (0..n).map(|j| br.d(&mass[i][j], k)).collect())
                .collect()
        })
        .collect();
    let gamma = |i: usize, j: usize, k: usize| -> Atom {
        let s = &dm[k][i][j] + &dm[j][i][k] - &dm[i][j][k];
        s / Atom::num(2)
    };
    let mut coriolis = vec![vec![zero(); n]; n];
    for (i, row) in coriolis.iter_mut().enumerate() {
        for (j, c) in row.iter_mut().enumerate() {
            let mut s = zero();
            for k in 0..n {
                let gk = gamma(i, j, k);
                if !gk.is_zero() {
                    s = s + gk * br.vel_atom(k);
                }
            }
            *c = br.reduce(&s);
        }
    }
    coriolis
}

/// The kinetic energy K = ½ q̇ᵀ M(q) q̇ (thesis 3.15).
fn kinetic_energy(br: &Bridge, mass: &[Vec<Atom>]) -> Atom {
    let n = mass.len();
    let zero = || Atom::num(0);
    let mut kinetic = zero();
    for j in 0..n {
        for k in 0..n {
            kinetic = kinetic + &mass[j][k] * br.vel_atom(j) * br.vel_atom(k);
        }
    }
    br.reduce(&(kinetic / Atom::num(2)))
}

/// The reduced dynamics of mode `md`: the free-free block of M and the free part of
/// h = N q̇ + V′ with the locked velocities zero (thesis 3.18).
fn mode_eq(
    br: &Bridge,
    md: &Mode,
    mass: &[Vec<Atom>],
    coriolis: &[Vec<Atom>],
    grad_v: &[Atom],
) -> ModeEq {
    let zero = || Atom::num(0);
    let free = md.free(mass.len());
    let mm = free
        .iter()
        .map(|&i| free.iter().map(|&j| mass[i][j].clone()).collect())
        .collect();
    let h = free
        .iter()
        .map(|&i| {
            let mut s = zero();
            for &j in &free {
                s = s + &coriolis[i][j] * br.vel_atom(j);
            }
            let s = br.zero_vels(&s, &md.locked);
            br.reduce(&(s + &grad_v[i]))
        })
        .collect();
    ModeEq { free, m: mm, h }
}

/// Position, Jacobian and bias (J̇ q̇) of the point (x, y).
fn point_eq(br: &Bridge, n: usize, x: Atom, y: Atom) -> PointEq {
    let jx: Vec<Atom> = (0..n).map(|k| br.d(&x, k)).collect();
    let jy: Vec<Atom> = (0..n).map(|k| br.d(&y, k)).collect();
    let bias = [bias(br, &jx), bias(br, &jy)];
    PointEq {
        value: [x, y],
        jac: [jx, jy],
        bias,
    }
}

/// The rows g(q) of constraint `c`, their Jacobian G = ∂g/∂q and the bias Ġ q̇ (thesis
/// 5.20–5.24).
fn constraint_eq(br: &Bridge, c: &Constraint, n: usize) -> ConstraintEq {
    let value: Vec<Atom> = c.equations.iter().map(|e| br.atom(e)).collect();
    let jac: Vec<Vec<Atom>> = value
        .iter()
        .map(|v| (0..n).map(|k| br.d(v, k)).collect())
        .collect();
    let bias = jac.iter().map(|row| bias(br, row)).collect();
    ConstraintEq { value, jac, bias }
}

/// Every guard function and every side condition, numbered across modes in order.
fn guard_atoms(br: &Bridge, m: &Model) -> (Vec<Atom>, Vec<Atom>) {
    let mut guards = Vec::new();
    let mut conditions = Vec::new();
    for md in &m.modes {
        for g in &md.guards {
            guards.push(br.atom(&g.function));
            for c in &g.conditions {
                conditions.push(br.atom(c));
            }
        }
    }
    (guards, conditions)
}

/// The `set` and `map` of reset `r`, and the Jacobian of the map (row-major).
fn reset_eq(br: &Bridge, r: &Reset, n: usize) -> ResetEq {
    let map: Option<Vec<Atom>> = r
        .map
        .as_ref()
        .map(|v| v.iter().map(|e| br.atom(e)).collect());
    let map_jac = map.as_ref().map(|v| {
        v.iter()
            .flat_map(|a| (0..n).map(|k| br.d(a, k)).collect::<Vec<_>>())
            .collect()
    });
    ResetEq {
        set: r
            .set
            .as_ref()
            .map(|v| v.iter().map(|e| br.atom(e)).collect()),
        map,
        map_jac,
    }
}

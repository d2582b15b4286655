//! A hand-written [`Model`] for the runtime's own tests: the rimless wheel on a slope, whose
//! gait, fixed point and Floquet multiplier are known in closed form.
//!
//! # The model
//! A wheel of mass `m` and moment of inertia `I` about its hub, with massless spokes of length
//! `L` at angles `2α` apart, rolls down a slope of angle `γ` (McGeer 1990, *Passive dynamic
//! walking*, Int. J. Robot. Res. 9(2); Coleman, Chatterjee & Ruina 1997, *Motions of a
//! rimless spoked wheel: a simple 3D system with impacts*, Dyn. Stab. Syst. 12(3)). In the slope
//! frame (X down the slope, Y normal to it) the coordinates are `q = (x, y, θ)`: the stance
//! foot and the stance spoke's angle from the slope normal (positive down the slope). The hub
//! is at `(x + L sin θ, y + L cos θ)` and gravity per unit mass is `g (sin γ, −cos γ)`:
//!
//! ```text
//! T = ½ m |ḣ|² + ½ I θ̇²,     V = m g ((y + L cos θ) cos γ − (x + L sin θ) sin γ)
//! ```
//!
//! The single mode locks the foot (x, y) and leaves θ free: `J θ̈ = m g L sin(θ + γ)` with
//! `J = m L² + I`, and the energy `½ J θ̇² + m g L cos(θ + γ)` is conserved.
//!
//! # The step
//! The next spoke's foot `(x, y) + L (sin θ − sin(θ − 2α), cos θ − cos(θ − 2α))` touches the
//! slope at `θ = α` (guard 0, falling). The relabelling `θ ↦ θ − 2α` makes it the stance foot
//! and the plastic impact stops it; the angular momentum about the new foot is conserved,
//!
//! ```text
//! J θ̇⁺ = (m L² cos 2α + I) θ̇⁻,    θ̇⁺ = η θ̇⁻,   η = (m L² cos 2α + I) / (m L² + I)
//! ```
//!
//! (Coleman et al. 1997, eq. 2 with I = 0 gives η = cos 2α). Guard 1 (falling) fails when the
//! hub touches the slope (`L cos θ = 0`), a wheel that rolls back.
//!
//! # The fixed point and its multiplier
//! From θ = −α to θ = α the energy gives `θ̇⁻² = θ̇₀² + K(θ₀)`,
//! `K(θ₀) = 2 (m g L / J) (cos(θ₀ + γ) − cos(α + γ))`, with `K(−α) = 4 (m g L / J) sin α sin γ`.
//! The section is the post-impact state `(θ, θ̇)`; θ⁺ = −α always, and the fixed point is
//!
//! ```text
//! θ* = −α,   ω*² = η² K(−α) / (1 − η²)
//! ```
//!
//! (McGeer 1990, eq. 8; Coleman et al. 1997, eq. 6, `Ω* = cot 2α √(4 sin α sin γ)` in units of
//! √(g/L) for I = 0). The step map `P(θ₀, ω₀) = (−α, η √(ω₀² + K(θ₀)))` has the Jacobian
//!
//! ```text
//! DP(x*) = [ 0  0 ; −η² (m g L / J) sin(γ − α) / ω*   η² ]
//! ```
//!
//! so the Floquet multipliers are 0 and η² (Coleman et al. 1997: cos² 2α for I = 0).

use crate::model::*;
use crate::scalar::Scalar;

/// Parameter values of the wheel used by the tests: mass, spoke length, inertia about the hub,
/// gravity, half the spoke angle, slope.
pub const M: f64 = 1.0;
pub const L: f64 = 1.0;
pub const INERTIA: f64 = 0.05;
pub const G: f64 = 9.81;
pub const ALPHA: f64 = 0.3;
pub const GAMMA: f64 = 0.1;

/// The rimless wheel ([module documentation](self)).
#[derive(Clone, Copy, Debug)]
pub struct RimlessWheel;

/// The parameters of [`RimlessWheel`] (the legs are identical: the leg assignment is ignored).
#[derive(Clone, Copy, Debug)]
pub struct Wheel {
    pub m: f64,
    pub l: f64,
    pub inertia: f64,
    pub g: f64,
    pub alpha: f64,
    pub gamma: f64,
}

impl Wheel {
    /// `J = m L² + I`, the inertia about the stance foot.
    pub fn j(&self) -> f64 {
        self.m * self.l * self.l + self.inertia
    }
    /// The impact's velocity ratio `η = (m L² cos 2α + I) / (m L² + I)`.
    pub fn eta(&self) -> f64 {
        (self.m * self.l * self.l * (2.0 * self.alpha).cos() + self.inertia) / self.j()
    }
    /// `K(θ₀) = 2 (m g L / J) (cos(θ₀ + γ) − cos(α + γ))`: θ̇⁻² − θ̇₀² over the step.
    pub fn k(&self, theta0: f64) -> f64 {
        2.0 * self.m * self.g * self.l / self.j()
            * ((theta0 + self.gamma).cos() - (self.alpha + self.gamma).cos())
    }
    /// The post-impact angular speed of the period-1 gait, `ω*² = η² K(−α) / (1 − η²)`.
    pub fn omega_star(&self) -> f64 {
        let eta = self.eta();
        (eta * eta * self.k(-self.alpha) / (1.0 - eta * eta)).sqrt()
    }
    /// The Jacobian of the step map at the fixed point, row-major `[[0, 0], [a, η²]]`.
    pub fn step_jacobian(&self) -> [[f64; 2]; 2] {
        let eta2 = self.eta() * self.eta();
        let a = -eta2 * self.m * self.g * self.l / self.j() * (self.gamma - self.alpha).sin()
            / self.omega_star();
        [[0.0, 0.0], [a, eta2]]
    }
    /// Time from θ₀ to the touchdown at θ = α starting at rate ω₀ > 0: `∫ dθ / θ̇(θ)`, with
    /// `θ̇(θ)² = ω₀² + 2 (m g L / J) (cos(θ₀ + γ) − cos(θ + γ))`, by composite Simpson on
    /// `n` (even) intervals.
    pub fn step_time(&self, theta0: f64, omega0: f64, n: usize) -> f64 {
        let c = 2.0 * self.m * self.g * self.l / self.j();
        let rate = |th: f64| {
            (omega0 * omega0 + c * ((theta0 + self.gamma).cos() - (th + self.gamma).cos())).sqrt()
        };
        let h = (self.alpha - theta0) / n as f64;
        let sum: f64 = (0..=n)
            .map(|i| {
                let w = if i == 0 || i == n {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                w / rate(theta0 + i as f64 * h)
            })
            .sum();
        sum * h / 3.0
    }
}

static PARAMETERS: [ParamInfo; 6] = {
    const fn p(name: &'static str, default: f64, unit: &'static str) -> ParamInfo {
        ParamInfo {
            name,
            default,
            unit,
            doc: "",
            leg: None,
            line: 0,
            integer: false,
        }
    }
    [
        p("m", M, "kg"),
        p("L", L, "m"),
        p("I", INERTIA, "kg m^2"),
        p("g", G, "m/s^2"),
        p("alpha", ALPHA, "rad"),
        p("gamma", GAMMA, "rad"),
    ]
};

static GUARDS: [GuardInfo; 2] = [
    GuardInfo {
        name: "touchdown",
        function: 0,
        direction: Crossing::Falling,
        conditions: &[],
        action: GuardAction::Transition {
            next: 0,
            reset: Some(0),
        },
        text: "y + L cos(theta) - L cos(theta - 2 alpha) = 0",
    },
    GuardInfo {
        name: "hub_down",
        function: 1,
        direction: Crossing::Falling,
        conditions: &[],
        action: GuardAction::Fail {
            message: "the hub touched the slope",
        },
        text: "L cos(theta) = 0",
    },
];

/// The static description of [`RimlessWheel`].
pub static INFO: ModelInfo = ModelInfo {
    name: "rimless",
    title: "Rimless wheel (runtime tests)",
    spec_file: "",
    spec_hash: 0,
    generator: "hand-written",
    parameters: &PARAMETERS,
    derived: &[],
    legs: None,
    coordinates: &[
        CoordInfo {
            name: "x",
            unit: "m",
            doc: "stance foot along the slope",
        },
        CoordInfo {
            name: "y",
            unit: "m",
            doc: "stance foot normal to the slope",
        },
        CoordInfo {
            name: "theta",
            unit: "rad",
            doc: "stance spoke from the slope normal",
        },
    ],
    modes: &[ModeInfo {
        name: "roll",
        locked: &[0, 1],
        free: &[2],
        constraints: &[],
        guards: &GUARDS,
    }],
    resets: &[ResetInfo {
        name: "touchdown",
        set: &[],
        law: ImpactLaw::Plastic,
        contact: &[],
        swap_legs: false,
        has_map: true,
    }],
    constraints: &[],
    points: &[
        PointInfo {
            name: "hub",
            doc: "",
            frame: None,
            foot: None,
            body: None,
        },
        PointInfo {
            name: "foot",
            doc: "stance foot",
            frame: None,
            foot: None,
            body: None,
        },
        PointInfo {
            name: "next_foot",
            doc: "foot of the next spoke",
            frame: None,
            foot: None,
            body: None,
        },
    ],
    scalars: &[ScalarInfo {
        name: "spoke_angle",
        unit: "rad",
        doc: "2 alpha",
    }],
    checks: &[],
    gait: Some(GaitInfo {
        start_mode: 0,
        section: (0, 0),
        touchdown: (0, 0),
        liftoff: None,
        energy_param: None,
        max_step_time: 10.0,
        hip_point: Some(0),
        stance_contact_point: 1,
        swing_contact_point: Some(2),
        interleg_angle: Some(0),
    }),
    guess_q: &[0.0, 0.0, -ALPHA],
    guess_qd: &[0.0, 0.0, 1.5],
    bodies: &["wheel"],
    feet: &[],
};

impl RimlessWheel {
    /// Hub position `(x + L sin θ, y + L cos θ)`.
    fn hub<S: Scalar>(b: &Wheel, q: &[S]) -> [S; 2] {
        [q[0] + q[2].sin() * b.l, q[1] + q[2].cos() * b.l]
    }
    /// Offset of the next spoke's foot from the stance foot, `L (sin θ − sin(θ − 2α), cos θ −
    /// cos(θ − 2α))`.
    fn next_foot_offset<S: Scalar>(b: &Wheel, th: S) -> [S; 2] {
        let next = th - 2.0 * b.alpha;
        [(th.sin() - next.sin()) * b.l, (th.cos() - next.cos()) * b.l]
    }
    /// `∂M/∂θ` (the only coordinate M depends on), row-major 3 × 3.
    fn mass_matrix_dtheta<S: Scalar>(b: &Wheel, th: S) -> [S; 9] {
        let z = S::zero();
        let d02 = -th.sin() * (b.m * b.l);
        let d12 = -th.cos() * (b.m * b.l);
        [z, z, d02, z, z, d12, d02, d12, z]
    }
}

impl Model for RimlessWheel {
    type Bound = Wheel;
    const MAX_FREE: usize = 1;

    fn info(&self) -> &'static ModelInfo {
        &INFO
    }
    fn bind(&self, p: &[f64], _legs: LegAssignment) -> Wheel {
        Wheel {
            m: p[0],
            l: p[1],
            inertia: p[2],
            g: p[3],
            alpha: p[4],
            gamma: p[5],
        }
    }
    fn check(&self, _i: usize, _params: &[f64]) -> f64 {
        1.0
    }
    fn body_masses(&self, b: &Wheel, out: &mut [f64]) {
        out[0] = b.m;
    }
    /// The guess `theta = -alpha` with the given `alpha`, as a spec's `guess = { theta =
    /// "-alpha" }` is emitted (the other entries are `INFO`'s, which has `-ALPHA` at the
    /// default).
    fn guess(&self, params: &[f64], q: &mut [f64], qd: &mut [f64]) {
        q.copy_from_slice(INFO.guess_q);
        qd.copy_from_slice(INFO.guess_qd);
        q[2] = -params[4];
    }
    /// The wheel declares no feet.
    fn foot_radius(&self, foot: usize, _: &Wheel) -> f64 {
        panic!("no foot {foot}")
    }
    /// `M = [[m, 0, m L cos θ], [0, m, −m L sin θ], [m L cos θ, −m L sin θ, m L² + I]]`.
    fn mass_matrix<S: Scalar>(&self, b: &Wheel, q: &[S], out: &mut [S]) {
        let (s, c) = (q[2].sin(), q[2].cos());
        let z = S::zero();
        let m = S::cst(b.m);
        let (m02, m12) = (c * (b.m * b.l), -s * (b.m * b.l));
        out.copy_from_slice(&[m, z, m02, z, m, m12, m02, m12, S::cst(b.j())]);
    }
    /// Christoffel form `N_ij = ½ Σ_k (∂_k M_ij + ∂_j M_ik − ∂_i M_jk) q̇_k`; only ∂_θ M is
    /// nonzero.
    fn coriolis_matrix<S: Scalar>(&self, b: &Wheel, q: &[S], qd: &[S], out: &mut [S]) {
        let d = Self::mass_matrix_dtheta(b, q[2]);
        let dq: Vec<S> = (0..3)
            .map(|i| d[3 * i] * qd[0] + d[3 * i + 1] * qd[1] + d[3 * i + 2] * qd[2])
            .collect();
        for i in 0..3 {
            for j in 0..3 {
                let mut n = d[3 * i + j] * qd[2];
                if j == 2 {
                    n += dq[i];
                }
                if i == 2 {
                    n -= dq[j];
                }
                out[3 * i + j] = n * 0.5;
            }
        }
    }
    /// `V′ = m g (−sin γ, cos γ, −L sin(θ + γ))`.
    fn potential_gradient<S: Scalar>(&self, b: &Wheel, q: &[S], out: &mut [S]) {
        let mg = b.m * b.g;
        out[0] = S::cst(-mg * b.gamma.sin());
        out[1] = S::cst(mg * b.gamma.cos());
        out[2] = -(q[2] + b.gamma).sin() * (mg * b.l);
    }
    fn kinetic_energy<S: Scalar>(&self, b: &Wheel, q: &[S], qd: &[S]) -> S {
        let mut m = [S::zero(); 9];
        self.mass_matrix(b, q, &mut m);
        let mut t = S::zero();
        for i in 0..3 {
            for j in 0..3 {
                t += qd[i] * m[3 * i + j] * qd[j];
            }
        }
        t * 0.5
    }
    fn potential_energy<S: Scalar>(&self, b: &Wheel, q: &[S]) -> S {
        let h = Self::hub(b, q);
        (h[1] * b.gamma.cos() - h[0] * b.gamma.sin()) * (b.m * b.g)
    }
    /// Foot locked: `M_θθ = J`, `h_θ = ∂V/∂θ` (`N_θθ = 0`).
    fn mode_dynamics<S: Scalar>(
        &self,
        _mode: usize,
        b: &Wheel,
        q: &[S],
        _qd: &[S],
        m_out: &mut [S],
        h_out: &mut [S],
    ) {
        let mut grad = [S::zero(); 3];
        self.potential_gradient(b, q, &mut grad);
        m_out[0] = S::cst(b.j());
        h_out[0] = grad[2];
    }
    fn constraint<S: Scalar>(&self, _c: usize, _b: &Wheel, _q: &[S], _out: &mut [S]) {
        unreachable!("the rimless wheel has no constraints")
    }
    fn constraint_jacobian<S: Scalar>(&self, _c: usize, _b: &Wheel, _q: &[S], _out: &mut [S]) {
        unreachable!("the rimless wheel has no constraints")
    }
    fn constraint_bias<S: Scalar>(&self, _c: usize, _b: &Wheel, _q: &[S], _qd: &[S], _o: &mut [S]) {
        unreachable!("the rimless wheel has no constraints")
    }
    /// 0: height of the next foot; 1: height of the hub above the stance foot.
    fn guard<S: Scalar>(&self, g: usize, b: &Wheel, q: &[S], _qd: &[S]) -> S {
        match g {
            0 => q[1] + Self::next_foot_offset(b, q[2])[1],
            _ => q[2].cos() * b.l,
        }
    }
    fn condition(&self, _c: usize, _b: &Wheel, _q: &[f64], _qd: &[f64]) -> f64 {
        1.0
    }
    fn reset_set<S: Scalar>(&self, _r: usize, _b: &Wheel, q: &[S], out: &mut [S]) {
        out.copy_from_slice(q);
    }
    /// The next foot becomes the stance foot: `(x, y, θ) ↦ (x, y) + offset, θ − 2α`.
    fn reset_map<S: Scalar>(&self, _r: usize, b: &Wheel, q: &[S], out: &mut [S]) {
        let off = Self::next_foot_offset(b, q[2]);
        out[0] = q[0] + off[0];
        out[1] = q[1] + off[1];
        out[2] = q[2] - 2.0 * b.alpha;
    }
    fn reset_map_jacobian<S: Scalar>(&self, _r: usize, b: &Wheel, q: &[S], out: &mut [S]) {
        let (th, next) = (q[2], q[2] - 2.0 * b.alpha);
        let z = S::zero();
        let one = S::cst(1.0);
        let dx = (th.cos() - next.cos()) * b.l;
        let dy = (next.sin() - th.sin()) * b.l;
        out.copy_from_slice(&[one, z, dx, z, one, dy, z, z, one]);
    }
    /// 0: hub, 1: stance foot, 2: next foot.
    fn point<S: Scalar>(&self, i: usize, b: &Wheel, q: &[S], out: &mut [S; 2]) {
        *out = match i {
            0 => Self::hub(b, q),
            1 => [q[0], q[1]],
            _ => {
                let off = Self::next_foot_offset(b, q[2]);
                [q[0] + off[0], q[1] + off[1]]
            }
        };
    }
    fn point_jacobian<S: Scalar>(&self, i: usize, b: &Wheel, q: &[S], out: &mut [S]) {
        let (z, one) = (S::zero(), S::cst(1.0));
        let (th, next) = (q[2], q[2] - 2.0 * b.alpha);
        let (dx, dy) = match i {
            0 => (th.cos() * b.l, -th.sin() * b.l),
            1 => (z, z),
            _ => ((th.cos() - next.cos()) * b.l, (next.sin() - th.sin()) * b.l),
        };
        out.copy_from_slice(&[one, z, dx, z, one, dy]);
    }
    fn point_bias<S: Scalar>(&self, i: usize, b: &Wheel, q: &[S], qd: &[S], out: &mut [S; 2]) {
        let (th, next) = (q[2], q[2] - 2.0 * b.alpha);
        let w2 = qd[2] * qd[2];
        *out = match i {
            0 => [-th.sin() * w2 * b.l, -th.cos() * w2 * b.l],
            1 => [S::zero(), S::zero()],
            _ => [
                (next.sin() - th.sin()) * w2 * b.l,
                (next.cos() - th.cos()) * w2 * b.l,
            ],
        };
    }
    fn scalar<S: Scalar>(&self, _i: usize, b: &Wheel, _q: &[S], _qd: &[S]) -> S {
        S::cst(2.0 * b.alpha)
    }
    fn total_mass(&self, b: &Wheel) -> f64 {
        b.m
    }
    fn gravity(&self, b: &Wheel) -> [f64; 2] {
        [b.g * b.gamma.sin(), -b.g * b.gamma.cos()]
    }
    fn com<S: Scalar>(&self, b: &Wheel, q: &[S], out: &mut [S; 2]) {
        self.point(0, b, q, out)
    }
    fn com_jacobian<S: Scalar>(&self, b: &Wheel, q: &[S], out: &mut [S]) {
        self.point_jacobian(0, b, q, out)
    }
    fn com_bias<S: Scalar>(&self, b: &Wheel, q: &[S], qd: &[S], out: &mut [S; 2]) {
        self.point_bias(0, b, q, qd, out)
    }
}

/// The wheel's state just after a touchdown, rolling forward at `omega`.
pub fn after_touchdown(omega: f64) -> crate::hybrid::HybridState {
    crate::hybrid::HybridState {
        t: 0.0,
        mode: 0,
        legs: LegAssignment::A_STANCE,
        q: vec![0.0, 0.0, -ALPHA],
        qd: vec![0.0, 0.0, omega],
        anchors: vec![],
        step: 0,
    }
}

/// The wheel's parameters ([`M`], [`L`], ...) bound as a [`Wheel`].
pub fn wheel() -> Wheel {
    RimlessWheel.bind(&INFO.default_params(), LegAssignment::A_STANCE)
}

/// The walker with the default parameters.
pub fn walker() -> crate::walker::Walker<RimlessWheel> {
    crate::walker::Walker::with_defaults(RimlessWheel).expect("valid parameters")
}

/// The section point `(θ, θ̇)` with leg A in stance.
pub fn section_point(theta: f64, omega: f64) -> crate::gait::SectionPoint {
    crate::gait::SectionPoint {
        x: vec![theta, omega],
        legs: LegAssignment::A_STANCE,
    }
}

/// Total energy `½ J θ̇² + m g L cos(θ + γ)` (foot at the origin, locked).
pub fn energy(b: &Wheel, theta: f64, omega: f64) -> f64 {
    0.5 * b.j() * omega * omega + b.m * b.g * b.l * (theta + b.gamma).cos()
}

/// Whether `a` and `b` agree to `tol` relative to `1 + |b|`.
pub fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `T = ½ q̇ᵀ M q̇` equals `½ m |ḣ|² + ½ I θ̇²` from the hub velocity.
    #[test]
    fn kinetic_energy_is_that_of_the_hub_and_spin() {
        let b = wheel();
        let (q, qd) = ([0.3, -0.2, 0.4], [0.5, -0.7, 1.3]);
        let hub_v = [
            qd[0] + b.l * q[2].cos() * qd[2],
            qd[1] - b.l * q[2].sin() * qd[2],
        ];
        let expected =
            0.5 * b.m * (hub_v[0].powi(2) + hub_v[1].powi(2)) + 0.5 * b.inertia * qd[2].powi(2);
        let t = RimlessWheel.kinetic_energy(&b, &q, &qd);
        assert!(close(t, expected, 1e-14), "{t} vs {expected}");
    }

    /// Christoffel form: `Ṁ − 2N` is skew-symmetric, with `Ṁ = ∂_θ M θ̇`.
    #[test]
    fn coriolis_matrix_is_in_christoffel_form() {
        let b = wheel();
        let (q, qd) = ([0.1, 0.2, -0.4], [0.3, -1.1, 0.9]);
        let mut n = [0.0; 9];
        RimlessWheel.coriolis_matrix(&b, &q, &qd, &mut n);
        let dm = RimlessWheel::mass_matrix_dtheta(&b, q[2]);
        for i in 0..3 {
            for j in 0..3 {
                let s = dm[3 * i + j] * qd[2] - 2.0 * n[3 * i + j];
                let st = dm[3 * j + i] * qd[2] - 2.0 * n[3 * j + i];
                assert!((s + st).abs() < 1e-14, "({i},{j}): {s} vs {st}");
            }
        }
    }

    /// The point Jacobians and biases are the derivatives of the points (central differences).
    #[test]
    fn point_jacobians_match_differences() {
        let b = wheel();
        let q = [0.2, 0.0, 0.25];
        let h = 1e-6;
        for i in 0..3 {
            let mut jac = [0.0; 6];
            RimlessWheel.point_jacobian(i, &b, &q, &mut jac);
            for c in 0..3 {
                let (mut qp, mut qm) = (q, q);
                qp[c] += h;
                qm[c] -= h;
                let (mut pp, mut pm) = ([0.0; 2], [0.0; 2]);
                RimlessWheel.point(i, &b, &qp, &mut pp);
                RimlessWheel.point(i, &b, &qm, &mut pm);
                for r in 0..2 {
                    let fd = (pp[r] - pm[r]) / (2.0 * h);
                    assert!((jac[3 * r + c] - fd).abs() < 1e-8, "point {i} ({r},{c})");
                }
            }
        }
    }
}

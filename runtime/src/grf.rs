//! Ground reaction forces (thesis appendix A, generalised to walkers with leg masses).
//!
//! The total force of the ground on the walker is the rate of change of its linear momentum
//! minus its weight, `F = M (a_com − g)`. In double support the front foot's force is the
//! multiplier of its rolling constraint (the constraint rows are its contact point's velocity,
//! so λ is a force at that point) and the rear foot carries the rest. At impacts the impulses
//! split the same way: the contact constraint's impulse at the new contact, the rest of the
//! momentum change at the other foot.

use crate::error::DynamicsError;
use crate::hybrid::{EventRecord, Observer, Segment};
use crate::model::{LegAssignment, Model};
use crate::ode::DenseStep;
use crate::walker::{Walker, Work};

/// Forces on the walker from the ground at each *role* (0: the stance/rear foot, 1: the
/// swing/front foot), slope frame, at a full state of `mode`.
pub fn ground_forces<M: Model>(
    walker: &Walker<M>,
    mode: usize,
    legs: LegAssignment,
    w: &mut Work<f64>,
) -> Result<[[f64; 2]; 2], DynamicsError> {
    let info = walker.info;
    let b = walker.bound(legs);
    let n = info.nq();
    for v in w.qdd.iter_mut() {
        *v = 0.0;
    }
    walker.accelerations(mode, legs, w)?;
    let mut j = vec![0.0; 2 * n];
    walker.model.com_jacobian(b, &w.q, &mut j);
    let mut bias = [0.0; 2];
    walker.model.com_bias(b, &w.q, &w.qd, &mut bias);
    let mtot = walker.model.total_mass(b);
    let g = walker.model.gravity(b);
    let mut total = [0.0; 2];
    for r in 0..2 {
        let a: f64 = (0..n).map(|k| j[r * n + k] * w.qdd[k]).sum::<f64>() + bias[r];
        total[r] = mtot * (a - g[r]);
    }
    let md = &info.modes[mode];
    let front = if md.constraints.is_empty() {
        [0.0, 0.0]
    } else {
        [w.lambda[0], w.lambda[1]]
    };
    Ok([[total[0] - front[0], total[1] - front[1]], front])
}

/// Whether the role-1 (front) foot is on the ground in `mode` (it is held by a constraint).
pub fn front_in_contact(info: &crate::model::ModelInfo, mode: usize) -> bool {
    !info.modes[mode].constraints.is_empty()
}

/// A sample of the ground reaction forces, by physical leg (0 = A, 1 = B).
#[derive(Clone, Debug, PartialEq)]
pub struct GrfSample {
    pub t: f64,
    pub step: usize,
    pub force: [[f64; 2]; 2],
    pub contact: [bool; 2],
}

/// An impulsive ground reaction (at an impact), by physical leg.
#[derive(Clone, Debug, PartialEq)]
pub struct GrfImpulse {
    pub t: f64,
    pub leg: usize,
    pub impulse: [f64; 2],
}

/// Collects forces along a trajectory: samples for curves and peaks, and exact quadrature
/// (5-point Gauss–Legendre on each integrator step's dense output) for impulses.
pub struct GrfRecorder<'w, M: Model> {
    walker: &'w Walker<M>,
    work: Work<f64>,
    /// Interior samples per integrator step (plus the step end).
    pub per_step: usize,
    pub samples: Vec<GrfSample>,
    pub impulses: Vec<GrfImpulse>,
    /// ∫ F dt per leg accumulated over the recorded time (continuous part only).
    pub integral: [[f64; 2]; 2],
    /// The same integral per integrator step: (t0, t1, ∫ F dt by leg).
    pub pieces: Vec<(f64, f64, [[f64; 2]; 2])>,
    /// Local maxima of each leg's vertical force, located on the dense output: (t, leg, Fy).
    pub maxima: Vec<(f64, usize, f64)>,
    pub error: Option<DynamicsError>,
    y: Vec<f64>,
}

impl<'w, M: Model> GrfRecorder<'w, M> {
    pub fn new(walker: &'w Walker<M>) -> Self {
        GrfRecorder {
            walker,
            work: Work::new(walker.info),
            per_step: 16,
            samples: Vec::new(),
            impulses: Vec::new(),
            integral: [[0.0; 2]; 2],
            pieces: Vec::new(),
            maxima: Vec::new(),
            error: None,
            y: Vec::new(),
        }
    }

    fn forces_at(
        &mut self,
        seg: &Segment<'_, M>,
        dense: &DenseStep,
        t: f64,
    ) -> Option<([[f64; 2]; 2], [bool; 2])> {
        self.y.resize(dense.dim(), 0.0);
        dense.eval(t, &mut self.y);
        let n = self.walker.nq();
        let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
        seg.full_state(&self.y, &mut q, &mut qd);
        self.work.q.copy_from_slice(&q);
        self.work.qd.copy_from_slice(&qd);
        match ground_forces(self.walker, seg.mode, seg.legs, &mut self.work) {
            Ok(by_role) => {
                let mut f = [[0.0; 2]; 2];
                let mut c = [false; 2];
                for role in 0..2 {
                    let leg = seg.legs.leg_in_role(role);
                    f[leg] = by_role[role];
                    c[leg] = role == 0 || front_in_contact(self.walker.info, seg.mode);
                }
                Some((f, c))
            }
            Err(e) => {
                self.error = Some(e);
                None
            }
        }
    }
}

const GAUSS5: [(f64, f64); 5] = [
    (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
    (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.0, 0.568_888_888_888_888_9),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.906_179_845_938_664, 0.236_926_885_056_189_1),
];

impl<M: Model> Observer<M> for GrfRecorder<'_, M> {
    const SEGMENTS: bool = true;

    fn segment(&mut self, seg: &Segment<'_, M>, dense: &DenseStep) {
        let (t0, t1) = (dense.t0(), dense.t1());
        if t1 <= t0 {
            return;
        }
        let (mid, half) = (0.5 * (t0 + t1), 0.5 * (t1 - t0));
        let mut piece = [[0.0; 2]; 2];
        for (x, wgt) in GAUSS5 {
            if let Some((f, _)) = self.forces_at(seg, dense, mid + half * x) {
                for leg in 0..2 {
                    for c in 0..2 {
                        piece[leg][c] += wgt * half * f[leg][c];
                    }
                }
            }
        }
        for leg in 0..2 {
            for c in 0..2 {
                self.integral[leg][c] += piece[leg][c];
            }
        }
        self.pieces.push((t0, t1, piece));
        let k = self.per_step.max(1);
        let mut local: Vec<(f64, [[f64; 2]; 2], [bool; 2])> = Vec::with_capacity(k + 1);
        for i in 0..=k {
            let t = t0 + (t1 - t0) * i as f64 / k as f64;
            if let Some((force, contact)) = self.forces_at(seg, dense, t) {
                local.push((t, force, contact));
                if !(i == 0 && self.samples.last().is_some_and(|s| s.t >= t)) {
                    self.samples.push(GrfSample {
                        t,
                        step: seg.step,
                        force,
                        contact,
                    });
                }
            }
        }
        // Candidate maxima of each leg's vertical force in this step (including its ends, where
        // a maximum may straddle two steps), each refined on the dense output by golden-section
        // search over the neighbouring sample intervals inside this step.
        let m = local.len();
        for leg in 0..2 {
            for i in 0..m {
                if !local[i].2[leg] {
                    continue;
                }
                let fi = local[i].1[leg][1];
                let left = (i > 0).then(|| local[i - 1].1[leg][1]);
                let right = (i + 1 < m).then(|| local[i + 1].1[leg][1]);
                let is_max = left.is_none_or(|l| fi > l)
                    && right.is_none_or(|r| fi >= r)
                    && (left.is_some() || right.is_some());
                if !is_max {
                    continue;
                }
                let lo0 = local[i.saturating_sub(1)].0;
                let hi0 = local[(i + 1).min(m - 1)].0;
                let (mut lo, mut hi) = (lo0, hi0);
                let phi = 0.5 * (5f64.sqrt() - 1.0);
                let mut x1 = hi - phi * (hi - lo);
                let mut x2 = lo + phi * (hi - lo);
                let f = |t: f64, me: &mut Self| {
                    me.forces_at(seg, dense, t)
                        .map(|(f, _)| f[leg][1])
                        .unwrap_or(f64::NAN)
                };
                let (mut f1, mut f2) = (f(x1, self), f(x2, self));
                for _ in 0..48 {
                    if f1 > f2 {
                        hi = x2;
                        x2 = x1;
                        f2 = f1;
                        x1 = hi - phi * (hi - lo);
                        f1 = f(x1, self);
                    } else {
                        lo = x1;
                        x1 = x2;
                        f1 = f2;
                        x2 = lo + phi * (hi - lo);
                        f2 = f(x2, self);
                    }
                }
                let (tm, fm) = if f1 > f2 { (x1, f1) } else { (x2, f2) };
                self.maxima.push((tm, leg, fm.max(fi)));
            }
        }
    }

    fn event(&mut self, rec: &EventRecord) {
        // Total impulse: the momentum change (positions do not change during an impact).
        let info = self.walker.info;
        let n = info.nq();
        let vcom = |legs: LegAssignment, q: &[f64], qd: &[f64]| -> [f64; 2] {
            let b = self.walker.bound(legs);
            let mut j = vec![0.0; 2 * n];
            self.walker.model.com_jacobian(b, q, &mut j);
            let m = self.walker.model.total_mass(b);
            [
                m * (0..n).map(|k| j[k] * qd[k]).sum::<f64>(),
                m * (0..n).map(|k| j[n + k] * qd[k]).sum::<f64>(),
            ]
        };
        let p0 = vcom(rec.legs, &rec.q_minus, &rec.qd_minus);
        let p1 = vcom(rec.legs_after, &rec.q_plus, &rec.qd_plus);
        let total = [p1[0] - p0[0], p1[1] - p0[1]];
        if total[0].abs() + total[1].abs() < 1e-13 * (p0[0].abs() + p0[1].abs() + 1.0) {
            return;
        }
        let next = rec.next_mode;
        if rec.contact_impulse.len() >= 2 {
            // The contact constraint (the next mode's front foot) takes its impulse, the next
            // mode's stance foot the rest.
            let front = [rec.contact_impulse[0], rec.contact_impulse[1]];
            let legs = rec.legs_after;
            self.impulses.push(GrfImpulse {
                t: rec.t,
                leg: legs.leg_in_role(1),
                impulse: front,
            });
            self.impulses.push(GrfImpulse {
                t: rec.t,
                leg: legs.leg_in_role(0),
                impulse: [total[0] - front[0], total[1] - front[1]],
            });
        } else {
            let _ = next;
            self.impulses.push(GrfImpulse {
                t: rec.t,
                leg: rec.legs_after.leg_in_role(0),
                impulse: total,
            });
        }
    }
}

/// Local maxima of `f` (strict, ignoring plateaus) whose prominence exceeds `min_prominence`;
/// each refined by a parabola through its three samples. Returns (time, value).
pub fn peaks(t: &[f64], f: &[f64], min_prominence: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let n = f.len();
    if n < 3 {
        return out;
    }
    for i in 1..n - 1 {
        if f[i] > f[i - 1] && f[i] >= f[i + 1] {
            // Prominence: height above the higher of the lowest points on either side before a
            // higher sample.
            let mut left_min = f[i];
            for k in (0..i).rev() {
                if f[k] > f[i] {
                    break;
                }
                left_min = left_min.min(f[k]);
            }
            let mut right_min = f[i];
            for &v in &f[i + 1..] {
                if v > f[i] {
                    break;
                }
                right_min = right_min.min(v);
            }
            if f[i] - left_min.max(right_min) < min_prominence {
                continue;
            }
            let (t0, t1, t2) = (t[i - 1], t[i], t[i + 1]);
            let (f0, f1, f2) = (f[i - 1], f[i], f[i + 1]);
            // Parabola through the three points.
            let d = (t0 - t1) * (t0 - t2) * (t1 - t2);
            let a = (t2 * (f1 - f0) + t1 * (f0 - f2) + t0 * (f2 - f1)) / d;
            let b = (t2 * t2 * (f0 - f1) + t1 * t1 * (f2 - f0) + t0 * t0 * (f1 - f2)) / d;
            if a < 0.0 {
                let tp = -b / (2.0 * a);
                if tp > t0 && tp < t2 {
                    let c = f1 - a * t1 * t1 - b * t1;
                    out.push((tp, a * tp * tp + b * tp + c));
                    continue;
                }
            }
            out.push((t1, f1));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_two_peaks_of_an_m_shape() {
        let t: Vec<f64> = (0..=400).map(|i| i as f64 / 400.0).collect();
        // Two humps at 0.25 and 0.75 with a trough between (an M-shaped vertical GRF).
        let hump = |x: f64, c: f64| (-((x - c) / 0.12).powi(2)).exp();
        let f: Vec<f64> = t.iter().map(|&x| hump(x, 0.25) + hump(x, 0.75)).collect();
        let p = peaks(&t, &f, 0.01);
        assert_eq!(p.len(), 2, "{p:?}");
        assert!(p[0].0 < 0.5 && p[1].0 > 0.5);
        // A small ripple below the prominence threshold is not a peak.
        let g: Vec<f64> = t
            .iter()
            .map(|&x| (std::f64::consts::PI * x).sin() + 1e-4 * (80.0 * x).sin())
            .collect();
        assert_eq!(peaks(&t, &g, 0.01).len(), 1);
    }
}

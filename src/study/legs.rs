//! Leg geometry, generic, from the spec's `[gait]` points (for `gaitlab phase` and
//! `gaitlab animate`).
//!
//! The generated metadata has no frames, so every leg is measured from three output points
//! every spec names in its `[gait]` section: the hip and the contact points of the stance and
//! swing feet (`GaitInfo::{hip_point, stance_contact_point, swing_contact_point}` of
//! [`gaitlab_runtime::model::GaitInfo`]). A leg with a roller foot of radius `R` (the per-leg
//! parameter `R`, i.e. `R_A`/`R_B` with the step's leg assignment; 0 when the spec has none) has
//! its foot centre at distance `R` from its contact point along the slope normal (the contact
//! of the stance foot, or the lowest point of the swing foot); its *axis* runs from the foot
//! centre to the hip. Then
//!
//! * **angle** = `atan2(v_x, v_y)` with `v = hip − centre`: the leg axis's angle from the slope
//!   normal, positive when the hip is ahead of (downhill of) the foot. For `pw`, `compass` and
//!   `slpw` (and `slip`) this is exactly `theta1` for the stance leg and `theta1 + theta2` for
//!   the swing (or front) leg, for any foot radius; for `simplest`, whose angles are
//!   counterclockwise (Garcia's convention), it is `−theta` and `−(theta − phi)`.
//! * **angle rate** from the point Jacobians, not by differencing: `v̇ = (J_hip − J_contact) q̇`
//!   (the foot centre moves as its contact point: they differ by a constant offset) and
//!   `φ̇ = (v_y v̇_x − v_x v̇_y) / |v|²` — exact along the dense output and at both sides of an
//!   event (so the jumps of the rates at impacts are exact too).
//! * **length** = `|v| + R`: hip to the lowest point of the foot along the leg's axis, the
//!   spec's leg length (`L + r1` for `slpw`, `L0 + r1` for `slip`, constant `L` for `pw`).
//!
//! A leg is *in stance* (`stance = true`) when its foot is on the ground: the stance-role leg
//! always, the other leg in the double-support mode (the mode the gait's touchdown guard leads
//! to, for specs with a separate lift-off). The swing-role leg is only drawn in a mode where it
//! is modelled: when some free coordinate of the mode moves its foot but not the hip (`theta2`
//! for `pw`, `slpw`, `compass`, `phi` for `simplest`). SLIP's single support locks the swing
//! leg, so only stance portions appear for it, the front leg from its touchdown on.
//!

use gaitlab_runtime::model::{GuardAction, Model};
use gaitlab_runtime::walker::Walker;

use super::trace::Sample;
use crate::app::AppError;

/// The output points and foot radii needed to measure the legs of a walker.
pub(crate) struct Geometry {
    hip: usize,
    /// Contact points by role (0 = stance, 1 = swing).
    contact: [usize; 2],
    /// Leg mass points by role (`leg_1_mass`, `leg_2_mass`), where the spec declares them.
    mass: [Option<usize>; 2],
    /// Foot radius by physical leg (the per-leg parameter `R`; 0 without one).
    radius: [f64; 2],
    /// The mode in which both feet are on the ground, if the gait has one.
    double_support: Option<usize>,
    pub names: [&'static str; 2],
}

impl Geometry {
    pub fn new<M: Model>(w: &Walker<M>) -> Result<Geometry, AppError> {
        let info = w.info;
        let g = info.gait.ok_or(AppError::NoGaitSpec(info.name))?;
        let names = info.leg_names();
        let has_r = info.legs.is_some_and(|l| l.per_leg.contains(&"R"));
        let radius = [0, 1].map(|leg| {
            if !has_r {
                return 0.0;
            }
            info.param_index(&format!("R_{}", names[leg]))
                .map(|i| w.params[i])
                .unwrap_or(0.0)
        });
        let double_support =
            g.liftoff.and_then(
                |_| match info.modes[g.touchdown.0].guards[g.touchdown.1].action {
                    GuardAction::Transition { next, .. } => Some(next),
                    GuardAction::Fail { .. } => None,
                },
            );
        Ok(Geometry {
            hip: g.hip_point,
            contact: [g.stance_contact_point, g.swing_contact_point],
            mass: [
                info.point_index("leg_1_mass"),
                info.point_index("leg_2_mass"),
            ],
            radius,
            double_support,
            names,
        })
    }
}

/// The state of one physical leg at one sample (slope frame).
#[derive(Clone, Debug)]
pub(crate) struct LegState {
    /// The foot is on the ground.
    pub on_ground: bool,
    pub angle: f64,
    pub rate: f64,
    pub length: f64,
    pub contact: (f64, f64),
    pub centre: (f64, f64),
    /// End of the leg along its axis (the lowest point of the foot when the leg is vertical).
    pub foot_end: (f64, f64),
    pub radius: f64,
    pub mass: Option<(f64, f64)>,
}

fn point<M: Model>(w: &Walker<M>, b: &M::Bound, i: usize, q: &[f64]) -> (f64, f64) {
    let mut p = [0.0; 2];
    w.model.point(i, b, q, &mut p);
    (p[0], p[1])
}

/// Velocity of point `i` (from its Jacobian) and the Jacobian itself (row-major 2 × nq).
fn point_velocity<M: Model>(
    w: &Walker<M>,
    b: &M::Bound,
    i: usize,
    q: &[f64],
    qd: &[f64],
) -> ((f64, f64), Vec<f64>) {
    let n = q.len();
    let mut j = vec![0.0; 2 * n];
    w.model.point_jacobian(i, b, q, &mut j);
    let vx: f64 = (0..n).map(|c| j[c] * qd[c]).sum();
    let vy: f64 = (0..n).map(|c| j[n + c] * qd[c]).sum();
    ((vx, vy), j)
}

/// The hip position at a sample.
pub(crate) fn hip_at<M: Model>(w: &Walker<M>, g: &Geometry, s: &Sample) -> (f64, f64) {
    point(w, w.bound(s.legs), g.hip, &s.q)
}

/// The state of physical leg `leg` at sample `s`, or `None` where the mode does not model it
/// (see the module documentation).
pub(crate) fn leg_state<M: Model>(
    w: &Walker<M>,
    g: &Geometry,
    s: &Sample,
    leg: usize,
) -> Option<LegState> {
    let role = if s.legs.stance_leg() == leg { 0 } else { 1 };
    let b = w.bound(s.legs);
    let n = s.q.len();
    let (vh, jh) = point_velocity(w, b, g.hip, &s.q, &s.qd);
    let (vc, jc) = point_velocity(w, b, g.contact[role], &s.q, &s.qd);
    if role == 1 {
        let col = |j: &[f64], c: usize| j[c].hypot(j[n + c]);
        let modelled = w.info.modes[s.mode]
            .free
            .iter()
            .any(|&c| col(&jh, c) < 1e-12 && col(&jc, c) > 1e-9);
        if !modelled {
            return None;
        }
    }
    let hip = point(w, b, g.hip, &s.q);
    let contact = point(w, b, g.contact[role], &s.q);
    let r = g.radius[leg];
    let centre = (contact.0, contact.1 + r);
    let v = (hip.0 - centre.0, hip.1 - centre.1);
    let vd = (vh.0 - vc.0, vh.1 - vc.1);
    let d2 = v.0 * v.0 + v.1 * v.1;
    let d = d2.sqrt();
    let angle = v.0.atan2(v.1);
    let rate = (v.1 * vd.0 - v.0 * vd.1) / d2;
    let foot_end = if d > 0.0 {
        (centre.0 - r * v.0 / d, centre.1 - r * v.1 / d)
    } else {
        contact
    };
    Some(LegState {
        on_ground: role == 0 || Some(s.mode) == g.double_support,
        angle,
        rate,
        length: d + r,
        contact,
        centre,
        foot_end,
        radius: r,
        mass: g.mass[role].map(|i| point(w, b, i, &s.q)),
    })
}

//! `gaitlab phase`: the phase portrait of the periodic gait (thesis figs 3-7, 3-8, 5-5).
//!
//! For each physical leg, its absolute angle against its angular velocity over one (or more)
//! periods, from a touchdown of leg A; spring-legged walkers get a second panel with each leg's
//! length against time.
//!
//! # Leg geometry (generic, from the spec's `[gait]` points)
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
//! # Window and figure
//!
//! A *period* here is the gait's stride: its period in steps, doubled when odd, so that both
//! legs go through a stance phase (as `gaitlab grf`). The window starts just after the
//! touchdown of leg A and lasts `periods` strides (to just before the touchdown of leg A that
//! ends it). Colours by leg (thesis convention: leg A blue, leg B red); solid while the leg is
//! in stance, dotted while it swings. (Thesis fig 3-7 colours by role instead; colouring by
//! leg shows gaits with asymmetric legs apart. For a gait symmetric in the legs the curves of
//! A and B coincide, and leg B's red is drawn over leg A's blue.) Lines are never joined
//! across an event (touchdown, heel strike, lift-off): the jumps of the rates at impacts show
//! as gaps, and the states just before and after each event are marked by black dots.

use std::io::Write;

use gaitlab_runtime::hybrid::{EventRecord, Observer, Segment};
use gaitlab_runtime::model::{GuardAction, LegAssignment, Model};
use gaitlab_runtime::ode::DenseStep;
use gaitlab_runtime::walker::Walker;
use serde::{Deserialize, Serialize};

use super::{Manifest, Run, StudyCtx, create_dir, write_manifest};
use crate::app::{self, AppError, WalkOptions};
use crate::models::{self, ModelVisitor};

/// Settings of `gaitlab phase` (recorded in its manifest).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct PhaseSettings {
    /// Parameter overrides `NAME=VALUE`.
    pub sets: Vec<String>,
    /// Integration tolerance (relative and absolute).
    pub tol: f64,
    /// Figure file name inside the output directory (`.svg` or `.png`).
    pub figure: String,
    /// Periods (strides) to draw, from a touchdown of leg A.
    pub periods: usize,
}

impl Default for PhaseSettings {
    fn default() -> Self {
        PhaseSettings {
            sets: vec![],
            tol: 1e-10,
            figure: "phase.svg".into(),
            periods: 1,
        }
    }
}

/// Samples per step of the phase portrait's uniform time grid.
const SAMPLES_PER_STEP: f64 = 500.0;

// ---------------------------------------------------------------------------------------------
// Sampling and leg geometry, shared with `gaitlab animate`.

/// One sampled full state of the trajectory.
#[derive(Clone, Debug)]
pub(crate) struct Sample {
    pub t: f64,
    pub mode: usize,
    pub legs: LegAssignment,
    /// Simulator step index (incremented at each section event).
    pub step: usize,
    /// Index of the stretch between events the sample belongs to.
    pub piece: usize,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
}

/// An event between two pieces.
#[derive(Clone, Debug)]
pub(crate) struct Boundary {
    pub t: f64,
    pub mode: usize,
    pub guard: usize,
    /// Leg assignment before the event.
    pub legs: LegAssignment,
    /// The piece that starts at this event.
    pub piece: usize,
}

/// An observer sampling the dense output on a uniform time grid `0, dt, 2 dt, ...` into full
/// states (like `Sampler` of `gaitlab simulate`); with `endpoints`, also the states just
/// before and just after each event.
pub(crate) struct Tracer {
    dt: f64,
    k: u64,
    endpoints: bool,
    section: (usize, usize),
    piece: usize,
    y: Vec<f64>,
    pub samples: Vec<Sample>,
    pub boundaries: Vec<Boundary>,
}

impl Tracer {
    pub fn new(dt: f64, endpoints: bool, section: (usize, usize)) -> Self {
        Tracer {
            dt,
            k: 0,
            endpoints,
            section,
            piece: 0,
            y: vec![],
            samples: vec![],
            boundaries: vec![],
        }
    }
}

impl<M: Model> Observer<M> for Tracer {
    const SEGMENTS: bool = true;
    fn segment(&mut self, seg: &Segment<'_, M>, dense: &DenseStep) {
        let n = seg.walker.nq();
        self.y.resize(dense.dim(), 0.0);
        loop {
            // Grid times as k * dt (no accumulated rounding).
            let next = self.k as f64 * self.dt;
            if next > dense.t1() + 1e-12 {
                break;
            }
            let t = next.max(dense.t0());
            dense.eval(t, &mut self.y);
            let (mut q, mut qd) = (vec![0.0; n], vec![0.0; n]);
            seg.full_state(&self.y, &mut q, &mut qd);
            self.samples.push(Sample {
                t: next,
                mode: seg.mode,
                legs: seg.legs,
                step: seg.step,
                piece: self.piece,
                q,
                qd,
            });
            self.k += 1;
        }
    }
    fn event(&mut self, rec: &EventRecord) {
        if self.endpoints {
            self.samples.push(Sample {
                t: rec.t,
                mode: rec.mode,
                legs: rec.legs,
                step: rec.step,
                piece: self.piece,
                q: rec.q_minus.clone(),
                qd: rec.qd_minus.clone(),
            });
        }
        self.piece += 1;
        let step = rec.step + usize::from((rec.mode, rec.guard) == self.section);
        if self.endpoints {
            self.samples.push(Sample {
                t: rec.t,
                mode: rec.next_mode,
                legs: rec.legs_after,
                step,
                piece: self.piece,
                q: rec.q_plus.clone(),
                qd: rec.qd_plus.clone(),
            });
        }
        self.boundaries.push(Boundary {
            t: rec.t,
            mode: rec.mode,
            guard: rec.guard,
            legs: rec.legs,
            piece: self.piece,
        });
    }
}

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
        let g = info
            .gait
            .ok_or_else(|| AppError::Spec(format!("`{}` has no [gait] section", info.name)))?;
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

/// Steps of one stride: the period, doubled when odd (both legs then take a stance phase).
pub(crate) fn stride(period: usize) -> usize {
    if period % 2 == 1 { 2 * period } else { period }
}

pub(crate) fn walk_options(tol: f64) -> Result<WalkOptions, AppError> {
    if !(tol.is_finite() && tol > 0.0) {
        return Err(AppError::Spec(format!("--tol must be positive, got {tol}")));
    }
    let mut o = WalkOptions::default();
    o.sim.ode.rtol = tol;
    o.sim.ode.atol = tol;
    Ok(o)
}

// ---------------------------------------------------------------------------------------------
// The phase study.

/// One row of `phase.csv` (with the piece it belongs to, for the figure).
#[derive(Clone, Debug)]
struct Row {
    t: f64,
    leg: usize,
    stance: bool,
    angle: f64,
    rate: f64,
    length: f64,
    step: usize,
    piece: usize,
}

struct Phase<'a> {
    s: &'a PhaseSettings,
    ctx: &'a StudyCtx,
    out: &'a mut dyn Write,
}

impl ModelVisitor for Phase<'_> {
    type Output = Result<(), AppError>;
    fn visit<M: Model>(self, m: M) -> Result<(), AppError> {
        let run = Run::start();
        let s = self.s;
        let info = m.info();
        if s.periods == 0 {
            return Err(AppError::Spec("--periods must be at least 1".into()));
        }
        if self.ctx.shard.is_some_and(|sh| sh.n > 1) {
            return Err(AppError::Spec(
                "`phase` is a single task: --shard does not apply".into(),
            ));
        }
        let params = app::parameters(info, &s.sets)?;
        let walker = Walker::new(m, params.clone())?;
        let opts = walk_options(s.tol)?;
        let gait = app::find_gait(&walker, &opts)?;
        let g = info.gait.unwrap();
        let geo = Geometry::new(&walker)?;
        let stride = stride(gait.period);
        let mean_step =
            gait.steps.iter().map(|c| c.step_time).sum::<f64>() / gait.steps.len().max(1) as f64;
        let dt = if mean_step.is_finite() && mean_step > 0.0 {
            mean_step / SAMPLES_PER_STEP
        } else {
            1e-3
        };
        // Two extra steps reach the first touchdown of leg A wherever the section lies.
        let n_steps = s.periods * stride + 2;
        let mut tracer = Tracer::new(dt, true, g.section);
        gaitlab_runtime::gait::simulate_steps_observed(
            &walker,
            &gait.fixed_point.point,
            n_steps,
            &opts.sim,
            &mut tracer,
        )
        .map_err(|e| AppError::Gait(e.into()))?;
        let touchdowns: Vec<&Boundary> = tracer
            .boundaries
            .iter()
            .filter(|b| (b.mode, b.guard) == g.touchdown)
            .collect();
        let first = touchdowns
            .iter()
            .position(|b| b.legs.leg_in_role(1) == 0)
            .ok_or_else(|| AppError::Spec("leg A never touched down".into()))?;
        let start = touchdowns[first];
        let end = touchdowns
            .get(first + s.periods * stride)
            .ok_or_else(|| AppError::Spec("the simulation ended before the window".into()))?;
        let (t0, p0, p1) = (start.t, start.piece, end.piece);
        let kept: Vec<&Sample> = tracer
            .samples
            .iter()
            .filter(|x| x.piece >= p0 && x.piece < p1)
            .collect();
        let step0 = kept.first().map(|x| x.step).unwrap_or(0);
        let mut rows = Vec::new();
        for x in &kept {
            for leg in 0..2 {
                if let Some(l) = leg_state(&walker, &geo, x, leg) {
                    rows.push(Row {
                        t: x.t - t0,
                        leg,
                        stance: l.on_ground,
                        angle: l.angle,
                        rate: l.rate,
                        length: l.length,
                        step: x.step - step0 + 1,
                        piece: x.piece,
                    });
                }
            }
        }
        create_dir(&self.ctx.out)?;
        let mut csv = String::from("time,leg,stance,angle,angle_rate,length,step\n");
        for r in &rows {
            csv.push_str(&format!(
                "{:.12e},{},{},{:.12e},{:.12e},{:.12e},{}\n",
                r.t, geo.names[r.leg], r.stance, r.angle, r.rate, r.length, r.step
            ));
        }
        let csv_path = self.ctx.out.join("phase.csv");
        std::fs::write(&csv_path, &csv)
            .map_err(|e| AppError::Io(format!("cannot write {}: {e}", csv_path.display())))?;
        let title = format!(
            "{}: phase portrait, {} period{} ({} steps)",
            info.name,
            s.periods,
            if s.periods == 1 { "" } else { "s" },
            s.periods * stride,
        );
        figure(&rows, &geo, &title, &self.ctx.out.join(&s.figure))?;
        let manifest = Manifest {
            threads: 1,
            seconds: run.seconds(),
            outputs: vec!["phase.csv".into(), s.figure.clone()],
            ..Manifest::new("phase", info, &params, s, self.ctx.seed, None, 0..1, 1)?
        };
        write_manifest(&self.ctx.out, &manifest)?;
        let _ = writeln!(
            self.out,
            "phase portrait of {} ({} gait, period {}): {} samples over {:.4} s -> {}",
            info.name,
            if gait.stable { "stable" } else { "UNSTABLE" },
            gait.period,
            rows.len(),
            end.t - t0,
            self.ctx.out.display()
        );
        Ok(())
    }
}

/// The points of one (leg, stance) series: pieces separated by NaN, so that lines are never
/// joined across an event nor across the other phase of the leg.
fn series_points(
    rows: &[Row],
    leg: usize,
    stance: bool,
    f: impl Fn(&Row) -> (f64, f64),
) -> Vec<(f64, f64)> {
    let mut pts = Vec::new();
    let mut last: Option<usize> = None;
    for r in rows.iter().filter(|r| r.leg == leg) {
        if r.stance != stance {
            last = None;
            continue;
        }
        if last != Some(r.piece) && !pts.is_empty() {
            pts.push((f64::NAN, f64::NAN));
        }
        pts.push(f(r));
        last = Some(r.piece);
    }
    pts
}

fn figure(
    rows: &[Row],
    geo: &Geometry,
    title: &str,
    path: &std::path::Path,
) -> Result<(), AppError> {
    use gaitlab_plot::{Color, Panel, Series, Style};
    let colors = [Color::Blue, Color::Red];
    let mut phase = Panel::new(
        "leg angle against its rate",
        "leg angle from the slope normal [rad]",
        "angular velocity [rad/s]",
    );
    let mut length = Panel::new("leg length", "time [s]", "leg length [m]");
    for (leg, &color) in colors.iter().enumerate() {
        for (stance, style, what) in [
            (true, Style::Solid, "stance"),
            (false, Style::Dotted, "swing"),
        ] {
            let pts = series_points(rows, leg, stance, |r| (r.angle, r.rate));
            if pts.is_empty() {
                continue;
            }
            let label = format!("leg {} {what}", geo.names[leg]);
            phase = phase.with_series(Series::new(label.clone(), color, style, pts));
            let pts = series_points(rows, leg, stance, |r| (r.t, r.length));
            length = length.with_series(Series::new(label, color, style, pts));
        }
    }
    // The states just before and after each event, where consecutive rows of a leg change
    // piece: the jumps of the rates at impacts.
    let mut marks = Vec::new();
    for leg in 0..2 {
        let legs: Vec<&Row> = rows.iter().filter(|r| r.leg == leg).collect();
        for w in legs.windows(2) {
            if w[0].piece != w[1].piece && (w[1].t - w[0].t).abs() < 1e-12 {
                marks.push((w[0].angle, w[0].rate));
                marks.push((w[1].angle, w[1].rate));
            }
        }
    }
    if !marks.is_empty() {
        phase = phase.with_series(Series::new(
            "before and after events",
            Color::Black,
            Style::Points,
            marks,
        ));
    }
    let mut panels = vec![phase];
    let (lo, hi) = rows
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| {
            (a.min(r.length), b.max(r.length))
        });
    if hi - lo > 1e-9 * hi.abs().max(1.0) {
        panels.push(length);
    }
    let cols = panels.len();
    gaitlab_plot::figure(path, title, &panels, cols).map_err(|e| AppError::Io(e.to_string()))
}

/// `gaitlab phase`: writes `phase.csv`, the figure and `manifest.json` into `ctx.out`.
///
/// `phase.csv` has one row per sample and modelled leg: `time` (from the touchdown of leg A
/// that starts the window), `leg` (its name), `stance` (the foot is on the ground), `angle`
/// [rad], `angle_rate` [rad/s], `length` [m] (see the module documentation) and `step`
/// (1-based within the window; steps end at the gait's section event). Samples lie on a uniform
/// grid of 500 per mean step time, plus the states just before and just after every event
/// (two rows at the same time: the rates jump at impacts).
pub fn phase(
    name: &str,
    s: &PhaseSettings,
    ctx: &StudyCtx,
    out: &mut dyn Write,
) -> Result<(), AppError> {
    models::visit(name, Phase { s, ctx, out }).expect("resolved model")
}

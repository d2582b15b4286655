//! Sampling a gait's trajectory into full states on a uniform time grid, with the events
//! between its pieces (for `gaitlab phase` and `gaitlab animate`), and the options those runs
//! share.

use gaitlab_runtime::hybrid::{EventRecord, Observer, Segment};
use gaitlab_runtime::model::{LegAssignment, Model};
use gaitlab_runtime::ode::DenseStep;

use crate::app::{AppError, WalkOptions};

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

/// Steps of one stride: the period, doubled when odd (both legs then take a stance phase).
pub(crate) fn stride(period: usize) -> usize {
    if period % 2 == 1 { 2 * period } else { period }
}

pub(crate) fn walk_options(tol: f64) -> Result<WalkOptions, AppError> {
    Ok(WalkOptions::default().with_tol(crate::validate::tolerance(tol)?))
}

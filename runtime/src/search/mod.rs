//! Finding the periodic gaits of a walker: every gait the search can reach, classified, the
//! stable one with the largest margin first.
//!
//! A gait is a fixed point x* of the k-step map P^k on the Poincaré section (leg A in stance
//! at the section, [`crate::gait`]). Where several gaits coexist (e.g. the long- and
//! short-period gaits of Garcia et al. 1998), Newton from one guess reaches one of them,
//! depending on the guess. [`Strategy::All`] therefore collects fixed points from several
//! sources, in a fixed order (so that the result is deterministic for a given seed):
//!
//! 1. Newton on the one-step map (two-step for unequal legs) from the start (the spec's guess
//!    or a state given with `--from`);
//! 2. a run of up to `settle_steps` steps from the start: the attracting gait it settles into,
//!    refined by Newton on the detected period ([`settle`]);
//! 3. continuation from the spec's default parameters to the requested ones ([`homotopy`]):
//!    every gait found at the defaults (sources 1, 2 and 5 there) followed along the straight
//!    line between the two parameter sets, around folds and onto period-doubled branches
//!    ([`crate::continuation`]);
//! 4. multi-start Newton from `starts` seeded perturbations of the start, each retried with
//!    the known gaits deflated when it converges to a known one;
//! 5. deflated Newton from the start (Farrell, Birkisson & Funke 2015): Newton on
//!    M(x)(P^k(x) − x) with M(x) = Π_i (1/‖x − x_i‖² + 1) over the orbit points found so far,
//!    which cannot converge to them, repeated while it finds new gaits;
//! 6. from each unstable gait: the period-doubled orbit along the eigenvector of a multiplier
//!    below −1, and runs from next to it along its leading eigenvector (where the walker goes
//!    when it leaves the unstable gait).
//!
//! Each fixed point is reduced to its minimal period and kept once per orbit (any phase or leg
//! labelling, [`orbit::on_orbit`]). The gaits are ordered stable first, each group by the
//! largest Floquet multiplier modulus (smallest first: the largest margin to instability).

mod homotopy;
pub mod orbit;
pub mod progress;
mod settle;
mod start;

use std::fmt::Display;

use nalgebra::DVector;

use crate::continuation::{doubled_branch, eigenvector};
use crate::error::GaitError;
use crate::gait::{
    FixedPoint, NewtonOptions, SectionPoint, find_fixed_point, find_fixed_point_deflated, floquet,
    legs_symmetric, random_search, target_energy, with_energy,
};
use crate::hybrid::SimOptions;
use crate::model::Model;
use crate::walker::Walker;

pub use settle::{Settled, settle};
pub use start::{guess_point, override_state};

/// Default number of steps of a settle run. A gait whose largest multiplier has modulus 0.97
/// needs about ln(1e-6)/ln(0.97) ≈ 450 steps to settle to 1e-6 from a perturbation of order 1.
pub const DEFAULT_SETTLE_STEPS: usize = 1000;
/// Default number of section points compared to detect the period at the end of a run.
pub const DEFAULT_REPEAT_WINDOW: usize = 32;
/// Default number of seeded starts of multi-start Newton.
pub const DEFAULT_STARTS: usize = 8;
/// Newton iterations allowed from a seeded start (and in deflated Newton).
const MULTISTART_ITERATIONS: usize = 15;
/// A seeded start whose residual has not fallen tenfold after this many iterations is
/// abandoned.
const MULTISTART_PATIENCE: usize = 5;
/// At most this many gaits are kept (the search stops adding beyond it).
pub const MAX_GAITS: usize = 16;

/// How the gaits are sought.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Strategy {
    /// Every source of the module documentation; the stable gait with the largest margin first.
    All,
    /// Newton from the guess; if that fails or is unstable, a run from the guess (or from next
    /// to the unstable gait) and Newton on the period it settles into; then continuation from
    /// the default parameters. One gait.
    Guess,
    /// The thesis's random initial conditions (section 3.1.4): up to `attempts` runs of `steps`
    /// steps from seeded perturbations of the guess. One gait.
    Random { attempts: usize, steps: usize },
}

/// Settings of the gait search.
#[derive(Clone, Debug)]
pub struct SearchSettings {
    pub strategy: Strategy,
    /// Steps of a settle run.
    pub settle_steps: usize,
    /// Section points compared to detect the period at the end of a run (the period is at most
    /// this window).
    pub repeat_window: usize,
    /// Seeded starts of multi-start Newton ([`Strategy::All`]).
    pub starts: usize,
    /// Seed of every random choice (multi-start, random search).
    pub seed: u64,
}

impl Default for SearchSettings {
    fn default() -> Self {
        SearchSettings {
            strategy: Strategy::All,
            settle_steps: DEFAULT_SETTLE_STEPS,
            repeat_window: DEFAULT_REPEAT_WINDOW,
            starts: DEFAULT_STARTS,
            seed: 1,
        }
    }
}

/// Where the search starts: a section point and how to name it in reports.
#[derive(Clone, Debug)]
pub struct Start {
    pub point: SectionPoint,
    /// E.g. "the spec's guess" or "the given state".
    pub label: String,
    /// Whether the point came from the spec's guess (then the search at the default parameters
    /// starts from the spec's guess there too).
    pub from_spec: bool,
}

/// A periodic gait found by the search.
#[derive(Clone, Debug)]
pub struct FoundGait {
    /// Fixed point of the `period`-step map.
    pub fixed_point: FixedPoint,
    /// Minimal period (steps).
    pub period: usize,
    /// Floquet multipliers, by decreasing modulus.
    pub multipliers: Vec<(f64, f64)>,
    pub stable: bool,
    /// How it was found.
    pub found_by: String,
}

impl FoundGait {
    /// Largest Floquet multiplier modulus (below 1: stable; smaller: a larger margin).
    pub fn largest_multiplier(&self) -> f64 {
        max_modulus(&self.multipliers)
    }
}

/// Largest modulus of a list of multipliers.
pub fn max_modulus(m: &[(f64, f64)]) -> f64 {
    m.iter().map(|(a, b)| a.hypot(*b)).fold(0.0, f64::max)
}

/// The gaits found, best first, and why the sources that found nothing failed.
#[derive(Clone, Debug, Default)]
pub struct Gaits {
    pub gaits: Vec<FoundGait>,
    pub failures: Vec<String>,
}

/// Finds the periodic gaits of `walker` from `start` ([`Strategy`], module documentation).
/// Errs with [`GaitError::NotFound`] (every source's reason) when no gait is found.
pub fn find_gaits<M: Model>(
    walker: &Walker<M>,
    start: &Start,
    settings: &SearchSettings,
    sim: &SimOptions,
) -> Result<Gaits, GaitError> {
    let mut cat = Catalogue::new(walker, sim);
    match settings.strategy {
        Strategy::All => search_all(&mut cat, start, settings),
        Strategy::Guess => search_guess(&mut cat, start, settings),
        Strategy::Random { attempts, steps } => {
            match random_search(walker, &start.point, settings.seed, attempts, steps, sim) {
                Ok((fp, n)) => {
                    let by = format!(
                        "random search (attempt {n}, seed {}) and Newton on the {}-step map",
                        settings.seed, fp.steps
                    );
                    cat.add(fp, by);
                }
                Err(e) => cat.fail("random search", e),
            }
        }
    }
    cat.finish()
}

/// The fixed points found so far, one per orbit.
struct Catalogue<'w, M: Model> {
    walker: &'w Walker<M>,
    sim: &'w SimOptions,
    symmetric: bool,
    gaits: Vec<FoundGait>,
    /// The section points of each gait's orbit (same order as `gaits`).
    orbits: Vec<Vec<SectionPoint>>,
    /// The section points of the periodic orbits rejected because they do not walk
    /// ([`progress::check_progress`]): known, so that they are not found and checked again.
    rejected: Vec<Vec<SectionPoint>>,
    failures: Vec<String>,
}

impl<'w, M: Model> Catalogue<'w, M> {
    fn new(walker: &'w Walker<M>, sim: &'w SimOptions) -> Self {
        Catalogue {
            walker,
            sim,
            symmetric: legs_symmetric(walker),
            gaits: Vec::new(),
            orbits: Vec::new(),
            rejected: Vec::new(),
            failures: Vec::new(),
        }
    }

    /// The map whose fixed points are sought first: one step, two for unequal legs.
    fn k0(&self) -> usize {
        if self.symmetric { 1 } else { 2 }
    }

    fn is_full(&self) -> bool {
        self.gaits.len() >= MAX_GAITS
    }

    /// Whether the point lies on a known orbit (a gait or a rejected orbit).
    fn is_known(&self, p: &SectionPoint) -> bool {
        self.orbits
            .iter()
            .chain(&self.rejected)
            .any(|o| orbit::on_orbit(o, p, self.symmetric))
    }

    /// Every orbit point found so far, gaits and rejected orbits (for deflation).
    fn known_points(&self) -> Vec<SectionPoint> {
        self.orbits
            .iter()
            .chain(&self.rejected)
            .flatten()
            .cloned()
            .collect()
    }

    /// Adds a fixed point (reduced to its minimal period) unless its orbit is known. Returns
    /// whether it was new.
    fn add(&mut self, fp: FixedPoint, found_by: String) -> bool {
        if self.is_full() || self.is_known(&fp.point) {
            return false;
        }
        let period = orbit::minimal_period(self.walker, &fp, self.sim);
        let fp = if period != fp.steps {
            find_fixed_point(
                self.walker,
                &fp.point,
                period,
                self.sim,
                &NewtonOptions::default(),
            )
            .unwrap_or(fp)
        } else {
            fp
        };
        if self.is_known(&fp.point) {
            return false;
        }
        let orbit = orbit::orbit_points(self.walker, &fp.point, fp.steps, self.sim);
        if let Err(short) = progress::check_progress(self.walker, &fp, self.sim) {
            self.fail(&found_by, short);
            self.rejected.push(orbit);
            return false;
        }
        let multipliers = floquet(self.walker, &fp);
        let stable = max_modulus(&multipliers) < 1.0;
        self.orbits.push(orbit);
        self.gaits.push(FoundGait {
            period: fp.steps,
            fixed_point: fp,
            multipliers,
            stable,
            found_by,
        });
        true
    }

    fn fail(&mut self, what: &str, e: impl Display) {
        self.failures.push(format!("{what}: {e}"));
    }

    /// Newton on the k-step map from `p`; adds what it finds.
    fn newton(&mut self, p: &SectionPoint, k: usize, what: &str) -> Option<FixedPoint> {
        match find_fixed_point(self.walker, p, k, self.sim, &NewtonOptions::default()) {
            Ok(fp) => {
                self.add(
                    fp.clone(),
                    format!("Newton on the {k}-step map from {what}"),
                );
                Some(fp)
            }
            Err(e) => {
                self.fail(&format!("Newton from {what}"), e.reason());
                None
            }
        }
    }

    /// Newton from `p`, then a settle run from it unless Newton found a stable gait there (the
    /// run would almost always settle into it).
    fn newton_then_settle(&mut self, p: &SectionPoint, what: &str, settings: &SearchSettings) {
        let newton = self.newton(p, self.k0(), what);
        if !newton.is_some_and(|fp| max_modulus(&floquet(self.walker, &fp)) < 1.0) {
            self.settle(p, what, settings);
        }
    }

    /// Deflated Newton from `p` while it finds new gaits (at most `rounds`).
    fn deflate_from(&mut self, p: &SectionPoint, k: usize, what: &str, rounds: usize) {
        for _ in 0..rounds {
            if self.gaits.is_empty() || self.is_full() {
                return;
            }
            let known = self.known_points();
            let nopts = NewtonOptions {
                max_iter: MULTISTART_ITERATIONS,
                patience: MULTISTART_PATIENCE,
                ..NewtonOptions::default()
            };
            let r = find_fixed_point_deflated(self.walker, p, k, self.sim, &nopts, &known);
            match r {
                Ok(fp) => {
                    let by = format!("deflated Newton on the {k}-step map from {what}");
                    if !self.add(fp, by) {
                        return;
                    }
                }
                Err(_) => return,
            }
        }
    }

    /// A settle run from `p`; adds the gait it settles into.
    fn settle(&mut self, p: &SectionPoint, what: &str, settings: &SearchSettings) {
        let stable: Vec<SectionPoint> = self
            .gaits
            .iter()
            .zip(&self.orbits)
            .filter(|(g, _)| g.stable)
            .flat_map(|(_, o)| o.iter().cloned())
            .collect();
        match settle(
            self.walker,
            p,
            settings.settle_steps,
            settings.repeat_window,
            &stable,
            self.sim,
        ) {
            Ok(Settled::Known) => {}
            Ok(Settled::New(fp, n)) => {
                let by = format!(
                    "a {n}-step run from {what}, then Newton on the {}-step map",
                    fp.steps
                );
                self.add(fp, by);
            }
            Err(e) => self.fail(
                &format!("a {}-step run from {what}", settings.settle_steps),
                e,
            ),
        }
    }

    /// The gaits, best first.
    fn finish(self) -> Result<Gaits, GaitError> {
        let mut gaits = self.gaits;
        if gaits.is_empty() {
            return Err(GaitError::NotFound {
                reasons: self.failures,
            });
        }
        // Stable first, then by the largest multiplier (stable sort: ties keep the order found).
        gaits.sort_by(|a, b| {
            b.stable
                .cmp(&a.stable)
                .then(a.largest_multiplier().total_cmp(&b.largest_multiplier()))
        });
        Ok(Gaits {
            gaits,
            failures: self.failures,
        })
    }
}

/// A seeded perturbation of a section point: each component moves by up to `scale` ×
/// (|x| + 0.05), uniformly; the energy is restored for conservative walkers.
fn perturbed<M: Model>(
    walker: &Walker<M>,
    p: &SectionPoint,
    rng: &mut rand_chacha::ChaCha8Rng,
    scale: f64,
) -> Option<SectionPoint> {
    use rand::Rng;
    let mut q = p.clone();
    for v in q.x.iter_mut() {
        let s = scale * (v.abs() + 0.05);
        *v += rng.random_range(-s..=s);
    }
    match target_energy(walker) {
        Some(e) => with_energy(walker, &q, e).ok(),
        None => Some(q),
    }
}

/// [`Strategy::All`].
fn search_all<M: Model>(cat: &mut Catalogue<'_, M>, start: &Start, settings: &SearchSettings) {
    use rand::SeedableRng;
    let k0 = cat.k0();
    let what = start.label.as_str();
    cat.newton_then_settle(&start.point, what, settings);
    homotopy::from_defaults(cat, start, settings);
    // Multi-start Newton from seeded perturbations of growing size.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(settings.seed);
    for i in 0..settings.starts {
        if cat.is_full() {
            break;
        }
        let scale = 0.02 + 0.25 * (i as f64 + 1.0) / settings.starts as f64;
        let Some(p) = perturbed(cat.walker, &start.point, &mut rng, scale) else {
            continue;
        };
        let label = format!("seeded start {} (seed {})", i + 1, settings.seed);
        // Newton converges in a few iterations where it converges at all: a start that has not
        // converged in MULTISTART_ITERATIONS is abandoned.
        let nopts = NewtonOptions {
            max_iter: MULTISTART_ITERATIONS,
            patience: MULTISTART_PATIENCE,
            ..NewtonOptions::default()
        };
        if let Ok(fp) = find_fixed_point(cat.walker, &p, k0, cat.sim, &nopts) {
            let by = format!("Newton on the {k0}-step map from {label}");
            if !cat.add(fp, by) {
                cat.deflate_from(&p, k0, &label, 1);
            }
        }
    }
    cat.deflate_from(&start.point, k0, what, 3);
    from_unstable_gaits(cat, settings);
}

/// Source 6: what lies next to each unstable gait.
fn from_unstable_gaits<M: Model>(cat: &mut Catalogue<'_, M>, settings: &SearchSettings) {
    let unstable: Vec<FoundGait> = cat
        .gaits
        .iter()
        .filter(|g| !g.stable)
        .take(4)
        .cloned()
        .collect();
    for g in unstable {
        let fp = &g.fixed_point;
        let what = format!("next to the unstable period-{} gait", g.period);
        let flips = g
            .multipliers
            .iter()
            .any(|(re, im)| im.abs() < 1e-9 && *re < -1.0);
        if flips {
            if let Some(f2) =
                doubled_branch(cat.walker, fp, fp.steps, cat.sim, &NewtonOptions::default())
            {
                let by = format!(
                    "period doubling of the period-{} gait (Newton on the {}-step map along its eigenvector at −1)",
                    g.period, f2.steps
                );
                cat.add(f2, by);
            }
        }
        // Runs leaving the gait along its leading eigenvector, both ways (a real leading
        // multiplier), or along a uniform relative perturbation.
        let (re, im) = g.multipliers.first().copied().unwrap_or((0.0, 0.0));
        let dir: Option<DVector<f64>> = if im.abs() < 1e-9 {
            eigenvector(&fp.monodromy, re)
        } else {
            None
        };
        let mut starts = Vec::new();
        match dir {
            Some(v) => {
                for sign in [1.0, -1.0] {
                    let mut p = fp.point.clone();
                    for (x, d) in p.x.iter_mut().zip(v.iter()) {
                        *x += sign * 1e-4 * d;
                    }
                    starts.push(p);
                }
            }
            None => {
                let mut p = fp.point.clone();
                for x in p.x.iter_mut() {
                    *x *= 1.0 + 1e-4;
                }
                starts.push(p);
            }
        }
        for mut p in starts {
            if let Some(e) = target_energy(cat.walker) {
                p = with_energy(cat.walker, &p, e).unwrap_or(p);
            }
            cat.settle(&p, &what, settings);
        }
    }
}

/// [`Strategy::Guess`]: today's single-gait search (one gait, or none).
fn search_guess<M: Model>(cat: &mut Catalogue<'_, M>, start: &Start, settings: &SearchSettings) {
    let k0 = cat.k0();
    let what = start.label.clone();
    let newton = find_fixed_point(
        cat.walker,
        &start.point,
        k0,
        cat.sim,
        &NewtonOptions::default(),
    );
    let stable = newton
        .as_ref()
        .ok()
        .filter(|fp| max_modulus(&floquet(cat.walker, fp)) < 1.0);
    if let Some(fp) = stable {
        cat.add(
            fp.clone(),
            format!("Newton on the {k0}-step map from {what}"),
        );
        return;
    }
    // The gait the walker settles into from the guess; or, when Newton found an unstable gait
    // (e.g. past a period doubling), from a point next to it.
    let mut tries = vec![(what.clone(), start.point.clone())];
    if let Ok(fp) = &newton {
        let mut near = fp.point.clone();
        for v in near.x.iter_mut() {
            *v *= 1.0 + 1e-4;
        }
        tries.push(("next to the unstable gait".to_string(), near));
    }
    for (label, p) in &tries {
        match settle(
            cat.walker,
            p,
            settings.settle_steps,
            settings.repeat_window,
            &[],
            cat.sim,
        ) {
            Ok(Settled::New(fp, n)) if max_modulus(&floquet(cat.walker, &fp)) < 1.0 => {
                let by = format!(
                    "a {n}-step run from {label}, then Newton on the {}-step map",
                    fp.steps
                );
                cat.add(fp, by);
                return;
            }
            Ok(_) => cat.fail(
                &format!("a {}-step run from {label}", settings.settle_steps),
                "the gait it settles into is unstable",
            ),
            Err(e) => cat.fail(
                &format!("a {}-step run from {label}", settings.settle_steps),
                e,
            ),
        }
    }
    match newton {
        Ok(fp) => {
            let by = format!("Newton on the {k0}-step map from {what} (unstable gait)");
            cat.add(fp, by);
        }
        Err(e) => {
            cat.fail(&format!("Newton from {what}"), e.reason());
            homotopy::natural_from_defaults(cat, start);
        }
    }
}

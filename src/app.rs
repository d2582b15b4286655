//! What the commands do, independent of argument parsing: find a bundled model, bind
//! parameters, find and analyse its periodic gait.

use std::path::Path;

use gaitlab_runtime::error::{GaitError, ParamError};
use gaitlab_runtime::gait::{
    self, FixedPoint, NewtonOptions, SectionPoint, StepCharacteristics, characteristics,
    detect_period, find_fixed_point, floquet, legs_symmetric, period_map, random_search,
    simulate_steps, with_energy,
};
use gaitlab_runtime::hybrid::SimOptions;
use gaitlab_runtime::model::{LegAssignment, Model, ModelInfo};
use gaitlab_runtime::variational::free_state;
use gaitlab_runtime::walker::Walker;
use serde::Serialize;

use crate::models;

/// Errors of the command-line tool.
#[derive(Debug, thiserror::Error)]
pub enum AppError {
    #[error("{0}")]
    Spec(String),
    #[error(transparent)]
    Params(#[from] ParamError),
    #[error("{0}")]
    Gait(#[from] GaitError),
    #[error("{0}")]
    Io(String),
}

impl AppError {
    /// Process exit code: 2 for bad input, 3 when the walker fails or no gait is found.
    pub fn exit_code(&self) -> i32 {
        match self {
            AppError::Spec(_) | AppError::Params(_) | AppError::Io(_) => 2,
            AppError::Gait(GaitError::Params(_)) => 2,
            AppError::Gait(_) => 3,
        }
    }
}

/// Names of the bundled models.
pub fn bundled() -> Vec<&'static str> {
    models::SOURCES.iter().map(|s| s.0).collect()
}

struct InfoOf;
impl models::ModelVisitor for InfoOf {
    type Output = &'static ModelInfo;
    fn visit<M: Model>(self, m: M) -> &'static ModelInfo {
        m.info()
    }
}

/// Static information of a bundled model.
pub fn info(name: &str) -> Option<&'static ModelInfo> {
    models::visit(name, InfoOf)
}

/// Resolves a SPEC argument (`pw`, `specs/pw.toml`, a path) to a bundled model name. A spec
/// file whose text differs from the one compiled in is an error: nothing is derived at run
/// time.
pub fn resolve_spec(arg: &str) -> Result<&'static str, AppError> {
    let path = Path::new(arg);
    let name = if arg.ends_with(".toml") || arg.contains('/') {
        path.file_stem().and_then(|s| s.to_str()).unwrap_or(arg)
    } else {
        arg
    };
    let Some(info) = info(name) else {
        return Err(AppError::Spec(format!(
            "spec `{arg}` is not compiled into this gaitlab (bundled: {}). Specs are derived at build time: put it in specs/ and run `cargo build`",
            bundled().join(", ")
        )));
    };
    if path.exists() && (arg.ends_with(".toml") || arg.contains('/')) {
        let text = std::fs::read_to_string(path)
            .map_err(|e| AppError::Io(format!("cannot read {arg}: {e}")))?;
        if gaitlab_codegen::resolve::fnv1a(&text) != info.spec_hash {
            return Err(AppError::Spec(format!(
                "{arg} has changed since gaitlab was built; run `cargo build` to derive its equations again (nothing is derived at run time)"
            )));
        }
    }
    Ok(info.name)
}

/// The parameters a name stands for: the parameter of that name, or — for the base name of a
/// per-leg parameter (`k` for `k_A` and `k_B`) — the parameters of both legs, so that
/// `--set k=20kN/m` or `--vary alpha=16deg:24deg:9` keeps the legs equal.
pub fn param_targets(info: &ModelInfo, name: &str) -> Option<Vec<usize>> {
    if let Some(i) = info.param_index(name) {
        return Some(vec![i]);
    }
    let legs = info.legs?;
    if !legs.per_leg.contains(&name) {
        return None;
    }
    legs.names
        .iter()
        .map(|l| info.param_index(&format!("{name}_{l}")))
        .collect()
}

/// The error for a parameter name the model does not have.
pub fn unknown_param(info: &ModelInfo, name: &str) -> AppError {
    let mut known: Vec<String> = info.parameters.iter().map(|p| p.name.to_string()).collect();
    if let Some(l) = info.legs {
        known.extend(l.per_leg.iter().map(|b| format!("{b} (both legs)")));
    }
    let hint = known
        .iter()
        .find(|k| k.eq_ignore_ascii_case(name))
        .map(|k| format!(" (did you mean `{k}`?)"))
        .unwrap_or_default();
    ParamError::Unknown {
        model: info.name.into(),
        name: name.into(),
        hint,
        known: known.join(", "),
    }
    .into()
}

/// Parameter values: the defaults with `NAME=VALUE` overrides (values may carry units). NAME
/// may be the base name of a per-leg parameter, which sets both legs ([`param_targets`]).
pub fn parameters(info: &ModelInfo, sets: &[String]) -> Result<Vec<f64>, AppError> {
    let mut p = info.default_params();
    for s in sets {
        let (name, value) = s.split_once('=').ok_or_else(|| {
            AppError::Spec(format!(
                "`--set {s}`: expected NAME=VALUE, e.g. --set gamma=2deg"
            ))
        })?;
        let name = name.trim();
        let Some(targets) = param_targets(info, name) else {
            return Err(unknown_param(info, name));
        };
        let v = crate::units::parse_value(value, info.parameters[targets[0]].unit).map_err(
            |reason| ParamError::Invalid {
                name: name.into(),
                value: value.into(),
                reason,
            },
        )?;
        for i in targets {
            p[i] = v;
        }
    }
    Ok(p)
}

/// How to find the first gait.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Search {
    /// Newton from the spec's guess, then a long run from it.
    Guess,
    /// The thesis's random initial conditions (up to `attempts` of `steps` steps).
    Random {
        seed: u64,
        attempts: usize,
        steps: usize,
    },
}

#[derive(Clone, Debug)]
pub struct WalkOptions {
    pub search: Search,
    pub sim: SimOptions,
    /// Steps of the long run used to detect the period.
    pub long_run: usize,
}

impl Default for WalkOptions {
    fn default() -> Self {
        WalkOptions {
            search: Search::Guess,
            sim: SimOptions::default(),
            long_run: 200,
        }
    }
}

/// The result of `gaitlab walk` (its JSON form is a stable contract).
#[derive(Clone, Debug, Serialize)]
pub struct WalkReport {
    pub model: String,
    pub parameters: serde_json::Map<String, serde_json::Value>,
    pub period: usize,
    pub stable: bool,
    pub floquet: Vec<[f64; 2]>,
    pub fixed_point: serde_json::Map<String, serde_json::Value>,
    pub steps: Vec<StepCharacteristics>,
}

/// The periodic gait found, with everything a report needs.
pub struct Gait {
    pub fixed_point: FixedPoint,
    pub period: usize,
    pub multipliers: Vec<(f64, f64)>,
    pub stable: bool,
    pub steps: Vec<StepCharacteristics>,
    /// How it was found.
    pub method: String,
}

/// The spec's initial guess at the section (leg A in stance), at the model's energy.
pub fn guess_point<M: Model>(walker: &Walker<M>) -> Result<SectionPoint, AppError> {
    let info = walker.info;
    let g = info
        .gait
        .ok_or_else(|| AppError::Gait(GaitError::NoGaitSection(info.name.into())))?;
    let p = SectionPoint {
        x: free_state(info, g.start_mode, info.guess_q, info.guess_qd),
        legs: LegAssignment::A_STANCE,
    };
    match gait::target_energy(walker) {
        Some(e) => with_energy(walker, &p, e).map_err(|m| {
            let name = info.parameters[g.energy_param.unwrap()].name;
            AppError::Params(ParamError::Invalid {
                name: name.into(),
                value: e.to_string(),
                reason: m,
            })
        }),
        None => Ok(p),
    }
}

fn max_modulus(m: &[(f64, f64)]) -> f64 {
    m.iter().map(|(a, b)| a.hypot(*b)).fold(0.0, f64::max)
}

/// Natural-parameter continuation from the spec's default parameters (where its guess walks)
/// to this walker's: Newton at each intermediate parameter set from the previous fixed point,
/// halving the step on failure. Returns the fixed point and the number of steps taken.
fn continue_from_defaults<M: Model>(
    walker: &Walker<M>,
    opts: &WalkOptions,
) -> Result<(FixedPoint, usize), String> {
    let info = walker.info;
    let p0 = info.default_params();
    if p0 == walker.params {
        return Err("the parameters are the defaults".into());
    }
    let w0 = Walker::new(walker.model.clone(), p0.clone()).map_err(|e| e.to_string())?;
    let nopts = NewtonOptions::default();
    let start = guess_point(&w0).map_err(|e| e.to_string())?;
    let k0 = if legs_symmetric(&w0) { 1 } else { 2 };
    let k = if legs_symmetric(walker) && k0 == 1 {
        1
    } else {
        2
    };
    // A period-1 gait at the defaults is also a fixed point of the two-step map.
    let mut fp = find_fixed_point(&w0, &start, k0, &opts.sim, &nopts)
        .map_err(|e| format!("at the defaults: {e}"))?;
    let (mut s, mut ds) = (0.0f64, 0.1f64);
    let mut steps = 0;
    while s < 1.0 {
        let s1 = (s + ds).min(1.0);
        let p: Vec<f64> = p0
            .iter()
            .zip(&walker.params)
            .map(|(a, b)| a + s1 * (b - a))
            .collect();
        let w = Walker::new(walker.model.clone(), p)
            .map_err(|e| format!("at {:.0}% of the way: {e}", 100.0 * s1))?;
        // The guess may need the target energy of this intermediate walker.
        let mut guess = fp.point.clone();
        if let Some(e) = gait::target_energy(&w) {
            guess = with_energy(&w, &guess, e).unwrap_or(guess);
        }
        match find_fixed_point(&w, &guess, k, &opts.sim, &nopts) {
            Ok(f) => {
                fp = f;
                s = s1;
                steps += 1;
                ds = (ds * 1.5).min(0.25);
            }
            Err(e) => {
                ds *= 0.5;
                if ds < 1e-3 {
                    return Err(format!(
                        "the gait is lost at {:.1}% of the way to these parameters: {e}",
                        100.0 * s1
                    ));
                }
            }
        }
    }
    // Refine at the target itself (same parameters; this also recomputes the monodromy).
    let fp =
        find_fixed_point(walker, &fp.point, k, &opts.sim, &nopts).map_err(|e| e.to_string())?;
    Ok((fp, steps))
}

/// Simulates `steps` steps from `start` and refines the gait it settles into by Newton.
fn settle<M: Model>(
    walker: &Walker<M>,
    start: &SectionPoint,
    steps: usize,
    opts: &SimOptions,
) -> Result<FixedPoint, String> {
    let run = simulate_steps(walker, start, steps, opts).map_err(|e| e.to_string())?;
    let p = detect_period(&run.points, legs_symmetric(walker), 1e-6)
        .ok_or("no periodic gait of period up to 32 after the transient")?;
    let from = run
        .points
        .iter()
        .rev()
        .find(|q| q.legs == LegAssignment::A_STANCE)
        .ok_or("no step with leg A in stance")?;
    let fp = find_fixed_point(walker, from, p, opts, &NewtonOptions::default())
        .map_err(|e| e.to_string())?;
    if max_modulus(&floquet(walker, &fp)) < 1.0 {
        Ok(fp)
    } else {
        Err("the gait it settles into is unstable".into())
    }
}

/// Smallest period p dividing k (even when the legs differ) with P^p(x) = x.
fn minimal_period<M: Model>(walker: &Walker<M>, fp: &FixedPoint, opts: &SimOptions) -> usize {
    let k = fp.steps;
    let symmetric = legs_symmetric(walker);
    for p in 1..k {
        if k % p != 0 || (!symmetric && p % 2 == 1) {
            continue;
        }
        if let Ok((q, _, _)) = period_map(walker, &fp.point, p, opts, false) {
            if q.x
                .iter()
                .zip(&fp.point.x)
                .all(|(a, b)| (a - b).abs() < 1e-7 * (1.0 + b.abs()))
            {
                return p;
            }
        }
    }
    k
}

/// Finds the walker's periodic gait: Newton on the one-step map (two-step for unequal legs)
/// from the guess; if that fails or is unstable, a long run from the guess detects the period
/// of the gait it settles into and Newton refines it on that n-step map.
pub fn find_gait<M: Model>(walker: &Walker<M>, opts: &WalkOptions) -> Result<Gait, AppError> {
    let guess = guess_point(walker)?;
    let symmetric = legs_symmetric(walker);
    let k0 = if symmetric { 1 } else { 2 };
    let nopts = NewtonOptions::default();
    let method;
    let fp = match opts.search {
        Search::Random {
            seed,
            attempts,
            steps,
        } => {
            let (fp, n) = random_search(walker, &guess, seed, attempts, steps, &opts.sim)?;
            method = format!(
                "random search (attempt {n}, seed {seed}) and Newton on the {}-step map",
                fp.steps
            );
            fp
        }
        Search::Guess => {
            let newton = find_fixed_point(walker, &guess, k0, &opts.sim, &nopts);
            let stable_newton = newton
                .as_ref()
                .ok()
                .filter(|fp| max_modulus(&floquet(walker, fp)) < 1.0)
                .cloned();
            if let Some(fp) = stable_newton {
                method = format!("Newton on the {k0}-step map from the spec's guess");
                fp
            } else {
                // The gait the walker settles into from the guess; or, when Newton found an
                // unstable gait (e.g. past a period doubling), from a point next to it.
                let mut tries = vec![("the guess".to_string(), guess.clone())];
                if let Ok(fp) = &newton {
                    let mut near = fp.point.clone();
                    for v in near.x.iter_mut() {
                        *v *= 1.0 + 1e-4;
                    }
                    tries.push(("next to the unstable gait".to_string(), near));
                }
                let mut found = None;
                let mut why = Vec::new();
                for (what, start) in &tries {
                    match settle(walker, start, opts.long_run, &opts.sim) {
                        Ok(fp) => {
                            found = Some((what.clone(), fp));
                            break;
                        }
                        Err(e) => {
                            why.push(format!("a {}-step run from {what}: {e}", opts.long_run))
                        }
                    }
                }
                match (found, newton) {
                    (Some((what, fp)), _) => {
                        method = format!(
                            "a {}-step run from {what}, then Newton on the {}-step map",
                            opts.long_run, fp.steps
                        );
                        fp
                    }
                    (None, Ok(fp)) => {
                        method = format!(
                            "Newton on the {k0}-step map from the spec's guess (unstable gait; {})",
                            why.join("; ")
                        );
                        fp
                    }
                    (None, Err(e)) => match continue_from_defaults(walker, opts) {
                        Ok((fp, n)) => {
                            method = format!(
                                "continuation in {n} steps from the spec's default parameters, then Newton on the {}-step map",
                                fp.steps
                            );
                            fp
                        }
                        Err(c) => {
                            return Err(AppError::Gait(GaitError::NoGait(format!(
                                "{e}; {}; continuation from the default parameters: {c}. Try `--search random`",
                                why.join("; ")
                            ))));
                        }
                    },
                }
            }
        }
    };
    let period = minimal_period(walker, &fp, &opts.sim);
    let fp = if period != fp.steps {
        find_fixed_point(walker, &fp.point, period, &opts.sim, &nopts)?
    } else {
        fp
    };
    let multipliers = floquet(walker, &fp);
    let stable = max_modulus(&multipliers) < 1.0;
    let nsteps = if period % 2 == 1 { 2 * period } else { period };
    let steps = characteristics(walker, &fp.point, nsteps, &opts.sim).map_err(GaitError::from)?;
    Ok(Gait {
        fixed_point: fp,
        period,
        multipliers,
        stable,
        steps,
        method,
    })
}

/// The JSON report of a gait.
pub fn report<M: Model>(walker: &Walker<M>, g: &Gait) -> WalkReport {
    let info = walker.info;
    let mut parameters = serde_json::Map::new();
    for (p, v) in info.parameters.iter().zip(&walker.params) {
        parameters.insert(p.name.into(), (*v).into());
    }
    let mut fixed_point = serde_json::Map::new();
    let gi = info.gait.unwrap();
    let free = info.modes[gi.start_mode].free;
    let nf = free.len();
    for (k, &i) in free.iter().enumerate() {
        fixed_point.insert(
            info.coordinates[i].name.into(),
            g.fixed_point.point.x[k].into(),
        );
    }
    for (k, &i) in free.iter().enumerate() {
        fixed_point.insert(
            format!("{}_dot", info.coordinates[i].name),
            g.fixed_point.point.x[nf + k].into(),
        );
    }
    WalkReport {
        model: info.name.into(),
        parameters,
        period: g.period,
        stable: g.stable,
        floquet: g.multipliers.iter().map(|&(a, b)| [a, b]).collect(),
        fixed_point,
        steps: g.steps.clone(),
    }
}

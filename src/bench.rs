//! `gaitlab bench`: timings of the step map, reported with ratios to a baseline measured in
//! the same run (one evaluation of the equations of motion), so that figures from a noisy
//! machine stay comparable.

use std::io::Write;
use std::time::Instant;

use gaitlab_runtime::batch::{BatchSimulator, Flow};
use gaitlab_runtime::gait::{SectionPoint, period_map, section_state};
use gaitlab_runtime::hybrid::{HybridState, ModeRhs, Quiet, SimOptions, Simulator};
use gaitlab_runtime::model::Model;
use gaitlab_runtime::ode::{Method, OdeRhs};
use gaitlab_runtime::simd::{self, Isa};
use gaitlab_runtime::walker::Walker;

use crate::app::{self, AppError, WalkOptions};
use crate::model_ops::bundled_model;

/// Minimum and median time per call over `blocks` blocks of `per_block` calls.
fn time<F: FnMut()>(mut f: F, blocks: usize, per_block: usize) -> (f64, f64) {
    let mut v = Vec::with_capacity(blocks);
    for _ in 0..blocks {
        let t = Instant::now();
        for _ in 0..per_block {
            f();
        }
        v.push(t.elapsed().as_secs_f64() / per_block as f64);
    }
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    (v[0], v[v.len() / 2])
}

pub struct Bench<'a> {
    pub sets: &'a [String],
    pub tol: f64,
    pub reps: usize,
    /// Print the step map's JSON record ([`step_map_json`]) instead of the table.
    pub json: bool,
    pub out: &'a mut dyn Write,
}

/// The integration tolerance at which `bench --json` finds the fixed point it starts every
/// step map from, whatever `--tol`: the same start for every tolerance and for the peers
/// (bench/peers/).
pub const FIXED_POINT_TOL: f64 = 1e-12;

impl Bench<'_> {
    /// Runs the request on the model `m` (see [`crate::model_ops::ModelOps`]).
    pub(crate) fn run<M: Model>(self, m: M) -> Result<(), AppError> {
        let info = m.info();
        let params = app::parameters(info, self.sets)?;
        let walker = Walker::new(m, params)?;
        if self.json {
            let v = step_map_json(&walker, self.tol, self.reps.max(1))?;
            let _ = writeln!(self.out, "{v}");
            return Ok(());
        }
        let wo = WalkOptions::default().with_tol(self.tol);
        let gait = app::find_gait(&walker, &wo)?;
        let p: SectionPoint = gait.fixed_point.point.clone();
        let st0 = section_state(&walker, &p, &walker.guess_q);
        let out = self.out;
        let blocks = 15;
        let n = self.reps.max(1);

        // Baseline: one evaluation of the start mode's equations of motion.
        let g = info.gait.unwrap();
        let mut rhs: ModeRhs<'_, M, f64> = ModeRhs::new(&walker, g.start_mode, p.legs, &st0.q);
        let mut dy = vec![0.0; p.x.len()];
        let y = p.x.clone();
        let (rhs_min, rhs_med) = time(
            || {
                rhs.rhs(0.0, std::hint::black_box(&y), &mut dy).unwrap();
                std::hint::black_box(&dy);
            },
            blocks,
            20_000,
        );

        let mut rows: Vec<Row> = vec![(
            "equations of motion, one evaluation (baseline)".into(),
            (rhs_min, rhs_med),
            None,
        )];
        for method in [Method::Dop853, Method::Dopri5] {
            let mut so: SimOptions = wo.sim.clone();
            so.ode.method = method;
            let mut sim = Simulator::new(&walker, so.clone());
            // The first call is a fresh simulator's (the row "fresh simulator each call"); the
            // second, like every timed call, starts with the step size the previous call's
            // controller proposed.
            let fresh_evals = step_evals(&mut sim, &st0)?;
            let evals = step_evals(&mut sim, &st0)?;
            let t = time(
                || {
                    let mut st = st0.clone();
                    std::hint::black_box(sim.step(&mut st, &mut Quiet).unwrap());
                },
                blocks,
                n,
            );
            rows.push((
                format!("step map, {method:?}, tol {:e}", self.tol),
                t,
                Some(evals),
            ));
            if method == Method::Dop853 {
                rows.extend(batch_rows(&walker, &so, &p, t.0, blocks, n)?);
                let t = time(
                    || {
                        drop(std::hint::black_box(
                            period_map(&walker, &p, 1, &so, false).unwrap(),
                        ))
                    },
                    blocks,
                    n,
                );
                rows.push((
                    "step map, DOP853, fresh simulator each call".into(),
                    t,
                    Some(fresh_evals),
                ));
                let t = time(
                    || {
                        drop(std::hint::black_box(
                            period_map(&walker, &p, 1, &so, true).unwrap(),
                        ))
                    },
                    blocks,
                    (n / 5).max(1),
                );
                rows.push((
                    "step map with its Jacobian (variational + saltation)".into(),
                    t,
                    None,
                ));
            }
        }
        // What `walk` costs: the whole gait search (with the characteristics of every gait),
        // the default all-gaits search and the single-gait one (issue 8: interactive).
        for (label, strategy) in [
            ("gait search of `walk` (--search all)", app::Search::All),
            ("gait search of `walk --search guess`", app::Search::Guess),
        ] {
            let mut o = wo.clone();
            o.search.strategy = strategy;
            let t = time(
                || drop(std::hint::black_box(app::find_gaits(&walker, &o).ok())),
                3,
                1,
            );
            rows.push((label.into(), t, None));
        }
        let _ = writeln!(
            out,
            "gaitlab bench: {} at its periodic gait, {blocks} blocks, minimum (median) per call",
            info.name
        );
        let _ = writeln!(
            out,
            "{:<56} {:>12} {:>12} {:>14} {:>10}",
            "what", "min [us]", "median [us]", "x baseline", "rhs evals"
        );
        for (what, (mn, md), ev) in rows {
            let _ = writeln!(
                out,
                "{what:<56} {:>12.3} {:>12.3} {:>14.1} {:>10}",
                mn * 1e6,
                md * 1e6,
                mn / rhs_min,
                ev.map(|e| e.to_string()).unwrap_or_default()
            );
        }
        Ok(())
    }
}

/// The right-hand-side evaluations of one step map of `sim` from `start`.
fn step_evals<M: Model>(
    sim: &mut Simulator<'_, M>,
    start: &HybridState,
) -> Result<usize, AppError> {
    let before = sim.stats.rhs_evals;
    sim.step(&mut start.clone(), &mut Quiet)
        .map_err(|e| AppError::Gait(e.into()))?;
    Ok(sim.stats.rhs_evals - before)
}

/// A row of the `gaitlab bench` table: what, (minimum, median) seconds per call, evaluations.
type Row = (String, (f64, f64), Option<usize>);

/// Walkers in the batch rows of `gaitlab bench`.
const BATCH_WALKERS: usize = 64;

/// The rows "batch step map, L lanes, per walker-step" (L = 4, 8): one step of each of
/// [`BATCH_WALKERS`] walkers near the fixed point `p` (its stance angle and rate shifted by
/// up to ±1e-3) through the batch simulator, the time per walker-step, and its ratio to the
/// scalar step map `scalar` measured in the same run.
fn batch_rows<M: Model>(
    walker: &Walker<M>,
    so: &SimOptions,
    p: &SectionPoint,
    scalar: f64,
    blocks: usize,
    reps: usize,
) -> Result<Vec<Row>, AppError> {
    let nf = p.x.len() / 2;
    let starts: Vec<HybridState> = (0..BATCH_WALKERS)
        .map(|i| {
            let mut q = p.clone();
            let d = 1e-3 * (i as f64 / BATCH_WALKERS as f64 - 0.5);
            q.x[0] += d;
            q.x[nf] -= d;
            section_state(walker, &q, &walker.guess_q)
        })
        .collect();
    let reps = (reps / 16).max(1);
    let mut rows = vec![];
    let t4 = batch_time::<M, 4>(walker, so, &starts, blocks, reps)?;
    let t8 = batch_time::<M, 8>(walker, so, &starts, blocks, reps)?;
    let isa = simd::current();
    for (lanes, t) in [(4, t4), (8, t8)] {
        rows.push((
            format!(
                "batch step map, {lanes} lanes, per walker-step ({:.2} x scalar, {isa:?})",
                t.0 / scalar
            ),
            t,
            None,
        ));
    }
    // The narrower copies of the lane code in the same run (the same bits: runtime `simd`).
    for narrower in Isa::available().into_iter().filter(|&i| i < isa) {
        let t = simd::limited(narrower, || {
            batch_time::<M, 8>(walker, so, &starts, blocks, reps)
        })?;
        rows.push((
            format!(
                "batch step map, 8 lanes, per walker-step ({:.2} x scalar, {narrower:?})",
                t.0 / scalar
            ),
            t,
            None,
        ));
    }
    Ok(rows)
}

/// Minimum and median time per walker-step of one step of every start in a batch of `L`
/// lanes (an error if a walker fails).
fn batch_time<M: Model, const L: usize>(
    walker: &Walker<M>,
    so: &SimOptions,
    starts: &[HybridState],
    blocks: usize,
    reps: usize,
) -> Result<(f64, f64), AppError> {
    let mut sim = BatchSimulator::<M, L>::new(walker, so.clone()).map_err(AppError::Batch)?;
    let once = |sim: &mut BatchSimulator<M, L>| sim.run(starts, |_, _| Flow::Stop);
    if let Some(e) = once(&mut sim).into_iter().find_map(|e| e.error) {
        return Err(AppError::Gait(e.into()));
    }
    let (mn, md) = time(|| drop(std::hint::black_box(once(&mut sim))), blocks, reps);
    let per = starts.len() as f64;
    Ok((mn / per, md / per))
}

/// Runs the benchmark of one model (the table, or with `json` the step map's record).
pub fn bench(
    name: &str,
    sets: &[String],
    tol: f64,
    reps: usize,
    json: bool,
    out: &mut dyn Write,
) -> Result<(), AppError> {
    bundled_model(name)?.bench(Bench {
        sets,
        tol,
        reps,
        json,
        out,
    })
}

/// One step map from `start` with `method` at tolerance `tol` (rtol = atol): its timing
/// (minimum and median per call over 15 blocks of `reps` calls), the right-hand-side
/// evaluations of one call, the step time and the state just after the section's reset.
fn step_map_record<M: Model>(
    walker: &Walker<M>,
    start: &HybridState,
    method: Method,
    tol: f64,
    reps: usize,
) -> Result<serde_json::Value, AppError> {
    let mut so: SimOptions = WalkOptions::default().with_tol(tol).sim;
    so.ode.method = method;
    let mut sim = Simulator::new(walker, so);
    let mut end = start.clone();
    let before = sim.stats.rhs_evals;
    sim.step(&mut end, &mut Quiet)
        .map_err(|e| AppError::Gait(e.into()))?;
    let evals = sim.stats.rhs_evals - before;
    // The timed calls start with the step size the previous call's controller proposed (the
    // simulator's hint), so their count can differ from the first call's.
    let evals_warm = step_evals(&mut sim, start)?;
    let (min, median) = time(
        || {
            let mut st = start.clone();
            std::hint::black_box(sim.step(&mut st, &mut Quiet).unwrap());
        },
        15,
        reps,
    );
    Ok(serde_json::json!({
        "method": format!("{method:?}"),
        "min_us": min * 1e6,
        "median_us": median * 1e6,
        "rhs_evals": evals,
        "rhs_evals_warm": evals_warm,
        "step_time": end.t - start.t,
        "legs": end.legs.0,
        "q": end.q,
        "qd": end.qd,
    }))
}

/// `gaitlab bench NAME --json`: the step map (heel strike to heel strike, reset applied) from
/// the gait's fixed point found at [`FIXED_POINT_TOL`], for DOP853 and Dormand–Prince 5 at
/// tolerance `tol`: the start state, and per method the time per call, the step time and the
/// end state — what bench/peers/ compares the peers' errors and timings with.
pub fn step_map_json<M: Model>(
    walker: &Walker<M>,
    tol: f64,
    reps: usize,
) -> Result<serde_json::Value, AppError> {
    let info = walker.info;
    let gait = app::find_gait(walker, &WalkOptions::default().with_tol(FIXED_POINT_TOL))?;
    let start = section_state(walker, &gait.fixed_point.point, &walker.guess_q);
    let mut maps = Vec::new();
    for method in [Method::Dop853, Method::Dopri5] {
        maps.push(step_map_record(walker, &start, method, tol, reps)?);
    }
    let params: serde_json::Map<String, serde_json::Value> = info
        .parameters
        .iter()
        .zip(&walker.params)
        .map(|(p, v)| (p.name.to_string(), serde_json::json!(v)))
        .collect();
    let coords: Vec<&str> = info.coordinates.iter().map(|c| c.name).collect();
    Ok(serde_json::json!({
        "model": info.name,
        "parameters": params,
        "coordinates": coords,
        "tol": tol,
        "fixed_point_tol": FIXED_POINT_TOL,
        "blocks": 15,
        "reps": reps,
        "start": {"mode": start.mode, "legs": start.legs.0, "q": start.q, "qd": start.qd},
        "step_maps": maps,
    }))
}

/// One study benchmark of `gaitlab bench-studies`.
struct StudyBench {
    what: &'static str,
    /// The target on a 2-core machine, seconds (for the report only).
    target: f64,
    study: fn(&std::path::Path) -> Result<(), AppError>,
}

fn bench_ctx(out: &std::path::Path) -> crate::study::StudyCtx {
    crate::study::StudyCtx {
        out: out.to_path_buf(),
        seed: 1,
        shard: None,
        progress: false,
    }
}

/// The information of pw, which `bench-studies` runs on: an error (not a panic) when the
/// registry in effect has no pw (a walker crate's own registry, [`crate::registry`]).
fn pw_info() -> Result<&'static gaitlab_runtime::model::ModelInfo, AppError> {
    app::info("pw").ok_or_else(|| AppError::UnknownModel("pw".into()))
}

/// A sweep of pw over `vary` (300 steps, last 32 kept for brute force), outputs in `out`.
fn pw_sweep(
    out: &std::path::Path,
    vary: &str,
    method: crate::study::sweep::Method,
) -> Result<(), AppError> {
    use crate::study::sweep::{SweepSettings, sweep};
    let s = SweepSettings {
        vary: crate::study::Vary::parse(pw_info()?, vary)?,
        method,
        steps: 300,
        keep: 32,
        sets: vec![],
        tol: 1e-10,
        figure: "sweep.svg".into(),
    };
    sweep("pw", &s, &bench_ctx(out), &mut std::io::sink())
}

fn continuation_mu_b(out: &std::path::Path) -> Result<(), AppError> {
    pw_sweep(
        out,
        "mu_B=2.5:5:200",
        crate::study::sweep::Method::Continuation,
    )
}

fn brute_gamma(out: &std::path::Path) -> Result<(), AppError> {
    pw_sweep(
        out,
        "gamma=1deg:8deg:200",
        crate::study::sweep::Method::Brute,
    )
}

fn basin_256(out: &std::path::Path) -> Result<(), AppError> {
    use crate::study::basin::{BasinAxis, BasinSettings, basin};
    let info = pw_info()?;
    let s = BasinSettings {
        axes: [
            BasinAxis::parse(info, "theta1=-0.45:-0.15:256")?,
            BasinAxis::parse(info, "theta1_dot=0.95:1.65:256")?,
        ],
        max_steps: crate::study::basin::DEFAULT_MAX_STEPS,
        sets: vec![],
        tol: 1e-10,
        figure: "basin.svg".into(),
    };
    basin("pw", &s, &bench_ctx(out), &mut std::io::sink())
}

/// `gaitlab bench-studies`: the study benchmarks on `specs/pw.toml` — a 200-value
/// continuation over `mu_B`, a 200-value brute-force slope sweep (300 steps, last 32 kept) and
/// a 256 × 256 basin — each on pools of `threads` threads, with the time of one step map (the
/// baseline, measured in the same run) and the speed-up over the first thread count.
pub fn bench_studies(
    threads: &[usize],
    only: Option<&str>,
    out: &mut dyn Write,
) -> Result<(), AppError> {
    // Baseline: one step map of pw at its gait (DOP853, tol 1e-10).
    let info = pw_info()?;
    // As the studies use it: erased (crate::registry::DynModel), not pw's own type.
    let pw = crate::registry::DynModel::new(&crate::models::pw::Pw);
    let walker = Walker::new(pw, info.default_params())?;
    let wo = WalkOptions::default();
    let gait = app::find_gait(&walker, &wo)?;
    let p = gait.fixed_point.point.clone();
    let (step, _) = time(
        || {
            drop(std::hint::black_box(
                period_map(&walker, &p, 1, &wo.sim, false).unwrap(),
            ))
        },
        15,
        200,
    );
    let benches = [
        StudyBench {
            what: "continuation, mu_B, 200 values",
            target: 2.0,
            study: continuation_mu_b,
        },
        StudyBench {
            what: "brute force, gamma, 200 values x 300 steps",
            target: 5.0,
            study: brute_gamma,
        },
        StudyBench {
            what: "basin, 256 x 256, 50 steps",
            target: 60.0,
            study: basin_256,
        },
    ];
    let tmp = std::env::temp_dir().join(format!("gaitlab-bench-{}", std::process::id()));
    let _ = writeln!(
        out,
        "gaitlab bench-studies: pw; baseline = one step map, {:.2} us (minimum of 15 blocks)",
        step * 1e6
    );
    let _ = writeln!(
        out,
        "{:<44} {:>8} {:>10} {:>14} {:>10} {:>8}",
        "study", "threads", "seconds", "x baseline", "speed-up", "target"
    );
    for b in benches
        .iter()
        .filter(|b| only.is_none_or(|o| b.what.starts_with(o)))
    {
        let mut first = None;
        for &n in threads {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|source| AppError::StartThreads { threads: n, source })?;
            let dir = tmp.join(format!("{}-{n}", b.what.split(',').next().unwrap_or("x")));
            let t = Instant::now();
            pool.install(|| (b.study)(&dir))?;
            let secs = t.elapsed().as_secs_f64();
            let _ = std::fs::remove_dir_all(&dir);
            let base = *first.get_or_insert(secs);
            let _ = writeln!(
                out,
                "{:<44} {:>8} {:>10.3} {:>14.0} {:>10.2} {:>7.0}s",
                b.what,
                n,
                secs,
                secs / step,
                base / secs,
                b.target
            );
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
    Ok(())
}

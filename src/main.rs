//! The `gaitlab` command-line tool.

use std::io::Write;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use gaitlab::app::{self, AppError, WalkOptions};
use gaitlab::commands;

#[derive(Parser)]
#[command(
    name = "gaitlab",
    version,
    about = "Walking models from TOML specs: derived equations, periodic gaits, gait characteristics"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Args, Clone, Debug)]
pub struct ModelArgs {
    /// A bundled spec: its name (`pw`) or its file (`specs/pw.toml`).
    pub spec: String,
    /// Override a parameter: NAME=VALUE, with an optional unit (`gamma=2deg`, `k_B=20kN/m`).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Integration tolerance (relative and absolute), in (0, 1).
    #[arg(long, default_value_t = 1e-10, allow_hyphen_values = true)]
    pub tol: f64,
}

/// How `walk` looks for gaits.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SearchMethod {
    /// Every gait reachable: Newton and a long run from the guess, continuation from the
    /// default parameters, seeded multi-start and deflated Newton, what lies next to unstable
    /// gaits; the stable gait with the smallest largest multiplier is reported first.
    All,
    /// Newton from the spec's guess, then a long run from it (one gait).
    Guess,
    /// The thesis's random initial conditions (one gait).
    Random,
}

#[derive(clap::Args, Clone, Debug)]
pub struct SearchArgs {
    /// How to find the gaits.
    #[arg(long, value_enum, default_value_t = SearchMethod::All)]
    search: SearchMethod,
    /// Seed of the seeded starts (`all`) and of `--search random`.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Attempts of `--search random`.
    #[arg(long, default_value_t = 500)]
    attempts: usize,
    /// Steps of a run from a start before its period is detected (a slowly converging gait
    /// needs several hundred).
    #[arg(long, default_value_t = gaitlab_runtime::search::DEFAULT_SETTLE_STEPS)]
    settle_steps: usize,
    /// Section points compared to detect the period at the end of a run (the longest period
    /// detected).
    #[arg(long, default_value_t = gaitlab_runtime::search::DEFAULT_REPEAT_WINDOW)]
    repeat_window: usize,
    /// Seeded starts of multi-start Newton (`--search all`).
    #[arg(long, default_value_t = gaitlab_runtime::search::DEFAULT_STARTS)]
    starts: usize,
}

#[derive(clap::Args, Clone, Debug)]
pub struct StudyArgs {
    /// Output directory (CSV, figure and manifest.json).
    #[arg(long)]
    pub out: String,
    /// Seed of every random choice (results do not depend on the thread count).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Run only the K-th of N deterministic slices (then `gaitlab merge` the N outputs).
    #[arg(long)]
    pub shard: Option<String>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Never show a progress bar.
    #[arg(long)]
    pub no_progress: bool,
}

/// Largest `--threads` accepted.
const MAX_THREADS: usize = 256;

fn study_ctx(a: &StudyArgs) -> Result<gaitlab::study::StudyCtx, AppError> {
    if let Some(n) = a.threads {
        if n == 0 || n > MAX_THREADS {
            return Err(AppError::Spec(format!(
                "--threads {n}: must be between 1 and {MAX_THREADS}"
            )));
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .map_err(|e| AppError::Spec(format!("--threads {n}: cannot start the threads: {e}")))?;
    }
    Ok(gaitlab::study::StudyCtx {
        out: a.out.clone().into(),
        seed: a.seed,
        shard: a
            .shard
            .as_deref()
            .map(gaitlab::study::Shard::parse)
            .transpose()?,
        progress: !a.no_progress,
    })
}

#[derive(Subcommand)]
enum Command {
    /// List the bundled models.
    List,
    /// Print the derived equations of a bundled spec (the document in models/).
    Equations { spec: String },
    /// Validate a spec file (any path): schema, names, expressions, references, masses. Derives nothing.
    Check { file: String },
    /// Find the periodic gaits, their stability and per-step gait characteristics: the stable
    /// gait with the largest margin first, every other gait found after it.
    Walk {
        #[command(flatten)]
        model: ModelArgs,
        /// Print one JSON object on stdout and nothing else.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        search: SearchArgs,
        /// Start the search from this state on the Poincaré section instead of the spec's guess:
        /// NAME=VALUE with the names of the fixed point (`theta1`, `theta1_dot`, ...) and
        /// optional units (`theta1=-19deg`, `theta1_dot=75deg/s`); components not given come
        /// from the spec's guess; rates are scaled to the energy for walkers with an energy
        /// parameter.
        #[arg(long = "from", value_name = "NAME=VALUE", allow_hyphen_values = true)]
        from: Vec<String>,
        /// Also report the gait's states on this section, one per step: a guard of the spec
        /// (the state just before its event, e.g. `touch_down`) or a scalar of its `[scalars]`
        /// (where it crosses zero rising, e.g. `apex`).
        #[arg(long, value_name = "NAME")]
        section: Option<String>,
    },
    /// Time the step map (with ratios to one evaluation of the equations, measured in the same run).
    Bench {
        #[command(flatten)]
        model: ModelArgs,
        /// Calls per timing block.
        #[arg(long, default_value_t = 200)]
        reps: usize,
    },
    /// Benchmarks of the studies on pw (200-value continuation and brute-force sweeps, a
    /// 256 × 256 basin) on 1 and 2 threads, as ratios to one step map measured in the same run.
    BenchStudies {
        /// Thread counts to run each study with (comma-separated).
        #[arg(long, value_delimiter = ',', default_value = "1,2")]
        threads: Vec<usize>,
        /// Only the studies whose name starts with this (`continuation`, `brute`, `basin`).
        #[arg(long)]
        only: Option<String>,
    },
    /// Ground reaction forces of both legs over one stride of the periodic gait.
    Grf {
        #[command(flatten)]
        model: ModelArgs,
        /// Write the curves (time, leg, Fx, Fy, normalised time and body-weight units) to CSV.
        #[arg(long)]
        csv: Option<String>,
        /// Draw them (vertical solid, horizontal dotted, one colour per leg) to .svg or .png.
        #[arg(long)]
        plot: Option<String>,
    },
    /// How the gait changes as one parameter varies: CSV and figure (bifurcation diagrams).
    Sweep {
        #[command(flatten)]
        model: ModelArgs,
        /// The varied parameter: NAME=START:STOP:COUNT (values may carry units).
        #[arg(long)]
        vary: String,
        /// `continuation` (follow the periodic orbits, switching to doubled branches) or
        /// `brute` (run --steps steps at each value and keep the last --keep).
        #[arg(long, default_value = "continuation")]
        method: String,
        #[arg(long, default_value_t = 300)]
        steps: usize,
        #[arg(long, default_value_t = 32)]
        keep: usize,
        #[command(flatten)]
        study: StudyArgs,
        /// Figure file name inside --out (.svg or .png).
        #[arg(long, default_value = "sweep.svg")]
        figure: String,
    },
    /// The stable-walking region over 2 or 3 parameters, classified by the number of vertical
    /// GRF peaks (thesis figs 4-8, 5-6): CSV and heat map (one per slice for 3 parameters).
    Domain {
        #[command(flatten)]
        model: ModelArgs,
        /// A varied parameter NAME=START:STOP:COUNT; give it 2 or 3 times. A per-leg base name
        /// (`k`, `alpha`) varies both legs together.
        #[arg(long, required = true)]
        vary: Vec<String>,
        #[command(flatten)]
        study: StudyArgs,
        /// Figure file name inside --out (.svg or .png).
        #[arg(long, default_value = "domain.svg")]
        figure: String,
    },
    /// The basin of attraction of the gait over a 2-D slice of initial states through its fixed
    /// point: per cell, converges (after how many steps), falls or wanders.
    Basin {
        #[command(flatten)]
        model: ModelArgs,
        /// A grid axis NAME=START:STOP:COUNT over a free state component at the section
        /// (`theta1`, `theta1_dot`, ...); give it twice.
        #[arg(long, required = true)]
        grid: Vec<String>,
        /// Steps simulated from each initial state.
        #[arg(long, default_value_t = gaitlab::study::basin::DEFAULT_MAX_STEPS)]
        max_steps: usize,
        #[command(flatten)]
        study: StudyArgs,
        /// Figure file name inside --out (.svg or .png).
        #[arg(long, default_value = "basin.svg")]
        figure: String,
    },
    /// The phase portrait of the periodic gait: each leg's angle against its rate (thesis figs
    /// 3-7, 3-8, 5-5), plus leg lengths for spring legs.
    Phase {
        #[command(flatten)]
        model: ModelArgs,
        /// Strides to draw.
        #[arg(long, default_value_t = 1)]
        periods: usize,
        /// Output directory (phase.csv, figure, manifest.json).
        #[arg(long)]
        out: String,
        /// Figure file name inside --out (.svg or .png).
        #[arg(long, default_value = "phase.svg")]
        figure: String,
    },
    /// A stick-figure animation of the walker over a few steps of its gait (.svg or .gif).
    Animate {
        #[command(flatten)]
        model: ModelArgs,
        /// Steps to animate.
        #[arg(long, default_value_t = 4)]
        steps: usize,
        /// Frames per second (real time).
        #[arg(long, default_value_t = 25.0)]
        fps: f64,
        /// Output file (.svg: animated SVG; .gif).
        #[arg(long, default_value = "walk.svg")]
        out: String,
    },
    /// Run a study file (one per thesis figure in studies/): a sweep, domain or basin.
    Study {
        /// The study file, e.g. studies/fig3-12.toml.
        file: String,
        #[command(flatten)]
        study: StudyArgs,
    },
    /// Join the outputs of `--shard K/N` runs into the outputs of a single run.
    Merge {
        /// The shards' output directories.
        dirs: Vec<String>,
        /// Where to write the merged outputs.
        #[arg(long)]
        out: String,
    },
    /// Simulate N steps from the spec's initial state.
    Simulate {
        #[command(flatten)]
        model: ModelArgs,
        /// Number of steps.
        #[arg(long)]
        steps: usize,
        /// Write the time series to this CSV file.
        #[arg(long)]
        csv: Option<String>,
        /// Sampling interval of the CSV time series [s].
        #[arg(long, default_value_t = 0.01)]
        dt: f64,
        /// Print only the final state.
        #[arg(long)]
        quiet: bool,
        /// Start from this state on the Poincaré section instead of the spec's guess (names and
        /// units as `walk --from`; components not given come from the spec's guess).
        #[arg(long = "from", value_name = "NAME=VALUE", allow_hyphen_values = true)]
        from: Vec<String>,
    },
}

fn walk_options(m: &ModelArgs, search: Option<&SearchArgs>) -> Result<WalkOptions, AppError> {
    let Some(s) = search else {
        return app::walk_options(m.tol, "all", 1, 1);
    };
    let method = match s.search {
        SearchMethod::All => "all",
        SearchMethod::Guess => "guess",
        SearchMethod::Random => "random",
    };
    let mut o = app::walk_options(m.tol, method, s.seed, s.attempts)?;
    for (flag, v, min, max) in [
        ("--settle-steps", s.settle_steps, 1, app::MAX_SEARCH_COUNT),
        ("--starts", s.starts, 0, app::MAX_SEARCH_COUNT),
        (
            "--repeat-window",
            s.repeat_window,
            1,
            app::MAX_REPEAT_WINDOW,
        ),
    ] {
        if v < min || v > max {
            return Err(AppError::Spec(format!(
                "{flag} {v}: must be between {min} and {max}"
            )));
        }
    }
    o.search.settle_steps = s.settle_steps;
    o.search.repeat_window = s.repeat_window;
    o.search.starts = s.starts;
    Ok(o)
}

fn run(cli: Cli) -> Result<(), AppError> {
    let mut out = std::io::stdout().lock();
    match cli.command {
        Command::List => {
            for name in app::bundled() {
                let info = app::info(name).unwrap();
                let _ = writeln!(out, "{name:12} {}  ({})", info.title, info.spec_file);
            }
        }
        Command::Equations { spec } => {
            let name = app::resolve_spec(&spec)?;
            let doc = gaitlab::models::SOURCES
                .iter()
                .find(|s| s.0 == name)
                .unwrap()
                .2;
            let _ = out.write_all(doc.as_bytes());
        }
        Command::Check { file } => {
            let m = gaitlab_codegen::load(std::path::Path::new(&file))
                .map_err(|e| AppError::Spec(e.to_string()))?;
            let _ = writeln!(
                out,
                "{file}: ok — model `{}`: {} parameters, {} coordinates, {} bodies, {} modes",
                m.name,
                m.params.len(),
                m.coords.len(),
                m.bodies.len(),
                m.modes.len()
            );
        }
        Command::Walk {
            model,
            json,
            search,
            from,
            section,
        } => {
            let name = app::resolve_spec(&model.spec)?;
            let opts = walk_options(&model, Some(&search))?;
            commands::walk(
                name,
                &model.set,
                &from,
                section.as_deref(),
                &opts,
                json,
                &mut out,
            )?;
        }
        Command::Grf { model, csv, plot } => {
            let name = app::resolve_spec(&model.spec)?;
            let opts = walk_options(&model, None)?;
            commands::grf(
                name,
                &model.set,
                &opts,
                csv.as_deref(),
                plot.as_deref(),
                &mut out,
            )?;
        }
        Command::Sweep {
            model,
            vary,
            method,
            steps,
            keep,
            study,
            figure,
        } => {
            let name = app::resolve_spec(&model.spec)?;
            let info = app::info(name).unwrap();
            let method = match method.as_str() {
                "continuation" => gaitlab::study::sweep::Method::Continuation,
                "brute" => gaitlab::study::sweep::Method::Brute,
                other => {
                    return Err(AppError::Spec(format!(
                        "unknown --method `{other}` (expected `continuation` or `brute`)"
                    )));
                }
            };
            let settings = gaitlab::study::sweep::SweepSettings {
                vary: gaitlab::study::Vary::parse(info, &vary)?,
                method,
                steps,
                keep,
                sets: model.set.clone(),
                tol: model.tol,
                figure,
            };
            let ctx = study_ctx(&study)?;
            gaitlab::study::sweep::sweep(name, &settings, &ctx, &mut out)?;
        }
        Command::Domain {
            model,
            vary,
            study,
            figure,
        } => {
            let name = app::resolve_spec(&model.spec)?;
            let info = app::info(name).unwrap();
            let settings = gaitlab::study::domain::DomainSettings {
                vary: vary
                    .iter()
                    .map(|v| gaitlab::study::Vary::parse(info, v))
                    .collect::<Result<_, _>>()?,
                sets: model.set.clone(),
                tol: model.tol,
                figure,
            };
            let ctx = study_ctx(&study)?;
            gaitlab::study::domain::domain(name, &settings, &ctx, &mut out)?;
        }
        Command::Basin {
            model,
            grid,
            max_steps,
            study,
            figure,
        } => {
            let name = app::resolve_spec(&model.spec)?;
            let info = app::info(name).unwrap();
            if grid.len() != 2 {
                return Err(AppError::Spec(format!(
                    "`basin` needs exactly two --grid axes, got {}",
                    grid.len()
                )));
            }
            let axis = |s: &str| gaitlab::study::basin::BasinAxis::parse(info, s);
            let settings = gaitlab::study::basin::BasinSettings {
                axes: [axis(&grid[0])?, axis(&grid[1])?],
                max_steps,
                sets: model.set.clone(),
                tol: model.tol,
                figure,
            };
            let ctx = study_ctx(&study)?;
            gaitlab::study::basin::basin(name, &settings, &ctx, &mut out)?;
        }
        Command::Phase {
            model,
            periods,
            out: dir,
            figure,
        } => {
            let name = app::resolve_spec(&model.spec)?;
            let settings = gaitlab::study::phase::PhaseSettings {
                sets: model.set.clone(),
                tol: model.tol,
                figure,
                periods,
            };
            let ctx = gaitlab::study::StudyCtx {
                out: dir.into(),
                seed: 0,
                shard: None,
                progress: false,
            };
            gaitlab::study::phase::phase(name, &settings, &ctx, &mut out)?;
        }
        Command::Animate {
            model,
            steps,
            fps,
            out: file,
        } => {
            let name = app::resolve_spec(&model.spec)?;
            let settings = gaitlab::study::animate::AnimateSettings {
                sets: model.set.clone(),
                tol: model.tol,
                steps,
                fps,
                file: file.into(),
            };
            gaitlab::study::animate::animate(name, &settings, &mut out)?;
        }
        Command::Study { file, study } => {
            let s = gaitlab::study::file::load(std::path::Path::new(&file))?;
            let ctx = study_ctx(&study)?;
            gaitlab::study::file::run(&s, &ctx, &mut out)?;
        }
        Command::Merge { dirs, out: dir } => {
            let dirs: Vec<std::path::PathBuf> = dirs.iter().map(Into::into).collect();
            if dirs.is_empty() {
                return Err(AppError::Spec("`merge` needs the shard directories".into()));
            }
            let m = gaitlab::study::read_manifest(&dirs[0])?;
            match m.command.as_str() {
                "sweep" => gaitlab::study::sweep::merge_sweeps(
                    &dirs,
                    std::path::Path::new(&dir),
                    &mut out,
                )?,
                "domain" => gaitlab::study::domain::merge_domains(
                    &dirs,
                    std::path::Path::new(&dir),
                    &mut out,
                )?,
                "basin" => gaitlab::study::basin::merge_basins(
                    &dirs,
                    std::path::Path::new(&dir),
                    &mut out,
                )?,
                other => return Err(AppError::Spec(format!("cannot merge `{other}` outputs"))),
            }
        }
        Command::BenchStudies { threads, only } => {
            if threads.is_empty() || threads.contains(&0) {
                return Err(AppError::Spec(
                    "--threads: give thread counts of at least 1".into(),
                ));
            }
            gaitlab::bench::bench_studies(&threads, only.as_deref(), &mut out)?;
        }
        Command::Bench { model, reps } => {
            let name = app::resolve_spec(&model.spec)?;
            gaitlab::bench::bench(name, &model.set, model.tol, reps, &mut out)?;
        }
        Command::Simulate {
            model,
            steps,
            csv,
            dt,
            quiet,
            from,
        } => {
            let name = app::resolve_spec(&model.spec)?;
            let opts = walk_options(&model, None)?;
            commands::simulate(
                name,
                &model.set,
                &from,
                &opts.sim,
                steps,
                csv.as_deref(),
                dt,
                quiet,
                &mut out,
            )?;
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        // An interrupted study has written what was done (its manifest says `complete: false`);
        // exit as a process killed by SIGINT would, so that scripts notice.
        Ok(()) if gaitlab::study::interrupted() => {
            eprintln!("gaitlab: interrupted: the outputs hold the tasks that were done");
            ExitCode::from(130)
        }
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("gaitlab: error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

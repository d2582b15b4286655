//! Fuzzing of hostile and careless input (issue 10), in three parts:
//!
//! - **specs**: token mutations of the bundled specs (delete, duplicate or replace a token;
//!   huge numbers, `nan`, `1/0`, deep nesting, long sums) through `gaitlab_codegen::load`
//!   in-process, each case on a thread with an 8 MiB stack (the CLI's main thread);
//! - **study files**: the same mutations of `studies/*.toml` through
//!   `gaitlab::study::file::load` in-process;
//! - **command lines**: argument vectors built from every subcommand and hostile flag values
//!   (`--tol 0`, `--set M=-1`, `--vary mu_B=-1e308:1e308:3`, `--threads 3000`, counts of 10⁹,
//!   `--dt 1e-300`, `--fps 1e9`, missing files), run through the binary with a timeout.
//!
//! Every case must end within [`CASE_SECONDS`] without a panic or abort; the binary must exit
//! 0, 2 or 3 with a one-line `gaitlab: error:` (or clap's `error:`) message; every rejected spec
//! or study file must name the file and a line inside it.
//!
//! `GAITLAB_IT_FUZZ_CASES` sets the number of cases of each part (default 100, a few seconds);
//! `GAITLAB_IT_FUZZ_SEED` the seed (default 1, so that CI is reproducible).

use std::cell::Cell;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use gaitlab::app::AppError;
use gaitlab_codegen::CodegenError;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

/// Longest one case may take (a parse, or a run of the binary).
const CASE_SECONDS: u64 = 20;

fn cases() -> u32 {
    std::env::var("GAITLAB_IT_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(100)
}

fn runner() -> TestRunner {
    let seed: u64 = std::env::var("GAITLAB_IT_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    TestRunner::new_with_rng(
        Config {
            cases: cases(),
            failure_persistence: None,
            max_shrink_iters: 64,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &bytes),
    )
}

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("fuzz")
        .join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The `.toml` files of a directory of the repository, as (name, text).
fn tomls(sub: &str) -> Vec<(String, String)> {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join(sub);
    let mut v: Vec<(String, String)> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read_to_string(&p).unwrap())
        })
        .collect();
    v.sort();
    v
}

/// Replacement tokens: hostile numbers, expressions and TOML.
const HOSTILE: &[&str] = &[
    "0",
    "-1",
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "\"1/0\"",
    "\"log(-1)\"",
    "\"\"",
    "[",
    "]]",
    "{",
    "=",
    "\"x\"",
    "1000000000",
    "\"((((((((((((((((((((x))))))))))))))))))))\"",
    "\"- - - - - - - - - - 1\"",
    "\"a^b^c^d^e^f\"",
    "true",
    "#",
    "\"\\u00e9\"",
];

/// One mutation of a text: at the `at`-th token (split at whitespace), delete it (op 0),
/// duplicate it (1), replace it with a hostile token (2), replace a quoted expression on its
/// line with a sum of 3000 terms or 300 nested parentheses (3).
fn mutate(text: &str, op: u8, at: usize, pick: usize) -> String {
    let tokens: Vec<&str> = text.split_inclusive(char::is_whitespace).collect();
    if tokens.is_empty() {
        return text.to_string();
    }
    let k = at % tokens.len();
    let mut out = String::with_capacity(text.len() + 16_000);
    for (i, t) in tokens.iter().enumerate() {
        if i != k {
            out.push_str(t);
            continue;
        }
        let ws = &t[t.trim_end().len()..];
        match op % 4 {
            0 => out.push_str(ws),
            1 => {
                out.push_str(t);
                out.push_str(t);
            }
            2 => {
                out.push_str(HOSTILE[pick % HOSTILE.len()]);
                out.push_str(if ws.is_empty() { " " } else { ws });
            }
            _ => {
                let big = if pick.is_multiple_of(2) {
                    format!("\"{}\"", vec!["1"; 3000].join("+"))
                } else {
                    format!("\"{}x{}\"", "(".repeat(300), ")".repeat(300))
                };
                out.push_str(&big);
                out.push_str(if ws.is_empty() { " " } else { ws });
            }
        }
    }
    out
}

/// Runs `f` on a thread with an 8 MiB stack, failing when it panics or takes too long.
fn bounded<T: Send + 'static>(what: String, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::Builder::new()
        .stack_size(8 << 20)
        .spawn(move || {
            let _ = tx.send(f());
        })
        .unwrap();
    match rx.recv_timeout(Duration::from_secs(CASE_SECONDS)) {
        Ok(v) => v,
        Err(mpsc::RecvTimeoutError::Timeout) => panic!("{what}: longer than {CASE_SECONDS} s"),
        Err(mpsc::RecvTimeoutError::Disconnected) => panic!("{what}: panicked"),
    }
}

/// A line number inside the text (1-based; one past the last line for an error at the end).
fn line_ok(line: usize, text: &str) -> bool {
    line >= 1 && line <= text.lines().count() + 1
}

#[test]
fn mutated_specs_are_checked_in_bounded_time_with_located_errors() {
    let specs = tomls("specs");
    let d = dir("specs");
    let strategy = (0..specs.len(), any::<u8>(), any::<usize>(), any::<usize>());
    let (ok, rejected) = (Cell::new(0), Cell::new(0));
    runner()
        .run(&strategy, |(s, op, at, pick)| {
            let text = mutate(&specs[s].1, op, at, pick);
            let path = d.join(&specs[s].0);
            std::fs::write(&path, &text).unwrap();
            let p = path.clone();
            let r = bounded(format!("spec {}", specs[s].0), move || {
                gaitlab_codegen::load(&p).map(|_| ())
            });
            match r {
                Ok(()) => ok.set(ok.get() + 1),
                Err(CodegenError::Spec(e)) => {
                    rejected.set(rejected.get() + 1);
                    prop_assert_eq!(&e.file, &path, "{}", e);
                    prop_assert!(line_ok(e.location.line, &text), "{}", e);
                    prop_assert!(!e.message.is_empty(), "{}", e);
                }
                Err(e) => prop_assert!(false, "not a located spec error: {e}"),
            }
            Ok(())
        })
        .unwrap();
    eprintln!(
        "fuzz specs: {} accepted, {} rejected",
        ok.get(),
        rejected.get()
    );
}

#[test]
fn mutated_study_files_are_checked_with_located_errors() {
    let studies = tomls("studies");
    let d = dir("studies");
    let strategy = (
        0..studies.len(),
        any::<u8>(),
        any::<usize>(),
        any::<usize>(),
    );
    let (ok, rejected) = (Cell::new(0), Cell::new(0));
    runner()
        .run(&strategy, |(s, op, at, pick)| {
            let text = mutate(&studies[s].1, op, at, pick);
            let path = d.join(&studies[s].0);
            std::fs::write(&path, &text).unwrap();
            let p = path.clone();
            let r = bounded(format!("study {}", studies[s].0), move || {
                gaitlab::study::file::load(&p).map(|_| ())
            });
            match r {
                Ok(()) => ok.set(ok.get() + 1),
                Err(
                    AppError::StudyKey { file, line, .. } | AppError::StudyToml { file, line, .. },
                ) => {
                    rejected.set(rejected.get() + 1);
                    prop_assert_eq!(&file, &path);
                    prop_assert!(line_ok(line, &text), "line {line}");
                }
                Err(e) => prop_assert!(false, "{}: not a located error: {e}", studies[s].0),
            }
            Ok(())
        })
        .unwrap();
    eprintln!(
        "fuzz study files: {} accepted, {} rejected",
        ok.get(),
        rejected.get()
    );
}

/// A command line: a subcommand with its required arguments and a few hostile flags.
fn argv(cmd: usize, spec: usize, flags: &[(usize, usize)], out: &Path) -> Vec<String> {
    const SPECS: &[&str] = &[
        "pw",
        "simplest",
        "slip",
        "specs/pw.toml",
        "/nonexistent/dir/pw.toml",
        "../pw.toml",
        "nope",
    ];
    let spec = SPECS[spec % SPECS.len()].to_string();
    let out = out.to_string_lossy().into_owned();
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    let mut a = match cmd % 9 {
        0 => s(&["walk", &spec, "--search", "guess"]),
        1 => s(&["simulate", &spec, "--quiet"]),
        2 => s(&["sweep", &spec, "--no-progress", "--out", &out]),
        3 => s(&["domain", &spec, "--no-progress", "--out", &out]),
        4 => s(&["basin", &spec, "--no-progress", "--out", &out]),
        5 => s(&["phase", &spec, "--out", &out]),
        6 => s(&["animate", &spec, "--out", &format!("{out}/a.svg")]),
        7 => s(&["equations", &spec]),
        _ => s(&[
            "check",
            if spec.ends_with(".toml") {
                &spec
            } else {
                "/dev/zero"
            },
        ]),
    };
    // Flags with hostile and ordinary values; counts either tiny or far past their bounds, so
    // that an accepted command line does little work.
    const FLAGS: &[(&str, &[&str])] = &[
        ("--tol", &["0", "-1", "nan", "1e300", "1e-8", "inf"]),
        (
            "--set",
            &[
                "M=-1",
                "gamma=1e308",
                "mu_B=nan",
                "X=1",
                "gamma=2deg",
                "L=",
                "R_A=5",
            ],
        ),
        (
            "--vary",
            &[
                "mu_B=-1e308:1e308:3",
                "mu_B=3:5:1000000000",
                "gamma=1deg:2deg:2",
                "mu_B=3:3:2",
                "M=-1:1:3",
                "mu_B=1:2:0",
            ],
        ),
        (
            "--grid",
            &[
                "theta1=-0.3:-0.2:2",
                "theta1_dot=1:1.2:2",
                "theta1=-1e308:1e308:2",
                "theta1=0:1:2000000",
            ],
        ),
        ("--threads", &["0", "3000", "1"]),
        ("--steps", &["0", "1", "2", "1000000000"]),
        ("--dt", &["1e-300", "-1", "0.05", "nan"]),
        ("--fps", &["1e9", "-1", "0", "5"]),
        ("--periods", &["0", "100000000"]),
        ("--max-steps", &["0", "3", "1000000000"]),
        ("--shard", &["1/2", "3/2", "0/0"]),
        ("--figure", &["x.txt", "f.svg"]),
    ];
    // Mostly the flags of the subcommand (indices into FLAGS), sometimes any flag; the
    // required ranges are added when none was drawn.
    let own: &[usize] = match cmd % 9 {
        0 | 5 => &[0, 1],
        1 => &[0, 1, 5, 6],
        2 => &[0, 1, 2, 4, 5, 10, 11],
        3 => &[0, 1, 2, 2, 4, 10, 11],
        4 => &[0, 1, 3, 3, 4, 9, 10, 11],
        6 => &[0, 1, 5, 7],
        _ => &[],
    };
    let mut varies = 0;
    let mut grids = 0;
    for &(f, v) in flags {
        let f = if own.is_empty() || v % 8 == 0 {
            f % FLAGS.len()
        } else {
            own[f % own.len()]
        };
        let (flag, values) = FLAGS[f];
        varies += usize::from(flag == "--vary");
        grids += usize::from(flag == "--grid");
        a.push(flag.into());
        a.push(values[v % values.len()].into());
    }
    let needed: &[&str] = match cmd % 9 {
        2 if varies == 0 => &["--vary", "gamma=1deg:3deg:3"],
        3 if varies == 0 => &["--vary", "mu_B=3:4:2", "--vary", "gamma=1deg:2deg:2"],
        3 if varies == 1 => &["--vary", "beta_B=0.5:0.6:2"],
        4 if grids == 0 => &[
            "--grid",
            "theta1=-0.3:-0.2:2",
            "--grid",
            "theta1_dot=1:1.2:2",
        ],
        4 if grids == 1 => &["--grid", "theta2=0.5:0.6:2"],
        1 => &["--steps", "2", "--csv", "sim.csv"],
        _ => &[],
    };
    a.extend(needed.iter().map(|x| x.to_string()));
    if cmd % 9 == 1 {
        // The CSV goes to the case's directory.
        let n = a.len();
        a[n - 1] = format!("{out}.csv");
    }
    a
}

/// Runs the binary with a timeout: (exit code, stderr); `None` when it was killed.
fn run_bounded(args: &[String]) -> Option<(i32, String)> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut err, &mut s);
        s
    });
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return Some((status.code().unwrap_or(-1), reader.join().unwrap()));
        }
        if start.elapsed() > Duration::from_secs(CASE_SECONDS) {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn hostile_command_lines_end_in_bounded_time_with_clear_errors() {
    let d = dir("cli");
    let strategy = (
        any::<usize>(),
        any::<usize>(),
        proptest::collection::vec((any::<usize>(), any::<usize>()), 0..4),
    );
    let codes: [Cell<usize>; 4] = Default::default();
    let case = Cell::new(0);
    runner()
        .run(&strategy, |(cmd, spec, flags)| {
            case.set(case.get() + 1);
            let out = d.join(format!("o{}", case.get()));
            let _ = std::fs::remove_dir_all(&out);
            let args = argv(cmd, spec, &flags, &out);
            let Some((code, err)) = run_bounded(&args) else {
                return Err(TestCaseError::fail(format!(
                    "{args:?}: longer than {CASE_SECONDS} s"
                )));
            };
            prop_assert!(
                matches!(code, 0 | 2 | 3),
                "{args:?}: exit {code} (a panic is 101, a signal -1): {err}"
            );
            prop_assert!(!err.contains("panicked"), "{args:?}: {err}");
            if code != 0 {
                prop_assert!(
                    err.starts_with("gaitlab: error: ") || err.starts_with("error: "),
                    "{args:?}: {err}"
                );
                prop_assert!(
                    !err.contains("no periodic gait found: no periodic gait found"),
                    "{args:?}: {err}"
                );
            }
            let c = &codes[code.min(3) as usize];
            c.set(c.get() + 1);
            Ok(())
        })
        .unwrap();
    eprintln!(
        "fuzz command lines: exit 0: {}, exit 2: {}, exit 3: {}",
        codes[0].get(),
        codes[2].get(),
        codes[3].get()
    );
}

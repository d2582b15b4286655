//! Hostile and careless command-line input (issue 10): one regression test per class — shared
//! flags validated the same way by every command, sizes bounded before anything is allocated,
//! invalid sweep values reported, numbers in messages readable. The bounds are docs/limits.md's.

use crate::common;

use gaitlab::study::Vary;

fn gaitlab(args: &[&str]) -> (i32, String, String) {
    common::run_cli(env!("CARGO_BIN_EXE_gaitlab"), args)
}

fn out_dir(name: &str) -> String {
    common::fresh_dir("limits", name)
        .to_string_lossy()
        .into_owned()
}

/// `--tol 0` and `--tol -1` (a value, not a flag) are refused by every command that
/// integrates, with walk's message, before any output is written.
#[test]
fn every_command_validates_tol_the_same_way() {
    for tol in ["0", "-1", "nan", "2"] {
        let out = out_dir(&format!("tol{tol}"));
        let cmds: Vec<Vec<&str>> = vec![
            vec!["walk", "pw"],
            vec!["simulate", "pw", "--steps", "1", "--quiet"],
            vec!["sweep", "pw", "--vary", "mu_B=3:4:2", "--out", &out],
            vec![
                "domain",
                "pw",
                "--vary",
                "mu_B=3:4:2",
                "--vary",
                "gamma=1deg:2deg:2",
                "--out",
                &out,
            ],
            vec![
                "basin",
                "pw",
                "--grid",
                "theta1=-0.3:-0.2:2",
                "--grid",
                "theta1_dot=1:1.2:2",
                "--out",
                &out,
            ],
            vec!["phase", "pw", "--out", &out],
        ];
        for mut c in cmds {
            c.extend(["--tol", tol]);
            let (code, _, err) = gaitlab(&c);
            assert_eq!(code, 2, "{c:?}: {err}");
            assert!(
                err.contains("the integration tolerance must be in (0, 1)"),
                "{c:?}: {err}"
            );
            assert!(!std::path::Path::new(&out).exists(), "{c:?} wrote {out}");
        }
    }
}

/// `--set M=-1` is refused by the studies as `walk` refuses it (exit 2, the same message),
/// and a study file's `set` is refused at its line and key.
#[test]
fn studies_refuse_invalid_set_values_as_walk_does() {
    let (code, _, walk_err) = gaitlab(&["walk", "pw", "--set", "M=-1"]);
    assert_eq!(code, 2, "{walk_err}");
    let out = out_dir("set");
    for c in [
        vec![
            "sweep",
            "pw",
            "--vary",
            "mu_B=3:4:2",
            "--set",
            "M=-1",
            "--out",
            &out,
        ],
        vec![
            "sweep",
            "pw",
            "--vary",
            "mu_B=3:4:2",
            "--set",
            "M=-1",
            "--method",
            "brute",
            "--out",
            &out,
        ],
        vec![
            "domain",
            "pw",
            "--vary",
            "mu_B=3:4:2",
            "--vary",
            "gamma=1deg:2deg:2",
            "--set",
            "M=-1",
            "--out",
            &out,
        ],
    ] {
        let (code, _, err) = gaitlab(&c);
        assert_eq!(code, 2, "{c:?}: {err}");
        assert_eq!(err, walk_err, "{c:?}");
        assert!(!std::path::Path::new(&out).exists(), "{c:?} wrote {out}");
    }
    let file = common::fresh_dir("limits", "set-study.toml");
    std::fs::write(
        &file,
        "command = \"sweep\"\nspec = \"pw\"\nvary = \"mu_B=3:4:2\"\nset = [\"M=-1\"]\n",
    )
    .unwrap();
    let f = file.to_string_lossy().into_owned();
    let (code, _, err) = gaitlab(&["study", &f, "--out", &out]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains(&format!("{f}:4:")) && err.contains("key `set`") && err.contains("M = -1"),
        "{err}"
    );
}

/// A brute-force sweep over values where the parameters are invalid reports them: a row
/// `invalid parameters: …` per such value and a count in the summary (it said "6 of 6 values"
/// and dropped them).
#[test]
fn a_sweep_reports_its_invalid_values() {
    let out = out_dir("invalid-values");
    // mu_B = -2, -1 and 0: leg B's mass is not positive (the spec's `mu_B > 0`).
    let (code, stdout, err) = gaitlab(&[
        "sweep",
        "pw",
        "--vary",
        "mu_B=-2:3:6",
        "--method",
        "brute",
        "--steps",
        "10",
        "--keep",
        "2",
        "--out",
        &out,
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("6 of 6 values, 3 with invalid parameters"),
        "{stdout}"
    );
    let csv = common::read(&std::path::Path::new(&out).join("sweep.csv"));
    let (h, rows) = common::table(&csv);
    let status = common::col(&h, "status");
    let invalid: Vec<&str> = rows
        .iter()
        .filter(|r| r[status].starts_with("invalid parameters: "))
        .map(|r| r[0].as_str())
        .collect();
    assert_eq!(
        invalid,
        ["-2.000000000000e0", "-1.000000000000e0", "0.000000000000e0"]
    );
}

/// Ranges whose span overflows (±1e308) give finite, evenly spaced values (the NaN of
/// `stop − start = inf` panicked).
#[test]
fn ranges_over_the_whole_double_range_stay_finite() {
    let v = Vary {
        name: "mu_B".into(),
        start: -1e308,
        stop: 1e308,
        count: 3,
    };
    assert_eq!(v.values(), [-1e308, 0.0, 1e308]);
    let (code, _, err) = gaitlab(&[
        "sweep",
        "pw",
        "--vary",
        "mu_B=-1e308:1e308:3",
        "--out",
        &out_dir("huge-range"),
    ]);
    // Exit 3 when no value of the grid has a gait (mu_B = -1e308 and 0 are invalid).
    assert!(matches!(code, 0 | 2 | 3), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    // A heat map over such a range never finished drawing: refused before anything runs.
    let out = out_dir("huge-grid");
    for c in [
        vec![
            "domain",
            "pw",
            "--vary",
            "mu_B=-1e308:1e308:3",
            "--vary",
            "gamma=1deg:2deg:2",
            "--out",
            &out,
        ],
        vec![
            "basin",
            "pw",
            "--grid",
            "theta1=-1e307:1e307:3",
            "--grid",
            "theta1_dot=1:1.2:2",
            "--out",
            &out,
        ],
    ] {
        let (code, _, err) = gaitlab(&c);
        assert_eq!(code, 2, "{c:?}: {err}");
        // An overflowing span (AxisProblem::Span) or one too wide in degrees (TooWide).
        assert!(
            err.contains("too far apart to be drawn")
                || err.contains("STOP - START must be finite"),
            "{c:?}: {err}"
        );
        assert!(!std::path::Path::new(&out).exists(), "{c:?} wrote {out}");
    }
}

/// Every size a user gives is bounded before it is allocated or run: exit 2 naming the flag,
/// at once (docs/limits.md).
#[test]
fn sizes_are_bounded_before_anything_is_allocated() {
    let out = out_dir("sizes");
    let study = common::fresh_dir("limits", "huge-study.toml");
    std::fs::write(&study, vec![b'#'; (1 << 20) + 10]).unwrap();
    let study = study.to_string_lossy().into_owned();
    let csv = common::fresh_dir("limits", "fine.csv");
    let csv = csv.to_string_lossy().into_owned();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![
                "sweep",
                "pw",
                "--vary",
                "mu_B=3:5:1000000000",
                "--out",
                &out,
            ],
            "1000000000 values; at most 100000",
        ),
        (
            vec![
                "domain",
                "pw",
                "--vary",
                "mu_B=3:5:100000",
                "--vary",
                "gamma=1deg:2deg:100000",
                "--out",
                &out,
            ],
            "10000000000 cells; at most 1048576",
        ),
        (
            vec![
                "basin",
                "pw",
                "--grid",
                "theta1=-0.3:-0.2:100000",
                "--grid",
                "theta1_dot=1:1.2:100000",
                "--out",
                &out,
            ],
            "10000000000 cells; at most 1048576",
        ),
        (
            vec!["phase", "pw", "--periods", "100000000", "--out", &out],
            "--periods 100000000: must be between 1 and 1000",
        ),
        (
            vec!["animate", "pw", "--fps", "1e9", "--out", "x.svg"],
            "--fps 1e9: at most 1000",
        ),
        (
            vec!["simulate", "pw", "--steps", "1000000000", "--quiet"],
            "--steps 1000000000: must be between 0 and 100000",
        ),
        (
            vec![
                "simulate", "pw", "--steps", "2", "--csv", &csv, "--dt", "1e-300",
            ],
            "--dt 1e-300: at least 1e-6",
        ),
        (
            vec![
                "basin",
                "pw",
                "--grid",
                "theta1=-0.3:-0.2:2",
                "--grid",
                "theta1_dot=1:1.2:2",
                "--max-steps",
                "1000000000",
                "--out",
                &out,
            ],
            "--max-steps 1000000000: must be between 1 and 100000",
        ),
        (
            vec!["study", "/dev/zero", "--out", &out],
            "larger than 1048576 bytes",
        ),
        (
            vec!["study", &study, "--out", &out],
            "larger than 1048576 bytes",
        ),
    ];
    for (c, expected) in cases {
        let (code, _, err) = gaitlab(&c);
        assert_eq!(code, 2, "{c:?}: {err}");
        assert!(err.contains(expected), "{c:?}: {err}");
        assert!(!std::path::Path::new(&out).exists(), "{c:?} wrote {out}");
    }
    assert!(!std::path::Path::new(&csv).exists());
}

/// Numbers in messages: huge and tiny ones in scientific notation; negative values are values.
#[test]
fn messages_print_numbers_readably_and_negative_values_are_values() {
    let (code, _, err) = gaitlab(&["walk", "pw", "--tol", "1e300"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--tol 1e300:") && !err.contains("0000000000"),
        "{err}"
    );
    let (code, out, err) = gaitlab(&["walk", "pw", "--set", "M=1e300", "--search", "guess"]);
    assert!(
        !out.contains("0000000000") && !err.contains("0000000000"),
        "{out}{err}"
    );
    assert!(code == 0 || code == 3, "{err}");
    for c in [
        vec![
            "simulate", "pw", "--steps", "1", "--csv", "x.csv", "--dt", "-1",
        ],
        vec!["animate", "pw", "--fps", "-1"],
    ] {
        let (code, _, err) = gaitlab(&c);
        assert_eq!(code, 2, "{c:?}: {err}");
        assert!(err.contains("must be positive"), "{c:?}: {err}");
    }
}

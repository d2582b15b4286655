//! Output integrity (issue 10): a failed run leaves the old outputs as they were, `merge`
//! refuses shards that no gaitlab run left whole, and no figure is written outside `--out`.

use std::path::{Path, PathBuf};

use gaitlab::app::{self, AppError};
use gaitlab::study::sweep::{Method, SweepSettings, merge_sweeps, sweep};
use gaitlab::study::{Shard, Vary, read_manifest};

use crate::common;
use crate::common::read;

fn out_dir(name: &str) -> PathBuf {
    common::fresh_dir("output_integrity", name)
}

fn gaitlab(args: &[&str]) -> (i32, String, String) {
    common::run_cli(env!("CARGO_BIN_EXE_gaitlab"), args)
}

/// A small brute-force sweep of pw (point feet) over `vary`: 20 steps per value, the last 4 kept.
fn settings(vary: &str, figure: &str) -> SweepSettings {
    SweepSettings {
        vary: Vary::parse(app::info("pw").unwrap(), vary).unwrap(),
        method: Method::Brute,
        steps: 20,
        keep: 4,
        sets: vec!["R_A=0".into(), "R_B=0".into()],
        tol: 1e-10,
        figure: figure.into(),
    }
}

fn run(s: &SweepSettings, out: &Path, shard: Option<Shard>) -> Result<(), AppError> {
    sweep("pw", s, &common::study_ctx(out, 3, shard), &mut Vec::new())
}

/// The names of the files in `dir`, sorted.
fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Two shards of one sweep of 4 values, in `<tag>_1` and `<tag>_2`.
fn two_shards(tag: &str) -> Vec<PathBuf> {
    let s = settings("gamma=4deg:4.6deg:4", "sweep.svg");
    (1..=2)
        .map(|k| {
            let d = out_dir(&format!("{tag}_{k}"));
            run(&s, &d, Some(Shard { k, n: 2 })).unwrap();
            d
        })
        .collect()
}

/// `sweep --figure x.txt` (issue 10's example) and `--figure ../x.svg` into a directory that
/// holds an earlier sweep fail before writing anything: the old CSV and manifest stay, byte
/// for byte, no temporary file is left, nothing appears outside `--out`.
#[test]
fn a_failing_sweep_leaves_the_earlier_outputs_intact() {
    let dir = out_dir("earlier");
    run(&settings("gamma=4deg:4.2deg:2", "sweep.svg"), &dir, None).unwrap();
    let before = files(&dir);
    assert_eq!(before, ["manifest.json", "sweep.csv", "sweep.svg"]);
    let (csv, manifest) = (
        read(&dir.join("sweep.csv")),
        read(&dir.join("manifest.json")),
    );
    let out = dir.to_str().unwrap();
    for figure in ["x.txt", "../escaped.svg", "sub/x.svg", "..", "a..svg"] {
        let (code, _, err) = gaitlab(&[
            "sweep",
            "pw",
            "--vary",
            "gamma=5deg:5.2deg:2",
            "--method",
            "brute",
            "--steps",
            "20",
            "--keep",
            "4",
            "--figure",
            figure,
            "--out",
            out,
            "--no-progress",
        ]);
        assert_eq!(code, 2, "--figure {figure}: {err}");
        assert!(err.contains("--figure") && err.contains(figure), "{err}");
        assert_eq!(files(&dir), before, "--figure {figure} wrote something");
        assert_eq!(read(&dir.join("sweep.csv")), csv);
        assert_eq!(read(&dir.join("manifest.json")), manifest);
    }
    assert!(!dir.parent().unwrap().join("escaped.svg").exists());
    // A good run replaces all three, the manifest recording the new rows.
    run(&settings("gamma=5deg:5.2deg:2", "sweep.svg"), &dir, None).unwrap();
    assert_eq!(files(&dir), before);
    assert_ne!(read(&dir.join("sweep.csv")), csv);
    let m = read_manifest(&dir).unwrap();
    assert_eq!(
        m.rows,
        Some(read(&dir.join("sweep.csv")).lines().count() - 1)
    );
}

/// A shard rerun that fails leaves the shard as it was: the directory still merges.
#[test]
fn a_failed_shard_rerun_keeps_the_shards_mergeable() {
    let dirs = two_shards("rerun");
    let bad = settings("gamma=4deg:4.6deg:4", "x.gif");
    let e = run(&bad, &dirs[1], Some(Shard { k: 2, n: 2 })).unwrap_err();
    assert_eq!(e.exit_code(), 2, "{e}");
    merge_sweeps(&dirs, &out_dir("rerun_merged"), &mut Vec::new()).unwrap();
}

/// Truncated or garbled shard CSVs are refused naming the file and the line; so is a shard
/// whose CSV lost whole rows (the manifest records how many it wrote).
#[test]
fn merge_refuses_a_truncated_or_garbled_shard() {
    let dirs = two_shards("garbled");
    let csv = dirs[1].join("sweep.csv");
    let text = read(&csv);
    let merged = out_dir("garbled_merged");
    let merge_err = |text: &str| {
        std::fs::write(&csv, text).unwrap();
        let e = merge_sweeps(&dirs, &merged, &mut Vec::new()).unwrap_err();
        assert!(!merged.exists(), "a refused merge writes nothing");
        e.to_string()
    };
    let lines: Vec<&str> = text.lines().collect();
    let n = lines.len();
    // Cut in the middle of the last row.
    let cut = &text[..text.len() - lines[n - 1].len() / 2];
    let e = merge_err(cut);
    assert!(
        e.contains("sweep.csv") && e.contains(&format!(":{n}:")),
        "{e}"
    );
    // A number that is not one.
    let garbled = text.replacen(&lines[1][..lines[1].find(',').unwrap()], "1.0e0x", 1);
    let e = merge_err(&garbled);
    assert!(
        e.contains(":2:") && e.contains("`gamma`") && e.contains("1.0e0x"),
        "{e}"
    );
    // A whole row gone.
    let short: String = lines[..n - 1].iter().map(|l| format!("{l}\n")).collect();
    let e = merge_err(&short);
    assert!(
        e.contains(&format!("has {} rows, its manifest says {}", n - 2, n - 1)),
        "{e}"
    );
    // The whole file again: the merge goes through.
    std::fs::write(&csv, &text).unwrap();
    merge_sweeps(&dirs, &merged, &mut Vec::new()).unwrap();
}

/// `--out` may not be one of the shards nor contain one; a missing shard is named.
#[test]
fn merge_refuses_to_overwrite_its_inputs_and_names_a_missing_one() {
    let dirs = two_shards("inputs");
    let before = read(&dirs[0].join("sweep.csv"));
    let arg = |p: &Path| p.to_str().unwrap().to_string();
    let (a, b) = (arg(&dirs[0]), arg(&dirs[1]));
    let spelled = format!(
        "{}/../{}",
        b,
        dirs[0].file_name().unwrap().to_str().unwrap()
    );
    let parent = arg(dirs[0].parent().unwrap());
    for out in [&a, &spelled, &parent] {
        let (code, _, err) = gaitlab(&["merge", &a, &b, "--out", out]);
        assert_eq!(code, 2, "--out {out}: {err}");
        assert!(
            err.contains("--out") && err.contains("shard directory"),
            "{err}"
        );
    }
    assert_eq!(read(&dirs[0].join("sweep.csv")), before);
    let missing = dirs[0].with_file_name("no_such_shard");
    let (code, _, err) = gaitlab(&["merge", &a, &arg(&missing), "--out", &arg(&out_dir("m"))]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("no_such_shard"), "{err}");
}

/// A figure name read from a manifest is checked like `--figure`: `../x.svg` in the shards'
/// settings is refused naming the manifest and its key, and nothing is written outside `--out`.
#[test]
fn merge_refuses_a_figure_outside_its_directory() {
    let dirs = two_shards("figure");
    for d in &dirs {
        let p = d.join("manifest.json");
        let text = read(&p).replace("\"figure\": \"sweep.svg\"", "\"figure\": \"../evil.svg\"");
        assert!(text.contains("../evil.svg"));
        std::fs::write(&p, text).unwrap();
    }
    let merged = out_dir("figure_merged");
    let e = merge_sweeps(&dirs, &merged, &mut Vec::new()).unwrap_err();
    let msg = e.to_string();
    assert_eq!(e.exit_code(), 2);
    assert!(
        msg.contains("manifest.json: key `settings.figure`") && msg.contains("../evil.svg"),
        "{msg}"
    );
    assert!(!merged.exists() && !merged.parent().unwrap().join("evil.svg").exists());
}

/// A basin over ±1e308 (the values between would overflow to NaN) fails before it computes or
/// writes anything (issue 10).
#[test]
fn a_basin_over_an_overflowing_range_writes_nothing() {
    let dir = out_dir("huge_basin");
    let (code, _, err) = gaitlab(&[
        "basin",
        "pw",
        "--grid",
        "theta1=-1e308:1e308:3",
        "--grid",
        "theta1_dot=1:1.5:3",
        "--out",
        dir.to_str().unwrap(),
        "--no-progress",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--grid theta1=-1e308:1e308:3") && err.contains("overflow"),
        "{err}"
    );
    assert!(!dir.exists(), "nothing written");
}

/// A run whose last steps fail (here the figure cannot be renamed into place: a directory of
/// that name is in the way) never leaves its new CSV next to the old manifest: the manifest is
/// removed before the files are renamed and the new one is written last, so `merge` and later
/// runs see either the old state or no manifest. Its temporary files are removed.
#[test]
fn a_run_failing_while_renaming_leaves_no_stale_manifest() {
    let dir = out_dir("rename");
    run(&settings("gamma=4deg:4.2deg:2", "sweep.svg"), &dir, None).unwrap();
    let (csv, manifest) = (
        read(&dir.join("sweep.csv")),
        read(&dir.join("manifest.json")),
    );
    std::fs::remove_file(dir.join("sweep.svg")).unwrap();
    std::fs::create_dir_all(dir.join("sweep.svg").join("in_the_way")).unwrap();
    let e = run(&settings("gamma=5deg:5.2deg:2", "sweep.svg"), &dir, None).unwrap_err();
    assert!(e.to_string().contains("sweep.svg"), "{e}");
    let m = dir.join("manifest.json");
    assert!(
        !m.exists() || (read(&m) == manifest && read(&dir.join("sweep.csv")) == csv),
        "a new CSV next to the old manifest"
    );
    assert!(
        files(&dir).iter().all(|f| !f.starts_with(".gaitlab-tmp")),
        "{:?}",
        files(&dir)
    );
}

/// `phase --figure ../x.svg` is refused before anything is written; `grf` with a plot it
/// cannot draw writes neither file (both are renamed into place only once both are written).
#[test]
fn phase_and_grf_write_nothing_when_an_output_is_refused() {
    let dir = out_dir("phase");
    let (code, _, err) = gaitlab(&[
        "phase",
        "pw",
        "--figure",
        "../phase_escaped.svg",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--figure") && err.contains("../phase_escaped.svg"),
        "{err}"
    );
    assert!(!dir.exists() && !dir.with_file_name("phase_escaped.svg").exists());
    let grf = out_dir("grf");
    std::fs::create_dir_all(&grf).unwrap();
    let csv = grf.join("grf.csv");
    let (code, _, err) = gaitlab(&[
        "grf",
        "slip",
        "--csv",
        csv.to_str().unwrap(),
        "--plot",
        grf.join("grf.txt").to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("grf.txt") && !err.contains(".gaitlab-tmp"),
        "{err}"
    );
    assert!(files(&grf).is_empty(), "{:?}", files(&grf));
}

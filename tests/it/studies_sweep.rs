//! `gaitlab sweep` and study files: sharding and merging, thread-count independence, the
//! thesis's qualitative findings (figs 3-10, 3-12, 4-9, 5-11), and study-file errors.

use std::path::{Path, PathBuf};

use gaitlab::app;
use gaitlab::study::sweep::{Method, SweepSettings, merge_sweeps, sweep};
use gaitlab::study::{Shard, StudyCtx, Vary, file, read_manifest};

use crate::common;
use crate::common::{col, read, table};

fn out_dir(name: &str) -> PathBuf {
    common::fresh_dir("studies_sweep", name)
}

fn ctx(out: &Path, shard: Option<Shard>) -> StudyCtx {
    common::study_ctx(out, 7, shard)
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn settings(model: &str, vary: &str, method: Method, sets: &[&str]) -> SweepSettings {
    SweepSettings {
        vary: Vary::parse(app::info(model).unwrap(), vary).unwrap(),
        method,
        steps: 60,
        keep: 8,
        sets: sets.iter().map(|s| s.to_string()).collect(),
        tol: 1e-10,
        figure: "sweep.svg".into(),
    }
}

fn run(model: &str, s: &SweepSettings, out: &Path, shard: Option<Shard>) -> String {
    let mut w = Vec::new();
    sweep(model, s, &ctx(out, shard), &mut w).unwrap();
    String::from_utf8(w).unwrap()
}

fn in_pool<T: Send>(n: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .unwrap()
        .install(f)
}

/// Runs a sweep whole and as 3 shards merged in reverse order; returns both CSVs.
fn whole_and_merged(model: &str, s: &SweepSettings, tag: &str) -> (String, String) {
    let whole = out_dir(&format!("{tag}_whole"));
    run(model, s, &whole, None);
    let mut dirs = Vec::new();
    for k in 1..=3 {
        let d = out_dir(&format!("{tag}_shard_{k}"));
        run(model, s, &d, Some(Shard { k, n: 3 }));
        assert!(!d.join("sweep.svg").exists(), "a shard draws no figure");
        dirs.push(d);
    }
    dirs.reverse();
    let merged = out_dir(&format!("{tag}_merged"));
    merge_sweeps(&dirs, &merged, &mut Vec::new()).unwrap();
    let (a, b) = (
        read_manifest(&merged).unwrap(),
        read_manifest(&whole).unwrap(),
    );
    assert!(a.complete && a.shard.is_none());
    assert_eq!((a.tasks, a.total_tasks), (b.tasks, b.total_tasks));
    assert_eq!(a.settings, b.settings);
    assert_eq!(a.parameters, b.parameters);
    assert!(
        merged.join("sweep.svg").exists(),
        "the merge draws the figure"
    );
    (
        read(&whole.join("sweep.csv")),
        read(&merged.join("sweep.csv")),
    )
}

#[test]
fn sharded_brute_sweep_merges_bit_for_bit() {
    // Point feet, slopes across the first period doubling (thesis fig. 3-10).
    let s = settings(
        "pw",
        "gamma=4deg:5.6deg:12",
        Method::Brute,
        &["R_A=0", "R_B=0"],
    );
    let (whole, merged) = whole_and_merged("pw", &s, "brute");
    assert_eq!(
        whole.lines().count(),
        1 + 12 * 8,
        "12 values × 8 kept steps"
    );
    assert_eq!(whole, merged);
    let whole_svg = std::fs::read(out_dir_path("brute_whole").join("sweep.svg")).unwrap();
    let merged_svg = std::fs::read(out_dir_path("brute_merged").join("sweep.svg")).unwrap();
    assert_eq!(whole_svg, merged_svg);
}

/// The path of an output directory without clearing it.
fn out_dir_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("studies_sweep")
        .join(name)
}

#[test]
fn sharded_continuation_merges_to_1e_9() {
    let s = settings("pw", "mu_B=3:4.2:12", Method::Continuation, &[]);
    let (whole, merged) = whole_and_merged("pw", &s, "cont");
    let (h, a) = table(&whole);
    let (h2, b) = table(&merged);
    assert_eq!(h, h2);
    assert_eq!(a.len(), b.len());
    assert_eq!(
        a.len(),
        12 * 2,
        "unequal legs: a two-step gait at every value"
    );
    for (ra, rb) in a.iter().zip(&b) {
        for (x, y) in ra.iter().zip(rb) {
            match (x.parse::<f64>(), y.parse::<f64>()) {
                (Ok(x), Ok(y)) => {
                    assert!((x - y).abs() <= 1e-9 * x.abs().max(1.0), "{ra:?} vs {rb:?}")
                }
                _ => assert_eq!(x, y),
            }
        }
    }
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    // Brute force with slopes where the walker falls from the continued gait, so that the
    // seeded random search runs too.
    let s = settings(
        "pw",
        "gamma=5deg:6.5deg:6",
        Method::Brute,
        &["R_A=0", "R_B=0"],
    );
    let csv: Vec<String> = [1, 2]
        .into_iter()
        .map(|n| {
            let d = out_dir(&format!("threads_{n}"));
            in_pool(n, || run("pw", &s, &d, None));
            assert_eq!(read_manifest(&d).unwrap().threads, n);
            read(&d.join("sweep.csv"))
        })
        .collect();
    assert_eq!(csv[0], csv[1]);
    // And the same seed gives the same numbers twice.
    let d = out_dir("threads_again");
    in_pool(2, || run("pw", &s, &d, None));
    assert_eq!(read(&d.join("sweep.csv")), csv[0]);
}

/// Runs a study file from `studies/`, returns the sweep CSV.
fn run_study(name: &str) -> String {
    let study = file::load(&root().join("studies").join(name)).unwrap();
    let out = out_dir(name.trim_end_matches(".toml"));
    file::run(&study, &ctx(&out, None), &mut Vec::new()).unwrap();
    assert_eq!(read(&out.join("study.toml")), study.text);
    read(&out.join("sweep.csv"))
}

/// Value of column `key` for the step with `leg` in stance at the grid value nearest `v`
/// (branch 0).
fn at(h: &[String], rows: &[Vec<String>], v: f64, leg: &str, key: &str) -> f64 {
    let (cv, cb, cl, ck) = (0, col(h, "branch"), col(h, "stance_leg"), col(h, key));
    let best = rows
        .iter()
        .filter(|r| r[cb] == "0" && r[cl] == leg)
        .min_by(|a, b| {
            let da = (a[cv].parse::<f64>().unwrap() - v).abs();
            let db = (b[cv].parse::<f64>().unwrap() - v).abs();
            da.partial_cmp(&db).unwrap()
        })
        .unwrap_or_else(|| panic!("no row for leg {leg}"));
    let x: f64 = best[cv].parse().unwrap();
    assert!(
        (x - v).abs() < 1e-9 * v.abs().max(1.0),
        "{v} is not on the grid ({x})"
    );
    best[ck].parse().unwrap()
}

#[test]
fn pw_lighter_leg_b_has_the_longer_stance() {
    // Thesis fig. 3-12b and §3.3.2: "Increasing mu_B by 30% increased stance time for leg B
    // by 2.45% and reduced stance time for the heavier leg A by 2.15%" (mu_A = 3.6).
    let csv = run_study("fig3-12.toml");
    let (h, rows) = table(&csv);
    let st = |v, leg| at(&h, &rows, v, leg, "stance_time");
    let (a0, b0) = (st(3.6, "A"), st(3.6, "B"));
    assert!(
        (a0 - b0).abs() < 1e-8,
        "equal legs, equal stance: {a0} {b0}"
    );
    // The grid (2.5:5:101) has 4.675 and 4.7 next to 1.3 × 3.6 = 4.68: interpolate.
    let lerp = |leg| st(4.675, leg) + (st(4.7, leg) - st(4.675, leg)) * (0.005 / 0.025);
    let db = 100.0 * (lerp("B") / b0 - 1.0);
    let da = 100.0 * (lerp("A") / a0 - 1.0);
    assert!((db - 2.45).abs() < 0.3, "leg B stance change {db:.3} %");
    assert!((da + 2.15).abs() < 0.3, "leg A stance change {da:.3} %");
    // Monotone over the whole grid: the lighter B, the longer its stance, the shorter A's.
    for v in [2.5, 3.0, 4.0, 5.0] {
        let (a, b) = (st(v, "A"), st(v, "B"));
        assert_eq!(b > b0, v > 3.6, "mu_B = {v}");
        assert_eq!(a < a0, v > 3.6, "mu_B = {v}");
    }
}

#[test]
fn slip_touchdown_angle_changes_speed_per_leg_but_not_stance_time() {
    // Thesis fig. 4-9b and §4.3: "although the stance time increases with alpha_B, this gait
    // characteristic remains symmetric"; with a shallower alpha_B leg B's stance speed rises
    // and leg A's falls.
    let csv = run_study("fig4-9.toml");
    let (h, rows) = table(&csv);
    let alpha = |deg: f64| deg.to_radians();
    let mut last = 0.0;
    for deg in [15.0, 17.0, 19.0, 20.0, 21.0, 23.0] {
        let (a, b) = (
            at(&h, &rows, alpha(deg), "A", "stance_time"),
            at(&h, &rows, alpha(deg), "B", "stance_time"),
        );
        assert!(
            (a - b).abs() < 1e-6 * a,
            "alpha_B = {deg}: stance {a} vs {b}"
        );
        assert!(a > last, "stance time increases with alpha_B");
        last = a;
    }
    for deg in [15.0, 17.0] {
        let (va, vb) = (
            at(&h, &rows, alpha(deg), "A", "speed"),
            at(&h, &rows, alpha(deg), "B", "speed"),
        );
        let v0 = at(&h, &rows, alpha(20.0), "A", "speed");
        assert!(
            vb > v0 * 1.01 && va < v0 * 0.99,
            "alpha_B = {deg}: {va} {vb} ({v0})"
        );
    }
    let (va, vb) = (
        at(&h, &rows, alpha(23.0), "A", "speed"),
        at(&h, &rows, alpha(23.0), "B", "speed"),
    );
    assert!(
        (va - vb).abs() > 0.01 * va,
        "steeper alpha_B: speeds differ"
    );
}

#[test]
fn slpw_stiffer_leg_is_slower_and_has_the_lower_first_peak() {
    // Thesis fig. 5-11 and §5.3: "a larger k_B ... results in a slower walking speed for the
    // stiffer limb. A stiffer leg reduces the maximum vertical GRF peaks, while increasing the
    // vGRF for the more compliant contralateral leg" (k_A = 18 kN/m).
    let mut s = settings("slpw", "k_B=17kN/m:19kN/m:3", Method::Continuation, &[]);
    s.figure = "sweep.png".into();
    let out = out_dir("slpw_k");
    run("slpw", &s, &out, None);
    assert!(out.join("sweep.png").exists());
    let (h, rows) = table(&read(&out.join("sweep.csv")));
    let v = |k: f64, leg, key| at(&h, &rows, k, leg, key);
    for (k, b_stiffer) in [(17e3, false), (19e3, true)] {
        let (va, vb) = (v(k, "A", "speed"), v(k, "B", "speed"));
        assert_eq!(vb < va, b_stiffer, "k_B = {k}: speed A {va}, B {vb}");
        let (fa, fb) = (v(k, "A", "fy1"), v(k, "B", "fy1"));
        assert_eq!(fb < fa, b_stiffer, "k_B = {k}: fy1 A {fa}, B {fb}");
    }
    // The compliant leg A's first peak rises as B stiffens.
    assert!(v(19e3, "A", "fy1") > v(18e3, "A", "fy1"));
    assert!(v(18e3, "A", "fy1") > v(17e3, "A", "fy1"));
}

#[test]
fn pw_point_feet_double_their_period_as_the_slope_steepens() {
    // Thesis figs 3-8d and 3-8f: "a 2-period and 4-period gait (5.4 and 5.7 deg)"; period 1
    // well below (fig. 3-10, doubling near 5 deg).
    for (deg, period) in [(4.5, 1), (5.4, 2), (5.7, 4)] {
        let mut s = settings(
            "pw",
            &format!("gamma={deg}deg:{deg}deg:1"),
            Method::Brute,
            &["R_A=0", "R_B=0"],
        );
        s.steps = 300;
        s.keep = 32;
        let out = out_dir(&format!("pd_{deg}"));
        run("pw", &s, &out, None);
        let (h, rows) = table(&read(&out.join("sweep.csv")));
        assert_eq!(rows.len(), 32);
        for r in &rows {
            assert_eq!(r[col(&h, "period")], period.to_string(), "{deg} deg");
            assert_eq!(r[col(&h, "stable")], "true");
        }
        // The kept steps take `period` distinct inter-leg angles.
        let mut angles: Vec<f64> = rows
            .iter()
            .map(|r| r[col(&h, "interleg_angle")].parse().unwrap())
            .collect();
        angles.sort_by(|a, b| a.partial_cmp(b).unwrap());
        angles.dedup_by(|a, b| (*a - *b).abs() < 1e-5);
        assert_eq!(angles.len(), period, "{deg} deg: {angles:?}");
    }
}

#[test]
fn every_bundled_study_file_loads() {
    let mut n = 0;
    for e in std::fs::read_dir(root().join("studies")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let s = file::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            let stem = p.file_stem().unwrap().to_string_lossy().into_owned();
            if let Some(fig) = &s.figure {
                assert!(
                    stem.starts_with(&format!("fig{fig}")),
                    "{stem}: figure {fig}"
                );
            }
            n += 1;
        }
    }
    // Figures 3-10 (two files), 3-12, 3-13, 3-14, 4-8, 4-9, 4-11, 4-13, 5-6, 5-8, 5-9, 5-11,
    // 5-13 at least.
    assert!(n >= 14, "{n} study files");
}

#[test]
fn study_file_errors_name_the_file_line_and_key() {
    let dir = out_dir("bad_files");
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let p = write(
        "unknown_key.toml",
        "command = \"sweep\"\nspec = \"pw\"\nvary = \"mu_B=3:4:5\"\nstep = 100\n",
    );
    let e = file::load(&p).unwrap_err().to_string();
    assert!(e.contains("unknown_key.toml:4:"), "{e}");
    assert!(e.contains("step"), "{e}");
    let p = write(
        "bad_param.toml",
        "command = \"sweep\"\nspec = \"pw\"\nvary = \"mu_C=3:4:5\"\n",
    );
    let e = file::load(&p).unwrap_err().to_string();
    assert!(e.contains("bad_param.toml:3:"), "{e}");
    assert!(e.contains("vary") && e.contains("mu_C"), "{e}");
    let p = write(
        "bad_spec.toml",
        "command = \"sweep\"\nspec = \"nowalker\"\nvary = \"mu_B=3:4:5\"\n",
    );
    let e = file::load(&p).unwrap_err().to_string();
    assert!(
        e.contains("bad_spec.toml:2:") && e.contains("nowalker"),
        "{e}"
    );
    let p = write(
        "bad_command.toml",
        "command = \"sweeep\"\nspec = \"pw\"\nvary = \"mu_B=3:4:5\"\n",
    );
    let e = file::load(&p).unwrap_err().to_string();
    assert!(
        e.contains("bad_command.toml:1:") && e.contains("sweeep"),
        "{e}"
    );
}

/// Shards whose CSV headers differ (a shard of another build, a hand-edited file) are refused
/// by the merge, naming the shard's file; the same shards with their own headers merge.
#[test]
fn merging_sweep_shards_with_different_headers_fails() {
    let s = settings(
        "pw",
        "gamma=4deg:4.4deg:2",
        Method::Brute,
        &["R_A=0", "R_B=0"],
    );
    let dirs: Vec<PathBuf> = (1..=2)
        .map(|k| {
            let d = out_dir(&format!("header_shard_{k}"));
            run("pw", &s, &d, Some(Shard { k, n: 2 }));
            d
        })
        .collect();
    merge_sweeps(&dirs, &out_dir("header_merged"), &mut Vec::new()).unwrap();
    let second = dirs[1].join("sweep.csv");
    let text = read(&second);
    let (header, rows) = text.split_once('\n').unwrap();
    std::fs::write(&second, format!("{header},extra\n{rows}")).unwrap();
    let e = merge_sweeps(&dirs, &out_dir("header_merged_2"), &mut Vec::new()).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("has a different header"), "{msg}");
    assert!(msg.contains("header_shard_2"), "{msg}");
}

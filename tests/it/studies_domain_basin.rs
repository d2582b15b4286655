//! The `domain` and `basin` studies: outputs, sharding and merging, determinism, errors.

use std::path::{Path, PathBuf};

use gaitlab::app::{self, WalkOptions};
use gaitlab::study::basin::{BasinAxis, BasinSettings, basin, merge_basins, outcome_counts};
use gaitlab::study::domain::{DomainSettings, domain, merge_domains};
use gaitlab::study::{Shard, StudyCtx, Vary, read_manifest};
use gaitlab_runtime::walker::Walker;

use crate::common;
use crate::common::{col, read, table};

fn out_dir(name: &str) -> PathBuf {
    common::fresh_dir("studies_domain_basin", name)
}

fn ctx(out: &Path, shard: Option<Shard>) -> StudyCtx {
    common::study_ctx(out, 1, shard)
}

fn bytes(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn vary(model: &str, s: &str) -> Vary {
    Vary::parse(app::info(model).unwrap(), s).unwrap()
}

/// slip over E (760 J is below the standing energy: invalid; 960 J would run) and k_A.
fn slip_domain() -> DomainSettings {
    DomainSettings {
        vary: vec![
            vary("slip", "E=760:960:3"),
            vary("slip", "k_A=20kN/m:30kN/m:3"),
        ],
        sets: vec![],
        tol: 1e-10,
        figure: "domain.svg".into(),
    }
}

fn run_domain(s: &DomainSettings, out: &Path, shard: Option<Shard>) -> String {
    let mut w = Vec::new();
    domain("slip", s, &ctx(out, shard), &mut w).unwrap();
    String::from_utf8(w).unwrap()
}

#[test]
fn domain_of_slip_classifies_cells_in_row_major_order() {
    let out = out_dir("domain_2d");
    let s = slip_domain();
    let msg = run_domain(&s, &out, None);
    assert!(msg.contains("9 of 9 cells"), "{msg}");
    let csv = read(&out.join("domain.csv"));
    let (h, rows) = table(&csv);
    assert_eq!(
        h,
        [
            "E",
            "k_A",
            "status",
            "stable",
            "period",
            "grf_peaks",
            "speed",
            "step_length",
            "fy1",
            "fy2"
        ]
    );
    assert_eq!(rows.len(), 9);
    // Row-major, the last --vary fastest.
    let e = [760.0, 860.0, 960.0];
    let k = [20000.0, 25000.0, 30000.0];
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), h.len(), "row {i}: {r:?}");
        assert_eq!(r[0].parse::<f64>().unwrap(), e[i / 3], "row {i}");
        assert_eq!(r[1].parse::<f64>().unwrap(), k[i % 3], "row {i}");
    }
    let (st, pk) = (col(&h, "status"), col(&h, "grf_peaks"));
    // The default parameters (E = 860 J, k_A = 25 kN/m) walk with two GRF peaks.
    let d = &rows[4];
    assert_eq!(d[st], "walks", "{d:?}");
    assert_eq!(d[col(&h, "stable")], "true");
    assert_eq!(d[col(&h, "period")], "1");
    assert_eq!(d[pk], "2");
    let speed: f64 = d[col(&h, "speed")].parse().unwrap();
    assert!((speed - 1.4815667).abs() < 1e-4, "speed {speed}");
    let fy1: f64 = d[col(&h, "fy1")].parse().unwrap();
    assert!((fy1 - 880.649).abs() < 0.1, "fy1 {fy1}");
    // Below the standing energy the parameters are rejected by the spec's checks.
    for r in &rows[..3] {
        assert!(r[st].starts_with("invalid: "), "{r:?}");
        assert_eq!(r[pk], "");
    }
    assert!(rows.iter().any(|r| r[st].starts_with("no gait")), "{csv}");
    // The figure is a heat map with the peak category and the failures.
    let svg = read(&out.join("domain.svg"));
    assert!(svg.contains("2 peaks"), "no `2 peaks` category");
    assert!(svg.contains("invalid parameters"));
    assert!(svg.contains("no stable gait"));
    assert!(svg.contains("#2ca02c"), "2 peaks should be green");
    let m = read_manifest(&out).unwrap();
    assert_eq!(m.command, "domain");
    assert_eq!(m.total_tasks, 9);
    assert_eq!(m.tasks, (0, 9));
    assert!(m.complete);
    assert_eq!(m.outputs, ["domain.csv", "domain.svg"]);
    let back: DomainSettings = serde_json::from_value(m.settings).unwrap();
    assert_eq!(back, s);
}

#[test]
fn domain_over_three_parameters_writes_one_slice_per_value() {
    let out = out_dir("domain_3d");
    let s = DomainSettings {
        vary: vec![
            vary("slip", "E=840:880:2"),
            vary("slip", "k_A=24kN/m:26kN/m:2"),
            vary("slip", "alpha_A=19deg:21deg:2"),
        ],
        sets: vec![],
        tol: 1e-10,
        figure: "domain.svg".into(),
    };
    run_domain(&s, &out, None);
    let (h, rows) = table(&read(&out.join("domain.csv")));
    assert_eq!(&h[..3], ["E", "k_A", "alpha_A"]);
    assert_eq!(rows.len(), 8);
    // alpha_A fastest, E slowest.
    let a: Vec<f64> = rows.iter().map(|r| r[2].parse().unwrap()).collect();
    assert!(a[0] < a[1] && a[2] < a[3] && a[0] == a[2]);
    let e: Vec<f64> = rows.iter().map(|r| r[0].parse().unwrap()).collect();
    assert!(e[..4].iter().all(|&v| v == 840.0) && e[4..].iter().all(|&v| v == 880.0));
    let st = col(&h, "status");
    // Unequal legs change the gait: some cells walk (two peaks), some do not.
    assert!(rows.iter().any(|r| r[st] == "walks"), "{rows:?}");
    assert!(rows.iter().any(|r| r[st] != "walks"), "{rows:?}");
    for k in 1..=2 {
        let svg = read(&out.join(format!("domain_slice_{k}.svg")));
        assert!(svg.contains("alpha_A"), "slice {k} names its parameter");
        assert!(svg.contains("2 peaks"));
    }
    assert!(!out.join("domain.svg").exists());
    assert!(!out.join("domain_slice_3.svg").exists());
    let m = read_manifest(&out).unwrap();
    assert_eq!(
        m.outputs,
        ["domain.csv", "domain_slice_1.svg", "domain_slice_2.svg"]
    );
}

#[test]
fn domain_of_pw_is_classified_by_period() {
    let out = out_dir("domain_pw");
    let s = DomainSettings {
        vary: vec![
            vary("pw", "gamma=1.8deg:2.2deg:2"),
            vary("pw", "mu_A=3.4:3.6:2"),
        ],
        sets: vec![],
        tol: 1e-10,
        figure: "domain.svg".into(),
    };
    let mut w = Vec::new();
    domain("pw", &s, &ctx(&out, None), &mut w).unwrap();
    let (h, rows) = table(&read(&out.join("domain.csv")));
    assert_eq!(rows.len(), 4);
    let (st, pk, pe) = (col(&h, "status"), col(&h, "grf_peaks"), col(&h, "period"));
    for r in &rows {
        assert_eq!(r[st], "walks", "{r:?}");
        assert_eq!(r[pk], "", "pw has no GRF peak count");
    }
    // Equal legs (mu_A = mu_B = 3.6): period 1; unequal: period 2.
    assert_eq!(rows[1][pe], "1");
    assert_eq!(rows[0][pe], "2");
    let svg = read(&out.join("domain.svg"));
    assert!(svg.contains("stable period 1") && svg.contains("stable period 2"));
}

#[test]
fn domain_settings_are_checked() {
    let out = out_dir("domain_bad");
    let mut s = slip_domain();
    s.vary.truncate(1);
    let e = domain("slip", &s, &ctx(&out, None), &mut Vec::new()).unwrap_err();
    assert!(e.to_string().contains("2 or 3"), "{e}");
    let mut s = slip_domain();
    s.vary[1] = s.vary[0].clone();
    let e = domain("slip", &s, &ctx(&out, None), &mut Vec::new()).unwrap_err();
    assert!(e.to_string().contains("overlaps"), "{e}");
    let mut s = slip_domain();
    s.figure = "domain.pdf".into();
    let e = domain("slip", &s, &ctx(&out, None), &mut Vec::new()).unwrap_err();
    assert!(e.to_string().contains(".svg or .png"), "{e}");
}

/// The fixed point of pw at its default parameters.
fn pw_fixed_point() -> Vec<f64> {
    let info = app::info("pw").unwrap();
    let w = Walker::new(gaitlab::models::pw::Pw, info.default_params()).unwrap();
    app::find_gait(&w, &WalkOptions::default())
        .unwrap()
        .fixed_point
        .point
        .x
}

/// A 9 × 9 grid of pw over (theta1, theta1_dot) centred on the fixed point.
fn pw_basin(x: &[f64]) -> BasinSettings {
    let axis = |coord: &str, c: f64, d: f64| BasinAxis {
        coord: coord.into(),
        start: c - d,
        stop: c + d,
        count: 9,
    };
    BasinSettings {
        axes: [axis("theta1", x[0], 0.12), axis("theta1_dot", x[2], 0.5)],
        max_steps: 50,
        sets: vec![],
        tol: 1e-10,
        figure: "basin.svg".into(),
    }
}

fn run_basin(s: &BasinSettings, out: &Path, shard: Option<Shard>) -> String {
    let mut w = Vec::new();
    basin("pw", s, &ctx(out, shard), &mut w).unwrap();
    String::from_utf8(w).unwrap()
}

#[test]
fn basin_of_pw_converges_at_the_fixed_point_and_falls_far_from_it() {
    let x = pw_fixed_point();
    let s = pw_basin(&x);
    let out = out_dir("basin");
    let msg = run_basin(&s, &out, None);
    let csv = read(&out.join("basin.csv"));
    let (h, rows) = table(&csv);
    assert_eq!(h, ["theta1", "theta1_dot", "outcome", "steps", "detail"]);
    assert_eq!(rows.len(), 81);
    // Row-major: theta1_dot fastest.
    let t1: Vec<f64> = rows.iter().map(|r| r[0].parse().unwrap()).collect();
    let t1d: Vec<f64> = rows.iter().map(|r| r[1].parse().unwrap()).collect();
    assert!(t1[..9].iter().all(|&v| v == t1[0]) && t1[9] > t1[0]);
    assert!(t1d[1] > t1d[0]);
    // The fixed point's own cell (the centre) converges at once.
    let c = &rows[40];
    assert!((t1[40] - x[0]).abs() < 1e-12 && (t1d[40] - x[2]).abs() < 1e-12);
    assert_eq!(c[2], "converges", "{c:?}");
    assert!(c[3].parse::<usize>().unwrap() <= 2, "{c:?}");
    // A perturbed state converges after some steps.
    assert!(
        rows.iter()
            .any(|r| r[2] == "converges" && r[3].parse::<usize>().unwrap() > 5),
        "{csv}"
    );
    // Far from it the walker falls, in the first steps.
    let corners = [0, 8, 72, 80];
    assert!(corners.iter().any(|&i| rows[i][2] == "falls"), "{csv}");
    for r in rows.iter().filter(|r| r[2] == "falls") {
        assert!(r[3].parse::<usize>().unwrap() >= 1);
        assert!(
            ["fell", "step too long", "other"].contains(&r[4].as_str()),
            "{r:?}"
        );
    }
    // The counts are reported.
    let counts = outcome_counts(&csv);
    let total: usize = counts.iter().map(|c| c.1).sum();
    assert_eq!(total, 81);
    let conv = counts.iter().find(|c| c.0 == "converges").unwrap().1;
    let falls = counts.iter().find(|c| c.0 == "falls").unwrap().1;
    assert!(conv >= 2 && falls >= 1, "{counts:?}");
    assert!(
        msg.contains(&format!("{conv} converges")) && msg.contains(&format!("{falls} falls")),
        "{msg}"
    );
    let svg = read(&out.join("basin.svg"));
    assert!(svg.contains("falls") && svg.contains("converges in 0-5 steps"));
    let m = read_manifest(&out).unwrap();
    assert_eq!(m.command, "basin");
    assert_eq!(m.total_tasks, 81);
    let back: BasinSettings = serde_json::from_value(m.settings).unwrap();
    assert_eq!(back, s);
}

#[test]
fn basin_of_slip_rescales_to_its_energy() {
    // slip conserves energy: the velocities of each initial state are rescaled to E; where the
    // configuration alone holds more energy than E the cell is invalid.
    let info = app::info("slip").unwrap();
    let s = BasinSettings {
        axes: [
            BasinAxis::parse(info, "theta1=-0.25:-0.1:3").unwrap(),
            BasinAxis::parse(info, "r1=-0.2:-0.02:3").unwrap(),
        ],
        max_steps: 5,
        sets: vec![],
        tol: 1e-10,
        figure: "basin.png".into(),
    };
    let out = out_dir("basin_slip");
    let mut w = Vec::new();
    basin("slip", &s, &ctx(&out, None), &mut w).unwrap();
    let (_, rows) = table(&read(&out.join("basin.csv")));
    assert_eq!(rows.len(), 9);
    // r1 = -0.2: the spring energy k r1^2 / 2 = 500 J plus gravity exceeds E = 860 J.
    for r in rows.iter().filter(|r| r[1].parse::<f64>().unwrap() == -0.2) {
        assert_eq!(r[2], "invalid", "{r:?}");
        assert!(r[4].contains("potential energy"), "{r:?}");
    }
    assert!(rows.iter().any(|r| r[2] != "invalid"));
    assert!(bytes(&out.join("basin.png")).starts_with(b"\x89PNG"));
}

#[test]
fn bad_axis_names_are_reported_with_the_valid_names() {
    let info = app::info("pw").unwrap();
    let e = BasinAxis::parse(info, "theta3=0:1:5")
        .unwrap_err()
        .to_string();
    assert!(e.contains("`theta3`"), "{e}");
    assert!(
        e.contains("theta1, theta2, theta1_dot, theta2_dot"),
        "valid names listed: {e}"
    );
    // The locked coordinates are not part of the section state.
    let e = BasinAxis::parse(info, "x_dot=0:1:5")
        .unwrap_err()
        .to_string();
    assert!(e.contains("`x_dot`") && e.contains("theta2_dot"), "{e}");
    let e = BasinAxis::parse(info, "theta1=0:1")
        .unwrap_err()
        .to_string();
    assert!(e.contains("NAME=START:STOP:COUNT"), "{e}");
    let a = BasinAxis::parse(info, "theta1_dot=60deg/s:120deg/s:3").unwrap();
    assert!((a.start - 60f64.to_radians()).abs() < 1e-15 && a.count == 3);
    // basin itself checks settings built by hand.
    let mut s = pw_basin(&[0.0, 0.0, 1.0, 0.0]);
    s.axes[1].coord = "omega".into();
    let e = basin("pw", &s, &ctx(&out_dir("bad_axis"), None), &mut Vec::new())
        .unwrap_err()
        .to_string();
    assert!(e.contains("`omega`") && e.contains("theta1_dot"), "{e}");
}

fn shards(n: usize) -> Vec<Shard> {
    (1..=n).map(|k| Shard { k, n }).collect()
}

#[test]
fn sharded_domain_merges_into_the_single_run() {
    let s = slip_domain();
    let whole = out_dir("domain_whole");
    run_domain(&s, &whole, None);
    let mut dirs = Vec::new();
    for sh in shards(3) {
        let d = out_dir(&format!("domain_shard_{}", sh.k));
        run_domain(&s, &d, Some(sh));
        assert!(!d.join("domain.svg").exists(), "shards draw no figure");
        let r = sh.slice(9);
        assert_eq!(read_manifest(&d).unwrap().tasks, (r.start, r.end));
        dirs.push(d);
    }
    let merged = out_dir("domain_merged");
    // Shards in any order.
    let mut order = dirs.clone();
    order.reverse();
    merge_domains(&order, &merged, &mut Vec::new()).unwrap();
    for f in ["domain.csv", "domain.svg"] {
        assert_eq!(bytes(&merged.join(f)), bytes(&whole.join(f)), "{f} differs");
    }
    let (a, b) = (
        read_manifest(&merged).unwrap(),
        read_manifest(&whole).unwrap(),
    );
    assert_eq!(a.command, "domain");
    assert_eq!(a.shard, None);
    assert_eq!(a.tasks, (0, 9));
    assert!(a.complete);
    assert_eq!(a.outputs, b.outputs);
    assert_eq!(a.settings, b.settings);
    assert_eq!(a.parameters, b.parameters);
    assert_eq!(a.spec_hash, b.spec_hash);
    // A missing shard, or a shard of another study, is refused.
    let e = merge_domains(
        &[dirs[0].clone(), dirs[2].clone()],
        &merged,
        &mut Vec::new(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("gap"), "{e}");
    let e = merge_domains(&dirs[..2], &merged, &mut Vec::new()).unwrap_err();
    assert!(e.to_string().contains("cover 6 of 9"), "{e}");
    let other = out_dir("domain_other_shard");
    let mut s2 = slip_domain();
    s2.tol = 1e-9;
    run_domain(&s2, &other, Some(Shard { k: 2, n: 3 }));
    let e = merge_domains(
        &[dirs[0].clone(), other, dirs[2].clone()],
        &merged,
        &mut Vec::new(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("same domain"), "{e}");
}

#[test]
fn sharded_basin_merges_into_the_single_run() {
    let s = pw_basin(&pw_fixed_point());
    let whole = out_dir("basin_whole");
    run_basin(&s, &whole, None);
    let mut dirs = Vec::new();
    for sh in shards(3) {
        let d = out_dir(&format!("basin_shard_{}", sh.k));
        run_basin(&s, &d, Some(sh));
        dirs.push(d);
    }
    let merged = out_dir("basin_merged");
    let mut w = Vec::new();
    merge_basins(&dirs, &merged, &mut w).unwrap();
    for f in ["basin.csv", "basin.svg"] {
        assert_eq!(bytes(&merged.join(f)), bytes(&whole.join(f)), "{f} differs");
    }
    let (a, b) = (
        read_manifest(&merged).unwrap(),
        read_manifest(&whole).unwrap(),
    );
    assert_eq!(
        (a.command.as_str(), a.shard, a.tasks),
        ("basin", None, (0, 81))
    );
    assert!(a.complete);
    assert_eq!(a.outputs, b.outputs);
    assert_eq!(a.settings, b.settings);
    // A domain shard is not a basin shard.
    let e = merge_domains(&dirs, &merged, &mut Vec::new()).unwrap_err();
    assert!(e.to_string().contains("not `domain`"), "{e}");
}

fn in_pool<T: Send>(n: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn studies_are_deterministic_across_runs_and_thread_counts() {
    let s = pw_basin(&pw_fixed_point());
    let mut csvs = Vec::new();
    for (k, threads) in [0, 0, 1, 2].into_iter().enumerate() {
        let d = out_dir(&format!("basin_det_{k}"));
        if threads == 0 {
            run_basin(&s, &d, None);
        } else {
            in_pool(threads, || run_basin(&s, &d, None));
            assert_eq!(read_manifest(&d).unwrap().threads, threads);
        }
        csvs.push(read(&d.join("basin.csv")));
    }
    assert!(csvs.iter().all(|c| *c == csvs[0]), "basin CSVs differ");
    let mut ds = slip_domain();
    ds.vary[0] = vary("slip", "E=820:900:2");
    let mut csvs = Vec::new();
    for threads in [1, 2] {
        let d = out_dir(&format!("domain_det_{threads}"));
        in_pool(threads, || run_domain(&ds, &d, None));
        csvs.push(read(&d.join("domain.csv")));
    }
    assert_eq!(
        csvs[0], csvs[1],
        "domain CSVs differ between 1 and 2 threads"
    );
}

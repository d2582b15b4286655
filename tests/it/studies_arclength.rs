//! Pseudo-arclength continuation with fold detection in `gaitlab sweep --method continuation`
//! (src/study/arclength.rs): folds found, located and gone around, the branch on the other
//! side followed over the grid; unchanged results where there is no fold; sharded sweeps agree.
//!
//! On the walker the issue suggested, the simplest walker over the slope, the two period-one
//! families do *not* meet in a fold: natural continuation of both (Garcia et al.'s long- and
//! short-period gaits, from gamma = 0.009) runs without a turning point up to gamma = 0.6 and
//! down to 0.0015 (their 0.019 is where stable walking ends, by period doubling and chaos). The
//! fold tests therefore use the thesis walker (specs/pw.toml), whose two-step gait over the foot
//! radius of leg B turns back at R_B ≈ 0.554 (a real multiplier reaches +1 there), and slpw over
//! its energy (a conservative walker, the varied value being the energy parameter itself).

use std::path::{Path, PathBuf};

use gaitlab::app::{self, WalkOptions};
use gaitlab::models::{pw::Pw, slpw::Slpw};
use gaitlab::study::arclength::Continued;
use gaitlab::study::sweep::{Method, SweepSettings, continuation, merge_sweeps, sweep};
use gaitlab::study::{Shard, StudyCtx, Vary};
use gaitlab_runtime::gait::{
    FixedPoint, NewtonOptions, energy_at, find_fixed_point, floquet, period_map,
};
use gaitlab_runtime::model::Model;
use gaitlab_runtime::walker::Walker;

use crate::common;
use crate::common::read;

fn out_dir(name: &str) -> PathBuf {
    common::fresh_dir("studies_arclength", name)
}

fn ctx(out: &Path, shard: Option<Shard>) -> StudyCtx {
    common::study_ctx(out, 1, shard)
}

fn settings(model: &str, v: &str) -> SweepSettings {
    SweepSettings {
        vary: Vary::parse(app::info(model).unwrap(), v).unwrap(),
        method: Method::Continuation,
        steps: 200,
        keep: 32,
        sets: vec![],
        tol: 1e-10,
        figure: "sweep.svg".into(),
    }
}

/// Runs the sweep; returns its summary output and CSV.
fn run_sweep(model: &str, s: &SweepSettings, out: &Path, shard: Option<Shard>) -> (String, String) {
    let mut w = Vec::new();
    sweep(model, s, &ctx(out, shard), &mut w).unwrap();
    (String::from_utf8(w).unwrap(), read(&out.join("sweep.csv")))
}

/// The continuation itself (default parameters, `walk`'s default tolerances).
fn continued<M: Model>(m: &M, v: &str) -> (Vec<f64>, Continued) {
    let info = m.info();
    let vary = Vary::parse(info, v).unwrap();
    let base = info.default_params();
    let values = vary.values();
    let c = continuation(
        m,
        &base,
        &vary.targets(info),
        &values,
        &WalkOptions::default(),
        true,
    )
    .unwrap();
    (values, c)
}

fn walker_at<M: Model>(m: &M, name: &str, v: f64) -> Walker<M> {
    let info = m.info();
    let mut p = info.default_params();
    for i in app::param_targets(info, name).unwrap() {
        p[i] = v;
    }
    Walker::new(m.clone(), p).unwrap()
}

/// Real Floquet multipliers.
fn real_multipliers<M: Model>(w: &Walker<M>, fp: &FixedPoint) -> Vec<f64> {
    floquet(w, fp)
        .into_iter()
        .filter(|(_, im)| im.abs() < 1e-9)
        .map(|(re, _)| re)
        .collect()
}

/// max |P^k(x) − x|.
fn map_residual<M: Model>(w: &Walker<M>, fp: &FixedPoint) -> f64 {
    let (px, _, _) =
        period_map(w, &fp.point, fp.steps, &WalkOptions::default().sim, false).unwrap();
    px.x.iter()
        .zip(&fp.point.x)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(u, v)| (u - v).abs())
        .fold(0.0, f64::max)
}

fn branch_of(c: &Continued, i: usize, id: usize) -> Option<&FixedPoint> {
    c.gaits[i].iter().find(|(b, _)| *b == id).map(|(_, f)| f)
}

/// pw over R_B from 0.40 to 0.56 (the default R_B = 0.3 is closest to 0.40, where the stable
/// two-step gait is found and followed up the grid). Newton no longer converges at 0.56: the
/// branch turns back at a fold near 0.554 and returns as the unstable two-step gait.
///
/// Reference for the fold value, independent of the pseudo-arclength code: natural-parameter
/// continuation with `find_fixed_point` and step bisection (done while writing this test)
/// converges at R_B = 0.554165 (largest multiplier 0.9818, approaching +1 as the square root of
/// the distance to the fold) and at no value from 0.554170 on.
#[test]
fn pw_fold_over_r_b_is_located_and_gone_around() {
    let name = "R_B";
    let grid = "R_B=0.40:0.56:17";
    let (values, c) = continued(&Pw, grid);
    let n = values.len();

    // One fold, inside the bracket from natural continuation, with a multiplier +1.
    assert_eq!(
        c.folds.len(),
        1,
        "folds {:?}",
        c.folds.iter().map(|f| f.value).collect::<Vec<_>>()
    );
    let fold = &c.folds[0];
    assert!(
        fold.value > 0.554165 && fold.value < 0.554170,
        "fold at R_B = {}",
        fold.value
    );
    let wf = walker_at(&Pw, name, fold.value);
    assert!(
        map_residual(&wf, &fold.fixed_point) < 1e-9,
        "the fold point is a gait"
    );
    let near_one = real_multipliers(&wf, &fold.fixed_point)
        .iter()
        .map(|m| (m - 1.0).abs())
        .fold(f64::INFINITY, f64::min);
    assert!(
        near_one < 1e-6,
        "a multiplier at +1 at the fold: |m − 1| = {near_one:e}"
    );

    // Branch 0 (stable) up to 0.55; branch 1, the other side of the fold, on every grid value
    // from 0.55 down to 0.40 (followed over the grid after the fold, in the reversed
    // direction); nothing at 0.56, past the fold.
    for i in 0..n - 1 {
        let ids: Vec<usize> = c.gaits[i].iter().map(|g| g.0).collect();
        assert_eq!(ids, vec![0, 1], "branches at R_B = {}", values[i]);
    }
    assert!(c.gaits[n - 1].is_empty(), "no gait past the fold");

    for i in 0..n - 1 {
        let w = walker_at(&Pw, name, values[i]);
        let (a, b) = (branch_of(&c, i, 0).unwrap(), branch_of(&c, i, 1).unwrap());
        assert_eq!((a.steps, b.steps), (2, 2), "two-step gaits");
        for fp in [a, b] {
            assert!(
                map_residual(&w, fp) < 1e-9,
                "a fixed point at {}",
                values[i]
            );
        }
        assert!(
            dist(&a.point.x, &b.point.x) > 1e-4,
            "distinct at {}",
            values[i]
        );
        // One multiplier on either side of +1: branch 0 stable, branch 1 with exactly one real
        // multiplier beyond +1 (a saddle).
        let (ma, mb) = (real_multipliers(&w, a), real_multipliers(&w, b));
        let moduli = floquet(&w, a)
            .iter()
            .map(|(r, i)| r.hypot(*i))
            .fold(0.0, f64::max);
        assert!(moduli < 1.0, "branch 0 stable at {}: {moduli}", values[i]);
        assert_eq!(
            mb.iter().filter(|m| **m > 1.0).count(),
            1,
            "branch 1 at {}: {mb:?}",
            values[i]
        );
        if i == n - 2 {
            // At 0.55, next to the fold: the critical multipliers just inside the unit circle
            // on one side (a complex pair there, which turns real just before the fold), a
            // real one just above +1 on the other.
            let crit_b = mb.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            assert!(moduli > 0.5 && moduli < 1.0, "branch 0 at 0.55: {moduli}");
            assert!(ma.iter().all(|m| *m < 1.0), "branch 0 at 0.55: {ma:?}");
            assert!(crit_b > 1.0 && crit_b < 2.0, "branch 1 at 0.55: {mb:?}");
        }
    }

    // The returning branch is the gait natural-parameter continuation finds on the other side:
    // seeded next to the fold by reflecting the stable gait at 0.55 through the fold point,
    // then followed down to 0.40 in steps of 0.005 with `find_fixed_point` only.
    let (a55, b55) = (
        branch_of(&c, n - 2, 0).unwrap(),
        branch_of(&c, n - 2, 1).unwrap(),
    );
    let mut guess = a55.point.clone();
    for (g, (xa, xf)) in guess
        .x
        .iter_mut()
        .zip(a55.point.x.iter().zip(&fold.fixed_point.point.x))
    {
        *g = 2.0 * xf - xa;
    }
    let sim = WalkOptions::default().sim;
    let nopts = NewtonOptions::default();
    let fp = find_fixed_point(&walker_at(&Pw, name, 0.55), &guess, 2, &sim, &nopts).unwrap();
    assert!(
        dist(&fp.point.x, &b55.point.x) < 1e-7,
        "the other side at 0.55"
    );
    let (mut prev, mut cur) = (fp.point.clone(), fp.point.clone());
    for j in 1..=30 {
        let v = 0.55 - 0.005 * j as f64;
        let mut g = cur.clone();
        for (gi, (p, q)) in g.x.iter_mut().zip(prev.x.iter().zip(&cur.x)) {
            *gi = 2.0 * q - p;
        }
        let fp = find_fixed_point(&walker_at(&Pw, name, v), &g, 2, &sim, &nopts).unwrap();
        prev = cur;
        cur = fp.point;
    }
    let b40 = branch_of(&c, 0, 1).unwrap();
    assert!(
        dist(&cur.x, &b40.point.x) < 1e-7,
        "branch 1 at R_B = 0.40: {:?} vs natural continuation {:?}",
        b40.point.x,
        cur.x
    );

    // The sweep reports the fold and writes both branches.
    let out = out_dir("pw_r_b");
    let (msg, csv) = run_sweep("pw", &settings("pw", grid), &out, None);
    let line = msg
        .lines()
        .find(|l| l.starts_with("fold at R_B = "))
        .unwrap_or_else(|| panic!("no fold line in {msg}"));
    let v: f64 = line.trim_start_matches("fold at R_B = ").parse().unwrap();
    assert!((v - fold.value).abs() < 1e-9, "{line}");
    assert_eq!(msg.lines().filter(|l| l.starts_with("fold at")).count(), 1);
    let folds = gaitlab::study::read_manifest(&out).unwrap().folds;
    assert!(
        folds.len() == 1 && (folds[0] - fold.value).abs() < 1e-12,
        "manifest folds {folds:?}"
    );
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let on = |branch: &str, stable: &str| {
        rows.iter()
            .filter(|r| r[1] == branch && r[4] == stable && r[5] == "2")
            .count()
    };
    // 16 values × 2 steps per branch.
    assert_eq!((on("0", "true"), on("1", "false")), (32, 32), "{csv}");
}

/// Without a fold in range the grid continuation is untouched: pw over mu_B from 2.5 to 5
/// (21 values) gives one branch, no fold, and the gait characteristics of the natural
/// continuation as it was before pseudo-arclength was added.
///
/// References: `gaitlab sweep pw --vary mu_B=2.5:5:21` at commit 205da1e (before this
/// change), sweep.csv columns interleg_angle of steps 1 and 2.
#[test]
fn without_a_fold_results_are_unchanged() {
    let out = out_dir("pw_mu_b");
    let (msg, csv) = run_sweep("pw", &settings("pw", "mu_B=2.5:5:21"), &out, None);
    assert!(!msg.contains("fold at"), "{msg}");
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 42, "21 values × 2 steps");
    assert!(
        rows.iter().all(|r| r[1] == "0" && r[5] == "2"),
        "one branch"
    );
    let reference = [
        ("2.5", 1, 6.429173584825e-1),
        ("2.5", 2, 6.682649201707e-1),
        ("3", 1, 6.578615915525e-1),
        ("3", 2, 6.742418707747e-1),
        ("3.625", 1, 6.729762522467e-1),
        ("3.625", 2, 6.723309350429e-1),
        ("5", 1, 6.875239798183e-1),
        ("5", 2, 6.640884665319e-1),
    ];
    for (v, step, angle) in reference {
        let v: f64 = v.parse().unwrap();
        let r = rows
            .iter()
            .find(|r| (r[0].parse::<f64>().unwrap() - v).abs() < 1e-12 && r[2] == step.to_string())
            .unwrap();
        let a: f64 = r[6].parse().unwrap();
        assert!(
            (a - angle).abs() < 1e-9,
            "mu_B = {v}, step {step}: {a} vs {angle}"
        );
    }
    let (_, c) = continued(&Pw, "mu_B=2.5:5:21");
    assert!(c.folds.is_empty());
    assert!(c.gaits.iter().all(|g| g.len() == 1 && g[0].0 == 0));
}

/// Sharded sweeps recompute the whole continuation, folds included: the merged shards equal
/// the single run.
#[test]
fn shards_of_a_sweep_with_a_fold_merge_to_the_single_run() {
    let s = settings("pw", "R_B=0.40:0.56:17");
    let whole = out_dir("pw_r_b_whole");
    let (msg, csv) = run_sweep("pw", &s, &whole, None);
    let mut dirs = Vec::new();
    for k in 1..=3 {
        let d = out_dir(&format!("pw_r_b_shard{k}"));
        let (m, _) = run_sweep("pw", &s, &d, Some(Shard { k, n: 3 }));
        // Every shard finds the same fold.
        let fold = |t: &str| {
            t.lines()
                .find(|l| l.starts_with("fold at"))
                .map(String::from)
        };
        assert_eq!(fold(&m), fold(&msg));
        dirs.push(d);
    }
    let merged = out_dir("pw_r_b_merged");
    merge_sweeps(&dirs, &merged, &mut Vec::new()).unwrap();
    assert_eq!(read(&merged.join("sweep.csv")), csv);
}

/// A conservative walker, varying its energy parameter itself (E* = λ, ∂P/∂λ = 0): slpw over
/// E from 650 J to 800 J. Going down from the default 710 J, Newton stops converging below
/// 700 J: the branch folds near 696 J. (Past the fold the other side leaves the gait — the
/// stance leg reaches its rest length before touch-down — before it gets back to 700 J, so no
/// branch returns here.)
#[test]
fn slpw_fold_over_the_energy_keeps_the_energy_condition() {
    let (values, c) = continued(&Slpw, "E=650:800:16");
    assert_eq!(c.folds.len(), 1);
    let f = &c.folds[0];
    // Between the last value with a gait (700 J) and the first without (690 J).
    let has = |v: f64| {
        let i = values.iter().position(|x| (x - v).abs() < 1e-9).unwrap();
        !c.gaits[i].is_empty()
    };
    assert!(has(700.0) && !has(690.0));
    assert!(
        f.value > 690.0 && f.value < 700.0,
        "fold at E = {}",
        f.value
    );
    let w = walker_at(&Slpw, "E", f.value);
    // On the energy level of the fold's own parameter value, a gait, multiplier +1 (on the
    // level set).
    let e = energy_at(&w, &f.fixed_point.point);
    assert!(
        (e - f.value).abs() < 1e-9 * f.value,
        "E(x_f) = {e} at E* = {}",
        f.value
    );
    assert!(map_residual(&w, &f.fixed_point) < 1e-8);
    let near_one = real_multipliers(&w, &f.fixed_point)
        .iter()
        .map(|m| (m - 1.0).abs())
        .fold(f64::INFINITY, f64::min);
    assert!(near_one < 1e-6, "|m − 1| = {near_one:e}");
}

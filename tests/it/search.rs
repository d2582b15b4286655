//! The gait search (issue: find the gait the walker actually walks): every periodic gait found
//! and classified, the stable one first, whatever the start; `--from`; determinism.

use crate::common;

use crate::common::walker;
use gaitlab::app::{self, Search, WalkOptions};
use gaitlab::models::simplest::Simplest;

fn gaitlab(args: &[&str]) -> (i32, String, String) {
    common::run_cli(env!("CARGO_BIN_EXE_gaitlab"), args)
}

/// Whether a real multiplier lies beyond +1 (a saddle: the short-period gait's signature).
fn has_real_multiplier_above_one(m: &[(f64, f64)]) -> bool {
    m.iter().any(|(re, im)| im.abs() < 1e-12 && *re > 1.0)
}

fn modulus(m: &[(f64, f64)]) -> f64 {
    m.iter().map(|(a, b)| a.hypot(*b)).fold(0.0, f64::max)
}

/// Garcia, Chatterjee, Ruina & Coleman (1998), J. Biomech. Eng. 120:281, at γ = 0.009: the
/// stable long-period gait (θ, θ̇) = (0.20031090049483, −0.19983247291764) and the unstable
/// short-period gait (0.19393736960624, −0.20386692731962).
const GARCIA_LONG: (f64, f64) = (0.20031090049483, -0.19983247291764);
const GARCIA_SHORT: (f64, f64) = (0.19393736960624, -0.20386692731962);

/// At the paper's slope both gaits are found and classified: the long gait is *the* gait, the
/// short one is among the others with a real multiplier beyond 1.
#[test]
fn both_garcia_gaits_are_found_at_the_papers_slope() {
    let w = walker(Simplest, &[]);
    let (best, others) = app::find_gaits(&w, &WalkOptions::default()).unwrap();
    let x = &best.fixed_point.point.x;
    assert!(best.stable && best.period == 1, "{}", best.method);
    assert!((x[0] - GARCIA_LONG.0).abs() < 1e-7, "theta {}", x[0]);
    assert!((x[2] - GARCIA_LONG.1).abs() < 1e-7, "theta_dot {}", x[2]);
    let short = others
        .iter()
        .find(|g| (g.fixed_point.point.x[0] - GARCIA_SHORT.0).abs() < 1e-7)
        .unwrap_or_else(|| panic!("short gait among {} others", others.len()));
    assert!((short.fixed_point.point.x[2] - GARCIA_SHORT.1).abs() < 1e-7);
    assert!(!short.stable);
    assert!(
        has_real_multiplier_above_one(&short.multipliers),
        "{:?}",
        short.multipliers
    );
}

/// γ = 0.0150 (the case): Newton from the spec's guess reaches the unstable short gait
/// (largest multiplier ≈ 4.8), but the long gait is still stable there (its period doubling is
/// near γ = 0.0151, Garcia et al. 1998 fig. 5); it must be the reported gait.
#[test]
fn the_stable_long_gait_is_reported_at_gamma_0_015() {
    let w = walker(Simplest, &[("gamma", 0.0150)]);
    let guess_only = WalkOptions {
        search: gaitlab::app::SearchSettings {
            strategy: Search::Guess,
            ..Default::default()
        },
        ..Default::default()
    };
    let (best, others) = app::find_gaits(&w, &WalkOptions::default()).unwrap();
    assert!(best.stable, "reported gait: {}", best.method);
    assert_eq!(best.period, 1);
    let m = modulus(&best.multipliers);
    assert!(
        m < 1.0 && m > 0.8,
        "near its flip the long gait is weakly stable: {m}"
    );
    // The long gait takes longer steps than the short one (Garcia's naming).
    let short = others
        .iter()
        .find(|g| g.period == 1 && !g.stable)
        .expect("the short gait is among the others");
    assert!(short.fixed_point.point.x[0] < best.fixed_point.point.x[0]);
    assert!(
        has_real_multiplier_above_one(&short.multipliers),
        "{:?}",
        short.multipliers
    );
    // Found in either order: starting the search at the short gait itself gives the same
    // reported gait.
    let x = &short.fixed_point.point.x;
    let from_short = WalkOptions {
        from: x.iter().copied().enumerate().collect(),
        ..Default::default()
    };
    let (best2, _) = app::find_gaits(&w, &from_short).unwrap();
    assert!(best2.stable);
    for (a, b) in best2
        .fixed_point
        .point
        .x
        .iter()
        .zip(&best.fixed_point.point.x)
    {
        assert!((a - b).abs() < 1e-8, "{a} vs {b}");
    }
    // The single-gait search is still available and is what reached the short gait.
    let g = app::find_gait(&w, &guess_only);
    if let Ok(g) = g {
        eprintln!("--search guess at 0.015: {} ({})", g.stable, g.method);
    }
}

/// The long gait at γ = 0.0150, followed back down to the paper's slope, is Garcia's.
#[test]
fn the_reported_gait_continues_to_garcias_fixed_point() {
    let w = walker(Simplest, &[("gamma", 0.0150)]);
    let (best, _) = app::find_gaits(&w, &WalkOptions::default()).unwrap();
    let mut p = best.fixed_point.point.clone();
    for i in 1..=12 {
        let gamma = 0.0150 + (0.009 - 0.0150) * i as f64 / 12.0;
        let wi = walker(Simplest, &[("gamma", gamma)]);
        let fp = gaitlab_runtime::gait::find_fixed_point(
            &wi,
            &p,
            1,
            &Default::default(),
            &Default::default(),
        )
        .unwrap();
        p = fp.point;
    }
    assert!((p.x[0] - GARCIA_LONG.0).abs() < 1e-7, "theta {}", p.x[0]);
    assert!(
        (p.x[2] - GARCIA_LONG.1).abs() < 1e-7,
        "theta_dot {}",
        p.x[2]
    );
}

#[test]
fn walk_json_lists_the_other_gaits_and_is_deterministic() {
    let args = ["walk", "simplest", "--set", "gamma=0.0150", "--json"];
    let (code, out, err) = gaitlab(&args);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["stable"], true);
    let others = v["other_gaits"].as_array().unwrap();
    assert!(!others.is_empty());
    for o in others {
        let keys: Vec<&str> = o.as_object().unwrap().keys().map(|k| k.as_str()).collect();
        assert_eq!(
            keys,
            [
                "period",
                "stable",
                "floquet",
                "fixed_point",
                "steps",
                "found_by",
                "orbit",
                "floquet_reduced",
                "floquet_removed"
            ]
        );
    }
    assert!(others.iter().any(|o| o["stable"] == false));
    // Same seed, same bytes (the search is sequential; the thread count does not enter).
    let (_, again, _) = gaitlab(&args);
    assert_eq!(out, again);
    let (_, seeded, _) = gaitlab(&[
        "walk",
        "simplest",
        "--set",
        "gamma=0.0150",
        "--json",
        "--seed",
        "1",
    ]);
    assert_eq!(out, seeded);
}

/// `--from` with Garcia's long-gait state (φ = 2θ, φ̇ = θ̇ (1 − cos 2θ) just after heel strike,
/// Garcia et al. 1998 eq. 4) reproduces it as the fixed point.
#[test]
fn walk_from_a_published_state_reproduces_it() {
    let (t, td) = GARCIA_LONG;
    let pd = td * (1.0 - (2.0 * t).cos());
    let froms = [
        format!("theta={t}"),
        format!("phi={}", 2.0 * t),
        format!("theta_dot={td}"),
        format!("phi_dot={pd}"),
    ];
    let mut args = vec!["walk", "simplest", "--json", "--search", "guess"];
    for f in &froms {
        args.push("--from");
        args.push(f);
    }
    let (code, out, err) = gaitlab(&args);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let fp = &v["fixed_point"];
    assert!((fp["theta"].as_f64().unwrap() - t).abs() < 1e-7, "{fp}");
    assert!(
        (fp["theta_dot"].as_f64().unwrap() - td).abs() < 1e-7,
        "{fp}"
    );
    assert!(v["found_by"].as_str().unwrap().contains("the given state"));
}

#[test]
fn from_values_are_validated_like_set() {
    let (code, _, err) = gaitlab(&["walk", "simplest", "--from", "omega=1"]);
    assert_eq!(code, 2);
    assert!(err.contains("omega") && err.contains("theta_dot"), "{err}");
    let (code, _, err) = gaitlab(&["walk", "pw", "--from", "theta1=2kg"]);
    assert_eq!(code, 2);
    assert!(err.contains("not a unit of angle"), "{err}");
    let (code, _, err) = gaitlab(&["simulate", "pw", "--steps", "1", "--from", "theta1"]);
    assert_eq!(code, 2);
    assert!(err.contains("NAME=VALUE"), "{err}");
    // Units convert: 20 deg is the same start as its value in radians.
    let a = gaitlab(&[
        "simulate",
        "pw",
        "--steps",
        "2",
        "--quiet",
        "--from",
        "theta1=-20deg",
    ]);
    let b = gaitlab(&[
        "simulate",
        "pw",
        "--steps",
        "2",
        "--quiet",
        "--from",
        &format!("theta1={}", (-20f64).to_radians()),
    ]);
    assert_eq!(a.0, 0, "{}", a.2);
    assert_eq!(a.1, b.1);
}

/// A start from which the walker falls: exit 3, and the reason.
#[test]
fn a_state_that_falls_says_why() {
    let (code, _, err) = gaitlab(&[
        "simulate",
        "simplest",
        "--steps",
        "5",
        "--from",
        "theta=1.2",
        "--from",
        "theta_dot=2",
    ]);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("fell") || err.contains("did not end"), "{err}");
    let (code, _, err) = gaitlab(&[
        "walk",
        "simplest",
        "--search",
        "guess",
        "--from",
        "theta=1.2",
        "--from",
        "theta_dot=2",
    ]);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("fell") || err.contains("did not end"), "{err}");
}

/// `--section apex` (slip: the scalar `apex = theta1` rising through zero) gives, per step of
/// the orbit, the state with the stance leg vertical.
#[test]
fn walk_reports_the_apex_section() {
    let (code, out, err) = gaitlab(&["walk", "slip", "--json", "--section", "apex"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let s = &v["section"];
    assert_eq!(s["name"], "apex");
    assert_eq!(s["kind"], "scalar");
    let points = s["points"].as_array().unwrap();
    assert_eq!(points.len(), v["steps"].as_array().unwrap().len());
    for (p, leg) in points.iter().zip(["A", "B"]) {
        assert_eq!(p["stance_leg"], leg);
        assert_eq!(p["mode"], "single_support");
        let theta1 = p["state"]["theta1"].as_f64().unwrap();
        assert!(
            theta1.abs() < 1e-9,
            "stance leg vertical: theta1 = {theta1}"
        );
        assert!(p["state"]["theta1_dot"].as_f64().unwrap() > 0.0, "rising");
        let t = p["time"].as_f64().unwrap();
        assert!(t > 0.0 && t < 2.0 * v["steps"][0]["step_time"].as_f64().unwrap());
    }
}

/// `--section heel_strike` (a guard): the state just before the impact, where pw's inter-leg
/// angle −θ₂ is the one `walk` reports for the step.
#[test]
fn walk_reports_a_guard_section_just_before_the_event() {
    let (code, out, err) = gaitlab(&["walk", "pw", "--json", "--section", "heel_strike"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let points = v["section"]["points"].as_array().unwrap();
    assert_eq!(points.len(), 2);
    for (p, s) in points.iter().zip(v["steps"].as_array().unwrap()) {
        let theta2 = p["state"]["theta2"].as_f64().unwrap();
        let interleg = s["interleg_angle"].as_f64().unwrap();
        assert!((theta2 + interleg).abs() < 1e-12, "{theta2} vs {interleg}");
    }
    let (code, _, err) = gaitlab(&["walk", "pw", "--section", "midair"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("midair") && err.contains("heel_strike"),
        "{err}"
    );
}

/// simulate's per-step inter-leg angle is the one `walk` reports (at touchdown, not at the
/// lift-off that ends a slip step).
#[test]
fn simulate_prints_the_interleg_angle_walk_reports() {
    let (code, out, err) = gaitlab(&["walk", "slip", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let walk_deg = v["steps"][0]["interleg_angle"]
        .as_f64()
        .unwrap()
        .to_degrees();
    let mut args = vec![
        "simulate".to_string(),
        "slip".into(),
        "--steps".into(),
        "2".into(),
    ];
    for (k, x) in v["fixed_point"].as_object().unwrap() {
        args.push("--from".into());
        args.push(format!("{k}={}", x.as_f64().unwrap()));
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (code, out, err) = gaitlab(&args);
    assert_eq!(code, 0, "{err}");
    // Table: step, leg, t, step time, interleg [deg], energy.
    let row = out
        .lines()
        .find(|l| l.split_whitespace().next() == Some("1"))
        .unwrap();
    let sim_deg: f64 = row.split_whitespace().nth(4).unwrap().parse().unwrap();
    assert!(
        (sim_deg - walk_deg).abs() < 1e-3,
        "simulate {sim_deg} vs walk {walk_deg}"
    );
}

/// On level ground the passive walker has only neutrally stable orbits with sub-millimetre
/// steps (about 1.3 mm on a 1 m leg): periodic, but not walking. They are reported as no gait,
/// exit 3, with the step length and the walker's size in the reason.
#[test]
fn level_ground_micro_steps_are_not_a_gait() {
    let (code, out, err) = gaitlab(&["walk", "pw", "--set", "gamma=0"]);
    assert_eq!(code, 3, "stdout: {out}\nstderr: {err}");
    assert!(err.contains("does not walk"), "{err}");
    assert!(
        err.contains("from the stance contact to the centre of mass"),
        "{err}"
    );
    assert!(out.is_empty(), "{out}");
}

/// A shallow slope still walks: the simplest walker at γ = 0.0005 takes steps of about
/// 2 sin(0.95 γ^(1/3)) ≈ 0.15 leg lengths (Garcia et al. 1998's scaling θ* ≈ 0.95 γ^(1/3)),
/// far above the 1 % bound.
#[test]
fn a_shallow_slope_still_walks() {
    let (code, out, err) = gaitlab(&["walk", "simplest", "--set", "gamma=0.0005", "--json"]);
    assert_eq!(code, 0, "stderr: {err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let step = v["steps"][0]["step_length"].as_f64().unwrap();
    assert!(step > 0.1 && step < 0.2, "step length {step}");
}

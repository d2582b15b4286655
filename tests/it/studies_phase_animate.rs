//! `gaitlab phase` and `gaitlab animate`: the phase portrait's geometry and window, and the
//! animation's frames.

use std::path::{Path, PathBuf};

use gaitlab::app::WalkOptions;
use gaitlab::study::StudyCtx;
use gaitlab::study::animate::{self, AnimateSettings};
use gaitlab::study::phase::{self, PhaseSettings};

fn out_dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("phase_animate_{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn ctx(out: &Path) -> StudyCtx {
    StudyCtx {
        out: out.to_path_buf(),
        seed: 1,
        shard: None,
        progress: false,
    }
}

fn sets(s: &[&str]) -> Vec<String> {
    s.iter().map(|x| x.to_string()).collect()
}

#[derive(Debug, Clone)]
struct Row {
    t: f64,
    leg: String,
    stance: bool,
    angle: f64,
    rate: f64,
    length: f64,
    step: usize,
}

/// Runs `phase` and parses its CSV.
fn run_phase(spec: &str, set: &[&str], periods: usize) -> (PathBuf, Vec<Row>) {
    let dir = out_dir(&format!("{spec}_{}_{periods}", set.join("_")));
    let s = PhaseSettings {
        sets: sets(set),
        periods,
        ..PhaseSettings::default()
    };
    let mut msg = Vec::new();
    phase::phase(spec, &s, &ctx(&dir), &mut msg).unwrap();
    let csv = std::fs::read_to_string(dir.join("phase.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "time,leg,stance,angle,angle_rate,length,step"
    );
    let rows = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 7, "{l}");
            Row {
                t: f[0].parse().unwrap(),
                leg: f[1].into(),
                stance: f[2].parse().unwrap(),
                angle: f[3].parse().unwrap(),
                rate: f[4].parse().unwrap(),
                length: f[5].parse().unwrap(),
                step: f[6].parse().unwrap(),
            }
        })
        .collect();
    (dir, rows)
}

/// Step times of the periodic gait (from `walk --json`).
fn step_times(spec: &str, set: &[&str]) -> Vec<f64> {
    let mut buf = Vec::new();
    gaitlab::commands::walk(
        spec,
        &sets(set),
        &[],
        None,
        &WalkOptions::default(),
        true,
        &mut buf,
    )
    .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&buf).unwrap();
    v["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["step_time"].as_f64().unwrap())
        .collect()
}

fn leg<'a>(rows: &'a [Row], name: &str) -> Vec<&'a Row> {
    rows.iter().filter(|r| r.leg == name).collect()
}

/// Pairs of consecutive rows of one leg at the same time: the two sides of an event.
fn jumps<'a>(rows: &[&'a Row]) -> Vec<(&'a Row, &'a Row)> {
    rows.windows(2)
        .filter(|w| w[0].t == w[1].t)
        .map(|w| (w[0], w[1]))
        .collect()
}

#[test]
fn pw_phase_covers_one_stride_from_the_touchdown_of_leg_a() {
    let (dir, rows) = run_phase("pw", &[], 1);
    let times = step_times("pw", &[]);
    // Period 1: the stride is two steps (the two-step characteristics of `walk`).
    assert_eq!(times.len(), 2);
    let stride: f64 = times.iter().sum();
    let t_last = rows.iter().map(|r| r.t).fold(0.0, f64::max);
    assert!((t_last - stride).abs() < 1e-6, "{t_last} vs {stride}");
    assert_eq!(rows.first().unwrap().t, 0.0);
    let a = leg(&rows, "A");
    let b = leg(&rows, "B");
    // Leg A starts its stance at t = 0 (its touchdown) and ends the stride swinging; B the
    // other way round; each leg is in stance for exactly one step.
    assert!(a.first().unwrap().stance && !a.last().unwrap().stance);
    assert!(!b.first().unwrap().stance && b.last().unwrap().stance);
    let a_stance_end = a
        .iter()
        .filter(|r| r.stance)
        .map(|r| r.t)
        .fold(0.0, f64::max);
    assert!((a_stance_end - times[0]).abs() < 1e-6);
    assert!(a.iter().filter(|r| r.stance).all(|r| r.step == 1));
    assert!(a.iter().filter(|r| !r.stance).all(|r| r.step == 2));
    // One heel strike inside the window (at the end of step 1): for each leg the angle is
    // continuous and the rate jumps.
    for l in [&a, &b] {
        let j = jumps(l);
        assert_eq!(j.len(), 1);
        let (before, after) = j[0];
        assert!((before.t - times[0]).abs() < 1e-6);
        assert!((before.angle - after.angle).abs() < 1e-12);
        assert!(
            (before.rate - after.rate).abs() > 0.05,
            "{before:?} {after:?}"
        );
        assert_ne!(before.stance, after.stance);
    }
    // Rolling feet of equal radii: both foot centres at height R and legs of equal length at
    // heel strike, so the leg angles are symmetric about the slope normal.
    let (a0, _) = jumps(&a)[0];
    let (b0, _) = jumps(&b)[0];
    assert!(
        (a0.angle + b0.angle).abs() < 1e-6,
        "{} {}",
        a0.angle,
        b0.angle
    );
    // Rigid legs: the length is L = 1 throughout (hip to the lowest point of the foot).
    assert!(rows.iter().all(|r| (r.length - 1.0).abs() < 1e-9));
    // The stance leg swings forward: its angle grows from negative to positive.
    let sa: Vec<&&Row> = a.iter().filter(|r| r.stance).collect();
    assert!(sa.first().unwrap().angle < -0.1 && sa.last().unwrap().angle > 0.1);
    assert!(sa.windows(2).all(|w| w[1].angle >= w[0].angle));
    // Outputs.
    let svg = std::fs::read_to_string(dir.join("phase.svg")).unwrap();
    for label in ["leg A stance", "leg A swing", "leg B stance", "leg B swing"] {
        assert!(svg.contains(label), "no legend entry {label}");
    }
    assert!(
        !svg.contains("leg length"),
        "rigid legs get no length panel"
    );
    let m = gaitlab::study::read_manifest(&dir).unwrap();
    assert_eq!(m.command, "phase");
    assert_eq!(m.outputs, ["phase.csv", "phase.svg"]);
    assert_eq!(m.settings["periods"], 1);
}

#[test]
fn pw_point_feet_heel_strike_is_symmetric_and_rates_match_the_angles() {
    let (_, rows) = run_phase("pw", &["R_A=0", "R_B=0"], 1);
    let a = leg(&rows, "A");
    let b = leg(&rows, "B");
    let (a0, a1) = jumps(&a)[0];
    let (b0, b1) = jumps(&b)[0];
    // Point feet: both on the ground at heel strike, the legs of equal length: stance angle =
    // −swing angle, before and after the impact.
    assert!(a0.stance && !b0.stance);
    assert!(
        (a0.angle + b0.angle).abs() < 1e-6,
        "{} {}",
        a0.angle,
        b0.angle
    );
    assert!((a1.angle + b1.angle).abs() < 1e-6);
    // The rates (from the point Jacobians) agree with central differences of the angles on
    // the uniform grid, away from the events.
    let mut checked = 0;
    for l in [&a, &b] {
        for w in l.windows(3) {
            if w[0].t == w[1].t || w[1].t == w[2].t || w[0].stance != w[2].stance {
                continue;
            }
            let (h0, h1) = (w[1].t - w[0].t, w[2].t - w[1].t);
            if (h0 - h1).abs() > 1e-9 {
                continue;
            }
            let fd = (w[2].angle - w[0].angle) / (h0 + h1);
            assert!(
                (fd - w[1].rate).abs() < 1e-4 * (1.0 + w[1].rate.abs()),
                "t = {}: {fd} vs {}",
                w[1].t,
                w[1].rate
            );
            checked += 1;
        }
    }
    assert!(checked > 1000, "{checked}");
}

#[test]
fn pw_two_periods_double_the_window() {
    let (_, one) = run_phase("pw", &[], 1);
    let (_, two) = run_phase("pw", &[], 2);
    let end = |r: &[Row]| r.iter().map(|r| r.t).fold(0.0, f64::max);
    assert!((end(&two) - 2.0 * end(&one)).abs() < 1e-6);
    assert_eq!(two.iter().map(|r| r.step).max(), Some(4));
    // Periodic: the second stride repeats the first.
    let t1 = end(&one);
    let first = one.iter().find(|r| r.leg == "A" && r.t > 0.3).unwrap();
    let again = two
        .iter()
        .filter(|r| r.leg == "A")
        .min_by(|x, y| {
            (x.t - first.t - t1)
                .abs()
                .partial_cmp(&(y.t - first.t - t1).abs())
                .unwrap()
        })
        .unwrap();
    assert!((again.t - first.t - t1).abs() < 1e-2);
    assert!((again.angle - first.angle).abs() < 1e-2);
}

#[test]
fn slpw_stance_leg_is_compressed_and_the_swing_spring_locked() {
    let (dir, rows) = run_phase("slpw", &[], 1);
    let l_rest = 1.0;
    let stance_min = rows
        .iter()
        .filter(|r| r.stance)
        .map(|r| r.length)
        .fold(f64::INFINITY, f64::min);
    assert!(stance_min < l_rest - 0.01, "{stance_min}");
    // The swing leg's spring is locked at its rest length (r2 = 0).
    let swing: Vec<&Row> = rows.iter().filter(|r| !r.stance).collect();
    assert!(!swing.is_empty());
    assert!(swing.iter().all(|r| (r.length - l_rest).abs() < 1e-9));
    // Double support at the start of the window: leg A has just touched down, B still stands.
    let t0: Vec<&Row> = rows.iter().filter(|r| r.t == 0.0).collect();
    assert!(t0.iter().any(|r| r.leg == "A" && r.stance));
    assert!(t0.iter().any(|r| r.leg == "B" && r.stance));
    // A touches down at its rest length.
    assert!((t0.iter().find(|r| r.leg == "A").unwrap().length - l_rest).abs() < 1e-9);
    let svg = std::fs::read_to_string(dir.join("phase.svg")).unwrap();
    assert!(svg.contains("leg length"));
}

#[test]
fn slip_shows_only_legs_on_the_ground() {
    let (_, rows) = run_phase("slip", &[], 1);
    // SLIP's swing leg is not modelled in single support: every row is a leg on the ground.
    assert!(rows.iter().all(|r| r.stance));
    // Both legs appear, and in double support both at once.
    let times_a: Vec<f64> = leg(&rows, "A").iter().map(|r| r.t).collect();
    let both = leg(&rows, "B")
        .iter()
        .filter(|r| times_a.contains(&r.t))
        .count();
    assert!(both > 10, "{both}");
    assert!(!times_a.is_empty() && both < times_a.len());
    // The front leg lands at its touch-down angle alpha = 20 deg ahead: angle −alpha.
    let a0 = leg(&rows, "A")[0];
    assert!((a0.angle + 20f64.to_radians()).abs() < 1e-9, "{}", a0.angle);
}

#[test]
fn simplest_angles_are_clockwise_positive() {
    let (_, rows) = run_phase("simplest", &[], 1);
    // Garcia's theta is counterclockwise; the phase portrait measures clockwise (hip ahead of
    // the foot positive), so the stance leg angle goes from negative to positive.
    let a: Vec<&Row> = leg(&rows, "A").into_iter().filter(|r| r.stance).collect();
    assert!(a.first().unwrap().angle < -0.1 && a.last().unwrap().angle > 0.1);
    let (a0, _) = jumps(&leg(&rows, "A"))[0];
    let (b0, _) = jumps(&leg(&rows, "B"))[0];
    assert!((a0.angle + b0.angle).abs() < 1e-6);
}

fn settings(file: &Path, steps: usize, fps: f64) -> AnimateSettings {
    AnimateSettings {
        sets: vec![],
        tol: 1e-10,
        steps,
        fps,
        file: file.to_path_buf(),
    }
}

#[test]
fn pw_animation_frames() {
    let dir = out_dir("animate_pw");
    let file = dir.join("walk.svg");
    let s = settings(&file, 4, 25.0);
    let poses = animate::poses("pw", &s).unwrap();
    let times = step_times("pw", &[]);
    let total = 2.0 * times.iter().sum::<f64>();
    // Frames uniformly in time at 25 fps over the four steps.
    assert_eq!(poses.len(), (total * 25.0).floor() as usize + 1);
    for (k, p) in poses.iter().enumerate() {
        assert!((p.t - k as f64 / 25.0).abs() < 1e-12);
    }
    // The hip moves forward monotonically.
    assert!(poses.windows(2).all(|w| w[1].hip.0 > w[0].hip.0));
    let advance = poses.last().unwrap().hip.0 - poses[0].hip.0;
    assert!(advance > 1.5, "{advance}");
    // The stance feet alternate A, B, A, B and stand on the ground (the swing foot may dip
    // below it at mid-swing: the spec ignores foot scuffing).
    let mut order = vec![];
    for p in &poses {
        if order.last() != Some(&p.stance_leg) {
            order.push(p.stance_leg);
        }
        let st = p.legs[p.stance_leg].as_ref().unwrap();
        assert!(st.stance && st.contact.1.abs() < 1e-9, "{:?}", st.contact);
        let sw = p.legs[1 - p.stance_leg].as_ref().unwrap();
        assert!(!sw.stance);
        // Roller feet: the centre is R = 0.3 above the contact point, and the leg is L = 1.
        for l in [st, sw] {
            assert!((l.foot_centre.1 - l.contact.1 - 0.3).abs() < 1e-12);
            let len = (p.hip.0 - l.foot_end.0).hypot(p.hip.1 - l.foot_end.1);
            assert!((len - 1.0).abs() < 1e-9);
            assert!(l.mass.is_some());
        }
    }
    assert_eq!(order, [0, 1, 0, 1]);
    // The drawing: two legs with a 12-segment foot arc each, two masses, a contact, the hip.
    let frames = animate::frames(&poses);
    assert_eq!(frames.len(), poses.len());
    assert_eq!(frames[0].lines.len(), 2 * 13);
    assert_eq!(frames[0].dots.len(), 4);
    // The SVG has one group per frame, and a manifest next to it.
    let mut msg = Vec::new();
    animate::animate("pw", &s, &mut msg).unwrap();
    let svg = std::fs::read_to_string(&file).unwrap();
    assert_eq!(svg.matches(r#"<g class="frame""#).count(), poses.len());
    let m: gaitlab::study::Manifest =
        serde_json::from_str(&std::fs::read_to_string(dir.join("walk.svg.manifest.json")).unwrap())
            .unwrap();
    assert_eq!(m.command, "animate");
    assert_eq!(m.outputs, ["walk.svg"]);
    assert_eq!(m.settings["steps"], 4);
}

#[test]
fn slip_animation_hides_the_locked_swing_leg() {
    let dir = out_dir("animate_slip");
    let s = settings(&dir.join("slip.svg"), 2, 50.0);
    let poses = animate::poses("slip", &s).unwrap();
    let single = poses
        .iter()
        .filter(|p| p.legs.iter().flatten().count() == 1);
    let double = poses
        .iter()
        .filter(|p| p.legs.iter().flatten().count() == 2);
    assert!(single.count() > 10);
    // In double support both feet are on the ground (the rolling constraint holds).
    let mut n = 0;
    for p in double {
        for l in p.legs.iter().flatten() {
            assert!(l.stance && l.contact.1.abs() < 1e-6, "{:?}", l.contact);
            assert!(l.mass.is_none());
        }
        n += 1;
    }
    assert!(n > 3, "{n}");
    assert!(poses.windows(2).all(|w| w[1].hip.0 > w[0].hip.0));
}

#[test]
fn gif_animation_decodes() {
    let dir = out_dir("animate_gif");
    let file = dir.join("walk.gif");
    let s = settings(&file, 1, 10.0);
    let n = animate::poses("compass", &s).unwrap().len();
    animate::animate("compass", &s, &mut Vec::new()).unwrap();
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::Indexed);
    let mut dec = opts.read_info(std::fs::File::open(&file).unwrap()).unwrap();
    let mut frames = 0;
    while let Some(f) = dec.read_next_frame().unwrap() {
        assert_eq!(f.delay, 10); // centiseconds at 10 fps
        frames += 1;
    }
    assert_eq!(frames, n);
    assert!(dir.join("walk.gif.manifest.json").exists());
}

#[test]
fn bad_settings_are_refused() {
    let dir = out_dir("animate_bad");
    let mut s = settings(&dir.join("walk.svg"), 0, 25.0);
    assert!(animate::poses("pw", &s).is_err());
    s.steps = 1;
    s.fps = 0.0;
    assert!(animate::poses("pw", &s).is_err());
    s.fps = 25.0;
    s.file = dir.join("walk.png");
    assert!(animate::animate("pw", &s, &mut Vec::new()).is_err());
    let p = PhaseSettings {
        periods: 0,
        ..PhaseSettings::default()
    };
    assert!(phase::phase("pw", &p, &ctx(&dir), &mut Vec::new()).is_err());
}

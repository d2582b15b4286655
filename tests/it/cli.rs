//! The command line: the JSON contract of `walk`, the CSV of `simulate`, and clear failures.

use crate::common;

use std::process::Command;

fn gaitlab(args: &[&str]) -> (i32, String, String) {
    common::run_cli(env!("CARGO_BIN_EXE_gaitlab"), args)
}

#[test]
fn walk_json_is_one_object_with_the_documented_keys() {
    let (code, out, err) = gaitlab(&["walk", "specs/pw.toml", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value =
        serde_json::from_str(&out).expect("stdout is exactly one JSON document");
    let o = v.as_object().unwrap();
    let keys: Vec<&str> = o.keys().map(|k| k.as_str()).collect();
    assert_eq!(
        keys,
        [
            "model",
            "parameters",
            "period",
            "stable",
            "floquet",
            "fixed_point",
            "steps",
            "found_by",
            "orbit",
            "floquet_reduced",
            "floquet_removed",
            "other_gaits"
        ]
    );
    assert_eq!(o["model"], "pw");
    let params: Vec<&str> = o["parameters"]
        .as_object()
        .unwrap()
        .keys()
        .map(|k| k.as_str())
        .collect();
    assert_eq!(
        params,
        [
            "L", "M", "mu_A", "mu_B", "beta_A", "beta_B", "R_A", "R_B", "gamma", "g"
        ]
    );
    assert_eq!(o["parameters"]["M"], 80.0);
    assert_eq!(o["period"], 1);
    assert_eq!(o["stable"], true);
    for m in o["floquet"].as_array().unwrap() {
        assert_eq!(m.as_array().unwrap().len(), 2);
    }
    let fp: Vec<&str> = o["fixed_point"]
        .as_object()
        .unwrap()
        .keys()
        .map(|k| k.as_str())
        .collect();
    assert_eq!(fp, ["theta1", "theta2", "theta1_dot", "theta2_dot"]);
    let steps = o["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 2);
    for (s, leg) in steps.iter().zip(["A", "B"]) {
        let keys: Vec<&str> = s.as_object().unwrap().keys().map(|k| k.as_str()).collect();
        assert_eq!(
            keys,
            [
                "stance_leg",
                "interleg_angle",
                "step_time",
                "stance_time",
                "step_length",
                "speed",
                "energy_loss_fraction"
            ]
        );
        assert_eq!(s["stance_leg"], leg);
        let (len, t, v) = (
            s["step_length"].as_f64().unwrap(),
            s["step_time"].as_f64().unwrap(),
            s["speed"].as_f64().unwrap(),
        );
        assert!(
            (v - len / t).abs() < 1e-12,
            "speed = step length / step time"
        );
        assert!(
            s["energy_loss_fraction"].as_f64().unwrap() > 0.0
                && s["energy_loss_fraction"].as_f64().unwrap() < 1.0
        );
    }
}

#[test]
fn set_accepts_units_and_unequal_legs_give_a_two_step_gait() {
    let (_, a, _) = gaitlab(&["walk", "pw", "--json"]);
    let (code, b, err) = gaitlab(&[
        "walk",
        "pw",
        "--json",
        "--set",
        "gamma=2deg",
        "--set",
        "L=100cm",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(a, b, "2 deg and 100 cm are the defaults");
    let (code, out, err) = gaitlab(&["walk", "pw", "--json", "--set", "mu_B=4.5"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["period"], 2);
    assert_ne!(v["steps"][0]["step_time"], v["steps"][1]["step_time"]);
}

#[test]
fn bad_input_fails_clearly() {
    let (code, _, err) = gaitlab(&["walk", "pw", "--set", "mu_C=3"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("no parameter `mu_C`") && err.contains("mu_A"),
        "{err}"
    );
    let (code, _, err) = gaitlab(&["walk", "pw", "--set", "M=-5"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("total mass must be positive") && err.contains("M = -5"),
        "{err}"
    );
    let (code, _, err) = gaitlab(&["walk", "pw", "--set", "R_B=1.5"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("R_B = 1.5") && err.contains("smaller than the leg length"),
        "{err}"
    );
    let (code, _, err) = gaitlab(&["walk", "pw", "--set", "gamma=2kg"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("gamma") && err.contains("not a unit of angle"),
        "{err}"
    );
    let (code, _, err) = gaitlab(&["walk", "specs/nope.toml"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("not compiled into this gaitlab") && err.contains("cargo build"),
        "{err}"
    );
}

/// A path that names no file is an error, not the bundled spec of the same name; `--threads`
/// is bounded (docs/limits.md).
#[test]
fn a_missing_spec_file_and_too_many_threads_are_errors() {
    for arg in ["/nonexistent/dir/pw.toml", "../pw.toml"] {
        let (code, _, err) = gaitlab(&["equations", arg]);
        assert_eq!(code, 2, "{arg}: {err}");
        assert!(err.contains("no such spec file"), "{err}");
    }
    let (code, _, err) = gaitlab(&[
        "sweep",
        "pw",
        "--vary",
        "gamma=1deg:2deg:3",
        "--out",
        "/tmp/gaitlab-threads-test",
        "--threads",
        "3000",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--threads 3000"), "{err}");
}

#[test]
fn a_walker_that_falls_says_so() {
    let (code, _, err) = gaitlab(&["simulate", "pw", "--steps", "30", "--set", "gamma=0.2"]);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("fell") || err.contains("did not end"), "{err}");
}

#[test]
fn a_changed_spec_is_not_silently_used() {
    let dir = std::env::temp_dir().join(format!("gaitlab-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/specs/pw.toml")).unwrap();
    let path = dir.join("pw.toml");
    std::fs::write(&path, text.replace("value = 80.0", "value = 81.0")).unwrap();
    let (code, _, err) = gaitlab(&["walk", path.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("has changed since gaitlab was built"), "{err}");
    std::fs::write(&path, &text).unwrap();
    let (code, _, err) = gaitlab(&["walk", path.to_str().unwrap(), "--json"]);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(code, 0, "the unchanged spec is the bundled one: {err}");
}

#[test]
fn simulate_writes_a_time_series() {
    let path = std::env::temp_dir().join(format!("gaitlab-sim-{}.csv", std::process::id()));
    let (code, out, err) = gaitlab(&[
        "simulate",
        "compass",
        "--steps",
        "3",
        "--csv",
        path.to_str().unwrap(),
        "--dt",
        "0.01",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        out.lines()
            .filter(|l| l.trim_start().starts_with(char::is_numeric))
            .count(),
        3,
        "{out}"
    );
    let csv = std::fs::read_to_string(&path).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "time,theta1,theta2,x,y,theta1_dot,theta2_dot,x_dot,y_dot,kinetic_energy,potential_energy,total_energy,stance_leg,step,mode"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(rows.len() > 150, "three steps of ~0.73 s at 0.01 s");
    let t: Vec<f64> = rows.iter().map(|r| r[0].parse().unwrap()).collect();
    assert!(
        t.windows(2).all(|w| (w[1] - w[0] - 0.01).abs() < 1e-9),
        "uniform sampling"
    );
    assert_eq!(rows[0][12], "A");
    assert!(rows.iter().any(|r| r[12] == "B"));
    // Energy is constant within a step and drops at each heel strike.
    let e: Vec<f64> = rows.iter().map(|r| r[11].parse().unwrap()).collect();
    let steps: Vec<usize> = rows.iter().map(|r| r[13].parse().unwrap()).collect();
    for w in 1..e.len() {
        if steps[w] == steps[w - 1] {
            assert!(
                (e[w] - e[w - 1]).abs() < 1e-8 * e[w].abs(),
                "energy within step {}",
                steps[w]
            );
        } else {
            assert!(e[w] < e[w - 1], "heel strike loses energy");
        }
    }
    let _ = std::fs::remove_file(&path);
}

#[test]
fn equations_and_check() {
    let (code, out, _) = gaitlab(&["equations", "pw"]);
    assert_eq!(code, 0);
    assert!(out.contains("## Mass matrix") && out.contains("Christoffel"));
    // The simplified entry of issue 11: M_θ2θ2 = m₂ (L − a₂)².
    let (code, tex, err) = gaitlab(&["equations", "pw", "--latex"]);
    assert_eq!(code, 0, "{err}");
    assert!(tex.contains("\\subsection*{Mass matrix"), "{tex}");
    assert!(
        !tex.contains("$$") && !tex.contains("## "),
        "LaTeX, not Markdown"
    );
    let (code, same, _) = gaitlab(&["equations", "pw", "--format", "latex"]);
    assert_eq!((code, same), (0, tex));
    let (code, text, err) = gaitlab(&["equations", "pw", "--format", "text"]);
    assert_eq!(code, 0, "{err}");
    assert!(text.contains("M_(θ₂,θ₂) = m₂ (L - a₂)²"), "{text}");
    assert!(!text.contains('\\') && !text.contains('$'), "plain text");
    let (code, _, err) = gaitlab(&["equations", "pw", "--format", "pdf"]);
    assert_eq!(code, 2);
    assert!(err.contains("--format"), "{err}");
    let (code, out, _) = gaitlab(&["check", "specs/simplest.toml"]);
    assert_eq!(code, 0);
    assert!(out.contains("ok"));
    let bad = std::env::temp_dir().join(format!("bad_{}.toml", std::process::id()));
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/specs/compass.toml"))
        .unwrap();
    let name = bad.file_stem().unwrap().to_str().unwrap().to_string();
    std::fs::write(
        &bad,
        text.replace("name = \"compass\"", &format!("name = \"{name}\""))
            .replace("mass = \"mH\"", "mass = \"mHH\""),
    )
    .unwrap();
    let (code, _, err) = gaitlab(&["check", bad.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("bodies.hip.mass")
            && err.contains("unknown symbol `mHH`")
            && err.contains("did you mean `mH`"),
        "{err}"
    );
    let _ = std::fs::remove_file(&bad);
}

#[test]
fn ctrl_c_keeps_what_is_done() {
    // A basin far too large to finish in the half second before the interrupt.
    let out = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli_interrupted");
    let _ = std::fs::remove_dir_all(&out);
    let child = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .args([
            "basin",
            "pw",
            "--grid",
            "theta1=-0.6:-0.1:1000",
            "--grid",
            "theta1_dot=0.6:2.0:1000",
            "--out",
        ])
        .arg(&out)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(500));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let res = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&res.stderr);
    assert_eq!(res.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["complete"], false);
    assert_eq!(manifest["total_tasks"], 1_000_000);
    let csv = std::fs::read_to_string(out.join("basin.csv")).unwrap();
    let done = csv
        .lines()
        .skip(1)
        .filter(|l| l.contains(",converges,") || l.contains(",falls,") || l.contains(",wanders,"))
        .count();
    assert!(done > 0 && done < 1_000_000, "{done} cells done");
}

/// The help text of the top level and of every subcommand, as committed snapshots: a changed
/// flag, default or description shows in review (`cargo insta review` after an intended change).
#[test]
fn help_texts_are_snapshotted() {
    let (code, top, err) = gaitlab(&["--help"]);
    assert_eq!(code, 0, "{err}");
    insta::assert_snapshot!("help", top);
    // The subcommands, as the top-level help lists them.
    let subcommands: Vec<String> = top
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next().map(String::from))
        .filter(|c| c != "help")
        .collect();
    assert!(subcommands.len() >= 15, "{subcommands:?}");
    for sub in &subcommands {
        let (code, help, err) = gaitlab(&[sub, "--help"]);
        assert_eq!(code, 0, "{sub}: {err}");
        insta::assert_snapshot!(format!("help_{sub}"), help);
    }
}

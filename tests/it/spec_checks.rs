//! `gaitlab check` warnings (docs/spec.md 7.1) and the stale-build guard of a model given by
//! name (docs/spec.md 1).

use std::path::{Path, PathBuf};
use std::process::Command;

use gaitlab::app::{self, AppError};

use crate::common;

fn gaitlab(args: &[&str]) -> (i32, String, String) {
    common::run_cli(env!("CARGO_BIN_EXE_gaitlab"), args)
}

fn spec_text(name: &str) -> String {
    common::read(&Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("specs/{name}.toml")))
}

/// A fresh directory `CARGO_TARGET_TMPDIR/spec_checks/<name>`, created.
fn dir(name: &str) -> PathBuf {
    let d = common::fresh_dir("spec_checks", name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn check_prints_warnings_and_deny_warnings_fails() {
    let d = dir("warnings");
    let spec = d.join("compass.toml");
    // An unused parameter: one warning.
    let text = spec_text("compass").replacen(
        "[derived]\n",
        "k = { value = 1.0, unit = \"1\", doc = \"forgotten\" }\n\n[derived]\n",
        1,
    );
    std::fs::write(&spec, &text).unwrap();
    let line = text[..text.find("k = { value").unwrap()]
        .matches('\n')
        .count()
        + 1;
    let (code, out, err) = gaitlab(&["check", spec.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains(": ok") && out.contains(", 1 warning"), "{out}");
    let expected = format!(
        "gaitlab: {}:{line}:1: warning: key `parameters.k`: parameter `k` is used by no expression",
        spec.display()
    );
    assert!(
        err.starts_with(&expected),
        "{err}\nshould start with\n{expected}"
    );
    let (code, out, err) = gaitlab(&["check", "--deny-warnings", spec.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(out.is_empty(), "{out}");
    assert!(err.contains(&expected), "{err}");
    assert!(
        err.contains("1 warning (printed above), and --deny-warnings"),
        "{err}"
    );
    // --json: the warnings as a list, with their kind, key and place.
    let (code, out, err) = gaitlab(&["check", "--json", spec.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["model"], "compass");
    assert_eq!(v["parameters"], 7);
    let w = v["warnings"].as_array().unwrap();
    assert_eq!(w.len(), 1, "{out}");
    assert_eq!(w[0]["kind"], "unused_parameter");
    assert_eq!(w[0]["key"], "parameters.k");
    assert_eq!(w[0]["line"], line);
    assert!(w[0]["message"].as_str().unwrap().contains("parameter `k`"));
    let (code, out, _) = gaitlab(&["check", "--json", "specs/compass.toml"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["warnings"].as_array().map(Vec::len), Some(0));
    // Without warnings, --deny-warnings passes and the output is as before.
    let (code, out, err) = gaitlab(&["check", "--deny-warnings", "specs/compass.toml"]);
    assert_eq!((code, err.as_str()), (0, ""));
    assert!(out.trim_end().ends_with("modes"), "{out}");
}

#[test]
fn a_model_given_by_name_is_refused_when_its_spec_changed() {
    let d = dir("stale");
    let text = spec_text("pw");
    // The unchanged source: the compiled model is used.
    std::fs::write(d.join("pw.toml"), &text).unwrap();
    assert_eq!(app::resolve_spec_in("pw", &d).unwrap(), "pw");
    // An edited source: refused, naming the model and the file.
    std::fs::write(
        d.join("pw.toml"),
        text.replace("value = 80.0", "value = 81.0"),
    )
    .unwrap();
    match app::resolve_spec_in("pw", &d) {
        Err(e @ AppError::BundledSpecChanged { .. }) => {
            let shown = e.to_string();
            assert!(
                shown.contains("`pw` was built from")
                    && shown.contains("pw.toml")
                    && shown.contains("cargo build"),
                "{shown}"
            );
            assert_eq!(e.exit_code(), 2);
        }
        other => panic!("expected BundledSpecChanged, got {other:?}"),
    }
    // Other models, and a directory without the source (an installed gaitlab), run.
    assert_eq!(app::resolve_spec_in("compass", &d).unwrap(), "compass");
    assert_eq!(app::resolve_spec_in("pw", &d.join("none")).unwrap(), "pw");
    // The CLI reads the directory from GAITLAB_SPEC_DIR.
    let out = Command::new(env!("CARGO_BIN_EXE_gaitlab"))
        .args(["walk", "pw", "--search", "guess"])
        .env(app::SPEC_DIR_VAR, &d)
        .output()
        .unwrap();
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("`pw` was built from") && err.contains("has changed since"),
        "{err}"
    );
}

#[test]
fn the_built_spec_directory_is_this_checkout() {
    // Without GAITLAB_SPEC_DIR, names are compared with the specs/ the build derived.
    assert_eq!(
        Path::new(app::BUILT_SPEC_DIR),
        Path::new(env!("CARGO_MANIFEST_DIR")).join("specs")
    );
    for name in app::bundled() {
        assert_eq!(
            app::resolve_spec_in(name, Path::new(app::BUILT_SPEC_DIR)).unwrap(),
            name
        );
    }
}

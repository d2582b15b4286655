//! Warnings of valid specs (`Model::warnings`, docs/spec.md 7.1): each test starts from the
//! bundled compass spec, which has none (asserted), and introduces exactly one probable
//! mistake, which must give exactly one warning of its kind, at its key and line.

use std::path::{Path, PathBuf};

use gaitlab_codegen::{Model, Warning, WarningKind, resolve_text};

const COMPASS: &str = include_str!("../../specs/compass.toml");

fn path() -> PathBuf {
    PathBuf::from("specs/compass.toml")
}

fn ok(text: &str) -> Model {
    resolve_text(&path(), text)
        .unwrap_or_else(|e| panic!("spec should resolve, but: {e}\n--- spec ---\n{text}"))
}

/// `base` with the unique occurrence of `from` replaced by `to`.
fn edit(base: &str, from: &str, to: &str) -> String {
    assert_eq!(base.matches(from).count(), 1, "`{from}` must occur once");
    base.replacen(from, to, 1)
}

/// 1-based line of the unique occurrence of `needle`.
fn line(text: &str, needle: &str) -> usize {
    assert_eq!(
        text.matches(needle).count(),
        1,
        "`{needle}` must occur once"
    );
    text[..text.find(needle).unwrap()].matches('\n').count() + 1
}

/// The single warning of `text`, checked against its key, line and printed form.
fn one(text: &str, key: &str, at: &str) -> Warning {
    let m = ok(text);
    assert_eq!(
        m.warnings.len(),
        1,
        "expected one warning: {:#?}",
        m.warnings
    );
    let w = m.warnings[0].clone();
    assert_eq!(w.key, key, "{w}");
    assert_eq!(w.location.line, line(text, at), "{w}");
    assert_eq!(w.file, path());
    let shown = w.to_string();
    let prefix = format!(
        "specs/compass.toml:{}:{}: warning: key `{key}`: ",
        w.location.line, w.location.column
    );
    assert!(
        shown.starts_with(&prefix),
        "`{shown}` should start with `{prefix}`"
    );
    assert!(shown.ends_with(&w.kind.to_string()), "{shown}");
    w
}

#[test]
fn the_bundled_specs_have_no_warnings() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../specs");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).expect("specs/ is readable") {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let m = gaitlab_codegen::load(&p).unwrap_or_else(|e| panic!("{e}"));
            let keys: Vec<&str> = m.warnings.iter().map(|w| w.key.as_str()).collect();
            // slip's `front_lift_off` starts at zero by design and says so
            // (`starts_at_zero = true`): no bundled spec warns.
            let known: &[&str] = &[];
            assert_eq!(keys, known, "{}: {:#?}", p.display(), m.warnings);
            n += 1;
        }
    }
    assert!(n >= 5, "found {n} specs in {}", dir.display());
}

#[test]
fn a_relabelling_that_leaves_a_freed_coordinate_unmapped() {
    let text = edit(COMPASS, "map.theta2 = \"-theta2\"\n", "");
    let w = one(&text, "resets.heel_strike.map", "map.theta1 = ");
    assert_eq!(
        w.kind,
        WarningKind::UnmappedCoordinate {
            reset: "heel_strike".into(),
            coordinate: "theta2".into(),
            mode: "single_support".into(),
        }
    );
    assert!(w.to_string().contains("map.theta2 = \"theta2\""), "{w}");
    // Mapping it to itself says that keeping it is meant; a `set` assigns it too.
    assert!(
        ok(&edit(
            COMPASS,
            "map.theta2 = \"-theta2\"",
            "map.theta2 = \"theta2\""
        ))
        .warnings
        .is_empty()
    );
    let set = edit(
        &text,
        "impact = \"plastic\"",
        "set.theta2 = \"-theta2\"\nimpact = \"plastic\"",
    );
    assert!(ok(&set).warnings.is_empty());
}

#[test]
fn a_coordinate_that_never_changes() {
    let text = edit(
        COMPASS,
        "y      = { unit = \"m\",   doc = \"stance foot position normal to the slope\" }\n",
        "y      = { unit = \"m\",   doc = \"stance foot position normal to the slope\" }\nz = { unit = \"m\", doc = \"forgotten\" }\n",
    );
    let text = edit(
        &text,
        "locked = [\"x\", \"y\"]",
        "locked = [\"x\", \"y\", \"z\"]",
    );
    let w = one(&text, "coordinates.z", "z = { unit");
    assert_eq!(
        w.kind,
        WarningKind::NeverFreed {
            coordinate: "z".into()
        }
    );
    // x and y are locked in every mode too, but the reset maps them: no warning (the base).
}

#[test]
fn a_body_that_does_not_move() {
    let text = edit(
        COMPASS,
        "leg_2 = { mass = \"m\",  frame = \"swing\",  at = [\"0\", \"a\"] }\n",
        "leg_2 = { mass = \"m\",  frame = \"swing\",  at = [\"0\", \"a\"] }\nballast = { mass = \"m\", x = \"L\", y = \"a\" }\n",
    );
    let w = one(&text, "bodies.ballast", "ballast = ");
    assert_eq!(
        w.kind,
        WarningKind::StaticBody {
            body: "ballast".into()
        }
    );
}

#[test]
fn a_parameter_no_expression_uses() {
    let k = "k = { value = 1.0, unit = \"1\", doc = \"forgotten\" }\n";
    let text = edit(COMPASS, "[derived]\n", &format!("{k}\n[derived]\n"));
    let w = one(&text, "parameters.k", "k = { value");
    assert_eq!(
        w.kind,
        WarningKind::UnusedParameter {
            parameter: "k".into()
        }
    );
    // A check alone does not use it.
    let checked =
        format!("{text}\n[[checks]]\nrequire = \"k > 0\"\nmessage = \"k must be positive\"\n");
    assert_eq!(ok(&checked).warnings.len(), 1);
}

/// A guard `split` of single_support on `theta2` (it fails the walk when it rises through 0).
fn with_split_guard(text: &str) -> String {
    edit(
        text,
        "[[modes.guards]]\nname = \"fall\"",
        "[[modes.guards]]\nname = \"split\"\nwhen = \"theta2\"\ndirection = \"rising\"\nfail = \"the legs crossed\"\n\n[[modes.guards]]\nname = \"fall\"",
    )
}

#[test]
fn a_guard_the_reset_leaves_at_zero() {
    // The base with the guard: after the heel-strike map, theta2 is -theta2 (not zero).
    assert!(ok(&with_split_guard(COMPASS)).warnings.is_empty());
    // With the legs put together by the map, `split` is zero after every heel strike, and
    // so is `heel_strike` (the new swing foot is the new stance foot, on the surface).
    let text = with_split_guard(&edit(
        COMPASS,
        "map.theta2 = \"-theta2\"",
        "map.theta2 = \"theta2 - theta2\"",
    ));
    let m = ok(&text);
    let kinds: Vec<&WarningKind> = m.warnings.iter().map(|w| &w.kind).collect();
    let zero = |guard: &str| WarningKind::GuardZeroAtStart {
        mode: "single_support".into(),
        guard: guard.into(),
        from: "single_support.heel_strike".into(),
    };
    assert_eq!(
        kinds,
        [&zero("heel_strike"), &zero("split")],
        "{:#?}",
        m.warnings
    );
    assert_eq!(m.warnings[1].key, "modes[0].guards[1].when");
    assert_eq!(
        m.warnings[1].location.line,
        line(&text, "when = \"theta2\"")
    );
    // `starts_at_zero = true` says that it is meant.
    let meant = edit(
        &text,
        "name = \"split\"\n",
        "name = \"split\"\nstarts_at_zero = true\n",
    );
    assert_eq!(ok(&meant).warnings.len(), 1);
}

#[test]
fn a_guard_on_the_surface_of_the_guard_that_fired() {
    // The stance foot's height after heel strike is the swing foot's height before it: zero.
    let text = with_split_guard(COMPASS);
    let text = edit(&text, "when = \"theta2\"", "when = \"y\"");
    let w = one(&text, "modes[0].guards[1].when", "when = \"y\"");
    assert_eq!(
        w.kind,
        WarningKind::GuardZeroAtStart {
            mode: "single_support".into(),
            guard: "split".into(),
            from: "single_support.heel_strike".into(),
        }
    );
}

#[test]
fn a_guard_entered_on_its_own_surface() {
    // Without the reset, the mode starts where its heel-strike guard just fired.
    let text = edit(COMPASS, "reset = \"heel_strike\"\n", "");
    let w = one(
        &text,
        "modes[0].guards[0].when",
        "when = \"swing_contact_y\"",
    );
    assert_eq!(
        w.kind,
        WarningKind::GuardZeroAtStart {
            mode: "single_support".into(),
            guard: "heel_strike".into(),
            from: "single_support.heel_strike".into(),
        }
    );
}

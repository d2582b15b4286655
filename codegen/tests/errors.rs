//! Error reporting of spec validation (`resolve_text`): every fault in a spec must be reported
//! with the file, the exact line (and, inside expressions, the column), a key naming the
//! offending entry, and a message that says what is wrong.
//!
//! Each test starts from a small spec that resolves (asserted in `*_base_resolves`) and
//! introduces exactly one fault with [`edit`], so that the fault alone triggers the error.
//! No symbolic algebra runs here: only `resolve_text`.

use std::path::{Path, PathBuf};

use gaitlab_codegen::{Model, SpecError, resolve_text};
use proptest::prelude::*;

/// The smallest useful spec: a one-mass pendulum with one coordinate, one body and one mode.
const PEND: &str = r#"[model]
name = "pend"
title = "One-mass pendulum"

[parameters]
L = { value = 1.0, unit = "m", doc = "rod length" }
m = { value = 2.0, unit = "kg", doc = "bob mass" }
g = { value = 9.81, unit = "m/s^2", doc = "gravitational acceleration" }

[coordinates]
theta1 = { unit = "rad", doc = "rod angle from the downward vertical" }

[bodies]
bob = { mass = "m", x = "L*sin(theta1)", y = "-L*cos(theta1)" }

[gravity]
g = "g"

[[modes]]
name = "swing"
"#;

/// A small walker with every section that can hold a reference: legs, feet, frames,
/// constraints, points, scalars, guards, resets and a gait.
const WALKER: &str = r#"[model]
name = "walker"
title = "Minimal rolling-foot walker"

[legs]
names = ["A", "B"]
roles = ["1", "2"]
per_leg = []

[parameters]
L = { value = 1.0, unit = "m", doc = "leg length" }
m = { value = 1.0, unit = "kg", doc = "hip mass" }
g = { value = 9.81, unit = "m/s^2", doc = "gravity" }
R = { value = 0.3, unit = "m", doc = "foot radius" }

[coordinates]
theta1 = { unit = "rad", doc = "stance leg angle" }
theta2 = { unit = "rad", doc = "swing leg angle relative to the stance leg" }
x = { unit = "m", doc = "rolling origin along the slope" }
y = { unit = "m", doc = "rolling origin normal to the slope" }

[feet]
round = { shape = "circle", radius = "R" }

[frames]
stance = { rolls = true, foot = "round", angle = "theta1", origin = ["x", "y"] }
swing = { parent = "stance", angle = "theta2", pivot = ["0", "L"], child_pivot = ["0", "L"], foot = "round" }

[bodies]
hip = { mass = "m", frame = "stance", at = ["0", "L"] }

[gravity]
g = "g"

[constraints]
roll = { rolling = "stance" }

[points]
hip = { frame = "stance", at = ["0", "L"] }
stance_contact = { contact = "stance" }
swing_contact = { contact = "swing" }

[scalars]
interleg_angle = { expr = "-theta2", unit = "rad" }

[[modes]]
name = "single_support"
locked = ["x", "y"]

[[modes.guards]]
name = "heel_strike"
when = "swing_contact_y"
direction = "falling"
require = ["theta2 < 0"]
next = "single_support"
reset = "heel_strike"

[[modes]]
name = "rolling"
constraints = ["roll"]

[resets.heel_strike]
impact = "plastic"
swap_legs = true
map.theta1 = "theta1 + theta2"
map.theta2 = "-theta2"

[gait]
start = "single_support"
step_ends = "single_support.heel_strike"
touchdown = "single_support.heel_strike"
max_step_time = 5.0
hip = "hip"
stance_contact = "stance_contact"
swing_contact = "swing_contact"
interleg_angle = "interleg_angle"
guess = { theta1 = -0.3, theta2 = 0.6, theta1_dot = 1.0, theta2_dot = -0.7, x = 0.0, y = 0.0 }
"#;

// ------------------------------------------------------------------------------------------
// Helpers
// ------------------------------------------------------------------------------------------

/// The path a spec named `name` is checked under (the model name must match the file stem).
fn path(name: &str) -> PathBuf {
    PathBuf::from(format!("specs/{name}.toml"))
}

fn resolve(name: &str, text: &str) -> Result<Model, SpecError> {
    resolve_text(&path(name), text)
}

/// Resolves a spec that must be valid.
fn ok(name: &str, text: &str) -> Model {
    resolve(name, text)
        .unwrap_or_else(|e| panic!("spec should resolve, but: {e}\n--- spec ---\n{text}"))
}

/// Resolves a spec that must fail, and checks the printed form of the error: it starts with
/// the spec path, the line and the column, then names the key, then gives the message.
fn fail(name: &str, text: &str) -> SpecError {
    let e = match resolve(name, text) {
        Ok(_) => panic!("spec should not resolve\n--- spec ---\n{text}"),
        Err(e) => e,
    };
    assert_eq!(e.file, path(name), "error names the wrong file: {e}");
    let shown = e.to_string();
    let prefix = format!(
        "specs/{name}.toml:{}:{}: ",
        e.location.line, e.location.column
    );
    assert!(
        shown.starts_with(&prefix),
        "`{shown}` should start with `{prefix}`"
    );
    if !e.key.is_empty() {
        assert!(
            shown.contains(&format!("key `{}`: ", e.key)),
            "`{shown}` should name the key"
        );
    }
    assert!(
        shown.ends_with(&e.message),
        "`{shown}` should end with the message"
    );
    assert!(
        e.location.line >= 1 && e.location.column >= 1,
        "1-based location expected: {e}"
    );
    e
}

/// `base` with the unique occurrence of `from` replaced by `to` (one fault per test).
fn edit(base: &str, from: &str, to: &str) -> String {
    assert_eq!(
        base.matches(from).count(),
        1,
        "`{from}` must occur exactly once in the base spec"
    );
    base.replacen(from, to, 1)
}

/// 1-based (line, column) of the unique occurrence of `needle` in `text`.
fn pos(text: &str, needle: &str) -> (usize, usize) {
    assert_eq!(
        text.matches(needle).count(),
        1,
        "`{needle}` must occur exactly once"
    );
    let offset = text.find(needle).unwrap();
    let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    (
        text[..offset].matches('\n').count() + 1,
        offset - line_start + 1,
    )
}

/// 1-based (line, column) of `inner` inside the unique occurrence of `needle` in `text`.
fn pos_in(text: &str, needle: &str, inner: &str) -> (usize, usize) {
    let (line, col) = pos(text, needle);
    let within = needle
        .find(inner)
        .unwrap_or_else(|| panic!("`{inner}` is not in `{needle}`"));
    assert!(
        !needle[..within].contains('\n'),
        "`{inner}` must be on the first line of `{needle}`"
    );
    (line, col + within)
}

/// Line of the unique occurrence of `needle`.
fn line(text: &str, needle: &str) -> usize {
    pos(text, needle).0
}

/// Checks line, key and message fragments of an error.
#[track_caller]
fn expect(e: &SpecError, line: usize, key: &str, fragments: &[&str]) {
    assert_eq!(e.location.line, line, "wrong line in: {e}");
    assert_eq!(e.key, key, "wrong key in: {e}");
    for f in fragments {
        assert!(
            e.message.contains(f),
            "message of `{e}` should contain `{f}`"
        );
    }
}

/// Checks line and column of an error.
#[track_caller]
fn expect_at(e: &SpecError, (line, column): (usize, usize)) {
    assert_eq!(
        (e.location.line, e.location.column),
        (line, column),
        "wrong line:column in: {e}"
    );
}

#[test]
fn position_helpers_are_one_based() {
    assert_eq!(pos("ab\ncd = 1\n", "cd"), (2, 1));
    assert_eq!(pos("ab\ncd = 1\n", "1"), (2, 6));
    assert_eq!(pos_in("x\ny = \"a + b\"\n", "y = \"a + b\"", "b"), (2, 10));
}

// ------------------------------------------------------------------------------------------
// The base specs
// ------------------------------------------------------------------------------------------

#[test]
fn pendulum_base_resolves() {
    let m = ok("pend", PEND);
    assert_eq!(m.name, "pend");
    assert_eq!(m.nq(), 1);
    assert_eq!(m.bodies.len(), 1);
    assert_eq!(m.modes.len(), 1);
    assert_eq!(m.bodies[0].mass_key, "bodies.bob.mass");
    assert_eq!(m.bodies[0].mass_line, line(PEND, "bob = {"));
}

#[test]
fn walker_base_resolves() {
    let m = ok("walker", WALKER);
    assert_eq!(m.nq(), 4);
    assert_eq!(m.modes.len(), 2);
    assert_eq!(m.resets.len(), 1);
    let g = m.gait.expect("the walker has a gait");
    assert_eq!(g.guess_q, vec![-0.3, 0.6, 0.0, 0.0]);
    assert_eq!(g.guess_qd, vec![1.0, -0.7, 0.0, 0.0]);
}

// ------------------------------------------------------------------------------------------
// 1. TOML syntax errors
// ------------------------------------------------------------------------------------------

#[test]
fn toml_missing_closing_quote() {
    let text = edit(
        PEND,
        "title = \"One-mass pendulum\"",
        "title = \"One-mass pendulum",
    );
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "title = "),
        "model.title",
        &["TOML", "string"],
    );
}

#[test]
fn toml_missing_closing_bracket_in_inline_array() {
    let text = edit(
        WALKER,
        "hip = { frame = \"stance\", at = [\"0\", \"L\"] }",
        "hip = { frame = \"stance\", at = [\"0\", \"L\" }",
    );
    let e = fail("walker", &text);
    expect(&e, line(&text, "hip = { frame"), "points.hip", &["TOML"]);
}

#[test]
fn toml_missing_closing_bracket_of_table_header() {
    let text = edit(PEND, "[bodies]", "[bodies");
    let e = fail("pend", &text);
    expect(&e, line(&text, "[bodies"), "bodies", &["TOML"]);
}

#[test]
fn toml_unknown_field() {
    let text = edit(
        WALKER,
        "swap_legs = true\n",
        "swap_legs = true\nswap_feet = true\n",
    );
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "swap_feet"),
        "resets.heel_strike.swap_feet",
        &["TOML", "unknown field `swap_feet`", "`swap_legs`"],
    );
}

#[test]
fn toml_wrong_value_type() {
    let text = edit(PEND, "value = 9.81", "value = \"9.81\"");
    let e = fail("pend", &text);
    expect_at(&e, pos(&text, "\"9.81\""));
    expect(
        &e,
        line(&text, "g = { value"),
        "parameters.g",
        &["TOML", "invalid type", "f64"],
    );
}

#[test]
fn toml_missing_required_field() {
    let text = edit(WALKER, "max_step_time = 5.0\n", "");
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "[gait]"),
        "gait",
        &["TOML", "missing field `max_step_time`"],
    );
}

#[test]
fn toml_unclosed_multiline_array_blames_its_own_key() {
    let text = edit(WALKER, "names = [\"A\", \"B\"]", "names = [\"A\", \"B\"");
    let e = fail("walker", &text);
    expect(&e, line(&text, "names = "), "legs.names", &["TOML"]);
}

#[test]
fn toml_errors_name_the_dotted_key() {
    let text = edit(
        PEND,
        "g = { value",
        "m = { value = 3.0, unit = \"kg\", doc = \"again\" }\ng = { value",
    );
    assert_eq!(fail("pend", &text).key, "parameters.m");
    let text = edit(
        WALKER,
        "swap_legs = true\n",
        "swap_legs = true\nswap_feet = true\n",
    );
    assert_eq!(fail("walker", &text).key, "resets.heel_strike.swap_feet");
}

// ------------------------------------------------------------------------------------------
// 2. Unknown symbols in expressions
// ------------------------------------------------------------------------------------------

#[test]
fn unknown_symbol_in_body_position() {
    let text = edit(PEND, "x = \"L*sin(theta1)\"", "x = \"L*sin(thta1)\"");
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "bob = {"),
        "bodies.bob.x",
        &["unknown symbol `thta1`", "did you mean `theta1`?"],
    );
    expect_at(&e, pos_in(&text, "x = \"L*sin(thta1)\"", "thta1"));
}

#[test]
fn unknown_symbol_in_frame_body_position() {
    let text = edit(
        WALKER,
        "at = [\"0\", \"L\"] }\n\n[gravity]",
        "at = [\"0\", \"L + 2*thta2\"] }\n\n[gravity]",
    );
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "hip = { mass"),
        "bodies.hip.at[1]",
        &["unknown symbol `thta2`", "did you mean `theta2`?"],
    );
    expect_at(&e, pos_in(&text, "\"L + 2*thta2\"", "thta2"));
}

#[test]
fn unknown_symbol_in_guard_condition() {
    let text = edit(
        WALKER,
        "require = [\"theta2 < 0\"]",
        "require = [\"theta2 < -tehta1\"]",
    );
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "require = "),
        "modes[0].guards[0].require[0]",
        &["unknown symbol `tehta1`", "did you mean `theta1`?"],
    );
    expect_at(
        &e,
        pos_in(&text, "require = [\"theta2 < -tehta1\"]", "tehta1"),
    );
}

#[test]
fn unknown_symbol_in_reset_map() {
    let text = edit(
        WALKER,
        "map.theta2 = \"-theta2\"",
        "map.theta2 = \"-theta3\"",
    );
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "map.theta2"),
        "resets.heel_strike.map.theta2",
        &["unknown symbol `theta3`", "did you mean"],
    );
    expect_at(&e, pos_in(&text, "map.theta2 = \"-theta3\"", "theta3"));
}

#[test]
fn unknown_symbol_far_from_every_name_has_no_hint() {
    let text = edit(
        PEND,
        "y = \"-L*cos(theta1)\"",
        "y = \"-L*cos(theta1) + zzzzzz\"",
    );
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "bob = {"),
        "bodies.bob.y",
        &["unknown symbol `zzzzzz`"],
    );
    assert!(
        !e.message.contains("did you mean"),
        "no sensible hint exists: {e}"
    );
    expect_at(
        &e,
        pos_in(&text, "y = \"-L*cos(theta1) + zzzzzz\"", "zzzzzz"),
    );
}

#[test]
fn expression_syntax_errors_point_into_the_string() {
    let text = edit(PEND, "x = \"L*sin(theta1)\"", "x = \"L*sin(theta1\"");
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "bob = {"),
        "bodies.bob.x",
        &["expected `,` or `)`", "`sin`"],
    );
    // The parser stops at the end of the expression, just before the closing quote.
    let (l, c) = pos_in(&text, "x = \"L*sin(theta1\"", "theta1");
    expect_at(&e, (l, c + "theta1".len()));

    let text = edit(PEND, "y = \"-L*cos(theta1)\"", "y = \"-L $ cos(theta1)\"");
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "bob = {"),
        "bodies.bob.y",
        &["unexpected character `$`"],
    );
    expect_at(&e, pos_in(&text, "y = \"-L $ cos(theta1)\"", "$"));
}

#[test]
fn comparison_without_operator() {
    let text = edit(
        WALKER,
        "require = [\"theta2 < 0\"]",
        "require = [\"theta2\"]",
    );
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "require = "),
        "modes[0].guards[0].require[0]",
        &["expected a comparison"],
    );
}

#[test]
fn unknown_symbol_column_in_multiline_string() {
    let text = edit(
        PEND,
        "x = \"L*sin(theta1)\"",
        "x = \"\"\"\nL*sin(thta1)\"\"\"",
    );
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "L*sin(thta1)"),
        "bodies.bob.x",
        &["unknown symbol `thta1`"],
    );
    expect_at(&e, pos_in(&text, "L*sin(thta1)", "thta1"));
}

#[test]
fn did_you_mean_hint_is_deterministic() {
    let text = edit(
        WALKER,
        "interleg_angle = { expr = \"-theta2\"",
        "interleg_angle = { expr = \"-theta\"",
    );
    let first = fail("walker", &text).message;
    for _ in 0..50 {
        assert_eq!(fail("walker", &text).message, first);
    }
}

// ------------------------------------------------------------------------------------------
// 3. Duplicate names
// ------------------------------------------------------------------------------------------

#[test]
fn parameter_and_coordinate_with_the_same_name() {
    let text = edit(
        PEND,
        "theta1 = { unit",
        "L = { unit = \"m\", doc = \"a second L\" }\ntheta1 = { unit",
    );
    let e = fail("pend", &text);
    let (pl, pc) = pos(&text, "L = { value");
    let first = format!("already declared as a parameter (line {pl}, column {pc})");
    expect(
        &e,
        line(&text, "L = { unit"),
        "coordinates.L",
        &["duplicate name `L`", &first],
    );
    expect_at(&e, pos(&text, "L = { unit"));
}

#[test]
fn duplicate_key_within_a_table_is_a_toml_error() {
    let text = edit(
        PEND,
        "g = { value",
        "m = { value = 3.0, unit = \"kg\", doc = \"again\" }\ng = { value",
    );
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "m = { value = 3.0"),
        "parameters.m",
        &["TOML", "duplicate key"],
    );
}

#[test]
fn velocity_name_of_a_coordinate_clashes_with_a_parameter() {
    let text = edit(
        PEND,
        "g = { value",
        "theta1_dot = { value = 0.0, unit = \"1\", doc = \"clash\" }\ng = { value",
    );
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "theta1 = { unit"),
        "coordinates.theta1",
        &["duplicate name `theta1_dot`", "parameter"],
    );
}

#[test]
fn duplicate_mode_name() {
    let text = edit(
        PEND,
        "name = \"swing\"\n",
        "name = \"swing\"\n\n[[modes]]\nname = \"swing\"\n",
    );
    let e = fail("pend", &text);
    let second = text.rfind("name = \"swing\"").unwrap();
    let l = text[..second].matches('\n').count() + 1;
    expect(
        &e,
        l,
        "modes[1].name",
        &["duplicate name `swing`", "a mode"],
    );
}

#[test]
fn duplicate_guard_in_a_mode() {
    let text = edit(
        WALKER,
        "[[modes]]\nname = \"rolling\"",
        "[[modes.guards]]\nname = \"heel_strike\"\nwhen = \"hip_y\"\ndirection = \"falling\"\nfail = \"fell\"\n\n[[modes]]\nname = \"rolling\"",
    );
    let e = fail("walker", &text);
    let second = text.rfind("name = \"heel_strike\"").unwrap();
    let l = text[..second].matches('\n').count() + 1;
    expect(
        &e,
        l,
        "modes[0].guards[1].name",
        &["duplicate guard `heel_strike`", "`single_support`"],
    );
}

#[test]
fn duplicate_function_argument() {
    let text = edit(
        PEND,
        "[bodies]",
        "[functions]\nfirst = { args = [\"u\", \"u\"], expr = \"u\" }\n\n[bodies]",
    );
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "first = {"),
        "functions.first.args",
        &["`u`"],
    );
}

// ------------------------------------------------------------------------------------------
// 4. Masses must be positive
// ------------------------------------------------------------------------------------------

#[test]
fn negative_mass_from_a_parameter_default() {
    let text = edit(PEND, "m = { value = 2.0", "m = { value = -5");
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "bob = {"),
        "bodies.bob.mass",
        &["mass of body `bob` is -5", "must be positive"],
    );
    expect_at(&e, pos_in(&text, "bob = { mass = \"m\"", "\"m\""));
}

#[test]
fn zero_mass_expression() {
    let text = edit(PEND, "mass = \"m\"", "mass = \"m - 2\"");
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "bob = {"),
        "bodies.bob.mass",
        &["mass of body `bob` is 0", "must be positive"],
    );
}

#[test]
fn infinite_mass_expression() {
    let text = edit(PEND, "mass = \"m\"", "mass = \"1/(m - 2)\"");
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "bob = {"),
        "bodies.bob.mass",
        &["is inf", "must be positive"],
    );
}

#[test]
fn mass_negative_for_the_other_leg_assignment() {
    let legs = edit(WALKER, "per_leg = []", "per_leg = [\"k\"]");
    let legs = edit(
        &legs,
        "R = { value",
        "k_A = { value = 1.0, unit = \"1\", doc = \"leg A factor\" }\nk_B = { value = 1.0, unit = \"1\", doc = \"leg B factor\" }\nR = { value",
    );
    let legs = edit(&legs, "mass = \"m\"", "mass = \"m*k_1\"");
    ok("walker", &legs);
    // Only with leg B in stance (the second leg assignment) is the mass negative.
    let text = edit(&legs, "k_B = { value = 1.0", "k_B = { value = -1.0");
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "hip = { mass"),
        "bodies.hip.mass",
        &["mass of body `hip` is -1", "must be positive"],
    );
}

#[test]
fn derived_parameter_not_finite_at_the_defaults() {
    let text = edit(
        PEND,
        "[coordinates]",
        "[derived]\nk = { expr = \"1/(m - 2)\" }\n\n[coordinates]",
    );
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "k = { expr"),
        "derived.k",
        &["derived parameter `k` is inf"],
    );
}

#[test]
fn negative_inertia() {
    let text = edit(
        PEND,
        "mass = \"m\"",
        "mass = \"m\", inertia = \"-m\", angle = \"theta1\"",
    );
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "bob = {"),
        "bodies.bob.inertia",
        &["inertia"],
    );
}

// ------------------------------------------------------------------------------------------
// 5. Missing coordinates
// ------------------------------------------------------------------------------------------

#[test]
fn no_coordinates_section() {
    let text = edit(
        PEND,
        "[coordinates]\ntheta1 = { unit = \"rad\", doc = \"rod angle from the downward vertical\" }\n",
        "",
    );
    let e = fail("pend", &text);
    // Reported at the model name: there is no [coordinates] line to point at.
    expect(
        &e,
        line(&text, "name = \"pend\""),
        "coordinates",
        &["no [coordinates]", "at least one"],
    );
}

#[test]
fn no_bodies_and_no_modes() {
    let text = edit(
        PEND,
        "bob = { mass = \"m\", x = \"L*sin(theta1)\", y = \"-L*cos(theta1)\" }\n",
        "",
    );
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "name = \"pend\""),
        "bodies",
        &["no [bodies]"],
    );
    let text = edit(PEND, "[[modes]]\nname = \"swing\"\n", "");
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "name = \"pend\""),
        "modes",
        &["no [[modes]]"],
    );
}

#[test]
fn gait_guess_missing_a_free_coordinate() {
    let text = edit(WALKER, "theta1_dot = 1.0, ", "");
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "guess = "),
        "gait.guess",
        &["missing coordinate `theta1_dot`", "mode `single_support`"],
    );

    let text = edit(WALKER, "theta2 = 0.6, ", "");
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "guess = "),
        "gait.guess",
        &["missing coordinate `theta2`"],
    );
}

#[test]
fn gait_guess_may_omit_locked_coordinates() {
    // x and y are locked in the start mode: they need no guess.
    ok("walker", &edit(WALKER, ", x = 0.0, y = 0.0 }", " }"));
}

#[test]
fn gait_guess_missing_coordinate_points_at_guess() {
    let text = edit(WALKER, "theta1_dot = 1.0, ", "");
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "guess = "),
        "gait.guess",
        &["missing coordinate `theta1_dot`"],
    );
}

#[test]
fn gait_guess_of_an_unknown_name() {
    let text = edit(WALKER, "x = 0.0, y = 0.0 }", "x = 0.0, y = 0.0, z = 1.0 }");
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "guess = "),
        "gait.guess.z",
        &["`z` is neither a coordinate nor a `<coordinate>_dot` velocity"],
    );
    expect_at(&e, pos(&text, "z = 1.0"));
}

// ------------------------------------------------------------------------------------------
// 6. Functions, arity, and what an expression may depend on
// ------------------------------------------------------------------------------------------

#[test]
fn builtin_called_with_two_arguments() {
    let text = edit(PEND, "x = \"L*sin(theta1)\"", "x = \"L*sin(theta1, L)\"");
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "bob = {"),
        "bodies.bob.x",
        &["`sin` takes 1 argument, 2 given"],
    );
    expect_at(&e, pos_in(&text, "x = \"L*sin(theta1, L)\"", "sin"));
}

#[test]
fn user_function_called_with_too_many_arguments() {
    let text = edit(
        PEND,
        "[bodies]",
        "[functions]\nsq = { args = [\"u\"], expr = \"u*u\" }\n\n[bodies]",
    );
    ok("pend", &text);
    let text = edit(&text, "mass = \"m\"", "mass = \"sq(m, L)\"");
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "bob = {"),
        "bodies.bob.mass",
        &["`sq` takes 1 argument, 2 given"],
    );
    expect_at(&e, pos_in(&text, "mass = \"sq(m, L)\"", "sq"));
}

#[test]
fn undefined_function() {
    let text = edit(PEND, "y = \"-L*cos(theta1)\"", "y = \"-L*sinh(theta1)\"");
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "bob = {"),
        "bodies.bob.y",
        &["undefined function `sinh`"],
    );
    expect_at(&e, pos_in(&text, "y = \"-L*sinh(theta1)\"", "sinh"));
}

#[test]
fn function_used_as_a_symbol() {
    let text = edit(PEND, "y = \"-L*cos(theta1)\"", "y = \"-L*cos\"");
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "bob = {"),
        "bodies.bob.y",
        &["`cos` is a function; call it with arguments"],
    );
}

#[test]
fn undefined_function_hint_names_a_function() {
    let text = edit(WALKER, "expr = \"-theta2\"", "expr = \"-cso(theta2)\"");
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "interleg_angle = {"),
        "scalars.interleg_angle.expr",
        &["undefined function `cso`", "did you mean `cos`?"],
    );
    let text = edit(WALKER, "expr = \"-theta2\"", "expr = \"-sinh(theta2)\"");
    let e = fail("walker", &text);
    assert!(
        !e.message.contains("`swing`"),
        "`swing` is a frame, not a function: {e}"
    );
}

#[test]
fn velocity_in_a_body_position() {
    let text = edit(
        PEND,
        "y = \"-L*cos(theta1)\"",
        "y = \"-L*cos(theta1) + theta1_dot\"",
    );
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "bob = {"),
        "bodies.bob.y",
        &["velocity `theta1_dot` is not allowed here (only positions)"],
    );
    expect_at(
        &e,
        pos_in(&text, "y = \"-L*cos(theta1) + theta1_dot\"", "theta1_dot"),
    );
}

#[test]
fn velocity_through_a_definition_in_a_body_position() {
    let text = edit(
        PEND,
        "[bodies]",
        "[definitions]\nspeed = \"L*theta1_dot\"\n\n[bodies]",
    );
    ok("pend", &text);
    let text = edit(
        &text,
        "x = \"L*sin(theta1)\"",
        "x = \"L*sin(theta1) + speed\"",
    );
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "bob = {"),
        "bodies.bob.x",
        &["`speed` depends on velocity `theta1_dot`"],
    );
    expect_at(&e, pos_in(&text, "x = \"L*sin(theta1) + speed\"", "speed"));
}

#[test]
fn velocity_in_a_constraint() {
    let text = edit(
        WALKER,
        "roll = { rolling = \"stance\" }",
        "roll = { equations = [\"x - theta1_dot\"] }",
    );
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "roll = {"),
        "constraints.roll.equations[0]",
        &["velocity `theta1_dot` is not allowed here"],
    );
}

#[test]
fn coordinate_in_a_mass() {
    let text = edit(PEND, "mass = \"m\"", "mass = \"m*theta1\"");
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "bob = {"),
        "bodies.bob.mass",
        &["coordinate `theta1` is not allowed here (only parameters)"],
    );
    expect_at(&e, pos_in(&text, "mass = \"m*theta1\"", "theta1"));
}

#[test]
fn coordinate_in_a_derived_parameter_is_rejected() {
    let text = edit(
        PEND,
        "[coordinates]",
        "[derived]\nk = { expr = \"L*theta1\" }\n\n[coordinates]",
    );
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "k = { expr"),
        "derived.k.expr",
        &["`theta1`"],
    );
    expect_at(&e, pos_in(&text, "k = { expr = \"L*theta1\"", "theta1"));
}

#[test]
fn coordinate_in_a_derived_parameter_message_says_coordinate() {
    let text = edit(
        PEND,
        "[coordinates]",
        "[derived]\nk = { expr = \"L*theta1\" }\n\n[coordinates]",
    );
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "k = { expr"),
        "derived.k.expr",
        &["coordinate `theta1` is not allowed here"],
    );
}

#[test]
fn velocity_hidden_in_a_user_function_in_a_body_position() {
    let text = edit(
        PEND,
        "[bodies]",
        "[functions]\nf = { args = [\"u\"], expr = \"u*theta1_dot\" }\n\n[bodies]",
    );
    let text = edit(
        &text,
        "x = \"L*sin(theta1)\"",
        "x = \"L*sin(theta1) + f(1)\"",
    );
    let e = fail("pend", &text);
    expect(&e, line(&text, "bob = {"), "bodies.bob.x", &["velocit"]);
}

#[test]
fn coordinate_hidden_in_a_user_function_in_constants() {
    let funcs = edit(
        PEND,
        "[bodies]",
        "[functions]\nf = { args = [\"u\"], expr = \"u*theta1\" }\n\n[bodies]",
    );
    let text = edit(&funcs, "g = \"g\"", "g = \"f(g)\"");
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "g = \"f(g)\""),
        "gravity.g",
        &["coordinate"],
    );
    let text = edit(&funcs, "mass = \"m\"", "mass = \"f(m)\"");
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "bob = {"),
        "bodies.bob.mass",
        &["coordinate `theta1`", "not allowed"],
    );
}

// ------------------------------------------------------------------------------------------
// 7. Names that cannot become Rust identifiers
// ------------------------------------------------------------------------------------------

fn with_parameter(name: &str) -> String {
    edit(
        PEND,
        "g = { value",
        &format!("{name} = {{ value = 1.0, unit = \"1\", doc = \"extra\" }}\ng = {{ value"),
    )
}

fn with_coordinate(name: &str) -> String {
    edit(
        PEND,
        "theta1 = { unit",
        &format!("{name} = {{ unit = \"rad\", doc = \"extra\" }}\ntheta1 = {{ unit"),
    )
}

#[test]
fn rust_keyword_as_a_name() {
    for (kw, text, key) in [
        ("type", with_parameter("type"), "parameters.type"),
        ("fn", with_coordinate("fn"), "coordinates.fn"),
        ("gen", with_parameter("gen"), "parameters.gen"),
    ] {
        let e = fail("pend", &text);
        let at = format!("{kw} = {{");
        expect(
            &e,
            line(&text, &at),
            key,
            &[&format!("`{kw}` is a Rust keyword")],
        );
        expect_at(&e, pos(&text, &at));
    }
}

#[test]
fn invalid_names() {
    for (name, key) in [
        ("a-b", "parameters.a-b"),
        ("2x", "parameters.2x"),
        ("_x", "parameters._x"),
    ] {
        let text = with_parameter(name);
        let e = fail("pend", &text);
        expect(
            &e,
            line(&text, &format!("{name} = {{")),
            key,
            &[&format!("`{name}` is not a valid name")],
        );
    }
    let text = with_coordinate("\"θ\"");
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "\"θ\" = {"),
        "coordinates.θ",
        &["`θ` is not a valid name"],
    );
}

#[test]
fn reserved_coordinate_names() {
    for name in ["q", "qd", "S", "out"] {
        let text = with_coordinate(name);
        let e = fail("pend", &text);
        expect(
            &e,
            line(&text, &format!("{name} = {{")),
            &format!("coordinates.{name}"),
            &[&format!(
                "`{name}` is reserved by the generated code and cannot name a coordinate"
            )],
        );
    }
    let text = with_coordinate("t1");
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "t1 = {"),
        "coordinates.t1",
        &["`t1` is reserved for generated temporaries"],
    );
}

#[test]
fn reserved_parameter_names() {
    for name in ["p", "legs"] {
        let text = with_parameter(name);
        let e = fail("pend", &text);
        expect(
            &e,
            line(&text, &format!("{name} = {{")),
            &format!("parameters.{name}"),
            &[&format!(
                "`{name}` is reserved by the generated code and cannot name a parameter"
            )],
        );
    }
    for name in ["pi", "t", "sin"] {
        let text = with_parameter(name);
        let e = fail("pend", &text);
        expect(
            &e,
            line(&text, &format!("{name} = {{")),
            &format!("parameters.{name}"),
            &[&format!("`{name}` is reserved by gaitlab")],
        );
    }
}

#[test]
fn model_name_must_match_the_file_name() {
    let text = edit(PEND, "name = \"pend\"", "name = \"pendulum\"");
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "name = \"pendulum\""),
        "model.name",
        &["`pendulum` must match the file name `pend.toml`"],
    );
}

#[test]
fn names_that_shadow_generated_items() {
    for name in ["NQ", "NP", "INFO", "LegAssignment", "None", "Some"] {
        let text = with_parameter(name);
        let e = fail("pend", &text);
        expect(
            &e,
            line(&text, &format!("{name} = {{")),
            &format!("parameters.{name}"),
            &[&format!("`{name}`")],
        );
    }
}

// ------------------------------------------------------------------------------------------
// 8. References, directions, impact laws and foot shapes
// ------------------------------------------------------------------------------------------

#[test]
fn unknown_mode_in_a_guard() {
    let text = edit(
        WALKER,
        "next = \"single_support\"",
        "next = \"single_suport\"",
    );
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "next = "),
        "modes[0].guards[0].next",
        &["unknown mode `single_suport`"],
    );
    expect_at(&e, pos(&text, "\"single_suport\""));
}

#[test]
fn unknown_mode_in_the_gait() {
    let text = edit(
        WALKER,
        "start = \"single_support\"",
        "start = \"double_support\"",
    );
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "start = "),
        "gait.start",
        &["unknown mode `double_support`"],
    );
    let text = edit(
        WALKER,
        "step_ends = \"single_support.heel_strike\"",
        "step_ends = \"single_support.heel\"",
    );
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "step_ends = "),
        "gait.step_ends",
        &["mode `single_support` has no guard `heel`"],
    );
}

#[test]
fn unknown_reset() {
    let text = edit(WALKER, "reset = \"heel_strike\"", "reset = \"heelstrike\"");
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "reset = "),
        "modes[0].guards[0].reset",
        &["unknown reset `heelstrike`"],
    );
    expect_at(&e, pos(&text, "\"heelstrike\""));
}

#[test]
fn unknown_constraint() {
    let text = edit(
        WALKER,
        "constraints = [\"roll\"]",
        "constraints = [\"rol\"]",
    );
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "constraints = "),
        "modes[1].constraints",
        &["unknown constraint `rol`"],
    );
    expect_at(&e, pos(&text, "\"rol\""));
    let text = edit(
        WALKER,
        "impact = \"plastic\"",
        "impact = \"plastic\"\ncontact = [\"slide\"]",
    );
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "contact = ["),
        "resets.heel_strike.contact",
        &["unknown constraint `slide`"],
    );
}

#[test]
fn unknown_frame() {
    let text = edit(
        WALKER,
        "frame = \"stance\", at = [\"0\", \"L\"] }\n\n[gravity]",
        "frame = \"stanse\", at = [\"0\", \"L\"] }\n\n[gravity]",
    );
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "hip = { mass"),
        "bodies.hip.frame",
        &["unknown frame `stanse`", "did you mean `stance`?"],
    );
    expect_at(&e, pos(&text, "\"stanse\""));
    let text = edit(WALKER, "parent = \"stance\"", "parent = \"stanse\"");
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "swing = {"),
        "frames.swing.parent",
        &["unknown frame `stanse`"],
    );
    let text = edit(WALKER, "rolling = \"stance\"", "rolling = \"stanse\"");
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "roll = {"),
        "constraints.roll.rolling",
        &["unknown frame `stanse`"],
    );
    let text = edit(
        WALKER,
        "stance_contact = { contact = \"stance\" }",
        "stance_contact = { contact = \"stanse\" }",
    );
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "stance_contact = {"),
        "points.stance_contact.contact",
        &["unknown frame `stanse`"],
    );
}

#[test]
fn unknown_foot_point_and_coordinate() {
    let text = edit(WALKER, "foot = \"round\", angle", "foot = \"rund\", angle");
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "stance = {"),
        "frames.stance.foot",
        &["unknown foot `rund`"],
    );
    let text = edit(WALKER, "hip = \"hip\"", "hip = \"hips\"");
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "hip = \"hips\""),
        "gait.hip",
        &["unknown point `hips`"],
    );
    let text = edit(WALKER, "locked = [\"x\", \"y\"]", "locked = [\"x\", \"z\"]");
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "locked = "),
        "modes[0].locked",
        &["`z` is not a coordinate"],
    );
    expect_at(&e, pos(&text, "\"z\""));
}

#[test]
fn bad_direction() {
    let text = edit(WALKER, "direction = \"falling\"", "direction = \"down\"");
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "direction = "),
        "modes[0].guards[0].direction",
        &[
            "unknown direction `down`",
            "`rising`, `falling` or `either`",
        ],
    );
    expect_at(&e, pos(&text, "\"down\""));
}

#[test]
fn bad_impact_law() {
    let text = edit(WALKER, "impact = \"plastic\"", "impact = \"elastic\"");
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "impact = "),
        "resets.heel_strike.impact",
        &[
            "unknown impact law `elastic`",
            "`none`, `plastic` or `energy_conserving`",
        ],
    );
    expect_at(&e, pos(&text, "\"elastic\""));
}

#[test]
fn energy_conserving_impact_needs_push_off() {
    let with = edit(
        WALKER,
        "impact = \"plastic\"",
        "impact = \"energy_conserving\"\npush_off = \"theta1\"",
    );
    ok("walker", &with);
    let text = edit(
        WALKER,
        "impact = \"plastic\"",
        "impact = \"energy_conserving\"",
    );
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "impact = "),
        "resets.heel_strike.impact",
        &["energy-conserving impact needs `push_off`"],
    );
    let text = edit(&with, "push_off = \"theta1\"", "push_off = \"theta\"");
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "push_off = "),
        "resets.heel_strike.push_off",
        &["`theta` is not a coordinate"],
    );
}

#[test]
fn unknown_foot_shape() {
    let text = edit(WALKER, "shape = \"circle\"", "shape = \"ellipse\"");
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "round = {"),
        "feet.round.shape",
        &[
            "unknown foot shape `ellipse`",
            "`point`, `circle` or `curve`",
        ],
    );
    expect_at(&e, pos(&text, "\"ellipse\""));
}

#[test]
fn circular_foot_needs_a_radius() {
    let text = edit(
        WALKER,
        "round = { shape = \"circle\", radius = \"R\" }",
        "round = { shape = \"circle\" }",
    );
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "round = {"),
        "feet.round",
        &["circular foot needs `radius`"],
    );
}

#[test]
fn guard_needs_next_or_fail() {
    let text = edit(WALKER, "next = \"single_support\"\n", "");
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "[[modes.guards]]"),
        "modes[0].guards[0]",
        &["exactly one of `next`", "`fail`"],
    );
}

#[test]
fn per_leg_parameter_needs_both_legs() {
    let text = edit(WALKER, "per_leg = []", "per_leg = [\"k\"]");
    let text = edit(
        &text,
        "R = { value",
        "k_A = { value = 1.0, unit = \"1\", doc = \"leg A factor\" }\nR = { value",
    );
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "per_leg = "),
        "legs.per_leg",
        &["needs a parameter `k_B`"],
    );
}

#[test]
fn swap_legs_without_legs_points_at_swap_legs() {
    let text = edit(
        WALKER,
        "[legs]\nnames = [\"A\", \"B\"]\nroles = [\"1\", \"2\"]\nper_leg = []\n",
        "",
    );
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "swap_legs = "),
        "resets.heel_strike.swap_legs",
        &["needs a [legs] section"],
    );
}

// ------------------------------------------------------------------------------------------
// 9. The bundled specs
// ------------------------------------------------------------------------------------------

fn specs_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../specs")
}

#[test]
fn every_bundled_spec_resolves() {
    let mut names = Vec::new();
    for entry in std::fs::read_dir(specs_dir()).expect("specs/ is readable") {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "toml") {
            let text = std::fs::read_to_string(&p).unwrap();
            let m = resolve_text(&p, &text)
                .unwrap_or_else(|e| panic!("bundled spec does not resolve: {e}"));
            assert_eq!(m.file, p);
            assert!(
                m.nq() >= 1 && !m.bodies.is_empty() && !m.modes.is_empty(),
                "{}",
                p.display()
            );
            names.push(m.name);
        }
    }
    names.sort();
    for n in ["compass", "pw", "simplest"] {
        assert!(
            names.iter().any(|x| x == n),
            "specs/{n}.toml is missing: found {names:?}"
        );
    }
}

// ------------------------------------------------------------------------------------------
// 10. Robustness: arbitrary input never panics, and errors always have a location
// ------------------------------------------------------------------------------------------

const BUNDLED: [(&str, &str); 3] = [
    ("pw", include_str!("../../specs/pw.toml")),
    ("compass", include_str!("../../specs/compass.toml")),
    ("simplest", include_str!("../../specs/simplest.toml")),
];

/// Resolves `text` (must not panic) and checks that any error points inside the text.
fn check_robust(name: &str, text: &str) -> Result<(), TestCaseError> {
    if let Err(e) = resolve(name, text) {
        let lines = text.split('\n').count();
        prop_assert!(e.location.line >= 1, "line 0 in `{}`", e);
        prop_assert!(
            e.location.line <= lines,
            "line {} beyond the {} lines of the text: {}",
            e.location.line,
            lines,
            e
        );
        prop_assert!(e.location.column >= 1, "column 0 in `{}`", e);
        prop_assert!(!e.message.is_empty(), "empty message in `{}`", e);
        let _ = e.to_string();
    }
    Ok(())
}

/// Characters that matter to TOML and to expressions, plus some that do not.
fn mutation_char() -> impl Strategy<Value = char> {
    prop_oneof![
        4 => proptest::sample::select(vec![
            '"', '\'', '[', ']', '{', '}', '=', ',', '.', '\n', '#', '(', ')', '*', '/', '^', '-', '+', '<', '>',
            ' ', '_', '0', '1', '9', 'e', 'x', 'q', 't', '\\', '\t',
        ]),
        1 => any::<char>(),
    ]
}

/// 256 cases unless `PROPTEST_CASES` says otherwise; failures are not persisted to files.
fn config() -> ProptestConfig {
    ProptestConfig {
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mutated_specs_never_panic(
        which in 0..BUNDLED.len(),
        edits in proptest::collection::vec((any::<proptest::sample::Index>(), mutation_char()), 1..6),
    ) {
        let (name, text) = BUNDLED[which];
        let mut chars: Vec<char> = text.chars().collect();
        for (i, c) in &edits {
            let i = i.index(chars.len());
            chars[i] = *c;
        }
        check_robust(name, &chars.into_iter().collect::<String>())?;
    }

    #[test]
    fn truncated_specs_never_panic(which in 0..BUNDLED.len(), cut in any::<proptest::sample::Index>()) {
        let (name, text) = BUNDLED[which];
        let chars: Vec<char> = text.chars().collect();
        let n = cut.index(chars.len() + 1);
        check_robust(name, &chars[..n].iter().collect::<String>())?;
    }

    #[test]
    fn shuffled_lines_never_panic(
        which in 0..BUNDLED.len(),
        ops in proptest::collection::vec((any::<proptest::sample::Index>(), any::<proptest::sample::Index>(), 0..3u8), 1..4),
    ) {
        // Deleting, duplicating and moving lines yields mostly well-formed TOML with semantic
        // faults (duplicates, dangling references), reaching deep into the resolver.
        let (name, text) = BUNDLED[which];
        let mut lines: Vec<&str> = text.lines().collect();
        for (a, b, op) in &ops {
            let (a, b) = (a.index(lines.len()), b.index(lines.len()));
            match op {
                0 => { lines.remove(a); }
                1 => { let l = lines[a]; lines.insert(b, l); }
                _ => lines.swap(a, b),
            }
            if lines.is_empty() { break; }
        }
        check_robust(name, &lines.join("\n"))?;
    }

    #[test]
    fn garbage_never_panics(text in "\\PC{0,300}") {
        check_robust("pend", &text)?;
    }

    #[test]
    fn garbage_expressions_never_panic(expr in "[a-z_0-9+*/^(),. <>=-]{0,40}") {
        let text = PEND.replacen("\"L*sin(theta1)\"", &format!("\"{expr}\""), 1);
        check_robust("pend", &text)?;
    }
}

/// Set in the child process of [`deeply_nested_expression_does_not_overflow_the_stack`].
const DEEP_CHILD: &str = "GAITLAB_CODEGEN_ERRORS_DEEP_CHILD";

#[test]
fn deeply_nested_expression_does_not_overflow_the_stack() {
    // A stack overflow aborts the whole process, so the resolution runs in a child process.
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "deep_nesting_child",
            "--exact",
            "--ignored",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(DEEP_CHILD, "1")
        .output()
        .expect("the test binary can be run");
    assert!(
        out.status.success(),
        "child failed ({}):\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
#[ignore = "helper of `deeply_nested_expression_does_not_overflow_the_stack`; does nothing on its own"]
fn deep_nesting_child() {
    if std::env::var_os(DEEP_CHILD).is_none() {
        return;
    }
    let n = 100_000;
    let deep = format!("{}m{}", "(".repeat(n), ")".repeat(n));
    let text = edit(PEND, "mass = \"m\"", &format!("mass = \"{deep}\""));
    if let Err(e) = resolve("pend", &text) {
        assert_eq!(e.location.line, line(PEND, "bob = {"), "{e}");
    }
}

// ------------------------------------------------------------------------------------------
// Hostile and careless input (issue 10): bounded size and depth, no exponential substitution,
// every expression and check evaluated at the defaults, no colliding generated names, columns
// through string escapes. Each test uses the exact input class of the issue.
// ------------------------------------------------------------------------------------------

/// Runs `f`, failing if it takes longer than a few seconds (a bound, not a benchmark).
#[track_caller]
fn quickly<T>(f: impl FnOnce() -> T) -> T {
    let start = std::time::Instant::now();
    let r = f();
    let s = start.elapsed().as_secs_f64();
    assert!(s < 10.0, "took {s:.1} s");
    r
}

/// PEND with a `[definitions]` section (lines `defs`) and the body's `x` replaced by `x`.
fn pend_with_definitions(defs: &str, x: &str) -> String {
    let text = edit(
        PEND,
        "[bodies]\n",
        &format!("[definitions]\n{defs}\n[bodies]\n"),
    );
    edit(&text, "x = \"L*sin(theta1)\"", &format!("x = \"{x}\""))
}

/// Column (1-based, in characters) of `inner` inside the unique `needle` of `text`.
fn char_col(text: &str, needle: &str, inner: &str) -> (usize, usize) {
    let offset = text.find(needle).unwrap() + needle.find(inner).unwrap();
    let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    (
        text[..offset].matches('\n').count() + 1,
        text[line_start..offset].chars().count() + 1,
    )
}

#[test]
fn flat_sum_of_ten_thousand_terms_is_refused_by_length() {
    let sum = vec!["1"; 10_000].join("+");
    let text = edit(PEND, "mass = \"m\"", &format!("mass = \"{sum}\""));
    let e = quickly(|| fail("pend", &text));
    expect(
        &e,
        line(PEND, "bob = {"),
        "bodies.bob.mass",
        &["19999 bytes long", "at most 10000"],
    );
}

#[test]
fn flat_sum_deeper_than_the_limit_is_refused_at_the_operator() {
    let sum = vec!["m"; 600].join("+");
    let text = edit(PEND, "mass = \"m\"", &format!("mass = \"{sum}\""));
    let e = quickly(|| fail("pend", &text));
    expect(
        &e,
        line(PEND, "bob = {"),
        "bodies.bob.mass",
        &["more than 250 levels deep", "sum or product"],
    );
    // The 250th `+` makes the chain 251 levels deep.
    let (l, c) = pos_in(&text, "mass = \"m+", "m+");
    expect_at(&e, (l, c + 499));
    // A sum of 200 terms is fine.
    let sum = vec!["m"; 200].join("+");
    let m = ok(
        "pend",
        &edit(PEND, "mass = \"m\"", &format!("mass = \"{sum}\"")),
    );
    assert_eq!(m.bodies[0].mass.size_and_depth(), (399, 200));
}

#[test]
fn long_products_unary_chains_powers_and_calls_are_bounded() {
    for (what, deep, fragment) in [
        ("product", vec!["m"; 700].join("*"), "levels deep"),
        (
            "unary minus chain",
            format!("{}m", "- ".repeat(3000)),
            "nested more than 200",
        ),
        (
            "power tower",
            vec!["m"; 3000].join("^"),
            "nested more than 200",
        ),
        (
            "nested calls",
            format!("{}m{}", "sqrt(".repeat(1500), ")".repeat(1500)),
            "nested more than 200",
        ),
    ] {
        let text = edit(PEND, "mass = \"m\"", &format!("mass = \"{deep}\""));
        let e = quickly(|| fail("pend", &text));
        assert_eq!(e.key, "bodies.bob.mass", "{what}: {e}");
        assert!(e.message.contains(fragment), "{what}: {e}");
    }
}

#[test]
fn doubling_definitions_are_refused_at_the_first_too_large_one() {
    // d0 = "theta1 + theta1", d1 = "d0 + d0", ...: d_k has 2^(k+2) - 1 nodes.
    let mut defs = String::from("d0 = \"theta1 + theta1\"\n");
    for k in 1..22 {
        defs.push_str(&format!("d{k} = \"d{} + d{}\"\n", k - 1, k - 1));
    }
    let text = pend_with_definitions(&defs, "d21");
    let e = quickly(|| fail("pend", &text));
    expect(
        &e,
        line(&text, "d13 = "),
        "definitions.d13",
        &["more than 20000 nodes", "`d12`"],
    );
    // At the use of `d12` that makes it too large: the second.
    expect_at(&e, pos_in(&text, "d13 = \"d12 + d12\"", "d12\""));
}

#[test]
fn doubling_functions_are_refused_at_the_first_too_large_one() {
    let mut funcs = String::from("[functions]\nf0 = { args = [\"u\"], expr = \"u + u\" }\n");
    for k in 1..22 {
        funcs.push_str(&format!(
            "f{k} = {{ args = [\"u\"], expr = \"f{}(u) + f{}(u)\" }}\n",
            k - 1,
            k - 1
        ));
    }
    let text = edit(PEND, "[bodies]\n", &format!("{funcs}\n[bodies]\n"));
    let text = edit(&text, "x = \"L*sin(theta1)\"", "x = \"f21(theta1)\"");
    let e = quickly(|| fail("pend", &text));
    expect(
        &e,
        line(&text, "f13 = "),
        "functions.f13.expr",
        &["more than 20000 nodes", "`f12` is inlined"],
    );
}

#[test]
fn a_chain_of_thousands_of_definitions_is_refused_by_depth() {
    let mut defs = String::from("d0 = \"theta1\"\n");
    for k in 1..5000 {
        defs.push_str(&format!("d{k} = \"d{} + 1\"\n", k - 1));
    }
    let text = pend_with_definitions(&defs, "d4999");
    let e = quickly(|| fail("pend", &text));
    expect(
        &e,
        line(&text, "d250 = "),
        "definitions.d250",
        &["251 levels deep", "at most 250"],
    );
}

#[test]
fn many_copies_of_a_large_definition_are_refused_by_the_total() {
    // d11 has 8191 nodes; each `e<i> = "d11"` copies it.
    let mut defs = String::from("d0 = \"theta1 + theta1\"\n");
    for k in 1..12 {
        defs.push_str(&format!("d{k} = \"d{} + d{}\"\n", k - 1, k - 1));
    }
    for i in 0..200 {
        defs.push_str(&format!("e{i} = \"d11\"\n"));
    }
    let text = pend_with_definitions(&defs, "L*sin(theta1)");
    let e = quickly(|| fail("pend", &text));
    assert!(e.key.starts_with("definitions.e"), "{e}");
    assert!(e.message.contains("500000 nodes in total"), "{e}");
    let name = &e.key["definitions.".len()..];
    assert_eq!(
        e.location.line,
        line(&text, &format!("\n{name} = \"d11\"")) + 1,
        "{e}"
    );
}

#[test]
fn nested_toml_arrays_do_not_overflow_the_stack() {
    let text = format!(
        "{PEND}\n[extra]\nv = {}1{}\n",
        "[".repeat(100_000),
        "]".repeat(100_000)
    );
    let e = quickly(|| fail("pend", &text));
    assert!(e.message.starts_with("TOML"), "{e}");
}

#[test]
fn huge_exponents_are_out_of_range_numbers() {
    for n in [
        "1e-2147483648",
        "1e2147483647",
        "1e99999999999",
        &format!("0.{}1", "0".repeat(5000)),
    ] {
        let text = edit(PEND, "mass = \"m\"", &format!("mass = \"{n}\""));
        let e = fail("pend", &text);
        expect(
            &e,
            line(PEND, "bob = {"),
            "bodies.bob.mass",
            &["out-of-range number"],
        );
    }
}

#[test]
fn oversized_and_endless_files_are_refused_quickly() {
    let big = format!("{PEND}\n{}", "# padding\n".repeat(120_000));
    let e = quickly(|| fail("pend", &big));
    assert!(e.message.contains("larger than 1048576 bytes"), "{e}");
    assert!(e.location.line > 1, "{e}");
    // `check /dev/zero`: `load` reads no more than the limit.
    if std::path::Path::new("/dev/zero").exists() {
        let e = quickly(|| gaitlab_codegen::load(std::path::Path::new("/dev/zero")));
        let Err(e) = e else {
            panic!("/dev/zero is refused")
        };
        assert!(e.to_string().contains("larger than 1048576 bytes"), "{e}");
    }
}

#[test]
fn non_utf8_files_are_refused_with_a_location() {
    let dir = std::env::temp_dir().join(format!("gaitlab-codegen-utf8-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("pend.toml");
    let mut bytes = PEND.as_bytes().to_vec();
    let at = PEND.find("One-mass").unwrap();
    bytes[at] = 0xff;
    std::fs::write(&p, &bytes).unwrap();
    let Err(e) = gaitlab_codegen::load(&p) else {
        panic!("refused")
    };
    let _ = std::fs::remove_dir_all(&dir);
    match e {
        gaitlab_codegen::CodegenError::Spec(e) => {
            assert_eq!(
                e.location,
                gaitlab_codegen::Location {
                    line: 3,
                    column: 10
                },
                "{e}"
            );
            assert!(e.message.contains("not valid UTF-8"), "{e}");
        }
        other => panic!("expected a spec error, got {other}"),
    }
}

#[test]
fn gravity_and_slope_are_evaluated_at_the_defaults() {
    let e = fail("pend", &edit(PEND, "g = \"g\"", "g = \"1/0\""));
    expect(
        &e,
        line(PEND, "g = \"g\""),
        "gravity.g",
        &["`1/0` is inf at the default parameters"],
    );
    let e = fail("pend", &edit(PEND, "g = \"g\"", "g = \"-g\""));
    expect(
        &e,
        line(PEND, "g = \"g\""),
        "gravity.g",
        &["gravity is -9.81", "cannot be negative"],
    );
    let text = edit(PEND, "g = \"g\"\n", "g = \"g\"\nslope = \"log(-1)\"\n");
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "slope = "),
        "gravity.slope",
        &["`log(-1)` is NaN"],
    );
}

#[test]
fn a_negative_foot_radius_is_refused() {
    let text = edit(WALKER, "radius = \"R\"", "radius = \"-5\"");
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "round = "),
        "feet.round.radius",
        &["radius of foot `round` is -5", "cannot be negative"],
    );
    let text = edit(WALKER, "radius = \"R\"", "radius = \"R - 1\"");
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "round = "),
        "feet.round.radius",
        &["is -0.7"],
    );
    // A zero radius (a point foot) is allowed.
    ok("walker", &edit(WALKER, "radius = \"R\"", "radius = \"0\""));
}

#[test]
fn non_finite_frames_points_guards_and_resets_are_refused() {
    let cases: [(&str, &str, &str, &str); 6] = [
        (
            "angle = \"theta2\"",
            "angle = \"theta2 + 1/0\"",
            "frames.swing.angle",
            "`1/0` is inf",
        ),
        (
            ", pivot = [\"0\", \"L\"]",
            ", pivot = [\"0\", \"log(-1)\"]",
            "frames.swing.pivot[1]",
            "`log(-1)` is NaN",
        ),
        (
            "when = \"swing_contact_y\"",
            "when = \"swing_contact_y + 1/0\"",
            "modes[0].guards[0].when",
            "`1/0` is inf",
        ),
        (
            "require = [\"theta2 < 0\"]",
            "require = [\"theta2 < log(-1)\"]",
            "modes[0].guards[0].require[0]",
            "is NaN",
        ),
        (
            "map.theta2 = \"-theta2\"",
            "map.theta2 = \"-theta2 + log(-1)\"",
            "resets.heel_strike.map.theta2",
            "`log(-1)` is NaN",
        ),
        // Not constant, but infinite at the guess (theta1 = -0.3).
        (
            "map.theta1 = \"theta1 + theta2\"",
            "map.theta1 = \"1/(theta1 + 0.3)\"",
            "resets.heel_strike.map.theta1",
            "inf at the default parameters and the `[gait] guess` state",
        ),
    ];
    for (from, to, key, fragment) in cases {
        let text = edit(WALKER, from, to);
        let e = fail("walker", &text);
        expect(&e, line(&text, to), key, &[fragment]);
    }
    let text = edit(
        WALKER,
        "stance_contact = { contact = \"stance\" }\n",
        "stance_contact = { contact = \"stance\" }\nbad = { x = \"1/0\", y = \"0\" }\n",
    );
    let e = fail("walker", &text);
    expect(&e, line(&text, "bad = "), "points.bad.x", &["`1/0` is inf"]);
}

#[test]
fn nan_and_inf_in_the_guess_are_refused() {
    for v in ["nan", "inf", "-inf"] {
        let text = edit(WALKER, "theta1 = -0.3", &format!("theta1 = {v}"));
        let e = fail("walker", &text);
        expect(
            &e,
            line(&text, "guess = "),
            "gait.guess.theta1",
            &["must be finite"],
        );
    }
}

#[test]
fn the_specs_own_checks_hold_at_the_defaults() {
    let with = |require: &str| {
        format!(
            "{WALKER}\n[[checks]]\nrequire = \"{require}\"\nmessage = \"the foot radius must be smaller than the leg length\"\n"
        )
    };
    let text = with("R > L");
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "require = \"R > L\""),
        "checks[0].require",
        &[
            "the foot radius must be smaller than the leg length",
            "`R > L` fails with R = 0.3, L = 1",
        ],
    );
    let e = fail("walker", &with("1 < 0"));
    expect(
        &e,
        line(&with("1 < 0"), "require = \"1 < 0\""),
        "checks[0].require",
        &["`1 < 0` fails"],
    );
    // `>=` accepts equality, `>` does not.
    ok("walker", &with("R >= 0.3"));
    ok("walker", &with("R < L"));
    fail("walker", &with("R > 0.3"));
}

#[test]
fn colliding_generated_function_names_are_refused() {
    let text = edit(
        WALKER,
        "stance_contact = { contact = \"stance\" }\n",
        "stance_contact = { contact = \"stance\" }\nhip_jacobian = { frame = \"stance\", at = [\"0\", \"0\"] }\n",
    );
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "hip_jacobian = "),
        "points.hip_jacobian",
        &["`point_hip_jacobian`", "key `points.hip`", "rename one"],
    );
    let text = edit(
        WALKER,
        "roll = { rolling = \"stance\" }\n",
        "roll = { rolling = \"stance\" }\nroll_bias = { equations = [\"theta1\"] }\n",
    );
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "roll_bias = "),
        "constraints.roll_bias",
        &["`constraint_roll_bias`", "key `constraints.roll`"],
    );
    let text = edit(
        WALKER,
        "stance_contact = { contact = \"stance\" }\n",
        "stance_contact = { contact = \"stance\" }\ncom = { frame = \"stance\", at = [\"0\", \"0\"] }\n",
    );
    let e = fail("walker", &text);
    expect(
        &e,
        line(&text, "com = "),
        "points.com",
        &["`point_com`", "centre of mass"],
    );
}

#[test]
fn model_names_whose_generated_type_or_module_would_clash_are_refused() {
    for (name, ty) in [
        ("bound", "Bound"),
        ("scalar", "Scalar"),
        ("mode_info", "ModeInfo"),
        ("self_", "Self"),
        ("n_q", "NQ"),
    ] {
        let text = edit(PEND, "name = \"pend\"", &format!("name = \"{name}\""));
        let e = fail(name, &text);
        expect(
            &e,
            line(PEND, "name = \"pend\""),
            "model.name",
            &[&format!("`{ty}`")],
        );
    }
    let text = edit(PEND, "name = \"pend\"", "name = \"gaitlab_runtime\"");
    let e = fail("gaitlab_runtime", &text);
    expect(
        &e,
        line(PEND, "name = \"pend\""),
        "model.name",
        &["reserved"],
    );
}

#[test]
fn parameter_names_of_generated_fields_are_refused() {
    let text = edit(
        PEND,
        "m = { value",
        "k0_1 = { value = 1.0, unit = \"1\", doc = \"x\" }\nm = { value",
    );
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "k0_1 = "),
        "parameters.k0_1",
        &["reserved for generated fields"],
    );
    ok(
        "pend",
        &edit(
            PEND,
            "m = { value",
            "k0 = { value = 1.0, unit = \"1\", doc = \"x\" }\nm = { value",
        ),
    );
}

#[test]
fn columns_are_right_after_escapes_in_strings() {
    // `\u0020` is 6 characters of source for 1 of value.
    let text = edit(
        PEND,
        "x = \"L*sin(theta1)\"",
        "x = \"\\u0020\\u0020L*sin(thta1)\"",
    );
    let e = fail("pend", &text);
    expect_at(
        &e,
        pos_in(&text, "x = \"\\u0020\\u0020L*sin(thta1)", "thta1"),
    );
    // `\t`, `\\` and `\"`: the column is that of the offending character in the source.
    let text = edit(
        PEND,
        "x = \"L*sin(theta1)\"",
        "x = \"\\t\\tL*sin(theta1) \\\\ L\"",
    );
    let e = fail("pend", &text);
    expect(
        &e,
        line(PEND, "bob = {"),
        "bodies.bob.x",
        &["unexpected character `\\`"],
    );
    expect_at(
        &e,
        pos_in(&text, "x = \"\\t\\tL*sin(theta1) \\\\ L", "\\\\ L"),
    );
    let text = edit(PEND, "x = \"L*sin(theta1)\"", "x = \"\\u00e9\"");
    let e = fail("pend", &text);
    expect(
        &e,
        line(PEND, "bob = {"),
        "bodies.bob.x",
        &["unexpected character `é`"],
    );
    expect_at(&e, pos_in(&text, "x = \"\\u00e9", "\\u00e9"));
    let text = edit(PEND, "x = \"L*sin(theta1)\"", "x = \"\\U0001F600 + thta1\"");
    let e = fail("pend", &text);
    expect_at(&e, pos_in(&text, "x = \"\\U0001F600", "\\U"));
    let text = edit(
        PEND,
        "x = \"L*sin(theta1)\"",
        "x = \"L*sin(theta1) + \\\"m\\\"\"",
    );
    let e = fail("pend", &text);
    expect_at(&e, pos_in(&text, "x = \"L*sin(theta1) + \\\"m", "\\\"m"));
    // Non-ASCII characters before the error count as one column each.
    let text = edit(
        PEND,
        "bob = { mass",
        "bob = { doc = \"pendule à tige\", mass",
    );
    let text = edit(&text, "x = \"L*sin(theta1)\"", "x = \"L*sin(thta1)\"");
    let e = fail("pend", &text);
    expect_at(&e, char_col(&text, "x = \"L*sin(thta1)", "thta1"));
    // A line-ending backslash in a multi-line string drops the newline and the indentation.
    let text = pend_with_definitions("z = \"\"\"theta1 + \\\n      thta1\"\"\"\n", "z");
    let e = fail("pend", &text);
    expect(
        &e,
        line(&text, "      thta1"),
        "definitions.z",
        &["unknown symbol `thta1`"],
    );
    expect_at(&e, pos_in(&text, "      thta1", "thta1"));
    // Literal strings have no escapes.
    let text = edit(PEND, "x = \"L*sin(theta1)\"", "x = 'L*sin(thta1)'");
    let e = fail("pend", &text);
    expect_at(&e, pos_in(&text, "x = 'L*sin(thta1)", "thta1"));
}

#[test]
fn one_long_line_of_declarations_and_long_names_are_handled_quickly() {
    // 15 000 parameters in one inline table on one line (about 700 kB), then a typo.
    let params = "[parameters]\nL = { value = 1.0, unit = \"m\", doc = \"rod length\" }\nm = { value = 2.0, unit = \"kg\", doc = \"bob mass\" }\ng = { value = 9.81, unit = \"m/s^2\", doc = \"gravitational acceleration\" }\n";
    let mut one = String::from(
        "parameters = { L = { value = 1.0, unit = \"m\", doc = \"\" }, m = { value = 2.0, unit = \"kg\", doc = \"\" }, g = { value = 9.81, unit = \"\", doc = \"\" }",
    );
    for i in 0..15_000 {
        one.push_str(&format!(
            ", p{i} = {{ value = 1, unit = \"\", doc = \"é\" }}"
        ));
    }
    one.push_str(" }\n");
    let text = format!("{one}{}", edit(PEND, params, ""));
    let text = edit(&text, "x = \"L*sin(theta1)\"", "x = \"L*sin(thta1)\"");
    let e = quickly(|| fail("pend", &text));
    expect(
        &e,
        line(&text, "bob = {"),
        "bodies.bob.x",
        &["did you mean `theta1`?"],
    );
    // A long unknown name next to a long declared one: no quadratic hint search.
    let long = "a".repeat(9_000);
    let text = edit(
        PEND,
        "m = { value",
        &format!("{long}b = {{ value = 1.0, unit = \"1\", doc = \"x\" }}\nm = {{ value"),
    );
    let text = edit(&text, "x = \"L*sin(theta1)\"", &format!("x = \"{long}c\""));
    let e = quickly(|| fail("pend", &text));
    assert!(e.message.starts_with("unknown symbol"), "{e}");
}

#[test]
fn expressions_at_the_depth_limit_fit_in_a_small_stack() {
    // The deepest trees the limits let through (a 249-term chain, with a 249-term definition
    // or function body substituted at its deepest leaf) resolve, or are refused, on a thread
    // with a 1 MiB stack: half of what test threads get.
    let chain = |first: &str, term: &str| {
        let mut v = vec![first.to_string()];
        v.extend(std::iter::repeat_n(term.to_string(), 248));
        v.join(" + ")
    };
    let defs = format!("d0 = \"{}\"", chain("theta1", "theta1"));
    let funcs = format!(
        "[functions]\nf = {{ args = [\"u\"], expr = \"{}\" }}\n",
        chain("u", "theta1")
    );
    let cases = [
        pend_with_definitions(&defs, &chain("d0", "1")),
        pend_with_definitions(&defs, &chain("d0", "d0")),
        edit(
            &pend_with_definitions(&defs, "f(d0)"),
            "[definitions]",
            &format!("{funcs}\n[definitions]"),
        ),
        edit(
            &pend_with_definitions(&defs, &chain("f(d0)", "1")),
            "[definitions]",
            &format!("{funcs}\n[definitions]"),
        ),
    ];
    for text in cases {
        let r = std::thread::Builder::new()
            .stack_size(1 << 20)
            .spawn(move || resolve("pend", &text).err())
            .unwrap()
            .join()
            .expect("no panic");
        let e = r.expect("too deep or too large");
        assert!(
            e.message.contains("levels deep") || e.message.contains("20000 nodes"),
            "{e}"
        );
    }
}

#[test]
fn a_key_without_a_value_is_named() {
    // Found by the fuzzer: a newline typed into `[[modes.guards]]`.
    let text = edit(
        WALKER,
        "[[modes.guards]]\nname = \"heel_strike\"",
        "[[\nmodes.guards]]\nname = \"heel_strike\"",
    );
    let e = fail("walker", &text);
    assert!(e.message.starts_with("TOML"), "{e}");
    assert!(!e.key.is_empty(), "{e}");
    let text = edit(
        PEND,
        "title = \"One-mass pendulum\"\n",
        "title = \"One-mass pendulum\"\nsubtitle\n",
    );
    let e = fail("pend", &text);
    expect(&e, line(&text, "subtitle"), "model.subtitle", &["TOML"]);
}

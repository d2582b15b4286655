use std::path::Path;
use gaitlab_codegen::resolve_text;

const W: &str = r#"[model]
name = "walker"
title = "Minimal walker"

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
theta1 = { unit = "rad", doc = "stance angle" }
theta2 = { unit = "rad", doc = "swing angle" }
x = { unit = "m", doc = "origin x" }
y = { unit = "m", doc = "origin y" }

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
ground = { rolling = "stance" }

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

fn show(name: &str, t: &str) {
    match resolve_text(Path::new(&format!("specs/{name}.toml")), t) {
        Ok(_) => println!("OK"),
        Err(e) => println!("{e}"),
    }
}
fn rep(a: &str, b: &str) -> String { assert_eq!(W.matches(a).count(), 1, "{a}"); W.replacen(a, b, 1) }

#[test]
fn scratch() {
    show("walker", W);
    show("walker", &rep("title = \"Minimal walker\"", "title = \"Minimal walker"));
    show("walker", &rep("names = [\"A\", \"B\"]", "names = [\"A\", \"B\""));
    show("walker", &rep("L = { value", "L = { value = 1.0, unit = \"m\", doc = \"x\" }\nL = { value"));
    show("walker", &rep("theta2 = { unit", "L = { unit = \"m\", doc = \"d\" }\ntheta2 = { unit"));
    show("walker", &rep("guess = { theta1 = -0.3,", "guess = {"));
    show("walker", &rep("guess = { theta1 = -0.3, theta2 = 0.6, theta1_dot = 1.0,", "guess = { theta1 = -0.3, theta2 = 0.6,"));
    show("walker", &rep("impact = \"plastic\"", "impact = \"energy_conserving\""));
    show("walker", &rep("swap_legs = true", "swap_legs = true\nfoo = 1"));
    show("walker", &rep("[legs]\nnames = [\"A\", \"B\"]\nroles = [\"1\", \"2\"]\nper_leg = []\n", ""));
    show("walker", &rep("round = { shape = \"circle\", radius = \"R\" }", "round = { shape = \"circle\" }"));
    show("walker", &rep("ground = { rolling = \"stance\" }", "ground = { }"));
    show("walker", &rep("hip = { mass = \"m\", frame = \"stance\", at = [\"0\", \"L\"] }", "hip = { mass = \"m\", frame = \"stance\" }"));
    show("walker", &rep("name = \"heel_strike\"\nwhen", "name = \"heel_strike\"\nfail = \"x\"\nwhen"));
    show("walker", &rep("angle = \"theta2\"", "angle = \"\"\"\ntheta2 + thta1\"\"\""));
    show("walker", &rep("angle = \"theta2\"", "angle = \"\\u00b5 + thta1\""));
    show("walker", &rep("angle = \"theta2\"", "angle = \"theta\""));
    show("walker", &rep("interleg_angle = { expr = \"-theta2\"", "interleg_angle = { expr = \"0e999999999 - theta2\""));
}

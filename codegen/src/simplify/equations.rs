//! Every expression of derived [`Equations`], labelled, for simplifying (and checking) them all.

use symbolica::atom::Atom;

use crate::derive::{Equations, PointEq};

/// Every atom of `eq` with a label naming the field and indices (`mass[0][1]`,
/// `points[2].jac[0][1]`, …), in field order.
pub fn labelled_atoms(eq: &Equations) -> Vec<(String, &Atom)> {
    let mut out: Vec<(String, &Atom)> = Vec::new();
    matrix(&mut out, "mass", &eq.mass);
    matrix(&mut out, "coriolis", &eq.coriolis);
    vector(&mut out, "grad_v", &eq.grad_v);
    out.push(("kinetic".into(), &eq.kinetic));
    out.push(("potential".into(), &eq.potential));
    for (k, md) in eq.modes.iter().enumerate() {
        matrix(&mut out, &format!("modes[{k}].m"), &md.m);
        vector(&mut out, &format!("modes[{k}].h"), &md.h);
    }
    for (k, c) in eq.constraints.iter().enumerate() {
        vector(&mut out, &format!("constraints[{k}].value"), &c.value);
        matrix(&mut out, &format!("constraints[{k}].jac"), &c.jac);
        vector(&mut out, &format!("constraints[{k}].bias"), &c.bias);
    }
    for (k, p) in eq.points.iter().enumerate() {
        point(&mut out, &format!("points[{k}]"), p);
    }
    point(&mut out, "com", &eq.com);
    vector(&mut out, "scalars", &eq.scalars);
    vector(&mut out, "guards", &eq.guards);
    vector(&mut out, "conditions", &eq.conditions);
    for (k, r) in eq.resets.iter().enumerate() {
        for (name, v) in [("set", &r.set), ("map", &r.map), ("map_jac", &r.map_jac)] {
            if let Some(v) = v {
                vector(&mut out, &format!("resets[{k}].{name}"), v);
            }
        }
    }
    vector(&mut out, "masses", &eq.masses);
    out.push(("total_mass".into(), &eq.total_mass));
    vector(&mut out, "gravity", &eq.gravity);
    vector(&mut out, "checks", &eq.checks);
    out
}

fn matrix<'a>(out: &mut Vec<(String, &'a Atom)>, name: &str, m: &'a [Vec<Atom>]) {
    for (i, row) in m.iter().enumerate() {
        vector(out, &format!("{name}[{i}]"), row);
    }
}

fn vector<'a>(out: &mut Vec<(String, &'a Atom)>, name: &str, v: &'a [Atom]) {
    for (i, a) in v.iter().enumerate() {
        out.push((format!("{name}[{i}]"), a));
    }
}

fn point<'a>(out: &mut Vec<(String, &'a Atom)>, name: &str, p: &'a PointEq) {
    vector(out, &format!("{name}.value"), &p.value);
    for (axis, row) in p.jac.iter().enumerate() {
        vector(out, &format!("{name}.jac[{axis}]"), row);
    }
    vector(out, &format!("{name}.bias"), &p.bias);
}

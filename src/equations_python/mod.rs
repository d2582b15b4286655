//! `gaitlab equations NAME --format python`: the model's derived equations as a Python module
//! that a peer (SciPy, heyoka, SymPy) builds the same walker from.
//!
//! The module is translated at run time from the generated Rust the registry embeds
//! ([`crate::registry::Entry::rust`], models/NAME.rs): the same straight-line programs the
//! compiled model evaluates (mass matrix M(q) of thesis 3.17, each mode's M_ff and
//! h_f = (N q̇ + V′)_f of thesis 3.18, the guards and their side conditions, the reset maps
//! and their Jacobians, constraints, points, scalars), and the parameter binding
//! (`Bound::new`: per-leg parameters by role, derived parameters, hoisted parameter-only
//! terms). Every function is generic in its scalar: the math functions come from a namespace
//! argument `fn` (`math` by default; `numpy`, `sympy` or `heyoka` work the same), so floats,
//! SymPy symbols and heyoka expressions all pass through. The static tables (coordinates,
//! parameter defaults, modes with their free and locked coordinates and guards, resets with
//! their impact law) come from the model's `ModelInfo`; the helpers of `support.py` (the
//! accelerations M_ff q̈_f = −h_f, the plastic impact of thesis 3.28–3.29) follow.

mod functions;
mod lex;

use std::collections::BTreeMap;
use std::fmt::Write as _;

use gaitlab_runtime::model::{Crossing, GuardAction, ImpactLaw, ModelInfo};
use serde_json::{Value, json};

use functions::{RustFn, dispatch_arms, functions as rust_functions, translate};

/// Why the generated Rust of a model could not be translated (a construct outside the
/// straight-line subset codegen emits: a generator change this translator does not know).
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error("the generated Rust has no function `{function}`")]
    NoFunction { function: String },
    #[error("{what} is not in the straight-line subset the Python export translates")]
    Unsupported { what: String },
    #[error("unexpected generated Rust ({what}, token {at})")]
    Syntax { what: String, at: usize },
    #[error("in function `{function}`: {source}")]
    InFunction {
        function: String,
        #[source]
        source: Box<ExportError>,
    },
}

impl ExportError {
    pub(crate) fn in_function(self, function: &str) -> ExportError {
        ExportError::InFunction {
            function: function.to_string(),
            source: Box::new(self),
        }
    }
}

/// The function holding `method`'s `match` on its index: the module's `{method}_inlined`
/// for the methods whose lane callers inline their arms (`mode_dynamics`, `guard`), else the
/// `Model` method itself.
fn dispatcher<'a>(fns: &'a [RustFn], method: &str) -> Option<&'a RustFn> {
    let inlined = format!("{method}_inlined");
    fns.iter()
        .find(|f| !f.method && f.name == inlined)
        .or_else(|| fns.iter().find(|f| f.method && f.name == method))
}

/// The functions every model has, translated under the same name.
const CORE: [&str; 5] = [
    "mass_matrix",
    "coriolis_matrix",
    "potential_gradient",
    "kinetic_energy",
    "potential_energy",
];

/// The `Model` methods that dispatch on an index, and the Python table of each (index →
/// function; an index missing from a `RESET_*` table leaves the coordinates unchanged).
const DISPATCH: [(&str, &str); 13] = [
    ("mode_dynamics", "MODE_DYNAMICS"),
    ("guard", "GUARD"),
    ("condition", "CONDITION"),
    ("reset_set", "RESET_SET"),
    ("reset_map", "RESET_MAP"),
    ("reset_map_jacobian", "RESET_MAP_JACOBIAN"),
    ("constraint", "CONSTRAINT"),
    ("constraint_jacobian", "CONSTRAINT_JACOBIAN"),
    ("constraint_bias", "CONSTRAINT_BIAS"),
    ("point", "POINT"),
    ("point_jacobian", "POINT_JACOBIAN"),
    ("point_bias", "POINT_BIAS"),
    ("scalar", "SCALAR"),
];

const SUPPORT: &str = include_str!("support.py");

/// The Python module of the model with static information `info` and generated Rust `rust`.
pub fn export(info: &ModelInfo, rust: &str) -> Result<String, ExportError> {
    let toks = lex::lex(rust);
    let fns = rust_functions(&toks);
    let free: BTreeMap<&str, &RustFn> = fns
        .iter()
        .filter(|f| !f.method)
        .map(|f| (f.name.as_str(), f))
        .collect();
    let get = |name: &str| {
        free.get(name).copied().ok_or(ExportError::NoFunction {
            function: name.to_string(),
        })
    };
    let mut out = header(info);
    out.push_str(&tables(info));
    out.push_str(
        "\n\nclass Bound:\n    \"\"\"Parameters bound to a leg assignment (bind).\"\"\"\n\n\n",
    );
    let new = get("new")?;
    out.push_str(&translate(new, "bind", vec!["p".into(), "legs=0".into()])?);
    for name in CORE {
        let f = get(name)?;
        out.push_str("\n\n");
        out.push_str(&translate(f, name, f.params.clone())?);
    }
    let mut done: Vec<String> = CORE.iter().map(|s| s.to_string()).collect();
    let mut dicts = String::new();
    for (method, table) in DISPATCH {
        let arms = dispatcher(&fns, method)
            .map(dispatch_arms)
            .unwrap_or_default();
        let entries: Vec<String> = arms.iter().map(|(i, f)| format!("{i}: {f}")).collect();
        let _ = writeln!(dicts, "{table} = {{{}}}", entries.join(", "));
        for (_, fname) in arms {
            if done.contains(&fname) {
                continue;
            }
            let f = get(&fname)?;
            out.push_str("\n\n");
            out.push_str(&translate(f, &fname, f.params.clone())?);
            done.push(fname);
        }
    }
    out.push_str("\n\n# Index -> function tables of the `Model` methods (models/NAME.rs).\n");
    out.push_str(&dicts);
    out.push_str(SUPPORT);
    Ok(out)
}

/// The module's docstring and imports.
fn header(info: &ModelInfo) -> String {
    format!(
        r#"# @generated by `gaitlab equations {name} --format python` (gaitlab {version}) from
# {spec} (spec hash {hash:#018x}, gaitlab-codegen {generator}). Do not edit.
"""{title}: the derived equations of motion of gaitlab's model `{name}`.

The same straight-line programs as the compiled model (models/{name}.rs), in Python. Every
function takes the bound parameters `b` (bind(p, legs): p the raw parameters in the order of
PARAMETERS, legs 0 for leg A in role 1, the stance leg at the start of a step, 1 for leg B),
the coordinates `q` (and velocities `qd`) in the order of COORDINATES, writes matrices
row-major into `out` where it has one, and a math namespace `fn` (`math` by default; numpy,
sympy or heyoka have the same sin and cos), so floats, SymPy symbols and heyoka expressions
all work.

- mass_matrix(b, q, out): M(q), nq x nq (thesis 3.17); kinetic_energy = 1/2 qd^T M qd.
- coriolis_matrix(b, q, qd, out): N(q, qd) in Christoffel form; potential_gradient(b, q, out): V'(q).
- MODE_DYNAMICS[mode](b, q, qd, m_out, h_out): M_ff and h_f = (N qd + V')_f over the mode's
  free coordinates MODES[mode]["free"], locked velocities zero; the mode obeys
  M_ff qdd_f + h_f = G_f^T lambda, G_f qdd_f = -Gdot qd (thesis 3.18, 5.23-5.24).
- GUARD[function](b, q, qd): the event function of a guard; CONDITION[c](b, q, qd) > 0 its
  side conditions (MODES[mode]["guards"]).
- RESET_SET, RESET_MAP, RESET_MAP_JACOBIAN[reset](b, q, out): positions assigned, the
  relabelling map q+ = map(q-) and its Jacobian (RESETS; a reset missing from a table leaves
  q unchanged); transition(...) below applies a guard's reset as gaitlab's runtime does.
"""

import math
"#,
        name = info.name,
        version = env!("CARGO_PKG_VERSION"),
        spec = info.spec_file,
        hash = info.spec_hash,
        generator = info.generator,
        title = info.title,
    )
}

/// The static tables of `info` as Python literals.
fn tables(info: &ModelInfo) -> String {
    let params: Vec<Value> = info
        .parameters
        .iter()
        .map(|p| json!([p.name, p.default, p.unit]))
        .collect();
    let modes: Vec<Value> = info
        .modes
        .iter()
        .map(|m| {
            let guards: Vec<Value> = m.guards.iter().map(guard_json).collect();
            json!({"name": m.name, "free": m.free, "locked": m.locked,
                   "constraints": m.constraints, "guards": guards})
        })
        .collect();
    let resets: Vec<Value> = info
        .resets
        .iter()
        .map(|r| {
            let law = match r.law {
                ImpactLaw::None => json!("none"),
                ImpactLaw::Plastic => json!("plastic"),
                ImpactLaw::EnergyConserving { push_off } => {
                    json!({ "energy_conserving": push_off })
                }
            };
            json!({"name": r.name, "set": r.set, "law": law, "contact": r.contact,
                   "swap_legs": r.swap_legs, "has_map": r.has_map})
        })
        .collect();
    let constraints: Vec<Value> = info
        .constraints
        .iter()
        .map(|c| json!({"name": c.name, "rows": c.rows, "offset": c.offset}))
        .collect();
    let gait = info.gait.map(|g| {
        json!({"start_mode": g.start_mode, "section": [g.section.0, g.section.1],
               "touchdown": [g.touchdown.0, g.touchdown.1], "max_step_time": g.max_step_time})
    });
    let coords: Vec<&str> = info.coordinates.iter().map(|c| c.name).collect();
    let points: Vec<&str> = info.points.iter().map(|p| p.name).collect();
    let scalars: Vec<&str> = info.scalars.iter().map(|s| s.name).collect();
    let mut s = String::new();
    let mut put = |name: &str, doc: &str, v: Value| {
        let _ = write!(s, "\n# {doc}\n{name} = {}\n", py_literal(&v));
    };
    put("NAME", "The model's name.", json!(info.name));
    put(
        "COORDINATES",
        "Generalized coordinates q (velocities qd in the same order).",
        json!(coords),
    );
    put(
        "PARAMETERS",
        "Parameters [name, default, unit], in the order bind() takes them.",
        json!(params),
    );
    put(
        "MODES",
        "Modes: free and locked coordinates, active constraints, guards (function, crossing direction, side conditions, next mode and reset, or a failure).",
        json!(modes),
    );
    put(
        "RESETS",
        "Resets: coordinates set, impact law, contact constraints, whether legs swap, whether a map applies.",
        json!(resets),
    );
    put(
        "CONSTRAINTS",
        "Holonomic constraints: rows and offset in the stacked vector.",
        json!(constraints),
    );
    put(
        "POINTS",
        "Output points (POINT[i](b, q, out): x, y).",
        json!(points),
    );
    put(
        "SCALARS",
        "Scalar outputs (SCALAR[i](b, q, qd)).",
        json!(scalars),
    );
    put(
        "GAIT",
        "Where a step begins (mode) and ends (section: mode, guard), the longest step.",
        json!(gait),
    );
    put(
        "GUESS_Q",
        "The spec's guess at the section (leg A in stance): q.",
        json!(info.guess_q),
    );
    put("GUESS_QD", "... and qd.", json!(info.guess_qd));
    s
}

fn guard_json(g: &gaitlab_runtime::model::GuardInfo) -> Value {
    let direction = match g.direction {
        Crossing::Rising => "rising",
        Crossing::Falling => "falling",
        Crossing::Either => "either",
    };
    let (next, reset, fail) = match g.action {
        GuardAction::Transition { next, reset } => (json!(next), json!(reset), Value::Null),
        GuardAction::Fail { message } => (Value::Null, Value::Null, json!(message)),
    };
    json!({"name": g.name, "function": g.function, "direction": direction,
           "conditions": g.conditions, "next": next, "reset": reset, "fail": fail})
}

/// A JSON value as a Python literal (`true` → `True`, `null` → `None`; JSON strings and
/// numbers are Python's; floats keep their shortest round-trip digits).
fn py_literal(v: &Value) -> String {
    match v {
        Value::Null => "None".into(),
        Value::Bool(b) => if *b { "True" } else { "False" }.into(),
        Value::Number(_) | Value::String(_) => v.to_string(),
        Value::Array(a) => {
            let items: Vec<String> = a.iter().map(py_literal).collect();
            format!("[{}]", items.join(", "))
        }
        Value::Object(o) => {
            let items: Vec<String> = o
                .iter()
                .map(|(k, v)| format!("{}: {}", Value::String(k.clone()), py_literal(v)))
                .collect();
            format!("{{{}}}", items.join(", "))
        }
    }
}

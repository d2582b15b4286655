//! From a parsed TOML spec to a validated, fully resolved model.
//!
//! Resolution parses every expression, checks every name (unknown symbols, wrong arity,
//! undefined functions, duplicate names, identifiers that cannot become Rust names), inlines
//! definitions, user functions, foot shapes and frame kinematics, and leaves expressions that
//! mention only constants (parameters, role-bound per-leg parameters, derived parameters),
//! coordinates and velocities (`<coordinate>_dot`). No symbolic algebra happens here.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use toml::Spanned;

use crate::error::{LineIndex, Location, SpecError};
use crate::expr::{self, Cmp, Expr, Span};
use crate::spec::{self, Spec, Str};

/// Built-in functions of the expression language (all of one argument).
pub const BUILTIN_FUNCTIONS: &[&str] = &["sin", "cos", "tan", "exp", "log", "sqrt"];

/// Names reserved everywhere: the expression language's own, and items in scope of the
/// generated module (a local binding with one of these names would be a pattern, not a name).
const RESERVED: &[&str] = &[
    "pi",
    "t",
    "ground",
    "self",
    "Self",
    "crate",
    "super",
    "NQ",
    "NP",
    "INFO",
    "Bound",
    "Scalar",
    "LegAssignment",
    "None",
    "Some",
    "Ok",
    "Err",
];
/// Names the generated functions use for their own locals (coordinates become locals there).
const RESERVED_LOCALS: &[&str] = &["q", "qd", "b", "out", "m_out", "h_out", "S"];
/// Names of the arguments of the generated parameter binding (parameters become locals there).
const RESERVED_PARAMS: &[&str] = &["p", "legs"];

const RUST_KEYWORDS: &[&str] = &[
    "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum", "extern",
    "false", "fn", "for", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub",
    "ref", "return", "self", "Self", "static", "struct", "super", "trait", "true", "type",
    "unsafe", "use", "where", "while", "abstract", "become", "box", "do", "final", "gen", "macro",
    "override", "priv", "try", "typeof", "unsized", "virtual", "yield",
];

#[derive(Clone, Debug)]
pub struct Param {
    pub name: String,
    pub default: f64,
    pub unit: String,
    pub doc: String,
    /// `(base, leg index)` for per-leg parameters.
    pub leg: Option<(String, usize)>,
    pub line: usize,
}

#[derive(Clone, Debug)]
pub struct RoleParam {
    /// e.g. `mu_1`
    pub name: String,
    /// e.g. `mu`
    pub base: String,
    /// 0 for the first role (stance), 1 for the second.
    pub role: usize,
}

#[derive(Clone, Debug)]
pub struct Derived {
    pub name: String,
    pub expr: Expr,
    pub text: String,
    pub unit: String,
    pub doc: String,
}

#[derive(Clone, Debug)]
pub struct Coord {
    pub name: String,
    pub unit: String,
    pub doc: String,
}

#[derive(Clone, Debug)]
pub struct Legs {
    pub names: [String; 2],
    pub roles: [String; 2],
    pub per_leg: Vec<String>,
}

#[derive(Clone, Debug)]
pub struct Body {
    pub name: String,
    pub doc: String,
    pub mass: Expr,
    pub inertia: Option<Expr>,
    pub x: Expr,
    pub y: Expr,
    pub angle: Option<Expr>,
    pub mass_line: usize,
    pub mass_key: String,
}

#[derive(Clone, Debug)]
pub struct Potential {
    pub name: String,
    pub doc: String,
    pub expr: Expr,
}

#[derive(Clone, Debug)]
pub struct Constraint {
    pub name: String,
    pub doc: String,
    pub equations: Vec<Expr>,
}

#[derive(Clone, Debug)]
pub struct Point {
    pub name: String,
    pub doc: String,
    pub x: Expr,
    pub y: Expr,
}

#[derive(Clone, Debug)]
pub struct ScalarOut {
    pub name: String,
    pub unit: String,
    pub doc: String,
    pub expr: Expr,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    Rising,
    Falling,
    Either,
}

#[derive(Clone, Debug)]
pub enum Action {
    Transition { next: usize, reset: Option<usize> },
    Fail { message: String },
}

#[derive(Clone, Debug)]
pub struct Guard {
    pub name: String,
    pub function: Expr,
    pub direction: Direction,
    pub conditions: Vec<Expr>,
    pub action: Action,
    pub text: String,
}

#[derive(Clone, Debug)]
pub struct Mode {
    pub name: String,
    pub doc: String,
    pub locked: Vec<usize>,
    pub constraints: Vec<usize>,
    pub guards: Vec<Guard>,
}

impl Mode {
    pub fn free(&self, nq: usize) -> Vec<usize> {
        (0..nq).filter(|i| !self.locked.contains(i)).collect()
    }
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ImpactLaw {
    None,
    Plastic,
    EnergyConserving { push_off: usize },
}

#[derive(Clone, Debug)]
pub struct Reset {
    pub name: String,
    pub doc: String,
    /// Full coordinate vector after the pre-impact assignments (identity where not set).
    pub set: Option<Vec<Expr>>,
    pub set_coords: Vec<usize>,
    pub law: ImpactLaw,
    pub contact: Vec<usize>,
    pub swap_legs: bool,
    /// Full coordinate vector after relabelling (identity where not given).
    pub map: Option<Vec<Expr>>,
    pub text: Vec<(String, String)>,
}

#[derive(Clone, Debug)]
pub struct Gait {
    pub start_mode: usize,
    pub section: (usize, usize),
    pub touchdown: (usize, usize),
    pub liftoff: Option<(usize, usize)>,
    pub energy_param: Option<usize>,
    pub max_step_time: f64,
    pub hip_point: usize,
    pub stance_contact_point: usize,
    pub swing_contact_point: usize,
    pub interleg_angle: usize,
    pub guess_q: Vec<f64>,
    pub guess_qd: Vec<f64>,
}

#[derive(Clone, Debug)]
pub struct Check {
    pub expr: Expr,
    pub text: String,
    pub message: String,
    pub params: Vec<String>,
    pub line: usize,
}

/// What a resolved symbol stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SymKind {
    /// A parameter, role-bound parameter or derived parameter (a field of the bound set).
    Const,
    Coord(usize),
    Vel(usize),
}

/// A validated, resolved model.
#[derive(Clone, Debug)]
pub struct Model {
    pub file: PathBuf,
    pub spec_hash: u64,
    pub name: String,
    pub title: String,
    pub reference: String,
    pub legs: Option<Legs>,
    pub params: Vec<Param>,
    pub role_params: Vec<RoleParam>,
    pub derived: Vec<Derived>,
    pub coords: Vec<Coord>,
    pub bodies: Vec<Body>,
    pub gravity: Option<(Expr, Expr)>,
    pub potentials: Vec<Potential>,
    pub constraints: Vec<Constraint>,
    pub points: Vec<Point>,
    pub scalars: Vec<ScalarOut>,
    pub modes: Vec<Mode>,
    pub resets: Vec<Reset>,
    pub gait: Option<Gait>,
    pub checks: Vec<Check>,
    /// Constants in the order of the bound parameter struct.
    pub consts: Vec<String>,
    pub symbols: HashMap<String, SymKind>,
}

impl Model {
    pub fn nq(&self) -> usize {
        self.coords.len()
    }
    pub fn vel_name(&self, i: usize) -> String {
        format!("{}_dot", self.coords[i].name)
    }
}

/// FNV-1a 64-bit hash (stable across platforms and Rust versions).
pub fn fnv1a(text: &str) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

/// Loads and resolves a spec file.
pub fn load(path: &Path) -> Result<Model, crate::CodegenError> {
    let text = std::fs::read_to_string(path).map_err(|source| crate::CodegenError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(resolve_text(path, &text)?)
}

/// Parses and resolves spec text (`path` is used for messages and the model name check).
pub fn resolve_text(path: &Path, text: &str) -> Result<Model, SpecError> {
    let lines = LineIndex::new(text);
    let spec: Spec = toml::from_str(text).map_err(|e| {
        let msg = e.message().to_string();
        let (key, entry_start) = key_from_toml_message(text, e.span());
        let location = entry_start
            .or(e.span().map(|s| s.start))
            .map(|o| lines.locate(o))
            .unwrap_or_default();
        SpecError {
            file: path.to_path_buf(),
            location,
            key,
            message: format!("TOML: {msg}"),
        }
    })?;
    let mut r = Resolver {
        model_type: String::new(),
        file: path.to_path_buf(),
        text,
        lines,
        names: HashMap::new(),
        defs: HashMap::new(),
        functions: HashMap::new(),
        feet: HashMap::new(),
        frames: HashMap::new(),
        symbols: HashMap::new(),
    };
    r.run(&spec)
}

/// Best-effort dotted key for a TOML error: the `key =` of the entry the error is in, prefixed
/// by the table header above it; and, when that entry's brackets were still open on an
/// earlier line, the offset of the entry (the error is then really about it).
fn key_from_toml_message(
    text: &str,
    span: Option<std::ops::Range<usize>>,
) -> (String, Option<usize>) {
    let Some(span) = span else {
        return (String::new(), None);
    };
    let at = span.start.min(text.len());
    let mut header = String::new();
    let mut entry_key = String::new();
    let mut entry_offset = 0;
    let mut depth: i32 = 0;
    let mut offset = 0;
    let mut open_entry = None;
    for line in text.split_inclusive('\n') {
        if offset + line.len() <= at || offset == at {
            // lines up to (and including) the error line
        }
        if offset > at {
            break;
        }
        let error_line = at < offset + line.len();
        if error_line && depth > 0 {
            open_entry = Some(entry_offset);
        }
        let trimmed = line.trim();
        if depth == 0 {
            if trimmed.starts_with('[') {
                header = trimmed
                    .trim_start_matches('[')
                    .split(']')
                    .next()
                    .unwrap_or("")
                    .trim()
                    .to_string();
                entry_key.clear();
            } else if let Some((k, _)) = trimmed.split_once('=') {
                entry_key = k.trim().trim_matches('"').to_string();
                entry_offset = offset + (line.len() - line.trim_start().len());
            }
        }
        // Track brackets outside strings to see whether the entry continues on later lines.
        let is_header = depth == 0 && trimmed.starts_with('[') && !trimmed.contains('=');
        let mut in_str: Option<char> = None;
        for c in line.chars() {
            match (in_str, c) {
                (None, '"' | '\'') => in_str = Some(c),
                (Some(q), c) if c == q => in_str = None,
                (None, '#') => break,
                (None, '[' | '{') if !is_header => depth += 1,
                (None, ']' | '}') if depth > 0 => depth -= 1,
                _ => {}
            }
        }
        if in_str.is_some() {
            depth = 0; // an unterminated basic string ends the entry at the line end
        }
        offset += line.len();
    }
    let key = match (header.is_empty(), entry_key.is_empty()) {
        (true, _) => entry_key,
        (false, true) => header,
        (false, false) => format!("{header}.{entry_key}"),
    };
    (key, open_entry)
}

struct Frame {
    angle: Expr,
    kind: FrameKind,
    foot: Option<String>,
}

enum FrameKind {
    Rolling {
        origin: (Expr, Expr),
    },
    Joint {
        parent: String,
        pivot: (Expr, Expr),
        child_pivot: (Expr, Expr),
    },
}

struct Foot {
    /// Contact point (x, y) in the frame and arc length, as expressions of `t`.
    x: Expr,
    y: Expr,
    arc: Expr,
}

struct UserFn {
    args: Vec<String>,
    body: Expr,
}

struct Resolver<'a> {
    /// The generated model type name (CamelCase of the model name), also reserved.
    model_type: String,
    file: PathBuf,
    text: &'a str,
    lines: LineIndex,
    /// Every declared or generated name, with where it was declared.
    names: HashMap<String, String>,
    defs: HashMap<String, Expr>,
    functions: HashMap<String, UserFn>,
    feet: HashMap<String, Foot>,
    frames: HashMap<String, Frame>,
    symbols: HashMap<String, SymKind>,
}

/// What a context admits.
#[derive(Clone, Copy)]
struct Allow {
    coords: bool,
    vels: bool,
}
const CONSTS: Allow = Allow {
    coords: false,
    vels: false,
};
const CONFIG: Allow = Allow {
    coords: true,
    vels: false,
};
const STATE: Allow = Allow {
    coords: true,
    vels: true,
};

impl<'a> Resolver<'a> {
    fn loc(&self, offset: usize) -> Location {
        self.lines.locate(offset)
    }

    fn err_at(&self, offset: usize, key: &str, message: impl Into<String>) -> SpecError {
        SpecError {
            file: self.file.clone(),
            location: self.loc(offset),
            key: key.to_string(),
            message: message.into(),
        }
    }

    fn err<T>(&self, s: &Spanned<T>, key: &str, message: impl Into<String>) -> SpecError {
        self.err_at(s.span().start, key, message)
    }

    /// Offset of the first character of a TOML string's content.
    fn content_start(&self, s: &Str) -> usize {
        let start = s.span().start;
        let rest = &self.text[start..];
        if rest.starts_with("\"\"\"") || rest.starts_with("'''") {
            // TOML drops a newline right after the opening delimiter.
            let after = &rest[3..];
            if after.starts_with("\r\n") {
                start + 5
            } else if after.starts_with('\n') {
                start + 4
            } else {
                start + 3
            }
        } else if rest.starts_with('"') || rest.starts_with('\'') {
            start + 1
        } else {
            start
        }
    }

    fn check_ident(&self, s: &Str, key: &str) -> Result<(), SpecError> {
        let name = s.get_ref();
        let valid = !name.is_empty()
            && name.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
            && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !valid {
            return Err(self.err(
                s,
                key,
                format!(
                    "`{name}` is not a valid name (letters, digits and `_`, starting with a letter)"
                ),
            ));
        }
        if RUST_KEYWORDS.contains(&name.as_str()) {
            return Err(self.err(
                s,
                key,
                format!("`{name}` is a Rust keyword and cannot be used as a name"),
            ));
        }
        if RESERVED.contains(&name.as_str()) || BUILTIN_FUNCTIONS.contains(&name.as_str()) {
            return Err(self.err(s, key, format!("`{name}` is reserved by gaitlab")));
        }
        if !self.model_type.is_empty() && *name == self.model_type {
            return Err(self.err(
                s,
                key,
                format!("`{name}` is the name of the generated model type and cannot be used"),
            ));
        }
        Ok(())
    }

    /// Names that become locals of the generated functions (coordinates).
    fn check_local(&self, s: &Str, key: &str) -> Result<(), SpecError> {
        let name = s.get_ref();
        if RESERVED_LOCALS.contains(&name.as_str()) {
            return Err(self.err(
                s,
                key,
                format!("`{name}` is reserved by the generated code and cannot name a coordinate"),
            ));
        }
        let temp_like = |p: char| {
            name.len() > 1 && name.starts_with(p) && name[1..].chars().all(|c| c.is_ascii_digit())
        };
        if temp_like('t') || temp_like('o') {
            return Err(self.err(
                s,
                key,
                format!(
                    "`{name}` is reserved for generated temporaries and cannot name a coordinate"
                ),
            ));
        }
        Ok(())
    }

    /// Names that become locals of the generated parameter binding (parameters, derived).
    fn check_param_name(&self, s: &Str, key: &str) -> Result<(), SpecError> {
        let name = s.get_ref();
        if RESERVED_PARAMS.contains(&name.as_str()) {
            return Err(self.err(
                s,
                key,
                format!("`{name}` is reserved by the generated code and cannot name a parameter"),
            ));
        }
        Ok(())
    }

    fn declare(&mut self, s: &Str, key: &str, what: &str) -> Result<(), SpecError> {
        self.check_ident(s, key)?;
        self.declare_generated(s.get_ref(), s, key, what)
    }

    fn declare_generated(
        &mut self,
        name: &str,
        at: &Str,
        key: &str,
        what: &str,
    ) -> Result<(), SpecError> {
        if let Some(prev) = self.names.get(name) {
            return Err(self.err(
                at,
                key,
                format!("duplicate name `{name}`: already declared as {prev}"),
            ));
        }
        let (l, c) = {
            let loc = self.loc(at.span().start);
            (loc.line, loc.column)
        };
        self.names
            .insert(name.to_string(), format!("{what} (line {l}, column {c})"));
        let _ = c;
        Ok(())
    }

    /// Parses and resolves the expression in `s`.
    fn expr(&self, s: &Str, key: &str, allow: Allow) -> Result<Expr, SpecError> {
        let base = self.content_start(s);
        let e = expr::parse(s.get_ref())
            .map_err(|pe| self.err_at(base + pe.offset, key, pe.message))?;
        self.resolve(&e, base, key, allow, &HashMap::new())
    }

    fn comparison(&self, s: &Str, key: &str, allow: Allow) -> Result<(Expr, String), SpecError> {
        let base = self.content_start(s);
        let (l, cmp, r) = expr::parse_comparison(s.get_ref())
            .map_err(|pe| self.err_at(base + pe.offset, key, pe.message))?;
        let l = self.resolve(&l, base, key, allow, &HashMap::new())?;
        let r = self.resolve(&r, base, key, allow, &HashMap::new())?;
        // Positive when the comparison holds.
        let v = match cmp {
            Cmp::Lt | Cmp::Le => Expr::sub(r, l),
            Cmp::Gt | Cmp::Ge => Expr::sub(l, r),
        };
        Ok((v, s.get_ref().clone()))
    }

    fn resolve(
        &self,
        e: &Expr,
        base: usize,
        key: &str,
        allow: Allow,
        locals: &HashMap<String, Expr>,
    ) -> Result<Expr, SpecError> {
        let rec = |x: &Expr| self.resolve(x, base, key, allow, locals).map(Box::new);
        Ok(match e {
            Expr::Num(_) => e.clone(),
            Expr::Sym { name, span } => {
                if let Some(v) = locals.get(name) {
                    return Ok(v.clone());
                }
                if name == "pi" {
                    return Ok(Expr::sym("pi"));
                }
                if let Some(d) = self.defs.get(name) {
                    return self
                        .check_allowed(d, base + span.0, key, allow, name)
                        .map(|_| d.clone());
                }
                match self.symbols.get(name) {
                    Some(SymKind::Const) => Expr::sym(name),
                    Some(SymKind::Coord(_)) if allow.coords => Expr::sym(name),
                    Some(SymKind::Vel(_)) if allow.vels => Expr::sym(name),
                    Some(SymKind::Coord(_)) => {
                        return Err(self.err_at(
                            base + span.0,
                            key,
                            format!("coordinate `{name}` is not allowed here (only parameters)"),
                        ));
                    }
                    Some(SymKind::Vel(_)) => {
                        return Err(self.err_at(
                            base + span.0,
                            key,
                            format!("velocity `{name}` is not allowed here (only positions)"),
                        ));
                    }
                    None => {
                        let what = if self.functions.contains_key(name)
                            || BUILTIN_FUNCTIONS.contains(&name.as_str())
                        {
                            format!("`{name}` is a function; call it with arguments")
                        } else if let Some(decl) = self.names.get(name) {
                            format!("`{name}` is {decl} and cannot be used in an expression")
                        } else {
                            let hint = self
                                .suggest(name)
                                .map(|s| format!(" (did you mean `{s}`?)"))
                                .unwrap_or_default();
                            format!("unknown symbol `{name}`{hint}")
                        };
                        return Err(self.err_at(base + span.0, key, what));
                    }
                }
            }
            Expr::Neg(a) => Expr::Neg(rec(a)?),
            Expr::Add(a, b) => Expr::Add(rec(a)?, rec(b)?),
            Expr::Sub(a, b) => Expr::Sub(rec(a)?, rec(b)?),
            Expr::Mul(a, b) => Expr::Mul(rec(a)?, rec(b)?),
            Expr::Div(a, b) => Expr::Div(rec(a)?, rec(b)?),
            Expr::Pow(a, b) => Expr::Pow(rec(a)?, rec(b)?),
            Expr::Call { name, args, span } => {
                let at = base + span.0;
                let args: Vec<Expr> = args
                    .iter()
                    .map(|a| self.resolve(a, base, key, allow, locals))
                    .collect::<Result<_, _>>()?;
                let arity = |n: usize| -> Result<(), SpecError> {
                    if args.len() != n {
                        Err(self.err_at(
                            at,
                            key,
                            format!(
                                "`{name}` takes {n} argument{}, {} given",
                                if n == 1 { "" } else { "s" },
                                args.len()
                            ),
                        ))
                    } else {
                        Ok(())
                    }
                };
                if BUILTIN_FUNCTIONS.contains(&name.as_str()) {
                    arity(1)?;
                    Expr::call(name, args)
                } else if let Some(f) = self.functions.get(name) {
                    arity(f.args.len())?;
                    let map: HashMap<&str, &Expr> =
                        f.args.iter().map(|s| s.as_str()).zip(args.iter()).collect();
                    let body = f.body.substitute(&|s| map.get(s).map(|e| (*e).clone()));
                    self.check_allowed(&body, at, key, allow, name)?;
                    body
                } else if let Some((foot, part)) = self.foot_function(name) {
                    arity(1)?;
                    let f = &self.feet[foot];
                    let body = match part {
                        'x' => &f.x,
                        'y' => &f.y,
                        _ => &f.arc,
                    };
                    let t = args[0].clone();
                    body.substitute(&|s| (s == "t").then(|| t.clone()))
                } else {
                    let hint = self
                        .suggest_function(name)
                        .map(|s| format!(" (did you mean `{s}`?)"))
                        .unwrap_or_default();
                    return Err(self.err_at(at, key, format!("undefined function `{name}`{hint}")));
                }
            }
        })
    }

    fn check_allowed(
        &self,
        d: &Expr,
        at: usize,
        key: &str,
        allow: Allow,
        name: &str,
    ) -> Result<(), SpecError> {
        let mut bad: Option<(&str, String)> = None;
        d.visit_symbols(&mut |s, _| {
            if bad.is_some() {
                return;
            }
            match self.symbols.get(s) {
                Some(SymKind::Coord(_)) if !allow.coords => {
                    bad = Some(("coordinate", s.to_string()))
                }
                Some(SymKind::Vel(_)) if !allow.vels => bad = Some(("velocity", s.to_string())),
                _ => {}
            }
        });
        match bad {
            Some((what, sym)) => Err(self.err_at(
                at,
                key,
                format!(
                    "`{name}` depends on {what} `{sym}`, which is not allowed here{}",
                    if what == "coordinate" {
                        " (only parameters)"
                    } else {
                        " (only positions)"
                    }
                ),
            )),
            None => Ok(()),
        }
    }

    fn foot_function(&self, name: &str) -> Option<(&str, char)> {
        for suffix in ['x', 'y', 's'] {
            if let Some(stem) = name.strip_suffix(&format!("_{suffix}")) {
                if let Some((k, _)) = self.feet.get_key_value(stem) {
                    return Some((k.as_str(), suffix));
                }
            }
        }
        None
    }

    /// A close name among those an expression may use (symbols and definitions).
    fn suggest(&self, name: &str) -> Option<String> {
        let mut candidates: Vec<&str> = self
            .defs
            .keys()
            .chain(self.symbols.keys())
            .map(|s| s.as_str())
            .collect();
        candidates.push("pi");
        best_match(name, candidates.into_iter())
    }

    /// A close declared name of any kind (frames, modes, ...).
    fn suggest_any(&self, name: &str) -> Option<String> {
        best_match(name, self.names.keys().map(|s| s.as_str()))
    }

    /// A close function name: built-in, user-defined or a foot-shape function.
    fn suggest_function(&self, name: &str) -> Option<String> {
        let mut c: Vec<String> = BUILTIN_FUNCTIONS.iter().map(|s| s.to_string()).collect();
        c.extend(self.functions.keys().cloned());
        for f in self.feet.keys() {
            for part in ["x", "y", "s"] {
                c.push(format!("{f}_{part}"));
            }
        }
        best_match(name, c.iter().map(|s| s.as_str()))
    }

    fn pair(
        &self,
        v: &Spanned<Vec<Str>>,
        key: &str,
        allow: Allow,
    ) -> Result<(Expr, Expr), SpecError> {
        if v.get_ref().len() != 2 {
            return Err(self.err(
                v,
                key,
                format!(
                    "expected two expressions [x, y], found {}",
                    v.get_ref().len()
                ),
            ));
        }
        Ok((
            self.expr(&v.get_ref()[0], &format!("{key}[0]"), allow)?,
            self.expr(&v.get_ref()[1], &format!("{key}[1]"), allow)?,
        ))
    }

    /// Position in the slope frame of point `p` given in frame `f`.
    fn frame_point(&self, f: &str, p: (Expr, Expr)) -> (Expr, Expr) {
        let fr = &self.frames[f];
        let phi = self.frame_angle(f);
        let (c, s) = (
            Expr::call("cos", vec![phi.clone()]),
            Expr::call("sin", vec![phi.clone()]),
        );
        // Rotation of the thesis (3.7, 3.10): (px, py) -> (px cos φ + py sin φ, -px sin φ + py cos φ).
        let rot = |px: Expr, py: Expr| {
            (
                Expr::add(
                    Expr::mul(px.clone(), c.clone()),
                    Expr::mul(py.clone(), s.clone()),
                ),
                Expr::add(
                    Expr::neg(Expr::mul(px, s.clone())),
                    Expr::mul(py, c.clone()),
                ),
            )
        };
        match &fr.kind {
            FrameKind::Rolling { origin } => {
                let foot = &self.feet[fr.foot.as_ref().expect("rolling frames have feet")];
                let at = |e: &Expr| e.substitute(&|s| (s == "t").then(|| phi.clone()));
                let (cx, cy, arc) = (at(&foot.x), at(&foot.y), at(&foot.arc));
                let (rx, ry) = rot(Expr::sub(p.0, cx), Expr::sub(p.1, cy));
                (
                    Expr::add(Expr::add(origin.0.clone(), arc), rx),
                    Expr::add(origin.1.clone(), ry),
                )
            }
            FrameKind::Joint {
                parent,
                pivot,
                child_pivot,
            } => {
                let (px, py) = self.frame_point(parent, pivot.clone());
                let (rx, ry) = rot(
                    Expr::sub(p.0, child_pivot.0.clone()),
                    Expr::sub(p.1, child_pivot.1.clone()),
                );
                (Expr::add(px, rx), Expr::add(py, ry))
            }
        }
    }

    /// Absolute angle of frame `f` from the slope normal.
    fn frame_angle(&self, f: &str) -> Expr {
        let fr = &self.frames[f];
        match &fr.kind {
            FrameKind::Rolling { .. } => fr.angle.clone(),
            FrameKind::Joint { parent, .. } => {
                Expr::add(self.frame_angle(parent), fr.angle.clone())
            }
        }
    }

    /// Contact point of the foot of frame `f` (thesis 3.25–3.26).
    fn contact_point(&self, f: &str) -> Option<(Expr, Expr)> {
        let fr = &self.frames[f];
        let foot = &self.feet[fr.foot.as_ref()?];
        let phi = self.frame_angle(f);
        let at = |e: &Expr| e.substitute(&|s| (s == "t").then(|| phi.clone()));
        Some(self.frame_point(f, (at(&foot.x), at(&foot.y))))
    }

    fn frame_ref(&self, s: &Str, key: &str) -> Result<String, SpecError> {
        if self.frames.contains_key(s.get_ref()) {
            Ok(s.get_ref().clone())
        } else {
            let hint = self
                .suggest_any(s.get_ref())
                .map(|x| format!(" (did you mean `{x}`?)"))
                .unwrap_or_default();
            Err(self.err(s, key, format!("unknown frame `{}`{hint}", s.get_ref())))
        }
    }

    fn constraint_index(
        &self,
        constraints: &[Constraint],
        s: &Str,
        key: &str,
    ) -> Result<usize, SpecError> {
        constraints
            .iter()
            .position(|c| &c.name == s.get_ref())
            .ok_or_else(|| self.err(s, key, format!("unknown constraint `{}`", s.get_ref())))
    }

    fn coord_ref(&self, s: &Str, key: &str) -> Result<usize, SpecError> {
        match self.symbols.get(s.get_ref()) {
            Some(SymKind::Coord(i)) => Ok(*i),
            _ => {
                let hint = self
                    .suggest(s.get_ref())
                    .map(|x| format!(" (did you mean `{x}`?)"))
                    .unwrap_or_default();
                Err(self.err(
                    s,
                    key,
                    format!("`{}` is not a coordinate{hint}", s.get_ref()),
                ))
            }
        }
    }

    fn run(&mut self, spec: &Spec) -> Result<Model, SpecError> {
        let m = &spec.model;
        self.check_ident(&m.name, "model.name")?;
        self.model_type = m
            .name
            .get_ref()
            .split('_')
            .filter(|p| !p.is_empty())
            .map(|p| {
                let mut c = p.chars();
                c.next()
                    .map(|f| f.to_ascii_uppercase().to_string() + c.as_str())
                    .unwrap_or_default()
            })
            .collect();
        let stem = self.file.file_stem().and_then(|s| s.to_str()).unwrap_or("");
        if !stem.is_empty() && stem != m.name.get_ref() {
            return Err(self.err(
                &m.name,
                "model.name",
                format!(
                    "model name `{}` must match the file name `{stem}.toml`",
                    m.name.get_ref()
                ),
            ));
        }

        // Legs.
        let legs = match &spec.legs {
            None => None,
            Some(l) => {
                let two = |v: &Spanned<Vec<Str>>, key: &str| -> Result<[String; 2], SpecError> {
                    match v.get_ref().as_slice() {
                        [a, b] if a.get_ref() != b.get_ref() => {
                            Ok([a.get_ref().clone(), b.get_ref().clone()])
                        }
                        _ => Err(self.err(v, key, "expected exactly two different names")),
                    }
                };
                let names = two(&l.names, "legs.names")?;
                let roles = two(&l.roles, "legs.roles")?;
                for (v, key) in [(&l.names, "legs.names"), (&l.roles, "legs.roles")] {
                    for s in v.get_ref() {
                        if !s.get_ref().chars().all(|c| c.is_ascii_alphanumeric())
                            || s.get_ref().is_empty()
                        {
                            return Err(self.err(
                                s,
                                key,
                                "leg names and role suffixes must be alphanumeric",
                            ));
                        }
                    }
                }
                Some((
                    Legs {
                        names,
                        roles,
                        per_leg: l
                            .per_leg
                            .get_ref()
                            .iter()
                            .map(|s| s.get_ref().clone())
                            .collect(),
                    },
                    l,
                ))
            }
        };

        // Parameters.
        let mut params = Vec::new();
        for (name, decl) in &spec.parameters {
            let key = format!("parameters.{}", name.get_ref());
            self.check_param_name(name, &key)?;
            self.declare(name, &key, "a parameter")?;
            let d = decl.get_ref();
            let v = *d.value.get_ref();
            if !v.is_finite() {
                return Err(self.err(
                    &d.value,
                    &format!("{key}.value"),
                    "the default value must be finite",
                ));
            }
            let mut leg = None;
            if let Some((l, _)) = &legs {
                for base in &l.per_leg {
                    for (i, ln) in l.names.iter().enumerate() {
                        if name.get_ref() == &format!("{base}_{ln}") {
                            leg = Some((base.clone(), i));
                        }
                    }
                }
            }
            params.push(Param {
                name: name.get_ref().clone(),
                default: v,
                unit: d.unit.get_ref().clone(),
                doc: d.doc.get_ref().clone(),
                leg,
                line: self.loc(name.span().start).line,
            });
            self.symbols.insert(name.get_ref().clone(), SymKind::Const);
        }

        // Role-bound per-leg parameters.
        let mut role_params = Vec::new();
        if let Some((l, decl)) = &legs {
            for (bi, base) in l.per_leg.iter().enumerate() {
                let at = &decl.per_leg.get_ref()[bi];
                for ln in &l.names {
                    let pname = format!("{base}_{ln}");
                    if !params.iter().any(|p| p.name == pname) {
                        return Err(self.err(at, "legs.per_leg", format!("per-leg parameter `{base}` needs a parameter `{pname}` in [parameters]")));
                    }
                }
                for (role, suffix) in l.roles.iter().enumerate() {
                    let rname = format!("{base}_{suffix}");
                    self.declare_generated(
                        &rname,
                        at,
                        "legs.per_leg",
                        "a role-bound per-leg parameter",
                    )?;
                    self.symbols.insert(rname.clone(), SymKind::Const);
                    role_params.push(RoleParam {
                        name: rname,
                        base: base.clone(),
                        role,
                    });
                }
            }
        }
        let legs = legs.map(|(l, _)| l);

        // Coordinates.
        let mut coords = Vec::new();
        for (name, decl) in &spec.coordinates {
            let key = format!("coordinates.{}", name.get_ref());
            self.check_local(name, &key)?;
            self.declare(name, &key, "a coordinate")?;
            let i = coords.len();
            let vel = format!("{}_dot", name.get_ref());
            self.declare_generated(&vel, name, &key, "the velocity of a coordinate")?;
            self.symbols
                .insert(name.get_ref().clone(), SymKind::Coord(i));
            self.symbols.insert(vel, SymKind::Vel(i));
            coords.push(Coord {
                name: name.get_ref().clone(),
                unit: decl.get_ref().unit.get_ref().clone(),
                doc: decl.get_ref().doc.get_ref().clone(),
            });
        }
        if coords.is_empty() {
            return Err(self.err(&m.name, "coordinates", "the spec declares no [coordinates]; a walker needs at least one generalized coordinate"));
        }

        // Derived parameters, in declaration order (each may use earlier ones).
        let mut derived = Vec::new();
        for (name, decl) in &spec.derived {
            let key = format!("derived.{}", name.get_ref());
            self.check_param_name(name, &key)?;
            self.declare(name, &key, "a derived parameter")?;
            let d = decl.get_ref();
            let e = self.expr(&d.expr, &format!("{key}.expr"), CONSTS)?;
            derived.push(Derived {
                name: name.get_ref().clone(),
                expr: e,
                text: d.expr.get_ref().clone(),
                unit: d
                    .unit
                    .as_ref()
                    .map(|u| u.get_ref().clone())
                    .unwrap_or_default(),
                doc: d
                    .doc
                    .as_ref()
                    .map(|u| u.get_ref().clone())
                    .unwrap_or_default(),
            });
            self.symbols.insert(name.get_ref().clone(), SymKind::Const);
        }

        // Feet (before functions and definitions so both may use them).
        for (name, decl) in &spec.feet {
            let key = format!("feet.{}", name.get_ref());
            self.declare(name, &key, "a foot")?;
            let d = decl.get_ref();
            let shape = d.shape.get_ref().as_str();
            if !matches!(shape, "point" | "circle" | "curve") {
                return Err(self.err(
                    &d.shape,
                    &format!("{key}.shape"),
                    format!("unknown foot shape `{shape}` (expected `point`, `circle` or `curve`)"),
                ));
            }
            if shape != "circle" {
                if let Some(r) = &d.radius {
                    return Err(self.err(
                        r,
                        &format!("{key}.radius"),
                        format!("`radius` applies only to circular feet, not `{shape}`"),
                    ));
                }
            }
            if shape != "curve" {
                for (field, v) in [("x", &d.x), ("y", &d.y), ("arc", &d.arc)] {
                    if let Some(v) = v {
                        return Err(self.err(
                            v,
                            &format!("{key}.{field}"),
                            format!("`{field}` applies only to `curve` feet, not `{shape}`"),
                        ));
                    }
                }
            }
            let foot = match shape {
                "point" => Foot {
                    x: Expr::num(0),
                    y: Expr::num(0),
                    arc: Expr::num(0),
                },
                "circle" => {
                    let r = d
                        .radius
                        .as_ref()
                        .ok_or_else(|| self.err(decl, &key, "a circular foot needs `radius`"))?;
                    let r = self.expr(r, &format!("{key}.radius"), CONSTS)?;
                    let t = Expr::sym("t");
                    // Thesis 3.2–3.4.
                    Foot {
                        x: Expr::mul(r.clone(), Expr::call("sin", vec![t.clone()])),
                        y: Expr::sub(
                            r.clone(),
                            Expr::mul(r.clone(), Expr::call("cos", vec![t.clone()])),
                        ),
                        arc: Expr::mul(r, t),
                    }
                }
                "curve" => {
                    let mut parts = Vec::new();
                    for (field, v) in [("x", &d.x), ("y", &d.y), ("arc", &d.arc)] {
                        let s = v.as_ref().ok_or_else(|| self.err(decl, &key, format!("a `curve` foot needs `{field}` (an expression of the contact angle `t`)")))?;
                        let base = self.content_start(s);
                        let e = expr::parse(s.get_ref()).map_err(|pe| {
                            self.err_at(base + pe.offset, &format!("{key}.{field}"), pe.message)
                        })?;
                        let mut locals = HashMap::new();
                        locals.insert("t".to_string(), Expr::sym("t"));
                        parts.push(self.resolve(
                            &e,
                            base,
                            &format!("{key}.{field}"),
                            CONSTS,
                            &locals,
                        )?);
                    }
                    let arc = parts.pop().unwrap();
                    let y = parts.pop().unwrap();
                    let x = parts.pop().unwrap();
                    Foot { x, y, arc }
                }
                other => {
                    return Err(self.err(
                        &d.shape,
                        &format!("{key}.shape"),
                        format!(
                            "unknown foot shape `{other}` (expected `point`, `circle` or `curve`)"
                        ),
                    ));
                }
            };
            for part in ["x", "y", "s"] {
                self.declare_generated(
                    &format!("{}_{part}", name.get_ref()),
                    name,
                    &key,
                    "a foot-shape function",
                )?;
            }
            self.feet.insert(name.get_ref().clone(), foot);
        }

        // User functions.
        for (name, decl) in &spec.functions {
            let key = format!("functions.{}", name.get_ref());
            self.declare(name, &key, "a function")?;
            let d = decl.get_ref();
            let mut locals = HashMap::new();
            let mut args = Vec::new();
            for a in d.args.get_ref() {
                self.check_ident(a, &format!("{key}.args"))?;
                if args.contains(a.get_ref()) {
                    return Err(self.err(
                        a,
                        &format!("{key}.args"),
                        format!("argument `{}` is declared twice", a.get_ref()),
                    ));
                }
                if self.names.contains_key(a.get_ref()) {
                    return Err(self.err(
                        a,
                        &format!("{key}.args"),
                        format!("argument `{}` shadows a declared name", a.get_ref()),
                    ));
                }
                locals.insert(a.get_ref().clone(), Expr::sym(a.get_ref()));
                args.push(a.get_ref().clone());
            }
            let base = self.content_start(&d.expr);
            let e = expr::parse(d.expr.get_ref())
                .map_err(|pe| self.err_at(base + pe.offset, &format!("{key}.expr"), pe.message))?;
            let body = self.resolve(&e, base, &format!("{key}.expr"), STATE, &locals)?;
            self.functions
                .insert(name.get_ref().clone(), UserFn { args, body });
        }

        // Definitions (each may use earlier ones).
        for (name, s) in &spec.definitions {
            let key = format!("definitions.{}", name.get_ref());
            self.declare(name, &key, "a definition")?;
            let e = self.expr(s, &key, STATE)?;
            self.defs.insert(name.get_ref().clone(), e);
        }

        // Frames (a frame may only refer to earlier frames).
        for (name, decl) in &spec.frames {
            let key = format!("frames.{}", name.get_ref());
            self.declare(name, &key, "a frame")?;
            let d = decl.get_ref();
            let angle = self.expr(&d.angle, &format!("{key}.angle"), CONFIG)?;
            let foot = match &d.foot {
                Some(f) if self.feet.contains_key(f.get_ref()) => Some(f.get_ref().clone()),
                Some(f) => {
                    return Err(self.err(
                        f,
                        &format!("{key}.foot"),
                        format!("unknown foot `{}`", f.get_ref()),
                    ));
                }
                None => None,
            };
            let kind = if d.rolls {
                for (field, v) in [("pivot", &d.pivot), ("child_pivot", &d.child_pivot)] {
                    if let Some(v) = v {
                        return Err(self.err(v, &format!("{key}.{field}"), format!("`{field}` applies to jointed frames; a rolling frame is placed by `origin`")));
                    }
                }
                if foot.is_none() {
                    return Err(self.err(decl, &key, "a rolling frame needs a `foot`"));
                }
                if d.parent.is_some() {
                    return Err(self.err(
                        decl,
                        &key,
                        "a rolling frame rolls on the ground and has no `parent`",
                    ));
                }
                let o = d.origin.as_ref().ok_or_else(|| {
                    self.err(decl, &key, "a rolling frame needs `origin = [x, y]`")
                })?;
                FrameKind::Rolling {
                    origin: self.pair(o, &format!("{key}.origin"), CONFIG)?,
                }
            } else {
                if let Some(o) = &d.origin {
                    return Err(self.err(o, &format!("{key}.origin"), "`origin` applies to rolling frames; a jointed frame is placed by `pivot` and `child_pivot`"));
                }
                let p = d.parent.as_ref().ok_or_else(|| {
                    self.err(
                        decl,
                        &key,
                        "a frame needs either `rolls = true` or a `parent`",
                    )
                })?;
                let parent = self.frame_ref(p, &format!("{key}.parent"))?;
                let pv = d.pivot.as_ref().ok_or_else(|| {
                    self.err(
                        decl,
                        &key,
                        "a jointed frame needs `pivot = [x, y]` (in the parent frame)",
                    )
                })?;
                let cp = d.child_pivot.as_ref().ok_or_else(|| {
                    self.err(
                        decl,
                        &key,
                        "a jointed frame needs `child_pivot = [x, y]` (in this frame)",
                    )
                })?;
                FrameKind::Joint {
                    parent,
                    pivot: self.pair(pv, &format!("{key}.pivot"), CONFIG)?,
                    child_pivot: self.pair(cp, &format!("{key}.child_pivot"), CONFIG)?,
                }
            };
            self.frames
                .insert(name.get_ref().clone(), Frame { angle, kind, foot });
            let abs = self.frame_angle(name.get_ref());
            let aname = format!("{}_angle", name.get_ref());
            self.declare_generated(&aname, name, &key, "the absolute angle of a frame")?;
            self.defs.insert(aname, abs);
        }

        // Points (defining NAME_x and NAME_y for later use).
        let mut points = Vec::new();
        for (name, decl) in &spec.points {
            let key = format!("points.{}", name.get_ref());
            self.declare(name, &key, "a point")?;
            let d = decl.get_ref();
            let (x, y) = self.position(decl, &key, &d.frame, &d.at, &d.x, &d.y, &d.contact)?;
            for (suffix, e) in [("x", &x), ("y", &y)] {
                let n = format!("{}_{suffix}", name.get_ref());
                self.declare_generated(&n, name, &key, "a point coordinate")?;
                self.defs.insert(n, e.clone());
            }
            points.push(Point {
                name: name.get_ref().clone(),
                doc: doc(&d.doc),
                x,
                y,
            });
        }

        // Bodies.
        let mut bodies = Vec::new();
        for (name, decl) in &spec.bodies {
            let key = format!("bodies.{}", name.get_ref());
            // Body names have their own namespace (they are not symbols in expressions).
            self.check_ident(name, &key)?;
            if bodies.iter().any(|b: &Body| &b.name == name.get_ref()) {
                return Err(self.err(name, &key, format!("duplicate body `{}`", name.get_ref())));
            }
            let d = decl.get_ref();
            let mass = self.expr(&d.mass, &format!("{key}.mass"), CONSTS)?;
            let inertia = d
                .inertia
                .as_ref()
                .map(|s| self.expr(s, &format!("{key}.inertia"), CONSTS))
                .transpose()?;
            let (x, y) = self.position(decl, &key, &d.frame, &d.at, &d.x, &d.y, &None)?;
            let angle = match (&d.frame, &d.angle) {
                (Some(f), None) => Some(self.frame_angle(f.get_ref())),
                (None, Some(a)) => Some(self.expr(a, &format!("{key}.angle"), CONFIG)?),
                (None, None) => None,
                (Some(_), Some(a)) => {
                    return Err(self.err(
                        a,
                        &format!("{key}.angle"),
                        "a body in a frame takes the frame's angle; remove `angle`",
                    ));
                }
            };
            if inertia.is_some() && angle.is_none() {
                return Err(self.err(decl, &key, "a rigid body with `inertia` needs an orientation: put it in a `frame` or give `angle`"));
            }
            bodies.push(Body {
                name: name.get_ref().clone(),
                doc: doc(&d.doc),
                mass,
                inertia,
                x,
                y,
                angle,
                mass_line: self.loc(d.mass.span().start).line,
                mass_key: format!("{key}.mass"),
            });
        }
        if bodies.is_empty() {
            return Err(self.err(
                &m.name,
                "bodies",
                "the spec declares no [bodies]; there is nothing to move",
            ));
        }

        // Gravity and potentials.
        let gravity = match &spec.gravity {
            None => None,
            Some(g) => {
                let gd = g.get_ref();
                let gg = self.expr(&gd.g, "gravity.g", CONSTS)?;
                let slope = gd
                    .slope
                    .as_ref()
                    .map(|s| self.expr(s, "gravity.slope", CONSTS))
                    .transpose()?
                    .unwrap_or(Expr::num(0));
                Some((gg, slope))
            }
        };
        let mut potentials = Vec::new();
        for (name, decl) in &spec.potentials {
            let key = format!("potentials.{}", name.get_ref());
            self.declare(name, &key, "a potential")?;
            potentials.push(Potential {
                name: name.get_ref().clone(),
                doc: doc(&decl.get_ref().doc),
                expr: self.expr(&decl.get_ref().expr, &format!("{key}.expr"), CONFIG)?,
            });
        }

        // Constraints.
        let mut constraints = Vec::new();
        for (name, decl) in &spec.constraints {
            let key = format!("constraints.{}", name.get_ref());
            self.declare(name, &key, "a constraint")?;
            let d = decl.get_ref();
            let equations = match (&d.equations, &d.rolling) {
                (Some(eqs), None) => {
                    if eqs.get_ref().is_empty() {
                        return Err(self.err(
                            eqs,
                            &format!("{key}.equations"),
                            "a constraint needs at least one equation",
                        ));
                    }
                    eqs.get_ref()
                        .iter()
                        .enumerate()
                        .map(|(i, s)| self.expr(s, &format!("{key}.equations[{i}]"), CONFIG))
                        .collect::<Result<Vec<_>, _>>()?
                }
                (None, Some(f)) => {
                    let f = self.frame_ref(f, &format!("{key}.rolling"))?;
                    let (cx, cy) = self.contact_point(&f).ok_or_else(|| {
                        self.err(decl, &key, format!("frame `{f}` has no foot to roll on"))
                    })?;
                    let fr = &self.frames[&f];
                    let foot = &self.feet[fr.foot.as_ref().unwrap()];
                    let phi = self.frame_angle(&f);
                    let arc = foot.arc.substitute(&|s| (s == "t").then(|| phi.clone()));
                    // Rolling without slip (thesis 5.20–5.21): X_c − s(φ) and Y_c stay at their values at touch-down.
                    vec![Expr::sub(cx, arc), cy]
                }
                _ => {
                    return Err(self.err(
                        decl,
                        &key,
                        "a constraint needs exactly one of `equations` or `rolling`",
                    ));
                }
            };
            constraints.push(Constraint {
                name: name.get_ref().clone(),
                doc: doc(&d.doc),
                equations,
            });
        }

        // Scalars.
        let mut scalars = Vec::new();
        for (name, decl) in &spec.scalars {
            let key = format!("scalars.{}", name.get_ref());
            self.declare(name, &key, "a scalar output")?;
            let d = decl.get_ref();
            scalars.push(ScalarOut {
                name: name.get_ref().clone(),
                unit: d
                    .unit
                    .as_ref()
                    .map(|u| u.get_ref().clone())
                    .unwrap_or_default(),
                doc: doc(&d.doc),
                expr: self.expr(&d.expr, &format!("{key}.expr"), STATE)?,
            });
        }

        // Modes (names first so that guards may refer to any mode).
        let mut mode_names: Vec<String> = Vec::new();
        for (i, md) in spec.modes.iter().enumerate() {
            let key = format!("modes[{i}].name");
            let n = &md.get_ref().name;
            self.declare(n, &key, "a mode")?;
            mode_names.push(n.get_ref().clone());
        }
        if spec.modes.is_empty() {
            return Err(self.err(
                &m.name,
                "modes",
                "the spec declares no [[modes]]; declare at least one",
            ));
        }
        let reset_names: Vec<String> = spec.resets.keys().map(|k| k.get_ref().clone()).collect();
        let mut modes = Vec::new();
        for (mi, md) in spec.modes.iter().enumerate() {
            let d = md.get_ref();
            let mk = format!("modes[{mi}]");
            let mut locked = Vec::new();
            for s in &d.locked {
                let c = self.coord_ref(s, &format!("{mk}.locked"))?;
                if locked.contains(&c) {
                    return Err(self.err(
                        s,
                        &format!("{mk}.locked"),
                        format!("`{}` is locked twice", s.get_ref()),
                    ));
                }
                locked.push(c);
            }
            locked.sort();
            if locked.len() == coords.len() {
                return Err(self.err(md, &mk, "a mode must leave at least one coordinate free"));
            }
            let cons = d
                .constraints
                .iter()
                .map(|s| self.constraint_index(&constraints, s, &format!("{mk}.constraints")))
                .collect::<Result<Vec<_>, _>>()?;
            let mut guards = Vec::new();
            for (gi, g) in d.guards.iter().enumerate() {
                let gk = format!("{mk}.guards[{gi}]");
                let gd = g.get_ref();
                self.check_ident(&gd.name, &format!("{gk}.name"))?;
                if guards.iter().any(|x: &Guard| &x.name == gd.name.get_ref()) {
                    return Err(self.err(
                        &gd.name,
                        &format!("{gk}.name"),
                        format!(
                            "duplicate guard `{}` in mode `{}`",
                            gd.name.get_ref(),
                            d.name.get_ref()
                        ),
                    ));
                }
                let function = self.expr(&gd.when, &format!("{gk}.when"), STATE)?;
                let direction = match gd.direction.get_ref().as_str() {
                    "rising" => Direction::Rising,
                    "falling" => Direction::Falling,
                    "either" => Direction::Either,
                    other => return Err(self.err(
                        &gd.direction,
                        &format!("{gk}.direction"),
                        format!(
                            "unknown direction `{other}` (expected `rising`, `falling` or `either`)"
                        ),
                    )),
                };
                let mut conditions = Vec::new();
                let mut texts = vec![format!(
                    "{} crosses zero ({})",
                    gd.when.get_ref(),
                    gd.direction.get_ref()
                )];
                for (ci, c) in gd.require.iter().enumerate() {
                    let (e, t) = self.comparison(c, &format!("{gk}.require[{ci}]"), STATE)?;
                    conditions.push(e);
                    texts.push(t);
                }
                let action = match (&gd.fail, &gd.next) {
                    (Some(msg), None) => {
                        if let Some(r) = &gd.reset {
                            return Err(self.err(
                                r,
                                &format!("{gk}.reset"),
                                "a failing guard has no reset",
                            ));
                        }
                        Action::Fail {
                            message: msg.get_ref().clone(),
                        }
                    }
                    (None, Some(n)) => {
                        let next = mode_names
                            .iter()
                            .position(|x| x == n.get_ref())
                            .ok_or_else(|| {
                                self.err(
                                    n,
                                    &format!("{gk}.next"),
                                    format!("unknown mode `{}`", n.get_ref()),
                                )
                            })?;
                        let reset = match &gd.reset {
                            None => None,
                            Some(r) => Some(
                                reset_names
                                    .iter()
                                    .position(|x| x == r.get_ref())
                                    .ok_or_else(|| {
                                        self.err(
                                            r,
                                            &format!("{gk}.reset"),
                                            format!("unknown reset `{}`", r.get_ref()),
                                        )
                                    })?,
                            ),
                        };
                        Action::Transition { next, reset }
                    }
                    _ => return Err(self.err(
                        g,
                        &gk,
                        "a guard needs exactly one of `next` (with an optional `reset`) or `fail`",
                    )),
                };
                guards.push(Guard {
                    name: gd.name.get_ref().clone(),
                    function,
                    direction,
                    conditions,
                    action,
                    text: texts.join("; "),
                });
            }
            modes.push(Mode {
                name: d.name.get_ref().clone(),
                doc: doc(&d.doc),
                locked,
                constraints: cons,
                guards,
            });
        }

        // Resets.
        let nq = coords.len();
        let mut resets = Vec::new();
        for (name, decl) in &spec.resets {
            let key = format!("resets.{}", name.get_ref());
            self.declare(name, &key, "a reset")?;
            let d = decl.get_ref();
            let mut text = Vec::new();
            let full = |table: &spec::Table<Str>,
                        what: &str,
                        text: &mut Vec<(String, String)>|
             -> Result<(Option<Vec<Expr>>, Vec<usize>), SpecError> {
                if table.is_empty() {
                    return Ok((None, vec![]));
                }
                let mut v: Vec<Expr> = coords.iter().map(|c| Expr::sym(&c.name)).collect();
                let mut which = Vec::new();
                for (c, e) in table {
                    let ci = self.coord_ref(c, &format!("{key}.{what}"))?;
                    v[ci] = self.expr(e, &format!("{key}.{what}.{}", c.get_ref()), CONFIG)?;
                    which.push(ci);
                    text.push((format!("{what} {}", c.get_ref()), e.get_ref().clone()));
                }
                Ok((Some(v), which))
            };
            let (set, set_coords) = full(&d.set, "set", &mut text)?;
            let (map, _) = full(&d.map, "map", &mut text)?;
            let contact = d
                .contact
                .iter()
                .map(|s| self.constraint_index(&constraints, s, &format!("{key}.contact")))
                .collect::<Result<Vec<_>, _>>()?;
            if let (Some(p), false) = (&d.push_off, d.impact.get_ref() == "energy_conserving") {
                return Err(self.err(
                    p,
                    &format!("{key}.push_off"),
                    "`push_off` applies only to `impact = \"energy_conserving\"`",
                ));
            }
            let law = match d.impact.get_ref().as_str() {
                "none" => ImpactLaw::None,
                "plastic" => ImpactLaw::Plastic,
                "energy_conserving" => {
                    let p = d.push_off.as_ref().ok_or_else(|| self.err(&d.impact, &format!("{key}.impact"), "an energy-conserving impact needs `push_off` (the coordinate along which the push-off impulse acts)"))?;
                    ImpactLaw::EnergyConserving { push_off: self.coord_ref(p, &format!("{key}.push_off"))? }
                }
                other => return Err(self.err(&d.impact, &format!("{key}.impact"), format!("unknown impact law `{other}` (expected `none`, `plastic` or `energy_conserving`)"))),
            };
            let swap_legs = d.swap_legs.as_ref().is_some_and(|s| *s.get_ref());
            if let (Some(sw), true, None) = (&d.swap_legs, swap_legs, &legs) {
                return Err(self.err(
                    sw,
                    &format!("{key}.swap_legs"),
                    "swap_legs needs a [legs] section",
                ));
            }
            let _ = nq;
            resets.push(Reset {
                name: name.get_ref().clone(),
                doc: doc(&d.doc),
                set,
                set_coords,
                law,
                contact,
                swap_legs,
                map,
                text,
            });
        }

        // Checks.
        let mut checks = Vec::new();
        for (i, c) in spec.checks.iter().enumerate() {
            let key = format!("checks[{i}].require");
            let d = c.get_ref();
            let (expr, text) = self.comparison(&d.require, &key, CONSTS)?;
            let mut ps = Vec::new();
            let base = expr::parse_comparison(d.require.get_ref()).expect("parsed above");
            for e in [&base.0, &base.2] {
                e.visit_symbols(&mut |s, _| {
                    if self.symbols.get(s) == Some(&SymKind::Const) && !ps.contains(&s.to_string())
                    {
                        ps.push(s.to_string())
                    }
                });
            }
            checks.push(Check {
                expr,
                text,
                message: d.message.get_ref().clone(),
                params: ps,
                line: self.loc(d.require.span().start).line,
            });
        }

        // Gait.
        let gait = match &spec.gait {
            None => None,
            Some(g) => {
                Some(self.gait(g, &mode_names, &modes, &points, &scalars, &params, &coords)?)
            }
        };

        // Numeric validation at the default parameters: masses must be positive.
        let mut consts: Vec<String> = params.iter().map(|p| p.name.clone()).collect();
        consts.extend(role_params.iter().map(|r| r.name.clone()));
        consts.extend(derived.iter().map(|d| d.name.clone()));
        for assignment in 0..(if legs.is_some() { 2 } else { 1 }) {
            let values =
                default_constants(&params, &role_params, &derived, legs.as_ref(), assignment)
                    .map_err(|(n, msg)| {
                        let d = spec
                            .derived
                            .iter()
                            .find(|(k, _)| k.get_ref() == &n)
                            .map(|(_, v)| v.get_ref().expr.span().start)
                            .unwrap_or(0);
                        self.err_at(d, &format!("derived.{n}"), msg)
                    })?;
            for (bi, b) in bodies.iter().enumerate() {
                let mv = b.mass.eval(&|s| values.get(s).copied());
                let bad = match mv {
                    Ok(v) if v > 0.0 && v.is_finite() => None,
                    Ok(v) => Some(format!(
                        "the mass of body `{}` is {v} at the default parameters; masses must be positive",
                        b.name
                    )),
                    Err(e) => Some(e),
                };
                if let Some(msg) = bad {
                    let (_, decl) = spec.bodies.get_index(bi).unwrap();
                    return Err(self.err(&decl.get_ref().mass, &b.mass_key, msg));
                }
                if let Some(inertia) = &b.inertia {
                    let iv = inertia.eval(&|s| values.get(s).copied());
                    if !matches!(iv, Ok(v) if v >= 0.0 && v.is_finite()) {
                        let (name, decl) = spec.bodies.get_index(bi).unwrap();
                        let at = decl.get_ref().inertia.as_ref().unwrap();
                        let shown = iv.map(|v| v.to_string()).unwrap_or_else(|e| e);
                        return Err(self.err(at, &format!("bodies.{}.inertia", name.get_ref()), format!("the moment of inertia of body `{}` is {shown} at the default parameters; it cannot be negative", b.name)));
                    }
                }
            }
        }

        let mut symbols = self.symbols.clone();
        symbols.retain(|_, _| true);
        Ok(Model {
            file: self.file.clone(),
            spec_hash: fnv1a(self.text),
            name: m.name.get_ref().clone(),
            title: m.title.get_ref().clone(),
            reference: m
                .reference
                .as_ref()
                .map(|s| s.get_ref().clone())
                .unwrap_or_default(),
            legs,
            params,
            role_params,
            derived,
            coords,
            bodies,
            gravity,
            potentials,
            constraints,
            points,
            scalars,
            modes,
            resets,
            gait,
            checks,
            consts,
            symbols,
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn position<T>(
        &self,
        decl: &Spanned<T>,
        key: &str,
        frame: &Option<Str>,
        at: &Option<Spanned<Vec<Str>>>,
        x: &Option<Str>,
        y: &Option<Str>,
        contact: &Option<Str>,
    ) -> Result<(Expr, Expr), SpecError> {
        match (frame, at, x, y, contact) {
            (Some(f), Some(a), None, None, None) => {
                let f = self.frame_ref(f, &format!("{key}.frame"))?;
                let p = self.pair(a, &format!("{key}.at"), CONFIG)?;
                Ok(self.frame_point(&f, p))
            }
            (None, None, Some(x), Some(y), None) => Ok((self.expr(x, &format!("{key}.x"), CONFIG)?, self.expr(y, &format!("{key}.y"), CONFIG)?)),
            (None, None, None, None, Some(c)) => {
                let f = self.frame_ref(c, &format!("{key}.contact"))?;
                self.contact_point(&f).ok_or_else(|| self.err(c, &format!("{key}.contact"), format!("frame `{f}` has no foot")))
            }
            _ => Err(self.err(decl, key, "give the position as `frame` + `at = [x, y]`, or as `x` and `y`, or (points) as `contact = \"frame\"`")),
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn gait(
        &self,
        g: &Spanned<spec::GaitDecl>,
        mode_names: &[String],
        modes: &[Mode],
        points: &[Point],
        scalars: &[ScalarOut],
        params: &[Param],
        coords: &[Coord],
    ) -> Result<Gait, SpecError> {
        let d = g.get_ref();
        let mode = |s: &Str, key: &str| {
            mode_names
                .iter()
                .position(|m| m == s.get_ref())
                .ok_or_else(|| self.err(s, key, format!("unknown mode `{}`", s.get_ref())))
        };
        let guard = |s: &Str, key: &str| -> Result<(usize, usize), SpecError> {
            let (m, gname) = s
                .get_ref()
                .split_once('.')
                .ok_or_else(|| self.err(s, key, "expected `mode.guard`"))?;
            let mi = mode_names
                .iter()
                .position(|x| x == m)
                .ok_or_else(|| self.err(s, key, format!("unknown mode `{m}`")))?;
            let gi = modes[mi]
                .guards
                .iter()
                .position(|x| x.name == gname)
                .ok_or_else(|| self.err(s, key, format!("mode `{m}` has no guard `{gname}`")))?;
            Ok((mi, gi))
        };
        let point = |s: &Str, key: &str| {
            points
                .iter()
                .position(|p| &p.name == s.get_ref())
                .ok_or_else(|| self.err(s, key, format!("unknown point `{}`", s.get_ref())))
        };
        let start_mode = mode(&d.start, "gait.start")?;
        let section = guard(&d.step_ends, "gait.step_ends")?;
        match modes[section.0].guards[section.1].action {
            Action::Transition { next, .. } if next == start_mode => {}
            _ => {
                return Err(self.err(
                    &d.step_ends,
                    "gait.step_ends",
                    format!(
                        "the guard ending a step must lead to the start mode `{}`",
                        mode_names[start_mode]
                    ),
                ));
            }
        }
        let touchdown = guard(&d.touchdown, "gait.touchdown")?;
        let liftoff = d
            .liftoff
            .as_ref()
            .map(|s| guard(s, "gait.liftoff"))
            .transpose()?;
        let energy_param = match &d.energy {
            None => None,
            Some(e) => Some(
                params
                    .iter()
                    .position(|p| &p.name == e.get_ref())
                    .ok_or_else(|| {
                        self.err(
                            e,
                            "gait.energy",
                            format!("unknown parameter `{}`", e.get_ref()),
                        )
                    })?,
            ),
        };
        let mst = *d.max_step_time.get_ref();
        if !(mst > 0.0 && mst.is_finite()) {
            return Err(self.err(
                &d.max_step_time,
                "gait.max_step_time",
                "must be a positive time",
            ));
        }
        let interleg_angle = scalars
            .iter()
            .position(|s| &s.name == d.interleg_angle.get_ref())
            .ok_or_else(|| {
                self.err(
                    &d.interleg_angle,
                    "gait.interleg_angle",
                    format!("unknown scalar `{}`", d.interleg_angle.get_ref()),
                )
            })?;
        // Guess: every free coordinate of the start mode and its velocity must be given.
        let mut guess_q = vec![0.0; coords.len()];
        let mut guess_qd = vec![0.0; coords.len()];
        let mut given = HashSet::new();
        for (k, v) in d.guess.get_ref() {
            let key = format!("gait.guess.{}", k.get_ref());
            let name = k.get_ref();
            match self.symbols.get(name) {
                Some(SymKind::Coord(i)) => guess_q[*i] = *v.get_ref(),
                Some(SymKind::Vel(i)) => guess_qd[*i] = *v.get_ref(),
                _ => {
                    return Err(self.err(
                        k,
                        &key,
                        format!(
                            "`{name}` is neither a coordinate nor a `<coordinate>_dot` velocity"
                        ),
                    ));
                }
            }
            given.insert(name.clone());
        }
        for &i in &modes[start_mode].free(coords.len()) {
            for n in [coords[i].name.clone(), format!("{}_dot", coords[i].name)] {
                if !given.contains(&n) {
                    return Err(self.err(&d.guess, "gait.guess", format!("missing coordinate `{n}`: the guess must give every free coordinate of mode `{}` and its velocity", mode_names[start_mode])));
                }
            }
        }
        Ok(Gait {
            start_mode,
            section,
            touchdown,
            liftoff,
            energy_param,
            max_step_time: mst,
            hip_point: point(&d.hip, "gait.hip")?,
            stance_contact_point: point(&d.stance_contact, "gait.stance_contact")?,
            swing_contact_point: point(&d.swing_contact, "gait.swing_contact")?,
            interleg_angle,
            guess_q,
            guess_qd,
        })
    }
}

fn doc(d: &Option<Str>) -> String {
    d.as_ref().map(|s| s.get_ref().clone()).unwrap_or_default()
}

/// Values of every constant at the default parameters for a leg assignment (0: A in role 1).
pub fn default_constants(
    params: &[Param],
    role_params: &[RoleParam],
    derived: &[Derived],
    legs: Option<&Legs>,
    assignment: usize,
) -> Result<HashMap<String, f64>, (String, String)> {
    let mut v: HashMap<String, f64> = params.iter().map(|p| (p.name.clone(), p.default)).collect();
    v.insert("pi".into(), std::f64::consts::PI);
    if let Some(l) = legs {
        for r in role_params {
            let leg = (assignment + r.role) % 2;
            let src = format!("{}_{}", r.base, l.names[leg]);
            v.insert(r.name.clone(), v[&src]);
        }
    }
    for d in derived {
        let x = d
            .expr
            .eval(&|s| v.get(s).copied())
            .map_err(|e| (d.name.clone(), e))?;
        if !x.is_finite() {
            return Err((
                d.name.clone(),
                format!(
                    "derived parameter `{}` is {x} at the default parameters",
                    d.name
                ),
            ));
        }
        v.insert(d.name.clone(), x);
    }
    Ok(v)
}

/// The closest candidate within edit distance 2 (ties broken by name, so hints are stable).
fn best_match<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> Option<String> {
    let mut best: Option<(usize, &str)> = None;
    for c in candidates {
        let d = edit_distance(name, c);
        if d <= 2 && d < name.len() && best.is_none_or(|(bd, bc)| d < bd || (d == bd && c < bc)) {
            best = Some((d, c));
        }
    }
    best.map(|(_, c)| c.to_string())
}

fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for i in 1..=a.len() {
        let mut cur = vec![i; b.len() + 1];
        for j in 1..=b.len() {
            let sub = prev[j - 1] + usize::from(a[i - 1] != b[j - 1]);
            cur[j] = sub.min(prev[j] + 1).min(cur[j - 1] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// Where a location is, for messages about spans inside expressions.
pub fn span_location(text: &str, span: Span) -> Location {
    LineIndex::new(text).locate(span.0)
}

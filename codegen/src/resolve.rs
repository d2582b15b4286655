//! From a parsed TOML spec to a validated, fully resolved model.
//!
//! Resolution parses every expression, checks every name (unknown symbols, wrong arity,
//! undefined functions, duplicate names, identifiers that cannot become Rust names), inlines
//! definitions, user functions, foot shapes and frame kinematics, and leaves expressions that
//! mention only constants (parameters, role-bound per-leg parameters, derived parameters),
//! coordinates and velocities (`<coordinate>_dot`). No symbolic algebra happens here.

use std::cell::Cell;
use std::collections::{HashMap, HashSet};
use std::io::Read;
use std::path::{Path, PathBuf};

use toml::Spanned;

use crate::error::{LineIndex, Location, SpecError, locate_bytes};
use crate::expr::{self, Cmp, Expr, MAX_DEPTH, Span};
use crate::spec::{self, Spec, Str};

/// Largest spec file accepted, in bytes (`load` reads no more than this, plus one byte).
pub const MAX_FILE_BYTES: usize = 1 << 20;

/// Most nodes one resolved expression may have, after definitions, functions, feet and
/// frames are substituted (each use of a definition inlines a copy).
pub const MAX_NODES: usize = 20_000;

/// Most nodes all resolved expressions of a spec may have together.
pub const MAX_TOTAL_NODES: usize = 500_000;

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
/// Type names the generated module already uses (its own items, `gaitlab_runtime::model::*`
/// and the prelude names it relies on): the model type (the CamelCase of the model name) must
/// not be one of them.
const RESERVED_MODEL_TYPES: &[&str] = &[
    "Self",
    "Bound",
    "Scalar",
    "NQ",
    "NP",
    "INFO",
    "Some",
    "None",
    "Model",
    "ModelInfo",
    "ParamInfo",
    "DerivedInfo",
    "CoordInfo",
    "LegAssignment",
    "LegsInfo",
    "GuardAction",
    "GuardInfo",
    "ModeInfo",
    "ImpactLaw",
    "ResetInfo",
    "ConstraintInfo",
    "PointInfo",
    "ScalarInfo",
    "CheckInfo",
    "GaitInfo",
    "Crossing",
];
/// Names of items in the module that holds every generated model module (`gaitlab::models`).
const RESERVED_MODEL_NAMES: &[&str] = &["Model", "ModelVisitor", "gaitlab_runtime"];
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

/// Loads and resolves a spec file. Reads at most [`MAX_FILE_BYTES`] (plus one, to see that a
/// file is too large), so that an endless file such as `/dev/zero` is refused at once.
pub fn load(path: &Path) -> Result<Model, crate::CodegenError> {
    let io = |source| crate::CodegenError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let mut bytes = Vec::new();
    file.take(MAX_FILE_BYTES as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() > MAX_FILE_BYTES {
        return Err(too_large_file(path, locate_bytes(&bytes, MAX_FILE_BYTES)).into());
    }
    let text = String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let bad = e.as_bytes()[at];
        SpecError {
            file: path.to_path_buf(),
            location: locate_bytes(e.as_bytes(), at),
            key: String::new(),
            message: format!("the spec is not valid UTF-8 text (byte {bad:#04x})"),
        }
    })?;
    Ok(resolve_text(path, &text)?)
}

fn too_large_file(path: &Path, location: Location) -> SpecError {
    SpecError {
        file: path.to_path_buf(),
        location,
        key: String::new(),
        message: format!(
            "the spec is larger than {MAX_FILE_BYTES} bytes ({} MiB), the largest accepted; the error points at the first byte past the limit",
            MAX_FILE_BYTES >> 20
        ),
    }
}

/// Parses and resolves spec text (`path` is used for messages and the model name check).
pub fn resolve_text(path: &Path, text: &str) -> Result<Model, SpecError> {
    if text.len() > MAX_FILE_BYTES {
        return Err(too_large_file(
            path,
            locate_bytes(text.as_bytes(), MAX_FILE_BYTES),
        ));
    }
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
        total_nodes: Cell::new(0),
        defaults: Vec::new(),
        state: None,
        legs_names: None,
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
            } else if error_line && !trimmed.starts_with('#') {
                // A key without `= value` (or a header broken across lines): the bare key as
                // written.
                let k: String = trimmed
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || matches!(c, '_' | '-' | '.'))
                    .collect();
                if !k.is_empty() {
                    entry_key = k;
                }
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
    /// Nodes of every resolved expression so far (bounded by [`MAX_TOTAL_NODES`]).
    total_nodes: Cell<usize>,
    /// Every constant at the default parameters, per leg assignment (set once the derived
    /// parameters are resolved; empty before).
    defaults: Vec<HashMap<String, f64>>,
    /// Coordinates and velocities of the `[gait] guess` (locked ones 0), with a gait.
    state: Option<HashMap<String, f64>>,
    /// The leg names, for messages about the second leg assignment.
    legs_names: Option<[String; 2]>,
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
        if is_hoisted_field(name) {
            return Err(self.err(s, key, hoisted_field_message(name)));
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

    /// Offset in the spec text of byte `off` of the *value* of the TOML string whose source
    /// starts at `start` (the opening quote): escapes (`\u00e9`, `\\`, `\"`, line-ending
    /// backslashes) make the value and the source differ in length.
    fn value_pos(&self, start: usize, off: usize) -> usize {
        let text = self.text;
        let Some(rest) = text.get(start..) else {
            return start + off;
        };
        let (content, basic) = if rest.starts_with("\"\"\"") || rest.starts_with("'''") {
            let after = &rest[3..];
            let skip = if after.starts_with("\r\n") {
                5
            } else if after.starts_with('\n') {
                4
            } else {
                3
            };
            (start + skip, rest.starts_with('"'))
        } else if rest.starts_with('"') {
            (start + 1, true)
        } else if rest.starts_with('\'') {
            (start + 1, false)
        } else {
            return start + off;
        };
        let bytes = text.as_bytes();
        let (mut raw, mut value) = (content, 0usize);
        while value < off && raw < text.len() {
            let (raw_len, value_len) = if basic && bytes[raw] == b'\\' {
                match bytes.get(raw + 1) {
                    Some(b'u') => (6, hex_char_len(text.get(raw + 2..raw + 6))),
                    Some(b'U') => (10, hex_char_len(text.get(raw + 2..raw + 10))),
                    Some(b'x') => (4, hex_char_len(text.get(raw + 2..raw + 4))),
                    Some(b' ' | b'\t' | b'\r' | b'\n') => {
                        // Line-ending backslash: it and all whitespace after it vanish.
                        let n = bytes[raw + 1..]
                            .iter()
                            .take_while(|b| b.is_ascii_whitespace())
                            .count();
                        (1 + n, 0)
                    }
                    _ => (2, 1),
                }
            } else {
                let len = text[raw..].chars().next().map_or(1, char::len_utf8);
                (len, len)
            };
            if value + value_len > off {
                break; // `off` is inside this escape: point at its backslash
            }
            raw += raw_len;
            value += value_len;
        }
        // A line-ending backslash right at `off` contributes nothing: skip it.
        while basic
            && bytes.get(raw) == Some(&b'\\')
            && bytes.get(raw + 1).is_some_and(|b| b.is_ascii_whitespace())
        {
            raw += 1 + bytes[raw + 1..]
                .iter()
                .take_while(|b| b.is_ascii_whitespace())
                .count();
        }
        raw.min(text.len())
    }

    /// Parses the expression in `s`, refusing strings longer than [`expr::MAX_EXPR_LEN`].
    fn parse_expr(&self, s: &Str, key: &str) -> Result<Expr, SpecError> {
        expr::parse(s.get_ref())
            .map_err(|pe| self.err_at(self.value_pos(s.span().start, pe.offset), key, pe.message))
    }

    /// Parses and resolves the expression in `s`, with every check of [`Resolver::finish`].
    fn expr(&self, s: &Str, key: &str, allow: Allow) -> Result<Expr, SpecError> {
        let e = self.expr_unchecked(s, key, allow)?;
        self.finish(e, s, key, &[])
    }

    /// Parses and resolves the expression in `s`, bounding its size but not evaluating it
    /// (for keys with checks of their own, such as masses).
    fn expr_unchecked(&self, s: &Str, key: &str, allow: Allow) -> Result<Expr, SpecError> {
        let e = self.parse_expr(s, key)?;
        let mut budget = MAX_NODES;
        let e = self.resolve(&e, s, key, allow, &HashMap::new(), &mut budget)?;
        self.bounded(&e, self.content_start(s), key)?;
        Ok(e)
    }

    /// Parses and resolves a comparison; returns the condition (positive when it holds), the
    /// text, and the operator.
    fn comparison(
        &self,
        s: &Str,
        key: &str,
        allow: Allow,
    ) -> Result<(Expr, String, Cmp), SpecError> {
        let (l, cmp, r) = expr::parse_comparison(s.get_ref()).map_err(|pe| {
            self.err_at(self.value_pos(s.span().start, pe.offset), key, pe.message)
        })?;
        let mut budget = MAX_NODES;
        let l = self.resolve(&l, s, key, allow, &HashMap::new(), &mut budget)?;
        let r = self.resolve(&r, s, key, allow, &HashMap::new(), &mut budget)?;
        // Positive when the comparison holds.
        let v = match cmp {
            Cmp::Lt | Cmp::Le => Expr::sub(r, l),
            Cmp::Gt | Cmp::Ge => Expr::sub(l, r),
        };
        let v = self.finish(v, s, key, &[])?;
        Ok((v, s.get_ref().clone(), cmp))
    }

    /// The error for an expression that grew past [`MAX_NODES`] at byte `at`.
    fn too_large(&self, at: usize, key: &str, what: &str) -> SpecError {
        self.err_at(
            at,
            key,
            format!(
                "the expression grows to more than {MAX_NODES} nodes{what} (definitions, functions, feet and frames are inlined: every use copies them); simplify it"
            ),
        )
    }

    /// Refuses a resolved expression of more than [`MAX_NODES`] nodes or [`MAX_DEPTH`] levels
    /// (reported at byte `at`); returns its node count.
    fn bounded(&self, e: &Expr, at: usize, key: &str) -> Result<usize, SpecError> {
        let (nodes, depth) = e.size_and_depth();
        if nodes > MAX_NODES {
            return Err(self.too_large(at, key, ""));
        }
        if depth > MAX_DEPTH {
            return Err(self.err_at(
                at,
                key,
                format!(
                    "the expression is {depth} levels deep once definitions, functions, feet and frames are substituted; at most {MAX_DEPTH} are accepted (a sum or product of n terms is n levels deep)"
                ),
            ));
        }
        Ok(nodes)
    }

    /// Final checks of a resolved expression of key `key` (source `s`): size and depth, the
    /// spec's total size, every constant subexpression finite at the default parameters (both
    /// leg assignments), and with a gait its value finite at the guess (`extra` gives values
    /// of local symbols, e.g. `t = 0` for feet).
    fn finish(
        &self,
        e: Expr,
        s: &Str,
        key: &str,
        extra: &[(&str, f64)],
    ) -> Result<Expr, SpecError> {
        let at = self.content_start(s);
        self.finish_at(e, at, key, extra)
    }

    fn finish_at(
        &self,
        e: Expr,
        at: usize,
        key: &str,
        extra: &[(&str, f64)],
    ) -> Result<Expr, SpecError> {
        let nodes = self.bounded(&e, at, key)?;
        self.count(nodes, at, key)?;
        self.check_finite(&e, at, key, extra)?;
        Ok(e)
    }

    /// Counts `nodes` against [`MAX_TOTAL_NODES`].
    fn count(&self, nodes: usize, at: usize, key: &str) -> Result<(), SpecError> {
        let total = self.total_nodes.get() + nodes;
        if total > MAX_TOTAL_NODES {
            return Err(self.err_at(
                at,
                key,
                format!(
                    "the spec's resolved expressions grow past {MAX_TOTAL_NODES} nodes in total here (definitions, functions, feet and frames are inlined: every use copies them)"
                ),
            ));
        }
        self.total_nodes.set(total);
        Ok(())
    }

    /// Every constant subexpression of `e` must be finite at the default parameters; with a
    /// gait, `e` itself must be finite at the guess.
    fn check_finite(
        &self,
        e: &Expr,
        at: usize,
        key: &str,
        extra: &[(&str, f64)],
    ) -> Result<(), SpecError> {
        for (assignment, values) in self.defaults.iter().enumerate() {
            if let Err((sub, v)) = const_value(e, values) {
                return Err(self.err_at(
                    at,
                    key,
                    format!(
                        "`{}` is {v} at the default parameters{}; every part of an expression that depends only on parameters must be finite",
                        shorten(&sub.to_string()),
                        self.assignment_note(assignment)
                    ),
                ));
            }
        }
        if let (Some(state), Some(values)) = (&self.state, self.defaults.first()) {
            let v = e.eval(&|n| {
                values
                    .get(n)
                    .or_else(|| state.get(n))
                    .copied()
                    .or_else(|| extra.iter().find(|(x, _)| *x == n).map(|(_, v)| *v))
            });
            // `Err`: a symbol without a value (a function argument): nothing to evaluate.
            if let Ok(v) = v
                && !v.is_finite()
            {
                return Err(self.err_at(
                    at,
                    key,
                    format!(
                        "the expression is {v} at the default parameters and the `[gait] guess` state; it must be finite there"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// " with leg `B` in the first role" for the second leg assignment.
    fn assignment_note(&self, assignment: usize) -> String {
        match (&self.legs_names, assignment) {
            (Some(names), 1) => format!(" with leg `{}` in the first role", names[1]),
            _ => String::new(),
        }
    }

    fn resolve(
        &self,
        e: &Expr,
        src: &Str,
        key: &str,
        allow: Allow,
        locals: &HashMap<String, Expr>,
        budget: &mut usize,
    ) -> Result<Expr, SpecError> {
        let start = src.span().start;
        let pos = |off: usize| self.value_pos(start, off);
        let whole = self.content_start(src);
        let node = |budget: &mut usize| -> Result<(), SpecError> {
            *budget = budget
                .checked_sub(1)
                .ok_or_else(|| self.too_large(whole, key, ""))?;
            Ok(())
        };
        let rec = |x: &Expr, budget: &mut usize| {
            self.resolve(x, src, key, allow, locals, budget)
                .map(Box::new)
        };
        Ok(match e {
            Expr::Num(_) => {
                node(budget)?;
                e.clone()
            }
            Expr::Sym { name, span } => {
                let too_large =
                    |_| self.too_large(pos(span.0), key, &format!(" when `{name}` is substituted"));
                if let Some(v) = locals.get(name) {
                    return v.clone_within(budget).map_err(too_large);
                }
                if name == "pi" {
                    node(budget)?;
                    return Ok(Expr::sym("pi"));
                }
                if let Some(d) = self.defs.get(name) {
                    self.check_allowed(d, pos(span.0), key, allow, name)?;
                    return d.clone_within(budget).map_err(too_large);
                }
                node(budget)?;
                match self.symbols.get(name) {
                    Some(SymKind::Const) => Expr::sym(name),
                    Some(SymKind::Coord(_)) if allow.coords => Expr::sym(name),
                    Some(SymKind::Vel(_)) if allow.vels => Expr::sym(name),
                    Some(SymKind::Coord(_)) => {
                        return Err(self.err_at(
                            pos(span.0),
                            key,
                            format!("coordinate `{name}` is not allowed here (only parameters)"),
                        ));
                    }
                    Some(SymKind::Vel(_)) => {
                        return Err(self.err_at(
                            pos(span.0),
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
                        return Err(self.err_at(pos(span.0), key, what));
                    }
                }
            }
            Expr::Neg(a) => {
                node(budget)?;
                Expr::Neg(rec(a, budget)?)
            }
            Expr::Add(a, b) => {
                node(budget)?;
                Expr::Add(rec(a, budget)?, rec(b, budget)?)
            }
            Expr::Sub(a, b) => {
                node(budget)?;
                Expr::Sub(rec(a, budget)?, rec(b, budget)?)
            }
            Expr::Mul(a, b) => {
                node(budget)?;
                Expr::Mul(rec(a, budget)?, rec(b, budget)?)
            }
            Expr::Div(a, b) => {
                node(budget)?;
                Expr::Div(rec(a, budget)?, rec(b, budget)?)
            }
            Expr::Pow(a, b) => {
                node(budget)?;
                Expr::Pow(rec(a, budget)?, rec(b, budget)?)
            }
            Expr::Call { name, args, span } => {
                let at = pos(span.0);
                let before = *budget;
                let args: Vec<Expr> = args
                    .iter()
                    .map(|a| self.resolve(a, src, key, allow, locals, budget))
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
                // The arguments are counted again as they are copied into the body.
                fn inline_with<'m>(
                    body: &Expr,
                    map: &dyn Fn(&str) -> Option<&'m Expr>,
                    budget: &mut usize,
                ) -> Result<Expr, expr::TooLarge> {
                    body.substitute_within(map, budget)
                }
                let inline = |e: Result<Expr, expr::TooLarge>| -> Result<Expr, SpecError> {
                    let e = e.map_err(|_| {
                        self.too_large(at, key, &format!(" when `{name}` is inlined"))
                    })?;
                    let (_, depth) = e.size_and_depth();
                    if depth > MAX_DEPTH {
                        return Err(self.err_at(
                            at,
                            key,
                            format!(
                                "inlining `{name}` here makes the expression {depth} levels deep; at most {MAX_DEPTH} are accepted"
                            ),
                        ));
                    }
                    Ok(e)
                };
                if BUILTIN_FUNCTIONS.contains(&name.as_str()) {
                    arity(1)?;
                    node(budget)?;
                    Expr::call(name, args)
                } else if let Some(f) = self.functions.get(name) {
                    arity(f.args.len())?;
                    let map: HashMap<&str, &Expr> =
                        f.args.iter().map(|s| s.as_str()).zip(args.iter()).collect();
                    *budget = before;
                    let body = inline(inline_with(&f.body, &|s| map.get(s).copied(), budget))?;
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
                    let t = &args[0];
                    *budget = before;
                    inline(inline_with(body, &|s| (s == "t").then_some(t), budget))?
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

    /// Position in the slope frame of point `p` given in frame `f`; errors (too large a
    /// result) are reported at byte `at` with key `key`.
    fn frame_point(
        &self,
        f: &str,
        p: (Expr, Expr),
        at: usize,
        key: &str,
    ) -> Result<(Expr, Expr), SpecError> {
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
        let (x, y) = match &fr.kind {
            FrameKind::Rolling { origin } => {
                let (cx, cy, arc) = self.foot_at(f, &phi, at, key)?;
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
                let (px, py) = self.frame_point(parent, pivot.clone(), at, key)?;
                let (rx, ry) = rot(
                    Expr::sub(p.0, child_pivot.0.clone()),
                    Expr::sub(p.1, child_pivot.1.clone()),
                );
                (Expr::add(px, rx), Expr::add(py, ry))
            }
        };
        self.bounded(&x, at, key)?;
        self.bounded(&y, at, key)?;
        Ok((x, y))
    }

    /// The foot of frame `f` at contact angle `phi`: contact point (x, y) in the frame and arc
    /// length, bounded in size.
    fn foot_at(
        &self,
        f: &str,
        phi: &Expr,
        at: usize,
        key: &str,
    ) -> Result<(Expr, Expr, Expr), SpecError> {
        let fr = &self.frames[f];
        let foot = &self.feet[fr.foot.as_ref().expect("rolling frames have feet")];
        let sub = |e: &Expr| {
            let mut budget = MAX_NODES;
            e.substitute_within(&|s| (s == "t").then_some(phi), &mut budget)
                .map_err(|_| {
                    self.too_large(at, key, &format!(" when the foot of frame `{f}` is placed"))
                })
        };
        Ok((sub(&foot.x)?, sub(&foot.y)?, sub(&foot.arc)?))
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
    fn contact_point(
        &self,
        f: &str,
        at: usize,
        key: &str,
    ) -> Result<Option<(Expr, Expr)>, SpecError> {
        if self.frames[f].foot.is_none() {
            return Ok(None);
        }
        let phi = self.frame_angle(f);
        let (x, y, _) = self.foot_at(f, &phi, at, key)?;
        self.frame_point(f, (x, y), at, key).map(Some)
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
        constraints: &HashMap<String, usize>,
        s: &Str,
        key: &str,
    ) -> Result<usize, SpecError> {
        constraints
            .get(s.get_ref())
            .copied()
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
        if RESERVED_MODEL_TYPES.contains(&self.model_type.as_str()) {
            return Err(self.err(
                &m.name,
                "model.name",
                format!(
                    "model name `{}` would name the generated model type `{}`, which the generated code already uses; choose another name",
                    m.name.get_ref(),
                    self.model_type
                ),
            ));
        }
        if RESERVED_MODEL_NAMES.contains(&m.name.get_ref().as_str()) {
            return Err(self.err(
                &m.name,
                "model.name",
                format!(
                    "model name `{}` is reserved: the generated module would clash with an item of the module that holds the models",
                    m.name.get_ref()
                ),
            ));
        }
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
                    if is_hoisted_field(&rname) {
                        return Err(self.err(at, "legs.per_leg", hoisted_field_message(&rname)));
                    }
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
        self.legs_names = legs.as_ref().map(|l| l.names.clone());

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

        // The `[gait] guess` state (locked coordinates 0), at which every expression is
        // evaluated once resolved; unknown names in the guess are reported with the gait.
        if let Some(g) = &spec.gait {
            let mut state = HashMap::new();
            for c in &coords {
                state.insert(c.name.clone(), 0.0);
                state.insert(format!("{}_dot", c.name), 0.0);
            }
            for (k, v) in g.get_ref().guess.get_ref() {
                let x = *v.get_ref();
                if !x.is_finite() {
                    return Err(self.err(
                        v,
                        &format!("gait.guess.{}", k.get_ref()),
                        format!("the guess of `{}` is {x}; it must be finite", k.get_ref()),
                    ));
                }
                if let Some(slot) = state.get_mut(k.get_ref()) {
                    *slot = x;
                }
            }
            self.state = Some(state);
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

        // Every constant at the default parameters, for both leg assignments: from here on,
        // every resolved expression is evaluated (`finish`).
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
            self.defaults.push(values);
        }
        for (d, (name, decl)) in derived.iter().zip(&spec.derived) {
            let s = &decl.get_ref().expr;
            let key = format!("derived.{}.expr", name.get_ref());
            self.check_finite(&d.expr, self.content_start(s), &key, &[])?;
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
                    let rkey = format!("{key}.radius");
                    let rs = r;
                    let r = self.expr(rs, &rkey, CONSTS)?;
                    if let Some(values) = self.defaults.first() {
                        for (assignment, values) in std::iter::once(values)
                            .chain(self.defaults.get(1))
                            .enumerate()
                        {
                            match r.eval(&|s| values.get(s).copied()) {
                                Ok(v) if v >= 0.0 => {}
                                Ok(v) => {
                                    return Err(self.err(
                                        rs,
                                        &rkey,
                                        format!(
                                            "the radius of foot `{}` is {v} at the default parameters{}; a radius cannot be negative",
                                            name.get_ref(),
                                            self.assignment_note(assignment)
                                        ),
                                    ));
                                }
                                Err(e) => return Err(self.err(rs, &rkey, e)),
                            }
                        }
                    }
                    let t = Expr::sym("t");
                    // Thesis 3.2–3.4.
                    let foot = Foot {
                        x: Expr::mul(r.clone(), Expr::call("sin", vec![t.clone()])),
                        y: Expr::sub(
                            r.clone(),
                            Expr::mul(r.clone(), Expr::call("cos", vec![t.clone()])),
                        ),
                        arc: Expr::mul(r, t),
                    };
                    let at = self.content_start(rs);
                    let t0 = [("t", 0.0)];
                    Foot {
                        x: self.finish_at(foot.x, at, &rkey, &t0)?,
                        y: self.finish_at(foot.y, at, &rkey, &t0)?,
                        arc: self.finish_at(foot.arc, at, &rkey, &t0)?,
                    }
                }
                "curve" => {
                    let mut parts = Vec::new();
                    for (field, v) in [("x", &d.x), ("y", &d.y), ("arc", &d.arc)] {
                        let s = v.as_ref().ok_or_else(|| self.err(decl, &key, format!("a `curve` foot needs `{field}` (an expression of the contact angle `t`)")))?;
                        let fkey = format!("{key}.{field}");
                        let e = self.parse_expr(s, &fkey)?;
                        let mut locals = HashMap::new();
                        locals.insert("t".to_string(), Expr::sym("t"));
                        let mut budget = MAX_NODES;
                        let e = self.resolve(&e, s, &fkey, CONSTS, &locals, &mut budget)?;
                        parts.push(self.finish(e, s, &fkey, &[("t", 0.0)])?);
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
            let ekey = format!("{key}.expr");
            let e = self.parse_expr(&d.expr, &ekey)?;
            let mut budget = MAX_NODES;
            let body = self.resolve(&e, &d.expr, &ekey, STATE, &locals, &mut budget)?;
            let body = self.finish(body, &d.expr, &ekey, &[])?;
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
            let abs = self.finish_at(
                abs,
                self.content_start(&d.angle),
                &format!("{key}.angle"),
                &[],
            )?;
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
            let mass = self.expr_unchecked(&d.mass, &format!("{key}.mass"), CONSTS)?;
            let inertia = d
                .inertia
                .as_ref()
                .map(|s| self.expr_unchecked(s, &format!("{key}.inertia"), CONSTS))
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
                for (assignment, values) in self.defaults.iter().enumerate() {
                    if let Ok(v) = gg.eval(&|s| values.get(s).copied())
                        && v < 0.0
                    {
                        return Err(self.err(
                            &gd.g,
                            "gravity.g",
                            format!(
                                "gravity is {v} at the default parameters{}; it cannot be negative (the slope sets its direction)",
                                self.assignment_note(assignment)
                            ),
                        ));
                    }
                }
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
                    let rkey = format!("{key}.rolling");
                    let fs = f;
                    let f = self.frame_ref(fs, &rkey)?;
                    let at = self.content_start(fs);
                    let (cx, cy) = self.contact_point(&f, at, &rkey)?.ok_or_else(|| {
                        self.err(decl, &key, format!("frame `{f}` has no foot to roll on"))
                    })?;
                    let phi = self.frame_angle(&f);
                    let (_, _, arc) = self.foot_at(&f, &phi, at, &rkey)?;
                    // Rolling without slip (thesis 5.20–5.21): X_c − s(φ) and Y_c stay at their values at touch-down.
                    vec![
                        self.finish_at(Expr::sub(cx, arc), at, &rkey, &[])?,
                        self.finish_at(cy, at, &rkey, &[])?,
                    ]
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
        // Name -> index (first declaration), for references in constant time.
        let index = |names: &mut dyn Iterator<Item = String>| {
            let mut m = HashMap::new();
            for (i, n) in names.enumerate() {
                m.entry(n).or_insert(i);
            }
            m
        };
        let reset_ids = index(&mut spec.resets.keys().map(|k| k.get_ref().clone()));
        let mode_ids = index(&mut mode_names.iter().cloned());
        let constraint_ids = index(&mut constraints.iter().map(|c| c.name.clone()));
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
                .map(|s| self.constraint_index(&constraint_ids, s, &format!("{mk}.constraints")))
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
                    let (e, t, _) = self.comparison(c, &format!("{gk}.require[{ci}]"), STATE)?;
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
                        let next = mode_ids.get(n.get_ref()).copied().ok_or_else(|| {
                            self.err(
                                n,
                                &format!("{gk}.next"),
                                format!("unknown mode `{}`", n.get_ref()),
                            )
                        })?;
                        let reset = match &gd.reset {
                            None => None,
                            Some(r) => {
                                Some(reset_ids.get(r.get_ref()).copied().ok_or_else(|| {
                                    self.err(
                                        r,
                                        &format!("{gk}.reset"),
                                        format!("unknown reset `{}`", r.get_ref()),
                                    )
                                })?)
                            }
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
                .map(|s| self.constraint_index(&constraint_ids, s, &format!("{key}.contact")))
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
            let (expr, text, cmp) = self.comparison(&d.require, &key, CONSTS)?;
            let mut ps = Vec::new();
            if let Ok(base) = expr::parse_comparison(d.require.get_ref()) {
                for e in [&base.0, &base.2] {
                    e.visit_symbols(&mut |s, _| {
                        if self.symbols.get(s) == Some(&SymKind::Const)
                            && !ps.contains(&s.to_string())
                        {
                            ps.push(s.to_string())
                        }
                    });
                }
            }
            // Checked with leg A in role 1 (docs/spec.md 4.2), as the runtime does.
            if let Some(values) = self.defaults.first() {
                let v = expr.eval(&|s| values.get(s).copied());
                let holds = match (&v, cmp) {
                    (Ok(v), Cmp::Lt | Cmp::Gt) => *v > 0.0,
                    (Ok(v), Cmp::Le | Cmp::Ge) => *v >= 0.0,
                    (Err(_), _) => false,
                };
                if !holds {
                    let shown = ps
                        .iter()
                        .map(|p| format!("{p} = {}", values.get(p).copied().unwrap_or(f64::NAN)))
                        .collect::<Vec<_>>()
                        .join(", ");
                    return Err(self.err(
                        &d.require,
                        &key,
                        format!(
                            "the spec's own check fails at the default parameters: {}: `{}` fails{}",
                            d.message.get_ref(),
                            d.require.get_ref(),
                            if shown.is_empty() { String::new() } else { format!(" with {shown}") }
                        ),
                    ));
                }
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
        // The constants at the defaults were evaluated (and checked) once, per leg assignment,
        // right after `[derived]`.
        for values in &self.defaults {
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
        // The parts of masses and inertias, and the derived parameters, must be finite too.
        for (bi, b) in bodies.iter().enumerate() {
            let (name, decl) = spec.bodies.get_index(bi).unwrap();
            let d = decl.get_ref();
            self.count(
                b.mass.size_and_depth().0,
                self.content_start(&d.mass),
                &b.mass_key,
            )?;
            self.check_finite(&b.mass, self.content_start(&d.mass), &b.mass_key, &[])?;
            if let (Some(i), Some(s)) = (&b.inertia, &d.inertia) {
                let key = format!("bodies.{}.inertia", name.get_ref());
                self.count(i.size_and_depth().0, self.content_start(s), &key)?;
                self.check_finite(i, self.content_start(s), &key, &[])?;
            }
        }

        self.check_generated_names(spec)?;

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

    /// The generator turns names into function names (codegen/src/emit.rs): `point_P`,
    /// `point_P_jacobian`, `point_P_bias`, `constraint_C` (and `_jacobian`, `_bias`), `mode_M`,
    /// `scalar_S`, `reset_R_set`/`_map`/`_map_jacobian`, besides fixed ones such as
    /// `point_com`. Two keys must not lead to the same function.
    fn check_generated_names(&self, spec: &Spec) -> Result<(), SpecError> {
        // function name -> (what it is, key, offset); key empty for the generator's own.
        let mut seen: HashMap<String, (String, String, usize)> = HashMap::new();
        for (f, what) in [
            ("mass_matrix", "the mass matrix"),
            ("coriolis_matrix", "the Coriolis matrix"),
            ("potential_gradient", "the potential gradient"),
            ("kinetic_energy", "the kinetic energy"),
            ("potential_energy", "the potential energy"),
            ("point_com", "the centre of mass"),
            ("point_com_jacobian", "the Jacobian of the centre of mass"),
            ("point_com_bias", "the bias term of the centre of mass"),
        ] {
            seen.insert(f.to_string(), (what.to_string(), String::new(), 0));
        }
        let mut names: Vec<(String, String, String, usize)> = Vec::new();
        let mut add = |kind: &str, name: &Str, key: String, parts: &[(&str, &str)]| {
            for (suffix, what) in parts {
                names.push((
                    format!("{kind}_{}{suffix}", name.get_ref()),
                    format!("{what}{kind} `{}`", name.get_ref()),
                    key.clone(),
                    name.span().start,
                ));
            }
        };
        let triple = [
            ("", ""),
            ("_jacobian", "the Jacobian of "),
            ("_bias", "the bias term of "),
        ];
        for (n, _) in &spec.constraints {
            add(
                "constraint",
                n,
                format!("constraints.{}", n.get_ref()),
                &triple,
            );
        }
        for (n, _) in &spec.points {
            add("point", n, format!("points.{}", n.get_ref()), &triple);
        }
        for (i, md) in spec.modes.iter().enumerate() {
            add(
                "mode",
                &md.get_ref().name,
                format!("modes[{i}].name"),
                &[("", "")],
            );
        }
        for (n, _) in &spec.scalars {
            add("scalar", n, format!("scalars.{}", n.get_ref()), &[("", "")]);
        }
        for (n, _) in &spec.resets {
            add(
                "reset",
                n,
                format!("resets.{}", n.get_ref()),
                &[
                    ("_set", "the `set` of "),
                    ("_map", "the `map` of "),
                    ("_map_jacobian", "the `map` Jacobian of "),
                ],
            );
        }
        for (f, what, key, at) in names {
            if let Some((other, okey, oat)) = seen.get(&f) {
                let whose = if okey.is_empty() {
                    format!("the generated function for {other}")
                } else {
                    let l = self.loc(*oat);
                    format!(
                        "the function for {other} (key `{okey}`, line {}, column {})",
                        l.line, l.column
                    )
                };
                return Err(self.err_at(
                    at,
                    &key,
                    format!(
                        "the generated function `{f}` for {what} would have the same name as {whose}; rename one of them"
                    ),
                ));
            }
            seen.insert(f, (what, key, at));
        }
        Ok(())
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
                let fkey = format!("{key}.frame");
                let f_name = self.frame_ref(f, &fkey)?;
                let p = self.pair(a, &format!("{key}.at"), CONFIG)?;
                let at = self.content_start(f);
                let (x, y) = self.frame_point(&f_name, p, at, &fkey)?;
                Ok((self.finish_at(x, at, &fkey, &[])?, self.finish_at(y, at, &fkey, &[])?))
            }
            (None, None, Some(x), Some(y), None) => Ok((self.expr(x, &format!("{key}.x"), CONFIG)?, self.expr(y, &format!("{key}.y"), CONFIG)?)),
            (None, None, None, None, Some(c)) => {
                let ckey = format!("{key}.contact");
                let f = self.frame_ref(c, &ckey)?;
                let at = self.content_start(c);
                let (x, y) = self.contact_point(&f, at, &ckey)?.ok_or_else(|| self.err(c, &ckey, format!("frame `{f}` has no foot")))?;
                Ok((self.finish_at(x, at, &ckey, &[])?, self.finish_at(y, at, &ckey, &[])?))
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
    // Edit distances cost the product of the lengths: no hints for very long names, and only
    // candidates within 2 of the length can be within distance 2.
    if name.len() > 64 {
        return None;
    }
    let mut best: Option<(usize, &str)> = None;
    for c in candidates {
        if c.len().abs_diff(name.len()) > 2 {
            continue;
        }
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

/// UTF-8 length of the character a `\u`/`\U`/`\x` escape with hex digits `hex` stands for.
fn hex_char_len(hex: Option<&str>) -> usize {
    hex.and_then(|h| u32::from_str_radix(h, 16).ok())
        .and_then(char::from_u32)
        .map_or(1, char::len_utf8)
}

/// The first `MAX` characters of `s`, with `…` if cut.
fn shorten(s: &str) -> String {
    const MAX: usize = 60;
    match s.char_indices().nth(MAX) {
        Some((i, _)) => format!("{}…", &s[..i]),
        None => s.to_string(),
    }
}

/// Value of `e` if it is constant (every symbol has a value in `values`), after checking that
/// every constant subexpression is finite: `Err` gives the smallest one that is not, with its
/// value. `Ok(None)`: `e` depends on something without a value (a coordinate, velocity, local).
fn const_value<'e>(
    e: &'e Expr,
    values: &HashMap<String, f64>,
) -> Result<Option<f64>, (&'e Expr, f64)> {
    let v = match e {
        Expr::Num(r) => r.to_f64(),
        Expr::Sym { name, .. } => match values.get(name) {
            Some(v) => *v,
            None => return Ok(None),
        },
        Expr::Neg(a) => match const_value(a, values)? {
            Some(x) => -x,
            None => return Ok(None),
        },
        Expr::Add(a, b) | Expr::Sub(a, b) | Expr::Mul(a, b) | Expr::Div(a, b) | Expr::Pow(a, b) => {
            let (x, y) = (const_value(a, values)?, const_value(b, values)?);
            let (Some(x), Some(y)) = (x, y) else {
                return Ok(None);
            };
            match e {
                Expr::Add(..) => x + y,
                Expr::Sub(..) => x - y,
                Expr::Mul(..) => x * y,
                Expr::Div(..) => x / y,
                _ => expr::pow_f64(x, y),
            }
        }
        Expr::Call { name, args, .. } => {
            let mut v = Vec::with_capacity(args.len());
            let mut constant = true;
            for a in args {
                match const_value(a, values)? {
                    Some(x) => v.push(x),
                    None => constant = false,
                }
            }
            if !constant {
                return Ok(None);
            }
            match expr::call_f64(name, &v) {
                Some(x) => x,
                None => return Ok(None),
            }
        }
    };
    if v.is_finite() {
        Ok(Some(v))
    } else {
        Err((e, v))
    }
}

/// `k<digits>_<digits>`: the fields of the generated parameter struct that hold hoisted
/// parameter-only subexpressions.
fn is_hoisted_field(name: &str) -> bool {
    let Some(rest) = name.strip_prefix('k') else {
        return false;
    };
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    matches!(rest.split_once('_'), Some((a, b)) if digits(a) && digits(b))
}

fn hoisted_field_message(name: &str) -> String {
    format!(
        "`{name}` is reserved for generated fields of the parameter struct (`k`, digits, `_`, digits) and cannot name a parameter"
    )
}

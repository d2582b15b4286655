//! Names (docs/spec.md §5): what may name what, declarations and duplicates, and the names
//! the generated code reserves.

use crate::error::SpecError;
use crate::spec::Str;

use super::BUILTIN_FUNCTIONS;
use super::resolver::Resolver;

/// Names reserved everywhere: the expression language's own, and items in scope of the
/// generated module (a local binding with one of these names would be a pattern, not a name).
pub(super) const RESERVED: &[&str] = &[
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
pub(super) const RESERVED_MODEL_TYPES: &[&str] = &[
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
pub(super) const RESERVED_MODEL_NAMES: &[&str] = &["Model", "ModelVisitor", "gaitlab_runtime"];
/// Names the generated functions use for their own locals (coordinates become locals there).
pub(super) const RESERVED_LOCALS: &[&str] = &["q", "qd", "b", "out", "m_out", "h_out", "S"];
/// Names of the arguments of the generated parameter binding (parameters become locals there).
pub(super) const RESERVED_PARAMS: &[&str] = &["p", "legs"];

pub(super) const RUST_KEYWORDS: &[&str] = &[
    "as", "async", "await", "break", "const", "continue", "crate", "dyn", "else", "enum", "extern",
    "false", "fn", "for", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub",
    "ref", "return", "self", "Self", "static", "struct", "super", "trait", "true", "type",
    "unsafe", "use", "where", "while", "abstract", "become", "box", "do", "final", "gen", "macro",
    "override", "priv", "try", "typeof", "unsized", "virtual", "yield",
];

/// The generated model type of a model name: its UpperCamelCase (`simple_walker` →
/// `SimpleWalker`), as build.rs names it in the model registry.
pub fn model_type_name(model_name: &str) -> String {
    heck::ToUpperCamelCase::to_upper_camel_case(model_name)
}

impl Resolver<'_> {
    pub(super) fn check_ident(&self, s: &Str, key: &str) -> Result<(), SpecError> {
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
    pub(super) fn check_local(&self, s: &Str, key: &str) -> Result<(), SpecError> {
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
    pub(super) fn check_param_name(&self, s: &Str, key: &str) -> Result<(), SpecError> {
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

    pub(super) fn declare(&mut self, s: &Str, key: &str, what: &str) -> Result<(), SpecError> {
        self.check_ident(s, key)?;
        self.declare_generated(s.get_ref(), s, key, what)
    }

    pub(super) fn declare_generated(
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
}

/// `k<digits>_<digits>`: the fields of the generated parameter struct that hold hoisted
/// parameter-only subexpressions.
pub(super) fn is_hoisted_field(name: &str) -> bool {
    let Some(rest) = name.strip_prefix('k') else {
        return false;
    };
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    matches!(rest.split_once('_'), Some((a, b)) if digits(a) && digits(b))
}

pub(super) fn hoisted_field_message(name: &str) -> String {
    format!(
        "`{name}` is reserved for generated fields of the parameter struct (`k`, digits, `_`, digits) and cannot name a parameter"
    )
}

#[cfg(test)]
mod tests {
    use super::model_type_name;

    /// The CamelCase conversion gaitlab used before `heck` (in build.rs, emit.rs and here):
    /// every `_`-separated part with its first letter upper-cased, the rest kept.
    fn split_and_capitalize(s: &str) -> String {
        s.split('_')
            .filter(|p| !p.is_empty())
            .map(|p| {
                let mut c = p.chars();
                c.next()
                    .map(|f| f.to_ascii_uppercase().to_string() + c.as_str())
                    .unwrap_or_default()
            })
            .collect()
    }

    /// Every name of `len` characters or fewer over `alphabet` that starts with a letter (as
    /// `check_ident` demands).
    fn names(alphabet: &[char], len: usize) -> Vec<String> {
        let mut all = vec![String::new()];
        let mut out = Vec::new();
        for _ in 0..len {
            let mut next = Vec::new();
            for n in &all {
                for &c in alphabet {
                    let s = format!("{n}{c}");
                    if s.starts_with(|c: char| c.is_ascii_alphabetic()) {
                        out.push(s.clone());
                    }
                    next.push(s);
                }
            }
            all = next;
        }
        out
    }

    #[test]
    fn heck_names_the_bundled_models_as_before() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../specs");
        let mut n = 0;
        for e in std::fs::read_dir(&dir).expect("specs/ is readable") {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "toml") {
                let name = p.file_stem().unwrap().to_str().unwrap().to_string();
                assert_eq!(
                    model_type_name(&name),
                    split_and_capitalize(&name),
                    "{name}"
                );
                n += 1;
            }
        }
        assert!(n >= 5, "found {n} specs in {}", dir.display());
        assert_eq!(model_type_name("compass"), "Compass");
        assert_eq!(model_type_name("n_q"), "NQ");
        assert_eq!(model_type_name("self_"), "Self");
    }

    #[test]
    fn heck_agrees_with_the_old_conversion_without_capital_runs() {
        // Lower-case letters, digits and `_` (what the fuzz tests' mutations of the bundled
        // names produce, but for rare random capitals): the same type name.
        for name in names(&['a', 'b', '1', '_'], 6) {
            assert_eq!(
                model_type_name(&name),
                split_and_capitalize(&name),
                "{name}"
            );
        }
        // A capital after a lower-case letter starts a word for both.
        for name in ["comPass", "compassX", "Pw", "sim_Plest"] {
            assert_eq!(model_type_name(name), split_and_capitalize(name), "{name}");
        }
    }

    #[test]
    fn heck_lowercases_the_rest_of_a_capital_run() {
        // The one difference (heck 0.5): a word is capitalized, its other letters lower-cased,
        // where the old conversion kept them (only names with two capitals in a row).
        for (name, heck, old) in [
            ("ABC", "Abc", "ABC"),
            ("pwXY", "PwXy", "PwXY"),
            ("HTTPServer", "HttpServer", "HTTPServer"),
        ] {
            assert_eq!(model_type_name(name), heck, "{name}");
            assert_eq!(split_and_capitalize(name), old, "{name}");
        }
    }
}

//! `gaitlab study FILE`: runs a study described by a TOML file (one per thesis figure in
//! `studies/`), so that a figure is one command and its settings live next to the thesis's own
//! description of it.
//!
//! ```toml
//! figure  = "3-12"                      # thesis figure number
//! title   = "PW: mass ratio of leg B"
//! thesis  = "the stance time of a lighter leg was longer ..."   # the thesis's finding
//! command = "sweep"                     # sweep | domain | basin
//! spec    = "pw"                        # bundled spec name or file
//! method  = "continuation"              # sweep only: continuation | brute
//! vary    = "mu_B=2.5:5.0:101"          # sweep: one; domain: a list of 2 or 3
//! set     = ["gamma=0.5deg"]            # optional parameter overrides
//! steps   = 300                         # brute sweeps: steps per value (default 300)
//! keep    = 32                          # brute sweeps: final steps kept (default 32)
//! grid    = ["theta1=-0.5:-0.2:64", "theta1_dot=1:1.6:64"]   # basin only
//! max_steps = 60                        # basin only
//! tol     = 1e-10                       # optional integration tolerance
//! ```
//!
//! Errors name the study file, the line and the key. The study file is copied into the output
//! directory as `study.toml` next to the study's own `manifest.json`.

use std::io::Write;
use std::ops::Range;
use std::path::Path;

use serde::Deserialize;
use toml::Spanned;

use super::StudyCtx;
use crate::app::{self, AppError};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyFile {
    figure: Option<String>,
    title: Option<String>,
    #[allow(dead_code)]
    thesis: Option<String>,
    command: Spanned<String>,
    spec: Spanned<String>,
    method: Option<Spanned<String>>,
    /// A string, or a list of strings (spans of the elements are found in the text).
    vary: Option<Spanned<toml::Value>>,
    #[serde(default)]
    set: Vec<Spanned<String>>,
    steps: Option<usize>,
    keep: Option<usize>,
    grid: Option<Spanned<Vec<Spanned<String>>>>,
    max_steps: Option<usize>,
    tol: Option<Spanned<f64>>,
}

/// A study file, checked and ready to run.
#[derive(Debug)]
pub struct Study {
    pub figure: Option<String>,
    pub title: Option<String>,
    pub spec: &'static str,
    pub kind: Kind,
    pub text: String,
}

#[derive(Debug)]
pub enum Kind {
    Sweep(super::sweep::SweepSettings),
    Domain(super::domain::DomainSettings),
    Basin(super::basin::BasinSettings),
}

/// The error of key `key` whose value is at `span` in the study file `file`.
fn at(
    file: &Path,
    text: &str,
    span: Range<usize>,
    key: &'static str,
    reason: impl std::fmt::Display,
) -> AppError {
    let gaitlab_codegen::Location { line, column } = gaitlab_codegen::locate(text, span.start);
    AppError::StudyKey {
        file: file.into(),
        line,
        column,
        key,
        reason: reason.to_string(),
    }
}

/// Reads and checks a study file.
pub fn load(path: &Path) -> Result<Study, AppError> {
    let file = path;
    let text = read_bounded(path)?;
    let raw: StudyFile = toml::from_str(&text).map_err(|e| {
        let gaitlab_codegen::Location { line, column } = e
            .span()
            .map(|s| gaitlab_codegen::locate(&text, s.start))
            .unwrap_or(gaitlab_codegen::Location { line: 1, column: 1 });
        AppError::StudyToml {
            file: path.into(),
            line,
            column,
            message: e.message().into(),
        }
    })?;
    let spec = app::resolve_spec(raw.spec.get_ref())
        .map_err(|e| at(file, &text, raw.spec.span(), "spec", e))?;
    let info = app::info(spec).expect("resolved spec");
    let sets: Vec<String> = raw.set.iter().map(|s| s.get_ref().clone()).collect();
    for s in &raw.set {
        app::parameters(info, std::slice::from_ref(s.get_ref()))
            .map_err(|e| at(file, &text, s.span(), "set", e))?;
    }
    let tol = raw.tol.as_ref().map_or(app::DEFAULT_TOL, |t| *t.get_ref());
    if !(tol > 0.0 && tol < 1e-2) {
        let e = AppError::StudyTolerance {
            file: path.into(),
            tol,
        };
        let span = raw.tol.as_ref().map_or(0..0, |t| t.span());
        // The message without its `FILE: key `tol`: ` prefix, located at the value.
        let reason = e.to_string();
        let reason = reason
            .split_once("key `tol`: ")
            .map_or(reason.as_str(), |r| r.1)
            .to_string();
        return Err(at(file, &text, span, "tol", reason));
    }
    let varies: Vec<Spanned<String>> = match &raw.vary {
        None => Vec::new(),
        Some(v) => {
            let span = v.span();
            match v.get_ref() {
                toml::Value::String(s) => vec![Spanned::new(span, s.clone())],
                toml::Value::Array(items) => {
                    let mut out = Vec::new();
                    let mut from = span.start;
                    for it in items {
                        let toml::Value::String(s) = it else {
                            return Err(at(
                                file,
                                &text,
                                span,
                                "vary",
                                "expected a string or a list of strings",
                            ));
                        };
                        // The element's position: its text inside the array's span.
                        let start = text[from..span.end]
                            .find(s.as_str())
                            .map(|i| from + i)
                            .unwrap_or(span.start);
                        from = start + s.len();
                        out.push(Spanned::new(start..start + s.len(), s.clone()));
                    }
                    out
                }
                _ => {
                    return Err(at(
                        file,
                        &text,
                        span,
                        "vary",
                        "expected a string or a list of strings",
                    ));
                }
            }
        }
    };
    let parse_vary = |s: &Spanned<String>| {
        super::Vary::parse(info, s.get_ref()).map_err(|e| at(file, &text, s.span(), "vary", e))
    };
    let need_vary = |n: &str| {
        at(
            file,
            &text,
            raw.command.span(),
            "vary",
            format!("a {n} needs `vary`"),
        )
    };
    let not_for = |key: &'static str, present: bool, cmd: &str| -> Result<(), AppError> {
        if present {
            Err(at(
                file,
                &text,
                raw.command.span(),
                key,
                format!("`{key}` does not apply to a {cmd} study"),
            ))
        } else {
            Ok(())
        }
    };
    let cmd = raw.command.get_ref().as_str();
    let kind = match cmd {
        "sweep" => {
            not_for("grid", raw.grid.is_some(), cmd)?;
            not_for("max_steps", raw.max_steps.is_some(), cmd)?;
            if varies.len() != 1 {
                return Err(if varies.is_empty() {
                    need_vary("sweep")
                } else {
                    at(
                        file,
                        &text,
                        varies[1].span(),
                        "vary",
                        "a sweep varies exactly one parameter",
                    )
                });
            }
            let method = match raw
                .method
                .as_ref()
                .map(|m| (super::sweep::Method::parse(m.get_ref()), m))
            {
                None => super::sweep::Method::Continuation,
                Some((Ok(method), _)) => method,
                Some((Err(_), m)) => {
                    let (other, span) = (m.get_ref(), m.span());
                    return Err(at(
                        file,
                        &text,
                        span,
                        "method",
                        format!("unknown method `{other}` (expected `continuation` or `brute`)"),
                    ));
                }
            };
            let steps = raw.steps.unwrap_or(super::sweep::DEFAULT_STEPS);
            let keep = raw.keep.unwrap_or(super::sweep::DEFAULT_KEEP);
            if keep == 0 || keep > steps {
                return Err(at(
                    file,
                    &text,
                    raw.command.span(),
                    "keep",
                    format!("keep {keep} of {steps} steps (need 1 <= keep <= steps)"),
                ));
            }
            Kind::Sweep(super::sweep::SweepSettings {
                vary: parse_vary(&varies[0])?,
                method,
                steps,
                keep,
                sets,
                tol,
                figure: super::sweep::DEFAULT_FIGURE.into(),
            })
        }
        "domain" => {
            not_for("method", raw.method.is_some(), cmd)?;
            not_for("grid", raw.grid.is_some(), cmd)?;
            not_for("steps", raw.steps.is_some(), cmd)?;
            not_for("keep", raw.keep.is_some(), cmd)?;
            not_for("max_steps", raw.max_steps.is_some(), cmd)?;
            if varies.is_empty() {
                return Err(need_vary("domain"));
            }
            if !(2..=3).contains(&varies.len()) {
                return Err(at(
                    file,
                    &text,
                    varies[0].span(),
                    "vary",
                    format!("a domain varies 2 or 3 parameters, not {}", varies.len()),
                ));
            }
            Kind::Domain(super::domain::DomainSettings {
                vary: varies.iter().map(parse_vary).collect::<Result<_, _>>()?,
                sets,
                tol,
                figure: super::domain::DEFAULT_FIGURE.into(),
            })
        }
        "basin" => {
            not_for("method", raw.method.is_some(), cmd)?;
            not_for("vary", !varies.is_empty(), cmd)?;
            not_for("steps", raw.steps.is_some(), cmd)?;
            not_for("keep", raw.keep.is_some(), cmd)?;
            let Some(grid) = raw.grid.as_ref() else {
                return Err(at(
                    file,
                    &text,
                    raw.command.span(),
                    "grid",
                    "a basin needs `grid`",
                ));
            };
            if grid.get_ref().len() != 2 {
                return Err(at(
                    file,
                    &text,
                    grid.span(),
                    "grid",
                    "a basin needs exactly two axes (two state components)",
                ));
            }
            let axis = |s: &Spanned<String>| {
                super::basin::BasinAxis::parse(info, s.get_ref())
                    .map_err(|e| at(file, &text, s.span(), "grid", e))
            };
            let g = grid.get_ref();
            Kind::Basin(super::basin::BasinSettings {
                axes: [axis(&g[0])?, axis(&g[1])?],
                max_steps: raw.max_steps.unwrap_or(super::basin::DEFAULT_MAX_STEPS),
                sets,
                tol,
                figure: super::basin::DEFAULT_FIGURE.into(),
            })
        }
        other => {
            return Err(at(
                file,
                &text,
                raw.command.span(),
                "command",
                format!("unknown study command `{other}` (expected `sweep`, `domain` or `basin`)"),
            ));
        }
    };
    // The checks every command makes (counts, grid sizes, `set` valid at one point of the
    // study), located at the key they concern.
    let (key, span) = match &kind {
        Kind::Basin(_) => ("grid", raw.grid.as_ref().map(|g| g.span())),
        _ => ("vary", raw.vary.as_ref().map(|v| v.span())),
    };
    let set_span = raw.set.first().map(|s| s.span());
    let checked = match &kind {
        Kind::Sweep(s) => crate::validate::sweep(spec, s),
        Kind::Domain(s) => crate::validate::domain(spec, s),
        Kind::Basin(s) => crate::validate::basin(s),
    };
    checked.map_err(|e| {
        let (key, span) = match &e {
            AppError::Params(_) | AppError::Gait(_) => ("set", set_span),
            AppError::OutOfRange {
                flag: "--steps", ..
            } => ("steps", None),
            AppError::OutOfRange { flag: "--keep", .. } => ("keep", None),
            AppError::OutOfRange {
                flag: "--max-steps",
                ..
            } => ("max_steps", None),
            _ => (key, span),
        };
        at(file, &text, span.unwrap_or(raw.command.span()), key, e)
    })?;
    Ok(Study {
        figure: raw.figure,
        title: raw.title,
        spec,
        kind,
        text,
    })
}

/// The text of a study file of at most [`crate::validate::MAX_STUDY_FILE_BYTES`] bytes (an
/// endless file, `/dev/zero`, is refused after reading one byte more).
fn read_bounded(path: &Path) -> Result<String, AppError> {
    use std::io::Read;
    let max = crate::validate::MAX_STUDY_FILE_BYTES;
    let read = |source| AppError::Read {
        path: path.into(),
        source,
    };
    let f = std::fs::File::open(path).map_err(read)?;
    let mut bytes = Vec::new();
    f.take(max + 1).read_to_end(&mut bytes).map_err(read)?;
    if bytes.len() as u64 > max {
        return Err(AppError::FileTooLarge {
            path: path.into(),
            max,
        });
    }
    String::from_utf8(bytes)
        .map_err(|e| read(std::io::Error::new(std::io::ErrorKind::InvalidData, e)))
}

/// Runs a loaded study into `ctx.out`.
pub fn run(study: &Study, ctx: &StudyCtx, out: &mut dyn Write) -> Result<(), AppError> {
    super::create_dir(&ctx.out)?;
    let path = ctx.out.join("study.toml");
    std::fs::write(&path, &study.text).map_err(|source| AppError::Write { path, source })?;
    if let Some(t) = &study.title {
        let fig = study
            .figure
            .as_deref()
            .map(|f| format!("thesis fig. {f}: "))
            .unwrap_or_default();
        let _ = writeln!(out, "{fig}{t}");
    }
    match &study.kind {
        Kind::Sweep(s) => super::sweep::sweep(study.spec, s, ctx, out),
        Kind::Domain(s) => super::domain::domain(study.spec, s, ctx, out),
        Kind::Basin(s) => super::basin::basin(study.spec, s, ctx, out),
    }
}

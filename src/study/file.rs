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
//! directory as `study.toml` next to the study's own `manifest.json` (after the study's
//! outputs are written). Keys left out take [`DEFAULTS`], as the flags do.

use std::io::Write;
use std::ops::Range;
use std::path::Path;

use serde::Deserialize;
use toml::Spanned;

use gaitlab_runtime::model::ModelInfo;

use super::basin::{BasinAxis, BasinSettings};
use super::domain::DomainSettings;
use super::sweep::{Method, SweepSettings};
use super::{StudyCtx, Vary};
use crate::app::{self, AppError};
use crate::settings::DEFAULTS;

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
    Sweep(SweepSettings),
    Domain(DomainSettings),
    Basin(BasinSettings),
}

/// A study file's path and text, for errors that locate a key.
struct Source<'a> {
    file: &'a Path,
    text: &'a str,
}

impl Source<'_> {
    /// The error of key `key` whose value is at `span`.
    fn at(
        &self,
        span: Range<usize>,
        key: &'static str,
        reason: impl std::fmt::Display,
    ) -> AppError {
        let gaitlab_codegen::Location { line, column } =
            gaitlab_codegen::locate(self.text, span.start);
        AppError::StudyKey {
            file: self.file.into(),
            line,
            column,
            key,
            reason: reason.to_string(),
        }
    }

    /// Checks that of the command-specific keys only those in `allowed` are given for a
    /// `cmd` study: the error of the first other one (located at the `command` key).
    fn only(
        &self,
        raw: &StudyFile,
        varies: &[Spanned<String>],
        allowed: &[&str],
        cmd: &str,
    ) -> Result<(), AppError> {
        let given = [
            ("method", raw.method.is_some()),
            ("vary", !varies.is_empty()),
            ("grid", raw.grid.is_some()),
            ("steps", raw.steps.is_some()),
            ("keep", raw.keep.is_some()),
            ("max_steps", raw.max_steps.is_some()),
        ];
        match given
            .into_iter()
            .find(|(key, present)| *present && !allowed.contains(key))
        {
            Some((key, _)) => Err(self.at(
                raw.command.span(),
                key,
                format!("`{key}` does not apply to a {cmd} study"),
            )),
            None => Ok(()),
        }
    }
}

/// What every study needs: the spec, the parameter overrides and the tolerance.
#[derive(Clone)]
struct Common {
    spec: &'static str,
    info: &'static ModelInfo,
    sets: Vec<String>,
    tol: f64,
}

/// Reads and checks a study file.
pub fn load(path: &Path) -> Result<Study, AppError> {
    let text = read_bounded(path)?;
    let src = Source {
        file: path,
        text: &text,
    };
    let raw = parse(&src)?;
    let common = common(&src, &raw)?;
    let varies = varies(&src, &raw)?;
    let cmd = raw.command.get_ref().as_str();
    let kind = match cmd {
        "sweep" => Kind::Sweep(sweep(&src, &raw, &varies, common.clone())?),
        "domain" => Kind::Domain(domain(&src, &raw, &varies, common.clone())?),
        "basin" => Kind::Basin(basin(&src, &raw, &varies, common.clone())?),
        other => {
            return Err(src.at(
                raw.command.span(),
                "command",
                format!("unknown study command `{other}` (expected `sweep`, `domain` or `basin`)"),
            ));
        }
    };
    validate(&src, &raw, common.spec, &kind)?;
    Ok(Study {
        figure: raw.figure,
        title: raw.title,
        spec: common.spec,
        kind,
        text,
    })
}

/// The TOML of a study file, with the line and column of a syntax error or unknown key.
fn parse(src: &Source<'_>) -> Result<StudyFile, AppError> {
    toml::from_str(src.text).map_err(|e| {
        let gaitlab_codegen::Location { line, column } = e
            .span()
            .map(|s| gaitlab_codegen::locate(src.text, s.start))
            .unwrap_or(gaitlab_codegen::Location { line: 1, column: 1 });
        AppError::StudyToml {
            file: src.file.into(),
            line,
            column,
            message: e.message().into(),
        }
    })
}

/// The keys every study has: `spec`, `set` and `tol` (default [`DEFAULTS`]`.tol`).
fn common(src: &Source<'_>, raw: &StudyFile) -> Result<Common, AppError> {
    let spec =
        app::resolve_spec(raw.spec.get_ref()).map_err(|e| src.at(raw.spec.span(), "spec", e))?;
    let info = app::info(spec).expect("resolved spec");
    for s in &raw.set {
        app::parameters(info, std::slice::from_ref(s.get_ref()))
            .map_err(|e| src.at(s.span(), "set", e))?;
    }
    let tol = raw.tol.as_ref().map_or(DEFAULTS.tol, |t| *t.get_ref());
    if !(tol > 0.0 && tol < 1e-2) {
        let e = AppError::StudyTolerance {
            file: src.file.into(),
            tol,
        };
        let span = raw.tol.as_ref().map_or(0..0, |t| t.span());
        // The message without its `FILE: key `tol`: ` prefix, located at the value.
        let reason = e.to_string();
        let reason = reason
            .split_once("key `tol`: ")
            .map_or(reason.as_str(), |r| r.1)
            .to_string();
        return Err(src.at(span, "tol", reason));
    }
    Ok(Common {
        spec,
        info,
        sets: raw.set.iter().map(|s| s.get_ref().clone()).collect(),
        tol,
    })
}

/// The `vary` key: a string or a list of strings, each with its own position in the text.
fn varies(src: &Source<'_>, raw: &StudyFile) -> Result<Vec<Spanned<String>>, AppError> {
    let Some(v) = &raw.vary else {
        return Ok(Vec::new());
    };
    let span = v.span();
    let not_strings = || {
        src.at(
            span.clone(),
            "vary",
            "expected a string or a list of strings",
        )
    };
    match v.get_ref() {
        toml::Value::String(s) => Ok(vec![Spanned::new(span.clone(), s.clone())]),
        toml::Value::Array(items) => {
            let mut out = Vec::new();
            let mut from = span.start;
            for it in items {
                let toml::Value::String(s) = it else {
                    return Err(not_strings());
                };
                // The element's position: its text inside the array's span.
                let start = src.text[from..span.end]
                    .find(s.as_str())
                    .map(|i| from + i)
                    .unwrap_or(span.start);
                from = start + s.len();
                out.push(Spanned::new(start..start + s.len(), s.clone()));
            }
            Ok(out)
        }
        _ => Err(not_strings()),
    }
}

/// A `vary` entry as a varied parameter of the model.
fn parse_vary(src: &Source<'_>, info: &ModelInfo, s: &Spanned<String>) -> Result<Vary, AppError> {
    Vary::parse(info, s.get_ref()).map_err(|e| src.at(s.span(), "vary", e))
}

/// A sweep study: one `vary`, `method`, `steps` and `keep` (defaults [`DEFAULTS`]).
fn sweep(
    src: &Source<'_>,
    raw: &StudyFile,
    varies: &[Spanned<String>],
    c: Common,
) -> Result<SweepSettings, AppError> {
    src.only(raw, varies, &["method", "vary", "steps", "keep"], "sweep")?;
    match varies {
        [] => return Err(src.at(raw.command.span(), "vary", "a sweep needs `vary`")),
        [_] => {}
        [_, second, ..] => {
            return Err(src.at(
                second.span(),
                "vary",
                "a sweep varies exactly one parameter",
            ));
        }
    }
    let method = match &raw.method {
        None => Method::Continuation,
        Some(m) => Method::parse(m.get_ref()).map_err(|_| {
            src.at(
                m.span(),
                "method",
                format!(
                    "unknown method `{}` (expected `continuation` or `brute`)",
                    m.get_ref()
                ),
            )
        })?,
    };
    let steps = raw.steps.unwrap_or(DEFAULTS.steps);
    let keep = raw.keep.unwrap_or(DEFAULTS.keep);
    if keep == 0 || keep > steps {
        return Err(src.at(
            raw.command.span(),
            "keep",
            format!("keep {keep} of {steps} steps (need 1 <= keep <= steps)"),
        ));
    }
    Ok(SweepSettings {
        vary: parse_vary(src, c.info, &varies[0])?,
        method,
        steps,
        keep,
        sets: c.sets,
        tol: c.tol,
        figure: super::sweep::DEFAULT_FIGURE.into(),
    })
}

/// A domain study: two or three `vary`.
fn domain(
    src: &Source<'_>,
    raw: &StudyFile,
    varies: &[Spanned<String>],
    c: Common,
) -> Result<DomainSettings, AppError> {
    src.only(raw, varies, &["vary"], "domain")?;
    if varies.is_empty() {
        return Err(src.at(raw.command.span(), "vary", "a domain needs `vary`"));
    }
    if !(2..=3).contains(&varies.len()) {
        return Err(src.at(
            varies[0].span(),
            "vary",
            format!("a domain varies 2 or 3 parameters, not {}", varies.len()),
        ));
    }
    Ok(DomainSettings {
        vary: varies
            .iter()
            .map(|v| parse_vary(src, c.info, v))
            .collect::<Result<_, _>>()?,
        sets: c.sets,
        tol: c.tol,
        figure: super::domain::DEFAULT_FIGURE.into(),
    })
}

/// A basin study: two `grid` axes and `max_steps` (default [`DEFAULTS`]`.max_steps`).
fn basin(
    src: &Source<'_>,
    raw: &StudyFile,
    varies: &[Spanned<String>],
    c: Common,
) -> Result<BasinSettings, AppError> {
    src.only(raw, varies, &["grid", "max_steps"], "basin")?;
    let Some(grid) = raw.grid.as_ref() else {
        return Err(src.at(raw.command.span(), "grid", "a basin needs `grid`"));
    };
    let [a, b] = &grid.get_ref()[..] else {
        return Err(src.at(
            grid.span(),
            "grid",
            "a basin needs exactly two axes (two state components)",
        ));
    };
    let axis = |s: &Spanned<String>| {
        BasinAxis::parse(c.info, s.get_ref()).map_err(|e| src.at(s.span(), "grid", e))
    };
    Ok(BasinSettings {
        axes: [axis(a)?, axis(b)?],
        max_steps: raw.max_steps.unwrap_or(DEFAULTS.max_steps),
        sets: c.sets,
        tol: c.tol,
        figure: super::basin::DEFAULT_FIGURE.into(),
    })
}

/// The checks every command makes (counts, grid sizes, `set` valid at one point of the
/// study, see [`crate::validate`]), located at the key they concern.
fn validate(
    src: &Source<'_>,
    raw: &StudyFile,
    spec: &'static str,
    kind: &Kind,
) -> Result<(), AppError> {
    let (key, span) = match kind {
        Kind::Basin(_) => ("grid", raw.grid.as_ref().map(|g| g.span())),
        _ => ("vary", raw.vary.as_ref().map(|v| v.span())),
    };
    let set_span = raw.set.first().map(|s| s.span());
    let checked = match kind {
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
        src.at(span.unwrap_or(raw.command.span()), key, e)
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

/// Runs a loaded study into `ctx.out`; once the study has written its outputs, the study
/// file is copied next to them as `study.toml` (so a failed run leaves the old one).
pub fn run(study: &Study, ctx: &StudyCtx, out: &mut dyn Write) -> Result<(), AppError> {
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
    }?;
    super::output::write_file(&ctx.out.join(STUDY_FILE), study.text.as_bytes())
}

/// The copy of the study file in the output directory.
pub const STUDY_FILE: &str = "study.toml";

//! Writing outputs so that nothing half-done is ever taken for a result.
//!
//! Every writer of gaitlab (the studies, `merge`, `phase`, `animate`, `simulate --csv`,
//! `grf --csv/--plot`) goes through [`Output`]:
//!
//! 1. the arguments, figure names included ([`check_figure`]), are checked before anything is
//!    written;
//! 2. each file is written under a temporary name in its final directory,
//!    `.gaitlab-tmp-<pid>-<n>-<name>` (the extension kept, so that the plot crate picks the
//!    format from it);
//! 3. when every file is written, the directory's old manifest (if any) is removed, the files
//!    are renamed into place, and the new manifest is written and renamed into place last.
//!
//! So at every moment a directory holds either the old manifest with the files it lists, or
//! no manifest, or the new manifest with the new files: a failed or interrupted run leaves the
//! old state (or no manifest, which `merge` refuses), never new data next to a stale manifest.
//! A run that fails removes its temporary files; one killed outright may leave hidden
//! `.gaitlab-tmp-*` files, which nothing reads.

use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use gaitlab_plot::PlotError;
use serde::Serialize;

use crate::app::AppError;

/// The manifest's file name inside a study's output directory.
pub const MANIFEST: &str = "manifest.json";
/// The prefix of temporary file names.
pub const TMP_PREFIX: &str = ".gaitlab-tmp-";

/// Where a figure name came from, for its error message.
#[derive(Clone, Debug, PartialEq)]
pub enum Origin {
    /// A command-line flag (`--figure`).
    Flag(&'static str),
    /// A key of a manifest (`settings.figure` of `dir/manifest.json`).
    Manifest { path: PathBuf, key: &'static str },
}

impl std::fmt::Display for Origin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Origin::Flag(flag) => f.write_str(flag),
            Origin::Manifest { path, key } => write!(f, "{}: key `{key}`", path.display()),
        }
    }
}

/// What is wrong with a figure name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum FigureProblem {
    #[error("expected a .svg or .png file name")]
    Extension,
    #[error("a file name inside the output directory, without `/`, `\\` or `..`")]
    Path,
}

/// Why outputs cannot be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// A figure name that is no plain `.svg`/`.png` file name inside the output directory.
    #[error("{origin}: figure `{name}`: {problem}")]
    Figure {
        origin: Origin,
        name: String,
        problem: FigureProblem,
    },
    /// Two outputs of one run with the same file name.
    #[error("{}: written twice by one run", path.display())]
    Twice { path: PathBuf },
}

/// Checks that `name` is a figure file name the plot crate writes (`.svg`, `.png`) and that it
/// stays inside the output directory: one plain component, no separator, no `..`.
pub fn check_figure(name: &str, origin: Origin) -> Result<(), OutputError> {
    let bad = |problem| OutputError::Figure {
        origin: origin.clone(),
        name: name.into(),
        problem,
    };
    let mut parts = Path::new(name).components();
    let plain = matches!(parts.next(), Some(Component::Normal(_))) && parts.next().is_none();
    if !plain || name.contains(['/', '\\']) || name.contains("..") {
        return Err(bad(FigureProblem::Path));
    }
    let ext = Path::new(name)
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("svg") | Some("png") => Ok(()),
        _ => Err(bad(FigureProblem::Extension)),
    }
}

/// Distinguishes the temporary names of the outputs of one process.
static COUNTER: AtomicUsize = AtomicUsize::new(0);

/// A file written under a temporary name, to be renamed to its final one.
struct Staged {
    tmp: PathBuf,
    path: PathBuf,
}

/// The outputs of one run into one directory (see the module documentation).
pub struct Output {
    dir: PathBuf,
    staged: Vec<Staged>,
}

impl Output {
    /// Outputs into `dir`, created (with its parents) if it does not exist.
    pub fn create(dir: &Path) -> Result<Output, AppError> {
        std::fs::create_dir_all(dir).map_err(|source| AppError::Create {
            path: dir.into(),
            source,
        })?;
        Ok(Output::existing(dir))
    }

    /// Outputs into `dir`, which must exist (`simulate --csv`, `grf --csv` write next to
    /// a path the user gave: a missing directory is their error, reported for the file).
    pub fn existing(dir: &Path) -> Output {
        Output {
            dir: dir.to_path_buf(),
            staged: Vec::new(),
        }
    }

    /// Outputs of a single file at `path` (in its directory, which must exist), and the
    /// file's name.
    pub fn for_file(path: &Path) -> (Output, String) {
        let dir = path.parent().unwrap_or(Path::new(""));
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        (Output::existing(dir), name)
    }

    /// The final path of the output `name`.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Reserves the output `name`: its temporary path, for a writer of its own (a plot, a
    /// stream). Errors name the final path.
    pub fn stage(&mut self, name: &str) -> Result<PathBuf, AppError> {
        let path = self.path(name);
        if self.staged.iter().any(|s| s.path == path) {
            return Err(OutputError::Twice { path }.into());
        }
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let tmp = self
            .dir
            .join(format!("{TMP_PREFIX}{}-{n}-{name}", std::process::id()));
        self.staged.push(Staged {
            tmp: tmp.clone(),
            path,
        });
        Ok(tmp)
    }

    /// Writes the output `name` (under its temporary name).
    pub fn write(&mut self, name: &str, bytes: &[u8]) -> Result<(), AppError> {
        let tmp = self.stage(name)?;
        std::fs::write(&tmp, bytes).map_err(|source| AppError::Write {
            path: self.path(name),
            source,
        })
    }

    /// Draws the output `name` with `draw`, which is given the temporary path (a plot error
    /// names the final path).
    pub fn draw(
        &mut self,
        name: &str,
        draw: impl FnOnce(&Path) -> Result<(), AppError>,
    ) -> Result<(), AppError> {
        let tmp = self.stage(name)?;
        draw(&tmp).map_err(|e| match e {
            AppError::Plot(p) => AppError::Plot(renamed(p, self.path(name))),
            e => e,
        })
    }

    /// Renames every output into place (no manifest).
    pub fn commit(mut self) -> Result<(), AppError> {
        self.rename_all()
    }

    /// Renames the staged outputs into place in order; on an error the rest stay staged (and
    /// are removed when `self` is dropped).
    fn rename_all(&mut self) -> Result<(), AppError> {
        while !self.staged.is_empty() {
            let s = self.staged.remove(0);
            if let Err(e) = rename(&s) {
                let _ = std::fs::remove_file(&s.tmp);
                return Err(e);
            }
        }
        Ok(())
    }

    /// Writes `manifest` as pretty JSON to `manifest_name`, removes the old manifest, renames
    /// every output into place, then the manifest.
    pub fn finish(
        mut self,
        manifest_name: &str,
        manifest: &impl Serialize,
    ) -> Result<(), AppError> {
        let text = serde_json::to_string_pretty(manifest)? + "\n";
        self.write(manifest_name, text.as_bytes())?;
        let old = self.path(manifest_name);
        match std::fs::remove_file(&old) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(source) => return Err(AppError::Write { path: old, source }),
        }
        let manifest = self.staged.pop().expect("the manifest was staged");
        let moved = self.rename_all();
        if moved.is_err() {
            let _ = std::fs::remove_file(&manifest.tmp);
        }
        moved?;
        rename(&manifest)
    }
}

/// The plot error `e` about the file `path` (rather than its temporary name).
fn renamed(e: PlotError, path: PathBuf) -> PlotError {
    match e {
        PlotError::UnsupportedFormat { expected, .. } => {
            PlotError::UnsupportedFormat { path, expected }
        }
        PlotError::InvalidInput { reason, .. } => PlotError::InvalidInput { path, reason },
        PlotError::Draw { message, .. } => PlotError::Draw { path, message },
        PlotError::Io { source, .. } => PlotError::Io { path, source },
    }
}

fn rename(s: &Staged) -> Result<(), AppError> {
    std::fs::rename(&s.tmp, &s.path).map_err(|source| AppError::Write {
        path: s.path.clone(),
        source,
    })
}

impl Drop for Output {
    /// A run that stops before [`Output::commit`] or [`Output::finish`] removes its
    /// temporary files.
    fn drop(&mut self) {
        for s in &self.staged {
            let _ = std::fs::remove_file(&s.tmp);
        }
    }
}

/// Writes `bytes` to `path` through a temporary file in its directory (which must exist).
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), AppError> {
    let (mut o, name) = Output::for_file(path);
    o.write(&name, bytes)?;
    o.commit()
}

/// A study's CSV: its file name, text and number of rows below the header.
pub struct StudyCsv<'a> {
    pub name: &'a str,
    pub text: &'a str,
    pub rows: usize,
}

/// Draws a study's figures into an [`Output`] and returns the file names written.
pub type Figures<'a> = &'a dyn Fn(&mut Output) -> Result<Vec<String>, AppError>;

impl Output {
    /// Writes what a study run or merge leaves in its directory: the CSV, the figures
    /// (`None` for a shard, which draws none) and, last, `manifest` with its `outputs` and
    /// `rows` filled in (and its `seconds`, from `run`, when given).
    pub fn study(
        mut self,
        csv: StudyCsv<'_>,
        figures: Option<Figures<'_>>,
        mut manifest: super::Manifest,
        run: Option<&super::Run>,
    ) -> Result<(), AppError> {
        self.write(csv.name, csv.text.as_bytes())?;
        let mut outputs = vec![csv.name.to_string()];
        if let Some(draw) = figures {
            outputs.extend(draw(&mut self)?);
        }
        manifest.outputs = outputs;
        manifest.rows = Some(csv.rows);
        if let Some(run) = run {
            manifest.seconds = run.seconds();
        }
        self.finish(MANIFEST, &manifest)
    }
}

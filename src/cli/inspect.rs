//! `gaitlab list`, `equations` and `check`: what is bundled, what was derived, whether a spec
//! file is valid.

use std::io::Write;
use std::path::PathBuf;

use gaitlab::app::{self, AppError};
use gaitlab::equations_doc::{self, DocFormat};

/// `gaitlab list`: the bundled models, one a line.
pub fn list(out: &mut dyn Write) -> Result<(), AppError> {
    for name in app::bundled() {
        let info = app::info(name).expect("a bundled model");
        let _ = writeln!(out, "{name:12} {}  ({})", info.title, info.spec_file);
    }
    Ok(())
}

#[derive(clap::Args)]
pub struct EquationsArgs {
    spec: String,
    /// Output format: the Markdown document with LaTeX math, a LaTeX fragment for a paper, or
    /// plain Unicode text for a terminal.
    #[arg(long, value_enum, default_value = "markdown")]
    format: DocFormat,
    /// Print a LaTeX fragment (the same as `--format latex`).
    #[arg(long, conflicts_with = "format")]
    latex: bool,
}

impl EquationsArgs {
    /// Prints the equations document of the spec (the document in models/) in the chosen
    /// format.
    pub fn run(self, out: &mut dyn Write) -> Result<(), AppError> {
        let name = app::resolve_spec(&self.spec)?;
        let doc = gaitlab::models::SOURCES
            .iter()
            .find(|s| s.0 == name)
            .expect("a bundled model")
            .2;
        let format = if self.latex {
            DocFormat::Latex
        } else {
            self.format
        };
        let _ = out.write_all(equations_doc::convert(doc, format).as_bytes());
        Ok(())
    }
}

#[derive(clap::Args)]
pub struct CheckArgs {
    file: PathBuf,
}

impl CheckArgs {
    /// Loads and checks the spec file, deriving nothing.
    pub fn run(self, out: &mut dyn Write) -> Result<(), AppError> {
        let m = gaitlab_codegen::load(&self.file)?;
        let _ = writeln!(
            out,
            "{}: ok — model `{}`: {} parameters, {} coordinates, {} bodies, {} modes",
            self.file.display(),
            m.name,
            m.params.len(),
            m.coords.len(),
            m.bodies.len(),
            m.modes.len()
        );
        Ok(())
    }
}

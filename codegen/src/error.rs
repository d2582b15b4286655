//! Spec errors: every error names the spec file, the line and column, and the key.

use std::fmt;
use std::path::PathBuf;

/// A position in a spec file (1-based line and column).
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct Location {
    pub line: usize,
    pub column: usize,
}

/// An error in a walker spec, pointing at the offending key.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SpecError {
    pub file: PathBuf,
    pub location: Location,
    /// Dotted key path, e.g. `bodies.hip.mass`.
    pub key: String,
    pub message: String,
}

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}:{}: {}{}",
            self.file.display(),
            self.location.line,
            self.location.column,
            if self.key.is_empty() {
                String::new()
            } else {
                format!("key `{}`: ", self.key)
            },
            self.message
        )
    }
}

impl std::error::Error for SpecError {}

/// Errors of the code generator as a whole.
#[derive(Debug, thiserror::Error)]
pub enum CodegenError {
    #[error("{0}")]
    Spec(#[from] SpecError),
    #[error("cannot read spec {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{spec}: symbolic derivation failed for {what}: {message}")]
    Derivation {
        spec: String,
        what: String,
        message: String,
    },
    #[error("{spec}: generated Rust does not parse ({message}); this is a bug in gaitlab-codegen")]
    Emit { spec: String, message: String },
    /// A simplified expression of the equations document failed its built-in check (numerical
    /// comparison with the derived expression at pseudo-random points, and a symbolic one): a
    /// bug of the simplifier, which fails the build rather than reach a model.
    #[cfg(feature = "symbolic")]
    #[error(
        "{spec}: simplifying {what} failed its check ({source}); this is a bug in gaitlab-codegen"
    )]
    Simplify {
        spec: String,
        what: String,
        #[source]
        source: crate::simplify::SimplifyError,
    },
}

/// Maps byte offsets of a source text to line/column. Columns count characters (not bytes),
/// as editors do; `locate` takes constant time, so that even a file of one long line can be
/// located often.
#[derive(Clone, Debug)]
pub struct LineIndex {
    starts: Vec<usize>,
    /// Number of characters that start before each byte offset (and the end).
    chars: Vec<u32>,
}

impl LineIndex {
    pub fn new(text: &str) -> Self {
        let mut starts = vec![0];
        let mut chars = Vec::with_capacity(text.len() + 1);
        let mut n = 0u32;
        for (i, b) in text.bytes().enumerate() {
            chars.push(n);
            if b & 0xC0 != 0x80 {
                n = n.saturating_add(1);
            }
            if b == b'\n' {
                starts.push(i + 1);
            }
        }
        chars.push(n);
        LineIndex { starts, chars }
    }

    pub fn locate(&self, offset: usize) -> Location {
        let offset = offset.min(self.chars.len() - 1);
        let line = match self.starts.binary_search(&offset) {
            Ok(i) => i,
            Err(i) => i - 1,
        };
        let start = self.starts[line];
        Location {
            line: line + 1,
            column: (self.chars[offset] - self.chars[start]) as usize + 1,
        }
    }
}

/// Line and column of byte `offset` of raw file content (which may not be valid UTF-8).
pub fn locate_bytes(bytes: &[u8], offset: usize) -> Location {
    let offset = offset.min(bytes.len());
    let before = &bytes[..offset];
    let line_start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |i| i + 1);
    Location {
        line: before.iter().filter(|&&b| b == b'\n').count() + 1,
        column: String::from_utf8_lossy(&before[line_start..])
            .chars()
            .count()
            + 1,
    }
}

/// Line and column (1-based; the column counts characters) of byte `offset` of `text`: the
/// one line/column computation of gaitlab (an offset past the end is the end).
pub fn locate(text: &str, offset: usize) -> Location {
    locate_bytes(text.as_bytes(), offset)
}

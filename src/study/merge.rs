//! Joining the outputs of `--shard K/N` runs: the manifests and CSVs of the shards of one
//! study are checked (same command, spec, settings, parameters and seed; contiguous, complete,
//! covering every task, one header; every row whole, each field of its column's kind, as many
//! rows as the manifest records) and their rows concatenated in task order. Nothing is written
//! until every shard has passed; `--out` may not be nor contain a shard directory.

use std::path::{Path, PathBuf};

use csv::StringRecord;
use serde::de::DeserializeOwned;

use super::output::{Figures, MANIFEST, Origin, Output, OutputError, StudyCsv, check_figure};
use super::table::{CsvText, reader};
use super::{Manifest, read_manifest};
use crate::app::AppError;

/// Why shards cannot be merged; each names the directory at fault.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// `gaitlab merge` without directories.
    #[error("`merge` needs the shard directories")]
    NoDirectories,
    /// The first directory's manifest is of a command that has no shards.
    #[error("cannot merge `{0}` outputs")]
    NotAStudy(String),
    #[error("nothing to merge: no shard directories")]
    NoShards,
    #[error("{} holds `{found}` outputs, not `{command}` outputs", dir.display())]
    OtherCommand {
        dir: PathBuf,
        found: String,
        command: &'static str,
    },
    #[error(
        "{} does not belong to the same {command} as {} (spec, settings, parameters or seed differ)",
        dir.display(),
        first.display()
    )]
    OtherStudy {
        dir: PathBuf,
        first: PathBuf,
        command: &'static str,
    },
    #[error(
        "the shards leave a gap or overlap at {task} {covered} ({} starts at {start})",
        dir.display()
    )]
    Gap {
        dir: PathBuf,
        task: &'static str,
        covered: usize,
        start: usize,
    },
    #[error("the shard in {} ({task}s {start}..{end}) was interrupted; rerun it", dir.display())]
    Interrupted {
        dir: PathBuf,
        task: &'static str,
        start: usize,
        end: usize,
    },
    #[error("{}/{csv} has a different header", dir.display())]
    Header { dir: PathBuf, csv: &'static str },
    #[error("{}/{csv} has {rows} rows, its manifest says {expected}", dir.display())]
    Rows {
        dir: PathBuf,
        csv: &'static str,
        rows: usize,
        expected: usize,
    },
    #[error("the shards cover {covered} of {total} {task}s")]
    Incomplete {
        task: &'static str,
        covered: usize,
        total: usize,
    },
    /// A shard directory that does not exist.
    #[error("{}: no such shard directory", dir.display())]
    NoDirectory { dir: PathBuf },
    /// `--out` is one of the shard directories, or contains one.
    #[error(
        "--out {}: {} the shard directory {}; merge into a directory of its own",
        out.display(),
        if out == dir { "is" } else { "contains" },
        dir.display()
    )]
    OutIsInput { out: PathBuf, dir: PathBuf },
    /// A shard CSV without even a header.
    #[error("{}: empty (no header)", file.display())]
    Empty { file: PathBuf },
    /// A row of a shard CSV that no gaitlab wrote (truncated, edited, another file).
    #[error("{}:{line}: {problem}", file.display())]
    BadRow {
        file: PathBuf,
        line: u64,
        problem: RowProblem,
    },
}

/// What is wrong with a row of a shard CSV.
#[derive(Debug, thiserror::Error)]
pub enum RowProblem {
    #[error("{found} fields, the header has {expected}")]
    Fields { expected: u64, found: u64 },
    #[error("column `{column}`: `{value}` is not {expected}")]
    Field {
        column: String,
        value: String,
        expected: &'static str,
    },
    #[error("no line break at the end of the file (truncated?)")]
    Unterminated,
    #[error("{0}")]
    Csv(String),
}

/// What a column of a shard CSV holds, as its writer writes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Column {
    /// A finite number, always present (the varied parameters, the grid coordinates).
    Number,
    /// A finite number or empty.
    OptNumber,
    /// A whole number ≥ 0.
    Count,
    /// A whole number ≥ 0 or empty.
    OptCount,
    /// `true`, `false` or empty.
    OptBool,
    /// One of the words listed.
    Choice(&'static [&'static str]),
    /// Any text.
    Text,
}

impl Column {
    /// Whether `v` is a value of the column; `Err` says what was expected.
    fn check(self, v: &str) -> Result<(), &'static str> {
        let number = |v: &str| v.parse::<f64>().is_ok_and(f64::is_finite);
        let count = |v: &str| v.parse::<usize>().is_ok();
        let (ok, expected) = match self {
            Column::Number => (number(v), "a finite number"),
            Column::OptNumber => (v.is_empty() || number(v), "a finite number or empty"),
            Column::Count => (count(v), "a whole number"),
            Column::OptCount => (v.is_empty() || count(v), "a whole number or empty"),
            Column::OptBool => (
                matches!(v, "" | "true" | "false"),
                "`true`, `false` or empty",
            ),
            Column::Choice(words) => (words.contains(&v), "one of the outcomes"),
            Column::Text => (true, ""),
        };
        if ok { Ok(()) } else { Err(expected) }
    }
}

/// The shards of one study, merged.
pub struct Merged {
    /// The manifest of the first shard (in task order).
    pub first: Manifest,
    /// The directory of the first shard.
    pub first_dir: PathBuf,
    /// The header and every shard's rows, in task order.
    pub csv: String,
    /// The rows of `csv` below its header.
    pub rows: usize,
    /// The sum of the shards' run times.
    pub seconds: f64,
}

impl Merged {
    /// The study's settings, as the first shard's manifest records them.
    pub fn settings<T: DeserializeOwned>(&self) -> Result<T, AppError> {
        serde_json::from_value(self.first.settings.clone()).map_err(AppError::ManifestSettings)
    }

    /// Checks a figure name read from the first shard's manifest ([`check_figure`]).
    pub fn check_figure(&self, name: &str) -> Result<(), OutputError> {
        check_figure(
            name,
            Origin::Manifest {
                path: self.first_dir.join(MANIFEST),
                key: "settings.figure",
            },
        )
    }
}

/// What kind of study the shards are of.
#[derive(Clone, Copy, Debug)]
pub struct ShardKind {
    /// The study's command (`domain`), recorded in its manifests.
    pub command: &'static str,
    /// The CSV file each shard writes (`domain.csv`).
    pub csv: &'static str,
    /// What its tasks are called in messages (`cell`, `value`).
    pub task: &'static str,
    /// Whether each task writes exactly one CSV row (a sweep writes a row per branch point).
    pub one_row_per_task: bool,
    /// What the named columns of the CSV hold; every other column (the varied parameters or
    /// grid coordinates) is a [`Column::Number`].
    pub columns: &'static [(&'static str, Column)],
}

impl ShardKind {
    fn column(&self, name: &str) -> Column {
        self.columns
            .iter()
            .find(|(n, _)| *n == name)
            .map_or(Column::Number, |(_, c)| *c)
    }
}

/// One shard: its manifest, directory and CSV text.
struct Shard {
    manifest: Manifest,
    dir: PathBuf,
    text: String,
}

/// Reads and checks the manifests and CSVs of the shards in `dirs` of one study of `kind`, to
/// be merged into `out` (which must not be nor contain one of them).
pub fn merge_shards(dirs: &[PathBuf], out: &Path, kind: ShardKind) -> Result<Merged, AppError> {
    if dirs.is_empty() {
        return Err(MergeError::NoShards.into());
    }
    check_inputs(dirs, out)?;
    let mut shards = dirs
        .iter()
        .map(|d| read_shard(d, &kind))
        .collect::<Result<Vec<_>, _>>()?;
    shards.sort_by_key(|s| s.manifest.tasks.0);
    let (first, first_dir) = (&shards[0].manifest, &shards[0].dir);
    let mut covered = 0;
    let mut csv: Option<(StringRecord, CsvText)> = None;
    let mut rows = 0;
    let mut seconds = 0.0;
    for s in &shards {
        let m = &s.manifest;
        check_shard(
            m,
            first,
            &s.dir,
            first_dir,
            kind.command,
            kind.task,
            covered,
        )?;
        let (header, records) = read_rows(s, &kind, csv.as_ref().map(|c| &c.0))?;
        check_rows(s, records.len(), &kind)?;
        let (_, text) = csv.get_or_insert_with(|| (header.clone(), CsvText::new(&header)));
        for r in &records {
            text.row(r);
        }
        covered = m.tasks.1;
        seconds += m.seconds;
        rows += records.len();
    }
    if covered != first.total_tasks {
        return Err(MergeError::Incomplete {
            task: kind.task,
            covered,
            total: first.total_tasks,
        }
        .into());
    }
    Ok(Merged {
        first: first.clone(),
        first_dir: first_dir.clone(),
        csv: csv.map(|(_, t)| t.finish()).unwrap_or_default(),
        rows,
        seconds,
    })
}

/// Checks that every shard directory exists and that `out` is none of them and contains none.
fn check_inputs(dirs: &[PathBuf], out: &Path) -> Result<(), MergeError> {
    let o = resolved(out);
    for d in dirs {
        if !d.is_dir() {
            return Err(MergeError::NoDirectory { dir: d.clone() });
        }
        if resolved(d).starts_with(&o) {
            return Err(MergeError::OutIsInput {
                out: out.into(),
                dir: d.clone(),
            });
        }
    }
    Ok(())
}

/// `p` as an absolute path with its existing part canonical (links and `..` resolved), so
/// that two spellings of one directory compare equal.
fn resolved(p: &Path) -> PathBuf {
    let abs = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let mut rest = Vec::new();
    let mut at = abs.as_path();
    loop {
        if let Ok(mut c) = at.canonicalize() {
            c.extend(rest.iter().rev());
            return c;
        }
        match (at.parent(), at.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_owned());
                at = parent;
            }
            _ => return abs,
        }
    }
}

/// Reads the manifest and the CSV text of the shard in `dir`.
fn read_shard(dir: &Path, kind: &ShardKind) -> Result<Shard, AppError> {
    let manifest = read_manifest(dir)?;
    if manifest.command != kind.command {
        return Err(MergeError::OtherCommand {
            dir: dir.into(),
            found: manifest.command,
            command: kind.command,
        }
        .into());
    }
    let file = dir.join(kind.csv);
    let text = std::fs::read_to_string(&file).map_err(|source| AppError::Read {
        path: file.clone(),
        source,
    })?;
    Ok(Shard {
        manifest,
        dir: dir.into(),
        text,
    })
}

/// The header and rows of a shard's CSV, which must be a whole one of `kind`: the header
/// `first` (the first shard's, when given), every row as many fields as the header, every
/// field of its column's kind, a line break at the end.
fn read_rows(
    s: &Shard,
    kind: &ShardKind,
    first: Option<&StringRecord>,
) -> Result<(StringRecord, Vec<StringRecord>), MergeError> {
    let file = s.dir.join(kind.csv);
    let bad = |line, problem| MergeError::BadRow {
        file: file.clone(),
        line,
        problem,
    };
    let mut records = reader(s.text.as_bytes(), false).into_records();
    let header = match records.next() {
        None => return Err(MergeError::Empty { file }),
        Some(h) => h.map_err(|e| bad(1, csv_problem(&e)))?,
    };
    if first.is_some_and(|f| *f != header) {
        return Err(MergeError::Header {
            dir: s.dir.clone(),
            csv: kind.csv,
        });
    }
    let columns: Vec<Column> = header.iter().map(|h| kind.column(h)).collect();
    let mut rows = Vec::new();
    for r in records {
        let r = r.map_err(|e| bad(e.position().map_or(0, |p| p.line()), csv_problem(&e)))?;
        let line = r.position().map_or(0, |p| p.line());
        for ((value, column), name) in r.iter().zip(&columns).zip(&header) {
            column.check(value).map_err(|expected| {
                bad(
                    line,
                    RowProblem::Field {
                        column: name.into(),
                        value: value.into(),
                        expected,
                    },
                )
            })?;
        }
        rows.push(r);
    }
    if !s.text.ends_with('\n') {
        return Err(bad(s.text.lines().count() as u64, RowProblem::Unterminated));
    }
    Ok((header, rows))
}

fn csv_problem(e: &csv::Error) -> RowProblem {
    match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => RowProblem::Fields {
            expected: *expected_len,
            found: *len,
        },
        _ => RowProblem::Csv(e.to_string()),
    }
}

/// Checks that shard `m` (in `dir`) belongs to the study of `first` and starts at `covered`.
fn check_shard(
    m: &Manifest,
    first: &Manifest,
    dir: &Path,
    first_dir: &Path,
    command: &'static str,
    task: &'static str,
    covered: usize,
) -> Result<(), MergeError> {
    if m.spec_hash != first.spec_hash
        || m.spec != first.spec
        || m.settings != first.settings
        || m.parameters != first.parameters
        || m.seed != first.seed
        || m.total_tasks != first.total_tasks
    {
        return Err(MergeError::OtherStudy {
            dir: dir.to_path_buf(),
            first: first_dir.to_path_buf(),
            command,
        });
    }
    if m.tasks.0 != covered {
        return Err(MergeError::Gap {
            dir: dir.to_path_buf(),
            task,
            covered,
            start: m.tasks.0,
        });
    }
    if !m.complete {
        return Err(MergeError::Interrupted {
            dir: dir.to_path_buf(),
            task,
            start: m.tasks.0,
            end: m.tasks.1,
        });
    }
    Ok(())
}

/// Checks that the shard's CSV has as many rows (`rows`) as its manifest records (or, for
/// manifests without `rows`, one per task where each task writes one).
fn check_rows(s: &Shard, rows: usize, kind: &ShardKind) -> Result<(), MergeError> {
    let m = &s.manifest;
    let expected = m
        .rows
        .or(kind.one_row_per_task.then_some(m.tasks.1 - m.tasks.0));
    match expected {
        Some(expected) if expected != rows => Err(MergeError::Rows {
            dir: s.dir.clone(),
            csv: kind.csv,
            rows,
            expected,
        }),
        _ => Ok(()),
    }
}

/// Writes the merged study into `out`: the CSV, the figures `figures` draws and, last, the
/// manifest of the whole study.
pub fn write_merged(
    out: &Path,
    merged: &Merged,
    kind: ShardKind,
    figures: Figures<'_>,
) -> Result<(), AppError> {
    Output::create(out)?.study(
        StudyCsv {
            name: kind.csv,
            text: &merged.csv,
            rows: merged.rows,
        },
        Some(figures),
        Manifest::merged(&merged.first, merged.seconds),
        None,
    )
}

/// The bundled model's name from a manifest's spec file (`specs/pw.toml` → `pw`).
pub fn model_of(m: &Manifest) -> String {
    Path::new(&m.spec)
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or(&m.spec)
        .to_string()
}

/// `gaitlab merge`: joins the shards in `dirs` into `out`, by the command their first
/// manifest records (sweep, domain or basin).
pub fn merge(dirs: &[PathBuf], out: &Path, w: &mut dyn std::io::Write) -> Result<(), AppError> {
    let Some(first) = dirs.first() else {
        return Err(MergeError::NoDirectories.into());
    };
    check_inputs(dirs, out)?;
    match read_manifest(first)?.command.as_str() {
        "sweep" => super::sweep::merge_sweeps(dirs, out, w),
        "domain" => super::domain::merge_domains(dirs, out, w),
        "basin" => super::basin::merge_basins(dirs, out, w),
        other => Err(MergeError::NotAStudy(other.into()).into()),
    }
}

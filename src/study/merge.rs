//! Joining the outputs of `--shard K/N` runs: the manifests and CSVs of the shards of one
//! study are checked (same command, spec, settings, parameters and seed; contiguous, complete,
//! covering every task, one header) and their rows concatenated in task order.

use std::path::{Path, PathBuf};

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
}

/// The shards of one study, merged.
pub struct Merged {
    /// The manifest of the first shard (in task order).
    pub first: Manifest,
    /// The header and every shard's rows, in task order.
    pub csv: String,
    /// The sum of the shards' run times.
    pub seconds: f64,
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
}

/// Reads and checks the manifests and CSVs of the shards in `dirs` of one study of `kind`.
pub fn merge_shards(dirs: &[PathBuf], kind: ShardKind) -> Result<Merged, AppError> {
    let ShardKind {
        command,
        csv: csv_name,
        task,
        one_row_per_task,
    } = kind;
    if dirs.is_empty() {
        return Err(MergeError::NoShards.into());
    }
    let mut parts = Vec::new();
    for d in dirs {
        let m = read_manifest(d)?;
        if m.command != command {
            return Err(MergeError::OtherCommand {
                dir: d.clone(),
                found: m.command,
                command,
            }
            .into());
        }
        let p = d.join(csv_name);
        let text =
            std::fs::read_to_string(&p).map_err(|source| AppError::Read { path: p, source })?;
        parts.push((m, text, d.clone()));
    }
    parts.sort_by_key(|(m, _, _)| m.tasks.0);
    let first = parts[0].0.clone();
    let mut covered = 0;
    let mut csv = String::new();
    let mut seconds = 0.0;
    for (m, text, dir) in &parts {
        check_shard(m, &first, dir, &parts[0].2, command, task, covered)?;
        covered = m.tasks.1;
        seconds += m.seconds;
        let expected = one_row_per_task.then_some(m.tasks.1 - m.tasks.0);
        append_rows(&mut csv, text, dir, csv_name, expected)?;
    }
    if covered != first.total_tasks {
        return Err(MergeError::Incomplete {
            task,
            covered,
            total: first.total_tasks,
        }
        .into());
    }
    Ok(Merged {
        first,
        csv,
        seconds,
    })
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

/// Appends the rows of one shard's CSV `text` to `csv` (with the header if `csv` is empty);
/// its header must be the first shard's and its rows `expected` in number (when given).
fn append_rows(
    csv: &mut String,
    text: &str,
    dir: &Path,
    csv_name: &'static str,
    expected: Option<usize>,
) -> Result<(), MergeError> {
    let mut lines = text.lines();
    let header = lines.next().unwrap_or("");
    if csv.is_empty() {
        csv.push_str(header);
        csv.push('\n');
    } else if header != csv.lines().next().unwrap_or("") {
        return Err(MergeError::Header {
            dir: dir.to_path_buf(),
            csv: csv_name,
        });
    }
    let mut rows = 0;
    for l in lines {
        csv.push_str(l);
        csv.push('\n');
        rows += 1;
    }
    if let Some(expected) = expected.filter(|&e| e != rows) {
        return Err(MergeError::Rows {
            dir: dir.to_path_buf(),
            csv: csv_name,
            rows,
            expected,
        });
    }
    Ok(())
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
    match read_manifest(first)?.command.as_str() {
        "sweep" => super::sweep::merge_sweeps(dirs, out, w),
        "domain" => super::domain::merge_domains(dirs, out, w),
        "basin" => super::basin::merge_basins(dirs, out, w),
        other => Err(MergeError::NotAStudy(other.into()).into()),
    }
}

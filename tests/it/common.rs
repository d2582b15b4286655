//! Shared helpers of the integration tests.
#![allow(dead_code)]

use gaitlab_runtime::model::Model;
use gaitlab_runtime::walker::Walker;

/// Parameters of a model with overrides by name.
pub fn params<M: Model>(m: &M, sets: &[(&str, f64)]) -> Vec<f64> {
    let info = m.info();
    let mut p = info.default_params();
    for (n, v) in sets {
        p[info
            .param_index(n)
            .unwrap_or_else(|| panic!("no parameter {n}"))] = *v;
    }
    p
}

pub fn walker<M: Model>(m: M, sets: &[(&str, f64)]) -> Walker<M> {
    let p = params(&m, sets);
    Walker::new(m, p).unwrap()
}

/// A small deterministic generator of test states (splitmix64).
pub struct Rng(pub u64);
impl Rng {
    pub fn next(&mut self) -> f64 {
        let mut g = gaitlab_runtime::splitmix::SplitMix64(self.0);
        let v = g.next_f64();
        self.0 = g.0;
        v
    }
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

pub fn assert_close(a: f64, b: f64, tol: f64, what: &str) {
    assert!(
        (a - b).abs() <= tol * (1.0 + b.abs()),
        "{what}: {a} vs {b} (tol {tol:e})"
    );
}

// Helpers of the study tests.

use std::path::{Path, PathBuf};

use gaitlab::study::{Shard, StudyCtx};

/// `CARGO_TARGET_TMPDIR/<group>/<name>`, removed if it exists (not created).
pub fn fresh_dir(group: &str, name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(group)
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A study context writing to `out`, without a progress bar.
pub fn study_ctx(out: &Path, seed: u64, shard: Option<Shard>) -> StudyCtx {
    StudyCtx {
        out: out.to_path_buf(),
        seed,
        shard,
        progress: false,
    }
}

/// A file's text (panics naming the file).
pub fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A CSV as (header, rows of fields).
pub fn table(csv: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut l = csv.lines();
    let h = l.next().unwrap().split(',').map(String::from).collect();
    (
        h,
        l.map(|r| r.split(',').map(String::from).collect())
            .collect(),
    )
}

/// The index of column `name` (panics listing the header).
pub fn col(h: &[String], name: &str) -> usize {
    h.iter()
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name} in {h:?}"))
}

/// Runs the CLI binary `exe` (the crate's `CARGO_BIN_EXE_gaitlab`) in the crate directory:
/// (exit code, stdout, stderr).
pub fn run_cli(exe: &str, args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(exe)
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

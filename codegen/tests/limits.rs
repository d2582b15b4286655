//! The bounds of docs/limits.md leave a wide margin for every bundled spec: each one resolves,
//! and its largest file, expression string, resolved expression (nodes and depth) and total
//! stay far below the limits. Run with `--nocapture` to see the measured values.

use std::path::{Path, PathBuf};

use gaitlab_codegen::expr::{self, Expr, MAX_DEPTH, MAX_EXPR_LEN};
use gaitlab_codegen::resolve::{MAX_FILE_BYTES, MAX_NODES, MAX_TOTAL_NODES};
use gaitlab_codegen::{Model, load};

fn bundled() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../specs");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("specs/ is readable")
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    v.sort();
    assert!(
        v.len() >= 5,
        "expected the bundled specs in {}",
        dir.display()
    );
    v
}

/// Every resolved expression of a model: those the generated code evaluates, and the checks.
fn expressions(m: &Model) -> Vec<&Expr> {
    let mut v = m.evaluated_exprs();
    v.extend(m.checks.iter().map(|c| &c.expr));
    v
}

/// Longest string value in a TOML text (a bound on its longest expression string).
fn longest_string(text: &str) -> usize {
    text.split('"')
        .skip(1)
        .step_by(2)
        .map(str::len)
        .max()
        .unwrap_or(0)
}

#[test]
fn bundled_specs_stay_far_below_the_limits() {
    let (mut file, mut string, mut nodes, mut depth, mut total) = (0, 0, 0, 0, 0);
    for p in bundled() {
        let text = std::fs::read_to_string(&p).unwrap();
        let m = load(&p).unwrap_or_else(|e| panic!("{} should resolve: {e}", p.display()));
        let stats: Vec<(usize, usize)> =
            expressions(&m).iter().map(|e| e.size_and_depth()).collect();
        let n = stats.iter().map(|s| s.0).max().unwrap_or(0);
        let d = stats.iter().map(|s| s.1).max().unwrap_or(0);
        let t: usize = stats.iter().map(|s| s.0).sum();
        println!(
            "{}: {} bytes, longest string {} bytes, largest expression {n} nodes, deepest {d} levels, {t} nodes in the model",
            p.display(),
            text.len(),
            longest_string(&text)
        );
        file = file.max(text.len());
        string = string.max(longest_string(&text));
        nodes = nodes.max(n);
        depth = depth.max(d);
        total = total.max(t);
    }
    println!(
        "largest: file {file} / {MAX_FILE_BYTES}, string {string} / {MAX_EXPR_LEN}, nodes {nodes} / {MAX_NODES}, depth {depth} / {MAX_DEPTH}, model total {total} / {MAX_TOTAL_NODES}"
    );
    // At least a factor of 10 below every bound.
    assert!(file * 10 <= MAX_FILE_BYTES, "file {file}");
    assert!(string * 10 <= MAX_EXPR_LEN, "string {string}");
    assert!(nodes * 10 <= MAX_NODES, "nodes {nodes}");
    assert!(depth * 10 <= MAX_DEPTH, "depth {depth}");
    assert!(total * 10 <= MAX_TOTAL_NODES, "total {total}");
    let _ = expr::parse("1"); // the module is public
}

//! Mutation fuzzing of spec validation (`resolve_text` and `load`, i.e. `gaitlab check`).
//!
//! Mutates the bundled specs (`../specs/*.toml`, read at test time): deletes, duplicates and
//! swaps lines, replaces numbers by 0, -1, 1e308, nan, inf, inserts characters and escapes,
//! duplicates definitions, plants long flat sums, deep nestings, doubling chains of
//! definitions and functions, non-finite constants and failing checks, and asserts for every
//! case:
//!
//! - no panic, no abort: the cases run in a child process (a stack overflow or the allocation
//!   cap aborts only the child, and the parent reports the last input), each on a thread with
//!   a 2 MiB stack (the default of test threads; the CLI's main thread has 8 MiB);
//! - bounded time (each case within [`CASE_SECONDS`]) and memory (live allocations are
//!   capped at [`MEMORY_CAP`] bytes; the peak of each case is checked against [`CASE_MEMORY`]);
//! - every rejection names the file and a 1-based line and column inside the text, has a
//!   message, and names a key unless it is about the file as a whole (its size or encoding),
//!   or is a TOML error before any key or in a table header without a name.
//!
//! `GAITLAB_FUZZ_CASES` sets the number of cases (default 1500, about 10 s in release);
//! `GAITLAB_FUZZ_SEED` fixes the seed (default: random, printed).

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use gaitlab_codegen::{CodegenError, SpecError, load, resolve_text};
use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

/// Longest a single case may take.
const CASE_SECONDS: u64 = 10;
/// Most memory a single case may hold at once.
const CASE_MEMORY: usize = 512 << 20;
/// Allocations past this many live bytes fail (and abort the child process).
const MEMORY_CAP: usize = 1 << 30;
/// Set in the child process.
const CHILD: &str = "GAITLAB_CODEGEN_FUZZ_CHILD";

struct Capped;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Capped {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let live = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
        if live > MEMORY_CAP {
            LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
            return std::ptr::null_mut();
        }
        PEAK.fetch_max(live, Ordering::Relaxed);
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        // SAFETY: `ptr` was allocated by `alloc` above with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Capped = Capped;

fn bundled() -> Vec<(String, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../specs");
    let mut v: Vec<(String, String)> = std::fs::read_dir(&dir)
        .expect("specs/ is readable")
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| {
            let name = p.file_stem().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read_to_string(&p).expect("spec is readable"))
        })
        .collect();
    v.sort();
    assert!(!v.is_empty(), "no specs in {}", dir.display());
    v
}

/// One mutation: a kind and some random material for it.
#[derive(Clone, Debug)]
struct Mutation {
    kind: u8,
    a: Index,
    b: Index,
    n: usize,
    c: char,
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let c = prop_oneof![
        4 => proptest::sample::select(vec![
            '"', '\'', '[', ']', '{', '}', '=', ',', '.', '\n', '#', '(', ')', '*', '/', '^', '-',
            '+', '<', '>', ' ', '_', '0', '1', '9', 'e', 'x', 'q', 't', '\\', '\t', 'é',
        ]),
        1 => any::<char>(),
    ];
    (0..KINDS, any::<Index>(), any::<Index>(), 0..3000usize, c)
        .prop_map(|(kind, a, b, n, c)| Mutation { kind, a, b, n, c })
}

const KINDS: u8 = 16;

/// Byte ranges of the contents of the `"…"` strings on `line` (no escapes handled: good
/// enough to pick a place to mutate).
fn strings(line: &str) -> Vec<(usize, usize)> {
    let mut v = Vec::new();
    let mut start = None;
    for (i, ch) in line.char_indices() {
        if ch == '"' {
            match start.take() {
                None => start = Some(i + 1),
                Some(s) => v.push((s, i)),
            }
        }
    }
    v
}

/// Declared names of the spec (`name = ` at line start), used to plant references.
fn names(text: &str) -> Vec<String> {
    text.lines()
        .filter_map(|l| l.split_once('=').map(|(k, _)| k.trim()))
        .filter(|k| !k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'))
        .map(str::to_string)
        .collect()
}

fn apply(text: &str, m: &Mutation) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    if lines.is_empty() {
        lines.push(String::new());
    }
    let i = m.a.index(lines.len());
    let j = m.b.index(lines.len());
    let names = names(text);
    let some_name = |k: usize| {
        if names.is_empty() {
            "x".to_string()
        } else {
            names[k % names.len()].clone()
        }
    };
    // Replaces the content of a string on line `i` (if any) by `new`.
    let replace_string = |lines: &mut Vec<String>, new: &str| {
        for k in 0..lines.len() {
            let li = (i + k) % lines.len();
            let ss = strings(&lines[li]);
            if !ss.is_empty() {
                let (s, e) = ss[m.n % ss.len()];
                lines[li].replace_range(s..e, new);
                return;
            }
        }
    };
    match m.kind {
        0 => {
            lines.remove(i);
        }
        1 => {
            let l = lines[i].clone();
            lines.insert(j, l);
        }
        2 => lines.swap(i, j),
        3 => {
            // A number replaced by a hostile value.
            const VALUES: [&str; 9] = [
                "0", "-1", "1e308", "nan", "inf", "-inf", "-0.0", "1e-308", "-1e308",
            ];
            let v = VALUES[m.n % VALUES.len()];
            for k in 0..lines.len() {
                let li = (i + k) % lines.len();
                let l = &lines[li];
                if let Some(p) = l.find(|c: char| c.is_ascii_digit()) {
                    let end = l[p..]
                        .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-'))
                        .map_or(l.len(), |q| p + q);
                    lines[li].replace_range(p..end, v);
                    break;
                }
            }
        }
        4 => {
            // A character inserted anywhere.
            let l = &mut lines[i];
            let at = l
                .char_indices()
                .nth(m.n % (l.chars().count() + 1))
                .map_or(l.len(), |(p, _)| p);
            l.insert(at, m.c);
        }
        5 => {
            // A definition duplicated (same name or a new one).
            let l = lines[i].clone();
            let l = if m.n.is_multiple_of(2) {
                l
            } else {
                l.replacen('=', &format!("{} =", m.c.is_alphanumeric() as u8), 1)
            };
            lines.insert(j, l);
        }
        6 => {
            // A long flat sum (or product) of a declared name.
            let op = if m.n.is_multiple_of(2) { "+" } else { "*" };
            let sum = vec![some_name(m.n); 1 + m.n % 1200].join(op);
            replace_string(&mut lines, &sum);
        }
        7 => {
            // Deep nesting: parentheses, unary minus, powers or calls.
            let n = m.n % 700;
            let x = some_name(m.n);
            let deep = match m.n % 4 {
                0 => format!("{}{x}{}", "(".repeat(n), ")".repeat(n)),
                1 => format!("{}{x}", "-".repeat(n)),
                2 => vec![x.as_str(); n + 1].join("^"),
                _ => format!("{}{x}{}", "sin(".repeat(n), ")".repeat(n)),
            };
            replace_string(&mut lines, &deep);
        }
        8 => {
            // A doubling chain of definitions, used somewhere.
            let n = 1 + m.n % 30;
            let x = some_name(m.n);
            let mut block = format!("\n[definitions]\nzz0 = \"{x} + {x}\"\n");
            for k in 1..n {
                block.push_str(&format!("zz{k} = \"zz{} + zz{}\"\n", k - 1, k - 1));
            }
            lines.push(block);
            replace_string(&mut lines, &format!("zz{}", n - 1));
        }
        9 => {
            // A doubling chain of functions.
            let n = 1 + m.n % 30;
            let mut block =
                String::from("\n[functions]\nff0 = { args = [\"u\"], expr = \"u + u\" }\n");
            for k in 1..n {
                block.push_str(&format!(
                    "ff{k} = {{ args = [\"u\"], expr = \"ff{}(u) * ff{}(u)\" }}\n",
                    k - 1,
                    k - 1
                ));
            }
            lines.push(block);
            replace_string(&mut lines, &format!("ff{}({})", n - 1, some_name(m.n)));
        }
        10 => {
            // A long chain of definitions.
            let n = 1 + m.n;
            let mut block = format!("\n[definitions]\nyy0 = \"{}\"\n", some_name(m.n));
            for k in 1..n {
                block.push_str(&format!("yy{k} = \"yy{} + 1\"\n", k - 1));
            }
            lines.push(block);
            replace_string(&mut lines, &format!("yy{}", n - 1));
        }
        11 => {
            // A non-finite constant planted in an expression.
            const BAD: [&str; 6] = ["1/0", "log(-1)", "sqrt(-1)", "0/0", "exp(1000)", "log(0)"];
            let bad = BAD[m.n % BAD.len()];
            let x = some_name(m.n / 7);
            replace_string(&mut lines, &format!("{x} + {bad}"));
        }
        12 => {
            // A check that may fail at the defaults.
            let (a, b) = (some_name(m.n), some_name(m.n / 3));
            let cmp = ["<", "<=", ">", ">="][m.n % 4];
            lines.push(format!(
                "\n[[checks]]\nrequire = \"{a} {cmp} {b}\"\nmessage = \"fuzz\"\n"
            ));
        }
        13 => {
            // An escape inserted into a string.
            const ESC: [&str; 8] = [
                "\\u00e9",
                "\\\\",
                "\\\"",
                "\\t",
                "\\n",
                "\\u0020",
                "\\U0001F600",
                "\\x41",
            ];
            let e = ESC[m.n % ESC.len()];
            let l = &mut lines[i];
            if let Some(&(s, end)) = strings(l).first() {
                let at = s + (m.n % (end - s + 1));
                if l.is_char_boundary(at) {
                    l.insert_str(at, e);
                }
            }
        }
        14 => {
            // A generated-name collision: a declaration line copied with a suffix.
            let l = lines[i].clone();
            if let Some((k, v)) = l.split_once('=') {
                let suffix =
                    ["_jacobian", "_bias", "_x", "_dot", "_angle", "_set", "_map"][m.n % 7];
                lines.insert(j, format!("{}{suffix} ={v}", k.trim_end()));
            }
        }
        _ => {
            // A line cut at a random place.
            let l = &mut lines[i];
            let cut = l
                .char_indices()
                .nth(m.n % (l.chars().count() + 1))
                .map_or(l.len(), |(p, _)| p);
            l.truncate(cut);
        }
    }
    let mut out = lines.join("\n");
    out.push('\n');
    out
}

/// Checks one error of `text` (checked under `path`).
fn check_error(path: &Path, text: &str, e: &SpecError) -> Result<(), String> {
    let lines = text.split('\n').count();
    let whole_file = e.message.contains("larger than") || e.message.contains("UTF-8");
    if e.file != path {
        return Err(format!("wrong file in `{e}`"));
    }
    if e.location.line < 1 || e.location.line > lines {
        return Err(format!("line outside the {lines} lines of the text: `{e}`"));
    }
    if e.location.column < 1 {
        return Err(format!("column 0 in `{e}`"));
    }
    if e.message.is_empty() {
        return Err(format!("empty message in `{e}`"));
    }
    if e.key.is_empty() && !whole_file {
        // Only a TOML error before any key or table header may lack a key.
        let before: Vec<&str> = text.split('\n').take(e.location.line - 1).collect();
        let keyed = before.iter().any(|l| {
            let l = l.trim_start();
            l.starts_with('[')
                || (!l.starts_with('#')
                    && l.split_once('=').is_some_and(|(k, _)| !k.trim().is_empty()))
        });
        // ... or one in a table header without a name (`[`, `[]`, `[[ ]]`).
        let line = text
            .split('\n')
            .nth(e.location.line - 1)
            .unwrap_or("")
            .trim();
        let nameless_header = line.starts_with('[')
            && line
                .trim_start_matches('[')
                .split(']')
                .next()
                .is_some_and(|h| h.trim().is_empty());
        if !e.message.starts_with("TOML") || (keyed && !nameless_header) {
            return Err(format!("no key in `{e}`"));
        }
    }
    let shown = e.to_string();
    if !shown.starts_with(&format!(
        "{}:{}:{}: ",
        path.display(),
        e.location.line,
        e.location.column
    )) {
        return Err(format!("`{shown}` does not start with file:line:column"));
    }
    Ok(())
}

/// Resolves `text` on a thread with a 2 MiB stack, within [`CASE_SECONDS`] and
/// [`CASE_MEMORY`]; through `load` (a file) when `via_file`.
fn run_case(name: &str, text: String, via_file: Option<&Path>) -> Result<(), String> {
    let path = match via_file {
        Some(dir) => dir.join(format!("{name}.toml")),
        None => PathBuf::from(format!("specs/{name}.toml")),
    };
    if let Some(dir) = via_file {
        // (Re)created for each case: something may clean the temporary directory meanwhile.
        std::fs::create_dir_all(dir)
            .and_then(|_| std::fs::write(&path, &text))
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    let (tx, rx) = std::sync::mpsc::channel();
    let (p, t, file) = (path.clone(), text.clone(), via_file.is_some());
    let base = LIVE.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    let start = Instant::now();
    std::thread::Builder::new()
        .stack_size(2 << 20)
        .spawn(move || {
            let r = if file {
                match load(&p) {
                    Ok(_) => Ok(()),
                    Err(CodegenError::Spec(e)) => Err(Some(e)),
                    Err(_) => Err(None),
                }
            } else {
                resolve_text(&p, &t).map(|_| ()).map_err(Some)
            };
            let _ = tx.send(r);
        })
        .map_err(|e| e.to_string())?;
    let r = match rx.recv_timeout(Duration::from_secs(CASE_SECONDS)) {
        Ok(r) => r,
        Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
            eprintln!("case took more than {CASE_SECONDS} s");
            std::process::abort();
        }
        Err(e) => return Err(format!("the case panicked ({e})")),
    };
    let secs = start.elapsed().as_secs_f64();
    let peak = PEAK.load(Ordering::Relaxed).saturating_sub(base);
    SLOWEST.fetch_max((secs * 1e6) as usize, Ordering::Relaxed);
    MOST_MEMORY.fetch_max(peak, Ordering::Relaxed);
    if peak > CASE_MEMORY {
        return Err(format!("the case held {peak} bytes at once"));
    }
    match r {
        Ok(()) => {
            ACCEPTED.fetch_add(1, Ordering::Relaxed);
            Ok(())
        }
        Err(Some(e)) => {
            REJECTED.fetch_add(1, Ordering::Relaxed);
            check_error(&path, &text, &e).map_err(|m| {
                let l = text
                    .split('\n')
                    .nth(e.location.line.saturating_sub(1))
                    .unwrap_or("");
                let l: String = l.chars().take(300).collect();
                format!("{m}\n  the line: {l:?}")
            })
        }
        Err(None) => Ok(()), // an I/O error of the temporary file
    }
}

static SLOWEST: AtomicUsize = AtomicUsize::new(0);
static MOST_MEMORY: AtomicUsize = AtomicUsize::new(0);
static ACCEPTED: AtomicUsize = AtomicUsize::new(0);
static REJECTED: AtomicUsize = AtomicUsize::new(0);

#[test]
fn fuzz_specs() {
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "fuzz_child",
            "--exact",
            "--ignored",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD, "1")
        .output()
        .expect("the test binary can be run");
    let stderr = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let last = std::fs::read_to_string(last_case_file()).unwrap_or_default();
    assert!(
        out.status.success(),
        "fuzz child failed ({}):\n{stdout}\n{stderr}\n--- last input (truncated) ---\n{}",
        out.status,
        last.chars().take(4000).collect::<String>()
    );
    for l in stdout.lines().filter(|l| l.starts_with("fuzz:")) {
        println!("{l}");
    }
}

fn last_case_file() -> PathBuf {
    std::env::temp_dir().join(format!(
        "gaitlab-fuzz-last-case-{}.toml",
        std::process::id()
    ))
}

#[test]
#[ignore = "helper of `fuzz_specs` (runs in its child process)"]
fn fuzz_child() {
    if std::env::var_os(CHILD).is_none() {
        return;
    }
    // The parent's file name (it reads the last input after a crash).
    let parent = std::os::unix::process::parent_id();
    let last = std::env::temp_dir().join(format!("gaitlab-fuzz-last-case-{parent}.toml"));
    let cases: u32 = std::env::var("GAITLAB_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1500);
    let seed: u64 = std::env::var("GAITLAB_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos() as u64)
        });
    println!("fuzz: seed {seed} (GAITLAB_FUZZ_SEED), {cases} cases (GAITLAB_FUZZ_CASES)");
    let specs = bundled();
    let dir = std::env::temp_dir().join(format!("gaitlab-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases,
            failure_persistence: None,
            max_shrink_iters: 200,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &bytes),
    );
    let start = Instant::now();
    let strategy = (
        0..specs.len(),
        proptest::collection::vec(mutation(), 1..5),
        0..16u8,
    );
    let result = runner.run(&strategy, |(which, muts, file)| {
        let (name, text) = &specs[which];
        let mut t = text.clone();
        for m in &muts {
            t = apply(&t, m);
        }
        let _ = std::fs::write(&last, &t);
        let via_file = (file == 0).then_some(dir.as_path());
        run_case(name, t, via_file).map_err(TestCaseError::fail)
    });
    let _ = std::fs::remove_dir_all(&dir);
    println!(
        "fuzz: {cases} cases in {:.1} s: {} accepted, {} rejected; slowest case {:.3} s, most memory held by one case {:.1} MiB",
        start.elapsed().as_secs_f64(),
        ACCEPTED.load(Ordering::Relaxed),
        REJECTED.load(Ordering::Relaxed),
        SLOWEST.load(Ordering::Relaxed) as f64 / 1e6,
        MOST_MEMORY.load(Ordering::Relaxed) as f64 / (1 << 20) as f64
    );
    if let Err(e) = result {
        panic!("{e}");
    }
    let _ = std::fs::remove_file(&last);
}

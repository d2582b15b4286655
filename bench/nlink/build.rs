//! Derives the n-link walker specs (`specs/nlinkN.toml`, `specs/nlinkNa.toml`, written by
//! `gen.py`) into `OUT_DIR`, timing each stage of the derivation, and writes `OUT_DIR/models.rs`:
//! the generated modules and a table of what each derivation cost (`src/main.rs` measures the
//! rest).
//!
//! The stages are those of `gaitlab_codegen::generate` (and so of `Builder`), called one by one:
//! resolve (parse and validate), bridge (the symbolica view of the model, with the choice of
//! rewrites of linear derived parameters), derive (M, N, V′, constraints, guards, resets),
//! emit (simplified code forms compiled to straight-line programs, the Rust module) and document
//! (every expression simplified and checked, the Markdown equations document).
//!
//! `NLINK_MAX_N` (default 3, enough for the tests) is the largest n derived; `NLINK_MAX_N=8`
//! derives the whole family; `NLINK_MAX_N_RELATIVE` caps the relative-angle family alone.
//! `NLINK_PROFILE=NAME,...` also times the simplifier's steps on each group of those models'
//! equations ([`profile`]). A family (relative or absolute angles) stops at the first n whose
//! derivation took longer than `NLINK_BUDGET` seconds (default 60), and lists the larger n as
//! skipped. symbolica runs restricted, one thread of one process: the derivations run in this
//! thread, one after the other, holding the lock `gaitlab_codegen::Builder` holds.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use gaitlab_codegen::{CodegenError, derive, doc, emit, symbolic};

/// Why the build script failed: every variant names the file or variable at fault. Its `Debug`
/// is its message, so that `main`'s error prints as a message.
#[derive(thiserror::Error)]
enum Error {
    #[error("bench/nlink: {key}={value}: not a number")]
    Env { key: &'static str, value: String },
    #[error("bench/nlink: {}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A spec that does not load, derive or emit (its message names the file, line and key).
    #[error("{0}")]
    Spec(#[from] CodegenError),
}

impl std::fmt::Debug for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Display::fmt(self, f)
    }
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// One derived model: what `models.rs` records about it.
struct Derived {
    name: String,
    n: usize,
    absolute: bool,
    /// Seconds of resolve, bridge, derive, emit and document.
    stages: [f64; 5],
    rust: String,
}

fn main() -> Result<(), Error> {
    let manifest = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    println!("cargo:rerun-if-env-changed=NLINK_MAX_N");
    println!("cargo:rerun-if-env-changed=NLINK_BUDGET");
    println!("cargo:rerun-if-env-changed=NLINK_PROFILE");
    let profile_env = std::env::var("NLINK_PROFILE").unwrap_or_default();
    let profile_names: Vec<&str> = profile_env.split(',').map(str::trim).collect();
    println!("cargo:rerun-if-env-changed=NLINK_MAX_N_RELATIVE");
    let max_n = env_number("NLINK_MAX_N", 3.0)? as usize;
    let max_n_relative = env_number("NLINK_MAX_N_RELATIVE", max_n as f64)? as usize;
    let budget = env_number("NLINK_BUDGET", 60.0)?;
    let _lock = lock()?;
    let _ = std::fs::remove_file(out.join("progress.log"));
    let mut derived = Vec::new();
    let mut skipped = Vec::new();
    let mut profiles = String::new();
    // Absolute angles first: the family expected to stay cheap.
    for absolute in [true, false] {
        let mut over: Option<(usize, f64)> = None;
        for n in 2..=8 {
            let name = format!("nlink{n}{}", if absolute { "a" } else { "" });
            let spec = manifest.join("specs").join(format!("{name}.toml"));
            println!("cargo:rerun-if-changed={}", spec.display());
            let limit = if absolute {
                max_n
            } else {
                max_n.min(max_n_relative)
            };
            if n > limit {
                let key = if absolute || max_n <= max_n_relative {
                    "NLINK_MAX_N"
                } else {
                    "NLINK_MAX_N_RELATIVE"
                };
                skipped.push((name, format!("n > {key} = {limit}")));
                continue;
            }
            if let Some((m, s)) = over {
                skipped.push((
                    name,
                    format!("n = {m} took {s:.0} s > NLINK_BUDGET = {budget} s"),
                ));
                continue;
            }
            if profile_names.iter().any(|p| *p == name) {
                profiles.push_str(&profile(&out, &spec, &name)?);
            }
            let d = derive_one(&out, &spec, &name, n, absolute)?;
            let total: f64 = d.stages.iter().sum();
            progress(&out, &format!("{name}: {total:.2} s {:?}", d.stages))?;
            if total > budget {
                over = Some((n, total));
            }
            write(&out.join(format!("{name}.rs")), &d.rust)?;
            derived.push(d);
        }
    }
    let mut rs = models_rs(&derived, &skipped);
    writeln!(rs, "/// `NLINK_PROFILE=NAME`: where the simplification of NAME's equations spends its time.\npub static PROFILE: &str = {profiles:?};").unwrap();
    write(&out.join("models.rs"), &rs)
}

fn env_number(key: &'static str, default: f64) -> Result<f64, Error> {
    match std::env::var(key) {
        Ok(value) => value.trim().parse().map_err(|_| Error::Env { key, value }),
        Err(_) => Ok(default),
    }
}

/// The exclusive lock `gaitlab_codegen::Builder` holds while symbolica runs (so that another
/// build script of the same `cargo build` waits instead of aborting).
fn lock() -> Result<std::fs::File, Error> {
    let path = std::env::temp_dir().join(gaitlab_codegen::builder::LOCK_FILE);
    let f = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(io(&path))?;
    f.lock().map_err(io(&path))?;
    Ok(f)
}

/// Derives one spec stage by stage (as `gaitlab_codegen::generate` does), timing each stage.
fn derive_one(
    out: &Path,
    spec: &Path,
    name: &str,
    n: usize,
    absolute: bool,
) -> Result<Derived, Error> {
    let source = format!("bench/nlink/specs/{name}.toml");
    progress(out, &format!("{name}: start resolve"))?;
    let t = Instant::now();
    let model = gaitlab_codegen::load(spec)?;
    let resolve = t.elapsed().as_secs_f64();
    progress(out, &format!("{name}: start bridge"))?;
    let t = Instant::now();
    let br = symbolic::Bridge::new(&model);
    let bridge = t.elapsed().as_secs_f64();
    progress(out, &format!("{name}: start derive"))?;
    let t = Instant::now();
    let eq = derive::derive(&model, &br);
    let derive = t.elapsed().as_secs_f64();
    progress(out, &format!("{name}: start emit"))?;
    let t = Instant::now();
    let rust = emit::emit(&model, &eq, &br, &source)?.rust;
    let emit = t.elapsed().as_secs_f64();
    progress(out, &format!("{name}: start document"))?;
    let t = Instant::now();
    doc::document(&model, &eq, &br, &source)?;
    let document = t.elapsed().as_secs_f64();
    Ok(Derived {
        name: name.into(),
        n,
        absolute,
        stages: [resolve, bridge, derive, emit, document],
        rust,
    })
}

/// Times the simplifier's steps (`gaitlab_codegen::simplify`) on each group of `name`'s derived
/// equations, as `emit` and `document` run them on every expression: the Fourier normal form,
/// the compact form (Fourier form, collection by rate monomial and harmonic, factorisation of
/// each coefficient over ℚ), the numerical and the symbolic check, and symbolica's compilation
/// of the code forms into one program. Also the size of each group: terms of the expanded
/// expressions. One table, as text.
fn profile(out: &Path, spec: &Path, name: &str) -> Result<String, Error> {
    use gaitlab_codegen::simplify::{Fourier, Simplifier, canonical, code, verify};
    use symbolica::atom::{Atom, AtomCore, AtomView};
    progress(out, &format!("{name}: start profile"))?;
    let model = gaitlab_codegen::load(spec)?;
    let br = symbolic::Bridge::new(&model);
    let eq = derive::derive(&model, &br);
    let simp = Simplifier::new(&model, &br);
    let n = eq.mass.len();
    let mut groups: Vec<(&str, Vec<Atom>)> = vec![
        (
            "M (upper triangle)",
            (0..n).flat_map(|i| eq.mass[i][i..].to_vec()).collect(),
        ),
        (
            "N (Coriolis matrix)",
            eq.coriolis.iter().flatten().cloned().collect(),
        ),
        ("V'", eq.grad_v.clone()),
        ("K", vec![eq.kinetic.clone()]),
        ("V", vec![eq.potential.clone()]),
        ("mode h_f", eq.modes[0].h.clone()),
    ];
    let point = |p: &derive::PointEq| {
        let mut v = p.value.to_vec();
        v.extend(p.jac.iter().flatten().cloned());
        v.extend(p.bias.iter().cloned());
        v
    };
    groups.push((
        "points (value, J, J'q')",
        eq.points.iter().flat_map(point).collect(),
    ));
    groups.push(("com (value, J, J'q')", point(&eq.com)));
    // What the document simplifies: the entries of Q⁻ and Q⁺, or above its size limit the
    // relabelling's Jacobian (the matrices printed as products).
    let mut impact: Vec<Atom> = Vec::new();
    for im in gaitlab_codegen::impact::impact_matrices(&model, &eq, &br, 0)
        .into_iter()
        .flatten()
    {
        if im.expanded_terms_exceed(gaitlab_codegen::doc::IMPACT_TERMS) {
            // The columns P, as the document prints them.
            let jac = eq.resets[0].map_jac.as_deref().unwrap_or_default();
            for k in 0..n {
                impact.extend(im.free_before.iter().map(|&p| jac[k * n + p].clone()));
            }
        } else {
            impact.extend(im.q_minus.into_iter().chain(im.q_plus).flatten());
        }
    }
    groups.push(("impact matrices Q-, Q+ (document)", impact));
    let terms = |a: &Atom| match a.expand().as_view() {
        AtomView::Add(s) => s.iter().count(),
        _ => 1,
    };
    let mut t = format!(
        "{name}: simplifier steps per group of equations (seconds)\n{:<34} {:>5} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}\n",
        "group", "exprs", "terms", "fourier", "compact", "numeric", "symbolic", "compile"
    );
    for (label, atoms) in &groups {
        let mut secs = [0.0f64; 4];
        let mut nterms = 0;
        let mut forms = Vec::new();
        for a in atoms {
            nterms += terms(a);
            let c = Instant::now();
            let _ = Fourier::new(a, &canonical);
            secs[0] += c.elapsed().as_secs_f64();
            let c = Instant::now();
            let s = simp.compact_unchecked(a);
            secs[1] += c.elapsed().as_secs_f64();
            let c = Instant::now();
            let _ = verify::check_numerically(a, &s);
            secs[2] += c.elapsed().as_secs_f64();
            let c = Instant::now();
            let _ = canonical(&(a - &s));
            secs[3] += c.elapsed().as_secs_f64();
            forms.push(code::expand_compound_harmonics(&s));
        }
        let c = Instant::now();
        let _ = br.compile(&forms);
        let compile = c.elapsed().as_secs_f64();
        writeln!(
            t,
            "{label:<34} {:>5} {nterms:>8} {:>8.2} {:>8.2} {:>8.2} {:>8.2} {compile:>8.2}",
            atoms.len(),
            secs[0],
            secs[1],
            secs[2],
            secs[3]
        )
        .unwrap();
    }
    progress(out, &t)?;
    Ok(t)
}

/// Appends a line to `OUT_DIR/progress.log` (to follow a long build: `tail -f`).
fn progress(out: &Path, line: &str) -> Result<(), Error> {
    use std::io::Write as _;
    let path = out.join("progress.log");
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .map_err(io(&path))?;
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64());
    writeln!(f, "{now:.1} {line}").map_err(io(&path))
}

fn write(path: &Path, text: &str) -> Result<(), Error> {
    if std::fs::read_to_string(path).ok().as_deref() == Some(text) {
        return Ok(());
    }
    std::fs::write(path, text).map_err(io(path))
}

/// Straight-line instructions of the generated `mode_stance` (M_ff and h_f of the stance
/// mode, the work of one evaluation before the solve): its `let` lines, less the bindings of
/// the inputs `q[i]`, `qd[i]`; and its calls of `sin` and `cos`.
fn instructions(rust: &str) -> (usize, usize) {
    let mut inside = false;
    let (mut lets, mut trig) = (0, 0);
    for line in rust.lines() {
        let l = line.trim_start();
        if l.starts_with("pub fn mode_stance<") {
            inside = true;
            continue;
        }
        if !inside {
            continue;
        }
        if line.starts_with("    }") && line.trim() == "}" {
            break;
        }
        if l.starts_with("let ") && !l.contains("= q[") && !l.contains("= qd[") {
            lets += 1;
            trig += l.matches(".sin()").count() + l.matches(".cos()").count();
        }
    }
    (lets, trig)
}

/// `models.rs`: the modules, `DERIVED` (one `Derivation` per model), `SKIPPED` and
/// `measure_all`, which runs `crate::measure` on every model.
fn models_rs(derived: &[Derived], skipped: &[(String, String)]) -> String {
    let mut s = String::from("// @generated by bench/nlink/build.rs\n");
    for d in derived {
        writeln!(
            s,
            "include!(concat!(env!(\"OUT_DIR\"), \"/{}.rs\"));",
            d.name
        )
        .unwrap();
    }
    s.push_str("/// What each derivation cost (build.rs).\npub static DERIVED: &[crate::Derivation] = &[\n");
    for d in derived {
        let (lets, trig) = instructions(&d.rust);
        writeln!(
            s,
            "    crate::Derivation {{ name: {:?}, n: {}, absolute: {}, stages: {:?}, rust_lines: {}, rust_bytes: {}, instructions: {}, trig_calls: {} }},",
            d.name,
            d.n,
            d.absolute,
            d.stages,
            d.rust.lines().count(),
            d.rust.len(),
            lets,
            trig
        )
        .unwrap();
    }
    s.push_str(
        "];\n/// Specs not derived, with the reason.\npub static SKIPPED: &[(&str, &str)] = &[\n",
    );
    for (name, why) in skipped {
        writeln!(s, "    ({name:?}, {why:?}),").unwrap();
    }
    s.push_str("];\n/// `crate::measure` on every derived model, in `DERIVED` order.\n");
    s.push_str("pub fn measure_all(opts: &crate::Opts) -> Vec<Result<crate::Row, crate::BenchError>> {\n    let _ = opts;\n    vec![\n");
    for (i, d) in derived.iter().enumerate() {
        let ty = type_name(&d.name);
        writeln!(
            s,
            "        crate::measure({}::{ty}, &DERIVED[{i}], opts),",
            d.name
        )
        .unwrap();
    }
    s.push_str("    ]\n}\n");
    s
}

/// The generated model type of `name` (`nlink3a` → `Nlink3a`).
fn type_name(name: &str) -> String {
    let mut c = name.chars();
    let first = c.next().expect("a name").to_ascii_uppercase();
    std::iter::once(first).chain(c).collect()
}

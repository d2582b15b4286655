//! Derives every walker spec in `specs/` into `OUT_DIR/models/` (feature `derive`, default), or
//! compiles the committed copies in `models/` (without it: no symbolica is built or run).
//!
//! Symbolica is used here, in this one thread, and nowhere else in a build. A spec whose text,
//! and whose generator, have not changed since the last derivation is not derived again.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap()).join("models");
    std::fs::create_dir_all(&out).unwrap();
    println!("cargo:rerun-if-changed=specs");
    println!("cargo:rerun-if-changed=models");
    println!("cargo:rerun-if-env-changed=GAITLAB_TIMINGS");

    let specs = list(&root.join("specs"), "toml");
    for s in &specs {
        println!("cargo:rerun-if-changed={}", s.display());
    }
    let names: Vec<String> = specs
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();

    #[cfg(feature = "derive")]
    let dir = derive_all(&specs, &names, &out);
    #[cfg(not(feature = "derive"))]
    let dir = committed(&root, &specs, &names);

    write_registry(&names, &dir, &out.join("registry.rs"));
}

fn list(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = match std::fs::read_dir(dir) {
        Ok(rd) => rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e == ext))
            .collect(),
        Err(_) => vec![],
    };
    v.sort();
    v
}

/// Writes `path` only if its content differs (so that unchanged outputs keep their mtime).
#[allow(dead_code)]
fn write_if_changed(path: &Path, content: &str) {
    if std::fs::read_to_string(path).ok().as_deref() != Some(content) {
        std::fs::write(path, content)
            .unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
    }
}

/// Derives the specs with [`gaitlab_codegen::Builder`], the entry point a walker crate's
/// build script uses too (one code path), and records what it did in `timings.txt`.
#[cfg(feature = "derive")]
fn derive_all(specs: &[PathBuf], _names: &[String], out: &Path) -> PathBuf {
    let built = gaitlab_codegen::Builder::new()
        .specs(specs.iter().cloned())
        .out_dir(out)
        .rerun_if_changed(false)
        .compile();
    let compiled = match built {
        Ok(c) => c,
        Err(gaitlab_codegen::BuildError::Specs(failed)) => {
            for f in &failed {
                eprintln!("error: {}", f.error);
            }
            eprintln!(
                "gaitlab: {} spec(s) in specs/ failed to derive",
                failed.len()
            );
            std::process::exit(1);
        }
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    let mut timings = String::new();
    for c in &compiled {
        let _ = match c.derived {
            None => writeln!(timings, "{}: cached", c.name),
            Some((all, doc)) => writeln!(
                timings,
                "{}: derived in {all:.2} s (of which the document {doc:.2} s)",
                c.name
            ),
        };
    }
    std::fs::write(out.join("timings.txt"), &timings).unwrap();
    if std::env::var_os("GAITLAB_TIMINGS").is_some() {
        for l in timings.lines() {
            println!("cargo:warning=gaitlab derivation: {l}");
        }
    }
    out.to_path_buf()
}

#[cfg(not(feature = "derive"))]
fn committed(root: &Path, specs: &[PathBuf], names: &[String]) -> PathBuf {
    let dir = root.join("models");
    for (spec, name) in specs.iter().zip(names) {
        let rs = dir.join(format!("{name}.rs"));
        if !rs.exists() {
            panic!(
                "gaitlab: {} has no committed model models/{name}.rs; build with the default `derive` feature to derive it",
                spec.display()
            );
        }
    }
    dir
}

fn write_registry(names: &[String], dir: &Path, path: &Path) {
    let mut s = String::from("// Registry of the bundled walker models (written by build.rs).\n\n");
    for n in names {
        let _ = writeln!(
            s,
            "include!({:?});",
            dir.join(format!("{n}.rs")).display().to_string()
        );
    }
    s.push_str("\n/// Every bundled model: (name, generated Rust, equations document).\n");
    s.push_str("pub const SOURCES: &[(&str, &str, &str)] = &[\n");
    for n in names {
        let _ = writeln!(
            s,
            "    ({n:?}, include_str!({:?}), include_str!({:?})),",
            dir.join(format!("{n}.rs")).display().to_string(),
            dir.join(format!("{n}.md")).display().to_string()
        );
    }
    s.push_str("];\n\n/// Every bundled model with its sources, as the registry holds them.\n");
    s.push_str("pub static ENTRIES: &[crate::registry::Entry] = &[\n");
    for n in names {
        let _ = writeln!(
            s,
            "    crate::registry::Entry {{ ops: &crate::registry::DynModel::new(&{n}::{}), rust: include_str!({:?}), doc: include_str!({:?}) }},",
            type_name(n),
            dir.join(format!("{n}.rs")).display().to_string(),
            dir.join(format!("{n}.md")).display().to_string()
        );
    }
    s.push_str("];\n\n/// Every bundled model by name, as the commands use it.\n");
    s.push_str("pub static MODELS: &[(&str, &'static dyn crate::model_ops::ModelOps)] = &[\n");
    for n in names {
        let _ = writeln!(
            s,
            "    ({n:?}, &crate::registry::DynModel::new(&{n}::{})),",
            type_name(n)
        );
    }
    s.push_str("];\n\n/// The bundled model named `name`.\n");
    s.push_str("pub fn model(name: &str) -> Option<&'static dyn crate::model_ops::ModelOps> {\n");
    s.push_str("    MODELS.iter().find(|m| m.0 == name).map(|m| m.1)\n}\n\n");
    s.push_str("/// Calls `v` with the model named `name`, as its own type (for generic code outside the\n/// commands, such as the integration tests; the commands use [`model`]).\n");
    s.push_str("pub fn visit<V: ModelVisitor>(name: &str, v: V) -> Option<V::Output> {\n    match name {\n");
    for n in names {
        let _ = writeln!(s, "        {n:?} => Some(v.visit({n}::{})),", type_name(n));
    }
    s.push_str("        _ => None,\n    }\n}\n");
    write_if_changed(path, &s);
}

/// The type of the model generated from spec `name` (`slip_pw` → `SlipPw`), as
/// gaitlab-codegen names it (`resolve::model_type_name`): the same `heck` conversion.
fn type_name(name: &str) -> String {
    heck::ToUpperCamelCase::to_upper_camel_case(name)
}

//! The models the commands know by name: a [`Registry`]. The `gaitlab` binary runs the
//! commands on [`BUNDLED`] (the models of `specs/`); a walker crate outside the repository
//! runs the same commands on its own models with [`crate::cli::main_with`] and a registry of
//! its own, usually written by [`crate::derived_models!`] (docs/build.md, "A walker outside
//! the repository").
//!
//! Every lookup by name ([`crate::app::resolve_spec`], [`crate::app::info`],
//! [`crate::model_ops::bundled_model`], `list`, `equations`, `bless`) goes through [`active`]:
//! the registry that [`with`] put in effect on the calling thread (the tests), else the one
//! [`install`]ed for the process (`main_with`), else [`BUNDLED`].

use std::cell::Cell;
use std::sync::OnceLock;

use gaitlab_runtime::model::ModelInfo;

use crate::model_ops::ModelOps;

/// The type every model of a registry is used as: its commands are compiled once for it
/// rather than once per model ([`gaitlab_runtime::erased`]).
pub use gaitlab_runtime::erased::DynModel;

/// One model of a registry: its code and its generated sources.
pub struct Entry {
    /// The model, as the commands use it: usually a [`DynModel`], so that the commands are
    /// compiled once for all the models of the registry (any [`gaitlab_runtime::model::Model`]
    /// is a [`ModelOps`], compiling every command for it).
    pub ops: &'static dyn ModelOps,
    /// The generated Rust module (`OUT_DIR/NAME.rs`).
    pub rust: &'static str,
    /// The equations document (`OUT_DIR/NAME.md`), which `gaitlab equations` prints.
    pub doc: &'static str,
}

impl Entry {
    /// The model's name (`ModelInfo::name`, the spec's file stem).
    pub fn name(&self) -> &'static str {
        self.ops.info().name
    }
}

/// The models the commands know, and where their spec files are.
pub struct Registry {
    /// The models, in the order `gaitlab list` prints them.
    pub models: &'static [Entry],
    /// The directory whose `NAME.toml` a SPEC given by name is compared with (the spec text
    /// must be the one compiled in); `$GAITLAB_SPEC_DIR` overrides it.
    pub spec_dir: &'static str,
    /// Whether [`Entry::rust`] and [`Entry::doc`] come from a derivation at build time (false
    /// for the bundled models built without the `derive` feature: they are then the committed
    /// copies of `models/`, and `gaitlab bless` refuses to run).
    pub derived: bool,
}

impl Registry {
    /// The entry of the model named `name`.
    pub fn get(&self, name: &str) -> Option<&'static Entry> {
        self.models.iter().find(|e| e.name() == name)
    }

    /// The names of the models, in order.
    pub fn names(&self) -> Vec<&'static str> {
        self.models.iter().map(Entry::name).collect()
    }

    /// The static information of the model named `name`.
    pub fn info(&self, name: &str) -> Option<&'static ModelInfo> {
        self.get(name).map(|e| e.ops.info())
    }
}

/// The bundled models: one per spec of `specs/`, derived by the build (feature `derive`) or
/// compiled from the committed copies in `models/`.
pub static BUNDLED: Registry = Registry {
    models: crate::models::ENTRIES,
    spec_dir: crate::app::BUILT_SPEC_DIR,
    derived: cfg!(feature = "derive"),
};

thread_local! {
    static ACTIVE: Cell<Option<&'static Registry>> = const { Cell::new(None) };
}

/// The registry of the process ([`install`]).
static INSTALLED: OnceLock<&'static Registry> = OnceLock::new();

/// The registry in effect on this thread: the one [`with`] set on it, else the one
/// [`install`]ed for the process, else [`BUNDLED`].
pub fn active() -> &'static Registry {
    ACTIVE
        .with(Cell::get)
        .or_else(|| INSTALLED.get().copied())
        .unwrap_or(&BUNDLED)
}

/// Makes `registry` the one of every thread of the process that [`with`] does not override
/// (worker threads included). Only the first call installs; returns whether this one did.
/// [`crate::cli::main_with`] calls it.
pub fn install(registry: &'static Registry) -> bool {
    INSTALLED.set(registry).is_ok()
}

/// Runs `f` with `registry` in effect on this thread ([`active`]), then restores the previous
/// one (also when `f` panics). Worker threads that `f` starts do not see it: the commands look
/// their model up before starting any (see the module documentation).
pub fn with<R>(registry: &'static Registry, f: impl FnOnce() -> R) -> R {
    struct Restore(Option<&'static Registry>);
    impl Drop for Restore {
        fn drop(&mut self) {
            ACTIVE.with(|a| a.set(self.0));
        }
    }
    let _restore = Restore(ACTIVE.with(|a| a.replace(Some(registry))));
    f()
}

/// Declares the models a walker crate's build script derived with
/// `gaitlab_codegen::Builder` into `OUT_DIR`, and a [`Registry`] of them named `$registry`:
///
/// ```ignore
/// gaitlab::derived_models!(MODELS: mine::Mine, other::Other);
/// fn main() -> std::process::ExitCode {
///     gaitlab::cli::main_with(&MODELS)
/// }
/// ```
///
/// For each `module::Type` it includes `OUT_DIR/module.rs` (which defines `pub mod module`
/// with the model `Type`) and its document `OUT_DIR/module.md`. The registry's spec directory
/// is the crate's `specs/` (`CARGO_MANIFEST_DIR/specs`); build a [`Registry`] by hand for
/// another one. The crate needs `gaitlab-runtime` as a dependency (the generated code uses it).
#[macro_export]
macro_rules! derived_models {
    ($registry:ident : $($module:ident :: $ty:ident),+ $(,)?) => {
        $( include!(concat!(env!("OUT_DIR"), "/", stringify!($module), ".rs")); )+
        /// The models derived by this crate's build script.
        pub static $registry: $crate::registry::Registry = $crate::registry::Registry {
            models: &[$(
                $crate::registry::Entry {
                    ops: &$crate::registry::DynModel::new(&$module::$ty),
                    rust: include_str!(concat!(env!("OUT_DIR"), "/", stringify!($module), ".rs")),
                    doc: include_str!(concat!(env!("OUT_DIR"), "/", stringify!($module), ".md")),
                }
            ),+],
            spec_dir: concat!(env!("CARGO_MANIFEST_DIR"), "/specs"),
            derived: true,
        };
    };
}

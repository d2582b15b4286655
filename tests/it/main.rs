//! The integration tests, as one test binary: every file beside this one is a module, so that the
//! library and all bundled models are linked once rather than once per file (docs/build.md).
//! `tests/bootstrap.rs` stays a binary of its own (it compares models/ with a fresh derivation;
//! `gaitlab bless models` or `GAITLAB_BLESS=1 cargo test --test bootstrap` refreshes them).

mod common;

mod batch;
mod classic;
mod cli;
mod energy;
mod equations_doc;
mod equations_python;
mod erased;
mod fuzz;
mod gaits;
mod impact;
mod limits;
mod mechanics;
mod non_biped;
mod output_integrity;
mod registry;
mod search;
mod spec_checks;
mod springs;
mod studies_arclength;
mod studies_domain_basin;
mod studies_phase_animate;
mod studies_sweep;
mod units_tasks;
mod walk_report;

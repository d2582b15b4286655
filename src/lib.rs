//! gaitlab: walker specs compiled into equations of motion, simulated and analysed.
//!
//! The bundled models are derived from `specs/*.toml` at build time (or taken from the
//! committed copies in `models/` without the `derive` feature) and live in [`models`].

pub mod app;
pub mod bench;
pub mod commands;
pub mod study;
pub mod units;

pub mod models {
    //! The bundled walker models, one module per spec.
    use gaitlab_runtime::model::Model;

    /// Something to do with a model of any type (used to dispatch on a model's name).
    pub trait ModelVisitor {
        type Output;
        fn visit<M: Model>(self, model: M) -> Self::Output;
    }

    include!(concat!(env!("OUT_DIR"), "/models/registry.rs"));
}

//! The defaults that the command line and the study files share, each in one place: clap's
//! `default_value_t` and a study file without the key both take them from [`DEFAULTS`].

/// Defaults of the settings that `gaitlab` flags and study-file keys share.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Defaults {
    /// Integration tolerance, relative and absolute (`--tol`, a study file's `tol`).
    pub tol: f64,
    /// Steps per value of a brute-force sweep (`--steps`, a study file's `steps`).
    pub steps: usize,
    /// Final steps kept per value of a brute-force sweep (`--keep`, a study file's `keep`).
    pub keep: usize,
    /// Steps simulated from each initial state of a basin (`--max-steps`, `max_steps`).
    pub max_steps: usize,
}

/// The defaults: tolerance 1e-10; brute-force sweeps run 300 steps per value and keep the
/// last 32 (thesis §3.3); basins simulate 50 steps from each initial state.
pub const DEFAULTS: Defaults = Defaults {
    tol: 1e-10,
    steps: 300,
    keep: 32,
    max_steps: 50,
};

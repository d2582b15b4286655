//! Tests of gaitlab-codegen in a package of their own (see Cargo.toml): the integration tests
//! are `errors.rs`, `fuzz_specs.rs`, `limits.rs` and `expr.rs` beside this file.

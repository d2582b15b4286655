//! Errors of the simplifier: a simplified form that is not provably the original.

/// A simplification that failed its built-in check. Any of these is a bug of the simplifier;
/// the build fails rather than emit a wrong model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimplifyError {
    #[error("simplification changed the value of `{original}`: `{simplified}` differs, {detail}")]
    Mismatch {
        original: String,
        simplified: String,
        detail: String,
    },
    #[error(
        "simplification of `{original}` is not symbolically equal to it: `{simplified}` leaves `{difference}`"
    )]
    NotEqual {
        original: String,
        simplified: String,
        difference: String,
    },
    #[error("simplification of `{original}` could not be checked: {reason}")]
    Unverified { original: String, reason: String },
}

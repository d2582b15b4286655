//! The human-readable equations document (Markdown with LaTeX) of a spec.
//!
//! One file per spec section (docs/spec.md §4) writes that section's part of the document;
//! [`document`] calls them in the document's order. `markdown` holds the shared helpers.

use crate::CodegenError;
use crate::derive::Equations;
use crate::latex::symbol;
use crate::resolve::Model;
use crate::symbolic::Bridge;

mod bodies;
mod checks;
mod constraints;
mod coordinates;
mod derived;
mod equations;
mod legs;
mod markdown;
mod model;
mod modes;
mod parameters;
mod points;
mod render;
mod resets;
mod scalars;

pub use resets::IMPACT_TERMS;

/// What every section of the document is written from.
struct Sections<'a> {
    m: &'a Model,
    eq: &'a Equations,
    br: &'a Bridge,
    source_name: &'a str,
    /// The LaTeX symbol of every coordinate.
    q: Vec<String>,
    /// Simplifies, checks and renders every expression.
    r: render::Renderer<'a>,
}

/// Renders the equations document, every expression simplified and checked
/// ([`render`]); a failed check is [`CodegenError::Simplify`].
pub fn document(
    m: &Model,
    eq: &Equations,
    br: &Bridge,
    source_name: &str,
) -> Result<String, CodegenError> {
    let s = Sections {
        m,
        eq,
        br,
        source_name,
        q: m.coords.iter().map(|c| symbol(&c.name)).collect(),
        r: render::Renderer::new(m, br),
    };
    let mut d = String::new();
    model::header(&mut d, &s);
    parameters::parameters(&mut d, &s);
    legs::legs(&mut d, &s);
    derived::derived(&mut d, &s);
    coordinates::coordinates(&mut d, &s);
    bodies::bodies(&mut d, &s);
    equations::equations(&mut d, &s);
    modes::modes(&mut d, &s);
    constraints::constraints(&mut d, &s);
    resets::resets(&mut d, &s);
    points::points(&mut d, &s);
    scalars::scalars(&mut d, &s);
    checks::checks(&mut d, &s);
    if let Some((what, source)) = s.r.errors.into_inner().into_iter().next() {
        return Err(CodegenError::Simplify {
            spec: source_name.to_string(),
            what,
            source,
        });
    }
    Ok(d)
}

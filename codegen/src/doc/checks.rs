//! `[[checks]]` (docs/spec.md 4.20): the parameter checks.

use std::fmt::Write;

use super::Sections;

/// Every check and its message.
pub(super) fn checks(d: &mut String, s: &Sections) {
    let m = s.m;
    if !m.checks.is_empty() {
        let _ = writeln!(d, "\n## Parameter checks\n");
        for c in &m.checks {
            let _ = writeln!(d, "- `{}`: {}", c.text, c.message);
        }
    }
}

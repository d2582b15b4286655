//! "Did you mean" hints: the closest declared name within edit distance 2.

use super::BUILTIN_FUNCTIONS;
use super::resolver::Resolver;

impl Resolver<'_> {
    /// A close name among those an expression may use (symbols and definitions).
    pub(super) fn suggest(&self, name: &str) -> Option<String> {
        let mut candidates: Vec<&str> = self
            .defs
            .keys()
            .chain(self.symbols.keys())
            .map(|s| s.as_str())
            .collect();
        candidates.push("pi");
        best_match(name, candidates.into_iter())
    }

    /// A close declared name of any kind (frames, modes, ...).
    pub(super) fn suggest_any(&self, name: &str) -> Option<String> {
        best_match(name, self.names.keys().map(|s| s.as_str()))
    }

    /// A close function name: built-in, user-defined or a foot-shape function.
    pub(super) fn suggest_function(&self, name: &str) -> Option<String> {
        let mut c: Vec<String> = BUILTIN_FUNCTIONS.iter().map(|s| s.to_string()).collect();
        c.extend(self.functions.keys().cloned());
        for f in self.feet.keys() {
            for part in ["x", "y", "s"] {
                c.push(format!("{f}_{part}"));
            }
        }
        best_match(name, c.iter().map(|s| s.as_str()))
    }
}

/// The closest candidate within edit distance 2 (ties broken by name, so hints are stable).
fn best_match<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> Option<String> {
    // Edit distances cost the product of the lengths: no hints for very long names, and only
    // candidates within 2 of the length can be within distance 2.
    if name.len() > 64 {
        return None;
    }
    let mut best: Option<(usize, &str)> = None;
    for c in candidates {
        if c.len().abs_diff(name.len()) > 2 {
            continue;
        }
        let d = edit_distance(name, c);
        if d <= 2 && d < name.len() && best.is_none_or(|(bd, bc)| d < bd || (d == bd && c < bc)) {
            best = Some((d, c));
        }
    }
    best.map(|(_, c)| c.to_string())
}

fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for i in 1..=a.len() {
        let mut cur = vec![i; b.len() + 1];
        for j in 1..=b.len() {
            let sub = prev[j - 1] + usize::from(a[i - 1] != b[j - 1]);
            cur[j] = sub.min(prev[j] + 1).min(cur[j - 1] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// ` (did you mean `NAME`?)` for a suggestion, or nothing.
pub(super) fn did_you_mean(suggestion: Option<String>) -> String {
    suggestion
        .map(|s| format!(" (did you mean `{s}`?)"))
        .unwrap_or_default()
}

//! The dotted key of a TOML syntax error (the TOML parser gives only a byte span).

/// Best-effort dotted key for a TOML error: the `key =` of the entry the error is in, prefixed
/// by the table header above it; and, when that entry's brackets were still open on an
/// earlier line, the offset of the entry (the error is then really about it).
pub(super) fn key_from_toml_message(
    text: &str,
    span: Option<std::ops::Range<usize>>,
) -> (String, Option<usize>) {
    let Some(span) = span else {
        return (String::new(), None);
    };
    let at = span.start.min(text.len());
    let mut header = String::new();
    let mut entry_key = String::new();
    let mut entry_offset = 0;
    let mut depth: i32 = 0;
    let mut offset = 0;
    let mut open_entry = None;
    for line in text.split_inclusive('\n') {
        if offset + line.len() <= at || offset == at {
            // lines up to (and including) the error line
        }
        if offset > at {
            break;
        }
        let error_line = at < offset + line.len();
        if error_line && depth > 0 {
            open_entry = Some(entry_offset);
        }
        let trimmed = line.trim();
        if depth == 0 {
            if trimmed.starts_with('[') {
                header = trimmed
                    .trim_start_matches('[')
                    .split(']')
                    .next()
                    .unwrap_or("")
                    .trim()
                    .to_string();
                entry_key.clear();
            } else if let Some((k, _)) = trimmed.split_once('=') {
                entry_key = k.trim().trim_matches('"').to_string();
                entry_offset = offset + (line.len() - line.trim_start().len());
            } else if error_line && !trimmed.starts_with('#') {
                // A key without `= value` (or a header broken across lines): the bare key as
                // written.
                let k: String = trimmed
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || matches!(c, '_' | '-' | '.'))
                    .collect();
                if !k.is_empty() {
                    entry_key = k;
                }
            }
        }
        // Track brackets outside strings to see whether the entry continues on later lines.
        let is_header = depth == 0 && trimmed.starts_with('[') && !trimmed.contains('=');
        let mut in_str: Option<char> = None;
        for c in line.chars() {
            match (in_str, c) {
                (None, '"' | '\'') => in_str = Some(c),
                (Some(q), c) if c == q => in_str = None,
                (None, '#') => break,
                (None, '[' | '{') if !is_header => depth += 1,
                (None, ']' | '}') if depth > 0 => depth -= 1,
                _ => {}
            }
        }
        if in_str.is_some() {
            depth = 0; // an unterminated basic string ends the entry at the line end
        }
        offset += line.len();
    }
    let key = match (header.is_empty(), entry_key.is_empty()) {
        (true, _) => entry_key,
        (false, true) => header,
        (false, false) => format!("{header}.{entry_key}"),
    };
    (key, open_entry)
}

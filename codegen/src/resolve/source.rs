//! Positions inside TOML strings: where the value of a string starts in the spec text, and
//! which source byte a byte of the value came from (escapes make them differ).

use crate::spec::Str;

use super::resolver::Resolver;

impl Resolver<'_> {
    /// Offset of the first character of a TOML string's content.
    pub(super) fn content_start(&self, s: &Str) -> usize {
        let start = s.span().start;
        self.string_content(start)
            .map_or(start, |(content, _)| content)
    }

    /// Where the content of the TOML string whose source starts at `start` begins, and
    /// whether it is a basic string (with escapes); `None` if no string starts there.
    fn string_content(&self, start: usize) -> Option<(usize, bool)> {
        let rest = self.text.get(start..)?;
        if rest.starts_with("\"\"\"") || rest.starts_with("'''") {
            // TOML drops a newline right after the opening delimiter.
            let after = &rest[3..];
            let skip = if after.starts_with("\r\n") {
                5
            } else if after.starts_with('\n') {
                4
            } else {
                3
            };
            Some((start + skip, rest.starts_with('"')))
        } else if rest.starts_with('"') {
            Some((start + 1, true))
        } else if rest.starts_with('\'') {
            Some((start + 1, false))
        } else {
            None
        }
    }

    /// Offset in the spec text of byte `off` of the *value* of the TOML string whose source
    /// starts at `start` (the opening quote): escapes (`\u00e9`, `\\`, `\"`, line-ending
    /// backslashes) make the value and the source differ in length.
    pub(super) fn value_pos(&self, start: usize, off: usize) -> usize {
        let text = self.text;
        let Some((content, basic)) = self.string_content(start) else {
            return start + off;
        };
        let bytes = text.as_bytes();
        let (mut raw, mut value) = (content, 0usize);
        while value < off && raw < text.len() {
            let (raw_len, value_len) = if basic && bytes[raw] == b'\\' {
                match bytes.get(raw + 1) {
                    Some(b'u') => (6, hex_char_len(text.get(raw + 2..raw + 6))),
                    Some(b'U') => (10, hex_char_len(text.get(raw + 2..raw + 10))),
                    Some(b'x') => (4, hex_char_len(text.get(raw + 2..raw + 4))),
                    Some(b' ' | b'\t' | b'\r' | b'\n') => {
                        // Line-ending backslash: it and all whitespace after it vanish.
                        let n = bytes[raw + 1..]
                            .iter()
                            .take_while(|b| b.is_ascii_whitespace())
                            .count();
                        (1 + n, 0)
                    }
                    _ => (2, 1),
                }
            } else {
                let len = text[raw..].chars().next().map_or(1, char::len_utf8);
                (len, len)
            };
            if value + value_len > off {
                break; // `off` is inside this escape: point at its backslash
            }
            raw += raw_len;
            value += value_len;
        }
        // A line-ending backslash right at `off` contributes nothing: skip it.
        while basic
            && bytes.get(raw) == Some(&b'\\')
            && bytes.get(raw + 1).is_some_and(|b| b.is_ascii_whitespace())
        {
            raw += 1 + bytes[raw + 1..]
                .iter()
                .take_while(|b| b.is_ascii_whitespace())
                .count();
        }
        raw.min(text.len())
    }
}

/// UTF-8 length of the character a `\u`/`\U`/`\x` escape with hex digits `hex` stands for.
fn hex_char_len(hex: Option<&str>) -> usize {
    hex.and_then(|h| u32::from_str_radix(h, 16).ok())
        .and_then(char::from_u32)
        .map_or(1, char::len_utf8)
}

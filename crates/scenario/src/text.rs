//! Hostile configuration text: size and nesting limits, UTF-8 decoding, and
//! parser messages that stay short and printable whatever the input.
//!
//! A configuration names a few dozen keys at most two levels deep, so it is a
//! few kilobytes. Everything beyond that is refused before the TOML parser
//! sees it: text longer than [`MAX_CONFIG_BYTES`] (a file is never read
//! further than that, so `/dev/zero` is refused, not read forever), and
//! arrays, inline tables or table headers nested deeper than [`MAX_NESTING`]
//! (the `toml` crate has its own recursion limit; this one does not depend on
//! its features). A parser message quotes the offending line; a long line is
//! cut to a window around the error, and control characters are replaced, so
//! a binary file cannot write escape sequences to the terminal.

use crate::error::{ConfigError, Location};
use std::io::Read;
use std::path::Path;

/// The largest configuration text accepted, in bytes (1 MiB).
pub const MAX_CONFIG_BYTES: usize = 1 << 20;

/// The deepest nesting of `[`/`{` accepted (arrays, inline tables, table
/// headers; a NAPS configuration needs 2).
pub const MAX_NESTING: usize = 32;

/// Characters of the offending line quoted in a parser message.
const WINDOW: usize = 80;

/// Refuses text that is too large or nested too deep, before parsing.
pub(crate) fn precheck(text: &str, origin: &str) -> Result<(), ConfigError> {
    if text.len() > MAX_CONFIG_BYTES {
        return Err(ConfigError::TooLarge {
            origin: origin.to_string(),
            bytes: text.len() as u64,
            limit: MAX_CONFIG_BYTES as u64,
        });
    }
    if let Some(offset) = too_deep(text.as_bytes()) {
        return Err(ConfigError::Syntax {
            origin: origin.to_string(),
            message: format!(
                "TOML parse error at {}: arrays, inline tables or table headers nested more than \
                 {MAX_NESTING} deep (a NAPS configuration needs 2)",
                Location::of_offset(text, offset)
            ),
        });
    }
    Ok(())
}

/// Reads a configuration file: at most [`MAX_CONFIG_BYTES`] + 1 bytes, which
/// must be UTF-8.
pub(crate) fn read_file(path: &Path) -> Result<String, ConfigError> {
    let read_error = |e: std::io::Error| ConfigError::Read { path: path.to_path_buf(), reason: io_reason(&e) };
    let file = std::fs::File::open(path).map_err(read_error)?;
    let mut bytes = Vec::new();
    file.take(MAX_CONFIG_BYTES as u64 + 1).read_to_end(&mut bytes).map_err(read_error)?;
    let origin = path.display().to_string();
    if bytes.len() > MAX_CONFIG_BYTES {
        let size = std::fs::metadata(path).map_or(0, |m| m.len()).max(bytes.len() as u64);
        return Err(ConfigError::TooLarge { origin, bytes: size, limit: MAX_CONFIG_BYTES as u64 });
    }
    decode(bytes, &origin)
}

/// The bytes as UTF-8 text, or a [`ConfigError::Syntax`] naming the first
/// byte that is not.
pub(crate) fn decode(bytes: Vec<u8>, origin: &str) -> Result<String, ConfigError> {
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let bytes = e.into_bytes();
        let before = String::from_utf8_lossy(&bytes[..at]);
        let byte = bytes.get(at).copied().unwrap_or(0);
        ConfigError::Syntax {
            origin: origin.to_string(),
            message: format!(
                "not UTF-8 text: byte 0x{byte:02X} at {} (byte offset {at}) is not valid UTF-8; \
                 a TOML file must be UTF-8",
                Location::of_offset(&before, before.len())
            ),
        }
    })
}

/// The parser's message in the `toml` crate's layout (`TOML parse error at
/// line L, column C`, the line with a caret under the error, the reason),
/// with the quoted line cut to a window of [`WINDOW`] characters around the
/// error and control characters replaced by `�`.
pub(crate) fn syntax_message(text: &str, error: &toml::de::Error) -> String {
    let reason = printable(error.message().trim_end());
    let Some(span) = error.span() else {
        return reason;
    };
    let loc = Location::of_offset(text, span.start);
    let line: Vec<char> = text.split('\n').nth(loc.line - 1).unwrap_or("").trim_end_matches('\r').chars().collect();
    let col = (loc.column - 1).min(line.len());
    let start = if line.len() <= WINDOW || col < WINDOW / 2 { 0 } else { (col - WINDOW / 2).min(line.len() - WINDOW) };
    let end = (start + WINDOW).min(line.len());
    let prefix = if start > 0 { "…" } else { "" };
    let suffix = if end < line.len() { "…" } else { "" };
    let shown: String = printable(&line[start..end].iter().collect::<String>());
    let span_chars = text.get(span.clone()).map_or(1, |s| s.chars().count());
    let carets = span_chars.min(end.saturating_sub(col)).max(1);
    let gutter = " ".repeat(loc.line.to_string().len());
    let pad = " ".repeat(prefix.chars().count() + col - start);
    format!(
        "TOML parse error at {loc}\n{gutter} |\n{} | {prefix}{shown}{suffix}\n{gutter} | {pad}{}\n{reason}",
        loc.line,
        "^".repeat(carets)
    )
}

/// `s` on one line: every control character, newlines included, replaced
/// by `�` (for key paths and values quoted from the user's text).
pub(crate) fn printable_line(s: &str) -> String {
    s.chars().map(|c| if c.is_control() { '\u{FFFD}' } else { c }).collect()
}

/// `s` with every control character but newline replaced: tabs by a space
/// (so a caret stays aligned), the others by `�`.
fn printable(s: &str) -> String {
    s.chars()
        .map(|c| match c {
            '\n' => '\n',
            '\t' => ' ',
            c if c.is_control() => '\u{FFFD}',
            c => c,
        })
        .collect()
}

/// The byte offset at which `[`/`{` nesting, outside comments and strings,
/// first exceeds [`MAX_NESTING`].
fn too_deep(b: &[u8]) -> Option<usize> {
    let mut depth = 0usize;
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'#' => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'"' | b'\'' => {
                i = skip_string(b, i);
                continue;
            }
            b'[' | b'{' => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Some(i);
                }
            }
            b']' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
        i += 1;
    }
    None
}

/// The offset just past the string that opens at `i` (basic or literal,
/// single- or multi-line); an unterminated one-line string ends at its line.
fn skip_string(b: &[u8], i: usize) -> usize {
    let q = b[i];
    let triple = b.get(i..i + 3) == Some(&[q, q, q][..]);
    let mut j = if triple { i + 3 } else { i + 1 };
    while j < b.len() {
        let c = b[j];
        if q == b'"' && c == b'\\' {
            j += 2;
            continue;
        }
        if c == q {
            if !triple {
                return j + 1;
            }
            if b.get(j..j + 3) == Some(&[q, q, q][..]) {
                // A multi-line string may end with up to two quotes of its own.
                let mut k = j + 3;
                while k < b.len() && k < j + 5 && b[k] == q {
                    k += 1;
                }
                return k;
            }
        }
        if !triple && c == b'\n' {
            return j;
        }
        j += 1;
    }
    j
}

/// The operating system's reason without its ` (os error N)` suffix.
pub(crate) fn io_reason(e: &std::io::Error) -> String {
    let s = e.to_string();
    match s.find(" (os error") {
        Some(i) => s[..i].to_string(),
        None => s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nesting_is_counted_outside_strings_and_comments() {
        assert_eq!(too_deep(b"a = [[1], [2]]\n[world]\n"), None);
        let deep = format!("a = {}{}", "[".repeat(40), "]".repeat(40));
        assert_eq!(too_deep(deep.as_bytes()), Some(4 + MAX_NESTING));
        let quoted = format!(
            "a = \"{}\" # {}\nb = '{}'\nc = \"\"\"\n{}\"\"\"\"",
            "[".repeat(99),
            "{".repeat(99),
            "[".repeat(99),
            "[".repeat(99)
        );
        assert_eq!(too_deep(quoted.as_bytes()), None);
        let escaped = format!("a = \"\\\"{}\"", "[".repeat(99));
        assert_eq!(too_deep(escaped.as_bytes()), None);
        let unterminated = format!("a = \"x\n{}", "[".repeat(40));
        assert!(too_deep(unterminated.as_bytes()).is_some());
        assert_eq!(too_deep(crate::BASELINE_TOML.as_bytes()), None);
    }

    #[test]
    fn messages_quote_a_window_of_printable_text() {
        let text = format!("a = {}\u{1b}[31m = 1", "x".repeat(500));
        let e = text.parse::<toml::Table>().unwrap_err();
        let msg = syntax_message(&text, &e);
        assert!(msg.starts_with("TOML parse error at line 1, column"), "{msg}");
        assert!(msg.len() < 600, "{msg}");
        assert!(!msg.contains('\u{1b}'), "{msg}");
        for line in msg.lines() {
            assert!(line.chars().count() < 2 * WINDOW, "{line}");
        }
        let e = "[world\nrows = 3".parse::<toml::Table>().unwrap_err();
        let msg = syntax_message("[world\nrows = 3", &e);
        assert_eq!(
            msg,
            "TOML parse error at line 1, column 7\n  |\n1 | [world\n  |       ^\nunclosed table, expected `]`"
        );
    }

    #[test]
    fn invalid_utf8_names_the_byte_and_its_place() {
        let e = decode(b"[world]\nrows = \xff\n".to_vec(), "c.toml").unwrap_err();
        assert_eq!(
            e.to_string(),
            "c.toml: not UTF-8 text: byte 0xFF at line 2, column 8 (byte offset 15) is not valid UTF-8; \
             a TOML file must be UTF-8"
        );
        assert_eq!(decode(b"ok".to_vec(), "c").unwrap(), "ok");
    }
}

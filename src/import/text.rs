//! Pieces of TOML text shared by the importers.

use std::fmt::Write as _;

/// A TOML basic string.
pub(super) fn toml_str(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_control() => {
                let _ = write!(out, "\\u{:04X}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn basic_strings_escape_quotes_backslashes_and_controls() {
        // The TOML 1.0 escapes: \" and \\, and \uXXXX for a control character.
        assert_eq!(toml_str("psm"), "\"psm\"");
        assert_eq!(toml_str("a\"b\\c\u{1}\n"), "\"a\\\"b\\\\c\\u0001\\u000A\"");
    }
}

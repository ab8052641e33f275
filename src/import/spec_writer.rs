//! The one writer of spec TOML that the importers use. Every value goes through one
//! formatter: numbers in the shortest form that reads back as the same `f64` (always a float
//! literal), strings as TOML basic strings, arrays, matrices one row a line, inline tables;
//! comments are kept to one line. The importers say what to write, never how to spell it.

use std::fmt::Write as _;

/// A TOML value of a spec.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Value {
    /// A basic string.
    Str(String),
    /// A float.
    F64(f64),
    /// An integer (`format_version`).
    Int(i64),
    /// An array of floats on one line: `[1.0, 0.0, 0.0]`.
    Array(Vec<f64>),
    /// An array of strings on one line: `["yaw", "pitch"]`.
    StrArray(Vec<String>),
    /// An inline table on one line: `{ yaw = 1.0, pitch = -1.0 }` (or `{}`).
    Inline(Vec<(String, Value)>),
}

impl From<&str> for Value {
    fn from(s: &str) -> Value {
        Value::Str(s.to_string())
    }
}

impl From<&String> for Value {
    fn from(s: &String) -> Value {
        Value::Str(s.clone())
    }
}

impl From<String> for Value {
    fn from(s: String) -> Value {
        Value::Str(s)
    }
}

impl From<f64> for Value {
    fn from(x: f64) -> Value {
        Value::F64(x)
    }
}

impl From<&[f64]> for Value {
    fn from(xs: &[f64]) -> Value {
        Value::Array(xs.to_vec())
    }
}

impl<const N: usize> From<&[f64; N]> for Value {
    fn from(xs: &[f64; N]) -> Value {
        Value::Array(xs.to_vec())
    }
}

impl Value {
    /// An inline table of `pairs`, in order.
    pub(crate) fn inline<K: Into<String>, V: Into<Value>>(
        pairs: impl IntoIterator<Item = (K, V)>,
    ) -> Value {
        Value::Inline(
            pairs
                .into_iter()
                .map(|(k, v)| (k.into(), v.into()))
                .collect(),
        )
    }

    fn write(&self, out: &mut String) {
        match self {
            Value::Str(s) => out.push_str(&toml_str(s)),
            Value::F64(x) => out.push_str(&toml_f64(*x)),
            Value::Int(i) => {
                let _ = write!(out, "{i}");
            }
            Value::Array(xs) => out.push_str(&floats(xs)),
            Value::StrArray(xs) => {
                let items: Vec<String> = xs.iter().map(|x| toml_str(x)).collect();
                let _ = write!(out, "[{}]", items.join(", "));
            }
            Value::Inline(pairs) if pairs.is_empty() => out.push_str("{}"),
            Value::Inline(pairs) => {
                out.push_str("{ ");
                for (i, (k, v)) in pairs.iter().enumerate() {
                    if i > 0 {
                        out.push_str(", ");
                    }
                    out.push_str(&key(k));
                    out.push_str(" = ");
                    v.write(out);
                }
                out.push_str(" }");
            }
        }
    }
}

/// Spec text, written top to bottom.
#[derive(Debug, Default)]
pub(crate) struct SpecWriter {
    out: String,
}

impl SpecWriter {
    pub(crate) fn new() -> SpecWriter {
        SpecWriter::default()
    }

    /// `# text`; a control character (a line break among them) becomes `?`, so the comment
    /// stays one line whatever a source file's names hold.
    pub(crate) fn comment(&mut self, text: &str) -> &mut Self {
        self.out.push_str("# ");
        self.out
            .extend(text.chars().map(|c| if c.is_control() { '?' } else { c }));
        self.out.push('\n');
        self
    }

    /// An empty line.
    pub(crate) fn blank(&mut self) -> &mut Self {
        self.out.push('\n');
        self
    }

    /// `[name]`.
    pub(crate) fn table(&mut self, name: &str) -> &mut Self {
        let _ = writeln!(self.out, "[{name}]");
        self
    }

    /// `[[name]]`, one more entry of an array of tables.
    pub(crate) fn array_table(&mut self, name: &str) -> &mut Self {
        let _ = writeln!(self.out, "[[{name}]]");
        self
    }

    /// `key = value`.
    pub(crate) fn key(&mut self, name: &str, value: impl Into<Value>) -> &mut Self {
        self.out.push_str(&key(name));
        self.out.push_str(" = ");
        value.into().write(&mut self.out);
        self.out.push('\n');
        self
    }

    /// `key = [` then one `  [row],` a line, then `]`: a matrix as people read it.
    pub(crate) fn matrix<const N: usize>(&mut self, name: &str, rows: &[[f64; N]]) -> &mut Self {
        let _ = writeln!(self.out, "{} = [", key(name));
        for r in rows {
            let _ = writeln!(self.out, "  {},", floats(r));
        }
        self.out.push_str("]\n");
        self
    }

    /// Appends what `other` wrote.
    pub(crate) fn append(&mut self, other: SpecWriter) -> &mut Self {
        self.out.push_str(&other.out);
        self
    }

    /// The text.
    pub(crate) fn finish(self) -> String {
        self.out
    }
}

/// A key: bare when TOML allows it (`A-Za-z0-9_-`), else a basic string.
fn key(k: &str) -> String {
    let bare = !k.is_empty()
        && k.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if bare { k.to_string() } else { toml_str(k) }
}

/// A number as TOML: the shortest decimal that reads back as the same `f64` (so a number
/// written `1.57079632679` in the source stays `1.57079632679`), always a float literal.
fn toml_f64(x: f64) -> String {
    // `{:?}` is the shortest round-trip form and keeps a `.0` or an exponent, so TOML never
    // reads it as an integer.
    format!("{x:?}")
}

/// Numbers as a one-line array, `[1.0, 0.0, 0.0]`: as values are written, for comments and
/// descriptions that quote them.
pub(crate) fn floats(xs: &[f64]) -> String {
    let items: Vec<String> = xs.iter().map(|&x| toml_f64(x)).collect();
    format!("[{}]", items.join(", "))
}

/// A TOML basic string.
pub(crate) fn toml_str(s: &str) -> String {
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
    fn numbers_are_shortest_round_trip_floats() {
        assert_eq!(toml_f64(1.2345678901), "1.2345678901");
        assert_eq!(toml_f64(0.0), "0.0");
        assert_eq!(toml_f64(1e-20).parse::<f64>().unwrap(), 1e-20);
    }

    #[test]
    fn basic_strings_escape_quotes_backslashes_and_controls() {
        // The TOML 1.0 escapes: \" and \\, and \uXXXX for a control character.
        assert_eq!(toml_str("psm"), "\"psm\"");
        assert_eq!(toml_str("a\"b\\c\u{1}\n"), "\"a\\\"b\\\\c\\u0001\\u000A\"");
    }

    #[test]
    fn the_written_text_is_toml_that_reads_back() {
        let mut w = SpecWriter::new();
        w.comment("a name with a\nline break")
            .key("robot", "arm")
            .blank()
            .array_table("joints")
            .key("lower", -1.5)
            .key("upper", 2.0)
            .key("odd key", "x")
            .key("axis", &[0.0, 0.0, 1.0])
            .key("drive", Value::inline([("yaw", 1.0), ("pitch", -0.5)]))
            .key("origin", Value::Inline(Vec::new()))
            .matrix("home", &[[1.0, 0.0], [0.0, 1e-300]]);
        let text = w.finish();
        assert_eq!(
            text,
            "# a name with a?line break\nrobot = \"arm\"\n\n[[joints]]\nlower = -1.5\nupper = 2.0\n\
             \"odd key\" = \"x\"\naxis = [0.0, 0.0, 1.0]\ndrive = { yaw = 1.0, pitch = -0.5 }\n\
             origin = {}\nhome = [\n  [1.0, 0.0],\n  [0.0, 1e-300],\n]\n"
        );
        let v: toml::Value = toml::from_str(&text).unwrap();
        assert_eq!(v["joints"][0]["upper"].as_float(), Some(2.0));
        assert_eq!(v["joints"][0]["home"][1][1].as_float(), Some(1e-300));
        assert_eq!(v["joints"][0]["drive"]["pitch"].as_float(), Some(-0.5));
    }
}

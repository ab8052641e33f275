//! A typed walk over the JSON-with-comments AST of a dVRK file: every value keeps its byte
//! range, so an error names the file, the element path and its line:column.

use jsonc_parser::ast::{Array, Object, ObjectProp, Value};
use jsonc_parser::common::{Range, Ranged};
use jsonc_parser::{CollectOptions, ParseOptions};
use poekin_model::Location;

use crate::import::ImportError;

/// One dVRK file being read: its name (for messages) and its text (for line:column).
#[derive(Clone, Copy)]
pub(crate) struct Doc<'a> {
    pub file: &'a str,
    pub text: &'a str,
}

impl<'a> Doc<'a> {
    /// An error at `range` of this file.
    pub fn err(&self, range: Range, element: &str, message: impl Into<String>) -> ImportError {
        ImportError {
            file: self.file.to_string(),
            element: element.to_string(),
            location: Some(Location::of_offset(self.text, range.start)),
            message: message.into(),
        }
    }

    /// Parses the text: JSON plus `//` and `/* */` comments and trailing commas (what the
    /// dVRK's jsoncpp reader accepts); nothing looser.
    pub fn parse(&self) -> Result<Value<'a>, ImportError> {
        let options = ParseOptions {
            allow_comments: true,
            allow_trailing_commas: true,
            allow_loose_object_property_names: false,
            allow_missing_commas: false,
            allow_single_quoted_strings: false,
            allow_hexadecimal_numbers: false,
            allow_unary_plus_numbers: false,
            allow_bare_decimal_point_numbers: false,
            allow_non_finite_numbers: false,
            allow_extended_string_escapes: false,
        };
        let parsed = jsonc_parser::parse_to_ast(self.text, &CollectOptions::default(), &options)
            .map_err(|e| ImportError {
                file: self.file.to_string(),
                element: "JSON syntax".into(),
                location: Some(Location {
                    line: e.line_display(),
                    column: e.column_display(),
                }),
                message: e.kind().to_string(),
            })?;
        parsed.value.ok_or_else(|| ImportError {
            file: self.file.to_string(),
            element: "JSON syntax".into(),
            location: None,
            message: "the file holds no JSON value".into(),
        })
    }

    pub fn object<'b>(
        &self,
        v: &'b Value<'a>,
        element: &str,
    ) -> Result<&'b Object<'a>, ImportError> {
        v.as_object().ok_or_else(|| {
            self.err(
                v.range(),
                element,
                format!("expected an object, found {}", kind(v)),
            )
        })
    }

    pub fn array<'b>(&self, v: &'b Value<'a>, element: &str) -> Result<&'b Array<'a>, ImportError> {
        v.as_array().ok_or_else(|| {
            self.err(
                v.range(),
                element,
                format!("expected an array, found {}", kind(v)),
            )
        })
    }

    pub fn string(&self, v: &Value<'a>, element: &str) -> Result<String, ImportError> {
        v.as_string_lit()
            .map(|s| s.value.to_string())
            .ok_or_else(|| {
                self.err(
                    v.range(),
                    element,
                    format!("expected a string, found {}", kind(v)),
                )
            })
    }

    pub fn boolean(&self, v: &Value<'a>, element: &str) -> Result<bool, ImportError> {
        v.as_boolean_lit().map(|b| b.value).ok_or_else(|| {
            self.err(
                v.range(),
                element,
                format!("expected true or false, found {}", kind(v)),
            )
        })
    }

    /// A finite number, read exactly as written (correctly rounded, as `strtod` does).
    pub fn number(&self, v: &Value<'a>, element: &str) -> Result<f64, ImportError> {
        let lit = v.as_number_lit().ok_or_else(|| {
            self.err(
                v.range(),
                element,
                format!("expected a number, found {}", kind(v)),
            )
        })?;
        match lit.value.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(self.err(
                lit.range,
                element,
                format!("number {} is not a finite double", lit.value),
            )),
        }
    }

    /// A `rows`×`cols` matrix written as an array of rows.
    pub fn matrix(
        &self,
        v: &Value<'a>,
        element: &str,
        rows: usize,
        cols: usize,
    ) -> Result<Vec<Vec<f64>>, ImportError> {
        let a = self.array(v, element)?;
        if a.elements.len() != rows {
            return Err(self.err(
                a.range,
                element,
                format!("expected {rows} rows, found {}", a.elements.len()),
            ));
        }
        a.elements
            .iter()
            .enumerate()
            .map(|(i, row)| self.vector(row, &format!("{element}[{i}]"), Some(cols)))
            .collect()
    }

    /// An array of numbers, of length `len` when given.
    pub fn vector(
        &self,
        v: &Value<'a>,
        element: &str,
        len: Option<usize>,
    ) -> Result<Vec<f64>, ImportError> {
        let a = self.array(v, element)?;
        if let Some(n) = len.filter(|n| *n != a.elements.len()) {
            return Err(self.err(
                a.range,
                element,
                format!("expected {n} numbers, found {}", a.elements.len()),
            ));
        }
        a.elements
            .iter()
            .enumerate()
            .map(|(j, x)| self.number(x, &format!("{element}[{j}]")))
            .collect()
    }

    /// Refuses keys of `obj` that are not in `known`, and any key written twice (jsoncpp keeps
    /// the last silently; a duplicate in a kinematics file is a mistake worth reporting).
    pub fn check_keys(
        &self,
        obj: &Object<'a>,
        element: &str,
        known: &[&str],
    ) -> Result<(), ImportError> {
        for (i, p) in obj.properties.iter().enumerate() {
            let name = p.name.as_str();
            if !known.contains(&name) {
                return Err(self.err(
                    p.range,
                    &join(element, name),
                    format!(
                        "unknown field {name:?}; expected one of {}",
                        known.join(", ")
                    ),
                ));
            }
            if obj.properties[..i].iter().any(|q| q.name.as_str() == name) {
                return Err(self.err(p.range, &join(element, name), "field written twice"));
            }
        }
        Ok(())
    }
}

/// The property `key` of `obj`, if present.
pub(crate) fn get<'b, 'a>(obj: &'b Object<'a>, key: &str) -> Option<&'b ObjectProp<'a>> {
    obj.properties.iter().find(|p| p.name.as_str() == key)
}

/// `element.key` (or `key` at the top level).
pub(crate) fn join(element: &str, key: &str) -> String {
    if element.is_empty() {
        key.to_string()
    } else {
        format!("{element}.{key}")
    }
}

fn kind(v: &Value<'_>) -> &'static str {
    match v {
        Value::StringLit(_) => "a string",
        Value::NumberLit(_) => "a number",
        Value::BooleanLit(_) => "a boolean",
        Value::Object(_) => "an object",
        Value::Array(_) => "an array",
        Value::NullKeyword(_) => "null",
    }
}

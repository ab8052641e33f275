//! A spec's text with the name it is reported under.

use std::path::Path;

use crate::error::SpecError;
use crate::sha256;

/// A spec's text and the name it is reported and recorded under (e.g. `psm-spec/psm.toml`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SpecSource {
    /// Name used in messages and in the generated header (`/`-separated).
    pub name: String,
    /// TOML text.
    pub text: String,
}

impl SpecSource {
    /// A spec from memory.
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> SpecSource {
        SpecSource {
            name: name.into().replace('\\', "/"),
            text: text.into(),
        }
    }

    /// Reads a spec file; its name is the path as given. The read is bounded (a device such
    /// as `/dev/zero` or a directory is an error, not a hang) and non-UTF-8 text is reported
    /// at its line and column, as for the CLI.
    pub fn read(path: impl AsRef<Path>) -> Result<SpecSource, SpecError> {
        let path = path.as_ref();
        let text = crate::validate::read_spec(path)?;
        Ok(SpecSource::new(path.display().to_string(), text))
    }

    /// SHA-256 of the text, lower-case hex.
    pub fn sha256(&self) -> String {
        sha256::hex(self.text.as_bytes())
    }
}

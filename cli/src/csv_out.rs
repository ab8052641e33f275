//! The CSV the commands write (`poekin path`, `poekin excite`), built in memory through the
//! `csv` crate: comma-separated, `\n` line ends, a field quoted only when it must be (it holds
//! a comma, a double quote, `\r` or `\n`), every row as long as the header.

use std::fmt::{Display, Write as _};

/// A CSV text under construction, row by row and field by field.
pub(crate) struct Table {
    out: csv::Writer<Vec<u8>>,
    /// Each field is formatted here, so that a million rows do not allocate a string a field.
    field: String,
    /// The first error (a row whose length differs from the first row's); `finish` reports it.
    error: Option<csv::Error>,
}

impl Table {
    /// An empty table.
    pub(crate) fn new() -> Table {
        // The defaults, spelled out: the bytes of the CSV the commands have always written.
        let out = csv::WriterBuilder::new()
            .delimiter(b',')
            .terminator(csv::Terminator::Any(b'\n'))
            .quote_style(csv::QuoteStyle::Necessary)
            .from_writer(Vec::new());
        Table {
            out,
            field: String::new(),
            error: None,
        }
    }

    /// Appends a field, the text `value` displays.
    pub(crate) fn field(&mut self, value: impl Display) {
        self.field.clear();
        let _ = write!(self.field, "{value}");
        if self.error.is_none()
            && let Err(e) = self.out.write_field(&self.field)
        {
            self.error = Some(e);
        }
    }

    /// Appends a number in shortest round-trip form (Rust's `{x:?}`: `0.1`, `1e-7`, `-0.0`,
    /// `NaN`, `inf`), as every float in the commands' CSV is written.
    pub(crate) fn number(&mut self, x: f64) {
        self.field(format_args!("{x:?}"));
    }

    /// Ends the current row.
    pub(crate) fn end_row(&mut self) {
        if self.error.is_none()
            && let Err(e) = self.out.write_record(None::<&[u8]>)
        {
            self.error = Some(e);
        }
    }

    /// The CSV text; an error if the rows differ in length.
    pub(crate) fn finish(self) -> Result<String, String> {
        if let Some(e) = self.error {
            return Err(format!("cannot write the CSV: {e}"));
        }
        let bytes = self
            .out
            .into_inner()
            .expect("writing into a Vec<u8> does not fail");
        Ok(String::from_utf8(bytes)
            .expect("every field is UTF-8 text and the writer adds only ASCII around them"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(rows: &[&[&str]]) -> Result<String, String> {
        let mut t = Table::new();
        for row in rows {
            for f in *row {
                t.field(f);
            }
            t.end_row();
        }
        t.finish()
    }

    #[test]
    fn plain_fields_are_written_as_they_are() {
        let got = table(&[&["t [s]", "q.yaw [rad]", ""], &["0.0", "-1e-7", "NaN"]]).unwrap();
        assert_eq!(got, "t [s],q.yaw [rad],\n0.0,-1e-7,NaN\n");
        let mut t = Table::new();
        for x in [0.1, -0.0, 1e-7, 1e300, f64::INFINITY, f64::NAN] {
            t.number(x);
        }
        t.end_row();
        assert_eq!(t.finish().unwrap(), "0.1,-0.0,1e-7,1e300,inf,NaN\n");
    }

    #[test]
    fn only_fields_that_need_it_are_quoted() {
        let got = table(&[&["a,b", "say \"x\"", "two\nlines", "cr\r", "# not a comment"]]);
        assert_eq!(
            got.unwrap(),
            "\"a,b\",\"say \"\"x\"\"\",\"two\nlines\",\"cr\r\",# not a comment\n"
        );
    }

    #[test]
    fn ragged_rows_are_an_error() {
        let e = table(&[&["a", "b"], &["1"]]).unwrap_err();
        assert!(e.starts_with("cannot write the CSV: "), "{e}");
    }
}

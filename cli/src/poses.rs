//! The `--poses` file of `poekin path`: one pose a line as 16 numbers (the 4×4 matrix
//! row-major, m), separated by commas, semicolons, spaces or tabs. Blank lines and lines
//! starting with `#` are skipped; a first line in which no field is a number is a header.
//! Every other problem is an error naming `file:line:column`: a field that is not a number or
//! not finite, a line without 16 numbers, bytes that are not UTF-8, an over-long line, too
//! many poses. A UTF-8 byte order mark and CRLF line ends are accepted.

use std::io::BufRead;

use nalgebra::Matrix4;

use super::input::{self, LineError, OverLong};

/// Longest accepted line (bytes): 16 numbers in shortest round-trip form take under 400; the
/// cap keeps a file without line ends (or a device such as /dev/zero) from filling memory.
const MAX_LINE: usize = 64 * 1024;

/// One pose and the line it came from (1-based).
#[derive(Debug)]
pub(crate) struct Pose {
    pub line: usize,
    pub t: Matrix4<f64>,
}

/// Reads at most `max` poses from `file`.
pub(crate) fn read_file(file: &str, max: usize) -> Result<Vec<Pose>, String> {
    let meta = std::fs::metadata(file).map_err(|e| format!("cannot read {file}: {e}"))?;
    if meta.is_dir() {
        return Err(format!(
            "cannot read {file}: it is a directory, not a CSV file"
        ));
    }
    let f = std::fs::File::open(file).map_err(|e| format!("cannot read {file}: {e}"))?;
    read(std::io::BufReader::new(f), file, max)
}

/// Reads at most `max` poses from `input`; `name` is the file name in messages. The first
/// problem ends the reading.
///
/// Lines come from the one bounded line reader ([`input::each_line`]), not from the `csv`
/// crate: a pose's fields may be separated by commas, semicolons, spaces or tabs, mixed in one
/// line, which a CSV reader (one delimiter byte) cannot split; [`fields`] does, and knows the
/// column of each field for the messages.
pub(crate) fn read(mut input: impl BufRead, name: &str, max: usize) -> Result<Vec<Pose>, String> {
    let mut out = Vec::new();
    let mut seen_content = false;
    let mut result = Ok(());
    input::each_line(&mut input, MAX_LINE, OverLong::Stop, |line, text| {
        result = text
            .map_err(|e| match e {
                LineError::TooLong => {
                    format!(
                        "{name}:{line}: line longer than {MAX_LINE} bytes (a pose is 16 numbers)"
                    )
                }
                // The column counts bytes from the very start of the line, a byte-order mark
                // included, as it always has.
                LineError::NotUtf8 { offset, bom, .. } => format!(
                    "{name}:{line}:{}: not UTF-8 text (a CSV of numbers is expected)",
                    bom + offset + 1
                ),
                LineError::Read(e) => format!("cannot read {name}:{line}: {e}"),
            })
            .and_then(|text| pose(text, line, name, max, &mut seen_content, &mut out));
        result.is_ok()
    });
    result?;
    if out.is_empty() {
        return Err(format!("{name}: no pose found (16 numbers a line)"));
    }
    Ok(out)
}

/// Adds the pose on line `line` (`text`, without its line end) to `out`, unless the line is
/// blank, a comment or the header; `seen_content` is whether an earlier line had content.
fn pose(
    text: &str,
    line: usize,
    name: &str,
    max: usize,
    seen_content: &mut bool,
    out: &mut Vec<Pose>,
) -> Result<(), String> {
    // Stray `\r`s before the line end go too (the reader takes off one).
    let text = text.trim_end_matches(['\n', '\r']);
    let trimmed = text.trim();
    if trimmed.is_empty() || trimmed.starts_with('#') {
        return Ok(());
    }
    let first = !*seen_content;
    *seen_content = true;
    let fields = fields(text);
    let mut v = Vec::with_capacity(16);
    let mut bad = None;
    for &(col, s) in &fields {
        match s.parse::<f64>() {
            Ok(x) if x.is_finite() => v.push(x),
            Ok(_) => {
                return Err(format!("{name}:{line}:{col}: {s:?} is not a finite number"));
            }
            Err(_) => {
                bad.get_or_insert((col, s));
            }
        }
    }
    match bad {
        // A header: the first line with content, and not one number in it.
        Some(_) if first && v.is_empty() => return Ok(()),
        Some((col, s)) => {
            return Err(format!("{name}:{line}:{col}: {s:?} is not a number"));
        }
        None => {}
    }
    if v.len() != 16 {
        return Err(format!(
            "{name}:{line}: expected 16 numbers (a 4x4 pose, row-major), got {}",
            v.len()
        ));
    }
    if out.len() == max {
        return Err(format!(
            "{name}:{line}: more than {max} poses (the most `poekin path` follows)"
        ));
    }
    out.push(Pose {
        line,
        t: Matrix4::from_fn(|i, j| v[4 * i + j]),
    });
    Ok(())
}

/// Fields of a line with their 1-based columns (in characters).
fn fields(text: &str) -> Vec<(usize, &str)> {
    let mut out = Vec::new();
    let mut start = None;
    let sep = |c: char| matches!(c, ',' | ';' | ' ' | '\t');
    for (col, (i, c)) in text.char_indices().enumerate() {
        match (start, sep(c)) {
            (None, false) => start = Some((col + 1, i)),
            (Some((c0, i0)), true) => {
                out.push((c0, &text[i0..i]));
                start = None;
            }
            _ => {}
        }
    }
    if let Some((c0, i0)) = start {
        out.push((c0, &text[i0..]));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    const ID: &str = "1,0,0,0.1,0,1,0,0.2,0,0,1,0.3,0,0,0,1";

    fn read_str(s: &[u8]) -> Result<Vec<Pose>, String> {
        read(s, "p.csv", 10)
    }

    #[test]
    fn header_bom_crlf_comments_and_blank_lines() {
        let text = format!(
            "\u{feff}T00,T01\r\n\r\n# a comment\r\n{ID}\r\n{}\n",
            ID.replace(',', " ")
        );
        let p = read_str(text.as_bytes()).unwrap();
        assert_eq!(p.len(), 2);
        assert_eq!((p[0].line, p[1].line), (4, 5));
        assert_eq!(p[0].t[(0, 3)], 0.1);
        assert_eq!(p[0].t[(2, 3)], 0.3);
        assert_eq!(p[1].t, p[0].t);
    }

    #[test]
    fn bad_lines_name_file_line_and_column() {
        let cases: Vec<(String, &str)> = vec![
            (
                format!("{ID}\n1,2,3\n"),
                "p.csv:2: expected 16 numbers (a 4x4 pose, row-major), got 3",
            ),
            (
                format!("{ID}\n{}", ID.replace("0.2", "x")),
                "p.csv:2:17: \"x\" is not a number",
            ),
            (
                ID.replace("0.2", "NaN"),
                "p.csv:1:17: \"NaN\" is not a finite number",
            ),
            (
                ID.replace("0.1", "inf"),
                "p.csv:1:7: \"inf\" is not a finite number",
            ),
            // A first line with a typo is not a header: it has numbers in it.
            (
                ID.replace("0.3", "0..3"),
                "p.csv:1:27: \"0..3\" is not a number",
            ),
            (
                "a,b\n# only a header\n".into(),
                "p.csv: no pose found (16 numbers a line)",
            ),
            (String::new(), "p.csv: no pose found (16 numbers a line)"),
        ];
        for (text, want) in cases {
            assert_eq!(read_str(text.as_bytes()).unwrap_err(), want, "{text:?}");
        }
        let mut bytes = format!("{ID}\n").into_bytes();
        bytes.extend_from_slice(b"1,\xff,2\n");
        assert_eq!(
            read_str(&bytes).unwrap_err(),
            "p.csv:2:3: not UTF-8 text (a CSV of numbers is expected)"
        );
        let long = vec![b'1'; MAX_LINE + 5];
        assert!(
            read_str(&long)
                .unwrap_err()
                .starts_with("p.csv:1: line longer than")
        );
        // On a first line, the column of a bad byte counts the byte-order mark's three bytes.
        assert_eq!(
            read_str(b"\xEF\xBB\xBF1,\xff").unwrap_err(),
            "p.csv:1:6: not UTF-8 text (a CSV of numbers is expected)"
        );
        // A line without an end (as /dev/zero) is refused without being read to its end.
        assert_eq!(
            read(std::io::BufReader::new(std::io::repeat(b'0')), "z", 10).unwrap_err(),
            format!("z:1: line longer than {MAX_LINE} bytes (a pose is 16 numbers)")
        );
        let many = format!("{ID}\n").repeat(11);
        assert_eq!(
            read_str(many.as_bytes()).unwrap_err(),
            "p.csv:11: more than 10 poses (the most `poekin path` follows)"
        );
    }

    /// A read error names the line being read and ends the reading.
    #[test]
    fn a_read_error_names_the_line() {
        struct FailsAfter(&'static [u8]);
        impl Read for FailsAfter {
            fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
                if self.0.is_empty() {
                    return Err(std::io::Error::other("broken"));
                }
                let n = self.0.len().min(buf.len());
                buf[..n].copy_from_slice(&self.0[..n]);
                self.0 = &self.0[n..];
                Ok(n)
            }
        }
        let text = format!("{ID}\n").leak().as_bytes();
        assert_eq!(
            read(std::io::BufReader::new(FailsAfter(text)), "p.csv", 10).unwrap_err(),
            "cannot read p.csv:2: broken"
        );
    }
}

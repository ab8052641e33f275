//! One query per `--q` or per JSON line on stdin, one JSON line out per query.

use std::io::{BufRead, Write};
use std::process::ExitCode;

use serde_json::{Value, json};

use super::EngineArg;
use super::input::{self, LineError, OverLong};
use poekin::generated::Compiled;
use poekin::{Engine, JacobianKind, Robot};

/// The compiled-in code for `robot`'s frame `frame` (see `Robot::generated`: a spec file
/// whose bytes differ from the one the code was generated from is refused, or the generated
/// engine would silently answer for another robot). The message suggests `--engine runtime`,
/// so only commands that take `--engine` call this; `bench` asks `Robot::generated` itself and
/// words its own note.
pub(crate) fn compiled_for(robot: &Robot, frame: usize) -> Result<&'static Compiled, String> {
    robot
        .generated(frame)
        .map_err(|e| format!("--engine generated: {e}; use --engine runtime"))
}

/// Rows of a matrix as JSON arrays (row-major), floats in shortest round-trip form. JSON has no
/// NaN or infinity (serde_json would print `null`), so a non-finite entry is an error.
pub(crate) fn rows_json(
    rows: usize,
    cols: usize,
    at: impl Fn(usize, usize) -> f64,
) -> Result<Value, String> {
    let mut out = Vec::with_capacity(rows);
    for i in 0..rows {
        let mut row = Vec::with_capacity(cols);
        for j in 0..cols {
            let x = at(i, j);
            if !x.is_finite() {
                return Err(format!(
                    "result entry [{i}][{j}] is not finite ({x}): joint values too large?"
                ));
            }
            row.push(json!(x));
        }
        out.push(Value::Array(row));
    }
    Ok(Value::Array(out))
}

/// Longest input line (bytes): a line is one query of a few hundred bytes, so anything much
/// longer is refused without being held in memory.
pub(crate) const MAX_LINE_BYTES: usize = 1 << 20;

/// Calls `f(n, line)` for every line of `input` (1-based `n`) until it returns `false` or the
/// input ends: [`input::each_line`] with the stdin queries' limit and messages. Lines lose their
/// `\n` or `\r\n`, the first a UTF-8 byte-order mark. A line that is not UTF-8 or longer than
/// [`MAX_LINE_BYTES`] is an `Err` for that line (and reading goes on); a read error (stdin is a
/// directory, a broken device) is one `Err`, then reading stops, since the same error would
/// repeat forever.
pub(crate) fn each_line(
    input: &mut impl BufRead,
    mut f: impl FnMut(usize, Result<&str, String>) -> bool,
) {
    input::each_line(input, MAX_LINE_BYTES, OverLong::Skip, |n, line| {
        f(
            n,
            line.map_err(|e| match e {
                LineError::TooLong => format!("line longer than {MAX_LINE_BYTES} bytes; skipped"),
                // The byte is counted after a byte-order mark.
                LineError::NotUtf8 { offset, byte, .. } => format!(
                    "not UTF-8 text: invalid byte 0x{byte:02x} at byte {}",
                    offset + 1
                ),
                LineError::Read(e) => format!("cannot read input: {e}; stopped reading"),
            }),
        )
    });
}

/// Parses `--q 0.1,-0.2,…`.
pub(crate) fn parse_q(text: &str) -> Result<Vec<f64>, String> {
    text.split(',')
        .map(|s| {
            let s = s.trim();
            match s.parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(x),
                Ok(x) => Err(format!("--q: {x} is not a finite number")),
                Err(_) => Err(format!("--q: cannot read {s:?} as a number")),
            }
        })
        .collect()
}

/// Reads `"q"` of one input line.
pub(crate) fn q_of_line(v: &Value, key: &str) -> Result<Vec<f64>, String> {
    let arr = v
        .get(key)
        .and_then(Value::as_array)
        .ok_or_else(|| format!("expected an object with an array \"{key}\""))?;
    arr.iter()
        .enumerate()
        .map(|(i, x)| {
            x.as_f64()
                .ok_or_else(|| format!("\"{key}\"[{i}] is not a number: {x}"))
        })
        .collect()
}

/// A robot, a frame and an engine, resolved once for all queries.
pub(crate) struct Evaluator<'a> {
    robot: &'a Robot,
    frame: usize,
    engine: Engine,
}

impl<'a> Evaluator<'a> {
    pub(crate) fn new(
        robot: &'a Robot,
        frame: Option<&str>,
        engine: EngineArg,
    ) -> Result<Self, String> {
        let frame = robot.frame(frame).map_err(|e| e.to_string())?;
        let engine = Engine::from(engine);
        if engine == Engine::Generated {
            compiled_for(robot, frame)?;
        }
        Ok(Evaluator {
            robot,
            frame,
            engine,
        })
    }

    pub(crate) fn fk(&self, q: &[f64]) -> Result<Value, String> {
        let t = self
            .robot
            .fk_with(self.engine, self.frame, q)
            .map_err(|e| e.to_string())?;
        rows_json(4, 4, |i, j| t[(i, j)])
    }

    pub(crate) fn jacobian(&self, kind: JacobianKind, q: &[f64]) -> Result<Value, String> {
        let j = self
            .robot
            .jacobian_with(self.engine, kind, self.frame, q)
            .map_err(|e| e.to_string())?;
        rows_json(j.nrows(), j.ncols(), |r, k| j[(r, k)])
    }
}

/// Answers `--q` once, or every stdin line; a bad line gets `{"error": …}` and exit code 1,
/// the other lines are still answered.
pub(crate) fn serve(
    q: Option<&str>,
    key: &str,
    eval: impl Fn(&[f64]) -> Result<Value, String>,
) -> ExitCode {
    let answer = |q: Result<Vec<f64>, String>| -> (Value, bool) {
        match q.and_then(|q| eval(&q)) {
            Ok(v) => (json!({ key: v }), true),
            Err(e) => (json!({ "error": e }), false),
        }
    };
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    let mut ok = true;
    match q {
        Some(text) => {
            let (v, good) = answer(parse_q(text));
            ok &= good;
            if writeln!(out, "{v}").and_then(|()| out.flush()).is_err() {
                return ExitCode::from(1);
            }
        }
        None => {
            let mut written = true;
            each_line(&mut std::io::stdin().lock(), |n, line| {
                let (v, good) = match line {
                    Err(e) => (json!({ "error": format!("line {n}: {e}") }), false),
                    Ok(l) if l.trim().is_empty() => return true,
                    Ok(l) => {
                        let (v, good) = answer(
                            serde_json::from_str::<Value>(l)
                                .map_err(|e| format!("not JSON: {e}"))
                                .and_then(|v| q_of_line(&v, "q")),
                        );
                        match v.get("error").and_then(Value::as_str) {
                            Some(e) => (json!({ "error": format!("line {n}: {e}") }), good),
                            None => (v, good),
                        }
                    }
                };
                ok &= good;
                written = writeln!(out, "{v}").is_ok();
                written
            });
            if !written {
                return ExitCode::from(1);
            }
        }
    }
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_results_are_errors_not_null() {
        let ok = rows_json(1, 2, |_, j| j as f64 + 0.1).unwrap();
        assert_eq!(ok.to_string(), "[[0.1,1.1]]");
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let e = rows_json(2, 2, |i, j| if (i, j) == (1, 0) { x } else { 0.0 }).unwrap_err();
            assert!(e.starts_with("result entry [1][0] is not finite"), "{e}");
        }
    }

    fn lines_of(input: &[u8]) -> Vec<(usize, Result<String, String>)> {
        let mut out = Vec::new();
        each_line(&mut std::io::BufReader::with_capacity(7, input), |n, l| {
            out.push((n, l.map(str::to_string)));
            true
        });
        out
    }

    #[test]
    fn lines_are_bounded_and_bad_ones_are_errors() {
        let got = lines_of(b"\xEF\xBB\xBFa\r\nb\n\xff\nlast");
        assert_eq!(got[0], (1, Ok("a".into())));
        assert_eq!(got[1], (2, Ok("b".into())));
        assert_eq!(
            got[2].1,
            Err("not UTF-8 text: invalid byte 0xff at byte 1".into())
        );
        assert_eq!(got[3], (4, Ok("last".into())));
        let mut long = vec![b'x'; MAX_LINE_BYTES + 10];
        long.extend(b"\nok\n");
        let got = lines_of(&long);
        assert_eq!(got.len(), 2);
        assert_eq!(
            got[0].1,
            Err(format!("line longer than {MAX_LINE_BYTES} bytes; skipped"))
        );
        assert_eq!(got[1], (2, Ok("ok".into())));
        // A bad byte is counted after a first line's byte-order mark.
        assert_eq!(
            lines_of(b"\xEF\xBB\xBFa\xff")[0].1,
            Err("not UTF-8 text: invalid byte 0xff at byte 2".into())
        );
        // Exactly at the limit is a line.
        let mut edge = vec![b'y'; MAX_LINE_BYTES];
        edge.push(b'\n');
        assert_eq!(
            lines_of(&edge)[0].1.as_ref().map(String::len),
            Ok(MAX_LINE_BYTES)
        );
    }

    /// A reader that fails every time, as a directory on stdin does: one error, then stop.
    #[test]
    fn a_read_error_stops_reading() {
        use std::io::Read;
        struct Broken;
        impl Read for Broken {
            fn read(&mut self, _: &mut [u8]) -> std::io::Result<usize> {
                Err(std::io::Error::other("broken"))
            }
        }
        let mut calls = 0;
        each_line(&mut std::io::BufReader::new(Broken), |n, l| {
            calls += 1;
            assert_eq!(n, 1);
            assert_eq!(l.unwrap_err(), "cannot read input: broken; stopped reading");
            true
        });
        assert_eq!(calls, 1);
        assert!(parse_q("nan").unwrap_err().contains("not a finite number"));
    }

    #[test]
    fn q_parsing() {
        assert_eq!(parse_q(" 0.5, -1e-3 ,2").unwrap(), vec![0.5, -1e-3, 2.0]);
        assert!(parse_q("0.5,,1").is_err());
        let v: Value = serde_json::from_str(r#"{"q": [1, 2.5]}"#).unwrap();
        assert_eq!(q_of_line(&v, "q").unwrap(), vec![1.0, 2.5]);
        let v: Value = serde_json::from_str(r#"{"q": [1, null]}"#).unwrap();
        assert!(
            q_of_line(&v, "q")
                .unwrap_err()
                .contains("[1] is not a number")
        );
        let v: Value = serde_json::from_str("[1, 2]").unwrap();
        assert!(q_of_line(&v, "q").is_err());
    }
}

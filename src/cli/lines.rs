//! One query per `--q` or per JSON line on stdin, one JSON line out per query.

use std::io::{BufRead, Write};
use std::process::ExitCode;

use serde_json::{Value, json};

use super::EngineArg;
use crate::generated::{self, Compiled};
use crate::{Engine, JacobianKind, Robot, poe};

/// The compiled-in code for this spec, refusing a spec file whose bytes differ from the one
/// the code was generated from (the generated engine would silently answer for another robot).
pub(crate) fn compiled_for(robot: &Robot, spec: &str) -> Result<&'static Compiled, String> {
    let name = &robot.model().robot;
    let known = generated::ALL
        .iter()
        .map(|c| c.robot)
        .collect::<Vec<_>>()
        .join(", ");
    let c = generated::by_robot(name)
        .ok_or_else(|| format!("--engine generated: no compiled-in code for robot {name:?} (compiled in: {known}); use --engine runtime"))?;
    let sha = poekin_codegen::SpecSource::read(spec)
        .map_err(|e| e.to_string())?
        .sha256();
    if sha != c.sha256 {
        return Err(format!(
            "--engine generated: {spec} (sha256 {sha}) is not the spec the compiled-in code for {name:?} was generated from (sha256 {}); rebuild poekin with this spec or use --engine runtime",
            c.sha256
        ));
    }
    Ok(c)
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

/// Parses `--q 0.1,-0.2,…`.
pub(crate) fn parse_q(text: &str) -> Result<Vec<f64>, String> {
    text.split(',')
        .map(|s| {
            let s = s.trim();
            s.parse::<f64>()
                .map_err(|_| format!("--q: cannot read {s:?} as a number"))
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

enum Backend {
    Model(Engine),
    Generated(&'static Compiled),
}

/// A robot, a frame and an engine, resolved once for all queries.
pub(crate) struct Evaluator<'a> {
    robot: &'a Robot,
    frame: usize,
    backend: Backend,
}

impl<'a> Evaluator<'a> {
    pub(crate) fn new(
        robot: &'a Robot,
        spec: &str,
        frame: Option<&str>,
        engine: EngineArg,
    ) -> Result<Self, String> {
        let frame = robot.frame(frame).map_err(|e| e.to_string())?;
        let backend = match engine {
            EngineArg::Runtime => Backend::Model(Engine::Runtime),
            EngineArg::Dh => Backend::Model(Engine::Dh),
            EngineArg::Generated => Backend::Generated(compiled_for(robot, spec)?),
        };
        Ok(Evaluator {
            robot,
            frame,
            backend,
        })
    }

    pub(crate) fn fk(&self, q: &[f64]) -> Result<Value, String> {
        let t = match self.backend {
            Backend::Model(engine) => self
                .robot
                .fk_with(engine, self.frame, q)
                .map_err(|e| e.to_string())?,
            Backend::Generated(c) => {
                self.robot.check_q(q).map_err(|e| e.to_string())?;
                c.fk(self.frame, q).ok_or(REFUSED)?
            }
        };
        rows_json(4, 4, |i, j| t[(i, j)])
    }

    pub(crate) fn jacobian(&self, kind: JacobianKind, q: &[f64]) -> Result<Value, String> {
        let c = match self.backend {
            Backend::Generated(c) => c,
            Backend::Model(engine) => {
                let j = self
                    .robot
                    .jacobian_with(engine, kind, self.frame, q)
                    .map_err(|e| e.to_string())?;
                return rows_json(j.nrows(), j.ncols(), |r, k| j[(r, k)]);
            }
        };
        self.robot.check_q(q).map_err(|e| e.to_string())?;
        let j = match kind {
            JacobianKind::Space => c.fk_jacobian(self.frame, q).ok_or(REFUSED)?.1,
            JacobianKind::Body => c.jacobian_body(self.frame, q).ok_or(REFUSED)?,
            JacobianKind::Analytic => {
                let (t, js) = c.fk_jacobian(self.frame, q).ok_or(REFUSED)?;
                let ja = poe::space_to_analytic(&t, &js);
                return rows_json(3, ja.ncols(), |r, k| ja[(r, k)]);
            }
        };
        rows_json(6, j.ncols(), |r, k| j[(r, k)])
    }
}

/// The generated functions return `None` only for a frame index or q length they do not
/// have, which the checks before every call rule out.
const REFUSED: &str = "internal error: generated code refused a checked query";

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
            for (n, line) in std::io::stdin().lock().lines().enumerate() {
                let (v, good) = match line {
                    Err(e) => (
                        json!({ "error": format!("line {}: cannot read: {e}", n + 1) }),
                        false,
                    ),
                    Ok(l) if l.trim().is_empty() => continue,
                    Ok(l) => {
                        let (v, good) = answer(
                            serde_json::from_str::<Value>(&l)
                                .map_err(|e| format!("not JSON: {e}"))
                                .and_then(|v| q_of_line(&v, "q")),
                        );
                        match v.get("error").and_then(Value::as_str) {
                            Some(e) => (json!({ "error": format!("line {}: {e}", n + 1) }), good),
                            None => (v, good),
                        }
                    }
                };
                ok &= good;
                if writeln!(out, "{v}").is_err() {
                    return ExitCode::from(1);
                }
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

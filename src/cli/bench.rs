//! `poekin bench`: median ns per call of FK, space Jacobian and fused FK + Jacobian for each
//! engine, and the cost of the generated FK's sin/cos calls measured alone in the same run.

use std::fmt::Write as _;
use std::io::Write as _;
use std::process::ExitCode;

use serde_json::json;

use super::lines::compiled_code;
use poekin::Robot;
use poekin::bench::{self, Row};

pub(crate) fn run(
    spec: &str,
    frame: Option<&str>,
    configs: usize,
    passes: usize,
    json_out: bool,
) -> Result<ExitCode, String> {
    let mut out = String::new();
    let robot = Robot::from_file(spec).map_err(|e| e.to_string())?;
    let f = robot.frame(frame).map_err(|e| e.to_string())?;
    let frame_name = robot.model().frames[f].name.clone();
    let qs = bench::configurations(&robot, configs.max(1), 1);
    bench::validate(&robot, f, &qs).map_err(|e| e.to_string())?;
    let mut rows = bench::model_rows(&robot, f, &qs, passes);
    let generated = compiled_code(&robot, spec, f);
    match &generated {
        Ok(c) => {
            let [fk, js, fkj, bfk, bfkj] = c
                .bench(f, &qs, passes)
                .ok_or("internal error: generated bench refused")?;
            for (function, timing) in [("fk", fk), ("jacobian_space", js), ("fk_jacobian", fkj)] {
                rows.push(Row {
                    engine: "generated",
                    function: function.into(),
                    timing,
                });
            }
            for (function, timing) in [("fk", bfk), ("fk_jacobian", bfkj)] {
                rows.push(Row {
                    engine: "simd_x4",
                    function: function.into(),
                    timing,
                });
            }
        }
        Err(e) => {
            let _ = writeln!(
                std::io::stderr(),
                "note: no generated or batch rows (they time the code compiled into poekin): {e}"
            );
        }
    }
    rows.extend(bench::classic_tool_tip_batch_rows(&robot, f, &qs, passes));
    rows.extend(bench::closed_form_ik_row(&robot, f, &qs, passes));
    if let Ok(c) = &generated {
        rows.extend(bench::closed_form_ik_generated_row(
            &robot, f, &qs, passes, c,
        ));
    }
    rows.push(bench::fast_sin_cos_row(&robot, f, &qs, passes));
    rows.extend(bench::sin_cos_array_row(&robot, f, &qs, passes));
    let trig = bench::sin_cos_row(&robot, f, &qs, passes);
    let ratio = |name: &str| {
        rows.iter()
            .find(|r| r.engine == "generated" && r.function == name)
            .map(|r| r.timing.median_ns / trig.timing.median_ns)
    };
    let (r_fk, r_fkj) = (ratio("fk"), ratio("fk_jacobian"));
    let floor = trig.timing.median_ns;
    rows.push(trig);
    if json_out {
        let json = json!({
            "spec": spec,
            "robot": robot.model().robot,
            "frame": frame_name,
            "configurations": qs.len(),
            "passes": passes,
            "optimized": !cfg!(debug_assertions),
            "rows": rows.iter().map(|r| json!({
                "engine": r.engine, "function": r.function,
                "median_ns": r.timing.median_ns, "min_ns": r.timing.min_ns,
                "over_libm_sin_cos": r.timing.median_ns / floor,
                "per": if r.engine.starts_with("simd") { "configuration" } else { "call" },
            })).collect::<Vec<_>>(),
            "generated_fk_over_sin_cos": r_fk,
            "generated_fk_jacobian_over_sin_cos": r_fkj,
        });
        let _ = writeln!(out, "{json}");
    } else {
        if cfg!(debug_assertions) {
            let _ = writeln!(
                out,
                "warning: this poekin is an unoptimised build; time a release build (cargo run --release)"
            );
        }
        let _ = writeln!(
            out,
            "{} frame {frame_name}: {} configurations within limits (seed 1), median of {passes} passes",
            robot.model().robot,
            qs.len()
        );
        let _ = writeln!(
            out,
            "{:<12} {:<16} {:>12} {:>12} {:>10}",
            "engine", "function", "median ns", "min ns", "/ libm sc"
        );
        for r in &rows {
            let _ = writeln!(
                out,
                "{:<12} {:<16} {:>12.1} {:>12.1} {:>9.2}x",
                r.engine,
                r.function,
                r.timing.median_ns,
                r.timing.min_ns,
                r.timing.median_ns / floor
            );
        }
        let _ = writeln!(
            out,
            "simd_* rows: ns per configuration of a batch of all {} (four lanes, the CPU's widest kernel)",
            qs.len()
        );
        if let (Some(a), Some(b)) = (r_fk, r_fkj) {
            let _ = writeln!(
                out,
                "generated fk / its sin_cos calls: {a:.2}x; fk_jacobian / sin_cos: {b:.2}x"
            );
        }
    }
    super::emit_stdout(&out)?;
    Ok(ExitCode::SUCCESS)
}

//! `poekin bench`: ns per call of FK, space Jacobian and fused FK + Jacobian for each engine,
//! batches, closed-form IK, and the cost of the generated FK's sin/cos calls measured alone,
//! every row interleaved with the others (`crate::timing::run_interleaved`), so that each
//! row's ratio to the libm floor is taken within a round.

use std::fmt::Write as _;
use std::io::Write as _;
use std::process::ExitCode;

use serde_json::json;

use crate::timing::{self, Per, Row};
use poekin::Robot;
use poekin::batch::Kernel;

/// The batch kernel of a row's engine (`simd_x4*`: the closure API, `simd_frame*`: the frame
/// API) and its lanes; `None` for a scalar row.
fn kernel(engine: &str) -> Option<(Kernel, usize)> {
    let k = if engine.starts_with("simd_x4") {
        Kernel::selected()
    } else if engine.starts_with("simd_frame") {
        Kernel::selected_for_frames()
    } else {
        return None;
    };
    Some((k, k.lanes()))
}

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
    let qs = poekin::sample::within_limits(robot.model(), configs.max(1), 1);
    timing::validate(&robot, f, &qs).map_err(|e| e.to_string())?;
    let angles = timing::trig_angles(&robot, f, &qs);
    let mut cases = timing::model_cases(&robot, f, &qs);
    let generated = robot.generated(f).map_err(|e| e.to_string());
    match &generated {
        Ok(c) => cases.extend(
            timing::generated_cases(c, f, &qs).ok_or("internal error: generated bench refused")?,
        ),
        Err(e) => {
            let _ = writeln!(
                std::io::stderr(),
                "note: no generated or batch rows (they time the code compiled into poekin): {e}"
            );
        }
    }
    cases.extend(timing::classic_tool_tip_batch_cases(&robot, f, &qs));
    cases.extend(timing::closed_form_ik_case(&robot, f, &qs));
    if let Ok(c) = &generated {
        cases.extend(timing::closed_form_ik_generated_case(&robot, f, &qs, c));
    }
    cases.push(timing::fast_sin_cos_case(&angles));
    cases.extend(timing::sin_cos_array_case(&angles));
    cases.push(timing::sin_cos_case(&angles));
    let floor = cases.len() - 1;
    let rows = timing::run_interleaved(cases, passes, Some(floor));
    let over = |r: &Row| r.timing.over_floor.map(|s| s.median);
    let ratio = |name: &str| {
        rows.iter()
            .find(|r| r.engine == "generated" && r.function == name)
            .and_then(over)
    };
    let (r_fk, r_fkj) = (ratio("fk"), ratio("fk_jacobian"));
    if json_out {
        let json = json!({
            "spec": spec,
            "robot": robot.model().robot,
            "frame": frame_name,
            "configurations": qs.len(),
            "passes": passes,
            "interleaved": true,
            "optimized": !cfg!(debug_assertions),
            "rows": rows.iter().map(|r| {
                let k = kernel(r.engine);
                json!({
                    "engine": r.engine, "function": r.function,
                    "median_ns": r.timing.median_ns, "min_ns": r.timing.min_ns,
                    "over_libm_sin_cos": over(r),
                    "ratio_spread": r.timing.over_floor.map(|s| json!({"q1": s.q1, "q3": s.q3})),
                    "per": match r.per { Per::Call => "call", Per::Configuration => "configuration" },
                    "kernel": k.map(|(k, _)| format!("{k:?}")),
                    "lanes": k.map(|(_, l)| l),
                })
            }).collect::<Vec<_>>(),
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
        let floor_name = &rows[floor];
        let _ = writeln!(
            out,
            "{} frame {frame_name}: {} configurations within limits (seed 1); rows interleaved, \
             each of {passes} rounds timing one pass of every row; median over rounds, and the \
             median (q1..q3) of each round's ratio to {} {}",
            robot.model().robot,
            qs.len(),
            floor_name.engine,
            floor_name.function
        );
        let _ = writeln!(
            out,
            "{:<14} {:<20} {:>11} {:>11} {:>10} {:>13}",
            "engine", "function", "median ns", "min ns", "/ libm sc", "q1..q3"
        );
        for r in &rows {
            let (m, spread) = match r.timing.over_floor {
                Some(s) => (
                    format!("{:.2}x", s.median),
                    format!("{:.2}..{:.2}", s.q1, s.q3),
                ),
                None => ("-".into(), "-".into()),
            };
            let _ = writeln!(
                out,
                "{:<14} {:<20} {:>11.1} {:>11.1} {:>10} {:>13}",
                r.engine, r.function, r.timing.median_ns, r.timing.min_ns, m, spread
            );
        }
        let lanes = |engine: &str| {
            kernel(engine).map_or(String::new(), |(k, l)| format!("{k:?}, {l} lanes"))
        };
        let _ = writeln!(
            out,
            "simd_* rows: ns per configuration of a batch of all {}; simd_x4*: batch::fk_batch \
             closures ({}); simd_frame*: batch::fk_batch_frame ({}); *_fn: the frame's own \
             functions inlined, the others through the by-index dispatcher; memory: the batch \
             FK + Jacobian's output stores alone, per configuration",
            qs.len(),
            lanes("simd_x4"),
            lanes("simd_frame")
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

//! `poekin compare A.toml B.toml`: how far two models of one robot disagree.

use std::fmt::Write as _;
use std::process::ExitCode;

use clap::Args;
use nalgebra::Matrix4;

use poekin::compare::{CompareOptions, Errors, compare};

#[derive(Args)]
pub(crate) struct CompareArgs {
    /// First spec (TOML): the reference, A.
    a: String,
    /// Second spec (TOML), B, compared with A as T_A ≈ X · T_B · Y.
    b: String,
    /// Frame compared: F in both specs, or A_FRAME:B_FRAME (default: each spec's default frame).
    #[arg(long)]
    frame: Option<String>,
    /// Fit the constant base transform X that best aligns B with A.
    #[arg(long)]
    fit_base: bool,
    /// Fit the constant tool transform Y that best aligns B's frame with A's.
    #[arg(long)]
    fit_tool: bool,
    /// Number of random configurations within both specs' joint limits.
    #[arg(long, default_value_t = 1000)]
    samples: usize,
    /// Seed of the configurations.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Weight of rotation against position residuals in the fit (m per rad).
    #[arg(long, default_value_t = 0.1)]
    rotation_weight: f64,
    /// One JSON object instead of text.
    #[arg(long)]
    json: bool,
}

pub(crate) fn run(args: CompareArgs) -> Result<ExitCode, String> {
    let a = super::load(&args.a)?;
    let b = super::load(&args.b)?;
    let (fa, fb) = match args.frame.as_deref() {
        None => (None, None),
        Some(f) => match f.split_once(':') {
            Some((x, y)) => (Some(x), Some(y)),
            None => (Some(f), Some(f)),
        },
    };
    let fa = a.frame(fa).map_err(|e| format!("{}: {e}", args.a))?;
    let fb = b.frame(fb).map_err(|e| format!("{}: {e}", args.b))?;
    let opts = CompareOptions {
        samples: args.samples,
        seed: args.seed,
        fit_base: args.fit_base,
        fit_tool: args.fit_tool,
        rotation_weight: args.rotation_weight,
    };
    let c = compare(&a, fa, &b, fb, &opts)?;
    let (na, nb) = (&a.model().frames[fa].name, &b.model().frames[fb].name);
    let text = if args.json {
        let errs = |e: &Errors| {
            serde_json::json!({
                "max_position_m": e.max_position,
                "rms_position_m": e.rms_position,
                "max_position_q": e.max_position_q,
                "max_rotation_rad": e.max_rotation,
                "max_rotation_q": e.max_rotation_q,
            })
        };
        let m = |t: &Option<Matrix4<f64>>| {
            t.map(|t| {
                (0..4)
                    .map(|i| (0..4).map(|j| t[(i, j)]).collect::<Vec<_>>())
                    .collect::<Vec<_>>()
            })
        };
        let v = serde_json::json!({
            "frame_a": na, "frame_b": nb, "joints": c.joints, "samples": c.samples,
            "raw": errs(&c.raw),
            "fitted": c.fitted.as_ref().map(errs),
            "base": m(&c.base), "tool": m(&c.tool), "iterations": c.iterations,
        });
        format!("{v}\n")
    } else {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{} frame {na} vs {} frame {nb}: {} configurations over joints ({})",
            args.a,
            args.b,
            c.samples,
            c.joints.join(", ")
        );
        let line = |s: &mut String, what: &str, e: &Errors| {
            let _ = writeln!(
                s,
                "{what}: position max {:.6e} m, rms {:.6e} m (worst at q = {}); rotation max {:.6e} rad (worst at q = {})",
                e.max_position,
                e.rms_position,
                fmt_q(&e.max_position_q),
                e.max_rotation,
                fmt_q(&e.max_rotation_q)
            );
        };
        line(&mut s, "as given", &c.raw);
        if let Some(f) = &c.fitted {
            line(&mut s, "after fit", f);
            for (what, t) in [("base X", &c.base), ("tool Y", &c.tool)] {
                if let Some(t) = t {
                    let _ = writeln!(s, "fitted {what} (T_A = X T_B Y):");
                    for i in 0..4 {
                        let _ = writeln!(
                            s,
                            "  [{}]",
                            (0..4)
                                .map(|j| format!("{:.9}", t[(i, j)]))
                                .collect::<Vec<_>>()
                                .join(", ")
                        );
                    }
                }
            }
            let _ = writeln!(s, "fit: {} Levenberg-Marquardt iterations", c.iterations);
        }
        s
    };
    super::emit_stdout(&text)?;
    Ok(ExitCode::SUCCESS)
}

fn fmt_q(q: &[f64]) -> String {
    q.iter()
        .map(|x| format!("{x:.4}"))
        .collect::<Vec<_>>()
        .join(",")
}

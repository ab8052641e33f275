//! `poekin check`: validation, then PoE against DH on random configurations.

use std::io::Write;
use std::process::ExitCode;

use poekin_model::model::Origin;

use poekin::{Engine, JacobianKind, Robot};

/// Largest absolute entry; NaN if any entry is NaN.
fn max_abs<'a>(m: impl IntoIterator<Item = &'a f64>) -> f64 {
    m.into_iter().fold(0.0, |acc, x| worse(acc, x.abs()))
}

/// The larger of two disagreements; NaN (which `f64::max` would drop) wins.
fn worse(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

pub(crate) fn run(spec: &str, samples: usize, tol: f64, seed: u64) -> Result<ExitCode, String> {
    if samples == 0 {
        return Err("--samples must be at least 1: with none, nothing is compared".into());
    }
    if !(tol.is_finite() && tol >= 0.0) {
        return Err(format!("--tol must be a finite number >= 0, found {tol}"));
    }
    let robot = Robot::from_file(spec).map_err(|e| e.to_string())?;
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    // Output goes through `say!`: a closed stdout (`poekin check … | head`) is an error, not a
    // panic as in `println!`.
    macro_rules! say {
        ($($arg:tt)*) => {
            writeln!(out, $($arg)*).map_err(|e| format!("cannot write to stdout: {e}"))?
        };
    }
    let m = robot.model();
    let from_spec = m.frames.iter().filter(|f| f.origin == Origin::Spec).count();
    say!(
        "{spec}: valid: robot {}, {} ({}), {}, {} ({} from the spec, {} derived from DH), default frame {}",
        m.robot,
        super::count(m.dof(), "joint"),
        m.joints
            .iter()
            .map(|j| j.name.as_str())
            .collect::<Vec<_>>()
            .join(", "),
        super::count(m.screws.len(), "screw"),
        super::count(m.frames.len(), "frame"),
        from_spec,
        m.frames.len() - from_spec,
        m.frames[m.default_frame].name,
    );
    let Some(dh) = &m.dh else {
        say!("no [dh] table: nothing to cross-check");
        return Ok(ExitCode::SUCCESS);
    };
    let qs = poekin::sample::within_limits(m, samples, seed);
    let mut worst = (0.0f64, 0.0f64);
    let mut failed = false;
    for (f, frame) in m.frames.iter().enumerate() {
        if dh.row_index(&frame.name).is_none() {
            say!("frame {}: no DH row of that name, not compared", frame.name);
            continue;
        }
        let (mut dt, mut dj) = (0.0f64, 0.0f64);
        for q in &qs {
            let a = robot
                .fk_with(Engine::Runtime, f, q)
                .map_err(|e| e.to_string())?;
            let b = robot.fk_with(Engine::Dh, f, q).map_err(|e| e.to_string())?;
            dt = worse(dt, max_abs(&(a - b)));
            let ja = robot
                .jacobian_with(Engine::Runtime, JacobianKind::Space, f, q)
                .map_err(|e| e.to_string())?;
            let jb = robot
                .jacobian_with(Engine::Dh, JacobianKind::Space, f, q)
                .map_err(|e| e.to_string())?;
            dj = worse(dj, max_abs(&(ja - jb)));
        }
        let bad = !(dt <= tol && dj <= tol);
        failed |= bad;
        say!(
            "frame {}: PoE vs DH over {samples} configurations: max |dT| {dt:.3e}, max |dJ_space| {dj:.3e}{}",
            frame.name,
            if bad { "  DISAGREE" } else { "" }
        );
        worst = (worse(worst.0, dt), worse(worst.1, dj));
    }
    say!(
        "largest disagreement: pose {:.3e}, space Jacobian {:.3e} (tolerance {tol:e})",
        worst.0,
        worst.1
    );
    if failed {
        let _ = writeln!(
            std::io::stderr(),
            "error: {spec}: PoE and DH models disagree beyond {tol:e}"
        );
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nan_disagreement_is_not_dropped() {
        // f64::max(0.0, NaN) is 0.0: a NaN pose would have passed the tolerance test.
        assert_eq!(0.0f64.max(f64::NAN), 0.0);
        assert!(worse(0.0, f64::NAN).is_nan());
        assert!(worse(f64::NAN, 1.0).is_nan());
        assert_eq!(worse(1e-3, 2e-3), 2e-3);
        assert!(max_abs(&[0.0, -f64::NAN, 1.0]).is_nan());
        assert_eq!(max_abs(&[0.5, -2.0]), 2.0);
    }
}

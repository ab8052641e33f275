//! `poekin check`: validation, then PoE against DH on random configurations.

use std::io::Write;
use std::process::ExitCode;

use poekin_model::model::Origin;

use poekin::Robot;
use poekin_model::check::worse;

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
    if m.dh.is_none() {
        say!("no [dh] table: nothing to cross-check");
        return Ok(ExitCode::SUCCESS);
    }
    let qs = poekin::sample::within_limits(m, samples, seed);
    let all: Vec<usize> = (0..m.frames.len()).collect();
    let compared = poekin_model::check::compare_at(m, &all, &qs);
    let mut compared = compared.iter().peekable();
    let mut worst = (0.0f64, 0.0f64);
    let mut failed = false;
    for (f, frame) in m.frames.iter().enumerate() {
        let Some(d) = compared.next_if(|d| d.index == f) else {
            say!("frame {}: no DH row of that name, not compared", frame.name);
            continue;
        };
        let (dt, dj) = (d.pose_entry, d.jacobian_entry);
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

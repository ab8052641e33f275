//! `poekin path`: follows a Cartesian path (an arc at fixed orientation, or poses from a CSV
//! file), warm-starting every point from the previous solution; writes a CSV, and on request
//! the path figure and the joints figure (see `plot`) as SVG or PNG.

use std::io::Write as _;
use std::process::ExitCode;

use nalgebra::{Matrix4, Vector3};

use super::csv_out::Table;
use super::ik::{Solver, SolverArgs};
use super::lines::parse_q;
use super::plot::{self, Figure, Format, JointTrace, PathPlot};
use super::poses;
use poekin::Kinematics;
use poekin::Robot;
use poekin::ik::{IkResult, Method};

/// Most path points `poekin path` follows (arc points or poses): a million solves take seconds
/// to minutes and the CSV about 300 MB; more is an error, not an allocation failure.
pub(crate) const MAX_POINTS: usize = 1_000_000;

/// `poekin path SPEC …`
#[derive(clap::Args, Debug)]
pub(crate) struct PathArgs {
    /// Spec file (TOML).
    pub spec: String,
    #[command(flatten)]
    pub solver: SolverArgs,
    /// Poses to follow: a CSV file, one pose per line as 16 numbers (4×4 row-major, m); a
    /// first line without any number is taken as a header, blank and `#` lines are skipped.
    /// At most 1000000 poses. Without it, an arc is followed.
    #[arg(long)]
    pub poses: Option<String>,
    /// Arc: the configuration whose pose starts the arc (default: --q0, else the default q0).
    #[arg(long, allow_hyphen_values = true)]
    pub start: Option<String>,
    /// Arc radius (m); a negative radius puts the centre on the other side of the start.
    #[arg(long, default_value_t = 0.03, allow_negative_numbers = true)]
    pub radius: f64,
    /// Arc sweep (rad).
    #[arg(long, default_value_t = std::f64::consts::PI, allow_negative_numbers = true)]
    pub sweep: f64,
    /// Normal of the arc's plane, base frame, comma-separated.
    #[arg(long, default_value = "0,0,1", allow_hyphen_values = true)]
    pub normal: String,
    /// Number of arc points, 1 to 1000000.
    #[arg(long, default_value_t = 50, value_parser = clap::value_parser!(u64).range(1..=MAX_POINTS as u64))]
    pub points: u64,
    /// Write the CSV here (default: standard output).
    #[arg(long)]
    pub csv: Option<String>,
    /// Write the path figure as SVG: three orthographic views (mm) of the target and achieved
    /// paths, the arm at four points, base origin and RCM, plus a detail of the paths.
    #[arg(long)]
    pub svg: Option<String>,
    /// Write the path figure as PNG (1400×1250 pixels).
    #[arg(long)]
    pub png: Option<String>,
    /// Write the joints figure as SVG: every joint value and the position and orientation
    /// errors per path point, not-converged points marked.
    #[arg(long)]
    pub joints_svg: Option<String>,
    /// Write the joints figure as PNG.
    #[arg(long)]
    pub joints_png: Option<String>,
}

/// The method as the figures' titles name it.
fn method_label(m: &Method) -> String {
    match m {
        Method::ClosedForm => "closed form".into(),
        Method::Dls(o) if o.closed_form_seed => {
            "DLS (Levenberg–Marquardt), seeded by the closed form".into()
        }
        Method::Dls(_) => "DLS (Levenberg–Marquardt)".into(),
        Method::GradientDescent(o) => format!(
            "gradient descent (position only, tolerance {} mm)",
            o.tolerance * 1e3
        ),
    }
}

/// Rejects a non-finite option value (clap parses "nan" and "inf" as numbers).
fn finite(name: &str, v: f64) -> Result<f64, String> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{name} must be a finite number, got {v}"))
    }
}

/// An arc of `points` poses at the orientation of `start`, starting at its position, in the
/// plane with normal `normal`.
pub(crate) fn arc(
    start: &Matrix4<f64>,
    normal: &Vector3<f64>,
    radius: f64,
    sweep: f64,
    points: usize,
) -> Result<Vec<Matrix4<f64>>, String> {
    let n = normal
        .try_normalize(1e-12)
        .ok_or("--normal must not be zero")?;
    let seed = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let u = (seed - n * n.dot(&seed)).normalize();
    let w = n.cross(&u);
    let p0 = Vector3::new(start[(0, 3)], start[(1, 3)], start[(2, 3)]);
    let c = p0 - u * radius;
    Ok((0..points)
        .map(|k| {
            let phi = if points > 1 {
                sweep * k as f64 / (points - 1) as f64
            } else {
                0.0
            };
            let p = c + (u * phi.cos() + w * phi.sin()) * radius;
            let mut t = *start;
            t[(0, 3)] = p.x;
            t[(1, 3)] = p.y;
            t[(2, 3)] = p.z;
            t
        })
        .collect())
}

/// Origins of the frames on the chain to `frame` (those whose screw path is a prefix of its
/// path), base side first: the arm as a polyline.
pub(crate) fn arm_points(robot: &Robot, frame: usize, q: &[f64]) -> Vec<Vector3<f64>> {
    let m = robot.model();
    let path = &m.frames[frame].path;
    let mut chain: Vec<usize> = (0..m.frames.len())
        .filter(|&f| {
            let p = &m.frames[f].path;
            f == frame || (p.len() <= path.len() && path[..p.len()] == p[..])
        })
        .collect();
    chain.sort_by_key(|&f| (m.frames[f].path.len(), f == frame));
    let mut pts = vec![Vector3::zeros()];
    for f in chain {
        if let Ok(t) = robot.fk(f, q) {
            let p = Vector3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)]);
            if pts.last().is_none_or(|l| (l - p).norm() > 1e-9) {
                pts.push(p);
            }
        }
    }
    pts
}

pub(crate) fn run(args: PathArgs) -> Result<ExitCode, String> {
    let robot = Robot::from_file(&args.spec).map_err(|e| e.to_string())?;
    let mut solver = Solver::new(&robot, &args.solver)?;
    let frame = solver.frame;
    let model = robot.model();
    // Each target with where it came from, for error messages.
    let (targets, source): (Vec<(String, Matrix4<f64>)>, String) = match &args.poses {
        Some(file) => (
            poses::read_file(file, MAX_POINTS)?
                .into_iter()
                .map(|p| (format!("{file}:{}", p.line), p.t))
                .collect(),
            format!("poses from {file}"),
        ),
        None => {
            let q_start = match (&args.start, &solver.q0) {
                (Some(t), _) => parse_q(t).map_err(|e| e.replace("--q", "--start"))?,
                (None, Some(q)) => q.clone(),
                (None, None) => solver.ik.default_q0(),
            };
            let t0 = robot.fk(frame, &q_start).map_err(|e| e.to_string())?;
            let normal = parse_q(&args.normal).map_err(|e| e.replace("--q", "--normal"))?;
            if normal.len() != 3 {
                return Err("--normal needs 3 numbers".into());
            }
            for &x in &normal {
                finite("--normal", x)?;
            }
            let radius = finite("--radius", args.radius)?;
            let sweep = finite("--sweep", args.sweep)?;
            // The clap parser holds points to 1..=MAX_POINTS, so this fits in usize.
            let points = args.points as usize;
            let normal = Vector3::new(normal[0], normal[1], normal[2]);
            let arc = arc(&t0, &normal, radius, sweep, points)?;
            (
                arc.into_iter()
                    .enumerate()
                    .map(|(k, t)| (format!("arc point {k}"), t))
                    .collect(),
                format!(
                    "arc, radius {} mm, sweep {:.1}°, plane normal ({}, {}, {})",
                    radius * 1e3,
                    sweep.to_degrees(),
                    normal.x,
                    normal.y,
                    normal.z
                ),
            )
        }
    };
    // Follow the path, warm-starting each point from the previous solution.
    let mut results: Vec<IkResult> = Vec::with_capacity(targets.len());
    let mut prev: Option<Vec<f64>> = solver.q0.clone();
    for (at, t) in &targets {
        let r = solver
            .solve(t, prev.as_deref())
            .map_err(|e| format!("{at}: {e}"))?;
        if r.converged {
            prev = Some(r.q.clone());
        }
        results.push(r);
    }
    let achieved: Vec<Vector3<f64>> = results
        .iter()
        .map(|r| translation(&solver.ik.kinematics().fk(&r.q)))
        .collect();
    let csv = csv(&robot, &targets, &results, &achieved)?;
    match &args.csv {
        Some(file) => {
            std::fs::write(file, &csv).map_err(|e| format!("cannot write {file}: {e}"))?
        }
        None => super::emit_stdout(&csv)?,
    }
    let converged = results.iter().filter(|r| r.converged).count();
    let max_pe = results.iter().map(|r| r.position_error).fold(0.0, f64::max);
    let max_oe = results
        .iter()
        .map(|r| r.orientation_error)
        .fold(0.0, f64::max);
    let _ = writeln!(
        std::io::stderr(),
        "path: {}, {converged} converged, max position error {max_pe:.3e} m, max orientation error {max_oe:.3e} rad",
        super::count(targets.len(), "point")
    );
    let outputs = [
        (Figure::Path, Format::Svg, &args.svg),
        (Figure::Path, Format::Png, &args.png),
        (Figure::Joints, Format::Svg, &args.joints_svg),
        (Figure::Joints, Format::Png, &args.joints_png),
    ];
    if outputs.iter().any(|o| o.2.is_some()) {
        let n = results.len();
        let mut picks: Vec<usize> = [0, n / 3, 2 * n / 3, n.saturating_sub(1)].to_vec();
        picks.dedup();
        let data = PathPlot {
            robot: model.robot.clone(),
            frame: model.frames[frame].name.clone(),
            method: method_label(&solver.method),
            source,
            target: targets.iter().map(|(_, t)| translation(t)).collect(),
            achieved,
            converged: results.iter().map(|r| r.converged).collect(),
            arms: picks
                .iter()
                .map(|&k| (k, arm_points(&robot, frame, &results[k].q)))
                .collect(),
            rcm: solver.ik.closed_form().map(|c| c.rcm()).map_err(|_| {
                format!(
                    "frame {} lacks the PSM structure from which the closed form finds the RCM",
                    model.frames[frame].name
                )
            }),
            joints: model
                .joints
                .iter()
                .enumerate()
                .map(|(j, joint)| JointTrace {
                    name: joint.name.clone(),
                    kind: joint.kind,
                    lower: joint.lower,
                    upper: joint.upper,
                    values: results.iter().map(|r| r.q[j]).collect(),
                })
                .collect(),
            position_error: results.iter().map(|r| r.position_error).collect(),
            orientation_error: results.iter().map(|r| r.orientation_error).collect(),
        };
        for (figure, format, file) in outputs {
            if let Some(file) = file {
                plot::write(figure, &data, format, file)?;
            }
        }
    }
    Ok(if converged == results.len() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn translation(t: &Matrix4<f64>) -> Vector3<f64> {
    Vector3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)])
}

/// The CSV: one row per path point. Nothing in it is ever quoted: joint names are
/// identifiers, the rest numbers, `true`/`false` and snake_case failure names.
fn csv(
    robot: &Robot,
    targets: &[(String, Matrix4<f64>)],
    results: &[IkResult],
    achieved: &[Vector3<f64>],
) -> Result<String, String> {
    let mut csv = Table::new();
    for h in [
        "point",
        "x",
        "y",
        "z",
        "x_achieved",
        "y_achieved",
        "z_achieved",
    ] {
        csv.field(h);
    }
    for j in &robot.model().joints {
        csv.field(&j.name);
    }
    for h in [
        "converged",
        "iterations",
        "position_error",
        "orientation_error",
        "reason",
    ] {
        csv.field(h);
    }
    csv.end_row();
    for (k, (((_, t), r), a)) in targets.iter().zip(results).zip(achieved).enumerate() {
        csv.field(k);
        for x in [t[(0, 3)], t[(1, 3)], t[(2, 3)], a.x, a.y, a.z] {
            csv.number(x);
        }
        for &x in &r.q {
            csv.number(x);
        }
        csv.field(r.converged);
        csv.field(r.iterations);
        csv.number(r.position_error);
        csv.number(r.orientation_error);
        csv.field(r.reason.map_or("", |f| f.as_str()));
        csv.end_row();
    }
    csv.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use poekin::ik::Failure;
    use std::fmt::Write as _;

    /// The CSV as written by hand before it went through the `csv` crate: the oracle of
    /// byte-identical output.
    fn csv_by_hand(
        robot: &Robot,
        targets: &[(String, Matrix4<f64>)],
        results: &[IkResult],
        achieved: &[Vector3<f64>],
    ) -> String {
        let mut csv = String::from("point,x,y,z,x_achieved,y_achieved,z_achieved");
        for j in &robot.model().joints {
            let _ = write!(csv, ",{}", j.name);
        }
        csv.push_str(",converged,iterations,position_error,orientation_error,reason\n");
        for (k, (((_, t), r), a)) in targets.iter().zip(results).zip(achieved).enumerate() {
            let _ = write!(
                csv,
                "{k},{:?},{:?},{:?},{:?},{:?},{:?}",
                t[(0, 3)],
                t[(1, 3)],
                t[(2, 3)],
                a.x,
                a.y,
                a.z
            );
            for x in &r.q {
                let _ = write!(csv, ",{x:?}");
            }
            let _ = writeln!(
                csv,
                ",{},{},{:?},{:?},{}",
                r.converged,
                r.iterations,
                r.position_error,
                r.orientation_error,
                r.reason.map_or("", |f| f.as_str())
            );
        }
        csv
    }

    /// The CSV through the `csv` crate is byte for byte the one written by hand: every kind
    /// of float (shortest round-trip, exponents, signed zero, non-finite), both outcomes, every
    /// failure name, one point and many.
    #[test]
    fn csv_is_byte_identical_to_the_hand_written_one() {
        let spec = concat!(env!("CARGO_MANIFEST_DIR"), "/../psm-spec/psm-classic.toml");
        let robot = Robot::from_file(spec).unwrap();
        let n = robot.dof();
        let floats = [
            0.0,
            -0.0,
            0.1,
            -0.25,
            1.0 / 3.0,
            1e-7,
            -2.5e-12,
            123456.789,
            1e16,
            1e300,
            f64::MIN_POSITIVE,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let reasons = [
            None,
            Some(Failure::Unreachable),
            Some(Failure::JointLimits),
            Some(Failure::Singular),
            Some(Failure::IterationCap),
            Some(Failure::TimeLimit),
            Some(Failure::LocalMinimum),
        ];
        let at = |k: usize| floats[k % floats.len()];
        let points = 40;
        let targets: Vec<(String, Matrix4<f64>)> = (0..points)
            .map(|k| (format!("p{k}"), Matrix4::from_fn(|i, j| at(k + 4 * i + j))))
            .collect();
        let results: Vec<IkResult> = (0..points)
            .map(|k| IkResult {
                q: (0..n).map(|j| at(3 * k + j)).collect(),
                converged: k % 3 == 0,
                iterations: k * 37,
                position_error: at(k + 5),
                orientation_error: at(k + 9),
                reason: reasons[k % reasons.len()],
            })
            .collect();
        let achieved: Vec<Vector3<f64>> = (0..points)
            .map(|k| Vector3::new(at(k + 1), at(k + 2), at(k + 7)))
            .collect();
        for m in [0, 1, points] {
            let (t, r, a) = (&targets[..m], &results[..m], &achieved[..m]);
            assert_eq!(
                csv(&robot, t, r, a).unwrap(),
                csv_by_hand(&robot, t, r, a),
                "{m} points"
            );
        }
    }
}

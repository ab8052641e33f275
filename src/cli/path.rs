//! `poekin path`: follows a Cartesian path (an arc at fixed orientation, or poses from a CSV
//! file), warm-starting every point from the previous solution; writes a CSV and an SVG plot
//! of the target against the achieved path with the arm drawn at a few poses.

use std::fmt::Write as _;
use std::io::Write as _;
use std::process::ExitCode;

use nalgebra::{Matrix4, Vector3};

use super::ik::{Solver, SolverArgs};
use super::lines::parse_q;
use crate::Robot;
use crate::ik::{IkResult, Kinematics};

/// `poekin path SPEC …`
#[derive(clap::Args, Debug)]
pub(crate) struct PathArgs {
    /// Spec file (TOML).
    pub spec: String,
    #[command(flatten)]
    pub solver: SolverArgs,
    /// Poses to follow: a CSV file, one pose per line as 16 numbers (4×4 row-major, m); a
    /// first line that is not numeric is taken as a header. Without it, an arc is followed.
    #[arg(long)]
    pub poses: Option<String>,
    /// Arc: the configuration whose pose starts the arc (default: --q0, else the default q0).
    #[arg(long, allow_hyphen_values = true)]
    pub start: Option<String>,
    /// Arc radius (m).
    #[arg(long, default_value_t = 0.03)]
    pub radius: f64,
    /// Arc sweep (rad).
    #[arg(long, default_value_t = std::f64::consts::PI, allow_hyphen_values = true)]
    pub sweep: f64,
    /// Normal of the arc's plane, base frame, comma-separated.
    #[arg(long, default_value = "0,0,1", allow_hyphen_values = true)]
    pub normal: String,
    /// Number of arc points.
    #[arg(long, default_value_t = 50)]
    pub points: usize,
    /// Write the CSV here (default: standard output).
    #[arg(long)]
    pub csv: Option<String>,
    /// Write the SVG plot here.
    #[arg(long)]
    pub svg: Option<String>,
}

/// Reads poses from CSV text (16 numbers a line; an optional non-numeric header).
pub(crate) fn read_poses(text: &str) -> Result<Vec<Matrix4<f64>>, String> {
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let v: Result<Vec<f64>, _> = l
            .split([',', ';', ' ', '\t'])
            .filter(|s| !s.is_empty())
            .map(str::parse::<f64>)
            .collect();
        match v {
            Err(_) if out.is_empty() && n == 0 => continue,
            Err(_) => return Err(format!("poses line {}: not 16 numbers", n + 1)),
            Ok(v) if v.len() != 16 => {
                return Err(format!(
                    "poses line {}: expected 16 numbers (4x4 row-major), got {}",
                    n + 1,
                    v.len()
                ));
            }
            Ok(v) => out.push(Matrix4::from_fn(|i, j| v[4 * i + j])),
        }
    }
    if out.is_empty() {
        return Err("poses: no pose found".into());
    }
    Ok(out)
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
    let mut solver = Solver::new(&robot, &args.spec, &args.solver)?;
    let frame = solver.frame;
    let names: Vec<String> = robot
        .model()
        .joints
        .iter()
        .map(|j| j.name.clone())
        .collect();
    let targets = match &args.poses {
        Some(file) => {
            let text =
                std::fs::read_to_string(file).map_err(|e| format!("cannot read {file}: {e}"))?;
            read_poses(&text)?
        }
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
            if args.points == 0 {
                return Err("--points must be at least 1".into());
            }
            arc(
                &t0,
                &Vector3::new(normal[0], normal[1], normal[2]),
                args.radius,
                args.sweep,
                args.points,
            )?
        }
    };
    // Follow the path, warm-starting each point from the previous solution.
    let mut results: Vec<IkResult> = Vec::with_capacity(targets.len());
    let mut prev: Option<Vec<f64>> = solver.q0.clone();
    for t in &targets {
        let r = solver.solve(t, prev.as_deref())?;
        if r.converged {
            prev = Some(r.q.clone());
        }
        results.push(r);
    }
    let achieved: Vec<Vector3<f64>> = results
        .iter()
        .map(|r| {
            let t = solver.ik.kinematics().fk(&r.q);
            Vector3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)])
        })
        .collect();
    // CSV.
    let mut csv = String::from("point,x,y,z,x_achieved,y_achieved,z_achieved");
    for n in &names {
        let _ = write!(csv, ",{n}");
    }
    csv.push_str(",converged,iterations,position_error,orientation_error,reason\n");
    for (k, ((t, r), a)) in targets.iter().zip(&results).zip(&achieved).enumerate() {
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
        "path: {} points, {converged} converged, max position error {max_pe:.3e} m, max orientation error {max_oe:.3e} rad",
        targets.len()
    );
    if let Some(file) = &args.svg {
        let tp: Vec<Vector3<f64>> = targets
            .iter()
            .map(|t| Vector3::new(t[(0, 3)], t[(1, 3)], t[(2, 3)]))
            .collect();
        let n = results.len();
        let mut picks: Vec<usize> = [0, n / 3, 2 * n / 3, n.saturating_sub(1)].to_vec();
        picks.dedup();
        let arms: Vec<Vec<Vector3<f64>>> = picks
            .iter()
            .map(|&k| arm_points(&robot, frame, &results[k].q))
            .collect();
        let rcm = solver.ik.closed_form().ok().map(|c| c.rcm());
        let title = format!(
            "{}: frame {}, {} points, {converged} converged, max error {max_pe:.1e} m / {max_oe:.1e} rad",
            robot.model().robot,
            &robot.model().frames[frame].name,
            n
        );
        let svg = svg_plot(&title, &tp, &achieved, &arms, rcm);
        std::fs::write(file, svg).map_err(|e| format!("cannot write {file}: {e}"))?;
    }
    Ok(if converged == results.len() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// A 2-D view: which coordinates go right and up.
struct View {
    name: &'static str,
    x: usize,
    y: usize,
}

const AXES: [&str; 3] = ["x", "y", "z"];

/// Writes the plot by hand: three orthographic views of the arm and both paths, plus a
/// zoomed view of the paths alone.
pub(crate) fn svg_plot(
    title: &str,
    target: &[Vector3<f64>],
    achieved: &[Vector3<f64>],
    arms: &[Vec<Vector3<f64>>],
    rcm: Option<Vector3<f64>>,
) -> String {
    const W: f64 = 300.0;
    const PAD: f64 = 36.0;
    let views = [
        View {
            name: "top (x-y)",
            x: 0,
            y: 1,
        },
        View {
            name: "front (x-z)",
            x: 0,
            y: 2,
        },
        View {
            name: "side (y-z)",
            x: 1,
            y: 2,
        },
    ];
    // The zoomed view looks along the axis in which the target path is thinnest.
    let ext = |k: usize| {
        let (lo, hi) = target
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p[k]), b.max(p[k]))
            });
        hi - lo
    };
    let thin = (0..3)
        .min_by(|&a, &b| ext(a).total_cmp(&ext(b)))
        .unwrap_or(2);
    let rest: Vec<usize> = (0..3).filter(|&k| k != thin).collect();
    let zoom = View {
        name: "path detail",
        x: rest[0],
        y: rest[1],
    };
    let width = 4.0 * (W + PAD) + PAD;
    let height = W + 2.0 * PAD + 60.0;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(
        s,
        r#"<rect width="100%" height="100%" fill="white"/><text x="{PAD}" y="22" font-size="14">{}</text>"#,
        xml(title)
    );
    let all_views = views.iter().chain(std::iter::once(&zoom));
    for (i, v) in all_views.enumerate() {
        let ox = PAD + i as f64 * (W + PAD);
        let oy = PAD + 10.0;
        let zoomed = i == 3;
        let mut pts: Vec<&Vector3<f64>> = target.iter().chain(achieved).collect();
        if !zoomed {
            pts.extend(arms.iter().flatten());
            pts.extend(rcm.iter());
        }
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for p in &pts {
            x0 = x0.min(p[v.x]);
            x1 = x1.max(p[v.x]);
            y0 = y0.min(p[v.y]);
            y1 = y1.max(p[v.y]);
        }
        let span = (x1 - x0).max(y1 - y0).max(1e-6) * 1.1;
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        let map = |p: &Vector3<f64>| {
            (
                ox + W * (0.5 + (p[v.x] - cx) / span),
                oy + W * (0.5 - (p[v.y] - cy) / span),
            )
        };
        let _ = writeln!(
            s,
            r##"<rect x="{ox}" y="{oy}" width="{W}" height="{W}" fill="none" stroke="#888"/><text x="{ox}" y="{}">{} — {} right, {} up; {:.0} mm across</text>"##,
            oy + W + 16.0,
            v.name,
            AXES[v.x],
            AXES[v.y],
            span * 1000.0
        );
        let poly = |pts: &[Vector3<f64>]| {
            pts.iter()
                .map(|p| {
                    let (x, y) = map(p);
                    format!("{x:.2},{y:.2}")
                })
                .collect::<Vec<_>>()
                .join(" ")
        };
        if !zoomed {
            for arm in arms {
                let _ = writeln!(
                    s,
                    r##"<polyline points="{}" fill="none" stroke="#777" stroke-width="2"/>"##,
                    poly(arm)
                );
                for p in arm {
                    let (x, y) = map(p);
                    let _ = writeln!(
                        s,
                        r##"<circle cx="{x:.2}" cy="{y:.2}" r="2.5" fill="#444"/>"##
                    );
                }
            }
            if let Some(c) = rcm {
                let (x, y) = map(&c);
                let _ = writeln!(
                    s,
                    r##"<path d="M{} {y:.2}h10M{x:.2} {}v10" stroke="#c00" stroke-width="1.5"/>"##,
                    x - 5.0,
                    y - 5.0
                );
            }
        }
        let _ = writeln!(
            s,
            r##"<polyline points="{}" fill="none" stroke="#1f77b4" stroke-width="3" stroke-dasharray="6 4"/>"##,
            poly(target)
        );
        let _ = writeln!(
            s,
            r##"<polyline points="{}" fill="none" stroke="#ff7f0e" stroke-width="1.5"/>"##,
            poly(achieved)
        );
    }
    let ly = height - 18.0;
    let _ = writeln!(
        s,
        r##"<g transform="translate({PAD},{ly})"><line x1="0" y1="-4" x2="30" y2="-4" stroke="#1f77b4" stroke-width="3" stroke-dasharray="6 4"/><text x="36" y="0">target path</text><line x1="140" y1="-4" x2="170" y2="-4" stroke="#ff7f0e" stroke-width="1.5"/><text x="176" y="0">achieved path (FK of the solutions)</text><line x1="420" y1="-4" x2="450" y2="-4" stroke="#777" stroke-width="2"/><text x="456" y="0">arm (frame origins) at 4 points</text><path d="M680 -9h10M685 -14v10" stroke="#c00" stroke-width="1.5"/><text x="696" y="0">remote centre of motion</text></g>"##
    );
    s.push_str("</svg>\n");
    s
}

fn xml(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
